"""Closed loop in process against the plant's AMM model (no transport), the paper's scenario with
the configured gains: each of the four laws tracks the circle, its end-effector RMSE over
[0.3, 2 pi] s within 1.5x and its largest joint error after the reaching phase (t >= 1 s)
within 2x of the figures measured at the committed gains (MEASURED; the run is deterministic, so
the margins are for a change of gains or plant that keeps the law's quality, not for chance).

    check_closed_loop.py CLOSEDLOOP_BIN CONFIG OUT_DIR
"""
import pathlib
import subprocess
import sys

import numpy as np

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[2] / "tools"))
from analyze import metrics, series_csv  # noqa: E402
from checks import report  # noqa: E402


# law: (E_XY [m], max |e| after 1 s [rad]) measured at 0150e34's gains with the fast law of e0cf1c6
MEASURED = {"ANFSMC": (0.0030, 0.0033), "NFTSMC": (0.0146, 0.0073), "IFTSMC": (0.0023, 0.0036),
            "NFSMC": (0.0023, 0.0034)}
E_XY_MARGIN, E_LATE_MARGIN = 1.5, 2.0


def main() -> int:
    exe, config, out = sys.argv[1], sys.argv[2], pathlib.Path(sys.argv[3])
    out.mkdir(parents=True, exist_ok=True)
    checks = []
    for law in ("ANFSMC", "NFTSMC", "IFTSMC", "NFSMC"):
        csv = out / f"{law}.csv"
        r = subprocess.run([exe, "--config", config, "--model", "amm", "--law", law, "--out", str(csv)],
                           capture_output=True, text=True)
        checks.append((f"{law}: closedloop exits 0 {r.stderr.strip()[-200:]}", r.returncode == 0))
        if r.returncode != 0:
            continue
        s = series_csv(str(csv))
        m = metrics(s, 0.3, 2 * np.pi)
        late = s["t"] >= 1.0
        e_late = float(max(np.abs(s["th1"] - s["th1_ref"])[late].max(), np.abs(s["th2"] - s["th2_ref"])[late].max()))
        print(f"{law}: E_theta {m['E_theta1']:.4f}/{m['E_theta2']:.4f} rad, E_XY {m['E_XY']:.4f} m, "
              f"w_A {m['w_A']:.2e} m, tau_peak {m['tau_peak']:.0f} N m, dtau_rms {m['dtau_rms']:.1f} N m, "
              f"max |e| after 1 s {e_late:.4f} rad")
        checks.append((f"{law}: finite", m["finite"]))
        checks.append((f"{law}: reaches 2 pi (t_end {m['t_end']:.3f})", m["t_end"] > 6.2))
        exy, el = MEASURED[law]
        checks.append((f"{law}: joint error after 1 s {e_late:.4f} rad within {E_LATE_MARGIN}x {el}",
                       e_late <= E_LATE_MARGIN * el))
        checks.append((f"{law}: E_XY {m['E_XY']:.4f} m within {E_XY_MARGIN}x {exy}", m["E_XY"] <= E_XY_MARGIN * exy))
    return report(checks)


if __name__ == "__main__":
    sys.exit(main())
