"""Design spaces: one declaration from which the Gymnasium action space, its decoding to
physical values, the Optuna distributions and the config overrides all come.

A :class:`DesignSpace` is an ordered list of :class:`Variable` s. Each variable is either

- **continuous** (``low``/``high`` in SI units, optionally ``log``), or
- **categorical** (``choices``, e.g. the intermediate coupler's overload mode),

and owns one slot of the action ``Box(-1, 1, (dim,), float32)``. Decoding (the rule is part of
the benchmark's definition, so it is fixed here and documented):

- continuous: ``a`` in [-1, 1] maps linearly onto [low, high] (``log=True``: linearly onto
  [log low, log high]); ``a = -1`` gives ``low``, ``a = +1`` gives ``high``;
- categorical with ``k`` choices: [-1, 1] is cut into ``k`` equal bins, bin ``i`` gives
  ``choices[i]``; for two choices the **threshold is 0**: ``a < 0`` gives ``choices[0]``,
  ``a >= 0`` gives ``choices[1]`` (for the overload mode: ``a < 0`` instability, ``a >= 0``
  shear);
- finite values outside [-1, 1] are clipped onto it (policies with Gaussian noise step outside);
  NaN, infinities, a wrong shape or a non-numeric dtype are errors (:class:`DesignError`).

Three ranges per variable, kept apart (as EngiBench does):

- ``low``/``high``: the **search range** (what the action spans and Optuna samples), chosen by
  the user (YAML);
- ``hard``: limits where the model stops meaning anything (a search range or a design value
  beyond them is an error);
- ``recommended``: the range the paper studies and a margin around it (a search range or a
  design value beyond it is allowed, with a :class:`DesignWarning`).

Built-in variables (names, config keys):

=======================  ============================================================  =====
name                     config key(s)                                                 unit
=======================  ============================================================  =====
``tube_force``           ``devices.heading_coupler.collapse_tube.force``, and           N
                         ``devices.heading_coupler.shear_force`` =
                         ``crash_env.shear_force_for(tube_force)`` (Table 2 ratio)
``tube_stroke``          ``devices.heading_coupler.collapse_tube.stroke``               m
``anti_climber_force``   ``devices.anti_climber.steady_force``                          N
``intermediate_overload````devices.intermediate_coupler.overload``                      --
=======================  ============================================================  =====

Built-in spaces: ``"free"`` (the four above, stroke free), ``"table4"`` (tube force,
anti-climber force, overload mode; the stroke follows the force at the constant energy of the
paper's Table 4, ``stroke = energy / force`` with ``energy = 1.95e6 J``) and ``"extended"``
(the harder space, 8 variables: the four of ``"free"`` plus ``anti_climber_stroke`` [m],
``intermediate_tube_force`` [N] (its shearing force follows), ``intermediate_tube_stroke`` [m]
and ``car_end_peak_force`` [N]; declared with hard and recommended ranges). Every variable of
each built-in space moves the TCSS on the configs it is offered with (:data:`OFFERED_CONFIGS`:
``paper``); reference scores (random search, TPE) in docs/benchmark.md, from ``python -m
agents.reference``.

The heading coupler and anti-climber sections of the config are shared by both trainsets'
heading ends, so a design changes both (symmetric collision).

This module imports numpy and the config layer only (an import contract in pyproject.toml checks it); Gymnasium and Optuna are imported when
:meth:`DesignSpace.action_space` or :meth:`DesignSpace.distributions` is called.
"""

from __future__ import annotations

import math
import os
import warnings
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np

from .config.base import did_you_mean
from .config.devices import shear_force_for  # the one rule for the shearing force
from .config.loader import yaml_load

__all__ = [
    "DesignError",
    "DesignWarning",
    "Variable",
    "DesignSpace",
    "BUILTIN_VARIABLES",
    "BUILTIN_SPACES",
    "OFFERED_CONFIGS",
    "TABLE4_ENERGY",
    "TABLE4_SCHEMES",
    "design_space",
    "as_array",
]

