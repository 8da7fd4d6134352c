"""Liquid in a fixed bed at its limits: a front entering a dry bed, a pool filling the void, mu(T) of the melt.

Properties: air and liquid wax from thesis Table 5.1 (toolkit.materials; the wax viscosity is the
Table 5.1 law mu = 0.001 exp(-4.25 + 1790/T) through `viscosity_law='wax_liquid'`), glass beads of
28 mm (Table 5.3 parcels) at a solid fraction of 0.4. The liquid–solid drag is Gidaspow (thesis
Eq. 47–50) evaluated by the solver on the faces (`particle_drag`); the gas–solid K is Gidaspow on the
cells, as the DEM coupling gives it.
"""
import numpy as np
import pytest
from scipy.optimize import brentq

from cdmelt.fullmodel.fluids import Coupling, FlowState, FluidPhase, FluidSolver, SolverSettings
from cdmelt.fullmodel.fluids.interphase import ALPHA_Q_MIN, PhasePair, gas_liquid_drag, gas_liquid_heat
from cdmelt.fullmodel.fluids.particle_drag import particle_K_faces
from cdmelt.fullmodel.fluids.solver import phase_inventory
from cdmelt.fullmodel.fluids.state import PhaseInlet
from cdmelt.fullmodel.fluids.viscosity import Laminar
from cdmelt.fullmodel.grid import Grid, Patch
from cdmelt.toolkit.correlations import gidaspow_K
from cdmelt.toolkit.errors import ConfigError, SolverDivergedError
from cdmelt.toolkit.materials import fluid

_air = fluid("air_table_5_1")
AIR = FluidPhase("air", _air.density_kg_m3, _air.viscosity_Pa_s, _air.cp_J_kgK, _air.conductivity_W_mK)
WAX = FluidPhase("wax", 770.0, 2.76e-3, 3100.0, 0.12, viscosity_law="wax_liquid")
G = 9.81
D_S, ALPHA_S = 28e-3, 0.4
J_WAX = 5e-3  # superficial liquid velocity fed at the top [m/s]
SIDES_1D = {s: Patch("symmetry") for s in ("x-", "x+", "z-", "z+")}


def _couplings(grid, state, **liquid):
    """Gas–solid K on the cells (gas fraction floored as the drag laws need it); the liquid's on the faces."""
    a_g = np.clip(state.fields[0].alpha, ALPHA_Q_MIN, 1.0)
    K_gs = gidaspow_K(ALPHA_S, a_g, AIR.rho_kg_m3, AIR.mu_Pa_s, D_S, np.linalg.norm(state.cell_velocity_m_s(0), axis=0))
    return [Coupling.none(grid, alpha_s=ALPHA_S, K_kg_m3s=K_gs),
            Coupling.none(grid, alpha_s=ALPHA_S, d_p_m=D_S, **liquid)]


def hold_up(T_K):
    """Trickle hold-up of the drag–gravity balance: alpha^2 (rho_l - rho_g) g = K_ls(alpha, J/alpha) J."""
    mu = float(WAX.viscosity_Pa_s(T_K))
    return brentq(lambda a: a * a * (WAX.rho_kg_m3 - AIR.rho_kg_m3) * G
                  - gidaspow_K(ALPHA_S, a, WAX.rho_kg_m3, mu, D_S, J_WAX / a) * J_WAX, 1e-6, 1.0 - ALPHA_S)


def _trickle_column(T_K, ny, length_m):
    grid = Grid((1, ny, 1), (0.02, length_m, 0.02),
                patches={"y-": Patch("outlet", T_K=T_K), "y+": Patch("inlet", T_K=T_K), **SIDES_1D})
    solver = FluidSolver(grid, SolverSettings(gravity_m_s2=(0.0, -G, 0.0), tol=1e-10, relax_alpha=0.5),
                         inlets={"wax": {"y+": PhaseInlet(velocity_m_s=0.1, alpha=J_WAX / 0.1, T_K=T_K)}},
                         particle_drag={"wax": "gidaspow"})
    return grid, solver


# 3. viscosity of the melt ------------------------------------------------------------------------------


