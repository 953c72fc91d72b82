"""crash_env.core._jit: every kernel of the core goes through its decorator, and with
CRASH_ENV_INTERPRET set the kernels are the plain Python functions, computing the same numbers."""

from __future__ import annotations

import importlib
import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
from numba.core.caching import NullCache

from crash_env.core import _jit
from crash_env.core import devices as cd

CORE = Path(cd.__file__).parent
MODULES = sorted(p.stem for p in CORE.glob("*.py") if p.stem not in ("__init__", "_jit"))

_PROBE = """
import json, sys
import numpy as np
from crash_env.core import _jit, devices as cd
p = np.zeros(cd.COUPLER_NPARAM)
p[cd.CP_KB], p[cd.CP_SB], p[cd.CP_R], p[cd.CP_FCT], p[cd.CP_SCT] = 5e6, 0.1, 0.2, 1e6, 0.4
p[cd.CP_KT], p[cd.CP_KR], p[cd.CP_FOV] = 2e7, 1e9, 2e6
cd.coupler_derive(p)
s = np.zeros(cd.COUPLER_NSTATE)
forces = [cd.coupler_force(p, cd.empty_table(), 0, cd.empty_table(), 0, s, x) for x in np.linspace(0.0, 0.6, 61)]
print(json.dumps({"interpret": _jit.INTERPRET, "compiled": _jit.is_compiled(cd.coupler_force), "forces": forces}))
"""


def _probe(**env) -> dict:
    out = subprocess.run([sys.executable, "-c", _PROBE], env={**os.environ, **env}, capture_output=True,
                         text=True, check=True)
    return json.loads(out.stdout)


def test_every_kernel_goes_through_the_one_decorator():
    """No core source calls numba.njit itself, and every public function that is compiled at all
    is a dispatcher made by _jit.jit (compiled unless interpreted)."""
    for name in MODULES:
        text = (CORE / f"{name}.py").read_text()
        assert "njit" not in text and "numba.jit" not in text, name
    assert not _jit.INTERPRET
    kernels = [obj for name in MODULES for obj in vars(importlib.import_module(f"crash_env.core.{name}")).values()
               if _jit.is_compiled(obj)]
    assert len(kernels) > 60
    assert not any(isinstance(k._cache, NullCache) for k in kernels)  # cache=True: an on-disk cache
    assert not any(k.targetoptions.get("fastmath") for k in kernels)


def test_interpreted_switch_runs_the_same_law_as_python():
    compiled = _probe(CRASH_ENV_INTERPRET="0")
    interpreted = _probe(CRASH_ENV_INTERPRET="1")
    assert compiled["compiled"] and not compiled["interpret"]
    assert interpreted["interpret"] and not interpreted["compiled"]
    forces = interpreted["forces"]
    assert max(forces) == 1e6 and forces[-1] == 0.0  # through buffer and tube to shear-off
    np.testing.assert_array_equal(interpreted["forces"], compiled["forces"])
