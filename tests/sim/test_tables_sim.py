"""Tabulated laws in the simulation (docs/model.md 6a): the built-in tube and anti-climber written
as tables give the built-in run, and a run on a tabulated tube keeps its energy balance."""

from __future__ import annotations

import numpy as np
import pytest

import crash_env
from crash_env.model.devices import anti_climber_as_curve, tube_as_curve

H = "devices.heading_coupler.collapse_tube"
I = "devices.intermediate_coupler.collapse_tube"


def _as_tables(config, anti_climber=True):
    d = config.devices
    ov = {f"{H}.curve": [list(p) for p in tube_as_curve(d.heading_coupler)], f"{H}.force": None, f"{H}.stroke": None,
          f"{I}.curve": [list(p) for p in tube_as_curve(d.intermediate_coupler)], f"{I}.force": None,
          f"{I}.stroke": None}
    if anti_climber:
        ov.update({"devices.anti_climber.curve": [list(p) for p in anti_climber_as_curve(d.anti_climber)],
                   "devices.anti_climber.steady_force": None, "devices.anti_climber.stroke": None})
    return ov


@pytest.mark.parametrize("name, overrides, channels", [
    ("tiny", {}, ("heading/coupler_force", "heading/coupler_compression")),
    ("paper", {"integration.fidelity": "fast"},
     ("heading/coupler_force", "heading/anticlimber_force", "heading/end_force", "moving A1-A2/coupler_force")),
])
def test_builtin_laws_as_tables_give_the_builtin_run(name, overrides, channels):
    """The constant-force tubes (heading and intermediate) and Eq. 22 as curves: the TCSS within
    1e-9 of the built-in run's, and the interface histories within 1e-9 of their largest value."""
    base = crash_env.load_config(name, overrides)
    tab = crash_env.load_config(name, {**overrides, **_as_tables(base)})
    assert tab.devices.heading_coupler.collapse_tube.curve is not None
    r0 = crash_env.simulate(base)
    r1 = crash_env.simulate(tab)
    assert r0.ok and r1.ok, (r0.message, r1.message)
    assert r1.tcss == pytest.approx(r0.tcss, rel=1e-9, abs=0.0)
    for ch in channels:
        a, b = r0.history[ch], r1.history[ch]
        scale = float(np.max(np.abs(a)))
        assert scale > 0.0, ch  # the device was loaded
        assert np.max(np.abs(a - b)) <= 1e-9 * scale, ch


@pytest.mark.parametrize("curves, absorbed", [
    ({f"{H}.curve": [[0.0, 1.2e6], [0.3, 1.45e6], [1.3, 1.45e6]], f"{H}.force": None, f"{H}.stroke": None},
     "absorbed_couplers"),
    ({"devices.anti_climber.curve": [[0.0, 0.0], [0.01, 0.5e6], [0.02, 1.0e6], [0.2, 0.9e6], [0.52, 1.1e6]],
      "devices.anti_climber.steady_force": None, "devices.anti_climber.stroke": None}, "absorbed_anti_climbers"),
    ({"car_ends.cab.curve": [[0.0, 0.0], [0.005, 2.0e6], [0.05, 1.6e6], [0.6, 1.6e6], [0.7, 6e6]]},
     "absorbed_car_ends"),
])
def test_tabulated_runs_keep_their_energy_balance(curves, absorbed):
    """A tube curve, an anti-climber curve, a cab crush-zone curve (paper at fast fidelity): the
    run's energy balance (the work into the devices against what their companions store) closes
    as tightly as the built-in run's (0.15 %, the fast fidelity's), and the device absorbed
    energy under its curve."""
    ov = {"integration.fidelity": "fast"}
    base = crash_env.simulate(crash_env.load_config("paper", ov))
    r = crash_env.simulate(crash_env.load_config("paper", {**ov, **curves}))
    assert r.ok, r.message
    assert abs(r.energy["balance_error"]) <= max(2.0 * abs(base.energy["balance_error"]), 1e-3)
    assert r.energy[absorbed] > 0.0 and r.energy[absorbed] != base.energy[absorbed]


def _buffers_as_tables(config):
    from crash_env.model.devices import buffer_as_curve

    ov = {}
    for key in ("heading_coupler", "intermediate_coupler"):
        c = getattr(config.devices, key)
        ov.update({f"devices.{key}.buffer.curve": [list(p) for p in buffer_as_curve(c)],
                   f"devices.{key}.buffer.stiffness": None, f"devices.{key}.buffer.stroke": None})
    return ov


@pytest.mark.parametrize("name, overrides", [("tiny", {}), ("paper", {"integration.fidelity": "fast"})])
def test_linear_buffer_as_a_table_gives_the_builtin_run(name, overrides):
    """Both couplers' buffers as two-point curves (0, 0), (s_b, k_b s_b), unloading r times the
    curve: the TCSS within 1e-9 of the built-in run's, the couplers' histories within 1e-9 of their
    largest value, and the run's energy balance as tight (the table is packed, dev_buf_n = 2)."""
    base = crash_env.load_config(name, overrides)
    tab = crash_env.load_config(name, {**overrides, **_buffers_as_tables(base)})
    assert tab.devices.heading_coupler.buffer.curve is not None
    from crash_env.simulation import prepare

    packed = prepare(tab)[0]
    assert list(np.unique(packed.dev_buf_n)) == [2] and not np.any(prepare(base)[0].dev_buf_n)
    r0 = crash_env.simulate(base)
    r1 = crash_env.simulate(tab)
    assert r0.ok and r1.ok, (r0.message, r1.message)
    assert r1.tcss == pytest.approx(r0.tcss, rel=1e-9, abs=0.0)
    for ch in [c for c in r0.history.names() if c.endswith("coupler_force")]:
        a, b = r0.history[ch], r1.history[ch]
        scale = float(np.max(np.abs(a)))
        if scale > 0.0:
            assert np.max(np.abs(a - b)) <= 1e-9 * scale, ch
    assert abs(r1.energy["balance_error"] - r0.energy["balance_error"]) <= 1e-9 * max(abs(r0.energy["balance_error"]), 1.0)


def test_tabulated_buffer_run_keeps_its_energy_balance():
    """A stiffening three-point buffer curve on the heading couplers (paper at fast fidelity): the
    run's energy balance closes as tightly as the built-in run's, and the couplers absorb another
    energy than the linear buffer's."""
    ov = {"integration.fidelity": "fast"}
    base = crash_env.simulate(crash_env.load_config("paper", ov))
    b = "devices.heading_coupler.buffer"
    r = crash_env.simulate(crash_env.load_config("paper", {**ov, f"{b}.curve": [[0.0, 0.0], [0.04, 2.0e5],
                                                                                [0.1, 1.0e6]],
                                                           f"{b}.stiffness": None, f"{b}.stroke": None}))
    assert r.ok, r.message
    assert abs(r.energy["balance_error"]) <= max(2.0 * abs(base.energy["balance_error"]), 1e-3)
    assert r.energy["absorbed_couplers"] > 0.0 and r.energy["absorbed_couplers"] != base.energy["absorbed_couplers"]
