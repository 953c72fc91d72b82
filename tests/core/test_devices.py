"""Couplers, series heading couplers, anti-climbers, stops: analytic areas, energy identity,
memory, shear-off (docs/model.md 6-7, Eq. 21-23)."""

from __future__ import annotations

import numpy as np
import pytest
from shapely.geometry import Polygon

from crash_env.core import devices as cd
from crash_env.model import devices as md


#: the table of a device on its built-in law (n = 0: not read)
T0 = cd.empty_table()


@pytest.fixture(scope="module")
def dev(paper_config):
    return md.device_params(paper_config)


def _drive(force, p, s, path):
    f = np.array([force(p, s, x) for x in path])
    return f


def _builtin_coupler(p, s, x):
    return cd.coupler_force(p, T0, 0, T0, 0, s, x)


def _path(points, step=2e-4):
    legs = [np.linspace(a, b, max(2, int(abs(b - a) / step) + 1)) for a, b in zip(points[:-1], points[1:])]
    return np.concatenate([legs[0]] + [leg[1:] for leg in legs[1:]])


def _work(x, f):
    return float(np.sum(0.5 * (f[1:] + f[:-1]) * np.diff(x)))


def test_coupler_cycle_area_equals_analytic_loop(dev, paper_config):
    """Load into the tube stage, unload to zero force: the loop polygon from Table 2 numbers."""
    c = paper_config.devices.heading_coupler
    kb, sb, r = c.buffer.stiffness, c.buffer.stroke, c.buffer.unloading_ratio
    fct, kt = c.collapse_tube.force, c.transition_stiffness
    fb = kb * sb
    xtrig = sb + (fct - fb) / kt
    d = 0.6
    pt = d - xtrig  # tube stroke consumed
    # unloading: f_ut = fct - kt (d - x) meets F_un = r kb (x - pt)
    xc = (fct - kt * d + r * kb * pt) / (r * kb - kt)
    loop = Polygon([(0, 0), (sb, fb), (xtrig, fct), (d, fct), (xc, r * kb * (xc - pt)), (pt, 0)])
    p, s = dev.heading_coupler, md.new_coupler_state()
    x = _path([0.0, d, pt])
    f = _drive(_builtin_coupler, p, s, x)
    assert f[-1] == pytest.approx(0.0, abs=1e-6)
    assert _work(x, f) == pytest.approx(loop.area, rel=1e-5)
    absorbed, stored = cd.coupler_energy(p, T0, 0, T0, 0, s, pt)
    assert absorbed == pytest.approx(loop.area, rel=1e-10)
    assert stored == pytest.approx(0.0, abs=1e-6)
    assert s[cd.CS_TUBE] == pytest.approx(pt, rel=1e-12)
    # reload: climbs the same path back to (d, F_ct), then the tube continues
    x2 = _path([pt, d])
    f2 = _drive(_builtin_coupler, p, s, x2)
    k = int(np.argmax(x))  # the unloading leg, reversed to increasing x
    assert np.allclose(f2, np.interp(x2, x[k:][::-1], f[k:][::-1]), rtol=0, atol=fct * 1e-3)
    assert s[cd.CS_TUBE] == pytest.approx(pt, rel=1e-12)
    assert cd.coupler_energy(p, T0, 0, T0, 0, s, d)[0] == pytest.approx(loop.area, rel=1e-10)  # reload adds nothing


@pytest.mark.parametrize("which", ["heading_coupler", "intermediate_coupler"])
def test_coupler_energy_identity_random_path(dev, which):
    """work on the device = absorbed + stored, along a path with many reversals, tension,
    tube, rigid stage and overload (shear for the heading, instability for the intermediate)."""
    p, s = getattr(dev, which), md.new_coupler_state()
    rng = np.random.default_rng(3)
    xov = p[cd.CP_XOV]
    pts = [0.0]
    for _ in range(14):
        pts.append(pts[-1] + rng.uniform(-0.15, 0.3) * xov)
    pts += [xov + 0.15, xov + 0.1, xov + 0.35]
    x = _path(pts, step=5e-5)
    f = _drive(_builtin_coupler, p, s, x)
    w = _work(x, f)
    if p[cd.CP_MODE] == cd.MODE_SHEAR:
        # the step that crosses the shearing compression does work on the trapezoid rule that the
        # law assigns exactly (to x_ov): compare with the work up to the last loaded sample.
        i = int(np.argmax(s[cd.CS_SHEARED] * (f == 0) * (x > xov)))
        w = _work(x[:i], f[:i]) + 0.5 * f[i - 1] * (xov - x[i - 1])
    absorbed, stored = cd.coupler_energy(p, T0, 0, T0, 0, s, x[-1])
    assert absorbed + stored == pytest.approx(w, rel=2e-5)
    assert absorbed > 0


