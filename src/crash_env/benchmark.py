"""The benchmark as one problem object (EngiBench style): ``crash_env.problem(config, space)``
(module ``crash_env.benchmark``, function :func:`problem`).

One declaration of what a design search sees, used by ``TrainCrash-v0`` (env and vector env)
and the Optuna baseline (``agents/optuna_search.py``):

- ``design_space``: the variables in physical units (:class:`crash_env.design.DesignSpace`);
  ``variables()`` lists name, unit, search bounds, hard bounds and recommended range;
- ``conditions``: the scenario variables (impact speed, carbody raise, pitch, yaw) with their
  config keys, units, observation ranges and default random ranges (:data:`CONDITIONS`);
- ``objectives``: TCSS (minimise) and the lead car's 30 ms acceleration (minimise; the second
  objective of the multi-objective search), :data:`OBJECTIVES`;
- ``random_design(rng)``, ``check_constraints(design)`` (a list of violations, empty when the
  design is admissible), ``simulate(design, conditions=None)`` (a :class:`SimResult`),
  ``objective_values(result)`` and ``constraint_values(result)`` (how far a run came to its
  failure limits);
- ``confirm(designs, fidelity="paper")``: the designs simulated at the problem's fidelity and at
  another, with the rank agreement of the two scores (:class:`Confirmation`).

Failures stay explicit: a run that does not end normally has ``result.ok`` false and no TCSS;
how a learner is charged for it is the caller's choice (:func:`failure_penalty`).
"""

from __future__ import annotations

import math
import os
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from .config import Config, load_config
from .design import DesignError, DesignSpace, design_space
from .metrics import FAILURE_TCSS

__all__ = ["Problem", "Confirmation", "problem", "CONDITIONS", "OBJECTIVES", "PENALTIES", "FAILURE_TCSS",
           "failure_penalty", "constraint_values", "RobustProblem", "RobustScore", "RISK_MEASURES", "risk"]

#: The scenario variables, in observation order: name -> (config key, unit, normalisation range,
#: default range of the random-scenario mode). Normalisation: obs = 2 (x - lo) / (hi - lo) - 1.
#: Default random ranges (the contexts a design must cope with; reasons in docs/benchmark.md):
#:
#: - impact speed 36-48 km/h: from EN 15227 scenario 1 (two identical units, 36 km/h), the
#:   standard a design is certified against, to the paper's own 48 km/h (section 4.1). Nothing
#:   faster: the paper's config sizes its track section for 48 km/h (track.max_impact_speed), so
#:   a random-mode env scores a 48 km/h context exactly as the fixed-mode env does;
#: - carbody raise 0-40 mm: up to EN 15227 scenario 1's 40 mm vertical offset (the paper's
#:   height study goes on to 80 mm, twice what the standard asks a design to survive);
#: - pitch and yaw -3..+3 mrad: the paper's pitch and yaw studies (section 4.1).
#:
#: The share of runs that fail over these ranges is measured by ``python -m agents.reference``
#: (benchmarks/reference_scores.json, ``scenarios``; docs/benchmark.md).
CONDITIONS: dict[str, tuple[str, str, tuple[float, float], tuple[float, float]]] = {
    "impact_speed": ("scenario.impact_speed", "m/s", (5.0, 25.0), (10.0, 13.333333333333334)),  # 36-48 km/h (the value of paper.yaml)
    "carbody_raise": ("scenario.carbody_raise", "m", (-0.1, 0.1), (0.0, 0.04)),
    "carbody_pitch": ("scenario.carbody_pitch", "rad", (-0.01, 0.01), (-0.003, 0.003)),
    "carbody_yaw": ("scenario.carbody_yaw", "rad", (-0.01, 0.01), (-0.003, 0.003)),
}

