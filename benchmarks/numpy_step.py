"""The collision model's time step written plainly in NumPy: the benchmark's reference.

:func:`forces_numpy` computes the same generalised forces as the compiled
:func:`crash_env.core.simulation.forces` (and updates the device memory ``ist`` the same way);
:func:`run_numpy` integrates with the same Zhai update as :func:`crash_env.core.simulation.run`
(psi / phi, psi = phi = 0 on the first step, the ``free`` mask, the predictor-corrector branch
when ``sim[S_METHOD]`` says so), without histories, TCSS quantities or failure checks.

Nothing here is compiled. The work is vectorised where it is:

* vehicles: ``K u`` and ``C v`` of all cars in one batched matrix product each, the stops (two
  clearances, push-only springs going slack) as batched products with their elongation rows;
* track: rail modal stiffness, pads and sleepers of every car, direction and rail through matrix
  products with ``tr_Ys`` / ``tr_YsT``, the ground as array arithmetic;
* wheel-rail contact over all wheelsets of all cars at once: mode shapes at the wheel positions
  (``sin`` of an outer product), rail displacements as batched dot products, the trilinear table
  lookup by fancy indexing of ``wr_geometry`` (all 13 quantities of both candidates), then Hertz
  and Polach (same formulas as :func:`crash_env.core.wheel_rail.polach_creep_force`, spin term
  and friction falling with slip speed included) on the compressed array of the contacts that
  are closed, and the forces and moments on the wheelsets and (through the mode shapes) the rails.

The 7 interfaces (couplers as bars between set-back pivots with swing torques and buckling turn,
the heading pair in series, anti-climbers with plate window and interlock in series with the
crush zone, car ends) are a few scalar calls per step with memory and branches, not vectorisable: they run in a Python
loop over the interfaces and call the core's device laws INTERPRETED: :func:`interpreted_core`
loads the core's sources once more, as a package of their own, with ``CRASH_ENV_INTERPRET=1``
(:mod:`crash_env.core._jit`: the decorator then returns the plain function), so that the device
laws and the geometry helpers they call (polygon clipping, centroid, shape coefficient) are the
same source run by the interpreter: no Numba-compiled code runs in this step.

Run ``python benchmarks/numpy_step.py`` for the self-check (compiled ``run`` against
:func:`run_numpy` on configs/paper.yaml: time per step of each, speed-up, largest state
difference); ``--help`` for its options.
"""

from __future__ import annotations

import argparse
import importlib
import importlib.util
import os
import sys
import time
from pathlib import Path

import numpy as np

import crash_env.core as _core
from crash_env.core import layout as L
from crash_env.core import simulation as S
from crash_env.core._jit import is_compiled

__all__ = ["forces_numpy", "run_numpy", "compiled_run", "interpreted_devices"]

ROOT = Path(__file__).resolve().parents[1]
OV = L.N_DOF  #: vehicle DOFs per car; the track follows (core.layout)
# vehicle DOFs of the 4 wheelsets: z, x, y, roll, yaw (Eq. 3 order, core.layout)
_WZ, _WX, _WY, _WR, _WW = (slice(i, i + L.N_WHEELSETS) for i in (L.WS_Z, L.WS_X, L.WS_Y, L.WS_ROLL, L.WS_YAW))
_CB_X, _CB_Y, _CB_Z, _CB_ROLL, _CB_PITCH, _CB_YAW = L.CB_X, L.CB_Y, L.CB_Z, L.CB_ROLL, L.CB_PITCH, L.CB_YAW


# ---- interpreted device laws ------------------------------------------------------------------------
_INTERPRETED = "crash_env_interpreted_core"  #: the name the interpreted copy of the core is loaded under


def interpreted_core(module: str = "devices"):
    """``crash_env.core.<module>`` of a copy of the core loaded from the same sources with
    ``CRASH_ENV_INTERPRET=1``: every kernel in it, and in the core modules it imports, is the plain
    Python function. Loaded once per process, as the package ``crash_env_interpreted_core``
    (the compiled core, ``crash_env.core``, is left as it is)."""
    name = f"{_INTERPRETED}.{module}"
    if name in sys.modules:
        return sys.modules[name]
    saved = os.environ.get("CRASH_ENV_INTERPRET")
    os.environ["CRASH_ENV_INTERPRET"] = "1"  # read by the copy's _jit when it is imported below
    try:
        if _INTERPRETED not in sys.modules:
            folder = Path(_core.__file__).parent
            spec = importlib.util.spec_from_file_location(_INTERPRETED, folder / "__init__.py",
                                                          submodule_search_locations=[str(folder)])
            package = importlib.util.module_from_spec(spec)
            sys.modules[_INTERPRETED] = package
            spec.loader.exec_module(package)
        loaded = importlib.import_module(name)
    finally:
        if saved is None:
            del os.environ["CRASH_ENV_INTERPRET"]
        else:
            os.environ["CRASH_ENV_INTERPRET"] = saved
    assert sys.modules[f"{_INTERPRETED}._jit"].INTERPRET, "the copy of the core was compiled"
    return loaded


