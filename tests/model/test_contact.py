"""Trace-line contact geometry, rolling-radius difference and equivalent conicity: NumPy, so
every test but the table lookup's (a compiled kernel) is marked ``no_kernels`` (tests/conftest.py)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from crash_env.model import contact as C
from crash_env.model import profiles as P


@pytest.fixture(scope="module")
def s1002_uic60():
    # the reference pair: S1002 on UIC60 at 1:40, gauge 1435 mm, back-to-back 1360 mm
    return C.pair_geometry(P.s1002(), P.uic60(), 0.46, 1.360, 1.435, 0.025, "worn", 8.0e10, 0.28)


@pytest.fixture(scope="module")
def rrd(s1002_uic60):
    y = np.linspace(0.0, 0.008, 81)
    return y, C.rolling_radius_difference(s1002_uic60, y)


def _brute_force_min_gap(geo, side, y, roll, yaw):
    """Least vertical gap between the whole wheel surface and the rail, by a 2-D scan over
    (rolling circle, circle angle), independent of the trace-line closed form."""
    sgn = 1.0 if side == 0 else -1.0
    eta = sgn * (geo.rolling_circle_half_distance + geo.s)
    r = geo.nominal_radius + geo.f
    ex = np.array([math.cos(yaw), math.sin(yaw), 0.0])
    ey1 = np.array([-math.sin(yaw), math.cos(yaw), 0.0])
    ez = np.array([0.0, 0.0, 1.0])
    ey2 = math.cos(roll) * ey1 + math.sin(roll) * ez
    ez2 = -math.sin(roll) * ey1 + math.cos(roll) * ez
    e2 = -ez2
    best = np.inf
    for theta in np.linspace(math.pi / 2 - 0.08, math.pi / 2 + 0.08, 801):
        p = eta[:, None] * ey2 + r[:, None] * (math.cos(theta) * ex + math.sin(theta) * e2)
        yy = y + p[:, 1]
        gap = geo.axle_height + p[:, 2] - np.interp(yy, geo.rail_y[side], geo.rail_z[side], left=-1, right=-1)
        best = min(best, gap.min())
    return best


@pytest.mark.no_kernels
@pytest.mark.parametrize("side, y, roll, yaw", [(0, 0.003, 0.004, 0.01), (1, -0.002, -0.006, -0.015), (0, 0.0065, 0.0, 0.02)])
def test_trace_line_equals_brute_force_minimum(s1002_uic60, side, y, roll, yaw):
    cands = C.trace_contact(s1002_uic60, side, np.array([y]), roll, yaw)[0]
    trace = cands[:, C.Q.GAP].min()
    brute = _brute_force_min_gap(s1002_uic60, side, y, roll, yaw)
    # the scan over theta is discrete (2e-4 rad steps): it can only overestimate the minimum
    assert brute >= trace - 2e-8
    assert brute == pytest.approx(trace, abs=3e-7)


@pytest.mark.no_kernels
def test_centred_wheelset_is_symmetric(s1002_uic60):
    geo = s1002_uic60
    y = np.linspace(-0.01, 0.01, 41)
    left = C.trace_contact(geo, 0, y, 0.003, 0.01)
    right = C.trace_contact(geo, 1, -y, -0.003, -0.01)
    # mirror y -> -y: same gap, radius, G, ellipse; lateral offset and contact angle change sign
    for q in (C.Q.GAP, C.Q.RADIUS, C.Q.HERTZ_G, C.Q.A_COEF, C.Q.S):
        np.testing.assert_allclose(left[..., q], right[..., q], rtol=1e-9, atol=1e-12)
    for q in (C.Q.DY, C.Q.ANGLE):
        np.testing.assert_allclose(left[..., q], -right[..., q], rtol=1e-9, atol=1e-12)
    c0 = C.trace_contact(geo, 0, np.zeros(1))[0]
    assert c0[:, C.Q.GAP].min() == pytest.approx(0.0, abs=1e-12)  # gap exactly zero at the nominal pose
    d = C.rolling_radius_difference(geo, np.array([0.0]))
    assert d["delta_r"][0] == pytest.approx(0.0, abs=1e-12)
    assert d["roll"][0] == pytest.approx(0.0, abs=1e-10)


@pytest.mark.no_kernels
def test_rolling_radius_difference_grows_and_jumps_at_flange_clearance(s1002_uic60, rrd):
    y, d = rrd
    dr = d["delta_r"]
    assert np.all(np.diff(dr) > 0)  # grows with lateral shift
    steps = np.diff(dr)
    flange = d["flange_left"]
    k = int(np.argmax(flange)) - 1  # last shift with tread contact on the left wheel
    assert k >= 0 and flange[k + 1:].all() and not flange[: k + 1].any()
    y_jump = 0.5 * (y[k] + y[k + 1])
    # expected flange clearance per side: (gauge - back-to-back - 2 flange thickness) / 2 = 5 mm
    clearance = 0.5 * (1.435 - 1.360 - 2 * P.s1002().flange_thickness())
    assert clearance == pytest.approx(0.005, abs=1e-5)
    assert abs(y_jump - clearance) < 0.001
    assert steps[k] > 10 * np.median(steps)  # a jump, not a slope change
    assert steps[k] > 0.001  # S1002 jumps by more than 1 mm of radius onto its flange root


# The recalled S1002 / UIC60 1:40 conicity band (0.15-0.20, no citable source) is replaced by
# the cited benchmark checks of tests/model/test_wheel_rail_benchmarks.py (EN 15302 Annexes D-F,
# Manchester contact benchmark).


def _knife_edge_rail(crown_radius=0.005, gauge_depth=0.014):
    """Rail head of a small circular crown (radius crown_radius) continued by straight flanks
    tangent at 75 deg, 20 mm deep: a near knife-edge rail."""
    a = math.radians(75.0)
    u1 = np.linspace(0.0, crown_radius * math.sin(a), 400)
    h1 = -(crown_radius - np.sqrt(crown_radius**2 - u1**2))
    t = np.linspace(0.0, 0.020, 201)[1:]
    half_u = np.concatenate([u1, u1[-1] + t / math.tan(a)])
    half_h = np.concatenate([h1, h1[-1] - t])
    u = np.concatenate([-half_u[:0:-1], half_u])
    h = np.concatenate([half_h[:0:-1], half_h])
    return P.RailProfile("knife-edge", u, h, gauge_depth)


@pytest.mark.no_kernels
@pytest.mark.parametrize("cant", [0.0, 0.025])
@pytest.mark.parametrize("amplitude", [0.001, 0.003, 0.006])
def test_coned_wheels_on_knife_edge_rails_analytic_conicity(cant, amplitude):
    # Analytic solution [D, derived here]: wheels that are pure cones of taper lam (no flange) on
    # knife-edge rails whose tips are +-b from the track centre. The lowest point of a wheel at
    # axial coordinate eta lies at track y = y + eta cos(phi) + r sin(phi) (docs/references.md 2.2,
    # zero yaw), so the contact moves along the axle by y + r0 phi, and
    #     delta_r = 2 lam (y + r0 phi),   phi = delta_r / (2 b)   (the rolled-up wheel rises)
    # give delta_r = 2 lam y / (1 - lam r0 / b), linear in y: the equivalent conicity is
    # lam / (1 - lam r0 / b) at every amplitude (3.2 % above lam for lam = 0.05, r0 = 0.46 m).
    # Neglected: the 5 mm crown radius R_r (it adds R_r phi to the shift, R_r / r0 = 1 % of the
    # 3.2 % correction, 3e-4) and cos(phi) - 1 ~ 1e-5; hence rel = 1e-3. At zero roll (the EN
    # 15302 convention, the default) the contact moves by y alone: exactly lam.
    lam, r0 = 0.05, 0.46
    s = np.linspace(-0.070, 0.060, 1301)
    wheel = P.WheelProfile("cone 1:20", s, -lam * s, back_face=-0.070)
    geo = C.pair_geometry(wheel, _knife_edge_rail(), r0, 1.360, 1.435, cant, "worn", 8.0e10, 0.28)
    b = float(geo.rail_y[0][np.argmax(geo.rail_z[0])])  # rail tip, left rail
    expected = lam / (1.0 - lam * r0 / b)
    assert C.conicity_of(geo, amplitude, solve_roll=True) == pytest.approx(expected, rel=1e-3)
    assert C.conicity_of(geo, amplitude) == pytest.approx(lam, rel=1e-6)


@pytest.mark.no_kernels
def test_equivalent_conicity_api(paper_config):
    import crash_env

    gamma = crash_env.equivalent_conicity(paper_config, amplitude=0.003)
    assert 0.0 < gamma < 0.5
    with pytest.raises(ValueError, match="amplitude"):
        crash_env.equivalent_conicity(paper_config, amplitude=-0.001)


@pytest.mark.no_kernels
def test_hertz_ellipse_sphere_limit():
    # equal curvatures: circular contact a = b = (3 N R / (4 E*))^(1/3), R = 1 / (sum of curvatures)
    k = 1.0 / 0.3
    a, b = C.hertz_ellipse(k, k, 8.0e10, 0.28)
    young = 2 * 8.0e10 * 1.28
    e_star = young / (2 * (1 - 0.28**2))
    expected = (3 * 1.0 * (1 / k) / (4 * e_star)) ** (1 / 3)  # sphere of R = 1/k on a plane
    assert a == pytest.approx(expected, rel=1e-3)
    assert b == pytest.approx(expected, rel=1e-3)


@pytest.mark.no_kernels
def test_hertz_ellipse_area_against_quadrature():
    # independent check of the elongated case: Hertz pressure p0 sqrt(1 - x^2/a^2 - y^2/b^2)
    # must produce the surface displacement that closes the gap A x^2 + B y^2 (at the centre,
    # approach = integral of p / (pi E*) / dist); compare the approach from the ellipse with the
    # Boussinesq integral evaluated numerically.
    from scipy.integrate import dblquad

    kx, ky = 1.0 / 0.46, 0.5  # wheel rolling radius vs a nearly conformal lateral curvature
    N = 7.0e4
    ac, bc = C.hertz_ellipse(kx, ky, 8.0e10, 0.28)
    a, b = ac * N ** (1 / 3), bc * N ** (1 / 3)
    young = 2 * 8.0e10 * 1.28
    e_star = young / (2 * (1 - 0.28**2))
    p0 = 3 * N / (2 * np.pi * a * b)
    # displacement sum at (x, 0) minus at the centre must equal A x^2 (A = kx/2)
    def approach(x0):
        f = lambda r, t: p0 * np.sqrt(max(1 - ((x0 + r * np.cos(t)) / a) ** 2 - (r * np.sin(t) / b) ** 2, 0.0))  # noqa: E731
        val, _ = dblquad(f, 0, 2 * np.pi, 0, lambda t: 2 * max(a, b) + abs(x0))
        return val / (np.pi * e_star)
    x0 = 0.5 * a
    assert approach(0.0) - approach(x0) == pytest.approx(0.5 * kx * x0**2, rel=0.02)


def test_table_lookup_matches_trace_line(paper_config):
    # the compiled lookup returns the trace line at table nodes and interpolates between them
    from crash_env.core import wheel_rail as W

    cfg = paper_config.model_copy(update={"wheel_rail": paper_config.wheel_rail.model_copy(
        update={"table_roll_points": 5, "table_yaw_points": 3})})
    geo = C.contact_geometry(cfg, "power")
    t = C.build_contact_tables(cfg, "power", geo)
    v = np.empty((2, C.N_Q))
    # a node: lateral axis y + r0 sin(roll) = 3.1 mm, roll -0.01, yaw 0.02
    y_node = 0.0031 - geo.nominal_radius * math.sin(-0.01)
    assert W.lookup_contact(t.geometry, t.grid, 1, 0.02, -0.01, y_node, v) == 0
    np.testing.assert_allclose(v, C.trace_contact(geo, 1, np.array([y_node]), -0.01, 0.02)[0], rtol=1e-7, atol=1e-10)
    # between nodes, on the paper's grid (0.1 mm x 5 mrad x 5 mrad): the tread gap must stay
    # well inside the ~0.1 mm static Hertz penetration (errors grow only near contact jumps)
    paper = C.build_contact_tables(paper_config, "power", geo)
    rng = np.random.default_rng(1)
    errors = []
    for y, roll, yaw in rng.uniform([-0.008, -0.015, -0.015], [0.008, 0.015, 0.015], size=(60, 3)):
        W.lookup_contact(paper.geometry, paper.grid, 0, yaw, roll, y, v)
        exact = C.trace_contact(geo, 0, np.array([y]), roll, yaw)[0]
        errors.append(abs(v[0, C.Q.GAP] - exact[0, C.Q.GAP]))
    assert np.median(errors) < 1e-6 and np.percentile(errors, 90) < 3e-6 and max(errors) < 2e-5
    beyond = -t.grid[W.G_Y0] + 0.005  # 5 mm past the table's lateral edge
    assert W.lookup_contact(t.geometry, t.grid, 0, 0.0, 0.0, beyond, v) == 1  # beyond the table: flagged


@pytest.mark.no_kernels
def test_plot_contact_writes_png(paper_config, tmp_path):
    from crash_env.plots.contact import plot_contact

    out = plot_contact(paper_config, tmp_path / "contact.png")
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert [p.name for p in tmp_path.iterdir()] == ["contact.png"]  # no temporary file left
