"""Gasifier particle laws (toolkit.particle_laws): exact element and energy ledgers, rates against hand calculations."""

import math

import CoolProp.CoolProp as CP
import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from cdmelt.toolkit import chemistry, materials, melting
from cdmelt.toolkit import particle_laws as pl
from cdmelt.toolkit.gasmix import SPECIES

DATA = pl.law_data()
MSW, COAL, SLAG = (pl.particle_class(n) for n in ("msw", "coal", "slag"))
R_J_MOLK = 8.314462618
ATM_Pa = 101325.0
T_BOIL = pl.WATER_BOILING_POINT_K
LATENT_TEST_J_KG = 4.0e5  # a test input: Table 6.1 gives no latent heat of MSW ash or slag


def gas_X(**x):
    X = np.zeros(8)
    for s, v in x.items():
        X[SPECIES.index(s)] = v
    return X / X.sum()


SYNGAS_X = gas_X(H2O=0.12, CO2=0.1, CO=0.15, H2=0.08, N2=0.5, CH4=0.02, O2=0.03)


def cantera_enthalpy_J(dm_gas, T_K):
    """sum_k dm_k h_k(T) from Cantera itself (independent of the NASA kernel)."""
    gas = chemistry.gas()
    gas.TP = T_K, ATM_Pa
    return float(np.dot(dm_gas, gas.partial_molar_enthalpies / gas.molecular_weights))


def assert_ledger(masses, T, new, T_new, heat, dm_gas, gas_enthalpy, H_old=None, H_new=None, melt_J=0.0,
                  melt_masses=np.zeros(4), T_exchange=None):
    """Energy, element and mass balance of one step, to round-off of the absolute enthalpies.

    The gas species are exchanged at T_exchange (default: the start-of-step temperature T).
    """
    H_old = pl.particle_enthalpy_J(masses, T) if H_old is None else H_old
    H_new = pl.particle_enthalpy_J(new, T_new) if H_new is None else H_new
    scale = (np.sum(np.abs(masses * pl.component_enthalpy_J_kg(T))) + abs(heat) + abs(melt_J)
             + float(np.dot(np.abs(dm_gas), np.abs(DATA.nasa[:, 6]) * 8314.0 / DATA.molar_mass)) + 1e-300)
    assert abs((H_new - H_old + melt_J) - (heat - gas_enthalpy)) <= 1e-12 * scale
    T_x = T if T_exchange is None else T_exchange
    assert gas_enthalpy == pytest.approx(cantera_enthalpy_J(dm_gas, T_x), rel=1e-10, abs=1e-12 * scale)
    before = pl.component_elements_kmol(masses)
    after = pl.component_elements_kmol(new) + pl.component_elements_kmol(melt_masses) + pl.species_elements_kmol(dm_gas)
    np.testing.assert_allclose(after, before, rtol=1e-13, atol=1e-15 * max(before.max(), 1e-300))
    assert np.sum(new) + np.sum(melt_masses) + np.sum(dm_gas) == pytest.approx(np.sum(masses), rel=1e-13)
    assert np.all(new >= 0.0)


# --- data --------------------------------------------------------------------------


def test_devolatilization_split_of_table_6_2_balances_every_element():
    """C1.088H1.732N0.023O0.361 -> 0.088 C + 0.03 CO2 + 0.065 H2 + 0.061 H2O + 0.08 C6H6 + 0.24 CO
    + 0.25 CH4 + 0.0115 N2: the thesis's split balances (nothing to close)."""
    atoms = {"C(s)": {"C": 1}, "CO2": {"C": 1, "O": 2}, "H2": {"H": 2}, "H2O": {"H": 2, "O": 1},
             "C6H6": {"C": 6, "H": 6}, "CO": {"C": 1, "O": 1}, "CH4": {"C": 1, "H": 4}, "N2": {"N": 2}}
    split = pl.devolatilization_split()
    formula = pl.volatile_formula()
    assert formula == {"C": 1.088, "H": 1.732, "N": 0.023, "O": 0.361}
    for el in ("C", "H", "O", "N"):
        products = sum(nu * atoms[s].get(el, 0) for s, nu in split.items())
        assert products == pytest.approx(formula[el], abs=1e-12), el
    # mass yields: char + gases = the volatile, exactly
    assert DATA.devol_char_yield + DATA.devol_gas_yield.sum() == pytest.approx(1.0, abs=1e-15)
    assert DATA.devol_char_yield == pytest.approx(0.088 * 12.011 / 20.911624, rel=1e-12)