#: The objectives: name -> (unit, direction, meaning).
OBJECTIVES: dict[str, tuple[str, str, str]] = {
    "tcss": ("-", "minimize", "Train Collision State Score (paper Eq. 24-25)"),
    "lead_car_acceleration": ("m/s^2", "minimize",
                              "30 ms maximum average acceleration of the moving trainset's first car"),
}

#: How a failed run is charged (see :func:`failure_penalty`).
PENALTIES = ("fixed", "worst")

#: factor on the worst scored TCSS of the ``"worst"`` penalty
WORST_FACTOR = 1.5


def failure_penalty(kind: str, failure_tcss: float, worst_tcss: float | None) -> float:
    """TCSS charged to a failed run.

    - ``"fixed"``: ``failure_tcss`` (default 1000): far beyond every scored run (about 3-13 on
      the paper config), so a failure is unmistakable, but its size dominates a learner's value
      and reward statistics (normalise rewards, as ``agents/train_sb3.py`` does by default).
    - ``"worst"``: ``1.5 x`` the worst TCSS scored so far by the caller (``worst_tcss``;
      ``failure_tcss`` until a run has been scored): always worse than every scored run seen,
      of the same order, so reward scales stay comparable; it changes as the worst run grows
      (non-stationary, and it depends on the order of runs).
    """
    if kind == "fixed" or worst_tcss is None:
        return float(failure_tcss)
    return WORST_FACTOR * float(worst_tcss)


def constraint_values(result) -> dict[str, float]:
    """How far a run came to its failure limits, each as a ratio (1 = at the limit):

    - ``wheel_lift``: the largest wheel lift over the derailment limit (``verdicts.
      derailment_lift_fraction`` of the flange height; above 1 the run fails, status ``derailed``);
    - ``override``: the largest relative vertical motion of two ends pressing on each other over
      ``verdicts.override_motion_limit`` (status ``override`` above 1);
    - ``anti_climber_overlap``: the share of the anti-climber plates' height lost to their vertical
      offset at contact distance (1: no overlap left, status ``override``);
    - ``survival_space``: the largest crush past a crush zone over ``verdicts.survival_space_limit``
      (status ``survival_space`` above 1);
    - ``offset``: the largest lateral or vertical carbody offset from its static state over the
      runaway limit (1 m), from the stored histories (carbodies, output rate);
    - ``rotation``: the largest carbody roll-free rotation (pitch, yaw) over the runaway limit
      (0.3 rad), likewise;
    - ``max``: the largest of them. Non-finite values (a diverged run) are reported as inf.
    """
    from .core.simulation import RUNAWAY_DISPLACEMENT, RUNAWAY_ROTATION

    st = result.settings or {}
    limit = float(st.get("derailment_lift_m") or st.get("flange_height_m") or math.nan)
    lifts = [float(v.indicators.wheel_lift) for v in result.vehicles or ()]
    out = {"wheel_lift": max(lifts) / limit if lifts and limit > 0 else 0.0, "override": 0.0,
           "anti_climber_overlap": 0.0, "survival_space": 0.0, "offset": 0.0, "rotation": 0.0}
    verdicts = getattr(result, "verdicts", None) or {}
    if "override" in verdicts and verdicts["override"].limit > 0:
        out["override"] = float(verdicts["override"].value) / float(verdicts["override"].limit)
    if "survival_space" in verdicts and verdicts["survival_space"].limit > 0:
        out["survival_space"] = float(verdicts["survival_space"].value) / float(verdicts["survival_space"].limit)
    for it in getattr(result, "interface_results", None) or ():
        if it.anti_climber_overlap is not None:
            plate = float(st.get("anti_climber_plate_height_m") or math.nan)
            if plate > 0:
                out["anti_climber_overlap"] = max(out["anti_climber_overlap"], 1.0 - it.anti_climber_overlap / plate)
    series = getattr(result.history, "series", {}) or {}
    for name, arr in series.items():
        car, _, ch = name.rpartition("/")
        if ch in ("dz", "dy", "pitch", "yaw") and car and len(arr):
            peak = float(np.max(np.abs(arr))) if np.all(np.isfinite(arr)) else math.inf
            if ch in ("dz", "dy"):
                out["offset"] = max(out["offset"], peak / RUNAWAY_DISPLACEMENT)
            else:
                out["rotation"] = max(out["rotation"], peak / RUNAWAY_ROTATION)
    out = {k: (v if math.isfinite(v) else math.inf) for k, v in out.items()}
    out["max"] = max(out.values())
    return out


