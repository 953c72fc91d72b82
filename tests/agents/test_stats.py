"""agents.stats (rliable's methodology with SciPy) on data whose answers are known, and
agents.evaluate's verdict on random search under another name."""

import csv
import json

import numpy as np
import pytest
from scipy import stats as st

from agents import evaluate, stats
from crash_env.config import ConfigError

TINY = ["--config", "configs/tiny.yaml", "--fidelity", "fast"]


def test_iqm_is_the_25_percent_trimmed_mean():
    x = [8.0, 1.0, 7.0, 2.0, 6.0, 3.0, 5.0, 4.0]
    assert stats.iqm({"a": x}) == 4.5  # mean of 3, 4, 5, 6
    assert stats.iqm({"a": x[:4], "b": x[4:]}) == 4.5  # tasks pooled
    r = np.random.default_rng(1).normal(size=37)
    assert stats.iqm({"a": r}) == pytest.approx(st.trim_mean(r, 0.25), abs=0)


def test_iqm_interval_of_one_task_is_scipys_bootstrap():
    x = np.random.default_rng(2).gamma(2.0, size=12)
    res = st.bootstrap((x,), lambda a, axis=-1: st.trim_mean(a, 0.25, axis=axis), n_resamples=500,
                       method="percentile", rng=np.random.default_rng(7))
    assert stats.iqm_interval({"a": x}, n_resamples=500, seed=7) == (res.confidence_interval.low,
                                                                      res.confidence_interval.high)


def test_the_bootstrap_is_stratified_by_task():
    """Ten 0s on one task, ten 10s on another: a resample within each task is the data again, so
    the pooled IQM is 5 in every resample; resampling the pooled runs would move it."""
    lo, hi = stats.iqm_interval({"a": [0.0] * 10, "b": [10.0] * 10}, n_resamples=300)
    assert lo == hi == 5.0


def test_stratified_interval_against_a_numpy_bootstrap():
    rng = np.random.default_rng(3)
    data = {"a": rng.normal(0, 1, 10), "b": rng.normal(2, 0.5, 10)}
    boot = np.random.default_rng(4)  # 20000 resamples, each the runs of every task drawn within that task
    pooled = np.concatenate([v[boot.integers(0, len(v), (20000, len(v)))] for v in data.values()], axis=1)
    iqms = st.trim_mean(pooled, 0.25, axis=1)
    lo, hi = stats.iqm_interval(data, n_resamples=20000)
    assert lo == pytest.approx(np.percentile(iqms, 2.5), abs=0.03)
    assert hi == pytest.approx(np.percentile(iqms, 97.5), abs=0.03)


def test_probability_of_improvement_by_hand():
    # pairs (x, y): 1<2, 1<4, 2=2 (half), 2<4, 3>2, 3<4 -> 4.5 / 6
    assert stats.probability_of_improvement({"a": [1, 2, 3]}, {"a": [2, 4]}) == 0.75
    # averaged over tasks: 0.75 and 0 (x always worse on b)
    assert stats.probability_of_improvement({"a": [1, 2, 3], "b": [9, 9]}, {"a": [2, 4], "b": [1, 1]}) == 0.375
    # the Mann-Whitney U statistic over n m
    x, y = np.random.default_rng(5).normal(size=(2, 11))
    u = st.mannwhitneyu(y, x).statistic  # counts y > x, i.e. x better (lower)
    assert stats.probability_of_improvement({"a": x}, {"a": y}) == pytest.approx(u / 121, abs=1e-15)


def test_performance_profile_by_hand():
    assert stats.performance_profile({"a": [0.0, 0.01], "b": [0.02, 0.1]}, [0.0, 0.01, 0.05, 1.0]) == \
        [0.25, 0.5, 0.75, 1.0]


def test_normalise_makes_lower_better_for_both_measures():
    assert stats.normalise(5.5, 5.0) == pytest.approx(0.1)
    assert stats.normalise(900.0, 1000.0, higher_is_better=True) == pytest.approx(0.1)
    assert stats.normalise(4.9, 5.0) < 0  # better than the best known


