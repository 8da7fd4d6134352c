"""Thermo and transport of the gasifier gas for numba kernels, from the mechanism's Cantera Solution.

:func:`gas_thermo_data` lays the NASA-7 polynomials of the 8 species of
:func:`toolkit.chemistry.gas` (``SPECIES`` order) and Cantera's own
pure-species transport fits into a :class:`GasThermoData` of float64 arrays,
so there is one source of thermo: ``data/gasifier_mechanism.yaml``. The ``_nb``
kernels evaluate per state (T [K], mass fractions Y [-], p [Pa]): species and
mixture c_p and absolute enthalpy (formation included, elements in their
standard states h = 0 at 298.15 K), T from (h, Y) by safeguarded Newton,
ideal-gas density, mean molar mass, and the mixture-averaged viscosity (Wilke)
and conductivity (Mathur et al. combination averaging) exactly as Cantera's
``mixture-averaged`` model combines its fits. Validity 200-6000 K.

Example::

    d = gas_thermo_data()
    h = mixture_enthalpy_J_kg_nb(d, 1500.0, Y)
    T, ok = temperature_from_enthalpy_nb(d, h, Y, 1000.0)
"""

from __future__ import annotations

import math
from functools import lru_cache
from typing import NamedTuple

import cantera as ct
import numba as nb
import numpy as np

from cdmelt.toolkit import chemistry
from cdmelt.toolkit.errors import ConfigError, ModelRangeError
from cdmelt.toolkit.gasmix import MASS_FRACTION_SUM_TOLERANCE, SPECIES, mass_fraction_vector

N_SPECIES = len(SPECIES)
GAS_CONSTANT_J_KMOL_K = ct.gas_constant
"""Universal gas constant [J/(kmol K)] as Cantera uses it."""
T_MIN_K = 200.0
T_MAX_K = 6000.0
"""Range of the NASA polynomials of every species of the mechanism [K]."""
TEMPERATURE_TOLERANCE_K = 1e-12
"""Newton stops when the temperature correction is below this times T."""
TRANSPORT_TINY_MOLE_FRACTION = 1e-20
"""Mole fractions enter the transport mixing rules at least at this value (as in Cantera)."""


class GasThermoData(NamedTuple):
    """Float64 arrays of the 8 species in ``SPECIES`` order (built by :func:`gas_thermo_data`)."""

    molar_mass_kg_kmol: np.ndarray
    """Shape (8,)."""
    T_mid_K: np.ndarray
    """Temperature joining the two NASA-7 ranges, shape (8,)."""
    nasa_low: np.ndarray
    """NASA-7 coefficients a0..a6 for T <= T_mid, shape (8, 7)."""
    nasa_high: np.ndarray
    """NASA-7 coefficients a0..a6 for T > T_mid, shape (8, 7)."""
    viscosity_poly: np.ndarray
    """sqrt(mu_k [Pa s]) / T^(1/4) = sum_n c_n (ln T)^n, shape (8, 5) (Cantera's fit)."""
    conductivity_poly: np.ndarray
    """lambda_k [W/(m K)] / sqrt(T) = sum_n c_n (ln T)^n, shape (8, 5) (Cantera's fit)."""
    wilke_mass_ratio: np.ndarray
    """(W_j / W_k)^(1/4), shape (8, 8), index [k, j]."""
    wilke_denominator: np.ndarray
    """sqrt(8 (1 + W_k / W_j)), shape (8, 8), index [k, j]."""
    gas_constant_J_kmolK: float
    T_min_K: float
    T_max_K: float


