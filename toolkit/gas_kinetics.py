"""Table 6.2 homogeneous kinetics for numba kernels and a stiff per-cell integrator.

:func:`kinetics_data` reads the Arrhenius constants, orders and
stoichiometry of the 8 global reactions from the Cantera Solution of
``data/gasifier_mechanism.yaml`` (:func:`toolkit.chemistry.gas`; units pinned
there: kmol, m3, s, Ea per mol), so the mechanism file stays the one place.
:func:`react_cells` advances cells over a step dt closed, adiabatic and at
constant pressure: the mixture's absolute enthalpy (sensible + chemical) is
the invariant, T follows from (h, Y), so no heat-release source exists.

Integrator: Rodas3 (Sandu et al., Atmos. Environ. 31 (1997) 3459, the
4-stage, order-3, L-stable, stiffly accurate Rosenbrock method with an
embedded order-2 estimate), with the analytic Jacobian, on the reaction
extents xi_r [kmol/kg]: Y = Y0 + sum_r W nu_r xi_r, so every step changes Y
only along the stoichiometric vectors and elements are conserved to
round-off (one rounding of Y + W nu xi per sub-step) whatever the linear
solves do. Step size from the error estimate
(rtol, atol on Y). A step that would leave a mass fraction below
``-NEGATIVE_FRACTION_CLIP`` is retried with the secant slope c^order / c
for the factors of order < 1 in the Jacobian (a W-method step, positive for
a consumed reactant at any step length; the error estimate still decides),
and if it still would, the trace that runs out (its whole loss within
10 atol) is used up by an explicit step of the current rates to the instant
it hits 0 (along the extents, so elements stay conserved); else the step is
shortened. Values in ``[-NEGATIVE_FRACTION_CLIP, 0)`` are set to 0.

Exhausted reactants: concentrations enter at max(c, 0), and every
concentration factor of order below 1 (CO oxidation's O2^0.25 and H2O^0.5,
CH4^0.3, benzene's C6H6^-0.1, and the order-0 H2O of steam cracking, which
Cantera would let run into negative steam) is c^order above
``RAMP_CONCENTRATION_KMOL_M3`` and falls linearly to 0 below it, so each rate
is Lipschitz and stops when a reactant it consumes is gone. Above that
concentration the rates are Cantera's to round-off.

Cells run on threads (``n_threads``; the kernel releases the GIL), each cell
independently, so the result does not depend on the thread count.
"""

from __future__ import annotations

import math
from concurrent.futures import ThreadPoolExecutor
from functools import lru_cache
from typing import NamedTuple

import numba as nb
import numpy as np

from cdmelt.toolkit import chemistry
from cdmelt.toolkit.errors import ConfigError, SolverDivergedError
from cdmelt.toolkit.gas_thermo import (
    N_SPECIES,
    SPECIES,
    GasThermoData,
    checked_mass_fractions,
    checked_pressure,
    checked_temperature,
    density_kg_m3_nb,
    gas_thermo_data,
    mean_molar_mass_kg_kmol_nb,
    mixture_enthalpy_J_kg_nb,
    species_cp_h_nb,
    temperature_from_enthalpy_nb,
)

RAMP_CONCENTRATION_KMOL_M3 = 1e-14
"""Below this concentration a factor of order < 1 is linear in c (mole fraction ~1e-12 at 1 atm, 1500 K)."""
NEGATIVE_FRACTION_CLIP = 1e-18
"""Mass fractions in [-this, 0) after a step are set to 0; below it the step is rejected."""

FACTOR_NONE = 0
FACTOR_POWER = 1
FACTOR_RAMPED = 2
"""Kinds of concentration factor: absent, c^order (order >= 1), ramped c^order (order < 1)."""

STATUS_OK = 0
STATUS_TOO_MANY_STEPS = 1
STATUS_STEP_TOO_SMALL = 2
STATUS_TEMPERATURE_RANGE = 3
STATUS_NOT_FINITE = 4
STATUS_MESSAGES = (
    "ok",
    "more sub-steps than max_substeps",
    "sub-step below min_substep_s",
    "temperature from (h, Y) outside 200-6000 K",
    "non-finite rates",
)
"""What each status of :func:`react_cells` means (index = status)."""


