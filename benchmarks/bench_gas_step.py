"""Cost of the ideal-gas phase's fluid step (variable density + 8 species) against a constant-density gas.

A small 2D box (``--shape``, default 12 x 6 x 1) with an inlet, an outlet and a packed block heated by
a cell heat source; the same flow three ways:

- ``constant``: a constant-density gas (rho, c_p of air at 298 K), energy solved once per step;
- ``ideal_gas``: `FluidPhase.gas` (air), density, enthalpy and the 8 species in every outer iteration;
- ``ideal_gas_unheated``: the same without the heat source (the density stays uniform: the cost of
  the transport per iteration without the extra iterations that an expanding gas takes).

Each variant first runs ``--warm`` steps (to a developed flow), then ``--steps`` timed steps, the
variants alternating ``--repeats`` times. The machine is shared: what counts is the ratio of the time
per step (and per outer iteration) to ``constant`` measured in the same run.

Usage::

    PYTHONPATH=. python benchmarks/bench_gas_step.py [--shape 12 6 1] [--steps 5] [--warm 5] [--repeats 2]

prints one JSON line and writes benchmarks/results/fluid_ideal_gas_step.json.
"""
from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np

from cdmelt.fullmodel.fluids import (
    Coupling,
    FlowState,
    FluidPhase,
    FluidSolver,
    SolverSettings,
)
from cdmelt.fullmodel.fluids.gas import IdealGas
from cdmelt.fullmodel.grid import Grid, Patch

RESULTS = Path(__file__).parent / "results"
GAS = FluidPhase.gas("gas", mu_Pa_s=1.8e-5, k_W_mK=0.03, ideal_gas=IdealGas(101325.0))
CONSTANT = FluidPhase("gas", rho_kg_m3=GAS.rho_kg_m3, mu_Pa_s=1.8e-5, cp_J_kgK=GAS.cp_J_kgK, k_W_mK=0.03)


def _case(shape, phase, heated: bool):
    grid = Grid(shape, (1.2, 0.6, 0.1), patches={"x-": Patch("inlet", velocity_m_s=0.3, T_K=300.0),
                                                 "x+": Patch("outlet", T_K=300.0), "z-": Patch("symmetry"),
                                                 "z+": Patch("symmetry")})
    x, y, _ = np.meshgrid(*(grid.centers_m(a) for a in range(3)), indexing="ij")
    block = (x > 0.3) & (x < 0.6) & (y < 0.4)
    c = Coupling.none(grid, alpha_s=0.4 * block, S_heat_W_m3=(3e5 if heated else 0.0) * block)
    state = FlowState.at_rest(grid, [phase], [1.0 - 0.4 * block], 300.0)
    return FluidSolver(grid, SolverSettings(max_outer=300, tol=1e-9)), state, c


def timed_steps(step, state, c, steps, dt):
    """Wall time [s] and outer iterations of ``steps`` calls of ``step(state, [c], dt)`` (a fluid step, or a
    step whose report holds the fluid's as ``.fluid``)."""
    t0, it = time.perf_counter(), 0
    for _ in range(steps):
        r = step(state, [c], dt)
        it += getattr(r, "fluid", r).outer_iterations
    return time.perf_counter() - t0, it


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--shape", type=int, nargs=3, default=(12, 6, 1))
    ap.add_argument("--steps", type=int, default=5)
    ap.add_argument("--warm", type=int, default=5)
    ap.add_argument("--repeats", type=int, default=2)
    ap.add_argument("--dt", type=float, default=0.1)
    args = ap.parse_args(argv)
    variants = {"constant": (CONSTANT, True), "ideal_gas": (GAS, True), "ideal_gas_unheated": (GAS, False)}
    cases = {}
    for name, (phase, heated) in variants.items():
        solver, state, c = _case(tuple(args.shape), phase, heated)
        timed_steps(solver.step, state, c, args.warm, args.dt)
        cases[name] = (solver, state, c)
    totals = {name: [0.0, 0] for name in variants}
    for rep in range(args.repeats):
        order = list(variants) if rep % 2 == 0 else list(reversed(variants))
        for name in order:
            solver, state, c = cases[name]
            t, it = timed_steps(solver.step, state, c, args.steps, args.dt)
            totals[name][0] += t
            totals[name][1] += it
    steps = args.steps * args.repeats
    out = {"shape": list(args.shape), "timed_steps": steps, "dt_s": args.dt, "note": "shared machine, under load"}
    base_t, base_it = totals["constant"]
    for name, (t, it) in totals.items():
        out[name] = {"s_per_step": t / steps, "outer_per_step": it / steps, "s_per_outer": t / it,
                     "step_ratio_to_constant": (t / steps) / (base_t / steps),
                     "outer_ratio_to_constant": (t / it) / (base_t / base_it)}
    line = json.dumps(out)
    print(line)
    RESULTS.mkdir(exist_ok=True)
    (RESULTS / "fluid_ideal_gas_step.json").write_text(json.dumps(out, indent=1) + "\n")


if __name__ == "__main__":
    main()