@dataclass(frozen=True)
class Confirmation:
    """Designs scored at two fidelities (:meth:`Problem.confirm`): per design, in the order given,
    the TCSS and status at the problem's ``fidelity`` and at ``confirm_fidelity`` (TCSS None for a
    failed run), and the Spearman rank correlation of the two scores over the designs scored at
    both (``scipy.stats.spearmanr``; None when fewer than two are, or a score is constant)."""

    fidelity: str
    confirm_fidelity: str
    designs: list[dict[str, Any]]
    tcss: list[float | None]
    status: list[str]
    confirmed_tcss: list[float | None]
    confirmed_status: list[str]
    spearman: float | None
    pvalue: float | None
    n_ranked: int

    def rows(self) -> list[dict[str, Any]]:
        """One dict per design: ``design``, ``tcss_<fidelity>``, ``status_<fidelity>`` and the same
        at ``confirm_fidelity``."""
        a, b = self.fidelity, self.confirm_fidelity
        return [{"design": d, f"tcss_{a}": t, f"status_{a}": s, f"tcss_{b}": ct, f"status_{b}": cs}
                for d, t, s, ct, cs in zip(self.designs, self.tcss, self.status, self.confirmed_tcss,
                                           self.confirmed_status)]


@dataclass(frozen=True, repr=False)
class Problem:
    """See the module docstring. Build one with :func:`problem`."""

    config: Config
    design_space: DesignSpace

    def __repr__(self) -> str:
        return (f"Problem(config={self.config.name!r}, space={self.design_space.name!r}, "
                f"fidelity={self.fidelity!r}, objectives={list(OBJECTIVES)})")

    @property
    def fidelity(self) -> str:
        """The config's ``integration.fidelity`` (``"paper"`` or ``"fast"``)."""
        return self.config.integration.fidelity

    @property
    def conditions(self) -> dict[str, dict[str, Any]]:
        """Scenario variables: name -> key, unit, observation range, default random range and
        the config's value."""
        out = {}
        for name, (key, unit, obs, rnd) in CONDITIONS.items():
            node: Any = self.config
            for part in key.split("."):
                node = getattr(node, part)
            out[name] = {"key": key, "unit": unit, "observation_range": obs, "random_range": rnd,
                         "value": float(node)}
        return out

    @property
    def objectives(self) -> dict[str, dict[str, str]]:
        return {n: {"unit": u, "direction": d, "doc": doc} for n, (u, d, doc) in OBJECTIVES.items()}

    def variables(self) -> list[dict[str, Any]]:
        """The design variables in physical units: name, unit, key, doc, bounds (search range)
        or choices, hard bounds, recommended range."""
        out = []
        for v in self.design_space.variables:
            row = {"name": v.name, "unit": v.unit, "key": v.key, "doc": v.doc}
            if v.choices is not None:
                row["choices"] = list(v.choices)
            else:
                row.update(bounds=(float(v.low), float(v.high)), log=v.log, hard=tuple(v.hard),
                           recommended=tuple(v.recommended) if v.recommended else None)
            out.append(row)
        return out

    def random_design(self, rng: np.random.Generator | int | None = None) -> dict[str, Any]:
        """A design drawn uniformly over the search ranges (log-uniform for ``log`` variables,
        uniform choices), tied stroke filled in."""
        rng = np.random.default_rng(rng)
        return self.design_space.decode(rng.uniform(-1.0, 1.0, self.design_space.dim).astype(np.float64))

    def check_constraints(self, design: Mapping[str, Any]) -> list[str]:
        """The design's violations (unknown or missing variables, wrong types, non-finite values,
        hard bounds, values the config schema refuses), one line each; empty when admissible."""
        try:
            ov = self.design_space.overrides(design)
        except DesignError as exc:
            return list(exc.problems)
        from .config import ConfigError

        try:
            load_config(self.config, ov)
        except ConfigError as exc:
            return list(exc.problems)
        return []

    def config_for(self, design: Mapping[str, Any], conditions: Mapping[str, float] | None = None) -> Config:
        """The validated config of a design (all variables given) in the given conditions
        (names of :data:`CONDITIONS`; those left out keep the config's values)."""
        ov = {CONDITIONS[n][0]: float(x) for n, x in (conditions or {}).items()}
        bad = [n for n in (conditions or {}) if n not in CONDITIONS]
        if bad:
            raise DesignError([f"conditions.{n}: not a scenario variable ({list(CONDITIONS)})" for n in bad],
                              "conditions")
        ov.update(self.design_space.overrides(design))
        return load_config(self.config, ov)

    def simulate(self, design: Mapping[str, Any], conditions: Mapping[str, float] | None = None):
        """Simulate one design: a :class:`crash_env.simulation.SimResult` (``ok`` false and no TCSS
        for a failed run)."""
        from .simulation import simulate

        return simulate(self.config_for(design, conditions))

    def at_fidelity(self, fidelity: str) -> "Problem":
        """The same problem with the config's ``integration.fidelity`` set to ``fidelity``."""
        from dataclasses import replace

        from .config import with_fidelity

        return replace(self, config=load_config(self.config, with_fidelity({}, fidelity)))

    def confirm(self, designs: "list[Mapping[str, Any]]", fidelity: str = "paper", *,
                threads: int | None = None) -> Confirmation:
        """Simulate ``designs`` (all variables given) at the problem's fidelity and at ``fidelity``
        (one batch each, :func:`crash_env.simulation.simulate_batch`) and rank-correlate
        the two TCSS: the protocol "search at ``fast``, confirm the best designs at ``paper``".
        Every design is checked before anything runs."""
        import warnings

        from scipy.stats import spearmanr

        from .simulation import simulate_batch

        designs = [self.design_space.complete(dict(d)) for d in designs]
        target = self.at_fidelity(fidelity)
        here = [self.config_for(d) for d in designs]
        there = [target.config_for(d) for d in designs]
        res_here = simulate_batch(here, threads=threads) if designs else []
        res_there = simulate_batch(there, threads=threads) if designs else []
        tcss = [self.objective_values(r)["tcss"] for r in res_here]
        confirmed = [self.objective_values(r)["tcss"] for r in res_there]
        both = [(a, b) for a, b in zip(tcss, confirmed) if a is not None and b is not None]
        rho = p = None
        if len(both) >= 2:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")  # a constant score: no rank, reported as None
                r = spearmanr([a for a, _ in both], [b for _, b in both])
            if math.isfinite(r.statistic):
                rho, p = float(r.statistic), float(r.pvalue)
        return Confirmation(self.fidelity, fidelity, designs, tcss, [r.status for r in res_here], confirmed,
                            [r.status for r in res_there], rho, p, len(both))

    @staticmethod
    def objective_values(result) -> dict[str, float | None]:
        """The objectives of a run (None for a failed run: the caller chooses the penalty)."""
        if not result.ok:
            return {"tcss": None, "lead_car_acceleration": None}
        lead = next(v for v in result.vehicles if v.side == "moving" and v.index == 0)
        return {"tcss": float(result.tcss), "lead_car_acceleration": float(lead.indicators.acceleration)}

    constraint_values = staticmethod(constraint_values)

    def robust(self, measure: str = "cvar", alpha: float = 0.75, samples: int = 16, seed: int = 0,
               failure_tcss: float = FAILURE_TCSS) -> "RobustProblem":
        """This problem's robust variant (:class:`RobustProblem`): the objective a risk measure of
        the TCSS over a fixed, seeded sample of the config's uncertain values."""
        return RobustProblem(self.config, self.design_space, measure=measure, alpha=alpha, samples=samples,
                             seed=seed, failure_tcss=failure_tcss)


