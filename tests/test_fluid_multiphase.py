"""N Eulerian phases sharing one pressure: gas (primary) and liquid melt through a fixed bed.

Properties: air from thesis Table 5.1 (toolkit.materials), liquid wax from
Table 5.1 (770 kg/m^3, 3100 J/(kg K), 0.12 W/(m K); mu(T) of Table 5.1 at
340 K), glass beads of 28 mm (Table 5.3 parcels) at a solid fraction of 0.4;
superficial air velocity 0.6 m/s at 363.15 K (thesis §5.2). Drag laws are
the toolkit's Gidaspow pairs (thesis Eq. 47–51).
"""
import numpy as np
import pytest
from scipy.optimize import brentq

from cdmelt.fullmodel.fluids import Coupling, FlowState, FluidPhase, FluidSolver, SolverSettings
from cdmelt.fullmodel.fluids.interphase import PhasePair, gas_liquid_drag, gas_liquid_heat
from cdmelt.fullmodel.fluids.solver import phase_inventory
from cdmelt.fullmodel.fluids.state import LiquidOutlet, PhaseInlet
from cdmelt.fullmodel.grid import Grid, Patch
from cdmelt.toolkit.correlations import (DROPLET_DIAMETER_MIN_M, droplet_diameter_m, gas_liquid_heat_W_m3, gidaspow_K,
                                  interfacial_area_density_1_m, ranz_marshall)
from cdmelt.toolkit.groups import nusselt_to_h, prandtl, reynolds
from cdmelt.toolkit.materials import fluid, wax_liquid_viscosity_Pa_s

_air = fluid("air_table_5_1")
AIR = FluidPhase("air", _air.density_kg_m3, _air.viscosity_Pa_s, _air.cp_J_kgK, _air.conductivity_W_mK)
WAX = FluidPhase("wax", 770.0, float(wax_liquid_viscosity_Pa_s(340.0)), 3100.0, 0.12)
G = 9.81
D_S, ALPHA_S = 28e-3, 0.4  # glass parcels (Table 5.3) and the bed's solid fraction
U_AIR = 0.6  # superficial air velocity [m/s] (thesis §5.2)
J_WAX = 5e-3  # superficial liquid velocity [m/s], downward
SIDES_1D = {s: Patch("symmetry") for s in ("x-", "x+", "z-", "z+")}


def _column(bottom: Patch, top: Patch, ny=15):
    return Grid((1, ny, 1), (0.02, 0.3, 0.02), patches={"y-": bottom, "y+": top, **SIDES_1D})


def _bed_couplings(grid, state, **liquid):
    """Gas–solid and liquid–solid Gidaspow K of the fixed bed (particles at rest) on the current state."""
    speed = [np.linalg.norm(state.cell_velocity_m_s(q), axis=0) for q in range(2)]
    K_gs = gidaspow_K(ALPHA_S, state.fields[0].alpha, AIR.rho_kg_m3, AIR.mu_Pa_s, D_S, speed[0])
    K_ls = gidaspow_K(ALPHA_S, np.maximum(state.fields[1].alpha, 1e-8), WAX.rho_kg_m3, WAX.mu_Pa_s, D_S, speed[1])
    gas = Coupling.none(grid, alpha_s=ALPHA_S, K_kg_m3s=K_gs, H_pf_W_m3K=200.0, T_p_K=320.0)
    return [gas, Coupling.none(grid, alpha_s=ALPHA_S, K_kg_m3s=K_ls, **liquid)]


# (a) a second phase that is absent changes nothing ----------------------------------------------------


def _box_coupling(grid, t, extra_phase):
    x, y, z = np.meshgrid(*(grid.centers_m(a) for a in range(3)), indexing="ij")
    alpha_s = 0.3 + 0.1 * np.sin(40 * x + 5 * t) * np.cos(30 * z)
    gas = Coupling.none(grid, alpha_s=alpha_s, K_kg_m3s=50.0 * alpha_s, v_p_m_s=[0.0, 0.0, -0.002],
                        S_mass_kg_m3s=np.where(x > 0.05, 0.02, 0.0), Q_pf_W_m3=-2e3 * alpha_s,
                        H_pf_W_m3K=500.0 * alpha_s, T_p_K=320.0)
    return [gas, Coupling.none(grid, alpha_s=alpha_s)] if extra_phase else [gas]