def _best_of(n, seeds, offset=0):
    """A synthetic random search: best of n uniform draws of a 2-D sphere, per seed."""
    return [float(np.min(np.sum(np.random.default_rng(s + offset).uniform(-1, 1, (n, 2)) ** 2, axis=1)))
            for s in seeds]


def test_random_under_another_name_is_not_separated_a_better_method_is():
    seeds = range(10)
    rnd = {"t1": _best_of(50, seeds), "t2": _best_of(20, seeds, 500)}
    alias = {"t1": _best_of(50, seeds, 1000), "t2": _best_of(20, seeds, 1500)}
    better = {"t1": _best_of(2000, seeds, 2000), "t2": _best_of(800, seeds, 2500)}
    s = stats.separated(alias, rnd)
    assert s["poi_interval"][0] < 0.5 < s["poi_interval"][1] and not s["separated"]
    assert not s["iqm_intervals_disjoint"]
    b = stats.separated(better, rnd)
    assert b["separated"] and b["poi_interval"][0] > 0.5 and b["iqm_intervals_disjoint"]
    worse = stats.separated(rnd, better)
    assert worse["separated"] and worse["poi_interval"][1] < 0.5


def test_rl_updates_at_the_task_budget():
    ppo = evaluate.rl_settings("ppo", 50, 0, {"config": "tiny"}, None)
    sac = evaluate.rl_settings("sac", 50, 0, {"config": "tiny"}, None)
    assert evaluate.rl_updates("ppo", ppo, 50) == 0  # 16 x 8 = 128 simulations per update
    assert evaluate.rl_updates("ppo", ppo, 512) == 4
    assert evaluate.rl_updates("sac", sac, 50) == 0  # learning_starts 64
    assert evaluate.rl_updates("sac", sac, 512) == (512 - 64) // 4


def test_hypervolume_curve_grows_to_the_front_of_all_points():
    from crash_env.tasks import hypervolume

    pts = [(3.0, 5.0), (2.0, 6.0), (4.0, 1.0), (3.5, 0.5), (1.0, 9.0)]
    c = evaluate.hypervolume_curve(pts, (10.0, 10.0))
    assert all(b >= a for a, b in zip(c, c[1:]))
    assert c[0] == 7 * 5 and c[-1] == hypervolume(pts, (10.0, 10.0))


def test_evaluate_end_to_end_on_tiny(tmp_path):
    """Ten seeds of random search and of random2 (random search on seeds + 1000) on
    configs/tiny.yaml: random2 is not separated from random; the anytime curves are written."""
    out = tmp_path / "ev"
    assert evaluate.main(["--methods", "random", "random2", "--budget", "4", *TINY, "--bootstrap", "500",
                          "--out", str(out), "--json", str(tmp_path / "s.json")]) == 0
    data = json.loads((tmp_path / "s.json").read_text())
    assert data["complete"] and data["seeds"] == list(range(10))
    (rec,) = data["statistics"]["tasks"].values()
    assert len(rec["methods"]["random"]["scores"]) == len(rec["methods"]["random2"]["scores"]) == 10
    vs = rec["methods"]["random2"]["vs_random"]
    assert vs["poi_interval"][0] <= 0.5 <= vs["poi_interval"][1] and not vs["separated"]
    assert min(rec["methods"]["random"]["scores"] + rec["methods"]["random2"]["scores"]) == 0.0
    with open(out / "curves.csv", newline="", encoding="utf-8") as fh:
        rows = list(csv.DictReader(fh))
    assert len(rows) == 2 * 10 * 4
    for m in ("random", "random2"):
        for s in range(10):
            r = [x for x in rows if x["method"] == m and x["seed"] == str(s)]
            best, wall = [float(x["best_tcss"]) for x in r], [float(x["wall_s"]) for x in r]
            assert all(b <= a for a, b in zip(best, best[1:])) and all(b >= a > 0 for a, b in zip(wall, wall[1:]))


