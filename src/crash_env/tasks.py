"""Versioned benchmark tasks: fixed problems with a budget and a best-known value, registered
with Gymnasium as ``TrainCrash-<task>-v<N>``.

Naming (Gymnasium's ``[namespace/]Name-vN``): the name ``TrainCrash-<task>`` says what is
searched, the version ``N`` what it is measured with. A task's definition (config, overrides and
so fidelity, design space, scenario and evaluation contexts, objectives, constraints, failure
charge, budget) and the model it is scored on never change under its id: a change of any of them,
or of the model's numbers (:func:`crash_env.studies.model_fingerprint` differs from the one the
task records), is a new version with its best-known values taken again (``python -m
agents.best_known``). tests/env/test_tasks.py pins each id's definition hash and compares the
recorded fingerprint, config hash and design space (:func:`space_record`) with the tree's. ``TrainCrash-v0`` is the configurable env itself (its
defaults follow the package), not a task.

The tasks (all at ``integration.fidelity: fast``, so that a budget costs seconds, not minutes:
about 0.04-0.06 s a collision on one core against about 0.6 s at ``paper``; a design found at
``fast`` is confirmed at ``paper`` with :meth:`crash_env.benchmark.Problem.confirm`):

- ``TrainCrash-table4-v1``: the paper's Table 4 space (3 variables), the fixed 48 km/h collision,
  minimise TCSS;
- ``TrainCrash-extended-v1``: the 8-variable ``extended`` space, same scenario;
- ``TrainCrash-contextual-v1``: ``table4`` over random contexts (``scenario="random"``, the
  default ranges); a policy (or a constant design) is scored by its mean TCSS over the task's
  fixed evaluation contexts (a failed run counts as ``failure_tcss``); the best-known value is
  that of the best constant design found, which a context-aware policy can only match or beat;
- ``TrainCrash-mo-v1``: ``extended``, two objectives: TCSS and the moving trainset's first car's
  30 ms acceleration [m/s^2], both minimised; the score is the hypervolume (Optuna's
  ``optuna._hypervolume.compute_hypervolume``) of the scored designs' front against the task's
  reference point; the task stores the reference front;
- ``TrainCrash-constrained-v1``: ``extended``, minimise TCSS subject to every vehicle's three
  EN 15227 indicators within the limits the TCSS measures them against (``tcss.*``: wheel lift
  75 % of the flange height, 50 mm car-end crush, 5 g 30 ms acceleration; the TCSS indices
  ``(value - limit) / limit <= 0``) and a normal end (:func:`task_constraints`; values <= 0 are
  feasible). The best-known value is the best feasible TCSS;
- ``TrainCrash-robust-v1``: ``table4`` at the fixed 48 km/h collision, scored over a fixed sample
  of the config's uncertain model values (the record's ``robust``: risk measure, level ``alpha``,
  number of sample rows, sample seed; :meth:`crash_env.benchmark.Problem.robust`, the sample drawn
  once from ``numpy.random.default_rng(seed)`` over every free entry of the ``uncertainty:``
  section but those the design or the scenario sets); a design's value is the risk measure
  (CVaR_0.75: the mean of the worst quarter) of its TCSS over the sample rows, a failed row
  counting as ``failure_tcss``. One evaluation is one design (``samples`` simulations); the
  budget counts designs.

The records (definition and results) live in ``crash_env/tasks.json``, which ``import
crash_env`` reads to register the ids. ``gym.make(id)`` gives a :class:`TaskEnv`: the
``TrainCrash-v0`` env with the task's arguments (none of them can be changed: another argument is
another problem), whose ``info`` adds ``task``, ``objectives`` (TCSS and lead-car acceleration,
None for a failed run) and, for a constrained task, ``task_constraints`` and ``feasible``. A
robust task's step is one design scored over the whole sample (:meth:`TaskEnv.step`): reward
``-value`` (minus the risk measure), ``info["objectives"] = {"risk": value}`` and
``info["robust"]`` the per-row TCSS and statuses.
"""

