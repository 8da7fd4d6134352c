"""One cell of the shaft in one time step: gas from below, the cohorts in the cell, wall loss, kinetics.

The gas temperature T is the root of T_mix(T) - T = 0 (inflow plus the particle-law sources of the
step taken at T, less the wall loss), found by :func:`secant_root` from the cell's last temperature
and slope, else bracketed and solved by Brent. The char's uptake K_j x_j of O2, CO2, H2O is implicit in
the same solve (:func:`implicit_char_mole_fractions`), so no flow is clipped; a negative flow beyond
round-off raises :class:`SolverDivergedError` naming the term and the cell. The equations:
``docs/notes/gasifier1d.md`` (section ``cell``).
"""

from __future__ import annotations

from typing import NamedTuple

import numba as nb
import numpy as np
from scipy.optimize import brentq

from cdmelt.toolkit import particle_laws as pl
from cdmelt.toolkit.particle_laws import R_CHAR_CO2, R_CHAR_H2O, R_CHAR_O2
from cdmelt.toolkit.errors import CdmeltError, ModelRangeError, SolverDivergedError
from cdmelt.reduced.gasifier1d import gas as gasmod
from cdmelt.reduced.gasifier1d.gas import N_SPECIES
from cdmelt.reduced.gasifier1d.cohorts import (CellGas, LawOptions, char_conductance_nb, char_takers_nb, particle_substeps,
                                               step_cohorts_nb)

O2, CO2, CO, H2O, H2 = (gasmod.SPECIES.index(s) for s in ("O2", "CO2", "CO", "H2O", "H2"))


class CellResult(NamedTuple):
    T_K: float
    """Temperature of the mixed gas the solids saw [K]."""
    X: np.ndarray
    F_kg_s: np.ndarray
    """Species flows leaving the cell after the kinetics."""
    H_W: float
    wall_W: float
    gas_props: gasmod.GasProps
    """Properties of the gas the cohorts saw."""
    dm_kg_s: np.ndarray
    """Species sources of the solids [kg/s]."""
    solid_energy_W: float
    melt_ash_kg_s: float
    melt_char_kg_s: float
    melt_enthalpy_W: float
    hA_W_K: float
    evaluations: int


def implicit_char_mole_fractions(a_kmol_s, K):
    """Mole fractions of the cell with the char uptake K_j x_j (model notes); a >= 0, K >= 0."""
    n, N, converged = _implicit_char_moles_nb(np.asarray(a_kmol_s, dtype=float), np.asarray(K, dtype=float))
    if not converged:
        raise SolverDivergedError(f"gasifier1d: implicit char exchange did not converge in 100 iterations "
                                  f"(total moles {N:.6g} kmol/s, uptake coefficients {K})")
    if np.any(n < -1e-12 * n.sum()):   # n = a N/(N + K) >= 0 analytically: anything else is a bug
        raise SolverDivergedError(f"gasifier1d: implicit char exchange gave negative moles {n}")
    return np.maximum(n, 0.0) / n.sum()  # round-off -0.0 only


@nb.njit(cache=True)
def _implicit_char_moles_nb(a_kmol_s, K):
    """The moles leaving the cell with the char uptake (model notes), the total N and whether its
    fixed-point iteration converged (to 1e-15 relative in 100 iterations)."""
    a_sum = a_kmol_s.sum()
    N = a_sum
    x_o2 = x_co2 = x_h2o = 0.0
    converged = False
    for _ in range(100):
        x_o2 = a_kmol_s[O2] / (N + K[R_CHAR_O2])
        x_co2 = (a_kmol_s[CO2] + K[R_CHAR_O2] * x_o2) / (N + K[R_CHAR_CO2])
        x_h2o = a_kmol_s[H2O] / (N + K[R_CHAR_H2O])
        N_new = a_sum + K[R_CHAR_CO2] * x_co2 + K[R_CHAR_H2O] * x_h2o
        if abs(N_new - N) <= 1e-15 * N_new:
            N = N_new
            converged = True
            break
        N = N_new
    n = a_kmol_s.copy()
    n[O2] -= K[R_CHAR_O2] * x_o2
    n[CO2] += K[R_CHAR_O2] * x_o2 - K[R_CHAR_CO2] * x_co2
    n[CO] += 2.0 * K[R_CHAR_CO2] * x_co2 + K[R_CHAR_H2O] * x_h2o
    n[H2O] -= K[R_CHAR_H2O] * x_h2o
    n[H2] += K[R_CHAR_H2O] * x_h2o
    return n, N, converged


