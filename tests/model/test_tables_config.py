"""Tabulated force-crush curves in the config (config/tables.py): given as points in the YAML or as
a CSV file relative to it; bad tables are refused before any simulation, naming the field, the
value and the rule."""

from __future__ import annotations

import pytest

import crash_env
from crash_env.config import ConfigError
from crash_env.config.tables import MAX_POINTS
from crash_env.core import devices as cd

TUBE = "devices.heading_coupler.collapse_tube"
AC = "devices.anti_climber"
GOOD = [[0.0, 1.5e6], [1.3, 1.5e6]]


def _tube(curve):
    return {f"{TUBE}.curve": curve, f"{TUBE}.force": None, f"{TUBE}.stroke": None}


def _problems(overrides, config="paper"):
    with pytest.raises(ConfigError) as e:
        crash_env.load_config(config, overrides)
    return "\n".join(e.value.problems)


def test_the_table_size_is_the_packed_one():
    assert MAX_POINTS == cd.MAX_TAB_POINTS


def test_a_curve_fills_the_summary_fields():
    c = crash_env.load_config("paper", _tube([[0.0, 1.2e6], [0.5, 1.5e6], [1.0, 1.4e6]]))
    t = c.devices.heading_coupler.collapse_tube
    assert (t.force, t.stroke, t.trigger_force) == (1.5e6, 1.0, 1.2e6)
    # a summary field that disagrees with the curve is refused, naming both
    msg = _problems({f"{TUBE}.curve": GOOD, f"{TUBE}.stroke": 1.2})
    assert f"{TUBE}: stroke = 1.2 and a curve" in msg and "last x (1.3)" in msg


@pytest.mark.parametrize("curve, words", [
    ([[0.0, 1.5e6], [0.5, 1.5e6], [0.4, 1.6e6]], ("point 2: x = 0.4 after 0.5", "increase strictly")),
    ([[0.0, 1.5e6], [0.5, 1.5e6], [0.5, 1.6e6]], ("point 2: x = 0.5 after 0.5", "increase strictly")),
    ([[0.1, 1.5e6], [0.5, 1.5e6]], ("point 0: x = 0.1", "starts at x = 0")),
    ([[0.0, 1.5e6], [0.5, -1.0]], ("point 1: F = -1.0", ">= 0 N")),
    ([[0.0, 1.5e6], [0.5, float("nan")]], ("point 1: F = nan", "finite")),
    ([[0.0, 1.5e6], [float("inf"), 1.5e6]], ("point 1: x = inf", "finite")),
    ([[0.0, 1.5e6]], ("1 points", f"2 to {MAX_POINTS}")),
    ([[0.01 * i, 1.5e6] for i in range(MAX_POINTS + 1)], (f"{MAX_POINTS + 1} points", f"2 to {MAX_POINTS}")),
    ([[0.0, 1.5e6, 3.0], [0.5, 1.5e6]], ("point 0 = [0.0, 1500000.0, 3.0]", "pair")),
    ([[0.0, 1.5e6], [0.5, "1.5e6"]], ("point 1: F = '1.5e6'", "finite number")),
    ([[0.0, 0.5e6], [1.3, 1.5e6]], ("collapse_tube.curve: first force 500000.0", "buffer limit force")),
    ([[0.0, 1.5e6], [1.3, 1.6e6]], ("shear_force = 1550000.0", "collapse_tube.force = 1600000.0 N (the largest "
                                                                 "force of collapse_tube.curve)")),
])
def test_bad_yaml_curves_are_refused_naming_the_field(curve, words):
    msg = _problems(_tube(curve))
    assert f"{TUBE}: curve: " in msg or "devices.heading_coupler: collapse_tube.curve" in msg or "collapse_tube.curve)" in msg, msg
    for w in words:
        assert w in msg, msg


