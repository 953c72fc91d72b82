"""``simulate()``: one collision from a config to a scored result; ``simulate_batch()`` for many.

Config -> :func:`crash_env.model.pack.pack` (arrays and static start) -> one compiled call of
:func:`crash_env.core.simulation.run` -> :class:`SimResult` (EN 15227 indicators, VSS, TCSS,
energy balance, histories with names and units). A run that diverges, runs away, leaves its
track section or derails has a failure ``status`` and no TCSS (``tcss is None``); with
``check=True`` it raises :class:`SimulationError` instead.
"""

from __future__ import annotations

import json
import math
import os
import sys
import threading
import time
import warnings
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any, Mapping

import numpy as np

from .config import Config, ConfigError, load_config
from .files import atomic_write, atomic_write_bytes
from .core import layout as _L
from .core import simulation as _sim
from .core.constants import GRAVITY, RUNAWAY_DISPLACEMENT, RUNAWAY_ROTATION
from .metrics import (
    VehicleIndicators,
    car_end_crush,
    indicator_indices,
    pulse_mean_deceleration,
    signed_window_extreme,
    survival_space,
    train_collision_state_score,
    vehicle_safety_score,
)
from .model.caches import known_finite
from .model import unpack as _unpack
from .model.pack import PackInfo, pack

__all__ = ["simulate", "simulate_batch", "SimResult", "VehicleResult", "InterfaceResult", "Verdict", "History",
           "SimulationError", "OK_STATUSES", "VERDICT_STATUSES", "FAILED_VERDICT_STATUSES", "prepare"]

#: statuses of a run that ended normally (a TCSS exists)
OK_STATUSES = ("end_time", "collision_over")

_MESSAGES = {
    "end_time": "reached the end time",
    "collision_over": "collision over: nothing absorbed for the quiet time",
    "diverged": "the state became non-finite (NaN or infinite) or the kinetic energy grew past 1.1 times its "
                "initial value (nothing in the model is an energy source): the run diverged",
    "runaway": (f"a carbody or frame moved more than {RUNAWAY_DISPLACEMENT} m or "
                f"{RUNAWAY_ROTATION} rad from its static state: outside the model's range"),
    "off_track": "a wheelset left its car's track section (longer run than the section allows)",
    "derailed": "a wheel lifted above the derailment limit (verdicts.derailment_lift_fraction of its flange "
                "height): it has left the rail (EN 15227: each bogie keeps a wheelset on the track)",
    "override": "the ends of an interface moved vertically against each other past verdicts.override_motion_limit "
                "while pressing on each other, or the anti-climber plates lost their overlap: override",
    "survival_space": "a vehicle's end crushed past its crush zone into the survival space by more than "
                      "verdicts.survival_space_limit (EN 15227: at most 50 mm)",
    "off_table": "a wheelset pose left the contact table (its forces were clamped to the table's edge): the run "
                 "left the range where the contact model holds (widen wheel_rail.table_lateral_range, "
                 "table_roll_range or table_yaw_range)",
}

#: failure statuses judged on the whole run (the compiled loop runs on; the verdict reads its
#: indicators at the end), in the order a result reports the first that applies
VERDICT_STATUSES = ("override", "survival_space")
#: every failure status that is a failed EN 15227 verdict (the run was judged, not lost); derailed
#: is the compiled loop's own
FAILED_VERDICT_STATUSES = ("derailed",) + VERDICT_STATUSES

#: how a verdict's value is printed: scale and unit (lengths in mm unless listed)
_VERDICT_UNITS = {"deceleration": (1.0 / GRAVITY, "g")}

_ENERGY_CHANNELS = _L.ENERGY_CHANNELS


class SimulationError(RuntimeError):
    """A run that did not end normally (status not in OK_STATUSES). ``result`` holds it."""

    def __init__(self, result: "SimResult"):
        self.result = result
        super().__init__(f"simulation {result.status} at t = {result.end_time:.4f} s: {result.message}")


@dataclass(frozen=True)
class VehicleResult:
    """One vehicle's EN 15227 indicators, their indices against the limits, and its VSS."""

    name: str  #: e.g. "moving A1"
    side: str  #: "moving" or "standing"
    index: int  #: position in its trainset, 0 at the colliding end
    indicators: VehicleIndicators
    indices: tuple[float, float, float]  #: (wheel lift, car-end crush, acceleration)
    vss: float
    in_tcss: bool  #: summed into the TCSS (``tcss.vehicles``)
    #: (interface, largest crush of this vehicle's own end there [m]) for each of its ends in an
    #: interface; with ``tcss.crush_reading: per_vehicle`` the two ends of an interface sum to
    #: the pair's approach, with ``approach`` each reports the whole approach
    end_crush: tuple[tuple[str, float], ...] = ()

    def to_dict(self) -> dict:
        ind = self.indicators
        return {"name": self.name, "side": self.side, "index": self.index,
                "wheel_lift_m": ind.wheel_lift, "car_end_crush_m": ind.car_end_crush,
                "end_crush_m": dict(self.end_crush),
                "acceleration_m_s2": ind.acceleration, "acceleration_signed_m_s2": ind.acceleration_signed,
                "mean_deceleration_m_s2": ind.mean_deceleration, "survival_space_m": ind.survival_space,
                "index_wheel_lift": self.indices[0], "index_crush": self.indices[1],
                "index_acceleration": self.indices[2], "vss": self.vss, "in_tcss": self.in_tcss}


