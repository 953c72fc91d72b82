"""Ranges of the uncertain inputs (the ``uncertainty:`` section of a config).

Each entry, under a short name, gives one value the sources leave open (an ``[assumption]`` of
configs/paper.yaml) a plausible range and a distribution: ``field`` (the dotted config path, or
a list of paths that share one value and move together), ``low`` < ``high``, ``distribution``
(uniform in the value, or in its logarithm), ``why`` (where the range comes from) and ``fixed``
(true: the value stays at the config's own, the nominal). The section sets no value of the
model: a run computes the same with or without it; it says what an uncertainty study may vary.

Checked when the config is validated, each problem naming ``uncertainty.<name>.<key>``: a path
that does not exist, one that is not a real number, a range that is empty, a bound outside the
target field's own hard bounds (its ``gt`` / ``ge`` / ``lt`` / ``le``), a loguniform range that
reaches 0. A path under an optional section the config leaves out (a coupler without a carrier)
is valid and does not apply to that config. Where the nominal lies in the range depends on the
config's values, which designs and studies move: :func:`nominal_problems` checks it when the
uncertain inputs are drawn (:func:`crash_env.uncertainty.config_inputs`).
"""

from __future__ import annotations

import functools
import re
import types
import typing
from collections.abc import Iterator
from typing import Annotated, Any, Literal, NamedTuple

from pydantic import BaseModel, Field

from . import base
from .base import Finite, Section, did_you_mean

__all__ = ["UncertainField", "Target", "RangeError", "resolve", "range_errors", "nominal_problems"]

#: an entry's name: overrides address it as ``uncertainty.<name>.<key>``, so no dots
NAME = re.compile(r"[A-Za-z_][A-Za-z0-9_]*")


class UncertainField(Section):
    """The range of one uncertain input."""

    field: str | Annotated[list[str], Field(min_length=1)] = base.field(
        "", "dotted config path of the value, or a list of paths that share one value and move together")
    low: Finite = base.field("", "lowest plausible value (in the unit of the field)")
    high: Finite = base.field("", "highest plausible value (in the unit of the field)")
    distribution: Literal["uniform", "loguniform"] = base.field(
        "", "how the range is sampled: uniform in the value, or in its logarithm (a value known to an order of "
        "magnitude)", default="uniform")
    why: str = base.field("", "where the range comes from: physical limits, the spread of comparable vehicles, "
                              "or 'order of magnitude only'", min_length=1)
    fixed: bool = base.field("", "true: the field stays at the config's value (not sampled)", default=False)

    def paths(self) -> tuple[str, ...]:
        """The config paths this entry sets."""
        return (self.field,) if isinstance(self.field, str) else tuple(self.field)


class Target(NamedTuple):
    """What a dotted path names in one config: whether the config has it (``present``: false
    under an optional section left out), its value there, and the hard bounds of its field as
    (``gt``, ``ge``, ``lt``, ``le``), None where there is none."""

    present: bool
    value: Any
    bounds: tuple


def _strip(annotation):
    """The annotation without Annotated and without ``| None``."""
    while typing.get_origin(annotation) is Annotated:
        annotation = typing.get_args(annotation)[0]
    if typing.get_origin(annotation) in (typing.Union, types.UnionType):
        args = [a for a in typing.get_args(annotation) if a is not type(None)]
        if len(args) == 1:
            return _strip(args[0])
    return annotation


def _is_model(annotation) -> bool:
    return isinstance(annotation, type) and issubclass(annotation, BaseModel)


def _bounds(metadata) -> tuple:
    """(gt, ge, lt, le) of a field from its constraint objects (annotated-types' Gt, Ge, Lt, Le,
    each with the attribute of its name), None where there is none."""
    found = {k: None for k in ("gt", "ge", "lt", "le")}
    for m in metadata:
        for k in found:
            if getattr(m, k, None) is not None:
                found[k] = getattr(m, k)
    return tuple(found.values())


def resolve(config: BaseModel, path: str) -> Target:
    """The :class:`Target` of ``path`` in ``config``; ValueError with the rule when the path
    names nothing in the schema or no real number."""
    steps, bounds = _schema_path(type(config), path)
    parts = path.split(".")
    value: Any = config
    for depth, (step, part) in enumerate(zip(steps, parts)):
        if step == "field":
            value = getattr(value, part)
        elif step == "key":
            if part not in value:
                raise ValueError(f"no key {part!r} in {'.'.join(parts[:depth])}"
                                 + did_you_mean(part, value, path=parts[:depth]))
            value = value[part]
        else:
            if not part.isdigit() or int(part) >= len(value):
                raise ValueError(f"{part!r} is not an index of {'.'.join(parts[:depth])}, a list of {len(value)}")
            value = value[int(part)]
        if value is None:
            return Target(False, None, bounds)
    return Target(True, value, bounds)


