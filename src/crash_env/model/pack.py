"""Pack one design into the contiguous arrays of the compiled time loop, with its static start.

Run once per design (Python + NumPy, a few tens of milliseconds). The result is a
:class:`Packed` namedtuple of float64/int64 arrays whose shapes depend only on the config's
structure (cars, track, tables), never on design values, so the compiled loop is compiled once
and a batch of designs can be stacked along a new leading axis.

State layout (per car, ``n_state`` entries): the 38 vehicle DOFs in the car's own frame (Eq. 3
order, :mod:`crash_env.model.vehicle`), then the vertical track ``[q_left (N_k), q_right (N_k),
sleepers (n_s)]`` and the lateral track in the same order. Each car runs on its own fixed track
section laid in the car's own frame, so a reversed car (heading -1) is the same model seen
from behind; only forces between cars pass through the heading transform (a half turn about
z: x and y change sign, z is shared; roll and pitch change sign, yaw is shared).

Static start (docs/model.md section 8): gravity on the vehicles, wheel loads from the suspension
with the wheelsets held, rail deflection under those loads, the Hertz approach that carries them
(found with the compiled contact kernel itself), then the bodies on the deflected wheelsets.
Heights of couplers, anti-climbers and car ends in the config are those of this loaded,
levelled state (displacements are measured from it). The moving trainset's initial raise, pitch
and yaw are held by the suspension (a constant preload, as if the air springs were levelled to
that attitude): the carbodies rest there at t = 0 instead of starting a free oscillation.
Device rest lengths and gaps are those of the t = 0 geometry, so every device starts unloaded.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
from scipy.linalg import eigh, lu_factor, lu_solve

from ..config import Config
from ..core import devices as _dev
from ..core import layout as _L
from ..core import wheel_rail as _wr
from ..core.constants import DIVERGED_ENERGY, GRAVITY, RUNAWAY_DISPLACEMENT
from ..core.layout import Packed
from . import caches as _caches
from . import car_ends as _ends
from .caches import cache_dir, clear_caches
from . import devices as _devices
from . import stepping as _stepping
from .contact import build_contact_tables, contact_at_rest, static_wheelset_z
from .profiles import wheel_profile
from .track import track_model
from .train import TrainLayout, train_layout
from .train import interface_devices as _interface_devices
from .vehicle import N_DOF, dof_index, vehicle_matrices

__all__ = ["Packed", "PackInfo", "pack", "GRAVITY", "clear_caches", "cache_dir"]

_MAX_POLY = _L.MAX_POLY


@dataclass(frozen=True)
class PackInfo:
    """Python-side facts of a pack: names, layout and the static start."""

    layout: TrainLayout
    car_names: tuple[str, ...]
    n_modes: int
    n_sleepers: int
    n_state: int
    x0: np.ndarray  #: (nc, ns) initial displacements
    v0: np.ndarray  #: (nc, ns) initial velocities
    wheel_loads: np.ndarray  #: (nc, 4) static vertical load per wheelset [N]
    initial_kinetic: float  #: [J]
    stable_step: float  #: largest stable step of the stiffest element present [s]
    stiffest: str  #: which element sets it
    flange_height: float  #: nominal flange height of the wheel profile [m]
    n_steps: int
    out_every: int
    time_step: float  #: the step used [s] (fidelity "fast": its own, from the stable step)
    step_elements: tuple = ()  #: every element of the stable-step estimate (StepElement)
    regularisation: dict | None = None  #: fidelity "fast": regularisation speeds raised for its step {field: m/s}
    #: partner 'obstacle': the heading interface's series envelope, and the cab end's share of each
    #: approach (devices.SeriesPath; the survival-space reading of the lead car)
    obstacle_path: object = None


# ---- the pure builders of the design-independent part -----------------------------------------------
def _table_key(config: Config, bogie_name: str) -> str:
    """What the contact tables of one bogie type read (bogie types with equal inputs share one
    table; the disk cache of tables is keyed on it)."""
    wr = config.wheel_rail
    return _caches.key(wr.model_dump(mode="json"), _caches.profile_stamp(wr.wheel_profile),
                       _caches.profile_stamp(wr.rail_profile), config.track.gauge, config.track.rail_cant,
                       config.bogie_types[bogie_name].wheel_radius)


def _track_solvers(tm):
    """(LU of the vertical track K, LU of the lateral one, largest track circular frequency)."""
    out = []
    omega = 0.0
    for d in ("vertical", "lateral"):
        M, Kt, _ = tm.matrices(d)
        out.append(lu_factor(Kt))
        omega = max(omega, math.sqrt(eigh(Kt, M, eigvals_only=True).max()))
    return out[0], out[1], omega


def _offsets(nk: int, nsl: int) -> tuple[int, int, int]:
    """(start of the vertical track, start of the lateral track, n_state): core.layout's state."""
    ov, nt, ns = _L.track_offsets(nk, nsl)
    return ov, ov + nt, ns


def _local_point_global(heading: float, cg_x: float, cg_h: float, r) -> np.ndarray:
    return np.array([cg_x + heading * r[0], heading * r[1], cg_h + r[2]])


_CB = tuple(dof_index("cb", m) for m in ("x", "y", "z", "roll", "pitch", "yaw"))


def _point_disp(u: np.ndarray, r) -> np.ndarray:
    """Local displacement of point r of the carbody for vehicle DOFs u (small rotations)."""
    x, y, z, al, be, ga = (u[i] for i in _CB)
    return np.array([x + be * r[2] - ga * r[1], y + ga * r[0] - al * r[2], z + al * r[1] - be * r[0]])


def _track_section_start(local_wheel_x: np.ndarray, heading: int, length: float, margin: float) -> float:
    """Local x of s = 0: the section extends in the direction the car will travel (global +x)."""
    if heading > 0:
        return float(local_wheel_x.min() - margin)
    return float(local_wheel_x.max() + margin - length)


class _ContactPart(NamedTuple):
    table_keys: list  #: key of each distinct table (_table_key)
    tables: list  #: ContactTables per distinct bogie type
    ws_table: np.ndarray  #: (nc, 4) table index of each wheelset
    wr_geometry: np.ndarray
    wr_grid: np.ndarray
    wr_params: np.ndarray


class _TrackPart(NamedTuple):
    tr_par: np.ndarray
    tr_Ys: np.ndarray
    tr_YsT: np.ndarray  #: tr_Ys transposed, contiguous
    tr_omega2: np.ndarray
    lu_v: object  #: LU of the vertical track stiffness (None for the rigid track)
    lu_l: object
    omega_track: float


class _CarsAtRest(NamedTuple):
    """The cars at rest on their track sections, before the scenario's attitude and speed."""

    heading: np.ndarray
    mass: np.ndarray
    free: np.ndarray
    K: np.ndarray
    C: np.ndarray
    g: np.ndarray  #: (nc, N_DOF) gravity on the vehicle DOFs
    u_ref: np.ndarray  #: (nc, N_DOF) vehicle displacements at rest
    x_rest: np.ndarray  #: (nc, ns) the state at rest (vehicle and track)
    ws_s: np.ndarray
    wheel_loads: np.ndarray
    vms: list  #: VehicleMatrices per car (cars of one type share one)


