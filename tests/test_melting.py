"""Melting laws (toolkit.melting): every step balances heat = dH_solid + melt enthalpy + d account."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from cdmelt.toolkit import melting
from cdmelt.toolkit.melting import T_REF_K

ICE = dict(density_kg_m3=920.0, cp_J_kgK=2100.0, latent_J_kg=334000.0, T_melt_K=273.15)
WAX = dict(density=900.0, cp=2500.0, latent=166000.0, T_s=320.15, T_l=347.15)


def test_inert_heating_is_the_exponential_solution():
    m, cp, T0, h, A, Tf, dt = 1e-3, 2500.0, 300.0, 30.0, 4e-4, 360.0, 7.0
    T, q = melting.inert_heating_nb(m, cp, T0, h, A, Tf, dt)
    tau = m * cp / (h * A)
    assert T == pytest.approx(Tf + (T0 - Tf) * math.exp(-dt / tau), rel=1e-14)
    assert q == pytest.approx(m * cp * (T - T0), rel=1e-14)


def _iso_balance(m, T, h, Tf, dt):
    m1, T1, q, mm, Hm = melting.isothermal_step_nb(m, T, ICE["density_kg_m3"], ICE["cp_J_kgK"],
                                                    ICE["latent_J_kg"], ICE["T_melt_K"], h, Tf, dt)
    cp = ICE["cp_J_kgK"]
    dH = m1 * cp * (T1 - T_REF_K) - m * cp * (T - T_REF_K)
    return q, dH + Hm, m - m1, mm, T1


@settings(max_examples=200, deadline=None)
@given(m=st.floats(1e-9, 1e-1), T=st.floats(240.0, 273.15), h=st.floats(1.0, 5000.0),
       Tf=st.floats(250.0, 320.0), dt=st.floats(1e-4, 50.0))
def test_isothermal_step_balances_exactly(m, T, h, Tf, dt):
    q, stored, dm, mm, T1 = _iso_balance(m, T, h, Tf, dt)
    assert abs(q - stored) <= 1e-12 * max(abs(q), m * 2100 * 30)
    assert dm == pytest.approx(mm, rel=1e-12, abs=4 * np.finfo(float).eps * m)   # m - (m - mm): round-off of m
    assert T1 <= ICE["T_melt_K"] + 1e-12          # never above the melting point
    assert mm >= 0.0


def test_isothermal_melt_rate_is_eq32():
    """At T_m the melt rate is h A (T_f - T_m) / L (thesis Eq. 32, 40)."""
    m = 920 * math.pi / 6 * 0.02**3
    h, Tf, dt = 900.0, 299.15, 1e-3
    _, _, q, mm, _ = melting.isothermal_step_nb(m, 273.15, 920.0, 2100.0, 334000.0, 273.15, h, Tf, dt)
    A = math.pi * 0.02**2
    assert q == pytest.approx(h * A * (Tf - 273.15) * dt, rel=1e-12)
    assert mm == pytest.approx(q / 334000.0, rel=1e-12)


def test_isothermal_crossing_step_splits_at_the_crossing_time():
    """A step that crosses T_m spends exactly the exponential's crossing time heating."""
    d, h, Tf = 0.01, 500.0, 300.0
    m = 920 * math.pi / 6 * d**3
    rate = h * math.pi * d * d / (m * 2100.0)
    t_star = math.log((Tf - 270.0) / (Tf - 273.15)) / rate
    dt = 3 * t_star
    _, T1, q, mm, _ = melting.isothermal_step_nb(m, 270.0, 920.0, 2100.0, 334000.0, 273.15, h, Tf, dt)
    assert T1 == 273.15
    assert q == pytest.approx(m * 2100 * 3.15 + h * math.pi * d * d * (Tf - 273.15) * (dt - t_star), rel=1e-12)


def _noniso(m, T, acc, d_s, h, Tf, dt, mode):
    w = WAX
    return melting.nonisothermal_step_nb(m, T, acc, d_s, w["density"], w["cp"], w["latent"], w["T_s"],
                                         w["T_l"], h, Tf, dt, mode)


