"""Numba kernels (compiled by :func:`crash_env.core._jit.jit`). Importing this package first settles where their
compiled cache goes, so that a read-only install still works:

1. ``NUMBA_CACHE_DIR``, when set, is used as is (Numba's own rule);
2. else the ``__pycache__`` folders beside the sources, when writable (Numba's default);
3. else Numba's user-wide cache (``$XDG_CACHE_HOME`` or ``~/.cache``, ``numba``), when writable;
4. else ``<tempdir>/crash_env-numba-cache-<uid>``: set here as Numba's cache folder, since with
   none of the above Numba would refuse to decorate the kernels at import ("cannot cache
   function ...: no locator available").

Numba keys a cached kernel on its own source file only, so a kernel that calls one from another
core file would go on running the old callee after that file changed. The core's kernels call
across files (``simulation.forces`` inlines ``wheel_rail`` and ``devices``), so importing this
package also drops every cached core kernel whenever any core source differs from the one the
cache was built from (a content hash kept beside the cache).
"""

from __future__ import annotations

import hashlib
import os
import tempfile
from pathlib import Path


def _writable(folder: Path) -> bool:
    """Whether a file can be created in ``folder`` (made if missing), as Numba checks it."""
    try:
        folder.mkdir(parents=True, exist_ok=True)
        tempfile.TemporaryFile(dir=folder).close()
        return True
    except OSError:
        return False


def numba_cache_dir() -> str | None:
    """The folder this package set as Numba's cache (case 4 above), or None."""
    return _FALLBACK


def _settle_numba_cache() -> str | None:
    if os.environ.get("NUMBA_CACHE_DIR"):
        return None
    if _writable(Path(__file__).resolve().parent / "__pycache__"):
        return None
    from numba.misc.appdirs import AppDirs

    if _writable(Path(AppDirs(appname="numba", appauthor=False).user_cache_dir)):
        return None
    uid = os.getuid() if hasattr(os, "getuid") else "user"
    folder = Path(tempfile.gettempdir()) / f"crash_env-numba-cache-{uid}"
    if not _writable(folder):
        return None  # nothing writable at all: Numba will say so at import
    import numba.core.config

    numba.core.config.CACHE_DIR = str(folder)
    return str(folder)


def _cache_folder(source: Path) -> Path | None:
    """The folder Numba caches ``source``'s kernels in: the first of its locators that applies."""
    try:
        from numba.core.caching import CacheImpl

        def probe():
            pass

        for locator in CacheImpl._locator_classes:
            found = locator.from_function(probe, str(source))
            if found is not None:
                return Path(found.get_cache_path())
    except Exception:  # Numba's internal API moved: keep Numba's own (per-file) rule
        return None
    return None


def _drop_stale_kernels() -> None:
    here = Path(__file__).resolve().parent
    sources = sorted(here.glob("*.py"))
    digest = hashlib.sha256(b"".join(s.name.encode() + s.read_bytes() for s in sources)).hexdigest()
    folder = _cache_folder(sources[0])
    if folder is None:
        return
    stamp = folder / "crash_env_core.sha256"
    try:
        if stamp.read_text() == digest:
            return
    except OSError:
        pass
    try:
        folder.mkdir(parents=True, exist_ok=True)
        for source in sources:
            for cached in folder.glob(f"{source.stem}.*.nb[ic]"):
                cached.unlink(missing_ok=True)
        tmp = folder / f"crash_env_core.sha256.{os.getpid()}"
        tmp.write_text(digest)
        os.replace(tmp, stamp)
    except OSError:
        pass  # a read-only cache: Numba recompiles what it cannot load


_FALLBACK = _settle_numba_cache()
_drop_stale_kernels()
