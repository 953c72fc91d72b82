"""The paper's studies (issue 7): case lists, end-to-end runs on a reduced config, resume,
shared storage, parallel workers, and the committed docs/VALIDATION.md.

Runs use tests/studies/reduced.yaml (one cab car per trainset, 0.15 s, ~0.15 s per case once
compiled); the full paper studies are run once by hand (docs/validation/*.csv), never here.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import pytest

from crash_env import cli
from crash_env.config import load_config
from crash_env.design import TABLE4_SCHEMES
from crash_env.config import shear_force_for
from crash_env.studies import (CSV_COLUMNS, PAPER_STUDIES, SENSITIVITY, SENSITIVITY_DIAGNOSTICS, read_csv,
                               run_study, study_cases)
from crash_env.cli import load_validation_report

report = load_validation_report()  # tools/validation_report.py of this checkout
render, trend = report.render, report.trend

ROOT = Path(__file__).resolve().parents[2]
REDUCED = Path(__file__).resolve().parent / "reduced.yaml"
EXPECTED = {"table4": 12, "height": 10, "pitch": 14, "yaw": 14, "anticlimber": 10}


# ---- case lists (no simulation) ------------------------------------------------------------------
def test_case_lists_follow_the_paper(paper_config):
    for name, n in EXPECTED.items():
        cases = study_cases(name, paper_config)
        assert len(cases) == n and len({c.key for c in cases}) == n, name
        for mode in ("instability", "shear"):
            mine = [c for c in cases if c.mode == mode]
            assert len(mine) == n // 2
            assert all(c.overrides["devices.intermediate_coupler.overload"] == mode for c in mine)
        for c in cases:  # every case is a valid config
            load_config(paper_config, c.overrides)
    t4 = [c for c in study_cases("table4", paper_config) if c.mode == "instability"]
    for c, (stroke, force) in zip(t4, TABLE4_SCHEMES):
        o = c.overrides
        assert o["devices.heading_coupler.collapse_tube.force"] == force
        assert o["devices.heading_coupler.collapse_tube.stroke"] == stroke
        assert o["devices.heading_coupler.shear_force"] == shear_force_for(force)
        assert 1.94e6 < force * stroke < 1.96e6
    assert [c.label for c in t4][0] == "1620 mm / 1200 kN" and [c.label for c in t4][-1] == "1150 mm / 1700 kN"
    assert [c.paper_tcss for c in t4] == [12.21, 12.22, 12.33, 12.15, 12.20, 12.16]
    assert [c.value for c in study_cases("height", paper_config)][:5] == [0.0, 0.02, 0.04, 0.06, 0.08]
    assert [c.value for c in study_cases("pitch", paper_config)][:7] == pytest.approx([-3e-3, -2e-3, -1e-3, 0, 1e-3, 2e-3, 3e-3])
    assert [c.value for c in study_cases("anticlimber", paper_config)][:5] == [1.0e6, 1.2e6, 1.4e6, 1.6e6, 1.8e6]


def test_sensitivity_cases_are_valid_and_keep_the_schema(paper_config):
    cases = study_cases("sensitivity", paper_config)
    assert len(cases) == 1 + 2 * len(SENSITIVITY) + len(SENSITIVITY_DIAGNOSTICS)
    for c in cases:
        cfg = load_config(paper_config, c.overrides)
        if c.parameter == "car_types.*.carbody_cg_height":
            # CG moved with the carbody levers: the air spring and traction rod stay where they were
            for name, ct in cfg.car_types.items():
                assert ct.carbody_cg_height == pytest.approx(c.value)
                top = ct.carbody_cg_height - cfg.suspension.secondary.carbody_lever
                assert top == pytest.approx(paper_config.car_types[name].carbody_cg_height
                                            - paper_config.suspension.secondary.carbody_lever)


def test_trend_words_on_the_papers_table4():
    assert trend([12.21, 12.22, 12.33, 12.15, 12.20, 12.16]) == "rises then falls"
    assert trend([11.50, 11.27, 11.35, 11.35, 11.50, 11.40]) == "falls then rises"
    assert trend([1, 2, 3]) == "rises" and trend([3, 2, 1]) == "falls" and trend([5, 5.001, 5]) == "flat"


def test_bad_input_exits_2_before_anything_runs(tmp_path, capsys):
    assert cli.main(["study", "tabel4", "--out", str(tmp_path / "o")]) == 2
    assert "did you mean 'table4'" in capsys.readouterr().err
    assert cli.main(["study", "height", "--workers", "0", "--out", str(tmp_path / "o")]) == 2
    assert cli.main(["study", "height", "--modes", "buckle", "--out", str(tmp_path / "o")]) == 2
    assert cli.main(["study", "height", "--set", "scenario.impact_sped=3", "--out", str(tmp_path / "o")]) == 2
    assert not (tmp_path / "o").exists() or not any((tmp_path / "o").glob("*.csv"))


def test_tcss_terms_are_the_weighted_indices_summed_over_the_vehicles():
    """Each TCSS term of a row is Eq. 24's weight x index summed over the vehicles, to the bit;
    the three and 10 make the TCSS."""
    from types import SimpleNamespace

    import numpy as np

    from crash_env.metrics import VSS_WEIGHTS, train_collision_state_score, vehicle_safety_score
    from crash_env.studies.rows import _tcss_term

    rng = np.random.default_rng(7)
    for n in (1, 2, 6):
        vehicles = [SimpleNamespace(indices=tuple(float(x) for x in rng.normal(-0.5, 1.0, 3))) for _ in range(n)]
        for j in range(3):
            assert _tcss_term(vehicles, j) == sum(VSS_WEIGHTS[j] * v.indices[j] for v in vehicles)
        tcss = train_collision_state_score([vehicle_safety_score(v.indices) for v in vehicles])
        assert math.isclose(tcss, 10 + sum(_tcss_term(vehicles, j) for j in range(3)), rel_tol=1e-12)


# ---- end to end on the reduced config ------------------------------------------------------------
@pytest.fixture(scope="module")
def all_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("studies")
    code = cli.main(["study", "all", "--config", str(REDUCED), "--out", str(out), "--quiet"])
    return out, code


@pytest.mark.slow
def test_every_paper_study_runs_end_to_end_with_one_row_per_case_and_mode(all_run):
    out, code = all_run
    assert code == 0
    for name in PAPER_STUDIES:
        rows = read_csv(out / f"{name}.csv")
        keys = [c.key for c in study_cases(name, REDUCED)]
        assert [r["case"] for r in rows] == keys  # one row per case and mode, in case order
        assert list(rows[0]) == list(CSV_COLUMNS)
        for r in rows:
            assert r["status"] in ("end_time", "collision_over"), r
            assert math.isclose(r["tcss"], 10 + r["tcss_wheel_lift"] + r["tcss_crush"] + r["tcss_acceleration"],
                                rel_tol=1e-9)
            assert r["energy_initial_kinetic_J"] > 0 and r["lead_moving_acceleration_m_s2"] > 0
            assert json.loads(r["overrides"])  # the case's overrides, for reproduction
        assert (out / f"{name}.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    # no temporary file left behind by the atomic writes
    assert not [p for p in out.iterdir() if p.name.endswith(".tmp")]


@pytest.mark.slow
def test_resume_computes_nothing_new(all_run, capsys, tmp_path):
    out, _ = all_run
    capsys.readouterr()
    assert cli.main(["study", "table4", "--config", str(REDUCED), "--out", str(out), "--quiet"]) == 0
    assert "12 cases, 0 computed, 12 reused" in capsys.readouterr().out
    # the CSV lost: the storage still has every case
    (out / "height.csv").unlink()
    s = run_study("height", REDUCED, out=out, progress=False, plots=False)
    assert s["height"]["computed"] == 0 and len(read_csv(out / "height.csv")) == 10
    # a second machine on the same storage, another output folder: nothing recomputed either
    other = tmp_path / "machine2"
    s = run_study("yaw", REDUCED, out=other, storage=f"journal:{(out / 'studies.journal').as_posix()}",
                  progress=False, plots=False)
    assert s["yaw"]["computed"] == 0 and read_csv(other / "yaw.csv") == read_csv(out / "yaw.csv")


@pytest.mark.slow
def test_parallel_workers_and_a_copied_csv(all_run, tmp_path):
    out, _ = all_run
    # two local worker processes pulling from a fresh storage: every case once, same numbers
    s = run_study("anticlimber", REDUCED, out=tmp_path / "par", workers=2, progress=False, plots=False)
    assert s["anticlimber"]["computed"] == 10
    par, ref = read_csv(tmp_path / "par" / "anticlimber.csv"), read_csv(out / "anticlimber.csv")
    assert [r["case"] for r in par] == [r["case"] for r in ref]
    assert [r["tcss"] for r in par] == [r["tcss"] for r in ref]  # deterministic, wherever it ran
    # a CSV copied into a new folder is enough: its cases are not recomputed
    new = tmp_path / "copy"
    new.mkdir()
    (new / "anticlimber.csv").write_bytes((out / "anticlimber.csv").read_bytes())
    s = run_study("anticlimber", REDUCED, out=new, progress=False, plots=False)
    assert s["anticlimber"]["computed"] == 0 and s["anticlimber"]["reused"] == 10


@pytest.mark.slow
def test_rows_computed_by_other_code_are_not_reused(all_run, tmp_path, monkeypatch):
    """A model change moves results without changing any config value: a CSV row (or storage
    trial) whose model_hash is not this code's is recomputed, not reused."""
    from crash_env.studies import rows as studies_rows

    out, _ = all_run
    new = tmp_path / "other-code"
    new.mkdir()
    (new / "anticlimber.csv").write_bytes((out / "anticlimber.csv").read_bytes())
    assert {r["model_hash"] for r in read_csv(new / "anticlimber.csv")} == {studies_rows.model_fingerprint()}
    # as if the code had changed (the rows module keys the CSV rows and the storage's record)
    monkeypatch.setattr(studies_rows, "model_fingerprint", lambda: "0123456789ab")
    s = run_study("anticlimber", REDUCED, out=new, progress=False, plots=False,
                  storage=f"journal:{(out / 'studies.journal').as_posix()}")  # nor from the old storage
    assert s["anticlimber"]["computed"] == 10 and s["anticlimber"]["reused"] == 0


