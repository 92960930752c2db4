"""tools/ini_set.py: the values asked for change, in their section only, with their comments; every
other line is byte for byte what it was; a key not in the file, a key given twice in its section
and a malformed assignment are refused; a [truth] key the section lacks is added to it.
    check_ini_set.py CONFIG"""
import pathlib
import sys

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[2] / "tools"))
from checks import report  # noqa: E402
from ini_set import ini_set, parse  # noqa: E402


def refused(text: str, assignments: list) -> bool:
    try:
        ini_set(text, parse(assignments))
    except (KeyError, ValueError):
        return True
    return False


def main() -> int:
    text = pathlib.Path(sys.argv[1]).read_text()
    out = ini_set(text, parse(["fast.laws=none", "disturbance.impulse_t=3.0"]))
    a, b = text.splitlines(), out.splitlines()
    changed = [(x, y) for x, y in zip(a, b) if x != y]
    print("\n".join(f"  {x!r}\n  -> {y!r}" for x, y in changed))
    col = [x.index(";") == y.index(";") for x, y in changed]
    twice = "[s]\nk = 1 ; one\n[t]\nk = 2\n[s]\nk = 3\n"
    checks = [
        ("as many lines", len(a) == len(b)),
        ("exactly the two lines changed", len(changed) == 2),
        ("[fast] laws = none, its comment kept at its column",
         any(y.startswith("laws = none ") and ";" in y for _, y in changed) and all(col)),
        ("[disturbance] impulse_t = 3.0", any(y.startswith("impulse_t = 3.0 ") for _, y in changed)),
        ("the same key in another section untouched",
         ini_set("[a]\nk = 1\n[b]\nk = 2\n", parse(["b.k=5"])) == "[a]\nk = 1\n[b]\nk = 5\n"),
        ("a key not in the file refused", refused(text, ["fast.no_such_key=1"])),
        ("a section not in the file refused", refused(text, ["nosection.laws=1"])),
        ("a key twice in its section refused", refused(twice, ["s.k=9"])),
        ("a malformed assignment refused", refused(text, ["fast.laws"])),
        ("a [truth] key it lacks added at the section's end",
         ini_set("[a]\nk = 1\n[truth]\nx = 2 ; c\n[b]\nk = 3\n", parse(["truth.y=4", "truth.x=5"]))
         == "[a]\nk = 1\n[truth]\nx = 5 ; c\ny = 4\n[b]\nk = 3\n"),
        ("into an empty [truth] at the file's end", ini_set("[truth]", parse(["truth.m_tip=3"])) == "[truth]\nm_tip = 3\n"),
        ("a [truth] key without the section refused", refused("[a]\nk = 1\n", ["truth.m_tip=3"])),
    ]
    return report(checks)


if __name__ == "__main__":
    sys.exit(main())
