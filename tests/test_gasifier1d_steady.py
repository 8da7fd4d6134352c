"""The steady state of the 1D gasifier: the sweep (reduced.gasifier1d.life, .steady, .model start="sweep"), the
criteria (.model criterion="consecutive" / "window", .ledger.window_residual) and the cell solve without solids."""

import numpy as np
import pytest

from cdmelt.toolkit import particle_laws as pl
from cdmelt.reduced.gasifier1d import GasifierParams, Shaft
from cdmelt.reduced.gasifier1d import steady
from cdmelt.reduced.gasifier1d.ledger import steady_residual, window_residual
from cdmelt.reduced.gasifier1d.cohorts import LawOptions, particle_substeps
from cdmelt.reduced.gasifier1d.life import LIFE_TOO_LONG, FrozenGas, march_life_nb
from cdmelt.reduced.gasifier1d.model import SETTLE_STEPS, WINDOW_STEPS, run_to_steady


def _row(t_s, acc, through):
    """A ledger row whose C, H, O, N, energy and ash all accumulate ``acc`` of ``through`` flowing in (the
    fields :func:`steady_residual` and :func:`window_residual` read; rates per 20 s step)."""
    dt = 20.0
    return dict(t_s=t_s, element_accumulation=np.full(4, abs(acc) / through),
                energy_accumulation=abs(acc) / through, ash_accumulation=abs(acc) / through,
                elements_acc_kmol_s=np.full(4, acc / dt), elements_in_kmol_s=np.full(4, through / dt),
                energy_acc_W=acc / dt, heat_scale_W=through / dt, ash_acc_kg=acc, ash_scale_kg=through)


class _ScriptedShaft:
    """Stands in for :class:`reduced.gasifier1d.transient.Shaft`: each step books the next scripted row."""

    def __init__(self, accumulations, through):
        self.acc, self.through = list(accumulations), through
        self.t_s, self.k = 0.0, 0
        self.gas = type("Gas", (), {"T_K": np.zeros(3)})()

    def step(self):
        self.t_s += 20.0
        row = _row(self.t_s, self.acc[self.k], self.through[self.k])
        self.k += 1
        return row


def _removal_cycle(drift, steps):
    """Per-step accumulation of a hold-up that a discrete removal empties every 5th step: +5e-3 of the
    throughput for four steps, then -2e-2 (a cycle sums to 0), plus a constant ``drift`` per step."""
    return [drift + (-2e-2 if k % 5 == 4 else 5e-3) for k in range(steps)]


def test_window_criterion_sees_the_drift_through_discrete_removal_noise():
    """Unit throughput, a removal every 5 steps and a drift of 2e-4 per step: every step's residual is
    5.2e-3 or 1.98e-2 (> 1e-3), so the consecutive criterion never holds; a window of whole cycles (30 steps)
    sums to 30 x 2e-4, window residual 2e-4 < 1e-3, steady at step 30 exactly. With a drift of 2e-3 the window gives
    2e-3 and never holds: a criterion that summed |acc| per step (5.2e-3 ... ) or took the per-step values would
    fail one of these."""
    assert WINDOW_STEPS % 5 == 0                        # whole removal cycles
    n = 200
    ones = [1.0] * n
    st = run_to_steady(_ScriptedShaft(_removal_cycle(2e-4, n), ones), 20.0 * n, 1e-3, criterion="window")
    assert st.converged and st.steps == WINDOW_STEPS
    assert st.residual == pytest.approx(2e-4, rel=1e-9)
    assert np.all(np.isnan(st.history[:WINDOW_STEPS - 1, 2]))
    st = run_to_steady(_ScriptedShaft(_removal_cycle(2e-4, n), ones), 20.0 * n, 1e-3, criterion="consecutive")
    assert not st.converged and st.steps == n
    st = run_to_steady(_ScriptedShaft(_removal_cycle(2e-3, n), ones), 20.0 * n, 1e-3, criterion="window")
    assert not st.converged and st.residual == pytest.approx(2e-3, rel=1e-9)