class KineticsData(NamedTuple):
    """The mechanism's reactions as arrays (built by :func:`kinetics_data`); shapes (species, reactions)."""

    thermo: GasThermoData
    stoich_kg_kmol: np.ndarray
    """W_k nu_kr: mass of species k made per kmol of reaction r [kg/kmol], shape (8, 8)."""
    pre_exponential: np.ndarray
    """A_r in kmol, m3, s units, shape (8,)."""
    temperature_exponent: np.ndarray
    """b_r, shape (8,)."""
    activation_temperature_K: np.ndarray
    """E_r / R [K], shape (8,)."""
    order: np.ndarray
    """Concentration order of species k in reaction r, shape (8, 8)."""
    factor_kind: np.ndarray
    """``FACTOR_*`` of species k in reaction r (int64), shape (8, 8)."""
    ramp_kmol_m3: float


class ChemistrySettings(NamedTuple):
    """Tolerances and limits of the per-cell integrator.

    The default tolerances are those at which the closed-cell tests hold every
    mass fraction within 1e-4 and T within 1 K of Cantera with a margin.
    """

    rtol: float = 1e-5
    """Relative tolerance on each mass fraction per sub-step."""
    atol: float = 1e-9
    """Absolute tolerance on each mass fraction per sub-step."""
    max_substeps: int = 20000
    """Accepted plus rejected sub-steps allowed per cell and call."""
    min_substep_s: float = 1e-16
    """A sub-step shorter than this (unless it ends the step) stops the cell with a status."""
    first_substep_s: float = 1e-7
    """First trial sub-step [s] (later calls may pass the last accepted one)."""


@lru_cache(maxsize=1)
def kinetics_data() -> KineticsData:
    """The :class:`KineticsData` of the mechanism's 8 irreversible Arrhenius reactions."""
    g = chemistry.gas()
    thermo = gas_thermo_data()
    n_r = g.n_reactions
    nu = g.product_stoich_coeffs - g.reactant_stoich_coeffs
    reactant = g.reactant_stoich_coeffs
    A, b, Ta = np.empty(n_r), np.empty(n_r), np.empty(n_r)
    order = np.zeros((N_SPECIES, n_r))
    kind = np.zeros((N_SPECIES, n_r), dtype=np.int64)
    for r, reaction in enumerate(g.reactions()):
        if reaction.reversible or reaction.reaction_type != "Arrhenius":
            raise ConfigError(f"reaction {reaction.equation!r}: only irreversible Arrhenius reactions "
                              f"are supported (got reversible={reaction.reversible}, "
                              f"type {reaction.reaction_type})")
        A[r] = reaction.rate.pre_exponential_factor
        b[r] = reaction.rate.temperature_exponent
        Ta[r] = reaction.rate.activation_energy / thermo.gas_constant_J_kmolK
        orders = dict(reaction.orders) or dict(reaction.reactants)
        for k, s in enumerate(SPECIES):
            o = float(orders.get(s, 0.0))
            order[k, r] = o
            if o >= 1.0:
                kind[k, r] = FACTOR_POWER
            elif o != 0.0 or reactant[k, r] > 0.0:
                kind[k, r] = FACTOR_RAMPED
    stoich = nu * thermo.molar_mass_kg_kmol[:, None]
    return KineticsData(thermo, np.ascontiguousarray(stoich), A, b, Ta, order, kind,
                        RAMP_CONCENTRATION_KMOL_M3)


def element_mass_matrix():
    """Mass of element e per kg of species k [kg/kg], shape (4, 8), elements in the mechanism's order."""
    g = chemistry.gas()
    return np.array([[g.n_atoms(s, e) * g.atomic_weight(e) / g.molecular_weights[k]
                      for k, s in enumerate(SPECIES)] for e in g.element_names])


# --- rates (numba) ----------------------------------------------------------------------


