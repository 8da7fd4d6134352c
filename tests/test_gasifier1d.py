"""Verification of the reduced 1D shaft gasifier (reduced.gasifier1d)."""

import math

import cantera as ct
import numpy as np
import pytest
from scipy.integrate import quad

from cdmelt.toolkit import particle_laws as pl
from cdmelt.toolkit.correlations import breitbach_barthels_conductivity_W_mK, breitbach_barthels_conductivity_W_mK_nb
from cdmelt.toolkit.errors import ConfigError, ModelRangeError, SolverDivergedError
from cdmelt.reduced.gasifier1d import GasifierParams, Shaft
from cdmelt.reduced.gasifier1d import gas as gasmod
from cdmelt.reduced.gasifier1d.cell import implicit_char_mole_fractions
from cdmelt.reduced.gasifier1d.cohorts import CellGas, LawOptions, char_conductance_nb, step_cohorts_nb
from cdmelt.reduced.gasifier1d.conduction import bed_conduction_W
from cdmelt.reduced.gasifier1d.grid import build_grid
from cdmelt.reduced.gasifier1d.liquid import Holdup, Percolation
from cdmelt.reduced.gasifier1d.ledger import steady_residual

SP = {s: i for i, s in enumerate(gasmod.SPECIES)}


def _moles(**kmol_s):
    a = np.zeros(8)
    for s, v in kmol_s.items():
        a[SP[s]] = v
    return a


def test_implicit_char_exchange_against_hand_solutions():
    """C + O2 -> CO2 keeps the moles: a = 1 O2 + 3 N2 kmol/s, K_O2 = 4 kmol/s gives N = 4 and
    x_O2 = 1 / (4 + 4) = 0.125 (uptake K x = 0.5 kmol/s, half the O2). CO2 and H2O gasification add a mole
    each: a = 1 CO2 + 1 H2O + 2 N2, K_CO2 = K_H2O = 2 gives x = 1/(N + 2) for both and
    N = 4 + 4/(N + 2), i.e. N^2 - 2N - 12 = 0, N = 1 + sqrt(13), x = 1/(3 + sqrt(13)) = 0.151388."""
    X = implicit_char_mole_fractions(_moles(O2=1.0, N2=3.0), np.array([4.0, 0.0, 0.0]))
    assert X[SP["O2"]] == pytest.approx(0.125, rel=1e-12)
    assert X[SP["CO2"]] == pytest.approx(0.125, rel=1e-12)
    X = implicit_char_mole_fractions(_moles(CO2=1.0, H2O=1.0, N2=2.0), np.array([0.0, 2.0, 2.0]))
    x = 1.0 / (3.0 + math.sqrt(13.0))
    assert X[SP["CO2"]] == pytest.approx(x, rel=1e-12)
    assert X[SP["H2O"]] == pytest.approx(x, rel=1e-12)
    assert X[SP["CO"]] == pytest.approx(3.0 * 2.0 * x / (1.0 + math.sqrt(13.0)), rel=1e-12)  # 2 K_CO2 x + K_H2O x
    # an unlimited char appetite cannot take more O2 than the cell holds
    X = implicit_char_mole_fractions(_moles(O2=1.0, N2=3.0), np.array([1e12, 0.0, 0.0]))
    assert 0.0 < X[SP["O2"]] < 1e-11


@pytest.mark.parametrize("cls_name, T_K", [("coal", 1400.0), ("msw", 1200.0)])
def test_char_uptake_of_the_particle_law_is_linear_with_the_cell_conductance(cls_name, T_K):
    """The implicit solve relies on it: over one step the law takes K_j x_j dt of each reactant."""
    data, cls = pl.law_data(), pl.particle_class(cls_name)
    st = pl.new_particle_state(cls_name, 0.05, T_K)
    st[0] = st[1] = 0.0                                    # a char particle (MSW: ash and char left)
    states = st[None, :].copy()
    counts = np.array([7.0])
    sel = np.array([0])
    g = gasmod.solution()
    X = np.zeros(8)
    X[SP["O2"]], X[SP["CO2"]], X[SP["H2O"]], X[SP["N2"]] = 0.05, 0.1, 0.1, 0.75
    rho, mu, k, cp, diff = gasmod.properties(g, 1500.0, X, ct.one_atm)
    K = char_conductance_nb(data, cls, states, counts, sel, 1500.0, ct.one_atm, rho, mu, k, cp, 0.5, diff, True)
    dt = 2.0
    out_s, out_r = states.copy(), np.zeros(1, dtype=bool)
    gas = CellGas(1500.0, X, ct.one_atm, rho, mu, k, cp, 0.5, diff, 0.0, 0.0)
    opts = LawOptions(True, 458e3, 0.3, 1, pl.WATER_BOILING_POINT_K, 1)
    dm = step_cohorts_nb(data, cls, states, counts, sel, dt, gas, opts, out_s, out_r)[0]
    M = gasmod.molar_masses()
    for j, sp in enumerate(("O2", "CO2", "H2O")):
        assert -dm[SP[sp]] / M[SP[sp]] == pytest.approx((K[j] * X[SP[sp]] * dt) * (sp != "CO2")
                                                        + (K[1] * X[SP["CO2"]] - K[0] * X[SP["O2"]]) * dt
                                                        * (sp == "CO2"), rel=1e-10)


