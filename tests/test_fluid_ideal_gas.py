"""Variable-density (ideal-gas, low-Mach) primary phase.

- The mixture thermo (`fluids.gas.NasaThermo`) agrees with Cantera (`toolkit.gasmix`) and inverts h(T, Y).
- A gas heated along a channel by a cell heat source: at steady state the mass flux is the same at every
  section to round-off and the gas accelerates as T_out / T_in (rho = p_op M / (R T), M fixed).
- A closed box with one opening, heated uniformly: the mass that leaves is what the ideal-gas law says,
  sum (rho0 - rho1) V, with rho1 = p_op M / (R T1) of the final temperatures.
- A density ratio of 6 across one cell face (all the heat in one cell; a cold gas displacing a hot one):
  every step converges, no NaN, the mass ledger closes.
- Bad input refused by name.
"""
import numpy as np
import pytest

from cdmelt.fullmodel.fluids import (
    Coupling,
    FlowState,
    FluidPhase,
    FluidSolver,
    SolverSettings,
)
from cdmelt.fullmodel.fluids.gas import AIR, IdealGas, R_J_molK, nasa_thermo, uniform_Y
from cdmelt.fullmodel.fluids.solver import phase_inventory
from cdmelt.fullmodel.grid import Grid, Patch
from cdmelt.toolkit.errors import ConfigError, ModelRangeError
from cdmelt.toolkit.gasmix import SPECIES, mixture_properties

P_OP = 101325.0
GAS = IdealGas(P_OP)
AIR_PHASE = FluidPhase.gas("air", mu_Pa_s=1.8e-5, k_W_mK=0.03, ideal_gas=GAS)
SYM = {s: Patch("symmetry") for s in ("y-", "y+", "z-", "z+")}


def _molar_mass(Y):
    return 1.0 / np.sum(Y / nasa_thermo().molar_mass_kg_mol)


def test_thermo_matches_cantera():
    Y = {"CO2": 0.2, "H2O": 0.1, "N2": 0.5, "CO": 0.1, "H2": 0.02, "CH4": 0.03, "C6H6": 0.02, "O2": 0.03}
    Yv = np.array([Y[s] for s in SPECIES])[:, None]
    th = nasa_thermo()
    gas = IdealGas(P_OP, Y)
    for T in (300.0, 999.0, 1001.0, 1800.0, 3000.0):
        ref = mixture_properties(T, P_OP, Y)
        Tv = np.array([T])
        h = th.enthalpy_J_kg(Tv, Yv)[0]
        assert h == pytest.approx(ref.enthalpy_J_kg, rel=1e-12)
        assert th.cp_J_kgK(Tv, Yv)[0] == pytest.approx(ref.state.cp_J_kgK, rel=1e-12)
        assert gas.density_kg_m3(Tv, Yv)[0] == pytest.approx(ref.state.density_kg_m3, rel=1e-12)
        assert th.temperature_K(np.array([h]), Yv, np.array([600.0]))[0] == pytest.approx(T, rel=1e-12)


def test_temperature_from_enthalpy_converges_from_any_guess_in_range():
    # a cold cell whose enthalpy is that of a hot gas (a strong source, hot gas swept in by a long step): plain
    # Newton from 200-300 K overshoots past 6000 K, where the extrapolated polynomials have c_p < 0, and stalls
    # at its clip (12000 K) for ~1 in 10 of these mixtures
    th = nasa_thermo()
    rng = np.random.default_rng(1)
    Y = rng.dirichlet(np.full(len(SPECIES), 0.3), 4000).T
    T = rng.uniform(200.0, 6000.0, 4000)
    h = th.enthalpy_J_kg(T, Y)
    for guess in (200.0, 300.0, 1000.0, 6000.0):
        np.testing.assert_allclose(th.temperature_K(h, Y, np.full(T.shape, guess)), T, rtol=1e-12)
    ends = np.array([200.0, 6000.0])
    Y2 = Y[:, :2]
    assert np.array_equal(th.temperature_K(th.enthalpy_J_kg(ends, Y2), Y2, np.array([3000.0, 300.0])), ends)
    above = th.enthalpy_J_kg(ends, Y2) + np.array([0.0, 1e5])  # 100 kJ/kg more than at 6000 K
    with pytest.raises(ModelRangeError, match=r"gas temperature 60\d\d(\.\d+)? K at cell \(1,\) is outside"):
        th.temperature_K(above, Y2, np.array([300.0, 300.0]))