def _reduced_record(tmp_path, name="height", modes=("instability",)):
    """The cases of a reduced study and its record in a fresh journal storage, as run_study opens it."""
    import optuna

    from crash_env.config import resolve_config
    from crash_env.storage import open_storage
    from crash_env.studies import config_hash, study_key

    base = resolve_config(REDUCED)
    cases = study_cases(name, base, list(modes))
    url = f"journal:{(tmp_path / 'studies.journal').as_posix()}"
    study = optuna.create_study(study_name=study_key(name, config_hash(base), cases), storage=open_storage(url),
                                direction="minimize", load_if_exists=True)
    return cases, study


def test_a_killed_workers_case_is_queued_again_once_stale(tmp_path):
    """A case left RUNNING (its worker killed) is not rerun while it may still be running, and is
    queued again by the first run that finds it RUNNING for longer than stale_after."""
    from optuna.trial import TrialState

    cases, study = _reduced_record(tmp_path)
    study.enqueue_trial({"case": cases[0].key}, user_attrs={"case": cases[0].key})
    killed = study.ask()  # a worker took the first case and was killed: its trial stays RUNNING
    s = run_study("height", REDUCED, out=tmp_path, modes=["instability"], plots=False, progress=False)
    assert s["height"]["computed"] == len(cases) - 1 and s["height"]["missing"] == [cases[0].key]
    s = run_study("height", REDUCED, out=tmp_path, modes=["instability"], plots=False, progress=False,
                  stale_after=0.0)
    assert s["height"]["computed"] == 1 and s["height"]["missing"] == []
    assert study.get_trials(deepcopy=False)[killed.number].state == TrialState.FAIL
    assert [r["case"] for r in read_csv(tmp_path / "height.csv")] == [c.key for c in cases]


