"""Wheel-rail contact forces: table lookup, Hertz (Eq. 7-8), Polach (Eq. 9), creepages.

Compiled kernels (numba, no fastmath) over float64 arrays. Track frame: x forward, y to the
LEFT, z UP; wheelset roll about x, yaw about z (right-handed). Side 0 is the left wheel/rail
(y > 0), side 1 the right one. The contact tables come from
:func:`crash_env.model.contact.build_contact_tables`; their last axis holds the quantities
listed by :mod:`crash_env.core.layout` (``Q_*``, the one definition; ``crash_env.model.contact.Q``
names the same columns).

Per-wheelset entry points: :func:`wheelset_contact_forces` (one table, arrays) and
:func:`wheelset_contact` (the simulation's: stacked tables, numbers).
"""

from __future__ import annotations

import math

import numpy as np

from ._jit import jit

# the table columns (Q_*), axes (G_*), parameters (P_*) and outputs (O_*): core.layout
from .layout import (G_DROLL, G_DY, G_DYAW, G_R0, G_ROLL0, G_Y0, G_YAW0, N_OUT, N_P, N_Q, O_CONTACT_Y_L,  # noqa: F401
                     O_CONTACT_Y_R, O_CREEP_POWER, O_FLANGE_L, O_FLANGE_R, O_FX, O_FY, O_FZ, O_HERTZ_ENERGY,
                     O_LIFT_L, O_LIFT_R, O_MX, O_MZ, O_NORMAL_L, O_NORMAL_R, O_OUT_OF_TABLE, O_RAIL_FY_L,
                     O_RAIL_FY_R, O_RAIL_FZ_L, O_RAIL_FZ_R, P_AXLE_HEIGHT, P_FRICTION, P_FRICTION_DECAY,
                     P_FRICTION_RATIO, P_K_ADHESION, P_K_SLIP, P_LONGITUDINAL, P_ROLLING_RADIUS,
                     P_SHEAR_MODULUS, P_V_MIN, Q_A_COEF, Q_ANGLE, Q_B_COEF, Q_C11, Q_C22, Q_C23, Q_DX, Q_DY,
                     Q_DZ, Q_GAP, Q_HERTZ_G, Q_RADIUS, Q_S)


@jit(inline=True)
def hertz_normal_force(penetration, hertz_g):
    """Eq. 8 (Hertz): F_N = (dZ_c / G)^(3/2) [N] for the normal compression dZ_c [m] > 0,
    0 otherwise (separation); G [m/N^(2/3)]."""
    return _hertz(penetration, hertz_g)[0]


@jit(inline=True)
def _hertz(penetration, hertz_g):
    """(F_N, F_N^(1/3)) of :func:`hertz_normal_force`: with r = dZ_c / G, F_N = r sqrt(r) and
    F_N^(1/3) = sqrt(r) (one square root instead of two powers; equal to rounding)."""
    if penetration <= 0.0:
        return 0.0, 0.0
    r = penetration / hertz_g
    root = math.sqrt(r)
    return r * root, root  # Eq. 8 (Hertz)


@jit(inline=True)
def friction_coefficient(mu0, ratio, decay, slip_speed):
    """Polach (2005): mu(w) = mu0 ((1 - A) exp(-B w) + A) for the slip speed w [m/s];
    A = mu_inf / mu0 [-], B [s/m]."""
    return mu0 * ((1.0 - ratio) * math.exp(-decay * abs(slip_speed)) + ratio)


@jit(inline=True)
def _atan_over(x):
    """arctan(x) / x, finite at x = 0."""
    if abs(x) < 1e-6:
        return 1.0 - x * x / 3.0
    return math.atan(x) / x