def test_coupler_energy_identity_at_intermediate_points(dev):
    p, s = dev.intermediate_coupler, md.new_coupler_state()
    x = _path([0.0, 0.25, 0.08, 0.3, -0.02, 0.32, 0.2], step=5e-5)
    w = 0.0
    f_prev = cd.coupler_force(p, T0, 0, T0, 0, s, x[0])
    for k in range(1, len(x)):
        fk = cd.coupler_force(p, T0, 0, T0, 0, s, x[k])
        w += 0.5 * (fk + f_prev) * (x[k] - x[k - 1])
        f_prev = fk
        if k % 997 == 0:
            a, st = cd.coupler_energy(p, T0, 0, T0, 0, s, x[k])
            assert a + st == pytest.approx(w, rel=1e-5, abs=1.0)
            assert st >= 0


def test_velocity_reversal_no_jump_no_chatter(dev):
    """Small oscillation around a tube-stage point: the force is Lipschitz in x with the
    steepest slope of the curve, and changes only in the direction of the motion."""
    p, s = dev.heading_coupler, md.new_coupler_state()
    t = np.linspace(0.0, 1.0, 20001)
    x = 0.4 * t + 0.01 * np.sin(2 * np.pi * 15 * t)
    f = _drive(_builtin_coupler, p, s, x)
    df, dx = np.diff(f), np.diff(x)
    kmax = max(p[cd.CP_KT], p[cd.CP_KR], p[cd.CP_KB])
    assert np.all(np.abs(df) <= kmax * np.abs(dx) * (1 + 1e-9) + 1e-6)
    assert np.all(df * dx >= -1e-6)  # never against the motion: no chatter
    assert np.count_nonzero(np.diff(np.sign(dx)) != 0) > 20


def test_tube_stroke_irreversible(dev):
    p, s = dev.intermediate_coupler, md.new_coupler_state()
    cd.coupler_force(p, T0, 0, T0, 0, s, 0.25)
    used = s[cd.CS_TUBE]
    assert used > 0.1
    for x in (0.2, 0.0, -0.05, 0.1, 0.25):
        cd.coupler_force(p, T0, 0, T0, 0, s, x)
        assert s[cd.CS_TUBE] == used
    cd.coupler_force(p, T0, 0, T0, 0, s, 0.3)
    assert s[cd.CS_TUBE] == pytest.approx(used + 0.05, rel=1e-12)
    # tube energy F_ct * p is inside the absorbed energy
    assert cd.coupler_energy(p, T0, 0, T0, 0, s, 0.3)[0] > p[cd.CP_FCT] * s[cd.CS_TUBE]


def test_shear_off_is_for_good(dev):
    p, s = dev.heading_coupler, md.new_coupler_state()
    xov = p[cd.CP_XOV]
    assert cd.coupler_force(p, T0, 0, T0, 0, s, xov - 1e-5) == pytest.approx(p[cd.CP_FOV] - 1e-5 * p[cd.CP_KR], rel=1e-9)
    assert cd.coupler_force(p, T0, 0, T0, 0, s, xov + 1e-5) == 0.0
    for x in np.concatenate([np.linspace(xov, -0.5, 50), np.linspace(-0.5, 3.0, 50)]):
        assert cd.coupler_force(p, T0, 0, T0, 0, s, x) == 0.0
    assert s[cd.CS_SHEARED] == 1.0


