"""Torque commands stop reaching the plant while the controller runs (bursts of 40 lost frames
on the plant's receive side only; its sensor frames still reach the controller), in real time on
the loopback bus with the AMM plant, in a private network namespace. Asserted, as no stall of the
machine can change it:
  - the plant's command watchdog puts the brakes on (at least once, else the run proves nothing);
  - each such braking finds the controller in its safe state or puts it there (the status it is
    sent when the brakes change reaches it in its next cycle, whatever the host does);
  - no telemetry gaps, all finite, the run exits 0.
Printed as measured (the host's scheduling decides them): that it was the plant's status that put
the controller there (EV_PLANT_BRAKED) - a stall of the machine can have put it in its safe state
for a diverged estimate before the first burst, as a CI run did - and told within 5 ms, that every
safe state was left again (a loaded host can keep recover_frames
fresh sets in a row from coming), no diverged estimate (EV_ESTIMATE: the observers had predicted motion under
torque the plant never got), the joint error after 1 s. tests/timing/check_policy.py runs the same
faults in virtual time and asserts them exactly (its plant_braked case).
      check_plant_braked.py BUILD_DIR OUT_DIR
"""
import pathlib
import subprocess
import sys

import numpy as np

ROOT = pathlib.Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "tools"))
from analyze import metrics, read_log, series  # noqa: E402
from checks import report  # noqa: E402

EV_SAFE_ENTERED, EV_SAFE_LEFT, EV_COMMAND_TIMEOUT, EV_ESTIMATE, EV_PLANT_BRAKED = 3, 4, 7, 19, 20
PLANT_SPEC = "fault:loss=0.0005,burst=40,seed=3:loopback"


def main() -> int:
    build, out = sys.argv[1], pathlib.Path(sys.argv[2])
    r = subprocess.run([sys.executable, str(ROOT / "tools" / "run_stack.py"), "--build-dir", build, "--out", str(out),
                        "--model", "amm", "--quiet", "--no-record", "--duration", "3",
                        f"--plant-arg=--can={PLANT_SPEC}"], capture_output=True, text=True)
    lg = read_log(str(out / "telemetry.lcmlog"))
    ev = lg["UFM_EVENTS"]
    for e in ev:
        if e.code in (EV_SAFE_ENTERED, EV_SAFE_LEFT, EV_COMMAND_TIMEOUT, EV_ESTIMATE, EV_PLANT_BRAKED):
            print(f"  t_sim {e.header.t_sim:7.3f} {e.node:10s} {e.code:2d} {e.text}")
    s = series(lg)
    m = metrics(s, 0.3, 3.0)
    late = s["t"] >= 1.0
    err = float(max(np.abs(s["th1"] - s["th1_ref"])[late].max(), np.abs(s["th2"] - s["th2_ref"])[late].max())) \
        if late.any() else float("nan")
    c_end = max(e.header.t_mono_ns for e in ev if e.node == "controller")
    # the run's end is a command timeout too (the controller has stopped)
    braked = [e.header.t_mono_ns for e in ev if e.node == "plant" and e.code == EV_COMMAND_TIMEOUT
              and e.header.t_mono_ns < c_end - 5_000_000]
    told = [e.header.t_mono_ns for e in ev if e.node == "controller" and e.code == EV_PLANT_BRAKED]
    ctl = [e for e in ev if e.node == "controller"]
    entered = sum(1 for e in ctl if e.code == EV_SAFE_ENTERED)
    left = sum(1 for e in ctl if e.code == EV_SAFE_LEFT)
    lags = [min((t - b for t in told if t >= b), default=None) for b in braked]
    entries = [e.header.t_mono_ns for e in ctl if e.code == EV_SAFE_ENTERED]
    exits = [e.header.t_mono_ns for e in ctl if e.code == EV_SAFE_LEFT]
    print(f"plant command timeouts {len(braked)}, controller told {len(told)}, lags "
          f"{[None if x is None else round(x * 1e-6, 2) for x in lags]} ms; E_XY {m['E_XY']:.4f} m, "
          f"max |e| after 1 s {err:.4f} rad, gaps {lg['gaps']}")
    # the controller's mode at each braking, from its own events on the same monotonic clock
    marks = sorted((e.header.t_mono_ns, e.code) for e in ctl if e.code in (EV_SAFE_ENTERED, EV_SAFE_LEFT))
    def covered(b: int) -> bool:
        before = [c for t, c in marks if t <= b]
        return (bool(before) and before[-1] == EV_SAFE_ENTERED) or any(t > b for t in entries)
    for desc, ok in (
            (f"the controller was told by the plant's status ({len(told)} times) and entered its safe state",
             len(told) >= 1 and entered >= 1),
            (f"the controller was told each time within 5 ms ({[None if x is None else round(x * 1e-6, 2) for x in lags]} ms)",
             all(x is not None and x <= 5_000_000 for x in lags) and len(told) == len(braked)),
            (f"every safe state of the controller left ({left} of {entered})",
             all(any(x > t for x in exits) for t in entries)),
            ("no diverged estimate", not any(e.code == EV_ESTIMATE for e in ctl)),
            (f"joint error after 1 s below 0.05 rad ({err:.4f})", err < 0.05)):
        print(f"measured ({'yes' if ok else 'no'}): {desc}")
    checks = [
        ("run exits 0", r.returncode == 0),
        (f"the plant braked on its command watchdog ({len(braked)} times)", len(braked) >= 1),
        (f"each braking found the controller in its safe state or put it there ({entered} entries)",
         all(covered(b) for b in braked)),
        ("finite", m["finite"]),
        ("no telemetry gaps", sum(lg["gaps"].values()) == 0),
    ]
    return report(checks)


if __name__ == "__main__":
    sys.exit(main())
