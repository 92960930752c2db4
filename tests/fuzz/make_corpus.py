"""Writes the seed corpus of the fuzz targets (tests/fuzz/corpus/<target>/), from protocol/ufm.dbc
and config/ufm.ini. Run by hand when the protocol or the format changes; the files are kept in
the repository and replayed by CTest (fuzz_*_corpus tests, UFM_FUZZ=ON).
  .venv/bin/python tests/fuzz/make_corpus.py
fuzz_can_frame input: 1 byte accept mask, then 11-byte records: id selector (2 bytes LE: bit 15
clear = protocol message (low byte % 7, DBC order), set = raw 11-bit id), dlc, 8 data bytes."""
import pathlib
import struct

import cantools

root = pathlib.Path(__file__).resolve().parents[2]
out = root / "tests" / "fuzz" / "corpus"
db = cantools.database.load_file(str(root / "protocol" / "ufm.dbc"))
ORDER = ["TorqueCmd", "JointAngles", "Strain", "CarrierPose", "CarrierRate", "CtrlStatus", "PlantStatus"]


def crc8(data: bytes) -> int:
    crc = 0xFF
    for b in data:
        crc ^= b
        for _ in range(8):
            crc = ((crc << 1) ^ 0x1D) & 0xFF if crc & 0x80 else (crc << 1) & 0xFF
    return crc ^ 0xFF


def frame(name: str, counter: int, **sig) -> bytes:
    msg = db.get_message_by_name(name)
    vals = {s.name: 0 for s in msg.signals}
    vals.update(sig)
    vals["counter"] = counter & 15
    data = bytearray(msg.encode(vals, scaling=True, strict=False))
    if "crc" in vals:
        data[7] = crc8(bytes(data[:7]))
    return bytes(data)


def rec(k: int, data: bytes, dlc: int = 8) -> bytes:
    return struct.pack("<HB", k, dlc) + data.ljust(8, b"\0")[:8]


def raw(can_id: int, data: bytes, dlc: int = 8) -> bytes:
    return struct.pack("<HB", 0x8000 | can_id, dlc) + data.ljust(8, b"\0")[:8]


ALL = 0x7F
frames = {
    "torque": frame("TorqueCmd", 1, tau1=12.5, tau2=-3.25, mode=1),
    "torque_max": frame("TorqueCmd", 2, tau1=8000, tau2=-8000, mode=2),
    "joints": frame("JointAngles", 3, theta1=0.2618, theta2=-0.2618, applied=2),
    "joints_edge": frame("JointAngles", 15, theta1=6.7, theta2=-6.7),
    "strain": frame("Strain", 0, strain1=1e-4, strain2=-8.3e-3, status=3),
    "pose": frame("CarrierPose", 4, x0=-0.1, y0=0.01, alpha=0.02, status=1),
    "pose_edge": frame("CarrierPose", 5, x0=524, y0=-524, alpha=-3.2),
    "rate": frame("CarrierRate", 6, vx=-0.1, vy=0.01, valpha=0.02),
    "ctrl": frame("CtrlStatus", 7, state=1, law=0, fault=0, misses=3, cycle=123456),
    "plant": frame("PlantStatus", 8, state=1, mode=0, fault=0, sim_time=6.283),
    "plant_max": frame("PlantStatus", 9, state=3, mode=1, fault=255, sim_time=4294967.295),
}
kind = {n: ORDER.index(db.get_message_by_name(n).name) for n in ORDER}
slot = {"torque": 0, "torque_max": 0, "joints": 1, "joints_edge": 1, "strain": 2, "pose": 3, "pose_edge": 3,
        "rate": 4, "ctrl": 5, "plant": 6, "plant_max": 6}

can = {}
for name, data in frames.items():
    can["valid_" + name] = bytes([ALL]) + rec(slot[name], data)
