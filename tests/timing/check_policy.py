"""The deadline and fault policy in virtual time (tools/vstack: both nodes in real-time mode on
virtual clocks and an in-memory bus, AMM plant). Nothing here depends on the machine: every
figure is exact and the same on every run, so every check is an equality or a bound on a
deterministic value.      check_policy.py BUILD_DIR OUT_DIR

The schedule (vstack's defaults, given explicitly below): the controller's cycle k is released at
T0 + 1.3 ms + k ms, the plant's step s at T0 + 201 ms + s ms; sensor_timeout = torque_timeout =
20 ms ([controller], [plant_process]); recover_frames = 10.

  clean      no fault: no miss, no safe state, no watchdog.
  single     one stall of 3.5 periods at cycle 1000: one execution miss there (exec 3.5 ms), the
             next cycle is 1003 and reports 2 skipped releases, no safe state, no watchdog.
  repeated   12 stalls of 1.5 periods from cycle 1000, --max-misses 10: 12 execution misses, the
             safe state entered once, at the 10th, "repeated deadline misses", and left once.
  beyond     a stall of 30 periods at cycle 1000: the safe state for the stall ("29 releases
             skipped"), the plant's command watchdog at T0 + 1022 ms (21 ms after it took the
             last command), both recover.
  plant      the plant's loop stalls 40 x 5 periods, one every 50 steps: 160 periods made up, each
             with its sensor set (no joint frame lost), no diverged estimate, no safe state.
  late5      the controller off the CPU 5 ms: one wake-up miss, 3 releases skipped, no safe state,
             no watchdog (5 ms < 20 ms).
  late25     the controller off the CPU 25 ms: the plant's watchdog at 21 ms, the controller told
             by the plant's status (EV_PLANT_BRAKED) and safe, both recover.
  plant30    the plant off the CPU 30 ms: the controller's sensor timeout at 21 ms of silence.
  machine30  both loops off the CPU 30 ms (a stall of the machine): the controller safe for its
             stall ("28 releases skipped"); the plant's watchdog does not trip (the command that
             waited for it is there when it wakes); both recover.
  outage     the bus down for 1 s: both nodes say EV_BUS_ERROR, the controller's sensor timeout
             and the plant's command timeout each once, 20.3 and 21 ms into it (21 ms after the
             last frame each took); the plant in SAFE with zero
             torque and the joints held through it; after the up the controller leaves its safe
             state, then the plant its brakes; tracking recovers; no other trip.
  kill_plant the plant killed at 1.0 s and started again at 1.5 s: the controller's sensor timeout
             21 ms after the plant's last sensor set, the plant's time jump seen (EV_PEER_BACK), recovery.
  kill_ctl   the controller killed at 1.0 s and started again at 1.5 s: the plant's command
             watchdog 21 ms after the kill (brakes on, joints held), off again once the new
             controller runs, which never enters its safe state.
  braked     bursts of 40 lost commands at the plant (check_plant_braked.py's faults): each
             braking of its command watchdog told to the controller by the plant's status in the
             controller's next cycle (1.3 ms later), its safe state for it (EV_PLANT_BRAKED), no
             diverged estimate, every safe state left, tracking after 1 s below 0.05 rad.
Every run: both nodes end normally, no telemetry gap, every value finite; and one run repeated
gives the same bytes.
"""
import hashlib
import json
import math
import pathlib
import subprocess
import sys

import numpy as np

ROOT = pathlib.Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "tools"))
from analyze import read_log, series, vstack_logs  # noqa: E402
from checks import report  # noqa: E402

from ufm import event_t, plant_truth_t  # noqa: E402

EV_STARTED, EV_STOPPED, EV_SAFE_ENTERED, EV_SAFE_LEFT = (event_t.EV_STARTED, event_t.EV_STOPPED,
                                                        event_t.EV_SAFE_ENTERED, event_t.EV_SAFE_LEFT)
EV_DEADLINE_MISS, EV_SENSOR_TIMEOUT, EV_COMMAND_TIMEOUT = (event_t.EV_DEADLINE_MISS, event_t.EV_SENSOR_TIMEOUT,
                                                           event_t.EV_COMMAND_TIMEOUT)
