#define _GNU_SOURCE
#include "ctl_config.h"

#include <errno.h>
#include <ini.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>

#include "ufm/arm_config.h"

int ufm_ctl_law_parse(const char *name)
{
    for (int law = 0; law < UFM_CTL_N_LAWS; ++law)
        if (strcasecmp(name, ufm_ctl_law_name(law)) == 0)
            return law;
    return -1;
}

/* "ANFSMC NFSMC" (spaces or commas), or "none": a bit per law (ufm_ctl_params_t.fast.laws). */
static int parse_law_list(const char *value, int *mask)
{
    char buf[UFM_CFG_STRLEN];
    if (strlen(value) >= sizeof buf)
        return -1;
    snprintf(buf, sizeof buf, "%s", value);
    *mask = 0;
    int words = 0, none = 0;
    char *save = NULL;
    for (char *w = strtok_r(buf, " \t,", &save); w; w = strtok_r(NULL, " \t,", &save), ++words) {
        if (strcasecmp(w, "none") == 0) {
            none = 1;
            continue;
        }
        const int law = ufm_ctl_law_parse(w);
        if (law < 0)
            return -1;
        *mask |= 1 << law;
    }
    return words > 0 && !(none && *mask) ? 0 : -1;
}

/* Sections whose keys are the library's "<section>.<key>" names; [ctl] maps to bare names. */
static const char *const k_sections[] = {"ctl", "ref", "anfsmc", "nftsmc", "iftsmc", "nfsmc", "ctpd", "sta", "obs", "fast"};

enum { kMaxLibKeys = 256, kLibKeyLen = 64 };

typedef struct {
    const char *path;
    ufm_ctl_params_t *p;
    ufm_cfg_status_t st;
    char *err;
    size_t err_len;
    char seen[kMaxLibKeys][kLibKeyLen]; /* the keys given so far: each once, as in every section */
    int n_seen;
} lib_loader_t;

static int is_lib_section(const char *s)
{
    for (size_t i = 0; i < sizeof k_sections / sizeof *k_sections; ++i)
        if (strcmp(s, k_sections[i]) == 0)
            return 1;
    return 0;
}

static void lib_fail(lib_loader_t *ld, ufm_cfg_status_t st, const char *section, const char *key,
                     const char *why)
{
    if (ld->st != UFM_CFG_OK)
        return;
    ld->st = st;
    snprintf(ld->err, ld->err_len, "%s: [%s] %s: %s", ld->path, section, key, why);
}

static int on_lib_pair(void *user, const char *section, const char *key, const char *value)
{
    lib_loader_t *ld = user;
    if (!is_lib_section(section))
        return 1;
    char name[kLibKeyLen];
    const int len = strcmp(section, "ctl") == 0 ? snprintf(name, sizeof name, "%s", key)
                                                : snprintf(name, sizeof name, "%s.%s", section, key);
    if (len < 0 || (size_t)len >= sizeof name) {
        lib_fail(ld, UFM_CFG_E_UNKNOWN, section, key, "key too long to be a controller parameter");
        return 1;
    }
    for (int i = 0; i < ld->n_seen; ++i)
        if (strcmp(ld->seen[i], name) == 0) {
            lib_fail(ld, UFM_CFG_E_DUPLICATE, section, key, "given twice");
            return 1;
        }
    if (ld->n_seen == kMaxLibKeys) {
        lib_fail(ld, UFM_CFG_E_UNKNOWN, section, key, "more controller keys than there are parameters");
        return 1;
    }
    memcpy(ld->seen[ld->n_seen++], name, (size_t)len + 1);
    /* Values that exist elsewhere in the file must not be given twice. */
    if (strcmp(name, "dt") == 0 || (strncmp(name, "ref.", 4) == 0 && strcmp(name, "ref.elbow") != 0)) {
        lib_fail(ld, UFM_CFG_E_UNKNOWN, section, key,
                 "comes from [timing] rate_hz, [scenario] and [arm]; do not set it here");
        return 1;
    }
    double v[2];
    int n = 0;
    if (strcmp(name, "law") == 0) {
        int law = ufm_ctl_law_parse(value);
        if (law < 0) {
            lib_fail(ld, UFM_CFG_E_VALUE, section, key, "not ANFSMC, NFTSMC, IFTSMC, NFSMC or CTPD");
            return 1;
        }
        v[0] = law;
        n = 1;
    } else if (strcmp(name, "fast.laws") == 0) {
        int mask = 0;
        if (parse_law_list(value, &mask) != 0) {
            lib_fail(ld, UFM_CFG_E_VALUE, section, key, "expected law names (ANFSMC NFTSMC IFTSMC NFSMC CTPD) or none");
            return 1;
        }
        v[0] = mask;
        n = 1;
    } else {
        const char *s = value;
        while (*s) {
            char *end;
            errno = 0;
            double x = strtod(s, &end);
            if (end == s || errno == ERANGE || !isfinite(x) || n == 2) {
                lib_fail(ld, UFM_CFG_E_VALUE, section, key, "expected one or two finite numbers");
                return 1;
            }
            v[n++] = x;
            s = end;
            while (*s == ' ' || *s == '\t' || *s == ',')
                ++s;
        }
    }
    ufm_ctl_status_t st = ufm_ctl_params_set(ld->p, name, v, n);
    if (st == UFM_CTL_E_UNKNOWN_KEY)
        lib_fail(ld, UFM_CFG_E_UNKNOWN, section, key, "no such controller parameter");
    else if (st == UFM_CTL_E_ARITY)
        lib_fail(ld, UFM_CFG_E_VALUE, section, key, "wrong number of values (per-joint gains take two)");
    return 1;
}

