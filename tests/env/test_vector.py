"""The native vector env and the SB3 adapter, with the stand-in simulate (fake_sim)."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import crash_env
from crash_env.config import ConfigError
from crash_env.design import DesignError
from crash_env.env import TrainCrashEnv
from crash_env.vector import TrainCrashVectorEnv, sb3_vec_env


def test_make_vec_gives_the_native_batched_env(fake_sim):
    venv = gym.make_vec("TrainCrash-v0", num_envs=3, vectorization_mode="vector_entry_point", space="free")
    assert isinstance(venv, TrainCrashVectorEnv)
    assert venv.action_space.shape == (3, 4) and venv.observation_space.shape == (3, 4)
    obs, _ = venv.reset(seed=0)
    obs2, rewards, term, trunc, infos = venv.step(venv.action_space.sample())
    assert fake_sim.batch_sizes == [3]  # one batched call, not three
    assert term.dtype == bool and term.all() and not trunc.any()
    assert np.array_equal(infos["final_obs"][0], obs[0]) and infos["_final_obs"].all()


def test_vector_rewards_equal_single_env_rewards_design_for_design(fake_sim):
    n = 5
    venv = TrainCrashVectorEnv(num_envs=n)
    venv.reset(seed=0)
    rng = np.random.default_rng(1)
    actions = rng.uniform(-1.2, 1.2, (n, 3)).astype(np.float32)
    actions[2, 0] = 1.0  # one failed (penalised) design in the batch
    _, rewards, _, _, infos = venv.step(actions)
    env = TrainCrashEnv()
    env.reset(seed=0)
    for i in range(n):
        _, r, _, _, info = env.step(actions[i])
        assert rewards[i] == r
        assert infos["status"][i] == info["status"]
        assert infos["design"]["tube_force"][i] == info["design"]["tube_force"]
    assert infos["status"][2] == "diverged" and rewards[2] == -1000.0


def test_random_contexts_same_step_autoreset(fake_sim):
    venv = TrainCrashVectorEnv(num_envs=4, scenario="random")
    obs, _ = venv.reset(seed=7)
    assert len({tuple(o) for o in obs}) == 4
    nxt, _, _, _, infos = venv.step(np.zeros((4, 3), dtype=np.float32))
    assert np.array_equal(np.stack(infos["final_obs"]), obs)
    assert not np.array_equal(nxt, obs)  # new contexts in the same step
    for i in range(4):
        assert infos["scenario"]["impact_speed"][i] == infos["final_info"]["scenario"]["impact_speed"][i]
    again, _ = TrainCrashVectorEnv(num_envs=4, scenario="random").reset(seed=7)
    assert np.array_equal(again, obs)


def test_bad_batches_are_refused_naming_the_row(fake_sim):
    venv = TrainCrashVectorEnv(num_envs=2)
    venv.reset(seed=0)
    a = np.zeros((2, 3), dtype=np.float32)
    a[1, 2] = np.nan
    with pytest.raises(DesignError, match=r"actions\[1\]: action\[2\] \(intermediate_overload\) = nan"):
        venv.step(a)
    with pytest.raises(DesignError, match=r"actions shape = \(3, 3\): must be \(num_envs, 3\) = \(2, 3\)"):
        venv.step(np.zeros((3, 3), dtype=np.float32))
    with pytest.raises(ConfigError, match="num_envs = 0: must be an integer >= 1"):
        TrainCrashVectorEnv(num_envs=0)
    with pytest.raises(ConfigError, match="threads = -1"):
        TrainCrashVectorEnv(num_envs=1, threads=-1)


def test_sb3_adapter(fake_sim):
    from stable_baselines3.common.vec_env import VecEnv

    vec = sb3_vec_env(num_envs=3, scenario="random")
    assert isinstance(vec, VecEnv) and vec.num_envs == 3
    vec.seed(11)
    obs = vec.reset()
    assert obs.shape == (3, 4) and obs.dtype == np.float32
    vec.step_async(np.zeros((3, 3), dtype=np.float32))
    obs2, rewards, dones, infos = vec.step_wait()
    assert rewards.dtype == np.float32 and dones.all() and len(infos) == 3
    for i in range(3):
        assert np.array_equal(infos[i]["terminal_observation"], obs[i])
        assert infos[i]["TimeLimit.truncated"] is False
    vec.seed(11)
    assert np.array_equal(vec.reset(), obs)  # seeding reproduces the contexts


def test_evaluate_batch_takes_physical_designs(fake_sim):
    designs = [{"tube_force": f, "tube_stroke": s} for s, f in crash_env.design.TABLE4_SCHEMES]
    results = crash_env.evaluate_batch(designs, space="free")
    assert fake_sim.batch_sizes == [6] and len(results) == 6
    base = crash_env.resolve_config("paper")
    for d, r in zip(designs, results):
        cfg = crash_env.load_config(base, {"devices.heading_coupler.collapse_tube.force": d["tube_force"],
                                           "devices.heading_coupler.collapse_tube.stroke": d["tube_stroke"],
                                           "devices.heading_coupler.shear_force":
                                               crash_env.shear_force_for(d["tube_force"])})
        assert r.tcss == fake_sim.tcss(cfg)
    with pytest.raises(DesignError) as err:
        crash_env.evaluate_batch([{"tube_force": 1.2e6}, {"tube_forse": 1.2e6}, {"tube_stroke": float("nan")}],
                                 space="free")
    assert "designs[1]: 'tube_forse'" in str(err.value) and "designs[2]: tube_stroke = nan" in str(err.value)
    assert fake_sim.batch_sizes == [6]  # nothing ran for the bad batch
    with pytest.raises(DesignError, match="must be a list of dicts"):
        crash_env.evaluate_batch({"tube_force": 1.2e6})
    assert crash_env.evaluate_batch([]) == []