class CellSolver:
    """Couples the gas of a cell with its cohorts for one step (model notes)."""

    def __init__(self, params, grid, law_data, classes, mode):
        self.p = params
        self.grid = grid
        self.data = law_data
        self.classes = classes
        self.mode = mode
        self.M = gasmod.molar_masses()
        self.g = gasmod.solution()
        self.slope = np.full(grid.n, -1.0)
        """(n,) d(T_mix - T)/dT [-] of each cell's last solve: the first step of its next root."""

    def _evaluate(self, i, T, F_in, H_in, X_guess, cohorts, dt, new_states, removed, conduction, trial=True):
        p, g, prm = self.p.pressure_Pa, self.g, self.p
        m_in = F_in.sum()
        rho, mu, k, cp, diff = gasmod.properties(g, T, X_guess, p)
        U = m_in / (rho * self.grid.area_m2[i])
        dm = np.zeros(N_SPECIES)
        totals = np.zeros(5)   # gas energy, melt ash, melt char, melt enthalpy, h A of the cell's cohorts

        opts = LawOptions(prm.film_diffusion, prm.slag_latent_J_kg, prm.f_h, self.mode, pl.WATER_BOILING_POINT_K,
                          particle_substeps(dt, prm.particle_substep_s))

        def advance(c, states, counts, which, X):
            d, *rest = step_cohorts_nb(self.data, self.classes[c], states, counts, which, dt,
                                       CellGas(T, X, p, rho, mu, k, cp, U, diff, *conduction), opts, new_states[c],
                                       removed[c])
            dm[:] += d
            totals[:] += rest

        K = np.zeros(3)
        for c, (states, counts, other, char) in enumerate(cohorts):
            if other.size:
                advance(c, states, counts, other, X_guess)
            if char.size:
                K += char_conductance_nb(self.data, self.classes[c], states, counts, char, T, p, rho, mu, k, cp, U,
                                         diff, prm.film_diffusion)
        a = F_in + dm / dt
        gasmod.check_flows(a, "the devolatilization/vaporization sources", i)
        a = a / self.M
        X = implicit_char_mole_fractions(np.maximum(a, 0.0), K)
        for c, (states, counts, _other, char) in enumerate(cohorts):
            if char.size:
                advance(c, states, counts, char, X)
        ge, ma, mc, mH, hA = totals
        F = F_in + dm / dt
        gasmod.check_flows(F, "the char reactions", i)
        r, H, wall = self._balance(i, T, F, H_in, ge / dt, trial)
        props = gasmod.GasProps(rho, mu, k, cp, U, diff)
        return r, (X, F, H, wall, props, dm / dt, ge / dt, ma / dt, mc / dt, mH / dt, hA)

    def _balance(self, i, T, F, H_in, solids_W, trial):
        """T_mix(T) - T of gas flows F with the inflow enthalpy H_in, the solids' energy source and the wall
        loss at T; and that enthalpy flow and wall loss."""
        prm = self.p
        wall = prm.wall_htc_W_m2K * self.grid.wall_area_m2[i] * (T - prm.ambient_T_K)
        H = H_in + solids_W - wall
        h = H / F.sum()
        T_mix = _temperature_extended(self.g, h, F, prm.pressure_Pa) if trial else \
            gasmod.set_HP(self.g, h, F, prm.pressure_Pa, i)
        return T_mix - T, H, wall

    def _evaluate_without_solids(self, i, F_in, H_in, X_guess):
        """:meth:`_evaluate` of a cell that holds no cohorts, as a function of T alone: its flows and mole
        fractions do not depend on T, so they are taken once and only the wall loss and the temperature of the
        enthalpy are evaluated per T (the same operations as :meth:`_evaluate`, so the same root to the bit);
        the gas properties, which only the cohorts use, are taken at the root."""
        F = F_in + 0.0                      # the solids' sources are zero
        gasmod.check_flows(F, "the gas arriving", i)
        X = implicit_char_mole_fractions(np.maximum(F / self.M, 0.0), np.zeros(3))

        def evaluate(T, trial=True):
            if trial:
                return self._balance(i, T, F, H_in, 0.0, True)[0]
            rho, mu, k, cp, diff = gasmod.properties(self.g, T, X_guess, self.p.pressure_Pa)
            U = F_in.sum() / (rho * self.grid.area_m2[i])
            r, H, wall = self._balance(i, T, F, H_in, 0.0, False)
            props = gasmod.GasProps(rho, mu, k, cp, U, diff)
            return r, (X, F, H, wall, props, np.zeros(N_SPECIES), 0.0, 0.0, 0.0, 0.0, 0.0)
        return evaluate

    def solve(self, i, F_in, H_in, T_guess, X_guess, cohorts, dt, new_states, removed, eps_gas,
              conduction=(0.0, 0.0)):
        """Solve cell ``i``; ``cohorts``: per class (states, counts, indices in the cell); ``conduction``: the
        cell's bed-conduction rate [1/s] and target temperature [K] (:class:`.conduction.BedConduction`)."""
        split = []
        for states, counts, sel in cohorts:
            takes = char_takers_nb(states, sel)
            split.append((states, counts, sel[~takes], sel[takes]))
        cohorts = split
        count = [0]
        last = {}
        if any(other.size or char.size for _s, _c, other, char in cohorts):
            def evaluate(T, trial=True):
                out = self._evaluate(i, T, F_in, H_in, X_guess, cohorts, dt, new_states, removed, conduction,
                                     trial=trial)
                last.update(T=T, out=out)
                return out[0] if trial else out
        else:
            evaluate = self._evaluate_without_solids(i, F_in, H_in, X_guess)

        def f(T):
            count[0] += 1
            try:
                return evaluate(T)
            except ModelRangeError as exc:     # a particle law left its range: say where
                raise ModelRangeError(f"gasifier1d cell {i}, gas at {T:.1f} K: {exc}") from None
            except CdmeltError:
                raise
            except Exception as exc:  # a numba-raised ModelRangeError arrives as its class; keep the cell
                raise SolverDivergedError(f"gasifier1d: particle law failed in cell {i}: {exc}") from None

        T0 = min(max(T_guess, 260.0), 5000.0)
        T, slope = secant_root(f, T0, self.slope[i])
        if T is None:     # no convergence from the cell's last slope: bracket and Brent
            lo, hi = _bracket(f, T0, i)
            T = brentq(f, lo, hi, xtol=ROOT_XTOL_K, rtol=ROOT_RTOL)
        else:
            self.slope[i] = slope
        if last.get("T") == T:
            # the last evaluation was at the root (its cohorts' states are the step's): take its results, the
            # mixed gas's temperature checked strictly as the non-trial evaluation would
            _r, (X, F, H, wall, props, dm, ge, ma, mc, mH, hA) = last["out"]
            gasmod.set_HP(self.g, H / F.sum(), F, self.p.pressure_Pa, i)
        else:
            _r, (X, F, H, wall, props, dm, ge, ma, mc, mH, hA) = evaluate(T, trial=False)
            count[0] += 1
        if self.p.homogeneous_reactions:
            tau = eps_gas * self.grid.volume_m3[i] * self.g.density / F.sum()
            F = gasmod.react(F, H / F.sum(), self.p.pressure_Pa, tau, i)
        gasmod.set_HP(self.g, H / F.sum(), F, self.p.pressure_Pa, i)
        return CellResult(T, X, F, H, wall, props, dm, ge, ma, mc, mH, hA, count[0])


