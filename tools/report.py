"""Builds the reproduction report from the runs of tools/demo: DIR/metrics.json in the shape the
reproduction issue asks for, DIR/report.md (our Table 2 beside the paper's, the reduction
percentages, the effort figures, the gains, plant and transport) and PNG figures like the paper's
figures 5-23.

    python tools/report.py DIR [--tuning FILE]   (DIR holds one run folder per law: DIR/runs/<LAW>/)

--tuning: the search record of tools/tune.py (default: config/tuning.json of this tree, if present);
it adds the "Tuning" section and the matched-effort check.
"""
import configparser
import json
import math
import pathlib
import sys

import numpy as np

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))
from analyze import metrics, read_log, series  # noqa: E402

LAWS = ["ANFSMC", "NFTSMC", "IFTSMC", "NFSMC"]
PAPER = {  # Table 2 of the paper (SPEC section 6); w_A in 1e-4 m
    "NFTSMC": (0.0034, 0.0036, 0.0025, 0.0065, 0.0070, 6.4960),
    "IFTSMC": (0.0039, 0.0028, 0.0021, 0.0075, 0.0078, 3.2186),
    "ANFSMC": (0.0020, 0.0023, 0.0014, 0.0044, 0.0046, 2.4819),
    "NFSMC": (0.0036, 0.0025, 0.0017, 0.0083, 0.0085, 5.8176),
}
KEYS = ["E_theta1", "E_theta2", "E_X", "E_Y", "E_XY", "w_A"]
COLORS = {"ANFSMC": "tab:red", "NFTSMC": "tab:blue", "IFTSMC": "tab:green", "NFSMC": "tab:purple"}


