"""Campaigns: the paper's scenario over a family of plants the controller does not know, on Dask.

    tools/campaign SPEC --out DIR [--config FILE] [--set SECTION.KEY=V]... [--scheduler ADDRESS]
                   [--workers N] [--runner vstack|closedloop|can] [--laws ANFSMC,...] [--keep-logs]
                   [--no-report]

SPEC (JSON, e.g. config/campaigns/robust200.json) states the family and what runs on it:
  "laws": ["ANFSMC", ...]       the laws (--laws overrides)
  "seeds": [1, ...]             sensor-noise seeds ([sensors] seed)
  "nominal": true               the nominal plant ([truth] empty) is plant 0
  "grid": {KEY: [v, ...], ...}  every combination of the values, or
  "sample": {"n": N, "seed": S, "draw": {KEY: DIST, ...}}   N plants, numpy default_rng(S):
      DIST {"scale": [lo, hi]}   nominal value times U(lo, hi) (an [arm]/[water] key)
           {"uniform": [lo, hi]} U(lo, hi)
           {"choice": [v, ...]}  one of the values
  "fixed": {KEY: v, ...}        on every plant
KEY is a [truth] key (plant_sim/include/ufm/plant/truth.h). Each plant x law x seed is one run:
a subprocess on a Dask worker - tools/vstack by default (both nodes, supervisor and safe states
included, in virtual time: deterministic), tools/closedloop (the per-cycle core alone, fastest,
no supervisor) or tools/run --lockstep (the two processes over CAN). The plants are drawn here,
not on the workers, and every run is deterministic: the same SPEC gives the same results on any
cluster. Without --scheduler a LocalCluster of --workers processes (default: the cores) runs
them; with it, the workers must see this tree at the same path.

DIR/runs/RUN.json holds each finished run (a rerun skips those: resumable); DIR/campaign.json
per law {"runs", "safe_states" (runs with a safe-state entry), "diverged", "E_XY_p50",
"E_XY_p95", "E_XY_max", "dtau_rms_p50", ...}; DIR/report.md the table, the worst cases with
their departures and the figures. A run has diverged when a value is not finite, the run failed,
or a joint is more than 0.1 rad off its reference after t = 1 s.
"""
import argparse
import configparser
import hashlib
import itertools
import json
import math
import os
import pathlib
import shutil
import subprocess
import sys
import tempfile
import time

import numpy as np

ROOT = pathlib.Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tools"))
from ini_set import ini_set, parse  # noqa: E402

LAWS = ("ANFSMC", "NFTSMC", "IFTSMC", "NFSMC", "CTPD")
DIVERGED_RAD, DIVERGED_AFTER_S = 0.1, 1.0


def nominal_values(text: str) -> dict:
    """[arm] and [water] values of the configuration, by key (what "scale" multiplies)."""
    cfg = configparser.ConfigParser(inline_comment_prefixes=(";",))
    cfg.optionxform = str
    cfg.read_string(text)
    return {k: float(v) for sec in ("arm", "water") for k, v in cfg[sec].items() if k not in ("enabled", "n_units")}


def q6(x: float) -> float:
    """6 significant digits: what is written into the configuration is what the report shows."""
    return float(f"{x:.6g}")


def plants(spec: dict, nominal: dict) -> list:
    """The family: a list of {KEY: value} departures (plant 0 the nominal one when asked)."""
    fixed = dict(spec.get("fixed", {}))
    out = [dict()] if spec.get("nominal") else []
    if "grid" in spec:
        keys = list(spec["grid"])
        for vals in itertools.product(*(spec["grid"][k] for k in keys)):
            out.append(fixed | dict(zip(keys, vals)))
    if "sample" in spec:
        smp = spec["sample"]
        rng = np.random.default_rng(int(smp["seed"]))
        for _ in range(int(smp["n"])):
            p = dict(fixed)
            for key, dist in smp["draw"].items():  # in the spec's order: the draws are reproducible
                (kind, arg), = dist.items()
                if kind == "scale":
                    if key not in nominal:
                        raise SystemExit(f"campaign: {key}: 'scale' needs an [arm]/[water] key")
                    p[key] = q6(nominal[key] * rng.uniform(*arg))
                elif kind == "uniform":
                    p[key] = q6(rng.uniform(*arg))
                elif kind == "choice":
                    p[key] = arg[int(rng.integers(len(arg)))]
                else:
                    raise SystemExit(f"campaign: {key}: unknown distribution '{kind}'")
            out.append(p)
    return out


