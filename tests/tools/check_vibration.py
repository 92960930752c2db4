"""The vibration metrics of tools/vibration.py on signals whose answers are known: a damped
sinusoid of stated damping ratio and frequency, riding on a slow trend with sensor-sized noise,
kicked at a stated time. Stated: zeta_eff within 3 % of the true ratio (0.02, 0.1 at 27.2 and
125 Hz) and the damped frequency within 1 %; at zeta 0.3 within 5 % and 7 %, since a ring that
short reaches down to the 5 Hz that split the quasi-static part off; at zeta 0.6 (125 Hz: too
damped for the fit, the first half-cycle's decrement, whose second extreme the 5 Hz split bends
too) within 10 % and 15 %; settle_s within one half-period of the analytic time to 10 % of the
peak; w_vib within 2 % of the sinusoid's own RMS (5 % at zeta 0.3); and no ring-down found in a
signal that has none.    check_vibration.py"""
import pathlib
import sys

import numpy as np

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[2] / "tools"))
from checks import report  # noqa: E402
from vibration import ring_down, vibration  # noqa: E402

DT = 1e-3


def kicked(zeta: float, f_n: float, t_kick: float = 3.0, amp: float = 3e-3, noise: float = 2e-6, seed: int = 1):
    t = np.arange(0.0, 6.283, DT)
    rng = np.random.default_rng(seed)
    w_n = 2 * np.pi * f_n
    w_d = w_n * np.sqrt(1 - zeta**2)
    tk = np.clip(t - t_kick, 0.0, None)
    ring = np.where(t >= t_kick, amp * np.exp(-zeta * w_n * tk) * np.sin(w_d * tk), 0.0)
    trend = -3.3e-4 + 4e-5 * np.sin(1.0 * t)
    return t, trend + ring + noise * rng.standard_normal(len(t)), ring


def main() -> int:
    checks = []
    for zeta, f_n in ((0.02, 27.2), (0.1, 27.2), (0.3, 27.2), (0.1, 125.0), (0.6, 125.0)):
        t, w, ring = kicked(zeta, f_n)
        v = vibration(w, DT)
        floor = float(np.sqrt(np.mean(v[(t > 1.0) & (t < 2.9)] ** 2)))
        r = ring_down(t, v, 3.0, floor)
        f_d = f_n * np.sqrt(1 - zeta**2)
        # |ring| falls below 10 % of its peak for good when its envelope does, give or take a half-period
        peak_t = np.arctan(np.sqrt(1 - zeta**2) / zeta) / (2 * np.pi * f_d)
        env_peak = np.exp(-zeta * 2 * np.pi * f_n * peak_t) * np.sin(2 * np.pi * f_d * peak_t)
        t_settle = np.log(1.0 / (0.1 * env_peak)) / (zeta * 2 * np.pi * f_n)
        print(f"zeta {zeta}, f_n {f_n} Hz: found zeta_eff {r['zeta_eff']} ({r['zeta_method']}), f_d {r['f_d']} (true {f_d:.3f}), "
              f"settle {r['settle_s']} s (envelope {t_settle:.4f} s), {r['n_half_cycles']} half-cycles, floor {floor:.2e}")
        tol_z, tol_f = {0.3: (0.05, 0.07), 0.6: (0.10, 0.15)}.get(zeta, (0.03, 0.01))
        checks.append((f"zeta {zeta} at {f_n} Hz: zeta_eff {r['zeta_eff']} within {tol_z:.0%}",
                       r["zeta_eff"] is not None and abs(r["zeta_eff"] - zeta) <= tol_z * zeta))
        checks.append((f"zeta {zeta} at {f_n} Hz: f_d {r['f_d']} within {tol_f:.0%} of {f_d:.3f}",
                       r["f_d"] is not None and abs(r["f_d"] - f_d) <= tol_f * f_d))
        checks.append((f"zeta {zeta} at {f_n} Hz: settle_s {r['settle_s']} within a half-period of {t_settle:.4f}",
                       abs(r["settle_s"] - t_settle) <= 0.5 / f_d))
        win = t >= 0.3
        w_vib, true_rms = float(np.sqrt(np.mean(v[win] ** 2))), float(np.sqrt(np.mean(ring[win] ** 2)))
        tol = 0.05 if zeta >= 0.3 else 0.02
        checks.append((f"zeta {zeta} at {f_n} Hz: w_vib {w_vib:.3e} within {tol:.0%} of the ring's RMS {true_rms:.3e}",
                       abs(w_vib - true_rms) <= tol * true_rms))
    t, w, _ = kicked(0.1, 27.2, amp=0.0)
    v = vibration(w, DT)
    r = ring_down(t, v, 3.0, float(np.sqrt(np.mean(v[(t > 1.0) & (t < 2.9)] ** 2))))
    checks.append((f"no kick: no damping ratio found ({r['zeta_eff']}, {r['n_half_cycles']} half-cycles)",
                   r["zeta_eff"] is None))
    return report(checks)


if __name__ == "__main__":
    sys.exit(main())
