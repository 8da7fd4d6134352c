"""Cost of the coupled block systems of the two-phase fluid step: scipy.sparse.bmat against the cached pattern.

The reacting gasifier bed of tests/test_gasifier_full.py (``small_shaft_scene``: a 0.4 m x 0.4 m x 0.8 m
shaft, 0.1 m cells, gas + liquid slag) runs ``--warm`` steps, is deep-copied, and from that copy runs
``--steps`` steps twice per repeat, once with each way of building `coupled.solve_block`'s matrix:

- ``bmat``: ``scipy.sparse.bmat`` of the stencils' CSR and ``sp.diags`` of the links, then CSC for SuperLU;
- ``pattern``: `coupled.block_matrix`, the values filled into a compressed pattern cached per block shapes,
  link axes and link keys, built in CSC.

The two alternate which goes first. Reported per variant: the wall time of the steps and of the
`solve_block` calls in them (build and SuperLU solve), their number, and whether every field of the two
runs' end states (fractions, enthalpies, temperatures, densities, mass fractions, velocities, mass fluxes,
pressure) agrees to the bit. The machine may be shared: what counts is the ratio within one repeat.

Usage::

    PYTHONPATH=. python benchmarks/bench_block_matrix.py [--warm 3] [--steps 3] [--repeats 4]

prints one JSON line and writes benchmarks/results/block_matrix_bench.json.
"""
from __future__ import annotations

import argparse
import copy
import json
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
RESULTS = Path(__file__).resolve().parent / "results"


def bmat_solve_block(diagonal_blocks, links, rhs, *, method, what):
    """`coupled.solve_block` with the matrix from scipy.sparse.bmat."""
    from cdmelt.fullmodel.fluids import coupled
    from cdmelt.fullmodel.fluids.linsolve import solve

    sizes = [b.size for b in rhs]
    x = solve(coupled._bmat(diagonal_blocks, links), np.concatenate(rhs), method=method, what=what)
    return np.split(x, np.cumsum(sizes)[:-1])


def timed(fn, clock: dict):
    """``fn`` that adds its wall time to clock['s'] and counts its calls in clock['n']."""
    def wrapper(*args, **kwargs):
        t = time.perf_counter()
        try:
            return fn(*args, **kwargs)
        finally:
            clock["s"] += time.perf_counter() - t
            clock["n"] += 1
    return wrapper


def end_state(bed) -> list[np.ndarray]:
    """Copies of every array (and list of arrays) of the fluid fields, and the pressure."""
    st = bed.parts.state
    out = []
    for f in st.fields:
        for v in vars(f).values():
            if isinstance(v, np.ndarray):
                out.append(v.copy())
            elif isinstance(v, (list, tuple)) and v and all(isinstance(u, np.ndarray) for u in v):
                out += [u.copy() for u in v]
    return out + [np.array(st.p_Pa, copy=True)]


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--warm", type=int, default=3)
    ap.add_argument("--steps", type=int, default=3)
    ap.add_argument("--repeats", type=int, default=4)
    args = ap.parse_args(argv)
    sys.path.insert(0, str(ROOT / "tests"))
    from test_gasifier_full import small_shaft_scene

    from cdmelt.fullmodel.fluids import coupled
    from cdmelt.fullmodel.gasifier.bed import ReactingBed
    from cdmelt.fullmodel.gasifier.build import build_parts
    from cdmelt.toolkit.scene import load_scene

    with tempfile.TemporaryDirectory() as tmp:
        bed = ReactingBed(build_parts(load_scene(small_shaft_scene(Path(tmp), 2.0))))
    for _ in range(args.warm):
        bed.step()
    snapshot = copy.deepcopy(bed)
    variants = {"bmat": bmat_solve_block, "pattern": coupled.solve_block}
    clocks = {name: {"s": 0.0, "n": 0} for name in variants}
    wrapped = {name: timed(fn, clocks[name]) for name, fn in variants.items()}
    for fn in variants.values():  # untimed: the first step after a copy
        coupled.solve_block = fn
        copy.deepcopy(snapshot).step()
    steps_s = {name: [] for name in variants}
    solve_block_s = {name: [] for name in variants}
    ends = {}
    try:
        for rep in range(args.repeats):
            for name in (("bmat", "pattern") if rep % 2 == 0 else ("pattern", "bmat")):
                coupled.solve_block = wrapped[name]
                b = copy.deepcopy(snapshot)
                before = clocks[name]["s"]
                t = time.perf_counter()
                for _ in range(args.steps):
                    b.step()
                steps_s[name].append(time.perf_counter() - t)
                solve_block_s[name].append(clocks[name]["s"] - before)
                ends.setdefault(name, end_state(b))
    finally:
        coupled.solve_block = variants["pattern"]
    out = {"scene": "tests/test_gasifier_full.py small_shaft_scene", "grid": list(bed.parts.grid.shape),
           "fluid_cells": int(bed.parts.grid.fluid.sum()), "phases": [p.name for p in bed.parts.state.phases],
           "warm_steps": args.warm, "timed_steps": args.steps, "repeats": args.repeats,
           "solve_block_calls_per_run": {k: v["n"] // args.repeats for k, v in clocks.items()},
           "steps_s": steps_s, "solve_block_s": solve_block_s,
           "ratio_bmat_over_pattern": {
               "steps": [o / n for o, n in zip(steps_s["bmat"], steps_s["pattern"])],
               "solve_block": [o / n for o, n in zip(solve_block_s["bmat"], solve_block_s["pattern"])]},
           "end_state_bitwise_identical": all(np.array_equal(x, y, equal_nan=True)
                                              for x, y in zip(ends["bmat"], ends["pattern"])),
           "end_state_arrays": len(ends["bmat"])}
    print(json.dumps(out))
    RESULTS.mkdir(exist_ok=True)
    (RESULTS / "block_matrix_bench.json").write_text(json.dumps(out, indent=1) + "\n")
    return out


if __name__ == "__main__":
    main()
