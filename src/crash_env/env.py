"""``TrainCrash-v0``: the frontal collision of two trainsets as a one-step Gymnasium env."""

from __future__ import annotations

import math
import os
from collections.abc import Mapping
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from .config import Config, ConfigError, load_config, resolve_config
from .config.base import did_you_mean
from .design import DesignSpace, design_space
from .benchmark import CONDITIONS, FAILURE_TCSS, PENALTIES, Problem, constraint_values, failure_penalty, problem

__all__ = ["TrainCrashEnv", "EnvSetup", "CONTEXT", "FAILURE_TCSS", "PENALTIES", "UNCERTAINTY_MODES", "outcome",
           "observation_space"]

#: The scenario context, in observation order (one declaration: crash_env.benchmark.CONDITIONS).
CONTEXT = CONDITIONS

_SCENARIO_MODES = ("fixed", "random")
#: what ``uncertainty=`` takes: the config's own values, or a draw of its uncertain inputs per reset
UNCERTAINTY_MODES = ("nominal", "sampled")


def _clean(x: Any) -> Any:
    """JSON-like copy with non-finite floats as None (so infos compare equal and serialise)."""
    if isinstance(x, Mapping):
        return {str(k): _clean(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_clean(v) for v in x]
    if isinstance(x, (bool, np.bool_)):
        return bool(x)
    if isinstance(x, (int, np.integer)):
        return int(x)
    if isinstance(x, (float, np.floating)):
        return float(x) if math.isfinite(x) else None
    return x


def _finite_number(x: Any) -> bool:
    """A finite real number given as an int or a float (not a bool)."""
    return isinstance(x, (int, float)) and not isinstance(x, bool) and math.isfinite(x)


def outcome(result, design: Mapping[str, Any], scenario: Mapping[str, float], *,
            failure_tcss: float = FAILURE_TCSS, clipped: bool = False) -> tuple[float, dict]:
    """Reward and info of one simulated collision (shared by the single and the vector env).

    reward = -TCSS (Python float) when ``result.ok``, else ``-failure_tcss``.
    """
    ok = bool(result.ok)
    tcss = float(result.tcss) if ok else None
    info: dict[str, Any] = {
        "status": str(result.status),
        "message": str(result.message),
        "tcss": tcss,
        "penalised": not ok,
        "design": dict(design),
        "scenario": dict(scenario),
        "action_clipped": bool(clipped),
        "vss": {},
        "indices": {},
        "indicators": {},
        "energy": _clean(dict(result.energy or {})),
        # how far the run came to its failure limits (ratios, 1 = at the limit; see
        # crash_env.benchmark.constraint_values); "constraint" = max - 1, <= 0 inside every limit
        "constraints": {},
        "constraint": None,
        "interfaces": {},
        "verdicts": {},
    }
    try:
        cv = constraint_values(result)
        info["constraints"] = {k: float(v) for k, v in cv.items()}
        info["constraint"] = float(cv["max"] - 1.0)
    except (AttributeError, TypeError, ValueError, StopIteration):  # a result without histories
        pass
    for v in result.vehicles or ():
        ind = v.indicators
        info["vss"][v.name] = _clean(v.vss)
        info["indices"][v.name] = _clean(dict(zip(("wheel_lift", "car_end_crush", "acceleration"), v.indices)))
        info["indicators"][v.name] = _clean({"wheel_lift": ind.wheel_lift, "car_end_crush": ind.car_end_crush,
                                             "acceleration": ind.acceleration,
                                             "acceleration_signed": ind.acceleration_signed,
                                             "mean_deceleration": ind.mean_deceleration,
                                             "survival_space": ind.survival_space})
    info["interfaces"] = {i.name: _clean({"override_motion": i.override_motion, "loaded": i.loaded,
                                          "anti_climber_overlap": i.anti_climber_overlap,
                                          "coupler_overload": i.coupler_overload})
                          for i in getattr(result, "interface_results", None) or ()}
    info["verdicts"] = {k: bool(v.passed) for k, v in (getattr(result, "verdicts", None) or {}).items()}
    reward = -tcss if ok else -float(failure_tcss)
    if not math.isfinite(reward):  # a normal run must have a finite TCSS; never pass a NaN on
        info["status"], info["penalised"], info["tcss"] = "nonfinite_tcss", True, None
        reward = -float(failure_tcss)
    return float(reward), info


class EnvSetup:
    """What the single and the vector env share: base config, design space, context."""

    def __init__(self, config, space, scenario, scenario_ranges, failure_tcss, overrides, penalty="fixed",
                 uncertainty="nominal"):
        problems = []
        if not isinstance(uncertainty, str) or uncertainty not in UNCERTAINTY_MODES:
            problems.append(f"uncertainty = {uncertainty!r}: must be one of {list(UNCERTAINTY_MODES)} (nominal: the "
                            f"config's values; sampled: each reset draws the free entries of the config's "
                            f"uncertainty section)")
        if penalty not in PENALTIES:
            problems.append(f"penalty = {penalty!r}: must be one of {list(PENALTIES)} (fixed: -failure_tcss; "
                            f"worst: -1.5 x the worst TCSS scored so far)")
        if scenario not in _SCENARIO_MODES:
            problems.append(f"scenario = {scenario!r}: must be one of {list(_SCENARIO_MODES)}")
        if not _finite_number(failure_tcss):
            problems.append(f"failure_tcss = {failure_tcss!r}: must be a finite number (reward = -failure_tcss)")
        if problems:
            raise ConfigError(problems, "TrainCrash-v0 arguments")
        base: Config = resolve_config(config, overrides)
        self.space: DesignSpace = design_space(space)
        self.scenario = scenario
        self.penalty = penalty
        self.worst_tcss: float | None = None
        self.failure_tcss = float(failure_tcss)
        self.fixed = {n: float(self._get(base, key)) for n, (key, *_r) in CONTEXT.items()}
        self.ranges = self._ranges(scenario_ranges)
        # Structure independent of the scenario: the track section is sized for the fastest
        # impact this env can draw (track.max_impact_speed, raised to the random range's top),
        # so every context of a batch has the same array shapes.
        fastest = max(self.fixed["impact_speed"], self.ranges["impact_speed"][1] if scenario == "random" else 0.0)
        if fastest > base.track.max_impact_speed:
            base = load_config(base, {"track.max_impact_speed": fastest})
        self.base = base
        self.max_impact_speed = float(base.track.max_impact_speed)
        for name, x in self.fixed.items():
            lo, hi = CONTEXT[name][2]
            if scenario == "fixed" and not lo <= x <= hi:
                problems.append(f"{CONTEXT[name][0]} = {x}: outside the observation's normalisation range "
                                f"[{lo}, {hi}] {CONTEXT[name][1]}")
        if problems:
            raise ConfigError(problems, "TrainCrash-v0 arguments")
        # Catch a bad custom variable key or a refused value before any simulation runs.
        self.problem: Problem = problem(self.base, self.space)
        self.uncertainty = uncertainty
        self.inputs, self.nominal = self._uncertain_inputs() if uncertainty == "sampled" else ([], {})

    def outcomes(self, results, designs, scenarios, clipped, uncertain=None) -> list[tuple[float, dict]]:
        """Rewards and infos of a batch of runs; the "worst" penalty first takes in the batch's
        scored runs, then charges its failures."""
        for r in results:
            if r.ok and r.tcss is not None and math.isfinite(r.tcss):
                self.worst_tcss = float(r.tcss) if self.worst_tcss is None else max(self.worst_tcss, float(r.tcss))
        charge = failure_penalty(self.penalty, self.failure_tcss, self.worst_tcss)
        out = []
        for k, (r, d, s, c) in enumerate(zip(results, designs, scenarios, clipped)):
            reward, info = outcome(r, d, s, failure_tcss=charge, clipped=c)
            info["penalty"] = self.penalty
            if self.inputs:
                info["uncertain"] = dict(uncertain[k])
            out.append((reward, info))
        return out

    @staticmethod
    def _get(cfg: Config, key: str) -> Any:
        node: Any = cfg
        for part in key.split("."):
            node = getattr(node, part)
        return node

    def _ranges(self, given) -> dict[str, tuple[float, float]]:
        ranges = {n: c[3] for n, c in CONTEXT.items()}
        if given is None:
            return ranges
        if not isinstance(given, Mapping):
            raise ConfigError([f"scenario_ranges = {given!r}: must be a mapping name -> [low, high] or a number"],
                              "TrainCrash-v0 arguments")
        problems = []
        for name, r in given.items():
            if name not in CONTEXT:
                problems.append(f"scenario_ranges.{name}: not a context variable ({list(CONTEXT)})"
                                + did_you_mean(name, CONTEXT))
                continue
            if isinstance(r, (int, float)) and not isinstance(r, bool):
                r = (r, r)
            if not (isinstance(r, (list, tuple)) and len(r) == 2
                    and all(_finite_number(x) for x in r)
                    and r[0] <= r[1]):
                problems.append(f"scenario_ranges.{name} = {r!r}: must be [low, high] with finite low <= high, or a number")
                continue
            lo, hi = CONTEXT[name][2]
            if r[0] < lo or r[1] > hi:
                problems.append(f"scenario_ranges.{name} = {list(r)}: must lie within the normalisation range "
                                f"[{lo}, {hi}] {CONTEXT[name][1]}")
                continue
            ranges[name] = (float(r[0]), float(r[1]))
        if problems:
            raise ConfigError(problems, "TrainCrash-v0 arguments")
        return ranges

    def _uncertain_inputs(self):
        """The inputs a sampled env draws: the free entries of the base config's uncertainty
        section (:func:`crash_env.uncertainty.config_inputs`) but those that set a design variable
        or a scenario value (the action and the context decide them), and their nominal values."""
        from .config.uncertainty import resolve
        from .uncertainty import config_inputs

        taken = {v.key for v in self.space.variables} | {c[0] for c in CONTEXT.values()}
        inputs = [i for i in config_inputs(self.base) if not taken & set(i.paths)]
        if not inputs:
            raise ConfigError([f"uncertainty = 'sampled': the config {self.base.name!r} has no free entry in its "
                               f"uncertainty section outside the design variables and the scenario"],
                              "TrainCrash-v0 arguments")
        return inputs, {i.name: float(resolve(self.base, i.paths[0]).value) for i in inputs}

    def draw_uncertain(self, rng: np.random.Generator) -> dict[str, float]:
        """The uncertain values of one episode (physical values by entry name; none when nominal),
        drawn after the scenario from the same generator."""
        if not self.inputs:
            return {}
        from .uncertainty import draw

        return {i.name: float(x) for i, x in zip(self.inputs, draw(self.inputs, rng))}

    def check_uncertain(self, given: Mapping[str, Any]) -> dict[str, float]:
        """Uncertain values from ``reset(options={"uncertain": {...}})``: names of the drawn
        entries, values within their ranges; names left out keep the nominal (the config's)."""
        if not self.inputs:
            raise ConfigError(["options['uncertain']: only with uncertainty='sampled'"], "reset options")
        if not isinstance(given, Mapping):
            raise ConfigError([f"options['uncertain'] = {given!r}: must be a mapping name -> value"], "reset options")
        known = {i.name: i for i in self.inputs}
        out, problems = dict(self.nominal), []
        for name, x in given.items():
            inp = known.get(name)
            if inp is None:
                problems.append(f"options['uncertain'].{name}: not an entry this env draws" + did_you_mean(name, known))
                continue
            if not (_finite_number(x) and inp.low <= x <= inp.high):
                problems.append(f"options['uncertain'].{name} = {x!r}: must be a finite number in "
                                f"[{inp.low:g}, {inp.high:g}] (uncertainty.{name})")
                continue
            out[name] = float(x)
        if problems:
            raise ConfigError(problems, "reset options")
        return out

    def draw(self, rng: np.random.Generator) -> dict[str, float]:
        if self.scenario == "fixed":
            return dict(self.fixed)
        return {n: float(rng.uniform(lo, hi)) if hi > lo else float(lo) for n, (lo, hi) in self.ranges.items()}

    def check_scenario(self, given: Mapping[str, Any]) -> dict[str, float]:
        """A scenario from ``reset(options={"scenario": {...}})``: names of CONTEXT, values
        within the normalisation ranges; names left out keep the fixed (config) values."""
        if not isinstance(given, Mapping):
            raise ConfigError([f"options['scenario'] = {given!r}: must be a mapping name -> value"], "reset options")
        out, problems = dict(self.fixed), []
        for name, x in given.items():
            if name not in CONTEXT:
                problems.append(f"options['scenario'].{name}: not a context variable ({list(CONTEXT)})"
                                + did_you_mean(name, CONTEXT))
                continue
            lo, hi = CONTEXT[name][2]
            if not (_finite_number(x) and lo <= x <= hi):
                problems.append(f"options['scenario'].{name} = {x!r}: must be a finite number in [{lo}, {hi}] "
                                f"{CONTEXT[name][1]}")
                continue
            if name == "impact_speed" and x > self.max_impact_speed:
                problems.append(f"options['scenario'].impact_speed = {x!r}: must be <= {self.max_impact_speed:g} m/s, "
                                f"the fastest impact this env's track section is sized for (track.max_impact_speed; "
                                f"raise it with overrides={{'track.max_impact_speed': ...}} or a random "
                                f"scenario_ranges covering the speed)")
                continue
            out[name] = float(x)
        if problems:
            raise ConfigError(problems, "reset options")
        return out

    @staticmethod
    def observe(scenario: Mapping[str, float]) -> np.ndarray:
        obs = np.empty(len(CONTEXT), dtype=np.float32)
        for i, (name, c) in enumerate(CONTEXT.items()):
            lo, hi = c[2]
            obs[i] = 2.0 * (scenario[name] - lo) / (hi - lo) - 1.0
        return np.clip(obs, -1.0, 1.0)

    def config_for(self, design: Mapping[str, Any], scenario: Mapping[str, float],
                   uncertain: Mapping[str, float] | None = None) -> Config:
        cfg = self.problem.config_for(design, {n: x for n, x in scenario.items() if x != self.fixed[n]})
        if uncertain:
            paths = {i.name: i.paths for i in self.inputs}
            cfg = load_config(cfg, {p: float(x) for n, x in uncertain.items() for p in paths[n]})
        return cfg

    def simulate_batch(self, configs: list, threads: int | None = None) -> list:
        """The runs of a batch: one batch call (a sampled env's through
        :func:`crash_env.uncertainty.simulate_rows`, which chunks them)."""
        if self.inputs:
            from .uncertainty import simulate_rows

            return simulate_rows(configs, threads=threads)
        from .simulation import simulate_batch

        return simulate_batch(configs, threads=threads)


def observation_space() -> spaces.Box:
    return spaces.Box(-1.0, 1.0, shape=(len(CONTEXT),), dtype=np.float32)


class TrainCrashEnv(gym.Env):
    """Frontal collision of a moving trainset with a standing one: design the crash-energy
    absorbers so that the Train Collision State Score (TCSS, paper Eq. 24-25) is smallest.

    ## Description

    One step is one collision, simulated by the 3-D collision-dynamics model of Li, Zhu and
    Xiao (Appl. Sci. 2023, 13, 10805): per car a 38-DOF vehicle on a three-layer track, wheel-rail
    contact, couplers with collapse tubes, anti-climbers and crushable car ends. The action sets
    the heading couplers' collapse tubes, the heading anti-climbers and the intermediate
    couplers' overload mode; the scenario (impact speed, initial raise, pitch and yaw of the
    moving trainset's carbodies) is the context. It is a contextual bandit: ``reset`` gives the
    context, ``step`` simulates and ends the episode.

    ## Action Space

    ``Box(-1, 1, (d,), float32)``, one slot per variable of the design space (``space``), decoded
    as documented in :mod:`crash_env.design`: linear onto each variable's search range; the
    overload mode ``a < 0`` -> ``"instability"``, ``a >= 0`` -> ``"shear"``. The default
    ``space="table4"`` (d = 3):

    | Num | Variable             | Min (a = -1)  | Max (a = +1) | Unit |
    |-----|----------------------|---------------|--------------|------|
    | 0   | tube_force           | 1.05e6        | 2.0e6        | N    |
    | 1   | anti_climber_force   | 0.8e6         | 2.0e6        | N    |
    | 2   | intermediate_overload| instability   | shear        | --   |

    The tube stroke follows at constant energy, ``1.95e6 J / tube_force`` (paper Table 4); the
    shearing force follows the tube force (``crash_env.shear_force_for``). ``space="free"``
    (d = 4) adds ``tube_stroke`` in [0.8, 2.0] m as slot 1; ``space="extended"`` (d = 8) the
    anti-climber stroke, the intermediate tube force and stroke and the car-end peak force
    (:mod:`crash_env.design`). The built-in spaces are offered with ``config="paper"``: there every
    variable moves the TCSS; ``"small"`` is a smoke-test config (docs/benchmark.md). Finite
    values outside [-1, 1] are clipped (``info["action_clipped"]``); NaN, infinities, a wrong
    shape or a non-numeric dtype raise :class:`crash_env.design.DesignError` before anything
    runs.

    ## Observation Space

    ``Box(-1, 1, (4,), float32)``: the scenario, each value normalised as
    ``2 (x - lo) / (hi - lo) - 1``:

    | Num | Observation    | lo (obs -1) | hi (obs +1) | Unit | paper value |
    |-----|----------------|-------------|-------------|------|-------------|
    | 0   | impact_speed   | 5           | 25          | m/s  | 13.33       |
    | 1   | carbody_raise  | -0.1        | 0.1         | m    | 0           |
    | 2   | carbody_pitch  | -0.01       | 0.01        | rad  | 0           |
    | 3   | carbody_yaw    | -0.01       | 0.01        | rad  | 0           |

    ## Rewards

    ``-TCSS`` as a Python float (lower TCSS is safer). A run that does not end normally
    (``SimResult.ok`` false: status ``"diverged"``, ``"runaway"``, ...; normal ends are
    ``"end_time"`` and ``"collision_over"``), and a run that fails an EN 15227 verdict (status
    ``"derailed"``: a wheel above the derailment limit; ``"override"``; ``"survival_space"``), gets a
    finite penalty, with ``info["status"]`` and
    ``info["penalised"] = True``; training never sees a NaN. ``penalty="fixed"`` (default):
    ``-failure_tcss`` (default ``-1000``, against about -3 to -13 for scored paper runs: normalise
    rewards when learning, as ``agents/train_sb3.py`` does). ``penalty="worst"``: ``-1.5 x`` the
    worst TCSS this env has scored so far (``-failure_tcss`` before the first scored run): always
    below every scored run, on the same scale, but non-stationary. ``info["constraints"]`` says how
    far each run came to its failure limits (wheel lift over the derailment limit, override motion,
    anti-climber overlap lost, survival-space crush, carbody offset and rotation over the runaway
    limits; ratios, 1 = at the limit: :func:`crash_env.benchmark.constraint_values`), ``info["verdicts"]``
    gives each criterion's pass / fail, ``info["interfaces"]`` the override indicators, and ``info["constraint"]`` is
    their largest minus 1 (<= 0 inside every limit: a constraint value for constrained search).

    ## Starting State

    ``scenario="fixed"`` (default): the config's scenario (the paper's 48 km/h head-on
    collision) at every reset. ``scenario="random"``: each reset draws every context value
    uniformly from ``scenario_ranges`` with the env's ``np_random``. Defaults (argued in
    docs/benchmark.md): speed 10-13.33 m/s (36 km/h, EN 15227 scenario 1, to the paper's
    48 km/h), raise 0-0.04 m (up to EN 15227's 40 mm offset), pitch and yaw -0.003 to +0.003 rad
    (the paper's studies). How many runs fail over the defaults (the config's own design and
    random designs) is measured by ``python -m agents.reference`` and stated in
    docs/benchmark.md ("Random contexts"; benchmarks/reference_scores.json, ``scenarios``).

    ``reset(options={"scenario": {...}})`` sets given values (within the normalisation ranges)
    for that episode.

    ## Uncertain model values (robust design)

    ``uncertainty="nominal"`` (default): the config's own values. ``uncertainty="sampled"``: each
    reset draws, after the scenario and from the same ``np_random``, every free entry of the
    config's ``uncertainty:`` section (the ranges of its ``[assumption]``s, each uniform or
    log-uniform as the entry says; :func:`crash_env.uncertainty.draw`) but those that set a design
    variable or a scenario value, and the episode's run takes them: a design is scored over the
    unknowns, the domain randomisation of a robust design. The observation does not carry them
    (a design is chosen before the vehicle is known, and the observation space stays that of the
    nominal env, so a policy moves between the two): they are in ``info["uncertain"]`` (physical
    values by entry name) at reset and step. ``reset(options={"uncertain": {...}})`` sets given
    entries (within their ranges; those left out at the nominal) for that episode. A draw whose
    combination of values the config's rules refuse raises its ConfigError at the step (none of
    2000 draws over configs/paper.yaml was refused: benchmarks/uncertainty_scale.py).

    ## Episode End

    Every step terminates (``terminated=True``, ``truncated=False``, Python bools). There is no
    time limit; do not wrap it in ``TimeLimit(max_episode_steps=1)`` (SB3 would bootstrap from
    a fake next state). A second ``step`` without ``reset`` simulates again in the same context.

    ## Info

    ``status``, ``message`` (the simulation's), ``tcss`` (float or None), ``penalised``,
    ``design`` (decoded physical values, tied stroke included), ``scenario`` (physical
    context), ``action_clipped``, and per vehicle (``"moving A1"``, ...): ``vss``, ``indices``
    and ``indicators`` (``wheel_lift`` [m], ``car_end_crush`` [m], ``acceleration`` [m/s^2]);
    ``energy`` (J by term, ``balance_error`` as a fraction of the initial kinetic energy).

    ## Arguments

    ```python
    gym.make("TrainCrash-v0", config="paper", space="table4", scenario="fixed",
             scenario_ranges=None, failure_tcss=FAILURE_TCSS, overrides=None, render_mode=None,
             penalty="fixed", uncertainty="nominal")
    ```

    - ``config``: base scenario: ``"paper"`` (``configs/paper.yaml``), another named config
      (``"small"``), a YAML path, a mapping or a :class:`crash_env.Config`.
    - ``space``: ``"table4"``, ``"free"``, a design-space YAML path, a mapping or a
      :class:`crash_env.DesignSpace`.
    - ``scenario``: ``"fixed"`` or ``"random"``; ``scenario_ranges``: name -> ``[low, high]``
      (or a number) for the random mode, within the normalisation ranges.
    - ``failure_tcss``: TCSS charged to a failed run (``penalty="fixed"``, and ``"worst"``
      before a run is scored); ``penalty``: ``"fixed"`` or ``"worst"`` (see Rewards). ``overrides``: dotted config keys applied
      to ``config`` once. ``render_mode``: ``None`` or ``"rgb_array"`` (side view of both
      trainsets at the moment of largest car-end crush of the last step; the initial layout
      before any step). ``uncertainty``: ``"nominal"`` or ``"sampled"`` (see Uncertain model values).

    Bad arguments raise :class:`crash_env.ConfigError` or :class:`crash_env.design.DesignError`
    at construction, naming the argument, the value and the rule.

    ## Vectorized environment

    ``gym.make_vec("TrainCrash-v0", num_envs=n, vectorization_mode="vector_entry_point")``
    gives :class:`crash_env.vector.TrainCrashVectorEnv`: the whole batch of designs in one
    batch (a thread per design), same-step autoreset; :func:`crash_env.vector.sb3_vec_env` wraps it
    for Stable-Baselines3.

    ## Version History

    - v0: initial version (paper's model, TCSS of Eq. 24-25 summed over both trainsets).
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 4}

    def __init__(self, config: "str | os.PathLike | Mapping | Config" = "paper",
                 space: "str | os.PathLike | Mapping | DesignSpace" = "table4",
                 scenario: str = "fixed", scenario_ranges: Mapping[str, Any] | None = None,
                 failure_tcss: float = FAILURE_TCSS, overrides: Mapping[str, Any] | None = None,
                 render_mode: str | None = None, penalty: str = "fixed", uncertainty: str = "nominal"):
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ConfigError([f"render_mode = {render_mode!r}: must be None or one of "
                               f"{self.metadata['render_modes']}"], "TrainCrash-v0 arguments")
        self._setup = EnvSetup(config, space, scenario, scenario_ranges, failure_tcss, overrides, penalty,
                               uncertainty)
        self.render_mode = render_mode
        self.action_space = self._setup.space.action_space()
        self.observation_space = observation_space()
        self._scenario: dict[str, float] | None = None
        self._uncertain: dict[str, float] = {}
        self._obs: np.ndarray | None = None
        self._last_result = None
        self._last_config: Config | None = None

    @property
    def design_space(self) -> DesignSpace:
        return self._setup.space

    @property
    def base_config(self) -> Config:
        return self._setup.base

    @property
    def problem(self) -> Problem:
        """The benchmark problem (:func:`crash_env.problem`) this env serves."""
        return self._setup.problem

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        super().reset(seed=seed)
        scenario = self._setup.draw(self.np_random)
        uncertain = self._setup.draw_uncertain(self.np_random)
        if options and "scenario" in options:
            scenario = self._setup.check_scenario(options["scenario"])
        if options and "uncertain" in options:
            uncertain = self._setup.check_uncertain(options["uncertain"])
        self._scenario, self._uncertain = scenario, uncertain
        self._obs = self._setup.observe(scenario)
        self._last_result = None
        info = {"scenario": dict(scenario)}
        if self._setup.inputs:
            info["uncertain"] = dict(uncertain)
        return self._obs.copy(), info

    def step(self, action):
        if self._scenario is None:
            raise gym.error.ResetNeeded("TrainCrashEnv: call reset() before step()")
        space = self._setup.space
        a, clipped = space.check_action(action)
        design = space.decode(a)
        cfg = self._setup.config_for(design, self._scenario, self._uncertain)
        from .simulation import simulate

        result = simulate(cfg)
        self._last_result, self._last_config = result, cfg
        ((reward, info),) = self._setup.outcomes([result], [design], [self._scenario], [clipped], [self._uncertain])
        return self._obs.copy(), reward, True, False, info

    def render(self):
        if self.render_mode is None:
            gym.logger.warn("TrainCrashEnv.render() called without a render_mode; "
                            "make the env with render_mode='rgb_array'")
            return None
        from .plots.side_view import side_view_rgb

        cfg = self._last_config if self._last_result is not None else self._setup.base
        return side_view_rgb(cfg, self._last_result)

    def close(self):
        self._last_result = None