def _box_run(extra_phase):
    grid = Grid((8, 3, 4), (0.1, 0.05, 0.06),
                patches={"x-": Patch("inlet", velocity_m_s=0.5, T_K=363.15), "x+": Patch("outlet", T_K=330.0)})
    phases = [AIR, WAX] if extra_phase else [AIR]
    alpha0 = 1.0 - _box_coupling(grid, 0.0, False)[0].alpha_s
    state = FlowState.at_rest(grid, phases, [alpha0, 0.0][:len(phases)], 330.0)
    settings = SolverSettings(gravity_m_s2=(0.0, 0.0, -G), tol=1e-11)
    if extra_phase:
        solver = FluidSolver(grid, settings, pairs=[PhasePair(0, 1, gas_liquid_drag(0, 1), gas_liquid_heat(0, 1))],
                             outlets=[LiquidOutlet("wax", np.broadcast_to((np.arange(8) == 0)[:, None, None], grid.shape))])
    else:
        solver = FluidSolver(grid, settings)
    reports = [solver.step(state, _box_coupling(grid, 0.05 * (n + 1), extra_phase), 0.05) for n in range(3)]
    return state, reports


def test_absent_second_phase_reproduces_one_phase():
    one, r1 = _box_run(False)
    two, r2 = _box_run(True)
    g1, g2 = one.fields[0], two.fields[0]
    assert np.max(np.abs(g1.vel_m_s[0])) > 0.1 and np.ptp(one.p_Pa) > 1.0  # a real flow
    assert np.max(np.abs(two.p_Pa - one.p_Pa)) <= 1e-10 * np.ptp(one.p_Pa)
    for a in range(3):
        assert np.max(np.abs(g2.vel_m_s[a] - g1.vel_m_s[a])) <= 1e-10 * 0.5
    assert np.max(np.abs(g2.h_J_kg - g1.h_J_kg)) <= 1e-10 * np.max(np.abs(g1.h_J_kg))
    np.testing.assert_array_equal(g2.alpha, g1.alpha)
    liquid = two.fields[1]
    assert np.all(liquid.alpha == 0.0) and all(np.all(np.isfinite(v)) for v in liquid.vel_m_s)
    assert np.all(np.isfinite(liquid.h_J_kg))
    for a, b in zip(r1, r2):
        assert b.phases["wax"].mass_out_kg == 0.0 and b.phases["wax"].energy_exchange_J == 0.0
        assert b.mass_in_kg == pytest.approx(a.mass_in_kg, rel=1e-10)
        assert b.energy_out_J == pytest.approx(a.energy_out_J, rel=1e-10)


# (b) liquid draining through a fixed bed --------------------------------------------------------------