def test_negative_flow_raises_naming_the_term_and_the_cell():
    F = np.zeros(8)
    F[SP["N2"]], F[SP["O2"]] = 0.1, -1e-6
    with pytest.raises(SolverDivergedError, match=r"the char reactions drives the O2 flow negative in cell 7"):
        gasmod.check_flows(F, "the char reactions", 7)
    F[SP["O2"]] = -1e-13                                     # projection round-off (kept, no mass moved)
    gasmod.check_flows(F, "the char reactions", 7)


@pytest.fixture(scope="module")
def reacting():
    """The scene's operating point, 40 steps (800 s) from the ASSUMED hot start-up coke bed."""
    sh = Shaft(GasifierParams())
    rows, handed, tapped = [], 0.0, 0.0
    for k in range(40):
        if k == 39:
            melt_before_last = sh.sources
        handed += (sh.sources.melt_ash_kg_s.sum() + sh.sources.melt_char_kg_s.sum()) * sh.params.dt_s
        rows.append(sh.step())
        tapped += (sh.liquid.tap_ash_kg_s + sh.liquid.tap_char_kg_s) * sh.params.dt_s
    return sh, rows, melt_before_last, handed, tapped


def test_whole_gasifier_closes_elements_and_energy_every_step(reacting):
    """C, H, O, N, energy and the inert ash: in = out + accumulated, per step (and over the run for the
    elements and energy), far below 1e-6."""
    sh, rows, *_ = reacting
    for row in rows:
        assert np.max(row["element_closure"]) < 1e-10
        assert row["energy_closure"] < 1e-10
        assert row["ash_closure"] < 1e-10
    el, en = sh.ledger.run_closure()
    assert max(el.values()) < 1e-10 and en < 1e-10


def test_energy_ledger_reveals_an_unconverged_state(reacting):
    """The energy scale is the heat moved (exit-gas and slag sensible heat, wall loss), not the absolute
    enthalpies with their formation terms: a 1 kW error in any term shows as > 1e-3, and the start-up
    transient, which accumulates, fails the steady check in = out (to 1e-6) by orders of magnitude."""
    sh, rows, *_ = reacting
    row = rows[-1]
    terms = row["energy_terms_W"]
    absolute = sum(abs(v) for v in terms.values())
    assert 1e3 / row["heat_scale_W"] > 1e-3
    assert absolute > 5.0 * row["heat_scale_W"]            # a scale of the absolute terms would hide errors ~ 9x more
    assert steady_residual(row) > 1e-3
    assert abs(row["energy_in_W"] - row["energy_out_W"]) / row["heat_scale_W"] > 1e-3


def test_liquid_hold_up_holds_the_melt_not_yet_tapped(reacting):
    """Over the run: melt handed over (each step's sources, the last step's still pending) - tapped =
    liquid held up in the bed, to round-off; at 800 s the slag has not yet reached the tap in full."""
    sh, _rows, melt_before_last, handed_kg, tapped_kg = reacting
    assert handed_kg > 0.0
    assert handed_kg - tapped_kg == pytest.approx(sh.holdup.mass_kg().sum(), rel=1e-10)
    assert sh.holdup.mass_kg().sum() > 0.5 * handed_kg


def _percolation(mu_Pa_s=25.0, n_cells=3):
    p = GasifierParams(n_cells=n_cells, liquid_slag_viscosity_Pa_s=mu_Pa_s)
    return p, build_grid(p), Percolation(p, build_grid(p))