#: crash_env.core.devices with every law (and the geometry it calls) interpreted
interpreted_devices = interpreted_core("devices")
# the laws and the geometry helpers imported into devices: none compiled
assert not any(is_compiled(obj) for obj in vars(interpreted_devices).values()), "a compiled law in the reference"
dv = interpreted_devices


# ---- vehicle ----------------------------------------------------------------------------------------
def _vehicle(p, x, v, f):
    xv = x[:, :OV, None]
    vv = v[:, :OV, None]
    ku = np.matmul(p.K, xv)[:, :, 0]  # K u of every car at once
    cv = np.matmul(p.C, vv)[:, :, 0]
    fv = p.f_const - ku - cv
    # stops (Eq. 23) on their elongation rows
    el = np.matmul(p.stop_G, xv)[:, :, 0] - p.stop_e0  # (nc, nst)
    cc, ce = p.stop_par[..., 0], p.stop_par[..., 1]  # compression / extension clearances
    fs = np.where(el > cc, p.stop_k * (el - cc), np.where(el < -ce, p.stop_k * (el + ce), 0.0))
    # push-only springs: beyond their slack elongation the row's linear spring force is cancelled
    k_sp, slack = p.stop_par[..., 2], p.stop_par[..., 3]
    fs = np.where((k_sp > 0.0) & (el < slack), fs - k_sp * (el - slack), fs)
    fv -= np.matmul(fs[:, None, :], p.stop_G)[:, 0, :]
    f[:, :OV] = fv


# ---- track --------------------------------------------------------------------------------------------
def _track_views(p, a):
    """(rail modes (nc, 2 directions, 2 rails, nk), sleepers (nc, 2, nsl)) views of a state array."""
    nc = a.shape[0]
    nk = p.tr_omega2.shape[1]
    nsl = p.tr_Ys.shape[0]
    t = a[:, OV:].reshape(nc, 2, 2 * nk + nsl)
    q = t[:, :, :2 * nk].reshape(nc, 2, 2, nk)
    assert np.may_share_memory(q, a), "state layout not viewable"  # writes must reach a
    return q, t[:, :, 2 * nk:]


def _track(p, x, v, f):
    q, zs = _track_views(p, x)
    qd, zsd = _track_views(p, v)
    fq, fsl = _track_views(p, f)
    w = np.matmul(q, p.tr_YsT)  # rail deflection at the sleepers (nc, 2, 2, nsl)
    wd = np.matmul(qd, p.tr_YsT)
    kp = p.tr_par[:, 0][None, :, None, None]
    cp = p.tr_par[:, 1][None, :, None, None]
    kg = p.tr_par[:, 2][None, :, None]
    cg = p.tr_par[:, 3][None, :, None]
    pf = kp * (w - zs[:, :, None, :]) + cp * (wd - zsd[:, :, None, :])  # pad forces (nc, 2, 2, nsl)
    fq[...] = -p.tr_omega2[None, :, None, :] * q - np.matmul(pf, p.tr_Ys)
    fsl[...] = (-kg * zs - cg * zsd) + pf[:, :, 0, :] + pf[:, :, 1, :]


# ---- wheel-rail contact --------------------------------------------------------------------------------
def _axis_index(value, start, step, n):
    """Vectorised wheel_rail._axis_index: (cell index, weight); clamped to the table."""
    if n == 1:
        return np.zeros(np.shape(value), np.int64), np.zeros(np.shape(value))
    u = np.clip((value - start) / step, 0.0, float(n - 1))
    i = np.minimum(u.astype(np.int64), n - 2)
    return i, u - i


