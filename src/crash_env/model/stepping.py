"""The stable-step estimate of a pack and the settings of fidelity "fast".

Every element that can limit the explicit step (the vehicles' suspension with their stops, the
track, the Hertz contact, creep, the couplers, anti-climbers and car ends) is reduced to a
circular frequency ``omega`` and a damping rate ``gamma`` on the bodies it joins; its stable step
is the largest Zhai step for that pair (:func:`crash_env.core.integrators.stable_step_damped`).
The elements that read no device value but the stops are found once per design-independent part
of a pack (:func:`fixed_elements`), the others per design (:func:`design_elements`).

Fidelity "fast" takes its own step from them (:func:`fast_settings`): a fraction of the stable
step of the stiffest elastic element, made a whole divisor of the acceleration window, and the
regularisation speeds that keep the regularised dissipative laws stable at that step.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np
from scipy.linalg import eigh

from ..config import Config
from ..core import devices as _dev
from ..core import layout as _L
from ..core import wheel_rail as _wr
from ..core.integrators import stable_step_damped
from .contact import static_wheelset_z
from .vehicle import dof_index

__all__ = ["StepElement", "fixed_elements", "design_elements", "with_steps", "fast_settings"]

#: one element before its step is known: (name, omega [rad/s], gamma [1/s], regularised field)
RawElement = tuple


@dataclass(frozen=True)
class StepElement:
    """One element of the stable-step estimate."""

    name: str
    omega: float  #: circular frequency of its stiffness on the bodies it joins [rad/s]
    gamma: float  #: its damping over that mass, c / m [1/s]
    step: float  #: largest stable Zhai step for (omega, gamma) [s] (integrators.stable_step_damped)
    regularised: str = ""  #: config field of its regularisation speed (the damping scales as 1 / it), "" if none


def _creep_damping(tables, load: float, masses: np.ndarray) -> float:
    """Largest creep damping rate [1/s] of one wheelset: the largest eigenvalue of M^-1 C, C the
    Jacobian of the contact forces (x, y, z, roll, yaw) over the wheelset's velocities at the
    forward speed v_min (where the regularised creep is stiffest: slip over v_min, fade 1), centred
    on undeformed rails under ``load`` [N]. Finite differences of the compiled contact kernel."""
    v_min = float(tables.params[_wr.P_V_MIN])
    z = static_wheelset_z(tables, load, 0.0, 0.0)
    pose = np.array([0.0, z, 0.0, 0.0])
    rail = np.zeros((2, 4))
    outs = (_wr.O_FX, _wr.O_FY, _wr.O_FZ, _wr.O_MX, _wr.O_MZ)

    def f(rate, speed):
        out = np.zeros(_wr.N_OUT)
        _wr.wheelset_contact_forces(tables.geometry, tables.grid, tables.params, pose, rate, rail, speed, out)
        return np.array([out[o] for o in outs])

    h = 1e-5 * v_min
    C = np.zeros((5, 5))
    base_speed = v_min * (1.0 + 1e-3)  # just above v_min: fade 1, slope f / v_min
    for j in range(5):
        rp, rm = np.zeros(4), np.zeros(4)
        sp, sm = base_speed, base_speed
        if j == 0:
            sp, sm = base_speed + h, base_speed - h
        else:
            # rate order of the kernel: (y, z, roll, yaw); DOF order here: (x, y, z, roll, yaw)
            rp[j - 1] += h
            rm[j - 1] -= h
        C[:, j] = -(f(rp, sp) - f(rm, sm)) / (2 * h)
    G = C / masses[:, None]
    return float(np.max(np.abs(np.linalg.eigvals(G))))


def fixed_elements(config: Config, vms, omega_track: float, tables, wheel_loads: np.ndarray,
                   stop_G: np.ndarray) -> list[RawElement]:
    """The elements that read no device value but the stops.

    Linear parts exactly: each vehicle type (suspension springs and dampers, and the stops all
    engaged: K + k_stop G^T G) by its largest undamped frequency and its largest damping rate
    (eigenvalue of M^-1 C) taken together, a bound for each mode (a mode has at most both); the
    track by its largest eigenvalue (paper fidelity). The Hertz contact by its largest tangent
    stiffness on the wheelset; wheel-rail creep by the linearised Polach slope over v_min (from
    the contact kernel), a regularised law."""
    out: list[RawElement] = []
    seen = set()
    for c, vm in enumerate(vms):
        if vm.car_type in seen:
            continue
        seen.add(vm.car_type)
        Ks = vm.K + config.devices.stops.stiffness * stop_G[c].T @ stop_G[c]
        w = math.sqrt(max(eigh(Ks, vm.M, eigvals_only=True).max(), 0.0))
        gv = float(np.max(np.abs(np.linalg.eigvals(vm.C / np.diag(vm.M)[:, None]))))
        out.append((f"vehicle suspension, stops engaged, dampers ({vm.car_type})", w, gv, ""))
    if omega_track > 0.0:
        out.append(("track (rail modes and pads)", omega_track, 0.0, ""))
    load = float(np.max(wheel_loads)) * 3.0  # up to three times the static load during the crash
    m_w = min(vm.M[dof_index("w1", "z"), dof_index("w1", "z")] for vm in vms)
    # Hertz: dF/dz = 1.5 F^(1/3) / G per wheel, both wheels on the wheelset mass
    g = max(min(float(np.min(t.geometry[..., _wr.Q_HERTZ_G])) for t in tables), 1e-12)  # the stiffest G
    k_h = 1.5 * (0.5 * load) ** (1.0 / 3.0) / g
    out.append(("Hertz wheel-rail contact", math.sqrt(2 * k_h / m_w), 0.0, ""))
    # primary longitudinal spring: already in the vehicle's eigenvalues; named for the record
    names = {e.name: e for e in vms[0].elements}
    kpx = sum(e.stiffness for n, e in names.items() if n.startswith("primary w1") and n.endswith(" x"))
    if kpx > 0:
        out.append(("primary longitudinal spring (wheelset on its bogie)", math.sqrt(kpx / m_w), 0.0, ""))
    # creep: the regularised Polach slope on the wheelset (x, y, z, roll, yaw)
    iw = [dof_index("w1", m) for m in ("x", "y", "z", "roll", "yaw")]
    masses = np.array([min(vm.M[i, i] for vm in vms) for i in iw])
    gam = max([0.0] + [_creep_damping(t, load, masses) for t in tables])
    out.append(("wheel-rail creep damping (Polach slope / v_min)", 0.0, gam, "wheel_rail.creep_regularisation_speed"))
    return out


def zones_of(config: Config) -> list:
    """The crush zones of every car end that meets an interface (the defaults' objects where an
    end gives none of its own), in the order of the trainsets' cars."""
    out = []
    for side in ("moving", "standing"):
        for i, car in enumerate(config.cars(side)):
            for end in ("front", "rear"):
                try:
                    out.append(config.end_devices(side, i, end).crush_zone)
                except KeyError:  # an end that meets no interface
                    pass
    return out