def test_instability_characteristic(dev, paper_config):
    inst = paper_config.devices.intermediate_coupler.instability
    p, s = dev.intermediate_coupler, md.new_coupler_state()
    xov, fo = p[cd.CP_XOV], p[cd.CP_FOV]
    assert cd.coupler_force(p, T0, 0, T0, 0, s, xov + 0.5 * inst.drop_stroke) == pytest.approx(
        fo * (1 - 0.5 * (1 - inst.residual_ratio)), rel=1e-12
    )
    assert s[cd.CS_BUCKLED] == 1.0
    assert cd.coupler_force(p, T0, 0, T0, 0, s, xov + 2 * inst.drop_stroke) == pytest.approx(fo * inst.residual_ratio, rel=1e-12)


def test_series_heading_couplers(dev, paper_config):
    pa = dev.heading_coupler
    sa, sb, s1 = md.new_coupler_state(), md.new_coupler_state(), md.new_coupler_state()
    for total in np.linspace(0.0, 0.8, 161):
        f, xa = cd.series_coupler_force(pa, T0, 0, T0, 0, sa, pa, T0, 0, T0, 0, sb, total)
        assert xa == pytest.approx(total / 2, abs=1e-9)  # identical couplers share the stroke
        assert f == pytest.approx(cd.coupler_force(pa, T0, 0, T0, 0, s1, total / 2), rel=1e-9, abs=1e-3)
    assert sa[cd.CS_TUBE] == pytest.approx(sb[cd.CS_TUBE], abs=1e-9)
    # a weaker tube collapses first, the stronger one waits in its transition
    c = paper_config.devices.heading_coupler
    weak = c.model_copy(update={"collapse_tube": c.collapse_tube.model_copy(update={"force": 1.2e6})})
    pw = md.coupler_params(weak)
    sa, sb = md.new_coupler_state(), md.new_coupler_state()
    work = 0.0
    f_prev, x_prev = 0.0, 0.0
    for total in np.linspace(0.0, 1.0, 4001):
        f, xa = cd.series_coupler_force(pw, T0, 0, T0, 0, sa, pa, T0, 0, T0, 0, sb, total)
        work += 0.5 * (f + f_prev) * (total - x_prev)
        f_prev, x_prev = f, total
        fa = cd.coupler_trial_force(pw, T0, 0, T0, 0, sa, xa, 0.0)
        fb = cd.coupler_trial_force(pa, T0, 0, T0, 0, sb, total - xa, 0.0)
        assert fa == pytest.approx(fb, rel=1e-6, abs=1.0)
    assert sb[cd.CS_TUBE] == 0.0 and sa[cd.CS_TUBE] > 0.5
    assert f == pytest.approx(1.2e6, rel=1e-9)
    ea, sa_ = cd.coupler_energy(pw, T0, 0, T0, 0, sa, xa)
    eb, sb_ = cd.coupler_energy(pa, T0, 0, T0, 0, sb, total - xa)
    assert ea + sa_ + eb + sb_ == pytest.approx(work, rel=1e-4)


def test_series_pair_shears_and_stays_unloaded(dev):
    p = dev.heading_coupler
    sa, sb = md.new_coupler_state(), md.new_coupler_state()
    last = 0.0
    for total in np.linspace(0.0, 2 * p[cd.CP_XOV] + 0.01, 3000):
        last, _ = cd.series_coupler_force(p, T0, 0, T0, 0, sa, p, T0, 0, T0, 0, sb, total)
    assert last == 0.0 and sa[cd.CS_SHEARED] + sb[cd.CS_SHEARED] >= 1
    assert cd.series_coupler_force(p, T0, 0, T0, 0, sa, p, T0, 0, T0, 0, sb, 0.1)[0] == 0.0


def _series_reference(pa, sa, pb, sb, total):
    """series_coupler_force as documented, on arrays: two plain bisections of 60 halvings."""
    if sa[cd.CS_SHEARED] > 0.5 or sb[cd.CS_SHEARED] > 0.5:
        return 0.0, 0.5 * total
    span = abs(total) + 10.0
    ends = []
    for strict in (False, True):
        lo, hi = 0.5 * total - span, 0.5 * total + span
        for _ in range(60):
            mid = 0.5 * (lo + hi)
            g = cd.coupler_trial_force(pa, T0, 0, T0, 0, sa, mid, 1.0) - cd.coupler_trial_force(pb, T0, 0, T0, 0, sb, total - mid, 1.0)
            if (g > 0.0) if strict else (g >= 0.0):
                hi = mid
            else:
                lo = mid
        ends.append(hi if not strict else lo)
    xa = 0.5 * (ends[0] + ends[1])
    cd.coupler_commit(pa, T0, 0, T0, 0, sa, xa)
    cd.coupler_commit(pb, T0, 0, T0, 0, sb, total - xa)
    if sa[cd.CS_SHEARED] > 0.5 or sb[cd.CS_SHEARED] > 0.5:
        return 0.0, xa
    return cd.coupler_trial_force(pa, T0, 0, T0, 0, sa, xa, 0.0), xa


