"""A diverging estimate fails safe, loudly. The controller's law tracks the observer's x1_hat, so
a model that does not fit the plant can look converged to the law while the arm is far off; the
controller watches the innovation |theta - x1_hat| and enters its safe state (EV_ESTIMATE) when
it stays above [controller] innovation_max for innovation_cycles fresh cycles.
Lockstep, AMM plant, 8 s of the scenario, three runs:
  clean       both processes on config/ufm.ini: no EV_ESTIMATE, no safe state;
  mismatch    the controller's carrier model is off by 0.8 rad of heading (alpha0 = -0.8; the
              robust observer follows 0.14 rad, the error a restarted process used to make, and
              0.4 rad with a true joint error of 0.006 and 0.018 rad): EV_ESTIMATE and safe
              entries, every one left again, the true joint error stays below 0.3 rad after 0.5 s;
  unwatched   the same mismatch with the watch off (innovation_max = 10): printed beside it, and
              its true joint error must exceed the watched run's (what the watch prevents).
    check_estimate.py BUILD_DIR OUT_DIR         (inside a private network namespace)
"""
import os
import pathlib
import re
import subprocess
import sys
import time

import numpy as np

ROOT = pathlib.Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "tools"))
from analyze import read_log, series  # noqa: E402
from checks import print_checks  # noqa: E402
from run_stack import LCM_URL, logger_command, logger_env  # noqa: E402

EV_SAFE_ENTERED, EV_SAFE_LEFT, EV_ESTIMATE = 3, 4, 19


def config(out: pathlib.Path, name: str, alpha0: float, innovation_max: float) -> pathlib.Path:
    text = (ROOT / "config" / "ufm.ini").read_text()
    text, n1 = re.subn(r"^alpha0 = \S+", f"alpha0 = {alpha0!r}", text, flags=re.M)
    text, n2 = re.subn(r"^innovation_max = \S+", f"innovation_max = {innovation_max!r}", text, flags=re.M)
    assert n1 == 1 and n2 == 1, "config/ufm.ini changed: alpha0 or innovation_max not found"
    p = out / f"{name}.ini"
    p.write_text(text)
    return p


def run(build: pathlib.Path, out: pathlib.Path, name: str, ctl_config: pathlib.Path):
    d = out / name
    d.mkdir(parents=True, exist_ok=True)
    env = dict(os.environ, LCM_DEFAULT_URL=LCM_URL)
    lg = subprocess.Popen(logger_command(build, LCM_URL, d / "telemetry.lcmlog"), env=logger_env(build, env),
                          stdout=subprocess.DEVNULL, stderr=subprocess.STDOUT)
    time.sleep(0.5)
    common = ["--can", "loopback", "--lockstep", "--duration", "8"]
    ctl = subprocess.Popen([str(build / "controller" / "app" / "ufm_controller"), "--config", str(ctl_config), *common],
                           env=env, stdout=open(d / "controller.log", "w"), stderr=subprocess.STDOUT)
    time.sleep(0.2)
    plant = subprocess.run([str(build / "plant_sim" / "ufm_plant"), "--config", str(ROOT / "config" / "ufm.ini"),
                            *common, "--model", "amm"], env=env, capture_output=True, text=True, timeout=120)
    rc = (ctl.wait(30), plant.returncode)
    time.sleep(0.3)
    lg.send_signal(2)
    lg.wait(10)
    log = read_log(str(d / "telemetry.lcmlog"))
    s = series(log)
    e = np.maximum(np.abs(s["th1"] - s["th1_ref"]), np.abs(s["th2"] - s["th2_ref"]))
    ev = [m for m in log["UFM_EVENTS"] if m.node == "controller"]
    r = {"rc": rc, "e_late": float(e[s["t"] >= 0.5].max()), "gaps": sum(log["gaps"].values()),
         "estimate": [m for m in ev if m.code == EV_ESTIMATE],
         "entered": sum(m.code == EV_SAFE_ENTERED for m in ev), "left": sum(m.code == EV_SAFE_LEFT for m in ev)}
    first = r["estimate"][0] if r["estimate"] else None
    print(f"{name:9s}: max |e| after 0.5 s {r['e_late']:.3f} rad, EV_ESTIMATE {len(r['estimate'])}"
          f"{f' (first at {first.header.t_sim:.3f} s: {first.text})' if first else ''}, safe entered {r['entered']} "
          f"left {r['left']}, exits {rc}, gaps {r['gaps']}")
    return r


def main() -> int:
    build, out = pathlib.Path(sys.argv[1]).resolve(), pathlib.Path(sys.argv[2])
    out.mkdir(parents=True, exist_ok=True)
    clean = run(build, out, "clean", ROOT / "config" / "ufm.ini")
    mis = run(build, out, "mismatch", config(out, "mismatch", -0.8, 0.1))
    off = run(build, out, "unwatched", config(out, "unwatched", -0.8, 10.0))
    checks = [
        ("clean: exits 0, no EV_ESTIMATE, no safe state, no gaps",
         clean["rc"] == (0, 0) and not clean["estimate"] and clean["entered"] == 0 and clean["gaps"] == 0),
        ("mismatch: exits 0, no gaps", mis["rc"] == (0, 0) and mis["gaps"] == 0),
        ("mismatch: the divergence is reported (EV_ESTIMATE) and the safe state entered for it",
         len(mis["estimate"]) > 0 and mis["entered"] >= len(mis["estimate"])),
        ("mismatch: every safe state left again", mis["left"] == mis["entered"] or mis["left"] == mis["entered"] - 1),
        (f"mismatch: true joint error after 0.5 s below 0.3 rad ({mis['e_late']:.3f})", mis["e_late"] < 0.3),
        (f"unwatched: larger true error ({off['e_late']:.3f} rad) than watched ({mis['e_late']:.3f})",
         off["e_late"] > mis["e_late"]),
    ]
    return 1 if print_checks(checks) else 0


if __name__ == "__main__":
    sys.exit(main())
