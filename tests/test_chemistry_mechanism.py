"""Homogeneous mechanism (toolkit.chemistry, data/gasifier_mechanism.yaml): data, units, equilibrium, conservation."""

import math

import cantera as ct
import numpy as np
import pytest
from scipy.integrate import solve_ivp

from cdmelt.toolkit import chemistry
from cdmelt.toolkit.errors import ConfigError, ModelRangeError
from cdmelt.toolkit.gasmix import SPECIES, gas_mixture
from cdmelt.toolkit.refdata import read_table

R_J_KMOL_K = 8314.462618  # CODATA 2018
ATM_Pa = 101325.0
ELEMENTS = ("C", "H", "O", "N")


def pairs(text):
    if not isinstance(text, str):
        return {}
    return {k: float(v) for k, v in (item.split(":") for item in text.split(";"))}


@pytest.fixture(scope="module")
def table():
    frame = read_table("table_6_2_kinetics.csv")[0]
    return frame[frame["class"] == "homogeneous"].set_index("reaction_id")


def test_mechanism_has_the_8_species_in_gasmix_order_and_the_8_reactions_of_table_6_2(table):
    gas = chemistry.gas()
    assert gas is chemistry.gas()
    assert tuple(gas.species_names) == SPECIES
    assert gas.n_reactions == len(chemistry.REACTION_IDS) == 8
    assert tuple(table.index) == chemistry.REACTION_IDS
    assert chemistry.mechanism_path().name == "gasifier_mechanism.yaml"


def test_every_rate_constant_order_and_stoichiometry_is_the_table_6_2_row(table):
    """The YAML carries the CSV transcription exactly, in the pinned units (Ea per mol -> J/kmol inside Cantera)."""
    gas = chemistry.gas()
    for i, rid in enumerate(chemistry.REACTION_IDS):
        row, reaction = table.loc[rid], gas.reaction(i)
        assert reaction.reactants == pairs(row.reactants), rid
        assert reaction.products == pairs(row.products), rid
        assert not reaction.reversible, rid
        assert reaction.rate.pre_exponential_factor == pytest.approx(row.pre_exponential, rel=1e-12), rid
        assert reaction.rate.temperature_exponent == 0.0
        # Cantera stores Ea in J/kmol: the table's J/mol times 1000
        assert reaction.rate.activation_energy == pytest.approx(1000.0 * row.activation_energy, rel=1e-12), rid
        expected_orders = pairs(row.orders)
        effective = {s: reaction.orders.get(s, reaction.reactants.get(s, 0.0))
                     for s in set(reaction.orders) | set(reaction.reactants)}
        effective = {s: o for s, o in effective.items() if o != 0.0}
        assert effective == expected_orders, rid


def test_thermo_and_transport_are_those_of_gasmix():
    mech, mix = chemistry.gas(), gas_mixture()
    X = "H2O:0.15, CO2:0.1, CO:0.2, H2:0.1, N2:0.3, CH4:0.05, C6H6:0.05, O2:0.05"
    for T in (250.0, 700.0, 1000.0, 1001.0, 2500.0, 5000.0):
        mech.TPX = T, ATM_Pa, X
        mix.TPX = T, ATM_Pa, X
        np.testing.assert_array_equal(mech.standard_enthalpies_RT, mix.standard_enthalpies_RT)
        np.testing.assert_array_equal(mech.standard_entropies_R, mix.standard_entropies_R)
        np.testing.assert_array_equal(mech.standard_cp_R, mix.standard_cp_R)
        # the same Lennard-Jones data, entered in other units: equal to round-off
        assert mech.viscosity == pytest.approx(mix.viscosity, rel=1e-12)
        assert mech.thermal_conductivity == pytest.approx(mix.thermal_conductivity, rel=1e-12)


def concentrations_kmol_m3(T_K, p_Pa, X):
    c_total = p_Pa / (R_J_KMOL_K * T_K)
    return {s: c_total * X.get(s, 0.0) for s in SPECIES}


def hand_rate(A, E_J_mol, orders, c, T_K):
    """rate = A exp(-E/(R T)) prod [X]^n, [X] in kmol/m3, E in J/mol: the pinned convention."""
    rate = A * math.exp(-E_J_mol * 1000.0 / (R_J_KMOL_K * T_K))
    for s, n in orders.items():
        rate *= c[s] ** n
    return rate


