"""Tabulated force-crush laws (docs/model.md 6a): the envelope, the energy booked over
load-unload-reload paths against integrals written by hand, and the built-in laws written as
tables giving the built-in results."""

from __future__ import annotations

import numpy as np
import pytest

from crash_env.core import devices as cd
from crash_env.model import devices as md


def _path(points, step=1e-5):
    legs = [np.linspace(a, b, max(2, int(abs(b - a) / step) + 1)) for a, b in zip(points[:-1], points[1:])]
    return np.concatenate([legs[0]] + [leg[1:] for leg in legs[1:]])


def _work(x, f):
    return float(np.sum(0.5 * (f[1:] + f[:-1]) * np.diff(x)))


#: a crush curve: elastic rise to 1 MN over 0.1 m, a plateau to 0.3 m, hardening to 2 MN at 0.5 m
CURVE = ((0.0, 0.0), (0.1, 1.0e6), (0.3, 1.0e6), (0.5, 2.0e6))
KU = 5.0e7  # unloading stiffness [N/m], above every slope (1e7, 0, 5e6)


def test_envelope_interpolates_and_integrates_exactly():
    tab, n = md.curve_table(CURVE)
    assert n == 4 and tab.shape == (cd.TAB_SIZE,) and cd.TAB_SIZE == cd.MAX_TAB_POINTS * cd.TAB_NCOL
    # by hand: F and the area under the curve up to x
    for x, f, w in ((0.05, 0.5e6, 0.5 * 0.5e6 * 0.05), (0.1, 1.0e6, 5.0e4), (0.2, 1.0e6, 5.0e4 + 1.0e5),
                    (0.4, 1.5e6, 5.0e4 + 2.0e5 + 0.5 * (1.0e6 + 1.5e6) * 0.1),
                    (0.6, 2.5e6, 5.0e4 + 2.0e5 + 0.5 * (1.0e6 + 2.0e6) * 0.2 + 0.5 * (2.0e6 + 2.5e6) * 0.1)):
        fe, we = cd.table_envelope(tab, n, x)
        assert fe == pytest.approx(f, rel=1e-12) and we == pytest.approx(w, rel=1e-12), x


def test_load_unload_reload_absorbs_the_curves_integral():
    """Load to 0.4 m, unload to no force, reload beyond to 0.45 m, unload to no force again: the
    device absorbed the curve's integral up to 0.45 m less the elastic triangle F^2 / (2 k_u) it
    gave back, all by hand; the work done along the path (trapezoids over 1e-5 m steps) equals
    it, and the energy companion books it (absorbed + stored = work at every point checked)."""
    tab, n = md.curve_table(CURVE)
    s = np.zeros(cd.TAB_NSTATE)
    x = _path([0.0, 0.4, 0.3, 0.45, 0.35, 0.41, 0.3])
    f = np.empty_like(x)
    for i, xi in enumerate(x):
        f[i] = cd.tabulated_force(tab, n, KU, s, xi)
        if i % 5003 == 0 and i:
            a, st = cd.tabulated_energy(tab, n, KU, s, xi)
            assert a + st == pytest.approx(_work(x[: i + 1], f[: i + 1]), rel=1e-7)
    f45 = 1.0e6 + 1.0e6 * (0.45 - 0.3) / 0.2  # 1.75 MN
    integral = 0.5 * 1.0e6 * 0.1 + 1.0e6 * 0.2 + 0.5 * (1.0e6 + f45) * 0.15
    absorbed = integral - f45 ** 2 / (2.0 * KU)
    assert f[-1] == 0.0  # unloaded: 0.3 m lies below the permanent set 0.45 - 1.75e6 / 5e7 = 0.415 m
    assert _work(x, f) == pytest.approx(absorbed, rel=1e-7)
    a, st = cd.tabulated_energy(tab, n, KU, s, x[-1])
    assert st == 0.0 and a == pytest.approx(absorbed, rel=1e-12)
    # reloading follows the unloading line up to the envelope, then the envelope
    s2 = s.copy()
    assert cd.tabulated_force(tab, n, KU, s2, 0.44) == pytest.approx(f45 - KU * 0.01, rel=1e-12)
    assert cd.tabulated_force(tab, n, KU, s2, 0.46) == pytest.approx(1.8e6, rel=1e-12)