EV_BUS_ERROR, EV_PEER_BACK, EV_ESTIMATE, EV_PLANT_BRAKED = (event_t.EV_BUS_ERROR, event_t.EV_PEER_BACK,
                                                           event_t.EV_ESTIMATE, event_t.EV_PLANT_BRAKED)
T0 = 1_000_000_000          # [ns] vstack's virtual clocks start here
MS = 1_000_000
CTL0 = T0 + 1.3 * MS        # the controller's cycle 0
PLANT0 = T0 + 201 * MS      # the plant's step 0
DURATION = 3.0
BASE = ["--model", "amm", "--duration", str(DURATION), "--phase-us", "300", "--plant-start", "0.2"]
TRACK = 0.05                # [rad] joint error once recovered (the real-time tests' bound)


def vrun(build, out, name, *args):
    d = out / name
    d.mkdir(parents=True, exist_ok=True)
    for f in d.glob("*.lcmlog"):
        f.unlink()
    cmd = [str(pathlib.Path(build) / "tools" / "vstack"), "--config", str(ROOT / "config" / "ufm.ini"),
           "--out", str(d), *BASE, *args]
    r = subprocess.run(cmd, capture_output=True, text=True)
    (d / "vstack.log").write_text(r.stdout + r.stderr)
    summary = json.loads(r.stdout.strip().splitlines()[-1]) if r.returncode == 0 and r.stdout.strip() else {}
    lg = read_log(vstack_logs(d)) if r.returncode == 0 else None
    return r.returncode, lg, summary, d


def events(lg, node=None, code=None):
    return [e for e in lg["UFM_EVENTS"] if (node is None or e.node == node) and (code is None or e.code == code)]


def at_ms(e):
    """An event's virtual time [ms from T0]."""
    return (e.header.t_mono_ns - T0) / MS


def nonfinite(v):
    if isinstance(v, float):
        return not math.isfinite(v)
    if isinstance(v, (list, tuple)):
        return any(nonfinite(x) for x in v)
    if hasattr(v, "__slots__"):
        return any(nonfinite(getattr(v, s)) for s in v.__slots__)
    return False


def late_error(lg, t_from):
    """Largest true joint error against the reference from mission time t_from on [rad]."""
    s = series(lg)
    w = s["t"] >= t_from
    return float(max(np.abs(s["th1"] - s["th1_ref"])[w].max(), np.abs(s["th2"] - s["th2_ref"])[w].max()))


def common(tag, rc, lg, checks, plant_stops=1, ctl_stops=1):
    checks.append((f"{tag}: vstack exits 0 ({rc})", rc == 0))
    if lg is None:
        return False
    checks.append((f"{tag}: no telemetry gap ({lg['gaps']})", not any(lg["gaps"].values())))
    bad = sum(1 for ch in ("UFM_CTRL_STATE", "UFM_PLANT_TRUTH") for m in lg[ch] if nonfinite(m))
    checks.append((f"{tag}: every controller state and plant truth finite ({bad} not)", bad == 0))
    stops = {n: [e.text for e in events(lg, n, EV_STOPPED)] for n in ("controller", "plant")}
    checks.append((f"{tag}: both nodes finished ({stops})",
                   stops["plant"] == ["plant finished"] * plant_stops and
                   stops["controller"] == ["controller finished"] * ctl_stops))
    return True


def misses(lg, cause=None):
    return [m for m in lg["UFM_TIMING_CTRL"] if m.miss_cause != 0 and (cause is None or m.miss_cause == cause)]


def check_clean(build, out, checks):
    rc, lg, _, _ = vrun(build, out, "clean")
    if not common("clean", rc, lg, checks):
        return None
    odd = [(e.node, e.code, e.text) for e in lg["UFM_EVENTS"] if e.code not in (EV_STARTED, EV_STOPPED, EV_SAFE_LEFT)]
    checks.append((f"clean: no miss, safe state or watchdog ({odd})", not odd and not misses(lg)))
    e = late_error(lg, 1.5)
    print(f"clean: max joint error after 1.5 s {e:.5f} rad")
    return e


