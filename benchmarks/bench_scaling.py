"""How the full model's cost grows with the bed: the wax layer tiled to 3 000, 30 000 and 300 000 parcels.

The bed: the wax layer's poured and compacted S3 packing (validation/cases/wax_bed_full.toml, the packing
the case itself caches), cropped to the square of side ``TILE_M`` inside its cylinder (only parcels wholly
inside), and laid side by side kx x ky times in a box of kx TILE_M x ky TILE_M x 0.63 m with plane walls.
Tiles touch along flat seams where no parcel overlaps another; parcels at a seam lost the wall that held them
and settle a little at the start (with the case's 0.1 s windows the first fluid step runs its whole DEM). The
fluid grid keeps the case's 0.03 m cells, so cells grow with the parcels (7 kx x 7 ky x 21 cells, 0.68 cells
per parcel, against the case's 1680 for 3011). Each size runs in its own process (its peak memory is
its own), on 1 and on 2 numba threads:

- DEM: seconds per DEM step of the bed at rest (``--dem-steps`` steps after a warm-up), and of the pair-force
  kernel alone; its bytes per step counted as a lower bound (each pair's indices, history and force slots, and
  each particle's state read once) give an achieved bandwidth;
- full model: ``--fluid-steps`` fluid steps of the case (1 s each, three fluids, with a DEM window of
  ``WINDOW_S`` per step instead of the case's 0.1 s) after one warm-up step, split by the driver's timers
  into fluid, DEM, coupling and melting, with the fluid's outer iterations;
- the pressure correction alone: one solve of its system on the grid (`fluids.pressure.solve_correction_faces`,
  the case's linear solver), timed; its matrix's coefficients, unknown and right-hand side counted as the least
  bytes a solve moves give an achieved bandwidth the same way;
- memory: the process's peak resident set, per parcel and per cell.

A STREAM-like copy (numpy, and a numba parallel loop on 1 and 2 threads) in the parent measures the machine's
memory bandwidth in the same run. Written: OUT/scaling.csv, OUT/scaling.md (with the fitted exponents of
cost against size), OUT/scaling.png; OUT/scaling.jsonl keeps each measured (tiles, threads) row, and a
rerun with the same OUT measures only the rows it lacks (the STREAM copy is measured again each run, into
OUT/stream.json, and with every row it measures); ``--report-only`` rewrites the tables and chart from
OUT/scaling.jsonl.

Usage::

    python benchmarks/bench_scaling.py OUT [--tiles 1x2 4x4 13x12] [--threads 1 2] [--dem-steps 200]
                                           [--fluid-steps 2] [--fluid-max-cells 200000]
"""

from __future__ import annotations

import argparse
import csv
import json
import math
import os
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
SCENE = ROOT / "validation" / "cases" / "wax_bed_full.toml"
TILE_M = 0.21          # square inside the 0.3 m cylinder, 7 cells of 0.03 m
HEIGHT_M = 0.63
STREAM_BYTES = 256 * 2**20
#: DEM time per fluid step in the full steps timed here (10 DEM steps; the bed counts as resting whatever moves):
#: the DEM's own cost is timed per DEM step, and the case's windows (0.1 s, longer while the bed moves) would
#: make the fluid steps of 300 000 parcels cost minutes of DEM each
WINDOW_S = 0.001


def base_packing():
    """The wax case's layered packing (poured once per machine and cached by the case) and its layer per pid."""
    from cdmelt.fullmodel.setup import PACKING_CACHE, box_of, layered_packing
    from cdmelt.toolkit.scene import load_scene
    scene = load_scene(SCENE)
    lo, size = box_of(scene)
    hi = tuple(a + b for a, b in zip(lo, size))
    p, info, layer_of_pid = layered_packing(scene, lo, hi, cache=PACKING_CACHE, log=print)
    return scene, p, layer_of_pid


#: fluid linear solvers of the scaling runs: the case's own, or those whose cost grows linearly with the cells
#: (multigrid-preconditioned CG for the pressure, Jacobi-preconditioned BiCGSTAB for the fractions and the
#: momentum)
SOLVER_SETS = {
    "case": [],
    "scalable": ["numerics.fluid_pressure_solver=amg", "numerics.fluid_fraction_solver=jacobi",
                 "numerics.fluid_momentum_solver=scaled_bicgstab", "numerics.fluid_energy_solver=scaled_bicgstab"],
}


