"""The DEM's two force paths on one machine: one chunk (pair forces added to both particles pair by pair)
against two (per-pair slots, gathered per particle), on the falling bed of ``bench_dem_step_ab.py``.

Both engines start from the same bed, run ``--warm`` steps, then alternate ``--rounds`` rounds of
``--steps`` steps; printed: the median time of a round per path, whether the particle positions are
bitwise equal, on ``--threads`` numba threads.

Usage::

    python benchmarks/bench_dem_chunks.py [--threads 1] [--particles 3000] [--warm 3000]
"""
from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numba
import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
import bench_dem_step_ab as ab  # noqa: E402

import cdmelt.fullmodel.dem as dem  # noqa: E402


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--particles", type=int, default=3000)
    ap.add_argument("--warm", type=int, default=3000)
    ap.add_argument("--rounds", type=int, default=10)
    ap.add_argument("--steps", type=int, default=500)
    args = ap.parse_args(argv)
    numba.set_num_threads(args.threads)
    ab.N_PARTICLES = args.particles
    engines = {"one_chunk": ab.build_engine(dem), "two_chunks": ab.build_engine(dem)}
    engines["one_chunk"]._chunks = lambda: 1
    engines["two_chunks"]._chunks = lambda: 2
    for e in engines.values():
        e.run(args.warm)
    times = {k: [] for k in engines}
    for r in range(args.rounds):
        for name in (list(engines) if r % 2 == 0 else list(engines)[::-1]):
            t0 = time.perf_counter()
            engines[name].run(args.steps)
            times[name].append(time.perf_counter() - t0)
    med = {k: float(np.median(v)) for k, v in times.items()}
    out = {"threads": args.threads, "particles": args.particles, "warm_steps": args.warm,
           "round_steps": args.steps, "median_round_s": med, "ratio_one_over_two": med["one_chunk"] / med["two_chunks"],
           "identical_positions": bool(np.array_equal(engines["one_chunk"].p.x, engines["two_chunks"].p.x))}
    print(json.dumps(out))
    return out


if __name__ == "__main__":
    main()
