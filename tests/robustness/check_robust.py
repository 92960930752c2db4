"""Closed-loop robustness over a faulty bus (real time, both processes, loopback bus inside a
fault-injecting transport, private network namespace): the paper's scenario with 5 % random
frame loss in both directions, and with a delay jitter of up to two periods, against a clean run.
Each must stay stable (finite, no safe state, joint error after 1 s below 0.1 rad); the tracking
errors are printed beside the clean run's.      check_robust.py BUILD_DIR OUT_DIR
"""
import pathlib
import subprocess
import sys

import numpy as np

ROOT = pathlib.Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "tools"))
from analyze import metrics, read_log, series  # noqa: E402

CASES = {
    "clean": "loopback",
    "loss5": "fault:loss=0.05,seed=11:loopback",
    "jitter2": "fault:delay_ms=1,jitter_ms=1,seed=12:loopback",
}


def main() -> int:
    build, out = sys.argv[1], pathlib.Path(sys.argv[2])
    checks, rows = [], []
    for name, spec in CASES.items():
        d = out / name
        r = subprocess.run([sys.executable, str(ROOT / "tools" / "run_stack.py"), "--build-dir", build, "--out",
                            str(d), "--model", "amm", "--quiet", "--no-record", "--can", spec],
                           capture_output=True, text=True)
        lg = read_log(str(d / "telemetry.lcmlog"))
        s = series(lg)
        m = metrics(s, 0.3, 2 * np.pi)
        late = s["t"] >= 1.0
        e = float(max(np.abs(s["th1"] - s["th1_ref"])[late].max(), np.abs(s["th2"] - s["th2_ref"])[late].max()))
        safe = sum(1 for ev in lg["UFM_EVENTS"] if ev.code == 3 and ev.node == "controller")
        rows.append((name, m, e, safe))
        print(f"{name:8s} ({spec}): E_theta {m['E_theta1']:.4f}/{m['E_theta2']:.4f} rad, E_XY {m['E_XY']:.4f} m, "
              f"max |e| after 1 s {e:.4f} rad, safe {safe}, exit {r.returncode}")
        checks.append((f"{name}: run exits 0", r.returncode == 0))
        checks.append((f"{name}: finite", m["finite"]))
        checks.append((f"{name}: never in the safe state", safe == 0))
        checks.append((f"{name}: joint error after 1 s below 0.1 rad ({e:.4f})", e < 0.1))
    failed = [c for c, ok in checks if not ok]
    for c, ok in checks:
        print(("ok   " if ok else "FAIL ") + c)
    print(f"{len(checks) - len(failed)} passed, {len(failed)} failed")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
