"""The agent scripts end to end on tiny budgets (configs/tiny.yaml: one cab car per trainset,
0.1 s), plus their refusal of bad flags before anything simulates. The scripts run in this
process (``main(argv)``, with the exit status and the output a ``python -m`` run gives); one call
of each script runs as a user runs it, ``python -m agents.<module>`` in another interpreter
(``script``), so the entry points are checked too without paying an interpreter and its imports
for every call."""

from __future__ import annotations

import contextlib
import csv
import importlib
import io
import json
import os
import subprocess
import sys
import traceback
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
SETS = ["--config", "tiny"]


def script(module: str, *args: str, ok: bool = True, timeout: int = 300) -> subprocess.CompletedProcess:
    """``python -m agents.<module> args`` from the repository root, in another interpreter."""
    out = subprocess.run([sys.executable, "-m", f"agents.{module}", *args], capture_output=True, text=True,
                         cwd=ROOT, timeout=timeout)
    if ok:
        assert out.returncode == 0, out.stderr[-3000:]
    return out


def run(module: str, *args: str, ok: bool = True) -> subprocess.CompletedProcess:
    """``agents.<module>.main(args)`` in this process from the repository root, its output captured:
    the exit status as the interpreter makes it of what main returns or raises (SystemExit's code,
    its message on stderr with status 1; an uncaught exception's traceback on stderr, status 1)."""
    out, err = io.StringIO(), io.StringIO()
    cwd = os.getcwd()
    os.chdir(ROOT)
    try:
        with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
            try:
                code = importlib.import_module(f"agents.{module}").main(list(args))
            except SystemExit as exc:
                code = exc.code
                if code is not None and not isinstance(code, int):
                    print(code, file=sys.stderr)
                    code = 1
            except Exception:
                traceback.print_exc()
                code = 1
    finally:
        os.chdir(cwd)
    res = subprocess.CompletedProcess(["python", "-m", f"agents.{module}", *args], code or 0, out.getvalue(),
                                      err.getvalue())
    if ok:
        assert res.returncode == 0, res.stderr[-3000:]
    return res


def complete_rows(path: Path) -> list[dict]:
    with open(path, newline="", encoding="utf-8") as fh:
        return [r for r in csv.DictReader(fh) if r["state"] == "COMPLETE"]


@pytest.mark.slow
def test_optuna_search_two_workers_then_resume(tmp_path):
    out = tmp_path / "tpe"
    run("optuna_search", "--sampler", "tpe", "--n-trials", "2", "--n-startup", "1", "--n-workers", "2",
        "--out", str(out), *SETS)
    first = complete_rows(out / "trials.csv")
    assert len(first) >= 2
    # resume: the same study, one more trial to reach 3 (or none, if two workers overshot)
    res = run("optuna_search", "--sampler", "tpe", "--n-trials", str(len(first) + 1), "--n-startup", "1",
              "--out", str(out), *SETS)
    rows = complete_rows(out / "trials.csv")
    assert len(rows) == len(first) + 1
    assert {r["number"] for r in first} <= {r["number"] for r in rows}  # nothing lost
    summary = json.loads(res.stdout[res.stdout.index("{"):])
    best = min(float(r["tcss"]) for r in rows)
    assert summary["best_values"] == [best]
    assert summary["resimulated_tcss"] == best  # the best design, simulated again, gives the same number
    for f in ("best.json", "history.png", "params.png"):
        assert (out / f).stat().st_size > 0


@pytest.mark.slow
def test_optuna_nsga2_two_objectives(tmp_path):
    out = tmp_path / "mo"
    run("optuna_search", "--sampler", "nsga2", "--n-trials", "3", "--population", "2", "--out", str(out), *SETS)
    rows = complete_rows(out / "trials.csv")
    assert len(rows) == 3
    assert all(float(r["leading_car_acceleration"]) > 0 for r in rows)
    assert (out / "pareto.png").stat().st_size > 0
    best = json.loads((out / "best.json").read_text())
    assert len(best["best_values"]) == 2 and best["pareto"]