def _polach(load, mu, k_a, k_s, a, b, shear, c11, c22, c23, sx, sy, spin):
    """Vectorised wheel_rail.polach_creep_force (Eq. 9 with the spin part), same formulas."""
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        syc = sy + spin * a
        syc = np.where(np.abs(syc) > np.abs(sy), syc, sy)
        s_c = np.sqrt(sx * sx + syc * syc)
        s = np.sqrt(sx * sx + sy * sy)
        cjj = np.where(s > 0.0, np.sqrt((c11 * sx / s) ** 2 + (c22 * sy / s) ** 2),
                       np.sqrt((c11 * sx / s_c) ** 2 + (c22 * syc / s_c) ** 2))
        eps_per_s = shear * np.pi * a * b * cjj / (4.0 * load * mu)
        eps = eps_per_s * s_c
        z = k_s * eps
        atan_over = np.where(np.abs(z) < 1e-6, 1.0 - z * z / 3.0, np.arctan(z) / z)
        f_over_s = (2.0 * load * mu / np.pi) * eps_per_s * (k_a / (1.0 + (k_a * eps) ** 2) + k_s * atan_over)
        fx = -f_over_s * sx
        fy = -f_over_s * sy
        # spin part (Polach 1999)
        ks = 1.0 + 6.3 * (1.0 - np.exp(-a / b))
        em_per_s = 8.0 / 3.0 * shear * b * np.sqrt(a * b) * c23 / (load * mu * ks)
        em = em_per_s * np.abs(syc)
        d = (em * em - 1.0) / (em * em + 1.0)
        km_per_em = np.where(em < 1e-4, -2.0 / 3.0 + 0.0 * em,
                             (d ** 3 / 3.0 - d * d / 2.0 + 1.0 / 6.0) - np.sqrt((1.0 - d * d) ** 3) / (3.0 * em))
        fys_per_s = -(9.0 / 16.0) * a * load * mu * ks * km_per_em * em_per_s
        fy = np.where(spin != 0.0, fy - fys_per_s * np.abs(syc) * spin / s_c, fy)
    ok = (load > 0.0) & (mu > 0.0) & (s_c != 0.0)
    return np.where(ok, fx, 0.0), np.where(ok, fy, 0.0)


