"""Reads a UFM-HIL LCM log (lcm-logger) and computes the paper's metrics and the control effort.

Metrics (Huang et al. 2024, eqs. 87-88), over t in [window_start, duration]:
  E_theta1, E_theta2   RMSE of the true joint angles against the reference [rad]
  E_X, E_Y             RMSE of the true end effector (with deflection, carrier-fixed task frame)
                       against the reference circle [m]
  E_XY                 RMSE of the end-effector distance error sqrt(eX^2 + eY^2) [m]
  w_A                  RMS of the flexible displacement of the end effector w(l2) [m]
Control effort, over the whole run (the reaching phase is where torque peaks):
  tau_rms              RMS of the commanded torque over both joints [N m]
  tau_peak             largest |tau| of either joint [N m]
  dtau_rms             chattering index: RMS change of torque per control step [N m]
Log integrity: per-channel sequence gaps (must be 0).

    python tools/analyze.py LOG|VSTACK_DIR [--window-start 0.3] [--duration 6.283] [--json OUT]
"""
import argparse
import json
import math
import pathlib
import sys

import numpy as np

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))
from vibration import ring_down, vibration  # noqa: E402


def _types():
    import lcm  # noqa: F401  (the generated modules need the lcm package only for LCM itself)
    from ufm import bus_stats_t, ctrl_state_t, event_t, loop_timing_t, plant_truth_t

    return ctrl_state_t, plant_truth_t, loop_timing_t, event_t, bus_stats_t


def read_log(path) -> dict:
    """All messages of the log, by channel, plus sequence gaps per channel that the log has
    ("gaps") and the channels it has not ("absent": a lockstep run publishes no loop timing,
    for instance; no messages is not no gaps). A channel of a fixed-size type is an
    lcmtable.Table (its .array decodes every message at once; iterating it gives the messages),
    the others lists of messages. PATH may be a list of logs (tools/vstack writes one per node
    and start): their messages are merged in the order of their header times, and each log's
    sequence numbers are checked on their own."""
    import lcm
    from lcmtable import Table, dtype_of

    ctrl_state_t, plant_truth_t, loop_timing_t, event_t, bus_stats_t = _types()
    decoders = {
        "UFM_CTRL_STATE": ctrl_state_t, "UFM_PLANT_TRUTH": plant_truth_t,
        "UFM_TIMING_CTRL": loop_timing_t, "UFM_TIMING_PLANT": loop_timing_t, "UFM_EVENTS": event_t,
        "UFM_BUS_STATS": bus_stats_t,
    }
    paths = [path] if isinstance(path, (str, pathlib.Path)) else list(path)
    fixed = {ch for ch, dec in decoders.items() if dtype_of(dec) is not None}
    out = {ch: (Table(dec) if ch in fixed else []) for ch, dec in decoders.items()}
    gaps = {ch: 0 for ch in decoders}

    def count(seq) -> int:
        """Messages missing from one publisher's run of sequence numbers (from 0, +1 each)."""
        seq = np.asarray(seq, dtype=np.int64)
        return int(seq[0]) + int(np.maximum(np.diff(seq) - 1, 0).sum()) if len(seq) else 0

    for p in paths:
        first = {ch: len(out[ch]) for ch in fixed}
        seqs = {}
        for ev in lcm.EventLog(str(p), "r"):
            dec = decoders.get(ev.channel)
            if dec is None:
                continue
            if ev.channel in fixed:
                out[ev.channel].append(ev.data)
                continue
            m = dec.decode(ev.data)
            # Sequence numbers are per publisher: events come from both nodes on one channel.
            seqs.setdefault((ev.channel, getattr(m, "node", "")), []).append(m.header.seq)
            out[ev.channel].append(m)
        for ch in fixed:
            seqs[(ch, "")] = out[ch].array["header"]["seq"][first[ch]:]
        for (ch, _), seq in seqs.items():
            gaps[ch] += count(seq)
    if len(paths) > 1:
        for ch in decoders:  # stable: a node's own order is kept
            if ch in fixed:
                out[ch].reorder(np.argsort(out[ch].array["header"]["t_mono_ns"], kind="stable"))
            else:
                out[ch].sort(key=lambda m: m.header.t_mono_ns)
    out["gaps"] = {ch: n for ch, n in gaps.items() if len(out[ch])}
    out["absent"] = [ch for ch in decoders if not len(out[ch])]
    return out


