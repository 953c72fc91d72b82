"""How a study runs: an Optuna work queue of fixed cases (:func:`run_study`).

Every case is a fixed set of config overrides (:mod:`crash_env.studies.cases`). The record is
an Optuna study (default: the journal file ``<out>/studies.journal``, safe for concurrent local
workers; ``--storage`` takes any Optuna RDB URL or ``journal:PATH``, as the Optuna baselines do)
named ``<study>-<hash>`` after the base config and the case list
(:func:`~crash_env.studies.rows.study_key`). Missing cases are enqueued as fixed trials (param
``case``); each worker (local processes, or the same command on other machines against a shared
storage) pulls the next waiting trial, simulates it and stores the CSV row in the trial's user
attributes. A case is done once its trial is COMPLETE (a simulation that fails, e.g. diverges, is
a done case with its status and no TCSS); cases already in ``<out>/<study>.csv`` with the same
config hash and model fingerprint count as done too, so neither a rerun nor a copy of the CSV
recomputes anything. RDB storages get a heartbeat: a killed worker's case is queued again; on any
storage a case still RUNNING after ``stale_after`` (15 min) when a run starts is queued again.
Two workers that run the same case (SQLite under concurrent writers, or two runs that enqueue
it at once) cost time, not correctness: the first result is kept; a worker whose trial was ended
elsewhere (by the other worker, or failed as stale while it still ran) has its result refused by
the storage and pulls the next case. The CSV (one row per case and mode, in case order) and the
figure are written atomically from the storage at the end. The queue goes through Optuna's public
API (``enqueue_trial``, ``optimize``, ``tell``, ``get_trials``). Optuna storages:
:mod:`crash_env.storage`.
"""

from __future__ import annotations

import multiprocessing as mp
import os
import sys
from pathlib import Path
from typing import Any, Sequence

from ..metrics import FAILURE_TCSS
from ..storage import open_storage
from .cases import Case, StudyError, study_cases, study_names
from .figures import plot_study
from .rows import case_row, config_hash, read_csv, rows_done, study_key, write_csv

__all__ = ["run_study"]


def _case_param(trial) -> str | None:
    return trial.user_attrs.get("case")


def _worker(storage_url: str, study_name: str, base_raw: dict, cases: list[Case], cfg_hash: str,
            threads: int | None, progress: bool) -> int:
    """Pull waiting cases from the study until none is left; return how many were simulated.

    The cases run through ``study.optimize``: on an RDB storage it beats the heartbeat of the
    running trial and fails the stale trials of killed workers before each trial (the storage's
    retry callback queues their cases again), which an ask-and-tell loop would not do."""
    if threads is not None:
        os.environ["NUMBA_NUM_THREADS"] = str(threads)  # before numba is imported (spawned process)
    import optuna
    from optuna.exceptions import UpdateFinishedTrialError
    from optuna.trial import TrialState

    from ..config import load_config
    from ..simulation import simulate

    optuna.logging.set_verbosity(optuna.logging.WARNING)
    by_key = {c.key: c for c in cases}
    base = load_config(base_raw)
    study = optuna.load_study(study_name=study_name, storage=open_storage(storage_url))
    keys = [c.key for c in cases]
    done = 0
    running: list[int] = []  # the number of the trial this worker runs, until its end is stored

    def objective(trial):
        nonlocal done
        running[:] = [trial.number]
        key = _case_param(trial)
        if key is None:  # the queue emptied between the check and the ask (another worker)
            raise optuna.TrialPruned("no waiting case")
        trial.suggest_categorical("case", keys)
        finished = [t for t in study.get_trials(deepcopy=False, states=(TrialState.COMPLETE,))
                    if _case_param(t) == key]
        if finished:  # enqueued twice (two machines at once): already done elsewhere
            raise optuna.TrialPruned("case already complete")
        case = by_key[key]
        cfg = load_config(base, case.overrides)
        result = simulate(cfg)
        row = case_row(case, result, base.name, cfg_hash,
                       overload_force=cfg.devices.intermediate_coupler.shear_force)
        trial.set_user_attr("row", row)
        trial.set_user_attr("status", result.status)
        done += 1
        if progress and not sys.stderr.isatty():  # on a terminal the bar (StudyProgress) shows it
            t = "" if result.tcss is None else f"TCSS {result.tcss:.3f}"
            print(f"  {key}: {result.status} {t} ({result.wall_time:.1f} s)", file=sys.stderr, flush=True)
        return float(result.tcss) if result.tcss is not None else FAILURE_TCSS

    def after_trial(study_, trial_):  # called once the trial's end is stored
        running.clear()
        if not study_.get_trials(deepcopy=False, states=(TrialState.WAITING,)):
            study_.stop()

    while study.get_trials(deepcopy=False, states=(TrialState.WAITING,)):
        try:
            study.optimize(objective, callbacks=[after_trial], gc_after_trial=False, catch=(Exception,))
        except (ValueError, UpdateFinishedTrialError):
            # the storage refused to end the trial: it was ended elsewhere while this worker ran
            # it (by a worker that took the same trial, SQLite under concurrent writers; failed
            # as stale by another run or by the heartbeat, which queue the case again); pull the
            # next case
            if not (running and _finished(study, running[0])):
                raise
            running.clear()
    return done


def _finished(study, number: int) -> bool:
    """Whether the storage holds trial ``number`` of ``study`` as finished."""
    trial = next((t for t in study.get_trials(deepcopy=False) if t.number == number), None)
    return trial is not None and trial.state.is_finished()