def test_anti_climber_curve_rules():
    ok = crash_env.load_config("paper", {f"{AC}.curve": [[0.0, 0.0], [0.02, 1.0e6], [0.52, 1.0e6]],
                                         f"{AC}.steady_force": None, f"{AC}.stroke": None})
    assert ok.devices.anti_climber.stroke == 0.52
    base = {f"{AC}.steady_force": None, f"{AC}.stroke": None}
    msg = _problems({**base, f"{AC}.curve": [[0.0, 1.0e5], [0.5, 1.0e6]]})
    assert f"{AC}: curve: point 0: F = 100000.0" in msg and "starts unloaded" in msg
    msg = _problems({**base, f"{AC}.curve": [[0.0, 0.0], [0.001, 1.0e6], [0.5, 1.0e6]]})
    assert f"{AC}: curve: segment 0-1 rises at 1e+09 N/m" in msg and "contact_stiffness = 50000000.0" in msg


def _yaml(tmp_path, paper_path, line):
    p = tmp_path / "case.yaml"
    p.write_text(f"extends: {paper_path}\ndevices:\n  heading_coupler:\n    collapse_tube: {line}\n"
                 "      # the extended file gives the constant tube: its summary fields made null\n"
                 "      force: null\n      stroke: null\n")
    return p


def test_a_csv_curve_is_read_relative_to_its_yaml(tmp_path, paper_path, monkeypatch):
    (tmp_path / "tables").mkdir()
    (tmp_path / "tables" / "tube.csv").write_text("# tube of a test\nx [m], F [N]\n0, 1.2e6\n0.4, 1.5e6\n\n1.0, 1.5e6\n")
    monkeypatch.chdir("/")  # not the working directory
    c = crash_env.load_config(_yaml(tmp_path, paper_path, "\n      curve: tables/tube.csv"))
    assert c.devices.heading_coupler.collapse_tube.curve == ((0.0, 1.2e6), (0.4, 1.5e6), (1.0, 1.5e6))
    assert c.devices.heading_coupler.collapse_tube.stroke == 1.0
    # a Config holding the points round-trips (overrides re-validate its dump)
    again = crash_env.load_config(c, {"scenario.impact_speed": 10.0})
    assert again.devices.heading_coupler.collapse_tube.curve == c.devices.heading_coupler.collapse_tube.curve


@pytest.mark.parametrize("text, words", [
    (None, ("does not exist", "relative to the YAML file")),
    ("x, F\n0, 1.2e6\n1.0, 1.5e6\n", ("header 'x, F'", "'x [m], F [N]'")),
    ("x [mm], F [kN]\n0, 1.2e3\n1.0, 1.5e3\n", ("header 'x [mm], F [kN]'", "x in m and F in N")),
    ("x [m], F [N], E [J]\n0, 1.2e6, 0\n", ("header", "two columns")),
    ("x [m], F [N]\n0, 1.2e6, 5\n1.0, 1.5e6\n", ("line 2: 3 columns", "must be 2")),
    ("x [m], F [N]\n0, 1.2e6\n1.0, lots\n", ("line 3: '1.0, lots'", "two numbers")),
    ("x [m], F [N]\n0, 1.2e6\n1.0, -1.5e6\n", ("point 1: F = -1500000.0", ">= 0 N")),
    ("x [m], F [N]\n0, 1.2e6\n0, 1.5e6\n", ("point 1: x = 0.0 after 0.0", "increase strictly")),
    ("", ("is empty",)),
])
def test_bad_csv_curves_are_refused_naming_the_field(tmp_path, paper_path, text, words):
    if text is not None:
        (tmp_path / "tube.csv").write_text(text)
    msg = _problems(None, _yaml(tmp_path, paper_path, "\n      curve: tube.csv"))
    assert f"{TUBE}: curve: curve file " in msg, msg
    assert "tube.csv" in msg, msg
    for w in words:
        assert w in msg, msg


def test_crush_zone_curve_rules():
    ok = crash_env.load_config("paper", {"car_ends.cab.curve": [[0.0, 0.0], [0.01, 2.0e6], [0.6, 1.6e6], [0.7, 5e6]]})
    assert ok.car_ends.cab.curve[-1] == (0.7, 5e6)
    msg = _problems({"car_ends.intermediate.curve": [[0.0, 1.0], [0.5, 1.0e6]]})
    assert "car_ends.intermediate: curve: point 0: F = 1.0" in msg and "starts unloaded" in msg
    msg = _problems({"car_ends.cab.curve": [[0.0, 0.0], [0.1, 2.0e6], [0.6, 1.6e6]]})
    assert "car_ends.cab: curve: last point F = 1600000.0 below 2000000.0" in msg and "must not fall" in msg
    msg = _problems({"car_ends.cab.curve": "missing.csv"})
    assert "car_ends.cab.curve: curve file 'missing.csv' does not exist" in msg


