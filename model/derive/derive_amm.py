#!/usr/bin/env python3
"""Symbolic Lagrange derivation of the AMM model, eq. (19) of Huang et al. 2024, and C code for it.

One derivation serves both the plant (full AMM model) and the controller (slow terms at q = 0).

Generalized coordinates (theta1, theta2, q1, q2); the carrier pose (x0, y0, alpha) is prescribed as
a function of time. Frames and signs follow model/include/ufm/params.h (paper eqs. 9-15):
  Y0 = [sin a, cos a], joint 1 at r0 + l0 Y0                                (eq. 12, beta = 0)
  e1 = [cos(psi1), sin(psi1)],   psi1 = th1 - a                             (eq. 9)
  e2 = [cos(psi2), sin(psi2)], n2 = [-sin psi2, cos psi2], psi2 = th1+th2-a (eqs. 10, 11)
  r1 = J1 + x e1,  r2 = J1 + l1 e1 + x e2 + w n2,  w = sum phi_i(x) q_i     (eqs. 14, 15, 18)
Kinetic energy eq. (16) plus hub inertias 1/2 J1 (th1d - ad)^2 + 1/2 J2 (th1d + th2d - ad)^2;
potential eq. (17) with gravity along -Y, strain energy 1/2 q^T K q (K_ij = EI int phi_i'' phi_j'').

Spatial integrals over link 2 are replaced by modal-integral constants, so every parameter stays a
run-time value: the kinetic energy density is a polynomial of degree 2 in (x, phi_1(x), phi_2(x)),
and each monomial maps to one constant (int 1, int x, int x^2, int phi_i, int x phi_i,
int phi_i phi_j). The tip mass takes the values at x = l2 (phi_i(l2), normally 1).

Outputs (model/generated/, or the directory given as argv[1]):
  ufm_amm_gen.h, ufm_amm_gen.c with
    ufm_gen_mass    4x4 mass matrix M(theta, q)                     (eq. 19, A1-A10)
    ufm_gen_bias    h = [C_r; K q + C_f], M qdd + h = [tau; 0] + Q    (eq. 19, A11-A16)
    ufm_gen_energy  T and U (carrier motion included in T)
    ufm_gen_tip     end-effector position and velocity, inertial and carrier-fixed task frame
    ufm_gen_unit1   normal velocity, its Jacobian, the velocity-product part of the normal
                    acceleration and the Y-position Jacobian at a point of link 1 (Morison units)
    ufm_gen_unit2   the same at a point of link 2, on the deformed normal (eqs. 24, 26)

Checks inside this script: the hand-projected link-frame velocities equal the raw vector products,
the task-frame tip position equals the projection on the carrier axes, E = M qdd + h exactly, and M
does not depend on the carrier. Against the paper's appendix (numerically, tests/model/
test_model_appendix.c): A1-A4, A6-A10, A14, A15, A16 confirmed; A5 only in its legible tip part;
A13 at q = 0, qdot = 0 without its alphadot theta1dot term (which Lagrange does not give); the
gravity terms of A13-A16 carry the opposite sign to eq. (17) with g along -Y, and ours is kept.

Run:  .venv/bin/python model/derive/derive_amm.py [outdir]   (about 10 s)
The output is deterministic (PYTHONHASHSEED is pinned by re-exec); tests/model compares a fresh
run with the committed files byte for byte. Never edit the generated files by hand.
"""
import os
import sys

if os.environ.get("PYTHONHASHSEED") != "0":
    os.environ["PYTHONHASHSEED"] = "0"
    os.execv(sys.executable, [sys.executable] + sys.argv)

import random  # noqa: E402

import sympy as sp  # noqa: E402
from sympy.printing.c import C99CodePrinter  # noqa: E402

NM = 2  # UFM_N_MODES
t = sp.Symbol("t")

