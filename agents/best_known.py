"""Best-known values of the versioned tasks (crash_env.tasks) and the dataset of every design
they evaluated: one long run, several methods, at least 20 x each task's budget.

    nice python -m agents.best_known                 # every task (about 21 min, 2 workers)
    nice python -m agents.best_known --task TrainCrash-robust-v1   # one task again, the others kept
    python -m agents.best_known --quick --out DIR    # a tiny plan, to try the pipeline
    python -m agents.best_known --refingerprint      # after a bitwise-equal refactor of the model

What it does: for each task of :func:`definitions`, the searches of its ``plan`` (method, seed,
trials; Optuna samplers of ``agents.optuna_search``, trial-seeded as ``optuna_search --task``
draws them, ``n_startup_trials`` 10, NSGA-II population 20; a constrained task's TPE and NSGA-II
read its constraints, set on each trial with ``trial.set_constraint``), each in memory, two at a time (``--workers``, one Numba thread
each). Every design is scored by ``crash_env.tasks.Task.evaluate``, the function the tests
re-run, so a stored best value is reproduced bitwise by simulating its design again. Tasks that
simulate the same runs (same config, space and fixed scenario: ``extended``, ``mo`` and
``constrained``) pool their designs: each is scored on every such task from its dataset row, and
a task's best known is the best over the pool (its source task named), simulated again to check.

Writes ``src/crash_env/tasks.json`` (the definitions, the model fingerprint and config hash they
were scored on, the best-known value and design, for the two-objective task the reference front
and its hypervolume, and what the run did: evaluations per method, wall time, command) and
``src/crash_env/designs-v1.csv.gz`` (one row per simulation: the dataset of
``crash_env.dataset()``, columns ``crash_env.datasets.COLUMNS``).

``--task ID`` (repeatable): only these tasks' searches run; the other tasks' records in
``tasks.json`` and their rows of the dataset are kept as they are (byte for byte), so a task added
later (``TrainCrash-robust-v1``) gets its long run without re-running the others. The ``meta`` of
``tasks.json`` keeps the first run's and lists the later ones under ``updates``.

``--refingerprint``: when the model fingerprint (or the config hash: a schema that grew a field at
its default) changed but the model's numbers did not (a
refactor checked with tools/bitwise.py), every stored best design and front point is simulated
again; only if each reproduces its stored values bitwise is the new fingerprint recorded.
Anything else is a model change: bump the tasks' versions in :func:`definitions` and rerun.
"""

from __future__ import annotations

import argparse
import csv
import gzip
import io
import json
import math
import os
import platform
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[1]
TASKS_JSON = ROOT / "src" / "crash_env" / "tasks.json"
DATASET = ROOT / "src" / "crash_env" / "designs-v1.csv.gz"
COMMAND = "python -m agents.best_known"

FAST = {"integration.fidelity": "fast"}
#: failed run's acceleration charge: 10 x the 5 g limit (as agents.optuna_search)
FAILURE_ACC = 10.0 * 49.03325
#: the two-objective task's reference point (TCSS, lead-car 30 ms acceleration [m/s^2]):
#: [assumption] a benchmark constant, not a physical value: TCSS 15 lies above every scored run
#: seen on `extended` (about 3-13), 98.0665 m/s^2 is twice the 5 g limit; a failed run (charged
#: 1000 and 10 x 5 g) lies beyond it and adds nothing
REFERENCE_POINT = [15.0, 2 * 49.03325]

#: (method, seed, trials); one seed per search: the samplers' startup trials are random draws
#: from the same trial-seeded streams, so two methods at one seed would repeat each other's first
#: designs
_SO = [("tpe", 0, 200), ("tpe", 1, 200), ("cmaes", 2, 200), ("cmaes", 3, 200), ("random", 4, 240)]
_CONSTRAINED = [("tpe", 0, 200), ("tpe", 1, 200), ("nsga2", 2, 200), ("nsga2", 3, 200), ("random", 4, 240)]
_MO = [("nsga2", 0, 200), ("nsga2", 1, 200), ("tpe", 2, 200), ("tpe", 3, 200), ("random", 4, 240)]
#: the robust task: 25 x its budget of 20 designs, each design ``samples`` simulations (16: 8000 in
#: all, about 10 min on 2 cores; the sample size argued in docs/benchmark.md from
#: benchmarks/robust_sample_size.json)
_ROBUST = [("tpe", 0, 100), ("tpe", 1, 100), ("cmaes", 2, 100), ("cmaes", 3, 100), ("random", 4, 100)]
#: the robust task's sample: CVaR at 0.75 (the mean of the worst quarter of the rows: 4 of 16)
#: of the TCSS over 16 rows of every free entry of paper.yaml's uncertainty section, drawn from
#: numpy.random.default_rng(0) ([assumption] a benchmark constant, not a physical value: 0.75 as
#: benchmarks/robust_reference.py and the uncertainty issue; 16 rows from the spread of the
#: estimate across sample seeds, benchmarks/robust_sample_size.json, docs/benchmark.md)
ROBUST = {"measure": "cvar", "alpha": 0.75, "samples": 16, "seed": 0}


