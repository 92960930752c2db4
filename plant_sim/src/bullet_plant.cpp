// Bullet multibody truth model of the moving-base underwater flexible manipulator (SPEC section 4).
//
// The step is our own loop around Bullet's articulated-body algorithm, not a dynamics world (so
// there are no motors, colliders or internal substeps): a drift-kick-drift leapfrog whose
// position update is the trapezoidal one of Newmark's average-acceleration rule (beta = 1/4,
// gamma = 1/2).
//   1. drift: stepPositionsMultiDof(dt/2) with v_n; the carrier on its cubic Hermite path;
//   2. kick: all loads at the half-step position (gravity, Morison drag and buoyancy, lagged
//      added mass, joint torques, springs -k q - c v_n), Coriolis and drag at a half-step velocity
//      extrapolated from the last step; computeAccelerationsArticulatedBodyAlgorithmMultiDof gives
//      the explicit velocity change dv0;
//   3. one linear solve corrects dv0: it prescribes the carrier's coordinates (x0, y0, alpha) and
//      any held/driven joint exactly (their drive forces are outputs: the reaction on the carrier,
//      the holding torques), and adds the implicit Newmark part of the spring/damper torques, so
//      the stiff chain is stable at 1e-4 s with no numerical damping;
//   4. drift: stepPositionsMultiDof(dt/2) with v_{n+1}.
// The solve needs the mass matrix; it is assembled here from the planar kinematics of the same
// bodies (13 calcAccelerationDeltasMultiDof sweeps for the columns of M^-1 cost more than the rest
// of the step). Without the correction the rest is the symplectic Stormer-Verlet leapfrog.
#include "ufm/plant/bullet_plant.h"

#include <BulletDynamics/Featherstone/btMultiBody.h>
#include <LinearMath/btAlignedObjectArray.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <new>
#include <vector>

#include "beam_modes.hpp"
#include "chain_dampers.hpp"

namespace {

// Bullet link indices: the virtual carrier links (X, Y massless; the alpha link is the carrier
// body), then link 1, then link 2's elements.
constexpr int kLinkX = 0, kLinkY = 1, kLinkAlpha = 2, kLinkArm1 = 3, kLinkRoot2 = 4;
// Mass [kg] and inertia about its axis [kg m^2] of the virtual carrier body: any positive value
// gives the same arm motion (the carrier's coordinates are prescribed); these keep the constraint
// system well scaled against the arm's ~30 kg.
constexpr double kCarrierMass = 100.0, kCarrierInertia = 100.0;
// Number of points in the modal projection: N + 1 element midpoints plus the tip mass.
constexpr int kMaxModalPts = UFM_BULLET_MAX_ELEMENTS + 2;

bool is_finite(double v) { return std::isfinite(v); }

double cross2(double ax, double ay, double bx, double by) { return ax * by - ay * bx; }

// A body's inertia about its own axis, as a solid cylinder of diameter D: m D^2 / 8 (the planar
// motion never turns about it, but Bullet and a reference model need a value).
double axial_inertia(double m, double D) { return m * D * D / 8.0; }

}  // namespace

struct ufm_bullet {
    ufm_arm_params_t p;
    ufm_bullet_options_t o;
    btMultiBody *mb = nullptr;
    double *qd = nullptr;  // Bullet's joint velocities, dof d at qd[d] (one dof per link)
    bool current = false;  // a water current is set (options)
    btAlignedObjectArray<btScalar> scratch_r;
    btAlignedObjectArray<btVector3> scratch_v;
    btAlignedObjectArray<btMatrix3x3> scratch_m;

    int N = 0;      // springs along link 2
    int nb = 0;     // bodies: 0 = link 1, 1..N+1 = elements of link 2 (1 = root, N+1 = tip)
    int ndof = 0;   // Bullet dofs: 3 virtual + 2 joints + N springs
    double dx = 0.0, k = 0.0, beta = 0.0, gamma = 0.0;

    // Per body: mass, COM distance from the proximal pivot, length, inertia about the COM (z),
    // arc-length start along its link.
    std::vector<double> bm, bc, blen, bI, bstart;
    std::vector<double> cdamp;  // damper per spring [N m s/rad]
    std::vector<double> lfx, lfy, ltz;  // per body, the step's applied force and moment (apply_loads)

    // Planar kinematics, refreshed by kin(): absolute angle (and its cosine, sine) and rate, pivot
    // and COM position and velocity of every body, and the pivot's velocity-product acceleration
    // (its acceleration when all coordinate accelerations are zero), inertial frame.
    std::vector<double> phi, ux, uy, om, px, py, pvx, pvy, cx, cy, cvx, cvy, pax, pay;

    // Hydrodynamic units: body, distance of the midpoint from the body's pivot, unit length, and
    // the lagged acceleration estimate of the midpoint (inertial frame).
    int nu = 0;
    std::vector<int> ubody;
    std::vector<double> uoff, uds, uax, uay, uvx_prev, uvy_prev;

    // Modal projection: points (body, offset from pivot), weights, mode shape values, and the
    // inverse of the 2x2 weighted normal matrix.
    int npts = 0;
    int pbody[kMaxModalPts];
    double poff[kMaxModalPts], pw[kMaxModalPts], pphi[UFM_N_MODES][kMaxModalPts];
    double ninv[2][2];
    double bl[UFM_N_MODES];

    // Step workspace.
    std::vector<int> special;     // the free dofs of the step's linear solve
    std::vector<double> M, Ma, dv;  // planar mass matrix, added mass (ndof^2), velocity change
    // Per body, sums over its hydrodynamic units of m_u, m_u s_u, m_u s_u^2 (added mass m_u at
    // distance s_u from the body's pivot) [kg, kg m, kg m^2].
    std::vector<double> ua0, ua1, ua2;
    // Per rotational dof (alpha, then each joint), the composite of the bodies it turns, about its
    // centre (mass_matrix): the workspace of the O(n^2) assembly.
    struct Composite {
        double m, gx, gy, A;          // mass, first moment, second moment + inertias
        double P, Qx, Qy, Uxx, Uxy, Uyy;  // the same for the units' added mass along the normals
    };
    std::vector<Composite> comp;
    std::vector<double> A, rhs, z, vel_n, vel_prev, vel_mid;  // solve workspace, velocities
    bool have_prev = false;       // vel_prev holds the velocities at the start of the last step

    ufm_carrier_t car;            // carrier at the current time
    double t = 0.0;
    bool failed = false;
    bool kin_current = true;      // the kinematic arrays hold the current (end-of-step) state
    double tau_applied[2] = {0, 0};
    double lambda_car[3] = {0, 0, 0};
    ufm_bullet_info_t info;
};

