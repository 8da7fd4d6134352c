"""A reacting plug flow in a 1D column of the fluid solver (ideal gas, Table 6.2 chemistry split around the step).

CO/H2/O2/H2O/N2 enters at 1300 K and 10 m/s; CO and H2 burn along the column (about 150 K of heating),
with no conduction or diffusion (k = 0). With upwind transport each cell at steady state is a steady,
adiabatic, constant-pressure stirred reactor fed by the cell upstream, so the column's exact discrete
steady state is a chain of stirred cells, computed here from Cantera's rates (`_cantera_cell_chain`);
that chain tends to Cantera's Lagrangian plug flow (an IdealGasConstPressureReactor marched in residence
time) at first order in the cell size.

- Splitting error: the column's steady state at dt, dt/2, dt/4 (Strang; Lie in a slow test) differs from
  step to step by a ratio of 2: first order in dt. Expected: the fluid step is backward Euler, and a split scheme's fixed point
  differs from the unsplit one by O(dt) (the commutator of transport and chemistry), for Strang as for Lie
  whenever the sub-steps are first order.
- The Richardson extrapolation to dt = 0 of the column's steady state (10 cells; 20 in a slow test) matches
  the Cantera cell chain (T within 0.1 K, each Y within 1e-5), the unextrapolated dt/4 state being ~2 K off.
- The chain converges to Cantera's plug flow at first order in the cell size (10..80 cells).
- The gas accelerates as it heats: mass flux uniform (to the steady tolerance), u_out / u_in = rho_in / rho_out of the
  reacting mixture (T and molar mass both change).
"""
import warnings

import numpy as np
import pytest
from scipy.optimize import fsolve

from cdmelt.fullmodel.fluids import Coupling, FlowState, FluidPhase, FluidSolver, PhaseInlet, SolverSettings
from cdmelt.fullmodel.fluids.gas import IdealGas
from cdmelt.fullmodel.grid import Grid, Patch
from cdmelt.fullmodel.reacting.gas_step import ReactingGasStep
from cdmelt.toolkit import chemistry
from cdmelt.toolkit.gasmix import SPECIES

ct = pytest.importorskip("cantera")

P_OP = 101325.0
FEED = {"CO": 0.03, "H2": 0.002, "O2": 0.05, "H2O": 0.05, "N2": 0.868}
T_IN_K, U_IN_M_S, LENGTH_M, SECTION_M = 1300.0, 10.0, 0.006, 0.01
DTS_S = (4e-5, 2e-5, 1e-5)
STEADY_TOL = 1e-9
"""A column is steady when no mass fraction changes by more than this in one step."""


def _column(n):
    gas = IdealGas(P_OP, FEED)
    phase = FluidPhase.gas("gas", mu_Pa_s=5e-5, k_W_mK=0.0, ideal_gas=gas)
    sym = {s: Patch("symmetry") for s in ("y-", "y+", "z-", "z+")}
    grid = Grid((n, 1, 1), (LENGTH_M, SECTION_M, SECTION_M),
                patches={"x-": Patch("inlet", velocity_m_s=U_IN_M_S, T_K=T_IN_K), "x+": Patch("outlet", T_K=T_IN_K),
                         **sym})
    inlets = {"gas": {"x-": PhaseInlet(velocity_m_s=U_IN_M_S, alpha=1.0, T_K=T_IN_K, mass_fractions=FEED)}}
    return grid, phase, FluidSolver(grid, SolverSettings(max_outer=300, tol=1e-10), inlets=inlets)


def steady_columns(n, dts, splitting="strang", max_steps=600):
    """The column's steady state at each dt in turn (each run starting from the last), as (dt, state, steps)."""
    grid, phase, solver = _column(n)
    state = FlowState.at_rest(grid, [phase], [1.0], T_IN_K)
    out = []
    for dt in dts:
        stepper = ReactingGasStep(solver, splitting, remember_substep=False)  # chemistry a function of the state
        for k in range(1, max_steps + 1):
            Y_old = state.fields[0].Y.copy()
            assert stepper.step(state, [Coupling.none(grid)], dt).fluid.converged
            if np.max(np.abs(state.fields[0].Y - Y_old)) < STEADY_TOL:
                break
        else:
            raise AssertionError(f"column of {n} cells not steady after {max_steps} steps of {dt} s")
        f = state.fields[0]
        out.append((dt, {"T": f.T_K[:, 0, 0].copy(), "Y": f.Y[:, :, 0, 0].copy(), "rho": f.rho_kg_m3[:, 0, 0].copy(),
                         "F": f.mass_flux_kg_s[0][:, 0, 0].copy(), "u": f.vel_m_s[0][:, 0, 0].copy()}, k))
    return grid, out


