"""tools/campaign: the same spec gives the same results whichever cluster runs it, a campaign
resumes where it stopped, and bad input is refused by name.

  1. config/campaigns/smoke.json (3 plants x 2 laws) on the default LocalCluster;
  2. the same against a Dask scheduler and two workers started here as separate processes on
     localhost: every run's result (but its wall time) and campaign.json's per-law figures equal;
  3. one run's result removed: the rerun does that run alone and ends with the same figures;
  4. an unknown law, a [truth] key the plant does not know, a spec without plants, an unknown
     distribution and a malformed sample: exit 2 with the reason.
    check_campaign.py BUILD_DIR OUT_DIR
"""
import json
import pathlib
import shutil
import socket
import subprocess
import sys


ROOT = pathlib.Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "tools"))
from checks import report  # noqa: E402

CAMPAIGN = [sys.executable, str(ROOT / "tools" / "campaign.py")]
SPEC = str(ROOT / "config" / "campaigns" / "smoke.json")


def campaign(build: str, out: pathlib.Path, *extra) -> subprocess.CompletedProcess:
    return subprocess.run([*CAMPAIGN, SPEC, "--out", str(out), "--build-dir", build, "--quiet", *extra],
                          capture_output=True, text=True, timeout=600)


def results(out: pathlib.Path) -> dict:
    runs = {}
    for f in sorted((out / "runs").glob("*.json")):
        r = json.loads(f.read_text())
        r.pop("wall_s", None)
        runs[f.stem] = r
    return runs


def figures(out: pathlib.Path) -> dict:
    return json.loads((out / "campaign.json").read_text())["laws"]


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def main() -> int:
    build, out = sys.argv[1], pathlib.Path(sys.argv[2])
    shutil.rmtree(out, ignore_errors=True)
    out.mkdir(parents=True)
    local = campaign(build, out / "local", "--workers", "2")
    print(local.stderr.strip().splitlines()[-3:] if local.stderr else "")
    checks = [("the local campaign ran", local.returncode == 0)]
    if local.returncode != 0:
        print(local.stderr[-2000:])
        return report(checks)
    loc = results(out / "local")
    fig = figures(out / "local")
    checks.append(("6 runs, 3 plants x 2 laws", len(loc) == 6))
    checks.append(("campaign.json has the figures per law",
                   all(set(fig[law]) >= {"runs", "safe_states", "diverged", "E_XY_p50", "E_XY_p95", "E_XY_max",
                                         "dtau_rms_p50"} for law in ("ANFSMC", "NFSMC"))))

    port = free_port()
    dask = str(pathlib.Path(sys.executable).parent / "dask")
    procs = [subprocess.Popen([dask, "scheduler", "--host", "127.0.0.1", "--port", str(port), "--no-dashboard"],
                              stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)]
    addr = f"tcp://127.0.0.1:{port}"
    try:
        for _ in range(2):
            procs.append(subprocess.Popen([dask, "worker", addr, "--nworkers", "1", "--nthreads", "1",
                                           "--no-dashboard"], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL))
        from dask.distributed import Client
        c = Client(addr, timeout=60)
        c.wait_for_workers(2, timeout=60)
        n_workers = len(c.scheduler_info()["workers"])
        c.close()
        remote = campaign(build, out / "remote", "--scheduler", addr)
    finally:
        for p in reversed(procs):
            p.terminate()
        for p in procs:
            try:
                p.wait(10)
            except subprocess.TimeoutExpired:
                p.kill()
    checks.append((f"a scheduler and two worker processes on localhost ({n_workers} workers)", n_workers == 2))
    checks.append(("the campaign ran on them", remote.returncode == 0))
    rem = results(out / "remote") if remote.returncode == 0 else {}
    same = [k for k in loc if rem.get(k) == loc[k]]
    print(f"runs with identical results, local against the separate cluster: {len(same)} of {len(loc)}")
    checks.append(("every run's result identical on both clusters", len(same) == len(loc) == len(rem)))
    checks.append(("campaign.json's figures identical", remote.returncode == 0 and figures(out / "remote") == fig))

    victim = sorted((out / "local" / "runs").glob("*.json"))[1]
    victim.unlink()
    again = campaign(build, out / "local", "--workers", "1")
    checks.append(("a rerun resumes: 5 already done", "(5 already done)" in again.stderr))
    checks.append(("and ends with the same results", again.returncode == 0 and results(out / "local") == loc
                   and figures(out / "local") == fig))

    bad = out / "bad.json"
    for name, spec, why in (
            ("an unknown law", {"laws": ["PID"], "nominal": True}, "unknown law PID"),
            ("a [truth] key the plant does not know", {"grid": {"m_payload": [1.0]}}, "has no key 'm_payload'"),
            ("a spec without plants", {"laws": ["ANFSMC"]}, "no plants"),
            ("an unknown distribution", {"sample": {"n": 2, "seed": 1, "draw": {"m_tip": {"gauss": [0, 1]}}}},
             "unknown distribution 'gauss'"),
            ("a sample without its seed", {"sample": {"n": 2}}, "malformed spec")):
        bad.write_text(json.dumps(spec))
        r = subprocess.run([*CAMPAIGN, str(bad), "--out", str(out / "bad"), "--build-dir", build, "--quiet"],
                           capture_output=True, text=True, timeout=120)
        print(f"{name}: rc {r.returncode}: {r.stderr.strip()[-200:]}")
        checks.append((f"{name} refused by name", r.returncode == 2 and why in r.stderr))
    return report(checks)


if __name__ == "__main__":
    sys.exit(main())