ROOT_XTOL_K, ROOT_RTOL = 1e-9, 1e-12
"""Tolerance of the cell temperature root: |T - T_root| <= ROOT_XTOL_K + ROOT_RTOL T."""
ROOT_MAX_EVALUATIONS = 12
"""Secant evaluations before :func:`secant_root` gives up (the caller then brackets and takes Brent)."""
ROOT_MAX_STEP_K = 50.0
"""Longest secant step [K] (:func:`secant_root`: the first root met walking from the last temperature)."""


def secant_root(f, T0, slope, lo_K=255.0, hi_K=5800.0):
    """Root of f(T) = T_mix(T) - T from T0 by secant steps, the first with ``slope`` (the cell's last one).

    Each step is -f(T) / s with s the secant slope of the last two evaluations, at most ROOT_MAX_STEP_K long;
    once f has taken both signs, a step that leaves the bracket is replaced by its midpoint. Converged when
    the next step, with a slope from two evaluations of this root (not the last step's alone), is below
    ROOT_XTOL_K + ROOT_RTOL T: the last point evaluated is returned, so its evaluation is the root's (superlinear
    convergence: its error is well below that step). Returns (T, slope), or (None, None) after
    ROOT_MAX_EVALUATIONS evaluations or where the walk is held at a bound of [lo_K, hi_K] with f != 0 (the
    caller's bracket then raises, naming the cell).

    The steps are short so that, should f have more than one root (where char burns the uniqueness argument
    of the model notes does not hold), the walk stops at the first one from the last temperature, the
    state the cell continues from; a root farther than the walk reaches is left to the caller's bracket and
    Brent.
    """
    lo, hi = -np.inf, np.inf             # f(lo) > 0 > f(hi) once found
    T, fT = T0, f(T0)
    s = slope if slope < 0.0 else -1.0
    measured = False                     # s from two evaluations of this root, not the last step's
    for _ in range(ROOT_MAX_EVALUATIONS):
        if fT == 0.0:
            return T, s
        if fT > 0.0:
            lo = max(lo, T)
        else:
            hi = min(hi, T)
        step = min(max(-fT / s, -ROOT_MAX_STEP_K), ROOT_MAX_STEP_K)
        T_next = min(max(T + step, lo_K), hi_K)
        if not lo < T_next < hi:
            T_next = 0.5 * (lo + hi) if np.isfinite(lo) and np.isfinite(hi) else T_next
        if T_next == T:
            return None, None            # held at a bound of the range with f != 0: no root the walk can reach
        if abs(T_next - T) <= ROOT_XTOL_K + ROOT_RTOL * abs(T) and measured:
            return T, s
        f_next = f(T_next)
        if f_next != fT:
            s_new = (f_next - fT) / (T_next - T)
            if s_new < 0.0:
                s = s_new
                measured = True
        T, fT = T_next, f_next
    return None, None


