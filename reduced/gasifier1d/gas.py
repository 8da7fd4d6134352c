"""Gas-phase tools of the 1D gasifier: tuyere gas, properties, temperature from enthalpy, homogeneous kinetics.

Species flows F_k [kg/s] and absolute enthalpy flows H [W] on the NASA
basis of the particle ledger. The homogeneous Table 6.2 kinetics of a cell is
a constant-pressure adiabatic batch (Cantera) over the gas residence time of
the cell; its result is corrected onto the elements it started with
(:func:`conserve_elements`, the integrator conserves them only to its
tolerance) and the temperature follows from the conserved enthalpy, so the
reactions move no element and no energy.
"""

from __future__ import annotations

from functools import lru_cache
from typing import NamedTuple

import cantera as ct
import numba as nb
import numpy as np

from cdmelt.toolkit import chemistry
from cdmelt.toolkit.errors import SolverDivergedError
from cdmelt.toolkit.gasmix import SPECIES
from cdmelt.reduced.gasifier1d.grid import zone_fractions
from cdmelt.toolkit.composition import NORMAL_P_PA, NORMAL_T_K

O2, N2 = SPECIES.index("O2"), SPECIES.index("N2")
CHAR_REACTANTS = np.array([SPECIES.index(s) for s in ("O2", "CO2", "H2O")])

N_SPECIES = len(SPECIES)
"""Gas species of the flow and mole-fraction arrays, in the order of ``SPECIES``."""


class GasProps(NamedTuple):
    """Properties of the gas a cell's cohorts see (SI units)."""
    rho_kg_m3: float
    mu_Pa_s: float
    k_W_mK: float
    cp_J_kgK: float
    u_superficial_m_s: float
    diff_m2_s: np.ndarray
    """(3,) mixture diffusivities of O2, CO2, H2O."""


PROPS_FIELDS = GasProps._fields[:5]
"""Columns of a (cells, ``N_PROPS``) array of the scalar :class:`GasProps` fields."""
N_PROPS = len(PROPS_FIELDS)
PROP_RHO, PROP_MU, PROP_K, PROP_CP, PROP_U = range(N_PROPS)

NEGATIVE_ROUNDOFF = 1e-10
"""Negative mass fraction (or relative species flow) accepted as integration and projection round-off: it is
kept as it is (no mass is moved); beyond it the batch is redone with the limiter, or the step raises."""


@lru_cache(maxsize=1)
def solution() -> ct.Solution:
    return ct.Solution(str(chemistry.mechanism_path()))


@lru_cache(maxsize=1)
def molar_masses() -> np.ndarray:
    return np.array(solution().molecular_weights)


@lru_cache(maxsize=1)
def _element_matrix():
    g = solution()
    return np.array([[g.n_atoms(s, el) for s in SPECIES] for el in ("C", "H", "O", "N")], dtype=float)


@lru_cache(maxsize=1)
def _carried_elements():
    """(4,) bool: the elements some species carries."""
    return np.abs(_element_matrix()).sum(axis=1) > 0.0


def conserve_elements(n0, n):
    """Species moles n corrected to carry exactly the elements of n0 (the integrator conserves them only to
    its tolerance): the least change weighted by the amounts, n - W E^T (E W E^T)^-1 E (n - n0), W = diag(n),
    so a species that is nearly absent is not pushed negative."""
    return _conserve_elements_nb(_element_matrix(), _carried_elements(), np.asarray(n0, dtype=float),
                                 np.asarray(n, dtype=float))


@nb.njit(cache=True)
def _conserve_elements_nb(E, keep, n0, n):
    """:func:`conserve_elements` on plain arrays (E: elements x species; ``keep``: the elements some species
    carries); the weighted normal equations by least squares (a species-free element leaves them singular)."""
    r = E @ (n - n0)
    W = np.maximum(n, 0.0) + 1e-300
    A = (E * W) @ E.T
    rows = np.flatnonzero(keep)
    lam = np.zeros(E.shape[0])
    if rows.size:
        sub = np.empty((rows.size, rows.size))
        for a in range(rows.size):
            for b in range(rows.size):
                sub[a, b] = A[rows[a], rows[b]]
        lam[rows] = np.linalg.lstsq(sub, r[rows], rcond=np.finfo(np.float64).eps * rows.size)[0]
    return n - W * (E.T @ lam)


def main_tuyere_shares(params, grid):
    """(n,) share of the main-tuyere gas entering each cell: uniform per volume from the main tuyeres up to
    ``main_tuyere_blast_height_m`` above them (all in the bottom cell at 0)."""
    z_main = params.main_tuyere_height_m
    return zone_fractions(params, grid, z_main, z_main + params.main_tuyere_blast_height_m)