# ---- constants (run-time values, unpacked from ufm_gen_const_t) ----
l0, l1, l2, rho1, rho2, m, g, J1, J2 = sp.symbols("l0 l1 l2 rho1 rho2 m g J1 J2", real=True)
Iphi = [sp.Symbol(f"Iphi{i}") for i in range(NM)]           # int_0^l2 phi_i dx
Ixphi = [sp.Symbol(f"Ixphi{i}") for i in range(NM)]         # int_0^l2 x phi_i dx
Ipp = [[sp.Symbol(f"Ipp{min(i, j)}{max(i, j)}") for j in range(NM)] for i in range(NM)]
phiL = [sp.Symbol(f"phiL{i}") for i in range(NM)]           # phi_i(l2)
Kq = [[sp.Symbol(f"K{min(i, j)}{max(i, j)}") for j in range(NM)] for i in range(NM)]
CONSTS = [l0, l1, l2, rho1, rho2, m, g, J1, J2] + Iphi + Ixphi + [Ipp[0][0], Ipp[0][1], Ipp[1][1]] \
    + phiL + [Kq[0][0], Kq[0][1], Kq[1][1]]

# ---- time functions ----
th1, th2 = sp.Function("th1")(t), sp.Function("th2")(t)
qf = [sp.Function(f"q{i}")(t) for i in range(NM)]
x0, y0, al = sp.Function("x0")(t), sp.Function("y0")(t), sp.Function("al")(t)
coords = [th1, th2] + qf

# plain symbols for code generation
X = sp.symbols("th1 th2 q0 q1", real=True)
V = sp.symbols("dth1 dth2 dq0 dq1", real=True)
A = sp.symbols("ddth1 ddth2 ddq0 ddq1", real=True)
CAR = sp.symbols("x0 y0 al dx0 dy0 dal ddx0 ddy0 ddal", real=True)


def d(e):
    return sp.diff(e, t)


def to_symbols(e):
    """Replace time functions and their derivatives by plain symbols (second derivatives first).
    xreplace swaps exact subtrees, which is all this needs: subs' algebraic matching took half
    the derivation's time for the same result."""
    rep = {}
    for f, s0, s1, s2 in zip(coords, X, V, A):
        rep[sp.Derivative(f, (t, 2))] = s2
    rep[sp.Derivative(x0, (t, 2))] = CAR[6]
    rep[sp.Derivative(y0, (t, 2))] = CAR[7]
    rep[sp.Derivative(al, (t, 2))] = CAR[8]
    e = e.xreplace(rep)
    rep = {}
    for f, s1 in zip(coords, V):
        rep[sp.Derivative(f, t)] = s1
    rep[sp.Derivative(x0, t)] = CAR[3]
    rep[sp.Derivative(y0, t)] = CAR[4]
    rep[sp.Derivative(al, t)] = CAR[5]
    e = e.xreplace(rep)
    rep = {f: s for f, s in zip(coords, X)}
    rep.update({x0: CAR[0], y0: CAR[1], al: CAR[2]})
    return e.xreplace(rep)


# ---- kinematics (projected on the link frames; checked against raw vectors below) ----
psi1 = th1 - al
psi2 = th1 + th2 - al
w1 = d(psi1)                      # absolute angular rate of link 1 (alpha clockwise positive)
w2 = d(psi2)                      # of link 2's root frame
J1pos = sp.Matrix([x0 + l0 * sp.sin(al), y0 + l0 * sp.cos(al)])   # eq. (12)
vJ1 = J1pos.diff(t)
e1 = sp.Matrix([sp.cos(psi1), sp.sin(psi1)])
n1 = sp.Matrix([-sp.sin(psi1), sp.cos(psi1)])
e2 = sp.Matrix([sp.cos(psi2), sp.sin(psi2)])
n2 = sp.Matrix([-sp.sin(psi2), sp.cos(psi2)])

# joint-1 velocity on the link frames: l0 adot (cos a cos psi - sin a sin psi) = l0 adot cos(psi + a)
vJ1_e1 = d(x0) * sp.cos(psi1) + d(y0) * sp.sin(psi1) + l0 * d(al) * sp.cos(th1)
vJ1_n1 = -d(x0) * sp.sin(psi1) + d(y0) * sp.cos(psi1) - l0 * d(al) * sp.sin(th1)
vJ1_e2 = d(x0) * sp.cos(psi2) + d(y0) * sp.sin(psi2) + l0 * d(al) * sp.cos(th1 + th2)
vJ1_n2 = -d(x0) * sp.sin(psi2) + d(y0) * sp.cos(psi2) - l0 * d(al) * sp.sin(th1 + th2)
vJ1_sq = d(x0) ** 2 + d(y0) ** 2 + l0 ** 2 * d(al) ** 2 \
    + 2 * l0 * d(al) * (d(x0) * sp.cos(al) - d(y0) * sp.sin(al))