def _contact(p, x, v, f):
    nc = x.shape[0]
    nk = p.tr_omega2.shape[1]
    # mode shapes at the wheelset positions (nc, 4, nk); 0 off the section
    s = p.ws_s + x[:, _WX]
    on = (s > 0.0) & (s < p.tr_len)
    th = np.pi * s / p.tr_len
    Y = np.where(on[..., None], p.tr_amp * np.sin(th[..., None] * np.arange(1, nk + 1)), 0.0)
    # rail displacement under every wheel (nc, 4 wheelsets, 2 sides)
    q, _ = _track_views(p, x)
    qd, _ = _track_views(p, v)
    YT = Y.transpose(0, 2, 1)[:, None]  # (nc, 1, nk, 4)
    rz, ry = np.matmul(q, YT).transpose(1, 0, 3, 2)  # (nc, 4, 2) each: vertical, lateral
    rzd, ryd = np.matmul(qd, YT).transpose(1, 0, 3, 2)
    # wheelset pose and rates (nc, 4)
    y, z, roll, yaw = x[:, _WY], x[:, _WZ], x[:, _WR], x[:, _WW]
    dy, dz, droll, dyaw = v[:, _WY], v[:, _WZ], v[:, _WR], v[:, _WW]
    speed = v[:, _WX]
    tab = p.ws_table
    grid = p.wr_grid[tab]  # (nc, 4, N_G)
    par = p.wr_params[tab]  # (nc, 4, N_P)
    # trilinear lookup of both candidates of both wheels, all quantities, by fancy indexing
    geo = p.wr_geometry
    n_yaw, n_roll, n_y = geo.shape[3], geo.shape[4], geo.shape[5]
    z_rel = z[..., None] - rz  # (nc, 4, 2)
    lateral = (y[..., None] - ry) + grid[..., L.G_R0:L.G_R0 + 1] * np.sin(roll)[..., None]
    iy, ty = _axis_index(lateral, grid[..., L.G_Y0:L.G_Y0 + 1], grid[..., L.G_DY:L.G_DY + 1], n_y)  # (nc, 4, 2)
    ir, tr = _axis_index(roll, grid[..., L.G_ROLL0], grid[..., L.G_DROLL], n_roll)  # (nc, 4)
    iw, tw = _axis_index(yaw, grid[..., L.G_YAW0], grid[..., L.G_DYAW], n_yaw)
    jy, jr, jw = np.minimum(iy + 1, n_y - 1), np.minimum(ir + 1, n_roll - 1), np.minimum(iw + 1, n_yaw - 1)
    T = tab[:, :, None, None]
    side = np.arange(2)[None, None, :, None]
    cand = np.arange(2)[None, None, None, :]
    iy, jy = iy[..., None], jy[..., None]  # (nc, 4, 2, 1)
    ir, jr, iw, jw = (i[:, :, None, None] for i in (ir, jr, iw, jw))  # (nc, 4, 1, 1)
    ty = ty[..., None, None]  # weights broadcast over candidate and quantity
    tr = tr[:, :, None, None, None]
    tw = tw[:, :, None, None, None]

    def g(a, b, c):
        return geo[T, side, cand, a, b, c]  # (nc, 4, 2, 2, N_Q)

    v00 = g(iw, ir, iy) * (1.0 - ty) + g(iw, ir, jy) * ty
    v01 = g(iw, jr, iy) * (1.0 - ty) + g(iw, jr, jy) * ty
    v10 = g(jw, ir, iy) * (1.0 - ty) + g(jw, ir, jy) * ty
    v11 = g(jw, jr, iy) * (1.0 - ty) + g(jw, jr, jy) * ty
    v0 = v00 * (1.0 - tr) + v01 * tr
    v1 = v10 * (1.0 - tr) + v11 * tr
    vals = v0 * (1.0 - tw) + v1 * tw
    gap = vals[..., L.Q_GAP] + z_rel[..., None]  # (nc, 4, 2, 2)
    closed = gap < 0.0
    ci, wj, si, _ = np.nonzero(closed)  # the contacts in action, compressed
    vc = vals[closed]  # (m, N_Q)
    gc = gap[closed]
    pc = par[ci, wj]  # (m, N_P)
    # wheelset angular velocity: spin about the axle (free rolling) + roll and yaw rates
    spin_rate = speed / par[..., L.P_ROLLING_RADIUS]
    v_min = par[..., L.P_V_MIN]
    v_reg = np.maximum(np.abs(speed), v_min)
    u = np.minimum(np.abs(speed) / v_min, 1.0)
    fade = u * u * (3.0 - 2.0 * u)
    cphi, sphi, cpsi, spsi = np.cos(roll), np.sin(roll), np.cos(yaw), np.sin(yaw)
    wx = (droll - spin_rate * spsi * cphi)[ci, wj]
    wy = (spin_rate * cpsi * cphi)[ci, wj]
    wz = (dyaw + spin_rate * sphi)[ci, wj]
    # Hertz (Eq. 7-8)
    delta = vc[:, L.Q_ANGLE]
    sd, cd = np.sin(delta), np.cos(delta)
    pen = -gc * cd
    r = np.where(pen > 0.0, np.maximum(pen, 0.0) / vc[:, L.Q_HERTZ_G], 0.0)
    root = np.sqrt(r)  # as wheel_rail._hertz: F_N = r sqrt(r), F_N^(1/3) = sqrt(r)
    normal = r * root
    rx, ryc, rzc = vc[:, L.Q_DX], vc[:, L.Q_DY], vc[:, L.Q_DZ]
    # slip velocity of the wheel material at the contact, relative to the rail
    vx = speed[ci, wj] + wy * rzc - wz * ryc
    vy = dy[ci, wj] + wz * rx - wx * rzc - ryd[ci, wj, si]
    vz = dz[ci, wj] + wx * ryc - wy * rx - rzd[ci, wj, si]
    w_long = vx
    w_lat = vy * cd + vz * sd
    spin = -wy * sd + wz * cd
    n13 = root
    a = vc[:, L.Q_A_COEF] * n13
    b = vc[:, L.Q_B_COEF] * n13
    slip = np.sqrt(w_long * w_long + w_lat * w_lat)
    mu = pc[:, L.P_FRICTION] * ((1.0 - pc[:, L.P_FRICTION_RATIO]) * np.exp(-pc[:, L.P_FRICTION_DECAY] * np.abs(slip))
                                + pc[:, L.P_FRICTION_RATIO])
    vr = v_reg[ci, wj]
    f_long, f_lat = _polach(normal, mu, pc[:, L.P_K_ADHESION], pc[:, L.P_K_SLIP], a, b, pc[:, L.P_SHEAR_MODULUS],
                            vc[:, L.Q_C11], vc[:, L.Q_C22], vc[:, L.Q_C23], w_long / vr, w_lat / vr, spin / vr)
    fd = fade[ci, wj]
    f_long = f_long * (fd * pc[:, L.P_LONGITUDINAL])
    f_lat = f_lat * fd
    fx = f_long
    fy = -normal * sd + f_lat * cd
    fz = normal * cd + f_lat * sd
    # back onto the wheelsets (sum over sides and candidates) and the rails (sum over candidates)
    # moment about the axle through the rolling constraint (spin slaved to the speed)
    ax, ay, az = (-spsi * cphi)[ci, wj], (cpsi * cphi)[ci, wj], sphi[ci, wj]
    tq = ax * (ryc * fz - rzc * fy) + ay * (rzc * fx - rx * fz) + az * (rx * fy - ryc * fx)
    qx = fx + tq * pc[:, L.P_LONGITUDINAL] / pc[:, L.P_ROLLING_RADIUS]
    full = np.zeros((5, nc, 4, 2, 2))
    for i, val in enumerate((qx, fy, fz, ryc * fz - rzc * fy, rx * fy - ryc * fx)):
        full[i][closed] = val
    tot = full.sum(axis=(3, 4))  # (5, nc, 4)
    f[:, _WX] += tot[0]
    f[:, _WY] += tot[1]
    f[:, _WZ] += tot[2]
    f[:, _WR] += tot[3]
    f[:, _WW] += tot[4]
    rail = -full[1:3].sum(axis=4)  # forces ON the rails: (y, z) x (nc, 4, 2)
    fq, _ = _track_views(p, f)
    fq[:, 0] += np.matmul(rail[1].transpose(0, 2, 1), Y)  # vertical modes of each rail (nc, 2, nk)
    fq[:, 1] += np.matmul(rail[0].transpose(0, 2, 1), Y)  # lateral


