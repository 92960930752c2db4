"""Deadline policy by injection (real-time mode, both processes, loopback bus, in a private
network namespace). Asserts behaviour, never an absolute latency:
  1. one stall of 3.5 periods inside the control path: exactly one miss caused by execution, the
     next cycle reports 2 skipped releases, the miss is an LCM event, no safe state, no torque
     watchdog at the plant, and the closed loop stays stable;
  2. 12 consecutive stalls of 1.5 periods with --max-misses 10: exactly 12 execution misses, the
     safe state entered once and left once, and tracking recovers;
  3. one stall of 30 periods, beyond both watchdogs (20 ms): the plant's command watchdog puts the
     brakes on, the controller enters its safe state for the stall (not for a diverged estimate:
     predicting through the gap would follow an arm that did not move), both leave their safe
     states once and tracking recovers;
  4. the plant's loop stalls 40 times for 5 periods (one every 50 steps): it makes the periods
     up and sends the sensor sets it owes (no joint frame lost at the controller), the
     controller's observer follows the samples' time: no diverged estimate, no safe state,
     joint error after 1 s below 0.01 rad.
Late wake-ups caused by the operating system may add wake-up misses, and on this virtual machine
the host can also take the CPU away in the middle of a cycle (cyclictest sees stalls of up to
8 ms), which the guest cannot tell from our own execution; such misses in cycles without an
injected stall are reported, not asserted. Every injected stall must be detected as a miss
caused by execution, exactly. A stall of the machine beyond the watchdogs trips them by design:
a safe state that analyze.safe_entries() explains by such a stall is printed and allowed for.      check_stall.py BUILD_DIR OUT_DIR
"""
import pathlib
import subprocess
import sys

import numpy as np

ROOT = pathlib.Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "tools"))
from analyze import read_log, safe_entries, series  # noqa: E402
from checks import report  # noqa: E402

EV_SAFE_ENTERED, EV_SAFE_LEFT, EV_DEADLINE_MISS, EV_COMMAND_TIMEOUT, EV_ESTIMATE = 3, 4, 5, 7, 19


def run(build, out, stall, extra=(), node="controller"):
    cmd = [sys.executable, str(ROOT / "tools" / "run_stack.py"), "--build-dir", build, "--out", str(out),
           "--model", "amm", "--duration", "3", "--quiet", f"--{node}-arg=--inject-stall={stall}"]
    cmd += [f"--controller-arg={x}" for x in extra]
    r = subprocess.run(cmd, capture_output=True, text=True)
    return r.returncode, read_log(str(out / "telemetry.lcmlog"))


def late_error(lg, t_from):
    s = series(lg)
    w = s["t"] >= t_from
    return float(max(np.abs(s["th1"] - s["th1_ref"])[w].max(), np.abs(s["th2"] - s["th2_ref"])[w].max()))


def machine_stalls(lg, name):
    """Safe states that a stall of a loop beyond half the watchdog explains; printed."""
    entries = [x for x in safe_entries(lg) if x["explained"]]
    for x in entries:
        print(f"{name}: safe state at t = {x['t']:.3f} s after a {x['stall_ms']:.1f} ms stall: {x['cause'][1]}")
    return len(entries)