class _StopRows(NamedTuple):
    stop_G: np.ndarray  #: (nc, rows, 38)
    base: list  #: per car, per row: (compression clearance, extension clearance, spring stiffness or None)
    stop_e0: np.ndarray  #: the rows' elongation at u_ref
    stop_cols: np.ndarray
    stop_count: np.ndarray


class _StaticStart(NamedTuple):
    """The scenario's start: the moving trainset's attitude held by a preload, and its speed."""

    f_const: np.ndarray
    x0: np.ndarray
    v0: np.ndarray
    du_all: np.ndarray  #: (nc, N_DOF) attitude offsets held by the preload


class _InterfacePart(NamedTuple):
    if_cars: np.ndarray
    if_kind: np.ndarray
    if_r: np.ndarray
    if_p0: np.ndarray
    if_rest: np.ndarray
    cpl_par: np.ndarray
    ac_par: np.ndarray
    ce_par: np.ndarray
    ce_poly: np.ndarray
    ce_nv: np.ndarray
    dev_tab: np.ndarray
    dev_tab_n: np.ndarray
    dev_buf: np.ndarray
    dev_buf_n: np.ndarray
    cab_if: object
    mid_if: object
    heading_cpl: np.ndarray
    mid_cpl: np.ndarray
    own: tuple = ((), ())  #: (own couplers, own car-end pairs) for the stable-step estimate (_OwnDevices)
    obstacle_path: object = None  #: partner 'obstacle': the series envelope (devices.SeriesPath)


class _FixedPart(NamedTuple):
    """What a design search and a scenario's attitude, speed and gap leave unchanged: the contact
    tables, the track, the vehicles at rest, the stop rows and the stable-step elements that read
    no device value but the stops. Built once per distinct :func:`_fixed_key` and shared, read
    only, by the packs with that key: the one in-memory cache of the packer."""

    tm: object  #: the track model (model.track.TrackModel) under every car
    rigid: bool
    nk: int
    nsl: int
    contact: _ContactPart
    track: _TrackPart
    rest: _CarsAtRest
    stops: _StopRows
    veh_cols: tuple  #: nonzero_columns of the vehicles' K and C
    flange: float  #: nominal flange height of the wheel profile [m]
    elements: tuple  #: stepping.fixed_elements (before their steps)


def _fixed_key(config: Config) -> str:
    """The inputs of :class:`_FixedPart`: the vehicles, bogies, suspension and compositions, the
    track and the wheel-rail contact (with the profile files' stamps, so an edited file is seen),
    the stops, the end time (the track sections' length), and the two integration switches that
    make the track rigid. The test that a warm pack equals a cold one for changed device and
    scenario values (tests/model/test_pack_caches.py) checks that nothing else is read."""
    wr = config.wheel_rail
    return _caches.key(config.model_dump(mode="json", include={"car_types", "bogie_types", "suspension", "trainsets",
                                                              "track", "wheel_rail"}),
                       config.devices.stops.model_dump(mode="json"), config.scenario.end_time,
                       config.integration.fidelity, config.integration.longitudinal_only,
                       _caches.profile_stamp(wr.wheel_profile), _caches.profile_stamp(wr.rail_profile))


def _pack_fixed(config: Config) -> _FixedPart:
    tm = track_model(config)
    cars = train_layout(config, tm).cars  # their order, types and headings; their places are per pack
    rigid = config.integration.fidelity == "fast" or config.integration.longitudinal_only
    # fidelity "fast": the track is rigid, so its DOFs are left out of the state (no rail modes,
    # no sleepers): the loop then integrates the 38 vehicle DOFs per car only. longitudinal_only
    # too: it holds the track, and a held elastic rail stays bent under the wheels' start
    # positions, so a wheel rolling out of that bowl would be pressed ever harder into the rail
    # (the Hertz energy rose by 0.45 % of the initial kinetic energy over the paper run, work
    # that no force does); on a rigid rail the wheel loads stay the static ones
    nk, nsl = (0, 0) if rigid else (tm.n_modes, tm.n_sleepers)
    contact = _pack_contact(config, cars)
    track = _pack_track(tm, rigid)
    rest = _cars_at_rest(config, cars, tm, rigid, nk, nsl, contact, track)
    stops = _pack_stops(config, rest.vms, rest.u_ref)
    veh_cols = nonzero_columns((rest.K != 0.0) | (rest.C != 0.0))
    flange = float(wheel_profile(config.wheel_rail.wheel_profile).flange_height)
    elements = tuple(_stepping.fixed_elements(config, rest.vms, track.omega_track, contact.tables, rest.wheel_loads,
                                              stops.stop_G))
    _caches.mark_finite(*contact[3:], *track[:4], *rest[:10], stops.stop_G, stops.stop_e0, *stops[3:], *veh_cols)
    return _FixedPart(tm, rigid, nk, nsl, contact, track, rest, stops, veh_cols, flange, elements)


def pack(config: Config) -> tuple[Packed, PackInfo]:
    """Build the arrays and the static start of one design, stage by stage: the contact tables
    (:func:`_pack_contact`), the track (:func:`_pack_track`), the vehicles at rest
    (:func:`_cars_at_rest`) and the stop rows (:func:`_pack_stops`), those shared by the packs
    that change device and scenario values only (:func:`_pack_fixed`); the cars' places
    (:func:`crash_env.model.train.train_layout`), the scenario's attitude and speed
    (:func:`_static_start`), the interfaces (:func:`_pack_interfaces`) and the integration
    settings with the stable step (:func:`_pack_settings`)."""
    fx = _caches.cached(_caches.FIXED, _fixed_key(config), lambda: _pack_fixed(config), limit=_caches.FIXED_MAX)
    layout = train_layout(config, fx.tm)
    st = _static_start(config, layout.cars, fx)
    itf = _pack_interfaces(config, layout, st.x0, fx.rest.u_ref)
    return _pack_settings(config, fx, layout, st, itf)


def _pack_contact(config: Config, cars) -> _ContactPart:
    """Contact tables (paper Eq. 7-9: trace-line contact geometry, Hertz coefficients, Polach
    parameters), one per bogie type in use; bogie types with equal contact inputs share one. A
    table comes from the disk cache when one was built for the same inputs."""
    nc = len(cars)
    table_keys: list[str] = []
    tables = []
    ws_table = np.zeros((nc, 4), np.int64)
    by_bogie: dict = {}  # one lookup per bogie type, not per wheelset
    for c, car in enumerate(cars):
        ct = config.car_types[car.car_type]
        for j, bname in enumerate((ct.front_bogie, ct.front_bogie, ct.rear_bogie, ct.rear_bogie)):
            if bname not in by_bogie:
                key = _table_key(config, bname)
                by_bogie[bname] = key, (tables[table_keys.index(key)] if key in table_keys else
                                        _caches.tables_from_disk(key, lambda b=bname: build_contact_tables(config, b)))
            key, tab = by_bogie[bname]
            if key not in table_keys:
                table_keys.append(key)
                tables.append(tab)
            ws_table[c, j] = table_keys.index(key)
    # the stacked tables (the largest arrays of a pack) once per set of tables, as the tables themselves
    wr_geometry, wr_grid, wr_params = _caches.cached(
        _caches.TABLES, ("stacked", *table_keys),
        lambda: tuple(np.ascontiguousarray(np.stack([getattr(t, name) for t in tables]))
                      for name in ("geometry", "grid", "params")), _caches.TABLES_MAX)
    return _ContactPart(table_keys, tables, ws_table, wr_geometry, wr_grid, wr_params)


