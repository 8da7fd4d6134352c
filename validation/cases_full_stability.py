"""Full CFD-DEM: stability where the methods fail, and the non-floating bed of thesis §4.3.3.

Stability (case ``full_stability``), each path either runs stably or stops with a diagnostic
before any NaN; every run is recorded as a stability row (stable / inaccurate / stopped with
diagnostic / diverged):

(a) cell-to-particle ratio below 1: the single ice sphere of §4.2 (36 mm) on meshes from 47.9
    down to 18 mm with the cell kernel and the Gaussian kernel (§4.2.3), and the Gaussian on the
    cell scale alone (the Fluent form, sigma = dx / sqrt(2 a), without the particle floor); and
    the floating ice bed of §4.3.1 on its 36.2 mm mesh and on the 18.1 mm mesh the thesis found
    unstable (§4.3.2), with both kernels;
(b) a large particle removed in one step: the sphere starts at its melting point and is removed
    at beta = 0.05, so 95 % of its mass (21 g) goes to the fluid at removal, 'instant'ly or
    'relaxed' (`fullmodel.melt.HandOver`);
(c) the fluid step of the floating ice bed (§4.3.1) from 0.05 s to 5 s, past the convective CFL
    limit (u dt / dx = 1) and the drag-relaxation limit (dt = the particle relaxation time m / c).

Non-floating bed (case ``full_nonfloating_bed``): 1.0 kg of 26.2 mm ice at 0.13 m/s and
303.15 K for the twelve (K, eta) pairs of Table 4.3, to 60 s: the average porosity of the cells
with alpha_f <= 0.8 (the thesis removes the cells with alpha_f > 0.8 and takes the fluid volume
over the volume of the rest) and the alpha_f = 0.8 interface on the mid-plane of the channel
width (the thesis's z = 0.076 m of 0.152 m; our y), at t = 50 and 60 s. Reported, not tuned.

Run as a script to write the tables and charts into ``benchmarks/results``::

    PYTHONPATH=. python -m cdmelt.validation.cases_full_stability [--stability-only | --bed-only]
"""

from __future__ import annotations

import json
import math
import sys
import time
import tomllib
from pathlib import Path

import numpy as np

from cdmelt.toolkit.scene import load_scene

from .cases_particle import CASES
from .plotting import figure, save
from .registry import CaseResult, case, check_below, check_true, reported

RESULTS = Path(__file__).resolve().parents[1] / "benchmarks" / "results"

# ------------------------------------------------------------------------------------------ the non-floating bed

NONFLOATING = "ice_bed_nonfloating.toml"
NONFLOATING_SWEEP = "ice_bed_nonfloating_contacts.toml"
#: The sweep runner that measures the bed of one pair (cdmelt.sweep.runner) and the file it writes.
NONFLOATING_RUNNER, BED_FIELDS = "nonfloating_bed_fields", "bed_fields.json"
#: Thesis §4.3.3: the porosity is taken at t = 50 and 60 s, the interface plotted at 50 s.
BED_TIMES_S = (50.0, 60.0)
#: Thesis §4.3.3: "the iso-surface with alpha_f = 0.8 is deemed the best representation of the interface".
INTERFACE_ALPHA = 0.8


def table_4_3() -> list[tuple[str, float, float, list[str]]]:
    """The twelve (label, eta, K [N/m], overrides) of sweeps/ice_bed_nonfloating_contacts.toml (Table 4.3)."""
    sweep = tomllib.loads((CASES / "sweeps" / "ice_bed_nonfloating_contacts.toml").read_text())
    rows = []
    for s in sweep["set"]:
        values = dict(o.split("=") for o in s["overrides"])
        rows.append((s["label"], float(values["contacts.0.restitution"]), float(values["contacts.0.spring_N_m"]),
                     list(s["overrides"])))
    return rows


def bed_porosity(alpha_f: np.ndarray, fluid: np.ndarray, threshold: float = INTERFACE_ALPHA) -> float:
    """Average porosity of the packed bed: fluid volume over cell volume of the fluid cells with
    alpha_f <= threshold (thesis §4.3.3; uniform cells, so the mean of alpha_f there) [-]."""
    bed = fluid & (alpha_f <= threshold)
    return float(alpha_f[bed].mean()) if bed.any() else math.nan


def mid_plane_alpha(alpha_f: np.ndarray, grid, axis: int = 1) -> np.ndarray:
    """alpha_f on the mid-plane of ``axis`` (linear between the two nearest cell centres), shape of
    the other two axes."""
    centres = grid.centers_m(axis)
    mid = grid.origin_m[axis] + 0.5 * grid.lengths_m[axis]
    j = int(np.clip(np.searchsorted(centres, mid) - 1, 0, len(centres) - 2)) if len(centres) > 1 else 0
    if len(centres) == 1:
        return np.take(alpha_f, 0, axis=axis)
    w = (mid - centres[j]) / (centres[j + 1] - centres[j])
    return (1.0 - w) * np.take(alpha_f, j, axis=axis) + w * np.take(alpha_f, j + 1, axis=axis)


def interface_crossing_m(profiles: np.ndarray, coords_m: np.ndarray, threshold: float = INTERFACE_ALPHA) -> np.ndarray:
    """Where each profile (a row of ``profiles``, sampled at ``coords_m``) first falls to ``threshold``,
    scanning from index 0 (the fluid side), linear between the samples [m].

    A profile already at or below the threshold at its first sample reads that sample's
    coordinate; one that never reaches it reads NaN (no bed on that line)."""
    out = np.full(profiles.shape[0], np.nan)
    for i, a in enumerate(profiles):
        below = np.flatnonzero(a <= threshold)
        if not len(below):
            continue
        k = below[0]
        out[i] = coords_m[0] if k == 0 else (
            coords_m[k - 1] + (threshold - a[k - 1]) * (coords_m[k] - coords_m[k - 1]) / (a[k] - a[k - 1]))
    return out


