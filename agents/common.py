"""What the equal-budget comparison (``agents.evaluate``) and the reference scores
(``agents.reference``) share: one Optuna search run in memory, and the statistics over seeds
by which two methods are compared."""

from __future__ import annotations

import statistics

from crash_env.benchmark import FAILURE_TCSS

from . import optuna_search


def run_optuna(method: str, budget: int, seed: int, env_kw: dict, *, with_designs: bool = False,
               times: list | None = None, two_objective: bool = False):
    """TCSS of each trial in order (``with_designs``: and the trials' designs) of an in-memory
    Optuna study of ``budget`` trials with the sampler ``method`` (``optuna_search.make_sampler``,
    ``n_startup_trials = min(10, max(1, budget // 4))``) on ``env_kw``'s config and space; a
    failed run counts as ``env_kw["failure_tcss"]``. ``times``: filled with each trial's wall time
    since the study started [s] (sampler included); ``two_objective``: the values are (TCSS,
    lead-car 30 ms acceleration) pairs and the sampler is multi-objective."""
    import time

    import optuna

    import crash_env
    from crash_env.config import resolve_config

    optuna.logging.set_verbosity(optuna.logging.WARNING)
    space = crash_env.design_space(env_kw.get("space", "table4"))
    base = resolve_config(env_kw.get("config", "paper"), env_kw.get("overrides"))
    n_startup = min(10, max(1, budget // 4))
    study = optuna.create_study(sampler=optuna_search.make_sampler(method, seed, n_startup=n_startup),
                                directions=["minimize", "minimize"] if two_objective else None)
    objective = optuna_search.make_objective(space, base, failure_tcss=env_kw.get("failure_tcss", FAILURE_TCSS),
                                             two_objective=two_objective)
    t0 = time.perf_counter()
    callbacks = [lambda _study, _trial: times.append(time.perf_counter() - t0)] if times is not None else None
    study.optimize(objective, n_trials=budget, callbacks=callbacks)
    trials = sorted(study.trials, key=lambda t: t.number)
    values = [tuple(t.values) if two_objective else t.value for t in trials]
    return (values, [t.user_attrs["design"] for t in trials]) if with_designs else values


def run_optuna_task(method: str, budget: int, seed: int, task_id: str, *, times: list | None = None) -> list[float]:
    """The task values of each trial in order of an in-memory Optuna study of ``budget`` trials on
    a versioned task (``optuna_search.make_task_objective``: each design scored by
    ``crash_env.tasks.Task.evaluate``, a robust task's over its whole sample), the sampler and
    ``n_startup_trials`` as :func:`run_optuna`'s; ``times`` as there."""
    import time

    import optuna

    import crash_env

    optuna.logging.set_verbosity(optuna.logging.WARNING)
    t = crash_env.task(task_id)
    n_startup = min(10, max(1, budget // 4))
    study = optuna.create_study(sampler=optuna_search.make_sampler(method, seed, n_startup=n_startup))
    t0 = time.perf_counter()
    callbacks = [lambda _study, _trial: times.append(time.perf_counter() - t0)] if times is not None else None
    study.optimize(optuna_search.make_task_objective(t), n_trials=budget, callbacks=callbacks)
    return [tr.value for tr in sorted(study.trials, key=lambda tr: tr.number)]


def seed_stats(finals: list[float]) -> dict:
    """Median, mean, standard deviation (0 for one seed), best and worst of the final best TCSS
    per seed."""
    return {"final": finals, "median": statistics.median(finals), "mean": statistics.fmean(finals),
            "std": statistics.stdev(finals) if len(finals) > 1 else 0.0, "best": min(finals), "worst": max(finals)}


def separation(random: dict, other: dict) -> dict:
    """Gap of the means (random - other: > 0 when the other method finds lower TCSS) against the
    seed spread (the larger standard deviation over seeds); ``separate``: gap > spread."""
    gap = random["mean"] - other["mean"]
    spread = max(random["std"], other["std"])
    return {"gap": gap, "spread": spread, "separate": bool(gap > spread),
            "ranges_disjoint": bool(other["worst"] < random["best"])}