def check_single(build, out, checks, clean_err):
    rc, lg, _, _ = vrun(build, out, "single", "--inject-stall", "1000:3.5")
    if not common("single", rc, lg, checks):
        return
    tim = lg["UFM_TIMING_CTRL"]
    ex = misses(lg, 2)
    nxt = [m for m in tim if m.cycle > 1000][:1]
    checks.append((f"single: one execution miss, at cycle 1000, exec 3.5 ms "
                   f"({[(m.cycle, m.exec_ns) for m in ex]})",
                   [(m.cycle, m.exec_ns, m.injected_stall_ns) for m in ex] == [(1000, 3_500_000, 3_500_000)]))
    checks.append((f"single: no other miss of any cause ({len(misses(lg)) - len(ex)})", len(misses(lg)) == 1))
    checks.append((f"single: the next cycle is 1003, 2 releases skipped ({[(m.cycle, m.skipped) for m in nxt]})",
                   [(m.cycle, m.skipped) for m in nxt] == [(1003, 2)]))
    ev = events(lg, "controller", EV_DEADLINE_MISS)
    checks.append((f"single: the miss is one event ({[e.text for e in ev]})",
                   [e.text for e in ev] == ["deadline miss at cycle 1000 (execution, exec 3.500 ms)"]))
    checks.append(("single: no safe state, no watchdog", not events(lg, None, EV_SAFE_ENTERED) and
                   not events(lg, "plant", EV_COMMAND_TIMEOUT) and not events(lg, "controller", EV_SENSOR_TIMEOUT)))
    e = late_error(lg, 1.5)
    print(f"single: max joint error after 1.5 s {e:.5f} rad (clean {clean_err:.5f})")
    checks.append((f"single: tracks as the clean run after 1.5 s ({e:.5f} rad, within 10 % of {clean_err:.5f})",
                   clean_err is not None and e <= 1.1 * clean_err))


def check_repeated(build, out, checks):
    rc, lg, _, _ = vrun(build, out, "repeated", "--inject-stall", "1000:1.5:12", "--max-misses", "10")
    if not common("repeated", rc, lg, checks):
        return
    ex = misses(lg, 2)
    inj = [m for m in lg["UFM_TIMING_CTRL"] if m.injected_stall_ns > 0]
    print(f"repeated: stalled cycles {[m.cycle for m in inj]}, execution misses {[m.cycle for m in ex]}")
    checks.append((f"repeated: 12 stalls, each an execution miss ({len(inj)}, {len(ex)})",
                   len(inj) == 12 and [m.cycle for m in ex] == [m.cycle for m in inj]))
    entered = events(lg, "controller", EV_SAFE_ENTERED)
    cause = [e for e in events(lg, "controller", EV_DEADLINE_MISS) if e.text == "repeated deadline misses"]
    tenth = ex[9] if len(ex) >= 10 else None
    # The safe state follows the 10th miss in the same cycle: its deadline, plus the cycle's end.
    checks.append((f"repeated: safe state entered once, for the 10th miss (cycle {tenth and tenth.cycle})",
                   len(entered) == 1 and len(cause) == 1 and tenth is not None and
                   cause[0].header.t_mono_ns == entered[0].header.t_mono_ns ==
                   tenth.header.t_mono_ns + tenth.wakeup_latency_ns + tenth.exec_ns))
    left = events(lg, "controller", EV_SAFE_LEFT)
    checks.append((f"repeated: left once, after ({[at_ms(e) for e in left]})",
                   len(left) == 1 and entered and left[0].header.t_mono_ns > entered[0].header.t_mono_ns))
    e = late_error(lg, 2.0)
    checks.append((f"repeated: tracking recovers ({e:.5f} rad after 2 s, bound {TRACK})", e < TRACK))