def bed_fields(alpha_f: np.ndarray, grid, floating: bool = True) -> dict:
    """Porosity and the alpha_f = 0.8 interface on the mid-plane of the channel width of one alpha_f field:
    its height over each column (from the fluid side: below a floating bed, above a sinking one) and its
    streamwise position in each row (from the inlet)."""
    plane = mid_plane_alpha(alpha_f, grid, axis=1)          # (nx, nz)
    z, x = grid.centers_m(2), grid.centers_m(0)
    if floating:
        height = interface_crossing_m(plane, z)
    else:
        height = interface_crossing_m(plane[:, ::-1], z[::-1])
    upstream = interface_crossing_m(plane.T, x)
    return {"porosity": bed_porosity(alpha_f, grid.fluid),
            "bed_cells": int(np.count_nonzero(grid.fluid & (alpha_f <= INTERFACE_ALPHA))),
            "x_m": x.tolist(), "z_m": z.tolist(), "mid_plane_alpha_f": plane.tolist(),
            "interface_z_m": height.tolist(), "interface_x_m": upstream.tolist(),
            "interface_mean_z_m": _nanmean(height), "interface_mean_x_m": _nanmean(upstream)}


def _nanmean(a: np.ndarray) -> float:
    return float(np.nanmean(a)) if np.isfinite(a).any() else math.nan


def nonfloating_fields(scene_path, overrides: list[str], folder: Path, times_s=BED_TIMES_S, log=None) -> dict:
    """Run the non-floating bed (the scene at ``scene_path`` with ``overrides``, one (K, eta) pair) with
    `fullmodel.driver.run_scene` into ``folder`` to each time of ``times_s`` in turn (restarting from the
    checkpoint, which reproduces the uninterrupted run bitwise), and measure the bed on the fluid fraction of
    each checkpoint."""
    from cdmelt.fullmodel import output
    from cdmelt.fullmodel.driver import run_scene
    from cdmelt.fullmodel.setup import build_grid

    folder = Path(folder)
    entry = {"times_s": list(times_s), "fields": [], "wall_s": 0.0}
    restart = None
    for t in times_s:
        scene = load_scene(scene_path, list(overrides) + ["outputs.fields=false", f"numerics.t_end_s={t}"])
        t0 = time.perf_counter()
        summary = run_scene(scene, folder, restart_from=restart, progress=False, stop_when_melted=False, log=log)
        entry["wall_s"] += time.perf_counter() - t0
        restart = folder
        arrays, info = output.load_checkpoint(folder)
        grid = build_grid(scene)
        alpha_f = arrays["fluid_alpha"]
        np.save(folder / f"alpha_f_t{t:g}.npy", alpha_f)
        fields = bed_fields(alpha_f, grid, floating=summary["packing"].get("floating", True))
        d, rho, n_p = arrays["particles_d_m"], arrays["particles_rho"], arrays["particles_n_p"]
        fields.update({"t_s": info["time_s"], "particles": int(len(d)),
                       "solid_mass_kg": float(np.sum(rho * n_p * np.pi * d ** 3 / 6.0))})
        entry["fields"].append(fields)
    entry["ledger_max_relative_error"] = summary["ledger"]["max_relative_error"]
    entry["packing"] = summary["packing"]
    entry["sim_time_s"] = summary["sim_time_s"]
    return entry


def write_nonfloating_case(scene_path, overrides, case_dir: Path) -> None:
    """One case of the sweep runner ``nonfloating_bed_fields`` (:mod:`cdmelt.sweep.runner`): the full run in
    ``case_dir/run/`` to each time of :data:`BED_TIMES_S`, the bed measures of :func:`nonfloating_fields` in
    ``case_dir/bed_fields.json`` (JSON, floats in full, NaN where there is no bed) and a ``summary.json``
    whose metrics are each time's porosity, mean upstream face and interface height, particles and solid
    mass (for ``sweep.csv``)."""
    from cdmelt.toolkit import results

    case_dir = Path(case_dir)
    entry = nonfloating_fields(scene_path, list(overrides), case_dir / "run", times_s=BED_TIMES_S)
    (case_dir / BED_FIELDS).write_text(json.dumps(entry, default=float))
    metrics = {f"{key}_t{t:g}": f[key] for t, f in zip(entry["times_s"], entry["fields"])
               for key in ("porosity", "interface_mean_x_m", "interface_mean_z_m", "particles", "solid_mass_kg")}
    results.write_summary(case_dir, scene=load_scene(scene_path, list(overrides)), model="full",
                          wall_time_s=entry["wall_s"], sim_time_s=entry["sim_time_s"],
                          ledger=entry["ledger_max_relative_error"], metrics=metrics)


def nonfloating_study(out: Path, pairs=None, log=print) -> dict:
    """All pairs of Table 4.3 (the cases of sweeps/ice_bed_nonfloating_contacts.toml, or those labelled in
    ``pairs``) through the sweep engine, each in ``out/<label>/`` with ``sweep.csv`` beside; the table and
    the charts."""
    from .studies import SWEEPS, run_study

    out = Path(out)
    found = {}
    for c in run_study(SWEEPS / NONFLOATING_SWEEP, out, runner=NONFLOATING_RUNNER, labels=pairs):
        e = {"label": c.label, **json.loads((c.folder / BED_FIELDS).read_text())}
        e.update({"eta": float(c.values["contacts.0.restitution"]), "K_N_m": float(c.values["contacts.0.spring_N_m"])})
        found[c.label] = e
        if log:
            log(f"non-floating {c.label}: porosity {[f['porosity'] for f in e['fields']]}, interface mean "
                f"{[f['interface_mean_z_m'] for f in e['fields']]} m, wall {e['wall_s']:.0f} s")
    numbers = {"pairs": found, "spread": bed_spread(found)}
    numbers["plots"] = bed_charts(found, out)
    numbers["table"] = bed_table(found)
    return numbers


def bed_table(found: dict) -> str:
    """Markdown table: per pair and time, porosity, bed cells, mean upstream face and height of the
    alpha_f = 0.8 interface on the mid-plane, particles and solid mass left."""
    lines = ["| eta | K [N/m] | t [s] | porosity (alpha_f <= 0.8) | bed cells | upstream face x [mm] | "
             "interface height [mm] | particles | solid left [kg] |", "|" + "---|" * 9]
    for e in sorted(found.values(), key=lambda e: (e["eta"], e["K_N_m"])):
        for f in e["fields"]:
            lines.append(f"| {e['eta']:g} | {e['K_N_m']:g} | {f['t_s']:.0f} | {f['porosity']:.4f} | {f['bed_cells']} | "
                         f"{1e3 * f['interface_mean_x_m']:.1f} | {1e3 * f['interface_mean_z_m']:.1f} | "
                         f"{f['particles']} | {f['solid_mass_kg']:.4f} |")
    return "\n".join(lines) + "\n"


