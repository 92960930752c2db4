"""Effort-matched tuning of the four laws (the reproduction's issue 6: fair tuning, as a tool).

    tools/tune [--config FILE] [--closedloop BIN] [--model bullet|amm] [--seeds 1,2,3]
               [--family SPEC] [--score mean|rms] [--params NAME,...] [--workers 2] [--scheduler ADDRESS]
               [--storage URL] [--study NAME]
               [--budget-evals N] [--quick] [--laws ANFSMC,NFTSMC,...]
               [--record FILE] [--rng-seed N] [--margin 0.10] [--dry-run]

Protocol
  1. ANFSMC first: its surface [anfsmc], the adaptive super-twisting law [sta] and the slow HOSM
     observer [obs] are searched for the lowest E_XY, stable, and (--anfsmc-effort start, the
     default) within (1 + margin) times the effort of the configuration's own ANFSMC set: the
     reference law may not buy accuracy with more chattering than it starts with (measured on the
     Bullet plant: unconstrained, E_XY fell only from 0.00115 at dtau_rms 24 to 0.00097 m at 92 N m
     per step). --anfsmc-effort none removes that cap; a number caps dtau_rms at that value.
  2. The effort budget is then ANFSMC's tuned control effort plus a margin (default 10 %): a
     comparison law's peak torque (tau_peak) and chattering index (dtau_rms, the RMS change of
     torque per control step) must each be at most (1 + margin) times ANFSMC's.
  3. Each comparison law is tuned to its lowest E_XY within that budget. Case study 1 (NFTSMC,
     IFTSMC) shares ANFSMC's tuned observer and adaptive STA (the paper: "the same HOSM observer
     and adaptive super-twisting approach law are adopted"), so only their own surface sections
     are searched. NFSMC (case study 2) uses ANFSMC's tuned equivalent law (surface and observer)
     and searches its own [nfsmc] gains. CTPD, the baseline (computed-torque PD), shares ANFSMC's
     tuned observer and searches its own [ctpd] gains.
  A candidate is infeasible if the library refuses the set (closedloop exits 2: sigma outside
  (0, 1/e), Gamma3 <= 1, condition (67), ...), if a run fails or is not finite, if it is unstable
  (a joint error above --e-max rad after --settle s), or (comparison laws) if it exceeds the budget.

Evaluation
  Every candidate runs `closedloop --config FILE --model M --law LAW --seed S --set key=v[,v] ...`
  for each plant of the training family and each sensor-noise seed S (the Bullet truth plant by
  default, in process) and is scored by the MEAN over those runs of analyze.metrics() on the
  configuration's window [scenario] window_start .. duration (--score rms: the root mean square
  of E_XY over the runs instead, which weights a family's worst plants); the budget is checked on the mean
  tau_peak and the mean dtau_rms, stability on every run. The family is the nominal plant alone
  unless --family names a campaign spec (tools/campaign.py: its plants, [truth] departures the
  controller does not know). The runs go to Dask: a LocalCluster of --workers processes, or the
  cluster of --scheduler (its workers must see the closedloop binary at the same path).

Search (Optuna; reproducible: a seeded sampler, batches asked and told in a fixed order)
  Per law an Optuna study (TPE, multivariate, seeded from --rng-seed) over the ranges below
  (log-uniform where marked log), its first trial the configuration's own set, then batches of as
  many trials as there are workers, asked together, evaluated in parallel, told in order, until
  the law's budget is spent. A trial's value is its ranking: the score when feasible, else 1 + the
  relative excess over budget, 10 when unstable or failed, 100 when the library refuses the set.
  Per-joint gains are searched equal for both joints (key=a,a). Values are rounded to 4
  significant digits before they are run, so what is written is exactly what was evaluated. The
  budget of candidate evaluations (--budget-evals, total over the laws) is split in proportion to
  (number of parameters + 2). With --storage (an Optuna storage URL, sqlite:///tune.db) the
  studies persist: a rerun with the same --study resumes them (the trials told count toward the
  budget), and several machines can share them.

Output
  The tuned values are written into the existing keys of the configuration file in place (comments
  and layout preserved; --dry-run only prints), and the search record (method, ranges, seeds,
  budget, counts, the best set per law with its metrics, its starting set's metrics) goes to
  --record (default: tuning.json beside the configuration), which tools/report.py includes.
"""
import argparse
import configparser
import datetime
import json
import math
import os
import pathlib
import re
import shutil
import subprocess
import sys
import tempfile
import time