def _steady_holdup(perc, grid, source_kg_s, alpha_s, d_s, hA=0.0, T_gas=1700.0, H_src_J_kg=None, steps=60):
    """Constant melt into the top cell, no gas flow (gas drag negligible), dt = 1e4 s (backward Euler goes
    to the steady state in few such steps), to steady."""
    n = grid.n
    ma = np.zeros(n)
    ma[-1] = source_kg_s
    T_s = perc.T_s
    H_src = np.zeros(n)
    H_src[-1] = source_kg_s * (perc.h_a + perc.p.slag_latent_J_kg if H_src_J_kg is None else H_src_J_kg)
    hold = Holdup.empty(n)
    tiny = np.full(n, 1e-9)
    for _ in range(steps):
        before = hold
        r = perc.step(hold, 1e4, ma, np.zeros(n), H_src, np.full(n, alpha_s), np.full(n, d_s), tiny, tiny * 1e-3,
                      np.zeros(n), np.full(n, hA), np.full(n, T_gas))
        hold = r.holdup
        # backward Euler conserves mass and enthalpy exactly, step by step
        assert before.mass_kg().sum() + 1e4 * source_kg_s == pytest.approx(
            hold.mass_kg().sum() + 1e4 * r.tap_ash_kg_s, rel=1e-12)
        assert before.enthalpy_J.sum() + 1e4 * (H_src.sum() + r.heat_from_gas_W.sum()) == pytest.approx(
            hold.enthalpy_J.sum() + 1e4 * r.tap_enthalpy_W, rel=1e-12)
    assert T_s == 1421.0
    return r


def test_percolating_slag_hold_up_against_the_liquid_solid_drag_balance():
    """Steady drainage through a packed bed (no gas): each cell passes the source S = M w / dz, and w solves
    the Ergun (Gidaspow dense branch, liquid-solid) balance alpha_l (rho_l - rho_g) g = K_ls w,
    K_ls = 150 alpha_s^2 mu_l / (alpha_l d^2) + 1.75 alpha_s rho_l w / d, i.e. the quadratic
    1.75 alpha_s rho_l / d w^2 + 150 alpha_s^2 mu_l / (alpha_l d^2) w - alpha_l rho_l g = 0.
    S = 150 kg/h, alpha_s = 0.6, d = 0.03 m, mu = 25 Pa s, rho_l = 2200 kg/m3. Viscous limit (Re ~ 1e-3):
    the flux goes as alpha_l^3 / mu, so ten times the viscosity holds 10^(1/3) = 2.154 times the liquid."""
    S, a_s, d = 150.0 / 3600.0, 0.6, 0.03
    p, grid, perc = _percolation()
    r = _steady_holdup(perc, grid, S, a_s, d)
    assert r.tap_ash_kg_s == pytest.approx(S, rel=1e-9)
    for i in range(grid.n):
        V, dz = grid.volume_m3[i], grid.z_hi_m[i] - grid.z_lo_m[i]
        M = r.holdup.ash_kg[i]
        a_l = M / (2200.0 * V)
        a, b, c = 1.75 * a_s * 2200.0 / d, 150.0 * a_s**2 * 25.0 / (a_l * d**2), -a_l * 2200.0 * 9.80665
        w = (-b + math.sqrt(b * b - 4.0 * a * c)) / (2.0 * a)
        assert M * w / dz == pytest.approx(S, rel=1e-6)
        assert r.speed_m_s[i] == pytest.approx(w, rel=1e-6)
    r10 = _steady_holdup(_percolation(250.0)[2], grid, S, a_s, d)
    assert r10.holdup.ash_kg.sum() / r.holdup.ash_kg.sum() == pytest.approx(10.0 ** (1.0 / 3.0), rel=2e-3)


def test_percolating_slag_heat_exchange_limits():
    """No exchange (h A = 0): the slag is tapped at the temperature it melted at (here T_s + 100 K). A large
    wetted conductance brings it to the gas temperature (1700 K), never past it."""
    S, a_s, d = 150.0 / 3600.0, 0.6, 0.03
    p, grid, perc = _percolation()
    h_melt = perc.h_a + p.slag_latent_J_kg + perc.cp_l * 100.0
    r = _steady_holdup(perc, grid, S, a_s, d, hA=0.0, H_src_J_kg=h_melt)
    assert r.tap_T_K == pytest.approx(1521.0, abs=1e-6)
    r = _steady_holdup(perc, grid, S, a_s, d, hA=1e6, H_src_J_kg=h_melt)
    assert 1699.0 < r.tap_T_K <= 1700.0 + 1e-9