@functools.lru_cache(maxsize=4096)
def _schema_path(root: type, path: str) -> tuple[tuple[str, ...], tuple]:
    """How ``path`` is walked in the schema ``root`` ("field", "key" of a mapping, "index" of a
    list, per part) and the hard bounds of the field it ends at; ValueError where the schema has
    no such path or it ends at no real number. The schema is fixed: one walk per path."""
    parts = path.split(".")
    annotation: Any = root
    info = None
    steps = []
    for depth, part in enumerate(parts):
        where = ".".join(parts[:depth])
        if _is_model(annotation):
            info = annotation.model_fields.get(part)
            if info is None:
                raise ValueError(f"no field {part!r} in {where or 'the config'}"
                                 + did_you_mean(part, annotation.model_fields, path=parts[:depth]))
            annotation = info.annotation
            steps.append("field")
        elif typing.get_origin(annotation) in (dict, list):
            info = None
            steps.append("key" if typing.get_origin(annotation) is dict else "index")
            annotation = typing.get_args(annotation)[-1]
        else:
            raise ValueError(f"{where} is a value, not a section")
        annotation = _strip(annotation)
    if annotation is bool or not (annotation is float or annotation is int):
        kind = ("a section" if _is_model(annotation) or typing.get_origin(annotation) in (dict, list)
                else "no number (text, a switch or a choice)")
        raise ValueError(f"names {kind}; a range needs a real-valued field")
    if annotation is int:
        raise ValueError("names an integer (a count or a seed); a range samples real numbers")
    return tuple(steps), _bounds(info.metadata if info is not None else ())


class RangeError(NamedTuple):
    """One problem of the section: where (``uncertainty.<name>.<key>``), the value shown, the rule."""

    loc: tuple
    value: Any
    rule: str

    def text(self) -> str:
        return f"{'.'.join(map(str, self.loc))} = {self.value!r}: {self.rule}"


def _bound_rules(bounds: tuple) -> Iterator[tuple[str, Any]]:
    gt, ge, lt, le = bounds
    if gt is not None:
        yield ">", gt
    if ge is not None:
        yield ">=", ge
    if lt is not None:
        yield "<", lt
    if le is not None:
        yield "<=", le


_HOLDS = {">": lambda v, b: v > b, ">=": lambda v, b: v >= b, "<": lambda v, b: v < b, "<=": lambda v, b: v <= b}


def range_errors(config: BaseModel) -> list[RangeError]:
    """Every problem of ``config.uncertainty`` that its own values decide (not the nominal)."""
    out: list[RangeError] = []
    seen: dict[str, str] = {}
    root = type(config)
    for name, entry in config.uncertainty.items():
        paths = entry.paths()
        out.extend(_entry_errors(root, name, paths, entry.low, entry.high, entry.distribution))
        for path in paths:
            if path in seen:
                out.append(RangeError(("uncertainty", name, "field"), path,
                                      f"already given by uncertainty.{seen[path]}: one range per field"))
            seen.setdefault(path, name)
            try:
                steps, _ = _schema_path(root, path)
            except ValueError:
                continue  # reported by _entry_errors
            if "key" in steps or "index" in steps:  # which keys and items exist is the config's
                try:
                    resolve(config, path)
                except ValueError as exc:
                    out.append(RangeError(("uncertainty", name, "field"), path, str(exc)))
    return out


@functools.lru_cache(maxsize=4096)
def _entry_errors(root: type, name: str, paths: tuple, low: float, high: float, distribution: str) -> tuple:
    """The problems of one entry that the schema alone decides (one check per distinct entry)."""
    loc = ("uncertainty", name)
    out = []
    if not NAME.fullmatch(name):
        out.append(RangeError(loc, name, "a name is a word (letters, digits, _): an override addresses it as "
                                         "uncertainty.<name>.<key>"))
    if not low < high:
        out.append(RangeError((*loc, "high"), high, f"must be > low = {low!r} (an empty range: to keep the field "
                                                    "at its value, set fixed: true)"))
    if distribution == "loguniform" and not low > 0:
        out.append(RangeError((*loc, "low"), low, "a loguniform range needs low > 0"))
    for path in dict.fromkeys(paths):
        try:
            _, bounds = _schema_path(root, path)
        except ValueError as exc:
            out.append(RangeError((*loc, "field"), path, str(exc)))
            continue
        for key, v in (("low", low), ("high", high)):
            for op, b in _bound_rules(bounds):
                if not _HOLDS[op](v, b):
                    out.append(RangeError((*loc, key), v, f"must be {op} {b} (the hard bound of {path})"))
    return tuple(out)


def nominal_problems(config: BaseModel) -> list[str]:
    """Problems of the section against the config's values, one line each: the fields of one
    entry differ (they share one value), or the nominal lies outside [low, high]. Fixed entries
    and fields the config does not have are not checked."""
    out = []
    for name, entry in config.uncertainty.items():
        if entry.fixed:
            continue
        present = [(p, t.value) for p in entry.paths() for t in [resolve(config, p)] if t.present]
        if not present:
            continue
        values = sorted({float(v) for _, v in present})
        if len(values) > 1:
            shown = ", ".join(f"{p} = {v!r}" for p, v in present)
            out.append(f"uncertainty.{name}.field = {list(entry.paths())!r}: the fields of one entry share one value, "
                       f"but this config gives {shown} (give each its own entry, or fix this one)")
            continue
        path, nominal = present[0]
        for key, outside in (("low", nominal < entry.low), ("high", nominal > entry.high)):
            if outside:
                side = "<=" if key == "low" else ">="
                out.append(f"uncertainty.{name}.{key} = {getattr(entry, key)!r}: must be {side} the nominal, "
                           f"{path} = {nominal!r} (a range holds the config's value: widen it, or fix the entry "
                           f"with uncertainty.{name}.fixed=true)")
    return out