def _pack_track(tm, rigid: bool) -> _TrackPart:
    """The track's modal arrays (paper Eq. 4-6: rail modes, pads, sleepers, ground) and the
    factorised static stiffness; none of it for the rigid track of fidelity "fast"."""
    lu_v = lu_l = None
    tr_par = np.array([[tm.pad_k[d], tm.pad_c[d], tm.ground_k[d], tm.ground_c[d]] for d in ("vertical", "lateral")])
    if rigid:
        tr_Ys = np.zeros((0, 0))
        tr_YsT = np.zeros((0, 0))
        tr_omega2 = np.zeros((2, 0))
        omega_track = 0.0
    else:
        tr_Ys = np.ascontiguousarray(tm.mode_shapes(tm.sleeper_x))
        tr_YsT = np.ascontiguousarray(tr_Ys.T)
        tr_omega2 = np.stack([tm.modal_stiffness("vertical"), tm.modal_stiffness("lateral")])
        lu_v, lu_l, omega_track = _track_solvers(tm)
    return _TrackPart(tr_par, tr_Ys, tr_YsT, tr_omega2, lu_v, lu_l, omega_track)


def _solve_on_supports(Kbb: np.ndarray, f: np.ndarray) -> np.ndarray:
    """``Kbb u = f`` for a vehicle whose wheelsets are held at z = 0: Kbb is singular, the vehicle
    being free along x and y, in yaw and in roll about the line through the wheelset centres (no
    spring ties it to the ground). Static loads that are vertical (gravity, the supports' reaction)
    do no work on those four rigid modes, so the system is consistent; the solution taken is the one
    without rigid displacement (minimum norm), through the symmetric eigen-decomposition; a load
    along a mode without stiffness (a zero suspension stiffness) is refused. An LU
    solve of the singular matrix returned that answer or 'singular' depending on the BLAS kernel's
    rounding (machine-dependent); this does not."""
    w, V = np.linalg.eigh(0.5 * (Kbb + Kbb.T))
    # a mode 1e12 times softer than the stiffest is one without stiffness (the rigid modes sit at
    # rounding level, ~1e-16 of it); more than four of them where a suspension stiffness is zero
    rigid = np.abs(w) <= 1e-12 * np.abs(w).max()
    fr = V[:, rigid].T @ f
    if fr.size and np.abs(fr).max() > 1e-9 * np.abs(f).max():
        raise ValueError(f"the vehicle cannot rest on its wheelsets: the static load acts along {int(rigid.sum()) - 4} "
                         f"mode(s) without stiffness (a vertical suspension stiffness is zero)")
    Ve = V[:, ~rigid]
    return Ve @ ((Ve.T @ f) / w[~rigid])


def _car_at_rest(car, vm, g, tm, rigid: bool, nk: int, n_track: int, body, w_z, tabs, lu_v, lu_l):
    """One car at rest on its track section (paper Eq. 1-8): (wheel loads (4,), wheelset
    positions along the section (4,), vertical and lateral track state, vehicle displacements
    u (N_DOF,)). 1. the wheel loads with the wheelset z held at 0 (every other DOF free); 2. the
    rail deflection under them; 3. the Hertz approach carrying them; the contact also pushes the
    rails apart laterally: two passes settle the lateral rail deflection and the approach
    together (the track is linear, the contact nearly so)."""
    Kbb = vm.K[np.ix_(body, body)]
    ub = _solve_on_supports(Kbb, g[body])
    u = np.zeros(N_DOF)
    u[body] = ub
    reaction = vm.K @ u - g  # force the supports must supply
    loads = reaction[w_z]
    geo_x = np.array([vm.geometry.body_positions[f"w{j}"][0] for j in range(1, 5)])
    start = _track_section_start(geo_x, car.heading, tm.length, tm.margin)
    ws_s = geo_x - start
    Yw = tm.mode_shapes(ws_s)[:, :nk]  # (4, nk)
    fv = np.zeros(n_track)
    fv[:nk] = Yw.T @ (-0.5 * loads)
    fv[nk:2 * nk] = Yw.T @ (-0.5 * loads)
    q = np.zeros(n_track) if rigid else lu_solve(lu_v, fv)
    ql = np.zeros(n_track)
    rail_z = Yw @ q[:nk]
    rail_y = np.zeros(4)
    for _ in range(1 if rigid else 2):
        uw = np.array([static_wheelset_z(tabs[j], loads[j], rail_z[j], rail_y[j]) for j in range(4)])
        fy_left = np.array([contact_at_rest(tabs[j], uw[j], rail_z[j], rail_y[j])[_wr.O_RAIL_FY_L] for j in range(4)])
        if rigid:
            break
        fl = np.zeros(n_track)
        fl[:nk] = Yw.T @ fy_left
        fl[nk:2 * nk] = Yw.T @ (-fy_left)
        ql = lu_solve(lu_l, fl)
        rail_y = Yw @ ql[:nk]
    u = np.zeros(N_DOF)
    u[w_z] = uw
    u[body] = _solve_on_supports(Kbb, g[body] - vm.K[np.ix_(body, w_z)] @ uw)
    return loads, ws_s, q, ql, u


