"""The plain-NumPy reference step (benchmarks/numpy_step.py) agrees with the compiled core.

The benchmark's speed-up ratio means something only if both compute the same model: on
configs/small.yaml (4 cars) both integrate 20 steps from the static start and from a state in
the middle of the crash (at 25 m/s: couplers, anti-climbers and car ends loaded), and the states
agree to round-off. Timing is the benchmark's business, not asserted here.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from benchmarks.numpy_step import compiled_run, forces_numpy, relative_difference, run_numpy

import crash_env
from crash_env.core import devices as dv
from crash_env.core import simulation as S
from crash_env.model.pack import pack

ROOT = Path(__file__).resolve().parents[2]
SMALL = ROOT / "configs" / "small.yaml"
N = 20
TOL = 1e-9


@pytest.fixture(scope="module")
def small():
    return pack(crash_env.load_config(SMALL))


@pytest.fixture(scope="module")
def fast():
    """configs/small.yaml at 25 m/s: with the coupler bars and the anti-climbers in series with
    the crush zone, the 48 km/h case closes no car end within its 0.3 s (nor later), and the
    comparison must cover the car-end law."""
    return pack(crash_env.load_config(SMALL, ["scenario.impact_speed=25", "track.max_impact_speed=25"]))


@pytest.fixture(scope="module")
def mid_crash(fast):
    """State after 2000 compiled steps of the 25 m/s case: heading couplers compressed, the
    anti-climbers at the bottom of their stroke and the heading car ends crushing through them."""
    p, info = fast
    x, v, ist, status = compiled_run(p, info.x0, info.v0, 2000)
    assert status == S.ST_END_TIME
    return x, v, ist


def _agree(p, x0, v0, ist0, n=N):
    xc, vc, ic, status = compiled_run(p, x0, v0, n, ist0)
    assert status == S.ST_END_TIME
    xn, vn, inn = run_numpy(p, x0, v0, n, ist0)
    assert relative_difference(xn, xc) < TOL
    assert relative_difference(vn, vc) < TOL
    np.testing.assert_allclose(inn, ic, rtol=TOL, atol=TOL * max(np.abs(ic).max(), 1.0))
    return xc, vc, ic


def test_static_start_agrees(small):
    p, info = small
    _agree(p, info.x0, info.v0, None)


def test_mid_crash_agrees(fast, mid_crash):
    p, _ = fast
    x, v, ist = mid_crash
    _, _, ic = _agree(p, x, v, ist)
    # the comparison covered the devices' nonlinear ranges
    assert ic[0, S.I_CX] > 0.0 and ic[0, S.I_AC + dv.AS_DMAX] > 0.0
    assert np.any(ic[:, S.I_CE + dv.ES_STARTED] > 0.5)


def test_predictor_corrector_agrees(fast, mid_crash):
    p, _ = fast
    sim = p.sim.copy()
    sim[S.S_METHOD] = 1.0
    x, v, ist = mid_crash
    _agree(p._replace(sim=sim), x, v, ist, n=10)


def test_forces_agree_with_the_kernel(fast, mid_crash):
    """One force evaluation against core.simulation.forces itself (same device memory after)."""
    p, _ = fast
    x, v, ist = mid_crash
    nc, ni = x.shape[0], p.if_cars.shape[0]
    f = np.zeros_like(x)
    ic = ist.copy()
    work = S.new_work(nc, p.tr_omega2.shape[1], p.tr_Ys.shape[0], p.ce_poly.shape[2])
    S.forces(p, x, v, ic, f, np.zeros(S.D_N), np.zeros((ni, S.CH_IF)), np.zeros(nc), work)
    inn = ist.copy()
    fn = forces_numpy(p, x, v, inn)
    assert np.abs(fn - f).max() <= 1e-10 * np.abs(f).max()
    np.testing.assert_allclose(inn, ic, rtol=1e-12, atol=1e-15)
