"""For random in-range values of every message in protocol/ufm.dbc, the C codec's frames equal
cantools' encoding of the DBC byte for byte, with the CRC-8 computed here independently."""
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
    print(f"{passed} passed, {failed} failed")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