def test_homogeneous_rates_are_the_hand_evaluated_table_6_2_laws(table):
    T, p = 1300.0, 2.0 * ATM_Pa
    X = {"H2O": 0.15, "CO2": 0.1, "CO": 0.2, "H2": 0.1, "N2": 0.3, "CH4": 0.05, "C6H6": 0.02, "O2": 0.08}
    gas = chemistry.gas()
    gas.TPX = T, p, X
    rates = chemistry.homogeneous_rates(T, p, gas.Y)
    c = concentrations_kmol_m3(T, p, X)
    expected = [hand_rate(table.loc[r].pre_exponential, table.loc[r].activation_energy,
                          pairs(table.loc[r].orders), c, T) for r in chemistry.REACTION_IDS]
    np.testing.assert_allclose(rates.rates_of_progress_kmol_m3_s, expected, rtol=1e-6)
    nu = np.zeros((len(SPECIES), 8))
    for j, r in enumerate(chemistry.REACTION_IDS):
        for s, n in pairs(table.loc[r].reactants).items():
            nu[SPECIES.index(s), j] -= n
        for s, n in pairs(table.loc[r].products).items():
            nu[SPECIES.index(s), j] += n
    np.testing.assert_allclose(rates.production_kg_m3_s, gas.molecular_weights * (nu @ expected),
                               rtol=1e-6, atol=1e-12)
    # the reactions conserve mass: the species sources sum to zero
    assert abs(rates.production_kg_m3_s.sum()) <= 1e-12 * np.abs(rates.production_kg_m3_s).max()


def test_homogeneous_rates_take_several_states_at_once():
    gas = chemistry.gas()
    states = []
    for T, X in ((900.0, "CO:0.1, O2:0.05, H2O:0.1, N2:0.75"), (1500.0, "CH4:0.02, O2:0.1, N2:0.88")):
        gas.TPX = T, ATM_Pa, X
        states.append((T, gas.Y.copy()))
    T = np.array([s[0] for s in states])
    Y = np.array([s[1] for s in states])
    many = chemistry.homogeneous_rates(T, ATM_Pa, Y)
    assert many.production_kg_m3_s.shape == (2, 8) and many.heat_release_W_m3.shape == (2,)
    for i, (Ti, Yi) in enumerate(states):
        one = chemistry.homogeneous_rates(Ti, ATM_Pa, Yi)
        np.testing.assert_array_equal(many.production_kg_m3_s[i], one.production_kg_m3_s)
        assert many.heat_release_W_m3[i] == one.heat_release_W_m3


def test_bad_states_raise_with_the_quantity_named():
    Y = np.zeros(8)
    Y[SPECIES.index("N2")] = 1.0
    with pytest.raises(ModelRangeError, match="T = 100.0 K"):
        chemistry.homogeneous_rates(100.0, ATM_Pa, Y)
    with pytest.raises(ConfigError, match="sums to"):
        chemistry.homogeneous_rates(1000.0, ATM_Pa, 0.5 * Y)
    with pytest.raises(ConfigError, match="unknown homogeneous reaction"):
        chemistry.reaction_index("co_combustion")


# --- the unit convention: CO burnout ------------------------------------------------

CO_MIX = {"CO": 0.01, "O2": 0.05, "H2O": 0.10, "N2": 0.84}
CO_T_K = 1200.0


def hand_co_burnout_s(A, E_J_per_unit, E_unit_J, conc_per_kmol_m3, rate_to_kmol_m3_s):
    """Independent integration of d[CO]/dt = -k [CO][O2]^0.25[H2O]^0.5, isothermal, constant p, 99 % burnout.

    Moles N (per m3 of initial gas); the volume follows the ideal gas as the moles change
    (CO + 0.5 O2 -> CO2 removes 0.5 mol per mol CO). Concentrations are converted to the
    convention's unit (conc_per_kmol_m3) before the rate law, and the rate back to kmol/(m3 s).
    """
    k = A * math.exp(-E_J_per_unit * E_unit_J / (R_J_KMOL_K / 1000.0 * CO_T_K))
    c0 = ATM_Pa / (R_J_KMOL_K * CO_T_K)
    N0 = np.array([CO_MIX["CO"], CO_MIX["O2"], CO_MIX["H2O"], 0.0, CO_MIX["N2"]]) * c0  # CO O2 H2O CO2 N2

    def rhs(t, N):
        V = N.sum() / c0
        c = np.maximum(N / V, 0.0) * conc_per_kmol_m3
        r = rate_to_kmol_m3_s * k * c[0] * c[1] ** 0.25 * c[2] ** 0.5 * V
        return [-r, -0.5 * r, 0.0, r, 0.0]

    def burnt(t, N):
        return N[0] - 0.01 * N0[0]
    burnt.terminal = True
    sol = solve_ivp(rhs, (0.0, 1e12), N0, method="LSODA", events=burnt, rtol=1e-11, atol=1e-22)
    return sol.t_events[0][0]


