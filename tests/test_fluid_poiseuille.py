"""Laminar plane channel (Poiseuille) between no-slip walls at z = 0 and z = H.

Pressure-driven (outlets at both ends), so the fully developed profile is
u(z) = G/(2 mu) z (H - z), G = dp/L. The staggered scheme with the wall half a
cell from the first velocity is second order: the measured order of the max
error (np.polyfit of log error against log h) must be 2 +- 0.2.
"""
import numpy as np

from cdmelt.fullmodel.fluids import Coupling, FlowState, FluidPhase, FluidSolver, SolverSettings
from cdmelt.fullmodel.grid import Grid, Patch

WATER = FluidPhase("water", rho_kg_m3=998.2, mu_Pa_s=1.0e-3, cp_J_kgK=4182.0, k_W_mK=0.6)
H, L, DP = 0.01, 0.04, 0.02


def _error(nz):
    grid = Grid((4, 1, nz), (L, H / nz, H),
                patches={"x-": Patch("outlet", p_Pa=DP), "x+": Patch("outlet", p_Pa=0.0),
                         "y-": Patch("symmetry"), "y+": Patch("symmetry")})
    state = FlowState.at_rest(grid, [WATER], [1.0], 300.0)
    solver = FluidSolver(grid, SolverSettings(max_outer=400, tol=1e-10))
    for _ in range(2):  # dt far above the viscous time rho H^2 / mu = 100 s: steady
        solver.step(state, [Coupling.none(grid)], 1e5)
    z = grid.centers_m(2)
    exact = DP / L / (2 * WATER.mu_Pa_s) * z * (H - z)
    u = state.fields[0].vel_m_s[0]
    assert np.allclose(u, u[2:3], rtol=1e-6, atol=0.0), "flow is not fully developed along x"
    return np.max(np.abs(u[2, 0, :] - exact)) / exact.max()


def test_poiseuille_second_order():
    ns = np.array([4, 8, 16])
    errors = np.array([_error(n) for n in ns])
    order = np.polyfit(np.log(H / ns), np.log(errors), 1)[0]
    assert abs(order - 2.0) < 0.2, (errors, order)
    assert errors[-1] < 5e-3
