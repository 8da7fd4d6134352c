"""Gasifier gas mixture: thermo against reference values, transport against CoolProp and hand mixing."""

import CoolProp.CoolProp as CP
import numpy as np
import pytest

from cdmelt.toolkit.errors import ConfigError, ModelRangeError
from cdmelt.toolkit.gasmix import SPECIES, gas_mixture, gas_property_table, mass_fraction_vector, mixture_properties

R_J_molK = 8.314462618  # CODATA 2018
ATOMIC_WEIGHT = {"H": 1.008, "C": 12.011, "N": 14.007, "O": 15.999}  # IUPAC conventional values
ATOMS = {
    "H2O": {"H": 2, "O": 1}, "CO2": {"C": 1, "O": 2}, "CO": {"C": 1, "O": 1}, "H2": {"H": 2},
    "N2": {"N": 2}, "CH4": {"C": 1, "H": 4}, "C6H6": {"C": 6, "H": 6}, "O2": {"O": 2},
}
MOLAR_MASS_kg_mol = {
    s: 1e-3 * sum(n * ATOMIC_WEIGHT[a] for a, n in atoms.items()) for s, atoms in ATOMS.items()
}
COOLPROP_NAME = {
    "H2O": "Water", "CO2": "CarbonDioxide", "CO": "CarbonMonoxide", "H2": "Hydrogen",
    "N2": "Nitrogen", "CH4": "Methane", "C6H6": "Benzene", "O2": "Oxygen",
}
# An arbitrary syngas-like test composition (mass fractions, every species present).
SYNGAS_Y = {"N2": 0.5, "CO": 0.2, "CO2": 0.13, "H2O": 0.1, "CH4": 0.03, "H2": 0.02, "C6H6": 0.01, "O2": 0.01}
ATM_Pa = 101325.0


def pure(species, T_K, p_Pa=ATM_Pa):
    return mixture_properties(T_K, p_Pa, {species: 1.0})


def test_solution_is_cached_has_the_8_species_and_no_reactions():
    gas = gas_mixture()
    assert gas is gas_mixture()
    assert tuple(gas.species_names) == SPECIES
    assert gas.n_reactions == 0
    assert gas.transport_model == "mixture-averaged"
    expected_kg_mol = [MOLAR_MASS_kg_mol[s] for s in SPECIES]
    np.testing.assert_allclose(gas.molecular_weights * 1e-3, expected_kg_mol, rtol=1e-4)


def test_cp_of_nitrogen_at_300_K_is_the_nist_value():
    # NIST fluid data: c_p(N2, 300 K, 1 atm) = 1.041 kJ/(kg K), real gas. The ideal-gas value
    # (NIST-JANAF, Chase 1998) is 29.125 J/(mol K) / 28.0134 g/mol = 1039.7 J/(kg K).
    cp_J_kgK = pure("N2", 300.0).state.cp_J_kgK
    assert cp_J_kgK == pytest.approx(1041.0, rel=0.002)
    assert cp_J_kgK == pytest.approx(29.125 / 28.0134e-3, rel=5e-4)


# Standard enthalpies of formation at 298.15 K [kJ/mol] and their stated uncertainties:
# CO2, H2O(g), CO: CODATA key values (Cox, Wagman & Medvedev 1989); C6H6(g): NIST WebBook (Pedley 1986).
FORMATION_kJ_mol = {
    "CO2": (-393.51, 0.13), "H2O": (-241.826, 0.040), "CO": (-110.53, 0.17), "C6H6": (82.9, 0.9),
    "H2": (0.0, 0.001), "N2": (0.0, 0.001), "O2": (0.0, 0.001),
}


@pytest.mark.parametrize("species", sorted(FORMATION_kJ_mol))
def test_enthalpy_at_298_K_is_the_formation_enthalpy(species):
    # Hand calculation for CO2: -393.51 kJ/mol / 44.009 g/mol = -8.9416 MJ/kg.
    dHf_kJ_mol, uncertainty_kJ_mol = FORMATION_kJ_mol[species]
    h_J_kg = pure(species, 298.15).enthalpy_J_kg
    assert h_J_kg * MOLAR_MASS_kg_mol[species] / 1e3 == pytest.approx(dHf_kJ_mol, abs=uncertainty_kJ_mol)


