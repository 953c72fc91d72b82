"""Design spaces: decoding rule, round trips, bounds and warnings, YAML, Optuna distributions."""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest

import crash_env
from crash_env.design import (BUILTIN_VARIABLES, TABLE4_ENERGY, TABLE4_SCHEMES, DesignError, DesignWarning,
                              design_space)


def test_table4_energy_matches_the_papers_schemes():
    # Table 4 keeps force x stroke constant; our tied energy must reproduce every scheme's stroke
    for stroke, force in TABLE4_SCHEMES:
        assert TABLE4_ENERGY / force == pytest.approx(stroke, rel=0.01)


def test_builtin_spaces_shapes_and_box():
    t4, free = design_space("table4"), design_space("free")
    assert t4.names == ("tube_force", "anti_climber_force", "intermediate_overload")
    assert free.names == ("tube_force", "tube_stroke", "anti_climber_force", "intermediate_overload")
    box = t4.action_space()
    assert box.shape == (3,) and box.dtype == np.float32
    assert np.all(box.low == -1) and np.all(box.high == 1)


def test_decode_ends_and_middle_of_each_range():
    s = design_space("free")
    lo = s.decode(-np.ones(4, dtype=np.float32))
    hi = s.decode(np.ones(4, dtype=np.float32))
    mid = s.decode(np.zeros(4, dtype=np.float32))
    assert (lo["tube_force"], hi["tube_force"]) == (1.05e6, 2.0e6)
    assert (lo["tube_stroke"], hi["tube_stroke"]) == (0.8, 2.0)
    assert mid["anti_climber_force"] == pytest.approx(1.4e6)
    assert (lo["intermediate_overload"], hi["intermediate_overload"]) == ("instability", "shear")


def test_categorical_threshold_is_zero():
    s = design_space("free")
    a = np.zeros(4, dtype=np.float32)
    a[3] = -1e-6
    assert s.decode(a)["intermediate_overload"] == "instability"
    a[3] = 0.0
    assert s.decode(a)["intermediate_overload"] == "shear"


def test_table4_ties_stroke_to_force():
    s = design_space("table4")
    for stroke, force in TABLE4_SCHEMES:
        d = s.complete({"tube_force": force, "anti_climber_force": 1e6, "intermediate_overload": "shear"})
        assert d["tube_stroke"] * d["tube_force"] == pytest.approx(TABLE4_ENERGY)
        assert d["tube_stroke"] == pytest.approx(stroke, rel=0.01)
    with pytest.raises(DesignError, match="tube_stroke = 1.0: tied to tube_force"):
        s.complete({"tube_force": 1.5e6, "tube_stroke": 1.0, "anti_climber_force": 1e6,
                    "intermediate_overload": "shear"})


def test_encode_decode_round_trip_including_log_scale():
    s = design_space({"variables": {"tube_force": {"log": True}, "tube_stroke": {},
                                    "intermediate_overload": {}}})
    rng = np.random.default_rng(0)
    for _ in range(20):
        a = rng.uniform(-1, 1, s.dim).astype(np.float32)
        d = s.decode(a)
        back = s.encode(d)
        assert np.allclose(back[:2], a[:2], atol=1e-6)
        assert s.decode(back) == d
    # log scale: the middle is the geometric mean
    assert s.decode(np.zeros(3))["tube_force"] == pytest.approx(math.sqrt(1.05e6 * 2.0e6))


def test_overrides_set_shear_force_from_the_tube_force():
    s = design_space("table4")
    ov = s.overrides({"tube_force": 1.7e6, "anti_climber_force": 1e6, "intermediate_overload": "instability"})
    assert ov["devices.heading_coupler.collapse_tube.force"] == 1.7e6
    assert ov["devices.heading_coupler.shear_force"] == crash_env.shear_force_for(1.7e6)
    assert ov["devices.heading_coupler.collapse_tube.stroke"] == pytest.approx(1.95e6 / 1.7e6)
    assert ov["devices.intermediate_coupler.overload"] == "instability"