def _contexts(n: int, seed: int) -> list[dict[str, float]]:
    """``n`` contexts drawn uniformly from the default random ranges (crash_env.benchmark.CONDITIONS)."""
    import numpy as np

    from crash_env.benchmark import CONDITIONS

    rng = np.random.default_rng(seed)
    return [{name: float(rng.uniform(*c[3])) for name, c in CONDITIONS.items()} for _ in range(n)]


def definitions() -> list[dict[str, Any]]:
    """The task definitions (``crash_env.tasks.DEFINITION_FIELDS``), with a description and the
    long run's plan. A definition never changes under its id: a new one is a new version."""
    base = {"config": "paper", "overrides": FAST, "scenario": "fixed", "contexts": [], "objectives": ["tcss"],
            "constraints": [], "failure_tcss": 1000.0, "failure_acceleration": FAILURE_ACC, "budget": 50,
            "reference_point": None}
    from crash_env.tasks import CONSTRAINTS

    return [
        {**base, "id": "TrainCrash-table4-v1", "space": "table4", "plan": _SO,
         "description": "paper Table 4 space (3 variables), 48 km/h head-on, minimise TCSS, fast fidelity"},
        {**base, "id": "TrainCrash-extended-v1", "space": "extended", "plan": _SO,
         "description": "extended space (8 variables), 48 km/h head-on, minimise TCSS, fast fidelity"},
        {**base, "id": "TrainCrash-contextual-v1", "space": "table4", "scenario": "random",
         "contexts": _contexts(8, 0), "plan": _SO,
         "description": "table4 over random contexts (default ranges); score: mean TCSS over the 8 evaluation "
                        "contexts (failure = failure_tcss); budget in designs (x 8 simulations)"},
        {**base, "id": "TrainCrash-mo-v1", "space": "extended", "objectives": ["tcss", "lead_car_acceleration"],
         "reference_point": REFERENCE_POINT, "plan": _MO,
         "description": "extended space, minimise TCSS and the lead car's 30 ms acceleration; score: hypervolume "
                        "against reference_point"},
        {**base, "id": "TrainCrash-constrained-v1", "space": "extended", "constraints": list(CONSTRAINTS),
         "plan": _CONSTRAINED,
         "description": "extended space, minimise TCSS subject to every vehicle's EN 15227 indicators within "
                        "the TCSS limits (indices <= 0) and a normal end"},
        {**base, "id": "TrainCrash-robust-v1", "space": "table4", "robust": dict(ROBUST), "budget": 20,
         "plan": _ROBUST,
         "description": "table4 at the fixed 48 km/h collision over a fixed sample of the uncertain model values "
                        "(robust: 16 rows, seed 0); score: CVaR_0.75 of the TCSS over the rows (failure = "
                        "failure_tcss); budget in designs (x 16 simulations)"},
    ]


