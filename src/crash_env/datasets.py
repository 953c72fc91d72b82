"""The benchmark's dataset: every design the best-known runs of the tasks evaluated
(``python -m agents.best_known``), one row per simulation, shipped as
``crash_env/designs-v1.csv.gz``: a surrogate-modelling benchmark (design and context in, the
indicators, status and TCSS out).

``crash_env.dataset()`` loads it: a pandas DataFrame when pandas is installed (the ``analysis``
extra), else a list of dicts (one per row; numbers as int / float, an empty cell as None).
``to_parquet(path)`` writes it as Parquet (pandas and pyarrow, the ``analysis`` extra) and
``dataset("x.parquet")`` reads that copy. The shipped file stays CSV: the core install has neither
pandas nor pyarrow (pyarrow alone is a 55 MB wheel), and a gzipped CSV of exact ``repr`` floats is
read by the standard library.

Columns (:data:`COLUMNS`): ``dataset_version``; ``task`` (the task id), ``method``, ``seed``,
``trial`` (the search that chose the design and its trial number), ``context`` (the index of the
task's evaluation context; 0 for a fixed-scenario task); the design as the 8 variables of the
``extended`` space read from the run's config (a ``table4`` design's others at the config's
values; ``tube_stroke`` tied to ``tube_force`` there); the context (``impact_speed`` [m/s],
``carbody_raise`` [m], ``carbody_pitch``, ``carbody_yaw`` [rad]); ``fidelity``; the outcome:
``status``, ``ok``, ``tcss`` and ``lead_car_acceleration`` [m/s^2] (empty for a failed run), the
largest over the vehicles of each EN 15227 indicator (``wheel_lift_max`` [m], ``car_end_crush_max``
[m], ``acceleration_max`` [m/s^2], ``mean_deceleration_max`` [m/s^2], ``survival_space_max``
[m]) and of each TCSS index (``index_*_max``: (value - limit) / limit), the failure-limit ratios
of :func:`crash_env.benchmark.constraint_values` (``limit_*``: 1 = at the limit), the energy
balance error; provenance: ``config_hash`` (the task's base config), ``model_fingerprint``,
``crash_env_version``, ``command``. Floats are written as Python's ``repr`` (exact).

Version: the file name's ``v1``; a model change (a new task version) writes a new file.
"""

from __future__ import annotations

import csv
import gzip
import io
import os
from pathlib import Path
from typing import Any

__all__ = ["DATASET_PATH", "COLUMNS", "dataset", "to_parquet"]

DATASET_PATH = Path(__file__).with_name("designs-v1.csv.gz")

DESIGN_COLUMNS = ("tube_force", "tube_stroke", "anti_climber_force", "anti_climber_stroke", "intermediate_tube_force",
                  "intermediate_tube_stroke", "car_end_peak_force", "intermediate_overload")
CONTEXT_COLUMNS = ("impact_speed", "carbody_raise", "carbody_pitch", "carbody_yaw")
COLUMNS: tuple[str, ...] = (
    "dataset_version", "task", "method", "seed", "trial", "context", *DESIGN_COLUMNS, *CONTEXT_COLUMNS,
    "fidelity", "status", "ok", "tcss", "lead_car_acceleration",
    "wheel_lift_max", "car_end_crush_max", "acceleration_max", "mean_deceleration_max", "survival_space_max",
    "index_wheel_lift_max", "index_crush_max", "index_acceleration_max",
    "limit_wheel_lift", "limit_override", "limit_anti_climber_overlap", "limit_survival_space", "limit_offset",
    "limit_rotation", "energy_balance_error", "config_hash", "model_fingerprint", "crash_env_version", "command",
)
_TEXT = {"task", "method", "intermediate_overload", "fidelity", "status", "config_hash", "model_fingerprint",
         "crash_env_version", "command"}
_INT = {"dataset_version", "seed", "trial", "context"}


def _value(name: str, cell: str) -> Any:
    if name in _TEXT:
        return cell
    if cell == "":
        return None
    if name == "ok":
        return cell == "True"
    return int(cell) if name in _INT else float(cell)


def dataset(path: "str | os.PathLike | None" = None):
    """The dataset (default: the shipped ``designs-v1.csv.gz``; a ``.parquet`` path: a copy written
    by :func:`to_parquet`): a pandas DataFrame if pandas is installed, else a list of dicts; the
    columns of :data:`COLUMNS` in that order."""
    path = Path(path) if path is not None else DATASET_PATH
    if path.suffix == ".parquet":  # a copy written by to_parquet
        from .extras import require

        require("pyarrow", "reading the dataset as Parquet")
        return require("pandas", "reading the dataset as Parquet").read_parquet(path)[list(COLUMNS)]
    try:
        import pandas as pd
    except ImportError:
        pd = None
    if pd is not None:
        df = pd.read_csv(path, dtype={c: str for c in _TEXT}, keep_default_na=False,
                         na_values={c: [""] for c in COLUMNS if c not in _TEXT})
        df["ok"] = df["ok"].astype(str) == "True"
        return df[list(COLUMNS)]
    with gzip.open(path, "rt", encoding="utf-8", newline="") as fh:
        reader = csv.reader(io.StringIO(fh.read()))
        header = next(reader)
        return [{n: _value(n, c) for n, c in zip(header, row)} for row in reader]


def to_parquet(path: "str | os.PathLike", source: "str | os.PathLike | None" = None) -> Path:
    """Write the dataset as Parquet (pandas and pyarrow: the ``analysis`` extra)."""
    from .extras import require

    require("pandas", "crash_env.datasets.to_parquet")
    require("pyarrow", "crash_env.datasets.to_parquet")
    out = Path(path)
    df = dataset(source)
    from .files import atomic_write

    atomic_write(out, lambda fh: df.to_parquet(fh, index=False), "wb")
    return out