def test_volatile_formula_is_not_the_table_6_1_element_analysis():
    """Table 6.1 (dry): C 51.81, H 7.48, N 1.40, O 30.92 % = VM 79.89 % + FC 11.72 %; the VM then holds
    C 40.09 % -> mass fraction of C in VM 0.502, of O 0.387. The Table 6.2 formula has 0.625 and 0.276.
    The laws follow the formula (it is what the split balances); the mismatch is the thesis's."""
    aw = {el: chemistry.gas().atomic_weight(el) for el in "CHON"}
    f = pl.volatile_formula()
    M = sum(n * aw[el] for el, n in f.items())
    assert f["C"] * aw["C"] / M == pytest.approx(0.625, abs=1e-3)
    assert f["O"] * aw["O"] / M == pytest.approx(0.276, abs=1e-3)
    assert (51.81 - 11.72) / 79.89 == pytest.approx(0.502, abs=1e-3)


def test_formation_enthalpies():
    # liquid water: -285.830 kJ/mol / 18.015 g/mol = -15.866 MJ/kg
    assert DATA.formation[pl.WATER] == pytest.approx(-285.830e3 / 18.015e-3, rel=1e-6)
    # volatile: its products at 298.15 K (CODATA/NASA): per kmol of volatile
    # 0.03(-393.51) + 0.061(-241.826) + 0.08(82.9) + 0.24(-110.53) + 0.25(-74.87) = -65.16 MJ/kmol
    hand = (0.03 * -393.51 + 0.061 * -241.826 + 0.08 * 82.9 + 0.24 * -110.53 + 0.25 * -74.87) * 1e6
    assert DATA.formation[pl.VOLATILE] == pytest.approx(hand / 20.9116, rel=2e-3)
    assert DATA.formation[pl.CHAR] == 0.0 and DATA.formation[pl.ASH] == 0.0


@pytest.mark.parametrize("T", [250.0, 298.15, 999.0, 1000.0, 1001.0, 1800.0, 3500.0])
def test_species_enthalpy_kernel_is_cantera(T):
    gas = chemistry.gas()
    gas.TP = T, ATM_Pa
    expected = gas.partial_molar_enthalpies / gas.molecular_weights
    got = [pl.species_enthalpy_J_kg_nb(DATA, k, T) for k in range(8)]
    # atol: h(H2) ~ 0 near 298 K is a difference of terms of order R T / M ~ 1e6 J/kg
    np.testing.assert_allclose(got, expected, rtol=1e-12, atol=1e-6)


def test_properties_are_the_table_6_1_weighting_of_toolkit_materials():
    received = materials.msw_as_received_mass_fractions()
    masses = np.array([received["water"], received["volatile"], received["fixed_carbon"], received["ash"]]) * 0.01
    for T in (300.0, 800.0, 1400.0):
        assert pl.particle_cp_J_kgK(masses, T) == pytest.approx(materials.composition_cp_J_kgK(received, T), rel=1e-12)
        assert pl.particle_cp_J_kgK_nb(DATA, masses, T) == pytest.approx(pl.particle_cp_J_kgK(masses, T), rel=1e-13)
    rho = materials.composition_density_kg_m3(received)
    assert pl.particle_density_kg_m3(masses, MSW.component_density_kg_m3) == pytest.approx(rho, rel=1e-12)
    assert pl.particle_density_kg_m3_nb(masses, MSW.component_density_kg_m3) == pytest.approx(rho, rel=1e-13)
    assert COAL.component_density_kg_m3[pl.CHAR] == 800.0 and SLAG.component_density_kg_m3[pl.ASH] == 2200.0
    coal = materials.gasifier_solid("coal", 1000.0)
    assert pl.particle_cp_J_kgK(np.array([0, 0, 1.0, 0]), 1000.0) == pytest.approx(coal.cp_J_kgK, rel=1e-12)


@settings(max_examples=50, deadline=None)
@given(m=st.lists(st.floats(0.0, 1.0), min_size=4, max_size=4).filter(lambda v: sum(v) > 1e-3),
       T=st.floats(280.0, 1600.0))
def test_enthalpy_kernel_twins_agree_and_dH_dT_is_m_cp(m, T):
    masses = np.array(m)
    H = pl.particle_enthalpy_J(masses, T)
    assert pl.particle_enthalpy_J_nb(DATA, masses, T) == pytest.approx(H, rel=1e-13, abs=1e-9)
    dT = 1e-3
    slope = (pl.particle_enthalpy_J(masses, T + dT) - pl.particle_enthalpy_J(masses, T - dT)) / (2 * dT)
    assert slope == pytest.approx(masses.sum() * pl.particle_cp_J_kgK(masses, T), rel=1e-6)


