"""tools/replay against logs whose every command is known (docs/replay.md).

    check_replay.py BUILD OUT golden      the short lockstep log kept in tests/golden/replay: every
                                          command bit for bit (a regression test of the whole
                                          per-cycle path); other gains change them; bad logs
    check_replay.py BUILD OUT vstack      real-time runs in virtual time (tools/vstack: the same
                                          node, its bus log by construction complete), ties of
                                          the plant's frames with the releases, preemptions,
                                          overruns, an outage, a restarted plant, lost frames
    check_replay.py BUILD OUT demo        the demo's four lockstep runs (tools/run, as tools/demo)
    check_replay.py BUILD OUT --write-golden   record tests/golden/replay anew (after a change of
                                          the controller's behaviour that is meant; say why)
"""
import json
import pathlib
import shutil
import subprocess
import sys

ROOT = pathlib.Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "tools"))
from checks import report  # noqa: E402

GOLDEN = ROOT / "tests" / "golden" / "replay"
DEMO_LAWS = ("ANFSMC", "NFTSMC", "IFTSMC", "NFSMC")


def replay(build, run_dir, *args, out=None):
    cmd = [sys.executable, str(ROOT / "tools" / "replay.py"), str(run_dir), "--build-dir", str(build), *args]
    if out:
        cmd += ["--out", str(out)]
    r = subprocess.run(cmd, capture_output=True, text=True)
    res = json.loads(r.stdout.strip().splitlines()[-1]) if r.stdout.strip() else {}
    return r.returncode, res, r.stderr.strip()


def all_identical(tag, rc, res, undetermined_ok=False):
    n = res.get("commands", 0)
    print(f"{tag}: {json.dumps(res)}")
    checks = [(f"{tag}: exits 0", rc == 0),
              (f"{tag}: every one of {n} commands replayed and identical ({res.get('identical')})",
               n > 0 and res.get("identical") == n and res.get("replayed") == n)]
    if not undetermined_ok:
        checks.append((f"{tag}: none undetermined ({res.get('undetermined')})", res.get("undetermined") == 0))
    return checks