def test_draining_liquid_reaches_drag_gravity_hold_up():
    """Steady, fully developed trickle: gas at rest (hydrostatic, dp/dy = -rho_g g), liquid at v_l = -J/alpha_l.

    Liquid momentum: 0 = -alpha_l dp/dy - alpha_l rho_l g + K_ls (0 - v_l), so
    alpha_l^2 (rho_l - rho_g) g = K_ls(alpha_l, J/alpha_l) J, solved by brentq.
    K_ls is Gidaspow with the denser solid as p and the liquid as q; with
    alpha_q = alpha_l < 0.8 it is Ergun, K = 150 alpha_s^2 mu/(alpha_l d^2) + 1.75 alpha_s rho_l v/d,
    and the balance has the closed form
    alpha_l^3 (rho_l - rho_g) g = J (150 alpha_s^2 mu / d^2 + 1.75 alpha_s rho_l J / d).
    Here mu = 2.76e-3 Pa s: alpha_l^3 * 7555 = 5e-3 (84.5 + 96.3) -> alpha_l = 0.0493, v_l = -0.101 m/s.
    """
    grid = _column(Patch("outlet", T_K=340.0), Patch("inlet", T_K=340.0))
    solver = FluidSolver(grid, SolverSettings(gravity_m_s2=(0.0, -G, 0.0), tol=1e-10),
                         inlets={"wax": {"y+": PhaseInlet(velocity_m_s=0.1, alpha=J_WAX / 0.1, T_K=340.0)}})
    state = FlowState.at_rest(grid, [AIR, WAX], [1.0 - ALPHA_S - 0.02, 0.02], 340.0)  # start wet, below hold-up
    for _ in range(30):
        report = solver.step(state, _bed_couplings(grid, state), 0.25)
        assert report.converged

    def balance(a):
        return a * a * (WAX.rho_kg_m3 - AIR.rho_kg_m3) * G - gidaspow_K(
            ALPHA_S, a, WAX.rho_kg_m3, WAX.mu_Pa_s, D_S, J_WAX / a) * J_WAX

    alpha_l = brentq(balance, 1e-6, 1.0 - ALPHA_S)
    closed = np.cbrt(J_WAX * (150 * ALPHA_S**2 * WAX.mu_Pa_s / D_S**2 + 1.75 * ALPHA_S * WAX.rho_kg_m3 * J_WAX / D_S)
                     / ((WAX.rho_kg_m3 - AIR.rho_kg_m3) * G))
    assert alpha_l == pytest.approx(closed, rel=1e-9) and alpha_l == pytest.approx(0.0493, abs=5e-4)
    mid = slice(2, 12)
    np.testing.assert_allclose(state.fields[1].alpha[0, mid, 0], alpha_l, rtol=1e-2)
    np.testing.assert_allclose(state.fields[1].vel_m_s[1][0, mid, 0], -J_WAX / alpha_l, rtol=1e-2)
    assert np.max(np.abs(state.fields[0].vel_m_s[1])) < 1e-9  # the gas stays at rest
    np.testing.assert_allclose(np.diff(state.p_Pa[0, mid, 0]) / grid.h[1], -AIR.rho_kg_m3 * G, rtol=1e-2)
    # the fractions fill the void
    np.testing.assert_allclose(state.fields[0].alpha + state.fields[1].alpha, 1.0 - ALPHA_S, rtol=1e-14)


# (c), (d) counter-current gas up, liquid down -------------------------------------------------------------

T_MELT = 347.15  # wax liquidus (Table 5.1): the enthalpy the melt brings, S_mass (h_melt - h_ref) (Eq. 12)


@pytest.fixture(scope="module")
def counter_current():
    """Gas enters at the bottom, melt appears in the top cell and is removed below y = 0.03 m (thesis §5.2)."""
    grid = _column(Patch("inlet", T_K=363.15), Patch("outlet", T_K=363.15))
    y = np.broadcast_to(grid.centers_m(1)[None, :, None], grid.shape)
    solver = FluidSolver(grid, SolverSettings(gravity_m_s2=(0.0, -G, 0.0), tol=1e-10),
                         pairs=[PhasePair(0, 1, gas_liquid_drag(0, 1), gas_liquid_heat(0, 1))],
                         inlets={"air": {"y-": PhaseInlet(U_AIR / (1 - ALPHA_S), alpha=1 - ALPHA_S, T_K=363.15)}},
                         outlets=[LiquidOutlet("wax", y < 0.03)])  # emptied every step
    a_l = np.where(y < 0.03, 0.0, 0.03)
    state = FlowState.at_rest(grid, [AIR, WAX], [1.0 - ALPHA_S - a_l, a_l], 340.0)
    S = np.where(y > 0.28, WAX.rho_kg_m3 * J_WAX / grid.h[1], 0.0)
    melt = dict(S_mass_kg_m3s=S, S_heat_W_m3=S * WAX.enthalpy_J_kg(T_MELT))
    steps = []
    for _ in range(24):
        before = [phase_inventory(grid, state, q) for q in range(2)]
        report = solver.step(state, _bed_couplings(grid, state, **melt), 0.25)
        steps.append((before, [phase_inventory(grid, state, q) for q in range(2)], report,
                      [state.temperature_K(q).copy() for q in range(2)],
                      [f.alpha.copy() for f in state.fields], [state.cell_velocity_m_s(q) for q in range(2)]))
    return grid, state, steps


