"""Every baseline at an equal simulation budget, with rliable's statistics over seeds.

    python -m agents.evaluate --task TrainCrash-table4-v1 --task TrainCrash-mo-v1   # 10 seeds
    python -m agents.evaluate --budget 40 --methods random tpe ppo --config small    # a config

Methods: ``random``, ``random2`` (random search on another seed stream, seed + 1000: a control
that must not separate from ``random``), ``tpe``, ``gp``, ``cmaes``, ``nsga2`` (Optuna samplers
as in ``agents.optuna_search``, in-memory studies; ``nsga2`` only on a two-objective task,
``gp`` and ``cmaes`` only on one-objective ones), ``ppo``, ``sac`` (``agents.train_sb3`` with
``configs/agents/<algo>.yaml`` unchanged, evaluation and checkpoint callbacks off; one-objective
fixed-scenario problems). Failed runs count as the problem's ``failure_tcss`` for every method.

``--task ID`` (repeatable; the versioned tasks of ``crash_env.tasks`` with the fixed scenario,
the robust one included; not the contextual and constrained ones):
each task's config, space, fidelity (``fast``), failure charge and budget. On the robust task
(``TrainCrash-robust-v1``) a method's evaluation is one design scored by the task (the risk
measure over its fixed sample, ``samples`` simulations), the Optuna methods through
``optuna_search.make_task_objective``; PPO and SAC are not run there (one update of either needs
more designs than ``--rl-budget`` of the other tasks buys at ``samples`` simulations a design:
the table says why). Without ``--task``:
one problem from ``--config``, ``--space``, ``--set``, ``--budget``. ``--rl-budget``: the
simulations of PPO and SAC (default the budget): PPO updates once per ``n_steps x n_envs`` (128
in ppo.yaml) simulations and SAC learns after ``learning_starts`` (64), so at budget 50 neither
learns; the table states each RL run's number of updates.

Measure and score. The anytime curve of a run is its best value so far after each simulation:
the best TCSS, or on a two-objective task the hypervolume (``crash_env.tasks.hypervolume``, the
task's reference point) of the first k designs' (TCSS, lead-car acceleration) pairs. A run's
score is the regret of its value after the budget relative to the task's best-known value
(``agents.stats.normalise``: (TCSS - best) / best, (HV_best - HV) / HV_best; without a task the
best value any run found): lower is better, 0.01 is one per cent short of the best known. Per
method: the IQM of the scores with its 95 % stratified-bootstrap interval (runs resampled within
each task), the performance profile (share of runs with score <= tau) and, against ``random``,
the probability of improvement P(score < random's score) with its interval; a method is
*separated* from random search when that interval excludes 1/2 (``agents.stats``). With several
tasks, an aggregate over them (the tasks are the strata).

Output in ``--out`` (default ``runs/evaluate``): ``curves.csv`` (task, method, seed, k, best so
far, wall time since the run started [s] (sampler and learner included), score: the curves
against evaluations and against wall time), ``stats.json`` (every run's values and times and
the statistics; ``--json PATH`` writes it there too), ``table.md``, ``provenance.json``,
``best_vs_simulations.png`` (per task: the IQM score so far against simulations and against
wall time). The benchmark's reference tables render ``benchmarks/evaluate_stats.json``
(``python -m agents.reference --render``).

``--merge A.json B.json ... --json OUT``: one statistics file from the ``stats.json`` of several
evaluations on different tasks (a task added later is evaluated alone, not the others again):
their runs side by side and the statistics computed again over all of them (the aggregate over
every task); refused unless they share the model fingerprint, config hash, fidelity, seeds, the
bootstrap's resamples and RL budget, and no task is in two of them. ``merged_from`` keeps each
source's command, machine, start and wall time.
"""

from __future__ import annotations

import argparse
import csv
import json
import math
import os
import platform
import sys
import time
from pathlib import Path

from crash_env.benchmark import FAILURE_TCSS
from crash_env.config import FIDELITIES
from crash_env.provenance import command_line

from . import stats, train_sb3
from .common import run_optuna, run_optuna_task

