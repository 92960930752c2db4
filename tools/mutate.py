"""Mutation testing of the C sources that decide behaviour, against the deterministic tests.

    tools/mutate [--out DIR] [--dirs controller/src,protocol/src,common/src] [--files PATTERN]
                 [--jobs N] [--sample N] [--seed S] [--report-only] [--retest-survivors]
                 [--no-sanitizers]

Mutants come from universalmutator (PyPI, its C rules), one source file at a time. Each is first
compiled on its own at -O2 without debug information, from the same flags as the build's: a
mutant that does not compile is invalid (left out); one whose object code is byte for byte the
original's is equivalent, listed with that reason; one whose object code equals an earlier
mutant's is a duplicate of it (trivial compiler equivalence: the same program, tested once).
A mutant listed in tools/mutate_equivalent.tsv (file, original line, mutant line, reason) was
judged equivalent by reading: not tested, listed with that reason.
The others are built into a copy of the tree, one per job (DIR/slots/K: its own build/), and
run against the file's tests - the deterministic unit tests of its library, each built just
before it runs and timed out at 3x its own time and 2 s. One that passes them all is built
again with the sanitizers and run against the same tests as CI's tools/test-sanitize runs them
(build-asan/, tools/sanitize.env; --no-sanitizers leaves this out). A mutant is killed when it
does not build, a test fails or a test times out in either build; it survives when CI's two
builds pass it.

DIR/results/FILE.jsonl holds each tested mutant (a rerun skips those: resumable); DIR/report.md
the survivors by file and line with their change, and the equivalent mutants with their reason.
stdout: one JSON line per folder, {"bench": "mutation", "dir", "mutants", "killed", "equivalent",
"score"} with score = killed / (mutants - equivalent) over the valid, distinct mutants tested
("sampled": true and the sample size when --sample chose a subset). The full run takes hours on
two cores; it is not part of ./tools/test or ./tools/bench.
"""
import argparse
import concurrent.futures
import difflib
import fnmatch
import hashlib
import json
import os
import pathlib
import queue
import random
import re
import shlex
import shutil
import signal
import subprocess
import sys
import tempfile
import time

ROOT = pathlib.Path(__file__).resolve().parents[1]

# The sources of each folder that decide behaviour, and the tests that judge their mutants
# (ctest -R): the folder's deterministic unit tests, and for the control library the closed loop
# on the AMM plant too (the only test of its process-facing core.c). They run fastest first, and
# a mutant stops at the first that fails. can_socket.c (SocketCAN, tested on vcan in
# a VM), rt.c, clock.c and node.c (the real-time loop and its process, judged by timing tests
# that measure rather than assert) are not mutated.
PLAN = {
    "controller/src": {"files": ["*.c"], "tests": r"^(test_ctl_.*|test_supervisor|test_gauges|closed_loop_amm)$"},
    "protocol/src": {"files": ["can_protocol.c", "can_mailbox.c", "can_watch.c", "can_fault.c", "can_mem.c", "can_wire.c",
                               "can_bus.c"],
                     "tests": r"^test_can_(protocol|watch|mem|wire|fault_model|dbc_agreement|bus_load|bus)$",
                     "extra": {"can_fault.c": r"|^test_can_fault$", "can_mailbox.c": r"|^test_can_fault$"}},
    "common/src": {"files": ["config.c", "arm_config.c", "scenario.c", "ring.c", "telemetry.c"],
                   "tests": r"^(test_config|test_scenario|test_telemetry|test_ctl_config|test_truth|test_sensors|tools_config_ref|test_ring)$"},
}
EQUIVALENT_REASON = "compiles to the original's object code at -O2 (trivial compiler equivalence)"
# Mutants judged equivalent by reading (a different program with the same behaviour, where the
# compiler cannot see it): file, original line, mutant line, reason; tab-separated.
JUDGED = ROOT / "tools" / "mutate_equivalent.tsv"
SANITIZE_ENV = ROOT / "tools" / "sanitize.env"


