"""The coupler's tabulated buffer (draft gear; docs/model.md 6a): the built-in linear buffer
written as a table gives the built-in coupler, and the energy over a load-unload-reload path
(into draft and into the tube) is the curve's integral and the unloading rule's, worked by hand."""

from __future__ import annotations

import numpy as np
import pytest

from crash_env.config.devices import Coupler
from crash_env.core import devices as cd
from crash_env.model import devices as md

T0 = cd.empty_table()

#: a draft gear stiffening with its stroke: 5 MN/m over the first 40 mm, 13.3 MN/m to 1 MN at 0.1 m
BUFFER = [[0.0, 0.0], [0.04, 2.0e5], [0.1, 1.0e6]]
K0 = 2.0e5 / 0.04
K1 = 8.0e5 / 0.06


def _path(points, step=1e-5):
    legs = [np.linspace(a, b, max(2, int(abs(b - a) / step) + 1)) for a, b in zip(points[:-1], points[1:])]
    return np.concatenate([legs[0]] + [leg[1:] for leg in legs[1:]])


def _climb(rng, n, up, down, floor):
    """Turning points of a path from 0 that climbs by up to ``up`` and falls back by up to ``down``
    (not below ``floor``), ``n`` times [m]."""
    pts = [0.0]
    for _ in range(n):
        pts += [pts[-1] + rng.uniform(0.0, up), max(pts[-1] - rng.uniform(0.0, down), floor)]
    return pts


def _work(x, f):
    return float(np.sum(0.5 * (f[1:] + f[:-1]) * np.diff(x)))


def _coupler(paper_config, curve):
    base = paper_config.devices.heading_coupler.model_dump()
    base["buffer"] = {"curve": curve, "unloading_ratio": base["buffer"]["unloading_ratio"]}
    return Coupler.model_validate(base)


@pytest.mark.parametrize("which", ["heading_coupler", "intermediate_coupler"])
def test_linear_buffer_written_as_a_table_gives_the_builtin_coupler(paper_config, which):
    """The buffer as the two-point curve (0, 0), (s_b, k_b s_b): the same force along a path with
    reversals, tension, the rigid stage and overload (shear / instability) to 1e-12 of the force
    scale, and the same energies to 1e-12 of the work done."""
    c = getattr(paper_config.devices, which)
    base = c.model_dump()
    base["buffer"] = {"curve": [list(q) for q in md.buffer_as_curve(c)], "unloading_ratio": c.buffer.unloading_ratio}
    ct = Coupler.model_validate(base)
    assert ct.buffer.curve is not None and ct.buffer.stroke == c.buffer.stroke
    p0 = md.coupler_params(c)
    p1 = md.coupler_params(ct)
    buf, nb = md.buffer_table(ct)
    assert nb == 2
    xov = p0[cd.CP_XOV]
    pts = _climb(np.random.default_rng(7), 10, 0.18 * xov, 0.2, -0.03)  # reversals, some into draft
    pts += [1.05 * xov, 0.9 * xov, 1.3 * xov]  # then past the overload
    x = _path(pts, step=2e-4)
    s0, s1 = md.new_coupler_state(), md.new_coupler_state()
    f0 = np.array([cd.coupler_force(p0, T0, 0, T0, 0, s0, xi) for xi in x])
    f1 = np.array([cd.coupler_force(p1, T0, 0, buf, nb, s1, xi) for xi in x])
    scale = np.max(np.abs(f0))
    assert np.max(np.abs(f1 - f0)) <= 1e-12 * scale
    assert np.min(f0) < 0.0  # the draft side was used
    e0 = np.array(cd.coupler_energy(p0, T0, 0, T0, 0, s0, x[-1]))
    e1 = np.array(cd.coupler_energy(p1, T0, 0, buf, nb, s1, x[-1]))
    assert np.max(np.abs(e1 - e0)) <= 1e-12 * _work(x, f0)


