"""tools/mode_shapes against the beam: each shape is clamped at the root (phi = phi' = 0) and
normalised at the tip (phi(l2) = 1), free of moment there (strain 0), and its strain per unit q is
(D/2) phi'' - the shape's own second difference on a fine grid - so that the strain the report
draws along link 2 is what a gauge there would read.    check_mode_shapes.py MODE_SHAPES CONFIG"""
import json
import pathlib
import subprocess
import sys

import numpy as np

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[2] / "tools"))
from checks import report  # noqa: E402


def main() -> int:
    exe, config = sys.argv[1], sys.argv[2]
    d = json.loads(subprocess.run([exe, "--config", config, "--points", "200"], capture_output=True, text=True,
                                  check=True).stdout)
    x, phi, strain = np.array(d["x"]), np.array(d["phi"]), np.array(d["strain_per_q"])
    h = x[1] - x[0]
    checks = []
    for i in range(2):
        curv = (phi[i][2:] - 2 * phi[i][1:-1] + phi[i][:-2]) / h ** 2
        ref = strain[i][1:-1] / (0.5 * d["D"])
        rel = float(np.max(np.abs(curv - ref)) / np.max(np.abs(ref)))
        slope0 = (-3 * phi[i][0] + 4 * phi[i][1] - phi[i][2]) / (2 * h)  # second-order one-sided
        print(f"mode {i + 1}: phi(0) {phi[i][0]:.2e}, phi'(0) ~ {slope0:.2e}, phi(l2) {phi[i][-1]:.6f}, "
              f"strain at the tip {strain[i][-1]:.2e}, (D/2) phi'' against the second difference {rel:.2e}")
        checks += [(f"mode {i + 1}: clamped root", abs(phi[i][0]) < 1e-12 and abs(slope0) < 1e-3 * np.max(np.abs(np.diff(phi[i]))) / h),
                   (f"mode {i + 1}: phi(l2) = 1", abs(phi[i][-1] - 1.0) < 1e-9),
                   (f"mode {i + 1}: no moment at the free end", abs(strain[i][-1]) < 1e-6 * np.max(np.abs(strain[i]))),
                   (f"mode {i + 1}: strain per q is (D/2) phi'' ({rel:.1e})", rel < 1e-3)]
    checks.append(("x spans link 2", x[0] == 0.0 and abs(x[-1] - d["l2"]) < 1e-12 and len(x) == 201))
    return report(checks)


if __name__ == "__main__":
    sys.exit(main())
