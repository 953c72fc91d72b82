"""Collision partners other than a train (docs/model.md 8b): the rigid wall.

The 8-car Shao train (configs/shao8.yaml) runs into a rigid wall with ``integration.longitudinal_only``
and is integrated again here, outside the compiled loop: a classical fixed-step RK4 (not Zhai's
method) over the longitudinal masses, the interfaces' 1-D approaches, and the package's own
force-law kernels (``core.devices``, certified by their own tests) with the parameters ``pack``
gives them; the wall's bodies never move. Two references:

- one mass per car (the whole car, wheelsets rolling), the issue's model;
- seven masses per car (carbody, bogie frames, wheelsets on the car's own x-suspension, as
  tests/sim/test_lumped_reference.py).

Speed: 18 km/h, the wall's equivalent of the 36 km/h collision of two such units (each unit of a
symmetric pair runs into its symmetry plane at half the closing speed). At 36 km/h into the wall
the unit alone takes the energy two units share and its cab end crushes into the survival space
(a failure status the runs of this module must not end with).
"""

from __future__ import annotations

import numpy as np
import pytest

import crash_env
from crash_env.config import ConfigError
from crash_env.core import devices as dv
from crash_env.core.layout import DOF_X, N_BODIES, TB_AC, TB_CPL_A, TB_CPL_B, TB_END
from crash_env.model.pack import pack

WALL = {"integration.longitudinal_only": True, "trainsets.standing.partner": "rigid_wall",
        "trainsets.standing.cars": None, "scenario.impact_speed": 5.0}
X = np.arange(DOF_X, DOF_X + N_BODIES)  # x of carbody, bogie 1, bogie 2, wheelsets 1-4


def body_masses(cfg, car_type: str) -> np.ndarray:
    """Longitudinal inertia [kg] of carbody, bogie frames and wheelsets (rolling: m + I_wy / r0^2)."""
    ct = cfg.car_types[car_type]
    frames, wheelsets = [], []
    for name in (ct.front_bogie, ct.rear_bogie):
        bt = cfg.bogie_types[name]
        frames.append(bt.frame.mass)
        wheelsets += 2 * [bt.wheelset.mass + bt.wheelset.spin_inertia / bt.wheel_radius**2]
    return np.array([ct.carbody.mass, *frames, *wheelsets])