@pytest.mark.slow
@pytest.mark.parametrize("algo, extra", [
    ("ppo", ["--set", "hyperparameters.n_steps=2", "--set", "hyperparameters.batch_size=4"]),
    ("sac", ["--set", "hyperparameters.learning_starts=2", "--set", "hyperparameters.batch_size=2"]),
])
def test_train_sb3_end_to_end(tmp_path, algo, extra):
    out = tmp_path / algo
    res = run("train_sb3", str(ROOT / "configs" / "agents" / f"{algo}.yaml"), "--timesteps", "4", "--n-envs", "2",
              "--set", "training.eval_freq=4", "--set", "training.checkpoint_freq=4", "--set", "env.config=tiny",
              *extra, "--out", str(out))
    summary = json.loads((out / "summary.json").read_text())
    assert summary["simulations"] >= 4 and summary["policy_tcss"] is not None
    assert (out / "model.zip").is_file() and any((out / "checkpoints").iterdir())
    assert (out / "eval" / "evaluations.npz").is_file() and (out / "progress.csv").is_file()
    if not summary["tensorboard"]:
        assert "'tensorboard' package is not installed" in res.stderr
    else:  # in the folder the docs name, not the output root
        assert list((out / "tb").glob("events.out.tfevents.*")) and not list(out.glob("events.out.tfevents.*"))
    assert summary["normalize"]["norm_reward"] is True and (out / "vecnormalize.pkl").is_file()  # default
    with open(out / "designs.csv", newline="") as fh:
        designs = list(csv.DictReader(fh))
    assert len(designs) == summary["simulations"]
    assert min(float(d["tcss"]) for d in designs) == summary["best_seen_tcss"]


@pytest.mark.slow
def test_evaluate_equal_budgets(tmp_path):
    out = tmp_path / "eval"
    res = run("evaluate", "--methods", "random", "cmaes", "ppo", "--budget", "2", "--seeds", "0",
              "--n-envs", "2", "--out", str(out), *SETS)
    assert "| random |" in res.stdout and "| ppo |" in res.stdout
    with open(out / "curves.csv", newline="") as fh:
        curves = list(csv.DictReader(fh))
    for m in ("random", "cmaes", "ppo"):
        c = [float(r["best_tcss"]) for r in curves if r["method"] == m]
        assert len(c) == 2 and c[1] <= c[0]  # best so far never gets worse
    assert (out / "best_vs_simulations.png").stat().st_size > 0


@pytest.mark.slow
def test_bad_flags_are_refused_before_any_simulation(tmp_path):
    r = script("optuna_search", "--sampler", "tpee", "--n-trials", "0", "--out", str(tmp_path), ok=False)
    assert r.returncode == 2
    assert "--sampler 'tpee': must be one of" in r.stderr and "--n-trials 0: must be >= 1" in r.stderr
    r = run("optuna_search", "--space", "tabel4", "--out", str(tmp_path / "x"), ok=False)
    assert r.returncode != 0 and "did you mean 'table4'" in r.stderr
    # the entry point on a refusal that comes before Stable-Baselines3 and torch are imported
    r = script("train_sb3", str(tmp_path / "nope.yaml"), ok=False)
    assert r.returncode == 1 and f"agent settings {str(tmp_path / 'nope.yaml')!r}: no such file" in r.stderr
    r = run("train_sb3", str(ROOT / "configs" / "agents" / "ppo.yaml"), "--set", "hyperparameters.learnin_rate=1e-3",
            "--set", "training.n_env=2", ok=False)
    assert r.returncode != 0
    assert "hyperparameters.learnin_rate: not a PPO argument; did you mean 'learning_rate'?" in r.stderr
    assert "training.n_env: unknown key; did you mean 'n_envs'?" in r.stderr
    r = script("evaluate", "--methods", "random", "dqn", "--budget", "1", ok=False)
    assert r.returncode == 2 and "['dqn']: must be among" in r.stderr and "--budget 1: must be >= 2" in r.stderr


@pytest.mark.slow
@pytest.mark.no_kernels  # Optuna alone
def test_analysis_extras_read_a_study(tmp_path):
    """The [analysis] pieces docs/design-search.md names work on a study's storage (no simulation needed)."""
    pytest.importorskip("pandas")
    pytest.importorskip("plotly")
    import optuna

    study = optuna.create_study(storage=f"sqlite:///{tmp_path / 'study.db'}", study_name="s")
    study.optimize(lambda t: (t.suggest_float("tube_force", 1.05e6, 2e6) - 1.4e6) ** 2, n_trials=5)
    df = study.trials_dataframe()
    assert len(df) == 5 and "params_tube_force" in df.columns
    fig = optuna.visualization.plot_optimization_history(study)
    assert fig.data