def test_window_residual_is_the_summed_accumulation_over_the_summed_throughput():
    """Throughputs 1, 3 with accumulations +4e-3, -1e-3 (relative per step 4e-3 and 3.3e-4): the window
    gives |4e-3 - 1e-3| / (1 + 3) = 7.5e-4, not the mean of the per-step ratios (2.2e-3 for |.|, 1.8e-3
    signed). The consecutive criterion: steady once SETTLE_STEPS steps in a row are below the tolerance."""
    rows = [_row(20.0, 4e-3, 1.0), _row(40.0, -1e-3, 3.0)]
    assert window_residual(rows) == pytest.approx(7.5e-4, rel=1e-12)
    acc = [5e-3] * 7 + [5e-4] * (SETTLE_STEPS - 1) + [2e-3] + [5e-4] * 40
    st = run_to_steady(_ScriptedShaft(acc, [1.0] * len(acc)), 20.0 * len(acc), 1e-3)
    assert st.converged and st.steps == 7 + SETTLE_STEPS + SETTLE_STEPS
    assert st.residual == pytest.approx(5e-4, rel=1e-12)


def test_window_of_one_step_is_the_step_residual_of_the_shaft():
    """On the shaft's own ledger rows (12 steps from the start-up, accumulating strongly), the window
    residual of a single row equals the per-step residual: same quantities, same scales (rates x dt)."""
    sh = Shaft(GasifierParams())
    rows = [sh.step() for _ in range(12)]
    for row in rows:
        assert window_residual([row]) == pytest.approx(steady_residual(row), rel=1e-12)
    assert window_residual(rows) > 1e-3


def test_cell_without_solids_solves_as_the_general_cell_to_the_bit():
    """A freeboard cell (no cohorts) is solved by the shortcut that takes its T-independent flows once: its
    residual at trial temperatures and its full result at a root must be the general evaluation's, bit for
    bit (the steady march amplifies any difference)."""
    sh = Shaft(GasifierParams())
    sh.step()
    i = sh.grid.n - 1
    F_in, H_in, X = sh.gas.mass_flow_kg_s[i - 1], float(sh.gas.enthalpy_flow_W[i - 1]), sh.gas.X[i]
    none = np.zeros(0, dtype=np.int64)
    cohorts = [(s, np.zeros(0), none, none) for s in sh.column.states]
    solver, dt = sh.solver, sh.params.dt_s
    shortcut = solver._evaluate_without_solids(i, F_in, H_in, X)
    for T in (300.0, 900.0, float(sh.gas.T_K[i]), 2500.0):
        general = solver._evaluate(i, T, F_in, H_in, X, cohorts, dt, None, None, 0.0)[0]
        assert shortcut(T) == general
    T = float(sh.gas.T_K[i])
    r_general, full_general = solver._evaluate(i, T, F_in, H_in, X, cohorts, dt, None, None, 0.0, trial=False)
    rho_general = solver.g.density
    r_short, full_short = shortcut(T, trial=False)
    assert r_short == r_general and solver.g.density == rho_general     # the gas left as the kinetics takes it
    np.testing.assert_array_equal(_flat(full_short), _flat(full_general))


def _flat(values):
    """The floats of a nested tuple of scalars and arrays, in order."""
    if isinstance(values, tuple):
        return np.concatenate([_flat(v) for v in values])
    return np.ravel(np.asarray(values, dtype=float))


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
    frozen = FrozenGas(g.T_K, X_before, np.ascontiguousarray(g.X), np.ascontiguousarray(g.props),
                       np.ascontiguousarray(g.diff_m2_s), sh.conduction_rate_1_s, sh.conduction_target_K,
                       p.pressure_Pa)
    opts = LawOptions(p.film_diffusion, p.slag_latent_J_kg, p.f_h, sh.mode, pl.WATER_BOILING_POINT_K,
                      particle_substeps(p.dt_s, p.particle_substep_s))
    states, counts, age, _V, status = march_life_nb(
        sh.data, sh.classes, np.ascontiguousarray(sh.feed_state), sh.feed_rate_1_s * p.dt_s, cum, p.bed_voidage, V,
        frozen, p.dt_s, opts, 1, 100)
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
    from cdmelt.validation.cases_gasifier import base_params
    from cdmelt.reduced.gasifier1d.model import solve_steady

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


