"""Bus-load budget of the UFM-HIL CAN protocol, computed from protocol/ufm.dbc.

Classic CAN, 11-bit identifiers: a frame with n data bytes has 47 + 8 n bits before stuffing and,
in the worst case, one stuff bit per 4 bits of the 34 + 8 n bits that are subject to stuffing
(Davis et al., "Controller Area Network (CAN) schedulability analysis", 2007). The cycle times
are the DBC's GenMsgCycleTime attributes, scaled for a control rate other than 1 kHz.

    python tools/busload.py [--dbc protocol/ufm.dbc] [--bitrate 1000000] [--rate-hz 1000] [--max 0.5]

Prints a table and one JSON line; exits 1 if the worst-case load exceeds --max.
"""
import argparse
import json
import pathlib
import sys

import cantools


def frame_bits(n_bytes: int, worst_case: bool = True) -> int:
    base = 47 + 8 * n_bytes
    return base + ((34 + 8 * n_bytes - 1) // 4 if worst_case else 0)


def main() -> int:
    root = pathlib.Path(__file__).resolve().parent.parent
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--dbc", default=str(root / "protocol" / "ufm.dbc"))
    ap.add_argument("--bitrate", type=float, default=1e6, help="bus bit rate [bit/s]")
    ap.add_argument("--rate-hz", type=float, default=1000.0,
                    help="control rate; 1 ms messages follow it [Hz]")
    ap.add_argument("--max", type=float, default=0.5, help="budget, fraction of the bit rate")
    a = ap.parse_args()
    db = cantools.database.load_file(a.dbc)
    total = nominal = 0.0
    print(f"{'message':<14}{'id':>6}{'period ms':>11}{'bits':>6}{'load %':>8}")
    for m in sorted(db.messages, key=lambda m: m.frame_id):
        if not m.cycle_time:
            print(f"{m.name}: no GenMsgCycleTime in the DBC", file=sys.stderr)
            return 2
        period = m.cycle_time * 1e-3
        if m.cycle_time == 1:  # the per-cycle messages follow the control rate
            period = 1.0 / a.rate_hz
        bits = frame_bits(m.length)
        load = bits / period / a.bitrate
        total += load
        nominal += frame_bits(m.length, worst_case=False) / period / a.bitrate
        print(f"{m.name:<14}{m.frame_id:>#6x}{period * 1e3:>11.3g}{bits:>6}{100 * load:>8.2f}")
    print(f"{'total':<37}{100 * total:>8.2f}  (without stuffing {100 * nominal:.2f} %)")
    print(json.dumps({"bench": "can_bus_load", "bitrate": a.bitrate, "rate_hz": a.rate_hz,
                      "load_worst": round(total, 4), "load_nominal": round(nominal, 4)}))
    if total > a.max:
        print(f"worst-case bus load {100 * total:.1f} % exceeds the budget {100 * a.max:.0f} %")
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
