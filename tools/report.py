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
import subprocess
import sys

import numpy as np

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))
from analyze import fast_mode_terms, fast_observer, impulse_metrics, metrics, read_log, series, tip_vibration  # noqa: E402

LAWS = ["ANFSMC", "NFTSMC", "IFTSMC", "NFSMC"]
PAPER = {  # Table 2 of the paper (SPEC section 6); w_A in 1e-4 m
    "NFTSMC": (0.0034, 0.0036, 0.0025, 0.0065, 0.0070, 6.4960),
    "IFTSMC": (0.0039, 0.0028, 0.0021, 0.0075, 0.0078, 3.2186),
    "ANFSMC": (0.0020, 0.0023, 0.0014, 0.0044, 0.0046, 2.4819),
    "NFSMC": (0.0036, 0.0025, 0.0017, 0.0083, 0.0085, 5.8176),
}
KEYS = ["E_theta1", "E_theta2", "E_X", "E_Y", "E_XY", "w_A"]
COLORS = {"ANFSMC": "tab:red", "NFTSMC": "tab:blue", "IFTSMC": "tab:green", "NFSMC": "tab:purple"}


def figures(out: pathlib.Path, data: dict, extra: dict) -> list:
    """The paper's figures from the four laws' runs (data), and the vibration ones from extra:
    "fo" the fast observer against the truth (analyze.fast_observer), "fast_off" ANFSMC's run
    without its fast law, "impulse" the kicked runs by name."""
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
        fig, ax = plt.subplots(3, 1, figsize=(8, 8), sharex=True)
        ax[0].plot(s["t"], s["q1"], "k", lw=1, label="q1 (true)")
        ax[0].plot(s["t"], s["q1_meas"], "r--", lw=0.8, label="q1 from the strain gauges")
        fo = extra.get("fo")
        if fo is not None:
            # Fig. 18: the boundary layer's first mode, eta = l . q / eps^2, and its fast-time rate
            ax[1].plot(s["t"], fo["eta"], "k", lw=0.8, label="eta (true)")
            ax[1].plot(s["t"], s["z1h1"], "r--", lw=0.8, label=f"eta_hat (error {100 * fo['eta_err_rel']:.0f} %)")
            ax[2].plot(s["t"], fo["rate"], "k", lw=0.8, label="eta' (true)")
            ax[2].plot(s["t"], s["z2h1"], "r--", lw=0.8, label=f"eta'_hat (error {100 * fo['rate_err_rel']:.0f} %)")
        else:
            # An all-zero trace would read as a perfect estimate; the observer simply did not run.
            for a in ax[1:]:
                a.text(0.5, 0.5, "ANFSMC ran without its fast law ([fast] enabled, laws):\nno fast-observer estimates",
                       ha="center", va="center", transform=a.transAxes)
        ax[0].set_ylabel("q1 [m]")
        ax[1].set_ylabel("eta [-]")
        ax[2].set_ylabel("eta' [1/t_eps]")
        ax[2].set_xlabel("t [s]")
        for a in ax:
            a.grid(alpha=0.3)
            if a.get_legend_handles_labels()[0]:
                a.legend(fontsize=8, loc="upper right")
        fig.suptitle("Fast subsystem (Fig. 18): the first boundary-layer mode and its observer, ANFSMC")
        save(fig, "observer_fast.png")
    # The vibration the fast law is for: w_tip - w_qs (analyze.tip_vibration), and after a kick
    vib = [(law, data[law], COLORS[law]) for law in ("ANFSMC", "NFSMC") if law in data]
    if extra.get("fast_off") is not None:
        vib.insert(1, ("ANFSMC, fast law off", extra["fast_off"], "tab:orange"))
    kicks = extra.get("impulse", {})
    if vib:
        fig, ax = plt.subplots(2 if kicks else 1, 1, figsize=(8, 7 if kicks else 4), squeeze=False)
        t0 = extra.get("window_start", 0.0)
        for name, s, c in vib:
            w = s["t"] >= t0
            ax[0][0].plot(s["t"][w], 1e3 * tip_vibration(s)[w], color=c, lw=0.6, label=name)
        ax[0][0].set_xlabel("t [s]")
        ax[0][0].set_ylabel("w_tip - w_qs [mm]")
        ax[0][0].set_title(f"Tip vibration about the quasi-steady deflection, from the metrics' window start {t0} s")
        for (name, s), c in zip(kicks.items(), ("tab:red", "tab:orange")):
            t_k = extra["impulse_t"]
            w = (s["t"] >= t_k - 0.01) & (s["t"] <= t_k + 0.1)
            ax[1][0].plot(s["t"][w], 1e3 * tip_vibration(s)[w], color=c, lw=0.8, label=name)
        if kicks:
            ax[1][0].set_xlabel("t [s]")
            ax[1][0].set_ylabel("w_tip - w_qs [mm]")
            ax[1][0].set_title(f"After a tip impulse at t = {extra['impulse_t']} s")
        for a in ax.ravel():
            a.grid(alpha=0.3)
            a.legend(fontsize=8)
        save(fig, "vibration.png")
    # Figs. 24-25: the strain along link 2 at t = 0.1 s and 2.4 s, NFSMC beside ANFSMC, from the
    # truth's modal coordinates and the model's shapes (tools/mode_shapes)
    sh = extra.get("shapes")
    pair = [law for law in ("NFSMC", "ANFSMC") if law in data]
    if sh is not None and pair:
        x, per_q = np.array(sh["x"]), np.array(sh["strain_per_q"])
        for fig_no, t_at in ((24, 0.1), (25, 2.4)):
            strains = {}
            for law in pair:
                s = data[law]
                k = int(np.argmin(np.abs(s["t"] - t_at)))
                strains[law] = 1e6 * (per_q[0] * s["q1"][k] + per_q[1] * s["q2"][k])
            vmax = max(float(np.max(np.abs(v))) for v in strains.values())
            fig, ax = plt.subplots(len(pair) + 1, 1, figsize=(8, 2.4 + 1.4 * len(pair)), layout="constrained")
            for a, law in zip(ax, pair):
                im = a.imshow(strains[law][None, :], aspect="auto", cmap="coolwarm", vmin=-vmax, vmax=vmax,
                              extent=(0.0, float(x[-1]), 0.0, 1.0))
                a.set_yticks([])
                a.set_title(f"{law}, t = {t_at} s", fontsize=9)
                ax[-1].plot(x, strains[law], color=COLORS[law], lw=1.2, label=law)
            fig.colorbar(im, ax=list(ax[:-1]), label="surface strain [microstrain]")
            ax[-1].set_xlabel("x along link 2 [m]")
            ax[-1].set_ylabel("strain [1e-6]")
            ax[-1].grid(alpha=0.3)
            ax[-1].legend(fontsize=8)
            fig.suptitle(f"Fig. {fig_no}: strain of the flexible link at t = {t_at} s (truth)")
            fig.savefig(out / f"strain_t{t_at}.png", dpi=110)
            plt.close(fig)
            made.append(f"strain_t{t_at}.png")
    return made


