"""Crash-energy device force laws with memory (docs/model.md sections 5-7, paper Eq. 10, 16-23).

Every kernel is compiled by :func:`crash_env.core._jit.jit`, deterministic and allocation-free, and can be called from
inside another compiled time loop. Parameters are flat float64 arrays packed once per design by
``crash_env.model.devices`` / ``crash_env.model.car_ends`` (index constants below); memory lives
in float64 state arrays updated in place. Sign convention: compression positive (a positive
force pushes the two attached bodies apart).

Energy contract (for the energy balance): for every device, over any path that starts from a
fresh state, ``work done on the device = absorbed + stored`` where ``absorbed`` (irreversible:
tube F_ct * p, buffer hysteresis, crush, fracture) and ``stored`` (elastic, recoverable at the
current displacement) come from the ``*_energy`` companions. The laws are rate-independent, so
they take the displacement only.
"""

from __future__ import annotations

import math

import numpy as np

from numba import types
from numba.extending import overload
from numba.np.unsafe.ndarray import to_fixed_tuple

from ._jit import jit
from .geometry import clip_convex, polygon_centroid, shape_coefficient_poly, translate_into


def _values(a, n):
    """The first ``n`` entries of the 1-D array ``a`` as a tuple: its values, which a compiled
    call takes without the atomic reference count it takes on an array. In compiled code ``n``
    must be a compile-time constant (Numba's ``to_fixed_tuple``); interpreted, ``tuple(a[:n])``."""
    return tuple(a[:n])


@overload(_values, prefer_literal=True)
def _values_compiled(a, n):
    if isinstance(n, types.IntegerLiteral):
        return lambda a, n: to_fixed_tuple(a, n)
    return None


# ---------------------------------------------------------------------------------------------
# Tabulated force-crush laws (docs/model.md 6a): a piecewise-linear envelope F(x)
# ---------------------------------------------------------------------------------------------
#: a table: (TAB_SIZE,) float64, point i at [i TAB_NCOL + TAB_X, + TAB_F, + TAB_W, + TAB_K]: x_i
#: [m], F_i [N], W_i = integral of F from x_0 to x_i [J] and the slope of the segment from point i
#: [N/m] (the last point: the last segment's), filled at pack time; the first n points used
#: (n >= 2, x strictly increasing), the rest zeros; beyond its last point the last segment goes on
TAB_X, TAB_F, TAB_W, TAB_K = 0, 1, 2, 3
TAB_NCOL = 4
MAX_TAB_POINTS = 32
TAB_SIZE = MAX_TAB_POINTS * TAB_NCOL


def empty_table() -> np.ndarray:
    """A table of no points, for a device that follows its built-in law (n = 0: its entries are
    never read): zeros (TAB_SIZE,), the type of a packed table's row (Packed.dev_tab[k, slot])."""
    return np.zeros(TAB_SIZE)


#: generic law with elastic unloading (tabulated_force): state [d_max, F_max], zeros when new
TS_DMAX, TS_FMAX = 0, 1
TAB_NSTATE = 2


@jit(inline=True)
def table_segment(tab, n, x):
    """Index i (0 <= i <= n - 2) of the segment [x_i, x_i+1] of the table holding x: the first for
    x below x_1, the last beyond x_n-2 (the extension). Bisection over the n used rows."""
    lo = 0
    hi = n - 1
    while hi - lo > 1:
        mid = (lo + hi) >> 1
        if tab[mid * TAB_NCOL + TAB_X] <= x:
            lo = mid
        else:
            hi = mid
    return lo


@jit(inline=True)
def table_envelope(tab, n, x):
    """(F [N], W [J]) of a table's envelope at x >= x_0 [m]: linear interpolation, and the work
    from x_0, exact for the piecewise-linear F (trapezoids); beyond the last point the last
    segment extended."""
    j = table_segment(tab, n, x) * TAB_NCOL
    x0 = tab[j + TAB_X]
    f0 = tab[j + TAB_F]
    d = x - x0
    f = f0 + tab[j + TAB_K] * d
    return f, tab[j + TAB_W] + 0.5 * (f0 + f) * d


@jit
def tabulated_force(tab, n, ku, s, x):
    """Force [N] of a tabulated law with elastic unloading at compression x [m]; updates s.

    tab: a table (x_0 = 0, F_0 = 0, TAB_*) with n points; ku: unloading stiffness [N/m], at least
    every slope of the envelope; s: (TAB_NSTATE,) zeros when new. Beyond the largest compression
    d_max reached the envelope; below it unloading and reloading on one line of slope ku through
    (d_max, F_max), never below zero (permanent set d_max - F_max / ku); no tension.
    """
    if x > s[TS_DMAX]:
        f, _ = table_envelope(tab, n, x)
        s[TS_DMAX] = x
        s[TS_FMAX] = f
        return f
    return max(0.0, s[TS_FMAX] - ku * (s[TS_DMAX] - x))


@jit
def tabulated_energy(tab, n, ku, s, x):
    """(absorbed [J], stored [J]) of :func:`tabulated_force` at x (state committed): the envelope's
    work up to d_max less the elastic energy F_max^2 / (2 ku) it gives back, and the elastic energy
    F(x)^2 / (2 ku) of the unloading line at x. Work done = absorbed + stored over any path."""
    dmax = s[TS_DMAX]
    if dmax <= 0.0:
        return 0.0, 0.0
    fm, w = table_envelope(tab, n, dmax)
    f = max(0.0, fm - ku * (dmax - x))
    return w - 0.5 * fm * fm / ku, 0.5 * f * f / ku


# ---------------------------------------------------------------------------------------------
# Coupler: parameter and state layout
# ---------------------------------------------------------------------------------------------
#: params[...] of a coupler (float64, length COUPLER_NPARAM)
CP_KB = 0  # k_b buffer stiffness [N/m] (draft side uses it too)
CP_SB = 1  # s_b buffer stroke [m]
CP_R = 2  # r buffer unloading ratio [-], F_un = r k_b (x - p)
CP_FCT = 3  # F_ct collapse-tube force [N]
CP_SCT = 4  # s_ct collapse-tube stroke [m]
CP_KT = 5  # k_t transition / loading-unloading transition slope [N/m]
CP_KR = 6  # k_r rigid slope after the tube stroke [N/m]
CP_FOV = 7  # overload force [N]: shearing force (shear) or buckling load (instability)
CP_MODE = 8  # 0 shear-off, 1 instability
CP_RES = 9  # residual force ratio after buckling [-]
CP_LD = 10  # drop stroke of the instability characteristic [m]
CP_ANG = 11  # deflection angle of a buckled coupler [rad]
CP_XTRIG = 12  # derived: compression where the tube starts [m]
CP_XFULL = 13  # derived: compression where the tube stroke is used up [m]
CP_XOV = 14  # derived: compression where the virgin curve reaches the overload force [m]
# swing of the bar about its pivots (docs/model.md 6, coupler geometry)
CP_TV = 15  # vertical swing limit relative to a carbody [rad]
CP_TH = 16  # horizontal swing limit [rad]
CP_KS = 17  # swing-stop stiffness [N m/rad]
CP_KCV = 18  # vertical centring stiffness [N m/rad]
CP_KCH = 19  # horizontal centring stiffness [N m/rad]
CP_MU = 20  # pivot friction coefficient [-]
CP_RP = 21  # pivot friction radius [m]
CP_BSIDE = 22  # buckling side: 0 follow the misalignment, +1 left (+y), -1 right (-y)
CP_BIMP = 23  # imperfection side (+1 / -1) of an exactly aligned joint (seeded, per coupler)
# carrier under the shank (docs/model.md 6, coupler carrier): a push-only vertical support at
# distance CP_CARD ahead of the pivot that holds the shank up against its own carbody
CP_CARD = 24  # distance of the carrier from the pivot along the shank [m] (0: no carrier)
CP_CARG = 25  # vertical clearance between shank and carrier at rest [m]
CP_CARK = 26  # carrier stiffness [N/m]
CP_CARF = 27  # carrier strength: largest vertical force it transmits [N]
CP_CARMU = 28  # friction coefficient of the shank sliding sideways on the carrier [-]
COUPLER_NPARAM = 29