def _cars_at_rest(config: Config, cars, tm, rigid: bool, nk: int, nsl: int, contact: _ContactPart,
                  track: _TrackPart) -> _CarsAtRest:
    """Vehicle matrices (paper Eq. 1-3) and the cars at rest: wheel loads with the wheelsets held,
    the rail deflection under them (Eq. 4-6), the Hertz approach carrying them (Eq. 7-8). Cars
    of one type share their matrices; cars of one type, heading and tables their rest state."""
    ov, ol, ns = _offsets(nk, nsl)
    nc = len(cars)
    tables, ws_table = contact.tables, contact.ws_table
    n_track = 2 * nk + nsl
    heading = np.array([float(c.heading) for c in cars])
    mass = np.ones((nc, ns))
    free = np.ones((nc, ns))
    K = np.zeros((nc, N_DOF, N_DOF))
    C = np.zeros((nc, N_DOF, N_DOF))
    g_all = np.zeros((nc, N_DOF))
    u_ref = np.zeros((nc, N_DOF))
    x_rest = np.zeros((nc, ns))
    ws_s = np.zeros((nc, 4))
    wheel_loads = np.zeros((nc, 4))
    vms = []
    by_type: dict = {}
    by_rest: dict = {}
    w_z = [dof_index(f"w{j}", "z") for j in range(1, 5)]
    body = [i for i in range(N_DOF) if i not in w_z]
    for c, car in enumerate(cars):
        if car.car_type not in by_type:
            by_type[car.car_type] = vehicle_matrices(config, car.car_type)
        vm = by_type[car.car_type]
        vms.append(vm)
        K[c], C[c] = vm.K, vm.C
        m = np.diag(vm.M).copy()
        mass[c, :N_DOF] = m
        mass[c, ov + 2 * nk: ol] = tm.sleeper_mass
        mass[c, ol + 2 * nk:] = tm.sleeper_mass
        g = g_all[c]
        for b in ("cb", "bg1", "bg2", "w1", "w2", "w3", "w4"):
            g[dof_index(b, "z")] = -m[dof_index(b, "z")] * GRAVITY
        tabs = tuple(int(ws_table[c, j]) for j in range(4))
        rkey = (car.car_type, car.heading, tabs)
        if rkey not in by_rest:
            by_rest[rkey] = _car_at_rest(car, vm, g, tm, rigid, nk, n_track, body, w_z, [tables[t] for t in tabs],
                                         track.lu_v, track.lu_l)
        wheel_loads[c], ws_s[c], x_rest[c, ov:ol], x_rest[c, ol:], u_ref[c] = by_rest[rkey]
        x_rest[c, :N_DOF] = u_ref[c]
        if rigid:
            free[c, N_DOF:] = 0.0
        if config.integration.longitudinal_only:
            free[c] = 0.0
            for b in ("cb", "bg1", "bg2", "w1", "w2", "w3", "w4"):
                free[c, dof_index(b, "x")] = 1.0
        if car.side == "standing" and config.trainsets.standing.partner == "rigid_wall":
            free[c] = 0.0  # a rigid wall's stand-in: every DOF held, its track too (docs/model.md 8b)
        if car.side == "standing" and config.trainsets.standing.partner == "obstacle":
            # an obstacle off the rails: one mass free in x, its stand-in's running gear and track held
            # and its suspension not acting on it (docs/model.md 8b)
            free[c] = 0.0
            free[c, dof_index("cb", "x")] = 1.0
            mass[c, dof_index("cb", "x")] = config.trainsets.standing.obstacle.mass
            K[c] = 0.0
            C[c] = 0.0
    return _CarsAtRest(heading, mass, free, K, C, g_all, u_ref, x_rest, ws_s, wheel_loads, vms)


def _static_start(config: Config, cars, fx: _FixedPart) -> _StaticStart:
    """The scenario on the cars at rest: the attitude offsets of the moving trainset held by a
    preload, and the initial velocities."""
    rest = fx.rest
    nc = len(cars)
    f_const = np.zeros((nc, N_DOF))
    x0 = rest.x_rest.copy()
    v0 = np.zeros_like(x0)
    du_all = np.zeros((nc, N_DOF))
    sc = config.scenario
    for c, car in enumerate(cars):
        # attitude offsets of the moving trainset's carbodies, held by a preload. The raise lifts
        # every moving carbody over its bogies. Pitch (about global y, + lowers the end facing the
        # travel direction) and yaw (about z, + turns that end left) by scenario.attitude: "lead"
        # turns the lead carbody about its own CG; "carbody" every carbody about its own CG;
        # "trainset" the whole trainset as one rigid body about the lead carbody's CG, so a
        # following carbody also moves by (0, pitch, yaw) x (its CG - the lead's), small angles:
        # global dx = pitch dz_cg, dy = yaw dx_cg, dz = -pitch dx_cg (dx_cg < 0 behind the lead).
        du = du_all[c]
        if car.side == "moving":
            du[dof_index("cb", "z")] = sc.carbody_raise
            if sc.attitude != "lead" or car.index == 0:
                du[dof_index("cb", "pitch")] = car.heading * sc.carbody_pitch
                du[dof_index("cb", "yaw")] = sc.carbody_yaw
            if sc.attitude == "trainset" and car.index > 0 and (sc.carbody_pitch != 0.0 or sc.carbody_yaw != 0.0):
                lead = next(k for k in cars if k.side == "moving" and k.index == 0)
                dx_cg = car.cg_x - lead.cg_x
                dz_cg = (config.car_types[car.car_type].carbody_cg_height
                         - config.car_types[lead.car_type].carbody_cg_height)
                du[dof_index("cb", "x")] = car.heading * sc.carbody_pitch * dz_cg
                du[dof_index("cb", "y")] = car.heading * sc.carbody_yaw * dx_cg
                du[dof_index("cb", "z")] -= sc.carbody_pitch * dx_cg
        f_const[c] = rest.g[c] + rest.vms[c].K @ du
        x0[c, :N_DOF] = rest.u_ref[c] + du
        if car.side == "moving":
            for b in ("cb", "bg1", "bg2", "w1", "w2", "w3", "w4"):
                v0[c, dof_index(b, "x")] = car.heading * sc.impact_speed
    return _StaticStart(f_const, x0, v0, du_all)


def _pack_stops(config: Config, vms, u_ref: np.ndarray) -> _StopRows:
    """Stop rows (paper Eq. 23): G (nc, rows, 38), the rows' clearances and springs, their
    elongation at u_ref, and G's nonzero columns and their counts (see nonzero_columns)."""
    stops = config.devices.stops
    # stops: secondary lateral (per bogie), secondary vertical (per spring), primary vertical (per
    # spring). Vertical rows carry a bump stop (compression), a lifting stop (extension) and the
    # push-only spring of the row: an air spring or a seated coil spring carries no tension, so
    # beyond its static deflection (slack) its linear force is cancelled in the loop.
    stop_G, base = [], []
    for c, vm in enumerate(vms):
        rows = []
        names = {e.name: i for i, e in enumerate(vm.elements)}
        for bg in ("bg1", "bg2"):
            rows.append((0.5 * (vm.G[names[f"secondary {bg} left y"]] + vm.G[names[f"secondary {bg} right y"]]),
                         stops.secondary_lateral_clearance, stops.secondary_lateral_clearance, None))
            for side in ("left", "right"):
                rows.append((vm.G[names[f"secondary {bg} {side} z"]], stops.secondary_vertical_clearance,
                             stops.secondary_vertical_extension_clearance, vm.elements[names[f"secondary {bg} {side} z"]]))
        for w in range(1, 5):
            for side in ("left", "right"):
                rows.append((vm.G[names[f"primary w{w} {side} z"]], stops.primary_vertical_clearance,
                             stops.primary_vertical_extension_clearance, vm.elements[names[f"primary w{w} {side} z"]]))
        stop_G.append(np.array([r[0] for r in rows]))
        base.append([(cc, ce, 0.0 if el is None else el.stiffness) for _, cc, ce, el in rows])
    stop_G = np.ascontiguousarray(np.stack(stop_G))
    stop_e0 = np.einsum("csd,cd->cs", stop_G, u_ref)
    return _StopRows(stop_G, base, stop_e0, *nonzero_columns(stop_G != 0.0))


