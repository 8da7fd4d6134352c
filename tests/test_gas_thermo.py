"""Numba thermo and transport of the gasifier gas against Cantera's Solution of the mechanism."""

import numpy as np
import pytest

from cdmelt.toolkit.chemistry import gas
from cdmelt.toolkit.errors import ConfigError
from cdmelt.toolkit.gas_thermo import (
    GAS_CONSTANT_J_KMOL_K,
    SPECIES,
    density_kg_m3_nb,
    gas_thermo_data,
    mean_molar_mass_kg_kmol_nb,
    mixture_conductivity_W_mK_nb,
    mixture_cp_J_kgK_nb,
    mixture_enthalpy_J_kg_nb,
    mixture_properties,
    mixture_viscosity_Pa_s_nb,
    species_cp_J_kgK_nb,
    species_enthalpy_J_kg_nb,
    temperature_from_enthalpy_nb,
)

TEMPERATURES_K = np.linspace(300.0, 2500.0, 23)


def compositions():
    """Pure species, a syngas, an air-like and a tar-rich mix, and random mixtures."""
    rng = np.random.default_rng(7)
    rows = list(np.eye(len(SPECIES)))
    named = [
        {"N2": 0.5, "CO": 0.2, "CO2": 0.13, "H2O": 0.1, "CH4": 0.03, "H2": 0.02, "C6H6": 0.01, "O2": 0.01},
        {"N2": 0.767, "O2": 0.233},
        {"C6H6": 0.4, "H2O": 0.3, "O2": 0.1, "N2": 0.2},
    ]
    rows += [np.array([c.get(s, 0.0) for s in SPECIES]) for c in named]
    for _ in range(6):
        y = rng.random(len(SPECIES))
        rows.append(y / y.sum())
    return rows


def test_species_cp_and_enthalpy_match_cantera_to_round_off():
    d, g = gas_thermo_data(), gas()
    worst_cp = worst_h = 0.0
    for T in TEMPERATURES_K:
        g.TP = T, 101325.0
        cp_ref = g.standard_cp_R * GAS_CONSTANT_J_KMOL_K / g.molecular_weights
        h_ref = g.standard_enthalpies_RT * GAS_CONSTANT_J_KMOL_K * T / g.molecular_weights
        for k in range(len(SPECIES)):
            worst_cp = max(worst_cp, abs(species_cp_J_kgK_nb(d, k, T) / cp_ref[k] - 1.0))
            # scale: |h| or c_p T, whichever larger (h crosses zero for some species)
            scale = max(abs(h_ref[k]), cp_ref[k] * T)
            worst_h = max(worst_h, abs(species_enthalpy_J_kg_nb(d, k, T) - h_ref[k]) / scale)
    assert worst_cp < 1e-12 and worst_h < 1e-12, (worst_cp, worst_h)


def test_mixture_properties_match_cantera():
    """h and c_p to 1e-12, density to 1e-13, Wilke viscosity and Mathur conductivity to 1e-10 relative."""
    d, g = gas_thermo_data(), gas()
    p = 2.0e5
    worst = {"cp": 0.0, "h": 0.0, "rho": 0.0, "W": 0.0, "mu": 0.0, "k": 0.0}
    for Y in compositions():
        for T in TEMPERATURES_K:
            g.TPY = T, p, Y
            worst["cp"] = max(worst["cp"], abs(mixture_cp_J_kgK_nb(d, T, Y) / g.cp_mass - 1))
            scale = max(abs(g.enthalpy_mass), g.cp_mass * T)
            worst["h"] = max(worst["h"], abs(mixture_enthalpy_J_kg_nb(d, T, Y) - g.enthalpy_mass) / scale)
            worst["rho"] = max(worst["rho"], abs(density_kg_m3_nb(d, T, Y, p) / g.density_mass - 1))
            worst["W"] = max(worst["W"], abs(mean_molar_mass_kg_kmol_nb(d, Y) / g.mean_molecular_weight - 1))
            worst["mu"] = max(worst["mu"], abs(mixture_viscosity_Pa_s_nb(d, T, Y) / g.viscosity - 1))
            worst["k"] = max(worst["k"], abs(mixture_conductivity_W_mK_nb(d, T, Y) / g.thermal_conductivity - 1))
    limits = {"cp": 1e-12, "h": 1e-12, "rho": 1e-13, "W": 1e-13, "mu": 1e-10, "k": 1e-10}
    assert all(worst[q] < limits[q] for q in limits), worst


