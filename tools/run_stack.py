"""Starts the plant, the controller and lcm-logger (and a CAN recorder, and lcm-spy) on one
transport, waits for the run to end, stops everything cleanly and leaves all logs in one folder.

Where it runs: a loopback run moves into a private network namespace first (tools/netns-run), so
that its multicast CAN and LCM cannot meet another run's. A SocketCAN run needs the host's
interface (vcan0, can0), so it stays in the host's namespace; LCM's TTL 0 keeps its telemetry on
this machine, where ./tools/spy sees it.

Folder contents: config.ini (the configuration used), telemetry.lcmlog (lcm-logger), bus.log
(candump log format), controller.log, plant.log, logger.log, spy.log (with --spy), metrics.json
(tools/analyze.py), run.json (this summary).
"""
import argparse
import configparser
import datetime
import json
import os
import pathlib
import re
import shutil
import signal
import subprocess
import sys
import time

ROOT = pathlib.Path(__file__).resolve().parent.parent
LCM_URL = "udpm://239.255.76.67:7667?ttl=0"


def parse_args(argv):
    ap = argparse.ArgumentParser(prog="tools/run", description=__doc__.split("\n\n")[0])
    ap.add_argument("--config", default=str(ROOT / "config" / "ufm.ini"))
    ap.add_argument("--out", help="output folder (default: out/run-<time>)")
    ap.add_argument("--can", default="loopback", help="socketcan:<ifname> or loopback[:group:port]")
    ap.add_argument("--model", choices=["bullet", "amm"], help="plant model (default: [plant] model)")
    ap.add_argument("--law", choices=["ANFSMC", "NFTSMC", "IFTSMC", "NFSMC", "CTPD"])
    ap.add_argument("--lockstep", action="store_true", help="deterministic lockstep instead of real time")
    ap.add_argument("--duration", type=float, help="seconds (default: [scenario] duration)")
    ap.add_argument("--seed", type=int, help="sensor error seed (default: [sensors] seed)")
    ap.add_argument("--build-dir", default=str(ROOT / "build"))
    ap.add_argument("--no-record", action="store_true", help="do not record the CAN traffic")
    ap.add_argument("--no-rt", action="store_true", help="do not ask for SCHED_FIFO etc.")
    ap.add_argument("--timeout", type=float, default=600.0, help="kill everything after this [s]")
    ap.add_argument("--controller-arg", action="append", default=[], help="extra controller flag")
    ap.add_argument("--plant-arg", action="append", default=[], help="extra plant flag")
    ap.add_argument("--spy", action="store_true",
                    help="open lcm-spy on the run's telemetry (headless under xvfb-run without a DISPLAY)")
    ap.add_argument("--lcm-url", help=f"LCM URL of the telemetry (default: $LCM_DEFAULT_URL, else {LCM_URL})")
    ap.add_argument("--no-metrics", action="store_true",
                    help="leave metrics.json out (tools/analyze.py RUN/telemetry.lcmlog makes it later): "
                         "for a slow machine, where the analysis takes longer than a short run")
    ap.add_argument("--quiet", action="store_true")
    return ap.parse_args(argv)


def private_namespace_wanted(a) -> bool:
    """Loopback runs go into a namespace of their own; SocketCAN runs need the host's interface."""
    return (a.can.startswith("loopback") or wire_spec(a.can) is not None) and os.environ.get("UFM_IN_NETNS") != "1"


def wire_spec(can: str):
    """The wire:<bitrate>[...] part of a --can spec (a fault: wrapper's inner spec too), or None."""
    i = can.find("wire:")
    return can[i:] if i == 0 or (i > 0 and can.startswith("fault:")) else None


def spy_command(url: str) -> list:
    """tools/spy on url: on the display if there is one, else on a virtual one (xvfb-run)."""
    cmd = [str(ROOT / "tools" / "spy"), f"--lcm-url={url}"]
    if os.environ.get("DISPLAY"):
        return cmd
    if not shutil.which("xvfb-run"):
        raise SystemExit("run: --spy needs a display (DISPLAY) or xvfb-run (tools/bootstrap installs it)")
    return ["xvfb-run", "-a", *cmd]