def _channel(n, heated_cells, T_in=300.0, T_out_target=1800.0, u_in=0.5, k=0.0):
    phase = FluidPhase.gas("air", mu_Pa_s=1.8e-5, k_W_mK=k, ideal_gas=GAS)
    grid = Grid((n, 1, 1), (1.0, 0.1, 0.1), patches={"x-": Patch("inlet", velocity_m_s=u_in, T_K=T_in),
                                                     "x+": Patch("outlet", T_K=T_in), **SYM})
    Y = uniform_Y(GAS.Y, (1,))
    rho_in = float(GAS.density_kg_m3(np.array([T_in]), Y)[0])
    mdot = rho_in * u_in * grid.face_area_m2(0)
    Q_W = mdot * float(phase.enthalpy_J_kg(T_out_target) - phase.enthalpy_J_kg(T_in))
    heat = np.zeros(grid.shape)
    if heat[heated_cells].size:
        heat[heated_cells] = Q_W / (grid.cell_volume_m3 * heat[heated_cells].size)
    return grid, phase, mdot, Coupling.none(grid, S_heat_W_m3=heat)


def _run_to_steady(grid, phase, coupling, T0, dt, steps, tol=1e-10):
    state = FlowState.at_rest(grid, [phase], [1.0], T0)
    solver = FluidSolver(grid, SolverSettings(max_outer=300, tol=tol))
    reports = [solver.step(state, [coupling], dt) for _ in range(steps)]
    return state, reports


def test_heated_channel_keeps_mass_flux_and_accelerates():
    grid, phase, mdot, c = _channel(20, np.s_[:, :, :])
    state, reports = _run_to_steady(grid, phase, c, 300.0, 0.2, 40)
    assert all(r.converged for r in reports)
    F = state.fields[0].mass_flux_kg_s[0][:, 0, 0]
    np.testing.assert_allclose(F, mdot, rtol=1e-14, atol=0)  # every section, inlet to outlet
    T = state.fields[0].T_K[:, 0, 0]
    u = state.fields[0].vel_m_s[0][:, 0, 0]
    assert T[-1] == pytest.approx(1800.0, rel=1e-12)  # all the heat reached the gas
    assert u[-1] / u[0] == pytest.approx(T[-1] / 300.0, rel=1e-12)  # u_out / u_in = rho_in / rho_out
    # in between too: the velocity at each outflow face follows its cell's temperature
    np.testing.assert_allclose(u[1:] / u[0], T / 300.0, rtol=1e-12)
    assert np.all(np.diff(T) > 0)


def test_closed_box_pushes_out_the_ideal_gas_mass():
    grid = Grid((4, 3, 1), (0.4, 0.3, 0.1), patches={"x+": Patch("outlet", T_K=300.0), "z-": Patch("symmetry"),
                                                     "z+": Patch("symmetry")})
    alpha_s = np.zeros(grid.shape)
    alpha_s[1:3, 1, 0] = 0.4  # a fixed packing in the middle: the gas fraction is not uniform
    c = Coupling.none(grid, alpha_s=alpha_s, S_heat_W_m3=1.0e5)
    state = FlowState.at_rest(grid, [AIR_PHASE], [1.0 - alpha_s], 300.0)
    solver = FluidSolver(grid, SolverSettings(max_outer=300, tol=1e-12))
    m0, _ = phase_inventory(grid, state, 0)
    out = defect = 0.0
    for _ in range(10):
        r = solver.step(state, [c], 0.5)
        assert r.converged
        out += r.mass_out_kg - r.mass_in_kg
        defect += r.mass_defect_kg
    T1 = state.fields[0].T_K
    assert T1.min() > 900.0  # heated well beyond a small change
    M = _molar_mass(GAS.Y)
    rho0 = P_OP * M / (R_J_molK * 300.0)
    rho1 = P_OP * M / (R_J_molK * T1)
    expected = float(np.sum((1.0 - alpha_s) * (rho0 - rho1))) * grid.cell_volume_m3
    assert out == pytest.approx(expected, rel=1e-13)  # measured 7e-15 at tol 1e-12 (8e-12 at tol 1e-9)
    assert abs(defect) < 1e-13 * expected
    assert out / m0 > 0.6  # most of the gas left