def _stop_par(fx: _FixedPart, du_all: np.ndarray) -> np.ndarray:
    """(nc, rows, 4): each row's clearances and spring, and where the spring goes slack: the
    row's elongation is measured from u_ref; the spring goes slack where its own compression
    G (x - du) (zero force, with the attitude preload) reaches zero."""
    stop_G, u_ref = fx.stops.stop_G, fx.rest.u_ref
    par = [[(cc, ce, k, float(stop_G[c, r] @ du_all[c] - stop_G[c, r] @ u_ref[c]))
            for r, (cc, ce, k) in enumerate(fx.stops.base[c])] for c in range(stop_G.shape[0])]
    return np.ascontiguousarray(np.array(par, dtype=float))


#: a rigid wall's side of the heading coupler pair: this many times the coupler's stiffest stage
#: [assumption: a wall's compliance below 0.1 % of the coupler's; 1e2-1e4 give the same run to
#: the coupler's own compliance, a larger ratio only costs bisection range]
_WALL_STIFFNESS_RATIO = 1e3
#: half the extent of the wall's plane beyond the end's section [m] (larger than any offset a run
#: survives: the overlap is the end's whole section, the anti-climber plate never leaves it)
_WALL_EXTENT = 1e3


def _wall(config: Config) -> bool:
    """The standing side meets the moving unit with a rigid plane: a rigid wall, or a wagon's
    headstock (docs/model.md 8b)."""
    return config.trainsets.standing.partner in ("rigid_wall", "wagon")


def _obstacle(config: Config) -> bool:
    return config.trainsets.standing.partner == "obstacle"


def _obstacle_face(ob) -> np.ndarray:
    """(4, 2) CCW rectangle of an obstacle's face (y, z) [m]: its width about its lateral offset,
    from its lower to its upper edge above the rail."""
    y0, y1 = ob.lateral_offset - 0.5 * ob.width, ob.lateral_offset + 0.5 * ob.width
    return np.array([[y0, ob.face_bottom], [y1, ob.face_bottom], [y1, ob.face_top], [y0, ob.face_top]])


def obstacle_series(config: Config, zone, ce) -> tuple[_devices.SeriesPath, float, float]:
    """The moving unit's cab crush zone ``zone`` (one end, its sections aligned: Eq. 10 at the
    impact speed, or its own curve) in series with the obstacle's curve (docs/model.md 8b): the
    pair's envelope and the cab's share (:func:`crash_env.model.devices.series_path`), and the
    pair's elastic slope (the cab's K_el and the obstacle's unloading stiffness in series), and the
    cab's K_el."""
    ob = config.trainsets.standing.obstacle
    p = ce.params
    area = float(p[_dev.EP_AREF])
    cy, cz = (float(v) for v in _ends._geo.polygon_centroid(ce.section, ce.section.shape[0])[1:])
    tau = _ends.shape_coefficient(ce.section, (cy, cz))
    r = _dev.velocity_ratio(max(config.scenario.impact_speed, 1e-9))
    lam = p[_dev.EP_LAMBDA_STATIC] * _dev.xi_lambda_velocity(r)
    nu = p[_dev.EP_NU]
    k_cab = float(lam * p[_dev.EP_GAMMA] * math.pi * p[_dev.EP_E] / (2.0 * (1.0 - nu * nu)) * area / tau)
    if zone.curve is not None:
        f_cab = _devices._piecewise(zone.curve, hold=False)
        k_cab = max(k_cab, _devices.steepest_slope(zone.curve))
        reach = zone.curve[-1][0]
    else:
        eta = min(p[_dev.EP_ETA_STATIC] * _dev.xi_eta_velocity(r), p[_dev.EP_ETA_MAX])
        f_cab = _eq10_envelope(k_cab, float(p[_dev.EP_PMAX]), float(eta), float(p[_dev.EP_LTR]), zone.length,
                               zone.survival_stiffness)
        reach = zone.length
    f_ob = _devices._piecewise(ob.curve, hold=True)
    k_ob = ob.unloading_stiffness
    path = _devices.series_path(f_cab, k_cab, f_ob, k_ob, reach + ob.curve[-1][0] + _OBSTACLE_REACH, step=2e-3)
    return path, k_cab * k_ob / (k_cab + k_ob), k_cab


def _eq10_envelope(k, ppk, eta, ltr, zone, ks):
    """One end's Eq. 10 envelope F(x) (core.devices._car_end_envelope, in Python)."""
    xt1 = ppk / k

    def f(x: float) -> float:
        if x <= 0.0:
            return 0.0
        fs = ks * (x - zone) if x > zone else 0.0
        if x <= xt1:
            return k * x + fs
        if x <= xt1 + ltr:
            sv = (x - xt1) / ltr
            return ppk - (1.0 - eta) * ppk * sv * sv * (3.0 - 2.0 * sv) + fs
        return eta * ppk + fs
    return f


#: how far past the two members' tabulated reaches the series envelope is traced [m] (beyond it the
#: last force is held: the obstacle's last force [assumption], below the cab's survival rise)
_OBSTACLE_REACH = 1.0


def _wall_section(sec: np.ndarray) -> np.ndarray:
    """(4, 2) CCW rectangle of a rigid wall's plane around an end's section ``sec`` (y, z)."""
    y0, z0 = sec[:, 0].min() - _WALL_EXTENT, max(sec[:, 1].min() - _WALL_EXTENT, 0.0)
    y1, z1 = sec[:, 0].max() + _WALL_EXTENT, sec[:, 1].max() + _WALL_EXTENT
    return np.array([[y0, z0], [y1, z0], [y1, z1], [y0, z1]])


