"""How many rows of the uncertain values a robust task's risk measure needs: the spread of the
estimate across sample seeds, per sample size, for a few fixed designs.

    python benchmarks/robust_sample_size.py [--sizes 8,16,32] [--seeds 0,1,2,3,4] [--measure cvar]
                                            [--alpha 0.75] [--space table4] [--out FILE]

The problem: ``crash_env.problem("paper", space, {"integration.fidelity": "fast"}).robust(measure,
alpha, n, seed)`` for each size ``n`` and sample seed. The designs: the space's centre, the
best-known design of ``TrainCrash-table4-v1`` (a design tuned for the nominal model) and the best
design of ``benchmarks/robust_reference.json``'s TPE runs (tuned for CVaR over one 16-row sample).
Written per size and design: the estimates over the seeds, their mean, standard deviation and
range, and the rank order of the designs per seed (does a sample of this size order the designs
as the others do?). With it the choice of the robust task's sample size (docs/benchmark.md). Speed
and spreads only: nothing here is asserted.
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def designs(space_name: str) -> dict[str, dict]:
    import crash_env

    p = crash_env.problem("paper", space_name, {"integration.fidelity": "fast"})
    out = {"centre": p.design_space.centre()}
    if space_name == "table4":
        out["table4_best_known"] = crash_env.task("TrainCrash-table4-v1").best_known["design"]
        ref = json.loads((ROOT / "benchmarks" / "robust_reference.json").read_text())
        best = min(ref["runs"]["tpe"], key=lambda r: r["best_value"])
        out["robust_reference_tpe_best"] = p.design_space.complete(best["best_design"])
    return out


def run(sizes, seeds, measure, alpha, space_name) -> dict:
    import crash_env

    base = crash_env.problem("paper", space_name, {"integration.fidelity": "fast"})
    ds = designs(space_name)
    t0 = time.perf_counter()
    out = {"space": space_name, "measure": measure, "alpha": alpha, "seeds": seeds, "designs": ds, "sizes": {}}
    for n in sizes:
        per = {name: [] for name in ds}
        t = time.perf_counter()
        for s in seeds:
            rp = base.robust(measure, alpha, n, s)
            for name, sc in zip(ds, rp.evaluate_many(list(ds.values()))):
                per[name].append(sc.value)
        ranks = [sorted(ds, key=lambda d: per[d][k]) for k in range(len(seeds))]
        out["sizes"][str(n)] = {
            "wall_s": round(time.perf_counter() - t, 1),
            "designs": {name: {"values": v, "mean": statistics.fmean(v), "std": statistics.stdev(v),
                               "min": min(v), "max": max(v), "cv": statistics.stdev(v) / statistics.fmean(v)}
                        for name, v in per.items()},
            "order_per_seed": ranks, "orders_agree": all(r == ranks[0] for r in ranks)}
        print(f"n={n}: " + ", ".join(f"{d} {statistics.fmean(v):.3f} +- {statistics.stdev(v):.3f}"
                                     for d, v in per.items()) + f" ({time.perf_counter() - t:.0f} s)",
              file=sys.stderr, flush=True)
    out["wall_s"] = round(time.perf_counter() - t0, 1)
    out["command"] = "python benchmarks/robust_sample_size.py " + " ".join(sys.argv[1:])
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--sizes", default="8,16,32")
    ap.add_argument("--seeds", default="0,1,2,3,4")
    ap.add_argument("--measure", default="cvar")
    ap.add_argument("--alpha", type=float, default=0.75)
    ap.add_argument("--space", default="table4")
    ap.add_argument("--out", type=Path, default=ROOT / "benchmarks" / "robust_sample_size.json")
    a = ap.parse_args(argv)
    r = run([int(x) for x in a.sizes.split(",")], [int(x) for x in a.seeds.split(",")], a.measure, a.alpha, a.space)
    a.out.write_text(json.dumps(r, indent=1) + "\n", encoding="utf-8")
    print(f"{r['wall_s']:.0f} s -> {a.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