#: the risk measures of :class:`RobustProblem` (see :func:`risk`)
RISK_MEASURES = ("mean", "quantile", "cvar")


def risk(values, measure: str, alpha: float) -> float:
    """A risk measure of a sample of TCSS values (lower is better):

    - ``"mean"``: their mean (``alpha`` unused);
    - ``"quantile"``: the empirical ``alpha``-quantile (value at risk), the smallest value with at
      least a fraction ``alpha`` of the sample at or below it (``numpy.quantile``, ``inverted_cdf``);
    - ``"cvar"``: the conditional value at risk at ``alpha``, the mean of the worst ``1 - alpha``
      of the sample: Rockafellar and Uryasev's ``q + E[(X - q)+] / (1 - alpha)`` over the empirical
      distribution, ``q`` the ``alpha``-quantile (J. Risk 2(3), 2000; for ``n (1 - alpha)`` a
      whole number ``k``, the mean of the ``k`` largest values).
    """
    v = np.asarray(values, dtype=float)
    if measure == "mean":
        return float(np.mean(v))
    q = float(np.quantile(v, alpha, method="inverted_cdf"))
    if measure == "quantile":
        return q
    return q + float(np.mean(np.maximum(v - q, 0.0))) / (1.0 - alpha)


@dataclass(frozen=True)
class RobustScore:
    """One design over a :class:`RobustProblem`'s sample: the ``value`` of its risk measure, and
    per sample row the TCSS (``failure_tcss`` for a failed run) and status."""

    value: float
    measure: str
    alpha: float
    tcss: np.ndarray
    status: tuple[str, ...]
    failures: int


