"""Homogeneous gasification chemistry: the Table 6.2 mechanism in Cantera.

``data/gasifier_mechanism.yaml`` holds the 8 species of :mod:`toolkit.gasmix` and the 8 global
reactions of thesis Table 6.2; rates in kmol/(m3 s), concentrations in kmol/m3, activation energies
in J/mol. :func:`homogeneous_rates` gives sources for a reacting-flow solver; the batch functions
verify. Validity 200-6000 K (NASA polynomials). Details: ``docs/notes/chemistry.md``.
"""

from __future__ import annotations

import math
from functools import lru_cache
from pathlib import Path
from typing import NamedTuple

import cantera as ct
import numpy as np

from cdmelt.toolkit.errors import ConfigError, ModelRangeError
from cdmelt.toolkit.gasmix import MASS_FRACTION_SUM_TOLERANCE, SPECIES

MECHANISM_FILE = "gasifier_mechanism.yaml"
"""File name of the mechanism inside the reference-data folder."""

REACTION_IDS = (
    "co_oxidation",
    "h2_oxidation",
    "ch4_oxidation",
    "c6h6_partial_oxidation",
    "c6h6_steam_cracking",
    "c6h6_total_oxidation",
    "water_gas_shift_forward",
    "water_gas_shift_backward",
)
"""Reaction ids of ``data/table_6_2_kinetics.csv``, in the mechanism's reaction order."""


def mechanism_path() -> Path:
    """Path of ``gasifier_mechanism.yaml`` in the reference-data folder (``$CDMELT_DATA_DIR`` honoured)."""
    from cdmelt.toolkit.refdata import data_dir

    return data_dir() / MECHANISM_FILE


@lru_cache(maxsize=1)
def gas() -> ct.Solution:
    """The cached Cantera Solution of the mechanism (8 species in ``SPECIES`` order, 8 reactions).

    Returns
    -------
    cantera.Solution
        Ideal gas, NASA-polynomial thermo (200-6000 K), mixture-averaged
        transport, kinetics of Table 6.2. Shared: set its state before use.
    """
    return ct.Solution(str(mechanism_path()))


def _fresh_gas() -> ct.Solution:
    return ct.Solution(str(mechanism_path()))


def reaction_index(reaction_id: str) -> int:
    """Index of a Table 6.2 reaction in the mechanism, from its id in ``REACTION_IDS``."""
    if reaction_id not in REACTION_IDS:
        raise ConfigError(f"unknown homogeneous reaction {reaction_id!r}; choose from {REACTION_IDS}")
    return REACTION_IDS.index(reaction_id)


def _composition_vector(composition, name):
    """A mapping species -> fraction, or a vector in ``SPECIES`` order, as a checked vector summing to 1."""
    if isinstance(composition, dict):
        unknown = set(composition) - set(SPECIES)
        if unknown:
            raise ConfigError(f"{name}: species {sorted(unknown)} are not in the gasifier gas {SPECIES}")
        vector = np.array([float(composition.get(s, 0.0)) for s in SPECIES])
    else:
        vector = np.asarray(composition, dtype=float)
    if vector.shape[-1:] != (len(SPECIES),):
        raise ConfigError(f"{name} must have {len(SPECIES)} entries (order {SPECIES}), got shape {vector.shape}")
    if not np.all(np.isfinite(vector)) or np.any(vector < 0.0):
        raise ConfigError(f"{name} must be finite and >= 0, got {vector}")
    total = vector.sum(axis=-1)
    if np.any(np.abs(total - 1.0) > MASS_FRACTION_SUM_TOLERANCE):
        raise ConfigError(f"{name} sums to {total}, must be 1 within {MASS_FRACTION_SUM_TOLERANCE}")
    return vector


def _check_state(T_K, p_Pa, solution):
    if not (solution.min_temp <= T_K <= solution.max_temp):
        raise ModelRangeError(
            f"gas temperature T = {T_K} K is outside the NASA-polynomial range "
            f"[{solution.min_temp}, {solution.max_temp}] K"
        )
    if not (np.isfinite(p_Pa) and p_Pa > 0.0):
        raise ConfigError(f"gas pressure p = {p_Pa} Pa, must be > 0")