# joint 2: vJ2 = vJ1 + l1 w1 n1, with n1.e2 = sin th2, n1.n2 = cos th2
u2 = vJ1_e2 + l1 * w1 * sp.sin(th2)     # vJ2 . e2
v2 = vJ1_n2 + l1 * w1 * sp.cos(th2)     # vJ2 . n2

xs = sp.Symbol("xs", real=True)         # position along a link [m]
P = [sp.Symbol(f"P{i}", real=True) for i in range(NM)]    # phi_i(xs)
DP = [sp.Symbol(f"DP{i}", real=True) for i in range(NM)]  # phi_i'(xs)
wP = sum(P[i] * qf[i] for i in range(NM))
wPd = sum(P[i] * d(qf[i]) for i in range(NM))


def _check_projections():
    """The hand-projected forms equal the raw vector products (random numeric states)."""
    rnd = random.Random(7)
    checks = [
        (vJ1_e1, (vJ1.T * e1)[0]), (vJ1_n1, (vJ1.T * n1)[0]),
        (vJ1_e2, (vJ1.T * e2)[0]), (vJ1_n2, (vJ1.T * n2)[0]), (vJ1_sq, (vJ1.T * vJ1)[0]),
        (u2, ((vJ1 + l1 * w1 * n1).T * e2)[0]), (v2, ((vJ1 + l1 * w1 * n1).T * n2)[0]),
    ]
    for _ in range(3):
        vals = {s: rnd.uniform(-2, 2) for s in list(X) + list(V) + list(CAR) + [l0, l1]}
        for a_, b_ in checks:
            diff = to_symbols(a_ - b_).subs(vals)
            assert abs(float(diff)) < 1e-12, (a_, diff)


_check_projections()

# ---- kinetic energy, eq. (16) + hubs ----
T1 = rho1 / 2 * (l1 * vJ1_sq + l1 ** 2 * w1 * vJ1_n1 + l1 ** 3 / 3 * w1 ** 2)   # int_0^l1 |v|^2
# link 2 point: rdot = (u2 - w w2) e2 + (v2 + x w2 + wdot) n2
dens2 = sp.expand((u2 - wP * w2) ** 2 + (v2 + xs * w2 + wPd) ** 2)


def integrate_link2(expr):
    """int_0^l2 of a polynomial in (xs, P_i) of total degree <= 2, through the modal constants."""
    poly = sp.Poly(expr, xs, *P)
    out = 0
    for mon, coeff in poly.terms():
        a_, pows = mon[0], mon[1:]
        deg = sum(pows)
        if deg == 0:
            c = l2 ** (a_ + 1) / (a_ + 1)
        elif deg == 1 and a_ <= 1:
            i = pows.index(1)
            c = Iphi[i] if a_ == 0 else Ixphi[i]
        elif deg == 2 and a_ == 0:
            idx = [i for i in range(NM) for _ in range(pows[i])]
            c = Ipp[idx[0]][idx[1]]
        else:
            raise ValueError(f"monomial {mon} has no modal constant")
        out += coeff * c
    return out


T2 = rho2 / 2 * integrate_link2(dens2)
Ttip = m / 2 * dens2.subs({xs: l2, **{P[i]: phiL[i] for i in range(NM)}})
Thub = J1 / 2 * w1 ** 2 + J2 / 2 * w2 ** 2
T = T1 + T2 + Ttip + Thub

# ---- potential energy, eq. (17), gravity along -Y ----
y1 = J1pos[1] + xs * sp.sin(psi1)
y2 = J1pos[1] + l1 * sp.sin(psi1) + xs * sp.sin(psi2) + wP * sp.cos(psi2)
Ug = g * (rho1 * sp.integrate(sp.expand(y1), (xs, 0, l1))
          + rho2 * integrate_link2(sp.expand(y2))
          + m * y2.subs({xs: l2, **{P[i]: phiL[i] for i in range(NM)}}))
