"""Lie and Strang splitting: order on linear operators, and a reacting plug-flow column against Cantera."""

import cantera as ct
import numpy as np
import pytest
from scipy.linalg import expm

from cdmelt.fullmodel.reacting.plug_flow import (
    ColumnSetup,
    cell_residence_times_s,
    chemistry_operator,
    filled_column,
    run_column,
    transport_operator,
)
from cdmelt.fullmodel.reacting.split import SPLITTING_ORDER, lie_step, split_step, strang_step
from cdmelt.toolkit.chemistry import mechanism_path
from cdmelt.toolkit.errors import ConfigError
from cdmelt.toolkit.gas_kinetics import ChemistrySettings

ATM = ct.one_atm
T_IN_K = 1300.0
# Syngas with a little O2 and CH4: O2 burns in ~1 ms, the shift and CH4 over the 0.5 s column.
X_IN = "CO:0.3, H2O:0.25, H2:0.1, CO2:0.05, O2:0.01, CH4:0.01, N2:0.28"
RESIDENCE_S = 0.5
CHEMISTRY = ChemistrySettings(rtol=1e-8, atol=1e-12)


def inlet_Y():
    solution = ct.Solution(str(mechanism_path()))
    solution.TPX = T_IN_K, ATM, X_IN
    return solution.Y.copy()


def column(n, scheme="upwind1"):
    return ColumnSetup(n, 1.0, RESIDENCE_S, ATM, inlet_Y(), T_IN_K, scheme, CHEMISTRY)


def exact_cell_averages(n):
    """Cantera's Lagrangian reactor averaged over each cell's residence-time interval (= mass average)."""
    solution = ct.Solution(str(mechanism_path()))
    solution.TPY = T_IN_K, ATM, inlet_Y()
    reactor = ct.IdealGasConstPressureReactor(solution, clone=False)
    network = ct.ReactorNet([reactor])
    network.rtol, network.atol = 1e-10, 1e-20
    t_cell = RESIDENCE_S / n
    averages = []
    for i in range(n):
        if i == 0:
            times = np.concatenate([[0.0], np.geomspace(1e-7, t_cell, 400)])
        else:
            times = np.linspace(i * t_cell, (i + 1) * t_cell, 401)
        Y = []
        for t in times:
            if t > 0.0:
                network.advance(t)
            Y.append(reactor.phase.Y.copy())
        averages.append(np.trapezoid(np.array(Y), times, axis=0) / t_cell)
    return np.array(averages)


def test_lie_and_strang_orders_on_non_commuting_linear_operators():
    rng = np.random.default_rng(0)
    A, B = -np.abs(rng.normal(size=(4, 4))), rng.normal(size=(4, 4))
    y0, t_end = rng.normal(size=4), 1.0
    exact = expm((A + B) * t_end) @ y0

    def error(step, n):
        y = y0.copy()
        for _ in range(n):
            y = step(y, t_end / n, lambda s, dt: expm(A * dt) @ s, lambda s, dt: expm(B * dt) @ s)
        return np.max(np.abs(y - exact))

    for name, step in (("lie", lie_step), ("strang", strang_step)):
        errors = [error(step, n) for n in (16, 32, 64)]
        orders = np.log2(np.array(errors[:-1]) / np.array(errors[1:]))
        assert np.all(np.abs(orders - SPLITTING_ORDER[name]) < 0.1), (name, orders)


def test_column_splitting_error_order_by_halving_the_step():
    """Upwind-1 column, 10 cells, t = 0.25 s, Courant 0.5 down to 0.0625: successive differences.

    Transport is linear (no limiter) and SSP-RK2 in time, chemistry at rtol 1e-8, so the
    differences are the splitting's: Lie ~1 (measured 1.15-1.3), Strang ~2 (2.4-2.5).
    """
    setup = column(10)
    t_cell = RESIDENCE_S / setup.n_cells
    result = {}
    for splitting in ("lie", "strang"):
        states = [run_column(setup, splitting, courant * t_cell, 0.5 * RESIDENCE_S)
                  for courant in (0.5, 0.25, 0.125, 0.0625)]
        q = [np.c_[s.Y, s.T_K / 1000.0] for s in states]
        diffs = np.array([np.max(np.abs(q[i] - q[i + 1])) for i in range(3)])
        result[splitting] = (diffs, np.log2(diffs[:-1] / diffs[1:]))
    lie_orders, strang_orders = result["lie"][1], result["strang"][1]
    assert np.all((lie_orders > 0.9) & (lie_orders < 1.5)), result
    assert np.all((strang_orders > 1.8) & (strang_orders < 2.8)), result
    assert np.all(result["strang"][0] < result["lie"][0]), result


def test_column_steady_state_follows_cantera_plug_flow():
    """Strang, t = 2 residence times: cell values against Cantera's cell averages converge with the grid.

    Upwind-1 at order ~1 (measured 2.3e-3, 1.2e-3, 6.9e-4 at 10, 20, 40 cells); MUSCL-minmod upwind-2
    at 20 cells 1.0e-3 (its shared limiter clips at each species' extremum and at the inlet kink).
    """
    errors = []
    for n in (10, 20, 40):
        state = run_column(column(n), "strang", 0.5 * RESIDENCE_S / n, 2.0 * RESIDENCE_S)
        assert state.Y.min() >= 0.0 and np.all(np.abs(state.Y.sum(axis=1) - 1.0) < 1e-12)
        errors.append(np.max(np.abs(state.Y - exact_cell_averages(n))))
    orders = np.log2(np.array(errors[:-1]) / np.array(errors[1:]))
    assert np.all(orders > 0.75) and errors[-1] < 1e-3, (errors, orders)
    state = run_column(column(20, "upwind2"), "strang", 0.5 * RESIDENCE_S / 20, 2.0 * RESIDENCE_S)
    assert np.max(np.abs(state.Y - exact_cell_averages(20))) < 1.5e-3


def test_column_enthalpy_is_carried_unchanged_by_chemistry():
    setup = column(5)
    state = filled_column(setup)
    after = chemistry_operator(setup)(state, 0.01)
    assert np.array_equal(after.h_J_kg, state.h_J_kg) and np.all(after.T_K > state.T_K)
    assert np.allclose(cell_residence_times_s(setup), [0.05, 0.15, 0.25, 0.35, 0.45])


def test_bad_column_input_is_refused():
    setup = column(5)
    with pytest.raises(ConfigError, match="scheme = 'central'"):
        run_column(setup._replace(scheme="central"), "lie", 0.01, 0.1)
    with pytest.raises(ConfigError, match="splitting = 'yoshida'"):
        run_column(setup, "yoshida", 0.01, 0.1)
    with pytest.raises(ConfigError, match="splitting step dt = 0"):
        split_step("lie", filled_column(setup), 0.0, lambda s, dt: s, lambda s, dt: s)
    with pytest.raises(ConfigError, match="must be a whole number"):
        run_column(setup, "lie", 0.03, 0.1)
    with pytest.raises(ConfigError, match="Courant number"):
        transport_operator(setup)(filled_column(setup), 0.1)
    with pytest.raises(ConfigError, match="column Y_in sums to 0.5, must be 1"):
        run_column(setup._replace(Y_in=0.5 * inlet_Y()), "lie", 0.01, 0.1)
    with pytest.raises(ConfigError, match=r"column T_in_K = 100.0 K"):
        run_column(setup._replace(T_in_K=100.0), "lie", 0.01, 0.1)