def figures(out: pathlib.Path, data: dict) -> list:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    made = []

    def save(fig, name):
        fig.tight_layout()
        fig.savefig(out / name, dpi=110)
        plt.close(fig)
        made.append(name)

    case1 = [l for l in ("ANFSMC", "NFTSMC", "IFTSMC") if l in data]
    case2 = [l for l in ("ANFSMC", "NFSMC") if l in data]
    for case, laws in (("case1", case1), ("case2", case2)):
        if not laws:
            continue
        s0 = data[laws[0]]
        # Joint tracking (figs. 5, 6, 19, 20) and errors (figs. 10, 11)
        for j in (1, 2):
            fig, ax = plt.subplots(2, 1, figsize=(8, 6), sharex=True)
            ax[0].plot(s0["t"], s0[f"th{j}_ref"], "k--", lw=1, label="reference")
            for law in laws:
                s = data[law]
                ax[0].plot(s["t"], s[f"th{j}"], color=COLORS[law], lw=1, label=law)
                ax[1].plot(s["t"], s[f"th{j}"] - s[f"th{j}_ref"], color=COLORS[law], lw=1, label=law)
            ax[0].set_ylabel(f"theta{j} [rad]")
            ax[1].set_ylabel(f"e_theta{j} [rad]")
            ax[1].set_xlabel("t [s]")
            ax[1].set_ylim(-0.05, 0.05)
            ax[0].legend(loc="best", fontsize=8)
            ax[0].set_title(f"Joint {j} tracking and error ({case})")
            for a in ax:
                a.grid(alpha=0.3)
            save(fig, f"{case}_joint{j}.png")
        # End effector X, Y and the path (figs. 7-9, 12, 13)
        fig, ax = plt.subplots(2, 2, figsize=(10, 6), sharex="col")
        for k, c in enumerate(("x", "y")):
            ax[0][k].plot(s0["t"], s0[f"{c}_ref"], "k--", lw=1, label="reference")
            for law in laws:
                s = data[law]
                ax[0][k].plot(s["t"], s[c], color=COLORS[law], lw=1, label=law)
                ax[1][k].plot(s["t"], s[c] - s[f"{c}_ref"], color=COLORS[law], lw=1, label=law)
            ax[0][k].set_ylabel(f"{c.upper()} [m]")
            ax[1][k].set_ylabel(f"e_{c.upper()} [m]")
            ax[1][k].set_xlabel("t [s]")
            ax[1][k].set_ylim(-0.05, 0.05)
        ax[0][0].legend(fontsize=8)
        for a in ax.ravel():
            a.grid(alpha=0.3)
        fig.suptitle(f"End-effector tracking in the carrier-fixed task frame ({case})")
        save(fig, f"{case}_end_effector.png")
        fig, ax = plt.subplots(figsize=(6, 5))
        ax.plot(s0["x_ref"], s0["y_ref"], "k--", lw=1, label="reference (eq. 80)")
        for law in laws:
            s = data[law]
            ax.plot(s["x"], s["y"], color=COLORS[law], lw=1, label=law)
        ax.set_xlabel("X [m]")
        ax.set_ylabel("Y [m]")
        ax.set_aspect("equal")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
        ax.set_title(f"End-effector path ({case})")
        save(fig, f"{case}_path.png")
        # First modal coordinate (figs. 14, 21) and torques (figs. 15, 16, 22, 23)
        fig, ax = plt.subplots(3, 1, figsize=(8, 8), sharex=True)
        for law in laws:
            s = data[law]
            ax[0].plot(s["t"], s["q1"], color=COLORS[law], lw=1, label=law)
            ax[1].plot(s["t"], s["tau1"], color=COLORS[law], lw=0.8, label=law)
            ax[2].plot(s["t"], s["tau2"], color=COLORS[law], lw=0.8, label=law)
        ax[0].set_ylabel("q1 [m]")
        ax[1].set_ylabel("tau1 [N m]")
        ax[2].set_ylabel("tau2 [N m]")
        ax[2].set_xlabel("t [s]")
        ax[0].legend(fontsize=8)
        for a in ax:
            a.grid(alpha=0.3)
        fig.suptitle(f"First modal coordinate and joint torques ({case})")
        save(fig, f"{case}_modes_torques.png")
    # Observer estimates (figs. 17, 18), ANFSMC
    if "ANFSMC" in data:
        s = data["ANFSMC"]
        fig, ax = plt.subplots(2, 2, figsize=(10, 6), sharex=True)
        for j in (1, 2):
            ax[0][j - 1].plot(s["t"], s[f"th{j}"], "k", lw=1, label=f"theta{j} (true)")
            ax[0][j - 1].plot(s["t"], s[f"x1h{j}"], "r--", lw=1, label="x1_hat")
            ax[1][j - 1].plot(s["t"], s[f"dth{j}"], "k", lw=1, label=f"dtheta{j} (true)")
            ax[1][j - 1].plot(s["t"], s[f"x2h{j}"], "r--", lw=1, label="x2_hat")
            ax[0][j - 1].set_ylabel(f"theta{j} [rad]")
            ax[1][j - 1].set_ylabel(f"dtheta{j} [rad/s]")
            ax[1][j - 1].set_xlabel("t [s]")
        for a in ax.ravel():
            a.grid(alpha=0.3)
            a.legend(fontsize=8)
        fig.suptitle("Slow HOSM observer (eq. 46), ANFSMC")
        save(fig, "observer_slow.png")
        fig, ax = plt.subplots(2, 1, figsize=(8, 6), sharex=True)
        ax[0].plot(s["t"], s["q1"], "k", lw=1, label="q1 (true)")
        ax[0].plot(s["t"], s["q1_meas"], "r--", lw=0.8, label="q1 from the strain gauges")
        if np.any(s["z1h1"] != 0) or np.any(s["z2h1"] != 0):
            ax[1].plot(s["t"], s["z1h1"], "b", lw=0.8, label="zeta1_hat, mode 1")
            ax[1].plot(s["t"], s["z2h1"], "g", lw=0.8, label="zeta2_hat, mode 1")
        else:
            # An all-zero trace would read as a perfect estimate; the observer simply did not run.
            ax[1].text(0.5, 0.5, "fast-subsystem law off ([fast] enabled = 0):\nno fast-observer estimates",
                       ha="center", va="center", transform=ax[1].transAxes)
        ax[0].set_ylabel("q1 [m]")
        ax[1].set_ylabel("fast observer (eq. 52)")
        ax[1].set_xlabel("t [s]")
        for a in ax:
            a.grid(alpha=0.3)
            if a.get_legend_handles_labels()[0]:
                a.legend(fontsize=8)
        fig.suptitle("Fast subsystem: measured mode and HOSM estimates, ANFSMC")
        save(fig, "observer_fast.png")
    return made