#: Constant absorbed energy of the paper's Table 4 schemes [J] (force x stroke: 1.944 to 1.955 MJ).
TABLE4_ENERGY = 1.95e6
#: Table 4 of the paper: (collapse-tube stroke [m], collapse-tube force [N]) of schemes 1-6.
TABLE4_SCHEMES = ((1.62, 1.2e6), (1.50, 1.3e6), (1.39, 1.4e6), (1.30, 1.5e6), (1.22, 1.6e6), (1.15, 1.7e6))

_HEADING = "devices.heading_coupler"
_INTERMEDIATE = "devices.intermediate_coupler"


class DesignError(ValueError):
    """Invalid design space or design value. ``problems`` holds one line per problem, each
    naming the variable (or field), showing the value and stating the rule."""

    def __init__(self, problems: Sequence[str], what: str = "design"):
        self.problems = list(problems)
        n = len(self.problems)
        head = f"invalid {what}: {n} problem{'s' if n != 1 else ''}"
        super().__init__(head + "\n" + "\n".join(f"  - {p}" for p in self.problems))


class DesignWarning(UserWarning):
    """A search range or design value outside the recommended range (allowed, but outside what
    the paper studies)."""


@dataclass(frozen=True)
class Variable:
    """One design variable (see the module docstring for the three ranges and decoding).

    ``key``: the dotted config key the value is written to; built-in variables may write more
    than one key (``tube_force`` also sets the shearing force). ``low``/``high``: search range
    (continuous); ``choices``: the options (categorical). ``hard``/``recommended``: (lo, hi).
    """

    name: str
    key: str
    unit: str = ""
    doc: str = ""
    low: float | None = None
    high: float | None = None
    log: bool = False
    choices: tuple[str, ...] | None = None
    hard: tuple[float, float] = (-math.inf, math.inf)
    recommended: tuple[float, float] | None = None

    @property
    def categorical(self) -> bool:
        return self.choices is not None

    # -- action slot <-> physical value --------------------------------------------------------

    def decode(self, a: float) -> float | str:
        """Physical value of the (already clipped) slot value ``a`` in [-1, 1]."""
        u = (a + 1.0) / 2.0
        if self.choices is not None:
            k = len(self.choices)
            return self.choices[min(int(math.floor(u * k)), k - 1)]
        lo, hi = float(self.low), float(self.high)
        if u <= 0.0 or u >= 1.0:  # the ends exactly (exp(log(hi)) is not always hi)
            return lo if u <= 0.0 else hi
        if self.log:
            value = math.exp(math.log(lo) + u * (math.log(hi) - math.log(lo)))
        else:
            value = lo + u * (hi - lo)
        return float(min(max(value, lo), hi))  # no round-off step outside the range

    def encode(self, value: float | str) -> float:
        """Slot value in [-1, 1] of a physical value (bin centre for a categorical)."""
        if self.choices is not None:
            i = self.choices.index(value)
            return -1.0 + (2 * i + 1) / len(self.choices)
        lo, hi = float(self.low), float(self.high)
        if self.log:
            u = (math.log(value) - math.log(lo)) / (math.log(hi) - math.log(lo))
        else:
            u = (value - lo) / (hi - lo)
        return float(2.0 * u - 1.0)

    def overrides(self, value: float | str) -> dict[str, Any]:
        """Config overrides (dotted key -> value) that set this variable to ``value``."""
        for coupler in (_HEADING, _INTERMEDIATE):
            if self.key == f"{coupler}.collapse_tube.force":
                return {self.key: float(value), f"{coupler}.shear_force": shear_force_for(float(value))}
        return {self.key: value if isinstance(value, str) else float(value)}

    def describe(self) -> str:
        if self.choices is not None:
            return f"{self.name}: one of {list(self.choices)} -> {self.key}"
        scale = ", log" if self.log else ""
        return f"{self.name}: [{self.low:g}, {self.high:g}] {self.unit}{scale} -> {self.key}"


