"""Timing harness: does the controller hold its rate on this 2-core machine, and when it does not,
why? Runs both processes in real time (controller pinned to one core, plant to the other,
SCHED_FIFO where permitted) and, in the same run, cyclictest with the controller's period,
priority and core, so that our wake-up latency is judged against the operating system's floor
measured at the same moment.

For each rate and load (idle; plant_core: stress-ng on the plant's core; both: stress-ng on both
cores) it reports our wake-up latency (min, p50, p99, p99.9, max) and execution time per cycle
from the controller's loop-timing telemetry, the sensor-to-torque latency through the transport
(receive timestamps of the CAN recorder: each torque frame against the joint frame it answered),
deadline misses by cause (late wake-up against our own execution) and cyclictest's figures.

    tools/timing [--rates 1000,2000] [--loads idle,plant_core,both] [--seconds 20] [--out DIR]
                 [--can SPEC]    (e.g. wire:1000000: a classic CAN bus's wire time, arbitration
                                  and queueing between the processes, tools/can_wire_bus)
                 [--bench]       (--bench: one JSON line per run on stdout, for tools/bench)

Writes DIR/timing.md (the table), DIR/timing.json and DIR/latency_<rate>_<load>.png.
"""
import argparse
import configparser
import json
import pathlib
import re
import shutil
import subprocess
import sys
import time

import numpy as np

ROOT = pathlib.Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "tools"))


def set_keys(text: str, changes: dict) -> str:
    """Replace `key = value` in `[section]` of an INI text, keeping comments: {(sec, key): val}."""
    out, sec = [], None
    for line in text.splitlines():
        m = re.match(r"\s*\[([^\]]+)\]", line)
        if m:
            sec = m.group(1).strip()
        else:
            m = re.match(r"(\s*)([A-Za-z0-9_]+)(\s*=\s*)([^;]*?)(\s*;.*)?$", line)
            if m and (sec, m.group(2)) in changes:
                line = f"{m.group(1)}{m.group(2)}{m.group(3)}{changes[(sec, m.group(2))]}{m.group(5) or ''}"
        out.append(line)
    return "\n".join(out) + "\n"


def pct(x, q):
    return float(np.percentile(x, q)) if len(x) else float("nan")


def hist_percentiles(hist: dict, overflows: int, qs):
    """Percentiles [us] of a cyclictest histogram {us: count}; overflows count as +inf."""
    items = sorted((int(k), v) for k, v in hist.items())
    total = sum(v for _, v in items) + overflows
    res = []
    for q in qs:
        want, acc, val = q / 100.0 * total, 0, float("inf")
        for us, n in items:
            acc += n
            if acc >= want:
                val = float(us)
                break
        res.append(val)
    return res


def sensor_to_torque_us(bus_log: pathlib.Path, rate_hz: float):
    """For each torque frame in mode RUN, the time since the latest joint-angle frame before it [us]
    (receive timestamps of one recorder, so both ends are on one clock)."""
    last_joint, lat = None, []
    pat = re.compile(r"\((\d+)\.(\d{6})\) \S+ ([0-9A-F]{3})#([0-9A-F]*)")
    with open(bus_log) as f:
        for line in f:
            m = pat.match(line)
            if not m:
                continue
            t = int(m.group(1)) * 1_000_000 + int(m.group(2))
            ident = int(m.group(3), 16)
            if ident == 0x110:
                last_joint = t
            elif ident == 0x080 and last_joint is not None:
                data = bytes.fromhex(m.group(4))
                if len(data) == 8 and (data[6] & 0x0F) == 1:  # mode RUN (protocol/ufm.dbc)
                    lat.append(t - last_joint)
    return np.array(lat, dtype=float)


def torque_on_the_wire(trace: pathlib.Path):
    """A wire: run's TorqueCmd frames on the bus trace: the wait for the bus (asked -> start) and
    the whole passage (asked -> end) [us], and the bus's load over the run; None without a trace."""
    if not trace.exists():
        return None
    import csv

    with open(trace, newline="") as f:
        rows = [r for r in csv.DictReader(f) if r["what"] == "frame"]
    cmd = [r for r in rows if int(r["id"]) == 0x080]
    if not rows or not cmd:
        return None
    wait = np.array([int(r["start_ns"]) - int(r["queued_ns"]) for r in cmd], dtype=float) / 1e3
    passage = np.array([int(r["end_ns"]) - int(r["queued_ns"]) for r in cmd], dtype=float) / 1e3
    busy = sum(int(r["end_ns"]) - int(r["start_ns"]) for r in rows)
    span = int(rows[-1]["end_ns"]) - int(rows[0]["start_ns"])
    return {"wire_torque_wait_p50_us": pct(wait, 50), "wire_torque_wait_p99_us": pct(wait, 99),
            "wire_torque_wait_max_us": float(wait.max()), "wire_torque_passage_max_us": float(passage.max()),
            "wire_bus_load": busy / span if span > 0 else float("nan")}


