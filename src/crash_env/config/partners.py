"""Collision partners other than a train: the side buffers of a wagon, a deformable obstacle
(docs/model.md 8b).

The partner types themselves (``trainsets.standing.partner``: train, rigid_wall, wagon, obstacle) are a field
of the standing trainset (config/vehicle.py); a wagon's body is a car type like any other (its
carbody mass, its bogies), its front end a rigid headstock plane that carries two side buffers.
"""

from __future__ import annotations

from pydantic import model_validator

from .base import NonNegative, Positive, Section, field
from .devices import BAR_MIN_REMAINING, Coupler
from .tables import ForceCrushCurve

__all__ = ["SideBuffers", "WAGON_MASS", "WAGON_BUFFER_CURVE", "WAGON_BUFFERS", "wagon_partner", "wagon_overrides",
           "Obstacle", "OBSTACLE_MASS", "OBSTACLE_CURVE", "OBSTACLE", "obstacle_overrides"]


class SideBuffers(Section):
    """A wagon's two side buffers at its end facing the moving unit: push only, elastic, each on
    its loading ``curve``, side by side (twice one buffer's force). Their heads stand ``stroke``
    ahead of the wagon's end plane (the headstock with the buffer casings): a buffer used up is
    solid, and the unit's faces meet that rigid plane. They meet the moving unit's anti-climber
    (docs/model.md 8b), in series with it."""

    height: Positive = field("m", "height of the buffer centres above the rail (UIC 527-1: 0.940-1.065 m); the "
                                  "buffers must lie within the moving unit's anti-climber plate")
    spacing: Positive = field("m", "lateral distance of the two buffer centres (UIC 527-1: 1.750 m)")
    stroke: Positive = field("m", "travel of a buffer head from rest to solid: its protrusion ahead of the wagon's "
                                  "end plane; the curve's last x")
    curve: ForceCrushCurve = field(
        "m, N", "one buffer's loading curve: [x, F] points (x from 0 to the stroke, F from 0, increasing) or a CSV "
                "file 'x [m], F [N]'; unloading and reloading on it (an elastic spring buffer)")

    @model_validator(mode="after")
    def _rules(self) -> "SideBuffers":
        problems = []
        if self.curve[0][1] != 0.0:
            problems.append(f"curve: point 0: F = {self.curve[0][1]!r}: a buffer's curve starts at F = 0 N")
        for i in range(1, len(self.curve)):
            if not self.curve[i][1] > self.curve[i - 1][1]:
                problems.append(f"curve: point {i}: F = {self.curve[i][1]!r} after {self.curve[i - 1][1]!r}: a "
                                "buffer's force must increase strictly (an elastic spring to its stroke)")
                break
        if self.curve[-1][0] != self.stroke:
            problems.append(f"stroke = {self.stroke!r}: must be the curve's last x {self.curve[-1][0]!r} (the head "
                            "goes solid there)")
        if problems:
            raise ValueError("; ".join(problems))
        return self


# ---- the EN 15227 C-I scenario 2 wagon ------------------------------------------------------------------
# [secondary: railway-impact-simulator] data/en15227/ of the open 1-D simulator (MIT licence, copied
# with its notice into data/en15227/ of this repository): partners.yaml EN15227_2011_C1_wagon_80t
# (80 t rigid mass), interfaces.yaml EN15227_2011_C1_side_buffers_pair (the pair linear to 1.18 MN at
# 0.105 m). [UIC 527-1] buffer centres 1750 mm apart, 940-1065 mm above the rail (summary at
# railwaynews.net, "UIC Leaflet 527-1"); [UIC 526-1] wagon buffers with a stroke of 105 mm.
WAGON_MASS = 80000.0  #: [kg] [secondary: railway-impact-simulator] the whole wagon
#: one buffer's envelope: half the pair's force at each x [secondary: railway-impact-simulator]
WAGON_BUFFER_CURVE = ((0.0, 0.0), (0.105, 0.59e6))
WAGON_BUFFERS = {
    "height": 1.0,  # [assumption] within UIC 527-1's 0.940-1.065 m (worn wheels, load), its middle
    "spacing": 1.75,  # [UIC 527-1]
    "stroke": 0.105,  # [UIC 526-1] and the secondary source's last x
    # [assumption] elastic: the secondary source gives the loading line only; ring-spring and
    # hydraulic buffers give back 35-70 % of what they store, a linear spring all of it
    "curve": [list(p) for p in WAGON_BUFFER_CURVE],
}
#: the wagon's body [assumption]: a 14 m long, 2.9 m wide, 2.5 m high box of uniform density (a
#: loaded four-axle flat or hopper wagon; inertias +/-30 % between designs), on two bogies 9 m apart
WAGON_BOX = {"length": 12.5, "width": 2.9, "height": 2.5, "bogie_half_spacing": 4.5, "end_distance": 7.0,
             "cg_height": 1.75}  # cg: [assumption] loaded wagon 1.5-2.2 m; the running gear's seat rule holds


