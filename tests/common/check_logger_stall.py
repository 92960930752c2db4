"""lcm-logger as the stack runs it (tools/run_stack.py: with the preload that deepens its LCM
subscription queue) loses no telemetry when it is descheduled: the controller and the AMM plant
run 4 s in real time while the logger is stopped (SIGSTOP) three times for 0.3 s; the log must
have every message (no sequence gaps on any channel) to each node's last (its states and truth to
the end of the run, both EV_STOPPED). How many cycles the run published is the host's (a skipped
release publishes nothing): printed, not asserted. The same run with the bare lcm-logger is
printed beside it, for the record: LCM's 30-message default queue is why the preload exists.
    check_logger_stall.py BUILD_DIR OUT_DIR      (inside a private network namespace)
"""
import os
import pathlib
import signal
import subprocess
import sys
import time

ROOT = pathlib.Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "tools"))
from analyze import read_log  # noqa: E402
from checks import print_checks  # noqa: E402
from run_stack import LCM_URL, logger_command, logger_env  # noqa: E402


def run(build: pathlib.Path, out: pathlib.Path, preload: bool) -> dict:
    out.mkdir(parents=True, exist_ok=True)
    env = dict(os.environ, LCM_DEFAULT_URL=LCM_URL)
    log = out / "telemetry.lcmlog"
    lg = subprocess.Popen(logger_command(build, LCM_URL, log), env=logger_env(build, env) if preload else env,
                          stdout=subprocess.DEVNULL, stderr=subprocess.STDOUT)
    time.sleep(0.5)
    common = ["--config", str(ROOT / "config" / "ufm.ini"), "--can", "loopback", "--no-rt"]
    ctl = subprocess.Popen([str(build / "controller" / "app" / "ufm_controller"), *common, "--duration", "4"],
                           env=env, stdout=subprocess.DEVNULL, stderr=subprocess.STDOUT)
    time.sleep(0.2)
    plant = subprocess.Popen([str(build / "plant_sim" / "ufm_plant"), *common, "--model", "amm", "--duration", "4.2"],
                             env=env, stdout=subprocess.DEVNULL, stderr=subprocess.STDOUT)
    time.sleep(1.0)
    for _ in range(3):
        lg.send_signal(signal.SIGSTOP)
        time.sleep(0.3)
        lg.send_signal(signal.SIGCONT)
        time.sleep(0.5)
    rc = (ctl.wait(30), plant.wait(30))
    time.sleep(0.5)
    lg.send_signal(signal.SIGINT)
    lg.wait(10)
    r = read_log(str(log))
    c, t = r["UFM_CTRL_STATE"], r["UFM_PLANT_TRUTH"]
    return {"rc": rc, "gaps": r["gaps"], "ctrl_states": len(c), "truth": len(t),
            "ctrl_end": c[-1].header.t_sim if c else 0.0, "truth_end": t[-1].header.t_sim if t else 0.0,
            "stopped": sorted(e.node for e in r["UFM_EVENTS"] if e.code == 2 and e.text.endswith("finished"))}


def main() -> int:
    build, out = pathlib.Path(sys.argv[1]).resolve(), pathlib.Path(sys.argv[2])
    bare = run(build, out / "bare", preload=False)
    print(f"bare lcm-logger:        {sum(bare['gaps'].values())} messages lost {bare['gaps']}")
    deep = run(build, out / "preload", preload=True)
    print(f"with libufm_lcm_queue:  {sum(deep['gaps'].values())} messages lost {deep['gaps']}")
    # How many cycles a real-time run publishes is the host's (skipped releases publish nothing);
    # that the log covers the whole run to each node's last event is not.
    print(f"with libufm_lcm_queue:  {deep['ctrl_states']} controller states to t_sim {deep['ctrl_end']:.3f} s, "
          f"{deep['truth']} truth messages to {deep['truth_end']:.3f} s")
    checks = [("both processes exit 0", deep["rc"] == (0, 0)),
              (f"the whole run was logged: the controller's states to t_sim 4 s, the plant's truth to 4.2 s, "
               f"both nodes' EV_STOPPED ({deep['ctrl_end']:.3f}, {deep['truth_end']:.3f}, {deep['stopped']})",
               deep["ctrl_end"] >= 3.99 and deep["truth_end"] >= 4.19 and deep["stopped"] == ["controller", "plant"]),
              ("no message lost across three 0.3 s logger stalls", sum(deep["gaps"].values()) == 0)]
    return 1 if print_checks(checks) else 0


if __name__ == "__main__":
    sys.exit(main())
