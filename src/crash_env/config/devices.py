"""Crash-energy devices: couplers, anti-climbers, stops, car-end crush zones
(paper Tables 2-3, Eq. 10-23; docs/model.md sections 5-7)."""

from __future__ import annotations

import math
from typing import Literal

from pydantic import model_validator

from .base import Fraction, NonNegative, Positive, Section, field
from .tables import ForceCrushCurve

__all__ = [
    "DEFAULT_SHEAR_TUBE_RATIO",
    "shear_force_for",
    "Buffer",
    "CollapseTube",
    "Instability",
    "Swing",
    "Coupler",
    "AntiClimber",
    "Stops",
    "TrapezoidSection",
    "OctagonSection",
    "CabEnd",
    "IntermediateEnd",
    "CarEnds",
    "Devices",
]


_CURVE_UNITS = "m, N"


class Buffer(Section):
    """Buffer (draft gear) stage of a coupler: linear k_b up to its stroke, or a tabulated loading
    curve (``curve``, docs/model.md 6a). Either way it unloads on its loading curve scaled by r,
    measured from the tube stroke consumed p (F_un = r F_buf(x - p), a friction draft gear's
    constant ratio of unloading to loading force), and its draft side is its loading curve
    mirrored, elastic."""

    stiffness: Positive = field("N/m", "k_b: buffer (draft gear) loading stiffness (with a curve: its secant, the "
                                       "last force over the last x)")
    stroke: Positive = field("m", "s_b: buffer stroke (with a curve: its last x)")
    unloading_ratio: Fraction = field("-", "r: unloading force over loading force at equal compression "
                                           "(0 < r <= 1): F_un = r F_buf(x - p)", gt=0)
    curve: ForceCrushCurve | None = field(
        _CURVE_UNITS, "buffer force F [N] over the buffer compression x [m] (a list of [x, F] points or a CSV file "
        "'x [m], F [N]', relative to the YAML file): the loading curve from F = 0 at x = 0, every segment rising, up "
        "to the stroke (its last x), where the transition to the tube starts; every slope below "
        "transition_stiffness; unloading r times the curve, draft side the curve mirrored; none: linear k_b",
        default=None)

    @model_validator(mode="before")
    @classmethod
    def _summary_from_curve(cls, data):
        if isinstance(data, dict) and data.get("curve") is not None:
            pts = _parse_named(data["curve"])
            data = _from_curve({**data, "curve": pts}, pts, {"stiffness": pts[-1][1] / pts[-1][0],
                                                             "stroke": pts[-1][0]},
                               {"stiffness": "secant, last force over last x", "stroke": "last x"})
        return data

    @model_validator(mode="after")
    def _curve_rules(self) -> "Buffer":
        pts = self.curve
        if pts is None:
            return self
        if pts[0][1] != 0.0:
            raise ValueError(f"curve: point 0: F = {pts[0][1]!r}: a buffer curve starts unloaded, F = 0 N")
        for i in range(1, len(pts)):
            if not pts[i][1] > pts[i - 1][1]:
                raise ValueError(f"curve: point {i}: F = {pts[i][1]!r} after {pts[i - 1][1]!r}: a buffer curve "
                                 "rises on every segment (its draft side and the series solve need a rising force)")
        return self

    @property
    def limit_force(self) -> float:
        """Buffer limit force F_b [N], where the transition to the tube starts: k_b s_b, or the
        curve's last force."""
        return self.curve[-1][1] if self.curve is not None else self.stiffness * self.stroke

    def steepest(self) -> float:
        """Steepest slope of the buffer's loading curve [N/m]: k_b, or the curve's steepest segment."""
        if self.curve is None:
            return self.stiffness
        pts = self.curve
        return max((pts[i][1] - pts[i - 1][1]) / (pts[i][0] - pts[i - 1][0]) for i in range(1, len(pts)))


