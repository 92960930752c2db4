"""Host half of the vcan interface-down test (vcan_ifdown.sh): judges what vcan_ifdown_guest.sh
ran over vcan0 in the VM while vcan0 was set down and up.     check_ifdown.py DBC WORKDIR

probe      can_ifdown_probe found the kernel as protocol/src/can_socket.c assumes it.
lockstep   vcan0 down for 0.5 s (< the 2 s give-up) from t_sim = 1 s: both exit 0, the plant's
           truth stream stood still through the outage and its sensor sets were refused (so the
           outage did hit the run), no telemetry gaps, all finite, never safe, both nodes
           reported the outage (EV_BUS_ERROR), and the run is the clean run of the same boot:
           equal metrics, bit-identical controller state and plant truth, the same events apart
           from the fault reports (lockstep is deterministic; a re-sent sensor set is the same
           frames, sensor errors included).
real time  vcan0 down for 1 s (10x the 0.1 s watchdogs), the run stopped 3 s after the up. Asserted,
           as no stall or overload of the VM can change it (beside stress-ng the plant's loop
           under TCG takes 3.9 of its 5 ms and starves everything else): both exit 0; no
           telemetry gaps, and each node's EV_STOPPED in the log (nothing lost at its end, where a
           gap cannot show); every controller state and plant truth finite; every controller cycle
           in SAFE commands zero torque; the plant, whenever its watchdog braked it in the outage,
           held in SAFE with zero torque and still joints until the up, and let go after it only
           once the controller ran again; the nodes' sends refused and counted while down; every
           frame on the bus (can_record's log, decoded with protocol/ufm.dbc) decodes, every
           torque command within the limit, none during the outage, frames again after it.
           Printed as measured: that each watchdog tripped in the outage, exactly once and nowhere
           else, each safe entry's cause, whether and how soon both recovered, and the tracking
           error after it - tests/timing/check_policy.py asserts those exactly in virtual time.
"""
import configparser
import json
import math
import pathlib
import sys

import numpy as np

ROOT = pathlib.Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "tools"))
from analyze import decode_bus_log, read_log, run_metrics, safe_entries  # noqa: E402
from checks import report  # noqa: E402

TRACK_BOUND = 0.05   # [rad] true joint error after recovery (the robustness test allows 0.1)
SETTLE = 0.5         # [s] after EV_SAFE_LEFT before the bound applies
DETERMINISTIC = ("UFM_CTRL_STATE", "UFM_PLANT_TRUTH", "UFM_EVENTS")


def nonfinite(v, name=""):
    """Names of the non-finite floats anywhere in a decoded LCM message."""
    if isinstance(v, float):
        return [] if math.isfinite(v) else [name]
    if isinstance(v, (list, tuple)):
        return [n for x in v for n in nonfinite(x, name)]
    if hasattr(v, "__slots__"):
        return [n for s in v.__slots__ for n in nonfinite(getattr(v, s), f"{name}.{s}".lstrip("."))]
    return []


def raw_events(log: pathlib.Path):
    import lcm

    return list(lcm.EventLog(str(log), "r"))


# Frame and bus fault reports (EV_BAD_FRAME, EV_FRAME_*, EV_BUS_ERROR): what the outage itself
# produces, so they are checked for in the outage run, not compared with the clean one.
FAULT_REPORTS = (8, 15, 16, 17, 18)


def payloads(evs) -> dict:
    from ufm import event_t

    out = {}
    for ev in evs:
        if ev.channel in DETERMINISTIC:
            key = ev.channel
            if ev.channel == "UFM_EVENTS":
                m = event_t.decode(ev.data)
                if m.code in FAULT_REPORTS:
                    continue
                key += "/" + m.node
                # The fault reports took sequence numbers: compare the rest of each event.
                out.setdefault(key, []).append((m.header.t_mono_ns, m.header.t_sim, m.severity, m.code, m.count,
                                                m.value, m.text))
                continue
            out.setdefault(key, []).append(bytes(ev.data))
    return out