# ---- interfaces (scalar, interpreted) ---------------------------------------------------------------
_CB = [_CB_X, _CB_Y, _CB_Z, _CB_ROLL, _CB_PITCH, _CB_YAW]


def _point(h, r, p0, d, w):
    """Global position and velocity of local point r (3,) on a carbody with heading h, whose
    point sits at p0 (3,) at u_ref; d, w: the carbody's (x, y, z, roll, pitch, yaw) displacement
    from u_ref and velocity (Python floats, same kinematics as core.simulation._point)."""
    r0, r1, r2 = r
    dxl = d[0] + d[4] * r2 - d[5] * r1
    dyl = d[1] + d[5] * r0 - d[3] * r2
    dzl = d[2] + d[3] * r1 - d[4] * r0
    pos = (p0[0] + h * dxl, p0[1] + h * dyl, p0[2] + dzl)
    vel = (h * (w[0] + w[4] * r2 - w[5] * r1), h * (w[1] + w[5] * r0 - w[3] * r2), w[2] + w[3] * r1 - w[4] * r0)
    return pos, vel


def _apply(f, c, h, r0, r1, r2, fx, fy, fz):
    """Add a global force (fx, fy, fz) acting at local point r of car c's carbody."""
    lx = h * fx
    ly = h * fy
    fc = f[c]
    fc[_CB_X] += lx
    fc[_CB_Y] += ly
    fc[_CB_Z] += fz
    fc[_CB_ROLL] += r1 * fz - r2 * ly
    fc[_CB_PITCH] += r2 * lx - r0 * fz
    fc[_CB_YAW] += r0 * ly - r1 * lx


