"""The bed conduction's share of each particle in the 1D gasifier (reduced.gasifier1d.conduction): exact, bounded."""

from pathlib import Path

import cantera as ct
import numpy as np
import pytest

from cdmelt.toolkit import particle_laws as pl
from cdmelt.toolkit.errors import ModelRangeError
from cdmelt.toolkit.scene import load_scene
from cdmelt.reduced.gasifier1d import gas as gasmod
from cdmelt.reduced.gasifier1d import steady
from cdmelt.reduced.gasifier1d.cohorts import CellGas, LawOptions, step_cohorts_nb
from cdmelt.reduced.gasifier1d.conduction import bed_conduction
from cdmelt.reduced.gasifier1d.params import params_from_scene
from cdmelt.reduced.gasifier1d.transient import Shaft

GASIFIER = Path(__file__).resolve().parents[1] / "validation" / "cases" / "gasifier.toml"
SP = {s: i for i, s in enumerate(gasmod.SPECIES)}


def _cell_of_two_cohorts(T_hot=2900.0, T_cold=521.0, N_hot=200.0, N_cold=2.0):
    """Coke (char only, 6 cm) at T_hot and at T_cold in the middle one of three cells, its neighbours at 1000 K
    with a large heat capacity: (data, states (2, N_STATE), counts, C (3,), T (3,), G (2,))."""
    data = pl.law_data()
    states = np.array([pl.new_particle_state("coal", 0.06, T) for T in (T_hot, T_cold)])
    counts = np.array([N_hot, N_cold])
    mcp = np.array([pl.particle_cp_J_kgK_nb(data, s[:pl.N_MASSES], s[pl.STATE_T_K]) * s[:pl.N_MASSES].sum()
                    for s in states])
    C1 = float(counts @ mcp)
    T1 = float(counts @ (mcp * states[:, pl.STATE_T_K])) / C1
    return data, states, counts, mcp, np.array([1e8, C1, 1e8]), np.array([1000.0, T1, 1000.0]), np.array([600.0, 600.0])


def test_the_particles_shares_sum_to_the_cells_heat_and_stop_at_the_target():
    """Hand check of the backward Euler per particle: Q_1 = C_1 G (T_c - T_1)/(C_1 + dt G) with G the summed
    faces and T_c the neighbours' end temperature; each particle m c_p G (T_c - T_p)/(C_1 + dt G), so the shares
    sum to Q_1, a particle at T_1 takes Q_1/C_1 per unit heat capacity, and over dt none passes T_c."""
    data, states, counts, mcp, C, T, G = _cell_of_two_cohorts()
    dt = 20.0
    cond = bed_conduction(C.copy(), T, G, dt)
    Q1 = cond.heat_W[1]
    assert Q1 < 0.0                                                 # the hot-mean cell cools
    assert abs(cond.heat_W.sum()) < 1e-12 * np.abs(cond.heat_W).sum()
    G1 = G.sum()
    assert cond.rate_1_s[1] == pytest.approx(G1 / (C[1] + dt * G1), rel=1e-13)
    assert Q1 == pytest.approx(C[1] * cond.rate_1_s[1] * (cond.target_K[1] - T[1]), rel=1e-9)
    shares = mcp * cond.rate_1_s[1] * (cond.target_K[1] - states[:, pl.STATE_T_K])
    assert counts @ shares == pytest.approx(Q1, rel=1e-9)
    assert shares[1] > 0.0 > shares[0]                              # the cold coke is heated, the hot cooled
    dT = shares * dt / mcp
    assert 0.0 < dT[1] < cond.target_K[1] - states[1, pl.STATE_T_K]
    assert 0.0 > dT[0] > cond.target_K[1] - states[0, pl.STATE_T_K]