class WallReference:
    """The moving unit's cars as ``per_car`` (1 or 7) longitudinal masses; the wall's car held at
    x = 0. Interface k pushes its cars a (lower global x) and b apart along x."""

    def __init__(self, cfg, per_car: int):
        p, info = pack(cfg)
        self.p = p
        cars = info.layout.cars
        self.moving = [c for c, car in enumerate(cars) if car.side == "moving"]
        self.wall = [c for c, car in enumerate(cars) if car.side == "standing"]
        assert len(self.wall) == 1 and not p.free[self.wall[0]].any()
        nb = per_car
        masses = [body_masses(cfg, cars[c].car_type) for c in self.moving]
        self.m = np.concatenate([m if nb == N_BODIES else [m.sum()] for m in masses])
        self.n = n = nb * len(self.moving)
        self.cb = {c: i * nb for i, c in enumerate(self.moving)}  # the car's carbody (or car) in the state
        self.K = np.zeros((n, n))
        self.C = np.zeros((n, n))
        if nb == N_BODIES:
            for i, c in enumerate(self.moving):
                s = slice(i * nb, (i + 1) * nb)
                self.K[s, s] = p.K[c][np.ix_(X, X)]
                self.C[s, s] = p.C[c][np.ix_(X, X)]
        self.y0 = np.concatenate([np.zeros(n), np.full(n, cfg.scenario.impact_speed)])
        # 1-D geometry of a rigid wall from the config: the wall's plane stands where the unit's
        # coupler head meets it (the initial gap ahead of it); the unit's end plane and anti-climber
        # face are that coupler's length and its length less the protrusion behind the head
        lead = cfg.trainsets.moving.cars[0]
        own = cfg.end_devices("moving", 0, "rear" if lead.reversed else "front")
        gap = cfg.scenario.initial_gap
        assert p.ac_par[0, dv.AP_DG] == pytest.approx(gap + own.coupler.length - own.anti_climber.protrusion, abs=1e-9)
        self.itf = [(it.kind == "heading", it.car_a, it.car_b, gap if it.kind == "heading" else 0.0,
                     gap + own.coupler.length if it.kind == "heading" else it.end_gap)
                    for it in info.layout.interfaces]
        self.scratch = np.zeros((3, 2 * p.ce_poly.shape[2], 2))
        self.ceo = np.zeros(dv.CAR_END_NOUT)
        self.memory = [{"ca": np.zeros(dv.COUPLER_NSTATE), "cb": np.zeros(dv.COUPLER_NSTATE),
                        "ac": np.zeros(dv.ANTI_CLIMBER_NSTATE), "ce": np.zeros(dv.CAR_END_NSTATE)}
                       for _ in self.itf]

    def interface(self, k, A, Adot, mem) -> float:
        """Force pushing the cars of interface k apart at approach A (rate Adot); as
        ``interface_forces`` combines the laws, nothing but x moving."""
        p = self.p
        head, _, _, gap, end_gap = self.itf[k]
        comp = A - gap
        approach = A - end_gap
        tab, n = p.dev_tab[k], p.dev_tab_n[k]
        if head:
            fc, _ = dv.series_coupler_force(p.cpl_par[k, 0], tab[TB_CPL_A], n[TB_CPL_A], p.dev_buf[k, 0],
                                            p.dev_buf_n[k, 0], mem["ca"], p.cpl_par[k, 1], tab[TB_CPL_B], n[TB_CPL_B],
                                            p.dev_buf[k, 1], p.dev_buf_n[k, 1], mem["cb"], comp)
            fc = max(fc, 0.0)
            fa, stack, _ = dv.anti_climber_series(p.ac_par[k], tab[TB_AC], n[TB_AC], mem["ac"], A, approach,
                                                  mem["ce"][dv.ES_XMAX], 0.0)
        else:
            fc = dv.coupler_force(p.cpl_par[k, 0], tab[TB_CPL_A], n[TB_CPL_A], p.dev_buf[k, 0], p.dev_buf_n[k, 0], mem["ca"],
                                  comp)
            fa, stack = 0.0, -1e300
        crush = max(approach, stack)
        pd = 0.0
        if crush > -0.01 or mem["ce"][dv.ES_STARTED] > 0.5:
            dv.car_end_contact(p.ce_par[k], tab[TB_END], n[TB_END], p.ce_poly[k, 0], p.ce_nv[k, 0],
                               p.ce_poly[k, 1], p.ce_nv[k, 1], 0.0, 0.0, crush, Adot, 0.0, 0.0, mem["ce"],
                               self.scratch, self.ceo)
            pn = self.ceo[dv.EO_P]
            if stack >= approach:
                fa = max(fa, pn)
            else:
                pd = max(pn - fa, 0.0)
        return fc + fa + pd

    def evaluate(self, y, memory):
        n = self.n
        x, v = y[:n], y[n:]
        f = -(self.K @ x) - self.C @ v
        for k, (_, a, b, _, _) in enumerate(self.itf):
            xa, va = (x[self.cb[a]], v[self.cb[a]]) if a in self.cb else (0.0, 0.0)
            xb, vb = (x[self.cb[b]], v[self.cb[b]]) if b in self.cb else (0.0, 0.0)
            fk = self.interface(k, xa - xb, va - vb, memory[k])
            if a in self.cb:
                f[self.cb[a]] -= fk
            if b in self.cb:
                f[self.cb[b]] += fk
        return np.concatenate([v, f / self.m])

    def trial(self):
        return [{key: s.copy() for key, s in mem.items()} for mem in self.memory]

    def run(self, t_end: float, dt: float, every: int):
        """RK4 at the fixed step dt, the stages on copies of the device memory, committed once per
        step at its end state. Rows of carbody (car) velocities every ``every`` steps."""
        n = self.n
        y = self.y0.copy()
        dy = self.evaluate(y, self.memory)
        cbs = [self.cb[c] for c in self.moving]
        t, vx = [0.0], [y[n:][cbs]]
        for i in range(int(round(t_end / dt))):
            k2 = self.evaluate(y + 0.5 * dt * dy, self.trial())
            k3 = self.evaluate(y + 0.5 * dt * k2, self.trial())
            k4 = self.evaluate(y + dt * k3, self.trial())
            y = y + dt / 6.0 * (dy + 2.0 * k2 + 2.0 * k3 + k4)
            dy = self.evaluate(y, self.memory)
            if (i + 1) % every == 0:
                t.append((i + 1) * dt)
                vx.append(y[n:][cbs])
        return np.array(t), np.array(vx)