namespace {

double jp(const ufm_bullet *h, int d) { return h->mb->getJointPos(d); }
double jv(const ufm_bullet *h, int d) { return h->qd[d]; }

// Planar forward kinematics from Bullet's joint coordinates; the world geometry the loads and
// outputs use. Each body's angle is its parent's plus its own joint coordinate.
void kin(ufm_bullet *h)
{
    const double a = jp(h, kLinkAlpha), da = jv(h, kLinkAlpha);
    const double x0 = jp(h, kLinkX), y0 = jp(h, kLinkY);
    const double l0 = h->p.l0;
    // Joint 1 at r0 + l0 Y0, Y0 = [sin a, cos a] (eq. 12); the carrier turns at -alphadot about +Z.
    const double rx = l0 * std::sin(a), ry = l0 * std::cos(a);
    double ang = -a, w = -da;
    double ppx = x0 + rx, ppy = y0 + ry;
    double ppvx = jv(h, kLinkX) - w * ry, ppvy = jv(h, kLinkY) + w * rx;
    double ppax = -w * w * rx, ppay = -w * w * ry;
    for (int b = 0; b < h->nb; ++b) {
        ang += jp(h, kLinkArm1 + b);
        w += jv(h, kLinkArm1 + b);
        const double ux = std::cos(ang), uy = std::sin(ang);
        h->phi[b] = ang;
        h->ux[b] = ux;
        h->uy[b] = uy;
        h->om[b] = w;
        h->px[b] = ppx;
        h->py[b] = ppy;
        h->pvx[b] = ppvx;
        h->pvy[b] = ppvy;
        h->pax[b] = ppax;
        h->pay[b] = ppay;
        const double c = h->bc[b];
        h->cx[b] = ppx + c * ux;
        h->cy[b] = ppy + c * uy;
        h->cvx[b] = ppvx - w * c * uy;
        h->cvy[b] = ppvy + w * c * ux;
        const double L = h->blen[b];
        ppx += L * ux;
        ppy += L * uy;
        ppvx -= w * L * uy;
        ppvy += w * L * ux;
        ppax -= w * w * L * ux;
        ppay -= w * w * L * uy;
    }
}

// Position and velocity of the point at distance s from body b's pivot along its axis.
void body_point(const ufm_bullet *h, int b, double s, double *x, double *y, double *vx, double *vy)
{
    const double ux = h->ux[b], uy = h->uy[b];
    *x = h->px[b] + s * ux;
    *y = h->py[b] + s * uy;
    if (vx) {
        *vx = h->pvx[b] - h->om[b] * s * uy;
        *vy = h->pvy[b] + h->om[b] * s * ux;
    }
}

// A force at a world point of body b, into its load sums: the force at the COM plus the moment.
void add_point_force(ufm_bullet *h, int b, double x, double y, double fx, double fy)
{
    h->lfx[b] += fx;
    h->lfy[b] += fy;
    h->ltz[b] += cross2(x - h->cx[b], y - h->cy[b], fx, fy);
}

// Morison loads on the hydrodynamic units, into the bodies' load sums (apply_loads).
void add_morison(ufm_bullet *h)
{
    const ufm_arm_params_t &p = h->p;
    // Morison loads per unit at its midpoint (paper section 5), water at rest: drag
    // -1/2 rho_f C_D D v_n |v_n| (eq. 27, without the OCR's spurious 1/2), added mass
    // -rho_f C_M A_d vdot_n (eqs. 28, 30), buoyancy rho_f g A_d upward (eq. 31). Units are
    // arc-length divisions of the inextensible chain, so the factor sqrt(1 + w'^2) of eqs. 27-28
    // (ds/dx) is already in ds. Added mass, implicit (default): vdot_n = n.(J qdd + Jdot qdot);
    // the J qdd part is in the step's mass matrix (no algebraic loop, as in the AMM model), only
    // the velocity-product part n.(Jdot qdot) is a force here. Lagged (option): vdot_n from the
    // last step's mean acceleration; stable because added/structural mass is 0.16 < 1, but the
    // lag damps each mode by about (m_a/m) omega dt / 2. In a current u(t) (option) the drag
    // takes the velocity relative to the water and the water's acceleration adds its
    // Froude-Krylov and added-mass force rho_f (1 + C_M) A_d udot_n.
    const double cd = 0.5 * p.rho_f * p.C_D * p.D, cm = p.rho_f * p.C_M * p.A_d;
    const double fb = p.rho_f * p.g * p.A_d, ck = p.rho_f * (1.0 + p.C_M) * p.A_d;
    double uw[2] = {0.0, 0.0}, duw[2] = {0.0, 0.0};  // the water at the half step
    if (h->current) {
        const ufm_bullet_options_t &o = h->o;
        const double tm = h->t + 0.5 * o.dt, sn = std::sin(o.current_freq * tm), cs = std::cos(o.current_freq * tm);
        for (int i = 0; i < 2; ++i) {
            uw[i] = o.current[i] + o.current_amp[i] * sn;
            duw[i] = o.current_amp[i] * o.current_freq * cs;
        }
    }
    for (int u = 0; u < h->nu; ++u) {
        const int b = h->ubody[u];
        double x, y, vx, vy;
        body_point(h, b, h->uoff[u], &x, &y, &vx, &vy);
        const double nx = -h->uy[b], ny = h->ux[b];
        const double vn = (vx - uw[0]) * nx + (vy - uw[1]) * ny;
        double an;
        if (h->o.added_mass == UFM_BULLET_ADDED_MASS_IMPLICIT) {
            const double w2 = h->om[b] * h->om[b], sr = h->uoff[u];
            an = (h->pax[b] - w2 * sr * h->ux[b]) * nx + (h->pay[b] - w2 * sr * h->uy[b]) * ny;
        } else {
            an = h->uax[u] * nx + h->uay[u] * ny;
        }
        double fn = (-cd * vn * std::fabs(vn) - cm * an) * h->uds[u];
        if (h->current) fn += ck * (duw[0] * nx + duw[1] * ny) * h->uds[u];
        add_point_force(h, b, x, y, fn * nx, fn * ny + fb * h->uds[u]);
    }
}

// Gravity, hydrodynamics and the explicit part of the spring/damper torques at the current
// kinematics (the half-step position in ufm_bullet_step).
void apply_loads(ufm_bullet *h, const ufm_bullet_input_t *in)
{
    const ufm_arm_params_t &p = h->p;
    for (int b = 0; b < h->nb; ++b) {
        h->lfx[b] = 0.0;
        h->lfy[b] = -h->bm[b] * p.g;
        h->ltz[b] = 0.0;
    }
    for (int e = 0; e < h->N; ++e) {
        const int d = kLinkRoot2 + 1 + e;
        h->mb->addJointTorque(d, -h->k * jp(h, d) - h->cdamp[e] * h->vel_n[d]);
    }
    for (int j = 0; j < 2; ++j)
        if (!in->prescribe[j]) h->mb->addJointTorque(kLinkArm1 + j, in->tau[j]);
    if (in->f_tip[0] != 0.0 || in->f_tip[1] != 0.0) {
        const int tip = h->nb - 1;
        double x, y;
        body_point(h, tip, h->blen[tip], &x, &y, nullptr, nullptr);
        add_point_force(h, tip, x, y, in->f_tip[0], in->f_tip[1]);
    }
    if (p.water) add_morison(h);
    // One call per body: Bullet's sums start from zero and take the terms in the same order.
    for (int b = 0; b < h->nb; ++b) {
        h->mb->addLinkForce(kLinkArm1 + b, btVector3(h->lfx[b], h->lfy[b], 0.0));
        h->mb->addLinkTorque(kLinkArm1 + b, btVector3(0.0, 0.0, h->ltz[b]));
    }
}

// Velocities of the unit midpoints at the end of a step give the next step's lagged
// acceleration (their mean acceleration over the step just taken).
void update_unit_memory(ufm_bullet *h, bool reset)
{
    const double dt = h->o.dt;
    for (int u = 0; u < h->nu; ++u) {
        double x, y, vx, vy;
        body_point(h, h->ubody[u], h->uoff[u], &x, &y, &vx, &vy);
        if (reset) {
            h->uax[u] = h->uay[u] = 0.0;
        } else {
            h->uax[u] = (vx - h->uvx_prev[u]) / dt;
            h->uay[u] = (vy - h->uvy_prev[u]) / dt;
        }
        h->uvx_prev[u] = vx;
        h->uvy_prev[u] = vy;
    }
}

// Adds composite d, taken from its centre to a centre dx, dy nearer the root, into o.
void shift_composite(const ufm_bullet::Composite *d, double dx, double dy, ufm_bullet::Composite *o)
{
    const double Udx = d->Uxx * dx + d->Uxy * dy, Udy = d->Uxy * dx + d->Uyy * dy;
    o->m += d->m;
    o->gx += d->gx + d->m * dx;
    o->gy += d->gy + d->m * dy;
    o->A += d->A + 2.0 * (dx * d->gx + dy * d->gy) + d->m * (dx * dx + dy * dy);
    o->P += d->P + 2.0 * (dx * d->Qx + dy * d->Qy) + dx * Udx + dy * Udy;
    o->Qx += d->Qx + Udx;
    o->Qy += d->Qy + Udy;
    o->Uxx += d->Uxx;
    o->Uxy += d->Uxy;
    o->Uyy += d->Uyy;
}

// The composite of body b and the composite d distal to it (about d's pivot, or none), about
// body b's pivot; the shift of d is the parallel-axis rule, for the added mass as for the mass.
void composite_at(const ufm_bullet *h, int b, const ufm_bullet::Composite *d, double dx, double dy,
                  ufm_bullet::Composite *o)
{
    const double ux = h->ux[b], uy = h->uy[b], m = h->bm[b], c = h->bc[b];
    const double a0 = h->ua0[b], a1 = h->ua1[b], a2 = h->ua2[b];
    *o = {m, m * c * ux, m * c * uy, m * c * c + h->bI[b], a2, a1 * ux, a1 * uy, a0 * ux * ux, a0 * ux * uy,
          a0 * uy * uy};
    if (d) shift_composite(d, dx, dy, o);
}

// Planar mass matrix of the tree (the carrier body included) and, in the implicit added-mass mode,
// the water's added mass M_a along the units' normals, from the current kinematics, by composite
// bodies in O(n^2). A rotational dof k turns about a centre q_k with sign s_k (alpha: r0, -1;
// joint c: its pivot, +1) every body from its own outwards; for k proximal to j the bodies both
// turn are j's, so M_kj = s_k s_j (A_j + (q_j - q_k).g_j), M_x,j = -s_j g_j.y, M_y,j = s_j g_j.x,
// with (m, g, A) the mass, first and second moment of j's composite about q_j; M_a has the same
// form in (P, Q), and its translational block is U = sum a0 u u^T. Dof order as Bullet's: x0, y0,
// alpha (about -Z through r0), then one revolute (+Z) per arm body at its proximal pivot.
void mass_matrix(ufm_bullet *h)
{
    const int n = h->ndof, nb = h->nb;
    double *M = h->M.data(), *Ma = h->Ma.data();
    const bool added = h->p.water && h->o.added_mass == UFM_BULLET_ADDED_MASS_IMPLICIT;
    std::vector<ufm_bullet::Composite> &C = h->comp;  // C[0]: alpha, C[1 + c]: joint c
    composite_at(h, nb - 1, nullptr, 0.0, 0.0, &C[nb]);
    for (int b = nb - 2; b >= 0; --b)
        composite_at(h, b, &C[b + 2], h->px[b + 1] - h->px[b], h->py[b + 1] - h->py[b], &C[b + 1]);
    const double r0x = jp(h, kLinkX), r0y = jp(h, kLinkY);
    C[0] = ufm_bullet::Composite{};
    shift_composite(&C[1], h->px[0] - r0x, h->py[0] - r0y, &C[0]);
    // Rotational dof k's centre: r0 for alpha (k = 0), joint k-1's pivot; its sign.
    auto qx = [&](int k) { return k == 0 ? r0x : h->px[k - 1]; };
    auto qy = [&](int k) { return k == 0 ? r0y : h->py[k - 1]; };
    auto sign = [](int k) { return k == 0 ? -1.0 : 1.0; };
    for (int j = 0; j <= nb; ++j) {
        const int dj = kLinkAlpha + j;
        const double sj = sign(j), qjx = qx(j), qjy = qy(j);
        const ufm_bullet::Composite &Cj = C[j];
        M[kLinkX * n + dj] = -sj * Cj.gy;
        M[kLinkY * n + dj] = sj * Cj.gx;
        if (added) {
            Ma[kLinkX * n + dj] = -sj * Cj.Qy;
            Ma[kLinkY * n + dj] = sj * Cj.Qx;
        }
        for (int k = 0; k <= j; ++k) {
            const double s = sign(k) * sj, dqx = qjx - qx(k), dqy = qjy - qy(k);
            M[(kLinkAlpha + k) * n + dj] = s * (Cj.A + dqx * Cj.gx + dqy * Cj.gy);
            if (added) Ma[(kLinkAlpha + k) * n + dj] = s * (Cj.P + dqx * Cj.Qx + dqy * Cj.Qy);
        }
    }
    M[kLinkX * n + kLinkX] = M[kLinkY * n + kLinkY] = kCarrierMass + C[0].m;
    M[kLinkX * n + kLinkY] = 0.0;
    M[kLinkAlpha * n + kLinkAlpha] += kCarrierInertia;
    if (added) {
        Ma[kLinkX * n + kLinkX] = C[0].Uyy;
        Ma[kLinkX * n + kLinkY] = -C[0].Uxy;
        Ma[kLinkY * n + kLinkY] = C[0].Uxx;
    }
    for (int d = 0; d < n; ++d)
        for (int e = d + 1; e < n; ++e) {
            M[e * n + d] = M[d * n + e];
            if (added) Ma[e * n + d] = Ma[d * n + e];
        }
}

// Solves A x = b in place for symmetric positive definite A (n x n, row-major), by Cholesky.
bool chol_solve(double *A, double *b, int n)
{
    for (int j = 0; j < n; ++j) {
        double s = A[j * n + j];
        for (int k = 0; k < j; ++k) s -= A[j * n + k] * A[j * n + k];
        if (!(s > 0.0)) return false;
        const double ljj = std::sqrt(s);
        A[j * n + j] = ljj;
        for (int i = j + 1; i < n; ++i) {
            double t = A[i * n + j];
            for (int k = 0; k < j; ++k) t -= A[i * n + k] * A[j * n + k];
            A[i * n + j] = t / ljj;
        }
    }
    for (int i = 0; i < n; ++i) {
        double t = b[i];
        for (int k = 0; k < i; ++k) t -= A[i * n + k] * b[k];
        b[i] = t / A[i * n + i];
    }
    for (int i = n - 1; i >= 0; --i) {
        double t = b[i];
        for (int k = i + 1; k < n; ++k) t -= A[k * n + i] * b[k];
        b[i] = t / A[i * n + i];
    }
    return true;
}

void fill_state(const ufm_bullet *hc, ufm_bullet_state_t *st)
{
    const ufm_bullet *h = hc;
    const ufm_arm_params_t &p = h->p;
    std::memset(st, 0, sizeof *st);
    st->t = h->t;
    for (int j = 0; j < 2; ++j) {
        st->theta[j] = jp(h, kLinkArm1 + j);
        st->dtheta[j] = jv(h, kLinkArm1 + j);
        st->tau_joint[j] = h->tau_applied[j];
    }
    st->carrier_force[0] = -h->lambda_car[0];
    st->carrier_force[1] = -h->lambda_car[1];
    st->carrier_torque = -h->lambda_car[2];

    // Deflection normal to the root tangent line, measured from joint 2 (eqs. 15, 18).
    const int r = 1;
    const double jx = h->px[r], jy = h->py[r];
    const double nx = -std::sin(h->phi[r]), ny = std::cos(h->phi[r]);
    const int tip = h->nb - 1;
    double ex, ey;
    body_point(h, tip, h->blen[tip], &ex, &ey, nullptr, nullptr);
    st->tip_deflection = (ex - jx) * nx + (ey - jy) * ny;
    st->ee_inertial[0] = ex;
    st->ee_inertial[1] = ey;

    // q and its rate by the same projection; w' = (v - v_j) . n - omega_r (x - x_j) . u_r, as
    // the normal n turns with the root tangent u_r.
    const double jvx = h->pvx[r], jvy = h->pvy[r], wr = h->om[r], urx = h->ux[r], ury = h->uy[r];
    double rhs[2] = {0.0, 0.0}, rhs_d[2] = {0.0, 0.0};
    for (int i = 0; i < h->npts; ++i) {
        double x, y, vx, vy;
        body_point(h, h->pbody[i], h->poff[i], &x, &y, &vx, &vy);
        const double w = (x - jx) * nx + (y - jy) * ny;
        const double dw = (vx - jvx) * nx + (vy - jvy) * ny - wr * ((x - jx) * urx + (y - jy) * ury);
        for (int m = 0; m < 2; ++m) {
            rhs[m] += h->pw[i] * h->pphi[m][i] * w;
            rhs_d[m] += h->pw[i] * h->pphi[m][i] * dw;
        }
    }
    for (int m = 0; m < 2; ++m) {
        st->q[m] = h->ninv[m][0] * rhs[0] + h->ninv[m][1] * rhs[1];
        st->dq[m] = h->ninv[m][0] * rhs_d[0] + h->ninv[m][1] * rhs_d[1];
    }

    // Task frame: carrier-fixed axes X0 = [cos a, -sin a], Y0 = [sin a, cos a], origin
    // task_y_joint1 below joint 1 along Y0 (SPEC section 3).
    const double a = jp(h, kLinkAlpha);
    const double X0x = std::cos(a), X0y = -std::sin(a), Y0x = std::sin(a), Y0y = std::cos(a);
    const double ox = h->px[0] - h->o.task_y_joint1 * Y0x, oy = h->py[0] - h->o.task_y_joint1 * Y0y;
    st->ee_task[0] = (ex - ox) * X0x + (ey - oy) * X0y;
    st->ee_task[1] = (ex - ox) * Y0x + (ey - oy) * Y0y;

    double ke = 0.0, pe = 0.0, ee = 0.0;
    for (int b = 0; b < h->nb; ++b) {
        ke += 0.5 * h->bm[b] * (h->cvx[b] * h->cvx[b] + h->cvy[b] * h->cvy[b]) +
              0.5 * h->bI[b] * h->om[b] * h->om[b];
        pe += h->bm[b] * p.g * h->cy[b];
    }
    for (int e = 0; e < h->N; ++e) {
        const double q = jp(h, kLinkRoot2 + 1 + e);
        ee += 0.5 * h->k * q * q;
    }
    st->energy_kinetic = ke;
    st->energy_gravity = pe;
    st->energy_elastic = ee;
    st->energy_total = ke + pe + ee;
}

bool params_ok(const ufm_arm_params_t *p)
{
    const double v[] = {p->l0, p->l1, p->l2, p->rho1, p->rho2, p->EI, p->m_tip, p->g,
                        p->zeta[0], p->zeta[1], p->J_hub[0], p->J_hub[1], p->rho_f, p->C_D,
                        p->C_M, p->D, p->A_d};
    for (double x : v)
        if (!is_finite(x)) return false;
    if (p->l0 < 0 || p->l1 <= 0 || p->l2 <= 0 || p->rho1 <= 0 || p->rho2 <= 0 || p->EI <= 0 ||
        p->m_tip < 0 || p->g < 0 || p->D <= 0 || p->J_hub[0] < 0 || p->J_hub[1] < 0)
        return false;
    if (p->zeta[0] < 0 || p->zeta[0] >= 1 || p->zeta[1] < 0 || p->zeta[1] >= 1) return false;
    if (p->water != 0 && p->water != 1) return false;
    if (p->water && (p->rho_f <= 0 || p->C_D < 0 || p->C_M < 0 || p->A_d <= 0 || p->n_units < 1 ||
                     p->n_units > UFM_MAX_UNITS))
        return false;
    return true;
}

bool carrier_ok(const ufm_carrier_t *c)
{
    return is_finite(c->x0) && is_finite(c->y0) && is_finite(c->alpha) && is_finite(c->dx0) &&
           is_finite(c->dy0) && is_finite(c->dalpha);
}

// Assigns the hydrodynamic units: equal divisions of each link's length, loaded at their
// midpoints, each on the body whose arc-length interval holds the midpoint (paper section 5).
void layout_units(ufm_bullet *h)
{
    const int n = h->p.n_units;
    h->nu = h->p.water ? 2 * n : 0;
    if (!h->p.water) return;
    for (int u = 0; u < n; ++u) {
        const double s = (u + 0.5) * h->p.l1 / n;
        h->ubody[u] = 0;
        h->uoff[u] = s;
        h->uds[u] = h->p.l1 / n;
    }
    for (int u = 0; u < n; ++u) {
        const double s = (u + 0.5) * h->p.l2 / n;
        int b = h->nb - 1;
        for (int c = 1; c < h->nb; ++c)
            if (s < h->bstart[c] + h->blen[c]) {
                b = c;
                break;
            }
        h->ubody[n + u] = b;
        h->uoff[n + u] = s - h->bstart[b];
        h->uds[n + u] = h->p.l2 / n;
    }
    const double ma = h->p.rho_f * h->p.C_M * h->p.A_d;
    for (int u = 0; u < h->nu; ++u) {
        const int b = h->ubody[u];
        const double m = ma * h->uds[u], so = h->uoff[u];
        h->ua0[b] += m;
        h->ua1[b] += m * so;
        h->ua2[b] += m * so * so;
    }
}

void layout_modal_projection(ufm_bullet *h)
{
    int n = 0;
    for (int b = 1; b < h->nb; ++b) {
        h->pbody[n] = b;
        h->poff[n] = 0.5 * h->blen[b];
        h->pw[n] = h->p.rho2 * h->blen[b];
        ++n;
    }
    if (h->p.m_tip > 0.0) {
        h->pbody[n] = h->nb - 1;
        h->poff[n] = h->blen[h->nb - 1];
        h->pw[n] = h->p.m_tip;
        ++n;
    }
    h->npts = n;
    double Nm[2][2] = {{0, 0}, {0, 0}};
    for (int i = 0; i < n; ++i) {
        const double xi = (h->bstart[h->pbody[i]] + h->poff[i]) / h->p.l2;
        for (int m = 0; m < 2; ++m) h->pphi[m][i] = ufm::plant::beam_phi(h->bl[m], xi);
        for (int a = 0; a < 2; ++a)
            for (int c = 0; c < 2; ++c) Nm[a][c] += h->pw[i] * h->pphi[a][i] * h->pphi[c][i];
    }
    const double det = Nm[0][0] * Nm[1][1] - Nm[0][1] * Nm[1][0];
    h->ninv[0][0] = Nm[1][1] / det;
    h->ninv[1][1] = Nm[0][0] / det;
    h->ninv[0][1] = -Nm[0][1] / det;
    h->ninv[1][0] = -Nm[1][0] / det;
}

// The end-of-step coordinates: every (single-dof) joint drifted by q += dt qdot, as
// stepPositionsMultiDof does, then the carrier's set to c, without refreshing Bullet's link
// cache: nothing reads it before the next step's first drift rebuilds it from these.
void end_coordinates(ufm_bullet *h, double dt, const ufm_carrier_t &c)
{
    btMultiBody *mb = h->mb;
    for (int i = 0; i < mb->getNumLinks(); ++i) mb->getJointPosMultiDof(i)[0] += dt * h->qd[i];
    mb->getJointPosMultiDof(kLinkX)[0] = c.x0;
    mb->getJointPosMultiDof(kLinkY)[0] = c.y0;
    mb->getJointPosMultiDof(kLinkAlpha)[0] = c.alpha;
}

void set_carrier_coords(ufm_bullet *h, double x, double y, double a)
{
    h->mb->setJointPos(kLinkX, x);
    h->mb->setJointPos(kLinkY, y);
    h->mb->setJointPos(kLinkAlpha, a);
}

int build(ufm_bullet *h, const ufm_bullet_init_t *init)
{
    const ufm_arm_params_t &p = h->p;
    const int N = h->o.n_elements;
    h->N = N;
    h->nb = N + 2;
    h->ndof = 3 + 2 + N;
    h->dx = p.l2 / N;
    h->k = p.EI / h->dx;
    const int nb = h->nb;
    for (auto *v : {&h->bm, &h->bc, &h->blen, &h->bI, &h->bstart, &h->phi, &h->ux, &h->uy, &h->om,
                    &h->px, &h->py, &h->pax, &h->pay,
                    &h->pvx, &h->pvy, &h->cx, &h->cy, &h->cvx, &h->cvy})
        v->assign(nb, 0.0);
    h->cdamp.assign(N, 0.0);
    const int nu_max = 2 * UFM_MAX_UNITS;
    h->ubody.assign(nu_max, 0);
    for (auto *v : {&h->uoff, &h->uds, &h->uax, &h->uay, &h->uvx_prev, &h->uvy_prev})
        v->assign(nu_max, 0.0);
    const int ns_max = h->ndof;
    h->special.assign(ns_max, 0);
    h->M.assign(static_cast<size_t>(h->ndof) * h->ndof, 0.0);
    h->Ma.assign(static_cast<size_t>(h->ndof) * h->ndof, 0.0);
    h->ua0.assign(nb, 0.0);
    h->ua1.assign(nb, 0.0);
    h->ua2.assign(nb, 0.0);
    h->comp.assign(nb + 1, ufm_bullet::Composite{});
    h->lfx.assign(nb, 0.0);
    h->lfy.assign(nb, 0.0);
    h->ltz.assign(nb, 0.0);
    h->dv.assign(h->ndof, 0.0);
    h->A.assign(static_cast<size_t>(ns_max) * ns_max, 0.0);
    h->rhs.assign(ns_max, 0.0);
    h->z.assign(ns_max, 0.0);
    h->vel_n.assign(h->ndof, 0.0);
    h->vel_prev.assign(h->ndof, 0.0);
    h->vel_mid.assign(h->ndof, 0.0);

    // Bodies: thin rods (inertia m l^2/12 about the COM), hub inertias on the driven bodies
    // (they rotate with them), the tip mass on the tip element.
    h->bm[0] = p.rho1 * p.l1;
    h->blen[0] = p.l1;
    h->bc[0] = 0.5 * p.l1;
    h->bI[0] = h->bm[0] * p.l1 * p.l1 / 12.0 + p.J_hub[0];
    double start = 0.0;
    for (int b = 1; b < nb; ++b) {
        const double len = (b == 1 || b == nb - 1) ? 0.5 * h->dx : h->dx;
        const double mr = p.rho2 * len;
        h->blen[b] = len;
        h->bstart[b] = start;
        start += len;
        if (b == nb - 1 && p.m_tip > 0.0) {
            const double M = mr + p.m_tip;
            const double c = (mr * 0.5 * len + p.m_tip * len) / M;
            h->bm[b] = M;
            h->bc[b] = c;
            h->bI[b] = mr * len * len / 12.0 + mr * (0.5 * len - c) * (0.5 * len - c) +
                       p.m_tip * (len - c) * (len - c);
        } else {
            h->bm[b] = mr;
            h->bc[b] = 0.5 * len;
            h->bI[b] = mr * len * len / 12.0;
        }
    }
    h->bI[1] += p.J_hub[1];

    // The tree. Zero-mass virtual carrier links are fine for the articulated-body recursion:
    // their articulated inertia is the arm's.
    const int nlinks = 3 + nb;
    h->mb = new btMultiBody(nlinks, 1.0, btVector3(1, 1, 1), true, false);
    if (!h->mb) return UFM_BULLET_ENOMEM;
    btMultiBody *mb = h->mb;
    const btQuaternion id(0, 0, 0, 1);
    const btVector3 zero(0, 0, 0);
    mb->setupPrismatic(kLinkX, 0.0, zero, -1, id, btVector3(1, 0, 0), zero, zero, true);
    mb->setupPrismatic(kLinkY, 0.0, zero, kLinkX, id, btVector3(0, 1, 0), zero, zero, true);
    // The carrier body needs mass and inertia: with four massless-based coordinates (x0, y0,
    // alpha, theta1) over link 1's three planar freedoms the mass matrix would be singular. Its
    // own inertial force is taken out of the drive forces again (ufm_bullet_step).
    mb->setupRevolute(kLinkAlpha, kCarrierMass, btVector3(kCarrierInertia, kCarrierInertia,
                                                          kCarrierInertia),
                      kLinkY, id, btVector3(0, 0, -1), zero, zero, true);
    for (int b = 0; b < nb; ++b) {
        const double m = h->bm[b];
        const double Iax = axial_inertia(m, p.D);
        const btVector3 inertia(Iax, h->bI[b], h->bI[b]);
        const btVector3 parent_to_pivot =
            b == 0 ? btVector3(0, p.l0, 0) : btVector3(h->blen[b - 1] - h->bc[b - 1], 0, 0);
        mb->setupRevolute(kLinkArm1 + b, m, inertia, kLinkArm1 + b - 1, id, btVector3(0, 0, 1),
                          parent_to_pivot, btVector3(h->bc[b], 0, 0), true);
    }
    mb->finalizeMultiDof();
    h->qd = mb->getJointVelMultiDof(0);
    for (int d = 0; d < mb->getNumLinks(); ++d)
        if (mb->getJointVelMultiDof(d) != h->qd + d) return UFM_BULLET_EINVAL;  // not one dof per link
    // SPEC section 4 pitfalls: default damping 0.04 on every link, velocities clamped at 100.
    mb->setLinearDamping(0.0);
    mb->setAngularDamping(0.0);
    mb->setMaxCoordinateVelocity(1e9);
    mb->setCanSleep(false);
    mb->setBaseWorldTransform(btTransform::getIdentity());

    // Mode shapes (SPEC section 3) for the modal projection.
    const double mu = p.m_tip / (p.rho2 * p.l2);
    if (ufm::plant::beam_roots(mu, UFM_N_MODES, h->bl) != UFM_N_MODES) return UFM_BULLET_EINVAL;
    layout_units(h);
    layout_modal_projection(h);
    h->info.n_elements = N;
    h->info.dx = h->dx;
    h->info.k_spring = h->k;
    for (int i = 0; i < UFM_N_MODES; ++i) {
        h->info.beam_bl[i] = h->bl[i];
        h->info.beam_freq[i] = ufm::plant::beam_freq_hz(h->bl[i], p.EI, p.rho2, p.l2);
    }
    const ufm::plant::ChainBodies chain{N, h->k, h->dx, p.l2, &h->bm, &h->bc, &h->bI, &h->bstart};
    const ufm::plant::ChainDampers d = ufm::plant::design_dampers(chain, p.zeta, &h->cdamp);
    h->beta = d.beta;
    h->gamma = d.gamma;
    for (int i = 0; i < 2; ++i) {
        h->info.chain_freq[i] = d.freq_hz[i];
        h->info.chain_zeta[i] = d.zeta[i];
    }
    h->info.damper_beta = h->beta;
    h->info.damper_gamma = h->gamma;

    // Initial state.
    h->car = init->carrier;
    set_carrier_coords(h, init->carrier.x0, init->carrier.y0, init->carrier.alpha);
    mb->setJointVel(kLinkX, init->carrier.dx0);
    mb->setJointVel(kLinkY, init->carrier.dy0);
    mb->setJointVel(kLinkAlpha, init->carrier.dalpha);
    for (int j = 0; j < 2; ++j) {
        mb->setJointPos(kLinkArm1 + j, init->theta[j]);
        mb->setJointVel(kLinkArm1 + j, init->dtheta[j]);
    }
    // One dry pass so Bullet sizes its scratch arrays here, not in the first step.
    mb->clearForcesAndTorques();
    mb->computeAccelerationsArticulatedBodyAlgorithmMultiDof(0.0, h->scratch_r, h->scratch_v,
                                                             h->scratch_m, false, false, false);
    mb->clearForcesAndTorques();
    kin(h);
    update_unit_memory(h, true);
    return UFM_BULLET_OK;
}

}  // namespace