def test_wax_viscosity_law_against_hand_values():
    """mu = 0.001 exp(-4.25 + 1790/T) (Table 5.1): at 325 K exp(1.257692) = 3.5173 -> 3.5173e-3 Pa s;
    340 K: exp(1.014706) -> 2.7586e-3; 363.15 K: exp(0.679093) -> 1.9721e-3 Pa s."""
    T = np.array([325.0, 340.0, 363.15])
    np.testing.assert_allclose(WAX.viscosity_Pa_s(T), [3.5173e-3, 2.7586e-3, 1.9721e-3], rtol=1e-4)
    assert np.all(AIR.viscosity_Pa_s(T) == AIR.mu_Pa_s)  # no law: the constant
    # the laminar closure gives it per cell at the phase's own temperature
    grid = Grid((2, 1, 1), (0.02, 0.01, 0.01))
    fields = FlowState.at_rest(grid, [WAX], [0.3], 340.0).fields[0]
    fields.h_J_kg[1] = WAX.enthalpy_J_kg(325.0)
    np.testing.assert_allclose(Laminar().effective_viscosity_Pa_s(WAX, fields, grid)[:, 0, 0],
                               [2.7586e-3, 3.5173e-3], rtol=1e-4)
    with pytest.raises(ConfigError, match="viscosity_law"):
        FluidPhase("oil", 800.0, 1e-3, 2000.0, 0.1, viscosity_law="olive")


@pytest.mark.parametrize("T_K", [325.0, 363.15])
def test_draining_hold_up_follows_the_melt_temperature(T_K):
    """Hand calculation of the Ergun balance (alpha_l < 0.8): alpha^3 (rho_l - rho_g) g
    = J (150 alpha_s^2 mu / d^2 + 1.75 alpha_s rho_l J / d). At 325 K mu = 3.517e-3:
    alpha^3 * 7542 = 5e-3 (107.7 + 96.25) -> alpha = 0.0513; at 363.15 K mu = 1.972e-3:
    5e-3 (60.37 + 96.25) -> 0.0470. The colder melt, 1.78 times more viscous, holds 9 % more."""
    a_h = hold_up(T_K)
    mu = float(WAX.viscosity_Pa_s(T_K))
    closed = np.cbrt(J_WAX * (150 * ALPHA_S**2 * mu / D_S**2 + 1.75 * ALPHA_S * WAX.rho_kg_m3 * J_WAX / D_S)
                     / ((WAX.rho_kg_m3 - AIR.rho_kg_m3) * G))
    assert a_h == pytest.approx(closed, rel=1e-9)
    assert a_h == pytest.approx({325.0: 0.0513, 363.15: 0.0470}[T_K], abs=5e-4)
    grid, solver = _trickle_column(T_K, ny=8, length_m=0.16)
    state = FlowState.at_rest(grid, [AIR, WAX], [1.0 - ALPHA_S - 0.04, 0.04], T_K)
    for _ in range(12):
        assert solver.step(state, _couplings(grid, state), 0.5).converged
    liquid = state.fields[1]
    inner = slice(1, -2)  # below the inlet's cell, where the fed 0.1 m/s relaxes to the trickle
    np.testing.assert_allclose(liquid.alpha[0, inner, 0], a_h, rtol=1e-3)
    np.testing.assert_allclose(liquid.vel_m_s[1][0, inner, 0], -J_WAX / a_h, rtol=1e-3)
    np.testing.assert_allclose(state.temperature_K(1), T_K, rtol=1e-9)  # mu was taken at T_K
    assert abs(hold_up(325.0) / hold_up(363.15) - 1.0) > 0.08  # the two temperatures are told apart


def test_the_bed_carries_the_held_liquids_weight_through_the_face_drag():
    """At the trickle hold-up the liquid's momentum balance is K (v_p - u_l) = alpha_h (rho_l - rho_g) g
    (gas hydrostatic), so the drag of the liquid on the particles of a cell, the solver's
    ``particle_force_N`` (summed from the faces' own K V (u - v_p)), is -alpha_h (rho_l - rho_g) g V:
    the bed carries the weight of the liquid it holds, less its buoyancy in the gas."""
    T = 340.0
    a_h = hold_up(T)
    grid, solver = _trickle_column(T, ny=8, length_m=0.16)
    state = FlowState.at_rest(grid, [AIR, WAX], [1.0 - ALPHA_S - 0.04, 0.04], T)
    for _ in range(12):
        report = solver.step(state, _couplings(grid, state), 0.5)
    F = report.particle_force_N["wax"]
    assert F.shape == (3,) + grid.shape and set(report.particle_force_N) == {"wax"}
    weight = a_h * (WAX.rho_kg_m3 - AIR.rho_kg_m3) * G * grid.cell_volume_m3
    np.testing.assert_allclose(F[1][0, 2:-2, 0], -weight, rtol=1e-5)   # measured within 4.3e-6
    assert np.all(F[0] == 0.0) and np.all(F[2] == 0.0)


# 2. a front entering a dry bed -----------------------------------------------------------------------