def test_enthalpy_of_co2_is_minus_8_94_MJ_per_kg():
    assert pure("CO2", 298.15).enthalpy_J_kg == pytest.approx(-393.51e3 / 44.009e-3, rel=1e-3)


@pytest.mark.parametrize("species", SPECIES)
@pytest.mark.parametrize("T_K", [300.0, 500.0])
def test_cp_agrees_with_coolprop_ideal_gas(species, T_K):
    # Independent fits: 0.5 %; the NASA 1993 benzene fit and CoolProp's benzene (Thol et al. 2012)
    # differ by up to 1.3 % near 400 K, so benzene is held to 1.5 %.
    tolerance = 0.015 if species == "C6H6" else 0.005
    reference = CP.PropsSI("Cp0mass", "T", T_K, "P", 1e4, COOLPROP_NAME[species])
    assert pure(species, T_K).state.cp_J_kgK == pytest.approx(reference, rel=tolerance)


@pytest.mark.parametrize("species", ["N2", "O2", "CO2", "CH4", "H2", "C6H6"])
def test_pure_species_transport_agrees_with_coolprop_at_500_K(species):
    # Chapman-Enskog with Lennard-Jones parameters vs the reference correlations in CoolProp: 3 %.
    # Benzene checks the Svehla (1962) parameters this module adds.
    state = pure(species, 500.0).state
    fluid = COOLPROP_NAME[species]
    assert state.viscosity_Pa_s == pytest.approx(CP.PropsSI("V", "T", 500.0, "P", ATM_Pa, fluid), rel=0.03)
    assert state.conductivity_W_mK == pytest.approx(CP.PropsSI("L", "T", 500.0, "P", ATM_Pa, fluid), rel=0.03)


@pytest.mark.parametrize("T_K", [500.0, 1000.0, 2000.0])
def test_water_vapour_conductivity_is_well_above_iapws(T_K):
    # A documented limitation: viscosity within 5 % of IAPWS 2008, conductivity 12-35 % above IAPWS 2011.
    state = pure("H2O", T_K).state
    mu_ref = CP.PropsSI("V", "T", T_K, "P", ATM_Pa, "Water")
    k_ref = CP.PropsSI("L", "T", T_K, "P", ATM_Pa, "Water")
    mu_diff, k_diff = state.viscosity_Pa_s / mu_ref - 1, state.conductivity_W_mK / k_ref - 1
    print(f"H2O at {T_K} K vs IAPWS: mu {mu_diff:+.1%}, k {k_diff:+.1%}")
    assert state.viscosity_Pa_s == pytest.approx(mu_ref, rel=0.05)
    assert 0.12 < state.conductivity_W_mK / k_ref - 1.0 < 0.35


def syngas_mole_fractions():
    n = {s: y / MOLAR_MASS_kg_mol[s] for s, y in SYNGAS_Y.items()}
    total = sum(n.values())
    return {s: v / total for s, v in n.items()}


@pytest.mark.parametrize("T_K", [400.0, 1500.0])
def test_mixture_transport_is_wilke_viscosity_and_mathur_conductivity(T_K):
    # Hand mixing of the pure-species values: Wilke (J. Chem. Phys. 18 (1950) 517)
    #   mu = sum_i x_i mu_i / sum_j x_j Phi_ij,
    #   Phi_ij = (1 + (mu_i/mu_j)^(1/2) (M_j/M_i)^(1/4))^2 / (8 (1 + M_i/M_j))^(1/2);
    # Mathur, Tondon & Saxena (Mol. Phys. 12 (1967) 569): k = (sum x_i k_i + 1 / sum(x_i / k_i)) / 2.
    x = syngas_mole_fractions()
    mu = {s: pure(s, T_K).state.viscosity_Pa_s for s in x}
    k = {s: pure(s, T_K).state.conductivity_W_mK for s in x}
    M = MOLAR_MASS_kg_mol

    def phi(i, j):
        return (1 + (mu[i] / mu[j]) ** 0.5 * (M[j] / M[i]) ** 0.25) ** 2 / (8 * (1 + M[i] / M[j])) ** 0.5

    mu_wilke = sum(x[i] * mu[i] / sum(x[j] * phi(i, j) for j in x) for i in x)
    k_mathur = 0.5 * (sum(x[i] * k[i] for i in x) + 1.0 / sum(x[i] / k[i] for i in x))
    state = mixture_properties(T_K, ATM_Pa, SYNGAS_Y).state
    assert state.viscosity_Pa_s == pytest.approx(mu_wilke, rel=1e-9)
    assert state.conductivity_W_mK == pytest.approx(k_mathur, rel=1e-9)


