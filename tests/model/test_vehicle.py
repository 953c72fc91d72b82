"""The 38-DOF vehicle: assembled M, K, C against Eq. 2, Table A1/A2 and hand values."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

import crash_env
from crash_env.model.vehicle import DOF_NAMES


@pytest.fixture(scope="module")
def cab(paper_config):
    return crash_env.vehicle_matrices(paper_config, 0)


@pytest.fixture(scope="module")
def sym(paper_config):
    """The paper's symbols of Table A1, evaluated with the config's values."""
    s = paper_config.suspension
    ct = paper_config.car_types["cab_car"]
    bg = paper_config.bogie_types[ct.front_bogie]
    return dict(
        kpsx=s.primary.stiffness.x, kpsy=s.primary.stiffness.y, kpsz=s.primary.stiffness.z,
        kssx=s.secondary.stiffness.x, kssy=s.secondary.stiffness.y, kssz=s.secondary.stiffness.z,
        ktrx=s.traction_rod.stiffness, kar=s.anti_roll_bar.stiffness,
        lcb=ct.bogie_half_spacing, lbg=bg.half_wheelbase, dss=s.secondary.lateral_half_spacing,
        dps=s.primary.lateral_half_spacing, hcb=s.secondary.carbody_lever, hbgs=s.secondary.frame_lever,
        hbgp=s.primary.frame_lever, htrc=s.traction_rod.carbody_lever, htrb=s.traction_rod.frame_lever,
    )


def test_dof_names_follow_eq3(cab):
    assert cab.dofs[:7] == ("z_cb", "z_bg1", "z_bg2", "z_w1", "z_w2", "z_w3", "z_w4")
    assert cab.dofs[7:10] == ("beta_cb", "beta_bg1", "beta_bg2")
    assert cab.dofs[10] == "x_cb" and cab.dofs[16] == "x_w4"
    assert cab.dofs[17] == "y_cb" and cab.dofs[24] == "alpha_cb" and cab.dofs[31] == "gamma_cb"
    assert cab.dofs[-1] == "gamma_w4" and len(set(cab.dofs)) == 38
    with pytest.raises(KeyError, match="did you mean 'z_cb'"):
        cab.index("z_cbb")


def test_mass_matrix_is_eq2_with_table_a2(cab, paper_config):
    m = np.diag(cab.M)
    assert np.count_nonzero(cab.M - np.diag(m)) == 0
    ct = paper_config.car_types["cab_car"]
    tr = paper_config.bogie_types["trailer"]
    # Table A2, cab car (A1) on trailer bogies as configured; the rolling wheelsets' x entries
    # carry their spin, I_wy / r0^2 (paper.yaml: 110 kg m^2, r0 = 0.46 m)
    expect = ([35542.0, 2724.0, 2724.0] + [1642.0] * 4          # z
              + [1.68e6, 1364.0, 1364.0]                          # pitch
              + [35542.0, 2724.0, 2724.0] + [1642.0 + 110.0 / 0.46**2] * 4   # x
              + [35542.0, 2724.0, 2724.0] + [1642.0] * 4          # y
              + [82867.0, 2148.0, 2148.0] + [1192.0] * 4          # roll
              + [1.69e6, 3399.0, 3399.0] + [1212.0] * 4)          # yaw
    assert ct.carbody.mass == 35542.0 and tr.frame.mass == 2724.0
    assert (tr.wheelset.spin_inertia, tr.wheel_radius) == (110.0, 0.46)
    np.testing.assert_array_equal(m, expect)


def test_every_car_of_the_config_assembles(paper_config):
    n = len(paper_config.all_cars())
    assert n == 8
    for i in range(n):
        vm = crash_env.vehicle_matrices(paper_config, i)
        assert vm.K.shape == vm.C.shape == vm.M.shape == (38, 38)
    power = crash_env.vehicle_matrices(paper_config, "intermediate_car")
    assert power.M[power.index("z_w1"), power.index("z_w1")] == 2177.0  # power wheelset, Table A2
    # its x entry with its own spin inertia and radius (paper.yaml: 150 kg m^2, 0.46 m)
    assert power.M[power.index("x_w4"), power.index("x_w4")] == pytest.approx(2177.0 + 150.0 / 0.46**2, rel=1e-15)
    with pytest.raises(IndexError, match="index 0..7"):
        crash_env.vehicle_matrices(paper_config, 8)
    with pytest.raises(KeyError, match="did you mean 'cab_car'"):
        crash_env.vehicle_matrices(paper_config, "cab_cat")


@pytest.mark.parametrize("car_type", ["cab_car", "intermediate_car"])
def test_k_and_c_symmetric_k_psd_with_six_rigid_modes(paper_config, car_type):
    vm = crash_env.vehicle_matrices(paper_config, car_type)
    for A in (vm.K, vm.C):
        np.testing.assert_allclose(A, A.T, rtol=0, atol=1e-9 * np.abs(A).max())
    ev = np.linalg.eigvalsh(vm.K)
    tol = 1e-10 * ev.max()
    assert np.all(ev > -tol), "K must be positive semi-definite"
    assert np.sum(np.abs(ev) < tol) == 6, "a free vehicle has exactly 6 rigid-body modes"
    b = vm.body_dofs
    held = np.linalg.eigvalsh(vm.K[np.ix_(b, b)])
    assert held.min() > 1e-6 * held.max(), "with the wheelsets held no zero eigenvalue is left"
    # the six zero modes are rigid-body motions: a rigid translation in x costs no energy
    u = np.zeros(38)
    for i, d in enumerate(vm.dofs):
        if d.startswith("x_"):
            u[i] = 1.0
    assert abs(u @ vm.K @ u) < 1e-6


def test_damping_uses_the_same_elements(paper_config, cab):
    """C from the elements' damping coefficients: e.g. carbody bounce damping 4 c_ssz."""
    c = paper_config.suspension.secondary.damping.z
    assert cab.C[0, 0] == pytest.approx(4 * c)
    cpz = paper_config.suspension.primary.damping.z
    assert cab.C[3, 3] == pytest.approx(2 * cpz)
    # yaw dampers act on carbody yaw: 2 per bogie at +-d_yd
    yd = paper_config.suspension.yaw_damper
    dss = paper_config.suspension.secondary.lateral_half_spacing
    cy = paper_config.suspension.secondary.damping
    expect = 4 * yd.damping * yd.lateral_half_spacing**2 + 4 * cy.x * dss**2 + 4 * cy.y * 8.75**2
    assert cab.C[31, 31] == pytest.approx(expect)


