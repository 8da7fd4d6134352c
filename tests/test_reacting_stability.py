"""Stability of the reacting gas and the reactive parcels where their steps are pushed past the usual.

Each case ends in a bounded state whose ledgers close (mass fractions in [0, 1] summing to 1 to 1e-12, T in
the thermo's range, no NaN) or stops with an error that names the cell (or parcel) and the term:

1. Chemistry steps 10 and 100 times a cell's flow residence time (Strang and Lie) in a CO/H2/O2 channel at
   1300 K: bounded; the element masses C, H, O, N change by what flows in and out, to round-off.
2. Cells that lose all their O2 in one long chemistry call (rich gas, 1300-2500 K): O2 ends at 0, never
   below; every cell's element masses and enthalpy kept, T from (h, Y).
3. Slag and MSW parcels past their solidus that melt completely in one step of 100 s in 2000 K gas: removed,
   masses non-negative, the per-parcel mass and energy ledgers of `step_parcels` closed.
4. A density ratio of 6 across a cell face (air entering at 300 K, heated to 1800 K in the third cell, from
   a cold and from a hot start): every step converges; at steady state the mass flux is the same at every
   face to round-off and the velocity rises as T.

Named stops: a gas heated past the NASA range (the cell and "gas temperature"), chemistry that would leave it
(the cell and "temperature from (h, Y)"), a start state chemistry refuses (its grid cell), a char parcel
that runs away on kinetic rates alone (the parcel and the c_p range).

Open (strict xfail, where a long step gives a bounded, ledger-closed but wrong answer):
- a split step of C >> 1 cell residence times: the transport moves C cell masses through a cell and the
  chemistry then reacts the one mass left in it, so what leaves over the step is barely reacted (CO conversion
  0.29 at C = 10 against 0.9998 at C = 0.1) while the cells look burnt;
- the non-isothermal melting law takes at most m c_p (T_g - T) per step (Eq. 41), so a step much longer than the
  particle's thermal time m c_p / (h A) melts less than the same time in short steps (0.42 against 1.0).
"""
import sys
from pathlib import Path

import numpy as np
import pytest

from cdmelt.fullmodel.fluids import Coupling, FlowState, FluidPhase, FluidSolver, PhaseInlet, SolverSettings
from cdmelt.fullmodel.fluids.gas import AIR, IdealGas, uniform_Y
from cdmelt.fullmodel.fluids.solver import phase_inventory, species_inventory_kg
from cdmelt.fullmodel.grid import Grid, Patch
from cdmelt.fullmodel.reacting.gas_step import ReactingGasStep
from cdmelt.fullmodel.reactive_particles import ParcelGas, step_parcels
from cdmelt.toolkit import particle_laws as pl
from cdmelt.toolkit.errors import ModelRangeError, SolverDivergedError
from cdmelt.toolkit.gas_kinetics import element_mass_matrix
from cdmelt.toolkit.gasmix import SPECIES

sys.path.insert(0, str(Path(__file__).parent))
from test_reactive_parcels import (  # noqa: E402  (the parcel helpers and ledger of the parcel tests)
    COAL, MSW, SETTINGS, SLAG, SYNGAS_X, TUYERE_X, assert_parcel_ledgers, gas_for, state_enthalpy_J)

P_OP = 101325.0
SYM = {s: Patch("symmetry") for s in ("y-", "y+", "z-", "z+")}
O2, CO = SPECIES.index("O2"), SPECIES.index("CO")
FEED = {"CO": 0.06, "H2": 0.004, "O2": 0.06, "H2O": 0.03, "CO2": 0.05, "N2": 0.796}
"""CO/H2/O2 in N2 with some steam (CO oxidation needs H2O): it burns within a few ms at 1300 K."""


def _reacting_channel(n=4, length_m=0.004, u=1.0, T_K=1300.0, feed=FEED):
    gas = IdealGas(P_OP, feed)
    phase = FluidPhase.gas("gas", mu_Pa_s=5e-5, k_W_mK=0.0, ideal_gas=gas)
    grid = Grid((n, 1, 1), (length_m, 0.01, 0.01), patches={"x-": Patch("inlet", velocity_m_s=u, T_K=T_K),
                                                           "x+": Patch("outlet", T_K=T_K), **SYM})
    inlets = {"gas": {"x-": PhaseInlet(velocity_m_s=u, alpha=1.0, T_K=T_K, mass_fractions=feed)}}
    solver = FluidSolver(grid, SolverSettings(max_outer=300, tol=1e-10), inlets=inlets)
    return grid, phase, solver


