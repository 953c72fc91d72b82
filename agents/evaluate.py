"""Every baseline at an equal simulation budget: best TCSS against number of simulations.

    python -m agents.evaluate --budget 200 --seeds 0 1 2
    python -m agents.evaluate --budget 40 --methods random tpe ppo --config small

Methods: ``random``, ``tpe``, ``gp``, ``cmaes`` (Optuna samplers as in
``agents.optuna_search``, in-memory studies), ``ppo``, ``sac`` (``agents.train_sb3`` with
``configs/agents/<algo>.yaml``, evaluation and checkpoint callbacks off). Each gets ``--budget``
simulations per seed on the same env settings (fixed scenario by default; failed runs count as
``failure_tcss`` for every method). The curve of a method is the best TCSS among its first k
simulations, k = 1..budget; for the RL agents these are the designs they tried while learning
(PPO collects whole rollouts, so only its first ``budget`` simulations are counted).

Output in ``--out`` (default ``runs/evaluate``): ``curves.csv`` (method, seed, k, best TCSS),
``table.csv`` and ``table.md`` (per method: mean and std over seeds of the final best TCSS, and
of the best TCSS after a quarter and half of the budget; with ``random`` among the methods, each
other method's gap to it, mean(random) - mean(method), against the seed spread, the larger of
the two standard deviations: they separate when the gap is larger), ``best_vs_simulations.png``
(mean curve per method with the min-max band over seeds).

The benchmark's reference scores (a fixed protocol of random search and TPE on every offered
space and config) are ``python -m agents.reference``'s.
"""

from __future__ import annotations

import argparse
import csv
import json
import math
import statistics
import sys
from pathlib import Path

from crash_env.benchmark import FAILURE_TCSS
from crash_env.config import FIDELITIES
from crash_env.provenance import command_line

from . import train_sb3
from .common import run_optuna, seed_stats, separation

METHODS = ("random", "tpe", "gp", "cmaes", "ppo", "sac")
ROOT = Path(__file__).resolve().parents[1]


def _best_so_far(values: list[float], budget: int) -> list[float]:
    out, best = [], math.inf
    for v in values[:budget]:
        best = min(best, v)
        out.append(best)
    return out


