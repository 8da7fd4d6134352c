"""Speed of the reduced 1D shaft gasifier (reduced.gasifier1d) on the scene validation/cases/gasifier.toml.

1. The numba kernels are compiled (or loaded from cache) by a 1-step warm-up run, not timed.
2. Start-up with recycling from the ASSUMED coke bed to 5000 s (the thesis's initiation period).
3. 600 s with and 600 s without recycling from that state (target: under 1 minute each).
4. A long run with recycling to 24000 s (past the thesis's 5600 s): wall time and the per-step cost.
5. Steady state (reduced.gasifier1d.model.solve_steady), the transient marched until steady by one of two criteria
   with the tolerance 1e-3 (model.py docstring): "consecutive" (the relative accumulation per step below it for
   10 consecutive steps: the reference) or "window" (the accumulation summed, signed, over the last 30 steps
   relative to the throughput over them below it: a statistically steady state); (a) from the ASSUMED start-up
   bed, (b) from the swept start of reduced.gasifier1d.steady (start="sweep"), (c) from the relaxed start
   (start="relaxed": the sweeps, then steady.relax and steps without the freeboard), each with both criteria. Wall
   times (start included) against the target of 5 s, their ratios to the reference (same run), and the
   steady states side by side (means over the steps each criterion judged), printed.

Usage::

    PYTHONPATH=. NUMBA_NUM_THREADS=1 python benchmarks/bench_gasifier1d.py \\
        [spread | relax | converge | gridsteady | gridorders | grid]

writes benchmarks/results/gasifier1d_timing.csv and prints it; ``spread`` instead solves the steady state
(window criterion) from the swept and the relaxed start after 1 to 12 sweeps, the distribution rather than one
draw (benchmarks/results/gasifier1d_steady_spread.csv); ``relax`` compares the relaxed start's rounds
(benchmarks/results/gasifier1d_relax_study.csv); ``converge`` marches 3000 steps from the swept start to show
the march converging (benchmarks/results/gasifier1d_converged.csv); ``gridsteady`` solves the steady state at
40, 80, 160 and 320 cells, with the main-tuyere gas over the scene's blast height and all into the bottom cell,
with the observed orders (benchmarks/results/gasifier1d_grid_steady.csv and .md); ``grid`` instead runs
the grid study of the start-up: 40, 80
and 160 cells, without and with the bed conduction (reduced.gasifier1d.conduction); start-up with recycling to
5600 s, means +- std over 5000-5600 s (the thesis's window), and with the conduction each run then continued to
its steady state; into benchmarks/results/gasifier1d_grid.csv (one process, one run at a time).
"""

from __future__ import annotations

import csv
import os
import platform
import sys
import time
from pathlib import Path

import numpy as np

from cdmelt.reduced.gasifier1d.model import SETTLE_STEPS, solve_steady
from cdmelt.reduced.gasifier1d.run import Series, run_shaft, run_steady, window_metrics
from cdmelt.reduced.gasifier1d.transient import Shaft, branch
from cdmelt.toolkit.errors import CdmeltError
from cdmelt.validation.cases_gasifier import LONG_T_END_S, base_params

RESULTS = Path(__file__).parent / "results"