import numpy as np

ROOT = pathlib.Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tools"))
from ini_set import ini_set  # noqa: E402

LAWS = ["ANFSMC", "NFTSMC", "IFTSMC", "NFSMC", "CTPD"]
PAPER_KEYS = ["E_theta1", "E_theta2", "E_X", "E_Y", "E_XY", "w_A"]
MEAN_KEYS = PAPER_KEYS + ["tau_rms", "tau_peak", "dtau_rms", "e_late"]

# Search space per law: (library name, kind, lo, hi or choices, per_joint).
# kind: log (log-uniform), lin (uniform), choice (one of a list).
# Gamma5: ratios of odd numbers in (1, 2) (the paper's condition on eq. 81).
GAMMA5_CHOICES = [9 / 7, 7 / 5, 11 / 7, 5 / 3, 9 / 5]
SPACE = {
    "ANFSMC": [
        ("anfsmc.C1", "log", 5.0, 80.0, True),
        ("anfsmc.C2", "log", 1.0, 40.0, True),
        ("anfsmc.sigma", "lin", 0.02, 0.35, False),   # (0, 1/e)
        ("anfsmc.Gamma3", "lin", 1.1, 3.0, False),    # > 1
        ("sta.K1_0", "log", 8.0, 100.0, False),       # condition (67) checked by the library
        ("sta.k1", "log", 2.0, 100.0, False),
        ("sta.alpha_a", "log", 0.002, 0.08, False),
        ("obs.L", "log", 0.2, 30.0, False),
        ("obs.k_acq", "log", 1.0, 50.0, False),       # acquisition gain, falling to L over t_acq
        ("obs.t_acq", "lin", 0.1, 1.5, False),
    ],
    "NFTSMC": [
        ("nftsmc.C5", "log", 0.1, 30.0, True),
        ("nftsmc.C6", "log", 0.01, 3.0, True),
        ("nftsmc.Gamma4", "lin", 1.3, 4.0, False),    # > Gamma5 (the library refuses otherwise)
        ("nftsmc.Gamma5", "choice", GAMMA5_CHOICES, None, False),
    ],
    "IFTSMC": [
        ("iftsmc.C7", "log", 0.2, 50.0, True),
        ("iftsmc.C8", "log", 0.2, 50.0, True),
        ("iftsmc.C9", "log", 1.0, 80.0, True),
        ("iftsmc.Gamma6", "lin", 1.01, 3.0, False),   # > 1
        ("iftsmc.Gamma7", "lin", 0.1, 0.95, False),   # (0, 1)
    ],
    "NFSMC": [
        ("nfsmc.C10", "log", 0.3, 100.0, True),
        ("nfsmc.C11", "log", 0.3, 100.0, True),
        ("nfsmc.Gamma8", "lin", 1.01, 3.0, False),    # > 1
        ("nfsmc.Gamma9", "lin", 0.1, 0.95, False),    # (0, 1)
    ],
    "CTPD": [
        ("ctpd.Kp", "log", 25.0, 1e4, True),
        ("ctpd.Kd", "log", 2.0, 400.0, True),
    ],
}
VALUE_UNSTABLE, VALUE_INVALID = 10.0, 100.0


# ----------------------------------------------------------------------------------------------
# The in-place INI line editor


def format_value(v) -> str:
    """A configuration value: per-joint pairs as 'a b', numbers in their shortest exact form."""
    if isinstance(v, (list, tuple)):
        return " ".join(format_value(x) for x in v)
    return repr(float(v)) if float(v) != int(float(v)) or abs(float(v)) >= 1e15 else str(int(float(v)))


_SECTION = re.compile(r"^\s*\[([^\]]+)\]\s*(;.*)?$")
_PAIR = re.compile(r"^([ \t]*)([^=;\s\[][^=;\r\n]*?)([ \t]*=[ \t]*)([^;\r\n]*?)([ \t]*)(;[^\r\n]*)?(\r?\n)?$")


