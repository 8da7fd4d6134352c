"""Backflow through an outlet (`grid.Patch.backflow`).

'total_pressure': fluid entering through the outlet comes from rest at the outlet
pressure, so on the face p_static = p_out - rho u^2 / 2 (Fluent's pressure-outlet
convention). Hand calculation for a frictionless column that an inlet sucks
empty at speed U (uniform flow, zero-gradient momentum at the outlet): the
outlet face's half cell balances the pressure force alone,
alpha A (p_cell - p_out) + rho/2 U^2 alpha A = 0, so p_cell = p_out - rho U^2 / 2;
with 'static' backflow p_cell = p_out. Where fluid leaves, the two agree exactly.
"""
import numpy as np
import pytest

from cdmelt.fullmodel.fluids import Coupling, FlowState, FluidPhase, FluidSolver
from cdmelt.fullmodel.fluids.solver import SolverSettings
from cdmelt.fullmodel.grid import Grid, Patch
from cdmelt.toolkit.errors import ConfigError

AIR = FluidPhase("air", rho_kg_m3=1.2, mu_Pa_s=1.8e-5, cp_J_kgK=1006.0, k_W_mK=0.026)
P_OUT_PA = 100.0
SIDES = {s: Patch("symmetry") for s in ("x-", "x+", "y-", "y+")}


def column(inlet_velocity_m_s: float, backflow: str, steps: int = 5) -> FlowState:
    grid = Grid((1, 1, 10), (0.05, 0.05, 0.5),
                patches={**SIDES, "z-": Patch("inlet", velocity_m_s=inlet_velocity_m_s, T_K=300.0),
                         "z+": Patch("outlet", T_K=300.0, p_Pa=P_OUT_PA, backflow=backflow)})
    state = FlowState.at_rest(grid, [AIR], [1.0], 300.0)
    solver = FluidSolver(grid, SolverSettings(tol=1e-12, max_outer=500))
    reports = [solver.step(state, [Coupling.none(grid)], 1.0) for _ in range(steps)]
    assert reports[-1].converged  # the start-up from rest takes a step or two
    return state


@pytest.mark.parametrize("backflow, p_expected_Pa", [("static", P_OUT_PA),
                                                     ("total_pressure", P_OUT_PA - 0.5 * 1.2 * 2.0 ** 2)])
def test_backflow_enters_at_the_static_or_the_total_pressure(backflow, p_expected_Pa):
    state = column(-2.0, backflow)            # the inlet draws 2 m/s out: the outlet lets it in
    assert np.allclose(state.fields[0].vel_m_s[2], -2.0, rtol=1e-12)
    assert np.allclose(state.p_Pa, p_expected_Pa, rtol=0, atol=1e-9)


def test_leaving_fluid_sees_the_same_outlet_either_way():
    a, b = column(2.0, "static"), column(2.0, "total_pressure")
    assert np.array_equal(a.p_Pa, b.p_Pa)
    assert all(np.array_equal(u, v) for u, v in zip(a.fields[0].vel_m_s, b.fields[0].vel_m_s))


@pytest.mark.parametrize("patch", [dict(kind="outlet", backflow="reservoir"), dict(kind="wall", backflow="total_pressure")])
def test_backflow_is_refused_by_name(patch):
    with pytest.raises(ConfigError, match="backflow"):
        Patch(**patch)