def test_buffer_table_load_unload_reload_energy_by_hand(paper_config):
    """Load to 0.07 m (in the buffer), unload into draft to -0.02 m, reload past 0.07 m to 0.09 m,
    unload to 0: the coupler absorbed the curve's integral up to 0.09 m less the area under the
    unloading path from there, max(r F_buf(x), F_max - k_t (0.09 - x)), all worked by hand; the
    work done along the path (trapezoids over 1e-5 m) equals it; in draft the force is the curve
    mirrored and stores its integral."""
    c = _coupler(paper_config, BUFFER)
    assert (c.buffer.stroke, c.buffer.stiffness) == (0.1, 1.0e7)  # the secant 1 MN / 0.1 m
    p = md.coupler_params(c)
    buf, nb = md.buffer_table(c)
    r, kt = c.buffer.unloading_ratio, c.transition_stiffness  # 0.5, 1e8
    s = md.new_coupler_state()

    def fb(x):  # the curve by hand
        return K0 * x if x <= 0.04 else 2.0e5 + K1 * (x - 0.04)

    def wb(x):
        return 0.5 * K0 * x * x if x <= 0.04 else 4000.0 + 0.5 * (2.0e5 + fb(x)) * (x - 0.04)

    x1 = _path([0.0, 0.07, -0.02])
    f1 = np.array([cd.coupler_force(p, T0, 0, buf, nb, s, xi) for xi in x1])
    assert f1[-1] == pytest.approx(-K0 * 0.02, rel=1e-12)  # draft: the curve mirrored, -1e5 N
    a, st = cd.coupler_energy(p, T0, 0, buf, nb, s, -0.02)
    assert st == pytest.approx(0.5 * K0 * 0.02 ** 2, rel=1e-12)  # 1000 J stored in draft
    x2 = _path([-0.02, 0.09, 0.0])
    f2 = np.array([cd.coupler_force(p, T0, 0, buf, nb, s, xi) for xi in x2])
    assert s[cd.CS_DMAX] == 0.09 and s[cd.CS_TUBE] == 0.0
    fmax = fb(0.09)  # 866.7 kN
    # the crossing r F_buf(x) = F_max - k_t (0.09 - x) on the curve's second segment, by hand
    xc = (fmax - kt * 0.09 - r * (2.0e5 - K1 * 0.04)) / (r * K1 - kt)
    assert 0.04 < xc < 0.09
    unload = r * wb(xc) + 0.5 * (r * fb(xc) + fmax) * (0.09 - xc)
    absorbed = wb(0.09) - unload
    a, st = cd.coupler_energy(p, T0, 0, buf, nb, s, 0.0)
    assert st == 0.0 and a == pytest.approx(absorbed, rel=1e-12)
    x = np.concatenate([x1, x2[1:]])
    f = np.concatenate([f1, f2[1:]])
    assert _work(x, f) == pytest.approx(absorbed, rel=1e-6)
    # reloading climbs the unloading path: at 0.088 m the transition line (x_c = 0.0854 m), at 0.03 m r F_buf
    s2 = s.copy()
    assert cd.coupler_force(p, T0, 0, buf, nb, s2, 0.088) == pytest.approx(fmax - kt * 0.002, rel=1e-12)
    assert cd.coupler_force(p, T0, 0, buf, nb, s2, 0.03) == pytest.approx(r * K0 * 0.03, rel=1e-12)