def test_a_case_failed_as_stale_while_it_runs_is_dropped_and_run_again(tmp_path, monkeypatch):
    """Another run declares the case of a live worker stale: the storage refuses that worker's
    result, the worker pulls the next case, and the next run computes the case again."""
    from optuna.trial import TrialState

    from crash_env import simulation

    cases, study = _reduced_record(tmp_path)
    simulate, calls = simulation.simulate, []

    def simulate_while_declared_stale(cfg):
        result = simulate(cfg)
        if not calls:  # the first case: failed by another run's stale sweep before its worker ends it
            (running,) = study.get_trials(deepcopy=False, states=(TrialState.RUNNING,))
            study.tell(running.number, state=TrialState.FAIL)
        calls.append(cfg)
        return result

    monkeypatch.setattr(simulation, "simulate", simulate_while_declared_stale)
    s = run_study("height", REDUCED, out=tmp_path, modes=["instability"], plots=False, progress=False)
    assert len(calls) == len(cases)  # the worker went on after the refused case
    assert s["height"]["computed"] == len(cases) - 1 and s["height"]["missing"] == [cases[0].key]
    s = run_study("height", REDUCED, out=tmp_path, modes=["instability"], plots=False, progress=False)
    assert s["height"]["computed"] == 1 and s["height"]["missing"] == [] and len(calls) == len(cases) + 1
    assert [r["case"] for r in read_csv(tmp_path / "height.csv")] == [c.key for c in cases]