extern "C" {

const char *ufm_bullet_strerror(int status)
{
    switch (status) {
    case UFM_BULLET_OK: return "ok";
    case UFM_BULLET_EINVAL: return "invalid parameter or option";
    case UFM_BULLET_ENOMEM: return "out of memory";
    case UFM_BULLET_ENONFINITE: return "state became non-finite";
    case UFM_BULLET_ESINGULAR: return "singular constraint or implicit system";
    default: return "unknown status";
    }
}

void ufm_bullet_default_options(ufm_bullet_options_t *opt)
{
    opt->n_elements = 10;
    opt->dt = 1e-4;
    opt->spring_mode = UFM_BULLET_SPRINGS_IMPLICIT;
    opt->added_mass = UFM_BULLET_ADDED_MASS_IMPLICIT;
    opt->task_y_joint1 = 0.6;
    opt->current[0] = opt->current[1] = 0.0;
    opt->current_amp[0] = opt->current_amp[1] = 0.0;
    opt->current_freq = 0.0;
}

int ufm_bullet_create(const ufm_arm_params_t *params, const ufm_bullet_options_t *opt,
                      const ufm_bullet_init_t *init, ufm_bullet_t **out)
{
    if (!out) return UFM_BULLET_EINVAL;
    *out = nullptr;
    if (!params || !opt || !init || !params_ok(params)) return UFM_BULLET_EINVAL;
    if (opt->n_elements < 2 || opt->n_elements > UFM_BULLET_MAX_ELEMENTS || !is_finite(opt->dt) ||
        opt->dt <= 0.0 || opt->dt > 1e-2 || !is_finite(opt->task_y_joint1) ||
        (opt->spring_mode != UFM_BULLET_SPRINGS_IMPLICIT &&
         opt->spring_mode != UFM_BULLET_SPRINGS_EXPLICIT) ||
        (opt->added_mass != UFM_BULLET_ADDED_MASS_IMPLICIT &&
         opt->added_mass != UFM_BULLET_ADDED_MASS_LAGGED))
        return UFM_BULLET_EINVAL;
    for (int i = 0; i < 2; ++i)
        if (!is_finite(opt->current[i]) || !is_finite(opt->current_amp[i])) return UFM_BULLET_EINVAL;
    if (!is_finite(opt->current_freq)) return UFM_BULLET_EINVAL;
    if (!carrier_ok(&init->carrier)) return UFM_BULLET_EINVAL;
    for (int j = 0; j < 2; ++j)
        if (!is_finite(init->theta[j]) || !is_finite(init->dtheta[j])) return UFM_BULLET_EINVAL;
    ufm_bullet *h = nullptr;
    try {
        h = new ufm_bullet();
        h->p = *params;
        h->o = *opt;
        h->current = opt->current[0] != 0.0 || opt->current[1] != 0.0 ||
                     (opt->current_freq != 0.0 && (opt->current_amp[0] != 0.0 || opt->current_amp[1] != 0.0));
        std::memset(&h->info, 0, sizeof h->info);
        const int rc = build(h, init);
        if (rc != UFM_BULLET_OK) {
            ufm_bullet_destroy(h);
            return rc;
        }
    } catch (const std::bad_alloc &) {
        ufm_bullet_destroy(h);
        return UFM_BULLET_ENOMEM;
    }
    *out = h;
    return UFM_BULLET_OK;
}

void ufm_bullet_destroy(ufm_bullet_t *h)
{
    if (!h) return;
    delete h->mb;
    delete h;
}

int ufm_bullet_step(ufm_bullet_t *h, const ufm_bullet_input_t *in)
{
    if (!h || !in) return UFM_BULLET_EINVAL;
    if (h->failed) return UFM_BULLET_ENONFINITE;
    if (!carrier_ok(&in->carrier)) return UFM_BULLET_EINVAL;
    for (int j = 0; j < 2; ++j)
        if (!is_finite(in->tau[j]) || !is_finite(in->rate[j]) || !is_finite(in->f_tip[j])) return UFM_BULLET_EINVAL;
    btMultiBody *mb = h->mb;
    const double dt = h->o.dt;
    const int nd = h->ndof;
    for (int d = 0; d < nd; ++d) h->vel_n[d] = jv(h, d);

    // Drift to the half step. The carrier's coordinates follow the cubic Hermite through the two
    // ends, exact for the polynomial paths of the scenario.
    const ufm_carrier_t &c0 = h->car, &c1 = in->carrier;
    mb->stepPositionsMultiDof(0.5 * dt);
    set_carrier_coords(h, 0.5 * (c0.x0 + c1.x0) + dt / 8.0 * (c0.dx0 - c1.dx0),
                       0.5 * (c0.y0 + c1.y0) + dt / 8.0 * (c0.dy0 - c1.dy0),
                       0.5 * (c0.alpha + c1.alpha) + dt / 8.0 * (c0.dalpha - c1.dalpha));
    // Velocity-dependent loads (Coriolis, drag) at a half-step velocity extrapolated from the
    // last step: with v_n alone the scheme is first order in them and the energy drifts.
    for (int d = 0; d < nd; ++d)
        h->vel_mid[d] = h->have_prev ? 1.5 * h->vel_n[d] - 0.5 * h->vel_prev[d] : h->vel_n[d];
    h->vel_mid[kLinkX] = 0.5 * (c0.dx0 + c1.dx0);
    h->vel_mid[kLinkY] = 0.5 * (c0.dy0 + c1.dy0);
    h->vel_mid[kLinkAlpha] = 0.5 * (c0.dalpha + c1.dalpha);
    for (int j = 0; j < 2; ++j)
        if (in->prescribe[j]) h->vel_mid[kLinkArm1 + j] = 0.5 * (h->vel_n[kLinkArm1 + j] + in->rate[j]);
    for (int d = 0; d < nd; ++d) h->qd[d] = h->vel_mid[d];
    kin(h);

    // Kick with everything explicit, at the half-step position.
    mb->clearForcesAndTorques();
    apply_loads(h, in);
    mb->computeAccelerationsArticulatedBodyAlgorithmMultiDof(dt, h->scratch_r, h->scratch_v,
                                                             h->scratch_m, false, false, false);
    for (int d = 0; d < nd; ++d) h->qd[d] = h->vel_n[d] + (h->qd[d] - h->vel_mid[d]);

    // Correction of the explicit velocity change dv0 = dt M^-1 F (M: mass matrix at the half
    // step). Prescribed dofs (carrier, held/driven joints) have a known velocity change r and an
    // unknown drive force lambda; elastic dofs get the Newmark part of their spring/damper torque,
    // -(k dt/4 + c/2) u with u their velocity change (spring at the mean of the two end positions,
    // damper at the mean velocity; the half-step part is in F already); the water's added mass
    // M_a moves with the arm (implicit mode). Together:
    //   (M + M_a + dt S_e D S_e^T) dv = M dv0 + dt S_c lambda,  S_c^T dv = r,  D = k dt/4 + c/2,
    // solved for the free dofs by Cholesky, then lambda from the prescribed rows.
    mass_matrix(h);
    const int n = nd;
    double *M = h->M.data();
    double known[3 + 2], r[3 + 2 + UFM_BULLET_MAX_ELEMENTS];
    bool fixed[3 + 2 + UFM_BULLET_MAX_ELEMENTS] = {false};
    const double carrier_v1[3] = {c1.dx0, c1.dy0, c1.dalpha};
    for (int d = 0; d < 3; ++d) known[d] = carrier_v1[d];
    for (int j = 0; j < 2; ++j) known[3 + j] = in->rate[j];
    for (int d = 0; d < n; ++d) h->dv[d] = jv(h, d) - h->vel_n[d];  // dv0
    for (int d = 0; d < n; ++d) {  // b = M dv0
        double t = 0.0;
        for (int e = 0; e < n; ++e) t += M[d * n + e] * h->dv[e];
        h->rhs[d] = t;
    }
    if (h->p.water && h->o.added_mass == UFM_BULLET_ADDED_MASS_IMPLICIT)
        for (int i = 0; i < n * n; ++i) M[i] += h->Ma[i];
    for (int d = 0; d < n; ++d) {
        fixed[d] = d < 3 || (d < 5 && in->prescribe[d - 3]);
        r[d] = fixed[d] ? known[d] - h->vel_n[d] : 0.0;
    }
    if (h->o.spring_mode == UFM_BULLET_SPRINGS_IMPLICIT)
        for (int e = 0; e < h->N; ++e) {
            const int d = kLinkRoot2 + 1 + e;
            M[d * n + d] += dt * (h->k * dt / 4.0 + 0.5 * h->cdamp[e]);
        }
    int nf = 0;
    for (int d = 0; d < n; ++d)
        if (!fixed[d]) h->special[nf++] = d;
    double *A = h->A.data(), *z = h->z.data();
    for (int a = 0; a < nf; ++a) {
        const int da = h->special[a];
        double t = h->rhs[da];
        for (int c = 0; c < n; ++c)
            if (fixed[c]) t -= M[da * n + c] * r[c];
        z[a] = t;
        for (int b = 0; b < nf; ++b) A[a * nf + b] = M[da * n + h->special[b]];
    }
    if (!chol_solve(A, z, nf)) {
        h->failed = true;
        return UFM_BULLET_ESINGULAR;
    }
    for (int a = 0; a < nf; ++a) r[h->special[a]] = z[a];  // r now holds dv for every dof
    double lambda[3 + 2];
    for (int c = 0; c < 5; ++c) {
        if (!fixed[c]) continue;
        double t = -h->rhs[c];
        for (int e = 0; e < n; ++e) t += M[c * n + e] * r[e];
        lambda[c] = t / dt;
    }
    for (int d = 0; d < n; ++d) h->qd[d] = fixed[d] ? known[d] : h->vel_n[d] + r[d];
    // Drive force = carrier's own inertial force - the arm's push on it, averaged over the step.
    h->lambda_car[0] = lambda[0] - kCarrierMass * (c1.dx0 - c0.dx0) / dt;
    h->lambda_car[1] = lambda[1] - kCarrierMass * (c1.dy0 - c0.dy0) / dt;
    h->lambda_car[2] = lambda[2] - kCarrierInertia * (c1.dalpha - c0.dalpha) / dt;
    for (int j = 0; j < 2; ++j) h->tau_applied[j] = in->prescribe[j] ? lambda[3 + j] : in->tau[j];

    // Drift to the end of the step with the new velocities.
    end_coordinates(h, 0.5 * dt, c1);
    h->car = c1;
    h->t += dt;
    h->vel_prev.swap(h->vel_n);
    h->have_prev = true;
    // The end-of-step kinematics serve the outputs (computed on demand) and the lagged added
    // mass; the next step computes its own at the half step.
    if (h->p.water && h->o.added_mass == UFM_BULLET_ADDED_MASS_LAGGED) {
        kin(h);
        update_unit_memory(h, false);
        h->kin_current = true;
    } else {
        h->kin_current = false;
    }
    mb->clearForcesAndTorques();

    for (int d = 0; d < nd; ++d)
        if (!is_finite(jp(h, d)) || !is_finite(jv(h, d))) {
            h->failed = true;
            return UFM_BULLET_ENONFINITE;
        }
    return UFM_BULLET_OK;
}

void ufm_bullet_get_state(const ufm_bullet_t *h, ufm_bullet_state_t *st)
{
    // Refreshing the kinematic cache does not change the model's state: logically const.
    ufm_bullet *mh = const_cast<ufm_bullet *>(h);
    if (!mh->kin_current) {
        kin(mh);
        mh->kin_current = true;
    }
    fill_state(h, st);
}

void ufm_bullet_get_info(const ufm_bullet_t *h, ufm_bullet_info_t *info)
{
    *info = h->info;
}

void ufm_bullet_get_chain(const ufm_bullet_t *h, ufm_bullet_chain_t *chain)
{
    std::memset(chain, 0, sizeof *chain);
    chain->n_bodies = h->nb;
    for (int b = 0; b < h->nb; ++b) {
        chain->mass[b] = h->bm[b];
        chain->length[b] = h->blen[b];
        chain->com[b] = h->bc[b];
        chain->inertia[b] = h->bI[b];
        chain->inertia_axial[b] = axial_inertia(h->bm[b], h->p.D);
    }
    chain->k_spring = h->k;
    for (int e = 0; e < h->N; ++e) chain->damper[e] = h->cdamp[e];
    chain->l0 = h->p.l0;
}

int ufm_bullet_get_elastic(const ufm_bullet_t *h, double *angle, double *rate, int n)
{
    if (!h || n < h->N) return UFM_BULLET_EINVAL;
    for (int e = 0; e < h->N; ++e) {
        if (angle) angle[e] = jp(h, kLinkRoot2 + 1 + e);
        if (rate) rate[e] = jv(h, kLinkRoot2 + 1 + e);
    }
    return UFM_BULLET_OK;
}

int ufm_bullet_set_elastic(ufm_bullet_t *h, const double *angle, const double *rate, int n)
{
    if (!h || !angle || n != h->N) return UFM_BULLET_EINVAL;
    for (int e = 0; e < n; ++e)
        if (!is_finite(angle[e]) || (rate && !is_finite(rate[e]))) return UFM_BULLET_EINVAL;
    for (int e = 0; e < n; ++e) {
        h->mb->setJointPos(kLinkRoot2 + 1 + e, angle[e]);
        h->mb->setJointVel(kLinkRoot2 + 1 + e, rate ? rate[e] : 0.0);
    }
    kin(h);
    update_unit_memory(h, true);
    h->have_prev = false;
    return UFM_BULLET_OK;
}

int ufm_bullet_set_static_deflection(ufm_bullet_t *h)
{
    if (!h) return UFM_BULLET_EINVAL;
    const ufm_arm_params_t &p = h->p;
    for (int e = 0; e < h->N; ++e) h->mb->setJointVel(kLinkRoot2 + 1 + e, 0.0);
    // Fixed point k q_j = moment about spring j of the loads outboard of it; the loads barely
    // move with a deflection of 1e-4, so it converges in a few sweeps.
    for (int it = 0; it < 50; ++it) {
        kin(h);
        double change = 0.0;
        for (int e = 0; e < h->N; ++e) {
            const int b0 = e + 2;  // first body outboard of spring e
            const double ox = h->px[b0], oy = h->py[b0];
            double M = 0.0;
            for (int b = b0; b < h->nb; ++b)
                M += cross2(h->cx[b] - ox, h->cy[b] - oy, 0.0, -h->bm[b] * p.g);
            for (int u = 0; u < h->nu; ++u) {
                if (h->ubody[u] < b0) continue;
                double x, y;
                body_point(h, h->ubody[u], h->uoff[u], &x, &y, nullptr, nullptr);
                M += cross2(x - ox, y - oy, 0.0, p.rho_f * p.g * p.A_d * h->uds[u]);
            }
            const double q = M / h->k;
            change = std::max(change, std::fabs(q - jp(h, kLinkRoot2 + 1 + e)));
            h->mb->setJointPos(kLinkRoot2 + 1 + e, q);
        }
        if (change < 1e-15) break;
    }
    kin(h);
    update_unit_memory(h, true);
    h->have_prev = false;
    return UFM_BULLET_OK;
}

int ufm_bullet_add_tip_mass(ufm_bullet_t *h, double dm)
{
    if (!h || !is_finite(dm) || dm <= 0.0) return UFM_BULLET_EINVAL;
    if (h->failed) return UFM_BULLET_ENONFINITE;
    // The tip element's composite with dm at its far end (s = len): centre, parallel axes.
    const int b = h->nb - 1;
    const double M = h->bm[b], c = h->bc[b], len = h->blen[b], M1 = M + dm;
    const double c1 = (M * c + dm * len) / M1;
    h->bI[b] += M * (c - c1) * (c - c1) + dm * (len - c1) * (len - c1);
    h->bm[b] = M1;
    h->bc[b] = c1;
    h->p.m_tip += dm;
    // Bullet's link: mass, inertia, pivot-to-COM vector and the axis's linear part u x d that
    // depends on it (as setupRevolute sets them); the next drift refreshes the link cache.
    btMultibodyLink &l = h->mb->getLink(kLinkArm1 + b);
    l.m_mass = M1;
    l.m_inertiaLocal = btVector3(axial_inertia(M1, h->p.D), h->bI[b], h->bI[b]);
    l.m_dVector = btVector3(c1, 0, 0);
    l.setAxisBottom(0, l.getAxisTop(0).cross(l.m_dVector));
    h->kin_current = false;
    return UFM_BULLET_OK;
}

void ufm_bullet_joint_rates(const ufm_bullet_t *h, double dtheta[2])
{
    for (int j = 0; j < 2; ++j) dtheta[j] = jv(h, kLinkArm1 + j);
}

int ufm_bullet_curvature(const ufm_bullet_t *h, double x, double *kappa, double *strain)
{
    if (!h || !is_finite(x) || x < 0.0 || x > h->p.l2) return UFM_BULLET_EINVAL;
    // Spring j carries the moment k q_j = EI q_j/dx, i.e. the curvature q_j/dx at x_j.
    double f = x / h->dx - 0.5;
    int j = static_cast<int>(std::floor(f));
    if (j < 0) j = 0;
    if (j > h->N - 2) j = h->N - 2;
    f -= j;
    const double k0 = jp(h, kLinkRoot2 + 1 + j) / h->dx, k1 = jp(h, kLinkRoot2 + 2 + j) / h->dx;
    const double kap = k0 + f * (k1 - k0);
    if (kappa) *kappa = kap;
    if (strain) *strain = kap * 0.5 * h->p.D;
    return UFM_BULLET_OK;
}

double ufm_bullet_mode_shape(const ufm_bullet_t *h, int i, double x)
{
    if (!h || i < 0 || i >= UFM_N_MODES) return NAN;
    return ufm::plant::beam_phi(h->bl[i], x / h->p.l2);
}

}  // extern "C"