def test_counter_current_gas_up_liquid_down(counter_current):
    """Fully developed, gas superficial U up, liquid J down; alpha_g = 1 - alpha_s - alpha_l:

    gas:    0 = -alpha_g G - alpha_g rho_g g + K_gl (v_l - v_g) - K_gs v_g
    liquid: 0 = -alpha_l G - alpha_l rho_l g + K_gl (v_g - v_l) - K_ls v_l
    with v_g = U/alpha_g, v_l = -J/alpha_l, G = dp/dy. The gas equation gives G;
    the liquid one is then one equation in alpha_l (brentq). K_gl is Gidaspow
    with the liquid as p (droplet diameter of Eq. 51 on the cell volume) and the
    gas as q; K_gs, K_ls are Gidaspow with the solid as p.
    """
    grid, state, steps = counter_current
    assert all(s[2].converged for s in steps)
    V = grid.cell_volume_m3

    def terms(a_l):
        a_g = 1.0 - ALPHA_S - a_l
        v_g, v_l = U_AIR / a_g, -J_WAX / a_l
        K_gl = gidaspow_K(a_l, a_g, AIR.rho_kg_m3, AIR.mu_Pa_s, droplet_diameter_m(a_l, V, DROPLET_DIAMETER_MIN_M),
                          abs(v_g - v_l))
        K_gs = gidaspow_K(ALPHA_S, a_g, AIR.rho_kg_m3, AIR.mu_Pa_s, D_S, abs(v_g))
        K_ls = gidaspow_K(ALPHA_S, a_l, WAX.rho_kg_m3, WAX.mu_Pa_s, D_S, abs(v_l))
        Gp = (-a_g * AIR.rho_kg_m3 * G + K_gl * (v_l - v_g) - K_gs * v_g) / a_g
        liquid = -a_l * Gp - a_l * WAX.rho_kg_m3 * G + K_gl * (v_g - v_l) - K_ls * v_l
        return a_g, v_g, v_l, float(K_gl), Gp, float(liquid)

    alpha_l = brentq(lambda a: terms(a)[-1], 1e-3, 0.2)  # the root of the trickle branch (another lies near 0.45)
    _, v_g, v_l, K_gl, Gp, _ = terms(alpha_l)
    mid = slice(3, 13)  # below: the removal cell and the one above it; above: the melt cell and the one below it
    gas, liq = state.fields
    assert np.all(gas.vel_m_s[1][0, 1:-1, 0] > 0) and np.all(liq.vel_m_s[1][0, 1:-1, 0] < 0)  # opposite directions
    np.testing.assert_allclose(liq.alpha[0, mid, 0], alpha_l, rtol=1e-2)
    np.testing.assert_allclose(liq.vel_m_s[1][0, mid, 0], v_l, rtol=1e-2)
    np.testing.assert_allclose(gas.vel_m_s[1][0, mid, 0], v_g, rtol=1e-2)
    np.testing.assert_allclose(np.diff(state.p_Pa[0, mid, 0]) / grid.h[1], Gp, rtol=1e-2)
    # the gas–liquid drag matters here: it carries a third of the gas's pressure drop
    assert K_gl * (v_g - v_l) > 0.25 * abs((1 - ALPHA_S - alpha_l) * (Gp + AIR.rho_kg_m3 * G))
    # ... and the solver's own state satisfies the liquid's balance with its K_gl (closure evaluated on the state)
    # (on cell centres, central differences: one cell further in)
    inner = slice(4, 12)
    K_state = gas_liquid_drag(0, 1)(state)[0, inner, 0]
    a = liq.alpha[0, inner, 0]
    G_state = 0.5 * (state.p_Pa[0, 5:13, 0] - state.p_Pa[0, 3:11, 0]) / grid.h[1]
    vg_c, vl_c = state.cell_velocity_m_s(0)[1, 0, inner, 0], state.cell_velocity_m_s(1)[1, 0, inner, 0]
    K_ls = gidaspow_K(ALPHA_S, a, WAX.rho_kg_m3, WAX.mu_Pa_s, D_S, np.abs(vl_c))
    liquid_balance = -a * G_state - a * WAX.rho_kg_m3 * G + K_state * (vg_c - vl_c) - K_ls * vl_c
    assert np.max(np.abs(liquid_balance)) < 1e-3 * np.min(K_state * (vg_c - vl_c))


