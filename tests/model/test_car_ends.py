"""Crush coefficients (Eq. 16-20, Table 1), car-end contact (Eq. 10) on the section overlap,
the shear-vs-tube rule and the device figure."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import quad
from shapely.geometry import Polygon

import crash_env
from crash_env.config import ConfigError, load_config
from crash_env.core import devices as cd
from crash_env.model import car_ends as ce
from crash_env.model import devices as md


def test_table1_validation_body():
    """Paper Table 1 (fitting formula column): lambda 0.166, eta 0.673 at volume ratio 0.2,
    28 m/s. The paper's lambda excludes the section factor (docs/model.md 5: xi_lambda_SV(1) = 0.981
    implies a section ratio near 1.07); eta has xi_eta_SV = 1 for any SV != 0."""
    lam, eta = crash_env.crush_coefficients(0.2, 28.0, 0.0)
    lam_no_sv = lam / ce._core.xi_lambda_section(0.0)
    assert lam_no_sv == pytest.approx(0.166, rel=0.02)
    lam1, eta1 = crash_env.crush_coefficients(0.2, 28.0, 1.07)
    assert lam1 == pytest.approx(0.166, rel=0.02)
    assert eta1 == pytest.approx(0.673, rel=0.02)
    assert eta == pytest.approx(1.314 * eta1, rel=1e-12)


def test_solid_body_and_fit_checkpoints():
    lam, eta = crash_env.crush_coefficients(1.0, 40.0, 1.0)
    assert lam == pytest.approx(0.998 * 1.001 * 0.981, rel=2e-3)
    assert eta == pytest.approx(0.901, rel=2e-3)


def test_crush_coefficients_reject_out_of_range():
    with pytest.raises(ValueError, match="volume_ratio"):
        crash_env.crush_coefficients(1.2, 20.0, 1.0)
    with pytest.raises(ValueError, match="velocity"):
        crash_env.crush_coefficients(0.2, -1.0, 1.0)
    with pytest.raises(ValueError, match="section_ratio"):
        crash_env.crush_coefficients(0.2, 20.0, 3.0)


@pytest.fixture(scope="module")
def interface(paper_config):
    return ce.car_end_interface(paper_config.car_ends, "intermediate")


def _contact(it, x, xdot=13.0, dy=0.0, dz=0.0, vy=0.0, vz=0.0, s=None):
    n = it.section.shape[0]
    s = ce.new_car_end_state() if s is None else s
    out = np.zeros(cd.CAR_END_NOUT)
    cd.car_end_contact(it.params, cd.empty_table(), 0, it.section, n, it.section, n, dy, dz, x, xdot, vy, vz, s, ce.new_car_end_scratch(n, n), out)
    return out, s


def test_elastic_branch_eq10(interface, paper_config):
    c = paper_config.car_ends
    out, s = _contact(interface, 1e-5, xdot=13.0)
    lam, eta = crash_env.crush_coefficients(c.intermediate.volume_ratio, 13.0, 0.0)
    area = Polygon(interface.section).area
    tau = crash_env.shape_coefficient(interface.section, Polygon(interface.section).centroid.coords[0])
    k = lam * c.case_coefficient * math.pi * c.youngs_modulus / (2 * (1 - c.poisson_ratio**2)) * area / tau
    assert out[cd.EO_P] == pytest.approx(k * 1e-5, rel=1e-10)
    # eta as fitted, capped at car_ends.steady_ratio_max (1: no plateau above the peak)
    assert (s[cd.ES_LAMBDA], s[cd.ES_ETA]) == pytest.approx((lam, min(eta, c.steady_ratio_max)), rel=1e-12)
    assert out[cd.EO_AREA] == pytest.approx(area, rel=1e-12)


def test_crush_path_energy_and_permanent_set(interface, paper_config):
    c = paper_config.car_ends
    s = ce.new_car_end_state()
    xs = np.concatenate([np.linspace(0, 0.2, 20001), np.linspace(0.2, 0.15, 501), np.linspace(0.15, 0.3, 1501)])
    f = np.array([_contact(interface, x, s=s)[0][cd.EO_P] for x in xs])
    eta = s[cd.ES_ETA]
    assert f[20000] == pytest.approx(eta * c.peak_force, rel=1e-12)  # steady stage
    assert f[-1] == pytest.approx(eta * c.peak_force, rel=1e-12)
    assert f.max() == pytest.approx(max(1.0, eta) * c.peak_force, rel=1e-9)
    k = s[cd.ES_K]
    xp = 0.3 - eta * c.peak_force / k  # permanent crush after unloading from x_max = 0.3
    assert _contact(interface, xp - 1e-6, s=s.copy())[0][cd.EO_P] == 0.0
    assert _contact(interface, 0.5 * (xp + 0.3), s=s.copy())[0][cd.EO_P] == pytest.approx(0.5 * eta * c.peak_force, rel=1e-6)
    assert f[20500] == 0.0
    w = float(np.sum(0.5 * (f[1:] + f[:-1]) * np.diff(xs)))
    absorbed, stored = cd.car_end_energy(interface.params, cd.empty_table(), 0, s, xs[-1])
    assert absorbed + stored == pytest.approx(w, rel=1e-5)
    # the envelope's work against quadrature of the Eq. 10 path (independent of the kernel's sums)
    xt1 = c.peak_force / k
    interp = lambda x: c.peak_force * (1 - (1 - eta) * (3 * ((x - xt1) / c.transition_crush) ** 2 - 2 * ((x - xt1) / c.transition_crush) ** 3))  # noqa: E731
    ref = 0.5 * c.peak_force * xt1 + quad(interp, xt1, xt1 + c.transition_crush)[0] + eta * c.peak_force * (0.3 - xt1 - c.transition_crush)
    assert absorbed + 0.5 * (eta * c.peak_force) ** 2 / k == pytest.approx(ref, rel=1e-10)


def test_offset_moves_force_to_overlap_centroid_and_friction(interface, paper_config):
    dy, dz = 0.3, -0.5
    out, s = _contact(interface, 1e-4, dy=dy, dz=dz, vy=0.2, vz=-0.1)
    poly = Polygon(interface.section)
    ov = poly.intersection(Polygon(interface.section + [dy, dz]))
    assert out[cd.EO_AREA] == pytest.approx(ov.area, rel=1e-12)
    assert (out[cd.EO_CY], out[cd.EO_CZ]) == pytest.approx((ov.centroid.x, ov.centroid.y), abs=1e-12)
    full, _ = _contact(interface, 1e-4)
    assert 0 < out[cd.EO_P] < full[cd.EO_P]
    mu, vreg = paper_config.car_ends.friction, paper_config.car_ends.friction_regularisation_speed
    ft = np.hypot(out[cd.EO_FY], out[cd.EO_FZ])
    assert ft == pytest.approx(mu * out[cd.EO_P] * np.hypot(0.2, 0.1) / np.hypot(np.hypot(0.2, 0.1), vreg), rel=1e-12)
    assert out[cd.EO_FY] < 0 < out[cd.EO_FZ]  # opposes the sliding of B on A
    none, _ = _contact(interface, 0.1, dy=10.0)
    assert none[cd.EO_P] == 0.0 and none[cd.EO_AREA] == 0.0


def test_coefficients_fixed_at_first_contact(interface):
    out, s = _contact(interface, 1e-4, xdot=30.0)
    lam = s[cd.ES_LAMBDA]
    _contact(interface, 2e-4, xdot=5.0, s=s)
    assert s[cd.ES_LAMBDA] == lam and s[cd.ES_VIMPACT] == 30.0


def test_shear_force_rule(paper_config, paper_path):
    assert crash_env.shear_force_for(1.5e6) == pytest.approx(1.55e6)
    assert crash_env.shear_force_for(1.7e6) > 1.7e6  # Table 4 scheme 6 stays feasible
    c = paper_config.devices.heading_coupler
    good = c.model_copy(update={"collapse_tube": c.collapse_tube.model_copy(update={"force": 1.7e6, "stroke": 1.15})})
    good = good.model_copy(update={"shear_force": crash_env.shear_force_for(1.7e6)})
    p, s = md.coupler_params(good), md.new_coupler_state()
    for x in np.linspace(0, p[cd.CP_XFULL], 200):
        cd.coupler_force(p, cd.empty_table(), 0, cd.empty_table(), 0, s, x)
    assert s[cd.CS_SHEARED] == 0.0 and s[cd.CS_TUBE] == pytest.approx(1.15, rel=1e-9)
    cd.coupler_force(p, cd.empty_table(), 0, cd.empty_table(), 0, s, p[cd.CP_XOV] + 1e-3)  # overload only after the whole tube
    assert s[cd.CS_SHEARED] == 1.0
    assert cd.coupler_energy(p, cd.empty_table(), 0, cd.empty_table(), 0, s, 0.0)[0] > 1.7e6 * 1.15
    with pytest.raises(ConfigError, match=r"shear_force = 1550000.0: must exceed collapse_tube.force"):
        load_config(paper_path, overrides=["devices.heading_coupler.collapse_tube.force=1.6e6"])


def test_plot_devices(paper_config, tmp_path):
    from crash_env.plots.devices import device_paths, plot_devices

    curves = device_paths(paper_config)
    assert {"heading coupler", "intermediate coupler", "anti-climber", "cab car end"} <= set(curves)
    out = plot_devices(paper_config, tmp_path / "devices.png")
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert [p.name for p in tmp_path.iterdir()] == ["devices.png"]