def test_series_solver_reads_the_couplers_by_value_bit_for_bit(dev, paper_config):
    """The solver evaluates the coupler law on tuples of parameters and states (no reference
    counts): the same bits as the law on the arrays, along loading, plateau, unloading and shear."""
    c = paper_config.devices.heading_coupler
    pw = md.coupler_params(c.model_copy(update={"collapse_tube": c.collapse_tube.model_copy(update={"force": 1.2e6})}))
    for pa, pb in ((dev.heading_coupler, dev.heading_coupler), (pw, dev.heading_coupler)):
        sa, sb = md.new_coupler_state(), md.new_coupler_state()
        ra, rb = md.new_coupler_state(), md.new_coupler_state()
        path = np.concatenate([np.linspace(0.0, 1.2, 601), np.linspace(1.2, 0.4, 201), np.linspace(0.4, pa[cd.CP_XOV] + pb[cd.CP_XOV] + 0.05, 401)])
        for total in path:
            for x in (-0.3, 0.5 * total, total + 0.1):
                for cap in (0.0, 1.0):
                    assert cd.coupler_trial_force(tuple(pa), T0, 0, T0, 0, tuple(sa), x, cap) == cd.coupler_trial_force(pa, T0, 0, T0, 0, sa, x, cap)
            assert cd.series_coupler_force(pa, T0, 0, T0, 0, sa, pb, T0, 0, T0, 0, sb, total) == _series_reference(pa, ra, pb, rb, total)
            assert np.array_equal(sa, ra) and np.array_equal(sb, rb)
        assert sa[cd.CS_SHEARED] + sb[cd.CS_SHEARED] >= 1


def _full_overlap(p, s, x):
    return cd.anti_climber_force(p, T0, 0, s, x, 1.0)


def test_anti_climber_eq22_and_cycle_area(dev, paper_config):
    ac = paper_config.devices.anti_climber
    p = md.anti_climber_params(ac, gap=0.05)
    s = md.new_anti_climber_state()
    ka, fs, ds, dg = ac.contact_stiffness, ac.steady_force, ac.stroke, 0.05
    du = fs / ka
    # Eq. 22 on the virgin path, each branch
    for x, ref in ((0.03, 0.0), (dg + 0.5 * du, 0.5 * fs), (dg + du + 0.3, fs), (dg + du + ds + 0.01, fs + ka * 0.01)):
        assert cd.anti_climber_force(p, T0, 0, md.new_anti_climber_state(), x, 1.0) == pytest.approx(ref, rel=1e-12)
    d = dg + du + 0.3
    x = _path([0.0, d, 0.1, d, 0.2])
    f = _drive(_full_overlap, p, s, x)
    area = Polygon([(dg, 0), (dg + du, fs), (d, fs), (d - du, 0)]).area  # = fs (d - dg - du)
    absorbed, stored = cd.anti_climber_energy(p, s, x[-1])
    assert absorbed == pytest.approx(area, rel=1e-12)
    assert stored == 0.0
    assert _work(x, f) == pytest.approx(area, rel=1e-4)
    assert np.all(f >= 0)
    assert np.all(np.abs(np.diff(f)) <= ka * np.abs(np.diff(x)) * (1 + 1e-9) + 1e-6)  # no jump
    # partial unload: stored elastic energy F^2 / (2 k_a) and the identity
    s2 = md.new_anti_climber_state()
    x = _path([0.0, d, d - 0.5 * du])
    f = _drive(_full_overlap, p, s2, x)
    a2, st2 = cd.anti_climber_energy(p, s2, x[-1])
    assert st2 == pytest.approx((0.5 * fs) ** 2 / (2 * ka), rel=1e-9)
    assert a2 + st2 == pytest.approx(_work(x, f), rel=1e-4)


