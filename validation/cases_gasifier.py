"""1D slagging shaft gasifier (thesis ch. 6): the with/without-recycling protocol, a long run, and the
sensitivity to every assumed parameter.

All three cases are in the ``full`` suite. Run one directly with::

    PYTHONPATH=. python -m cdmelt.validation.cases_gasifier {recycling,long,sensitivity} [OUT_DIR]

which prints its checks. The sensitivity study runs the sweep validation/cases/sweeps/gasifier_sensitivity.toml
on the sweep engine (a folder per case, ``sweep.csv``, finished cases skipped when run again into the same
folder); ``--workers N`` runs its cases on a local Dask cluster, ``--labels`` only the named ones.

The thesis's protocol (5000 s start-up, 600 s with and without recycling) is a
transient: its figures are window means with their standard deviations. The steady states (the start-up
marched until the relative accumulation per step stays below 1e-3, :mod:`reduced.gasifier1d.model`) are
reported beside them and make the sensitivity table.
"""

from __future__ import annotations

import csv
import dataclasses
import math
import sys
import time
from pathlib import Path

import numpy as np

from cdmelt.reduced.gasifier1d import run as g1d
from cdmelt.reduced.gasifier1d.model import WINDOW_STEPS
from cdmelt.reduced.gasifier1d.params import GasifierParams, params_from_scene
from cdmelt.reduced.gasifier1d.transient import branch
from cdmelt.toolkit import particle_laws as pl
from cdmelt.toolkit import refdata
from cdmelt.toolkit.errors import ConfigError
from cdmelt.toolkit.gasmix import SPECIES
from cdmelt.toolkit.scene import load_scene

from .plotting import figure, save
from .registry import CaseResult, Check, Table, case, check_below, check_true, reported
from .studies import SWEEPS, StudyCase, run_study

SCENE = Path(__file__).parent / "cases" / "gasifier.toml"
MODEL = "cdmelt.reduced.gasifier1d"
LEDGER_TOL = 1e-6
STEADY_START, STEADY_CRITERION = "relaxed", "window"
"""How the recycling case solves its steady states (reduced.gasifier1d.model)."""
LONG_T_END_S = 24000.0
LONG_WINDOW_S = 4000.0
LATE_T_END_S = 8600.0

SENSITIVITY_SWEEP = "gasifier_sensitivity.toml"
"""The sweep file (validation/cases/sweeps) of the sensitivity study: the base case and each assumed parameter
at two values, one at a time, as scene keys."""
UNCERTAINTY_SWEEP = "gasifier_uncertainty.toml"
"""The sweep file of the uncertainty study: a seeded Latin hypercube over stated ranges of the assumed inputs."""
SHAFT_SIZE_KEYS = {"geometry.size_m.0": "bottom_diameter_m", "geometry.size_m.1": "top_diameter_m",
                   "geometry.size_m.2": "height_m"}
"""The GasifierParams field each element of a shaft scene's ``geometry.size_m`` sets (params_from_scene)."""
SENSITIVITY_QUANTITIES = ("slag_tap_T_K", "slag_tap_kg_h", "holdup_liquid_kg", "gas_T_bottom_K", "gas_T_bed_surface_K",
                          "gas_T_freeboard_K", "gas_T_exit_K", "bed_surface_m", "X_exit_CO", "X_exit_H2")
SENSITIVITY_COLUMNS = ["parameter", "value", "steady", "t_steady_s", "residual", "wall_s",
                       *(f for q in SENSITIVITY_QUANTITIES for f in (q, q + "_std")), "diagnostic"]
"""Columns of gasifier_sensitivity.csv: t_steady_s is the time the criterion was met (the last simulated time
if it was not), residual the one it judged last, wall_s the steady solve's (start included)."""


def base_params(**changes) -> GasifierParams:
    return params_from_scene(load_scene(SCENE), **changes)


def _fmt(ms):
    return f"{ms[0]:.4g} +- {ms[1]:.2g}"