from __future__ import annotations

import functools
import hashlib
import json
import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from .benchmark import OBJECTIVES
from .config import ConfigError
from .config.base import did_you_mean
from .env import TrainCrashEnv

__all__ = ["TASKS_PATH", "Task", "TaskEnv", "Evaluation", "task", "task_ids", "task_constraints",
           "definition_hash", "DEFINITION_FIELDS", "ROBUST_FIELD", "CONSTRAINTS", "hypervolume", "pareto_front", "space_record"]

TASKS_PATH = Path(__file__).with_name("tasks.json")

#: the fields of a record that define the task (hashed by :func:`definition_hash`); a robust task
#: adds :data:`ROBUST_FIELD`
DEFINITION_FIELDS = ("id", "config", "overrides", "space", "scenario", "contexts", "objectives", "constraints",
                     "failure_tcss", "failure_acceleration", "budget", "reference_point")
#: a robust task's definition of its sample: ``{"measure", "alpha", "samples", "seed"}``
#: (:meth:`crash_env.benchmark.Problem.robust`); absent from the other tasks' records, so their
#: hashes stay those they were frozen with
ROBUST_FIELD = "robust"

#: the constraints of a constrained task: name -> meaning (value <= 0: satisfied)
CONSTRAINTS: dict[str, str] = {
    "wheel_lift": "largest TCSS wheel-lift index of any vehicle, (lift - 0.75 flange height) / limit",
    "car_end_crush": "largest TCSS car-end crush index of any vehicle, (crush - 50 mm) / 50 mm",
    "acceleration": "largest TCSS 30 ms acceleration index of any vehicle, (acc - 5 g) / 5 g",
    "status": "0 for a normal end (SimResult.ok), 1 for a failed run",
}


def definition_hash(record: Mapping[str, Any]) -> str:
    """Short hash of a record's :data:`DEFINITION_FIELDS` (and :data:`ROBUST_FIELD` where the
    record has it; canonical JSON)."""
    fields = DEFINITION_FIELDS + ((ROBUST_FIELD,) if ROBUST_FIELD in record else ())
    text = json.dumps({k: record.get(k) for k in fields}, sort_keys=True)
    return hashlib.sha1(text.encode()).hexdigest()[:12]


def space_record(space) -> dict[str, Any]:
    """A design space as the task records it: its name, tied energy and per variable the name,
    config key, search range (exact floats), log flag and choices; a task is scored over this
    space, whatever a later crash_env/design.py calls by its name."""
    return {"name": space.name, "tied_energy": space.tied_energy,
            "variables": [{"name": v.name, "key": v.key, "low": v.low, "high": v.high, "log": v.log,
                           "choices": list(v.choices) if v.choices is not None else None} for v in space.variables]}


def _nonfinite_inf(x: float) -> float:
    return float(x) if math.isfinite(x) else math.inf


def task_constraints(result) -> dict[str, float]:
    """The constrained task's constraint values of a run (:data:`CONSTRAINTS`; each <= 0 when
    satisfied, non-finite values as inf)."""
    idx = [v.indices for v in result.vehicles or ()]
    out = {name: (max(_nonfinite_inf(i[k]) for i in idx) if idx else math.inf)
           for k, name in enumerate(("wheel_lift", "car_end_crush", "acceleration"))}
    out["status"] = 0.0 if result.ok else 1.0
    return out


def pareto_front(points: list[tuple[float, float]]) -> list[int]:
    """Indices of the non-dominated points (both minimised), sorted by the first value; of equal
    points the first."""
    order = sorted(range(len(points)), key=lambda i: (points[i][0], points[i][1], i))
    front, best2 = [], math.inf
    for i in order:
        if points[i][1] < best2:
            front.append(i)
            best2 = points[i][1]
    return front


