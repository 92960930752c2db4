"""Host half of the vcan smoke test: decodes the candump log that the VM wrote with
`python -m cantools decode --single-line <dbc>` and checks every line against frames.txt:
the frame itself, the message name and each signal's physical value (|error| <= 1e-9 of scale).

usage: check_decode.py DBC FRAMES CANDUMP_LOG
"""
import re
import subprocess
import sys


def fail(msg):
    print(f"check_decode: FAIL: {msg}", file=sys.stderr)
    sys.exit(1)


def main():
    if len(sys.argv) != 4:
        fail(__doc__)
    dbc, frames_file, log = sys.argv[1:]

    expected = []  # (frame, message or None, {signal: value})
    with open(frames_file, encoding="ascii") as f:
        for line in f:
            if line.startswith("#") or not line.strip():
                continue
            frame, what, *sigs = line.split()
            if what == "-":
                expected.append((frame, None, {}))
            else:
                expected.append((frame, what, {k: float(v) for k, v in (s.split("=") for s in sigs)}))

    with open(log, encoding="ascii") as f:
        run = subprocess.run([sys.executable, "-m", "cantools", "decode", "--single-line", dbc],
                             stdin=f, capture_output=True, text=True, check=False)
    if run.returncode != 0:
        fail(f"cantools decode exited with {run.returncode}: {run.stderr.strip()}")
    out = [l for l in run.stdout.splitlines() if l.strip()]
    print("\n".join(out))
    if len(out) != len(expected):
        fail(f"cantools decoded {len(out)} lines, {len(expected)} frames were sent")

    line_re = re.compile(r"^\(\d{10}\.\d{6}\) vcan0 ([0-9A-F]{3}#(?:[0-9A-F]{2}){0,8}) :: (.*)$")
    msg_re = re.compile(r"^(\w+)\((.*)\)$")
    sig_re = re.compile(r"^(\w+): (-?[0-9.eE+-]+)(?: \S+)?$")
    decoded = 0
    for k, (line, (frame, message, signals)) in enumerate(zip(out, expected), 1):
        m = line_re.match(line)
        if not m:
            fail(f"line {k}: not a decoded candump line: {line!r}")
        if m.group(1) != frame:
            fail(f"line {k}: frame {m.group(1)}, sent {frame}")
        rest = m.group(2)
        if message is None:
            if not rest.startswith("Unknown frame id"):
                fail(f"line {k}: {frame} is not in the DBC, yet cantools says {rest!r}")
            continue
        mm = msg_re.match(rest)
        if not mm or mm.group(1) != message:
            fail(f"line {k}: expected message {message}, cantools says {rest!r}")
        got = {}
        for part in mm.group(2).split(", "):
            sm = sig_re.match(part)
            if not sm:
                fail(f"line {k}: cannot read signal {part!r}")
            got[sm.group(1)] = float(sm.group(2))
        if set(got) != set(signals):
            fail(f"line {k}: signals {sorted(got)}, expected {sorted(signals)}")
        for name, want in signals.items():
            if abs(got[name] - want) > 1e-9 * max(1.0, abs(want)):
                fail(f"line {k}: {message}.{name} = {got[name]}, expected {want}")
        decoded += 1
    print(f"check_decode: OK: {len(out)} frames, {decoded} decoded with {dbc.rsplit('/', 1)[-1]} "
          "to the expected physical values, the others reported unknown")


if __name__ == "__main__":
    main()
