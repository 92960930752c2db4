"""A recorded bus log through the controller's per-cycle core offline, cycle by cycle as the
controller saw it (build/tools/ctl_replay, docs/replay.md), each torque command compared with the
logged one bit for bit; and, with other gains, what they would have commanded on the same data.

    tools/replay RUN_DIR [--log FILE] [--config FILE] [--set SECTION.KEY=VALUE ...] [--law NAME]
                 [--lockstep | --realtime] [--guard-us U] [--out DIR] [--build-dir DIR]

RUN_DIR is a folder tools/run or tools/vstack left (bus.log, config.ini, run.json); --log takes
another candump log (candump -l's, can_record's) instead of RUN_DIR/bus.log. Lockstep or real time
comes from run.json, else from the log itself (lockstep: every running command carries the counter
of the sensor set before it). Written into --out (default RUN_DIR/replay): commands.csv (each
logged command beside the replayed one), schedule.txt (the cycle and frames each command had),
replay.lcmlog (the replayed controller's telemetry).

--config FILE (a whole configuration) and --set SECTION.KEY=VALUE (changes to the run's) replay the
same frames, in the same cycles, through the other configuration: variant.csv, diff.csv (each
command of both and their difference), diff.md (the summary table) and diff.png.

stdout: one JSON line {"replay": RUN_DIR, "commands", "identical", "undetermined", ...}; exit
status 0 when every command whose input the log determines is reproduced bit for bit, 1 when one
is not, 2 on bad input.
"""
import argparse
import csv
import json
import math
import os
import pathlib
import subprocess
import sys

ROOT = pathlib.Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tools"))
from ini_set import ini_set, parse  # noqa: E402

RUN = 1  # ufm_torque_mode_t


def detect_lockstep(log: pathlib.Path) -> bool:
    """True if every running TorqueCmd answers the JointAngles counter before it (lockstep)."""
    from analyze import decode_bus_log

    frames, _ = decode_bus_log(str(ROOT / "protocol" / "ufm.dbc"), log)
    joints, running, answered = None, 0, 0
    for _, name, sig in frames:
        if name == "JointAngles":
            joints = sig["counter"]
        elif name == "TorqueCmd" and sig["mode"] == RUN:
            running += 1
            answered += joints is not None and sig["counter"] == joints
    return running > 0 and answered == running


CONTROLLER_IDS = (0x080, 0x701)  # TorqueCmd, CtrlStatus