@pytest.mark.slow
def test_window_criterion_from_the_swept_start_reaches_the_reference_steady_state():
    """Swept start and window criterion against the start-up march and the consecutive criterion (the
    reference), 40 cells (~80 s), each state as the means over the steps its criterion judged: tap within 2 K,
    gas at the tuyeres and exit gas within 5 K, tapping rate within 1 %, bed surface within one cell; the
    window residual below the tolerance; the ledger closes."""
    from cdmelt.validation.cases_gasifier import base_params
    from cdmelt.reduced.gasifier1d.run import run_steady

    p = base_params()
    ref, _ = run_steady(p)
    new, st = run_steady(p, start="sweep", criterion="window")
    assert st.converged and st.residual < p.steady_tol
    a, b = ref.metrics, new.metrics
    assert b["slag_tap_T_K"][0] == pytest.approx(a["slag_tap_T_K"][0], abs=2.0)
    assert b["gas_T_bottom_K"][0] == pytest.approx(a["gas_T_bottom_K"][0], abs=5.0)
    assert b["gas_T_exit_K"][0] == pytest.approx(a["gas_T_exit_K"][0], abs=5.0)
    assert b["slag_tap_kg_h"][0] == pytest.approx(a["slag_tap_kg_h"][0], rel=1e-2)
    assert abs(b["bed_surface_m"][0] - a["bed_surface_m"][0]) < (p.height_m - p.main_tuyere_height_m) / p.n_cells
    assert max(b["element_closure"].values()) < 1e-10 and b["energy_closure"] < 1e-10


def test_step_without_the_freeboard_steps_the_bed_exactly():
    """40 steps of the reacting scene's start-up without the freeboard against 40 full ones: the column, the
    liquid hold-up and the gas of every cell up to the margin above the bed are the same to the bit (nothing
    below depends on the freeboard), and the accumulations the steps return are the booked ones to the bit."""
    from cdmelt.reduced.gasifier1d.transient import FREEBOARD_MARGIN

    runs = []
    for freeboard in (True, False):
        sh = Shaft(GasifierParams())
        rows = [sh.step(freeboard=freeboard) for _ in range(40)]
        runs.append((sh, rows))
    (a, rows_a), (b, rows_b) = runs
    for c in range(3):
        np.testing.assert_array_equal(a.column.states[c], b.column.states[c])
    np.testing.assert_array_equal(a.column.counts, b.column.counts)
    np.testing.assert_array_equal(a.holdup.mass_kg(), b.holdup.mass_kg())
    top = int(a.column.spread(a.grid, a.params.bed_voidage)[0].cell.max())
    assert top + 1 + FREEBOARD_MARGIN < a.grid.n                  # a freeboard was left out
    np.testing.assert_array_equal(a.gas.T_K[:top + 1 + FREEBOARD_MARGIN], b.gas.T_K[:top + 1 + FREEBOARD_MARGIN])
    for ra, rb in zip(rows_a, rows_b):
        for key in ("elements_acc_kmol_s", "elements_in_kmol_s", "energy_acc_W", "ash_acc_kg", "ash_scale_kg"):
            np.testing.assert_array_equal(ra[key], rb[key])
    assert len(b.ledger.rows) == 0 and len(a.ledger.rows) == 40


