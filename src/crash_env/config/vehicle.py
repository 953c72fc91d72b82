"""Vehicle, bogie, suspension and trainset sections (paper Tables A2, A3; docs/model.md sections 1-2).

Axes of every body frame: x forward (the moving trainset's direction of travel), y to the left,
z up; roll about x, pitch about y, yaw about z. Heights are above the top of the rail.
"""

from __future__ import annotations

from typing import Any, ClassVar, Literal

from pydantic import model_validator

from .base import NonNegative, Positive, Section, field
from .devices import AntiClimber, CabEnd, Coupler
from .partners import Obstacle, SideBuffers

__all__ = [
    "RigidBody",
    "Wheelset",
    "BogieType",
    "CarEnd",
    "CarType",
    "Axes",
    "SpringDamper",
    "PrimarySuspension",
    "SecondarySuspension",
    "TractionRod",
    "AntiRollBar",
    "YawDamper",
    "Suspension",
    "CarPlacement",
    "StandingTrainset",
    "PARTNERS",
    "Trainset",
    "Trainsets",
    "MAX_CARS",
]

#: Most cars per trainset: the longest passenger formations run 16 cars (e.g. CR400AF-B, ICE 4, Shinkansen
#: N700); nothing in the model is sized by it (no array has a car count fixed in advance), the bound keeps a
#: mistyped composition from packing a train of hundreds of cars.
MAX_CARS = 16


class RigidBody(Section):
    """Mass and principal moments of inertia about the body's centre of gravity."""

    mass: Positive = field("kg", "mass")
    roll_inertia: Positive = field("kg m^2", "moment of inertia about x (I_x)")
    pitch_inertia: Positive = field("kg m^2", "moment of inertia about y (I_y)")
    yaw_inertia: Positive = field("kg m^2", "moment of inertia about z (I_z)")


class Wheelset(Section):
    """A wheelset has no pitch (spin) degree of freedom of its own in the 38-DOF model (Eq. 3): it
    rolls, its spin slaved to its forward speed (Omega = v / r0, the bogie type's wheel_radius), so
    its spin inertia adds I_wy / r0^2 to its longitudinal inertia (docs/model-notes.md, "Wheelset
    spin inertia")."""

    mass: Positive = field("kg", "mass")
    roll_inertia: Positive = field("kg m^2", "moment of inertia about x (I_wx)")
    yaw_inertia: Positive = field("kg m^2", "moment of inertia about z (I_wz)")
    spin_inertia: NonNegative = field(
        "kg m^2", "moment of inertia about the axle (I_wy), of everything that turns with the wheels (rolling: adds "
        "I_wy / r0^2 to the longitudinal inertia; 0 leaves the spin out, as the paper's Eq. 2 does)")


class BogieType(Section):
    frame: RigidBody
    wheelset: Wheelset
    half_wheelbase: Positive = field("m", "l_bg: longitudinal distance frame centre to axle")
    wheel_radius: Positive = field("m", "nominal rolling radius r0 of the wheels")


class CarEnd(Section):
    """One end of a carbody: where its crush zone, coupler and anti-climber sit."""

    #: the schema a block of the end's own devices is read against (key names, units, suggestions);
    #: crush_zone: a cab zone's (an intermediate zone's keys are the same but ``section``)
    OWN_BLOCKS: ClassVar[dict] = {"coupler": Coupler, "anti_climber": AntiClimber, "crush_zone": CabEnd}

    kind: Literal["cab", "intermediate"] = field("", "crush-zone section type (paper Table 3)")
    distance: Positive = field("m", "longitudinal distance from the carbody CG to the end plane")
    coupler: dict[str, Any] | None = field(
        "", "this end's own coupler: keys of a coupler block (devices.heading_coupler's schema) that replace, one "
        "by one, those of the default of the interface the end meets (devices.heading_coupler at the heading "
        "interface, devices.intermediate_coupler between cars); a key left out follows that default. At the "
        "heading interface the two ends' couplers act in series; between cars the coupler is one device, so "
        "both ends must give the same characteristic (only height, length and pivot_setback may differ)",
        default=None)
    anti_climber: dict[str, Any] | None = field(
        "", "this end's own anti-climber (used where the end meets the heading interface): keys of an "
        "anti-climber block replacing those of devices.anti_climber; the two of the heading interface act in "
        "series (contact stiffnesses in series, strokes added), so they must share steady_force, "
        "interlock_stiffness, interlock_release_force and plate_height", default=None)
    crush_zone: dict[str, Any] | None = field(
        "", "this end's own crush zone: keys replacing those of car_ends.cab where the end meets the heading "
        "interface, car_ends.intermediate between cars. The two ends of an interface are one contact law in "
        "series: they may differ in length (added) and survival_stiffness (in series) only", default=None)


