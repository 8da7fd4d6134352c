"""Lumped reactive particle (reduced.reactive): the MSW life of thesis Fig. 6.2 in a stated gas."""

import math

import numpy as np
import pytest

from cdmelt.reduced import reactive
from cdmelt.toolkit import melting
from cdmelt.toolkit import particle_laws as pl
from cdmelt.toolkit.errors import ConfigError

# ASSUMED gas history (the thesis gives none for Fig. 6.2): 1700 K, 5 % O2, 20 % H2O, 10 % CO2 in N2,
# 1 atm, 5 m/s slip, Ranz-Marshall. At 1500 K / 0.5 m/s the char is gone before the solidus and a
# 1500 K gas cannot lift the ash past 1517 K, so no removal happens; these conditions reach the
# solidus with char left, as Fig. 6.2 shows.
GAS = {"O2": 0.05, "H2O": 0.20, "CO2": 0.10, "N2": 0.65}
SETUP = reactive.ReactiveSetup(particle_class="msw", diameter_m=0.03, T0_K=300.0, schedule_t_s=(0.0,),
                               schedule_T_K=(1700.0,), X=GAS, p_Pa=101325.0, slip_m_s=5.0,
                               nusselt="ranz_marshall", dt_s=0.25, t_end_s=5000.0)


@pytest.fixture(scope="module")
def life():
    return reactive.integrate(SETUP)


def test_ledger_closes(life):
    assert life.energy_closure <= 1e-9
    assert life.element_closure <= 1e-9
    # mass: particle + melt + gas exchanged = the fresh particle
    m0 = life.columns["mass_kg"][0]
    assert life.state[:4].sum() + life.melt_kg.sum() + life.dm_gas_kg.sum() == pytest.approx(m0, rel=1e-12)


def test_law_sequence_is_drying_devolatilization_char_melting(life):
    assert life.law_sequence() == ["vaporization", "devolatilization", "surface_reactions", "combustion_melting"]
    t = life.columns["t_s"]
    assert 0 < life.t_drying_end_s < life.t_devolatilization_end_s < life.t_solidus_s < life.t_removed_s
    # the melting stage starts with char left (Fig. 6.2: char falls fast once combustion-melting starts)
    i_s = int(np.searchsorted(t, life.t_solidus_s))
    assert life.columns["m_char_kg"][i_s] > 0.0


def test_drying_holds_the_boiling_point(life):
    c = life.columns
    T_b = pl.WATER_BOILING_POINT_K
    reached = np.nonzero(c["T_K"] >= T_b)[0][0]
    wet = np.nonzero(c["m_water_kg"] > 0.0)[0][-1]
    assert wet > reached + 10                      # drying lasts many steps
    np.testing.assert_allclose(c["T_K"][reached:wet + 1], T_b, rtol=0, atol=1e-9)
    # the step after the water runs out leaves the particle still at T_b: then it heats
    assert c["T_K"][wet + 1] == pytest.approx(T_b, abs=1e-9)


def test_removal_at_beta_095_is_at_1517_K(life):
    """Eq. 42: beta = 1 - (1 - theta)^3 = 0.95 at theta = 1 - 0.05^(1/3) = 0.6316; T = 1421 + 0.6316 * 152
    = 1517.0 K (thesis §6.4: removed at 1517 K)."""
    T_hand = 1421.0 + (1.0 - 0.05 ** (1.0 / 3.0)) * (1573.0 - 1421.0)
    assert T_hand == pytest.approx(1517.0, abs=0.05)
    assert life.T_removed_K == pytest.approx(1517.0, abs=1.0)
    assert life.columns["beta"][-1] >= melting.REMOVAL_BETA
    assert life.columns["beta"][-2] < melting.REMOVAL_BETA
    assert life.t_removed_s == life.columns["t_s"][-1]


def test_columns_and_law_map(life):
    c = life.columns
    assert set(reactive.COLUMNS) == set(c)
    n = c["t_s"].size
    assert all(v.shape == (n,) for v in c.values())
    comp = c["m_water_kg"] + c["m_volatile_kg"] + c["m_char_kg"] + c["m_ash_kg"]
    np.testing.assert_allclose(comp, c["mass_kg"], rtol=1e-14)
    assert life.law_names == {v: k for k, v in pl.LAWS.items()}
    assert c["heat_in_J"][0] == 0.0 and c["heat_in_J"][-1] > 0.0
    assert np.all(c["beta"][c["t_s"] < life.t_solidus_s] == 0.0)


def test_slag_particle_has_no_reactions_and_is_removed_at_1517_K():
    r = reactive.integrate(reactive.ReactiveSetup(particle_class="slag", diameter_m=0.015, schedule_T_K=(1700.0,),
                                                  X=GAS, slip_m_s=5.0, dt_s=0.5))
    assert r.law_sequence() == ["inert_heating", "combustion_melting"]
    assert math.isnan(r.t_drying_end_s) and math.isnan(r.t_char_burnout_s)
    assert np.all(r.dm_gas_kg == 0.0)
    assert r.T_removed_K == pytest.approx(1517.0, abs=1.0)
    assert r.energy_closure <= 1e-9


def test_film_limited_char_closes_and_is_removed_at_1517_K():
    import dataclasses
    r = reactive.integrate(dataclasses.replace(SETUP, film=True, dt_s=0.5))
    assert r.law_sequence()[:3] == ["vaporization", "devolatilization", "surface_reactions"]
    assert r.law_sequence()[-1] == "combustion_melting"
    assert r.energy_closure <= 1e-9 and r.element_closure <= 1e-9
    assert r.T_removed_K == pytest.approx(1517.0, abs=1.0)


def test_bad_inputs_raise_config_errors():
    with pytest.raises(ConfigError, match="nusselt"):
        reactive.integrate(reactive.ReactiveSetup(nusselt="nope"))
    with pytest.raises(ConfigError, match="f_h"):
        reactive.integrate(reactive.ReactiveSetup(f_h=1.5))
    with pytest.raises(ConfigError, match="species"):
        reactive.integrate(reactive.ReactiveSetup(X={"Ar": 1.0}))
