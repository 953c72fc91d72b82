"""``docs/VALIDATION.md`` from stored study results and the test suite's reference checks.

A tool of the source checkout over the library (not part of the installed package: it names the
checkout's test ids and reads its committed study results):

    crash-env validate --out docs                   # render only (cheap, deterministic, no simulation)
    crash-env validate --out docs --checks          # first rerun the test suite (pytest) and the conicity table
    python tools/validation_report.py --out docs    # the same, without the CLI

It needs the checkout: this file, the study CSVs in ``docs/validation/`` and, for ``--checks``,
the ``tests/`` folder beside it; ``crash_env`` must be importable (an install, or
``PYTHONPATH=src``). How to refresh the inputs after a model change: docs/studies.md.

Inputs, all in ``--results`` (default ``<out>/validation``):

- ``<study>.csv`` for table4, height, pitch, yaw, anticlimber (``crash-env study all --out
  docs/validation``), sensitivity (``crash-env study sensitivity --out docs/validation``) and
  en15227 (``crash-env study en15227 --out docs/validation``);
- ``checks.json``: the outcome of every test of the suite (``--checks`` runs pytest in this
  process with a small recording plugin, from a source checkout);
- ``conicity.json``: the equivalent conicity of the wheel-rail pairs (:func:`compute_conicity`,
  from the profiles; written with ``--checks``, or when it is missing).

The report is a pure function of those files (no clock, no paths, no simulation), so a test can
regenerate it and compare with the committed one. Every comparison with the paper is computed
from the CSVs: numbers side by side, the trend the paper states, the trend ours shows, and the
indicator that moves. Every sentence, heading and row format is in
``tools/templates/validation.md.tmpl`` (``TEMPLATE_PATH``); the functions here compute the values
that fill it and choose the blocks: the explanations of the differences quote the CSV numbers they
rest on, and where the data would contradict a sentence the sentence is not printed (see
``_explain``).
"""

from __future__ import annotations

import argparse
import functools
import json
import math
import string
import sys
from pathlib import Path
from typing import Sequence

from crash_env.files import atomic_write_bytes, template_blocks
from crash_env.plots import require_matplotlib
from crash_env.core.constants import GRAVITY as _G
from crash_env.studies.trends import paper_trends, shear_pairs, trend
from crash_env.studies import (FAILURE_TCSS, MODES, PAPER_STUDIES, PAPER_TABLE4, STUDIES, TCSS_TERMS,
                               en15227_assessment, en15227_scenario, plot_study, read_csv,
                               sensitivity_ranking)

__all__ = ["render", "collect_checks", "write_report", "main", "REFERENCE_CHECKS"]

#: the source checkout this tool belongs to (tests/, configs/, docs/)
ROOT = Path(__file__).resolve().parents[1]
#: the report's fixed text (its notes say the format)
TEMPLATE_PATH = Path(__file__).resolve().parent / "templates" / "validation.md.tmpl"


@functools.cache
def templates(path: Path = TEMPLATE_PATH) -> dict[str, string.Template]:
    """The named blocks of the template file (crash_env.files.template_blocks), read once."""
    return template_blocks(path)


def _t(block: str, /, **values) -> str:
    """``block`` of the template filled with ``values`` (every placeholder must be given)."""
    return templates()[block].substitute(values)