def _ledger_checks(res, label, shaft):
    el, en = shaft.ledger.run_closure()
    res.checks.append(check_below(f"{label}: element closure C, H, O, N (max, whole run)", MODEL, max(el.values()),
                                  LEDGER_TOL, "in = out + accumulated (reduced.gasifier1d.ledger)"))
    res.checks.append(check_below(f"{label}: energy closure (whole run, heat scale)", MODEL, en, LEDGER_TOL,
                                  "in = out + accumulated, over the heat the gasifier moves"))
    return en


@case("gasifier_recycling", "Slagging gasifier: 600 s with and without slag recycling after a 5000 s start-up",
      suite="full", scenes=("gasifier.toml",), models=(MODEL,))
def gasifier_recycling(out: Path) -> CaseResult:
    res = CaseResult("gasifier_recycling", "Slagging gasifier: with vs without recycling (thesis §6.3-6.4)")
    params = base_params()
    res.setup = ("1D shaft, scene validation/cases/gasifier.toml (feeds of §6.3; enrichment, secondary air, "
                 "shaft, wall loss, start-up coke bed ASSUMED), start-up with recycling to 5000 s, then 600 s "
                 "with (R) and without (NR) recycling from the same state; metrics: means +- std over the "
                 "600 s.")
    t0 = time.perf_counter()
    runs = g1d.recycling_protocol(params)
    res.wall_s[MODEL] = time.perf_counter() - t0
    m = {tag: g1d.window_metrics(runs[tag][1], 600.0) for tag in ("R", "NR")}
    for tag in ("R", "NR"):
        res.ledger[f"{MODEL} {tag}"] = _ledger_checks(res, tag, runs[tag][0])
    obs = refdata.stated("slag_outlet_temperature_observed_K")
    thesis = {"R": refdata.stated("slag_outlet_temperature_recycling_K"),
              "NR": refdata.stated("slag_outlet_temperature_no_recycling_K")}
    for tag in ("R", "NR"):
        mt = m[tag]["slag_tap_T_K"]
        res.checks.append(reported(f"{tag}: slag tap temperature [K] (mean; std {mt[1]:.0f} K)", MODEL, mt[0],
                                   f"observed {obs.value:.0f} +- {obs.uncertainty:.0f} K (thesis §6.4, ref. 161); "
                                   f"thesis {thesis[tag].value:.0f} +- {thesis[tag].uncertainty:.0f} K",
                                   reference=obs.value))
    zones = (("gas_T_bottom_K", "design_molten_noncombustibles_temperature_K", "gas at the main tuyeres (tap zone)"),
             ("gas_T_bed_surface_K", "design_zone2_gas_temperature_K", "gas at the bed surface (zone 2)"),
             ("gas_T_freeboard_K", "design_zone3_gas_temperature_min_K", "freeboard mean (zone 3, minimum)"))
    for key, ref, what in zones:
        s = refdata.stated(ref)
        for tag in ("R", "NR"):
            res.checks.append(reported(f"{tag}: {what} [K] (std {m[tag][key][1]:.0f} K)", MODEL, m[tag][key][0],
                                       f"{s.summary} ({s.section})", reference=s.value))
    for tag in ("R", "NR"):
        for key, what in (("slag_tap_kg_h", "slag tapping rate [kg/h]"),
                          ("holdup_liquid_kg", "liquid slag hold-up in the bed [kg]")):
            res.checks.append(reported(f"{tag}: {what} (std {m[tag][key][1]:.3g})", MODEL, m[tag][key][0],
                                       "thesis §6.4 (figures not digitised)"))
        res.checks.append(reported(f"{tag}: liquid cells flooded by the gas (max)", MODEL,
                                   float(np.max(runs[tag][1].arrays()["liquid_flooded_cells"])),
                                   "0: the liquid drains everywhere"))
        res.checks.append(reported(f"{tag}: coldest liquid in the bed [K] (min over the window)", MODEL,
                                   float(np.nanmin(runs[tag][1].arrays()["liquid_T_min_K"][-30:])),
                                   "solidus 1421 K (the liquid is not refrozen below it)"))
        res.checks.append(reported(f"{tag}: freeboard gas residence [s]", MODEL, m[tag]["freeboard_residence_s"][0],
                                   "design: zone 3 residence >= 2 s", reference=2.0))
        res.checks.append(reported(f"{tag}: bed surface height [m]", MODEL, m[tag]["bed_surface_m"][0],
                                   "thesis §6.4: near 1.0 m (a result here: the burden rests on the tuyeres)",
                                   reference=1.0))
        for sp in SPECIES:
            res.checks.append(reported(f"{tag}: exit mole fraction {sp}", MODEL, m[tag][f"X_exit_{sp}"][0],
                                       "thesis Fig. 6.6 (not digitised)"))
    d60 = refdata.stated("freeboard_temperature_increase_with_recycling_K")
    for key in ("slag_tap_T_K", "slag_tap_kg_h", "holdup_liquid_kg", "holdup_slag_kg", "gas_T_bottom_K",
                "gas_T_bed_surface_K",
                "gas_T_freeboard_K", "gas_T_exit_K"):
        res.checks.append(reported(f"R - NR: {key}", MODEL, m["R"][key][0] - m["NR"][key][0],
                                   f"thesis §6.4: R about {d60.value:.0f} K hotter (gas, bed and freeboard)",
                                   reference=d60.value if key.startswith("gas_T") else None))
    # the solids take longer than 600 s to descend to the melting zone, so the tap only feels the stopped
    # recycling later: both branches continued to LATE_T_END_S, means over its last 600 s
    late = {}
    for tag in ("R", "NR"):
        sh, series = runs[tag]
        g1d.run_shaft(sh, LATE_T_END_S, series)
        late[tag] = g1d.window_metrics(series, 600.0)
        for key, what in (("slag_tap_T_K", "slag tap temperature [K]"), ("slag_tap_kg_h", "slag tapping rate [kg/h]"),
                          ("holdup_liquid_kg", "liquid slag hold-up [kg]"), ("gas_T_bed_surface_K",
                                                                             "gas at the bed surface [K]"),
                          ("gas_T_freeboard_K", "freeboard mean gas [K]")):
            res.checks.append(reported(f"{tag} at {LATE_T_END_S - 600:.0f}-{LATE_T_END_S:.0f} s: {what} (std "
                                       f"{late[tag][key][1]:.3g})", MODEL, late[tag][key][0],
                                       "the branches continued past the thesis's 600 s"))
    for key in ("slag_tap_T_K", "slag_tap_kg_h", "holdup_liquid_kg", "gas_T_bed_surface_K", "gas_T_freeboard_K"):
        res.checks.append(reported(f"R - NR at {LATE_T_END_S - 600:.0f}-{LATE_T_END_S:.0f} s: {key}", MODEL,
                                   late["R"][key][0] - late["NR"][key][0], "thesis §6.4: R about 60 K hotter",
                                   reference=d60.value if key.startswith("gas_T") else None))
    # the steady states, each from its relaxed start (reduced.gasifier1d.model: the sweeps, the relaxation, then
    # the march judged by the window criterion); NR also continued from the R steady state (recycling stopped,
    # the thesis's protocol), to show that both reach the same state
    steady_R, st_R = g1d.run_steady(params, start=STEADY_START, criterion=STEADY_CRITERION)
    params_NR = params.replace(slag_recycle_kg_h=0.0)
    steady_NR, st_NR = g1d.run_steady(params_NR, start=STEADY_START, criterion=STEADY_CRITERION)
    branched_NR, st_bNR = g1d.run_steady(params_NR, shaft=branch(steady_R.shaft, slag_recycle_kg_h=0.0),
                                         criterion=STEADY_CRITERION)
    steady = {"R": steady_R.metrics, "NR": steady_NR.metrics}
    for key, tol, unit in (("slag_tap_T_K", 2.0, "K"), ("gas_T_bottom_K", 2.0, "K"), ("gas_T_exit_K", 2.0, "K")):
        res.checks.append(check_below(f"NR steady from the R steady state vs from its relaxed start: |d {key}| "
                                      f"[{unit}]", MODEL, abs(branched_NR.metrics[key][0] - steady_NR.metrics[key][0]),
                                      tol, "one steady state whatever the start"))
    for tag, r, st in (("R", steady_R, st_R), ("NR", steady_NR, st_NR), ("NR from R", branched_NR, st_bNR)):
        res.ledger[f"{MODEL} {tag} steady"] = _ledger_checks(res, f"{tag} steady", r.shaft)
        res.checks.append(reported(f"{tag} steady: reached (accumulation over {WINDOW_STEPS} steps < "
                                   f"{params.steady_tol:g} of the throughput) at t [s]", MODEL, st.t_steady_s,
                                   f"{st.start_steps} steps of start + {st.steps} of march, {st.wall_time_s:.1f} s "
                                   "wall; target: steady state in under 5 s (wall)"))
        if tag == "NR from R":
            continue
        for key, what, ref in (("slag_tap_T_K", "slag tap temperature [K]", obs.value),
                               ("slag_tap_kg_h", "slag tapping rate [kg/h]", None),
                               ("holdup_liquid_kg", "liquid slag hold-up [kg]", None),
                               ("gas_T_bottom_K", "gas at the main tuyeres [K]", 1800.0),
                               ("gas_T_bed_surface_K", "gas at the bed surface (zone 2) [K]", 900.0),
                               ("gas_T_freeboard_K", "freeboard mean gas (zone 3) [K]", 1100.0),
                               ("gas_T_exit_K", "exit gas [K]", None),
                               ("bed_surface_m", "bed surface height [m]", 1.0)):
            res.checks.append(reported(f"{tag} steady: {what}", MODEL, r.metrics[key][0],
                                       "steady state (references as for the transient above)", reference=ref))
        for sp in SPECIES:
            res.checks.append(reported(f"{tag} steady: exit mole fraction {sp}", MODEL, r.metrics[f"X_exit_{sp}"][0],
                                       "thesis Fig. 6.6 (not digitised)"))
    for key in ("slag_tap_T_K", "slag_tap_kg_h", "holdup_liquid_kg", "gas_T_bottom_K", "gas_T_bed_surface_K",
                "gas_T_freeboard_K", "gas_T_exit_K"):
        res.checks.append(reported(f"R - NR steady: {key}", MODEL, steady["R"][key][0] - steady["NR"][key][0],
                                   f"thesis §6.4: R about {d60.value:.0f} K hotter (gas, bed and freeboard)",
                                   reference=d60.value if key.startswith("gas_T") else None))
    life = g1d.particle_life(runs["R"][0])
    sel = (life["removal_t_s"] > 5000.0) & (life["removal_t_s"] <= 5600.0)
    s1517 = refdata.stated("msw_sample_removal_temperature_K")
    if sel.any():
        res.checks.append(reported("R: MSW removal temperature [K] (mean over 5000-5600 s)", MODEL,
                                   float(np.average(life["removal_T_K"][sel], weights=life["removal_count"][sel])),
                                   f"thesis §6.4: {s1517.value:.0f} K",
                                   reference=s1517.value))
    drying = life["law"] == pl.LAW_VAPORIZATION
    s373 = refdata.stated("msw_vaporization_temperature_K")
    if drying.any():
        res.checks.append(reported("R: MSW temperature while drying [K] (median over the column)", MODEL,
                                   float(np.median(life["T_K"][drying])), f"thesis §6.4: about {s373.value:.0f} K",
                                   reference=s373.value))
    res.notes.append("Liquid slag hold-up: the melt percolates down the bed (film drainage against the Gidaspow "
                     "liquid-solid drag, gas drag on Eq. 51 droplets; ASSUMED viscosity 25 Pa s, density 2200 "
                     "kg/m3) and is tapped at the main-tuyere level; holdup_liquid_kg is the liquid in the bed, "
                     "holdup_slag_kg the solid recycled slag.")
    fig, (ax1, ax2) = figure(ncols=2)
    for tag, style in (("R", "-"), ("NR", "--")):
        a = runs[tag][1].arrays()
        ax1.plot(a["t_s"], a["slag_tap_T_K"], style, label=f"tap {tag}")
        ax1.plot(a["t_s"], a["gas_T_exit_K"], style, label=f"exit gas {tag}")
        sh = runs[tag][0]
        ax2.plot(sh.gas.T_K, sh.grid.z_m, style, label=f"gas {tag} at {sh.t_s:.0f} s")
    ax1.axhspan(obs.value - obs.uncertainty, obs.value + obs.uncertainty, color="0.85", label="observed tap")
    ax1.set_xlabel("t [s]"), ax1.set_ylabel("T [K]"), ax1.legend(fontsize=7)
    ax2.set_xlabel("T [K]"), ax2.set_ylabel("z [m]"), ax2.legend(fontsize=7)
    res.plots.append(save(fig, out, "gasifier_recycling.png"))
    res.notes.append("Grid dependence: benchmarks/results/gasifier1d_grid.csv and .md (reduced.gasifier1d.grid).")
    res.notes.append("Assumptions are not tuned to any reference. At 5000-5600 s the start-up is not over (the "
                     "coke bed still burns down); the steady states follow the thesis's protocol.")
    return res


