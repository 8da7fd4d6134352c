"""Full CFD-DEM cases: the single ice sphere of thesis §4.2 against the lumped model on two
meshes and two kernels, and the floating ice bed of §4.3.1 against the 1D bed model.

Both compare models on the same scene; nothing is tuned to the other model or to the thesis.
Run as a script to write the charts and tables into ``results/validation/full``::

    python -m cdmelt.validation.cases_full [--bed-only | --sphere-only] [--all-conditions]
"""

from __future__ import annotations

import dataclasses
import math
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd

from cdmelt.toolkit.errors import ConfigError
from cdmelt.toolkit.scene import load_scene

from .cases_particle import CASES
from .plotting import figure, save
from .registry import CaseResult, PerfPoint, case, check_below, reported

#: Thesis §4.2.1: the 500 x 152 x 130 mm test section, water along x; CFD step 0.1 s, DEM step 1 ms (§4.2).
CHANNEL = ("geometry.shape=box", "geometry.size_m=[0.5,0.152,0.13]", "geometry.flow_axis=x", "numerics.dt_s=0.1",
           "dem.dt_s=1e-3", "numerics.output_interval_s=1.0")
#: Mesh edge lengths of thesis §4.2.1/4.2.3 ("EL = 47.9 mm" typical, "EL = 23.9 mm" refined).
MESHES = {"EL 47.9 mm": 0.0479, "EL 23.9 mm": 0.0239}
KERNELS = ("gaussian", "cell")
BED_CONDITION = "v0.1_T303.15"


def sphere_scene(cell_m: float, kernel: str):
    """The single-sphere scene on a mesh; the cell kernel below 1.63 d is refused by the scene check,
    so it is set after loading to show what the run itself does."""
    scene = load_scene(CASES / "single_ice_sphere.toml", list(CHANNEL) + [f"grid.cell_size_m={cell_m}"])
    return dataclasses.replace(scene, grid=dataclasses.replace(scene.grid, kernel=kernel))


def scene_check_of_cell_kernel(cell_m: float) -> str:
    """What loading the scene with the cell kernel says (the error, or '' if accepted)."""
    try:
        load_scene(CASES / "single_ice_sphere.toml", list(CHANNEL) + [f"grid.cell_size_m={cell_m}",
                                                                     "grid.kernel=cell"])
    except ConfigError as exc:
        return str(exc)
    return ""


def lumped_sphere():
    """The lumped single-particle model on the scene's own step (1 ms) and fluid (0.06 m/s slip)."""
    from cdmelt.reduced import single

    scene = load_scene(CASES / "single_ice_sphere.toml", ["numerics.output_interval_s=1.0"])
    t0 = time.perf_counter()
    run = single.run_scene(scene, "lumped")
    r = run.per_class["ice"]
    return r, time.perf_counter() - t0


def _alive_difference(t_full, d_full, t_ref, d_ref, t_end):
    """Largest relative diameter difference at the full run's output times while both spheres exist."""
    on = (t_full > 0) & (t_full < t_end) & np.isfinite(d_full)
    ref = np.interp(t_full[on], t_ref, d_ref)
    keep = ref > 0
    return float(np.max(np.abs(d_full[on][keep] / ref[keep] - 1.0))) if keep.any() else math.nan


