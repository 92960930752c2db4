"""Host half of the vcan stack test: the run over vcan0 (`./tools/run`, as the README gives it)
ended well; candump accounted for every frame the two nodes and can-utils sent (recorded, or said
to be dropped); cantools decodes every frame of ours it recorded with protocol/ufm.dbc; each node
counted every foreign frame can-utils sent, by kind, and reported them; the run is the loopback
run's, bit for bit, whatever the foreign traffic; and tools/run ran as a user, on vcan0 and on
loopback.   check_stack.py DBC WORKDIR"""
import collections
import json
import pathlib
import subprocess
import sys

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[2] / "tools"))
from analyze import run_metrics, rx_counted  # noqa: E402
from checks import report  # noqa: E402

OWN_IDS = {0x080, 0x110, 0x120, 0x130, 0x131, 0x701, 0x702}
DURATION = 1.5  # [s] of the run in vcan_stack_guest.sh (mission time)
USER_DURATION = 0.2  # [s] of its two runs as a user
BAD_CRC_JOINTS = "110#00000000000000FF"  # what vcan_stack_guest.sh sends: CRC-8 of zeros is 0x0A


def is_foreign(line: str) -> bool:
    """A candump -L line that can-utils sent: an id not ours, a wrong length, or the bad CRC."""
    frame = line.split()[2]
    ident, data = frame.split("#", 1)
    return int(ident, 16) not in OWN_IDS or len(data) != 16 or frame == BAD_CRC_JOINTS


def run_summary(d: pathlib.Path) -> dict:
    return json.loads((d / "run.json").read_text()) if (d / "run.json").exists() else {}


def last_counters(lg) -> dict:
    out = {}
    for b in lg["UFM_BUS_STATS"]:
        out[b.node] = b
    return out


def foreign_checks(lg, injected: dict) -> list:
    """Each node counted can-utils' frames by kind, every frame delivered once, and said so."""
    from ufm import event_t

    checks = []
    b = last_counters(lg)
    unknown = injected["unknown_7ff"] + injected["unknown_000"]
    want = {"controller": {"rx_unknown_id": unknown, "rx_bad_dlc": injected["joints_bad_dlc"],
                           "rx_bad_crc": injected["joints_bad_crc"]},
            # JointAngles are not the plant's: all eight are unexpected ids there
            "plant": {"rx_unknown_id": unknown + injected["joints_bad_dlc"] + injected["joints_bad_crc"],
                      "rx_bad_dlc": 0, "rx_bad_crc": 0}}
    for node, w in want.items():
        if node not in b:
            checks.append((f"{node} published bus counters", False))
            continue
        m = b[node]
        got = {k: getattr(m, k) for k in w}
        checks.append((f"{node}: counted can-utils' frames {got} (sent {w})", got == w))
        counted = rx_counted(m)
        checks.append((f"{node}: every frame delivered counted once (rx {m.rx} = {counted})", m.rx == counted))
        checks.append((f"{node}: no frame dropped or lost (dropped {m.rx_dropped}, lost {m.rx_lost})",
                       m.rx_dropped == 0 and m.rx_lost == 0))
        ev = [e for e in lg["UFM_EVENTS"] if e.node == node and e.code == event_t.EV_BAD_FRAME]
        checks.append((f"{node}: reported them ({len(ev)} EV_BAD_FRAME events, the last: "
                       f"{ev[-1].text if ev else None!r})", bool(ev)))
    return checks


def same_run_checks(work: pathlib.Path) -> list:
    """The vcan0 run with can-utils' traffic against the clean loopback run: the same numbers."""
    from fingerprint import fingerprint

    a, b = run_summary(work / "run"), run_summary(work / "loopback")
    ma, mb = run_metrics(work / "run"), run_metrics(work / "loopback")
    print(f"loopback run: exit plant {b.get('rc_plant')} controller {b.get('rc_controller')}, E_XY {mb.get('E_XY')}")
    checks = [("loopback run: both processes exit 0", b.get("rc_plant") == 0 and b.get("rc_controller") == 0),
              (f"E_XY over vcan0 {ma.get('E_XY')} equals the loopback run's {mb.get('E_XY')}",
               ma.get("E_XY") is not None and ma.get("E_XY") == mb.get("E_XY"))]
    keys = sorted(k for k in mb if k not in ("seq_gaps", "channels_absent"))
    diff = {k: (ma.get(k), mb[k]) for k in keys if ma.get(k) != mb[k]}
    checks.append((f"every metric equal ({len(keys)} compared, differing: {diff})", bool(keys) and not diff))
    if (work / "run" / "telemetry.lcmlog").exists() and (work / "loopback" / "telemetry.lcmlog").exists():
        fa, fb = fingerprint(str(work / "run")), fingerprint(str(work / "loopback"))
        for ch in ("UFM_CTRL_STATE", "UFM_PLANT_TRUTH"):
            checks.append((f"{ch}: bit-identical ({fb.get(ch, (None, 0))[1]} messages)",
                           ch in fb and fa.get(ch) == fb.get(ch)))
    for name in ("controller", "plant"):
        f = work / "loopback" / f"{name}.log"
        text = f.read_text() if f.exists() else ""
        bad = [ln for ln in text.splitlines() if "warning:" in ln or "error:" in ln]
        checks.append((f"clean run: {name}.log has no warning or error line {bad[:2]}", bool(text) and not bad))
    return checks