def tuyere_flows(params, grid):
    """Injected species mass flows [kg/s] per cell, (n, 8), and their enthalpy flows [W], (n,).

    The main-tuyere gas enters uniformly over the bed volume from the main tuyeres up to
    ``main_tuyere_blast_height_m`` above them (the height over which the tuyere jets spread into the burden,
    ASSUMED; 0 puts it all into the bottom cell); the secondary air enters the cell holding its tuyere level.
    """
    g = solution()
    F = np.zeros((grid.n, len(SPECIES)))
    kmol_per_Nm3 = NORMAL_P_PA / (ct.gas_constant * NORMAL_T_K)
    M = molar_masses()
    main = main_tuyere_shares(params, grid)
    secondary = zone_fractions(params, grid, params.secondary_tuyere_height_m, params.secondary_tuyere_height_m)
    for share, Nm3_h, x_O2 in ((main, params.main_tuyere_Nm3_h, params.main_tuyere_O2_mole_fraction),
                               (secondary, params.secondary_tuyere_Nm3_h, params.secondary_air_O2_mole_fraction)):
        kmol_s = Nm3_h / 3600.0 * kmol_per_Nm3
        F[:, O2] += share * (kmol_s * x_O2 * M[O2])
        F[:, N2] += share * (kmol_s * (1.0 - x_O2) * M[N2])
    g.TP = params.tuyere_gas_T_K, params.pressure_Pa
    h_species = g.partial_molar_enthalpies / M
    return F, F @ h_species


def check_flows(F, what, cell):
    """Raise when a species flow is negative beyond round-off (a term took more than the gas held)."""
    if F.min() >= 0.0:      # nothing negative: nothing to check (the floor is below 0)
        return
    floor = -NEGATIVE_ROUNDOFF * max(float(np.abs(F).sum()), 1e-30)
    bad = np.flatnonzero(F < floor)
    if bad.size:
        k = bad[0]
        raise SolverDivergedError(f"gasifier1d: {what} drives the {SPECIES[k]} flow negative in cell {cell} "
                                  f"({F[k]:.3g} kg/s)")


def set_HP(g, h_J_kg, F, p, cell):
    """Set the gas to enthalpy h and the composition of the flows F; raise outside [250, 5900] K."""
    try:
        g.HPY = h_J_kg, p, np.maximum(F, 0.0)   # Cantera's view only: F itself is kept (round-off negatives)
    except ct.CanteraError as exc:
        raise SolverDivergedError(f"gasifier1d: gas temperature from enthalpy failed in cell {cell} "
                                  f"(h = {h_J_kg:.4g} J/kg): {exc}") from None
    if not 250.0 <= g.T <= 5900.0:
        raise SolverDivergedError(f"gasifier1d: gas temperature {g.T:.1f} K in cell {cell} is outside "
                                  "[250, 5900] K (energy source runaway)")
    return g.T


LIMITER_RESOLUTION = 1e-4
"""A reactant's exhaustion is located (bisection) to this fraction of the residence time at least, and further
until what is left of it is below ``LIMITER_LEFT_FRACTION`` (:func:`_limited_batch`)."""
LIMITER_LEFT_FRACTION = 1e-6
"""Share of an exhausted reactant (of its mass fraction where the interval started) that may be left when the
reactions consuming it are switched off."""
LIMITER_MIN_INTERVAL = 1e-14
"""Shortest bisection interval, as a fraction of the residence time (the exhaustion time is then known to
round-off)."""


@lru_cache(maxsize=1)
def _reactant_matrix():
    return np.asarray(solution().reactant_stoich_coeffs) > 0.0  # (species, reactions)


BATCH_TOLERANCES = ((1e-7, 1e-14), (1e-6, 1e-12), (1e-4, 1e-10))
"""CVODE (rtol, atol) of a cell's batch, tried in order until one integrates. The element projection
(:func:`conserve_elements`) and the enthalpy make the result conservative at any of them; their errors
against a tight reference: ``benchmarks/results/gasifier1d_batch_tolerances.md``."""


def _batch(g, Y, h_J_kg, p, t_s):
    """One batch interval; tolerances loosened if CVODE fails (raises the last CanteraError)."""
    error = None
    for rtol, atol in BATCH_TOLERANCES:
        g.HPY = h_J_kg, p, Y
        reactor = ct.IdealGasConstPressureReactor(g, energy="on", clone=False)
        net = ct.ReactorNet([reactor])
        net.rtol, net.atol = rtol, atol
        try:
            net.advance(t_s)
            return reactor.phase.Y.copy()
        except ct.CanteraError as exc:
            error = exc
    raise error


