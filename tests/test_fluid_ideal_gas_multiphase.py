"""An ideal-gas primary phase with a secondary (liquid) phase sharing the pressure.

- An absent second phase (alpha = 0 everywhere) changes nothing: the heated ideal gas with a wax phase
  and the gas–liquid drag and heat pairs reproduces the gas alone.
- Counter-current: a hot gas (900 K) enters at the bottom of a packed column, melt appears near the top
  and drains to a `LiquidOutlet`, the gas gives heat to the liquid (thesis Eq. 52–53 closures) and to the
  bed: every step converges, the fractions fill the void, the gas's species sum to 1, and the mass of each
  phase, each species and the energy of all phases close their ledgers to round-off.
- A pool filling the void under a heated ideal gas (slow): the halved steps and the robust retry take it
  through, bounded and conserving.
"""
import numpy as np
import pytest

from cdmelt.fullmodel.fluids import (
    Coupling,
    FlowState,
    FluidPhase,
    FluidSolver,
    PhaseInlet,
    SolverSettings,
)
from cdmelt.fullmodel.fluids.gas import IdealGas
from cdmelt.fullmodel.fluids.interphase import (
    ALPHA_Q_MIN,
    PhasePair,
    gas_liquid_drag,
    gas_liquid_heat,
)
from cdmelt.fullmodel.fluids.solver import phase_inventory, species_inventory_kg
from cdmelt.fullmodel.fluids.state import LiquidOutlet
from cdmelt.fullmodel.grid import Grid, Patch
from cdmelt.toolkit.correlations import gidaspow_K
from cdmelt.toolkit.materials import wax_liquid_viscosity_Pa_s

GAS = FluidPhase.gas("gas", mu_Pa_s=2.0e-5, k_W_mK=0.03, ideal_gas=IdealGas(101325.0))
WAX = FluidPhase("wax", 770.0, float(wax_liquid_viscosity_Pa_s(340.0)), 3100.0, 0.12)
G = 9.81
D_S, ALPHA_S = 28e-3, 0.4
J_WAX = 5e-3
SIDES_1D = {s: Patch("symmetry") for s in ("x-", "x+", "z-", "z+")}


def _box(extra_phase):
    grid = Grid((6, 3, 1), (0.12, 0.06, 0.02), patches={"x-": Patch("inlet", velocity_m_s=0.5, T_K=300.0),
                                                       "x+": Patch("outlet", T_K=300.0), "z-": Patch("symmetry"),
                                                       "z+": Patch("symmetry")})
    x = np.broadcast_to(grid.centers_m(0)[:, None, None], grid.shape)
    gas_c = Coupling.none(grid, alpha_s=np.where(x > 0.05, 0.3, 0.0), S_heat_W_m3=np.where(x > 0.05, 2e6, 0.0))
    phases = [GAS, WAX] if extra_phase else [GAS]
    state = FlowState.at_rest(grid, phases, [1.0 - gas_c.alpha_s, 0.0][:len(phases)], 300.0)
    settings = SolverSettings(gravity_m_s2=(0.0, -G, 0.0), tol=1e-11)
    kw = {}
    if extra_phase:
        kw = {"pairs": [PhasePair(0, 1, gas_liquid_drag(0, 1), gas_liquid_heat(0, 1))]}
    solver = FluidSolver(grid, settings, **kw)
    couplings = [gas_c, Coupling.none(grid, alpha_s=gas_c.alpha_s)][:len(phases)]
    reports = [solver.step(state, couplings, 0.05) for _ in range(4)]
    return state, reports


