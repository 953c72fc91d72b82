"""The locked heading bar on its coupler carrier in the EN 15227 40 mm case (issue 23): a hand
calculation of the bar against the simulation, and the carrier's effect on the override motion.

Mechanism (docs/model.md 6, "Coupler carrier"). Pivot A (moving lead car, raised 40 mm) lies
above pivot B, so the locked bar pivot to pivot slopes down towards B by theta_0 = -40 mm / L_0,
and its 1.5 MN compression pushes B down and A up (F psi), more so as the collapse tubes shorten
the bar (L = L_0 - compression: psi = dz / L). The bar turns down against both carbodies. Shank a
points from A towards B, so it sinks onto its carrier as theta_a falls; shank b points back from
B towards A and lifts off its own (push-only) carrier: only carrier a ever carries. On top of
that both cab fronts dip (n_s, the same on both cars: the couplers push 0.75 m below the
carbodies' centres of gravity), which lifts shank a off its carrier (theta_a = psi + n_A -
theta_0) but cancels from the ends' relative offset.

Hand calculation (quasi-static, linear, the two lead cars alone). Each carbody stands on its
suspension condensed onto its heave and pitch (the model's own K, wheelsets on rigid rails,
bogies condensed): k_z = 1.33 MN/m, k_b = 4.0e8 N m/rad. Unknowns: the vertical force pair P on
the pivots (up on B, down on A), the carrier force N, the bar angle psi; r = 13 m the pivot's
lever from the centre of gravity, s = 1 m the end plane's ahead of the pivot, M_A = N d + f_a
the moment the bar puts on car A (nose down), M_B = f_b on car B (nose up), f the pivot friction
torques (mu F r_p while a pivot slides):

    n_A = n_s + (r P + M_A) / k_b,  n_B = n_s - (r P + M_B) / k_b   (nose-down pitch)
    dw  = w_B - w_A = 2 P / k_z + r (2 r P + M_A + M_B) / k_b        (pivot offset change)
    psi = (dz_0 + dw) / L,   P = F psi + (M_A + M_B) / L             (the bar's shear)
    N   = k (-d theta_a - g),  theta_a = psi + n_A - theta_0         (carrier a, engaged)
    override motion = dw + s (n_A - n_B)

Without a carrier (N = 0) it has an equilibrium only while L > F (2 / k_z + 2 r^2 / k_b) = 3.5 m,
i.e. up to a tube compression of 2.3 m of the pair's 2.8 m: the kink runs away.

Agreement (measured, paper config, 36 km/h, raise 40 mm): at the end of the tube stroke (last row
the pair carries load, L = 2.99 m, n_s = 2.20 mrad from the run, pivot A stuck on its carrier
f_a = 0, pivot B sliding f_b = 15 kN m) the hand calculation gives an override motion of 3.57 mm
against the run's 3.60 mm (1 %), theta_a -5.43 against -5.55 mrad, theta_b -9.90 against -9.95
mrad; the carrier force 43 against 55 kN (-20 %: the deflection beyond the 5 mm play is the
small difference of large numbers; sticking friction at pivot A is anywhere in +-15 kN m, which
moves the calculated motion by +-0.45 mm).

The override indicator itself, 23.4 mm, is the largest offset change and is dynamic: it comes at
t = 0.21 s, mid stroke, where the same calculation (both pivots sliding) gives 17.3 mm. The
relative mode is slow (the suspension's 0.43 MN/m less the bar's F / L), so the cars lag the
quasi-static kink (which the calculation puts at 26 mm as soon as the tube force is reached)
and arrive at the carrier with momentum: the carrier force peaks at 203 kN against a
quasi-static 22 kN, and the offset overshoots the quasi-static value by a factor of 1.36 before
it falls back onto it (within 15 % from t = 0.27 s on). So the indicator is not within 10 % of
the quasi-static calculation; the tests below check the end-of-stroke state within 10 % and the
indicator against the quasi-static value at its time within the measured dynamic factor.
"""

from __future__ import annotations

import numpy as np
import pytest

import crash_env
from crash_env.core import devices as cd
from crash_env.core import layout as L_
from crash_env.model.pack import pack

EN40 = {"scenario.impact_speed": 10.0, "scenario.carbody_raise": 0.04}


# ---- the hand calculation ------------------------------------------------------------------------
def _support(cfg, car):
    """Heave and pitch stiffness of a carbody on its suspension: the model's K condensed onto the
    carbody's z and pitch, the wheelsets held (rigid rails), the bogies' z, pitch and x free,
    the carbody's x held (the train sets it)."""
    vm = crash_env.vehicle_matrices(cfg, car=car)
    names = list(vm.dofs)
    keep = [names.index("z_cb"), names.index("beta_cb")]
    free = [names.index(n) for n in ("z_bg1", "z_bg2", "beta_bg1", "beta_bg2", "x_bg1", "x_bg2")]
    K = vm.K
    Kc = K[np.ix_(keep, keep)] - K[np.ix_(keep, free)] @ np.linalg.solve(K[np.ix_(free, free)], K[np.ix_(free, keep)])
    assert abs(Kc[0, 1]) < 1e-6 * Kc[0, 0]  # symmetric car: heave and pitch uncoupled
    return Kc[0, 0], Kc[1, 1]


