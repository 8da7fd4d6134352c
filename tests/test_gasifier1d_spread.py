"""The 1D gasifier's layers spread over the cells they overlap, the conservative merge of their pieces, and the
continuous exhausted-reactant limiter of the kinetics (reduced.gasifier1d.column, .gas, .model)."""

import cantera as ct
import numpy as np
import pytest
from scipy.integrate import quad
from scipy.optimize import brentq

from cdmelt.toolkit import particle_laws as pl
from cdmelt.reduced.gasifier1d import GasifierParams
from cdmelt.reduced.gasifier1d import gas as gasmod
from cdmelt.reduced.gasifier1d.column import Column, merge_pieces_nb
from cdmelt.reduced.gasifier1d.grid import build_grid

DATA = pl.law_data()
SLAG = pl.particle_class("slag")


def _slag_column(bulk_m3, voidage):
    """Layers of 1 cm slag (pure ash) spheres whose bulk volumes are ``bulk_m3``."""
    col = Column(tuple(pl.particle_class(c) for c in ("msw", "coal", "slag")))
    st = pl.new_particle_state("slag", 0.01, 300.0)
    v_one = np.pi * 0.01**3 / 6.0
    zero = np.zeros(pl.N_STATE)
    for k, b in enumerate(bulk_m3):
        col.add_layer([zero, zero, st], np.array([0.0, 0.0, b * (1.0 - voidage) / v_one]), 20.0 * k)
    return col


def test_layers_spread_over_the_cells_by_volume_share():
    """Three layers of bulk 0.7 V0, 0.3 V0 + 0.2 V1 and 0.3 V1 (V_i: cell volumes): the first lies in cell 0
    whole, the second has 0.3 V0 / (0.3 V0 + 0.2 V1) of its particles in cell 0 and the rest in cell 1, the
    third lies in cell 1. Solid fractions: (1 - eps) 1.0 = 0.6 in cell 0, (1 - eps) 0.5 = 0.3 in cell 1."""
    p = GasifierParams(n_cells=3)
    grid = build_grid(p)
    V0, V1 = grid.volume_m3[:2]
    col = _slag_column([0.7 * V0, 0.3 * V0 + 0.2 * V1, 0.3 * V1], p.bed_voidage)
    spread, solid, bulk = col.spread(grid, p.bed_voidage)
    assert list(spread.layer) == [0, 1, 1, 2] and list(spread.cell) == [0, 0, 1, 1]
    share = 0.3 * V0 / (0.3 * V0 + 0.2 * V1)
    assert spread.weight == pytest.approx([1.0, share, 1.0 - share, 1.0], rel=1e-12)
    assert solid / grid.volume_m3 == pytest.approx([0.6, 0.3, 0.0], abs=1e-12)
    assert bulk == pytest.approx(V0 + 0.5 * V1, rel=1e-12)


def _merge(states, counts, removed=None):
    states = np.ascontiguousarray(states, dtype=float)
    counts = np.asarray(counts, dtype=float)
    removed = np.zeros(counts.size, dtype=bool) if removed is None else np.asarray(removed)
    out, out_m = np.zeros((1, pl.N_STATE)), np.zeros((1, pl.N_STATE))
    n, n_m = np.zeros(1), np.zeros(1)
    merge_pieces_nb(DATA, SLAG, states, counts, removed, np.array([0, counts.size]), out, n, out_m, n_m)
    return out[0], n[0], out_m[0], n_m[0]


def test_merge_of_two_pieces_below_the_solidus_conserves_mass_and_enthalpy():
    """Equal slag pieces (same mass) at 600 K and 1200 K, 3 and 3 particles: the merged temperature T solves
    int_600^T c_p = int_T^1200 c_p with the Table 6.1 ash c_p (960 J/(kg K) at 600 K, 1136 at 1200 K: c_p rises
    with T, so T is above the mean 900 K);
    a third piece removed in the step does not count."""
    a = pl.new_particle_state("slag", 0.01, 600.0)
    b = pl.new_particle_state("slag", 0.01, 1200.0)
    gone = pl.new_particle_state("slag", 0.01, 1400.0)
    out, n, _m, n_m = _merge([a, b, gone], [3.0, 3.0, 7.0], removed=[False, False, True])
    assert n == 6.0 and n_m == 0.0
    assert out[:4] == pytest.approx(a[:4], rel=1e-14)
    c0, c1, c2 = DATA.cp_coeffs[pl.ASH]

    def cp(T):
        return c0 + c1 * T + c2 * T * T

    T_hand = brentq(lambda T: quad(cp, 600.0, T)[0] - quad(cp, T, 1200.0)[0], 600.0, 1200.0, xtol=1e-10)
    assert out[4] == pytest.approx(T_hand, abs=1e-6) and out[4] > 900.0
    H = 3.0 * pl.particle_state_enthalpy_J_nb(DATA, SLAG, a) + 3.0 * pl.particle_state_enthalpy_J_nb(DATA, SLAG, b)
    assert 6.0 * pl.particle_state_enthalpy_J_nb(DATA, SLAG, out) == pytest.approx(H, rel=1e-14)
    assert abs(out[5]) < 1e-9 * abs(H)          # the heat is in the temperature, not parked in the account


