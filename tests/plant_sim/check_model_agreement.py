"""The two plant models, driven open loop by the same torque history, agree (SPEC section 4).

The torque history is the one the ANFSMC applies in the paper's scenario (recorded from the
in-process closed loop on the AMM model, so it is realistic: 1500 N m saturation in the reaching
phase, then tracking torques). Both models start from the same pose with link 2 in its static
sag, the carrier moving as the scenario says, water on. Over 2 s open loop:
  - joint angles within 3e-3 rad of each other (measured 1.6e-3 rad);
  - RMS of q1(AMM) - q1(Bullet) below 15 % of the RMS of q1 (measured about 6 %).
Why they differ at all: the AMM model keeps 2 assumed modes and the Bullet model has 10 rigid
elements (its f1/f2 are 0.2-0.6 % high, and it has higher modes the AMM model lacks), the added
mass and drag act on the deformed chain in one and on the modal field in the other, and open
loop these differences accumulate. A factor of about 2 on the measured figures is the margin.

    check_model_agreement.py CLOSEDLOOP OPENLOOP CONFIG OUT_DIR
"""
import pathlib
import subprocess
import sys

import numpy as np

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[2] / "tools"))
from checks import report  # noqa: E402


def main() -> int:
    closedloop, openloop, config, out = sys.argv[1], sys.argv[2], sys.argv[3], pathlib.Path(sys.argv[4])
    out.mkdir(parents=True, exist_ok=True)
    subprocess.run([closedloop, "--config", config, "--model", "amm", "--law", "ANFSMC", "--duration", "2.0",
                    "--out", str(out / "closed.csv")], check=True)
    a = np.genfromtxt(out / "closed.csv", delimiter=",", names=True)
    with open(out / "tau.csv", "w") as f:
        f.write("t,tau1,tau2\n")
        for t, t1, t2 in zip(a["t"], a["tau1"], a["tau2"]):
            f.write(f"{float(t):.6f},{float(t1)!r},{float(t2)!r}\n")
    res = {}
    for m in ("amm", "bullet"):
        subprocess.run([openloop, "--config", config, "--model", m, "--torque", str(out / "tau.csv"),
                        "--duration", "2.0", "--out", str(out / f"open_{m}.csv")], check=True)
        res[m] = np.genfromtxt(out / f"open_{m}.csv", delimiter=",", names=True)
    A, B = res["amm"], res["bullet"]
    dth = max(np.abs(A["theta1"] - B["theta1"]).max(), np.abs(A["theta2"] - B["theta2"]).max())
    rq = np.sqrt(np.mean(A["q1"] ** 2))
    dq = np.sqrt(np.mean((A["q1"] - B["q1"]) ** 2))
    print(f"max joint-angle difference {dth:.3e} rad; q1 RMS {rq:.3e} m, difference RMS {dq:.3e} m "
          f"({100 * dq / rq:.1f} %)")
    checks = [(f"joint angles within 3e-3 rad ({dth:.2e})", dth < 3e-3),
              (f"q1 difference below 15 % of q1 RMS ({100 * dq / rq:.1f} %)", dq < 0.15 * rq),
              ("all finite", bool(np.all(np.isfinite(A["theta1"])) and np.all(np.isfinite(B["theta1"]))))]
    return report(checks)


if __name__ == "__main__":
    sys.exit(main())