BUF = "devices.heading_coupler.buffer"
BUF_GOOD = [[0.0, 0.0], [0.04, 2.0e5], [0.1, 1.0e6]]


def _buffer(curve, **extra):
    return {f"{BUF}.curve": curve, f"{BUF}.stiffness": None, f"{BUF}.stroke": None, **extra}


def test_a_buffer_curve_fills_stroke_and_secant():
    c = crash_env.load_config("paper", _buffer(BUF_GOOD))
    b = c.devices.heading_coupler.buffer
    assert (b.stroke, b.stiffness, b.limit_force) == (0.1, 1.0e7, 1.0e6)
    assert b.steepest() == pytest.approx(8.0e5 / 0.06, rel=1e-12)
    assert c.devices.intermediate_coupler.buffer.curve is None


@pytest.mark.parametrize("overrides, words", [
    (_buffer([[0.0, 0.0], [0.06, 2.0e5], [0.04, 1.0e6]]), ("point 2: x = 0.04 after 0.06", "increase strictly")),
    (_buffer([[0.0, 0.0], [0.04, -2.0e5], [0.1, 1.0e6]]), ("point 1: F = -200000.0", ">= 0 N")),
    (_buffer([[0.0, 1.0e5], [0.1, 1.0e6]]), ("point 0: F = 100000.0", "starts unloaded")),
    (_buffer([[0.0, 0.0], [0.04, 5.0e5], [0.1, 5.0e5]]), ("point 2: F = 500000.0 after 500000.0", "rises on every")),
    (_buffer(BUF_GOOD, **{f"{BUF}.stroke": 0.12}), ("stroke = 0.12 and a curve", "last x (0.1)")),
    (_buffer(BUF_GOOD, **{f"{BUF}.stiffness": 2.0e7}), ("stiffness = 20000000.0 and a curve", "secant")),
    (_buffer("missing_buffer.csv"), ("curve file 'missing_buffer.csv' does not exist",)),
])
def test_bad_buffer_curves_are_refused_naming_the_field(overrides, words):
    msg = _problems(overrides)
    assert f"{BUF}: curve: " in msg or f"{BUF}.curve: " in msg or f"{BUF}: " in msg, msg
    for w in words:
        assert w in msg, msg


def test_buffer_curve_rules_against_the_coupler():
    # a segment as steep as the transition: unloading would not lie below loading
    msg = _problems(_buffer([[0.0, 0.0], [0.005, 5.0e5], [0.1, 1.0e6]]))
    assert "devices.heading_coupler: buffer.curve: segment 0-1 rises at 1e+08 N/m" in msg, msg
    assert "transition_stiffness = 100000000.0" in msg, msg
    # the buffer's last force is the limit the tube must exceed
    msg = _problems(_buffer([[0.0, 0.0], [0.1, 1.6e6]]))
    assert "collapse_tube.force = 1500000.0: must exceed the buffer limit force the last force of buffer.curve = " \
           "1600000.0 N" in msg, msg


def test_a_buffer_csv_is_read_relative_to_its_yaml(tmp_path, paper_path, monkeypatch):
    (tmp_path / "buffer.csv").write_text("x [m], F [N]\n0, 0\n0.04, 2.0e5\n0.1, 1.0e6\n")
    p = tmp_path / "case.yaml"
    p.write_text(f"extends: {paper_path}\ndevices:\n  heading_coupler:\n    buffer:\n      curve: buffer.csv\n"
                 "      stiffness: null\n      stroke: null\n")
    monkeypatch.chdir("/")
    c = crash_env.load_config(p)
    assert c.devices.heading_coupler.buffer.curve == tuple(map(tuple, BUF_GOOD))
    (tmp_path / "buffer.csv").unlink()
    msg = _problems(None, p)
    assert f"{BUF}: curve: curve file " in msg and "buffer.csv" in msg and "does not exist" in msg, msg