def _vals(v):
    return [float(x) for x in str(v).replace(",", " ").split()]


def effort_table(src: dict, margin: float, label: str) -> list:
    """Matched-effort check: each comparison law's effort relative to ANFSMC's, and whether ANFSMC is
    lowest on each paper metric (ratio ANFSMC / law in brackets). src: law -> metrics dict."""
    L = []
    if "ANFSMC" not in src:
        return L
    a = src["ANFSMC"]
    L.append(f"Matched-effort check ({label}); budget: each law's tau_peak and dtau_rms at most "
             f"{1 + margin:.2f} x ANFSMC's. 'yes' = ANFSMC lower on that metric (ratio ANFSMC / law).")
    L.append("")
    L.append("| law | tau_peak / ANFSMC | dtau_rms / ANFSMC | budget | " + " | ".join(KEYS) + " |")
    L.append("|---|---|---|---|" + "---|" * len(KEYS))
    worse = []
    for law in ("NFTSMC", "IFTSMC", "NFSMC"):
        if law not in src:
            continue
        m = src[law]
        rp, rd = m["tau_peak"] / a["tau_peak"], m["dtau_rms"] / a["dtau_rms"]
        ok = rp <= 1 + margin + 1e-9 and rd <= 1 + margin + 1e-9
        cells = []
        for k in KEYS:
            r = a[k] / m[k] if m[k] else float("nan")
            lower = a[k] < m[k]
            cells.append(f"{'yes' if lower else '**no**'} ({r:.2f})")
            if not lower:
                worse.append(f"{k} against {law} ({a[k]:.4g} vs {m[k]:.4g}, {100 * (a[k] / m[k] - 1):+.0f} %)")
        L.append(f"| {law} | {rp:.3f} | {rd:.3f} | {'pass' if ok else '**FAIL**'} | " + " | ".join(cells) + " |")
    L.append("")
    L.append("ANFSMC is lowest on every metric against every comparison law." if not worse else
             "ANFSMC is **not** lowest on: " + "; ".join(worse) + ".")
    L.append("")
    return L


