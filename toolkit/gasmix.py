"""Ideal-gas mixture of the 8 gasifier species (H2O, CO2, CO, H2, N2, CH4, C6H6, O2), backed by Cantera.

The species, their order and the fraction checks are those of ``toolkit.composition``.

Thermo: NASA 7-coefficient polynomials, 200-6000 K (McBride, Gordon & Reno, NASA TM-4513, 1993),
absolute enthalpies (elements at 298.15 K have h = 0). Transport: mixture-averaged, Lennard-Jones
parameters of GRI-Mech 3.0 and, for C6H6, of Svehla (NASA TR R-132, 1962). No reactions. Sources and
the known differences from reference correlations: ``docs/notes/gasmix.md``. The Solution is shared
per process and is not thread-safe.
"""

from functools import lru_cache
from typing import NamedTuple

import cantera as ct
import numpy as np

from cdmelt.toolkit.composition import MASS_FRACTION_SUM_TOLERANCE, SPECIES, fraction_vector  # noqa: F401 (re-exported)
from cdmelt.toolkit.errors import ConfigError, ModelRangeError
from cdmelt.toolkit.fluidprops import FluidState, PropertyTable


_BENZENE_TRANSPORT = dict(
    geometry="nonlinear",
    well_depth=412.3 * ct.boltzmann,  # epsilon/k_B = 412.3 K (Svehla 1962)
    diameter=5.349e-10,  # sigma = 5.349 Angstrom (Svehla 1962)
    dipole=0.0,
    polarizability=0.0,
    rotational_relaxation=1.0,
)


class MixtureProperties(NamedTuple):
    """What :func:`mixture_properties` returns: the property set and the enthalpy."""

    state: FluidState
    enthalpy_J_kg: float
    """Absolute specific enthalpy [J/kg], formation enthalpy included (see module docstring)."""


@lru_cache(maxsize=1)
def gas_mixture():
    """The cached Cantera ideal-gas Solution of the 8 gasifier species, no reactions.

    Returns
    -------
    cantera.Solution
        Species in the order of ``SPECIES``; NASA-polynomial thermo from
        ``nasa_gas.yaml``; mixture-averaged transport (module docstring for
        sources). Valid 200-6000 K (the polynomial range).
    """
    thermo = {s.name: s for s in ct.Species.list_from_file("nasa_gas.yaml") if s.name in SPECIES}
    transport = {s.name: s.transport for s in ct.Species.list_from_file("gri30.yaml") if s.name in SPECIES}
    transport["C6H6"] = ct.GasTransportData(**_BENZENE_TRANSPORT)
    species = []
    for name in SPECIES:
        sp = thermo[name]
        sp.transport = transport[name]
        species.append(sp)
    return ct.Solution(
        name="cdmelt-gasifier-gas",
        thermo="ideal-gas",
        kinetics="none",
        species=species,
        transport_model="mixture-averaged",
    )


def mass_fraction_vector(mass_fractions):
    """Check a species -> mass fraction mapping and return it in ``SPECIES`` order.

    Parameters
    ----------
    mass_fractions : dict
        Species name -> mass fraction [-]; species not named are 0.

    Returns
    -------
    ndarray, shape (8,)

    Raises
    ------
    ConfigError
        A species not in ``SPECIES``, a negative or non-finite fraction, or a
        sum further than ``MASS_FRACTION_SUM_TOLERANCE`` from 1
        (:func:`toolkit.composition.fraction_vector`).
    """
    return fraction_vector(mass_fractions, "gas composition", "mass")


def _set_state(gas, T_K, p_Pa, Y):
    T_K = float(T_K)
    if not gas.min_temp <= T_K <= gas.max_temp:
        raise ModelRangeError(
            f"gasifier gas temperature T = {T_K} K is outside the NASA-polynomial range "
            f"[{gas.min_temp}, {gas.max_temp}] K"
        )
    if not (np.isfinite(p_Pa) and p_Pa > 0.0):
        raise ConfigError(f"gas pressure p = {p_Pa} Pa, must be > 0")
    gas.TPY = T_K, float(p_Pa), Y