@pytest.fixture(scope="module")
def wall_run():
    cfg = crash_env.load_config("shao8", WALL)
    r = crash_env.simulate(cfg)
    assert r.ok, r.message
    return cfg, r


def _compare(cfg, r, per_car: int, window: float = 0.0) -> dict:
    """Largest |package carbody vx - reference vx| per moving car over the whole run [m/s]; with
    ``window`` [s] both series are first averaged over that sliding window."""
    ref = WallReference(cfg, per_car)
    names = pack(cfg)[1].car_names
    out_dt = 1.0 / cfg.integration.output_rate
    t = r.history.t
    tr, vx = ref.run(t[-1], 0.5 * out_dt, 2)
    assert np.allclose(tr, t, rtol=0, atol=1e-9)
    w = max(int(round(window / out_dt)), 1)
    mean = np.ones(w) / w
    out = {}
    for i, c in enumerate(ref.moving):
        a, b = r.history[f"{names[c]}/vx"], vx[:, i]
        out[names[c]] = float(np.max(np.abs(np.convolve(a, mean, "valid") - np.convolve(b, mean, "valid"))))
    return out


def test_the_wall_holds_and_the_balance_closes(wall_run):
    """The wall's car never moves; the unit's energy goes into its own devices and the balance closes."""
    cfg, r = wall_run
    wall = [n for n in pack(cfg)[1].car_names if n.startswith("standing")]
    assert wall == ["standing wall"]
    assert np.all(r.history["standing wall/vx"] == 0.0)
    e = r.energy
    assert abs(e["balance_error"]) < 1e-3
    # the unit stopped against the wall: its devices took most of its kinetic energy
    assert e["absorbed_couplers"] + e["absorbed_anti_climbers"] + e["absorbed_car_ends"] > 0.5 * e["initial_kinetic"]


def test_wall_matches_seven_masses_per_car(wall_run):
    """Carbody velocities (every output row of the 1.5 s run) within 0.1 m/s of the seven-mass
    reference; measured 2.2 mm/s at most (cars 1-2), so 5 mm/s is asserted as well."""
    cfg, r = wall_run
    dv_max = _compare(cfg, r, N_BODIES)
    assert max(dv_max.values()) < 5e-3, dv_max


def test_wall_against_one_mass_per_car(wall_run):
    """One mass per car misses the carbody velocities of cars 1 and 2 by 0.12-0.14 m/s (cars 3-8:
    0.01-0.06 m/s): Shao's bogies are 29-37 % of a car's mass (configs/shao8.yaml), on traction
    rods and primary springs, and ring against the carbody at every force step of the couplers and
    crush zones. The seven-mass reference shows both parts: its carbody differs from its own car's
    mean velocity by up to 0.07 m/s (car 1) and 0.10 m/s (car 2), and that mean from the rigid car's
    by up to 0.13 m/s (the force reaches a compliant car later). Averaged over the TCSS's 30 ms
    acceleration window, on which the deceleration criterion is judged, the package's carbodies
    are within 0.08 m/s of one mass per car: that is asserted, within 0.1 m/s."""
    cfg, r = wall_run
    dv_max = _compare(cfg, r, 1, window=cfg.tcss.acceleration_window)
    assert max(dv_max.values()) < 0.1, dv_max
    raw = _compare(cfg, r, 1)
    assert max(raw.values()) > 0.1, raw  # the ringing is there, as stated above