def _assert_bounded(state):
    f, (lo, hi) = state.fields[0], state.phases[0].ideal_gas.thermo.T_range_K
    assert np.all(np.isfinite(f.Y)) and np.all(np.isfinite(f.T_K)) and np.all(np.isfinite(f.rho_kg_m3))
    assert f.Y.min() >= 0.0 and f.Y.max() <= 1.0
    assert np.max(np.abs(f.Y.sum(axis=0) - 1.0)) < 1e-12
    assert np.all((f.T_K >= lo) & (f.T_K <= hi))


# --- 1. chemistry steps far longer than a cell's residence time ---------------------------------------


@pytest.mark.parametrize("splitting", ["strang", "lie"])
@pytest.mark.parametrize("residence_times", [10.0, 100.0])
def test_chemistry_step_much_longer_than_the_cell_residence_time(splitting, residence_times):
    grid, phase, solver = _reacting_channel()
    state = FlowState.at_rest(grid, [phase], [1.0], 1300.0)
    stepper = ReactingGasStep(solver, splitting)
    rho_in = float(phase.ideal_gas.density_kg_m3(np.array([1300.0]), uniform_Y(phase.ideal_gas.Y, (1,)))[0])
    mdot = rho_in * 1.0 * grid.face_area_m2(0)
    dt = residence_times * rho_in * grid.cell_volume_m3 / mdot  # the feed's residence time in one cell
    E = element_mass_matrix()
    sp0 = species_inventory_kg(grid, state)
    m0, e0 = phase_inventory(grid, state, 0)
    flows = np.zeros(len(SPECIES))  # in - out + defect per species
    made = np.zeros(len(SPECIES))
    gross = energy = energy_gross = 0.0
    for _ in range(6):
        r = stepper.step(state, [Coupling.none(grid)], dt)
        assert r.fluid.converged
        fl = r.fluid.species["gas"]
        flows += fl.in_kg - fl.out_kg + fl.source_kg + fl.defect_kg
        made += r.chemistry.production_kg
        gross += float(np.sum(fl.in_kg + fl.out_kg))
        energy += r.fluid.energy_in_J - r.fluid.energy_out_J + r.fluid.energy_defect_J
        energy_gross += abs(r.fluid.energy_in_J) + abs(r.fluid.energy_out_J)
        _assert_bounded(state)
    f = state.fields[0]
    # the residence time of the reacted (hot, lighter) gas is shorter still: every step is >= the factor
    residence_s = f.rho_kg_m3[:, 0, 0] * grid.cell_volume_m3 / f.mass_flux_kg_s[0][1:, 0, 0]
    assert dt / residence_s.max() >= residence_times
    assert f.T_K.min() > 1900.0 and -made[CO] > sp0[CO]  # it burnt (more CO than the cells ever held)
    change = species_inventory_kg(grid, state) - sp0
    np.testing.assert_allclose(change, flows + made, rtol=0, atol=1e-14 * gross)
    # the elements change by what flows in and out (measured <= 7e-17 of the throughput), chemistry makes none
    np.testing.assert_allclose(E @ change, E @ flows, rtol=0, atol=1e-15 * gross)
    assert np.max(np.abs(E @ made)) < 1e-16 * gross
    m1, e1 = phase_inventory(grid, state, 0)
    assert abs(m1 - m0 - float(np.sum(flows))) < 1e-14 * gross
    assert abs(e1 - e0 - energy) < 1e-13 * energy_gross  # chemistry keeps h: the fluid's ledger closes


def _co_conversion_of_what_leaves(dt_over_residence, steps):
    """1 - CO out / CO in over the last of ``steps`` Lie steps of the reacting channel (its steady state)."""
    grid, phase, solver = _reacting_channel()
    state = FlowState.at_rest(grid, [phase], [1.0], 1300.0)
    stepper = ReactingGasStep(solver, "lie")
    for _ in range(steps):  # u = 1 m/s through 1 mm cells: the feed's residence time is 1 ms
        fl = stepper.step(state, [Coupling.none(grid)], dt_over_residence * 1e-3).fluid.species["gas"]
    return 1.0 - fl.out_kg[CO] / fl.in_kg[CO]


