"""Host half of the vcan stack test: the run over vcan0 ended well, candump accounted for every
frame the two nodes sent (recorded, or said to be dropped), and cantools decodes every frame it
recorded with protocol/ufm.dbc.   check_stack.py DBC WORKDIR"""
import collections
import json
import pathlib
import subprocess
import sys

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[2] / "tools"))
from checks import report  # noqa: E402


def main() -> int:
    dbc, work = sys.argv[1], pathlib.Path(sys.argv[2])
    checks = []
    run = json.loads((work / "run" / "run.json").read_text()) if (work / "run" / "run.json").exists() else {}
    m = run.get("metrics", {})
    print(f"run over vcan0: exit plant {run.get('rc_plant')} controller {run.get('rc_controller')}, "
          f"wall {run.get('wall_s')} s in the VM, E_XY {m.get('E_XY')}, gaps {m.get('seq_gaps')}")
    checks.append(("both processes exit 0", run.get("rc_plant") == 0 and run.get("rc_controller") == 0))
    checks.append(("the run reaches 2 pi", m.get("t_end", 0) > 6.2))
    checks.append(("all finite", m.get("finite") is True))
    checks.append(("no LCM log gaps", bool(m.get("seq_gaps")) and all(v == 0 for v in m["seq_gaps"].values())))
    raw_lines = (work / "bus.log").read_text().splitlines()
    # candump -d: "DROPCOUNT: dropped N CAN frame(s) on 'vcan0' socket (total drops M)"
    drops = [ln for ln in raw_lines if ln.startswith("DROPCOUNT:")]
    dropped = max((int(ln.rsplit("total drops ", 1)[1].rstrip(")")) for ln in drops), default=0)
    lines = [ln for ln in raw_lines if not ln.startswith("DROPCOUNT:")]
    sent = {}
    log = work / "run" / "telemetry.lcmlog"
    if log.exists():
        from analyze import read_log

        for b in read_log(str(log))["UFM_BUS_STATS"]:
            sent[b.node] = b.tx
    out = subprocess.run([sys.executable, "-m", "cantools", "decode", "--single-line", dbc],
                         input="\n".join(lines) + "\n", capture_output=True, text=True, check=True).stdout.splitlines()
    names = collections.Counter()
    undecoded = 0
    for raw, dec in zip(lines, out):
        # cantools appends " :: Name(signal: value, ...)" to a line it decodes
        if " :: " in dec and "Unknown frame id" not in dec:
            names[dec.split(" :: ", 1)[1].split("(", 1)[0]] += 1
        else:
            undecoded += 1
            if undecoded <= 5:
                print("not decoded:", raw, "->", dec)
    print(f"candump lines {len(lines)}, decoded {sum(names.values())}: {dict(names)}")
    checks.append((f"candump recorded the run ({len(lines)} frames)", len(lines) > 3 * 6000))
    checks.append((f"every frame the nodes sent recorded or said dropped ({len(lines)} + {dropped} dropped, "
                   f"sent {sent})", len(sent) == 2 and len(lines) + dropped == sum(sent.values())))
    checks.append((f"cantools decodes every frame ({undecoded} not)", undecoded == 0 and len(out) == len(lines)))
    checks.append(("all four 1 kHz/100 Hz streams present",
                   all(names[n] > 0 for n in ("TorqueCmd", "JointAngles", "Strain", "CarrierPose", "CarrierRate"))))
    return report(checks)


if __name__ == "__main__":
    sys.exit(main())
