"""tools/tune.py in a quick mode: a handful of candidates on the AMM plant with one seed, into a
temporary copy of the configuration. Checks that the line editor keeps comments and layout, that
the tuned copy differs from the original only in the values of searched keys, that the search
record is well formed and agrees with an independent run - closedloop on the tuned copy, read by
analyze, gives each law's recorded best E_XY and dtau_rms, and a comparison law is within the
recorded budget exactly when the record calls it feasible; then ANFSMC over a
training family with its study in SQLite, run twice: the second run resumes the first.

    check_tune.py CLOSEDLOOP_BIN CONFIG OUT_DIR
"""
import configparser
import json
import pathlib
import shutil
import subprocess
import sys

ROOT = pathlib.Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "tools"))
from analyze import metrics, series_csv  # noqa: E402
from checks import report  # noqa: E402
import tune  # noqa: E402
from ini_set import ini_set  # noqa: E402

INI = """; header comment
[anfsmc]
; section comment
sigma = 0.1
Gamma3 = 1.5
C1 = 20 20          ; trailing comment, aligned
C2 = 10 10

[sta]
K1_0 = 30
kappa = 0.1               ; a comment that must stay
mu = 0.04                 ; another
[other]
C1 = 5 5
"""


def check_editor(checks):
    out = tune.edit_ini(INI, {("anfsmc", "C1"): "25.5 25.5", ("sta", "kappa"): "0.123456789012345",
                              ("anfsmc", "sigma"): "0.2"})
    a, b = INI.splitlines(), out.splitlines()
    checks.append(("editor keeps the line count", len(a) == len(b)))
    changed = [i for i in range(len(a)) if a[i] != b[i]]
    checks.append(("editor changes only the three lines", changed == [3, 5, 10]))
    checks.append(("editor: sigma", b[3] == "sigma = 0.2"))
    checks.append(("editor: C1 comment kept in its column",
                   b[5] == "C1 = 25.5 25.5      ; trailing comment, aligned"))
    checks.append(("editor: long value keeps its comment", b[10] == "kappa = 0.123456789012345 ; a comment that must stay"))
    checks.append(("editor: other section untouched", b[-1] == "C1 = 5 5"))
    checks.append(("format_value", tune.format_value([20.0, 20.0]) == "20 20" and tune.format_value(0.02) == "0.02"
                   and tune.format_value(5 / 3) == "1.6666666666666667"))
    for bad in ({("anfsmc", "nope"): "1"}, {("nosection", "C1"): "1"}):
        try:
            tune.edit_ini(INI, bad)
            checks.append((f"editor refuses to add {bad}", False))
        except KeyError:
            checks.append((f"editor refuses to add {list(bad)[0]}", True))


def check_score(checks):
    """A candidate's score over its runs: the mean E_XY, or its root mean square (the worst weigh more);
    one failed run fails the candidate whatever the score."""
    def ok(e):
        return {"status": "ok", "metrics": {k: 1.0 for k in tune.MEAN_KEYS} | {"E_XY": e}}
    runs = {"p0/s1": ok(0.003), "p1/s1": ok(0.004), "p2/s1": ok(0.011)}
    mean, rms = tune.aggregate(runs, "mean"), tune.aggregate(runs, "rms")
    checks.append(("score mean: the mean E_XY", abs(mean["score"] - 0.006) < 1e-15))
    checks.append(("score rms: the root mean square", abs(rms["score"] - (0.000146 / 3) ** 0.5) < 1e-15))
    checks.append(("the ranking uses the score", tune.classify(rms, None) == ((0, rms["score"]), "feasible")))
    bad = dict(runs, **{"p3/s1": {"status": "unstable", "msg": "x"}})
    checks.append(("an unstable run fails the candidate", tune.aggregate(bad, "rms")["status"] == "unstable"))


