"""Flow through a fixed bed of DEM particles, coupled through build_coupling, gives Ergun.

Particles of d = 5 mm sit frozen on a simple cubic lattice of spacing s = 1.1 d
filling a 1D column (symmetry sides), so the solid fraction is
pi d^3 / (6 s^3) = 0.3934 (voidage 0.6066 <= 0.8: Gidaspow's Ergun branch).
Hand calculation (as in test_fluid_ergun): for uniform alpha_f = eps the steady
fluid momentum is 0 = -eps dp/dx - K u with u = U / eps, and the particles'
share c = K V_p / alpha_s deposits back to K = sum c / V_cell, so
-dp/dx = K U / eps^2 = ergun_pressure_gradient_Pa_m(U, eps, d). Here the
whole chain runs: kernel -> alpha_s -> fluid -> sampled velocity and alpha_f ->
Gidaspow c per particle -> K per cell -> pressure.
"""
import math

import numpy as np
import pytest

from cdmelt.fullmodel.coupling import CellSources, ParticleExchange, build_coupling, fluid_at_particles, make_kernel
from cdmelt.fullmodel.dem import Particles
from cdmelt.fullmodel.fluids import FlowState, FluidPhase, FluidSolver, SolverSettings
from cdmelt.fullmodel.grid import Grid, Patch
from cdmelt.toolkit.correlations import ergun_pressure_gradient_Pa_m

# thesis Table 4.1 water
WATER = FluidPhase("water", rho_kg_m3=995.67, mu_Pa_s=800.82e-6, cp_J_kgK=4180.0, k_W_mK=0.62)
D, S = 0.005, 0.0055
SYMMETRY = {s: Patch("symmetry") for s in ("y-", "y+", "z-", "z+")}


def _bed(n_cells, per_cell, cross):
    """Column of n_cells cells along x, each `per_cell` lattice layers long, `cross` x `cross` particles wide."""
    L, W = n_cells * per_cell * S, cross * S
    p = Particles()
    ijk = np.stack(np.meshgrid(np.arange(n_cells * per_cell), np.arange(cross), np.arange(cross), indexing="ij"),
                   axis=-1).reshape(-1, 3)
    p.add((ijk + 0.5) * S, D, 920.0, 0)
    return p, L, W


@pytest.mark.parametrize("kernel", ["cell", "gaussian"])
@pytest.mark.parametrize("U_interstitial", [0.002, 0.05])
def test_fixed_lattice_bed_gives_the_ergun_gradient(kernel, U_interstitial):
    n = 20
    p, L, W = _bed(n, 2, 4)
    g = Grid((n, 1, 1), (L, W, W), patches={"x-": Patch("inlet", velocity_m_s=U_interstitial, T_K=299.15),
                                            "x+": Patch("outlet", p_Pa=0.0), **SYMMETRY})
    k = make_kernel(g, kernel, 6.0, particle_diameter_m=D)
    ex = ParticleExchange("gidaspow")
    src = CellSources(g)
    state = FlowState.at_rest(g, [WATER], [1.0], 299.15)
    zero = np.zeros(len(p))
    state.fields[0].alpha = 1.0 - build_coupling(k, p, zero, zero, src, 1.0).alpha_s
    solver = FluidSolver(g, SolverSettings(tol=1e-11))
    for _ in range(4):  # Picard on the slip: K from the last step's flow; steady from the third step
        fa = fluid_at_particles(k, p.x, state)
        c = ex.drag_coefficient_kg_s(p, fa)
        coupling = build_coupling(k, p, c, zero, src, 10.0)
        assert solver.step(state, [coupling], 10.0).converged

    eps_lattice = 1 - math.pi * D**3 / (6 * S**3)
    assert eps_lattice == pytest.approx(0.6066, abs=1e-4)
    # the Gaussian (sigma = dx / sqrt(12) = 0.46 cells, cut at 3 sigma) makes alpha_f differ in the two end
    # cells; K of a cell collects particles up to 1.4 cells away, which sample velocities 1.4 cells further
    interior = slice(5, n - 5)
    eps = state.fields[0].alpha[interior, 0, 0]
    np.testing.assert_allclose(eps, eps_lattice, rtol=1e-9)
    U = state.fields[0].mass_flux_kg_s[0][interior, 0, 0] / (WATER.rho_kg_m3 * W * W)   # superficial
    np.testing.assert_allclose(U, U[0], rtol=1e-9)
    x = g.centers_m(0)[interior]
    slope = np.polyfit(x, state.p_Pa[interior, 0, 0], 1)[0]
    expected = float(ergun_pressure_gradient_Pa_m(U[0], eps_lattice, D, WATER.rho_kg_m3, WATER.mu_Pa_s))
    assert -slope == pytest.approx(expected, rel=1e-6)   # in fact exact to the solver tolerance

    # equal and opposite: the drag on the particles sum_i c_i (u_f,i - v_i) is what the fluid
    # loses, sum_cells K V (u_cell - v_p) with u at the cell centres the particles sample
    fa = fluid_at_particles(k, p.x, state)
    c = ex.drag_coefficient_kg_s(p, fa)
    coupling = build_coupling(k, p, c, zero, src, 10.0)
    on_particles = (c[:, None] * (fa.u_m_s - p.v)).sum(axis=0)
    u_cell = state.cell_velocity_m_s()
    on_fluid = [float((coupling.K_kg_m3s * (coupling.v_p_m_s[a] - u_cell[a])).sum()) * g.cell_volume_m3
                for a in range(3)]
    np.testing.assert_allclose(on_particles, -np.array(on_fluid), rtol=1e-12, atol=1e-18)
    # and in each interior cell it balances the pressure force: K V u = -dp/dx eps V with u = U / eps
    drag_per_cell = coupling.K_kg_m3s[interior, 0, 0] * g.cell_volume_m3 * U[0] / eps_lattice
    np.testing.assert_allclose(drag_per_cell, expected * eps_lattice * g.cell_volume_m3, rtol=1e-6)
