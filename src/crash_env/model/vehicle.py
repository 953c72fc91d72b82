"""The 38-DOF vehicle as a linear system, assembled from spring-damper elements.

Paper Eq. 1-3: ``M u'' + C u' + K u = F``. Table A1 of the paper lists K, but its extraction lost
the signs of the coupling terms and is inconsistent in places, so K and C are assembled here from
one element per physical spring or damper between attachment points on the bodies
(docs/model.md section 2), with small-rotation rigid-body kinematics: the displacement of a point
``r`` (relative to the body's CG) is ``u + theta x r``.

Frames: x forward along the car, y to the left, z up; roll (alpha) about x, pitch (beta) about
y, yaw (gamma) about z. Wheelsets have no pitch (spin) DOF: they roll, their spin slaved to their
speed, and their spin inertia is in their longitudinal mass entries (:func:`_mass_diagonal`).

DOF order (Eq. 3, 38 entries, 0-based index in brackets):
    z    [0-6]   cb, bg1, bg2, w1, w2, w3, w4
    beta [7-9]   cb, bg1, bg2
    x    [10-16] cb, bg1, bg2, w1..w4
    y    [17-23] cb, bg1, bg2, w1..w4
    alpha[24-30] cb, bg1, bg2, w1..w4
    gamma[31-37] cb, bg1, bg2, w1..w4
bg1 is the front bogie (x > 0), w1 the front-most wheelset.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Literal

import numpy as np

from ..config import Config
from ..config.base import did_you_mean
from ..core.layout import BODIES, DOF_NAMES, N_DOF, dof_index  # the DOF layout (Eq. 3) is core.layout's

__all__ = [
    "BODIES",
    "DOF_NAMES",
    "N_DOF",
    "Element",
    "VehicleMatrices",
    "vehicle_matrices",
    "car_geometry",
    "dof_index",
]


Axis = Literal["x", "y", "z", "roll"]


@dataclass(frozen=True)
class Element:
    """One linear spring-damper between point ``point_a`` on ``body_a`` and ``point_b`` on
    ``body_b`` (points relative to the bodies' CGs, metres), acting along a track axis; or, with
    ``axis == 'roll'``, a torsion spring on the relative roll angle (anti-roll bar).
    ``stiffness`` [N/m or N m/rad], ``damping`` [N s/m or N m s/rad]."""

    name: str
    body_a: str
    point_a: tuple[float, float, float]
    body_b: str
    point_b: tuple[float, float, float]
    axis: Axis
    stiffness: float
    damping: float

    def row(self) -> np.ndarray:
        """G (38,): the element's elongation is ``G @ u`` (body b relative to body a)."""
        g = np.zeros(N_DOF)
        for body, point, sign in ((self.body_b, self.point_b, 1.0), (self.body_a, self.point_a, -1.0)):
            for motion, coef in _point_motion(point, self.axis):
                idx = dof_index(body, motion)
                if idx is not None:
                    g[idx] += sign * coef
        return g


def _point_motion(r: tuple[float, float, float], axis: Axis) -> list[tuple[str, float]]:
    """Coefficients of the body DOFs in the displacement of point r along ``axis``.

    u(r) = u + theta x r with theta = (alpha, beta, gamma):
      u_x = x + beta r_z - gamma r_y
      u_y = y + gamma r_x - alpha r_z
      u_z = z + alpha r_y - beta r_x
    """
    rx, ry, rz = r
    if axis == "x":
        return [("x", 1.0), ("pitch", rz), ("yaw", -ry)]
    if axis == "y":
        return [("y", 1.0), ("yaw", rx), ("roll", -rz)]
    if axis == "z":
        return [("z", 1.0), ("roll", ry), ("pitch", -rx)]
    if axis == "roll":
        return [("roll", 1.0)]
    raise ValueError(f"axis {axis!r}: expected 'x', 'y', 'z' or 'roll'")


@dataclass(frozen=True)
class CarGeometry:
    """Positions of the body CGs in the car frame (x from the carbody CG, z above the rail top),
    and the lever arms of the suspension (paper's symbols)."""

    body_positions: dict[str, tuple[float, float, float]]
    l_cb: float
    l_bg: tuple[float, float]  # front, rear bogie
    wheel_radius: tuple[float, float]
    d_ss: float
    d_ps: float
    h_cb: float
    h_bgs: float
    h_bgp: float
    h_trc: float
    h_trb: float


def car_geometry(config: Config, car_type: str) -> CarGeometry:
    ct = config.car_types[car_type]
    sus = config.suspension
    bogies = (config.bogie_types[ct.front_bogie], config.bogie_types[ct.rear_bogie])
    l_cb = ct.bogie_half_spacing
    pos: dict[str, tuple[float, float, float]] = {"cb": (0.0, 0.0, ct.carbody_cg_height)}
    wheel = 0
    for i, (sign, bogie) in enumerate(((1.0, bogies[0]), (-1.0, bogies[1]))):
        xb = sign * l_cb
        pos[f"bg{i + 1}"] = (xb, 0.0, bogie.wheel_radius + sus.primary.frame_lever)
        for s in (1.0, -1.0):
            wheel += 1
            pos[f"w{wheel}"] = (xb + s * bogie.half_wheelbase, 0.0, bogie.wheel_radius)
    return CarGeometry(
        body_positions=pos,
        l_cb=l_cb,
        l_bg=(bogies[0].half_wheelbase, bogies[1].half_wheelbase),
        wheel_radius=(bogies[0].wheel_radius, bogies[1].wheel_radius),
        d_ss=sus.secondary.lateral_half_spacing,
        d_ps=sus.primary.lateral_half_spacing,
        h_cb=sus.secondary.carbody_lever,
        h_bgs=sus.secondary.frame_lever,
        h_bgp=sus.primary.frame_lever,
        h_trc=sus.traction_rod.carbody_lever,
        h_trb=sus.traction_rod.frame_lever,
    )


def _elements(config: Config, car_type: str, geo: CarGeometry) -> list[Element]:
    sus = config.suspension
    pri, sec, rod = sus.primary, sus.secondary, sus.traction_rod
    els: list[Element] = []
    for i in (1, 2):
        bg = f"bg{i}"
        xb = geo.body_positions[bg][0]
        for side, s in (("left", 1.0), ("right", -1.0)):
            # Secondary (air) spring: carbody seat h_cb below the carbody CG, frame seat h_bgs
            # above the frame CG, both at the bogie centre, +-d_ss.
            for ax in ("x", "y", "z"):
                els.append(Element(
                    f"secondary {bg} {side} {ax}", "cb", (xb, s * geo.d_ss, -geo.h_cb),
                    bg, (0.0, s * geo.d_ss, geo.h_bgs), ax,
                    getattr(sec.stiffness, ax), getattr(sec.damping, ax)))
            # Yaw damper (longitudinal, damping only), at secondary height.
            dyd = sus.yaw_damper.lateral_half_spacing
            els.append(Element(
                f"yaw damper {bg} {side}", "cb", (xb, s * dyd, -geo.h_cb),
                bg, (0.0, s * dyd, geo.h_bgs), "x", 0.0, sus.yaw_damper.damping))
        # Traction rod: longitudinal, carbody pin h_trc below the carbody CG, frame h_trb below
        # the frame CG.
        els.append(Element(
            f"traction rod {bg}", "cb", (xb, 0.0, -geo.h_trc), bg, (0.0, 0.0, -geo.h_trb), "x",
            rod.stiffness, rod.damping))
        # Anti-roll bar: torsion on the carbody-frame relative roll.
        els.append(Element(
            f"anti-roll bar {bg}", "cb", (0.0, 0.0, 0.0), bg, (0.0, 0.0, 0.0), "roll",
            sus.anti_roll_bar.stiffness, 0.0))
        # Primary springs: frame seat h_bgp below the frame CG above the axle box, +-d_ps;
        # wheelset side at the axle centre (no pitch DOF).
        for w in ((2 * i - 1), (2 * i)):
            ws = f"w{w}"
            xw = geo.body_positions[ws][0] - xb
            for side, s in (("left", 1.0), ("right", -1.0)):
                for ax in ("x", "y", "z"):
                    els.append(Element(
                        f"primary {ws} {side} {ax}", bg, (xw, s * geo.d_ps, -geo.h_bgp),
                        ws, (0.0, s * geo.d_ps, 0.0), ax,
                        getattr(pri.stiffness, ax), getattr(pri.damping, ax)))
    return els


def _mass_diagonal(config: Config, car_type: str) -> np.ndarray:
    """Eq. 2 in the DOF order of Eq. 3, with the wheelsets' spin in their longitudinal entries.

    A wheelset rolls (its spin slaved to its speed, Omega = x' / r0; docs/model.md 4, "Rolling"),
    so its kinetic energy is (m + I_wy / r0^2) x'^2 / 2 and its longitudinal equation
    (m + I_wy / r0^2) x'' = F_x + M_axle / r0: the x entry carries that effective mass, r0 the
    bogie type's wheel_radius."""
    ct = config.car_types[car_type]
    bogies = (config.bogie_types[ct.front_bogie], config.bogie_types[ct.rear_bogie])
    frames = (bogies[0].frame, bogies[1].frame)
    wsets = [bogies[0].wheelset] * 2 + [bogies[1].wheelset] * 2
    radii = [bogies[0].wheel_radius] * 2 + [bogies[1].wheel_radius] * 2
    cb = ct.carbody
    m = np.zeros(N_DOF)

    def put(body, motion, value):
        m[dof_index(body, motion)] = value

    for motion in ("x", "y", "z"):
        put("cb", motion, cb.mass)
        for i, f in enumerate(frames):
            put(f"bg{i + 1}", motion, f.mass)
        for j, w in enumerate(wsets):
            put(f"w{j + 1}", motion, w.mass)
    put("cb", "roll", cb.roll_inertia)
    put("cb", "pitch", cb.pitch_inertia)
    put("cb", "yaw", cb.yaw_inertia)
    for i, f in enumerate(frames):
        put(f"bg{i + 1}", "roll", f.roll_inertia)
        put(f"bg{i + 1}", "pitch", f.pitch_inertia)
        put(f"bg{i + 1}", "yaw", f.yaw_inertia)
    for j, w in enumerate(wsets):
        put(f"w{j + 1}", "roll", w.roll_inertia)
        put(f"w{j + 1}", "yaw", w.yaw_inertia)
        put(f"w{j + 1}", "x", w.mass + w.spin_inertia / radii[j] ** 2)
    assert np.all(m > 0)
    return m


@dataclass(frozen=True)
class VehicleMatrices:
    """Linear model of one car: ``M``, ``K``, ``C`` (38, 38), DOF names ``dofs`` (38,), and the
    elements they were assembled from."""

    car_type: str
    M: np.ndarray
    K: np.ndarray
    C: np.ndarray
    dofs: tuple[str, ...]
    elements: tuple[Element, ...]
    geometry: CarGeometry
    G: np.ndarray = field(repr=False)  # (n_elements, 38) elongation rows

    def index(self, name: str) -> int:
        """Index of a DOF by name, e.g. ``'z_cb'``."""
        try:
            return self.dofs.index(name)
        except ValueError:
            hint = did_you_mean(name, self.dofs)
            raise KeyError(f"no DOF named {name!r}{hint}") from None

    @property
    def wheelset_dofs(self) -> np.ndarray:
        """Indices of the 20 wheelset DOFs."""
        return np.array([i for i, n in enumerate(self.dofs) if n.split("_")[1].startswith("w")])

    @property
    def body_dofs(self) -> np.ndarray:
        """Indices of the 18 carbody and frame DOFs."""
        return np.array([i for i, n in enumerate(self.dofs) if not n.split("_")[1].startswith("w")])


def vehicle_matrices(config: Config, car: int | str = 0) -> VehicleMatrices:
    """Assemble M, K, C of one car.

    ``car``: index into all cars (moving trainset first, each trainset from its colliding end),
    or a car type name (key of ``config.car_types``).
    """
    if isinstance(car, str):
        if car not in config.car_types:
            hint = did_you_mean(car, config.car_types)
            raise KeyError(f"car = {car!r}: no such car type{hint}")
        car_type = car
    else:
        cars = config.all_cars()
        if isinstance(car, bool) or not isinstance(car, (int, np.integer)) or not 0 <= car < len(cars):
            raise IndexError(f"car = {car!r}: must be a car type name or an index 0..{len(cars) - 1}")
        car_type = cars[int(car)][2].type
    geo = car_geometry(config, car_type)
    els = _elements(config, car_type, geo)
    G = np.array([e.row() for e in els])
    k = np.array([e.stiffness for e in els])
    c = np.array([e.damping for e in els])
    K = G.T @ (k[:, None] * G)
    C = G.T @ (c[:, None] * G)
    M = np.diag(_mass_diagonal(config, car_type))
    return VehicleMatrices(car_type, M, K, C, DOF_NAMES, tuple(els), geo, G)
