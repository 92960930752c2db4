"""No function over 80 lines in controller/, common/ and protocol/, ufm_ctl_step under 60: each
cycle is a sequence of short stages. Lengths are lizard's (signature to closing brace).
    check_function_length.py SOURCE_DIR
"""
import pathlib
import sys

import lizard

LIMIT = 80
LIMITS = {"ufm_ctl_step": 60}
DIRS = ("controller", "common", "protocol")


def main() -> int:
    root = pathlib.Path(sys.argv[1])
    files = sorted(str(p) for d in DIRS for p in (root / d).rglob("*") if p.suffix in (".c", ".cpp", ".h", ".hpp"))
    longest, bad = [], []
    for info in lizard.analyze_files(files):
        for f in info.function_list:
            limit = LIMITS.get(f.name, LIMIT)
            rel = pathlib.Path(info.filename).relative_to(root)
            longest.append((f.length, f"{rel}:{f.start_line} {f.name}"))
            if f.length > limit:
                bad.append(f"{rel}:{f.start_line}: {f.name} is {f.length} lines (limit {limit})")
    longest.sort(reverse=True)
    print(f"{len(longest)} functions in {len(files)} files; the longest:")
    for n, where in longest[:5]:
        print(f"  {n:3d} {where}")
    for name, limit in LIMITS.items():
        got = [n for n, where in longest if where.endswith(" " + name)]
        print(f"{name}: {got[0] if got else 'not found'} lines (limit {limit})")
        if not got:
            bad.append(f"{name} not found")
    for b in bad:
        print("FAIL " + b)
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