# ---- the committed report ------------------------------------------------------------------------
def test_committed_validation_md_is_what_the_command_regenerates():
    committed = (ROOT / "docs" / "VALIDATION.md").read_text(encoding="utf-8")
    assert render(ROOT / "docs" / "validation") == committed, (
        "docs/VALIDATION.md is stale: run `crash-env validate --out docs`")
    for name in (*PAPER_STUDIES, "sensitivity", "en15227"):
        assert (ROOT / "docs" / "validation" / f"{name}.csv").is_file(), name


def test_every_reference_check_of_the_report_names_a_test_of_the_suite():
    """The report's table hard-codes test ids: each must still be a test function of its file."""
    for _, items in report.REFERENCE_CHECKS:
        for test_id, *_ in items:
            path, name = test_id.split("::")
            assert f"def {name}(" in (ROOT / path).read_text(encoding="utf-8"), test_id


@pytest.mark.slow
@pytest.mark.no_kernels  # the report and the conicity (NumPy) only
def test_validate_command_is_a_thin_command_over_the_tool(tmp_path, capsys):
    """crash-env validate renders the same report as the tool, from a copy of the results."""
    import shutil

    shutil.copytree(ROOT / "docs" / "validation", tmp_path / "validation")
    assert cli.main(["validate", "--out", str(tmp_path)]) == 0
    assert (tmp_path / "VALIDATION.md").read_text(encoding="utf-8") == render(tmp_path / "validation")
    capsys.readouterr()
    with pytest.raises(SystemExit):
        cli.main(["validate", "--help"])
    assert "needs a source checkout" in capsys.readouterr().out


# ---- EN 15227 scenario 1 (issue 13 item 9) --------------------------------------------------------
def test_en15227_cases_and_identical_units(paper_config):
    from crash_env.studies import EN15227_OFFSETS, StudyError

    from crash_env.studies import en15227_scenario

    cases = study_cases("en15227", paper_config)
    verdict = [c for c in cases if c.side != "diagnostic" and en15227_scenario(c.key) == 1]
    assert [c.value for c in verdict] == list(EN15227_OFFSETS) == [0.0, 0.04]
    # scenario 2: the unit against the 80 t wagon, level, its values' source in the note
    (wagon,) = [c for c in cases if en15227_scenario(c.key) == 2]
    assert wagon.key == "en15227/wagon/0/" and wagon.overrides["trainsets.standing"]["partner"] == "wagon"
    cfg = load_config(paper_config, wagon.overrides)
    assert cfg.car_mass("en15227_wagon") == pytest.approx(80000.0, rel=1e-12)
    assert "secondary source" in wagon.note and "MIT" in wagon.note
    # two diagnostics at the 40 mm offset: twice the heading pivot friction, the critical centring L F / 2
    hc = paper_config.devices.heading_coupler
    diag = {c.parameter: c for c in cases if c.side == "diagnostic"}
    assert diag["devices.heading_coupler.swing.pivot_friction"].value == 2 * hc.swing.pivot_friction
    assert diag["devices.heading_coupler.swing.vertical_centring"].value == pytest.approx(
        (hc.length + hc.pivot_setback) * hc.collapse_tube.force)
    for c in cases:
        assert c.overrides[c.parameter] == c.value
        # 36 km/h; scenario 3 at 110 km/h
        assert c.overrides["scenario.impact_speed"] == (110 / 3.6 if en15227_scenario(c.key) == 3 else 10.0)
        assert c.overrides["scenario.carbody_pitch"] == 0.0 and c.overrides["scenario.carbody_yaw"] == 0.0
        assert c.mode == ""  # the config's own overload mode
    odd = load_config(paper_config, {"trainsets.standing.cars.1.type": "cab_car"})
    with pytest.raises(StudyError, match="identical units"):
        study_cases("en15227", odd)