VARIANTS = ["ANFSMC_fast_off", "impulse_ANFSMC", "impulse_ANFSMC_fast_off"]  # tools/demo's other runs


def load_run(d: pathlib.Path):
    """(series, metrics, info) of one run folder, None if it has no log."""
    log = d / "telemetry.lcmlog"
    if not log.exists():
        return None
    cfg = configparser.ConfigParser(inline_comment_prefixes=(";",))
    cfg.read(d / "config.ini")
    lg = read_log(str(log))
    s = series(lg)
    m = metrics(s, float(cfg["scenario"]["window_start"]), float(cfg["scenario"]["duration"]))
    m["seq_gaps"] = lg["gaps"]
    m["safe_state_entered"] = sum(1 for e in lg["UFM_EVENTS"] if e.code == 3 and e.node == "controller")
    run = json.loads((d / "run.json").read_text()) if (d / "run.json").exists() else {}
    fast = any(c.fast_enabled for c in lg["UFM_CTRL_STATE"])  # what the controller applied
    return s, m, {"wall_s": run.get("wall_s"), "cfg": cfg, "dir": d, "fast": fast,
                  "departures": run.get("plant_departures", "none")}


def vibration_results(loaded: dict, info: dict) -> tuple:
    """What the fast law does, from the demo's runs: ANFSMC with and without it, the ring-down of
    the kick with and without it, and its observer against the truth. (figure data, metrics)"""
    extra, vib = {"impulse": {}}, {}
    build = pathlib.Path(__file__).resolve().parents[1] / "build"
    first = next(iter(info.values()))
    try:
        extra["shapes"] = json.loads(subprocess.run(
            [str(build / "tools" / "mode_shapes"), "--config", str(first["dir"] / "config.ini")],
            capture_output=True, text=True, check=True).stdout)
    except (OSError, subprocess.CalledProcessError) as e:
        print(f"report: no mode shapes for figs. 24-25 ({e})", file=sys.stderr)
    extra["window_start"] = float(next(iter(info.values()))["cfg"]["scenario"]["window_start"])
    if "ANFSMC_fast_off" in loaded:
        extra["fast_off"] = loaded["ANFSMC_fast_off"][0]
        vib["fast_off"] = loaded["ANFSMC_fast_off"][1]
    kicks = {}
    for name, label in (("impulse_ANFSMC", ""), ("impulse_ANFSMC_fast_off", "_fast_off")):
        if name in loaded:
            s, m, inf = loaded[name]
            t_k = float(inf["cfg"]["disturbance"]["impulse_t"])
            kicks[label] = (impulse_metrics(s, t_k), m["safe_state_entered"])
            extra["impulse"]["ANFSMC" + (", fast law off" if label else "")] = s
            extra["impulse_t"] = t_k
    if kicks:
        vib["impulse"] = {}
        for label, (r, safe) in kicks.items():
            vib["impulse"].update({f"zeta_eff{label}": r["zeta_eff"], f"settle_s{label}": r["settle_s"],
                                   f"zeta_method{label}": r["zeta_method"], f"peak{label}": r["peak"],
                                   f"f_d{label}": r["f_d"], f"safe_state_entered{label}": safe})
        vib["impulse"]["t"] = extra["impulse_t"]
    if "ANFSMC" in loaded and loaded["ANFSMC"][2]["fast"]:
        d = loaded["ANFSMC"][2]["dir"]
        s = loaded["ANFSMC"][0]  # l at the encoders' theta2, as the controller evaluated its model
        fo = fast_observer(s, fast_mode_terms(str(d / "config.ini"), str(build), s["th2_meas"]))
        extra["fo"] = fo
        vib["fast_observer"] = {k: v for k, v in fo.items() if k not in ("eta", "rate")}
    return extra, vib


