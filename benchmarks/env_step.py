"""Wall time of one TrainCrash-v0 step (model build + simulation), as a design search pays it.

    python benchmarks/env_step.py --config small --designs 5
    python benchmarks/env_step.py --config paper --designs 3

The first step (kernel load or compile, contact tables) is reported apart; the rest are the
warm per-design cost. Prints one JSON line."""

from __future__ import annotations

import argparse
import json
import statistics
import time

import numpy as np


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--config", default="small")
    p.add_argument("--designs", type=int, default=5)
    args = p.parse_args(argv)
    if args.designs < 2:
        p.error(f"--designs {args.designs}: must be >= 2 (the first step is reported apart)")
    import crash_env

    env = crash_env.TrainCrashEnv(config=args.config)
    env.reset(seed=0)
    rng = np.random.default_rng(0)
    times, statuses = [], []
    for _ in range(args.designs):
        t0 = time.perf_counter()
        *_, info = env.step(rng.uniform(-1, 1, env.action_space.shape).astype(np.float32))
        times.append(time.perf_counter() - t0)
        statuses.append(info["status"])
    print(json.dumps({"config": args.config, "first_step_s": round(times[0], 3),
                      "warm_step_s_median": round(statistics.median(times[1:]), 3),
                      "warm_step_s_max": round(max(times[1:]), 3), "statuses": statuses}))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
