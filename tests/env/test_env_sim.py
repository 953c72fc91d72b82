"""TrainCrash-v0 on real collision runs (configs/tiny.yaml: one cab car per trainset, 0.1 s):
reward = -TCSS of the run, the vector env and evaluate_batch give the single env's rewards design
for design (bitwise), the side view at largest crush."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import crash_env
from crash_env.env import TrainCrashEnv
from crash_env.vector import TrainCrashVectorEnv

#: configs/tiny.yaml (one cab car per trainset and 0.1 s, smaller than configs/small.yaml, to keep
#: the suite short): the heading interface's collision
TINY = Path(__file__).resolve().parents[2] / "configs" / "tiny.yaml"

ACTIONS = np.array([[-1.0, -1.0, -0.5], [0.3, 0.6, 0.5], [1.0, 1.0, 1.0]], dtype=np.float32)


@pytest.fixture(scope="module")
def small_config():
    return crash_env.load_config(TINY)


@pytest.fixture(scope="module")
def single_runs(small_config):
    env = TrainCrashEnv(config=small_config, render_mode="rgb_array")
    env.reset(seed=0)
    runs = [env.step(a) for a in ACTIONS]
    return env, runs


def test_reward_is_minus_tcss_of_the_run(single_runs):
    env, runs = single_runs
    for (_, reward, terminated, truncated, info), a in zip(runs, ACTIONS):
        assert type(reward) is float and terminated is True and truncated is False
        if info["penalised"]:
            assert reward == -1000.0 and info["tcss"] is None
        else:
            assert info["status"] in ("end_time", "collision_over")
            assert reward == -info["tcss"] and np.isfinite(reward)
            assert set(info["vss"]) == {"moving A1", "standing A1"}
            assert info["indicators"]["moving A1"]["acceleration"] > 0
        assert info["design"] == env.design_space.decode(a)
    # the designs differ, and so do their collisions
    assert len({r[1] for r in runs}) == len(runs)


def test_vector_env_and_evaluate_batch_match_the_single_env_bitwise(single_runs, small_config):
    _, runs = single_runs
    venv = TrainCrashVectorEnv(num_envs=len(ACTIONS), config=small_config, threads=2)
    venv.reset(seed=0)
    _, rewards, term, trunc, infos = venv.step(ACTIONS)
    assert term.all() and not trunc.any()
    for i, run in enumerate(runs):
        assert rewards[i] == run[1], i  # same design, same reward, batch position irrelevant
        assert infos["status"][i] == run[4]["status"]
    designs = [run[4]["design"] for run in runs[:2]]
    results = crash_env.evaluate_batch(designs, space="table4", config=small_config)
    assert [-r.tcss for r in results] == [run[1] for run in runs[:2]]


def test_render_shows_the_largest_crush(single_runs):
    env, runs = single_runs
    img = env.render()
    assert img.dtype == np.uint8 and img.shape[2] == 3 and img.std() > 0
    from crash_env.model.train import train_layout
    from crash_env.plots.side_view import largest_crush_state

    t, dx, dz, pitch = largest_crush_state(train_layout(env._last_config), env._last_result)
    assert 0.0 < t <= 0.1
    assert dx[0] > 0.1  # the moving car has travelled towards the standing one


# ---- contextual (random-scenario) batches on real runs: structure independent of the scenario ------
RANDOM = dict(config="small", space="table4", scenario="random",
              scenario_ranges={"impact_speed": [10.0, 60.0 / 3.6], "carbody_raise": [0.0, 0.01],
                               "carbody_pitch": [-0.0002, 0.0002], "carbody_yaw": 0.0})


def _one_by_one(scenarios, actions):
    env = TrainCrashEnv(**RANDOM)
    out = []
    for s, a in zip(scenarios, actions):
        env.reset(options={"scenario": s})
        out.append(env.step(a))
    return out


def test_random_scenario_batches_mix_speeds_and_match_one_by_one_runs_bitwise():
    """The reported crash: gym.make_vec / sb3_vec_env with scenario="random" failed once two
    speeds met in one batch (the track section, and every array shape, followed the speed).
    Real simulations on configs/small.yaml, each compared bitwise with the same design and
    context run alone."""
    import gymnasium as gym

    from crash_env.vector import sb3_vec_env

    actions = np.array([[-0.4, 0.2, -0.5], [0.5, -0.3, 0.5]], dtype=np.float32)
    venv = gym.make_vec("TrainCrash-v0", num_envs=2, vectorization_mode="vector_entry_point", threads=2, **RANDOM)
    venv.reset(seed=3)
    scenarios = [dict(s) for s in venv.unwrapped._scenarios]
    assert len({s["impact_speed"] for s in scenarios}) == 2  # two speeds in one batch
    _, rewards, _, _, infos = venv.step(actions)
    single = _one_by_one(scenarios, actions)
    for i, (_, r, _, _, info) in enumerate(single):
        assert info["status"] in ("end_time", "collision_over"), info["status"]
        assert rewards[i] == r  # bitwise
        assert infos["final_info"]["tcss"][i] == info["tcss"]
        assert info["scenario"] == scenarios[i]
        assert infos["final_info"]["scenario"]["impact_speed"][i] == scenarios[i]["impact_speed"]

    sb3 = sb3_vec_env(num_envs=2, threads=2, **RANDOM)
    sb3.seed(5)
    sb3.reset()
    scenarios = [dict(s["scenario"]) for s in sb3.reset_infos]
    assert len({s["impact_speed"] for s in scenarios}) == 2
    sb3.step_async(actions)
    _, rewards, dones, infos = sb3.step_wait()
    single = _one_by_one(scenarios, actions)
    for i, (_, r, _, _, info) in enumerate(single):
        assert np.float32(r) == rewards[i] and dones[i]
        assert infos[i]["tcss"] == info["tcss"] and infos[i]["indicators"] == info["indicators"]
