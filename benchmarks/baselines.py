"""Time of the baseline commands of docs/design-search.md at their default budgets.

    .venv/bin/python benchmarks/baselines.py [--json PATH] [--only NAME ...]

Each command of the docs' "Baselines (`agents/` ...)" block is run as a user runs it: a
subprocess ``sys.executable -m agents.<module>`` with its real arguments, from the repository
root, but at two small budgets, each into its own temporary ``--out`` folder (a fresh SQLite
study, so ``--n-trials`` counts from zero; removed afterwards), plots and progress off where the
script allows (``--no-plots``, ``--no-progress``; SB3's bar is off on a non-terminal anyway).
From the two wall times a line is fitted,

    wall = start-up + per-simulation x simulations,

and evaluated at the command's default budget: that figure is EXTRAPOLATED, not measured, and
the output says so. A command whose extrapolated time is under ``FULL_RUN_S`` (60 s) is run
once more at its full default budget and that wall time is reported as measured.

Simulations, not the budget flag, are the abscissa: PPO collects whole rollouts (n_steps x
n_envs simulations), SAC whole vector steps (n_envs), so a budget is rounded up to those; the
counts are computed by the same rules as SB3 (``ppo_simulations``, ``sac_simulations``) and
checked against what the run reports (trials.csv, summary.json). ``evaluate.py`` runs one seed
(every method) per budget; its default runs three, so its extrapolation is start-up (once) plus
three seeds' simulations at the fitted cost (per-method-and-seed set-up, well under a second
each, is counted once, in the start-up).

What a line does not capture: costs that grow with the study (Optuna's samplers and the SQLite
reads of every trial, GP's model fit: tens of milliseconds a trial at a few hundred trials),
SB3's evaluation and checkpoint callbacks (first due at 1024 simulations; a handful of single
simulations and saves), and other load on the machine (the load average is recorded before
and after). Before any timing a warm-up subprocess loads (or compiles) the Numba cache for the
single and the batched simulation; its time is reported apart, not fitted.

Never used as a test (tests/benchmarks/test_baselines.py checks only the fit helper).
"""

from __future__ import annotations

import argparse
import ast
import csv
import importlib.util
import json
import math
import os
import platform
import shlex
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs" / "design-search.md"
#: a command whose extrapolated default-budget time is under this is run in full and measured
FULL_RUN_S = 60.0
#: a subprocess running longer than this is stopped and the command reported as failed
RUN_TIMEOUT_S = 600.0

#: the baseline commands of docs/design-search.md, with the two small budgets each is timed at.
#: budget_flag: how a budget is given to the script; budgets: the two measured values (chosen so
#: the whole script stays near 4 minutes on 2 cores: PPO's smallest budgets are one and two
#: rollouts of 16 x 8 simulations, about two thirds of the total; SAC's gradient steps, from
#: learning_starts = 64 on, one per 4 simulations, cost milliseconds against 0.25 s a simulation).
COMMANDS: list[dict[str, Any]] = [
    {"name": "optuna_tpe", "doc": "python -m agents.optuna_search --sampler tpe --n-trials 200",
     "kind": "optuna", "budget_flag": "--n-trials", "budgets": (4, 12), "needs": ("optuna",),
     "extra": ["--no-plots", "--no-progress"]},
    {"name": "optuna_nsga2", "doc": "python -m agents.optuna_search --sampler nsga2 --n-trials 400",
     "kind": "optuna", "budget_flag": "--n-trials", "budgets": (4, 12), "needs": ("optuna",),
     "extra": ["--no-plots", "--no-progress"]},
    {"name": "optuna_resume_db", "doc": "python -m agents.optuna_search --storage postgresql://u@host/db --n-workers 4",
     "skip": "needs a PostgreSQL server (postgresql://u@host/db) and resumes a study; per trial it costs what "
             "optuna_tpe costs, spread over 4 worker processes"},
    {"name": "ppo_random", "doc": "python -m agents.train_sb3 configs/agents/ppo.yaml --scenario random",
     "kind": "sb3", "budget_flag": "--timesteps", "budgets": (128, 256), "needs": ("stable_baselines3", "torch")},
    {"name": "sac", "doc": "python -m agents.train_sb3 configs/agents/sac.yaml",
     "kind": "sb3", "budget_flag": "--timesteps", "budgets": (16, 64), "needs": ("stable_baselines3", "torch")},
    {"name": "evaluate", "doc": "python -m agents.evaluate --budget 200 --seeds 0 1 2",
     "kind": "evaluate", "budget_flag": "--budget", "budgets": (4, 12),
     "needs": ("optuna", "stable_baselines3", "torch", "matplotlib")},
]