def judged(path: pathlib.Path = JUDGED) -> dict:
    """{(file, original line, mutant line): reason}, the lines stripped."""
    out = {}
    if not path.exists():
        return out
    for n, line in enumerate(path.read_text().splitlines(), 1):
        if not line.strip() or line.startswith("#"):
            continue
        cols = line.split("\t")
        if len(cols) != 4 or not all(c.strip() for c in cols):
            raise SystemExit(f"mutate: {path}:{n}: want 4 tab-separated columns (file, original, mutant, reason)")
        out[(cols[0].strip(), cols[1].strip(), cols[2].strip())] = cols[3].strip()
    return out


def judged_reason(table: dict, rec: dict):
    """The reason rec's one-line change was judged equivalent, or None."""
    lines = rec["change"].splitlines()
    if len(lines) != 2 or not lines[0].startswith("- ") or not lines[1].startswith("+ "):
        return None
    return table.get((rec["file"], lines[0][2:].strip(), lines[1][2:].strip()))


def sh(cmd, **kw):
    return subprocess.run(cmd, capture_output=True, text=True, **kw)


def compile_command(build: pathlib.Path, src: pathlib.Path) -> list:
    """The build's compiler and flags for src, without its output and input, and with CI's -Werror:
    what TCE compiles with. A mutant CI's build refuses (an error, or a warning under -Werror)
    cannot land, whatever a local build without -Werror makes of it: it is invalid."""
    for e in json.loads((build / "compile_commands.json").read_text()):
        if pathlib.Path(e["file"]).resolve() == src.resolve():
            args = e["arguments"] if "arguments" in e else shlex.split(e["command"])
            out, skip = [], False
            for a in args:
                if skip:
                    skip = False
                    continue
                if a in ("-o", "-MF", "-MT", "-MQ"):
                    skip = True
                    continue
                if a in ("-c", "-MD", "-MMD") or a == e["file"] or a.endswith(src.name):
                    continue
                if re.match(r"^-O\d|^-g", a):
                    continue
                out.append(a)
            return [a for a in out if a != "-Werror"] + ["-Werror"]
    raise SystemExit(f"mutate: {src} is not in {build}/compile_commands.json (build the tree first)")


def object_hash(cc: list, src_dir: pathlib.Path, text: str):
    """SHA-256 of the object code of text compiled as a file of src_dir with cc, or None if cc refuses it."""
    with tempfile.TemporaryDirectory() as td:
        o = pathlib.Path(td) / "m.o"
        r = subprocess.run(cc + ["-O2", "-g0", "-iquote", str(src_dir), "-x", "c", "-c", "-", "-o", str(o)],
                           input=text, capture_output=True, text=True)
        return hashlib.sha256(o.read_bytes()).hexdigest() if r.returncode == 0 else None


def generate(src: pathlib.Path, work: pathlib.Path) -> list:
    """universalmutator's mutants of src: [(index, text)]."""
    d = work / "gen" / src.name
    shutil.rmtree(d, ignore_errors=True)
    d.mkdir(parents=True)
    r = sh([str(ROOT / ".venv" / "bin" / "mutate"), str(src), "c", "--noCheck", "--mutantDir", str(d)], cwd=d)
    if r.returncode != 0:
        raise SystemExit(f"mutate: universalmutator failed on {src}: {r.stderr.strip()[-300:]}")
    out = []
    for f in d.glob(f"{src.stem}.mutant.*{src.suffix}"):
        out.append((int(f.name.split(".mutant.")[1].split(".")[0]), f.read_text()))
    return sorted(out)


def change(orig: str, text: str):
    """(line, '- old / + new') of a one-line mutant. A line put in shows as the line before it
    gaining it, a line taken out as that line becoming nothing."""
    a, b = orig.splitlines(), text.splitlines()
    ops = [o for o in difflib.SequenceMatcher(None, a, b, autojunk=False).get_opcodes() if o[0] != "equal"]
    if len(ops) == 1:
        tag, i1, i2, j1, j2 = ops[0]
        if tag == "replace" and i2 - i1 == 1 and j2 - j1 == 1:
            return i1 + 1, f"- {a[i1].strip()}\n+ {b[j1].strip()}"
        if tag == "insert" and i1 > 0 and j2 - j1 == 1:
            return i1, f"- {a[i1 - 1].strip()}\n+ {a[i1 - 1].strip()} {b[j1].strip()}"
        if tag == "delete" and i2 - i1 == 1:
            return i1 + 1, f"- {a[i1].strip()}\n+ "
    d = list(difflib.unified_diff(a, b, lineterm="", n=0))
    m = re.search(r"@@ -(\d+)", "\n".join(d))
    return (int(m.group(1)) if m else 0), "\n".join(d[2:6])