#: The built-in variables with their default search ranges (= recommended ranges).
BUILTIN_VARIABLES: dict[str, Variable] = {
    v.name: v
    for v in (
        Variable(
            "tube_force", f"{_HEADING}.collapse_tube.force", "N",
            "heading-coupler collapse-tube force (shearing force follows, Table 2 ratio 1.55/1.50)",
            low=1.05e6, high=2.0e6,
            # hard: above paper.yaml's buffer limit force (1e7 N/m x 0.1 m = 1 MN; the schema
            # refuses a tube force at or below it) and at most the carbody crush peak force
            # car_ends.peak_force = 3 MN (a stronger tube crushes the carbody first).
            hard=(1.01e6, 3.0e6), recommended=(1.05e6, 2.0e6),
        ),
        Variable(
            "tube_stroke", f"{_HEADING}.collapse_tube.stroke", "m",
            "heading-coupler collapse-tube stroke",
            low=0.8, high=2.0,
            # hard: a tube must be longer than the 0.1 m buffer stroke to matter, and a stroke
            # above 2.5 m exceeds any coupler (paper.yaml: 1.9 m coupler length per car end,
            # two car ends -> at most about 2.5 m usable between the two heading couplers).
            hard=(0.1, 2.5), recommended=(0.8, 2.0),
        ),
        Variable(
            "anti_climber_force", "devices.anti_climber.steady_force", "N",
            "heading anti-climber steady crushing force",
            low=0.8e6, high=2.0e6,
            # hard: a tenth of the paper's 1 MN is no absorber; above the 3 MN carbody crush
            # peak force the carbody crushes first.
            hard=(0.1e6, 3.0e6), recommended=(0.8e6, 2.0e6),
        ),
        # -- the harder space ("extended")
        Variable(
            "anti_climber_stroke", "devices.anti_climber.stroke", "m",
            "heading anti-climber crushing stroke",
            low=0.3, high=0.8,
            # hard: a few centimetres is no absorber; beyond the 1 m cab crush zone
            # (car_ends.cab.length) the anti-climber outlasts the structure it protects.
            hard=(0.05, 1.0), recommended=(0.3, 0.8),
        ),
        Variable(
            "intermediate_tube_force", f"{_INTERMEDIATE}.collapse_tube.force", "N",
            "intermediate-coupler collapse-tube force (its shearing force follows, Table 2 ratio)",
            low=1.0e6, high=2.0e6,
            # hard: above paper.yaml's intermediate buffer limit (1.33e7 N/m x 0.06 m = 0.8 MN) and
            # at most the 3 MN carbody crush peak force.
            hard=(0.81e6, 3.0e6), recommended=(1.0e6, 2.0e6),
        ),
        Variable(
            "intermediate_tube_stroke", f"{_INTERMEDIATE}.collapse_tube.stroke", "m",
            "intermediate-coupler collapse-tube stroke",
            low=0.2, high=0.5,
            # hard: longer than the 0.06 m buffer stroke; at most the 0.5 m between the car ends
            # (2 x intermediate_coupler.length), past which the car ends carry the load anyway.
            hard=(0.07, 0.5), recommended=(0.2, 0.5),
        ),
        Variable(
            "car_end_peak_force", "car_ends.peak_force", "N",
            "peak crushing force of the car ends (P_max of the crush law)",
            low=2.0e6, high=4.0e6,
            # hard: at or below the 2 MN EN 12663 P-I proof load the carbody is not compliant;
            # 8 MN is beyond any passenger carbody's end structure.
            hard=(2.0e6, 8.0e6), recommended=(2.0e6, 4.0e6),
        ),
        Variable(
            "intermediate_overload", "devices.intermediate_coupler.overload", "",
            "behaviour of the intermediate couplers past their overload force",
            choices=("instability", "shear"),
        ),
    )
}

#: The built-in spaces: name -> (variable names, tied stroke energy [J] or None).
BUILTIN_SPACES: dict[str, tuple[tuple[str, ...], float | None]] = {
    "free": (("tube_force", "tube_stroke", "anti_climber_force", "intermediate_overload"), None),
    "table4": (("tube_force", "anti_climber_force", "intermediate_overload"), TABLE4_ENERGY),
    # the harder space: heading and intermediate absorbers and the car ends together (8
    # variables), with hard and recommended ranges; reference scores in docs/benchmark.md.
    "extended": (("tube_force", "tube_stroke", "anti_climber_force", "anti_climber_stroke",
                  "intermediate_tube_force", "intermediate_tube_stroke", "car_end_peak_force",
                  "intermediate_overload"), None),
}