#: angular-rate regularisation of the pivot friction torque [rad/s]
PIVOT_FRICTION_RATE = 0.01

#: state[...] of a coupler (float64, length COUPLER_NSTATE, fresh = zeros)
CS_DMAX = 0  # d_max: largest compression reached [m]
CS_FMAX = 1  # F_max: force of the loading curve at d_max [N]
CS_TUBE = 2  # p: collapse-tube stroke consumed [m] (only grows)
CS_SHEARED = 3  # 1 once sheared off (force zero for good)
CS_BUCKLED = 4  # 1 once unstable (instability characteristic)
COUPLER_NSTATE = 5

MODE_SHEAR = 0.0
MODE_INSTABILITY = 1.0


@jit
def coupler_derive(p):
    """Fill the derived entries CP_XTRIG, CP_XFULL, CP_XOV of a coupler's params in place."""
    fb = p[CP_KB] * p[CP_SB]
    xtrig = p[CP_SB] + (p[CP_FCT] - fb) / p[CP_KT]
    xfull = xtrig + p[CP_SCT]
    fov = p[CP_FOV]
    if fov <= fb:
        xov = fov / p[CP_KB]
    elif fov <= p[CP_FCT]:
        xov = p[CP_SB] + (fov - fb) / p[CP_KT]
    else:
        xov = xfull + (fov - p[CP_FCT]) / p[CP_KR]
    p[CP_XTRIG] = xtrig
    p[CP_XFULL] = xfull
    p[CP_XOV] = xov


@jit(inline=True)
def _buffer_force(p, buf, nb, u):
    """Force [N] of the buffer's loading curve at buffer compression u >= 0 [m]: k_b u (nb = 0) or
    the buffer table (docs/model.md 6a; beyond its last point its last segment goes on)."""
    if nb == 0:
        return p[CP_KB] * u
    f, _ = table_envelope(buf, nb, u)
    return f


@jit(inline=True)
def _buffer_work(p, buf, nb, u):
    """Work [J] of the buffer's loading curve from 0 to u >= 0 [m] (:func:`_buffer_force`)."""
    if nb == 0:
        return 0.5 * p[CP_KB] * u * u
    _, w = table_envelope(buf, nb, u)
    return w


@jit(inline=True)
def _coupler_loading(p, tab, n, buf, nb, x):
    """Loading curve f_lo (docs/model.md 6 default) before overload, 0 <= x <= x_ov: (F [N], work [J]).

    The buffer stage is k_b x (nb = 0) or the buffer table (docs/model.md 6a: its last x CP_SB, its
    last force the buffer limit F_b; nb points). The tube stage is the constant force F_ct (n = 0)
    or the table (docs/model.md 6a: the tube force over the tube stroke q = x - x_trig, its first
    force CP_FCT, its last x CP_SCT, CP_XOV set by the packer; n points)."""
    kb = p[CP_KB]
    sb = p[CP_SB]
    kt = p[CP_KT]
    fct = p[CP_FCT]
    xtrig = p[CP_XTRIG]
    xfull = p[CP_XFULL]
    if x <= 0.0:
        return 0.0, 0.0
    if nb == 0:
        if x <= sb:  # buffer stage
            return kb * x, 0.5 * kb * x * x
        fb = kb * sb
        w = 0.5 * fb * sb
    else:
        if x <= sb:  # buffer stage: the table
            return table_envelope(buf, nb, x)
        j = (nb - 1) * TAB_NCOL
        fb = buf[j + TAB_F]
        w = buf[j + TAB_W]
    if x <= xtrig:  # transition: buffer at its limit, force rising to the tube force
        d = x - sb
        return fb + kt * d, w + fb * d + 0.5 * kt * d * d
    w += 0.5 * (fb + fct) * (xtrig - sb)
    q = min(x, xfull) - xtrig  # the tube stroke used
    if n == 0:
        ft = fct
        wt = fct * q
    else:
        ft, wt = table_envelope(tab, n, q)
    if x <= xfull:  # collapse-tube stage
        return ft, w + wt
    w += wt
    d = x - xfull  # rigid stage
    return ft + p[CP_KR] * d, w + ft * d + 0.5 * p[CP_KR] * d * d


@jit(inline=True)
def _coupler_virgin(p, tab, n, buf, nb, x):
    """Virgin curve for any x >= 0 including the instability characteristic: (F, work)."""
    xov = p[CP_XOV]
    fo, w = _coupler_loading(p, tab, n, buf, nb, min(x, xov))  # shear: the curve stops at x_ov
    if x <= xov or p[CP_MODE] == MODE_SHEAR:
        return fo, w
    # instability (paper Fig. 8 lost; shape of Zhang et al. 2023): from the overload force a
    # linear drop to residual_ratio * F_ov over drop_stroke, then a constant residual force
    fr = p[CP_RES] * fo
    ld = p[CP_LD]
    d = x - xov
    if d <= ld:
        f = fo - (fo - fr) * d / ld
        return f, w + 0.5 * (fo + f) * d
    return fr, w + 0.5 * (fo + fr) * ld + fr * (d - ld)


@jit
def _coupler_tube(p, dmax):
    """Tube stroke consumed p [m] once the virgin curve has reached dmax."""
    x = min(dmax, p[CP_XOV])
    return min(max(x - p[CP_XTRIG], 0.0), p[CP_SCT])


@jit
def _coupler_unload_slope(p, dmax, buckled):
    if buckled > 0.5 or dmax > p[CP_XFULL]:
        return p[CP_KR]
    return p[CP_KT]