@dataclass(frozen=True)
class InterfaceResult:
    """One interface's override indicators (docs/model-notes.md, "Verdicts")."""

    name: str  #: "heading" or e.g. "moving A1-A2"
    kind: str  #: "heading" or "intermediate"
    loaded: bool  #: the ends pressed on each other at some time (heading: couplers, anti-climbers or ends)
    #: vertical offset of end b relative to end a at the first load [m]
    offset_at_load: float
    #: largest change of that offset while loaded [m]: the relative vertical motion of the two ends
    override_motion: float
    #: smallest vertical overlap of the anti-climber plates while their faces stood at contact
    #: distance [m] (heading interface; None elsewhere or when the faces never met)
    anti_climber_overlap: float | None
    coupler_overload: str  #: "none", "sheared", "buckled" or "omitted" (out of play: partner obstacle)

    def to_dict(self) -> dict:
        return {"name": self.name, "kind": self.kind, "loaded": self.loaded, "offset_at_load_m": self.offset_at_load,
                "override_motion_m": self.override_motion, "anti_climber_overlap_m": self.anti_climber_overlap,
                "coupler_overload": self.coupler_overload}


@dataclass(frozen=True)
class Verdict:
    """One EN 15227 criterion: passed or not, the value against its limit, and where."""

    criterion: str  #: "derailment", "override", "survival_space" or "deceleration"
    passed: bool
    value: float  #: the worst value over the vehicles or interfaces [m or m/s^2]
    limit: float
    where: str  #: the vehicle or interface of the worst value ("" if none)
    note: str = ""

    def to_dict(self) -> dict:
        return {"passed": self.passed, "value": self.value, "limit": self.limit, "where": self.where,
                "note": self.note}


class History:
    """Time series at the output rate: ``t`` [s] and ``series[name]`` with ``units[name]``.

    Names: ``"<car>/<channel>"`` (car e.g. "moving A1"; channels vx, ax, dz, pitch, dy, yaw,
    lift), ``"<interface>/<channel>"`` (interface "heading" or e.g. "moving A1-A2"; channels
    coupler_force, coupler_compression, anticlimber_force, anticlimber_approach, end_force,
    end_crush (the pair's crush-zone deformation: the approach of the end planes beyond first
    touch or, at the heading interface, of the solid anti-climbers beyond their stroke, whichever
    goes further; negative while apart),
    end_dz (vertical offset of end b relative to end a: at the heading interface, standing cab
    end minus moving cab end, global z), interlock_force), ``"energy/<term>"`` [J] and
    ``"momentum/x"`` [kg m/s]: the generalised longitudinal momentum, the sum of mass x velocity
    over every body's x DOF (global x), a wheelset with its rolling mass m + I_wy / r0^2, so its
    spin's angular momentum over r0 is included. The rails' rolling reaction only moves momentum
    between a wheelset's translation and its spin, so this sum is conserved when no creep acts
    along x (``wheel_rail.longitudinal_creep: false``); the bodies' linear momentum alone is not.

    The series are rows of one contiguous copy of the run's output table, made on first access
    (a design search that reads only the scores never pays for it). Until then a result of
    :func:`simulate_batch` holds a view of the batch's output buffer, which stays allocated while
    any of the batch's results is kept (``copy.deepcopy(result)`` keeps only its own rows).
    """

    __slots__ = ("_table", "_columns", "_unit_of", "_t", "_series", "_units")

    def __init__(self, table: np.ndarray, columns: dict[str, int], units: dict[str, str]):
        """``table``: (rows, channels), time in column 0; ``columns``: series name -> column;
        ``units``: series name -> unit (read, not kept: copied on access)."""
        self._table, self._columns, self._unit_of = table, columns, units
        self._t = self._series = self._units = None

    def _materialise(self) -> None:
        cols = np.ascontiguousarray(self._table.T)  # one copy, channel by channel: each series is a row of it
        self._t = cols[0]
        self._series = {name: cols[j] for name, j in self._columns.items()}

    @property
    def t(self) -> np.ndarray:
        if self._t is None:
            self._materialise()
        return self._t

    @property
    def series(self) -> dict[str, np.ndarray]:
        if self._series is None:
            self._materialise()
        return self._series

    @property
    def units(self) -> dict[str, str]:
        if self._units is None:
            self._units = dict(self._unit_of)
        return self._units

    def __getitem__(self, name: str) -> np.ndarray:
        try:
            return self.series[name]
        except KeyError:
            from .config.base import did_you_mean

            hint = did_you_mean(name, self.series)
            raise KeyError(f"no history series {name!r}{hint}") from None

    def names(self) -> list[str]:
        return list(self._columns)

    def __repr__(self) -> str:
        rows = self._table.shape[0]
        span = f", t = 0 to {self._table[-1, 0]:.4g} s" if rows else ""
        return f"History({len(self._columns)} series, {rows} rows{span})"

    def __getstate__(self):
        return self._table, self._columns, self._unit_of

    def __setstate__(self, state):
        self.__init__(*state)


