"""Mass and energy ledgers close over a transient with sources, and the flow is divergence-free.

A 3D box with an inlet, an outlet and walls; the solid fraction changes in
time (particles moving/melting), a melt mass source, a heat source, an
explicit Q_pf and an implicit exchange toward a particle temperature. The
change of stored fluid mass and enthalpy must equal inflow - outflow + sources
to 1e-6 relative (the scheme is conservative, so it is far tighter).
"""
import numpy as np
import pytest

from cdmelt.fullmodel.fluids import Coupling, FlowState, FluidPhase, FluidSolver
from cdmelt.fullmodel.fluids.pressure import volume_imbalance
from cdmelt.fullmodel.fluids.solver import fluid_inventory
from cdmelt.fullmodel.grid import Grid, Patch
from cdmelt.fullmodel.ledger import Ledger, fluid_step_flows

WATER = FluidPhase("water", rho_kg_m3=998.2, mu_Pa_s=1.0e-3, cp_J_kgK=4182.0, k_W_mK=0.6)


def _coupling(grid, t):
    x, y, z = np.meshgrid(*(grid.centers_m(a) for a in range(3)), indexing="ij")
    alpha_s = 0.3 + 0.1 * np.sin(40 * x + 5 * t) * np.cos(30 * z)
    melt = np.where((x > 0.03) & (x < 0.06), 0.5, 0.0)  # kg/(m^3 s)
    return Coupling.none(grid, alpha_s=alpha_s, K_kg_m3s=2e3 * alpha_s, v_p_m_s=[0.0, 0.0, -0.002],
                         S_mass_kg_m3s=melt, S_heat_W_m3=-3.34e5 * melt, Q_pf_W_m3=-2e4 * alpha_s,
                         H_pf_W_m3K=5e3 * alpha_s, T_p_K=273.15)


@pytest.fixture(scope="module")
def run():
    grid = Grid((8, 4, 5), (0.1, 0.05, 0.06),
                patches={"x-": Patch("inlet", velocity_m_s=0.02, T_K=303.15), "x+": Patch("outlet", T_K=300.0)})
    state = FlowState.at_rest(grid, [WATER], [1.0 - _coupling(grid, 0.0).alpha_s], 299.15)
    solver, ledger = FluidSolver(grid), Ledger()
    m, e = fluid_inventory(grid, state)
    ledger.open({"fluid": {"mass_kg": m, "energy_J": e}})
    reports = []
    for _ in range(6):
        old_alpha = state.fields[0].alpha.copy()
        c = _coupling(grid, state.time_s + 0.05)
        r = solver.step(state, [c], 0.05)
        m, e = fluid_inventory(grid, state)
        ledger.record({"fluid": {"mass_kg": m, "energy_J": e}}, fluid_step_flows(r))
        reports.append((r, old_alpha, c))
    return grid, state, ledger, reports


def test_ledger_closes(run):
    _, _, ledger, _ = run
    for q in ("mass_kg", "energy_J"):
        c = ledger.closure(q)
        assert abs(c["change"]) > 1e3 * abs(c["error"])  # the balance is not trivially zero
        assert c["relative_error"] < 1e-6, (q, c)
    flows = ledger.summary()["flows"]
    assert flows["inflow"]["mass_kg"] > 0 and flows["outflow"]["mass_kg"] < 0 and flows["sources"]["energy_J"] < 0


def test_ledger_detects_a_missing_flow(run):
    _, _, ledger, _ = run
    broken = Ledger(stores=ledger.stores, initial=ledger.initial,
                    flows={k: v for k, v in ledger.flows.items() if k != "outflow"})
    assert broken.closure("mass_kg")["relative_error"] > 1e-3


def test_divergence_free_after_correction(run):
    grid, state, _, reports = run
    r, old_alpha, c = reports[-1]
    imbalance = volume_imbalance(grid, [state.fields[0].alpha], [old_alpha], [state.fields[0].vel_m_s],
                                 [c.S_mass_kg_m3s / WATER.rho_kg_m3], 0.05)
    through = 0.02 * grid.lengths_m[1] * grid.lengths_m[2]  # inlet volume flow scale [m^3/s]
    assert np.max(np.abs(imbalance)) < 1e-12 * through
    assert r.continuity_residual_m3_s < 1e-12 * through