def test_inert_fixed_bed_heating_front_against_the_energy_balance():
    """Schumann limit of a fixed bed: a 1 m bed of 5 mm coal at 300 K, no feed, pure N2 at 1000 K
    (50 Nm3/h) entering at the bottom face (main_tuyere_blast_height_m = 0), no reactant, no kinetics, no wall
    loss. NTU per cell is above 100 (h ~ 50 W/m2K on ~55 m2 per cell against m_g c_p ~ 19 W/K), so the thermal
    front is sharp: after t the bed is at 1000 K up to the bulk volume V = m_g dh_g t / ((1 - eps) rho_c dh_c),
    with dh_c = int_300^1000 c_p,FC dT (Table 6.1: c_p,FC = -6.85e-4 T^2 + 2.09 T + 420) = 1.0228 MJ/kg and
    dh_g = h_N2(1000 K) - h_N2(300 K) from GRI-Mech 3.0 thermo (independent of the mechanism file);
    m_g = 50/3600 * 101325/(8314.46 * 273.15) * 28.014 = 0.017359 kg/s. The gas crosses 650 K (midpoint) within
    one cell of that height."""
    p = GasifierParams(msw_feed_kg_h=0.0, coal_feed_kg_h=0.0, slag_recycle_kg_h=0.0, main_tuyere_Nm3_h=50.0,
                       main_tuyere_O2_mole_fraction=0.0, secondary_tuyere_Nm3_h=0.0, tuyere_gas_T_K=1000.0,
                       wall_htc_W_m2K=0.0, homogeneous_reactions=False, initial_bed_height_m=1.0,
                       initial_bed_T_K=300.0, coal_diameter_m=0.005, dt_s=240.0, bed_conduction=False,
                       main_tuyere_blast_height_m=0.0)
    sh = Shaft(p)
    t_end = 7200.0
    while sh.t_s < t_end - 1e-9:
        sh.step()
    g = ct.Solution("gri30.yaml")
    g.TPX = 1000.0, ct.one_atm, "N2:1"
    h1 = g.enthalpy_mass
    g.TP = 300.0, ct.one_atm
    dh_g = h1 - g.enthalpy_mass
    m_g = 50.0 / 3600.0 * ct.one_atm / (ct.gas_constant * 273.15) * g.molecular_weights[g.species_index("N2")]
    assert m_g == pytest.approx(0.017359, rel=1e-4)                       # the hand number above
    dh_c = quad(lambda T: -6.85e-4 * T**2 + 2.09 * T + 420.0, 300.0, 1000.0)[0]
    assert dh_c == pytest.approx(1.0228e6, rel=1e-4)
    V = m_g * dh_g * t_end / ((1.0 - p.bed_voidage) * 800.0 * dh_c)
    z_front = np.interp(V, np.concatenate([[0.0], np.cumsum(sh.grid.volume_m3)]),
                        np.concatenate([sh.grid.z_lo_m[:1], sh.grid.z_hi_m]))
    T = sh.gas.T_K
    z_650 = np.interp(-650.0, -T, sh.grid.z_m)                            # T falls with height
    assert abs(z_650 - z_front) < sh.grid.z_hi_m[0] - sh.grid.z_lo_m[0]
    assert T[0] > 900.0 and T[-1] == pytest.approx(300.0, abs=1.0)                # hot below, cold above
    el, en = sh.ledger.run_closure()
    assert en < 1e-10 and el["N"] < 1e-12


def test_scene_carries_the_assumed_parameters():
    """validation/cases/gasifier.toml states every assumption; params_from_scene reads them all."""
    from pathlib import Path

    from cdmelt.toolkit.scene import load_scene
    from cdmelt.reduced.gasifier1d import params_from_scene
    from cdmelt.reduced.gasifier1d.params import SCENE_ASSUMED

    scene = load_scene(Path(__file__).parent.parent / "validation" / "cases" / "gasifier.toml")
    p = params_from_scene(scene, wall_htc_W_m2K=0.0)
    for name in SCENE_ASSUMED:
        if name != "wall_htc_W_m2K":
            assert getattr(p, name) == getattr(scene.gasifier, name)
    assert p.wall_htc_W_m2K == 0.0 and p.msw_feed_kg_h == 446.0 and p.main_tuyere_Nm3_h == 400.0