def vibration_section(mets: dict, vib: dict) -> list:
    """report.md's account of the fast subsystem: which laws run with it, the vibration about the
    quasi-steady deflection (w_vib) beside w_A of eq. (88), ANFSMC without it, the kick."""
    L = ["## Vibration suppression (the fast subsystem)", "",
         "w_A is eq. (88)'s RMS tip deflection (the wet static sag dominates it); w_vib is the RMS of the "
         "tip deflection about its quasi-steady part (the plant's w_qs: the deflection the joint state, "
         "torque and carrier hold the beam in), the vibration the fast law is for. The fast law's torque "
         "is part of each law's effort (tau, dtau_rms).", "",
         "| run | fast law | E_XY (m) | w_A (m) | w_vib (m) | dtau_rms (N m per step) | safe state |",
         "|---|---|---|---|---|---|---|"]
    rows = [(law, m) for law, m in mets.items()]
    if "fast_off" in vib:
        rows.insert(1, ("ANFSMC, fast law off", vib["fast_off"] | {"fast_law": False}))
    for name, m in rows:
        L.append(f"| {name} | {'on' if m.get('fast_law') else 'off'} | {m['E_XY']:.3e} | {m['w_A']:.3e} | "
                 f"{m['w_vib']:.3e} | {m['dtau_rms']:.1f} | {m['safe_state_entered']} |")
    L.append("")
    a, off, nf = mets.get("ANFSMC"), vib.get("fast_off"), mets.get("NFSMC")
    if a and off:
        L.append(f"ANFSMC with its fast law against without: w_vib {a['w_vib'] / off['w_vib']:.2f}x, "
                 f"E_XY {a['E_XY'] / off['E_XY']:.3f}x, dtau_rms {a['dtau_rms'] / off['dtau_rms']:.2f}x.")
    if a and nf:
        L.append(f"ANFSMC against NFSMC: w_vib {100 * (1 - a['w_vib'] / nf['w_vib']):.0f} % less (the paper: 57 % "
                 f"less w_A), at dtau_rms {a['dtau_rms']:.1f} against {nf['dtau_rms']:.1f} N m per step and "
                 f"tau_peak {a['tau_peak']:.0f} against {nf['tau_peak']:.0f} N m; w_A "
                 f"{100 * (1 - a['w_A'] / nf['w_A']):.1f} % less.")
    fo = vib.get("fast_observer")
    if fo:
        L.append(f"The fast observer (Fig. 18), from t = {fo['t0']} s: eta within {100 * fo['eta_err_rel']:.0f} % "
                 f"of its vibration's RMS, its rate eta' within {100 * fo['rate_err_rel']:.0f} % (RMS "
                 f"{fo['rate_err']:.3f} of {fo['rate_rms']:.3f}, fast time).")
    imp = vib.get("impulse")
    if imp:
        L += ["", f"A tip impulse at t = {imp['t']} s ([disturbance], unknown to the controller): the ring-down "
              "of w_tip - w_qs (tools/vibration.py).", "",
              "| ANFSMC | zeta_eff | from | ring (Hz) | peak (m) | settles to 10 % in (s) | safe state |",
              "|---|---|---|---|---|---|---|"]
        for label, name in (("", "fast law on"), ("_fast_off", "fast law off")):
            if f"peak{label}" not in imp:
                continue
            z, f_d, st = imp[f"zeta_eff{label}"], imp[f"f_d{label}"], imp[f"settle_s{label}"]
            L.append(f"| {name} | {'-' if z is None else f'{z:.3f}'} | {imp[f'zeta_method{label}'] or '-'} | "
                     f"{'-' if f_d is None else f'{f_d:.1f}'} | {imp[f'peak{label}']:.2e} | "
                     f"{'-' if st is None else f'{st:.3f}'} | {imp[f'safe_state_entered{label}']} |")
    L.append("")
    return L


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
    fam = tuning.get("family") or {}
    if fam.get("spec"):
        L.append("")
        L.append(f"Training family: `{fam['spec']}`, {fam['plants']} plants the controller does not know "
                 "([truth] departures); ANFSMC searched: " + ", ".join(tuning.get("anfsmc_params") or ["all"]) + ".")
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
    loaded = {name: load_run(runs / name) for name in LAWS + VARIANTS}
    loaded = {k: v for k, v in loaded.items() if v is not None}
    data = {law: loaded[law][0] for law in LAWS if law in loaded}
    mets = {law: loaded[law][1] for law in LAWS if law in loaded}
    info = {law: loaded[law][2] for law in LAWS if law in loaded}
    if not mets:
        print(f"report: no runs under {runs}", file=sys.stderr)
        return 2
    for law in mets:
        mets[law]["fast_law"] = info[law]["fast"]
    extra, vib = vibration_results(loaded, info)
    doc = {"controllers": mets}
    if "fast_off" in vib:
        mets["ANFSMC"]["fast_off"] = vib["fast_off"]
    if "impulse" in vib:
        doc["impulse"] = vib["impulse"]
    if "fast_observer" in vib:
        doc["fast_observer"] = vib["fast_observer"]
    (out / "metrics.json").write_text(json.dumps(doc, indent=2) + "\n")
    figs = figures(out, data, extra)

    cfg = next(iter(info.values()))["cfg"]
    L = ["# UFM-HIL reproduction of Huang et al. (2024), Table 2", ""]
    L.append(f"Plant: **{cfg['plant']['model']}** model, lockstep over the **{cfg['controller']['can']}** "
             f"CAN transport, {cfg['timing']['rate_hz']} Hz; metrics over t in "
             f"[{cfg['scenario']['window_start']}, {float(cfg['scenario']['duration']):.4f}] s (eqs. 87-88), "
             "end-effector in the carrier-fixed task frame, true (plant) values against the reference.")
    deps = sorted({inf["departures"] for inf in info.values()})
    L.append("")
    L.append("The plant is the controller's nominal model ([truth] empty)." if deps == ["none"] else
             "The plant departs from the controller's model ([truth]): " +
             "; ".join(f"{', '.join(n for n, inf in info.items() if inf['departures'] == d)}: {d}" for d in deps) + ".")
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
    L += vibration_section(mets, vib)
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