@pytest.mark.slow
def test_en15227_study_runs_and_is_assessed(tmp_path, capsys):
    from crash_env.studies import en15227_assessment

    assert cli.main(["study", "en15227", "--config", str(REDUCED), "--out", str(tmp_path), "--quiet"]) == 0
    rows = read_csv(tmp_path / "en15227.csv")
    assert [r["case"] for r in rows] == ["en15227/0/", "en15227/40/", "en15227/40/friction/", "en15227/40/centring/",
                                        "en15227/40/nocarrier/", "en15227/wagon/0/", "en15227/obstacle/0/"]
    for r in rows:
        a = en15227_assessment(r)
        if r["case"].startswith("en15227/obstacle/"):  # the obstacle is no vehicle; override within the unit
            assert [v["name"] for v in a["vehicles"]] == ["moving A1"]
            assert a["passed"] == (all(a["verdicts"].values()) and all(x["ok"] for x in a["vehicles"]))
            # no TCSS reading sums the obstacle's VSS: both trainsets' reading is the unit's
            assert r["tcss_both"] == pytest.approx(r["tcss"]) and r["tcss_both"] == pytest.approx(r["tcss_moving"])
            continue
        wagon = r["case"].startswith("en15227/wagon/")
        assert [v["name"] for v in a["vehicles"]] == ["moving A1", "standing wagon" if wagon else "standing A1"]
        assert r["tcss_both"] == pytest.approx(r["tcss"])  # the config sums both trainsets
        assert r["tcss_both"] == pytest.approx(10 + sum(x["vss"] for x in a["vehicles"]), rel=1e-12)
        assert r["tcss_moving"] == pytest.approx(10 + a["vehicles"][0]["vss"], rel=1e-12)
        v = a["vehicles"][0]
        assert v["wheel_lift_ok"] == (v["wheel_lift_m"] <= r["wheel_lift_limit_m"])
        # the verdict is the result's: the heading ends' motion against the config's limit (or the
        # anti-climber plates' overlap lost)
        lost = r["heading_anti_climber_overlap_m"] is not None and r["heading_anti_climber_overlap_m"] <= 0
        assert a["override"] == (r["heading_end_offset_change_m"] > 0.1016 or lost)
        assert a["override"] == (r["status"] == "override")
        assert a["passed"] == (all(a["verdicts"].values()) and all(x["ok"] for x in a["vehicles"]))
    # the 40 mm case starts with the moving cab end 40 mm up: end_dz = standing - moving
    assert rows[1]["heading_max_end_offset_m"] >= 0.04 - 1e-9
    assert (tmp_path / "en15227.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    text = render(tmp_path)
    assert "## 6. EN 15227 scenarios" in text and "### Scenario 1" in text and "36 km/h, 40 mm offset" in text
    s2 = text[text.index("### Scenario 2"):text.index("### Scenario 3")]
    s3 = text[text.index("### Scenario 3"):text.index("## 7.")]
    assert "| survival space |" in s3 and "does not apply" in s3 and "standing obstacle" not in s3
    assert "secondary source" in s2 and s2.count("| scenario 2: 80 t wagon, 36 km/h |") == 4  # one row per criterion