def _limited_batch(g, Y0, h_J_kg, p, tau_s, cell):
    """The batch redone with an exhausted-reactant limiter.

    Two Table 6.2 rates do not vanish with one of their reactants (steam
    cracking of C6H6 is zero order in H2O; total C6H6 oxidation has order
    -0.1 in C6H6), and fractional orders reach zero in finite time, so a plain
    integration can drive a species negative. Each time the rest of the
    interval drives a species negative, the time it runs out is found by
    bisection, the batch is advanced to it and the reactions that consume that
    species are switched off for the rest (the role of the min-reactant
    eddy-dissipation limit the thesis couples to these rates, §6.3). So the
    reactions stop where the reactant runs out, and the result depends
    continuously on the inflow. The bisection goes on until the interval is
    ``LIMITER_RESOLUTION`` of the residence time AND less than ``LIMITER_LEFT_FRACTION``
    of the reactant is left at its start (or the interval is
    ``LIMITER_MIN_INTERVAL``): a fast burn can take half the O2 within the last
    1e-4 of the residence time. Each bisection integrates on from the last
    point that stayed non-negative, so the ~30 attempts of an exhaustion are
    short integrations. Stopping on time resolution alone can leave half the O2
    of a fast burn unburnt and make the next cell's gas jump by hundreds of
    kelvin (``benchmarks/results/gasifier1d_batch_tolerances.md``).
    """
    consumes = _reactant_matrix()
    on = np.ones(g.n_reactions, dtype=bool)
    Y = Y0.copy()
    t = 0.0

    def attempt(Y_start, duration):
        for j in range(g.n_reactions):
            g.set_multiplier(1.0 if on[j] else 0.0, j)
        try:
            Yb = _batch(g, Y_start, h_J_kg, p, duration)
            return Yb, Yb < -NEGATIVE_ROUNDOFF
        except ct.CanteraError:
            return None, Y_start < 1e-3 * Y_start.max()

    try:
        while True:
            Yb, bad = attempt(Y, tau_s - t)
            if Yb is not None and not bad.any():
                return Yb
            lo, hi, Y_lo = 0.0, tau_s - t, Y
            while hi - lo > LIMITER_MIN_INTERVAL * tau_s and (
                    hi - lo > LIMITER_RESOLUTION * tau_s or np.any(Y_lo[bad] > LIMITER_LEFT_FRACTION * Y[bad])):
                mid = 0.5 * (lo + hi)
                Ym, bad_m = attempt(Y_lo, mid - lo)      # on from the last good point: a short integration
                if Ym is not None and not bad_m.any():
                    lo, Y_lo = mid, Ym
                else:
                    hi, bad = mid, bad_m
            stop = on & consumes[bad].any(axis=0)
            if not stop.any():
                what = "the integration failed" if Yb is None else \
                    f"{SPECIES[int(np.argmin(Yb))]} mass fraction {Yb.min():.3g}"
                raise SolverDivergedError(f"gasifier1d: homogeneous kinetics failed in cell {cell} ({what} "
                                          "with its consuming reactions off)")
            on &= ~stop
            Y, t = Y_lo, t + lo
    finally:
        for j in range(g.n_reactions):
            g.set_multiplier(1.0, j)


def react(F, h_J_kg, p, tau_s, cell):
    """Species flows after the homogeneous kinetics over the residence time ``tau_s`` (elements exact)."""
    g = solution()
    m = F.sum()
    M = molar_masses()
    Y0 = np.maximum(F, 0.0) / m
    try:
        Yr = _batch(g, Y0, h_J_kg, p, tau_s)
        if np.any(Yr < -NEGATIVE_ROUNDOFF):
            raise ct.CanteraError("negative")
    except ct.CanteraError:
        Yr = _limited_batch(g, Y0, h_J_kg, p, tau_s, cell)
    n = conserve_elements(F / M, Yr * m / M)
    Fn = n * M
    check_flows(Fn, "the homogeneous kinetics", cell)
    return Fn


def properties(g, T_K, X, p):
    """rho, mu, k, cp of the gas at (T, X) and the mixture diffusivities of O2, CO2, H2O."""
    g.TPX = T_K, p, np.maximum(X, 0.0)
    return g.density, g.viscosity, g.thermal_conductivity, g.cp_mass, g.mix_diff_coeffs[CHAR_REACTANTS]
