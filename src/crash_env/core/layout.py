"""Every array layout of the core, written once: what each index of each array means.

The compiled loop (:mod:`crash_env.core.simulation`), the contact kernel
(:mod:`crash_env.core.wheel_rail`), the packer (:mod:`crash_env.model.pack`), the vehicle
assembly (:mod:`crash_env.model.vehicle`), the contact tables (:mod:`crash_env.model.contact`),
the benchmark's NumPy step and the tests read their indices from here. The device laws keep the
layouts of their own memory and parameter vectors (``CS_*``, ``AP_*``, ... in
:mod:`crash_env.core.devices`); the interface state below strings those together.

Sections: vehicle DOFs (paper Eq. 3), the state of one car (vehicle then track), contact
tables, settings, status codes, history channels (with names and units), interface state,
per-step diagnostics, and the two array bundles :class:`Packed` (one design) and :class:`Work`
(scratch of one thread).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from ._jit import jit

from . import devices as dv

# ---- vehicle DOFs (paper Eq. 3; docs/model.md section 2) ------------------------------------------------
#: bodies of one vehicle: carbody, front and rear bogie, wheelsets front to rear
BODIES = ("cb", "bg1", "bg2", "w1", "w2", "w3", "w4")
N_BODIES = 7
N_RIGID = 3  #: carbody and bogies: the bodies with a pitch DOF (wheelsets have no spin DOF)
N_WHEELSETS = 4
#: Eq. 3 blocks: (symbol, motion, bodies having that DOF), in state order
DOF_BLOCKS = (
    ("z", "z", BODIES),
    ("beta", "pitch", BODIES[:N_RIGID]),
    ("x", "x", BODIES),
    ("y", "y", BODIES),
    ("alpha", "roll", BODIES),
    ("gamma", "yaw", BODIES),
)
DOF_NAMES: tuple[str, ...] = tuple(f"{sym}_{b}" for sym, _, bodies in DOF_BLOCKS for b in bodies)
N_DOF = 38  #: vehicle DOFs per car; the track follows in the state
#: first index of each block: body b's DOF is block + b (b = 0 carbody, 1-2 bogies, 3-6 wheelsets)
DOF_Z, DOF_PITCH, DOF_X, DOF_Y, DOF_ROLL, DOF_YAW = 0, 7, 10, 17, 24, 31
#: the carbody's DOFs
CB_X, CB_Y, CB_Z, CB_ROLL, CB_PITCH, CB_YAW = DOF_X, DOF_Y, DOF_Z, DOF_ROLL, DOF_PITCH, DOF_YAW
#: wheelset j's (0-3) DOFs are these + j
WS_Z, WS_X, WS_Y, WS_ROLL, WS_YAW = DOF_Z + N_RIGID, DOF_X + N_RIGID, DOF_Y + N_RIGID, DOF_ROLL + N_RIGID, DOF_YAW + N_RIGID

#: (body, motion) -> DOF index; motion in x, y, z, roll, pitch, yaw
_INDEX: dict[tuple[str, str], int] = {}
for _sym, _motion, _bodies in DOF_BLOCKS:
    for _b in _bodies:
        _INDEX[(_b, _motion)] = DOF_NAMES.index(f"{_sym}_{_b}")
assert len(DOF_NAMES) == N_DOF and _INDEX[("cb", "x")] == CB_X and _INDEX[("w1", "yaw")] == WS_YAW
assert _INDEX[("cb", "pitch")] == CB_PITCH and _INDEX[("w4", "z")] == WS_Z + 3


def dof_index(body: str, motion: str) -> int | None:
    """Index of ``motion`` ('x', 'y', 'z', 'roll', 'pitch', 'yaw') of ``body``; None if the body
    has no such DOF (wheelset pitch)."""
    return _INDEX.get((body, motion))


# ---- state of one car (docs/model.md section 3, Eq. 4-6) ----------------------------------------------------
# [vehicle (N_DOF)] [vertical track] [lateral track]; each track direction is
# [q_left (nk), q_right (nk), sleepers (nsl)]: rail modal coordinates then sleeper displacements
@jit
def track_offsets(nk, nsl):
    """(start of the vertical track, entries per track direction, n_state) for nk rail modes
    and nsl sleepers; the lateral track starts at vertical start + entries per direction."""
    nt = 2 * nk + nsl
    return N_DOF, nt, N_DOF + 2 * nt


# ---- contact tables (built by crash_env.model.contact, read by crash_env.core.wheel_rail) -------------
#: quantities of a contact candidate (last axis of ``wr_geometry``)
Q_GAP = 0  #: vertical clearance at the nominal axle height [m] (negative: interpenetration)
Q_DX = 1  #: contact point x relative to the wheelset centre, track frame [m]
Q_DY = 2  #: contact point y relative to the wheelset centre, track frame [m]
Q_DZ = 3  #: contact point z relative to the wheelset centre, track frame [m] (about -r)
Q_RADIUS = 4  #: rolling radius at the contact point [m]
Q_ANGLE = 5  #: contact angle delta [rad]: rail surface slope atan(dz_r/dy); normal (0, -sin, cos)
Q_HERTZ_G = 6  #: Hertz contact constant G of Eq. 8 [m/N^(2/3)]
Q_A_COEF = 7  #: longitudinal semi-axis a = A_COEF * N^(1/3) [m N^(-1/3)]
Q_B_COEF = 8  #: lateral semi-axis b = B_COEF * N^(1/3) [m N^(-1/3)]
Q_C11 = 9  #: Kalker coefficient c11 [-]
Q_C22 = 10  #: Kalker coefficient c22 [-]
Q_C23 = 11  #: Kalker coefficient c23 [-]
Q_S = 12  #: wheel profile coordinate S of the contact [m] (diagnostics, plots)
N_Q = 13
#: axes of a table (``wr_grid``): first lateral y [m], its step, first roll [rad], its step,
#: first yaw [rad], its step, nominal rolling radius r0 [m] (the lateral axis is y + r0 sin(roll))
G_Y0, G_DY, G_ROLL0, G_DROLL, G_YAW0, G_DYAW, G_R0 = 0, 1, 2, 3, 4, 5, 6
N_G = 7
#: parameters of a table (``wr_params``)
P_FRICTION, P_FRICTION_RATIO, P_FRICTION_DECAY, P_K_ADHESION, P_K_SLIP = 0, 1, 2, 3, 4
P_SHEAR_MODULUS, P_V_MIN, P_ROLLING_RADIUS, P_AXLE_HEIGHT = 5, 6, 7, 8
P_LONGITUDINAL = 9  #: 1.0 keeps the longitudinal creep force, 0.0 drops it (momentum checks)
N_P = 10
#: outputs of the wheelset contact kernel; forces [N], moments [N m], lengths [m], power [W]
O_FX, O_FY, O_FZ = 0, 1, 2  #: total contact force ON THE WHEELSET, track frame
O_MX, O_MZ = 3, 4  #: roll and yaw moment on the wheelset about its centre
O_RAIL_FZ_L, O_RAIL_FY_L, O_CONTACT_Y_L = 5, 6, 7  #: force ON the left rail (z, y), contact y
O_RAIL_FZ_R, O_RAIL_FY_R, O_CONTACT_Y_R = 8, 9, 10  #: same for the right rail
O_NORMAL_L, O_NORMAL_R = 11, 12  #: normal force per wheel (tread + flange) [N]
O_LIFT_L, O_LIFT_R = 13, 14  #: vertical clearance per wheel (wheel lift) [m], 0 in contact
O_CREEP_POWER = 15  #: creep-force dissipation -(F_x w_x + F_t w_t) summed over contacts [W]
O_FLANGE_L, O_FLANGE_R = 16, 17  #: normal force of the flange candidate per wheel [N]
O_HERTZ_ENERGY = 18  #: elastic energy of the Hertz contacts, sum (2/5) p^(5/2) / G^(3/2) [J]
O_OUT_OF_TABLE = 19  #: number of wheels (0-2) whose pose was clamped to the table edge
N_OUT = 20

# ---- settings vector (Packed.sim) --------------------------------------------------------------
S_DT, S_PSI, S_PHI, S_METHOD, S_N_STEPS, S_OUT_EVERY = 0, 1, 2, 3, 4, 5
S_EARLY_STOP, S_QUIET_TIME, S_KE0, S_ACC_WINDOW = 6, 7, 8, 9
S_FLANGE = 10  #: derailment limit: wheel lift [m] above which the run fails (verdicts.derailment_lift_fraction x flange height)
S_SKIP = 11  #: profiling only (benchmarks): bit mask of force parts left out, see SKIP_*
S_RIGID_TRACK = 12  #: 1: rigid track (fidelity "fast", integration.longitudinal_only): rails fixed, no track forces
S_KE_CAP = 13  #: kinetic energy no run can reach [J] (see simulation.DIVERGED_ENERGY): above it, diverged
#: road friction (partner 'obstacle'): its Coulomb force mu m g [N] (0: none), the car whose carbody x
#: it acts on, its regularisation speed [m/s] (docs/model.md 8b)
S_ROAD_F, S_ROAD_CAR, S_ROAD_VREG = 14, 15, 16
SIM_N = 17
SKIP_VEHICLE, SKIP_TRACK, SKIP_CONTACT, SKIP_INTERFACES = 1, 2, 4, 8

# ---- status codes --------------------------------------------------------------------------------
ST_END_TIME = 0  #: reached the end time
ST_COLLISION_OVER = 1  #: stopped early: nothing absorbed for the quiet time
ST_NONFINITE = 2  #: a state or force became NaN or infinite, or the kinetic energy grew past any reachable value
ST_RUNAWAY = 3  #: a body left the range where the small-rotation model holds
ST_OFF_TRACK = 4  #: a wheelset left its car's track section
ST_DERAILED = 5  #: a wheel lifted above the derailment limit (S_FLANGE: a fraction of its flange height)
STATUS_NAMES = ("end_time", "collision_over", "diverged", "runaway", "off_track", "derailed")

# ---- run info: how the compiled loop ended (its ``info`` array) ------------------------------------
RI_STATUS = 0  #: status code (ST_*)
RI_STEPS = 1  #: integration steps done (kept current during the run: progress reads it)
RI_ROWS = 2  #: history rows written
RI_OFF_TABLE = 3  #: wheel contact evaluations clamped to the contact table's edge
RI_N = 4

# ---- history channels ------------------------------------------------------------------------------
# a row: time [s], then CH_CAR per car, CH_IF per interface, CH_E energies, the momentum
#: per car: carbody velocity x (global) [m/s], its acceleration [m/s^2], vertical displacement
#: [m], pitch (global sense) [rad], lateral displacement (global) [m], yaw [rad], largest wheel
#: lift of the car now [m]
CH_VX, CH_AX, CH_DZ, CH_PITCH, CH_DY, CH_YAW, CH_LIFT = 0, 1, 2, 3, 4, 5, 6
CH_CAR = 7
CAR_CHANNELS = (("vx", "m/s"), ("ax", "m/s^2"), ("dz", "m"), ("pitch", "rad"), ("dy", "m"),
                ("yaw", "rad"), ("lift", "m"))  #: (name, unit) of each CH_* column
#: per interface: coupler force [N], coupler compression (the pair at the heading interface)
#: [m], anti-climber force [N], anti-climber approach [m], car-end force [N], car-end crush [m],
#: vertical offset of the two ends [m], anti-climber interlock force [N]
CI_CF, CI_CX, CI_AF, CI_AX, CI_EF, CI_EX, CI_DZ, CI_IF = 0, 1, 2, 3, 4, 5, 6, 7
CH_IF = 8
IF_CHANNELS = (("coupler_force", "N"), ("coupler_compression", "m"), ("anticlimber_force", "N"),
               ("anticlimber_approach", "m"), ("end_force", "N"), ("end_crush", "m"),
               ("end_dz", "m"), ("interlock_force", "N"))  #: (name, unit) of each CI_* column
#: energy [J]: kinetic, vehicle potential (springs and gravity), track potential, Hertz contact,
#: stops, devices stored (elastic), absorbed by couplers, by anti-climbers, by car ends,
#: dissipated by dampers, by wheel-rail creep, by car-end friction
E_KIN, E_VEH, E_TRACK, E_HERTZ, E_STOPS, E_STORED = 0, 1, 2, 3, 4, 5
E_ABS_COUPLER, E_ABS_AC, E_ABS_END, E_DAMP, E_CREEP, E_FRICTION = 6, 7, 8, 9, 10, 11
CH_E = 12
ENERGY_CHANNELS = ("kinetic", "vehicle_potential", "track_potential", "hertz", "stops", "stored",
                   "absorbed_couplers", "absorbed_anti_climbers", "absorbed_car_ends",
                   "dissipated_dampers", "dissipated_creep", "dissipated_friction")  #: names of E_* [J]
#: after the energies: generalised longitudinal momentum of all bodies (global x; wheelsets with
#: their rolling mass m + I_wy / r0^2, their spin included) [kg m/s]
CH_MOMENTUM = 1
assert len(CAR_CHANNELS) == CH_CAR and len(IF_CHANNELS) == CH_IF and len(ENERGY_CHANNELS) == CH_E


@jit
def n_channels(nc, ni):
    """Columns of a history row: time, then CH_CAR per car, CH_IF per interface, CH_E energies,
    the momentum."""
    return 1 + nc * CH_CAR + ni * CH_IF + CH_E + CH_MOMENTUM


# ---- interface state (per interface, ist[k]) -----------------------------------------------------------
I_CA = 0  # coupler a state (COUPLER_NSTATE)
I_CB = I_CA + dv.COUPLER_NSTATE  # coupler b state (heading only)
I_AC = I_CB + dv.COUPLER_NSTATE  # anti-climber pair state
I_CE = I_AC + dv.ANTI_CLIMBER_NSTATE  # car-end state
I_XA = I_CE + dv.CAR_END_NSTATE  # compression of coupler a (heading pair split) [m]
I_CX = I_XA + 1  # coupler compression (total) [m]
I_ACX = I_CX + 1  # anti-climber pair's own compression (face approach less the crush zone's) [m]
I_ILE = I_ACX + 1  # interlock elastic energy at the last evaluation [J]
I_ILABS = I_ILE + 1  # interlock energy lost at release / disengagement [J]
I_EX = I_ILABS + 1  # car-end crush: crush-zone deformation of the pair [m]
I_SWE = I_EX + 1  # elastic energy of the coupler bar's centring springs and swing stops [J]
I_BSIDE = I_SWE + 1  # side a buckled coupler turned to (+1 / -1; 0 until it buckles)
# override indicators (docs/model-notes.md "Verdicts"): the vertical offset of the two ends at the
# interface's first load (heading: couplers, anti-climbers or ends pressing; intermediate: the
# ends in contact), the largest change of it while loaded, and the largest vertical offset of the
# anti-climber faces while they stand at or past their contact distance
I_LOADED = I_BSIDE + 1  # 1 once the interface has been loaded
I_DZ0 = I_LOADED + 1  # end offset (b relative to a, global z) at the first load [m]
I_OVM = I_DZ0 + 1  # largest |offset - I_DZ0| while loaded [m]
I_ACDZ = I_OVM + 1  # largest |anti-climber face offset| while the faces are at contact distance [m]
I_N = I_ACDZ + 1

# ---- per-step diagnostics (forces() output) --------------------------------------------------------------
#: powers [W]: dampers, wheel-rail creep, car-end friction; potentials [J]: track, Hertz,
#: stops, vehicle; off-track flag; out-of-table contact evaluations
D_PDAMP, D_PCREEP, D_PFRIC, D_ETRACK, D_EHERTZ, D_ESTOP, D_EVEH, D_OFFTRACK, D_OOT = 0, 1, 2, 3, 4, 5, 6, 7, 8
D_PCPL, D_PAC, D_PEND = 9, 10, 11  #: power INTO couplers, anti-climbers, car-end crush [W]
D_N = 12
#: accumulated work of the loop (``dis``): dissipated by dampers, creep, friction; work into
#: couplers, anti-climbers, car ends [J]; the diagnostic each one integrates
W_DAMP, W_CREEP, W_FRIC, W_CPL, W_AC, W_END = 0, 1, 2, 3, 4, 5
W_N = 6
W_FROM = (D_PDAMP, D_PCREEP, D_PFRIC, D_PCPL, D_PAC, D_PEND)


# ---- arrays of one design --------------------------------------------------------------------------------
class Packed(NamedTuple):
    """Arrays of one design for :func:`crash_env.core.simulation.run`, built by
    :func:`crash_env.model.pack.pack`.

    Shapes: nc cars, ns = state entries per car, nk rail modes, nsl sleepers, ni interfaces,
    nt contact tables, nst stops per car.
    """

    heading: np.ndarray  #: (nc,) +1 / -1
    mass: np.ndarray  #: (nc, ns) diagonal mass of the whole state [kg, 1 for modal coordinates]
    free: np.ndarray  #: (nc, ns) 1 where the DOF moves, 0 where it is held (longitudinal-only runs)
    K: np.ndarray  #: (nc, N_DOF, N_DOF) vehicle stiffness [N/m ...]
    C: np.ndarray  #: (nc, N_DOF, N_DOF) vehicle damping
    veh_cols: np.ndarray  #: (nc, N_DOF, N_DOF) int64: per row of K and C, the columns where either is nonzero (ascending; the rest unused)
    veh_ncols: np.ndarray  #: (nc, N_DOF) int64: how many of them
    f_const: np.ndarray  #: (nc, N_DOF) gravity plus attitude preload [N, N m]
    u_ref: np.ndarray  #: (nc, N_DOF) static equilibrium without attitude offsets (devices measure from it)
    ws_s: np.ndarray  #: (nc, 4) nominal track coordinate of each wheelset on its car's section [m]
    ws_table: np.ndarray  #: (nc, 4) int64, contact table of each wheelset
    wr_geometry: np.ndarray  #: (nt, 2, 2, nyaw, nroll, ny, N_Q)
    wr_grid: np.ndarray  #: (nt, N_G)
    wr_params: np.ndarray  #: (nt, N_P)
    tr_Ys: np.ndarray  #: (nsl, nk) rail mode shapes at the sleepers [1/sqrt(kg)]
    tr_YsT: np.ndarray  #: (nk, nsl) its transpose, C-contiguous
    tr_omega2: np.ndarray  #: (2, nk) modal stiffness, vertical then lateral [1/s^2]
    tr_par: np.ndarray  #: (2, 4) pad k, pad c, ground k, ground c per direction
    tr_len: float  #: section length [m]
    tr_amp: float  #: sqrt(2 / (m_r l)) [1/sqrt(kg)]
    stop_G: np.ndarray  #: (nc, nst, N_DOF) elongation rows of the stops
    stop_cols: np.ndarray  #: (nc, nst, N_DOF) int64: per stop row, the columns where stop_G is nonzero (ascending; the rest unused)
    stop_ncols: np.ndarray  #: (nc, nst) int64: how many of them
    stop_e0: np.ndarray  #: (nc, nst) elongation at u_ref
    stop_par: np.ndarray  #: (nc, nst, 4): compression and extension clearances [m], stiffness of the push-only spring on the row [N/m] (0: none), elongation at which it goes slack [m]
    stop_k: float  #: stop stiffness [N/m]
    if_cars: np.ndarray  #: (ni, 2) int64: car a (lower global x), car b
    if_kind: np.ndarray  #: (ni,) int64: 0 heading, 1 intermediate
    if_r: np.ndarray  #: (ni, 3, 2, 3) local points rel. to the carbody CG: [coupler, anti-climber, end] x [a, b]
    if_p0: np.ndarray  #: (ni, 3, 2, 3) global positions of those points at u_ref [m]
    if_rest: np.ndarray  #: (ni, 8): coupler rest length (pivot to pivot), anti-climber face distance, end gap [m], height of the end points (section centroid) above the rail [m], the bar's angles at t = 0 [theta_a, theta_b, phi_a, phi_b] [rad]
    cpl_par: np.ndarray  #: (ni, 2, COUPLER_NPARAM); heading: [a, b], intermediate: [coupler, unused]; the bar's swing parameters are those of [k, 0]
    ac_par: np.ndarray  #: (ni, ANTI_CLIMBER_NPARAM) (the heading pair as one series device)
    ce_par: np.ndarray  #: (ni, CAR_END_NPARAM)
    ce_poly: np.ndarray  #: (ni, 2, 8, 2) crush sections, CCW, in each end's own frame
    ce_nv: np.ndarray  #: (ni, 2) int64 vertex counts
    dev_tab: np.ndarray  #: (ni, N_TAB_SLOTS, TAB_SIZE) tabulated laws of the interface's devices (TB_*; per point x, F, W, see core.devices TAB_*), zeros where unused
    dev_tab_n: np.ndarray  #: (ni, N_TAB_SLOTS) int64: points of each table, 0 where the device follows its built-in law
    dev_buf: np.ndarray  #: (ni, 2, TAB_SIZE) tabulated buffers (draft gears) of the interface's couplers [a, b] (intermediate: [coupler, the same]), laid out as dev_tab, zeros where unused
    dev_buf_n: np.ndarray  #: (ni, 2) int64: points of each buffer table, 0 where the coupler has the linear buffer k_b
    sim: np.ndarray  #: (SIM_N,) settings, see S_*


#: points of an interface (second axis of if_r / if_p0): coupler pivot, anti-climber face, car end
PT_COUPLER, PT_ANTI_CLIMBER, PT_END = 0, 1, 2
#: if_rest columns
R_COUPLER, R_AC_FACES, R_END_GAP, R_END_HEIGHT, R_BAR_ANGLES = 0, 1, 2, 3, 4
IF_NREST = 8
IF_KIND_HEADING, IF_KIND_INTERMEDIATE = 0, 1
MAX_POLY = 8  #: vertices of a crush section at most (ce_poly)
#: slots of dev_tab (second axis): collapse tube of coupler a, of coupler b, the anti-climber
#: pair, the car ends' crush zones (the pair)
TB_CPL_A, TB_CPL_B, TB_AC, TB_END = 0, 1, 2, 3
N_TAB_SLOTS = 4


class Work(NamedTuple):
    """Scratch arrays of one thread (allocated once per run, :func:`new_work`)."""

    ys: np.ndarray  # (N_WHEELSETS, nk) rail mode shapes at the wheelsets of one car
    wout: np.ndarray  # (N_OUT,) contact outputs of one wheelset
    pa: np.ndarray  # (3,) point on car a
    pb: np.ndarray  # (3,) point on car b
    va: np.ndarray  # (3,) its velocity
    vb: np.ndarray  # (3,)
    axis: np.ndarray  # (3,) coupler axis
    axis2: np.ndarray  # (3,) buckled axis
    ceo: np.ndarray  # (CAR_END_NOUT,) car-end outputs
    scratch: np.ndarray  # (3, 2 max_vertices, 2) polygon clipping
    qall: np.ndarray  # (nc * 8, nk) rail modal displacements and rates, per car and direction
    wall: np.ndarray  # (nc * 8, nsl) the same at the sleepers
    pfall: np.ndarray  # (nc * 4, nsl) pad forces
    fmall: np.ndarray  # (nc * 4, nk) their modal forces
    bout: np.ndarray  # (BAR_NOUT,) coupler bar loads
    dd3: np.ndarray  # (3,) pivot B - pivot A
    dv3: np.ndarray  # (3,) its rate
    slopes: np.ndarray  # (4,) carbody axes' slopes
    srates: np.ndarray  # (4,) their rates
    energy: np.ndarray  # (1,) 1: forces() also computes the potentials (D_EVEH, D_ETRACK, D_EHERTZ, D_ESTOP), 0: leaves them 0 (steps without a history row)


@jit
def new_work(nc, nk, nsl, max_vertices):
    """Scratch of one thread for nc cars, nk rail modes, nsl sleepers."""
    return Work(np.zeros((N_WHEELSETS, nk)), np.zeros(N_OUT),
                np.zeros(3), np.zeros(3), np.zeros(3), np.zeros(3), np.zeros(3), np.zeros(3),
                np.zeros(dv.CAR_END_NOUT), np.zeros((3, 2 * max_vertices, 2)),
                np.zeros((nc * 8, nk)), np.zeros((nc * 8, nsl)), np.zeros((nc * 4, nsl)), np.zeros((nc * 4, nk)),
                np.zeros(dv.BAR_NOUT), np.zeros(3), np.zeros(3), np.zeros(4), np.zeros(4),
                np.ones(1))


#: what ``from crash_env.core.layout import *`` brings (core.simulation re-exports it)
__all__ = sorted(n for n in dict(globals()) if not n.startswith("_") and n not in ("annotations", "NamedTuple", "np", "jit", "dv"))
