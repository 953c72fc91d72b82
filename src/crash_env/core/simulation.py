"""The compiled time loop of one collision (docs/model.md sections 1-10).

One call of :func:`run` integrates the whole collision: both trainsets, every car on its own
track section, wheel-rail contact per wheelset, stops, couplers, anti-climbers and car ends at
the interfaces, with Zhai's explicit two-step method or its predictor-corrector variant, no
Python per step. The arrays come from :func:`crash_env.model.pack.pack` (field meanings there);
this module imports nothing of the package outside ``core``.

The force evaluation :func:`forces` calls one stage per part of the model: the vehicle
(:func:`vehicle_forces`: suspension and stops, Eq. 1 and 23), the track (:func:`rail_at_sleepers`,
:func:`track_forces`, :func:`pads_onto_rails`: Eq. 4-6), the wheel-rail contact
(:func:`contact_forces`: Eq. 7-9) and the interfaces (:func:`interface_forces`: couplers,
anti-climbers and car ends, Eq. 10-22).

Each step is Zhai's update of :mod:`crash_env.core.integrators` (the kernels its tests certify,
called per car). Per step the loop also keeps what the TCSS needs at full rate (30 ms maximum
average acceleration, :func:`crash_env.core.window.window_mean` on each carbody's velocity;
largest wheel lift) and the power of the
dissipative forces (integrated with the trapezoidal rule), and every ``out_every`` steps it
writes one history row: per car, per interface and the energy terms (channel layout: the CH_*
constants). A run ends at the end time, once the collision is over (nothing absorbed for the
quiet time), or with a failure status as soon as the state is non-finite, runs away, leaves the
track section or derails.
"""

from __future__ import annotations

import math

import numpy as np

from . import devices as dv
from . import integrators as ig
from ._jit import jit
from .constants import DIVERGED_ENERGY, RUNAWAY_DISPLACEMENT, RUNAWAY_ROTATION  # noqa: F401 (public here)
from . import wheel_rail as wr

# every index of every array (settings S_*, statuses ST_*, channels CH_* / CI_* / E_*, interface
# state I_*, diagnostics D_*, vehicle DOFs, Packed, Work) is core.layout's; re-exported here
from .layout import *  # noqa: F403
from .window import window_mean


@jit
def _shape_start(length, s):
    """(sin(theta), 2 cos(theta)) of theta = pi s / l that start :func:`_mode_shapes4`'s
    recurrence; (0, 0) off the section, which makes every shape exactly 0."""
    if s <= 0.0 or s >= length:
        return 0.0, 0.0
    th = math.pi * s / length
    return math.sin(th), 2.0 * math.cos(th)


@jit
def _mode_shapes4(amp, length, s0, s1, s2, s3, nk, out):
    """The rail mode shapes Y_k(s) = amp sin(k pi s / l), k = 1..nk, at four points s0..s3 into
    out[0..3, :nk] (0 off the section), by the Chebyshev recurrence sin((k+1) theta) =
    2 cos(theta) sin(k theta) - sin((k-1) theta); the four recurrences interleaved so that they
    run side by side."""
    a0, c0 = _shape_start(length, s0)
    a1, c1 = _shape_start(length, s1)
    a2, c2 = _shape_start(length, s2)
    a3, c3 = _shape_start(length, s3)
    p0 = p1 = p2 = p3 = 0.0
    for k in range(nk):
        out[0, k] = amp * a0
        out[1, k] = amp * a1
        out[2, k] = amp * a2
        out[3, k] = amp * a3
        n0 = c0 * a0 - p0
        n1 = c1 * a1 - p1
        n2 = c2 * a2 - p2
        n3 = c3 * a3 - p3
        p0, p1, p2, p3 = a0, a1, a2, a3
        a0, a1, a2, a3 = n0, n1, n2, n3


@jit(inline=True)
def _copy2(src, dst):
    """dst[:] = src for 2-D arrays of one shape, element by element: an array assignment would
    compile Numba's shape check with its formatted error message (about a tenth of the cold
    compile of :func:`run`)."""
    for i in range(src.shape[0]):
        for j in range(src.shape[1]):
            dst[i, j] = src[i, j]


@jit(inline=True)
def _point(heading, u_ref, if_r, if_p0, c, kind, e, k, x, v, pos, vel):
    """Global position and velocity of point (interface k, kind, end e) on car c's carbody
    (Packed's heading, u_ref, if_r, if_p0)."""
    h = heading[c]
    r0 = if_r[k, kind, e, 0]
    r1 = if_r[k, kind, e, 1]
    r2 = if_r[k, kind, e, 2]
    ur = u_ref[c]
    dxl = (x[c, CB_X] - ur[CB_X]) + (x[c, CB_PITCH] - ur[CB_PITCH]) * r2 - (x[c, CB_YAW] - ur[CB_YAW]) * r1
    dyl = (x[c, CB_Y] - ur[CB_Y]) + (x[c, CB_YAW] - ur[CB_YAW]) * r0 - (x[c, CB_ROLL] - ur[CB_ROLL]) * r2
    dzl = (x[c, CB_Z] - ur[CB_Z]) + (x[c, CB_ROLL] - ur[CB_ROLL]) * r1 - (x[c, CB_PITCH] - ur[CB_PITCH]) * r0
    pos[0] = if_p0[k, kind, e, 0] + h * dxl
    pos[1] = if_p0[k, kind, e, 1] + h * dyl
    pos[2] = if_p0[k, kind, e, 2] + dzl
    vel[0] = h * (v[c, CB_X] + v[c, CB_PITCH] * r2 - v[c, CB_YAW] * r1)
    vel[1] = h * (v[c, CB_Y] + v[c, CB_YAW] * r0 - v[c, CB_ROLL] * r2)
    vel[2] = v[c, CB_Z] + v[c, CB_ROLL] * r1 - v[c, CB_PITCH] * r0


