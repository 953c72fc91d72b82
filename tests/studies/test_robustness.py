"""The robustness study: the trends and headlines over a sample of the unknowns."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("SALib")

# noqa: E402 below: the imports need SALib

from crash_env.studies import StudyError
from crash_env.studies.robustness import HEADLINES, _read, _verdict, run_robustness_study, wilson
from crash_env.studies.trends import paper_trends

ROOT = Path(__file__).resolve().parents[2]
TINY = ROOT / "configs" / "tiny.yaml"

#: one cab car a trainset, 20 ms: the plumbing of the study, not its physics
SHORT = {"scenario.end_time": 0.02}


@pytest.mark.parametrize("k,n", [(0, 10), (3, 10), (10, 10), (17, 32), (1, 2)])
def test_wilson_interval_is_scipys(k, n):
    from scipy.stats import binomtest

    ci = binomtest(k, n).proportion_ci(confidence_level=0.95, method="wilson")
    assert wilson(k, n) == pytest.approx((ci.low, ci.high), abs=1e-12)


def test_the_input_that_separates_the_outcomes_decides_the_verdict():
    rng = np.random.default_rng(3)
    X = rng.uniform(size=(40, 3))
    holds = list(X[:, 1] > 0.5)  # input b alone decides it
    v = _verdict(holds, X, ["a", "b", "c"])
    assert v["decided_by"] == "b" and v["ks"] == 1.0 and v["p_value"] < 1e-6
    assert v["holds"] == sum(holds) and v["class"] == "undecided"
    every = _verdict([True] * 40, X, ["a", "b", "c"])
    assert every["class"] == "robust" and every["decided_by"] is None and every["fraction"] == 1.0


def test_study_writes_resumes_and_refuses_other_settings(tmp_path):
    out = tmp_path / "rob"
    r = run_robustness_study(TINY, out=out, overrides=SHORT, samples=2, seed=1, threads=2, progress=False)
    d = r["data"]
    n_cases = len(d["settings"]["cases"])
    assert r["runs"] == r["computed"] == 3 * n_cases and r["reused"] == 0  # two points and the nominal
    assert set(d["headlines"]) == set(HEADLINES) and len(d["trends"]) == 15
    rows = {(x["point"], x["case"]): x for x in _read(out / "robustness.csv")}
    assert len(rows) == 3 * n_cases
    # each trend's count is paper_trends over that point's rows, recomputed here from the CSV
    for tid, v in d["trends"].items():
        holds = 0
        for j in (0, 1):
            data = {}
            for key in d["settings"]["cases"]:
                row = rows[(j, key)]
                data.setdefault(row["study"], []).append(row)
            holds += sum(1 for c in paper_trends(data) if c.id == tid and c.holds)
        assert v["holds"] == holds and v["n"] == 2
    assert json.loads((out / "robustness.json").read_text())["settings"]["seed"] == 1
    again = run_robustness_study(TINY, out=out, overrides=SHORT, samples=2, seed=1, threads=1, progress=False)
    assert again["computed"] == 0 and again["reused"] == 3 * n_cases and again["data"]["trends"] == d["trends"]
    with pytest.raises(StudyError, match="seed"):
        run_robustness_study(TINY, out=out, overrides=SHORT, samples=2, seed=2, progress=False)


def test_bad_study_input_is_refused_before_anything_runs(tmp_path, capsys, monkeypatch):
    with pytest.raises(StudyError, match="samples = 1"):
        run_robustness_study(TINY, out=tmp_path, samples=1)
    with pytest.raises(StudyError, match="threads = 0"):
        run_robustness_study(TINY, out=tmp_path, threads=0)
    # the command in this process (the entry point python -m crash_env.cli: tests/model/test_modal.py)
    from crash_env import cli

    monkeypatch.chdir(ROOT)
    assert cli.main(["study", "robustness", "--samples", "1", "--out", str(tmp_path / "x")]) == 2
    assert "--samples = 1: must be >= 2" in capsys.readouterr().err
    assert cli.main(["study", "table4", "--samples", "8", "--out", str(tmp_path / "y")]) == 2
    assert "--samples: only for study robustness" in capsys.readouterr().err
    assert not (tmp_path / "x").exists() and not (tmp_path / "y").exists()