def sends_log(log: pathlib.Path, trace: pathlib.Path, out: pathlib.Path) -> pathlib.Path:
    """A wire: run's log restamped with when the controller saw each frame happen.

    On a bus with wire time a frame's stamp is its end on the wire. The controller's command may
    have waited there behind another frame, and a frame reached the nodes only when the bus
    process put it on the bus, late by its own wake-up. The bus's trace (can_wire_bus --trace) has
    both: the controller's frames take the time it asked to send them, the others the time they
    were put on the bus."""
    when = {}
    with open(trace, newline="") as f:
        for r in csv.DictReader(f):
            if r["what"] == "frame":
                ident = int(r["id"])
                when[(ident, int(r["end_ns"]) // 1000)] = int(r["queued_ns"] if ident in CONTROLLER_IDS else r["put_ns"])
    lines = []
    for line in log.read_text().splitlines():
        parts = line.split()
        if len(parts) == 3 and parts[0].startswith("(") and "#" in parts[2]:
            sec, usec = parts[0][1:-1].split(".")
            key = (int(parts[2].split("#")[0], 16), int(sec) * 1_000_000 + int(usec))
            if key in when:
                t = when[key]
                line = f"({t // 1_000_000_000}.{t % 1_000_000_000:09d}) {parts[1]} {parts[2]}"
        lines.append(line)
    path = out / "bus_sends.log"
    path.write_text("\n".join(lines) + "\n")
    return path


def ctl_replay(binary, config, log, lockstep, out_csv, extra):
    cmd = [str(binary), "--config", str(config), "--log", str(log), "--lockstep" if lockstep else "--realtime",
           "--out", str(out_csv), *extra]
    r = subprocess.run(cmd, capture_output=True, text=True)
    if r.returncode != 0 or not r.stdout.strip():
        print(f"replay: {r.stderr.strip() or 'ctl_replay failed'}", file=sys.stderr)
        raise SystemExit(2)
    return json.loads(r.stdout.strip().splitlines()[-1])


def read_rows(path):
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def diff_table(base_rows, var_rows, dt):
    """Per command: time, both torques, the difference; and a summary per joint."""
    rows, summary = [], {}
    for b, v in zip(base_rows, var_rows):
        t = int(b["cycle"]) * dt
        r = {"k": b["k"], "t": f"{t:.3f}", "mode": b["mode"]}
        for j in ("1", "2"):
            tb, tv = float(b[f"tau{j}"]), float(v[f"tau{j}"])
            r[f"tau{j}"], r[f"tau{j}_variant"], r[f"dtau{j}"] = repr(tb), repr(tv), repr(tv - tb)
        rows.append(r)
    for j in ("1", "2"):
        d = [float(r[f"dtau{j}"]) for r in rows if int(r["mode"]) == RUN]
        base = [float(r[f"tau{j}"]) for r in rows if int(r["mode"]) == RUN]
        var = [float(r[f"tau{j}_variant"]) for r in rows if int(r["mode"]) == RUN]
        rms = lambda x: math.sqrt(sum(v * v for v in x) / len(x)) if x else float("nan")  # noqa: E731
        steps = lambda x: [b - a for a, b in zip(x, x[1:])]  # noqa: E731
        summary[f"joint{j}"] = {"commands": len(d), "differ": sum(1 for v in d if v != 0.0),
                                "rms_diff": rms(d), "max_abs_diff": max((abs(v) for v in d), default=float("nan")),
                                "rms": rms(base), "rms_variant": rms(var),
                                "dtau_rms": rms(steps(base)), "dtau_rms_variant": rms(steps(var))}
    return rows, summary


def write_diff(out: pathlib.Path, rows, summary, what: str):
    with open(out / "diff.csv", "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0].keys()) if rows else ["k"])
        w.writeheader()
        w.writerows(rows)
    lines = [f"# Replay with {what}", "",
             "The recorded frames, in the cycles the recorded controller had them, through the other "
             "configuration; joint torques of the running commands [N m].", "",
             "| joint | commands | differ | rms difference | max difference | rms recorded | rms variant "
             "| step rms recorded | step rms variant |", "|---|---|---|---|---|---|---|---|---|"]
    for j, s in summary.items():
        lines.append(f"| {j[-1]} | {s['commands']} | {s['differ']} | {s['rms_diff']:.3f} | {s['max_abs_diff']:.3f} "
                     f"| {s['rms']:.3f} | {s['rms_variant']:.3f} | {s['dtau_rms']:.3f} | {s['dtau_rms_variant']:.3f} |")
    (out / "diff.md").write_text("\n".join(lines) + "\n")
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        return
    t = [float(r["t"]) for r in rows]
    fig, ax = plt.subplots(3, 1, figsize=(9, 7), sharex=True)
    for j, a in zip(("1", "2"), ax[:2]):
        a.plot(t, [float(r[f"tau{j}"]) for r in rows], lw=0.8, label="recorded configuration")
        a.plot(t, [float(r[f"tau{j}_variant"]) for r in rows], lw=0.8, label=what)
        a.set_ylabel(f"tau{j} [N m]")
        a.legend(loc="upper right", fontsize=8)
    for j in ("1", "2"):
        ax[2].plot(t, [float(r[f"dtau{j}"]) for r in rows], lw=0.8, label=f"joint {j}")
    ax[2].set_ylabel("variant - recorded [N m]")
    ax[2].set_xlabel("mission time [s]")
    ax[2].legend(loc="upper right", fontsize=8)
    fig.tight_layout()
    fig.savefig(out / "diff.png", dpi=110)
    plt.close(fig)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0], formatter_class=argparse.RawDescriptionHelpFormatter,
                                 epilog=__doc__.split("\n\n", 1)[1])
    ap.add_argument("run_dir")
    ap.add_argument("--log")
    ap.add_argument("--config", help="replay the same data through this configuration too")
    ap.add_argument("--set", action="append", default=[], metavar="SECTION.KEY=VALUE",
                    help="... or through the run's with these changes")
    ap.add_argument("--law")
    mode = ap.add_mutually_exclusive_group()
    mode.add_argument("--lockstep", action="store_true")
    mode.add_argument("--realtime", action="store_true")
    ap.add_argument("--guard-us", type=float)
    ap.add_argument("--out")
    ap.add_argument("--build-dir", default=str(ROOT / "build"))
    a = ap.parse_args(argv)
    run = pathlib.Path(a.run_dir)
    log = pathlib.Path(a.log) if a.log else run / "bus.log"
    config = run / "config.ini"
    binary = pathlib.Path(a.build_dir) / "tools" / "ctl_replay"
    for what, p in (("bus log", log), ("configuration", config), ("ctl_replay (build first)", binary)):
        if not p.is_file():
            print(f"replay: no {what} {p}", file=sys.stderr)
            return 2
    info = json.loads((run / "run.json").read_text()) if (run / "run.json").is_file() else {}
    if a.lockstep or a.realtime:
        lockstep = a.lockstep
    elif "lockstep" in info:
        lockstep = bool(info["lockstep"])
    else:
        lockstep = detect_lockstep(log)
    out = pathlib.Path(a.out) if a.out else run / "replay"
    out.mkdir(parents=True, exist_ok=True)
    if not a.log and (run / "wire.csv").is_file():
        log = sends_log(log, run / "wire.csv", out)
    extra = (["--law", a.law] if a.law else []) + (["--guard-us", repr(a.guard_us)] if a.guard_us is not None else [])
    base = ctl_replay(binary, config, log, lockstep, out / "commands.csv",
                      extra + ["--schedule-out", str(out / "schedule.txt"), "--lcmlog", str((out / "replay.lcmlog").resolve())])
    result = {"replay": str(run), **{k: v for k, v in base.items() if k != "replay"}}
    if str(info.get("can", "")).startswith("fault:"):
        result["note"] = "the controller's receive had injected faults: what it saw is not what the log shows"
    if a.config or a.set:
        variant = out / "variant.ini"
        try:
            text = pathlib.Path(a.config or config).read_text()
            variant.write_text(ini_set(text, parse(a.set)) if a.set else text)
        except (OSError, KeyError, ValueError) as e:
            print(f"replay: {e.args[0] if e.args else e}", file=sys.stderr)
            return 2
        sched = [] if lockstep else ["--schedule-in", str(out / "schedule.txt")]
        law = ["--law", a.law or base["law"]]
        var = ctl_replay(binary, variant, log, lockstep, out / "variant.csv", sched + law)
        rows, summary = diff_table(read_rows(out / "commands.csv"), read_rows(out / "variant.csv"),
                                   1.0 / rate_hz(variant))
        what = (f"{a.config}" if a.config else "") + (" with " if a.config and a.set else "") + ", ".join(a.set)
        write_diff(out, rows, summary, what)
        result["variant"] = {"config": what, "commands": var["commands"], **summary}
    print(json.dumps(result))
    return 0 if base["determined_differ"] == 0 and base["replayed"] == base["commands"] and base.get("lost_at", -1) < 0 else 1


def rate_hz(config: pathlib.Path) -> float:
    import configparser

    c = configparser.ConfigParser(inline_comment_prefixes=(";",))
    c.read(config)
    return float(c["timing"]["rate_hz"])


if __name__ == "__main__":
    sys.exit(main())