@pytest.mark.xfail(strict=True, reason="a transport step of C >> 1 residence times moves C cell masses through a "
                                       "cell, chemistry reacts one: what leaves is ~n_cells/C converted")
def test_what_leaves_a_step_much_longer_than_the_residence_time_has_reacted():
    converged = _co_conversion_of_what_leaves(0.1, 100)  # measured 0.9998 (200 steps: the same to 1e-9)
    assert converged > 0.999
    assert _co_conversion_of_what_leaves(10.0, 6) == pytest.approx(converged, abs=0.05)  # measured 0.29


# --- 2. all the O2 of a cell gone in one chemistry call -----------------------------------------------

RICH = {"CO": 0.2, "H2": 0.01, "CH4": 0.02, "O2": 0.01, "H2O": 0.05, "CO2": 0.05, "N2": 0.66}


@pytest.mark.parametrize("y_o2", [0.01, 1e-10])
def test_cells_that_lose_all_their_o2_in_one_chemistry_call(y_o2):
    feed = dict(RICH, O2=y_o2, N2=RICH["N2"] + RICH["O2"] - y_o2)
    grid, phase, solver = _reacting_channel(n=6, feed=feed)
    state = FlowState.at_rest(grid, [phase], [1.0], 1300.0)
    f = state.fields[0]
    f.T_K = np.linspace(1300.0, 2500.0, 6)[:, None, None] * np.ones(grid.shape)
    f.h_J_kg = phase.ideal_gas.thermo.enthalpy_J_kg(f.T_K, f.Y)
    f.rho_kg_m3 = phase.ideal_gas.density_kg_m3(f.T_K, f.Y)
    Y0, h0, rho0 = f.Y.copy(), f.h_J_kg.copy(), f.rho_kg_m3.copy()
    m_cell = rho0 * grid.cell_volume_m3
    sp0 = species_inventory_kg(grid, state)
    rep = ReactingGasStep(solver).react(state, 1.0)  # ~1000 times the O2's lifetime at 1300 K
    f = state.fields[0]
    _assert_bounded(state)
    assert f.Y[O2].min() >= 0.0 and f.Y[O2].max() <= 1e-20  # measured 0 in every cell
    assert rep.production_kg[O2] == pytest.approx(-sp0[O2], rel=1e-12)
    assert np.array_equal(f.h_J_kg, h0) and np.array_equal(f.rho_kg_m3, rho0)  # cell mass and h kept
    np.testing.assert_allclose(phase.ideal_gas.thermo.enthalpy_J_kg(f.T_K, f.Y), h0, rtol=1e-12)
    E = element_mass_matrix()
    per_cell = np.einsum("ek,kxyz->exyz", E, (f.Y - Y0) * m_cell)
    assert np.max(np.abs(per_cell)) < 1e-15 * m_cell.max()  # each cell keeps its C, H, O, N (measured 2e-16)
    np.testing.assert_allclose(species_inventory_kg(grid, state) - sp0, rep.production_kg, rtol=0,
                               atol=1e-16 * m_cell.sum())


# --- 3. a parcel that melts completely in one step ------------------------------------------------------


def _at_solidus(class_id, name, d_m=0.02):
    """A parcel stepped in 1700 K syngas until it has reached its solidus (record set, not removed)."""
    state = pl.new_particle_state(name, d_m, 300.0)
    for _ in range(200):
        gas = gas_for(np.array([class_id]), state[None], 1700.0, SYNGAS_X, 100.0)
        r = step_parcels(np.array([class_id]), np.array([1.0]), state[None], gas, SETTINGS, 5.0)
        assert not r.removed[0]
        state = r.state[0]
        if state[pl.STATE_M_SOLIDUS_KG] > 0.0:
            return state
    raise AssertionError(f"{name} parcel did not reach its solidus")


