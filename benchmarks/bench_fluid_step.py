"""Speed of the fluid step, working tree against the committed version, on the floating ice bed.

One run of ``fullmodel.driver.run_scene`` on validation/cases/ice_bed_floating.toml (to ``--t-end``)
records the inputs of every ``--every``-th fluid step (state, couplings, dt). Each recorded step is
then advanced from copies of the same inputs by the working tree's `FluidSolver` ("new") and by
the one of ``git show HEAD:fullmodel/fluids`` (or ``--old-rev``) ("old", loaded as a package beside ``fullmodel.fluids``
with the same settings, inlets and closure, but the committed default tol), alternating which goes
first, ``--repeats`` times.
The machine is shared, so what counts is the ratio new/old of the summed step times measured
side by side; the raw times come with it. The two results of each step are compared too (largest
velocity, pressure and enthalpy difference relative to the field's range), and the outer iterations.
``--tol`` gives the new solver another convergence tolerance (``--tol 1e-9``: the code alone, at the old tol).

With ``--tol-study``, also the packed-bed mass history (1 s rows) of full runs to ``--t-end`` with
the working tree's solver at tol 1e-9, 1e-7 and 1e-6, and with the committed solver at its default:
the largest difference of each from the working tree at 1e-9, relative to the initial bed mass
(against the mesh error of 1.3-4.8 % in benchmarks/results/fullmodel_meshes.csv; the committed solver
at 1e-9 differs only by round-off, which the DEM's contacts amplify: the floor of such a difference),
the largest ledger closure errors and the fluid time of each run.

Usage::

    PYTHONPATH=. python benchmarks/bench_fluid_step.py [--t-end 60] [--every 10] [--repeats 2]
                                                                      [--tol T] [--tol-study] [--old-rev REV]

prints one JSON line (and, with --tol-study, writes benchmarks/results/fluid_tol_study.csv).
"""

from __future__ import annotations

import argparse
import copy
import csv
import dataclasses
import importlib
import json
import tempfile
import time
from pathlib import Path

import numpy as np

import cdmelt.fullmodel.fluids.solver as new_solver
from cdmelt.fullmodel.driver import run_scene
from cdmelt.toolkit.scene import load_scene
from revision import load_subpackage

ROOT = Path(__file__).resolve().parent.parent
RESULTS = Path(__file__).parent / "results"
BED = ROOT / "validation" / "cases" / "ice_bed_floating.toml"
OLD_PACKAGE = "cdmelt.fullmodel._fluids_head"
TOLS = (1e-9, 1e-7, 1e-6)


def load_committed_fluids(tmp: Path, rev: str = "HEAD"):
    """The fluids package of git ``rev``, importable as ``cdmelt.fullmodel._fluids_head``; returns its solver module."""
    load_subpackage(rev, "fullmodel/fluids/", OLD_PACKAGE.rsplit(".", 1)[1], tmp)
    return importlib.import_module(f"{OLD_PACKAGE}.solver")


def twin(solver, old_solver_module, **settings):
    """A solver of module ``old_solver_module`` with the settings (but for ``settings``), closure, pairs, inlets
    and outlets of ``solver``."""
    s = old_solver_module.SolverSettings(**{**dataclasses.asdict(solver.settings), **settings})
    return old_solver_module.FluidSolver(solver.grid, s, solver.closure, pairs=solver.pairs, inlets=solver.inlets,
                                         outlets=solver.outlets, particle_drag=solver.particle_drag)


def run_recorded(t_end_s: float, every: int, out_dir: Path):
    """Run the scene; return [(solver, state, couplings, dt)] of every ``every``-th fluid step."""
    recorded, plain = [], new_solver.FluidSolver.step

    def recording(self, state, couplings, dt):
        if state.step % every == 0:
            recorded.append((self, copy.deepcopy(state), copy.deepcopy(couplings), dt))
        return plain(self, state, couplings, dt)

    new_solver.FluidSolver.step = recording
    try:
        run_scene(load_scene(BED, [f"numerics.t_end_s={t_end_s}"]), out_dir, progress=False)
    finally:
        new_solver.FluidSolver.step = plain
    return recorded


def timed_step(solver, state, couplings, dt):
    state, couplings = copy.deepcopy(state), copy.deepcopy(couplings)
    t0 = time.perf_counter()
    report = solver.step(state, couplings, dt)
    return time.perf_counter() - t0, state, report


def relative_difference(a, b) -> float:
    a, b = np.asarray(a, float), np.asarray(b, float)
    scale = max(float(np.ptp(b)), float(np.max(np.abs(b))), 1e-300)
    return float(np.max(np.abs(a - b))) / scale