def logger_command(build: pathlib.Path, url: str, path: pathlib.Path) -> list:
    """lcm-logger on url into path. It asks for a large socket buffer: lockstep runs publish
    faster than real time."""
    url += ("&" if "?" in url else "?") + "recv_buf_size=16777216"
    return ["lcm-logger", "--quiet", f"--lcm-url={url}", "-f", str(path)]


def logger_env(build: pathlib.Path, env: dict) -> dict:
    """The environment for lcm-logger: with the preload that deepens its subscription queue
    (tools/src/lcm_queue_preload.c says why), when the build has it."""
    lib = build / "tools" / "libufm_lcm_queue.so"
    if not lib.exists():
        print(f"run: {lib} is missing: lcm-logger may drop messages when it is descheduled", file=sys.stderr)
        return env
    return dict(env, LD_PRELOAD=str(lib))


def stop(proc, sig=signal.SIGINT, wait=30.0):
    if proc is None or proc.poll() is not None:
        return
    proc.send_signal(sig)
    try:
        proc.wait(wait)
    except subprocess.TimeoutExpired:
        proc.kill()
        proc.wait()


def wait_for_spy(spy, log_path: pathlib.Path, limit_s: float = 60.0):
    """Until lcm-spy has loaded its types and joined the group (java starts in seconds), so that
    it sees the run from its first message."""
    t0 = time.monotonic()
    while time.monotonic() - t0 < limit_s and spy.poll() is None:
        if "LCM types" in log_path.read_text(errors="replace"):
            time.sleep(0.5)  # the subscription follows the type scan
            return
        time.sleep(0.1)
    print(f"run: lcm-spy not ready after {time.monotonic() - t0:.0f} s ({'exited' if spy.poll() is not None else 'still starting'}):"
          f" {log_path.read_text(errors='replace').strip()[-300:]}", file=sys.stderr)


def end_spy(spy, log_path: pathlib.Path) -> dict:
    """lcm-spy after the run: on a display the user closes it; headless it is stopped. Returns
    whether it lived through the run and how many of our LCM types it loaded."""
    alive = spy.poll() is None
    if alive and os.environ.get("DISPLAY"):
        print("run: finished; lcm-spy stays open with the last values: close it to end", file=sys.stderr)
        try:
            spy.wait()
        except KeyboardInterrupt:
            pass
    if spy.poll() is None:
        try:
            os.killpg(spy.pid, signal.SIGTERM)
            spy.wait(10)
        except (ProcessLookupError, subprocess.TimeoutExpired):
            os.killpg(spy.pid, signal.SIGKILL)
            spy.wait()
    found = re.search(r"Found (\d+) LCM types", log_path.read_text(errors="replace"))
    return {"alive_through_run": alive, "lcm_types": int(found.group(1)) if found else 0}


