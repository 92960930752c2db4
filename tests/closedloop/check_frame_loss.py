"""Lost sensor samples in closed loop against the plant's AMM model (tools/closedloop --loss, the
same core as the controller process; deterministic: one seed, sensor errors as in [sensors]).
ANFSMC with the configured gains over the paper's scenario:
  - isolated losses (5 % and 20 % of the periods, at random): the loop rides through by
    prediction: E_XY within 1.5x the run without losses, joint error after 1 s below 0.02 rad;
  - bursts of 8 and 16 periods (2 % of the periods start one): prediction (the default) tracks
    better than handing the law the stale sample as if new (--hold, predict_stale = 0).
For isolated losses prediction and holding are within a few per cent of each other (printed):
a 1 ms old sample is about 1 mrad off, inside the encoder's 6 mrad error.
    check_sensor_loss.py CLOSEDLOOP_BIN CONFIG OUT_DIR
"""
import pathlib
import subprocess
import sys

import numpy as np

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[2] / "tools"))
from analyze import metrics, series_csv  # noqa: E402
from checks import print_checks  # noqa: E402


def run(exe, config, out, name, args):
    csv = out / f"{name}.csv"
    r = subprocess.run([exe, "--config", config, "--model", "amm", "--law", "ANFSMC", "--seed", "1",
                        "--out", str(csv), *args], capture_output=True, text=True)
    if r.returncode != 0:
        raise SystemExit(f"closedloop {' '.join(args)} failed: {r.stderr.strip()[-300:]}")
    s = series_csv(str(csv))
    m = metrics(s, 0.3, 2 * np.pi)
    late = s["t"] >= 1.0
    m["e_late"] = float(max(np.abs(s["th1"] - s["th1_ref"])[late].max(), np.abs(s["th2"] - s["th2_ref"])[late].max()))
    print(f"{name:22s} E_XY {m['E_XY']:.5f} m, E_theta {m['E_theta1']:.5f}/{m['E_theta2']:.5f} rad, "
          f"max |e| after 1 s {m['e_late']:.4f} rad   ({r.stderr.strip()})")
    return m


def main() -> int:
    exe, config, out = sys.argv[1], sys.argv[2], pathlib.Path(sys.argv[3])
    out.mkdir(parents=True, exist_ok=True)
    checks = []
    clean = run(exe, config, out, "no loss", [])
    for p in ("0.05", "0.2"):
        m = run(exe, config, out, f"loss {p}", ["--loss", p])
        run(exe, config, out, f"loss {p}, held", ["--loss", p, "--hold"])
        checks.append((f"loss {p}: finite", m["finite"]))
        checks.append((f"loss {p}: E_XY {m['E_XY']:.5f} within 1.5x clean {clean['E_XY']:.5f}",
                       m["E_XY"] < 1.5 * clean["E_XY"]))
        checks.append((f"loss {p}: joint error after 1 s below 0.02 rad ({m['e_late']:.4f})", m["e_late"] < 0.02))
    for b in ("8", "16"):
        m = run(exe, config, out, f"bursts of {b}", ["--loss", "0.02", "--burst", b])
        h = run(exe, config, out, f"bursts of {b}, held", ["--loss", "0.02", "--burst", b, "--hold"])
        checks.append((f"bursts of {b}: predicted E_XY {m['E_XY']:.5f} below held {h['E_XY']:.5f}",
                       m["E_XY"] < h["E_XY"]))
        checks.append((f"bursts of {b}: finite", m["finite"]))
    return 1 if print_checks(checks) else 0


if __name__ == "__main__":
    sys.exit(main())
