"""A copy of a configuration file with some values changed, everything else (comments, order,
the other sections) as it was: what a variant run needs (the demo's fast-off and kick runs).
Each SECTION.KEY must exist in the file exactly once; the value's inline comment is kept. The
exception is [truth], whose keys are all optional (plant_sim/include/ufm/plant/truth.h): one it
does not have yet is added at the end of that section, which must exist.

    python tools/ini_set.py IN OUT SECTION.KEY=VALUE [SECTION.KEY=VALUE ...]
"""
import pathlib
import re
import sys


def ini_set(text: str, changes: dict) -> str:
    """text with each (section, key) of changes given its value; KeyError names a missing one."""
    lines = text.splitlines(keepends=True)
    section, done = None, set()
    for i, line in enumerate(lines):
        m = re.match(r"\s*\[([^\]]+)\]", line)
        if m:
            section = m.group(1).strip()
            continue
        m = re.match(r"([ \t]*)([A-Za-z0-9_]+)([ \t]*=[ \t]*)([^;\n]*?)([ \t]*(;.*)?)(\n?)$", line)
        if not m or (section, m.group(2)) not in changes:
            continue
        key = (section, m.group(2))
        if key in done:
            raise KeyError(f"[{section}] {m.group(2)} is given twice in the file")
        value = str(changes[key])
        pad = " " * max(1, len(m.group(4)) + len(m.group(5)) - len(m.group(5).lstrip()) - len(value)) \
            if m.group(6) else ""
        lines[i] = f"{m.group(1)}{m.group(2)}{m.group(3)}{value}{pad}{m.group(6) or ''}{m.group(7)}"
        done.add(key)
    truth_end = None  # the index after [truth]'s last key or header line
    section = None
    for i, line in enumerate(lines):
        m = re.match(r"\s*\[([^\]]+)\]", line)
        if m:
            section = m.group(1).strip()
            if section == "truth":
                truth_end = i + 1
        elif section == "truth" and re.match(r"[ \t]*[A-Za-z0-9_]+[ \t]*=", line):
            truth_end = i + 1
    added = [f"{k} = {changes[(s, k)]}\n" for s, k in changes if s == "truth" and (s, k) not in done]
    if added and truth_end is not None:
        if truth_end == len(lines) and lines and not lines[-1].endswith("\n"):
            lines[-1] += "\n"
        lines[truth_end:truth_end] = added
        done.update((s, k) for s, k in changes if s == "truth")
    missing = [f"[{s}] {k}" for s, k in changes if (s, k) not in done]
    if missing:
        raise KeyError("not in the file: " + ", ".join(missing))
    return "".join(lines)


def parse(assignments: list) -> dict:
    out = {}
    for a in assignments:
        m = re.fullmatch(r"([A-Za-z0-9_]+)\.([A-Za-z0-9_]+)=(.*)", a)
        if not m:
            raise ValueError(f"'{a}' is not SECTION.KEY=VALUE")
        out[(m.group(1), m.group(2))] = m.group(3)
    return out


def main() -> int:
    if len(sys.argv) < 4:
        print(__doc__, file=sys.stderr)
        return 2
    src, dst = pathlib.Path(sys.argv[1]), pathlib.Path(sys.argv[2])
    try:
        text = ini_set(src.read_text(), parse(sys.argv[3:]))
    except (OSError, KeyError, ValueError) as e:
        print(f"ini_set: {src}: {e.args[0] if e.args else e}", file=sys.stderr)
        return 2
    dst.write_text(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