@jit(inline=True)
def polach_creep_force(load, mu, k_adhesion, k_slip, a, b, shear_modulus, c11, c22, c23, sx, sy, spin):
    """Eq. 9 (Polach 1999/2005, docs/references.md 3.2): creep forces (F_x, F_y) [N] on the wheel.

    load Q [N] (normal force), mu [-] (already reduced by slip speed), k_A, k_S [-], contact
    semi-axes a (longitudinal), b (lateral) [m], shear modulus G [Pa], Kalker c11, c22, c23 [-],
    creepages sx, sy [-] and spin [1/m] (slip velocity / rolling speed). The forces oppose the
    creepage; at small creepage they equal (k_A + k_S)/2 times linear Kalker theory
    (F_x = -G a b c11 sx, F_y = -G a b c22 sy - G (ab)^(3/2) c23 spin). No division by zero at
    zero creepage (the ratio F / s_C is evaluated in closed form).
    """
    if load <= 0.0 or mu <= 0.0:
        return 0.0, 0.0
    syc = sy + spin * a  # Polach: use s_y + spin a only where it is larger in magnitude
    if not abs(syc) > abs(sy):
        syc = sy
    s_c = math.sqrt(sx * sx + syc * syc)
    if s_c == 0.0:
        return 0.0, 0.0
    s = math.sqrt(sx * sx + sy * sy)
    if s > 0.0:
        cjj = math.sqrt((c11 * sx / s) ** 2 + (c22 * sy / s) ** 2)
    else:
        cjj = math.sqrt((c11 * sx / s_c) ** 2 + (c22 * syc / s_c) ** 2)
    eps_per_s = shear_modulus * math.pi * a * b * cjj / (4.0 * load * mu)
    eps = eps_per_s * s_c  # gradient of tangential stress
    # Eq. 9: F = 2 Q mu / pi (k_A eps / (1 + (k_A eps)^2) + arctan(k_S eps)), here F / s_C
    f_over_s = (2.0 * load * mu / math.pi) * eps_per_s * (
        k_adhesion / (1.0 + (k_adhesion * eps) ** 2) + k_slip * _atan_over(k_slip * eps)
    )
    fx = -f_over_s * sx
    fy = -f_over_s * sy
    if spin != 0.0:
        # spin part (Polach 1999): F_yS = -(9/16) a Q mu K_M K_S, here F_yS / |s_yC|
        k_s = 1.0 + 6.3 * (1.0 - math.exp(-a / b))
        em_per_s = 8.0 / 3.0 * shear_modulus * b * math.sqrt(a * b) * c23 / (load * mu * k_s)
        em = em_per_s * abs(syc)
        if em < 1e-4:
            km_per_em = -2.0 / 3.0 + 0.0 * em  # K_M / eps_M as eps_M -> 0 (error O(eps_M^2))
        else:
            d = (em * em - 1.0) / (em * em + 1.0)
            km_per_em = (d**3 / 3.0 - d * d / 2.0 + 1.0 / 6.0) - math.sqrt((1.0 - d * d) ** 3) / (3.0 * em)
        fys_per_s = -(9.0 / 16.0) * a * load * mu * k_s * km_per_em * em_per_s
        fy -= fys_per_s * abs(syc) * spin / s_c
    return fx, fy


@jit(inline=True)
def _axis_index(value, start, step, n):
    """Cell index i and weight t of value on a regular axis of n points (clamped); flag 1 when
    clamped."""
    if n == 1:
        return 0, 0.0, 0
    u = (value - start) / step
    flag = 0
    if u < 0.0:
        u, flag = 0.0, 1
    elif u > n - 1:
        u, flag = float(n - 1), 1
    i = min(int(u), n - 2)
    return i, u - i, flag