def last_bus_stats(evs) -> dict:
    from ufm import bus_stats_t

    out = {}
    for ev in evs:
        if ev.channel == "UFM_BUS_STATS":
            m = bus_stats_t.decode(ev.data)
            out[m.node] = m
    return out


def load_run(work: pathlib.Path, name: str):
    d = work / name
    run = json.loads((d / "run.json").read_text()) if (d / "run.json").exists() else {}
    log = d / "telemetry.lcmlog"
    return d, run, (read_log(str(log)) if log.exists() else None), (raw_events(log) if log.exists() else [])


def load_flap(work: pathlib.Path, name: str) -> dict:
    p = work / f"{name}.flap.json"
    return json.loads(p.read_text()) if p.exists() else {}


def common_checks(tag, run, lg, checks):
    checks.append((f"{tag}: both processes exit 0 (plant {run.get('rc_plant')}, controller "
                   f"{run.get('rc_controller')})", run.get("rc_plant") == 0 and run.get("rc_controller") == 0))
    if lg is None:
        checks.append((f"{tag}: a telemetry log came back", False))
        return
    gaps = lg["gaps"]
    checks.append((f"{tag}: no telemetry sequence gaps ({sum(gaps.values())}: {gaps})",
                   all(v == 0 for v in gaps.values())))
    bad = [(ch, n) for ch in ("UFM_CTRL_STATE", "UFM_PLANT_TRUTH") for m in lg[ch] for n in nonfinite(m)]
    checks.append((f"{tag}: every controller state and plant truth value finite "
                   f"({len(lg['UFM_CTRL_STATE'])} + {len(lg['UFM_PLANT_TRUTH'])} messages, {len(bad)} bad "
                   f"{sorted(set(bad))[:5]})", not bad))


def check_lockstep(work, checks):
    from ufm import event_t

    _, clean, lg_c, ev_c = load_run(work, "ls_clean")
    d, down, lg_d, ev_d = load_run(work, "ls_down")
    flap = load_flap(work, "ls_down")
    common_checks("lockstep clean", clean, lg_c, checks)
    common_checks("lockstep down", down, lg_d, checks)
    if lg_c is None or lg_d is None:
        return
    ok_flap = bool(flap.get("trigger")) and "down" in flap and "up" in flap
    checks.append((f"lockstep: vcan0 went down at {flap.get('trigger', {}) and flap['trigger']['what']}", ok_flap))
    if not ok_flap:
        return
    t_down, t_up = flap["down"]["real1"], flap["up"]["real0"]
    # lcm-logger's receive times: the plant publishes its truth once per period it advances.
    rx = np.array([e.timestamp for e in ev_d if e.channel == "UFM_PLANT_TRUTH"]) / 1e6
    k = int(np.argmax(np.diff(rx)))
    still, at = float(rx[k + 1] - rx[k]), float(rx[k] - t_down)
    sim_at = lg_d["UFM_PLANT_TRUTH"][k].header.t_sim
    print(f"lockstep: vcan0 down {t_up - t_down:.3f} s; longest pause of the plant's truth {still:.3f} s, "
          f"from {at:+.3f} s of the down, at t_sim {sim_at:.3f} s")
    checks.append((f"lockstep: the plant stood still through the outage ({still:.3f} s at t_sim {sim_at:.3f})",
                   still >= 0.8 * (t_up - t_down) and rx[k] <= t_up and rx[k + 1] >= t_down))
    bs = last_bus_stats(ev_d)
    tf = {n: m.tx_failed for n, m in bs.items()}
    rep = {n: m.rx_resent for n, m in bs.items()}
    print(f"lockstep: frames refused while down {tf}, re-sent sets/commands received {rep}")
    checks.append((f"lockstep: the plant's re-sent sensor sets were refused while down ({tf.get('plant')})",
                   tf.get("plant", 0) > 0))
    codes = [(e.node, e.code) for e in lg_d["UFM_EVENTS"]]
    unwanted = [c for c in codes if c[1] in (event_t.EV_SAFE_ENTERED, event_t.EV_SENSOR_TIMEOUT,
                                            event_t.EV_COMMAND_TIMEOUT, event_t.EV_PEER_LOST)]
    checks.append((f"lockstep: rode through: no safe state, timeout or lost peer ({unwanted})", not unwanted))
    down_reports = {n for n, c in codes if c == event_t.EV_BUS_ERROR}
    checks.append((f"lockstep: both nodes reported the outage as EV_BUS_ERROR ({sorted(down_reports)})",
                   down_reports == {"controller", "plant"}))
    mc, md = run_metrics(work / "ls_clean"), run_metrics(d)
    keys = sorted(k for k in mc if k != "seq_gaps")
    diff = {k: (mc[k], md.get(k)) for k in keys if mc[k] != md.get(k)}
    print(f"lockstep: clean  E_XY {mc.get('E_XY')}, E_theta {mc.get('E_theta1')}/{mc.get('E_theta2')}, "
          f"t_end {mc.get('t_end')}\nlockstep: down   E_XY {md.get('E_XY')}, E_theta {md.get('E_theta1')}/"
          f"{md.get('E_theta2')}, t_end {md.get('t_end')}")
    checks.append((f"lockstep: metrics equal the clean run's ({len(keys)} compared, differing: {diff})",
                   bool(keys) and not diff))
    pc, pd = payloads(ev_c), payloads(ev_d)
    same = {ch: pc.get(ch) == pd.get(ch) for ch in sorted(set(pc) | set(pd))}
    counts = {ch: len(v) for ch, v in pd.items()}
    checks.append((f"lockstep: bit-identical to the clean run, channel by channel ({counts}; {same})",
                   bool(same) and all(same.values())))


