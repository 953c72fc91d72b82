"""Read-only installs: the package imports and simulates when nothing beside
its sources can be written (no ``__pycache__``, no user cache folder), with Numba's compiled
cache in NUMBA_CACHE_DIR when set, else in the fallback under the temporary folder
(``crash_env.core`` settles it at import; see its docstring).

The package is copied into a temporary folder whose every ``__pycache__`` is a plain file, so
no cache folder can be made there, whoever runs the test (root ignores permission bits, so a
chmod would not make the folder unwritable in CI); HOME and XDG_CACHE_HOME point below a plain
file too. A fresh interpreter then imports the copy: without the fallback Numba refuses to
decorate the kernels ("cannot cache function ...: no locator available").
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys

import pytest

from reliability_helpers import ROOT, TINY

pytestmark = pytest.mark.own_kernels

CHILD = r"""
import json, os, sys
sys.path.insert(0, sys.argv[1])
import crash_env
assert crash_env.__file__.startswith(sys.argv[1]), crash_env.__file__
from crash_env.core import numba_cache_dir
import crash_env.simulation, crash_env.env  # decorates every kernel (cache=True)
out = {"fallback": numba_cache_dir()}
if sys.argv[2] == "compile":
    import numpy as np
    from crash_env.core._jit import is_compiled
    from crash_env.core.window import max_window_mean
    values = np.sin(np.linspace(0.0, 3.0, 200))
    out.update(compiled=is_compiled(max_window_mean), value=float(max_window_mean(values, 30, 1e-3)))
if sys.argv[2] == "simulate":
    r = crash_env.simulate(sys.argv[3], {"scenario.end_time": 0.02})  # configs/tiny.yaml, shortened
    out.update(status=r.status, tcss=r.tcss)
print(json.dumps(out))
"""


@pytest.fixture(scope="module")
def readonly_copy(tmp_path_factory):
    base = tmp_path_factory.mktemp("readonly")
    site = base / "site"
    shutil.copytree(ROOT / "src" / "crash_env", site / "crash_env",
                    ignore=shutil.ignore_patterns("__pycache__", "*.pyc", "*.nbi", "*.nbc"))
    for folder in [site, *[p for p in site.rglob("*") if p.is_dir()]]:
        (folder / "__pycache__").write_bytes(b"")  # a file: no cache folder can be made here
    blocker = base / "no-home"
    blocker.write_bytes(b"")
    tmp = base / "tmp"
    tmp.mkdir()
    for p in [site, *site.rglob("*")]:
        p.chmod(0o555 if p.is_dir() else 0o444)
    yield site, blocker, tmp
    for p in [site, *site.rglob("*")]:
        p.chmod(0o755 if p.is_dir() else 0o644)


def _run(site, blocker, tmp, mode, **env):
    clean = {k: v for k, v in os.environ.items() if not k.startswith("NUMBA_")}
    clean.update(HOME=str(blocker), XDG_CACHE_HOME=str(blocker / "cache"), TMPDIR=str(tmp), PYTHONPATH="",
                 PYTHONDONTWRITEBYTECODE="1", **env)
    return subprocess.run([sys.executable, "-c", CHILD, str(site), mode, str(TINY)], capture_output=True,
                          text=True, env=clean, timeout=600, cwd=tmp)


def _snapshot(site):
    return sorted((str(p.relative_to(site)), p.stat().st_size) for p in site.rglob("*"))


def test_readonly_install_falls_back_to_a_temporary_numba_cache(readonly_copy):
    site, blocker, tmp = readonly_copy
    before = _snapshot(site)
    out = _run(site, blocker, tmp, "import")
    assert out.returncode == 0, out.stderr[-3000:]
    assert f'"fallback": "{tmp}' in out.stdout
    assert _snapshot(site) == before  # nothing written into the install


@pytest.mark.slow
def test_readonly_install_compiles_into_numba_cache_dir_and_simulates(readonly_copy):
    """NUMBA_CACHE_DIR, when set, is where a compiled kernel goes, and a collision runs from the
    read-only copy. One kernel shows where the cache goes as well as all of them would (a full
    compile of a second copy would cost a minute of the suite); the collision runs with the copy's
    core interpreted (CRASH_ENV_INTERPRET=1): the same sources, nothing compiled or written."""
    import numpy as np

    site, blocker, tmp = readonly_copy
    cache = tmp / "numba-cache"
    before = _snapshot(site)
    out = _run(site, blocker, tmp, "compile", NUMBA_CACHE_DIR=str(cache))
    assert out.returncode == 0, out.stderr[-3000:]
    res = json.loads(out.stdout.strip().splitlines()[-1])
    values = np.sin(np.linspace(0.0, 3.0, 200))
    assert res["fallback"] is None and res["compiled"]
    assert res["value"] == pytest.approx(np.abs(values[30:] - values[:-30]).max() / (30 * 1e-3), rel=1e-12)
    assert any(cache.rglob("*.nbi")) and any(cache.rglob("*.nbc"))
    out = _run(site, blocker, tmp, "simulate", NUMBA_CACHE_DIR=str(cache), CRASH_ENV_INTERPRET="1")
    assert out.returncode == 0, out.stderr[-3000:]
    assert '"status": "end_time"' in out.stdout
    assert _snapshot(site) == before