#: The test suite's reference checks, by subsystem: (test id prefix, what is checked, kind of
#: reference, source). The result column comes from checks.json (every parametrisation of a
#: test counted).
REFERENCE_CHECKS: tuple[tuple[str, tuple[tuple[str, str, str, str], ...]], ...] = (
    ("Vehicle (38 DOF, M K C from elements)", (
        ("tests/model/test_vehicle.py::test_mass_matrix_is_eq2_with_table_a2",
         "mass matrix equals Eq. 2 with the Table A2 inertias, entry by entry", "published value", "paper Eq. 2, Table A2"),
        ("tests/model/test_vehicle.py::test_table_a1_entry",
         "every Table A1 stiffness entry reproduced by the assembly (up to the signs lost in extraction)",
         "published value", "paper Table A1"),
        ("tests/model/test_vehicle.py::test_table_a1_disagreements_are_pinned",
         "the entries where Table A1 is incomplete (e.g. (12,12) lacks the traction rod) are pinned with the reason",
         "published value (documented difference)", "paper Table A1; docs/model-notes.md"),
        ("tests/model/test_vehicle.py::test_k_and_c_symmetric_k_psd_with_six_rigid_modes",
         "K and C symmetric, K positive semi-definite with exactly 6 rigid-body modes", "analytic", "mechanics"),
        ("tests/model/test_vehicle.py::test_carbody_bounce_frequency_against_series_springs",
         "carbody bounce frequency within 2 % of the series-spring hand value (about 1 Hz)", "analytic",
         "hand calculation"),
        ("tests/model/test_modal.py::test_bogie_yaw_against_its_hand_value",
         "bogie yaw frequency within 1 % of the Table A1 (33,33) stiffness on I_bgz", "analytic", "hand calculation"),
        ("tests/model/test_modal.py::test_every_rigid_body_like_mode_is_found_and_named",
         "18 rigid-body-like modes per car type found, named once each, ordered", "consistency", "modal analysis"),
    )),
    ("Track (modal rails, sleepers, ground)", (
        ("tests/model/test_track.py::test_static_deflection_matches_beam_on_elastic_foundation",
         "static rail deflection under a 70 kN wheel load within 5 % of the beam on elastic foundation "
         "(over a sleeper and mid-bay)", "analytic", "Winkler beam (Hetenyi)"),
        ("tests/model/test_track.py::test_static_deflection_converges_as_modes_are_added",
         "deflection error falls monotonically with the number of rail modes, below 1 % at 100 modes",
         "convergence", "Winkler beam"),
        ("tests/model/test_track.py::test_mode_shapes_are_mass_normalised",
         "rail mode shapes mass-normalised (independent quadrature, 1e-8)", "analytic", "simply supported beam"),
        ("tests/model/test_track.py::test_track_matrices_symmetric_and_positive_definite",
         "track matrices symmetric, positive definite (the ground holds the track)", "analytic", "mechanics"),
    )),
    ("Wheel-rail contact (profiles, trace line, Hertz, Polach)", (
        ("tests/model/test_profiles.py::test_s1002_flange_height_and_thickness",
         "S1002 flange height 28 mm and thickness 32.5 mm; S1002CN taken as S1002", "published value",
         "EN 13715 S1002 definition"),
        ("tests/model/test_wheel_rail_benchmarks.py::test_en15302_method_from_reference_delta_r",
         "EN 15302 conicity method from the Annex E Delta r of E1-E9: every amplitude within the Annex F band "
         "(+-min(0.05, 0.5 tan gamma_e)); amplitudes whose turning points leave the tabulated Delta r are listed",
         "published value", "EN 15302 Annexes E-F (criogenox transcription, tests/data/wheel_rail)"),
        ("tests/model/test_wheel_rail_benchmarks.py::test_en15302_profiles_to_delta_r_and_conicity",
         "EN 15302 E1-E4 profiles through the loader and contact search: Delta r in the band Annex F gives, "
         "conicity in the Annex F band, except the listed jump points (E3 tread jump 0.05 mm early, E2/E3 "
         "flange onset 0.11-0.16 mm early)", "published value", "EN 15302 Annexes D-F"),
        ("tests/model/test_wheel_rail_benchmarks.py::test_en15302_solved_roll_moves_flange_contact_earlier",
         "with the wheelset roll solved, flange contact comes 0.3-0.5 mm earlier than the zero-roll Annex E "
         "reference (why the reported conicity uses zero roll)", "published value", "EN 15302 Annex E"),
        ("tests/model/test_wheel_rail_benchmarks.py::test_manchester_a22_contact_position_and_angle",
         "Manchester A-2.2, S1002 / UIC60 1:40: contact position on the rail within 0.1 mm and angle within "
         "0.1/13 rad at 1.5-10 mm except the jump step; gauge-corner jump at 5 mm, flange at 6.5 mm as CONTACT",
         "independent computation", "Manchester benchmark (Shackleton & Iwnicki 2008), CONTACT output"),
        ("tests/model/test_contact.py::test_trace_line_equals_brute_force_minimum",
         "trace-line contact point equals a brute-force minimum gap (3e-7 m)", "independent computation", "-"),
        ("tests/model/test_contact.py::test_coned_wheels_on_knife_edge_rails_analytic_conicity",
         "equivalent conicity of coned wheels on knife-edge rails = lam / (1 - lam r0 / b) to 1e-3", "analytic",
         "derived in the test"),
        ("tests/model/test_contact.py::test_hertz_ellipse_sphere_limit",
         "Hertz ellipse of equal curvatures equals the sphere-on-plane radius (1e-3)", "analytic", "Hertz"),
        ("tests/model/test_contact.py::test_hertz_ellipse_area_against_quadrature",
         "Hertz approach against an independent quadrature (2 %)", "independent computation", "Hertz"),
        ("tests/core/test_wheel_rail.py::test_static_wheel_loads_sum_to_weight_and_hertz_penetration",
         "static wheel loads sum to the weight (1e-9); Hertz penetration G N^(2/3)", "conservation", "Hertz"),
        ("tests/core/test_wheel_rail.py::test_polach_small_creepage_equals_linear_kalker",
         "Polach at small creepage equals linear Kalker (1 %)", "published value", "Polach 2005; Kalker"),
        ("tests/core/test_wheel_rail.py::test_polach_saturates_at_mu_times_normal_force",
         "Polach saturates at mu N (1 %) and opposes the creepage", "analytic", "Coulomb limit"),
        ("tests/core/test_wheel_rail.py::test_polach_pure_spin_gives_linear_theory",
         "Polach pure spin equals the linear theory (1 %)", "published value", "Kalker linear theory"),
        ("tests/core/test_wheel_rail.py::test_separation_gives_zero_force_and_wheel_lift",
         "a lifted wheel carries no force and reports its lift (rigid rotation 5 %)", "analytic", "geometry"),
    )),
    ("Car ends (Eq. 10-20)", (
        ("tests/core/test_geometry.py::test_table3_cab_sections_match_model_md_and_eq12",
         "cab section shape coefficients equal Eq. 12 (1e-10)", "published value", "paper Eq. 12, Table 3"),
        ("tests/core/test_geometry.py::test_intermediate_parts_eq13_15_closed_forms",
         "intermediate-section parts reproduce the closed forms of Eq. 13-15 (5.5575, 6.2438, 5.4101 m)",
         "published value", "paper Eq. 13-15"),
        ("tests/core/test_geometry.py::test_general_routine_where_closed_forms_assume_feet_on_edges",
         "where Eq. 13/15 assume the perpendicular's foot on the edge, the general routine matches quadrature (1e-8)",
         "independent computation (documented difference)", "SciPy quad; docs/model-notes.md"),
        ("tests/core/test_geometry.py::test_shape_coefficient_against_quadrature",
         "shape coefficient of random polygons against quadrature (1e-8)", "independent computation", "SciPy quad"),
        ("tests/core/test_geometry.py::test_unit_square_classical_value",
         "unit square, centre load: the classical 3.5255 (1e-13)", "analytic", "Boussinesq rectangle"),
        ("tests/core/test_geometry.py::test_overlap_against_shapely",
         "section overlap area and centroid against Shapely (1e-12)", "independent computation", "Shapely"),
        ("tests/model/test_car_ends.py::test_table1_validation_body",
         "crush coefficients: lambda 0.166 and eta 0.673 of Table 1 (2 %)", "published value", "paper Table 1"),
        ("tests/model/test_car_ends.py::test_solid_body_and_fit_checkpoints",
         "solid-body limit of the fits (eta0(1) = 0.901 with the +0.439 V^4 sign)", "published value",
         "references.md 8.5"),
        ("tests/model/test_car_ends.py::test_crush_path_energy_and_permanent_set",
         "crush path: steady force eta P_max, energy and permanent set along load-unload-reload", "analytic",
         "paper Eq. 16-18"),
    )),
    ("Couplers, anti-climbers, stops (Eq. 21-23)", (
        ("tests/core/test_devices.py::test_coupler_cycle_area_equals_analytic_loop",
         "coupler load-unload loop area equals the Table 2 polygon (1e-5); reload adds nothing", "analytic",
         "paper Eq. 21, Table 2"),
        ("tests/core/test_devices.py::test_coupler_energy_identity_random_path",
         "work on a coupler = absorbed + stored along random paths with reversals (2e-5)", "conservation", "-"),
        ("tests/core/test_devices.py::test_series_heading_couplers",
         "two heading couplers in series share the stroke; energy closes (1e-4)", "analytic", "series springs"),
        ("tests/core/test_devices.py::test_instability_characteristic",
         "post-overload instability: linear drop to the residual ratio over the drop stroke", "assumed law",
         "Zhang et al. 2023 (paper Fig. 8 lost)"),
        ("tests/core/test_devices.py::test_anti_climber_eq22_and_cycle_area",
         "anti-climber force law Eq. 22 (1e-12) and cycle area", "published value", "paper Eq. 22, Table 2"),
        ("tests/core/test_devices.py::test_stops_eq23", "stop force and energy Eq. 23", "published value",
         "paper Eq. 23"),
    )),
    ("Integration (Zhai two-step)", (
        ("tests/core/test_integrators.py::test_undamped_oscillator_energy_does_not_grow_over_1e5_steps",
         "psi = phi = 1/2: an undamped oscillator gains no energy over 1e5 steps", "analytic", "references.md 1.4"),
        ("tests/core/test_integrators.py::test_weakly_unstable_parameters_do_gain_energy",
         "the same check catches the weakly unstable psi = 1/2, phi = 1/4", "analytic", "references.md 1.4"),
        ("tests/core/test_integrators.py::test_second_order_convergence_against_exact_solution",
         "halving the step quarters the error (ratio 3.5-4.5)", "convergence", "exact solution"),
        ("tests/core/test_integrators.py::test_nonlinear_two_mass_system_against_dop853",
         "nonlinear two-mass system against SciPy DOP853 (2e-3)", "independent computation", "SciPy DOP853"),
    )),
    ("TCSS metrics (Eq. 24-25)", (
        ("tests/core/test_metrics.py::test_constant_deceleration_is_recovered_exactly",
         "30 ms window mean of a constant deceleration (1e-12)", "analytic", "-"),
        ("tests/core/test_metrics.py::test_half_sine_pulse_against_the_analytic_window_mean",
         "30 ms window mean of a half-sine pulse against its analytic value", "analytic", "-"),
        ("tests/core/test_metrics.py::test_vss_and_tcss_follow_eq_24_25", "VSS and TCSS follow Eq. 24-25",
         "published value", "paper Eq. 24-25"),
    )),
    ("Collision simulation (end to end)", (
        ("tests/sim/test_simulation.py::test_paper_energy_balance_closes_within_one_percent",
         "paper scenario: energy balance closes within 1 % of the initial kinetic energy", "conservation", "-"),
        ("tests/sim/test_simulation.py::test_energy_balance_error_shrinks_with_the_step",
         "halving the step at least halves the balance residual (integration error, not a leak)", "convergence", "-"),
        ("tests/sim/test_simulation.py::test_momentum_conserved_with_internal_forces_only",
         "longitudinal creep off: momentum conserved to 1e-9", "conservation", "-"),
        ("tests/sim/test_simulation.py::test_halving_the_time_step_changes_tcss_and_indicators_below_one_percent",
         "paper scenario: halving the step changes TCSS and every indicator by < 1 %", "convergence", "-"),
        ("tests/sim/test_simulation.py::test_standing_train_stays_in_equilibrium",
         "static start is an equilibrium: nothing moves beyond 1e-8 m over 0.3 s; wheel loads carry the weight",
         "analytic", "statics"),
        ("tests/sim/test_simulation.py::test_symmetric_case_has_no_lateral_motion",
         "no yaw, no offset: no lateral motion above round-off", "symmetry", "-"),
        ("tests/sim/test_simulation.py::test_mirrored_yaw_gives_mirrored_lateral_motion",
         "+yaw and -yaw give mirrored lateral motion and the same TCSS (1e-9)", "symmetry", "-"),
        ("tests/sim/test_simulation.py::test_two_cars_through_one_coupler_match_scipy",
         "two cars through one coupler pair (longitudinal) against SciPy DOP853 written independently (2e-3 m/s)",
         "independent computation", "SciPy DOP853"),
        ("tests/sim/test_simulation.py::test_same_input_gives_identical_result", "bitwise determinism",
         "consistency", "-"),
    )),
)


