"""Cost of the reactive parcels' step (particle laws + cell deposit) against the ideal-gas fluid step.

The fluid: the ``ideal_gas`` variant of ``bench_gas_step.py`` (a 12 x 6 x 1 box, air, a heated packed
block). The parcels: ``--parcels`` MSW, coal and slag parcels (5-40 mm, at 300 K, stepped ``--warm``
times first so that they are in mixed laws) at 700-1900 K in syngas, stepped with
:func:`fullmodel.reactive_particles.step_parcels` and deposited with :func:`cell_sources` (cell
kernel). The two alternate ``--repeats`` times; the machine is shared, so what counts is the ratio per
parcel-step to the fluid step per cell-step measured in the same run.

Usage::

    PYTHONPATH=. python benchmarks/bench_reactive_parcels.py [--parcels 2000] [--steps 5] [--repeats 2]

prints one JSON line and writes benchmarks/results/reactive_parcels_step.json.
"""
from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np

from benchmarks.bench_gas_step import GAS, _case, _timed
from cdmelt.fullmodel.coupling import make_kernel
from cdmelt.fullmodel.reactive_particles import CLASS_NAMES, ParcelGas, ParcelLawSettings, cell_sources, step_parcels
from cdmelt.toolkit import melting
from cdmelt.toolkit import particle_laws as pl
from cdmelt.toolkit.gasmix import SPECIES

RESULTS = Path(__file__).parent / "results"
SETTINGS = ParcelLawSettings(458e3, 1.0, melting.NONISO_CONSISTENT, pl.WATER_BOILING_POINT_K, False)


def _parcels(n, grid, seed=0):
    rng = np.random.default_rng(seed)
    class_id = rng.integers(0, 3, n)
    states = np.array([pl.new_particle_state(CLASS_NAMES[c], rng.uniform(0.005, 0.04), 300.0) for c in class_id])
    X = np.zeros(len(SPECIES))
    for s, v in dict(H2O=0.12, CO2=0.1, CO=0.15, H2=0.08, N2=0.5, CH4=0.02, O2=0.03).items():
        X[SPECIES.index(s)] = v
    gas = ParcelGas(T_K=rng.uniform(700.0, 1900.0, n), X=np.tile(X / X.sum(), (n, 1)), p_Pa=np.full(n, 1e5),
                    h_W_m2K=rng.uniform(50.0, 200.0, n),
                    film_kg_m2sPa=np.full((n, 3), 3e-8))  # Sh 2, D 3e-4 m2/s, 20 mm, 1500 K [kg/(m2 s Pa)]
    x = rng.uniform(0.0, 1.0, (n, 3)) * np.array(grid.lengths_m)
    return class_id, rng.uniform(1.0, 50.0, n), states, gas, x


def _timed_parcels(kernel, class_id, n_p, states, gas, x, steps, dt):
    t0 = time.perf_counter()
    for _ in range(steps):
        r = step_parcels(class_id, n_p, states, gas, SETTINGS, dt)
        cell_sources(kernel, x, r, dt)
    return time.perf_counter() - t0


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--parcels", type=int, default=2000)
    ap.add_argument("--steps", type=int, default=5)
    ap.add_argument("--warm", type=int, default=5)
    ap.add_argument("--repeats", type=int, default=2)
    ap.add_argument("--dt", type=float, default=0.1)
    args = ap.parse_args(argv)
    solver, state, c = _case((12, 6, 1), GAS, True)
    _timed(solver, state, c, args.warm, args.dt)
    kernel = make_kernel(solver.grid, "cell")
    class_id, n_p, states, gas, x = _parcels(args.parcels, solver.grid)
    for _ in range(args.warm):
        states = step_parcels(class_id, n_p, states, gas, SETTINGS, 20.0).state
    _timed_parcels(kernel, class_id, n_p, states, gas, x, 1, args.dt)
    t_fluid = t_parcels = 0.0
    for _ in range(args.repeats):
        t_fluid += _timed(solver, state, c, args.steps, args.dt)[0]
        t_parcels += _timed_parcels(kernel, class_id, n_p, states, gas, x, args.steps, args.dt)
    steps = args.steps * args.repeats
    cells = int(np.prod(solver.grid.shape))
    laws = np.bincount(step_parcels(class_id, n_p, states, gas, SETTINGS, args.dt).law, minlength=5)
    out = {"parcels": args.parcels, "cells": cells, "timed_steps": steps, "note": "shared machine, under load",
           "laws_of_the_parcels": dict(zip(pl.LAWS, laws.tolist())),
           "fluid_s_per_cell_step": t_fluid / (steps * cells),
           "parcels_s_per_parcel_step": t_parcels / (steps * args.parcels),
           "parcel_step_ratio_to_fluid_cell_step": (t_parcels / args.parcels) / (t_fluid / cells)}
    print(json.dumps(out))
    RESULTS.mkdir(exist_ok=True)
    (RESULTS / "reactive_parcels_step.json").write_text(json.dumps(out, indent=1) + "\n")


if __name__ == "__main__":
    main()