def test_counter_current_ledgers_close_per_phase(counter_current):
    """Per phase and step: stored change = in - out (patches and removal) + sources (+ exchange for energy)."""
    grid, _, steps = counter_current
    names = ("air", "wax")
    totals = {n: np.zeros(4) for n in names}
    for before, after, report, T, alpha, vel in steps:
        for q, name in enumerate(names):
            fl = report.phases[name]
            dm, de = after[q][0] - before[q][0], after[q][1] - before[q][1]
            m_net = fl.mass_in_kg - fl.mass_out_kg + fl.mass_source_kg
            e_net = fl.energy_in_J - fl.energy_out_J + fl.energy_source_J + fl.energy_exchange_J
            m_scale = max(after[q][0], fl.mass_in_kg + fl.mass_out_kg + fl.mass_source_kg)
            e_scale = max(abs(after[q][1]), fl.energy_in_J + fl.energy_out_J + abs(fl.energy_source_J)
                          + abs(fl.energy_exchange_J))
            assert abs(dm - m_net) < 1e-6 * m_scale, (name, dm, m_net)
            assert abs(de - e_net) < 1e-6 * e_scale, (name, de, e_net)
            totals[name] += [dm, m_net, de, e_net]
        # what the liquid gives the gas, the gas receives: Q_lg of Eq. 52 on the step's final state
        exchange = report.phases["air"].energy_exchange_J
        assert exchange == pytest.approx(-report.phases["wax"].energy_exchange_J, rel=1e-12)
        a_l = np.clip(alpha[1], 0.0, 1.0)
        d_l = droplet_diameter_m(a_l, grid.cell_volume_m3, DROPLET_DIAMETER_MIN_M)
        slip = np.linalg.norm(vel[0] - vel[1], axis=0)
        h = nusselt_to_h(ranz_marshall(reynolds(AIR.rho_kg_m3, slip, d_l, AIR.mu_Pa_s),
                                       prandtl(AIR.cp_J_kgK, AIR.mu_Pa_s, AIR.k_W_mK)), AIR.k_W_mK, d_l)
        Q_lg = gas_liquid_heat_W_m3(h, interfacial_area_density_1_m(a_l, d_l), T[1], T[0])
        assert exchange == pytest.approx(float(np.sum(Q_lg)) * grid.cell_volume_m3 * 0.25, rel=1e-9)
    wax = steps[-1][2].phases["wax"]
    assert wax.mass_removed_kg > 0 and wax.mass_removed_kg == pytest.approx(wax.mass_source_kg, rel=1e-3)  # steady
    assert steps[-1][2].removed_energy_J == wax.energy_removed_J > 0
    for name in names:
        dm, m_net, de, e_net = totals[name]
        m_defect = sum(s[2].phases[name].mass_defect_kg for s in steps)
        e_defect = sum(s[2].phases[name].energy_defect_J for s in steps)
        m_out = sum(s[2].phases[name].mass_out_kg for s in steps)
        e_out = sum(s[2].phases[name].energy_out_J for s in steps)
        # over the run: closed to 1e-6, and what is left is the reported defect (alpha floor, unconverged continuity)
        assert abs(dm - m_net) < 1e-6 * m_out and abs(de - e_net) < 1e-6 * e_out
        assert abs(dm - m_net - m_defect) < 1e-12 * m_out and abs(de - e_net - e_defect) < 1e-12 * e_out
    assert totals["wax"][0] > 1e6 * abs(totals["wax"][0] - totals["wax"][1])  # the hold-up built up, and it balances