def hypervolume(points, reference_point) -> float:
    """Hypervolume (both objectives minimised) of ``points`` against ``reference_point``, by
    Optuna's ``compute_hypervolume`` (points not better than the reference in every objective
    contribute nothing)."""
    import numpy as np
    from optuna._hypervolume import compute_hypervolume

    ref = np.asarray(reference_point, dtype=float)
    pts = np.asarray([p for p in points if all(a < r for a, r in zip(p, ref))], dtype=float).reshape(-1, len(ref))
    if len(pts) == 0:
        return 0.0
    return float(compute_hypervolume(pts, ref))


@dataclass(frozen=True)
class Evaluation:
    """One design scored on a task (:meth:`Task.evaluate`).

    ``values``: the task's objective values (failures charged: ``failure_tcss``, and for the
    acceleration ``failure_acceleration``), in the order of ``Task.objectives``; for a contextual
    task the means over the evaluation contexts. ``constraints``: :func:`task_constraints` (a
    contextual task: the largest over its contexts), empty for an unconstrained task;
    ``feasible``: all <= 0 (True for an unconstrained task whose runs all ended normally).
    ``runs``: per simulation, the scenario, the result's status and the raw objectives (a robust
    task: per sample row, with its index ``sample``; ``values`` the risk measure over the rows,
    ``feasible`` no row failed; ``score`` its :class:`crash_env.benchmark.RobustScore`)."""

    values: tuple[float, ...]
    constraints: dict[str, float]
    feasible: bool
    runs: list[dict[str, Any]] = field(default_factory=list)
    results: list[Any] = field(default_factory=list, repr=False)
    configs: list[Any] = field(default_factory=list, repr=False)
    score: Any = field(default=None, repr=False)