def run_rl(method: str, budget: int, seed: int, env_kw: dict, out: Path, n_envs: int | None,
           command: str | None = None) -> list[float]:
    sets = [f"training.n_timesteps={budget}", "training.eval_freq=0", "training.checkpoint_freq=0",
            f"training.seed={seed}"]
    settings = train_sb3.load_settings(ROOT / "configs" / "agents" / f"{method}.yaml", sets)
    settings["env"].update(env_kw)
    if n_envs is not None:
        settings["training"]["n_envs"] = n_envs
    hp = settings["hyperparameters"]
    if method == "ppo":  # at least one update within the budget
        n = settings["training"]["n_envs"]
        hp["n_steps"] = max(2, min(hp.get("n_steps", 16), budget // n))
        hp["batch_size"] = min(hp.get("batch_size", 64), hp["n_steps"] * n)
    if method == "sac":
        hp["learning_starts"] = min(hp.get("learning_starts", 64), max(1, budget // 4))
    log: list = []
    train_sb3.train(settings, out / f"{method}-seed{seed}", design_log=log, quiet=True, command=command)
    fail = env_kw.get("failure_tcss", FAILURE_TCSS)
    return [r["tcss"] if r["tcss"] is not None else fail for r in log]


def evaluate(methods, budget: int, seeds, env_kw: dict, out: Path, n_envs: int | None = None,
             command: str | None = None) -> dict:
    from crash_env.config import resolve_config
    from crash_env.provenance import provenance

    out.mkdir(parents=True, exist_ok=True)
    prov = provenance(resolve_config(env_kw.get("config", "paper"), env_kw.get("overrides")), seeds=list(seeds),
                      command=command)
    (out / "provenance.json").write_text(json.dumps({**prov, "methods": list(methods), "budget": budget,
                                                     "env": env_kw}, indent=1, default=str), encoding="utf-8")
    curves: dict[str, list[list[float]]] = {}
    for m in methods:
        for seed in seeds:
            if m in ("ppo", "sac"):
                values = run_rl(m, budget, seed, env_kw, out, n_envs, command)
            else:
                values = run_optuna(m, budget, seed, env_kw)
            if len(values) < budget:
                raise RuntimeError(f"{m} seed {seed}: only {len(values)} of {budget} simulations")
            curves.setdefault(m, []).append(_best_so_far(values, budget))
    const = {k: prov[k] for k in ("config_hash", "fidelity", "model_fingerprint", "crash_env_version")}
    with open(out / "curves.csv", "w", newline="", encoding="utf-8") as fh:
        w = csv.writer(fh)
        w.writerow(["method", "seed", "simulations", "best_tcss", *const])
        for m, cs in curves.items():
            for seed, c in zip(seeds, cs):
                for k, v in enumerate(c, 1):
                    w.writerow([m, seed, k, v, *const.values()])
    rows = []
    for m, cs in curves.items():
        row = {"method": m, "seeds": len(cs), "budget": budget}
        for label, k in (("quarter", max(1, budget // 4)), ("half", max(1, budget // 2)), ("final", budget)):
            vals = [c[k - 1] for c in cs]
            row[f"{label}_mean"] = statistics.fmean(vals)
            row[f"{label}_std"] = statistics.stdev(vals) if len(vals) > 1 else 0.0
        rows.append(row)
    with open(out / "table.csv", "w", newline="", encoding="utf-8") as fh:
        w = csv.DictWriter(fh, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    md = [f"best TCSS after k of {budget} simulations (mean +- std over {len(seeds)} seeds)", "",
          f"| method | k = {max(1, budget // 4)} | k = {max(1, budget // 2)} | k = {budget} |", "|---|---|---|---|"]
    md += [f"| {r['method']} | {r['quarter_mean']:.4f} +- {r['quarter_std']:.4f} | {r['half_mean']:.4f} +- "
           f"{r['half_std']:.4f} | {r['final_mean']:.4f} +- {r['final_std']:.4f} |" for r in rows]
    if "random" in curves and len(seeds) > 1:
        finals = {r["method"]: [c[-1] for c in curves[r["method"]]] for r in rows}
        base = seed_stats(finals["random"])
        md += ["", "gap to random search at k = budget: mean(random) - mean(method) against the seed spread "
               "(the larger std over seeds)", "", "| method | gap | spread | separate |", "|---|---|---|---|"]
        for m in finals:
            if m != "random":
                s = separation(base, seed_stats(finals[m]))
                md.append(f"| {m} | {s['gap']:.4f} | {s['spread']:.4f} | {'yes' if s['separate'] else 'no'} |")
    (out / "table.md").write_text("\n".join(md) + "\n", encoding="utf-8")
    _plot(curves, budget, out / "best_vs_simulations.png")
    return {"table": rows, "out": str(out), "provenance": prov}


def _plot(curves, budget, path: Path) -> None:
    import numpy as np
    from crash_env.plots import new_figure  # matplotlib: the [plots] extra

    fig = new_figure(figsize=(6.5, 4))
    ax = fig.add_subplot()
    k = np.arange(1, budget + 1)
    for m, cs in curves.items():
        a = np.array(cs)
        ax.plot(k, a.mean(axis=0), label=m)
        ax.fill_between(k, a.min(axis=0), a.max(axis=0), alpha=0.15)
    ax.set_xlabel("simulations")
    ax.set_ylabel("best TCSS so far")
    ax.set_title(f"equal budgets: {budget} simulations, {len(next(iter(curves.values())))} seed(s)")
    ax.legend()
    fig.tight_layout()
    fig.savefig(path, dpi=120)


def main(argv=None) -> int:
    p = argparse.ArgumentParser(prog="python -m agents.evaluate", description=__doc__.split("\n\n")[0],
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--methods", nargs="+", default=list(METHODS), help=f"subset of {list(METHODS)}")
    p.add_argument("--budget", type=int, default=100, help="simulations per method and seed")
    p.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2])
    p.add_argument("--config", default="paper")
    p.add_argument("--space", default="table4")
    p.add_argument("--set", action="append", metavar="KEY=VALUE", help="config override (repeatable)")
    p.add_argument("--fidelity", choices=FIDELITIES, default=None,
                   help="integration.fidelity of every method (default: the config's; = --set integration.fidelity=...)")
    p.add_argument("--n-envs", type=int, default=None, help="RL: designs per batched call (default: the YAML's)")
    p.add_argument("--out", type=Path, default=Path("runs") / "evaluate")
    args = p.parse_args(argv)
    bad = [m for m in args.methods if m not in METHODS]
    problems = [f"--methods {bad}: must be among {list(METHODS)}"] if bad else []
    if args.budget < 2:
        problems.append(f"--budget {args.budget}: must be >= 2")
    if len(set(args.seeds)) != len(args.seeds):
        problems.append(f"--seeds {args.seeds}: must be distinct")
    if args.n_envs is not None and args.n_envs < 1:
        problems.append(f"--n-envs {args.n_envs}: must be >= 1")
    from crash_env.config import ConfigError, parse_overrides, with_fidelity

    try:
        overrides = with_fidelity(parse_overrides(args.set or []), args.fidelity)
    except ConfigError as exc:
        problems += exc.problems
    if problems:
        p.error("; ".join(problems))
    # the fixed scenario only: the optimisers search one scenario's design, so must the agents
    env_kw = {"config": args.config, "space": args.space, "scenario": "fixed"}
    if overrides:
        env_kw["overrides"] = overrides
    # refuse bad env settings before any method runs
    from crash_env.env import TrainCrashEnv

    TrainCrashEnv(**env_kw)
    summary = evaluate(args.methods, args.budget, args.seeds, env_kw, args.out, args.n_envs,
                       command=command_line(p.prog, argv))
    print((args.out / "table.md").read_text(encoding="utf-8"))
    print(json.dumps({"out": summary["out"]}))
    return 0


if __name__ == "__main__":
    sys.exit(main())