# A stream of one message with counters in order, a repeat and a gap.
stream = b"".join(rec(1, frame("JointAngles", c, theta1=0.01 * c, theta2=0.0)) for c in [0, 1, 2, 2, 5, 6, 15, 0])
can["stream_joints_repeat_gap"] = bytes([ALL]) + stream
can["stream_not_accepted"] = bytes([0x01]) + stream
# Late frames: a swapped pair (2 after 3), and one 3 behind after a gap (5 after 8).
late = b"".join(rec(1, frame("JointAngles", c, theta1=0.01 * c, theta2=0.0)) for c in [0, 1, 3, 2, 4, 8, 5, 9])
can["stream_joints_late"] = bytes([ALL]) + late
mixed = b"".join(rec(slot[n], d) for n, d in frames.items())
can["mixed_all"] = bytes([ALL]) + mixed
bad_crc = bytearray(frames["torque"]); bad_crc[7] ^= 0x01
can["bad_crc"] = bytes([ALL]) + rec(0, bytes(bad_crc))
can["bad_dlc_short"] = bytes([ALL]) + rec(1, frames["joints"], dlc=7)
can["bad_dlc_long"] = bytes([ALL]) + rec(1, frames["joints"], dlc=15)
can["bad_dlc_zero"] = bytes([ALL]) + rec(5, b"", dlc=0)
# Raw out of range: tau1 = -8388608 (0x800000), CRC resealed.
oor = bytearray(frames["torque"]); oor[0:3] = b"\x00\x00\x80"; oor[7] = crc8(bytes(oor[:7]))
can["range_tau"] = bytes([ALL]) + rec(0, bytes(oor))
mode3 = bytearray(frames["torque"]); mode3[6] = (mode3[6] & 0xF0) | 3; mode3[7] = crc8(bytes(mode3[:7]))
can["range_mode"] = bytes([ALL]) + rec(0, bytes(mode3))
st4 = bytearray(frames["ctrl"]); st4[0] = (st4[0] & 0xF0) | 4
can["range_ctrl_state"] = bytes([ALL]) + rec(5, bytes(st4))
can["unknown_ids"] = bytes([ALL]) + raw(0x000, b"\xff" * 8) + raw(0x7FF, b"\x00" * 8) + raw(0x111, frames["joints"])
can["raw_protocol_id"] = bytes([ALL]) + raw(0x110, frames["joints"]) + raw(0x702, frames["plant"])
can["all_ff"] = bytes([ALL]) + b"".join(rec(k, b"\xff" * 8) for k in range(7))
can["all_00"] = bytes([ALL]) + b"".join(rec(k, b"\x00" * 8) for k in range(7))
can["empty"] = b""
can["mask_only"] = bytes([ALL])
can["truncated_record"] = bytes([ALL]) + rec(1, frames["joints"])[:6]

ini = {}
good = """; a representative file
[arm]
l1 = 0.975
m1 = 10.0
[water]
rho = 1025
[anfsmc]
C1 = 25
C2 = -0.0
law = ANFSMC
[timing]
rate_hz = 1000
misses = 3
lockstep = true
[plant]
brake = off
note = a note; with a semicolon
[other]
anything = goes here
"""
ini["valid"] = good
ini["valid_comments_ws"] = good.replace("\n[", "\n  # comment\n\n[").replace(" = ", "=")
ini["valid_bool_forms"] = good.replace("lockstep = true", "lockstep = YES").replace("brake = off", "brake = 0")
ini["valid_numbers"] = good.replace("l1 = 0.975", "l1 = 9.75e-1").replace("m1 = 10.0", "m1 = 0x1p3").replace("C1 = 25", "C1 = -1e300")
ini["missing_key"] = good.replace("rho = 1025\n", "")
ini["duplicate_key"] = good.replace("rho = 1025\n", "rho = 1025\nrho = 1000\n")
ini["unknown_key"] = good.replace("rho = 1025\n", "rho = 1025\nrhoo = 1\n")
ini["range_low"] = good.replace("l1 = 0.975", "l1 = 0.05")
ini["range_int"] = good.replace("rate_hz = 1000", "rate_hz = 10001")
ini["not_integer"] = good.replace("rate_hz = 1000", "rate_hz = 1000.5")
ini["nan"] = good.replace("m1 = 10.0", "m1 = nan")
ini["inf"] = good.replace("C1 = 25", "C1 = inf")
ini["overflow"] = good.replace("C1 = 25", "C1 = 1e400")
ini["denormal"] = good.replace("C1 = 25", "C1 = 4e-320")
ini["trailing_garbage"] = good.replace("m1 = 10.0", "m1 = 10.0x")
ini["empty_value"] = good.replace("m1 = 10.0", "m1 =")
ini["bad_bool"] = good.replace("lockstep = true", "lockstep = maybe")
ini["long_string"] = good.replace("law = ANFSMC", "law = " + "S" * 127)
ini["too_long_string"] = good.replace("law = ANFSMC", "law = " + "S" * 128)
ini["long_line"] = good.replace("note = a note; with a semicolon", "note = " + "n" * 300)
ini["syntax_error"] = good.replace("[timing]", "[timing\n")
ini["no_equals"] = good.replace("rho = 1025", "rho 1025")
ini["crlf"] = good.replace("\n", "\r\n")
ini["bom"] = "\ufeff" + good
ini["nul_byte"] = good.replace("m1 = 10.0", "m1 = 10\0.0")
ini["empty"] = ""
ini["only_sections"] = "[arm]\n[water]\n[anfsmc]\n[timing]\n[plant]\n"
ini["int_big"] = good.replace("misses = 3", "misses = 2000000000")
ini["int_neg_zero"] = good.replace("misses = 3", "misses = -0")
ini["section_spaces"] = good.replace("[arm]", "[ arm ]")
ini["continuation"] = good.replace("note = a note; with a semicolon", "note = first\n  second")

for target, items in (("fuzz_can_frame", can), ("fuzz_config", ini)):
    d = out / target
    d.mkdir(parents=True, exist_ok=True)
    for name, data in items.items():
        if isinstance(data, str):
            data = b"\0" + data.encode("utf-8")  # first byte: the error buffer's size (256)
        (d / name).write_bytes(data)
    print(f"{target}: {len(items)} files in {d.relative_to(root)}")