def compare_steps(recorded, old_module, repeats: int, tol: float | None, old_tol: float) -> dict:
    t_new = t_old = 0.0
    diff = {"velocity": 0.0, "pressure": 0.0, "enthalpy": 0.0}
    iters = {"new": 0, "old": 0}
    solver, state, couplings, dt = recorded[0]
    for s in (twin(solver, old_module, tol=old_tol), solver if tol is None else twin(solver, new_solver, tol=tol)):
        timed_step(s, state, couplings, dt)  # untimed: compiles the old package's numba kernels (a fresh folder)
    for rep in range(repeats):
        for k, (solver, state, couplings, dt) in enumerate(recorded):
            old = twin(solver, old_module, tol=old_tol)
            new = solver if tol is None else twin(solver, new_solver, tol=tol)
            pair = [("new", new), ("old", old)] if (rep + k) % 2 == 0 else [("old", old), ("new", new)]
            out = {}
            for name, s in pair:
                out[name] = timed_step(s, state, couplings, dt)
            t_new += out["new"][0]
            t_old += out["old"][0]
            if rep == 0:
                (_, sn, rn), (_, so, ro) = out["new"], out["old"]
                iters["new"] += rn.outer_iterations
                iters["old"] += ro.outer_iterations
                for fn, fo in zip(sn.fields, so.fields):
                    for vn, vo in zip(fn.vel_m_s, fo.vel_m_s):
                        diff["velocity"] = max(diff["velocity"], relative_difference(vn, vo))
                    diff["enthalpy"] = max(diff["enthalpy"], relative_difference(fn.h_J_kg, fo.h_J_kg))
                diff["pressure"] = max(diff["pressure"], relative_difference(sn.p_Pa, so.p_Pa))
    return {"ratio_new_over_old": t_new / t_old, "new_s": t_new, "old_s": t_old, "steps_timed": len(recorded),
            "repeats": repeats, "outer_iterations": iters, "max_relative_difference_new_vs_old": diff}


def bed_mass_history(out_dir: Path) -> np.ndarray:
    """Rows of (t, bed mass, ledger mass error, ledger energy error, fluid wall time) of a run's time series."""
    with open(out_dir / "timeseries.csv") as fh:
        rows = list(csv.DictReader(fh))
    keys = ("t_s", "solid_mass_kg", "ledger_mass_rel_error", "ledger_energy_rel_error", "wall_fluid_s")
    return np.array([[float(r[k]) for k in keys] for r in rows])


def run_with(make_solver, t_end_s: float, out_dir: Path) -> np.ndarray:
    """Bed mass history of a run whose fluid steps go to ``make_solver(solver)`` (built once)."""
    plain, twins = new_solver.FluidSolver.step, {}

    def delegated(self, state, couplings, dt):
        if id(self) not in twins:
            twins[id(self)] = make_solver(self)
        solver = twins[id(self)]
        step = plain if isinstance(solver, new_solver.FluidSolver) else type(solver).step
        return step(solver, state, couplings, dt)

    new_solver.FluidSolver.step = delegated
    try:
        t0 = time.perf_counter()
        run_scene(load_scene(BED, [f"numerics.t_end_s={t_end_s}"]), out_dir, progress=False)
        wall = time.perf_counter() - t0
    finally:
        new_solver.FluidSolver.step = plain
    return bed_mass_history(out_dir), wall


def tol_study(old_module, t_end_s: float, tmp: Path) -> list[dict]:
    def current(tol):
        return lambda s: new_solver.FluidSolver(s.grid, dataclasses.replace(s.settings, tol=tol), s.closure,
                                                pairs=s.pairs, inlets=s.inlets, outlets=s.outlets,
                                                particle_drag=s.particle_drag)

    old_tol = old_module.SolverSettings().tol
    variants = ([(f"new tol {tol:g}", current(tol)) for tol in TOLS]
                + [(f"old tol {old_tol:g}", lambda s: twin(s, old_module, tol=old_tol))])
    runs = {name: run_with(make, t_end_s, tmp / f"run{k}") for k, (name, make) in enumerate(variants)}
    ref = runs[variants[0][0]][0]
    rows = []
    for name, (hist, wall) in runs.items():
        n = min(len(hist), len(ref))
        rows.append({"variant": name, "wall_s": wall, "bed_mass_final_kg": hist[n - 1, 1],
                     "max_abs_diff_kg": float(np.max(np.abs(hist[:n, 1] - ref[:n, 1]))),
                     "max_diff_rel_initial": float(np.max(np.abs(hist[:n, 1] - ref[:n, 1]))) / ref[0, 1],
                     "ledger_mass_max_rel": float(np.max(np.abs(hist[:, 2]))),
                     "ledger_energy_max_rel": float(np.max(np.abs(hist[:, 3]))), "fluid_wall_s": hist[-1, 4]})
    with open(RESULTS / "fluid_tol_study.csv", "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    return rows


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--t-end", type=float, default=60.0)
    ap.add_argument("--every", type=int, default=10, help="time every n-th fluid step")
    ap.add_argument("--repeats", type=int, default=2)
    ap.add_argument("--tol", type=float, default=None, help="tol of the new solver (default: the scene's)")
    ap.add_argument("--tol-study", action="store_true")
    ap.add_argument("--old-rev", default="HEAD", help="git revision of the old fluids package")
    args = ap.parse_args(argv)
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        old_module = load_committed_fluids(tmp, args.old_rev)
        recorded = run_recorded(args.t_end, args.every, tmp / "record")
        out = {"case": "ice_bed_floating", "t_end_s": args.t_end, "every": args.every, "old_rev": args.old_rev,
               "new_tol": args.tol or recorded[0][0].settings.tol, "old_tol": old_module.SolverSettings().tol,
               **compare_steps(recorded, old_module, args.repeats, args.tol, old_module.SolverSettings().tol),
               "command": "PYTHONPATH=. python benchmarks/bench_fluid_step.py "
                          f"--t-end {args.t_end:g} --every {args.every} --repeats {args.repeats}"
                          + (f" --tol {args.tol:g}" if args.tol else "") + f" --old-rev {args.old_rev}"
                          + (" --tol-study" if args.tol_study else "")}
        if args.tol_study:
            out["tol_study"] = tol_study(old_module, args.t_end, tmp)
    print(json.dumps(out))
    return out


if __name__ == "__main__":
    main()
