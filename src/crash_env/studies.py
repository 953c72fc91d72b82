"""The paper's parameter studies (docs/model.md section 8) and a sensitivity study of the open
parameters, as resumable, distributable batches of fixed cases.

    crash-env study table4 --out runs/studies            # six Table 4 schemes x two modes
    crash-env study all --workers 2                       # table4, height, pitch, yaw, anticlimber
    crash-env study sensitivity                           # open parameters, one at a time
    crash-env study height --storage postgresql://u@host/db --workers 16   # on every machine

Studies (each case for both intermediate-coupler overload modes, ``instability`` and ``shear``,
unless ``modes`` says otherwise):

- ``table4``: the six heading collapse-tube schemes of Table 4 (1620 mm / 1200 kN ... 1150 mm /
  1700 kN, ~1.95 MJ each); the shearing force follows the tube force
  (:func:`crash_env.shear_force_for`), the cases built through the ``"free"`` design space;
- ``height``: moving carbodies raised 0, 20, 40, 60, 80 mm (``scenario.carbody_raise``);
- ``pitch`` / ``yaw``: -0.003 ... +0.003 rad in steps of 0.001 (``scenario.carbody_pitch`` /
  ``carbody_yaw``; positive pitch lowers the end of each moving carbody that faces the direction
  of travel, x forward, z up);
- ``anticlimber``: heading anti-climber steady force 1000 ... 1800 kN in steps of 200;
- ``all``: the five above;
- ``en15227``: EN 15227 scenario 1 (not a paper study): the config's identical trainsets at
  36 km/h, with the 40 mm vertical offset (moving carbodies raised) and without; each vehicle's
  wheel lift, crush and 30 ms acceleration against the limits, and override at the heading
  interface and the other EN 15227 verdicts of the result, pass or fail (:func:`en15227_assessment`);
- ``sensitivity``: the open parameters (docs/model.md "open" items, ``[assumption]`` values of
  configs/paper.yaml), one at a time, low and high around the base config, the base config's
  overload mode only (:data:`SENSITIVITY`), plus diagnostic cases that are not part of the
  ranking.

How a study runs. Every case is a fixed set of config overrides. The record is an Optuna study
(default: the journal file ``<out>/studies.journal``, safe for concurrent local workers;
``--storage`` takes any Optuna RDB URL or ``journal:PATH``, as the Optuna baselines do) named ``<study>-<hash>`` after the base config and
the case list. Missing cases are enqueued as fixed trials (param ``case``); each worker (local
processes, or the same command on other machines against a shared storage) pulls the next
waiting trial, simulates it and stores the CSV row in the trial's user attributes. A case is
done once its trial is COMPLETE (a simulation that fails, e.g. diverges, is a done case with its
status and no TCSS); cases already in ``<out>/<study>.csv`` with the same config hash count as
done too, so neither a rerun nor a copy of the CSV recomputes anything. RDB storages get a
heartbeat: a killed worker's case is queued again; on any storage a case still RUNNING after
``stale_after`` (15 min) when a run starts is queued again. Two workers that pick the same case
(SQLite under concurrent writers) cost time, not correctness: the first result is kept. The CSV (one row per case and mode, in case
order) and the figure are written atomically from the storage at the end.

Regenerating figures from a CSV needs no simulation: :func:`plot_study` (drawn by
:mod:`crash_env.plots.studies`). Optuna storages: :mod:`crash_env.storage`.
"""

from __future__ import annotations

import csv
import functools
import hashlib
import io
import json
import math
import multiprocessing as mp
import os
import sys
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Iterable, Mapping, Sequence

from .files import atomic_write_bytes
from .metrics import VSS_WEIGHTS, train_collision_state_score
from .storage import open_storage

