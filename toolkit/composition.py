"""Compositions of the gasifier gas: species, molar masses, checked fraction tables, mass <-> mole.

Pure numpy, no Cantera: the scene checks its gas tables with these functions
(``toolkit.scene``), and the mixture thermo (``toolkit.gasmix``) and the full
model's gas phase (``fullmodel.fluids.gas``) use the same checks and constants.

Molar masses are the sums of the atomic weights of each formula, with the
conventional standard atomic weights of CIAAW (H 1.008, C 12.011, N 14.007,
O 15.999), the values Cantera holds for its elements; ``tests/test_scene_gasifier.py``
checks them against ``gasmix.gas_mixture().molecular_weights``.
"""

from __future__ import annotations

import math
from collections.abc import Mapping

import numpy as np

from .errors import ConfigError

SPECIES = ("H2O", "CO2", "CO", "H2", "N2", "CH4", "C6H6", "O2")
"""The gasifier gas species, in the order of the mixture's species arrays."""

MASS_FRACTION_SUM_TOLERANCE = 1e-6
"""Fractions (mass or mole) may miss 1 by at most this much (they are then used as given, normalised)."""

BASES = ("mass", "mole")
"""What a fraction table holds: mass fractions Y_i or mole fractions X_i."""

ATOMIC_WEIGHT_G_MOL = {"H": 1.008, "C": 12.011, "N": 14.007, "O": 15.999}
"""Conventional standard atomic weights [g/mol] (CIAAW), as Cantera's element table."""

FORMULA = {"H2O": {"H": 2, "O": 1}, "CO2": {"C": 1, "O": 2}, "CO": {"C": 1, "O": 1}, "H2": {"H": 2},
           "N2": {"N": 2}, "CH4": {"C": 1, "H": 4}, "C6H6": {"C": 6, "H": 6}, "O2": {"O": 2}}
"""Atoms per molecule of each species."""

MOLAR_MASS_KG_MOL = np.array([sum(n * ATOMIC_WEIGHT_G_MOL[e] for e, n in FORMULA[s].items()) for s in SPECIES]) * 1e-3
"""Molar mass of each species in ``SPECIES`` order [kg/mol]."""


def fraction_vector(fractions, key: str, basis: str = "mass") -> np.ndarray:
    """Check a species -> fraction table and return it in ``SPECIES`` order (as given, not normalised).

    Parameters
    ----------
    fractions : Mapping
        Species name -> fraction [-]; species not named are 0.
    key : str
        The name of the table in messages (a scene key such as ``gasifier.initial_gas_fractions``).
    basis : {'mass', 'mole'}
        What the fractions are (named in messages only).

    Returns
    -------
    ndarray, shape (8,)

    Raises
    ------
    ConfigError
        Not a non-empty table; a species not in ``SPECIES`` (named, with the allowed ones); a
        negative or non-finite fraction (key, value, range [0, 1]); a sum further than
        ``MASS_FRACTION_SUM_TOLERANCE`` from 1 (the sum and the tolerance).
    """
    if basis not in BASES:
        raise ConfigError(f"{key}: basis = {basis!r} is not allowed; allowed values: {', '.join(map(repr, BASES))}")
    if not isinstance(fractions, Mapping) or not fractions:
        raise ConfigError(f"{key} = {fractions!r}: must be a non-empty table species -> {basis} fraction over "
                          f"{', '.join(SPECIES)}")
    vector = np.zeros(len(SPECIES))
    for name, value in fractions.items():
        if name not in SPECIES:
            raise ConfigError(f"{key}: species {name!r} is not in the gasifier gas; allowed species: "
                              f"{', '.join(SPECIES)}")
        if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
            raise ConfigError(f"{key}.{name}: expected a number, got {value!r}")
        value = float(value)
        if not (math.isfinite(value) and value >= 0.0):
            raise ConfigError(f"{key}.{name} = {value!r} is out of range; allowed [0.0, 1.0] ({basis} fraction)")
        vector[SPECIES.index(name)] = value
    total = float(vector.sum())
    if abs(total - 1.0) > MASS_FRACTION_SUM_TOLERANCE:
        raise ConfigError(f"{key}: {basis} fractions sum to {total:.10g}, must be 1 within "
                          f"{MASS_FRACTION_SUM_TOLERANCE} (allowed [{1.0 - MASS_FRACTION_SUM_TOLERANCE:.10g}, "
                          f"{1.0 + MASS_FRACTION_SUM_TOLERANCE:.10g}])")
    return vector


def mass_from_mole(X) -> np.ndarray:
    """Mass fractions Y_i = X_i M_i / sum_j X_j M_j from mole fractions in ``SPECIES`` order (last axis)."""
    weighted = np.asarray(X, float) * MOLAR_MASS_KG_MOL
    return weighted / weighted.sum(axis=-1, keepdims=True)


def mole_from_mass(Y) -> np.ndarray:
    """Mole fractions X_i = (Y_i / M_i) / sum_j (Y_j / M_j) from mass fractions in ``SPECIES`` order (last axis)."""
    moles = np.asarray(Y, float) / MOLAR_MASS_KG_MOL
    return moles / moles.sum(axis=-1, keepdims=True)


def mass_fraction_table(fractions, basis: str, key: str) -> dict[str, float]:
    """A checked species -> fraction table of either basis as normalised mass fractions.

    Returns a dict over the species with a non-zero fraction, in ``SPECIES`` order, summing to 1
    (the form ``fullmodel.fluids.gas.IdealGas`` and ``PhaseInlet`` take). Raises as :func:`fraction_vector`.
    """
    vector = fraction_vector(fractions, key, basis)
    vector = vector / vector.sum()
    Y = mass_from_mole(vector) if basis == "mole" else vector
    return {s: float(y) for s, y in zip(SPECIES, Y) if y > 0.0}


def mole_fraction_of(species: str, fractions, basis: str, key: str) -> float:
    """Mole fraction of one species in a checked table of either basis (normalised)."""
    if species not in SPECIES:
        raise ConfigError(f"species {species!r} is not in the gasifier gas; allowed species: {', '.join(SPECIES)}")
    vector = fraction_vector(fractions, key, basis)
    vector = vector / vector.sum()
    X = mole_from_mass(vector) if basis == "mass" else vector
    return float(X[SPECIES.index(species)])


NORMAL_T_K = 273.15
"""Temperature of the normal state of a flow given in Nm3 [K] (DIN 1343)."""
NORMAL_P_PA = 101325.0
"""Pressure of that normal state [Pa]."""
R_J_MOL_K = 8.31446261815324
"""Molar gas constant [J/(mol K)] (2019 SI, exact)."""


def normal_flow_kg_s(Nm3_h: float, mass_fractions: dict) -> float:
    """Mass flow [kg/s] of an ideal-gas flow of ``Nm3_h`` normal cubic metres per hour of the composition
    ``mass_fractions`` (species -> mass fraction, summing to 1): p_N M / (R T_N) per Nm3."""
    Y = fraction_vector(mass_fractions, "normal flow composition", "mass")
    M = 1.0 / float(np.sum(Y / MOLAR_MASS_KG_MOL))
    return Nm3_h / 3600.0 * NORMAL_P_PA * M / (R_J_MOL_K * NORMAL_T_K)

