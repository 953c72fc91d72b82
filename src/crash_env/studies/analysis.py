"""Readings of study rows (CSV or :func:`~crash_env.studies.rows.case_row`), no simulation:
the EN 15227 pass or fail of an ``en15227`` row and the ranking of the sensitivity study.
"""

from __future__ import annotations

import json
import math
from typing import Any, Mapping, Sequence

from .cases import en15227_scenario
from .rows import TCSS_TERMS

__all__ = ["en15227_assessment", "sensitivity_ranking"]


def en15227_assessment(row: Mapping) -> dict:
    """Pass or fail of one en15227 row (CSV or :func:`case_row`): each vehicle's wheel lift,
    crush and 30 ms acceleration against the row's limits (the TCSS's readings), and the
    result's own EN 15227 verdicts (``SimResult.verdicts``: derailment, override, survival space,
    deceleration). A run that ended without a TCSS for another reason (diverged, ...) fails.
    Scenario 3's obstacle is no vehicle: only the moving unit's are checked."""
    vehicles = json.loads(row.get("vehicles") or "[]")
    if en15227_scenario(row.get("case") or "") == 3:  # the obstacle is no vehicle (docs/model.md 8b)
        vehicles = [v for v in vehicles if v.get("side") == "moving"]
    lim = (row.get("wheel_lift_limit_m"), row.get("crush_limit_m"), row.get("acceleration_limit_m_s2"))
    checks = []
    for v in vehicles:
        vals = (v["wheel_lift_m"], v["crush_m"], v["acceleration_m_s2"])
        ok = [x is not None and m is not None and x <= m for x, m in zip(vals, lim)]  # a missing value fails
        checks.append({**v, "wheel_lift_ok": ok[0], "crush_ok": ok[1], "acceleration_ok": ok[2], "ok": all(ok)})
    verdicts = {k: bool(v.get("passed")) for k, v in json.loads(row.get("verdicts") or "{}").items()}
    override = not verdicts.get("override", False)  # a missing verdict fails
    from ..simulation import FAILED_VERDICT_STATUSES, OK_STATUSES

    status = row.get("status")
    judged = status in OK_STATUSES or status in FAILED_VERDICT_STATUSES
    return {"vehicles": checks, "verdicts": verdicts, "override": override,
            "offset_change_m": row.get("heading_end_offset_change_m"),
            "offset_max_m": row.get("heading_max_end_offset_m"), "run_ok": judged,
            "passed": judged and bool(verdicts) and all(verdicts.values()) and bool(checks)
            and all(c["ok"] for c in checks)}



def _num(r, k):
    v = r.get(k)
    return None if v in (None, "") else float(v)


def sensitivity_ranking(rows: Sequence[Mapping]) -> list[dict]:
    """Sensitivity rows ranked by the larger |dTCSS| of the low and high value (failed runs
    first, as infinitely sensitive). Each entry: name, key, base value, low/high values, their
    TCSS changes, the indicator whose contribution moves most, statuses, note."""
    base = [r for r in rows if r.get("side") == "base"]
    if not base or _num(base[0], "tcss") is None:
        return []
    b = base[0]
    t0 = _num(b, "tcss")
    out = []
    names = []
    for r in rows:
        if r.get("side") in ("low", "high") and r["label"] not in names:
            names.append(r["label"])
    for name in names:
        e: dict[str, Any] = {"name": name, "key": None, "note": None}
        worst = 0.0
        moves: dict[str, float] = {k: 0.0 for k, _ in TCSS_TERMS}
        for side in ("low", "high"):
            rr = [r for r in rows if r["label"] == name and r.get("side") == side]
            if not rr:
                e[f"v_{side}"] = e[f"d_{side}"] = None
                e[f"status_{side}"] = "not run"
                continue
            r = rr[0]
            e["key"], e["note"] = r["parameter"], r.get("note")
            e[f"v_{side}"] = _num(r, "value")
            e[f"status_{side}"] = r["status"]
            t = _num(r, "tcss")
            e[f"d_{side}"] = None if t is None else t - t0
            if t is None:
                worst = math.inf
            else:
                worst = max(worst, abs(t - t0))
                for k, _ in TCSS_TERMS:
                    d = _num(r, k) - _num(b, k)
                    if abs(d) > abs(moves[k]):
                        moves[k] = d
        e["max_abs"] = worst
        k, d = max(moves.items(), key=lambda kv: abs(kv[1]))
        e["indicator"] = dict(TCSS_TERMS)[k]
        e["indicator_change"] = d
        out.append(e)
    out.sort(key=lambda e: (-e["max_abs"], e["name"]))
    return out