__all__ = ["Case", "Study", "STUDIES", "PAPER_STUDIES", "SENSITIVITY", "MODES", "study_cases",
           "run_study", "read_csv", "write_csv", "plot_study", "case_row", "CSV_COLUMNS", "StudyError",
           "EN15227_SPEED", "EN15227_OFFSETS", "en15227_assessment", "TCSS_TERMS",
           "sensitivity_ranking", "FAILURE_TCSS", "PAPER_TABLE4", "STUDIES"]

MODES = ("instability", "shear")
_MODE_KEY = "devices.intermediate_coupler.overload"
#: TCSS charged to a failed run in the Optuna record (the CSV keeps TCSS empty and the status).
from .metrics import FAILURE_TCSS  # noqa: E402 (one owner: metrics)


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
    from .design import TABLE4_SCHEMES, design_space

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

SHEAR_KEY = "devices.intermediate_coupler.overload"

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
    ("shear mode", {SHEAR_KEY: "shear"}, "diagnostic: the paper design with sheared intermediate couplers"),
    ("shear, secondary lifting stop 80 mm", {SHEAR_KEY: "shear", "devices.stops.secondary_vertical_extension_clearance": 0.08},
     "diagnostic: the carbody must rise further over its bogie before it lifts it"),
    ("shear, secondary lifting stop 120 mm", {SHEAR_KEY: "shear", "devices.stops.secondary_vertical_extension_clearance": 0.12},
     "diagnostic: as above"),
    ("shear, primary lifting stop 50 mm", {SHEAR_KEY: "shear", "devices.stops.primary_vertical_extension_clearance": 0.05},
     "diagnostic: the frame must rise further over its wheelset before it lifts it"),
    ("shear, both lifting stops 1 m", {SHEAR_KEY: "shear", "devices.stops.secondary_vertical_extension_clearance": 1.0,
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
    return out


def en15227_assessment(row: Mapping) -> dict:
    """Pass or fail of one en15227 row (CSV or :func:`case_row`): each vehicle's wheel lift,
    crush and 30 ms acceleration against the row's limits (the TCSS's readings), and the
    result's own EN 15227 verdicts (``SimResult.verdicts``: derailment, override, survival space,
    deceleration). A run that ended without a TCSS for another reason (diverged, ...) fails."""
    vehicles = json.loads(row.get("vehicles") or "[]")
    lim = (row.get("wheel_lift_limit_m"), row.get("crush_limit_m"), row.get("acceleration_limit_m_s2"))
    checks = []
    for v in vehicles:
        vals = (v["wheel_lift_m"], v["crush_m"], v["acceleration_m_s2"])
        ok = [x is not None and m is not None and x <= m for x, m in zip(vals, lim)]  # a missing value fails
        checks.append({**v, "wheel_lift_ok": ok[0], "crush_ok": ok[1], "acceleration_ok": ok[2], "ok": all(ok)})
    verdicts = {k: bool(v.get("passed")) for k, v in json.loads(row.get("verdicts") or "{}").items()}
    override = not verdicts.get("override", False)  # a missing verdict fails
    from .simulation import FAILED_VERDICT_STATUSES, OK_STATUSES

    status = row.get("status")
    judged = status in OK_STATUSES or status in FAILED_VERDICT_STATUSES
    return {"vehicles": checks, "verdicts": verdicts, "override": override,
            "offset_change_m": row.get("heading_end_offset_change_m"),
            "offset_max_m": row.get("heading_max_end_offset_m"), "run_ok": judged,
            "passed": judged and bool(verdicts) and all(verdicts.values()) and bool(checks)
            and all(c["ok"] for c in checks)}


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
    Study("en15227", "EN 15227 scenario 1: identical units at 36 km/h, 0 and 40 mm vertical offset",
          "scenario.carbody_raise", "vertical offset (moving carbodies raised) [mm]",
          "(not a paper study) EN 15227 scenario 1: wheel lift at most 75 % of the flange height, no "
          "overriding; the TCSS limits for crush (50 mm) and acceleration (5 g) as in Eq. 24.",
          _en15227, default_modes=("",)),
)}
PAPER_STUDIES = ("table4", "height", "pitch", "yaw", "anticlimber")