@pytest.mark.parametrize("remove_at_liquidus", [False, True])
@pytest.mark.parametrize("name", ["slag", "msw"])
def test_a_parcel_past_its_solidus_melts_completely_in_one_long_step(name, remove_at_liquidus):
    class_id = {"slag": SLAG, "msw": MSW}[name]
    ids = np.array([class_id])
    old = _at_solidus(class_id, name)[None]
    n_p = np.array([7.0])
    settings = SETTINGS._replace(remove_at_liquidus=remove_at_liquidus)
    m0 = n_p[0] * old[0, :pl.N_MASSES].sum()
    r = step_parcels(ids, n_p, old, gas_for(ids, old, 2000.0, SYNGAS_X, 200.0), settings, 100.0)
    assert r.removed[0] and r.law[0] == pl.LAW_COMBUSTION_MELTING
    for a in r:
        assert np.all(np.isfinite(a))
    assert np.all(r.state[0, :pl.N_MASSES] == 0.0) and r.state[0, pl.STATE_ACCOUNT_J] == 0.0
    assert r.melt_kg.min() >= 0.0 and r.discarded_kg.min() >= 0.0
    liquid = r.discarded_kg if remove_at_liquidus else r.melt_kg
    assert (r.melt_kg if remove_at_liquidus else r.discarded_kg).sum() == 0.0
    gas = r.dm_gas_kg.sum()  # an MSW parcel's char gasifies in the same step
    assert liquid.sum() + gas == pytest.approx(m0, rel=1e-13)
    assert liquid[0, pl.ASH] == pytest.approx(n_p[0] * old[0, pl.ASH], rel=1e-13)
    assert_parcel_ledgers(ids, n_p, old, r)
    # energy to round-off (measured <= 3e-17 of the parcel's enthalpies), tighter than the shared 1e-8; the
    # removed parcel holds nothing (H_new = 0)
    H_old = n_p[0] * state_enthalpy_J(ids, old)[0]
    out = [r.melt_enthalpy_J[0], r.discarded_enthalpy_J[0], r.heat_from_gas_J[0], r.gas_enthalpy_J[0]]
    residual = out[0] + out[1] - H_old - (out[2] - out[3])
    assert abs(residual) < 1e-13 * (abs(H_old) + sum(abs(v) for v in out))


def test_a_char_parcel_that_runs_away_on_kinetic_rates_stops_naming_the_parcel():
    # a 5 mm coal particle at 2000 K in air with kinetics alone (no film limit) over 10 s: past 3240 K
    ids = np.array([SLAG, COAL])
    states = np.array([pl.new_particle_state("slag", 0.01, 300.0), pl.new_particle_state("coal", 0.005, 2000.0)])
    gas = ParcelGas(np.full(2, 1500.0), np.array([TUYERE_X, TUYERE_X]), np.full(2, 1e5), np.full(2, 50.0),
                    np.full((2, 3), np.inf))
    with pytest.raises(ModelRangeError, match=r"c_p polynomials are positive.*\[parcel 1: class 'coal', T_K = 2000"):
        step_parcels(ids, np.ones(2), states, gas, SETTINGS, 10.0)
    assert step_parcels(ids, np.ones(2), states, gas, SETTINGS, 0.1).state[1, pl.STATE_T_K] < 2100.0  # short: ok


@pytest.mark.xfail(strict=True, reason="the non-isothermal law's heat per step is at most m c_p (T_g - T) "
                                       "(thesis Eq. 41): a step >> m c_p/(h A) under-melts")
def test_one_long_melting_step_melts_what_short_steps_melt():
    old = _at_solidus(SLAG, "slag")  # 20 mm: thermal time m c_p / (h A) = 43 s at h = 200 W/(m2 K)
    ids = np.array([SLAG])

    def melted(steps, total_s=1000.0):
        state, out = old.copy(), 0.0
        for _ in range(steps):
            r = step_parcels(ids, np.ones(1), state[None], gas_for(ids, state[None], 1600.0, SYNGAS_X, 200.0),
                             SETTINGS, total_s / steps)
            out, state = out + r.melt_kg.sum(), r.state[0]
            if r.removed[0]:
                break
        return out / old[:pl.N_MASSES].sum()

    assert melted(100) == pytest.approx(1.0)  # removed after ~320 s
    assert melted(1) == pytest.approx(melted(100), abs=0.05)  # measured 0.42


# --- 4. density ratio 6 across a face ---------------------------------------------------------------