@jit
def _apply(f, v, c, h, r0, r1, r2, fx, fy, fz):
    """Add a global force (fx, fy, fz) [N] acting at local point r of car c's carbody; returns
    its power on the body [W] (force times the point's velocity, same kinematics)."""
    lx = h * fx
    ly = h * fy
    f[c, CB_X] += lx
    f[c, CB_Y] += ly
    f[c, CB_Z] += fz
    f[c, CB_ROLL] += r1 * fz - r2 * ly
    f[c, CB_PITCH] += r2 * lx - r0 * fz
    f[c, CB_YAW] += r0 * ly - r1 * lx
    wx = v[c, CB_ROLL]
    wy = v[c, CB_PITCH]
    wz = v[c, CB_YAW]
    return (lx * (v[c, CB_X] + wy * r2 - wz * r1) + ly * (v[c, CB_Y] + wz * r0 - wx * r2)
            + fz * (v[c, CB_Z] + wx * r1 - wy * r0))


@jit(inline=True)
def vehicle_forces(c, K, C, veh_cols, veh_ncols, f_const, stop_G, stop_cols, stop_ncols, stop_e0, stop_par, stop_k,
                   x, v, f, diag, energy):
    """Vehicle stage of car c (docs/model.md 2 and 7): the linear suspension of Eq. 1,
    f = f_const - K u - C u' (K and C assembled from the spring-damper elements, the DOF order of
    Eq. 3), the constant loads (gravity, attitude preload), and the stops of Eq. 23 with the
    push-only springs on their rows (air springs and seated coil springs push but do not pull).

    K ... stop_k: Packed's arrays of those names (every car); x, v, f (nc, ns). Writes f[c, :N_DOF];
    adds the damper power to diag[D_PDAMP] and, with energy, the potentials to diag[D_EVEH] and
    diag[D_ESTOP].
    """
    e_veh = 0.0
    pd = 0.0
    # K and C are sparse: each row sums over its nonzero columns only, in ascending order,
    # which is the dense sum bit for bit (the skipped terms are zeros)
    for i in range(N_DOF):
        ku = 0.0
        cv = 0.0
        for jj in range(veh_ncols[c, i]):
            j = veh_cols[c, i, jj]
            ku += K[c, i, j] * x[c, j]
            cv += C[c, i, j] * v[c, j]
        f[c, i] = f_const[c, i] - ku - cv
        pd += v[c, i] * cv
        if energy:
            e_veh += 0.5 * x[c, i] * ku - f_const[c, i] * x[c, i]
    diag[D_PDAMP] += pd
    diag[D_EVEH] += e_veh
    for s in range(stop_G.shape[1]):
        el = -stop_e0[c, s]
        for jj in range(stop_ncols[c, s]):
            j = stop_cols[c, s, jj]
            el += stop_G[c, s, j] * x[c, j]
        # the row's settings as scalars, not a view: no reference counting in the loop, which
        # lets the compiler drop it for the arguments too
        gap_c = stop_par[c, s, 0]
        gap_e = stop_par[c, s, 1]
        k_push = stop_par[c, s, 2]
        slack = stop_par[c, s, 3]
        fs = dv.stop_force(stop_k, gap_c, gap_e, el)
        if fs != 0.0 and energy:
            diag[D_ESTOP] += dv.stop_energy(stop_k, gap_c, gap_e, el)
        if k_push > 0.0 and el < slack:
            # the spring on this row pushes only: beyond its static deflection (slack) its
            # linear force in K is cancelled, and so is its energy
            d = el - slack
            fs -= k_push * d
            if energy:
                diag[D_EVEH] -= 0.5 * k_push * d * d
        if fs != 0.0:
            for jj in range(stop_ncols[c, s]):
                j = stop_cols[c, s, jj]
                f[c, j] -= stop_G[c, s, j] * fs


@jit(inline=True)
def rail_at_sleepers(x, v, YsT, qall, wall):
    """Track stage, first part (docs/model.md 3, Eq. 4-5): the rail deflections and rates at the
    sleepers, w(x_i) = sum_k Y_k(x_i) q_k, of every car, direction and rail in one matrix
    product, wall = qall YsT (rows (2 c + d) 4 + r: displacement of rail r; + 2: its rate)."""
    nc = x.shape[0]
    nk = YsT.shape[0]
    ov, nt, _ = track_offsets(nk, YsT.shape[1])
    for c in range(nc):
        for d in range(2):
            o = ov + d * nt
            r0 = (c * 2 + d) * 4
            for r in range(2):
                for k in range(nk):
                    qall[r0 + r, k] = x[c, o + r * nk + k]
                    qall[r0 + 2 + r, k] = v[c, o + r * nk + k]
    np.dot(qall, YsT, wall)


@jit(inline=True)
def track_forces(c, omega2, par, x, v, f, wall, pfall, diag, energy):
    """Track stage of car c's section (docs/model.md 3, Eq. 4-6): per direction, the rail modes'
    own stiffness -omega_k^2 q_k (modal coordinates, mass-normalised, Eq. 4-5), the two pads
    between the rails and each sleeper and the ground support under it (Eq. 5: spring-dampers on
    the sleeper's vertical and lateral motion, the ground fixed); the section is the car's own
    (Eq. 6: M block-diagonal over the vehicles).

    Writes f[c] of the rail modes and sleepers and the pad forces pfall (rows (2 c + d) 2 + r),
    which :func:`pads_onto_rails` brings back onto the rail modes; adds the pad and ground damper
    power to diag[D_PDAMP] (one sleeper after the other) and, with energy, the potential to
    diag[D_ETRACK]. wall: :func:`rail_at_sleepers`.
    """
    nk = omega2.shape[1]
    nsl = wall.shape[1]
    ov, nt, _ = track_offsets(nk, nsl)
    for d in range(2):
        o = ov + d * nt
        kp = par[d, 0]
        cp = par[d, 1]
        kg = par[d, 2]
        cg = par[d, 3]
        et = 0.0
        for r in range(2):
            for k in range(nk):
                q = x[c, o + r * nk + k]
                f[c, o + r * nk + k] = -omega2[d, k] * q
                if energy:
                    et += 0.5 * omega2[d, k] * q * q
        r0 = (c * 2 + d) * 4
        p0 = (c * 2 + d) * 2
        for i in range(nsl):
            zs = x[c, o + 2 * nk + i]
            zsd = v[c, o + 2 * nk + i]
            fsl = -kg * zs - cg * zsd
            if energy:
                et += 0.5 * kg * zs * zs
            pd = cg * zsd * zsd
            for r in range(2):
                el = wall[r0 + r, i] - zs
                eld = wall[r0 + 2 + r, i] - zsd
                pf = kp * el + cp * eld
                if energy:
                    et += 0.5 * kp * el * el
                pd += cp * eld * eld
                pfall[p0 + r, i] = pf
                fsl += pf
            f[c, o + 2 * nk + i] = fsl
            diag[D_PDAMP] += pd
        diag[D_ETRACK] += et