def test_liquid_front_trickles_into_a_dry_bed_and_reaches_the_hold_up():
    """Dry bed, liquid fed at the top (J = 5 mm/s at 340 K). The front is the shock of the kinematic
    wave with flux J(alpha) ~ alpha^3: behind it the hold-up alpha_h of the drag balance, and it moves
    at J / alpha_h (Rankine–Hugoniot from a dry bed), so at time t it is J t / alpha_h below the top.
    The liquid inventory is the fed J A t until it reaches the bottom; then the column drains at the
    rate it is fed."""
    T = 340.0
    a_h = hold_up(T)
    grid, solver = _trickle_column(T, ny=10, length_m=0.2)
    state = FlowState.at_rest(grid, [AIR, WAX], [1.0 - ALPHA_S, 0.0], T)
    dt, A, y = 0.2, grid.face_area_m2(1), grid.centers_m(1)
    fed = defect = 0.0
    for n in range(5):
        report = solver.step(state, _couplings(grid, state), dt)
        assert report.converged
        fed += report.phases["wax"].mass_in_kg
        defect += report.phases["wax"].mass_defect_kg
    t = state.time_s
    a = state.fields[1].alpha[0, :, 0]
    assert fed == pytest.approx(WAX.rho_kg_m3 * J_WAX * A * t, rel=1e-12)
    # nothing reached the bottom yet: all that was fed is held, but for the booked defect (round-off clipping)
    assert phase_inventory(grid, state, 1)[0] == pytest.approx(fed + defect, rel=1e-12) and abs(defect) < 1e-8 * fed
    # dry ahead, rising monotonically (first-order upwind smears the front's tail) to the hold-up at the top
    assert a[0] < 1e-3 * a_h and np.all(np.diff(a) >= 0) and abs(a[-1] / a_h - 1.0) < 1e-2
    # the front (where alpha crosses alpha_h / 2, interpolated) against the shock position
    k = int(np.flatnonzero(a > 0.5 * a_h)[0])
    y_half = y[k - 1] + (0.5 * a_h - a[k - 1]) / (a[k] - a[k - 1]) * grid.h[1]
    assert y_half == pytest.approx(grid.lengths_m[1] - J_WAX * t / a_h, abs=0.5 * grid.h[1])
    for _ in range(8):  # through the bottom and on to the steady trickle, in longer steps
        report = solver.step(state, _couplings(grid, state), 0.5)
        assert report.converged
    np.testing.assert_allclose(state.fields[1].alpha[0, :, 0], a_h, rtol=2e-3)
    fl = report.phases["wax"]
    assert fl.mass_out_kg == pytest.approx(fl.mass_in_kg, rel=2e-3)


def test_face_drag_stays_finite_as_the_liquid_vanishes():
    """K on a face uses the donor's alpha, at least ALPHA_Q_MIN: finite for a dry donor (Ergun:
    150 alpha_s^2 mu / (1e-8 d^2) = 150 * 0.16 * 2.7586e-3 / (1e-8 * 7.84e-4) = 8.445e9 kg/(m^3 s)).
    With alpha_d on the donor the face's terminal speed, alpha_d (rho_l - rho_g) g / K(alpha_d), falls
    like alpha_d^2 (Ergun film limit), so the flux alpha_d u goes to zero smoothly."""
    grid = Grid((1, 3, 1), (0.02, 0.06, 0.02))
    mu = np.full(grid.shape, float(WAX.viscosity_Pa_s(340.0)))
    zero = [np.zeros(grid.face_shape(a)) for a in range(3)]
    cells = [np.zeros(grid.shape)] * 3

    def K_face(alpha_top, alpha_mid):
        alpha = np.array([0.0, alpha_mid, alpha_top]).reshape(grid.shape)
        vel = [v.copy() for v in zero]
        vel[1][0, 1:3, 0] = -1e-6  # downward: the donor of each face is the cell above
        return particle_K_faces(grid, "gidaspow", alpha_s=np.full(grid.shape, ALPHA_S), d_p_m=np.full(grid.shape, D_S),
                                alpha=alpha, mu_Pa_s=mu, rho_kg_m3=WAX.rho_kg_m3, vel=vel, v_p=cells, axis=1)[0, :, 0]

    K = K_face(0.05, 0.0)
    assert K[1] == pytest.approx(150 * ALPHA_S**2 * mu[0, 0, 0] / (ALPHA_Q_MIN * D_S**2), rel=1e-6)  # dry donor
    assert K[1] == pytest.approx(8.445e9, rel=1e-3) and np.isfinite(K).all()
    assert K[2] == pytest.approx(gidaspow_K(ALPHA_S, 0.05, WAX.rho_kg_m3, mu[0, 0, 0], D_S, 1e-6), rel=1e-12)
    speeds = []
    for a_d in (1e-2, 1e-3, 1e-4):
        speeds.append(a_d * (WAX.rho_kg_m3 - AIR.rho_kg_m3) * G / K_face(a_d, 0.0)[2])
    np.testing.assert_allclose(np.array(speeds[:-1]) / np.array(speeds[1:]), 100.0, rtol=2e-2)


