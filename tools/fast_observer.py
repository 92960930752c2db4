"""How well the boundary layer's first mode can be observed from the gauges: offline, on a CSV of
tools/closedloop. The modal coordinates q/eps^2 are taken to the eigenvector coordinates
eta = V^-1 q/eps^2 of N_qq K~ (from build/tools/slow_terms at the scenario's initial pose), and
eta_1 is observed by a linear observer of the exactly discretised oscillator
eta'' = -lambda_1 (eta - (V^-1 xi_bar)_1) + d, d constant, with its three poles at r, 0.97 r and
0.94 r. Printed: the RMS error of its rate estimate against the truth's (the CSV's dq columns)
over t >= 0.3 s, for each r. docs/fast-subsystem.md has the figures.

    python tools/fast_observer.py RUN.csv [--config config/ufm.ini] [--poles 0.3,0.5,0.7] [--bound]
"""
import argparse
import json
import pathlib
import subprocess
import sys

import numpy as np

ROOT = pathlib.Path(__file__).resolve().parent.parent


def observer_gain(Ad: np.ndarray, C: np.ndarray, poles: list) -> np.ndarray:
    """Gain K of the filter form x += K (y - C x) before x = Ad x (Ackermann on the dual)."""
    n = len(Ad)
    O = np.array([C @ np.linalg.matrix_power(Ad, i) for i in range(n)])
    coeff = np.poly(poles)
    phi = sum(coeff[i] * np.linalg.matrix_power(Ad, n - i) for i in range(n + 1))
    L = phi @ np.linalg.inv(O) @ np.eye(n)[-1]
    return np.linalg.solve(Ad, L)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("csv")
    ap.add_argument("--config", default=str(ROOT / "config" / "ufm.ini"))
    ap.add_argument("--build-dir", default=str(ROOT / "build"))
    ap.add_argument("--poles", default="0.3,0.5,0.7")
    ap.add_argument("--bound", action="store_true", help="also the causal least-squares estimator's error")
    a = ap.parse_args()
    terms = json.loads(subprocess.run([str(pathlib.Path(a.build_dir) / "tools" / "slow_terms"), "--config", a.config],
                                      capture_output=True, text=True, check=True).stdout)
    eps = terms["eps"]
    lam, V = np.linalg.eig(np.array(terms["N_qq_Ktilde"]))
    order = np.argsort(lam)
    lam, V = lam[order], V[:, order]
    Vi = np.linalg.inv(V)
    d = np.genfromtxt(a.csv, delimiter=",", names=True)
    t = d["t"]
    dt = float(np.median(np.diff(t)))
    win = t >= 0.3
    eta_meas = (Vi @ np.stack([d["q1_meas"], d["q2_meas"]]) / eps**2)[0]
    eta_true = (Vi @ np.stack([d["q1"], d["q2"]]) / eps**2)[0]
    eta_bar = (Vi @ np.stack([d["xibar1"], d["xibar2"]]))[0]
    # fast time: eta' = eps d/dt (V^-1 q / eps^2); the truth's modal rates where the CSV has them
    rate_true = ((Vi @ np.stack([d["dq1"], d["dq2"]]))[0] / eps if "dq1" in d.dtype.names
                 else np.gradient(eta_true, dt) * eps)
    l1 = lam[0]
    om, h = np.sqrt(l1), dt / eps
    c, s = np.cos(om * h), np.sin(om * h)
    Ad = np.array([[c, s / om, (1 - c) / l1], [-om * s, c, s / om], [0, 0, 1]])
    Bd = np.array([1 - c, om * s, 0])
    C = np.array([1.0, 0.0, 0.0])
    print(f"lambda {lam.round(4).tolist()} (fast time), mode 1 at {om / eps / 2 / np.pi:.1f} Hz; "
          f"rate RMS {np.sqrt(np.mean(rate_true[win] ** 2)):.2f}, eta_1 noise RMS {np.std((eta_meas - eta_true)[win]):.2f}")
    for r in (float(v) for v in a.poles.split(",")):
        K = observer_gain(Ad, C, [r, 0.97 * r, 0.94 * r])
        x = np.array([eta_meas[0], 0.0, 0.0])
        est = np.zeros(len(t))
        for k in range(len(t)):
            x = x + K * (eta_meas[k] - C @ x)
            est[k] = x[1]
            x = Ad @ x + Bd * eta_bar[k]
        print(f"poles {r:.2f}: rate error RMS {np.sqrt(np.mean((est - rate_true)[win] ** 2)):.2f}")
    if a.bound:
        print(causal_bound(eta_meas, np.stack([d["tau1"], d["tau2"]]), eta_bar, rate_true, int(0.3 / dt)))
    return 0


def causal_bound(eta_meas, tau, eta_bar, rate_true, k0: int, taps: int = 60) -> str:
    """What a causal linear estimator of the rate could do from the same inputs: least squares
    on taps past samples of the gauges' eta, the torques (one step older: what acted) and eta_bar,
    fitted on the first half of the run after k0 and scored on the second half."""
    n = len(eta_meas)
    cols = []
    for k in range(taps):
        cols += [np.roll(eta_meas, k), np.roll(tau[0], k + 1), np.roll(tau[1], k + 1), np.roll(eta_bar, k)]
    X = np.stack(cols + [np.ones(n)], axis=1)
    idx = np.arange(n)
    fit, test = (idx > k0 + taps) & (idx < n // 2), idx >= n // 2
    c, *_ = np.linalg.lstsq(X[fit], rate_true[fit], rcond=None)
    e = X[test] @ c - rate_true[test]
    rel = np.sqrt(np.mean(e ** 2)) / np.sqrt(np.mean(rate_true[test] ** 2))
    return f"causal least-squares estimator ({taps} taps of eta, tau, eta_bar): rate error {rel:.3f} of its RMS"



if __name__ == "__main__":
    sys.exit(main())