@lru_cache(maxsize=1)
def gas_thermo_data() -> GasThermoData:
    """The :class:`GasThermoData` of the mechanism's Solution (:func:`toolkit.chemistry.gas`)."""
    g = chemistry.gas()
    if tuple(g.species_names) != SPECIES:
        raise ConfigError(f"mechanism species {g.species_names} differ from SPECIES {SPECIES}")
    coeffs = np.array([g.species(s).thermo.coeffs for s in SPECIES])
    for s in SPECIES:
        th = g.species(s).thermo
        if not (th.min_temp <= T_MIN_K and th.max_temp >= T_MAX_K):
            raise ConfigError(f"NASA range of {s} [{th.min_temp}, {th.max_temp}] K does not cover "
                              f"[{T_MIN_K}, {T_MAX_K}] K")
    W = np.array(g.molecular_weights, dtype=float)
    visc = np.array([g.get_viscosity_polynomial(k) for k in range(N_SPECIES)], dtype=float)
    cond = np.array([g.get_thermal_conductivity_polynomial(k) for k in range(N_SPECIES)], dtype=float)
    ratio = (W[None, :] / W[:, None]) ** 0.25
    denominator = np.sqrt(8.0 * (1.0 + W[:, None] / W[None, :]))
    return GasThermoData(
        molar_mass_kg_kmol=W, T_mid_K=coeffs[:, 0].copy(),
        nasa_low=np.ascontiguousarray(coeffs[:, 8:15]), nasa_high=np.ascontiguousarray(coeffs[:, 1:8]),
        viscosity_poly=visc, conductivity_poly=cond,
        wilke_mass_ratio=ratio, wilke_denominator=denominator,
        gas_constant_J_kmolK=float(GAS_CONSTANT_J_KMOL_K), T_min_K=T_MIN_K, T_max_K=T_MAX_K,
    )


# --- checks (Python) --------------------------------------------------------------------


def checked_mass_fractions(Y, name="Y"):
    """Mass fractions as a float64 array, shape (8,) or (n, 8), checked.

    ``Y`` is a dict species -> fraction (absent species 0) or an array in
    ``SPECIES`` order. Raises ConfigError naming ``name`` for an unknown
    species, a wrong shape, a negative or non-finite entry, or a sum further
    than ``MASS_FRACTION_SUM_TOLERANCE`` from 1.
    """
    if isinstance(Y, dict):
        return mass_fraction_vector(Y)
    arr = np.array(Y, dtype=float)
    if arr.ndim not in (1, 2) or arr.shape[-1] != N_SPECIES:
        raise ConfigError(f"{name} must have shape (8,) or (n, 8) in the order {SPECIES}, got {arr.shape}")
    bad = ~np.isfinite(arr) | (arr < 0.0)
    if np.any(bad):
        where = np.argwhere(bad)[0]
        raise ConfigError(f"{name}[{', '.join(map(str, where))}] = {arr[tuple(where)]}, must be finite and >= 0")
    total = arr.sum(axis=-1)
    off = np.abs(total - 1.0) > MASS_FRACTION_SUM_TOLERANCE
    if np.any(off):
        i = int(np.argmax(np.atleast_1d(off)))
        where = f" (row {i})" if arr.ndim == 2 else ""
        raise ConfigError(f"{name}{where} sums to {np.atleast_1d(total)[i]:.10g}, must be 1 within "
                          f"{MASS_FRACTION_SUM_TOLERANCE}")
    return arr


def checked_temperature(T_K, name="T_K"):
    """Temperatures as a float64 array, each in [200, 6000] K, else ConfigError naming ``name``."""
    arr = np.array(T_K, dtype=float)
    bad = ~(np.isfinite(arr) & (arr >= T_MIN_K) & (arr <= T_MAX_K))
    if np.any(bad):
        value = arr[np.unravel_index(int(np.argmax(bad)), arr.shape)] if arr.ndim else arr
        raise ConfigError(f"{name} = {float(value)} K, must be in [{T_MIN_K}, {T_MAX_K}] K "
                          "(NASA-polynomial range)")
    return arr


def checked_pressure(p_Pa, name="p_Pa"):
    """Pressures as a float64 array, each finite and > 0, else ConfigError naming ``name``."""
    arr = np.array(p_Pa, dtype=float)
    if np.any(~np.isfinite(arr) | (arr <= 0.0)):
        raise ConfigError(f"{name} = {arr}, must be finite and > 0 Pa")
    return arr