def dataset_row(task, method: str, seed: int, trial: int, k: int, run: dict, result, config, prov: dict) -> dict:
    """One row of the dataset (crash_env.datasets.COLUMNS) for run ``k`` of a scored design."""
    from crash_env.benchmark import CONDITIONS, constraint_values
    from crash_env.design import design_space

    def get(key):
        node: Any = config
        for part in key.split("."):
            node = getattr(node, part)
        return node

    row: dict[str, Any] = {"dataset_version": 1, "task": task.record["id"], "method": method, "seed": seed,
                           "trial": trial, "context": k}
    for v in design_space("extended").variables:
        row[v.name] = get(v.key)
    for name, c in CONDITIONS.items():
        row[name] = float(get(c[0]))
    row.update(fidelity=config.integration.fidelity, status=str(result.status), ok=bool(result.ok),
               tcss=run["tcss"], lead_car_acceleration=run["lead_car_acceleration"])
    veh = list(result.vehicles or ())
    for attr in ("wheel_lift", "car_end_crush", "acceleration", "mean_deceleration", "survival_space"):
        vals = [float(getattr(v.indicators, attr)) for v in veh]
        row[f"{attr}_max"] = max(vals) if vals else None
    for i, attr in enumerate(("index_wheel_lift", "index_crush", "index_acceleration")):
        vals = [float(v.indices[i]) for v in veh]
        row[f"{attr}_max"] = max(vals) if vals else None
    try:
        cv = constraint_values(result)
    except (AttributeError, TypeError, ValueError, StopIteration):
        cv = {}
    for name in ("wheel_lift", "override", "anti_climber_overlap", "survival_space", "offset", "rotation"):
        row[f"limit_{name}"] = cv.get(name)
    row["energy_balance_error"] = (result.energy or {}).get("balance_error")
    row.update({k: prov[k] for k in ("config_hash", "model_fingerprint", "crash_env_version")})
    row["command"] = COMMAND
    return {k: (None if isinstance(x, float) and not math.isfinite(x) else x) for k, x in row.items()}


def run_job(record: dict, method: str, seed: int, n_trials: int) -> dict:
    """One search of a task's plan, in memory: every trial (design, values, constraints, feasible)
    and the dataset rows of its simulations."""
    import optuna

    from crash_env.provenance import provenance
    from crash_env.tasks import Task

    from . import optuna_search

    optuna.logging.set_verbosity(optuna.logging.WARNING)
    task = Task(record)
    prov = provenance(task.problem.config)
    sampler = optuna_search.trial_seeded_sampler(method, seed, n_startup=10, population=20)
    directions = ["minimize"] * len(record["objectives"])
    study = optuna.create_study(directions=directions, sampler=sampler)
    trials, rows = [], []

    def on_eval(trial, ev):
        trials.append({"method": method, "seed": seed, "trial": trial.number, "design": ev.runs[0]["design"],
                       "values": list(ev.values), "constraints": ev.constraints, "feasible": ev.feasible,
                       "status": sorted({r["status"] for r in ev.runs})})
        for k, (run, res, cfg) in enumerate(zip(ev.runs, ev.results, ev.configs)):
            rows.append(dataset_row(task, method, seed, trial.number, k, run, res, cfg, prov))

    t0 = time.perf_counter()
    study.optimize(optuna_search.make_task_objective(task, seed=seed, on_evaluation=on_eval), n_trials=n_trials,
                   gc_after_trial=False)
    return {"id": record["id"], "method": method, "seed": seed, "trials": trials, "rows": rows,
            "wall_s": time.perf_counter() - t0, "provenance": prov}


def _family(record: dict) -> str:
    """What makes two tasks simulate the same runs: config, overrides, space and scenario (a
    contextual task only with itself)."""
    return json.dumps([record["config"], record["overrides"], record["space"], record["scenario"],
                       record["contexts"], record.get("robust")], sort_keys=True)


def candidates(record: dict, jobs: list[dict]) -> list[dict]:
    """Every design of ``jobs`` (the task's own searches first) scored on ``record``'s task from its
    dataset row: a fixed-scenario task's design simulated by a sibling task of the same family
    (:func:`_family`) is the same run, so its TCSS, lead-car acceleration and TCSS indices are this
    task's too."""
    fail = {"tcss": record["failure_tcss"], "lead_car_acceleration": record["failure_acceleration"]}
    out = []
    for j in jobs:
        by_trial = {t["trial"]: t for t in j["trials"]}
        for row in j["rows"]:
            t = by_trial[row["trial"]]
            ok = bool(row["ok"])
            values = [row[o] if ok and row[o] is not None else fail[o] for o in record["objectives"]]
            cons = {}
            if record["constraints"]:
                cons = {k: (math.inf if row[c] is None else row[c]) for k, c in
                        (("wheel_lift", "index_wheel_lift_max"), ("car_end_crush", "index_crush_max"),
                         ("acceleration", "index_acceleration_max"))}
                cons["status"] = 0.0 if ok else 1.0
            feasible = all(v <= 0 for v in cons.values()) if cons else ok
            out.append({"task": j["id"], "method": j["method"], "seed": j["seed"], "trial": t["trial"],
                        "design": t["design"], "values": values, "constraints": cons, "feasible": feasible})
    return out


