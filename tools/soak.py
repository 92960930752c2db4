"""Soak run: both processes in real time for a long time (default 10 minutes), with lcm-logger.
Samples the resident memory of both processes every second and the machine's steal time (the
hypervisor running something else on our virtual CPUs, /proc/stat) every 20 ms, and reports, at
the end: resident memory at start, end and peak per process, telemetry sequence gaps, deadline
misses by cause and loop, how many of them are explained by the machine and by what, and how
many are not, safe-state entries (with their causes), frame-fault events and the controller's
worst wake-up latency. A miss is the machine's when, around it,
  - steal time was booked (the host took the vCPU away; /proc/stat, 10 ms ticks), or
  - the other loop was late at the same moment (independent threads: both at once is the
    machine's), or
  - the latency probe on the loop's own CPU woke late too (tools/src/latency_probe.c: a thread
    per CPU at SCHED_FIFO 90, above both loops, that does nothing but wake every 0.25 ms:
    when it cannot run on time, no thread could).
For the last, the soak pins the controller to CPU 1 and the plant to CPU 0 (as tools/timing) (a copy of the
configuration; the shipped one leaves them unpinned). Not a CI test; run it by hand:

    tools/soak [--minutes 10] [--out DIR] [--model amm|bullet]

A scenario longer than its circle period simply keeps tracking the circle.
"""
import argparse
import bisect
import json
import os
import pathlib
import subprocess
import sys
import threading
import time

ROOT = pathlib.Path(__file__).resolve().parent.parent


def rss_kib(name: str):
    for p in pathlib.Path("/proc").iterdir():
        if not p.name.isdigit():
            continue
        try:
            if (p / "comm").read_text().strip() == name:
                for line in (p / "status").read_text().splitlines():
                    if line.startswith("VmRSS:"):
                        return int(line.split()[1])
        except OSError:
            continue
    return None


def steal_ticks():
    """Total steal time of all CPUs [USER_HZ ticks] (8th value of the cpu line of /proc/stat)."""
    with open("/proc/stat") as f:
        return int(f.readline().split()[8])


def late_within(events, t0, t1, late_ns):
    """Whether any of events [(t_ns, latency_ns)], sorted by time, is later than late_ns in [t0, t1]."""
    a, b = bisect.bisect_left(events, (t0, -1)), bisect.bisect_right(events, (t1, 1 << 62))
    return any(events[k][1] > late_ns for k in range(a, b))


def blocked_fraction(probe, t0, t1, reach_ns=50_000_000):
    """Share of [t0, t1] in which the probe - runnable, above both loops - could not run: the union
    of its late wake-ups [release, release + latency] (probe: [(release_ns, latency_ns)], sorted)
    clipped to [t0, t1]. Probe releases are a period apart, so the share is sampled, not exact."""
    a, b = bisect.bisect_left(probe, (t0 - reach_ns, -1)), bisect.bisect_right(probe, (t1, 1 << 62))
    covered, reach = 0, t0
    for r, lat in probe[a:b]:
        lo, hi = max(r, reach), min(r + lat, t1)
        if hi > lo:
            covered += hi - lo
            reach = hi
    return covered / (t1 - t0) if t1 > t0 else 0.0


def attribute(misses, steal, other, probe, window_ns=30_000_000, late_ns=300_000, near_ns=3_000_000):
    """Split deadline misses into explained and unexplained ones, and count what explained them.
    Explained: steal time was booked between window_ns before the release and window_ns after the
    cycle's end (steal: [(t_mono_ns, ticks)], 10 ms ticks); or the other loop - an independent
    thread - woke more than late_ns late within near_ns of this cycle (other: [(release_ns,
    latency_ns)]); or the probe on this loop's CPU (probe: the same, from latency_probe) could not
    run for at least half of the span from the cycle's release to its end: a stall of the machine,
    not of either process."""
    ts = [t for t, _ in steal]
    explained, unexplained = [], []
    by = {"steal": 0, "other_loop": 0, "probe": 0}
    for m in misses:
        t0 = m.header.t_mono_ns
        end = t0 + m.wakeup_latency_ns + m.exec_ns
        i, j = max(bisect.bisect_left(ts, t0 - window_ns) - 1, 0), min(bisect.bisect_right(ts, end + window_ns),
                                                                         len(ts) - 1)
        why = {"steal": bool(ts) and steal[j][1] > steal[i][1],
               "other_loop": late_within(other, t0 - near_ns, end + near_ns, late_ns),
               # the CPU was demonstrably not there for most of the cycle's span
               "probe": blocked_fraction(probe, t0 - m.skipped * m.period_ns, end) >= 0.5}
        for k, v in why.items():
            by[k] += v
        (explained if any(why.values()) else unexplained).append(m)
    return explained, unexplained, by