@case("gasifier_long_run", "Slagging gasifier: a run far past the thesis's 5600 s", suite="full",
      scenes=("gasifier.toml",), models=(MODEL,))
def gasifier_long_run(out: Path) -> CaseResult:
    res = CaseResult("gasifier_long_run", f"Slagging gasifier: {LONG_T_END_S:.0f} s with recycling")
    params = base_params()
    res.setup = f"scene gasifier.toml from the start-up to {LONG_T_END_S:.0f} s; means over the last " \
                f"{LONG_WINDOW_S:.0f} s"
    t0 = time.perf_counter()
    r = g1d.run_params(params, LONG_T_END_S, LONG_WINDOW_S)
    res.wall_s[MODEL] = time.perf_counter() - t0
    res.ledger[MODEL] = _ledger_checks(res, "long", r.shaft)
    res.checks.append(check_true("ran to the end without a diagnostic [s]", MODEL, r.shaft.t_s,
                                 r.shaft.t_s >= LONG_T_END_S - 1e-6, f">= {LONG_T_END_S:.0f} s",
                                 "thesis §6.4: its run stopped at 5600 s"))
    for key in ("slag_tap_T_K", "slag_tap_kg_h", "gas_T_bottom_K", "gas_T_bed_surface_K", "gas_T_freeboard_K",
                "gas_T_exit_K", "bed_surface_m", "holdup_coal_kg", "holdup_slag_kg", "holdup_liquid_kg",
                "steady_residual",
                *(f"X_exit_{s}" for s in SPECIES)):
        res.checks.append(reported(f"{key} (std {r.metrics[key][1]:.3g})", MODEL, r.metrics[key][0],
                                   f"mean over the last {LONG_WINDOW_S:.0f} s"))
    wa = r.metrics["window_accumulation"]
    res.checks.append(reported(f"accumulation over the last {LONG_WINDOW_S:.0f} s / throughput (max of C, H, O, N, "
                               "energy)", MODEL, max(wa.values()), "0 for a stationary run; the per-step value "
                               "is steady_residual"))
    res.checks.append(reported("MSW removal temperature [K]", MODEL, r.metrics["msw_removal_T_K"][0],
                               "thesis §6.4: 1517 K", reference=1517.0))
    a = r.series.arrays()
    fig, (ax1, ax2) = figure(ncols=2)
    ax1.plot(a["t_s"], a["slag_tap_T_K"], lw=0.5, label="slag tap")
    ax1.plot(a["t_s"], a["gas_T_bottom_K"], lw=0.5, label="gas, bottom cell")
    ax1.plot(a["t_s"], a["gas_T_exit_K"], lw=0.5, label="exit gas")
    ax1.set_xlabel("t [s]"), ax1.set_ylabel("T [K]"), ax1.legend(fontsize=7)
    ax2.semilogy(a["t_s"], a["steady_residual"], lw=0.5)
    ax2.set_xlabel("t [s]"), ax2.set_ylabel("relative accumulation per step")
    res.plots.append(save(fig, out, "gasifier_long_run.png"))
    return res