@jit
def _coupler_below(p, buf, nb, dmax, fmax, tube, buckled, x):
    """Force for x <= d_max: Eq. 21, F = max(F_un(x), f_ut(x)) with F_un = r F_buf(x - p), draft
    side below its zero: -F_buf(p - x), the buffer's loading curve mirrored (k_b (x - p) for nb = 0)."""
    ku = _coupler_unload_slope(p, dmax, buckled)
    kb = p[CP_KB]
    fut = fmax - ku * (dmax - x)  # Eq. 21 f_ut: loading-unloading transition
    if buckled > 0.5:
        x0 = dmax - fmax / ku
        if x >= x0:
            return fut
        if nb == 0:
            return kb * (x - x0)  # draft side, symmetric linear
        return -_buffer_force(p, buf, nb, x0 - x)  # draft side, the buffer curve mirrored
    if x >= tube:
        if nb == 0:
            fun = p[CP_R] * kb * (x - tube)  # buffer unloading curve
        else:
            fun = p[CP_R] * _buffer_force(p, buf, nb, x - tube)  # the buffer curve scaled by r
        return max(fun, fut)  # Eq. 21
    if nb == 0:
        return kb * (x - tube)  # draft side, symmetric linear, no failure in tension
    return -_buffer_force(p, buf, nb, tube - x)  # draft side, the buffer curve mirrored


@jit(inline=True)
def coupler_trial_force(p, tab, n, buf, nb, s, x, cap):
    """Coupler force [N] at compression x [m] for state s, without changing s.

    tab, n: the tabulated tube, buf, nb: the tabulated buffer (:func:`_coupler_loading`; n = 0,
    nb = 0: none, the table not read).
    ``cap`` > 0.5: a non-sheared coupler past its shearing compression returns the shearing force
    instead of 0 (used by the series solver to keep the split monotone).
    """
    if s[CS_SHEARED] > 0.5:
        return 0.0
    dmax = s[CS_DMAX]
    if x > dmax:
        if p[CP_MODE] == MODE_SHEAR and x > p[CP_XOV]:
            return p[CP_FOV] if cap > 0.5 else 0.0
        f, _ = _coupler_virgin(p, tab, n, buf, nb, x)
        return f
    return _coupler_below(p, buf, nb, dmax, s[CS_FMAX], s[CS_TUBE], s[CS_BUCKLED], x)


@jit
def coupler_commit(p, tab, n, buf, nb, s, x):
    """Update the memory of state s for compression x [m] (d_max, F_max, p, flags only grow)."""
    if s[CS_SHEARED] > 0.5 or x <= s[CS_DMAX]:
        return
    if p[CP_MODE] == MODE_SHEAR and x > p[CP_XOV]:
        s[CS_SHEARED] = 1.0  # shear-off: the coupler carries no load from now on
        s[CS_DMAX] = p[CP_XOV]
        s[CS_FMAX] = p[CP_FOV]
        s[CS_TUBE] = _coupler_tube(p, p[CP_XOV])
        return
    f, _ = _coupler_virgin(p, tab, n, buf, nb, x)
    s[CS_DMAX] = x
    s[CS_FMAX] = f
    s[CS_TUBE] = _coupler_tube(p, x)
    if x > p[CP_XOV]:
        s[CS_BUCKLED] = 1.0


@jit
def coupler_force(p, tab, n, buf, nb, s, x):
    """Composite-curve coupler force [N] at compression x [m]; updates state s in place.

    p: (COUPLER_NPARAM,) from ``model.devices.coupler_params``; tab, n: its tabulated tube
    (docs/model.md 6a; n = 0: the constant tube force, tab not read); buf, nb: its tabulated
    buffer (nb = 0: the linear buffer k_b, buf not read); s: (COUPLER_NSTATE,) zeros when new.
    Loading beyond d_max follows f_lo (buffer k_b or its table F_buf, transition k_t, tube F_ct,
    rigid k_r); below d_max Eq. 21's max(F_un, f_ut) with F_un = r F_buf(x - p), the same path
    for unloading and reloading, so a velocity reversal gives neither a jump nor chatter.
    Tension: draft side -F_buf(p - x) (k_b (x - p)), elastic.
    Overload (virgin curve reaching CP_FOV): shear-off (force 0 for good) or the instability
    characteristic (drop to the residual level, unload/reload with k_r).
    """
    coupler_commit(p, tab, n, buf, nb, s, x)
    return coupler_trial_force(p, tab, n, buf, nb, s, x, 0.0)


@jit(inline=True)
def _buffer_crossing(p, buf, nb, c0, ku):
    """Buffer compression q_c [m] where the unloading transition c0 + ku q (q = x - p) meets the
    buffer's unloading curve r F_buf(q) of a tabulated buffer: h(q) = c0 + ku q - r F_buf(q) rises
    (every slope of the table below k_t <= ku, r <= 1), so a bisection over the table's points
    finds its segment (the last one extended beyond the last point) and the segment's line the
    crossing."""
    r = p[CP_R]
    lo = 0
    hi = nb - 1
    while hi - lo > 1:
        mid = (lo + hi) >> 1
        j = mid * TAB_NCOL
        if c0 + ku * buf[j + TAB_X] - r * buf[j + TAB_F] <= 0.0:
            lo = mid
        else:
            hi = mid
    j = lo * TAB_NCOL
    ki = buf[j + TAB_K]
    return (r * (buf[j + TAB_F] - ki * buf[j + TAB_X]) - c0) / (ku - r * ki)


@jit
def _coupler_below_integral(p, buf, nb, dmax, fmax, tube, buckled, y):
    """Integral of the below-d_max force from its zero-force point to y [J] (y in the range)."""
    ku = _coupler_unload_slope(p, dmax, buckled)
    kb = p[CP_KB]
    if buckled > 0.5:
        x0 = dmax - fmax / ku
        if y < x0:
            return 0.5 * kb * (y - x0) ** 2 if nb == 0 else _buffer_work(p, buf, nb, x0 - y)
        return 0.5 * ku * (y - x0) ** 2
    if y < tube:
        return 0.5 * kb * (y - tube) ** 2 if nb == 0 else _buffer_work(p, buf, nb, tube - y)
    if nb == 0:
        rk = p[CP_R] * kb
        xc = (fmax - ku * dmax + rk * tube) / (rk - ku)  # F_un meets f_ut
        if y <= xc:
            return 0.5 * rk * (y - tube) ** 2
        fc = rk * (xc - tube)
        fy = fmax - ku * (dmax - y)
        return 0.5 * rk * (xc - tube) ** 2 + 0.5 * (fc + fy) * (y - xc)
    r = p[CP_R]
    qc = _buffer_crossing(p, buf, nb, fmax - ku * (dmax - tube), ku)  # F_un meets f_ut
    xc = tube + qc
    if y <= xc:
        return r * _buffer_work(p, buf, nb, y - tube)
    fc, wc = table_envelope(buf, nb, qc)
    fy = fmax - ku * (dmax - y)
    return r * wc + 0.5 * (r * fc + fy) * (y - xc)


