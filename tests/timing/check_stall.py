"""Injected stalls in real time: both processes on the loopback bus in a private network
namespace, the stall hooks of the controller and the plant.      check_stall.py BUILD_DIR OUT_DIR

The deadline policy itself - which cycle misses, what is skipped, when a watchdog trips, which
safe state follows and when it is left - is asserted exactly in virtual time (check_policy.py).
Here the same four injections run on the real clock, on a machine that can stall both loops for
tens of milliseconds at any moment, so this test asserts only what such a stall cannot break:
  - both processes exit 0; no telemetry gap; every controller state and plant truth finite; every
    frame on the bus decodes with protocol/ufm.dbc and every torque command is within tau_max;
  - each injected stall is in the loop's timing record and is a deadline miss (a busy wait of
    more than a period ends after the next release, whatever else the machine does);
  - single (3.5 periods at cycle 1000): the releases it overran are skipped, not run late;
  - beyond (30 periods): the safe state for the stall ("control loop stalled");
  - plant (40 x 5 periods): at least 160 periods made up.
What the machine can change is printed, not asserted: the cause the loop gave each miss (a
preemption inside a busy wait is a late wake-up), other misses, the watchdogs, whether the
repeated misses (12 x 1.5 periods, --max-misses 10) brought the safe state for "repeated deadline
misses" (a watchdog a stall of the machine trips can come first), safe states a
stall of the machine explains (analyze.safe_entries), frames lost, the tracking error, and
whether the controller left every safe state it entered after the injection (a loaded host can
keep the recovery's recover_frames fresh sets in a row from coming for most of a second).
"""
import configparser
import pathlib
import subprocess
import sys

import numpy as np

ROOT = pathlib.Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "tools"))
from analyze import decode_bus_log, read_log, safe_entries, series  # noqa: E402
from checks import report  # noqa: E402
from ufm import event_t  # noqa: E402

DBC = ROOT / "protocol" / "ufm.dbc"


def run(build, out, stall, extra=(), node="controller"):
    cmd = [sys.executable, str(ROOT / "tools" / "run_stack.py"), "--build-dir", build, "--out", str(out),
           "--model", "amm", "--duration", "3", "--quiet", f"--{node}-arg=--inject-stall={stall}"]
    cmd += [f"--controller-arg={x}" for x in extra]
    r = subprocess.run(cmd, capture_output=True, text=True)
    log = out / "telemetry.lcmlog"
    return r.returncode, (read_log(str(log)) if log.exists() else None)


def nonfinite(m):
    vals = [getattr(m, s) for s in m.__slots__ if s != "header"]
    flat = np.concatenate([np.ravel(np.asarray(v, dtype=float)) for v in vals
                           if isinstance(v, (float, list, tuple)) and np.size(v)])
    return not np.all(np.isfinite(flat))


def robust(tag, out, rc, lg, checks):
    """What no stall of the machine can break; False if there is no log to look at."""
    checks.append((f"{tag}: run exits 0 ({rc})", rc == 0))
    if lg is None:
        checks.append((f"{tag}: a telemetry log came back", False))
        return False
    checks.append((f"{tag}: no telemetry gap ({lg['gaps']})", not any(lg["gaps"].values())))
    bad = sum(1 for ch in ("UFM_CTRL_STATE", "UFM_PLANT_TRUTH") for m in lg[ch] if nonfinite(m))
    checks.append((f"{tag}: every controller state and plant truth finite ({bad} not)", bad == 0))
    frames, undecoded = decode_bus_log(str(DBC), out / "bus.log")
    cfg = configparser.ConfigParser(inline_comment_prefixes=(";",))
    cfg.read(out / "config.ini")
    tau_max = max(float(x) for x in cfg["ctl"]["tau_max"].split())
    torque = [s for _, n, s in frames if n == "TorqueCmd"]
    wild = [s for s in torque if max(abs(s["tau1"]), abs(s["tau2"])) > tau_max + 1e-3]
    checks.append((f"{tag}: every bus frame decodes ({len(frames)}, {undecoded} not), every torque command within "
                   f"{tau_max:.0f} N m ({len(wild)} not)", frames and undecoded == 0 and torque and not wild))
    return True


def print_measured(tag, lg, t_from, t_mono_inj):
    """What the machine's scheduling decides: printed for the reader, never asserted."""
    tim = lg["UFM_TIMING_CTRL"]
    ev = lg["UFM_EVENTS"]
    causes = [(m.cycle, {1: "wake-up", 2: "execution"}.get(m.miss_cause, "none")) for m in tim if m.injected_stall_ns]
    trips = [(e.node, e.code) for e in ev if e.code in (event_t.EV_SENSOR_TIMEOUT, event_t.EV_COMMAND_TIMEOUT)]
    stalls = [f"{x['stall_ms']:.1f} ms before t = {x['t']:.3f} s" for x in safe_entries(lg) if x["explained"]]
    s = series(lg)
    w = s["t"] >= t_from
    err = max(np.abs(s["th1"] - s["th1_ref"])[w].max(), np.abs(s["th2"] - s["th2_ref"])[w].max()) if w.any() else np.nan
    print(f"{tag}: measured: injected stalls' causes {causes}; misses wake-up {tim[-1].misses_wakeup if tim else 0}, "
          f"execution {tim[-1].misses_exec if tim else 0}; watchdog trips {trips}; safe states a stall of the "
          f"machine explains {stalls}; max joint error after {t_from} s {err:.4f} rad")
    print(f"measured ({'yes' if running_again(lg, t_mono_inj) else 'no'}): {tag}: the controller left every "
          f"safe state it entered after the injection")


