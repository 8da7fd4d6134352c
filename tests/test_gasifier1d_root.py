"""The cell temperature root of the 1D gasifier (reduced.gasifier1d.cell.secant_root) and the kinetics
tolerances (reduced.gasifier1d.gas.BATCH_TOLERANCES)."""

import cantera as ct
import numpy as np
import pytest
from scipy.optimize import brentq

from cdmelt.reduced.gasifier1d import GasifierParams, Shaft
from cdmelt.reduced.gasifier1d import cell as cellmod
from cdmelt.reduced.gasifier1d import gas as gasmod


def _counted(f):
    calls = []

    def g(T):
        calls.append(T)
        return f(T)
    return g, calls


def test_secant_root_meets_brent_and_ends_on_its_root():
    """f(T) = 2e5 / T - 0.1 T falls with T (f' = -2e5/T^2 - 0.1) and has its root at sqrt(2e6) = 1414.2136 K:
    from 1300 K with the slope guess -1 the secant meets it to the tolerance within 8 evaluations, the last
    evaluation is at the returned root (its cohorts' states are the step's), and the slope returned is f'
    there to 1e-6."""
    f, calls = _counted(lambda T: 2e5 / T - 0.1 * T)
    T, slope = cellmod.secant_root(f, 1300.0, -1.0)
    root = np.sqrt(2e6)
    assert abs(T - root) <= cellmod.ROOT_XTOL_K + cellmod.ROOT_RTOL * root
    assert abs(T - brentq(lambda x: 2e5 / x - 0.1 * x, 1000.0, 2000.0, xtol=1e-12)) < 1e-9
    assert calls[-1] == T and len(calls) <= 8
    assert slope == pytest.approx(-2e5 / root ** 2 - 0.1, rel=1e-4)    # the secant of the last two points


def test_secant_root_from_a_good_slope_takes_few_evaluations_and_gives_up_on_a_plateau():
    """With the exact slope of a linear f the first step lands on the root (two evaluations); a root
    farther than the longest step is walked to in steps of ROOT_MAX_STEP_K (the first root met); a function
    flat beside a cliff (tanh of width 1e-3 K, 200 K from the start) defeats the secant, which then says so
    (None) instead of returning a point that is not a root."""
    f, calls = _counted(lambda T: 3.0 * (1500.0 - T))
    T, _ = cellmod.secant_root(f, 1480.0, -3.0)
    assert T == pytest.approx(1500.0, abs=1e-9) and len(calls) == 2
    f, calls = _counted(lambda T: 3.0 * (1500.0 - T))
    T, _ = cellmod.secant_root(f, 1400.0, -3.0)
    assert T == pytest.approx(1500.0, abs=1e-9) and calls[1] == 1400.0 + cellmod.ROOT_MAX_STEP_K
    T, slope = cellmod.secant_root(lambda T: -np.tanh((T - 1600.0) / 1e-3), 1400.0, -1.0)
    assert T is None and slope is None


def test_shaft_steps_with_the_secant_root_as_with_bracket_and_brent():
    """Five steps of the reacting scene's start-up with the secant root against the bracket-and-Brent
    fall-back (forced by allowing the secant no evaluation): the gas temperatures of every cell agree to 1e-5 K
    and the outflow to 1e-9 relative (measured 2.3e-6 K and 3e-14: the roots differ by their tolerance,
    1e-9 K, which the cells above and the next steps carry on). The main-tuyere gas enters the bottom cell
    (main_tuyere_blast_height_m = 0): with the scene's 0.1 m the fifth step's cell 3 kinetics (react) sits where
    a 1e-10 difference of its inflow moves its outflow's mole fractions by 1e-3 (H2O, H2; CH4 runs out), which
    is the kinetics, not the root."""
    runs = []
    for max_evals in (cellmod.ROOT_MAX_EVALUATIONS, 0):
        old = cellmod.ROOT_MAX_EVALUATIONS
        cellmod.ROOT_MAX_EVALUATIONS = max_evals
        try:
            sh = Shaft(GasifierParams(main_tuyere_blast_height_m=0.0))
            for _ in range(5):
                sh.step()
        finally:
            cellmod.ROOT_MAX_EVALUATIONS = old
        runs.append(sh)
    a, b = runs
    np.testing.assert_allclose(a.gas.T_K, b.gas.T_K, rtol=0.0, atol=1e-5)
    np.testing.assert_allclose(a.gas.mass_flow_kg_s[-1], b.gas.mass_flow_kg_s[-1], rtol=1e-9, atol=1e-15)