def _from_curve(section, curve, fields: dict, what: str):
    """Fill the summary fields of a section with a curve (left out: the curve's values; given: they
    must agree), for the validators of CollapseTube and AntiClimber (mode "before")."""
    if not isinstance(section, dict) or section.get("curve") is None:
        return section
    out = dict(section)
    for name, value in fields.items():
        given = out.get(name)
        if given is None:
            out[name] = value
        elif isinstance(given, (int, float)) and not isinstance(given, bool) and not math.isclose(
                float(given), value, rel_tol=1e-12, abs_tol=0.0):
            raise ValueError(f"{name} = {given!r} and a curve: with a curve {name} is the curve's {what[name]} "
                             f"({value!r}); leave it out (null over a file it extends) or give that value")
    return out


def _parse_named(curve):
    """A curve's points, its problems prefixed with the field's name (config/tables.py)."""
    from .tables import parse_curve

    try:
        return parse_curve(curve)
    except ValueError as exc:
        raise ValueError(f"curve: {exc}") from None


class CollapseTube(Section):
    """Collapse tube: a constant crushing force over its stroke, or a tabulated force over the tube
    stroke (``curve``, docs/model.md 6a): the tube stage of the coupler's loading curve then
    follows the curve, unloading and reloading stay Eq. 21's."""

    force: Positive = field("N", "F_ct: crushing force of the collapse tube (with a curve: its largest force)")
    stroke: Positive = field("m", "s_ct: usable collapse-tube stroke (with a curve: its last x)")
    curve: ForceCrushCurve | None = field(
        _CURVE_UNITS, "tube force F [N] over the tube stroke x [m] (x from 0 to the stroke; a list of [x, F] "
        "points or a CSV file 'x [m], F [N]', relative to the YAML file): the tube stage of the loading curve; "
        "its first force must exceed the buffer limit force, the shearing force its largest; "
        "none: the constant force", default=None)

    @model_validator(mode="before")
    @classmethod
    def _summary_from_curve(cls, data):
        if isinstance(data, dict) and data.get("curve") is not None:
            pts = _parse_named(data["curve"])
            data = _from_curve({**data, "curve": pts}, pts, {"force": max(f for _, f in pts), "stroke": pts[-1][0]},
                               {"force": "largest force", "stroke": "last x"})
        return data

    @property
    def trigger_force(self) -> float:
        """Force at which the tube starts crushing [N]: the curve's first force, else F_ct."""
        return self.curve[0][1] if self.curve is not None else self.force


class Instability(Section):
    """Post-overload force of a buckled intermediate coupler: a drop from the force reached at
    overload to a residual level over a further stroke (shape of Zhang et al. 2023; paper Fig. 8
    lost)."""

    residual_ratio: Fraction = field("-", "residual force over the force at overload")
    drop_stroke: Positive = field("m", "stroke over which the force falls to the residual level")
    deflection_angle: NonNegative = field(
        "rad", "angle by which a buckled coupler's force leaves its bar axis, towards the side of the joint's "
        "misalignment and bounded by the horizontal swing limit")
    buckling_side: Literal["misalignment", "left", "right"] = field(
        "", "side a buckled coupler turns to: 'misalignment' follows the joint's actual horizontal kink, and an "
        "exactly aligned joint takes the seeded imperfection side; 'left' / 'right' force one side (+y / -y)",
        default="misalignment")
    imperfection_seed: int = field(
        "", "seed of the imperfection side (+y or -y, per coupler) used when a joint buckles exactly aligned",
        default=0, ge=0)


