"""tools/mutate.py's classification of mutants by object code, on a small C file whose answers are
known: a mutant that changes nothing the compiler keeps (a comment, a redundant parenthesis) is
equivalent to the original, one that changes the program is not, one that does not compile is
invalid, and so is one that CI's build refuses for a warning under -Werror (what the build's flags
become for the classification); a one-line change is located and shown as it is; a mutant listed as judged equivalent is
found by its file and lines; and every entry of tools/mutate_equivalent.tsv still names a line of
its file (an entry whose line changed would otherwise sit there unused).
    check_mutate.py"""
import pathlib
import sys
import tempfile

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[2] / "tools"))
from checks import report  # noqa: E402
import json  # noqa: E402

from mutate import JUDGED, ROOT, change, compile_command, judged, judged_reason, object_hash  # noqa: E402

SRC = """#include <math.h>
double f(double x, double k)
{
    return k * fabs(x) + 1.0; /* the original */
}
"""


def main() -> int:
    cc = ["cc", "-std=c11"]
    with tempfile.TemporaryDirectory() as td:
        d = pathlib.Path(td)
        h0 = object_hash(cc, d, SRC)
        cases = {
            "a comment changed": (SRC.replace("the original", "a comment"), "equivalent"),
            "parentheses the compiler drops": (SRC.replace("k * fabs(x) + 1.0", "(k * fabs(x)) + 1.0"), "equivalent"),
            "* to /": (SRC.replace("k * fabs", "k / fabs"), "different"),
            "+ 1.0 to - 1.0": (SRC.replace("+ 1.0", "- 1.0"), "different"),
            "a missing operand": (SRC.replace("+ 1.0;", "+ ;"), "invalid"),
        }
        checks = [("the original compiles", h0 is not None)]
        for what, (text, want) in cases.items():
            h = object_hash(cc, d, text)
            got = "invalid" if h is None else "equivalent" if h == h0 else "different"
            checks.append((f"{what}: {got} (want {want})", got == want))
    with tempfile.TemporaryDirectory() as td:
        d = pathlib.Path(td)
        (d / "a.c").write_text(SRC)
        (d / "compile_commands.json").write_text(json.dumps([{
            "directory": td, "file": str(d / "a.c"),
            "command": f"cc -DX=1 -Wall -Wextra -O2 -g -MD -MT a.o -MF a.o.d -o a.o -c {d / 'a.c'}"}]))
        cc = compile_command(d, d / "a.c")
        checks.append((f"the build's flags for TCE: {' '.join(cc)}", cc == ["cc", "-DX=1", "-Wall", "-Wextra", "-Werror"]))
        unused = SRC.replace("{\n", "{\n    int unused;\n", 1)
        checks.append(("with them, a mutant that only adds a warning is invalid (CI's -Werror refuses it)",
                       object_hash(cc, d, SRC) is not None and object_hash(cc, d, unused) is None))
    line, diff = change(SRC, SRC.replace("k * fabs", "k / fabs"))
    checks.append((f"the change is located at line {line} and shown", line == 4 and diff.startswith("- return k * fabs")
                   and "+ return k / fabs" in diff))
    ins = SRC.replace("    return k", "    k = k;\n    return k")
    checks.append((f"a line put in shows as the line before it gaining it: {change(SRC, ins)}",
                   change(SRC, ins) == (3, "- {\n+ { k = k;")))
    dele = SRC.replace("    return k * fabs(x) + 1.0; /* the original */\n", "")
    checks.append((f"a line taken out shows as that line becoming nothing: {change(SRC, dele)}",
                   change(SRC, dele) == (4, "- return k * fabs(x) + 1.0; /* the original */\n+ ")))
    with tempfile.TemporaryDirectory() as td:
        t = pathlib.Path(td) / "eq.tsv"
        t.write_text("# comment\nsrc/a.c\tx = y;\tx = (y);\tthe same\n")
        tab = judged(t)
        rec = {"file": "src/a.c", "change": "- x = y;\n+ x = (y);"}
        checks.append(("a judged entry is found by file and lines", judged_reason(tab, rec) == "the same"))
        checks.append(("and not in another file", judged_reason(tab, rec | {"file": "src/b.c"}) is None))
        t.write_text("src/a.c\tx = y;\tx = (y);\n")
        try:
            judged(t)
            checks.append(("a row without its reason is refused", False))
        except SystemExit:
            checks.append(("a row without its reason is refused", True))
    rows = judged()
    for (f, orig, mut), reason in rows.items():
        lines = {ln.strip() for ln in (ROOT / f).read_text().splitlines()} if (ROOT / f).exists() else set()
        checks.append((f"{JUDGED.name}: {f}: '{orig}' is a line of the file, its mutant differs",
                       orig in lines and mut != orig))
    checks.append((f"{JUDGED.name} has {len(rows)} entries", len(rows) > 0))
    return report(checks)


if __name__ == "__main__":
    sys.exit(main())