METHODS = ("random", "random2", "tpe", "gp", "cmaes", "nsga2", "ppo", "sac")
RL = ("ppo", "sac")
ONE_OBJECTIVE_ONLY = ("gp", "cmaes", "ppo", "sac")
TWO_OBJECTIVES_ONLY = ("nsga2",)
CONTROL_SEED_OFFSET = 1000  # random2: random search on the seeds + 1000
TAUS = (0.0, 0.005, 0.01, 0.02, 0.05, 0.1, 0.2, 0.5)
DEFAULT_SEEDS = tuple(range(10))
ROOT = Path(__file__).resolve().parents[1]


def _best_so_far(values: list[float], budget: int) -> list[float]:
    out, best = [], math.inf
    for v in values[:budget]:
        best = min(best, v)
        out.append(best)
    return out


def hypervolume_curve(points, reference_point) -> list[float]:
    """Hypervolume of the first k points, k = 1..len(points)."""
    from crash_env.tasks import hypervolume, pareto_front

    out = []
    for k in range(1, len(points) + 1):
        pts = points[:k]
        out.append(hypervolume([pts[i] for i in pareto_front(pts)], reference_point))
    return out


def rl_updates(method: str, settings: dict, budget: int) -> int:
    """Policy updates within ``budget`` simulations: PPO one per n_steps x n_envs simulations; SAC
    gradient_steps per vector step (train_freq 1) after learning_starts simulations."""
    hp, n = settings["hyperparameters"], settings["training"]["n_envs"]
    if method == "ppo":
        return budget // (hp.get("n_steps", 2048) * n)
    return max(0, budget - hp.get("learning_starts", 100)) // n * hp.get("gradient_steps", 1)


def rl_settings(method: str, budget: int, seed: int, env_kw: dict, n_envs: int | None) -> dict:
    sets = [f"training.n_timesteps={budget}", "training.eval_freq=0", "training.checkpoint_freq=0",
            f"training.seed={seed}"]
    settings = train_sb3.load_settings(ROOT / "configs" / "agents" / f"{method}.yaml", sets)
    settings["env"].update(env_kw)
    if n_envs is not None:
        settings["training"]["n_envs"] = n_envs
    return settings


def run_rl(method: str, budget: int, seed: int, env_kw: dict, out: Path, n_envs: int | None,
           command: str | None = None, times: list | None = None) -> list[float]:
    """TCSS of the first ``budget`` simulations of an SB3 run (the YAML's hyperparameters as they
    are; ``times``: filled with their wall times since the env was made [s])."""
    settings = rl_settings(method, budget, seed, env_kw, n_envs)
    log: list = []
    train_sb3.train(settings, out / f"{method}-seed{seed}", design_log=log, quiet=True, command=command)
    fail = env_kw.get("failure_tcss", FAILURE_TCSS)
    if times is not None:
        times.extend(r["t"] for r in log[:budget])
    return [r["tcss"] if r["tcss"] is not None else fail for r in log[:budget]]


def task_problem(task_id: str) -> dict:
    """The problem of a versioned task: env arguments, budget, measure, best-known value."""
    import crash_env
    from crash_env.config import ConfigError

    t = crash_env.task(task_id)
    if t.contextual or t.constrained:
        raise ConfigError([f"--task {task_id}: a {'contextual' if t.contextual else 'constrained'} task is not "
                           "evaluated here (scores over contexts / feasibility); give a fixed-scenario task"], "task")
    r = t.record
    mo = t.multi_objective
    measure = "hypervolume" if mo else "tcss"
    if t.robust:
        rb = r["robust"]
        measure = f"{rb['measure']}_{rb['alpha']:g} of TCSS over {rb['samples']} rows"
    return {"task": task_id, "env": {**t.env_kwargs()}, "budget": r["budget"],
            "measure": measure, "reference_point": r.get("reference_point"),
            "best_known": r["best_known"]["value"], "best_known_from": "task record",
            **({"robust": r["robust"]} if t.robust else {})}


def methods_for(problem: dict, methods) -> tuple[list[str], dict[str, str]]:
    """The methods that apply to ``problem`` and why the others do not."""
    mo = problem["measure"] == "hypervolume"
    run, skipped = [], {}
    for m in methods:
        if problem.get("robust") and m in RL:
            settings = rl_settings(m, problem["budget"], 0, problem["env"], None)
            hp, n = settings["hyperparameters"], settings["training"]["n_envs"]
            first = hp.get("n_steps", 2048) * n if m == "ppo" else hp.get("learning_starts", 100) + 1
            skipped[m] = (f"a robust task: its first update needs {first} designs "
                          f"({first * problem['robust']['samples']} simulations), the budget is {problem['budget']} "
                          "designs")
        elif mo and m in ONE_OBJECTIVE_ONLY:
            skipped[m] = "one objective only"
        elif not mo and m in TWO_OBJECTIVES_ONLY:
            skipped[m] = "a two-objective method"
        else:
            run.append(m)
    return run, skipped