def _drive(force, path):
    return np.array([force(x) for x in path])


@pytest.mark.parametrize("which", ["heading_coupler", "intermediate_coupler"])
def test_builtin_tube_written_as_a_table_gives_the_builtin_coupler(paper_config, which):
    """The constant-force tube as a two-point curve: the same force and energies along a path with
    reversals, tension, the rigid stage and overload (shear / instability), bit for bit."""
    c = getattr(paper_config.devices, which)
    p = md.coupler_params(c)
    tab, n = md.curve_table(md.tube_as_curve(c))
    assert n == 2
    rng = np.random.default_rng(5)
    xov = p[cd.CP_XOV]
    pts = [0.0]
    for _ in range(12):
        pts.append(pts[-1] + rng.uniform(-0.15, 0.3) * xov)
    pts += [xov + 0.15, xov + 0.1, xov + 0.35]
    x = _path(pts, step=2e-4)
    s0, s1 = md.new_coupler_state(), md.new_coupler_state()
    f0 = _drive(lambda xi: cd.coupler_force(p, cd.empty_table(), 0, cd.empty_table(), 0, s0, xi), x)
    f1 = _drive(lambda xi: cd.coupler_force(p, tab, n, cd.empty_table(), 0, s1, xi), x)
    assert np.array_equal(f0, f1)
    assert np.array_equal(s0, s1)
    assert cd.coupler_energy(p, cd.empty_table(), 0, cd.empty_table(), 0, s0, x[-1]) == cd.coupler_energy(p, tab, n, cd.empty_table(), 0, s1, x[-1])


def test_tabulated_tube_books_its_work(paper_config):
    """A tube curve with a hump (1.2 MN, 1.4 MN at 0.2 m, back to 1.2 MN at 0.4 m, 1.45 MN at the
    end): work done on the coupler = absorbed + stored along a path with reversals into the rigid
    stage; and loaded 0.4 m into its tube (where its force is the first one again) and unloaded to
    zero force, it absorbed its curve's integral over those 0.4 m (by hand) more than the built-in
    coupler of tube force 1.2 MN loaded to the tube's start: the same buffer, transition and
    elastic recovery, the tube's share alone from the table."""
    from crash_env.config.devices import Coupler

    base = paper_config.devices.heading_coupler.model_dump()
    curve = [[0.0, 1.2e6], [0.2, 1.4e6], [0.4, 1.2e6], [1.3, 1.45e6]]
    base["collapse_tube"] = {"curve": curve}
    c = Coupler.model_validate(base)
    assert c.collapse_tube.force == 1.45e6 and c.collapse_tube.stroke == 1.3
    p = md.coupler_params(c)
    tab, n = md.curve_table(c.collapse_tube.curve)
    xt = p[cd.CP_XTRIG]
    x = _path([0.0, xt + 0.3, xt + 0.1, xt + 0.5, 0.0, xt + 1.30005, xt + 1.0], step=5e-5)  # into the rigid stage, short of shear-off
    s = md.new_coupler_state()
    f = _drive(lambda xi: cd.coupler_force(p, tab, n, cd.empty_table(), 0, s, xi), x)
    a, st = cd.coupler_energy(p, tab, n, cd.empty_table(), 0, s, x[-1])
    assert a + st == pytest.approx(_work(x, f), rel=2e-5)
    s2 = md.new_coupler_state()
    for xi in _path([0.0, xt + 0.4, -0.01], step=5e-5):
        cd.coupler_force(p, tab, n, cd.empty_table(), 0, s2, xi)
    tube = 2 * 0.5 * (1.2e6 + 1.4e6) * 0.2
    a2, _ = cd.coupler_energy(p, tab, n, cd.empty_table(), 0, s2, -0.01)
    # the built-in coupler run to its tube force 1.2 MN and 0 m of tube absorbs the rest
    cb = paper_config.devices.heading_coupler.model_copy(
        update={"collapse_tube": c.collapse_tube.model_copy(update={"force": 1.2e6, "curve": None})})
    pb = md.coupler_params(cb)
    sb = md.new_coupler_state()
    cd.coupler_force(pb, cd.empty_table(), 0, cd.empty_table(), 0, sb, pb[cd.CP_XTRIG])
    ab, _ = cd.coupler_energy(pb, cd.empty_table(), 0, cd.empty_table(), 0, sb, 0.0)
    assert s2[cd.CS_TUBE] == pytest.approx(0.4, rel=1e-9) and s2[cd.CS_FMAX] == pytest.approx(1.2e6, rel=1e-9)
    assert a2 - ab == pytest.approx(tube, rel=1e-6)