def _interfaces(p, x, v, ist, f):
    axis = np.zeros(3)
    axis2 = np.zeros(3)
    ceo = np.zeros(dv.CAR_END_NOUT)
    bout = np.zeros(dv.BAR_NOUT)
    scratch = np.zeros((3, 2 * p.ce_poly.shape[2], 2))
    # carbody displacements from u_ref and velocities as Python floats (scalar code below)
    disp = (x[:, _CB] - p.u_ref[:, _CB]).tolist()
    vel = v[:, _CB].tolist()
    pitch, yaw = x[:, _CB_PITCH].tolist(), x[:, _CB_YAW].tolist()  # attitudes (not from u_ref)
    heading = p.heading.tolist()
    for k in range(p.if_cars.shape[0]):
        a, b = int(p.if_cars[k, 0]), int(p.if_cars[k, 1])
        ha, hb = heading[a], heading[b]
        st = ist[k]
        r = p.if_r[k].tolist()  # [kind][end][xyz]
        p0 = p.if_p0[k].tolist()
        cpl = p.cpl_par[k].tolist()  # parameters as Python floats (the laws only read them)
        acp = p.ac_par[k].tolist()
        heading_if = p.if_kind[k] == 0

        def point(kind, e):
            c = a if e == 0 else b
            return _point(ha if e == 0 else hb, r[kind][e], p0[kind][e], disp[c], vel[c])

        # coupler(s): a bar from pivot A to pivot B
        pa, va = point(0, 0)
        pb, vb = point(0, 1)
        comp = dv.coupler_axis(pa, pb, p.if_rest[k, 0], axis)
        sc = st[L.I_CA:L.I_CA + dv.COUPLER_NSTATE]
        cp = cpl[0]
        if heading_if:  # heading pair in series, compression only; one locked bar while pressed
            fc, xa = dv.series_coupler_force(cp, p.dev_tab[k, L.TB_CPL_A], int(p.dev_tab_n[k, L.TB_CPL_A]), p.dev_buf[k, 0],
                                             int(p.dev_buf_n[k, 0]), sc, cpl[1], p.dev_tab[k, L.TB_CPL_B],
                                             int(p.dev_tab_n[k, L.TB_CPL_B]), p.dev_buf[k, 1], int(p.dev_buf_n[k, 1]),
                                             st[L.I_CB:L.I_CB + dv.COUPLER_NSTATE], comp)
            fc = max(fc, 0.0)
            st[L.I_XA] = xa
            bar = comp > 0.0 and sc[dv.CS_SHEARED] < 0.5 and st[L.I_CB + dv.CS_SHEARED] < 0.5
        else:
            fc = dv.coupler_force(cp, p.dev_tab[k, L.TB_CPL_A], int(p.dev_tab_n[k, L.TB_CPL_A]), p.dev_buf[k, 0],
                                  int(p.dev_buf_n[k, 0]), sc, comp)
            st[L.I_XA] = comp
            bar = sc[dv.CS_SHEARED] < 0.5
        st[L.I_CX] = comp
        ax = axis
        if bar:
            dd3 = [pb[i] - pa[i] for i in range(3)]
            dv3 = [vb[i] - va[i] for i in range(3)]
            slopes = [-ha * pitch[a], -hb * pitch[b], yaw[a], yaw[b]]
            srates = [-ha * vel[a][4], -hb * vel[b][4], vel[a][5], vel[b][5]]
            dv.coupler_bar(cp, dd3, dv3, slopes, srates, p.if_rest[k, 4:8].tolist(), fc, bout)
            st[L.I_SWE] = bout[dv.BO_E]
            if sc[dv.CS_BUCKLED] > 0.5 and comp >= sc[dv.CS_DMAX]:
                if st[L.I_BSIDE] == 0.0:  # the side is chosen once, when it buckles
                    st[L.I_BSIDE] = dv.buckling_side(cp, bout[dv.BO_PHA], bout[dv.BO_PHB])
                turn = dv.buckling_turn(cp, st[L.I_BSIDE], bout[dv.BO_PHA], bout[dv.BO_PHB])
                dv.buckled_axis(axis, turn, axis2)
                ax = axis2
            fx = fc * ax[0] + bout[dv.BO_FX]
            fy = fc * ax[1] + bout[dv.BO_FY]
            fz = fc * ax[2] + bout[dv.BO_FZ]
            f[a, _CB_PITCH] += -ha * bout[dv.BO_TA]
            f[b, _CB_PITCH] += -hb * bout[dv.BO_TB]
            f[a, _CB_YAW] += bout[dv.BO_SA]
            f[b, _CB_YAW] += bout[dv.BO_SB]
        else:
            st[L.I_SWE] = 0.0  # a bar that came apart releases its swing springs
            fx, fy, fz = fc * ax[0], fc * ax[1], fc * ax[2]
        if fx != 0.0 or fy != 0.0 or fz != 0.0:
            _apply(f, b, hb, *r[0][1], fx, fy, fz)
            _apply(f, a, ha, *r[0][0], -fx, -fy, -fz)
        # car ends: approach of the end planes beyond first touch
        pa, va = point(2, 0)
        pb, vb = point(2, 1)
        approach = -(pb[0] - pa[0])
        dyo = pb[1] - pa[1]
        dzo = pb[2] - pa[2]
        evx = -(vb[0] - va[0])
        vy = vb[1] - va[1]
        vz = vb[2] - va[2]
        sce = st[L.I_CE:L.I_CE + dv.CAR_END_NSTATE]
        # anti-climbers with their interlock (heading interface): plate window, in series with
        # the crush zone once their stroke is used up
        fa = 0.0
        fi = 0.0
        stack = -1e300
        if heading_if:
            pa1, _ = point(1, 0)
            pb1, _ = point(1, 1)
            appr = p.if_rest[k, 1] - (pb1[0] - pa1[0])
            sac = st[L.I_AC:L.I_AC + dv.ANTI_CLIMBER_NSTATE]
            dz = pb1[2] - pa1[2]
            fa, stack, st[L.I_ACX] = dv.anti_climber_series(acp, p.dev_tab[k, L.TB_AC], int(p.dev_tab_n[k, L.TB_AC]),
                                                         sac, appr, approach, sce[dv.ES_XMAX], dz)
            was = sac[dv.AS_ENGAGED]
            fi = dv.anti_climber_interlock(acp, sac, fa, dz)
            if was > 0.5 and sac[dv.AS_ENGAGED] < 0.5:
                st[L.I_ILABS] += st[L.I_ILE]
            st[L.I_ILE] = dv.anti_climber_interlock_energy(acp, sac, dz)
            if appr >= acp[dv.AP_DG]:  # faces at contact distance: their largest vertical offset
                st[L.I_ACDZ] = max(st[L.I_ACDZ], abs(dz))
        # the crush zone is pushed by the end planes or through the solid anti-climbers
        crush = max(approach, stack)
        st[L.I_EX] = crush
        pn = 0.0
        if crush > -0.01 or sce[dv.ES_STARTED] > 0.5:
            dv.car_end_contact(p.ce_par[k].tolist(), p.dev_tab[k, L.TB_END], int(p.dev_tab_n[k, L.TB_END]),
                               p.ce_poly[k, 0], p.ce_nv[k, 0], p.ce_poly[k, 1], p.ce_nv[k, 1],
                               dyo, dzo, crush, evx, vy, vz, sce, scratch, ceo)
            pn = ceo[dv.EO_P]
            pd = 0.0
            if stack >= approach:
                fa = max(fa, pn)
            else:
                pd = max(pn - fa, 0.0)
            if pd > 0.0:
                g = pd / pn
                fy, fz = ceo[dv.EO_FY] * g, ceo[dv.EO_FZ] * g
                zc = p.if_rest[k, 3]
                cy, cz = ceo[dv.EO_CY], ceo[dv.EO_CZ]
                rb, ra = r[2][1], r[2][0]
                _apply(f, b, hb, rb[0], rb[1] + hb * (cy - dyo), rb[2] + (cz - dzo - zc), pd, fy, fz)
                _apply(f, a, ha, ra[0], ra[1] + ha * cy, ra[2] + (cz - zc), -pd, -fy, -fz)
        # override indicators: the ends' vertical offset change while they press on each other
        if (fc > 0.0 or fa > 0.0 or pn > 0.0) if heading_if else pn > 0.0:
            if st[L.I_LOADED] < 0.5:
                st[L.I_LOADED], st[L.I_DZ0] = 1.0, dzo
            st[L.I_OVM] = max(st[L.I_OVM], abs(dzo - st[L.I_DZ0]))
        if heading_if and (fa != 0.0 or fi != 0.0):
            _apply(f, b, hb, *r[1][1], fa, 0.0, fi)
            _apply(f, a, ha, *r[1][0], -fa, 0.0, -fi)