def check_beyond(build, out, checks):
    rc, lg, _, _ = vrun(build, out, "beyond", "--inject-stall", "1000:30")
    if not common("beyond", rc, lg, checks):
        return
    entered = events(lg, "controller", EV_SAFE_ENTERED)
    stall = [e.text for e in events(lg, "controller", EV_DEADLINE_MISS) if e.text.startswith("control loop stalled")]
    checks.append((f"beyond: safe state once, for the stall ({stall})",
                   len(entered) == 1 and stall == ["control loop stalled: 29 releases skipped (30.0 ms), beyond sensor_timeout"]))
    # The last command before the stall (cycle 999, sent at 1000.3 ms) reached the plant at its
    # release of 1001 ms; 21 ms later the age exceeds torque_timeout.
    trip = events(lg, "plant", EV_COMMAND_TIMEOUT)
    checks.append((f"beyond: the plant's command watchdog once, at 1022 ms ({[at_ms(e) for e in trip]})",
                   [at_ms(e) for e in trip] == [1022.0]))
    left_c, left_p = events(lg, "controller", EV_SAFE_LEFT), events(lg, "plant", EV_SAFE_LEFT)
    checks.append((f"beyond: the controller recovers, then the plant lets go ({[at_ms(e) for e in left_c]}, "
                   f"{[at_ms(e) for e in left_p]})",
                   len(left_c) == 1 and len(left_p) == 2 and left_p[-1].header.t_mono_ns > left_c[0].header.t_mono_ns))
    checks.append(("beyond: no diverged estimate", not events(lg, "controller", EV_ESTIMATE)))
    e = late_error(lg, 1.5)
    checks.append((f"beyond: tracking recovers ({e:.5f} rad after 1.5 s, bound {TRACK})", e < TRACK))
    return lg


def check_plant(build, out, checks):
    rc, lg, _, _ = vrun(build, out, "plant", "--plant-stall", "500:5:40:50")
    if not common("plant", rc, lg, checks):
        return
    made_up = sum(m.skipped for m in lg["UFM_TIMING_PLANT"])
    lost = [b.rx_lost for b in lg["UFM_BUS_STATS"] if b.node == "controller"][-1:]
    checks.append((f"plant: 160 periods made up ({made_up})", made_up == 160))
    checks.append((f"plant: every owed sensor set sent (joint frames lost at the controller {lost})", lost == [0]))
    checks.append(("plant: no diverged estimate, no safe state, no watchdog",
                   not events(lg, None, EV_SAFE_ENTERED) and not events(lg, None, EV_ESTIMATE) and
                   not events(lg, None, EV_SENSOR_TIMEOUT) and not events(lg, None, EV_COMMAND_TIMEOUT)))
    e = late_error(lg, 1.0)
    checks.append((f"plant: tracking as without the stalls ({e:.5f} rad after 1 s, below 0.01)", e < 0.01))