# ---- checks.json ---------------------------------------------------------------------------------
#: pytest arguments of --checks beyond -q: those of the README's test command (two xdist workers)
SUITE_ARGS = ("-n", "2")


class _Recorder:
    def __init__(self):
        self.tests: dict[str, dict] = {}

    def pytest_runtest_logreport(self, report):
        entry = self.tests.setdefault(report.nodeid, {"outcome": "passed", "duration_s": 0.0})
        entry["duration_s"] += report.duration  # setup + call + teardown, as --durations lists them
        if report.when == "call" or (report.when == "setup" and report.outcome != "passed"):
            if report.outcome == "failed" or entry["outcome"] == "passed":
                entry["outcome"] = "skipped" if report.skipped else report.outcome
        elif report.when == "teardown" and report.outcome == "failed":
            entry["outcome"] = "failed"


def collect_checks(root: str | Path | None = None, extra_args: Sequence[str] = ()) -> dict:
    """Run the whole test suite (pytest, in this process) and return every test's outcome and
    duration (setup, call and teardown together; a shared fixture counts in the first test that
    uses it) and the suite's wall time."""
    import platform
    import time

    import pytest

    root = Path(root) if root is not None else ROOT
    tests = root / "tests"
    if not tests.is_dir():
        raise FileNotFoundError(f"{tests}: --checks needs a source checkout with its tests/ folder")
    rec = _Recorder()
    start = time.perf_counter()
    code = pytest.main([str(tests), "-q", "-p", "no:cacheprovider", *extra_args], plugins=[rec])
    wall = time.perf_counter() - start
    rel = {}
    for nodeid, e in rec.tests.items():
        rel[nodeid if nodeid.startswith("tests/") else "tests/" + nodeid.split("tests/", 1)[-1]] = e
    counts: dict[str, int] = {}
    for e in rel.values():
        counts[e["outcome"]] = counts.get(e["outcome"], 0) + 1
    import numba
    import numpy

    return {"exit_code": int(code), "counts": dict(sorted(counts.items())), "wall_s": round(wall, 1),
            "pytest_args": ["-q", *extra_args],
            "environment": {"python": platform.python_version(), "numpy": numpy.__version__,
                            "numba": numba.__version__, "pytest": pytest.__version__},
            "tests": dict(sorted((k, {"outcome": v["outcome"], "duration_s": round(v["duration_s"], 3)})
                                 for k, v in rel.items()))}


# ---- helpers -------------------------------------------------------------------------------------
def _fmt(x, nd=2) -> str:
    if x is None or (isinstance(x, float) and not math.isfinite(x)):
        return "-"
    return f"{x:.{nd}f}"


def _rows(results: Path, name: str) -> list[dict] | None:
    p = results / f"{name}.csv"
    return read_csv(p) if p.is_file() else None


def _ok(rows) -> list[dict]:
    return [r for r in rows if r.get("tcss") is not None]


def _by_mode(rows, mode) -> list[dict]:
    return [r for r in rows if r["mode"] == mode]


def _show(r) -> str:
    return _fmt(r["tcss"]) if r.get("tcss") is not None else r["status"]


def _mover(rows) -> tuple[str, float]:
    """The indicator whose TCSS contribution changes most over the rows, and its range."""
    best = ("-", 0.0)
    for k, lab in TCSS_TERMS:
        vals = [r[k] for r in rows if r.get(k) is not None]
        if vals and max(vals) - min(vals) > best[1]:
            best = (lab, max(vals) - min(vals))
    return best


def _verdict(ok: bool | None) -> str:
    return _t("verdict.none" if ok is None else "verdict.agrees" if ok else "verdict.disagrees")


# ---- rendering -----------------------------------------------------------------------------------
def render(results: str | Path = "docs/validation") -> str:
    """The Markdown report from the files in ``results`` (deterministic)."""
    results = Path(results)
    data = {n: _rows(results, n) for n in (*PAPER_STUDIES, "sensitivity", "en15227")}
    checks_path = results / "checks.json"
    checks = json.loads(checks_path.read_text(encoding="utf-8")) if checks_path.is_file() else None
    out: list[str] = [_t("head"), ""]
    out += _summary(data, checks)
    out += _checks_section(checks)
    out += _conicity_section(results)
    out += _studies_section(data)
    out += _explain(data)
    out += _sensitivity_section(data.get("sensitivity"))
    out += _robustness_section(results / "robustness" / "robustness.json", data)
    out += _uncertainty_section(results / "uncertainty")
    out += _en15227_section(data.get("en15227"))
    out += _limits()
    text = "\n".join(out).rstrip() + "\n"
    return text