def edit_ini(text: str, values: dict) -> str:
    """Replace the values of existing keys in place. values: {(section, key): "new value"}.
    Everything else (comments, blank lines, alignment, other keys) stays as it was; a trailing
    '; comment' keeps its column where the new value fits. A key that is not in its section (or
    appears twice there) is an error: this editor never adds keys."""
    lines = text.splitlines(keepends=True)
    section = None
    found = {}
    for i, line in enumerate(lines):
        m = _SECTION.match(line)
        if m:
            section = m.group(1).strip()
            continue
        m = _PAIR.match(line)
        if not m or section is None:
            continue
        key = m.group(2).strip()
        if (section, key) not in values:
            continue
        if (section, key) in found:
            raise ValueError(f"[{section}] {key} appears twice")
        found[(section, key)] = i
        indent, _, sep, old, gap, comment, eol = m.groups()
        new = str(values[(section, key)])
        if comment:
            width = len(old) + len(gap)
            gap = " " * max(1, width - len(new))
        else:
            gap = ""
        lines[i] = f"{indent}{m.group(2)}{sep}{new}{gap}{comment or ''}{eol or ''}"
    missing = [f"[{s}] {k}" for (s, k) in values if (s, k) not in found]
    if missing:
        raise KeyError("not in the configuration: " + ", ".join(missing))
    return "".join(lines)


# ----------------------------------------------------------------------------------------------
# Configuration


def read_config(path: str) -> configparser.ConfigParser:
    cfg = configparser.ConfigParser(inline_comment_prefixes=(";",))
    cfg.optionxform = str  # keys are case-sensitive (Gamma3, K1_0)
    if not cfg.read(path):
        raise SystemExit(f"tune: cannot read {path}")
    return cfg


def config_value(cfg, name: str):
    sec, key = name.split(".", 1)
    try:
        raw = cfg[sec][key]
    except KeyError:
        raise SystemExit(f"tune: the configuration has no [{sec}] {key}")
    vals = [float(x) for x in raw.replace(",", " ").split()]
    return vals if len(vals) > 1 else vals[0]


# ----------------------------------------------------------------------------------------------
# Parameter spaces


def q4(x: float) -> float:
    return float(f"{x:.4g}")


def distributions(law: str) -> dict:
    """The law's search space as Optuna distributions, by library name."""
    import optuna

    d = {}
    for name, kind, lo, hi, _ in SPACE[law]:
        if kind == "choice":
            d[name] = optuna.distributions.CategoricalDistribution(lo)
        else:
            d[name] = optuna.distributions.FloatDistribution(lo, hi, log=kind == "log")
    return d


def candidate(law: str, params: dict) -> dict:
    """A trial's values as they are run: rounded, per-joint gains as pairs."""
    c = {}
    for name, kind, lo, hi, per_joint in SPACE[law]:
        v = params[name] if kind == "choice" else q4(params[name])
        c[name] = [v, v] if per_joint else v
    return c


def in_space(law: str, cand: dict) -> bool:
    """Whether a candidate (the configuration's own set) lies in the law's ranges, per-joint pairs equal."""
    for name, kind, lo, hi, per_joint in SPACE[law]:
        v = cand[name]
        if isinstance(v, (list, tuple)) and len(set(v)) != 1:
            return False
        x = float(v[0]) if isinstance(v, (list, tuple)) else float(v)
        if (kind == "choice" and x not in lo) or (kind != "choice" and not lo <= x <= hi):
            return False
    return True


def trial_params(law: str, cand: dict) -> dict:
    return {name: (cand[name][0] if isinstance(cand[name], (list, tuple)) else cand[name]) for name, *_ in SPACE[law]}


def set_args(params: dict) -> list:
    out = []
    for name, v in params.items():
        s = ",".join(repr(float(x)) for x in v) if isinstance(v, (list, tuple)) else repr(float(v))
        out += ["--set", f"{name}={s}"]
    return out


def space_doc(law: str) -> list:
    d = []
    for name, kind, lo, hi, pj in SPACE[law]:
        e = {"name": name, "kind": kind, "per_joint_equal": pj}
        if kind == "choice":
            e["choices"] = lo
        else:
            e["lo"], e["hi"] = lo, hi
        d.append(e)
    return d


# ----------------------------------------------------------------------------------------------
# One run (in a worker process)


