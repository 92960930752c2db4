"""Fingerprints of runs, to prove a behaviour-preserving change: the SHA-256 of every telemetry
payload in order, per channel and publishing node, with the publisher's wall-clock stamp
(header.t_mono_ns) zeroed - what a lockstep run cannot repeat is that stamp and how two nodes'
messages interleave on one channel, and how many frames a node had received when it published
its counters mid-run (UFM_BUS_STATS: only each node's last, final counters are hashed) - and of
any other file (closedloop's CSV) as it is.

    python tools/fingerprint.py RUN_DIR|LOG|FILE... [--json OUT]

A run directory stands for its telemetry.lcmlog. The output is one line per input and channel,
"<sha256> <messages> <input> <channel>", sorted, so that two listings compare with diff.
"""
import argparse
import hashlib
import json
import pathlib
import sys


def _log_digests(path: pathlib.Path) -> dict:
    import lcm
    from analyze import _types

    ctrl_state_t, plant_truth_t, loop_timing_t, event_t, bus_stats_t = _types()
    decoders = {"UFM_CTRL_STATE": ctrl_state_t, "UFM_PLANT_TRUTH": plant_truth_t,
                "UFM_TIMING_CTRL": loop_timing_t, "UFM_TIMING_PLANT": loop_timing_t,
                "UFM_EVENTS": event_t, "UFM_BUS_STATS": bus_stats_t}
    out = {}
    for ev in lcm.EventLog(str(path), "r"):
        dec = decoders.get(ev.channel)
        data = bytes(ev.data)
        if dec is not None:
            m = dec.decode(data)
            m.header.t_mono_ns = 0
            data = m.encode()
            key = f"{ev.channel}/{m.node}" if hasattr(m, "node") else ev.channel
        else:
            key = ev.channel
        h, n = out.get(key, (hashlib.sha256(), 0))
        if ev.channel == "UFM_BUS_STATS":
            h = hashlib.sha256()
        h.update(len(data).to_bytes(4, "little") + data)
        out[key] = (h, n + 1)
    return {ch: (h.hexdigest(), n) for ch, (h, n) in out.items()}


def fingerprint(path: str) -> dict:
    """{channel[/node] or "file": (sha256, count)} of one input."""
    p = pathlib.Path(path)
    if p.is_dir():
        p = p / "telemetry.lcmlog"
    if not p.is_file():
        raise FileNotFoundError(f"fingerprint: no file {p}")
    if p.suffix == ".lcmlog":
        return _log_digests(p)
    data = p.read_bytes()
    return {"file": (hashlib.sha256(data).hexdigest(), data.count(b"\n"))}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("inputs", nargs="+")
    ap.add_argument("--json")
    a = ap.parse_args()
    rows, table = [], {}
    for x in a.inputs:
        try:
            d = fingerprint(x)
        except (OSError, ValueError) as e:
            print(e, file=sys.stderr)
            return 1
        table[x] = d
        rows += [(x, ch, h, n) for ch, (h, n) in d.items()]
    print("\n".join(f"{h} {n:7d} {x} {ch}" for x, ch, h, n in sorted(rows)))
    if a.json:
        pathlib.Path(a.json).write_text(json.dumps(table, indent=1) + "\n")
    return 0


if __name__ == "__main__":
    sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))
    sys.exit(main())