@jit
def _cell(geometry, grid, yaw, roll, lateral):
    """Table cell and weights of a pose: (iw, jw, ir, jr, iy, jy, tw, tr, ty, clamped flag)."""
    n_yaw, n_roll, n_y = geometry.shape[2], geometry.shape[3], geometry.shape[4]
    iy, ty, f1 = _axis_index(lateral + grid[G_R0] * math.sin(roll), grid[G_Y0], grid[G_DY], n_y)
    ir, tr, f2 = _axis_index(roll, grid[G_ROLL0], grid[G_DROLL], n_roll)
    iw, tw, f3 = _axis_index(yaw, grid[G_YAW0], grid[G_DYAW], n_yaw)
    flag = 1 if (f1 + f2 + f3) > 0 else 0
    return iw, min(iw + 1, n_yaw - 1), ir, min(ir + 1, n_roll - 1), iy, min(iy + 1, n_y - 1), tw, tr, ty, flag


@jit
def lookup_contact(geometry, grid, side, yaw, roll, lateral, vals):
    """Trilinear interpolation of the contact table of wheel ``side`` at (yaw, roll, lateral
    shift) [rad, rad, m] of the wheelset, all relative to the rail; writes vals (2, N_Q)
    (candidate 0 tread, 1 flange). The table's lateral axis is y + r0 sin(roll) (grid[G_R0] = r0).
    Returns 1 if the pose was clamped to the table edge, else 0."""
    iw, jw, ir, jr, iy, jy, tw, tr, ty, flag = _cell(geometry, grid, yaw, roll, lateral)
    for c in range(2):
        g = geometry[side, c]
        for q in range(geometry.shape[5]):
            vals[c, q] = _interp(g, iw, jw, ir, jr, iy, jy, tw, tr, ty, q)
    return flag


@jit
def _interp(g, iw, jw, ir, jr, iy, jy, tw, tr, ty, q):
    """Trilinear interpolation of quantity q of one candidate's table g (same formula as
    :func:`lookup_contact`)."""
    v00 = g[iw, ir, iy, q] * (1.0 - ty) + g[iw, ir, jy, q] * ty
    v01 = g[iw, jr, iy, q] * (1.0 - ty) + g[iw, jr, jy, q] * ty
    v10 = g[jw, ir, iy, q] * (1.0 - ty) + g[jw, ir, jy, q] * ty
    v11 = g[jw, jr, iy, q] * (1.0 - ty) + g[jw, jr, jy, q] * ty
    v0 = v00 * (1.0 - tr) + v01 * tr
    v1 = v10 * (1.0 - tr) + v11 * tr
    return v0 * (1.0 - tw) + v1 * tw


@jit(inline=True)
def _interp7(geometry, t, side, c, iw, jw, ir, jr, iy, jy, uw, tw, ur, tr, uy, ty, q):
    """:func:`_interp` of quantity q of candidate c of wheel ``side`` in table t, read from the
    whole stack of tables (no sub-array view, so no reference counting in the kernel), with the weights' complements
    uw, ur, uy = 1 - tw, 1 - tr, 1 - ty given: the same operations in the same order (bit for bit)."""
    v00 = geometry[t, side, c, iw, ir, iy, q] * uy + geometry[t, side, c, iw, ir, jy, q] * ty
    v01 = geometry[t, side, c, iw, jr, iy, q] * uy + geometry[t, side, c, iw, jr, jy, q] * ty
    v10 = geometry[t, side, c, jw, ir, iy, q] * uy + geometry[t, side, c, jw, ir, jy, q] * ty
    v11 = geometry[t, side, c, jw, jr, iy, q] * uy + geometry[t, side, c, jw, jr, jy, q] * ty
    v0 = v00 * ur + v01 * tr
    v1 = v10 * ur + v11 * tr
    return v0 * uw + v1 * tw