class Swing(Section):
    """Swing of the coupler bar about its pivots relative to each carbody (docs/model.md 6, coupler
    geometry): centring springs, stops at the swing limits, optional pivot friction."""

    vertical_limit: Positive = field("rad", "largest pitch of the bar relative to a carbody before its stop", lt=1.0)
    horizontal_limit: Positive = field("rad", "largest yaw of the bar relative to a carbody before its stop", lt=1.0)
    stop_stiffness: Positive = field("N m/rad", "torsional stiffness of the swing stops beyond the limits")
    vertical_centring: NonNegative = field("N m/rad", "torsional stiffness centring the bar vertically (support springs)")
    horizontal_centring: NonNegative = field("N m/rad", "torsional stiffness centring the bar horizontally (plunger springs)")
    pivot_friction: NonNegative = field(
        "-", "friction coefficient of the spherical pivot: one friction torque vector of at most mu |F| r against "
        "the bar's turning relative to the carbody", default=0.1)
    pivot_radius: Positive = field("m", "radius r of the pivot's friction torque", default=0.1)


#: Table 2: shearing force 1.55 MN over tube force 1.50 MN.
DEFAULT_SHEAR_TUBE_RATIO = 1.55 / 1.50


def shear_force_for(tube_force: float, ratio: float = DEFAULT_SHEAR_TUBE_RATIO) -> float:
    """Shearing force [N] that follows the collapse-tube force [N] (docs/model.md, couplers).

    A coupler whose tube force reaches its shearing force shears before the tube collapses and
    absorbs almost nothing (Table 4 schemes 5 and 6 against Table 2's 1.55 MN). The project's
    rule: designs that change the tube force scale the shearing force with it, keeping Table 2's
    ratio 1.55 / 1.50; a config written by hand with ``shear_force <= collapse_tube.force`` is
    refused by :class:`Coupler`'s validator below.
    """
    if not (math.isfinite(tube_force) and tube_force > 0):
        raise ValueError(f"tube_force = {tube_force!r}: must be a finite force > 0 N")
    if not (math.isfinite(ratio) and ratio > 1.0):
        raise ValueError(f"ratio = {ratio!r}: shearing force over tube force must be > 1")
    return float(tube_force) * float(ratio)


class Carrier(Section):
    """Vertical support under a coupler's shank (docs/model.md 6, coupler carrier): push-only,
    it holds the shank up against its own carbody once the shank has sunk by its clearance."""

    distance: Positive = field("m", "distance of the carrier ahead of the coupler's pivot, along the shank")
    clearance: NonNegative = field("m", "vertical play between the shank and the carrier at rest")
    stiffness: Positive = field("N/m", "vertical stiffness of the carrier")
    strength: Positive = field("N", "largest vertical force the carrier transmits (it yields at constant force beyond)")
    friction: NonNegative = field("-", "friction coefficient of the shank sliding sideways on the carrier", default=0.0)