@jit
def coupler_energy(p, tab, n, buf, nb, s, x):
    """(absorbed [J], stored [J]) of a coupler with state s (already committed) at compression x.

    absorbed = work of the virgin curve up to d_max minus the elastic energy recoverable from
    there (tube F_ct p, buffer hysteresis, post-buckling crush); after shear-off everything done
    so far counts as absorbed (the released elastic energy is lost at fracture).
    stored = integral of the current path from its zero-force point to x.
    """
    dmax = s[CS_DMAX]
    _, wv = _coupler_virgin(p, tab, n, buf, nb, dmax)
    if s[CS_SHEARED] > 0.5:
        return wv, 0.0
    fmax = s[CS_FMAX]
    tube = s[CS_TUBE]
    b = s[CS_BUCKLED]
    absorbed = wv - _coupler_below_integral(p, buf, nb, dmax, fmax, tube, b, dmax)
    return absorbed, _coupler_below_integral(p, buf, nb, dmax, fmax, tube, b, min(x, dmax))


@jit
def series_coupler_force(pa, ta, na, ba, nba, sa, pb, tb, nb, bb, nbb, sb, total):
    """Two couplers in series (the heading couplers of the colliding trains).

    ta, na / tb, nb: their tabulated tubes, ba, nba / bb, nbb: their tabulated buffers
    (:func:`coupler_force`; n = 0: none). total:
    compression of the pair [m]. Finds the split x_a + x_b = total with
    F_a(x_a) = F_b(x_b) on the current paths (an internal massless node), commits both states and
    returns (F [N], x_a [m]). g(x_a) = F_a(x_a) - F_b(total - x_a) is non-decreasing (shear is
    capped at the shearing force during the solve), so two bisections (60 halvings each) find
    the ends of its root interval, sharing each evaluation until they part at a g(mid) = 0; the
    midpoint is taken, which splits a shared plateau (both tubes crushing) evenly and
    deterministically. Once either coupler has sheared off, the pair carries no load. Both couplers must be of overload mode 'shear' (checked in Python).
    """
    if sa[CS_SHEARED] > 0.5 or sb[CS_SHEARED] > 0.5:
        return 0.0, 0.5 * total
    span = abs(total) + 10.0
    # the solve reads parameters and states as tuples (values, not arrays): the same law on the
    # same numbers, without an atomic reference count in and out of each of its 120-240 evaluations
    qa = _values(pa, COUPLER_NPARAM)
    qb = _values(pb, COUPLER_NPARAM)
    ua = _values(sa, COUPLER_NSTATE)
    ub = _values(sb, COUPLER_NSTATE)
    # lower end (1): smallest x with g(x) >= 0; upper end (2): largest x with g(x) <= 0. The two
    # take the same branch wherever g(mid) != 0, so while their intervals are one, one evaluation
    # serves both; from the first mid with g(mid) == 0 (a shared plateau) on they go apart, turn
    # about. One evaluation site in the loop (the law is inlined: one copy of it, not two)
    lo = 0.5 * total - span
    hi = 0.5 * total + span
    lo2 = lo
    hi2 = hi
    n1 = 0
    n2 = 0
    while n1 < 60 or n2 < 60:
        joined = n1 == n2 and lo == lo2 and hi == hi2
        first = n1 < 60 and (joined or n2 >= 60 or n1 <= n2)
        mid = 0.5 * (lo + hi) if first else 0.5 * (lo2 + hi2)
        g = (coupler_trial_force(qa, ta, na, ba, nba, ua, mid, 1.0)
             - coupler_trial_force(qb, tb, nb, bb, nbb, ub, total - mid, 1.0))
        if first:
            if g >= 0.0:
                hi = mid
            else:
                lo = mid
            n1 += 1
        if joined or not first:
            if g > 0.0:
                hi2 = mid
            else:
                lo2 = mid
            n2 += 1
    xa = 0.5 * (hi + lo2)
    xb = total - xa
    coupler_commit(pa, ta, na, ba, nba, sa, xa)
    coupler_commit(pb, tb, nb, bb, nbb, sb, xb)
    if sa[CS_SHEARED] > 0.5 or sb[CS_SHEARED] > 0.5:
        return 0.0, xa
    return coupler_trial_force(pa, ta, na, ba, nba, sa, xa, 0.0), xa


@jit
def coupler_axis(pa, pb, rest_length, axis):
    """Axial compression [m] of a coupler between attachment points pa, pb (3,) [m].

    axis (3,) receives the unit vector from pa to pb; the coupler force F (compression positive)
    acts on body B as +F axis and on body A as -F axis, so it rotates with the car ends.
    compression = rest_length - |pb - pa|.
    """
    dx = pb[0] - pa[0]
    dy = pb[1] - pa[1]
    dz = pb[2] - pa[2]
    d = math.sqrt(dx * dx + dy * dy + dz * dz)
    if d <= 0.0:
        axis[0] = 1.0
        axis[1] = 0.0
        axis[2] = 0.0
    else:
        axis[0] = dx / d
        axis[1] = dy / d
        axis[2] = dz / d
    return rest_length - d


@jit
def buckled_axis(axis, angle, out):
    """Direction of a buckled coupler's force: ``axis`` (3,) turned about the vertical by
    ``angle`` [rad] (signed: positive towards +y). out (3,) unit vector. The caller chooses the
    sign (the joint's misalignment, or the seeded imperfection) and bounds the angle by the
    swing limit (:func:`buckling_turn`)."""
    c = math.cos(angle)
    sn = math.sin(angle)
    out[0] = c * axis[0] - sn * axis[1]
    out[1] = sn * axis[0] + c * axis[1]
    out[2] = axis[2]


@jit
def buckling_side(p, phi_a, phi_b):
    """Side (+1 towards +y, -1 towards -y) a coupler buckles to: forced by CP_BSIDE, else the
    sign of the bar's horizontal kink against the two carbodies (phi_a + phi_b [rad]), and the
    seeded imperfection side CP_BIMP where the joint is aligned to within 1e-9 rad."""
    if p[CP_BSIDE] != 0.0:
        return p[CP_BSIDE]
    m = phi_a + phi_b
    if abs(m) <= 1e-9:
        return p[CP_BIMP]
    return 1.0 if m > 0.0 else -1.0


@jit
def buckling_turn(p, side, phi_a, phi_b):
    """Signed turn [rad] of a buckled coupler's force off its bar axis: the deflection angle,
    reduced so that the force stays within the horizontal swing limit against both carbodies
    (zero once the bar itself has swung to its stop)."""
    room = p[CP_TH] - max(side * phi_a, side * phi_b)
    return side * min(p[CP_ANG], max(room, 0.0))


@jit
def swing_torque(kc, ks, limit, angle):
    """Pivot torque [N m] and its elastic energy [J] at a relative swing angle [rad]: centring
    k_c angle, plus the stop k_s (|angle| - limit) sgn(angle) beyond the limit."""
    t = kc * angle
    e = 0.5 * kc * angle * angle
    over = abs(angle) - limit
    if over > 0.0:
        t += ks * over * (1.0 if angle > 0.0 else -1.0)
        e += 0.5 * ks * over * over
    return t, e


@jit
def _pivot_friction(limit, rate, other):
    """Regularised Coulomb friction torque [N m] about one axis of a spherical pivot turning at
    ``rate`` [rad/s] about that axis and ``other`` about the other one (same sign: the pivot torque
    resists the turning). The joint's friction torque is one vector along the relative rotation,
    of magnitude at most ``limit`` = mu |F| r, not a limit per axis."""
    w = PIVOT_FRICTION_RATE
    return limit * rate / math.sqrt(rate * rate + other * other + w * w)