def study_names(name: str) -> tuple[str, ...]:
    if name == "all":
        return PAPER_STUDIES
    if name not in STUDIES:
        from .config.base import did_you_mean

        hint = did_you_mean(name, list(STUDIES) + ["all"])
        raise StudyError(f"study {name!r}: unknown{hint} (known: {', '.join(list(STUDIES) + ['all'])})")
    return (name,)


def study_cases(name: str, config="paper", modes: Sequence[str] | None = None) -> list[Case]:
    """The cases of one study (not ``all``) on the base ``config`` (name, path, mapping or
    Config). ``modes``: overload modes (default: both for the paper studies; the config's own for
    ``sensitivity``, written ``""``)."""
    from .config import resolve_config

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


# ---- one row per case ----------------------------------------------------------------------------
#: The three TCSS terms of a row (CSV column, label): the sum over the summed vehicles of weight x
#: index (Eq. 24) for wheel lift, car-end crush and 30 ms acceleration; TCSS = 10 + the three.
TCSS_TERMS = (("tcss_wheel_lift", "wheel lift"), ("tcss_crush", "car-end crush"),
              ("tcss_acceleration", "30 ms acceleration"))
_ENERGY = ("initial_kinetic", "kinetic", "absorbed_couplers", "absorbed_anti_climbers", "absorbed_car_ends",
           "dissipated_dampers", "dissipated_creep", "dissipated_friction", "elastic_change")
CSV_COLUMNS = (
    "study", "case", "mode", "parameter", "value", "label", "x", "scheme", "side", "paper_tcss",
    "status", "tcss", "tcss_both", "tcss_moving", "tcss_wheel_lift", "tcss_crush", "tcss_acceleration",
    "sum_wheel_lift_m", "sum_crush_m", "sum_acceleration_m_s2", "max_wheel_lift_m", "max_wheel_lift_car",
    "lead_moving_wheel_lift_m", "lead_moving_crush_m", "lead_moving_acceleration_m_s2", "lead_moving_vss",
    "lead_standing_wheel_lift_m", "lead_standing_crush_m", "lead_standing_acceleration_m_s2", "lead_standing_vss",
    "lead_moving_max_pitch_rad", "lead_moving_max_rise_m", "lead_moving_lift_time_s",
    "intermediate_coupler_max_force_N", "intermediate_coupler_max_compression_m", "intermediate_overload_force_N",
    "heading_max_end_offset_m", "heading_end_offset_change_m", "heading_anti_climber_overlap_m",
    "override_motion_m", "override_at", "max_survival_space_m", "max_mean_deceleration_m_s2", "verdicts",
    "wheel_lift_limit_m", "crush_limit_m", "acceleration_limit_m_s2", "vehicles",
    *(f"energy_{k}_J" for k in _ENERGY), "energy_balance_error",
    "end_time_s", "wall_s", "warnings", "config", "config_hash", "model_hash", "overrides", "note",
)


def _f(x) -> float | None:
    if x is None:
        return None
    x = float(x)
    return x if math.isfinite(x) else None


