"""A fluid step that does not converge is taken in halves (`SolverSettings.max_halvings`).

Water through a box with a porous, heat-absorbing solid fraction: from rest, a
0.4 s step needs 57 SIMPLE iterations to 1e-9 and a 0.2 s step 46-49, so with
at most 50 the whole step fails and its two halves converge. The halved step
must be exactly the two half steps taken by hand: the same fields (bitwise),
its flows their sums, its exchange temperature their mean, one step on the clock.
"""
import dataclasses

import numpy as np
import pytest

from cdmelt.fullmodel.fluids import Coupling, FlowState, FluidPhase, FluidSolver
from cdmelt.fullmodel.fluids.solver import PhaseFlows, SolverSettings
from cdmelt.fullmodel.grid import Grid, Patch
from cdmelt.toolkit.errors import ConfigError

WATER = FluidPhase("water", rho_kg_m3=998.2, mu_Pa_s=1.0e-3, cp_J_kgK=4182.0, k_W_mK=0.6)
DT_S = 0.4
SETTINGS = SolverSettings(max_outer=50, tol=1e-9)


def case():
    grid = Grid((8, 4, 5), (0.1, 0.05, 0.06),
                patches={"x-": Patch("inlet", velocity_m_s=0.2, T_K=303.15), "x+": Patch("outlet", T_K=300.0)})
    x, _, z = np.meshgrid(*(grid.centers_m(a) for a in range(3)), indexing="ij")
    alpha_s = 0.3 + 0.1 * np.sin(40 * x) * np.cos(30 * z)
    coupling = Coupling.none(grid, alpha_s=alpha_s, K_kg_m3s=2e3 * alpha_s, H_pf_W_m3K=5e4 * alpha_s, T_p_K=273.15)
    return grid, FlowState.at_rest(grid, [WATER], [1.0 - alpha_s], 299.15), coupling


@pytest.fixture(scope="module")
def halved_and_by_hand():
    grid, state, c = case()
    report = FluidSolver(grid, dataclasses.replace(SETTINGS, max_halvings=2)).step(state, [c], DT_S)
    _, ref, _ = case()
    solver = FluidSolver(grid, SETTINGS)
    halves = [solver.step(ref, [c], DT_S / 2) for _ in range(2)]
    return report, state, halves, ref


def test_the_whole_step_fails_and_its_halves_converge(halved_and_by_hand):
    grid, state, c = case()
    whole = FluidSolver(grid, SETTINGS).step(state, [c], DT_S)
    assert not whole.converged and whole.sub_steps == 1
    report, _, halves, _ = halved_and_by_hand
    assert report.converged and report.sub_steps == 2
    assert all(h.converged for h in halves)
    # the abandoned attempt's iterations are counted
    assert report.outer_iterations == SETTINGS.max_outer + sum(h.outer_iterations for h in halves)


def test_the_halved_step_is_the_two_half_steps(halved_and_by_hand):
    report, state, halves, ref = halved_and_by_hand
    assert state.time_s == DT_S and state.step == 1
    f, g = state.fields[0], ref.fields[0]
    assert np.array_equal(state.p_Pa, ref.p_Pa) and np.array_equal(f.h_J_kg, g.h_J_kg)
    assert all(np.array_equal(u, v) for u, v in zip(f.vel_m_s, g.vel_m_s))
    for key in ("mass_in_kg", "mass_out_kg", "energy_in_J", "energy_out_J", "energy_source_J"):
        assert getattr(report, key) == sum(getattr(h, key) for h in halves), key
    for key in PhaseFlows.__dataclass_fields__:
        assert getattr(report.phases["water"], key) == sum(getattr(h.phases["water"], key) for h in halves)
    assert report.energy_source_J < 0  # the solid takes heat: the sum is not trivially zero


def test_the_exchange_temperature_is_the_halves_mean(halved_and_by_hand):
    report, _, halves, ref = halved_and_by_hand
    mean = 0.5 * (halves[0].mean_temperature_K[0] + halves[1].mean_temperature_K[0])
    assert np.array_equal(report.mean_temperature_K[0], mean)
    assert np.array_equal(halves[1].mean_temperature_K[0], ref.temperature_K(0))
    # the heat the implicit exchange took is H (T_p - T) at that mean, not at the end temperature
    grid, _, c = case()
    heat_J = float(np.sum(np.where(grid.fluid, c.H_pf_W_m3K * (c.T_p_K - mean), 0.0))) * grid.cell_volume_m3 * DT_S
    assert heat_J == pytest.approx(report.energy_source_J, rel=1e-12)
    at_end_J = float(np.sum(np.where(grid.fluid, c.H_pf_W_m3K * (c.T_p_K - ref.temperature_K(0)), 0.0)))
    assert abs(at_end_J * grid.cell_volume_m3 * DT_S / heat_J - 1.0) > 1e-4


@pytest.mark.parametrize("value", [-1, 9])
def test_max_halvings_out_of_range_is_refused_by_name(value):
    with pytest.raises(ConfigError, match="max_halvings"):
        SolverSettings(max_halvings=value)
