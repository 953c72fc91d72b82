"""A landscape that separates optimisers: every variable of the built-in spaces ``table4`` and
``extended`` moves the TCSS on each config the space is offered with
(``crash_env.design.OFFERED_CONFIGS``). Real simulations, one batch: the space's centre design
(zero action, its categorical at CENTRE_CHOICES) and, per variable, the centre with that variable alone at the low end of its search
range (a categorical: its other choice); a variable that does not move the TCSS there gets a
second run at the high end before it is declared dead. ``free``'s variables are ``extended``'s
(same ranges) around a nearly equal centre; ``python -m agents.reference`` sweeps it
too (benchmarks/reference_scores.json, ``landscape``).
"""

from __future__ import annotations

import pytest

import crash_env
from crash_env.design import BUILTIN_SPACES, OFFERED_CONFIGS

#: the smallest change of TCSS that counts as moving it (agents/reference.py, PROTOCOL["min_effect"];
#: scored paper runs span about 3-11)
MIN_EFFECT = 0.02
SPACES = ("table4", "extended")


def _level(v, centre, end: float):
    if v.choices is not None:
        return next(c for c in v.choices if c != centre[v.name])
    return v.decode(end)


#: the categorical level of the centre design: the zero action's is "shear", in which the paper
#: design derails (a wheel above its flange: no TCSS), and a failing centre shows no variable's
#: effect on the score; "instability" scores
CENTRE_CHOICES = {"intermediate_overload": "instability"}


def _runs(cfg_name: str, end: float, only=None):
    """[(space, variable or None, result)] of one batch on ``cfg_name``."""
    from crash_env.simulation import simulate_batch

    rows, configs = [], []
    for space_name in SPACES:
        if cfg_name not in OFFERED_CONFIGS[space_name]:
            continue
        p = crash_env.problem(cfg_name, space_name)
        centre = {**p.design_space.centre(),
                  **{k: c for k, c in CENTRE_CHOICES.items() if k in p.design_space.names}}
        if only is None:
            rows.append((space_name, None))
            configs.append(p.config_for(centre))
        for v in p.design_space.variables:
            if only is not None and (space_name, v.name) not in only or (v.choices is not None and end > 0):
                continue
            d = {k: centre[k] for k in p.design_space.names}
            d[v.name] = _level(v, centre, end)
            rows.append((space_name, v.name))
            configs.append(p.config_for(d))
    return [(s, v, r) for (s, v), r in zip(rows, simulate_batch(configs, threads=2))]


def _moved(centre, r) -> bool:
    if centre.ok != r.ok:
        return True  # a level that fails (or rescues a failing centre) changes the outcome
    return centre.ok and abs(r.tcss - centre.tcss) >= MIN_EFFECT


@pytest.mark.slow  # 13 paper collisions in one batch: ~7 s on 2 idle cores
@pytest.mark.parametrize("cfg_name", sorted({c for s in SPACES for c in OFFERED_CONFIGS[s]}))
def test_every_variable_moves_the_tcss_on_its_offered_config(cfg_name):
    first = _runs(cfg_name, -1.0)
    centres = {s: r for s, v, r in first if v is None}
    assert all(r.ok for r in centres.values()), {s: r.status for s, r in centres.items()}
    effect = {(s, v): (r.tcss - centres[s].tcss if r.ok else r.status) for s, v, r in first if v is not None}
    dead = {(s, v) for s, v, r in first if v is not None and not _moved(centres[s], r)}
    if dead:  # the high end before declaring a variable dead
        for s, v, r in _runs(cfg_name, 1.0, only=dead):
            effect[(s, v)] = (effect[(s, v)], r.tcss - centres[s].tcss if r.ok else r.status)
            if _moved(centres[s], r):
                dead.discard((s, v))
    assert not dead, f"variables that do not move the TCSS on {cfg_name!r} (change: {effect}): {sorted(dead)}"
    # every variable of each space was tried
    for s in centres:
        assert {v for (sp, v) in effect if sp == s} == set(BUILTIN_SPACES[s][0])