@jit(inline=True)
def pads_onto_rails(f, pfall, Ys, fmall):
    """Track stage, last part (docs/model.md 3, Eq. 4-5): the pad forces enter rail mode k through
    Y_k at the sleepers, f_k -= sum_i Y_k(x_i) P_i, every car, direction and rail in one matrix
    product, fmall = pfall Ys."""
    nc = f.shape[0]
    nk = Ys.shape[1]
    ov, nt, _ = track_offsets(nk, Ys.shape[0])
    np.dot(pfall, Ys, fmall)
    for c in range(nc):
        for d in range(2):
            o = ov + d * nt
            p0 = (c * 2 + d) * 2
            for r in range(2):
                for k in range(nk):
                    f[c, o + r * nk + k] -= fmall[p0 + r, k]


@jit(inline=True)
def contact_forces(ws_s, ws_table, wr_geometry, wr_grid, wr_params, tr_amp, tr_len, nsl, rigid, x, v, f, diag,
                   lift, ys, wout, energy):
    """Wheel-rail contact stage, car by car and wheelset by wheelset (docs/model.md 4, Eq. 7-9):
    the rail under each wheel from the rail modes (Y_k at the wheelset, Eq. 4-5; none on a rigid
    track), the contact forces of :func:`crash_env.core.wheel_rail.wheelset_contact`
    (trace-line tables, Eq. 7 compression, Eq. 8 Hertz, Eq. 9 Polach) on the wheelset and, through
    Y_k, back onto the rail modes.

    Adds to f; raises lift[c] (0 on entry) to car c's largest wheel lift; sets diag[D_OFFTRACK]
    when a wheelset leaves its section; adds creep power, Hertz energy and out-of-table
    evaluations to diag. ys, wout: scratch (:class:`Work`). One call for
    all cars (see :func:`forces`): the entries of diag it adds to are its own, and it adds to f[c]
    after the vehicle and track stages have written it, as when it ran inside their loop.
    """
    nk = ys.shape[1]
    ov, nt, _ = track_offsets(nk, nsl)
    for c in range(x.shape[0]):
        if not rigid:
            # the rail mode shapes at the four wheelsets (_mode_shapes4), their recurrences
            # interleaved: four independent chains instead of one after the other
            _mode_shapes4(tr_amp, tr_len, ws_s[c, 0] + x[c, WS_X], ws_s[c, 1] + x[c, WS_X + 1],
                          ws_s[c, 2] + x[c, WS_X + 2], ws_s[c, 3] + x[c, WS_X + 3], nk, ys)
        for j in range(N_WHEELSETS):
            iz, ix, iy, ir, iw = WS_Z + j, WS_X + j, WS_Y + j, WS_ROLL + j, WS_YAW + j
            s = ws_s[c, j] + x[c, ix]
            if s <= 0.0 or s >= tr_len:
                diag[D_OFFTRACK] = 1.0
            # rail displacement and rate under the wheels, both sides in one pass (each sum in
            # mode order)
            ovz = ov  # vertical rail modes, left; right at + nk
            ovy = ov + nt  # lateral
            zr0 = 0.0
            zrd0 = 0.0
            yr0 = 0.0
            yrd0 = 0.0
            zr1 = 0.0
            zrd1 = 0.0
            yr1 = 0.0
            yrd1 = 0.0
            for k in range(0 if rigid else nk):
                y_k = ys[j, k]
                zr0 += y_k * x[c, ovz + k]
                zrd0 += y_k * v[c, ovz + k]
                yr0 += y_k * x[c, ovy + k]
                yrd0 += y_k * v[c, ovy + k]
                zr1 += y_k * x[c, ovz + nk + k]
                zrd1 += y_k * v[c, ovz + nk + k]
                yr1 += y_k * x[c, ovy + nk + k]
                yrd1 += y_k * v[c, ovy + nk + k]
            t = ws_table[c, j]
            wr.wheelset_contact(wr_geometry, wr_grid, wr_params, t, x[c, iy], x[c, iz], x[c, ir], x[c, iw],
                                v[c, iy], v[c, iz], v[c, ir], v[c, iw], yr0, zr0, yrd0, zrd0, yr1, zr1, yrd1, zrd1,
                                v[c, ix], wout, energy)
            f[c, ix] += wout[wr.O_FX]
            f[c, iy] += wout[wr.O_FY]
            f[c, iz] += wout[wr.O_FZ]
            f[c, ir] += wout[wr.O_MX]
            f[c, iw] += wout[wr.O_MZ]
            fzl = wout[wr.O_RAIL_FZ_L]
            fzr = wout[wr.O_RAIL_FZ_R]
            fyl = wout[wr.O_RAIL_FY_L]
            fyr = wout[wr.O_RAIL_FY_R]
            for k in range(0 if rigid else nk):
                y_k = ys[j, k]
                f[c, ov + k] += y_k * fzl
                f[c, ov + nk + k] += y_k * fzr
                f[c, ov + nt + k] += y_k * fyl
                f[c, ov + nt + nk + k] += y_k * fyr
            lj = max(wout[wr.O_LIFT_L], wout[wr.O_LIFT_R])
            if lj > lift[c]:
                lift[c] = lj
            diag[D_PCREEP] += wout[wr.O_CREEP_POWER]
            diag[D_EHERTZ] += wout[wr.O_HERTZ_ENERGY]
            diag[D_OOT] += wout[wr.O_OUT_OF_TABLE]


