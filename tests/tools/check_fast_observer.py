"""tools/analyze.py's measure of the fast observer (report.md, Fig. 18) on signals whose answers
are known. fast_mode_terms gives the left eigenvector l of N_qq K~ at the start pose (unit,
l[1] > 0, l N_qq K~ = lambda l) and, given a run's joint-2 angles, l per sample as the controller
takes it each step: at the angles of its grid exactly slow_terms' own, unit between them. The
eta the analysis compares with is then l . q / eps^2 in that moving coordinate: an estimate
that is exact there has no error, and a known error is measured as itself - where a fixed l,
the measure before, saw several percent of error that was not there.
    check_fast_observer.py BUILD_DIR CONFIG"""
import json
import pathlib
import subprocess
import sys

import numpy as np

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[2] / "tools"))
from analyze import fast_mode_terms, fast_observer  # noqa: E402
from checks import report  # noqa: E402


def main() -> int:
    build, config = sys.argv[1], sys.argv[2]
    checks = []
    t0 = fast_mode_terms(config, build)
    d = json.loads(subprocess.run([f"{build}/tools/slow_terms", "--config", config], capture_output=True, text=True,
                                  check=True).stdout)
    a = np.array(d["N_qq_Ktilde"])
    lam = float(np.min(np.linalg.eigvals(a).real))
    l = t0["l"]
    checks.append((f"start pose: l = {l.round(5).tolist()} is a unit left eigenvector of N_qq K~ for its smaller "
                   f"eigenvalue {lam:.4f}, l[1] > 0",
                   abs(np.linalg.norm(l) - 1) < 1e-12 and l[1] > 0 and np.allclose(l @ a, lam * l, rtol=1e-9)))

    n = 4000
    t = np.arange(n) * 1e-3
    th2 = 1.3 * np.sin(2 * np.pi * 0.5 * t)  # the paper's circle sweeps joint 2 over about +-1.3 rad
    tm = fast_mode_terms(config, build, th2)
    lt, eps = tm["l"], tm["eps"]
    grid = np.linspace(th2.min(), th2.max(), 9)
    node = [int(np.argmin(np.abs(th2 - g))) for g in grid[[0, 4, 8]]]
    want = [fast_mode_terms_at(build, config, th2[k]) for k in node]
    turn = np.degrees(np.arccos(np.clip(np.min(lt.T @ l), -1, 1)))
    checks.append((f"l per sample: unit, at the grid's ends and middle within 1e-3 of slow_terms' own; it turns by "
                   f"{turn:.2f} degrees over +-1.3 rad",
                   np.allclose(np.linalg.norm(lt, axis=0), 1, atol=1e-12)
                   and all(np.allclose(lt[:, k], w, atol=1e-3) for k, w in zip(node, want)) and turn > 0.05))

    # a beam whose eta (in the moving coordinate) is known: a static part and a 60 Hz vibration,
    # beside a static deflection of 50 across l (the stiff second mode's: q1 / eps^2 is about 50
    # in the paper's run, nearly orthogonal to l), which a turn of l lets into eta
    eta = 5.0 + 2.0 * np.sin(2 * np.pi * 60 * t)
    rate = 2.0 * 2 * np.pi * 60 * np.cos(2 * np.pi * 60 * t) * eps  # fast time: d/dt times eps
    across = np.stack([lt[1], -lt[0]])
    q = eps**2 * (eta * lt + 50.0 * across)
    dq = eps * rate * lt  # l . dq / eps is the rate (l's own turning is 1e-4 of it)
    s = {"t": t, "q1": q[0], "q2": q[1], "dq1": dq[0], "dq2": dq[1], "z1h1": eta.copy(), "z2h1": rate.copy()}
    fo = fast_observer(s, tm)
    checks.append((f"an estimate exact in the controller's coordinate: errors {fo['eta_err_rel']:.2e}, "
                   f"{fo['rate_err_rel']:.2e}", fo["eta_err_rel"] < 1e-9 and fo["rate_err_rel"] < 1e-9))
    fixed = fast_observer(s, t0)
    checks.append((f"the same estimate measured in the start pose's fixed coordinate: eta error "
                   f"{100 * fixed['eta_err_rel']:.1f} % (what the measure used to report)", fixed["eta_err_rel"] > 0.01))
    rng = np.random.default_rng(16)
    e = rng.standard_normal(n)
    s["z1h1"] = eta + 0.1 * 2.0 / np.sqrt(2) * e / np.std(e[t >= 0.3])  # 10 % of the vibration's RMS
    s["z2h1"] = rate + 0.2 * rate
    fo = fast_observer(s, tm)
    checks.append((f"known errors: eta {100 * fo['eta_err_rel']:.2f} % (10 %), rate {100 * fo['rate_err_rel']:.2f} % (20 %)",
                   abs(fo["eta_err_rel"] - 0.1) < 0.003 and abs(fo["rate_err_rel"] - 0.2) < 1e-9))
    return report(checks)


def fast_mode_terms_at(build, config, th2):
    """slow_terms' own l at one joint-2 angle."""
    d = json.loads(subprocess.run([f"{build}/tools/slow_terms", "--config", config, "--theta", f"0,{float(th2)!r}"],
                                  capture_output=True, text=True, check=True).stdout)
    w, v = np.linalg.eig(np.array(d["N_qq_Ktilde"]).T)
    i = int(np.argmin(w.real))
    x = v[:, i].real / np.linalg.norm(v[:, i].real)
    return x if x[1] > 0 else -x


if __name__ == "__main__":
    sys.exit(main())
