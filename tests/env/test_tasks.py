"""The versioned tasks (crash_env.tasks): registered ids, frozen definitions, the model they
were scored on, the checkers, and the best-known values reproduced bitwise by real runs."""

from __future__ import annotations

import json
import math
import warnings

import gymnasium as gym
import numpy as np
import pytest

import crash_env
from crash_env.config import ConfigError
from crash_env.tasks import CONSTRAINTS, TASKS_PATH, definition_hash, hypervolume, space_record, task, task_ids

#: each id's definition hash, pinned: a definition never changes under its id (a change of config,
#: overrides, space, scenario, contexts, objectives, constraints, charges, budget or reference
#: point is a new id: bump the version and take the best-known values again, python -m agents.best_known)
FROZEN = {
    "TrainCrash-table4-v1": "512e3cff1dc6",
    "TrainCrash-extended-v1": "e6f1f72dfdd0",
    "TrainCrash-contextual-v1": "70aef7f14759",
    "TrainCrash-mo-v1": "9d73322da9b8",
    "TrainCrash-constrained-v1": "d4748919feda",
    "TrainCrash-robust-v1": "2ba51be68e20",
}
IDS = list(FROZEN)


def test_the_tasks_are_registered_beside_an_unchanged_v0():
    assert task_ids() == IDS
    for i in IDS:
        spec = gym.spec(i)
        assert spec.entry_point == "crash_env.tasks:TaskEnv" and spec.kwargs == {"task_id": i}
    v0 = gym.spec("TrainCrash-v0")
    assert v0.entry_point == "crash_env.env:TrainCrashEnv" and v0.kwargs == {}


@pytest.mark.parametrize("task_id", IDS)
def test_a_definition_never_changes_under_its_id(task_id):
    rec = task(task_id).record
    assert rec["definition_hash"] == definition_hash(rec) == FROZEN[task_id]
    name, version = task_id.rsplit("-v", 1)
    assert rec["version"] == int(version) and f"TrainCrash-{rec['name']}" == name
    assert rec["fidelity"] == rec["overrides"]["integration.fidelity"] == "fast"


@pytest.mark.parametrize("task_id", IDS)
def test_the_task_was_scored_on_this_model_and_config(task_id):
    """A model change (the fingerprint of the code that sets the numbers) needs new best-known
    values and a version bump; a refactor proven bitwise equal re-records the fingerprint with
    python -m agents.best_known --refingerprint (it re-simulates every stored best design)."""
    from crash_env.provenance import provenance

    t = task(task_id)
    prov = provenance(t.problem.config)
    assert prov["config_hash"] == t.record["config_hash"]
    # the space is named in the definition; its variables and ranges (crash_env/design.py, outside
    # the fingerprint) must be the ones the task was scored over
    assert space_record(t.design_space) == t.record["space_record"]
    assert prov["model_fingerprint"] == t.record["model_fingerprint"], (
        f"{task_id} was scored on model {t.record['model_fingerprint']}, this tree is {prov['model_fingerprint']}: "
        "if the numbers changed, bump the task versions and rerun python -m agents.best_known; if not (a refactor "
        "checked with tools/bitwise.py), python -m agents.best_known --refingerprint")


def test_tasks_json_is_the_shipped_record_of_the_long_run():
    data = json.loads(TASKS_PATH.read_text())
    assert data["meta"]["generated_by"] == "python -m agents.best_known"
    for rec in data["tasks"]:
        run = rec["long_run"]
        assert run["evaluations"] >= 20 * rec["budget"]
        assert len(run["methods"]) >= 3
        assert sum(j["evaluations"] for js in run["methods"].values() for j in js) == run["evaluations"]


@pytest.mark.parametrize("task_id", IDS)
def test_gym_make_and_both_checkers_pass(task_id):
    from gymnasium.utils.env_checker import check_env
    from stable_baselines3.common.env_checker import check_env as sb3_check_env

    env = gym.make(task_id)
    assert isinstance(env.unwrapped, crash_env.tasks.TaskEnv)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        check_env(env.unwrapped)
        sb3_check_env(task(task_id).make_env(), warn=True)
    obs, _ = env.reset(seed=0)
    _, reward, terminated, _, info = env.step(env.action_space.sample())
    robust = task(task_id).robust
    assert terminated and info["task"] == task_id
    assert set(info["objectives"]) == ({"risk"} if robust else {"tcss", "lead_car_acceleration"})
    assert ("task_constraints" in info) == task(task_id).constrained


def test_a_task_fixes_its_arguments():
    with pytest.raises(ConfigError, match="a task fixes its arguments"):
        gym.make("TrainCrash-table4-v1", space="free")
    with pytest.raises(ConfigError, match="did you mean 'TrainCrash-table4-v1'"):
        task("TrainCrash-tabel4-v1")


def test_the_native_vector_env_serves_a_task():
    env = gym.make_vec("TrainCrash-extended-v1", num_envs=2, vectorization_mode="vector_entry_point")
    assert env.single_action_space.shape == (8,)
    assert env.unwrapped._setup.problem.fidelity == "fast"
    obs, _ = env.reset(seed=0)
    _, rewards, terminated, _, _ = env.step(np.zeros((2, 8), dtype=np.float32))
    assert terminated.all() and rewards[0] == rewards[1]