def runs_of(spec: dict, family: list, laws: list) -> list:
    seeds = spec.get("seeds", [1])
    return [{"id": f"p{i:04d}-{law}-s{seed}", "plant": i, "law": law, "seed": int(seed), "truth": p}
            for i, p in enumerate(family) for law in laws for seed in seeds]


def run_one(job: dict) -> dict:
    """One run on a worker: its configuration, the runner, the metrics; nothing kept but the
    result (and the logs with keep_logs)."""
    for d in (job["tools"], str(pathlib.Path(job["build"]) / "lcmtypes" / "python")):
        if d not in sys.path:
            sys.path.insert(0, d)
    from analyze import metrics, read_log, safe_entries, series, series_csv, vstack_logs
    from ini_set import ini_set as edit  # here, not from the module's globals: a remote scheduler
    #                                      unpickles this function without tools/ on its path

    work = pathlib.Path(tempfile.mkdtemp(prefix=f"ufm-{job['id']}-"))
    res = {k: job[k] for k in ("id", "plant", "law", "seed", "truth", "config_sha", "runner")}
    try:
        changes = {("sensors", "seed"): job["seed"]} | {("truth", k): v for k, v in job["truth"].items()}
        cfg = work / "config.ini"
        cfg.write_text(edit(job["base"], changes))
        build = pathlib.Path(job["build"])
        t0 = time.monotonic()
        if job["runner"] == "closedloop":
            cmd = [str(build / "tools" / "closedloop"), "--config", str(cfg), "--law", job["law"],
                   "--out", str(work / "run.csv")]
        elif job["runner"] == "vstack":
            cmd = [str(build / "tools" / "vstack"), "--config", str(cfg), "--law", job["law"], "--out", str(work / "vs")]
        else:
            cmd = [str(pathlib.Path(job["tools"]) / "run"), "--lockstep", "--quiet", "--no-metrics", "--config",
                   str(cfg), "--law", job["law"], "--out", str(work / "run")]
        p = subprocess.run(cmd, capture_output=True, text=True)
        res["wall_s"] = round(time.monotonic() - t0, 3)
        res["rc"] = p.returncode
        if job["runner"] == "closedloop":
            s, safe = series_csv(str(work / "run.csv")), []
        else:
            log = read_log(vstack_logs(work / "vs") if job["runner"] == "vstack" else str(work / "run" / "telemetry.lcmlog"))
            s, safe = series(log), safe_entries(log)
        m = metrics(s, job["window_start"], job["duration"])
        late = s["t"] >= DIVERGED_AFTER_S
        e = np.maximum(np.abs(s["th1"] - s["th1_ref"]), np.abs(s["th2"] - s["th2_ref"]))[late]
        res["metrics"] = {k: m[k] for k in ("E_theta1", "E_theta2", "E_XY", "w_A", "tau_rms", "tau_peak", "dtau_rms")}
        res["safe_entries"] = len(safe)
        res["safe_causes"] = sorted({c["cause"][1] for c in safe})
        res["e_late_max"] = float(e.max()) if len(e) else float("nan")
        res["diverged"] = bool(p.returncode != 0 or not m["finite"] or not (res["e_late_max"] <= DIVERGED_RAD))
        if p.returncode != 0:
            res["stderr"] = p.stderr.strip()[-400:]
    except Exception as ex:  # noqa: BLE001 - recorded with the run; main() says so and fails
        res.update(rc=-1, diverged=True, error=f"{type(ex).__name__}: {ex}"[:400], metrics={}, safe_entries=0)
    finally:
        if job.get("keep_logs"):
            dest = pathlib.Path(job["out"]) / "logs" / job["id"]
            shutil.rmtree(dest, ignore_errors=True)
            shutil.copytree(work, dest)
        shutil.rmtree(work, ignore_errors=True)
    return res