def test_boiling_point_and_ledger_latent_heat_against_iapws95():
    assert T_BOIL == pytest.approx(CP.PropsSI("T", "P", ATM_Pa, "Q", 0, "Water"), abs=1e-3)
    latent = pl.species_enthalpy_J_kg_nb(DATA, pl.H2O, T_BOIL) - pl.component_enthalpy_J_kg_nb(DATA, pl.WATER, T_BOIL)
    iapws = CP.PropsSI("H", "P", ATM_Pa, "Q", 1, "Water") - CP.PropsSI("H", "P", ATM_Pa, "Q", 0, "Water")
    assert latent == pytest.approx(2268.5e3, rel=1e-3)
    assert latent == pytest.approx(iapws, rel=6e-3)  # Table 6.1's 4200 J/(kg K) against IAPWS's liquid


def test_new_particle_state():
    s = pl.new_particle_state("msw", 0.05, 300.0)
    rho = materials.composition_density_kg_m3(materials.msw_as_received_mass_fractions())
    assert s[:4].sum() == pytest.approx(rho * math.pi / 6 * 0.05**3, rel=1e-12)
    assert s[pl.WATER] / s[:4].sum() == pytest.approx(0.4371, rel=1e-12)
    assert np.all(s[5:] == 0.0) and s[4] == 300.0
    assert pl.new_particle_state("coal", 0.06, 300.0)[pl.CHAR] == pytest.approx(800 * math.pi / 6 * 0.06**3)
    with pytest.raises(pl.ConfigError, match="particle class"):
        pl.new_particle_state("wood", 0.05, 300.0)


# --- vaporization --------------------------------------------------------------------


def wet_masses(scale=1e-3):
    return np.array([0.44, 0.45, 0.066, 0.047]) * scale


def area_m2(masses, cls=MSW):
    d = melting.sphere_diameter_m(pl.particle_density_kg_m3(masses, cls.component_density_kg_m3), masses.sum())
    return math.pi * d * d


def test_vaporization_at_the_boiling_point_evaporates_at_the_eq_32_rate():
    masses, h, Tg, dt = wet_masses(), 40.0, 900.0, 0.5
    new, T_new, heat, dm_gas, ge = pl.vaporization_step_nb(DATA, masses, T_BOIL, MSW.component_density_kg_m3,
                                                           h, Tg, dt, T_BOIL)
    latent = pl.species_enthalpy_J_kg_nb(DATA, pl.H2O, T_BOIL) - pl.component_enthalpy_J_kg_nb(DATA, pl.WATER, T_BOIL)
    q = h * area_m2(masses) * (Tg - T_BOIL) * dt
    assert T_new == T_BOIL
    assert heat == pytest.approx(q, rel=1e-10)
    assert dm_gas[pl.H2O] == pytest.approx(q / latent, rel=1e-12)
    assert masses[pl.WATER] - new[pl.WATER] == pytest.approx(q / latent, rel=1e-12)
    assert_ledger(masses, T_BOIL, new, T_new, heat, dm_gas, ge)


def test_vaporization_step_that_reaches_the_boiling_point_splits_at_the_crossing():
    masses, h, Tg = wet_masses(), 40.0, 900.0
    T0 = 300.0
    rate = h * area_m2(masses) / (masses.sum() * pl.particle_cp_J_kgK(masses, T0))
    t_star = math.log((Tg - T0) / (Tg - T_BOIL)) / rate
    dt = 2 * t_star
    new, T_new, heat, dm_gas, ge = pl.vaporization_step_nb(DATA, masses, T0, MSW.component_density_kg_m3,
                                                           h, Tg, dt, T_BOIL)
    latent = pl.species_enthalpy_J_kg_nb(DATA, pl.H2O, T_BOIL) - pl.component_enthalpy_J_kg_nb(DATA, pl.WATER, T_BOIL)
    assert T_new == T_BOIL
    assert dm_gas[pl.H2O] == pytest.approx(h * area_m2(masses) * (Tg - T_BOIL) * t_star / latent, rel=1e-10)
    sensible = pl.particle_enthalpy_J(masses, T_BOIL) - pl.particle_enthalpy_J(masses, T0)
    assert heat == pytest.approx(sensible + dm_gas[pl.H2O] * latent, rel=1e-12)


@settings(max_examples=150, deadline=None)
@given(mw=st.floats(1e-7, 1e-2), rest=st.floats(1e-6, 1e-2), T=st.floats(280.0, 420.0), h=st.floats(1.0, 500.0),
       Tg=st.floats(280.0, 2000.0), dt=st.floats(1e-4, 200.0))
def test_vaporization_balances_exactly(mw, rest, T, h, Tg, dt):
    masses = np.array([mw, 0.7 * rest, 0.2 * rest, 0.1 * rest])
    out = pl.vaporization_step_nb(DATA, masses, T, MSW.component_density_kg_m3, h, Tg, dt, T_BOIL)
    assert_ledger(masses, T, *out, T_exchange=T_BOIL)          # the vapour leaves at the boiling point
    if out[3][pl.H2O] > 0.0:
        assert out[1] == T_BOIL