def test_relaxed_start_reaches_a_state_that_stays():
    """The relaxed start (sweeps, relax rounds, steps without the freeboard) and the window criterion on the
    scene; then 300 more full steps (6000 s, over two slag residence times): the tap temperature moves by
    less than 0.5 K, the slag particles' and the coal hold-ups by less than 0.1 %, and no step accumulates more
    than the tolerance; the ledger of the judged steps closes. (Measured: 0.016 K, 7.8e-5, 3.0e-5, steps up to
    1.7e-4. From the swept start the criterion is met by chance after 187 steps with the slag hold-up 0.8 %
    short of the converged one, and this fails: 0.47 %, coal 0.25 %, a step accumulating 8.7e-3.)"""
    from cdmelt.validation.cases_gasifier import base_params
    from cdmelt.reduced.gasifier1d.model import solve_steady

    p = base_params()
    st = solve_steady(p, start="relaxed", criterion="window")
    assert st.converged and st.residual < p.steady_tol
    sh = st.shaft
    el, en = sh.ledger.run_closure()
    assert max(el.values()) < 1e-10 and en < 1e-10
    tap = np.mean([r["energy_terms_W"]["slag_tap"] for r in sh.ledger.rows[-WINDOW_STEPS:]])
    T_tap = sh.liquid.tap_T_K
    held = sh.column.masses_kg()
    later = [sh.step() for _ in range(300)]
    assert max(steady_residual(r) for r in later) < p.steady_tol
    assert abs(sh.liquid.tap_T_K - T_tap) < 0.5
    moved = sh.column.masses_kg()
    assert moved[2].sum() == pytest.approx(held[2].sum(), rel=1e-3)   # slag particles
    assert moved[1].sum() == pytest.approx(held[1].sum(), rel=1e-3)   # coal
    assert np.mean([r["energy_terms_W"]["slag_tap"] for r in later[-WINDOW_STEPS:]]) == pytest.approx(tap, rel=1e-2)


def test_sweep_stops_where_no_life_ends_and_keeps_the_shaft():
    """In a gas field too cold for anything to burn or melt (every cell at 400 K) no feed layer's life ends:
    the sweep stops before its first life and leaves the column as it was (the march then takes it on), without raising."""
    sh = Shaft(GasifierParams())
    sh.step()
    sh.gas = sh.gas._replace(T_K=np.full(sh.grid.n, 400.0))
    counts, fed = sh.column.counts.copy(), sh.column.fed_t_s.copy()
    result = steady.sweep(sh, 3)
    assert result.sweeps == 0
    np.testing.assert_array_equal(sh.column.counts, counts)
    np.testing.assert_array_equal(sh.column.fed_t_s, fed)


def test_older_layers_are_replaced_by_the_life_oldest_first_and_the_young_kept():
    """steady._replace_older with a life of ages 1, 2, 2, 3, 5 (steps; two sub-layers at age 2) and a column of
    layers 1-4 steps old: the layers older than 2 steps are replaced by the life's sub-layers of ages 5 and 3,
    oldest (bottom) first, fed at t - age dt; the life's young ages are dropped and the column's layers of 1 and 2
    steps kept in their order above them; 0 replaces the whole column by the life."""
    sh = Shaft(GasifierParams())
    for _ in range(4):
        sh.step()
    dt, t = sh.params.dt_s, sh.t_s
    ages_col = (t - sh.column.fed_t_s) / dt
    young = ages_col <= 2.0 + 1e-9
    kept = [s[young].copy() for s in sh.column.states]
    age = np.array([1, 2, 2, 3, 5])
    states = np.arange(5 * 3 * pl.N_STATE, dtype=float).reshape(5, 3, pl.N_STATE)
    cnt = np.arange(15, dtype=float).reshape(5, 3) + 1.0
    steady._replace_older(sh, states, cnt, age, 2)
    col = sh.column
    n_old = 2
    np.testing.assert_array_equal(col.fed_t_s[:n_old], [t - 5 * dt, t - 3 * dt])
    np.testing.assert_array_equal(col.counts[:n_old], cnt[[4, 3]])
    for c in range(3):
        np.testing.assert_array_equal(col.states[c][:n_old], states[[4, 3], c])
        np.testing.assert_array_equal(col.states[c][n_old:], kept[c])
    assert np.all(np.diff(col.fed_t_s) >= 0.0)                       # bottom (oldest) first
    steady._replace_older(sh, states, cnt, age, 0)
    np.testing.assert_array_equal(col.fed_t_s, t - np.array([5, 3, 2, 2, 1]) * dt)
    np.testing.assert_array_equal(col.counts, cnt[[4, 3, 1, 2, 0]])  # an age's sub-layers keep their order