def wheelset_contact_forces(geometry, grid, params, pose, rate, rail, speed, out):
    """Contact forces of one wheelset on its two rails at one time step.

    geometry (2, 2, n_yaw, n_roll, n_y, N_Q), grid (7,), params (N_P,): a ContactTables.
    pose (4,): wheelset centre relative to its nominal position in the track frame:
        lateral shift y [m], vertical displacement z [m] (0: centred wheelset just touching
        undeformed rails), roll [rad], yaw [rad].
    rate (4,): their time derivatives [m/s, m/s, rad/s, rad/s].
    rail (2, 4): per side (0 left, 1 right) the rail displacement under the wheel:
        lateral [m], vertical [m], lateral rate [m/s], vertical rate [m/s]. The table is read at
        the pose relative to that rail (rail roll is not modelled).
    speed: forward speed of the wheelset [m/s]; the wheelset rolls freely at the spin
        speed / r_centred (no spin DOF, docs/model.md section 4), creepages are slip velocities over
        max(|speed|, v_min) and the creep forces fade to 0 (C1 smoothstep) below v_min.
    out (N_OUT,): written, see the O_* indices: forces/moments on the wheelset, forces ON the
        rails (track frame; a loaded rail sees a negative z force), contact lateral positions
        (track frame y, normal-force weighted), normal forces, wheel lift (vertical clearance,
        0 in contact), creep power (>= 0 for spin-free creep), flange normal forces, Hertz
        energy, out-of-table count.

    A Python function, called from Python: it hands :func:`wheelset_contact` the argument types
    the simulation's loop does (a stack of one table, an int table index, floats, a bool), so
    that both run the one compiled specialisation.
    """
    wheelset_contact(geometry[np.newaxis], grid[np.newaxis], params[np.newaxis], 0,
                     *(float(q) for q in (pose[0], pose[1], pose[2], pose[3], rate[0], rate[1], rate[2], rate[3],
                                          rail[0, 0], rail[0, 1], rail[0, 2], rail[0, 3],
                                          rail[1, 0], rail[1, 1], rail[1, 2], rail[1, 3], speed)),
                     out, True)