# --- devolatilization ------------------------------------------------------------------


def test_devolatilization_is_the_table_6_2_first_order_rate_and_split():
    masses = np.array([0.0, 2e-3, 3e-4, 2e-4])
    T, dt = 800.0, 0.5
    k = 2.0e11 * math.exp(-1.8e5 / (R_J_MOLK * T))                 # = 0.353 1/s
    assert k == pytest.approx(0.353, rel=2e-3)
    new, T_new, heat, dm_gas, ge = pl.devolatilization_step_nb(DATA, masses, T, MSW.component_density_kg_m3,
                                                               30.0, 1000.0, dt)
    dm = masses[pl.VOLATILE] * (1.0 - math.exp(-k * dt))
    assert masses[pl.VOLATILE] - new[pl.VOLATILE] == pytest.approx(dm, rel=1e-9)
    # per kmol of volatile 0.24 kmol CO, 0.08 kmol C6H6 ...
    assert dm_gas[pl.CO] == pytest.approx(dm / 20.911624 * 0.24 * 28.010, rel=1e-4)
    assert dm_gas[pl.C6H6] == pytest.approx(dm / 20.911624 * 0.08 * 78.114, rel=1e-4)
    assert new[pl.CHAR] - masses[pl.CHAR] == pytest.approx(dm / 20.911624 * 0.088 * 12.011, rel=1e-4)
    assert dm_gas[pl.O2] == 0.0
    assert_ledger(masses, T, new, T_new, heat, dm_gas, ge)


def step_or_reject(law, *args):
    """Run a law; a step that heats the particle out of the c_p range raises by design: reject it."""
    try:
        return law(*args)
    except pl.ModelRangeError:
        assume(False)


@settings(max_examples=150, deadline=None)
@given(mv=st.floats(1e-9, 1e-2), mc=st.floats(0.0, 1e-3), ma=st.floats(0.0, 1e-3), T=st.floats(380.0, 1500.0),
       h=st.floats(5.0, 500.0), Tg=st.floats(300.0, 2000.0), dt=st.floats(1e-4, 100.0))
def test_devolatilization_balances_exactly(mv, mc, ma, T, h, Tg, dt):
    masses = np.array([0.0, mv, mc, ma])
    out = step_or_reject(pl.devolatilization_step_nb, DATA, masses, T, MSW.component_density_kg_m3, h, Tg, dt)
    assert_ledger(masses, T, *out)


# --- char surface reactions ---------------------------------------------------------------


@pytest.mark.parametrize("name", ["msw", "coal"])
def test_char_rates_are_table_6_2_per_area_and_pascal(name):
    cls = pl.particle_class(name)
    masses = np.array([0.0, 0.0, 0.1, 0.02 if name == "msw" else 0.0])
    T, p, dt = 1200.0, 1.5 * ATM_Pa, 2.0
    X = SYNGAS_X
    new, T_new, heat, dm_gas, ge = pl.surface_reactions_step_nb(
        DATA, masses, T, cls.component_density_kg_m3, 20.0, 1300.0, X, p, dt, cls.char_A, cls.char_E_J_mol,
        pl.NO_FILM_LIMIT, 0.7)
    A = {"msw": (5.88e-6, 5.88e-6, 5.0e-6), "coal": (4.53e-6, 4.13e-6, 4.13e-6)}[name]
    area = area_m2(masses, cls)
    burnt = [a * math.exp(-3.99e4 / (R_J_MOLK * T)) * X[SPECIES.index(s)] * p * area * dt
             for a, s in zip(A, ("O2", "CO2", "H2O"))]
    assert masses[pl.CHAR] - new[pl.CHAR] == pytest.approx(sum(burnt), rel=1e-9)
    n = np.array(burnt) / 12.011
    assert dm_gas[pl.O2] == pytest.approx(-n[0] * 31.998, rel=1e-9)
    assert dm_gas[pl.CO2] == pytest.approx((n[0] - n[1]) * 44.009, rel=1e-9)
    assert dm_gas[pl.CO] == pytest.approx((2 * n[1] + n[2]) * 28.010, rel=1e-9)
    assert dm_gas[pl.H2] == pytest.approx(n[2] * 2.016, rel=1e-9)
    assert dm_gas[pl.H2O] == pytest.approx(-n[2] * 18.015, rel=1e-9)
    assert_ledger(masses, T, new, T_new, heat, dm_gas, ge)