class Coupler(Section):
    height: Positive = field("m", "height of the coupler axis above the rail top")
    length: Positive = field("m", "length from the carbody end plane to the coupling face (per car)")
    pivot_setback: Positive = field("m", "distance of the coupler's pivot behind the carbody end plane (the bar runs pivot to pivot)")
    swing: Swing
    buffer: Buffer
    collapse_tube: CollapseTube
    transition_stiffness: Positive = field("N/m", "k_t: slope from buffer limit to tube force and of unload transition")
    rigid_stiffness: Positive = field("N/m", "k_r: slope after the tube stroke is used up")
    shear_force: Positive = field("N", "force at which the coupler shears off")
    overload: Literal["shear", "instability"] = field("", "behaviour once the overload force is reached")
    instability: Instability
    carrier: Carrier | None = field("", "vertical support under the shank (none: only the pivot holds the bar)",
                                    default=None)

    @model_validator(mode="after")
    def _curve_consistent(self) -> "Coupler":
        problems = []
        fb = self.buffer.limit_force
        fb_name = "the last force of buffer.curve" if self.buffer.curve is not None else \
            "buffer.stiffness * buffer.stroke"
        if self.collapse_tube.curve is not None and self.collapse_tube.trigger_force <= fb:
            problems.append(
                f"collapse_tube.curve: first force {self.collapse_tube.trigger_force}: must exceed the buffer limit "
                f"force {fb_name} = {fb} N (the tube triggers after the buffer)"
            )
        elif self.collapse_tube.force <= fb:
            problems.append(
                f"collapse_tube.force = {self.collapse_tube.force}: must exceed the buffer limit force "
                f"{fb_name} = {fb} N (the tube triggers after the buffer)"
            )
        if self.buffer.curve is not None:
            pts = self.buffer.curve
            for i in range(1, len(pts)):
                slope = (pts[i][1] - pts[i - 1][1]) / (pts[i][0] - pts[i - 1][0])
                if not slope < self.transition_stiffness:
                    problems.append(
                        f"buffer.curve: segment {i - 1}-{i} rises at {slope:.6g} N/m: must be below "
                        f"transition_stiffness = {self.transition_stiffness} N/m (unloading must lie below loading)")
                    break
        elif self.transition_stiffness <= self.buffer.stiffness:
            problems.append(
                f"transition_stiffness = {self.transition_stiffness}: must exceed buffer.stiffness = "
                f"{self.buffer.stiffness} N/m (unloading must lie below loading)"
            )
        if self.rigid_stiffness < self.transition_stiffness:
            problems.append(
                f"rigid_stiffness = {self.rigid_stiffness}: must be >= transition_stiffness = "
                f"{self.transition_stiffness} N/m"
            )
        if self.shear_force <= self.collapse_tube.force:
            problems.append(
                f"shear_force = {self.shear_force}: must exceed collapse_tube.force = "
                f"{self.collapse_tube.force} N"
                f"{' (the largest force of collapse_tube.curve)' if self.collapse_tube.curve is not None else ''}"
                ", or the coupler shears before its tube collapses "
                "(use crash_env.shear_force_for(tube_force), Table 2 ratio 1.55/1.50)"
            )
        if self.instability.deflection_angle > self.swing.horizontal_limit:
            problems.append(
                f"instability.deflection_angle = {self.instability.deflection_angle}: must not exceed "
                f"swing.horizontal_limit = {self.swing.horizontal_limit} rad (a buckled coupler turns within its swing limits)"
            )
        bar = 2.0 * (self.length + self.pivot_setback)
        travel = self.total_travel()
        if bar - travel < BAR_MIN_REMAINING:
            problems.append(
                f"pivot_setback = {self.pivot_setback}, length = {self.length}: the pivot-to-pivot bar "
                f"2 (length + pivot_setback) = {bar:.3f} m must exceed the coupler's total travel {travel:.3f} m "
                f"(buffer, transition, tube, post-overload drop) by at least {BAR_MIN_REMAINING} m, or the bar "
                "shortens towards nothing and its transverse stiffness F/L diverges"
            )
        if problems:
            raise ValueError("; ".join(problems))
        return self

    def total_travel(self) -> float:
        """Compression at which the coupler's characteristic has been run through [m]: buffer,
        transition, collapse tube, rigid stage up to the overload force, and (instability) the
        drop stroke. A pair of heading couplers travels twice this."""
        fb = self.buffer.limit_force
        ct = self.collapse_tube
        x = self.buffer.stroke + (ct.trigger_force - fb) / self.transition_stiffness + ct.stroke
        end_force = ct.curve[-1][1] if ct.curve is not None else ct.force
        x += max(self.shear_force - end_force, 0.0) / self.rigid_stiffness
        if self.overload == "instability":
            x += self.instability.drop_stroke
        return x


#: least length [m] the pivot-to-pivot bar keeps at the coupler's full travel (Coupler validator)
BAR_MIN_REMAINING = 0.5