# --- numba kernels ----------------------------------------------------------------------


@nb.njit(cache=True)
def _coefficients_nb(data, k, T_K):
    if T_K <= data.T_mid_K[k]:
        return data.nasa_low[k]
    return data.nasa_high[k]


@nb.njit(cache=True)
def species_cp_J_kgK_nb(data, k, T_K):
    """c_p of species k at T [J/(kg K)] (NASA-7)."""
    a = _coefficients_nb(data, k, T_K)
    cp_R = a[0] + T_K * (a[1] + T_K * (a[2] + T_K * (a[3] + T_K * a[4])))
    return cp_R * data.gas_constant_J_kmolK / data.molar_mass_kg_kmol[k]


@nb.njit(cache=True)
def species_enthalpy_J_kg_nb(data, k, T_K):
    """Absolute enthalpy of species k at T [J/kg], formation included (NASA-7)."""
    a = _coefficients_nb(data, k, T_K)
    h_RT = (a[0] + T_K * (a[1] / 2.0 + T_K * (a[2] / 3.0 + T_K * (a[3] / 4.0 + T_K * a[4] / 5.0)))
            + a[5] / T_K)
    return h_RT * data.gas_constant_J_kmolK * T_K / data.molar_mass_kg_kmol[k]


@nb.njit(cache=True)
def species_cp_h_nb(data, T_K, cp_out, h_out):
    """Fill c_p [J/(kg K)] and absolute h [J/kg] of every species at T (arrays of shape (8,))."""
    for k in range(data.molar_mass_kg_kmol.shape[0]):
        cp_out[k] = species_cp_J_kgK_nb(data, k, T_K)
        h_out[k] = species_enthalpy_J_kg_nb(data, k, T_K)


@nb.njit(cache=True)
def mixture_cp_J_kgK_nb(data, T_K, Y):
    """Mixture c_p = sum_k Y_k c_p,k [J/(kg K)]."""
    s = 0.0
    for k in range(Y.shape[0]):
        s += Y[k] * species_cp_J_kgK_nb(data, k, T_K)
    return s


@nb.njit(cache=True)
def mixture_enthalpy_J_kg_nb(data, T_K, Y):
    """Mixture absolute enthalpy = sum_k Y_k h_k [J/kg] (sensible + chemical)."""
    s = 0.0
    for k in range(Y.shape[0]):
        s += Y[k] * species_enthalpy_J_kg_nb(data, k, T_K)
    return s


@nb.njit(cache=True)
def mean_molar_mass_kg_kmol_nb(data, Y):
    """Mean molar mass 1 / sum_k (Y_k / W_k) [kg/kmol]."""
    s = 0.0
    for k in range(Y.shape[0]):
        s += Y[k] / data.molar_mass_kg_kmol[k]
    return 1.0 / s


@nb.njit(cache=True)
def density_kg_m3_nb(data, T_K, Y, p_Pa):
    """Ideal-gas density p W / (R T) [kg/m3]."""
    return p_Pa * mean_molar_mass_kg_kmol_nb(data, Y) / (data.gas_constant_J_kmolK * T_K)


@nb.njit(cache=True)
def _mixture_h_cp_nb(data, T_K, Y):
    """Mixture absolute enthalpy [J/kg] and c_p [J/(kg K)] in one pass over the species."""
    h_RT = 0.0
    cp_R = 0.0
    for k in range(Y.shape[0]):
        a = _coefficients_nb(data, k, T_K)
        w = Y[k] / data.molar_mass_kg_kmol[k]
        cp_R += w * (a[0] + T_K * (a[1] + T_K * (a[2] + T_K * (a[3] + T_K * a[4]))))
        h_RT += w * (a[0] + T_K * (a[1] / 2.0 + T_K * (a[2] / 3.0 + T_K * (a[3] / 4.0 + T_K * a[4] / 5.0)))
                     + a[5] / T_K)
    R = data.gas_constant_J_kmolK
    return h_RT * R * T_K, cp_R * R