def test_wall_is_the_symmetry_plane_of_two_identical_units():
    """Two identical units closing at 2v are, in their centre-of-mass frame, each a unit at v
    against their symmetry plane: the rigid wall. The 8-car set at 6.5 m/s into the wall against
    the pair at 13 m/s (longitudinal only, creep off, so that nothing but the devices acts along
    the track): every carbody of the unit within 1e-4 m/s of the pair's moving one less 6.5 m/s
    (measured 3e-6), and twice the wall run's absorbed energy the pair's: couplers and
    anti-climbers to 1e-6 (measured 1e-7), car ends to 1e-3 (measured 1.3e-4: Eq. 10's elastic
    stiffness and the contact damping are the pair's against the wall's one end, docs/model.md 8b)."""
    base = {"integration.longitudinal_only": True, "wheel_rail.longitudinal_creep": False, "scenario.end_time": 1.0}
    w = crash_env.simulate(crash_env.load_config("shao8", {**base, **{k: v for k, v in WALL.items()
                                                                      if k.startswith("trainsets")},
                                                           "scenario.impact_speed": 6.5}))
    p = crash_env.simulate(crash_env.load_config("shao8", {**base, "scenario.impact_speed": 13.0}))
    assert w.ok and p.ok, (w.message, p.message)
    n = min(len(w.history.t), len(p.history.t))
    assert n > 1000
    for c in range(1, 9):
        dv_max = np.max(np.abs(w.history[f"moving C{c}/vx"][:n] - (p.history[f"moving C{c}/vx"][:n] - 6.5)))
        assert dv_max < 1e-4, (c, dv_max)
    for dev, tol in (("couplers", 1e-6), ("anti_climbers", 1e-6), ("car_ends", 1e-3)):
        assert 2 * w.energy[f"absorbed_{dev}"] == pytest.approx(p.energy[f"absorbed_{dev}"], rel=tol), dev
    assert p.energy["absorbed_car_ends"] > 0.05 * p.energy["initial_kinetic"]  # the ends crushed (7.6 %)


# ---- bad partner configs -----------------------------------------------------------------------------
def test_bad_partners_are_refused_naming_the_field():
    with pytest.raises(ConfigError, match=r"trainsets\.standing\.partner"):
        crash_env.load_config("shao8", {"trainsets.standing.partner": "wall"})
    # a wall with cars of its own: the wall stands in as the mirror of the moving lead car
    with pytest.raises(ConfigError, match=r"trainsets\.standing\.cars.*rigid_wall.*rule"):
        crash_env.load_config("shao8", {"trainsets.standing.partner": "rigid_wall"})
    with pytest.raises(ConfigError, match=r"trainsets\.standing\.cars.*rule"):
        crash_env.load_config("shao8", {"trainsets.standing.partner": "rigid_wall",
                                        "trainsets.standing.cars": [{"name": "W", "type": "shao_m2"}]})
    # a train needs its cars
    with pytest.raises(ConfigError, match=r"trainsets\.standing\.cars"):
        crash_env.load_config("shao8", {"trainsets.standing.cars": None})


def test_a_dumped_wall_config_reloads():
    cfg = crash_env.load_config("shao8", WALL)
    again = crash_env.config.loader.validate(cfg.model_dump())
    assert again.trainsets.standing == cfg.trainsets.standing


# ---- the wagon (EN 15227 C-I scenario 2) ---------------------------------------------------------------
from pathlib import Path  # noqa: E402

import yaml  # noqa: E402

from crash_env.config.loader import validate, yaml_load  # noqa: E402
from crash_env.config.partners import WAGON_BUFFER_CURVE, WAGON_MASS, wagon_partner  # noqa: E402
from crash_env.model import devices as mdev  # noqa: E402

DATA = Path(__file__).resolve().parents[2] / "data" / "en15227"


def _wagon(extra: dict | None = None):
    base = crash_env.load_config("shao8", {"integration.longitudinal_only": True,
                                           "wheel_rail.longitudinal_creep": False, **(extra or {})})
    return validate(wagon_partner(base.model_dump()))


def test_wagon_values_are_the_secondary_sources():
    """The wagon's mass and buffer law in the code are those of data/en15227 (copied, MIT)."""
    partners = yaml_load((DATA / "partners.yaml").read_text())["partners"]  # YAML 1.2 numbers (1.18e6)
    interfaces = yaml_load((DATA / "interfaces.yaml").read_text())["interfaces"]
    assert partners["EN15227_2011_C1_wagon_80t"]["mass_kg"] == WAGON_MASS
    pair = interfaces["EN15227_2011_C1_side_buffers_pair"]["points"]
    assert [[x, 2.0 * f] for x, f in WAGON_BUFFER_CURVE] == pair
    cfg = _wagon()
    assert cfg.car_mass("en15227_wagon") == pytest.approx(WAGON_MASS, rel=1e-12)
    assert (DATA / "LICENSE").read_text().startswith("MIT License")


