"""Scene entry point, the thesis's with/without-recycling protocol, and the results folder.

:func:`run_params` steps a shaft from the ASSUMED start-up bed to ``t_end_s``
and records per step the slag tap, the gas profile, the exit gas, the bed
surface and hold-ups (:class:`Series`); :func:`window_metrics` averages them
over the last ``window_s`` (mean and standard deviation). :func:`run_steady`
marches to the steady state (:mod:`reduced.gasifier1d.model`) and takes the
metrics over its last settled steps. :func:`recycling_protocol` is §6.3: the
start-up with recycling to 5000 s, then 600 s with and 600 s without
recycling from the same state. :func:`write_results` writes ``summary.json``,
``timeseries.csv`` (per step) and ``profiles.csv`` (long format t_s, z_m,
quantity, value at the last step).
"""

from __future__ import annotations

import csv
import dataclasses
import json
import math
import time
from pathlib import Path
from typing import NamedTuple

import numpy as np

from cdmelt.reduced.gasifier1d import gas as gasmod
from cdmelt.reduced.gasifier1d.column import CLASSES
from cdmelt.reduced.gasifier1d.grid import height_of_bulk_volume_m
from cdmelt.reduced.gasifier1d.ledger import steady_residual, window_accumulation
from cdmelt.reduced.gasifier1d.model import SteadyState, run_to_steady, starting_shaft
from cdmelt.reduced.gasifier1d.params import GasifierParams, params_from_scene
from cdmelt.reduced.gasifier1d.transient import REMOVAL_FIELDS, Shaft, branch
from cdmelt.toolkit import outdir
from cdmelt.toolkit import particle_laws as pl
from cdmelt.toolkit.gasmix import SPECIES
from cdmelt.toolkit.particle_laws import ASH, CHAR, STATE_T_K, VOLATILE, WATER

LAW_NAMES = {v: k for k, v in pl.LAWS.items()}


class Series:
    """Per-step records of a shaft run (lists, turned into arrays by :meth:`arrays`)."""

    COLUMNS = ("t_s", "slag_tap_T_K", "slag_tap_kg_h", "gas_T_bottom_K", "gas_T_bed_surface_K",
               "gas_T_freeboard_K", "gas_T_exit_K", "bed_surface_m", "freeboard_residence_s", "wall_loss_kW",
               "holdup_msw_kg", "holdup_coal_kg", "holdup_slag_kg", "holdup_liquid_kg", "liquid_T_min_K",
               "liquid_flooded_cells", "steady_residual",
               *(f"X_exit_{s}" for s in SPECIES))

    def __init__(self):
        self.rows = []
        self.profiles_T = []

    def record(self, sh: Shaft, row):
        g, grid = sh.gas, sh.grid
        top = int(min(np.searchsorted(grid.z_hi_m, sh.bed_surface_m), grid.n - 1))
        free = slice(top + 1, grid.n)
        m_exit = g.mass_flow_kg_s[-1].sum()
        gs = gasmod.solution()
        gs.TPX = float(np.mean(g.T_out_K[free])) if top + 1 < grid.n else g.T_out_K[-1], sh.params.pressure_Pa, \
            np.maximum(g.X_out[-1], 0.0)
        residence = float(grid.volume_m3[free].sum() * gs.density / m_exit) if top + 1 < grid.n else 0.0
        hold = sh.column.masses_kg().sum(axis=1)
        liq = sh.liquid
        self.rows.append((sh.t_s, liq.tap_T_K, (liq.tap_ash_kg_s + liq.tap_char_kg_s) * 3600.0, g.T_K[0], g.T_K[top],
                          float(np.mean(g.T_out_K[free])) if top + 1 < grid.n else math.nan, g.T_out_K[-1],
                          sh.bed_surface_m, residence, g.wall_loss_W.sum() / 1e3, *hold,
                          float(sh.holdup.mass_kg().sum()),
                          float(np.nanmin(liq.T_K)) if np.isfinite(liq.T_K).any() else math.nan,
                          int(liq.flooded.sum()), steady_residual(row),
                          *g.X_out[-1]))
        self.profiles_T.append(g.T_K.copy())

    def arrays(self) -> dict:
        a = np.array(self.rows, dtype=float).reshape(-1, len(self.COLUMNS))
        return {c: a[:, i] for i, c in enumerate(self.COLUMNS)}


def run_shaft(sh: Shaft, t_end_s: float, series: Series | None = None) -> Series:
    """Step ``sh`` to ``t_end_s``, recording every step."""
    series = series or Series()
    while sh.t_s < t_end_s - 1e-9 * max(t_end_s, 1.0):
        row = sh.step()
        series.record(sh, row)
    return series