@dataclass(frozen=True)
class SimResult:
    """Outcome of one collision. ``tcss`` is None unless ``ok``."""

    status: str
    message: str
    tcss: float | None
    vehicles: tuple[VehicleResult, ...]
    energy: dict[str, float]
    history: History
    settings: dict[str, Any]
    end_time: float
    steps: int
    wall_time: float
    warnings: tuple[str, ...] = ()
    config_name: str = ""
    interfaces: tuple[str, ...] = field(default=())
    #: per interface (same order as ``interfaces``): the coupler's overload record, "none",
    #: "sheared" or "buckled" (for the heading pair: either coupler)
    coupler_overload: tuple[str, ...] = field(default=())
    #: wheel contact evaluations whose wheelset pose lay outside the contact table and were
    #: clamped to its edge (the run info's RI_OFF_TABLE); 0 in a clean run. Any of them in a run that would
    #: otherwise end normally makes it a failure, status "off_table" (docs/model-notes.md, "Verdicts")
    out_of_table: int = 0
    #: per interface (same order as ``interfaces``): override indicators
    interface_results: tuple[InterfaceResult, ...] = field(default=())
    #: criterion -> :class:`Verdict` (derailment, override, survival_space, deceleration); a failed
    #: derailment, override or survival-space verdict is the run's failure status
    verdicts: dict[str, Verdict] = field(default_factory=dict)

    @property
    def ok(self) -> bool:
        return self.status in OK_STATUSES

    def vehicle(self, name: str) -> VehicleResult:
        for v in self.vehicles:
            if v.name == name:
                return v
        raise KeyError(f"no vehicle {name!r}; vehicles: {', '.join(v.name for v in self.vehicles)}")

    def to_dict(self) -> dict:
        """JSON-safe summary (no histories; NaN and infinities become None)."""
        return _json_safe({
            "config": self.config_name, "status": self.status, "ok": self.ok, "message": self.message,
            "tcss": self.tcss, "end_time_s": self.end_time, "steps": self.steps,
            "wall_time_s": self.wall_time, "settings": self.settings,
            "vehicles": [v.to_dict() for v in self.vehicles],
            "energy_J": {k: v for k, v in self.energy.items() if k not in ("balance_error", "balance_error_end")},
            "energy_balance_error": self.energy.get("balance_error"),
            "out_of_table": self.out_of_table,
            "warnings": list(self.warnings),
            "coupler_overload": dict(zip(self.interfaces, self.coupler_overload)),
            "interfaces": [i.to_dict() for i in self.interface_results],
            "verdicts": {k: v.to_dict() for k, v in self.verdicts.items()},
        })

    def save(self, directory: str | os.PathLike) -> Path:
        """Write ``result.json`` and ``history.npz`` (with ``units.json`` inside) into directory,
        each atomically (temporary file, then rename). Returns the directory."""
        d = Path(directory)
        d.mkdir(parents=True, exist_ok=True)
        _atomic_write(d / "result.json", json.dumps(self.to_dict(), indent=2, allow_nan=False).encode())
        buf_arrays = {"t": self.history.t, **{k.replace("/", "__"): v for k, v in self.history.series.items()}}
        atomic_write(d / "history.npz",
                     lambda fh: np.savez_compressed(fh, **buf_arrays, units=np.array(json.dumps(self.history.units))))
        return d

    def table(self) -> str:
        """A readable result table: TCSS, per-vehicle indicators against their limits, energy."""
        s = self.settings
        lines = [f"crash_env: {self.config_name}  status: {self.status} ({self.message})",
                 f"  simulated {self.end_time:.3f} s in {self.steps} steps, {self.wall_time:.2f} s wall"]
        if self.out_of_table:
            lines.append(f"  OUT OF TABLE: {self.out_of_table} wheel contact evaluations clamped to the "
                         "contact-table edge (see warnings)")
        if self.tcss is not None:
            lines.append(f"  TCSS = {self.tcss:.3f}   (sum of VSS over {s['vehicles']} trainsets + 10; "
                         f"Eq. 24-25; crush read {s['crush_reading'].replace('_', ' ')})")
        else:
            lines.append("  TCSS: none (the run did not end normally)")
        lim = (s["wheel_lift_limit_m"], s["crush_limit_m"], s["acceleration_limit_m_s2"])
        lines.append("")
        lines.append(f"  {'vehicle':<14}{'wheel lift':>12}{'crush':>10}{'acc 30 ms':>11}"
                     f"{'Idx wl':>9}{'Idx cru':>9}{'Idx acc':>9}{'VSS':>8}  {'decel 30 ms':>11}{'pulse':>8}"
                     f"{'survival':>11}")
        lines.append(f"  {'limit':<14}{lim[0] * 1e3:>9.1f} mm{lim[1] * 1e3:>7.1f} mm"
                     f"{lim[2] / GRAVITY:>9.2f} g{'':>35}{s['deceleration_limit_m_s2'] / GRAVITY:>7.2f} g"
                     f"{s['survival_space_limit_m'] * 1e3:>8.1f} mm")
        for v in self.vehicles:
            i = v.indicators
            mark = "" if v.in_tcss else "  (not summed)"
            lines.append(f"  {v.name:<14}{i.wheel_lift * 1e3:>9.1f} mm{i.car_end_crush * 1e3:>7.1f} mm"
                         f"{i.acceleration / GRAVITY:>9.2f} g{v.indices[0]:>9.2f}{v.indices[1]:>9.2f}"
                         f"{v.indices[2]:>9.2f}{v.vss:>8.3f}  {i.acceleration_signed / GRAVITY:>9.2f} g"
                         f"{i.mean_deceleration / GRAVITY:>6.2f} g{i.survival_space * 1e3:>8.1f} mm{mark}")
        lines.append("  (decel 30 ms: the same 30 ms mean with its sign, deceleration positive, a push forward "
                     "negative; pulse: mean deceleration over the collision pulse)")
        if self.interface_results:
            lines.append("")
            lines.append(f"  {'interface':<18}{'override motion':>16}{'a-c overlap':>13}   coupler")
            lines.append(f"  {'limit':<18}{s['override_motion_limit_m'] * 1e3:>13.1f} mm{'> 0':>13}")
            for it in self.interface_results:
                ov = "-" if it.anti_climber_overlap is None else f"{it.anti_climber_overlap * 1e3:.1f} mm"
                mot = f"{it.override_motion * 1e3:.1f} mm" if it.loaded else "never loaded"
                lines.append(f"  {it.name:<18}{mot:>16}{ov:>13}   {it.coupler_overload}")
        if self.verdicts:
            lines.append("")
            lines.append("  verdicts (EN 15227): " + ", ".join(
                f"{k.replace('_', ' ')} {'pass' if v.passed else 'FAIL'}" for k, v in self.verdicts.items()))
            for k, v in self.verdicts.items():
                if not v.passed:
                    scale, unit = _VERDICT_UNITS.get(k, (1e3, "mm"))
                    lines.append(f"    {k.replace('_', ' ')}: {v.value * scale:.1f} {unit} at {v.where} (limit "
                                 f"{v.limit * scale:.1f} {unit}){': ' + v.note if v.note else ''}")
        e = self.energy
        ke = e["initial_kinetic"]
        lines.append("")
        lines.append(f"  energy (initial kinetic {ke / 1e6:.3f} MJ):")
        for key, label in (("kinetic", "kinetic at the end"), ("absorbed_couplers", "couplers"),
                           ("absorbed_anti_climbers", "anti-climbers"), ("absorbed_car_ends", "car-end crush"),
                           ("dissipated_dampers", "dampers"), ("dissipated_creep", "wheel-rail creep"),
                           ("dissipated_friction", "car-end friction"), ("elastic_change", "elastic change")):
            lines.append(f"    {label:<22}{e[key] / 1e6:>9.3f} MJ  {100 * e[key] / ke:>6.2f} %")
        lines.append(f"    {'balance error':<22}{'':>9}     {100 * e['balance_error']:>6.3f} % (largest over the run)")
        for w in self.warnings:
            lines.append(f"  warning: {w}")
        return "\n".join(lines)


