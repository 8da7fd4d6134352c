"""Reactive DEM parcels (fullmodel.reactive_particles): ledgers per parcel step, deposit, N_p scaling, removal."""

import numpy as np
import pytest

from cdmelt.fullmodel.coupling import make_kernel
from cdmelt.fullmodel.grid import Grid
from cdmelt.fullmodel.reactive_particles import (CLASS_NAMES, ParcelGas, ParcelLawSettings, cell_sources, parcel_classes,
                                          step_parcels)
from cdmelt.toolkit import melting
from cdmelt.toolkit import particle_laws as pl
from cdmelt.toolkit.errors import ConfigError
from cdmelt.toolkit.gasmix import SPECIES

DATA = pl.law_data()
CLASSES = parcel_classes()
SETTINGS = ParcelLawSettings(latent_J_kg=458e3, f_h=1.0, noniso_mode=melting.NONISO_CONSISTENT,
                             T_boil_K=pl.WATER_BOILING_POINT_K, remove_at_liquidus=False)
MSW, COAL, SLAG = (CLASS_NAMES.index(c) for c in ("msw", "coal", "slag"))


def gas_X(**x):
    X = np.zeros(len(SPECIES))
    for s, v in x.items():
        X[SPECIES.index(s)] = v
    return X / X.sum()


SYNGAS_X = gas_X(H2O=0.12, CO2=0.1, CO=0.15, H2=0.08, N2=0.5, CH4=0.02, O2=0.03)
TUYERE_X = gas_X(O2=0.21, N2=0.79)


def diameters_m(class_id, states):
    """Current constituent diameters (the solidus density once melting)."""
    d = np.empty(len(states))
    for i, (c, s) in enumerate(zip(class_id, states)):
        m = s[:pl.N_MASSES].sum()
        rho = (s[pl.STATE_RHO_SOLIDUS_KG_M3] if s[pl.STATE_M_SOLIDUS_KG] > 0.0 else
               pl.particle_density_kg_m3_nb(s[:pl.N_MASSES], CLASSES[c].component_density_kg_m3))
        d[i] = melting.sphere_diameter_m(rho, m)
    return d


def gas_for(class_id, states, T_gas, X, h):
    """Gas at each parcel; film-limited char rates (Sh = 2, D = 3e-4 m2/s: test values) so coal stays bounded."""
    n = len(states)
    d = diameters_m(class_id, states)
    T_film = 0.5 * (states[:, pl.STATE_T_K] + T_gas)
    safe_d = np.where(d > 0.0, d, 1.0)  # a removed parcel (no mass) sees no film limit
    film = np.where(d > 0.0, pl.film_conductance_kg_m2sPa(2.0, 3e-4, safe_d, T_film), np.inf)[:, None] * np.ones(3)
    return ParcelGas(T_K=np.asarray(T_gas, float) * np.ones(n), X=np.broadcast_to(X, (n, len(SPECIES))).copy(),
                     p_Pa=np.full(n, 1.0e5), h_W_m2K=np.asarray(h, float) * np.ones(n), film_kg_m2sPa=film)


def population(n, seed):
    """n parcels of MSW, coal and slag, 5-40 mm constituents at 300 K, 1-50 particles each."""
    rng = np.random.default_rng(seed)
    class_id = rng.integers(0, 3, n)
    states = np.array([pl.new_particle_state(CLASS_NAMES[c], rng.uniform(0.005, 0.04), 300.0) for c in class_id])
    return class_id, rng.uniform(1.0, 50.0, n), states


def state_enthalpy_J(class_id, states):
    return np.array([pl.particle_state_enthalpy_J_nb(DATA, CLASSES[c], s) for c, s in zip(class_id, states)])


def assert_parcel_ledgers(class_id, n_p, old, r):
    """Elements (C, H, O, N) and ash to 1e-12, energy (absolute enthalpies) to 1e-8, per parcel."""
    solid_change = n_p[:, None] * (pl.component_elements_kmol(old[:, :pl.N_MASSES])
                                   - pl.component_elements_kmol(r.state[:, :pl.N_MASSES]))
    booked = (pl.species_elements_kmol(r.dm_gas_kg) + pl.component_elements_kmol(r.melt_kg)
              + pl.component_elements_kmol(r.discarded_kg))
    held = n_p[:, None] * pl.component_elements_kmol(old[:, :pl.N_MASSES])
    scale = held.max(axis=1, keepdims=True)
    assert np.all(np.abs(solid_change - booked) <= 1e-12 * scale)
    ash = n_p * (old[:, pl.ASH] - r.state[:, pl.ASH])
    assert np.all(np.abs(ash - r.melt_kg[:, pl.ASH] - r.discarded_kg[:, pl.ASH]) <= 1e-12 * n_p * old[:, :4].sum(1))
    H_old = n_p * state_enthalpy_J(class_id, old)
    H_new = n_p * state_enthalpy_J(class_id, r.state)
    residual = H_new - H_old + r.melt_enthalpy_J + r.discarded_enthalpy_J - (r.heat_from_gas_J - r.gas_enthalpy_J)
    e_scale = np.abs(H_old) + np.abs(r.heat_from_gas_J) + np.abs(r.gas_enthalpy_J) + np.abs(r.melt_enthalpy_J)
    assert np.all(np.abs(residual) <= 1e-8 * e_scale)