def test_task_flags_are_checked(capsys):
    with pytest.raises(SystemExit):
        evaluate.main(["--task", "TrainCrash-contextual-v1", "--budget", "5"])
    err = capsys.readouterr().err
    assert "a contextual task is not evaluated here" in err and "['--budget']: a task fixes them" in err
    with pytest.raises(SystemExit):
        evaluate.main(["--task", "TrainCrash-tabel4-v1"])
    assert "did you mean 'TrainCrash-table4-v1'" in capsys.readouterr().err


def test_committed_evaluation_is_its_runs_statistics():
    """benchmarks/evaluate_stats.json (the tables of README.md and docs/benchmark.md): complete,
    >= 10 seeds per method, its statistics recomputed from its runs, and random2 (random search
    under another name) not separated from random search on any task."""
    from agents import reference

    data = reference.read_stats()
    assert data is not None and data["complete"] and len(data["seeds"]) >= 10
    S = data["statistics"]
    problems = []
    for label, rec in S["tasks"].items():
        p = evaluate.task_problem(label)
        p["label"] = label
        problems.append(p)
        assert rec["problem"]["best_known"] == p["best_known"]
        for m, e in rec["methods"].items():
            assert len(e["scores"]) >= 10, (label, m)
        vs = rec["methods"]["random2"]["vs_random"]
        assert vs["poi_interval"][0] < 0.5 < vs["poi_interval"][1] and not vs["separated"], label
    skipped = {label: rec["skipped"] for label, rec in S["tasks"].items()}
    again = evaluate.summarise(problems, data["runs"], skipped, n_resamples=S["n_resamples"])
    assert json.loads(json.dumps(again)) == S


def test_one_run_per_task_has_no_interval():
    with pytest.raises(ValueError, match="at least 2 runs per task"):
        stats.iqm_interval({"a": [1.0, 2.0], "b": [3.0]})
    with pytest.raises(ValueError, match="at least 2 runs per task"):
        stats.poi_interval({"a": [1.0]}, {"a": [2.0, 3.0]})


def test_merge_of_evaluations_on_distinct_tasks_is_one_evaluation(tmp_path):
    """The committed evaluation split by task into two files and merged again gives its runs and
    statistics back (the aggregate recomputed over both); two files with one task, or of other
    seeds, are refused naming why."""
    from agents import reference

    data = reference.read_stats()
    labels = list(data["runs"])
    paths = []
    for k, part in enumerate((labels[:1], labels[1:])):
        d = json.loads(json.dumps(data))
        d["runs"] = {t: d["runs"][t] for t in part}
        d["statistics"]["tasks"] = {t: d["statistics"]["tasks"][t] for t in part}
        d.pop("merged_from", None)
        paths.append(tmp_path / f"part{k}.json")
        paths[-1].write_text(json.dumps(d))
    out = evaluate.merge(paths, tmp_path / "merged.json", "python -m agents.evaluate --merge ...")
    assert out["runs"] == data["runs"] and out["complete"]
    assert json.loads(json.dumps(out["statistics"])) == data["statistics"]
    assert [m["tasks"] for m in out["merged_from"]] == [labels[:1], labels[1:]]
    with pytest.raises(ConfigError, match="is in .* merge distinct tasks"):
        evaluate.merge([paths[0], paths[0]], tmp_path / "x.json", "c")
    other = json.loads(paths[1].read_text())
    other["provenance"]["seeds"] = [0, 1]
    paths[1].write_text(json.dumps(other))
    with pytest.raises(ConfigError, match="differ in seeds"):
        evaluate.merge(paths, tmp_path / "x.json", "c")


def test_the_robust_task_is_evaluated_by_its_risk_measure_and_rl_is_not_run_there():
    p = evaluate.task_problem("TrainCrash-robust-v1")
    assert p["robust"]["samples"] == 16 and p["budget"] == 20 and p["measure"].startswith("cvar_0.75")
    run, skipped = evaluate.methods_for(p, list(evaluate.METHODS))
    assert run == ["random", "random2", "tpe", "gp", "cmaes"]
    assert skipped["ppo"].startswith("a robust task: its first update needs 128 designs (2048 simulations)")
    assert "65 designs" in skipped["sac"] and skipped["nsga2"] == "a two-objective method"
    assert "robust" not in evaluate.task_problem("TrainCrash-table4-v1")
