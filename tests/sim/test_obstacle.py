"""The deformable obstacle of EN 15227 scenario 3 (docs/model.md 8b): its road friction, its
collision with a unit and its input rules.

- Friction: the obstacle, given a speed away from the unit at rest, slides to rest; the friction
  channel must book its whole kinetic energy, and its sliding distance must be the regularised
  Coulomb law's, integral of m v dv / F(v) with F = mu m g v / sqrt(v^2 + v_reg^2), in closed form.
- Collision, longitudinal only, no road friction: the x momentum of unit and obstacle is kept
  (the model's momentum channel), the obstacle leaves at least at the common speed of a perfectly
  plastic impact and at most at the elastic one, and what the car ends absorbed is at most the
  plastic impact's loss 1/2 M m / (M + m) v0^2 (M the unit's x inertia, from the pack).
- The series envelope (model.devices.series_path): two linear springs give the series spring and
  its split; a softening member localises while the other unloads.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import crash_env
from crash_env import simulation as S
from crash_env.config import ConfigError
from crash_env.config.partners import OBSTACLE, obstacle_overrides
from crash_env.core import simulation as _sim
from crash_env.core.constants import GRAVITY
from crash_env.model.devices import _piecewise, series_path
from crash_env.model.vehicle import dof_index

CBX = dof_index("cb", "x")
BASE = {**obstacle_overrides(), "integration.fidelity": "fast", "integration.early_stop": False}


def _run(config, set_velocities=None):
    packed, info = S.prepare(config)
    x, v, ist, hist, acc, lift, inf = S._buffers(packed, info)
    if set_velocities is not None:
        set_velocities(info, v)
    x_start = x.copy()
    _sim.run(packed, x, v, ist, hist, acc, lift, inf)
    return S._result(config, packed, info, ist, hist, acc, lift, inf, 0.0), packed, info, x_start, x


def test_road_friction_books_the_slide():
    v0, mu = 1.0, OBSTACLE["road_friction"]
    vr = OBSTACLE["friction_regularisation_speed"]
    cfg = crash_env.load_config("tiny", {**BASE, "scenario.end_time": 0.8, "scenario.impact_speed": 1.0})

    def slide(info, v):
        cars = info.layout.cars
        for c, car in enumerate(cars):
            v[c] = 0.0
            if car.side == "standing":  # away from the unit (global +x; the standing car's heading is -1)
                v[c, CBX] = car.heading * v0
        return v

    r, packed, info, x_start, x = _run(cfg, slide)
    c = next(c for c, car in enumerate(info.layout.cars) if car.side == "standing")
    m = OBSTACLE["mass"]
    ke0 = 0.5 * m * v0 * v0
    booked = r.energy["dissipated_friction"]
    assert r.history.series["standing obstacle/vx"][-1] == pytest.approx(0.0, abs=1e-6)
    assert booked == pytest.approx(ke0, rel=1e-6)
    distance = abs(x[c, CBX] - x_start[c, CBX])
    # m v dv / (mu m g v / sqrt(v^2 + vr^2)) integrated from 0 to v0
    d_reg = (0.5 * v0 * math.sqrt(v0 * v0 + vr * vr) + 0.5 * vr * vr * math.asinh(v0 / vr)) / (mu * GRAVITY)
    assert distance == pytest.approx(d_reg, rel=2e-5)
    # the Coulomb work on that distance is the kinetic energy (regularisation: under 0.1 %)
    assert mu * m * GRAVITY * distance == pytest.approx(ke0, rel=1e-3)


def test_collision_momentum_and_plastic_bounds():
    v0 = 10.0
    cfg = crash_env.load_config("tiny", {**BASE, "integration.longitudinal_only": True, "scenario.end_time": 0.3,
                                         "scenario.impact_speed": v0,
                                         "trainsets.standing.obstacle": {**OBSTACLE, "road_friction": 0.0}})
    r, packed, info, _, _ = _run(cfg)
    assert r.status in ("end_time", "collision_over")
    p = r.history.series["momentum/x"]
    assert np.max(np.abs(p - p[0])) <= 1e-9 * abs(p[0])  # measured 5e-15
    cars = info.layout.cars
    M = sum(float(np.sum(packed.mass[c] * info.v0[c] * info.v0[c])) / v0**2 for c, car in enumerate(cars)
            if car.side == "moving")
    m = OBSTACLE["mass"]
    v_obst = r.history.series["standing obstacle/vx"][-1]
    assert M * v0 / (M + m) * (1 - 1e-3) <= v_obst <= 2 * M * v0 / (M + m)
    assert r.history.series["heading/end_force"][-1] == 0.0  # it has left the unit
    loss = 0.5 * M * m / (M + m) * v0 * v0
    assert 0.5 * loss < r.energy["absorbed_car_ends"] <= loss * (1 + 1e-3)
    assert abs(r.energy["balance_error"]) < 1e-3
    assert r.verdicts["override"].note.startswith("within the moving unit only")
    assert all(v.name != "standing obstacle" or not v.in_tcss for v in r.vehicles)
    assert r.coupler_overload[[i.kind for i in info.layout.interfaces].index("heading")] == "omitted"


def test_series_path_two_springs_and_localisation():
    k1, k2 = 2.0e7, 6.0e7
    lin = series_path(_piecewise(((0, 0), (1.0, k1)), False), 1e12, _piecewise(((0, 0), (1.0, k2)), False), 1e12, 0.5)
    for (X, F), da in zip(lin.curve[:-1], lin.crush_a[:-1]):
        assert F == pytest.approx(k1 * k2 / (k1 + k2) * X, rel=1e-6, abs=1.0)
        assert da == pytest.approx(X * k2 / (k1 + k2), rel=1e-6, abs=1e-9)
    # b peaks at 2 MN and softens; a is elastic-stiff to 3 MN: b crushes, a stays at 2 MN / k_a at most
    soft = series_path(_piecewise(((0, 0), (0.01, 3e6), (2.0, 3e6)), False), 3e8,
                       _piecewise(((0, 0), (0.2, 2e6), (1.0, 1e6)), True), 1e8, 1.0)
    assert max(F for _, F in soft.curve) == pytest.approx(2e6, rel=1e-3)
    assert max(soft.crush_a) <= 2e6 / 3e8 * (1 + 1e-3)


@pytest.mark.parametrize("change, field", [
    ({"mass": None}, "mass"),
    ({"mass": -1.0}, "mass"),
    ({"curve": [[0.0, 0.0], [0.7, 4.5e6], [0.5, 3.0e6]]}, "x must increase"),
    ({"curve": [[0.1, 0.0], [0.7, 4.5e6]]}, "starts at x = 0"),
    ({"curve": [[0.0, 1.0e5], [0.7, 4.5e6]]}, "curve: point 0"),
    ({"face_top": 45.0}, "face_top"),
    ({"face_top": 0.4}, "face_top"),
    ({"width": 30.0}, "width"),
    ({"unloading_stiffness": 1.0e6}, "unloading_stiffness"),
])
def test_bad_obstacle_refused(change, field):
    ob = {**OBSTACLE, **change}
    ob = {k: v for k, v in ob.items() if v is not None}
    with pytest.raises(ConfigError, match=field):
        crash_env.load_config("tiny", {"trainsets.standing": {"partner": "obstacle", "obstacle": ob}})


def test_obstacle_only_with_its_partner():
    with pytest.raises(ConfigError, match="obstacle: missing"):
        crash_env.load_config("tiny", {"trainsets.standing": {"partner": "obstacle"}})
    with pytest.raises(ConfigError, match="belongs to partner 'obstacle'"):
        crash_env.load_config("tiny", {"trainsets.standing.obstacle": dict(OBSTACLE)})
