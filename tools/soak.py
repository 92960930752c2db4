"""Soak run: both processes in real time for a long time (default 10 minutes), with lcm-logger.
Samples the resident memory of both processes every second and the machine's steal time (the
hypervisor running something else on our virtual CPUs, /proc/stat) every 20 ms, and reports, at
the end: resident memory at start, end and peak per process, telemetry sequence gaps, deadline
misses by cause and loop, how many of them are explained by the machine - steal time booked
around the cycle (the host took the vCPU away), or the other loop late at the same moment (the
two are independent threads: a stall of both at once is the machine's) - and how many are not,
safe-state entries, frame-fault events and the controller's worst wake-up latency. Not a CI
test; run it by hand:

    tools/soak [--minutes 10] [--out DIR] [--model amm|bullet]

A scenario longer than its circle period simply keeps tracking the circle.
"""
import argparse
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


def attribute(misses, steal, other, window_ns=30_000_000, late_ns=300_000, near_ns=3_000_000):
    """Split deadline misses into explained and unexplained ones. Explained: steal time was booked
    between window_ns before the release and window_ns after the cycle's end (steal:
    [(t_mono_ns, ticks)], 10 ms ticks), or the other loop - an independent thread - woke more
    than late_ns late within near_ns of this cycle (other: [(release_ns, latency_ns)]): a stall
    of the whole machine, not of either process."""
    import bisect

    ts = [t for t, _ in steal]
    to = [t for t, _ in other]
    explained, unexplained = [], []
    for m in misses:
        end = m.header.t_mono_ns + m.wakeup_latency_ns + m.exec_ns
        i, j = max(bisect.bisect_left(ts, m.header.t_mono_ns - window_ns) - 1, 0), \
            min(bisect.bisect_right(ts, end + window_ns), len(ts) - 1)
        stolen = bool(ts) and steal[j][1] > steal[i][1]
        a, b = bisect.bisect_left(to, m.header.t_mono_ns - near_ns), bisect.bisect_right(to, end + near_ns)
        both = any(other[k][1] > late_ns for k in range(a, b))
        (explained if stolen or both else unexplained).append(m)
    return explained, unexplained


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--minutes", type=float, default=10.0)
    ap.add_argument("--out", default=str(ROOT / "out" / "soak"))
    ap.add_argument("--model", default="amm", choices=["amm", "bullet"])
    ap.add_argument("--build-dir", default=str(ROOT / "build-release"))
    a = ap.parse_args()
    sys.path.insert(0, str(ROOT / "tools"))
    sys.path.insert(0, str(pathlib.Path(a.build_dir) / "lcmtypes" / "python"))
    from analyze import read_log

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
    r = subprocess.run([sys.executable, str(ROOT / "tools" / "run_stack.py"), "--duration", str(seconds),
                        "--model", a.model, "--build-dir", a.build_dir, "--out", str(out / "stack"), "--no-record",
                        "--quiet", "--timeout", str(seconds + 120)], capture_output=True, text=True)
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
           "steal_s": (steal[-1][1] - steal[0][1]) / os.sysconf("SC_CLK_TCK") if steal else None,
           "frame_fault_events": sum(1 for e in log["UFM_EVENTS"] if e.code in (8, 15, 16, 17, 18))}
    (out / "steal.json").write_text(json.dumps(steal))
    chans = {"controller": "UFM_TIMING_CTRL", "plant": "UFM_TIMING_PLANT"}
    for loop, ch in chans.items():
        peer = chans["plant" if loop == "controller" else "controller"]
        other = [(m.header.t_mono_ns, m.wakeup_latency_ns) for m in log[peer]]
        for cause, name in ((1, "wakeup"), (2, "exec")):
            ms = [m for m in log[ch] if m.miss_cause == cause]
            ex, un = attribute(ms, steal, other)
            res[f"{loop}_misses_{name}"] = {"total": len(ms), "explained": len(ex), "unexplained": len(un),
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