def mixture_properties(T_K, p_Pa, mass_fractions):
    """Properties of the gasifier gas at one state.

    Parameters
    ----------
    T_K : float
        Temperature [K], 200-6000 K.
    p_Pa : float
        Pressure [Pa], > 0 (ideal gas: only the density depends on it).
    mass_fractions : dict
        Species name -> mass fraction [-], summing to 1; absent species are 0.

    Returns
    -------
    MixtureProperties
        ``state``: density (ideal gas), c_p, mixture-averaged k and mu;
        ``enthalpy_J_kg``: absolute enthalpy (formation included).

    Raises
    ------
    ConfigError
        Bad composition or pressure (see :func:`mass_fraction_vector`).
    ModelRangeError
        Temperature outside 200-6000 K.

    References
    ----------
    McBride et al. (1993) NASA TM-4513 (thermo); GRI-Mech 3.0 and Svehla
    (1962) (Lennard-Jones parameters); Cantera mixture-averaged transport.
    """
    gas = gas_mixture()
    _set_state(gas, T_K, p_Pa, mass_fraction_vector(mass_fractions))
    state = FluidState(
        density_kg_m3=gas.density_mass,
        cp_J_kgK=gas.cp_mass,
        conductivity_W_mK=gas.thermal_conductivity,
        viscosity_Pa_s=gas.viscosity,
        T_K=gas.T,
    )
    return MixtureProperties(state, gas.enthalpy_mass)


CHAR_REACTANTS = ("O2", "CO2", "H2O")
"""The gas reactants of the three char reactions, in ``particle_laws.CHAR_REACTIONS`` order."""


def char_reactant_diffusivities_m2_s(T_K, p_Pa, Y) -> np.ndarray:
    """Mixture-averaged diffusivities of O2, CO2 and H2O [m2/s] in n gas states, (n, 3).

    ``T_K`` (n,) in the NASA range, ``p_Pa`` > 0, ``Y`` (n, 8) mass fractions in `SPECIES` order
    (each state's sum 1 within ``MASS_FRACTION_SUM_TOLERANCE``). Cantera's ``mix_diff_coeffs`` (the
    film-diffusion conductance of the char reactions, ``particle_laws.film_conductance_kg_m2sPa``).
    """
    gas = gas_mixture()
    T = np.atleast_1d(np.asarray(T_K, float))
    Y = np.atleast_2d(np.asarray(Y, float))
    index = [gas.species_index(s) for s in CHAR_REACTANTS]
    order = [gas.species_index(s) for s in SPECIES]
    out = np.empty((T.size, len(CHAR_REACTANTS)))
    for i in range(T.size):
        y = np.zeros(gas.n_species)
        y[order] = Y[i]
        _set_state(gas, T[i], p_Pa, y)
        out[i] = gas.mix_diff_coeffs[index]
    return out


def gas_property_table(mass_fractions, T_min_K, T_max_K, p_Pa=101325.0, n_points=1001):
    """Tabulate the gasifier gas of one fixed composition over temperature.

    Parameters
    ----------
    mass_fractions : dict
        Species name -> mass fraction [-], summing to 1.
    T_min_K, T_max_K : float
        Table range [K], inside 200-6000 K.
    p_Pa : float
        Pressure [Pa].
    n_points : int
        Grid points (default 1001).

    Returns
    -------
    PropertyTable
        Its enthalpy row is the sensible enthalpy ``h(T) - h(298.15 K)`` of
        this composition (thesis Eq. 13); the absolute enthalpy at 298.15 K,
        formation included, is ``mixture_properties(298.15, p_Pa, Y).enthalpy_J_kg``.
    """
    Y = mass_fraction_vector(mass_fractions)
    gas = gas_mixture()

    def sample(T_K):
        _set_state(gas, T_K, p_Pa, Y)
        return gas.density_mass, gas.cp_mass, gas.thermal_conductivity, gas.viscosity, gas.enthalpy_mass

    composition = ", ".join(f"{name} {y:.4g}" for name, y in zip(SPECIES, Y) if y > 0.0)
    return PropertyTable.from_sampler(
        sample, T_min_K, T_max_K, n_points, f"gasifier gas ({composition}) at {p_Pa} Pa"
    )
