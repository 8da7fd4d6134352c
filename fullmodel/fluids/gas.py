"""Ideal-gas (low-Mach) primary phase: its settings and the mixture thermo it uses.

A phase with `IdealGas` settings has the density rho = p_op M(Y) / (R T) per
cell, where p_op is the operating pressure (the solver's pressure is the
dynamic one), M(Y) = 1 / sum_i Y_i / M_i the mixture's molar mass and T the
temperature from the phase's enthalpy h(T, Y) (sensible + formation, absolute
as in `toolkit.gasmix`). The thermo sits behind a small interface
(`MixtureThermo`: molar masses, h(T, Y), c_p(T, Y), T(h, Y)) so that another
implementation can replace `NasaThermo`, which evaluates the NASA
7-coefficient polynomials of `toolkit.gasmix.gas_mixture` (Cantera's
``nasa_gas.yaml``) on whole arrays with numpy.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from functools import lru_cache
from typing import Protocol

import numpy as np
from numba import njit

from cdmelt.toolkit.composition import fraction_vector
from cdmelt.toolkit.errors import ConfigError, ModelRangeError
from cdmelt.toolkit.gasmix import SPECIES, gas_mixture

R_J_molK = 8.31446261815324
"""Molar gas constant [J/(mol K)] (N_A k_B of the 2019 SI, exact)."""

AIR = {"N2": 0.767, "O2": 0.233}
"""Dry air as N2 + O2 by mass [-] (argon counted as N2): the default composition of an `IdealGas`."""


class MixtureThermo(Protocol):
    """What the solver asks of a mixture's thermo; arrays of fractions are (n_species,) + cell shape."""

    species: tuple[str, ...]
    molar_mass_kg_mol: np.ndarray
    T_range_K: tuple[float, float]

    def enthalpy_J_kg(self, T_K: np.ndarray, Y: np.ndarray) -> np.ndarray: ...

    def cp_J_kgK(self, T_K: np.ndarray, Y: np.ndarray) -> np.ndarray: ...

    def temperature_K(self, h_J_kg: np.ndarray, Y: np.ndarray, T_guess_K: np.ndarray) -> np.ndarray: ...