class AntiClimber(Section):
    """Anti-climber of a cab end: Eq. 22 (elastic k_a up to F_s, steady F_s over d_s), or a tabulated
    crush curve (``curve``, docs/model.md 6a); either way it unloads and reloads with k_a."""

    height: Positive = field("m", "height of the anti-climber teeth above the rail top")
    protrusion: NonNegative = field("m", "distance by which the anti-climber face stands ahead of the cab end plane")
    steady_force: Positive = field("N", "F_s: steady crushing force (with a curve: its largest force)")
    stroke: Positive = field("m", "d_s: crushing stroke (with a curve: its last x, the whole stroke)")
    curve: ForceCrushCurve | None = field(
        _CURVE_UNITS, "crush force F [N] of one anti-climber over its own compression x [m] from face contact (a "
        "list of [x, F] points or a CSV file 'x [m], F [N]', relative to the YAML file); starts at F = 0, no "
        "slope above contact_stiffness (the unloading slope); its last x is the stroke, beyond it a solid "
        "block; none: Eq. 22", default=None)
    contact_stiffness: Positive = field("N/m", "k_a: contact stiffness")
    interlock_stiffness: Positive = field("N/m", "vertical stiffness of engaged teeth")
    interlock_release_force: Positive = field("N", "vertical force at which engaged teeth let go (tooth strength)")
    plate_height: Positive = field(
        "m", "height of the toothed plates: the faces carry load only while their vertical offset is below it")

    @model_validator(mode="before")
    @classmethod
    def _summary_from_curve(cls, data):
        if isinstance(data, dict) and data.get("curve") is not None:
            pts = _parse_named(data["curve"])
            data = _from_curve({**data, "curve": pts}, pts,
                               {"steady_force": max(f for _, f in pts), "stroke": pts[-1][0]},
                               {"steady_force": "largest force", "stroke": "last x"})
        return data

    @model_validator(mode="after")
    def _curve_fits_unloading(self) -> "AntiClimber":
        if self.curve is None:
            return self
        pts = self.curve
        if pts[0][1] != 0.0:
            raise ValueError(f"curve: point 0: F = {pts[0][1]!r}: an anti-climber curve starts unloaded, F = 0 N")
        for i in range(1, len(pts)):
            slope = (pts[i][1] - pts[i - 1][1]) / (pts[i][0] - pts[i - 1][0])
            if slope > self.contact_stiffness * (1.0 + 1e-12):
                raise ValueError(
                    f"curve: segment {i - 1}-{i} rises at {slope:.6g} N/m: must not exceed contact_stiffness = "
                    f"{self.contact_stiffness} N/m (it unloads with that slope; a steeper loading would give back "
                    "more than it took)")
        return self


class Stops(Section):
    stiffness: Positive = field("N/m", "k_b of Eq. 23 (all stops)")
    secondary_lateral_clearance: NonNegative = field("m", "delta of the secondary lateral stop")
    secondary_vertical_clearance: NonNegative = field("m", "delta of the secondary vertical bump stop (compression of the air spring)")
    secondary_vertical_extension_clearance: NonNegative = field(
        "m", "delta of the secondary lifting stop (extension of the air spring beyond its static height)")
    primary_vertical_clearance: NonNegative = field("m", "delta of the primary vertical bump stop (compression)")
    primary_vertical_extension_clearance: NonNegative = field(
        "m", "delta of the primary lifting stop (axle box below the frame beyond the static height)")


class TrapezoidSection(Section):
    """Symmetric trapezoid: half-width a at the top, b at the bottom, height h (Table 3)."""

    a: Positive = field("m", "top half-width")
    b: Positive = field("m", "bottom half-width")
    h: Positive = field("m", "height")


class OctagonSection(Section):
    """Intermediate-end section: trapezoid a->b over h1, rectangle of half-width b over h2,
    trapezoid b->e over h3, from top to bottom (Table 3)."""

    a: Positive = field("m", "top half-width")
    b: Positive = field("m", "middle half-width")
    e: Positive = field("m", "bottom half-width")
    h1: Positive = field("m", "height of the top trapezoid")
    h2: Positive = field("m", "height of the rectangle")
    h3: Positive = field("m", "height of the bottom trapezoid")


