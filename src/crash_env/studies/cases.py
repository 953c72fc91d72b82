"""The studies' cases: each study a list of fixed cases, each case a fixed set of config
overrides of the base config (the studies are listed in :mod:`crash_env.studies`).

:func:`study_cases` builds the cases of one study on a base config; :func:`study_names` names
the studies of ``all``. A case's key is unique within its study and names the case in the
storage and in the CSV.
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from typing import Any, Callable, Mapping, Sequence

__all__ = ["Case", "Study", "StudyError", "MODES", "PAPER_TABLE4", "SENSITIVITY", "SENSITIVITY_DIAGNOSTICS",
           "EN15227_SPEED", "EN15227_OFFSETS", "EN15227_WAGON_NOTE", "EN15227_OBSTACLE_SPEED",
           "EN15227_OBSTACLE_NOTE", "en15227_scenario", "STUDIES", "PAPER_STUDIES", "study_names", "study_cases"]

MODES = ("instability", "shear")
_MODE_KEY = "devices.intermediate_coupler.overload"


class StudyError(ValueError):
    """Bad study input (name, modes, workers), reported before anything runs."""


# ---------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class Case:
    """One simulation of a study: fixed overrides of the base config."""

    study: str
    key: str  #: unique within the study, e.g. "table4/3/shear"
    mode: str  #: intermediate-coupler overload mode ("" when the case keeps the config's)
    parameter: str  #: the varied config key (or the scheme name)
    value: float | str  #: its value, SI units
    label: str  #: human label, e.g. "1390 mm / 1400 kN"
    overrides: dict  #: dotted key -> value
    x: float  #: abscissa of the figure (display units: mm, mrad, kN)
    scheme: int | None = None  #: Table 4 scheme number
    paper_tcss: float | None = None  #: the paper's value (Table 4 only)
    side: str = ""  #: sensitivity: "base", "low", "high", "diagnostic"
    note: str = ""  #: sensitivity: why this parameter is open


@dataclass(frozen=True)
class Study:
    name: str
    title: str
    parameter: str
    x_label: str
    paper_trend: str  #: the paper's statement (docs/model.md section 10)
    build: Callable[[Any, Sequence[str]], list[Case]] = field(repr=False)
    default_modes: tuple[str, ...] = MODES


#: Table 4 TCSS of the paper, schemes 1-6, by intermediate-coupler overload mode.
PAPER_TABLE4 = {"instability": (12.21, 12.22, 12.33, 12.15, 12.20, 12.16),
                "shear": (11.50, 11.27, 11.35, 11.35, 11.50, 11.40)}


def _mode_overrides(mode: str) -> dict:
    return {_MODE_KEY: mode} if mode else {}


def _table4(base, modes) -> list[Case]:
    """Table 4's six schemes through the ``"free"`` design space: its overrides set the tube force
    and stroke, the shearing force that follows the force (:func:`crash_env.shear_force_for`) and
    the overload mode, as the env and the Optuna baseline would for the same design."""
    from ..design import TABLE4_SCHEMES, design_space

    space = design_space("free")
    out = []
    for mode in modes:
        for s, (stroke, force) in enumerate(TABLE4_SCHEMES, start=1):
            design = {"tube_force": force, "tube_stroke": stroke, **({"intermediate_overload": mode} if mode else {})}
            ov = space.overrides(design, partial=True)
            out.append(Case("table4", f"table4/{s}/{mode}", mode, "scheme", s,
                            f"{stroke * 1e3:.0f} mm / {force / 1e3:.0f} kN", ov, force / 1e3, scheme=s,
                            paper_tcss=PAPER_TABLE4.get(mode, (None,) * 6)[s - 1]))
    return out


def _sweep(name: str, key: str, values: Sequence[float], scale: float, unit: str):
    def build(base, modes) -> list[Case]:
        out = []
        for mode in modes:
            for v in values:
                x = round(v * scale, 9)
                out.append(Case(name, f"{name}/{x:g}/{mode}", mode, key, float(v), f"{x:g} {unit}",
                                {key: float(v), **_mode_overrides(mode)}, x))
        return out

    return build


# ---- sensitivity: open parameters, one at a time ----------------------------------------------
def _levers_shift(base, d: float) -> dict:
    """Move every carbody CG by d [m] and keep the suspension's physical heights: the carbody
    levers (air-spring top, traction rod) change by d too (schema: carbody_cg_height - h_cb >=
    wheel_radius + h_bgp + h_bgs)."""
    ov = {}
    for name, ct in base.car_types.items():
        ov[f"car_types.{name}.carbody_cg_height"] = round(ct.carbody_cg_height + d, 6)
    s = base.suspension
    ov["suspension.secondary.carbody_lever"] = round(s.secondary.carbody_lever + d, 6)
    ov["suspension.traction_rod.carbody_lever"] = round(s.traction_rod.carbody_lever + d, 6)
    return ov


#: (name, config key or None, low, high, why it is open); a callable gives the overrides of a
#: value (for parameters that need several keys). Values are absolute (SI).
SENSITIVITY: tuple[tuple[str, str, float, float, str], ...] = (
    ("carbody CG height", "car_types.*.carbody_cg_height", 1.55, 1.95,
     "[assumption] 1.75 m; carbody levers move with it, suspension heights kept"),
    ("heading coupler height", "devices.heading_coupler.height", 0.9, 1.1, "[assumption] 1.0 m"),
    ("intermediate coupler height", "devices.intermediate_coupler.height", 0.9, 1.1, "[assumption] 1.0 m"),
    ("anti-climber height", "devices.anti_climber.height", 1.0, 1.2, "[assumption] 1.1 m"),
    ("secondary vertical stop clearance", "devices.stops.secondary_vertical_clearance", 0.03, 0.12,
     "[assumption] 60 mm (docs/model.md 7: stops' clearances not given)"),
    ("primary vertical stop clearance", "devices.stops.primary_vertical_clearance", 0.02, 0.08,
     "[assumption] 40 mm"),
    ("secondary vertical lifting-stop clearance", "devices.stops.secondary_vertical_extension_clearance", 0.03, 0.12,
     "[assumption] 60 mm above the static height"),
    ("primary vertical lifting-stop clearance", "devices.stops.primary_vertical_extension_clearance", 0.02, 0.05,
     "[assumption] 30 mm (the coil spring goes slack at about 40 mm)"),
    ("secondary lateral stop clearance", "devices.stops.secondary_lateral_clearance", 0.02, 0.08,
     "[assumption] 40 mm"),
    ("cab crush-zone volume ratio", "car_ends.cab.volume_ratio", 0.05, 0.2, "open (docs/model.md 5): 0.1"),
    ("intermediate crush-zone volume ratio", "car_ends.intermediate.volume_ratio", 0.05, 0.2,
     "open (docs/model.md 5): 0.1"),
    ("car-end peak force P_max", "car_ends.peak_force", 2.0e6, 4.0e6, "open (docs/model.md 5): 3 MN"),
    ("car-end transition crush x_t2 - x_t1", "car_ends.transition_crush", 0.025, 0.1,
     "open (docs/model.md 5): 50 mm"),
    ("car-end friction", "car_ends.friction", 0.15, 0.5, "[assumption] 0.3"),
    ("anti-climber interlock release force", "devices.anti_climber.interlock_release_force", 0.5e6, 2.0e6,
     "open (docs/model.md 7): 1 MN"),
    ("intermediate instability residual ratio", "devices.intermediate_coupler.instability.residual_ratio",
     0.15, 0.5, "open (docs/model.md 6, Fig. 8 lost): 0.3"),
    ("rail pad vertical stiffness", "track.pad.vertical_stiffness", 3.25e7, 1.3e8,
     "open (docs/model.md 3): 6.5e7 N/m, x0.5 / x2"),
    ("ground vertical stiffness", "track.ground.vertical_stiffness", 2.555e7, 1.022e8,
     "open (docs/model.md 3): 5.11e7 N/m, x0.5 / x2"),
    ("secondary lateral stiffness", "suspension.secondary.stiffness.y", 2.0e5, 1.14e7,
     "printed 5.7e6 N/m (Table A3); air springs usually ~2e5 N/m"),
)

#: Diagnostic cases (not ranked): what the wheel lift comes from.
SENSITIVITY_DIAGNOSTICS: tuple[tuple[str, dict, str], ...] = (
    ("all stop clearances 1 m (stops out of play)",
     {"devices.stops.secondary_vertical_clearance": 1.0, "devices.stops.primary_vertical_clearance": 1.0,
      "devices.stops.secondary_lateral_clearance": 1.0},
     "diagnostic: the carbody pitch no longer lifts the bogies through the stops"),
    ("secondary vertical stop clearance 1 m", {"devices.stops.secondary_vertical_clearance": 1.0},
     "diagnostic: only the carbody-bogie vertical stops out of play"),
    # the sheared intermediate couplers lift the lead car's rear wheels (docs/VALIDATION.md 4.2):
    # through which element, and how far the assumed lifting-stop clearances decide it
    ("shear mode", {_MODE_KEY: "shear"}, "diagnostic: the paper design with sheared intermediate couplers"),
    ("shear, secondary lifting stop 80 mm", {_MODE_KEY: "shear", "devices.stops.secondary_vertical_extension_clearance": 0.08},
     "diagnostic: the carbody must rise further over its bogie before it lifts it"),
    ("shear, secondary lifting stop 120 mm", {_MODE_KEY: "shear", "devices.stops.secondary_vertical_extension_clearance": 0.12},
     "diagnostic: as above"),
    ("shear, primary lifting stop 50 mm", {_MODE_KEY: "shear", "devices.stops.primary_vertical_extension_clearance": 0.05},
     "diagnostic: the frame must rise further over its wheelset before it lifts it"),
    ("shear, both lifting stops 1 m", {_MODE_KEY: "shear", "devices.stops.secondary_vertical_extension_clearance": 1.0,
                                       "devices.stops.primary_vertical_extension_clearance": 1.0},
     "diagnostic: nothing pulls the bogies up; the carbody rises off its slack air springs"),
)


def _sensitivity_overrides(base, key: str, value: float) -> dict:
    if key == "car_types.*.carbody_cg_height":
        return _levers_shift(base, value - base.car_types[next(iter(base.car_types))].carbody_cg_height)
    return {key: value}


def _sensitivity(base, modes) -> list[Case]:
    out = []
    for mode in modes:
        mo = _mode_overrides(mode)
        out.append(Case("sensitivity", f"sensitivity/base/{mode}", mode, "base", 0.0, "base config", dict(mo),
                        0.0, side="base"))
        for i, (name, key, lo, hi, note) in enumerate(SENSITIVITY):
            for side, v in (("low", lo), ("high", hi)):
                out.append(Case("sensitivity", f"sensitivity/{i}-{side}/{mode}", mode, key, float(v), name,
                                {**_sensitivity_overrides(base, key, v), **mo}, float(i), side=side, note=note))
        for j, (name, ov, note) in enumerate(SENSITIVITY_DIAGNOSTICS):
            out.append(Case("sensitivity", f"sensitivity/diag{j}/{mode}", mode, "diagnostic", float(j), name,
                            {**ov, **mo}, float(j), side="diagnostic", note=note))
    return out


# ---- EN 15227 scenario 1 ---------------------------------------------------------------------------
#: EN 15227 scenario 1: two identical units, one moving at 36 km/h against the other at rest
EN15227_SPEED = 10.0
#: vertical offset of the units for the overriding check (and the level case) [m]
EN15227_OFFSETS = (0.0, 0.04)


def _same_trainsets(base) -> bool:
    m, st = base.trainsets.moving.cars, base.trainsets.standing.cars
    return [(c.type, c.reversed) for c in m] == [(c.type, c.reversed) for c in st]


def _en15227(base, modes) -> list[Case]:
    from ..config.partners import obstacle_overrides, wagon_overrides

    if not _same_trainsets(base):
        raise StudyError("study en15227: trainsets.moving.cars and trainsets.standing.cars differ (types or "
                         "orientation); rule: EN 15227 scenario 1 collides two identical units")
    out = []
    for mode in modes:
        for dz in EN15227_OFFSETS:
            x = round(dz * 1e3, 9)
            ov = {"scenario.impact_speed": EN15227_SPEED, "scenario.carbody_raise": dz,
                  "scenario.carbody_pitch": 0.0, "scenario.carbody_yaw": 0.0, **_mode_overrides(mode)}
            out.append(Case("en15227", f"en15227/{x:g}/{mode}", mode, "scenario.carbody_raise", dz,
                            f"36 km/h, {x:g} mm offset", ov, x))
        # diagnostics of the heading pair's vertical kink at the largest offset: the locked bar
        # held by twice the pivot friction, centred at its critical stiffness L F / 2, or left
        # without the carrier under its shanks
        dz = max(EN15227_OFFSETS)
        x = round(dz * 1e3, 9)
        hc = base.devices.heading_coupler
        bar = 2.0 * (hc.length + hc.pivot_setback)
        critical = bar * hc.collapse_tube.force / 2.0
        diagnostics = [
            ("friction", "devices.heading_coupler.swing.pivot_friction", 2.0 * hc.swing.pivot_friction,
             f"heading pivot friction {2.0 * hc.swing.pivot_friction:g}"),
            ("centring", "devices.heading_coupler.swing.vertical_centring", critical,
             f"heading vertical centring {critical:.3g} N m/rad (L F / 2)")]
        if hc.carrier is not None:  # the mechanism: the same case without the shank's carrier
            diagnostics.append(("nocarrier", "devices.heading_coupler.carrier", None, "no heading coupler carrier"))
        for tag, key, value, what in diagnostics:
            ov = {"scenario.impact_speed": EN15227_SPEED, "scenario.carbody_raise": dz,
                  "scenario.carbody_pitch": 0.0, "scenario.carbody_yaw": 0.0, **_mode_overrides(mode), key: value}
            out.append(Case("en15227", f"en15227/{x:g}/{tag}/{mode}", mode, key, value,
                            f"{x:g} mm offset, {what}", ov, x, side="diagnostic"))
        # scenario 2: the unit against the 80 t wagon with side buffers, level (config.partners)
        ov = {"scenario.impact_speed": EN15227_SPEED, "scenario.carbody_raise": 0.0, "scenario.carbody_pitch": 0.0,
              "scenario.carbody_yaw": 0.0, **_mode_overrides(mode), **wagon_overrides(base),
              "trainsets.standing.partner": "wagon"}  # (already the block's) the case's parameter, by name
        out.append(Case("en15227", f"en15227/wagon/0/{mode}", mode, "trainsets.standing.partner", "wagon",
                        "scenario 2: 80 t wagon, 36 km/h", ov, 0.0, note=EN15227_WAGON_NOTE))
        # scenario 3: the unit against the 15 t deformable obstacle at 110 km/h, level (config.partners)
        v3 = EN15227_OBSTACLE_SPEED
        ov = {"scenario.impact_speed": v3, "track.max_impact_speed": max(v3, base.track.max_impact_speed),
              "scenario.carbody_raise": 0.0, "scenario.carbody_pitch": 0.0, "scenario.carbody_yaw": 0.0,
              **_mode_overrides(mode), **obstacle_overrides(base),
              "trainsets.standing.partner": "obstacle"}  # (already the block's) the case's parameter, by name
        out.append(Case("en15227", f"en15227/obstacle/0/{mode}", mode, "trainsets.standing.partner", "obstacle",
                        "scenario 3: 15 t obstacle, 110 km/h", ov, 0.0, note=EN15227_OBSTACLE_NOTE))
    return out


#: EN 15227 scenario 3: the unit at 110 km/h against the deformable obstacle [m/s]
EN15227_OBSTACLE_SPEED = 110.0 / 3.6
#: where the scenario 3 obstacle's values come from (the case's note, the report's tag)
EN15227_OBSTACLE_NOTE = ("secondary source: railway-impact-simulator data/en15227 (MIT, copied in data/en15227): "
                         "15 t, 4.5 MN at 0.7 m then 3.0 MN at 1.5 m, road friction 0.2, coupler omitted; its face "
                         "(0.5-2.5 m high, 3.0 m wide, centred), unloading slope and the last force held "
                         "[assumption] (crash_env.config.partners)")


#: where the scenario 2 wagon's values come from (the case's note, the report's tag)
EN15227_WAGON_NOTE = ("secondary source: railway-impact-simulator data/en15227 (MIT, copied in data/en15227): 80 t, "
                      "side-buffer pair 1.18 MN at 0.105 m; UIC 527-1 buffer spacing and height; the rest "
                      "[assumption] (crash_env.config.partners)")


def en15227_scenario(key: str) -> int:
    """The EN 15227 scenario (1, 2 or 3) of an en15227 case key."""
    return 2 if key.startswith("en15227/wagon/") else 3 if key.startswith("en15227/obstacle/") else 1


STUDIES: dict[str, Study] = {s.name: s for s in (
    Study("table4", "Heading collapse-tube schemes (Table 4, ~1.95 MJ each)", "scheme",
          "heading collapse-tube force [kN] (stroke = Table 4)",
          "Table 4: instability 12.21, 12.22, 12.33, 12.15, 12.20, 12.16; shearing 11.50, 11.27, 11.35, "
          "11.35, 11.50, 11.40. With rising tube force TCSS first rises then falls (instability), first "
          "falls then rises (shearing); shearing lower than instability.", _table4),
    Study("height", "Initial height difference (moving carbodies raised)", "scenario.carbody_raise",
          "moving carbodies raised [mm]", "A larger initial height difference raises TCSS (Fig. 9).",
          _sweep("height", "scenario.carbody_raise", (0.0, 0.02, 0.04, 0.06, 0.08), 1e3, "mm")),
    Study("pitch", "Initial carbody pitch of the moving trainset", "scenario.carbody_pitch",
          "initial pitch [mrad] (+: the end facing the travel direction down)",
          "A nonzero initial pitch raises TCSS, positive more than negative (Fig. 9).",
          _sweep("pitch", "scenario.carbody_pitch", tuple(k * 1e-3 for k in range(-3, 4)), 1e3, "mrad")),
    Study("yaw", "Initial carbody yaw of the moving trainset", "scenario.carbody_yaw", "initial yaw [mrad]",
          "Yaw changes TCSS least of the three attitudes; the conclusions say it raises it (Fig. 9).",
          _sweep("yaw", "scenario.carbody_yaw", tuple(k * 1e-3 for k in range(-3, 4)), 1e3, "mrad")),
    Study("anticlimber", "Heading anti-climber steady force", "devices.anti_climber.steady_force",
          "anti-climber steady force [kN]",
          "With rising anti-climber force TCSS first rises then falls (instability), first falls then "
          "rises (shearing) (Fig. 10).",
          _sweep("anticlimber", "devices.anti_climber.steady_force", (1.0e6, 1.2e6, 1.4e6, 1.6e6, 1.8e6), 1e-3, "kN")),
    Study("sensitivity", "Open parameters, one at a time (low / high around the base config)", "",
          "parameter", "(not a paper study)", _sensitivity, default_modes=("",)),
    Study("en15227", "EN 15227 scenarios 1 to 3: identical units at 36 km/h, 0 and 40 mm vertical offset; the "
          "unit against an 80 t wagon with side buffers at 36 km/h; the unit against a 15 t deformable obstacle "
          "at 110 km/h",
          "scenario.carbody_raise", "vertical offset (moving carbodies raised) [mm]",
          "(not a paper study) EN 15227 scenarios 1 to 3: wheel lift at most 75 % of the flange height, no "
          "overriding (within the unit against the obstacle); the TCSS limits for crush (50 mm) and acceleration (5 g) as in Eq. 24.",
          _en15227, default_modes=("",)),
)}
PAPER_STUDIES = ("table4", "height", "pitch", "yaw", "anticlimber")


def study_names(name: str) -> tuple[str, ...]:
    if name == "all":
        return PAPER_STUDIES
    if name not in STUDIES:
        from ..config.base import did_you_mean

        hint = did_you_mean(name, list(STUDIES) + ["all"])
        raise StudyError(f"study {name!r}: unknown{hint} (known: {', '.join(list(STUDIES) + ['all'])})")
    return (name,)


def study_cases(name: str, config="paper", modes: Sequence[str] | None = None) -> list[Case]:
    """The cases of one study (not ``all``) on the base ``config`` (name, path, mapping or
    Config). ``modes``: overload modes (default: both for the paper studies; the config's own for
    ``sensitivity``, written ``""``)."""
    from ..config import resolve_config

    (name,) = study_names(name) if name != "all" else (None,)
    if name is None:
        raise StudyError("study_cases: give one study, not 'all'")
    study = STUDIES[name]
    modes = tuple(study.default_modes if modes is None else modes)
    bad = [m for m in modes if m not in MODES + ("",)]
    if bad or not modes:
        raise StudyError(f"modes = {list(modes)}: each must be one of {list(MODES)} (or '' for the config's own)")
    base = config if not isinstance(config, (str, os.PathLike, Mapping)) else resolve_config(config)
    return study.build(base, modes)