def user_checks(work: pathlib.Path) -> list:
    checks = []
    for name in ("vcan", "loopback"):
        r = run_summary(work / "user" / name)
        m = run_metrics(work / "user" / name)
        print(f"as a user, {name}: exit plant {r.get('rc_plant')} controller {r.get('rc_controller')}, "
              f"t_end {m.get('t_end')}, E_XY {m.get('E_XY')}")
        checks.append((f"as a user, {name}: both exit 0, {USER_DURATION} s, finite",
                       r.get("rc_plant") == 0 and r.get("rc_controller") == 0 and m.get("t_end", 0) > USER_DURATION - 0.01
                       and m.get("finite") is True))
    return checks


def main() -> int:
    dbc, work = sys.argv[1], pathlib.Path(sys.argv[2])
    checks = []
    run, m = run_summary(work / "run"), run_metrics(work / "run")
    print(f"run over vcan0: exit plant {run.get('rc_plant')} controller {run.get('rc_controller')}, "
          f"wall {run.get('wall_s')} s in the VM, E_XY {m.get('E_XY')}, gaps {m.get('seq_gaps')}")
    checks.append(("both processes exit 0", run.get("rc_plant") == 0 and run.get("rc_controller") == 0))
    checks.append((f"the run reaches its {DURATION} s (t_end {m.get('t_end')})", m.get("t_end", 0) > DURATION - 0.01))
    checks.append(("all finite", m.get("finite") is True))
    checks.append(("no LCM log gaps", bool(m.get("seq_gaps")) and all(v == 0 for v in m["seq_gaps"].values())))
    raw_lines = (work / "bus.log").read_text().splitlines()
    # candump -d: "DROPCOUNT: dropped N CAN frame(s) on 'vcan0' socket (total drops M)"
    drops = [ln for ln in raw_lines if ln.startswith("DROPCOUNT:")]
    dropped = max((int(ln.rsplit("total drops ", 1)[1].rstrip(")")) for ln in drops), default=0)
    lines = [ln for ln in raw_lines if not ln.startswith("DROPCOUNT:")]
    injected = {k: int(v) for k, v in (ln.split() for ln in (work / "injected.txt").read_text().splitlines())} \
        if (work / "injected.txt").exists() else {}
    checks.append((f"can-utils sent its frames during the run {injected}", len(injected) == 4))
    sent = {}
    lg = None
    log = work / "run" / "telemetry.lcmlog"
    if log.exists():
        from analyze import read_log

        lg = read_log(str(log))
        sent = {n: b.tx for n, b in last_counters(lg).items()}
    out = subprocess.run([sys.executable, "-m", "cantools", "decode", "--single-line", dbc],
                         input="\n".join(lines) + "\n", capture_output=True, text=True, check=True).stdout.splitlines()
    names = collections.Counter()
    undecoded = 0
    foreign = 0
    for raw, dec in zip(lines, out):
        if is_foreign(raw):
            foreign += 1
            continue
        # cantools appends " :: Name(signal: value, ...)" to a line it decodes
        if " :: " in dec and "Unknown frame id" not in dec:
            names[dec.split(" :: ", 1)[1].split("(", 1)[0]] += 1
        else:
            undecoded += 1
            if undecoded <= 5:
                print("not decoded:", raw, "->", dec)
    print(f"candump lines {len(lines)}, decoded {sum(names.values())}: {dict(names)}")
    # three 1 kHz streams (TorqueCmd, JointAngles, Strain), two at 100 Hz, the statuses at 10 Hz
    checks.append((f"candump recorded the run ({len(lines)} frames)", len(lines) > 3 * 1000 * DURATION))
    checks.append((f"every frame the nodes and can-utils sent recorded or said dropped ({len(lines)} + {dropped} "
                   f"dropped, sent {sent} + {sum(injected.values())})",
                   len(sent) == 2 and len(lines) + dropped == sum(sent.values()) + sum(injected.values())))
    checks.append((f"can-utils' frames in the recording ({foreign})", foreign == sum(injected.values())))
    checks.append((f"cantools decodes every frame of ours ({undecoded} not)", undecoded == 0 and len(out) == len(lines)))
    checks.append(("all four 1 kHz/100 Hz streams present",
                   all(names[n] > 0 for n in ("TorqueCmd", "JointAngles", "Strain", "CarrierPose", "CarrierRate"))))
    if lg is not None and len(injected) == 4:
        checks += foreign_checks(lg, injected)
    checks += same_run_checks(work)
    checks += user_checks(work)
    return report(checks)


if __name__ == "__main__":
    sys.exit(main())
