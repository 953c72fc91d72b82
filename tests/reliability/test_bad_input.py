"""Bad input everywhere (issue 9, part 1), property-based with hypothesis: config values and
unknown keys (through ``load_config`` overrides and raw mappings), CLI flags, design values, env
actions and reset options, and the arguments of simulate / simulate_batch / evaluate_batch.

Each must be refused with an error that names the field, shows the value and states the rule,
before any simulation runs (``no_simulation`` fails the test if the compiled loop starts) —
never a crash inside compiled code and never a silent number. Most examples stay on these cheap
validation paths; only ``test_extreme_config_values_*`` simulates (a reduced scenario) the values
the schema accepts, to show that each one is then refused by the model build or ends classified.
"""

from __future__ import annotations

import contextlib
import io
import math
import string

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

import crash_env
from crash_env.config import ConfigError
from crash_env.design import DesignError, design_space
from crash_env.simulation import OK_STATUSES, SimulationError, _MESSAGES, prepare, simulate, simulate_batch

from reliability_helpers import PAPER, SHORT, TINY, no_simulation

CHEAP = settings(max_examples=60, deadline=None, derandomize=True, suppress_health_check=[HealthCheck.too_slow])
COSTLY = settings(max_examples=20, deadline=None, derandomize=True, suppress_health_check=[HealthCheck.too_slow])


def _leaves(node, prefix=""):
    if isinstance(node, dict):
        for k, v in node.items():
            yield from _leaves(v, f"{prefix}{k}.")
    elif isinstance(node, list):
        for i, v in enumerate(node):
            yield from _leaves(v, f"{prefix}{i}.")
    else:
        yield prefix[:-1], node


_RAW = crash_env.load_config(PAPER).model_dump()
#: every numeric (float) value of the paper config, by dotted path (trainset layout left out)
NUMERIC = sorted(p for p, v in _leaves(_RAW)
                 if isinstance(v, float) and not p.startswith("trainsets"))
#: sections (dotted paths of mappings) where an unknown key can be slipped in
SECTIONS = sorted({p.rsplit(".", 1)[0] for p in NUMERIC if "." in p})
FAILURE_STATUSES = tuple(s for s in _MESSAGES if s not in OK_STATUSES)


def _shown(value) -> str:
    """How an error message shows a value (repr, cut at 60 characters)."""
    text = repr(value)
    return text if len(text) <= 60 else text[:57]


def _node(raw, path):
    for part in path.split("."):
        raw = raw[int(part)] if isinstance(raw, list) else raw[part]
    return raw


# ---- config values ---------------------------------------------------------------------------------
NOT_A_NUMBER = st.one_of(
    st.sampled_from([math.nan, math.inf, -math.inf]),
    st.text(max_size=6),
    st.none(),
    st.booleans(),
    st.lists(st.floats(allow_nan=False), max_size=2),
    st.dictionaries(st.text(string.ascii_lowercase, min_size=1, max_size=3), st.integers(), max_size=2),
)


@CHEAP
@given(path=st.sampled_from(NUMERIC), value=NOT_A_NUMBER)
def test_non_numbers_in_a_numeric_field_are_refused_naming_field_value_rule(path, value):
    with no_simulation(), pytest.raises(ConfigError) as err:
        crash_env.load_config(TINY, {**SHORT, path: value})
    msg = str(err.value)
    assert f"{path} = {_shown(value)}" in msg, msg
    assert "must be" in msg or "wrong type" in msg, msg


YAML_BAD = st.sampled_from([".nan", ".inf", "-.inf", "nan", "abc", "null", "true", "[1, 2]", "{a: 1}", "'3.0'", "1e400"])


@CHEAP
@given(path=st.sampled_from(NUMERIC), text=YAML_BAD)
def test_bad_cli_style_overrides_are_refused_naming_the_field(path, text):
    with no_simulation(), pytest.raises(ConfigError) as err:
        crash_env.load_config(PAPER, [f"{k}={v}" for k, v in {"scenario.end_time": 0.05}.items()] + [f"{path}={text}"])
    msg = str(err.value)
    assert f"{path} = " in msg and ("must be" in msg or "wrong type" in msg), msg


KEY = st.text(string.ascii_lowercase + "_", min_size=1, max_size=12)


@CHEAP
@given(section=st.sampled_from(SECTIONS), key=KEY, value=st.one_of(st.floats(), st.text(max_size=3)))
def test_unknown_keys_are_refused_in_overrides_and_in_files(section, key, value):
    assume(not isinstance(_node(_RAW, section), list) and key not in _node(_RAW, section))
    with no_simulation():
        with pytest.raises(ConfigError) as err:
            crash_env.load_config(PAPER, {f"{section}.{key}": value})
        assert f"no key '{section}.{key}'" in str(err.value)
        raw = crash_env.load_config(PAPER).model_dump()
        _node(raw, section)[key] = value
        with pytest.raises(ConfigError) as err:
            crash_env.load_config(raw)
        assert f"{section}.{key}: unknown key" in str(err.value)