def _base_row(data) -> dict | None:
    """The paper design (Table 4 scheme 4 = Table 2 values) with the config's instability mode."""
    rows = data.get("table4")
    if rows:
        for r in rows:
            if r.get("scheme") == 4 and r["mode"] == "instability":
                return r
    return None


def _summary(data, checks) -> list[str]:
    out = [_t("summary.head"), ""]
    rows = [r for n in PAPER_STUDIES for r in (data.get(n) or [])]
    cfgs = sorted({(r["config"], r["config_hash"]) for r in rows})
    if cfgs:
        out.append(_t("summary.runs", configs=", ".join(_t("summary.config", config=c, hash=h) for c, h in cfgs),
                      cases=len(rows), scored=len(_ok(rows))))
    b = _base_row(data)
    if b is not None:
        out.append(_t("summary.paper_design", tcss=_fmt(b["tcss"]), tcss_moving=_fmt(b.get("tcss_moving")),
                      wheel_lift=_fmt(b["tcss_wheel_lift"]), crush=_fmt(b["tcss_crush"]),
                      acceleration=_fmt(b["tcss_acceleration"])))
    verdicts = _trend_verdicts(data)
    if verdicts:
        out.append(_t("summary.trends", agree=sum(1 for v in verdicts if v[2] is True),
                      disagree=sum(1 for v in verdicts if v[2] is False)))
    if checks is not None:
        c = checks["counts"]
        out.append(_t("summary.tests", passed=c.get("passed", 0), failed=c.get("failed", 0),
                      skipped=c.get("skipped", 0)))
    s = data.get("sensitivity")
    if s:
        ranked = sensitivity_ranking(s)
        if ranked:
            out.append(_t("summary.sensitivity", top="; ".join(
                _t("summary.parameter", name=e["name"], effect=_fmt(e["max_abs"])) for e in ranked[:3])))
    out.append("")
    return out


def _checks_section(checks) -> list[str]:
    out = [_t("checks.head"), ""]
    if checks is None:
        return out + [_t("checks.missing"), ""]
    env = checks.get("environment", {})
    out.append(_t("checks.intro", python=env.get("python", "?"), numpy=env.get("numpy", "?"),
                  numba=env.get("numba", "?")))
    out.append("")
    tests = checks["tests"]
    for subsystem, items in REFERENCE_CHECKS:
        out.append(_t("checks.table", subsystem=subsystem))
        for prefix, what, kind, source in items:
            hits = [v["outcome"] for k, v in tests.items() if k == prefix or k.startswith(prefix + "[")]
            if not hits:
                res = _t("checks.not_run")
            else:
                n_pass = hits.count("passed")
                res = _t("checks.pass" if n_pass == len(hits) else "checks.fail" if "failed" in hits
                         else "checks.skipped")
                if len(hits) > 1:
                    res += _t("checks.count", passed=n_pass, runs=len(hits))
            out.append(_t("checks.row", what=what, test=prefix.split("::")[-1], kind=kind, source=source,
                          result=res))
        out.append("")
    modules: dict[str, dict[str, int]] = {}
    for k, v in tests.items():
        m = k.split("::")[0]
        modules.setdefault(m, {}).setdefault(v["outcome"], 0)
        modules[m][v["outcome"]] += 1
    out.append(_t("checks.modules"))
    for m, c in sorted(modules.items()):
        out.append(_t("checks.module_row", module=m, passed=c.get("passed", 0), failed=c.get("failed", 0),
                      skipped=c.get("skipped", 0)))
    out.append("")
    return out


#: wheel-rail pairs of the conicity section: (label, wheel, rail, back-to-back [m]); gauge 1435 mm,
#: cant 1:40, 460 mm wheels; the first is replaced by the paper config's pair
CONICITY_PAIRS = (
    ("paper config", None, None, None),
    ("S1002 / UIC60 1:40, 1360 mm", "S1002", "UIC60", 1.360),
    ("S1002 / UIC60 1:40, 1353 mm", "S1002", "UIC60", 1.353),
    ("S1002CN / CHN60 (approx.) 1:40, 1353 mm", "S1002CN", "CHN60", 1.353),
    ("S1002CN / CHN60 (approx.) 1:40, 1360 mm", "S1002CN", "CHN60", 1.360),
    ("S1002CN / 60N 1:40, 1353 mm", "S1002CN", "60N", 1.353),
    ("S1002CN / 60N 1:40, 1360 mm", "S1002CN", "60N", 1.360),
)
CONICITY_AMPLITUDES_MM = (1, 2, 3, 4, 5, 6, 7)


def compute_conicity(config_path: str | Path | None = None) -> dict:
    """Equivalent conicity (EN 15302 method, zero-roll Delta r; and at 3 mm with the roll solved)
    of CONICITY_PAIRS, written by ``main`` to ``<results>/conicity.json``."""
    import numpy as np

    from crash_env.config import load_config
    from crash_env.model import contact as C
    from crash_env.model.profiles import rail_profile, wheel_profile

    cfg = load_config(config_path or ROOT / "configs" / "paper.yaml")
    wr = cfg.wheel_rail
    r0 = next(iter(cfg.bogie_types.values())).wheel_radius
    amps = np.array(CONICITY_AMPLITUDES_MM) * 1e-3
    rows = []
    for label, w, r, b in CONICITY_PAIRS:
        if w is None:
            w, r, b = wr.wheel_profile, wr.rail_profile, wr.flange_back_distance
            label = f"paper config: {w} / {r}, {b * 1e3:.0f} mm"
        geo = C.pair_geometry(wheel_profile(w), rail_profile(r), r0, b, cfg.track.gauge, cfg.track.rail_cant,
                          wr.tread_type, wr.shear_modulus, wr.poisson_ratio)
        g = C.conicity_of(geo, amps)
        g_roll = C.conicity_of(geo, 0.003, solve_roll=True, step=1e-4)
        centred = C.rolling_radius_difference(geo, np.zeros(1), solve_roll=False)

        rows.append({"pair": label, "wheel": w, "rail": r, "back_to_back_m": b,
                     "conicity": [None if not np.isfinite(x) else round(float(x), 4) for x in g],
                     "conicity_3mm_solved_roll": round(float(g_roll), 4),
                     "centred_contact_s_mm": round(float(centred["s_left"][0]) * 1e3, 2)})
    return {"gauge_m": cfg.track.gauge, "rail_cant_rad": cfg.track.rail_cant, "wheel_radius_m": r0,
            "amplitudes_mm": list(CONICITY_AMPLITUDES_MM), "pairs": rows}