def sensitivity_parameter(key: str) -> str:
    """The :class:`GasifierParams` field a scene key of the sensitivity sweep sets (as
    :func:`reduced.gasifier1d.params.params_from_scene` reads the scene): ``gasifier.<field>`` is that field,
    ``geometry.size_m.0/1/2`` the bottom diameter, top diameter and height of the shaft."""
    section, _, rest = key.partition(".")
    if section == "gasifier" and rest in {f.name for f in dataclasses.fields(GasifierParams)}:
        return rest
    if key in SHAFT_SIZE_KEYS:
        return SHAFT_SIZE_KEYS[key]
    raise ConfigError(f"gasifier sensitivity: scene key {key!r} sets no GasifierParams field; allowed: "
                      f"gasifier.<field> or {', '.join(SHAFT_SIZE_KEYS)}")


def _number(x) -> float:
    """A number of summary.json as a float: NaN for null (JSON has no NaN) or missing."""
    return math.nan if x is None else float(x)


def sensitivity_row(c: StudyCase) -> tuple[dict, Check]:
    """The table row (:data:`SENSITIVITY_COLUMNS`) and the reported check of one case of the sensitivity sweep:
    the parameter it changes (``base``: none), its value, the steady state's outcome and the
    :data:`SENSITIVITY_QUANTITIES` (mean and std over the judged steps) from its ``summary.json``; a failed
    case (the run stopped: its one-line error names the term and the cell) is a row with steady False and the
    error as its diagnostic."""
    if len(c.values) > 1:
        raise ConfigError(f"gasifier sensitivity: case {c.label!r} sets {len(c.values)} scene keys "
                          f"({', '.join(c.values)}); a one-at-a-time case sets at most one")
    if c.values:
        (key, v), = c.values.items()
        name = sensitivity_parameter(key)
    else:
        name, v = "base", None
    row = {"parameter": name, "value": "" if v is None else v, "diagnostic": ""}
    if c.status != "done":
        row.update(steady=False, wall_s="" if c.wall_s is None else round(c.wall_s, 1), diagnostic=c.error)
        return row, reported(f"{name} = {v}: stopped", MODEL, math.nan, c.error)
    m = c.summary["metrics"]
    converged = bool(m["steady_converged"])
    row.update(steady=converged, t_steady_s=float(m["steady_t_s"]) if converged else float(c.summary["sim_time_s"]),
               residual=float(f"{_number(m.get('steady_criterion_residual')):.3g}"), wall_s=round(m["steady_wall_s"], 1))
    for q in SENSITIVITY_QUANTITIES:
        row[q], row[q + "_std"] = (_number(x) for x in m[q])
    return row, reported(f"{name} = {v}: slag tap T [K]", MODEL, row["slag_tap_T_K"], "sensitivity (no reference)")


