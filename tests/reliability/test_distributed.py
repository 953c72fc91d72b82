"""Distributed search (issue 9, part 4): one Optuna study, several worker processes of
``python -m agents.optuna_search`` on a real PostgreSQL server (started by .ci/run on loopback,
URL in CRASH_ENV_TEST_POSTGRES_URL); one worker is killed (SIGKILL) in the middle of a trial. The
heartbeat marks that trial FAIL, RetryHeartbeatStaleTrialCallback queues the same design again,
another worker runs it, and the study ends with exactly the requested number of COMPLETE trials:
none lost, none duplicated. The embedded default storage (SQLite) resumes after a killed run.

The kill is made certain to land inside a trial: the worker running a trial (``user_attrs
["worker"]``) is first stopped (SIGSTOP), the trial is re-read from the storage, and only if it
is still RUNNING is the worker killed (else it is resumed and another trial is tried).
"""

from __future__ import annotations

import collections
import csv
import os
import signal
import subprocess
import sys
import time
import uuid
from pathlib import Path

import pytest

pytestmark = pytest.mark.filterwarnings("ignore::optuna.exceptions.ExperimentalWarning")

from reliability_helpers import ROOT, TINY_SETS

URL = os.environ.get("CRASH_ENV_TEST_POSTGRES_URL")
N_TRIALS = 16


def _agent(*args: str) -> list[str]:
    return [sys.executable, "-m", "agents.optuna_search", "--sampler", "random", "--space", "table4", "--heartbeat",
            "1", "--no-plots", *TINY_SETS, *args]


def _kill_one_mid_trial(url: str, study_name: str, procs, n_params: int = 3,
                        timeout: float = 120.0) -> tuple[int, int]:
    """SIGKILL a worker while it simulates a trial's design (all ``n_params`` drawn, no value
    yet); return (trial number, pid)."""
    import optuna
    from optuna.trial import TrialState

    optuna.logging.set_verbosity(optuna.logging.WARNING)
    deadline = time.monotonic() + timeout
    storage = None
    while time.monotonic() < deadline:
        assert all(p.poll() is None for p in procs), "the search ended before a worker could be killed"
        try:
            storage = storage or optuna.storages.RDBStorage(url)
            study_id = storage.get_study_id_from_name(study_name)
            running = storage.get_all_trials(study_id, deepcopy=False, states=(TrialState.RUNNING,))
        except Exception:  # study not created yet, or SQLite busy
            time.sleep(0.05)
            continue
        for t in running:
            if "worker" not in t.user_attrs or len(t.params) < n_params:
                continue  # not yet simulating: its design is not drawn yet
            pid = int(t.user_attrs["worker"].rsplit(":", 1)[1])
            os.kill(pid, signal.SIGSTOP)
            if storage.get_trial(t._trial_id).state == TrialState.RUNNING:
                os.kill(pid, signal.SIGKILL)
                return t.number, pid
            os.kill(pid, signal.SIGCONT)
        time.sleep(0.01)
    raise AssertionError("no running trial found to kill")


def _check_exact(url: str, study_name: str, n: int, killed: int, out: Path) -> dict:
    """Exactly n COMPLETE trials, the killed one FAIL and retried once, nothing left running."""
    import optuna
    from optuna.storages import RetryHeartbeatStaleTrialCallback
    from optuna.trial import TrialState

    study = optuna.load_study(study_name=study_name, storage=url)
    trials = study.get_trials(deepcopy=False)
    states = collections.Counter(t.state.name for t in trials)
    by_number = {t.number: t for t in trials}
    complete = [t for t in trials if t.state == TrialState.COMPLETE]
    assert len(complete) == n, states
    assert not [t for t in trials if t.state in (TrialState.RUNNING, TrialState.WAITING)], states
    assert by_number[killed].state == TrialState.FAIL
    assert [t.number for t in trials if t.state == TrialState.FAIL] == [killed]  # only the killed one failed
    retries = [t for t in trials if RetryHeartbeatStaleTrialCallback.retried_trial_number(t) == killed]
    assert len(retries) == 1 and retries[0].state == TrialState.COMPLETE, [(t.number, t.state) for t in retries]
    assert retries[0].params == by_number[killed].params  # the same design, run again
    # none duplicated: every COMPLETE trial is a different logical trial (a retry stands for its original)
    origins = [RetryHeartbeatStaleTrialCallback.retried_trial_number(t) or t.number for t in complete]
    assert len(set(origins)) == n
    assert all("skipped" in t.user_attrs for t in trials if t.state == TrialState.PRUNED)
    assert all(t.user_attrs["status"] in ("end_time", "collision_over") for t in complete)
    with open(out / "trials.csv", newline="", encoding="utf-8") as fh:
        rows = list(csv.DictReader(fh))
    assert sum(r["state"] == "COMPLETE" for r in rows) == n and len(rows) == len(trials)
    assert [r["retry_of"] for r in rows if r["number"] == str(retries[0].number)] == [str(killed)]
    lost = sum(1 for t in trials if t.state == TrialState.FAIL) - len(retries)
    summary = {"trials": len(trials), "states": dict(states), "killed": killed, "retry": retries[0].number,
               "lost": lost, "duplicated": len(origins) - len(set(origins))}
    print(f"\n{study_name}: {summary}")
    return summary


@pytest.mark.slow
@pytest.mark.skipif(not URL and not os.environ.get("CI"),
                    reason="CRASH_ENV_TEST_POSTGRES_URL is unset: no PostgreSQL server here (.ci/run starts one)")
def test_postgres_killed_worker_is_failed_by_heartbeat_retried_and_nothing_lost(tmp_path):
    assert URL, "CI must run the PostgreSQL tests: .ci/run exports CRASH_ENV_TEST_POSTGRES_URL"
    name = f"kill-{uuid.uuid4().hex[:10]}"
    out = tmp_path / "out"
    t0 = time.monotonic()
    proc = subprocess.Popen(_agent("--n-trials", str(N_TRIALS), "--n-workers", "3", "--storage", URL,
                                   "--study-name", name, "--out", str(out)),
                            cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        killed, pid = _kill_one_mid_trial(URL, name, [proc])
        stdout, stderr = proc.communicate(timeout=240)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 0, stderr[-3000:]
    assert "1 worker(s) exited with [-9]" in stderr
    summary = _check_exact(URL, name, N_TRIALS, killed, out)
    assert summary["lost"] == 0 and summary["duplicated"] == 0
    print(f"postgres run with a killed worker: {time.monotonic() - t0:.1f} s")


@pytest.mark.slow
def test_sqlite_default_storage_resumes_after_a_killed_run(tmp_path):
    out = tmp_path / "out"
    n = 6
    url = f"sqlite:///{(out / 'study.db').as_posix()}"  # the script's default storage
    cmd = _agent("--n-trials", str(n), "--out", str(out))
    proc = subprocess.Popen(cmd, cwd=ROOT, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    try:
        killed, pid = _kill_one_mid_trial(url, "random-table4", [proc])
        assert pid == proc.pid  # one worker: the main process
        proc.wait(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == -signal.SIGKILL
    assert not (out / "trials.csv").exists() and not list(out.glob(".*.tmp"))  # no half-written output
    again = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, timeout=240)  # the same command
    assert again.returncode == 0, again.stderr[-3000:]
    summary = _check_exact(url, "random-table4", n, killed, out)
    assert summary["lost"] == 0 and summary["duplicated"] == 0
