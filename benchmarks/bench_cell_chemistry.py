"""Cost per cell-step of the numba cell chemistry against a per-cell Cantera reactor, in one run.

The same cells (gasifier-like mixtures: syngas, tar, steam and air in random
proportions at 900-1800 K, 1 atm, seeded) are advanced closed, adiabatic and
at constant pressure over one CFD step dt by

* ``react_cells`` (Rodas3, rtol 1e-5, atol 1e-9: the defaults), on 1 thread
  and on numba's thread count;
* Cantera: per cell, the state set on one Solution, a new
  IdealGasConstPressureReactor and ReactorNet, ``advance(dt)``; CVODE at
  the same rtol and atol (a cell whose single ``advance`` fails is redone
  in 20 stages and counted in ``failed_cells``); and again at rtol 1e-8,
  atol 1e-14, where CVODE does not step across the rate kinks of exhausted
  reactants (at the defaults' tolerances it can end thousands of K off).

Both are compared with a tight Cantera reference (rtol 1e-10, atol 1e-20,
advanced in 20 log-spaced stages; a cell where CVODE fails there is redone
at looser tolerances and counted in the reference row's ``failed_cells``):
the largest mass-fraction and temperature differences over the cells. Wall
times are the best of 3 after a warm-up (numba compilation); the ratio is
Cantera's wall time (at react_cells' tolerances) over each method's, in the
same run. The machine is shared,
so absolute times are under load; only the ratios are meant. Usage::

    PYTHONPATH=. python benchmarks/bench_cell_chemistry.py [n_cells]

writes benchmarks/results/cell_chemistry_bench.csv and prints it.
"""

from __future__ import annotations

import csv
import sys
import time
from pathlib import Path

import cantera as ct
import numba
import numpy as np

from cdmelt.toolkit.chemistry import mechanism_path
from cdmelt.toolkit.gas_kinetics import ChemistrySettings, react_cells
from cdmelt.toolkit.gas_thermo import SPECIES

RESULTS = Path(__file__).parent / "results" / "cell_chemistry_bench.csv"
STEPS_S = (1e-4, 1e-3, 1e-2)
P_PA = ct.one_atm
# Mole fractions of the blended streams (the cells mix them in random proportions).
STREAMS = (
    {"CO": 0.3, "H2": 0.15, "CO2": 0.1, "H2O": 0.15, "CH4": 0.03, "N2": 0.27},   # syngas
    {"O2": 0.21, "N2": 0.79},                                                      # air
    {"H2O": 1.0},                                                                  # steam
    {"C6H6": 0.2, "H2O": 0.4, "N2": 0.4},                                          # tar-laden gas
)


def gasifier_cells(n, seed=11):
    """n cells: mass fractions (n, 8) and temperatures (n,) from random blends of ``STREAMS``."""
    rng = np.random.default_rng(seed)
    solution = ct.Solution(str(mechanism_path()))
    stream_Y = []
    for X in STREAMS:
        solution.TPX = 300.0, P_PA, X
        stream_Y.append(solution.Y.copy())
    weights = rng.dirichlet([4.0, 1.0, 1.0, 1.0], size=n)
    return weights @ np.array(stream_Y), rng.uniform(900.0, 1800.0, n)


class CanteraCells:
    """A new reactor per cell on one Solution; ``staged``: advance through 20 log-spaced times.

    A cell whose CVODE call fails (error test at the rate kinks of exhausted
    reactants, O2 at order 0.25) is retried staged, loosening the tolerances
    if it fails again; ``failures`` counts such cells.
    """

    def __init__(self, rtol, atol, staged=False):
        self.solution = ct.Solution(str(mechanism_path()))
        self.rtol, self.atol = rtol, atol
        self.staged = staged
        self.failures = 0

    def _advance_cell(self, Y, T, dt, staged, rtol, atol):
        self.solution.TPY = T, P_PA, Y
        self.reactor = ct.IdealGasConstPressureReactor(self.solution, clone=False)
        network = ct.ReactorNet([self.reactor])
        network.rtol, network.atol = rtol, atol
        for t in (np.geomspace(1e-6 * dt, dt, 20) if staged else (dt,)):
            network.advance(t)

    def _retry_looser(self, Y, T, dt):
        """Staged, at rtol and atol raised 10 and 1000 times per failure (three tries)."""
        for attempt in range(4):
            try:
                self._advance_cell(Y, T, dt, True, self.rtol * 10.0 ** attempt, self.atol * 1e3 ** attempt)
                return
            except ct.CanteraError:
                if attempt == 3:
                    raise

    def advance(self, Y, T, dt):
        Y_out, T_out = np.empty_like(Y), np.empty_like(T)
        self.failures = 0
        for i in range(len(T)):
            try:
                self._advance_cell(Y[i], T[i], dt, self.staged, self.rtol, self.atol)
            except ct.CanteraError:
                self.failures += 1
                self._retry_looser(Y[i], T[i], dt)
            Y_out[i], T_out[i] = self.reactor.phase.Y, self.reactor.phase.T
        return Y_out, T_out


def best_of_3(run):
    run()
    walls = []
    for _ in range(3):
        start = time.perf_counter()
        out = run()
        walls.append(time.perf_counter() - start)
    return min(walls), out


def main(n_cells=100):
    settings = ChemistrySettings()
    Y, T = gasifier_cells(n_cells)
    reference = CanteraCells(1e-10, 1e-20, staged=True)
    cantera = CanteraCells(settings.rtol, settings.atol)
    cantera_tight = CanteraCells(1e-8, 1e-14)
    rows = []
    for dt in STEPS_S:
        Y_ref, T_ref = reference.advance(Y, T, dt)
        reference_failures = reference.failures
        wall_ct, (Y_ct, T_ct) = best_of_3(lambda dt=dt: cantera.advance(Y, T, dt))
        runs = [("cantera_reactornet_advance", wall_ct, Y_ct, T_ct, float("nan"), cantera.failures)]
        wall_tight, (Y_tight, T_tight) = best_of_3(lambda dt=dt: cantera_tight.advance(Y, T, dt))
        runs.append(("cantera_reactornet_advance_rtol1e-8_atol1e-14", wall_tight, Y_tight, T_tight,
                     float("nan"), cantera_tight.failures))
        for threads in sorted({1, numba.get_num_threads()}):
            wall, res = best_of_3(lambda dt=dt, threads=threads: react_cells(Y, T, P_PA, dt, settings,
                                                                             n_threads=threads))
            runs.append((f"react_cells_{threads}_thread", wall, res.Y, res.T_K, float(res.substeps.mean()),
                         int(np.sum(res.status != 0))))
        for method, wall, Y_m, T_m, substeps, failures in runs:
            rows.append({
                "method": method, "dt_s": dt, "n_cells": n_cells,
                "per_cell_step_us": 1e6 * wall / n_cells,
                "cantera_over_method": wall_ct / wall,
                "max_abs_dY_vs_reference": float(np.max(np.abs(Y_m - Y_ref))),
                "max_abs_dT_K_vs_reference": float(np.max(np.abs(T_m - T_ref))),
                "mean_substeps": substeps,
                "failed_cells": failures,
                "reference_failed_cells": reference_failures,
                "note": "shared machine under load; compare ratios only",
            })
    RESULTS.parent.mkdir(parents=True, exist_ok=True)
    with RESULTS.open("w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=list(rows[0]))
        writer.writeheader()
        for row in rows:
            writer.writerow({k: (f"{v:.4g}" if isinstance(v, float) else v) for k, v in row.items()})
    print(RESULTS.read_text())
    print("species order:", SPECIES)


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 100)