@jit
def carrier_load(p, sink):
    """The carrier under a coupler shank that has turned down by ``sink`` [rad] relative to its
    carbody: (vertical force N [N], torque about the pivot N d [N m], elastic energy [J]).

    Push-only: the shank at distance d = CP_CARD from the pivot meets the carrier once d sink
    exceeds the clearance; then N = k (d sink - clearance), at most the strength CP_CARF (past it
    the support yields at constant force: a force cap without memory, so the law stays
    conservative and its energy is the integral of N)."""
    d = p[CP_CARD]
    u = d * sink - p[CP_CARG]
    if u <= 0.0:
        return 0.0, 0.0, 0.0
    k = p[CP_CARK]
    fs = p[CP_CARF]
    if k * u <= fs:
        n = k * u
        return n, n * d, 0.5 * k * u * u
    return fs, fs * d, 0.5 * fs * fs / k + fs * (u - fs / k)


#: out[...] of coupler_bar (float64, length BAR_NOUT)
BO_FX, BO_FY, BO_FZ = 0, 1, 2  # transverse force on pivot B, global [N] (pivot A gets the opposite)
BO_TA, BO_TB = 3, 4  # vertical pivot torques T_a, T_b [N m]: carbody c gets the pitch moment -h_c T_c
BO_SA, BO_SB = 5, 6  # horizontal pivot torques S_a, S_b [N m]: carbody c gets the yaw moment +S_c
BO_E = 7  # elastic energy of the centring springs and swing stops [J]
BO_THA, BO_THB, BO_PHA, BO_PHB = 8, 9, 10, 11  # relative angles theta_a, theta_b, phi_a, phi_b [rad]
BAR_NOUT = 12


@jit
def coupler_bar(p, d, dd, slopes, rates, ang0, axial, out):
    """Pivot loads of a coupler bar from pivot A to pivot B (docs/model.md 6, coupler geometry).

    d (3,): pB - pA, dd (3,): its rate (global) [m, m/s]; slopes (4,): the carbodies' axes in
    global terms [z-slope of a, z-slope of b, y-slope of a, y-slope of b] (-h beta and gamma)
    and rates (4,) their rates; ang0 (4,): [theta_a, theta_b, phi_a, phi_b] at t = 0; axial: the
    bar's axial force [N] (for the friction torque); out (BAR_NOUT,), see BO_*.

    The bar's angles against carbody c are theta_c = atan2(dz, dx) - slope_z,c - theta_c0 and
    phi_c = atan2(dy, dx) - slope_y,c - phi_c0. Each pivot carries the torque of
    :func:`swing_torque` (centring, stop) plus a regularised Coulomb friction torque mu |F| r,
    and, where the coupler has one (CP_CARD > 0), the torque of the carrier under its shank
    (:func:`carrier_load`) with the friction of the shank sliding sideways on it.
    The potential depends on the pivot positions through the bar's angles, so its gradient
    gives the transverse forces -/+ (T_a + T_b) grad(theta) at B / A, and on the carbody
    attitudes directly (the pitch and yaw moments of BO_TA ... BO_SB): conservative up to the
    friction.
    """
    dx = d[0]
    dy = d[1]
    dz = d[2]
    rv = dx * dx + dz * dz
    rh = dx * dx + dy * dy
    thb = math.atan2(dz, dx)
    phb = math.atan2(dy, dx)
    thd = (dx * dd[2] - dz * dd[0]) / rv
    phd = (dx * dd[1] - dy * dd[0]) / rh
    tha = thb - slopes[0] - ang0[0]
    thbb = thb - slopes[1] - ang0[1]
    pha = phb - slopes[2] - ang0[2]
    phbb = phb - slopes[3] - ang0[3]
    ta, ea = swing_torque(p[CP_KCV], p[CP_KS], p[CP_TV], tha)
    tb, eb = swing_torque(p[CP_KCV], p[CP_KS], p[CP_TV], thbb)
    sa, fa = swing_torque(p[CP_KCH], p[CP_KS], p[CP_TH], pha)
    sb, fb = swing_torque(p[CP_KCH], p[CP_KS], p[CP_TH], phbb)
    if p[CP_MU] > 0.0:
        tf = p[CP_MU] * abs(axial) * p[CP_RP]
        ta += _pivot_friction(tf, thd - rates[0], phd - rates[2])
        tb += _pivot_friction(tf, thd - rates[1], phd - rates[3])
        sa += _pivot_friction(tf, phd - rates[2], thd - rates[0])
        sb += _pivot_friction(tf, phd - rates[3], thd - rates[1])
    if p[CP_CARD] > 0.0:
        # the carriers: shank a points from pivot A towards B, so it sinks onto its carrier as
        # theta_a falls; shank b points back from B, so it sinks as theta_b rises
        na, ca, ga = carrier_load(p, -tha)
        nb, cb, gb = carrier_load(p, thbb)
        ta -= ca
        tb += cb
        ea += ga
        eb += gb
        if p[CP_CARMU] > 0.0:
            sa += _pivot_friction(p[CP_CARMU] * na * p[CP_CARD], phd - rates[2], 0.0)
            sb += _pivot_friction(p[CP_CARMU] * nb * p[CP_CARD], phd - rates[3], 0.0)
    tv = ta + tb
    th = sa + sb
    out[BO_FX] = tv * dz / rv + th * dy / rh
    out[BO_FY] = -th * dx / rh
    out[BO_FZ] = -tv * dx / rv
    out[BO_TA] = ta
    out[BO_TB] = tb
    out[BO_SA] = sa
    out[BO_SB] = sb
    out[BO_E] = ea + eb + fa + fb
    out[BO_THA] = tha
    out[BO_THB] = thbb
    out[BO_PHA] = pha
    out[BO_PHB] = phbb


# ---------------------------------------------------------------------------------------------
# Anti-climber (Eq. 22) with vertical interlock
# ---------------------------------------------------------------------------------------------
AP_DG = 0  # d_g initial gap [m]
AP_KA = 1  # k_a contact stiffness [N/m]
AP_FS = 2  # F_s steady force [N]
AP_DS = 3  # d_s crushing stroke [m]
AP_KI = 4  # interlock stiffness (vertical) [N/m]
AP_FREL = 5  # interlock release force [N]
AP_H = 6  # plate height [m]: no load across a larger vertical offset of the faces
ANTI_CLIMBER_NPARAM = 7

AS_DMAX = 0  # largest approach reached [m]
AS_FMAX = 1  # Eq. 22 force at AS_DMAX [N]
AS_ENGAGED = 2  # 1 while the teeth are engaged (interlock active)
AS_Z0 = 3  # relative vertical offset at engagement [m]
AS_RELEASED = 4  # 1 once the teeth have let go (for good)
AS_PHI = 5  # overlap fraction of the plates at the last call [-]
AS_ABS = 6  # energy absorbed by the crush so far [J] (plastic work at the overlap of each step)
ANTI_CLIMBER_NSTATE = 7