def single_sphere_study(out: Path, kernels=KERNELS, meshes=MESHES, log=print) -> dict:
    """Run the sphere on every mesh x kernel and the lumped model; returns the numbers and writes the chart."""
    from cdmelt.fullmodel.driver import run_scene

    out = Path(out)
    lumped, lumped_wall = lumped_sphere()
    t_lumped = lumped.t_removed_s
    runs, numbers = {}, {"lumped": {"removal_s": t_lumped, "wall_s": lumped_wall}}
    for mesh, cell in meshes.items():
        for kernel in kernels:
            label = f"{mesh}, {kernel}"
            entry = {"scene_check": scene_check_of_cell_kernel(cell) if kernel == "cell" else ""}
            try:
                summary = run_scene(sphere_scene(cell, kernel), out / label.replace(" ", "_").replace(",", ""),
                                    progress=False)
            except ConfigError as exc:
                entry["run_error"] = str(exc)
                numbers[label] = entry
                log(f"{label}: stopped: {exc}")
                continue
            ts = pd.read_csv(out / label.replace(" ", "_").replace(",", "") / "timeseries.csv")
            runs[label] = ts
            m = summary["metrics"]
            entry.update({"removal_s": m["first_removal_s"], "wall_s": summary["wall_time_s"],
                          "cells": summary["grid"]["shape"], "cell_size_m": summary["grid"]["cell_size_m"],
                          "ledger_mass": summary["ledger"]["max_relative_error"]["mass_kg"],
                          "ledger_energy": summary["ledger"]["max_relative_error"]["energy_J"],
                          "max_diameter_difference_vs_lumped": _alive_difference(
                              ts["t_s"].to_numpy(), ts["mean_diameter_m"].to_numpy(), lumped.columns["t_s"],
                              lumped.columns["diameter_m"], min(t_lumped, m["first_removal_s"] or math.inf))})
            entry["removal_vs_lumped"] = entry["removal_s"] / t_lumped - 1.0 if entry["removal_s"] else math.nan
            numbers[label] = entry
            log(f"{label}: {entry}")
    a, b = "EL 47.9 mm, gaussian", "EL 23.9 mm, gaussian"
    if a in runs and b in runs:
        ta, tb = runs[a], runs[b]
        t_stop = min(numbers[a]["removal_s"], numbers[b]["removal_s"])
        numbers["mesh_difference_gaussian"] = _alive_difference(
            tb["t_s"].to_numpy(), tb["mean_diameter_m"].to_numpy(), ta["t_s"].to_numpy(),
            np.nan_to_num(ta["mean_diameter_m"].to_numpy()), t_stop)
    fig, (ax_d, ax_q) = figure(2)
    ax_d.plot(lumped.columns["t_s"], 1e3 * lumped.columns["diameter_m"], "k-", lw=2, label="lumped (0.06 m/s)")
    ax_q.plot(lumped.columns["t_s"][1:], lumped.columns["heat_rate_W"][1:], "k-", lw=2, label="lumped")
    for label, ts in runs.items():
        ax_d.plot(ts["t_s"], 1e3 * ts["mean_diameter_m"], label=label)
        ax_q.plot(ts["t_s"][1:], ts["heat_rate_W"][1:], label=label)
    ax_d.set(xlabel="t [s]", ylabel="sphere diameter [mm]", title="Single ice sphere (thesis §4.2)")
    ax_q.set(xlabel="t [s]", ylabel="heat rate to the sphere [W]")
    ax_d.legend(fontsize=7)
    numbers["plot"] = save(fig, out, "full_single_sphere.png")
    return numbers


def floating_bed_comparison(out: Path, condition: str = BED_CONDITION, t_end_s: float | None = None,
                            log=print) -> dict:
    """Packed-bed mass over time of the full model and the 1D bed on one §4.3.1 inlet condition."""
    import tomllib

    from cdmelt.fullmodel.driver import run_scene
    from cdmelt.reduced.bed1d import run_scene as bed1d_run

    out = Path(out)
    sweep = tomllib.loads((CASES / "sweeps" / "ice_bed_floating_conditions.toml").read_text())
    sets = next(s["overrides"] for s in sweep["set"] if s["label"] == condition)
    if t_end_s is not None:
        sets = sets + [f"numerics.t_end_s={t_end_s}"]
    scene = load_scene(CASES / "ice_bed_floating.toml", sets)
    folder = out / f"bed_{condition}"
    summary = run_scene(scene, folder, progress=False, log=log)
    full = pd.read_csv(folder / "timeseries.csv")
    t0 = time.perf_counter()
    ref = bed1d_run(scene)
    bed_wall = time.perf_counter() - t0
    t_ref, m_ref = ref.timeseries["t_s"], ref.timeseries["solid_ice_kg"]
    t, m = full["t_s"].to_numpy(), full["solid_mass_kg"].to_numpy()
    m_bed1d = np.interp(t, t_ref, m_ref)
    m0 = m[0]
    ev = summary["metrics"]

    def crossing(tt, mm, frac):
        below = np.flatnonzero(mm <= frac * mm[0])
        return float(tt[below[0]]) if len(below) else math.nan

    numbers = {"condition": condition, "full_wall_s": summary["wall_time_s"], "bed1d_wall_s": bed_wall,
               "initial_mass_kg": float(m0), "max_mass_difference_kg": float(np.max(np.abs(m - m_bed1d))),
               "max_mass_difference_rel_initial": float(np.max(np.abs(m - m_bed1d)) / m0),
               "half_mass_s_full": crossing(t, m, 0.5), "half_mass_s_bed1d": crossing(t_ref, m_ref, 0.5),
               "ten_percent_left_s_full": crossing(t, m, 0.1), "ten_percent_left_s_bed1d": crossing(t_ref, m_ref, 0.1),
               "melt_time_s_full": ev["melt_time_s"], "ledger": summary["ledger"]["max_relative_error"],
               "timers_s": summary["timers_s"], "packing": summary["packing"]}
    pd.DataFrame({"t_s": t, "full_kg": m, "bed1d_kg": m_bed1d}).to_csv(out / f"bed_mass_{condition}.csv",
                                                                       index=False)
    fig, ax = figure()
    ax.plot(t, m, label="full CFD-DEM")
    ax.plot(t_ref, m_ref, "k--", label="1D bed (bed1d)")
    ax.set(xlabel="t [s]", ylabel="packed-bed mass [kg]", title=f"Floating ice bed, {condition} (thesis §4.3.1)")
    ax.legend()
    numbers["plot"] = save(fig, out, f"full_bed_mass_{condition}.png")
    log(f"bed {condition}: {numbers}")
    return numbers


