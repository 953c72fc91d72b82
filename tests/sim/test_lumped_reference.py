"""Issue 23: ``integration.longitudinal_only`` against a lumped reference written here.

The paper scenario (4 + 4 cars, 48 km/h), longitudinal DOFs only, is integrated again outside
the compiled time loop (``core/simulation.py``): one mass per body, the masses read from the
config (carbody, bogie frames, wheelsets with their rolling mass m + I_wy / r0^2), each car's
longitudinal suspension (the x-block of its K and C), the 1-D approach of the two cars at every
interface, and a classical fixed-step RK4 (not Zhai's method). The device laws are the package's
force-law kernels (``core.devices``, the ones its own tests certify), with their parameters from
``pack`` and combined as ``interface_forces`` combines them, and the device energies are the work
of each device's force over its own displacement (trapezoidal rule) less what it stores at the end.

Why not one rigid mass per car: the bogies and wheelsets (about 13 % of a car's mass, on the
traction rods and primary springs, 50-75 Hz) ring against the carbody at every force step of the
couplers and car ends; a rigid car gives the car's mean velocity, which differs from the carbody's
by up to 0.24 m/s in this run (energies by up to 1.7 %), outside the issue's 0.1 m/s. With the
car's own x-suspension the carbody velocities agree within 3 mm/s and the device energies within
0.1 % (reference step 0.25 ms; at 0.05 ms it is 7 mm/s, and 3 mm/s against the package at half its
step: what is left is mostly the package's own 0.1 ms step).
"""

from __future__ import annotations

import numpy as np
import pytest

import crash_env
from crash_env.core import devices as dv
from crash_env.core.layout import DOF_X, N_BODIES
from crash_env.model.pack import pack

MODES = {
    "instability": {"integration.longitudinal_only": True},
    "shear": {"integration.longitudinal_only": True, "devices.intermediate_coupler.overload": "shear"},
}
DEVICES = ("couplers", "anti_climbers", "car_ends")
X = np.arange(DOF_X, DOF_X + N_BODIES)  # x of carbody, bogie 1, bogie 2, wheelsets 1-4


def body_masses(cfg, car_type: str, spin: bool = True) -> np.ndarray:
    """Longitudinal inertia [kg] of carbody, front and rear bogie frame and wheelsets 1-4 from the
    config; a wheelset rolls, so its spin inertia adds I_wy / r0^2 (``spin``: False leaves it out)."""
    ct = cfg.car_types[car_type]
    frames, wheelsets = [], []
    for name in (ct.front_bogie, ct.rear_bogie):
        bt = cfg.bogie_types[name]
        frames.append(bt.frame.mass)
        w = bt.wheelset
        wheelsets += 2 * [w.mass + (w.spin_inertia / bt.wheel_radius**2 if spin else 0.0)]
    return np.array([ct.carbody.mass, *frames, *wheelsets])


