"""Steady state of the shaft: march the transient in physical time until nothing accumulates.

At a steady state with a constant step the column repeats itself exactly
from step to step (a layer of age a has the same state and place as the
layer of age a one step before), so the step's accumulation of every element
and of enthalpy is zero. The steady residual of a step is its largest
relative accumulation (:func:`reduced.gasifier1d.ledger.steady_residual`:
C, H, O, N over what flowed in, energy over the heat the gasifier moves, ash
over the ash fed). With the layers spread over the cells they overlap
(:mod:`.column`) and the kinetics limiter continuous in the inflow
(:mod:`.gas`), the residual decays smoothly; what takes the time is the
slowest inventory, the coke (coal) bed, which relaxes from the ASSUMED
start-up bed over several thousand seconds. This is physical time, not a
relaxation of the equations, so a state that never settles is reported as
such (or stops with the error that names the term and the cell).

Two criteria (``criterion``), both with the tolerance ``steady_tol``
(1e-3 by default):

``"consecutive"``: the step's residual below the tolerance for
``SETTLE_STEPS`` consecutive steps (the reference).

``"window"``: the accumulations summed, signed, over the last
``WINDOW_STEPS`` steps, relative to what flowed through over those steps
(:func:`reduced.gasifier1d.ledger.window_residual`: C, H, O, N, energy, ash,
the largest), below the tolerance; judged once ``WINDOW_STEPS`` steps have
been marched: the state is steady in the mean over 600 s. It was made for
a march that did not repeat itself: before the kinetics limiter located an
exhaustion by what was left of the reactant (:mod:`.gas`, commit 23d9c54),
a trace of a species could switch a cell's O2 between burnt and half left,
and the per-step accumulation scattered (measured then, 400 steps after the
swept start: standard deviation C 1.2e-3, energy 2.2e-3, ash 1.7e-3 of the
throughput, half the steps above 1e-3; the window mean of 30 steps 4.8e-4 for
energy). Since then the march converges to a state that repeats itself
exactly: from the swept start the step residual is 7e-4 at 600 steps, 5e-5
at 1000, 9e-7 at 1650 and 1e-9 at 3000 (``benchmarks/bench_gasifier1d.py
converge``, results/gasifier1d_converged.csv: the slag particles' hold-up
52.9293 kg, coal 57.3221 kg, tap 1488.272 K), with a slowest time constant
of about 170 steps; the inventories that drift longest are the coke bed
(its oldest particles about 11 900 s old) and the slag melting slowly just
above its solidus in the cell above the tuyeres (how they couple was not
examined).
Both criteria now measure the distance from that state; the window one needs
30 steps, the consecutive one 10.

The starts (``start``, :func:`starting_shaft`): ``"startup"`` marches from
the ASSUMED start-up bed (the reference: the coke bed of the start-up burns
out over ~20 000 s); ``"sweep"`` from a state built by a few steady sweeps
(:mod:`.steady`: the feed layer's life through the gas, the gas through that
column), which cuts the start-up but leaves the slow coupled mode where the
sweeps happen to stop: from 1 to 12 sweeps the window criterion took 187 to
909 steps (``benchmarks/bench_gasifier1d.py spread``); ``"relaxed"`` from the
swept state relaxed by :func:`reduced.gasifier1d.steady.relax` (short
marches, each followed by the older layers' life in their mean gas) and
marched on without the freeboard (0.4-0.5 of the cost of a step), until the bed's
window residual is half the tolerance; then the full march judges it: from 1
to 12 sweeps 191-305 steps of start and the 30 judged, 2.85-4.54 s (median
3.55 s, one thread; ``spread``; 2.87-3.87 s in another run of the same
steps), the slag particles' hold-up within 0.025 kg
of the converged 52.929 kg (the swept start's states: 52.52-53.16 kg). The
march and its ledger (fresh from the start) are the same for all, so the
steady state is the same; only the path to it is shorter.
"""

from __future__ import annotations

import time
from typing import NamedTuple

import numpy as np

from toolkit.errors import ConfigError, SolverDivergedError
from reduced.gasifier1d import steady
from reduced.gasifier1d.ledger import steady_residual, window_residual
from reduced.gasifier1d.params import GasifierParams
from reduced.gasifier1d.transient import Shaft

SETTLE_STEPS = 10
"""Consecutive steps below the tolerance that make a steady state, criterion ``"consecutive"`` (200 s at the
default dt of 20 s)."""
WINDOW_STEPS = 30
"""Steps of the window whose summed accumulation makes a steady state, criterion ``"window"`` (module
docstring: the shortest window whose noise is at most half the tolerance; 600 s at the default dt of 20 s)."""
CRITERIA = {"consecutive": SETTLE_STEPS, "window": WINDOW_STEPS}
"""Steady criterion -> the steps it judges (module docstring)."""


class SteadyState(NamedTuple):
    shaft: Shaft
    converged: bool
    steps: int
    residual: float
    """``"consecutive"``: largest steady residual over the last ``SETTLE_STEPS`` steps; ``"window"``: the
    window residual of the last ``WINDOW_STEPS`` steps."""
    history: np.ndarray
    """(steps, 4): t_s, steady residual of the step, window residual of the ``WINDOW_STEPS`` steps ending at
    it (nan before), max |T_gas - T_gas previous step| [K]."""
    wall_time_s: float
    criterion: str = "consecutive"
    start_steps: int = 0
    """Steps the start took before the march (:func:`starting_shaft`: the sweeps' and the relaxed start's)."""

    @property
    def settle_steps(self) -> int:
        """Steps the criterion judged (the last ones: the steady state's averaging window)."""
        return CRITERIA[self.criterion]

    @property
    def t_steady_s(self) -> float:
        """Simulated time at which the criterion was met (nan if it was not)."""
        return float(self.history[-1, 0]) if self.converged else float("nan")