# ---- the step ---------------------------------------------------------------------------------------------
def forces_numpy(p, x, v, ist):
    """Generalised forces f (nc, ns) at state (x, v), as ``core.simulation.forces``; updates the
    device memory ist (ni, I_N) in place. Honours the profiling mask ``sim[S_SKIP]``."""
    f = np.zeros(x.shape)
    skip = int(p.sim[L.S_SKIP])
    if not skip & L.SKIP_VEHICLE:
        _vehicle(p, x, v, f)
    if not skip & L.SKIP_TRACK:
        _track(p, x, v, f)
    if not skip & L.SKIP_CONTACT:
        _contact(p, x, v, f)
    if not skip & L.SKIP_INTERFACES:
        _interfaces(p, x, v, ist, f)
    return f


def run_numpy(p, x0, v0, n_steps, ist0=None):
    """Integrate n_steps from (x0, v0) with the Zhai update of ``core.simulation.run`` (the
    predictor-corrector variant when ``sim[S_METHOD]`` > 0.5); returns (x, v, ist). ist0: device
    memory to start from (copied; zeros when None)."""
    x = np.array(x0, dtype=float)
    v = np.array(v0, dtype=float)
    ist = np.zeros((p.if_cars.shape[0], L.I_N)) if ist0 is None else np.array(ist0, dtype=float)
    dt = p.sim[L.S_DT]
    psi, phi = p.sim[L.S_PSI], p.sim[L.S_PHI]
    pc = p.sim[L.S_METHOD] > 0.5
    dt2 = dt * dt
    a = forces_numpy(p, x, v, ist) / p.mass * p.free
    a_prev = np.zeros_like(a)
    for n in range(n_steps):
        ps = 0.0 if n == 0 else psi
        ph = 0.0 if n == 0 else phi
        v_old = v.copy()
        x += v * dt + ((0.5 + ps) * a - ps * a_prev) * dt2
        v += ((1.0 + ph) * a - ph * a_prev) * dt
        f = forces_numpy(p, x, v, ist)
        if pc:
            v = v_old + 0.5 * (a + f / p.mass * p.free) * dt
            f = forces_numpy(p, x, v, ist)
        a_prev = a
        a = f / p.mass * p.free
    return x, v, ist


