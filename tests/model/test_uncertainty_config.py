"""The ``uncertainty`` section of a config: the ranges of the open values, refused with the key,
the value and the rule when bad; fixed by override; the inputs it gives the uncertainty study;
and nothing of it in what a run computes or in the keys of stored results."""

from __future__ import annotations

import copy

import pytest

import crash_env
from crash_env.config import ConfigError
from crash_env.config.loader import named_config_path, yaml_load
from crash_env.config.uncertainty import nominal_problems, resolve
from crash_env.uncertainty import config_inputs

NAMED = ("paper", "small")


@pytest.fixture(scope="module")
def raw():
    with open(named_config_path("paper"), encoding="utf-8") as fh:
        return yaml_load(fh)


def _with(raw, **entries):
    out = copy.deepcopy(raw)
    out["uncertainty"] = entries
    return out


def _problems(mapping) -> list[str]:
    with pytest.raises(ConfigError) as info:
        crash_env.load_config(mapping)
    return info.value.problems


def _entry(field, low, high, **more):
    return {"field": field, "low": low, "high": high, "why": "order of magnitude only", **more}


@pytest.mark.parametrize("name", NAMED)
def test_every_entry_resolves_to_a_number_and_holds_its_nominal(name):
    config = crash_env.load_config(name)
    assert len(config.uncertainty) >= 60
    assert nominal_problems(config) == []
    for key, entry in config.uncertainty.items():
        for path in entry.paths():
            target = resolve(config, path)
            assert target.present, f"{key}: {path}"
            if not entry.fixed:
                assert entry.low <= target.value <= entry.high, f"{key}: {path}"
    inputs = config_inputs(config)
    assert {i.name for i in inputs} == {k for k, e in config.uncertainty.items() if not e.fixed}


def test_the_values_the_issue_compares_lie_in_their_ranges(paper_config):
    u = paper_config.uncertainty
    assert u["stop_lift_clearance"].low <= 0.06 and u["stop_lift_clearance"].high >= 0.12
    assert u["pivot_friction"].low == 0.0 and u["pivot_friction"].high >= 0.2
    assert u["peak_force"].low <= 2.0e6 and u["peak_force"].high >= 3.0e6
    covered = {p for e in u.values() for p in e.paths()}
    for path in ("devices.stops.secondary_vertical_clearance", "devices.heading_coupler.pivot_setback",
                 "devices.intermediate_coupler.pivot_setback", "devices.intermediate_coupler.swing.horizontal_limit",
                 "devices.heading_coupler.swing.vertical_centring", "car_types.cab_car.carbody_cg_height",
                 "devices.heading_coupler.height", "devices.anti_climber.height", "car_ends.cab.section_bottom_height",
                 "car_ends.intermediate.volume_ratio", "car_ends.transition_crush", "car_ends.friction",
                 "devices.intermediate_coupler.instability.residual_ratio", "car_ends.contact_damping_ratio",
                 "car_ends.steady_ratio_max", "car_ends.cab.survival_stiffness"):
        assert path in covered, path


@pytest.mark.parametrize("name", NAMED)
def test_each_bound_alone_and_the_seat_rule_corner_give_valid_configs(name):
    """A sample takes any value of each range: each low and each high alone, all lows, all highs,
    and the worst corner of the air-spring seat rule (lowest carbody CG, highest levers and wheels)
    pass the config's cross-field rules."""
    config = crash_env.load_config(name)
    inputs = config_inputs(config)

    def at(values):
        return {p: float(v) for i, v in zip(inputs, values) for p in i.paths}

    for j, inp in enumerate(inputs):
        for v in (inp.low, inp.high):
            crash_env.load_config(config, {p: float(v) for p in inp.paths})
    crash_env.load_config(config, at([i.low for i in inputs]))
    crash_env.load_config(config, at([i.high for i in inputs]))
    u = config.uncertainty
    corner = {p: u["carbody_cg_height"].low for p in u["carbody_cg_height"].paths()}
    for key in ("secondary_carbody_lever", "primary_frame_lever", "secondary_frame_lever", "wheel_radius"):
        corner.update({p: u[key].high for p in u[key].paths()})
    crash_env.load_config(config, corner)


def test_fixing_an_entry_by_override_removes_it_from_the_inputs():
    names = {i.name for i in config_inputs("paper")}
    assert "stop_lift_clearance" in names
    fixed = crash_env.load_config("paper", ["uncertainty.stop_lift_clearance.fixed=true"])
    assert {i.name for i in config_inputs(fixed)} == names - {"stop_lift_clearance"}
    freed = crash_env.load_config("paper", {"uncertainty.wheel_radius.fixed": False})
    assert {i.name for i in config_inputs(freed)} == names | {"wheel_radius"}
    (shared,) = [i for i in config_inputs(fixed) if i.name == "pivot_friction"]
    assert shared.paths == ("devices.heading_coupler.swing.pivot_friction",
                            "devices.intermediate_coupler.swing.pivot_friction")


def test_a_range_changed_by_override_is_checked_like_one_in_the_file():
    assert crash_env.load_config("paper", ["uncertainty.peak_force.high=5e6"]).uncertainty["peak_force"].high == 5e6
    with pytest.raises(ConfigError) as info:
        crash_env.load_config("paper", ["uncertainty.steady_ratio_max.low=-0.1"])
    assert info.value.problems == [
        "uncertainty.steady_ratio_max.low = -0.1: must be > 0 (the hard bound of car_ends.steady_ratio_max)"]