def run_bed(n, steps, dt, seed, settings=SETTINGS):
    """Step a population in gasifier gas (700-1900 K, syngas / tuyere gas) until every parcel is gone or
    ``steps``; each step's ledgers are checked, removed parcels leave as the DEM would delete them."""
    class_id, n_p, states = population(n, seed)
    rng = np.random.default_rng(seed + 1)
    T_gas = rng.uniform(700.0, 1900.0, n)
    X = np.where(rng.random(n)[:, None] < 0.7, SYNGAS_X, TUYERE_X)
    h = rng.uniform(50.0, 200.0, n)
    totals = dict(removed=0, melt_kg=0.0, O2_kg=0.0, steps=0)
    for _ in range(steps):
        if not len(states):
            break
        gas = gas_for(class_id, states, T_gas, X[0], h)
        gas = gas._replace(X=X)
        r = step_parcels(class_id, n_p, states, gas, settings, dt)
        assert_parcel_ledgers(class_id, n_p, states, r)
        for a in r:
            assert np.all(np.isfinite(a))
        live = ~r.removed
        T = r.state[live, pl.STATE_T_K]
        # a film-limited char particle in tuyere gas burns hot (the laws have no radiation); the bound is the
        # range where the Table 6.1 c_p polynomials hold (fixed carbon below 3240 K)
        assert np.all((T > 250.0) & (T < 3240.0))
        assert np.all(r.state[:, :pl.N_MASSES] >= 0.0)
        assert np.all(r.state[live, :pl.N_MASSES].sum(axis=1) > 0.0)
        totals["removed"] += int(r.removed.sum())
        totals["melt_kg"] += float(r.melt_kg.sum())
        totals["O2_kg"] += float(r.dm_gas_kg[:, SPECIES.index("O2")].sum())
        totals["steps"] += 1
        class_id, n_p, states = class_id[live], n_p[live], r.state[live]
        T_gas, X, h = T_gas[live], X[live], h[live]
    return totals, class_id


def test_a_few_hundred_parcels_at_gasifier_conditions_close_their_ledgers_every_step_and_stay_bounded():
    totals, left = run_bed(300, 120, 5.0, seed=7)
    assert totals["steps"] == 120
    assert totals["removed"] > 0 and totals["melt_kg"] > 0.0  # slag and MSW melt and leave
    assert totals["O2_kg"] < 0.0  # char took O2 from the gas


def test_initiation_switch_adds_no_melt_and_removes_at_the_liquidus():
    totals, _ = run_bed(60, 120, 5.0, seed=3, settings=SETTINGS._replace(remove_at_liquidus=True))
    assert totals["removed"] > 0 and totals["melt_kg"] == 0.0


def slag_at_solidus(d_m=0.02):
    """A slag particle that has just reached its solidus (storage array recorded)."""
    cls = CLASSES.slag
    state = pl.new_particle_state("slag", d_m, cls.T_solidus_K - 1.0)
    gas = gas_for(np.array([SLAG]), state[None], cls.T_solidus_K + 50.0, SYNGAS_X, 50.0)
    r = step_parcels(np.array([SLAG]), np.array([1.0]), state[None], gas, SETTINGS, 10.0)
    assert r.state[0, pl.STATE_M_SOLIDUS_KG] > 0.0 and not r.removed[0]
    return r.state[0]


@pytest.mark.parametrize("remove_at_liquidus", [False, True])
def test_a_parcel_that_melts_completely_in_one_step_is_removed_with_its_melt_booked(remove_at_liquidus):
    settings = SETTINGS._replace(remove_at_liquidus=remove_at_liquidus)
    state = slag_at_solidus()
    n_p = np.array([12.0])
    m_parcel = n_p[0] * state[:pl.N_MASSES].sum()
    gas = gas_for(np.array([SLAG]), state[None], 2400.0, SYNGAS_X, 5000.0)
    r = step_parcels(np.array([SLAG]), n_p, state[None], gas, settings, 1000.0)
    assert r.removed[0]
    for a in r:
        assert np.all(np.isfinite(a))
    assert np.all(r.state[0, :pl.N_MASSES] == 0.0) and r.state[0, pl.STATE_ACCOUNT_J] == 0.0
    liquid = r.discarded_kg if remove_at_liquidus else r.melt_kg
    assert liquid.sum() == pytest.approx(m_parcel, rel=1e-13)
    assert (r.melt_kg if remove_at_liquidus else r.discarded_kg).sum() == 0.0
    assert_parcel_ledgers(np.array([SLAG]), n_p, state[None], r)


