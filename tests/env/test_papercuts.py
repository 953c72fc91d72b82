"""The env side's small promises: TrainCrash-v0 registered by ``gymnasium.register`` at ``import
crash_env`` (no import hook), the vector env's reset info per sub-env as the single env's,
``evaluate_batch`` in the env's design space by default."""

from __future__ import annotations

import inspect
import subprocess
import sys

import numpy as np

import crash_env
from crash_env.env import TrainCrashEnv
from crash_env.vector import TrainCrashVectorEnv


def test_import_crash_env_registers_with_gymnasium_and_installs_no_import_hook():
    code = ("import sys\n"
            "hooks = len(sys.meta_path)\n"
            "import crash_env, gymnasium as gym\n"
            "assert len(sys.meta_path) == hooks, sys.meta_path\n"
            "spec = gym.spec('TrainCrash-v0')\n"
            "print(spec.entry_point, spec.vector_entry_point)\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert out.returncode == 0, out.stderr[-2000:]
    assert out.stdout.split() == ["crash_env.env:TrainCrashEnv", "crash_env.vector:TrainCrashVectorEnv"]


def test_vector_reset_info_is_the_single_envs_per_sub_env():
    venv = TrainCrashVectorEnv(num_envs=3, scenario="random")
    obs, info = venv.reset(seed=4)
    single = TrainCrashEnv(scenario="random")
    _, one = single.reset(seed=4)
    assert set(info) == {"scenario", "_scenario"} and info["_scenario"].tolist() == [True] * 3
    names = set(one["scenario"])
    assert {k for k in info["scenario"] if not k.startswith("_")} == names
    for i in range(3):
        given = {n: float(info["scenario"][n][i]) for n in names}
        _, again = single.reset(options={"scenario": given})
        assert again["scenario"] == given
        assert np.array_equal(single._obs, obs[i])  # the info describes the context observed
    # a given scenario: every sub-env reports it
    _, info = venv.reset(options={"scenario": one["scenario"]})
    assert all(info["scenario"][n].tolist() == [one["scenario"][n]] * 3 for n in names)


def test_evaluate_batch_defaults_to_the_envs_design_space(fake_sim):
    env_space = inspect.signature(TrainCrashEnv).parameters["space"].default
    for f in (crash_env.evaluate_batch, crash_env.batch.design_configs):
        assert inspect.signature(f).parameters["space"].default == env_space == "table4"
    design = {"tube_force": 1.6e6}
    (cfg,) = crash_env.batch.design_configs([design])
    table4 = crash_env.design_space("table4")
    base = crash_env.resolve_config("paper")
    assert cfg == crash_env.load_config(base, table4.overrides(design, partial=True))
    assert cfg.devices.heading_coupler.collapse_tube.stroke != base.devices.heading_coupler.collapse_tube.stroke
    (res,) = crash_env.evaluate_batch([design])
    assert res.tcss == fake_sim.tcss(cfg)
