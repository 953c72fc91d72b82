"""Agreement of fidelity "fast" with "paper" on what a design search cares about.

    .venv/bin/python benchmarks/fidelity.py [--per-space 22] [--seed 17] [--threads 2]

Cases: every case of the paper's studies (crash_env.studies.PAPER_STUDIES: table4, height,
pitch, yaw, anticlimber; both overload modes) and a seeded random sample of designs from each
built-in design space (``crash_env.problem("paper", space).random_design(rng)``, ``--per-space``
per space, 66 in all by default). Each case runs at both fidelities (simulate_batch, one design
per thread). Figures: the largest and mean |TCSS fast - paper| over the cases both score, the
cases where only one of the two scores (a status that differs), the Spearman rank correlation
of TCSS over the sample (scipy.stats.spearmanr; failed runs left out) and over the studies, and
whether the sample's best (lowest TCSS) design is the same at both fidelities (and where the
paper's best lands in the fast ranking). ``run.py`` calls :func:`bench_agreement`.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
PAPER = ROOT / "configs" / "paper.yaml"

SPACES = ("table4", "free", "extended")


def _cases(per_space: int, seed: int):
    """[(group, label, {fidelity: Config})] for the studies and the random sample."""
    import crash_env
    from crash_env.studies import PAPER_STUDIES, study_cases

    out = []
    for name in PAPER_STUDIES:
        for case in study_cases(name, str(PAPER)):
            out.append(("study", case.key, {fid: crash_env.load_config(PAPER, {**case.overrides,
                                                                              "integration.fidelity": fid})
                                            for fid in ("paper", "fast")}))
    rng = np.random.default_rng(seed)
    for space in SPACES:
        probs = {fid: crash_env.problem(str(PAPER), space, {"integration.fidelity": fid}) for fid in ("paper", "fast")}
        for i in range(per_space):
            d = probs["paper"].random_design(rng)
            out.append(("sample", f"{space}/{i}", {fid: p.config_for(d) for fid, p in probs.items()}))
    return out


def bench_agreement(per_space: int = 22, seed: int = 17, threads: int = 2) -> dict:
    import crash_env
    from scipy.stats import spearmanr

    cases = _cases(per_space, seed)
    res = {}
    walls = {}
    for fid in ("paper", "fast"):
        t0 = time.perf_counter()
        rs = crash_env.simulate_batch([c[2][fid] for c in cases], threads=threads)
        walls[fid] = time.perf_counter() - t0
        res[fid] = rs
    rows = []
    for (group, label, _), rp, rf in zip(cases, res["paper"], res["fast"]):
        rows.append({"group": group, "case": label, "paper": rp.tcss, "fast": rf.tcss,
                     "paper_status": rp.status, "fast_status": rf.status})

    def stats(sel):
        both = [r for r in sel if r["paper"] is not None and r["fast"] is not None]
        d = [abs(r["fast"] - r["paper"]) for r in both]
        rho = spearmanr([r["paper"] for r in both], [r["fast"] for r in both]).statistic if len(both) > 2 else None
        worst = max(both, key=lambda r: abs(r["fast"] - r["paper"]))["case"] if both else None
        return {"cases": len(sel), "scored_both": len(both),
                "status_differs": sum(1 for r in sel if (r["paper"] is None) != (r["fast"] is None)),
                "max_abs_tcss_diff": max(d) if d else None, "mean_abs_tcss_diff": float(np.mean(d)) if d else None,
                "worst_case": worst, "spearman": None if rho is None else float(rho)}

    sample = [r for r in rows if r["group"] == "sample"]
    studies = [r for r in rows if r["group"] == "study"]
    out = {"seed": seed, "per_space": per_space, "spaces": list(SPACES), "threads": threads,
           "all": stats(rows), "sample": stats(sample), "studies": stats(studies),
           "wall_s": walls, "s_per_case": {k: w / len(cases) for k, w in walls.items()}}
    scored = [r for r in sample if r["paper"] is not None and r["fast"] is not None]
    if scored:
        best_p = min(scored, key=lambda r: r["paper"])
        best_f = min(scored, key=lambda r: r["fast"])
        rank_in_fast = sorted(scored, key=lambda r: r["fast"]).index(best_p) + 1
        out["best"] = {"paper": best_p["case"], "fast": best_f["case"], "same": best_p is best_f,
                       "paper_best_rank_in_fast": rank_in_fast,
                       "paper_tcss_of_fast_best": best_f["paper"], "paper_best_tcss": best_p["paper"]}
    out["rows"] = rows
    return out


def report(a: dict) -> str:
    def f(x, d=3):
        return "n/a" if x is None else f"{x:.{d}g}"
    L = []
    for k in ("all", "studies", "sample"):
        s = a[k]
        L.append(f"  {k:8s} {s['cases']:4d} cases: |dTCSS| max {f(s['max_abs_tcss_diff'])} ({s['worst_case']}), "
                 f"mean {f(s['mean_abs_tcss_diff'])}; Spearman {f(s['spearman'], 4)}; "
                 f"status differs {s['status_differs']}")
    b = a.get("best")
    if b:
        L.append(f"  best of the sample: paper {b['paper']}, fast {b['fast']} (same: {b['same']}; paper's best is "
                 f"#{b['paper_best_rank_in_fast']} in fast; paper TCSS {f(b['paper_best_tcss'], 5)} vs "
                 f"{f(b['paper_tcss_of_fast_best'], 5)} for fast's pick)")
    return "\n".join(L)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--per-space", type=int, default=22)
    ap.add_argument("--seed", type=int, default=17)
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--json", default=None, help="write the figures here as JSON")
    args = ap.parse_args(argv)
    if args.per_space < 1 or args.threads < 1:
        ap.error(f"--per-space {args.per_space}, --threads {args.threads}: both must be >= 1")
    sys.path.insert(0, str(ROOT / "src"))
    a = bench_agreement(args.per_space, args.seed, args.threads)
    print(report(a))
    if args.json:
        Path(args.json).write_text(json.dumps(a, indent=2, default=float))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