# Table A1 of the paper (1-based (row, col) -> terms). The extraction lost the signs of the
# coupling terms, so an off-diagonal entry agrees when some choice of signs of its terms gives the
# assembled value; diagonal entries are sums of squares and must agree exactly.
TABLE_A1 = {
    (1, 1): ["4*kssz"], (1, 2): ["2*kssz"], (1, 3): ["2*kssz"],
    (2, 8): ["2*kssz*lcb"], (3, 8): ["2*kssz*lcb"],
    (2, 2): ["4*kpsz", "2*kssz"], (3, 3): ["4*kpsz", "2*kssz"],
    (2, 4): ["2*kpsz"], (2, 5): ["2*kpsz"], (3, 6): ["2*kpsz"], (3, 7): ["2*kpsz"],
    (4, 4): ["2*kpsz"], (5, 5): ["2*kpsz"], (6, 6): ["2*kpsz"], (7, 7): ["2*kpsz"],
    (4, 9): ["2*kpsz*lbg"], (6, 10): ["2*kpsz*lbg"], (5, 9): ["2*kpsz*lbg"], (7, 10): ["2*kpsz*lbg"],
    (8, 8): ["4*kssz*lcb**2", "4*kssx*hcb**2", "2*ktrx*htrc**2"],
    (8, 9): ["2*kssx*hcb*hbgs", "ktrx*htrc*htrb"], (8, 10): ["2*kssx*hcb*hbgs", "ktrx*htrc*htrb"],
    (8, 11): ["4*kssx*hcb", "2*ktrx*htrc"],
    (8, 12): ["2*kssx*hcb", "ktrx*htrc"], (8, 13): ["2*kssx*hcb", "ktrx*htrc"],
    (9, 11): ["2*kssx*hbgs", "ktrx*htrb"], (10, 11): ["2*kssx*hbgs", "ktrx*htrb"],
    (9, 14): ["2*kpsx*hbgp"], (9, 15): ["2*kpsx*hbgp"], (10, 16): ["2*kpsx*hbgp"], (10, 17): ["2*kpsx*hbgp"],
    (11, 11): ["4*kssx", "2*ktrx"], (11, 12): ["2*kssx", "ktrx"], (11, 13): ["2*kssx", "ktrx"],
    (12, 14): ["2*kpsx"], (12, 15): ["2*kpsx"], (13, 16): ["2*kpsx"], (13, 17): ["2*kpsx"],
    (14, 14): ["2*kpsx"], (15, 15): ["2*kpsx"], (16, 16): ["2*kpsx"], (17, 17): ["2*kpsx"],
    (18, 18): ["4*kssy"], (18, 25): ["4*kssy*hcb"], (18, 19): ["2*kssy"], (18, 20): ["2*kssy"],
    (19, 21): ["2*kpsy"], (19, 22): ["2*kpsy"], (20, 23): ["2*kpsy"], (20, 24): ["2*kpsy"],
    (18, 26): ["2*kssy*hbgs"], (18, 27): ["2*kssy*hbgs"],
    (19, 26): ["2*kssy*hbgs", "4*kpsy*hbgp"], (20, 27): ["2*kssy*hbgs", "4*kpsy*hbgp"],
    (19, 25): ["2*kssy*hcb"], (20, 25): ["2*kssy*hcb"],
    (19, 19): ["2*kssy", "4*kpsy"], (20, 20): ["2*kssy", "4*kpsy"],
    (19, 32): ["2*kssy*lcb"], (20, 32): ["2*kssy*lcb"],
    (21, 26): ["2*kpsy*hbgp"], (22, 26): ["2*kpsy*hbgp"], (23, 27): ["2*kpsy*hbgp"], (24, 27): ["2*kpsy*hbgp"],
    (21, 21): ["2*kpsy"], (22, 22): ["2*kpsy"], (23, 23): ["2*kpsy"], (24, 24): ["2*kpsy"],
    (22, 33): ["2*kpsy*lbg"], (24, 34): ["2*kpsy*lbg"], (21, 33): ["2*kpsy*lbg"], (23, 34): ["2*kpsy*lbg"],
    (25, 26): ["2*kssz*dss**2", "2*kssy*hcb*hbgs", "kar"], (25, 27): ["2*kssz*dss**2", "2*kssy*hcb*hbgs", "kar"],
    (25, 25): ["4*kssz*dss**2", "4*kssy*hcb**2", "2*kar"],
    (26, 26): ["2*kssz*dss**2", "2*kssy*hbgs**2", "4*kpsz*dps**2", "kar", "4*kpsy*hbgp**2"],
    (27, 27): ["2*kssz*dss**2", "2*kssy*hbgs**2", "4*kpsz*dps**2", "kar", "4*kpsy*hbgp**2"],
    (26, 32): ["2*kssy*hbgs*lcb"], (27, 32): ["2*kssy*hbgs*lcb"],
    (26, 28): ["2*kpsz*dps**2"], (26, 29): ["2*kpsz*dps**2"], (27, 30): ["2*kpsz*dps**2"], (27, 31): ["2*kpsz*dps**2"],
    (28, 28): ["2*kpsz*dps**2"], (29, 29): ["2*kpsz*dps**2"], (30, 30): ["2*kpsz*dps**2"], (31, 31): ["2*kpsz*dps**2"],
    (32, 32): ["4*kssx*dss**2", "4*kssy*lcb**2"],
    (35, 33): ["2*kpsx*dps**2"], (36, 33): ["2*kpsx*dps**2"], (37, 34): ["2*kpsx*dps**2"], (38, 34): ["2*kpsx*dps**2"],
    (33, 33): ["2*kssx*dss**2", "4*kpsx*dps**2", "4*kpsy*lbg**2"],
    (34, 34): ["2*kssx*dss**2", "4*kpsx*dps**2", "4*kpsy*lbg**2"],
    (35, 35): ["2*kpsx*dps**2"], (36, 36): ["2*kpsx*dps**2"], (37, 37): ["2*kpsx*dps**2"], (38, 38): ["2*kpsx*dps**2"],
}