def main() -> None:
    params = base_params()
    warm = Shaft(params)
    warm.step()
    rows = []

    def timed(label, sh, t_end):
        n0, t0 = sh.steps, time.perf_counter()
        run_shaft(sh, t_end)
        wall = time.perf_counter() - t0
        rows.append(dict(run=label, simulated_s=t_end, steps=sh.steps - n0, wall_s=round(wall, 3),
                         ms_per_step=round(1e3 * wall / max(sh.steps - n0, 1), 2), layers_at_end=sh.column.n_layers))

    sh = Shaft(params)
    timed("start-up with recycling, 0-5000 s", sh, 5000.0)
    r, nr = branch(sh), branch(sh, slag_recycle_kg_h=0.0)
    timed("with recycling, 5000-5600 s", r, 5600.0)
    timed("without recycling, 5000-5600 s", nr, 5600.0)
    timed(f"with recycling, 5600-{LONG_T_END_S:.0f} s", r, LONG_T_END_S)
    states = {}
    for start, criterion, label in (
            ("startup", "consecutive", "steady state, start-up, consecutive criterion (reference)"),
            ("sweep", "consecutive", "steady state, swept start, consecutive criterion"),
            ("startup", "window", "steady state, start-up, window criterion"),
            ("sweep", "window", "steady state, swept start, window criterion"),
            ("relaxed", "consecutive", "steady state, relaxed start, consecutive criterion"),
            ("relaxed", "window", "steady state, relaxed start, window criterion")):
        series = Series()
        st = solve_steady(params, start=start, criterion=criterion, on_step=series.record)
        states[start, criterion] = (st, window_metrics(series, st.settle_steps * params.dt_s * (1.0 - 1e-9)))
        steps = st.start_steps + st.steps        # the start's (sweeps, relaxation) and the march's
        rows.append(dict(run=f"{label} (reached at {st.t_steady_s:.0f} s; target: < 5 s wall)",
                         simulated_s=st.shaft.t_s, steps=steps, wall_s=round(st.wall_time_s, 3),
                         ms_per_step=round(1e3 * st.wall_time_s / max(steps, 1), 2),
                         layers_at_end=st.shaft.column.n_layers))
    ref = states["startup", "consecutive"]
    for key, (st, _m) in states.items():
        print(f"{key[0]:8s} {key[1]:12s}: {st.start_steps:4d} + {st.steps:5d} steps, {st.wall_time_s:7.2f} s wall, "
              f"{st.wall_time_s / ref[0].wall_time_s:.3f} of the reference; residual {st.residual:.3g}")
    print(f"{'':20s}" + "".join(f"{s[0] + '/' + s[1]:>24s}" for s in states))
    for q in ("slag_tap_T_K", "gas_T_bottom_K", "gas_T_exit_K", "slag_tap_kg_h", "bed_surface_m", "holdup_liquid_kg",
              "holdup_slag_kg", "holdup_msw_kg", "holdup_coal_kg", "steady_residual"):
        print(f"{q:20s}" + "".join(f"{m[q][0]:24.6g}" for _st, m in states.values()))
    for key, (st, _m) in states.items():
        el, en = st.shaft.ledger.run_closure()
        print(f"{key}: ledger closure elements {max(el.values()):.2g}, energy {en:.2g}")
    relaxed = states["relaxed", "window"][0].shaft    # the cost of a step at the steady state, with and without
    for freeboard in (True, False):                  # the freeboard (reduced.gasifier1d.transient)
        n0, t0 = relaxed.steps, time.perf_counter()
        for _ in range(30):
            relaxed.step(freeboard=freeboard)
        wall = time.perf_counter() - t0
        rows.append(dict(run=f"30 steps at the steady state {'with' if freeboard else 'without'} the freeboard",
                         simulated_s=relaxed.t_s, steps=relaxed.steps - n0, wall_s=round(wall, 3),
                         ms_per_step=round(1e3 * wall / 30, 2), layers_at_end=relaxed.column.n_layers))
    _write(rows, "gasifier1d_timing.csv", f"{os.cpu_count()} cores on the machine")


SPREAD_SWEEPS = (1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12)
"""Sweeps of the starts of :func:`spread` and :func:`relax_study` (the scene's default is steady.START_SWEEPS)."""
STATE = ("slag_tap_T_K", "gas_T_bottom_K", "gas_T_exit_K", "slag_tap_kg_h", "bed_surface_m", "holdup_liquid_kg",
         "holdup_slag_kg", "holdup_coal_kg")


def _steady_from(params, start, sweeps, relax=None):
    """solve_steady (window criterion) from ``start`` with ``sweeps`` sweeps (and the relax rounds, steps and mean
    ``relax``): a row of steps, wall time and the state (means over the judged window)."""
    series = Series()
    options = {} if relax is None else {"relax": tuple(relax)}
    st = solve_steady(params, start=start, criterion="window", on_step=series.record, sweeps=sweeps, **options)
    m = window_metrics(series, st.settle_steps * params.dt_s * (1.0 - 1e-9))
    return dict(start=start, sweeps=sweeps, relax="" if relax is None else "x".join(map(str, relax)),
                converged=st.converged, start_steps=st.start_steps, march_steps=st.steps,
                wall_s=round(st.wall_time_s, 2), **{q: round(m[q][0], 3) for q in STATE})