@jit(inline=True)
def interface_forces(p, x, v, ist, f, diag, ifout, work):
    """Interface stage (docs/model.md 5-7): at every interface k, between its cars a and b,

    - the coupler(s) of Eq. 21 (characteristic with memory; the heading pair in series, compression
      only) acting along the bar from pivot A to pivot B, with the bar's centring springs and swing
      stops, and a buckled coupler's force off its axis (docs/model.md 6);
    - at the heading interface the anti-climbers of Eq. 22 with their interlock, a solid block on the
      crush zone once their stroke is used up (docs/model.md 7);
    - the car ends' contact of Eq. 10-20 on the crush zone (docs/model.md 5), pushed by the end
      planes or through the solid anti-climbers.

    Adds to f of both cars; updates the device memory ist[k]; writes ifout[k] (CI_*); adds the
    powers into the devices (diag[D_PCPL], diag[D_PAC], diag[D_PEND]) and the end friction's
    (diag[D_PFRIC]). p: Packed, work: scratch (:class:`Work`); their arrays are read into locals
    once, before the loop over the interfaces. Inlined into :func:`forces`.

    One function, by measurement (configs/paper.yaml; the compiled loop's CPU time per step, the
    median over alternated runs of the best of 5, on the 2-core machine): inlined like this, a step
    takes 62 us at the paper's fidelity and 30 us at ``fast``; as a call taking its 31 arrays, 65
    and 31 us; split into three inlined helpers (coupler, anti-climbers, car ends) that read Packed
    and Work themselves, 4 % and 20 % longer than the call (72 against 69 us, 38 against 32 us,
    side by side).
    """
    heading, u_ref, if_cars, if_kind, if_r, if_p0 = p.heading, p.u_ref, p.if_cars, p.if_kind, p.if_r, p.if_p0
    if_rest, cpl_par, ac_par, ce_par, ce_poly, ce_nv = p.if_rest, p.cpl_par, p.ac_par, p.ce_par, p.ce_poly, p.ce_nv
    dev_tab, dev_tab_n, dev_buf, dev_buf_n = p.dev_tab, p.dev_tab_n, p.dev_buf, p.dev_buf_n
    pa, pb, va, vb, axis, axis2, ceo = work.pa, work.pb, work.va, work.vb, work.axis, work.axis2, work.ceo
    bout, dd3, dv3, slopes, srates, scratch = work.bout, work.dd3, work.dv3, work.slopes, work.srates, work.scratch
    for k in range(if_cars.shape[0]):
        a = if_cars[k, 0]
        b = if_cars[k, 1]
        ha = heading[a]
        hb = heading[b]
        for i in range(CH_IF):
            ifout[k, i] = 0.0
        st = ist[k]
        # coupler(s): a bar from pivot A to pivot B (set back behind the end planes)
        _point(heading, u_ref, if_r, if_p0, a, PT_COUPLER, 0, k, x, v, pa, va)
        _point(heading, u_ref, if_r, if_p0, b, PT_COUPLER, 1, k, x, v, pb, vb)
        comp = dv.coupler_axis(pa, pb, if_rest[k, R_COUPLER], axis)
        sc = st[I_CA:I_CA + dv.COUPLER_NSTATE]
        cp = cpl_par[k, 0]
        if if_kind[k] == IF_KIND_HEADING:
            # the two heading couplers meet face to face: compression only, never coupled in
            # draft; while they press on each other they are one locked bar pivot to pivot
            fc, xa = dv.series_coupler_force(cp, dev_tab[k, TB_CPL_A], dev_tab_n[k, TB_CPL_A], dev_buf[k, 0],
                                             dev_buf_n[k, 0], sc, cpl_par[k, 1], dev_tab[k, TB_CPL_B],
                                             dev_tab_n[k, TB_CPL_B], dev_buf[k, 1], dev_buf_n[k, 1],
                                             st[I_CB:I_CB + dv.COUPLER_NSTATE], comp)
            fc = max(fc, 0.0)
            st[I_XA] = xa
            bar = comp > 0.0 and sc[dv.CS_SHEARED] < 0.5 and st[I_CB + dv.CS_SHEARED] < 0.5
        else:
            fc = dv.coupler_force(cp, dev_tab[k, TB_CPL_A], dev_tab_n[k, TB_CPL_A], dev_buf[k, 0], dev_buf_n[k, 0],
                                  sc, comp)
            st[I_XA] = comp
            bar = sc[dv.CS_SHEARED] < 0.5
        st[I_CX] = comp
        ax0, ax1, ax2 = axis[0], axis[1], axis[2]
        if bar:
            for i in range(3):
                dd3[i] = pb[i] - pa[i]
                dv3[i] = vb[i] - va[i]
            slopes[0] = -ha * x[a, CB_PITCH]
            slopes[1] = -hb * x[b, CB_PITCH]
            slopes[2] = x[a, CB_YAW]
            slopes[3] = x[b, CB_YAW]
            srates[0] = -ha * v[a, CB_PITCH]
            srates[1] = -hb * v[b, CB_PITCH]
            srates[2] = v[a, CB_YAW]
            srates[3] = v[b, CB_YAW]
            dv.coupler_bar(cp, dd3, dv3, slopes, srates, if_rest[k, R_BAR_ANGLES:R_BAR_ANGLES + 4], fc, bout)
            st[I_SWE] = bout[dv.BO_E]
            if sc[dv.CS_BUCKLED] > 0.5 and comp >= sc[dv.CS_DMAX]:
                # a buckled coupler crushing on its instability characteristic pushes off its bar
                # axis, towards the joint's kink; unloading and reloading below its largest
                # compression are elastic, along the bar (a stiff spring off its own axis would
                # be a circulatory force that pumps energy)
                if st[I_BSIDE] == 0.0:  # the side is chosen once, when it buckles
                    st[I_BSIDE] = dv.buckling_side(cp, bout[dv.BO_PHA], bout[dv.BO_PHB])
                turn = dv.buckling_turn(cp, st[I_BSIDE], bout[dv.BO_PHA], bout[dv.BO_PHB])
                dv.buckled_axis(axis, turn, axis2)
                ax0, ax1, ax2 = axis2[0], axis2[1], axis2[2]
            fx = fc * ax0 + bout[dv.BO_FX]
            fy = fc * ax1 + bout[dv.BO_FY]
            fz = fc * ax2 + bout[dv.BO_FZ]
            ta = -ha * bout[dv.BO_TA]
            tb = -hb * bout[dv.BO_TB]
            f[a, CB_PITCH] += ta
            f[b, CB_PITCH] += tb
            f[a, CB_YAW] += bout[dv.BO_SA]
            f[b, CB_YAW] += bout[dv.BO_SB]
            diag[D_PCPL] -= (ta * v[a, CB_PITCH] + tb * v[b, CB_PITCH]
                             + bout[dv.BO_SA] * v[a, CB_YAW] + bout[dv.BO_SB] * v[b, CB_YAW])
        else:
            st[I_SWE] = 0.0  # a bar that came apart (shear-off, separation) releases its swing springs
            fx = fc * ax0
            fy = fc * ax1
            fz = fc * ax2
        if fx != 0.0 or fy != 0.0 or fz != 0.0:
            diag[D_PCPL] -= _apply(f, v, b, hb, if_r[k, PT_COUPLER, 1, 0], if_r[k, PT_COUPLER, 1, 1], if_r[k, PT_COUPLER, 1, 2],
                                   fx, fy, fz)
            diag[D_PCPL] -= _apply(f, v, a, ha, if_r[k, PT_COUPLER, 0, 0], if_r[k, PT_COUPLER, 0, 1], if_r[k, PT_COUPLER, 0, 2],
                                   -fx, -fy, -fz)
        ifout[k, CI_CF] = fc
        ifout[k, CI_CX] = comp
        # car ends: approach of the end planes beyond first touch
        _point(heading, u_ref, if_r, if_p0, a, PT_END, 0, k, x, v, pa, va)
        _point(heading, u_ref, if_r, if_p0, b, PT_END, 1, k, x, v, pb, vb)
        approach = -(pb[0] - pa[0])
        dyo = pb[1] - pa[1]
        dzo = pb[2] - pa[2]
        evx = -(vb[0] - va[0])
        vy = vb[1] - va[1]
        vz = vb[2] - va[2]
        sce = st[I_CE:I_CE + dv.CAR_END_NSTATE]
        # anti-climbers (heading interface: the two as one series device) with their interlock;
        # they carry load only while their plates overlap vertically, and once their stroke is
        # used up they are a solid block on the cab crush zone, in series with it: the crush
        # zone is then pushed through them, and their own compression is the face approach
        # less the crush zone's (plastic) deformation
        fa = 0.0
        fi = 0.0
        stack = -1e300  # no anti-climber stack pushing the crush zone
        if if_kind[k] == IF_KIND_HEADING:
            acp = ac_par[k]
            _point(heading, u_ref, if_r, if_p0, a, PT_ANTI_CLIMBER, 0, k, x, v, pa, va)
            _point(heading, u_ref, if_r, if_p0, b, PT_ANTI_CLIMBER, 1, k, x, v, pb, vb)
            appr = if_rest[k, R_AC_FACES] - (pb[0] - pa[0])
            sac = st[I_AC:I_AC + dv.ANTI_CLIMBER_NSTATE]
            dz = pb[2] - pa[2]
            fa, stack, st[I_ACX] = dv.anti_climber_series(acp, dev_tab[k, TB_AC], dev_tab_n[k, TB_AC], sac, appr,
                                                          approach, sce[dv.ES_XMAX], dz)
            was = sac[dv.AS_ENGAGED]
            fi = dv.anti_climber_interlock(acp, sac, fa, dz)
            if was > 0.5 and sac[dv.AS_ENGAGED] < 0.5:
                st[I_ILABS] += st[I_ILE]  # teeth let go: their elastic energy is lost
            st[I_ILE] = dv.anti_climber_interlock_energy(acp, sac, dz)
            ifout[k, CI_AX] = appr
            ifout[k, CI_IF] = fi
            if appr >= acp[dv.AP_DG]:  # faces at contact distance: what is left of their overlap
                st[I_ACDZ] = max(st[I_ACDZ], abs(dz))
        # the crush zone is pushed by the end planes or through the solid anti-climbers,
        # whichever goes further
        crush = max(approach, stack)
        st[I_EX] = crush
        ifout[k, CI_EX] = crush
        ifout[k, CI_DZ] = dzo
        pn = 0.0
        pd = 0.0
        if crush > -0.01 or sce[dv.ES_STARTED] > 0.5:
            dv.car_end_contact(ce_par[k], dev_tab[k, TB_END], dev_tab_n[k, TB_END], ce_poly[k, 0], ce_nv[k, 0],
                               ce_poly[k, 1], ce_nv[k, 1], dyo, dzo, crush, evx, vy, vz, sce, scratch, ceo)
            pn = ceo[dv.EO_P]
            # the crush zone carries max(P, F_ac): the anti-climbers' share at their height, the
            # rest through the end faces (none while the solid anti-climbers push it alone)
            if stack >= approach:
                fa = max(fa, pn)
            else:
                pd = max(pn - fa, 0.0)
            if pd > 0.0:
                g = pd / pn
                fy = ceo[dv.EO_FY] * g
                fz = ceo[dv.EO_FZ] * g
                zc = if_rest[k, R_END_HEIGHT]
                cy = ceo[dv.EO_CY]
                cz = ceo[dv.EO_CZ]
                pw = _apply(f, v, b, hb, if_r[k, PT_END, 1, 0], if_r[k, PT_END, 1, 1] + hb * (cy - dyo),
                            if_r[k, PT_END, 1, 2] + (cz - dzo - zc), pd, fy, fz)
                pw += _apply(f, v, a, ha, if_r[k, PT_END, 0, 0], if_r[k, PT_END, 0, 1] + ha * cy,
                             if_r[k, PT_END, 0, 2] + (cz - zc), -pd, -fy, -fz)
                pfr = -(fy * vy + fz * vz)  # friction: dissipated at the sliding speed
                diag[D_PFRIC] += pfr
                diag[D_PEND] += -pw - pfr
        ifout[k, CI_EF] = max(pn, fa) if if_kind[k] == IF_KIND_HEADING else pn
        # override indicators: the ends' vertical motion relative to each other while they press
        # on each other, from the offset at the first load
        if if_kind[k] == IF_KIND_HEADING:
            loaded = fc > 0.0 or fa > 0.0 or pn > 0.0
        else:
            loaded = pn > 0.0
        if loaded:
            if st[I_LOADED] < 0.5:
                st[I_LOADED] = 1.0
                st[I_DZ0] = dzo
            st[I_OVM] = max(st[I_OVM], abs(dzo - st[I_DZ0]))
        if if_kind[k] == IF_KIND_HEADING:
            if fa != 0.0 or fi != 0.0:
                diag[D_PAC] -= _apply(f, v, b, hb, if_r[k, PT_ANTI_CLIMBER, 1, 0], if_r[k, PT_ANTI_CLIMBER, 1, 1], if_r[k, PT_ANTI_CLIMBER, 1, 2],
                                      fa, 0.0, fi)
                diag[D_PAC] -= _apply(f, v, a, ha, if_r[k, PT_ANTI_CLIMBER, 0, 0], if_r[k, PT_ANTI_CLIMBER, 0, 1], if_r[k, PT_ANTI_CLIMBER, 0, 2],
                                      -fa, 0.0, -fi)
            ifout[k, CI_AF] = fa