def bed_spread(found: dict) -> dict:
    """Across the pairs at each time: min, max and max - min of the porosity and of the mean interface
    height and upstream position (NaN where no pair has a cell with alpha_f <= 0.8)."""
    spread = {}
    for k, t in enumerate(BED_TIMES_S):
        entry = {}
        for key, name in (("porosity", "porosity"), ("interface_mean_z_m", "interface_z_m"),
                          ("interface_mean_x_m", "interface_x_m")):
            v = np.array([e["fields"][k][key] for e in found.values()], float)
            v = v[np.isfinite(v)]
            entry.update({f"{name}_min": float(v.min()) if len(v) else math.nan,
                          f"{name}_max": float(v.max()) if len(v) else math.nan,
                          f"{name}_range": float(v.max() - v.min()) if len(v) else math.nan,
                          f"{name}_pairs_with_bed": int(len(v))})
        spread[f"t{t:g}"] = entry
    return spread


def bed_charts(found: dict, out: Path) -> list[str]:
    """Porosity against K (eta 0.6, 0.8) and against eta (K = 1000 N/m); interfaces at 50 s."""
    fig, (ax_k, ax_e, ax_i) = figure(3)
    for eta, marker in ((0.6, "o"), (0.8, "s")):
        sel = sorted((e for e in found.values() if e["eta"] == eta), key=lambda e: e["K_N_m"])
        for k, t in enumerate(BED_TIMES_S):
            ax_k.plot([e["K_N_m"] for e in sel], [e["fields"][k]["porosity"] for e in sel], marker=marker,
                      ls="-" if k else "--", label=f"eta {eta}, t = {t:g} s")
    sel = sorted((e for e in found.values() if e["K_N_m"] == 1000.0), key=lambda e: e["eta"])
    for k, t in enumerate(BED_TIMES_S):
        ax_e.plot([e["eta"] for e in sel], [e["fields"][k]["porosity"] for e in sel], "o-" if k else "o--",
                  label=f"t = {t:g} s")
    for e in found.values():  # the cell row that holds the bed (the most solid one) along the channel
        f = e["fields"][0]
        plane = np.asarray(f["mid_plane_alpha_f"])
        k = int(np.argmin(plane.mean(axis=0)))
        ax_i.plot(1e3 * np.asarray(f["x_m"]), plane[:, k], ".-", lw=0.8,
                  label=f"{e['label']} (z = {1e3 * f['z_m'][k]:.0f} mm)")
    ax_i.axhline(INTERFACE_ALPHA, color="k", lw=0.6, ls=":")
    ax_k.set(xlabel="spring constant K [N/m]", ylabel="average porosity of cells with alpha_f <= 0.8",
             title="Non-floating bed (thesis §4.3.3)")
    ax_e.set(xlabel="restitution coefficient eta", ylabel="average porosity", title="K = 1000 N/m")
    ax_i.set(xlabel="x [mm] (inlet at 0)", ylabel="alpha_f on the mid-plane", xlim=(0, 300),
             title=f"mid-plane, t = {BED_TIMES_S[0]:g} s")
    for ax in (ax_k, ax_e):
        ax.legend(fontsize=6)
    ax_i.legend(fontsize=5, ncol=2)
    return [save(fig, out, "fullmodel_nonfloating_bed.png")]


# ---------------------------------------------------------------------------------------------- stability

SPHERE_D_M = 0.036
"""Diameter of the single ice sphere of thesis §4.2.1 [m]."""
#: Mesh edge lengths of the ratio sweep [m]: the thesis's 47.9 and 23.9 mm (§4.2.1, 4.2.3) and three more,
#: so the cell-to-particle ratio runs from 1.33 down to 0.5.
RATIO_MESHES_M = (0.0479, 0.036, 0.03, 0.0239, 0.018)
#: Simulated time of each sphere run of the ratio sweep [s]: the start of the 2000 s melt, where the
#: ratio is lowest (the sphere only shrinks) and the flow and wake develop from rest.
RATIO_WINDOW_S = 5.0
#: A heat rate more than this far from the lumped model's is 'inaccurate' (thesis §4.2.3 judges its two
#: meshes by a diameter difference "mostly less than 10 %").
ACCURACY_REL = 0.10
#: The floating bed's meshes (thesis §4.3.2: EL 36.2 mm used, 18.1 mm "went unstable") and the simulated time
#: of each of their runs [s] (shortened: the 18.1 mm mesh costs about 30 s of wall time per simulated second).
BED_MESHES_M = (0.0362, 0.0181)
BED_WINDOW_S = 3.0
BED_D_M = 0.0262
#: Removal at beta = 0.5 (the smallest the scene allows) hands half of the 36 mm sphere (11 g) over at once.
HANDOVER_BETA = 0.5
#: Fluid steps of the step-size sweep on the floating bed [s] (the scene's is 0.1 s), and the simulated time.
STEP_SIZES_S = (0.05, 0.1, 0.5, 1.0, 2.0, 5.0)
STEP_WINDOW_S = 20.0
#: A ledger closure above this is a conservation failure (1e-6 relative).
LEDGER_LIMIT = 1e-6
KERNEL_CODE = {"cell": 0.0, "gaussian": 1.0, "gaussian, cell scale only": 2.0}
HANDOVER_CODE = {"instant": 0.0, "relaxed": 1.0}
OUTCOMES = ("stable", "inaccurate", "stopped with diagnostic", "diverged")


def _finite_state(run) -> str:
    """'' if every fluid and particle field is finite, else the first field that is not."""
    st, p = run.s.state, run.particles
    f = st.fields[0]
    arrays = {"fluid alpha": f.alpha, "fluid enthalpy": f.h_J_kg, "pressure": st.p_Pa,
              **{f"fluid velocity {'xyz'[a]}": f.vel_m_s[a] for a in range(3)},
              "particle x": p.x, "particle v": p.v, "particle T": p.T_K, "particle d": p.d_m}
    for name, arr in arrays.items():
        if not np.all(np.isfinite(arr)):
            return name
    return ""