def _pack_interfaces(config: Config, layout, x0: np.ndarray, u_ref: np.ndarray) -> _InterfacePart:
    """Interfaces between cars: couplers as bars between set-back pivots (paper Eq. 21), the
    heading anti-climbers (Eq. 22), the car ends (Eq. 10-20): points, rest lengths and angles at
    the static start, and the device parameters. Each end brings its own devices
    (:func:`crash_env.model.train.interface_devices`); an end that gives none of its own brings
    the defaults of ``devices`` and ``car_ends``, whose packed arrays are built once."""
    cars = layout.cars
    dev = config.devices
    ni = len(layout.interfaces)
    if_cars = np.zeros((ni, 2), np.int64)
    if_kind = np.zeros(ni, np.int64)
    if_r = np.zeros((ni, 3, 2, 3))
    if_p0 = np.zeros((ni, 3, 2, 3))
    if_rest = np.zeros((ni, _L.IF_NREST))
    cpl_par = np.zeros((ni, 2, _dev.COUPLER_NPARAM))
    ac_par = np.zeros((ni, _dev.ANTI_CLIMBER_NPARAM))
    ce_par = np.zeros((ni, _dev.CAR_END_NPARAM))
    ce_poly = np.zeros((ni, 2, _MAX_POLY, 2))
    ce_nv = np.zeros((ni, 2), np.int64)
    dev_tab = np.zeros((ni, _L.N_TAB_SLOTS, _dev.TAB_SIZE))
    dev_tab_n = np.zeros((ni, _L.N_TAB_SLOTS), np.int64)
    dev_buf = np.zeros((ni, 2, _dev.TAB_SIZE))
    dev_buf_n = np.zeros((ni, 2), np.int64)
    cab_if = _ends.car_end_interface(config.car_ends, "cab")
    mid_if = _ends.car_end_interface(config.car_ends, "intermediate")
    heading_cpl = _devices.coupler_params(dev.heading_coupler)
    mid_cpl = _devices.coupler_params(dev.intermediate_coupler)
    own = _OwnDevices(config, heading_cpl, mid_cpl, cab_if, mid_if)
    p_now = np.zeros((ni, 3, 2, 3))
    obstacle_path = None
    imperfection = np.random.default_rng(dev.intermediate_coupler.instability.imperfection_seed)
    for k, itf in enumerate(layout.interfaces):
        wall = itf.kind == "heading" and _wall(config)
        obstacle = itf.kind == "heading" and _obstacle(config)
        buffers = config.trainsets.standing.buffers
        if_cars[k] = (itf.car_a, itf.car_b)
        if_kind[k] = 0 if itf.kind == "heading" else 1
        ends = _interface_devices(config, layout, k)
        ce = own.car_end(itf.kind, ends[0].crush_zone, ends[1].crush_zone)
        sec = ce.section
        sec_cz = float(_ends._geo.polygon_centroid(sec, sec.shape[0])[2])
        for e, (ci, end) in enumerate(((itf.car_a, itf.end_a), (itf.car_b, itf.end_b))):
            car = cars[ci]
            ct = config.car_types[car.car_type]
            cpl = ends[e].coupler
            xe = ct.front_end.distance if end == "front" else -ct.rear_end.distance
            xp = xe - math.copysign(cpl.pivot_setback, xe)  # the coupler's pivot, behind the end plane
            h_cg = ct.carbody_cg_height
            # the interface points in the order PT_COUPLER, PT_ANTI_CLIMBER, PT_END
            xf = xe  # where the end's faces (anti-climber, crush zone) stand
            h_ac = ends[e].anti_climber.height
            if wall and e == 1:
                h_ac = ends[0].anti_climber.height  # a plane: no vertical offset to the unit's face at t = 0
                if buffers is None:  # a rigid wall: one plane, where its coupler head stands
                    xf = xe + math.copysign(cpl.length, xe)
            if obstacle and e == 1:  # the obstacle's face: the initial gap ahead of the unit's end plane
                h_ac = ends[0].anti_climber.height
                xf = (p_now[k, _L.PT_END, 0, 0] + config.scenario.initial_gap - car.cg_x) / car.heading
            pts = ((xp, 0.0, cpl.height - h_cg), (xf, 0.0, h_ac - h_cg), (xf, 0.0, sec_cz - h_cg))
            for kind, r in enumerate(pts):
                if_r[k, kind, e] = r
                if_p0[k, kind, e] = _local_point_global(car.heading, car.cg_x, h_cg, r)
                d = _point_disp(x0[ci, :N_DOF] - u_ref[ci], r)
                p_now[k, kind, e] = if_p0[k, kind, e] + np.array([car.heading * d[0], car.heading * d[1], d[2]])
            ce_poly[k, e, : sec.shape[0]] = sec
            ce_nv[k, e] = sec.shape[0]
        dist = float(np.linalg.norm(p_now[k, _L.PT_COUPLER, 1] - p_now[k, _L.PT_COUPLER, 0]))
        if itf.kind == "heading":
            if_rest[k, _L.R_COUPLER] = dist - config.scenario.initial_gap
            cpl_par[k, 0] = own.coupler(ends[0].coupler, heading=True)
            cpl_par[k, 1] = own.coupler(ends[1].coupler, heading=True)
            d_face = float(p_now[k, _L.PT_ANTI_CLIMBER, 1, 0] - p_now[k, _L.PT_ANTI_CLIMBER, 0, 0])
            if_rest[k, _L.R_AC_FACES] = d_face
            ac_a, ac_b = ends[0].anti_climber, ends[1].anti_climber
            same = ac_a is ac_b
            if wall:  # a rigid plane (wall, wagon headstock): its face is the plane itself; a wagon's
                gap = d_face - ac_a.protrusion  # buffer heads stand their stroke ahead of it
                if buffers is not None:
                    gap -= buffers.stroke
            else:
                gap = d_face - (2.0 * ac_a.protrusion if same else ac_a.protrusion + ac_b.protrusion)
            if obstacle:  # the unit's anti-climber does not meet the obstacle [assumption]: out of reach
                gap = _WALL_EXTENT
            if gap < 0:
                raise ValueError(f"anti-climber faces overlap at t = 0 (gap {gap:.3f} m)")
            ac = _devices.anti_climber_params(ac_a, gap)
            if wall:  # one anti-climber on a rigid flat plane: its own stiffness and stroke, no teeth to
                ac[_dev.AP_KI] = 0.0  # interlock with, a plane that no vertical offset leaves (a wagon's
                if buffers is None:  # buffer heads: its own plate's height is the window)
                    ac[_dev.AP_H] = _WALL_EXTENT
            elif same:
                ac[_dev.AP_KA] *= 0.5  # two equal anti-climbers in series: half the stiffness,
                ac[_dev.AP_DS] *= 2.0  # twice the stroke at the same steady force
            else:  # in series at one steady force (Config's rule): stiffnesses in series, strokes added
                ka, kb = ac_a.contact_stiffness, ac_b.contact_stiffness
                ac[_dev.AP_KA] = ka * kb / (ka + kb)
                ac[_dev.AP_DS] = ac_a.stroke + ac_b.stroke
            ac_par[k] = ac
            # tabulated laws (docs/model.md 6a): each end's tube curve; the pair of anti-climbers in
            # series (Config's rule: one curve for both, so twice its stroke at the same force)
            for slot, end_dev in ((_L.TB_CPL_A, ends[0]), (_L.TB_CPL_B, ends[1])):
                dev_tab[k, slot], dev_tab_n[k, slot] = _devices.curve_table(end_dev.coupler.collapse_tube.curve)
            for e in (0, 1):  # each end's buffer curve (the same layout, a separate array: dev_tab keeps its shape)
                dev_buf[k, e], dev_buf_n[k, e] = _devices.buffer_table(ends[e].coupler)
            dev_tab[k, _L.TB_AC], dev_tab_n[k, _L.TB_AC] = _devices.curve_table(ac_a.curve, 1.0 if wall else 2.0)
            if buffers is not None:  # a wagon: its side buffers in series with the unit's anti-climber
                curve = _devices.buffers_in_series(ac_a, buffers)
                dev_tab[k, _L.TB_AC], dev_tab_n[k, _L.TB_AC] = _devices.curve_table(curve)
                ac_par[k, _dev.AP_KA] = _devices.steepest_slope(curve)  # unloading: the series pair's elastic slope
            if wall or obstacle:  # the wall's side of the coupler pair: a linear spring far stiffer than the coupler
                cpl_par[k, 1] = _devices.rigid_coupler_params(cpl_par[k, 0], _WALL_STIFFNESS_RATIO)
                dev_tab_n[k, _L.TB_CPL_B] = 0
                dev_buf_n[k, 1] = 0
            if obstacle:  # the unit's coupler does not meet the obstacle [assumption, as the secondary
                # source's "coupler omitted"]: the pair is packed pressed far past its travel, so it shears
                # off at the first evaluation, before any step, doing no work and storing nothing
                if_rest[k, _L.R_COUPLER] = dist + _WALL_EXTENT
        else:
            if_rest[k, _L.R_COUPLER] = dist
            cpl_par[k, 0] = own.coupler(ends[0].coupler, heading=False)  # one device (Config's rule: equal ends)
            cpl_par[k, 0, _dev.CP_BIMP] = float(imperfection.choice((-1.0, 1.0)))
            cpl_par[k, 1] = cpl_par[k, 0]
            tube, nt = _devices.curve_table(ends[0].coupler.collapse_tube.curve)  # one device, as above
            dev_tab[k, _L.TB_CPL_A] = dev_tab[k, _L.TB_CPL_B] = tube
            dev_tab_n[k, _L.TB_CPL_A] = dev_tab_n[k, _L.TB_CPL_B] = nt
            buf, nb = _devices.buffer_table(ends[0].coupler)
            dev_buf[k, 0] = dev_buf[k, 1] = buf
            dev_buf_n[k, 0] = dev_buf_n[k, 1] = nb
        # the bar's angles against both carbodies at t = 0 (the swing springs start unloaded)
        dbar = p_now[k, _L.PT_COUPLER, 1] - p_now[k, _L.PT_COUPLER, 0]
        th_bar = math.atan2(dbar[2], dbar[0])
        ph_bar = math.atan2(dbar[1], dbar[0])
        ia, ib = itf.car_a, itf.car_b
        pitch, yaw = dof_index("cb", "pitch"), dof_index("cb", "yaw")
        if_rest[k, _L.R_BAR_ANGLES:_L.R_BAR_ANGLES + 4] = (th_bar + cars[ia].heading * x0[ia, pitch],
                                                         th_bar + cars[ib].heading * x0[ib, pitch],
                                                         ph_bar - x0[ia, yaw], ph_bar - x0[ib, yaw])
        if_rest[k, _L.R_END_GAP] = float(p_now[k, _L.PT_END, 1, 0] - p_now[k, _L.PT_END, 0, 0])
        if_rest[k, _L.R_END_HEIGHT] = sec_cz  # height of the end points: the car-end force acts at the overlap's centroid
        ce_par[k] = ce.params
        # two ends in series (Config's rule: the two ends of an interface share their curve)
        dev_tab[k, _L.TB_END], dev_tab_n[k, _L.TB_END] = _devices.curve_table(ends[0].crush_zone.curve,
                                                                              1.0 if wall else 2.0)
        masses = [config.car_types[cars[ci].car_type].carbody.mass for ci in (itf.car_a, itf.car_b)]
        ce_par[k, _dev.EP_DAMP] = _ends.contact_damping(config.car_ends.contact_damping_ratio, *masses)
        if wall:  # one crush zone against a rigid plane larger than any section: the end's own zone
            zone = ends[0].crush_zone  # and survival stiffness, the overlap the end's whole section
            ce_par[k, _dev.EP_ZONE] = zone.length
            ce_par[k, _dev.EP_KSURV] = zone.survival_stiffness
            if config.trainsets.standing.partner == "rigid_wall":  # m_red = m_a: the wall does not move
                ce_par[k, _dev.EP_DAMP] = 2.0 * config.car_ends.contact_damping_ratio * math.sqrt(masses[0])
            ce_poly[k, 1, :4] = _wall_section(sec)
            ce_nv[k, 1] = 4
        if obstacle:  # the obstacle's law in series with the unit's cab zone, on the face's overlap
            path, k_pair, k_cab = obstacle_series(config, ends[0].crush_zone, ce)
            dev_tab[k, _L.TB_END], dev_tab_n[k, _L.TB_END] = _devices.curve_table(path.curve)
            # Eq. 10's K_el (aligned, at the impact speed) brought to the pair's elastic slope
            ce_par[k, _dev.EP_LAMBDA_STATIC] *= k_pair / k_cab
            zone = ends[0].crush_zone
            ce_par[k, _dev.EP_ZONE] = zone.length
            ce_par[k, _dev.EP_KSURV] = zone.survival_stiffness
            ce_par[k, _dev.EP_DAMP] = _ends.contact_damping(config.car_ends.contact_damping_ratio, masses[0],
                                                            config.trainsets.standing.obstacle.mass)
            ce_poly[k, 1, :4] = _obstacle_face(config.trainsets.standing.obstacle)
            ce_nv[k, 1] = 4
            obstacle_path = path
    return _InterfacePart(if_cars, if_kind, if_r, if_p0, if_rest, cpl_par, ac_par, ce_par, ce_poly, ce_nv,
                          dev_tab, dev_tab_n, dev_buf, dev_buf_n, cab_if, mid_if, heading_cpl, mid_cpl, own.extra_elements(), obstacle_path)