def test_absent_second_phase_reproduces_the_ideal_gas_alone():
    one, r1 = _box(False)
    two, r2 = _box(True)
    g1, g2 = one.fields[0], two.fields[0]
    assert g1.T_K.max() > 450.0 and all(r.converged for r in r1 + r2)
    assert np.max(np.abs(two.p_Pa - one.p_Pa)) <= 1e-9 * np.ptp(one.p_Pa)
    for a in range(3):
        assert np.max(np.abs(g2.vel_m_s[a] - g1.vel_m_s[a])) <= 1e-9 * np.max(np.abs(g1.vel_m_s[0]))
    np.testing.assert_allclose(g2.T_K, g1.T_K, rtol=1e-11)
    np.testing.assert_allclose(g2.rho_kg_m3, g1.rho_kg_m3, rtol=1e-11)
    assert np.all(two.fields[1].alpha == 0.0)
    for a, b in zip(r1, r2):
        assert b.phases["wax"].mass_out_kg == 0.0 and b.phases["wax"].energy_exchange_J == 0.0
        assert b.mass_out_kg == pytest.approx(a.mass_out_kg, rel=1e-10)


def _bed_couplings(grid, state, **liquid):
    speed = [np.linalg.norm(state.cell_velocity_m_s(q), axis=0) for q in range(2)]
    K_gs = gidaspow_K(ALPHA_S, state.fields[0].alpha, state.fields[0].rho_kg_m3, GAS.mu_Pa_s, D_S, speed[0])
    K_ls = gidaspow_K(ALPHA_S, np.maximum(state.fields[1].alpha, 1e-8), WAX.rho_kg_m3, WAX.mu_Pa_s, D_S, speed[1])
    gas = Coupling.none(grid, alpha_s=ALPHA_S, K_kg_m3s=K_gs, H_pf_W_m3K=200.0, T_p_K=320.0)
    return [gas, Coupling.none(grid, alpha_s=ALPHA_S, K_kg_m3s=K_ls, **liquid)]


def test_hot_gas_through_draining_melt_closes_its_ledgers():
    grid = Grid((1, 15, 1), (0.02, 0.3, 0.02), patches={"y-": Patch("inlet", T_K=900.0),
                                                       "y+": Patch("outlet", T_K=363.15), **SIDES_1D})
    y = np.broadcast_to(grid.centers_m(1)[None, :, None], grid.shape)
    solver = FluidSolver(grid, SolverSettings(gravity_m_s2=(0.0, -G, 0.0), tol=1e-10),
                         pairs=[PhasePair(0, 1, gas_liquid_drag(0, 1), gas_liquid_heat(0, 1))],
                         inlets={"gas": {"y-": PhaseInlet(1.0, alpha=1 - ALPHA_S, T_K=900.0)}},
                         outlets=[LiquidOutlet("wax", y < 0.03)])
    a_l = np.where(y < 0.03, 0.0, 0.03)
    state = FlowState.at_rest(grid, [GAS, WAX], [1.0 - ALPHA_S - a_l, a_l], 340.0)
    S = np.where(y > 0.28, WAX.rho_kg_m3 * J_WAX / grid.h[1], 0.0)
    melt = {"S_mass_kg_m3s": S, "S_heat_W_m3": S * WAX.enthalpy_J_kg(347.15)}
    m0 = [phase_inventory(grid, state, q) for q in range(2)]
    sp0 = species_inventory_kg(grid, state)
    mass = np.zeros(2)
    energy = gross = exchange = 0.0
    species = np.zeros(sp0.shape)
    for _ in range(12):
        r = solver.step(state, _bed_couplings(grid, state, **melt), 0.25)
        assert r.converged
        for q, name in enumerate(("gas", "wax")):
            fl = r.phases[name]
            mass[q] += fl.mass_in_kg - fl.mass_out_kg + fl.mass_source_kg + fl.mass_defect_kg
        energy += r.energy_in_J - r.energy_out_J + r.energy_source_J + r.energy_defect_J
        gross += abs(r.energy_in_J) + abs(r.energy_out_J) + abs(r.energy_source_J)
        exchange += r.phases["wax"].energy_exchange_J
        assert r.phases["gas"].energy_exchange_J == pytest.approx(-r.phases["wax"].energy_exchange_J, rel=1e-12)
        sf = r.species["gas"]
        species += sf.in_kg - sf.out_kg + sf.source_kg + sf.defect_kg
        assert np.max(np.abs(state.fields[0].Y.sum(axis=0) - 1.0)) < 1e-12
        np.testing.assert_allclose(state.fields[0].alpha + state.fields[1].alpha, 1.0 - ALPHA_S, rtol=1e-14)
    m1 = [phase_inventory(grid, state, q) for q in range(2)]
    for q in range(2):
        assert m1[q][0] - m0[q][0] == pytest.approx(mass[q], rel=1e-10, abs=1e-12 * m1[q][0])
    e_change = sum(m1[q][1] - m0[q][1] for q in range(2))
    assert abs(e_change - energy) < 1e-12 * gross
    assert np.max(np.abs(species_inventory_kg(grid, state) - sp0 - species)) < 1e-12 * m1[0][0]
    T_g = state.fields[0].T_K[0, :, 0]
    assert T_g[0] > 800.0 and T_g[-1] < 500.0  # the gas cooled on its way up: its density varied
    assert state.fields[1].alpha[0, 5:12, 0].min() > 0.005  # the melt drains through the column
    assert exchange > 0.0  # the gas heats the liquid