def vstack_logs(run_dir) -> list:
    """The telemetry logs of a tools/vstack run, in the order the nodes started."""
    d = pathlib.Path(run_dir)
    return sorted(d.glob("*.lcmlog"), key=lambda p: (p.name.split(".")[0], len(p.suffixes), p.name))


# The columns of series() and of tools/closedloop's CSV, in their order.
SERIES = ["t", "th1_ref", "th2_ref", "th1", "th2", "x_ref", "y_ref", "x", "y", "w_tip", "w_qs", "q1", "q2",
          "tau1", "tau2", "tau_slow1", "tau_slow2", "tau_fast1", "tau_fast2", "x1h1", "x1h2", "x2h1",
          "x2h2", "x3h1", "x3h2", "K1_1", "K1_2", "s1", "s2", "dth1_ref", "dth2_ref", "dth1", "dth2",
          "z1h1", "z2h1", "z1h2", "z2h2", "q1_meas", "q2_meas", "th1_meas", "th2_meas", "dq1", "dq2"]


def series(log: dict) -> dict:
    """Time-aligned arrays: controller cycles k (t = k dt) joined with the plant truth at the same t
    (the last truth message of a period, where a restarted plant sent two)."""
    cs = log["UFM_CTRL_STATE"].array
    cs = cs[cs["mode"] == 1]  # cycles computed in RUN
    tr = log["UFM_PLANT_TRUTH"].array
    if not len(cs) or not len(tr):
        raise SystemExit("analyze: the log has no controller state in RUN or no plant truth")
    t_c = cs["header"]["t_sim"]
    dt = float(np.median(np.diff(t_c))) if len(t_c) > 1 else 1e-3
    k_tr = np.rint(tr["header"]["t_sim"] / dt).astype(np.int64)
    keys, last = np.unique(k_tr[::-1], return_index=True)
    last = len(k_tr) - 1 - last  # the last message of each period
    k_c = np.rint(t_c / dt).astype(np.int64)
    at = np.minimum(np.searchsorted(keys, k_c), len(keys) - 1)
    has = keys[at] == k_c
    c, p = cs[has], tr[last[at[has]]]
    cols = {"t": c["header"]["t_sim"], "w_tip": p["w_tip"], "w_qs": p["w_qs"]}
    for src, pairs in ((c, ("th%d_ref theta_ref", "x_ref/y_ref ee_ref", "tau%d tau_cmd", "tau_slow%d tau_slow",
                            "tau_fast%d tau_fast", "x1h%d x1_hat", "x2h%d x2_hat", "x3h%d x3_hat", "K1_%d K1",
                            "s%d s", "dth%d_ref dtheta_ref", "q%d_meas q_meas", "th%d_meas theta_meas")),
                       (p, ("th%d theta", "x/y ee_task", "q%d q", "dth%d dtheta", "dq%d dq"))):
        for pair in pairs:  # "column field": column names per joint (%d: 1, 2) or "first/second"
            col, field = pair.split()
            names = col.split("/") if "/" in col else [col % 1, col % 2]
            for j, n in enumerate(names):
                cols[n] = src[field][:, j]
    for i in (0, 1):  # zeta_hat[mode][state]: z1h1, z2h1 the first mode's, z1h2, z2h2 the second's
        cols[f"z1h{i + 1}"], cols[f"z2h{i + 1}"] = c["zeta_hat"][:, i, 0], c["zeta_hat"][:, i, 1]
    return {n: np.ascontiguousarray(cols[n], dtype=float) for n in SERIES} | {"dt": dt}


