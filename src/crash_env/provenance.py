"""What produced a result: the provenance every output of a search or a training run records.

:func:`provenance` gives the config's hash (:func:`crash_env.studies.config_hash`), its fidelity
(``integration.fidelity``), the model fingerprint (:func:`crash_env.studies.model_fingerprint`:
the code and shipped configs that set the numbers), the package version, the seeds and the
command line. :func:`identity_mismatches` compares the fields that decide what a stored result
means (a resumed study refuses a run whose fields differ).
"""

from __future__ import annotations

import shlex
from collections.abc import Mapping, Sequence
from typing import Any

from .studies import config_hash, model_fingerprint

__all__ = ["provenance", "command_line", "identity_mismatches", "IDENTITY_FIELDS"]

#: the fields of :func:`provenance` that decide the numbers a run computes
IDENTITY_FIELDS = ("config_hash", "fidelity", "model_fingerprint", "crash_env_version")


def command_line(prog: str, argv: Sequence[str] | None) -> str:
    """``prog`` and its arguments as one shell-quoted line (``argv`` None: ``sys.argv[1:]``), e.g.
    ``python -m agents.optuna_search --n-trials 6``."""
    import sys

    args = list(sys.argv[1:] if argv is None else argv)
    return " ".join([prog, shlex.join(str(a) for a in args)]).rstrip()


def provenance(config, *, seeds: Any = None, command: str | None = None) -> dict[str, Any]:
    """The provenance of a run on the validated ``config``: ``config_hash``, ``fidelity``,
    ``model_fingerprint``, ``crash_env_version``, ``seeds`` (as given: one seed, a list or a
    mapping) and ``command`` (a line of :func:`command_line`)."""
    from . import __version__

    return {"config_hash": config_hash(config), "fidelity": config.integration.fidelity,
            "model_fingerprint": model_fingerprint(), "crash_env_version": __version__,
            "seeds": seeds, "command": command}


def identity_mismatches(stored: Mapping[str, Any], new: Mapping[str, Any],
                        fields: Sequence[str] = IDENTITY_FIELDS) -> list[str]:
    """One line per field of ``fields`` whose value in ``stored`` differs from ``new``'s:
    ``"fidelity: stored 'paper', this run 'fast'"`` (a field ``stored`` lacks reads as None)."""
    return [f"{f}: stored {stored.get(f)!r}, this run {new.get(f)!r}" for f in fields
            if stored.get(f) != new.get(f)]