def tiled_scene_and_packing(kx: int, ky: int, cache: Path, solvers: str = "case"):
    """The tiled scene and its packing, written to ``cache`` under the key the full model looks it up by;
    ``solvers`` names the fluid's linear solvers (`SOLVER_SETS`)."""
    from dataclasses import replace

    from cdmelt.fullmodel.dem.packing import save_packing
    from cdmelt.fullmodel.dem.particles import Particles
    from cdmelt.fullmodel.setup import packing_key
    from cdmelt.toolkit.scene import load_scene
    scene0, p0, layer0 = base_packing()
    half = 0.5 * TILE_M
    inside = np.all(np.abs(p0.x[:, :2]) <= half - p0.radius_m[:, None], axis=1)
    keep = np.flatnonzero(inside)
    p = Particles()
    layers = []
    for i in range(kx):
        for j in range(ky):
            shift = np.array([(i + 0.5) * TILE_M, (j + 0.5) * TILE_M, 0.0])
            for k in np.unique(p0.cls[keep]):
                sel = keep[p0.cls[keep] == k]
                p.add(p0.x[sel] + shift, p0.d_m[sel], p0.rho[sel], int(k), n_p=p0.n_p[sel], T_K=p0.T_K[sel])
                layers.append(layer0[p0.pid[sel]])
    counts = [int(np.count_nonzero(p.cls == k)) for k in range(len(scene0.solids))]
    scene = load_scene(SCENE, overrides=["geometry.shape=box",
                                         f"geometry.size_m=[{kx * TILE_M:.6f},{ky * TILE_M:.6f},{HEIGHT_M}]",
                                         f"dem.quasi_static_window_s={WINDOW_S}", "dem.rest_displacement_m=1.0"]
                       + SOLVER_SETS[solvers])
    scene = replace(scene, solids=tuple(replace(s, count=c) for s, c in zip(scene.solids, counts)))
    key = packing_key(scene, 0) + f"-layered-{scene.bed.packing_time_s:g}"
    cache.mkdir(parents=True, exist_ok=True)
    meta = {"key": key, "seed": 0, "layered": True, "tiles": [kx, ky], "floating": False,
            "top_m": float(np.max(p.x[:, 2] + p.radius_m)), "bottom_m": float(np.min(p.x[:, 2] - p.radius_m))}
    save_packing(cache / f"packing_{key}.npz", p, meta, layer_of_pid=np.concatenate(layers))
    return scene


def pair_kernel_bytes(n_particles: int, n_pairs: int) -> int:
    """Least bytes the pair-force kernel moves in a step: per pair its two indices (int64), its tangential
    history read and written and its force and torque slots written (3 float64 each); per particle its
    position, velocity, angular velocity, radius (float64) and class (int64) read once."""
    return n_pairs * (2 * 8 + 2 * 24 + 2 * 24) + n_particles * (10 * 8 + 8)


def matrix_bytes(n_cells: int) -> int:
    """Least bytes a solve of a 7-point stencil system moves: its 7 coefficients, unknown and right-hand side."""
    return n_cells * 9 * 8


def pressure_solve_s(setup, repeats: int = 3) -> float:
    """Mean seconds of one pressure-correction solve on the setup's grid, with its solver's pressure method
    (`sequence_solve.SequenceSolver`; a fresh one per solve, so that each builds its factors or hierarchy the
    way a step's first system does)."""
    from cdmelt.fullmodel.fluids.pressure import solve_correction_faces
    from cdmelt.fullmodel.fluids.sequence_solve import SequenceSolver
    g, settings = setup.grid, setup.solver.settings
    C = [np.full(tuple(n + (a == d) for d, n in enumerate(g.shape)), 1e-6) for a in range(3)]
    residual = np.where(g.fluid, np.random.default_rng(1).standard_normal(g.shape) * 1e-6, 0.0)

    def once():
        solver = (None if settings.pressure_method == "direct" else
                  SequenceSolver(settings.pressure_method, symmetric=True, what="pressure correction"))
        solve_correction_faces(g, C, residual, method=settings.method, solver=solver)

    once()
    t0 = time.perf_counter()
    for _ in range(repeats):
        once()
    return (time.perf_counter() - t0) / repeats


