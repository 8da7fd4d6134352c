"""The steady sweep of the 1D gasifier (reduced.gasifier1d.life, .steady, .model start="sweep")."""

import numpy as np
import pytest

from toolkit import particle_laws as pl
from reduced.gasifier1d import GasifierParams, Shaft
from reduced.gasifier1d import steady
from reduced.gasifier1d.life import LIFE_TOO_LONG, march_life_nb


def test_life_march_takes_the_feed_layer_step_exactly_as_the_transient():
    """One step of the life march in the gas the transient's cohorts saw (its temperatures, properties and
    conduction rates of step n + 1, the mole fractions of step n that its uncoupled cohorts take, the implicit
    ones of step n + 1 for those that take gas from their char) must give
    the fed layer's sub-layers of that step: same cells (by the bulk volume below it), same states and
    counts, to round-off. A life march that placed, stepped or merged a layer otherwise would fail."""
    sh = Shaft(GasifierParams())
    for _ in range(12):
        sh.step()
    p = sh.params
    X_before = sh.gas.X.copy()
    V = steady._total_bulk_m3(sh)
    t_fed = sh.t_s
    sh.step()
    col = sh.column
    mine = np.flatnonzero(col.fed_t_s == t_fed)
    assert mine.size >= 1
    cum = np.concatenate([[0.0], np.cumsum(sh.grid.volume_m3)])
    g = sh.gas
    states, counts, age, _V, status = march_life_nb(
        sh.data, sh.classes, np.ascontiguousarray(sh.feed_state), sh.feed_rate_1_s * p.dt_s, cum, p.bed_voidage, V,
        g.T_K, X_before, np.ascontiguousarray(g.X), np.ascontiguousarray(g.props), np.ascontiguousarray(g.diff_m2_s),
        sh.conduction_K_s, p.pressure_Pa, p.dt_s, p.film_diffusion, p.slag_latent_J_kg, p.f_h, sh.mode,
        pl.WATER_BOILING_POINT_K, 1, 100)
    assert status == LIFE_TOO_LONG                          # one step asked for, the layer still alive
    assert list(age) == [1] * mine.size
    np.testing.assert_allclose(counts, col.counts[mine], rtol=1e-10, atol=0.0)
    for c in range(3):
        np.testing.assert_allclose(states[:, c], col.states[c][mine], rtol=1e-10, atol=1e-300)


@pytest.mark.slow
def test_swept_start_marches_to_the_time_marched_steady_state():
    """The swept start (then the unchanged march) against the march from the start-up, 40 cells (~80 s):
    tap within 2 K, lowest gas within 5 K, exit gas within 5 K, bed surface within one cell, coal hold-up
    within 1 %; both ledgers close."""
    from validation.cases_gasifier import base_params
    from reduced.gasifier1d.model import solve_steady

    p = base_params()
    ref = solve_steady(p, strict=True)
    new = solve_steady(p, strict=True, start="sweep")
    a, b = ref.shaft, new.shaft
    assert b.liquid.tap_T_K == pytest.approx(a.liquid.tap_T_K, abs=2.0)
    assert b.gas.T_K[0] == pytest.approx(a.gas.T_K[0], abs=5.0)
    assert b.gas.T_out_K[-1] == pytest.approx(a.gas.T_out_K[-1], abs=5.0)
    assert abs(b.bed_surface_m - a.bed_surface_m) < (p.height_m - p.main_tuyere_height_m) / p.n_cells
    assert b.column.masses_kg()[1].sum() == pytest.approx(a.column.masses_kg()[1].sum(), rel=1e-2)
    for st in (ref, new):
        el, en = st.shaft.ledger.run_closure()
        assert max(el.values()) < 1e-10 and en < 1e-10
