"""Where the tip's vibration is: the RMS of the tip deflection w_tip (the plant's truth) over a
window, in frequency bands, for CSVs of tools/closedloop or LCM logs of tools/run (as
tools/analyze.py reads them). Each band is the window's FFT with the other bins zeroed,
transformed back; the bands split the signal, so their squares sum to its variance.

    python tools/vibration.py RUN.csv|LOG... [--window-start 0.3] [--bands 0,8,20,35,100,500]
"""
import argparse
import pathlib
import sys

import numpy as np

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))
from analyze import read_log, series, series_csv  # noqa: E402


def band_rms(x: np.ndarray, dt: float, edges: list) -> list:
    """RMS of x (mean removed) in each band [edges[i], edges[i+1]) Hz."""
    spec = np.fft.rfft(x - np.mean(x))
    f = np.fft.rfftfreq(len(x), dt)
    out = []
    for lo, hi in zip(edges[:-1], edges[1:]):
        part = np.where((f >= lo) & (f < hi), spec, 0.0)
        out.append(float(np.sqrt(np.mean(np.fft.irfft(part, len(x)) ** 2))))
    return out


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("runs", nargs="+")
    ap.add_argument("--window-start", type=float, default=0.3)
    ap.add_argument("--bands", default="0,8,20,35,100,500", help="band edges [Hz]")
    a = ap.parse_args()
    edges = [float(v) for v in a.bands.split(",")]
    print("run | " + " | ".join(f"{lo:g}-{hi:g} Hz" for lo, hi in zip(edges[:-1], edges[1:])))
    for run in a.runs:
        s = series_csv(run) if run.endswith(".csv") else series(read_log(run))
        w = s["t"] >= a.window_start - 1e-9
        print(f"{run} | " + " | ".join(f"{v:.2e}" for v in band_rms(s["w_tip"][w], s["dt"], edges)))
    return 0


if __name__ == "__main__":
    sys.exit(main())