def wagon_partner(raw: dict, car_type: str = "en15227_wagon") -> dict:
    """``raw`` (a config as a mapping, e.g. ``Config.model_dump()``) with the EN 15227 scenario 2
    partner as its standing side: the 80 t wagon on the moving lead car's bogie type (the only
    running gear with data in the config [assumption]), its end a rigid headstock plane with the two
    side buffers above (docs/model.md 8b). The returned mapping is validated as any config."""
    out = dict(raw)
    lead = raw["trainsets"]["moving"]["cars"][0]["type"]
    bogie = raw["car_types"][lead]["front_bogie"]
    bt = raw["bogie_types"][bogie]
    body = WAGON_MASS - 2.0 * (bt["frame"]["mass"] + 2.0 * bt["wheelset"]["mass"])
    b = WAGON_BOX
    box = lambda p, q: body * (p * p + q * q) / 12.0  # noqa: E731
    # the bar the unit's coupler pushes on the draw hook ends behind the hook's face: a coupler block
    # over the heading default is checked as one, so it must outlast that coupler's travel
    travel = Coupler.model_validate(raw["devices"]["heading_coupler"]).total_travel()
    setback = max(0.5, 0.5 * (travel + BAR_MIN_REMAINING) - 0.1 + 0.05)
    out["car_types"] = {**raw["car_types"], car_type: {
        "carbody": {"mass": body, "roll_inertia": box(b["width"], b["height"]),
                    "pitch_inertia": box(b["length"], b["height"]), "yaw_inertia": box(b["length"], b["width"])},
        "carbody_cg_height": b["cg_height"], "bogie_half_spacing": b["bogie_half_spacing"],
        "front_bogie": bogie, "rear_bogie": bogie,
        # the end facing the unit: its coupler block places the headstock [assumption]: the unit's
        # coupler head meets the headstock (the draw hook's face) 0.1 m ahead of the buffer casings;
        # the bar it pushes ends at least 0.5 m behind that face (the bar's transverse stiffness
        # F / L needs a length beyond the coupler's travel: config/devices.py BAR_MIN_REMAINING)
        "front_end": {"kind": "cab", "distance": b["end_distance"],
                      "coupler": {"length": 0.1, "pivot_setback": setback}},
        "rear_end": {"kind": "intermediate", "distance": b["end_distance"]}}}
    out["trainsets"] = {**raw["trainsets"], "standing": {
        "partner": "wagon", "cars": [{"name": "wagon", "type": car_type}], "buffers": dict(WAGON_BUFFERS)}}
    return out


def wagon_overrides(config, car_type: str = "en15227_wagon") -> dict:
    """The dotted overrides (``load_config(config, overrides)``) that make ``config``'s standing
    side the EN 15227 scenario 2 wagon of :func:`wagon_partner`: the car types with the wagon's
    added (an override replaces a whole mapping; it adds no key) and the standing trainset."""
    raw = wagon_partner(config.model_dump(), car_type)
    return {"car_types": raw["car_types"], "trainsets.standing": raw["trainsets"]["standing"]}