def watched_run(scene, t_end_s: float, packing_cache=None, setup=None, stop=None) -> dict:
    """Step a `fullmodel.driver.FullRun` of ``scene`` to ``t_end_s`` and watch every step.

    Returns the outcome inputs: 'stopped' (the diagnostic of a SolverDivergedError, ConfigError or
    ModelRangeError and the step it came at), 'crashed' (any other exception: an undiagnosed
    failure), 'nan' (a non-finite field after a step that raised nothing: a silent blow-up), and
    per step the fluid report, the released mass rate, the fluid's temperature range and speed,
    the particles' temperature range and drag rate c/m, the ledger closure and the solid mass.
    ``setup`` (run -> None) may change the run before the first step; ``stop`` (run -> bool) ends it
    early.
    """
    from cdmelt.fullmodel.driver import FullRun
    from cdmelt.fullmodel.setup import PACKING_CACHE
    from cdmelt.toolkit.errors import ConfigError, ModelRangeError, SolverDivergedError

    out = {"stopped": "", "crashed": "", "nan": "", "step": 0, "rows": []}
    try:
        run = FullRun(scene, packing_cache=PACKING_CACHE if packing_cache is None else packing_cache)
        if setup is not None:
            setup(run)
    except (SolverDivergedError, ConfigError, ModelRangeError) as exc:
        out["stopped"] = f"before the first step: {type(exc).__name__}: {exc}"
        return out
    g, dt = run.s.grid, run.s.dt_fluid_s
    out["m0_kg"] = float(run.particles.mass_kg.sum())
    out["T_inlet_K"] = float(scene.fluid.T_K)
    out["dt_s"], out["cell_size_m"], out["shape"] = dt, run.s.cell_size_m, list(g.shape)
    out["alpha_s_max_initial"] = float(run.alpha_s.max())
    n_steps = int(round(t_end_s / dt))
    for k in range(n_steps):
        p = run.particles
        T_p_min = float(p.T_K.min()) if len(p) else math.inf
        try:
            run.step()
        except (SolverDivergedError, ConfigError, ModelRangeError) as exc:
            out["stopped"] = f"{type(exc).__name__}: {exc}"
            out["step"] = k + 1
            break
        except Exception as exc:  # noqa: BLE001 - anything else is an undiagnosed failure, recorded as such
            out["crashed"] = f"{type(exc).__name__}: {exc}"
            out["step"] = k + 1
            break
        out["step"] = k + 1
        bad = _finite_state(run)
        if bad:
            out["nan"] = f"{bad} not finite after step {k + 1} without a diagnostic"
            break
        st, p, r = run.s.state, run.particles, run.last_report
        T = st.temperature_K(0)[g.fluid]
        cfl = max(float(np.max(np.abs(st.fields[0].vel_m_s[a]))) * dt / g.h[a] for a in range(3))
        out["rows"].append({
            "t_s": st.time_s, "converged": bool(r.converged), "outer_iterations": r.outer_iterations,
            "released_kg_s": run.last["melt_rate_kg_s"], "heat_rate_W": run.last["heat_rate_W"],
            "T_fluid_min_K": float(T.min()), "T_fluid_max_K": float(T.max()), "T_particle_min_K": T_p_min,
            "cfl": cfl, "drag_number": float(np.max(p.drag_coef_kg_s * dt / p.mass_kg)) if len(p) else 0.0,
            "ledger_mass": run.ledger.closure("mass_kg")["relative_error"],
            "ledger_energy": run.ledger.closure("energy_J")["relative_error"],
            "solid_kg": float(p.mass_kg.sum()), "pending_kg": run.handover.totals()[0],
            "alpha_s_max": float(run.alpha_s.max()), "particles": len(p),
            "mean_d_m": float(np.cbrt(np.mean(p.d_m ** 3))) if len(p) else math.nan})
        if stop is not None and stop(run):
            break
    return out


def outcome_of(w: dict, error: float = math.nan, tol: float = ACCURACY_REL) -> tuple[str, str]:
    """Outcome and reason of a watched run; ``error``: its relative error against the case's reference."""
    if w["crashed"]:
        return "diverged", f"undiagnosed failure at step {w['step']}: {w['crashed']}"
    if w["nan"]:
        return "diverged", w["nan"]
    if w["stopped"]:
        return "stopped with diagnostic", w["stopped"]
    rows = w["rows"]
    why = []
    unconverged = sum(not r["converged"] for r in rows)
    if unconverged:
        why.append(f"{unconverged} of {len(rows)} fluid steps ended unconverged at max_outer")
    ledger = max(max(r["ledger_mass"], r["ledger_energy"]) for r in rows)
    if ledger > LEDGER_LIMIT:
        why.append(f"ledger closure {ledger:.3g} > {LEDGER_LIMIT:g}")
    coldest = min(min(r["T_particle_min_K"] for r in rows), w["T_inlet_K"])  # the melt leaves at a solid's T
    low = min(r["T_fluid_min_K"] for r in rows) - coldest
    high = max(r["T_fluid_max_K"] for r in rows) - w["T_inlet_K"]
    if low < -1e-6 or high > 1e-6:
        why.append(f"fluid temperature outside [coldest solid, inlet] by {min(low, -high):.3g} K")
    if math.isfinite(error) and abs(error) > tol:
        why.append(f"error {error:+.3g} beyond {tol:g}")
    return ("inaccurate", "; ".join(why)) if why else ("stable", "")


def _row(sweep: str, x: float, y: float, y_label: str, outcome: str, value: float, label: str, why: str) -> dict:
    return {"sweep": sweep, "x": float(x), "y": float(y), "y_label": y_label, "outcome": outcome,
            "value": float(value), "label": label, "why": why}


def _lumped_heat_rate_W(t_s: float) -> float:
    from .cases_full import lumped_sphere

    r, _ = lumped_sphere()
    return float(np.interp(t_s, r.columns["t_s"], r.columns["heat_rate_W"]))


