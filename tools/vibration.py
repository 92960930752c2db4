"""The tip's vibration, from the plant's truth: where it is (RMS by frequency band), how much of
it there is over the paper's window (w_vib), and how a kick rings down (zeta_eff, settle_s).

w_vib is the RMS of the tip deflection w_tip less its quasi-steady part w_qs, which the plant
computes for the truth's joint state, applied torque and carrier from the AMM model (eq. 33: the
deflection at which the flexible coordinates would not accelerate): what is left is the boundary
layer, the fast subsystem's own motion. w_vib_lp is the RMS of w_tip less its zero-phase low-pass
at 5 Hz (4th-order Butterworth, forward and backward; well below the modes, 27.2 Hz clamped and
125 Hz in the boundary layer, tools/slow_terms; well above the scenario's motion at 1 rad/s): it
also counts the deflection that follows the torque quasi-statically between 5 Hz and the mode,
which no fast law can take out (docs/fast-subsystem.md). w_A of eq. (88) is the RMS of w_tip
itself, which the wet static sag dominates.

    python tools/vibration.py RUN.csv|LOG... [--window-start 0.3] [--bands 0,8,20,35,100,500]
"""
import argparse
import pathlib
import sys

import numpy as np

QUASI_STATIC_HZ = 5.0
HOLD_S = 0.1  # a ring has ended when |v| stays below its threshold this long


def quasi_static(w: np.ndarray, dt: float, fc: float = QUASI_STATIC_HZ) -> np.ndarray:
    """w through a zero-phase 4th-order Butterworth low-pass at fc [Hz]."""
    from scipy.signal import butter, sosfiltfilt

    return sosfiltfilt(butter(4, fc, fs=1.0 / dt, output="sos"), w)


def vibration(w: np.ndarray, dt: float) -> np.ndarray:
    """The dynamic part of a deflection history: w less its quasi-static part."""
    return w - quasi_static(w, dt)


def band_rms(x: np.ndarray, dt: float, edges: list) -> list:
    """RMS of x (mean removed) in each band [edges[i], edges[i+1]) Hz: the window's FFT with the
    other bins zeroed, transformed back (the bands split the variance)."""
    spec = np.fft.rfft(x - np.mean(x))
    f = np.fft.rfftfreq(len(x), dt)
    out = []
    for lo, hi in zip(edges[:-1], edges[1:]):
        part = np.where((f >= lo) & (f < hi), spec, 0.0)
        out.append(float(np.sqrt(np.mean(np.fft.irfft(part, len(x)) ** 2))))
    return out


def _last_above_before_quiet(a: np.ndarray, level: float, start: int, hold: int) -> int:
    """The last index from start on where a > level before the first run of hold samples at or
    below it (the end of the array if there is none)."""
    quiet = 0
    last = start
    for i in range(start, len(a)):
        if a[i] > level:
            last, quiet = i, 0
        else:
            quiet += 1
            if quiet >= hold:
                break
    return last