EXTREME = st.one_of(st.sampled_from([0.0, -1.0, -1e308, 1e308, 1e-300, 5e-324, 1e12, -1e12]),
                    st.floats(allow_nan=False, allow_infinity=False))


@COSTLY
@given(path=st.sampled_from(NUMERIC), value=EXTREME)
def test_extreme_config_values_are_refused_or_end_classified(path, value):
    """Finite numbers of any size: the schema or the model build refuses them (ConfigError, with
    the rule), or the run ends normally with a finite TCSS or with a failure status."""
    try:
        cfg = crash_env.load_config(TINY, {**SHORT, path: value})
        with no_simulation():
            prepare(cfg)
    except ConfigError as exc:
        msg = str(exc)
        assert "must" in msg or "rule" in msg, msg
        return
    res = simulate(cfg)
    assert res.ok != (res.status in FAILURE_STATUSES)
    if res.ok:
        assert isinstance(res.tcss, float) and math.isfinite(res.tcss)
    else:
        assert res.tcss is None
        with pytest.raises(SimulationError):
            simulate(cfg, check=True)


def test_run_size_is_checked_before_anything_is_allocated():
    for key, value, field in (("scenario.end_time", 1e308, "scenario.end_time"),
                              ("scenario.end_time", 1e9, "scenario.end_time"),
                              ("integration.time_step", 1e-300, "scenario.end_time"),
                              ("tcss.acceleration_window", 1e308, "tcss.acceleration_window")):
        with no_simulation(), pytest.raises(ConfigError) as err:
            simulate(TINY, {**SHORT, key: value})
        assert f"{field} = " in str(err.value) and "must be at most" in str(err.value)
    with no_simulation(), pytest.raises(ConfigError, match=r"integration.output_rate = 1e\+06: the stored histories"):
        simulate(TINY, {**SHORT, "scenario.end_time": 2000.0, "integration.output_rate": 1e6})


def test_unreadable_config_files_are_refused(tmp_path):
    binary = tmp_path / "binary.yaml"
    binary.write_bytes(bytes(range(256)))
    listing = tmp_path / "list.yaml"
    listing.write_text("[1, 2]\n")
    with no_simulation():
        for path, rule in ((binary, "not a text file"), (listing, "top level must be a mapping"),
                           (tmp_path / "missing.yaml", "does not exist"), (tmp_path, "does not exist")):
            with pytest.raises(ConfigError, match=rule):
                crash_env.load_config(path)


# ---- CLI flags --------------------------------------------------------------------------------------
def _cli(argv) -> tuple[int, str]:
    from crash_env.cli import main

    err = io.StringIO()
    with no_simulation(), contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
        try:
            code = main(argv)
        except SystemExit as exc:  # argparse's own refusals
            code = exc.code
    return code, err.getvalue()


SIMULATE_FLAGS = ("--out", "--no-plots", "--no-progress", "--json", "--set", "--help")


@CHEAP
@given(flag=st.text(string.ascii_lowercase + "-_", min_size=1, max_size=10))
def test_unknown_cli_flags_exit_2_with_the_flag(flag):
    assume(not any(f.startswith(f"--{flag}") for f in SIMULATE_FLAGS))  # argparse accepts abbreviations
    code, err = _cli(["simulate", str(PAPER), f"--{flag}"])
    assert code == 2 and "unrecognized arguments" in err and f"--{flag}" in err, err


@CHEAP
@given(path=st.sampled_from(NUMERIC), text=YAML_BAD, command=st.sampled_from(["simulate", "modes"]))
def test_cli_bad_set_values_exit_2_naming_the_key(path, text, command):
    code, err = _cli([command, str(PAPER), "--set", f"{path}={text}"])
    assert code == 2 and f"{path} = " in err and "error" in err, err


@CHEAP
@given(n=st.one_of(st.integers(max_value=0), st.text(string.ascii_letters, min_size=1, max_size=4)))
def test_cli_bad_numbers_of_flags_exit_2(n):
    code, err = _cli(["modes", str(PAPER), "--track-modes", str(n)])
    assert code == 2
    assert (f"--track-modes = {n}: must be >= 1" in err) if isinstance(n, int) else ("invalid int value" in err)