def main() -> int:
    exe, config, out = sys.argv[1], pathlib.Path(sys.argv[2]), pathlib.Path(sys.argv[3])
    if out.exists():
        shutil.rmtree(out)
    out.mkdir(parents=True)
    checks = []
    check_editor(checks)
    check_score(checks)

    cfg = out / "ufm.ini"
    shutil.copy(config, cfg)
    record = out / "tuning.json"
    r = subprocess.run([sys.executable, str(ROOT / "tools" / "tune.py"), "--config", str(cfg), "--closedloop", exe,
                        "--model", "amm", "--quick", "--budget-evals", "16", "--seeds", "1", "--record", str(record)],
                       capture_output=True, text=True, timeout=300)
    print(r.stdout)
    checks.append((f"tune.py exits 0 {r.stderr.strip()[-300:]}", r.returncode == 0))
    if r.returncode == 0:
        a, b = config.read_text().splitlines(), cfg.read_text().splitlines()
        checks.append(("tuned copy keeps every line", len(a) == len(b)))
        doc = json.loads(record.read_text())
        searched = {sp[0].split(".", 1)[1] for law in tune.SPACE for sp in tune.SPACE[law]}
        diff_ok = all(x.split("=")[0].strip() == y.split("=")[0].strip() and x.split("=")[0].strip() in searched
                      and (";" not in x or x[x.index(";"):] == y[y.index(";"):])
                      for x, y in zip(a, b) if x != y)
        checks.append(("only searched keys changed, comments kept", diff_ok))
        checks.append(("edits recorded match the file", all(f"{k.split('.', 1)[1]} = {v}" in "\n".join(
            l.split(";")[0].strip() for l in b) for k, v in doc["edits"].items())))
        for k in ("method", "seeds", "budget", "candidates", "runs", "laws", "wall_s", "window"):
            checks.append((f"record has {k}", k in doc))
        checks.append(("record: every law", sorted(doc["laws"]) == sorted(tune.LAWS)))
        for law, d in doc["laws"].items():
            ok = ("best" in d and "params" in d["best"] and "counts" in d and "space" in d
                  and d["candidates"] == sum(d["counts"].values()))
            checks.append((f"record: {law} well formed", ok))
        checks.append(("record: candidates add up", doc["candidates"] == sum(d["candidates"] for d in doc["laws"].values())))
        checks.append(("record: budget from ANFSMC", abs(doc["budget"]["dtau_rms"] -
                       1.1 * doc["laws"]["ANFSMC"]["best"]["mean"]["dtau_rms"]) < 1e-9))
        # The record against an independent run: closedloop on the tuned copy, read by analyze, gives
        # each law's recorded best figures, and the comparison laws keep to the recorded budget.
        win = configparser.ConfigParser(inline_comment_prefixes=(";",))
        win.read(cfg)
        w0, w1 = float(win["scenario"]["window_start"]), float(win["scenario"]["duration"])
        for law in tune.LAWS:
            csv = out / f"{law}.csv"
            rr = subprocess.run([exe, "--config", str(cfg), "--model", "amm", "--law", law, "--seed", "1",
                                 "--out", str(csv)], capture_output=True, text=True)
            checks.append((f"tuned copy loads and runs {law} {rr.stderr.strip()[-200:]}", rr.returncode == 0))
            if rr.returncode != 0:
                continue
            m = metrics(series_csv(str(csv)), w0, w1)
            best = doc["laws"][law]["best"]["mean"]
            checks.append((f"{law}: the tuned copy's own run gives the recorded E_XY {best['E_XY']:.6g} "
                           f"(ran {m['E_XY']:.6g}) and dtau_rms", abs(m["E_XY"] - best["E_XY"]) <= 1e-9 * best["E_XY"]
                           and abs(m["dtau_rms"] - best["dtau_rms"]) <= 1e-9 * best["dtau_rms"]))
            if law != "ANFSMC":
                status = doc["laws"][law]["best"]["status"]
                within = (m["dtau_rms"] <= doc["budget"]["dtau_rms"] * (1 + 1e-12)
                          and m["tau_peak"] <= doc["budget"]["tau_peak"] * (1 + 1e-12))
                checks.append((f"{law}: recorded {status}, and the run is {'within' if within else 'over'} the budget "
                               f"(dtau_rms {m['dtau_rms']:.2f} against {doc['budget']['dtau_rms']:.2f}, tau_peak "
                               f"{m['tau_peak']:.0f})", within == (status == "feasible")))
    check_family_and_resume(exe, config, out, checks)
    return report(checks)


def check_family_and_resume(exe, config, out, checks):
    """ANFSMC's observer (a staged search, --params) scored by --score rms over
    config/campaigns/smoke.json's three plants, its study in SQLite: a second run with the same
    storage resumes it (its earlier trials count) and ends with the same best."""
    cfg = out / "family.ini"
    # a configuration whose ANFSMC set lies inside the ranges, so that the study is told it first
    cfg.write_text(ini_set(pathlib.Path(config).read_text(), {("obs", "t_acq"): "0.5"}))
    storage = f"sqlite:///{out / 'studies.db'}"
    docs = []
    for i in (1, 2):
        record = out / f"family{i}.json"
        r = subprocess.run([sys.executable, str(ROOT / "tools" / "tune.py"), "--config", str(cfg), "--closedloop", exe,
                            "--model", "amm", "--laws", "ANFSMC", "--budget-evals", str(3 * i), "--seeds", "1",
                            "--family", str(ROOT / "config" / "campaigns" / "smoke.json"), "--storage", storage,
                            "--anfsmc-effort", "none", "--score", "rms", "--params", "obs.L,obs.k_acq,obs.t_acq",
                            "--dry-run", "--record", str(record)],
                           capture_output=True, text=True, timeout=300)
        checks.append((f"family run {i} exits 0 {r.stderr.strip()[-300:]}", r.returncode == 0))
        if r.returncode != 0:
            return
        text = r.stdout
        docs.append(json.loads(text[text.index("\n{") + 1:text.rindex("}") + 1]))
    d1, d2 = docs
    print(f"family: {d1['family']}; run 1 {d1['laws']['ANFSMC']['candidates']} candidates, run 2 "
          f"{d2['laws']['ANFSMC']['candidates']} after {d2['laws']['ANFSMC']['resumed_trials']} resumed trials")
    checks.append(("scored over the family's 3 plants, 3 runs per candidate",
                   d1["family"]["plants"] == 3 and d1["runs"] == 3 * d1["candidates"]))
    checks.append(("the best's metrics cover every plant", len(d1["laws"]["ANFSMC"]["best"]["per_seed"]) == 3))
    staged = ["obs.L", "obs.k_acq", "obs.t_acq"]
    checks.append(("--params: only the observer searched, the rest at the configuration's values",
                   d1["anfsmc_params"] == staged and sorted(d1["laws"]["ANFSMC"]["best"]["params"]) == sorted(staged)))
    checks.append(("--score rms in the record", d1["score"].startswith("root mean square")))
    checks.append(("run 2 resumes run 1's study: 3 trials told before", d2["laws"]["ANFSMC"]["resumed_trials"] == 3))
    checks.append(("and spends only the rest of its budget (6 - 3 - the start again)",
                   d2["laws"]["ANFSMC"]["candidates"] == 1 + 2))


if __name__ == "__main__":
    sys.exit(main())