def check_late(build, out, checks):
    rc, lg, _, _ = vrun(build, out, "late5", "--preempt", "controller:1.5:5")
    if common("late5", rc, lg, checks):
        wk = misses(lg)
        nxt = [m for m in lg["UFM_TIMING_CTRL"] if wk and m.cycle > wk[0].cycle][:1]
        checks.append((f"late5: one wake-up miss, 5 ms late ({[(m.cycle, m.miss_cause, m.wakeup_latency_ns) for m in wk]})",
                       [(m.miss_cause, m.wakeup_latency_ns) for m in wk] == [(1, 4_700_000)]))
        # Woken at 1505.0 ms for the release of 1500.3: the next cycle takes the latest past
        # release, 1503 (1504.3 ms), and skips 1500-1502.
        checks.append((f"late5: then 3 releases skipped ({[(m.cycle, m.skipped) for m in nxt]})",
                       [(m.cycle, m.skipped) for m in nxt] == [(1503, 3)]))
        checks.append(("late5: no safe state, no watchdog", not events(lg, None, EV_SAFE_ENTERED) and
                       not events(lg, "plant", EV_COMMAND_TIMEOUT)))
    rc, lg, _, _ = vrun(build, out, "late25", "--preempt", "controller:1.5:25")
    if common("late25", rc, lg, checks):
        trip = events(lg, "plant", EV_COMMAND_TIMEOUT)
        # Its last command before 1500 ms left at 1499.3 and was taken at 1500.0.
        checks.append((f"late25: the plant's watchdog at 1521 ms ({[at_ms(e) for e in trip]})",
                       [at_ms(e) for e in trip] == [1521.0]))
        braked = events(lg, "controller", EV_PLANT_BRAKED)
        entered = events(lg, "controller", EV_SAFE_ENTERED)
        checks.append((f"late25: the controller, woken at 1525 ms, told by the plant's status "
                       f"({[at_ms(e) for e in braked]}) and safe once",
                       [at_ms(e) for e in braked] == [1525.0] and len(entered) == 1))
        checks.append(("late25: both recover", len(events(lg, "controller", EV_SAFE_LEFT)) == 1 and
                       len(events(lg, "plant", EV_SAFE_LEFT)) == 2))
        e = late_error(lg, 2.0)
        checks.append((f"late25: tracking recovers ({e:.5f} rad after 2 s)", e < TRACK))
    rc, lg, _, _ = vrun(build, out, "plant30", "--preempt", "plant:1.5:30")
    if common("plant30", rc, lg, checks):
        to = events(lg, "controller", EV_SENSOR_TIMEOUT)
        checks.append((f"plant30: the controller's sensor timeout at 1520.3 ms ({[(at_ms(e), e.text) for e in to]})",
                       [(at_ms(e), e.text) for e in to] == [(1520.3, "no joint frame for 21.0 ms: sensor timeout")]))
        checks.append(("plant30: recovered", len(events(lg, "controller", EV_SAFE_LEFT)) == 1))
    rc, lg, _, _ = vrun(build, out, "machine30", "--preempt", "both:1.5:30")
    if common("machine30", rc, lg, checks):
        stall = [e.text for e in events(lg, "controller", EV_DEADLINE_MISS) if e.text.startswith("control loop")]
        checks.append((f"machine30: the controller safe once, for its stall ({stall})",
                       stall == ["control loop stalled: 28 releases skipped (29.0 ms), beyond sensor_timeout"] and
                       len(events(lg, "controller", EV_SAFE_ENTERED)) == 1))
        checks.append(("machine30: the plant's watchdog does not trip", not events(lg, "plant", EV_COMMAND_TIMEOUT)))
        checks.append(("machine30: recovered", len(events(lg, "controller", EV_SAFE_LEFT)) == 1))
        e = late_error(lg, 2.0)
        checks.append((f"machine30: tracking recovers ({e:.5f} rad after 2 s)", e < TRACK))