def _step_cold_coke(rate_1_s, target_K, states):
    """The cold coke cohort of :func:`_cell_of_two_cohorts` stepped 20 s in 2934 K gas of 9.8 % O2."""
    data, cls = pl.law_data(), pl.particle_class("coal")
    X = np.zeros(8)
    X[SP["O2"]], X[SP["CO2"]], X[SP["CO"]], X[SP["N2"]] = 0.0976, 0.0845, 0.1229, 0.695
    rho, mu, k, cp, diff = gasmod.properties(gasmod.solution(), 2934.0, X, ct.one_atm)
    gas = CellGas(2934.0, X, ct.one_atm, rho, mu, k, cp, 1.46, diff, rate_1_s, target_K)
    opts = LawOptions(True, 458e3, 0.33, 1, pl.WATER_BOILING_POINT_K, 4)
    out, rm = states.copy(), np.zeros(2, dtype=bool)
    step_cohorts_nb(data, cls, states, np.array([200.0, 2.0]), np.array([1]), 20.0, gas, opts, out, rm)
    return out[1, pl.STATE_T_K]


def test_cold_coke_in_a_cooling_hot_cell_is_not_driven_below_its_range():
    """The runaway of the uncertainty sweep's start (cell 8 of 160, case s002): 521 K coke in a cell whose solids'
    mean is near 2900 K and cool by conduction at -54 K/s there (-60 K/s here). The cell's mean rate Q_1/C_1 for every particle
    takes the coke below 0 K within the step (the c_p polynomial turns negative below -189 K: ModelRangeError);
    its own share heats it toward the neighbours' 1000 K, and the 2934 K gas heats it further."""
    data, states, counts, mcp, C, T, G = _cell_of_two_cohorts()
    dt = 20.0
    cond = bed_conduction(C.copy(), T, G, dt)
    mean_rate_K_s = cond.heat_W[1] / C[1]
    assert mean_rate_K_s < -50.0
    T_cold = states[1, pl.STATE_T_K]
    # the cell's mean rate for the cold cohort (what a uniform share gives it) as a rate and target of the law
    uniform_target = T_cold + mean_rate_K_s / cond.rate_1_s[1]
    with pytest.raises(ModelRangeError, match="cooled below"):
        _step_cold_coke(cond.rate_1_s[1], uniform_target, states)
    T_new = _step_cold_coke(cond.rate_1_s[1], cond.target_K[1], states)
    assert T_cold < T_new < 2934.0


def test_the_sweep_start_of_a_case_that_ran_away_stays_in_range():
    """Case s002 of validation/cases/sweeps/gasifier_uncertainty.toml at its 160 cells: the steady start's
    sweeps (a frozen start-up gas field) took a particle outside the c_p range with a uniform conduction rate;
    with each particle's own share every particle stays between 250 K and 3240 K."""
    overrides = ("numerics.gasifier_cells=160", "gasifier.main_tuyere_O2_mole_fraction=0.2594938216179697",
                 "gasifier.secondary_tuyere_Nm3_h=7.381958662317643", "gasifier.wall_htc_W_m2K=1.490854942382724",
                 "gasifier.bed_voidage=0.4205466551731417", "gasifier.liquid_slag_viscosity_Pa_s=39.26617818328949",
                 "gasifier.slag_latent_J_kg=508498.8864317539", "gasifier.bed_emissivity=0.7120657940587236",
                 "gasifier.f_h=0.3330072066805919", "gasifier.liquid_wetted_fraction=0.06482049671651373",
                 "gasifier.bed_particle_conductivity_W_mK=3.4172136340550705",
                 "geometry.size_m=[1.0118516333703298, 1.4, 3.8021564945274466]")
    sh = Shaft(params_from_scene(load_scene(GASIFIER, overrides)))
    sh.step()
    r = steady.sweep(sh, steady.START_SWEEPS)
    assert r.sweeps >= 1
    T = np.concatenate([s[c > 0.0, pl.STATE_T_K] for s, c in zip(sh.column.states, sh.column.counts.T)])
    assert T.size and 250.0 < T.min() and T.max() < 3240.0
