"""The wire: bus (tools/can_wire_bus, ufm/can_wire.h) against an independent reckoning of wire time.

    check_wire.py BUILD OUT

1. A lockstep run over wire:1000000 (tools/run): every frame on the bus trace takes exactly its
   bits at 1 us each - the bits counted here from the frame's bytes by a second implementation
   (the bit string, CRC-15 by long division, stuff bits by a scan) - starts when it was asked for
   or when the bus came free, whichever is later, and won arbitration against every frame that
   was ready; the first cycle's frames by hand; the run's bus log replays bit for bit.
2. A flood of identifier 0 from one node while another asks for TorqueCmd every millisecond: no
   TorqueCmd starts while a flood frame is ready (arbitration says it must not); the wait it had
   is printed, not asserted (it depends on how fast this host floods).
3. Errors injected into every TorqueCmd: its node is bus-off after exactly 32 (transmit error
   counter 8 per error, bus-off above 255); another node's frames go on.
Relations of the trace, not times: they hold however the host schedules the processes.
"""
import csv
import json
import os
import pathlib
import random
import socket
import struct
import subprocess
import sys
import time

ROOT = pathlib.Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "tools"))
from checks import report  # noqa: E402

CRC15_POLY = 0x4599


def frame_bits(ident: int, data: bytes) -> int:
    """Bits of a classic base data frame with stuffing and intermission: counted from scratch."""
    head = format(0, "b") + format(ident, "011b") + "0" + "0" + "0" + format(len(data), "04b")
    body = head + "".join(format(b, "08b") for b in data)
    crc = 0
    for bit in body:  # CRC-15 by the register of ISO 11898-1
        nxt = int(bit) ^ (crc >> 14)
        crc = (crc << 1) & 0x7FFF
        if nxt:
            crc ^= CRC15_POLY
    stuffed = body + format(crc, "015b")
    stuff, run, last = 0, 0, None
    for bit in stuffed:  # a stuff bit after five equal bits; it counts in the next run
        if bit == last:
            run += 1
        else:
            run, last = 1, bit
        if run == 5:
            stuff += 1
            last = "1" if bit == "0" else "0"
            run = 1
    return len(stuffed) + stuff + 1 + 2 + 7 + 3  # CRC delimiter, ACK slot and delimiter, EOF, IFS


def read_trace(path):
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def read_bus_log(path):
    """{(id, end in us): data} of a candump log."""
    out = {}
    for line in pathlib.Path(path).read_text().splitlines():
        stamp, _, rest = line.split()
        ident, data = rest.split("#")
        sec, usec = stamp[1:-1].split(".")
        out[(int(ident, 16), int(sec) * 1_000_000 + int(usec))] = bytes.fromhex(data)
    return out


def arbitration_violations(frames) -> list:
    """Frames that started while another node's first frame in its queue had a lower id and was ready."""
    by_start = sorted(frames, key=lambda r: int(r["start_ns"]))
    started = set()
    queues = {}
    for r in sorted(frames, key=lambda r: (int(r["queued_ns"]), int(r["start_ns"]))):
        queues.setdefault(r["node"], []).append(r)
    bad = []
    for r in by_start:
        t = int(r["start_ns"])
        for node, q in queues.items():
            if node == r["node"]:
                continue
            head = next((x for x in q if id(x) not in started), None)
            if head is not None and int(head["queued_ns"]) <= t and int(head["id"]) < int(r["id"]):
                bad.append((r, head))
        started.add(id(r))
    return bad


