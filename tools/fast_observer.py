"""How well the boundary layer's first mode can be observed from the gauges: offline, on a CSV of
tools/closedloop. The modal coordinates q/eps^2 are taken to the eigenvector coordinates
eta = V^-1 q/eps^2 of N_qq K~ (from build/tools/slow_terms at the scenario's initial pose), and
eta_1 is observed by a linear observer of the exactly discretised oscillator
eta'' = -lambda_1 (eta - (V^-1 xi_bar)_1) + d, d constant, with its three poles at r, 0.97 r and
0.94 r. Printed: the RMS error of its rate estimate against the truth's (the CSV's dq columns)
over t >= 0.3 s, for each r. docs/fast-subsystem.md has the figures.

    python tools/fast_observer.py RUN.csv [--config config/ufm.ini] [--poles 0.3,0.5,0.7]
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
    return 0


if __name__ == "__main__":
    sys.exit(main())