#: The configs each built-in space is offered with (its reference scores are given there, and
#: every one of its variables moves the TCSS there: tests/env/test_landscape.py, measured by
#: ``python -m agents.reference``, docs/benchmark.md). Not ``small``: it stops at
#: 0.3 s, mid-collision; there only the tube forces change the TCSS and it ranks designs unlike
#: ``paper`` (Spearman rank correlation in docs/benchmark.md): a smoke-test config.
OFFERED_CONFIGS: dict[str, tuple[str, ...]] = {"table4": ("paper",), "free": ("paper",), "extended": ("paper",)}

_VARIABLE_FIELDS = {"key", "low", "high", "log", "choices", "unit", "doc", "hard", "recommended"}
_SPACE_FIELDS = {"base", "name", "energy", "variables"}


def _num(x: Any) -> bool:
    return isinstance(x, (int, float, np.integer, np.floating)) and not isinstance(x, (bool, np.bool_))


def as_array(x: Any, what: str) -> np.ndarray:
    """``np.asarray(x)``; a ragged nesting becomes a DesignError instead of numpy's ValueError."""
    try:
        return np.asarray(x)
    except ValueError:
        text = repr(x)
        raise DesignError([f"{what} = {text if len(text) <= 60 else text[:57] + '...'}: must be an array of "
                           f"numbers (not a ragged nesting of lists)"], what) from None


def _pair(x: Any) -> bool:
    return isinstance(x, (list, tuple)) and len(x) == 2 and all(_num(v) and math.isfinite(v) for v in x) and x[0] < x[1]