@jit
def forces(p, x, v, ist, f, diag, ifout, lift, work):
    """Generalised forces f (nc, ns) at state (x, v); updates the device memory in ist.

    diag (D_N,): powers [W] and potentials [J] of this evaluation; ifout (ni, CH_IF): interface
    channels; lift (nc,): largest wheel lift per car now [m]; work: scratch (:class:`Work`). The
    potentials in diag (D_EVEH, D_ETRACK, D_EHERTZ, D_ESTOP) are computed only while
    work.energy[0] is 1 (new_work's default; :func:`run` turns them on for the evaluations that
    end in a history row): every other output is the same either way, bit for bit.

    A driver of the stages, in this order: the rail at the sleepers (:func:`rail_at_sleepers`);
    per car the vehicle (:func:`vehicle_forces`) and its track section (:func:`track_forces`),
    which both add to diag[D_PDAMP], car after car; the wheel-rail contact of every car
    (:func:`contact_forces`); the pad forces onto the rail modes (:func:`pads_onto_rails`); the
    interfaces (:func:`interface_forces`). Every sum into f and diag runs in the order it had when
    all of this was one function, so the results are the same bit for bit. p.sim[S_SKIP] leaves
    stages out (SKIP_*: profiling), a rigid track (S_RIGID_TRACK) the track.

    The stages take the arrays they use, not Packed and Work: a compiled call takes a reference on
    every array it is passed (an atomic increment and decrement per array and call) unless the
    compiler finds it unneeded, which it does only in a callee that makes no array views of its
    own. The vehicle and track stages make none and run per car; the contact stage makes views
    (the contact tables of each wheelset), so it takes all cars in one call, and so do the others.

    The stages are inlined here (``jit(inline=True)``): compiled once, as part of this kernel, not
    as kernels of their own, linked in and optimised again (the cold compile). The interface stage
    takes Packed and Work: Python passes more than 30 arguments as a tuple, which Numba does not
    inline.
    """
    nc = x.shape[0]
    nsl = p.tr_Ys.shape[0]
    for i in range(D_N):
        diag[i] = 0.0
    skip = int(p.sim[S_SKIP])
    do_vehicle = (skip & SKIP_VEHICLE) == 0
    rigid = p.sim[S_RIGID_TRACK] > 0.5
    do_track = (skip & SKIP_TRACK) == 0 and not rigid
    do_contact = (skip & SKIP_CONTACT) == 0
    do_interfaces = (skip & SKIP_INTERFACES) == 0
    energy = work.energy[0] > 0.5
    if do_track:
        rail_at_sleepers(x, v, p.tr_YsT, work.qall, work.wall)
    # per car the vehicle, then its track: both add to diag[D_PDAMP], in this order
    for c in range(nc):
        lift[c] = 0.0
        if do_vehicle:
            vehicle_forces(c, p.K, p.C, p.veh_cols, p.veh_ncols, p.f_const, p.stop_G, p.stop_cols, p.stop_ncols,
                           p.stop_e0, p.stop_par, p.stop_k, x, v, f, diag, energy)
        if do_track:
            track_forces(c, p.tr_omega2, p.tr_par, x, v, f, work.wall, work.pfall, diag, energy)
    if do_contact:
        contact_forces(p.ws_s, p.ws_table, p.wr_geometry, p.wr_grid, p.wr_params, p.tr_amp, p.tr_len, nsl, rigid,
                       x, v, f, diag, lift, work.ys, work.wout, energy)
    if do_track:
        pads_onto_rails(f, work.pfall, p.tr_Ys, work.fmall)
    if do_interfaces:
        interface_forces(p, x, v, ist, f, diag, ifout, work)
    if p.sim[S_ROAD_F] > 0.0:
        road_friction(p.sim, v, f, diag)


