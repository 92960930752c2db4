"""Branch coverage of the sources tools/mutate.py mutates, from the deterministic tests.

    tools/coverage [--build-dir build-cov] [--html]

Builds the tree with gcov's counters (-DUFM_COVERAGE=ON, Debug, -O0) into build-cov/, runs every
test but those against the host's clock (label realtime) and the vcan VM's (label vcan), and
reads the counters with gcovr. stdout: one JSON line per folder, {"bench": "coverage", "dir",
"branches", "covered", "percent"} over the folder's files of tools/mutate.py's plan (the
per-file figures on stderr); --html writes build-cov/coverage/index.html with every line and
branch. Not part of ./tools/test: the instrumented build is a build of its own.
"""
import argparse
import json
import os
import pathlib
import subprocess
import sys

ROOT = pathlib.Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tools"))
from mutate import PLAN  # noqa: E402


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter, epilog=__doc__)
    ap.add_argument("--build-dir", default=str(ROOT / "build-cov"))
    ap.add_argument("--html", action="store_true")
    ap.add_argument("--no-run", action="store_true", help="read the counters of the last run only")
    a = ap.parse_args(argv)
    b = pathlib.Path(a.build_dir).resolve()
    jobs = str(os.cpu_count() or 1)
    if not a.no_run:
        for cmd in (["cmake", "-S", str(ROOT), "-B", str(b), "-G", "Ninja", "-DCMAKE_BUILD_TYPE=Debug",
                     "-DUFM_COVERAGE=ON"], ["cmake", "--build", str(b), "-j", jobs]):
            r = subprocess.run(cmd, stdout=subprocess.DEVNULL)
            if r.returncode != 0:
                print(f"coverage: {' '.join(cmd[:2])} failed", file=sys.stderr)
                return 2
        for f in b.rglob("*.gcda"):  # the counters of this run only
            f.unlink()
        t = subprocess.run(["ctest", "--test-dir", str(b), "-LE", "realtime|vcan", "-j", jobs,
                            "--resource-spec-file", str(b / "cpus.json")], capture_output=True, text=True)
        print("\n".join(ln for ln in t.stdout.splitlines() if "tests passed" in ln or "Total Test time" in ln),
              file=sys.stderr)
        if t.returncode != 0:
            print(f"coverage: some tests failed; the figures count what ran\n{t.stdout[-2000:]}", file=sys.stderr)
    gcovr = [str(ROOT / ".venv" / "bin" / "gcovr"), "--root", str(ROOT), "--object-directory", str(b),
             "--exclude-unreachable-branches"]
    files = {d: sorted(str(p.relative_to(ROOT)) for pat in plan["files"] for p in (ROOT / d).glob(pat))
             for d, plan in PLAN.items()}
    filters = [x for fs in files.values() for f in fs for x in ("--filter", str(ROOT / f))]
    r = subprocess.run(gcovr + filters + ["--json-summary", "-"], capture_output=True, text=True)
    if r.returncode != 0:
        print(f"coverage: gcovr: {r.stderr.strip()[-400:]}", file=sys.stderr)
        return 2
    per = {f["filename"]: f for f in json.loads(r.stdout)["files"]}
    if a.html:
        (b / "coverage").mkdir(exist_ok=True)
        subprocess.run(gcovr + filters + ["--html-details", str(b / "coverage" / "index.html")], check=False)
    for d, fs in files.items():
        tot = cov = 0
        for f in fs:
            x = per.get(f, {"branch_total": 0, "branch_covered": 0})
            tot, cov = tot + x["branch_total"], cov + x["branch_covered"]
            pct = 100.0 * x["branch_covered"] / x["branch_total"] if x["branch_total"] else 100.0
            print(f"coverage: {f}: {x['branch_covered']}/{x['branch_total']} branches ({pct:.1f} %)", file=sys.stderr)
        print(json.dumps({"bench": "coverage", "dir": d, "branches": tot, "covered": cov,
                          "percent": round(100.0 * cov / tot, 2) if tot else None}))
    return 0


if __name__ == "__main__":
    sys.exit(main())
