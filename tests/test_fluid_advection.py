"""1D steady advection–diffusion of temperature with implicit exchange toward a particle temperature.

rho cp u dT/dx = k d2T/dx2 - H (T - T_p), T(0) = T_in, dT/dx(L) = 0 (outlet).
With theta = T - T_p the solution is theta = A e^(r1 x) + B e^(r2 x),
r = [rho cp u +- sqrt((rho cp u)^2 + 4 k H)] / (2 k), A, B from the two
boundary conditions. Upwind convection is first order: the measured order
must be 1 +- 0.2 and the error must fall below 1 % on the finest grid.
"""
import numpy as np

from cdmelt.fullmodel.fluids import Coupling, FlowState, FluidPhase, FluidSolver
from cdmelt.fullmodel.grid import Grid, Patch, T_REF_K

# unit properties (a non-dimensional test problem): Pe = rho cp u L / k = 5, H L^2 / k = 5
PHASE = FluidPhase("unit", rho_kg_m3=1.0, mu_Pa_s=1.0, cp_J_kgK=1.0, k_W_mK=0.2)
U, L, H_PF, T_IN, T_P = 1.0, 1.0, 1.0, T_REF_K + 10.0, T_REF_K


def _exact(x):
    a, k = PHASE.rho_kg_m3 * PHASE.cp_J_kgK * U, PHASE.k_W_mK
    r1, r2 = (a + np.sqrt(a * a + 4 * k * H_PF)) / (2 * k), (a - np.sqrt(a * a + 4 * k * H_PF)) / (2 * k)
    # A + B = theta0; A r1 e^(r1 L) + B r2 e^(r2 L) = 0
    theta0 = T_IN - T_P
    A = theta0 * r2 * np.exp(r2 * L) / (r2 * np.exp(r2 * L) - r1 * np.exp(r1 * L))
    return T_P + A * np.exp(r1 * x) + (theta0 - A) * np.exp(r2 * x)


def _error(n):
    grid = Grid((n, 1, 1), (L, 0.1, 0.1),
                patches={"x-": Patch("inlet", velocity_m_s=U, T_K=T_IN), "x+": Patch("outlet", T_K=T_P),
                         **{s: Patch("symmetry") for s in ("y-", "y+", "z-", "z+")}})
    state = FlowState.at_rest(grid, [PHASE], [1.0], T_P)
    coupling = Coupling.none(grid, H_pf_W_m3K=H_PF, T_p_K=T_P)
    FluidSolver(grid).step(state, [coupling], 1e9)
    T = state.temperature_K()[:, 0, 0]
    return np.max(np.abs(T - _exact(grid.centers_m(0)))) / (T_IN - T_P)


def test_advection_diffusion_first_order():
    ns = np.array([25, 50, 100, 200])
    errors = np.array([_error(n) for n in ns])
    order = np.polyfit(np.log(L / ns), np.log(errors), 1)[0]
    assert abs(order - 1.0) < 0.2, (errors, order)
    assert errors[-1] < 0.01
