"""crash_env benchmark suite: one run, one table, one JSON.

    .venv/bin/python benchmarks/run.py [--quick] [--skip-baselines] [--json benchmarks/results.json] [--reps 3]

Figures (median and spread over repetitions; ratios where they compare):
- paper scenario (2 x 4 cars, fidelity "paper" and "fast"): wall time per collision, integration
  steps per second, nanoseconds per degree of freedom per step, peak memory (RSS);
- the same model's step in plain NumPy (benchmarks/numpy_step.py): speed-up of the core over it
  and the largest state difference after the same steps;
- batched evaluation (simulate_batch) on 1 and 2 threads, per fidelity: collisions per second,
  parallel efficiency; and for the env as a user runs it, designs per second of crash_env.evaluate_batch
  (random table4 designs) on 1 and 2 threads for each fidelity;
- scaling with cars per trainset (2, 4, 8, 16): time per car per step over the impact (0.2 s) and
  over the paper scenario's whole collision (1.0 s);
- tabulated force-crush laws against the built-in ones (benchmarks/tables.py), per fidelity: time
  per step of the same laws as tables and of multi-point tables over the built-in laws';
- start-up: import plus first collision with an empty Numba cache and with a warm one
  (subprocesses);
- fidelity: "fast" against "paper" over the paper's studies and a seeded random sample of 66
  designs of the built-in spaces (benchmarks/fidelity.py): largest and mean |dTCSS|, Spearman,
  same best design; the stable-step elements of each fidelity;
- rail modes: the paper scenario with modes down to one sleeper bay at a quarter of the step
  (reference), one bay and two bays (Zhai's rule, the default) at the paper step: TCSS and
  indicator differences, creep dissipation, energy error, time per collision;
- profile: the share of the force evaluation taken by its parts (vehicle, track, contact,
  interfaces), from the core's profiling switches, and a roofline line per part: floating-point
  operations per evaluation counted from the shapes, achieved GFLOP/s against the core's peak
  (nominal from /proc/cpuinfo, and a measured one-thread dgemm);
- baselines (benchmarks/baselines.py; off with --skip-baselines): the baseline commands of
  docs/design-search.md run as subprocesses at two small budgets each, start-up and cost per
  simulation fitted, and the time at each command's default budget EXTRAPOLATED from them; and
  PPO's default 4096-simulation run at fast fidelity, MEASURED whole (the speed RL needs).
Never used as a test: tests assert correctness, this file measures.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
PAPER = ROOT / "configs" / "paper.yaml"
sys.path.insert(0, str(ROOT))

GOALS = {
    "paper_s_per_collision": 0.5,
    "fast_s_per_collision": 0.05,
    "speedup_vs_numpy": 50.0,
    "parallel_efficiency_2": 0.90,
    "fast_max_abs_tcss_diff": 0.5,
    "fast_spearman": 0.95,
    "scaling_flat_within": 0.20,
    "tables_within": 0.10,
    "warm_start_s": 3.0,
    "cold_start_s": 60.0,
}


def _median_spread(xs):
    xs = list(xs)
    med = statistics.median(xs)
    return med, (max(xs) - min(xs)) / 2.0


def bench_paper(reps: int) -> dict:
    import crash_env
    from crash_env.model.pack import pack

    out = {}
    for fid in ("paper", "fast"):
        cfg = crash_env.load_config(PAPER, {"integration.fidelity": fid, "integration.early_stop": False})
        crash_env.simulate(cfg)  # compile / load kernels, fill the pack caches
        walls = []
        res = None
        for _ in range(reps):
            res = crash_env.simulate(cfg)
            walls.append(res.wall_time)
        _, info = pack(cfg)
        dofs = info.n_state * len(info.layout.cars)
        med, spr = _median_spread(walls)
        out[fid] = {
            "s_per_collision": med, "spread_s": spr, "steps": res.steps,
            "steps_per_s": res.steps / med, "dofs": dofs,
            "ns_per_dof_step": med / res.steps / dofs * 1e9, "tcss": res.tcss, "status": res.status,
            "time_step_s": info.time_step, "stable_step_s": info.stable_step, "stiffest": info.stiffest,
            "regularisation": info.regularisation or {},
            "step_elements": {e.name: e.step for e in sorted(info.step_elements, key=lambda e: e.step)},
        }
    out["peak_rss_mb"] = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0
    return out


def bench_numpy(n_steps: int) -> dict:
    try:
        from benchmarks import numpy_step
    except ImportError as exc:  # pragma: no cover - reported, not hidden
        return {"error": f"benchmarks/numpy_step.py not available: {exc}"}
    import crash_env
    from crash_env.core import simulation as S
    from crash_env.model.pack import pack

    cfg = crash_env.load_config(PAPER)
    p, info = pack(cfg)
    sim = p.sim.copy()
    sim[S.S_N_STEPS] = n_steps
    sim[S.S_EARLY_STOP] = 0.0
    q = p._replace(sim=sim)
    import importlib

    sm = importlib.import_module("crash_env.simulation")
    info_n = info.__class__(**{**info.__dict__, "n_steps": n_steps})
    b = sm._buffers(q, info_n)
    S.run(q, *b)  # compiled (warm)
    b = sm._buffers(q, info_n)
    t0 = time.perf_counter()
    S.run(q, *b)
    t_core = (time.perf_counter() - t0) / n_steps
    t0 = time.perf_counter()
    x_np, v_np, _ = numpy_step.run_numpy(q, info.x0.copy(), info.v0.copy(), n_steps)
    t_np = (time.perf_counter() - t0) / n_steps
    x_c, v_c = b[0], b[1]
    dx = float(np.max(np.abs(x_np - x_c)) / max(np.max(np.abs(x_c)), 1e-300))
    dv = float(np.max(np.abs(v_np - v_c)) / max(np.max(np.abs(v_c)), 1e-300))
    return {"steps": n_steps, "core_us_per_step": t_core * 1e6, "numpy_us_per_step": t_np * 1e6,
            "speedup": t_np / t_core, "max_rel_diff_x": dx, "max_rel_diff_v": dv}


def _thread_pair(fn, reps: int, threads=(1, 2)) -> dict:
    """``fn(threads)`` timed on 1 and 2 threads, alternating, ``reps`` times each. A shared 2-vCPU
    machine adds time at random (another tenant on the host's cores and cache): the best of the
    alternating runs is the machine's capability, the median what a user typically sees; both
    efficiencies are reported, the goal is read on the best (``parallel_efficiency_2``)."""
    walls = {th: [] for th in threads}
    for _ in range(reps):
        for th in threads:
            t0 = time.perf_counter()
            fn(th)
            walls[th].append(time.perf_counter() - t0)
    r = {}
    for th in threads:
        med, spr = _median_spread(walls[th])
        r[f"threads_{th}"] = {"s_per_batch": med, "best_s": min(walls[th]), "spread_s": spr}
    r["parallel_efficiency_2"] = min(walls[1]) / (2 * min(walls[2]))
    r["parallel_efficiency_2_median"] = r["threads_1"]["s_per_batch"] / (2 * r["threads_2"]["s_per_batch"])
    r["alternations"] = reps
    return r


#: alternating 1- and 2-thread runs per parallel-efficiency figure (at least; --reps if larger)
EFFICIENCY_REPS = 9


def bench_batch(reps: int) -> dict:
    """simulate_batch of paper-scenario designs (anti-climber force varied, early stop off) on 1
    and 2 threads, per fidelity (4 designs at paper fidelity, 16 at fast): collisions per second
    and the parallel efficiency of the batch (_thread_pair: best and median of alternating runs)."""
    import crash_env

    out = {}
    for fid, n_designs in (("paper", 4), ("fast", 16)):
        cfgs = [crash_env.load_config(PAPER, {"devices.anti_climber.steady_force": 1.0e6 + 1e5 * (i % 8),
                                              "integration.early_stop": False, "integration.fidelity": fid})
                for i in range(n_designs)]
        crash_env.simulate_batch(cfgs[:2], threads=1)  # compiled, caches filled
        r = _thread_pair(lambda th: crash_env.simulate_batch(cfgs, threads=th), max(reps, EFFICIENCY_REPS))
        for th in (1, 2):
            r[f"threads_{th}"]["collisions_per_s"] = n_designs / r[f"threads_{th}"]["s_per_batch"]
        r["designs"] = n_designs
        out[fid] = r
    return out


def bench_designs(reps: int) -> dict:
    """Designs per second of crash_env.evaluate_batch (random table4 designs, the env's default
    early stop) on 1 and 2 threads, per fidelity; parallel efficiency on 2 (_thread_pair)."""
    import crash_env

    out = {}
    for fid, n in (("paper", 4), ("fast", 32)):
        cfg = crash_env.load_config(PAPER, {"integration.fidelity": fid})
        prob = crash_env.problem(cfg, "table4")
        rng = np.random.default_rng(8)
        designs = [prob.random_design(rng) for _ in range(n)]
        crash_env.evaluate_batch(designs[:2], space="table4", config=cfg, threads=1)  # compiled, caches filled
        r = _thread_pair(lambda th: crash_env.evaluate_batch(designs, space="table4", config=cfg, threads=th),
                         max(reps, EFFICIENCY_REPS))
        for th in (1, 2):
            r[f"threads_{th}"]["designs_per_s"] = n / r[f"threads_{th}"]["s_per_batch"]
        r["designs"] = n
        out[fid] = r
    return out


def bench_rail_modes(reps: int) -> dict:
    """The rail mode count against the converged result: the paper scenario,
    both intermediate-coupler overload modes, with rail modes down to one sleeper bay at a quarter
    of the step (the reference: every mode well inside the step's stability, omega dt <= 0.25),
    one bay at the paper step (the former default) and two bays, Zhai's N_k = l / (2 l_s), at the
    paper step (the default): TCSS, every vehicle's indicators, the creep dissipation and the
    energy balance error, and the time per collision at the paper step."""
    import crash_env
    from crash_env.model.pack import pack

    out = {}
    for name, bays, dt, n_rep in (("reference", 1.0, 2.5e-5, 1), ("one_bay", 1.0, 1e-4, reps), ("two_bays", 2.0, 1e-4, reps)):
        row = {"bays": bays, "time_step_s": dt}
        for mode in ("instability", "shear"):
            cfg = crash_env.load_config(PAPER, {"track.min_half_wavelength_bays": bays, "integration.time_step": dt,
                                                "devices.intermediate_coupler.overload": mode})
            res = crash_env.simulate(cfg)  # the first run also fills the caches
            walls = []
            for _ in range(n_rep):
                res = crash_env.simulate(cfg)
                walls.append(res.wall_time)
            row[mode] = {"tcss": res.tcss, "status": res.status, "s_per_collision": _median_spread(walls)[0],
                         "dissipated_creep_J": res.energy["dissipated_creep"],
                         "energy_balance_error": res.energy["balance_error"],
                         "indicators": [[v.indicators.wheel_lift, v.indicators.car_end_crush, v.indicators.acceleration]
                                        for v in res.vehicles]}
        row["n_modes"] = pack(cfg)[1].n_modes
        out[name] = row
    ref = out["reference"]
    for row in out.values():
        # modes scored in both (a derailed run has no TCSS; its status must then agree)
        both = [m for m in ("instability", "shear") if row[m]["tcss"] is not None and ref[m]["tcss"] is not None]
        d_tcss = max((abs(row[m]["tcss"] - ref[m]["tcss"]) for m in both), default=None)
        d_ind = np.max(np.abs(np.array([row[m]["indicators"] for m in both])
                              - np.array([ref[m]["indicators"] for m in both])), axis=(0, 1)) if both else [None] * 3
        row["vs_reference"] = {"max_abs_tcss_diff": d_tcss, "modes_compared": both,
                               "same_status": all(row[m]["status"] == ref[m]["status"] for m in ("instability", "shear")),
                               "max_abs_lift_diff_m": None if d_ind[0] is None else float(d_ind[0]),
                               "max_abs_crush_diff_m": None if d_ind[1] is None else float(d_ind[1]),
                               "max_abs_acc_diff_m_s2": None if d_ind[2] is None else float(d_ind[2])}
    return out


#: simulated time of the scaling runs [s]: the impact (the heading couplers crushing: the heading
#: pair's series solve, a cost per train, weighs most) and the paper scenario's whole collision
#: (configs/paper.yaml's end time)
SCALING_WINDOWS = {"impact": 0.2, "collision": 1.0}


def bench_scaling(cars_list, reps: int, fidelity: str = "paper", end_time: float = SCALING_WINDOWS["impact"]) -> dict:
    """Time per car and step for ``cars_list`` cars per trainset (benchmarks/cars.py: ``end_time``
    simulated, early stop off, rounds alternating over the sizes), and the largest over the
    smallest median. A run that fails (the longer trains derail before 1 s) ends there: its
    figure is over its own steps (``steps``)."""
    from benchmarks import cars

    out = {str(n): v for n, v in cars.measure(cars.configs(end_time, fidelity, tuple(cars_list)), reps).items()}
    vals = [v["us_per_car_step"] for v in out.values()]
    out["max_over_min"] = max(vals) / min(vals)
    best = [v["best_us"] for v in out.values() if isinstance(v, dict)]
    out["best_max_over_min"] = max(best) / min(best)
    out["end_time_s"] = end_time
    return out


_STARTUP = (
    "import time; t0 = time.perf_counter(); import crash_env; t1 = time.perf_counter(); "
    "r = crash_env.simulate(r'{cfg}'); t2 = time.perf_counter(); crash_env.simulate(r'{cfg}'); "
    "t3 = time.perf_counter(); import sys; from crash_env.core._jit import is_compiled; "
    "n = sum(len(o.signatures) for m in list(sys.modules.values()) if m.__name__.startswith('crash_env.core') "
    "for o in vars(m).values() if is_compiled(o) and o.py_func.__module__ == m.__name__); "
    "print(t2 - t0, r.status, t1 - t0, t2 - t1, t3 - t2, n)"
)


def start_up(cfg, cache: str) -> dict:
    """One fresh process that imports crash_env and simulates ``cfg`` twice, with Numba's cache in
    ``cache``: the wall of the process (``s``), the in-process time to the end of the first
    simulate, the import, the first simulate, ``compile_s`` (the first simulate less the second:
    compiling the kernels on an empty cache, loading them from a warm one) [s], and the number of
    specialisations of the core's kernels compiled or loaded in the process."""
    env = dict(os.environ, NUMBA_CACHE_DIR=cache)
    t0 = time.perf_counter()
    r = subprocess.run([sys.executable, "-c", _STARTUP.format(cfg=cfg)], env=env, capture_output=True,
                       text=True, check=True)
    wall = time.perf_counter() - t0
    first, _status, imp, sim1, sim2, n = r.stdout.split()
    return {"s": wall, "in_process_s": float(first), "import_s": float(imp), "first_simulate_s": float(sim1),
            "compile_s": float(sim1) - float(sim2), "specialisations": int(n)}


def bench_tables_cost(reps: int) -> dict:
    """The tabulated laws against the built-in ones (benchmarks/tables.py: the built-in laws, the
    same laws as tables, multi-point tables; runs alternating), at both fidelities."""
    from benchmarks import tables

    return {"fast": tables.bench_tables(max(15, 5 * reps), "fast"), "paper": tables.bench_tables(reps + 2, "paper")}


def bench_startup() -> dict:
    """:func:`start_up` of configs/small.yaml on an empty Numba cache (``cold_cache``: the first
    run on a fresh install) and then on the cache it filled (``warm_cache``)."""
    cfg = ROOT / "configs" / "small.yaml"
    with tempfile.TemporaryDirectory() as cache:
        return {label: start_up(cfg, cache) for label in ("cold_cache", "warm_cache")}


def bench_fidelity(per_space: int = 22) -> dict:
    from benchmarks import fidelity

    return fidelity.bench_agreement(per_space=per_space, seed=17, threads=2)


def bench_ppo_fast() -> dict:
    """PPO's default training run (configs/agents/ppo.yaml: 4096 simulations, 8 envs) at ``fast``
    fidelity, as a user starts it (``python -m agents.train_sb3 ... --fidelity fast``), timed
    whole: the speed RL needs (issue goal: under 5 minutes on 2 cores). Measured, not
    extrapolated; the simulations counted from the run's summary.json."""
    with tempfile.TemporaryDirectory() as out:
        cmd = [sys.executable, "-m", "agents.train_sb3", str(ROOT / "configs" / "agents" / "ppo.yaml"),
               "--fidelity", "fast", "--out", out]
        load0 = os.getloadavg()[0]
        t0 = time.perf_counter()
        subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, check=True)
        wall = time.perf_counter() - t0
        summary = json.loads((Path(out) / "summary.json").read_text(encoding="utf-8"))
    sims = int(summary["simulations"])
    return {"command": "python -m agents.train_sb3 configs/agents/ppo.yaml --fidelity fast --out DIR",
            "wall_s": wall, "simulations": sims, "s_per_simulation": wall / sims,
            "load_before": load0, "load_after": os.getloadavg()[0]}


def bench_baselines() -> dict:
    from benchmarks import baselines

    return baselines.run_all()


def _flops(p, info) -> dict:
    """Floating-point operations of one force evaluation per part, counted from the shapes
    (multiply and add each one; a transcendental call counted as one)."""
    nc = len(info.layout.cars)
    nk, nsl, nst = info.n_modes, info.n_sleepers, p.stop_G.shape[1]
    ni = p.if_cars.shape[0]
    n = 38
    # K x and C v over the nonzero columns only (Packed.veh_cols: the core skips the zeros), energies;
    # the stop elongations over their nonzero columns
    vehicle = int(2 * 2 * np.sum(p.veh_ncols) + nc * 6 * n + 2 * np.sum(p.stop_ncols) + nc * nst * 10)
    track = 0
    if nk:
        track = (2 * (nc * 8) * nk * nsl + 2 * (nc * 4) * nsl * nk  # the two modal projections (np.dot)
                 + nc * 2 * 2 * nk * 4 + nc * 2 * nsl * 30 + nc * 2 * 2 * nk)  # modal springs, pads, ground
    # contact, per wheelset: mode shapes and rail sums (3 + 16 + 8 per mode) when the track is
    # flexible; the kernel (core/wheel_rail.py, one tread contact per wheel): per wheel 2 gap and
    # 12 quantity trilinear interpolations (21 each), Hertz, creepages, Polach and force
    # assembly (about 160, 10 transcendentals), plus the wheelset's kinematics (about 30)
    kernel = 2 * (14 * 21 + 160) + 30
    contact = nc * 4 * (kernel + 27 * nk)
    interfaces = ni * 300  # points, coupler law and bar, anti-climber (estimate; car-end clipping not counted)
    return {"vehicle": vehicle, "track": track, "contact": contact, "interfaces": interfaces}


_DGEMM = ("import time, numpy as np; a = np.random.rand(1024, 1024); b = np.random.rand(1024, 1024); a @ b; "
          "ts = []\nfor _ in range(5):\n    t0 = time.perf_counter(); a @ b; ts.append(time.perf_counter() - t0)\n"
          "print(2 * 1024 ** 3 / min(ts) / 1e9)")


def _peak() -> dict:
    """Nominal double-precision peak of one core from /proc/cpuinfo (clock x FMA width), and a
    measured one-thread dgemm (NumPy's BLAS in a subprocess with one thread)."""
    model, mhz, flags = "unknown", None, set()
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name") and model == "unknown":
                model = line.split(":", 1)[1].strip()
            elif line.startswith("cpu MHz") and mhz is None:
                mhz = float(line.split(":", 1)[1])
            elif line.startswith("flags") and not flags:
                flags = set(line.split(":", 1)[1].split())
    except OSError:
        pass
    lanes = 8 if "avx512f" in flags else 4 if "avx2" in flags else 2
    fma = 2 if "fma" in flags else 1
    out = {"cpu": model, "mhz": mhz, "source": "/proc/cpuinfo (model name, cpu MHz, flags)",
           "simd_lanes_fp64": lanes,
           "nominal_gflops_vector": None if mhz is None else mhz * 1e-3 * lanes * fma * 2,
           "nominal_gflops_scalar": None if mhz is None else mhz * 1e-3 * fma * 2,
           "assumes": f"2 FMA pipes per core, {lanes} fp64 lanes ({'avx512f' if lanes == 8 else 'avx2' if lanes == 4 else 'sse2'});"
                      " one FMA = 2 flops; the scalar figure for code that does not vectorise"}
    env = dict(os.environ, OPENBLAS_NUM_THREADS="1", OMP_NUM_THREADS="1", MKL_NUM_THREADS="1")
    try:
        r = subprocess.run([sys.executable, "-c", _DGEMM], env=env, capture_output=True, text=True, check=True,
                           timeout=120)
        out["measured_dgemm_gflops_1_thread"] = float(r.stdout.split()[-1])
    except (subprocess.SubprocessError, ValueError, OSError) as exc:  # pragma: no cover - reported
        out["measured_dgemm_gflops_1_thread"] = None
        out["dgemm_error"] = str(exc)
    return out


def bench_profile(n: int = 2000, reps: int = 3) -> dict:
    import crash_env
    from numba import njit

    from crash_env.core import simulation as S
    from crash_env.model.pack import pack

    @njit
    def loop(p, x, v, ist, n):
        nc, ns = x.shape
        work = S.new_work(nc, p.tr_omega2.shape[1], p.tr_Ys.shape[0], p.ce_poly.shape[2])
        f = np.zeros((nc, ns))
        diag = np.zeros(S.D_N)
        ifout = np.zeros((p.if_cars.shape[0], S.CH_IF))
        lift = np.zeros(nc)
        for _ in range(n):
            S.forces(p, x, v, ist, f, diag, ifout, lift, work)
        return f[0, 0]

    peak = _peak()
    out = {"peak": peak}
    for fid in ("paper", "fast"):
        p, info = pack(crash_env.load_config(PAPER, {"integration.fidelity": fid}))
        x, v = info.x0.copy(), info.v0.copy()
        ist = np.zeros((p.if_cars.shape[0], S.I_N))
        times = {}
        for name, mask in (("all", 0), ("vehicle", S.SKIP_VEHICLE), ("track", S.SKIP_TRACK),
                           ("contact", S.SKIP_CONTACT), ("interfaces", S.SKIP_INTERFACES)):
            sim = p.sim.copy()
            sim[S.S_SKIP] = mask
            q = p._replace(sim=sim)
            loop(q, x, v, ist, 2)
            ts = []
            for _ in range(reps):
                t0 = time.perf_counter()
                loop(q, x, v, ist, n)
                ts.append((time.perf_counter() - t0) / n * 1e6)
            times[name] = statistics.median(ts)
        parts = {k: max(times["all"] - t, 0.0) for k, t in times.items() if k != "all"}
        fl = _flops(p, info)
        roof = {}
        for k, us in parts.items():
            g = fl[k] / (us * 1e-6) / 1e9 if us > 0.05 else None
            roof[k] = {"flops": fl[k], "us": us, "gflops": g,
                       "of_scalar_peak": None if g is None or not peak["nominal_gflops_scalar"] else g / peak["nominal_gflops_scalar"],
                       "of_vector_peak": None if g is None or not peak["nominal_gflops_vector"] else g / peak["nominal_gflops_vector"]}
        out[fid] = {"forces_us": times["all"], "part_us": parts,
                    "part_share": {k: t / times["all"] for k, t in parts.items()}, "roofline": roof}
    # the old top-level keys (paper fidelity), for readers of earlier results
    out["forces_us"] = out["paper"]["forces_us"]
    out["part_us"] = out["paper"]["part_us"]
    out["part_share"] = out["paper"]["part_share"]
    return out


def _fmt(x, unit="", digits=3):
    return "n/a" if x is None else f"{x:.{digits}g}{unit}"


def report(r: dict) -> str:
    L = []
    p, f = r["paper"]["paper"], r["paper"]["fast"]
    L.append("crash_env benchmark  (" + r["machine"] + ")")
    L.append(f"{'figure':<52}{'value':>14}{'goal':>12}")
    L.append(f"{'paper scenario, paper fidelity [s/collision]':<52}{_fmt(p['s_per_collision']):>14}"
             f"{'<= 0.5':>12}   spread {_fmt(p['spread_s'])} s")
    L.append(f"{'  steps per second':<52}{_fmt(p['steps_per_s']):>14}")
    L.append(f"{'  ns per DOF per step':<52}{_fmt(p['ns_per_dof_step']):>14}   ({p['dofs']} DOFs)")
    L.append(f"{'paper scenario, fast fidelity [s/collision]':<52}{_fmt(f['s_per_collision']):>14}{'<= 0.05':>12}")
    L.append(f"{'  TCSS paper / fast':<52}{_fmt(p['tcss'], digits=5)} / {_fmt(f['tcss'], digits=5)}")
    L.append(f"{'peak memory (RSS) [MB]':<52}{_fmt(r['paper']['peak_rss_mb']):>14}")
    n = r["numpy"]
    if "error" in n:
        L.append(f"NumPy step: {n['error']}")
    else:
        L.append(f"{'speed-up over the NumPy step':<52}{_fmt(n['speedup']):>14}{'>= 50':>12}"
                 f"   ({_fmt(n['numpy_us_per_step'])} vs {_fmt(n['core_us_per_step'])} us/step)")
        L.append(f"{'  largest relative state difference after N steps':<52}"
                 f"{_fmt(max(n['max_rel_diff_x'], n['max_rel_diff_v'])):>14}   (N = {n['steps']})")
    for fid, b in r["batch"].items():
        L.append(f"{'batch (' + fid + '): collisions/s on 1 / 2 threads':<52}"
                 f"{_fmt(b['threads_1']['collisions_per_s'])} / {_fmt(b['threads_2']['collisions_per_s']):<8}"
                 f"   ({b['designs']} designs, early stop off)")
        L.append(f"{'  parallel efficiency on 2 cores, best / median':<52}{_fmt(b['parallel_efficiency_2']):>14}"
                 f"{'>= 0.9':>12}   median {_fmt(b['parallel_efficiency_2_median'])} ({b['alternations']} alternations)")
    for key, fid in (("scaling", "paper"), ("scaling_fast", "fast"), ("scaling_collision", "paper"),
                     ("scaling_fast_collision", "fast")):
        s = r.get(key)
        if not s:
            continue
        per = ", ".join(f"{k}: {v['us_per_car_step']:.2f}" + ("" if v["steps"] == max(
            w["steps"] for w in s.values() if isinstance(w, dict)) else f" ({v['steps']} steps)")
            for k, v in s.items() if isinstance(v, dict))
        label = f"scaling ({fid}, {s.get('end_time_s', SCALING_WINDOWS['impact'])} s): us per car-step"
        L.append(f"{label:<52}{per}")
        L.append(f"{'  max / min of medians (of best runs)':<52}{_fmt(s['max_over_min']):>14}{'<= 1.2':>12}"
                 f"   ({_fmt(s.get('best_max_over_min'))})")
    for fid, t in (r.get("tables") or {}).items():
        L.append(f"{'tabulated laws (' + fid + '): per step / built-in':<52}"
                 f"{_fmt(t['as tables']['ratio_per_step']):>14}{'<= 1.1':>12}"
                 f"   multi-point {_fmt(t['multi-point']['ratio_per_step'])}, CPU {_fmt(t['as tables']['cpu_ratio_per_step'])}"
                 f" / {_fmt(t['multi-point']['cpu_ratio_per_step'])} (median of {t['reps']})")
    st = r["startup"]
    L.append(f"{'start-up, empty Numba cache [s]':<52}{_fmt(st['cold_cache']['s']):>14}{'<= 60':>12}")
    if "compile_s" in st["cold_cache"]:
        L.append(f"{'  of which compiling the kernels [s]':<52}{_fmt(st['cold_cache']['compile_s']):>14}{'':>12}"
                 f"   ({st['cold_cache']['specialisations']} specialisations)")
    L.append(f"{'start-up, warm cache [s]':<52}{_fmt(st['warm_cache']['s']):>14}{'<= 3':>12}")
    for fid in ("paper", "fast"):
        x = r["paper"][fid]
        L.append(f"{'  ' + fid + ': step / stable step [ms]':<52}{_fmt(1e3 * x['time_step_s'])} / "
                 f"{_fmt(1e3 * x['stable_step_s'])}   ({x['stiffest']})")
    reg = r["paper"]["fast"].get("regularisation") or {}
    if reg:
        L.append(f"{'  fast: raised regularisation speeds [m/s]':<52}"
                 + ", ".join(f"{k.split('.')[-1]} {v:.3g}" for k, v in reg.items()))
    d = r.get("designs")
    if d:
        for fid in ("paper", "fast"):
            x = d[fid]
            L.append(f"{'evaluate_batch: designs/s on 1 / 2 threads, ' + fid:<52}"
                     f"{_fmt(x['threads_1']['designs_per_s'])} / {_fmt(x['threads_2']['designs_per_s'])}"
                     f"   efficiency {_fmt(x['parallel_efficiency_2'])} best, {_fmt(x['parallel_efficiency_2_median'])}"
                     f" median  ({x['designs']} designs)")
    fd = r.get("fidelity")
    if fd:
        for k in ("studies", "sample"):
            x = fd[k]
            L.append(f"{'fidelity ' + k + ': |dTCSS| max / mean':<52}"
                     f"{_fmt(x['max_abs_tcss_diff'])} / {_fmt(x['mean_abs_tcss_diff'])}{'<= 0.5':>12}"
                     f"   Spearman {_fmt(x['spearman'], digits=4)} (>= 0.95), status differs {x['status_differs']}"
                     f" of {x['cases']}")
        b = fd.get("best", {})
        L.append(f"{'  best design of the sample, paper / fast':<52}{b.get('paper')} / {b.get('fast')}"
                 f"   same: {b.get('same')}")
    rm = r.get("rail_modes")
    if rm:
        for name, x in rm.items():
            dd = x["vs_reference"]
            label = f"rail modes to {x['bays']:g} bay(s), {x['n_modes']} modes, dt {1e3 * x['time_step_s']:g} ms"
            L.append(f"{'  ' + label:<52}{_fmt(x['instability']['s_per_collision'])} s   "
                     f"vs reference: |dTCSS| {_fmt(dd['max_abs_tcss_diff'])}, lift {_fmt(1e3 * dd['max_abs_lift_diff_m'])} mm,"
                     f" crush {_fmt(1e3 * dd['max_abs_crush_diff_m'])} mm, acc {_fmt(dd['max_abs_acc_diff_m_s2'])} m/s2;"
                     f" creep {_fmt(x['instability']['dissipated_creep_J'] / 1e3)} kJ,"
                     f" energy error {_fmt(100 * x['instability']['energy_balance_error'])} %"
                     + ("  (reference)" if name == "reference" else ""))
    pr = r["profile"]
    pk = pr["peak"]
    L.append(f"{'peak per core, nominal vector / scalar [GFLOP/s]':<52}{_fmt(pk['nominal_gflops_vector'])} / "
             f"{_fmt(pk['nominal_gflops_scalar'])}   dgemm 1 thread {_fmt(pk.get('measured_dgemm_gflops_1_thread'))}"
             f"  ({pk['cpu']}, {pk['mhz']} MHz)")
    for fid in ("paper", "fast"):
        x = pr[fid]
        share = ", ".join(f"{k} {100 * v:.0f} %" for k, v in x["part_share"].items())
        L.append(f"{'profile of one force evaluation, ' + fid:<52}{_fmt(x['forces_us'], ' us'):>14}   {share}")
        for k, ro in x["roofline"].items():
            if ro["flops"]:
                L.append(f"{'  roofline ' + k:<52}{ro['flops']:>10} flop  {_fmt(ro['us'])} us  "
                         f"{_fmt(ro['gflops'])} GFLOP/s = {_fmt(ro['of_scalar_peak'] and 100 * ro['of_scalar_peak'])} % "
                         f"of scalar, {_fmt(ro['of_vector_peak'] and 100 * ro['of_vector_peak'])} % of vector peak")
    if r.get("baselines"):
        from benchmarks import baselines

        L.extend(baselines.report(r["baselines"]))
    if "ppo_fast" in r:
        q = r["ppo_fast"]
        L.append(f"{'PPO 4096 simulations at fast, measured [min]':<52}{_fmt(q['wall_s'] / 60):>14}{'< 5':>12}"
                 f"   ({q['simulations']} simulations, {_fmt(q['s_per_simulation'])} s each)")
    return "\n".join(L)


def _scaling(fidelity: str, window: str):
    """The scaling figure of one fidelity and window (SCALING_WINDOWS) as ONLY takes it."""
    return lambda reps, quick: bench_scaling((2, 4, 8) if quick else (2, 4, 8, 16), reps, fidelity,
                                             SCALING_WINDOWS[window])


#: the figures --only re-takes alone (a full run takes them in this order too): key of the JSON
#: -> (reps, quick) -> its value
ONLY = {
    "scaling": _scaling("paper", "impact"),
    "scaling_fast": _scaling("fast", "impact"),
    "scaling_collision": _scaling("paper", "collision"),
    "scaling_fast_collision": _scaling("fast", "collision"),
    "tables": lambda reps, quick: bench_tables_cost(reps),
}


def _only(args, keys) -> int:
    """--only: the named figures measured again and written into the existing JSON, the rest kept."""
    path = Path(args.json)
    if not path.is_file():
        raise SystemExit(f"--only: {path} does not exist; run benchmarks/run.py without --only first")
    r = json.loads(path.read_text())
    stamp = {"command": f"python benchmarks/run.py --only {','.join(keys)} --reps {args.reps}" + (" --quick" if args.quick else ""),
             "when": time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime()), "dgemm_gflops_1_thread": _peak()["measured_dgemm_gflops_1_thread"]}
    for k in keys:
        r[k] = ONLY[k](args.reps, args.quick)
        r.setdefault("retaken", {})[k] = stamp
    print(report(r))
    tmp = path.with_suffix(".json.tmp")
    tmp.write_text(json.dumps(r, indent=2, default=float))
    os.replace(tmp, path)
    print(f"\nwrote {path} ({', '.join(keys)} re-taken)")
    return 0


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--reps", type=int, default=3, help="repetitions per timing (median and spread)")
    ap.add_argument("--quick", action="store_true",
                    help="fewer cases: fidelity sample of 4 per space, scaling 2-8, no baseline commands")
    ap.add_argument("--json", default=str(ROOT / "benchmarks" / "results.json"), help="where to write the JSON")
    ap.add_argument("--skip-baselines", action="store_true",
                    help="do not time the baseline commands (benchmarks/baselines.py, ~4 min on 2 cores)")
    ap.add_argument("--only", metavar="KEY[,KEY]", default=None,
                    help="run only these figures (keys of the JSON: " + ", ".join(ONLY) + ") and replace them "
                         "in the existing --json file, which records when and how each was re-taken ('retaken')")
    args = ap.parse_args(argv)
    if args.reps < 1:
        ap.error(f"--reps {args.reps}: must be >= 1")
    if args.only is not None:
        keys = [k.strip() for k in args.only.split(",") if k.strip()]
        bad = [k for k in keys if k not in ONLY]
        if bad or not keys:
            ap.error(f"--only {args.only!r}: each key must be one of {', '.join(ONLY)}")
        return _only(args, keys)
    import platform

    import numba

    r = {"machine": f"{platform.processor() or platform.machine()}, {os.cpu_count()} cores, numba {numba.__version__}",
         "goals": GOALS}
    r["startup"] = bench_startup()
    r["paper"] = bench_paper(args.reps)
    r["numpy"] = bench_numpy(20 if args.quick else 50)
    r["batch"] = bench_batch(args.reps)
    for key, measure in ONLY.items():  # the scaling figures and the tables' cost
        r[key] = measure(args.reps, args.quick)
    r["designs"] = bench_designs(args.reps)
    r["fidelity"] = bench_fidelity(4 if args.quick else 22)
    r["rail_modes"] = bench_rail_modes(args.reps)
    r["profile"] = bench_profile(reps=args.reps)
    if not (args.skip_baselines or args.quick):
        r["baselines"] = bench_baselines()
        r["ppo_fast"] = bench_ppo_fast()
    text = report(r)
    print(text)
    path = Path(args.json)
    tmp = path.with_suffix(".json.tmp")
    tmp.write_text(json.dumps(r, indent=2, default=float))
    os.replace(tmp, path)
    print(f"\nwrote {path}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