def summarise(record: dict, jobs: list[dict], siblings: list[dict] = ()) -> dict:
    """The results part of a task record: best-known value and design (the two-objective task:
    the front of the scored designs and its hypervolume) over the task's own searches (``jobs``)
    and, for a fixed-scenario task, the searches of its sibling tasks of the same family
    (``siblings``: the same runs); the best is simulated again with ``Task.evaluate`` and must give
    its values bitwise. Per method of the task's own searches: the best of each seed and the
    evaluations."""
    from crash_env.tasks import Task, hypervolume, pareto_front

    task = Task(record)
    trials = [t for j in jobs for t in j["trials"]]
    out: dict[str, Any] = {}
    per = {}
    for j in jobs:
        ok = [t for t in j["trials"] if t["feasible"]]
        best = min((t["values"][0] for t in ok), default=None)
        per.setdefault(j["method"], []).append({"seed": j["seed"], "evaluations": len(j["trials"]),
                                                "best_feasible_tcss": best, "wall_s": round(j["wall_s"], 1)})
    if record["contexts"] or record.get("robust"):
        # a contextual or robust task: its own trials (their values: the means over the contexts, the
        # risk measure over the sample rows)
        pool = [{"task": record["id"], **t} for t in trials]
    else:
        pool = candidates(record, list(jobs) + list(siblings))
    feasible = [c for c in pool if c["feasible"]]

    def confirmed(c):
        ev = task.evaluate(c["design"])
        if list(ev.values) != list(c["values"]) or ev.feasible != c["feasible"]:
            raise RuntimeError(f"{record['id']}: {c['design']} scores {ev.values} (feasible {ev.feasible}) "
                               f"simulated again, {c['values']} (feasible {c['feasible']}) in the search")
        return ev

    if not feasible:
        out["best_known"] = None  # nothing feasible found (only --quick runs are this short)
    elif len(record["objectives"]) == 1:
        best = min(feasible, key=lambda c: c["values"][0])  # the first of equal values: own searches first
        ev = confirmed(best)
        out["best_known"] = {"value": best["values"][0], "design": best["design"], "task": best["task"],
                             "method": best["method"], "seed": best["seed"], "trial": best["trial"],
                             "status": sorted({r["status"] for r in ev.runs}), "constraints": ev.constraints}
    else:
        idx = pareto_front([tuple(c["values"]) for c in feasible])
        front = [{"values": feasible[i]["values"], "design": feasible[i]["design"], "task": feasible[i]["task"],
                  "method": feasible[i]["method"], "seed": feasible[i]["seed"], "trial": feasible[i]["trial"]}
                 for i in idx]
        for f in front:
            confirmed({**f, "feasible": True})
        hv = hypervolume([f["values"] for f in front], record["reference_point"])
        out["best_known"] = {"value": hv, "measure": "hypervolume", "reference_point": record["reference_point"],
                             "front": front, "best_tcss": front[0]["values"][0], "best_tcss_design": front[0]["design"]}
    n = len(trials)
    out["long_run"] = {"command": COMMAND, "evaluations": n, "budget_multiple": n / record["budget"],
                       "simulations": sum(len(j["rows"]) for j in jobs), "methods": per,
                       "feasible_share": sum(t["feasible"] for t in trials) / n,
                       "pooled_from": sorted({j["id"] for j in siblings}), "pooled_evaluations": len(pool)}
    return out


def _job(args):
    return run_job(*args)


def _init_worker():
    os.environ["NUMBA_NUM_THREADS"] = "1"


def kept_dataset_lines(path: Path, drop: set[str]) -> list[str]:
    """The lines (header left out) of the dataset at ``path`` whose task is not in ``drop``, as
    written (so a partial run keeps the other tasks' rows byte for byte)."""
    from crash_env.datasets import COLUMNS

    text = gzip.decompress(path.read_bytes()).decode()
    lines = text.splitlines()
    if tuple(next(csv.reader([lines[0]]))) != COLUMNS:
        raise RuntimeError(f"{path}: its columns are not crash_env.datasets.COLUMNS: write it whole again "
                           "(python -m agents.best_known)")
    col = COLUMNS.index("task")
    return [ln for ln in lines[1:] if next(csv.reader([ln]))[col] not in drop]