@dataclass(frozen=True, repr=False)
class RobustProblem(Problem):
    """A design search over the unknowns: the objective of a design is a risk measure
    (:data:`RISK_MEASURES`, :func:`risk`; ``alpha`` for the quantile and CVaR) of its TCSS over a
    fixed sample of ``samples`` rows of the config's uncertain values, drawn once from
    ``numpy.random.default_rng(seed)`` (:func:`crash_env.uncertainty.draw`: every free entry of the
    config's ``uncertainty:`` section but those that set a design variable or a scenario value,
    each uniform or log-uniform as its entry says). :meth:`evaluate` runs a design's rows as one
    batch (:func:`crash_env.uncertainty.simulate_rows`: :func:`crash_env.simulation.simulate_batch`
    in chunks); a run that fails (``ok`` false: a failed
    verdict, divergence) counts as ``failure_tcss`` (:data:`crash_env.metrics.FAILURE_TCSS`).
    Every other member is :class:`Problem`'s (``simulate`` runs the nominal config). Build one
    with :meth:`Problem.robust` or ``crash_env.benchmark.RobustProblem(config, space, ...)``."""

    measure: str = "cvar"
    alpha: float = 0.75
    samples: int = 16
    seed: int = 0
    failure_tcss: float = FAILURE_TCSS

    def __post_init__(self):
        from .config import ConfigError

        problems = []
        if self.measure not in RISK_MEASURES:
            problems.append(f"measure = {self.measure!r}: must be one of {list(RISK_MEASURES)}")
        if isinstance(self.alpha, bool) or not isinstance(self.alpha, (int, float)) or not 0.0 < self.alpha < 1.0:
            problems.append(f"alpha = {self.alpha!r}: must be a number with 0 < alpha < 1 (the quantile's level)")
        if isinstance(self.samples, bool) or not isinstance(self.samples, (int, np.integer)) or self.samples < 1:
            problems.append(f"samples = {self.samples!r}: must be an integer >= 1 (rows of the uncertain values)")
        if isinstance(self.seed, bool) or not isinstance(self.seed, (int, np.integer)) or self.seed < 0:
            problems.append(f"seed = {self.seed!r}: must be an integer >= 0")
        if (isinstance(self.failure_tcss, bool) or not isinstance(self.failure_tcss, (int, float))
                or not math.isfinite(self.failure_tcss)):
            problems.append(f"failure_tcss = {self.failure_tcss!r}: must be a finite number")
        if problems:
            raise ConfigError(problems, "robust problem arguments")
        from .uncertainty import config_inputs, draw

        taken = {v.key for v in self.design_space.variables} | {c[0] for c in CONDITIONS.values()}
        inputs = tuple(i for i in config_inputs(self.config) if not taken & set(i.paths))
        if not inputs:
            raise ConfigError([f"config {self.config.name!r}: no free entry in its uncertainty section outside the "
                               "design variables and the scenario (a robust problem needs one)"],
                              "robust problem arguments")
        object.__setattr__(self, "inputs", inputs)
        object.__setattr__(self, "sample", draw(inputs, np.random.default_rng(int(self.seed)), int(self.samples)))

    def __repr__(self) -> str:
        a = "" if self.measure == "mean" else f", alpha={self.alpha:g}"
        return (f"RobustProblem(config={self.config.name!r}, space={self.design_space.name!r}, "
                f"fidelity={self.fidelity!r}, measure={self.measure!r}{a}, samples={self.samples}, seed={self.seed})")

    def sample_configs(self, design: Mapping[str, Any]) -> list[Config]:
        """The design's validated configs, one per sample row (all variables given)."""
        cfg = self.config_for(design)
        return [load_config(cfg, {p: float(x) for inp, x in zip(self.inputs, row) for p in inp.paths})
                for row in self.sample]

    def evaluate(self, design: Mapping[str, Any], *, threads: int | None = None) -> RobustScore:
        """The design's :class:`RobustScore`: its sample rows run as one batch."""
        return self.evaluate_many([design], threads=threads)[0]

    def evaluate_many(self, designs: "list[Mapping[str, Any]]", *, threads: int | None = None) -> list[RobustScore]:
        """Several designs' scores, all their rows in one batch (every design checked first)."""
        from .uncertainty import simulate_rows

        configs = [c for d in designs for c in self.sample_configs(d)]
        results = simulate_rows(configs, threads=threads) if configs else []
        return [self.score(results[k * self.samples:(k + 1) * self.samples]) for k in range(len(designs))]

    def score(self, results) -> RobustScore:
        """The :class:`RobustScore` of one design's runs over the sample (in the sample's order):
        a run without a finite TCSS counts as ``failure_tcss``."""
        tcss = np.array([float(r.tcss) if r.ok and r.tcss is not None and math.isfinite(r.tcss)
                         else float(self.failure_tcss) for r in results])
        failures = sum(not (r.ok and r.tcss is not None and math.isfinite(r.tcss)) for r in results)
        return RobustScore(risk(tcss, self.measure, float(self.alpha)), self.measure, float(self.alpha), tcss,
                           tuple(str(r.status) for r in results), int(failures))


def problem(config: "str | os.PathLike | Mapping | Config" = "paper",
            space: "str | os.PathLike | Mapping | DesignSpace" = "table4",
            overrides: Mapping[str, Any] | None = None) -> Problem:
    """The benchmark problem over a base config (a named config, a YAML path, a mapping or a
    Config) and a design space (``"table4"``, ``"free"``, ``"extended"``, a YAML path, a mapping
    or a DesignSpace). A bad config or design space is refused here, before any simulation:
    the space's centre design must give a valid config."""
    from .config import resolve_config

    base = resolve_config(config, overrides)
    ds = design_space(space)
    load_config(base, ds.overrides(ds.centre()))
    return Problem(base, ds)