_WARMUP = r"""
import time
t0 = time.perf_counter()
import numpy as np
import crash_env
from crash_env.vector import TrainCrashVectorEnv
r = crash_env.simulate(r'{paper}')
v = TrainCrashVectorEnv(num_envs=2, config="paper", space="table4", scenario="fixed")
v.reset(seed=0)
v.step(np.zeros(v.action_space.shape, dtype=np.float32))
print(time.perf_counter() - t0, r.status)
"""


# ---- fit and extrapolation (the only part tests check) ----------------------------------------


def fit_line(points) -> tuple[float, float]:
    """Least-squares ``wall = start-up + per_sim * sims`` through ``points`` ((sims, wall_s)
    pairs, at least two distinct sims); with two points, the line through both.
    Returns ``(startup_s, per_sim_s)``."""
    pts = [(float(n), float(t)) for n, t in points]
    if len({n for n, _ in pts}) < 2:
        raise ValueError(f"fit_line: need at least two distinct simulation counts, got {pts}")
    import numpy as np

    slope, startup = np.polyfit([n for n, _ in pts], [t for _, t in pts], 1)
    return float(startup), float(slope)


def extrapolate(startup_s: float, per_sim_s: float, sims: float) -> float:
    """Wall time the fitted line gives at ``sims`` simulations."""
    return startup_s + per_sim_s * sims