def _write(rows, name, note, cells="40 cells"):
    RESULTS.mkdir(parents=True, exist_ok=True)
    path = RESULTS / name
    with open(path, "w", newline="") as fh:
        fh.write(f"# {platform.processor() or platform.machine()}, one thread, dt 20 s, {cells}; {note}\n")
        w = csv.DictWriter(fh, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    print(path.read_text())


def _summary(rows, label):
    walls = np.array([r["wall_s"] for r in rows])
    print(f"{label}: wall to the steady state median {np.median(walls):.2f} s, range {walls.min():.2f}-"
          f"{walls.max():.2f} s; under 5 s in {int((walls < 5.0).sum())} of {walls.size}", flush=True)


def spread() -> None:
    """Steady state (window criterion) from the swept and the relaxed start after SPREAD_SWEEPS sweeps: how far
    the march from the swept start is left to where the sweeps happen to stop (reduced.gasifier1d.steady), and
    how far the relaxed start is."""
    params = base_params()
    Shaft(params).step()                          # compile or load the kernels
    rows = []
    for start in ("relaxed", "sweep"):
        part = []
        for n in SPREAD_SWEEPS:
            part.append(_steady_from(params, start, n))
            print(part[-1], flush=True)
        _summary(part, start)
        rows += part
    _write(rows, "gasifier1d_steady_spread.csv", "steady state by the window criterion from the swept or relaxed "
           "start after `sweeps` sweeps; wall_s includes the start; state: means over the 30 judged steps")


RELAX_STUDY = ((2, 60, 20), (6, 30, 15), (10, 15, 8), (15, 10, 5))
"""(rounds, steps, mean steps) of steady.relax compared by :func:`relax_study`."""


def relax_study() -> None:
    """The relaxed start's rounds, steps and averaged steps (RELAX_STUDY) from SPREAD_SWEEPS sweeps."""
    params = base_params()
    Shaft(params).step()
    rows = []
    for relax in RELAX_STUDY:
        part = [_steady_from(params, "relaxed", n, relax) for n in SPREAD_SWEEPS]
        _summary(part, f"relax {relax}")
        rows += part
    _write(rows, "gasifier1d_relax_study.csv", "relaxed start: relax = rounds x steps x averaged steps "
           "(reduced.gasifier1d.steady.relax); window criterion; wall_s includes the start")


CONVERGE_STEPS = 3000
"""Full steps of :func:`converge` from the swept start."""


def converge() -> None:
    """March from the swept start (8 sweeps) for CONVERGE_STEPS full steps: the step and window residuals and the
    slow inventories every 50 steps, to show that the march converges to a state that repeats itself (the steady
    state the criteria measure the distance from) and how fast."""
    from cdmelt.reduced.gasifier1d.ledger import steady_residual, window_residual
    from cdmelt.reduced.gasifier1d.model import WINDOW_STEPS, starting_shaft

    params = base_params()
    sh = starting_shaft(params, "sweep")
    booked, rows = [], []
    t0 = time.perf_counter()
    for k in range(1, CONVERGE_STEPS + 1):
        booked.append(sh.step())
        if k % 50 == 0:
            held = sh.column.masses_kg().sum(axis=1)
            rows.append(dict(step=k, t_s=sh.t_s, step_residual=float(f"{steady_residual(booked[-1]):.3g}"),
                             window_residual=float(f"{window_residual(booked[-WINDOW_STEPS:]):.3g}"),
                             slag_tap_T_K=round(sh.liquid.tap_T_K, 3), gas_T_bottom_K=round(sh.gas.T_K[0], 3),
                             holdup_slag_kg=round(held[2], 4), holdup_coal_kg=round(held[1], 4),
                             holdup_liquid_kg=round(float(sh.holdup.mass_kg().sum()), 4),
                             wall_s=round(time.perf_counter() - t0, 1)))
            print(rows[-1], flush=True)
    _write(rows, "gasifier1d_converged.csv", f"full march from the swept start ({CONVERGE_STEPS} steps); residuals "
           "as reduced.gasifier1d.ledger (step, and window of 30)")


def _zone_views(grid, profiles):
    """Grid-independent views of the combustion zone from gas profiles (rows: steps): gas over the lowest 0.1 m
    of the bed (volume mean), the hottest gas and its height; means over the rows."""
    low = grid.z_hi_m <= grid.z_lo_m[0] + 0.1 + 1e-9
    w = grid.volume_m3 * low
    return (round(float(np.mean(profiles @ w / w.sum())), 1), round(float(np.mean(profiles.max(axis=1))), 1),
            round(float(np.mean(grid.z_m[profiles.argmax(axis=1)])), 3))


def _grid_row(sh, series, window_s, n_cells, conduction, state, wall):
    m = window_metrics(series, window_s)
    el, en = sh.ledger.run_closure()
    a = series.arrays()
    acc = a["steady_residual"][a["t_s"] > a["t_s"][-1] - window_s]
    k = acc.size
    low, peak, z_peak = _zone_views(sh.grid, np.array(series.profiles_T[-k:]))
    return dict(n_cells=n_cells, bed_conduction=conduction, state=state,
                gas_T_lowest_10cm_K=low, gas_T_peak_K=peak, z_peak_m=z_peak,
                tap_T_K=round(m["slag_tap_T_K"][0], 1), tap_T_std_K=round(m["slag_tap_T_K"][1], 1),
                gas_T_bottom_K=round(m["gas_T_bottom_K"][0], 1), gas_T_bottom_std_K=round(m["gas_T_bottom_K"][1], 1),
                gas_T_bed_surface_K=round(m["gas_T_bed_surface_K"][0], 1),
                gas_T_freeboard_K=round(m["gas_T_freeboard_K"][0], 1), gas_T_exit_K=round(m["gas_T_exit_K"][0], 1),
                tap_kg_h=round(m["slag_tap_kg_h"][0], 2), holdup_liquid_kg=round(m["holdup_liquid_kg"][0], 2),
                holdup_coal_kg=round(m["holdup_coal_kg"][0], 2), bed_surface_m=round(m["bed_surface_m"][0], 3),
                step_accumulation_median=float(f"{np.median(acc):.3g}"),
                step_accumulation_max=float(f"{np.max(acc):.3g}"),
                closure_max=float(f"{max(max(el.values()), en):.2g}"), wall_s=round(wall, 1))


GRID_CELLS = (40, 80, 160, 320)
GRID_STARTS = ("relaxed", "sweep")
"""Starts the steady grid study tries in order (model.starting_shaft): the steady state is the march's whichever
start reaches it; a start whose life march leaves a particle law's range is reported and the next one tried."""
RICHARDSON = (("tap_T_K", "tap T [K]"), ("gas_T_peak_K", "hottest gas [K]"),
              ("gas_T_lowest_10cm_K", "gas, lowest 0.1 m [K]"), ("bed_surface_m", "bed surface [m]"))


def observed_order(f_coarse, f_medium, f_fine):
    """Observed order of convergence of three solutions on grids refined by 2: log(|f1 - f2| / |f2 - f3|) / log 2
    (nan where the finer difference is zero)."""
    d1, d2 = abs(f_coarse - f_medium), abs(f_medium - f_fine)
    return float(np.log(d1 / d2) / np.log(2.0)) if d2 > 0.0 and d1 > 0.0 else float("nan")


def grid_steady() -> None:
    """The steady state (window criterion) at GRID_CELLS cells with the main-tuyere gas entering over the scene's
    ``main_tuyere_blast_height_m`` and, for comparison, all into the bottom cell (0 m); the grid-independent views
    of the combustion zone (:func:`_zone_views`: gas over the lowest 0.1 m, the hottest gas and its height) beside
    the cell values; the observed orders (:func:`observed_order`) of each grid triplet into
    gasifier1d_grid_steady.md."""
    rows = []
    blast = base_params().main_tuyere_blast_height_m
    for height in (blast, 0.0):
        for n_cells in GRID_CELLS:
            params = base_params(n_cells=n_cells, main_tuyere_blast_height_m=height)
            Shaft(params).step()
            failed = []
            for start in GRID_STARTS:
                try:
                    r, st = run_steady(params, start=start, criterion="window")
                    break
                except CdmeltError as exc:
                    failed.append(f"{start}: {str(exc).split(';')[0]}")
            else:
                rows.append(dict(blast_height_m=height, n_cells=n_cells, converged=False, start="",
                                 failed_starts=" | ".join(failed)))
                print(rows[-1], flush=True)
                continue
            m = r.metrics
            k = st.settle_steps
            low, peak, z_peak = _zone_views(r.shaft.grid, np.array(r.series.profiles_T[-k:]))
            rows.append(dict(blast_height_m=height, n_cells=n_cells, converged=st.converged, start=start,
                             failed_starts=" | ".join(failed), window_residual=float(f"{st.residual:.3g}"),
                             start_steps=st.start_steps, march_steps=st.steps, wall_s=round(st.wall_time_s, 1),
                             tap_T_K=round(m["slag_tap_T_K"][0], 1), gas_T_lowest_10cm_K=low, gas_T_peak_K=peak,
                             z_peak_m=z_peak, gas_T_bottom_cell_K=round(m["gas_T_bottom_K"][0], 1),
                             gas_T_bed_surface_K=round(m["gas_T_bed_surface_K"][0], 1),
                             gas_T_freeboard_K=round(m["gas_T_freeboard_K"][0], 1),
                             gas_T_exit_K=round(m["gas_T_exit_K"][0], 1), tap_kg_h=round(m["slag_tap_kg_h"][0], 1),
                             holdup_liquid_kg=round(m["holdup_liquid_kg"][0], 1),
                             holdup_coal_kg=round(m["holdup_coal_kg"][0], 2),
                             bed_surface_m=round(m["bed_surface_m"][0], 3)))
            print(rows[-1], flush=True)
    fields = list(max(rows, key=len))
    rows = [{f: r.get(f, "") for f in fields} for r in rows]
    _write(rows, "gasifier1d_grid_steady.csv", "steady state, window criterion, from the first of the starts "
           f"{', '.join(GRID_STARTS)} that runs; means over the 30 judged steps; gas_T_lowest_10cm_K, gas_T_peak_K, "
           "z_peak_m: grid-independent views (bench _zone_views); blast_height_m: main_tuyere_blast_height_m",
           cells=f"{', '.join(map(str, GRID_CELLS))} cells")
    _write_grid_orders(rows)


def _write_grid_orders(rows):
    """gasifier1d_grid_steady.md: the sequences and the observed order of each triplet of grids (rows: those of
    gasifier1d_grid_steady.csv); a triplet with a state that did not meet the window criterion is marked *."""
    lines = ["# gasifier1d steady grid study", "",
             "Command (one process, single-threaded):", "",
             "    PYTHONPATH=. NUMBA_NUM_THREADS=1 python benchmarks/bench_gasifier1d.py gridsteady", "",
             "writes `gasifier1d_grid_steady.csv` (all columns) and this page (`gridorders` rewrites the page from",
             "the csv). Scene `validation/cases/gasifier.toml`, dt 20 s, steady state by the window criterion;",
             "values: means over the 30 judged steps. Observed order p = log(|f1 - f2| / |f2 - f3|) / log 2 over",
             "cells N, 2N, 4N, with the differences f1 - f2, f2 - f3 (p means nothing where they change sign).",
             "What converges and what does not, and why: `docs/notes/gasifier1d.md`, section `grid`.", ""]
    for height in dict.fromkeys(float(r["blast_height_m"]) for r in rows):
        sel = {int(r["n_cells"]): r for r in rows if float(r["blast_height_m"]) == height}
        what = "all into the bottom cell" if height == 0.0 else f"over {height:g} m above the tuyeres"
        lines += [f"## main-tuyere gas {what} (main_tuyere_blast_height_m = {height:g})", "",
                  "| cells | steady (window residual) | start | " + " | ".join(label for _k, label in RICHARDSON) + " |",
                  "|---" * (3 + len(RICHARDSON)) + "|"]
        for n in GRID_CELLS:
            r = sel.get(n, {})
            if r.get("start"):
                steady = f"{'yes' if str(r['converged']) == 'True' else 'no'} ({r['window_residual']})"
                start = r["start"] + (f" (failed: {r['failed_starts']})" if r["failed_starts"] else "")
                lines.append(f"| {n} | {steady} | {start.replace('|', '/')} | "
                             + " | ".join(str(r[key]) for key, _l in RICHARDSON) + " |")
            else:
                lines.append(f"| {n} | no | failed: {r.get('failed_starts', 'not run').replace('|', '/')} | "
                             + " | ".join("-" for _ in RICHARDSON) + " |")
        for a, b, c in zip(GRID_CELLS, GRID_CELLS[1:], GRID_CELLS[2:]):
            trio = [sel.get(x, {}) for x in (a, b, c)]
            if not all(t.get("start") for t in trio):
                lines.append(f"| p {a}/{b}/{c} | | | " + " | ".join("-" for _ in RICHARDSON) + " |")
                continue
            mark = "" if all(str(t["converged"]) == "True" for t in trio) else " *"
            orders = []
            for key, _label in RICHARDSON:
                f = [float(t[key]) for t in trio]
                orders.append(f"{observed_order(*f):.2f} ({f[0] - f[1]:+.3g}, {f[1] - f[2]:+.3g})")
            lines.append(f"| p {a}/{b}/{c}{mark} | | | " + " | ".join(orders) + " |")
        lines.append("")
    lines += ["\\* a state of the triplet did not meet the window criterion by `steady_t_max_s`; its values are the",
              "means over its last 30 steps.", ""]
    path = RESULTS / "gasifier1d_grid_steady.md"
    path.write_text("\n".join(lines) + "\n")
    print(path.read_text())


def grid_orders() -> None:
    """Rewrite gasifier1d_grid_steady.md from gasifier1d_grid_steady.csv."""
    with open(RESULTS / "gasifier1d_grid_steady.csv", newline="") as fh:
        rows = list(csv.DictReader(line for line in fh if not line.startswith("#")))
    _write_grid_orders(rows)


def grid_study() -> None:
    rows = []
    for conduction in (True, False):
        for n_cells in (40, 80, 160):
            params = base_params(n_cells=n_cells, bed_conduction=conduction, steady_t_max_s=40000.0)
            sh = Shaft(params)
            t0 = time.perf_counter()
            series = run_shaft(sh, 5600.0)
            rows.append(_grid_row(sh, series, 600.0, n_cells, conduction, "5000-5600 s", time.perf_counter() - t0))
            print(rows[-1], flush=True)
            if conduction:
                r, st = run_steady(params, shaft=sh)
                state = f"steady at {st.t_steady_s:.0f} s" if st.converged else f"not steady by {sh.t_s:.0f} s"
                rows.append(_grid_row(sh, r.series, st.settle_steps * params.dt_s * (1.0 - 1e-9), n_cells, conduction,
                                      state, st.wall_time_s))
                print(rows[-1], flush=True)
    RESULTS.mkdir(parents=True, exist_ok=True)
    path = RESULTS / "gasifier1d_grid.csv"
    with open(path, "w", newline="") as fh:
        fh.write(f"# {platform.processor() or platform.machine()}, dt 20 s; state: means over 5000-5600 s, or over "
                 f"the {SETTLE_STEPS} steps that made the steady state (continued from 5600 s; wall_s: that "
                 "continuation); step_accumulation: steady residual per step over those steps (0 at a steady "
                 "state)\n")
        w = csv.DictWriter(fh, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    print(path.read_text())


if __name__ == "__main__":
    {"grid": grid_study, "gridsteady": grid_steady, "gridorders": grid_orders, "spread": spread, "relax": relax_study,
     "converge": converge}.get(
        sys.argv[1] if sys.argv[1:] else "", main)()