@nb.njit(cache=True)
def _factor_nb(kind, order, c, ramp, secant=False):
    """Concentration factor and its derivative d/dc (``secant``: the slope f(c)/c for orders < 1)."""
    if kind == FACTOR_NONE:
        return 1.0, 0.0
    if kind == FACTOR_POWER:
        if c <= 0.0:
            return 0.0, (1.0 if order == 1.0 else 0.0)
        if order == 1.0:
            return c, 1.0
        v = c ** order
        return v, order * v / c
    slope = ramp ** (order - 1.0)
    if c >= ramp:
        v = c ** order
        return v, (v / c if secant else order * v / c)
    if c <= 0.0:
        return 0.0, slope
    return slope * c, slope


@nb.njit(cache=True)
def _rate_constant_nb(kin, r, T_K):
    """A T^b exp(-E/(R T)) of reaction r."""
    k = kin.pre_exponential[r] * math.exp(-kin.activation_temperature_K[r] / T_K)
    b = kin.temperature_exponent[r]
    return k if b == 0.0 else k * T_K ** b


@nb.njit(cache=True)
def _concentrations_nb(kin, T_K, Y, p_Pa, c):
    rho = density_kg_m3_nb(kin.thermo, T_K, Y, p_Pa)
    for k in range(Y.shape[0]):
        c[k] = rho * max(Y[k], 0.0) / kin.thermo.molar_mass_kg_kmol[k]
    return rho


@nb.njit(cache=True)
def rates_of_progress_nb(kin, T_K, Y, p_Pa, q):
    """Fill q [kmol/(m3 s)] with the rate of each reaction at (T, Y, p); returns the density [kg/m3]."""
    n_s, n_r = kin.order.shape
    c = np.empty(n_s)
    rho = _concentrations_nb(kin, T_K, Y, p_Pa, c)
    for r in range(n_r):
        v = _rate_constant_nb(kin, r, T_K)
        for k in range(n_s):
            if kin.factor_kind[k, r] != FACTOR_NONE:
                v *= _factor_nb(kin.factor_kind[k, r], kin.order[k, r], c[k], kin.ramp_kmol_m3)[0]
        q[r] = v
    return rho


@nb.njit(cache=True)
def mass_production_nb(kin, T_K, Y, p_Pa, omega):
    """Fill omega [kg/(m3 s)] with each species' net mass production rate; returns the density."""
    n_s, n_r = kin.order.shape
    q = np.empty(n_r)
    rho = rates_of_progress_nb(kin, T_K, Y, p_Pa, q)
    for k in range(n_s):
        s = 0.0
        for r in range(n_r):
            s += kin.stoich_kg_kmol[k, r] * q[r]
        omega[k] = s
    return rho


@nb.njit(cache=True)
def _extent_rates_nb(kin, T_K, Y, p_Pa, g):
    """g_r = q_r / rho [kmol/(kg s)], the rate of the extent per unit mass."""
    rho = rates_of_progress_nb(kin, T_K, Y, p_Pa, g)
    for r in range(g.shape[0]):
        g[r] /= rho