class LumpedTrains:
    """The two trainsets as 7 longitudinal masses per car; interface k pushes its cars a (lower
    global x) and b apart with one force along x. State: global displacements from t = 0 and
    velocities of all bodies. ``scale``: {device: factor} on the force a device applies (the
    perturbation checks); ``spin``: see :func:`body_masses`."""

    def __init__(self, cfg, spin: bool = True, scale: dict | None = None):
        p, info = pack(cfg)
        self.p = p
        self.names = info.car_names
        cars = info.layout.cars
        nc = len(cars)
        self.m = np.concatenate([body_masses(cfg, car.car_type, spin) for car in cars])
        self.n = n = N_BODIES * nc
        self.cb = np.arange(nc) * N_BODIES  # the carbody of each car in the state
        # each car's own longitudinal suspension (its x-block, the same in global x: x = h x_local)
        self.K = np.zeros((n, n))
        self.C = np.zeros((n, n))
        for c in range(nc):
            s = slice(c * N_BODIES, (c + 1) * N_BODIES)
            self.K[s, s] = p.K[c][np.ix_(X, X)]
            self.C[s, s] = p.C[c][np.ix_(X, X)]
        v0 = [cfg.scenario.impact_speed if car.side == "moving" else 0.0 for car in cars]
        self.y0 = np.concatenate([np.zeros(n), np.repeat(v0, N_BODIES)])
        # 1-D geometry from the config: the heading couplers' faces are the initial gap apart, the
        # intermediate couplers unloaded at t = 0; the heading anti-climber faces and the end
        # planes start the coupler lengths (and the gap) apart
        dev = cfg.devices
        self.itf = []
        for it in info.layout.interfaces:
            head = it.kind == "heading"
            gap = cfg.scenario.initial_gap if head else 0.0
            end_gap = 2 * (dev.heading_coupler.length if head else dev.intermediate_coupler.length) + gap
            assert end_gap == pytest.approx(it.end_gap, abs=1e-12)
            self.itf.append((head, it.car_a, it.car_b, gap, end_gap))
        self.scale = {d: 1.0 for d in DEVICES} | (scale or {})
        self.scratch = np.zeros((3, 2 * p.ce_poly.shape[2], 2))
        self.ceo = np.zeros(dv.CAR_END_NOUT)
        self.memory = [{"ca": np.zeros(dv.COUPLER_NSTATE), "cb": np.zeros(dv.COUPLER_NSTATE),
                        "ac": np.zeros(dv.ANTI_CLIMBER_NSTATE), "ce": np.zeros(dv.CAR_END_NSTATE)}
                       for _ in self.itf]

    def interface(self, k, A, Adot, mem):
        """Interface k at approach A = x_a - x_b of its carbodies (rate Adot), device memory mem
        (updated): (total force pushing the cars apart [N], then per device (force [N], its own
        displacement [m]) for couplers, anti-climbers, car ends, then the heading split x_a [m]).

        As core/simulation.py interface_forces: the heading couplers in series, compression only;
        the heading anti-climbers in series with the cab crush zone (a solid block on it once
        their stroke is used up, then the zone carries max(P, F_ac)); elsewhere the ends take
        what the anti-climbers do not. No lateral or vertical offsets: nothing but x moves."""
        p = self.p
        head, _, _, gap, end_gap = self.itf[k]
        comp = A - gap
        approach = A - end_gap  # end planes beyond first touch
        if head:
            fc, xa = dv.series_coupler_force(p.cpl_par[k, 0], p.dev_tab[k, 0], 0, dv.empty_table(), 0, mem["ca"], p.cpl_par[k, 1], p.dev_tab[k, 1], 0, dv.empty_table(), 0, 
                                             mem["cb"], comp)
            fc = max(fc, 0.0)
            fa, stack, xac = dv.anti_climber_series(p.ac_par[k], dv.empty_table(), 0, mem["ac"], A, approach, mem["ce"][dv.ES_XMAX], 0.0)
        else:
            fc, xa = dv.coupler_force(p.cpl_par[k, 0], dv.empty_table(), 0, dv.empty_table(), 0, mem["ca"], comp), comp
            fa, stack, xac = 0.0, -1e300, 0.0
        fc *= self.scale["couplers"]
        fa *= self.scale["anti_climbers"]
        f_ac = fa  # the anti-climbers' own law, at their own compression xac
        crush = max(approach, stack)
        pn = pd = 0.0
        if crush > -0.01 or mem["ce"][dv.ES_STARTED] > 0.5:
            dv.car_end_contact(p.ce_par[k], dv.empty_table(), 0, p.ce_poly[k, 0], p.ce_nv[k, 0], p.ce_poly[k, 1], p.ce_nv[k, 1],
                               0.0, 0.0, crush, Adot, 0.0, 0.0, mem["ce"], self.scratch, self.ceo)
            pn = self.ceo[dv.EO_P] * self.scale["car_ends"]
            if stack >= approach:
                fa = max(fa, pn)
            else:
                pd = max(pn - fa, 0.0)
        return fc + fa + pd, ((fc, comp), (f_ac, xac), (pn, crush)), xa

    def evaluate(self, y, memory):
        """(dy/dt, per interface: its approach and interface() output) at state y."""
        n = self.n
        x, v = y[:n], y[n:]
        f = -(self.K @ x) - self.C @ v
        out = []
        for k, (_, a, b, _, _) in enumerate(self.itf):
            A = x[self.cb[a]] - x[self.cb[b]]
            res = self.interface(k, A, v[self.cb[a]] - v[self.cb[b]], memory[k])
            f[self.cb[a]] -= res[0]
            f[self.cb[b]] += res[0]
            out.append((A, *res))
        return np.concatenate([v, f / self.m]), out

    def trial(self):
        return [{key: s.copy() for key, s in mem.items()} for mem in self.memory]

    def run(self, t_end: float, dt: float, every: int) -> dict:
        """Classical RK4 at the fixed step dt; the stages evaluate the laws on copies of the device
        memory, which is committed once per step, at its end state (the laws are rate-independent;
        a copy keeps a stage from committing a state the step does not reach). Every ``every``
        steps a row of carbody velocities. Returns t, vx (rows, cars), absorbed (per device),
        ke0, and the reference's own energy balance (1 - out / in)."""
        n = self.n
        y = self.y0.copy()
        dy, out = self.evaluate(y, self.memory)
        work = np.zeros(len(DEVICES))  # each device's force over its own displacement
        w_if = 0.0  # the interface forces' work on the bodies
        damp = 0.0  # the suspension dampers' dissipation
        steps = int(round(t_end / dt))
        t, vx = [0.0], [y[n:][self.cb]]
        for i in range(steps):
            k1 = dy
            k2, _ = self.evaluate(y + 0.5 * dt * k1, self.trial())
            k3, _ = self.evaluate(y + 0.5 * dt * k2, self.trial())
            k4, _ = self.evaluate(y + dt * k3, self.trial())
            v_old = y[n:]
            y = y + dt / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
            dy, new = self.evaluate(y, self.memory)  # commit: the next step's first stage
            for (a0, f0, d0, _), (a1, f1, d1, _) in zip(out, new):
                w_if += 0.5 * (f0 + f1) * (a1 - a0)
                for j in range(len(DEVICES)):
                    work[j] += 0.5 * (d0[j][0] + d1[j][0]) * (d1[j][1] - d0[j][1])
            damp += 0.5 * dt * (v_old @ self.C @ v_old + y[n:] @ self.C @ y[n:])
            out = new
            if (i + 1) % every == 0:
                t.append((i + 1) * dt)
                vx.append(y[n:][self.cb])
        # what each device stores at the end, from its law's energy companion
        p = self.p
        stored = np.zeros(len(DEVICES))
        for k, ((head, *_), mem, (_, _, dev_out, xa)) in enumerate(zip(self.itf, self.memory, out)):
            comp, xac, crush = (d[1] for d in dev_out)
            if head:
                if mem["ca"][dv.CS_SHEARED] < 0.5 and mem["cb"][dv.CS_SHEARED] < 0.5:
                    stored[0] += dv.coupler_energy(p.cpl_par[k, 0], dv.empty_table(), 0, dv.empty_table(), 0, mem["ca"], xa)[1]
                    stored[0] += dv.coupler_energy(p.cpl_par[k, 1], dv.empty_table(), 0, dv.empty_table(), 0, mem["cb"], comp - xa)[1]
                stored[1] += dv.anti_climber_energy(p.ac_par[k], mem["ac"], xac)[1]
            else:
                stored[0] += dv.coupler_energy(p.cpl_par[k, 0], dv.empty_table(), 0, dv.empty_table(), 0, mem["ca"], comp)[1]
            stored[2] += dv.car_end_energy(p.ce_par[k], dv.empty_table(), 0, mem["ce"], crush)[1]
        ke0 = 0.5 * float(self.m @ self.y0[n:] ** 2)
        ke = 0.5 * float(self.m @ y[n:] ** 2)
        spring = 0.5 * float(y[:n] @ self.K @ y[:n])
        return {"t": np.array(t), "vx": np.array(vx), "absorbed": work - stored, "ke0": ke0,
                "balance": 1.0 - (ke + spring + damp + w_if) / ke0}


