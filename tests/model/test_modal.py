"""Modal analysis and its CLI."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest

import crash_env


@pytest.fixture(scope="module")
def modal(paper_config):
    return crash_env.modal_analysis(paper_config)


def test_every_rigid_body_like_mode_is_found_and_named(modal):
    for car_type, modes in modal.vehicles.items():
        names = [m.name for m in modes]
        assert len(modes) == 18
        for word in ("carbody bounce", "carbody pitch", "carbody yaw", "carbody longitudinal"):
            assert names.count(word) == 1, (car_type, names)
        assert sum("lower sway" in n for n in names) == 1
        assert sum("upper sway" in n for n in names) == 1
        lower = next(m for m in modes if "lower sway" in m.name)
        upper = next(m for m in modes if "upper sway" in m.name)
        assert lower.frequency < upper.frequency
        for motion in ("bounce", "pitch", "roll", "yaw", "lateral", "longitudinal"):
            assert sum(n.startswith("bogie " + motion) for n in names) == 2, (motion, names)
        freqs = [m.frequency for m in modes]
        assert freqs == sorted(freqs) and freqs[0] > 0.3
        for m in modes:
            assert sum(m.shares.values()) == pytest.approx(1.0)


def test_bogie_yaw_against_its_hand_value(paper_config, modal):
    """Frames held by the wheelsets and the (much softer) secondary: bogie yaw stiffness
    2 k_ssx d_ss^2 + 4 k_psx d_ps^2 + 4 k_psy l_bg^2 (Table A1 (33,33)) on I_bgz."""
    s = paper_config.suspension
    b = paper_config.bogie_types["trailer"]
    k = (2 * s.secondary.stiffness.x * s.secondary.lateral_half_spacing**2
         + 4 * s.primary.stiffness.x * s.primary.lateral_half_spacing**2
         + 4 * s.primary.stiffness.y * b.half_wheelbase**2)
    hand = np.sqrt(k / b.frame.yaw_inertia) / (2 * np.pi)
    yaw = [m.frequency for m in modal.vehicles["cab_car"] if m.name.startswith("bogie yaw")]
    assert yaw[0] == pytest.approx(hand, rel=0.01)


def test_track_frequencies(modal):
    assert modal.track_vertical.shape == (6,) and modal.track_lateral.shape == (6,)
    assert np.all(np.diff(modal.track_vertical) >= -1e-9)
    # lowest vertical: rail and sleepers on the ground, bounded by the sleeper-on-ground value
    assert 20 < modal.track_vertical[0] < 200


@pytest.mark.slow
def test_cli_modes_prints_the_table(paper_path, capsys):
    out = subprocess.run([sys.executable, "-m", "crash_env.cli", "modes", str(paper_path)],
                         capture_output=True, text=True, check=True)
    assert "car type cab_car" in out.stdout and "carbody bounce" in out.stdout
    assert "track section" in out.stdout and "vertical [Hz]" in out.stdout
    from crash_env import cli  # the refusal in this process: the entry point is checked above

    assert cli.main(["modes", str(paper_path), "--track-modes", "0"]) == 2
    assert "--track-modes = 0: must be >= 1" in capsys.readouterr().err