class HomogeneousRates(NamedTuple):
    """What :func:`homogeneous_rates` returns (leading shape that of the states)."""

    production_kg_m3_s: np.ndarray
    """Net mass production rate of each species [kg/(m3 s)], last axis in ``SPECIES`` order."""
    rates_of_progress_kmol_m3_s: np.ndarray
    """Rate of each reaction [kmol/(m3 s)], last axis in ``REACTION_IDS`` order."""
    heat_release_W_m3: np.ndarray
    """Heat release rate -sum_k omega_k h_k [W/m3] (absolute enthalpies)."""


def homogeneous_rates(T_K, p_Pa, Y) -> HomogeneousRates:
    """Species sources and heat release of the Table 6.2 homogeneous reactions.

    Parameters
    ----------
    T_K : float or array_like, shape (n,)
        Gas temperature [K], 200-6000 K.
    p_Pa : float or array_like, shape (n,)
        Pressure [Pa].
    Y : array_like, shape (8,) or (n, 8), or dict
        Mass fractions [-] in ``SPECIES`` order (a dict: species -> fraction).

    Returns
    -------
    HomogeneousRates
        Net production [kg/(m3 s)], rates of progress [kmol/(m3 s)], heat
        release [W/m3]; shapes (8,), (8,), () for one state, (n, 8), (n, 8),
        (n,) for n states.

    Notes
    -----
    Pure kinetics: the thesis couples these with an eddy-dissipation limit
    (finite-rate/eddy-dissipation, §6.3); that limit belongs to the flow
    model, not here. Evaluated state by state on the cached Solution.

    References
    ----------
    Thesis Table 6.2; units as pinned in ``data/gasifier_mechanism.yaml``.
    """
    Y = _composition_vector(Y, "mass fractions Y")
    single = Y.ndim == 1
    Y2 = np.atleast_2d(Y)
    n = Y2.shape[0]
    T = np.broadcast_to(np.asarray(T_K, dtype=float), (n,))
    p = np.broadcast_to(np.asarray(p_Pa, dtype=float), (n,))
    solution = gas()
    production = np.empty((n, solution.n_species))
    progress = np.empty((n, solution.n_reactions))
    heat = np.empty(n)
    for i in range(n):
        _check_state(T[i], p[i], solution)
        solution.TPY = T[i], p[i], Y2[i]
        production[i] = solution.net_production_rates * solution.molecular_weights
        progress[i] = solution.net_rates_of_progress
        heat[i] = solution.heat_release_rate
    if single:
        return HomogeneousRates(production[0], progress[0], heat[0])
    return HomogeneousRates(production, progress, heat)


class BatchHistory(NamedTuple):
    """States of a closed constant-pressure batch at the integrator's steps (first row: initial state)."""

    t_s: np.ndarray
    T_K: np.ndarray
    Y: np.ndarray
    """Mass fractions, shape (n_steps, 8), ``SPECIES`` order."""
    enthalpy_J_kg: np.ndarray
    """Absolute specific enthalpy of the mixture [J/kg]."""


def _batch_network(T_K, p_Pa, X, energy, reactions):
    solution = _fresh_gas()
    _check_state(T_K, p_Pa, solution)
    solution.TPX = T_K, p_Pa, _composition_vector(X, "mole fractions X")
    if reactions is not None:
        keep = {reaction_index(r) for r in reactions}
        for i in range(solution.n_reactions):
            if i not in keep:
                solution.set_multiplier(0.0, i)
    reactor = ct.IdealGasConstPressureReactor(solution, energy="on" if energy else "off", clone=False)
    network = ct.ReactorNet([reactor])
    network.rtol, network.atol = 1e-10, 1e-20
    return solution, reactor, network


def batch_constant_pressure(T_K, p_Pa, X, t_end_s, energy=True, reactions=None) -> BatchHistory:
    """Integrate a closed homogeneous batch of the mechanism at constant pressure.

    Parameters
    ----------
    T_K, p_Pa : float
        Initial temperature [K] and the constant pressure [Pa].
    X : dict or array_like, shape (8,)
        Initial mole fractions [-].
    t_end_s : float
        End time [s], > 0.
    energy : bool
        True: adiabatic (enthalpy conserved); False: isothermal.
    reactions : iterable of str, optional
        Ids from ``REACTION_IDS`` to keep; the others are switched off.

    Returns
    -------
    BatchHistory
        State at every CVODE step (rtol 1e-10).
    """
    if not t_end_s > 0.0:
        raise ConfigError(f"batch end time t_end = {t_end_s} s, must be > 0")
    solution, reactor, network = _batch_network(T_K, p_Pa, X, energy, reactions)
    t, T, Y, h = [0.0], [solution.T], [solution.Y.copy()], [solution.enthalpy_mass]
    while network.time < t_end_s:
        network.step()
        phase = reactor.phase
        t.append(network.time)
        T.append(phase.T)
        Y.append(phase.Y.copy())
        h.append(phase.enthalpy_mass)
    return BatchHistory(np.array(t), np.array(T), np.array(Y), np.array(h))