def _fail_stale(study, trials, stale_after: float) -> None:
    """Fail the cases RUNNING for longer than ``stale_after`` seconds (a killed worker's;
    storages without heartbeat keep them RUNNING), so that they are queued again."""
    from datetime import datetime, timezone

    from optuna.exceptions import UpdateFinishedTrialError
    from optuna.trial import TrialState

    now = datetime.now(tz=timezone.utc)
    for t in trials:
        if t.state != TrialState.RUNNING or t.datetime_start is None:
            continue
        start = t.datetime_start if t.datetime_start.tzinfo else t.datetime_start.astimezone(timezone.utc)
        if (now - start).total_seconds() > stale_after:
            try:  # told by its number, as its worker would have; left alone if it ended meanwhile
                study.tell(t.number, state=TrialState.FAIL, skip_if_finished=True)
            except UpdateFinishedTrialError:  # ended between the check and the write
                pass


def run_study(name: str, config="paper", *, out: str | os.PathLike = "runs/studies", workers: int = 1,
              storage: str | None = None, modes: Sequence[str] | None = None, overrides=None,
              plots: bool = True, progress: bool = True, stale_after: float = 900.0) -> dict[str, Any]:
    """Run (or resume) one study or ``all``; write ``<out>/<study>.csv`` and ``<out>/<study>.png``.

    ``storage``: Optuna storage URL (default ``journal:<out>/studies.journal``). ``stale_after``:
    a case RUNNING for longer than this [s] when a run starts is taken for a killed worker's
    and queued again (a paper case takes well under a minute).

    Returns ``{study: {"cases", "computed", "reused", "failed", "csv", "figure"}}``. Bad input
    (study name, modes, config, a case's overrides) raises before anything runs.
    """
    import optuna
    from optuna.trial import TrialState

    from ..config import resolve_config
    from ..config import load_config

    if not isinstance(workers, int) or workers < 1:
        raise StudyError(f"workers = {workers!r}: must be an integer >= 1")
    if plots:
        from ..plots import require_matplotlib

        require_matplotlib("run_study(plots=True) (crash-env study without --no-plots)")
    names = study_names(name)
    base = resolve_config(config, overrides)
    cfg_hash = config_hash(base)
    out = Path(out)
    storage = storage or f"journal:{(out / 'studies.journal').as_posix()}"
    plan = []
    for n in names:
        cases = study_cases(n, base, modes)
        for c in cases:  # every case's config is valid before anything runs
            load_config(base, c.overrides)
        plan.append((n, cases))
    out.mkdir(parents=True, exist_ok=True)
    optuna.logging.set_verbosity(optuna.logging.WARNING)
    summary: dict[str, Any] = {}
    for n, cases in plan:
        csv_path = out / f"{n}.csv"
        reused = rows_done(csv_path, cases, cfg_hash)
        skey = study_key(n, cfg_hash, cases)
        st = open_storage(storage)
        study = optuna.create_study(study_name=skey, storage=st, direction="minimize", load_if_exists=True)
        study.set_user_attr("crash_env_study", n)
        study.set_user_attr("config", base.name)
        study.set_user_attr("config_hash", cfg_hash)
        trials = study.get_trials(deepcopy=False)
        _fail_stale(study, trials, stale_after)
        trials = study.get_trials(deepcopy=False)
        present = {_case_param(t) for t in trials
                   if t.state in (TrialState.COMPLETE, TrialState.WAITING, TrialState.RUNNING)}
        todo = [c for c in cases if c.key not in reused and c.key not in present]
        for c in todo:
            study.enqueue_trial({"case": c.key}, user_attrs={"case": c.key})
        waiting = len(study.get_trials(deepcopy=False, states=(TrialState.WAITING,)))
        if progress:
            print(f"study {n}: {len(cases)} cases, {len(reused)} from {csv_path.name}, "
                  f"{len(cases) - len(reused) - waiting} already in the storage, {waiting} to run "
                  f"({workers} worker{'s' if workers > 1 else ''})", file=sys.stderr, flush=True)
        computed = 0
        if waiting:
            from ..progress import StudyProgress

            args = (storage, skey, base.model_dump(mode="python"), cases, cfg_hash)
            with StudyProgress(storage, skey, len(cases) - len(reused), f"study {n}", enabled=progress):
                if workers == 1:
                    computed = _worker(*args, None, progress)
                else:
                    threads = max(1, (os.cpu_count() or 1) // workers)
                    ctx = mp.get_context("spawn")  # no fork after a Numba thread pool exists
                    with ctx.Pool(workers) as pool:
                        computed = sum(pool.starmap(_worker, [args + (threads, progress)] * workers))
        study = optuna.load_study(study_name=skey, storage=open_storage(storage))
        rows = dict(reused)
        for t in study.get_trials(deepcopy=False, states=(TrialState.COMPLETE,)):
            key = _case_param(t)
            if key is not None and "row" in t.user_attrs and key not in rows:
                rows[key] = t.user_attrs["row"]
        ordered = [rows[c.key] for c in cases if c.key in rows]
        write_csv(csv_path, ordered)
        missing = [c.key for c in cases if c.key not in rows]
        entry = {"cases": len(cases), "computed": computed, "reused": len(cases) - computed - len(missing),
                 "failed": sum(1 for r in ordered if r.get("tcss") in (None, "")), "missing": missing,
                 "csv": str(csv_path), "storage": storage, "study_name": skey}
        if plots and ordered:
            entry["figure"] = str(plot_study(n, read_csv(csv_path), out / f"{n}.png"))
        summary[n] = entry
    return summary

