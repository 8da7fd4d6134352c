"""Speed of the fluid step's pressure-correction solvers, 'direct' against 'reused_lu' and 'amg', in one run.

1. One equation alone (`fluids.pressure.solve_correction_faces`) on box grids of the wax layer's shape
   (cells of 0.03 m, 21 along the flow axis z, an inlet below and an outlet above; ``--sizes``): a
   sequence of ``SEQUENCE`` systems as one step's outer iterations pose them, the face coefficients
   C [m^3/(s Pa)] of the first random in 1e-6 (0.2 + [0, 1)) and drifting from it by up to ``DRIFT``
   (relative, random per face) by the last. Timed per solve: 'direct' (SuperLU, each system), and for
   'reused_lu' and 'amg' the first system (preconditioner built) and the mean of the later ones (Krylov,
   and a rebuild where `SequenceSolver` refreshes the preconditioner), with their iterations, the
   preconditioners built, and the largest difference from the direct solution relative to its max |p'|.
2. The wax layer itself (validation/cases/wax_bed_full.toml, packing cached), from its start and from the
   checkpoint of each ``--checkpoint`` results folder: one `FullRun` per option
   set of ``OPTIONS``, ``--warm`` steps, then ``--steps`` fluid steps timed by the driver's fluid timer, with the
   seconds spent in the pressure-correction and volume-fraction solves, the outer iterations, and the
   largest difference of each run's final state from the direct run's.

Usage::

    PYTHONPATH=. python benchmarks/bench_pressure_solver.py [--sizes 10x10x21 31x31x21 69x69x21]
                                                            [--warm 2] [--steps 3] [--checkpoint RUN_FOLDER]
                                                            [--out FILE.json]

prints the tables (markdown) and writes ``--out`` (JSON).
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
SCENE = ROOT / "validation" / "cases" / "wax_bed_full.toml"
CELL_M = 0.03
SEQUENCE = 6      # systems of one sequence (the first builds the preconditioner)
DRIFT = 0.1       # largest relative change of a face coefficient from the first system to the last
OPTIONS = {
    "direct": [],
    "reused_lu": ["numerics.fluid_pressure_solver=reused_lu", "numerics.fluid_fraction_solver=reused_lu"],
    "amg": ["numerics.fluid_pressure_solver=amg", "numerics.fluid_fraction_solver=reused_lu"],
}


def box(shape):
    from cdmelt.fullmodel.grid import Grid, Patch
    return Grid(shape, tuple(CELL_M * n for n in shape),
                patches={"z-": Patch("inlet", velocity_m_s=0.6), "z+": Patch("outlet")})


def sequence(g, seed: int = 0):
    """The ``SEQUENCE`` (C, residual) pairs of one step on grid ``g``."""
    rng = np.random.default_rng(seed)
    C0 = [np.where(g.face_open(a), 1e-6 * (0.2 + rng.random(g.face_shape(a))), 0.0) for a in range(3)]
    out = []
    for k in range(SEQUENCE):
        C = [c * (1.0 + DRIFT * k / (SEQUENCE - 1) * rng.random(c.shape)) for c in C0]
        out.append((C, np.where(g.fluid, rng.standard_normal(g.shape) * 1e-6, 0.0)))
    return out


def one_equation(shape, direct_solves: int) -> dict:
    """Times of the pressure correction alone on a box of ``shape`` (see module)."""
    from cdmelt.fullmodel.fluids.pressure import solve_correction_faces
    from cdmelt.fullmodel.fluids.sequence_solve import SequenceSolver
    g = box(shape)
    systems = sequence(g)
    row = {"shape": "x".join(map(str, shape)), "cells": int(np.count_nonzero(g.fluid))}
    direct, times = [], []
    for k, (C, r) in enumerate(systems):
        if k < direct_solves:
            t0 = time.perf_counter()
            direct.append(solve_correction_faces(g, C, r))
            times.append(time.perf_counter() - t0)
    row["direct_s"] = float(np.mean(times))
    for method in ("reused_lu", "amg"):
        solver = SequenceSolver(method, symmetric=True, what="pressure correction")
        times, its, diff = [], [], 0.0
        for k, (C, r) in enumerate(systems):
            before = solver.iterations
            t0 = time.perf_counter()
            x = solve_correction_faces(g, C, r, solver=solver)
            times.append(time.perf_counter() - t0)
            its.append(solver.iterations - before)
            if k < len(direct):
                diff = max(diff, float(np.max(np.abs(x - direct[k])) / np.max(np.abs(direct[k]))))
        row[f"{method}_first_s"] = times[0]
        row[f"{method}_later_s"] = float(np.mean(times[1:]))
        row[f"{method}_later_iterations"] = float(np.mean(its[1:]))
        row[f"{method}_builds"] = solver.builds
        row[f"{method}_max_rel_diff"] = diff
    return row


def wax_steps(warm: int, steps: int, checkpoint: Path | None = None) -> dict:
    """The wax layer's fluid step with each option set of ``OPTIONS`` (see module), from the start or from
    the ``checkpoint.npz`` of the results folder ``checkpoint`` (a run of the case)."""
    import cdmelt.fullmodel.fluids.pressure as pressure
    import cdmelt.fullmodel.fluids.solver as solver_module
    from cdmelt.fullmodel.driver import FullRun
    from cdmelt.toolkit.scene import load_scene
    spent = {"pressure": 0.0, "fraction": 0.0}

    def timed(fn, key):
        def wrapper(*a, **kw):
            t0 = time.perf_counter()
            out = fn(*a, **kw)
            spent[key] += time.perf_counter() - t0
            return out
        return wrapper

    # the solver calls pressure.solve_correction_faces through the module and its own solve_volume_fraction
    pressure.solve_correction_faces = timed(pressure.solve_correction_faces, "pressure")
    solver_module.solve_volume_fraction = timed(solver_module.solve_volume_fraction, "fraction")
    rows, states = {}, {}
    for name, opts in OPTIONS.items():
        run = FullRun(load_scene(SCENE, overrides=opts))
        if checkpoint is not None:
            from cdmelt.fullmodel import driver, output
            driver._restore(run, *output.load_checkpoint(checkpoint))
        for _ in range(warm):
            run.step()
        before, its = dict(run.timers), 0
        spent.update(pressure=0.0, fraction=0.0)
        for _ in range(steps):
            run.step()
            its += run.last["outer_iterations"]
        rows[name] = {"fluid_s_per_step": (run.timers["fluid"] - before["fluid"]) / steps,
                      "pressure_solves_s_per_step": spent["pressure"] / steps,
                      "fraction_solves_s_per_step": spent["fraction"] / steps,
                      "outer_iterations_per_step": its / steps,
                      "time_s": float(run.s.state.time_s)}
        st = run.s.state
        states[name] = (st.p_Pa.copy(), [f.alpha.copy() for f in st.fields], [[v.copy() for v in f.vel_m_s] for f in st.fields])
    p0, a0, v0 = states["direct"]
    for name, (p, a, v) in states.items():
        rows[name]["max_abs_dp_Pa"] = float(np.max(np.abs(p - p0)))
        rows[name]["max_abs_dalpha_liquid"] = float(np.max(np.abs(a[1] - a0[1])))
        rows[name]["max_abs_du_m_s"] = float(max(np.max(np.abs(x - y)) for q in range(len(v)) for x, y in zip(v[q], v0[q])))
    return rows


def markdown(solves: list[dict], steps: dict[str, dict]) -> str:
    lines = ["| grid | fluid cells | direct [ms] | reused_lu first / later [ms] (CG its, builds) | amg first / later "
             "[ms] (CG its, builds) | max diff from direct (reused_lu, amg) |", "|---|---|---|---|---|---|"]
    for r in solves:
        lines.append(f"| {r['shape']} | {r['cells']} | {1e3 * r['direct_s']:.1f} | {1e3 * r['reused_lu_first_s']:.1f} / "
                     f"{1e3 * r['reused_lu_later_s']:.1f} ({r['reused_lu_later_iterations']:.1f}, {r['reused_lu_builds']}) | "
                     f"{1e3 * r['amg_first_s']:.1f} / {1e3 * r['amg_later_s']:.1f} ({r['amg_later_iterations']:.1f}, "
                     f"{r['amg_builds']}) | "
                     f"{r['reused_lu_max_rel_diff']:.1e}, {r['amg_max_rel_diff']:.1e} |")
    lines += ["", "| from | option | fluid step [s] | pressure solves [s/step] | fraction solves [s/step] | outer its/step | "
              "max dp [Pa] | max d alpha_liquid | max du [m/s] |", "|---|---|---|---|---|---|---|---|---|"]
    for start, rows in steps.items():
        for name, r in rows.items():
            lines.append(f"| {start} | {name} | {r['fluid_s_per_step']:.3f} | {r['pressure_solves_s_per_step']:.3f} | "
                         f"{r['fraction_solves_s_per_step']:.3f} | {r['outer_iterations_per_step']:.1f} | "
                         f"{r['max_abs_dp_Pa']:.1e} | {r['max_abs_dalpha_liquid']:.1e} | {r['max_abs_du_m_s']:.1e} |")
    return "\n".join(lines)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", nargs="+", default=["10x10x21", "31x31x21", "69x69x21"])
    ap.add_argument("--direct-max-cells", type=int, default=50000,
                    help="above this, one direct solve only (each takes seconds to minutes)")
    ap.add_argument("--warm", type=int, default=2)
    ap.add_argument("--steps", type=int, default=3)
    ap.add_argument("--no-wax", action="store_true", help="only the one-equation timings")
    ap.add_argument("--checkpoint", type=Path, action="append", default=[],
                    help="also time the wax steps from this results folder's checkpoint (a run of the case)")
    ap.add_argument("--out", type=Path, default=None)
    args = ap.parse_args(argv)
    import numba
    solves = []
    for s in args.sizes:
        shape = tuple(int(n) for n in s.split("x"))
        solves.append(one_equation(shape, SEQUENCE if np.prod(shape) <= args.direct_max_cells else 1))
        print(json.dumps(solves[-1]), flush=True)
    steps = {}
    if not args.no_wax:
        steps["start"] = wax_steps(args.warm, args.steps)
        for c in args.checkpoint:
            steps[str(c)] = wax_steps(args.warm, args.steps, c)
    result = {"solves": solves, "wax_steps": steps, "numba_threads": numba.get_num_threads(),
              "sequence": SEQUENCE, "drift": DRIFT}
    print(markdown(solves, steps))
    if args.out:
        args.out.write_text(json.dumps(result, indent=1))


if __name__ == "__main__":
    main()