ufm_cfg_status_t ufm_ctl_config_load(const char *path, ufm_ctl_config_t *c, char *err, size_t err_len)
{
    memset(c, 0, sizeof *c);
    ufm_cfg_status_t st = ufm_arm_params_load(path, &c->arm, err, err_len);
    if (st == UFM_CFG_OK)
        st = ufm_scenario_load(path, &c->scenario, err, err_len);
    if (st != UFM_CFG_OK)
        return st;
    ufm_ctl_process_t *pr = &c->proc;
    const ufm_cfg_key_t keys[] = {
        {"timing", "rate_hz", UFM_CFG_DOUBLE, &pr->rate_hz, 10.0, 100000.0},
        {"controller", "can", UFM_CFG_STRING, pr->can, 0, 0},
        {"controller", "cpu", UFM_CFG_INT, &pr->cpu, -1, 1023},
        {"controller", "priority", UFM_CFG_INT, &pr->priority, 0, 99},
        {"controller", "lock_memory", UFM_CFG_BOOL, &pr->lock_memory, 0, 1},
        {"controller", "sensor_timeout", UFM_CFG_DOUBLE, &pr->sensor_timeout, 1e-4, 10.0},
        {"controller", "recover_frames", UFM_CFG_INT, &pr->recover_frames, 1, 100000},
        {"controller", "predict_stale", UFM_CFG_INT, &pr->predict_stale, 0, 1},
        {"controller", "torque_echo", UFM_CFG_INT, &pr->torque_echo, 0, 1},
        {"controller", "innovation_max", UFM_CFG_DOUBLE, &pr->innovation_max, 1e-3, 10.0},
        {"controller", "innovation_cycles", UFM_CFG_INT, &pr->innovation_cycles, 1, 100000},
        {"controller", "telemetry_slots", UFM_CFG_INT, &pr->telemetry_slots, 2, 1 << 22},
        {"gauges", "x1", UFM_CFG_DOUBLE, &c->strain_x[0], 0.0, 100.0},
        {"gauges", "x2", UFM_CFG_DOUBLE, &c->strain_x[1], 0.0, 100.0},
    };
    st = ufm_cfg_load(path, keys, sizeof keys / sizeof *keys, err, err_len);
    if (st != UFM_CFG_OK)
        return st;
    if ((pr->telemetry_slots & (pr->telemetry_slots - 1)) != 0) {
        snprintf(err, err_len, "%s: [controller] telemetry_slots = %d is not a power of two", path,
                 pr->telemetry_slots);
        return UFM_CFG_E_VALUE;
    }

    ufm_ctl_params_clear(&c->ctl);
    static lib_loader_t ld; /* 16 KiB of seen keys: not on a real-time thread's stack */
    ld = (lib_loader_t){.path = path, .p = &c->ctl, .st = UFM_CFG_OK, .err = err, .err_len = err_len};
    FILE *f = fopen(path, "r");
    if (!f) {
        snprintf(err, err_len, "%s: cannot open: %s", path, strerror(errno));
        return UFM_CFG_E_OPEN;
    }
    int r = ini_parse_file(f, on_lib_pair, &ld);
    fclose(f);
    if (ld.st != UFM_CFG_OK)
        return ld.st;
    if (r != 0) {
        snprintf(err, err_len, "%s: syntax error at line %d", path, r);
        return UFM_CFG_E_SYNTAX;
    }
    /* One source for each value: the circle from [scenario], lengths from [arm], dt from the rate. */
    ufm_ctl_params_t *p = &c->ctl;
    p->dt = 1.0 / pr->rate_hz;
    p->ref.y_joint1 = c->scenario.task_y_joint1;
    p->ref.cx = c->scenario.circle_x;
    p->ref.cy = c->scenario.circle_y;
    p->ref.radius = c->scenario.circle_r;
    p->ref.rate = c->scenario.circle_rate;
    p->ref.phase = c->scenario.circle_phase;
    p->ref.l1 = c->arm.l1;
    p->ref.l2 = c->arm.l2;
    char msg[256];
    if (ufm_ctl_params_validate(p, msg, sizeof msg) != UFM_CTL_OK) {
        snprintf(err, err_len, "%s: controller parameters: %s", path, msg);
        return UFM_CFG_E_RANGE;
    }
    return UFM_CFG_OK;
}

void ufm_ctl_core_cfg_of(const ufm_ctl_config_t *c, ufm_ctl_core_cfg_t *out)
{
    out->ctl = c->ctl;
    out->arm = c->arm;
    out->strain_x[0] = c->strain_x[0];
    out->strain_x[1] = c->strain_x[1];
    out->carrier = c->scenario.carrier;
}