def _own_anti_climbers(config: Config, layout) -> list:
    """The heading interface's anti-climbers that its car ends bring of their own."""
    k = next(k for k, itf in enumerate(layout.interfaces) if itf.kind == "heading")
    return [ac for ac in (d.anti_climber for d in _interface_devices(config, layout, k))
            if ac is not config.devices.anti_climber]


class _OwnDevices:
    """The packed arrays of the devices that car ends bring of their own, one per distinct block
    (the defaults' arrays for the defaults), and what the stable-step estimate must add for them."""

    def __init__(self, config: Config, heading_cpl, mid_cpl, cab_if, mid_if):
        self.config = config
        self.cpl = {id(config.devices.heading_coupler): heading_cpl, id(config.devices.intermediate_coupler): mid_cpl}
        self.ce = {("heading", id(config.car_ends.cab), id(config.car_ends.cab)): cab_if,
                   ("intermediate", id(config.car_ends.intermediate), id(config.car_ends.intermediate)): mid_if}
        self.own_couplers: list = []  #: (name, params, Coupler) of the ends' own couplers
        self.own_anti_climbers: dict = {}
        self.own_ends: list = []  #: (name, params, section) of the interfaces with own crush zones

    def coupler(self, cpl, heading: bool) -> np.ndarray:
        if id(cpl) not in self.cpl:
            self.cpl[id(cpl)] = _devices.coupler_params(cpl)
            kind = "heading" if heading else "intermediate"
            self.own_couplers.append((f"{kind} coupler (a car end's own)", self.cpl[id(cpl)], cpl))
        return self.cpl[id(cpl)]

    def car_end(self, kind: str, zone_a, zone_b) -> _ends.CarEndInterface:
        key = (kind, id(zone_a), id(zone_b))
        if key not in self.ce:
            self.ce[key] = _ends.car_end_interface(self.config.car_ends, "cab" if kind == "heading" else "intermediate",
                                                   zone_a, zone_b)
            self.own_ends.append((f"{kind} (car ends' own zones)", self.ce[key].params, self.ce[key].section))
        return self.ce[key]

    def extra_elements(self) -> tuple:
        return tuple(self.own_couplers), tuple(self.own_ends)


