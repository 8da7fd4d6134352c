"""`fullmodel.reacting.mixture_viscosity`: an ideal gas's viscosity (`MixtureViscosity`) and conductivity
(`MixtureTransport`) per cell from (T, Y).

- Per cell it is Cantera's mixture-averaged viscosity of the cell's T and Y (1e-10 relative).
- A phase of constant density keeps the `Laminar` value.
- In a walled channel of uniform gas the fluid step with it equals the step with the constant viscosity of that
  gas (to round-off), and differs from a step with another constant viscosity: the solver uses it.
- Per cell the conductivity is Cantera's mixture-averaged conductivity (1e-10 relative); with it, hot gas
  entering a cold column conducts differently from a constant k, and the energy ledger still closes.
- A temperature outside the fits' range is refused naming the cell.
"""
import numpy as np
import pytest

from cdmelt.fullmodel.fluids import Coupling, FlowState, FluidPhase, FluidSolver, PhaseInlet, SolverSettings
from cdmelt.fullmodel.fluids.gas import IdealGas
from cdmelt.fullmodel.fluids.viscosity import Laminar
from cdmelt.fullmodel.grid import Grid, Patch
from cdmelt.fullmodel.fluids.solver import phase_inventory
from cdmelt.fullmodel.reacting.mixture_viscosity import MixtureTransport, MixtureViscosity
from cdmelt.toolkit import chemistry
from cdmelt.toolkit.errors import ModelRangeError
from cdmelt.toolkit.gasmix import SPECIES

FEED = {"CO": 0.03, "H2": 0.002, "O2": 0.05, "H2O": 0.05, "N2": 0.868}
GAS = IdealGas(101325.0, FEED)


def _channel(mu_Pa_s=5e-5):
    phase = FluidPhase.gas("gas", mu_Pa_s=mu_Pa_s, k_W_mK=0.08, ideal_gas=GAS)
    grid = Grid((6, 4, 1), (0.06, 0.02, 0.01), patches={"x-": Patch("inlet", velocity_m_s=1.0, T_K=1300.0),
                                                       "x+": Patch("outlet", T_K=1300.0), "z-": Patch("symmetry"),
                                                       "z+": Patch("symmetry")})
    return grid, phase


def test_cell_viscosity_is_cantera_mixture_viscosity():
    grid, phase = _channel()
    state = FlowState.at_rest(grid, [phase], [1.0], 1300.0)
    f = state.fields[0]
    rng = np.random.default_rng(3)
    f.T_K = rng.uniform(300.0, 2500.0, grid.shape)
    Y = rng.uniform(0.0, 1.0, (len(SPECIES),) + grid.shape)
    f.Y = Y / Y.sum(axis=0)
    mu = MixtureViscosity().effective_viscosity_Pa_s(phase, f, grid)
    k = MixtureTransport().effective_conductivity_W_mK(phase, f.T_K, f.Y, grid)
    g = chemistry.gas()
    for cell in np.ndindex(grid.shape):
        g.TPY = f.T_K[cell], 101325.0, f.Y[(slice(None),) + cell]
        assert mu[cell] == pytest.approx(g.viscosity, rel=1e-10)
        assert k[cell] == pytest.approx(g.thermal_conductivity, rel=1e-10)
    assert mu.max() / mu.min() > 2.0 and k.max() / k.min() > 2.0  # really per cell


def test_constant_density_phase_keeps_laminar_value():
    grid, _ = _channel()
    water = FluidPhase("water", rho_kg_m3=998.2, mu_Pa_s=1e-3, cp_J_kgK=4182.0, k_W_mK=0.6)
    f = FlowState.at_rest(grid, [water], [1.0], 300.0).fields[0]
    assert np.array_equal(MixtureViscosity().effective_viscosity_Pa_s(water, f, grid),
                          Laminar().effective_viscosity_Pa_s(water, f, grid))


def test_solver_uses_mixture_viscosity():
    grid, phase = _channel()
    Y = GAS.Y
    g = chemistry.gas()
    g.TPY = 1300.0, 101325.0, dict(zip(SPECIES, Y))
    inlets = {"gas": {"x-": PhaseInlet(velocity_m_s=1.0, alpha=1.0, T_K=1300.0, mass_fractions=FEED)}}
    settings = SolverSettings(max_outer=300, tol=1e-11)

    def pressure_drop(phase, closure=None):
        solver = FluidSolver(grid, settings, closure, inlets=inlets)
        state = FlowState.at_rest(grid, [phase], [1.0], 1300.0)
        for _ in range(3):
            assert solver.step(state, [Coupling.none(grid)], 0.01).converged
        return state.p_Pa[0].mean() - state.p_Pa[-1].mean()

    dp_mixture = pressure_drop(_channel(4.0 * g.viscosity)[1], MixtureViscosity())  # its constant mu not used
    dp_same = pressure_drop(_channel(g.viscosity)[1])
    dp_other = pressure_drop(_channel(4.0 * g.viscosity)[1])
    assert dp_mixture == pytest.approx(dp_same, rel=1e-8)
    assert abs(dp_other - dp_mixture) > 0.05 * abs(dp_mixture)


def test_temperature_out_of_range_refused_naming_cell():
    grid, phase = _channel()
    f = FlowState.at_rest(grid, [phase], [1.0], 1300.0).fields[0]
    f.T_K[2, 1, 0] = 7000.0
    with pytest.raises(ModelRangeError, match=r"7000 K at cell \(2, 1, 0\)"):
        MixtureViscosity().effective_viscosity_Pa_s(phase, f, grid)


def test_mixture_conductivity_changes_conduction_and_ledger_closes():
    phase = FluidPhase.gas("gas", mu_Pa_s=5e-5, k_W_mK=0.01, ideal_gas=GAS)
    sym = {s: Patch("symmetry") for s in ("y-", "y+", "z-", "z+")}
    grid = Grid((12, 1, 1), (0.012, 0.01, 0.01), patches={"x-": Patch("inlet", velocity_m_s=0.05, T_K=1300.0),
                                                         "x+": Patch("outlet", T_K=1300.0), **sym})
    inlets = {"gas": {"x-": PhaseInlet(velocity_m_s=0.05, alpha=1.0, T_K=1300.0, mass_fractions=FEED)}}

    def run(closure):
        solver = FluidSolver(grid, SolverSettings(max_outer=300, tol=1e-10), closure, inlets=inlets)
        state = FlowState.at_rest(grid, [phase], [1.0], 500.0)
        m0, e0 = phase_inventory(grid, state, 0)
        energy = gross = 0.0
        for _ in range(5):
            r = solver.step(state, [Coupling.none(grid)], 0.02)
            assert r.converged
            energy += r.energy_in_J - r.energy_out_J + r.energy_source_J + r.energy_defect_J
            gross += abs(r.energy_in_J) + abs(r.energy_out_J)
        m1, e1 = phase_inventory(grid, state, 0)
        assert abs((e1 - e0) - energy) < 1e-12 * max(gross, abs(e0))
        return state.fields[0].T_K[:, 0, 0]

    T_mix, T_const = run(MixtureTransport()), run(None)
    g = chemistry.gas()
    g.TPY = 900.0, 101325.0, FEED
    assert g.thermal_conductivity > 5 * phase.k_W_mK  # the mixture conducts far more than the constant given
    assert T_mix[6] - T_const[6] > 1.0  # heat from the hot inlet reaches further
