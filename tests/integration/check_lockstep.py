"""Integration: both processes on the loopback transport run the configured scenario in lockstep
to the end, twice with the same seed. Checks: both exit 0, the run reaches the scenario's end,
every value is finite, the loop never entered the safe state, the joint error after the reaching
phase and E_XY stay within stated margins of their measured figures, the plant's echo says every
command acted over the period after its step (cmd_lag 0), the LCM log has no sequence gaps, and
the two runs published bit-identical messages on every channel (lockstep is deterministic; only
lcm-logger's receive times differ).
Then two short faulted runs against the clean run: duplicated and unexpected frames (refused,
counted, reported) leave every controller state and plant truth bit-identical to the clean run's
over the same cycles; lost and corrupted frames (recovered by lockstep's re-sends) leave the
plant truth bit-identical - the torque that acted each period was the same.

    check_lockstep.py BUILD_DIR OUT_DIR [--model bullet|amm]
"""
import argparse
import json
import pathlib
import subprocess
import sys

ROOT = pathlib.Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "tools"))
from analyze import rx_counted  # noqa: E402
from checks import report  # noqa: E402


# Channels whose content is a function of the configuration and the seed alone. Bus statistics
# count frames at the moment they are sampled, which depends on scheduling, so they are left out.
DETERMINISTIC = ("UFM_CTRL_STATE", "UFM_PLANT_TRUTH", "UFM_EVENTS")


def payloads(log: pathlib.Path) -> dict:
    """Message bytes per (channel, publishing node): two processes interleave in any order."""
    import lcm
    from ufm import event_t

    out = {}
    for ev in lcm.EventLog(str(log), "r"):
        if ev.channel not in DETERMINISTIC:
            continue
        key = ev.channel
        if ev.channel == "UFM_EVENTS":
            key += "/" + event_t.decode(ev.data).node
        out.setdefault(key, []).append(bytes(ev.data))
    return out


def frames_accounted(lg, tag: str) -> list:
    """Each node's last bus counters: every frame its transport delivered is counted once, and a
    clean lockstep run refuses none but the plant's re-sends (rx_resent)."""
    checks = []
    for node in ("controller", "plant"):
        b = [m for m in lg["UFM_BUS_STATS"] if m.node == node]
        if not b:
            checks.append((f"{tag}: {node} published bus counters", False))
            continue
        b = b[-1]
        faults = {k: getattr(b, k) for k in ("rx_repeated", "rx_late", "rx_unknown_id", "rx_bad_dlc", "rx_bad_crc",
                                             "rx_bad_range", "rx_lost", "rx_dropped", "rx_malformed", "tx_failed")}
        counted = rx_counted(b)
        checks.append((f"{tag}: {node}: rx {b.rx} = accepted {b.rx_accepted} + resent {b.rx_resent} + refused "
                       f"{counted - b.rx_accepted - b.rx_resent}", b.rx > 0 and b.rx == counted))
        checks.append((f"{tag}: {node}: no frame fault counted {faults}", not any(faults.values())))
    return checks


# name -> (fault spec, seconds, channels that must equal the clean run's, counters that must have
# counted). A lost or corrupted frame costs lockstep a re-send timeout: 0.5 s of them take 5 s.
FAULTED = {
    "refused": ("fault:dup=0.05,unknown=0.05,seed=16:loopback", 2.0, ("UFM_CTRL_STATE", "UFM_PLANT_TRUTH"),
                ("rx_unknown_id", "rx_resent")),
    "recovered": ("fault:loss=0.01,corrupt=0.01,seed=11:loopback", 0.5, ("UFM_PLANT_TRUTH",),
                  ("rx_bad_crc", "rx_resent")),
}