def summarise(results: list, laws: list) -> dict:
    """campaign.json: per law, counts and the E_XY and effort distributions."""
    out = {}
    for law in laws:
        rs = [r for r in results if r["law"] == law]
        ok = [r for r in rs if r.get("metrics") and math.isfinite(r["metrics"].get("E_XY", float("nan")))]
        e = np.array([r["metrics"]["E_XY"] for r in ok])
        d = np.array([r["metrics"]["dtau_rms"] for r in ok])
        nominal = [r["metrics"]["E_XY"] for r in ok if not r["truth"]]
        clean = [r for r in rs if not r["diverged"] and r["safe_entries"] == 0]
        out[law] = {
            "runs": len(rs), "safe_states": sum(1 for r in rs if r["safe_entries"] > 0),
            "diverged": sum(1 for r in rs if r["diverged"]),
            "success_rate": round(len(clean) / len(rs), 4) if rs else float("nan"),
            "E_XY_p50": float(np.percentile(e, 50)) if len(e) else None,
            "E_XY_p95": float(np.percentile(e, 95)) if len(e) else None,
            "E_XY_max": float(e.max()) if len(e) else None,
            "dtau_rms_p50": float(np.percentile(d, 50)) if len(d) else None,
            "dtau_rms_max": float(d.max()) if len(d) else None,
            "E_XY_nominal": float(np.mean(nominal)) if nominal else None,
        }
    return out


def departure_text(truth: dict, nominal: dict) -> str:
    if not truth:
        return "nominal"
    return ", ".join(f"{k} {v:g}" + (f" ({v / nominal[k]:.2f}x)" if k in nominal and nominal[k] else "")
                     for k, v in truth.items())