@nb.njit(cache=True)
def _extent_jacobian_nb(kin, T_K, Y, p_Pa, g, J, work, secant=False):
    """Fill g (extent rates) and J = dg/dxi at constant p and h (T follows Y), shape (8, 8).

    dg/dY at fixed T plus dg/dT times dT/dY_j = -h_j / c_p, then times the
    stoichiometric matrix. ``work`` has shape (4, 8) (species scratch).
    ``secant``: each factor c^order of order < 1 enters with the slope
    c^order / c instead of its derivative, which makes the linearly implicit
    consumption of a reactant y / (1 + h rate / y) > 0 at any step (the exact
    derivative, order c^order / c, overshoots to (1 - 1/order) y as h grows).
    """
    th = kin.thermo
    n_s, n_r = kin.order.shape
    c = work[0]
    cp_k = work[1]
    h_k = work[2]
    dq_dc = work[3]
    rho = _concentrations_nb(kin, T_K, Y, p_Pa, c)
    W_mean = mean_molar_mass_kg_kmol_nb(th, Y)
    species_cp_h_nb(th, T_K, cp_k, h_k)
    cp = 0.0
    for k in range(n_s):
        cp += Y[k] * cp_k[k]
    G = np.zeros((n_r, n_s))
    for r in range(n_r):
        k_r = _rate_constant_nb(kin, r, T_K)
        q = k_r
        for k in range(n_s):
            dq_dc[k] = k_r
        for k in range(n_s):
            kind = kin.factor_kind[k, r]
            if kind == FACTOR_NONE:
                continue
            v, dv = _factor_nb(kind, kin.order[k, r], c[k], kin.ramp_kmol_m3, secant)
            q *= v
            for j in range(n_s):
                dq_dc[j] *= dv if j == k else v
        for k in range(n_s):
            if kin.factor_kind[k, r] == FACTOR_NONE:
                dq_dc[k] = 0.0
        g[r] = q / rho
        c_dq = 0.0
        for k in range(n_s):
            c_dq += c[k] * dq_dc[k]
        dg_dT = (q * (kin.temperature_exponent[r] / T_K + kin.activation_temperature_K[r] / (T_K * T_K))
                 - c_dq / T_K + q / T_K) / rho
        for j in range(n_s):
            Wj = th.molar_mass_kg_kmol[j]
            G[r, j] = dq_dc[j] / Wj + W_mean / (rho * Wj) * (q - c_dq) - dg_dT * h_k[j] / cp
    for r in range(n_r):
        for s in range(n_r):
            v = 0.0
            for j in range(n_s):
                v += G[r, j] * kin.stoich_kg_kmol[j, s]
            J[r, s] = v


# --- small dense LU (numba) -------------------------------------------------------------


@nb.njit(cache=True)
def _lu_factor_nb(M, piv):
    """In-place LU with partial pivoting; False if a pivot is zero or not finite."""
    n = M.shape[0]
    for i in range(n):
        p = i
        big = abs(M[i, i])
        for r in range(i + 1, n):
            if abs(M[r, i]) > big:
                big = abs(M[r, i])
                p = r
        if not (big > 0.0) or not math.isfinite(big):
            return False
        piv[i] = p
        if p != i:
            for col in range(n):
                tmp = M[i, col]
                M[i, col] = M[p, col]
                M[p, col] = tmp
        for r in range(i + 1, n):
            f = M[r, i] / M[i, i]
            M[r, i] = f
            for col in range(i + 1, n):
                M[r, col] -= f * M[i, col]
    return True


@nb.njit(cache=True)
def _lu_solve_nb(M, piv, b):
    n = M.shape[0]
    for i in range(n):
        p = piv[i]
        if p != i:
            tmp = b[i]
            b[i] = b[p]
            b[p] = tmp
    for i in range(n):
        for col in range(i):
            b[i] -= M[i, col] * b[col]
    for i in range(n - 1, -1, -1):
        for col in range(i + 1, n):
            b[i] -= M[i, col] * b[col]
        b[i] /= M[i, i]


# --- Rodas3 (Sandu et al. 1997) ---------------------------------------------------------

RODAS3_GAMMA = 0.5
RODAS3_A = np.array([[0.0, 0.0, 0.0], [2.0, 0.0, 0.0], [2.0, 0.0, 1.0]])
"""Stage-value coefficients a_ij of stages 2-4 (rows) on the increments of stages 1-3."""
RODAS3_C = np.array([[4.0, 0.0, 0.0], [1.0, -1.0, 0.0], [1.0, -1.0, -8.0 / 3.0]])
"""Coupling coefficients c_ij / h of stages 2-4 on the increments of stages 1-3."""
RODAS3_M = np.array([2.0, 0.0, 1.0, 1.0])
"""Weights of the order-3 solution."""
RODAS3_E = np.array([0.0, 0.0, 0.0, 1.0])
"""Weights of the error estimate (order-3 minus order-2 solution)."""
RODAS3_NEW_F = np.array([False, False, True, True])
"""Stages that evaluate the right-hand side anew (stage 2 reuses stage 1's)."""
RODAS3_ERROR_ORDER = 3.0


