"""Closed-loop behaviour over a faulty bus: both nodes inside the fault-injecting transport
(ufm/can_fault.h), each fault injected on what both nodes receive. Two ways to run them:
  real time (default): both processes on the loopback bus, in a private network namespace;
  --virtual: both nodes on virtual clocks over the in-memory bus (tools/vstack), the faults drawn
    from the same seeds on the same frames at the same times on every run.

For every fault the stated behaviour is checked:
  - the loop stays stable (the paper's scenario; loss5 and jitter2 run it whole and print the
    tracking errors beside the clean run's, the others run 3 s): finite, both exit 0;
  - both nodes report the fault as LCM events with counts: for each kind of faulty frame the
    fault produces (lost, late, repeated, bad CRC, unexpected id) there is an event of the
    right code on each node, and the count of its last event equals the node's final bus
    counter of that kind (nothing summarised away); the clean run has no such event;
  - the telemetry has no sequence gaps.
In virtual time also: never in the safe state, the joint error after 1 s below 0.1 rad, and E_XY
and that joint error against the clean run's over the same span (E_XY_VS_CLEAN below). In
real time these depend on the host (a stall of the machine longer than a watchdog trips it by
design, and a loaded host can keep the recovery's recover_frames fresh sets in a row from coming
for a long while), so there they are printed as measured: each safe entry with its cause and the
stall that explains it, whether each was left again, the joint error judged again from 1 s after
a recovery. The command lag the plant's echo gives
(ctrl_state_t.cmd_lag) is printed per case, not asserted: in real time it is the host's timing
(0 or 1 in 99 % of a release build's cycles, 2 and more in 9 % under ASan).
    check_robust.py BUILD_DIR OUT_DIR [--virtual]
"""
import pathlib
import re
import subprocess
import sys

import numpy as np

ROOT = pathlib.Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "tools"))
from analyze import metrics, read_log, safe_entries, series, vstack_logs  # noqa: E402
from checks import report  # noqa: E402

EV_SAFE_LEFT, EV_BAD_FRAME = 4, 8
EV_FRAME_LOST, EV_FRAME_LATE, EV_FRAME_REPEATED = 15, 16, 17
# kind -> (event code, words of its text, bus_stats_t field)
KINDS = {
    "lost": (EV_FRAME_LOST, "frames lost", "rx_lost"),
    "late": (EV_FRAME_LATE, "late frames refused", "rx_late"),
    "repeated": (EV_FRAME_REPEATED, "repeated frames", "rx_repeated"),
    "crc": (EV_BAD_FRAME, "frames with a bad CRC", "rx_bad_crc"),
    "unknown": (EV_BAD_FRAME, "frames with unexpected ids", "rx_unknown_id"),
}
# name -> (transport spec, duration [s] or None for the whole scenario, kinds that must be reported
# by both nodes, or by node)
CASES = {
    "clean": ("loopback", None, []),
    "loss5": ("fault:loss=0.05,seed=11:loopback", None, ["lost"]),
    "jitter2": ("fault:delay_ms=1,jitter_ms=1,seed=12:loopback", None, []),
    "burst5": ("fault:loss=0.01,burst=5,seed=13:loopback", 3.0, ["lost"]),
    "counter": ("fault:counter=0.01,seed=14:loopback", 3.0, []),  # lost, late or repeated: see below
    "corrupt": ("fault:corrupt=0.02,seed=15:loopback", 3.0, ["crc"]),
    "unknown": ("fault:unknown=0.05,seed=16:loopback", 3.0, ["unknown"]),
    "dup": ("fault:dup=0.05,seed=17:loopback", 3.0, ["repeated"]),
    # A held frame is handed out after the next frame of any id: the controller's joint and strain
    # frames come in pairs, so it sees a pair swapped (no stream goes back); the plant's torque
    # commands follow one another, so it sees late commands.
    "reorder": ("fault:reorder=0.05,seed=18:loopback", 3.0, {"controller": [], "plant": ["late"]}),
    "flood": ("fault:flood=8,seed=19:loopback", 3.0, ["unknown"]),
}
# In virtual time a faulted run is compared with the clean run over the same span (the same
# seeds: deterministic): E_XY within 1.25x (measured 0.93-1.11x) and the joint error after 1 s
# within 2.5x (measured 1.0-1.9x, the 1.9 with jitter of two periods).
E_XY_VS_CLEAN, E_LATE_VS_CLEAN = 1.25, 2.5
TEXT = re.compile(r"^(\d+) (.*) \((\d+) so far\)$")