def check_realtime(dbc, work, checks):
    """The outage in real time under TCG: what its 1 s against 0.1 s watchdogs makes certain is
    asserted; what a stall of the VM can change (how many trips, where, how soon the recovery, the
    tracking after it) is printed as measured. tests/timing/check_policy.py asserts all of it
    exactly in virtual time (its outage case)."""
    from ufm import event_t, plant_truth_t

    measured = []

    d, run, lg, evs = load_run(work, "rt_down")
    flap = load_flap(work, "rt_down")
    common_checks("real time", run, lg, checks)
    ok_flap = bool(flap.get("trigger")) and "down" in flap and "up" in flap
    checks.append((f"real time: vcan0 went down ({flap.get('trigger') and flap['trigger']['what']})", ok_flap))
    if lg is None or not ok_flap:
        return
    down0, down1, up0, up1 = (flap["down"]["mono0"], flap["down"]["mono1"], flap["up"]["mono0"], flap["up"]["mono1"])
    print(f"real time: vcan0 down for {up0 - down1:.3f} s")
    # Real-time headers are CLOCK_MONOTONIC, as ifflap.py's instants (one guest, one clock).
    ev = [(e.node, e.code, e.header.t_mono_ns * 1e-9, e.text) for e in lg["UFM_EVENTS"]
          if e.code != event_t.EV_DEADLINE_MISS]
    for n, c, t, text in ev:
        print(f"  event {n:10s} {c:2d} at {t - down1:+7.3f} s of the down: {text}")

    def times(node, code):
        return [t for n, c, t, _ in ev if n == node and c == code]

    c_end = lg["UFM_CTRL_STATE"][-1].header.t_mono_ns * 1e-9
    cfg = configparser.ConfigParser(inline_comment_prefixes=(";",))
    cfg.read(d / "config.ini")
    sensor_timeout = float(cfg["controller"]["sensor_timeout"])
    torque_timeout = float(cfg["plant_process"]["torque_timeout"])
    # A watchdog outside the outage may only have tripped because its sender really fell silent:
    # TCG on a busy host can stop the whole VM for longer than a watchdog (187 ms seen). A node's
    # frames leave at its deadlines plus wake-up latency (its loop timing tells both).
    sends = {n: np.sort([(m.header.t_mono_ns + m.wakeup_latency_ns) * 1e-9 for m in lg[ch]])
             for n, ch in (("plant", "UFM_TIMING_PLANT"), ("controller", "UFM_TIMING_CTRL"))}

    def silence(node, t):
        """The longest pause of NODE's sending in the 0.5 s before t, up to t."""
        x = sends[node]
        x = np.append(x[(x > t - 0.5) & (x < t)], t)
        return float(np.diff(x).max()) if len(x) > 1 else 0.5

    def stray(times_, sender, limit):
        """Trips outside the outage (and before the run's end) that no silence of the sender explains."""
        out = [t for t in times_ if not down0 < t < up1 and t <= c_end]
        for t in out:
            print(f"  outside the outage at {t - down1:+.3f} s: the {sender} had been silent {silence(sender, t):.3f} s")
        return [t for t in out if silence(sender, t) < 0.8 * limit]

    st, se, sl = (times("controller", event_t.EV_SENSOR_TIMEOUT), times("controller", event_t.EV_SAFE_ENTERED),
                  times("controller", event_t.EV_SAFE_LEFT))
    in_out = [t for t in st if down0 < t < up1]
    st_stray = stray(st, "plant", sensor_timeout)
    measured.append((f"the controller's EV_SENSOR_TIMEOUT in the outage, "
                     f"{in_out[0] - down1 if in_out else float('nan'):.3f} s after the down (sensor_timeout "
                     f"{sensor_timeout} s)", len(in_out) >= 1))
    measured.append((f"exactly one in the outage, none outside but for a silent plant ({len(in_out)} in, "
                     f"{len(st) - len(in_out)} other, {len(st_stray)} unexplained)", len(in_out) == 1 and not st_stray))
    # A stall of a loop beyond the watchdog trips it by design: such an entry is printed, not failed.
    stalls = [x for x in safe_entries(lg, sensor_timeout) if x["explained"]]
    for x in stalls:
        print(f"  safe state after a {x['stall_ms']:.1f} ms stall of a loop: {x['cause'][1]}")
    measured.append((f"each EV_SAFE_ENTERED of the controller comes with its sensor timeout "
                   f"({len(se)} for {len(st)}) or after a stall of the machine ({len(stalls)})",
                   len(se) <= len(st) + len(stalls) and
                   all(any(abs(a - b) < 1e-3 for b in st) or any(abs(a - x["t_mono_ns"] * 1e-9) < 1e-3 for x in stalls)
                       for a in se)))
    left = [t for t in sl if t > up0]
    measured.append((f"the controller's EV_SAFE_LEFT after the up, "
                     f"{left[0] - up0 if left else float('nan'):.3f} s later", bool(left)))
    measured.append((f"the controller left its safe state within 2 s of the up", bool(left) and left[0] < up1 + 2.0))
    pc, pl, ps = (times("plant", event_t.EV_COMMAND_TIMEOUT), times("plant", event_t.EV_SAFE_LEFT),
                  times("plant", event_t.EV_SAFE_ENTERED))
    pc_out = [t for t in pc if down0 < t < up1]
    # The run's end is another silence: after the controller's last cycle the plant brakes again.
    pc_stray = stray(pc, "controller", torque_timeout)
    measured.append((f"the plant's EV_COMMAND_TIMEOUT (brakes on) in the outage, "
                     f"{pc_out[0] - down1 if pc_out else float('nan'):.3f} s after the down (torque_timeout "
                     f"{torque_timeout} s)", len(pc_out) >= 1))
    measured.append((f"exactly one command timeout in the outage, none other before the run's end but for a silent "
                     f"controller ({len(pc_out)} in, {len(pc_stray)} unexplained)", len(pc_out) == 1 and not pc_stray))
    pl_after = [t for t in pl if t > up0]
    measured.append((f"the plant leaves its safe state after the up, "
                     f"{pl_after[0] - up0 if pl_after else float('nan'):.3f} s later", bool(pl_after)))
    # The brakes come off only on a command in RUN: never before the controller is running again.
    checks.append((f"real time: the plant let go after the up only after the controller ran again "
                   f"({[round(t - up0, 3) for t in pl_after]} s, controller {[round(t - up0, 3) for t in left]} s)",
                   not pl_after or (bool(left) and pl_after[0] >= left[0])))
    # Braking follows a safe state of the controller (its final one at the run's end) or the
    # plant's own command timeout (which it reports as a safe entry too).
    ps_stray = [t for t in ps if not any(0 <= t - b < 0.5 for b in se) and not any(abs(t - c) < 1e-3 for c in pc)
                and t <= c_end]
    measured.append((f"the plant braked only after the controller went safe or on its timeout "
                   f"({[round(t - down1, 3) for t in ps]}, {len(ps_stray)} not)", not ps_stray))
    # The plant's safe torque: brakes on, zero torque, joints held, from the timeout until the bus is
    # back. (A truth message carries its period's deadline, which precedes the period's event.)
    if pc_out:
        held = [m for m in lg["UFM_PLANT_TRUTH"] if pc_out[0] < m.header.t_mono_ns * 1e-9 < up0]
        modes = {m.mode for m in held}
        tau = max((abs(x) for m in held for x in m.tau_applied), default=float("nan"))
        th = np.array([m.theta for m in held])
        drift = float(np.abs(th - th[0]).max()) if len(th) else float("nan")
        print(f"real time: plant held: {len(held)} periods, modes {modes}, max |tau_applied| {tau}, "
              f"joint drift {drift:.2e} rad")
        # Whenever its watchdog braked it in the outage: held until the bus came back.
        checks.append((f"real time: the plant held its safe state through the outage ({len(held)} periods, "
                       f"modes {sorted(modes)}, max |tau_applied| {tau}, joints moved {drift:.1e} rad)",
                       not held or (modes == {plant_truth_t.MODE_SAFE} and tau == 0.0 and drift < 1e-6)))
    stopped = {e.node for e in lg["UFM_EVENTS"] if e.code == event_t.EV_STOPPED}
    checks.append((f"real time: the log holds each node's last event, EV_STOPPED ({sorted(stopped)}): no telemetry "
                   f"lost at its end, where a gap cannot show", stopped == {"controller", "plant"}))
    safe_cmd = [m for m in lg["UFM_CTRL_STATE"] if m.mode == 2]
    pushing = [m for m in safe_cmd if m.tau_cmd[0] != 0.0 or m.tau_cmd[1] != 0.0]
    checks.append((f"real time: every controller cycle in SAFE commands zero torque ({len(safe_cmd)} cycles, "
                   f"{len(pushing)} not)", not pushing))
    bs = last_bus_stats(evs)
    tf = {n: m.tx_failed for n, m in bs.items()}
    print(f"real time: frames refused while down {tf}")
    # A loop the VM starved through the whole outage sent nothing then; the one that ran did.
    checks.append((f"real time: the nodes' sends into the down interface refused and counted ({tf})",
                   sum(tf.values()) > 0))
    measured.append((f"both nodes sent into the down interface ({tf})", tf.get("plant", 0) > 0 and tf.get("controller", 0) > 0))
    # Tracking: the true joint angles (the plant truth nearest in time) against the reference.
    cs = [m for m in lg["UFM_CTRL_STATE"] if m.mode == 1]
    tr = lg["UFM_PLANT_TRUTH"]
    tt = np.array([m.header.t_mono_ns for m in tr]) * 1e-9
    tc = np.array([m.header.t_mono_ns for m in cs]) * 1e-9
    i = np.clip(np.searchsorted(tt, tc), 1, len(tt) - 1)
    i = np.where(np.abs(tt[i - 1] - tc) < np.abs(tt[i] - tc), i - 1, i)
    e = np.abs(np.array([tr[j].theta for j in i]) - np.array([m.theta_ref for m in cs])).max(axis=1)
    before = (tc >= tc[0] + 1.0) & (tc < down1)
    after = (tc >= (left[0] if left else math.inf) + SETTLE)
    e_before = float(e[before].max()) if before.any() else float("nan")
    e_after = float(e[after].max()) if after.any() else float("nan")
    span = float(tc[after][-1] - tc[after][0]) if after.any() else 0.0
    print(f"real time: max |theta - theta_ref| {e_before:.4f} rad from 1 s after the start to the down, "
          f"{e_after:.4f} rad over the {span:.2f} s from {SETTLE} s after the recovery to the end")
    measured.append((f"tracking recovers: joint error < {TRACK_BOUND} rad from {SETTLE} s after "
                   f"EV_SAFE_LEFT ({e_after:.4f} rad over {span:.2f} s; before the outage {e_before:.4f})",
                   span > 0.3 and e_after < TRACK_BOUND))
    # The bus, as can_record saw it: no torque command with a non-finite value, nothing during the
    # outage, frames again after it.
    bus_log = d / "bus.log"
    if not bus_log.exists():
        checks.append(("real time: can_record's bus log came back", False))
        return
    frames, undecoded = decode_bus_log(dbc, bus_log)
    # A fixed-point signal cannot carry a NaN: one that slipped through the encoder would arrive
    # as some torque beyond the actuator limit, or the mode would not say SAFE.
    cfg = configparser.ConfigParser(inline_comment_prefixes=(";",))
    cfg.read(d / "config.ini")
    tau_max = max(float(x) for x in cfg["ctl"]["tau_max"].split())
    torque = [s for _, n, s in frames if n == "TorqueCmd"]
    # SAFE, RUN, HOLD; END (3) only as the controller's last command of the run
    bad = [s for i, s in enumerate(torque)
           if not (all(math.isfinite(s[k]) and abs(s[k]) <= tau_max + 1e-3 for k in ("tau1", "tau2"))
                   and s["mode"] in ((0, 1, 2, 3) if i == len(torque) - 1 else (0, 1, 2)))]
    r0, r1 = flap["down"]["real1"], flap["up"]["real0"]
    during = sum(1 for t, _, _ in frames if r0 + 0.01 < t < r1)
    after_up = sum(1 for t, _, _ in frames if t > r1)
    print(f"real time: bus log {len(frames)} frames ({len(torque)} TorqueCmd), {undecoded} not decoded, "
          f"{during} during the outage, {after_up} after it")
    checks.append((f"real time: every frame on the bus decodes ({undecoded} not)", undecoded == 0 and bool(frames)))
    checks.append((f"real time: every torque command on the bus finite, within +-{tau_max:.0f} N m ([ctl] tau_max), mode valid "
                   f"({len(torque)} checked, {len(bad)} not)", bool(torque) and not bad))
    checks.append((f"real time: nothing on the bus during the outage ({during}), can_record records on "
                   f"after it ({after_up} frames)", during == 0 and after_up > 100))
    for desc, ok in measured:
        print(f"measured ({'yes' if ok else 'no'}): real time: {desc}")


def main() -> int:
    dbc, work = sys.argv[1], pathlib.Path(sys.argv[2])
    checks = []
    probe = (work / "probe.txt").read_text() if (work / "probe.txt").exists() else ""
    checks.append(("probe: the kernel behaves as can_socket.c assumes (probe.txt)",
                   "can_ifdown_probe: all as assumed" in probe))
    check_lockstep(work, checks)
    check_realtime(dbc, work, checks)
    return report(checks)


if __name__ == "__main__":
    sys.exit(main())