def burnout_time_coal_s(d0, T, dt):
    """Integrate the coal law at fixed particle temperature (gas at T_p, f_h = 0) until no char is left."""
    state = pl.new_particle_state("coal", d0, T)
    X = gas_X(O2=0.21, N2=0.79)
    t = 0.0
    while True:
        state, law, *_, removed = pl.particle_step_nb(DATA, COAL, state, 10.0, T, X, ATM_Pa, dt, pl.NO_FILM_LIMIT,
                                                      0.0, 0.0, melting.NONISO_CONSISTENT, T_BOIL)
        assert law == pl.LAW_SURFACE_REACTIONS and state[4] == pytest.approx(T, abs=1e-9)
        t += dt
        if removed:
            return t


def test_coal_burnout_time_pins_the_char_rate_per_area_and_pascal():
    """65 mm coal (800 kg/m3) at 1400 K in air: shrinking sphere of constant density,
    d(d)/dt = -2 R/rho, so t = rho d0 / (2 R) with R = 4.53e-6 exp(-39900/(R T)) p_O2 = 3.13e-3 kg/(m2 s):
    t = 800 * 0.065 / (2 * 3.13e-3) = 8310 s. With p in atm, or [O2] in kmol/m3, it would be
    27, 260 or 3000 years: not a particle that burns in a shaft furnace."""
    R = 4.53e-6 * math.exp(-39900.0 / (R_J_MOLK * 1400.0)) * 0.21 * ATM_Pa
    t_hand = 800.0 * 0.065 / (2.0 * R)
    assert t_hand == pytest.approx(8310.0, rel=1e-3)
    assert burnout_time_coal_s(0.065, 1400.0, 5.0) == pytest.approx(t_hand, rel=5e-3)
    c_O2 = 0.21 * ATM_Pa / (8314.462618 * 1400.0)
    year = 3.156e7
    for factor in (1.0 / ATM_Pa, 12.011 * c_O2 / (0.21 * ATM_Pa), c_O2 / (0.21 * ATM_Pa)):
        assert t_hand / factor > 25 * year


@settings(max_examples=150, deadline=None)
@given(mc=st.floats(1e-9, 1e-1), ma=st.floats(0.0, 1e-2), T=st.floats(400.0, 2000.0), h=st.floats(5.0, 500.0),
       Tg=st.floats(300.0, 2200.0), dt=st.floats(1e-4, 100.0), f_h=st.floats(0.0, 1.0),
       x=st.lists(st.floats(0.0, 1.0), min_size=8, max_size=8).filter(lambda v: sum(v) > 0.1),
       coal=st.booleans(), film_limited=st.one_of(st.none(), st.floats(1e-10, 1e-6)))
def test_surface_reactions_balance_exactly(mc, ma, T, h, Tg, dt, f_h, x, coal, film_limited):
    cls = COAL if coal else MSW
    masses = np.array([0.0, 0.0, mc, 0.0 if coal else ma])
    X = np.array(x) / sum(x)
    film = pl.NO_FILM_LIMIT if film_limited is None else np.full(3, film_limited)
    out = step_or_reject(pl.surface_reactions_step_nb, DATA, masses, T, cls.component_density_kg_m3, h, Tg, X,
                         ATM_Pa, dt, cls.char_A, cls.char_E_J_mol, film, f_h)
    assert_ledger(masses, T, *out)


def test_inert_heating_is_the_exponential_with_table_6_1_cp():
    masses = np.array([0.0, 0.0, 0.0, 0.01])
    T0, h, Tg, dt = 300.0, 25.0, 1200.0, 60.0
    new, T_new, heat, dm_gas, ge = pl.inert_heating_step_nb(DATA, masses, T0, SLAG.component_density_kg_m3, h, Tg, dt)
    tau = 0.01 * materials.cp_ash_J_kgK(T0) / (h * area_m2(masses, SLAG))
    assert T_new == pytest.approx(Tg + (T0 - Tg) * math.exp(-dt / tau), rel=1e-12)
    assert heat == pytest.approx(pl.particle_enthalpy_J(masses, T_new) - pl.particle_enthalpy_J(masses, T0), rel=1e-12)
    assert np.all(dm_gas == 0.0) and ge == 0.0


# --- combustion-melting (Appendix B) -------------------------------------------------------


def melting_state(masses, T, account, shrink=1.0):
    """Melt-stage arguments for masses whose solidus mass was ``shrink`` times the current one."""
    rho0 = pl.particle_density_kg_m3(masses, MSW.component_density_kg_m3)
    d0 = melting.sphere_diameter_m(rho0, shrink * masses.sum())
    cp0 = pl.particle_cp_J_kgK(masses, MSW.T_solidus_K)
    return d0, rho0, cp0