def reported(events, node):
    """kind -> (number of events, count of the last one) from one node's frame-fault events."""
    out = {}
    for ev in events:
        if ev.node != node or ev.code not in (EV_BAD_FRAME, EV_FRAME_LOST, EV_FRAME_LATE, EV_FRAME_REPEATED, 18):
            continue
        m = TEXT.match(ev.text)
        for kind, (code, words, _) in KINDS.items():
            if m and ev.code == code and m.group(2).startswith(words):
                n, _ = out.get(kind, (0, 0))
                out[kind] = (n + 1, ev.count)
                break
        else:
            out.setdefault("other", (0, 0))
            out["other"] = (out["other"][0] + 1, ev.count)
    return out


def run(build, d, spec, duration, virtual):
    """One case: (exit status, log)."""
    if virtual:
        d.mkdir(parents=True, exist_ok=True)
        for f in d.glob("*.lcmlog"):
            f.unlink()
        cmd = [str(pathlib.Path(build) / "tools" / "vstack"), "--config", str(ROOT / "config" / "ufm.ini"),
               "--out", str(d), "--model", "amm"]
        if spec.startswith("fault:"):
            params = spec[len("fault:"):spec.rindex(":loopback")]
            cmd += ["--controller-faults", params, "--plant-faults", params]
    else:
        cmd = [sys.executable, str(ROOT / "tools" / "run_stack.py"), "--build-dir", build, "--out", str(d),
               "--model", "amm", "--quiet", "--no-record", "--can", spec]
    if duration:
        cmd += ["--duration", str(duration)]
    r = subprocess.run(cmd, capture_output=True, text=True)
    (d / "run.log").write_text(r.stdout + r.stderr)
    return r.returncode, read_log(vstack_logs(d) if virtual else str(d / "telemetry.lcmlog"))


def e_late(s, entries, lefts, t_end=float("inf")) -> float:
    """The largest joint error from 1 s after the start (to t_end) and, after a safe state, from
    1 s after it was left (the observers and gains start again: a new reaching phase)."""
    late = (s["t"] >= 1.0) & (s["t"] <= t_end)
    for x in entries:
        back = min((t for t in lefts if t >= x["t"]), default=float("inf"))
        late &= ~((s["t"] >= x["t"]) & (s["t"] < back + 1.0))
    return float(max(np.abs(s["th1"] - s["th1_ref"])[late].max(), np.abs(s["th2"] - s["th2_ref"])[late].max())) \
        if late.any() else 0.0


