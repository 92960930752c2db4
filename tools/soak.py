"""Soak run: both processes in real time for a long time (default 10 minutes), with lcm-logger.
Samples the resident memory of both processes every second and reports, at the end: resident
memory at start, end and peak per process, telemetry sequence gaps, deadline misses by cause,
safe-state entries and the controller's worst wake-up latency. Not a CI test; run it by hand:

    tools/soak [--minutes 10] [--out DIR] [--model amm|bullet]

A scenario longer than its circle period simply keeps tracking the circle.
"""
import argparse
import json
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

    th = threading.Thread(target=sampler, daemon=True)
    th.start()
    seconds = a.minutes * 60.0
    r = subprocess.run([sys.executable, str(ROOT / "tools" / "run_stack.py"), "--duration", str(seconds),
                        "--model", a.model, "--build-dir", a.build_dir, "--out", str(out / "stack"), "--no-record",
                        "--quiet", "--timeout", str(seconds + 120)], capture_output=True, text=True)
    stop.set()
    th.join()
    log = read_log(str(out / "stack" / "telemetry.lcmlog"))
    tim = log["UFM_TIMING_CTRL"]
    res = {"minutes": a.minutes, "model": a.model, "run_ok": r.returncode == 0, "cycles": len(tim),
           "seq_gaps": log["gaps"], "misses_exec": tim[-1].misses_exec if tim else None,
           "misses_wakeup": tim[-1].misses_wakeup if tim else None,
           "worst_wakeup_us": max((m.wakeup_latency_ns for m in tim), default=0) / 1e3,
           "safe_entered": sum(1 for e in log["UFM_EVENTS"] if e.code == 3 and e.node == "controller")}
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