def melt_step(masses, T, account, d0, rho0, cp0, h, Tg, X, dt, f_h, mode):
    return pl.combustion_melting_step_nb(DATA, MSW, pl.MeltStage(d0, rho0, cp0, LATENT_TEST_J_KG),
                                         pl.GasAtParticle(h, Tg, X, ATM_Pa, pl.NO_FILM_LIMIT), masses, T, account,
                                         dt, f_h, mode)


@settings(max_examples=200, deadline=None)
@given(mc=st.floats(0.0, 1e-3), ma=st.floats(1e-6, 1e-2), theta=st.floats(0.0, 0.99), account=st.floats(0.0, 2e4),
       shrink=st.floats(1.0, 3.0), h=st.floats(1.0, 500.0), Tg=st.floats(800.0, 2200.0), dt=st.floats(1e-3, 100.0),
       f_h=st.floats(0.0, 1.0), mode=st.sampled_from([melting.NONISO_THESIS, melting.NONISO_CONSISTENT]))
def test_combustion_melting_balances_exactly(mc, ma, theta, account, shrink, h, Tg, dt, f_h, mode):
    masses = np.array([0.0, 0.0, mc, ma])
    T = MSW.T_solidus_K + theta * (MSW.T_liquidus_K - MSW.T_solidus_K)
    d0, rho0, cp0 = melting_state(masses, T, account, shrink)
    new, T_new, acc, heat, dm_gas, ge, melt_ash, melt_char, melt_J = melt_step(
        masses, T, account, d0, rho0, cp0, h, Tg, SYNGAS_X, dt, f_h, mode)
    H_old = pl.melting_stage_enthalpy_J_nb(DATA, masses, T, cp0, MSW.T_solidus_K) + account
    H_new = pl.melting_stage_enthalpy_J_nb(DATA, new, T_new, cp0, MSW.T_solidus_K) + acc
    assert_ledger(masses, T, new, T_new, heat, dm_gas, ge, H_old=H_old, H_new=H_new, melt_J=melt_J,
                  melt_masses=np.array([0.0, 0.0, melt_char, melt_ash]))
    assert melt_char == 0.0 or new[pl.ASH] == 0.0           # ash melts first
    assert acc >= -1e-9                                   # round-off of the consistent root only


def test_combustion_melting_without_char_is_toolkit_melting():
    masses = np.array([0.0, 0.0, 0.0, 0.01])
    d0, rho0, cp0 = melting_state(masses, 1421.0, 0.0)
    args = (1450.0, 300.0, d0, rho0, cp0)
    for mode in (melting.NONISO_THESIS, melting.NONISO_CONSISTENT):
        new, T_new, acc, heat, dm_gas, ge, melt_ash, melt_char, melt_J = melt_step(
            masses, *args, 40.0, 1800.0, SYNGAS_X, 5.0, 1.0, mode)
        ref = melting.nonisothermal_step_nb(0.01, 1450.0, 300.0, d0, rho0, cp0, LATENT_TEST_J_KG, 1421.0, 1573.0,
                                            40.0, 1800.0, 5.0, mode)
        assert new.sum() == ref[0] and T_new == ref[1] and acc == ref[2] and heat == pytest.approx(ref[3], rel=1e-9)
        assert melt_ash == ref[4] and melt_char == 0.0 and np.all(dm_gas == 0.0)


def test_combustion_melting_burns_char_and_melts_ash_first():
    masses = np.array([0.0, 0.0, 2e-3, 8e-3])
    d0, rho0, cp0 = melting_state(masses, 1421.0, 0.0)
    new, T_new, acc, heat, dm_gas, ge, melt_ash, melt_char, melt_J = melt_step(
        masses, 1425.0, 100.0, d0, rho0, cp0, 40.0, 1800.0, gas_X(O2=0.1, N2=0.9), 5.0, 1.0,
        melting.NONISO_CONSISTENT)
    assert melt_ash > 0.0 and melt_char == 0.0
    assert new[pl.CHAR] < masses[pl.CHAR] and dm_gas[pl.CO2] > 0.0 and dm_gas[pl.O2] < 0.0
    assert T_new > 1425.0
    # when the diameter law asks for more than the ash, the char goes with the melt
    new, T_new, acc, heat, dm_gas, ge, melt_ash, melt_char, melt_J = melt_step(
        masses, 1425.0, 1e4, d0, rho0, cp0, 40.0, 1800.0, gas_X(O2=0.1, N2=0.9), 5.0, 1.0,
        melting.NONISO_CONSISTENT)
    assert melt_ash == masses[pl.ASH] and melt_char > 0.0 and new[pl.ASH] == 0.0