def run_one(job: dict) -> dict:
    """One closedloop run on a Dask worker: the plant's configuration is in the job (a worker
    elsewhere has no file of ours but the binary), the metrics come back."""
    if job["tools"] not in sys.path:
        sys.path.insert(0, job["tools"])  # here, not at import: a remote scheduler unpickles this
    from analyze import metrics, series_csv

    work = tempfile.mkdtemp(prefix="ufm-tune-", dir="/dev/shm" if os.path.isdir("/dev/shm") else None)
    cfg, csv = os.path.join(work, "config.ini"), os.path.join(work, "run.csv")
    with open(cfg, "w") as f:
        f.write(job["config_text"])
    cmd = [job["closedloop"], "--config", cfg, "--model", job["model"], "--law", job["law"],
           "--seed", str(job["seed"]), *job["sets"], "--out", csv]
    try:
        r = subprocess.run(cmd, capture_output=True, text=True, timeout=job["timeout"])
        msg = r.stderr.strip().splitlines()[-1] if r.stderr.strip() else ""
        if r.returncode == 2:
            return {"status": "invalid", "msg": msg}
        if r.returncode != 0:
            return {"status": "failed", "msg": msg or f"exit {r.returncode}"}
        s = series_csv(csv)
        m = metrics(s, job["window_start"], job["duration"])
        late = s["t"] >= job["settle"]
        e = np.abs(np.stack([s["th1"] - s["th1_ref"], s["th2"] - s["th2_ref"]]))[:, late]
        m["e_late"] = float(np.max(e)) if e.size else float("nan")
        if not m["finite"] or not all(math.isfinite(m[k]) for k in MEAN_KEYS):
            return {"status": "failed", "msg": "non-finite", "metrics": m}
        if m["t_end"] < job["duration"] - 2 * s["dt"]:
            return {"status": "failed", "msg": f"ended at {m['t_end']:.3f} s", "metrics": m}
        if m["e_late"] > job["e_max"]:
            return {"status": "unstable", "msg": f"|e| {m['e_late']:.3g} rad after {job['settle']} s",
                    "metrics": m}
        return {"status": "ok", "metrics": m}
    except subprocess.TimeoutExpired:
        return {"status": "failed", "msg": "timeout"}
    finally:
        shutil.rmtree(work, ignore_errors=True)


# ----------------------------------------------------------------------------------------------
# The tuner


class Tuner:
    """Evaluates candidates over the training family x seeds on a Dask cluster."""

    def __init__(self, a, cfg, family: list):
        from cluster import Cluster

        self.a = a
        self.cluster = Cluster(a.scheduler, a.workers)
        self.client = self.cluster.client
        self.workers = self.cluster.n_workers()
        base = pathlib.Path(a.config).read_text()
        # (label, configuration text) per plant of the family: [truth] departures on the file
        self.plants = [(label, ini_set(base, {("truth", k): v for k, v in truth.items()})) for label, truth in family]
        self.base = {
            "closedloop": a.closedloop, "model": a.model, "tools": str(ROOT / "tools"),
            "window_start": float(cfg["scenario"]["window_start"]), "duration": float(cfg["scenario"]["duration"]),
            "settle": a.settle, "e_max": a.e_max, "timeout": a.run_timeout,
        }
        self.cache = {}
        self.runs = 0

    def close(self):
        self.cluster.close()

    def evaluate(self, law: str, cands: list, fixed: dict) -> list:
        """Mean metrics over the family and the seeds for each candidate (a dict name -> value)."""
        keys, todo = [], {}
        for c in cands:
            k = (law, json.dumps({**fixed, **c}, sort_keys=True))
            keys.append(k)
            if k not in self.cache and k not in todo:
                todo[k] = {**fixed, **c}
        jobs, where = [], []
        for k, params in todo.items():
            for label, text in self.plants:
                for seed in self.a.seeds:
                    jobs.append(dict(self.base, law=law, seed=seed, sets=set_args(params), config_text=text))
                    where.append((k, f"{label}/s{seed}"))
        results = self.client.gather(self.client.map(run_one, jobs, pure=False)) if jobs else []
        self.runs += len(results)
        per = {k: {} for k in todo}
        for (k, run), r in zip(where, results):
            per[k][run] = r
        for k, res in per.items():
            self.cache[k] = aggregate(res, self.a.score)
        return [self.cache[k] for k in keys]