Us = sum(Kq[i][j] * qf[i] * qf[j] for i in range(NM) for j in range(NM)) / 2
U = Ug + Us

def trig_reduce(e):
    """sin(z)^2 -> 1 - cos(z)^2 for every argument z, then expand (a polynomial identity)."""
    e = sp.expand(e)
    for s_ in sorted(e.atoms(sp.sin), key=sp.default_sort_key):
        e = sp.expand(e.subs(s_ ** 2, 1 - sp.cos(s_.args[0]) ** 2))
    return e


# ---- Lagrange equations: E_i = d/dt dT/dqd_i - dT/dq_i + dU/dq_i ----
Ts = trig_reduce(to_symbols(T))
Us_ = trig_reduce(to_symbols(U))
Mmat = sp.zeros(4, 4)
for i in range(4):
    for j in range(i, 4):
        Mmat[i, j] = trig_reduce(sp.diff(Ts, V[i], V[j]))
        Mmat[j, i] = Mmat[i, j]
E = []
for i, c in enumerate(coords):
    dTdqd = sp.diff(T, d(c))
    e = d(dTdqd) - sp.diff(T, c) + sp.diff(U, c)
    E.append(trig_reduce(to_symbols(e)))
hvec = [trig_reduce(E[i].subs({a_: 0 for a_ in A})) for i in range(4)]
def total_dt(e):
    """Total time derivative of an expression in plain symbols (chain rule over the coordinates,
    their rates and the carrier pose and rates)."""
    out = sum(sp.diff(e, X[j]) * V[j] + sp.diff(e, V[j]) * A[j] for j in range(4))
    for k in range(3):
        out += sp.diff(e, CAR[k]) * CAR[3 + k] + sp.diff(e, CAR[3 + k]) * CAR[6 + k]
    return out


# cross-check: the same equations by the chain rule on the trig-reduced energies in plain symbols
for i in range(4):
    e_chain = total_dt(sp.diff(Ts, V[i])) - sp.diff(Ts, X[i]) + sp.diff(Us_, X[i])
    assert trig_reduce(e_chain - E[i]) == 0, f"row {i}: chain rule and d/dt disagree"
for i in range(4):  # consistency: E = M qdd + h exactly
    r = trig_reduce(E[i] - hvec[i] - sum(Mmat[i, j] * A[j] for j in range(4)))
    assert r == 0, f"row {i}: E is not affine in qdd"
# M does not depend on the carrier (the paper: inertia as the fixed-base arm)
for e in Mmat:
    assert not (e.free_symbols & set(CAR)), "M depends on the carrier"

def grouped(e):
    """e as a sum over monomials of the rates and carrier derivatives, each with its coefficient
    (a function of the configuration): halves the operations of the bias code after cse."""
    gens = list(V) + list(CAR[3:9])
    out = 0
    for mon, coeff in sp.Poly(e, *gens).terms():
        out += sp.factor_terms(coeff) * sp.Mul(*[g_ ** k_ for g_, k_ in zip(gens, mon)])
    return out


# ---- end effector (tip of link 2 including w(l2)) ----
wL = sum(phiL[i] * qf[i] for i in range(NM))
ptip = J1pos + l1 * e1 + l2 * e2 + wL * n2
vtip = ptip.diff(t)
ty = sp.Symbol("ty", real=True)  # joint 1 height over the task origin along Y0 [m]
c1, s1 = sp.cos(th1), sp.sin(th1)
c12, s12 = sp.cos(th1 + th2), sp.sin(th1 + th2)
ptask = sp.Matrix([l1 * c1 + l2 * c12 - wL * s12, ty + l1 * s1 + l2 * s12 + wL * c12])
vtask = ptask.diff(t)


def _check_task():
    X0v = sp.Matrix([sp.cos(al), -sp.sin(al)])
    Y0v = sp.Matrix([sp.sin(al), sp.cos(al)])
    o = J1pos - ty * Y0v
    raw = sp.Matrix([((ptip - o).T * X0v)[0], ((ptip - o).T * Y0v)[0]])
    rnd = random.Random(11)
    vals = {s: rnd.uniform(-2, 2) for s in list(X) + list(CAR) + [l0, l1, l2, ty] + phiL}
    for k in range(2):
        assert abs(float(to_symbols(raw[k] - ptask[k]).subs(vals))) < 1e-12


