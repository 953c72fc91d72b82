"""Atomic file output: a reader, or a run interrupted half-way, sees the old file or the new one,
never half of one. Every result, plot, table and cache file goes through here; and the
templates of generated documents are read here (template_blocks)."""

from __future__ import annotations

import os
import string
import tempfile
from pathlib import Path
from typing import Callable

__all__ = ["atomic_write", "atomic_write_bytes", "template_blocks"]


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def atomic_write(path: str | os.PathLike, write: Callable, mode: str = "wb") -> Path:
    """Call ``write(fh)`` on a temporary file beside ``path`` (opened with ``mode``; text modes
    are UTF-8 with ``newline=""``), give it the permissions of a normally created file, and
    rename it over ``path``. If ``write`` raises, ``path`` is left as it was and no temporary
    file remains."""
    path = Path(path)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        kw = {} if "b" in mode else {"newline": "", "encoding": "utf-8"}
        with os.fdopen(fd, mode, **kw) as fh:
            write(fh)
        os.chmod(tmp, 0o666 & ~_umask())  # mkstemp makes it private
        os.replace(tmp, path)
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)
    return path


def atomic_write_bytes(path: str | os.PathLike, data: bytes) -> Path:
    """:func:`atomic_write` of a bytes object."""
    return atomic_write(path, lambda fh: fh.write(data))


def template_blocks(path: str | os.PathLike) -> dict[str, string.Template]:
    """The named blocks of a template file of a generated document (string.Template): a line
    ``@@ name`` opens the block ``name``, which runs to the next such line, trailing blank lines
    left out; the lines before the first block are notes."""
    blocks: dict[str, list[str]] = {}
    lines = None
    for line in Path(path).read_text(encoding="utf-8").splitlines():
        if line.startswith("@@ "):
            lines = blocks.setdefault(line[3:].strip(), [])
        elif lines is not None:
            lines.append(line)
    return {name: string.Template("\n".join(lines).rstrip("\n")) for name, lines in blocks.items()}