# Entries where Table A1 as extracted and the assembly disagree. The assembly is right in each:
#  - (12,12), (13,13): the bogie's longitudinal stiffness must include its traction rod, as
#    (11,11) = 4 k_ssx + 2 k_trx does for the carbody (two rods there, one per bogie here);
#  - (9,9), (10,10): likewise the rod's pitch lever term k_trx h_trb^2;
#  - (12,9), (13,10): the rod's x-pitch coupling k_trx h_trb is missing while (9,12) lists it;
#  - (12,11), (13,11), (11,9), (9,8), (12,8): transposes printed without the rod term that their
#    mirror entries (11,12), (9,11), (8,9), (8,12) carry; K is symmetric;
#  - (9,25), (10,25), (9,26), (10,27): pitch-roll couplings a longitudinal rod on the centre line
#    cannot produce (0 in the assembly); they look like (9,8)/(9,9)-type terms misplaced;
#  - (26,20), (26,21), (27,22), (27,23): off by one; the mirror entries (21,26), (22,26), (23,27),
#    (24,27) and the geometry give (26,21), (26,22), (27,23), (27,24).
PINNED = {
    (12, 12): ["2*kssx", "4*kpsx", "ktrx"], (13, 13): ["2*kssx", "4*kpsx", "ktrx"],
    (9, 9): ["4*kpsz*lbg**2", "2*kssx*hbgs**2", "4*kpsx*hbgp**2", "ktrx*htrb**2"],
    (10, 10): ["4*kpsz*lbg**2", "2*kssx*hbgs**2", "4*kpsx*hbgp**2", "ktrx*htrb**2"],
    (12, 9): ["2*kssx*hbgs", "4*kpsx*hbgp", "ktrx*htrb"], (13, 10): ["2*kssx*hbgs", "4*kpsx*hbgp", "ktrx*htrb"],
    (12, 11): ["2*kssx", "ktrx"], (13, 11): ["2*kssx", "ktrx"],
    (9, 25): [], (10, 25): [], (9, 26): [], (10, 27): [],
    (26, 20): [], (27, 22): [],
    (9, 8): ["2*kssx*hbgs*hcb", "ktrx*htrb*htrc"], (10, 8): ["2*kssx*hbgs*hcb", "ktrx*htrb*htrc"],
    (11, 9): ["2*kssx*hbgs", "ktrx*htrb"], (11, 10): ["2*kssx*hbgs", "ktrx*htrb"],
    (12, 8): ["2*kssx*hcb", "ktrx*htrc"], (13, 8): ["2*kssx*hcb", "ktrx*htrc"],
}
PRINTED_DIFFERENTLY = {  # what the extracted Table A1 prints for the pinned entries
    (12, 12): ["2*kssx", "4*kpsx"], (13, 13): ["2*kssx", "4*kpsx"],
    (9, 9): ["4*kpsz*lbg**2", "2*kssx*hbgs**2", "4*kpsx*hbgp**2"],
    (10, 10): ["4*kpsz*lbg**2", "2*kssx*hbgs**2", "4*kpsx*hbgp**2"],
    (12, 9): ["2*kssx*hbgs", "4*kpsx*hbgp"], (13, 10): ["2*kssx*hbgs", "4*kpsx*hbgp"],
    (12, 11): ["2*kssx"], (13, 11): ["2*kssx"],
    (9, 25): ["ktrx*htrb*htrc"], (10, 25): ["ktrx*htrb*htrc"], (9, 26): ["ktrx*htrb**2"], (10, 27): ["ktrx*htrb**2"],
    (26, 20): ["2*kpsy*hbgp"], (27, 22): ["2*kpsy*hbgp"],
    (9, 8): ["2*kssx*hbgs*hcb"], (10, 8): ["2*kssx*hbgs*hcb"],
    (11, 9): ["2*kssx*hbgs"], (11, 10): ["2*kssx*hbgs"],
    (12, 8): ["2*kssx*hcb"], (13, 8): ["2*kssx*hcb"],
}