def ratio_study(meshes=RATIO_MESHES_M, t_end_s: float = RATIO_WINDOW_S, log=None) -> dict:
    """(a) The single sphere at each mesh with the cell kernel, the Gaussian kernel and the Gaussian on
    the cell scale alone; heat rate at ``t_end_s`` against the lumped model's."""
    from cdmelt.fullmodel.coupling import make_kernel

    from .cases_full import sphere_scene

    q_ref = _lumped_heat_rate_W(t_end_s)
    found = {"lumped_heat_rate_W": q_ref, "t_end_s": t_end_s, "runs": []}

    def cell_scale_only(run):  # the Fluent form sigma = dx / sqrt(2 a), no floor at the particle size
        run.kernel = make_kernel(run.s.grid, "gaussian", gaussian_factor=run.scene.grid.gaussian_factor)

    for cell in meshes:
        for variant in KERNEL_CODE:
            kernel = "cell" if variant == "cell" else "gaussian"
            w = watched_run(sphere_scene(cell, kernel), t_end_s,
                            setup=cell_scale_only if variant.endswith("only") else None)
            q = w["rows"][-1]["heat_rate_W"] if w["rows"] and w["step"] == round(t_end_s / w["dt_s"]) else math.nan
            error = q / q_ref - 1.0 if math.isfinite(q) else math.nan
            outcome, why = outcome_of(w, error)
            e = {"cell_m": cell, "ratio": cell / SPHERE_D_M, "kernel": variant, "outcome": outcome, "why": why,
                 "heat_rate_W": q, "error_vs_lumped": error, "steps": w["step"],
                 "alpha_s_max_initial": w.get("alpha_s_max_initial", math.nan), "shape": w.get("shape"),
                 "alpha_s_max": max((r["alpha_s_max"] for r in w["rows"]), default=math.nan),
                 "ledger": max((max(r["ledger_mass"], r["ledger_energy"]) for r in w["rows"]), default=math.nan)}
            found["runs"].append(e)
            if log:
                log(f"ratio {e['ratio']:.2f} {variant}: {outcome} {why} Q = {q:.4g} W (lumped {q_ref:.4g})")
    return found


def bed_kernel_study(meshes=BED_MESHES_M, t_end_s: float = BED_WINDOW_S, log=None) -> dict:
    """(a) in a bed: the floating ice bed (231 spheres of 26.2 mm) on each mesh with the cell and the
    Gaussian kernel; the largest solid fraction a cell met."""
    import dataclasses

    found = {"t_end_s": t_end_s, "runs": []}
    for cell in meshes:
        for kernel in ("cell", "gaussian"):
            scene = load_scene(CASES / "ice_bed_floating.toml", [f"grid.cell_size_m={cell}"])
            scene = dataclasses.replace(scene, grid=dataclasses.replace(scene.grid, kernel=kernel))
            w = watched_run(scene, t_end_s)
            outcome, why = outcome_of(w)
            e = {"cell_m": cell, "ratio": cell / BED_D_M, "kernel": kernel, "outcome": outcome, "why": why,
                 "steps": w["step"], "shape": w.get("shape"),
                 "alpha_s_max": max((r["alpha_s_max"] for r in w["rows"]), default=math.nan),
                 "ledger": max((max(r["ledger_mass"], r["ledger_energy"]) for r in w["rows"]), default=math.nan)}
            found["runs"].append(e)
            if log:
                log(f"bed {1e3 * cell:.1f} mm {kernel}: {outcome} {why} alpha_s max {e['alpha_s_max']:.4g}")
    return found


def handover_study(cell_m: float = 0.0479, log=None) -> dict:
    """(b) The sphere from its melting point, removed at beta = 0.5: half its mass handed over
    'instant'ly or 'relaxed'; every step's released mass rate, the fluid's coldest cell and the
    fluid step's convergence, until nothing is pending."""
    found = {}
    for mode in HANDOVER_CODE:
        scene = load_scene(CASES / "single_ice_sphere.toml",
                           _sphere_overrides(cell_m) + ["solids.ice.T_initial_K=273.15",
                                                        f"physics.removal_beta={HANDOVER_BETA}",
                                                        f"physics.removal_handover={mode}"])
        after = []

        def done(run):  # ten steps past the last release
            if run.finished():
                after.append(1)
            return len(after) > 10

        w = watched_run(scene, 300.0, stop=done)
        rows = w["rows"]
        t = np.array([r["t_s"] for r in rows])
        rate = np.array([r["released_kg_s"] for r in rows])
        removal = int(np.flatnonzero(np.array([r["particles"] for r in rows]) == 0)[0]) if rows else -1
        before = rate[max(removal - 10, 0):removal]
        outcome, why = outcome_of(w)
        e = {"mode": mode, "outcome": outcome, "why": why, "removal_s": float(t[removal]),
             "removed_mass_kg": w["m0_kg"] * (1.0 - HANDOVER_BETA), "melt_rate_before_kg_s": float(before.mean()),
             "peak_release_kg_s": float(rate[removal:].max()),
             "spike_factor": float(rate[removal:].max() / before.mean()),
             "T_fluid_min_K": float(min(r["T_fluid_min_K"] for r in rows)),
             "T_fluid_min_before_K": float(min(r["T_fluid_min_K"] for r in rows[:removal])),
             "outer_iterations_max": int(max(r["outer_iterations"] for r in rows)),
             "ledger": max(max(r["ledger_mass"], r["ledger_energy"]) for r in rows),
             "all_released_s": float(t[-1]), "t_s": t.tolist(), "released_kg_s": rate.tolist(),
             "T_fluid_min_series_K": [r["T_fluid_min_K"] for r in rows]}
        found[mode] = e
        if log:
            log(f"hand-over {mode}: {outcome} {why} spike x{e['spike_factor']:.3g}, T_min {e['T_fluid_min_K']:.2f} K")
    return found


def _sphere_overrides(cell_m: float) -> list[str]:
    from .cases_full import CHANNEL

    return list(CHANNEL) + [f"grid.cell_size_m={cell_m}"]