def compare(paper_path, overrides: dict, spin: bool = True, scale: dict | None = None):
    """Run the package and the reference; (result, reference, largest carbody |dv| per car [m/s],
    relative device-energy differences)."""
    r = crash_env.simulate(paper_path, overrides)
    assert r.ok, r.message
    cfg = crash_env.load_config(paper_path, overrides)
    ref = LumpedTrains(cfg, spin=spin, scale=scale)
    assert all(np.array_equal(np.flatnonzero(ref.p.free[c]), X) for c in range(len(ref.names)))
    out_dt = 1.0 / cfg.integration.output_rate
    t = r.history.t
    assert np.allclose(np.diff(t), out_dt)
    # the whole run: to the package's end (collision over, nothing absorbed for the quiet time)
    s = ref.run(t[-1], 0.5 * out_dt, 2)
    assert np.allclose(s["t"], t, rtol=0, atol=1e-9)
    dv_max = {name: float(np.max(np.abs(r.history[f"{name}/vx"] - s["vx"][:, c]))) for c, name in enumerate(ref.names)}
    de = {d: s["absorbed"][i] / r.energy[f"absorbed_{d}"] - 1.0 for i, d in enumerate(DEVICES)}
    return r, s, dv_max, de


@pytest.mark.parametrize("mode", list(MODES))
def test_longitudinal_only_matches_the_lumped_reference(paper_path, mode):
    """Carbody velocities (global x, every output row of the whole run) within 0.1 m/s and the
    energies absorbed by couplers, anti-climbers and car ends within 2 % of the reference's."""
    r, s, dv_max, de = compare(paper_path, MODES[mode])
    # the config's masses, rolling wheelsets included, carry the package's initial kinetic energy
    assert s["ke0"] == pytest.approx(r.energy["initial_kinetic"], rel=1e-12)
    # the reference's own bookkeeping closes (kinetic, springs, dampers, interface work)
    assert abs(s["balance"]) < 1e-3
    # the devices all worked: tubes, anti-climbers and car ends each took over 1 % of the energy
    assert min(s["absorbed"]) > 0.01 * s["ke0"]
    assert max(dv_max.values()) < 0.1, dv_max
    assert max(abs(x) for x in de.values()) < 0.02, de