def test_temperature_from_enthalpy_inverts_h():
    d = gas_thermo_data()
    for Y in compositions():
        for T in TEMPERATURES_K + 0.37:  # off the 1000 K joint, where NASA h jumps by ~1e-6 relative
            h = mixture_enthalpy_J_kg_nb(d, T, Y)
            for guess in (250.0, 1000.0, 5000.0):
                T_back, ok = temperature_from_enthalpy_nb(d, h, Y, guess)
                assert ok and abs(T_back - T) < 1e-9 * T, (Y, T, guess, T_back)
    Y = compositions()[-1]
    T_low, ok_low = temperature_from_enthalpy_nb(d, mixture_enthalpy_J_kg_nb(d, 150.0, Y), Y, 900.0)
    T_high, ok_high = temperature_from_enthalpy_nb(d, mixture_enthalpy_J_kg_nb(d, 6500.0, Y), Y, 900.0)
    assert (T_low, ok_low, T_high, ok_high) == (200.0, False, 6000.0, False)


def test_front_end_matches_kernels_and_refuses_bad_input():
    Y = compositions()[8]
    out = mixture_properties(np.array([400.0, 1800.0]), np.array([Y, Y]), 101325.0)
    d = gas_thermo_data()
    assert out[1, 2] == mixture_enthalpy_J_kg_nb(d, 1800.0, Y)
    assert out[0, 3] == mixture_viscosity_Pa_s_nb(d, 400.0, Y)
    with pytest.raises(ConfigError, match="'Ar'"):
        mixture_properties(1000.0, {"Ar": 1.0})
    with pytest.raises(ConfigError, match="sum to 0.9, must be 1"):
        mixture_properties(1000.0, {"N2": 0.9})
    with pytest.raises(ConfigError, match=r"T_K = 150.0 K, must be in \[200.0, 6000.0\]"):
        mixture_properties(150.0, {"N2": 1.0})
    with pytest.raises(ConfigError, match=r"T_K = 7000.0 K"):
        mixture_properties([1000.0, 7000.0], np.array([Y, Y]))
    with pytest.raises(ConfigError, match=r"Y\[0, 2\] = -0.1"):
        mixture_properties(1000.0, np.array([[0.6, 0.5, -0.1, 0, 0, 0, 0, 0]]))
    with pytest.raises(ConfigError, match="p_Pa"):
        mixture_properties(1000.0, {"N2": 1.0}, p_Pa=-1.0)


def test_numba_mixture_thermo_on_cell_arrays_matches_cantera():
    """Species on the first axis, cells (3, 4): h, c_p against Cantera, T(h) back to T, range refused."""
    from cdmelt.toolkit.errors import ModelRangeError
    from cdmelt.toolkit.gas_thermo import NumbaMixtureThermo

    thermo, g = NumbaMixtureThermo(), gas()
    rng = np.random.default_rng(3)
    T = rng.uniform(300.0, 2500.0, (3, 4))
    Y = rng.random((8, 3, 4))
    Y /= Y.sum(axis=0)
    h, cp = thermo.enthalpy_J_kg(T, Y), thermo.cp_J_kgK(T, Y)
    for idx in np.ndindex(T.shape):
        g.TPY = T[idx], 101325.0, Y[(slice(None),) + idx]
        assert abs(h[idx] - g.enthalpy_mass) < 1e-12 * max(abs(g.enthalpy_mass), g.cp_mass * T[idx])
        assert abs(cp[idx] / g.cp_mass - 1.0) < 1e-12
    T_back = thermo.temperature_K(h, Y, np.full(T.shape, 1000.0))
    assert np.max(np.abs(T_back - T) / T) < 1e-11
    assert thermo.species == SPECIES and thermo.T_range_K == (200.0, 6000.0)
    T_bad = T.copy()
    T_bad[1, 2] = 7000.0
    with pytest.raises(ModelRangeError, match=r"7000 K at cell \(1, 2\)"):
        thermo.enthalpy_J_kg(T_bad, Y)
    with pytest.raises(ModelRangeError, match=r"at cell \(0, 0\)"):
        thermo.temperature_K(np.full(T.shape, -1e9), Y, T)