# (A, Ea per unit, J per unit of Ea, concentration unit per kmol/m3, rate unit -> kmol/(m3 s))
PINNED = (3.165e12, 1.8e5, 1.0, 1.0, 1.0)                      # kmol, m3, s; Ea in J/mol
OTHER_CONVENTIONS = {
    "Ea in J/kmol": (3.165e12, 1.8e5, 1e-3, 1.0, 1.0),
    "mol, m3, s": (3.165e12, 1.8e5, 1.0, 1e3, 1e-3),
    "mol, cm3, s": (3.165e12, 1.8e5, 1.0, 1e-3, 1e3),
}


def test_co_burnout_time_of_the_mechanism_is_the_hand_integral_of_the_pinned_rate():
    """1 % CO, 5 % O2, 10 % H2O in N2, 1200 K, 1 atm, isothermal: ~21 ms to burn 99 % of the CO.

    Quick check: k = 3.165e12 exp(-1.8e5/(8.314*1200)) = 4.63e4; [O2]^0.25 [H2O]^0.5 =
    (5.08e-4)^0.25 (1.016e-3)^0.5 = 4.78e-3; k_eff = 221 1/s, ln(100)/221 = 20.8 ms
    (a little longer as O2 is consumed).
    """
    t_cantera = chemistry.burnout_time_s("CO", CO_T_K, ATM_Pa, CO_MIX, reactions=["co_oxidation"])
    t_hand = hand_co_burnout_s(*PINNED)
    assert t_hand == pytest.approx(0.0212, rel=0.01)
    assert t_cantera == pytest.approx(t_hand, rel=1e-5)


@pytest.mark.parametrize("name", sorted(OTHER_CONVENTIONS))
def test_co_burnout_time_differs_by_orders_of_magnitude_under_the_other_conventions(name):
    t_pinned = chemistry.burnout_time_s("CO", CO_T_K, ATM_Pa, CO_MIX, reactions=["co_oxidation"])
    t_other = hand_co_burnout_s(*OTHER_CONVENTIONS[name])
    assert abs(math.log10(t_other / t_pinned)) > 2.0


def test_pinned_co_rate_is_near_westbrook_dryer_and_the_other_readings_are_not():
    """Westbrook & Dryer (1981): 10^14.6 exp(-40 kcal/mol / RT) [CO][H2O]^0.5[O2]^0.25 in cm, mol, s.

    In kmol, m3, s (total order 1.75): A = 10^14.6 * 10^(3 (1 - 1.75)) = 10^12.35.
    """
    t_wd = hand_co_burnout_s(10 ** 12.35, 40.0 * 4184.0, 1.0, 1.0, 1.0)
    t_pinned = hand_co_burnout_s(*PINNED)
    assert 1.0 < t_pinned / t_wd < 3.0                   # same process, within a factor 3 at 1200 K
    for name, convention in OTHER_CONVENTIONS.items():
        ratio = hand_co_burnout_s(*convention) / t_wd
        assert not 0.1 < ratio < 10.0, name


def test_burnout_that_does_not_happen_raises():
    with pytest.raises(ModelRangeError, match="CO burnout"):
        chemistry.burnout_time_s("CO", 600.0, ATM_Pa, CO_MIX, reactions=["co_oxidation"], t_max_s=1e-3)


# --- equilibrium and conservation -------------------------------------------------


def mole_fractions(Y):
    x = Y / chemistry.gas().molecular_weights
    return x / x.sum()


def test_lean_batch_at_fixed_T_p_ends_in_cantera_equilibrium():
    """All fuels with excess O2 at 1500 K, 1 atm: the long-time state is Cantera's equilibrate('TP').

    The global steps are irreversible, so the dissociation products of the equilibrium
    (X_CO = 1.8e-6, X_H2 = 7e-7 here) are absent from the batch: minor species are compared
    to 1e-5 absolute, the major ones to 1e-4 relative.
    """
    X = {"CO": 0.02, "H2": 0.02, "CH4": 0.005, "C6H6": 0.002, "O2": 0.10, "H2O": 0.05, "CO2": 0.05, "N2": 0.753}
    history = chemistry.batch_constant_pressure(1500.0, ATM_Pa, X, 1e4, energy=False)
    gas = ct.Solution(str(chemistry.mechanism_path()))
    gas.TPX = 1500.0, ATM_Pa, X
    gas.equilibrate("TP")
    x_batch = mole_fractions(history.Y[-1])
    major = [SPECIES.index(s) for s in ("H2O", "CO2", "N2", "O2")]
    minor = [SPECIES.index(s) for s in ("CO", "H2", "CH4", "C6H6")]
    np.testing.assert_allclose(x_batch[major], gas.X[major], rtol=1e-4)
    np.testing.assert_allclose(x_batch[minor], gas.X[minor], atol=1e-5)
    assert np.all(history.T_K == 1500.0)