def read_probe(path):
    """cpu -> [(release_ns, latency_ns)] from latency_probe's CSV (missing file: empty)."""
    out = {}
    try:
        lines = pathlib.Path(path).read_text().splitlines()[1:]
    except OSError:
        return out
    for line in lines:
        cpu, t, lat, _ = line.split(",")
        out.setdefault(int(cpu), []).append((int(t), int(lat)))
    return {k: sorted(v) for k, v in out.items()}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--minutes", type=float, default=10.0)
    ap.add_argument("--out", default=str(ROOT / "out" / "soak"))
    ap.add_argument("--model", default="amm", choices=["amm", "bullet"])
    ap.add_argument("--build-dir", default=str(ROOT / "build-release"))
    a = ap.parse_args()
    sys.path.insert(0, str(ROOT / "tools"))
    sys.path.insert(0, str(pathlib.Path(a.build_dir) / "lcmtypes" / "python"))
    from analyze import read_log, safe_entries
    from tune import edit_ini

    out = pathlib.Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    samples = {"ufm_controller": [], "ufm_plant": []}
    stop = threading.Event()

    def sampler():
        while not stop.is_set():
            for n in samples:
                v = rss_kib(n)
                if v is not None:
                    samples[n].append((time.monotonic(), v))
            time.sleep(1.0)

    steal = []

    def steal_sampler():
        while not stop.is_set():
            steal.append((time.monotonic_ns(), steal_ticks()))
            time.sleep(0.02)

    th = threading.Thread(target=sampler, daemon=True)
    th.start()
    th2 = threading.Thread(target=steal_sampler, daemon=True)
    th2.start()
    seconds = a.minutes * 60.0
    cpus = {"controller": 1, "plant": 0}  # as tools/timing pins them
    cfg = out / "soak.ini"
    cfg.write_text(edit_ini((ROOT / "config" / "ufm.ini").read_text(),
                            {("controller", "cpu"): cpus["controller"], ("plant_process", "cpu"): cpus["plant"]}))
    probe_csv = out / "probe.csv"
    probe = subprocess.Popen([str(pathlib.Path(a.build_dir) / "tools" / "latency_probe"), "--out", str(probe_csv),
                              "--cpus", "0,1", "--priority", "90", "--period-us", "250", "--threshold-us", "100",
                              "--seconds", str(int(seconds + 300))], stdout=subprocess.PIPE, text=True)
    r = subprocess.run([sys.executable, str(ROOT / "tools" / "run_stack.py"), "--duration", str(seconds),
                        "--model", a.model, "--build-dir", a.build_dir, "--out", str(out / "stack"), "--no-record",
                        "--config", str(cfg), "--quiet", "--timeout", str(seconds + 120)],
                       capture_output=True, text=True)
    probe.send_signal(2)
    probe_summary = probe.communicate(timeout=30)[0].strip().splitlines()
    stop.set()
    th.join()
    th2.join()
    log = read_log(str(out / "stack" / "telemetry.lcmlog"))
    tim = log["UFM_TIMING_CTRL"]
    res = {"minutes": a.minutes, "model": a.model, "run_ok": r.returncode == 0, "cycles": len(tim),
           "seq_gaps": log["gaps"], "misses_exec": tim[-1].misses_exec if tim else None,
           "misses_wakeup": tim[-1].misses_wakeup if tim else None,
           "worst_wakeup_us": max((m.wakeup_latency_ns for m in tim), default=0) / 1e3,
           "safe_entered": sum(1 for e in log["UFM_EVENTS"] if e.code == 3 and e.node == "controller"),
           "safe_causes": [f"t = {x['t']:.3f} s: {x['cause'][1]} (longest loop stall before: {x['stall_ms']:.1f} ms)"
                           for x in safe_entries(log)],
           "probe": {"rc": probe.returncode, "summary": probe_summary},
           "steal_s": (steal[-1][1] - steal[0][1]) / os.sysconf("SC_CLK_TCK") if steal else None,
           "frame_fault_events": sum(1 for e in log["UFM_EVENTS"] if e.code in (8, 15, 16, 17, 18))}
    (out / "steal.json").write_text(json.dumps(steal))
    chans = {"controller": "UFM_TIMING_CTRL", "plant": "UFM_TIMING_PLANT"}
    probes = read_probe(probe_csv)
    for loop, ch in chans.items():
        peer = chans["plant" if loop == "controller" else "controller"]
        other = sorted((m.header.t_mono_ns, m.wakeup_latency_ns) for m in log[peer])
        for cause, name in ((1, "wakeup"), (2, "exec")):
            ms = [m for m in log[ch] if m.miss_cause == cause]
            ex, un, by = attribute(ms, steal, other, probes.get(cpus[loop], []))
            res[f"{loop}_misses_{name}"] = {"total": len(ms), "explained": len(ex), "unexplained": len(un),
                                            "explained_by": by,
                                            "unexplained_worst_us": max((m.wakeup_latency_ns + m.exec_ns
                                                                         for m in un), default=0) / 1e3}
    for n, s in samples.items():
        if s:
            vals = [v for _, v in s]
            # after the first 10 s (start-up: mlockall, LCM, the first pages touched) and before the
            # last 5 s (shutdown releases memory)
            steady = [v for t, v in s if t - s[0][0] > 10.0 and s[-1][0] - t > 5.0] or vals
            res[n] = {"rss_start_kib": steady[0], "rss_end_kib": steady[-1], "rss_max_kib": max(steady),
                      "samples": len(vals)}
    (out / "soak.json").write_text(json.dumps(res, indent=2) + "\n")
    print(json.dumps(res, indent=2))
    return 0 if res["run_ok"] else 1


if __name__ == "__main__":
    sys.exit(main())
