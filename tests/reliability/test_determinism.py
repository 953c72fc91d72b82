"""Determinism: the same input gives bitwise the same TCSS (and histories)
across runs, across processes (a fresh interpreter loading the compiled cache) and across
positions in a batch, with any number of threads."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest

import crash_env
from crash_env.simulation import simulate, simulate_batch

from reliability_helpers import ROOT, TINY

DESIGNS = [{"tube_force": 1.2e6, "tube_stroke": 1.62, "intermediate_overload": "shear"},
           {"tube_force": 2.9e6, "tube_stroke": 0.15, "anti_climber_force": 0.2e6},
           {"tube_force": 1.7e6, "anti_climber_force": 2.5e6, "intermediate_overload": "instability"}]

CHILD = r"""
import json, sys
import crash_env
designs = json.loads(sys.argv[1])
cfg = crash_env.load_config(sys.argv[2])
single = [crash_env.evaluate_batch([d], space="free", config=cfg)[0] for d in designs]
batch = crash_env.evaluate_batch(designs[::-1], space="free", config=cfg, threads=1)[::-1]
print(json.dumps({"single": [r.tcss.hex() for r in single], "batch": [r.tcss.hex() for r in batch],
                  "kinetic": [float(r.history["energy/kinetic"].sum()).hex() for r in single]}))
"""


@pytest.fixture(scope="module")
def base():
    return crash_env.load_config(TINY)  # one cab car per trainset, 0.1 s


@pytest.fixture(scope="module")
def singles(base):
    return [crash_env.evaluate_batch([d], space="free", config=base)[0] for d in DESIGNS]


def test_same_input_same_bits_across_runs(base, singles):
    for d, first in zip(DESIGNS, singles):
        again = crash_env.evaluate_batch([d], space="free", config=base)[0]
        assert first.ok and again.tcss.hex() == first.tcss.hex()
        for name in first.history.names():
            assert np.array_equal(again.history[name], first.history[name], equal_nan=True), name


def test_same_input_same_bits_at_every_batch_position_and_thread_count(base, singles):
    want = [r.tcss.hex() for r in singles]
    for order in ([0, 1, 2], [2, 0, 1], [1, 2, 0]):
        for threads in (1, 2):
            res = crash_env.evaluate_batch([DESIGNS[i] for i in order], space="free", config=base, threads=threads)
            assert [r.tcss.hex() for r in res] == [want[i] for i in order], (order, threads)
    # one design repeated fills every slot of a batch with the same bits
    cfg = crash_env.batch.design_configs([DESIGNS[1]], "free", base)[0]
    res = simulate_batch([cfg] * 4, threads=2)
    assert {r.tcss.hex() for r in res} == {want[1]}
    assert simulate(cfg).tcss.hex() == want[1]
    for r in res:
        assert np.array_equal(r.history["moving A1/ax"], singles[1].history["moving A1/ax"])


@pytest.mark.slow
def test_same_input_same_bits_in_another_process(singles):
    out = subprocess.run([sys.executable, "-c", CHILD, json.dumps(DESIGNS), str(TINY)],
                         capture_output=True, text=True, cwd=ROOT, timeout=300)
    assert out.returncode == 0, out.stderr[-3000:]
    child = json.loads(out.stdout.strip().splitlines()[-1])
    want = [r.tcss.hex() for r in singles]
    assert child["single"] == want and child["batch"] == want
    assert child["kinetic"] == [float(r.history["energy/kinetic"].sum()).hex() for r in singles]