def tuning_section(tuning, path, mets: dict, info: dict) -> list:
    L = ["## Tuning", ""]
    if tuning is None:
        L.append("No tuning record (config/tuning.json from tools/tune): the table compares the laws at the")
        L.append("configuration's gains, not at matched control effort.")
        L.append("")
        return L
    margin = float(tuning.get("effort_margin", 0.10))
    laws = tuning.get("laws", {})
    L.append(f"Record: `{path.name}` ({tuning.get('tool')}, {tuning.get('date_utc')}), plant **{tuning.get('model')}** "
             f"(closedloop, in process), window {tuning['window'][0]} .. {tuning['window'][1]:.4f} s, sensor-noise "
             f"seeds {tuning['seeds']}: {tuning.get('score')}.")
    L.append("")
    L.append("Protocol: ANFSMC is tuned first to its lowest E_XY (stable: a joint error below "
             f"{tuning['stability']['e_max_rad']} rad after {tuning['stability']['settle_s']} s on every seed); each "
             f"comparison law is then tuned to its lowest E_XY with tau_peak and dtau_rms at most {1 + margin:.2f} x "
             "ANFSMC's tuned values. NFTSMC and IFTSMC share ANFSMC's tuned observer [obs] and adaptive STA [sta] "
             "(case study 1) and search only their own surface; NFSMC uses ANFSMC's tuned equivalent law "
             "(surface and observer) and searches [nfsmc] (case study 2).")
    L.append("")
    meth = tuning.get("method", {})
    L.append("Search: " + "; ".join(meth.get("phases", [])) + f"; {meth.get('per_joint', '')}; {meth.get('rounding', '')}; "
             f"{meth.get('rng', '')}. {tuning.get('candidates')} candidates, {tuning.get('runs')} runs, "
             f"{tuning.get('wall_s')} s on {tuning.get('workers')} workers.")
    if tuning.get("budget"):
        b = tuning["budget"]
        L.append(f"Budget: tau_peak <= {b['tau_peak']:.1f} N m, dtau_rms <= {b['dtau_rms']:.2f} N m per step.")
    L.append("")
    L.append("| law | searched (range) | candidates | infeasible (over budget / unstable / failed / refused) | "
             "E_XY start -> tuned (mean) | dtau_rms start -> tuned | tuned set |")
    L.append("|---|---|---|---|---|---|---|")
    for law in LAWS:
        if law not in laws:
            continue
        d = laws[law]
        rng = ", ".join(f"{sp['name'].split('.')[1]} [{sp['lo']:g}, {sp['hi']:g}]{' log' if sp['kind'] == 'log' else ''}"
                        if sp["kind"] != "choice" else f"{sp['name'].split('.')[1]} {{" +
                        ", ".join(f"{c:.4g}" for c in sp["choices"]) + "}" for sp in d["space"])
        c = d["counts"]
        st, be = d["start"], d["best"]
        f = lambda r, k: f"{r['mean'][k]:.5f}" if "mean" in r else r["status"]  # noqa: E731
        g = lambda r, k: f"{r['mean'][k]:.2f}" if "mean" in r else r["status"]  # noqa: E731
        tuned = ", ".join(f"{n} = {v[0] if isinstance(v, list) else v:.4g}" for n, v in be["params"].items())
        flag = "" if be["status"] == "feasible" else f" (**{be['status']}**: not written)"
        L.append(f"| {law} | {rng} | {d['candidates']} | {d['infeasible']} ({c['over_budget']} / {c['unstable']} / "
                 f"{c['failed']} / {c['invalid']}) | {f(st, 'E_XY')} -> {f(be, 'E_XY')} | {g(st, 'dtau_rms')} -> "
                 f"{g(be, 'dtau_rms')} | {tuned}{flag} |")
    L.append("")
    # Do the runs of this report use the tuned values?
    mismatch = []
    for law, d in laws.items():
        if d["best"]["status"] != "feasible" or not info:
            continue  # not written into the configuration
        run_law = law if law in info else next(iter(info))
        cfg = info[run_law]["cfg"]
        for name, v in d["best"]["params"].items():
            sec, key = name.split(".", 1)
            if sec in cfg and key in cfg[sec]:
                want = v if isinstance(v, list) else [v]
                have = _vals(cfg[sec][key])
                if len(have) != len(want) or any(abs(h - w) > 1e-12 * max(1.0, abs(w)) for h, w in zip(have, want)):
                    mismatch.append(f"{name} ({run_law}'s run: {cfg[sec][key]}, tuned {v})")
    if mismatch:
        L.append("**The runs of this report do not use the tuned set:** " + "; ".join(sorted(set(mismatch))[:8]) + ".")
    else:
        L.append("The runs of this report use the tuned set (every tuned key of the record equals the run's configuration).")
    L.append("")
    rec = {law: d["best"]["mean"] for law, d in laws.items() if "mean" in d["best"]}
    L += effort_table(rec, margin, f"tuning record, mean over seeds {tuning['seeds']}")
    if mets:
        L += effort_table(mets, margin, "the runs of this report, two processes, the configuration's seed")
    return L


def pct(ours_a, ours_b):
    return 100.0 * (ours_b - ours_a) / ours_b if ours_b else float("nan")


