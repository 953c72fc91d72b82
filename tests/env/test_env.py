"""TrainCrash-v0 conformance with a stand-in simulate (fake_sim, tests/env/conftest.py): the
checkers, determinism, pickling, reward and info plumbing, the penalty, bad input."""

from __future__ import annotations

import pickle
import subprocess
import sys
import warnings

import gymnasium as gym
import numpy as np
import pytest

import crash_env
from crash_env.config import ConfigError
from crash_env.design import DesignError
from crash_env.env import CONTEXT, FAILURE_TCSS, TrainCrashEnv


@pytest.mark.parametrize("scenario", ["fixed", "random"])
def test_gymnasium_check_env_passes_without_warnings(fake_sim, scenario):
    from gymnasium.utils.env_checker import check_env

    env = gym.make("TrainCrash-v0", scenario=scenario)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        check_env(env.unwrapped)


@pytest.mark.parametrize("scenario", ["fixed", "random"])
@pytest.mark.parametrize("space", ["table4", "free"])
def test_sb3_check_env_passes_without_warnings(fake_sim, scenario, space):
    from stable_baselines3.common.env_checker import check_env

    with warnings.catch_warnings():
        warnings.simplefilter("error")
        check_env(TrainCrashEnv(scenario=scenario, space=space), warn=True)


def test_one_step_episode_and_python_types(fake_sim):
    env = TrainCrashEnv()
    obs, info = env.reset(seed=0)
    assert obs.dtype == np.float32 and obs in env.observation_space
    action = np.array([0.0, -0.5, -0.2], dtype=np.float32)
    obs2, reward, terminated, truncated, info = env.step(action)
    assert type(reward) is float and terminated is True and truncated is False
    assert np.array_equal(obs, obs2)  # the context is repeated: in-space, never bootstrapped
    d = env.design_space.decode(action)
    cfg = crash_env.load_config(env.base_config, env.design_space.overrides(d))
    assert reward == -fake_sim.tcss(cfg)
    assert info["status"] == "ok" and info["tcss"] == -reward and not info["penalised"]
    assert info["design"] == d and info["design"]["intermediate_overload"] == "instability"
    assert info["indicators"]["moving A1"] == {"wheel_lift": 0.001, "car_end_crush": 0.02, "acceleration": 30.0,
                                               "acceleration_signed": 0.0, "mean_deceleration": 0.0,
                                               "survival_space": 0.0}
    assert info["energy"]["balance_error"] == 1e-4
    assert info["scenario"]["impact_speed"] == pytest.approx(48 / 3.6)


def test_fixed_observation_is_the_normalised_paper_scenario(fake_sim):
    obs, _ = TrainCrashEnv().reset(seed=0)
    lo, hi = CONTEXT["impact_speed"][2]
    assert obs[0] == pytest.approx(2 * (48 / 3.6 - lo) / (hi - lo) - 1, abs=1e-6)
    assert np.all(obs[1:] == 0.0)


def test_same_seed_and_action_give_the_identical_reward(fake_sim):
    a = np.array([0.3, 0.1, 0.7], dtype=np.float32)
    rewards = []
    for _ in range(2):
        env = TrainCrashEnv(scenario="random")
        env.reset(seed=42)
        rewards.append(env.step(a)[1])
    assert rewards[0] == rewards[1]
    env.reset(seed=43)
    assert env.step(a)[1] != rewards[0]  # another context, another collision


def test_random_scenarios_stay_in_their_ranges_and_reach_the_config(fake_sim):
    env = TrainCrashEnv(scenario="random", scenario_ranges={"impact_speed": [11.0, 12.0], "carbody_yaw": 0.001})
    env.reset(seed=3)
    seen = []
    for _ in range(20):
        _, info = env.reset()
        s = info["scenario"]
        assert 11.0 <= s["impact_speed"] <= 12.0 and s["carbody_yaw"] == 0.001
        assert 0.0 <= s["carbody_raise"] <= 0.08
        seen.append(s["impact_speed"])
        _, r, *_, sinfo = env.step(np.zeros(3, dtype=np.float32))
        assert sinfo["scenario"] == s
    assert len(set(seen)) == 20