@pytest.mark.parametrize("mode", [melting.NONISO_THESIS, melting.NONISO_CONSISTENT])
def test_slag_particle_is_removed_at_1517_K(mode):
    """Eq. 42 at constant density: beta = 1 - (1 - theta)^3 = 0.95 at theta = 1 - 0.05^(1/3) = 0.6316,
    T = 1421 + 0.6316 * 152 = 1517.0 K: the removal temperature of thesis Fig. 6.2."""
    state = pl.new_particle_state("slag", 0.015, 300.0)
    X, t = SYNGAS_X, 0.0
    while True:
        state, law, *_, removed = pl.particle_step_nb(DATA, SLAG, state, 30.0, 1700.0, X, ATM_Pa, 0.5,
                                                      pl.NO_FILM_LIMIT, LATENT_TEST_J_KG, 1.0, mode, T_BOIL)
        t += 0.5
        assert t < 1e5
        if removed:
            break
    T_remove = 1421.0 + (1.0 - 0.05 ** (1.0 / 3.0)) * 152.0
    assert T_remove == pytest.approx(1517.0, abs=0.05)
    assert state[4] == pytest.approx(T_remove, abs=1.0)
    assert 1.0 - state[:4].sum() / state[7] >= melting.REMOVAL_BETA


# --- the switch and a particle's life -------------------------------------------------------


def test_law_selection_follows_fig_3_2():
    s = pl.new_particle_state("msw", 0.03, 300.0)
    assert pl.select_law_nb(s) == pl.LAW_VAPORIZATION
    s[pl.WATER] = 0.0
    assert pl.select_law_nb(s) == pl.LAW_DEVOLATILIZATION
    s[pl.VOLATILE] = 0.0
    assert pl.select_law_nb(s) == pl.LAW_SURFACE_REACTIONS
    s[7] = s[:4].sum()
    assert pl.select_law_nb(s) == pl.LAW_COMBUSTION_MELTING
    s[7], s[pl.CHAR] = 0.0, 0.0
    assert pl.select_law_nb(s) == pl.LAW_INERT_HEATING
    assert sorted(pl.LAWS.values()) == list(range(5))


def test_reaching_the_solidus_records_the_storage_array_and_keeps_the_excess():
    masses = np.array([0.0, 0.0, 0.0, 0.01])
    state = np.zeros(pl.N_STATE)
    state[:4], state[4] = masses, 1400.0
    new, law, heat, *_ = pl.particle_step_nb(DATA, SLAG, state, 200.0, 2000.0, SYNGAS_X, ATM_Pa, 20.0,
                                             pl.NO_FILM_LIMIT, LATENT_TEST_J_KG, 1.0, melting.NONISO_CONSISTENT,
                                             T_BOIL)
    assert law == pl.LAW_INERT_HEATING and new[4] == 1421.0
    assert new[5] > 0.0                                                   # excess heat in the account
    stored = pl.particle_enthalpy_J(masses, 1421.0) + new[5] - pl.particle_enthalpy_J(masses, 1400.0)
    assert heat == pytest.approx(stored, rel=1e-12)
    assert new[7] == 0.01 and new[8] == 2200.0
    assert new[6] == pytest.approx(melting.sphere_diameter_m(2200.0, 0.01), rel=1e-14)
    assert new[9] == pytest.approx(materials.cp_ash_J_kgK(1421.0), rel=1e-12)


def coal_in_enriched_gas(film):
    state = pl.new_particle_state("coal", 0.02, 300.0)
    X = gas_X(O2=0.15, CO2=0.05, H2O=0.05, N2=0.75)
    T_max = 0.0
    for _ in range(100000):
        state, law, *_, removed = pl.particle_step_nb(DATA, COAL, state, 30.0, 1800.0, X, ATM_Pa, 2.0, film,
                                                      LATENT_TEST_J_KG, 1.0, melting.NONISO_CONSISTENT, T_BOIL)
        assert law == pl.LAW_SURFACE_REACTIONS and state[7] == 0.0
        T_max = max(T_max, state[4])
        if removed:
            return state, T_max
    raise AssertionError("coal did not burn out")


def test_film_conductance_is_sherwood_diffusivity_over_diameter_per_carbon_pascal():
    # Sh 2, D 2.7e-4 m2/s, d 65 mm, 1400 K: k_m = 8.31e-3 m/s; * 12.011 / (8314.46 * 1400) = 8.57e-9
    assert float(pl.film_conductance_kg_m2sPa(2.0, 2.7e-4, 0.065, 1400.0)) == pytest.approx(
        2.0 * 2.7e-4 / 0.065 * 12.011 / (8314.462618 * 1400.0), rel=1e-4)