class Obstacle(Section):
    """A deformable obstacle at a level crossing (EN 15227 C-I scenario 3: a lorry), standing on the
    road ahead of the moving unit (docs/model.md 8b). It is one rigid mass free in x only, off the
    rails (no running gear, no suspension acting on it), its front a rectangular face that crushes on
    its own loading ``curve`` in series with the moving unit's cab crush zone; the unit's heading
    coupler and anti-climber do not meet it. Coulomb friction ``road_friction`` m g against its
    sliding on the road."""

    mass: Positive = field("kg", "the whole obstacle's mass")
    face_bottom: float = field("m", "height of the face's lower edge above the rail top", allow_inf_nan=False)
    face_top: Positive = field("m", "height of the face's upper edge above the rail top")
    width: Positive = field("m", "the face's width (lateral)")
    lateral_offset: float = field("m", "the face's centre, lateral, from the track centre line (+: to the left of "
                                       "the moving unit)", allow_inf_nan=False)
    curve: ForceCrushCurve = field(
        "m, N", "the obstacle's loading curve over its own crush with the unit's cab section fully covered: [x, F] "
                "points (F from 0, the first segment rising) or a CSV file 'x [m], F [N]'; beyond its last point the "
                "last force is held")
    unloading_stiffness: Positive = field(
        "N/m", "the obstacle's elastic slope on unloading and reloading below its largest crush; at least the "
               "curve's steepest slope (unloading never lies above loading)")
    road_friction: NonNegative = field("-", "Coulomb coefficient of the obstacle sliding on the road (force mu m g)")
    friction_regularisation_speed: Positive = field(
        "m/s", "the road friction is mu m g v / sqrt(v^2 + v_reg^2): below about v_reg it fades to a viscous drag",
        default=0.01)

    @model_validator(mode="after")
    def _rules(self) -> "Obstacle":
        problems = []
        if self.face_bottom < 0.0:
            problems.append(f"face_bottom = {self.face_bottom!r}: must be >= 0 m (the face stands above the rail top)")
        if not self.face_top > self.face_bottom:
            problems.append(f"face_top = {self.face_top!r}: must lie above face_bottom = {self.face_bottom!r}")
        if self.face_top > OBSTACLE_FACE_TOP_MAX:
            problems.append(f"face_top = {self.face_top!r}: above {OBSTACLE_FACE_TOP_MAX} m, higher than any road "
                            "vehicle's body (the loading gauge's 4 m and a lorry's)")
        if self.width > OBSTACLE_WIDTH_MAX:
            problems.append(f"width = {self.width!r}: above {OBSTACLE_WIDTH_MAX} m (a road vehicle, EU limit 2.55 m, is "
                            "narrower)")
        if self.curve[0][1] != 0.0:
            problems.append(f"curve: point 0: F = {self.curve[0][1]!r}: the obstacle's curve starts at F = 0 N")
        elif not self.curve[1][1] > 0.0:
            problems.append(f"curve: point 1: F = {self.curve[1][1]!r}: the first segment must rise from 0 N")
        steep = max(abs(f1 - f0) / (x1 - x0) for (x0, f0), (x1, f1) in zip(self.curve, self.curve[1:]))
        if self.unloading_stiffness < steep:
            problems.append(f"unloading_stiffness = {self.unloading_stiffness!r}: below the curve's steepest slope "
                            f"{steep:.6g} N/m; rule: unloading is at least as steep as any segment")
        if problems:
            raise ValueError("; ".join(problems))
        return self


#: the highest face top and widest face an obstacle may have [m] (road vehicles: 4 m high, 2.55 m wide
#: in the EU; the bounds leave room, they catch unit mistakes such as mm for m)
OBSTACLE_FACE_TOP_MAX = 4.5
OBSTACLE_WIDTH_MAX = 3.5

# ---- the EN 15227 C-I scenario 3 obstacle ------------------------------------------------------------
# [secondary: railway-impact-simulator] data/en15227/ (MIT, copied with its notice): partners.yaml
# EN15227_2011_C3_deformable_obstacle_15t (15 t, dofs [x]), interfaces.yaml EN15227_2011_C3_min_curve
# (0 -> 4.5 MN at 0.7 m -> 3.0 MN at 1.5 m; mu 0.2; "coupler omitted").
OBSTACLE_MASS = 15000.0  #: [kg] [secondary: railway-impact-simulator]
OBSTACLE_CURVE = ((0.0, 0.0), (0.7, 4.5e6), (1.5, 3.0e6))  #: [secondary: railway-impact-simulator]
OBSTACLE = {
    "mass": OBSTACLE_MASS,
    # [assumption] EN 15227's obstacle geometry is not readable here: a lorry's side (chassis, load bed,
    # box) from 0.5 m to 2.5 m above the rail (lower edge range 0.3-1.0 m, upper 2.0-3.0 m), so that it
    # covers a cab's crush section; 3.0 m wide (range 2.5-3.0 m), centred on the track (offset range
    # +/-1 m)
    "face_bottom": 0.5, "face_top": 2.5, "width": 3.0, "lateral_offset": 0.0,
    "curve": [list(p) for p in OBSTACLE_CURVE],
    # [assumption] the secondary source gives the loading line only; a crushed lorry keeps its set:
    # unloading 10 times the first slope (6.4e6 N/m), so it gives back under 10 % of what it took
    # (range 2-50 times)
    "unloading_stiffness": 10.0 * 4.5e6 / 0.7,
    "road_friction": 0.2,  # [secondary: railway-impact-simulator] mu on the road
    "friction_regularisation_speed": 0.01,  # [assumption] smooth stick-slip below 1 cm/s (range 1e-3-0.05)
}


def obstacle_overrides(config=None) -> dict:
    """The dotted overrides (``load_config(config, overrides)``) that make a config's standing side
    the EN 15227 scenario 3 obstacle (:data:`OBSTACLE`): partner 'obstacle' with its stand-in car."""
    return {"trainsets.standing": {"partner": "obstacle", "obstacle": dict(OBSTACLE)}}