def burnout_time_s(species, T_K, p_Pa, X, fraction=0.99, energy=False, reactions=None, t_max_s=1e4):
    """Time for a closed constant-pressure batch to consume ``fraction`` of one species [s].

    The batch is closed, so the species' mass is proportional to its mass
    fraction; the crossing of ``(1 - fraction) Y_0`` is interpolated
    log-linearly between integrator steps (relative error ~1e-6 at rtol 1e-10).

    Parameters
    ----------
    species : str
        One of ``SPECIES``, present initially.
    T_K, p_Pa, X :
        Initial state, as in :func:`batch_constant_pressure`.
    fraction : float
        Fraction to consume, 0 < fraction < 1 (default 0.99).
    energy : bool
        False (default): isothermal; True: adiabatic.
    reactions : iterable of str, optional
        Reaction ids to keep (default all).
    t_max_s : float
        Give up after this time [s].

    Raises
    ------
    ModelRangeError
        If the batch has not consumed ``fraction`` by ``t_max_s``.
    """
    if species not in SPECIES:
        raise ConfigError(f"species {species!r} is not in the gasifier gas {SPECIES}")
    if not 0.0 < fraction < 1.0:
        raise ConfigError(f"burnout fraction = {fraction}, must be in (0, 1)")
    solution, reactor, network = _batch_network(T_K, p_Pa, X, energy, reactions)
    k = SPECIES.index(species)
    Y0 = solution.Y[k]
    if Y0 <= 0.0:
        raise ConfigError(f"burnout of {species}: it is absent from the initial mixture")
    target = (1.0 - fraction) * Y0
    t_prev, y_prev = 0.0, Y0
    while network.time < t_max_s:
        network.step()
        t_now, y_now = network.time, reactor.phase.Y[k]
        if y_now <= target:
            if y_now <= 0.0:
                return t_now
            w = math.log(y_prev / target) / math.log(y_prev / y_now)
            return t_prev + w * (t_now - t_prev)
        t_prev, y_prev = t_now, y_now
    raise ModelRangeError(
        f"{species} burnout: only {1.0 - y_prev / Y0:.4g} of it consumed after t_max = {t_max_s} s "
        f"(asked {fraction})"
    )


def shift_equilibrium_constants(T_K):
    """Equilibrium constant of CO + H2O = CO2 + H2: kinetic k_f/k_b and thermodynamic.

    Parameters
    ----------
    T_K : float or array_like
        Temperature [K].

    Returns
    -------
    K_kinetic, K_thermo : ndarray
        k_f/k_b of the two shift rows of Table 6.2 (both second order, so
        unit-free), and exp(-Delta G0/RT) from the NASA polynomials. The
        shift pair of the mechanism relaxes to K_kinetic, which is within
        3.7 % of K_thermo over 800-1300 K (0.13 % at 1000 K).
    """
    solution = gas()
    T = np.atleast_1d(np.asarray(T_K, dtype=float))
    kf, kb = reaction_index("water_gas_shift_forward"), reaction_index("water_gas_shift_backward")
    idx = {s: SPECIES.index(s) for s in ("CO", "H2O", "CO2", "H2")}
    K_kin, K_th = np.empty_like(T), np.empty_like(T)
    for i, Ti in enumerate(T):
        _check_state(Ti, ct.one_atm, solution)
        solution.TP = Ti, ct.one_atm
        k = solution.forward_rate_constants
        K_kin[i] = k[kf] / k[kb]
        g = solution.standard_gibbs_RT
        K_th[i] = math.exp(-(g[idx["CO2"]] + g[idx["H2"]] - g[idx["CO"]] - g[idx["H2O"]]))
    return K_kin.reshape(np.shape(T_K)), K_th.reshape(np.shape(T_K))
