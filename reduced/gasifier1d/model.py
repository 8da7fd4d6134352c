"""Steady state of the shaft: march the transient in physical time until nothing accumulates.

At a steady state with a constant step the column repeats itself exactly
from step to step (a layer of age a has the same state and place as the
layer of age a one step before), so the step's accumulation of every element
and of enthalpy is zero. The steady residual of a step is its largest
relative accumulation (:func:`reduced.gasifier1d.ledger.steady_residual`:
C, H, O, N over what flowed in, energy over the heat the gasifier moves);
the shaft is steady when the residual stays below ``steady_tol`` (1e-3 by
default) for ``SETTLE_STEPS`` consecutive steps. With the layers spread over
the cells they overlap (:mod:`.column`) and the kinetics limiter continuous
in the inflow (:mod:`.gas`), the residual decays smoothly; what takes the
time is the slowest inventory, the coke (coal) bed, which relaxes from the
ASSUMED start-up bed over several thousand seconds. This is physical time,
not a relaxation of the equations, so a state that never settles is
reported as such (or stops with the error that names the term and the cell).

``start="sweep"`` starts the march instead from a state built by a few
steady sweeps (:mod:`.steady`: the feed layer's life through the gas, the
gas through that column) rather than from the start-up bed; the march, its
criterion and its ledger (fresh from the swept state) are the same, so the
steady state is the same; only the relaxation from the start-up is cut
(scene, 40 cells: 214 steps and 9.2 s instead of 1157 steps and 48.6 s,
benchmarks/results/gasifier1d_timing.csv). What is left of the march is the
MSW residue and slag of the bed settling (~150 steps) and then waiting for
ten consecutive steps below the tolerance: at the steady state the step's
accumulation scatters between 1e-4 and 4e-3 (discrete melt removals).
"""

from __future__ import annotations

import time
from typing import NamedTuple

import numpy as np

from toolkit.errors import ConfigError, SolverDivergedError
from reduced.gasifier1d import steady
from reduced.gasifier1d.ledger import steady_residual
from reduced.gasifier1d.params import GasifierParams
from reduced.gasifier1d.transient import Shaft

SETTLE_STEPS = 10
"""Consecutive steps below the tolerance that make a steady state (200 s at the default dt of 20 s)."""


class SteadyState(NamedTuple):
    shaft: Shaft
    converged: bool
    steps: int
    residual: float
    """Largest steady residual over the last ``SETTLE_STEPS`` steps."""
    history: np.ndarray
    """(steps, 3): t_s, steady residual, max |T_gas - T_gas previous step| [K]."""
    wall_time_s: float

    @property
    def t_steady_s(self) -> float:
        """Simulated time at which the criterion was met (nan if it was not)."""
        return float(self.history[-1, 0]) if self.converged else float("nan")


def run_to_steady(shaft: Shaft, t_max_s: float, tol: float, strict: bool = False, on_step=None) -> SteadyState:
    """Step ``shaft`` until steady (module docstring) or ``t_max_s`` of simulated time; ``on_step(shaft, row)``
    is called after every step (e.g. :meth:`reduced.gasifier1d.run.Series.record`)."""
    t0 = time.perf_counter()
    hist = []
    below = 0
    T_prev = shaft.gas.T_K.copy()
    while shaft.t_s < t_max_s - 1e-9 * t_max_s:
        row = shaft.step()
        if on_step is not None:
            on_step(shaft, row)
        res = steady_residual(row)
        hist.append((shaft.t_s, res, float(np.max(np.abs(shaft.gas.T_K - T_prev)))))
        T_prev = shaft.gas.T_K.copy()
        below = below + 1 if res < tol else 0
        if below >= SETTLE_STEPS:
            break
    history = np.array(hist).reshape(-1, 3)
    converged = below >= SETTLE_STEPS
    last = float(history[-SETTLE_STEPS:, 1].max()) if len(hist) else float("inf")
    if strict and not converged:
        raise SolverDivergedError(f"gasifier1d: no steady state within {t_max_s:.0f} s: relative accumulation "
                                  f"up to {last:.3g} per step over the last {SETTLE_STEPS} steps (tolerance "
                                  f"{tol:.1g})")
    return SteadyState(shaft, converged, len(hist), last, history, time.perf_counter() - t0)


STARTS = ("startup", "sweep")


def starting_shaft(params: GasifierParams, start: str = "startup") -> Shaft:
    """A shaft to march to the steady state: the ASSUMED start-up bed (``"startup"``), or the state of
    :func:`reduced.gasifier1d.steady.sweep` from it (``"sweep"``: after the start-up's first step, which gives
    the sweeps their first gas field), with a fresh ledger."""
    if start not in STARTS:
        raise ConfigError(f"gasifier1d: steady start {start!r} unknown; choose from {STARTS}")
    sh = Shaft(params)
    if start == "sweep":
        sh.step()
        steady.sweep(sh)
        steady.fresh_ledger(sh)
    return sh


def solve_steady(params: GasifierParams, strict: bool = False, on_step=None, start: str = "startup") -> SteadyState:
    """Steady state by the time march from :func:`starting_shaft` (criterion: ``params.steady_tol``; limit:
    ``params.steady_t_max_s`` of marching); the wall time includes the sweeps of a swept start."""
    t0 = time.perf_counter()
    sh = starting_shaft(params, start)
    st = run_to_steady(sh, sh.t_s + params.steady_t_max_s, params.steady_tol, strict, on_step)
    return st._replace(wall_time_s=time.perf_counter() - t0)
