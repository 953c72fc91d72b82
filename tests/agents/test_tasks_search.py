"""The baselines on the versioned tasks: optuna_search --task (constraints through Optuna, NSGA-II
for the two-objective task) and agents.best_known's definitions against the shipped records."""

from __future__ import annotations

import csv

import pytest

from agents import best_known, optuna_search
from crash_env.tasks import CONSTRAINTS, definition_hash, task, task_ids


def test_best_known_defines_the_shipped_tasks():
    defs = best_known.definitions()
    assert [d["id"] for d in defs] == task_ids()
    for d in defs:
        assert definition_hash(d) == task(d["id"]).record["definition_hash"]
        assert sum(n for _, _, n in d["plan"]) >= 20 * d["budget"]


def test_the_task_fixes_the_search_and_picks_nsga2_for_two_objectives(tmp_path):
    args = optuna_search.parse_args(["--task", "TrainCrash-mo-v1", "--out", str(tmp_path)])
    assert args.sampler == "nsga2" and args.two_objective and args.space == "extended"
    assert args.set == ["integration.fidelity=fast"]
    with pytest.raises(SystemExit):
        optuna_search.parse_args(["--task", "TrainCrash-table4-v1", "--fidelity", "paper", "--out", str(tmp_path)])
    with pytest.raises(SystemExit):
        optuna_search.parse_args(["--task", "TrainCrash-constrained-v1", "--sampler", "cmaes", "--out", str(tmp_path)])


def test_a_constrained_search_gives_optuna_its_constraints(tmp_path):
    import optuna

    out = tmp_path / "c"
    summary = optuna_search.run(optuna_search.parse_args(
        ["--task", "TrainCrash-constrained-v1", "--sampler", "tpe", "--n-trials", "3", "--out", str(out),
         "--no-plots", "--no-progress"]))
    study = optuna.load_study(study_name=summary["study"], storage=summary["storage"])
    t = task("TrainCrash-constrained-v1")
    for tr in study.trials:
        assert set(tr.constraints) == set(CONSTRAINTS)
        ev = t.evaluate(tr.user_attrs["design"])
        assert tr.constraints == ev.constraints and tr.value == ev.values[0]
        assert tr.user_attrs["feasible"] == ev.feasible == all(v <= 0 for v in tr.constraints.values())
    rows = list(csv.DictReader(open(out / "trials.csv")))
    assert [r["feasible"] == "True" for r in rows] == [tr.user_attrs["feasible"] for tr in study.trials]
    if any(tr.user_attrs["feasible"] for tr in study.trials):  # Optuna's best is the best feasible trial
        best = min((tr for tr in study.trials if tr.user_attrs["feasible"]), key=lambda tr: tr.value)
        assert summary["best_number"] == best.number and summary["task_feasible"]
    else:
        assert summary["best"] == "no feasible trial"


def test_refingerprint_records_a_new_fingerprint_only_when_every_stored_value_reproduces(tmp_path):
    import json
    import math

    from crash_env.tasks import TASKS_PATH

    data = json.loads(TASKS_PATH.read_text())
    data["tasks"] = [r for r in data["tasks"] if r["id"] in ("TrainCrash-table4-v1", "TrainCrash-constrained-v1")]
    for r in data["tasks"]:
        r["model_fingerprint"] = "0123456789ab"  # as if the code had changed
    path = tmp_path / "tasks.json"
    path.write_text(json.dumps(data))
    assert best_known.main(["--refingerprint", "--tasks-json", str(path)]) == 0
    fresh = {r["id"]: r["model_fingerprint"] for r in json.loads(path.read_text())["tasks"]}
    assert fresh == {i: task(i).record["model_fingerprint"] for i in fresh}
    # a stored value the model no longer gives: refused, the file left as it was
    data["tasks"][0]["best_known"]["value"] = math.nextafter(data["tasks"][0]["best_known"]["value"], 0)
    path.write_text(json.dumps(data))
    before = path.read_text()
    assert best_known.main(["--refingerprint", "--tasks-json", str(path)]) == 1
    assert path.read_text() == before


@pytest.mark.slow
def test_the_long_run_pipeline_writes_records_and_a_dataset_that_load(tmp_path):
    import json

    import crash_env
    from crash_env.datasets import COLUMNS

    assert best_known.main(["--quick", "--workers", "1", "--out", str(tmp_path)]) == 0
    data = json.loads((tmp_path / "tasks.json").read_text())
    assert [r["id"] for r in data["tasks"]] == task_ids()
    assert data["meta"]["generated_by"] == "python -m agents.best_known --quick"
    rows = crash_env.dataset(tmp_path / best_known.DATASET.name)
    assert tuple(rows.columns) == COLUMNS and len(rows) == data["meta"]["dataset_rows"]
    for r in data["tasks"]:
        assert definition_hash(r) == task(r["id"]).record["definition_hash"]
        if r["best_known"] and "front" not in r["best_known"]:  # pooled and re-simulated: the task's own score
            assert task(r["id"]).evaluate(r["best_known"]["design"]).values[0] == r["best_known"]["value"]


def test_one_task_again_is_refused_where_its_best_known_pools_other_tasks(capsys):
    with pytest.raises(SystemExit):
        best_known.main(["--task", "TrainCrash-extended-v1", "--quick", "--out", "/nonexistent"])
    assert "pools the designs of ['TrainCrash-mo-v1', 'TrainCrash-constrained-v1']" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        best_known.main(["--task", "TrainCrash-robst-v1"])
    assert "did you mean 'TrainCrash-robust-v1'" in capsys.readouterr().err


@pytest.mark.slow
def test_one_task_again_keeps_the_other_records_and_rows_byte_for_byte(tmp_path):
    import gzip
    import json

    from crash_env.tasks import TASKS_PATH

    assert best_known.main(["--quick", "--workers", "1", "--task", "TrainCrash-robust-v1", "--out", str(tmp_path)]) == 0
    old, new = json.loads(TASKS_PATH.read_text()), json.loads((tmp_path / "tasks.json").read_text())
    assert [r["id"] for r in new["tasks"]] == task_ids()
    assert [r for r in new["tasks"] if r["id"] != "TrainCrash-robust-v1"] == \
        [r for r in old["tasks"] if r["id"] != "TrainCrash-robust-v1"]
    assert new["meta"]["updates"][-1]["command"] == "python -m agents.best_known --quick --task TrainCrash-robust-v1"
    lines = lambda p: gzip.decompress(p.read_bytes()).decode().splitlines()  # noqa: E731
    keep = [ln for ln in lines(best_known.DATASET) if ",TrainCrash-robust-v1," not in ln]
    got = lines(tmp_path / best_known.DATASET.name)
    assert got[:len(keep)] == keep and len(got) == new["meta"]["dataset_rows"] + 1
    rec = next(r for r in new["tasks"] if r["id"] == "TrainCrash-robust-v1")
    assert len(got) - len(keep) == rec["long_run"]["simulations"] == rec["long_run"]["evaluations"] * 16
