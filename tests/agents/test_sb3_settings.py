"""The SB3 agent files speak the RL Baselines3 Zoo's keys (``n_timesteps``, ``policy``,
``normalize: {norm_obs, norm_reward, ...}``), passed to SB3 as they are; the keys they replace are
refused with the name to use."""

from __future__ import annotations

from pathlib import Path

import pytest

pytest.importorskip("stable_baselines3")

from agents import train_sb3  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]


@pytest.mark.parametrize("algo", ["ppo", "sac"])
def test_the_shipped_files_use_the_zoos_keys(algo):
    s = train_sb3.load_settings(ROOT / "configs" / "agents" / f"{algo}.yaml")
    assert s["training"]["n_timesteps"] == {"ppo": 4096, "sac": 2048}[algo]
    assert s["normalize"] == {"norm_obs": False, "norm_reward": True, "clip_reward": 10.0}
    assert s["hyperparameters"]["policy"] == "MlpPolicy"


def test_normalize_passes_to_vecnormalize_as_given(tmp_path):
    f = tmp_path / "a.yaml"
    f.write_text("algo: ppo\nnormalize: {norm_reward: true, clip_obs: 5.0}\n")
    assert train_sb3.load_settings(f)["normalize"] == {"norm_reward": True, "clip_obs": 5.0}  # VecNormalize's defaults for the rest
    f.write_text("algo: ppo\nnormalize: false\n")
    assert train_sb3.load_settings(f)["normalize"] == {"norm_obs": False, "norm_reward": False}
    f.write_text("algo: ppo\nnormalize: true\n")
    assert train_sb3.load_settings(f)["normalize"] == {}
    # no section: the default (rewards only), which --set extends
    assert train_sb3.load_settings(None, ["normalize.norm_obs=true"])["normalize"] == \
        {**train_sb3.DEFAULT_NORMALIZE, "norm_obs": True}
    with pytest.raises(SystemExit, match=r"normalize.norm_rewards: not a VecNormalize argument; did you mean 'norm_reward'"):
        train_sb3.load_settings(None, ["normalize.norm_rewards=true"])


def test_the_replaced_keys_are_refused_with_the_zoos_names(tmp_path):
    f = tmp_path / "old.yaml"
    f.write_text("algo: ppo\ntraining: {total_timesteps: 64}\nnormalize: {reward: true, obs: false}\n")
    with pytest.raises(SystemExit) as exc:
        train_sb3.load_settings(f)
    msg = str(exc.value)
    assert "training.total_timesteps: not a key; use training.n_timesteps (the RL Zoo's name" in msg
    assert "normalize.reward: not a key; use normalize.norm_reward" in msg
    assert "normalize.obs: not a key; use normalize.norm_obs" in msg
    assert train_sb3.load_settings(None, n_timesteps=64)["training"]["n_timesteps"] == 64  # --timesteps