@jit(inline=True)
def road_friction(sim, v, f, diag):
    """An obstacle's Coulomb friction on the road (docs/model.md 8b): F = -mu m g v / sqrt(v^2 +
    v_reg^2) on its carbody's x, its power booked as friction dissipation (diag[D_PFRIC])."""
    c = int(sim[S_ROAD_CAR])
    vx = v[c, CB_X]
    fr = -sim[S_ROAD_F] * vx / math.sqrt(vx * vx + sim[S_ROAD_VREG] * sim[S_ROAD_VREG])
    f[c, CB_X] += fr
    diag[D_PFRIC] -= fr * vx


@jit(inline=True)
def _device_energy(p, ist):
    """Elastic energy [J] stored in the couplers (characteristic and swing springs), the
    anti-climbers (crush and interlock) and the car ends, from their states, and what the
    anti-climbers absorbed by their own law (crush and released interlock) [J]. What a device
    absorbed is the work done on it minus what it stores; at the heading interface the crush
    zone also takes work through the solid anti-climbers, so the anti-climbers' absorbed energy
    is their law's and the rest of the interface's work is the car ends'."""
    s_c = 0.0
    s_a = 0.0
    s_e = 0.0
    a_a = 0.0
    for k in range(p.if_cars.shape[0]):
        st = ist[k]
        sa = st[I_CA:I_CA + dv.COUPLER_NSTATE]
        if p.if_kind[k] == IF_KIND_HEADING:
            sb = st[I_CB:I_CB + dv.COUPLER_NSTATE]
            if sa[dv.CS_SHEARED] < 0.5 and sb[dv.CS_SHEARED] < 0.5:  # a broken pair stores nothing
                s_c += dv.coupler_energy(p.cpl_par[k, 0], p.dev_tab[k, TB_CPL_A], p.dev_tab_n[k, TB_CPL_A],
                                         p.dev_buf[k, 0], p.dev_buf_n[k, 0], sa, st[I_XA])[1]
                s_c += dv.coupler_energy(p.cpl_par[k, 1], p.dev_tab[k, TB_CPL_B], p.dev_tab_n[k, TB_CPL_B],
                                         p.dev_buf[k, 1], p.dev_buf_n[k, 1], sb, st[I_CX] - st[I_XA])[1]
            sac = st[I_AC:I_AC + dv.ANTI_CLIMBER_NSTATE]
            ab, stv = dv.anti_climber_energy(p.ac_par[k], sac, st[I_ACX])
            s_a += stv + st[I_ILE]
            a_a += ab + st[I_ILABS]
        else:
            s_c += dv.coupler_energy(p.cpl_par[k, 0], p.dev_tab[k, TB_CPL_A], p.dev_tab_n[k, TB_CPL_A],
                                     p.dev_buf[k, 0], p.dev_buf_n[k, 0], sa, st[I_XA])[1]
        s_c += st[I_SWE]
        s_e += dv.car_end_energy(p.ce_par[k], p.dev_tab[k, TB_END], p.dev_tab_n[k, TB_END],
                                 st[I_CE:I_CE + dv.CAR_END_NSTATE], st[I_EX])[1]
    return s_c, s_a, s_e, a_a