@pytest.mark.parametrize("task_id", [i for i in IDS if i != "TrainCrash-mo-v1"])
def test_the_stored_best_design_reproduces_the_best_known_value_bitwise(task_id):
    t = task(task_id)
    bk = t.record["best_known"]
    ev = t.evaluate(bk["design"])
    assert ev.values[0] == bk["value"]  # == on floats: the same model, the same number
    assert ev.feasible
    assert math.isfinite(bk["value"]) and bk["value"] < t.record["failure_tcss"]


def test_the_contextual_score_is_over_the_stored_contexts_and_takes_a_policy():
    t = task("TrainCrash-contextual-v1")
    bk = t.record["best_known"]
    assert len(t.scenarios()) == len(t.record["contexts"]) == 8
    seen = []

    def policy(scenario):
        seen.append(scenario)
        return bk["design"]

    assert t.evaluate(policy).values[0] == bk["value"]
    assert seen == t.record["contexts"]
    # the env scores a context as the task does: the config of reset(options={"scenario": ...})
    env = t.make_env()
    env.reset(options={"scenario": t.record["contexts"][0]})
    assert env._setup.config_for(t.design_space.complete(bk["design"]), env._scenario) == t.configs(bk["design"])[0]


def _pareto_2d_hypervolume(points, ref):
    """Independent 2-D hypervolume: sort by the first objective, sum the rectangles."""
    area, y_prev = 0.0, ref[1]
    for x, y in sorted(p for p in points if p[0] < ref[0] and p[1] < ref[1]):
        if y < y_prev:
            area += (ref[0] - x) * (y_prev - y)
            y_prev = y
    return area


def test_the_reference_front_reproduces_and_its_hypervolume_is_recomputed():
    t = task("TrainCrash-mo-v1")
    bk = t.record["best_known"]
    pts = [tuple(f["values"]) for f in bk["front"]]
    assert len(pts) >= 2
    # non-dominated, sorted by TCSS
    for a in pts:
        assert not any(b != a and b[0] <= a[0] and b[1] <= a[1] for b in pts)
    assert [p[0] for p in pts] == sorted(p[0] for p in pts)
    assert hypervolume(pts, t.record["reference_point"]) == bk["value"]
    assert bk["value"] == pytest.approx(_pareto_2d_hypervolume(pts, t.record["reference_point"]), rel=1e-12)
    for f in bk["front"][:: max(1, len(bk["front"]) // 6)]:  # a spread of the front, simulated again
        assert list(t.evaluate(f["design"]).values) == f["values"]


def test_a_constrained_task_reports_its_constraints_through_info():
    t = task("TrainCrash-constrained-v1")
    env = gym.make("TrainCrash-constrained-v1").unwrapped
    env.reset(seed=0)
    bk = t.record["best_known"]
    _, reward, _, _, info = env.step(t.design_space.encode(bk["design"]).astype(np.float32))
    assert set(info["task_constraints"]) == set(CONSTRAINTS)
    assert info["feasible"] == all(v <= 0 for v in info["task_constraints"].values())
    assert bk["constraints"] == t.evaluate(bk["design"]).constraints
    assert all(v <= 0 for v in bk["constraints"].values())


def test_a_robust_task_scores_a_design_by_the_risk_measure_over_its_fixed_sample():
    """The task's value is RobustProblem's (a problem built anew from the record, not the task's
    own), the env's reward is minus it, and CVaR_0.75 over 16 rows is the mean of the 4 largest
    TCSS (recomputed here from the rows)."""
    t = task("TrainCrash-robust-v1")
    r = t.record["robust"]
    assert r == {"measure": "cvar", "alpha": 0.75, "samples": 16, "seed": 0}
    bk = t.record["best_known"]
    ev = t.evaluate(bk["design"])
    rp = crash_env.problem(t.record["config"], t.record["space"], t.record["overrides"]).robust(
        r["measure"], r["alpha"], r["samples"], r["seed"], failure_tcss=t.record["failure_tcss"])
    sc = rp.evaluate(bk["design"])
    assert ev.values[0] == sc.value == bk["value"]
    assert len(ev.runs) == 16 and [x["sample"] for x in ev.runs] == list(range(16))
    assert sc.value == pytest.approx(float(np.mean(np.sort(sc.tcss)[-4:])), rel=1e-12)
    # the rows differ: a sample of the uncertain values, not 16 copies of the nominal run
    assert len(set(sc.tcss.tolist())) > 1
    env = gym.make("TrainCrash-robust-v1").unwrapped
    env.reset(seed=0)
    _, reward, terminated, _, info = env.step(t.design_space.encode(bk["design"]).astype(np.float32))
    design = info["design"]
    assert reward == -t.evaluate(design).values[0] == -info["robust"]["value"]
    assert info["robust"]["tcss"] == [float(x) for x in t.robust_problem.evaluate(design).tcss]
    with pytest.raises(ConfigError, match="no native vector env"):
        gym.make_vec("TrainCrash-robust-v1", num_envs=2, vectorization_mode="vector_entry_point")