def window_metrics(series: Series, window_s: float) -> dict:
    """Mean and standard deviation of each recorded quantity over the last ``window_s``."""
    a = series.arrays()
    sel = a["t_s"] > a["t_s"][-1] - window_s
    out = {}
    for c, v in a.items():
        if c == "t_s":
            continue
        w = v[sel]
        w = w[np.isfinite(w)]
        out[c] = (float(w.mean()), float(w.std())) if w.size else (math.nan, math.nan)
    out["window_s"] = (float(a["t_s"][sel][0]), float(a["t_s"][-1]))
    return out


def particle_life(sh: Shaft) -> dict:
    """The MSW cohorts of the column by age (at a stationary state: one particle's life, thesis Fig. 6.2) and
    the removals: columns t_s (age), T_K, masses, law, z_m; removal temperatures, ages, heights and particle
    counts (a layer spread over two cells is removed piece by piece)."""
    col, grid = sh.column, sh.grid
    c = CLASSES.index("msw")
    alive = col.counts[:, c] > 0.0
    st = col.states[c][alive][::-1]                                   # youngest (top) first
    age = (sh.t_s - col.fed_t_s[alive])[::-1]
    vol = col.solid_volumes_m3().sum(axis=1) / (1.0 - sh.params.bed_voidage)
    centre = np.cumsum(vol) - 0.5 * vol
    z = height_of_bulk_volume_m(grid, centre)[alive][::-1]
    law = np.array([pl.select_law_nb(s) for s in st], dtype=float)
    cls_col = REMOVAL_FIELDS.index("class")
    rem = np.array([r for r in sh.removals if r[cls_col] == c]).reshape(-1, len(REMOVAL_FIELDS))
    removal = {f"removal_{f}": rem[:, i] for i, f in enumerate(REMOVAL_FIELDS) if i != cls_col}
    return dict(t_s=age, T_K=st[:, STATE_T_K], m_water_kg=st[:, WATER], m_volatile_kg=st[:, VOLATILE],
                m_char_kg=st[:, CHAR], m_ash_kg=st[:, ASH], law=law, z_m=z, **removal)


def _weighted_mean_std(values, weights):
    if not values.size:
        return math.nan, math.nan
    mean = float(np.average(values, weights=weights))
    return mean, float(np.sqrt(np.average((values - mean) ** 2, weights=weights)))


class Result(NamedTuple):
    scene: object
    shaft: Shaft
    series: Series
    metrics: dict
    warnings: list
    wall_time_s: float


def _result(sh: Shaft, series: Series, window_s: float, scene, t0: float, warnings: list) -> Result:
    m = window_metrics(series, window_s)
    el, en = sh.ledger.run_closure()
    m["element_closure"], m["energy_closure"] = el, en
    m["window_accumulation"] = window_accumulation(sh.ledger.rows, sh.t_s - window_s)
    life = particle_life(sh)
    sel = life["removal_t_s"] > sh.t_s - window_s
    m["msw_removal_T_K"] = _weighted_mean_std(life["removal_T_K"][sel], life["removal_count"][sel])
    return Result(scene, sh, series, m, warnings, time.perf_counter() - t0)


def run_params(params: GasifierParams, t_end_s: float, window_s: float = 600.0, scene=None) -> Result:
    """Run from the start-up bed to ``t_end_s``; metrics over the last ``window_s``."""
    t0 = time.perf_counter()
    sh = Shaft(params)
    series = run_shaft(sh, t_end_s)
    a = series.arrays()
    res = float(np.max(a["steady_residual"][a["t_s"] > a["t_s"][-1] - window_s]))
    warnings = []
    if res > params.steady_tol:
        warnings.append(f"not steady: relative accumulation up to {res:.3g} per step over the last "
                        f"{window_s:.0f} s (metrics are window means and standard deviations)")
    return _result(sh, series, window_s, scene, t0, warnings)


def run_steady(params: GasifierParams, shaft: Shaft | None = None, scene=None, start: str = "startup",
               criterion: str = "consecutive") -> tuple[Result, SteadyState]:
    """March ``shaft`` (default: a new one, :func:`reduced.gasifier1d.model.starting_shaft` with ``start``) to
    the steady state (``criterion`` with ``params.steady_tol``, for at most ``params.steady_t_max_s`` of
    marching, as :func:`reduced.gasifier1d.model.solve_steady`); metrics over the steps the criterion judged
    (``SETTLE_STEPS`` or ``WINDOW_STEPS``), with the march's outcome (``steady_converged``, ``steady_t_s``: nan
    if not converged, ``steady_steps``, ``steady_start_steps``, ``steady_wall_s``, ``steady_criterion``,
    ``steady_criterion_residual``: the residual the criterion judged last, :attr:`SteadyState.residual`); the
    wall time includes the start."""
    t0 = time.perf_counter()
    sh = shaft if shaft is not None else starting_shaft(params, start)
    start_steps = sh.steps if shaft is None else 0
    series = Series()
    st = run_to_steady(sh, sh.t_s + params.steady_t_max_s, params.steady_tol, on_step=series.record,
                       criterion=criterion)
    st = st._replace(wall_time_s=time.perf_counter() - t0, start_steps=start_steps)
    warnings = [] if st.converged else [f"no steady state by {sh.t_s:.0f} s: relative accumulation up to "
                                        f"{st.residual:.3g} ({criterion}; tolerance {params.steady_tol:.1g})"]
    r = _result(sh, series, st.settle_steps * params.dt_s * (1.0 - 1e-9), scene, t0, warnings)
    r.metrics.update(steady_converged=st.converged, steady_t_s=st.t_steady_s, steady_steps=st.steps,
                     steady_start_steps=start_steps, steady_wall_s=st.wall_time_s, steady_criterion=criterion,
                     steady_criterion_residual=st.residual)
    return r, st


