"""One row per case: the CSV schema (:data:`CSV_COLUMNS`), the row of a simulated case
(:func:`case_row`), atomic CSV writing and typed reading, and the keys that decide whether a
stored row is reused.

A row is reused (from ``<out>/<study>.csv`` or from the storage) only when it was computed from
the same config values (:func:`config_hash`) by the same model code (:func:`model_fingerprint`):
a model change moves results without changing any config value.
"""

from __future__ import annotations

import csv
import functools
import hashlib
import io
import json
import math
import os
from pathlib import Path
from typing import Any, Iterable, Mapping, Sequence

from ..files import atomic_write_bytes
from ..metrics import train_collision_state_score, vehicle_safety_score
from .cases import Case

__all__ = ["TCSS_TERMS", "CSV_COLUMNS", "case_row", "write_csv", "read_csv", "config_hash", "FINGERPRINTED",
           "model_fingerprint", "study_key", "rows_done"]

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


def _tcss_term(vehicles, j: int) -> float:
    """Term ``j`` of the TCSS over ``vehicles`` (Eq. 24-25, :data:`TCSS_TERMS`): the sum of their
    VSS with index ``j`` alone (the VSS is linear in the indices; the other two are set to 0)."""
    return sum(vehicle_safety_score(tuple(x if i == j else 0.0 for i, x in enumerate(v.indices)))
               for v in vehicles)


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
        # (an obstacle is no vehicle: partner 'obstacle' leaves its standing body out of both)
        vehicles = [v for v in result.vehicles if v.side == "moving" or result.settings.get("partner") != "obstacle"]
        row["tcss_both"] = _f(train_collision_state_score([v.vss for v in vehicles]))
        row["tcss_moving"] = _f(train_collision_state_score([v.vss for v in result.vehicles if v.side == "moving"]))
        for j, (k, _) in enumerate(TCSS_TERMS):
            row[k] = _f(_tcss_term(summed, j))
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
    """A CSV cell: a float as its repr (exact), a missing value (None or NaN) empty."""
    if v is None:
        return ""
    if isinstance(v, float):
        return "" if math.isnan(v) else repr(v)
    return str(v)


def write_csv(path: str | os.PathLike, rows: Iterable[Mapping], columns: Sequence[str] = CSV_COLUMNS) -> Path:
    """Write rows (dicts over ``columns``, by default :data:`CSV_COLUMNS`) atomically: temporary
    file, then rename."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(columns)
    for r in rows:
        w.writerow([_cell(r.get(c)) for c in columns])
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



def config_hash(config) -> str:
    """Short hash of a validated config's values (resume and storage keys)."""
    text = json.dumps(config.model_dump(mode="json", exclude={"uncertainty"}), sort_keys=True)  # sets no run value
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

    from ..config.loader import named_config_path, named_configs

    root = Path(__file__).resolve().parent.parent  # the package crash_env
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
    """The name of a study's record in the storage: the study, the config hash and a hash of the
    model fingerprint and the case list (other code or other cases open another record)."""
    h = hashlib.sha1(json.dumps([model_fingerprint(), [(c.key, c.overrides) for c in cases]],
                                sort_keys=True).encode()).hexdigest()[:8]
    return f"crash-env-{name}-{cfg_hash}-{h}"


def rows_done(path: Path, cases: Sequence[Case], cfg_hash: str) -> dict[str, dict]:
    """The rows of the CSV at ``path`` (none if it is missing or unreadable) that count as done
    cases: a case of ``cases`` with a status, this config hash and this model fingerprint."""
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

