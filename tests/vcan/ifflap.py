"""Takes a network interface down for a while in the middle of a run of the stack, at a point the
run itself announces on LCM, then up again, and writes down when, for the checker.

    ifflap.py IFACE --down S --out FILE (--at-sim T | --after-start S) [--ready FILE] [--timeout S]

--at-sim T       when the plant's bus statistics (UFM_BUS_STATS, published every 1000 periods,
                 in lockstep too) report a simulated time >= T: the same point of a lockstep run
                 however fast the machine is
--after-start S  S seconds after the controller's EV_STARTED event (first sensor frames: running)
                 by its stamp, for real time
--ready FILE     created once subscribed, so that a script starts the run only then

The JSON written to --out has the interface's down and up instants on CLOCK_MONOTONIC (the
clock of the processes' real-time telemetry headers) and CLOCK_REALTIME (lcm-logger's and the
CAN receive timestamps), each as the interval in which the change was made, and what triggered it.
The interface is set up again whatever happens. Exit status 0, or 1 when the trigger never came
or the interface could not be set down or up (that needs CAP_NET_ADMIN: root in tools/vm-run).
"""
import argparse
import fcntl
import json
import os
import pathlib
import socket
import struct
import sys
import time

EV_STARTED = 1
SIOCGIFFLAGS, SIOCSIFFLAGS, IFF_UP = 0x8913, 0x8914, 0x1  # <linux/sockios.h>, <net/if.h>
IFREQ = "16sH22x"  # struct ifreq: the name, ifr_flags, padding to its 40 bytes
LCM_URL = "udpm://239.255.76.67:7667?ttl=0"  # tools/run_stack.py's default


def link_set(iface: str, up: bool) -> dict:
    """`ip link set dev IFACE up|down` as the ioctl it amounts to (both end in the kernel's
    dev_change_flags): starting ip takes up to 0.7 s under TCG, which blurs the instant."""
    t = {"mono0": time.monotonic(), "real0": time.time(), "error": ""}
    try:
        with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
            name = iface.encode()
            flags = struct.unpack_from("16sH", fcntl.ioctl(s, SIOCGIFFLAGS, struct.pack(IFREQ, name, 0)))[1]
            flags = flags | IFF_UP if up else flags & ~IFF_UP
            fcntl.ioctl(s, SIOCSIFFLAGS, struct.pack(IFREQ, name, flags))
    except OSError as e:
        t["error"] = f"setting {iface} {'up' if up else 'down'}: {e}"
    t |= {"mono1": time.monotonic(), "real1": time.time()}
    return t


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("iface")
    ap.add_argument("--down", type=float, required=True, help="seconds the interface stays down")
    ap.add_argument("--out", required=True)
    g = ap.add_mutually_exclusive_group(required=True)
    g.add_argument("--at-sim", type=float)
    g.add_argument("--after-start", type=float)
    ap.add_argument("--ready")
    ap.add_argument("--timeout", type=float, default=300.0, help="give up waiting for the trigger after this [s]")
    ap.add_argument("--lcm-url", default=os.environ.get("LCM_DEFAULT_URL", LCM_URL))
    a = ap.parse_args()

    import lcm
    from ufm import bus_stats_t, event_t

    lc = lcm.LCM(a.lcm_url)
    hit = {}

    def on_bus(_ch, data):
        m = bus_stats_t.decode(data)
        if m.node == "plant" and m.header.t_sim >= a.at_sim and not hit:
            hit.update(what=f"plant bus statistics at t_sim {m.header.t_sim:.3f} s", t_sim=m.header.t_sim,
                       mono=time.monotonic())

    def on_event(_ch, data):
        m = event_t.decode(data)
        if m.node == "controller" and m.code == EV_STARTED and not hit:
            # The event's own stamp (CLOCK_MONOTONIC in real time), not its late arrival here.
            hit.update(what="controller EV_STARTED", mono=m.header.t_mono_ns * 1e-9, received=time.monotonic())

    if a.at_sim is not None:
        lc.subscribe("UFM_BUS_STATS", on_bus)
    else:
        lc.subscribe("UFM_EVENTS", on_event)
    if a.ready:
        pathlib.Path(a.ready).touch()
    t_end = time.monotonic() + a.timeout
    while not hit and time.monotonic() < t_end:
        lc.handle_timeout(200)
    out = {"iface": a.iface, "down_s": a.down, "trigger": hit or None}
    if not hit:
        pathlib.Path(a.out).write_text(json.dumps(out, indent=2) + "\n")
        print(f"ifflap: no trigger within {a.timeout} s: {a.iface} left up", file=sys.stderr)
        return 1
    if a.after_start is not None:
        time.sleep(max(0.0, hit["mono"] + a.after_start - time.monotonic()))
    try:
        out["down"] = link_set(a.iface, False)
        time.sleep(max(0.0, out["down"]["mono1"] + a.down - time.monotonic()))
    finally:
        out["up"] = link_set(a.iface, True)
    pathlib.Path(a.out).write_text(json.dumps(out, indent=2) + "\n")
    errors = " ".join(e for e in (out["down"]["error"], out["up"]["error"]) if e)
    print(f"ifflap: {a.iface} down for {out['up']['mono0'] - out['down']['mono1']:.3f} s after {hit['what']}"
          + (f"; {errors}" if errors else ""))
    return 1 if errors else 0


if __name__ == "__main__":
    sys.exit(main())
