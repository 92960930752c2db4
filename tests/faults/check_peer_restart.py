"""Fault injection: a peer process killed and restarted (issue #8). Real time (SCHED_FIFO as
configured), loopback CAN transport, AMM plant model, one run in a private network namespace:

  A. controller and plant start and track the reference for a few seconds;
  B. the plant is SIGKILLed; about 1 s later a new plant process starts (a fresh simulation from
     the initial pose at t = 0; the controller's mission clock - the plant's status frames -
     follows it back to 0, with an EV_PEER_BACK event);
  C. the controller is SIGKILLed; about 1 s later a new controller starts (its reference at the
     plant's time, with the arm wherever the brakes held it);
  D. the survivors are stopped with SIGINT, the controller first.

What is asserted is what no stall of the machine can break (controller/app/ctl_node.c and
plant_sim/app/plant_node.cpp promise it):
  B  the controller reports EV_SENSOR_TIMEOUT and EV_SAFE_ENTERED, in one cycle, no earlier than
     sensor_timeout after the plant's last message; every cycle in mode SAFE commands exactly zero
     torque; it reports EV_SAFE_LEFT only after recover_frames periods of the new plant's frames;
     the new plant releases its brakes after that;
  C  the plant reports EV_COMMAND_TIMEOUT no earlier than torque_timeout after the controller's
     last message; in every braked step the joints stand still relative to the carrier; the
     brakes come off only when the new controller runs (zero torque while it waits in INIT);
  all  every ctrl_state and plant_truth value is finite (the plant's applied torque is what came
     off the bus, so no NaN reached it); every publisher (channel, node) shows exactly two process
     instances, each from seq 0 without a gap (tools/analyze.read_log must count no gap either:
     it does not count a restart's fall back to 0); every event's count is its occurrence on that
     node (1, 2, ... per code and process; for the frame-fault codes the frames of its kind so
     far, growing by its value); no non-finite or telemetry-drop event; the
     surviving process is still alive when the other is killed; the final SIGINT shutdown exits
     0 with nothing refused by the telemetry ring.
Printed as measured, not asserted, because the host's scheduling decides them (a SCHED_FIFO loop
on this shared 2-core VM was seen to wake 100 ms late): how soon after each kill the watchdog
tripped, that each tripped exactly once, that no other trip happened (or a stall of the peer its
timing shows explains it), the mode sequences, how soon the recovery and the brakes' release
came, and the joint error after each start. tests/timing/check_policy.py asserts those exactly in
virtual time (its kill_plant and kill_ctl cases). The transients of each start (initial and peak
error, settling time, peak torque, saturated cycles, largest adaptive gain K1) are printed beside
the undisturbed start.

The record is made by this script's own subscription, with no queue limit, so that a gap in its
log is a gap in what was published (a bare lcm-logger keeps LCM's default 30-message queue and
loses messages whenever it is descheduled for 7.5 ms: tools/run_stack.py preloads a deeper queue
into it, tools/src/lcm_queue_preload.c). The same subscription hands the events to the steps
that wait for them.

    check_peer_restart.py BUILD_DIR OUT_DIR [--no-rt] [--config FILE] [--settle S] [--e-bound RAD]
"""
import argparse
import configparser
import json
import math
import os
import pathlib
import shutil
import signal
import subprocess
import sys
import threading
import time

import numpy as np

ROOT = pathlib.Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "tools"))
from checks import print_checks  # noqa: E402

LCM_URL = "udpm://239.255.76.67:7667?ttl=0"
PROBE = "UFM_TEST_PROBE"  # this script's own channel; read_log ignores it

# lcmtypes/event_t.lcm, ctrl_state_t.lcm
EV_STARTED, EV_STOPPED, EV_SAFE_ENTERED, EV_SAFE_LEFT = 1, 2, 3, 4
EV_DEADLINE_MISS, EV_SENSOR_TIMEOUT, EV_COMMAND_TIMEOUT = 5, 6, 7
EV_NONFINITE, EV_PEER_BACK, EV_TELEMETRY_DROP = 9, 13, 14
# EV_BAD_FRAME, EV_FRAME_LOST, EV_FRAME_LATE, EV_FRAME_REPEATED, EV_BUS_ERROR: counts are frames
FRAME_CODES = (8, 15, 16, 17, 18)
MODE_INIT, MODE_RUN, MODE_SAFE = 0, 1, 2


class Failure(Exception):
    """The run could not go on (a process died, an awaited event never came)."""


