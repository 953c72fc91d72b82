"""The EN 15227 verdicts of a run (docs/model-notes.md "Verdicts"): derailment, override, survival
space, deceleration, and the laws behind them (crush-zone end, the car-end law inside its fit, the
contact's damping, the heading coupler's carrier)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import quad

import crash_env
from crash_env.core import devices as cd
from crash_env.core import simulation as S
from crash_env.metrics import pulse_mean_deceleration, signed_window_extreme, survival_space
from crash_env.model import car_ends as ce
from crash_env.model.pack import pack

EN40 = {"scenario.impact_speed": 10.0, "scenario.carbody_raise": 0.04}


def _run_from(cfg, lift_of_first_wheelset):
    """Both trainsets at rest from the static start, the front wheelset of the first car raised by
    the given height [m]: the run's status and the largest wheel lift it saw."""
    p, info = pack(cfg)
    x, v = info.x0.copy(), np.zeros_like(info.v0)
    x[0, S.WS_Z] += lift_of_first_wheelset  # z up: the wheelset above its rails
    ni, nc = p.if_cars.shape[0], x.shape[0]
    hist = np.zeros((info.n_steps // info.out_every + 2, S.n_channels(nc, ni)))
    inf, lift = np.zeros(4), np.zeros(nc)
    S.run(p, x, v, np.zeros((ni, S.I_N)), hist, np.zeros(nc), lift, inf)
    return S.STATUS_NAMES[int(inf[0])], float(lift.max()), int(inf[1])


def test_a_wheel_above_its_flange_fails_the_run():
    cfg = crash_env.load_config("small", {"scenario.end_time": 0.02})
    flange = 0.028
    status, lift, steps = _run_from(cfg, 1.05 * flange)
    assert status == "derailed" and lift > flange and steps == 1  # at once, whether or not it moved sideways
    status, lift, steps = _run_from(cfg, 0.9 * flange)
    assert status != "derailed" and 0.85 * flange < lift < flange and steps == 200
    # the limit is the configured fraction of the flange height
    low = crash_env.load_config("small", {"scenario.end_time": 0.02, "verdicts.derailment_lift_fraction": 0.8})
    assert _run_from(low, 0.9 * flange)[0] == "derailed"


@pytest.mark.slow
def test_no_scored_random_design_lifts_a_wheel_above_the_limit():
    p = crash_env.problem("paper", "extended", overrides={"integration.fidelity": "fast"})
    results = crash_env.evaluate_batch([p.random_design(seed) for seed in range(50)], config=p.config,
                                       space="extended")
    statuses = [r.status for r in results]
    scored = [r for r in results if r.ok]
    assert scored  # the check is not empty
    for r in scored:
        limit = r.settings["derailment_lift_m"]
        assert max(v.indicators.wheel_lift for v in r.vehicles) <= limit
        assert r.verdicts["derailment"].passed
    for r in results:
        if r.status == "derailed":
            assert not r.verdicts["derailment"].passed and r.tcss is None
    assert set(statuses) <= {"end_time", "collision_over", "derailed", "override", "survival_space"}


# ---- crush zone and survival space ----------------------------------------------------------------
def _push(it, xs, xdot=13.0):
    n = it.section.shape[0]
    s = ce.new_car_end_state()
    out = np.zeros(cd.CAR_END_NOUT)
    scratch = ce.new_car_end_scratch(n, n)
    f = []
    for x in xs:
        cd.car_end_contact(it.params, cd.empty_table(), 0, it.section, n, it.section, n, 0.0, 0.0, x, xdot, 0.0, 0.0, s, scratch, out)
        f.append(out[cd.EO_P])
    return np.array(f), s


def test_crush_zone_ends_in_the_survival_structure(paper_config):
    """A constant push through the pair's crush zones (2 L, two equal ends): the force holds the
    steady level up to 2 L, then rises with the survival structures' series stiffness; the energy
    absorbed is the force's integral; each end's survival-space crush is its half less L."""
    it = ce.car_end_interface(paper_config.car_ends, "intermediate")
    L = paper_config.car_ends.intermediate.length
    ks = paper_config.car_ends.intermediate.survival_stiffness
    xs = np.linspace(0.0, 2 * L + 0.12, 24001)
    f, s = _push(it, xs)
    steady = s[cd.ES_ETA] * s[cd.ES_PPEAK]
    zone = xs <= 2 * L
    late = zone & (xs > 0.2)
    assert np.allclose(f[late], steady, rtol=1e-12)
    past = ~zone
    assert np.allclose(f[past], steady + 0.5 * ks * (xs[past] - 2 * L), rtol=1e-12)
    absorbed, stored = cd.car_end_energy(it.params, cd.empty_table(), 0, s, xs[-1])

    def envelope(x):
        return cd._car_end_envelope(s[cd.ES_K], s[cd.ES_PPEAK], s[cd.ES_ETA], it.params[cd.EP_LTR],
                                    it.params[cd.EP_ZONE], it.params[cd.EP_KSURV], x)[0]

    xt1 = s[cd.ES_PPEAK] / s[cd.ES_K]
    pts = [xt1, xt1 + it.params[cd.EP_LTR], 2 * L]
    work = quad(envelope, 0.0, xs[-1], points=pts, limit=200, epsabs=1e-6)[0]
    assert absorbed + stored == pytest.approx(work, rel=1e-9)
    assert stored == pytest.approx(f[-1] ** 2 / (2 * s[cd.ES_K]), rel=1e-12)
    own = 0.5 * xs[-1]
    assert survival_space(own, L) == pytest.approx(own - L, abs=1e-15) and survival_space(0.5 * L, L) == 0.0


def test_survival_space_indicator_and_verdict():
    # a 0.15 m cab crush zone on a soft survival structure: the cab ends (about 0.27 m each at 48 km/h
    # on the default config) crush past it
    fast = {"integration.fidelity": "fast"}
    r = crash_env.simulate("paper", {**fast, "car_ends.cab.length": 0.15, "car_ends.cab.survival_stiffness": 2e7})
    lead = r.vehicle("moving A1")
    own = dict(lead.end_crush)["heading"]
    assert lead.indicators.survival_space == pytest.approx(own - 0.15, rel=1e-12)
    assert lead.indicators.survival_space > 0.05
    assert r.status == "survival_space" and r.tcss is None and not r.verdicts["survival_space"].passed
    ok = crash_env.simulate("paper", fast)
    assert ok.ok and ok.verdicts["survival_space"].passed
    assert ok.vehicle("moving A1").indicators.survival_space == 0.0


# ---- the car-end law inside its fit, and its damping -----------------------------------------------
def test_paper_shear_case_has_no_end_force_above_the_peak(paper_path, paper_config):
    r = crash_env.simulate(paper_path, {"devices.intermediate_coupler.overload": "shear"})
    pmax = paper_config.car_ends.peak_force
    for name in r.interfaces:
        assert float(np.max(r.history[f"{name}/end_force"])) <= 1.02 * pmax, name
    # eta of the prismatic intermediate ends at their 2-3 m/s approach exceeds 1 (the fits' range is
    # 10-40 m/s): capped, and said
    assert any("steady coefficient eta" in w and "capped" in w for w in r.warnings)


def test_steady_ratio_cap_is_the_configs():
    cfg = crash_env.load_config("paper")
    it = ce.car_end_interface(cfg.car_ends, "intermediate")
    _, s = _push(it, np.linspace(0, 0.3, 3001), xdot=2.0)
    raw = it.params[cd.EP_ETA_STATIC] * cd.xi_eta_velocity(cd.velocity_ratio(2.0))
    assert raw > 1.2 and s[cd.ES_ETA] == 1.0
    loose = ce.car_end_interface(crash_env.load_config("paper", {"car_ends.steady_ratio_max": 2.0}).car_ends,
                                 "intermediate")
    _, s2 = _push(loose, np.linspace(0, 0.3, 3001), xdot=2.0)
    assert s2[cd.ES_ETA] == pytest.approx(raw, rel=1e-12)


def test_contact_damping_dissipates_on_the_elastic_branch(paper_config):
    """Unloading and reloading below the largest crush: the damped force stays between 0 and the
    envelope's, lies below the elastic line while unloading, and a load cycle loses energy."""
    it = ce.car_end_interface(paper_config.car_ends, "intermediate")
    p = it.params.copy()
    p[cd.EP_DAMP] = ce.contact_damping(0.2, 33937.0, 33937.0)
    n = it.section.shape[0]

    def drive(params, xs, rates):
        s, out, scratch = ce.new_car_end_state(), np.zeros(cd.CAR_END_NOUT), ce.new_car_end_scratch(n, n)
        f = []
        for x, xd in zip(xs, rates):
            cd.car_end_contact(params, cd.empty_table(), 0, it.section, n, it.section, n, 0.0, 0.0, x, xd, 0.0, 0.0, s, scratch, out)
            f.append(out[cd.EO_P])
        return np.array(f), s

    x_top = 0.1
    load = np.linspace(0.0, x_top, 2001)
    _, s0 = drive(it.params, load, np.full(load.size, 13.0))
    back = x_top - 1.5 * s0[cd.ES_PPEAK] / s0[cd.ES_K]  # beyond the elastic range: contact lost
    cyc = np.concatenate([load, np.linspace(x_top, back, 4001)[1:], np.linspace(back, x_top, 4001)[1:]])
    rate = np.concatenate([np.full(load.size, 13.0), np.full(4000, -0.5), np.full(4000, 0.5)])
    f0, _ = drive(it.params, cyc, rate)
    f1, s1 = drive(p, cyc, rate)
    pm = s1[cd.ES_ETA] * s1[cd.ES_PPEAK]
    assert np.all(f1 >= 0.0) and np.all(f1[load.size:] <= pm * (1 + 1e-12))
    unload = slice(load.size, load.size + 4000)
    assert np.all(f1[unload] <= f0[unload]) and np.any(f1[unload] < f0[unload])
    work0 = np.sum(0.5 * (f0[1:] + f0[:-1]) * np.diff(cyc))
    work1 = np.sum(0.5 * (f1[1:] + f1[:-1]) * np.diff(cyc))
    assert work1 > work0  # the damper takes energy out of the elastic cycle


# ---- override: relative motion, anti-climber overlap, the heading coupler's carrier -------------------
def test_override_indicator_and_the_carrier(paper_path):
    """EN 15227 40 mm offset at 36 km/h: the locked heading pair kinks; on its carriers the ends'
    relative motion stays within the 4 in limit, without them it grows past it and the run fails as
    override."""
    held = crash_env.simulate(paper_path, EN40)
    loose = crash_env.simulate(paper_path, {**EN40, "devices.heading_coupler.carrier": None})
    h_held = next(i for i in held.interface_results if i.name == "heading")
    h_loose = next(i for i in loose.interface_results if i.name == "heading")
    assert h_held.offset_at_load == pytest.approx(-0.04, abs=1e-6)  # the standing end 40 mm lower
    limit = held.settings["override_motion_limit_m"]
    assert held.ok and held.verdicts["override"].passed and h_held.override_motion < 0.5 * limit
    assert loose.status == "override" and loose.tcss is None and h_loose.override_motion > 1.5 * limit
    # the indicator is the ends' vertical offset change, as the stored history shows it (output rate)
    dz = loose.history["heading/end_dz"]
    assert h_loose.override_motion == pytest.approx(np.max(np.abs(dz - dz[0])), rel=0.02)
    # the anti-climber plates' overlap left: the plate height less the faces' offset at contact
    plate = crash_env.load_config(paper_path).devices.anti_climber.plate_height
    assert 0.0 < h_loose.anti_climber_overlap < h_held.anti_climber_overlap <= plate
    from crash_env.env import outcome

    info = outcome(loose, {}, {})[1]
    assert info["status"] == "override" and info["penalised"] and not info["verdicts"]["override"]
    assert info["constraints"]["override"] == pytest.approx(h_loose.override_motion / limit)


def test_carrier_law():
    p = np.zeros(cd.COUPLER_NPARAM)
    p[cd.CP_CARD], p[cd.CP_CARG], p[cd.CP_CARK], p[cd.CP_CARF] = 1.0, 0.005, 1e8, 4.45e5
    assert cd.carrier_load(p, -0.01) == (0.0, 0.0, 0.0)  # the shank lifts off: push-only
    assert cd.carrier_load(p, 0.004) == (0.0, 0.0, 0.0)  # inside the play
    n, t, e = cd.carrier_load(p, 0.007)
    assert n == pytest.approx(2e5) and t == pytest.approx(2e5) and e == pytest.approx(0.5 * 1e8 * 0.002**2)
    n, t, e = cd.carrier_load(p, 0.02)  # past its strength: constant force, energy the integral
    assert n == 4.45e5
    assert e == pytest.approx(quad(lambda u: min(1e8 * max(u - 0.005, 0.0), 4.45e5), 0.0, 0.02, points=[0.005, 0.00945])[0],
                              rel=1e-9)


# ---- accelerations with their sign, and the pulse's mean -------------------------------------------
def test_signed_acceleration_and_pulse_mean():
    t = np.linspace(0.0, 0.5, 5001)
    a = 30.0  # constant deceleration over [0.1, 0.3] s, then a push forward of 10 m/s^2 over [0.35, 0.4]
    v = 13.0 - a * np.clip(t - 0.1, 0.0, 0.2) + 10.0 * np.clip(t - 0.35, 0.0, 0.05)
    assert signed_window_extreme(t, v, 0.03) == pytest.approx(a, rel=1e-9)
    assert pulse_mean_deceleration(t, v) == pytest.approx(a, rel=2e-3)
    assert signed_window_extreme(t, -v + 26.0, 0.03) == pytest.approx(-a, rel=1e-9)  # a push: negative
    assert pulse_mean_deceleration(t, np.full(t.size, 3.0)) == 0.0


def test_signed_accelerations_in_the_result(paper_path):
    r = crash_env.simulate("small")
    for v in r.vehicles:
        ind = v.indicators
        assert abs(abs(ind.acceleration_signed) - ind.acceleration) <= 0.03 * ind.acceleration
        assert ind.mean_deceleration > 0.0  # every car loses speed in its trainset's sense towards the collision
        assert ind.mean_deceleration < ind.acceleration
    d = r.to_dict()
    assert {"acceleration_signed_m_s2", "mean_deceleration_m_s2", "survival_space_m"} <= set(d["vehicles"][0])
    assert set(d["verdicts"]) == {"derailment", "override", "survival_space", "deceleration"}
    assert "verdicts (EN 15227)" in r.table() and "override motion" in r.table()
    assert math.isfinite(d["interfaces"][0]["override_motion_m"])


def test_a_run_off_its_contact_table_has_no_score():
    # a table of +-1 mm lateral: a 3 mrad yaw of the lead car takes the wheelsets past its edge
    narrow = {"wheel_rail.table_lateral_range": 0.001, "wheel_rail.table_points": 21, "scenario.carbody_yaw": 0.003}
    r = crash_env.simulate("small", narrow)
    assert r.out_of_table > 0
    assert r.status == "off_table" and r.tcss is None and not r.ok
    assert any("left the contact table" in w for w in r.warnings)
    wide = crash_env.simulate("small", {"scenario.carbody_yaw": 0.003})
    assert wide.out_of_table == 0 and wide.ok