class CarType(Section):
    carbody: RigidBody
    carbody_cg_height: Positive = field("m", "height of the carbody CG above the rail top")
    bogie_half_spacing: Positive = field("m", "l_cb: longitudinal distance carbody CG to bogie centre")
    front_bogie: str = field("", "bogie type (key of bogie_types) under the front end")
    rear_bogie: str = field("", "bogie type (key of bogie_types) under the rear end")
    front_end: CarEnd
    rear_end: CarEnd

    @model_validator(mode="after")
    def _ends_beyond_bogies(self) -> "CarType":
        for name in ("front_end", "rear_end"):
            end = getattr(self, name)
            if end.distance <= self.bogie_half_spacing:
                raise ValueError(
                    f"{name}.distance = {end.distance} m must exceed bogie_half_spacing = "
                    f"{self.bogie_half_spacing} m (the car end lies beyond the bogie centre)"
                )
        return self


class Axes(Section):
    """A value per translational direction of the track frame."""

    x: NonNegative = field("", "longitudinal")
    y: NonNegative = field("", "lateral")
    z: NonNegative = field("", "vertical")


class SpringDamper(Section):
    stiffness: Axes = field("N/m", "stiffness of one spring, per direction")
    damping: Axes = field("N s/m", "damping of one spring, per direction")


class PrimarySuspension(SpringDamper):
    """Two primary springs per wheelset (axle boxes), between wheelset centre and frame."""

    lateral_half_spacing: Positive = field("m", "d_ps: half the lateral distance of the two springs")
    frame_lever: Positive = field("m", "h_bgp: height of the frame CG above the primary springs")


class SecondarySuspension(SpringDamper):
    """Two secondary (air) springs per bogie, at the bogie centre, left and right."""

    lateral_half_spacing: Positive = field("m", "d_ss: half the lateral distance of the two springs")
    carbody_lever: Positive = field("m", "h_cb: depth of the spring's carbody seat below the carbody CG")
    frame_lever: NonNegative = field("m", "h_bgs: height of the spring's frame seat above the frame CG")


class TractionRod(Section):
    """One longitudinal traction rod per bogie, carbody centre pin to frame."""

    stiffness: Positive = field("N/m", "k_trx: longitudinal stiffness")
    damping: NonNegative = field("N s/m", "longitudinal damping of the rod's bushings")
    carbody_lever: Positive = field("m", "h_trc: depth of the carbody attachment below the carbody CG")
    frame_lever: float = field("m", "h_trb: depth of the frame attachment below the frame CG (negative: above)", allow_inf_nan=False)


class AntiRollBar(Section):
    stiffness: NonNegative = field("N m/rad", "k_ar: torsional stiffness on carbody-frame relative roll")


class YawDamper(Section):
    """Two longitudinal yaw dampers per bogie (linear equivalent)."""

    damping: NonNegative = field("N s/m", "damping of one damper")
    lateral_half_spacing: Positive = field("m", "half the lateral distance of the two dampers")


class Suspension(Section):
    primary: PrimarySuspension
    secondary: SecondarySuspension
    traction_rod: TractionRod
    anti_roll_bar: AntiRollBar
    yaw_damper: YawDamper


class CarPlacement(Section):
    name: str = field("", "label of the car in results (e.g. A1)")
    type: str = field("", "car type (key of car_types)")
    reversed: bool = field("", "True when the car's front end faces away from the colliding end", default=False)


class Trainset(Section):
    cars: list[CarPlacement] = field(
        "", f"cars from the colliding end outward, 1 to {MAX_CARS}; each its own car type (mass, inertias, bogies, "
        "ends and the devices its ends carry); the two trainsets may differ")

    @model_validator(mode="after")
    def _car_count(self) -> "Trainset":
        n = len(self.cars)
        if not 1 <= n <= MAX_CARS:
            raise ValueError(f"cars lists {n} cars: a trainset has 1 to {MAX_CARS} cars")
        return self