class NasaThermo:
    """`MixtureThermo` of the 8 gasifier species from the NASA-7 polynomials of `toolkit.gasmix`.

    h_i(T)/(R T) = a0 + a1 T/2 + a2 T^2/3 + a3 T^3/4 + a4 T^4/5 + a5/T and
    c_p,i/R = a0 + a1 T + a2 T^2 + a3 T^3 + a4 T^4, with the low set below the
    common 1000 K and the high set above (McBride et al., NASA TM-4513, 1993).
    Valid 200-6000 K. The mixture's h and c_p are the mass-fraction weighted sums.

    Example: ``NasaThermo().enthalpy_J_kg(np.array([298.15]), Y)`` with Y of pure
    CO2 is -8.94e6 J/kg (its formation enthalpy).
    """

    NEWTON_ITERATIONS = 100
    NEWTON_RTOL = 1e-13

    def __init__(self):
        gas = gas_mixture()
        self.species = tuple(gas.species_names)
        if self.species != SPECIES:
            raise ConfigError(f"gas mixture species {self.species} differ from toolkit.gasmix.SPECIES {SPECIES}")
        self.molar_mass_kg_mol = np.asarray(gas.molecular_weights, float) * 1e-3
        coeffs = np.array([sp.thermo.coeffs for sp in gas.species()])
        mids = coeffs[:, 0]
        if not np.all(mids == mids[0]):
            raise ConfigError(f"NASA polynomials of the gas mixture switch at different temperatures {mids}")
        self.T_mid_K = float(mids[0])
        self._high, self._low = coeffs[:, 1:8], coeffs[:, 8:15]
        self._high_c = np.ascontiguousarray(self._high, dtype=np.float64)
        self._low_c = np.ascontiguousarray(self._low, dtype=np.float64)
        self.T_range_K = (max(sp.thermo.min_temp for sp in gas.species()),
                          min(sp.thermo.max_temp for sp in gas.species()))
        self._R_i = R_J_molK / self.molar_mass_kg_mol  # specific gas constant of each species [J/(kg K)]

    def _check(self, T):
        lo, hi = self.T_range_K
        bad = ~(np.isfinite(T) & (T >= lo) & (T <= hi))
        if np.any(bad):
            i = int(np.flatnonzero(bad)[0])
            cell = tuple(int(k) for k in np.unravel_index(i, T.shape))
            raise ModelRangeError(f"gas temperature {T.flat[i]:g} K at cell {cell} is "
                                  f"outside the NASA-polynomial range [{lo}, {hi}] K")

    def _poly(self, T):
        """(h_i / (R_i T), c_p,i / R_i) per species, shape (n_species,) + T.shape."""
        T = np.asarray(T, dtype=np.float64)
        h, cp = _poly_nb(np.ascontiguousarray(T).reshape(-1), self.T_mid_K, self._high_c, self._low_c)
        shape = (self._high_c.shape[0],) + T.shape
        return h.reshape(shape), cp.reshape(shape)

    def _weights(self, Y, ndim):
        return Y * self._R_i.reshape((-1,) + (1,) * ndim)

    def enthalpy_J_kg(self, T_K, Y):
        """Mixture enthalpy [J/kg], formation included, at T [K] and mass fractions Y."""
        T = np.asarray(T_K, float)
        self._check(T)
        h, _ = self._poly(T)
        return np.sum(self._weights(Y, T.ndim) * h, axis=0) * T

    def cp_J_kgK(self, T_K, Y):
        """Mixture c_p [J/(kg K)] at T [K] and mass fractions Y."""
        T = np.asarray(T_K, float)
        self._check(T)
        return np.sum(self._weights(Y, T.ndim) * self._poly(T)[1], axis=0)

    def temperature_K(self, h_J_kg, Y, T_guess_K):
        """T [K] with h(T, Y) = h per cell, by Newton's method from ``T_guess_K`` kept inside a bracket.

        h rises strictly with T over ``T_range_K`` (c_p > 0), so the root there is unique. Each cell's bracket
        starts as the range and shrinks to the iterates on either side of the root; a Newton step that would
        leave it is replaced by bisection, so every guess converges (plain Newton from a cold guess can
        overshoot past the range, where the extrapolated polynomials have c_p < 0, and not come back). A root
        within ``NEWTON_RTOL`` of an end is that end. A cell whose h lies outside [h(T_lo), h(T_hi)] stays
        at the nearer end and raises ModelRangeError naming it, with T extrapolated there at that end's c_p.
        """
        h_target = np.asarray(h_J_kg, float)
        lo, hi = self.T_range_K
        T = np.clip(np.broadcast_to(np.asarray(T_guess_K, float), h_target.shape), lo, hi)
        w = self._weights(Y, T.ndim)
        if h_target.size > 1 and w.shape == (self._high_c.shape[0],) + h_target.shape and w.dtype == np.float64:
            flat = h_target.shape
            T, dT = _bracketed_newton_nb(np.ascontiguousarray(h_target).reshape(-1), np.ascontiguousarray(T).reshape(-1),
                                         np.ascontiguousarray(w).reshape(w.shape[0], -1), float(lo), float(hi),
                                         self.T_mid_K, self._high_c, self._low_c, self.NEWTON_RTOL,
                                         self.NEWTON_ITERATIONS)
            return self._finish_newton(T.reshape(flat), dT.reshape(flat))
        return self._finish_newton(*self._bracketed_newton_np(h_target, T, w))

    def _bracketed_newton_np(self, h_target, T, w):
        """The bracketed Newton iteration of `temperature_K` in numpy, all cells in step, from ``T`` (inside
        ``T_range_K``) with the species weights ``w``: (T, its last Newton step), for `_finish_newton`."""
        lo, hi = self.T_range_K
        below, above = np.full(h_target.shape, lo), np.full(h_target.shape, hi)

        def residual_and_step(T):
            hp, cpp = self._poly(T)
            f = np.sum(w * hp, axis=0) * T - h_target
            return f, -f / np.sum(w * cpp, axis=0)

        for _ in range(self.NEWTON_ITERATIONS):
            f, dT = residual_and_step(T)
            if np.all(np.abs(dT) <= self.NEWTON_RTOL * T):
                break
            high = f > 0.0
            above, below = np.where(high, T, above), np.where(high, below, T)
            T_new = T + dT
            T = np.where((T_new > below) & (T_new < above), T_new, 0.5 * (below + above))
        else:
            f, dT = residual_and_step(T)
        return T, dT

    def _finish_newton(self, T, dT):
        """The last Newton step of `temperature_K` and its ends: a root within NEWTON_RTOL of an end is that end."""
        lo, hi = self.T_range_K
        T = T + dT  # the last Newton step: converged, or the extrapolation from an end for h out of range
        near_end = (np.abs(T - lo) <= self.NEWTON_RTOL * lo) | (np.abs(T - hi) <= self.NEWTON_RTOL * hi)
        T = np.where(near_end, np.where(T < 0.5 * (lo + hi), lo, hi), T)
        self._check(T)
        return T


