"""The reference scores (``python -m agents.reference``): the README block and docs/benchmark.md
say what the committed JSON says; the JSON comes from the current protocol; the statistics and
the random search do what the docs say they do."""

from __future__ import annotations

import statistics
import subprocess
import sys
from pathlib import Path

import pytest

from agents import common, reference

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="module")
def data():
    return reference.read_json(reference.JSON_PATH)


def test_generated_docs_are_what_the_json_gives(data):
    """Every number of the README section and docs/benchmark.md comes from
    benchmarks/reference_scores.json, and no library source carries generated text (rerun
    `python -m agents.reference --render` after editing the renderer)."""
    readme = (ROOT / "README.md").read_text(encoding="utf-8")
    assert reference.render_readme_block(data) in readme
    for path in (ROOT / "src" / "crash_env").rglob("*.py"):
        assert reference.BEGIN_README not in path.read_text(encoding="utf-8"), path
    assert reference.DOC_PATH.read_text(encoding="utf-8") == reference.render_doc(data)
    # the README section stays short (the detail is in docs/benchmark.md)
    section = readme[readme.index("## Benchmark reference scores"):]
    section = section[: section.index(reference.END_README) + len(reference.END_README)]
    assert len(section.splitlines()) <= 40  # the reference scores and the statistics table (one row a method)


def test_json_is_from_the_current_protocol_and_offered_configs(data):
    from crash_env.design import OFFERED_CONFIGS
    from crash_env.benchmark import CONDITIONS

    want = {k: (list(v) if isinstance(v, tuple) else v) for k, v in reference.PROTOCOL.items()}
    assert data["protocol"] == want
    assert set(data["reference"]) == {f"{s}/{c}" for s in want["budgets"] for c in OFFERED_CONFIGS[s]}
    assert data["scenarios"]["ranges"] == {k: list(c[3]) for k, c in CONDITIONS.items()}
    for rec in data["reference"].values():  # the statistics are those of the recorded runs
        for m in ("random", "tpe"):
            finals = [min(r["values"]) for r in rec[m]["runs"]]
            assert len(finals) == len(want["seeds"]) and all(len(r["values"]) == rec["budget"] for r in rec[m]["runs"])
            assert rec[m]["final"] == finals and rec[m]["median"] == statistics.median(finals)
        assert rec["tpe_vs_random"] == common.separation(rec["random"], rec["tpe"])
    sc = data["scenarios"]
    for lab in ("own_design", "random_designs"):
        runs = sc[lab]["runs"]
        assert len(runs) == sc["n"] == want["scenario_sample"]
        assert sc[lab]["failed"] == sum(r["tcss"] is None for r in runs)
        for r in runs:
            for k, (lo, hi) in sc["ranges"].items():
                assert lo <= r["scenario"][k] <= hi


def test_separation_and_effects_rules():
    r = common.seed_stats([10.0, 11.0, 12.0])
    t = common.seed_stats([7.0, 8.0, 9.0])
    s = common.separation(r, t)
    assert s["gap"] == pytest.approx(3.0) and s["spread"] == pytest.approx(1.0) and s["separate"] and s["ranges_disjoint"]
    s = common.separation(r, common.seed_stats([9.0, 11.0, 13.0]))
    assert s["gap"] == pytest.approx(0.0) and not s["separate"] and not s["ranges_disjoint"]
    centre = {"tcss": 8.0}
    assert reference.variable_effects(centre, [{"tcss": 8.0}, {"tcss": 8.01}], 0.02) == {
        "effect": pytest.approx(0.01), "status_changed": False, "moves": False}
    assert reference.variable_effects(centre, [{"tcss": 8.0}, {"tcss": 7.5}], 0.02)["moves"]
    assert reference.variable_effects(centre, [{"tcss": None}], 0.02) == {"effect": None, "status_changed": True,
                                                                          "moves": True}


def test_batched_random_search_is_evaluate_random_bitwise():
    """The reference's random search (designs asked first, one batch) is `python -m
    agents.evaluate --methods random` at the same seed: same designs, bitwise the same TCSS
    (configs/tiny.yaml: one cab car per trainset, 0.1 s)."""
    import crash_env

    cfg = crash_env.load_config("tiny")
    ((designs, values),) = reference.random_search("table4", cfg, 2, [3], threads=2, failure_tcss=1000.0)
    assert values == common.run_optuna("random", 2, 3, {"config": cfg, "space": "table4"})
    assert len({d["tube_force"] for d in designs}) == 2


@pytest.mark.slow
def test_reference_flags_are_checked_before_anything_runs(capsys):
    # once as a user runs it (the entry point), then in this process (agents.evaluate's entry point
    # is tests/agents/test_agents.py's)
    r = subprocess.run([sys.executable, "-m", "agents.reference", "--quick"], capture_output=True, text=True,
                       cwd=ROOT, timeout=120)
    assert r.returncode == 2 and "--quick: give --json PATH" in r.stderr
    from agents import evaluate

    for main, args, msg in ((reference.main, ["--render", "--quick", "--json", "x.json"],
                             "--render and --quick: give one"),
                            (evaluate.main, ["--reference"], "unrecognized arguments: --reference")):
        with pytest.raises(SystemExit) as exc:
            main(args)
        assert exc.value.code == 2 and msg in capsys.readouterr().err
