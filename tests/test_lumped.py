"""Lumped single particle (reduced.lumped): analytic melt times, preheating, ledgers, parcels."""

import dataclasses
import math

import numpy as np
import pytest

from cdmelt.reduced import analytic
from cdmelt.reduced.lumped import LumpedSetup, integrate
from cdmelt.toolkit.correlations import NUSSELT_ID, ranz_marshall
from cdmelt.toolkit.melting import NONISO_CONSISTENT, NONISO_THESIS

# Table 4.1: water and ice
WATER = dict(fluid_density_kg_m3=995.67, fluid_cp_J_kgK=4180.0, fluid_conductivity_W_mK=0.62,
             fluid_viscosity_Pa_s=800.82e-6)
ICE = dict(density_kg_m3=920.0, cp_J_kgK=2100.0, latent_J_kg=334000.0, T_solidus_K=273.15,
           T_liquidus_K=273.15, law="isothermal")
R0, DT_K = 0.018, 26.0


def ice_setup(**kw):
    base = dict(ICE, **WATER, diameter_m=2 * R0, T_initial_K=273.15, slip_m_s=0.06,
                schedule_t_s=np.array([0.0]), schedule_T_K=np.array([273.15 + DT_K]),
                nusselt_id=-1, nusselt_constant=2.0, removal_beta=1.0, dt_s=1.0, t_end_s=1e5,
                output_interval_s=50.0)
    base.update(kw)
    return LumpedSetup(**base)


def _order(dts, errors):
    return np.polyfit(np.log(dts), np.log(errors), 1)[0]


def test_conduction_melt_time_and_first_order_convergence():
    """(a) Nu = 2, sensible heat neglected: t = rho L R0^2 / (2 k dT); the step converges at order 1."""
    t_exact = analytic.melt_time_conduction_s(920.0, 334000.0, R0, 0.62, DT_K)
    dts = np.array([16.0, 4.0, 1.0, 0.25])
    errs = []
    for dt in dts:
        r = integrate(ice_setup(dt_s=dt))
        errs.append(abs(r.t_removed_s - t_exact) / t_exact)
    assert errs[-1] < 1e-3
    assert _order(dts, errs) == pytest.approx(1.0, abs=0.2)


def test_ranz_marshall_melt_time_closed_form():
    """(b) Ranz-Marshall at the melting point: the closed form of integrating dR/dt (reduced.analytic)."""
    Pr = 4180.0 * 800.82e-6 / 0.62
    a = analytic.ranz_marshall_coefficient(995.67, 0.06, 800.82e-6, Pr)
    t_exact = analytic.melt_time_ranz_marshall_s(920.0, 334000.0, R0, 0.62, DT_K, a)
    # the closed form is the Ranz-Marshall law itself: check Nu(R0) against the registry
    Re0 = 995.67 * 0.06 * 2 * R0 / 800.82e-6
    assert 2 + a * math.sqrt(R0) == pytest.approx(float(ranz_marshall(Re0, Pr)), rel=1e-12)
    dts = np.array([0.4, 0.2, 0.1, 0.05])
    errs = [abs(integrate(ice_setup(nusselt_id=NUSSELT_ID["ranz_marshall"], dt_s=dt)).t_removed_s - t_exact)
            / t_exact for dt in dts]
    assert errs[-1] < 2e-3
    assert _order(dts, errs) == pytest.approx(1.0, abs=0.2)


def test_preheating_follows_the_lumped_exponential():
    """(c) From 257.15 K to T_m at constant h: t = rho c_p R/(3h) ln((T_inf - T0)/(T_inf - T_m))."""
    setup = ice_setup(T_initial_K=257.15, schedule_T_K=np.array([299.15]), nusselt_constant=50.0,
                      dt_s=1e-3, t_end_s=200.0)
    r = integrate(setup)
    h = 50.0 * 0.62 / (2 * R0)
    t_exact = analytic.lumped_preheat_time_s(920.0, 2100.0, R0, h, 257.15, 273.15, 299.15)
    assert r.t_solidus_s == pytest.approx(t_exact, abs=2e-3)


@pytest.mark.parametrize("mode", [NONISO_CONSISTENT, NONISO_THESIS])
def test_whole_melt_closes_the_energy_ledger(mode):
    """(e) heat in = sensible + latent + melt enthalpy + hand-over, to round-off, over a whole life."""
    wax = LumpedSetup(density_kg_m3=900.0, cp_J_kgK=2500.0, latent_J_kg=166000.0, T_solidus_K=320.15,
                      T_liquidus_K=347.15, law="nonisothermal", diameter_m=0.011, T_initial_K=318.15,
                      fluid_density_kg_m3=1.2, fluid_cp_J_kgK=1000.0, fluid_conductivity_W_mK=0.0262,
                      fluid_viscosity_Pa_s=1.85e-5, slip_m_s=0.6, schedule_t_s=np.array([0.0]),
                      schedule_T_K=np.array([363.15]), nusselt_id=NUSSELT_ID["ranz_marshall"],
                      noniso_mode=mode, dt_s=0.01, t_end_s=3000.0)
    r = integrate(wax)
    assert np.isfinite(r.t_removed_s)
    assert r.ledger_error < 1e-9
    assert r.final("beta") >= 0.95
    r_ice = integrate(ice_setup(nusselt_id=NUSSELT_ID["ranz_marshall"], T_initial_K=257.15,
                                schedule_T_K=np.array([299.15]), removal_beta=0.95, dt_s=0.01))
    assert r_ice.ledger_error < 1e-9


def test_parcel_equals_particle_times_Np_in_a_prescribed_fluid():
    """A parcel of N_p is computed on its particle: all extensive outputs scale by N_p exactly."""
    one = integrate(ice_setup(T_initial_K=257.15, dt_s=0.05))
    three = integrate(ice_setup(T_initial_K=257.15, dt_s=0.05, parcel_factor=3.0))
    for key in ("mass_kg", "heat_in_J", "latent_J", "melt_mass_kg"):
        np.testing.assert_allclose(three.columns[key], 3.0 * one.columns[key], rtol=1e-14)
    np.testing.assert_allclose(three.columns["T_K"], one.columns["T_K"], rtol=1e-14)
    assert three.t_removed_s == one.t_removed_s


def test_parcel_cools_its_own_cell_and_melts_slower():
    """Local-cell coupling: the N_p-fold sink of a parcel lowers its cell temperature (thesis §5.3)."""
    s = ice_setup(T_initial_K=257.15, dt_s=0.05, cell_conductance_W_K=20.0,
                  nusselt_id=NUSSELT_ID["ranz_marshall"])
    one = integrate(s)
    parcel = integrate(dataclasses.replace(s, parcel_factor=3.0))
    assert parcel.t_removed_s > one.t_removed_s
    assert parcel.ledger_error < 1e-9


def test_restart_continues_to_the_same_result():
    s = ice_setup(T_initial_K=257.15, dt_s=0.05, t_end_s=400.0, nusselt_id=NUSSELT_ID["ranz_marshall"],
                  removal_beta=0.95, output_interval_s=10.0)
    straight = integrate(s)
    first = integrate(dataclasses.replace(s, t_end_s=100.0))
    rest = integrate(s, first.state)
    np.testing.assert_array_equal(rest.state, straight.state)


def test_inert_particle_never_melts():
    r = integrate(ice_setup(law="inert", T_initial_K=257.15, t_end_s=20000.0))
    assert math.isnan(r.t_removed_s)
    assert r.final("mass_kg") == pytest.approx(920 * math.pi / 6 * (2 * R0) ** 3)
    assert r.final("T_K") == pytest.approx(299.15, abs=1e-6)
