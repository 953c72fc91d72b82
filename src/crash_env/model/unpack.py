"""The result side of the seam, opposite :mod:`crash_env.model.pack`: the core's memory after a
run, read through names.

The compiled loop (:func:`crash_env.core.simulation.run`) leaves its results in flat arrays: the
run info (4,), the interface memory (ni, I_N) and the history rows (rows, n_channels). Their
layouts are :mod:`crash_env.core.layout`'s (``I_*``, ``CH_*``, ``E_*``, ``ST_*``) and the device
laws' own (``CS_*``, ``AS_*``, ``ES_*``, ``EP_*`` in :mod:`crash_env.core.devices`). This module is
the one place outside ``core`` that knows them: the simulation layer reads every result through
the views below, by name, never by offset.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np

from ..core import devices as _dev
from ..core import layout as _L

__all__ = ["RunInfo", "run_info", "InterfaceMemory", "interface_memory", "history_columns", "EnergyTable",
           "energy_table", "car_velocity", "car_end_eta"]


@dataclass(frozen=True)
class RunInfo:
    """How the compiled loop ended (its ``info`` array)."""

    status: str  #: one of core.layout.STATUS_NAMES
    steps: int  #: integration steps done
    rows: int  #: history rows written
    out_of_table: int  #: wheel contact evaluations clamped to the contact table's edge


def run_info(inf: np.ndarray) -> RunInfo:
    return RunInfo(_L.STATUS_NAMES[int(inf[_L.RI_STATUS])], int(inf[_L.RI_STEPS]), int(inf[_L.RI_ROWS]),
                   int(inf[_L.RI_OFF_TABLE]))


@dataclass(frozen=True)
class InterfaceMemory:
    """One interface's device memory at the end of a run (``ist[k]``), by name."""

    sheared: bool  #: a coupler of the interface sheared off (the heading pair: either one)
    buckled: bool  #: its (first) coupler went unstable
    crush_max: float  #: the car ends' largest crush (Eq. 10's x, the pair's) [m]
    car_end_started: bool  #: the car ends have met
    car_end_impact_speed: float  #: approach speed of the ends at first contact [m/s]
    anti_climber_max: float  #: the anti-climber pair's largest compression [m]
    loaded: bool  #: the ends pressed on each other at some time (I_LOADED)
    offset_at_load: float  #: vertical offset of end b relative to end a at the first load [m]
    override_motion: float  #: largest change of that offset while loaded [m]
    anti_climber_face_offset: float  #: largest |vertical offset| of the anti-climber faces at contact distance [m]


def interface_memory(ist_k: np.ndarray, heading: bool) -> InterfaceMemory:
    """The named view of ``ist[k]`` of an interface (``heading``: the heading pair of couplers)."""
    ca = ist_k[_L.I_CA:_L.I_CA + _dev.COUPLER_NSTATE]
    cb = ist_k[_L.I_CB:_L.I_CB + _dev.COUPLER_NSTATE]
    ce = ist_k[_L.I_CE:_L.I_CE + _dev.CAR_END_NSTATE]
    ac = ist_k[_L.I_AC:_L.I_AC + _dev.ANTI_CLIMBER_NSTATE]
    flags = [ca[_dev.CS_SHEARED], cb[_dev.CS_SHEARED]] if heading else [ca[_dev.CS_SHEARED]]
    return InterfaceMemory(
        sheared=max(flags) > 0.5, buckled=bool(ca[_dev.CS_BUCKLED] > 0.5), crush_max=float(ce[_dev.ES_XMAX]),
        car_end_started=bool(ce[_dev.ES_STARTED] > 0.5), car_end_impact_speed=float(ce[_dev.ES_VIMPACT]),
        anti_climber_max=float(ac[_dev.AS_DMAX]), loaded=bool(ist_k[_L.I_LOADED] > 0.5),
        offset_at_load=float(ist_k[_L.I_DZ0]), override_motion=float(ist_k[_L.I_OVM]),
        anti_climber_face_offset=float(ist_k[_L.I_ACDZ]))


@functools.lru_cache(maxsize=64)
def history_columns(names: tuple, if_names: tuple) -> tuple[dict[str, int], dict[str, str]]:
    """The history table's columns by series name, and their units (the CH_* layout): shared by
    the results of one train layout (read only)."""
    columns: dict[str, int] = {}
    units: dict[str, str] = {}
    nc, ni = len(names), len(if_names)
    for c in range(nc):
        for j, (ch, unit) in enumerate(_L.CAR_CHANNELS):
            columns[f"{names[c]}/{ch}"] = 1 + c * _L.CH_CAR + j
            units[f"{names[c]}/{ch}"] = unit
    for k in range(ni):
        for j, (ch, unit) in enumerate(_L.IF_CHANNELS):
            columns[f"{if_names[k]}/{ch}"] = 1 + nc * _L.CH_CAR + k * _L.CH_IF + j
            units[f"{if_names[k]}/{ch}"] = unit
    e0 = _energy_start(nc, ni)
    for j, ch in enumerate(_L.ENERGY_CHANNELS):
        columns[f"energy/{ch}"] = e0 + j
        units[f"energy/{ch}"] = "J"
    columns["momentum/x"] = e0 + _L.CH_E
    units["momentum/x"] = "kg m/s"
    return columns, units


def _energy_start(nc: int, ni: int) -> int:
    return 1 + nc * _L.CH_CAR + ni * _L.CH_IF


@dataclass(frozen=True)
class EnergyTable:
    """The energy columns of a history (rows, CH_E) [J], by name."""

    table: np.ndarray  #: (rows, CH_E) in ENERGY_CHANNELS order

    def first(self, name: str) -> float:
        return float(self.table[0, _L.ENERGY_CHANNELS.index(name)]) if len(self.table) else float("nan")

    def last(self, name: str) -> float:
        return float(self.table[-1, _L.ENERGY_CHANNELS.index(name)]) if len(self.table) else float("nan")

    #: the elastic terms (state functions) whose change over the run is booked as "elastic change"
    ELASTIC = ("vehicle_potential", "track_potential", "hertz", "stops", "stored")


def energy_table(hist: np.ndarray, nc: int, ni: int) -> EnergyTable:
    e0 = _energy_start(nc, ni)
    return EnergyTable(hist[:, e0:e0 + _L.CH_E])


def car_velocity(hist: np.ndarray, car: int) -> np.ndarray:
    """Car ``car``'s carbody velocity series (global x) [m/s] of a history table."""
    return hist[:, 1 + car * _L.CH_CAR + _L.CH_VX]


def car_end_eta(ce_params: np.ndarray, impact_speed: float) -> tuple[float, float]:
    """(eta of the fits at that approach speed, the cap EP_ETA_MAX) of a packed car-end contact."""
    raw = ce_params[_dev.EP_ETA_STATIC] * _dev.xi_eta_velocity(_dev.velocity_ratio(impact_speed))
    return float(raw), float(ce_params[_dev.EP_ETA_MAX])