class RodasWork(NamedTuple):
    """Scratch arrays of one Rodas3 step (built by :func:`rodas_work_nb`)."""

    g0: np.ndarray
    """Extent rates at the step's start, shape (reactions,)."""
    J: np.ndarray
    """Their Jacobian d g / d xi at constant p and h, shape (reactions, reactions)."""
    Y_new: np.ndarray
    err_Y: np.ndarray
    """Mass fractions at the step's end and their error estimate, shape (species,)."""
    K: np.ndarray
    """Stage increments of the extents, shape (4, reactions)."""
    M: np.ndarray
    """LU factors of I / (gamma h) - J."""
    piv: np.ndarray
    g: np.ndarray
    xi: np.ndarray
    Ys: np.ndarray
    species_scratch: np.ndarray
    """Shape (4, species), for the Jacobian."""


@nb.njit(cache=True)
def rodas_work_nb(n_species, n_reactions):
    """A fresh :class:`RodasWork`."""
    return RodasWork(np.empty(n_reactions), np.empty((n_reactions, n_reactions)), np.empty(n_species),
                     np.empty(n_species), np.empty((4, n_reactions)), np.empty((n_reactions, n_reactions)),
                     np.empty(n_reactions, dtype=np.int64), np.empty(n_reactions), np.empty(n_reactions),
                     np.empty(n_species), np.empty((4, n_species)))


@nb.njit(cache=True)
def _species_from_extents_nb(kin, Y, dxi, out):
    n_s, n_r = kin.stoich_kg_kmol.shape
    for k in range(n_s):
        v = Y[k]
        for r in range(n_r):
            v += kin.stoich_kg_kmol[k, r] * dxi[r]
        out[k] = v


@nb.njit(cache=True)
def _rodas3_step_nb(kin, Y, T_K, p_Pa, h_J_kg, step_s, w):
    """One Rodas3 step of length step_s from (Y, T) with ``w.g0``, ``w.J`` at (Y, T) filled.

    Fills ``w.Y_new`` and ``w.err_Y``; returns a ``STATUS_*``.
    """
    g0, J, Y_new, err_Y, K, M, piv, g, xi, Ys = w.g0, w.J, w.Y_new, w.err_Y, w.K, w.M, w.piv, w.g, w.xi, w.Ys
    n_r = g0.shape[0]
    inv = 1.0 / (RODAS3_GAMMA * step_s)
    for r in range(n_r):
        for s in range(n_r):
            M[r, s] = -J[r, s]
        M[r, r] += inv
    if not _lu_factor_nb(M, piv):
        return STATUS_NOT_FINITE
    T_stage = T_K
    for r in range(n_r):
        g[r] = g0[r]
    for i in range(4):
        if i > 0 and RODAS3_NEW_F[i]:
            for r in range(n_r):
                v = 0.0
                for j in range(i):
                    v += RODAS3_A[i - 1, j] * K[j, r]
                xi[r] = v
            _species_from_extents_nb(kin, Y, xi, Ys)
            T_stage, ok = temperature_from_enthalpy_nb(kin.thermo, h_J_kg, Ys, T_stage)
            if not ok:
                return STATUS_TEMPERATURE_RANGE
            _extent_rates_nb(kin, T_stage, Ys, p_Pa, g)
        for r in range(n_r):
            v = g[r]
            for j in range(i):
                v += RODAS3_C[i - 1, j] / step_s * K[j, r]
            K[i, r] = v
        _lu_solve_nb(M, piv, K[i])
    for r in range(n_r):
        v = 0.0
        e = 0.0
        for i in range(4):
            v += RODAS3_M[i] * K[i, r]
            e += RODAS3_E[i] * K[i, r]
        xi[r] = v
        g[r] = e
    _species_from_extents_nb(kin, Y, xi, Y_new)
    zero = np.zeros_like(Y)
    _species_from_extents_nb(kin, zero, g, err_Y)
    return STATUS_OK


