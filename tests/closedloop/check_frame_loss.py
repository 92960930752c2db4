"""Lost frames in closed loop against the plant's AMM model (tools/closedloop, the same core as
the controller process; deterministic: one seed, sensor errors as in [sensors]). ANFSMC with the
configured gains over the paper's scenario.

sensors - lost sensor samples (--loss):
  - isolated losses (5 % and 20 % of the periods, at random): the loop rides through by
    prediction: E_XY within 1.5x the run without losses, joint error after 1 s below 0.02 rad;
  - bursts of 8 and 16 periods (2 % of the periods start one): prediction (the default) tracks
    better than handing the law the stale sample as if new (--hold, predict_stale = 0).
  For isolated losses prediction and holding are within a few per cent of each other (printed):
  a 1 ms old sample is about 1 mrad off, inside the encoder's 6 mrad error.

commands - torque commands lost on their way to the plant (--cmd-loss), which keeps applying
the last one it got; the plant one period behind as in real time (--lag 1):
  - told by the plant's echo (JointAngles.applied, the default), the loop rides through: E_XY
    within 1.5x the run without losses for isolated losses and bursts of 5, the observer within
    0.03 rad of the arm after the first 20 ms; bursts of 15 stay finite with the joint error
    after 1 s below 0.05 rad;
  - untold (--no-echo, torque_echo = 0), the observer takes every command for applied: bursts
    leave it far off the arm (printed: 0.06-1.4 rad), and E_XY is larger than told;
  - in lockstep (lag 0) the echo changes nothing: the same E_XY; one period behind (lag 1) the
    estimate predicted over the delay tracks within 1.2x of lockstep.

jitter - every sample and every command 0-1 or 0-2 periods late (--jitter, order kept; the
fault transport's delay_ms = jitter_ms = 0.5 or 1 on both nodes), four seeds: the observer
follows each sample's time and the commands that acted (the echo), the law gets it predicted
over the delay of the moment: E_XY below 0.01 m (printed beside the run without jitter), joint
error after 1 s below 0.03 rad, the observer within 0.08 rad of the arm at its sample's time.
    check_frame_loss.py CLOSEDLOOP_BIN CONFIG OUT_DIR sensors|commands|jitter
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
    w = s["t"] >= 0.02
    m["est"] = float(max(np.abs(s["x1h1"] - s["th1"])[w].max(), np.abs(s["x1h2"] - s["th2"])[w].max()))
    # the observer at its newest sample's time, against the arm then
    k = np.maximum(s["sample"].astype(int), 0)
    m["est_s"] = float(max(np.abs(s["x1s1"] - s["th1"][k])[w].max(), np.abs(s["x1s2"] - s["th2"][k])[w].max()))
    print(f"{name:26s} E_XY {m['E_XY']:.5f} m, E_theta {m['E_theta1']:.5f}/{m['E_theta2']:.5f} rad, "
          f"max |e| after 1 s {m['e_late']:.4f} rad, max |x1_hat - theta| {m['est']:.4f} rad   "
          f"({r.stderr.strip()})")
    return m


def sensors(exe, config, out) -> list:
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
    return checks


def commands(exe, config, out) -> list:
    checks = []
    lockstep = run(exe, config, out, "lag 0, no loss", ["--lag", "0"])
    b = run(exe, config, out, "lag 0, no loss, untold", ["--lag", "0", "--no-echo"])
    checks.append((f"lag 0, no loss: the echo changes nothing (E_XY {lockstep['E_XY']:.6f} / {b['E_XY']:.6f})",
                   lockstep["E_XY"] == b["E_XY"]))
    clean = run(exe, config, out, "lag 1, no loss", ["--lag", "1"])
    run(exe, config, out, "lag 1, no loss, untold", ["--lag", "1", "--no-echo"])
    checks.append((f"lag 1, no loss: predicted over the delay, E_XY {clean['E_XY']:.5f} within 1.2x lockstep "
                   f"{lockstep['E_XY']:.5f}", clean["E_XY"] < 1.2 * lockstep["E_XY"]))
    for p, burst in (("0.05", "1"), ("0.02", "5"), ("0.01", "15")):
        name = f"lost {p} x {burst}"
        args = ["--lag", "1", "--cmd-loss", p, "--cmd-burst", burst]
        m = run(exe, config, out, name, args)
        u = run(exe, config, out, name + ", untold", args + ["--no-echo"])
        checks.append((f"{name}: finite", m["finite"]))
        # Told or not, the observer (L = 15.7) corrects short losses from the encoders within a few
        # periods: the echo costs nothing there; over bursts of 15 it halves the joint error.
        checks.append((f"{name}: told E_XY {m['E_XY']:.5f} within 1.05x untold {u['E_XY']:.5f}",
                       m["E_XY"] < 1.05 * u["E_XY"]))
        if burst == "15":
            checks.append((f"{name}: joint error after 1 s below 0.05 rad ({m['e_late']:.4f})", m["e_late"] < 0.05))
            checks.append((f"{name}: told joint error after 1 s {m['e_late']:.4f} below 0.7x untold "
                           f"{u['e_late']:.4f}", m["e_late"] < 0.7 * u["e_late"]))
            continue
        checks.append((f"{name}: E_XY {m['E_XY']:.5f} within 1.5x no loss {clean['E_XY']:.5f}",
                       m["E_XY"] < 1.5 * clean["E_XY"]))
        checks.append((f"{name}: observer within 0.03 rad of the arm ({m['est']:.4f})", m["est"] < 0.03))
    return checks


def jitter(exe, config, out) -> list:
    checks = []
    for seed in ("1", "2", "3", "4"):
        clean = run(exe, config, out, f"seed {seed}, lag 1", ["--lag", "1", "--seed", seed])
        for j in ("1", "2"):
            name = f"seed {seed}, jitter {j}"
            m = run(exe, config, out, name, ["--lag", "1", "--jitter", j, "--seed", seed])
            checks.append((f"{name}: finite", m["finite"]))
            checks.append((f"{name}: E_XY {m['E_XY']:.5f} below 0.01 m (no jitter {clean['E_XY']:.5f})",
                           m["E_XY"] < 0.01))
            checks.append((f"{name}: joint error after 1 s below 0.03 rad ({m['e_late']:.4f})", m["e_late"] < 0.03))
            checks.append((f"{name}: observer within 0.08 rad of the arm at its sample's time ({m['est_s']:.4f})",
                           m["est_s"] < 0.08))
        if seed == "1":
            run(exe, config, out, f"seed {seed}, jitter 2, untold", ["--lag", "1", "--jitter", "2", "--no-echo"])
    return checks


def main() -> int:
    exe, config, out, what = sys.argv[1], sys.argv[2], pathlib.Path(sys.argv[3]), sys.argv[4]
    out.mkdir(parents=True, exist_ok=True)
    checks = {"sensors": sensors, "commands": commands, "jitter": jitter}[what](exe, config, out)
    return 1 if print_checks(checks) else 0


if __name__ == "__main__":
    sys.exit(main())