def write_dataset(path: Path, rows: list[dict], kept: list[str] = ()) -> None:
    from crash_env.datasets import COLUMNS
    from crash_env.files import atomic_write

    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(COLUMNS)
    for ln in kept:
        buf.write(ln + "\n")
    for r in rows:
        w.writerow(["" if r.get(c) is None else repr(r[c]) if isinstance(r[c], float) else r[c] for c in COLUMNS])
    data = gzip.compress(buf.getvalue().encode(), compresslevel=9, mtime=0)  # no timestamp: same rows, same bytes
    atomic_write(path, lambda fh: fh.write(data), "wb")


def run(args) -> dict:
    from crash_env import __version__
    from crash_env.design import design_space
    from crash_env.files import atomic_write
    from crash_env.tasks import definition_hash, space_record

    defs = definitions()
    every = [d["id"] for d in defs]
    if args.task:
        source = Path(args.tasks_json) if Path(args.tasks_json).is_file() else TASKS_JSON
        old = {r["id"]: r for r in json.loads(source.read_text())["tasks"]}
        old_meta = json.loads(source.read_text())["meta"]
        kept_lines = kept_dataset_lines(Path(args.dataset) if Path(args.dataset).is_file() else DATASET,
                                        set(args.task))
        defs = [d for d in defs if d["id"] in args.task]
    if args.quick:
        for d in defs:
            d["plan"] = [(m, s, 2) for m, s, _ in d["plan"][::2]]
    plan = [(d, m, s, n) for d in sorted(defs, key=lambda d: d["scenario"] != "random") for m, s, n in d["plan"]]
    t0 = time.perf_counter()
    records = {d["id"]: {k: v for k, v in d.items() if k not in ("plan",)} for d in defs}
    if args.from_jobs:  # the searches of an earlier run (--keep-jobs), summarised again
        import pickle

        with open(args.from_jobs, "rb") as fh:
            jobs, wall = pickle.load(fh)
    else:
        work = [(records[d["id"]], m, s, n) for d, m, s, n in plan]
        if args.workers == 1:
            jobs = [_job(w) for w in work]
        else:  # spawned: no fork after a Numba (OpenMP) thread pool exists
            import multiprocessing as mp

            with ProcessPoolExecutor(args.workers, mp_context=mp.get_context("spawn"), initializer=_init_worker) as pool:
                jobs = list(pool.map(_job, work))
        wall = time.perf_counter() - t0
        if args.keep_jobs:
            import pickle

            with open(args.keep_jobs, "wb") as fh:
                pickle.dump((jobs, wall), fh)
    command = COMMAND + (" --quick" if args.quick else "") + "".join(f" --task {t}" for t in args.task or ())
    out_tasks, rows = [], []
    if args.task:  # the other tasks' records as they were, in the order of definitions()
        new = {d["id"] for d in defs}
        out_tasks = [old[i] for i in every if i in old and i not in new]
    for d in defs:
        rec = records[d["id"]]
        mine = [j for j in jobs if j["id"] == d["id"]]
        prov = mine[0]["provenance"]
        rec.update({"name": d["id"].rsplit("-v", 1)[0].split("-", 1)[1], "version": int(d["id"].rsplit("-v", 1)[1]),
                    "fidelity": d["overrides"]["integration.fidelity"], "config_hash": prov["config_hash"],
                    "model_fingerprint": prov["model_fingerprint"], "crash_env_version": prov["crash_env_version"],
                    "space_record": space_record(design_space(d["space"]))})
        rec["definition_hash"] = definition_hash(rec)
        siblings = [j for j in jobs if j["id"] != d["id"] and _family(records[j["id"]]) == _family(rec)]
        rec.update(summarise(rec, mine, siblings))
        rec["long_run"]["command"] = command
        out_tasks.append(rec)
        rows += [{**r, "command": command} for j in mine for r in j["rows"]]
    run_meta = {"wall_s": round(wall, 1), "workers": args.workers,
                "machine": f"{platform.machine()}, {os.cpu_count()} cores", "crash_env_version": __version__,
                "date": time.strftime("%Y-%m-%d")}
    if args.task:
        meta = dict(old_meta)
        meta["updates"] = [u for u in meta.get("updates", []) if set(u["tasks"]) - set(args.task)]
        meta["updates"].append({"command": command, "tasks": list(args.task), **run_meta, "dataset_rows": len(rows)})
        meta["dataset_rows"] = len(kept_lines) + len(rows)
        order = {i: k for k, i in enumerate(every)}
        out_tasks.sort(key=lambda r: order.get(r["id"], len(order)))
    else:
        kept_lines = []
        meta = {"generated_by": command, **run_meta, "dataset": Path(args.dataset).name, "dataset_rows": len(rows)}
    text = json.dumps({"meta": meta, "tasks": out_tasks}, indent=1) + "\n"
    atomic_write(Path(args.tasks_json), lambda fh: fh.write(text), "w")
    write_dataset(Path(args.dataset), rows, kept_lines)
    return meta