def _conicity_section(results: Path) -> list[str]:
    out = [_t("conicity.head"), ""]
    path = Path(results) / "conicity.json"
    if not path.is_file():
        return out + [_t("conicity.missing"), ""]
    d = json.loads(path.read_text(encoding="utf-8"))
    amps = d["amplitudes_mm"]
    out += [_t("conicity.intro", gauge=f"{d['gauge_m'] * 1e3:.0f}", cant=f"{d['rail_cant_rad']:g}",
                  radius=f"{d['wheel_radius_m'] * 1e3:.0f}"), "",
            _t("conicity.table", amplitudes=" | ".join(_t("conicity.amplitude", amplitude=a) for a in amps)),
            "|---|" + "---|" * (len(amps) + 2)]
    for r in d["pairs"]:
        out.append(_t("conicity.row", pair=r["pair"],
                      conicity=" | ".join("-" if v is None else f"{v:.3f}" for v in r["conicity"]),
                      solved=f"{r['conicity_3mm_solved_roll']:.3f}", centred=f"{r['centred_contact_s_mm']:+.1f}"))
    out += [_t("conicity.why"), ""]
    return out


def _trend_verdicts(data) -> list[tuple[str, str, bool | None, str]]:
    """(study, paper's statement, agrees?, ours) for each stated trend with data
    (:func:`crash_env.studies.trends.paper_trends` in this report's words)."""
    return [(c.study, c.statement, c.holds, c.ours) for c in paper_trends(data, text=_t, show=_show)]


def _studies_section(data) -> list[str]:
    out = [_t("studies.intro"), ""]
    verdicts = _trend_verdicts(data)
    if verdicts:
        out.append(_t("studies.trends"))
        for study, stmt, ok, ours in verdicts:
            out.append(_t("studies.trend_row", study=study, statement=stmt, ours=ours, verdict=_verdict(ok)))
        out.append("")
    for name in PAPER_STUDIES:
        st = STUDIES[name]
        rows = data.get(name)
        out += [_t("studies.study", name=name, title=st.title), ""]
        if not rows:
            out += [_t("not_run", study=name), ""]
            continue
        out.append(_t("studies.paper", trend=st.paper_trend))
        out.append("")
        if name == "table4":
            out.append(_t("studies.table4"))
            for s in range(1, 7):
                ri = [r for r in rows if r.get("scheme") == s and r["mode"] == "instability"]
                rs = [r for r in rows if r.get("scheme") == s and r["mode"] == "shear"]
                out.append(_t("studies.table4_row", scheme=s, tube=(ri or rs)[0]["label"] if (ri or rs) else "-",
                              instability=_both(ri[0]) if ri else "-", paper_instability=f"{PAPER_TABLE4['instability'][s - 1]:.2f}",
                              shear=_both(rs[0]) if rs else "-", paper_shear=f"{PAPER_TABLE4['shear'][s - 1]:.2f}"))
            for m in MODES:
                ys = [r["tcss"] for r in _by_mode(rows, m) if r["tcss"] is not None]
                if ys:
                    p = PAPER_TABLE4[m]
                    out.append("")
                    out.append(_t("studies.table4_span", mode=m, span=_fmt(max(ys) - min(ys)), mean=_fmt(sum(ys) / len(ys)),
                                  paper_span=_fmt(max(p) - min(p)), paper_mean=_fmt(sum(p) / len(p))))
            out.append("")
        out.append(_t("studies.table"))
        for r in rows:
            def mm(key, nd):
                return _fmt(None if r.get(key) is None else r[key] * 1e3, nd)
            out.append(_t(
                "studies.row", label=r["label"], mode=r["mode"], status=r["status"], tcss=_fmt(r["tcss"]),
                tcss_moving=_fmt(r.get("tcss_moving")), wheel_lift=_fmt(r["tcss_wheel_lift"]), crush=_fmt(r["tcss_crush"]),
                acceleration=_fmt(r["tcss_acceleration"]), lead_lift=mm("lead_moving_wheel_lift_m", 0),
                lead_crush=mm("lead_moving_crush_m", 0),
                lead_acceleration=_fmt(None if r.get("lead_moving_acceleration_m_s2") is None
                                       else r["lead_moving_acceleration_m_s2"] / _G),
                lead_pitch=mm("lead_moving_max_pitch_rad", 1), max_lift=mm("max_wheel_lift_m", 0),
                car=r.get("max_wheel_lift_car") or "-"))
        out.append("")
        for m in MODES:
            rr = _ok(_by_mode(rows, m))
            if len(rr) > 1:
                lab, span = _mover(rr)
                pit = [r["lead_moving_max_pitch_rad"] * 1e3 for r in rr if r.get("lead_moving_max_pitch_rad") is not None]
                nf = len(_by_mode(rows, m)) - len(rr)
                out.append(_t(
                    "studies.mover", mode=m, failed_note=_t("studies.mover.failed", failed=nf) if nf else "",
                    trend=trend([r["tcss"] for r in rr]),
                    span=_fmt(max(r["tcss"] for r in rr) - min(r["tcss"] for r in rr), 3), term=lab,
                    term_span=_fmt(span, 3),
                    pitch_note=_t("studies.mover.pitch", low=_fmt(min(pit), 1), high=_fmt(max(pit), 1)) if pit else ""))
        bal = [abs(r["energy_balance_error"]) for r in rows if r.get("energy_balance_error") is not None]
        if bal:
            out.append(_t("studies.energy", error=f"{100 * max(bal):.2f}"))
        out += ["", _t("figure", study=name), ""]
    return out


def _vehicles(r) -> list[dict]:
    v = r.get("vehicles")
    if isinstance(v, str):
        import json

        v = json.loads(v)
    return v or []