def case_row(case: Case, result, config_name: str, config_hash: str, *,
             overload_force: float | None = None) -> dict:
    """The CSV row of a case from its :class:`~crash_env.simulation.SimResult` (``overload_force``:
    the intermediate couplers' shearing / buckling force of the case's config, for reference)."""
    row: dict[str, Any] = {c: None for c in CSV_COLUMNS}
    row.update(study=case.study, case=case.key, mode=case.mode or "", parameter=case.parameter, value=case.value,
               label=case.label, x=case.x, scheme=case.scheme, side=case.side, paper_tcss=case.paper_tcss,
               status=result.status, config=config_name, config_hash=config_hash, model_hash=model_fingerprint(),
               overrides=json.dumps(case.overrides, sort_keys=True), note=case.note,
               end_time_s=_f(result.end_time), wall_s=round(float(result.wall_time), 3),
               warnings=" | ".join(result.warnings))
    summed = [v for v in result.vehicles if v.in_tcss]
    if result.tcss is not None:
        row["tcss"] = _f(result.tcss)
        # both readings of tcss.vehicles side by side (the config's own is ``tcss``)
        row["tcss_both"] = _f(train_collision_state_score([v.vss for v in result.vehicles]))
        row["tcss_moving"] = _f(train_collision_state_score([v.vss for v in result.vehicles if v.side == "moving"]))
        for j, (k, _) in enumerate(TCSS_TERMS):
            row[k] = _f(sum(VSS_WEIGHTS[j] * v.indices[j] for v in summed))
    row["sum_wheel_lift_m"] = _f(sum(v.indicators.wheel_lift for v in summed))
    row["sum_crush_m"] = _f(sum(v.indicators.car_end_crush for v in summed))
    row["sum_acceleration_m_s2"] = _f(sum(v.indicators.acceleration for v in summed))
    if result.vehicles:
        top = max(result.vehicles, key=lambda v: v.indicators.wheel_lift)
        row["max_wheel_lift_m"], row["max_wheel_lift_car"] = _f(top.indicators.wheel_lift), top.name
    for side in ("moving", "standing"):
        lead = [v for v in result.vehicles if v.side == side and v.index == 0]
        if lead:
            v = lead[0]
            row[f"lead_{side}_wheel_lift_m"] = _f(v.indicators.wheel_lift)
            row[f"lead_{side}_crush_m"] = _f(v.indicators.car_end_crush)
            row[f"lead_{side}_acceleration_m_s2"] = _f(v.indicators.acceleration)
            row[f"lead_{side}_vss"] = _f(v.vss)
    import numpy as np

    h = result.history
    lead = next((v.name for v in result.vehicles if v.side == "moving" and v.index == 0), None)
    if lead is not None and h.t.size:

        pitch, lift = h[f"{lead}/pitch"], h[f"{lead}/lift"]
        row["lead_moving_max_pitch_rad"] = _f(pitch[np.argmax(np.abs(pitch))])
        row["lead_moving_max_rise_m"] = _f(np.max(h[f"{lead}/dz"]))
        row["lead_moving_lift_time_s"] = _f(h.t[np.argmax(lift)])
    inner = [n for n in result.interfaces if n != "heading"]
    if inner and h.t.size:
        row["intermediate_coupler_max_force_N"] = _f(max(float(h[f"{n}/coupler_force"].max()) for n in inner))
        row["intermediate_coupler_max_compression_m"] = _f(max(float(h[f"{n}/coupler_compression"].max())
                                                            for n in inner))
    row["intermediate_overload_force_N"] = _f(overload_force)
    if "heading" in result.interfaces and h.t.size:
        dz = h["heading/end_dz"]  # standing cab end minus moving cab end [m]
        row["heading_max_end_offset_m"] = _f(np.max(np.abs(dz)))
    for it in result.interface_results:
        if it.name == "heading":
            # the core's full-rate reading from the first load (the couplers meet at t = 0)
            row["heading_end_offset_change_m"] = _f(it.override_motion)
            row["heading_anti_climber_overlap_m"] = _f(it.anti_climber_overlap)
    vd = result.verdicts
    if vd:
        row["override_motion_m"], row["override_at"] = _f(vd["override"].value), vd["override"].where
        row["max_survival_space_m"] = _f(vd["survival_space"].value)
        row["max_mean_deceleration_m_s2"] = _f(vd["deceleration"].value)
        row["verdicts"] = json.dumps({k: {"passed": v.passed, "value": _f(v.value), "limit": _f(v.limit),
                                          "where": v.where} for k, v in vd.items()}, sort_keys=True)
    st = result.settings
    row["wheel_lift_limit_m"] = _f(st.get("wheel_lift_limit_m"))
    row["crush_limit_m"] = _f(st.get("crush_limit_m"))
    row["acceleration_limit_m_s2"] = _f(st.get("acceleration_limit_m_s2"))
    row["vehicles"] = json.dumps([{"name": v.name, "side": v.side, "index": v.index,
                                   "wheel_lift_m": _f(v.indicators.wheel_lift), "crush_m": _f(v.indicators.car_end_crush),
                                   "acceleration_m_s2": _f(v.indicators.acceleration), "vss": _f(v.vss),
                                   "in_tcss": v.in_tcss} for v in result.vehicles])
    for k in _ENERGY:
        row[f"energy_{k}_J"] = _f(result.energy.get(k))
    row["energy_balance_error"] = _f(result.energy.get("balance_error"))
    return row