def running_again(lg, t_mono_from):
    """The controller left every safe state it entered from t_mono_from on."""
    ev = [e for e in lg["UFM_EVENTS"] if e.node == "controller" and e.header.t_mono_ns >= t_mono_from]
    entered = [e.header.t_mono_ns for e in ev if e.code == event_t.EV_SAFE_ENTERED]
    left = [e.header.t_mono_ns for e in ev if e.code == event_t.EV_SAFE_LEFT]
    return all(any(t_left > t for t_left in left) for t in entered)


def stalled(lg, n_expected, checks, tag):
    tim = lg["UFM_TIMING_CTRL"]
    inj = [m for m in tim if m.injected_stall_ns > 0]
    checks.append((f"{tag}: the {n_expected} injected stall(s) in the timing record, each a deadline miss "
                   f"({len(inj)}, misses {sum(1 for m in inj if m.miss_cause)})",
                   len(inj) == n_expected and all(m.miss_cause != 0 for m in inj)))
    return inj


def main() -> int:
    build, out = sys.argv[1], pathlib.Path(sys.argv[2])
    checks = []
    # 1. one stall of 3.5 periods at cycle 1000
    d = out / "single"
    rc, lg = run(build, d, "1000:3.5")
    if robust("single", d, rc, lg, checks):
        inj = stalled(lg, 1, checks, "single")
        after = [m for m in lg["UFM_TIMING_CTRL"] if inj and m.cycle > inj[0].cycle][:1]
        checks.append((f"single: the overrun releases skipped, not run late (next cycle "
                       f"{after[0].cycle if after else None}, skipped {after[0].skipped if after else None})",
                       bool(after) and after[0].skipped >= 2 and after[0].cycle == inj[0].cycle + 1 + after[0].skipped))
        print_measured("single", lg, 1.5, inj[0].header.t_mono_ns if inj else 0)
    # 2. repeated misses force the safe state, and the loop comes back
    d = out / "repeated"
    rc, lg = run(build, d, "1000:1.5:12", ["--max-misses=10"])
    if robust("repeated", d, rc, lg, checks):
        inj = stalled(lg, 12, checks, "repeated")
        ctl = [e for e in lg["UFM_EVENTS"] if e.node == "controller"]
        # Measured: a stall of the machine can trip a watchdog first, and in the safe state the
        # misses no longer count (seen beside stress-ng: four watchdog trips, no "repeated").
        rep = any(e.code == event_t.EV_DEADLINE_MISS and e.text == "repeated deadline misses" for e in ctl)
        print(f"measured ({'yes' if rep else 'no'}): repeated: the safe state for the repeated misses")
        print_measured("repeated", lg, 2.0, inj[0].header.t_mono_ns if inj else 0)
    # 3. one stall longer than the watchdogs
    d = out / "beyond"
    rc, lg = run(build, d, "1000:30")
    if robust("beyond", d, rc, lg, checks):
        inj = stalled(lg, 1, checks, "beyond")
        ctl = [e for e in lg["UFM_EVENTS"] if e.node == "controller"]
        checks.append(("beyond: the safe state for the stall",
                       any(e.code == event_t.EV_DEADLINE_MISS and e.text.startswith("control loop stalled") for e in ctl)))
        print_measured("beyond", lg, 1.5, inj[0].header.t_mono_ns if inj else 0)
    # 4. the plant's loop stalls: 40 times 5 periods, one every 50 steps from 0.5 s on
    d = out / "plant"
    rc, lg = run(build, d, "500:5:40:50", node="plant")
    if robust("plant", d, rc, lg, checks):
        ptim = lg["UFM_TIMING_PLANT"]
        inj = [m for m in ptim if m.injected_stall_ns > 0]
        made_up = sum(m.skipped for m in ptim if m.cycle >= 500)
        checks.append((f"plant: 40 stalls in its timing record ({len(inj)}), at least 160 periods made up ({made_up})",
                       len(inj) == 40 and made_up >= 160))
        ctl_bus = [b for b in lg["UFM_BUS_STATS"] if b.node == "controller"]
        print(f"plant: measured: joint frames lost at the controller {ctl_bus[-1].rx_lost if ctl_bus else None}")
        print_measured("plant", lg, 1.0, 0)
    return report(checks)


if __name__ == "__main__":
    sys.exit(main())
