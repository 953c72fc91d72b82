"""EN 15227 indicators, the Vehicle Safety Score and the Train Collision State Score.

Paper Eq. 24-25 (docs/model.md section 10):

    Index_i = (val_c_i - val_s_i) / val_s_i        i = wheel lift, car-end crush, acceleration
    VSS     = 0.3956 Index_wl + 0.3297 Index_cru + 0.2747 Index_acc
    TCSS    = sum over vehicles of VSS + 10

val_c is the simulated value, val_s the limit (settings: ``config.tcss``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = [
    "VSS_WEIGHTS",
    "TCSS_OFFSET",
    "FAILURE_TCSS",
    "max_average_acceleration",
    "window_means",
    "VehicleIndicators",
    "signed_window_extreme",
    "pulse_mean_deceleration",
    "survival_space",
    "indicator_indices",
    "vehicle_safety_score",
    "train_collision_state_score",
    "CRUSH_READINGS",
    "car_end_crush",
]

#: AHP weights of Eq. 24 (wheel lift, car-end crush, 30 ms acceleration); they sum to 1.
VSS_WEIGHTS = (0.3956, 0.3297, 0.2747)
#: The constant of Eq. 25 as printed.
TCSS_OFFSET = 10.0
#: TCSS charged to a run without one (diverged, runaway, a failed verdict) where a number is
#: needed: the env's and the benchmark's default failure penalty and the Optuna record of a failed
#: study case. It is worse than any run that ends normally (scored runs of configs/paper.yaml lie
#: between about 3 and 13, docs/VALIDATION.md): 1000 would need every one of the eight vehicles'
#: VSS above 120, i.e. indicators of order a hundred times their EN 15227 limits.
FAILURE_TCSS = 1000.0


def max_average_acceleration(t: np.ndarray, v: np.ndarray, window: float = 0.03) -> float:
    """Largest mean acceleration over any window of length ``window`` [s]:
    max over t of |v(t + T) - v(t)| / T, from the velocity history (exact for any integrator,
    no filtering; docs/references.md 5.4). ``t`` (n,) increasing [s], ``v`` (n,) [m/s]; returns
    [m/s^2]. A history shorter than the window gives its whole-span mean."""
    t = np.asarray(t, dtype=float)
    v = np.asarray(v, dtype=float)
    if t.ndim != 1 or t.shape != v.shape or t.size < 2:
        raise ValueError(f"t and v must be 1-D of equal length >= 2, got {t.shape} and {v.shape}")
    if not np.all(np.diff(t) > 0):
        raise ValueError("t must be strictly increasing")
    if not (np.isfinite(window) and window > 0):
        raise ValueError(f"window = {window}: must be a finite number > 0")
    span = t[-1] - t[0]
    if span <= window:
        return float(abs(v[-1] - v[0]) / span)
    _, means = window_means(t, v, window)
    return float(np.max(np.abs(means)))


def window_means(t: np.ndarray, v: np.ndarray, window: float) -> tuple[np.ndarray, np.ndarray]:
    """(v(s + window) - v(s)) / window for every sample time s whose window ends inside the run:
    (window starts s [s], mean accelerations [m/s^2]), velocity linearly interpolated at s +
    window. ``t`` increasing and longer than ``window`` (the callers check)."""
    span = t[-1] - t[0]
    starts = t[t <= t[-1] - window + 1e-12 * span]
    return starts, (np.interp(starts + window, t, v) - v[: starts.size]) / window


@dataclass(frozen=True)
class VehicleIndicators:
    """Simulated EN 15227 indicators of one vehicle (val_c of Eq. 24: the first three), and what
    the verdicts read besides them."""

    wheel_lift: float  #: largest wheel-rail separation [m]
    car_end_crush: float  #: largest crush of the vehicle's two ends [m] (``tcss.crush_reading``)
    acceleration: float  #: 30 ms maximum average longitudinal acceleration [m/s^2] (magnitude: what the TCSS reads)
    #: the same 30 ms mean with its sign, deceleration positive (speed lost in its trainset's sense
    #: towards the collision: +x for the moving one, -x for the standing one); negative where the
    #: largest mean is a push forward [m/s^2]
    acceleration_signed: float = 0.0
    #: mean deceleration over the collision pulse [m/s^2] (:func:`pulse_mean_deceleration`)
    mean_deceleration: float = 0.0
    #: crush of the vehicle's ends past their crush zones, into the survival space [m]
    survival_space: float = 0.0


def signed_window_extreme(t: np.ndarray, v: np.ndarray, window: float) -> float:
    """The 30 ms mean acceleration of largest magnitude with its sign, deceleration positive:
    -(v(s + window) - v(s)) / window at the window start s where it is largest in magnitude.
    ``v`` the velocity in the car's trainset's sense towards the collision [m/s]; a history no
    longer than the window gives its whole-span mean."""
    t = np.asarray(t, dtype=float)
    v = np.asarray(v, dtype=float)
    if t.size < 2:
        return 0.0
    if t[-1] - t[0] <= window:
        return float(-(v[-1] - v[0]) / (t[-1] - t[0]))
    _, means = window_means(t, v, window)
    return float(-means[int(np.argmax(np.abs(means)))])


def pulse_mean_deceleration(t: np.ndarray, v: np.ndarray, onset: float = 0.01) -> float:
    """Mean deceleration over the collision pulse [m/s^2] (EN 15227's mean deceleration):
    -(v(t_e) - v(t_s)) / (t_e - t_s), the pulse running from the first sample where the velocity
    change v - v(0) reaches ``onset`` of its largest magnitude (t_s) to the first where it reaches
    that largest magnitude (t_e). ``v`` in the car's trainset's sense towards the collision [m/s];
    0 for a car whose velocity does not change."""
    t = np.asarray(t, dtype=float)
    v = np.asarray(v, dtype=float)
    if t.size < 2:
        return 0.0
    dv = v - v[0]
    e = int(np.argmax(np.abs(dv)))
    peak = abs(dv[e])
    if peak <= 0.0:
        return 0.0
    s = int(np.argmax(np.abs(dv) >= onset * peak))
    if t[e] <= t[s]:
        return 0.0
    return float(-(v[e] - v[s]) / (t[e] - t[s]))


def survival_space(own_crush: float, zone_length: float) -> float:
    """Crush of one end past its crush zone [m]: max(own crush - zone length, 0)."""
    return max(float(own_crush) - float(zone_length), 0.0)


def indicator_indices(ind: VehicleIndicators, wheel_lift_limit: float, crush_limit: float,
                      acceleration_limit: float) -> tuple[float, float, float]:
    """Index_i = (val_c - val_s) / val_s for the three indicators (Eq. 24's inputs)."""
    for name, lim in (("wheel_lift_limit", wheel_lift_limit), ("crush_limit", crush_limit),
                      ("acceleration_limit", acceleration_limit)):
        if not (np.isfinite(lim) and lim > 0):
            raise ValueError(f"{name} = {lim}: must be a finite number > 0")
    return ((ind.wheel_lift - wheel_lift_limit) / wheel_lift_limit,
            (ind.car_end_crush - crush_limit) / crush_limit,
            (ind.acceleration - acceleration_limit) / acceleration_limit)


def vehicle_safety_score(indices: tuple[float, float, float]) -> float:
    """Eq. 24: VSS = 0.3956 Index_wl + 0.3297 Index_cru + 0.2747 Index_acc."""
    return float(sum(w * i for w, i in zip(VSS_WEIGHTS, indices)))


def train_collision_state_score(vss: list[float]) -> float:
    """Eq. 25: TCSS = sum of the vehicles' VSS + 10."""
    return float(sum(vss) + TCSS_OFFSET)


#: Readings of the car-end crush indicator (``tcss.crush_reading``).
CRUSH_READINGS = ("per_vehicle", "approach")


def car_end_crush(approach, interface_cars, n_cars: int, reading: str = "per_vehicle",
                  share_a=None) -> tuple[np.ndarray, np.ndarray]:
    """Car-end crush of each end and each vehicle from the interfaces' largest approach.

    ``approach`` (ni,): largest approach of the two end planes beyond first touch at each
    interface [m] (the pair's crush, Eq. 10's x); ``interface_cars`` (ni, 2): the vehicle index
    of end a and end b; ``share_a`` (ni,): fraction of the approach taken by end a (default 1/2).

    ``reading="per_vehicle"``: the two ends are in series and carry the same force, so each
    vehicle's end takes its own share of the approach (half each for two ends of the same type and
    force law, as at every interface of this model: cab-cab at the heading interface,
    intermediate-intermediate inside a trainset); the two shares of an interface sum to its
    approach. ``reading="approach"``: each end reports the pair's whole approach (what a model
    that lumps both ends into one crush zone would call the crush).

    Returns (per_end (ni, 2), per_vehicle (n_cars,)); a vehicle's crush is the larger of its
    two ends' (0 for a vehicle with no end in contact).
    """
    if reading not in CRUSH_READINGS:
        raise ValueError(f"reading = {reading!r}: must be one of {list(CRUSH_READINGS)}")
    x = np.maximum(np.asarray(approach, dtype=float), 0.0)
    cars = np.asarray(interface_cars, dtype=np.int64)
    if x.ndim != 1 or cars.shape != (x.size, 2):
        raise ValueError(f"approach {x.shape} and interface_cars {cars.shape}: must be (ni,) and (ni, 2)")
    if reading == "approach":
        per_end = np.stack([x, x], axis=1)
    else:
        sa = np.full(x.size, 0.5) if share_a is None else np.asarray(share_a, dtype=float)
        if sa.shape != x.shape or not np.all((sa >= 0.0) & (sa <= 1.0)):
            raise ValueError(f"share_a = {sa!r}: must be (ni,) fractions in [0, 1]")
        per_end = np.stack([sa * x, x - sa * x], axis=1)
    per_vehicle = np.zeros(int(n_cars))
    for k in range(x.size):
        for e in range(2):
            c = cars[k, e]
            per_vehicle[c] = max(per_vehicle[c], per_end[k, e])
    return per_end, per_vehicle