def design_elements(config: Config, vms, heading_cpl: np.ndarray, mid_cpl: np.ndarray, ce_params,
                    own=((), ()), anti_climbers=()) -> list[RawElement]:
    """The elements of the devices and car ends, by their largest tangent stiffness on the lighter
    of the carbodies they join: the couplers' rigid stages, the anti-climbers' contact and
    interlock, the swing stops (the stop torque over the bar length, transverse on the carbody),
    the car ends' elastic (unloading) stiffness K_el of Eq. 10 at the aligned overlap with the
    velocity factor of an approach at the impact speed; the regularised dissipative laws by their
    largest slope: the couplers' pivot friction mu F r / w_reg (a rotational damper on the bar's
    swing, transverse on the carbodies over the bar length, and on the carbody's yaw) and the
    car-end friction mu P_max / v_reg. ``ce_params``: (name, params, section) per car-end kind;
    ``own``: (couplers (name, params, Coupler), car-end pairs (name, params, section)) that car
    ends bring of their own, ``anti_climbers``: the same of the anti-climbers (AntiClimber)."""
    out: list[RawElement] = []
    m_cb = min(vm.M[0, 0] for vm in vms)
    couplers = (("heading coupler", heading_cpl, config.devices.heading_coupler),
                ("intermediate coupler", mid_cpl, config.devices.intermediate_coupler)) + tuple(own[0])
    acs = (("anti-climber", config.devices.anti_climber),) + tuple(("anti-climber (a car end's own)", a)
                                                                    for a in anti_climbers)
    for name, k in ([(f"{n} rigid stage", cp[_dev.CP_KR]) for n, cp, _ in couplers]
                    + [(f"{n} contact", a.contact_stiffness) for n, a in acs]
                    + [(f"{n} interlock", a.interlock_stiffness) for n, a in acs]):
        out.append((name, math.sqrt(2 * k / m_cb), 0.0, ""))
    # tabulated laws (docs/model.md 6a): a curve's steepest segment where one is given (the pair of
    # car ends in series: half the slope of one end's curve)
    ends = config.car_ends
    zones = [("cab car-end curve", ends.cab), ("intermediate car-end curve", ends.intermediate)]
    zones += [("car end's own crush-zone curve", z) for z in {id(z): z for z in zones_of(config)}.values()
              if z is not ends.cab and z is not ends.intermediate]
    for name, curve, share in ([(f"{n} tube curve", cfg.collapse_tube.curve, 1.0) for n, _, cfg in couplers]
                               + [(n, z.curve, 0.5) for n, z in zones]):
        if curve is not None:
            k = share * max(max((f1 - f0) / (x1 - x0) for (x0, f0), (x1, f1) in zip(curve[:-1], curve[1:])), 0.0)
            if k > 0:
                out.append((f"{name}, steepest segment", math.sqrt(2 * k / m_cb), 0.0, ""))
    i_yaw = min(vm.M[dof_index("cb", "yaw"), dof_index("cb", "yaw")] for vm in vms)
    ce_params = tuple(ce_params) + tuple(own[1])
    for name, cp, cfg in couplers:
        bar = 2.0 * (cfg.length + cfg.pivot_setback)
        out.append((f"{name} swing stop", math.sqrt(2 * 2 * cp[_dev.CP_KS] / bar**2 / m_cb), 0.0, ""))
        c_rot = cp[_dev.CP_MU] * max(cp[_dev.CP_FOV], cp[_dev.CP_FCT]) * cp[_dev.CP_RP] / _dev.PIVOT_FRICTION_RATE
        if c_rot > 0:
            out.append((f"{name} pivot friction", 0.0, c_rot * (1.0 / i_yaw + 2 * 2.0 / (bar**2 * m_cb)), ""))
    for name, cep, poly in ce_params:
        s = np.zeros(_dev.CAR_END_NSTATE)
        eo = np.zeros(_dev.CAR_END_NOUT)
        nv = poly.shape[0]
        pp = np.zeros((_L.MAX_POLY, 2))
        pp[:nv] = poly
        _dev.car_end_contact(cep, _dev.empty_table(), 0, pp, nv, pp, nv, 0.0, 0.0, 1e-4, config.scenario.impact_speed,
                             0.0, 0.0, s, np.zeros((3, 2 * _L.MAX_POLY, 2)), eo)
        if s[_dev.ES_K] > 0:
            w_ce = math.sqrt(2 * s[_dev.ES_K] / m_cb)  # two equal carbodies on K_el
            out.append((f"{name} car end, elastic stiffness", w_ce, 2.0 * config.car_ends.contact_damping_ratio * w_ce, ""))
        out.append((f"{name} car-end friction (mu P_max / v_reg)", 0.0,
                    2 * cep[_dev.EP_MU] * cep[_dev.EP_PMAX] / cep[_dev.EP_VREG] / m_cb,
                    "car_ends.friction_regularisation_speed"))
    return out