def ppo_simulations(total_timesteps: int, n_steps: int, n_envs: int) -> int:
    """Simulations PPO runs for ``total_timesteps``: whole rollouts of n_steps x n_envs."""
    r = n_steps * n_envs
    return -(-total_timesteps // r) * r


def sac_simulations(total_timesteps: int, n_envs: int) -> int:
    """Simulations SAC runs for ``total_timesteps``: whole vector steps of n_envs."""
    return -(-total_timesteps // n_envs) * n_envs


# ---- the commands' defaults, read from the scripts and YAML files -----------------------------


def _agent_yaml(path: Path) -> dict:
    from crash_env.config.loader import yaml_load

    return yaml_load(path.read_text(encoding="utf-8")) or {}


def _literal(script: Path, name: str):
    """A module-level constant of an agents/ script, read without importing it."""
    for node in ast.parse(script.read_text(encoding="utf-8")).body:
        if isinstance(node, ast.Assign) and any(isinstance(t, ast.Name) and t.id == name for t in node.targets):
            return ast.literal_eval(node.value)
    raise LookupError(f"{script}: no constant {name}")


def _literal_default(script: Path, flag: str):
    """The ``default=`` of ``add_argument(flag, ...)`` in an agents/ script, read without importing it."""
    for node in ast.walk(ast.parse(script.read_text(encoding="utf-8"))):
        if (isinstance(node, ast.Call) and getattr(node.func, "attr", None) == "add_argument" and node.args
                and isinstance(node.args[0], ast.Constant) and node.args[0].value == flag):
            for kw in node.keywords:
                if kw.arg == "default":
                    return ast.literal_eval(kw.value)
    raise LookupError(f"{script}: no default for {flag}")


def _flag(argv: list[str], flag: str, default=None):
    return argv[argv.index(flag) + 1] if flag in argv else default


def _seeds(argv: list[str]) -> list[str]:
    """The values after ``--seeds`` (up to the next flag)."""
    if "--seeds" not in argv:
        return []
    out = []
    for a in argv[argv.index("--seeds") + 1:]:
        if a.startswith("-"):
            break
        out.append(a)
    return out


def _sb3_settings(argv: list[str]) -> dict:
    """n_envs, n_steps and total_timesteps of an agents.train_sb3 command (YAML, then its flags)."""
    y = _agent_yaml(ROOT / next(a for a in argv if a.endswith(".yaml")))
    tr, hp = dict(y.get("training") or {}), dict(y.get("hyperparameters") or {})
    default = _literal(ROOT / "agents" / "train_sb3.py", "DEFAULT_TRAINING")
    return {"algo": y.get("algo", "ppo"), "n_envs": int(tr.get("n_envs", default["n_envs"])),
            "n_steps": int(hp.get("n_steps", 2048)),
            "total_timesteps": int(_flag(argv, "--timesteps", tr.get("n_timesteps", default["n_timesteps"])))}


def evaluate_simulations(budget: int, methods, ppo: dict, sac: dict) -> int:
    """Simulations of one seed of agents.evaluate at ``budget`` (its run_rl rules)."""
    n = 0
    for m in methods:
        if m == "ppo":
            n_steps = max(2, min(ppo["n_steps"], budget // ppo["n_envs"]))
            n += ppo_simulations(budget, n_steps, ppo["n_envs"])
        elif m == "sac":
            n += sac_simulations(budget, sac["n_envs"])
        else:
            n += budget
    return n


def plan(cmd: dict) -> dict:
    """The command's argv, default budget and simulations, and a ``sims(budget)`` rule."""
    argv = shlex.split(cmd["doc"])[1:]  # drop "python"
    p = {"argv": argv}
    if cmd["kind"] == "optuna":
        b = int(_flag(argv, "--n-trials"))
        p.update(default_budget=b, default_sims=b, unit="trials", sims=lambda budget: budget)
    elif cmd["kind"] == "sb3":
        s = _sb3_settings(argv)
        if s["algo"] == "ppo":
            rule = lambda budget: ppo_simulations(budget, s["n_steps"], s["n_envs"])  # noqa: E731
        else:
            rule = lambda budget: sac_simulations(budget, s["n_envs"])  # noqa: E731
        p.update(default_budget=s["total_timesteps"], default_sims=rule(s["total_timesteps"]), unit="timesteps",
                 sims=rule, n_envs=s["n_envs"])
    else:
        methods = list(_literal(ROOT / "agents" / "evaluate.py", "METHODS"))
        ppo = _sb3_settings(["-m", "agents.train_sb3", "configs/agents/ppo.yaml"])
        sac = _sb3_settings(["-m", "agents.train_sb3", "configs/agents/sac.yaml"])
        b = int(_flag(argv, "--budget"))
        seeds = _seeds(argv) or [str(x) for x in _literal_default(ROOT / "agents" / "evaluate.py", "--seeds")]
        rule = lambda budget: evaluate_simulations(budget, methods, ppo, sac)  # noqa: E731
        p.update(default_budget=b, default_sims=len(seeds) * rule(b), unit="budget per method and seed",
                 sims=rule, seeds=len(seeds), seed_list=seeds, methods=methods)
    return p


def small_argv(cmd: dict, p: dict, budget: int, out: Path) -> list[str]:
    """The command's own argv at ``budget`` into ``out`` (and one seed for evaluate.py)."""
    argv = list(p["argv"])
    if cmd["budget_flag"] in argv:
        i = argv.index(cmd["budget_flag"])
        del argv[i:i + 2]
    if cmd["kind"] == "evaluate":  # one seed; the default's seeds are extrapolated
        if "--seeds" in argv:
            i = argv.index("--seeds")
            del argv[i:i + 1 + len(_seeds(argv))]
        argv += ["--seeds", "0"]
    return argv + [cmd["budget_flag"], str(budget), "--out", str(out), *cmd.get("extra", [])]


# ---- running ---------------------------------------------------------------------------------


def _counted(cmd: dict, out: Path, seeds) -> int | None:
    """Simulations the run reports in its outputs (None where it does not say)."""
    try:
        if cmd["kind"] == "optuna":
            with open(out / "trials.csv", newline="", encoding="utf-8") as fh:
                return sum(1 for row in csv.DictReader(fh) if row["state"] == "COMPLETE")
        if cmd["kind"] == "sb3":
            return int(json.loads((out / "summary.json").read_text(encoding="utf-8"))["simulations"])
        n = 0
        with open(out / "table.csv", newline="", encoding="utf-8") as fh:
            for row in csv.DictReader(fh):
                for seed in seeds:
                    if row["method"] in ("ppo", "sac"):
                        summary = out / f"{row['method']}-seed{seed}" / "summary.json"
                        n += int(json.loads(summary.read_text(encoding="utf-8"))["simulations"])
                    else:
                        n += int(row["budget"])
        return n
    except (OSError, KeyError, ValueError):
        return None


def run_once(cmd: dict, p: dict, budget: int | None, *, full: bool = False) -> dict:
    """One timed subprocess at ``budget`` (``full``: the command as documented, budget and
    seeds its own, only --out and the quiet flags added)."""
    with tempfile.TemporaryDirectory(prefix=f"baseline-{cmd['name']}-") as tmp:
        out = Path(tmp) / "out"
        if full:
            argv = list(p["argv"]) + ["--out", str(out), *cmd.get("extra", [])]
        else:
            argv = small_argv(cmd, p, budget, out)
        t0 = time.perf_counter()
        try:
            r = subprocess.run([sys.executable, *argv], cwd=ROOT, capture_output=True, text=True,
                               timeout=RUN_TIMEOUT_S)
            rc, err = r.returncode, r.stderr
        except subprocess.TimeoutExpired:
            rc, err = None, f"timed out after {RUN_TIMEOUT_S:.0f} s"
        wall = time.perf_counter() - t0
        expected = p["default_sims"] if full else p["sims"](budget)
        counted = _counted(cmd, out, p.get("seed_list") if full else ["0"]) if rc == 0 else None
    row = {"budget": p["default_budget"] if full else budget, "simulations": expected, "wall_s": wall,
           "argv": ["python", *("<tmp>/out" if a == str(out) else str(a) for a in argv)], "returncode": rc}
    if full and p.get("seeds"):
        row["seeds"] = p["seeds"]
    if counted is not None and counted != expected:
        row["reported_simulations"] = counted
    if rc != 0:
        row["error"] = (err or "").strip().splitlines()[-1:] or ["no output"]
    return row


def _missing(names) -> list[str]:
    return [n for n in names if importlib.util.find_spec(n) is None]


def bench_command(cmd: dict) -> dict:
    res: dict[str, Any] = {"command": cmd["doc"]}
    if "skip" in cmd:
        res["skipped"] = cmd["skip"]
        return res
    missing = _missing(cmd.get("needs", ()))
    if missing:
        res["skipped"] = f"not installed: {', '.join(missing)}"
        return res
    p = plan(cmd)
    res.update(default_budget=p["default_budget"], default_simulations=p["default_sims"], unit=p["unit"])
    if p.get("seeds"):
        res["measured_seeds"] = 1
        res["default_seeds"] = p["seeds"]
    runs = [run_once(cmd, p, b) for b in cmd["budgets"]]
    res["runs"] = runs
    bad = [r for r in runs if r["returncode"] != 0]
    if bad:
        res["failed"] = f"{' '.join(bad[0]['argv'])}: exit {bad[0]['returncode']}: {' '.join(bad[0]['error'])}"
        return res
    startup, per_sim = fit_line([(r["simulations"], r["wall_s"]) for r in runs])
    guess = extrapolate(startup, per_sim, p["default_sims"])
    res.update(startup_s=startup, per_simulation_s=per_sim, extrapolated_s=guess, default_s=guess,
               default_kind="extrapolated")
    res["notes"] = []
    if startup < 0:
        res["notes"].append("negative fitted start-up: the two runs are within the machine's noise")
    if guess < FULL_RUN_S:
        full = run_once(cmd, p, None, full=True)
        res["full_run"] = full
        if full["returncode"] == 0:
            res.update(default_s=full["wall_s"], default_kind="measured")
    if cmd["kind"] == "evaluate":
        res["notes"].append(f"{p['seeds']} seeds extrapolated from 1: start-up once, simulations x {p['seeds']}")
    if cmd["kind"] == "sb3":
        res["notes"].append("evaluation and checkpoint callbacks (first due at 1024 simulations) not in the fit")
    return res


def warmup() -> dict:
    """Load (or compile) the Numba cache for the single and the batched simulation once, apart."""
    t0 = time.perf_counter()
    r = subprocess.run([sys.executable, "-c", _WARMUP.format(paper=ROOT / "configs" / "paper.yaml")], cwd=ROOT,
                       capture_output=True, text=True)
    wall = time.perf_counter() - t0
    out = {"s": wall, "returncode": r.returncode}
    if r.returncode != 0:
        out["error"] = (r.stderr.strip().splitlines() or ["no output"])[-1]
    return out


def run_all(only=None) -> dict:
    """Warm-up, then every command (or those named in ``only``); the JSON object."""
    names = [c["name"] for c in COMMANDS]
    bad = [n for n in (only or []) if n not in names]
    if bad:
        raise ValueError(f"--only {bad}: must be among {names}")
    t0 = time.perf_counter()
    res: dict[str, Any] = {
        "machine": f"{platform.processor() or platform.machine()}, {os.cpu_count()} cores, Python "
                   f"{platform.python_version()}",
        "load_average_before": list(os.getloadavg()),
        "method": "each command at two small budgets in fresh subprocesses and --out folders; wall = start-up + "
                  "per-simulation x simulations fitted through both; default_s EXTRAPOLATED to the default budget "
                  f"(default_kind), or measured where the extrapolation is under {FULL_RUN_S:.0f} s",
        "docs": str(DOCS.relative_to(ROOT)),
    }
    docs = DOCS.read_text(encoding="utf-8") if DOCS.is_file() else ""
    res["not_in_docs"] = [c["doc"] for c in COMMANDS if c["doc"] not in " ".join(docs.split())]
    res["warmup"] = warmup()
    res["commands"] = {}
    for c in COMMANDS:
        if only and c["name"] not in only:
            continue
        res["commands"][c["name"]] = bench_command(c)
    res["load_average_after"] = list(os.getloadavg())
    res["total_s"] = time.perf_counter() - t0
    return res


def _fmt_s(s: float) -> str:
    if s is None or not math.isfinite(s):
        return "n/a"
    if s >= 90:
        return f"{s:.0f} s ({s / 60:.1f} min)"
    return f"{s:.1f} s"


def report(res: dict) -> list[str]:
    """Readable lines (also used by benchmarks/run.py)."""
    L = [f"baseline commands of {res['docs']}: two small budgets each, wall = start-up + per-simulation x "
         "simulations; the default-budget time is EXTRAPOLATED unless marked measured"]
    w = res["warmup"]
    L.append(f"  warm-up (Numba cache load, not fitted): {_fmt_s(w['s'])}" + (f"  FAILED: {w['error']}"
                                                                              if w.get("error") else ""))
    for name, c in res["commands"].items():
        L.append(f"  {c['command']}")
        if "skipped" in c:
            L.append(f"      skipped: {c['skipped']}")
            continue
        runs = "; ".join(f"{r['budget']} -> {r['simulations']} sims {r['wall_s']:.1f} s" for r in c["runs"])
        seeds = f" (1 seed of {c['default_seeds']})" if c.get("default_seeds") else ""
        L.append(f"      measured{seeds}: {runs}")
        if "failed" in c:
            L.append(f"      FAILED: {c['failed']}")
            continue
        L.append(f"      fit: start-up {c['startup_s']:.2f} s + {c['per_simulation_s']:.3f} s per simulation")
        L.append(f"      default budget {c['default_budget']} ({c['default_simulations']} sims): "
                 f"{_fmt_s(c['default_s'])}  {c['default_kind'].upper()}"
                 + (f" (extrapolated {_fmt_s(c['extrapolated_s'])})" if c["default_kind"] == "measured" else ""))
        for r in c["runs"] + ([c["full_run"]] if "full_run" in c else []):
            if "reported_simulations" in r:
                L.append(f"      note: the run at {r['budget']} reported {r['reported_simulations']} simulations, "
                         f"the rule gives {r['simulations']}")
        for n in c.get("notes", []):
            L.append(f"      note: {n}")
    for d in res.get("not_in_docs", []):
        L.append(f"  warning: not found in {res['docs']}: {d}")
    L.append(f"  load average before / after: {res['load_average_before'][0]:.2f} / "
             f"{res['load_average_after'][0]:.2f}; total {_fmt_s(res['total_s'])}")
    return L


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--json", type=Path, default=None, help="also write the JSON object here")
    ap.add_argument("--only", nargs="+", metavar="NAME", help=f"a subset of {[c['name'] for c in COMMANDS]}")
    args = ap.parse_args(argv)
    try:
        res = run_all(args.only)
    except ValueError as exc:
        ap.error(str(exc))
    print("\n".join(report(res)))
    text = json.dumps(res, indent=2)
    print(text)
    if args.json is not None:
        tmp = args.json.with_name(args.json.name + ".tmp")
        tmp.write_text(text + "\n", encoding="utf-8")
        os.replace(tmp, args.json)
        print(f"wrote {args.json}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