def faulted_checks(build: str, out: pathlib.Path, model, clean: dict) -> list:
    """Each FAULTED run against the clean run's messages over the same cycles."""
    from analyze import read_log

    checks = []
    for name, (spec, secs, same, counted) in FAULTED.items():
        d = out / name
        cmd = [sys.executable, str(ROOT / "tools" / "run_stack.py"), "--lockstep", "--no-rt", "--quiet", "--no-record",
               "--build-dir", build, "--out", str(d), "--timeout", "120", "--duration", str(secs), "--can", spec]
        r = subprocess.run(cmd + (["--model", model] if model else []), capture_output=True, text=True)
        checks.append((f"{name} ({spec}): exits 0", r.returncode == 0))
        if r.returncode != 0 or not (d / "telemetry.lcmlog").exists():
            print(r.stdout[-1500:], r.stderr[-1500:])
            continue
        p = payloads(d / "telemetry.lcmlog")
        for ch in same:
            n = len(p.get(ch, []))
            checks.append((f"{name}: {ch}: its {n} messages equal the clean run's first {n}",
                           n >= 950 * secs and p[ch] == clean.get(ch, [])[:n]))
        last = {b.node: b for b in read_log(str(d / "telemetry.lcmlog"))["UFM_BUS_STATS"]}
        for node in ("controller", "plant"):
            b = last.get(node)
            got = {k: getattr(b, k) for k in counted} if b else {}
            checks.append((f"{name}: {node} counted the faults {got}", b is not None and all(got.values())))
    return checks


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("build")
    ap.add_argument("out")
    ap.add_argument("--model", default=None)
    a = ap.parse_args()
    out = pathlib.Path(a.out)
    runs = []
    for i in (1, 2):
        cmd = [sys.executable, str(ROOT / "tools" / "run_stack.py"), "--lockstep", "--no-rt", "--quiet",
               "--build-dir", a.build, "--out", str(out / f"run{i}"), "--timeout", "300"]
        if a.model:
            cmd += ["--model", a.model]
        r = subprocess.run(cmd, capture_output=True, text=True)
        summary = json.loads((out / f"run{i}" / "run.json").read_text()) if (out / f"run{i}" / "run.json").exists() else {}
        print(f"run {i}: exit {r.returncode}, wall {summary.get('wall_s')} s")
        if r.returncode != 0:
            print(r.stdout[-2000:], r.stderr[-2000:])
        runs.append((r.returncode, summary))
    checks = []
    for i, (rc, s) in enumerate(runs, 1):
        m = s.get("metrics", {})
        checks.append((f"run {i} exits 0", rc == 0))
        checks.append((f"run {i}: run.json names the plant's departures ({s.get('plant_departures')})",
                       s.get("plant_departures") == "none"))
        checks.append((f"run {i} reaches the end (t_end {m.get('t_end')})", m.get("t_end", 0) > 6.2))
        checks.append((f"run {i} all finite", m.get("finite") is True))
        gaps = m.get("seq_gaps", {})
        checks.append((f"run {i} no sequence gaps {gaps}", bool(gaps) and all(v == 0 for v in gaps.values())))
        log = out / f"run{i}" / "telemetry.lcmlog"
        if log.exists():
            from analyze import read_log, series
            lg = read_log(str(log))
            safe = [e.text for e in lg["UFM_EVENTS"] if e.code == 3 and e.node == "controller"]  # EV_SAFE_ENTERED
            checks.append((f"run {i} never safe {safe[:2]}", not safe))
            sr = series(lg)
            late = sr["t"] >= 1.0
            e = max(abs(sr["th1"] - sr["th1_ref"])[late].max(), abs(sr["th2"] - sr["th2_ref"])[late].max())
            print(f"run {i}: max joint error after 1 s {e:.4f} rad, E_XY {m.get('E_XY'):.4f} m, "
                  f"tau_peak {m.get('tau_peak'):.0f} N m")
            # measured at e0cf1c6 (Bullet, the configured gains): 0.0033 rad and 0.0030 m
            checks.append((f"run {i} joint error after 1 s {e:.4f} rad within 2x 0.0033", e <= 2 * 0.0033))
            checks.append((f"run {i} E_XY {m.get('E_XY', 1):.4f} m within 1.5x 0.0030", m.get("E_XY", 1) <= 1.5 * 0.0030))
            # The plant's echo: in lockstep each command acts over the period after its step.
            lags = {m.cmd_lag for m in lg["UFM_CTRL_STATE"] if m.mode == 1}
            checks.append((f"run {i} the plant's echo says lag 0 in every cycle (lags seen {sorted(lags)})",
                           lags == {0}))
            checks += frames_accounted(lg, f"run {i}")
        for name in ("controller", "plant"):
            text = (out / f"run{i}" / f"{name}.log").read_text() if (out / f"run{i}" / f"{name}.log").exists() else ""
            bad = [ln for ln in text.splitlines() if "warning:" in ln or "error:" in ln]
            checks.append((f"run {i}: {name}.log has no warning or error line {bad[:2]}", bool(text) and not bad))
    l1, l2 = out / "run1" / "telemetry.lcmlog", out / "run2" / "telemetry.lcmlog"
    if l1.exists() and l2.exists():
        p1, p2 = payloads(l1), payloads(l2)
        for ch in sorted(set(p1) | set(p2)):
            same = p1.get(ch) == p2.get(ch)
            checks.append((f"channel {ch}: {len(p1.get(ch, []))} messages identical in both runs", same))
        checks += faulted_checks(a.build, out, a.model, p1)
    return report(checks)


if __name__ == "__main__":
    sys.exit(main())