def check_outage(build, out, checks):
    rc, lg, _, _ = vrun(build, out, "outage", "--outage", "1.5:1.0", "--duration", "4")
    if not common("outage", rc, lg, checks):
        return
    down, up = 1500.0, 2500.0
    bus = {e.node for e in events(lg, None, EV_BUS_ERROR) if down <= at_ms(e) < up}
    checks.append((f"outage: both nodes report it as EV_BUS_ERROR ({sorted(bus)})", bus == {"controller", "plant"}))
    to = events(lg, "controller", EV_SENSOR_TIMEOUT)
    ct = events(lg, "plant", EV_COMMAND_TIMEOUT)
    print(f"outage: sensor timeouts {[at_ms(e) for e in to]}, command timeouts {[at_ms(e) for e in ct]}")
    # The last joint frame before the down: the plant's step at 1499 ms, taken at 1499.3 ms.
    checks.append((f"outage: one sensor timeout, 20.3 ms into it ({[at_ms(e) for e in to]})",
                   [at_ms(e) for e in to] == [1520.3]))
    # The last command, sent at 1499.3 ms: at 1500 ms the plant's sensor frames are refused (the
    # send takes the down, as on SocketCAN), its drain then takes the command queued before it.
    checks.append((f"outage: one command timeout, 21 ms into it ({[at_ms(e) for e in ct]})",
                   [at_ms(e) for e in ct] == [1521.0]))
    held = [m for m in lg["UFM_PLANT_TRUTH"] if (1521 * MS + T0) < m.header.t_mono_ns < (up * MS + T0)]
    th = np.array([m.theta for m in held])
    tau = max(abs(x) for m in held for x in m.tau_applied)
    modes = {m.mode for m in held}
    checks.append((f"outage: the plant safe through it ({len(held)} periods, modes {modes}, |tau| {tau}, "
                   f"joints moved {np.abs(th - th[0]).max():.1e} rad)",
                   len(held) > 900 and modes == {plant_truth_t.MODE_SAFE} and tau == 0.0 and np.abs(th - th[0]).max() < 1e-6))
    left_c = [at_ms(e) for e in events(lg, "controller", EV_SAFE_LEFT)]
    left_p = [at_ms(e) for e in events(lg, "plant", EV_SAFE_LEFT)]
    checks.append((f"outage: after the up the controller leaves its safe state, then the plant its brakes "
                   f"({left_c}, {left_p})",
                   len(left_c) == 1 and left_c[0] > up and len(left_p) == 2 and left_p[1] > left_c[0]))
    others = [(e.node, e.code) for e in lg["UFM_EVENTS"] if e.code in (EV_SENSOR_TIMEOUT, EV_COMMAND_TIMEOUT)
              and not down <= at_ms(e) < up]
    checks.append((f"outage: no watchdog outside it ({others})", not others))
    tx = {b.node: b.tx_failed for b in lg["UFM_BUS_STATS"]}
    checks.append((f"outage: both nodes' frames refused while down, counted ({tx})",
                   tx.get("controller", 0) > 900 and tx.get("plant", 0) > 900))
    e = late_error(lg, (left_c[0] - 201) / 1e3 + 0.5 if left_c else 0.0)
    checks.append((f"outage: tracking recovers: {e:.5f} rad from 0.5 s after the recovery (bound {TRACK})", e < TRACK))


def check_kill(build, out, checks):
    rc, lg, summary, d = vrun(build, out, "kill_plant", "--kill", "plant:1.0:1.5")
    if common("kill_plant", rc, lg, checks):
        to = events(lg, "controller", EV_SENSOR_TIMEOUT)
        # Killed before its step at 1000 ms: the last sensor set left at 999 ms, taken at 999.3.
        checks.append((f"kill_plant: the controller's sensor timeout at 1020.3 ms ({[at_ms(e) for e in to]})",
                       [at_ms(e) for e in to] == [1020.3]))
        back = events(lg, "controller", EV_PEER_BACK)
        checks.append((f"kill_plant: the restarted plant's time jump seen ({[e.text for e in back]})",
                       len(back) == 1 and "plant restarted" in back[0].text))
        starts = [e for e in events(lg, "plant", EV_STARTED)]
        left = [e for e in events(lg, "controller", EV_SAFE_LEFT) if e.header.t_mono_ns > T0 + 1500 * MS]
        checks.append((f"kill_plant: two plant starts ({summary.get('plant_starts')}), the controller runs again "
                       f"({[at_ms(e) for e in left]})", len(starts) == 2 and len(left) == 1))
        # recover_frames = 10 fresh sets of the new plant: its first at 1501 ms, the tenth at 1510.
        checks.append((f"kill_plant: ... after recover_frames of the new plant's sets, at 1510.3 ms",
                       [at_ms(e) for e in left] == [1510.3]))
        safe = [m for m in lg["UFM_CTRL_STATE"] if m.mode == 2]
        checks.append((f"kill_plant: every one of the {len(safe)} cycles in SAFE commands zero torque",
                       safe and all(m.tau_cmd[0] == 0.0 and m.tau_cmd[1] == 0.0 for m in safe)))
        e = late_error(lg, 1.0)
        checks.append((f"kill_plant: the new plant's run tracked from 1 s of its time ({e:.5f} rad)", e < TRACK))
    rc, lg, summary, d = vrun(build, out, "kill_ctl", "--kill", "controller:1.0:1.5")
    if common("kill_ctl", rc, lg, checks):
        trip = events(lg, "plant", EV_COMMAND_TIMEOUT)
        # The killed controller's last command: cycle 998, sent at 999.3 ms, taken at 1000.0 ms.
        checks.append((f"kill_ctl: the plant's command watchdog at 1021 ms ({[at_ms(e) for e in trip]})",
                       [at_ms(e) for e in trip] == [1021.0]))
        starts = events(lg, "controller", EV_STARTED)
        off = [e for e in events(lg, "plant", EV_SAFE_LEFT) if e.header.t_mono_ns > T0 + 1500 * MS]
        checks.append((f"kill_ctl: the new controller starts and the plant lets go again "
                       f"({[at_ms(e) for e in starts]}, {[at_ms(e) for e in off]})",
                       len(starts) == 2 and len(off) == 1 and off[0].header.t_mono_ns > starts[1].header.t_mono_ns))
        checks.append(("kill_ctl: the new controller never enters its safe state",
                       not [e for e in events(lg, "controller", EV_SAFE_ENTERED)]))
        held = [m for m in lg["UFM_PLANT_TRUTH"] if trip and off and
                trip[0].header.t_mono_ns < m.header.t_mono_ns < off[0].header.t_mono_ns]
        th = np.array([m.theta for m in held]) if held else np.zeros((1, 2))
        checks.append((f"kill_ctl: braked in all {len(held)} periods until then, zero torque, joints still "
                       f"({np.abs(th - th[0]).max():.1e} rad)",
                       len(held) > 400 and all(m.mode == plant_truth_t.MODE_SAFE and m.tau_applied == (0.0, 0.0)
                                               for m in held) and np.abs(th - th[0]).max() < 1e-9))


