"""Wall time of the full CFD-DEM model on the floating ice bed of thesis §4.3.1 (target: 60 s
simulated in under one minute of wall time on two cores), with the split fluid / DEM / coupling / melt.

The run is ``fullmodel.driver.run_scene`` on validation/cases/ice_bed_floating.toml (231 spheres,
0.1 m/s, 303.15 K; CFD 0.1 s, DEM 1 ms, EL 36.2 mm, Gaussian kernel) to t = 60 s, with the settled
packing taken from the cache (the settling, done once per scene, is timed apart) and a warm-up
run of 1 s first so numba's compiled kernels are loaded. Outputs (CSV row, ParaView frames,
checkpoint) stay on at the scene's 1 s interval; their time is its own column.

With ``--meshes``, also accuracy against wall time on three meshes (EL 50, 36.2 and 25 mm) against
the finest (EL 18.1 mm, the mesh that went unstable in the thesis, §4.3.2): packed-bed mass at
``--mesh-t-end`` (30 s) relative to the initial mass, each run's wall time; chart and table.

Usage::

    PYTHONPATH=. python benchmarks/bench_fullmodel.py [--threads N] [--t-end 60] [--meshes]

writes benchmarks/results/fullmodel_bench.json (and fullmodel_meshes.csv / .png) and prints it.
"""

from __future__ import annotations

import argparse
import json
import platform
import tempfile
import time
from pathlib import Path

import numba

from cdmelt.fullmodel.driver import run_scene
from cdmelt.fullmodel.setup import build_setup
from cdmelt.toolkit.scene import load_scene

ROOT = Path(__file__).resolve().parent.parent
RESULTS = Path(__file__).parent / "results"
BED = ROOT / "validation" / "cases" / "ice_bed_floating.toml"


MESHES_M = (0.05, 0.0362, 0.025)
FINEST_M = 0.0181


def mesh_study(t_end_s: float) -> list[dict]:
    """Packed-bed mass at t_end on each mesh and the finest, with wall times."""
    import csv

    from cdmelt.validation.plotting import figure, save

    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for cell in (FINEST_M,) + MESHES_M:
            scene = load_scene(BED, [f"numerics.t_end_s={t_end_s}", f"grid.cell_size_m={cell}"])
            t0 = time.perf_counter()
            summary = run_scene(scene, Path(tmp) / f"m{cell}", progress=False)
            rows.append({"cell_size_m": cell, "cells": "x".join(map(str, summary["grid"]["shape"])),
                         "wall_s": time.perf_counter() - t0,
                         "mass_kg": summary["metrics"]["packed_bed_mass_final_kg"],
                         "initial_kg": summary["metrics"]["packed_bed_mass_initial_kg"]})
            print(rows[-1], flush=True)
    ref = rows[0]["mass_kg"]
    for r in rows:
        r["error_rel_initial"] = abs(r["mass_kg"] - ref) / r["initial_kg"]
    with open(RESULTS / "fullmodel_meshes.csv", "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    fig, ax = figure()
    for r in rows[1:]:
        ax.loglog(r["wall_s"], max(r["error_rel_initial"], 1e-6), "o")
        ax.annotate(f"EL {1e3 * r['cell_size_m']:.1f} mm", (r["wall_s"], max(r["error_rel_initial"], 1e-6)))
    ax.set(xlabel=f"wall time of {t_end_s:g} s simulated [s]",
           ylabel=f"|bed mass - EL {1e3 * FINEST_M:.1f} mm| / initial at {t_end_s:g} s",
           title="Floating ice bed: accuracy against wall time")
    save(fig, RESULTS, "fullmodel_meshes.png")
    return rows


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--threads", type=int, default=numba.config.NUMBA_NUM_THREADS)
    ap.add_argument("--t-end", type=float, default=60.0)
    ap.add_argument("--meshes", action="store_true", help="also the accuracy / wall-time study on three meshes")
    ap.add_argument("--mesh-t-end", type=float, default=30.0)
    args = ap.parse_args(argv)
    numba.set_num_threads(args.threads)
    t0 = time.perf_counter()
    setup = build_setup(load_scene(BED))
    packing_s = time.perf_counter() - t0
    with tempfile.TemporaryDirectory() as tmp:
        run_scene(load_scene(BED, ["numerics.t_end_s=1.0"]), Path(tmp) / "warm", progress=False)
        t0 = time.perf_counter()
        summary = run_scene(load_scene(BED, [f"numerics.t_end_s={args.t_end}"]), Path(tmp) / "run",
                            progress=False)
        wall = time.perf_counter() - t0
    timers = summary["timers_s"]
    out = {"simulated_s": summary["sim_time_s"], "wall_s": wall, "target_wall_s_for_60s": 60.0,
           "split_s": timers, "split_fraction": {k: v / wall for k, v in timers.items()},
           "setup_and_rest_s": wall - sum(timers.values()),
           "fluid_steps": summary["ledger"]["steps"], "particles_final": summary["metrics"]["particles_final"],
           "packed_bed_mass_final_kg": summary["metrics"]["packed_bed_mass_final_kg"],
           "grid": summary["grid"], "dem_substeps": summary["dem_substeps"],
           "packing_s": packing_s, "packing_reused": setup.packing_info.get("reused", False),
           "ledger_max_relative_error": summary["ledger"]["max_relative_error"],
           "threads": args.threads, "machine": f"{platform.processor() or platform.machine()}, "
                                               f"{numba.config.NUMBA_NUM_THREADS} cores visible to numba",
           "command": "PYTHONPATH=. python benchmarks/bench_fullmodel.py "
                      f"--threads {args.threads} --t-end {args.t_end:g}"}
    RESULTS.mkdir(exist_ok=True)
    if args.meshes:
        out["meshes"] = mesh_study(args.mesh_t_end)
    (RESULTS / "fullmodel_bench.json").write_text(json.dumps(out, indent=1))
    print(json.dumps(out, indent=1))
    return out


if __name__ == "__main__":
    main()