@dataclass(frozen=True)
class DesignSpace:
    """An ordered set of design variables; see the module docstring.

    ``tied_energy``: when set (the ``"table4"`` space), the heading collapse-tube stroke is not a
    variable but ``tied_energy / tube_force`` [m] (``tube_force`` must then be a variable).
    Build one with :func:`design_space` (a built-in name, a YAML path or a mapping).
    """

    variables: tuple[Variable, ...]
    name: str = "custom"
    tied_energy: float | None = None
    _index: dict[str, int] = field(init=False, repr=False, compare=False)

    def __post_init__(self):
        object.__setattr__(self, "variables", tuple(self.variables))
        object.__setattr__(self, "_index", {v.name: i for i, v in enumerate(self.variables)})
        problems = []
        if not self.variables:
            problems.append("variables: a design space needs at least one variable")
        if len(self._index) != len(self.variables):
            names = [v.name for v in self.variables]
            problems.append(f"variables: duplicate names in {names}")
        keys = [k for v in self.variables for k in (v.key,)]
        if len(set(keys)) != len(keys):
            problems.append(f"variables: two variables write the same config key ({keys})")
        for v in self.variables:
            problems += _check_variable(v)
        if self.tied_energy is not None:
            e = self.tied_energy
            if not (_num(e) and math.isfinite(e) and e > 0):
                problems.append(f"energy = {e!r}: must be a finite energy > 0 J")
            elif "tube_force" not in self._index:
                problems.append("energy: the stroke is tied to tube_force, which is not a variable of this space")
            elif "tube_stroke" in self._index:
                problems.append("tube_stroke: cannot be a variable when it is tied to tube_force by energy")
            else:
                tf, ts = self.variables[self._index["tube_force"]], BUILTIN_VARIABLES["tube_stroke"]
                for f in (tf.low, tf.high):
                    s = e / f
                    if not ts.hard[0] <= s <= ts.hard[1]:
                        problems.append(
                            f"energy = {e:g} J: the tied stroke energy / tube_force = {s:.4g} m at tube_force = "
                            f"{f:g} N must lie within tube_stroke's hard bounds {list(ts.hard)} m"
                        )
        if problems:
            raise DesignError(problems, "design space")
        for v in self.variables:
            if v.choices is None and v.recommended is not None:
                lo, hi = v.recommended
                if v.low < lo or v.high > hi:
                    warnings.warn(
                        f"{v.name}: search range [{v.low:g}, {v.high:g}] {v.unit} leaves the recommended range "
                        f"[{lo:g}, {hi:g}] {v.unit} (allowed; outside what the paper studies)",
                        DesignWarning, stacklevel=3,
                    )

    # -- basic facts ---------------------------------------------------------------------------

    @property
    def names(self) -> tuple[str, ...]:
        return tuple(v.name for v in self.variables)

    @property
    def dim(self) -> int:
        return len(self.variables)

    def __getitem__(self, name: str) -> Variable:
        return self.variables[self._index[name]]

    def describe(self) -> str:
        lines = [f"design space {self.name!r} ({self.dim} variables):"]
        lines += [f"  {i}: {v.describe()}" for i, v in enumerate(self.variables)]
        if self.tied_energy is not None:
            lines.append(f"  tube_stroke = {self.tied_energy:g} J / tube_force (constant energy, Table 4)")
        return "\n".join(lines)

    # -- Gymnasium and Optuna ------------------------------------------------------------------

    def action_space(self, seed: int | None = None):
        """``gymnasium.spaces.Box(-1, 1, (dim,), float32)``."""
        from gymnasium import spaces

        return spaces.Box(-1.0, 1.0, shape=(self.dim,), dtype=np.float32, seed=seed)

    def distributions(self) -> dict:
        """Optuna distributions in physical units, by variable name (for ``trial._suggest`` /
        ``study.ask(fixed_distributions)``)."""
        from optuna.distributions import CategoricalDistribution, FloatDistribution

        return {
            v.name: CategoricalDistribution(list(v.choices)) if v.choices is not None
            else FloatDistribution(float(v.low), float(v.high), log=v.log)
            for v in self.variables
        }

    def suggest(self, trial) -> dict[str, float | str]:
        """Ask an Optuna trial for one design (physical units); returns :meth:`complete` of it."""
        design = {}
        for v in self.variables:
            if v.choices is not None:
                design[v.name] = trial.suggest_categorical(v.name, list(v.choices))
            else:
                design[v.name] = trial.suggest_float(v.name, float(v.low), float(v.high), log=v.log)
        return self.complete(design)

    # -- actions -------------------------------------------------------------------------------

    def check_action(self, action: Any) -> tuple[np.ndarray, bool]:
        """Validate an action; return it as float64 (dim,), clipped onto [-1, 1], and whether
        clipping changed it. Raises :class:`DesignError` for a wrong shape, a non-numeric dtype,
        NaN or infinity."""
        arr = as_array(action, "action")
        if arr.dtype == object or not (np.issubdtype(arr.dtype, np.floating) or np.issubdtype(arr.dtype, np.integer)):
            raise DesignError([f"action dtype = {arr.dtype}: must be a real number array (float32 as the "
                               f"action space declares, or any float/int dtype)"], "action")
        if arr.shape != (self.dim,):
            raise DesignError([f"action shape = {arr.shape}: must be ({self.dim},), one slot per variable "
                               f"{list(self.names)}"], "action")
        arr = arr.astype(np.float64)
        bad = ~np.isfinite(arr)
        if bad.any():
            raise DesignError([f"action[{i}] ({self.names[i]}) = {float(arr[i])!r}: must be finite" for i in np.flatnonzero(bad)],
                              "action")
        clipped = np.clip(arr, -1.0, 1.0)
        return clipped, bool(np.any(clipped != arr))

    def decode(self, action: Any) -> dict[str, float | str]:
        """Physical design (variable name -> value, tied stroke included) of an action."""
        a, _ = self.check_action(action)
        return self._complete_unchecked({v.name: v.decode(float(x)) for v, x in zip(self.variables, a)})

    def encode(self, design: Mapping[str, Any]) -> np.ndarray:
        """Action (float32, (dim,)) of a design; values beyond the search range give slot values
        beyond [-1, 1] (they would be clipped when decoded)."""
        d = self.complete(design, warn=False)
        return np.array([v.encode(d[v.name]) for v in self.variables], dtype=np.float32)

    # -- designs -------------------------------------------------------------------------------

    def _complete_unchecked(self, design: dict) -> dict:
        if self.tied_energy is not None:
            design["tube_stroke"] = self.tied_energy / design["tube_force"]
        return design

    def complete(self, design: Mapping[str, Any], *, warn: bool = True, partial: bool = False) -> dict:
        """Check a physical design and return it as a plain dict (tied stroke filled in).

        Every problem at once (:class:`DesignError`): unknown names (with a suggestion),
        missing variables (unless ``partial``: they keep the base config's value), wrong types,
        non-finite values, values beyond the hard bounds, unknown choices, a tied stroke given
        inconsistently. Values beyond the recommended range warn (:class:`DesignWarning`);
        values beyond the search range but within the hard bounds are accepted.
        """
        if not isinstance(design, Mapping):
            raise DesignError([f"design = {design!r}: must be a mapping of variable name -> value"])
        known = set(self.names) | ({"tube_stroke"} if self.tied_energy is not None else set())
        problems, out, notes = [], {}, []
        for name, value in design.items():
            if name not in known:
                hint = did_you_mean(name, known)
                problems.append(f"{name!r}: not a variable of design space {self.name!r} "
                                f"(variables: {sorted(known)}){hint}")
        for v in self.variables:
            if v.name not in design:
                if not partial:
                    problems.append(f"{v.name}: missing (the design must give every variable of {self.name!r})")
                continue
            value = design[v.name]
            if v.choices is not None:
                if not isinstance(value, str) or value not in v.choices:
                    problems.append(f"{v.name} = {value!r}: must be one of {list(v.choices)}")
                    continue
                out[v.name] = value
                continue
            if not _num(value):
                problems.append(f"{v.name} = {value!r}: must be a number [{v.unit}]")
                continue
            try:
                value = float(value)
            except OverflowError:  # an int beyond any float
                text = str(value)
                problems.append(f"{v.name} = {text[:12]}...({len(text)} digits): must be finite [{v.unit}]")
                continue
            if not math.isfinite(value):
                problems.append(f"{v.name} = {value!r}: must be finite [{v.unit}]")
                continue
            lo, hi = v.hard
            if not lo <= value <= hi:
                problems.append(f"{v.name} = {value:g}: outside the hard bounds [{lo:g}, {hi:g}] {v.unit}")
                continue
            if v.recommended is not None and not v.recommended[0] <= value <= v.recommended[1]:
                notes.append(f"{v.name} = {value:g}: outside the recommended range "
                             f"[{v.recommended[0]:g}, {v.recommended[1]:g}] {v.unit}")
            out[v.name] = value
        if self.tied_energy is not None and "tube_force" in out:
            tied = self.tied_energy / out["tube_force"]
            given = design.get("tube_stroke")
            if given is not None and not (_num(given) and math.isclose(float(given), tied, rel_tol=1e-9)):
                problems.append(f"tube_stroke = {given!r}: tied to tube_force in {self.name!r} "
                                f"(energy {self.tied_energy:g} J / {out['tube_force']:g} N = {tied:.6g} m); omit it")
            out["tube_stroke"] = tied
        if problems:
            raise DesignError(problems)
        if warn:
            for note in notes:
                warnings.warn(note + " (allowed; outside what the paper studies)", DesignWarning, stacklevel=3)
        return out

    def overrides(self, design: Mapping[str, Any], *, partial: bool = False) -> dict[str, Any]:
        """Config overrides (dotted key -> value) of a design (checked by :meth:`complete`)."""
        d = self.complete(design, partial=partial)
        out: dict[str, Any] = {}
        for v in self.variables:
            if v.name in d:
                out.update(v.overrides(d[v.name]))
        if self.tied_energy is not None and "tube_stroke" in d:
            out.update(BUILTIN_VARIABLES["tube_stroke"].overrides(d["tube_stroke"]))
        return out

    def centre(self) -> dict[str, float | str]:
        """The design of the zero action (middle of every range; the upper choice of two)."""
        return self.decode(np.zeros(self.dim, dtype=np.float32))