def test_cli_other_refusals_exit_2(tmp_path):
    afile = tmp_path / "a_file"
    afile.write_text("x")
    cases = [(["simulate", str(PAPER), "--out", str(afile)], "exists and is not a folder"),
             (["simulate", str(PAPER), "--no-plots"], "only meaningful with --out"),
             (["simulate", str(PAPER), "--set", "scenario.impact_sped=3"], "did you mean 'scenario.impact_speed'"),
             (["simulate", str(PAPER), "--set", "novalue"], "expected path.to.key=value"),
             (["simulate", str(tmp_path / "none.yaml")], "does not exist"),
             (["plot", "contact", str(PAPER), "-o", str(tmp_path / "x.gif")], "must end in .png"),
             (["simulat", str(PAPER)], "invalid choice"),
             (["simulate", str(PAPER), "--set", "scenario.end_time=1e308"], "scenario.end_time = 1e+308")]
    for argv, text in cases:
        code, err = _cli(argv)
        assert code == 2 and text in err, (argv, err)
    assert not any(p.name != "a_file" for p in tmp_path.iterdir())  # nothing written


# ---- design values -----------------------------------------------------------------------------------
FREE = design_space("free")
ANY_VALUE = st.one_of(
    st.floats(),  # NaN, infinities, huge, tiny, negative
    st.integers(),  # unbounded: 10**400 does not fit a float
    st.sampled_from([1.2e6, 1.5, 1.0e6, "instability", "shear", 10**400, -(10**400)]),  # some valid ones, ints beyond floats
    st.text(max_size=4), st.none(), st.booleans(), st.lists(st.floats(), max_size=2),
    st.builds(np.float32, st.floats(width=32)), st.builds(np.array, st.lists(st.floats(), max_size=2)),
)
DESIGN = st.dictionaries(st.sampled_from(list(FREE.names) + ["tube_forse", "stroke", ""]), ANY_VALUE, max_size=5)


def _valid(name, value) -> bool:
    if name not in FREE.names:
        return False
    v = FREE[name]
    if v.choices is not None:
        return isinstance(value, str) and value in v.choices
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, float, np.integer, np.floating)):
        return False
    try:
        x = float(value)
    except OverflowError:
        return False
    return math.isfinite(x) and v.hard[0] <= x <= v.hard[1]


@CHEAP
@given(design=DESIGN)
def test_design_values_accepted_iff_valid_and_every_bad_one_named(design, tiny_config):
    bad = [n for n, v in design.items() if not _valid(n, v)]
    with no_simulation():
        if not bad:
            out = FREE.complete(design, warn=False, partial=True)
            for n, x in out.items():
                if n in design and FREE[n].choices is None:
                    assert math.isfinite(x) and FREE[n].hard[0] <= x <= FREE[n].hard[1]
            return
        with pytest.raises(DesignError) as err:
            FREE.complete(design, warn=False, partial=True)
        msg = str(err.value)
        assert len(err.value.problems) == len(bad), msg
        for n in bad:
            assert repr(n) in msg or f"{n} = " in msg, (n, msg)
        with pytest.raises(DesignError):
            crash_env.evaluate_batch([{"tube_force": 1.2e6}, design], config=tiny_config)


# ---- env actions and reset options ----------------------------------------------------------------
@pytest.fixture(scope="module")
def env(tiny_config):
    e = crash_env.TrainCrashEnv(config=tiny_config, space="table4")
    e.reset(seed=0)
    return e


@pytest.fixture(scope="module")
def venv(tiny_config):
    v = crash_env.TrainCrashVectorEnv(num_envs=2, config=tiny_config, space="table4")
    v.reset(seed=0)
    return v


NUM_DTYPES = st.sampled_from([np.float16, np.float32, np.float64, np.int8, np.int32, np.int64, np.uint64,
                              np.bool_, np.complex64])
ACTION = st.one_of(
    hnp.arrays(NUM_DTYPES, hnp.array_shapes(min_dims=0, max_dims=2, min_side=0, max_side=4)),
    hnp.arrays(np.float32, 3, elements=st.floats(width=32)),  # the right shape, any float32 incl. NaN/inf
    hnp.arrays(np.float64, 3, elements=st.floats(-1e300, 1e300)),  # huge but finite: clipped
    st.lists(st.one_of(st.floats(), st.text(max_size=2), st.none(), st.lists(st.floats(), max_size=2)), max_size=4),
    st.none(), st.text(max_size=4), st.floats(), st.dictionaries(st.text(max_size=2), st.floats(), max_size=2),
)


def _valid_action(a) -> bool:
    try:
        arr = np.asarray(a)
    except ValueError:
        return False
    return (arr.shape == (3,) and arr.dtype != np.bool_
            and (np.issubdtype(arr.dtype, np.floating) or np.issubdtype(arr.dtype, np.integer))
            and bool(np.all(np.isfinite(arr.astype(np.float64)))))