@jit
def _anti_climber_eq22(p, x):
    """Eq. 22 (anti-climber), restored: (F [N], work [J]) on the virgin path."""
    dg = p[AP_DG]
    ka = p[AP_KA]
    fs = p[AP_FS]
    du = fs / ka  # continuity: F_s = k_a d_u
    ds = p[AP_DS]
    if x < dg:
        return 0.0, 0.0
    if x < dg + du:
        d = x - dg
        return ka * d, 0.5 * ka * d * d
    w = 0.5 * fs * du
    if x < dg + du + ds:
        return fs, w + fs * (x - dg - du)
    d = x - dg - du - ds
    return fs + ka * d, w + fs * ds + fs * d + 0.5 * ka * d * d


@jit
def anti_climber_overlap(p, dz):
    """Overlap fraction of the two toothed plates [-]: (H - |dz|) / H for plates of height H whose
    centres are dz apart vertically, 0 once they no longer overlap."""
    return max(0.0, 1.0 - abs(dz) / p[AP_H])


@jit(inline=True)
def _anti_climber_loading(p, tab, n, x):
    """The anti-climber pair's virgin path (F [N], work [J]): Eq. 22 (n = 0), or beyond the gap d_g
    the table (docs/model.md 6a: x_0 = 0, F_0 = 0), its stroke used up at d_g + its last x."""
    if n == 0:
        return _anti_climber_eq22(p, x)
    dg = p[AP_DG]
    if x <= dg:
        return 0.0, 0.0
    return table_envelope(tab, n, x - dg)


@jit(inline=True)
def _anti_climber_plastic(p, tab, n, x):
    """Plastic work [J] of the virgin path up to x: its work less the elastic energy
    recoverable from there (unloading with k_a)."""
    f, w = _anti_climber_loading(p, tab, n, x)
    return w - 0.5 * f * f / p[AP_KA]


@jit
def anti_climber_force(p, tab, n, s, x, phi):
    """Anti-climber force [N] at face approach x [m] with plate overlap fraction phi (Eq. 22,
    the engaged share of the plates); plastic; updates s in place.

    tab, n: the pair's tabulated crush curve (docs/model.md 6a; n = 0: none, Eq. 22, and tab is
    not read): the virgin path beyond the gap d_g, unloading and reloading as below.

    The force is phi times Eq. 22's: only the rows of teeth that overlap carry load, so a pair
    offset vertically by a third of its plate height crushes at two thirds of its steady force.
    Beyond the largest approach reached: Eq. 22. Below it: elastic unloading and reloading with
    the contact stiffness k_a from (d_max, F_max), never below zero: the force falls to zero
    within F_max / k_a. This is Eq. 22's "drops to zero" read as an elastic unloading, not a
    jump: a force that vanished at the first velocity reversal would also vanish under the
    chatter of the contact, throw away the elastic energy of the crushed absorber at once and
    reload it from zero at the next approach; the elastic reading keeps both the energy and the
    force continuous (docs/model-notes.md, "Anti-climber unloading").
    Energy: each step's increment of plastic work is booked at that step's overlap (AS_ABS).
    """
    s[AS_PHI] = phi
    if x > s[AS_DMAX]:
        f, _ = _anti_climber_loading(p, tab, n, x)
        s[AS_ABS] += phi * (_anti_climber_plastic(p, tab, n, x) - _anti_climber_plastic(p, tab, n, s[AS_DMAX]))
        s[AS_DMAX] = x
        s[AS_FMAX] = f
        return phi * f
    return phi * max(0.0, s[AS_FMAX] - p[AP_KA] * (s[AS_DMAX] - x))


@jit
def anti_climber_energy(p, s, x):
    """(absorbed [J], stored [J]) of the anti-climber crush at approach x (state committed): the
    plastic work booked so far, and the elastic energy of the unloading spring at the last
    overlap (exact while the overlap does not change)."""
    fm = s[AS_FMAX]
    ka = p[AP_KA]
    f = max(0.0, fm - ka * (s[AS_DMAX] - x))
    return s[AS_ABS], s[AS_PHI] * 0.5 * f * f / ka


@jit
def anti_climber_interlock(p, s, normal_force, dz):
    """Vertical force [N] of engaged anti-climber teeth on end B (end A gets the opposite).

    normal_force: the anti-climber force this step [N]; dz: vertical offset of end B relative
    to end A [m]. The teeth engage when the normal force becomes positive (z0 = dz then) and
    resist relative vertical sliding with -k_i (dz - z0); they let go for good once that force
    exceeds the release force of the overlapping teeth (AS_PHI times the full plates'), and
    disengage when the faces unload (normal force 0).
    """
    if s[AS_RELEASED] > 0.5 or normal_force <= 0.0:
        s[AS_ENGAGED] = 0.0
        return 0.0
    if s[AS_ENGAGED] < 0.5:
        s[AS_ENGAGED] = 1.0
        s[AS_Z0] = dz
    fz = -p[AP_KI] * (dz - s[AS_Z0])
    if abs(fz) > s[AS_PHI] * p[AP_FREL]:
        s[AS_RELEASED] = 1.0
        s[AS_ENGAGED] = 0.0
        return 0.0
    return fz


@jit
def anti_climber_interlock_energy(p, s, dz):
    """Elastic energy [J] stored in engaged teeth at vertical offset dz (0 when not engaged)."""
    if s[AS_ENGAGED] < 0.5:
        return 0.0
    d = dz - s[AS_Z0]
    return 0.5 * p[AP_KI] * d * d


# ---------------------------------------------------------------------------------------------
# Stops (Eq. 23)
# ---------------------------------------------------------------------------------------------
@jit(inline=True)
def anti_climber_bottom(p, tab, n):
    """Face approach [m] at which the anti-climber's stroke is used up (Eq. 22: d_g + d_u + d_s; a
    table: d_g + its last x): beyond it the anti-climber is a solid block on the crush zone, in
    series with it."""
    if n == 0:
        return p[AP_DG] + p[AP_FS] / p[AP_KA] + p[AP_DS]
    return p[AP_DG] + tab[(n - 1) * TAB_NCOL + TAB_X]


@jit
def anti_climber_in_window(p, dz):
    """True while the toothed plates overlap vertically (|offset| below the plate height)."""
    return abs(dz) < p[AP_H]


@jit
def anti_climber_series(p, tab, n, s, face_approach, end_approach, crush_max, dz):
    """The anti-climber pair in series with the cab crush zone behind it; updates s.

    tab, n: its tabulated crush curve (:func:`anti_climber_force`; n = 0: Eq. 22).
    face_approach: approach of the two faces [m]; end_approach: of the end planes beyond first
    touch [m]; crush_max: the crush zone's largest deformation so far [m]; dz: vertical offset of
    the faces [m]. Out of the plate window the faces carry nothing and whatever the pair stored is
    released. Inside it they carry their overlap's share (:func:`anti_climber_overlap`), and the
    pair's own compression is the face approach less the crush zone's
    (plastic) deformation, at most its bottom (:func:`anti_climber_bottom`): beyond that it is a
    solid block pushing the crush zone. Returns (force [N], stack [m]: face approach beyond the
    bottom, -1e300 out of the window, compression used [m]).
    """
    if not anti_climber_in_window(p, dz):
        s[AS_PHI] = 0.0
        return 0.0, -1e300, s[AS_DMAX] - s[AS_FMAX] / p[AP_KA]
    xb = anti_climber_bottom(p, tab, n)
    stack = face_approach - xb
    xcz = max(crush_max, end_approach, stack, 0.0)
    xac = min(face_approach - xcz, xb)
    return anti_climber_force(p, tab, n, s, xac, anti_climber_overlap(p, dz)), stack, xac


