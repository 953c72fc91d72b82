"""Builders packing device parameters into the flat arrays of ``crash_env.core.devices``.

Run once per design (cheap, Python). Index layouts are the CP_* / AP_* constants of the core.
"""

from __future__ import annotations

import bisect
import math
from typing import NamedTuple

import numpy as np

from ..core import devices as _core

__all__ = [
    "coupler_params",
    "curve_table",
    "buffer_as_curve",
    "buffer_table",
    "rigid_coupler_params",
    "steepest_slope",
    "buffers_in_series",
    "SeriesPath",
    "series_path",
    "tube_as_curve",
    "anti_climber_as_curve",
    "coupler_envelope_curve",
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
    tube = coupler.collapse_tube
    if tube.curve is not None:  # the tube stage from the curve: it starts at its first force
        p[_core.CP_FCT] = tube.curve[0][1]
    _core.coupler_derive(p)
    buf = coupler.buffer.curve
    if buf is not None:  # the transition starts at the curve's last force (k_b s_b only to rounding)
        fb = float(buf[-1][1])
        p[_core.CP_XTRIG] = p[_core.CP_SB] + (p[_core.CP_FCT] - fb) / p[_core.CP_KT]
        p[_core.CP_XFULL] = p[_core.CP_XTRIG] + p[_core.CP_SCT]
    if tube.curve is not None or buf is not None:  # the overload on the virgin curve (the shearing
        # force exceeds the tube's, and so the buffer's: the first branch is only for completeness)
        fov = p[_core.CP_FOV]
        fb = p[_core.CP_KB] * p[_core.CP_SB] if buf is None else float(buf[-1][1])
        end = tube.curve[-1][1] if tube.curve is not None else p[_core.CP_FCT]
        if fov <= fb:
            p[_core.CP_XOV] = fov / p[_core.CP_KB]
        elif fov <= p[_core.CP_FCT]:
            p[_core.CP_XOV] = p[_core.CP_SB] + (fov - fb) / p[_core.CP_KT]
        else:
            p[_core.CP_XOV] = p[_core.CP_XFULL] + (fov - end) / p[_core.CP_KR]
    return p


def buffer_table(coupler) -> tuple[np.ndarray, int]:
    """The packed buffer table (TAB_SIZE,) of a ``config.devices.Coupler`` and its point count:
    its ``buffer.curve`` (:func:`curve_table`), (zeros, 0) for the linear buffer."""
    return curve_table(coupler.buffer.curve)


def rigid_coupler_params(coupler: np.ndarray, ratio: float) -> np.ndarray:
    """Packed params of a rigid wall's side of a heading coupler pair, opposite the packed coupler
    ``coupler``: one linear elastic stage of ``ratio`` times that coupler's stiffest slope (its
    buffer, transition and rigid stages), unloading on itself (no energy absorbed), over a stroke no
    run reaches and an overload no run reaches, its swing limits those of the coupler."""
    p = coupler.copy()
    k = ratio * max(coupler[_core.CP_KB], coupler[_core.CP_KT], coupler[_core.CP_KR])
    reach = 1e3  # [m]: the stroke of the linear stage, beyond any run
    p[_core.CP_KB] = p[_core.CP_KT] = p[_core.CP_KR] = k
    p[_core.CP_SB] = reach
    # unloading on the loading line: Eq. 21 takes max(F_un, f_ut) and f_ut (slope k_t = k through
    # (d_max, k d_max)) is that line; a buffer ratio below 1 keeps F_un under it (r = 1 would make
    # the two lines one, which the energy's crossing point divides by)
    p[_core.CP_R] = 0.5
    p[_core.CP_FCT] = k * reach  # no transition and no tube within the reach
    p[_core.CP_SCT] = 0.0
    p[_core.CP_FOV] = 2.0 * k * reach
    p[_core.CP_MODE] = _core.MODE_SHEAR
    _core.coupler_derive(p)
    return p


def steepest_slope(curve) -> float:
    """The steepest segment's slope of a curve [N/m]."""
    return max((f1 - f0) / (x1 - x0) for (x0, f0), (x1, f1) in zip(curve[:-1], curve[1:]))


def buffers_in_series(anti_climber, buffers) -> tuple[tuple[float, float], ...]:
    """The loading envelope of a wagon's two side buffers (``config.partners.SideBuffers``, side by
    side: twice one buffer's force) in series with the moving unit's anti-climber (Eq. 22: elastic
    k_a up to F_s, then F_s over its stroke) that meets their heads (docs/model.md 8b): at one force
    F the compressions add, x(F) = F / k_a + x_buf(F), x_buf the inverse of the buffers' curve; past
    their last point the buffers are solid (x_buf = their stroke). Then F_s over the stroke."""
    fs, ka, ds = float(anti_climber.steady_force), float(anti_climber.contact_stiffness), float(anti_climber.stroke)
    xs = [x for x, _ in buffers.curve]
    fb = [2.0 * f for _, f in buffers.curve]
    levels = [f for f in fb[1:] if f < fs] + [fs]
    out = [(0.0, 0.0)]
    for f in levels:
        x_buf = float(np.interp(f, fb, xs)) if f <= fb[-1] else xs[-1]
        out.append((f / ka + x_buf, f))
    out.append((out[-1][0] + ds, fs))
    return tuple(out)


class SeriesPath(NamedTuple):
    """Two crush members in series under a growing total crush (:func:`series_path`): the pair's
    loading envelope as a curve of at most ``max_points`` points, and member a's share of it."""

    curve: tuple  #: ((X, F), ...) the pair's envelope, its last segment flat (the last force held)
    crush_a: tuple  #: member a's crush at each X of ``curve`` [m]


def _piecewise(curve, hold: bool):
    """F(d) of a piecewise-linear curve; beyond its last point the last force (hold) or the last
    segment going on."""
    xs = [float(p[0]) for p in curve]
    fs = [float(p[1]) for p in curve]
    k_end = (fs[-1] - fs[-2]) / (xs[-1] - xs[-2])

    def f(d: float) -> float:
        if d <= 0.0:
            return 0.0
        if d >= xs[-1]:
            return fs[-1] if hold else max(fs[-1] + k_end * (d - xs[-1]), 0.0)
        i = bisect.bisect_right(xs, d) - 1
        return fs[i] + (fs[i + 1] - fs[i]) * (d - xs[i]) / (xs[i + 1] - xs[i])
    return f


def series_path(f_a, k_a: float, f_b, k_b: float, x_end: float, step: float = 1e-3,
                max_points: int = _core.MAX_TAB_POINTS) -> SeriesPath:
    """The loading path of two crush members in series (a massless node between them) as their
    total crush X grows from 0 to ``x_end``: member i loads on its envelope f_i (a function of its
    own crush, F(0) = 0) beyond its largest crush so far and unloads and reloads below it on its
    elastic slope k_i, no tension. At each X the node's position d_a is the first root, from the
    last one on, of F_a(d_a) = F_b(X - d_a) (so a softening member crushes while the other unloads
    elastically: the weaker one localises). The path, sampled every ``step``, is reduced to at most
    ``max_points`` points (Ramer-Douglas-Peucker on F, its tolerance grown until it fits; the last
    segment made flat)."""
    dm = [0.0, 0.0]
    env = (f_a, f_b)
    ks = (k_a, k_b)

    def force(i: int, d: float) -> float:
        if d >= dm[i]:
            return env[i](d)
        return max(0.0, env[i](dm[i]) - ks[i] * (dm[i] - d))

    xs, fs, das = [0.0], [0.0], [0.0]
    da = 0.0
    n = int(math.ceil(x_end / step))
    for j in range(1, n + 1):
        X = j * step

        def r(d):
            return force(0, d) - force(1, X - d)
        r0 = r(da)
        if r0 != 0.0:
            sign = 1.0 if r0 < 0.0 else -1.0  # r < 0: a too little crushed
            h = 1e-7
            lo = da
            hi = da
            while True:
                hi = min(max(da + sign * h, 0.0), X)
                if (r(hi) < 0.0) != (r0 < 0.0) or hi in (0.0, X):
                    break
                lo = hi
                h *= 2.0
            for _ in range(48):
                mid = 0.5 * (lo + hi)
                if (r(mid) < 0.0) == (r0 < 0.0):
                    lo = mid
                else:
                    hi = mid
            da = 0.5 * (lo + hi)
        F = force(0, da)
        dm[0] = max(dm[0], da)
        dm[1] = max(dm[1], X - da)
        xs.append(X)
        fs.append(F)
        das.append(da)
    xs, fs, das = np.array(xs), np.array(fs), np.array(das)
    scale = max(float(np.max(fs)), 1.0)
    tol = 1e-4 * scale
    while True:
        keep = _rdp(xs, fs, tol)
        if len(keep) <= max_points - 1:
            break
        tol *= 1.5
    keep = list(keep)
    curve = [(float(xs[i]), float(fs[i])) for i in keep]
    crush_a = [float(das[i]) for i in keep]
    curve.append((curve[-1][0] + 1.0, curve[-1][1]))  # the last force held
    crush_a.append(crush_a[-1])
    return SeriesPath(tuple(curve), tuple(crush_a))


def _rdp(x: np.ndarray, y: np.ndarray, tol: float) -> list[int]:
    """Indices kept by Ramer-Douglas-Peucker with the vertical distance (y units) as the error."""
    keep = {0, len(x) - 1}
    stack = [(0, len(x) - 1)]
    while stack:
        i, j = stack.pop()
        if j <= i + 1:
            continue
        t = (x[i + 1:j] - x[i]) / (x[j] - x[i])
        err = np.abs(y[i + 1:j] - (y[i] + t * (y[j] - y[i])))
        m = int(np.argmax(err))
        if err[m] > tol:
            keep.add(i + 1 + m)
            stack += [(i, i + 1 + m), (i + 1 + m, j)]
    return sorted(keep)


def curve_table(curve, x_scale: float = 1.0) -> tuple[np.ndarray, int]:
    """A curve's packed table (TAB_SIZE,) and its point count; (zeros, 0) for none.

    Point i (core.devices TAB_*): x_i [m] (times ``x_scale``: two equal devices in series take
    twice the stroke at the same force), F_i [N], W_i, the envelope's work from x_0 to x_i [J]
    (trapezoids, exact for the piecewise-linear F), and the slope of the segment from it [N/m]
    (the last point: the last segment's); the points past n zeros.
    """
    tab = np.zeros((_core.MAX_TAB_POINTS, _core.TAB_NCOL))
    if curve is None:
        return tab.reshape(_core.TAB_SIZE), 0
    pts = np.asarray(curve, dtype=np.float64)
    n = pts.shape[0]
    if n > _core.MAX_TAB_POINTS:
        raise ValueError(f"curve of {n} points: a packed table holds at most {_core.MAX_TAB_POINTS}")
    tab[:n, _core.TAB_X] = pts[:, 0] * x_scale
    tab[:n, _core.TAB_F] = pts[:, 1]
    for i in range(1, n):
        dx = tab[i, _core.TAB_X] - tab[i - 1, _core.TAB_X]
        tab[i - 1, _core.TAB_K] = (tab[i, _core.TAB_F] - tab[i - 1, _core.TAB_F]) / dx
        tab[i, _core.TAB_W] = tab[i - 1, _core.TAB_W] + 0.5 * (tab[i - 1, _core.TAB_F] + tab[i, _core.TAB_F]) * dx
    tab[n - 1, _core.TAB_K] = tab[n - 2, _core.TAB_K]
    return tab.reshape(_core.TAB_SIZE), n


def tube_as_curve(coupler) -> tuple[tuple[float, float], ...]:
    """The built-in constant-force tube of a ``config.devices.Coupler`` as a curve: [[0, F_ct],
    [s_ct, F_ct]] (the buffer, transition and rigid stages stay the coupler's own, so the
    tabulated coupler's law is the built-in one, docs/model.md 6a)."""
    ct = coupler.collapse_tube
    return ((0.0, float(ct.force)), (float(ct.stroke), float(ct.force)))


def buffer_as_curve(coupler) -> tuple[tuple[float, float], ...]:
    """The built-in linear buffer of a ``config.devices.Coupler`` as a curve: [[0, 0], [s_b, k_b s_b]]
    (the same law to rounding: the table's slope is k_b s_b / s_b, docs/model.md 6a)."""
    b = coupler.buffer
    return ((0.0, 0.0), (float(b.stroke), float(b.stiffness) * float(b.stroke)))


def anti_climber_as_curve(anti_climber) -> tuple[tuple[float, float], ...]:
    """Eq. 22 of a ``config.devices.AntiClimber`` as a curve of one anti-climber: elastic k_a up to
    F_s, then F_s over the stroke d_s (its last x is where Eq. 22's stroke is used up)."""
    fs, ka, ds = float(anti_climber.steady_force), float(anti_climber.contact_stiffness), float(anti_climber.stroke)
    return ((0.0, 0.0), (fs / ka, fs), (fs / ka + ds, fs))


def coupler_envelope_curve(coupler) -> tuple[tuple[float, float], ...]:
    """The whole loading curve of a built-in coupler (buffer, transition, tube, rigid stage up to
    the overload force) as a curve for :func:`crash_env.core.devices.tabulated_force` (a device with
    elastic unloading: the envelope is the same, the unloading is not Eq. 21's)."""
    p = coupler_params(coupler)
    buf, nb = buffer_table(coupler)
    xb = [x for x, _ in coupler.buffer.curve[:-1]] if coupler.buffer.curve is not None else [0.0]
    xs = xb + [p[_core.CP_SB], p[_core.CP_XTRIG], p[_core.CP_XFULL], p[_core.CP_XOV]]
    return tuple((float(x), float(_core._coupler_loading(p, _core.empty_table(), 0, buf, nb, x)[0])) for x in xs)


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