def test_film_limit_is_in_series_with_the_kinetic_rate():
    T, p, dt = 1500.0, ATM_Pa, 1.0
    X = SYNGAS_X
    film = np.array([2e-8, 3e-8, 4e-8])
    burnt, dm_gas = pl.char_consumption_nb(DATA, 0.05, 1e-2, T, X, p, dt, COAL.char_A, COAL.char_E_J_mol, film)
    k = COAL.char_A * np.exp(-COAL.char_E_J_mol / (R_J_MOLK * T))
    p_j = X[[pl.O2, pl.CO2, pl.H2O]] * p
    assert burnt == pytest.approx(np.sum(p_j / (1 / k + 1 / film)) * 1e-2 * dt, rel=1e-12)
    no_film, _ = pl.char_consumption_nb(DATA, 0.05, 1e-2, T, X, p, dt, COAL.char_A, COAL.char_E_J_mol,
                                        pl.NO_FILM_LIMIT)
    assert no_film == pytest.approx(np.sum(p_j * k) * 1e-2 * dt, rel=1e-12)


def test_coal_with_kinetics_alone_runs_away_and_says_so():
    """15 % O2, h = 30 W/(m2 K): the Table 6.2 coal rate without a film limit heats the particle
    past 3240 K, where the fixed-carbon c_p of Table 6.1 turns negative."""
    with pytest.raises(pl.ModelRangeError, match="film-diffusion"):
        coal_in_enriched_gas(pl.NO_FILM_LIMIT)


def test_film_limited_coal_does_not_melt_stays_bounded_and_burns_out():
    gas = chemistry.gas()
    gas.TPX = 1800.0, ATM_Pa, gas_X(O2=0.15, CO2=0.05, H2O=0.05, N2=0.75)
    D = gas.mix_diff_coeffs[[pl.O2, pl.CO2, pl.H2O]]
    film = pl.film_conductance_kg_m2sPa(2.0, D, 0.02, 1800.0)   # Sh 2 at the initial diameter: a lower bound
    state, T_max = coal_in_enriched_gas(film)
    assert state[:4].sum() == 0.0
    assert 1800.0 < T_max < 2600.0


@pytest.mark.parametrize("mode", [melting.NONISO_THESIS, melting.NONISO_CONSISTENT])
def test_msw_particle_life_runs_the_sequence_and_closes_energy_and_elements(mode):
    """Fig. 3.2 / 6.2: drying at the boiling point, devolatilization, char reactions, melting, removal."""
    state = pl.new_particle_state("msw", 0.03, 300.0)
    first = state.copy()
    X = gas_X(H2O=0.1, CO2=0.1, CO=0.1, H2=0.05, N2=0.6, O2=0.05)
    heat_sum = gas_sum = melt_sum = 0.0
    dm_sum, melt_masses = np.zeros(8), np.zeros(4)
    laws, drying_T = [], []
    for _ in range(200000):
        new, law, heat, dm_gas, ge, melt_ash, melt_char, melt_J, removed = pl.particle_step_nb(
            DATA, MSW, state, 30.0, 1700.0, X, ATM_Pa, 0.5, pl.NO_FILM_LIMIT, LATENT_TEST_J_KG, 1.0, mode, T_BOIL)
        if not laws or laws[-1] != law:
            laws.append(law)
        if law == pl.LAW_VAPORIZATION and dm_gas[pl.H2O] > 0.0:
            drying_T.append(new[4])
        heat_sum += heat
        gas_sum += ge
        melt_sum += melt_J
        dm_sum += dm_gas
        melt_masses += [0.0, 0.0, melt_char, melt_ash]
        state = new
        if removed:
            break
    assert removed
    assert laws[:3] == [pl.LAW_VAPORIZATION, pl.LAW_DEVOLATILIZATION, pl.LAW_SURFACE_REACTIONS]
    assert laws[-1] == pl.LAW_COMBUSTION_MELTING
    assert drying_T and set(drying_T) == {T_BOIL}
    H0 = pl.particle_state_enthalpy_J_nb(DATA, MSW, first)
    H1 = pl.particle_state_enthalpy_J_nb(DATA, MSW, state)
    assert abs((H1 + melt_sum - H0) - (heat_sum - gas_sum)) <= 1e-12 * (abs(H0) + abs(heat_sum) + abs(gas_sum))
    before = pl.component_elements_kmol(first[:4])
    after = (pl.component_elements_kmol(state[:4]) + pl.component_elements_kmol(melt_masses)
             + pl.species_elements_kmol(dm_sum))
    np.testing.assert_allclose(after, before, rtol=1e-12, atol=1e-15 * before.max())
    assert 1.0 - state[:4].sum() / state[7] >= melting.REMOVAL_BETA
    assert state[4] == pytest.approx(1517.0, abs=2.0)