def _check_criterion(criterion: str) -> None:
    if criterion not in CRITERIA:
        raise ConfigError(f"gasifier1d: steady criterion {criterion!r} unknown; choose from {tuple(CRITERIA)}")


def run_to_steady(shaft: Shaft, t_max_s: float, tol: float, strict: bool = False, on_step=None,
                  criterion: str = "consecutive") -> SteadyState:
    """Step ``shaft`` until steady by ``criterion`` (module docstring) or ``t_max_s`` of simulated time;
    ``on_step(shaft, row)`` is called after every step (e.g. :meth:`reduced.gasifier1d.run.Series.record`)."""
    _check_criterion(criterion)
    t0 = time.perf_counter()
    hist, rows = [], []
    below = 0
    T_prev = shaft.gas.T_K.copy()
    converged = False
    while shaft.t_s < t_max_s - 1e-9 * t_max_s:
        row = shaft.step()
        if on_step is not None:
            on_step(shaft, row)
        rows.append(row)
        res = steady_residual(row)
        win = window_residual(rows[-WINDOW_STEPS:]) if len(rows) >= WINDOW_STEPS else float("nan")
        hist.append((shaft.t_s, res, win, float(np.max(np.abs(shaft.gas.T_K - T_prev)))))
        T_prev = shaft.gas.T_K.copy()
        below = below + 1 if res < tol else 0
        converged = below >= SETTLE_STEPS if criterion == "consecutive" else win < tol
        if converged:
            break
    history = np.array(hist).reshape(-1, 4)
    if criterion == "consecutive":
        last = float(history[-SETTLE_STEPS:, 1].max()) if len(hist) else float("inf")
        what = f"up to {last:.3g} per step over the last {SETTLE_STEPS} steps"
    elif len(hist) >= WINDOW_STEPS:
        last = float(history[-1, 2])
        what = f"{last:.3g} summed over the last {WINDOW_STEPS} steps"
    else:
        last = float("inf")
        what = f"not judged: {len(hist)} steps marched, the window is {WINDOW_STEPS}"
    if strict and not converged:
        raise SolverDivergedError(f"gasifier1d: no steady state within {t_max_s:.0f} s: relative accumulation "
                                  f"{what} (tolerance {tol:.1g})")
    return SteadyState(shaft, converged, len(hist), last, history, time.perf_counter() - t0, criterion)


STARTS = ("startup", "sweep", "relaxed")
RELAXED_TOL_FRACTION = 0.5
"""The relaxed start marches without the freeboard until the window residual of the bed's accumulations is
below this share of the tolerance; the full march then judges it (the heat scale of those steps is borrowed)."""


def starting_shaft(params: GasifierParams, start: str = "startup", sweeps: int = steady.START_SWEEPS,
                   relax: tuple = (steady.RELAX_ROUNDS, steady.RELAX_STEPS, steady.RELAX_MEAN_STEPS)) -> Shaft:
    """A shaft to march to the steady state (``shaft.steps``: the steps its start took): the ASSUMED start-up bed
    (``"startup"``), or the state of :func:`reduced.gasifier1d.steady.sweep` from it (``"sweep"``: after the
    start-up's first step, which gives the sweeps their first gas field), or that state relaxed
    (``"relaxed"``: :func:`reduced.gasifier1d.steady.relax`, then steps without the freeboard until the bed
    accumulates less than ``RELAXED_TOL_FRACTION`` of the tolerance over a window of ``WINDOW_STEPS``, or
    until ``params.steady_t_max_s``), each with a fresh ledger. ``sweeps``: of the swept and relaxed starts;
    ``relax``: the rounds, steps and averaged steps of the relaxed one."""
    if start not in STARTS:
        raise ConfigError(f"gasifier1d: steady start {start!r} unknown; choose from {STARTS}")
    sh = Shaft(params)
    if start in ("sweep", "relaxed"):
        sh.step()
        steady.sweep(sh, sweeps)
    if start == "relaxed":
        steady.relax(sh, *relax)
        t_end = sh.t_s + params.steady_t_max_s
        rows = []
        while (len(rows) < WINDOW_STEPS or window_residual(rows[-WINDOW_STEPS:])
               >= RELAXED_TOL_FRACTION * params.steady_tol) and sh.t_s < t_end:
            # every WINDOW_STEPS-th step with the freeboard, for the heat scale of the others
            rows.append(sh.step(freeboard=len(rows) % WINDOW_STEPS == 0))
    if start != "startup":
        steady.fresh_ledger(sh)
    return sh


def solve_steady(params: GasifierParams, strict: bool = False, on_step=None, start: str = "startup",
                 criterion: str = "consecutive", **start_options) -> SteadyState:
    """Steady state by the time march from :func:`starting_shaft` (``criterion`` with the tolerance
    ``params.steady_tol``; limit: ``params.steady_t_max_s`` of marching, after the relaxed start's own steps,
    which have as much again); the wall time includes the start; ``start_options`` (``sweeps``, ``relax``) go to
    :func:`starting_shaft`."""
    _check_criterion(criterion)
    t0 = time.perf_counter()
    sh = starting_shaft(params, start, **start_options)
    start_steps = sh.steps
    st = run_to_steady(sh, sh.t_s + params.steady_t_max_s, params.steady_tol, strict, on_step, criterion)
    return st._replace(wall_time_s=time.perf_counter() - t0, start_steps=start_steps)
