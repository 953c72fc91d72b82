"""crash_env.problem (crash_env.benchmark): one declaration of the benchmark (design space in physical units,
conditions, objectives, constraints) shared by the env and the Optuna baseline; the failure
penalties and the constraint values in info."""

from __future__ import annotations

import math

import numpy as np
import pytest

import crash_env
from crash_env.env import CONTEXT, TrainCrashEnv
from crash_env.benchmark import CONDITIONS, OBJECTIVES, failure_penalty
from crash_env.vector import TrainCrashVectorEnv


def test_problem_declares_space_conditions_objectives():
    p = crash_env.problem("paper", "table4")
    rows = {r["name"]: r for r in p.variables()}
    assert rows["tube_force"]["unit"] == "N" and rows["tube_force"]["bounds"] == (1.05e6, 2.0e6)
    assert rows["tube_force"]["hard"] == (1.01e6, 3.0e6) and rows["tube_force"]["recommended"] == (1.05e6, 2.0e6)
    assert rows["intermediate_overload"]["choices"] == ["instability", "shear"]
    assert list(p.conditions) == list(CONDITIONS) and CONTEXT is CONDITIONS  # one declaration
    assert p.conditions["impact_speed"]["value"] == pytest.approx(48 / 3.6)
    assert list(p.objectives) == ["tcss", "lead_car_acceleration"] == list(OBJECTIVES)
    d = p.random_design(0)
    assert d == p.random_design(np.random.default_rng(0)) and p.check_constraints(d) == []
    assert d["tube_stroke"] == pytest.approx(1.95e6 / d["tube_force"])
    bad = p.check_constraints({"tube_force": 5e6, "anti_climber_force": 1e6, "intermediate_overload": "shear"})
    assert bad == ["tube_force = 5e+06: outside the hard bounds [1.01e+06, 3e+06] N"]
    assert "missing" in p.check_constraints({})[0]
    # the env serves the same problem
    assert TrainCrashEnv().problem.design_space == p.design_space


def test_extended_space_is_declared_and_every_corner_is_a_valid_config():
    p = crash_env.problem("paper", "extended")
    assert p.design_space.dim == 8
    for v in p.design_space.variables:
        if v.choices is None:
            assert v.hard[0] <= v.recommended[0] <= v.low < v.high <= v.recommended[1] <= v.hard[1], v.name
    for corner in (-1.0, 1.0):
        d = p.design_space.decode(np.full(8, corner))
        assert p.check_constraints(d) == [], d
        cfg = p.config_for(d)
        ic = cfg.devices.intermediate_coupler
        assert ic.shear_force == pytest.approx(crash_env.shear_force_for(ic.collapse_tube.force))
    with pytest.raises(crash_env.ConfigError, match="penalty = 'wrost': must be one of"):
        TrainCrashEnv(penalty="wrost")


def test_penalties_fixed_and_relative_to_the_worst_scored_run(fake_sim):
    assert failure_penalty("fixed", 1000.0, 40.0) == 1000.0
    assert failure_penalty("worst", 1000.0, None) == 1000.0 and failure_penalty("worst", 1000.0, 40.0) == 60.0
    good = np.zeros(3, np.float32)
    bad = np.array([1.0, 0.0, 0.0], np.float32)  # tube force 2 MN: the fake diverges
    env = TrainCrashEnv(penalty="worst")
    env.reset(seed=0)
    _, r_first_fail, *_, info = env.step(bad)
    assert r_first_fail == -1000.0 and info["penalised"] and info["penalty"] == "worst"
    _, r_good, *_ = env.step(good)
    _, r_fail, *_, info = env.step(bad)
    assert r_fail == pytest.approx(1.5 * r_good) and info["status"] == "diverged" and info["tcss"] is None
    venv = TrainCrashVectorEnv(num_envs=2, penalty="worst")
    venv.reset(seed=0)
    _, rewards, *_ = venv.step(np.stack([bad, good]))
    assert rewards[0] == pytest.approx(1.5 * rewards[1])  # the batch's scored runs count first


def test_constraint_values_on_a_real_run():
    env = TrainCrashEnv(config="small")
    env.reset(seed=0)
    *_, info = env.step(np.zeros(3, np.float32))
    c = info["constraints"]
    assert set(c) == {"wheel_lift", "override", "anti_climber_overlap", "survival_space", "offset", "rotation", "max"}
    r = crash_env.simulate(env._last_config)
    limit = r.settings["derailment_lift_m"]
    assert limit == pytest.approx(r.settings["flange_height_m"])  # the default: the flange height itself
    lift = max(v["wheel_lift"] for v in info["indicators"].values())
    assert c["wheel_lift"] == pytest.approx(lift / limit)
    assert c["override"] == pytest.approx(r.verdicts["override"].value / r.settings["override_motion_limit_m"])
    assert c["survival_space"] == pytest.approx(r.verdicts["survival_space"].value / r.settings["survival_space_limit_m"])
    assert all(math.isfinite(x) and x >= 0 for x in c.values())
    assert info["constraint"] == pytest.approx(c["max"] - 1.0)