def _cell(v) -> str:
    if v is None:
        return ""
    if isinstance(v, float):
        return repr(v)
    return str(v)


def write_csv(path: str | os.PathLike, rows: Iterable[Mapping]) -> Path:
    """Write rows (dicts over :data:`CSV_COLUMNS`) atomically: temporary file, then rename."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(CSV_COLUMNS)
    for r in rows:
        w.writerow([_cell(r.get(c)) for c in CSV_COLUMNS])
    atomic_write_bytes(path, buf.getvalue().encode("utf-8"))
    return path


_TEXT = {"study", "case", "mode", "parameter", "label", "side", "status", "max_wheel_lift_car", "warnings", "config",
         "config_hash", "model_hash", "overrides", "note", "vehicles", "override_at", "verdicts"}
_NUMERIC = set(CSV_COLUMNS) - _TEXT


def read_csv(path: str | os.PathLike) -> list[dict]:
    """Rows of a study CSV, numbers as floats (``scheme`` as int), empty cells as None."""
    rows = []
    with open(path, newline="", encoding="utf-8") as fh:
        for r in csv.DictReader(fh):
            out: dict[str, Any] = {}
            for k, v in r.items():
                if v == "" or v is None:
                    out[k] = None
                elif k in _NUMERIC:
                    try:
                        out[k] = float(v)
                    except ValueError:
                        out[k] = v  # e.g. a categorical value
                else:
                    out[k] = v
            if out.get("scheme") is not None:
                out["scheme"] = int(out["scheme"])
            rows.append(out)
    return rows


# ---- storage and workers -------------------------------------------------------------------------
def config_hash(config) -> str:
    """Short hash of a validated config's values (resume and storage keys)."""
    text = json.dumps(config.model_dump(mode="json"), sort_keys=True)
    return hashlib.sha1(text.encode()).hexdigest()[:12]


#: what sets a study's numbers, relative to the package: the compiled core, the builders and the
#: result side, the schema, the metrics and simulate(); a change anywhere else (plots, the CLI,
#: the env, docstrings of other modules) leaves committed results valid
FINGERPRINTED = ("core", "model", "config", "metrics.py", "simulation.py")


@functools.lru_cache(maxsize=1)
def model_fingerprint() -> str:
    """Short hash of the code that sets the numbers (:data:`FINGERPRINTED`), the shipped configs
    and the NumPy and Numba versions: a study row (CSV or storage) computed by other code is not
    reused, however equal its config (a model change changes results without changing any config
    value)."""
    import numba
    import numpy

    from .config.loader import named_config_path, named_configs

    root = Path(__file__).resolve().parent
    h = hashlib.sha1(f"numpy {numpy.__version__} numba {numba.__version__}".encode())
    files = []
    for part in FINGERPRINTED:
        p = root / part
        files += sorted(p.rglob("*.py")) if p.is_dir() else [p]
    for path in files:
        h.update(path.relative_to(root).as_posix().encode())
        h.update(path.read_bytes())
    for name in named_configs():
        h.update(name.encode())
        h.update(named_config_path(name).read_bytes())
    return h.hexdigest()[:12]