def _check_variable(v: Variable) -> list[str]:
    p = []
    if v.choices is not None:
        if not (isinstance(v.choices, tuple) and v.choices and all(isinstance(c, str) for c in v.choices)):
            p.append(f"{v.name}.choices = {v.choices!r}: must be a non-empty list of strings")
        elif len(set(v.choices)) != len(v.choices):
            p.append(f"{v.name}.choices = {list(v.choices)}: duplicate choices")
        if v.low is not None or v.high is not None or v.log:
            p.append(f"{v.name}: a categorical variable (choices) takes no low/high/log")
        return p
    for side in ("low", "high"):
        x = getattr(v, side)
        if not (_num(x) and math.isfinite(x)):
            p.append(f"{v.name}.{side} = {x!r}: must be a finite number [{v.unit}]")
    if p:
        return p
    if not v.low < v.high:
        p.append(f"{v.name}: low < high must hold, but got (low={v.low:g}, high={v.high:g})")
    if v.log and v.low <= 0:
        p.append(f"{v.name}.low = {v.low:g}: must be > 0 with log=True")
    lo, hi = v.hard
    if v.low < lo or v.high > hi:
        p.append(f"{v.name}: search range [{v.low:g}, {v.high:g}] {v.unit} must lie within the hard bounds "
                 f"[{lo:g}, {hi:g}] {v.unit}")
    return p