@pytest.mark.parametrize("T_start_K", [300.0, 1800.0])
def test_density_ratio_six_across_a_face_keeps_the_mass_flux_at_steady_state(T_start_K):
    phase = FluidPhase.gas("air", mu_Pa_s=1.8e-5, k_W_mK=0.0, ideal_gas=IdealGas(P_OP))
    grid = Grid((8, 1, 1), (1.0, 0.1, 0.1), patches={"x-": Patch("inlet", velocity_m_s=0.5, T_K=300.0),
                                                    "x+": Patch("outlet", T_K=300.0), **SYM})
    Y = uniform_Y(IdealGas(P_OP).Y, (1,))
    rho_in = float(phase.ideal_gas.density_kg_m3(np.array([300.0]), Y)[0])
    mdot = rho_in * 0.5 * grid.face_area_m2(0)
    heat = np.zeros(grid.shape)
    heat[2] = mdot * float(phase.enthalpy_J_kg(1800.0) - phase.enthalpy_J_kg(300.0)) / grid.cell_volume_m3
    coupling = Coupling.none(grid, S_heat_W_m3=heat)
    state = FlowState.at_rest(grid, [phase], [1.0], T_start_K)
    solver = FluidSolver(grid, SolverSettings(max_outer=300, tol=1e-10))
    m_prev, _ = phase_inventory(grid, state, 0)
    for _ in range(60):
        r = solver.step(state, [coupling], 0.2)
        assert r.converged
        m, _ = phase_inventory(grid, state, 0)
        assert m - m_prev == pytest.approx(r.mass_in_kg - r.mass_out_kg + r.mass_defect_kg, rel=1e-12, abs=1e-16)
        m_prev = m
        _assert_bounded(state)
    f = state.fields[0]
    T, rho = f.T_K[:, 0, 0], f.rho_kg_m3[:, 0, 0]
    np.testing.assert_allclose(T[:2], 300.0, rtol=1e-12)
    np.testing.assert_allclose(T[2:], 1800.0, rtol=1e-12)
    assert rho[1] / rho[2] == pytest.approx(6.0, rel=1e-12)  # the face between cells 1 and 2
    np.testing.assert_allclose(f.mass_flux_kg_s[0][:, 0, 0], mdot, rtol=1e-14, atol=0)  # every face
    u = f.vel_m_s[0][:, 0, 0]
    np.testing.assert_allclose(u[1:] / u[0], T / 300.0, rtol=1e-12)  # each outflow face: u / u_in = T / T_in


# --- named stops ------------------------------------------------------------------------------------


def test_gas_heated_past_the_nasa_range_stops_naming_the_cell():
    phase = FluidPhase.gas("air", mu_Pa_s=1.8e-5, k_W_mK=0.0, ideal_gas=IdealGas(P_OP, AIR))
    grid = Grid((8, 1, 1), (1.0, 0.1, 0.1), patches={"x-": Patch("inlet", velocity_m_s=0.5, T_K=300.0),
                                                    "x+": Patch("outlet", T_K=300.0), **SYM})
    Y = uniform_Y(IdealGas(P_OP).Y, (1,))
    mdot = float(phase.ideal_gas.density_kg_m3(np.array([300.0]), Y)[0]) * 0.5 * grid.face_area_m2(0)
    heat = np.zeros(grid.shape)
    heat[2] = 1.1 * mdot * float(phase.enthalpy_J_kg(6000.0) - phase.enthalpy_J_kg(300.0)) / grid.cell_volume_m3
    state = FlowState.at_rest(grid, [phase], [1.0], 300.0)
    solver = FluidSolver(grid, SolverSettings(max_outer=300, tol=1e-10))
    with pytest.raises(ModelRangeError, match=r"gas temperature 6\d+(\.\d+)? K at cell \(2, 0, 0\) is outside"):
        for _ in range(40):
            solver.step(state, [Coupling.none(grid, S_heat_W_m3=heat)], 0.2)