def test_msw_parcel_hit_by_a_huge_step_stays_finite_and_closes():
    state = pl.new_particle_state("msw", 0.03, 300.0)
    gas = gas_for(np.array([MSW]), state[None], 1800.0, SYNGAS_X, 500.0)
    r = step_parcels(np.array([MSW]), np.array([3.0]), state[None], gas, SETTINGS, 1e5)
    for a in r:
        assert np.all(np.isfinite(a))
    assert_parcel_ledgers(np.array([MSW]), np.array([3.0]), state[None], r)


def test_parcel_products_are_n_p_times_its_constituent_particle():
    class_id, _, states = population(30, seed=11)
    T_gas = np.linspace(500.0, 1700.0, 30)
    for _ in range(5):  # bring them to mixed stages first
        states = step_parcels(class_id, np.ones(30), states, gas_for(class_id, states, T_gas, SYNGAS_X, 100.0),
                              SETTINGS, 20.0).state
    gas = gas_for(class_id, states, T_gas, SYNGAS_X, 100.0)
    one = step_parcels(class_id, np.ones(30), states, gas, SETTINGS, 20.0)
    n_p = np.arange(1, 31, dtype=float) * 3.7
    many = step_parcels(class_id, n_p, states, gas, SETTINGS, 20.0)
    np.testing.assert_array_equal(many.state, one.state)
    np.testing.assert_array_equal(many.removed, one.removed)
    for key in ("dm_gas_kg", "melt_kg", "discarded_kg"):
        np.testing.assert_allclose(getattr(many, key), n_p[:, None] * getattr(one, key), rtol=1e-15, atol=0.0)
    for key in ("heat_from_gas_J", "gas_enthalpy_J", "melt_enthalpy_J", "discarded_enthalpy_J"):
        np.testing.assert_allclose(getattr(many, key), n_p * getattr(one, key), rtol=1e-15, atol=0.0)
    # and one particle is exactly particle_step_nb
    i = int(np.flatnonzero(~one.removed)[0])
    new, law, heat, dm_gas, ge, *_ = pl.particle_step_nb(
        DATA, CLASSES[class_id[i]], states[i], gas.h_W_m2K[i], gas.T_K[i], gas.X[i], gas.p_Pa[i], 20.0,
        gas.film_kg_m2sPa[i], SETTINGS.latent_J_kg, SETTINGS.f_h, SETTINGS.noniso_mode, SETTINGS.T_boil_K)
    np.testing.assert_array_equal(one.state[i], new)
    assert one.law[i] == law and one.heat_from_gas_J[i] == heat
    np.testing.assert_array_equal(one.dm_gas_kg[i], dm_gas)
    assert len(set(one.law)) >= 3  # the population is in several laws


@pytest.mark.parametrize("kernel_name", ["cell", "gaussian"])
def test_cell_deposit_sums_to_the_parcel_totals(kernel_name):
    grid = Grid((4, 3, 5), (0.4, 0.3, 0.5))
    kernel = make_kernel(grid, kernel_name, particle_diameter_m=0.04)
    class_id, n_p, states = population(200, seed=5)
    for _ in range(10):
        states = step_parcels(class_id, n_p, states, gas_for(class_id, states, 1600.0, TUYERE_X, 80.0),
                              SETTINGS, 30.0).state
    r = step_parcels(class_id, n_p, states, gas_for(class_id, states, 1600.0, TUYERE_X, 80.0), SETTINGS, 30.0)
    x = np.random.default_rng(2).uniform(0.0, 1.0, (200, 3)) * np.array(grid.lengths_m)
    dt = 30.0
    src = cell_sources(kernel, x, r, dt)
    Vdt = grid.cell_volume_m3 * dt
    assert src.S_species_kg_m3s.shape == (len(SPECIES),) + grid.shape
    per_species = src.S_species_kg_m3s.reshape(len(SPECIES), -1).sum(axis=1) * Vdt
    np.testing.assert_allclose(per_species, r.dm_gas_kg.sum(axis=0), rtol=1e-12,
                               atol=1e-12 * np.abs(r.dm_gas_kg).sum())
    assert np.any(r.dm_gas_kg < 0.0)  # consumed species are booked negative
    assert src.S_release_kg_m3s.min() >= 0.0 and src.S_uptake_kg_m3s.min() >= 0.0
    np.testing.assert_array_equal(src.S_release_kg_m3s - src.S_uptake_kg_m3s, src.S_species_kg_m3s)
    uptake = src.S_uptake_kg_m3s.reshape(len(SPECIES), -1).sum(axis=1) * Vdt
    np.testing.assert_allclose(uptake, np.maximum(-r.dm_gas_kg, 0.0).sum(axis=0), rtol=1e-12, atol=0.0)
    assert uptake[SPECIES.index("O2")] > 0.0
    np.testing.assert_allclose(src.S_mass_kg_m3s, src.S_species_kg_m3s.sum(axis=0), rtol=0, atol=1e-15)
    energy = r.heat_from_gas_J - r.gas_enthalpy_J
    assert src.S_energy_W_m3.sum() * Vdt == pytest.approx(-energy.sum(), rel=1e-12, abs=1e-12 * np.abs(energy).sum())
    assert src.melt_kg.sum() == pytest.approx(r.melt_kg.sum(), rel=1e-12, abs=1e-300)
    assert src.melt_enthalpy_J.sum() == pytest.approx(r.melt_enthalpy_J.sum(), rel=1e-12, abs=1e-300)


