"""The 1D bed's BDF integration, step by step, so that it can pause, checkpoint and continue.

:class:`BedStepper` takes the steps ``scipy.integrate.solve_ivp(method="BDF")``
takes (the same solver class, options, event and output handling, in the same
order), so its output equals ``solve_ivp``'s bit for bit, and in addition it can
pause after any output time and hand over a snapshot of everything the loop
carries: the solver's state (t, y, the difference array D, step, order, equal-step
count, the Jacobian, the counters), the event functions' last values and the times
found, and the outputs so far. A stepper built from that snapshot takes the same
next steps: the LU factors are recomputed from the matrix they were made of (the
same numbers; the snapshot holds that matrix) and the LU counter kept, so a run paused and continued, or killed and
restarted from its last snapshot, gives the uninterrupted run's outputs bit for bit.

A continued run may end later than the snapshot's run: it keeps that run's
absolute tolerances (``atol = rtol * scales``, the scales depend on the end time)
and Jacobian increments, so it equals an uninterrupted run to the longer end time
to the integrator's tolerance, not bit for bit.
"""

from __future__ import annotations

import math

import numpy as np
import scipy.sparse as sp
from scipy.integrate import BDF
from scipy.integrate._ivp.ivp import MESSAGES, find_active_events, handle_events, prepare_events

from cdmelt.toolkit.errors import SolverDivergedError

#: Solver attributes a snapshot holds (arrays and scalars), besides the Jacobian.
_SOLVER_ARRAYS = ("y", "D", "atol")
_SOLVER_FLOATS = ("t", "h_abs")
_SOLVER_OPTIONAL = ("t_old", "h_abs_old", "error_norm_old")
_SOLVER_INTS = ("order", "n_equal_steps", "nfev", "njev", "nlu")