def step_size_study(steps_s=STEP_SIZES_S, t_end_s: float = STEP_WINDOW_S, log=None) -> dict:
    """(c) The floating ice bed (thesis §4.3.1, 0.1 m/s, 303.15 K) for ``t_end_s`` at each fluid step;
    the melted mass at the end against the smallest step's, and the largest convective Courant
    number u dt / dx and drag number c dt / m (dt over the particle relaxation time) the run met."""
    found = {"t_end_s": t_end_s, "runs": []}
    ref = None
    for dt in sorted(steps_s):
        scene = load_scene(CASES / "ice_bed_floating.toml", [f"numerics.dt_s={dt}", f"numerics.t_end_s={t_end_s}"])
        t0 = time.perf_counter()
        w = watched_run(scene, t_end_s)
        wall = time.perf_counter() - t0
        complete = w["rows"] and w["step"] == round(t_end_s / dt)
        melted = w["m0_kg"] - w["rows"][-1]["solid_kg"] if complete else math.nan
        if ref is None:
            ref = melted
        error = melted / ref - 1.0 if math.isfinite(melted) and dt != min(steps_s) else math.nan
        outcome, why = outcome_of(w, error)
        e = {"dt_s": dt, "outcome": outcome, "why": why, "melted_kg": melted, "error_vs_smallest_step": error,
             "cfl_max": max((r["cfl"] for r in w["rows"]), default=math.nan),
             "drag_number_max": max((r["drag_number"] for r in w["rows"]), default=math.nan),
             "unconverged_steps": sum(not r["converged"] for r in w["rows"]),
             "outer_iterations_max": max((r["outer_iterations"] for r in w["rows"]), default=0),
             "ledger": max((max(r["ledger_mass"], r["ledger_energy"]) for r in w["rows"]), default=math.nan),
             "steps": w["step"], "wall_s": wall}
        found["runs"].append(e)
        if log:
            log(f"dt {dt:g} s: {outcome} {why} melted {melted:.4g} kg (err {error:+.3g}), CFL {e['cfl_max']:.3g}, "
                f"c dt/m {e['drag_number_max']:.3g}, wall {wall:.0f} s")
    return found


def stability_rows(ratio: dict, bed: dict, hand: dict, steps: dict) -> list[dict]:
    """The CaseResult.stability rows of the studies."""
    rows = []
    for e in ratio["runs"]:
        rows.append(_row("single sphere: cell-to-particle ratio", e["ratio"], KERNEL_CODE[e["kernel"]],
                         "kernel (0 cell, 1 Gaussian, 2 Gaussian cell scale only)", e["outcome"],
                         e["error_vs_lumped"], f"{e['kernel']} at {1e3 * e['cell_m']:.1f} mm", e["why"]))
    for e in bed["runs"]:
        rows.append(_row("floating bed: cell-to-particle ratio", e["ratio"], KERNEL_CODE[e["kernel"]],
                         "kernel (0 cell, 1 Gaussian)", e["outcome"], e["alpha_s_max"],
                         f"{e['kernel']} at {1e3 * e['cell_m']:.1f} mm", e["why"]))
    for mode, e in hand.items():
        rows.append(_row("sphere removed at beta = 0.5: released rate / melt rate", e["spike_factor"],
                         HANDOVER_CODE[mode], "hand-over (0 instant, 1 relaxed)", e["outcome"], e["spike_factor"],
                         mode, e["why"]))
    for e in steps["runs"]:
        rows.append(_row("floating bed: Courant number u dt/dx", e["cfl_max"], e["drag_number_max"],
                         "drag number c dt / m", e["outcome"], e["error_vs_smallest_step"], f"dt {e['dt_s']:g} s",
                         e["why"]))
    return rows


OUTCOME_STYLE = {"stable": ("tab:green", "o"), "inaccurate": ("tab:orange", "s"),
                 "stopped with diagnostic": ("tab:purple", "D"), "diverged": ("tab:red", "x")}


def stability_charts(rows: list[dict], ratio: dict, bed: dict, hand: dict, steps: dict, out: Path) -> list[str]:
    """One panel per study: the two outcome maps, and the released mass rate and coldest fluid cell of the
    two hand-overs."""
    fig, axes = figure(5, width_in=4.0)
    maps = (("single sphere: cell-to-particle ratio", lambda r: f"{r['label'].split(' at ')[1]}"),
            ("floating bed: cell-to-particle ratio", lambda r: f"{r['label'].split(' at ')[1]}"),
            ("floating bed: Courant number u dt/dx", lambda r: r["label"]))
    for ax, (sweep, tag) in zip(axes[:3], maps):
        sel = [r for r in rows if r["sweep"] == sweep]
        for outcome, (color, marker) in OUTCOME_STYLE.items():
            pts = [r for r in sel if r["outcome"] == outcome]
            if pts:
                ax.scatter([r["x"] for r in pts], [r["y"] for r in pts], c=color, marker=marker, s=40, label=outcome)
        for r in sel:
            ax.annotate(tag(r), (r["x"], r["y"]), fontsize=6, xytext=(3, 4), textcoords="offset points")
        ax.set_xscale("log")
        ax.axvline(1.0, color="k", lw=0.6, ls=":")
        ax.legend(fontsize=6, loc="upper center", ncol=2)
    axes[0].set(xlabel="cell-to-particle ratio (cell edge / 36 mm)", title="(a) single ice sphere, first "
                f"{ratio['t_end_s']:g} s", ylim=(-0.5, 3.2))
    for ax, runs in ((axes[0], ratio["runs"]), (axes[1], bed["runs"])):
        ticks = sorted({round(e["ratio"], 2) for e in runs})
        ax.set_xticks(ticks, [f"{t:g}" for t in ticks], fontsize=7)
        ax.set_xticks([], minor=True)
    axes[0].set_yticks(list(KERNEL_CODE.values()), ["cell", "Gaussian", "Gaussian,\ncell scale only"], fontsize=7)
    axes[1].set(xlabel="cell-to-particle ratio (cell edge / 26.2 mm)", ylim=(-0.5, 1.8),
                title=f"(a) floating bed, first {bed['t_end_s']:g} s")
    axes[1].set_yticks([0.0, 1.0], ["cell", "Gaussian"], fontsize=7)
    axes[2].set(xlabel="largest Courant number u dt / dx", ylabel="largest drag number c dt / m", yscale="log",
                title=f"(c) floating bed, first {steps['t_end_s']:g} s", ylim=(0.03, 60.0))
    axes[2].axhline(1.0, color="k", lw=0.6, ls=":")
    ax_r, ax_t = axes[3], axes[4]
    for mode, e in hand.items():
        ax_r.semilogy(e["t_s"], np.maximum(np.asarray(e["released_kg_s"]) * 1e3, 1e-3),
                      label=f"{mode} ({e['outcome']})")
        ax_t.plot(e["t_s"], e["T_fluid_min_series_K"], label=mode)
    ax_r.set(xlabel="t [s]", ylabel="mass released to the fluid [g/s]",
             title=f"(b) sphere removed at beta = {HANDOVER_BETA}")
    ax_t.set(xlabel="t [s]", ylabel="coldest fluid cell [K]", title="(b) fluid next to the removal")
    ax_r.legend(fontsize=6)
    ax_t.legend(fontsize=6)
    return [save(fig, out, "fullmodel_stability.png")]


