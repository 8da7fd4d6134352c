"""Homogeneous chemistry split around the fluid solver's step (`fullmodel.reacting.gas_step`).

- Chemistry alone keeps every cell's mass, its enthalpy field and every element's mass; T follows from (h, Y).
- The species ledger of a reacting column closes every step: stored change = in - out + defect + the
  chemistry's production per species; per element the production is zero to round-off (C, H, O, N).
- A step ~40 cell residence times long in which every cell loses all its O2: bounded, finite, ledger closed.
- A cell whose chemistry fails stops the step with SolverDivergedError naming the cell and the term.
- Bad input refused by name.
"""
import numpy as np
import pytest

from cdmelt.fullmodel.fluids import Coupling, FlowState, FluidPhase, FluidSolver, PhaseInlet, SolverSettings
from cdmelt.fullmodel.fluids.gas import IdealGas
from cdmelt.fullmodel.fluids.solver import phase_inventory, species_inventory_kg
from cdmelt.fullmodel.grid import Grid, Patch
from cdmelt.fullmodel.reacting.gas_step import ReactingGasStep, eos_density_kg_m3
from cdmelt.toolkit.errors import ConfigError, SolverDivergedError
from cdmelt.toolkit.gas_kinetics import ChemistrySettings, element_mass_matrix
from cdmelt.toolkit.gasmix import SPECIES

P_OP = 101325.0
FEED = {"CO": 0.03, "H2": 0.002, "O2": 0.05, "H2O": 0.05, "N2": 0.868}
SYM = {s: Patch("symmetry") for s in ("y-", "y+", "z-", "z+")}


def _column(n=8, u=10.0, T_in=1300.0, length_m=0.006, fill=None):
    gas = IdealGas(P_OP, FEED if fill is None else fill)
    phase = FluidPhase.gas("gas", mu_Pa_s=5e-5, k_W_mK=0.0, ideal_gas=gas)
    grid = Grid((n, 1, 1), (length_m, 0.01, 0.01), patches={"x-": Patch("inlet", velocity_m_s=u, T_K=T_in),
                                                           "x+": Patch("outlet", T_K=T_in), **SYM})
    inlets = {"gas": {"x-": PhaseInlet(velocity_m_s=u, alpha=1.0, T_K=T_in, mass_fractions=FEED)}}
    solver = FluidSolver(grid, SolverSettings(max_outer=300, tol=1e-10), inlets=inlets)
    return grid, phase, solver


def test_chemistry_keeps_cell_mass_enthalpy_and_elements():
    grid, phase, solver = _column()
    state = FlowState.at_rest(grid, [phase], [1.0], 1300.0)
    f = state.fields[0]
    f.T_K = f.T_K + np.linspace(0.0, 200.0, grid.shape[0])[:, None, None]  # cells at different T react differently
    f.h_J_kg = phase.ideal_gas.thermo.enthalpy_J_kg(f.T_K, f.Y)
    f.rho_kg_m3 = phase.ideal_gas.density_kg_m3(f.T_K, f.Y)
    m0, e0 = phase_inventory(grid, state, 0)
    rho0, h0, sp0 = f.rho_kg_m3.copy(), f.h_J_kg.copy(), species_inventory_kg(grid, state)
    rep = ReactingGasStep(solver).react(state, 2e-4)
    f = state.fields[0]
    assert np.array_equal(f.rho_kg_m3, rho0) and np.array_equal(f.h_J_kg, h0)
    m1, e1 = phase_inventory(grid, state, 0)
    assert m1 == m0 and e1 == e0
    made = species_inventory_kg(grid, state) - sp0
    np.testing.assert_allclose(made, rep.production_kg, rtol=0, atol=1e-15 * m0)
    assert made[SPECIES.index("CO")] < -1e-3 * m0 and made[SPECIES.index("CO2")] > 1e-3 * m0  # it reacted
    assert np.max(np.abs(element_mass_matrix() @ made)) < 1e-14 * m0
    assert np.all(np.diff(f.T_K[:, 0, 0]) > 0) and f.T_K.min() > 1300.0  # heat of reaction: hotter
    np.testing.assert_allclose(phase.ideal_gas.thermo.enthalpy_J_kg(f.T_K, f.Y), h0, rtol=1e-12)
    assert np.all(eos_density_kg_m3(state) < rho0)  # it wants to expand: the next fluid step pushes that out