@jit
def stop_force(stiffness, compression_clearance, extension_clearance, x):
    """Eq. 23 (stop) with one clearance per side (the paper writes one, delta; a vertical stop has a
    bump stop in compression and a lifting stop in extension): 0 for -delta_e < x < delta_c, else k_b (x - delta_c)
    in compression (x > 0) or k_b (x + delta_e) in extension. x [m], k_b [N/m]."""
    if x > compression_clearance:
        return stiffness * (x - compression_clearance)
    if x < -extension_clearance:
        return stiffness * (x + extension_clearance)
    return 0.0


@jit
def stop_energy(stiffness, compression_clearance, extension_clearance, x):
    """Elastic energy [J] of :func:`stop_force` at deflection x."""
    if x > compression_clearance:
        d = x - compression_clearance
    elif x < -extension_clearance:
        d = x + extension_clearance
    else:
        return 0.0
    return 0.5 * stiffness * d * d


# ---------------------------------------------------------------------------------------------
# Crush-coefficient fits (Eq. 16-20, signs restored; docs/model.md 5, docs/references.md 8.5)
# ---------------------------------------------------------------------------------------------
FIT_REFERENCE_SPEED = 40.0  # [m/s] impact speed of the fits' reference body
FIT_MIN_VELOCITY_RATIO = 0.25  # fits made at 10 ... 40 m/s: the velocity ratio is clamped
FIT_MAX_VELOCITY_RATIO = 1.0


@jit
def lambda_volume(v):
    """Eq. 16 (lambda0 of the volume ratio v)."""
    return (((((-4.668 * v + 13.523) * v - 16.5) * v + 8.829) * v - 1.016) * v + 0.828) * v + 0.002


@jit
def eta_volume(v):
    """Eq. 16 (eta0 of the volume ratio v). Leading sign +0.439 (docs/references.md 8.5: eta0(1) =
    0.901 for a solid body; -0.439 would give 0.023). Table 1 agrees within 0.1 % either way."""
    return (((0.439 * v + 0.629) * v - 1.948) * v + 1.294) * v + 0.487


@jit
def velocity_ratio(velocity):
    """v / 40 m/s clamped to the fitted 10 ... 40 m/s (the cubic turns negative near 0)."""
    r = velocity / FIT_REFERENCE_SPEED
    return min(max(r, FIT_MIN_VELOCITY_RATIO), FIT_MAX_VELOCITY_RATIO)


@jit
def xi_lambda_velocity(r):
    """Eq. 17 (velocity factor of lambda)."""
    return ((0.896 * r - 2.721) * r + 2.841) * r - 0.015


@jit
def xi_eta_velocity(r):
    """Eq. 17 (velocity factor of eta), piecewise."""
    if r < 0.375:
        return -3.36 * r + 2.49
    if r < 0.625:
        return -r + 1.605
    return 1.0


@jit
def xi_lambda_section(sr):
    """Eq. 19 (section-variation factor of lambda), sr = SV / SV_ref."""
    return (((((0.068 * sr - 0.389) * sr + 0.793) * sr - 0.801) * sr + 0.638) * sr - 0.007) * sr + 0.679


@jit
def xi_eta_section(sr):
    """Eq. 19 (section-variation factor of eta)."""
    return 1.314 if sr == 0.0 else 1.0


# ---------------------------------------------------------------------------------------------
# Car-end contact (Eq. 10)
# ---------------------------------------------------------------------------------------------
EP_E = 0  # Young's modulus E [Pa]
EP_NU = 1  # Poisson ratio [-]
EP_GAMMA = 2  # case coefficient gamma [-]
EP_PMAX = 3  # P_max for the full reference overlap [N]
EP_AREF = 4  # reference overlap area (sections aligned) [m^2]
EP_LTR = 5  # x_t2 - x_t1 [m]
EP_MU = 6  # friction coefficient [-]
EP_VREG = 7  # friction regularisation speed [m/s]
EP_LAMBDA_STATIC = 8  # lambda0(V) * xi_lambda_SV (velocity factor applied at first contact)
EP_ETA_STATIC = 9  # eta0(V) * xi_eta_SV
EP_ZONE = 10  # crush-zone length of the pair (the two ends' zones added) [m]
EP_KSURV = 11  # stiffness of the pair's survival structures in series beyond the zone [N/m]
EP_ETA_MAX = 12  # largest steady coefficient eta allowed (1: no steady force above the peak)
EP_DAMP = 13  # contact damping 2 zeta sqrt(m_red) [sqrt(kg)]: c = EP_DAMP sqrt(K_el) [N s/m]
CAR_END_NPARAM = 14

ES_STARTED = 0  # 1 after first contact
ES_LAMBDA = 1  # lambda evaluated at first contact with the approach speed then
ES_ETA = 2  # eta evaluated at first contact
ES_XMAX = 3  # largest crush reached [m]
ES_K = 4  # elastic stiffness K_el used at the last call [N/m]
ES_PPEAK = 5  # effective peak force used at the last call [N]
ES_VIMPACT = 6  # approach speed at first contact [m/s]
CAR_END_NSTATE = 7

#: out[...] of car_end_contact (float64, length CAR_END_NOUT)
EO_P = 0  # normal force [N], compression positive
EO_FY = 1  # friction force on end B, lateral [N] (end A gets the opposite)
EO_FZ = 2  # friction force on end B, vertical [N]
EO_CY = 3  # contact point (overlap centroid), lateral, in end A's section frame [m]
EO_CZ = 4  # contact point, vertical [m]
EO_AREA = 5  # overlap area [m^2]
EO_TAU = 6  # shape coefficient of the overlap about its centroid [m]
CAR_END_NOUT = 7


@jit
def _car_end_envelope(k, ppk, eta, ltr, zone, ks, x):
    """Eq. 10 (car-end contact) loading path: (P [N], work [J]) for crush x >= 0.

    Elastic K x up to x_t1 = P_pk / K; transition (cubic Hermite with zero end slopes) from P_pk
    to eta P_pk over ltr; steady eta P_pk. Past the crush zone (x > zone) the survival structures
    behind it take the load: the force rises from the crush zone's with the slope ks.
    """
    if x <= 0.0:
        return 0.0, 0.0
    xt1 = ppk / k
    ws = 0.0
    fs = 0.0
    if x > zone:
        d = x - zone
        fs = ks * d
        ws = 0.5 * ks * d * d
    if x <= xt1:
        return k * x + fs, 0.5 * k * x * x + ws
    w = 0.5 * ppk * xt1
    dp = (1.0 - eta) * ppk
    if x <= xt1 + ltr:
        sv = (x - xt1) / ltr
        return (ppk - dp * sv * sv * (3.0 - 2.0 * sv) + fs,
                w + ltr * (ppk * sv - dp * (sv**3 - 0.5 * sv**4)) + ws)
    w += ltr * (ppk - 0.5 * dp)
    return eta * ppk + fs, w + eta * ppk * (x - xt1 - ltr) + ws