def main() -> int:
    build, out = sys.argv[1], pathlib.Path(sys.argv[2])
    checks = []
    # 1. one stall of 3.5 periods at cycle 1000
    rc, lg = run(build, out / "single", "1000:3.5")
    tim = lg["UFM_TIMING_CTRL"]
    ev = lg["UFM_EVENTS"]
    print(f"single: telemetry gaps {lg['gaps']}")
    injected = [m for m in tim if m.injected_stall_ns > 0]
    exec_miss = [m for m in injected if m.miss_cause == 2]
    other = [m for m in tim if m.miss_cause == 2 and m.injected_stall_ns == 0]
    after = [m for m in tim if exec_miss and m.cycle > exec_miss[0].cycle][:1]
    ctl_ev = [e for e in ev if e.node == "controller"]
    print(f"single: exit {rc}, injected {len(injected)}, detected {len(exec_miss)}, other execution misses "
          f"{len(other)}, wake-up misses {tim[-1].misses_wakeup}, skipped after {after[0].skipped if after else None}")
    checks.append(("single: run exits 0", rc == 0))
    checks.append(("single: the one injected stall is one execution miss", len(injected) == 1 and len(exec_miss) == 1))
    checks.append(("single: it happened at the stalled cycle or the one after", bool(exec_miss) and
                   exec_miss[0].exec_ns > 3 * exec_miss[0].period_ns))
    checks.append(("single: 2 releases skipped right after", bool(after) and after[0].skipped == 2))
    checks.append(("single: the miss is an LCM event", any(e.code == EV_DEADLINE_MISS and "execution" in e.text
                                                          for e in ctl_ev)))
    # A stall of the machine beyond the 20 ms watchdogs trips them by design (printed, not failed);
    # the injected 3.5 ms cannot.
    machine = machine_stalls(lg, "single")
    checks.append(("single: no safe state but for a stall of the machine",
                   sum(1 for e in ctl_ev if e.code == EV_SAFE_ENTERED) == machine))
    checks.append(("single: no torque watchdog at the plant but for a stall of the machine",
                   sum(1 for e in ev if e.code == EV_COMMAND_TIMEOUT and e.node == "plant" and e.header.t_sim < 2.9)
                   <= machine))
    e1 = late_error(lg, 1.5)
    print(f"single: max joint error after 1.5 s {e1:.4f} rad")
    checks.append((f"single: stable after the stall ({e1:.4f} rad)", e1 < 0.05))
    # 2. repeated misses force the safe state, and the loop comes back
    rc, lg = run(build, out / "repeated", "1000:1.5:12", ["--max-misses=10"])
    tim = lg["UFM_TIMING_CTRL"]
    ctl_ev = [e for e in lg["UFM_EVENTS"] if e.node == "controller"]
    print(f"repeated: telemetry gaps {lg['gaps']}")
    inj = [m for m in tim if m.injected_stall_ns > 0]
    n_exec = sum(1 for m in inj if m.miss_cause == 2)
    n_other = sum(1 for m in tim if m.miss_cause == 2 and m.injected_stall_ns == 0)
    entered = [e for e in ctl_ev if e.code == EV_SAFE_ENTERED]
    left = [e for e in ctl_ev if e.code == EV_SAFE_LEFT]
    machine = machine_stalls(lg, "repeated")
    print(f"repeated: exit {rc}, injected {len(inj)}, detected {n_exec}, other execution misses {n_other}, "
          f"wake-up misses {tim[-1].misses_wakeup}, safe entered "
          f"{len(entered)} left {len(left)}")
    checks.append(("repeated: run exits 0", rc == 0))
    checks.append(("repeated: all 12 injected stalls are execution misses", len(inj) == 12 and n_exec == 12))
    checks.append(("repeated: safe state entered once, for the misses (and for any stall of the machine)",
                   len(entered) == 1 + machine and
                   any(e.code == EV_DEADLINE_MISS and "repeated" in e.text for e in ctl_ev)))
    checks.append(("repeated: every safe state left", len(left) == len(entered)))
    e2 = late_error(lg, 2.0)
    print(f"repeated: max joint error after 2 s {e2:.4f} rad")
    checks.append((f"repeated: tracking recovers ({e2:.4f} rad)", e2 < 0.05))
    # 3. one stall longer than the watchdogs
    rc, lg = run(build, out / "beyond", "1000:30")
    ev = lg["UFM_EVENTS"]
    ctl_ev = [e for e in ev if e.node == "controller"]
    entered = [i for i, e in enumerate(ctl_ev) if e.code == EV_SAFE_ENTERED]
    causes = [ctl_ev[i - 1].text for i in entered]
    left = [e for e in ctl_ev if e.code == EV_SAFE_LEFT]
    # The injected stall is one entry a stall explains; the machine's own would be more.
    machine = machine_stalls(lg, "beyond") - 1
    braked = [e for e in ev if e.node == "plant" and e.code == EV_COMMAND_TIMEOUT and e.header.t_sim < 2.9]
    e3 = late_error(lg, 1.5)
    print(f"beyond: exit {rc}, safe entered {len(entered)} ({causes}), left {len(left)}, plant command timeouts "
          f"{len(braked)}, max joint error after 1.5 s {e3:.4f} rad, telemetry gaps {lg['gaps']}")
    checks.append(("beyond: run exits 0", rc == 0))
    checks.append(("beyond: the plant's command watchdog tripped once", 1 <= len(braked) <= 1 + max(machine, 0)))
    checks.append(("beyond: safe state entered once, for the stall",
                   len(entered) == 1 + max(machine, 0) and causes[0].startswith("control loop stalled")))
    checks.append(("beyond: every safe state left", len(left) == len(entered)))
    checks.append((f"beyond: tracking recovers ({e3:.4f} rad)", e3 < 0.05))
    # 4. the plant's loop stalls: 40 times 5 periods, one every 50 steps from 0.5 s on
    rc, lg = run(build, out / "plant", "500:5:40:50", node="plant")
    ev = lg["UFM_EVENTS"]
    ptim = lg["UFM_TIMING_PLANT"]
    made_up = sum(m.skipped for m in ptim if m.cycle >= 500)
    ctl_bus = [b for b in lg["UFM_BUS_STATS"] if b.node == "controller"]
    lost = ctl_bus[-1].rx_lost if ctl_bus else -1
    machine = machine_stalls(lg, "plant")
    entered = [e for e in ev if e.node == "controller" and e.code == EV_SAFE_ENTERED]
    diverged = [e for e in ev if e.node == "controller" and e.code == EV_ESTIMATE]
    e4 = late_error(lg, 1.0)
    print(f"plant: exit {rc}, periods made up after its stalls {made_up}, joint frames lost at the controller "
          f"{lost}, safe entered {len(entered)}, diverged {len(diverged)}, max joint error after 1 s {e4:.4f} rad")
    checks.append(("plant: run exits 0", rc == 0))
    checks.append((f"plant: its stalls were made up ({made_up} periods, at least 160)", made_up >= 160))
    checks.append((f"plant: it sent the sensor sets it owed (no frame lost at the controller: {lost})", lost == 0))
    checks.append(("plant: no diverged estimate", not diverged))
    checks.append(("plant: no safe state but for a stall of the machine", len(entered) == machine))
    checks.append((f"plant: tracking as without the stalls ({e4:.4f} rad, below 0.01)", e4 < 0.01))
    return report(checks)


if __name__ == "__main__":
    sys.exit(main())