def report(out: pathlib.Path, spec_path: str, results: list, summary: dict, laws: list, nominal: dict,
           runner: str, wall: float, sets: list) -> list:
    """report.md and its figures; returns the figure names."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    n_plants = len({r["plant"] for r in results})
    L = [f"# Campaign: {spec_path}", "",
         (f"The controller's configuration changed for every run: {', '.join(sets)}. " if sets else "") +
         f"{n_plants} plants x {len(laws)} laws x seeds: {len(results)} runs ({runner}), {wall:.0f} s of wall time. "
         f"A run is a success without a safe-state entry and without divergence (a joint more than "
         f"{DIVERGED_RAD} rad off after {DIVERGED_AFTER_S:g} s, a failed run or a non-finite value).", "",
         "| law | runs | success | safe states | diverged | E_XY p50 (m) | E_XY p95 (m) | E_XY max (m) | "
         "nominal E_XY (m) | dtau_rms p50 (N m per step) |", "|---|---|---|---|---|---|---|---|---|---|"]
    fmt = lambda v, f="{:.4f}": "-" if v is None else f.format(v)  # noqa: E731
    for law in laws:
        s = summary[law]
        L.append(f"| {law} | {s['runs']} | {100 * s['success_rate']:.1f} % | {s['safe_states']} | {s['diverged']} | "
                 f"{fmt(s['E_XY_p50'])} | {fmt(s['E_XY_p95'])} | {fmt(s['E_XY_max'])} | {fmt(s['E_XY_nominal'])} | "
                 f"{fmt(s['dtau_rms_p50'], '{:.1f}')} |")
    L.append("")
    for law in laws:
        rs = sorted((r for r in results if r["law"] == law),
                    key=lambda r: (not r["diverged"], -r["safe_entries"], -r.get("metrics", {}).get("E_XY", math.inf)))
        L += [f"## {law}: the five worst runs", "", "| run | E_XY (m) | safe entries | diverged | departures |",
              "|---|---|---|---|---|"]
        for r in rs[:5]:
            L.append(f"| {r['id']} | {fmt(r.get('metrics', {}).get('E_XY'))} | {r['safe_entries']} | "
                     f"{'yes' if r['diverged'] else 'no'} | {departure_text(r['truth'], nominal)} |")
        L.append("")
    figs = []
    fig, ax = plt.subplots(figsize=(7, 4))
    for law in laws:
        e = np.sort([r["metrics"]["E_XY"] for r in results if r["law"] == law and r.get("metrics")])
        if len(e):
            ax.step(e, np.arange(1, len(e) + 1) / len(e), where="post", label=law)
    ax.set_xscale("log")
    ax.set_xlabel("E_XY (m)")
    ax.set_ylabel("fraction of plants")
    ax.axvline(0.0046, color="k", ls=":", lw=1, label="paper's nominal E_XY")
    ax.legend()
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(out / "exy_cdf.png", dpi=120)
    plt.close(fig)
    figs.append("exy_cdf.png")
    keys = sorted({k for r in results for k in r["truth"]})
    if keys:
        first = laws[0]
        rs = [r for r in results if r["law"] == first and r.get("metrics") and r["truth"]]
        cols = min(3, len(keys))
        rows = math.ceil(len(keys) / cols)
        fig, axs = plt.subplots(rows, cols, figsize=(4 * cols, 3 * rows), squeeze=False)
        for ax, k in zip(axs.flat, keys):
            x = [r["truth"].get(k, nominal.get(k, 0.0)) for r in rs]
            y = [r["metrics"]["E_XY"] for r in rs]
            c = ["r" if (r["diverged"] or r["safe_entries"]) else "b" for r in rs]
            ax.scatter(x, y, s=8, c=c)
            ax.set_yscale("log")
            ax.set_xlabel(k)
            ax.set_ylabel(f"{first} E_XY (m)")
            ax.grid(alpha=0.3)
        for ax in list(axs.flat)[len(keys):]:
            ax.axis("off")
        fig.suptitle(f"{first}: E_XY against each departure (red: safe state or diverged)")
        fig.tight_layout()
        fig.savefig(out / "exy_vs_departures.png", dpi=110)
        plt.close(fig)
        figs.append("exy_vs_departures.png")
    L += ["## Figures", ""] + [f"![{f}]({f})" for f in figs] + [""]
    (out / "report.md").write_text("\n".join(L))
    return figs


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter, epilog=__doc__)
    ap.add_argument("spec", help="the campaign (JSON)")
    ap.add_argument("--out", required=True, help="results, campaign.json, report.md")
    ap.add_argument("--config", default=str(ROOT / "config" / "ufm.ini"), help="the nominal configuration")
    ap.add_argument("--build-dir", default=str(ROOT / "build"))
    ap.add_argument("--scheduler", help="a Dask scheduler's address (default: a LocalCluster here)")
    ap.add_argument("--workers", type=int, default=os.cpu_count() or 1, help="LocalCluster processes")
    ap.add_argument("--runner", choices=("vstack", "closedloop", "can"), default="vstack")
    ap.add_argument("--laws", help="comma-separated: replaces the spec's")
    ap.add_argument("--set", action="append", default=[], metavar="SECTION.KEY=V",
                    help="change the nominal configuration for every run (a gain: obs.L=10), as tools/ini_set.py")
    ap.add_argument("--keep-logs", action="store_true", help="keep each run's logs under DIR/logs")
    ap.add_argument("--no-report", action="store_true")
    ap.add_argument("--quiet", action="store_true", help="no progress bar")
    a = ap.parse_args(argv)
    try:
        spec = json.loads(pathlib.Path(a.spec).read_text())
    except (OSError, ValueError) as e:
        print(f"campaign: {a.spec}: {e}", file=sys.stderr)
        return 2
    laws = a.laws.split(",") if a.laws else spec.get("laws", ["ANFSMC"])
    bad = [law for law in laws if law not in LAWS]
    if bad or a.workers < 1:
        print(f"campaign: unknown law {bad[0]}" if bad else "campaign: --workers needs at least 1", file=sys.stderr)
        return 2
    config = pathlib.Path(a.config).resolve()
    try:
        base = ini_set(config.read_text(), parse(a.set))
    except (OSError, KeyError, ValueError) as e:
        print(f"campaign: {config}: {e.args[0] if e.args else e}", file=sys.stderr)
        return 2
    nominal = nominal_values(base)
    try:
        family = plants(spec, nominal)
        jobs = runs_of(spec, family, laws)
    except SystemExit as e:  # a bad distribution or key, named
        print(e.code, file=sys.stderr)
        return 2
    except (KeyError, TypeError, ValueError) as e:
        print(f"campaign: {a.spec}: malformed spec ({type(e).__name__}: {e})", file=sys.stderr)
        return 2
    if not jobs:
        print("campaign: the spec has no plants (grid, sample or nominal)", file=sys.stderr)
        return 2
    # Every plant's configuration is checked here (the plant's own loader names a bad key or
    # value) before any work is sent out.
    plant_bin = pathlib.Path(a.build_dir) / "plant_sim" / "ufm_plant"
    with tempfile.TemporaryDirectory() as td:
        for i, p in enumerate(family):
            try:
                (pathlib.Path(td) / "c.ini").write_text(ini_set(base, {("truth", k): v for k, v in p.items()}))
            except KeyError as e:
                print(f"campaign: plant {i}: {e.args[0]}", file=sys.stderr)
                return 2
            r = subprocess.run([str(plant_bin), "--config", str(pathlib.Path(td) / "c.ini"), "--departures"],
                               capture_output=True, text=True)
            if r.returncode != 0:
                print(f"campaign: plant {i} ({p}): {r.stderr.strip()}", file=sys.stderr)
                return 2
    out = pathlib.Path(a.out).resolve()
    (out / "runs").mkdir(parents=True, exist_ok=True)
    scen = configparser.ConfigParser(inline_comment_prefixes=(";",))
    scen.read_string(base)
    # A result is reused only for the same plant, configuration and runner.
    common = {"base": base, "config_sha": hashlib.sha256(base.encode()).hexdigest()[:16],
              "build": str(pathlib.Path(a.build_dir).resolve()), "tools": str(ROOT / "tools"),
              "runner": a.runner, "out": str(out), "keep_logs": a.keep_logs,
              "window_start": float(scen["scenario"]["window_start"]), "duration": float(scen["scenario"]["duration"])}
    done = {}
    for j in jobs:
        f = out / "runs" / f"{j['id']}.json"
        if f.exists():
            r = json.loads(f.read_text())
            if (r.get("truth"), r.get("config_sha"), r.get("runner")) == (j["truth"], common["config_sha"], a.runner):
                done[j["id"]] = r
    todo = [j | common for j in jobs if j["id"] not in done]
    print(f"campaign: {len(family)} plants, {len(laws)} laws, {len(jobs)} runs ({len(done)} already done), "
          f"runner {a.runner}", file=sys.stderr)
    t0 = time.monotonic()
    if todo:
        from cluster import Cluster
        from dask.distributed import as_completed

        try:
            cluster = Cluster(a.scheduler, a.workers)
        except (OSError, TimeoutError) as e:
            print(f"campaign: no Dask scheduler at {a.scheduler}: {e}", file=sys.stderr)
            return 2
        client = cluster.client
        try:
            futures = client.map(run_one, todo, key=[f"run-{j['id']}" for j in todo], pure=False)
            bar = None
            if not a.quiet:
                from tqdm import tqdm
                bar = tqdm(total=len(todo), unit="run", file=sys.stderr)
            for fut in as_completed(futures):
                r = fut.result()
                tmp = out / "runs" / f".{r['id']}.json"
                tmp.write_text(json.dumps(r, indent=1) + "\n")
                tmp.replace(out / "runs" / f"{r['id']}.json")  # a run is there whole or not at all
                done[r["id"]] = r
                if bar:
                    bar.update(1)
            if bar:
                bar.close()
        finally:
            cluster.close()
    wall = time.monotonic() - t0
    results = [done[j["id"]] for j in jobs]
    summary = summarise(results, laws)
    doc = {"spec": str(a.spec), "set": a.set, "runner": a.runner, "plants": len(family), "runs": len(results),
           "wall_s": round(wall, 1), "laws": summary}
    (out / "campaign.json").write_text(json.dumps(doc, indent=2) + "\n")
    if not a.no_report:
        report(out, a.spec, results, summary, laws, nominal, a.runner, wall, a.set)
    for law in laws:
        s = summary[law]
        print(f"campaign: {law}: {s['runs']} runs, {s['safe_states']} with a safe state, {s['diverged']} diverged, "
              f"E_XY p50 {s['E_XY_p50']:.4f} p95 {s['E_XY_p95']:.4f} max {s['E_XY_max']:.4f} m, "
              f"dtau_rms p50 {s['dtau_rms_p50']:.1f}", file=sys.stderr)
    print(f"campaign: {out / 'campaign.json'}" + ("" if a.no_report else f", {out / 'report.md'}") +
          f" in {wall:.0f} s", file=sys.stderr)
    errors = [r for r in results if "error" in r]
    for r in errors[:5]:
        print(f"campaign: {r['id']} could not be evaluated: {r['error']}", file=sys.stderr)
    return 1 if errors else 0


if __name__ == "__main__":
    sys.exit(main())