def child(kx: int, ky: int, threads: int, dem_steps: int, fluid_steps: int, fluid_max_cells: int,
          solvers: str = "case") -> dict:
    import numba
    numba.set_num_threads(threads)
    from cdmelt.fullmodel.dem.engine import _pair_forces
    from cdmelt.fullmodel.driver import FullRun
    with tempfile.TemporaryDirectory() as tmp:
        scene = tiled_scene_and_packing(kx, ky, Path(tmp), solvers)
        t0 = time.perf_counter()
        run = FullRun(scene, packing_cache=Path(tmp))
        setup_s = time.perf_counter() - t0
    s = run.s
    n, cells = len(run.particles), int(np.count_nonzero(s.grid.fluid))
    out = {"tiles": f"{kx}x{ky}", "threads": threads, "solvers": solvers, "parcels": n, "cells": cells,
           "setup_s": setup_s}
    engine = s.engine
    engine.run(20)
    t0 = time.perf_counter()
    engine.run(dem_steps)
    out["dem_s_per_step"] = (time.perf_counter() - t0) / dem_steps
    args = engine._kernel_args()
    chunks = engine._chunks()
    _pair_forces(chunks, args[0], args[1], args[4])
    reps = max(5, dem_steps // 4)
    t0 = time.perf_counter()
    for _ in range(reps):
        _pair_forces(chunks, args[0], args[1], args[4])
    out["pair_kernel_s"] = (time.perf_counter() - t0) / reps
    out["pairs"] = int(len(engine.pair_i))
    out["pair_kernel_GB_s"] = pair_kernel_bytes(n, out["pairs"]) / out["pair_kernel_s"] / 1e9
    out["pressure_solve_s"] = pressure_solve_s(s)
    out["pressure_solve_GB_s"] = matrix_bytes(cells) / out["pressure_solve_s"] / 1e9
    if cells <= fluid_max_cells:
        run.step()
        before = dict(run.timers)
        dem_before, iters = run.dem_steps["run"], 0
        t0 = time.perf_counter()
        for _ in range(fluid_steps):
            run.step()
            iters += run.last["outer_iterations"]
        out["full_step_s"] = (time.perf_counter() - t0) / fluid_steps
        for part in ("fluid", "dem", "coupling", "melt"):
            out[f"{part}_s_per_fluid_step"] = (run.timers[part] - before[part]) / fluid_steps
        out["dem_steps_per_fluid_step"] = (run.dem_steps["run"] - dem_before) / fluid_steps
        out["outer_iterations_per_step"] = iters / fluid_steps
        out["fluid_s_per_cell_step"] = out["fluid_s_per_fluid_step"] / cells
    else:
        out["fluid_skipped"] = f"{cells} cells > --fluid-max-cells {fluid_max_cells}"
    out["dem_s_per_particle_step"] = out["dem_s_per_step"] / n
    out["peak_rss_MB"] = peak_rss_MB()
    out["rss_per_parcel_kB"] = out["peak_rss_MB"] * 1024.0 / n
    out["matrix_bytes_per_solve"] = matrix_bytes(cells)
    return out


def peak_rss_MB() -> float:
    """This process's peak resident set (VmHWM; getrusage's maxrss would keep the parent's across fork and exec)."""
    for line in Path("/proc/self/status").read_text().splitlines():
        if line.startswith("VmHWM:"):
            return float(line.split()[1]) / 1024.0
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


def stream_copy_GB_s(threads: int) -> dict:
    """Best of 5 copies of a 256 MiB float64 array (read + write counted): numpy, and a numba prange loop."""
    import numba

    @numba.njit(parallel=True, cache=False)
    def copy_nb(dst, src):
        for i in numba.prange(src.shape[0]):
            dst[i] = src[i]

    numba.set_num_threads(threads)
    a = np.random.default_rng(0).random(STREAM_BYTES // 8)
    b = np.empty_like(a)
    copy_nb(b, a)
    best = {"numpy": math.inf, "numba": math.inf}
    for _ in range(5):
        t0 = time.perf_counter()
        np.copyto(b, a)
        best["numpy"] = min(best["numpy"], time.perf_counter() - t0)
        t0 = time.perf_counter()
        copy_nb(b, a)
        best["numba"] = min(best["numba"], time.perf_counter() - t0)
    return {k: 2 * STREAM_BYTES / v / 1e9 for k, v in best.items()}


def fitted_exponent(sizes, costs) -> float:
    """Slope of log(cost) against log(size): 1 is linear."""
    x, y = np.log(np.asarray(sizes, float)), np.log(np.asarray(costs, float))
    return float(np.polyfit(x, y, 1)[0]) if len(x) > 1 else math.nan


def write_outputs(out: Path, rows: list[dict]):
    keys = sorted({k for r in rows for k in r}, key=lambda k: (k not in ("tiles", "threads", "parcels", "cells"), k))
    with open(out / "scaling.csv", "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=keys)
        w.writeheader()
        w.writerows(rows)
    lines = ["# Cost against bed size: the wax layer tiled (benchmarks/bench_scaling.py)", "",
             "Commands that measured the rows: " + "; ".join(f"`{c}`" for c in dict.fromkeys(r["command"] for r in rows))
             + " (each row's process time in scaling.csv, process_wall_s, where recorded). "
             "Machine: 2 cores; the figures depend on load.", "",
             "STREAM-like copy of 256 MiB [GB/s, read + write], measured at the start of the run that measured the "
             "rows (a row without one: not recorded):", ""]
    for command in dict.fromkeys(r["command"] for r in rows):
        measured = next((r["stream_GB_s"] for r in rows if r["command"] == command and "stream_GB_s" in r), None)
        lines.append(f"- `{command}`: " + ("not recorded" if measured is None else ", ".join(
            f"{t} thread{'s' if int(t) > 1 else ''}: numpy {v['numpy']:.2f}, numba {v['numba']:.2f}"
            for t, v in measured.items())))
    lines += ["",
             "Fluid linear solvers (`solvers`): " + "; ".join(f"{k}: {', '.join(v) or 'the case scene as committed'}"
                                                              for k, v in SOLVER_SETS.items()), "",
             "| solvers | tiles | threads | parcels | cells | DEM step [ms] | DEM per parcel-step [us] | "
             "pair kernel [ms] | pair kernel [GB/s] | pressure solve [s] | pressure solve [GB/s] | fluid step [s] | "
             "outer it. | DEM per fluid step [s] | coupling [s] | peak RSS [MB] | RSS per parcel [kB] |",
             "|" + "---|" * 17]
    rows = sorted(rows, key=lambda r: (r.get("solvers", "case"), r["parcels"], r["threads"]))
    for r in rows:
        lines.append(
            f"| {r.get('solvers', 'case')} | {r['tiles']} | {r['threads']} | {r['parcels']} | {r['cells']} | "
            f"{1e3 * r['dem_s_per_step']:.2f} | "
            f"{1e6 * r['dem_s_per_particle_step']:.3f} | {1e3 * r['pair_kernel_s']:.2f} | {r['pair_kernel_GB_s']:.2f} | "
            f"{r.get('pressure_solve_s', math.nan):.4f} | {r.get('pressure_solve_GB_s', math.nan):.2g} | "
            f"{r.get('fluid_s_per_fluid_step', math.nan):.3f} | {r.get('outer_iterations_per_step', math.nan):.1f} | "
            f"{r.get('dem_s_per_fluid_step', math.nan):.2f} | {r.get('coupling_s_per_fluid_step', math.nan):.3f} | "
            f"{r['peak_rss_MB']:.0f} | {r['rss_per_parcel_kB']:.1f} |")
    lines += ["", "Fitted exponents of cost against size (1 = linear):", ""]
    for solvers, t in sorted({(r.get("solvers", "case"), r["threads"]) for r in rows}):
        sel = [r for r in rows if r["threads"] == t and r.get("solvers", "case") == solvers]
        fl = [r for r in sel if "fluid_s_per_fluid_step" in r]
        lines.append(f"- {solvers} solvers, {t} thread(s): DEM step against parcels "
                     f"{fitted_exponent([r['parcels'] for r in sel], [r['dem_s_per_step'] for r in sel]):.3f}; "
                     f"fluid step against cells "
                     f"{fitted_exponent([r['cells'] for r in fl], [r['fluid_s_per_fluid_step'] for r in fl]):.3f}; "
                     f"pressure solve against cells "
                     f"{fitted_exponent([r['cells'] for r in sel], [r['pressure_solve_s'] for r in sel]):.3f}; "
                     f"coupling against parcels "
                     f"{fitted_exponent([r['parcels'] for r in fl], [r['coupling_s_per_fluid_step'] for r in fl]):.3f}")
    skipped = [r for r in rows if "fluid_skipped" in r]
    for r in skipped:
        lines.append(f"- {r.get('solvers', 'case')} solvers, {r['tiles']}, {r['threads']} thread(s): fluid step not "
                     f"run ({r['fluid_skipped']})")
    (out / "scaling.md").write_text("\n".join(lines) + "\n")
    _chart(out, rows)


def _chart(out: Path, rows: list[dict]):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(1, 2, figsize=(11, 4.5))
    colours = {"case": "tab:blue", "scalable": "tab:orange"}
    for solvers in SOLVER_SETS:
        for t, mark in ((1, "o-"), (2, "s--")):
            sel = [r for r in rows if r["threads"] == t and r.get("solvers", "case") == solvers]
            if not sel:
                continue
            c = colours[solvers]
            ax[0].loglog([r["parcels"] for r in sel], [r["dem_s_per_step"] for r in sel], mark, color=c,
                         label=f"DEM step, {solvers} run, {t} thr")
            fl = [r for r in sel if "fluid_s_per_fluid_step" in r]
            ax[1].loglog([r["cells"] for r in fl], [r["fluid_s_per_fluid_step"] for r in fl], mark, color=c,
                         label=f"fluid step, {solvers} solvers, {t} thr")
            ax[1].loglog([r["cells"] for r in sel], [r["pressure_solve_s"] for r in sel], mark, color=c, alpha=0.4,
                         label=f"one pressure solve, {solvers}, {t} thr")
    for a, xl, key in ((ax[0], "parcels", "parcels"), (ax[1], "fluid cells", "cells")):
        sizes = np.array([min(r[key] for r in rows), max(r[key] for r in rows)], float)
        lo = a.get_ylim()[0]
        a.loglog(sizes, 3 * lo * sizes / sizes[0], "k:", lw=1, label="slope 1 (linear)")
        a.set_xlabel(xl)
        a.set_ylabel("seconds per step")
        a.grid(True, which="both", alpha=0.3)
        a.legend(fontsize=7)
    fig.suptitle("wax layer tiled: cost per step against size")
    fig.tight_layout()
    fig.savefig(out / "scaling.png", dpi=120)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("out", type=Path)
    ap.add_argument("--tiles", nargs="+", default=["1x2", "4x4", "13x12"])
    ap.add_argument("--threads", type=int, nargs="+", default=[1, 2])
    ap.add_argument("--dem-steps", type=int, default=200)
    ap.add_argument("--fluid-steps", type=int, default=2)
    ap.add_argument("--fluid-max-cells", type=int, default=200000)
    ap.add_argument("--solvers", choices=tuple(SOLVER_SETS), default="case",
                    help="the fluid's linear solvers: the case's own or the scalable set (SOLVER_SETS)")
    ap.add_argument("--report-only", action="store_true",
                    help="rewrite scaling.md/.csv/.png from OUT/scaling.jsonl and OUT/stream.json, measuring nothing")
    ap.add_argument("--child", nargs=2, metavar=("TILES", "THREADS"), help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args.child:
        kx, ky = (int(v) for v in args.child[0].split("x"))
        print(json.dumps(child(kx, ky, int(args.child[1]), args.dem_steps, args.fluid_steps, args.fluid_max_cells,
                               args.solvers)))
        return
    args.out.mkdir(parents=True, exist_ok=True)
    done_path = args.out / "scaling.jsonl"   # one line per measured size and thread count; kept across runs
    rows = [json.loads(line) for line in done_path.read_text().splitlines()] if done_path.exists() else []
    stream_path = args.out / "stream.json"
    if args.report_only:
        write_outputs(args.out, rows)
        return
    stream = {t: stream_copy_GB_s(t) for t in args.threads}
    stream_path.write_text(json.dumps(stream))
    for tiles in args.tiles:
        for t in args.threads:
            if any(r["tiles"] == tiles and r["threads"] == t and r.get("solvers", "case") == args.solvers
                   for r in rows):
                continue
            cmd = [sys.executable, __file__, str(args.out), "--child", tiles, str(t), "--dem-steps", str(args.dem_steps),
                   "--fluid-steps", str(args.fluid_steps), "--fluid-max-cells", str(args.fluid_max_cells),
                   "--solvers", args.solvers]
            t0 = time.perf_counter()
            res = subprocess.run(cmd, capture_output=True, text=True, env={**os.environ, "NUMBA_NUM_THREADS": "2"})
            if res.returncode != 0:
                print(f"{tiles} on {t} thread(s) failed:\n{res.stderr[-2000:]}", file=sys.stderr)
                continue
            row = {**json.loads(res.stdout.strip().splitlines()[-1]), "process_wall_s": time.perf_counter() - t0,
                   "command": "python benchmarks/bench_scaling.py " + " ".join(sys.argv[1:]), "stream_GB_s": stream}
            print(json.dumps(row), flush=True)
            rows.append(row)
            with open(done_path, "a") as f:
                f.write(json.dumps(row) + "\n")
    write_outputs(args.out, rows)
    print((args.out / "scaling.md").read_text())


if __name__ == "__main__":
    main()