def _inlet_gas():
    g = chemistry.gas()
    g.TPY = T_IN_K, P_OP, FEED
    return g


def _cantera_cell_chain(n, cell_volume_m3, mdot_kg_s):
    """Steady adiabatic constant-pressure stirred cells in series, Cantera's rates: per cell
    mdot (Y_up - Y) + omega(T(h_in, Y), p, Y) W V = 0 (omega from ``net_production_rates``), solved for the
    species but CH4 and C6H6 (none in the feed, and no reaction makes them: they stay 0). Returns T (n,), Y (n, 8)."""
    g = _inlet_gas()
    h_in, Y_up, W = g.enthalpy_mass, g.Y.copy(), g.molecular_weights
    live = np.array([s not in ("CH4", "C6H6") for s in g.species_names])
    assert all(FEED.get(s, 0.0) == 0.0 for s, on in zip(g.species_names, live) if not on)

    def residual(Y_live):
        Y = np.zeros(g.n_species)
        Y[live] = Y_live
        g.set_unnormalized_mass_fractions(Y)
        g.HP = h_in, P_OP
        return ((Y_up - Y) + g.net_production_rates * W * cell_volume_m3 / mdot_kg_s)[live]

    T, Ys = np.empty(n), np.zeros((n, g.n_species))
    for i in range(n):
        Y = Y_up[live]
        for _ in range(2):  # a restart polishes fsolve's answer to round-off
            Y = fsolve(residual, Y, xtol=1e-13)
        assert np.max(np.abs(residual(Y))) < 1e-12
        T[i], Ys[i, live] = g.T, Y
        Y_up = Ys[i].copy()
    return T, Ys


def _cantera_plug_flow(times_s):
    """Cantera's Lagrangian plug flow: a constant-pressure reactor of the inlet gas at each residence time."""
    g = _inlet_gas()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DeprecationWarning)
        r = ct.IdealGasConstPressureReactor(g)
    net = ct.ReactorNet([r])
    net.rtol, net.atol = 1e-10, 1e-16
    T, Y = [], []
    for t in times_s:
        net.advance(t)
        T.append(r.T)
        Y.append(r.phase.Y.copy() if hasattr(r, "phase") else r.thermo.Y.copy())
    return np.array(T), np.array(Y)


@pytest.fixture(scope="module")
def column10():
    return steady_columns(10, DTS_S)


def _mdot_and_volume(grid):
    g = _inlet_gas()
    return g.density * U_IN_M_S * grid.face_area_m2(0), grid.cell_volume_m3


def _first_order_in_dt(runs):
    d = [np.max(np.abs(a["T"] - b["T"])) for (_, a, _), (_, b, _) in zip(runs, runs[1:])]
    dY = [np.max(np.abs(a["Y"] - b["Y"])) for (_, a, _), (_, b, _) in zip(runs, runs[1:])]
    order_T, order_Y = np.log2(d[0] / d[1]), np.log2(dY[0] / dY[1])
    assert d[1] > 0.5  # a real splitting error (K), not round-off
    assert 0.85 < order_T < 1.15 and 0.85 < order_Y < 1.15, (order_T, order_Y, d, dY)


def test_splitting_error_is_first_order_in_dt(column10):
    _first_order_in_dt(column10[1])


@pytest.mark.slow
def test_lie_splitting_error_is_first_order_in_dt():
    grid, runs = steady_columns(10, DTS_S, "lie")
    _first_order_in_dt(runs)
    mdot, V = _mdot_and_volume(grid)
    T_c, _ = _cantera_cell_chain(grid.shape[0], V, mdot)
    T0 = 2 * runs[2][1]["T"] - runs[1][1]["T"]
    assert np.max(np.abs(T0 - T_c)) < 0.1


