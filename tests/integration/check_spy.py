"""Integration: `tools/run --spy` opens lcm-spy on the run's telemetry. Headless (no DISPLAY), so
lcm-spy runs under xvfb-run, in the run's network namespace and on its LCM URL: it must load the
project's LCM types from the generated jar, be up before the first message and live through the
run, and end with it; lcm-logger on the same URL must have the whole run.
    check_spy.py BUILD_DIR OUT_DIR
"""
import json
import os
import pathlib
import re
import subprocess
import sys

ROOT = pathlib.Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "tools"))
from checks import report  # noqa: E402


def main() -> int:
    build, out = sys.argv[1], pathlib.Path(sys.argv[2])
    env = {k: v for k, v in os.environ.items() if k != "DISPLAY"}
    cmd = [sys.executable, str(ROOT / "tools" / "run_stack.py"), "--lockstep", "--no-rt", "--quiet", "--spy",
           "--duration", "1.0", "--build-dir", build, "--out", str(out), "--timeout", "300"]
    r = subprocess.run(cmd, capture_output=True, text=True, env=env, timeout=600)
    run = json.loads((out / "run.json").read_text()) if (out / "run.json").exists() else {}
    spy = run.get("spy", {})
    m = run.get("metrics", {})
    print(f"run exit {r.returncode}, spy {spy}, t_end {m.get('t_end')}\n{r.stderr[-1500:]}")
    n_types = len(list((ROOT / "lcmtypes").glob("*.lcm")))
    log = (out / "spy.log").read_text() if (out / "spy.log").exists() else ""
    leftover = subprocess.run(["pgrep", "-f", re.escape(f"lcm.spy.Spy --lcm-url={run.get('lcm_url')}")],
                              capture_output=True, text=True).stdout.split()
    checks = [
        ("the run exits 0", r.returncode == 0),
        (f"lcm-spy loaded our {n_types} LCM types ({spy.get('lcm_types')})", spy.get("lcm_types") == n_types),
        ("lcm-spy was up through the run", spy.get("alive_through_run") is True),
        (f"lcm-spy listened on the run's URL with TTL 0 ({run.get('lcm_url')})",
         "ttl=0" in str(run.get("lcm_url")) and "TTL set to zero" in log),
        (f"lcm-logger on that URL has the whole run (t_end {m.get('t_end')})", m.get("t_end", 0) > 0.99),
        (f"lcm-spy ended with the run (left: {leftover})", not leftover),
    ]
    return report(checks)


if __name__ == "__main__":
    sys.exit(main())