@CHEAP
@given(action=ACTION)
def test_env_actions_accepted_iff_valid_else_refused_before_simulating(action, env, venv):
    space = env.design_space
    with no_simulation():
        if _valid_action(action):
            a, clipped = space.check_action(action)
            raw = np.asarray(action).astype(np.float64)
            assert a.dtype == np.float64 and np.all(np.abs(a) <= 1.0)
            assert clipped == bool(np.any(np.abs(raw) > 1.0))
            design = space.decode(action)
            for v in space.variables:
                if v.choices is None:
                    assert v.low <= design[v.name] <= v.high
            return
        with pytest.raises(DesignError) as err:
            env.step(action)
        assert "action" in str(err.value) and "must" in str(err.value), str(err.value)
        with pytest.raises(DesignError):
            venv.step([action, np.zeros(3, np.float32)])


SCENARIO = st.dictionaries(st.sampled_from(["impact_speed", "carbody_raise", "carbody_pitch", "carbody_yaw",
                                            "impact_sped"]),
                           st.one_of(st.floats(), st.text(max_size=2), st.none(), st.booleans()), min_size=1,
                           max_size=3)


@CHEAP
@given(scenario=SCENARIO)
def test_reset_scenarios_out_of_range_are_refused(scenario, env):
    from crash_env.env import CONTEXT

    def ok(name, x):
        return (name in CONTEXT and isinstance(x, float) and math.isfinite(x)
                and CONTEXT[name][2][0] <= x <= CONTEXT[name][2][1]
                # the track section is sized for the fastest impact (track.max_impact_speed)
                and not (name == "impact_speed" and x > env._setup.max_impact_speed))

    with no_simulation():
        if all(ok(n, x) for n, x in scenario.items()):
            obs, info = env.reset(options={"scenario": scenario})
            assert np.all(np.abs(obs) <= 1.0)
            return
        with pytest.raises(ConfigError) as err:
            env.reset(options={"scenario": scenario})
        for n, x in scenario.items():
            if not ok(n, x):
                assert f"options['scenario'].{n}" in str(err.value)
    env.reset(seed=0)


# ---- API arguments ----------------------------------------------------------------------------------
NOT_A_CONFIG = st.one_of(st.none(), st.integers(), st.floats(), st.booleans(), st.binary(max_size=4),
                         st.lists(st.integers(), max_size=2), st.sets(st.integers(), max_size=2))


@CHEAP
@given(config=NOT_A_CONFIG)
def test_api_config_arguments_of_the_wrong_type_are_named(config):
    with no_simulation():
        for call in (lambda: simulate(config), lambda: simulate_batch([config]),
                     lambda: crash_env.evaluate_batch([{}], config=config), lambda: crash_env.load_config(config)):
            with pytest.raises((TypeError, ConfigError)) as err:
                call()
            assert "config" in str(err.value) and "must be" in str(err.value), str(err.value)


@CHEAP
@given(threads=st.one_of(st.integers(max_value=0), st.floats(), st.booleans(), st.text(max_size=2),
                         st.builds(np.int64, st.integers(-5, 0))))
def test_api_bad_threads_are_refused(threads, tiny_config):
    with no_simulation():
        for call in (lambda: simulate_batch([tiny_config], threads=threads),
                     lambda: crash_env.evaluate_batch([{}], config=tiny_config, threads=threads)):
            with pytest.raises(ValueError, match=r"threads = .*: must be an integer >= 1"):
                call()


@CHEAP
@given(overrides=st.one_of(st.integers(), st.floats(), st.booleans(), st.sets(st.text(max_size=2), max_size=2),
                           st.lists(st.one_of(st.integers(), st.none(), st.text(string.ascii_letters + ".", max_size=6)), min_size=1,
                                    max_size=3)),
       flag=st.one_of(st.none(), st.text(max_size=3), st.integers(2, 9)))
def test_api_bad_overrides_and_flags_are_refused(overrides, flag, tiny_config):
    with no_simulation():
        with pytest.raises((TypeError, ConfigError)) as err:
            simulate(tiny_config, overrides)
        text = str(err.value)
        assert "override" in text or "--set" in text, text
        with pytest.raises(TypeError, match=r"(progress|check) = .*: must be True or False"):
            simulate(tiny_config, progress=flag)
        with pytest.raises(TypeError, match=r"check = .*: must be True or False"):
            simulate(tiny_config, check=flag)


@CHEAP
@given(configs=st.one_of(st.none(), st.integers(), st.text(max_size=8), st.dictionaries(st.text(max_size=2),
                                                                                      st.integers(), max_size=2)))
def test_api_batch_of_the_wrong_shape_is_refused(configs, tiny_config):
    with no_simulation():
        with pytest.raises(TypeError, match=r"configs = .*: must be a list of configs"):
            simulate_batch(configs)
        with pytest.raises(TypeError, match=r"configs = .*: must be a list"):
            simulate_batch(tiny_config)
        with pytest.raises(DesignError, match="designs = "):
            crash_env.evaluate_batch(configs if configs is not None else {}, config=tiny_config)
