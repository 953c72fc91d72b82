"""Read-only installs (issue 9, part 6): the package imports and simulates when nothing beside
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
def test_readonly_install_simulates_with_numba_cache_dir(readonly_copy):
    """NUMBA_CACHE_DIR, when set, is where the compiled kernels go (a full simulation compiles
    them all: ~25 s, the one cold compile of the test run)."""
    site, blocker, tmp = readonly_copy
    cache = tmp / "numba-cache"
    before = _snapshot(site)
    out = _run(site, blocker, tmp, "simulate", NUMBA_CACHE_DIR=str(cache))
    assert out.returncode == 0, out.stderr[-3000:]
    assert '"fallback": null' in out.stdout and '"status": "end_time"' in out.stdout
    assert any(cache.rglob("*.nbi")) and any(cache.rglob("*.nbc"))
    assert _snapshot(site) == before
