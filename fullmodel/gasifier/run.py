"""A full CFD-DEM gasifier run from a scene: the reacting bed stepped to ``numerics.t_end_s``, with outputs.

Writes ``timeseries.csv`` (one row per ``numerics.output_interval_s``: parcels and solid mass per class,
liquid slag held and tapped, the exit gas's temperature and mole fractions, the ledger's closure of
every quantity) and ``summary.json`` (the ledger's flows and stores, the largest closure of each
quantity over all steps, counts, timers). A step that fails stops the run with the error naming the
cell or parcel and term and the last good checkpoint (written with every row, `gasifier.checkpoint`),
after the rows so far are written; ``--restart`` continues from it.
"""
from __future__ import annotations

import math
import time
from pathlib import Path

import numba
import numpy as np

from cdmelt.toolkit import results
from cdmelt.toolkit.blas import openblas_cores
from cdmelt.toolkit.errors import CdmeltError
from cdmelt.toolkit.gasmix import SPECIES

from ..reactive_particles import CLASS_NAMES
from . import checkpoint as gcheckpoint
from .accounts import QUANTITIES
from .bed import ReactingBed
from .build import build_parts

COLUMNS = (["t_s", "n_parcels"] + [f"solid_mass_{c}_kg" for c in CLASS_NAMES]
           + ["liquid_mass_kg", "slag_tapped_kg", "gas_exit_T_K"] + [f"exit_X_{s}" for s in SPECIES]
           + [f"ledger_{q}_rel_error" for q in QUANTITIES] + ["wall_s"])


def exit_gas(bed: ReactingBed) -> tuple[float, np.ndarray]:
    """Mass-flux weighted temperature [K] and mole fractions of the gas leaving through the top face."""
    st = bed.parts.state
    f = st.fields[0]
    flux = f.mass_flux_kg_s[2][:, :, -1]
    out = flux > 0
    if not out.any():
        return math.nan, np.full(len(SPECIES), math.nan)
    w = flux[out] / flux[out].sum()
    T = float((f.T_K[:, :, -1][out] * w).sum())
    Y = (f.Y[:, :, :, -1][:, out] * w).sum(axis=1)
    n = Y / bed.molar_mass
    return T, n / n.sum()


def row(bed: ReactingBed, wall_s: float) -> list[float]:
    p = bed.particles
    S = bed.law_state_array()
    mass = (p.n_p * S[:, :4].sum(axis=1)) if len(p) else np.zeros(0)
    by_class = np.bincount(p.cls, weights=mass, minlength=len(CLASS_NAMES)) if len(p) else np.zeros(len(CLASS_NAMES))
    stores, flows = bed.ledger.stores, bed.ledger.flows
    T_exit, X_exit = exit_gas(bed)
    closure = bed.closure()
    return ([bed.parts.state.time_s, len(p)] + [float(v) for v in by_class]
            + [stores["liquid"]["mass_kg"], -flows.get("slag_tap", {"mass_kg": 0.0})["mass_kg"], T_exit]
            + [float(x) for x in X_exit] + [closure[q] for q in QUANTITIES] + [wall_s])


def run_scene(scene, out: Path, progress: bool = False, log=None, restart_from: Path | None = None) -> dict:
    """Run the full gasifier of ``scene`` into ``out``; returns the summary (also in summary.json).

    A checkpoint is written with every output row; ``restart_from`` (a results folder) continues from its
    checkpoint to the scene's ``t_end_s``, refusing a changed physics key by name. A step that fails
    stops the run naming the cell or parcel and term and the last good checkpoint."""
    out = Path(out)
    start = time.perf_counter()
    bed = ReactingBed(build_parts(scene), log=log)
    n = scene.numerics
    every = max(1, round(n.output_interval_s / n.dt_s)) if n.output_interval_s > 0 else 1
    steps = int(math.ceil(n.t_end_s / n.dt_s - 1e-9))
    wall_before = 0.0
    if restart_from is not None:
        rows, wall_before = gcheckpoint.restore(bed, Path(restart_from), scene, COLUMNS, log=log)
    else:
        rows = [row(bed, 0.0)]
    failure = None
    last_good = None
    if log:
        log(f"full gasifier: {bed.parts.grid.shape} cells ({int(bed.parts.grid.fluid.sum())} in the shaft), "
            f"{len(bed.particles)} parcels, steps {bed.parts.state.step + 1}..{steps} of {n.dt_s:g} s, "
            f"{bed.parts.dem_substeps} DEM steps each")
    try:
        while bed.parts.state.step < steps:
            bed.step()
            k = bed.parts.state.step
            if k % every == 0 or k == steps:
                wall = wall_before + time.perf_counter() - start
                rows.append(row(bed, wall))
                gcheckpoint.save(bed, out, rows, COLUMNS, scene, wall)
                last_good = bed.parts.state.time_s
                if progress and log:
                    log(f"t = {bed.parts.state.time_s:.4g} s: {len(bed.particles)} parcels, worst closure "
                        f"{max(bed.closure().values()):.2g}")
    except CdmeltError as err:
        where = (f"the last good checkpoint is {out / gcheckpoint.CHECKPOINT} (t = {last_good:g} s)"
                 if last_good is not None else "no checkpoint was written yet")
        failure = type(err)(f"{err}; {where}")
        rows.append(row(bed, wall_before + time.perf_counter() - start))
    data = np.array(rows, float)
    results.write_timeseries(out, {c: data[:, i] for i, c in enumerate(COLUMNS)})
    summary = results.write_summary(
        out, scene=scene, model="full", wall_time_s=wall_before + time.perf_counter() - start,
        sim_time_s=bed.parts.state.time_s,
        ledger={**bed.ledger.summary(), "max_relative_error": bed.max_closure},
        metrics={"slag_tapped_kg": float(rows[-1][COLUMNS.index("slag_tapped_kg")]),
                 "gas_exit_T_K": float(rows[-1][COLUMNS.index("gas_exit_T_K")])},
        extra={"stopped": None if failure is None else str(failure), "counts": bed.counts, "timers_s": bed.timers,
               "explicit_exchange_worst": bed.worst, "cells": int(bed.parts.grid.fluid.sum()),
               "dem_substeps": bed.parts.dem_substeps, "restarted": restart_from is not None,
               "threads": numba.get_num_threads(), "openblas_cores": openblas_cores()})
    if failure is not None:
        raise failure
    return results.read_summary(summary.parent)


__all__ = ["run_scene", "COLUMNS", "exit_gas"]
