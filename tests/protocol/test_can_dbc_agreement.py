"""For random in-range values of every message in protocol/ufm.dbc, the C codec's frames equal
cantools' encoding of the DBC byte for byte, with the CRC-8 computed here independently. The
other way: frames cantools encodes - random values and each signal at its minimum and maximum -
are decoded by the C codec to cantools' own decoding of them; a value beyond its range is
encoded clamped to the range's edge (status CLAMPED) as cantools encodes the edge; a raw value
outside its signal's range that still fits its bits, a bad CRC, a short frame and an unknown id
are refused with their statuses."""
import random
import subprocess
import sys

import cantools


def crc8_sae_j1850(data: bytes) -> int:
    crc = 0xFF
    for b in data:
        crc ^= b
        for _ in range(8):
            crc = ((crc << 1) ^ 0x1D) & 0xFF if crc & 0x80 else (crc << 1) & 0xFF
    return crc ^ 0xFF


# (message, ordered signal names the C helper reads after the counter)
ARGS = {
    "TorqueCmd": ["tau1", "tau2", "mode"],
    "JointAngles": ["theta1", "theta2", "applied"],
    "Strain": ["strain1", "strain2", "status"],
    "CarrierPose": ["x0", "y0", "alpha", "status"],
    "CarrierRate": ["vx", "vy", "valpha", "status"],
    "CtrlStatus": ["state", "law", "fault", "misses", "cycle"],
    "PlantStatus": ["state", "mode", "fault", "sim_time"],
}


def main() -> int:
    assert crc8_sae_j1850(b"123456789") == 0x4B  # the standard check value of CRC-8/SAE-J1850
    dbc, helper = sys.argv[1], sys.argv[2]
    db = cantools.database.load_file(dbc)
    assert set(ARGS) == {m.name for m in db.messages}, "test does not cover every DBC message"
    rng = random.Random(20261212)
    cases = []
    for _ in range(300):
        for name, sigs in ARGS.items():
            msg = db.get_message_by_name(name)
            vals = {}
            for s in msg.signals:
                if s.name == "crc":
                    continue
                integer = s.scale == 1 and s.offset == 0
                lo, hi = s.minimum, s.maximum
                vals[s.name] = rng.randint(int(lo), int(hi)) if integer else rng.uniform(lo, hi)
            cases.append((name, vals))
    lines = []
    for name, vals in cases:
        args = " ".join(repr(vals[s]) if isinstance(vals[s], float) else str(vals[s]) for s in ARGS[name])
        lines.append(f"{name} {vals['counter']} {args}")
    out = subprocess.run([helper], input="\n".join(lines) + "\n", capture_output=True, text=True,
                         check=True).stdout.split("\n")
    passed = failed = 0
    for (name, vals), line in zip(cases, out):
        msg = db.get_message_by_name(name)
        ident, status, data = line.split()
        want_vals = dict(vals)
        if "crc" in [s.name for s in msg.signals]:
            want_vals["crc"] = 0
        want = bytearray(msg.encode(want_vals, scaling=True, strict=True))
        if "crc" in want_vals:
            want[7] = crc8_sae_j1850(bytes(want[:7]))
        ok = int(ident, 16) == msg.frame_id and int(status) == 0 and bytes.fromhex(data) == bytes(want)
        if ok:
            passed += 1
        else:
            failed += 1
            if failed <= 10:
                print(f"FAIL {name} {vals}: C {ident} {status} {data} != cantools {want.hex().upper()}")
    if len(out) - 1 != len(cases):
        print(f"FAIL helper printed {len(out) - 1} frames for {len(cases)} cases")
        failed += 1
    p2, f2 = decode_checks(db, helper, rng)
    passed, failed = passed + p2, failed + f2
    print(f"{passed} passed, {failed} failed")
    return 1 if failed else 0


OK, CLAMPED, E_ID, E_DLC, E_CRC, E_RANGE = 0, 1, 3, 4, 5, 6


def frame(msg, vals, strict=True) -> bytes:
    """cantools' frame of vals (scaled), with our CRC-8 where the message has one."""
    v = dict(vals)
    has_crc = "crc" in [s.name for s in msg.signals]
    if has_crc:
        v["crc"] = 0
    b = bytearray(msg.encode(v, scaling=True, strict=strict))
    if has_crc:
        b[7] = crc8_sae_j1850(bytes(b[:7]))
    return bytes(b)