def _agrees(value, terms, sym, diagonal):
    vals = [eval(t, {}, sym) for t in terms]  # noqa: S307 - fixed expressions above
    if not vals:
        return abs(value) < 1e-9
    if diagonal:
        return np.isclose(value, sum(vals), rtol=1e-12)
    return any(np.isclose(value, sum(s * v for s, v in zip(signs, vals)), rtol=1e-12, atol=1e-6)
               for signs in itertools.product((1, -1), repeat=len(vals)))


@pytest.mark.parametrize("entry", sorted(TABLE_A1))
def test_table_a1_entry(cab, sym, entry):
    i, j = entry
    assert _agrees(cab.K[i - 1, j - 1], TABLE_A1[entry], sym, i == j), (
        f"K{entry} = {cab.K[i - 1, j - 1]:.6g} vs Table A1 {TABLE_A1[entry]}")
    assert cab.K[j - 1, i - 1] == pytest.approx(cab.K[i - 1, j - 1])


@pytest.mark.parametrize("entry", sorted(PINNED))
def test_table_a1_disagreements_are_pinned(cab, sym, entry):
    """The assembly gives the physically complete value, and it differs from the print."""
    i, j = entry
    value = cab.K[i - 1, j - 1]
    assert _agrees(value, PINNED[entry], sym, i == j)
    assert not _agrees(value, PRINTED_DIFFERENTLY[entry], sym, i == j)


def test_table_a1_diagonal_is_complete(cab, sym):
    """Every diagonal entry of the assembly is covered by Table A1 or a pinned entry."""
    for k in range(1, 39):
        assert (k, k) in TABLE_A1 or (k, k) in PINNED, DOF_NAMES[k - 1]


def test_carbody_bounce_frequency_against_series_springs(paper_config):
    """Hand value: per bogie two secondary springs in series with four primary springs; the
    bogie mass is small beside the carbody's, so the coupled mode lies within 2 % of it
    (about 1 Hz with the paper's values)."""
    s = paper_config.suspension
    for car_type in ("cab_car", "intermediate_car"):
        m = paper_config.car_types[car_type].carbody.mass
        per_bogie = 1.0 / (1.0 / (2 * s.secondary.stiffness.z) + 1.0 / (4 * s.primary.stiffness.z))
        hand = np.sqrt(2 * per_bogie / m) / (2 * np.pi)
        modes = crash_env.modal_analysis(paper_config).vehicles[car_type]
        bounce = [md for md in modes if md.name == "carbody bounce"]
        assert len(bounce) == 1
        assert bounce[0].frequency == pytest.approx(hand, rel=0.02)
        assert 0.9 < hand < 1.1