def test_buffers_in_series_with_the_anti_climber_by_hand():
    """The pair's envelope: at one force the anti-climber's F / k_a and the buffers' F / (2 k_b)
    add up (both linear below the steady force), then the steady force over the stroke."""
    cfg = _wagon()
    ac, buf = cfg.devices.anti_climber, cfg.trainsets.standing.buffers
    curve = mdev.buffers_in_series(ac, buf)
    kb = buf.curve[-1][1] / buf.curve[-1][0]  # one buffer, linear
    fs = ac.steady_force
    assert fs < 2 * buf.curve[-1][1]  # 1.1 MN: the buffers do not bottom out
    x_el = fs / ac.contact_stiffness + fs / (2 * kb)
    assert np.allclose(curve, ((0.0, 0.0), (x_el, fs), (x_el + ac.stroke, fs)), rtol=1e-12, atol=0)
    # a steady force above the buffers' 1.18 MN: solid buffers, then the anti-climber's own slope
    stiff = ac.model_copy(update={"steady_force": 1.5e6})
    c2 = mdev.buffers_in_series(stiff, buf)
    x1 = 1.18e6 / ac.contact_stiffness + buf.stroke
    assert c2[1] == pytest.approx((x1, 1.18e6), rel=1e-12)
    assert c2[2] == pytest.approx((x1 + 0.32e6 / ac.contact_stiffness, 1.5e6), rel=1e-12)
    p, _ = pack(cfg)
    assert p.ac_par[0, dv.AP_KA] == pytest.approx(1.0 / (1.0 / ac.contact_stiffness + 1.0 / (2 * kb)), rel=1e-12)


@pytest.fixture(scope="module")
def wagon_run():
    cfg = _wagon()
    r = crash_env.simulate(cfg)
    assert r.ok, r.message
    return cfg, r


def test_wagon_collision_conserves_momentum_with_creep_off(wagon_run):
    """Longitudinal creep off (wheel_rail.longitudinal_creep: false): nothing outside the two
    vehicles' bodies pushes along the track, so the momentum of the whole run stays its initial
    value to 1e-9 (relative); the wagon moves off faster than the unit's lead car at the end."""
    cfg, r = wagon_run
    mom = r.history.series["momentum/x"]
    assert np.max(np.abs(mom - mom[0])) <= 1e-9 * abs(mom[0])
    assert r.history["standing wagon/vx"][0] == 0.0 and r.history["standing wagon/vx"].max() > 5.0
    e = r.energy
    assert abs(e["balance_error"]) < 1e-3
    # the relative motion's energy (reduced mass, 10 m/s) went into the devices, anti-climber first
    m_unit = sum(cfg.car_mass(c.type) for c in cfg.cars("moving"))
    assert e["absorbed_anti_climbers"] > 0.5 * 0.5 * (m_unit * WAGON_MASS / (m_unit + WAGON_MASS)) * 10.0**2


def test_bad_wagons_are_refused_naming_the_field():
    raw = wagon_partner(crash_env.load_config("shao8").model_dump())
    def refused(mutate, pattern):
        bad = yaml.safe_load(yaml.safe_dump(raw))
        mutate(bad)
        with pytest.raises(ConfigError, match=pattern):
            validate(bad)
    refused(lambda r: r["trainsets"]["standing"].pop("buffers"), r"trainsets\.standing.*buffers: missing")
    refused(lambda r: r["trainsets"]["standing"].update(partner="train"), r"buffers: given for partner 'train'")
    refused(lambda r: r["trainsets"]["standing"]["buffers"].update(height=1.3),
            r"trainsets\.standing\.buffers\.height = 1\.3.*plate_height")
    refused(lambda r: r["trainsets"]["standing"]["buffers"].update(curve=[[0, 0], [0.05, 3e5], [0.105, 2e5]]),
            r"trainsets\.standing\.buffers.*curve: point 2.*increase strictly")
    refused(lambda r: r["trainsets"]["standing"]["buffers"].update(stroke=0.2), r"buffers.*stroke = 0\.2.*last x")
    refused(lambda r: r["trainsets"]["standing"]["buffers"].update(spacing=-1.0), r"buffers\.spacing")
    refused(lambda r: r["trainsets"]["standing"]["cars"].append({"name": "w2", "type": "en15227_wagon"}),
            r"trainsets\.standing.*partner 'wagon' is one car")