def _temperature_extended(g, h_J_kg, F, p, lo=255.0, hi=5800.0):
    """Temperature of enthalpy h, extended linearly (c_p at the bound) outside [lo, hi]: the bracket search
    tries temperatures whose mixed gas would leave the range; the root itself is checked strictly."""
    Y = np.maximum(F, 0.0)
    for T_b in (lo, hi):
        g.TPY = T_b, p, Y
        if (T_b == lo and h_J_kg < g.enthalpy_mass) or (T_b == hi and h_J_kg > g.enthalpy_mass):
            return T_b + (h_J_kg - g.enthalpy_mass) / g.cp_mass
    g.HPY = h_J_kg, p, Y
    return g.T


def _bracket(f, T0, cell):
    """Temperatures lo < hi with f(lo) > 0 > f(hi) (f falls with T), searched outward from T0."""
    f0 = f(T0)
    if f0 == 0.0:
        return T0 - 1e-9, T0 + 1e-9
    step = max(abs(f0), 5.0)
    a, fa = T0, f0
    for _ in range(60):
        b = a + step if fa > 0.0 else a - step
        b = min(max(b, 255.0), 5800.0)
        fb = f(b)
        if fa * fb <= 0.0:
            return (a, b) if a < b else (b, a)
        if b in (255.0, 5800.0):
            break
        a, fa = b, fb
        step *= 2.0
    raise SolverDivergedError(f"gasifier1d: no gas temperature balances cell {cell} (last T {b:.1f} K, "
                              f"residual {fb:.3g} K)")