def _variable_from_mapping(name: str, spec: Any) -> tuple[Variable | None, list[str]]:
    if spec is None:
        spec = {}
    if not isinstance(spec, Mapping):
        return None, [f"variables.{name} = {spec!r}: must be a mapping of fields ({sorted(_VARIABLE_FIELDS)}) or empty"]
    problems = []
    for k in spec:
        if k not in _VARIABLE_FIELDS:
            problems.append(f"variables.{name}.{k}: unknown field"
                            + did_you_mean(k, _VARIABLE_FIELDS, f"; fields: {sorted(_VARIABLE_FIELDS)}"))
    builtin = BUILTIN_VARIABLES.get(name)
    if builtin is not None:
        for k in ("key", "hard", "recommended", "unit"):
            if k in spec:
                problems.append(f"variables.{name}.{k}: fixed for the built-in variable {name!r}; "
                                f"give a different name with a key to declare your own")
        if builtin.choices is not None:
            for k in ("low", "high", "log"):
                if k in spec:
                    problems.append(f"variables.{name}.{k}: {name!r} is categorical; give choices")
            choices = spec.get("choices", builtin.choices)
            if isinstance(choices, (list, tuple)):
                extra = [c for c in choices if c not in builtin.choices]
                if extra:
                    problems.append(f"variables.{name}.choices = {list(choices)}: {extra} not among {list(builtin.choices)}")
                choices = tuple(choices)
            if problems:
                return None, problems
            return replace(builtin, choices=choices), []
        elif "choices" in spec:
            problems.append(f"variables.{name}.choices: {name!r} is continuous; give low/high")
        if problems:
            return None, problems
        kw = {k: spec[k] for k in ("low", "high", "log") if k in spec}
        return replace(builtin, **kw), []
    if "key" not in spec:
        hint = did_you_mean(name, BUILTIN_VARIABLES, form="did you mean the built-in {!r}? ")
        problems.append(f"variables.{name}: not a built-in variable ({sorted(BUILTIN_VARIABLES)}); {hint}"
                        f"a variable of your own needs 'key' (a dotted config key, e.g. devices.stops.stiffness)")
        return None, problems
    key = spec["key"]
    if not (isinstance(key, str) and key and all(key.split("."))):
        problems.append(f"variables.{name}.key = {key!r}: must be a dotted config key")
    for k in ("hard", "recommended"):
        if k in spec and not _pair(spec[k]):
            problems.append(f"variables.{name}.{k} = {spec[k]!r}: must be [lo, hi] with finite lo < hi")
    if "log" in spec and not isinstance(spec["log"], bool):
        problems.append(f"variables.{name}.log = {spec['log']!r}: must be true or false")
    choices = spec.get("choices")
    if choices is not None and not isinstance(choices, (list, tuple)):
        problems.append(f"variables.{name}.choices = {choices!r}: must be a list of strings")
    if problems:
        return None, problems
    if choices is None and not ("low" in spec and "high" in spec):
        return None, [f"variables.{name}: give low and high (continuous) or choices (categorical)"]
    hard = tuple(float(x) for x in spec["hard"]) if "hard" in spec else (-math.inf, math.inf)
    rec = tuple(float(x) for x in spec["recommended"]) if "recommended" in spec else None
    return Variable(
        name, key, str(spec.get("unit", "")), str(spec.get("doc", "")),
        low=spec.get("low"), high=spec.get("high"), log=bool(spec.get("log", False)),
        choices=tuple(choices) if choices is not None else None, hard=hard, recommended=rec,
    ), []