def test_buffer_table_into_the_tube_energy_by_hand(paper_config):
    """Load 0.2 m into the tube, unload into draft 0.03 m below the tube's permanent set p = 0.2 m:
    absorbed = the virgin work (buffer curve, transition, tube) less the area under the unloading
    path r F_buf(x - p) / transition line, stored = the mirrored curve's integral over 0.03 m; the
    work done along the path equals their sum."""
    c = _coupler(paper_config, BUFFER)
    p = md.coupler_params(c)
    buf, nb = md.buffer_table(c)
    r, kt, fct = c.buffer.unloading_ratio, c.transition_stiffness, c.collapse_tube.force
    xtrig = 0.1 + (fct - 1.0e6) / kt  # 0.105 m
    assert p[cd.CP_XTRIG] == pytest.approx(xtrig, rel=1e-14)
    dmax = xtrig + 0.2
    s = md.new_coupler_state()
    x = _path([0.0, dmax, 0.17])
    f = np.array([cd.coupler_force(p, T0, 0, buf, nb, s, xi) for xi in x])
    assert s[cd.CS_TUBE] == pytest.approx(0.2, rel=1e-9)
    assert f[-1] == pytest.approx(-K0 * 0.03, rel=1e-9)
    virgin = 4000.0 + 0.5 * (2.0e5 + 1.0e6) * 0.06 + 0.5 * (1.0e6 + fct) * (xtrig - 0.1) + fct * 0.2
    # crossing in buffer compression q = x - p: fct - kt (dmax - p - q) = r (2e5 + K1 (q - 0.04))
    q = (r * (2.0e5 - K1 * 0.04) - fct + kt * (dmax - 0.2)) / (kt - r * K1)
    assert 0.04 < q < 0.1
    wq = 4000.0 + 0.5 * (2.0e5 + 2.0e5 + K1 * (q - 0.04)) * (q - 0.04)
    unload = r * wq + 0.5 * (r * (2.0e5 + K1 * (q - 0.04)) + fct) * (dmax - 0.2 - q)
    stored = 0.5 * K0 * 0.03 ** 2
    a, st = cd.coupler_energy(p, T0, 0, buf, nb, s, 0.17)
    assert a == pytest.approx(virgin - unload, rel=1e-9) and st == pytest.approx(stored, rel=1e-9)
    assert _work(x, f) == pytest.approx(virgin - unload + stored, rel=1e-6)


@pytest.mark.parametrize("which", ["heading_coupler", "intermediate_coupler"])
def test_buffer_table_energy_identity_on_a_random_path(paper_config, which):
    """Work done = absorbed + stored at points along a random path with reversals into draft, the
    rigid stage and past the overload (the intermediate coupler buckles: its draft side below the
    buckled path's zero is the curve mirrored too), the work by trapezoids over 2e-5 m steps."""
    c0 = getattr(paper_config.devices, which)
    base = c0.model_dump()
    sb, fb = c0.buffer.stroke, c0.buffer.stiffness * c0.buffer.stroke
    base["buffer"] = {"curve": [[0.0, 0.0], [0.4 * sb, 0.2 * fb], [0.7 * sb, 0.45 * fb], [sb, fb]],
                      "unloading_ratio": c0.buffer.unloading_ratio}
    c = Coupler.model_validate(base)
    p = md.coupler_params(c)
    buf, nb = md.buffer_table(c)
    assert nb == 4
    xov = p[cd.CP_XOV]
    pts = _climb(np.random.default_rng(11), 8, 0.25 * xov, 0.3, -0.04)
    pts += [1.1 * xov, 1.1 * xov - 0.35, 1.2 * xov, -0.05]
    x = _path(pts, step=2e-5)
    s = md.new_coupler_state()
    f = np.empty_like(x)
    checked = 0
    for i, xi in enumerate(x):
        f[i] = cd.coupler_force(p, T0, 0, buf, nb, s, xi)
        if i % 7919 == 0 and i:
            a, st = cd.coupler_energy(p, T0, 0, buf, nb, s, xi)
            w = _work(x[: i + 1], f[: i + 1])
            assert a + st == pytest.approx(w, rel=2e-5, abs=1e-3 * fb * 1e-3), (i, xi)
            checked += 1
    assert checked > 10 and np.min(f) < 0.0
    if which == "intermediate_coupler":
        assert s[cd.CS_BUCKLED] == 1.0
    else:
        assert s[cd.CS_SHEARED] == 1.0