@pytest.mark.parametrize("T_K", [300.0, 1200.0])
def test_mixture_density_cp_and_enthalpy_are_ideal_mixing(T_K):
    p_Pa = 2e5
    result = mixture_properties(T_K, p_Pa, SYNGAS_Y)
    # rho = p / (R T sum_i Y_i / M_i)
    rho_hand = p_Pa / (R_J_molK * T_K * sum(y / MOLAR_MASS_kg_mol[s] for s, y in SYNGAS_Y.items()))
    assert result.state.density_kg_m3 == pytest.approx(rho_hand, rel=1e-4)
    cp_hand = sum(y * pure(s, T_K).state.cp_J_kgK for s, y in SYNGAS_Y.items())
    h_hand = sum(y * pure(s, T_K).enthalpy_J_kg for s, y in SYNGAS_Y.items())
    assert result.state.cp_J_kgK == pytest.approx(cp_hand, rel=1e-10)
    assert result.enthalpy_J_kg == pytest.approx(h_hand, rel=1e-10)


def test_mass_fractions_must_sum_to_one():
    with pytest.raises(ConfigError, match="sum to 0.9"):
        mixture_properties(1000.0, ATM_Pa, {"N2": 0.7, "CO": 0.2})
    assert mass_fraction_vector({"N2": 0.7, "CO": 0.3 + 1e-9}).sum() == pytest.approx(1.0)


def test_unknown_or_negative_species_are_config_errors():
    with pytest.raises(ConfigError, match="'Ar'"):
        mixture_properties(1000.0, ATM_Pa, {"N2": 0.9, "Ar": 0.1})
    with pytest.raises(ConfigError, match="CO"):
        mixture_properties(1000.0, ATM_Pa, {"N2": 1.1, "CO": -0.1})


def test_temperature_outside_the_polynomials_is_a_range_error():
    with pytest.raises(ModelRangeError, match="200"):
        mixture_properties(150.0, ATM_Pa, {"N2": 1.0})
    with pytest.raises(ModelRangeError, match="6000"):
        mixture_properties(6500.0, ATM_Pa, {"N2": 1.0})
    with pytest.raises(ConfigError, match="pressure"):
        mixture_properties(1000.0, 0.0, {"N2": 1.0})


def test_gas_table_interpolates_within_1e_4_and_holds_sensible_enthalpy():
    table = gas_property_table(SYNGAS_Y, 300.0, 2000.0, n_points=1001)
    T_mid_K = table.T0_K + (np.arange(1000) + 0.5) * table.dT_K
    interpolated = table.eval(T_mid_K)
    direct = [mixture_properties(T, ATM_Pa, SYNGAS_Y) for T in T_mid_K]
    for name in ("density_kg_m3", "cp_J_kgK", "conductivity_W_mK", "viscosity_Pa_s"):
        exact = np.array([getattr(r.state, name) for r in direct])
        assert np.max(np.abs(interpolated[name] / exact - 1.0)) < 1e-4, name
    # Enthalpy row: h(T) - h(298.15 K) of this composition (thesis Eq. 13).
    h_ref = mixture_properties(298.15, ATM_Pa, SYNGAS_Y).enthalpy_J_kg
    h_sensible = np.array([r.enthalpy_J_kg for r in direct]) - h_ref
    np.testing.assert_allclose(interpolated["enthalpy_J_kg"], h_sensible, rtol=1e-4, atol=1.0)