#: what the moving unit collides with (``trainsets.standing.partner``; docs/model.md 8b)
PARTNERS = ("train", "rigid_wall", "wagon", "obstacle")


class StandingTrainset(Trainset):
    """The standing side of the scenario: a trainset (``partner: train``, its ``cars``) or another
    collision partner (docs/model.md 8b)."""

    partner: Literal["train", "rigid_wall", "wagon", "obstacle"] = field(
        "", "what the moving unit collides with: 'train' (the cars listed here, at rest), 'rigid_wall' (the "
        "crash-zone test: a fixed rigid plane that the moving unit's heading coupler, anti-climbers and cab end "
        "meet, nothing of it moving or deforming; cars is left out: the wall stands in as one held car, the mirror "
        "of the moving unit's lead car, with rigid devices), 'wagon' (one car, listed in cars, of a car type with "
        "the wagon's mass on its bogies; its end a rigid headstock plane with two side buffers, see buffers), "
        "'obstacle' (EN 15227 scenario 3: a deformable road vehicle at a level crossing, see obstacle; cars is left "
        "out: it stands in as one car of the moving lead car's type with only its carbody's x free and its "
        "obstacle's mass, its face touching the unit's cab end)",
        default="train")
    obstacle: Obstacle | None = field(
        "", "the deformable obstacle of an 'obstacle' partner (required there, refused for the other partners)",
        default=None)
    buffers: SideBuffers | None = field(
        "", "the side buffers of a 'wagon' partner (required there, refused for the other partners)", default=None)

    @model_validator(mode="after")
    def _partner_rules(self) -> "StandingTrainset":
        if self.partner == "wagon":
            if self.buffers is None:
                raise ValueError("buffers: missing: partner 'wagon' needs its side buffers (height, spacing, "
                                 "stroke, curve)")
            if len(self.cars) != 1:
                raise ValueError(f"cars lists {len(self.cars)} cars: partner 'wagon' is one car (its car type "
                                 "carries the wagon's mass on its bogies)")
        elif self.buffers is not None:
            raise ValueError(f"buffers: given for partner {self.partner!r}: side buffers belong to partner 'wagon'")
        if self.partner == "obstacle" and self.obstacle is None:
            raise ValueError("obstacle: missing: partner 'obstacle' needs its obstacle (mass, face_bottom, face_top, "
                             "width, lateral_offset, curve, unloading_stiffness, road_friction)")
        if self.partner != "obstacle" and self.obstacle is not None:
            raise ValueError(f"obstacle: given for partner {self.partner!r}: it belongs to partner 'obstacle'")
        return self


class Trainsets(Section):
    moving: Trainset
    standing: StandingTrainset

    @model_validator(mode="before")
    @classmethod
    def _partner_stand_in(cls, data: Any) -> Any:
        """A rigid wall's stand-in car (the mirror of the moving unit's lead car), written in where
        ``standing.cars`` is left out; given cars must be that car (a dumped config reloads)."""
        if not isinstance(data, dict):
            return data
        st, mv = data.get("standing"), data.get("moving")
        partner = st.get("partner", "train") if isinstance(st, dict) else None
        if partner not in ("rigid_wall", "obstacle") or not isinstance(mv, dict):
            return data
        lead = (mv.get("cars") or [None])[0]
        if isinstance(lead, CarPlacement):
            lead = lead.model_dump()
        if not isinstance(lead, dict) or "type" not in lead:
            return data  # the moving trainset's own errors name it
        name = "wall" if partner == "rigid_wall" else "obstacle"
        stand_in = {"name": name, "type": lead["type"], "reversed": bool(lead.get("reversed", False))}
        cars = st.get("cars")
        if cars is not None:
            given = [c.model_dump() if isinstance(c, CarPlacement) else c for c in cars]
            if (len(given) != 1 or not isinstance(given[0], dict) or given[0].get("type") != stand_in["type"]
                    or bool(given[0].get("reversed", False)) != stand_in["reversed"]):
                raise ValueError(
                    f"trainsets.standing.cars = {cars!r}: with partner {partner!r} leave cars out (the {name} stands "
                    f"in as one car of the moving unit's lead type {stand_in['type']!r}, reversed "
                    f"{stand_in['reversed']}, the mirror of its end); rule: no cars, or exactly that one")
            return data
        return {**data, "standing": {**st, "cars": [stand_in]}}