def test_eq22_written_as_a_table_gives_the_builtin_anti_climber(paper_config):
    ac = paper_config.devices.anti_climber
    p = md.anti_climber_params(ac, gap=0.05)
    tab, n = md.curve_table(md.anti_climber_as_curve(ac))
    assert cd.anti_climber_bottom(p, tab, n) == pytest.approx(cd.anti_climber_bottom(p, tab, 0), rel=1e-14)
    x = _path([0.0, 0.3, 0.2, 0.5, 0.4, 0.565], step=1e-4)  # up to the bottom (0.57 m): beyond it a solid block
    s0 = md.new_anti_climber_state()
    s1 = md.new_anti_climber_state()
    for xi in x:
        f0 = cd.anti_climber_force(p, tab, 0, s0, xi, 0.8)
        f1 = cd.anti_climber_force(p, tab, n, s1, xi, 0.8)
        assert f1 == pytest.approx(f0, rel=1e-12, abs=1e-6)
    assert cd.anti_climber_energy(p, s1, x[-1]) == pytest.approx(cd.anti_climber_energy(p, s0, x[-1]), rel=1e-12)


def test_builtin_coupler_envelope_as_a_curve(paper_config):
    """The whole built-in loading curve written as a curve: the generic law's envelope is f_lo."""
    c = paper_config.devices.heading_coupler
    p = md.coupler_params(c)
    tab, n = md.curve_table(md.coupler_envelope_curve(c))
    for x in np.linspace(1e-4, p[cd.CP_XOV], 301):
        assert cd.table_envelope(tab, n, x)[0] == pytest.approx(cd._coupler_loading(p, tab, 0, tab, 0, x)[0], rel=1e-9)
        assert cd.table_envelope(tab, n, x)[1] == pytest.approx(cd._coupler_loading(p, tab, 0, tab, 0, x)[1], rel=1e-9)


def test_tabulated_crush_zone_books_the_curves_integral(paper_config):
    """A car-end crush curve (one end: 2 MN at 5 mm, 1.6 MN plateau): the pair of ends (in series,
    twice the crush at the same force) with the sections aligned crushes to 0.3 m, unloads to no
    force, reloads to 0.4 m and unloads again: absorbed = the pair's curve integral to 0.4 m less
    the elastic triangle P^2 / (2 K) (by hand), = the work done along the path."""
    from crash_env.model import car_ends as ce

    it = ce.car_end_interface(paper_config.car_ends, "intermediate")
    curve = ((0.0, 0.0), (0.005, 2.0e6), (0.05, 1.6e6), (0.6, 1.6e6))
    tab, n = md.curve_table(curve, 2.0)
    poly = it.section
    nv = poly.shape[0]
    s = ce.new_car_end_state()
    out = np.zeros(cd.CAR_END_NOUT)
    scratch = ce.new_car_end_scratch(nv, nv)
    x = _path([0.0, 0.3, 0.2, 0.4, 0.3], step=2e-5)
    f = np.empty_like(x)
    for i, xi in enumerate(x):
        cd.car_end_contact(it.params, tab, n, poly, nv, poly, nv, 0.0, 0.0, xi, 10.0, 0.0, 0.0, s, scratch, out)
        f[i] = out[cd.EO_P]
    k = s[cd.ES_K]
    assert k >= 2.0e6 / 0.01  # the pair's steepest slope at most
    integral = 0.5 * 2.0e6 * 0.01 + 0.5 * (2.0e6 + 1.6e6) * 0.09 + 1.6e6 * (0.4 - 0.1)
    absorbed = integral - 1.6e6 ** 2 / (2.0 * k)
    assert f[-1] == 0.0 and 1.99e6 < f.max() <= 2.0e6
    a, st = cd.car_end_energy(it.params, tab, n, s, x[-1])
    assert st == 0.0 and a == pytest.approx(absorbed, rel=1e-12)
    assert _work(x, f) == pytest.approx(absorbed, rel=1e-6)