def _explain(data) -> list[str]:
    """Section 4: why our numbers differ from the paper's; every number from the CSVs."""
    out = [_t("explain.head"), ""]
    b = _base_row(data)
    if b is None:
        return out + [_t("explain.no_table4"), ""]
    rows4 = data.get("table4") or []
    bs = next((r for r in rows4 if r.get("scheme") == 4 and r["mode"] == "shear"), None)
    veh = _vehicles(b)
    n_v = len([v for v in veh if v.get("in_tcss", True)]) or len(veh)
    lim_c, lim_a = b.get("crush_limit_m"), b.get("acceleration_limit_m_s2")
    above = [v for v in veh if (v.get("vss") or 0.0) > 0.0]
    out.append(_t(
        "explain.absolute", tcss=_fmt(b["tcss"]), vehicles=n_v, wheel_lift=_fmt(b["tcss_wheel_lift"]),
        crush=_fmt(b["tcss_crush"]), acceleration=_fmt(b["tcss_acceleration"]),
        max_lift=_fmt((b.get("max_wheel_lift_m") or 0.0) * 1e3, 1), lift_limit=_fmt(b["wheel_lift_limit_m"] * 1e3, 0),
        above=(", ".join(_t("explain.positive_vss", name=v["name"], vss=_fmt(v["vss"]), crush=_fmt(v["crush_m"] * 1e3, 0))
                         for v in above) if above else _t("explain.no_vehicle")),
        lift_mechanism=(_t("explain.lift_mechanism", time=_fmt(bs["end_time_s"]))
                        if bs and bs.get("status") == "derailed" and bs.get("end_time_s") else ""),
        lead_crush=_fmt(b["lead_moving_crush_m"] * 1e3, 0), crush_limit=_fmt(lim_c * 1e3, 0) if lim_c else "-",
        max_acceleration=_fmt(max((v["acceleration_m_s2"] for v in veh), default=0.0) / _G),
        acceleration_limit=_fmt(lim_a / _G if lim_a else None),
        over_acceleration=(", ".join(v["name"] for v in veh if lim_a and v["acceleration_m_s2"] > lim_a)
                           or _t("explain.no_vehicle"))))
    out.append("")

    # 4.2 overload modes
    rows = [r for n in PAPER_STUDIES for r in (data.get(n) or [])]
    comp = [r["intermediate_coupler_max_compression_m"] for r in rows
            if r.get("intermediate_coupler_max_compression_m") is not None]
    pairs = [p for n in PAPER_STUDIES for p in shear_pairs(data.get(n) or [])]
    if pairs and b is not None:
        higher = sum(1 for a, c in pairs if c > a)
        derailed_shear = sum(1 for a, c in pairs if c >= FAILURE_TCSS)
        bsx = bs or {}
        out.append(_t(
            "explain.overload", compression=_fmt(max(comp), 3), higher=higher, pairs=len(pairs),
            derailed_note=_t("explain.derailed_note", derailed=derailed_shear) if derailed_shear else "",
            shear_design=_fmt(bsx.get("tcss")) if bsx.get("tcss") is not None else bsx.get("status", "-"),
            tcss=_fmt(b["tcss"]), shear_pitch=_fmt((bsx.get("lead_moving_max_pitch_rad") or 0.0) * 1e3, 1),
            instability_pitch=_fmt((b.get("lead_moving_max_pitch_rad") or 0.0) * 1e3, 1),
            at_time=(_t("explain.at_time", time=_fmt(bsx["end_time_s"]))
                     if bsx.get("status") == "derailed" and bsx.get("end_time_s") else ""),
            instability_lift=_fmt((b.get("max_wheel_lift_m") or 0.0) * 1e3, 1)))
        out.append("")

    # 4.3 failed runs and wheels above the flange
    failed = [r for r in rows if r.get("tcss") is None]
    out += [_t("explain.failed_head"), ""]
    if failed:
        by: dict[str, list[str]] = {}
        for r in failed:
            lead = "moving" if (r.get("lead_moving_wheel_lift_m") or 0) >= (r.get("lead_standing_wheel_lift_m") or 0) \
                else "standing"
            lift_ = r.get(f"lead_{lead}_wheel_lift_m") or 0.0
            by.setdefault(_t("explain.failed_group", study=r["study"], mode=r["mode"]), []).append(
                _t("explain.failed_run", label=r["label"], status=r["status"], time=_fmt(r["end_time_s"]), lead=lead,
                   lift=_fmt(lift_ * 1e3, 0)))
        out.append(_t("explain.failed", failed=len(failed), runs=len(rows),
                      groups="; ".join(_t("explain.failed_list", group=k, runs=", ".join(v)) for k, v in by.items())))
        out.append("")
        out.append(_t("explain.derailed"))
        out.append("")
    else:
        out.append(_t("explain.all_scored", runs=len(rows)))
        out.append("")
    out += [_t("explain.missing", moving_alone=(_t("explain.moving_alone", tcss=_fmt(b.get("tcss_moving")))
                                                if b.get("tcss_moving") is not None else _t("explain.moving_reading"))),
            ""]
    return out


def _sensitivity_section(rows) -> list[str]:
    out = [_t("sensitivity.head"), ""]
    if not rows:
        return out + [_t("not_run", study="sensitivity"), ""]
    base = [r for r in rows if r.get("side") == "base"]
    mode = base[0]["mode"] if base else ""
    out.append(_t("sensitivity.intro", mode_note=_t("sensitivity.mode", mode=mode) if mode else ""))
    out.append("")
    if base:
        out.append(_t("sensitivity.base", tcss=_fmt(base[0]["tcss"]), wheel_lift=_fmt(base[0]["tcss_wheel_lift"]),
                      crush=_fmt(base[0]["tcss_crush"]), acceleration=_fmt(base[0]["tcss_acceleration"])))
        out.append("")
    out.append(_t("sensitivity.table"))
    for i, e in enumerate(sensitivity_ranking(rows), start=1):
        def d(side):
            v = e.get(f"d_{side}")
            return _fmt(v) if v is not None else e.get(f"status_{side}", "-")
        moves = (_t("sensitivity.moves", indicator=e["indicator"], change=_fmt(e["indicator_change"]))
                 if e["max_abs"] >= 1e-6 else _t("sensitivity.no_move"))
        out.append(_t("sensitivity.row", rank=i, name=e["name"], low=_g(e.get("v_low")), high=_g(e.get("v_high")),
                      d_low=d("low"), d_high=d("high"), moves=moves, note=e.get("note") or ""))
    out.append("")
    zero = [e["name"] for e in sensitivity_ranking(rows) if e["max_abs"] < 1e-6]
    if zero:
        out.append(_t("sensitivity.no_effect", names=", ".join(zero)))
        out.append("")
    diag = [r for r in rows if r.get("side") == "diagnostic"]
    if diag:
        out.append(_t("sensitivity.diagnostics"))
        for r in diag:
            lift = r.get("max_wheel_lift_m")
            out.append(_t("sensitivity.diagnostic_row", label=r["label"], status=r["status"], tcss=_fmt(r["tcss"]),
                          wheel_lift=_fmt(r["tcss_wheel_lift"]), crush=_fmt(r["tcss_crush"]),
                          acceleration=_fmt(r["tcss_acceleration"]), max_lift="-" if lift is None else _fmt(lift * 1e3, 1),
                          car=_t("sensitivity.lift_car", car=r["max_wheel_lift_car"])
                          if r.get("max_wheel_lift_car") and lift else ""))
        out.append("")
        shear = {r["label"]: r.get("max_wheel_lift_m") for r in diag if r["label"].startswith("shear")}
        if shear.get("shear mode") is not None:
            out.append(_t("sensitivity.shear"))
            out.append("")
    out += [_t("figure", study="sensitivity"), ""]
    return out