@nb.njit(cache=True)
def _exhaustion_time_nb(kin, Y, g0, max_time_s, max_change):
    """Time until the first species with a net loss runs out at the rates g0, if short and small.

    Returns tau > 0 when tau <= max_time_s and no mass fraction changes by
    more than max_change over it; else 0.
    """
    n_s, n_r = kin.stoich_kg_kmol.shape
    tau = max_time_s
    found = False
    for k in range(n_s):
        rate = 0.0
        for r in range(n_r):
            rate += kin.stoich_kg_kmol[k, r] * g0[r]
        if Y[k] > 0.0 and rate < 0.0 and Y[k] / -rate <= tau:
            tau = Y[k] / -rate
            found = True
    if not found:
        return 0.0
    for k in range(n_s):
        rate = 0.0
        for r in range(n_r):
            rate += kin.stoich_kg_kmol[k, r] * g0[r]
        if abs(rate) * tau > max_change:
            return 0.0
    return tau


@nb.njit(cache=True)
def _exhaust_nb(kin, Y, g0, tau, scratch):
    """Advance Y in place along the extents g0 tau (explicit); the species that runs out is set to 0.

    The one that runs out comes within round-off of 0 (by the choice of tau);
    it and any other value in [-NEGATIVE_FRACTION_CLIP, 0) become 0.
    """
    n_s, n_r = kin.stoich_kg_kmol.shape
    xi = np.empty(n_r)
    for r in range(n_r):
        xi[r] = g0[r] * tau
    _species_from_extents_nb(kin, Y, xi, scratch)
    for k in range(n_s):
        v = scratch[k]
        if v < 0.0 or (Y[k] > 0.0 and v <= 4.0 * np.finfo(np.float64).eps * Y[k]):
            v = 0.0
        Y[k] = v


@nb.njit(cache=True)
def integrate_cell_nb(kin, settings, Y0, T0_K, p_Pa, dt_s, first_step_s, Y_out):
    """Advance one closed adiabatic constant-pressure cell over dt_s.

    Returns ``(T_K, accepted_substeps, rejected_substeps, status, next_step_s)``
    (the sub-step the error control proposes next, not cut to the step's end);
    ``Y_out`` (shape (8,)) receives the mass fractions. On a status other than
    ``STATUS_OK`` the state returned is the last accepted one (finite).
    """
    n_s = Y0.shape[0]
    n_r = kin.stoich_kg_kmol.shape[1]
    h_mix = mixture_enthalpy_J_kg_nb(kin.thermo, T0_K, Y0)
    Y = Y0.copy()
    T = T0_K
    w = rodas_work_nb(n_s, n_r)
    Y_new, err_Y, g0 = w.Y_new, w.err_Y, w.g0
    t = 0.0
    step = min(first_step_s, dt_s)
    accepted = 0
    rejected = 0
    status = STATUS_OK
    last_rejected = False
    cause = STATUS_STEP_TOO_SMALL
    secant = False
    next_step = step
    while t < dt_s:
        if accepted + rejected >= settings.max_substeps:
            status = STATUS_TOO_MANY_STEPS
            break
        remaining = dt_s - t
        last = step >= remaining * (1.0 - 1e-12)
        if last:
            step = remaining
        elif step < settings.min_substep_s:
            status = cause
            break
        _extent_jacobian_nb(kin, T, Y, p_Pa, g0, w.J, w.species_scratch, secant)
        finite = True
        for r in range(n_r):
            if not math.isfinite(g0[r]):
                finite = False
        if not finite:
            status = STATUS_NOT_FINITE
            break
        code = _rodas3_step_nb(kin, Y, T, p_Pa, h_mix, step, w)
        factor = 0.25
        accept = False
        cause = code if code != STATUS_OK else STATUS_STEP_TOO_SMALL
        if code == STATUS_OK:
            norm = 0.0
            for k in range(n_s):
                sc = settings.atol + settings.rtol * max(abs(Y[k]), abs(Y_new[k]))
                norm += (err_Y[k] / sc) ** 2
            norm = math.sqrt(norm / n_s)
            if math.isfinite(norm):
                factor = min(6.0, max(0.2, 0.9 * max(norm, 1e-10) ** (-1.0 / RODAS3_ERROR_ORDER)))
                accept = norm <= 1.0
                if accept:
                    worst = 1.0
                    for k in range(n_s):
                        if Y_new[k] < -NEGATIVE_FRACTION_CLIP:
                            accept = False
                            theta = Y[k] / (Y[k] - Y_new[k])
                            worst = min(worst, theta)
                    if not accept:
                        factor = max(0.1, min(0.5, 0.9 * worst))
                        if not secant:
                            secant = True
                            factor = 1.0
                        else:
                            tau = _exhaustion_time_nb(kin, Y, g0, min(step, dt_s - t), 10.0 * settings.atol)
                            if tau > 0.0:
                                _exhaust_nb(kin, Y, g0, tau, w.Ys)
                                T, ok = temperature_from_enthalpy_nb(kin.thermo, h_mix, Y, T)
                                if not ok:
                                    status = STATUS_TEMPERATURE_RANGE
                                    break
                                t = min(t + tau, dt_s)
                                accepted += 1
                                secant = False
                                continue
        if accept:
            secant = False
            for k in range(n_s):
                Y[k] = max(0.0, Y_new[k])
            T, ok = temperature_from_enthalpy_nb(kin.thermo, h_mix, Y, T)
            if not ok:
                status = STATUS_TEMPERATURE_RANGE
                break
            t = dt_s if last else t + step
            accepted += 1
            if last_rejected:
                factor = min(factor, 1.0)
            last_rejected = False
            next_step = step * factor
            if not last:
                step = next_step
        else:
            rejected += 1
            last_rejected = True
            if factor < 1.0:
                step *= min(factor, 0.5)
    for k in range(n_s):
        Y_out[k] = Y[k]
    return T, accepted, rejected, status, (next_step if status == STATUS_OK else step)