@nb.njit(cache=True)
def temperature_from_enthalpy_nb(data, h_J_kg, Y, T_guess_K):
    """Temperature [K] at which the mixture Y has absolute enthalpy h, by Newton with bisection.

    h(T) increases strictly with T (c_p > 0), so the root in [T_min, T_max]
    is unique. Newton from the guess; a step that leaves the bracket known so
    far (initially [T_min, T_max]) is replaced by bisection, so it always
    converges. Returns ``(T_K, ok)``; ``ok`` is False when h lies outside
    [h(T_min), h(T_max)] (T is then the nearer end) or Newton did not meet
    ``TEMPERATURE_TOLERANCE_K`` in 100 iterations.
    """
    lo, hi = data.T_min_K, data.T_max_K
    T = min(max(T_guess_K, lo), hi)
    for _ in range(100):
        h, cp = _mixture_h_cp_nb(data, T, Y)
        r = h - h_J_kg
        if r > 0.0:
            hi = T
        else:
            lo = T
        dT = -r / cp
        if abs(dT) <= TEMPERATURE_TOLERANCE_K * T:
            T_root = T + dT
            if data.T_min_K <= T_root <= data.T_max_K:
                return T_root, True
            return min(max(T_root, data.T_min_K), data.T_max_K), False
        T_new = T + dT
        if not (lo < T_new < hi):
            if hi - lo <= TEMPERATURE_TOLERANCE_K * T:
                return _snap_to_range_nb(data, T), False
            T_new = 0.5 * (lo + hi)
        T = T_new
    return _snap_to_range_nb(data, T), False


@nb.njit(cache=True)
def _snap_to_range_nb(data, T_K):
    """T, or the end of [T_min, T_max] it lies within the Newton tolerance of."""
    if abs(T_K - data.T_min_K) <= TEMPERATURE_TOLERANCE_K * T_K:
        return data.T_min_K
    if abs(T_K - data.T_max_K) <= TEMPERATURE_TOLERANCE_K * T_K:
        return data.T_max_K
    return T_K


@nb.njit(cache=True)
def _ln_poly_nb(c, lnT):
    return c[0] + lnT * (c[1] + lnT * (c[2] + lnT * (c[3] + lnT * c[4])))


@nb.njit(cache=True)
def _mole_fractions_nb(data, Y, X):
    W = mean_molar_mass_kg_kmol_nb(data, Y)
    for k in range(Y.shape[0]):
        X[k] = max(Y[k] * W / data.molar_mass_kg_kmol[k], TRANSPORT_TINY_MOLE_FRACTION)


@nb.njit(cache=True)
def mixture_viscosity_Pa_s_nb(data, T_K, Y):
    """Mixture-averaged viscosity [Pa s]: Cantera's pure-species fits combined by Wilke's rule.

    mu = sum_k X_k mu_k / sum_j X_j Phi_kj,
    Phi_kj = (1 + sqrt(mu_k/mu_j) (W_j/W_k)^(1/4))^2 / sqrt(8 (1 + W_k/W_j)).
    """
    n = Y.shape[0]
    X = np.empty(n)
    sqrt_mu = np.empty(n)
    _mole_fractions_nb(data, Y, X)
    lnT = math.log(T_K)
    t14 = math.sqrt(math.sqrt(T_K))
    for k in range(n):
        sqrt_mu[k] = t14 * _ln_poly_nb(data.viscosity_poly[k], lnT)
    mu = 0.0
    for k in range(n):
        denominator = 0.0
        for j in range(n):
            f = 1.0 + sqrt_mu[k] / sqrt_mu[j] * data.wilke_mass_ratio[k, j]
            denominator += X[j] * f * f / data.wilke_denominator[k, j]
        mu += X[k] * sqrt_mu[k] * sqrt_mu[k] / denominator
    return mu