def study_key(name: str, cfg_hash: str, cases: Sequence[Case]) -> str:
    h = hashlib.sha1(json.dumps([model_fingerprint(), [(c.key, c.overrides) for c in cases]],
                                sort_keys=True).encode()).hexdigest()[:8]
    return f"crash-env-{name}-{cfg_hash}-{h}"


def _case_param(trial) -> str | None:
    return trial.user_attrs.get("case")


def _worker(storage_url: str, study_name: str, base_raw: dict, cases: list[Case], cfg_hash: str,
            threads: int | None, progress: bool) -> int:
    """Pull waiting cases from the study until none is left; return how many were simulated."""
    if threads is not None:
        os.environ["NUMBA_NUM_THREADS"] = str(threads)  # before numba is imported (spawned process)
    import optuna
    from optuna.trial import TrialState

    from .config import load_config
    from .simulation import simulate

    optuna.logging.set_verbosity(optuna.logging.WARNING)
    by_key = {c.key: c for c in cases}
    base = load_config(base_raw)
    study = optuna.load_study(study_name=study_name, storage=open_storage(storage_url))
    keys = [c.key for c in cases]
    done = 0

    def objective(trial):
        nonlocal done
        key = _case_param(trial)
        if key is None:  # the queue emptied between the check and the ask (another worker)
            raise optuna.TrialPruned("no waiting case")
        trial.suggest_categorical("case", keys)
        finished = [t for t in study.get_trials(deepcopy=False, states=(TrialState.COMPLETE,))
                    if _case_param(t) == key]
        if finished:  # enqueued twice (two machines at once): already done elsewhere
            raise optuna.TrialPruned("case already complete")
        case = by_key[key]
        cfg = load_config(base, case.overrides)
        result = simulate(cfg)
        row = case_row(case, result, base.name, cfg_hash,
                       overload_force=cfg.devices.intermediate_coupler.shear_force)
        trial.set_user_attr("row", row)
        trial.set_user_attr("status", result.status)
        done += 1
        if progress and not sys.stderr.isatty():  # on a terminal the bar (StudyProgress) shows it
            t = "" if result.tcss is None else f"TCSS {result.tcss:.3f}"
            print(f"  {key}: {result.status} {t} ({result.wall_time:.1f} s)", file=sys.stderr, flush=True)
        return float(result.tcss) if result.tcss is not None else FAILURE_TCSS

    def stop_when_empty(study_, trial_):
        if not study_.get_trials(deepcopy=False, states=(TrialState.WAITING,)):
            study_.stop()

    while study.get_trials(deepcopy=False, states=(TrialState.WAITING,)):
        try:
            study.optimize(objective, callbacks=[stop_when_empty], gc_after_trial=False, catch=(Exception,))
        except ValueError as exc:
            # "Cannot tell a COMPLETE/FAIL trial": another worker popped the same trial (SQLite
            # under concurrent writers), or the trial was declared stale; its row is kept by
            # whoever finished it, so pull the next case.
            if "Cannot tell" not in str(exc):
                raise
    return done


def _fail_stale(study, trials, stale_after: float) -> None:
    """Mark cases RUNNING for longer than ``stale_after`` seconds as failed (a killed worker's;
    storages without heartbeat keep them RUNNING), so that they are queued again."""
    from datetime import datetime, timezone

    from optuna.trial import TrialState

    now = datetime.now(tz=timezone.utc)
    for t in trials:
        if t.state != TrialState.RUNNING or t.datetime_start is None:
            continue
        start = t.datetime_start if t.datetime_start.tzinfo else t.datetime_start.astimezone(timezone.utc)
        if (now - start).total_seconds() > stale_after:
            study._storage.set_trial_state_values(t._trial_id, TrialState.FAIL)


def _csv_rows_done(path: Path, cases: Sequence[Case], cfg_hash: str) -> dict[str, dict]:
    if not path.is_file():
        return {}
    keys = {c.key for c in cases}
    try:
        rows = read_csv(path)
    except (OSError, csv.Error, KeyError):
        return {}
    model = model_fingerprint()
    return {r["case"]: r for r in rows
            if r.get("case") in keys and r.get("config_hash") == cfg_hash and r.get("model_hash") == model
            and r.get("status")}