def run_one(method: str, problem: dict, seed: int, out: Path, *, rl_budget: int, n_envs, command) -> dict:
    """One run: its raw values, wall times, anytime curve (best so far) and its length."""
    env_kw, budget, times = problem["env"], problem["budget"], []
    mo = problem["measure"] == "hypervolume"
    if method in RL:
        budget = rl_budget
        values = run_rl(method, budget, seed, env_kw, out / problem["label"], n_envs, command, times)
        settings = rl_settings(method, budget, seed, env_kw, n_envs)
        updates = rl_updates(method, settings, budget)
        task_budget_updates = rl_updates(method, settings, min(budget, problem["budget"]))
    else:
        sampler = "random" if method == "random2" else method
        s = seed + CONTROL_SEED_OFFSET if method == "random2" else seed
        if problem.get("robust"):
            values = run_optuna_task(sampler, budget, s, problem["task"], times=times)
        else:
            values = run_optuna(sampler, budget, s, env_kw, times=times, two_objective=mo)
        updates = task_budget_updates = None
    if len(values) < budget:
        raise RuntimeError(f"{method} seed {seed}: only {len(values)} of {budget} simulations")
    curve = hypervolume_curve([tuple(v) for v in values], problem["reference_point"]) if mo else _best_so_far(values, budget)
    return {"seed": seed, "budget": budget, "values": [list(v) if mo else v for v in values],
            "times": [round(t, 4) for t in times], "curve": curve, "updates": updates,
            "task_budget_updates": task_budget_updates}


def _value_at(run: dict, k: int) -> float:
    return run["curve"][min(k, len(run["curve"])) - 1]