def shift_only_state(T_K):
    X = {"CO": 0.2, "H2O": 0.3, "CO2": 0.1, "H2": 0.1, "N2": 0.3}
    history = chemistry.batch_constant_pressure(T_K, ATM_Pa, X, 1e3, energy=False)
    x = dict(zip(SPECIES, mole_fractions(history.Y[-1])))
    species = [chemistry.gas().species(s) for s in ("CO", "H2O", "CO2", "H2", "N2")]
    eq = ct.Solution(thermo="ideal-gas", species=species)
    eq.TPX = T_K, ATM_Pa, X
    eq.equilibrate("TP")
    return x, dict(zip(eq.species_names, eq.X))


def test_shift_pair_at_1000_K_relaxes_to_cantera_equilibrium_of_the_same_species():
    """At 1000 K the Table 6.2 shift pair has k_f/k_b = 1.4335 against K = 1.4354 (NASA thermo)."""
    x, x_eq = shift_only_state(1000.0)
    for s in x_eq:
        assert x[s] == pytest.approx(x_eq[s], rel=1e-3), s


def test_shift_pair_relaxes_to_its_kinetic_constant_which_departs_from_thermo_away_from_1000_K():
    x, x_eq = shift_only_state(1600.0)
    K_kin, K_th = chemistry.shift_equilibrium_constants(1600.0)
    assert x["CO2"] * x["H2"] / (x["CO"] * x["H2O"]) == pytest.approx(K_kin, rel=1e-6)
    assert K_kin / K_th == pytest.approx(0.90, abs=0.005)
    assert x["CO"] > x_eq["CO"] * 1.01


def test_shift_pair_is_thermodynamically_consistent_within_4_percent_over_800_1300_K():
    T = np.linspace(800.0, 1300.0, 11)
    K_kin, K_th = chemistry.shift_equilibrium_constants(T)
    deviation = np.abs(K_kin / K_th - 1.0)
    assert deviation.max() == pytest.approx(0.0363, abs=5e-4)      # at 1300 K; 0.13 % at 1000 K
    assert deviation[4] < 0.0015
    # with Ea read per kmol the ratio would collapse to A_f/A_b = 0.022
    assert 2.778e2 / 1.263e4 / K_th[4] < 0.02


def element_mass_fractions(Y):
    gas = chemistry.gas()
    out = []
    for el in ELEMENTS:
        aw = gas.atomic_weight(el)
        out.append(sum(Y[..., k] * gas.n_atoms(s, el) * aw / gas.molecular_weights[k]
                       for k, s in enumerate(SPECIES)))
    return np.stack(out, axis=-1)


def test_adiabatic_batch_conserves_elements_and_enthalpy():
    """Syngas with tar, methane and air at 1100 K, constant p, adiabatic, all 8 reactions."""
    X = {"CO": 0.15, "H2": 0.1, "CH4": 0.03, "C6H6": 0.01, "H2O": 0.15, "CO2": 0.08, "O2": 0.06, "N2": 0.42}
    history = chemistry.batch_constant_pressure(1100.0, ATM_Pa, X, 20.0, energy=True)
    assert history.T_K[-1] > history.T_K[0] + 100.0          # the oxygen burnt: something happened
    assert history.Y[-1, SPECIES.index("O2")] < 1e-6
    h = history.enthalpy_J_kg
    assert np.max(np.abs(h - h[0])) <= 1e-8 * np.max(np.abs(h))
    elements = element_mass_fractions(history.Y)
    np.testing.assert_allclose(elements, np.broadcast_to(elements[0], elements.shape), rtol=1e-9, atol=1e-14)


def test_isothermal_batch_keeps_its_temperature():
    history = chemistry.batch_constant_pressure(1200.0, ATM_Pa, CO_MIX, 0.05, energy=False)
    assert np.all(history.T_K == 1200.0)
    assert history.Y[-1, SPECIES.index("CO")] < 1e-3 * history.Y[0, SPECIES.index("CO")]