def test_reset_options_set_a_scenario(fake_sim):
    env = TrainCrashEnv()
    _, info = env.reset(options={"scenario": {"impact_speed": 10.0}})
    assert info["scenario"]["impact_speed"] == 10.0
    r10 = env.step(np.zeros(3, dtype=np.float32))[1]
    env.reset(options={"scenario": {"impact_speed": 13.0}})
    assert env.step(np.zeros(3, dtype=np.float32))[1] == pytest.approx(r10 - 0.03)
    # faster than the track section is sized for (track.max_impact_speed = 48 km/h on paper): refused
    with pytest.raises(ConfigError, match=r"impact_speed = 15.0: must be <= 13.3333 m/s, the fastest impact"):
        env.reset(options={"scenario": {"impact_speed": 15.0}})
    env15 = TrainCrashEnv(overrides={"track.max_impact_speed": 15.0})
    env15.reset(options={"scenario": {"impact_speed": 15.0}})
    assert env15.step(np.zeros(3, dtype=np.float32))[1] == pytest.approx(r10 - 0.05)
    with pytest.raises(ConfigError, match=r"options\['scenario'\].impact_speed = 40.0: must be a finite number in \[5.0, 25.0\] m/s"):
        env.reset(options={"scenario": {"impact_speed": 40.0}})
    with pytest.raises(ConfigError, match="did you mean 'carbody_yaw'"):
        env.reset(options={"scenario": {"carbody_yew": 0.0}})


def test_failed_run_gets_the_documented_finite_penalty(fake_sim):
    env = TrainCrashEnv(failure_tcss=250.0)
    env.reset(seed=0)
    # a = 1 decodes to 2.0 MN, above the fake's divergence threshold
    _, reward, terminated, truncated, info = env.step(np.array([1.0, 0.0, 0.0], dtype=np.float32))
    assert reward == -250.0 and terminated is True and truncated is False
    assert info["status"] == "diverged" and info["penalised"] and info["tcss"] is None
    assert info["energy"]["balance_error"] is None  # no NaN leaks into info
    env = TrainCrashEnv()
    env.reset(seed=0)
    assert env.step(np.array([1.0, 0.0, 0.0], dtype=np.float32))[1] == -FAILURE_TCSS == -1000.0


def test_bad_actions_get_clear_errors_before_any_run(fake_sim, monkeypatch):
    env = TrainCrashEnv()
    env.reset(seed=0)
    import crash_env.simulation as sim

    def boom(*a, **k):
        raise AssertionError("simulate must not run for a bad action")

    monkeypatch.setattr(sim, "simulate", boom)
    for action, match in [
        (np.array([np.nan, 0, 0], dtype=np.float32), r"action\[0\] \(tube_force\) = nan: must be finite"),
        (np.zeros(2, dtype=np.float32), r"action shape = \(2,\): must be \(3,\)"),
        (np.array(["0", "0", "0"]), "action dtype = <U1"),
    ]:
        with pytest.raises(DesignError, match=match):
            env.step(action)


def test_out_of_range_action_is_clipped_and_flagged(fake_sim):
    env = TrainCrashEnv()
    env.reset(seed=0)
    _, r_clip, *_, info = env.step(np.array([-5.0, 0.0, -0.5], dtype=np.float32))
    _, r_edge, *_, info_edge = env.step(np.array([-1.0, 0.0, -0.5], dtype=np.float32))
    assert info["action_clipped"] and not info_edge["action_clipped"]
    assert r_clip == r_edge and info["design"]["tube_force"] == 1.05e6


def test_float64_actions_are_accepted(fake_sim):
    env = TrainCrashEnv()
    env.reset(seed=0)
    a32 = np.array([0.25, -0.5, 0.5], dtype=np.float32)
    r32 = env.step(a32)[1]
    assert env.step(a32.astype(np.float64))[1] == r32


def test_step_before_reset_is_refused(fake_sim):
    with pytest.raises(gym.error.ResetNeeded, match="call reset"):
        TrainCrashEnv().step(np.zeros(3, dtype=np.float32))


def test_env_pickles_and_the_copy_behaves_the_same(fake_sim):
    env = TrainCrashEnv(scenario="random")
    env.reset(seed=5)
    clone = pickle.loads(pickle.dumps(env))
    a = np.array([0.1, 0.2, 0.3], dtype=np.float32)
    (o1, r1, *_), (o2, r2, *_) = clone.step(a), env.step(a)
    assert np.array_equal(o1, o2) and r1 == r2
    assert clone.reset()[1] == env.reset()[1]  # the generator state travelled too