def _melting(T_K, account_J, m_solidus_kg, cp_J_kgK):
    s = pl.new_particle_state("slag", 0.01, T_K)
    s[:4] *= 0.8                                   # part of it has melted
    s[5], s[7], s[8], s[9] = account_J, m_solidus_kg, 2200.0, cp_J_kgK
    s[6] = (6.0 * m_solidus_kg / (np.pi * 2200.0)) ** (1.0 / 3.0)
    return s


def test_merge_of_melting_pieces_keeps_the_temperature_in_the_melting_range_and_the_enthalpy():
    """Melting-stage enthalpy sum m_c h_c(T_s) + m c_p0 (T - T_s) + account is linear in T: the merge gives
    T - T_s = sum N m c_p0 (T - T_s) / sum N m c_p0 (by hand: 2 x 1430 K with c_p0 1200, 1 x 1500 K with
    c_p0 1300, equal masses m: (2 * 1200 * 9 + 1300 * 79) / (2 * 1200 + 1300) = 33.59 K above 1421 K)."""
    a = _melting(1430.0, 50.0, 1.1e-3, 1200.0)
    b = _melting(1500.0, 10.0, 1.2e-3, 1300.0)
    out, n, _m, n_m = _merge([a, b], [2.0, 1.0])
    assert n == 3.0 and n_m == 0.0
    assert out[4] - 1421.0 == pytest.approx((2 * 1200 * 9 + 1300 * 79) / (2 * 1200 + 1300), rel=1e-10)
    assert out[7] == pytest.approx((2 * 1.1e-3 + 1.2e-3) / 3.0, rel=1e-14)
    assert out[5] == pytest.approx((2 * 50.0 + 10.0) / 3.0, rel=1e-6)
    H = 2.0 * pl.particle_state_enthalpy_J_nb(DATA, SLAG, a) + pl.particle_state_enthalpy_J_nb(DATA, SLAG, b)
    assert 3.0 * pl.particle_state_enthalpy_J_nb(DATA, SLAG, out) == pytest.approx(H, rel=1e-14)


def test_pieces_either_side_of_the_solidus_are_not_merged():
    """One piece still heating (1400 K), one melting: they stay two particle states, each with its count."""
    pre = pl.new_particle_state("slag", 0.01, 1400.0)
    past = _melting(1450.0, 0.0, 1.1e-3, 1200.0)
    out, n, out_m, n_m = _merge([pre, past], [4.0, 5.0])
    assert (n, n_m) == (4.0, 5.0)
    assert np.array_equal(out, pre) and np.array_equal(out_m, past)


def test_limiter_stops_a_zero_order_reaction_where_its_reactant_runs_out():
    """C6H6 steam cracking (C6H6 + 5 H2O => ..., order 0 in H2O) in 5 % C6H6, 1 % H2O, N2 at 1500 K over 0.02 s:
    the rate does not fall with the H2O, so a plain integration drives H2O negative; the limiter must stop the
    cracking when the H2O is gone, i.e. crack H2O/5 of C6H6 (water-gas shift is negligible here: < 1e-4 of
    it). The old fixed checkpoints stopped it at the checkpoint before the exhaustion (about 0.18 of the
    interval where the H2O runs out near 0.2): some 10 % too little."""
    g = gasmod.solution()
    S = gasmod.SPECIES
    X = np.zeros(8)
    X[S.index("C6H6")], X[S.index("H2O")], X[S.index("N2")] = 0.05, 0.01, 0.94
    g.TPX = 1500.0, ct.one_atm, X
    Y0, h, M = g.Y.copy(), g.enthalpy_mass, gasmod.molar_masses()
    with pytest.raises(ct.CanteraError):                       # the plain batch goes negative (react's test)
        if np.any(gasmod._batch(g, Y0, h, ct.one_atm, 0.02) < -gasmod.NEGATIVE_ROUNDOFF):
            raise ct.CanteraError("negative")
    Y = gasmod._limited_batch(g, Y0, h, ct.one_atm, 0.02, 0)
    n0, n = Y0 / M, Y / M
    assert np.all(Y >= -gasmod.NEGATIVE_ROUNDOFF)
    assert n0[S.index("C6H6")] - n[S.index("C6H6")] == pytest.approx(n0[S.index("H2O")] / 5.0, rel=1e-3)
    assert n[S.index("CO2")] < 1e-4 * n0[S.index("H2O")]


@pytest.mark.slow
def test_the_scene_reaches_a_steady_state_that_closes_its_ledgers():
    """40 cells from the ASSUMED start-up: the relative accumulation per step falls below 1e-3 for 10 steps
    (about 22000 s simulated, ~1 min), and C, H, O, N and energy close to 1e-10 over the whole march."""
    from cdmelt.validation.cases_gasifier import base_params
    from cdmelt.reduced.gasifier1d.model import solve_steady

    st = solve_steady(base_params(), strict=True)
    assert st.converged and st.residual < 1e-3
    el, en = st.shaft.ledger.run_closure()
    assert max(el.values()) < 1e-10 and en < 1e-10