def stability_study(out: Path, log=print) -> dict:
    """The three studies, their rows and chart."""
    t0 = time.perf_counter()
    ratio = ratio_study(log=log)
    bed = bed_kernel_study(log=log)
    t1 = time.perf_counter()
    hand = handover_study(log=log)
    t2 = time.perf_counter()
    steps = step_size_study(log=log)
    t3 = time.perf_counter()
    rows = stability_rows(ratio, bed, hand, steps)
    return {"ratio": ratio, "bed_kernel": bed, "handover": hand, "steps": steps, "rows": rows,
            "wall_s": {"ratio and bed kernels": t1 - t0, "handover": t2 - t1, "steps": t3 - t2},
            "plots": stability_charts(rows, ratio, bed, hand, steps, out)}


# ------------------------------------------------------------------------------------------------ the cases


def _max_ledger(st: dict) -> float:
    values = [e["ledger"] for e in st["ratio"]["runs"] + st["bed_kernel"]["runs"] + st["steps"]["runs"]
              + list(st["handover"].values())]
    values = [v for v in values if math.isfinite(v)]
    return max(values) if values else math.nan


@case("full_stability", "Full model: stability where the methods fail (cell-to-particle ratio below 1, a large "
      "removal, fluid steps past the CFL and drag-relaxation limits)", suite="full",
      scenes=("single_ice_sphere.toml", "ice_bed_floating.toml"), models=("full",))
def full_stability(out: Path) -> CaseResult:
    res = CaseResult("full_stability", "Full model: stability where the methods fail")
    res.setup = (f"(a) 36 mm ice sphere fixed in the 500 x 152 x 130 mm channel (thesis §4.2), meshes "
                 f"{', '.join(f'{1e3 * c:.1f}' for c in RATIO_MESHES_M)} mm, cell kernel, Gaussian kernel (factor 6), "
                 f"Gaussian on the cell scale only; the first {RATIO_WINDOW_S:g} s of the melt (shortened run: the "
                 f"ratio is lowest at the start), heat rate against the lumped model; the floating ice bed (thesis "
                 f"§4.3.1) on EL {', '.join(f'{1e3 * c:.1f}' for c in BED_MESHES_M)} mm with both kernels for the "
                 f"first {BED_WINDOW_S:g} s (shortened run). (b) the sphere from 273.15 K, "
                 f"removed at beta = {HANDOVER_BETA} (half its mass at once), instant vs relaxed hand-over, 47.9 mm "
                 f"mesh, until everything is released. (c) the floating ice bed (thesis §4.3.1, 231 spheres, "
                 f"0.1 m/s), "
                 f"fluid steps {', '.join(f'{d:g}' for d in STEP_SIZES_S)} s for the first {STEP_WINDOW_S:g} s "
                 f"(shortened run), melted mass against the smallest step. Outcomes: 'stopped with diagnostic' "
                 f"(SolverDivergedError/ConfigError/ModelRangeError), 'diverged' (NaN without a diagnostic, or any "
                 f"other exception), 'inaccurate' (unconverged steps, ledger > {LEDGER_LIMIT:g}, fluid temperature "
                 f"outside [coldest solid, inlet], or error > {ACCURACY_REL:g}), else 'stable'.")
    st = stability_study(out, log=None)
    res.stability = st["rows"]
    res.plots += st["plots"]
    res.wall_s.update({f"study {k}": v for k, v in st["wall_s"].items()})
    for r in st["rows"]:
        if r["why"]:
            res.notes.append(f"{r['sweep']} / {r['label']}: {r['outcome']}: {r['why']}")
    diverged = [r for r in st["rows"] if r["outcome"] == "diverged"]
    res.checks.append(check_true("no path ends in NaN or an undiagnosed failure", "full", len(diverged),
                                 not diverged, "0 'diverged' rows",
                                 "required: stable, or a clear diagnostic before NaN"))
    cell_small = [e for e in st["ratio"]["runs"] if e["kernel"] == "cell" and e["ratio"] < 0.8]
    res.checks.append(check_true("cell kernel with the sphere larger than its cell stops before the first step",
                                 "full", len(cell_small), all(e["outcome"] == "stopped with diagnostic"
                                                              for e in cell_small) and bool(cell_small),
                                 "ConfigError naming the cell",
                                 "V_p / V_cell = (pi/6)(d/dx)^3 > 1 for dx/d < 0.81: no room for fluid"))
    thesis_mesh = [e for e in st["ratio"]["runs"] if e["kernel"] == "gaussian" and e["cell_m"] == 0.0239]
    res.checks.append(check_true("Gaussian kernel stable at the thesis's 23.9 mm mesh (ratio 0.66)", "full",
                                 thesis_mesh[0]["ratio"] if thesis_mesh else math.nan,
                                 bool(thesis_mesh) and thesis_mesh[0]["outcome"] in ("stable", "inaccurate"),
                                 "runs without a stop",
                                 "thesis §4.2.3: stable at a size ratio below 1 with the Gaussian kernel"))
    bed_small = [e for e in st["bed_kernel"]["runs"] if e["cell_m"] == min(BED_MESHES_M)]
    res.checks.append(check_true("cell kernel in the bed on the 18.1 mm mesh stops before the first step", "full",
                                 len(bed_small), any(e["kernel"] == "cell" and e["outcome"] ==
                                                     "stopped with diagnostic" for e in bed_small),
                                 "ConfigError naming the cell",
                                 "V_p / V_cell = (pi/6) 0.0262^3 / (0.3/17 * 0.152/8 * 0.1/6) = 1.685 > 1"))
    for e in (e for e in st["bed_kernel"]["runs"] if math.isfinite(e["alpha_s_max"])):
        res.checks.append(reported(f"floating bed, {e['kernel']} kernel, EL {1e3 * e['cell_m']:.1f} mm: largest "
                                   f"alpha_s [-]", "full", e["alpha_s_max"], f"outcome: {e['outcome']}",
                                   note="thesis §4.3.2: 18.1 mm went unstable in Fluent" if e["cell_m"] < 0.02
                                   else ""))
    relaxed = st["handover"]["relaxed"]
    res.checks.append(check_true("relaxed hand-over: no release above the melting rate before removal", "full",
                                 relaxed["spike_factor"], relaxed["spike_factor"] <= 1.0 + 1e-9,
                                 "peak / melt rate <= 1", "thesis §3.3.3: hand-over without a stability spike"))
    res.checks.append(reported("instant hand-over: peak release / melting rate before removal [-]", "full",
                               st["handover"]["instant"]["spike_factor"], "this run"))
    for mode, e in st["handover"].items():
        res.checks.append(reported(f"{mode} hand-over: coldest fluid cell [K]", "full", e["T_fluid_min_K"],
                                   "this run", note=f"before removal {e['T_fluid_min_before_K']:.3f} K"))
    for e in st["steps"]["runs"]:
        if math.isfinite(e["error_vs_smallest_step"]):
            res.checks.append(reported(f"floating bed, dt = {e['dt_s']:g} s: melted mass vs dt = "
                                       f"{min(STEP_SIZES_S):g} s [-]", "full", e["error_vs_smallest_step"],
                                       f"same scene at dt = {min(STEP_SIZES_S):g} s",
                                       note=f"CFL {e['cfl_max']:.3g}, c dt/m {e['drag_number_max']:.3g}"))
    for e in st["ratio"]["runs"]:
        if math.isfinite(e["error_vs_lumped"]):
            res.checks.append(reported(f"sphere heat rate at {RATIO_WINDOW_S:g} s vs lumped ({e['kernel']}, ratio "
                                       f"{e['ratio']:.2f}) [-]", "full", e["error_vs_lumped"],
                                       "lumped model, same toolkit laws, slip = inlet speed"))
    res.checks.append(check_below("largest ledger closure of the runs that ran", "full", _max_ledger(st), LEDGER_LIMIT,
                                  "stored change = inflow - outflow", "required closure: 1e-6 relative"))
    res.ledger["full (stability runs)"] = _max_ledger(st)
    return res