def test_extrapolated_column_matches_cantera_cell_chain(column10):
    grid, runs = column10
    (_, s2, _), (_, s4, _) = runs[1], runs[2]
    T0, Y0 = 2 * s4["T"] - s2["T"], 2 * s4["Y"] - s2["Y"]  # Richardson, first order in dt
    mdot, V = _mdot_and_volume(grid)
    T_c, Y_c = _cantera_cell_chain(grid.shape[0], V, mdot)
    assert np.max(np.abs(s4["T"] - T_c)) > 1.0  # the dt/4 state itself is still a splitting error away
    assert np.max(np.abs(T0 - T_c)) < 0.1
    assert np.max(np.abs(Y0 - Y_c.T)) < 1e-5
    assert T_c[-1] - T_IN_K > 100.0 and Y_c[-1, SPECIES.index("CO")] < 0.5 * FEED["CO"]  # it burnt


def test_cell_chain_tends_to_cantera_plug_flow_at_first_order():
    grid, _, _ = _column(10)
    mdot, _ = _mdot_and_volume(grid)
    errors = []
    for n in (10, 20, 40, 80):
        V = LENGTH_M * SECTION_M ** 2 / n
        T_c, Y_c = _cantera_cell_chain(n, V, mdot)
        g = chemistry.gas()
        rho = np.empty(n)
        for i in range(n):
            g.TPY = T_c[i], P_OP, Y_c[i]
            rho[i] = g.density
        m = rho * V
        t_centre = (np.cumsum(m) - 0.5 * m) / mdot  # residence time to each cell centre [s]
        T_p, Y_p = _cantera_plug_flow(t_centre)
        errors.append((np.max(np.abs(T_c - T_p)), np.max(np.abs(Y_c - Y_p))))
    errors = np.array(errors)
    orders = np.log2(errors[:-1] / errors[1:])
    assert np.all((orders > 0.85) & (orders < 1.15)), (errors, orders)
    assert errors[-1, 0] < 2.0  # 80 cells: within 2 K of the plug flow


def test_gas_accelerates_as_the_reacting_mixture_heats(column10):
    _, runs = column10
    s = runs[-1][1]
    F, u, rho, T, Y = s["F"], s["u"], s["rho"], s["T"], s["Y"]
    # every section carries the same mass flux, to what the last step's unsteadiness leaves (F_i - F_0 is the
    # storage change sum (rho^n - rho) V / dt upstream of face i: Y changes < STEADY_TOL per step, so ~3e-8)
    np.testing.assert_allclose(F, F[0], rtol=1e-7, atol=0)
    g = _inlet_gas()
    rho_in = g.density
    assert u[-1] / u[0] == pytest.approx(rho_in / rho[-1], rel=1e-7)
    g.TPY = T[-1], P_OP, Y[:, -1]
    # the outlet density is the reacting mixture's, p_op M / (R T) of the gas as the fluid step left it; the
    # last chemistry half-step has since burnt a little more (rho of its (T, Y) 0.1 % lower: the next fluid
    # step pushes that expansion out)
    assert rho[-1] == pytest.approx(g.density, rel=2e-3) and rho[-1] != g.density
    assert u[-1] / u[0] > 1.08 and T[-1] - T_IN_K > 100.0


@pytest.mark.slow
def test_finer_column_matches_its_cell_chain():
    grid, runs = steady_columns(20, DTS_S)
    _first_order_in_dt(runs)
    (_, s2, _), (_, s4, _) = runs[1], runs[2]
    T0, Y0 = 2 * s4["T"] - s2["T"], 2 * s4["Y"] - s2["Y"]
    mdot, V = _mdot_and_volume(grid)
    T_c, Y_c = _cantera_cell_chain(grid.shape[0], V, mdot)
    assert np.max(np.abs(T0 - T_c)) < 0.1 and np.max(np.abs(Y0 - Y_c.T)) < 1e-5