def lockstep_checks(build, out: pathlib.Path) -> list:
    d = out / "lockstep"
    r = subprocess.run([sys.executable, str(ROOT / "tools" / "run_stack.py"), "--lockstep", "--no-rt", "--quiet",
                        "--no-metrics", "--build-dir", str(build), "--can", "wire:1000000", "--duration", "1",
                        "--out", str(d), "--timeout", "300"], capture_output=True, text=True)
    checks = [("lockstep over wire:1000000: runs", r.returncode == 0)]
    if r.returncode != 0:
        print(r.stdout[-2000:], r.stderr[-2000:])
        return checks
    print((d / "wire.log").read_text().strip())
    frames = [x for x in read_trace(d / "wire.csv") if x["what"] == "frame"]
    log = read_bus_log(d / "bus.log")
    own = [x for x in frames if (int(x["id"]), int(x["end_ns"]) // 1000) in log]
    bits_ok = [x for x in own if int(x["end_ns"]) - int(x["start_ns"]) ==
               1000 * frame_bits(int(x["id"]), log[(int(x["id"]), int(x["end_ns"]) // 1000)])]
    checks.append((f"every frame on the log is on the trace ({len(own)} of {len(log)})", len(own) == len(log) == len(frames)))
    checks.append((f"each took its own bits, counted here, at 1 us a bit ({len(bits_ok)} of {len(own)})",
                   len(own) > 3000 and len(bits_ok) == len(own)))
    prev_end, queued_ok = None, 0
    for x in sorted(frames, key=lambda x: int(x["start_ns"])):
        s, q = int(x["start_ns"]), int(x["queued_ns"])
        queued_ok += s == (q if prev_end is None else max(q, prev_end))
        prev_end = int(x["end_ns"])
    checks.append((f"each started when asked for or when the bus came free ({queued_ok} of {len(frames)})",
                   queued_ok == len(frames)))
    bad = arbitration_violations(frames)
    checks.append((f"no frame won arbitration against a lower identifier that was ready ({len(bad)} did)", not bad))
    waited = [x for x in frames if int(x["start_ns"]) > int(x["queued_ns"])]
    print(f"wire: {len(waited)} of {len(frames)} frames waited for the bus, the longest "
          f"{max((int(x['start_ns']) - int(x['queued_ns']) for x in frames), default=0) / 1000:.0f} us")
    # the first cycle, by hand: each frame's bits, and its end on the log = its start + its bits
    first = sorted(frames, key=lambda x: int(x["start_ns"]))[:7]
    print("wire: the first cycle's frames (bits counted here; the log's end against start + bits):")
    hand_ok = 0
    for x in first:
        data = log[(int(x["id"]), int(x["end_ns"]) // 1000)]
        b = frame_bits(int(x["id"]), data)
        end_log = int(x["end_ns"]) // 1000
        want = (int(x["start_ns"]) + 1000 * b) // 1000
        hand_ok += end_log == want
        print(f"  {int(x['id']):03X}#{data.hex().upper()}: {b} bits, queued +{(int(x['queued_ns']) - int(first[0]['queued_ns'])) / 1000:.3f} us,"
              f" start +{(int(x['start_ns']) - int(first[0]['start_ns'])) / 1000:.3f} us, end on the log {end_log} us, by hand {want} us")
    checks.append((f"the first cycle's {len(first)} frames end on the log where start + bits says, to 1 us", hand_ok == len(first)))
    rep = subprocess.run([sys.executable, str(ROOT / "tools" / "replay.py"), str(d), "--build-dir", str(build)],
                         capture_output=True, text=True)
    res = json.loads(rep.stdout.strip().splitlines()[-1]) if rep.stdout.strip() else {}
    checks.append((f"its bus log replays bit for bit ({res.get('identical')} of {res.get('commands')})",
                   rep.returncode == 0 and res.get("identical") == res.get("commands", -1) > 900))
    return checks


class Node:
    """A node of a wire: bus, from the datagram layout of protocol/src/can_socket.c (version 2)."""

    def __init__(self, port, node_id):
        self.s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.s.setsockopt(socket.IPPROTO_IP, socket.IP_MULTICAST_IF, socket.inet_aton("127.0.0.1"))
        self.s.setsockopt(socket.IPPROTO_IP, socket.IP_MULTICAST_TTL, 0)
        self.to, self.node, self.seq = ("239.255.76.82", port), node_id, 0

    def ask(self, ident, data=bytes(8)):
        d = struct.pack("<IBBBxIII8sq", 0x4E414355, 2, len(data), 1, self.node, self.seq, ident, data.ljust(8, b"\0"), 0)
        self.seq += 1
        try:
            self.s.sendto(d, self.to)
        except BlockingIOError:
            pass


def bus(build, spec, trace, *extra):
    return subprocess.Popen([str(pathlib.Path(build) / "tools" / "can_wire_bus"), "--can", spec, "--trace", str(trace), *extra],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def flood_checks(build, out: pathlib.Path) -> list:
    port = 30000 + os.getpid() % 20000
    trace = out / "flood.csv"
    b = bus(build, f"wire:1000000:239.255.76.82:{port}", trace)
    time.sleep(0.3)
    flood, ctl = Node(port, 0x1111), Node(port, 0x2222)
    t0, next_cmd, asked = time.monotonic(), time.monotonic(), 0
    while time.monotonic() - t0 < 1.0:
        for _ in range(20):
            flood.ask(0x000)
        if time.monotonic() >= next_cmd:
            ctl.ask(0x080, bytes(range(8)))
            asked += 1
            next_cmd += 0.001
    time.sleep(0.3)
    b.terminate()
    _, err = b.communicate(timeout=10)
    print(err.strip())
    frames = [x for x in read_trace(trace) if x["what"] == "frame"]
    cmds = [x for x in frames if x["id"] == "128"]
    floods = [x for x in frames if x["id"] == "0"]
    bad = arbitration_violations(frames)
    waits = sorted(int(x["start_ns"]) - int(x["queued_ns"]) for x in cmds)
    print(f"flood: {len(floods)} flood frames, {len(cmds)} of {asked} TorqueCmd carried; TorqueCmd waited "
          f"median {waits[len(waits) // 2] / 1000 if waits else 0:.0f} us, longest {waits[-1] / 1000 if waits else 0:.0f} us "
          "(measured: how fast this host floods)")
    return [(f"flood: the bus carried the flood ({len(floods)} frames)", len(floods) > 1000),
            (f"flood: no TorqueCmd started while a flood frame was ready ({len(bad)} did)", not bad)]


def bus_off_checks(build, out: pathlib.Path) -> list:
    port = 30000 + (os.getpid() + 7) % 20000
    trace = out / "errors.csv"
    b = bus(build, f"wire:1000000:239.255.76.82:{port}", trace, "--error-rate", "1", "--error-id", "0x080", "--seed",
            str(random.randrange(1 << 30)))
    time.sleep(0.3)
    ctl, plant = Node(port, 0x3333), Node(port, 0x4444)
    for _ in range(50):
        ctl.ask(0x080)
        plant.ask(0x110)
        time.sleep(0.002)
    time.sleep(0.3)
    b.terminate()
    _, err = b.communicate(timeout=10)
    print(err.strip())
    rows = read_trace(trace)
    errors = [x for x in rows if x["what"] == "error" and x["id"] == "128"]
    carried_cmd = [x for x in rows if x["what"] == "frame" and x["id"] == "128"]
    carried_other = [x for x in rows if x["what"] == "frame" and x["id"] == "272"]
    return [(f"errors: TorqueCmd's node bus-off after exactly 32 errors ({len(errors)})", len(errors) == 32),
            (f"errors: no TorqueCmd carried ({len(carried_cmd)})", not carried_cmd),
            ("errors: the summary says bus-off, and its later requests refused", "bus-off" in err and "refused" in err),
            (f"errors: the other node's 50 frames all carried ({len(carried_other)})", len(carried_other) == 50)]


def main() -> int:
    build, out = sys.argv[1], pathlib.Path(sys.argv[2])
    out.mkdir(parents=True, exist_ok=True)
    return report(lockstep_checks(build, out) + flood_checks(build, out) + bus_off_checks(build, out))


if __name__ == "__main__":
    sys.exit(main())
