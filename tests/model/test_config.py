"""Configuration: loading, frozen typed objects, overrides and the error messages."""

from __future__ import annotations


import pydantic
import pytest
import yaml

import crash_env
from crash_env.config import ConfigError


def test_paper_config_loads_into_frozen_objects(paper_config):
    c = paper_config
    assert c.car_types["cab_car"].carbody.mass == 35542.0
    assert c.devices.heading_coupler.collapse_tube.stroke == 1.30
    assert c.scenario.impact_speed * 3.6 == pytest.approx(48.0)
    assert [car.name for car in c.cars("moving")] == ["A1", "A2", "A3", "A4"]
    assert c.cars("moving")[3].reversed and not c.cars("moving")[0].reversed
    with pytest.raises(pydantic.ValidationError):
        c.scenario.impact_speed = 1.0  # frozen
    # derived, not stored: total mass of a trainset
    assert c.trainset_mass("moving") == pytest.approx(
        2 * (35542 + 2 * (2724 + 2 * 1642)) + 2 * (33937 + 2 * (3671 + 2 * 2177)))


def test_every_value_carries_a_source_or_assumption_tag(paper_path):
    """Each numeric value of paper.yaml has a tag ([paper ...], [ref ...], [assumption]) on its
    own line or on a block header above it (same rule a reviewer applies by eye)."""
    import re

    tag = re.compile(r"\[(paper|ref)[^\]]*\]|\[assumption\]|km/h|5 g|Table|docs/model.md")
    number = re.compile(r":\s*[-+]?\.?\d")
    stack: list[tuple[int, bool]] = []  # (indent, header tagged)
    untagged = []
    for ln in paper_path.read_text().splitlines():
        if not ln.strip() or ln.lstrip().startswith("#"):
            continue
        indent = len(ln) - len(ln.lstrip())
        while stack and stack[-1][0] >= indent:
            stack.pop()
        tagged_here = bool(tag.search(ln))
        if number.search(ln) and not tagged_here and not any(t for _, t in stack):
            untagged.append(ln.strip())
        stack.append((indent, tagged_here))
    assert untagged == []


def _problems(overrides, path="configs/paper.yaml"):
    with pytest.raises(ConfigError) as info:
        crash_env.load_config(path, overrides)
    return info.value.problems


def test_typo_in_override_suggests_the_near_key():
    assert _problems({"suspension.primary.stifness.x": 1.0}) == [
        "override 'suspension.primary.stifness.x': no key 'suspension.primary.stifness'; "
        "did you mean 'suspension.primary.stiffness'?"]


def test_negative_mass_names_path_value_rule_and_unit():
    assert _problems({"car_types.cab_car.carbody.mass": -35542.0}) == [
        "car_types.cab_car.carbody.mass = -35542.0: must be > 0.0 [kg]"]


def test_nan_and_inf_are_refused():
    assert _problems({"track.rail.youngs_modulus": float("nan")}) == [
        "track.rail.youngs_modulus = nan: must be a finite number (no NaN or infinity) [Pa]"]
    assert _problems(["scenario.impact_speed=.inf"]) == [
        "scenario.impact_speed = inf: must be a finite number (no NaN or infinity) [m/s]"]


def test_zero_stroke_is_refused():
    assert _problems({"devices.heading_coupler.collapse_tube.stroke": 0}) == [
        "devices.heading_coupler.collapse_tube.stroke = 0: must be > 0.0 [m]"]


def test_wheelset_spin_inertia_is_required_and_not_negative(tmp_path, paper_path):
    assert _problems({"bogie_types.power.wheelset.spin_inertia": -150.0}) == [
        "bogie_types.power.wheelset.spin_inertia = -150.0: must be >= 0.0 [kg m^2]"]
    raw = yaml.safe_load(paper_path.read_text())
    raw["bogie_types"]["trailer"]["wheelset"].pop("spin_inertia")
    bad = tmp_path / "no_spin.yaml"
    bad.write_text(yaml.safe_dump(raw))
    assert _problems(None, bad) == ["bogie_types.trailer.wheelset.spin_inertia: missing key (required [kg m^2])"]
    # 0 is allowed: the spin left out, as in the paper's Eq. 2
    crash_env.load_config(paper_path, {"bogie_types.trailer.wheelset.spin_inertia": 0.0})


def test_wrong_type_is_refused_not_coerced():
    assert _problems({"car_types.cab_car.carbody.mass": "35542"}) == [
        "car_types.cab_car.carbody.mass = '35542': wrong type: input should be a valid number [kg]"]
    assert _problems({"trainsets.moving.cars.3.reversed": "yes"})[0].startswith(
        "trainsets.moving.cars.3.reversed = 'yes': wrong type")


def test_unknown_and_missing_keys_in_a_file(tmp_path, paper_path):
    raw = yaml.safe_load(paper_path.read_text())
    raw["scenario"]["impact_sped"] = raw["scenario"].pop("impact_speed")
    raw["track"]["rail"].pop("lateral_inertia")
    bad = tmp_path / "bad.yaml"
    bad.write_text(yaml.safe_dump(raw))
    problems = _problems(None, bad)
    assert "scenario.impact_sped: unknown key; did you mean 'scenario.impact_speed'?" in problems
    assert "scenario.impact_speed: missing key (required [m/s])" in problems
    assert "track.rail.lateral_inertia: missing key (required [m^4])" in problems
    assert len(problems) == 3  # every problem at once


