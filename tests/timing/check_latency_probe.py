"""The latency probe and the soak's use of it (tools/src/latency_probe.c, tools/soak.py):
  1. wrong flags get a message and exit status 2, a file it cannot write exit status 1;
  2. a 1 s run at 1 kHz on every CPU: exit 0, a CSV with its header whose rows name a probed CPU
     and a latency above the threshold, a summary line per CPU whose wake-up count is that of
     1 s less what stalls skipped (at most half; no timing figure is asserted: the machine is shared);
  3. the attribution on made-up records: a miss inside a span the probe on its CPU could not
     run in is the machine's, the same miss with the probe quiet, or only a sliver of the span
     covered, is not;
  4. a safe state for repeated deadline misses is the machine's only when both loops woke late
     and the controller's own work stayed short.        check_latency_probe.py BUILD_DIR OUT_DIR
"""
import pathlib
import subprocess
import sys
from types import SimpleNamespace

ROOT = pathlib.Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "tools"))
from checks import report  # noqa: E402
from analyze import safe_entries  # noqa: E402
from soak import attribute, blocked_fraction  # noqa: E402


def main() -> int:
    probe, out = pathlib.Path(sys.argv[1]) / "tools" / "latency_probe", pathlib.Path(sys.argv[2])
    out.mkdir(parents=True, exist_ok=True)
    checks = []
    for args, rc_want, says in ((["--period-us", "5", "--out", str(out / "x.csv")], 2, "bad value for --period-us"),
                                (["--cpus", "0,zz", "--out", str(out / "x.csv")], 2, "bad CPU list"),
                                (["--seconds", "1"], 2, "usage"),
                                (["--out", "/nonexistent/dir/x.csv", "--seconds", "1"], 1, "cannot write")):
        r = subprocess.run([str(probe)] + args, capture_output=True, text=True)
        checks.append((f"{' '.join(args)}: exit {r.returncode} (want {rc_want}), says '{says}'",
                       r.returncode == rc_want and says in r.stderr))
    csv = out / "probe.csv"
    r = subprocess.run([str(probe), "--out", str(csv), "--seconds", "1", "--period-us", "1000",
                        "--threshold-us", "50"], capture_output=True, text=True)
    print(r.stdout, r.stderr, sep="")
    lines = csv.read_text().splitlines() if csv.exists() else []
    rows = [ln.split(",") for ln in lines[1:]]
    summary = [ln for ln in r.stdout.splitlines() if ln.startswith("cpu ")]
    cpus = {ln.split()[1].rstrip(":") for ln in summary}
    wakes = [int(ln.split()[2]) for ln in summary]
    checks.append(("run: exit 0", r.returncode == 0))
    checks.append(("run: CSV header", lines[:1] == ["cpu,release_ns,latency_ns,skipped"]))
    checks.append((f"run: {len(rows)} rows, each a probed CPU and a latency above 50 us",
                   all(len(x) == 4 and x[0] in cpus and int(x[2]) > 50_000 for x in rows)))
    checks.append((f"run: a summary line per CPU, wake-ups of 1 s at 1 kHz ({wakes})",
                   bool(wakes) and all(500 <= w <= 1001 for w in wakes)))
    # 3. attribution: a cycle released at 10 ms, 2 ms late, 0.05 ms of work
    miss = SimpleNamespace(header=SimpleNamespace(t_mono_ns=10_000_000), wakeup_latency_ns=2_000_000,
                           exec_ns=50_000, skipped=0, period_ns=1_000_000)
    ms = 1_000_000
    stalled = [(9 * ms, 200_000), (10 * ms + 250_000, 1_700_000)]  # blocked 10.25..11.95 of 10..12.05
    sliver = [(10 * ms + 250_000, 200_000)]
    f = blocked_fraction(stalled, 10 * ms, 12 * ms + 50_000)
    checks.append((f"blocked share of the cycle's span in a stall {f:.2f} (0.83)", abs(f - 1.7 / 2.05) < 1e-9))
    for name, pr, want in (("probe stalled", stalled, 1), ("probe quiet", [], 0), ("a sliver", sliver, 0)):
        ex, un, by = attribute([miss], [], [], pr)
        checks.append((f"attribution, {name}: explained {len(ex)} (want {want}), by {by}",
                       len(ex) == want and len(un) == 1 - want and by["probe"] == want))
    # 4. a safe state for repeated deadline misses (analyze.safe_entries): the machine's when both
    #    loops woke late and the controller's own work stayed short; not when its work overran or
    #    the plant's loop was on time
    def event(t, code, text):
        return SimpleNamespace(node="controller", code=code, text=text, header=SimpleNamespace(t_mono_ns=t, t_sim=t * 1e-9))

    def cycle(t, cause, exec_ns):
        return SimpleNamespace(header=SimpleNamespace(t_mono_ns=t), miss_cause=cause, exec_ns=exec_ns, period_ns=ms,
                               skipped=0, wakeup_latency_ns=2 * ms if cause == 1 else 20_000)
    events = [event(100 * ms - 1, 5, "repeated deadline misses"), event(100 * ms, 3, "safe state")]
    for name, ctrl, plant, want in (
            ("both loops late, short work", [cycle((88 + k) * ms, 1, 20_000) for k in range(10)], [cycle(90 * ms, 1, 0)], True),
            ("our work overran", [cycle((88 + k) * ms, 2, 1_500_000) for k in range(10)], [cycle(90 * ms, 1, 0)], False),
            ("the plant on time", [cycle((88 + k) * ms, 1, 20_000) for k in range(10)], [cycle(90 * ms, 0, 0)], False)):
        x = safe_entries({"UFM_EVENTS": events, "UFM_TIMING_CTRL": ctrl, "UFM_TIMING_PLANT": plant})
        checks.append((f"safe state for repeated misses, {name}: explained {x[0]['explained']} (want {want})",
                       len(x) == 1 and x[0]["explained"] == want and x[0]["starved"] == want))
    return report(checks)


if __name__ == "__main__":
    sys.exit(main())