def test_particle_drag_refuses_a_double_or_an_undefined_K():
    grid, solver = _trickle_column(340.0, ny=4, length_m=0.08)
    state = FlowState.at_rest(grid, [AIR, WAX], [1.0 - ALPHA_S, 0.0], 340.0)
    gas, liquid = _couplings(grid, state)
    with pytest.raises(ConfigError, match="also carries K_kg_m3s"):
        solver.step(state, [gas, Coupling.none(grid, alpha_s=ALPHA_S, d_p_m=D_S, K_kg_m3s=10.0)], 0.1)
    with pytest.raises(ConfigError, match="d_p_m = 0 m at cell"):
        solver.step(state, [gas, Coupling.none(grid, alpha_s=ALPHA_S)], 0.1)


# 1. a column that fills up ---------------------------------------------------------------------------


def _pooling_column(**settings):
    """Melt appears in the top cell (S = 600 kg/(m^3 s), 0.1 of a cell's void per step) and falls onto a
    closed bottom; the air leaves through the top."""
    grid = Grid((1, 6, 1), (0.02, 0.12, 0.02),
                patches={"y-": Patch("wall"), "y+": Patch("outlet", T_K=340.0), **SIDES_1D})
    solver = FluidSolver(grid, SolverSettings(gravity_m_s2=(0.0, -G, 0.0), tol=1e-10, relax_alpha=0.5, **settings),
                         pairs=[PhasePair(0, 1, gas_liquid_drag(0, 1), gas_liquid_heat(0, 1))],
                         particle_drag={"wax": "gidaspow"})
    state = FlowState.at_rest(grid, [AIR, WAX], [1.0 - ALPHA_S, 0.0], 340.0)
    S = np.where(np.arange(6) == 5, 600.0, 0.0)[None, :, None] * np.ones(grid.shape)
    return grid, solver, state, S


def test_a_pool_fills_the_void_bounded_and_conserving():
    """The pool's cells fill to the void but not beyond (the air's face fraction is the donor's share of its
    void, so a full cell lets no air out and the pressure stops the inflow); in the pool the pressure is the
    liquid's hydrostatic one, dp/dy = -rho_l g; every step converges and the liquid's mass balances."""
    grid, solver, state, S = _pooling_column()
    void = 1.0 - ALPHA_S
    for n in range(10):
        before = phase_inventory(grid, state, 1)[0]
        report = solver.step(state, _couplings(grid, state, S_mass_kg_m3s=S), 0.25)
        assert report.converged
        a = state.fields[1].alpha
        assert np.all(a >= 0) and np.all(a <= void * (1 + 1e-9)) and np.all(state.fields[0].alpha >= -1e-9)
        fl = report.phases["wax"]
        change = phase_inventory(grid, state, 1)[0] - before
        assert change == pytest.approx(fl.mass_source_kg - fl.mass_out_kg, rel=1e-8)
    a = state.fields[1].alpha[0, :, 0]
    # 2.5 s of melt are 3.25 cells of void: 0.5 in the trickle above, two cells full, the third 0.75 full
    assert np.all(a[:2] > 0.99 * void) and a[2] == pytest.approx(0.75 * void, rel=2e-2)
    total = 600.0 * grid.cell_volume_m3 * state.time_s
    assert phase_inventory(grid, state, 1)[0] == pytest.approx(total, rel=1e-8)
    dpdy = (state.p_Pa[0, 1, 0] - state.p_Pa[0, 0, 0]) / grid.h[1]  # the face between the two full cells
    assert dpdy == pytest.approx(-WAX.rho_kg_m3 * G, rel=5e-3)


def test_an_unconverged_filling_step_stops_naming_the_cell():
    """With too few outer iterations to let the air out of a filling cell, the step stops before any NaN and
    names the cell, instead of returning a state whose liquid exceeds the void or lost mass."""
    grid, solver, state, S = _pooling_column()
    for _ in range(5):
        solver.step(state, _couplings(grid, state, S_mass_kg_m3s=S), 0.25)
    short = FluidSolver(grid, SolverSettings(gravity_m_s2=(0.0, -G, 0.0), tol=1e-10, relax_alpha=0.5, max_outer=3),
                        pairs=solver.pairs, particle_drag=solver.particle_drag)
    with pytest.raises(SolverDivergedError, match=r"at cell \(0, [0-5], 0\)"):
        for _ in range(4):
            short.step(state, _couplings(grid, state, S_mass_kg_m3s=S), 0.25)