class Bar:
    """The heading interface's geometry and carrier, from the packed model and the car's support."""

    def __init__(self, cfg):
        p, _ = pack(cfg)
        a, b = p.if_cars[0]
        k = 0  # the heading interface
        cp = p.cpl_par[k, 0]
        self.r = p.if_r[k, L_.PT_COUPLER, 0, 0]  # pivot ahead of the centre of gravity [m]
        self.s = p.if_r[k, L_.PT_END, 0, 0] - self.r  # end plane ahead of the pivot [m]
        assert p.if_r[k, L_.PT_COUPLER, 1, 0] == self.r and p.if_r[k, L_.PT_END, 1, 0] - self.r == self.s
        self.L0 = p.if_rest[k, L_.R_COUPLER]
        self.theta0 = p.if_rest[k, L_.R_BAR_ANGLES]
        assert p.if_rest[k, L_.R_BAR_ANGLES + 1] == self.theta0
        self.dz0 = -cfg.scenario.carbody_raise  # pivot B below pivot A
        self.d, self.g, self.k = cp[cd.CP_CARD], cp[cd.CP_CARG], cp[cd.CP_CARK]
        self.strength = cp[cd.CP_CARF]
        self.mu_r = cp[cd.CP_MU] * cp[cd.CP_RP]
        self.kz, self.kb = _support(cfg, int(a))
        assert (self.kz, self.kb) == pytest.approx(_support(cfg, int(b)))

    def critical_length(self, force):
        """Below this bar length the bar without a carrier has no equilibrium [m]."""
        return force * (2.0 / self.kz + 2.0 * self.r ** 2 / self.kb)

    def solve(self, force, length, ns, fa=0.0, fb=0.0):
        """Quasi-static state of the bar on carrier a: dict of the override motion dend [m]
        (signed: negative, B sinking), N [N], theta_a, theta_b, n_A, n_B [rad]."""
        r, s, d, kz, kb = self.r, self.s, self.d, self.kz, self.kb
        c1 = 2.0 / kz + 2.0 * r * r / kb
        # unknowns [P, N, psi]; dw = c1 P + r (N d + fa + fb) / kb
        A = np.array([[-c1, -r * d / kb, length],  # psi L - dw = dz0
                      [1.0, -d / length, -force],  # P - F psi - N d / L = (fa + fb) / L
                      [self.k * d * r / kb, 1.0 + self.k * d * d / kb, self.k * d]])  # carrier law
        rhs = np.array([self.dz0 + r * (fa + fb) / kb, (fa + fb) / length,
                        -self.k * d * (ns - self.theta0 + fa / kb) - self.k * self.g])
        P, N, psi = np.linalg.solve(A, rhs)
        assert 0.0 < N < self.strength  # engaged, below its strength: the linear law holds
        nA = ns + (r * P + N * d + fa) / kb
        nB = ns - (r * P + fb) / kb
        dw = c1 * P + r * (N * d + fa + fb) / kb
        tha, thb = psi + nA - self.theta0, psi - nB - self.theta0
        assert thb < 0.0  # shank b lifts off its carrier: only carrier a carries
        return {"dend": dw + s * (nA - nB), "N": N, "theta_a": tha, "theta_b": thb, "n_A": nA, "n_B": nB}

    def from_run(self, result):
        """The run's bar: dict of history series (t, F, L, dend, theta_a, theta_b, n_s, N)."""
        h = result.history
        pa, pb = h["moving A1/pitch"], h["standing A1/pitch"]  # global pitch: + turns +x down
        wA = h["moving A1/dz"] - self.r * pa  # pivot A (front of the moving car, +x)
        wB = h["standing A1/dz"] + self.r * pb  # pivot B (front of the standing car, -x)
        length = self.L0 - h["heading/coupler_compression"]
        dz = wB - wA  # pivot B relative to pivot A, global z (A's dz starts at the raise)
        psi = np.arctan2(dz, np.sqrt(np.maximum(length ** 2 - dz ** 2, 1e-12)))
        tha, thb = psi + pa - self.theta0, psi + pb - self.theta0
        n = np.clip(self.k * (-self.d * tha - self.g), 0.0, self.strength)
        return {"t": h.t, "F": h["heading/coupler_force"], "L": length,
                "dend": h["heading/end_dz"] - h["heading/end_dz"][0], "theta_a": tha, "theta_b": thb,
                "n_s": 0.5 * (pa - pb), "N": n}


# ---- the runs ----------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def cfg(paper_path):
    return crash_env.load_config(paper_path, EN40)


@pytest.fixture(scope="module")
def held(paper_path):
    return crash_env.simulate(paper_path, EN40)


@pytest.fixture(scope="module")
def bar(cfg):
    return Bar(cfg)


