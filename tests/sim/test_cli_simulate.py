"""``crash-env simulate``, run in-process on a config file (configs/tiny.yaml at 0.15 s):
the table with its TCSS, the files it writes, JSON output, exit codes 1 and 2, nothing written
on bad input."""

from __future__ import annotations

import contextlib
import dataclasses
import io
import json
import re
import sys

import numpy as np
import pytest
import yaml

from crash_env.cli import main

PNGS = ["accelerations.png", "couplers.png", "crush.png", "wheel_lift.png", "energy.png"]


@pytest.fixture(scope="module")
def small_yaml(paper_path, tmp_path_factory):
    raw = {"extends": str(paper_path.parent / "tiny.yaml"), "name": "cli-small", "scenario": {"end_time": 0.15}}
    path = tmp_path_factory.mktemp("cfg") / "small.yaml"
    path.write_text(yaml.safe_dump(raw, sort_keys=False), encoding="utf-8")
    return path


def _run(argv):
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        rc = main([str(a) for a in argv])
    return rc, out.getvalue(), err.getvalue()


@pytest.fixture(scope="module")
def run_out(small_yaml, tmp_path_factory):
    out_dir = tmp_path_factory.mktemp("run") / "out"
    rc, stdout, stderr = _run(["simulate", small_yaml, "--out", out_dir, "--no-progress"])
    return rc, stdout, stderr, out_dir


def test_simulate_prints_the_table_and_writes_results_and_plots(run_out):
    rc, stdout, stderr, out_dir = run_out
    assert rc == 0, stderr
    m = re.search(r"TCSS = (-?\d+\.\d+)", stdout)
    assert m, stdout
    assert "moving A1" in stdout and "standing A1" in stdout and "balance error" in stdout
    names = sorted(p.name for p in out_dir.iterdir())
    assert names == sorted(["result.json", "history.npz", *PNGS])  # no temporary files left
    for name in names:
        assert (out_dir / name).stat().st_size > 0
    data = json.loads((out_dir / "result.json").read_text())
    assert data["ok"] is True and data["config"] == "cli-small"
    assert abs(data["tcss"] - float(m.group(1))) <= 5e-4  # the table prints 3 decimals
    with np.load(out_dir / "history.npz") as npz:
        assert npz["t"].size > 10 and "moving A1__ax" in npz.files
    assert f"wrote {out_dir}" in stdout and all(p in stdout for p in PNGS)


def test_json_mode_prints_strict_json_only(small_yaml, run_out, tmp_path):
    rc, stdout, stderr = _run(["simulate", small_yaml, "--json", "--no-progress", "--no-plots",
                               "--out", tmp_path / "j"])
    assert rc == 0, stderr
    data = json.loads(stdout, parse_constant=lambda c: pytest.fail(f"{c} is not JSON"))
    first = json.loads((run_out[3] / "result.json").read_text())
    assert data["tcss"] == pytest.approx(first["tcss"], rel=1e-12)  # the same input twice, the same result
    assert sorted(p.name for p in (tmp_path / "j").iterdir()) == ["history.npz", "result.json"]
    assert "wrote" in stderr  # stdout holds the JSON only


def test_overrides_reach_the_run(small_yaml):
    rc, stdout, _ = _run(["simulate", small_yaml, "--no-progress", "--json",
                          "--set", "scenario.end_time=0.05"])
    assert rc == 0
    assert json.loads(stdout)["end_time_s"] == pytest.approx(0.05, abs=2e-4)


def test_bad_key_exits_2_with_a_suggestion_and_writes_nothing(small_yaml, tmp_path):
    out = tmp_path / "out"
    rc, stdout, stderr = _run(["simulate", small_yaml, "--out", out, "--set", "scenario.impact_sped=10"])
    assert rc == 2
    assert "scenario.impact_sped" in stderr and "did you mean 'scenario.impact_speed'" in stderr
    assert stdout == "" and not out.exists()


def test_bad_value_exits_2_naming_field_value_and_rule(small_yaml, tmp_path):
    rc, _, stderr = _run(["simulate", small_yaml, "--out", tmp_path / "o", "--set", "scenario.impact_speed=-3"])
    assert rc == 2
    assert "scenario.impact_speed = -3" in stderr and "must be" in stderr
    assert list(tmp_path.iterdir()) == []


def test_bad_flag_exits_2(small_yaml, capsys):
    with pytest.raises(SystemExit) as exc:
        main(["simulate", str(small_yaml), "--plots-off"])
    assert exc.value.code == 2
    assert "--plots-off" in capsys.readouterr().err


def test_out_must_be_a_folder(small_yaml, tmp_path):
    f = tmp_path / "a_file"
    f.write_text("x")
    rc, _, stderr = _run(["simulate", small_yaml, "--out", f])
    assert rc == 2 and "--out" in stderr and "not a folder" in stderr
    rc, _, stderr = _run(["simulate", small_yaml, "--no-plots"])
    assert rc == 2 and "--no-plots" in stderr


def test_a_failed_run_exits_1_without_a_tcss(small_yaml, monkeypatch):
    import crash_env.simulation as sim_module

    real = sim_module.simulate

    def failing(*args, **kwargs):
        r = real(*args, **kwargs)
        return dataclasses.replace(r, status="diverged", message="the state became non-finite", tcss=None)

    monkeypatch.setattr(sim_module, "simulate", failing)
    rc, stdout, stderr = _run(["simulate", small_yaml, "--no-progress"])
    assert rc == 1
    assert "TCSS =" not in stdout and "status: diverged" in stdout
    assert "diverged" in stderr and "non-finite" in stderr and "no TCSS" in stderr
    rc, stdout, _ = _run(["simulate", small_yaml, "--no-progress", "--json"])
    assert rc == 1 and json.loads(stdout)["tcss"] is None


def test_help_lists_simulate(capsys):
    with pytest.raises(SystemExit) as exc:
        main(["--help"])
    assert exc.value.code == 0
    out = capsys.readouterr().out
    assert "simulate" in out and "modes" in out and "plot" in out
    assert sys.modules["crash_env.cli"].build_parser().parse_args(["simulate", "x.yaml"]).command == "simulate"


def test_a_cold_kernel_cache_is_announced(tmp_path, monkeypatch, capsys):
    """A fresh install compiles the time loop on its first run (about a minute): the CLI says so
    before it starts, and only then."""
    import os
    import subprocess
    import sys

    from crash_env import cli
    from crash_env import simulation as sim

    env = {**os.environ, "NUMBA_CACHE_DIR": str(tmp_path / "empty-cache")}
    out = subprocess.run([sys.executable, "-c", "from crash_env.simulation import kernels_cached; print(kernels_cached())"],
                         env=env, capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"
    monkeypatch.setattr(sim, "kernels_cached", lambda: False)
    cli._compile_notice()
    assert "compiling the simulation kernels" in capsys.readouterr().err
    monkeypatch.setattr(sim, "kernels_cached", lambda: True)
    cli._compile_notice()
    assert capsys.readouterr().err == ""