def run_study(name: str, config="paper", *, out: str | os.PathLike = "runs/studies", workers: int = 1,
              storage: str | None = None, modes: Sequence[str] | None = None, overrides=None,
              plots: bool = True, progress: bool = True, stale_after: float = 900.0) -> dict[str, Any]:
    """Run (or resume) one study or ``all``; write ``<out>/<study>.csv`` and ``<out>/<study>.png``.

    ``storage``: Optuna storage URL (default ``journal:<out>/studies.journal``). ``stale_after``:
    a case RUNNING for longer than this [s] when a run starts is taken for a killed worker's
    and queued again (a paper case takes well under a minute).

    Returns ``{study: {"cases", "computed", "reused", "failed", "csv", "figure"}}``. Bad input
    (study name, modes, config, a case's overrides) raises before anything runs.
    """
    import optuna
    from optuna.trial import TrialState

    from .config import resolve_config
    from .config import load_config

    if not isinstance(workers, int) or workers < 1:
        raise StudyError(f"workers = {workers!r}: must be an integer >= 1")
    if plots:
        from .plots import require_matplotlib

        require_matplotlib("run_study(plots=True) (crash-env study without --no-plots)")
    names = study_names(name)
    base = resolve_config(config, overrides)
    cfg_hash = config_hash(base)
    out = Path(out)
    storage = storage or f"journal:{(out / 'studies.journal').as_posix()}"
    plan = []
    for n in names:
        cases = study_cases(n, base, modes)
        for c in cases:  # every case's config is valid before anything runs
            load_config(base, c.overrides)
        plan.append((n, cases))
    out.mkdir(parents=True, exist_ok=True)
    optuna.logging.set_verbosity(optuna.logging.WARNING)
    summary: dict[str, Any] = {}
    for n, cases in plan:
        csv_path = out / f"{n}.csv"
        reused = _csv_rows_done(csv_path, cases, cfg_hash)
        skey = study_key(n, cfg_hash, cases)
        st = open_storage(storage)
        study = optuna.create_study(study_name=skey, storage=st, direction="minimize", load_if_exists=True)
        study.set_user_attr("crash_env_study", n)
        study.set_user_attr("config", base.name)
        study.set_user_attr("config_hash", cfg_hash)
        trials = study.get_trials(deepcopy=False)
        _fail_stale(study, trials, stale_after)
        trials = study.get_trials(deepcopy=False)
        present = {_case_param(t) for t in trials
                   if t.state in (TrialState.COMPLETE, TrialState.WAITING, TrialState.RUNNING)}
        todo = [c for c in cases if c.key not in reused and c.key not in present]
        for c in todo:
            study.enqueue_trial({"case": c.key}, user_attrs={"case": c.key})
        waiting = len(study.get_trials(deepcopy=False, states=(TrialState.WAITING,)))
        if progress:
            print(f"study {n}: {len(cases)} cases, {len(reused)} from {csv_path.name}, "
                  f"{len(cases) - len(reused) - waiting} already in the storage, {waiting} to run "
                  f"({workers} worker{'s' if workers > 1 else ''})", file=sys.stderr, flush=True)
        computed = 0
        if waiting:
            from .progress import StudyProgress

            args = (storage, skey, base.model_dump(mode="python"), cases, cfg_hash)
            with StudyProgress(storage, skey, len(cases) - len(reused), f"study {n}", enabled=progress):
                if workers == 1:
                    computed = _worker(*args, None, progress)
                else:
                    threads = max(1, (os.cpu_count() or 1) // workers)
                    ctx = mp.get_context("spawn")  # no fork after a Numba thread pool exists
                    with ctx.Pool(workers) as pool:
                        computed = sum(pool.starmap(_worker, [args + (threads, progress)] * workers))
        study = optuna.load_study(study_name=skey, storage=open_storage(storage))
        rows = dict(reused)
        for t in study.get_trials(deepcopy=False, states=(TrialState.COMPLETE,)):
            key = _case_param(t)
            if key is not None and "row" in t.user_attrs and key not in rows:
                rows[key] = t.user_attrs["row"]
        ordered = [rows[c.key] for c in cases if c.key in rows]
        write_csv(csv_path, ordered)
        missing = [c.key for c in cases if c.key not in rows]
        entry = {"cases": len(cases), "computed": computed, "reused": len(cases) - computed - len(missing),
                 "failed": sum(1 for r in ordered if r.get("tcss") in (None, "")), "missing": missing,
                 "csv": str(csv_path), "storage": storage, "study_name": skey}
        if plots and ordered:
            entry["figure"] = str(plot_study(n, read_csv(csv_path), out / f"{n}.png"))
        summary[n] = entry
    return summary


# ---- figures (drawn by crash_env.plots.studies) ------------------------------------------------
def plot_study(name: str, rows: Sequence[Mapping], path: str | os.PathLike) -> Path:
    """One figure of a study from its CSV rows (:mod:`crash_env.plots.studies` draws it): our TCSS
    beside the paper's values / stated trend and the per-indicator breakdown; the sensitivity
    ranking; the EN 15227 indicators against their limits. Written atomically."""
    from .plots import studies as figures

    if name == "sensitivity":
        return figures.plot_sensitivity(sensitivity_ranking(rows), path)
    if name == "en15227":
        return figures.plot_en15227(rows, path)
    study = STUDIES[name]
    return figures.plot_sweep(rows, path, name=name, x_label=study.x_label, paper_trend=study.paper_trend,
                              terms=TCSS_TERMS, paper_axis="paper Table 4" if name == "table4" else None)


def _num(r, k):
    v = r.get(k)
    return None if v in (None, "") else float(v)


def sensitivity_ranking(rows: Sequence[Mapping]) -> list[dict]:
    """Sensitivity rows ranked by the larger |dTCSS| of the low and high value (failed runs
    first, as infinitely sensitive). Each entry: name, key, base value, low/high values, their
    TCSS changes, the indicator whose contribution moves most, statuses, note."""
    base = [r for r in rows if r.get("side") == "base"]
    if not base or _num(base[0], "tcss") is None:
        return []
    b = base[0]
    t0 = _num(b, "tcss")
    out = []
    names = []
    for r in rows:
        if r.get("side") in ("low", "high") and r["label"] not in names:
            names.append(r["label"])
    for name in names:
        e: dict[str, Any] = {"name": name, "key": None, "note": None}
        worst = 0.0
        moves: dict[str, float] = {k: 0.0 for k, _ in TCSS_TERMS}
        for side in ("low", "high"):
            rr = [r for r in rows if r["label"] == name and r.get("side") == side]
            if not rr:
                e[f"v_{side}"] = e[f"d_{side}"] = None
                e[f"status_{side}"] = "not run"
                continue
            r = rr[0]
            e["key"], e["note"] = r["parameter"], r.get("note")
            e[f"v_{side}"] = _num(r, "value")
            e[f"status_{side}"] = r["status"]
            t = _num(r, "tcss")
            e[f"d_{side}"] = None if t is None else t - t0
            if t is None:
                worst = math.inf
            else:
                worst = max(worst, abs(t - t0))
                for k, _ in TCSS_TERMS:
                    d = _num(r, k) - _num(b, k)
                    if abs(d) > abs(moves[k]):
                        moves[k] = d
        e["max_abs"] = worst
        k, d = max(moves.items(), key=lambda kv: abs(kv[1]))
        e["indicator"] = dict(TCSS_TERMS)[k]
        e["indicator_change"] = d
        out.append(e)
    out.sort(key=lambda e: (-e["max_abs"], e["name"]))
    return out