def test_overrides_reach_a_valid_config(paper_config):
    # Table 4 schemes 5-6 exceed the Table 2 shearing force: only the tied shear force makes them valid
    s = design_space("free")
    for stroke, force in TABLE4_SCHEMES:
        cfg = crash_env.load_config(paper_config, s.overrides(
            {"tube_force": force, "tube_stroke": stroke, "anti_climber_force": 1e6,
             "intermediate_overload": "shear"}))
        assert cfg.devices.heading_coupler.collapse_tube.stroke == stroke
        assert cfg.devices.heading_coupler.shear_force > force


@pytest.mark.parametrize("action, match", [
    (np.array([0.0, np.nan, 0.0], dtype=np.float32), r"action\[1\] \(anti_climber_force\) = nan: must be finite"),
    (np.array([np.inf, 0.0, 0.0]), r"action\[0\] \(tube_force\) = inf: must be finite"),
    (np.zeros(4, dtype=np.float32), r"action shape = \(4,\): must be \(3,\)"),
    (np.zeros((1, 3), dtype=np.float32), r"action shape = \(1, 3\)"),
    (np.array(["a", "b", "c"]), r"action dtype = <U1: must be a real number array"),
    (np.array([0.1, 0.2, 0.3], dtype=complex), r"action dtype = complex128"),
    (np.array([True, False, True]), r"action dtype = bool"),
    ([0.0, None, 0.0], r"action dtype = object"),
])
def test_bad_actions_are_refused_clearly(action, match):
    with pytest.raises(DesignError, match=match):
        design_space("table4").decode(action)


def test_out_of_range_actions_are_clipped_and_reported():
    s = design_space("table4")
    a, clipped = s.check_action(np.array([3.0, -7.0, 0.5], dtype=np.float32))
    assert clipped and list(a) == [1.0, -1.0, 0.5]
    assert s.decode(np.array([3.0, -7.0, 0.5]))["tube_force"] == 2.0e6
    _, clipped = s.check_action(np.array([1.0, -1.0, 0.0], dtype=np.float32))
    assert not clipped


def test_design_values_hard_bounds_error_recommended_warns():
    s = design_space("free")
    good = {"tube_force": 1.5e6, "tube_stroke": 1.3, "anti_climber_force": 1e6, "intermediate_overload": "shear"}
    with pytest.raises(DesignError) as err:
        s.complete({**good, "tube_force": 3.5e6, "tube_stroke": -1.0, "intermediate_overload": "buckle",
                    "anti_climber_forc": 1e6})
    text = str(err.value)
    assert "4 problems" in text  # every problem at once
    assert "tube_force = 3.5e+06: outside the hard bounds [1.01e+06, 3e+06] N" in text
    assert "tube_stroke = -1: outside the hard bounds" in text
    assert "intermediate_overload = 'buckle': must be one of ['instability', 'shear']" in text
    assert "did you mean 'anti_climber_force'" in text
    with pytest.warns(DesignWarning, match="tube_force = 2.5e\\+06: outside the recommended range"):
        s.complete({**good, "tube_force": 2.5e6})
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        s.complete(good)  # no warning inside the recommended range


def test_wrong_types_in_designs():
    s = design_space("free")
    with pytest.raises(DesignError, match=r"tube_force = '1.5e6': must be a number \[N\]"):
        s.complete({"tube_force": "1.5e6"}, partial=True)
    with pytest.raises(DesignError, match="tube_stroke = True: must be a number"):
        s.complete({"tube_stroke": True}, partial=True)
    with pytest.raises(DesignError, match="tube_stroke: missing"):
        s.complete({"tube_force": 1.5e6, "anti_climber_force": 1e6, "intermediate_overload": "shear"})