def series_csv(path: str) -> dict:
    """The same arrays from a CSV of tools/closedloop (columns named as in series())."""
    a = np.genfromtxt(path, delimiter=",", names=True)
    s = {n: np.asarray(a[n], dtype=float) for n in a.dtype.names}
    s["dt"] = float(np.median(np.diff(s["t"]))) if len(s["t"]) > 1 else 1e-3
    return s


def rms(x) -> float:
    return float(np.sqrt(np.mean(np.square(x)))) if len(x) else float("nan")


def metrics(s: dict, window_start: float, duration: float) -> dict:
    w = (s["t"] >= window_start - 1e-9) & (s["t"] <= duration + 1e-9)
    ex, ey = s["x"] - s["x_ref"], s["y"] - s["y_ref"]
    tau = np.stack([s["tau1"], s["tau2"]])
    dtau = np.diff(tau, axis=1)
    finite = all(np.all(np.isfinite(s[k])) for k in ("th1", "th2", "x", "y", "tau1", "tau2"))
    return {
        "E_theta1": rms((s["th1"] - s["th1_ref"])[w]),
        "E_theta2": rms((s["th2"] - s["th2_ref"])[w]),
        "E_X": rms(ex[w]),
        "E_Y": rms(ey[w]),
        "E_XY": rms(np.hypot(ex, ey)[w]),
        "w_A": rms(s["w_tip"][w]),
        "w_vib": rms(tip_vibration(s)[w]) if "w_qs" in s else None,
        "tau_rms": rms(tau.ravel()),
        "tau_peak": float(np.max(np.abs(tau))),
        "dtau_rms": rms(dtau.ravel()),
        "max_abs_e_theta": float(np.max(np.abs(np.stack([s["th1"] - s["th1_ref"], s["th2"] - s["th2_ref"]])))),
        "t_end": float(s["t"][-1]),
        "n_samples": int(np.count_nonzero(w)),
        "finite": bool(finite),
    }


EV_SAFE_ENTERED = 3
EV_DEADLINE_MISS = 5
MISS_WAKEUP = 1  # ufm_miss_t: woke so late that the work spilled past the next deadline


def decode_bus_log(dbc: str, bus_log) -> tuple:
    """(t, name, signals) of every frame of a candump-format log (can_record's, candump -L's),
    decoded with the DBC by cantools, and the number of lines that did not decode."""
    import re

    import cantools

    db = cantools.database.load_file(dbc)
    pat = re.compile(r"^\((\d+\.\d+)\) \S+ ([0-9A-F]{3})#([0-9A-F]*)$")
    out, undecoded = [], 0
    for line in pathlib.Path(bus_log).read_text().splitlines():
        m = pat.match(line)
        if not m:
            undecoded += 1
            continue
        try:
            msg = db.get_message_by_frame_id(int(m.group(2), 16))
            out.append((float(m.group(1)), msg.name, msg.decode(bytes.fromhex(m.group(3)), decode_choices=False)))
        except (KeyError, ValueError, cantools.database.errors.DecodeError) as e:  # unknown id, length
            undecoded += 1
            if undecoded <= 3:
                print(f"not decoded: {line}: {e}")
    return out, undecoded


# The frame counters of ufm.bus_stats_t that sort a delivered frame, one each: the identity
# rx = sum of them holds from a node's counters alone (lcmtypes/bus_stats_t.lcm).
RX_SORTED = ("rx_accepted", "rx_resent", "rx_repeated", "rx_late", "rx_unknown_id", "rx_bad_dlc", "rx_bad_crc",
             "rx_bad_range")


def rx_counted(b) -> int:
    """The frames a bus_stats_t message sorted: its rx, when every delivered frame is counted once."""
    return sum(getattr(b, k) for k in RX_SORTED)