@jit
def _write_row(p, x, v, ist, f, ifout, lift, diag, dis, t, row):
    """One history row at time t into ``row`` (channels CH_*, CI_*, E_*); returns what the
    devices have absorbed so far [J]. Compiled once and called (two call sites in :func:`run`,
    once per output row): inlined, its body was typed and lowered twice, about 3 s of the cold
    compile."""
    nc = x.shape[0]
    ni = p.if_cars.shape[0]
    row[0] = t
    kin = 0.0
    mom = 0.0
    for c in range(nc):
        h = p.heading[c]
        for i in range(DOF_X, DOF_X + N_BODIES):
            mom += h * p.mass[c, i] * v[c, i]
        o = 1 + c * CH_CAR
        ur = p.u_ref[c]
        row[o + CH_VX] = h * v[c, CB_X]
        row[o + CH_AX] = h * f[c, CB_X] / p.mass[c, CB_X]
        row[o + CH_DZ] = x[c, CB_Z] - ur[CB_Z]
        row[o + CH_PITCH] = h * (x[c, CB_PITCH] - ur[CB_PITCH])
        row[o + CH_DY] = h * (x[c, CB_Y] - ur[CB_Y])
        row[o + CH_YAW] = x[c, CB_YAW] - ur[CB_YAW]
        row[o + CH_LIFT] = lift[c]
        for i in range(x.shape[1]):
            kin += 0.5 * p.mass[c, i] * v[c, i] * v[c, i]
    for k in range(ni):
        o = 1 + nc * CH_CAR + k * CH_IF
        for i in range(CH_IF):
            row[o + i] = ifout[k, i]
    o = 1 + nc * CH_CAR + ni * CH_IF
    s_c, s_a, s_e, a_a = _device_energy(p, ist)
    row[o + E_KIN] = kin
    row[o + E_VEH] = diag[D_EVEH]
    row[o + E_TRACK] = diag[D_ETRACK]
    row[o + E_HERTZ] = diag[D_EHERTZ]
    row[o + E_STOPS] = diag[D_ESTOP]
    row[o + E_STORED] = s_c + s_a + s_e
    row[o + E_ABS_COUPLER] = dis[W_CPL] - s_c
    row[o + E_ABS_AC] = a_a
    row[o + E_ABS_END] = dis[W_AC] + dis[W_END] - s_a - s_e - a_a
    row[o + E_DAMP] = dis[W_DAMP]
    row[o + E_CREEP] = dis[W_CREEP]
    row[o + E_FRICTION] = dis[W_FRIC]
    row[o + CH_E] = mom
    return dis[W_CPL] + dis[W_AC] + dis[W_END] - s_c - s_a - s_e


