"""The fit and extrapolation helpers of benchmarks/baselines.py (no command is run, nothing timed).

The benchmark's default-budget times are a line through two measured wall times, evaluated at
the default's simulation count; these check that line and the counts PPO and SAC round to.
"""

from __future__ import annotations

import pytest

from benchmarks.baselines import (
    evaluate_simulations,
    extrapolate,
    fit_line,
    ppo_simulations,
    sac_simulations,
)


def test_two_points_give_the_line_through_them():
    startup, per_sim = fit_line([(4, 4.0 + 4 * 0.37), (12, 4.0 + 12 * 0.37)])
    assert startup == pytest.approx(4.0)
    assert per_sim == pytest.approx(0.37)
    assert extrapolate(startup, per_sim, 200) == pytest.approx(4.0 + 200 * 0.37)


def test_more_points_are_least_squares_and_order_does_not_matter():
    pts = [(128, 40.0), (256, 72.0), (512, 136.0)]  # exactly 8 + 0.25 n
    assert fit_line(pts) == pytest.approx((8.0, 0.25))
    assert fit_line(pts[::-1]) == pytest.approx((8.0, 0.25))
    s, k = fit_line([(0, 1.0), (10, 2.0), (10, 4.0)])  # noisy: through the means
    assert k == pytest.approx(0.2) and s == pytest.approx(1.0)


def test_one_simulation_count_is_refused():
    with pytest.raises(ValueError, match="two distinct"):
        fit_line([(8, 3.0), (8, 3.5)])


def test_simulation_counts_round_up_as_sb3_does():
    assert ppo_simulations(4096, 16, 8) == 4096
    assert ppo_simulations(200, 16, 8) == 256  # whole rollouts of 128
    assert ppo_simulations(8, 2, 8) == 16
    assert sac_simulations(2048, 4) == 2048
    assert sac_simulations(30, 4) == 32


def test_evaluate_one_seed_counts_each_method():
    ppo, sac = {"n_steps": 16, "n_envs": 8}, {"n_envs": 4}
    methods = ("random", "tpe", "gp", "cmaes", "ppo", "sac")
    # evaluate.py shrinks PPO's n_steps to budget // n_envs (at least 2) and caps it at the YAML's
    assert evaluate_simulations(8, methods, ppo, sac) == 4 * 8 + 16 + 8
    assert evaluate_simulations(24, methods, ppo, sac) == 4 * 24 + 24 + 24
    assert evaluate_simulations(200, methods, ppo, sac) == 4 * 200 + 256 + 200


def test_every_timed_command_plans_from_its_documented_command_line_and_agent_file():
    """plan() reads each command's budget from its flags and its agent YAML (the keys the agents
    read): the default budgets of docs/design-search.md, before anything is run."""
    from benchmarks.baselines import COMMANDS, plan

    planned = {c["name"]: plan(c) for c in COMMANDS if "skip" not in c}
    assert {n: p["default_budget"] for n, p in planned.items()} == {
        "optuna_tpe": 200, "optuna_nsga2": 400, "ppo_random": 4096, "sac": 2048, "evaluate": 200}
    assert all(p["default_sims"] >= p["default_budget"] for p in planned.values())