@dataclass(frozen=True)
class Task:
    """A versioned task (see the module docstring); build one with :func:`task`."""

    record: dict[str, Any]

    def __getattr__(self, name: str) -> Any:
        rec = object.__getattribute__(self, "record")
        if name in rec:
            return rec[name]
        raise AttributeError(f"Task has no field {name!r}")

    def __repr__(self) -> str:
        return f"Task({self.record['id']!r}, space={self.record['space']!r}, budget={self.record['budget']})"

    @property
    def constrained(self) -> bool:
        return bool(self.record["constraints"])

    @property
    def multi_objective(self) -> bool:
        return len(self.record["objectives"]) > 1

    @property
    def contextual(self) -> bool:
        return self.record["scenario"] == "random"

    @property
    def robust(self) -> bool:
        return bool(self.record.get(ROBUST_FIELD))

    @functools.cached_property
    def robust_problem(self):
        """A robust task's :class:`crash_env.benchmark.RobustProblem` (its fixed sample), None for
        the others."""
        if not self.robust:
            return None
        r = self.record[ROBUST_FIELD]
        return self.problem.robust(r["measure"], r["alpha"], r["samples"], r["seed"],
                                   failure_tcss=self.record["failure_tcss"])

    def env_kwargs(self) -> dict[str, Any]:
        """The ``TrainCrash-v0`` arguments of this task."""
        r = self.record
        return {"config": r["config"], "space": r["space"], "scenario": r["scenario"],
                "overrides": dict(r["overrides"]), "failure_tcss": r["failure_tcss"]}

    @functools.cached_property
    def _setup(self):
        from .env import EnvSetup

        kw = self.env_kwargs()
        return EnvSetup(kw["config"], kw["space"], kw["scenario"], None, kw["failure_tcss"], kw["overrides"])

    @property
    def problem(self):
        """The task's :class:`crash_env.benchmark.Problem` (config with the task's overrides)."""
        return self._setup.problem

    @property
    def design_space(self):
        return self._setup.space

    def scenarios(self) -> list[dict[str, float]]:
        """The scenarios a design is scored in: the task's evaluation contexts, or the config's."""
        return [dict(c) for c in self.record["contexts"]] if self.contextual else [dict(self._setup.fixed)]

    def configs(self, design: Mapping[str, Any]) -> list:
        """The validated config of ``design`` in each of :meth:`scenarios` (the env's path:
        ``EnvSetup.config_for``)."""
        d = self.design_space.complete(dict(design))
        return [self._setup.config_for(d, s) for s in self.scenarios()]

    def evaluate(self, design: Mapping[str, Any] | Callable[[dict[str, float]], Mapping[str, Any]], *,
                 threads: int | None = None) -> Evaluation:
        """Score a design (all variables given) on the task; for a contextual task also a policy,
        a callable from the scenario (physical values) to a design. The runs of a contextual task
        are one parallel batch (:func:`crash_env.simulation.simulate_batch`); each run is
        independent of the batch, so the numbers do not depend on ``threads``."""
        from .simulation import simulate, simulate_batch

        if self.robust:
            return self._evaluate_robust(design, threads)
        scen = self.scenarios()
        designs = [self.design_space.complete(dict(design(dict(s)) if callable(design) else design)) for s in scen]
        cfgs = [self._setup.config_for(d, s) for d, s in zip(designs, scen)]
        results = simulate_batch(cfgs, threads=threads) if len(cfgs) > 1 else [simulate(cfgs[0])]
        r = self.record
        per, runs, cons = [], [], []
        for d, s, res in zip(designs, scen, results):
            obj = self.problem.objective_values(res)
            charged = {"tcss": r["failure_tcss"], "lead_car_acceleration": r["failure_acceleration"]}
            vals = tuple(float(obj[o]) if obj[o] is not None and math.isfinite(obj[o]) else float(charged[o])
                         for o in r["objectives"])
            per.append(vals)
            if self.constrained:
                cons.append(task_constraints(res))
            runs.append({"design": d, "scenario": dict(s), "status": str(res.status), "ok": bool(res.ok), **obj})
        n = len(per)
        values = tuple(math.fsum(v[k] for v in per) / n if n > 1 else per[0][k] for k in range(len(r["objectives"])))
        worst = {k: max(c[k] for c in cons) for k in CONSTRAINTS} if cons else {}
        feasible = all(v <= 0 for v in worst.values()) if cons else all(x["ok"] for x in runs)
        return Evaluation(values, worst, feasible, runs, list(results), cfgs)

    def _evaluate_robust(self, design, threads) -> Evaluation:
        """One design over the robust task's sample: its rows run as one batch
        (:func:`crash_env.uncertainty.simulate_rows`), scored by ``RobustProblem.score`` (the
        numbers of ``RobustProblem.evaluate``)."""
        from .uncertainty import simulate_rows

        if callable(design):
            raise ConfigError([f"design = {design!r}: a robust task scores one design over its sample, not a policy"],
                              f"{self.record['id']} evaluate")
        rp = self.robust_problem
        d = self.design_space.complete(dict(design))
        cfgs = rp.sample_configs(d)
        results = simulate_rows(cfgs, threads=threads)
        sc = rp.score(results)
        fixed = dict(self._setup.fixed)
        runs = [{"design": d, "scenario": fixed, "sample": k, "status": str(res.status), "ok": bool(res.ok),
                 **self.problem.objective_values(res)} for k, res in enumerate(results)]
        return Evaluation((float(sc.value),), {}, sc.failures == 0, runs, list(results), cfgs, sc)

    def make_env(self, **kwargs) -> "TaskEnv":
        return TaskEnv(self.record["id"], **kwargs)


@functools.lru_cache(maxsize=1)
def _records() -> dict[str, dict[str, Any]]:
    with open(TASKS_PATH, encoding="utf-8") as fh:
        data = json.load(fh)
    return {r["id"]: r for r in data["tasks"]}


def task_ids() -> list[str]:
    """The registered task ids, in the order of ``tasks.json``."""
    return list(_records())


def task(task_id: str) -> Task:
    """The task of ``task_id`` (e.g. ``"TrainCrash-table4-v1"``)."""
    recs = _records()
    if task_id not in recs:
        raise ConfigError([f"task = {task_id!r}: not a task id ({list(recs)})" + did_you_mean(task_id, recs)],
                          "task")
    return Task(json.loads(json.dumps(recs[task_id])))  # a copy: the cached record stays as read