def main() -> int:
    args = sys.argv[1:]
    tuning_path = pathlib.Path(__file__).resolve().parents[1] / "config" / "tuning.json"
    if len(args) == 3 and args[1] == "--tuning":
        tuning_path = pathlib.Path(args[2])
    elif len(args) != 1:
        print(__doc__)
        return 2
    out = pathlib.Path(args[0])
    runs = out / "runs"
    data, mets, info = {}, {}, {}
    for law in LAWS:
        log = runs / law / "telemetry.lcmlog"
        if not log.exists():
            continue
        cfg = configparser.ConfigParser(inline_comment_prefixes=(";",))
        cfg.read(runs / law / "config.ini")
        w0 = float(cfg["scenario"]["window_start"])
        dur = float(cfg["scenario"]["duration"])
        lg = read_log(str(log))
        s = series(lg)
        data[law] = s
        m = metrics(s, w0, dur)
        m["seq_gaps"] = lg["gaps"]
        m["safe_state_entered"] = sum(1 for e in lg["UFM_EVENTS"] if e.code == 3 and e.node == "controller")
        mets[law] = m
        run = json.loads((runs / law / "run.json").read_text()) if (runs / law / "run.json").exists() else {}
        info[law] = {"wall_s": run.get("wall_s"), "cfg": cfg}
    if not mets:
        print(f"report: no runs under {runs}", file=sys.stderr)
        return 2
    (out / "metrics.json").write_text(json.dumps({"controllers": mets}, indent=2) + "\n")
    figs = figures(out, data)

    cfg = next(iter(info.values()))["cfg"]
    L = ["# UFM-HIL reproduction of Huang et al. (2024), Table 2", ""]
    L.append(f"Plant: **{cfg['plant']['model']}** model, lockstep over the **{cfg['controller']['can']}** "
             f"CAN transport, {cfg['timing']['rate_hz']} Hz; metrics over t in "
             f"[{cfg['scenario']['window_start']}, {float(cfg['scenario']['duration']):.4f}] s (eqs. 87-88), "
             "end-effector in the carrier-fixed task frame, true (plant) values against the reference.")
    L.append("")
    L.append("| controller | source | E_theta1 (rad) | E_theta2 (rad) | E_X (m) | E_Y (m) | E_XY (m) | w_A (1e-4 m) |")
    L.append("|---|---|---|---|---|---|---|---|")
    for law in LAWS:
        p = PAPER[law]
        L.append(f"| {law} | paper | {p[0]:.4f} | {p[1]:.4f} | {p[2]:.4f} | {p[3]:.4f} | {p[4]:.4f} | {p[5]:.4f} |")
        if law in mets:
            m = mets[law]
            L.append(f"| {law} | **ours** | {m['E_theta1']:.4f} | {m['E_theta2']:.4f} | {m['E_X']:.4f} | "
                     f"{m['E_Y']:.4f} | {m['E_XY']:.4f} | {1e4 * m['w_A']:.4f} |")
    L.append("")
    L.append("## Control effort (whole run)")
    L.append("")
    L.append("| controller | tau_rms (N m) | tau_peak (N m) | dtau_rms (N m per step) | safe state | log gaps | wall (s) |")
    L.append("|---|---|---|---|---|---|---|")
    for law, m in mets.items():
        gaps = sum(m["seq_gaps"].values())
        L.append(f"| {law} | {m['tau_rms']:.1f} | {m['tau_peak']:.1f} | {m['dtau_rms']:.1f} | "
                 f"{m['safe_state_entered']} | {gaps} | {info[law]['wall_s']} |")
    L.append("")
    L.append("## Reductions the paper quotes, and ours")
    L.append("")
    L.append("| ANFSMC against | metric | paper | ours |")
    L.append("|---|---|---|---|")
    for other in ("NFTSMC", "IFTSMC", "NFSMC"):
        for k, idx, name in (("E_theta1", 0, "joint 1"), ("E_theta2", 1, "joint 2"), ("E_XY", 4, "end effector"),
                             ("w_A", 5, "flexible vibration")):
            paper = pct(PAPER["ANFSMC"][idx], PAPER[other][idx])
            ours = pct(mets["ANFSMC"][k], mets[other][k]) if "ANFSMC" in mets and other in mets else float("nan")
            L.append(f"| {other} | {name} | {paper:.2f} % | {ours:.2f} % |")
    L.append("")
    L.append("## Gains used")
    L.append("")
    for sec in ("ctl", "anfsmc", "nftsmc", "iftsmc", "nfsmc", "sta", "obs", "fast"):
        if sec in cfg:
            L.append(f"- [{sec}] " + ", ".join(f"{k} = {v}" for k, v in cfg[sec].items()))
    L.append("")
    tuning = json.loads(tuning_path.read_text()) if tuning_path.is_file() else None
    L += tuning_section(tuning, tuning_path, mets, info)
    L.append("## Figures")
    L.append("")
    for f in figs:
        L.append(f"![{f}]({f})")
    (out / "report.md").write_text("\n".join(L) + "\n")
    print(f"report: {out / 'report.md'}, {out / 'metrics.json'}, {len(figs)} figures")
    return 0


if __name__ == "__main__":
    sys.exit(main())