def test_a_cold_cell_heated_in_one_long_step_finds_its_temperature():
    # pyrolysis gas (the devolatilisation split: CO, CH4, C6H6) at 300 K, heated in cell 2 to 4500 K within one
    # 10 s step: the first iterate's T(h) starts from 300 K, from where plain Newton overshoots past 6000 K
    y = pl.law_data().devol_gas_yield
    phase = FluidPhase.gas("gas", mu_Pa_s=1.8e-5, k_W_mK=0.0,
                           ideal_gas=IdealGas(P_OP, {s: float(v / y.sum()) for s, v in zip(SPECIES, y) if v > 0}))
    grid = Grid((8, 1, 1), (1.0, 0.1, 0.1), patches={"x-": Patch("inlet", velocity_m_s=0.5, T_K=300.0),
                                                    "x+": Patch("outlet", T_K=300.0), **SYM})
    Y = uniform_Y(phase.ideal_gas.Y, (1,))
    mdot = float(phase.ideal_gas.density_kg_m3(np.array([300.0]), Y)[0]) * 0.5 * grid.face_area_m2(0)
    heat = np.zeros(grid.shape)
    heat[2] = mdot * float(phase.enthalpy_J_kg(4500.0) - phase.enthalpy_J_kg(300.0)) / grid.cell_volume_m3
    state = FlowState.at_rest(grid, [phase], [1.0], 300.0)
    solver = FluidSolver(grid, SolverSettings(max_outer=300, tol=1e-10))
    for _ in range(8):
        assert solver.step(state, [Coupling.none(grid, S_heat_W_m3=heat)], 10.0).converged
        _assert_bounded(state)
    np.testing.assert_allclose(state.fields[0].T_K[2:, 0, 0], 4500.0, rtol=1e-9)


def test_chemistry_that_would_leave_the_nasa_range_stops_naming_the_cell():
    # H2 and O2 without dissociation from 2500 K: the adiabatic end state lies above 6000 K
    grid, phase, solver = _reacting_channel(feed={"H2": 0.1, "O2": 0.8, "N2": 0.1}, T_K=2500.0)
    state = FlowState.at_rest(grid, [phase], [1.0], 2500.0)
    Y0 = state.fields[0].Y.copy()
    with pytest.raises(SolverDivergedError, match=r"chemistry of gas failed at cell \(0, 0, 0\): "
                                                  r"temperature from \(h, Y\) outside 200-6000 K"):
        ReactingGasStep(solver).step(state, [Coupling.none(grid)], 1e-2)
    assert np.array_equal(state.fields[0].Y, Y0) and np.all(state.fields[0].T_K == 2500.0)  # left as it was


@pytest.mark.parametrize("fault", ["T", "Y_sum", "Y_negative"])
def test_a_start_state_chemistry_refuses_is_named_by_its_grid_cell(fault):
    # a solid cell before it: the fluid cells' own count (what react_cells sees) differs from the grid index
    solid = np.zeros((4, 3, 1), bool)
    solid[1, 1, 0] = True
    gas = IdealGas(P_OP, FEED)
    phase = FluidPhase.gas("gas", mu_Pa_s=5e-5, k_W_mK=0.0, ideal_gas=gas)
    grid = Grid((4, 3, 1), (0.004, 0.003, 0.001), solid_mask=solid,
                patches={"x-": Patch("inlet", velocity_m_s=1.0, T_K=1300.0), "x+": Patch("outlet", T_K=1300.0),
                         "z-": Patch("symmetry"), "z+": Patch("symmetry")})
    solver = FluidSolver(grid, SolverSettings(max_outer=300, tol=1e-10),
                         inlets={"gas": {"x-": PhaseInlet(velocity_m_s=1.0, alpha=1.0, T_K=1300.0,
                                                          mass_fractions=FEED)}})
    state = FlowState.at_rest(grid, [phase], [1.0], 1300.0)
    f = state.fields[0]
    if fault == "T":
        f.T_K[2, 1, 0] = 7000.0
    elif fault == "Y_sum":
        f.Y[:, 2, 1, 0] *= 0.9
    else:
        f.Y[O2, 2, 1, 0], f.Y[CO, 2, 1, 0] = -1e-3, f.Y[CO, 2, 1, 0] + 1e-3
    term = {"T": r"T_K = 7000.0 K, must be in \[200.0, 6000.0\]", "Y_sum": r"Y sums to 0.9",
            "Y_negative": r"Y\[7\] = -0.001"}[fault]
    with pytest.raises(SolverDivergedError, match=r"chemistry of gas cannot start at cell \(2, 1, 0\): " + term):
        ReactingGasStep(solver).react(state, 1e-3)