def test_bad_arguments_are_refused_at_construction():
    with pytest.raises(ConfigError, match=r"scenario = 'randm': must be one of \['fixed', 'random'\]"):
        TrainCrashEnv(scenario="randm")
    with pytest.raises(ConfigError, match=r"scenario_ranges.impact_speed = \[10.0, 30.0\]: must lie within"):
        TrainCrashEnv(scenario="random", scenario_ranges={"impact_speed": [10.0, 30.0]})
    with pytest.raises(ConfigError, match="did you mean 'carbody_pitch'"):
        TrainCrashEnv(scenario_ranges={"carbody_pich": [0, 0]})
    with pytest.raises(ConfigError, match="render_mode = 'human'"):
        TrainCrashEnv(render_mode="human")
    with pytest.raises(ConfigError, match="failure_tcss = nan"):
        TrainCrashEnv(failure_tcss=float("nan"))
    with pytest.raises(ConfigError, match="config 'papr': no such named config"):
        TrainCrashEnv(config="papr")
    with pytest.raises(ConfigError, match="no key 'devices.stops.stifness'"):
        TrainCrashEnv(space={"variables": {"k": {"key": "devices.stops.stifness", "low": 1e6, "high": 2e6}}})
    with pytest.raises(ConfigError, match=r"scenario.impact_speed = 30.0: outside the observation's normalisation"):
        TrainCrashEnv(overrides={"scenario.impact_speed": 30.0, "track.max_impact_speed": 30.0})
    with pytest.raises(ConfigError, match=r"scenario.impact_speed = 30: must be <= track.max_impact_speed"):
        TrainCrashEnv(overrides={"scenario.impact_speed": 30.0})


def test_render_rgb_array(fake_sim):
    env = gym.make("TrainCrash-v0", render_mode="rgb_array")
    env.reset(seed=0)
    img = env.render()
    assert img.dtype == np.uint8 and img.ndim == 3 and img.shape[2] == 3
    assert img.std() > 0  # something is drawn
    env.step(np.zeros(3, dtype=np.float32))
    assert env.render().shape == img.shape


def test_make_by_module_id_and_import_orders():
    code = {
        "module id": "import gymnasium as gym; e = gym.make('crash_env:TrainCrash-v0'); print(type(e.unwrapped).__name__)",
        "crash_env first": "import crash_env, gymnasium as gym; print(type(gym.make('TrainCrash-v0').unwrapped).__name__)",
        "gymnasium first": "import gymnasium as gym, crash_env; print(type(gym.make('TrainCrash-v0').unwrapped).__name__)",
    }
    for what, c in code.items():
        out = subprocess.run([sys.executable, "-c", c], capture_output=True, text=True)
        assert out.returncode == 0, (what, out.stderr[-2000:])
        assert out.stdout.strip() == "TrainCrashEnv", what


def test_import_crash_env_stays_light():
    """``import crash_env`` loads gymnasium (to register TrainCrash-v0) and nothing heavier."""
    code = ("import sys, crash_env\n"
            "print(','.join(m for m in ('optuna', 'torch', 'stable_baselines3', 'matplotlib', 'numba', 'crash_env.env')"
            " if m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == ""
    code = "import sys, crash_env.env\nprint(','.join(m for m in ('optuna', 'torch', 'stable_baselines3', 'matplotlib') if m in sys.modules))"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == ""


def test_default_random_ranges_keep_the_fixed_mode_track_section():
    """The default random speeds end at paper.yaml's 48 km/h (the speed its track section is sized
    for), so a random-mode env builds the same base config as the fixed-mode one: a 48 km/h
    context scores exactly as in the fixed mode (docs/benchmark.md)."""
    from crash_env.benchmark import CONDITIONS

    fixed, rnd = TrainCrashEnv(), TrainCrashEnv(scenario="random")
    assert CONDITIONS["impact_speed"][3][1] == fixed.base_config.track.max_impact_speed
    assert rnd.base_config == fixed.base_config
    lo, hi = CONDITIONS["carbody_raise"][3]
    assert (lo, hi) == (0.0, 0.04)  # up to EN 15227 scenario 1's 40 mm offset