def run_scene(scene, **overrides) -> Result:
    """A gasifier scene from its start-up to ``numerics.t_end_s``; ``overrides`` replace :class:`GasifierParams`
    fields (assumptions, or ``slag_recycle_kg_h=0`` for the no-recycling case)."""
    return run_params(params_from_scene(scene, **overrides), scene.numerics.t_end_s, scene=scene)


def recycling_protocol(params: GasifierParams, t_start_s: float = 5000.0, duration_s: float = 600.0) -> dict:
    """§6.3: start-up with recycling to ``t_start_s``, then ``duration_s`` with and without recycling from the
    same state. Returns {'R': (shaft, series), 'NR': (shaft, series), 'initiation': series}."""
    sh = Shaft(params)
    init = run_shaft(sh, t_start_s)
    out = {"initiation": init}
    for tag, change in (("R", {}), ("NR", {"slag_recycle_kg_h": 0.0})):
        b = branch(sh, **change)
        out[tag] = (b, run_shaft(b, t_start_s + duration_s))
    return out


def _jsonable(v):
    if isinstance(v, dict):
        return {str(k): _jsonable(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [_jsonable(x) for x in v]
    if isinstance(v, np.ndarray):
        return _jsonable(v.tolist())
    if isinstance(v, (float, np.floating)):
        return float(v) if math.isfinite(float(v)) else None
    if isinstance(v, np.integer):
        return int(v)
    if isinstance(v, np.bool_):
        return bool(v)
    return v


def _csv(v) -> str:
    v = float(v)
    return repr(v) if math.isfinite(v) else ""


def write_results(result: Result, out_dir) -> Path:
    """Write ``summary.json``, ``timeseries.csv`` and ``profiles.csv`` into ``out_dir``; returns the folder."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    sh = result.shaft
    summary = dict(scene=dataclasses.asdict(result.scene) if result.scene is not None else None,
                   model="gasifier1d", params=dataclasses.asdict(sh.params), wall_time_s=result.wall_time_s,
                   sim_time_s=sh.t_s, metrics=result.metrics, warnings=result.warnings,
                   ledger_errors=dict(elements=result.metrics["element_closure"],
                                      energy=result.metrics["energy_closure"]),
                   solver=dict(method="time stepping: cohort column, cell-implicit gas-solid coupling",
                               steps=sh.steps, dt_s=sh.params.dt_s))
    outdir.atomic_write_text(out / "summary.json", json.dumps(_jsonable(summary), indent=2))
    ts = result.series.arrays()
    with outdir.atomic_writer(out / "timeseries.csv", "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(list(ts))
        for row in zip(*ts.values()):
            w.writerow([_csv(v) for v in row])
    g, grid = sh.gas, sh.grid
    prof = {"T_gas_K": g.T_K, "T_gas_out_K": g.T_out_K, "wall_loss_W": g.wall_loss_W,
            "solid_volume_m3": sh.sources.solid_volume_m3, "melt_kg_h": (sh.sources.melt_ash_kg_s
                                                                         + sh.sources.melt_char_kg_s) * 3600.0,
            "liquid_holdup_kg": sh.holdup.mass_kg(), "liquid_T_K": sh.liquid.T_K,
            "liquid_flow_kg_h": sh.liquid.mass_flow_kg_s * 3600.0, "liquid_speed_m_s": sh.liquid.speed_m_s}
    for k, sp in enumerate(SPECIES):
        prof[f"X_{sp}"] = g.X_out[:, k]
    with outdir.atomic_writer(out / "profiles.csv", "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["t_s", "z_m", "quantity", "value"])
        for q, vals in prof.items():
            for z, v in zip(grid.z_m, vals):
                w.writerow([_csv(sh.t_s), _csv(z), q, _csv(v)])
    return out


__all__ = ["Series", "Result", "run_shaft", "run_params", "run_steady", "run_scene", "recycling_protocol", "window_metrics",
           "particle_life", "write_results", "LAW_NAMES"]
