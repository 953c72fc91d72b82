"""Shared fixtures (the paper config is loaded once per test session) and the session's one
compile of the kernels.

Before the tests, the session compiles the tree's kernels (on a cold cache, about 45 s of one
core) or loads them from Numba's cache, once: in the test process, or under pytest-xdist in a
process the controller starts beside the workers. A worker holds each test back until that
process is done, so the workers and the subprocesses the tests start (agent scripts, a second
interpreter) load the cache instead of each compiling the same kernels at the same time. Tests
marked ``own_kernels`` compile their own copy of the package (an install elsewhere); they run
first and do not wait, so that their compiles overlap the session's. Tests marked ``no_kernels``
call no compiled kernel (contact geometry, statistics, Optuna alone, the report); they run next
and do not wait either, so that the cores the session's compile leaves free do their work
instead of idling (a test so marked that did call a kernel would compile it itself: slower,
not wrong)."""

from __future__ import annotations

import inspect
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PAPER = ROOT / "configs" / "paper.yaml"
#: the smallest meaningful scenario (one cab car per trainset, 0.1 s), shipped as a named config
TINY = ROOT / "configs" / "tiny.yaml"

_WARM_UP = pytest.StashKey[tuple]()
#: environment variable naming the file that exists once the session's kernels are compiled
READY = "CRASH_ENV_TESTS_KERNELS_READY"


def warm_up(config_path) -> None:
    """Compile (or load) the kernels of a run (a batch runs the same on its threads)."""
    import crash_env
    from crash_env.simulation import simulate

    simulate(crash_env.load_config(config_path, {"scenario.end_time": 0.002}))


#: warm_up in another interpreter; it writes the file argv[2] when done, whether or not it failed
WARM_UP = (f"import sys\n{inspect.getsource(warm_up)}\n"
           "try:\n    warm_up(sys.argv[1])\nfinally:\n    open(sys.argv[2], 'w').close()\n")


def pytest_configure(config):
    config.addinivalue_line("markers", "no_kernels: calls no compiled kernel (runs after the own_kernels tests, "
                                       "beside the session's compile)")


@pytest.hookimpl(tryfirst=True)
def pytest_sessionstart(session):
    config = session.config
    if hasattr(config, "workerinput") or config.option.collectonly:
        return  # an xdist worker waits for its controller's process (pytest_runtest_setup)
    if not getattr(config.option, "numprocesses", None):
        try:
            warm_up(TINY)  # one process: here
        except Exception:
            pass  # the tests that simulate report it
        return
    folder = Path(tempfile.mkdtemp(prefix="crash-env-kernels-"))
    ready = folder / "ready"
    os.environ[READY] = str(ready)  # before the workers start: they inherit it
    config.stash[_WARM_UP] = (subprocess.Popen([sys.executable, "-c", WARM_UP, str(TINY), str(ready)]), folder)


def pytest_sessionfinish(session):
    proc, folder = session.config.stash.get(_WARM_UP, (None, None))
    if proc is not None:
        proc.wait()
        shutil.rmtree(folder, ignore_errors=True)
        os.environ.pop(READY, None)


def _waits(item) -> bool:
    """Whether the test waits for the session's compile (see the module's docstring)."""
    return not (item.get_closest_marker("own_kernels") or item.get_closest_marker("no_kernels"))


def _module_seconds() -> dict[str, float]:
    """Seconds per test file in the last recorded run of the suite (docs/validation/checks.json,
    ``crash-env validate --checks``); empty without that record."""
    import json

    try:
        tests = json.loads((ROOT / "docs" / "validation" / "checks.json").read_text(encoding="utf-8"))["tests"]
    except (OSError, ValueError, KeyError, TypeError):
        return {}
    out: dict[str, float] = {}
    for nodeid, t in tests.items():
        path = nodeid.split("::")[0]
        out[path] = out.get(path, 0.0) + float(t.get("duration_s", 0.0) or 0.0)
    return out


def pytest_collection_modifyitems(items):
    # in each group the costliest files first (longest processing time first: the workers finish
    # together instead of one running a long file while the other idles); stable, so a file's
    # tests stay together and in their order, and its module fixtures are built once per worker
    seconds = _module_seconds()
    group = lambda item: 0 if item.get_closest_marker("own_kernels") else 2 if _waits(item) else 1  # noqa: E731
    items.sort(key=lambda item: (group(item), -seconds.get(item.nodeid.split("::")[0], 0.0)))


_ready = False


@pytest.hookimpl(tryfirst=True)
def pytest_runtest_setup(item):
    global _ready
    flag = os.environ.get(READY)
    if _ready or not flag or not _waits(item):
        return
    deadline = time.monotonic() + 1200.0  # past it the test goes on and compiles what it needs
    while not os.path.exists(flag) and time.monotonic() < deadline:
        time.sleep(0.1)
    _ready = True


@pytest.fixture(scope="session")
def paper_config():
    import crash_env

    return crash_env.load_config(PAPER)


@pytest.fixture(scope="session")
def paper_path() -> Path:
    return PAPER
