"""Files (issue 9, part 5): results, plots and search outputs are written atomically (a
temporary file in the same folder, then a rename). An interruption in the middle of a write
(simulated by a writer that writes part of its bytes, then raises) leaves the previous file or
none, never half of one and no temporary file; the rerun writes everything whole."""

from __future__ import annotations

import argparse
import json

import numpy as np
import pytest

import crash_env
from crash_env.simulation import simulate

from agents import optuna_search


class Interrupted(Exception):
    pass


@pytest.fixture(scope="module")
def result(tiny_config):
    return simulate(tiny_config)


def _leftovers(folder):
    return sorted(p.name for p in folder.iterdir() if p.name.startswith(".") or p.suffix == ".tmp"
                  or ".tmp" in p.name)


def test_result_save_interrupted_leaves_old_files_whole_and_rerun_completes(result, tmp_path, monkeypatch):
    out = tmp_path / "run"
    result.save(out)
    old = {p.name: p.read_bytes() for p in out.iterdir()}
    assert set(old) == {"result.json", "history.npz"}

    real = np.savez_compressed

    def half_then_fail(fh, **arrays):
        fh.write(b"PK\x03\x04 half of a zip")
        raise Interrupted("killed while writing history.npz")

    monkeypatch.setattr(np, "savez_compressed", half_then_fail)
    with pytest.raises(Interrupted):
        result.save(out)
    assert {p.name: p.read_bytes() for p in out.iterdir()} == old and not _leftovers(out)

    import crash_env.simulation as sim_mod

    def json_fails(path, data):
        raise Interrupted("killed while writing result.json")

    monkeypatch.setattr(np, "savez_compressed", real)
    fresh = tmp_path / "fresh"
    monkeypatch.setattr(sim_mod, "_atomic_write", json_fails)
    with pytest.raises(Interrupted):
        result.save(fresh)
    assert list(fresh.iterdir()) == []  # nothing half-written in a new folder either
    monkeypatch.undo()

    result.save(fresh)  # the rerun
    assert json.loads((fresh / "result.json").read_text())["tcss"] == result.tcss
    with np.load(fresh / "history.npz") as z:
        assert np.array_equal(z["t"], result.history.t)
    assert not _leftovers(fresh)


@pytest.mark.slow
def test_plots_interrupted_leave_no_partial_png_and_rerun_writes_all(result, tmp_path, monkeypatch):
    from matplotlib.figure import Figure

    from crash_env.plots.simulation import save_simulation_plots

    out = tmp_path / "plots"
    real = Figure.savefig
    calls = []

    def third_fails(self, fname, *args, **kwargs):
        calls.append(fname)
        if len(calls) == 3:  # half a PNG written (to a path or an open file), then killed
            if hasattr(fname, "write"):
                fname.write(b"\x89PNG\r\n\x1a\n partial")
            else:
                with open(fname, "wb") as fh:
                    fh.write(b"\x89PNG\r\n\x1a\n partial")
            raise Interrupted("killed while drawing the third figure")
        return real(self, fname, *args, **kwargs)

    monkeypatch.setattr(Figure, "savefig", third_fails)
    with pytest.raises(Interrupted):
        save_simulation_plots(result, out)
    written = sorted(p.name for p in out.iterdir())
    assert written == ["accelerations.png", "couplers.png"] and not _leftovers(out)
    for p in out.iterdir():
        assert p.read_bytes().startswith(b"\x89PNG") and p.stat().st_size > 1000
    monkeypatch.undo()
    paths = save_simulation_plots(result, out)  # the rerun
    assert sorted(p.name for p in out.iterdir()) == sorted(p.name for p in paths) and len(paths) == 5


@pytest.mark.slow
def test_search_outputs_interrupted_keep_the_previous_files(tmp_path, tiny_config, monkeypatch):
    import optuna

    out = tmp_path / "search"
    out.mkdir()
    space = crash_env.design_space("table4")
    study = optuna.create_study(storage=f"sqlite:///{out / 'study.db'}", study_name="files")
    objective = optuna_search.make_objective(space, tiny_config, failure_tcss=1000.0, two_objective=False, n_trials=3)
    study.optimize(objective, n_trials=2)
    args = argparse.Namespace(out=out, sampler="random", storage="sqlite", no_plots=False, seed=0, command=None,
                              confirm_top=0)
    optuna_search.write_outputs(study, space, tiny_config, args)
    names = ["best.json", "history.png", "params.png", "trials.csv"]
    assert sorted(p.name for p in out.iterdir() if p.name != "study.db") == names
    old = {n: (out / n).read_bytes() for n in names}

    study.optimize(objective, n_trials=1)  # a third trial, then the outputs are rewritten ...
    import csv as csv_mod

    class Writer:
        def __init__(self, fh):
            self.fh, self.rows = fh, 0

        def writerow(self, row):
            self.rows += 1
            if self.rows == 3:
                raise Interrupted("killed while writing trials.csv")
            self.fh.write(",".join(map(str, row)) + "\n")

    monkeypatch.setattr(csv_mod, "writer", Writer)
    with pytest.raises(Interrupted):  # ... and interrupted half-way through trials.csv
        optuna_search.write_outputs(study, space, tiny_config, args)
    assert {n: (out / n).read_bytes() for n in names} == old and not _leftovers(out)
    monkeypatch.undo()
    optuna_search.write_outputs(study, space, tiny_config, args)  # the rerun
    with open(out / "trials.csv", newline="", encoding="utf-8") as fh:
        assert len(list(csv_mod.DictReader(fh))) == 3
    assert json.loads((out / "best.json").read_text())["n_complete"] == 3
    assert not _leftovers(out)
