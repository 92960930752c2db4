"""Closed loop in process against the plant's AMM model (no transport), the paper's scenario with
the configured gains: each of the four laws tracks the circle, its end-effector RMSE over
[0.3, 2 pi] s within 1.5x and its largest joint error after the reaching phase (t >= 1 s)
within 2x of the figures measured at the committed gains (MEASURED; the run is deterministic, so
the margins are for a change of gains or plant that keeps the law's quality, not for chance) -
on the paper's circle and on another (centre (-1.6, 0.4) m, radius 0.3 m, 1.5 rad/s). And the
fast-subsystem law on each plant: with it ANFSMC's w_vib at most 0.5x and E_XY at most 1.1x the
run without it (issue #16's bar; measured AMM 0.34x and 1.04x, Bullet 0.38x and 1.04x). And
issue #18's bar on a plant the controller does not know: the Bullet plant's tip mass 1.5x
nominal ([truth] m_tip = 3 kg), ANFSMC's E_XY at most 0.0046 m (measured 0.0032 m).

    check_closed_loop.py CLOSEDLOOP_BIN CONFIG OUT_DIR
"""
import pathlib
import subprocess
import sys

import numpy as np

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[2] / "tools"))
from analyze import metrics, series_csv  # noqa: E402
from checks import report  # noqa: E402
from ini_set import ini_set  # noqa: E402


# circle -> law -> (E_XY [m], max |e| after 1 s [rad]) measured at 0150e34's gains with the fast
# law of e0cf1c6
MEASURED = {
    "paper": {"ANFSMC": (0.0030, 0.0033), "NFTSMC": (0.0146, 0.0073), "IFTSMC": (0.0023, 0.0036),
              "NFSMC": (0.0023, 0.0034)},
    "other": {"ANFSMC": (0.0022, 0.0033), "NFTSMC": (0.0145, 0.0076), "IFTSMC": (0.0026, 0.0035),
              "NFSMC": (0.0021, 0.0036)},
}
OTHER_CIRCLE = {("scenario", "circle_x"): -1.6, ("scenario", "circle_y"): 0.4, ("scenario", "circle_r"): 0.3,
                ("scenario", "circle_rate"): 1.5}
E_XY_MARGIN, E_LATE_MARGIN = 1.5, 2.0
W_VIB_FAST, E_XY_FAST = 0.5, 1.1


def run(exe, config, out, name, *args):
    """One closedloop run: (its series, the failure to report or "")."""
    csv = out / f"{name}.csv"
    r = subprocess.run([exe, "--config", str(config), *args, "--out", str(csv)], capture_output=True, text=True)
    return (series_csv(str(csv)), "") if r.returncode == 0 else (None, r.stderr.strip()[-200:])


def main() -> int:
    exe, config, out = sys.argv[1], sys.argv[2], pathlib.Path(sys.argv[3])
    out.mkdir(parents=True, exist_ok=True)
    other = out / "other_circle.ini"
    other.write_text(ini_set(pathlib.Path(config).read_text(), OTHER_CIRCLE))
    checks = []
    for circle, cfg in (("paper", config), ("other", other)):
        for law in ("ANFSMC", "NFTSMC", "IFTSMC", "NFSMC"):
            tag = f"{circle} circle, {law}"
            s, err = run(exe, cfg, out, f"{circle}_{law}", "--model", "amm", "--law", law)
            checks.append((f"{tag}: closedloop exits 0 {err}", s is not None))
            if s is None:
                continue
            m = metrics(s, 0.3, 2 * np.pi)
            late = s["t"] >= 1.0
            e_late = float(max(np.abs(s["th1"] - s["th1_ref"])[late].max(),
                               np.abs(s["th2"] - s["th2_ref"])[late].max()))
            print(f"{tag}: E_theta {m['E_theta1']:.4f}/{m['E_theta2']:.4f} rad, E_XY {m['E_XY']:.4f} m, "
                  f"w_A {m['w_A']:.2e} m, tau_peak {m['tau_peak']:.0f} N m, dtau_rms {m['dtau_rms']:.1f} N m, "
                  f"max |e| after 1 s {e_late:.4f} rad")
            checks.append((f"{tag}: finite", m["finite"]))
            checks.append((f"{tag}: reaches 2 pi (t_end {m['t_end']:.3f})", m["t_end"] > 6.2))
            exy, el = MEASURED[circle][law]
            checks.append((f"{tag}: joint error after 1 s {e_late:.4f} rad within {E_LATE_MARGIN}x {el}",
                           e_late <= E_LATE_MARGIN * el))
            checks.append((f"{tag}: E_XY {m['E_XY']:.4f} m within {E_XY_MARGIN}x {exy}", m["E_XY"] <= E_XY_MARGIN * exy))
    for model in ("amm", "bullet"):
        on, e1 = run(exe, config, out, f"fast_on_{model}", "--model", model)
        off, e2 = run(exe, config, out, f"fast_off_{model}", "--model", model, "--set", "fast.enabled=0")
        checks.append((f"{model}: ANFSMC runs with and without its fast law {e1} {e2}", on is not None and off is not None))
        if on is None or off is None:
            continue
        m1, m0 = metrics(on, 0.3, 2 * np.pi), metrics(off, 0.3, 2 * np.pi)
        rv, rx = m1["w_vib"] / m0["w_vib"], m1["E_XY"] / m0["E_XY"]
        checks.append((f"{model}: the fast law takes w_vib to {rv:.2f}x (at most {W_VIB_FAST}x: {m1['w_vib']:.2e} "
                       f"against {m0['w_vib']:.2e} m)", rv <= W_VIB_FAST))
        checks.append((f"{model}: ... at E_XY {rx:.3f}x (at most {E_XY_FAST}x)", rx <= E_XY_FAST))
    heavy = out / "heavy_tip.ini"
    heavy.write_text(ini_set(pathlib.Path(config).read_text(), {("truth", "m_tip"): 3.0}))
    s, err = run(exe, heavy, out, "heavy_tip", "--model", "bullet")
    checks.append((f"tip mass 1.5x: closedloop exits 0 {err}", s is not None))
    if s is not None:
        m = metrics(s, 0.3, 2 * np.pi)
        checks.append((f"tip mass 1.5x (unknown to the controller): ANFSMC E_XY {m['E_XY']:.4f} m at most 0.0046 m",
                       m["finite"] and m["E_XY"] <= 0.0046))
    return report(checks)


if __name__ == "__main__":
    sys.exit(main())