def test_no_recycling_branch_stops_the_slag_feed_and_keeps_the_state(reacting):
    from cdmelt.reduced.gasifier1d.transient import branch

    sh, *_ = reacting
    nr = branch(sh, slag_recycle_kg_h=0.0)
    assert nr.t_s == sh.t_s and nr.column.n_layers == sh.column.n_layers
    nr.step()
    assert nr.column.counts[-1, 2] == 0.0 and nr.column.counts[-1, 0] > 0.0


def test_breitbach_barthels_bed_conductivity_against_a_hand_value_and_its_limits():
    """6 cm spheres, eps 0.4, e 0.9, k_s 1 W/(m K), 1500 K. By hand: 4 sigma T^3 d = 4 * 5.670374e-8 * 1500^3
    * 0.06 = 45.929 W/(m K); B = 1.25 * 1.5^(10/9) = 1.961413; Lambda = 1/45.929 = 0.021773; void term
    (1 - sqrt 0.6) 0.4 = 0.090161; surface term sqrt 0.6 / (2/0.9 - 1) * (B+1)/B / (1 + 1/((2/0.9 - 1)
    Lambda)) = 0.633761 * 1.509834 / 38.5776 = 0.024804; k = 45.929 * 0.114965 = 5.2802 W/(m K).
    Limits: black, perfectly conducting spheres give 4 sigma T^3 d [(1 - sqrt(1-eps)) eps + sqrt(1-eps) (B+1)/B];
    poorly conducting ones (Lambda -> 0) tend to the void term plus sqrt(1-eps) (B+1)/B k_s."""
    assert breitbach_barthels_conductivity_W_mK(1500.0, 0.06, 0.4, 0.9, 1.0) == pytest.approx(5.2802, rel=2e-4)
    rad = 4.0 * 5.670374419e-8 * 1500.0**3 * 0.06
    B = 1.25 * 1.5 ** (10.0 / 9.0)
    void = (1.0 - math.sqrt(0.6)) * 0.4
    black = rad * (void + math.sqrt(0.6) * (B + 1.0) / B)
    assert breitbach_barthels_conductivity_W_mK(1500.0, 0.06, 0.4, 1.0, 1e12) == pytest.approx(black, rel=1e-9)
    k_s = 1e-4
    assert breitbach_barthels_conductivity_W_mK(1500.0, 0.06, 0.4, 0.9, k_s) == pytest.approx(
        rad * void + math.sqrt(0.6) * (B + 1.0) / B * k_s, rel=1e-6)
    T = np.linspace(300.0, 2000.0, 7)
    for d, eps, e, ks in ((0.0125, 0.35, 0.8, 0.5), (0.065, 0.45, 0.95, 3.0)):
        vec = breitbach_barthels_conductivity_W_mK(T, d, eps, e, ks)
        assert np.all(np.diff(vec) > 0.0)                                   # T^3 radiation grows with T
        for Tj, kj in zip(T, vec):
            assert breitbach_barthels_conductivity_W_mK_nb(Tj, d, eps, e, ks) == pytest.approx(kj, rel=1e-14)
    with pytest.raises(ModelRangeError, match="voidage"):
        breitbach_barthels_conductivity_W_mK(1500.0, 0.06, 1.2, 0.9, 1.0)


def test_bed_conduction_between_cells_is_backward_euler_and_conservative():
    """Two cells of heat capacity C joined by G: backward Euler gives T1' - T2' = (T1 - T2) / (1 + 2 G dt / C)
    and Q1 = -Q2 = G (T2' - T1'). Hand numbers: C = 1e6 J/K, G = 500 W/K, dt = 20 s, T = 1600, 400 K:
    1 + 2 * 500 * 20 / 1e6 = 1.02, T1' - T2' = 1200/1.02 = 1176.47 K, Q1 = -588235 W. A longer chain with an
    empty cell (no faces to it) and random capacities moves heat only between neighbours, sums to zero."""
    Q = bed_conduction_W(np.array([1e6, 1e6]), np.array([1600.0, 400.0]), np.array([500.0]), 20.0)
    assert Q[0] == pytest.approx(-500.0 * 1200.0 / 1.02, rel=1e-12) and Q[1] == pytest.approx(-Q[0], rel=1e-14)
    rng = np.random.default_rng(3)
    C = rng.uniform(1e4, 1e7, 9)
    C[6] = 0.0
    T = rng.uniform(300.0, 1800.0, 9)
    T[6] = 0.0
    G = rng.uniform(10.0, 1e4, 8)
    G[5:7] = 0.0
    Q = bed_conduction_W(C, T, G, 20.0)
    assert abs(Q.sum()) < 1e-13 * np.abs(Q).sum() and Q[6] == 0.0
    assert Q[:6].sum() == pytest.approx(0.0, abs=1e-12 * np.abs(Q).sum())  # cells 0-5 exchange among themselves
    assert Q[np.argmax(T[:6])] < 0.0 and Q[np.argmin(T[:6])] > 0.0


