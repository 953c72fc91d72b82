"""Bitwise snapshot of the standard cases, to show a refactor changes no number.

    python tools/bitwise.py snap BEFORE.pkl      # on the commit before
    python tools/bitwise.py snap AFTER.pkl       # on the commit after
    python tools/bitwise.py compare BEFORE.pkl AFTER.pkl

A snapshot holds, for each case, the result's dictionary (wall time left out),
every history series, the warnings and status, and every array of the packed
model. ``compare`` exits with 1 at the first difference and names its path; a packed
array new in the second snapshot (an additive feature's field) is listed, not compared, and
one missing from it is a difference; a settings vector ``sim`` grown by trailing zeros (an
additive feature's settings, off) is compared on the old length.
"""
from __future__ import annotations

import pickle
import sys
import warnings

import numpy as np

#: (config, overrides) of the cases a refactor must leave unchanged.
CASES = {
    "paper": ("paper", {}),
    "shear": ("paper", {"devices.intermediate_coupler.overload": "shear"}),
    "small": ("small", {}),
    "fast": ("paper", {"integration.fidelity": "fast"}),
    "shear_yaw": ("paper", {"devices.intermediate_coupler.overload": "shear", "scenario.carbody_yaw": 0.003,
                            "verdicts.derailment_lift_fraction": 2.0}),
    "trainset_yaw": ("small", {"scenario.attitude": "trainset", "scenario.carbody_yaw": 0.001}),
    "trainset_pitch": ("small", {"scenario.attitude": "trainset", "scenario.carbody_pitch": 0.002}),
    "longitudinal_only": ("paper", {"integration.longitudinal_only": True}),
    "en40": ("paper", {"scenario.impact_speed": 10.0, "scenario.carbody_raise": 0.04}),
    "en40_no_carrier": ("paper", {"scenario.impact_speed": 10.0, "scenario.carbody_raise": 0.04,
                                  "devices.heading_coupler.carrier": None}),
    "survival": ("paper", {"integration.fidelity": "fast", "car_ends.cab.length": 0.15,
                           "car_ends.cab.survival_stiffness": 2e7}),
}


def _result(r) -> dict:
    d = r.to_dict()
    d.pop("wall_time_s", None)
    return {"dict": d, "t": r.history.t.copy(), "series": {k: v.copy() for k, v in r.history.series.items()},
            "warnings": list(r.warnings), "status": r.status, "tcss": r.tcss}


def snapshot() -> dict:
    import crash_env
    from crash_env.model.pack import pack

    warnings.simplefilter("ignore")
    out = {}
    for name, (cfg, ov) in CASES.items():
        config = crash_env.load_config(cfg, ov)
        packed, _ = pack(config)
        out[name] = {"result": _result(crash_env.simulate(config)),
                     "packed": {f: np.asarray(getattr(packed, f)).copy() for f in packed._fields}}
    p = crash_env.problem("paper", "extended", overrides={"integration.fidelity": "fast"})
    designs = [p.random_design(s) for s in range(6)]
    out["batch"] = [_result(r) for r in crash_env.evaluate_batch(designs, config=p.config, space="extended")]
    return out


def _equal(x, y, path: str) -> None:
    if isinstance(x, dict):
        if x.keys() != y.keys():
            raise AssertionError(f"{path}: keys differ: {sorted(set(x) ^ set(y))}")
        for k in x:
            _equal(x[k], y[k], f"{path}/{k}")
    elif isinstance(x, (list, tuple)):
        if len(x) != len(y):
            raise AssertionError(f"{path}: length {len(x)} != {len(y)}")
        for i, (u, v) in enumerate(zip(x, y)):
            _equal(u, v, f"{path}[{i}]")
    elif isinstance(x, np.ndarray):
        if x.shape != y.shape or x.dtype != y.dtype or x.tobytes() != y.tobytes():
            raise AssertionError(f"{path}: arrays differ (shape {x.shape}/{y.shape}, dtype {x.dtype}/{y.dtype})")
    elif isinstance(x, float):
        if not (x == y or (x != x and y != y)):
            raise AssertionError(f"{path}: {x!r} != {y!r}")
    elif x != y:
        raise AssertionError(f"{path}: {x!r} != {y!r}")


def _new_packed_fields(a: dict, b: dict) -> set[str]:
    """Drop from b's packed arrays those a has not (in place); return their names."""
    new: set[str] = set()
    for name, case in b.items():
        if isinstance(case, dict) and "packed" in case and name in a:
            extra = set(case["packed"]) - set(a[name]["packed"])
            for f in extra:
                del case["packed"][f]
            new |= extra
    return new


def _grown_settings(a: dict, b: dict) -> bool:
    """A settings vector (``sim``) of b longer than a's by trailing zeros (new settings, off): cut to
    a's length in place, so the rest is compared; True if any was. A nonzero tail is left, and differs."""
    grown = False
    for name, case in b.items():
        if isinstance(case, dict) and "packed" in case and name in a and "sim" in case["packed"]:
            old, new = a[name]["packed"].get("sim"), case["packed"]["sim"]
            if old is not None and new.shape[0] > old.shape[0] and not np.any(new[old.shape[0]:]):
                case["packed"]["sim"] = new[:old.shape[0]].copy()
                grown = True
    return grown


def main(argv: list[str]) -> int:
    if len(argv) == 2 and argv[0] == "snap":
        with open(argv[1], "wb") as fh:
            pickle.dump(snapshot(), fh)
        print(f"snapshot of {len(CASES) + 1} cases written to {argv[1]}")
        return 0
    if len(argv) == 3 and argv[0] == "compare":
        with open(argv[1], "rb") as fa, open(argv[2], "rb") as fb:
            a, b = pickle.load(fa), pickle.load(fb)
        new = _new_packed_fields(a, b)
        if _grown_settings(a, b):
            print(f"settings vector sim longer in {argv[2]} by zeros only (new settings, off): compared on the old length")
        if new:
            print(f"packed arrays new in {argv[2]} (not compared): {', '.join(sorted(new))}")
        try:
            _equal(a, b, "")
        except AssertionError as exc:
            print(f"DIFFERENT: {exc}")
            return 1
        print(f"bitwise equal: {', '.join(sorted(a))}")
        return 0
    print(__doc__)
    return 2


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