@pytest.mark.slow  # 31 s measured under load
def test_a_pool_fills_the_void_under_a_heated_ideal_gas():
    """Melt falls onto a closed bottom and fills the void while the gas above it is heated and leaves through
    the top: the filling steps need the halving and the robust retry (the gas's own mass continuity for its
    faces); every step converges, the liquid never exceeds the void, and both phases' mass balances close."""
    grid = Grid((1, 6, 1), (0.02, 0.12, 0.02), patches={"y-": Patch("wall"), "y+": Patch("outlet", T_K=340.0),
                                                       **SIDES_1D})
    wax = FluidPhase("wax", 770.0, 2.76e-3, 3100.0, 0.12, viscosity_law="wax_liquid")
    solver = FluidSolver(grid, SolverSettings(gravity_m_s2=(0.0, -G, 0.0), tol=1e-10, relax_alpha=0.5, max_halvings=2),
                         pairs=[PhasePair(0, 1, gas_liquid_drag(0, 1), gas_liquid_heat(0, 1))],
                         particle_drag={"wax": "gidaspow"})
    state = FlowState.at_rest(grid, [GAS, wax], [1.0 - ALPHA_S, 0.0], 340.0)
    S = np.where(np.arange(6) == 5, 600.0, 0.0)[None, :, None] * np.ones(grid.shape)
    void = 1.0 - ALPHA_S
    halved = 0
    for _ in range(10):
        a_g = np.clip(state.fields[0].alpha, ALPHA_Q_MIN, 1.0)
        K = gidaspow_K(ALPHA_S, a_g, state.fields[0].rho_kg_m3, GAS.mu_Pa_s, D_S,
                  np.linalg.norm(state.cell_velocity_m_s(0), axis=0))
        couplings = [Coupling.none(grid, alpha_s=ALPHA_S, K_kg_m3s=K, S_heat_W_m3=5e4),
                     Coupling.none(grid, alpha_s=ALPHA_S, d_p_m=D_S, S_mass_kg_m3s=S,
                                   S_heat_W_m3=S * wax.enthalpy_J_kg(347.15))]
        before = [phase_inventory(grid, state, q)[0] for q in range(2)]
        r = solver.step(state, couplings, 0.25)
        assert r.converged
        halved += r.sub_steps > 1
        a = state.fields[1].alpha
        assert np.all(a >= 0) and np.all(a <= void * (1 + 1e-9)) and np.all(state.fields[0].alpha >= -1e-9)
        g, w = r.phases["gas"], r.phases["wax"]
        after = [phase_inventory(grid, state, q)[0] for q in range(2)]
        assert after[1] - before[1] == pytest.approx(w.mass_source_kg - w.mass_out_kg, rel=1e-8)
        assert after[0] - before[0] == pytest.approx(g.mass_in_kg - g.mass_out_kg + g.mass_source_kg
                                                     + g.mass_defect_kg, rel=1e-9, abs=1e-15 * before[0])
    assert halved >= 2
    a = state.fields[1].alpha[0, :, 0]
    assert np.all(a[:2] > 0.99 * void)  # two cells full
    assert state.fields[0].T_K.max() > 400.0