@case("full_nonfloating_bed", "Non-floating ice bed (thesis §4.3.3): porosity and interface for the 12 (K, eta) "
      "pairs of Table 4.3", suite="full", scenes=(NONFLOATING,), models=("full",))
def full_nonfloating_bed(out: Path) -> CaseResult:
    res = CaseResult("full_nonfloating_bed", "Non-floating ice bed (thesis §4.3.3): K and eta of Table 4.3")
    res.setup = ("115 ice spheres of 26.2 mm (1.0 kg, 253.15 K), 303.15 K water at 0.13 m/s, 300 x 152 x 100 mm, "
                 "EL 36.2 mm, Gaussian kernel, CFD 0.1 s, DEM 0.1 ms, to 60 s, the scene's full settings; porosity "
                 "of the cells with alpha_f <= 0.8 and the alpha_f = 0.8 interface on the mid-plane of the width "
                 "at 50 and 60 s. Reported, not tuned; the thesis found both insensitive to K and eta here.")
    n = nonfloating_study(out, log=None)
    res.plots += n["plots"]
    for label, e in n["pairs"].items():
        res.wall_s[label] = e["wall_s"]
        for f in e["fields"]:
            res.checks.append(reported(f"{label}: porosity of cells with alpha_f <= 0.8 at {f['t_s']:.0f} s [-]",
                                       "full", f["porosity"], "this run",
                                       note=f"{f['bed_cells']} cells, {f['particles']} particles, "
                                            f"{f['solid_mass_kg']:.3f} kg left"))
            res.checks.append(reported(f"{label}: mean upstream face of the bed (alpha_f = 0.8, mid-plane) at "
                                       f"{f['t_s']:.0f} s [m]", "full", f["interface_mean_x_m"], "this run"))
        for q, v in e["ledger_max_relative_error"].items():
            res.checks.append(check_below(f"{label}: {q} ledger closure", "full", v, LEDGER_LIMIT,
                                          "stored change = inflow - outflow", "required closure: 1e-6 relative"))
    for t, s in n["spread"].items():
        if not s["porosity_pairs_with_bed"]:
            res.notes.append(f"at {t[1:]} s no pair has a cell with alpha_f <= 0.8: the bed has melted below one "
                             "cell's worth of packed solid")
        res.checks.append(reported(f"porosity range over the 12 pairs at {t[1:]} s [-]", "full", s["porosity_range"],
                                   "thesis §4.3.3: 'not significantly affected' by K and eta",
                                   note=f"{s['porosity_pairs_with_bed']} pairs with a bed"))
        res.checks.append(reported(f"upstream-face range over the 12 pairs at {t[1:]} s [m]", "full",
                                   s["interface_x_m_range"], "thesis §4.3.3"))
    res.ledger["full"] = max(v for e in n["pairs"].values() for v in e["ledger_max_relative_error"].values())
    return res


def _write(name: str, data: dict):
    RESULTS.mkdir(parents=True, exist_ok=True)
    (RESULTS / name).write_text(json.dumps(data, indent=1, default=float))


if __name__ == "__main__":  # pragma: no cover - writes the tables and charts of the report
    if "--bed-only" not in sys.argv:
        st = stability_study(RESULTS)
        _write("fullmodel_stability.json", st)
    if "--stability-only" not in sys.argv:
        bed = nonfloating_study(RESULTS / "fullmodel_nonfloating")
        _write("fullmodel_nonfloating.json", bed)
        (RESULTS / "fullmodel_nonfloating.md").write_text(bed["table"])
