"""Caches of the packer: contact tables (in memory and on disk), track factorisations and
eigenvalue or static-approach results, keyed by the config values they depend on. Nothing here
changes a result: a cached value is the value the builder would return."""

from __future__ import annotations

import hashlib
import json
import os
import weakref
from pathlib import Path

import numpy as np

from ..files import atomic_write

__all__ = ["clear_caches", "cache_dir", "cached", "key", "profile_stamp", "tables_from_disk", "shared_array",
           "known_finite", "mark_finite", "TABLES", "TRACK", "EIG", "VEHICLES", "STATIC", "STEPS", "FIXED"]

CACHE_MAX = 256
TABLES: dict = {}
TRACK: dict = {}
EIG: dict = {}
VEHICLES: dict = {}
STATIC: dict = {}
STEPS: dict = {}  # stable steps by (omega, gamma, psi, phi): many per design, kept apart from EIG
FIXED: dict = {}  # the design-independent part of a pack (pack._FixedPart), ~0.3 MB each: limit FIXED_MAX
FIXED_MAX = 16
#: arrays handed out by shared_array, found finite when built: id -> array (weakly held)
_FINITE: "weakref.WeakValueDictionary[int, np.ndarray]" = weakref.WeakValueDictionary()


def clear_caches() -> None:
    """Forget the cached contact tables, track factorisations, eigenvalues, vehicle matrices,
    cars at rest, stable steps and design-independent pack parts."""
    for c in (TABLES, TRACK, EIG, VEHICLES, STATIC, STEPS, FIXED):
        c.clear()


def cached(cache: dict, key, build, limit: int = CACHE_MAX):
    """``cache[key]``, built by ``build()`` on a miss; the oldest entry goes beyond ``limit``."""
    if key not in cache:
        if len(cache) >= limit:
            cache.pop(next(iter(cache)))
        cache[key] = build()
    return cache[key]


def shared_array(cache: dict, key: str, build) -> np.ndarray:
    """A large packed array that every design with the same inputs shares: built once, then the
    same object each time (so a batch sees at a glance that its designs share it, and nothing is
    copied or re-checked per design). Nothing may write into it: a stage that needs a changed
    copy makes one first. Its finiteness is checked once, here (see known_finite)."""
    if key in cache:
        return cache[key]
    arr = np.ascontiguousarray(build())
    if np.issubdtype(arr.dtype, np.floating) and np.all(np.isfinite(arr)):
        _FINITE[id(arr)] = arr
    return cached(cache, key, lambda: arr)


def mark_finite(*arrays) -> tuple:
    """Check ``arrays`` once and remember the finite floating ones (as shared_array does), for a
    stage whose output later designs share; returns ``arrays``."""
    for arr in arrays:
        if isinstance(arr, np.ndarray) and np.issubdtype(arr.dtype, np.floating) and np.all(np.isfinite(arr)):
            _FINITE[id(arr)] = arr
    return arrays


def known_finite(arr) -> bool:
    """True for an array from shared_array that was finite when built (the object itself)."""
    return _FINITE.get(id(arr)) is arr


def key(*parts) -> str:
    return json.dumps(parts, sort_keys=True, default=str)


def profile_stamp(name: str):
    """A profile given as a file: its path, size and modification time (so an edit is seen)."""
    if os.path.isfile(name):
        st = os.stat(name)
        return [os.path.abspath(name), st.st_size, st.st_mtime_ns]
    return name


#: bump when the table layout or the contact geometry changes (invalidates the disk cache)
TABLE_FORMAT = 2  # 2: S1002CN = S1002, profile files oriented by shape


def cache_dir() -> Path | None:
    """Disk cache of contact tables: ``$CRASH_ENV_CACHE_DIR``, else ``~/.cache/crash_env``; None
    (no disk cache) when it cannot be created or written."""
    d = Path(os.environ.get("CRASH_ENV_CACHE_DIR") or Path.home() / ".cache" / "crash_env")
    try:
        d.mkdir(parents=True, exist_ok=True)
        if not os.access(d, os.W_OK):
            return None
    except OSError:
        return None
    return d


def tables_from_disk(key: str, build):
    """Contact tables through the disk cache (a new process skips the 1 s trace-line build)."""
    from .contact import ContactTables

    d = cache_dir()
    if d is None:
        return build()
    name = hashlib.sha256(f"{TABLE_FORMAT}|{key}".encode()).hexdigest()[:24]
    path = d / f"tables-{name}.npz"
    try:
        with np.load(path) as z:
            return ContactTables(z["geometry"].copy(), z["grid"].copy(), z["params"].copy())
    except (OSError, KeyError, ValueError):
        pass
    tables = build()
    try:
        atomic_write(path, lambda fh: np.savez(fh, geometry=tables.geometry, grid=tables.grid, params=tables.params))
    except OSError:
        pass
    return tables
