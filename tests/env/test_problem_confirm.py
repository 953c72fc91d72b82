"""``Problem.confirm``: designs simulated at the problem's fidelity and at another, with the rank
agreement of the two scores; and the problem's short repr. Real runs of a reduced scenario (one
cab car per trainset, 0.1 s, the small config)."""

from __future__ import annotations

import pytest

import crash_env
from crash_env.design import DesignError

CAR = [{"name": "A1", "type": "cab_car"}]
TINY = {"trainsets.moving.cars": CAR, "trainsets.standing.cars": CAR, "scenario.end_time": 0.1}


@pytest.fixture(scope="module")
def fast():
    return crash_env.problem("small", "table4", {**TINY, "integration.fidelity": "fast"})


def test_confirm_scores_each_design_at_both_fidelities(fast):
    from scipy.stats import spearmanr

    designs = [fast.random_design(s) for s in range(4)]
    conf = fast.confirm(designs)
    paper = fast.at_fidelity("paper")
    assert paper.fidelity == "paper" and fast.fidelity == "fast"
    assert (conf.fidelity, conf.confirm_fidelity) == ("fast", "paper")
    assert conf.tcss == [fast.simulate(d).tcss for d in designs]
    assert conf.confirmed_tcss == [paper.simulate(d).tcss for d in designs]
    assert conf.tcss != conf.confirmed_tcss and conf.status == conf.confirmed_status == ["end_time"] * 4
    assert conf.n_ranked == 4
    ref = spearmanr(conf.tcss, conf.confirmed_tcss)
    assert (conf.spearman, conf.pvalue) == (ref.statistic, ref.pvalue)
    row = conf.rows()[0]
    assert set(row) == {"design", "tcss_fast", "status_fast", "tcss_paper", "status_paper"}
    assert row["design"] == fast.design_space.complete(designs[0])


def test_confirm_without_two_ranked_designs_reports_no_agreement(fast):
    conf = fast.confirm([fast.random_design(0)])
    assert conf.n_ranked == 1 and conf.spearman is None and conf.pvalue is None
    assert fast.confirm([]).rows() == []


def test_confirm_checks_every_design_before_it_simulates(fast, monkeypatch):
    import crash_env.simulation

    monkeypatch.setattr(crash_env.simulation, "simulate_batch", lambda *a, **k: pytest.fail("simulated"))
    with pytest.raises(DesignError, match="tube_forse"):
        fast.confirm([fast.random_design(0), {"tube_forse": 1.2e6}])
    with pytest.raises(crash_env.ConfigError, match="--fidelity 'slow'"):
        fast.confirm([fast.random_design(0)], "slow")


def test_problem_repr_is_short():
    p = crash_env.problem("small", "table4", {"integration.fidelity": "fast"})
    assert repr(p) == ("Problem(config='small-48kmh-2car', space='table4', fidelity='fast', "
                       "objectives=['tcss', 'lead_car_acceleration'])")
