"""Builders packing device parameters into the flat arrays of ``crash_env.core.devices``.

Run once per design (cheap, Python). Index layouts are the CP_* / AP_* constants of the core.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from ..core import devices as _core

__all__ = [
    "coupler_params",
    "anti_climber_params",
    "StopParams",
    "stop_params",
    "DeviceParams",
    "device_params",
    "new_coupler_state",
    "new_anti_climber_state",
]

def coupler_params(coupler) -> np.ndarray:
    """Pack a ``config.devices.Coupler`` into (COUPLER_NPARAM,) float64 (derived entries filled)."""
    p = np.zeros(_core.COUPLER_NPARAM)
    p[_core.CP_KB] = coupler.buffer.stiffness
    p[_core.CP_SB] = coupler.buffer.stroke
    p[_core.CP_R] = coupler.buffer.unloading_ratio
    p[_core.CP_FCT] = coupler.collapse_tube.force
    p[_core.CP_SCT] = coupler.collapse_tube.stroke
    p[_core.CP_KT] = coupler.transition_stiffness
    p[_core.CP_KR] = coupler.rigid_stiffness
    p[_core.CP_FOV] = coupler.shear_force
    p[_core.CP_MODE] = _core.MODE_SHEAR if coupler.overload == "shear" else _core.MODE_INSTABILITY
    p[_core.CP_RES] = coupler.instability.residual_ratio
    p[_core.CP_LD] = coupler.instability.drop_stroke
    p[_core.CP_ANG] = coupler.instability.deflection_angle
    sw = coupler.swing
    p[_core.CP_TV] = sw.vertical_limit
    p[_core.CP_TH] = sw.horizontal_limit
    p[_core.CP_KS] = sw.stop_stiffness
    p[_core.CP_KCV] = sw.vertical_centring
    p[_core.CP_KCH] = sw.horizontal_centring
    p[_core.CP_MU] = sw.pivot_friction
    p[_core.CP_RP] = sw.pivot_radius
    p[_core.CP_BSIDE] = {"misalignment": 0.0, "left": 1.0, "right": -1.0}[coupler.instability.buckling_side]
    p[_core.CP_BIMP] = 1.0  # pack() draws the seeded side per coupler
    car = coupler.carrier
    if car is not None:
        p[_core.CP_CARD] = car.distance
        p[_core.CP_CARG] = car.clearance
        p[_core.CP_CARK] = car.stiffness
        p[_core.CP_CARF] = car.strength
        p[_core.CP_CARMU] = car.friction
    _core.coupler_derive(p)
    return p


def anti_climber_params(anti_climber, gap: float = 0.0) -> np.ndarray:
    """Pack a ``config.devices.AntiClimber`` into (ANTI_CLIMBER_NPARAM,) float64.

    gap: d_g [m], the initial distance between the two faces (the simulation knows it from the
    geometry; 0 when the approach is measured from first touch).
    """
    if not (np.isfinite(gap) and gap >= 0):
        raise ValueError(f"gap = {gap!r}: anti-climber initial gap d_g must be finite and >= 0 m")
    p = np.zeros(_core.ANTI_CLIMBER_NPARAM)
    p[_core.AP_DG] = gap
    p[_core.AP_KA] = anti_climber.contact_stiffness
    p[_core.AP_FS] = anti_climber.steady_force
    p[_core.AP_DS] = anti_climber.stroke
    p[_core.AP_KI] = anti_climber.interlock_stiffness
    p[_core.AP_FREL] = anti_climber.interlock_release_force
    p[_core.AP_H] = anti_climber.plate_height
    return p


class StopParams(NamedTuple):
    """Eq. 23 parameters: stiffness [N/m] and clearances delta [m] of the stops (vertical stops:
    one in compression, the bump stop, and one in extension, the lifting stop)."""

    stiffness: float
    secondary_lateral_clearance: float
    secondary_vertical_clearance: float
    secondary_vertical_extension_clearance: float
    primary_vertical_clearance: float
    primary_vertical_extension_clearance: float


def stop_params(stops) -> StopParams:
    return StopParams(
        float(stops.stiffness),
        float(stops.secondary_lateral_clearance),
        float(stops.secondary_vertical_clearance),
        float(stops.secondary_vertical_extension_clearance),
        float(stops.primary_vertical_clearance),
        float(stops.primary_vertical_extension_clearance),
    )


class DeviceParams(NamedTuple):
    heading_coupler: np.ndarray  # (COUPLER_NPARAM,)
    intermediate_coupler: np.ndarray  # (COUPLER_NPARAM,)
    anti_climber: np.ndarray  # (ANTI_CLIMBER_NPARAM,)
    stops: StopParams


def device_params(config) -> DeviceParams:
    """All device arrays of one design (``config.devices``)."""
    d = config.devices
    if d.heading_coupler.overload != "shear":  # the series solver needs monotone couplers
        raise ValueError(
            f"devices.heading_coupler.overload = {d.heading_coupler.overload!r}: must be 'shear'"
        )
    return DeviceParams(
        coupler_params(d.heading_coupler),
        coupler_params(d.intermediate_coupler),
        anti_climber_params(d.anti_climber),
        stop_params(d.stops),
    )


def new_coupler_state() -> np.ndarray:
    """Fresh coupler state (COUPLER_NSTATE,) zeros: see CS_* in core.devices."""
    return np.zeros(_core.COUPLER_NSTATE)


def new_anti_climber_state() -> np.ndarray:
    """Fresh anti-climber state (ANTI_CLIMBER_NSTATE,) zeros: see AS_* in core.devices."""
    return np.zeros(_core.ANTI_CLIMBER_NSTATE)
