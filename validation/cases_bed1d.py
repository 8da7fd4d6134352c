"""1D packed-bed cases: the wax bed of thesis §5.2 against Ergun and the stated figures; the ice bed of §4.3."""

from __future__ import annotations

import time
from pathlib import Path
from typing import NamedTuple

import numpy as np

from cdmelt.reduced.bed1d import run_scene
from cdmelt.toolkit import derived, refdata
from cdmelt.toolkit.correlations import ergun_pressure_gradient_Pa_m
from cdmelt.toolkit.plan import make_plan
from cdmelt.toolkit.scene import load_scene

from .cases_particle import CASES
from .plotting import figure, save
from .registry import CaseResult, PerfPoint, Table, case, check_below, check_rel, check_true, reported
from .studies import SWEEPS, run_study

WAX_LAYER = "layer1_wax"
GRIDS = (14, 28, 56, 120)
REFERENCE_GRID = 448
#: The runs of sweeps/wax_bed_heat_laws.toml (case label -> the name the checks give it).
WAX_BED_RUNS = {"wakao_kaguei": "Wakao-Kaguei", "ranz_marshall": "Ranz-Marshall", "latent_heat_off": "latent heat off"}


def _ergun_probe_pressure_Pa(scene) -> float:
    """Pressure at the probe above the bed top: Ergun summed over the bed above the probe (dry, initial)."""
    fl = derived.fluid_state(scene)
    z0, p = 0.0, 0.0
    for layer in scene.bed.layers:
        top = z0 + layer.height_m
        length = max(0.0, top - max(z0, scene.bed.pressure_probe_height_m))
        d = scene.solid_class(layer.solid).diameter_m
        p += length * float(ergun_pressure_gradient_Pa_m(scene.fluid.velocity_m_s, layer.void_fraction, d,
                                                         fl.density_kg_m3, fl.viscosity_Pa_s))
        z0 = top
    return p


@case("wax_bed_1d", "Wax layer in a glass bed (thesis §5.2) with the 1D bed: Ergun, ledgers, stated figures",
      scenes=("wax_bed.toml",), models=("bed1d",))