@nb.njit(cache=True)
def mixture_conductivity_W_mK_nb(data, T_K, Y):
    """Mixture-averaged conductivity [W/(m K)]: Cantera's fits, 0.5 (sum X_k l_k + 1 / sum X_k / l_k)."""
    n = Y.shape[0]
    X = np.empty(n)
    _mole_fractions_nb(data, Y, X)
    lnT = math.log(T_K)
    sqrt_T = math.sqrt(T_K)
    s1 = 0.0
    s2 = 0.0
    for k in range(n):
        lam = sqrt_T * _ln_poly_nb(data.conductivity_poly[k], lnT)
        s1 += X[k] * lam
        s2 += X[k] / lam
    return 0.5 * (s1 + 1.0 / s2)


@nb.njit(cache=True)
def mixture_properties_nb(data, T_K, Y, p_Pa, out):
    """Fill ``out`` (shape (n, 5)) with rho, c_p, h, mu, lambda of each state (T (n,), Y (n, 8), p (n,))."""
    for i in range(T_K.shape[0]):
        out[i, 0] = density_kg_m3_nb(data, T_K[i], Y[i], p_Pa[i])
        out[i, 1] = mixture_cp_J_kgK_nb(data, T_K[i], Y[i])
        out[i, 2] = mixture_enthalpy_J_kg_nb(data, T_K[i], Y[i])
        out[i, 3] = mixture_viscosity_Pa_s_nb(data, T_K[i], Y[i])
        out[i, 4] = mixture_conductivity_W_mK_nb(data, T_K[i], Y[i])


MIXTURE_PROPERTY_FIELDS = ("density_kg_m3", "cp_J_kgK", "enthalpy_J_kg", "viscosity_Pa_s",
                           "conductivity_W_mK")
"""Columns of :func:`mixture_properties` (and of ``mixture_properties_nb``'s output)."""


def mixture_properties(T_K, Y, p_Pa=101325.0):
    """Checked NumPy front end: properties of n states as an (n, 5) array (``MIXTURE_PROPERTY_FIELDS``).

    ``T_K`` shape (n,) in [200, 6000] K, ``Y`` (n, 8) or a dict (one state),
    ``p_Pa`` scalar or (n,). Bad input raises ConfigError naming the key.
    """
    Y = np.atleast_2d(checked_mass_fractions(Y))
    T = np.atleast_1d(checked_temperature(T_K))
    n = max(Y.shape[0], T.shape[0])
    Y = np.ascontiguousarray(np.broadcast_to(Y, (n, N_SPECIES)))
    T = np.ascontiguousarray(np.broadcast_to(T, (n,)), dtype=float)
    p = np.ascontiguousarray(np.broadcast_to(np.atleast_1d(checked_pressure(p_Pa)), T.shape), dtype=float)
    out = np.empty((T.shape[0], len(MIXTURE_PROPERTY_FIELDS)))
    mixture_properties_nb(gas_thermo_data(), T, np.ascontiguousarray(Y), p, out)
    return out


@nb.njit(cache=True)
def temperatures_from_enthalpy_nb(data, h_J_kg, Y, T_guess_K, T_out):
    """:func:`temperature_from_enthalpy_nb` per state (h (n,), Y (n, 8), guesses (n,)); returns -1 or the
    first state whose inversion failed."""
    for i in range(h_J_kg.shape[0]):
        T, ok = temperature_from_enthalpy_nb(data, h_J_kg[i], Y[i], T_guess_K[i])
        T_out[i] = T
        if not ok:
            return i
    return -1


@nb.njit(cache=True)
def mixture_enthalpies_nb(data, T_K, Y, h_out):
    """:func:`mixture_enthalpy_J_kg_nb` per state (T (n,), Y (n, 8))."""
    for i in range(T_K.shape[0]):
        h_out[i] = mixture_enthalpy_J_kg_nb(data, T_K[i], Y[i])