def _interrupted(signum, frame):
    raise KeyboardInterrupt  # SIGTERM ends a run as Ctrl-C does (a script's background job ignores SIGINT)


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    a = parse_args(argv)
    if private_namespace_wanted(a):
        netns = str(ROOT / "tools" / "netns-run")
        os.execv(netns, [netns, sys.executable, str(pathlib.Path(__file__).resolve()), *argv])
    signal.signal(signal.SIGTERM, _interrupted)
    build = pathlib.Path(a.build_dir).resolve()
    ctl_bin = build / "controller" / "app" / "ufm_controller"
    plant_bin = build / "plant_sim" / "ufm_plant"
    rec_bin = build / "tools" / "can_record"
    wire_bin = build / "tools" / "can_wire_bus"
    for b in (ctl_bin, plant_bin, rec_bin) + ((wire_bin,) if wire_spec(a.can) else ()):
        if not b.exists():
            print(f"run: {b} is missing: build first (./tools/test or cmake --build build)", file=sys.stderr)
            return 2
    if not pathlib.Path(a.config).is_file():
        print(f"run: no configuration file {a.config}", file=sys.stderr)
        return 2
    # The plant's departures from the controller's model ([truth]), as the plant names them; a
    # configuration the plant refuses stops the run here, with the plant's message.
    dep = subprocess.run([str(plant_bin), "--config", a.config, "--departures"], capture_output=True, text=True)
    if dep.returncode != 0:
        print(f"run: {dep.stderr.strip()}", file=sys.stderr)
        return 2
    departures = dep.stdout.strip()
    if departures != "none" and not a.quiet:
        print(f"run: the plant departs from the controller's model ([truth]): {departures}", file=sys.stderr)
    out = pathlib.Path(a.out or ROOT / "out" / f"run-{datetime.datetime.now():%Y%m%d-%H%M%S}").resolve()
    out.mkdir(parents=True, exist_ok=True)
    shutil.copyfile(a.config, out / "config.ini")
    env = dict(os.environ, LCM_DEFAULT_URL=a.lcm_url or os.environ.get("LCM_DEFAULT_URL", LCM_URL))
    env["PYTHONPATH"] = str(build / "lcmtypes" / "python")
    common = ["--config", str(out / "config.ini"), "--can", a.can]
    if a.lockstep:
        common.append("--lockstep")
    if a.no_rt:
        common.append("--no-rt")
    if a.duration:
        common += ["--duration", repr(a.duration)]
    ctl_cmd = [str(ctl_bin), *common, *a.controller_arg]
    if a.law:
        ctl_cmd += ["--law", a.law]
    plant_cmd = [str(plant_bin), *common, *a.plant_arg]
    if not a.lockstep:
        # In real time the two loops end independently; the plant runs 0.2 s longer so that the
        # controller finishes first and the end of a run is not a sensor timeout.
        scen = configparser.ConfigParser(inline_comment_prefixes=(";",))
        scen.read(a.config)
        plant_cmd += ["--duration", repr((a.duration or float(scen["scenario"]["duration"])) + 0.2)]
    if a.model:
        plant_cmd += ["--model", a.model]
    if a.seed is not None:
        plant_cmd += ["--seed", str(a.seed)]

    procs = {}
    files = []

    def start(name, cmd, env=env):
        f = open(out / f"{name}.log", "w")
        files.append(f)
        procs[name] = subprocess.Popen(cmd, stdout=f, stderr=subprocess.STDOUT, env=env, cwd=out)
        return procs[name]

    if wire_spec(a.can):
        # The bus of a wire: run first, above the nodes' priority in real time, so that frames end
        # on its clock (its trace: every frame's queueing, start and end).
        start("wire", [str(wire_bin), "--can", wire_spec(a.can), "--trace", str(out / "wire.csv")] +
              ([] if a.no_rt or a.lockstep else ["--priority", "90"]))
    start("logger", logger_command(build, env["LCM_DEFAULT_URL"], out / "telemetry.lcmlog"), env=logger_env(build, env))
    if not a.no_record:
        start("recorder", [str(rec_bin), "--can", wire_spec(a.can) or a.can, "--out", str(out / "bus.log"),
                           "--iface-name", a.can.split(":")[1] if a.can.startswith("socketcan:") else "vcan0"])
    spy = None
    if a.spy:
        # Its own process group: xvfb-run's Xvfb and java end together with it.
        spy_log = open(out / "spy.log", "w")
        files.append(spy_log)
        spy = subprocess.Popen(spy_command(env["LCM_DEFAULT_URL"]), stdout=spy_log, stderr=subprocess.STDOUT,
                               env=env, cwd=out, start_new_session=True)
        wait_for_spy(spy, out / "spy.log")
    if not a.quiet:
        where = (f"in a private network namespace: see it live with `nsenter -t {os.getpid()} -n ./tools/spy` "
                 "(root), or run with --spy" if os.environ.get("UFM_IN_NETNS") == "1" else "in the host's network namespace")
        print(f"run: telemetry on {env['LCM_DEFAULT_URL']}, {where}", file=sys.stderr)
    time.sleep(0.5)  # subscribers first, so the run's first messages are recorded
    if procs["logger"].poll() is not None:
        for f in files:
            f.flush()
        print(f"run: lcm-logger exited at once ({procs['logger'].returncode}): "
              f"{(out / 'logger.log').read_text().strip()[-300:]}", file=sys.stderr)
        stop(procs.get("recorder"))
        stop(procs.get("wire"))
        return 2
    t0 = time.monotonic()
    ctl = start("controller", ctl_cmd)
    time.sleep(0.2)
    plant = start("plant", plant_cmd)
    rc_plant = rc_ctl = None
    try:
        while True:
            rc_plant, rc_ctl = plant.poll(), ctl.poll()
            if rc_plant is not None and rc_ctl is not None:
                break
            if rc_plant is not None or rc_ctl is not None:
                # One side ended: give the other a moment to finish its last period, then stop it.
                # (In real time a controller whose plant is gone waits in its safe state for the
                # plant to come back, as it should; here the run is over.)
                other = ctl if rc_plant is not None else plant
                try:
                    other.wait(5.0 if a.lockstep else 0.5)
                except subprocess.TimeoutExpired:
                    stop(other)
                rc_plant, rc_ctl = plant.poll(), ctl.poll()
                break
            if time.monotonic() - t0 > a.timeout:
                print(f"run: still running after {a.timeout} s: stopping", file=sys.stderr)
                stop(plant)
                stop(ctl)
                rc_plant, rc_ctl = plant.poll(), ctl.poll()
                break
            time.sleep(0.05)
    except KeyboardInterrupt:
        # The controller first: its last command is SAFE, on which the plant brakes. Then the plant
        # at once, so that its loop no longer takes the CPU the controller's telemetry thread needs
        # to drain (a SCHED_FIFO loop on a loaded machine).
        ctl.send_signal(signal.SIGINT)
        try:
            ctl.wait(1.0)
        except subprocess.TimeoutExpired:
            pass
        stop(plant)
        stop(ctl)
        rc_plant, rc_ctl = plant.poll(), ctl.poll()
    wall = time.monotonic() - t0
    # Let the logger drain: until its log stops growing for 0.3 s (on a loaded machine a starved
    # logger has seconds of messages queued when the nodes stop), at most 10 s.
    log_path, size, still, t_drain = out / "telemetry.lcmlog", -1, 0.0, time.monotonic()
    while still < 0.3 and time.monotonic() - t_drain < 10.0:
        time.sleep(0.1)
        now = log_path.stat().st_size if log_path.exists() else 0
        still = still + 0.1 if now == size else 0.0
        size = now
    stop(procs.get("recorder"))
    stop(procs.get("wire"))
    stop(procs["logger"])
    spy_summary = end_spy(spy, out / "spy.log") if spy else None
    for f in files:
        f.close()
    summary = {"wall_s": round(wall, 3), "rc_plant": rc_plant, "rc_controller": rc_ctl, "can": a.can,
               "lockstep": a.lockstep, "lcm_url": env["LCM_DEFAULT_URL"], "out": str(out),
               "plant_departures": departures}
    if spy_summary:
        summary["spy"] = spy_summary
    analyzed = a.no_metrics or analyze(out, env, summary)
    (out / "run.json").write_text(json.dumps(summary, indent=2) + "\n")
    if not a.quiet:
        print(json.dumps(summary, indent=2))
    return 0 if rc_plant == 0 and rc_ctl == 0 and analyzed else 1


def analyze(out: pathlib.Path, env: dict, summary: dict) -> bool:
    """tools/analyze.py on the run's telemetry into metrics.json and the summary; False if it failed."""
    rc = subprocess.run([sys.executable, str(ROOT / "tools" / "analyze.py"), str(out / "telemetry.lcmlog"),
                         "--json", str(out / "metrics.json")], env=env, capture_output=True, text=True)
    if rc.returncode == 0:
        summary["metrics"] = json.loads((out / "metrics.json").read_text())
    else:
        summary["analyze_error"] = rc.stderr.strip()[-500:]
    return rc.returncode == 0


if __name__ == "__main__":
    sys.exit(main())