def with_steps(raw: list[RawElement], psi: float, phi: float) -> list[StepElement]:
    """The elements with their stable steps (a function of omega, gamma, psi and phi only)."""
    return [StepElement(name, float(omega), float(gamma), stable_step_damped(omega, gamma, psi, phi), reg)
            for name, omega, gamma, reg in raw]


def fast_settings(config: Config, elements: list[StepElement], wr_params: np.ndarray, ce_par: np.ndarray):
    """Fidelity "fast": (its step [s], the elements at the raised regularisation speeds, the
    raised speeds {config field: m/s}, wr_params, ce_par with those speeds; copies where raised).

    The step is a fraction (``integration.fast_step_fraction``) of the stable step of the
    stiffest elastic element present, made a whole divisor of the acceleration window; the
    regularised dissipative laws (creep over v_min, car-end friction over v_reg) then get the
    regularisation speed that keeps them stable at that step (their damping scales as 1 / speed,
    their stable step as the speed), never a smaller one than configured."""
    frac = config.integration.fast_step_fraction
    h_el = min(e.step for e in elements if not e.regularised)
    win = config.tcss.acceleration_window
    dt = win / math.ceil(win / (frac * h_el) - 1e-9)
    regularisation: dict = {}
    for e in elements:
        if e.regularised and e.step < dt / frac:
            scale = dt / (frac * e.step)
            regularisation[e.regularised] = max(regularisation.get(e.regularised, 0.0), scale)
    for fld, scale in list(regularisation.items()):
        if fld == "wheel_rail.creep_regularisation_speed":
            wr_params = wr_params.copy()
            wr_params[:, _wr.P_V_MIN] *= scale
            regularisation[fld] = float(np.max(wr_params[:, _wr.P_V_MIN]))
        else:
            ce_par = ce_par.copy()
            ce_par[:, _dev.EP_VREG] *= scale
            regularisation[fld] = float(np.max(ce_par[:, _dev.EP_VREG]))
    elements = [replace(e, gamma=e.gamma / (dt / (frac * e.step)), step=dt / frac)
                if e.regularised and e.step < dt / frac else e for e in elements]
    return dt, elements, regularisation, wr_params, ce_par