def test_cross_references_and_rules():
    assert _problems({"trainsets.standing.cars.1.type": "intermediate"}) == [
        "trainsets.standing.cars.1.type = 'intermediate': no such car type; did you mean 'intermediate_car'?"]
    p = _problems({"integration.phi": 0.6})
    assert p == ["integration: phi = 0.6 must not exceed psi = 0.5: phi > psi shrinks the stable step "
                 "(docs/references.md 1.3)"]
    p = _problems({"car_types.cab_car.carbody_cg_height": 0.9})
    assert "secondary spring's carbody seat lies" in p[0] and "0.9" in p[0]


def test_overrides_from_python_and_cli_agree(paper_path):
    a = crash_env.load_config(paper_path, {"scenario.impact_speed": 10.0, "trainsets.moving.cars.0.name": "X1"})
    b = crash_env.load_config(paper_path, ["scenario.impact_speed=10", "trainsets.moving.cars.0.name=X1"])
    assert a == b and a.scenario.impact_speed == 10.0 and a.cars("moving")[0].name == "X1"
    c = crash_env.load_config(a, {"scenario.end_time": 0.5})  # from an existing object
    assert c.scenario.end_time == 0.5 and a.scenario.end_time == 1.0
    with pytest.raises(ConfigError, match="expected path.to.key=value"):
        crash_env.load_config(paper_path, ["scenario.impact_speed"])


def test_an_override_may_set_a_field_the_file_leaves_to_its_default(paper_path):
    """The heading coupler's instability block in paper.yaml leaves imperfection_seed to its
    default: the schema has the key, so an override sets it; a typo is still refused."""
    assert crash_env.load_config(paper_path).devices.heading_coupler.instability.imperfection_seed == 0
    c = crash_env.load_config(paper_path, ["devices.heading_coupler.instability.imperfection_seed=3"])
    assert c.devices.heading_coupler.instability.imperfection_seed == 3
    assert _problems({"devices.heading_coupler.instability.imperfection_sed": 3}) == [
        "override 'devices.heading_coupler.instability.imperfection_sed': no key "
        "'devices.heading_coupler.instability.imperfection_sed'; did you mean "
        "'devices.heading_coupler.instability.imperfection_seed'?"]
    assert _problems({"car_types.tram.carbody_cg_height": 1.0})[0].startswith(
        "override 'car_types.tram.carbody_cg_height': no key 'car_types.tram'")


def test_bad_files():
    (msg,) = _problems(None, "does/not/exist.yaml")
    assert msg.startswith("config file 'does/not/exist.yaml' does not exist")


def test_cli_reports_config_errors_with_exit_code_2(paper_path, capsys):
    # in this process (the entry point python -m crash_env.cli: tests/model/test_modal.py)
    from crash_env import cli

    assert cli.main(["modes", str(paper_path), "--set", "scenario.end_tme=1"]) == 2
    out = capsys.readouterr()
    assert "did you mean 'scenario.end_time'?" in out.err
    assert out.out == ""


def test_a_bare_name_loads_the_shipped_config_and_a_near_miss_is_named(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)  # from any directory
    c = crash_env.load_config("paper", {"scenario.impact_speed": 10.0})
    assert c.name == crash_env.resolve_config("paper").name and c.scenario.impact_speed == 10.0
    (msg,) = _problems(None, "papr")
    assert "nor is it a named config" in msg and "did you mean 'paper'?" in msg
    (tmp_path / "paper").write_text("scenario: 1\n")  # a file of that name in the working directory wins
    with pytest.raises(ConfigError, match="top level|scenario"):
        crash_env.load_config("paper")


def test_a_file_read_again_gives_its_current_values_and_overrides_never_reach_the_parsed_copy(tmp_path, paper_path):
    """The loader keeps a file's parsed YAML by its path and stamp: an edited file is read anew,
    and what a load overrides or changes never reaches the kept copy."""
    import os

    path = tmp_path / "cfg.yaml"
    text = paper_path.read_text(encoding="utf-8")
    path.write_text(text, encoding="utf-8")
    a = crash_env.load_config(path)
    b = crash_env.load_config(path, {"scenario.impact_speed": 10.0, "devices.heading_coupler.swing.pivot_friction": 0.2})
    c = crash_env.load_config(path)
    assert b.scenario.impact_speed == 10.0 and c == a
    # the YAML alias stays shared in each copy: the heading coupler's swing is the intermediate's
    assert c.devices.heading_coupler.swing == c.devices.intermediate_coupler.swing
    assert "\n  impact_speed: " in text
    path.write_text(text.replace("\n  impact_speed: ", "\n  impact_speed: 12.5  # was ", 1), encoding="utf-8")
    st = path.stat()
    os.utime(path, ns=(st.st_atime_ns, st.st_mtime_ns + 1_000_000_000))  # a new stamp, whatever the clock
    assert crash_env.load_config(path).scenario.impact_speed == 12.5


def test_a_file_extended_by_another_keeps_its_own_values(tmp_path, paper_path):
    """``extends`` merges the child over the parent's parsed YAML: the parent's kept copy is not
    the one merged into."""
    (tmp_path / "child.yaml").write_text(f"extends: {paper_path}\nscenario:\n  impact_speed: 9.0\n", encoding="utf-8")
    for _ in range(2):  # the second read of each file comes from the kept copy
        assert crash_env.load_config(tmp_path / "child.yaml").scenario.impact_speed == 9.0
        assert crash_env.load_config(paper_path).scenario.impact_speed == pytest.approx(13.333333333333334)