def aggregate(per_run: dict, score: str = "mean") -> dict:
    """The candidate's verdict over its runs (plant/seed -> result): the worst status, else the means
    and the score (the mean E_XY, or with score "rms" its root mean square over the runs)."""
    results = list(per_run.values())
    bad = [r for r in results if r["status"] != "ok"]
    if bad:
        order = {"invalid": 0, "failed": 1, "unstable": 2}
        worst = min(bad, key=lambda r: order[r["status"]])
        return {"status": worst["status"], "msg": worst.get("msg", "")}
    mean = {k: float(np.mean([r["metrics"][k] for r in results])) for k in MEAN_KEYS}
    per_seed = {run: {k: r["metrics"][k] for k in ("E_XY", "tau_peak", "dtau_rms")} for run, r in per_run.items()}
    exy = np.array([r["metrics"]["E_XY"] for r in results])
    value = float(np.sqrt(np.mean(exy ** 2))) if score == "rms" else mean["E_XY"]
    return {"status": "ok", "mean": mean, "score": value, "per_seed": per_seed}


def classify(res: dict, budget) -> tuple:
    """Ranking key (lower is better) and the status with the budget applied."""
    if res["status"] != "ok":
        return (3 if res["status"] == "invalid" else 2, 0.0), res["status"]
    m = res["mean"]
    if budget is not None:
        excess = max(m["tau_peak"] / budget["tau_peak"], m["dtau_rms"] / budget["dtau_rms"]) - 1.0
        if excess > 1e-12:
            return (1, excess), "over_budget"
    return (0, res["score"]), "feasible"


def value_of(key: tuple) -> float:
    """The ranking as the study's value: feasible below 1, over budget from 1, then the rest."""
    cls, x = key
    return x if cls == 0 else 1.0 + x if cls == 1 else VALUE_UNSTABLE if cls == 2 else VALUE_INVALID


