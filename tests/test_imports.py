"""Import hygiene: the physics side never loads the heavy front-end packages."""

from __future__ import annotations

import subprocess
import sys


def test_model_side_does_not_import_heavy_packages(paper_path):
    code = (
        "import sys, crash_env\n"
        f"cfg = crash_env.load_config({str(paper_path)!r})\n"
        "crash_env.vehicle_matrices(cfg, 0); crash_env.modal_analysis(cfg)\n"
        "heavy = [m for m in ('torch', 'optuna', 'stable_baselines3', 'matplotlib') if m in sys.modules]\n"
        "print(','.join(heavy))\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == ""


def test_unknown_public_name_says_so():
    import crash_env
    import pytest

    with pytest.raises(AttributeError, match="no attribute 'simulat'"):
        crash_env.simulat  # noqa: B018


def test_public_functions_are_functions_after_their_modules_are_imported():
    """``simulate`` and ``problem`` live in modules of other names (simulation, benchmark), so
    importing those modules never rebinds the package attribute to a module."""
    import types

    import crash_env
    import crash_env.benchmark
    import crash_env.simulation

    assert crash_env.simulate is crash_env.simulation.simulate
    assert crash_env.problem is crash_env.benchmark.problem
    assert not isinstance(crash_env.simulate, types.ModuleType)
    assert not isinstance(crash_env.problem, types.ModuleType)


def test_simulation_cli_and_env_work_without_the_rl_and_plots_extras(tmp_path):
    """The core install has no torch, SB3 or matplotlib: simulate, the CLI (with --no-plots) and an
    env step work with them blocked, and what needs them says which extra to install."""
    code = (
        "import sys, importlib.abc\n"
        "class Block(importlib.abc.MetaPathFinder):\n"
        "    def find_spec(self, name, path=None, target=None):\n"
        "        if name.split('.')[0] in ('torch', 'stable_baselines3', 'matplotlib'):\n"
        "            raise ModuleNotFoundError(f'No module named {name!r}', name=name)\n"
        "sys.meta_path.insert(0, Block())\n"
        "import gymnasium as gym, crash_env\n"
        "from crash_env import cli\n"
        "from crash_env.extras import MissingExtraError\n"
        "short = ['--set', 'scenario.end_time=0.02']\n"
        f"out = {str(tmp_path / 'out')!r}\n"
        "assert cli.main(['simulate', 'small', '--out', out, *short]) == 2\n"
        "assert cli.main(['simulate', 'small', '--out', out, '--no-plots', *short]) == 0\n"
        "env = gym.make('TrainCrash-v0', config='small', overrides={'scenario.end_time': 0.02})\n"
        "env.reset(seed=0); env.step(env.action_space.sample())\n"
        "from crash_env.vector import sb3_vec_env\n"
        "try:\n"
        "    sb3_vec_env(num_envs=1, config='small')\n"
        "except MissingExtraError as exc:\n"
        "    print('RL', exc)\n"
        "print('LOADED', [m for m in ('torch', 'stable_baselines3', 'matplotlib') if m in sys.modules])\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=600)
    assert out.returncode == 0, out.stderr[-3000:]
    assert "pip install 'crash-env[plots]'" in out.stderr  # the CLI's exit-2 message
    assert "pip install 'crash-env[rl]'" in out.stdout
    assert "LOADED []" in out.stdout