def wax_bed_1d(out: Path) -> CaseResult:
    title = "Wax layer in a glass bed (thesis §5.2) with the 1D bed: Ergun, ledgers, stated figures"
    res = CaseResult("wax_bed_1d", title)
    scene = load_scene(CASES / "wax_bed.toml")
    res.physics[scene.scene.name] = make_plan(scene).active_physics()
    res.setup = (f"{scene.scene.description} {scene.numerics.bed_cells} axial cells, Wakao-Kaguei (the thesis used "
                 "Ranz-Marshall: shown too). Gas properties of Table 5.1 held constant. The three runs are the "
                 "cases of the sweep wax_bed_heat_laws.toml (folders and sweep.csv here).")
    runs = {}
    for c in run_study(SWEEPS / "wax_bed_heat_laws.toml", out, fixed=("outputs.fields=false",)):
        label = WAX_BED_RUNS[c.label]
        runs[label] = c
        res.wall_s[f"bed1d {label}"] = float(c.summary["wall_time_s"])
        for q in ("mass", "energy"):
            res.checks.append(check_below(f"{q} ledger closure ({label})", "bed1d",
                                          float(c.summary["ledger"][f"{q}_closure_error"]), 1e-8,
                                          "in = out + stored, every account", "required closure: 1e-8 relative"))
        res.ledger[f"bed1d {label}"] = float(c.summary["ledger"]["energy_closure_error"])
    r = runs["Wakao-Kaguei"]
    p_ergun = _ergun_probe_pressure_Pa(scene)
    res.checks.append(check_rel("base pressure at y = 0.05 m [Pa]", "bed1d", r.metric("p_probe_base_Pa"), p_ergun,
                                1e-6, "Ergun summed over the layers above the probe (toolkit.correlations)",
                                "required: equal to Ergun to 1e-6"))
    base = refdata.stated("wax_bed_base_pressure_mbar")
    melt = refdata.stated("wax_bed_melting_time_s")
    res.checks.append(reported("base pressure at y = 0.05 m [mbar]", "bed1d", r.metric("p_probe_base_mbar"),
                               f"thesis §{base.section}: about 7 mbar (stated_results.csv)", reference=base.value,
                               note="not tuned; Ergun of the stated bed gives this value exactly"))
    for label, run in runs.items():
        res.checks.append(reported(f"wax melting duration [s] ({label})", "bed1d",
                                   run.metric(f"melting_duration_s:{WAX_LAYER}"),
                                   f"thesis §{melt.section}: melting alone about 500 s in CD-MELT",
                                   reference=melt.value))
    ratio = (r.metric(f"melting_duration_s:{WAX_LAYER}")
             / runs["latent heat off"].metric(f"melting_duration_s:{WAX_LAYER}"))
    res.checks.append(check_true("latent heat lengthens melting (duration on/off) [-]", "bed1d", ratio, ratio > 1.5,
                                 "> 1.5", "thesis §5.2.2: latent heat explains a factor ~2 over Yang et al.",
                                 "latent heat is 2.5x the sensible heat of the range"))
    rise = r.metric("holdup_pressure_rise_max_Pa")
    res.checks.append(check_true("pressure rise from liquid hold-up [Pa]", "bed1d", rise,
                                 0 < rise < 0.2 * r.metric("p_probe_base_Pa"), "0 < rise < 20 % of base",
                                 "thesis §5.2.2: a small rise once melting starts"))
    res.checks.append(reported("liquid reaches the outlet [s]", "bed1d", r.metric("liquid_at_outlet_s"),
                               "no digitised data (Figure 5.3)"))
    ref = run_scene(scene, n_cells=REFERENCE_GRID)
    d_ref = ref.metrics[f"melting_duration_s:{WAX_LAYER}"]
    for n in GRIDS:
        run_scene(scene, n_cells=n)  # warm
        t0 = time.perf_counter()
        rn = run_scene(scene, n_cells=n)
        wall = time.perf_counter() - t0
        err = abs(rn.metrics[f"melting_duration_s:{WAX_LAYER}"] - d_ref) / d_ref
        res.perf.append(PerfPoint("bed1d", f"{n} cells", wall, err))
        if n == scene.numerics.bed_cells:
            res.checks.append(check_below(f"melting duration, {n} vs {REFERENCE_GRID} cells [-]", "bed1d", err, 0.02,
                                          f"bed1d on {REFERENCE_GRID} cells", "grid error of the scene's grid"))
    fig, (ax1, ax2) = figure(ncols=2)
    for label, run in runs.items():
        ts = run.timeseries()
        ax1.plot(ts["t_s"], ts["solid_wax_kg"], label=label)
        ax2.plot(ts["t_s"], ts["p_probe_mbar"], label=label)
    ax2.axhline(base.value, color="k", ls=":", lw=0.8, label="thesis: about 7 mbar")
    ax1.set_xlabel("t [s]"), ax1.set_ylabel("solid wax [kg]"), ax1.legend(fontsize=7)
    ax2.set_xlabel("t [s]"), ax2.set_ylabel("pressure at y = 0.05 m [mbar]"), ax2.legend(fontsize=7)
    res.plots.append(save(fig, out, "wax_bed_1d.png"))
    res.notes.append("After the layer melts the 1D bed keeps the gap it leaves (solids do not settle), so the "
                     "probe pressure falls below the base; in the thesis the glass settles into it.")
    return res


