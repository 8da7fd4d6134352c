"""Full against reduced: the full model's one-cell column on the 1D gasifier's steady bed.

The 1D gasifier (`reduced.gasifier1d`) of ``validation/cases/gasifier.toml`` on a cylindrical shaft
(``--diameter``, both ends; the column stands for one cross-section) is marched to its steady state;
its layers and gas become a one-cell-wide column of the full model (`fullmodel.gasifier.from_reduced`:
the solids held in place, the same tuyere flows, wall loss, radiation and particle laws), which is then
run for ``--t-end`` seconds at fluid step ``--dt``. Printed and written: the gas temperature per cell
of both, the exit gas (temperature, mole fractions) of both, the gas temperature at the main tuyeres,
the ledger's worst closure, and the time series of a few cells' gas temperature
(benchmarks/results/gasifier_full_vs_1d.csv, .md). The solids do not move in the full column, so the
bed height is the 1D's by construction; the slag tap is not compared (the held bed's melt starts from
no hold-up).

Usage::

    python benchmarks/gasifier_full_vs_1d.py [--dt 0.01] [--t-end 20] [--diameter 1.0]
"""
from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np

from cdmelt.fullmodel.gasifier.bed import ReactingBed
from cdmelt.fullmodel.gasifier.from_reduced import column_from_shaft
from cdmelt.fullmodel.gasifier.run import exit_gas
from cdmelt.reduced.gasifier1d.params import params_from_scene
from cdmelt.reduced.gasifier1d.run import run_steady
from cdmelt.toolkit.gasmix import SPECIES
from cdmelt.toolkit.scene import load_scene

ROOT = Path(__file__).resolve().parents[1]
RESULTS = ROOT / "benchmarks" / "results"
WATCH = (0, 1, 2, 3, 10, -1)


def steady_1d_shaft(diameter_m: float):
    """The 1D gasifier of ``gasifier.toml`` on a cylinder of ``diameter_m`` marched to its steady state:
    (shaft, `SteadyState`, wall time [s])."""
    t0 = time.perf_counter()
    prm = params_from_scene(load_scene(ROOT / "validation" / "cases" / "gasifier.toml"),
                            bottom_diameter_m=diameter_m, top_diameter_m=diameter_m)
    reduced, steady = run_steady(prm)
    return reduced.shaft, steady, time.perf_counter() - t0


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--dt", type=float, default=0.01, help="fluid step of the full column [s]")
    ap.add_argument("--t-end", type=float, default=20.0, help="simulated time of the full column [s]")
    ap.add_argument("--diameter", type=float, default=1.0, help="shaft diameter, bottom and top [m]")
    ap.add_argument("--out", type=Path, default=RESULTS / "gasifier_full_vs_1d")
    args = ap.parse_args(argv)
    sh, steady, wall_1d = steady_1d_shaft(args.diameter)
    parts, info = column_from_shaft(sh, dt_s=args.dt)
    bed = ReactingBed(parts)
    n_steps = int(round(args.t_end / args.dt))
    every = max(1, int(round(0.5 / args.dt)))
    rows = []
    t1 = time.perf_counter()
    for k in range(n_steps):
        bed.step()
        if (k + 1) % every == 0:
            T = parts.state.fields[0].T_K.ravel()
            rows.append([parts.state.time_s] + [float(T[i]) for i in WATCH])
    wall_full = time.perf_counter() - t1
    T_full = parts.state.fields[0].T_K.ravel()
    T_exit_full, X_exit_full = exit_gas(bed)
    X_exit_1d = sh.gas.X_out[-1] / sh.gas.X_out[-1].sum()
    result = {
        "shaft_diameter_m": args.diameter, "dt_s": args.dt, "t_end_s": args.t_end,
        "reduced_steady_converged": bool(steady.converged), "reduced_wall_s": wall_1d, "full_wall_s": wall_full,
        "full_parcels": info["parcels"], "bed_mass_kg": info["bed_mass_kg"], "left_out_mass_kg": info["left_out_mass_kg"],
        "worst_ledger_closure": max(bed.max_closure.values()),
        "gas_T_main_tuyeres_K": {"full": float(T_full[0]), "reduced": float(sh.gas.T_out_K[0]),
                                 "reduced_seen_by_solids": float(sh.gas.T_K[0])},
        "gas_T_exit_K": {"full": T_exit_full, "reduced": float(sh.gas.T_out_K[-1])},
        "exit_X": {s: {"full": float(X_exit_full[i]), "reduced": float(X_exit_1d[i])} for i, s in enumerate(SPECIES)},
        "bed_surface_m": float(sh.bed_surface_m),
    }
    args.out.parent.mkdir(parents=True, exist_ok=True)
    profile = np.column_stack([sh.grid.z_m, sh.gas.T_K, sh.gas.T_out_K, T_full])
    np.savetxt(args.out.with_suffix(".csv"), profile, delimiter=",",
               header="z_m,gas_T_reduced_seen_by_solids_K,gas_T_reduced_leaving_K,gas_T_full_K",
               comments="", fmt="%.6g")
    np.savetxt(args.out.with_name(args.out.name + "_history.csv"), np.array(rows), delimiter=",",
               header="t_s," + ",".join(f"gas_T_cell{i}_K" for i in WATCH), comments="", fmt="%.6g")
    args.out.with_suffix(".json").write_text(json.dumps(result, indent=2))
    print(json.dumps(result))
    return result


if __name__ == "__main__":
    main()
