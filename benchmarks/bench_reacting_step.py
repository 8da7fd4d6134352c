"""Cost of the reacting gas step (8 species + Table 6.2 chemistry split around the fluid step) per cell-step.

A small 2D box (``--shape``, default 12 x 6 x 1, 6 cm x 3 cm) fed through its x- side with a CO/H2/O2/H2O/N2
gas at 1300 K, 2 m/s, past a packed block (solid fraction 0.4), out through x+; the CO burns within the box.
The same flow four ways, on the same grid and in the same run:

- ``constant``: a constant-density gas (the feed's rho and c_p at 1300 K), no species: the fluid step
  without species transport or chemistry (the baseline);
- ``ideal_gas``: `FluidPhase.gas` with the feed's composition: variable density and the 8 species
  transported, no chemistry;
- ``strang`` / ``lie``: `fullmodel.reacting.gas_step.ReactingGasStep`, the chemistry split around that step;
- ``strang_mixture_transport``: ``strang`` with the gas's viscosity and conductivity per cell from (T, Y)
  (`fullmodel.reacting.mixture_viscosity.MixtureTransport`) in place of constants.

Each variant first runs ``--warm`` steps (default one flow-through: the feed reaches the outlet), then
``--steps`` timed steps, the variants alternating ``--repeats`` times. The machine is shared: what counts
is the ratio to ``constant`` in the same run. For the reacting variants the time spent in the chemistry
(`ReactingGasStep.react`) is reported apart.

Usage::

    PYTHONPATH=. python benchmarks/bench_reacting_step.py [--shape 12 6 1] [--steps 5] [--warm 30] [--repeats 2] [--dt 1e-3]

prints one JSON line and writes benchmarks/results/reacting_gas_step.json.
"""
from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np

from cdmelt.fullmodel.fluids import Coupling, FlowState, FluidPhase, FluidSolver, PhaseInlet, SolverSettings
from cdmelt.fullmodel.fluids.gas import IdealGas
from cdmelt.fullmodel.grid import Grid, Patch
from cdmelt.fullmodel.reacting.gas_step import ReactingGasStep
from cdmelt.fullmodel.reacting.mixture_viscosity import MixtureTransport

from bench_gas_step import timed_steps  # the same timing loop (this folder is on the path of a script)

RESULTS = Path(__file__).parent / "results"
FEED = {"CO": 0.03, "H2": 0.002, "O2": 0.05, "H2O": 0.05, "N2": 0.868}
T_IN_K, U_IN_M_S = 1300.0, 2.0
GAS_SETTINGS = IdealGas(101325.0, FEED)
GAS = FluidPhase.gas("gas", mu_Pa_s=5e-5, k_W_mK=0.08, ideal_gas=GAS_SETTINGS)
_Y = GAS_SETTINGS.Y[:, None]
CONSTANT = FluidPhase("gas", rho_kg_m3=float(GAS_SETTINGS.density_kg_m3(np.array([T_IN_K]), _Y)[0]), mu_Pa_s=5e-5,
                      cp_J_kgK=float(GAS_SETTINGS.thermo.cp_J_kgK(np.array([T_IN_K]), _Y)[0]), k_W_mK=0.08)


def _case(shape, phase, splitting, closure=None):
    grid = Grid(shape, (0.06, 0.03, 0.01), patches={"x-": Patch("inlet", velocity_m_s=U_IN_M_S, T_K=T_IN_K),
                                                    "x+": Patch("outlet", T_K=T_IN_K), "z-": Patch("symmetry"),
                                                    "z+": Patch("symmetry")})
    x, y, _ = np.meshgrid(*(grid.centers_m(a) for a in range(3)), indexing="ij")
    block = (x > 0.015) & (x < 0.03) & (y < 0.02)
    c = Coupling.none(grid, alpha_s=0.4 * block)
    inlets = None
    if phase.ideal_gas is not None:
        inlets = {"gas": {"x-": PhaseInlet(velocity_m_s=U_IN_M_S, alpha=1.0, T_K=T_IN_K, mass_fractions=FEED)}}
    solver = FluidSolver(grid, SolverSettings(max_outer=300, tol=1e-9), closure, inlets=inlets)
    state = FlowState.at_rest(grid, [phase], [1.0 - 0.4 * block], T_IN_K)
    if splitting is None:
        return solver.step, state, c, None
    stepper = ReactingGasStep(solver, splitting)
    clock = {"chemistry_s": 0.0}
    react = stepper.react

    def timed_react(*a, **k):
        t0 = time.perf_counter()
        try:
            return react(*a, **k)
        finally:
            clock["chemistry_s"] += time.perf_counter() - t0

    stepper.react = timed_react
    return stepper.step, state, c, clock


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--shape", type=int, nargs=3, default=(12, 6, 1))
    ap.add_argument("--steps", type=int, default=5)
    ap.add_argument("--warm", type=int, default=30)
    ap.add_argument("--repeats", type=int, default=2)
    ap.add_argument("--dt", type=float, default=1e-3)
    args = ap.parse_args(argv)
    variants = {"constant": (CONSTANT, None, None), "ideal_gas": (GAS, None, None), "strang": (GAS, "strang", None),
                "lie": (GAS, "lie", None), "strang_mixture_transport": (GAS, "strang", MixtureTransport())}
    cases = {}
    for name, (phase, splitting, closure) in variants.items():
        case = _case(tuple(args.shape), phase, splitting, closure)
        timed_steps(*case[:3], args.warm, args.dt)
        if case[3] is not None:
            case[3]["chemistry_s"] = 0.0
        cases[name] = case
    totals = {name: [0.0, 0] for name in variants}
    for rep in range(args.repeats):
        for name in (list(variants) if rep % 2 == 0 else list(reversed(variants))):
            t, it = timed_steps(*cases[name][:3], args.steps, args.dt)
            totals[name][0] += t
            totals[name][1] += it
    steps = args.steps * args.repeats
    n_cells = int(np.prod(args.shape))
    out = {"shape": list(args.shape), "cells": n_cells, "timed_steps": steps, "dt_s": args.dt,
           "note": "shared machine (2 cores, ~8 users), under load: only the ratios count"}
    base = totals["constant"][0] / steps / n_cells
    for name, (t, it) in totals.items():
        per_cell_step = t / steps / n_cells
        row = {"s_per_cell_step": per_cell_step, "outer_per_step": it / steps,
               "ratio_to_constant": per_cell_step / base}
        clock = cases[name][3]
        if clock is not None:
            row["chemistry_s_per_cell_step"] = clock["chemistry_s"] / steps / n_cells
            row["chemistry_ratio_to_constant"] = row["chemistry_s_per_cell_step"] / base
        out[name] = row
    f = cases["strang"][1].fields[0]
    out["strang_T_range_K"] = [float(f.T_K.min()), float(f.T_K.max())]
    print(json.dumps(out))
    RESULTS.mkdir(exist_ok=True)
    (RESULTS / "reacting_gas_step.json").write_text(json.dumps(out, indent=1) + "\n")


if __name__ == "__main__":
    main()