@pytest.mark.parametrize("splitting", ["strang", "lie"])
def test_reacting_column_species_and_element_ledgers_close(splitting):
    grid, phase, solver = _column()
    state = FlowState.at_rest(grid, [phase], [1.0], 1300.0)
    stepper = ReactingGasStep(solver, splitting)
    E = element_mass_matrix()
    sp0 = species_inventory_kg(grid, state)
    m0, e0 = phase_inventory(grid, state, 0)
    net = np.zeros(len(SPECIES))
    made = np.zeros(len(SPECIES))
    gross = 0.0
    mass = energy = 0.0
    for _ in range(10):
        r = stepper.step(state, [Coupling.none(grid)], 3e-5)
        assert r.fluid.converged
        fl = r.fluid.species["gas"]
        net += fl.in_kg - fl.out_kg + fl.source_kg + fl.defect_kg
        made += r.chemistry.production_kg
        gross += float(np.sum(fl.in_kg + fl.out_kg))
        mass += r.fluid.mass_in_kg - r.fluid.mass_out_kg + r.fluid.mass_defect_kg
        energy += r.fluid.energy_in_J - r.fluid.energy_out_J + r.fluid.energy_defect_J
        assert abs(float(np.sum(r.chemistry.production_kg))) < 1e-15 * m0
        Y = state.fields[0].Y
        assert np.max(np.abs(Y.sum(axis=0) - 1.0)) < 1e-12 and Y.min() >= 0.0
    change = species_inventory_kg(grid, state) - sp0
    scale = max(gross, m0)
    np.testing.assert_allclose(change, net + made, rtol=0, atol=1e-12 * scale)
    assert made[SPECIES.index("CO")] < -1e-3 * abs(net[SPECIES.index("CO")])  # chemistry booked, not trivial
    np.testing.assert_allclose(E @ change, E @ net, rtol=0, atol=1e-12 * scale)  # elements: no production
    assert np.max(np.abs(E @ made)) < 1e-14 * scale
    m1, e1 = phase_inventory(grid, state, 0)
    assert m1 - m0 == pytest.approx(mass, rel=1e-11)
    assert abs((e1 - e0) - energy) < 1e-11 * max(abs(e0), 1.0)  # chemistry keeps h: energy as without it


def test_failing_chemistry_names_cell_and_term():
    grid, phase, solver = _column(n=4)
    state = FlowState.at_rest(grid, [phase], [1.0], 1300.0)
    stepper = ReactingGasStep(solver, chemistry=ChemistrySettings(max_substeps=2))
    with pytest.raises(SolverDivergedError, match=r"chemistry of gas failed at cell \(0, 0, 0\): more sub-steps"):
        stepper.step(state, [Coupling.none(grid)], 1e-3)
    assert np.all(np.isfinite(state.fields[0].Y)) and np.all(np.isfinite(state.fields[0].T_K))


def test_bad_reacting_input_refused():
    grid, _, solver = _column(n=4)
    with pytest.raises(ConfigError, match="reacting splitting = 'euler'"):
        ReactingGasStep(solver, "euler")
    water = FluidPhase("water", rho_kg_m3=998.2, mu_Pa_s=1e-3, cp_J_kgK=4182.0, k_W_mK=0.6)
    with pytest.raises(ConfigError, match="phase 0 'water' is not an ideal gas"):
        ReactingGasStep(solver).step(FlowState.at_rest(grid, [water], [1.0], 300.0), [Coupling.none(grid)], 1e-4)
    grid, phase, solver = _column(n=4)
    with pytest.raises(ConfigError, match="dt = -1"):
        ReactingGasStep(solver).step(FlowState.at_rest(grid, [phase], [1.0], 1300.0), [Coupling.none(grid)], -1.0)


def test_step_longer_than_residence_and_o2_gone_in_one_step_stay_bounded():
    # fuel-rich feed at 1400 K: every cell loses all its O2 within the first chemistry call, and one step is
    # ~40 cell residence times (6e-4 m cells at 10 m/s); stable, bounded, ledgers closed, no NaN
    rich = {"CO": 0.2, "H2": 0.01, "O2": 0.02, "H2O": 0.05, "N2": 0.72}
    gas = IdealGas(P_OP, rich)
    phase = FluidPhase.gas("gas", mu_Pa_s=5e-5, k_W_mK=0.0, ideal_gas=gas)
    grid = Grid((10, 1, 1), (0.006, 0.01, 0.01), patches={"x-": Patch("inlet", velocity_m_s=10.0, T_K=1400.0),
                                                         "x+": Patch("outlet", T_K=1400.0), **SYM})
    inlets = {"gas": {"x-": PhaseInlet(velocity_m_s=10.0, alpha=1.0, T_K=1400.0, mass_fractions=rich)}}
    solver = FluidSolver(grid, SolverSettings(max_outer=300, tol=1e-10), inlets=inlets)
    state = FlowState.at_rest(grid, [phase], [1.0], 1400.0)
    stepper = ReactingGasStep(solver)
    sp0 = species_inventory_kg(grid, state)
    net = np.zeros(len(SPECIES))
    gross = 0.0
    o2 = SPECIES.index("O2")
    for k in range(4):
        r = stepper.step(state, [Coupling.none(grid)], 2.5e-3)
        assert r.fluid.converged
        fl = r.fluid.species["gas"]
        net += fl.in_kg - fl.out_kg + fl.source_kg + fl.defect_kg + r.chemistry.production_kg
        gross += float(np.sum(fl.in_kg + fl.out_kg))
        f = state.fields[0]
        assert np.all(np.isfinite(f.Y)) and np.all(np.isfinite(f.T_K)) and f.Y.min() >= 0.0
        assert np.max(np.abs(f.Y.sum(axis=0) - 1.0)) < 1e-12
        if k == 0:
            assert r.chemistry.production_kg[o2] < -0.99 * sp0[o2]  # the O2 the cells held is gone
    assert f.Y[o2].max() < 1e-6 * rich["O2"]
    np.testing.assert_allclose(species_inventory_kg(grid, state) - sp0, net, rtol=0, atol=1e-12 * gross)