@pytest.mark.parametrize("mode", sorted(melting.NONISOTHERMAL_MODES.values()))
@settings(max_examples=150, deadline=None)
@given(theta=st.floats(0.0, 0.99), acc=st.floats(-1.0, 5.0), h=st.floats(1.0, 300.0),
       Tf=st.floats(300.0, 420.0), dt=st.floats(1e-4, 20.0))
def test_nonisothermal_step_balances_exactly(mode, theta, acc, h, Tf, dt):
    w = WAX
    d_s = 0.011
    T = w["T_s"] + theta * (w["T_l"] - w["T_s"])
    m = melting.sphere_mass_kg(w["density"], melting.melting_range_diameter_m(d_s, T, w["T_s"], w["T_l"]))
    acc = acc * m * w["cp"]
    m1, T1, acc1, q, mm, Hm = _noniso(m, T, acc, d_s, h, Tf, dt, mode)
    dH = m1 * w["cp"] * (T1 - T_REF_K) - m * w["cp"] * (T - T_REF_K)
    scale = m * (w["cp"] * 50 + w["latent"])
    assert abs(q - (dH + Hm + acc1 - acc)) <= 1e-11 * scale
    assert m - m1 == pytest.approx(mm, abs=1e-15 * m)
    assert mm >= 0.0 and m1 >= 0.0
    assert T1 <= w["T_l"] + 1e-9
    if mm > 0:   # melting moves along the diameter law Eq. 42
        d1 = melting.sphere_diameter_m(w["density"], m1)
        assert d1 == pytest.approx(melting.melting_range_diameter_m(d_s, T1, w["T_s"], w["T_l"]), rel=1e-9, abs=1e-12)


def test_consistent_mode_spends_the_account():
    w = WAX
    m = melting.sphere_mass_kg(w["density"], 0.011)
    m1, T1, acc1, q, mm, _ = _noniso(m, w["T_s"], 0.0, 0.011, 30.0, 363.15, 1.0, melting.NONISO_CONSISTENT)
    assert abs(acc1) < 1e-9 * q
    assert T1 > w["T_s"] and mm > 0


def test_thesis_mode_reverts_and_keeps_the_account():
    """§3.3.2 step 5: when the account cannot pay latent + sensible, the state reverts; the heat stays."""
    w = WAX
    m = melting.sphere_mass_kg(w["density"], 0.011)
    m1, T1, acc1, q, mm, _ = _noniso(m, w["T_s"], 0.0, 0.011, 30.0, 363.15, 0.01, melting.NONISO_THESIS)
    assert (m1, T1, mm) == (m, w["T_s"], 0.0)
    assert acc1 == pytest.approx(q) and q > 0


def test_heat_to_solidus_carries_the_excess_into_the_account():
    w = WAX
    m = melting.sphere_mass_kg(w["density"], 0.011)
    T, acc, q, reached = melting.heat_to_solidus_nb(m, 320.0, w["density"], w["cp"], w["T_s"], 30.0, 363.15, 5.0)
    assert reached and T == w["T_s"]
    assert q == pytest.approx(m * w["cp"] * (w["T_s"] - 320.0) + acc, rel=1e-13)


def test_latent_to_sensible_ratio_of_the_thesis_wax():
    """§5.2.2: latent heat about 2.5 times the sensible heat of the melting range."""
    r = melting.latent_to_sensible_ratio(166000.0, 2500.0, 320.15, 347.15)
    assert r == pytest.approx(166000 / (2500 * 27.0), rel=1e-14)
    assert 2.4 < r < 2.5


def test_mass_loss_fraction_and_sphere_helpers():
    m0 = melting.sphere_mass_kg(900.0, 0.011)
    assert melting.sphere_diameter_m(900.0, m0) == pytest.approx(0.011, rel=1e-14)
    assert float(melting.mass_loss_fraction(0.05 * m0, m0)) == pytest.approx(0.95)
    assert float(melting.solid_enthalpy_J(2.0, 1000.0, T_REF_K + 3.0)) == pytest.approx(6000.0)