def sanitize_env(path: pathlib.Path = SANITIZE_ENV) -> dict:
    """tools/sanitize.env: the sanitizers' options and test selection, as tools/test-sanitize
    (CI's step) uses them."""
    out = {}
    for line in path.read_text().splitlines():
        m = re.fullmatch(r"(\w+)='([^']*)'", line.strip())
        if m:
            out[m.group(1)] = m.group(2)
    want = {"UFM_ASAN_OPTIONS", "UFM_UBSAN_OPTIONS", "UFM_SANITIZE_LABELS", "UFM_SANITIZE_LABELS_EXCLUDE",
            "UFM_SANITIZE_EXCLUDE"}
    if want - out.keys():
        raise SystemExit(f"mutate: {path} lacks {', '.join(sorted(want - out.keys()))}")
    return out


class Build:
    """One of a slot's builds: its folder, cmake options, the ctest selection and the environment
    CI runs its tests with."""

    def __init__(self, name: str, path: pathlib.Path, cmake: list, select: list, env: dict):
        self.name, self.path, self.cmake, self.select, self.env = name, path, cmake, select, env

    def configure(self, src: pathlib.Path) -> None:
        r = sh(["cmake", "-S", str(src), "-B", str(self.path), "-G", "Ninja"] + self.cmake)
        if r.returncode != 0:
            raise SystemExit(f"mutate: cmake in {self.path}: {r.stderr.strip()[-400:]}")

    def _show(self, pattern: str) -> list:
        return json.loads(sh(["ctest", "--test-dir", str(self.path), "--show-only=json-v1", "-R", pattern]
                             + self.select).stdout)["tests"]

    def tests(self, pattern: str) -> list:
        """The tests matching the pattern: (name, command, environment, working directory)."""
        out = []
        for t in self._show(pattern):
            props = {p["name"]: p["value"] for p in t.get("properties", [])}
            env = dict(os.environ) | self.env | dict(v.split("=", 1) for v in props.get("ENVIRONMENT", []))
            out.append((t["name"], t["command"], env, props.get("WORKING_DIRECTORY", str(self.path))))
        return out

    def targets(self, pattern: str) -> list:
        """What the tests matching the pattern run (ninja targets): a check test's executable is
        named after it, and CTest knows its command only once it is built; a scripted test's
        programs are the arguments of its command under the build folder."""
        shown = self._show(pattern)
        known = set(re.findall(r"^([^:\s]+):", sh(["ninja", "-C", str(self.path), "-t", "targets", "all"]).stdout, re.M))
        out = {t["name"] for t in shown if t["name"] in known}
        for t in shown:
            out |= {str(pathlib.Path(a).relative_to(self.path)) for a in t.get("command", [])[1:]
                    if a.startswith(str(self.path) + "/")} & known
        return sorted(out)

    def build_targets(self, targets: list) -> subprocess.CompletedProcess:
        return sh(["ninja", "-C", str(self.path)] + targets)

    def run_tests(self, tests: list, timeout: float) -> tuple:
        """(the first test that failed or timed out, or None; seconds)."""
        t0 = time.monotonic()
        for name, cmd, env, cwd in tests:
            # check kills a case that runs past its own timeout first (it puts each forked case
            # in a process group of its own, out of reach of ours)
            env = env | {"CK_DEFAULT_TIMEOUT": f"{0.8 * timeout:.1f}"}
            # its own process group: check forks each test case, and a case that loops forever
            # must go with the runner (an orphan would hold the pipes open)
            p = subprocess.Popen(cmd, env=env, cwd=cwd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                                 start_new_session=True)
            try:
                rc = p.wait(timeout=timeout)
            except subprocess.TimeoutExpired:
                rc = None
            finally:
                try:
                    os.killpg(p.pid, signal.SIGKILL)
                except ProcessLookupError:
                    pass
                p.wait()
                # and whatever of this build's programs outlived it (a case in its own group)
                subprocess.run(["pkill", "-9", "-f", f"^{re.escape(str(self.path))}/"], capture_output=True)
            if rc is None:
                return f"{name} (timeout)", time.monotonic() - t0
            if rc != 0:
                return name, time.monotonic() - t0
        return None, time.monotonic() - t0