def check_braked(build, out, checks):
    rc, lg, _, _ = vrun(build, out, "braked", "--plant-faults", "loss=0.0005,burst=40,seed=3")
    if not common("braked", rc, lg, checks):
        return
    end = max(e.header.t_mono_ns for e in events(lg, "controller"))
    trips = [e.header.t_mono_ns for e in events(lg, "plant", EV_COMMAND_TIMEOUT) if e.header.t_mono_ns < end - 5 * MS]
    told = [e.header.t_mono_ns for e in events(lg, "controller", EV_PLANT_BRAKED)]
    print(f"braked: the plant braked at {[(t - T0) / MS for t in trips]} ms, the controller told at "
          f"{[(t - T0) / MS for t in told]} ms")
    # The plant brakes in its period at t and says so in the status of its next period (t + 1 ms),
    # which the controller reads in its cycle 0.3 ms after that.
    checks.append((f"braked: the plant braked ({len(trips)} times), each told to the controller 1.3 ms later",
                   trips and [t + 1.3 * MS for t in trips] == told))
    entered, left = events(lg, "controller", EV_SAFE_ENTERED), events(lg, "controller", EV_SAFE_LEFT)
    checks.append((f"braked: a safe state for each, each left ({len(entered)}, {len(left)})",
                   len(entered) == len(trips) == len(left)))
    checks.append(("braked: no diverged estimate", not events(lg, "controller", EV_ESTIMATE)))
    e = late_error(lg, 1.0)
    checks.append((f"braked: tracking after 1 s ({e:.5f} rad, bound {TRACK})", e < TRACK))


def digest(d):
    h = hashlib.sha256()
    import lcm

    for f in vstack_logs(d):
        for ev in lcm.EventLog(str(f), "r"):
            h.update(ev.channel.encode())
            h.update(bytes(ev.data))
    return h.hexdigest()


def main() -> int:
    build, out = sys.argv[1], pathlib.Path(sys.argv[2])
    checks = []
    clean = check_clean(build, out, checks)
    check_single(build, out, checks, clean)
    check_repeated(build, out, checks)
    check_beyond(build, out, checks)
    check_plant(build, out, checks)
    check_late(build, out, checks)
    check_outage(build, out, checks)
    check_kill(build, out, checks)
    check_braked(build, out, checks)
    a = digest(out / "beyond")
    vrun(build, out, "beyond", "--inject-stall", "1000:30")
    b = digest(out / "beyond")
    checks.append((f"the same run again gives the same bytes ({a[:12]}, {b[:12]})", a == b))
    return report(checks)


if __name__ == "__main__":
    sys.exit(main())