@lru_cache(maxsize=1)
def nasa_thermo() -> NasaThermo:
    """The shared `NasaThermo` (built once per process)."""
    return NasaThermo()


def composition_vector(mass_fractions: dict, key: str) -> np.ndarray:
    """Mass fractions in `SPECIES` order from a mapping, normalised; bad input refused naming ``key``.

    Species not named are 0. Raises ConfigError for an unknown species, a negative or non-finite
    fraction, or a sum further than ``toolkit.gasmix.MASS_FRACTION_SUM_TOLERANCE`` from 1
    (the checks of `toolkit.composition.fraction_vector`).
    """
    Y = fraction_vector(mass_fractions, key, "mass")
    return Y / Y.sum()


@dataclass(frozen=True)
class IdealGas:
    """Settings of a variable-density (ideal-gas, low-Mach) phase carrying species mass fractions.

    Parameters
    ----------
    p_op_Pa : float
        Operating pressure [Pa], > 0: the density is p_op M(Y) / (R T); the solver's pressure field is
        the dynamic (gauge) pressure on top of it.
    composition : dict
        Species -> mass fraction of the initial gas and of what enters where an inlet names none
        (default `AIR`); species of `toolkit.gasmix.SPECIES`, summing to 1.
    relax_rho : float
        Under-relaxation (0, 1] of the density between outer iterations (the converged step does not
        depend on it).
    mixture_thermo : `MixtureThermo`, optional
        The thermo of the mixture (default `nasa_thermo`); its species must be `toolkit.gasmix.SPECIES`.
    """

    p_op_Pa: float = 101325.0
    composition: dict = field(default_factory=lambda: dict(AIR), hash=False)
    relax_rho: float = 1.0
    mixture_thermo: MixtureThermo | None = field(default=None, compare=False, hash=False)

    def __post_init__(self):
        if not (np.isfinite(self.p_op_Pa) and self.p_op_Pa > 0):
            raise ConfigError(f"IdealGas p_op_Pa = {self.p_op_Pa}; must be a finite pressure > 0 Pa")
        if not 0.0 < self.relax_rho <= 1.0:
            raise ConfigError(f"IdealGas relax_rho = {self.relax_rho}; must lie in (0, 1]")
        composition_vector(self.composition, "IdealGas composition")
        if self.mixture_thermo is not None and tuple(self.mixture_thermo.species) != SPECIES:
            raise ConfigError(f"IdealGas mixture_thermo species = {tuple(self.mixture_thermo.species)}; must be "
                              f"{SPECIES} (the order of the mass fraction arrays)")

    @property
    def Y(self) -> np.ndarray:
        """The composition as a vector in `SPECIES` order."""
        return composition_vector(self.composition, "IdealGas composition")

    @property
    def thermo(self) -> MixtureThermo:
        """The mixture thermo in use (``mixture_thermo``, else the shared `NasaThermo`)."""
        return nasa_thermo() if self.mixture_thermo is None else self.mixture_thermo

    def density_kg_m3(self, T_K, Y) -> np.ndarray:
        """rho = p_op M(Y) / (R T) [kg/m^3], Y of shape (n_species,) + T.shape."""
        T = np.asarray(T_K, float)
        M_i = self.thermo.molar_mass_kg_mol.reshape((-1,) + (1,) * T.ndim)
        return self.p_op_Pa / (R_J_molK * T * np.sum(Y / M_i, axis=0))