class Slot:
    """A copy of the tree for one mutant at a time, with CI's two builds: build/ (Debug) and,
    unless left out, build-asan/ (the sanitizers, as tools/test-sanitize runs them). A mutant
    goes to the second only when the first passes it."""

    def __init__(self, work: pathlib.Path, k: int, sanitize: bool):
        self.root = work / "slots" / str(k)
        self.builds = [Build("plain", self.root / "build", ["-DCMAKE_BUILD_TYPE=Debug"], [], {})]
        if sanitize:
            e = sanitize_env()
            self.builds.append(Build("sanitizers", self.root / "build-asan", ["-DUFM_SANITIZE=ON"],
                                     ["-L", e["UFM_SANITIZE_LABELS"], "-LE", e["UFM_SANITIZE_LABELS_EXCLUDE"],
                                      "-E", e["UFM_SANITIZE_EXCLUDE"]],
                                     {"ASAN_OPTIONS": os.environ.get("ASAN_OPTIONS", e["UFM_ASAN_OPTIONS"]),
                                      "UBSAN_OPTIONS": os.environ.get("UBSAN_OPTIONS", e["UFM_UBSAN_OPTIONS"])}))

    def prepare(self) -> None:
        """The tree as it is now (uncommitted changes too): a file is copied when its content
        differs, with a new time stamp, so that the slot's builds see every change."""
        top = {"build", ".venv", "out", ".git"}
        for d, dirs, files in os.walk(ROOT):
            if pathlib.Path(d) == ROOT:
                dirs[:] = [n for n in dirs if n not in top and not n.startswith("build-")]
            dest = self.root / pathlib.Path(d).relative_to(ROOT)
            dest.mkdir(parents=True, exist_ok=True)
            for n in files:
                src, dst = pathlib.Path(d) / n, dest / n
                if src.is_symlink() or not src.is_file():
                    continue
                data = src.read_bytes()
                if not dst.exists() or dst.read_bytes() != data:
                    dst.write_bytes(data)
                    shutil.copymode(src, dst)
        venv = self.root / ".venv"
        if not venv.exists():
            venv.symlink_to(ROOT / ".venv")
        for b in self.builds:
            b.configure(self.root)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter, epilog=__doc__)
    ap.add_argument("--out", default=str(ROOT / "out" / "mutate"))
    ap.add_argument("--dirs", default=",".join(PLAN), help="folders, comma-separated")
    ap.add_argument("--files", help="only the files whose path matches this glob (e.g. '*sta.c')")
    ap.add_argument("--jobs", type=int, default=os.cpu_count() or 1)
    ap.add_argument("--sample", type=int, help="test this many of each folder's distinct mutants, drawn at random")
    ap.add_argument("--seed", type=int, default=19)
    ap.add_argument("--report-only", action="store_true", help="summarise DIR's results without running")
    ap.add_argument("--retest-survivors", action="store_true",
                    help="test the survivors again (after the tests changed)")
    ap.add_argument("--no-sanitizers", action="store_true",
                    help="leave out the second build (ASan + UBSan, as tools/test-sanitize): quicker, fewer kills")
    a = ap.parse_args(argv)
    dirs = [d for d in a.dirs.split(",") if d]
    bad = [d for d in dirs if d not in PLAN]
    if bad or a.jobs < 1:
        print(f"mutate: unknown folder {bad[0]} (known: {', '.join(PLAN)})" if bad else "mutate: --jobs needs 1 or more",
              file=sys.stderr)
        return 2
    if not (ROOT / ".venv" / "bin" / "mutate").exists():
        print("mutate: no universalmutator in .venv (run ./tools/bootstrap)", file=sys.stderr)
        return 2
    # the builds a mutant must pass to survive: CI's two (a survivor of fewer is tested again)
    stages = ["plain"] if a.no_sanitizers else ["plain", "sanitizers"]

    def judge(r):
        return r.get("tests"), r.get("stages", ["plain"])

    work = pathlib.Path(a.out).resolve()
    (work / "results").mkdir(parents=True, exist_ok=True)
    build = ROOT / "build"
    if not (build / "compile_commands.json").exists():
        print("mutate: build/ has no compile_commands.json: run ./tools/test (or cmake) first", file=sys.stderr)
        return 2

    # 1. the mutants, their classes by object code, the ones to test (with --sample, drawn in a
    #    seeded order and classified until the sample is full)
    todo, ledger = [], {}
    rng = random.Random(a.seed)
    table = judged()
    retest = set()
    # the object code of every mutant compiled so far (a rerun classifies from it)
    objects_file = work / "objects.jsonl"
    objects = {}
    if objects_file.exists():
        for line in objects_file.read_text().splitlines():
            r = json.loads(line)
            objects[r["key"]] = r["object"]
    for d in dirs:
        plan = PLAN[d]
        files = sorted({p for pat in plan["files"] for p in (ROOT / d).glob(pat)})
        if a.files:
            files = [p for p in files if fnmatch.fnmatch(str(p.relative_to(ROOT)), a.files)]
        pending, info = [], {}
        for src in files:
            rel = str(src.relative_to(ROOT))
            res_file = work / "results" / (rel.replace("/", "__") + ".jsonl")
            done = {}
            tests = plan["tests"] + plan.get("extra", {}).get(src.name, "")
            if res_file.exists():
                for line in res_file.read_text().splitlines():
                    r = json.loads(line)
                    done[r["id"]] = r
            # a survivor of other tests is tested again (more tests can only kill more); a report
            # keeps it, marked stale
            if not a.report_only:
                again = {k for k, r in done.items()
                         if r["status"] == "survived" and (a.retest_survivors or judge(r) != (tests, stages))}
                retest |= {f"{rel}#{k.split('#')[1]}" for k in again}
                done = {k: r for k, r in done.items() if k not in again}
            for r in done.values():
                reason = judged_reason(table, r) if r["status"] in ("survived", "killed") else None
                if reason and r["status"] == "killed":
                    print(f"mutate: {r['id']} is in {JUDGED.name} as equivalent but a test killed it "
                          f"({r.get('by')}): the judgement is wrong", file=sys.stderr)
                if reason and r["status"] == "survived":
                    r |= {"status": "equivalent", "reason": f"judged: {reason}"}
                elif r["status"] == "survived" and judge(r) != (tests, stages):
                    r["stale"] = True
            ledger[rel] = {"dir": d, "file": res_file, "done": done}
            if a.report_only:
                continue
            orig = src.read_text()
            cc = compile_command(build, src)
            info[rel] = {"orig": orig, "cc": cc, "dir": src.parent, "h0": object_hash(cc, src.parent, orig),
                         "seen": {r.get("object"): r["id"] for r in done.values() if r["status"] in ("killed", "survived")},
                         "tests": tests}
            mutants = generate(src, work)
            texts = {f"{rel}#{i}": text for i, text in mutants}
            # a record of an earlier version of the file (its number now names another change, or
            # none) is dropped: that mutant is drawn and tested again like any other
            for mid, r in list(done.items()):
                if mid not in texts or list(change(orig, texts[mid])) != [r.get("line"), r.get("change")]:
                    del done[mid]
            ledger[rel]["done"] = done
            info[rel]["seen"] = {r.get("object"): r["id"] for r in done.values() if r["status"] in ("killed", "survived")}
            # a mutant tested before is classified again, for the rules may have changed since
            # (CI's -Werror): every record counts under the same rules, kills and survivors alike
            for mid, r in list(done.items()):
                if r["status"] in ("killed", "survived") and mid in texts:
                    k = hashlib.sha256(("\0".join(cc) + "\0" + texts[mid]).encode()).hexdigest()
                    if k not in objects:
                        objects[k] = object_hash(cc, src.parent, texts[mid])
                        with objects_file.open("a") as fh:
                            fh.write(json.dumps({"key": k, "object": objects[k]}) + "\n")
                    if objects[k] is None:
                        done[mid] = {key: v for key, v in r.items() if key not in ("by", "seconds", "stale")} | {
                            "status": "invalid", "reason": "CI's build refuses it (-Werror)"}
                        with res_file.open("a") as fh:
                            fh.write(json.dumps(done[mid]) + "\n")
            pending += [(rel, i, text) for i, text in mutants if f"{rel}#{i}" not in done]
        if a.report_only:
            continue
        if a.sample:
            # survivors to test again come first: left in the pool, a sample that keeps the old
            # kills but redraws the old survivors would overstate the score
            rng.shuffle(pending)
            pending.sort(key=lambda m: f"{m[0]}#{m[1]}" not in retest)
            want = a.sample - sum(1 for rel in info for r in ledger[rel]["done"].values()
                                  if r["status"] in ("killed", "survived"))
        else:
            want = len(pending)
        t0, chunk, n_class = time.monotonic(), 8 * a.jobs, 0
        with concurrent.futures.ThreadPoolExecutor(a.jobs) as ex:
            while pending and want > 0:
                batch, pending = pending[:chunk], pending[chunk:]
                keys = [hashlib.sha256(("\0".join(info[m[0]]["cc"]) + "\0" + m[2]).encode()).hexdigest() for m in batch]
                hashes = list(ex.map(lambda mk: objects[mk[1]] if mk[1] in objects else
                                     object_hash(info[mk[0][0]]["cc"], info[mk[0][0]]["dir"], mk[0][2]), zip(batch, keys)))
                with objects_file.open("a") as fh:
                    for k, h in zip(keys, hashes):
                        if k not in objects:
                            objects[k] = h
                            fh.write(json.dumps({"key": k, "object": h}) + "\n")
                for (rel, i, text), h in zip(batch, hashes):
                    f, mid = info[rel], f"{rel}#{i}"
                    line, diff = change(f["orig"], text)
                    rec = {"id": mid, "file": rel, "line": line, "change": diff, "object": h}
                    n_class += 1
                    if h is None:
                        rec["status"] = "invalid"
                    elif h == f["h0"]:
                        rec |= {"status": "equivalent", "reason": EQUIVALENT_REASON}
                    elif h in f["seen"]:
                        rec |= {"status": "duplicate", "reason": f"the same object code as {f['seen'][h]}"}
                    elif judged_reason(table, rec):
                        rec |= {"status": "equivalent", "reason": f"judged: {judged_reason(table, rec)}"}
                    elif want > 0:
                        f["seen"][h] = mid
                        todo.append(rec | {"text": text, "tests": f["tests"], "stages": stages})
                        want -= 1
                        continue
                    else:
                        continue  # beyond the sample: left for a later run
                    ledger[rel]["done"][mid] = rec
                    with ledger[rel]["file"].open("a") as fh:
                        fh.write(json.dumps(rec) + "\n")
        print(f"mutate: {d}: {n_class} mutants classified in {time.monotonic() - t0:.0f} s, "
              f"{sum(1 for r in todo if ledger[r['file']]['dir'] == d)} to test", file=sys.stderr)

    # 2. the distinct valid mutants, built and tested in the slots
    if todo and not a.report_only:
        slots = [Slot(work, k, "sanitizers" in stages) for k in range(a.jobs)]
        for s in slots:
            s.prepare()
        # per test set and build: per slot the tests with the slot's own paths, the fastest first;
        # per test what it runs, built just before it (a mutant the first test kills builds
        # nothing more); per test its time-out, 3x its own time and 2 s more (a mutant that makes
        # a real-time test wait forever costs that, not the whole set's time)
        base = {}
        for pat in sorted({r["tests"] for r in todo}):
            for k, b0 in enumerate(slots[0].builds):
                tg = b0.targets(pat)
                for s in slots:
                    r = s.builds[k].build_targets(tg)
                    if r.returncode != 0:
                        print(f"mutate: the unmutated tree does not build ({b0.name}): {r.stdout[-400:]}", file=sys.stderr)
                        return 2
                cost = {}
                for t in b0.tests(pat):
                    bad, cost[t[0]] = b0.run_tests([t], 600)
                    if bad:
                        print(f"mutate: the unmutated tree fails {bad} ({b0.name})", file=sys.stderr)
                        return 2
                per_test = {t[0]: b0.targets(f"^{re.escape(t[0])}$") for t in b0.tests(pat)}
                base[pat, k] = ({id(s): sorted(s.builds[k].tests(pat), key=lambda t: cost[t[0]]) for s in slots},
                                per_test, {name: 2.0 + 3.0 * c for name, c in cost.items()})
        free = queue.Queue()
        for s in slots:
            free.put(s)

        def test(rec):
            s = free.get()
            try:
                path = s.root / rec["file"]
                orig = path.read_text()
                try:
                    path.write_text(rec["text"])
                    t0 = time.monotonic()
                    for k, b in enumerate(s.builds):
                        tests, per_test, timeout = base[rec["tests"], k]
                        under = "" if k == 0 else f" ({b.name})"
                        for t in tests[id(s)]:
                            if b.build_targets(per_test[t[0]]).returncode != 0:
                                return rec | {"status": "killed", "by": "build" + under,
                                              "seconds": round(time.monotonic() - t0, 2)}
                            bad, _ = b.run_tests([t], timeout[t[0]])
                            if bad:
                                return rec | {"status": "killed", "by": bad + under,
                                              "seconds": round(time.monotonic() - t0, 2)}
                    return rec | {"status": "survived", "seconds": round(time.monotonic() - t0, 2)}
                finally:
                    path.write_text(orig)
            finally:
                free.put(s)

        t0 = time.monotonic()
        n = 0
        with concurrent.futures.ThreadPoolExecutor(a.jobs) as ex:
            for rec in ex.map(test, todo):
                rec.pop("text")
                led = ledger[rec["file"]]
                led["done"][rec["id"]] = rec
                with led["file"].open("a") as f:
                    f.write(json.dumps(rec) + "\n")
                n += 1
                if n % 25 == 0 or n == len(todo):
                    print(f"mutate: {n}/{len(todo)} tested, {time.monotonic() - t0:.0f} s", file=sys.stderr)

    # 3. the summary and the report
    lines, summary = [], {}
    for rel, led in ledger.items():
        s = summary.setdefault(led["dir"], {"mutants": 0, "killed": 0, "equivalent": 0, "survived": [],
                                            "equivalents": [], "seconds": 0.0})
        for r in led["done"].values():
            if r["status"] in ("invalid", "duplicate"):
                continue
            s["mutants"] += 1
            s["seconds"] += r.get("seconds", 0.0)
            if r["status"] == "killed":
                s["killed"] += 1
            elif r["status"] == "equivalent":
                s["equivalent"] += 1
                s["equivalents"].append(r)
            else:
                s["survived"].append(r)
    md = ["# Mutation testing", "", "| folder | mutants | killed | equivalent | survived | score | building and testing (s) |",
          "|---|---|---|---|---|---|---|"]
    for d, s in summary.items():
        tested = s["mutants"] - s["equivalent"]
        score = round(s["killed"] / tested, 4) if tested else None
        row = {"bench": "mutation", "dir": d, "mutants": s["mutants"], "killed": s["killed"],
               "equivalent": s["equivalent"], "score": score}
        if a.sample:
            row |= {"sampled": True, "sample": a.sample}
        lines.append(json.dumps(row))
        md.append(f"| {d} | {s['mutants']} | {s['killed']} | {s['equivalent']} | {len(s['survived'])} | "
                  f"{'-' if score is None else f'{100 * score:.1f} %'} | {s['seconds']:.0f} |")
    for d, s in summary.items():
        md += ["", f"## {d}: survivors", ""]
        for r in sorted(s["survived"], key=lambda r: (r["file"], r["line"])):
            stale = " (under an earlier test set)" if r.get("stale") else ""
            md += [f"- `{r['file']}:{r['line']}` ({r['id']}){stale}", "", "```diff", r["change"], "```"]
        md += ["", f"## {d}: equivalent mutants", ""]
        md += [f"- `{r['file']}:{r['line']}` `{r['change'].splitlines()[-1][2:]}`: {r['reason']}"
               for r in sorted(s["equivalents"], key=lambda r: (r["file"], r["line"]))]
    (work / "report.md").write_text("\n".join(md) + "\n")
    print("\n".join(lines))
    print(f"mutate: {work / 'report.md'}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