def one_run(a, rate: int, load: str, out: pathlib.Path) -> dict:
    from analyze import read_log

    run_dir = out / f"run_{rate}_{load}"
    if run_dir.exists():
        shutil.rmtree(run_dir)
    run_dir.mkdir(parents=True)
    cfg_text = pathlib.Path(a.config).read_text()
    cfg = configparser.ConfigParser(inline_comment_prefixes=(";",))
    cfg.read_string(cfg_text)
    prio = int(cfg["controller"]["priority"]) or 80
    changes = {("timing", "rate_hz"): str(rate), ("controller", "cpu"): str(a.ctl_cpu),
               ("plant_process", "cpu"): str(a.plant_cpu), ("controller", "priority"): str(prio)}
    config = run_dir / "timing.ini"
    config.write_text(set_keys(cfg_text, changes))
    period_us = int(round(1e6 / rate))
    loops = int(a.seconds * rate)
    procs = []
    if load == "plant_core":
        procs.append(subprocess.Popen(["stress-ng", "--cpu", "1", "--taskset", str(a.plant_cpu), "--timeout",
                                       f"{int(a.seconds) + 10}s", "--quiet"]))
    elif load == "both":
        procs.append(subprocess.Popen(["stress-ng", "--cpu", "2", "--timeout", f"{int(a.seconds) + 10}s", "--quiet"]))
    ct_json = run_dir / "cyclictest.json"
    ct = subprocess.Popen(["cyclictest", "-m", "-q", "-t", "1", "-p", str(prio), "-a", str(a.ctl_cpu),
                           "-i", str(period_us), "-l", str(loops), "-h", "10000", f"--json={ct_json}"],
                          stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    time.sleep(0.5)
    r = subprocess.run([sys.executable, str(ROOT / "tools" / "run_stack.py"), "--config", str(config),
                        "--duration", str(a.seconds), "--build-dir", a.build_dir, "--out", str(run_dir / "stack"),
                        "--quiet", "--model", a.model, "--can", a.can], capture_output=True, text=True)
    ct.wait(timeout=a.seconds + 60)
    for p in procs:
        p.terminate()
        p.wait()
    log = read_log(str(run_dir / "stack" / "telemetry.lcmlog"))
    tim = log["UFM_TIMING_CTRL"]
    lat = np.array([m.wakeup_latency_ns for m in tim], dtype=float) / 1e3
    exe = np.array([m.exec_ns for m in tim], dtype=float) / 1e3
    miss_w = tim[-1].misses_wakeup if tim else -1
    miss_e = tim[-1].misses_exec if tim else -1
    s2t = sensor_to_torque_us(run_dir / "stack" / "bus.log", rate)
    ctj = json.loads(ct_json.read_text()) if ct_json.exists() else {}
    th = ctj.get("thread", {}).get("0", {})
    hist = th.get("histogram", {})
    overflows = max(0, int(th.get("cycles", 0)) - sum(hist.values()))  # beyond the 10 ms histogram
    ct_p50, ct_p99, ct_p999 = hist_percentiles(hist, overflows, (50, 99, 99.9))
    safe = sum(1 for e in log["UFM_EVENTS"] if e.code == 3 and e.node == "controller")
    res = {
        "bench": "loop_timing", "rate_hz": rate, "load": load, "can": a.can, "cycles": len(tim),
        "ours_min_us": float(lat.min()) if len(lat) else None, "ours_p50_us": pct(lat, 50), "ours_p99_us": pct(lat, 99),
        "ours_p999_us": pct(lat, 99.9), "ours_max_us": float(lat.max()) if len(lat) else None,
        "exec_p50_us": pct(exe, 50), "exec_p99_us": pct(exe, 99), "exec_max_us": float(exe.max()) if len(exe) else None,
        "s2t_p50_us": pct(s2t, 50), "s2t_p99_us": pct(s2t, 99), "s2t_max_us": float(s2t.max()) if len(s2t) else None,
        "misses_exec": int(miss_e), "misses_wakeup": int(miss_w), "safe_entered": safe,
        "cyclictest_min_us": th.get("min"), "cyclictest_p50_us": ct_p50, "cyclictest_p99_us": ct_p99,
        "cyclictest_p999_us": ct_p999, "cyclictest_max_us": th.get("max"), "run_ok": r.returncode == 0,
        "telemetry_gaps": sum(log["gaps"].values()),
    }
    res.update(torque_on_the_wire(run_dir / "stack" / "wire.csv") or {})
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        fig, ax = plt.subplots(figsize=(8, 4.5))
        bins = np.logspace(0, 4, 80)
        ax.hist(np.clip(lat, 1, 1e4), bins=bins, histtype="step", lw=1.5, label="ufm_controller wake-up")
        if th.get("histogram"):
            us = np.array([int(k) for k in th["histogram"]], dtype=float)
            n = np.array(list(th["histogram"].values()), dtype=float)
            ax.hist(np.clip(us, 1, 1e4), bins=bins, weights=n, histtype="step", lw=1.5, label="cyclictest")
        ax.hist(np.clip(exe, 1, 1e4), bins=bins, histtype="step", lw=1, label="controller execution")
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel("latency / execution time [us]")
        ax.set_ylabel("cycles")
        ax.set_title(f"{rate} Hz, load: {load}")
        ax.grid(alpha=0.3)
        ax.legend()
        fig.tight_layout()
        fig.savefig(out / f"latency_{rate}_{load}.png", dpi=110)
        plt.close(fig)
    except Exception as e:  # a missing figure must not hide the numbers
        print(f"timing: figure failed: {e}", file=sys.stderr)
    return res


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--config", default=str(ROOT / "config" / "ufm.ini"))
    ap.add_argument("--rates", default="1000,2000")
    ap.add_argument("--loads", default="idle,plant_core,both")
    ap.add_argument("--seconds", type=float, default=20.0)
    ap.add_argument("--model", default="amm", choices=["amm", "bullet"],
                    help="plant model (amm: the plant core's own load stays small)")
    ap.add_argument("--ctl-cpu", type=int, default=1)
    ap.add_argument("--plant-cpu", type=int, default=0)
    ap.add_argument("--build-dir", default=str(ROOT / "build-release"))
    ap.add_argument("--out", default=str(ROOT / "out" / "timing"))
    ap.add_argument("--can", default="loopback", help="the transport (wire:1000000: with wire time)")
    ap.add_argument("--bench", action="store_true")
    a = ap.parse_args()
    sys.path.insert(0, str(pathlib.Path(a.build_dir) / "lcmtypes" / "python"))
    out = pathlib.Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    results = []
    for rate in [int(x) for x in a.rates.split(",")]:
        for load in a.loads.split(","):
            res = one_run(a, rate, load, out)
            results.append(res)
            print(json.dumps(res) if a.bench else
                  f"timing: {rate} Hz {load}: ours p99 {res['ours_p99_us']:.0f} us, cyclictest p99 "
                  f"{res['cyclictest_p99_us']:.0f} us, sensor-to-torque p99 {res['s2t_p99_us']:.0f} max "
                  f"{res['s2t_max_us']:.0f} us, misses exec {res['misses_exec']} wake-up {res['misses_wakeup']}",
                  flush=True)
    (out / "timing.json").write_text(json.dumps(results, indent=2) + "\n")
    L = ["# Loop timing beside cyclictest", "",
         "Controller on CPU %d, plant on CPU %d, SCHED_FIFO; cyclictest at the same period, priority and "
         "core in the same run; transport %s. Latencies in us." % (a.ctl_cpu, a.plant_cpu, a.can), "",
         "| rate | load | cycles | ours min/p50/p99/p99.9/max | cyclictest min/p50/p99/p99.9/max | exec p50/p99/max | "
         "sensor-to-torque p50/p99/max | misses exec | misses wake-up | safe |",
         "|---|---|---|---|---|---|---|---|---|---|"]
    f = lambda x: "-" if x is None else (f"{x:.0f}" if x == x and x != float("inf") else "inf")  # noqa: E731
    for r in results:
        L.append(f"| {r['rate_hz']} | {r['load']} | {r['cycles']} | {f(r['ours_min_us'])}/{f(r['ours_p50_us'])}/"
                 f"{f(r['ours_p99_us'])}/{f(r['ours_p999_us'])}/{f(r['ours_max_us'])} | {f(r['cyclictest_min_us'])}/"
                 f"{f(r['cyclictest_p50_us'])}/{f(r['cyclictest_p99_us'])}/{f(r['cyclictest_p999_us'])}/"
                 f"{f(r['cyclictest_max_us'])} | {f(r['exec_p50_us'])}/{f(r['exec_p99_us'])}/{f(r['exec_max_us'])} | "
                 f"{f(r['s2t_p50_us'])}/{f(r['s2t_p99_us'])}/{f(r['s2t_max_us'])} | {r['misses_exec']} | "
                 f"{r['misses_wakeup']} | {r['safe_entered']} |")
    wired = [r for r in results if "wire_bus_load" in r]
    if wired:
        L += ["", "On the wire (the bus's trace): TorqueCmd's wait for the bus, asked -> start, and its whole "
              "passage, asked -> end of frame; the bus's load over the run.", "",
              "| rate | load | wait p50/p99/max | passage max | bus load |", "|---|---|---|---|---|"]
        L += [f"| {r['rate_hz']} | {r['load']} | {f(r['wire_torque_wait_p50_us'])}/{f(r['wire_torque_wait_p99_us'])}/"
              f"{f(r['wire_torque_wait_max_us'])} | {f(r['wire_torque_passage_max_us'])} | {100 * r['wire_bus_load']:.1f} % |"
              for r in wired]
    L += ["", *[f"![{p.name}]({p.name})" for p in sorted(out.glob("latency_*.png"))]]
    (out / "timing.md").write_text("\n".join(L) + "\n")
    if not a.bench:
        print(f"timing: {out / 'timing.md'}")
    return 0 if all(r["run_ok"] for r in results) else 1


if __name__ == "__main__":
    sys.exit(main())