def in_range(msg, rng) -> dict:
    vals = {}
    for s in msg.signals:
        if s.name != "crc":
            integer = s.scale == 1 and s.offset == 0
            vals[s.name] = rng.randint(int(s.minimum), int(s.maximum)) if integer else rng.uniform(s.minimum, s.maximum)
    return vals


def decode_checks(db, helper, rng):
    """The C decoder against cantools' frames; clamping and refusals (see the module's text)."""
    dec, enc = [], []  # (what, message, frame, expected status) and (what, message, values, expected frame)
    for msg in db.messages:
        sigs = [x for x in msg.signals if x.name != "crc"]
        for _ in range(100):
            dec.append(("random", msg, frame(msg, in_range(msg, rng)), OK))
        for x in sigs:
            for edge in (x.minimum, x.maximum):
                v = in_range(msg, rng) | {x.name: edge}
                dec.append((f"{x.name} = {edge:g}", msg, frame(msg, v), OK))
                if x.scale != 1 and x.name in ARGS[msg.name]:  # a physical value: clamped when beyond
                    beyond = edge + (10 if edge == x.maximum else -10) * (x.maximum - x.minimum)
                    enc.append((f"{x.name} = {beyond:g} clamped", msg, v | {x.name: beyond}, frame(msg, v)))
            raw_hi = (2 ** (x.length - 1) - 1) if x.is_signed else 2 ** x.length - 1
            if x.maximum < raw_hi * x.scale + x.offset - x.scale and x.name not in ("counter", "crc"):
                v = in_range(msg, rng) | {x.name: x.maximum + x.scale * round(0.5 * (raw_hi * x.scale - x.maximum) / x.scale)}
                dec.append((f"{x.name} raw beyond its range", msg, frame(msg, v, strict=False), E_RANGE))
        good = frame(msg, in_range(msg, rng))
        if "crc" in [x.name for x in msg.signals]:
            dec.append(("bad CRC", msg, good[:7] + bytes([good[7] ^ 0x5A]), E_CRC))
        dec.append(("a byte short", msg, good[:-1], E_DLC))
    lines = [f"decode {m.frame_id:03X} {f.hex().upper()}" for _, m, f, _ in dec]
    lines.append(f"decode 7FF {dec[0][2].hex().upper()}")
    for _, m, v, _ in enc:
        lines.append(f"{m.name} {v['counter']} " + " ".join(repr(v[a]) if isinstance(v[a], float) else str(v[a])
                                                          for a in ARGS[m.name]))
    out = subprocess.run([helper], input="\n".join(lines) + "\n", capture_output=True, text=True,
                         check=True).stdout.splitlines()
    passed = failed = 0

    def verdict(ok, what):
        nonlocal passed, failed
        passed, failed = passed + ok, failed + (not ok)
        if not ok and failed <= 10:
            print(f"FAIL {what}")

    for (what, msg, f, want_st), line in zip(dec, out):
        got = line.split()
        if want_st != OK:
            verdict(int(got[0]) == want_st, f"{msg.name} {what}: status {got[0]}, want {want_st}")
            continue
        d = msg.decode(f, scaling=True, decode_choices=False)
        want = [d["counter"]] + [d[a] for a in ARGS[msg.name]]
        vals = [float(x) for x in got[1:]]
        tol = [0.0] + [1e-9 * msg.get_signal_by_name(a).scale for a in ARGS[msg.name]]
        ok = int(got[0]) == OK and len(vals) == len(want) and all(abs(a - b) <= t for a, b, t in zip(vals, want, tol))
        verdict(ok, f"{msg.name} {what}: C {got} cantools {want}")
    verdict(out[len(dec)].split()[0] == str(E_ID), f"unknown id 7FF: status {out[len(dec)]}")
    for (what, msg, v, want_f), line in zip(enc, out[len(dec) + 1:]):
        ident, st, data = line.split()
        verdict(int(st) == CLAMPED and bytes.fromhex(data) == want_f,
                f"{msg.name} {what}: status {st} {data} != cantools' edge {want_f.hex().upper()}")
    if len(out) != len(dec) + 1 + len(enc):
        verdict(False, f"helper printed {len(out)} lines for {len(dec) + 1 + len(enc)}")
    print(f"decoder: {passed} checks passed ({len(dec)} frames decoded, {len(enc)} clamped encodings), {failed} failed")
    return passed, failed


if __name__ == "__main__":
    sys.exit(main())