def test_bed_conduction_moves_heat_in_the_reacting_shaft(reacting):
    """With the bed conduction on (the default), the cells exchange heat, the exchange sums to zero (the
    whole-gasifier closure test above runs with it)."""
    sh, *_ = reacting
    Q = sh.conduction_W
    assert sh.params.bed_conduction and np.abs(Q).sum() > 1e3
    assert abs(Q.sum()) < 1e-12 * np.abs(Q).sum()


def _wet_msw_in_hot_gas():
    """An MSW particle (4 cm) with a little water left, in 1200 K gas: it dries within a 20 s step."""
    data, cls = pl.law_data(), pl.particle_class("msw")
    st = pl.new_particle_state("msw", 0.04, 360.0)
    st[pl.WATER] *= 0.02
    g = gasmod.solution()
    X = np.zeros(8)
    X[SP["N2"]], X[SP["H2O"]] = 0.8, 0.2
    rho, mu, k, cp, diff = gasmod.properties(g, 1200.0, X, ct.one_atm)
    return data, cls, st[None, :].copy(), CellGas(1200.0, X, ct.one_atm, rho, mu, k, cp, 0.5, diff, 0.0, 0.0)


def test_substeps_are_consecutive_steps_of_the_law():
    """A cohort that takes no gas from its char, stepped with 4 sub-steps over 20 s, ends exactly where 4
    consecutive 5 s steps take it, and the gas gets the same sources."""
    data, cls, states, gas = _wet_msw_in_hot_gas()
    counts, sel = np.array([3.0]), np.array([0])
    out, rm = states.copy(), np.zeros(1, dtype=bool)
    whole = step_cohorts_nb(data, cls, states, counts, sel, 20.0, gas, LawOptions(True, 458e3, 0.3, 1,
                            pl.WATER_BOILING_POINT_K, 4), out, rm)
    cur, dm, ge = states.copy(), np.zeros(8), 0.0
    for _ in range(4):
        nxt = cur.copy()
        d, e, *_rest = step_cohorts_nb(data, cls, cur, counts, sel, 5.0, gas, LawOptions(True, 458e3, 0.3, 1,
                                       pl.WATER_BOILING_POINT_K, 1), nxt, np.zeros(1, dtype=bool))
        cur, dm, ge = nxt, dm + d, ge + e
    np.testing.assert_allclose(out, cur, rtol=1e-12, atol=1e-300)
    np.testing.assert_allclose(whole[0], dm, rtol=1e-12, atol=1e-300)
    assert whole[1] == pytest.approx(ge, rel=1e-12)


def test_a_particle_that_dries_within_the_step_heats_on_within_it():
    """The vaporization law ends its step when the water runs out: in one 20 s step the particle ends dry at
    the boiling point; in 8 sub-steps it dries in the first ones and heats above the boiling point in the
    rest of the same step."""
    data, cls, states, gas = _wet_msw_in_hot_gas()
    counts, sel = np.array([1.0]), np.array([0])
    T_end = []
    for substeps in (1, 8):
        out = states.copy()
        step_cohorts_nb(data, cls, states, counts, sel, 20.0, gas, LawOptions(True, 458e3, 0.3, 1,
                        pl.WATER_BOILING_POINT_K, substeps), out, np.zeros(1, dtype=bool))
        assert out[0, pl.WATER] == 0.0
        T_end.append(out[0, pl.STATE_T_K])
    assert T_end[0] == pytest.approx(pl.WATER_BOILING_POINT_K, abs=1e-9)
    assert T_end[1] > pl.WATER_BOILING_POINT_K + 10.0


@pytest.mark.parametrize("value", [0.0, 25.0])
def test_particle_substep_outside_the_step_is_refused(value):
    with pytest.raises(ConfigError, match=r"particle_substep_s = .* must be in \(0, dt_s = 20.0\]"):
        GasifierParams(particle_substep_s=value)