def _robustness_section(path: Path, data_paper) -> list[str]:
    """Section 5a from the robustness study's JSON (crash_env.studies.robustness); the trends
    worded and ordered as section 3's (``data_paper``: the paper studies' rows)."""
    from crash_env.studies.robustness import HEADLINES

    out = [_t("robustness.head"), ""]
    data = json.loads(path.read_text(encoding="utf-8")) if path.is_file() else {}
    if "trends" not in data:
        return out + [_t("robustness.missing"), ""]
    st = data["settings"]
    worded = {c.id: c.statement for c in paper_trends(data_paper, text=_t, show=_show)}
    order = list(worded) + sorted(set(data["trends"]) - set(worded))
    trends = {tid: {**data["trends"][tid], "statement": worded.get(tid, data["trends"][tid]["statement"])}
              for tid in order if tid in data["trends"]}
    heads = {hid: data["headlines"][hid] for hid in HEADLINES if hid in data["headlines"]}
    groups = [("headlines", heads), ("trends", trends)]
    paper_nominal = "the trends' verdicts are those of section 3's table"
    out += [_t("robustness.intro", n=st["samples"], inputs=len(st["inputs"]), fidelity=st["fidelity"],
               runs=len(st["cases"]) * (st["samples"] + 1), refused=data["runs_refused"],
               nominal_note=paper_nominal, fingerprint=st["model_fingerprint"]), ""]
    out.append(_t("robustness.table"))
    for _, group in groups:
        for vid, v in group.items():
            lo, hi = v["interval"]
            by = (_t("robustness.by", input=v["decided_by"], ks=f"{v['ks']:.2f}", p=f"{v['p_value']:.2g}")
                  if v["decided_by"] is not None else "")
            nominal = "-" if v.get("nominal") is None else ("holds" if v["nominal"] else "fails")
            out.append(_t("robustness.row", id=vid, statement=v["statement"], nominal=nominal, holds=v["holds"],
                          n=v["n"], fraction=f"{v['fraction']:.2f}", lo=f"{lo:.2f}", hi=f"{hi:.2f}",
                          cls=f"**{v['class']}**", by=by))
    out.append("")
    out.append(_t("robustness.spread"))
    for vid, sp in ((h, data["headline_spread"][h]) for h in heads if h in data["headline_spread"]):
        def cell(k, scale=1.0, nd=2):
            s = sp[k]
            return "-" if not s["n"] else (f"{_fmt(s['median'] * scale, nd)} ({_fmt(s['p5'] * scale, nd)}-"
                                           f"{_fmt(s['p95'] * scale, nd)}; {s['n']} runs)")
        out.append(_t("robustness.spread_row", id=vid, tcss=cell("tcss"), lift=cell("max_wheel_lift_m", 1e3, 1),
                      override=cell("override_motion_m", 1e3, 1)))
    out.append("")
    ranked = data["measure_first"]
    if ranked:
        out.append(_t("robustness.measure", ranking="; ".join(
            _t("robustness.measure_item", input=m["input"], verdicts=", ".join(m["decides"])) for m in ranked)))
    else:
        out.append(_t("robustness.measure_none"))
    return out + [""]


def _uncertainty_section(folder: Path) -> list[str]:
    """Section 5b from the uncertainty study's summary.json and indices.json."""
    out = [_t("uncertainty.head"), ""]
    if not (folder / "summary.json").is_file() or not (folder / "indices.json").is_file():
        return out + [_t("uncertainty.missing"), ""]
    summary = json.loads((folder / "summary.json").read_text(encoding="utf-8"))
    indices = json.loads((folder / "indices.json").read_text(encoding="utf-8"))
    st = summary["settings"]
    runs = sum(1 for _ in open(folder / "uncertainty.csv", encoding="utf-8")) - 1 if (folder / "uncertainty.csv").is_file() else 0
    out += [_t("uncertainty.intro", trajectories=st["trajectories"], sobol_n=st["sobol_n"], top=st["top"],
               paper_check=st["paper_check"], fidelity=st["fidelity"], runs=runs, fingerprint=st["model_fingerprint"],
               inputs=len(st["inputs"]),
               failure_flag="" if st.get("tcss_failure") is None else f" --tcss-failure {st['tcss_failure']:g}",
               failure_note="" if st.get("tcss_failure") is None else
               f" A run without a TCSS counts as TCSS {st['tcss_failure']:g} in the TCSS's indices, as the design "
               "search scores it: they say what decides a scored run against a failed one, and their intervals "
               "are as wide as that jump makes them."), ""]

    def prob(f):
        return "-" if not f or not f["n"] else f"{f['p']:.2f} ({f['ci95'][0]:.2f}-{f['ci95'][1]:.2f})"

    out.append(_t("uncertainty.spread"))
    for mode, m in summary["modes"].items():
        a = m["all_inputs"]
        t = a["tcss"]
        fp = a["failure_probability"]
        out.append(_t("uncertainty.spread_row", mode=mode, scored=f"{a['fraction_scored']:.2f}",
                      tcss="-" if not t["n"] else f"{t['median']:.2f} ({t['p5']:.2f}-{t['p95']:.2f}), {t['n']} runs",
                      derailment=prob(fp.get("derailment")), override=prob(fp.get("override")),
                      survival=prob(fp.get("survival_space"))))
    out += ["", _t("uncertainty.indices")]
    for mode, per in indices.get("sobol", {}).items():
        for output, ranked in per.items():
            cells = [f"{e['input']} {e['ST']:.2f} +/- {e['ST_conf']:.2f}" for e in ranked[:3]]
            cells += ["-"] * (3 - len(cells))
            out.append(_t("uncertainty.indices_row", mode=mode, output=output, first=cells[0], second=cells[1],
                          third=cells[2]))
    out.append("")
    checks = [(mode, m["paper_check"]) for mode, m in summary["modes"].items() if m.get("paper_check")]
    if checks:
        rows = []
        for mode, pc in checks:
            fp = pc["failure_probability"]
            rho = "-" if pc.get("spearman_tcss") is None else f"{pc['spearman_tcss']:.3f}"
            r = pc.get("spearman_tcss")
            rho_ok = _t("uncertainty.rho_none") if r is None else _t("uncertainty.rho_ok" if r >= 0.9 else "uncertainty.rho_low")

            def overlap(name):
                a, b = fp[name]["fast"], fp[name]["paper"]
                return not a["n"] or not b["n"] or (a["ci95"][0] <= b["ci95"][1] and b["ci95"][0] <= a["ci95"][1])

            p_ok = _t("uncertainty.p_ok" if all(overlap(k) for k in ("derailment", "override")) else "uncertainty.p_apart")
            rows.append(_t("uncertainty.paper_mode", mode=mode, rho=rho, scored=pc["scored_both"],
                           rho_ok=rho_ok.strip(), p_ok=p_ok.strip(),
                           pd_fast=prob(fp["derailment"]["fast"]), pd_paper=prob(fp["derailment"]["paper"]),
                           po_fast=prob(fp["override"]["fast"]), po_paper=prob(fp["override"]["paper"])).strip())
        out += [_t("uncertainty.paper", runs=sum(pc["runs"] for _, pc in checks), rows="; ".join(rows)), ""]
    return out


def _both(r) -> str:
    """TCSS of both trainsets / of the moving trainset (``-`` where the CSV has no such column)."""
    return _t("both", both=_fmt(r.get("tcss")), moving=_fmt(r.get("tcss_moving")))


def _en15227_section(rows) -> list[str]:
    """Section 6, scenario by scenario (the scenario of a row: ``en15227_scenario`` of its case key)."""
    out = [_t("en15227.head"), ""]
    if not rows:
        return out + [_t("not_run", study="en15227"), ""]
    s1 = [r for r in rows if en15227_scenario(r["case"]) == 1]
    s2 = [r for r in rows if en15227_scenario(r["case"]) == 2]
    out += _en15227_scenario1(s1) if s1 else [_t("en15227.s1_head"), "", _t("not_run", study="en15227"), ""]
    out += _en15227_scenario2(s2)
    out += _en15227_scenario3([r for r in rows if en15227_scenario(r["case"]) == 3])
    return out


_CRITERIA = ("override", "derailment", "survival_space", "deceleration")


