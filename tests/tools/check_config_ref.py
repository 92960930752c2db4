"""docs/configuration.md's table of the shared sections is what the loaders accept: the output
of build/tools/config_ref on config/ufm.ini, between the doc's two markers, line for line. A
changed range, key, type or shipped value changes the table; regenerate it with --write.
    check_config_ref.py CONFIG_REF CONFIG DOC [--write]"""
import pathlib
import subprocess
import sys

BEGIN, END = "<!-- config_ref: begin -->", "<!-- config_ref: end -->"


def main(argv) -> int:
    write = "--write" in argv
    tool, config, doc = [a for a in argv if a != "--write"]
    root = pathlib.Path(doc).resolve().parents[1]
    r = subprocess.run([tool, str(pathlib.Path(config).resolve().relative_to(root))], cwd=root,
                       capture_output=True, text=True)
    if r.returncode != 0:
        print(f"FAIL: config_ref: {r.stderr.strip()}")
        return 1
    text = pathlib.Path(doc).read_text()
    if BEGIN not in text or END not in text:
        print(f"FAIL: {doc} has no {BEGIN} ... {END} block")
        return 1
    head, rest = text.split(BEGIN, 1)
    block, tail = rest.split(END, 1)
    want = "\n" + r.stdout
    if write:
        pathlib.Path(doc).write_text(head + BEGIN + want + END + tail)
        print(f"wrote {doc}")
        return 0
    if block != want:
        old, new = block.strip().splitlines(), want.strip().splitlines()
        diff = [f"  doc: {a}\n  now: {b}" for a, b in zip(old, new) if a != b]
        print(f"FAIL: {doc}'s table differs from config_ref's ({len(old)} vs {len(new)} lines):")
        print("\n".join(diff[:10]) or "  (lines added or removed)")
        print(f"  regenerate: {' '.join([sys.executable] + sys.argv[:1] + [tool, config, doc, '--write'])}")
        return 1
    print(f"ok: {doc}: {len(want.strip().splitlines()) - 2} keys as the loaders take them")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