#: the runs of sweeps/wax_bed_lifted_assumptions.toml: label -> (what it lifts, wax liquidus [K])
LIFTED_RUNS = {
    "thesis": ("none (the thesis's assumptions)", 347.15),
    "softening": ("softening, scene defaults", 347.15),
    "softening_no_load": ("softening without load dependence", 347.15),
    "liquid_solid_heat": ("liquid-solid heat", 347.15),
    "all_lifted": ("softening and liquid-solid heat", 347.15),
    "liquidus_337": ("none, appendix liquidus", 337.15),
    "liquidus_337_all_lifted": ("softening and liquid-solid heat, appendix liquidus", 337.15),
}


class LiftedRun(NamedTuple):
    """One row of the lifted-assumptions table (its headers: `LIFTED_COLUMNS`)."""

    label: str
    lifted: str
    T_liquidus_K: float
    melting_duration_s: float
    holdup_max_kg: float
    p_base_mbar: float
    p_peak_mbar: float
    p_peak_time_s: float
    shrinkage_max: float


#: the table's column headers, in the order of `LiftedRun`'s fields
LIFTED_COLUMNS = ("run", "lifted", "wax liquidus [K]", "melting duration [s]", "largest liquid hold-up [kg]",
                  "probe base [mbar]", "probe peak [mbar]", "peak at [s]", "largest shrinkage [-]")


@case("wax_bed_1d_lifted_assumptions", "Wax layer (thesis §5.2), 1D bed: what each lifted assumption of the thesis "
      "changes (softening, liquid-solid heat) and its two liquidus readings", scenes=("wax_bed.toml",),
      models=("bed1d",))
def wax_bed_1d_lifted_assumptions(out: Path) -> CaseResult:
    res = CaseResult("wax_bed_1d_lifted_assumptions",
                     "Wax layer in a glass bed (thesis §5.2), 1D bed: the thesis's assumptions lifted one at a time")
    scene = load_scene(CASES / "wax_bed.toml")
    res.setup = (f"{scene.scene.description} {scene.numerics.bed_cells} axial cells, one run per switch on the same "
                 "grid (sweep wax_bed_lifted_assumptions.toml; its folders and sweep.csv here). Softening parameters "
                 "are the scene defaults, ASSUMED and not tuned (docs/scene_reference.md gives their ranges).")
    base, peak, melt = (refdata.stated(k) for k in ("wax_bed_base_pressure_mbar",
                                                    "wax_bed_peak_pressure_experiment_mbar", "wax_bed_melting_time_s"))
    runs: list[LiftedRun] = []
    fig, ax = figure()
    for c in run_study(SWEEPS / "wax_bed_lifted_assumptions.toml", out, fixed=("outputs.fields=false",)):
        lifted, T_l = LIFTED_RUNS[c.label]
        ts = c.timeseries()
        k = int(np.nanargmax(ts["p_probe_mbar"]))
        duration = c.metric(f"melting_duration_s:{WAX_LAYER}")
        res.wall_s[f"bed1d {c.label}"] = float(c.summary["wall_time_s"])
        for q in ("mass", "energy"):
            res.checks.append(check_below(f"{q} ledger closure ({c.label})", "bed1d",
                                          float(c.summary["ledger"][f"{q}_closure_error"]), 1e-8,
                                          "in = out + stored, every account", "required closure: 1e-8 relative"))
        res.checks.append(reported(f"wax melting duration [s] ({c.label})", "bed1d", duration,
                                   f"thesis §{melt.section}: about 500 s in CD-MELT", reference=melt.value))
        res.checks.append(reported(f"probe peak pressure [mbar] ({c.label})", "bed1d", float(ts["p_probe_mbar"][k]),
                                   f"thesis §{peak.section}: the experiment peaks near 30 mbar", reference=peak.value,
                                   note="not tuned"))
        runs.append(LiftedRun(c.label, lifted, T_l, duration, c.metric("liquid_in_bed_max_kg"),
                              float(ts["p_probe_mbar"][0]), float(ts["p_probe_mbar"][k]), float(ts["t_s"][k]),
                              float(c.summary["metrics"].get("shrinkage_max") or 0.0)))
        ax.plot(ts["t_s"], ts["p_probe_mbar"], label=c.label)
    res.tables.append(Table("What each switch changes (probe at y = 0.05 m)", list(LIFTED_COLUMNS),
                            [list(r) for r in runs]))
    ax.axhline(base.value, color="k", ls=":", lw=0.8, label=f"thesis: base about {base.value:g} mbar")
    ax.axhline(peak.value, color="k", ls="--", lw=0.8, label=f"experiment: peak about {peak.value:g} mbar")
    ax.set_xlabel("t [s]"), ax.set_ylabel("pressure at y = 0.05 m [mbar]"), ax.legend(fontsize=7)
    res.plots.append(save(fig, out, "wax_bed_1d_lifted_assumptions.png"))
    shortest = min(runs, key=lambda r: r.melting_duration_s)
    highest = max(runs, key=lambda r: r.p_peak_mbar)
    res.notes.append(f"Shortest melting: {shortest.melting_duration_s:.0f} s ({shortest.label}), against the thesis's "
                     f"about {melt.value:g} s; highest probe peak: {highest.p_peak_mbar:.2f} mbar ({highest.label}), "
                     f"against the experiment's about {peak.value:g} mbar. The full model's switches: "
                     "case full_lifted_switches.")
    return res