def _cell_index(flat_index, shape):
    return tuple(int(j) for j in np.unravel_index(flat_index, shape))


class NumbaMixtureThermo:
    """Mixture thermo of the 8 gasifier species on whole cell arrays, species on the first axis.

    The interface a variable-density gas solver asks of a mixture's thermo:
    ``species``, ``molar_mass_kg_mol``, ``T_range_K`` and h(T, Y), c_p(T, Y),
    T(h, Y) on arrays, Y of shape (8,) + cell shape, evaluated by the numba
    kernels of this module (NASA-7 of the mechanism's Solution). A
    temperature outside 200-6000 K (given, or reached by the inversion) raises
    ModelRangeError naming the cell.

    Example: ``NumbaMixtureThermo().enthalpy_J_kg(np.array([298.15]), Y)`` with
    Y of pure CO2 (shape (8, 1)) is -8.94e6 J/kg, its formation enthalpy.
    """

    def __init__(self):
        self._data = gas_thermo_data()
        self.species = SPECIES
        self.molar_mass_kg_mol = self._data.molar_mass_kg_kmol * 1e-3
        self.T_range_K = (self._data.T_min_K, self._data.T_max_K)

    def _cells(self, T, Y):
        T = np.asarray(T, dtype=float)
        Y = np.asarray(Y, dtype=float)
        if Y.shape != (N_SPECIES,) + T.shape:
            raise ConfigError(f"mass fractions of shape {Y.shape}, expected {(N_SPECIES,) + T.shape}")
        return T, np.ascontiguousarray(Y.reshape(N_SPECIES, -1).T)

    def _check(self, T):
        lo, hi = self.T_range_K
        bad = ~(np.isfinite(T) & (T >= lo) & (T <= hi))
        if np.any(bad):
            i = int(np.flatnonzero(bad)[0])
            raise ModelRangeError(f"gas temperature {T.flat[i]:g} K at cell {_cell_index(i, T.shape)} is "
                                  f"outside the NASA-polynomial range [{lo}, {hi}] K")

    def enthalpy_J_kg(self, T_K, Y):
        """Mixture absolute enthalpy [J/kg] (formation included), shape of T."""
        T, Yc = self._cells(T_K, Y)
        self._check(T)
        out = np.empty(T.size)
        mixture_enthalpies_nb(self._data, np.ascontiguousarray(T.ravel()), Yc, out)
        return out.reshape(T.shape)

    def cp_J_kgK(self, T_K, Y):
        """Mixture c_p [J/(kg K)], shape of T."""
        T, Yc = self._cells(T_K, Y)
        self._check(T)
        out = np.empty(T.size)
        mixture_cps_nb(self._data, np.ascontiguousarray(T.ravel()), Yc, out)
        return out.reshape(T.shape)

    def temperature_K(self, h_J_kg, Y, T_guess_K):
        """T [K] with h(T, Y) = h (safeguarded Newton from the guess), shape of h."""
        h = np.asarray(h_J_kg, dtype=float)
        _, Yc = self._cells(h, Y)
        guess = np.ascontiguousarray(np.broadcast_to(np.asarray(T_guess_K, dtype=float), h.shape).ravel())
        out = np.empty(h.size)
        bad = temperatures_from_enthalpy_nb(self._data, np.ascontiguousarray(h.ravel()), Yc, guess, out)
        if bad >= 0:
            raise ModelRangeError(f"gas enthalpy {h.flat[bad]:.6g} J/kg at cell {_cell_index(bad, h.shape)} "
                                  f"lies outside h(T) for T in [{self.T_range_K[0]}, {self.T_range_K[1]}] K")
        return out.reshape(h.shape)


@nb.njit(cache=True)
def mixture_cps_nb(data, T_K, Y, cp_out):
    """:func:`mixture_cp_J_kgK_nb` per state (T (n,), Y (n, 8))."""
    for i in range(T_K.shape[0]):
        cp_out[i] = mixture_cp_J_kgK_nb(data, T_K[i], Y[i])