@case("full_single_ice_sphere", "Single ice sphere (thesis §4.2) in the full model: meshes, kernels, lumped",
      suite="full", scenes=("single_ice_sphere.toml",), models=("full", "lumped"))
def full_single_ice_sphere(out: Path) -> CaseResult:
    res = CaseResult("full_single_ice_sphere", "Single ice sphere (thesis §4.2) in the full model")
    res.setup = ("36 mm ice sphere fixed at the centre of the 500 x 152 x 130 mm channel, 299.15 K water at "
                 "0.06 m/s; CFD 0.1 s, DEM/melt 1 ms; meshes EL 47.9 and 23.9 mm, Gaussian (factor 6) and cell "
                 "kernels; lumped model at the inlet speed for reference.")
    n = single_sphere_study(out, log=lambda *_: None)
    res.plots.append(n["plot"])
    for label, e in n.items():
        if not isinstance(e, dict) or label == "lumped":
            continue
        if "run_error" in e:
            res.notes.append(f"{label}: the run stops before the first fluid step: {e['run_error']}")
            continue
        for q in ("mass", "energy"):
            res.checks.append(check_below(f"{q} ledger closure ({label})", "full", e[f"ledger_{q}"], 1e-6,
                                          "stored change = inflow - outflow", "required closure: 1e-6 relative"))
        res.checks.append(reported(f"removal time vs lumped ({label}) [-]", "full", e["removal_vs_lumped"],
                                   "lumped model, same toolkit laws, slip = inlet speed"))
        res.wall_s[f"full {label}"] = e["wall_s"]
        res.perf.append(PerfPoint("full", label, e["wall_s"], abs(e["removal_vs_lumped"])))
    if "mesh_difference_gaussian" in n:
        res.checks.append(reported("largest diameter difference EL 23.9 vs 47.9 mm (Gaussian) [-]", "full",
                                   n["mesh_difference_gaussian"], "thesis §4.2.3: mostly below 10 %", 0.10))
    return res


@case("full_floating_ice_bed", "Floating ice bed (thesis §4.3.1): full model against the 1D bed",
      suite="full", scenes=("ice_bed_floating.toml",), models=("full", "bed1d"))
def full_floating_ice_bed(out: Path) -> CaseResult:
    res = CaseResult("full_floating_ice_bed", "Floating ice bed (thesis §4.3.1): full model against the 1D bed")
    res.setup = "231 spheres of 26.2 mm settled against the top, 303.15 K water at 0.1 m/s, 120 s."
    n = floating_bed_comparison(out, log=lambda *_: None)
    res.plots.append(n["plot"])
    for q, v in n["ledger"].items():
        res.checks.append(check_below(f"{q} ledger closure", "full", v, 1e-6, "stored change = inflow - outflow",
                                      "required closure: 1e-6 relative"))
    res.checks.append(reported("half-mass time, full [s]", "full", n["half_mass_s_full"],
                               "1D bed on the same scene", n["half_mass_s_bed1d"]))
    res.checks.append(reported("largest packed-bed mass difference / initial [-]", "full",
                               n["max_mass_difference_rel_initial"], "1D bed on the same scene"))
    res.wall_s["full"] = n["full_wall_s"]
    res.wall_s["bed1d"] = n["bed1d_wall_s"]
    return res


if __name__ == "__main__":  # pragma: no cover - writes the charts of the report
    import json

    target = Path("results/validation/full")
    target.mkdir(parents=True, exist_ok=True)
    numbers_file = target / "numbers.json"
    found = json.loads(numbers_file.read_text()) if numbers_file.exists() else {}  # keep the part not rerun
    if "--bed-only" not in sys.argv:
        found["single_sphere"] = single_sphere_study(target)
    if "--sphere-only" not in sys.argv:
        import tomllib

        labels = [BED_CONDITION]
        if "--all-conditions" in sys.argv:
            sweep = tomllib.loads((CASES / "sweeps" / "ice_bed_floating_conditions.toml").read_text())
            labels = [s["label"] for s in sweep["set"]]
        found["floating_bed"] = {c: floating_bed_comparison(target, c) for c in labels}
    numbers_file.write_text(json.dumps(found, indent=1, default=str))
    print(json.dumps(found, indent=1, default=str))