def main() -> int:
    build, out = sys.argv[1], pathlib.Path(sys.argv[2])
    virtual = "--virtual" in sys.argv[3:]
    checks = []
    clean = None
    for name, (spec, duration, kinds) in CASES.items():
        d = out / name
        rc, lg = run(build, d, spec, duration, virtual)
        s = series(lg)
        m = metrics(s, 0.3, duration or 2 * np.pi)
        clean = s if name == "clean" else clean
        e_clean = e_late(clean, [], [], duration or float("inf"))
        ratio = m["E_XY"] / metrics(clean, 0.3, duration or 2 * np.pi)["E_XY"]
        entries = safe_entries(lg)
        safe = len(entries)
        lefts = [ev.header.t_sim for ev in lg["UFM_EVENTS"] if ev.code == EV_SAFE_LEFT and ev.node == "controller"]
        left = len(lefts)
        e = e_late(s, entries, lefts)
        gaps = sum(lg["gaps"].values())
        rep = {node: reported(lg["UFM_EVENTS"], node) for node in ("controller", "plant")}
        last_bus = {b.node: b for b in lg["UFM_BUS_STATS"]}
        run_states = [c for c in lg["UFM_CTRL_STATE"] if c.mode == 1]
        lags = {k: sum(1 for c in run_states if c.cmd_lag == k) for k in sorted({c.cmd_lag for c in run_states})}
        print(f"{name:8s} ({spec}): E_theta {m['E_theta1']:.4f}/{m['E_theta2']:.4f} rad, E_XY {m['E_XY']:.4f} m, "
              f"({ratio:.2f}x the clean run's over the same span), "
              f"max |e| after 1 s {e:.4f} rad, safe {safe}, gaps {gaps}, exit {rc}, "
              f"command lag (cycles) {lags}")
        for x in entries:
            print(f"         safe state at t = {x['t']:.3f} s: {x['cause'][1]} (event {x['cause'][0]}); longest "
                  f"stall of a loop in the 0.2 s before: {x['stall_ms']:.1f} ms, "
                  f"{'explained' if x['explained'] else 'NOT explained'} by it"
                  f"{' (both loops starved by the machine)' if x['starved'] else ''}")
        for node in ("controller", "plant"):
            b = last_bus.get(node)
            counters = {k: getattr(b, f) for k, (_, _, f) in KINDS.items()} if b else {}
            print(f"         {node:10s} counters {counters} events {rep[node]}")
            checks.append((f"{name}: {node} published its bus counters", b is not None))
            if b is None:
                continue
            if name == "clean":
                checks.append((f"clean: {node} reports no frame faults", not rep[node]))
            want = kinds.get(node, []) if isinstance(kinds, dict) else kinds
            if name == "counter":
                want = [k for k in ("lost", "late", "repeated") if counters[k]]
            if name == "counter":
                checks.append((f"counter: {node} saw the rewritten counters", bool(want)))
            for k in want:
                n, last = rep[node].get(k, (0, 0))
                checks.append((f"{name}: {node} reported {k} frames ({n} events)", n > 0))
                # A frame counted lost can arrive late afterwards: the lost count then shrinks below
                # what was reported, by at most the late frames.
                ok = last == counters[k] or (k == "lost" and counters[k] <= last <= counters[k] + counters["late"])
                checks.append((f"{name}: {node}'s last {k} event counts all {counters[k]} (says {last})", ok))
        checks.append((f"{name}: run exits 0", rc == 0))
        checks.append((f"{name}: finite", m["finite"]))
        checks.append((f"{name}: no telemetry gaps", gaps == 0))
        unexplained = sum(1 for x in entries if not x["explained"])
        if virtual:
            checks.append((f"{name}: never in the safe state ({safe} entries)", safe == 0))
            checks.append((f"{name}: joint error after 1 s below 0.1 rad ({e:.4f})", e < 0.1))
            checks.append((f"{name}: E_XY {ratio:.2f}x the clean run's over the same span (at most {E_XY_VS_CLEAN}x)",
                           ratio <= E_XY_VS_CLEAN))
            checks.append((f"{name}: joint error after 1 s {e / e_clean:.2f}x the clean run's over the same span "
                           f"(at most {E_LATE_VS_CLEAN}x)", e <= E_LATE_VS_CLEAN * e_clean))
            continue
        for desc, ok in ((f"never in the safe state but after a stall of the machine ({safe} entries, "
                          f"{unexplained} unexplained)", unexplained == 0),
                         (f"every safe state left again ({left} of {safe})",
                          all(any(t >= x["t"] for t in lefts) for x in entries)),
                         (f"joint error after 1 s below 0.1 rad ({e:.4f})", e < 0.1)):
            print(f"measured ({'yes' if ok else 'no'}): {name}: {desc}")
    return report(checks)


if __name__ == "__main__":
    sys.exit(main())