_check_task()

# ---- Morison units: normal velocity, Jacobian, velocity-product part of normal acceleration ----
# link 1: v = vJ1 + x w1 n1, a = d(v.e1)/dt e1 ... projected: a.n1 = d(v.n1)/dt + w1 (v.e1)
v1n = vJ1_n1 + xs * w1
v1e = vJ1_e1
a1n = d(v1n) + w1 * v1e
# link 2: v.e2 = u2 - w w2, v.n2 = v2 + x w2 + wdot; deformed normal (n2 - w' e2)/s, s = sqrt(1+w'^2)
wPx = sum(DP[i] * qf[i] for i in range(NM))   # w'(xs)
v2e = u2 - wP * w2
v2n = v2 + xs * w2 + wPd
a2e = d(v2e) - w2 * v2n
a2n = d(v2n) + w2 * v2e
sdef = sp.sqrt(1 + wPx ** 2)
vn2 = (v2n - wPx * v2e) / sdef
an2 = (a2n - wPx * a2e) / sdef
y1u = y1
y2u = y2


def unit_terms(vn, an, yu):
    vn_s = to_symbols(vn)
    an_s = to_symbols(an).subs({a_: 0 for a_ in A})
    Jn = [sp.diff(vn_s, V[j]) for j in range(4)]
    Jy = [sp.diff(to_symbols(yu), X[j]) for j in range(4)]
    return vn_s, Jn, an_s, Jy


U1 = unit_terms(v1n, a1n, y1u)
U2 = unit_terms(vn2, an2, y2u)


# ---- C printing ----
class Printer(C99CodePrinter):
    """Integer powers as products (no pow() of possibly negative bases), halves as sqrt."""

    def _print_Pow(self, expr):
        b, e = expr.base, expr.exp
        if e.is_Integer and 1 < abs(int(e)) <= 6:
            prod = "*".join([self.parenthesize(b, 100)] * abs(int(e)))
            return f"({prod})" if e > 0 else f"(1.0/({prod}))"
        if e == sp.Rational(1, 2):
            return f"sqrt({self._print(b)})"
        if e == -sp.Rational(1, 2):
            return f"(1.0/sqrt({self._print(b)}))"
        if e == -1:
            return f"(1.0/{self.parenthesize(b, 100)})"
        raise ValueError(f"unexpected power {expr}")

    def _print_Rational(self, expr):
        return f"({expr.p}.0/{expr.q}.0)"


PR = Printer()

CONST_DECL = ["l0", "l1", "l2", "rho1", "rho2", "m", "g", "J1", "J2"]
UNPACK_K = "\n".join(
    [f"    const double {n} = k->{n};" for n in CONST_DECL]
    + [f"    const double Iphi{i} = k->Iphi[{i}];" for i in range(NM)]
    + [f"    const double Ixphi{i} = k->Ixphi[{i}];" for i in range(NM)]
    + [f"    const double Ipp{i}{j} = k->Ipp[{i}][{j}];" for i in range(NM) for j in range(i, NM)]
    + [f"    const double phiL{i} = k->phiL[{i}];" for i in range(NM)]
    + [f"    const double K{i}{j} = k->K[{i}][{j}];" for i in range(NM) for j in range(i, NM)])
UNPACK_X = "\n".join(f"    const double {s} = x[{i}];" for i, s in enumerate(X))
UNPACK_V = "\n".join(f"    const double {s} = v[{i}];" for i, s in enumerate(V))
CAR_FIELDS = ["x0", "y0", "alpha", "dx0", "dy0", "dalpha", "ddx0", "ddy0", "ddalpha"]
UNPACK_C = "\n".join(f"    const double {s} = c->{f};" for s, f in zip(CAR, CAR_FIELDS))


TH1, TH2, AL = X[0], X[1], CAR[2]