def test_an_entry_under_a_section_the_config_leaves_out_does_not_apply():
    config = crash_env.load_config("paper", {"devices.heading_coupler.carrier": None})
    names = {i.name for i in config_inputs(config)}
    assert not any(n.startswith("carrier_") for n in names)
    assert "carbody_cg_height" in names


def test_unknown_paths_and_non_numbers_are_refused_naming_the_entry(raw):
    problems = _problems(_with(
        raw,
        typo=_entry("devices.stops.secondary_vertical_extension_clearence", 0.04, 0.12),
        no_type=_entry("car_types.cab_carr.carbody_cg_height", 1.7, 1.9),
        text=_entry("devices.intermediate_coupler.overload", 0.0, 1.0),
        section=_entry("devices.heading_coupler.swing", 0.0, 1.0),
        count=_entry("track.margin_bays", 3.0, 8.0),
    ))
    assert problems == [
        "uncertainty.typo.field = 'devices.stops.secondary_vertical_extension_clearence': no field "
        "'secondary_vertical_extension_clearence' in devices.stops; did you mean "
        "'devices.stops.secondary_vertical_extension_clearance'?",
        "uncertainty.no_type.field = 'car_types.cab_carr.carbody_cg_height': no key 'cab_carr' in car_types; "
        "did you mean 'car_types.cab_car'?",
        "uncertainty.text.field = 'devices.intermediate_coupler.overload': names no number (text, a switch or a "
        "choice); a range needs a real-valued field",
        "uncertainty.section.field = 'devices.heading_coupler.swing': names a section; a range needs a "
        "real-valued field",
        "uncertainty.count.field = 'track.margin_bays': names an integer (a count or a seed); a range samples "
        "real numbers",
    ]


def test_bad_ranges_are_refused_with_the_key_the_value_and_the_rule(raw):
    problems = _problems(_with(
        raw,
        empty=_entry("car_ends.friction", 0.3, 0.3),
        upside_down=_entry("car_ends.transition_crush", 0.1, 0.02),
        fraction=_entry("car_ends.cab.volume_ratio", 0.05, 1.2),
        negative=_entry("devices.stops.primary_vertical_clearance", -0.01, 0.05),
        log_zero=_entry("car_ends.contact_damping_ratio", 0.0, 0.5, distribution="loguniform"),
        twice=_entry(["car_ends.peak_force", "car_ends.friction"], 2e6, 4e6),
    ))
    assert problems == [
        "uncertainty.empty.high = 0.3: must be > low = 0.3 (an empty range: to keep the field at its value, "
        "set fixed: true)",
        "uncertainty.upside_down.high = 0.02: must be > low = 0.1 (an empty range: to keep the field at its "
        "value, set fixed: true)",
        "uncertainty.fraction.high = 1.2: must be <= 1.0 (the hard bound of car_ends.cab.volume_ratio)",
        "uncertainty.negative.low = -0.01: must be >= 0 (the hard bound of devices.stops.primary_vertical_clearance)",
        "uncertainty.log_zero.low = 0.0: a loguniform range needs low > 0",
        "uncertainty.twice.field = 'car_ends.friction': already given by uncertainty.empty: one range per field",
    ]
    assert "uncertainty.x.distribution = 'normal'" in _problems(
        _with(raw, x=_entry("car_ends.friction", 0.2, 0.5, distribution="normal")))[0]


def test_a_nominal_outside_its_range_is_refused_before_anything_is_sampled():
    moved = crash_env.load_config("paper", {"car_ends.peak_force": 1.5e6,
                                            "devices.intermediate_coupler.pivot_setback": 0.9})
    with pytest.raises(ConfigError) as info:
        config_inputs(moved)
    assert info.value.problems == [
        "uncertainty.intermediate_pivot_setback.high = 0.8: must be >= the nominal, "
        "devices.intermediate_coupler.pivot_setback = 0.9 (a range holds the config's value: widen it, or fix "
        "the entry with uncertainty.intermediate_pivot_setback.fixed=true)",
        "uncertainty.peak_force.low = 2000000.0: must be <= the nominal, car_ends.peak_force = 1500000.0 (a range "
        "holds the config's value: widen it, or fix the entry with uncertainty.peak_force.fixed=true)",
    ]
    fixed = crash_env.load_config(moved, {"uncertainty.peak_force.fixed": True,
                                          "uncertainty.intermediate_pivot_setback.fixed": True})
    assert "peak_force" not in {i.name for i in config_inputs(fixed)}


def test_the_fields_of_one_entry_share_their_nominal():
    split = crash_env.load_config("paper", {"car_types.intermediate_car.carbody_cg_height": 1.8})
    (problem,) = nominal_problems(split)
    assert problem.startswith("uncertainty.carbody_cg_height.field = ") and "share one value" in problem


def test_the_section_changes_neither_a_run_nor_the_keys_of_stored_results(paper_config):
    from crash_env.model.pack import _fixed_key
    from crash_env.studies import config_hash

    bare = paper_config.model_copy(update={"uncertainty": {}})
    moved = crash_env.load_config(paper_config, {"uncertainty.peak_force.high": 5e6,
                                                 "uncertainty.pivot_friction.fixed": True})
    assert config_hash(bare) == config_hash(paper_config) == config_hash(moved)
    assert _fixed_key(bare) == _fixed_key(paper_config) == _fixed_key(moved)
    assert config_hash(bare) != config_hash(crash_env.load_config(bare, {"car_ends.peak_force": 2e6}))
