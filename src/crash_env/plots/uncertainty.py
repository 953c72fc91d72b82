"""Figures of the uncertainty study (:mod:`crash_env.studies.uncertainty`): the Sobol' indices of
each output with their confidence intervals. Pure drawing from the study's ranked indices, on an
Agg canvas, written atomically."""

from __future__ import annotations

import math
import os
from pathlib import Path
from typing import Mapping, Sequence

from . import new_figure
from .studies import _save_fig

__all__ = ["plot_sobol"]


def plot_sobol(indices: Mapping[str, Sequence[Mapping]], path: str | os.PathLike, *, title: str = "") -> Path:
    """One panel per output: horizontal bars of the total index ST with its interval, and the
    first-order index S1 with its interval beside it, the inputs in the output's ranked order
    (``indices``: output -> entries with ``input``, ``S1``, ``S1_conf``, ``ST``, ``ST_conf``).
    Written atomically; returns the path."""
    outputs = list(indices)
    cols = min(len(outputs), 3) or 1
    rows = math.ceil(len(outputs) / cols) or 1
    d = max((len(v) for v in indices.values()), default=1)
    fig = new_figure(figsize=(4.6 * cols, (0.35 * d + 1.3) * rows))
    for k, name in enumerate(outputs):
        ax = fig.add_subplot(rows, cols, k + 1)
        entries = list(indices[name])[::-1]
        y = list(range(len(entries)))
        ax.barh([v + 0.18 for v in y], [e["ST"] for e in entries], height=0.36,
                xerr=[e["ST_conf"] for e in entries], color="tab:red", label="ST (total)", capsize=2)
        ax.barh([v - 0.18 for v in y], [e["S1"] for e in entries], height=0.36,
                xerr=[e["S1_conf"] for e in entries], color="tab:blue", label="S1 (first order)", capsize=2)
        ax.set_yticks(y)
        ax.set_yticklabels([e["input"] for e in entries], fontsize=7)
        ax.axvline(0.0, color="k", lw=0.8)
        ax.set_title(name, fontsize=9)
        if k == 0:
            ax.legend(fontsize=6)
    if title:
        fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    return _save_fig(fig, path)