class BedStepper:
    """BDF integration of a :class:`~reduced.bed1d.model.BedSystem` with pauses (module docstring).

    Parameters
    ----------
    system : BedSystem
    y0 : ndarray
        Initial state (used only for a fresh start).
    t_end_s, rtol, first_step : float
        As given to ``solve_ivp``.
    events : dict
        name -> (g(y), direction), as :func:`reduced.bed1d.model.integrate`.
    t_eval : ndarray
        Output times.
    snapshot : dict, optional
        :meth:`snapshot` of an earlier stepper of the same system.
    """

    def __init__(self, system, y0, t_end_s: float, rtol: float, first_step: float, events: dict,
                 t_eval: np.ndarray, snapshot: dict | None = None):
        self.system = system
        self.names = list(events)
        callbacks = []
        for name in self.names:
            g, direction = events[name]
            cb = (lambda g_: lambda t, y: g_(y))(g)
            cb.direction = direction
            callbacks.append(cb)
        self.t_eval = np.asarray(t_eval, dtype=float)
        self.solver = BDF(system.rhs, 0.0, y0, float(t_end_s), jac=system.jac, rtol=rtol,
                          atol=rtol * system.scales, first_step=first_step, vectorized=False)
        self._lu_matrix = None
        factor = self.solver.lu

        def lu(A):
            self._lu_matrix = A      # the matrix of the factors the solver holds, for a snapshot
            return factor(A)

        self.solver.lu = lu
        if callbacks:
            self.events, self.max_events, self.event_dir = prepare_events(callbacks)
            self.event_count = np.zeros(len(self.events))
            self.g = [event(0.0, y0) for event in self.events]
        else:
            self.events = None
        self.t_events = [[] for _ in self.names]
        self.ts, self.ys = [], []
        self.t_eval_i = 0
        self.status = None
        self.message = None
        if snapshot is not None:
            self._restore(snapshot, float(t_end_s))

    # -- stepping ---------------------------------------------------------------------------

    @property
    def done(self) -> bool:
        return self.status is not None

    @property
    def time_s(self) -> float:
        return float(self.solver.t)

    def advance(self, t_pause: float = math.inf) -> None:
        """Take steps until the end, or until a step that wrote an output ends at or after ``t_pause``."""
        solver = self.solver
        while self.status is None:
            message = solver.step()
            if solver.status == "finished":
                self.status = 0
            elif solver.status == "failed":
                self.status = -1
                self.message = message
                break
            t_old, t, y = solver.t_old, solver.t, solver.y
            sol = None
            if self.events is not None:
                g_new = [event(t, y) for event in self.events]
                active = find_active_events(self.g, g_new, self.event_dir)
                if active.size > 0:
                    sol = solver.dense_output()
                    self.event_count[active] += 1
                    roots_i, roots, _ = handle_events(sol, self.events, active, self.event_count,
                                                      self.max_events, t_old, t)
                    for e, te in zip(roots_i, roots):
                        self.t_events[e].append(te)
                self.g = g_new
            i_new = np.searchsorted(self.t_eval, t, side="right")
            step_times = self.t_eval[self.t_eval_i:i_new]
            if step_times.size > 0:
                if sol is None:
                    sol = solver.dense_output()
                self.ts.append(step_times)
                self.ys.append(sol(step_times))
                self.t_eval_i = i_new
                if t >= t_pause and self.status is None:
                    return
        self.message = MESSAGES.get(self.status, self.message)

    def outputs(self) -> tuple[np.ndarray, np.ndarray]:
        """Output times and states (n_states, n_times) so far."""
        if not self.ts:
            return np.zeros(0), np.zeros((self.solver.n, 0))
        return np.hstack(self.ts), np.hstack(self.ys)

    def event_times(self) -> dict:
        return {name: float(hits[0]) if hits else math.nan for name, hits in zip(self.names, self.t_events)}

    def raise_if_failed(self, t_end_s: float) -> None:
        if self.status == -1:
            raise SolverDivergedError(f"bed1d: the BDF integrator stopped at t = {self.solver.t:.6g} s "
                                      f"of {t_end_s} s: {self.message}")

    # -- snapshot ---------------------------------------------------------------------------

    def snapshot(self) -> dict:
        """Named arrays (for ``np.savez``) of everything the loop carries."""
        s = self.solver
        t, y = self.outputs()
        J = sp.csc_matrix(s.J)
        snap = {f"solver_{k}": np.asarray(getattr(s, k), dtype=float) for k in _SOLVER_ARRAYS + _SOLVER_FLOATS}
        for k in _SOLVER_OPTIONAL:
            v = getattr(s, k)
            snap[f"solver_{k}"] = np.array(np.nan if v is None else float(v))
        snap.update({f"solver_{k}": np.array(int(getattr(s, k))) for k in _SOLVER_INTS})
        snap["solver_has_LU"] = np.array(int(s.LU is not None))
        if s.LU is not None:
            A = sp.csc_matrix(self._lu_matrix)
            snap.update({"LU_data": A.data, "LU_indices": A.indices, "LU_indptr": A.indptr})
        snap.update({"J_data": J.data, "J_indices": J.indices,
                     "J_indptr": J.indptr, "J_shape": np.array(J.shape), "scales": self.system.scales,
                     "system_counts": np.array([self.system.n_rhs, self.system.n_jac]),
                     "out_t": t, "out_y": y, "t_eval_i": np.array(self.t_eval_i),
                     "status": np.array(-9 if self.status is None else self.status)})
        if self.events is not None:
            snap["event_g"] = np.asarray(self.g, dtype=float)
            snap["event_count"] = self.event_count
            for k, hits in enumerate(self.t_events):
                snap[f"event_times_{k}"] = np.asarray(hits, dtype=float)
        return snap

    def _restore(self, snap: dict, t_end_s: float) -> None:
        s = self.solver
        for k in _SOLVER_ARRAYS:
            setattr(s, k, np.array(snap[f"solver_{k}"], dtype=float))
        for k in _SOLVER_FLOATS:
            setattr(s, k, float(snap[f"solver_{k}"]))
        for k in _SOLVER_OPTIONAL:
            v = float(snap[f"solver_{k}"])
            setattr(s, k, None if math.isnan(v) else v)
        for k in _SOLVER_INTS:
            setattr(s, k, int(snap[f"solver_{k}"]))
        s.J = sp.csc_matrix((snap["J_data"], snap["J_indices"], snap["J_indptr"]), shape=tuple(snap["J_shape"]))
        s.t_bound = t_end_s
        s.status = "running" if s.t < t_end_s else "finished"
        self.system.scales = np.array(snap["scales"], dtype=float)
        self.system.n_rhs, self.system.n_jac = (int(v) for v in snap["system_counts"])
        s.LU = None
        if int(snap["solver_has_LU"]):
            # the factors the uninterrupted run holds: the same matrix, so the same numbers; nlu unchanged
            nlu = s.nlu
            A = sp.csc_matrix((snap["LU_data"], snap["LU_indices"], snap["LU_indptr"]), shape=tuple(snap["J_shape"]))
            s.LU = s.lu(A)
            s.nlu = nlu
        out_t, out_y = np.asarray(snap["out_t"]), np.asarray(snap["out_y"])
        self.ts = [out_t] if out_t.size else []
        self.ys = [out_y] if out_t.size else []
        self.t_eval_i = int(snap["t_eval_i"])
        if out_t.size and self.t_eval_i != np.searchsorted(self.t_eval, out_t[-1], side="right"):
            # a changed output interval: the rows from here on follow the new times
            self.t_eval_i = int(np.searchsorted(self.t_eval, out_t[-1], side="right"))
        status = int(snap["status"])
        self.status = None if (status == -9 or s.status == "running") else status
        if self.events is not None:
            self.g = list(np.asarray(snap["event_g"], dtype=float))
            self.event_count = np.array(snap["event_count"], dtype=float)
            self.t_events = [list(np.asarray(snap[f"event_times_{k}"], dtype=float)) for k in range(len(self.names))]


__all__ = ["BedStepper"]
