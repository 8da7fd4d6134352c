"""Plug flow through a uniform fixed porous block reproduces the Ergun pressure gradient.

Hand calculation: with uniform alpha_f = eps, interstitial velocity U/eps and
particles at rest, the steady momentum balance of the fluid is
0 = -eps dp/dx - K U/eps, so -dp/dx = K U / eps^2; with the Ergun K
(alpha_p = 1 - eps, slip U/eps) this is exactly ergun_pressure_gradient_Pa_m.
Viscous and convective terms vanish for the uniform flow (symmetry sides).
"""
import numpy as np
import pytest

from cdmelt.fullmodel.fluids import Coupling, FlowState, FluidPhase, FluidSolver, SolverSettings
from cdmelt.fullmodel.grid import Grid, Patch
from cdmelt.toolkit.correlations import ergun_K, ergun_pressure_gradient_Pa_m

WATER = FluidPhase("water", rho_kg_m3=998.2, mu_Pa_s=1.0e-3, cp_J_kgK=4182.0, k_W_mK=0.6)
SYMMETRY = {s: Patch("symmetry") for s in ("y-", "y+", "z-", "z+")}


def _run(U_s, eps, d_p, axis_len=0.2, n=20):
    grid = Grid((n, 1, 1), (axis_len, 0.02, 0.02),
                patches={"x-": Patch("inlet", velocity_m_s=U_s / eps, T_K=300.0), "x+": Patch("outlet", p_Pa=0.0),
                         **SYMMETRY})
    K = ergun_K(1.0 - eps, eps, WATER.rho_kg_m3, WATER.mu_Pa_s, d_p, U_s / eps)
    coupling = Coupling.none(grid, alpha_s=1.0 - eps, K_kg_m3s=K)
    state = FlowState.at_rest(grid, [WATER], [eps], 300.0)
    solver = FluidSolver(grid, SolverSettings(tol=1e-11))
    for _ in range(2):  # the first step starts the flow; the second is steady (no transient term)
        report = solver.step(state, [coupling], 10.0)
        assert report.converged
    return grid, state


@pytest.mark.parametrize("U_s, eps, d_p", [(0.01, 0.4, 5e-3), (0.06, 0.45, 26.2e-3), (0.002, 0.36, 1e-3)])
def test_plug_flow_gives_ergun_gradient(U_s, eps, d_p):
    grid, state = _run(U_s, eps, d_p)
    slope = np.polyfit(grid.centers_m(0), state.p_Pa[:, 0, 0], 1)[0]
    expected = float(ergun_pressure_gradient_Pa_m(U_s, eps, d_p, WATER.rho_kg_m3, WATER.mu_Pa_s))
    assert -slope == pytest.approx(expected, rel=1e-6)
    # the outlet pressure sits half a cell beyond the last cell centre
    assert state.p_Pa[-1, 0, 0] == pytest.approx(expected * 0.5 * grid.h[0], rel=1e-6)
    np.testing.assert_allclose(state.fields[0].vel_m_s[0], U_s / eps, rtol=1e-12)
