"""Steady state of the shaft: march the transient in physical time until nothing accumulates.

:func:`solve_steady` marches from a start (``"startup"``, ``"sweep"`` or ``"relaxed"``:
:func:`starting_shaft`) until the steady residual (:func:`reduced.gasifier1d.ledger.steady_residual`,
relative accumulation of C, H, O, N, energy and ash) is below ``steady_tol``: for ``SETTLE_STEPS``
consecutive steps (``criterion="consecutive"``) or summed over the last ``WINDOW_STEPS`` steps
(``"window"``). A state that never settles is reported as such. Details: ``docs/notes/gasifier1d.md``
(section ``model``).
"""

from __future__ import annotations

import time
from typing import NamedTuple

import numpy as np

from cdmelt.toolkit.errors import ConfigError, SolverDivergedError
from cdmelt.reduced.gasifier1d import steady
from cdmelt.reduced.gasifier1d.ledger import steady_residual, window_residual
from cdmelt.reduced.gasifier1d.params import GasifierParams
from cdmelt.reduced.gasifier1d.transient import Shaft

SETTLE_STEPS = 10
"""Consecutive steps below the tolerance that make a steady state, criterion ``"consecutive"`` (200 s at the
default dt of 20 s)."""
WINDOW_STEPS = 30
"""Steps of the window whose summed accumulation makes a steady state, criterion ``"window"`` (module
docstring: the shortest window whose noise is at most half the tolerance; 600 s at the default dt of 20 s)."""
CRITERIA = {"consecutive": SETTLE_STEPS, "window": WINDOW_STEPS}
"""Steady criterion -> the steps it judges (model notes)."""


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
    """Step ``shaft`` until steady by ``criterion`` (model notes) or ``t_max_s`` of simulated time;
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