def trig_symbols(exprs):
    """Replaces sin/cos of integer combinations of (th1, th2, alpha) by symbols computed from
    three sin/cos pairs with the addition formulas (libm calls dominate the cost otherwise).
    Returns (substituted exprs, prologue lines, symbols defined by the prologue)."""
    atoms = set()
    for e in exprs:
        atoms |= sp.sympify(e).atoms(sp.sin, sp.cos)
    args = sorted({a.args[0] for a in atoms}, key=sp.default_sort_key)
    lines, defined, rep = [], {}, {}
    bases = [(TH1, "th1"), (TH2, "th2"), (AL, "al")]

    def base(i):
        sym, nm = bases[i]
        if nm not in defined:
            lines.append(f"    const double s_{nm} = sin({nm});")
            lines.append(f"    const double c_{nm} = cos({nm});")
            defined[nm] = (sp.Symbol(f"s_{nm}"), sp.Symbol(f"c_{nm}"))
        return defined[nm]

    for a in args:
        co = [int(a.coeff(b[0])) for b in bases]
        assert sp.expand(a - sum(c_ * b[0] for c_, b in zip(co, bases))) == 0, a
        assert all(abs(c_) <= 1 for c_ in co), a
        name, cur = "", None
        for i, c_ in enumerate(co):
            if c_ == 0:
                continue
            sb, cb = base(i)
            if c_ < 0:
                sb = -sb
            part = ("m" if c_ < 0 else "") + bases[i][1]
            if cur is None:
                name, cur = part, (sb, cb)
                continue
            name = name + "_" + part
            if name not in defined:
                s0, c0 = cur
                lines.append(f"    const double s_{name} = {PR.doprint(s0 * cb + c0 * sb)};")
                lines.append(f"    const double c_{name} = {PR.doprint(c0 * cb - s0 * sb)};")
                defined[name] = (sp.Symbol(f"s_{name}"), sp.Symbol(f"c_{name}"))
            cur = defined[name]
        rep[sp.sin(a)] = cur[0]
        rep[sp.cos(a)] = cur[1]
    out = [sp.sympify(e).xreplace(rep) for e in exprs]
    inputs = {b[0] for b in bases if b[1] in defined}
    return out, lines, inputs


def unpack_lines(unpack, used):
    lines = []
    for block in unpack:
        for ln in block.split("\n"):
            name = ln.split("=")[0].split()[-1]
            if sp.Symbol(name) in used or sp.Symbol(name, real=True) in used:
                lines.append(ln)
    return lines


def dead_code(lines):
    """Drops 'const double NAME = ...;' lines whose NAME nobody reads (trig pairs, unpacking)."""
    import re
    decl = re.compile(r"^\s*const double (\w+) = ")
    changed = True
    while changed:
        changed = False
        text = "\n".join(lines)
        keep = []
        for ln in lines:
            mt = decl.match(ln)
            if mt and len(re.findall(r"\b%s\b" % mt.group(1), text)) == 1:
                changed = True
                continue
            keep.append(ln)
        lines = keep
    return lines


def body(outputs, targets, unpack):
    """C statements for outputs (list of expr) assigned to targets (list of C lvalues)."""
    outputs, tlines, tin = trig_symbols(outputs)
    repl, red = sp.cse(outputs, symbols=sp.numbered_symbols("t_"), optimizations="basic",
                       order="canonical")
    used = set().union(*[sp.sympify(o).free_symbols for o in red])
    for _, e in repl:
        used |= e.free_symbols
    used |= tin  # trig prologue inputs
    lines = unpack_lines(unpack, used) + tlines
    for s_, e in repl:
        lines.append(f"    const double {s_} = {PR.doprint(e)};")
    for tgt, e in zip(targets, red):
        lines.append(f"    {tgt} = {PR.doprint(e)};")
    return "\n".join(dead_code(lines))