def _json_safe(obj):
    """NaN and infinities become None (strict JSON)."""
    if isinstance(obj, float):
        return obj if math.isfinite(obj) else None
    if isinstance(obj, dict):
        return {k: _json_safe(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_json_safe(v) for v in obj]
    return obj


_atomic_write = atomic_write_bytes  # module-level name: tests interrupt it


# ---------------------------------------------------------------------------------------------
def _as_config(config_or_path, overrides) -> Config:
    if not isinstance(config_or_path, (Config, Mapping, str, os.PathLike)):
        raise TypeError(f"config = {_short(config_or_path)}: must be a Config, a YAML path or a mapping")
    if overrides is not None and not isinstance(overrides, (Mapping, list, tuple, str)):
        raise TypeError(f"overrides = {overrides!r}: must be a mapping {{'dotted.key': value}} or a list of 'key=value'")
    return load_config(config_or_path, overrides)


#: Most integration steps one run may take, and most memory its stored histories may take:
#: beyond either, ``prepare`` refuses the config before anything is allocated or runs.
MAX_STEPS = 50_000_000
MAX_HISTORY_BYTES = 2 << 30


def _check_run_size(config: Config) -> None:
    """Refuse, naming the field, a run too long for its buffers (they are allocated up front)."""
    sc, integ = config.scenario, config.integration
    dt = integ.time_step
    steps = sc.end_time / dt
    problems = []
    if not math.isfinite(steps) or steps > MAX_STEPS:
        problems.append(f"scenario.end_time = {sc.end_time:g}: with integration.time_step = {dt:g} s that is "
                        f"{steps:.3g} steps; must be at most {MAX_STEPS:.3g} steps (end_time <= "
                        f"{MAX_STEPS * dt:.4g} s at this step)")
    else:
        per_out = 1.0 / (integ.output_rate * dt)
        out_every = max(1, round(per_out)) if math.isfinite(per_out) else 1
        rows = steps / out_every + 2
        nc = len(config.trainsets.moving.cars) + len(config.trainsets.standing.cars)
        size = rows * _L.n_channels(nc, max(nc - 1, 1)) * 8
        if size > MAX_HISTORY_BYTES:
            problems.append(f"integration.output_rate = {integ.output_rate:g}: the stored histories would take "
                            f"{size / 2**30:.3g} GiB ({rows:.3g} rows over scenario.end_time = {sc.end_time:g} s); "
                            f"must be at most {MAX_HISTORY_BYTES / 2**30:g} GiB: lower integration.output_rate "
                            f"or scenario.end_time")
    window = config.tcss.acceleration_window / dt
    if not math.isfinite(window) or window > MAX_STEPS:
        problems.append(f"tcss.acceleration_window = {config.tcss.acceleration_window:g}: {window:.3g} steps of "
                        f"integration.time_step = {dt:g} s; must be at most {MAX_STEPS:.3g} steps")
    if problems:
        raise ConfigError(problems)


#: what the model builders raise on a config the schema accepts but no model can be built from
_BUILD_ERRORS = (ValueError, ArithmeticError, np.linalg.LinAlgError, MemoryError)


def _pack_checked(config: Config):
    """``pack(config)``; a builder's numeric failure (singular matrix, overflow, a value no
    table can hold) becomes a ConfigError quoting it, and so does a non-finite packed array:
    nothing non-finite reaches the compiled loop."""
    try:
        packed, info = pack(config)
    except ConfigError:
        raise
    except _BUILD_ERRORS as exc:
        tb = exc.__traceback__
        while tb.tb_next is not None:
            tb = tb.tb_next
        where = f"{Path(tb.tb_frame.f_code.co_filename).stem}.{tb.tb_frame.f_code.co_name}"
        raise ConfigError([f"the model cannot be built from this configuration ({type(exc).__name__} in {where}: "
                           f"{exc}); rule: every value within its physical range (compare configs/paper.yaml)"]
                          ) from exc
    bad = [name for name in packed._fields
           if not known_finite(getattr(packed, name))
           and np.issubdtype(np.asarray(getattr(packed, name)).dtype, np.floating)
           and not np.all(np.isfinite(getattr(packed, name)))]
    bad += [name for name in ("x0", "v0") if not np.all(np.isfinite(getattr(info, name)))]
    if bad:
        raise ConfigError([f"the model built from this configuration has non-finite values in {', '.join(bad)} "
                           f"(overflow: some value far outside its physical range); rule: every model array "
                           f"finite before the simulation runs (compare configs/paper.yaml)"])
    return packed, info


_BLAS = []


def _one_blas_thread():
    """The model's builders on one BLAS thread (threadpoolctl): their matrices are small (a
    34 x 34 eigen-decomposition per car at rest, track factorisations), and OpenBLAS's threads
    made one such call 150 times slower (31 ms against 0.2 ms) on a busy 2-core machine, where
    a batch's own threads or a second test worker hold the cores. Same results, bit for bit
    (tools/bitwise.py): the kernels split work across threads, not sums."""
    if not _BLAS:
        from threadpoolctl import ThreadpoolController

        _BLAS.append(ThreadpoolController())
    return _BLAS[0].limit(limits=1, user_api="blas")


def prepare(config: Config):
    """Pack a config and check its time step: (Packed, PackInfo). Raises ConfigError before any
    simulation when the step is unstable for the stiffest element present, when the run would
    exceed MAX_STEPS or MAX_HISTORY_BYTES, or when no finite model can be built from it."""
    _check_run_size(config)
    with _one_blas_thread():
        packed, info = _pack_checked(config)
    _end_shares(config, info)  # the crush reading can be computed for these car ends
    dt = config.integration.time_step
    if dt > info.stable_step:
        raise ConfigError([
            f"integration.time_step = {dt:g}: must be <= {info.stable_step:.3g} s, the stable step of "
            f"the stiffest element present ({info.stiffest}; Zhai psi = {config.integration.psi}, "
            f"phi = {config.integration.phi})"
        ])
    if dt > 0.8 * info.stable_step:
        warnings.warn(f"integration.time_step = {dt:g} s is above 80 % of the stable step "
                      f"{info.stable_step:.3g} s ({info.stiffest})", stacklevel=3)
    return packed, info


def _buffers(packed, info: PackInfo):
    nc = info.x0.shape[0]
    ni = packed.if_cars.shape[0]
    rows = info.n_steps // info.out_every + 2
    return (info.x0.copy(), info.v0.copy(), np.zeros((ni, _L.I_N)),
            np.zeros((rows, _L.n_channels(nc, ni))), np.zeros(nc), np.zeros(nc), np.zeros(_L.RI_N))


def simulate(config_or_path, overrides=None, *, progress: bool = False, check: bool = False) -> SimResult:
    """Simulate one collision.

    ``config_or_path``: a :class:`Config`, a YAML path or a raw mapping; ``overrides``:
    ``{"dotted.key": value}`` or ``["key=value", ...]``; ``progress``: show a progress bar
    (tqdm) over simulated time; ``check``: raise :class:`SimulationError` unless the run ends
    normally. Config problems raise :class:`ConfigError` before anything runs.
    """
    for name, flag in (("progress", progress), ("check", check)):
        if not isinstance(flag, (bool, np.bool_)):
            raise TypeError(f"{name} = {flag!r}: must be True or False")
    config = _as_config(config_or_path, overrides)
    packed, info = prepare(config)
    if progress and kernels_cached() is False:
        print(COMPILE_NOTICE, file=sys.stderr, flush=True)
    x, v, ist, hist, acc, lift, inf = _buffers(packed, info)
    t0 = time.perf_counter()
    try:
        if progress:
            _run_with_progress(packed, info, x, v, ist, hist, acc, lift, inf)
        else:
            _sim.run(packed, x, v, ist, hist, acc, lift, inf)
        arithmetic = None
    except ArithmeticError as exc:  # a division by zero inside the compiled loop: diverged
        arithmetic = exc
    wall = time.perf_counter() - t0
    result = _result(config, packed, info, ist, hist, acc, lift, inf, wall)
    if arithmetic is not None:
        result = _arithmetic_failure(result, arithmetic)
    if check and not result.ok:
        raise SimulationError(result)
    return result


#: what a first run on a fresh install says before it compiles (benchmarks/results.json,
#: startup.cold_cache: 34 s on the 2-core reference machine, more on a busy one; a batch runs the
#: same kernels)
COMPILE_NOTICE = ("crash_env: compiling the simulation kernels for this machine, once (about 30-50 s on 2 cores; "
                  "later runs load them from the cache in about 2 s)")


def kernels_cached() -> bool | None:
    """Whether the compiled time loop is in Numba's on-disk cache for this source (True), must be
    compiled on its first call (False), or cannot be told (None: a Numba without that cache)."""
    try:
        return bool(_sim.run._cache._cache_file._load_index())
    except Exception:  # noqa: BLE001 - Numba internals: no answer rather than a wrong one
        return None


def _arithmetic_failure(result: SimResult, exc: ArithmeticError) -> SimResult:
    """The result of a run stopped by an arithmetic error in the compiled loop: status diverged."""
    return replace(result, status="diverged", tcss=None,
                   message=f"{_MESSAGES['diverged']} ({type(exc).__name__} in the compiled loop: {exc})")


def _run_with_progress(packed, info, x, v, ist, hist, acc, lift, inf) -> None:
    from tqdm.auto import tqdm

    error: list[BaseException] = []

    def target():
        try:
            _sim.run(packed, x, v, ist, hist, acc, lift, inf)
        except BaseException as exc:  # pragma: no cover - re-raised below
            error.append(exc)

    th = threading.Thread(target=target, daemon=True)
    dt = float(packed.sim[_L.S_DT])
    with tqdm(total=round(info.n_steps * dt, 6), unit="s sim", desc="collision",
              bar_format="{l_bar}{bar}| {n:.3f}/{total:.3f} s simulated [{elapsed}<{remaining}]") as bar:
        th.start()
        while th.is_alive():
            th.join(0.2)
            bar.n = round(inf[_L.RI_STEPS] * dt, 6)
            bar.refresh()
        bar.n = round(inf[_L.RI_STEPS] * dt, 6)
        bar.refresh()
    if error:
        raise error[0]


def simulate_batch(configs, *, threads: int | None = None, refused: str = "raise") -> list:
    """Simulate many designs at once, one design per thread.

    Any configs: each design has its own arrays, so designs may differ in structure (cars,
    tables), end time, time step and output rate. ``threads``: how many designs run at the same
    time (default: ``numba.config.NUMBA_NUM_THREADS``, all cores unless the ``NUMBA_NUM_THREADS``
    environment variable says fewer). Each thread runs the compiled
    :func:`crash_env.core.simulation.run` of :func:`simulate` on one design (the loop releases the
    GIL), and a free thread takes the next design: designs end at different times (early stop).
    The results are those of :func:`simulate`, bit for bit; a design whose run raises an
    arithmetic error fails alone (status ``diverged``).

    ``refused``: ``"raise"`` (default) prepares every design before any runs, and a config that
    cannot be prepared (:func:`prepare`: an unstable step, a model that cannot be built) raises
    its ConfigError; ``"return"`` gives that ConfigError in place of the design's result, and
    prepares each design while the ones before it run (the model build, in Python, overlaps the
    compiled runs: a sample of many designs, each with its own model, runs about 1.5 times as fast).
    """
    import numba

    if isinstance(configs, (Config, Mapping, str, os.PathLike)) or not isinstance(configs, (list, tuple)):
        raise TypeError(f"configs = {_short(configs)}: must be a list of configs (Config, YAML path or mapping), "
                        f"one per design")
    if threads is not None and (isinstance(threads, (bool, np.bool_)) or not isinstance(threads, (int, np.integer))
                                or threads < 1):
        raise ValueError(f"threads = {threads!r}: must be an integer >= 1")
    if refused not in ("raise", "return"):
        raise ValueError(f"refused = {refused!r}: must be 'raise' or 'return'")
    configs = [_as_config(c, None) for c in configs]
    if not configs:
        return []
    n = len(configs)
    preps: list = [None] * n
    bufs: list = [None] * n
    out: list = [None] * n
    failed: dict[int, ArithmeticError] = {}

    def one(i: int) -> None:
        try:
            _sim.run(preps[i][0], *bufs[i])
        except ArithmeticError as exc:
            failed[i] = exc

    def ready(i: int) -> bool:
        """Prepare design i; False where it is refused (``refused="return"``)."""
        try:
            preps[i] = prepare(configs[i])
        except ConfigError as exc:
            if refused == "raise":
                raise
            out[i] = exc
            return False
        bufs[i] = _buffers(*preps[i])
        return True

    n_threads = min(int(threads) if threads is not None else numba.config.NUMBA_NUM_THREADS, n)
    if refused == "raise":
        todo = [i for i in range(n) if ready(i)]  # every design checked before any runs
    t0 = time.perf_counter()
    if n_threads <= 1:
        for i in (todo if refused == "raise" else range(n)):
            if refused == "raise" or ready(i):
                one(i)
    else:
        from concurrent.futures import ThreadPoolExecutor

        with ThreadPoolExecutor(max_workers=n_threads, thread_name_prefix="crash-env-batch") as pool:
            if refused == "raise":
                futures = [pool.submit(one, i) for i in todo]
            else:  # this thread prepares design i + 1 while the pool runs design i
                futures = [pool.submit(one, i) for i in range(n) if ready(i)]
            for fut in futures:
                fut.result()  # anything but an arithmetic error is raised here
    wall = (time.perf_counter() - t0) / n
    for i in range(n):
        if preps[i] is not None:
            r = _result(configs[i], *preps[i], *bufs[i][2:], wall)
            out[i] = _arithmetic_failure(r, failed[i]) if i in failed else r
    return out


def _short(x) -> str:
    text = repr(x)
    return text if len(text) <= 60 else text[:57] + "..."


# ---------------------------------------------------------------------------------------------
def _end_kind(config: Config, layout, car: int, end: str) -> str:
    ct = config.car_types[layout.cars[car].car_type]
    return (ct.front_end if end == "front" else ct.rear_end).kind


def _end_shares(config: Config, info: PackInfo) -> np.ndarray:
    """Fraction of each interface's approach taken by its end a (``tcss.crush_reading:
    per_vehicle``): 1/2, since the two ends are in series (same force) and of the same type,
    hence the same force law. Two ends of different types would split it by their own laws,
    which the car-end contact (one law per interface) does not carry: refused, naming them."""
    layout = info.layout
    shares = np.full(len(layout.interfaces), 0.5)
    if config.tcss.crush_reading != "per_vehicle":
        return shares
    problems = []
    for itf in layout.interfaces:
        ka, kb = _end_kind(config, layout, itf.car_a, itf.end_a), _end_kind(config, layout, itf.car_b, itf.end_b)
        if ka != kb:
            a, b = layout.cars[itf.car_a], layout.cars[itf.car_b]
            problems.append(
                f"tcss.crush_reading = 'per_vehicle': the ends meeting at {a.side} {a.name} ({itf.end_a} end, "
                f"{ka}) and {b.side} {b.name} ({itf.end_b} end, {kb}) are of different types; rule: the per-vehicle "
                "crush splits the pair's approach at equal force, which needs both ends of one type (one force "
                "law); make the two ends' kind equal or set tcss.crush_reading: approach")
    if problems:
        raise ConfigError(problems)
    return shares


def _result(config: Config, packed, info: PackInfo, ist, hist, acc, lift, inf, wall) -> SimResult:
    run = _unpack.run_info(inf)
    status, steps, rows = run.status, run.steps, run.rows
    h = hist[:rows]
    layout = info.layout
    nc = len(layout.cars)
    ni = len(layout.interfaces)
    names = info.car_names
    if_names = []
    for itf in layout.interfaces:
        if itf.kind == "heading":
            if_names.append("heading")
        else:
            a, b = layout.cars[itf.car_a], layout.cars[itf.car_b]
            first, second = sorted((a, b), key=lambda c: c.index)
            if_names.append(f"{a.side} {first.name}-{second.name}")
    columns, units = _unpack.history_columns(names, tuple(if_names))
    history = History(h, columns, units)
    memory = [_unpack.interface_memory(ist[k], itf.kind == "heading") for k, itf in enumerate(layout.interfaces)]

    ke0 = info.initial_kinetic
    et = _unpack.energy_table(h, nc, ni)
    E = et.table
    total = E.sum(axis=1)
    if ke0 > 0 and rows > 0 and np.all(np.isfinite(total)):
        err = (total - total[0]) / ke0
        bal, bal_end = float(np.max(np.abs(err))), float(err[-1])
    else:
        bal = bal_end = float("nan")
    energy = {"initial_kinetic": ke0, "kinetic": et.last("kinetic"),
              "elastic_change": float(sum(et.last(n) - et.first(n) for n in et.ELASTIC))}
    for ch in _ENERGY_CHANNELS:
        if ch.startswith(("absorbed", "dissipated")):
            energy[ch] = et.last(ch)
    energy["balance_error"] = bal
    energy["balance_error_end"] = bal_end

    tc = config.tcss
    vd = config.verdicts
    wl_limit = tc.wheel_lift_limit_fraction * info.flange_height
    derail_limit = vd.derailment_lift_fraction * info.flange_height
    limits = (wl_limit, tc.crush_limit, tc.acceleration_limit)
    approach = np.array([m.crush_max for m in memory])
    if_pairs = np.array([(itf.car_a, itf.car_b) for itf in layout.interfaces], dtype=np.int64).reshape(ni, 2)
    shares = _end_shares(config, info)
    obstacle = info.obstacle_path  # partner 'obstacle': the heading interface's series path
    cab_crush = None
    if obstacle is not None:  # the cab's share of the series pair's approach: its crush on the pack's path
        k = next(k for k, itf in enumerate(layout.interfaces) if itf.kind == "heading")
        cab_crush = float(np.interp(max(approach[k], 0.0), [p[0] for p in obstacle.curve], obstacle.crush_a))
        shares = shares.copy()
        shares[k] = cab_crush / approach[k] if approach[k] > 0.0 else 1.0
    per_end, crush = car_end_crush(approach, if_pairs, nc, tc.crush_reading, shares)
    # survival space: each end's own crush (half its pair's: in series at one force) past its own zone
    # (the crush zone its end brings to the interface: car_ends.cab at the heading one,
    # car_ends.intermediate between cars, or the car type's own)
    survival = np.zeros(nc)
    for k, itf in enumerate(layout.interfaces):
        for c, end in ((itf.car_a, itf.end_a), (itf.car_b, itf.end_b)):
            own = 0.5 * max(approach[k], 0.0)
            if obstacle is not None and itf.kind == "heading":
                if c == itf.car_b:  # the obstacle is no vehicle: it has no survival space
                    continue
                own = cab_crush
            zone = config.end_devices(layout.cars[c].side, layout.cars[c].index, end).crush_zone.length
            survival[c] = max(survival[c], survival_space(own, zone))
    t_h = h[:, 0]
    vehicles = []
    for c, car in enumerate(layout.cars):
        # the channel is global x; a trainset's own sense faces the collision: +x moving, -x standing
        v_own = (1.0 if car.side == "moving" else -1.0) * _unpack.car_velocity(h, c)
        ok_hist = rows >= 2 and bool(np.all(np.isfinite(v_own)))
        signed = signed_window_extreme(t_h, v_own, tc.acceleration_window) if ok_hist else float("nan")
        pulse = pulse_mean_deceleration(t_h, v_own) if ok_hist else float("nan")
        ind = VehicleIndicators(float(lift[c]), float(crush[c]), float(acc[c]), signed, pulse, float(survival[c]))
        idx = indicator_indices(ind, *limits)
        # an obstacle is no vehicle of the verdicts or the TCSS (docs/model.md 8b)
        in_tcss = (tc.vehicles == "both" or car.side == "moving") and not (obstacle is not None and car.side == "standing")
        ends = tuple((if_names[k], float(per_end[k, e])) for k in range(ni) for e in range(2) if if_pairs[k, e] == c)
        vehicles.append(VehicleResult(names[c], car.side, car.index, ind, idx, vehicle_safety_score(idx), in_tcss,
                                      ends))
    overload = ["sheared" if m.sheared else "buckled" if m.buckled else "none" for m in memory]
    if obstacle is not None:  # the coupler does not meet an obstacle (docs/model.md 8b): it is out of play
        overload = ["omitted" if itf.kind == "heading" else o for itf, o in zip(layout.interfaces, overload)]
    itf_results = []
    plate = config.devices.anti_climber.plate_height
    for k, (itf, m) in enumerate(zip(layout.interfaces, memory)):
        met = itf.kind == "heading" and (m.anti_climber_max > 0.0 or m.anti_climber_face_offset > 0.0)
        overlap = plate - m.anti_climber_face_offset if met else None
        itf_results.append(InterfaceResult(if_names[k], itf.kind, m.loaded, m.offset_at_load, m.override_motion,
                                           overlap, overload[k]))
    if obstacle is None:
        verdicts = _verdicts(status, vd, derail_limit, vehicles, itf_results)
    else:  # the obstacle is no vehicle; override is a vehicle-to-vehicle criterion: not at the heading interface
        verdicts = _verdicts(status, vd, derail_limit, [v for v in vehicles if v.side == "moving"],
                             [i for i in itf_results if i.kind != "heading"])
        o = verdicts["override"]
        verdicts["override"] = Verdict("override", o.passed, o.value, o.limit, o.where,
                                       "within the moving unit only: override does not apply to a road vehicle")
    ok = status in OK_STATUSES
    oot = run.out_of_table
    if ok:
        for name in VERDICT_STATUSES:
            if not verdicts[name].passed:
                status = name
                ok = False
                break
    if ok and oot > 0:
        status, ok = "off_table", False
    values_finite = all(math.isfinite(x) for v in vehicles for x in (v.vss,))
    tcss = train_collision_state_score([v.vss for v in vehicles if v.in_tcss]) if ok and values_finite else None
    if ok and not values_finite:
        status = "diverged"
    warn = []
    if oot > 0:
        per_wheel_step = oot / max(steps * info.wheel_loads.size * 2, 1)
        warn.append(f"a wheelset pose left the contact table {oot} times (clamped to its edge; about "
                    f"{100 * per_wheel_step:.3g} % of wheel-steps): contact forces there are the edge's, "
                    "not the pose's")
    warn.extend(_fit_warnings(packed, memory, if_names))
    settings = {"wheel_lift_limit_m": wl_limit, "crush_limit_m": tc.crush_limit,
                "acceleration_limit_m_s2": tc.acceleration_limit, "acceleration_window_s": tc.acceleration_window,
                "vehicles": tc.vehicles, "crush_reading": tc.crush_reading,
                "attitude": config.scenario.attitude, "flange_height_m": info.flange_height,
                "derailment_lift_m": derail_limit, "override_motion_limit_m": vd.override_motion_limit,
                "anti_climber_plate_height_m": plate,
                "survival_space_limit_m": vd.survival_space_limit, "deceleration_limit_m_s2": vd.deceleration_limit,
                "time_step_s": info.time_step, "method": config.integration.method,
                "fidelity": config.integration.fidelity,
                "stable_step_s": info.stable_step, "stiffest_element": info.stiffest,
                "partner": config.trainsets.standing.partner}
    return SimResult(status=status, message=_MESSAGES[status], tcss=tcss, vehicles=tuple(vehicles),
                     energy=energy, history=history, settings=settings,
                     end_time=steps * info.time_step, steps=steps, wall_time=wall,
                     warnings=tuple(warn), config_name=config.name, interfaces=tuple(if_names),
                     coupler_overload=tuple(overload), out_of_table=oot, interface_results=tuple(itf_results),
                     verdicts=verdicts)


def _verdicts(status: str, vd, derail_limit: float, vehicles, itf_results) -> dict[str, Verdict]:
    """The EN 15227 criteria of a run (docs/model-notes.md, "Verdicts")."""
    def worst(items, key):
        # the largest finite value and where (the first of equals); nowhere for a value of 0
        vals = [(key(x), x.name) for x in items if math.isfinite(key(x))]
        value, where = max(vals, key=lambda vn: vn[0]) if vals else (0.0, "")
        return value, where if value > 0.0 else ""

    lift, lift_at = worst(vehicles, lambda v: v.indicators.wheel_lift)
    derailed = status == "derailed"
    out = {"derailment": Verdict("derailment", not derailed and lift <= derail_limit, lift, derail_limit, lift_at,
                                 "the run ended there" if derailed else "")}
    motion, motion_at = worst([i for i in itf_results if i.loaded], lambda i: i.override_motion)
    lost = [i.name for i in itf_results if i.anti_climber_overlap is not None and i.anti_climber_overlap <= 0.0]
    note = f"anti-climber plates lost their overlap at {', '.join(lost)}" if lost else ""
    out["override"] = Verdict("override", motion <= vd.override_motion_limit and not lost, motion,
                              vd.override_motion_limit, motion_at, note)
    surv, surv_at = worst(vehicles, lambda v: v.indicators.survival_space)
    out["survival_space"] = Verdict("survival_space", surv <= vd.survival_space_limit, surv, vd.survival_space_limit,
                                    surv_at)
    dec, dec_at = worst(vehicles, lambda v: v.indicators.mean_deceleration)
    out["deceleration"] = Verdict("deceleration", dec <= vd.deceleration_limit, dec, vd.deceleration_limit, dec_at,
                                  "reported; charged in the TCSS through the 30 ms acceleration")
    return out


def _fit_warnings(packed, memory, if_names) -> list[str]:
    """Where the car-end law left the range of its fits: a steady coefficient eta capped at
    car_ends.steady_ratio_max (Eq. 16-20 extrapolated, a plateau above the peak force)."""
    out = []
    for k, m in enumerate(memory):
        if not m.car_end_started:
            continue
        raw, cap = _unpack.car_end_eta(packed.ce_par[k], m.car_end_impact_speed)
        if raw > cap:
            out.append(f"car-end steady coefficient eta = {raw:.3f} at {if_names[k]} (fits of Eq. 16-20 at an approach "
                       f"of {m.car_end_impact_speed:.2f} m/s, below their 10-40 m/s) capped at "
                       f"car_ends.steady_ratio_max = {cap:g}: no steady force above P_max")
    return out
