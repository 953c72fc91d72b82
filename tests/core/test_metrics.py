"""EN 15227 indicators and the TCSS (paper Eq. 24-25)."""

from __future__ import annotations

import numpy as np
import pytest

from crash_env.metrics import (
    VSS_WEIGHTS,
    VehicleIndicators,
    indicator_indices,
    max_average_acceleration,
    train_collision_state_score,
    vehicle_safety_score,
)


def test_constant_deceleration_is_recovered_exactly():
    t = np.linspace(0, 0.5, 5001)
    v = 13.0 - 30.0 * t
    assert max_average_acceleration(t, v, 0.03) == pytest.approx(30.0, rel=1e-12)


def test_half_sine_pulse_against_the_analytic_window_mean():
    """a(t) = A sin(pi t / tau): the best 30 ms window is centred on the peak and averages
    A (2 tau / (pi T)) sin(pi T / (2 tau))."""
    A, tau, T = 80.0, 0.12, 0.03
    t = np.linspace(0, 0.3, 30001)
    a = np.where(t < tau, A * np.sin(np.pi * t / tau), 0.0)
    v = 10.0 - np.concatenate([[0.0], np.cumsum(0.5 * (a[1:] + a[:-1]) * np.diff(t))])
    expect = A * (2 * tau / (np.pi * T)) * np.sin(np.pi * T / (2 * tau))
    assert max_average_acceleration(t, v, T) == pytest.approx(expect, rel=1e-5)
    # shorter windows see more of the peak, longer ones less
    assert max_average_acceleration(t, v, 0.01) > expect > max_average_acceleration(t, v, 0.06)


def test_bad_histories_are_refused():
    with pytest.raises(ValueError, match="strictly increasing"):
        max_average_acceleration(np.array([0.0, 0.0, 1.0]), np.zeros(3))
    with pytest.raises(ValueError, match="window = -1"):
        max_average_acceleration(np.array([0.0, 1.0]), np.zeros(2), -1)


def test_vss_and_tcss_follow_eq_24_25():
    assert sum(VSS_WEIGHTS) == pytest.approx(1.0)
    ind = VehicleIndicators(wheel_lift=0.0105, car_end_crush=0.1, acceleration=2.5 * 9.80665)
    idx = indicator_indices(ind, 0.021, 0.05, 5 * 9.80665)
    assert idx == pytest.approx((-0.5, 1.0, -0.5))
    vss = vehicle_safety_score(idx)
    assert vss == pytest.approx(0.3956 * -0.5 + 0.3297 * 1.0 + 0.2747 * -0.5)
    # a vehicle with nothing happening: every index -1, VSS = -1
    calm = vehicle_safety_score(indicator_indices(VehicleIndicators(0, 0, 0), 0.021, 0.05, 49.0))
    assert calm == pytest.approx(-1.0)
    assert train_collision_state_score([calm] * 8) == pytest.approx(2.0)
    assert train_collision_state_score([vss, calm]) == pytest.approx(vss - 1 + 10)
    with pytest.raises(ValueError, match="crush_limit = 0"):
        indicator_indices(ind, 0.021, 0.0, 49.0)


def test_crush_per_vehicle_sums_to_the_pairs_approach():
    """Issue 13 item 5: two ends in contact are in series (same force); of the same type and
    law each takes half the pair's approach, so a vehicle's two shares sum to the approach.
    The approach reading gives the whole approach to both (one crush counted twice)."""
    from crash_env.metrics import car_end_crush

    approach = np.array([0.175, 0.04, -0.01])  # heading, A1-A2 (in contact), A2-A3 (apart: a gap)
    cars = np.array([[0, 4], [1, 0], [2, 1]])
    per_end, per_vehicle = car_end_crush(approach, cars, 6)
    assert per_end.sum(axis=1) == pytest.approx([0.175, 0.04, 0.0], abs=0)
    assert per_end[0].tolist() == [0.0875, 0.0875]
    # a vehicle's crush is the larger of its two ends' own crush
    assert per_vehicle.tolist() == [0.0875, 0.02, 0.0, 0.0, 0.0875, 0.0]
    per_end_a, per_vehicle_a = car_end_crush(approach, cars, 6, "approach")
    assert per_end_a[:2].tolist() == [[0.175, 0.175], [0.04, 0.04]]
    assert per_vehicle_a.tolist() == [0.175, 0.04, 0.0, 0.0, 0.175, 0.0]
    # unequal shares (ends of different laws) still sum to the approach
    per_end_u, _ = car_end_crush(approach, cars, 6, share_a=np.array([0.3, 0.5, 0.5]))
    assert per_end_u[0].sum() == pytest.approx(0.175, rel=1e-15)
    with pytest.raises(ValueError, match="reading = 'pair'"):
        car_end_crush(approach, cars, 6, "pair")
    with pytest.raises(ValueError, match="share_a"):
        car_end_crush(approach, cars, 6, share_a=np.array([1.5, 0.5, 0.5]))