def refingerprint(path: Path) -> int:
    """Record the tree's model fingerprint in ``path`` if every stored best value reproduces."""
    from crash_env.files import atomic_write
    from crash_env.provenance import provenance
    from crash_env.tasks import Task

    data = json.loads(path.read_text())
    bad = []
    for rec in data["tasks"]:
        t = Task(rec)
        bk = rec["best_known"]
        checks = [(f["design"], f["values"]) for f in bk["front"]] if "front" in bk else [(bk["design"], [bk["value"]])]
        for design, values in checks:
            got = list(t.evaluate(design).values)
            if got != values:
                bad.append(f"{rec['id']}: {design} gives {got}, stored {values}")
        prov = provenance(t.problem.config)
        # the long run's own provenance stays with it (its dataset rows carry it)
        rec["long_run"].setdefault("config_hash", rec["config_hash"])
        rec["long_run"].setdefault("model_fingerprint", rec["model_fingerprint"])
        if prov["config_hash"] != rec["config_hash"]:
            # the schema grew (a new field at its default changes the hash of the same values):
            # recorded anew only with every stored value reproduced bit for bit, as the fingerprint
            print(f"{rec['id']}: config hash {rec['config_hash']} -> {prov['config_hash']} (values reproduced)",
                  file=sys.stderr)
            rec["config_hash"] = prov["config_hash"]
        rec["model_fingerprint"] = prov["model_fingerprint"]
    if bad:
        print("the model's numbers changed: bump the tasks' versions and rerun python -m agents.best_known\n"
              + "\n".join(bad), file=sys.stderr)
        return 1
    text = json.dumps(data, indent=1) + "\n"
    atomic_write(path, lambda fh: fh.write(text), "w")
    return 0


def main(argv=None) -> int:
    p = argparse.ArgumentParser(prog=COMMAND, description=__doc__.split("\n\n")[0])
    p.add_argument("--quick", action="store_true", help="2 trials per search, every other search (a check of the pipeline, not a search)")
    p.add_argument("--workers", type=int, default=2)
    p.add_argument("--tasks-json", default=str(TASKS_JSON))
    p.add_argument("--dataset", default=str(DATASET))
    p.add_argument("--out", type=Path, default=None, help="write tasks.json and the dataset into this folder")
    p.add_argument("--refingerprint", action="store_true")
    p.add_argument("--task", action="append", default=None, metavar="ID",
                   help="only this task's long run (repeatable); the others' records and dataset rows are kept")
    p.add_argument("--keep-jobs", default=None, metavar="PKL", help="also pickle the searches' raw results here")
    p.add_argument("--from-jobs", default=None, metavar="PKL", help="summarise the searches of --keep-jobs again")
    args = p.parse_args(argv)
    if args.workers < 1:
        p.error(f"--workers {args.workers}: must be >= 1")
    if args.task:
        defs = definitions()
        ids = [d["id"] for d in defs]
        bad = [t for t in args.task if t not in ids]
        if bad:
            from crash_env.config.base import did_you_mean

            p.error("; ".join(f"--task {t}: not a task of agents.best_known.definitions() ({ids})"
                              + did_you_mean(t, ids) for t in bad))
        fam = {d["id"]: _family({**d, "robust": d.get("robust")}) for d in defs}
        for t in args.task:
            left = [i for i in ids if i != t and fam[i] == fam[t] and i not in args.task]
            if left:
                p.error(f"--task {t}: its best known pools the designs of {left} (the same runs): give them too")
        if args.refingerprint:
            p.error("--task and --refingerprint: --refingerprint checks every task")
    if args.out is not None:
        args.out.mkdir(parents=True, exist_ok=True)
        args.tasks_json, args.dataset = str(args.out / "tasks.json"), str(args.out / DATASET.name)
    if args.refingerprint:
        return refingerprint(Path(args.tasks_json))
    print(json.dumps(run(args), indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