def design_space(spec: "str | os.PathLike | Mapping | DesignSpace" = "table4") -> DesignSpace:
    """A design space from a built-in name (``"table4"``, ``"free"``), a YAML file or a mapping.

    YAML / mapping form (every field optional; ``variables`` lists the variables in order and
    replaces the base's list; a built-in variable given as empty keeps its defaults)::

        base: table4            # or free (default: free)
        energy: 1.95e6          # J, tied stroke of table4
        variables:
          tube_force: {low: 1.1e6, high: 1.8e6}
          anti_climber_force: {}
          intermediate_overload: {choices: [instability, shear]}
          stop_stiffness: {key: devices.stops.stiffness, low: 5.0e6, high: 2.0e7, unit: N/m}
    """
    if isinstance(spec, DesignSpace):
        return spec
    if isinstance(spec, str) and spec in BUILTIN_SPACES:
        names, energy = BUILTIN_SPACES[spec]
        return DesignSpace(tuple(BUILTIN_VARIABLES[n] for n in names), name=spec, tied_energy=energy)
    source = "mapping"
    if isinstance(spec, (str, os.PathLike)):
        path = Path(spec)
        if not path.is_file():
            raise DesignError([f"design space {str(spec)!r}: neither a built-in space ({sorted(BUILTIN_SPACES)}) "
                               f"nor an existing YAML file" + did_you_mean(str(spec), BUILTIN_SPACES)],
                              "design space")
        with open(path, encoding="utf-8") as fh:
            spec = yaml_load(fh)
        source = str(path)
        if not isinstance(spec, Mapping):
            raise DesignError([f"{source}: top level must be a mapping (base, energy, variables)"], "design space")
    if not isinstance(spec, Mapping):
        raise DesignError([f"design space = {spec!r}: must be a built-in name, a YAML path or a mapping"],
                          "design space")
    problems = []
    for k in spec:
        if k not in _SPACE_FIELDS:
            problems.append(f"{k}: unknown field" + did_you_mean(k, _SPACE_FIELDS, f"; fields: {sorted(_SPACE_FIELDS)}"))
    base = spec.get("base", "free")
    if base not in BUILTIN_SPACES:
        problems.append(f"base = {base!r}: must be one of {sorted(BUILTIN_SPACES)}" + did_you_mean(str(base), BUILTIN_SPACES))
        base = "free"
    names, energy = BUILTIN_SPACES[base]
    if "energy" in spec:
        if base != "table4":
            problems.append(f"energy = {spec['energy']!r}: only the table4 base ties the stroke to an energy")
        energy = spec["energy"]
    variables = []
    raw_vars = spec.get("variables")
    if raw_vars is None:
        variables = [BUILTIN_VARIABLES[n] for n in names]
    elif not isinstance(raw_vars, Mapping) or not raw_vars:
        problems.append(f"variables = {raw_vars!r}: must be a non-empty mapping of name -> fields")
    else:
        for name, vspec in raw_vars.items():
            var, errs = _variable_from_mapping(str(name), vspec)
            problems += errs
            if var is not None:
                problems += [f"variables.{p}" for p in _check_variable(var)]
                variables.append(var)
    if problems:
        raise DesignError([f"{source}: {p}" for p in problems] if source != "mapping" else problems, "design space")
    return DesignSpace(tuple(variables), name=str(spec.get("name", f"{base} ({source})")), tied_energy=energy)