@jit
def wheelset_contact(geometry, grid, params, t, y, z, roll, yaw, dy, dz, droll, dyaw,
                     rail_y0, rail_z0, rail_dy0, rail_dz0, rail_y1, rail_z1, rail_dy1, rail_dz1, speed, out, energy):
    """:func:`wheelset_contact_forces` for the simulation's loop: table t of the stacked tables
    (geometry (nt, 2, 2, n_yaw, n_roll, n_y, N_Q), grid (nt, N_G), params (nt, N_P)), the pose,
    its rates and the rail under each wheel as numbers (y, z, roll, yaw; their rates; per side
    0/1 the rail's lateral and vertical displacement and their rates), no allocation and no array
    views: every view or array argument costs the call atomic reference counting. ``energy``
    False leaves out[O_HERTZ_ENERGY] at 0 (the simulation needs it on history rows only).

    The table is interpolated as :func:`lookup_contact` does, bit for bit, but lazily: the gap of
    both candidates, candidate 0's lateral offset, and the other quantities the forces need (not
    Q_RADIUS, Q_S) only for a candidate in contact. The roll and yaw cell is shared by both wheels.
    Sums go through locals (same terms, same order) and out is written once at the end.
    """
    mu0 = params[t, P_FRICTION]
    mu_ratio = params[t, P_FRICTION_RATIO]
    mu_decay = params[t, P_FRICTION_DECAY]
    k_adhesion = params[t, P_K_ADHESION]
    k_slip = params[t, P_K_SLIP]
    longitudinal = params[t, P_LONGITUDINAL]
    v_min = params[t, P_V_MIN]
    shear = params[t, P_SHEAR_MODULUS]
    r0 = params[t, P_ROLLING_RADIUS]
    y0, dy_grid, roll0, droll_grid, yaw0, dyaw_grid, r0_grid = (grid[t, G_Y0], grid[t, G_DY], grid[t, G_ROLL0],
                                                                 grid[t, G_DROLL], grid[t, G_YAW0], grid[t, G_DYAW],
                                                                 grid[t, G_R0])
    spin_rate = speed / r0  # free rolling (no spin DOF)
    v_reg = max(abs(speed), v_min)
    u = min(abs(speed) / v_min, 1.0)
    fade = u * u * (3.0 - 2.0 * u)  # creep forces fade smoothly to 0 at standstill
    # wheelset angular velocity: spin about the axle (yaw, then roll) + roll and yaw rates
    cphi, sphi, cpsi, spsi = math.cos(roll), math.sin(roll), math.cos(yaw), math.sin(yaw)
    wx = droll - spin_rate * spsi * cphi
    wy = spin_rate * cpsi * cphi
    wz = dyaw + spin_rate * sphi
    ax, ay, az = -spsi * cphi, cpsi * cphi, sphi  # axle direction: d(omega)/d(spin_rate)
    roll_coupling = longitudinal / r0
    # the table cell (as _cell): the roll and yaw axes once for both wheels
    n_yaw, n_roll, n_y = geometry.shape[3], geometry.shape[4], geometry.shape[5]
    ir, tr, f2 = _axis_index(roll, roll0, droll_grid, n_roll)
    iw, tw, f3 = _axis_index(yaw, yaw0, dyaw_grid, n_yaw)
    jr, jw = min(ir + 1, n_roll - 1), min(iw + 1, n_yaw - 1)
    ur, uw = 1.0 - tr, 1.0 - tw
    sum_fx = sum_fy = sum_fz = sum_mx = sum_mz = 0.0
    creep_power = 0.0
    hertz_energy = 0.0
    out_of_table = 0.0
    for side in range(2):
        if side == 0:
            rail_y, rail_z, rail_dy, rail_dz = rail_y0, rail_z0, rail_dy0, rail_dz0
        else:
            rail_y, rail_z, rail_dy, rail_dz = rail_y1, rail_z1, rail_dy1, rail_dz1
        z_rel = z - rail_z
        # the lateral axis (as _cell: y + r0 sin(roll))
        iy, ty, f1 = _axis_index((y - rail_y) + r0_grid * sphi, y0, dy_grid, n_y)
        jy = min(iy + 1, n_y - 1)
        uy = 1.0 - ty
        out_of_table += 1 if (f1 + f2 + f3) > 0 else 0
        dy0 = _interp7(geometry, t, side, 0, iw, jw, ir, jr, iy, jy, uw, tw, ur, tr, uy, ty, Q_DY)
        min_gap = 1e30
        weighted_y = 0.0
        side_normal = 0.0
        side_flange = 0.0
        rail_fz = 0.0
        rail_fy = 0.0
        for c in range(2):
            gap = _interp7(geometry, t, side, c, iw, jw, ir, jr, iy, jy, uw, tw, ur, tr, uy, ty, Q_GAP) + z_rel
            min_gap = min(min_gap, gap)
            if gap >= 0.0:
                continue
            delta = _interp7(geometry, t, side, c, iw, jw, ir, jr, iy, jy, uw, tw, ur, tr, uy, ty, Q_ANGLE)
            sd, cd = math.sin(delta), math.cos(delta)
            penetration = -gap * cd  # Eq. 7: dZ_c = dZ_min cos(delta +- phi), delta in track frame
            g_hertz = _interp7(geometry, t, side, c, iw, jw, ir, jr, iy, jy, uw, tw, ur, tr, uy, ty, Q_HERTZ_G)
            normal, n13 = _hertz(penetration, g_hertz)  # F_N and F_N^(1/3)
            if energy:
                hertz_energy += 0.4 * penetration**2.5 / g_hertz**1.5
            rx = _interp7(geometry, t, side, c, iw, jw, ir, jr, iy, jy, uw, tw, ur, tr, uy, ty, Q_DX)
            ry = dy0 if c == 0 else _interp7(geometry, t, side, c, iw, jw, ir, jr, iy, jy, uw, tw, ur, tr, uy, ty, Q_DY)
            rz = _interp7(geometry, t, side, c, iw, jw, ir, jr, iy, jy, uw, tw, ur, tr, uy, ty, Q_DZ)
            # slip velocity of the wheel material at the contact, relative to the rail
            vx = speed + wy * rz - wz * ry
            vy = dy + wz * rx - wx * rz - rail_dy
            vz = dz + wx * ry - wy * rx - rail_dz
            w_long = vx
            w_lat = vy * cd + vz * sd  # along the contact-plane lateral t = (0, cos, sin)
            spin = -wy * sd + wz * cd  # angular velocity about the normal n = (0, -sin, cos)
            a = _interp7(geometry, t, side, c, iw, jw, ir, jr, iy, jy, uw, tw, ur, tr, uy, ty, Q_A_COEF) * n13
            b = _interp7(geometry, t, side, c, iw, jw, ir, jr, iy, jy, uw, tw, ur, tr, uy, ty, Q_B_COEF) * n13
            mu = friction_coefficient(mu0, mu_ratio, mu_decay, math.sqrt(w_long * w_long + w_lat * w_lat))
            f_long, f_lat = polach_creep_force(
                normal, mu, k_adhesion, k_slip, a, b, shear,
                _interp7(geometry, t, side, c, iw, jw, ir, jr, iy, jy, uw, tw, ur, tr, uy, ty, Q_C11),
                _interp7(geometry, t, side, c, iw, jw, ir, jr, iy, jy, uw, tw, ur, tr, uy, ty, Q_C22),
                _interp7(geometry, t, side, c, iw, jw, ir, jr, iy, jy, uw, tw, ur, tr, uy, ty, Q_C23),
                w_long / v_reg, w_lat / v_reg, spin / v_reg,
            )
            f_long *= fade * longitudinal
            f_lat *= fade
            fx = f_long
            fy = -normal * sd + f_lat * cd
            fz = normal * cd + f_lat * sd
            # The spin is slaved to the wheelset's speed (Omega = speed / r0, no spin DOF), so the
            # contact force's moment about the axle acts on the longitudinal DOF through that
            # constraint: Q_x = F_x + a . (r x F) / r0, a the axle direction. Without it the
            # prescribed rotation is an energy source: creep forces did up to 5 % of the initial
            # kinetic energy of net positive work in yawed runs (docs/VALIDATION.md, energy).
            tq = (ax * (ry * fz - rz * fy) + ay * (rz * fx - rx * fz) + az * (rx * fy - ry * fx))
            sum_fx += fx + tq * roll_coupling
            sum_fy += fy
            sum_fz += fz
            sum_mx += ry * fz - rz * fy
            sum_mz += rx * fy - ry * fx
            rail_fz -= fz
            rail_fy -= fy
            side_normal += normal
            if c == 1:
                side_flange += normal
            creep_power -= f_long * w_long + f_lat * w_lat
            weighted_y += normal * (y + ry)
        if side == 0:
            o_n, o_fl, o_lift, o_rz, o_ry, o_cy = O_NORMAL_L, O_FLANGE_L, O_LIFT_L, O_RAIL_FZ_L, O_RAIL_FY_L, O_CONTACT_Y_L
        else:
            o_n, o_fl, o_lift, o_rz, o_ry, o_cy = O_NORMAL_R, O_FLANGE_R, O_LIFT_R, O_RAIL_FZ_R, O_RAIL_FY_R, O_CONTACT_Y_R
        out[o_rz] = rail_fz
        out[o_ry] = rail_fy
        out[o_n] = side_normal
        out[o_fl] = side_flange
        out[o_lift] = max(min_gap, 0.0)
        if side_normal > 0.0:
            out[o_cy] = weighted_y / side_normal
        else:
            out[o_cy] = y + dy0
    out[O_FX] = sum_fx
    out[O_FY] = sum_fy
    out[O_FZ] = sum_fz
    out[O_MX] = sum_mx
    out[O_MZ] = sum_mz
    out[O_CREEP_POWER] = creep_power
    out[O_HERTZ_ENERGY] = hertz_energy
    out[O_OUT_OF_TABLE] = out_of_table