def uniform_Y(Y: np.ndarray, shape) -> np.ndarray:
    """Mass fractions ``Y`` (n_species,) broadcast to every cell: shape (n_species,) + shape."""
    return np.broadcast_to(np.asarray(Y, float).reshape((-1,) + (1,) * len(shape)), (len(Y),) + tuple(shape)).copy()


@njit(cache=True)
def _poly_nb(T, T_mid, high, low):
    """(h_i / (R_i T), c_p,i / R_i), shape (n_species, T.size), of the NASA 7-coefficient polynomials
    ``high`` (T > T_mid) and ``low`` (n_species, 7) at the temperatures ``T`` (flat)."""
    ns, n = high.shape[0], T.shape[0]
    h, cp = np.empty((ns, n)), np.empty((ns, n))
    for i in range(ns):
        for c in range(n):
            t = T[c]
            a = high[i] if t > T_mid else low[i]
            h[i, c] = a[0] + t * (a[1] / 2 + t * (a[2] / 3 + t * (a[3] / 4 + t * a[4] / 5))) + a[5] / t
            cp[i, c] = a[0] + t * (a[1] + t * (a[2] + t * (a[3] + t * a[4])))
    return h, cp


@njit(cache=True)
def _newton_step_nb(h_target, T, w, T_mid, high, low, f, dT):
    """Residual f = h(T) - h_target and Newton step dT = -f / c_p of every cell at T, into ``f`` and ``dT``
    (``w``: Y_i R_i, species summed in order)."""
    hp, cpp = _poly_nb(T, T_mid, high, low)
    for c in range(T.shape[0]):
        sh, sc = w[0, c] * hp[0, c], w[0, c] * cpp[0, c]
        for i in range(1, w.shape[0]):
            sh += w[i, c] * hp[i, c]
            sc += w[i, c] * cpp[i, c]
        f[c] = sh * T[c] - h_target[c]
        dT[c] = -f[c] / sc


@njit(cache=True)
def _bracketed_newton_nb(h_target, T, w, lo, hi, T_mid, high, low, rtol, max_iterations):
    """The bracketed Newton iteration of `NasaThermo.temperature_K` on flat cells (``w``: Y_i R_i, (n_species,
    cells)): the same operations in the same order as its numpy form (species summed in order); returns the
    last iterate T and its Newton step dT."""
    n = T.shape[0]
    T = T.copy()
    below, above = np.full(n, lo), np.full(n, hi)
    f, dT = np.empty(n), np.empty(n)
    for _ in range(max_iterations):
        _newton_step_nb(h_target, T, w, T_mid, high, low, f, dT)
        converged = True
        for c in range(n):
            if not abs(dT[c]) <= rtol * T[c]:
                converged = False
        if converged:
            return T, dT
        for c in range(n):
            if f[c] > 0.0:
                above[c] = T[c]
            else:
                below[c] = T[c]
            T_new = T[c] + dT[c]
            T[c] = T_new if (T_new > below[c]) and (T_new < above[c]) else 0.5 * (below[c] + above[c])
    _newton_step_nb(h_target, T, w, T_mid, high, low, f, dT)
    return T, dT