#: what TaskEnv lets a caller set: nothing that changes the problem
_OPEN_ARGUMENTS = ("render_mode",)


class TaskEnv(TrainCrashEnv):
    """``TrainCrash-v0`` with a task's arguments (``gym.make("TrainCrash-table4-v1")``); ``info``
    adds ``task``, ``objectives`` and, for a constrained task, ``task_constraints`` (each <= 0
    when satisfied, :func:`task_constraints`) and ``feasible``. Only ``render_mode`` may be given:
    the task's definition is its id's."""

    def __init__(self, task_id: str, **kwargs):
        bad = [k for k in kwargs if k not in _OPEN_ARGUMENTS]
        if bad:
            raise ConfigError([f"{k} = {kwargs[k]!r}: a task fixes its arguments (only {list(_OPEN_ARGUMENTS)} "
                               f"may be given); use gym.make('TrainCrash-v0', ...) for another problem" for k in bad],
                              f"{task_id} arguments")
        self.task = task(task_id)
        super().__init__(**self.task.env_kwargs(), **kwargs)

    def step(self, action):
        """One design. A robust task: the design scored over the task's sample (``samples``
        simulations, one batch), reward ``-value`` (minus the risk measure; a failed row counted
        as ``failure_tcss`` inside it), ``info``: ``task``, ``design``, ``scenario``,
        ``action_clipped``, ``objectives = {"risk": value}``, ``feasible`` (no row failed) and
        ``robust`` (measure, alpha, samples, seed, value, failures, per row ``tcss`` (the charge for
        a failed row) and ``status``). The other tasks: ``TrainCrash-v0``'s step and info (module
        docstring)."""
        if self.task.robust:
            return self._robust_step(action)
        obs, reward, terminated, truncated, info = super().step(action)
        info["task"] = self.task.record["id"]
        info["objectives"] = {k: self.problem.objective_values(self._last_result)[k] for k in OBJECTIVES}
        if self.task.constrained:
            info["task_constraints"] = task_constraints(self._last_result)
            info["feasible"] = all(v <= 0 for v in info["task_constraints"].values())
        return obs, reward, terminated, truncated, info

    def _robust_step(self, action):
        import gymnasium as gym

        if self._scenario is None:
            raise gym.error.ResetNeeded("TaskEnv: call reset() before step()")
        space = self._setup.space
        a, clipped = space.check_action(action)
        design = space.decode(a)
        ev = self.task.evaluate(design)
        sc, r = ev.score, self.task.record[ROBUST_FIELD]
        self._last_result, self._last_config = ev.results[0], ev.configs[0]
        value = float(sc.value)
        info = {"task": self.task.record["id"], "design": ev.runs[0]["design"], "scenario": dict(self._scenario),
                "action_clipped": bool(clipped), "objectives": {"risk": value}, "feasible": bool(ev.feasible),
                "robust": {**r, "value": value, "failures": int(sc.failures),
                           "tcss": [float(x) for x in sc.tcss], "status": list(sc.status)}}
        return self._obs.copy(), -value, True, False, info


def task_vector_env(num_envs: int = 1, task_id: str = "", **kwargs):
    """The native vector env (:class:`crash_env.vector.TrainCrashVectorEnv`) with a task's
    arguments (``gym.make_vec(id, num_envs=n, vectorization_mode="vector_entry_point")``); only
    ``threads`` may be given besides."""
    from .vector import TrainCrashVectorEnv

    if task(task_id).robust:
        raise ConfigError([f"task = {task_id!r}: a robust task has no native vector env (a step is a whole "
                           "sample's batch already); use gym.make_vec(id, num_envs=n) with the sync or async "
                           "vectorization_mode"], f"{task_id} arguments")
    bad = [k for k in kwargs if k != "threads"]
    if bad:
        raise ConfigError([f"{k} = {kwargs[k]!r}: a task fixes its arguments (only 'threads' may be given)"
                           for k in bad], f"{task_id} arguments")
    return TrainCrashVectorEnv(num_envs, **task(task_id).env_kwargs(), **kwargs)