def safe_entries(log: dict, watchdog: float = 0.02) -> list:
    """The controller's safe-state entries, each with its cause and whether a stall explains it.

    A real-time process the machine did not run for longer than a watchdog (sensor_timeout,
    torque_timeout) trips it by design, whatever the bus did. An entry counts as explained by
    such a stall when either loop's timing shows one - skipped releases plus wake-up latency of at
    least half the watchdog (the rest can be frames lost around it) - in the 0.2 s before it.
    An entry for repeated deadline misses is explained too when the machine starved both loops:
    every miss of the controller in the 30 ms before it a late wake-up with its own work under a
    tenth of a period, and the plant's loop waking late in the same span (measured in a CI run:
    16 late wake-ups of 1.3-5 ms in each loop in 20 ms, the controller's work 13-39 us).
    Returns dicts: t [s] (the event's t_sim), t_mono_ns (its header's stamp), cause (the
    controller's event just before: code, text), stall_ms (the longest gap found, 0 if none),
    starved (the second case) and explained."""
    ev = [e for e in log["UFM_EVENTS"] if e.node == "controller"]
    gaps = [(m.header.t_mono_ns, (m.skipped * m.period_ns + max(m.wakeup_latency_ns, 0)) * 1e-9)
            for ch in ("UFM_TIMING_CTRL", "UFM_TIMING_PLANT") for m in log.get(ch, [])]
    out = []
    for i, e in enumerate(ev):
        if e.code != EV_SAFE_ENTERED:
            continue
        cause = ev[i - 1] if i > 0 else None
        t = e.header.t_mono_ns
        stall = max((g for tm, g in gaps if t - 200_000_000 <= tm <= t + 1_000_000), default=0.0)
        span = lambda ch: [m for m in log.get(ch, []) if t - 30_000_000 <= m.header.t_mono_ns <= t + 1_000_000]  # noqa: E731
        ctrl = [m for m in span("UFM_TIMING_CTRL") if m.miss_cause != 0]
        starved = bool(cause and cause.code == EV_DEADLINE_MISS and ctrl
                       and all(m.miss_cause == MISS_WAKEUP and m.exec_ns < 0.1 * m.period_ns for m in ctrl)
                       and any(m.miss_cause == MISS_WAKEUP for m in span("UFM_TIMING_PLANT")))
        out.append({"t": e.header.t_sim, "t_mono_ns": t, "cause": (cause.code, cause.text) if cause else (0, ""),
                    "stall_ms": stall * 1e3, "starved": starved, "explained": stall >= 0.5 * watchdog or starved})
    return out


def tip_vibration(s: dict) -> np.ndarray:
    """The tip's deflection less its quasi-steady part (the plant's w_qs where the run has it,
    else w_tip less its 5 Hz low-pass: tools/vibration.py says why both)."""
    return s["w_tip"] - s["w_qs"] if "w_qs" in s else vibration(s["w_tip"], s["dt"])


def fast_mode_terms(config: str, build_dir: str, theta2=None) -> dict:
    """The boundary layer's first mode (build/tools/slow_terms): its left eigenvector l of
    N_qq K~ (unit, l[1] > 0, as the controller's fast_mode.c takes it), eps and its frequency, at
    the plant's start pose; with theta2 (a run's joint-2 angles) l per sample, as the controller
    takes it each step. The model depends on theta2 alone; l is interpolated between 9 angles
    spanning the run. Over the paper's circle l turns by about 0.3 degrees, which moves eta = l . q
    / eps^2 by 0.25 of its vibration's 2.7: measured in a fixed coordinate, that was error."""
    import subprocess

    def at(th):
        cmd = [str(pathlib.Path(build_dir) / "tools" / "slow_terms"), "--config", config]
        d = json.loads(subprocess.run(cmd + ([] if th is None else ["--theta", f"0,{float(th)!r}"]),
                                      capture_output=True, text=True, check=True).stdout)
        w, v = np.linalg.eig(np.array(d["N_qq_Ktilde"]).T)
        i = int(np.argmin(w.real))
        l = v[:, i].real / np.linalg.norm(v[:, i].real)
        return (l if l[1] > 0 else -l), d

    l, d = at(None)
    out = {"l": l, "eps": d["eps"], "hz": d["boundary_layer_hz"][0]}
    if theta2 is not None:
        grid = np.linspace(float(np.min(theta2)), float(np.max(theta2)), 9)
        ls = np.array([at(th)[0] for th in grid])
        per = np.stack([np.interp(theta2, grid, ls[:, j]) for j in (0, 1)])
        out["l"] = per / np.linalg.norm(per, axis=0)
    return out