class CrushZone(Section):
    length: Positive = field("m", "l: crush-zone length (usable crush); beyond it the survival structure")
    survival_stiffness: Positive = field(
        "N/m", "stiffness of the survival structure behind the crush zone: past the zone's length the end's force "
        "rises from the crush zone's steady force with this slope", default=1.0e8)
    volume_ratio: Positive = field("-", "material volume over enclosed volume", le=1.0)
    section_bottom_height: Positive = field("m", "height of the section's lowest edge above the rail top")
    curve: ForceCrushCurve | None = field(
        _CURVE_UNITS, "crush force F [N] of one end over its crush x [m] with the sections aligned (a list of [x, F] "
        "points or a CSV file 'x [m], F [N]', relative to the YAML file); starts at F = 0; the force scales with "
        "the overlap area over the aligned one, and beyond the last point the last segment goes on (never "
        "falling): it replaces Eq. 10's envelope (peak_force, transition_crush, the steady ratio, length and "
        "survival_stiffness), the contact still unloads and reloads with Eq. 10's K_el (at least the curve's "
        "steepest slope); none: Eq. 10", default=None)

    @model_validator(mode="after")
    def _curve_rules(self) -> "CrushZone":
        pts = self.curve
        if pts is None:
            return self
        if pts[0][1] != 0.0:
            raise ValueError(f"curve: point 0: F = {pts[0][1]!r}: a crush-zone curve starts unloaded, F = 0 N")
        if pts[-1][1] < pts[-2][1]:
            raise ValueError(f"curve: last point F = {pts[-1][1]!r} below {pts[-2][1]!r}: the last segment goes on "
                             "beyond the curve and must not fall (the force would turn negative)")
        return self


class CabEnd(CrushZone):
    front_section: TrapezoidSection
    rear_section: TrapezoidSection


class IntermediateEnd(CrushZone):
    section: OctagonSection


class CarEnds(Section):
    youngs_modulus: Positive = field("Pa", "E of the carbody material")
    poisson_ratio: Positive = field("-", "nu of the carbody material", lt=0.5)
    case_coefficient: Positive = field("-", "gamma of Eq. 10")
    peak_force: Positive = field("N", "P_max: force at the end of the elastic stage")
    transition_crush: Positive = field("m", "x_t2 - x_t1: crush over which the force falls to the steady level")
    friction: NonNegative = field("-", "friction coefficient between sliding car ends")
    friction_regularisation_speed: Positive = field(
        "m/s", "sliding speed below which car-end friction is scaled down smoothly (v / sqrt(v^2 + v_reg^2))"
    )
    steady_ratio_max: Positive = field(
        "-", "largest steady-state coefficient eta (steady force over P_max) the crush zone may take; the fits of "
        "Eq. 16-20 outside their range can exceed 1 (a plateau above the peak): 1 caps the plateau at P_max",
        default=1.0)
    contact_damping_ratio: NonNegative = field(
        "-", "damping ratio zeta of the car-end contact's elastic (unloading and reloading) branch: c = 2 zeta "
        "sqrt(K_el m_red), m_red the two carbodies' reduced mass", default=0.0)
    cab: CabEnd
    intermediate: IntermediateEnd


class Devices(Section):
    heading_coupler: Coupler
    intermediate_coupler: Coupler
    anti_climber: AntiClimber = field("", "anti-climber at each cab end (the heading interface)")
    stops: Stops

    @model_validator(mode="after")
    def _heading_couplers_shear(self) -> "Devices":
        if self.heading_coupler.overload != "shear":
            raise ValueError(
                "heading_coupler.overload = "
                f"{self.heading_coupler.overload!r}: heading couplers shear off (paper section 3.3); "
                "only intermediate couplers may go unstable"
            )
        hc = self.heading_coupler
        bar = 2.0 * (hc.length + hc.pivot_setback)
        travel = 2.0 * hc.total_travel()
        if bar - travel < BAR_MIN_REMAINING:
            raise ValueError(
                f"heading_coupler: the locked pair's pivot-to-pivot bar 2 (length + pivot_setback) = {bar:.3f} m "
                f"must exceed the pair's total travel {travel:.3f} m by at least {BAR_MIN_REMAINING} m"
            )
        return self