def tune_law(t: Tuner, law: str, n_evals: int, fixed: dict, start: dict, budget, study, log) -> dict:
    import optuna

    counts = {"feasible": 0, "over_budget": 0, "unstable": 0, "failed": 0, "invalid": 0}
    evaluated = []
    dists = distributions(law)

    def record(c, res, phase):
        key, status = classify(res, budget)
        counts[status] += 1
        rec = {"params": c, "status": status, "key": key, "res": res, "phase": phase}
        evaluated.append(rec)
        if res["status"] == "ok":
            m = res["mean"]
            log(f"  {law} {phase:7s} #{len(evaluated):3d} {status:11s} E_XY {m['E_XY']:.5f} "
                + (f"(rms {res['score']:.5f}) " if t.a.score == "rms" else "") +
                f"dtau {m['dtau_rms']:6.2f} peak {m['tau_peak']:6.0f} " +
                " ".join(f"{n.split('.')[1]}={v[0] if isinstance(v, list) else v:.4g}" for n, v in c.items()))
        else:
            log(f"  {law} {phase:7s} #{len(evaluated):3d} {status:11s} {res.get('msg', '')[:100]}")
        return rec

    # The configuration's own set first; the study learns it when it lies in the ranges.
    start_rec = record(start, t.evaluate(law, [start], fixed)[0], "start")
    done = [tr for tr in study.trials if tr.state == optuna.trial.TrialState.COMPLETE]
    if not done and in_space(law, start):
        study.add_trial(optuna.trial.create_trial(params=trial_params(law, start), distributions=dists,
                                                  value=value_of(start_rec["key"]),
                                                  user_attrs={"phase": "start"}))
    resumed = len(done)
    left = n_evals - 1 - resumed
    while left > 0:
        trials = [study.ask(dists) for _ in range(min(t.workers, left))]
        cands = [candidate(law, tr.params) for tr in trials]
        for tr, c, res in zip(trials, cands, t.evaluate(law, cands, fixed)):
            rec = record(c, res, "optuna")
            study.tell(tr, value_of(rec["key"]))
        left -= len(trials)
    pool = evaluated + [{"params": candidate(law, tr.params), "key": (0, tr.value), "status": "feasible",
                         "res": None, "phase": "resumed"}
                        for tr in done if tr.value is not None and tr.value < 1.0]
    best = min(pool, key=lambda r: r["key"])
    if best["res"] is None:  # the best is a trial of an earlier session: its metrics again
        best = record(best["params"], t.evaluate(law, [best["params"]], fixed)[0], "best")
    feasible = sorted([r for r in evaluated if r["status"] == "feasible"], key=lambda r: r["key"])
    return {"best": best, "start": start_rec, "counts": counts, "n_candidates": len(evaluated),
            "top": feasible[:5], "resumed_trials": resumed}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter, epilog=__doc__)
    ap.add_argument("--config", default=str(ROOT / "config" / "ufm.ini"))
    ap.add_argument("--closedloop", default=str(ROOT / "build" / "tools" / "closedloop"))
    ap.add_argument("--model", default=None, help="bullet or amm (default: the configuration's [plant] model)")
    ap.add_argument("--seeds", default=None, help="sensor-noise seeds; the score is the mean over them (default 1,2,3)")
    ap.add_argument("--workers", type=int, default=2, help="LocalCluster processes (without --scheduler)")
    ap.add_argument("--scheduler", help="a Dask scheduler's address (default: a LocalCluster here)")
    ap.add_argument("--family", help="a campaign spec (tools/campaign.py): score over its plants (default: nominal)")
    ap.add_argument("--params", default=None,
                    help="search only these of ANFSMC's parameters (comma-separated library names), the others "
                         "at the configuration's values: a later stage of a staged search")
    ap.add_argument("--score", choices=("mean", "rms"), default="mean",
                    help="a candidate's score over its runs: the mean E_XY, or its root mean square (weights the worst)")
    ap.add_argument("--storage", help="an Optuna storage URL (sqlite:///tune.db): the studies persist and resume")
    ap.add_argument("--study", default="ufm-tune", help="the studies' name prefix in --storage (one per law)")
    ap.add_argument("--budget-evals", type=int, default=None,
                    help="candidate evaluations over all laws (each runs every seed); default 360 (--quick: 24)")
    ap.add_argument("--quick", action="store_true", help="a short run: 24 candidate evaluations, seed 1 only")
    ap.add_argument("--laws", default=",".join(LAWS), help="subset, ANFSMC first if given")
    ap.add_argument("--margin", type=float, default=0.10, help="effort budget: ANFSMC's times (1 + margin)")
    ap.add_argument("--anfsmc-effort", default="start",
                    help="ANFSMC's own effort cap: start (1 + margin times its configured set's), none, or a dtau_rms")
    ap.add_argument("--settle", type=float, default=1.0, help="stability: joint error checked after this [s]")
    ap.add_argument("--e-max", type=float, default=0.1, help="stability: joint error bound after --settle [rad]")
    ap.add_argument("--rng-seed", type=int, default=2024)
    ap.add_argument("--run-timeout", type=float, default=120.0)
    ap.add_argument("--record", default=None, help="search record JSON (default: tuning.json beside the config)")
    ap.add_argument("--dry-run", action="store_true", help="print the edits and the record, write nothing")
    a = ap.parse_args(argv)
    if a.seeds is None:
        a.seeds = "1" if a.quick else "1,2,3"
    if a.budget_evals is None:
        a.budget_evals = 24 if a.quick else 360
    a.seeds = [int(s) for s in a.seeds.split(",") if s.strip()]
    laws = [l.strip() for l in a.laws.split(",") if l.strip()]
    if any(l not in LAWS for l in laws) or not laws:
        raise SystemExit(f"tune: --laws must be among {LAWS}")
    if a.params:
        names = [n.strip() for n in a.params.split(",") if n.strip()]
        known = [sp[0] for sp in SPACE["ANFSMC"]]
        if not names or any(n not in known for n in names):
            raise SystemExit(f"tune: --params must be among ANFSMC's {known}")
        SPACE["ANFSMC"] = [sp for sp in SPACE["ANFSMC"] if sp[0] in names]
    if not os.access(a.closedloop, os.X_OK):
        raise SystemExit(f"tune: no closedloop binary at {a.closedloop} (build first, or --closedloop)")
    a.config = str(pathlib.Path(a.config).resolve())
    record_path = pathlib.Path(a.record) if a.record else pathlib.Path(a.config).with_name("tuning.json")
    cfg = read_config(a.config)
    a.model = a.model or cfg["plant"]["model"]
    log = lambda s: print(s, file=sys.stderr, flush=True)  # noqa: E731
    family = [("nominal", {})]
    if a.family:
        import campaign
        try:
            spec = json.loads(pathlib.Path(a.family).read_text())
            drawn = campaign.plants(spec, campaign.nominal_values(pathlib.Path(a.config).read_text()))
        except (OSError, ValueError, KeyError, TypeError) as e:
            raise SystemExit(f"tune: --family {a.family}: {e}")
        family = [(f"p{i:04d}", p) for i, p in enumerate(drawn)]
        if not family:
            raise SystemExit(f"tune: --family {a.family} has no plants")
    import optuna
    optuna.logging.set_verbosity(optuna.logging.WARNING)

    weights = {l: len(SPACE[l]) + 2 for l in laws}
    alloc = {l: max(2, int(round(a.budget_evals * w / sum(weights.values())))) for l, w in weights.items()}
    t0 = time.monotonic()
    try:
        tuner = Tuner(a, cfg, family)
    except (OSError, TimeoutError) as e:
        raise SystemExit(f"tune: no Dask scheduler at {a.scheduler}: {e}")
    results, budget, anfsmc_cap = {}, None, None
    shared = {}  # ANFSMC's tuned [anfsmc], [sta], [obs]: the comparison laws' fixed part
    try:
        for law in laws:
            start = {sp[0]: config_value(cfg, sp[0]) for sp in SPACE[law]}
            fixed = {} if law == "ANFSMC" else dict(shared)
            b = budget
            if law == "ANFSMC":
                b = anfsmc_cap = None
                if a.anfsmc_effort == "start":
                    res = tuner.evaluate("ANFSMC", [start], {})[0]
                    if res["status"] != "ok":
                        raise SystemExit(f"tune: ANFSMC at the configuration's gains is {res['status']}")
                    b = {k: (1 + a.margin) * res["mean"][k] for k in ("tau_peak", "dtau_rms")}
                elif a.anfsmc_effort != "none":
                    b = {"tau_peak": math.inf, "dtau_rms": float(a.anfsmc_effort)}
                anfsmc_cap = b
            if law != "ANFSMC" and b is None:
                # ANFSMC not tuned in this run: its budget is measured at the configuration's set.
                log("tune: ANFSMC not in --laws: budget from ANFSMC at the configuration's gains")
                res = tuner.evaluate("ANFSMC", [{}], {})[0]
                if res["status"] != "ok":
                    raise SystemExit(f"tune: ANFSMC at the configuration's gains is {res['status']}")
                budget = {k: (1 + a.margin) * res["mean"][k] for k in ("tau_peak", "dtau_rms")}
                b = budget
            log(f"tune: {law}: {alloc[law]} candidates x {len(a.seeds)} seeds"
                + (f", budget tau_peak <= {b['tau_peak']:.1f}, dtau_rms <= {b['dtau_rms']:.2f}" if b else ""))
            study = optuna.create_study(
                study_name=f"{a.study}-{law}", storage=a.storage, direction="minimize", load_if_exists=True,
                sampler=optuna.samplers.TPESampler(seed=a.rng_seed + LAWS.index(law), multivariate=True))
            r = tune_law(tuner, law, alloc[law], fixed, start, b, study, log)
            results[law] = r
            if r["best"]["status"] not in ("feasible",):
                log(f"tune: {law}: NO feasible candidate (best is {r['best']['status']})")
            if law == "ANFSMC":
                if r["best"]["status"] != "feasible":
                    raise SystemExit("tune: ANFSMC has no stable set: cannot define the effort budget")
                shared = dict(r["best"]["params"])
                m = r["best"]["res"]["mean"]
                budget = {k: (1 + a.margin) * m[k] for k in ("tau_peak", "dtau_rms")}
    finally:
        tuner.close()
    wall = time.monotonic() - t0

    # Edits to the configuration: the searched keys whose value changed.
    edits = {}
    for law, r in results.items():
        if r["best"]["status"] != "feasible":
            continue
        for name, v in r["best"]["params"].items():
            if v != config_value(cfg, name):
                sec, key = name.split(".", 1)
                edits[(sec, key)] = format_value(v)

    def law_doc(law, r):
        def rec(x):
            d = {"params": x["params"], "status": x["status"]}
            if x["res"]["status"] == "ok":
                d["mean"] = x["res"]["mean"]
                d["per_seed"] = x["res"]["per_seed"]
            else:
                d["msg"] = x["res"].get("msg", "")
            return d
        return {"space": space_doc(law), "candidates": r["n_candidates"], "runs": r["n_candidates"] * len(a.seeds),
                "counts": r["counts"], "infeasible": sum(v for k, v in r["counts"].items() if k != "feasible"),
                "start": rec(r["start"]), "best": rec(r["best"]), "top5": [rec(x) for x in r["top"]],
                "resumed_trials": r["resumed_trials"],
                "fixed_from_ANFSMC": sorted(shared) if law != "ANFSMC" else []}

    doc = {
        "tool": "tools/tune.py",
        "date_utc": datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%dT%H:%M:%SZ"),
        "config": os.path.relpath(a.config, ROOT) if a.config.startswith(str(ROOT)) else a.config,
        "closedloop": os.path.relpath(a.closedloop, ROOT) if os.path.abspath(a.closedloop).startswith(str(ROOT)) else a.closedloop,
        "model": a.model,
        "window": [tuner.base["window_start"], tuner.base["duration"]],
        "seeds": a.seeds,
        "family": {"spec": a.family, "plants": len(family)} if a.family else {"spec": None, "plants": 1},
        "anfsmc_params": [sp[0] for sp in SPACE["ANFSMC"]],
        "score": f"{'root mean square' if a.score == 'rms' else 'mean'} over the family's plants and the seeds of "
                 "E_XY (analyze.metrics on the window); budget "
                 "on the mean tau_peak and mean dtau_rms; stability on every run",
        "stability": {"settle_s": a.settle, "e_max_rad": a.e_max,
                      "also": "closedloop exit 0, finite, reaches the configured duration"},
        "effort_margin": a.margin,
        "budget": budget,
        "anfsmc_effort": a.anfsmc_effort,
        "anfsmc_cap": {k: (v if math.isfinite(v) else None) for k, v in anfsmc_cap.items()} if anfsmc_cap else None,
        "method": {
            "rng": f"optuna TPESampler(seed={a.rng_seed} + the law's index, multivariate)",
            "phases": [
                "candidate 0: the configuration's set (told to the study when inside the ranges)",
                f"Optuna {optuna.__version__} TPE in batches of {tuner.workers} trials, asked together and told in order",
            ],
            "value": "mean E_XY if feasible, 1 + relative excess if over budget, 10 unstable or failed, 100 refused",
            "storage": a.storage, "study": a.study,
            "per_joint": "per-joint gains searched equal for both joints",
            "rounding": "values rounded to 4 significant digits before they are run",
            "ranking": "feasible by mean E_XY < over budget by relative excess < unstable/failed < refused",
            "allocation": "budget_evals split in proportion to (parameters + 2)",
        },
        "budget_evals": a.budget_evals,
        "allocation": alloc,
        "candidates": sum(r["n_candidates"] for r in results.values()),
        "runs": tuner.runs,
        "wall_s": round(wall, 1),
        "workers": tuner.workers,
        "laws": {law: law_doc(law, r) for law, r in results.items()},
        "edits": {f"{s}.{k}": v for (s, k), v in edits.items()},
    }

    log(f"tune: {doc['candidates']} candidates, {tuner.runs} runs, {wall:.0f} s")
    print(f"{'law':7s} {'status':9s} {'E_XY':>8s} {'E_th1':>8s} {'E_th2':>8s} {'w_A':>9s} {'tau_peak':>8s} {'dtau_rms':>8s}   (start E_XY, dtau)")
    for law, r in results.items():
        b, s = r["best"], r["start"]
        if b["res"]["status"] == "ok":
            m = b["res"]["mean"]
            st = (f"{s['res']['mean']['E_XY']:.5f}, {s['res']['mean']['dtau_rms']:.2f}"
                  if s["res"]["status"] == "ok" else s["res"]["status"])
            print(f"{law:7s} {b['status']:9s} {m['E_XY']:8.5f} {m['E_theta1']:8.5f} {m['E_theta2']:8.5f} "
                  f"{m['w_A']:9.3e} {m['tau_peak']:8.1f} {m['dtau_rms']:8.2f}   ({st})")
        else:
            print(f"{law:7s} {b['status']}")
    for (s, k), v in edits.items():
        print(f"[{s}] {k} = {v}")
    if a.dry_run:
        print(json.dumps(doc, indent=1))
        print("tune: --dry-run: nothing written")
        return 0
    p = pathlib.Path(a.config)
    if edits:
        p.write_text(edit_ini(p.read_text(), edits))
    record_path.write_text(json.dumps(doc, indent=1) + "\n")
    print(f"tune: wrote {len(edits)} values into {p} and the record {record_path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