@jit(nogil=True)
def run(p, x, v, ist, hist, acc_max, lift_max, info):
    """Integrate one collision from state (x, v) (nc, ns), in place.

    ist (ni, I_N): device memory, zeros when new. hist (rows, n_channels): history rows, the
    first one at t = 0. acc_max (nc,): 30 ms maximum average acceleration [m/s^2]; lift_max
    (nc,): largest wheel lift [m]. info (RI_N,) receives the run info (RI_STATUS, RI_STEPS,
    RI_ROWS, RI_OFF_TABLE); info[RI_STEPS] is kept current during the run (progress, read
    from another thread: the loop releases the GIL). Returns the status code.
    """
    nc = x.shape[0]
    ns = x.shape[1]
    ni = p.if_cars.shape[0]
    nk = p.tr_omega2.shape[1]
    dt = p.sim[S_DT]
    psi = p.sim[S_PSI]
    phi = p.sim[S_PHI]
    pc = p.sim[S_METHOD] > 0.5
    n_steps = int(p.sim[S_N_STEPS])
    every = int(p.sim[S_OUT_EVERY])
    win = int(p.sim[S_ACC_WINDOW])
    ke0 = p.sim[S_KE0]
    early = p.sim[S_EARLY_STOP] > 0.5
    quiet = p.sim[S_QUIET_TIME]
    flange = p.sim[S_FLANGE]
    work = new_work(nc, nk, p.tr_Ys.shape[0], p.ce_poly.shape[2])
    f = np.zeros((nc, ns))
    a = np.zeros((nc, ns))
    a_prev = np.zeros((nc, ns))
    v_old = np.zeros((nc, ns))
    diag = np.zeros(D_N)
    ifout = np.zeros((ni, CH_IF))
    lift = np.zeros(nc)
    ring = np.zeros((nc, win + 1))  # carbody velocities of the last window (window.window_mean)
    a_new = np.zeros((nc, ns))  # the predictor's accelerations (zhai_pc)
    dis = np.zeros(W_N)  # damping, creep, friction dissipation; work into couplers, anti-climbers, ends (W_*)
    p_prev = np.zeros(W_N)
    ist_last = np.zeros_like(ist)  # the device memory before the last evaluation (failure rows redo it)
    forces(p, x, v, ist, f, diag, ifout, lift, work)
    for c in range(nc):
        ig.accelerations(f[c], p.mass[c], p.free[c], a[c])
        window_mean(ring[c], 0, p.heading[c] * v[c, CB_X], win, dt)
        acc_max[c] = 0.0
        lift_max[c] = lift[c]
    for i in range(W_N):
        p_prev[i] = diag[W_FROM[i]]
    absorbed = _write_row(p, x, v, ist, f, ifout, lift, diag, dis, 0.0, hist[0])
    rows = 1
    mark_t = 0.0
    mark_a = absorbed
    mark_l = 0.0
    status = ST_END_TIME
    oot = 0.0
    done = 0
    e_cap = p.sim[S_KE_CAP]
    for n in range(n_steps):
        # ---- one step of Zhai's method (core.integrators, docs/model.md section 9) -----------------------
        for c in range(nc):
            if pc:
                for i in range(ns):  # the corrector's v_n (only zhai_pc reads it)
                    v_old[c, i] = v[c, i]
            ig.zhai_predict(x[c], v[c], a[c], a_prev[c], dt, psi, phi, n == 0)
        # the potentials only where a history row is due (a failure row redoes the evaluation below)
        row_due = (n + 1) % every == 0 or n + 1 == n_steps
        work.energy[0] = 1.0 if row_due else 0.0
        if pc:
            forces(p, x, v, ist, f, diag, ifout, lift, work)
            for c in range(nc):
                ig.accelerations(f[c], p.mass[c], p.free[c], a_new[c])
                ig.trapezoid_correct(v[c], v_old[c], a[c], a_new[c], dt)
        _copy2(ist, ist_last)
        forces(p, x, v, ist, f, diag, ifout, lift, work)
        total = 0.0
        kin2 = 0.0
        a_prev, a = a, a_prev  # a_(n-1) = a_n: swap the buffers, a is overwritten below
        for c in range(nc):
            ig.accelerations(f[c], p.mass[c], p.free[c], a[c])
            for i in range(ns):
                total += a[c, i] + x[c, i]
                kin2 += p.mass[c, i] * v[c, i] * v[c, i]
        done = n + 1
        t = done * dt
        for i in range(W_N):
            dis[i] += 0.5 * (p_prev[i] + diag[W_FROM[i]]) * dt
            p_prev[i] = diag[W_FROM[i]]
        oot += diag[D_OOT]
        # ---- TCSS quantities at full rate -------------------------------------------------------
        for c in range(nc):
            am = window_mean(ring[c], done, p.heading[c] * v[c, CB_X], win, dt)
            if am > acc_max[c]:
                acc_max[c] = am
            if lift[c] > lift_max[c]:
                lift_max[c] = lift[c]
        # ---- failure checks -----------------------------------------------------------------------
        if not math.isfinite(total) or 0.5 * kin2 > e_cap:
            status = ST_NONFINITE
        elif diag[D_OFFTRACK] > 0.5:
            status = ST_OFF_TRACK
        else:
            for c in range(nc):
                ur = p.u_ref[c]
                for b in range(N_RIGID):
                    for i in (DOF_Z + b, DOF_Y + b):
                        if abs(x[c, i] - ur[i]) > RUNAWAY_DISPLACEMENT:
                            status = ST_RUNAWAY
                    for i in (DOF_PITCH + b, DOF_ROLL + b, DOF_YAW + b):
                        if abs(x[c, i] - ur[i]) > RUNAWAY_ROTATION:
                            status = ST_RUNAWAY
                if lift[c] > flange:
                    # a wheel above the derailment limit has left the rail (EN 15227: each bogie
                    # keeps a wheelset on the track), whether or not it has moved sideways yet
                    status = ST_DERAILED
        failed = status != ST_END_TIME
        if failed or done % every == 0 or done == n_steps:
            if not row_due:
                # the same evaluation again from the same device memory, now with its potentials:
                # every other output comes out the same, bit for bit
                _copy2(ist_last, ist)
                work.energy[0] = 1.0
                forces(p, x, v, ist, f, diag, ifout, lift, work)
            if rows < hist.shape[0]:
                absorbed = _write_row(p, x, v, ist, f, ifout, lift, diag, dis, t, hist[rows])
                rows += 1
            info[RI_STEPS] = done
            if failed:
                break
            if early and t - mark_t >= quiet:
                lmax = 0.0  # the TCSS indicators must have settled too: no wheel lifting further
                for c in range(nc):
                    lmax = max(lmax, lift_max[c])
                if absorbed - mark_a <= 1e-4 * ke0 and absorbed > 1e-6 * ke0 and lmax - mark_l <= 1e-4:
                    status = ST_COLLISION_OVER
                    break
                mark_t = t
                mark_a = absorbed
                mark_l = lmax
    info[RI_STATUS] = status
    info[RI_STEPS] = done
    info[RI_ROWS] = rows
    info[RI_OFF_TABLE] = oot
    return status