@nb.njit(cache=True, nogil=True)
def react_cells_nb(kin, settings, Y, T_K, p_Pa, dt_s, first_step_s, out):
    """:func:`integrate_cell_nb` over cells ``out.first_cell`` to ``out.stop_cell - 1``; releases the GIL.

    ``first_step_s`` (n,) is overwritten with each cell's proposed next sub-step.
    """
    for i in range(out.first_cell, out.stop_cell):
        T_new, acc, rej, st, last = integrate_cell_nb(kin, settings, Y[i], T_K[i], p_Pa[i], dt_s,
                                                      first_step_s[i], out.Y[i])
        out.T_K[i] = T_new
        out.substeps[i] = acc + rej
        out.status[i] = st
        first_step_s[i] = last


class CellOutput(NamedTuple):
    """Output arrays of :func:`react_cells_nb` and the cells it fills."""

    first_cell: int
    stop_cell: int
    Y: np.ndarray
    T_K: np.ndarray
    substeps: np.ndarray
    status: np.ndarray


def _run_threads(kin, settings, Y, T, p, dt_s, first, Y_out, T_out, substeps, status, n_threads):
    n = Y.shape[0]
    n_threads = max(1, min(n_threads, n))
    bounds = np.linspace(0, n, n_threads + 1).astype(int)
    outs = [CellOutput(int(bounds[j]), int(bounds[j + 1]), Y_out, T_out, substeps, status)
            for j in range(n_threads)]
    if n_threads == 1:
        react_cells_nb(kin, settings, Y, T, p, dt_s, first, outs[0])
        return
    with ThreadPoolExecutor(n_threads) as pool:
        for f in [pool.submit(react_cells_nb, kin, settings, Y, T, p, dt_s, first, o) for o in outs]:
            f.result()