def fast_observer(s: dict, terms: dict, t0: float = 0.3) -> dict:
    """The damping form's observer against the truth from t0 on: eta = l . q / eps^2 and its
    fast-time rate eta' = l . dq / eps (the series' z1h1, z2h1; l per sample where terms has it
    so), each error's RMS relative to the truth's RMS (eta about its mean, the part that
    vibrates), with the truth arrays."""
    l, eps = terms["l"], terms["eps"]
    eta = (l[0] * s["q1"] + l[1] * s["q2"]) / eps ** 2
    rate = (l[0] * s["dq1"] + l[1] * s["dq2"]) / eps
    w = s["t"] >= t0
    e_eta, e_rate = s["z1h1"] - eta, s["z2h1"] - rate
    return {"eta_err_rel": rms(e_eta[w]) / float(np.std(eta[w])), "rate_err_rel": rms(e_rate[w]) / rms(rate[w]),
            "eta_err": rms(e_eta[w]), "rate_err": rms(e_rate[w]), "rate_rms": rms(rate[w]), "t0": t0,
            "eta": eta, "rate": rate}


def impulse_metrics(s: dict, t_kick: float) -> dict:
    """The ring-down of the tip after a kick at t_kick (tools/vibration.py's ring_down), its noise
    floor the vibration's RMS over the 0.5 s before the kick."""
    v = tip_vibration(s)
    before = (s["t"] >= t_kick - 0.5) & (s["t"] < t_kick)
    floor = rms(v[before]) if np.any(before) else 0.0
    return ring_down(s["t"], v, t_kick, floor) | {"floor": floor, "t": t_kick}


def log_metrics(path, window_start: float = 0.3, duration: float = 2 * math.pi, impulse_t: float = -1.0) -> dict:
    """The metrics of one run: an LCM log, a tools/closedloop CSV or a tools/vstack run's folder."""
    p = pathlib.Path(path)
    log = None if p.suffix == ".csv" else read_log(vstack_logs(p) if p.is_dir() else str(p))
    s = series_csv(str(p)) if log is None else series(log)
    m = metrics(s, window_start, duration)
    if log is not None:
        m["seq_gaps"] = log["gaps"]
        m["channels_absent"] = log["absent"]
    if impulse_t >= 0:
        m["impulse"] = impulse_metrics(s, impulse_t)
    return m


def run_metrics(run_dir) -> dict:
    """A tools/run folder's metrics: its run.json's, or from its telemetry if the run left them out
    (--no-metrics); {} if it has neither."""
    d = pathlib.Path(run_dir)
    run = json.loads((d / "run.json").read_text()) if (d / "run.json").exists() else {}
    if "metrics" in run:
        return run["metrics"]
    return log_metrics(d / "telemetry.lcmlog") if (d / "telemetry.lcmlog").exists() else {}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("log", help="an LCM log, a CSV written by tools/closedloop, or a tools/vstack run's folder")
    ap.add_argument("--window-start", type=float, default=0.3)
    ap.add_argument("--duration", type=float, default=2 * math.pi)
    ap.add_argument("--json", help="write the metrics here as JSON")
    ap.add_argument("--impulse-t", type=float, default=-1.0,
                    help="the run's tip impulse time ([disturbance] impulse_t): add its ring-down")
    a = ap.parse_args()
    p = pathlib.Path(a.log)
    if p.is_dir() and not vstack_logs(p):
        print(f"analyze: no *.lcmlog in {a.log}", file=sys.stderr)
        return 2
    if not p.is_dir() and not p.is_file():
        print(f"analyze: no log file {a.log}", file=sys.stderr)
        return 2
    m = log_metrics(p, a.window_start, a.duration, a.impulse_t)
    text = json.dumps(m, indent=2)
    print(text)
    if a.json:
        pathlib.Path(a.json).write_text(text + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