def parse_args():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("build", help="build directory (controller/app/ufm_controller, plant_sim/ufm_plant)")
    ap.add_argument("out", help="output folder for the logs (emptied first)")
    ap.add_argument("--config", default=str(ROOT / "config" / "ufm.ini"))
    ap.add_argument("--no-rt", action="store_true", help="run both processes without SCHED_FIFO")
    ap.add_argument("--track", type=float, default=4.0, help="tracking before the plant is killed [s]")
    ap.add_argument("--after-plant", type=float, default=6.0,
                    help="running after the controller leaves SAFE, before it is killed [s]")
    ap.add_argument("--after-controller", type=float, default=6.0,
                    help="running after the new controller starts, before the shutdown [s]")
    ap.add_argument("--outage", type=float, default=1.0, help="time from a kill to the restart [s]")
    ap.add_argument("--detect-margin", type=float, default=0.05,
                    help="allowed lateness of a watchdog beyond its timeout [s]")
    ap.add_argument("--settle", type=float, default=1.0,
                    help="after each start the joint error must stay below --e-bound from this time on [s]")
    ap.add_argument("--e-bound", type=float, default=0.05, help="joint error bound after --settle [rad]")
    ap.add_argument("--attempts", type=int, default=1,
                    help="runs allowed when a run is disturbed by a stall of the machine (see above)")
    return ap.parse_args()