class ReactedCells(NamedTuple):
    """What :func:`react_cells` returns (cells along the first axis)."""

    Y: np.ndarray
    """Mass fractions after the step, shape (n, 8), ``SPECIES`` order."""
    T_K: np.ndarray
    """Temperatures after the step, shape (n,)."""
    substeps: np.ndarray
    """Accepted + rejected sub-steps of each cell (int64)."""
    status: np.ndarray
    """``STATUS_*`` of each cell (0 = ok), int64."""
    last_substep_s: np.ndarray
    """Sub-step each cell's error control proposes next: a good ``first_substep_s`` for its next call."""


def react_cells(Y, T_K, p_Pa, dt_s, settings=None, first_substep_s=None,
                raise_on_failure=True, n_threads=None) -> ReactedCells:
    """Advance n closed adiabatic constant-pressure cells of the mechanism over dt_s.

    Parameters
    ----------
    Y : array_like, shape (n, 8) or (8,)
        Mass fractions in ``SPECIES`` order, >= 0, summing to 1 within 1e-6;
        used as given (not renormalised), so each cell's element masses and
        enthalpy are those it came with.
    T_K : float or array_like, shape (n,)
        Temperatures, 200-6000 K.
    p_Pa : float or array_like, shape (n,)
        Constant pressure of each cell [Pa].
    dt_s : float
        Step [s], > 0.
    settings : ChemistrySettings, optional
        Default ``ChemistrySettings()``.
    first_substep_s : array_like, shape (n,), optional
        First trial sub-step per cell (default ``settings.first_substep_s``).
    raise_on_failure : bool
        True: a cell with a status other than ok raises SolverDivergedError
        naming the cell; False: the status array reports it.
    n_threads : int, optional
        Threads sharing the cells (default numba's thread count); the
        kernel releases the GIL.

    Returns
    -------
    ReactedCells
        Never NaN: a failed cell keeps its last accepted (finite) state.
    """
    Y = np.atleast_2d(checked_mass_fractions(Y))
    n = Y.shape[0]
    T = np.ascontiguousarray(np.broadcast_to(np.atleast_1d(checked_temperature(T_K)), (n,)), dtype=float)
    p = np.ascontiguousarray(np.broadcast_to(np.atleast_1d(checked_pressure(p_Pa)), (n,)), dtype=float)
    if not (np.isfinite(dt_s) and dt_s > 0.0):
        raise ConfigError(f"chemistry step dt_s = {dt_s}, must be finite and > 0")
    settings = ChemistrySettings() if settings is None else settings
    _check_settings(settings)
    Y = np.ascontiguousarray(Y)
    first = np.full(n, settings.first_substep_s) if first_substep_s is None else \
        np.array(np.broadcast_to(first_substep_s, (n,)), dtype=float)
    Y_out, T_out = np.empty_like(Y), np.empty(n)
    substeps, status = np.empty(n, dtype=np.int64), np.empty(n, dtype=np.int64)
    _run_threads(kinetics_data(), settings, Y, T, p, float(dt_s), first, Y_out, T_out, substeps, status,
                 nb.get_num_threads() if n_threads is None else int(n_threads))
    if raise_on_failure and np.any(status != STATUS_OK):
        i = int(np.flatnonzero(status != STATUS_OK)[0])
        raise SolverDivergedError(
            f"chemistry failed in cell {i}: {STATUS_MESSAGES[status[i]]} (T0 = {T[i]} K, "
            f"Y0 = {dict(zip(SPECIES, np.round(Y[i], 6)))}, dt = {dt_s} s, {substeps[i]} sub-steps)")
    return ReactedCells(Y_out, T_out, substeps, status, first)


def _check_settings(settings):
    for key in ("rtol", "atol", "min_substep_s", "first_substep_s"):
        value = getattr(settings, key)
        if not (np.isfinite(value) and value > 0.0):
            raise ConfigError(f"chemistry setting {key} = {value}, must be finite and > 0")
    if not settings.rtol < 1.0:
        raise ConfigError(f"chemistry setting rtol = {settings.rtol}, must be in (0, 1)")
    if int(settings.max_substeps) < 1:
        raise ConfigError(f"chemistry setting max_substeps = {settings.max_substeps}, must be >= 1")