def _en15227_scenario2(rows, s: str = "s2") -> list[str]:
    """Scenario 2 (the wagon; ``s`` "s3": scenario 3, the obstacle): per case the result's verdict
    per criterion (value, limit, where: the vehicle or interface), then the vehicles against the
    TCSS limits."""
    out = [_t(f"en15227.{s}_head"), ""]
    if not rows:
        return out + [_t(f"en15227.{s}_not_run"), ""]
    out += [_t(f"en15227.{s}_intro", note=rows[0].get("note") or ""), "", _t("en15227.s2_table")]
    assessed = [(r, en15227_assessment(r)) for r in rows]
    for r, a in assessed:
        verdicts = json.loads(r.get("verdicts") or "{}")
        for c in _CRITERIA:
            v = verdicts.get(c) or {}
            scale, unit = (1 / _G, "g") if c == "deceleration" else (1e3, "mm")
            val, lim = v.get("value"), v.get("limit")
            out.append(_t("en15227.s2_row", label=r["label"], status=r["status"], criterion=c.replace("_", " "),
                          value=_fmt(None if val is None else val * scale, 2), unit=unit,
                          limit=_fmt(None if lim is None else lim * scale, 2), where=v.get("where") or "-",
                          verdict=_t("en15227.pass" if v.get("passed") else "en15227.fail")))
    out.append("")
    out += _en15227_vehicles(assessed)
    return out


def _en15227_scenario3(rows) -> list[str]:
    """Scenario 3 (the obstacle): as scenario 2; override is reported within the moving unit only."""
    return _en15227_scenario2(rows, "s3")


def _en15227_vehicles(assessed) -> list[str]:
    out = []
    for r, a in assessed:
        if r.get("side") == "diagnostic":
            continue
        out.append(_t("en15227.vehicles", label=r["label"]))
        for v in a["vehicles"]:
            def cell(x, scale, ok, nd):
                return _fmt(None if x is None else x * scale, nd) + ("" if ok else _t("en15227.over"))
            out.append(_t("en15227.vehicle_row", name=v["name"],
                          wheel_lift=cell(v["wheel_lift_m"], 1e3, v["wheel_lift_ok"], 1),
                          crush=cell(v["crush_m"], 1e3, v["crush_ok"], 1),
                          acceleration=cell(v["acceleration_m_s2"], 1 / _G, v["acceleration_ok"], 2),
                          verdict=_t("en15227.vehicle_pass" if v["ok"] else "en15227.vehicle_fail")))
        out.append("")
    return out


def _en15227_scenario1(rows) -> list[str]:
    out = [_t("en15227.s1_head"), ""]
    r0 = rows[0]
    out.append(_t("en15227.intro", lift_limit=_fmt(r0["wheel_lift_limit_m"] * 1e3, 1),
                  crush_limit=_fmt(r0["crush_limit_m"] * 1e3, 0),
                  acceleration_limit=_fmt(r0["acceleration_limit_m_s2"] / _G, 1)))
    out.append("")
    out.append(_t("en15227.table"))
    assessed = [(r, en15227_assessment(r)) for r in rows]
    for r, a in assessed:
        move, top = a["offset_change_m"], a["offset_max_m"]
        out.append(_t("en15227.row", label=r["label"], status=r["status"], tcss=_both(r),
                      offset_change=_fmt(None if move is None else move * 1e3, 1),
                      offset_max=_fmt(None if top is None else top * 1e3, 1),
                      override=_t("en15227.yes" if a["override"] else "en15227.no"),
                      verdict=_t("en15227.pass" if a["passed"] else "en15227.fail")))
    out.append("")
    kinked = [(r, a) for r, a in assessed if r.get("side") != "diagnostic" and a["override"]]
    diag = [(r, a) for r, a in assessed if r.get("side") == "diagnostic"]
    held = [(r, a) for r, a in assessed if r.get("side") != "diagnostic" and not a["override"]
            and (r.get("x") or 0) > 0]
    loose = [(r, a) for r, a in diag if r["case"].split("/")[2:3] == ["nocarrier"]]
    if held and loose and not kinked:
        (r, a), (rl, al) = held[0], loose[0]
        out.append(_t("en15227.held", label=r["label"], offset_change=_fmt(a["offset_change_m"] * 1e3, 1),
                      overlap=_fmt((r.get("heading_anti_climber_overlap_m") or 0) * 1e3, 0),
                      loose_label=repr(rl["label"]), loose_offset_change=_fmt(al["offset_change_m"] * 1e3, 0),
                      loose_overlap=_fmt((rl.get("heading_anti_climber_overlap_m") or 0) * 1e3, 0),
                      loose_status=rl["status"]))
        out.append("")
    if kinked:
        r, a = kinked[0]
        out.append(_t("en15227.kinked", label=r["label"], offset_change=_fmt(a["offset_change_m"] * 1e3, 0),
                      diagnostics="; ".join(_t("en15227.diagnostic", label=d["label"],
                                               offset_change=_fmt(da["offset_change_m"] * 1e3, 0)) for d, da in diag)))
        out.append("")
    out += _en15227_vehicles(assessed)
    out += [_t("figure", study="en15227"), ""]
    return out


def _g(v) -> str:
    return "-" if v is None else f"{v:g}"


def _limits() -> list[str]:
    return [_t("limits"), ""]


def write_report(out: str | Path = "docs", results: str | Path | None = None) -> Path:
    """Render and write ``<out>/VALIDATION.md`` atomically; returns the path."""
    out = Path(out)
    results = Path(results) if results is not None else out / "validation"
    out.mkdir(parents=True, exist_ok=True)
    path = out / "VALIDATION.md"
    atomic_write_bytes(path, render(results).encode("utf-8"))
    return path


def main(argv: Sequence[str] | None = None, prog: str = "python tools/validation_report.py") -> int:
    p = argparse.ArgumentParser(prog=prog, description=__doc__.split("\n\n")[0])
    p.add_argument("--out", type=Path, default=Path("docs"))
    p.add_argument("--results", type=Path, default=None)
    p.add_argument("--checks", action="store_true", help="rerun the test suite and rewrite checks.json first")
    p.add_argument("--figures", action="store_true", help="redraw the study figures from the CSVs")
    args = p.parse_args(argv)
    results = args.results if args.results is not None else args.out / "validation"
    if args.checks:
        results.mkdir(parents=True, exist_ok=True)
        checks = collect_checks(extra_args=SUITE_ARGS)
        atomic_write_bytes(results / "checks.json", (json.dumps(checks, indent=1, sort_keys=True) + "\n").encode())
        print(f"wrote {results / 'checks.json'}: {checks['counts']}")
    if args.figures:
        require_matplotlib("--figures")
        for n in (*PAPER_STUDIES, "sensitivity", "en15227"):
            rows = _rows(results, n)
            if rows:
                print(f"wrote {plot_study(n, rows, results / f'{n}.png')}")
    results.mkdir(parents=True, exist_ok=True)
    if args.checks or not (results / "conicity.json").is_file():  # a computation (about 6 s): with the checks
        atomic_write_bytes(results / "conicity.json", (json.dumps(compute_conicity(), indent=1) + "\n").encode())
        print(f"wrote {results / 'conicity.json'}")
    path = write_report(args.out, results)
    print(f"wrote {path}")
    return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