@case("ice_bed_1d", "Floating ice bed (thesis §4.3.1) along the flow: bed mass for the inlet conditions",
      scenes=("ice_bed_floating.toml",), models=("bed1d",))
def ice_bed_1d(out: Path) -> CaseResult:
    title = "Floating ice bed (thesis §4.3.1) along the flow: bed mass for the inlet conditions"
    res = CaseResult("ice_bed_1d", title)
    res.setup = ("231 ice spheres of 26.2 mm spread along the 0.3 m channel (1D reading of §4.3.1; flow bypassing "
                 "the floating bed is not modelled). Five runs cover the thesis's six cases, each a case of the "
                 "sweep ice_bed_floating_conditions.toml (folders and sweep.csv here).")
    half = {}
    fig, ax = figure()
    for c in run_study(SWEEPS / "ice_bed_floating_conditions.toml", out, model="bed1d", fixed=("outputs.fields=false",)):
        res.ledger[f"bed1d {c.label}"] = float(c.summary["ledger"]["energy_closure_error"])
        half[c.label] = c.metric("half_melted_s:layer0_ice")
        res.checks.append(reported(f"half of the bed melted [s] ({c.label})", "bed1d", half[c.label],
                                   "no digitised data (Figures 4.6, 4.7)"))
        ts = c.timeseries()
        ax.plot(ts["t_s"], ts["solid_ice_kg"], label=c.label)
    res.physics["ice_bed_floating"] = make_plan(load_scene(CASES / "ice_bed_floating.toml")).active_physics()
    velocity = half["v0.1_T303.15"] < half["v0.05_T303.15"] < half["v0.01_T303.15"]
    temperature = half["v0.1_T303.15"] < half["v0.1_T293.15"] < half["v0.1_T283.15"]
    res.checks.append(check_true("faster with higher velocity (303.15 K)", "bed1d", half["v0.01_T303.15"], velocity,
                                 "ordering", "thesis §4.3.2: experiments and CD-MELT"))
    res.checks.append(check_true("faster with higher temperature (0.1 m/s)", "bed1d", half["v0.1_T283.15"],
                                 temperature, "ordering", "thesis §4.3.2: experiments and CD-MELT"))
    for name, err in res.ledger.items():
        res.checks.append(check_below(f"energy ledger closure ({name})", "bed1d", err, 1e-8,
                                      "in = out + stored", "required closure: 1e-8 relative"))
    ax.set_xlabel("t [s]"), ax.set_ylabel("ice in the bed [kg]"), ax.legend(fontsize=7)
    res.plots.append(save(fig, out, "ice_bed_mass.png"))
    return res


__all__ = ["wax_bed_1d", "ice_bed_1d"]