def test_bad_parcel_input_is_refused_naming_it():
    class_id, n_p, states = population(3, seed=1)
    gas = gas_for(class_id, states, 1500.0, SYNGAS_X, 50.0)
    with pytest.raises(ConfigError, match="class_id"):
        step_parcels(np.array([0, 1, 7]), n_p, states, gas, SETTINGS, 1.0)
    with pytest.raises(ConfigError, match="n_p"):
        step_parcels(class_id, np.array([1.0, 0.0, 2.0]), states, gas, SETTINGS, 1.0)
    with pytest.raises(ConfigError, match="h_W_m2K"):
        step_parcels(class_id, n_p, states, gas._replace(h_W_m2K=np.zeros(3)), SETTINGS, 1.0)
    with pytest.raises(ConfigError, match="f_h"):
        step_parcels(class_id, n_p, states, gas, SETTINGS._replace(f_h=1.5), 1.0)
    with pytest.raises(ConfigError, match="dt_s"):
        step_parcels(class_id, n_p, states, gas, SETTINGS, 0.0)


def test_released_products_enter_an_ideal_gas_phase_as_its_species_and_energy_sources():
    """Drying and devolatilising MSW parcels (nothing consumed) feed one fluid step: the gas books as its
    species and energy sources exactly what the parcels released."""
    from cdmelt.fullmodel.fluids import Coupling, FlowState, FluidPhase, FluidSolver, SolverSettings
    from cdmelt.fullmodel.fluids.gas import IdealGas
    from cdmelt.fullmodel.grid import Patch

    grid = Grid((3, 2, 1), (0.3, 0.2, 0.1), patches={"x-": Patch("inlet", velocity_m_s=0.3, T_K=300.0),
                                                      "x+": Patch("outlet", T_K=300.0)})
    air = FluidPhase.gas("gas", mu_Pa_s=2.0e-5, k_W_mK=0.04, ideal_gas=IdealGas(101325.0))
    n = 40
    rng = np.random.default_rng(4)
    class_id = np.full(n, MSW)
    states = np.array([pl.new_particle_state("msw", rng.uniform(0.005, 0.01), T) for T in rng.uniform(380, 700, n)])
    states[::2, pl.WATER] = 0.0  # half of them dry: devolatilising
    gas = gas_for(class_id, states, 1200.0, SYNGAS_X, 100.0)
    dt = 0.1
    r = step_parcels(class_id, rng.uniform(1.0, 5.0, n), states, gas, SETTINGS, dt)
    assert set(r.law) <= {pl.LAW_VAPORIZATION, pl.LAW_DEVOLATILIZATION} and r.dm_gas_kg.min() >= 0.0
    assert r.dm_gas_kg[:, SPECIES.index("H2O")].sum() > 0.0 and r.dm_gas_kg[:, SPECIES.index("CH4")].sum() > 0.0
    x = rng.uniform(0.0, 1.0, (n, 3)) * np.array(grid.lengths_m)
    src = cell_sources(make_kernel(grid, "cell"), x, r, dt)
    assert np.all(src.S_uptake_kg_m3s == 0.0)
    c = Coupling.none(grid, S_species_kg_m3s=src.S_release_kg_m3s, S_mass_kg_m3s=src.S_release_kg_m3s.sum(axis=0),
                      S_heat_W_m3=src.S_energy_W_m3)
    state = FlowState.at_rest(grid, [air], [1.0], 300.0)
    rep = FluidSolver(grid, SolverSettings(max_outer=300, tol=1e-10)).step(state, [c], dt)
    assert rep.converged
    np.testing.assert_allclose(rep.species["gas"].source_kg, r.dm_gas_kg.sum(axis=0), rtol=1e-12,
                               atol=1e-12 * r.dm_gas_kg.sum())
    energy = float(np.sum(r.gas_energy_source_J))
    assert rep.energy_source_J == pytest.approx(energy, rel=1e-12)