def summarise(problems: list[dict], runs: dict, skipped: dict, *, n_resamples: int = stats.N_RESAMPLES) -> dict:
    """The statistics (see the module docstring) of ``runs[label][method]`` = list of runs."""
    for p in problems:  # without a task: the best value any run found
        if p.get("best_known") is None:
            finals = [_value_at(r, p["budget"]) for rs in runs[p["label"]].values() for r in rs]
            p["best_known"] = max(finals) if p["measure"] == "hypervolume" else min(finals)
            p["best_known_from"] = "best run of this evaluation"

    def scores(p, rs, k):
        return [stats.normalise(_value_at(r, k), p["best_known"], higher_is_better=p["measure"] == "hypervolume")
                for r in rs]

    def interval(sc):  # a bootstrap needs two runs
        return stats.iqm_interval(sc, n_resamples=n_resamples) if min(map(len, sc.values())) > 1 else None

    out = {"taus": list(TAUS), "n_resamples": n_resamples, "confidence": stats.CONFIDENCE, "tasks": {}}
    per_method: dict[str, dict[str, list[float]]] = {}
    for p in problems:
        label, rec = p["label"], {"problem": {k: v for k, v in p.items() if k != "env"}, "methods": {},
                                  "skipped": skipped.get(p["label"], {})}
        for m, rs in runs[label].items():
            k = p["budget"]
            sc = scores(p, rs, k)
            per_method.setdefault(m, {})[label] = sc
            entry = {"seeds": [r["seed"] for r in rs], "budget": k, "run_budget": rs[0]["budget"],
                     "final": [_value_at(r, k) for r in rs], "scores": sc,
                     "iqm": stats.iqm({label: sc}), "iqm_interval": interval({label: sc}),
                     "median": float(sorted(sc)[len(sc) // 2] if len(sc) % 2 else sum(sorted(sc)[len(sc) // 2 - 1:len(sc) // 2 + 1]) / 2),
                     "profile": stats.performance_profile({label: sc}, TAUS),
                     "wall_s": [r["times"][min(k, len(r["times"])) - 1] if r["times"] else None for r in rs]}
            if m in RL:
                entry["updates_within_budget"] = rs[0]["task_budget_updates"]
                entry["updates"] = rs[0]["updates"]
                if rs[0]["budget"] > k:
                    sc_own = scores(p, rs, rs[0]["budget"])
                    entry["at_run_budget"] = {"budget": rs[0]["budget"], "final": [_value_at(r, rs[0]["budget"]) for r in rs],
                                              "scores": sc_own, "iqm": stats.iqm({label: sc_own}),
                                              "iqm_interval": interval({label: sc_own})}
            rec["methods"][m] = entry
        if "random" in rec["methods"] and len(rec["methods"]["random"]["scores"]) > 1:
            base = {label: rec["methods"]["random"]["scores"]}
            for m, e in rec["methods"].items():
                if m != "random":
                    e["vs_random"] = stats.separated({label: e["scores"]}, base, n_resamples=n_resamples)
        out["tasks"][label] = rec
    if len(problems) > 1:  # aggregate: the tasks are the strata
        agg = {}
        for m, by in per_method.items():
            if len(by) < 2:
                continue
            agg[m] = {"tasks": list(by), "iqm": stats.iqm(by), "iqm_interval": interval(by),
                      "profile": stats.performance_profile(by, TAUS)}
            if m != "random" and "random" in per_method:
                common = [t for t in by if t in per_method["random"]]
                if len(common) >= 2 and interval(by) is not None:
                    agg[m]["vs_random"] = stats.separated({t: by[t] for t in common},
                                                          {t: per_method["random"][t] for t in common},
                                                          n_resamples=n_resamples)
        out["aggregate"] = agg
    return out


def _fmt_interval(iv) -> str:
    if iv is None:
        return "[- (one seed)]"
    return f"[{iv[0]:.4f}, {iv[1]:.4f}]"


def table_markdown(summary: dict) -> str:
    md = []
    for label, rec in summary["tasks"].items():
        p = rec["problem"]
        md += [f"{label}: {p['measure']} after {p['budget']} simulations, score = regret to the best known "
               f"{p['best_known']:.6g} ({p['best_known_from']}), lower is better; "
               f"{len(next(iter(rec['methods'].values()))['seeds'])} seeds"
               + (" (fewer than 10: rough intervals)" if len(next(iter(rec['methods'].values()))['seeds']) < 10 else ""),
               "",
               "| method | IQM score [95% CI] | median final | P(better than random) [95% CI] | separated | "
               "share within 1% / 5% | RL updates |", "|---|---|---|---|---|---|---|"]
        for m, e in rec["methods"].items():
            fin = sorted(e["final"])
            med = fin[len(fin) // 2] if len(fin) % 2 else (fin[len(fin) // 2 - 1] + fin[len(fin) // 2]) / 2
            vs = e.get("vs_random")
            poi = f"{vs['poi']:.2f} {_fmt_interval(vs['poi_interval'])}" if vs else "-"
            sep = ("yes" if vs["separated"] else "no") if vs else "-"
            prof = dict(zip(summary["taus"], e["profile"]))
            upd = "-" if m not in RL else f"{e['updates_within_budget']}"
            md.append(f"| {m} | {e['iqm']:.4f} {_fmt_interval(e['iqm_interval'])} | {med:.4f} | {poi} | {sep} | "
                      f"{prof[0.01]:.0%} / {prof[0.05]:.0%} | {upd} |")
            if "at_run_budget" in e:
                a = e["at_run_budget"]
                md.append(f"| {m} @ {a['budget']} | {a['iqm']:.4f} {_fmt_interval(a['iqm_interval'])} | "
                          f"{sorted(a['final'])[len(a['final']) // 2]:.4f} | - | - | - | {e['updates']} |")
        for m, why in rec["skipped"].items():
            md.append(f"| {m} | not run: {why} | | | | | |")
        md.append("")
    return "\n".join(md) + "\n"


def evaluate(methods, budget: int | None, seeds, env_kw: dict | None, out: Path, n_envs: int | None = None,
             command: str | None = None, *, tasks=(), rl_budget: int | None = None, json_path: Path | None = None,
             n_resamples: int = stats.N_RESAMPLES) -> dict:
    """Run ``methods`` x ``seeds`` on each task of ``tasks`` (or the one problem ``env_kw`` at
    ``budget``); write the outputs (module docstring); return the summary. ``stats.json`` is
    written again after each method, so an interrupted evaluation keeps what it finished."""
    from crash_env.config import resolve_config
    from crash_env.provenance import provenance

    out.mkdir(parents=True, exist_ok=True)
    problems = [task_problem(t) for t in tasks] or [
        {"task": None, "env": env_kw, "budget": budget, "measure": "tcss", "reference_point": None, "best_known": None}]
    for p in problems:
        p["label"] = p["task"] or f"{p['env'].get('space', 'table4')}/{p['env'].get('config', 'paper')}"
    first = problems[0]["env"]
    prov = provenance(resolve_config(first.get("config", "paper"), first.get("overrides")), seeds=list(seeds),
                      command=command)
    meta = {**prov, "methods": list(methods), "problems": [{k: v for k, v in p.items()} for p in problems],
            "rl_budget": rl_budget, "env": first}
    (out / "provenance.json").write_text(json.dumps(meta, indent=1, default=str), encoding="utf-8")
    runs: dict[str, dict[str, list]] = {}
    skipped: dict[str, dict[str, str]] = {}
    t0 = time.perf_counter()
    started = time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime())
    machine = f"{platform.machine()}, {os.cpu_count()} cores"

    def write(final=False):
        summary = summarise([dict(p) for p in problems if runs.get(p["label"])], runs, skipped, n_resamples=n_resamples)
        data = {"provenance": {k: v for k, v in prov.items()}, "machine": machine, "started": started,
                "methods": list(methods), "seeds": list(seeds),
                "rl_budget": rl_budget, "complete": final, "wall_s": time.perf_counter() - t0,
                "runs": runs, "statistics": summary}
        for path in [out / "stats.json"] + ([json_path] if json_path else []):
            path.parent.mkdir(parents=True, exist_ok=True)
            path.write_text(json.dumps(data, indent=None, default=str) + "\n", encoding="utf-8")
        return summary

    for p in problems:
        todo, skipped[p["label"]] = methods_for(p, methods)
        runs[p["label"]] = {}
        for m in todo:
            runs[p["label"]][m] = [run_one(m, p, seed, out, rl_budget=rl_budget or p["budget"], n_envs=n_envs,
                                           command=command) for seed in seeds]
            write()
    summary = write(final=True)
    for p in problems:  # the best-known value the scores used (without a task: the best run's)
        p["best_known"] = summary["tasks"][p["label"]]["problem"]["best_known"]
    const = {k: prov[k] for k in ("config_hash", "fidelity", "model_fingerprint", "crash_env_version")}
    with open(out / "curves.csv", "w", newline="", encoding="utf-8") as fh:
        w = csv.writer(fh)
        w.writerow(["task", "method", "seed", "simulations", "best_tcss", "hypervolume", "wall_s", "score", *const])
        for p in problems:
            mo = p["measure"] == "hypervolume"
            for m, rs in runs[p["label"]].items():
                for r in rs:
                    for k, v in enumerate(r["curve"], 1):
                        sc = stats.normalise(v, p["best_known"], higher_is_better=mo)
                        w.writerow([p["label"], m, r["seed"], k, "" if mo else v, v if mo else "",
                                    r["times"][k - 1] if r["times"] else "", sc, *const.values()])
    (out / "table.md").write_text(table_markdown(summary), encoding="utf-8")
    _plot(problems, runs, out / "best_vs_simulations.png")
    return {"statistics": summary, "out": str(out), "provenance": prov}


def _iqm_curve(scores):
    import numpy as np
    from scipy.stats import trim_mean

    return trim_mean(np.asarray(scores), 0.25, axis=0)


def _plot(problems, runs, path: Path) -> None:
    import numpy as np
    from crash_env.plots import new_figure  # matplotlib: the [plots] extra

    fig = new_figure(figsize=(11, 3.6 * len(problems)))
    for i, p in enumerate(problems):
        mo = p["measure"] == "hypervolume"
        ax1, ax2 = fig.add_subplot(len(problems), 2, 2 * i + 1), fig.add_subplot(len(problems), 2, 2 * i + 2)
        for m, rs in runs[p["label"]].items():
            sc = [[stats.normalise(v, p["best_known"], higher_is_better=mo) for v in r["curve"]] for r in rs]
            n = min(len(c) for c in sc)
            ax1.plot(np.arange(1, n + 1), _iqm_curve([c[:n] for c in sc]), label=m)
            if all(r["times"] for r in rs):
                tmax = max(r["times"][-1] for r in rs)
                grid = np.linspace(0, tmax, 200)
                at = [[c[np.searchsorted(r["times"], g, side="right") - 1] if g >= r["times"][0] else np.nan
                       for g in grid] for c, r in zip(sc, rs)]
                ok = ~np.isnan(np.asarray(at)).any(axis=0)
                ax2.plot(grid[ok], _iqm_curve(np.asarray(at)[:, ok]), label=m)
        for ax, xl in ((ax1, "simulations"), (ax2, "wall time [s]")):
            ax.set_xlabel(xl)
            ax.set_ylabel("IQM regret so far")
            ax.set_yscale("symlog", linthresh=1e-3)
            ax.set_title(f"{p['label']}: {'hypervolume' if mo else 'best TCSS'}, {len(next(iter(runs[p['label']].values())))} seeds")
        ax1.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=110)


def merge(paths: list[Path], json_path: Path, command: str) -> dict:
    """One statistics file from several evaluations' ``stats.json`` (module docstring)."""
    from crash_env.config import ConfigError

    srcs = [json.loads(Path(p).read_text(encoding="utf-8")) for p in paths]
    problems = []
    for key in ("model_fingerprint", "config_hash", "fidelity", "seeds", "crash_env_version"):
        vals = {json.dumps(s["provenance"].get(key)) for s in srcs}
        if len(vals) > 1:
            problems.append(f"--merge: the evaluations differ in {key} ({sorted(vals)}): merge only runs of one model, "
                            "config and seeds")
    for key in ("rl_budget",):
        if len({json.dumps(s.get(key)) for s in srcs}) > 1:
            problems.append(f"--merge: the evaluations differ in {key}")
    if len({s["statistics"]["n_resamples"] for s in srcs}) > 1:
        problems.append("--merge: the evaluations differ in the bootstrap's resamples")
    seen: dict[str, str] = {}
    for p, s in zip(paths, srcs):
        if not s.get("complete"):
            problems.append(f"--merge {p}: an evaluation that did not finish (complete false)")
        for label in s["runs"]:
            if label in seen:
                problems.append(f"--merge: task {label} is in {seen[label]} and {p}: merge distinct tasks")
            seen[label] = str(p)
    if problems:
        raise ConfigError(problems, "agents.evaluate --merge")
    runs, skipped, problems_ = {}, {}, []
    for s in srcs:
        for label, rec in s["statistics"]["tasks"].items():
            p = task_problem(label) if rec["problem"].get("task") else dict(rec["problem"])
            p["label"] = label
            problems_.append(p)
            runs[label] = s["runs"][label]
            skipped[label] = rec["skipped"]
    summary = summarise(problems_, runs, skipped, n_resamples=srcs[0]["statistics"]["n_resamples"])
    methods = [m for m in METHODS if any(m in s["methods"] for s in srcs)]
    data = {"provenance": {**srcs[0]["provenance"], "command": command}, "machine": srcs[0].get("machine"),
            "started": min(s.get("started", "?") for s in srcs), "methods": methods, "seeds": srcs[0]["seeds"],
            "rl_budget": srcs[0].get("rl_budget"), "complete": True, "wall_s": sum(s["wall_s"] for s in srcs),
            "merged_from": [m for s in srcs for m in (s.get("merged_from") or [  # a merged source: its own sources
                {"command": s["provenance"]["command"], "machine": s.get("machine"), "started": s.get("started"),
                 "wall_s": s["wall_s"], "tasks": list(s["runs"]), **({"note": s["note"]} if s.get("note") else {})}])],
            "runs": runs, "statistics": summary}
    json_path.parent.mkdir(parents=True, exist_ok=True)
    json_path.write_text(json.dumps(data, indent=None, default=str) + "\n", encoding="utf-8")
    return data


def main(argv=None) -> int:
    p = argparse.ArgumentParser(prog="python -m agents.evaluate", description=__doc__.split("\n\n")[0],
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--methods", nargs="+", default=None,
                   help=f"subset of {list(METHODS)} (default: all but random2 without --task, all with it)")
    p.add_argument("--task", action="append", default=None, metavar="ID",
                   help="a versioned fixed-scenario task (repeatable), e.g. TrainCrash-table4-v1: its config, space, "
                        "fidelity and budget (then --config, --space, --set, --fidelity, --budget may not be given)")
    p.add_argument("--budget", type=int, default=None, help="simulations per method and seed (default 100; a task's own)")
    p.add_argument("--rl-budget", type=int, default=None, help="simulations of ppo and sac (default: the budget)")
    p.add_argument("--seeds", type=int, nargs="+", default=list(DEFAULT_SEEDS))
    p.add_argument("--config", default=None)
    p.add_argument("--space", default=None)
    p.add_argument("--set", action="append", metavar="KEY=VALUE", help="config override (repeatable)")
    p.add_argument("--fidelity", choices=FIDELITIES, default=None,
                   help="integration.fidelity of every method (default: the config's; = --set integration.fidelity=...)")
    p.add_argument("--n-envs", type=int, default=None, help="RL: designs per batched call (default: the YAML's)")
    p.add_argument("--bootstrap", type=int, default=stats.N_RESAMPLES, help="bootstrap resamples")
    p.add_argument("--out", type=Path, default=Path("runs") / "evaluate")
    p.add_argument("--json", type=Path, default=None, help="also write stats.json here (benchmarks/evaluate_stats.json)")
    p.add_argument("--merge", type=Path, nargs="+", default=None, metavar="STATS_JSON",
                   help="merge these evaluations' stats.json (distinct tasks) into --json; runs nothing")
    args = p.parse_args(argv)
    if args.merge:
        if args.json is None:
            p.error("--merge needs --json OUT")
        from crash_env.config import ConfigError

        try:
            data = merge(args.merge, args.json, command_line(p.prog, argv))
        except ConfigError as exc:
            p.error("; ".join(exc.problems))
        print(table_markdown(data["statistics"]))
        return 0
    methods = args.methods or [m for m in METHODS if args.task or m != "random2"]
    bad = [m for m in methods if m not in METHODS]
    problems = [f"--methods {bad}: must be among {list(METHODS)}"] if bad else []
    if args.task:
        given = [f for f, v in (("--config", args.config), ("--space", args.space), ("--set", args.set),
                                ("--fidelity", args.fidelity), ("--budget", args.budget)) if v is not None]
        if given:
            problems.append(f"{given}: a task fixes them (--task {args.task})")
    budget = args.budget if args.budget is not None else 100
    if budget < 2:
        problems.append(f"--budget {budget}: must be >= 2")
    if args.rl_budget is not None and args.rl_budget < 2:
        problems.append(f"--rl-budget {args.rl_budget}: must be >= 2")
    if len(set(args.seeds)) != len(args.seeds):
        problems.append(f"--seeds {args.seeds}: must be distinct")
    if args.n_envs is not None and args.n_envs < 1:
        problems.append(f"--n-envs {args.n_envs}: must be >= 1")
    if args.bootstrap < 100:
        problems.append(f"--bootstrap {args.bootstrap}: must be >= 100")
    from crash_env.config import ConfigError, parse_overrides, with_fidelity

    try:
        overrides = with_fidelity(parse_overrides(args.set or []), args.fidelity)
    except ConfigError as exc:
        problems += exc.problems
    env_kw = None
    if args.task:
        for t in args.task:
            try:
                task_problem(t)
            except ConfigError as exc:
                problems += exc.problems
    if problems:
        p.error("; ".join(problems))
    if not args.task:
        # the fixed scenario only: the optimisers search one scenario's design, so must the agents
        env_kw = {"config": args.config or "paper", "space": args.space or "table4", "scenario": "fixed"}
        if overrides:
            env_kw["overrides"] = overrides
        from crash_env.env import TrainCrashEnv

        TrainCrashEnv(**env_kw)  # refuse bad env settings before any method runs
    summary = evaluate(methods, budget, args.seeds, env_kw, args.out, args.n_envs,
                       command=command_line(p.prog, argv), tasks=args.task or (), rl_budget=args.rl_budget,
                       json_path=args.json, n_resamples=args.bootstrap)
    print((args.out / "table.md").read_text(encoding="utf-8"))
    print(json.dumps({"out": summary["out"]}))
    return 0


if __name__ == "__main__":
    sys.exit(main())