@pytest.mark.parametrize("case", ["one_hot_cell", "cold_displaces_hot"])
def test_density_ratio_six_across_a_face_is_stable(case):
    if case == "one_hot_cell":
        grid, phase, _, c = _channel(12, np.s_[4, :, :], k=0.03)
        T0 = 300.0
    else:
        grid, phase, _, c = _channel(12, np.s_[0:0, :, :], k=0.03)
        T0 = 1800.0  # the channel starts hot: the entering front has rho ratio 6 across it
    state = FlowState.at_rest(grid, [phase], [1.0], T0)
    solver = FluidSolver(grid, SolverSettings(max_outer=300, tol=1e-10))
    m_prev, _ = phase_inventory(grid, state, 0)
    ratios = []
    for _ in range(30):
        r = solver.step(state, [c], 0.1)
        assert r.converged
        m, _ = phase_inventory(grid, state, 0)
        assert m - m_prev == pytest.approx(r.mass_in_kg - r.mass_out_kg + r.mass_defect_kg, rel=1e-12, abs=1e-16)
        m_prev = m
        rho = state.fields[0].rho_kg_m3[:, 0, 0]
        assert np.all(np.isfinite(rho)) and np.all(np.isfinite(state.fields[0].vel_m_s[0]))
        ratios.append(float(np.max(rho[:-1] / rho[1:])))
    if case == "one_hot_cell":
        assert max(ratios) > 5.9  # the ratio across the hot cell's inflow face really was near 6
    else:  # the inlet face had the ratio 6; the front, smeared by upwinding, swept the channel cold
        T = state.fields[0].T_K[:, 0, 0]
        assert np.all(T[:6] < 301.0) and np.all(np.diff(T) >= 0) and T[-1] < 400.0


def test_bad_input_refused_by_name():
    with pytest.raises(ConfigError, match="p_op_Pa = 0.0"):
        IdealGas(0.0)
    with pytest.raises(ConfigError, match="p_op_Pa = -1"):
        IdealGas(-1.0)
    with pytest.raises(ConfigError, match=r"IdealGas composition.*'Ar'"):
        IdealGas(P_OP, {"Ar": 1.0})
    with pytest.raises(ConfigError, match="IdealGas composition.*sum to 0.9"):
        IdealGas(P_OP, {"N2": 0.9})
    assert IdealGas(P_OP, {"N2": 1.0 - 1e-7}).Y.sum() == 1.0  # inside gasmix's tolerance: normalised

    class TwoSpecies:
        species = ("N2", "O2")

    with pytest.raises(ConfigError, match=r"mixture_thermo species = \('N2', 'O2'\); must be \('H2O'"):
        IdealGas(P_OP, mixture_thermo=TwoSpecies())
    closed = Grid((2, 1, 1), (0.2, 0.1, 0.1))
    with pytest.raises(ConfigError, match="without an outlet.*need at least one 'outlet'"):
        FluidSolver(closed).step(FlowState.at_rest(closed, [AIR_PHASE], [1.0], 300.0), [Coupling.none(closed)], 0.1)
    water = FluidPhase("water", rho_kg_m3=998.2, mu_Pa_s=1e-3, cp_J_kgK=4182.0, k_W_mK=0.6)
    open_ = Grid((2, 1, 1), (0.2, 0.1, 0.1), patches={"x+": Patch("outlet")})
    with pytest.raises(ConfigError, match=r"ideal-gas phases at indices \[1\]; an ideal gas must be phase 0"):
        FluidSolver(open_).step(FlowState.at_rest(open_, [water, AIR_PHASE], [0.5, 0.5], 300.0),
                                [Coupling.none(open_), Coupling.none(open_)], 0.1)
    assert AIR == {"N2": 0.767, "O2": 0.233}
