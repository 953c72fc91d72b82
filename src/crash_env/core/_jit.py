"""The one compile decorator of the core and its settings.

Every kernel of ``crash_env.core`` is decorated with :func:`jit`: Numba's ``njit`` with the
compiled code cached on disk (``cache=True``) and without ``fastmath``: the failure checks test for
NaN and infinity (``math.isfinite``), and reassociated sums would change results bit for bit
from one compiler to the next.

``inline=True`` inlines the kernel into each compiled caller at Numba's IR level
(``inline="always"``): no dispatcher of its own is compiled for it (once per signature, and once
per literal value of a constant argument) and linked into its callers; its body is typed anew in
every caller instead. For small helpers called from a few places.

The interpreted switch: with the environment variable ``CRASH_ENV_INTERPRET`` set to anything
but ``""`` or ``"0"`` when this module is imported, :func:`jit` returns the plain Python function
and nothing is compiled (``INTERPRET`` is True). The plain-NumPy reference step
(benchmarks/numpy_step.py) loads a copy of the core that way, so that its device laws are the
same source run by the interpreter; a debugger or ``coverage`` sees the kernels as Python too.
"""

from __future__ import annotations

import os

import numba
from numba.core.registry import CPUDispatcher

#: the kernels are plain Python functions (``CRASH_ENV_INTERPRET`` set at import)
INTERPRET = os.environ.get("CRASH_ENV_INTERPRET", "") not in ("", "0")

#: Numba options every kernel is compiled with
OPTIONS = {"cache": True}


def jit(fn=None, *, inline: bool = False, **options):
    """Compile ``fn`` with Numba (``@jit`` or ``@jit(inline=True, nogil=True, ...)``): the
    :data:`OPTIONS`, ``inline="always"`` when ``inline``, and any other Numba option given
    (``nogil``, ``parallel``, ``error_model``). The plain function when :data:`INTERPRET`."""

    def decorate(f):
        if INTERPRET:
            return f
        return numba.njit(**OPTIONS, inline="always" if inline else "never", **options)(f)

    return decorate if fn is None else decorate(fn)


def is_compiled(obj) -> bool:
    """Whether ``obj`` is a compiled kernel (a Numba dispatcher), not a plain function."""
    return isinstance(obj, CPUDispatcher)