def test_anti_climber_interlock(dev, paper_config):
    ac = paper_config.devices.anti_climber
    p, s = dev.anti_climber, md.new_anti_climber_state()
    s[cd.AS_PHI] = 1.0  # the plates overlap fully (anti_climber_series sets it each call)
    hold = 0.3 * ac.interlock_release_force / ac.interlock_stiffness  # a slip the teeth hold
    assert cd.anti_climber_interlock(p, s, 0.0, 0.01) == 0.0  # faces apart: no interlock
    assert cd.anti_climber_interlock(p, s, 5e5, 0.01) == 0.0  # engages at the current offset
    assert cd.anti_climber_interlock(p, s, 5e5, 0.01 + hold) == pytest.approx(-ac.interlock_stiffness * hold)
    assert cd.anti_climber_interlock_energy(p, s, 0.01 + hold) == pytest.approx(0.5 * ac.interlock_stiffness * hold**2)
    slip = 1.01 * ac.interlock_release_force / ac.interlock_stiffness
    assert cd.anti_climber_interlock(p, s, 5e5, 0.01 + slip) == 0.0  # the teeth's strength is exceeded
    assert s[cd.AS_RELEASED] == 1.0
    assert cd.anti_climber_interlock(p, s, 5e5, 0.011) == 0.0  # for good


def test_anti_climber_window_and_bottom(dev, paper_config):
    ac = paper_config.devices.anti_climber
    p = dev.anti_climber
    assert cd.anti_climber_in_window(p, 0.999 * ac.plate_height)
    assert cd.anti_climber_in_window(p, -0.999 * ac.plate_height)
    assert not cd.anti_climber_in_window(p, ac.plate_height)  # plates no longer overlap: no load
    assert not cd.anti_climber_in_window(p, -1.2 * ac.plate_height)
    xb = cd.anti_climber_bottom(p, cd.empty_table(), 0)
    assert xb == pytest.approx(p[cd.AP_DG] + ac.steady_force / ac.contact_stiffness + ac.stroke)
    s = md.new_anti_climber_state()
    assert cd.anti_climber_force(p, T0, 0, s, xb - 1e-9, 1.0) == pytest.approx(ac.steady_force)  # end of the plateau


def test_anti_climber_force_and_energy_follow_the_overlap(dev, paper_config):
    # plates of height H offset by dz overlap over H - |dz|: that share of the teeth carries the
    # crush, and the energy booked is the law's work at that share
    ac = paper_config.devices.anti_climber
    p = dev.anti_climber
    H = ac.plate_height
    assert cd.anti_climber_overlap(p, 0.0) == 1.0
    assert cd.anti_climber_overlap(p, 0.1 * H) == pytest.approx(0.9)
    assert cd.anti_climber_overlap(p, -0.75 * H) == pytest.approx(0.25)
    assert cd.anti_climber_overlap(p, 1.1 * H) == 0.0
    xb = cd.anti_climber_bottom(p, cd.empty_table(), 0)
    x = _path([0.0, 0.8 * xb, 0.6 * xb, 0.9 * xb])
    s_full, s_part = md.new_anti_climber_state(), md.new_anti_climber_state()
    f_full = _drive(_full_overlap, p, s_full, x)
    f_part = _drive(lambda p, s, xi: cd.anti_climber_force(p, T0, 0, s, xi, 0.4), p, s_part, x)
    assert np.allclose(f_part, 0.4 * f_full, rtol=1e-12, atol=0.0)
    a_full, e_full = cd.anti_climber_energy(p, s_full, x[-1])
    a_part, e_part = cd.anti_climber_energy(p, s_part, x[-1])
    assert a_part == pytest.approx(0.4 * a_full, rel=1e-12) and e_part == pytest.approx(0.4 * e_full, rel=1e-12)
    assert a_part + e_part == pytest.approx(_work(x, f_part), rel=1e-4)  # work = absorbed + stored
    # the dz passed to the series device sets the overlap
    s = md.new_anti_climber_state()
    f, _, _ = cd.anti_climber_series(p, T0, 0, s, 0.9 * xb, -1.0, 0.0, 0.5 * H)
    s1 = md.new_anti_climber_state()
    f1, _, _ = cd.anti_climber_series(p, T0, 0, s1, 0.9 * xb, -1.0, 0.0, 0.0)
    assert f == pytest.approx(0.5 * f1, rel=1e-12)