def _motion(result):
    return next(i for i in result.interface_results if i.name == "heading").override_motion


def test_suspension_support_from_the_model(bar):
    # the carbody's vertical support at its pivot, and the relative mode the bar's F / L softens
    assert bar.kz == pytest.approx(1.33e6, rel=0.01) and bar.kb == pytest.approx(4.0e8, rel=0.01)
    at_pivot = 1.0 / (1.0 / bar.kz + bar.r ** 2 / bar.kb)
    assert at_pivot == pytest.approx(0.85e6, rel=0.01)
    assert bar.theta0 == pytest.approx(-0.04 / bar.L0, rel=1e-3)
    assert (bar.r, bar.s, bar.d, bar.g) == pytest.approx((13.0, 1.0, 1.0, 0.005))


def test_hand_calculation_of_the_bar_on_its_carrier(held, bar):
    """End of the tube stroke: the quasi-static bar on carrier a within 10 % of the run."""
    run = bar.from_run(held)
    loaded = np.nonzero(run["F"] > 0.0)[0]
    i = loaded[-1]  # last row the pair carries load: the tube stroke used up, then it shears
    force = run["F"][i]
    assert force == pytest.approx(1.5e6)
    # the friction state of the pivots there: A nearly turns with its carbody (held on the carrier:
    # its regularised friction torque below half of mu F r), B slides as the bar keeps turning down
    # against carbody B
    rate_a = (run["theta_a"][i] - run["theta_a"][i - 4]) / (run["t"][i] - run["t"][i - 4])
    rate_b = (run["theta_b"][i] - run["theta_b"][i - 4]) / (run["t"][i] - run["t"][i - 4])
    assert abs(rate_a) < 0.5 * cd.PIVOT_FRICTION_RATE and rate_b < -cd.PIVOT_FRICTION_RATE
    qs = bar.solve(force, run["L"][i], run["n_s"][i], fa=0.0, fb=bar.mu_r * force)
    assert qs["dend"] == pytest.approx(run["dend"][i], rel=0.10)  # measured: 3.57 against 3.60 mm
    assert qs["theta_a"] == pytest.approx(run["theta_a"][i], rel=0.05)  # -5.43 against -5.55 mrad
    assert qs["theta_b"] == pytest.approx(run["theta_b"][i], rel=0.05)  # -9.90 against -9.95 mrad
    assert qs["N"] == pytest.approx(run["N"][i], rel=0.30)  # 43 against 55 kN
    # sticking friction at pivot A anywhere within +-mu F r keeps the motion within 15 %
    for fa in (-bar.mu_r * force, bar.mu_r * force):
        q = bar.solve(force, run["L"][i], run["n_s"][i], fa=fa, fb=bar.mu_r * force)
        assert q["dend"] == pytest.approx(run["dend"][i], rel=0.15)


def test_override_indicator_is_the_dynamic_overshoot(held, bar):
    """The indicator is the largest change, mid stroke, above the quasi-static value by the
    relative mode's overshoot onto the carrier (measured factor 1.36: 23.4 against 17.3 mm)."""
    run = bar.from_run(held)
    motion = _motion(held)
    assert motion == pytest.approx(np.max(np.abs(run["dend"])), rel=0.02)
    j = int(np.argmax(np.abs(run["dend"])))
    assert run["F"][j] > 0.0 and 0.15 < run["t"][j] < 0.3  # mid stroke, while the bar is locked
    # the bar turns down against both carbodies; only shank a is on its carrier
    assert run["theta_a"][j] < -bar.g / bar.d and run["theta_b"][j] < 0.0
    f = bar.mu_r * run["F"][j]  # the kink grows: both pivots slide
    qs = bar.solve(run["F"][j], run["L"][j], run["n_s"][j], fa=f, fb=f)
    assert 1.15 < motion / -qs["dend"] < 1.5
    # the carrier catches the relative mode's momentum: far above its quasi-static force
    peak = run["N"][run["F"] > 0.0].max()
    assert 150e3 < peak < bar.strength and peak > 5.0 * qs["N"]


def test_without_carrier_the_kink_runs_away(paper_path, held, bar):
    loose = crash_env.simulate(paper_path, {**EN40, "devices.heading_coupler.carrier": None})
    assert loose.status == "override"
    assert _motion(loose) > 4.0 * _motion(held)
    # the hand calculation has no equilibrium for the bar alone before the tube stroke ends
    run = bar.from_run(loose)
    loaded = run["F"] >= 1.5e6 - 1.0
    assert run["L"][loaded].min() < bar.critical_length(1.5e6) == pytest.approx(3.5, rel=0.01)


@pytest.mark.slow
def test_a_softer_carrier_lets_the_bar_kink_further(paper_path, held):
    motions = [_motion(crash_env.simulate(paper_path, {**EN40, "devices.heading_coupler.carrier.stiffness": k}))
               for k in (3e7, 1e9)]
    soft, stiff = motions
    assert soft > _motion(held) > stiff