def _pack_settings(config: Config, fx: _FixedPart, layout, st: _StaticStart,
                   itf: _InterfacePart) -> tuple[Packed, PackInfo]:
    """Integration settings (Zhai's psi and phi, docs/model.md 9) with the stable step of the
    stiffest element present (fidelity "fast": its own step and the regularisation speeds it
    needs, :func:`crash_env.model.stepping.fast_settings`), the settings vector, and the Packed
    arrays with their PackInfo."""
    integ = config.integration
    rigid, nk, nsl, contact, track, rest = fx.rigid, fx.nk, fx.nsl, fx.contact, fx.track, fx.rest
    tm = layout.track
    cars = layout.cars
    ov, ol, ns = _offsets(nk, nsl)
    dt = integ.time_step
    wr_params, ce_par = contact.wr_params, itf.ce_par
    stops = config.devices.stops
    raw = list(fx.elements) + _stepping.design_elements(
        config, rest.vms, itf.heading_cpl, itf.mid_cpl,
        (("cab", itf.cab_if.params, itf.cab_if.section), ("intermediate", itf.mid_if.params, itf.mid_if.section)),
        own=itf.own, anti_climbers=tuple(_own_anti_climbers(config, layout)))
    elements = _stepping.with_steps(raw, integ.psi, integ.phi)
    regularisation = {}
    if integ.fidelity == "fast":
        dt, elements, regularisation, wr_params, ce_par = _stepping.fast_settings(config, elements, wr_params, ce_par)
    # the refusal bound: every element, the regularised ones at their speeds (in "fast" the raised
    # ones); info.step_elements lists them all
    h_stable = min(e.step for e in elements)
    stiffest = min(elements, key=lambda e: e.step).name
    n_steps = int(math.ceil(config.scenario.end_time / dt - 1e-9))
    out_every = max(1, int(round(1.0 / (integ.output_rate * dt))))
    ke0 = 0.5 * float(np.sum(rest.mass * st.v0 * st.v0))
    flange = fx.flange
    sim = np.zeros(_L.SIM_N)
    sim[_L.S_DT] = dt
    sim[_L.S_PSI] = integ.psi
    sim[_L.S_PHI] = integ.phi
    sim[_L.S_METHOD] = 0.0 if integ.method == "zhai" else 1.0
    sim[_L.S_N_STEPS] = n_steps
    sim[_L.S_OUT_EVERY] = out_every
    sim[_L.S_EARLY_STOP] = 1.0 if integ.early_stop else 0.0
    sim[_L.S_QUIET_TIME] = integ.quiet_time
    sim[_L.S_KE0] = ke0
    sim[_L.S_ACC_WINDOW] = max(1, int(round(config.tcss.acceleration_window / dt)))
    sim[_L.S_FLANGE] = float(flange) * config.verdicts.derailment_lift_fraction
    sim[_L.S_RIGID_TRACK] = 1.0 if rigid else 0.0
    # a margin over the initial kinetic energy plus all that gravity can release before a falling
    # body trips the runaway check (the x DOFs carry every body's mass)
    sim[_L.S_KE_CAP] = (DIVERGED_ENERGY * ke0
                        + GRAVITY * RUNAWAY_DISPLACEMENT * float(np.sum(rest.mass[:, _L.DOF_X:_L.DOF_Y])))
    if _obstacle(config) and config.trainsets.standing.obstacle.road_friction > 0.0:
        ob = config.trainsets.standing.obstacle
        sim[_L.S_ROAD_F] = ob.road_friction * ob.mass * GRAVITY
        sim[_L.S_ROAD_CAR] = float(next(i for i, c in enumerate(cars) if c.side == "standing"))
        sim[_L.S_ROAD_VREG] = ob.friction_regularisation_speed
    veh_cols, veh_ncols = fx.veh_cols
    packed = Packed(
        heading=rest.heading, mass=rest.mass, free=rest.free, K=rest.K, C=rest.C, veh_cols=veh_cols,
        veh_ncols=veh_ncols, f_const=st.f_const, u_ref=rest.u_ref, ws_s=rest.ws_s, ws_table=contact.ws_table,
        wr_geometry=contact.wr_geometry, wr_grid=contact.wr_grid, wr_params=wr_params,
        tr_Ys=track.tr_Ys, tr_YsT=track.tr_YsT, tr_omega2=track.tr_omega2, tr_par=track.tr_par,
        tr_len=float(tm.length), tr_amp=float(math.sqrt(2.0 / (tm.rail_mass * tm.length))),
        stop_G=fx.stops.stop_G, stop_cols=fx.stops.stop_cols, stop_ncols=fx.stops.stop_count,
        stop_e0=fx.stops.stop_e0, stop_par=_stop_par(fx, st.du_all), stop_k=float(stops.stiffness),
        if_cars=itf.if_cars, if_kind=itf.if_kind, if_r=itf.if_r, if_p0=itf.if_p0, if_rest=itf.if_rest,
        cpl_par=itf.cpl_par, ac_par=itf.ac_par, ce_par=ce_par, ce_poly=itf.ce_poly, ce_nv=itf.ce_nv,
        dev_tab=itf.dev_tab, dev_tab_n=itf.dev_tab_n, dev_buf=itf.dev_buf, dev_buf_n=itf.dev_buf_n, sim=sim,
    )
    info = PackInfo(
        layout=layout,
        car_names=tuple(f"{c.side} {c.name}" for c in cars),
        n_modes=nk, n_sleepers=nsl, n_state=ns, x0=st.x0, v0=st.v0, wheel_loads=rest.wheel_loads,
        initial_kinetic=ke0, stable_step=h_stable, stiffest=stiffest, flange_height=float(flange),
        n_steps=n_steps, out_every=out_every, time_step=dt, step_elements=tuple(elements),
        regularisation=regularisation, obstacle_path=itf.obstacle_path,
    )
    return packed, info


def nonzero_columns(mask: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Per row of ``mask`` (..., n): the indices of its True columns, ascending, padded with 0 to
    n, and their count (Packed.veh_cols / stop_cols). The core's sums over a row skip the other
    columns: their terms are zeros, whose addition changes no finite sum, so the result is the
    dense sum's, bit for bit."""
    n = mask.shape[-1]
    count = mask.sum(axis=-1).astype(np.int64)
    cols = np.zeros(mask.shape, dtype=np.int64)
    # a stable sort of (not mask) puts the True columns first, in ascending order
    order = np.argsort(~mask, axis=-1, kind="stable")
    cols[...] = np.where(np.arange(n) < count[..., None], order, 0)
    return np.ascontiguousarray(cols), np.ascontiguousarray(count)