def test_space_from_yaml_with_a_custom_variable(tmp_path, paper_config):
    path = tmp_path / "space.yaml"
    path.write_text(
        "base: table4\n"
        "energy: 1.8e6\n"
        "variables:\n"
        "  tube_force: {low: 1.2e6, high: 1.7e6}\n"
        "  intermediate_overload:\n"
        "  stop_stiffness: {key: devices.stops.stiffness, low: 5.0e6, high: 2.0e7, unit: N/m, log: true,\n"
        "                   hard: [1.0e6, 1.0e8], recommended: [5.0e6, 2.0e7]}\n"
    )
    s = design_space(path)
    assert s.names == ("tube_force", "intermediate_overload", "stop_stiffness")
    d = s.decode(np.array([1.0, -1.0, 1.0]))
    assert d == {"tube_force": 1.7e6, "intermediate_overload": "instability", "stop_stiffness": 2.0e7,
                 "tube_stroke": pytest.approx(1.8e6 / 1.7e6)}
    cfg = crash_env.load_config(paper_config, s.overrides(d))
    assert cfg.devices.stops.stiffness == 2.0e7
    with pytest.raises(DesignError, match=r"stop_stiffness = 2e\+09: outside the hard bounds"):
        s.complete({**d, "stop_stiffness": 2e9})


def test_space_errors_name_field_value_rule():
    with pytest.raises(DesignError) as err:
        design_space({"base": "tabel4", "variabels": {},
                      "variables": {"tube_force": {"low": 0.5e6, "high": 2e6},
                                    "anti_climber_force": {"low": 2e6, "high": 1e6},
                                    "intermediate_overload": {"choices": ["shear", "weld"]},
                                    "tube_strok": {},
                                    "x": {"key": "devices.stops.stiffness"}}})
    text = str(err.value)
    assert "base = 'tabel4': must be one of ['extended', 'free', 'table4']; did you mean 'table4'?" in text
    assert "variabels: unknown field; did you mean 'variables'?" in text
    assert "variables.tube_force: search range [500000, 2e+06] N must lie within the hard bounds [1.01e+06, 3e+06] N" in text
    assert "anti_climber_force: low < high must hold, but got (low=2e+06, high=1e+06)" in text
    assert "['weld'] not among ['instability', 'shear']" in text
    assert "did you mean the built-in 'tube_stroke'?" in text
    assert "x: give low and high (continuous) or choices (categorical)" in text
    with pytest.raises(DesignError, match="neither a built-in space"):
        design_space("tabel4")
    with pytest.raises(DesignError, match="fixed for the built-in variable 'tube_force'"):
        design_space({"variables": {"tube_force": {"hard": [0, 1e9]}}})


def test_tied_stroke_must_stay_inside_its_hard_bounds():
    with pytest.raises(DesignError, match=r"tied stroke energy / tube_force = 2.857 m at tube_force = 1.05e\+06 N"):
        design_space({"base": "table4", "energy": 3.0e6})
    with pytest.raises(DesignError, match="tube_stroke: cannot be a variable when it is tied"):
        design_space({"base": "table4", "variables": {"tube_force": {}, "tube_stroke": {}}})


def test_search_range_beyond_recommended_warns_once_at_construction():
    with pytest.warns(DesignWarning, match=r"tube_force: search range \[1.05e\+06, 2.8e\+06\] N leaves the recommended"):
        design_space({"variables": {"tube_force": {"high": 2.8e6}}})


def test_optuna_distributions_match_the_space():
    from optuna.distributions import CategoricalDistribution, FloatDistribution

    dist = design_space("table4").distributions()
    assert dist["tube_force"] == FloatDistribution(1.05e6, 2.0e6)
    assert dist["anti_climber_force"] == FloatDistribution(0.8e6, 2.0e6)
    assert dist["intermediate_overload"] == CategoricalDistribution(["instability", "shear"])


def test_suggest_through_an_optuna_trial():
    import optuna

    optuna.logging.set_verbosity(optuna.logging.WARNING)
    s = design_space("table4")
    study = optuna.create_study(sampler=optuna.samplers.RandomSampler(seed=1))
    trial = study.ask()
    d = s.suggest(trial)
    assert set(d) == {"tube_force", "anti_climber_force", "intermediate_overload", "tube_stroke"}
    assert 1.05e6 <= d["tube_force"] <= 2.0e6
    assert trial.params["tube_force"] == d["tube_force"]


def test_builtin_variables_default_range_within_hard_bounds():
    for v in BUILTIN_VARIABLES.values():
        if v.choices is None:
            assert v.hard[0] <= v.low < v.high <= v.hard[1], v.name