@case("gasifier_sensitivity", "Slagging gasifier: sensitivity to the assumed parameters", suite="full",
      scenes=("gasifier.toml",), models=(MODEL,))
def gasifier_sensitivity(out: Path, workers: int = 1, labels=None) -> CaseResult:
    """The cases of :data:`SENSITIVITY_SWEEP` through the sweep engine into ``out`` (a folder per case,
    ``sweep.csv``; a case done before with the same scene is not run again), then ``gasifier_sensitivity.csv``
    from their summaries. ``workers``: 1 runs the cases here, more on a local Dask cluster; ``labels``: only
    these cases (default all)."""
    res = CaseResult("gasifier_sensitivity", "Slagging gasifier: sensitivity to each assumed parameter")
    res.setup = ("each run from its relaxed start (reduced.gasifier1d.model) to its steady state (accumulation "
                 f"over {WINDOW_STEPS} steps < steady_tol of the throughput, at most steady_t_max_s), metrics "
                 "over those steps; one parameter changed at a time from the scene's values: the cases of the "
                 f"sweep {SENSITIVITY_SWEEP} (runner gasifier_steady; folders and sweep.csv here)")
    out.mkdir(parents=True, exist_ok=True)
    cases = run_study(SWEEPS / SENSITIVITY_SWEEP, out, labels=labels, workers=workers, allow_failed=True)
    with open(out / "gasifier_sensitivity.csv", "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=SENSITIVITY_COLUMNS)
        w.writeheader()
        for c in cases:
            row, check = sensitivity_row(c)
            w.writerow(row)
            res.checks.append(check)
    res.wall_s[MODEL] = sum(c.wall_s for c in cases if c.wall_s is not None)
    res.notes.append("table: gasifier_sensitivity.csv; wall time: the cases' own, summed (case.json)")
    return res


@case("gasifier_uncertainty", "Slagging gasifier: uncertainty of the assumed inputs (Latin hypercube)", suite="full",
      scenes=("gasifier.toml",), models=(MODEL,))
def gasifier_uncertainty(out: Path, workers: int = 2) -> CaseResult:
    """The Latin-hypercube cases of :data:`UNCERTAINTY_SWEEP` (256 steady states over stated ranges of twelve
    ASSUMED inputs) through the sweep engine into ``out`` on ``workers`` local Dask workers (a case done
    before with the same scene is not run again), then the 5-95 % bands over the steady cases, the
    Spearman ranking of the inputs and their chart (`validation.uncertainty`)."""
    from .uncertainty import chart, load, ranking, summarise

    res = CaseResult("gasifier_uncertainty", "Slagging gasifier: uncertainty of the assumed inputs")
    res.setup = (f"the sweep {UNCERTAINTY_SWEEP} (runner gasifier_steady, each case its steady state from the "
                 "relaxed start); bands and correlations over the cases that reached it, so conditional on that")
    run_study(SWEEPS / UNCERTAINTY_SWEEP, out, workers=workers, allow_failed=True)
    s = summarise(load([out]))
    res.plots.append(chart(s, out, "gasifier_uncertainty.png").name)
    res.tables.append(Table("Bands over the steady cases", ["output", "5 %", "median", "95 %"],
                            [[o, *(float(f"{v:.4g}") for v in b)] for o, b in s.bands.items()]))
    res.tables.append(Table("Ranking by |Spearman rho| with the slag tap temperature",
                            ["input", "rho tap T", "p", "rho bed surface", "rho stopped"],
                            [[i, round(float(s.rho.loc[i, "slag_tap_T_K"]), 2),
                              float(f"{s.pval.loc[i, 'slag_tap_T_K']:.2g}"),
                              round(float(s.rho.loc[i, "bed_surface_m"]), 2), round(float(s.rho_stopped[i]), 2)]
                             for i in ranking(s)]))
    lo, med, hi = s.bands["slag_tap_T_K"]
    source = f"{len(s.steady)} steady of {len(s.table)} cases; ranges ASSUMED ({UNCERTAINTY_SWEEP})"
    obs = refdata.stated("slag_outlet_temperature_observed_K")
    observed = f"observed {obs.value:.0f} +- {obs.uncertainty:.0f} K (thesis §{obs.section}, ref. 161)"
    res.checks += [reported("slag tap T, 5 % of the steady cases [K]", MODEL, lo, source, note=observed),
                   reported("slag tap T, median [K]", MODEL, med, source, note=observed),
                   reported("slag tap T, 95 % of the steady cases [K]", MODEL, hi, source, note=observed),
                   reported("cases stopped with a diagnostic", MODEL, len(s.failed), source)]
    res.wall_s[MODEL] = float(s.table["wall_s"].astype(float).sum())
    res.notes.append("wall time: the cases' own, summed (sweep.csv); bench analysis: benchmarks/gasifier1d_uncertainty.py")
    return res


def main(argv) -> None:
    import argparse

    parser = argparse.ArgumentParser(prog="python -m cdmelt.validation.cases_gasifier", description=__doc__.split("\n")[0])
    parser.add_argument("which", choices=("recycling", "long", "sensitivity"))
    parser.add_argument("out", nargs="?", type=Path, help="output folder (default results/gasifier_<which>)")
    parser.add_argument("--workers", type=int, default=1, help="sensitivity: Dask worker processes (1: here)")
    parser.add_argument("--labels", nargs="+", help="sensitivity: only these cases of the sweep file")
    args = parser.parse_args(argv[1:])
    out = args.out if args.out is not None else Path("results") / f"gasifier_{args.which}"
    if args.which == "sensitivity":
        res = gasifier_sensitivity(out, workers=args.workers, labels=args.labels)
    else:
        res = {"recycling": gasifier_recycling, "long": gasifier_long_run}[args.which](out)
    print(res.title, f"wall {sum(res.wall_s.values()):.1f} s")
    for c in res.checks:
        ref = "" if c.reference is None else f" (ref {c.reference:g})"
        print(f"  [{c.kind}] {c.quantity}: {c.value:.6g}{ref} {c.tolerance} -- {c.source}")
    if args.which == "sensitivity":
        print((out / "gasifier_sensitivity.csv").read_text())


if __name__ == "__main__":
    main(sys.argv)