class Recorder:
    """Every message on the LCM network, written to an LCM log as it arrives (no queue limit),
    and the events, for the steps that wait for them."""

    def __init__(self, url, path):
        import lcm
        from ufm import event_t

        self._event_t = event_t
        self.lc = lcm.LCM(url)
        self.log = lcm.EventLog(str(path), "w", overwrite=True)
        self.events = []
        self.channels = set()
        self.n = 0
        self.cv = threading.Condition()
        self.running = True
        sub = self.lc.subscribe(".*", self._on_message)
        sub.set_queue_capacity(0)  # no limit: see the module docstring
        self.thread = threading.Thread(target=self._loop, daemon=True)
        self.thread.start()

    def _on_message(self, channel, data):
        self.log.write_event(time.time_ns() // 1000, channel, data)
        self.n += 1
        if channel == "UFM_EVENTS" or channel not in self.channels:
            with self.cv:
                self.channels.add(channel)
                if channel == "UFM_EVENTS":
                    self.events.append(self._event_t.decode(data))
                self.cv.notify_all()

    def _loop(self):
        while self.running:
            self.lc.handle_timeout(50)

    def wait(self, node, code, after_ns, timeout, what):
        """The first event (node, code) stamped at or after after_ns; Failure after timeout [s]."""
        end = time.monotonic() + timeout
        with self.cv:
            while True:
                for m in self.events:
                    if m.node == node and m.code == code and m.header.t_mono_ns >= after_ns:
                        return m
                left = end - time.monotonic()
                if left <= 0:
                    raise Failure(f"no {what} ({node} event code {code}) within {timeout} s")
                self.cv.wait(left)

    def sync(self, channel, timeout):
        """Publish on channel until it comes back: subscribed, and (LCM delivers in order) every
        message published before it is in the log."""
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            self.lc.publish(channel, b"probe")
            with self.cv:
                if self.cv.wait_for(lambda: channel in self.channels, 0.1):
                    return
        raise Failure(f"the recorder did not receive its own probe on {channel} within {timeout} s")

    def close(self):
        self.running = False
        self.thread.join()
        self.log.close()


class Stack:
    """The processes of the run, each with its own log file in the output folder."""

    def __init__(self, build, out, config, no_rt, env):
        self.build, self.out, self.config, self.no_rt, self.env = build, out, config, no_rt, env
        self.procs = {}
        self.files = []

    def start(self, name, cmd):
        f = open(self.out / f"{name}.log", "w")
        self.files.append(f)
        p = subprocess.Popen(cmd, stdout=f, stderr=subprocess.STDOUT, env=self.env, cwd=self.out)
        self.procs[name] = p
        return p

    def log_text(self, name):
        return (self.out / f"{name}.log").read_text(errors="replace")

    def wait_log(self, name, text, timeout):
        """Wait until the process's log says text (its start-up banner)."""
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            if text in self.log_text(name):
                return
            if self.procs[name].poll() is not None:
                raise Failure(f"{name} exited with {self.procs[name].returncode} before saying '{text}':\n"
                              + self.log_text(name)[-1500:])
            time.sleep(0.01)
        raise Failure(f"{name} did not say '{text}' within {timeout} s")

    def common(self):
        return ["--config", str(self.config), "--can", "loopback"] + (["--no-rt"] if self.no_rt else [])

    def controller(self, name):
        p = self.start(name, [str(self.build / "controller" / "app" / "ufm_controller"), *self.common(),
                              "--duration", "600"])
        self.wait_log(name, ", real-time, ", 10.0)  # the banner: bus open, telemetry up
        return p

    def plant(self, name):
        return self.start(name, [str(self.build / "plant_sim" / "ufm_plant"), *self.common(), "--model", "amm",
                                 "--duration", "600"])

    def stop_all(self):
        for p in self.procs.values():
            if p.poll() is None:
                p.kill()
                p.wait()
        for f in self.files:
            f.close()


def socket_drops(pid):
    """Datagrams the kernel dropped at the UDP sockets of process pid (/proc/net/udp of this
    network namespace): tells a receive-buffer loss from a loss upstream."""
    inodes = set()
    for fd in pathlib.Path(f"/proc/{pid}/fd").iterdir():
        try:
            t = os.readlink(fd)
        except OSError:
            continue
        if t.startswith("socket:["):
            inodes.add(t[8:-1])
    return sum(int(f[12]) for f in (ln.split() for ln in pathlib.Path("/proc/net/udp").read_text().splitlines()[1:])
               if f[9] in inodes)


def kill(proc, name):
    """SIGKILL; returns the monotonic time just before it [ns]."""
    if proc.poll() is not None:
        raise Failure(f"{name} had already exited ({proc.returncode}) when it was to be killed")
    t = time.monotonic_ns()
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    return t


def stop(proc):
    proc.send_signal(signal.SIGINT)
    try:
        return proc.wait(10.0)
    except subprocess.TimeoutExpired:
        return "no exit within 10 s of SIGINT"


def orchestrate(a, out, cfg_path, env):
    """Runs the scenario; returns the marks (monotonic ns), liveness and exit statuses."""
    build = pathlib.Path(a.build).resolve()
    st = Stack(build, out, cfg_path, a.no_rt, env)
    base = env["LCM_DEFAULT_URL"]
    rec = Recorder(base + ("&" if "?" in base else "?") + "recv_buf_size=16777216", out / "telemetry.lcmlog")
    marks = {}
    try:
        rec.sync(PROBE, 10.0)

        # A. both processes start: wait until the controller runs and the plant's brakes are off.
        marks["c1_start"] = time.monotonic_ns()
        c1 = st.controller("controller1")
        marks["p1_start"] = time.monotonic_ns()
        p1 = st.plant("plant1")
        rec.wait("controller", EV_STARTED, marks["c1_start"], 10.0, "controller start")
        rec.wait("plant", EV_SAFE_LEFT, marks["p1_start"], 10.0, "plant brakes off")
        time.sleep(a.track)  # tracking time: nothing to wait for but the clock

        # B. the plant dies; the controller must go SAFE; a new plant comes after the outage.
        marks["p1_kill"] = kill(p1, "plant1")
        rec.wait("controller", EV_SAFE_ENTERED, marks["p1_kill"], 5.0, "controller safe state after the plant kill")
        time.sleep(max(0.0, a.outage - (time.monotonic_ns() - marks["p1_kill"]) * 1e-9))
        marks["p2_start"] = time.monotonic_ns()
        p2 = st.plant("plant2")
        left = rec.wait("controller", EV_SAFE_LEFT, marks["p2_start"], 10.0, "controller leaving SAFE")
        rec.wait("plant", EV_SAFE_LEFT, marks["p2_start"], 10.0, "new plant's brakes off")
        time.sleep(max(0.0, a.after_plant - (time.monotonic_ns() - left.header.t_mono_ns) * 1e-9))

        # C. the controller dies; the plant must brake; a new controller comes after the outage.
        marks["c1_alive_at_kill"] = c1.poll() is None
        marks["c1_kill"] = kill(c1, "controller1")
        rec.wait("plant", EV_COMMAND_TIMEOUT, marks["c1_kill"], 5.0, "plant command timeout after the controller kill")
        time.sleep(max(0.0, a.outage - (time.monotonic_ns() - marks["c1_kill"]) * 1e-9))
        marks["c2_start"] = time.monotonic_ns()
        c2 = st.controller("controller2")
        started = rec.wait("controller", EV_STARTED, marks["c2_start"], 10.0, "new controller start")
        rec.wait("plant", EV_SAFE_LEFT, marks["c2_start"], 10.0, "plant brakes off for the new controller")
        time.sleep(max(0.0, a.after_controller - (time.monotonic_ns() - started.header.t_mono_ns) * 1e-9))

        # D. shutdown: the controller first (its last command is SAFE), then the plant.
        marks["p2_alive_at_end"] = p2.poll() is None
        marks["stop"] = time.monotonic_ns()
        marks["rc"] = {"controller2": stop(c2), "plant2": stop(p2)}
        rec.sync("UFM_TEST_END", 10.0)  # everything the two published is in the log now
        marks["recorded"] = rec.n
        marks["socket_drops"] = socket_drops(os.getpid())
        marks["stderr"] = {n: st.log_text(n) for n in ("controller1", "plant1", "plant2", "controller2")}
        return marks
    finally:
        st.stop_all()
        rec.close()


# ---------------------------------------------------------------------------------------------
# Analysis


def instances(log_path):
    """Messages per publisher instance. A publisher is (channel, node); its sequence numbers start
    at 0 and rise by 1, so a restarted process shows as a fall back. Returns
    {(channel, node): [[msg, ...] per instance]} in log order, and the sequence faults."""
    import lcm
    from ufm import bus_stats_t, ctrl_state_t, event_t, loop_timing_t, plant_truth_t

    dec = {"UFM_CTRL_STATE": ctrl_state_t, "UFM_PLANT_TRUTH": plant_truth_t, "UFM_TIMING_CTRL": loop_timing_t,
           "UFM_TIMING_PLANT": loop_timing_t, "UFM_EVENTS": event_t, "UFM_BUS_STATS": bus_stats_t}
    node_of = {"UFM_CTRL_STATE": "controller", "UFM_TIMING_CTRL": "controller", "UFM_PLANT_TRUTH": "plant",
               "UFM_TIMING_PLANT": "plant"}
    inst, problems = {}, []
    for ev in lcm.EventLog(str(log_path), "r"):
        d = dec.get(ev.channel)
        if d is None:
            continue
        m = d.decode(ev.data)
        key = (ev.channel, getattr(m, "node", node_of.get(ev.channel, "")))
        runs = inst.setdefault(key, [])
        seq = m.header.seq
        if not runs or seq <= runs[-1][-1].header.seq:
            if seq != 0:
                problems.append(f"{key[0]}/{key[1]} instance {len(runs) + 1} starts at seq {seq}, not 0")
            runs.append([m])
        else:
            last = runs[-1][-1].header.seq
            if seq != last + 1:
                problems.append(f"{key[0]}/{key[1]} instance {len(runs)}: seq {last} -> {seq} ({seq - last - 1} lost)")
            runs[-1].append(m)
    return inst, problems


def nonfinite(msgs, what):
    """The floating-point fields that are not finite somewhere, with the first offending seq."""
    bad = {}
    for m in msgs:
        for f in m.__slots__:
            v = getattr(m, f)
            x = np.asarray(v.t_sim if f == "header" else v)
            if x.dtype.kind == "f" and not np.all(np.isfinite(x)):
                bad.setdefault(f, m.header.seq)
    return [f"{what}.{f} (first at seq {s})" for f, s in bad.items()]


def tracking(run, truth):
    """Joint error of the plant's true angles against the controller's reference over the given
    controller cycles, each joined to the plant step nearest in monotonic time (both are stamped
    with their cycle's release time; nothing joined further than 2 ms)."""
    if not run or not truth:
        return None
    tc = np.array([m.header.t_mono_ns for m in run], dtype=np.int64)
    tt = np.array([m.header.t_mono_ns for m in truth], dtype=np.int64)
    i = np.clip(np.searchsorted(tt, tc), 1, len(tt) - 1)
    j = np.where(np.abs(tt[i - 1] - tc) <= np.abs(tt[i] - tc), i - 1, i)
    ok = np.abs(tt[j] - tc) <= 2_000_000
    e = np.abs(np.array([truth[k].theta for k in j]) - np.array([m.theta_ref for m in run])).max(axis=1)
    return {"t": ((tc - tc[0]) * 1e-9)[ok], "e": e[ok],
            "tau": np.abs(np.array([m.tau_cmd for m in run])).max(axis=1)[ok],
            "K1": np.array([m.K1 for m in run]).max(axis=1)[ok],
            "sat": np.array([m.saturated != 0 for m in run])[ok], "t_ref0": run[0].header.t_sim}


def transient(tr, settle, bound):
    """Figures of one start: initial and peak error, when it stays below bound, error after settle."""
    e, t = tr["e"], tr["t"]
    above = np.nonzero(e >= bound)[0]
    t_in = 0.0 if not len(above) else (float(t[above[-1] + 1]) if above[-1] + 1 < len(t) else math.inf)
    late = t >= settle
    return {"e0": float(e[0]), "e_peak": float(e.max()), "t_in": t_in, "tau_peak": float(tr["tau"].max()),
            "K1_max": float(tr["K1"].max()), "sat": int(tr["sat"].sum()), "t_ref0": tr["t_ref0"],
            "e_late": float(e[late].max()) if late.any() else math.inf, "span": float(t[-1])}


def describe(name, f, settle, bound):
    return (f"{name}: reference from t = {f['t_ref0']:.3f} s; |e| initial {f['e0']:.4f} rad, peak {f['e_peak']:.4f} "
            f"rad, below {bound} rad from {f['t_in']:.3f} s on, max {f['e_late']:.4f} rad over [{settle}, "
            f"{f['span']:.1f}] s; peak |tau| {f['tau_peak']:.0f} N m, {f['sat']} saturated cycles; max K1 "
            f"{f['K1_max']:.1f}")


def mode_changes(msgs):
    modes = [m.mode for m in msgs]
    return modes[:1] + [b for x, b in zip(modes, modes[1:]) if b != x]


def wake_gaps(timing, with_exec):
    """(start, end) [ns] of the gaps between consecutive cycles of a loop, as its timing telemetry
    shows them: a cycle sends at its wake-up (the plant's sensor frames) or at the end of its work
    (the controller's torque frame)."""
    t = np.array([m.header.t_mono_ns + m.wakeup_latency_ns + (m.exec_ns if with_exec else 0) for m in timing],
                 dtype=np.int64)
    return t[:-1], t[1:]


def unplanned_trips(inst, marks, timeouts):
    """Watchdog or safe-state events that no injected fault explains, each with the stall of the
    peer that explains it (or None). The injected ones are the controller's first safe entry after
    the plant kill and the plant's first command timeout after the controller kill."""
    out = []
    timing = {"plant": inst[("UFM_TIMING_PLANT", "plant")], "controller": inst[("UFM_TIMING_CTRL", "controller")]}

    def explain(peer, t, timeout):
        for run in timing[peer]:
            start, end = wake_gaps(run, peer == "controller")
            hit = (end - start >= (timeout - 1e-3) * 1e9) & (start <= t) & (end >= t - 5_000_000)
            if hit.any():
                k = int(np.nonzero(hit)[0][0])
                return f"{peer} stalled {(end[k] - start[k]) * 1e-6:.1f} ms between two cycles"
        return None

    for i, evs in enumerate(inst[("UFM_EVENTS", "controller")]):
        planned = next((e for e in evs if e.code == EV_SAFE_ENTERED and e.header.t_mono_ns >= marks["p1_kill"]),
                       None) if i == 0 else None
        for k, e in enumerate(evs):
            if e.code != EV_SAFE_ENTERED or e is planned:
                continue
            cause = evs[k - 1] if k else None
            why = None
            if cause is not None and cause.code == EV_SENSOR_TIMEOUT:
                why = explain("plant", cause.header.t_mono_ns, timeouts["sensor"])
            elif cause is not None and cause.code == EV_DEADLINE_MISS:
                why = "the controller's own repeated deadline misses"
            out.append((f"controller {i + 1}: '{cause.text if cause else '?'}' at "
                        f"{(e.header.t_mono_ns - marks['p1_kill']) * 1e-9:+.3f} s from the plant kill", why))
    for i, evs in enumerate(inst[("UFM_EVENTS", "plant")]):
        planned = next((e for e in evs if e.code == EV_COMMAND_TIMEOUT and e.header.t_mono_ns >= marks["c1_kill"]),
                       None) if i == 1 else None
        for e in evs:
            if e.code == EV_COMMAND_TIMEOUT and e is not planned:
                out.append((f"plant {i + 1}: '{e.text}' at {(e.header.t_mono_ns - marks['c1_kill']) * 1e-9:+.3f} s "
                            f"from the controller kill", explain("controller", e.header.t_mono_ns, timeouts["torque"])))
    return out


def analyse(a, marks, log_path, cfgp):
    """The checks of one run: [(text, ok)], and the unplanned watchdog trips [(text, explanation)]."""
    sensor_timeout = float(cfgp["controller"]["sensor_timeout"])
    torque_timeout = float(cfgp["plant_process"]["torque_timeout"])
    recover = int(cfgp["controller"]["recover_frames"])
    dt = 1.0 / float(cfgp["timing"]["rate_hz"])
    checks = []

    def check(name, ok, detail=""):
        checks.append((name + (f" ({detail})" if detail else ""), bool(ok)))
        return bool(ok)

    def measure(name, ok, detail=""):
        """What the machine's scheduling decides: printed, not asserted (check_policy.py asserts it
        exactly in virtual time)."""
        print(f"measured ({'yes' if ok else 'no'}): {name}" + (f" ({detail})" if detail else ""))
        return bool(ok)

    def first(evs, code, after=-(1 << 62)):
        return next((e for e in evs if e.code == code and e.header.t_mono_ns >= after), None)

    def ms(t_ns):
        return t_ns * 1e-6

    from analyze import read_log

    lg = read_log(str(log_path))
    inst, seq_problems = instances(log_path)

    # --- the log: publisher instances, gaps, finite values, fault events ---------------------------
    expect = [("UFM_CTRL_STATE", "controller"), ("UFM_TIMING_CTRL", "controller"), ("UFM_EVENTS", "controller"),
              ("UFM_BUS_STATS", "controller"), ("UFM_PLANT_TRUTH", "plant"), ("UFM_TIMING_PLANT", "plant"),
              ("UFM_EVENTS", "plant"), ("UFM_BUS_STATS", "plant")]
    n_inst = {f"{ch}/{n}": len(inst.get((ch, n), [])) for ch, n in expect}
    print(f"log: {marks['recorded']} messages recorded, {marks['socket_drops']} dropped at the recorder's socket; "
          f"instances per publisher {n_inst}")
    if not check("every publisher shows exactly two process instances (one restart each)",
                 all(v == 2 for v in n_inst.values()), str(n_inst)):
        return checks, []
    check("every publisher instance starts at seq 0 and has no gap", not seq_problems, "; ".join(seq_problems[:6]))
    check("tools/analyze.read_log counts no gap (a restart's fall back to seq 0 is not one)",
          all(v == 0 for v in lg["gaps"].values()), str(lg["gaps"]))
    bad = nonfinite(lg["UFM_CTRL_STATE"], "ctrl_state") + nonfinite(lg["UFM_PLANT_TRUTH"], "plant_truth")
    check(f"every value of {len(lg['UFM_CTRL_STATE'])} ctrl_state and {len(lg['UFM_PLANT_TRUTH'])} plant_truth "
          f"messages is finite", not bad, ", ".join(bad))
    for e in lg["UFM_EVENTS"]:
        if e.code != EV_DEADLINE_MISS:
            print(f"  event {e.node:10s} t_mono {e.header.t_mono_ns * 1e-9:12.6f} s  code {e.code:2d} "
                  f"count {e.count}: {e.text}")
    misses = [e for e in lg["UFM_EVENTS"] if e.code == EV_DEADLINE_MISS]
    print(f"  deadline-miss events: {len(misses)} (controller {sum(e.node == 'controller' for e in misses)}); "
          f"reported, not asserted (this VM's scheduler)")
    bad_ev = [f"{e.node}: {e.text}" for e in lg["UFM_EVENTS"] if e.code in (EV_NONFINITE, EV_TELEMETRY_DROP)]
    check("no non-finite or telemetry-drop event", not bad_ev, "; ".join(bad_ev[:3]))
    miscounted = []
    for (ch, node), runs in inst.items():
        if ch == "UFM_EVENTS":
            for i, evs in enumerate(runs):
                seen, frames = {}, {}
                for e in evs:
                    if e.code in FRAME_CODES:
                        # count = frames of the kind the text names so far, value = since the last
                        kind = e.text.split(" (")[0].split(" ", 1)[-1]
                        if not (e.value > 0 and e.count >= frames.get(kind, 0) + e.value):
                            miscounted.append(f"{node} {i + 1} code {e.code}: count {e.count} after "
                                              f"{frames.get(kind, 0)}, value {e.value}")
                        frames[kind] = e.count
                        continue
                    seen[e.code] = seen.get(e.code, 0) + 1
                    if e.count != seen[e.code]:
                        miscounted.append(f"{node} {i + 1} code {e.code}: count {e.count}, occurrence {seen[e.code]}")
    check("every event's count is its occurrence on that node (1, 2, ... per code and process), and a frame "
          "fault's count its frames so far", not miscounted, "; ".join(miscounted[:3]))
    trips = unplanned_trips(inst, marks, {"sensor": sensor_timeout, "torque": torque_timeout})
    for text, why in trips:
        print(f"  UNPLANNED: {text}: {why or 'no stall of the peer explains it'}")
    measure("every watchdog trip that was not injected is explained by a stall of the peer",
          all(why for _, why in trips), "; ".join(t for t, why in trips if not why))

    c1, c2 = inst[("UFM_CTRL_STATE", "controller")]
    p1, p2 = inst[("UFM_PLANT_TRUTH", "plant")]
    c1e, c2e = inst[("UFM_EVENTS", "controller")]
    p1e, p2e = inst[("UFM_EVENTS", "plant")]
    kp, kc = marks["p1_kill"], marks["c1_kill"]
    check("each instance lies between its process's start and kill",
          marks["c1_start"] <= c1[0].header.t_mono_ns and c1[-1].header.t_mono_ns < kc <=
          marks["c2_start"] <= c2[0].header.t_mono_ns and marks["p1_start"] <= p1[0].header.t_mono_ns and
          p1[-1].header.t_mono_ns < kp <= marks["p2_start"] <= p2[0].header.t_mono_ns)

    # --- A: the undisturbed start ----------------------------------------------------------------
    fa = transient(tracking([m for m in c1 if m.mode == MODE_RUN and m.header.t_mono_ns < kp], p1), a.settle,
                   a.e_bound)
    print(describe("A  first start", fa, a.settle, a.e_bound))
    measure(f"A: joint error below {a.e_bound} rad from {a.settle} s after the first start", fa["e_late"] < a.e_bound,
          f"max {fa['e_late']:.4f} rad")

    # --- B: the plant killed and restarted ----------------------------------------------------------
    lim = (sensor_timeout + a.detect_margin) * 1e3
    measure("B: controller 1 mode sequence INIT, RUN, SAFE, RUN", mode_changes(c1) == [0, 1, 2, 1], str(mode_changes(c1)))
    sto, sen = first(c1e, EV_SENSOR_TIMEOUT, kp), first(c1e, EV_SAFE_ENTERED, kp)
    sleft = first(c1e, EV_SAFE_LEFT, kp)
    back = first(c1e, EV_PEER_BACK, kp)
    check("B: the controller says the plant's time went back (EV_PEER_BACK, 'plant restarted')",
          back and "plant restarted" in back.text and back.header.t_sim < 0.5, back.text if back else "none")
    if check("B: controller reports EV_SENSOR_TIMEOUT and EV_SAFE_ENTERED after the kill", sto and sen):
        d_kill, d_last = ms(sto.header.t_mono_ns - kp), ms(sto.header.t_mono_ns - p1[-1].header.t_mono_ns)
        print(f"B  sensor timeout {d_kill:.2f} ms after the kill, {d_last:.2f} ms after the plant's last message: "
              f"'{sto.text}'")
        measure(f"B: EV_SENSOR_TIMEOUT within sensor_timeout + {a.detect_margin * 1e3:.0f} ms of the kill",
              d_kill <= lim, f"{d_kill:.2f} ms")
        check(f"B: EV_SENSOR_TIMEOUT not before sensor_timeout ({sensor_timeout * 1e3:.0f} ms) after the plant's "
              f"last message", d_last >= sensor_timeout * 1e3 - 0.5, f"{d_last:.2f} ms")
        check("B: EV_SENSOR_TIMEOUT and EV_SAFE_ENTERED in the same cycle", sen.header.t_sim == sto.header.t_sim)
        measure("B: both have count 1", sto.count == 1 and sen.count == 1, f"counts {sto.count}, {sen.count}")
        safe = [m for m in c1 if m.mode == MODE_SAFE and m.header.t_mono_ns >= kp]
        nonzero = [m.header.seq for m in c1 if m.mode == MODE_SAFE and (m.tau_cmd[0] != 0.0 or m.tau_cmd[1] != 0.0)]
        check(f"B: all controller cycles in SAFE ({len(safe)} after the kill) command exactly zero torque",
              safe and not nonzero, f"non-zero at seq {nonzero[:5]}" if nonzero else "")
        if safe:
            measure(f"B: the first SAFE cycle within sensor_timeout + {a.detect_margin * 1e3:.0f} ms of the kill",
                  ms(safe[0].header.t_mono_ns - kp) <= lim, f"{ms(safe[0].header.t_mono_ns - kp):.2f} ms")
    if check("B: controller reports EV_SAFE_LEFT after the new plant starts",
             sleft and sto and sleft.header.t_mono_ns > p2[0].header.t_mono_ns):
        d = ms(sleft.header.t_mono_ns - p2[0].header.t_mono_ns)
        print(f"B  controller left SAFE {d:.2f} ms after the new plant's first message, "
              f"{(sleft.header.t_mono_ns - kp) * 1e-9:.3f} s after the kill")
        check(f"B: EV_SAFE_LEFT no sooner than recover_frames = {recover} periods of the new plant",
              (recover - 1) * dt * 1e3 <= d, f"{d:.2f} ms")
        measure("B: EV_SAFE_LEFT with count 1, within 0.5 s", sleft.count == 1 and d <= 500,
                f"{d:.2f} ms, count {sleft.count}")
        p2_off = first(p2e, EV_SAFE_LEFT)
        check("B: the new plant releases its brakes after the controller leaves SAFE",
              p2_off and 0 <= p2_off.header.t_mono_ns - sleft.header.t_mono_ns)
        measure("B: ... within 0.1 s", p2_off and p2_off.header.t_mono_ns - sleft.header.t_mono_ns <= 1e8)
        last_safe = max(i for i, m in enumerate(c1) if m.mode == MODE_SAFE)
        b_run = [m for m in c1[last_safe + 1:] if m.mode == MODE_RUN]
        held_at = next(m.header.t_sim for m in c1 if m.mode == MODE_SAFE and m.header.t_mono_ns >= kp)
        print(f"B  reference time {held_at:.3f} s at the safe entry, {b_run[0].header.t_sim:.3f} s when running "
              f"again (the new plant's clock)")
        fb = transient(tracking(b_run, p2), a.settle, a.e_bound)
        print(describe("B  after the plant restart", fb, a.settle, a.e_bound))
        measure(f"B: joint error below {a.e_bound} rad from {a.settle} s after leaving SAFE", fb["e_late"] < a.e_bound,
              f"max {fb['e_late']:.4f} rad, at most {a.e_bound} allowed")

    # --- C: the controller killed and restarted -----------------------------------------------------
    lim = (torque_timeout + a.detect_margin) * 1e3
    check("C: controller 1 was alive (never crashed) when it was killed", marks["c1_alive_at_kill"])
    cto = first(p2e, EV_COMMAND_TIMEOUT, kc)
    if check("C: plant reports EV_COMMAND_TIMEOUT after the kill", cto):
        d_kill, d_last = ms(cto.header.t_mono_ns - kc), ms(cto.header.t_mono_ns - c1[-1].header.t_mono_ns)
        print(f"C  command timeout {d_kill:.2f} ms after the kill, {d_last:.2f} ms after the controller's last "
              f"message: '{cto.text}'")
        measure(f"C: EV_COMMAND_TIMEOUT within torque_timeout + {a.detect_margin * 1e3:.0f} ms of the kill",
              d_kill <= lim, f"{d_kill:.2f} ms")
        check(f"C: EV_COMMAND_TIMEOUT not before torque_timeout ({torque_timeout * 1e3:.0f} ms) after the "
              f"controller's last message", d_last >= torque_timeout * 1e3 - 0.5, f"{d_last:.2f} ms")
        measure("C: EV_COMMAND_TIMEOUT has count 1", cto.count == 1, f"count {cto.count}")
    # With the plant running, the new controller's first cycle usually has frames already: no INIT.
    measure("C: controller 2 mode sequence [INIT,] RUN: it never enters SAFE", mode_changes(c2) in ([0, 1], [1]),
          str(mode_changes(c2)))
    init = [m for m in c2 if m.mode == MODE_INIT]
    check(f"C: the {len(init)} cycles of controller 2 in INIT command exactly zero torque",
          all(m.tau_cmd[0] == 0.0 and m.tau_cmd[1] == 0.0 for m in init))
    c2_started = first(c2e, EV_STARTED)
    p2_on = first(p2e, EV_SAFE_LEFT, kc)
    measure("C: the brakes off within 0.1 s of controller 2's start",
            c2_started and p2_on and p2_on.header.t_mono_ns - c2_started.header.t_mono_ns <= 1e8)
    if check("C: controller 2 reports EV_STARTED and the plant then EV_SAFE_LEFT (brakes off)",
             c2_started and p2_on and 0 <= p2_on.header.t_mono_ns - c2_started.header.t_mono_ns) and cto:
        # Plant events carry the step's simulated time before it advances; its truth, the time after.
        held = [m for m in p2 if cto.header.t_sim + dt / 2 < m.header.t_sim < p2_on.header.t_sim + dt / 2]
        if check(f"C: plant truth in mode SAFE in all {len(held)} steps from the timeout to the release",
                 held and all(m.mode == MODE_SAFE for m in held)):
            th = np.array([m.theta for m in held])
            moving = float(np.abs([m.dtheta for m in held]).max())
            drift = float(np.abs(th - th[0]).max())
            print(f"C  braked for {len(held)} steps at theta = ({th[0][0]:.4f}, {th[0][1]:.4f}) rad: max |dtheta| "
                  f"{moving:.3g} rad/s, theta moved {drift:.3g} rad")
            check("C: the joints stand still relative to the carrier while braked (|dtheta| and the change of "
                  "theta at most 1e-9)", moving <= 1e-9 and drift <= 1e-9, f"{moving:.3g} rad/s, {drift:.3g} rad")
        fc = transient(tracking([m for m in c2 if m.mode == MODE_RUN], p2), a.settle, a.e_bound)
        print(describe("C  after the controller restart", fc, a.settle, a.e_bound))
        measure(f"C: joint error below {a.e_bound} rad from {a.settle} s after controller 2 starts",
              fc["e_late"] < a.e_bound, f"max {fc['e_late']:.4f} rad, at most {a.e_bound} allowed")

    # --- D: shutdown --------------------------------------------------------------------------------
    check("D: plant 2 was alive (never crashed) at the shutdown", marks["p2_alive_at_end"])
    for n in ("controller2", "plant2"):
        check(f"D: {n} exits 0 on SIGINT", marks["rc"][n] == 0, f"exit {marks['rc'][n]}")
        line = next((ln.strip() for ln in marks["stderr"][n].splitlines() if "telemetry:" in ln), "no summary line")
        check(f"D: {n}'s telemetry: nothing refused by the ring, no publish error",
              " 0 refused by the full ring, 0 publish errors" in line, line)
    check("D: plant 2 reports EV_STOPPED 'plant finished'",
          any(e.code == EV_STOPPED and e.text == "plant finished" for e in p2e))
    return checks, trips


def main() -> int:
    a = parse_args()
    out_root = pathlib.Path(a.out).resolve()
    build = pathlib.Path(a.build).resolve()
    for b in (build / "controller" / "app" / "ufm_controller", build / "plant_sim" / "ufm_plant"):
        if not b.exists():
            print(f"check_peer_restart: {b} is missing: build first", file=sys.stderr)
            return 2
    if out_root.exists():
        shutil.rmtree(out_root)
    sys.path.insert(0, str(build / "lcmtypes" / "python"))
    env = dict(os.environ, LCM_DEFAULT_URL=os.environ.get("LCM_DEFAULT_URL", LCM_URL))
    env["PYTHONPATH"] = os.pathsep.join(filter(None, [str(build / "lcmtypes" / "python"), env.get("PYTHONPATH")]))
    t0 = time.monotonic()
    for attempt in range(1, a.attempts + 1):
        out = out_root / f"attempt{attempt}"
        out.mkdir(parents=True)
        cfg_path = out / "config.ini"
        shutil.copyfile(a.config, cfg_path)
        cfgp = configparser.ConfigParser(inline_comment_prefixes=(";",))
        cfgp.read(cfg_path)
        t1 = time.monotonic()
        try:
            marks = orchestrate(a, out, cfg_path, env)
        except Failure as e:
            print(f"FAIL {e}")
            for f in sorted(out.glob("*.log")):
                print(f"--- {f.name} (end)\n{f.read_text(errors='replace')[-1200:]}")
            return 1
        (out / "marks.json").write_text(json.dumps({k: v for k, v in marks.items() if k != "stderr"}, indent=1))
        print(f"attempt {attempt}: {time.monotonic() - t1:.1f} s wall "
              f"({'--no-rt' if a.no_rt else 'SCHED_FIFO as configured'}), logs in {out}")
        checks, trips = analyse(a, marks, out / "telemetry.lcmlog", cfgp)
        failed = print_checks(checks)
        disturbed = trips and all(why for _, why in trips)
        if disturbed and attempt < a.attempts:
            print(f"attempt {attempt} was disturbed by the machine ({'; '.join(w for _, w in trips)}): "
                  f"its {len(failed)} failures are not counted; running again\n")
            continue
        print(f"{len(checks) - len(failed)} passed, {len(failed)} failed; {time.monotonic() - t0:.1f} s wall")
        return 1 if failed else 0
    return 1


if __name__ == "__main__":
    sys.exit(main())