def body_split(outputs, targets, unpack, unit_syms):
    """Splits the code of a per-unit quantity into a per-evaluation part (everything that does not
    depend on the unit's position: state, carrier, trig) and a cheap per-unit part.
    Returns (pre body, unit body, number of precomputed values)."""
    outputs, tlines, tin = trig_symbols(outputs)
    repl, red = sp.cse(outputs, symbols=sp.numbered_symbols("t_"), optimizations="basic",
                       order="canonical")
    unitdep = set(unit_syms)
    static, dyn = [], []
    for s_, e in repl:
        if e.free_symbols & unitdep:
            unitdep.add(s_)
            dyn.append((s_, e))
        else:
            static.append((s_, e))
    need = set()
    for _, e in dyn:
        need |= e.free_symbols
    for e in red:
        need |= sp.sympify(e).free_symbols
    imports = sorted(need - unitdep, key=lambda z: z.name)
    used = set(imports)
    for _, e in static:
        used |= e.free_symbols
    used |= tin
    pre = unpack_lines(unpack, used) + tlines
    for s_, e in static:
        pre.append(f"    const double {s_} = {PR.doprint(e)};")
    for j, z in enumerate(imports):
        pre.append(f"    pre[{j}] = {z.name};")
    unit = [f"    const double {z.name} = pre[{j}];" for j, z in enumerate(imports)]
    for s_, e in dyn:
        unit.append(f"    const double {s_} = {PR.doprint(e)};")
    for tgt, e in zip(targets, red):
        unit.append(f"    {tgt} = {PR.doprint(e)};")
    return "\n".join(dead_code(pre)), "\n".join(dead_code(unit)), len(imports)