def test_stops_eq23(dev, paper_config):
    st = paper_config.devices.stops
    k, dl = st.stiffness, st.secondary_lateral_clearance
    xs = np.linspace(-3 * dl, 3 * dl, 601)
    for x in xs:  # one clearance both ways: the paper's Eq. 23
        ref = 0.0 if abs(x) < dl else k * (abs(x) - dl) * np.sign(x)
        assert cd.stop_force(k, dl, dl, x) == pytest.approx(ref, abs=1e-6)
        assert cd.stop_force(k, dl, dl, -x) == -cd.stop_force(k, dl, dl, x)
    assert cd.stop_force(k, dl, dl, 0.999999 * dl) == 0.0
    assert cd.stop_force(k, dl, dl, dl + 1e-3) == pytest.approx(k * 1e-3, rel=1e-9)
    assert cd.stop_energy(k, dl, dl, dl + 0.01) == pytest.approx(0.5 * k * 1e-4)
    # bump stop and lifting stop with their own clearances
    dc, de = st.secondary_vertical_clearance, 0.5 * st.secondary_vertical_clearance
    assert cd.stop_force(k, dc, de, 0.9 * dc) == 0.0
    assert cd.stop_force(k, dc, de, -0.9 * de) == 0.0
    assert cd.stop_force(k, dc, de, dc + 0.01) == pytest.approx(k * 0.01)
    assert cd.stop_force(k, dc, de, -de - 0.01) == pytest.approx(-k * 0.01)
    assert cd.stop_energy(k, dc, de, -de - 0.01) == pytest.approx(0.5 * k * 1e-4)


def test_coupler_axis_rotates_with_car_ends():
    axis, out = np.zeros(3), np.zeros(3)
    comp = cd.coupler_axis(np.array([0.0, 0.0, 1.0]), np.array([3.0, 0.4, 1.0]), 3.8, axis)
    assert comp == pytest.approx(3.8 - np.hypot(3.0, 0.4))
    assert axis == pytest.approx(np.array([3.0, 0.4, 0.0]) / np.hypot(3.0, 0.4))
    cd.buckled_axis(axis, 0.05, out)
    assert np.linalg.norm(out) == pytest.approx(1.0)
    assert np.arccos(out @ axis) == pytest.approx(0.05)
    assert out[1] > axis[1]  # a positive turn goes towards +y
    cd.buckled_axis(axis, -0.05, out)
    assert out[1] < axis[1]


def test_anti_climber_in_series_with_the_crush_zone(dev, paper_config):
    """Out of the plate window nothing; inside it the pair's own compression is the face approach
    less the crush zone's deformation, never beyond its bottom (then it pushes the crush zone)."""
    ac = paper_config.devices.anti_climber
    p = dev.anti_climber
    xb = cd.anti_climber_bottom(p, cd.empty_table(), 0)
    s = md.new_anti_climber_state()
    f, stack, xac = cd.anti_climber_series(p, T0, 0, s, xb + 0.2, -0.5, 0.0, 1.1 * ac.plate_height)
    assert f == 0.0 and stack < -1e299  # plates apart
    f, stack, xac = cd.anti_climber_series(p, T0, 0, s, xb + 0.2, -0.5, 0.0, 0.0)
    assert (f, stack, xac) == (pytest.approx(ac.steady_force), pytest.approx(0.2), xb)  # solid block
    # the faces part 0.1 m after the crush zone kept 0.11 m: the pair unloads elastically by 0.01 m
    f, stack, xac = cd.anti_climber_series(p, T0, 0, s, xb + 0.1, -0.5, 0.11, 0.0)
    assert xac == pytest.approx(xb - 0.01)
    assert f == pytest.approx(ac.steady_force - ac.contact_stiffness * 0.01, rel=1e-9)