def test_batch_tolerance_errs_below_a_micro_mass_fraction():
    """A cell's batch at the first BATCH_TOLERANCES against rtol 1e-12: a lean CO/H2/CH4 flame gas of the
    freeboard (1100 K, 0.1 s) and a rich one at the tuyeres (1500 K, 0.03 s) differ by at most 1e-6 in a mass
    fraction and 1e-3 K. (Measured on the scene's 40 cells: 1.9e-7 and 1.9e-4 K; rtol 1e-5 errs by 1.1e-4 and
    0.45 K, which this would catch.)"""
    g = gasmod.solution()
    for T, X, t in ((1100.0, "CO:0.2, H2:0.1, CH4:0.02, C6H6:0.002, O2:0.03, CO2:0.1, H2O:0.1, N2:0.448", 0.1),
                    (1500.0, "CO:0.3, H2:0.1, CO2:0.05, H2O:0.05, O2:0.05, N2:0.45", 0.03)):
        g.TPX = T, ct.one_atm, X
        h, Y0 = g.enthalpy_mass, g.Y.copy()
        Y = gasmod._batch(g, Y0, h, ct.one_atm, t)
        T_run = g.T
        g.HPY = h, ct.one_atm, Y0
        ref = ct.IdealGasConstPressureReactor(g, energy="on", clone=False)
        net = ct.ReactorNet([ref])
        net.rtol, net.atol = 1e-12, 1e-20
        net.advance(t)
        assert np.max(np.abs(Y - ref.phase.Y)) < 1e-6
        g.HPY = h, ct.one_atm, Y
        assert abs(g.T - ref.phase.T) < 1e-3
        assert abs(T_run - T) > 1.0            # the gas reacted (not a check of an idle batch)


@pytest.mark.parametrize("C6H6_kg_s", [0.0, 3e-314, 1e-12, 1e-4])
def test_limiter_burns_the_same_oxygen_with_or_without_a_trace_of_tar(C6H6_kg_s):
    """The CO-rich gas leaving a start-up cell (1361 K, 0.11 s; flows in kg/s from the first step of the
    scene) burns its O2 within 6e-5 s, fast enough for CVODE to overshoot into negative O2 where the gas holds
    no C6H6 (at rtol 1e-7). The limited batch, taken here whatever the trace of C6H6, must leave the O2 burnt
    as the plain batch of the gas with 1e-12 kg/s of C6H6 (which needs no limiter) does: CO2 within 1e-6
    relative, O2 gone. With the limiter's time resolution alone it switched the reactions off with 52 % of
    the O2 left. 1e-4 kg/s of C6H6 takes its own share of the O2 (CO2 within 1 %)."""
    F = np.array([5.5138091147286369e-03, 2.0605178441318192e-02, 3.4899502942712386e-02,
                  3.6781558068406359e-05, 9.7210209119399080e-02, 0.0, 0.0, 1.2962502866272091e-02])
    F[gasmod.SPECIES.index("C6H6")] = C6H6_kg_s
    h_J_kg, tau_s, p_Pa = -1076336.5087248206, 0.10949891650033164, 101325.0
    trace = F.copy()
    trace[gasmod.SPECIES.index("C6H6")] = 1e-12
    g = gasmod.solution()
    reference = gasmod._batch(g, trace / trace.sum(), h_J_kg, p_Pa, tau_s)
    assert reference.min() > -gasmod.NEGATIVE_ROUNDOFF          # no limiter needed for it
    Y = gasmod._limited_batch(g, F / F.sum(), h_J_kg, p_Pa, tau_s, 3)
    CO2, O2 = gasmod.SPECIES.index("CO2"), gasmod.SPECIES.index("O2")
    assert Y[CO2] == pytest.approx(reference[CO2], rel=1e-6 if C6H6_kg_s < 1e-6 else 1e-2)
    assert abs(Y[O2]) < 1e-9


def test_secant_root_held_at_a_bound_is_no_root_and_the_bracket_names_the_cell():
    """A residual that stays positive (T_mix always 10 K above T) has no root in [255, 5800] K: the walk reaches
    the upper bound and gives up instead of returning it as a root (the clamp made its step zero), and the
    caller's bracket then raises naming the cell."""
    from cdmelt.toolkit.errors import SolverDivergedError

    f, calls = _counted(lambda T: 10.0)
    assert cellmod.secant_root(f, 5790.0, -1.0) == (None, None)
    assert calls[-1] == 5800.0
    with pytest.raises(SolverDivergedError, match="cell 7"):
        cellmod._bracket(lambda T: 10.0, 5790.0, 7)