def golden(build, out: pathlib.Path) -> list:
    checks = all_identical("golden", *replay(build, GOLDEN, out=out / "golden")[:2])
    # Other gains on the same frames: the commands differ, the recorded replay does not.
    rc, res, _ = replay(build, GOLDEN, "--set", "anfsmc.C1=20 20", out=out / "variant")
    v = res.get("variant", {})
    checks += [("variant: the recorded configuration still gives every command", rc == 0 and res.get("identical") == res.get("commands")),
               (f"variant: C1 = 20 changes joint 1's commands ({v.get('joint1', {}).get('differ')} differ)",
                v.get("joint1", {}).get("differ", 0) > 0.9 * v.get("joint1", {}).get("commands", 1)),
               ("variant: diff.csv, diff.md, diff.png", all((out / "variant" / f).is_file() for f in ("diff.csv", "diff.md", "diff.png")))]
    rc, _, err = replay(build, GOLDEN, "--set", "anfsmc.no_such_key=1", out=out / "bad_set")
    checks.append((f"a --set of a key the file has not: exit 2 and a message ({err[-80:]})", rc == 2 and "no_such_key" in err))
    # A bad log: lines that are no frame are counted and passed over, frames of other kinds too.
    bad = out / "bad"
    bad.mkdir(parents=True, exist_ok=True)
    shutil.copy(GOLDEN / "config.ini", bad / "config.ini")
    shutil.copy(GOLDEN / "run.json", bad / "run.json")
    lines = (GOLDEN / "bus.log").read_text().splitlines()
    noisy = []
    for i, line in enumerate(lines):
        noisy.append(line)
        if i % 97 == 0:
            noisy += ["garbage", "(1.0) vcan0 12345678#00", "(1.0) vcan0 123#R", ""]
    (bad / "bus.log").write_text("\n".join(noisy) + "\n")
    rc, res, _ = replay(build, bad)
    checks += all_identical("noisy log", rc, res)
    checks.append((f"noisy log: {res.get('unreadable_lines')} unreadable lines and {res.get('not_classic')} other frames counted",
                   res.get("unreadable_lines") == len(range(0, len(lines), 97)) and res.get("not_classic") == 2 * len(range(0, len(lines), 97))))
    # Read out of order (as a loopback recorder may): every 10th command before the sensor frame
    # it answered, the stamps as they were; the stamps give the order back.
    swapped, n_swapped = list(lines), 0
    for i in range(1, len(swapped)):
        if " 080#" in swapped[i] and " 120#" in swapped[i - 1] and i % 10 < 5:
            swapped[i - 1], swapped[i] = swapped[i], swapped[i - 1]
            n_swapped += 1
    (bad / "bus.log").write_text("\n".join(swapped) + "\n")
    rc, res, _ = replay(build, bad)
    checks += all_identical(f"{n_swapped} commands read before their sensor frame", rc, res)
    # Cut in the middle of a cycle: what is there is replayed, the rest said.
    (bad / "bus.log").write_text("\n".join(lines[: len(lines) // 2 + 1]) + "\n")
    rc, res, _ = replay(build, bad)
    checks.append((f"cut log: its {res.get('replayed')} commands replayed, identical ({res.get('identical')})",
                   res.get("identical", -1) == res.get("replayed", -2) and res.get("commands", 0) - res.get("replayed", 0) <= 1))
    (bad / "bus.log").write_text("\n".join(line for line in lines if " 080#" not in line and " 701#" not in line) + "\n")
    rc, _, err = replay(build, bad)
    checks.append((f"a log without the controller: exit 2 ({err[-70:]})", rc == 2 and "TorqueCmd" in err))
    rc, _, err = replay(build, out / "no_such_dir")
    checks.append((f"no run folder: exit 2 ({err[-60:]})", rc == 2))
    return checks


# name -> vstack flags: each a real-time run of the node in virtual time, its bus log complete.
VSTACK = {
    "clean": [],
    "ties": ["--phase-us", "0"],  # the plant's frames stamped at the controller's releases
    "preempted": ["--preempt", "controller:1.0:5.5", "--preempt", "both:2.0:3"],
    "overruns": ["--inject-stall", "1500:3.5:3"],
    "outage": ["--outage", "1.5:0.05", "--outage", "2.2:0.0105"],
    "restart": ["--kill", "plant:1.2:1.6"],
    "lossy_plant": ["--plant-faults", "loss=0.05,delay_ms=2,seed=3"],
}


def vstack(build, out: pathlib.Path) -> list:
    checks = []
    for name, flags in VSTACK.items():
        d = out / "vstack" / name
        shutil.rmtree(d, ignore_errors=True)
        d.parent.mkdir(parents=True, exist_ok=True)
        r = subprocess.run([str(pathlib.Path(build) / "tools" / "vstack"), "--config", str(ROOT / "config" / "ufm.ini"),
                            "--out", str(d), "--duration", "3", *flags], capture_output=True, text=True)
        checks.append((f"vstack {name}: runs", r.returncode == 0))
        rc, res, _ = replay(build, d)
        checks += all_identical(f"vstack {name}", rc, res, undetermined_ok=True)
        checks.append((f"vstack {name}: read as real time", res.get("mode") == "realtime"))
        if name == "ties":
            checks.append((f"ties: the commands whose frames came with the release are undetermined ({res.get('undetermined')})",
                           res.get("undetermined", 0) > 2500))
        if name == "outage":
            checks.append((f"outage: the cycles whose commands the bus refused replayed unlogged ({res.get('unlogged')})",
                           45 <= res.get("unlogged", 0) <= 70))
    return checks


def demo(build, out: pathlib.Path) -> list:
    checks = []
    for law in DEMO_LAWS:
        d = out / "demo" / law
        r = subprocess.run([sys.executable, str(ROOT / "tools" / "run_stack.py"), "--lockstep", "--no-rt", "--quiet",
                            "--no-metrics", "--build-dir", str(build), "--law", law, "--duration", "2",
                            "--out", str(d), "--timeout", "300"], capture_output=True, text=True)
        checks.append((f"demo {law}: runs", r.returncode == 0))
        rec = (d / "recorder.log").read_text().strip() if (d / "recorder.log").exists() else ""
        print(f"demo {law}: {rec}")
        checks += all_identical(f"demo {law}", *replay(build, d)[:2])
    return checks


def write_golden(build, out: pathlib.Path) -> int:
    d = out / "golden_run"
    r = subprocess.run([sys.executable, str(ROOT / "tools" / "run_stack.py"), "--lockstep", "--no-rt", "--quiet",
                        "--no-metrics", "--build-dir", str(build), "--duration", "0.4", "--out", str(d)],
                       capture_output=True, text=True)
    if r.returncode != 0:
        print(r.stdout[-2000:], r.stderr[-2000:])
        return 1
    GOLDEN.mkdir(parents=True, exist_ok=True)
    shutil.copy(d / "bus.log", GOLDEN / "bus.log")
    shutil.copy(d / "config.ini", GOLDEN / "config.ini")
    (GOLDEN / "run.json").write_text(json.dumps({"lockstep": True, "can": "loopback"}, indent=2) + "\n")
    print(f"check_replay: wrote {GOLDEN}")
    return 0


def main() -> int:
    build, out, what = sys.argv[1], pathlib.Path(sys.argv[2]), sys.argv[3]
    out.mkdir(parents=True, exist_ok=True)
    if what == "--write-golden":
        return write_golden(build, out)
    return report({"golden": golden, "vstack": vstack, "demo": demo}[what](build, out))


if __name__ == "__main__":
    sys.exit(main())