def compiled_run(p, x0, v0, n_steps, ist0=None):
    """``core.simulation.run`` for n_steps from (x0, v0) on copies (early stop off); returns
    (x, v, ist, status)."""
    sim = p.sim.copy()
    sim[L.S_N_STEPS] = n_steps
    sim[L.S_EARLY_STOP] = 0.0
    q = p._replace(sim=sim)
    nc, ni = x0.shape[0], p.if_cars.shape[0]
    x, v = x0.copy(), v0.copy()
    ist = np.zeros((ni, L.I_N)) if ist0 is None else ist0.copy()
    rows = n_steps // int(sim[L.S_OUT_EVERY]) + 2
    hist = np.zeros((rows, S.n_channels(nc, ni)))
    info = np.zeros(L.RI_N)
    status = S.run(q, x, v, ist, hist, np.zeros(nc), np.zeros(nc), info)
    return x, v, ist, int(status)


def relative_difference(a, b) -> float:
    """Largest |a - b| relative to the largest |b|."""
    return float(np.max(np.abs(a - b)) / max(np.max(np.abs(b)), 1e-300))


def _main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--config", default=str(ROOT / "configs" / "paper.yaml"))
    ap.add_argument("-n", "--steps", type=int, default=50, help="steps compared and timed (50)")
    ap.add_argument("--start", type=int, default=0,
                    help="first run this many steps compiled and compare from there (0: from t = 0)")
    ap.add_argument("--repeat", type=int, default=3, help="timing repetitions, median reported (3)")
    args = ap.parse_args(argv)

    import crash_env
    from crash_env.model.pack import pack

    p, info = pack(crash_env.load_config(args.config))
    x0, v0, ist0 = info.x0, info.v0, None
    if args.start > 0:
        x0, v0, ist0, st = compiled_run(p, x0, v0, args.start)
        print(f"start state: {args.start} compiled steps ({S.STATUS_NAMES[st]})")
    n = args.steps
    compiled_run(p, x0, v0, n, ist0)  # compile / load the cache
    tc, tn = [], []
    for _ in range(args.repeat):
        t0 = time.perf_counter()
        xc, vc, ic, status = compiled_run(p, x0, v0, n, ist0)
        tc.append(time.perf_counter() - t0)
        t0 = time.perf_counter()
        xn, vn, inn = run_numpy(p, x0, v0, n, ist0)
        tn.append(time.perf_counter() - t0)
    tc_step, tn_step = np.median(tc) / n, np.median(tn) / n
    # where the NumPy step spends its time (one evaluation at the end state, repeated)
    parts = {}
    for name, fn in (("vehicle", _vehicle), ("track", _track), ("contact", _contact)):
        f = np.zeros(xn.shape)
        t0 = time.perf_counter()
        for _ in range(20):
            fn(p, xn, vn, f)
        parts[name] = (time.perf_counter() - t0) / 20
    f = np.zeros(xn.shape)
    t0 = time.perf_counter()
    for _ in range(20):
        _interfaces(p, xn, vn, inn.copy(), f)
    parts["interfaces"] = (time.perf_counter() - t0) / 20
    dx, dvel = relative_difference(xn, xc), relative_difference(vn, vc)
    di = relative_difference(inn, ic)
    print(f"{args.config}: {x0.shape[0]} cars x {x0.shape[1]} states, {n} steps, compiled status "
          f"{S.STATUS_NAMES[status]}")
    print(f"  compiled run : {tc_step * 1e6:10.1f} us/step")
    print(f"  numpy step   : {tn_step * 1e6:10.1f} us/step  ("
          + ", ".join(f"{k} {t * 1e6:.0f}" for k, t in parts.items()) + " us per force evaluation)")
    print(f"  speed-up     : {tn_step / tc_step:10.1f} x")
    print(f"  max |dx| / max |x| = {dx:.2e}, max |dv| / max |v| = {dvel:.2e}, device memory {di:.2e}")
    ok = max(dx, dvel) < 1e-9
    print("  agree to round-off" if ok else "  DISAGREE")
    return 0 if ok else 1


if __name__ == "__main__":
    raise SystemExit(_main())