def main():
    outdir = sys.argv[1] if len(sys.argv) > 1 else os.path.join(
        os.path.dirname(os.path.abspath(__file__)), "..", "generated")
    os.makedirs(outdir, exist_ok=True)
    ptip_s = [to_symbols(e) for e in ptip]
    vtip_s = [to_symbols(e) for e in vtip]
    ptask_s = [to_symbols(e) for e in ptask]
    vtask_s = [to_symbols(e) for e in vtask]
    funcs = []
    M_out = [Mmat[i, j] for i in range(4) for j in range(4)]
    funcs.append((
        "void ufm_gen_mass(const ufm_gen_const_t *k, const double x[4], double M[16])",
        body(M_out, [f"M[{i}]" for i in range(16)], [UNPACK_K, UNPACK_X])))
    funcs.append((
        "void ufm_gen_bias(const ufm_gen_const_t *k, const double x[4], const double v[4],\n"
        "                  const ufm_carrier_t *c, double h[4])",
        body([grouped(h_) for h_ in hvec], [f"h[{i}]" for i in range(4)],
             [UNPACK_K, UNPACK_X, UNPACK_V, UNPACK_C])))
    funcs.append((
        "void ufm_gen_energy(const ufm_gen_const_t *k, const double x[4], const double v[4],\n"
        "                    const ufm_carrier_t *c, double *T, double *U)",
        body([Ts, Us_], ["*T", "*U"], [UNPACK_K, UNPACK_X, UNPACK_V, UNPACK_C])))
    funcs.append((
        "void ufm_gen_tip(const ufm_gen_const_t *k, const double x[4], const double v[4],\n"
        "                 const ufm_carrier_t *c, double ty, double p[2], double pd[2],\n"
        "                 double pt[2], double ptd[2])",
        body(ptip_s + vtip_s + ptask_s + vtask_s,
             ["p[0]", "p[1]", "pd[0]", "pd[1]", "pt[0]", "pt[1]", "ptd[0]", "ptd[1]"],
             [UNPACK_K, UNPACK_X, UNPACK_V, UNPACK_C])))
    vn, Jn, bn, Jy = U1
    pre1, un1, n1 = body_split(
        [vn, bn] + Jn + Jy,
        ["u->vn", "u->bn"] + [f"u->Jn[{j}]" for j in range(4)] + [f"u->Jy[{j}]" for j in range(4)],
        [UNPACK_K, UNPACK_X, UNPACK_V, UNPACK_C], [xs])
    funcs.append((
        "void ufm_gen_unit1_pre(const ufm_gen_const_t *k, const double x[4], const double v[4],\n"
        "                       const ufm_carrier_t *c, double pre[UFM_GEN_UNIT1_NPRE])", pre1))
    funcs.append((
        "void ufm_gen_unit1(const double pre[UFM_GEN_UNIT1_NPRE], double xs, ufm_gen_unit_t *u)",
        un1 + "\n    u->s = 1.0;"))
    funcs.append((
        "void ufm_gen_unit1_all(const double pre[UFM_GEN_UNIT1_NPRE], int n, const double *xs,\n"
        "                       ufm_gen_unit_t *u)",
        "    for (int k = 0; k < n; ++k) ufm_gen_unit1(pre, xs[k], &u[k]);"))
    vn, Jn, bn, Jy = U2
    unpack_p = "\n".join([f"    const double P{i} = phi[{i}];" for i in range(NM)]
                         + [f"    const double DP{i} = dphi[{i}];" for i in range(NM)])
    pre2, un2, n2 = body_split(
        [vn, bn] + Jn + Jy + [to_symbols(sdef)],
        ["u->vn", "u->bn"] + [f"u->Jn[{j}]" for j in range(4)]
        + [f"u->Jy[{j}]" for j in range(4)] + ["u->s"],
        [UNPACK_K, UNPACK_X, UNPACK_V, UNPACK_C], [xs] + P + DP)
    funcs.append((
        "void ufm_gen_unit2_pre(const ufm_gen_const_t *k, const double x[4], const double v[4],\n"
        "                       const ufm_carrier_t *c, double pre[UFM_GEN_UNIT2_NPRE])", pre2))
    funcs.append((
        "void ufm_gen_unit2(const double pre[UFM_GEN_UNIT2_NPRE], double xs, const double phi[2],\n"
        "                   const double dphi[2], ufm_gen_unit_t *u)",
        unpack_p + "\n" + un2))
    funcs.append((
        "void ufm_gen_unit2_all(const double pre[UFM_GEN_UNIT2_NPRE], int n, const double *xs,\n"
        "                       const double (*phi)[2], const double (*dphi)[2], ufm_gen_unit_t *u)",
        "    for (int k = 0; k < n; ++k) ufm_gen_unit2(pre, xs[k], phi[k], dphi[k], &u[k]);"))

    banner = ("/* GENERATED by model/derive/derive_amm.py (SymPy %s). Do not edit: change the derivation\n"
              " * and regenerate; test_model_codegen fails when this file and the script disagree. */\n"
              % sp.__version__)
    hdr = banner + """#ifndef UFM_AMM_GEN_H
#define UFM_AMM_GEN_H
#include "ufm/params.h"

/** Constants of the derivation: arm parameters and modal integrals of link 2 (SI units). */
typedef struct {
    double l0, l1, l2;       /**< [m] */
    double rho1, rho2;       /**< [kg/m] */
    double m;                /**< tip mass [kg] */
    double g;                /**< gravity along -Y [m/s^2] */
    double J1, J2;           /**< hub inertias at joints 1, 2 [kg m^2] */
    double Iphi[2];          /**< int_0^l2 phi_i dx [m] */
    double Ixphi[2];         /**< int_0^l2 x phi_i dx [m^2] */
    double Ipp[2][2];        /**< int_0^l2 phi_i phi_j dx [m] */
    double phiL[2];          /**< phi_i(l2) [-] */
    double K[2][2];          /**< EI int_0^l2 phi_i'' phi_j'' dx [N/m] */
} ufm_gen_const_t;

/** Kinematics of one Morison unit midpoint. */
typedef struct {
    double vn;      /**< velocity normal to the (deformed) link, relative to still water [m/s] */
    double bn;      /**< normal acceleration at zero generalized acceleration [m/s^2] */
    double Jn[4];   /**< d vn / d (th1d, th2d, q1d, q2d) [m/rad, -] */
    double Jy[4];   /**< d (Y position) / d (th1, th2, q1, q2) */
    double s;       /**< sqrt(1 + w'^2), arc length per unit of x [-] */
} ufm_gen_unit_t;

/** Sizes of the per-evaluation parts of the unit kinematics (state-dependent, position-free). */
#define UFM_GEN_UNIT1_NPRE %d
#define UFM_GEN_UNIT2_NPRE %d

""" % (n1, n2)
    src = banner + "#include \"ufm_amm_gen.h\"\n#include <math.h>\n\n"
    for sig, b in funcs:
        hdr += sig + ";\n"
        src += sig + "\n{\n" + b + "\n}\n\n"
    hdr += "\n#endif\n"
    with open(os.path.join(outdir, "ufm_amm_gen.h"), "w") as f:
        f.write(hdr)
    with open(os.path.join(outdir, "ufm_amm_gen.c"), "w") as f:
        f.write(src.rstrip("\n") + "\n")


if __name__ == "__main__":
    main()