def ring_down(t: np.ndarray, v: np.ndarray, t_kick: float, floor: float) -> dict:
    """How the vibration v rings down after a kick at t_kick, against the noise floor (the RMS of v
    before the kick). settle_s: from the kick to the time |v| falls below 10 % of its highest
    value after the kick and stays there for HOLD_S (later bursts are not this kick's). The ring
    is the span from that highest value to where |v| falls below 5 floors for HOLD_S, fitted by least squares (scipy's curve_fit) with a damped sinusoid
    A exp(-sigma t) sin(w_d t + phi); its start from the ring's zero crossings (w_d) and the
    decay of its half-cycles' peaks (sigma). zeta_eff = sigma / sqrt(sigma^2 + w_d^2)
    ("zeta_method": "fit"). A ring too damped for three half-cycles above the noise gives its
    damping by the decrement of its first half-cycle, delta = ln(|v_0| / |v_1|) of the two first
    extremes of opposite sign: zeta_eff = delta / sqrt(pi^2 + delta^2), exact for one damped
    mode ("half-cycle"). No ring (None) when the peak is not 10 floors high or |v| never changes
    sign above the noise."""
    from scipy.optimize import curve_fit

    none = {"zeta_eff": None, "zeta_method": None, "settle_s": None, "f_d": None, "peak": None, "n_half_cycles": 0}
    after = t >= t_kick
    ta, va = t[after], v[after]
    if len(va) < 5:
        return none
    i0 = int(np.argmax(np.abs(va)))
    peak = float(abs(va[i0]))
    if not peak > 10.0 * floor:
        return dict(none, peak=peak)
    hold = max(1, int(round(HOLD_S / float(np.median(np.diff(ta))))))
    i_settle = _last_above_before_quiet(np.abs(va), 0.1 * peak, i0, hold)
    out = dict(none, peak=peak, settle_s=float(ta[i_settle] - t_kick))
    i1 = _last_above_before_quiet(np.abs(va), 5.0 * floor, i0, hold)
    seg_t, seg_v = ta[i0:i1 + 1] - ta[i0], va[i0:i1 + 1]
    k = np.nonzero(np.signbit(seg_v[:-1]) != np.signbit(seg_v[1:]))[0]
    if len(k) == 0:
        return out
    if len(k) < 3:
        return out | half_cycle(seg_t, seg_v, k, ta, va, i0)
    tz = seg_t[k] - seg_v[k] * (seg_t[k + 1] - seg_t[k]) / (seg_v[k + 1] - seg_v[k])
    w0 = np.pi * (len(tz) - 1) / float(tz[-1] - tz[0])
    edges = np.concatenate([[0], k + 1, [len(seg_v)]])
    env = [(seg_t[a + int(np.argmax(np.abs(seg_v[a:b])))], float(np.max(np.abs(seg_v[a:b]))))
           for a, b in zip(edges[:-1], edges[1:]) if b > a]
    sigma0 = -np.polyfit([e[0] for e in env], np.log([e[1] for e in env]), 1)[0]

    def model(x, A, sigma, w_d, phi):
        return A * np.exp(-sigma * x) * np.sin(w_d * x + phi)

    try:
        (A, sigma, w_d, phi), _ = curve_fit(model, seg_t, seg_v, p0=[seg_v[0], max(sigma0, 1e-3), w0, np.pi / 2],
                                            maxfev=20000)
    except RuntimeError:
        return out
    w_d = abs(w_d)
    out.update(f_d=float(w_d / (2 * np.pi)), zeta_eff=float(sigma / np.hypot(sigma, w_d)), zeta_method="fit",
               n_half_cycles=len(env))
    return out


def _extreme(t: np.ndarray, v: np.ndarray, j: int) -> tuple:
    """The extreme near sample j, by the parabola through it and its neighbours: (time, |value|)."""
    if j <= 0 or j >= len(v) - 1:
        return float(t[j]), float(abs(v[j]))
    a, b, c = v[j - 1], v[j], v[j + 1]
    den = a - 2 * b + c
    x = 0.5 * (a - c) / den if den != 0.0 else 0.0
    return float(t[j] + x * (t[j + 1] - t[j])), float(abs(b - 0.25 * (a - c) * x))


def half_cycle(seg_t: np.ndarray, seg_v: np.ndarray, k: np.ndarray, t_all: np.ndarray, v_all: np.ndarray,
               i0: int) -> dict:
    """The first half-cycle's decrement of a ring from its peak (seg_v[0], sample i0 of v_all)
    whose sign changes after the samples k: the extreme after the first change against the peak,
    both refined by a parabola, and the damped frequency from their distance (half a period)."""
    end = k[1] + 1 if len(k) > 1 else len(seg_v)
    j = k[0] + 1 + int(np.argmax(np.abs(seg_v[k[0] + 1:end])))
    t0, a0 = _extreme(t_all, v_all, i0)
    t1, a1 = _extreme(t_all, v_all, i0 + j)
    delta = float(np.log(a0 / a1))
    return {"zeta_eff": delta / float(np.hypot(np.pi, delta)), "zeta_method": "half-cycle",
            "f_d": float(0.5 / (t1 - t0)), "n_half_cycles": 2}


def main() -> int:
    sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))
    from analyze import read_log, series, series_csv

    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("runs", nargs="+")
    ap.add_argument("--window-start", type=float, default=0.3)
    ap.add_argument("--bands", default="0,8,20,35,100,500", help="band edges [Hz]")
    a = ap.parse_args()
    edges = [float(v) for v in a.bands.split(",")]
    print("run | w_vib | w_vib_lp | bands of w_tip: " + " | ".join(f"{lo:g}-{hi:g} Hz" for lo, hi in zip(edges[:-1], edges[1:])))
    for run in a.runs:
        s = series_csv(run) if run.endswith(".csv") else series(read_log(run))
        w = s["t"] >= a.window_start - 1e-9
        lp = np.sqrt(np.mean(vibration(s["w_tip"], s["dt"])[w] ** 2))
        qs = f"{np.sqrt(np.mean((s['w_tip'] - s['w_qs'])[w] ** 2)):.2e}" if "w_qs" in s else "-"
        print(f"{run} | {qs} | {lp:.2e} | " + " | ".join(f"{x:.2e}" for x in band_rms(s["w_tip"][w], s["dt"], edges)))
    return 0


if __name__ == "__main__":
    sys.exit(main())
