#include "mjcf_chain.h"

#include <stdarg.h>
#include <stdio.h>

typedef struct {
    char *buf;
    size_t n, len;
    int overflow;
} out_t;

static void put(out_t *o, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    const int w = vsnprintf(o->buf + o->len, o->n - o->len, fmt, ap);
    va_end(ap);
    if (w < 0 || (size_t)w >= o->n - o->len) {
        o->overflow = 1;
        return;
    }
    o->len += (size_t)w;
}

/* Body b: its pivot at pos in the parent's frame (x along the body), inertia about its COM. */
static void body_open(out_t *o, const ufm_bullet_chain_t *c, int b, double px, double py)
{
    if (b == c->n_bodies - 1)
        put(o, "<body name=\"tip\" pos=\"%.17g %.17g 0\">\n", px, py);
    else
        put(o, "<body name=\"b%d\" pos=\"%.17g %.17g 0\">\n", b, px, py);
    put(o, "<inertial pos=\"%.17g 0 0\" mass=\"%.17g\" diaginertia=\"%.17g %.17g %.17g\"/>\n",
        c->com[b], c->mass[b], c->inertia_axial[b], c->inertia[b], c->inertia[b]);
}

int ufm_mjcf_chain(const ufm_bullet_chain_t *c, const ufm_mjcf_options_t *opt, char *buf, size_t n)
{
    if (!c || !opt || !buf || n == 0 || c->n_bodies < 3) return -1;
    out_t o = {buf, n, 0, 0};
    buf[0] = '\0';
    put(&o, "<mujoco model=\"ufm_chain\">\n<compiler angle=\"radian\"/>\n");
    put(&o, "<option timestep=\"%.17g\" gravity=\"0 %.17g 0\" integrator=\"%s\">\n", opt->dt, -opt->g,
        opt->integrator);
    put(&o, "<flag contact=\"disable\" energy=\"enable\"/>\n</option>\n<worldbody>\n");
    for (int b = 0; b < c->n_bodies; ++b) {
        /* Joint 1 at (0, l0) in the world; each further pivot at the end of the parent body. */
        body_open(&o, c, b, b == 0 ? 0.0 : c->length[b - 1], b == 0 ? c->l0 : 0.0);
        if (b <= 1) {
            if (!opt->clamped) put(&o, "<joint name=\"j%d\" type=\"hinge\" axis=\"0 0 1\"/>\n", b + 1);
        } else {
            put(&o, "<joint name=\"s%d\" type=\"hinge\" axis=\"0 0 1\" stiffness=\"%.17g\" damping=\"%.17g\"/>\n",
                b - 2, c->k_spring, opt->dampers ? c->damper[b - 2] : 0.0);
        }
    }
    for (int b = 0; b < c->n_bodies; ++b) put(&o, "</body>\n");
    put(&o, "</worldbody>\n</mujoco>\n");
    return o.overflow ? -1 : (int)o.len;
}
