"""crash_env.dataset(): the designs of the tasks' best-known runs, one row per simulation."""

from __future__ import annotations

import builtins
import json
import math
import sys

import pytest

import crash_env
from crash_env.datasets import COLUMNS, DATASET_PATH
from crash_env.tasks import TASKS_PATH, task, task_ids


def test_the_shipped_dataset_is_small():
    assert DATASET_PATH.stat().st_size < 5e6


def test_dataset_loads_with_pandas_with_the_promised_columns():
    pd = pytest.importorskip("pandas")
    df = crash_env.dataset()
    assert isinstance(df, pd.DataFrame) and tuple(df.columns) == COLUMNS
    meta = json.loads(TASKS_PATH.read_text())["meta"]
    assert len(df) == meta["dataset_rows"]
    assert set(df["task"]) == set(task_ids()) and set(df["fidelity"]) == {"fast"}
    assert df["ok"].dtype == bool and (df["tcss"].notna() == df["ok"]).all()  # a failed run has no TCSS
    for tid in task_ids():
        rec = task(tid).record
        mine = df[df["task"] == tid]
        n_designs = len(mine.groupby(["method", "seed", "trial"]))
        assert n_designs == rec["long_run"]["evaluations"] and len(mine) == rec["long_run"]["simulations"]
        run = rec["long_run"]  # the run's provenance (a refingerprint moves the record's own on)
        assert set(mine["config_hash"]) == {run.get("config_hash", rec["config_hash"])}
        assert set(mine["model_fingerprint"]) == {run.get("model_fingerprint", rec["model_fingerprint"])}
    # the best-known design of a fixed-scenario task is a row with its TCSS, bitwise
    bk = task("TrainCrash-table4-v1").record["best_known"]
    row = df[(df["task"] == "TrainCrash-table4-v1") & (df["trial"] == bk["trial"]) & (df["method"] == bk["method"])
             & (df["seed"] == bk["seed"])]
    assert len(row) == 1 and row["tcss"].iloc[0] == bk["value"]
    assert row["tube_force"].iloc[0] == bk["design"]["tube_force"]


def test_dataset_without_pandas_is_a_list_of_dicts(monkeypatch):
    real_import = builtins.__import__

    def no_pandas(name, *a, **k):
        if name == "pandas" or name.startswith("pandas."):
            raise ImportError("no pandas", name="pandas")
        return real_import(name, *a, **k)

    monkeypatch.setattr(builtins, "__import__", no_pandas)
    rows = crash_env.dataset()
    assert isinstance(rows, list) and tuple(rows[0]) == COLUMNS
    meta = json.loads(TASKS_PATH.read_text())["meta"]
    assert len(rows) == meta["dataset_rows"]
    for r in rows[:200]:
        assert isinstance(r["ok"], bool) and isinstance(r["trial"], int)
        assert (r["tcss"] is None) == (not r["ok"])
        assert isinstance(r["tube_force"], float) and math.isfinite(r["tube_force"])


def test_to_parquet_without_pyarrow_names_its_extra(monkeypatch, tmp_path):
    """The core install has no pyarrow: writing Parquet says which extra brings it (the shipped
    file is CSV for that reason)."""
    from crash_env.datasets import to_parquet
    from crash_env.extras import MissingExtraError

    monkeypatch.setitem(sys.modules, "pyarrow", None)  # import pyarrow raises ImportError, installed or not
    with pytest.raises(MissingExtraError, match=r"crash-env\[analysis\]"):
        to_parquet(tmp_path / "d.parquet")
    assert not (tmp_path / "d.parquet").exists()


def test_the_parquet_copy_round_trips_every_row_and_dtype(tmp_path):
    """With the analysis extra (pyarrow): the Parquet copy loads to the CSV's frame, the robust
    task's rows included (skipped without pyarrow; CI installs it through the test extra)."""
    pytest.importorskip("pyarrow")
    pd = pytest.importorskip("pandas")
    from crash_env.datasets import to_parquet

    out = to_parquet(tmp_path / "d.parquet")
    back, csv_df = crash_env.dataset(out), crash_env.dataset()
    pd.testing.assert_frame_equal(back, csv_df, check_exact=True)
    assert (back["task"] == "TrainCrash-robust-v1").sum() == task("TrainCrash-robust-v1").record["long_run"]["simulations"]