@jit(inline=True)
def _table_steepest(tab, n):
    """Steepest slope of a table's segments [N/m]."""
    k = 0.0
    for i in range(n - 1):
        k = max(k, tab[i * TAB_NCOL + TAB_K])
    return k


@jit
def car_end_contact(p, tab, n, poly_a, na, poly_b, nb, dy, dz, x, xdot, vy, vz, s, scratch, out):
    """Car-end contact force (Eq. 10) on the overlap of two crush sections; updates s, fills out.

    tab, n: the pair's tabulated crush curve (docs/model.md 6a; n = 0: none, Eq. 10, and tab is
    not read). With one, the
    envelope is the curve times the overlap's share of the reference overlap (A / A_ref, as
    P_max), and the elastic branch's stiffness is K_el, at least the steepest slope of that
    scaled curve (so unloading never lies above loading); lambda and eta's velocity factors
    then only reach K_el.

    p: (CAR_END_NPARAM,) from ``model.car_ends.car_end_params``; poly_a (>= na, 2), poly_b
    (>= nb, 2): sections of ends A and B, CCW (y lateral, z up) [m] in each end's own frame;
    (dy, dz): offset of B's frame relative to A's [m]; x: crush, approach beyond first touch [m];
    xdot: its rate [m/s]; (vy, vz): sliding velocity of B relative to A in the contact plane
    [m/s]; s: (CAR_END_NSTATE,) zeros when new; scratch: (3, na + nb, 2) work buffers; out:
    (CAR_END_NOUT,) see EO_*.

    A and tau are those of the overlap (convex-polygon intersection, tau about its centroid), so
    offsets weaken the contact and place the force at the overlap centroid (moments follow).
    lambda and eta get their velocity factor once, at first contact (x > 0), from xdot then:
    the fits are per impact, not per instant. P_max scales with the overlap area over the
    aligned overlap. eta is at most EP_ETA_MAX (the fits extrapolated outside their range can
    give a steady force above the peak; the cap keeps the crush zone's plateau at or below P_max
    unless the config allows more). Past the crush zone (EP_ZONE) the survival structures
    stiffen the envelope (:func:`_car_end_envelope`). Plastic: below x_max, unloading and
    reloading with K_el from the envelope, keeping the permanent crush, with a contact damper
    c xdot (c = EP_DAMP sqrt(K_el) = 2 zeta sqrt(K_el m_red)) on that elastic branch only, the
    force kept between 0 and the envelope's at x_max (no tension, no step at reloading onto the
    envelope): the elastic contact no longer rings. Friction: Coulomb mu P against the sliding,
    regularised as v / sqrt(|v|^2 + v_reg^2).
    """
    translate_into(poly_b, nb, dy, dz, scratch[2])
    m = clip_convex(poly_a, na, scratch[2], nb, scratch[0], scratch[1])
    area = 0.0
    cy = 0.0
    cz = 0.0
    tau = 0.0
    if m >= 3:
        area, cy, cz = polygon_centroid(scratch[0], m)
        if area > 0.0:
            tau = shape_coefficient_poly(scratch[0], m, cy, cz)
    for i in range(CAR_END_NOUT):
        out[i] = 0.0
    out[EO_AREA] = area
    out[EO_TAU] = tau
    if area <= 0.0:
        return
    out[EO_CY] = cy
    out[EO_CZ] = cz
    if x <= 0.0 and s[ES_STARTED] < 0.5:
        return
    if s[ES_STARTED] < 0.5:
        r = velocity_ratio(xdot)
        s[ES_STARTED] = 1.0
        s[ES_VIMPACT] = xdot
        s[ES_LAMBDA] = p[EP_LAMBDA_STATIC] * xi_lambda_velocity(r)  # Eq. 20
        s[ES_ETA] = min(p[EP_ETA_STATIC] * xi_eta_velocity(r), p[EP_ETA_MAX])  # Eq. 20, capped
    nu = p[EP_NU]
    k = s[ES_LAMBDA] * p[EP_GAMMA] * math.pi * p[EP_E] / (2.0 * (1.0 - nu * nu)) * area / tau  # Eq. 10
    ppk = p[EP_PMAX] * area / p[EP_AREF]
    if n > 0:
        k = max(k, area / p[EP_AREF] * _table_steepest(tab, n))
    s[ES_K] = k
    s[ES_PPEAK] = ppk
    if x > s[ES_XMAX]:
        s[ES_XMAX] = x
        pn, _ = _car_end_loading(p, tab, n, k, ppk, s[ES_ETA], x)
    else:
        pm, _ = _car_end_loading(p, tab, n, k, ppk, s[ES_ETA], s[ES_XMAX])
        pn = min(max(0.0, pm - k * (s[ES_XMAX] - x) + p[EP_DAMP] * math.sqrt(k) * xdot), pm)
    out[EO_P] = pn
    vt2 = vy * vy + vz * vz
    if pn > 0.0 and vt2 > 0.0:
        g = p[EP_MU] * pn / math.sqrt(vt2 + p[EP_VREG] * p[EP_VREG])
        out[EO_FY] = -g * vy
        out[EO_FZ] = -g * vz


@jit(inline=True)
def _car_end_loading(p, tab, n, k, ppk, eta, x):
    """The car-end envelope (P, work): Eq. 10's (n = 0) or the tabulated curve scaled by the
    overlap's share ppk / P_max = A / A_ref."""
    if n == 0:
        return _car_end_envelope(k, ppk, eta, p[EP_LTR], p[EP_ZONE], p[EP_KSURV], x)
    if x <= 0.0:
        return 0.0, 0.0
    f, w = table_envelope(tab, n, x)
    g = ppk / p[EP_PMAX]
    return g * f, g * w


@jit
def car_end_energy(p, tab, n, s, x):
    """(absorbed [J], stored [J]) of the car-end crush at crush x, with the stiffness and peak of
    the last call (exact while the overlap does not change): stored is the elastic branch's
    spring energy. tab, n: as for :func:`car_end_contact`. Friction work and the contact
    damper's are not included (the time loop books the work done on the ends, so the damper's
    lands in what they absorbed)."""
    if s[ES_STARTED] < 0.5 or s[ES_K] <= 0.0:
        return 0.0, 0.0
    k = s[ES_K]
    pm, w = _car_end_loading(p, tab, n, k, s[ES_PPEAK], s[ES_ETA], s[ES_XMAX])
    pn = max(0.0, pm - k * (s[ES_XMAX] - x))
    return w - 0.5 * pm * pm / k, 0.5 * pn * pn / k
