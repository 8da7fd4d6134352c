"""Single-particle cases: analytic melt times, the thesis's ice sphere and wax particle, coarse graining."""

from __future__ import annotations

import dataclasses
import time
from pathlib import Path

import numpy as np

from cdmelt.reduced import analytic, single
from cdmelt.reduced.lumped import integrate
from cdmelt.toolkit import materials, melting, refdata
from cdmelt.toolkit.plan import make_plan
from cdmelt.toolkit.scene import load_scene

from .plotting import figure, save
from .registry import (CaseResult, PerfPoint, case, check_below, check_rel, check_true, reported)
from .studies import SWEEPS, run_study

CASES = Path(__file__).resolve().parent / "cases"


def case_scene(name, overrides=()):
    return load_scene(CASES / f"{name}.toml", overrides)


def _timed(fn, *args, repeat=3):
    fn(*args)  # compile and warm up
    best, out = np.inf, None
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn(*args)
        best = min(best, time.perf_counter() - t0)
    return out, best


@case("particle_analytic", "Lumped particle against closed-form melt and preheating times",
      scenes=("single_ice_sphere.toml",), models=("lumped",))
def particle_analytic(out: Path) -> CaseResult:
    res = CaseResult("particle_analytic", "Lumped particle against closed-form melt and preheating times")
    base = case_scene("single_ice_sphere", ["solids.0.T_initial_K=273.15", "physics.removal_beta=1.0",
                                        "fluid.T_K=299.15", "numerics.t_end_s=100000"])
    res.physics[base.scene.name] = make_plan(base).active_physics()
    res.setup = ("36 mm ice sphere already at T_m = 273.15 K in 299.15 K water at 0.06 m/s (Table 4.1); "
                 "melt shed at the surface, removal at full melt. References: reduced.analytic.")
    ice = single.lumped_setup(base, base.solids[0])
    R0, dT = 0.018, 26.0
    # (a) Nu = 2
    t_cond = analytic.melt_time_conduction_s(920.0, 334000.0, R0, 0.62, dT)
    r = integrate(dataclasses.replace(ice, nusselt_id=-1, nusselt_constant=2.0, dt_s=0.25))
    res.checks.append(check_rel("melt time, Nu = 2 [s]", "lumped dt=0.25 s", r.t_removed_s, t_cond, 1e-3,
                                "analytic rho L R0^2/(2 k dT)",
                                "first-order step: measured error 1.8e-4 at dt = 0.25 s; 1e-3 leaves margin"))
    # (b) Ranz-Marshall closed form, with a step sweep for the speed/accuracy chart
    a = analytic.ranz_marshall_coefficient(995.67, 0.06, 800.82e-6, 4180.0 * 800.82e-6 / 0.62)
    t_rm = analytic.melt_time_ranz_marshall_s(920.0, 334000.0, R0, 0.62, dT, a)
    dts = [1.0, 0.3, 0.1, 0.03, 0.01, 0.003]
    errs, t_melt = [], []
    for dt in dts:
        rr, wall = _timed(integrate, dataclasses.replace(ice, dt_s=dt))
        err = abs(rr.t_removed_s - t_rm) / t_rm
        errs.append(err)
        t_melt.append(rr.t_removed_s)
        res.perf.append(PerfPoint("lumped", f"dt={dt:g} s", wall, err))
        res.ledger[f"lumped dt={dt:g}"] = rr.ledger_error
    res.checks.append(check_rel("melt time, Ranz-Marshall [s]", "lumped dt=0.01 s", t_melt[4], t_rm,
                                5e-4, "closed form of dR/dt = -k Nu(R) dT/(2 R rho L), reduced.analytic",
                                "first order in dt: 1.4e-3 at 0.05 s measured, scales to ~2.8e-4 at 0.01 s"))
    order = float(np.polyfit(np.log(dts), np.log(errs), 1)[0])
    res.checks.append(check_rel("observed order in dt", "lumped", order, 1.0, 0.2,
                                "exact splitting of each step; area held over the step -> first order",
                                "asserted within +-0.2 of the scheme's order"))
    # (c) preheating from 257.15 K at constant Nu
    h = 50.0 * 0.62 / 0.036
    t_pre = analytic.lumped_preheat_time_s(920.0, 2100.0, R0, h, 257.15, 273.15, 299.15)
    rp = integrate(dataclasses.replace(ice, T_initial_K=257.15, nusselt_id=-1, nusselt_constant=50.0,
                                       dt_s=1e-3, t_end_s=200.0))
    res.checks.append(check_rel("preheating time to T_m [s]", "lumped dt=1 ms", rp.t_solidus_s, t_pre, 1e-4,
                                "lumped capacitance rho c_p R/(3h) ln((T_inf-T0)/(T_inf-T_m))",
                                "exponential integration is exact; only the step at the crossing (1 ms) remains"))
    for name, err in res.ledger.items():
        res.checks.append(check_below(f"energy ledger error ({name})", "lumped", err, 1e-9,
                                      "heat in = dH solid + melt enthalpy + hand-over",
                                      "required: the energy ledger closes"))
    fig, ax = figure()
    ax.loglog(dts, errs, "o-", label="lumped, Ranz-Marshall")
    ax.loglog(dts, errs[-1] * (np.array(dts) / dts[-1]), "k--", lw=0.8, label="slope 1")
    ax.set_xlabel("particle step dt [s]")
    ax.set_ylabel("relative error of melt time")
    ax.legend()
    res.plots.append(save(fig, out, "step_convergence.png"))
    return res


@case("single_ice_sphere", "Single ice sphere of thesis §4.2.1: histories and correlation spread",
      scenes=("single_ice_sphere.toml",), models=("lumped",))
def single_ice_sphere(out: Path) -> CaseResult:
    title = "Single ice sphere of thesis §4.2.1: histories and correlation spread"
    res = CaseResult("single_ice_sphere", title)
    scene = case_scene("single_ice_sphere", ["numerics.dt_s=0.01", "numerics.output_interval_s=1.0"])
    plan = make_plan(scene)
    res.physics[scene.scene.name] = plan.active_physics()
    res.setup = (f"{scene.scene.description} Plan: {plan.model} (Bi = {plan.numbers.get('Bi', float('nan')):.2g});"
                 " the lumped model runs here, the resolved model in its own case.")
    fig, (ax1, ax2) = figure(ncols=2)
    times = {}
    for c in run_study(SWEEPS / "single_ice_sphere_nusselt.toml", out):
        nusselt = c.values["physics.nusselt"]
        times[nusselt] = c.metric("ice", "t_removed_s")
        res.ledger[f"lumped {nusselt}"] = c.metric("ice", "ledger_error")
        res.wall_s[f"lumped {nusselt}"] = float(c.summary["wall_time_s"])
        res.checks.append(reported(f"time to removal at beta = 0.95 [s] ({nusselt})", "lumped", times[nusselt],
                                   "no experimental data digitised (Figure 4.2)"))
        ts = c.timeseries()
        ax1.plot(ts["t_s"], ts["diameter_m"] * 1e3, label=nusselt)
        ax2.plot(ts["t_s"], ts["heat_rate_W"], label=nusselt)
    spread = (max(times.values()) - min(times.values())) / times["ranz_marshall"]
    res.checks.append(reported("spread of removal time over the three Nusselt laws [-]", "lumped", spread,
                               "the three laws give Nu = 56 / 65 / 46 at Re = 2686, a ~40 % spread"))
    res.checks.append(check_true("Melissari-Argyropoulos slowest, Whitaker fastest", "lumped",
                                 times["melissari_argyropoulos"] - times["whitaker"],
                                 times["melissari_argyropoulos"] > times["ranz_marshall"] > times["whitaker"],
                                 "ordering", "Nu at Re = 2686, Pr = 5.4: 46.7 < 56.5 < 65.4 (toolkit.correlations)"))
    for name, err in res.ledger.items():
        res.checks.append(check_below(f"energy ledger error ({name})", "lumped", err, 1e-9,
                                      "heat in = dH solid + melt enthalpy + hand-over",
                                      "required: the energy ledger closes"))
    ax1.set_xlabel("t [s]"), ax1.set_ylabel("diameter [mm]"), ax1.legend()
    ax2.set_xlabel("t [s]"), ax2.set_ylabel("heat rate to particle [W]")
    res.plots.append(save(fig, out, "ice_sphere_histories.png"))
    return res


@case("wax_particle", "Wax particle of Table 5.2: latent vs sensible heat, latent heat off, law modes",
      scenes=("wax_three_particles.toml",), models=("lumped",))
def wax_particle(out: Path) -> CaseResult:
    title = "Wax particle of Table 5.2: latent vs sensible heat, latent heat off, law modes"
    res = CaseResult("wax_particle", title)
    scene = case_scene("wax_three_particles", ["solids.0.count=1", "physics.fluid_coupling='prescribed'",
                                           "numerics.dt_s=0.01"])
    res.physics[scene.scene.name] = make_plan(scene).active_physics()
    res.setup = "One 11 mm wax particle at 318.15 K in air at 363.15 K, 0.6 m/s (Table 5.2), Ranz-Marshall."
    stated = refdata.stated("wax_latent_to_sensible_heat_ratio")
    ratio = melting.latent_to_sensible_ratio(166000.0, 2500.0, 320.15, 347.15)
    res.checks.append(check_rel("latent / sensible heat over the melting range [-]", "material", ratio,
                                stated.value, 0.05, f"thesis §{stated.section} (stated_results.csv)",
                                "the thesis says 'approximately 2.5'; 5 % covers its rounding (2.46)"))
    runs = {}
    for label, overrides in (("consistent", []), ("thesis", ["physics.nonisothermal_mode='thesis'"]),
                             ("latent off", ["physics.latent_heat=false"])):
        sc = case_scene("wax_three_particles", ["solids.0.count=1", "physics.fluid_coupling='prescribed'",
                                            "numerics.dt_s=0.01", *overrides])
        r = single.run_scene(sc, "lumped").per_class["wax"]
        runs[label] = r
        res.ledger[f"lumped {label}"] = r.ledger_error
        res.checks.append(reported(f"time to removal [s] ({label})", "lumped", r.t_removed_s,
                                   "thesis §5.2.2: the bed's melting alone takes ~500 s (not a particle figure)"))
    r = runs["consistent"]
    heat, latent = r.final("heat_in_J"), r.final("latent_J")
    res.checks.append(reported("latent / sensible heat absorbed over the run [-]", "lumped", latent / (heat - latent),
                               "removal at beta = 0.95 happens at T = 337.2 K (Eq. 42), before the liquidus"))
    diff = abs(runs["thesis"].t_removed_s - r.t_removed_s) / r.t_removed_s
    res.checks.append(check_below("removal time, thesis vs consistent mode [-]", "lumped dt=0.01 s", diff, 1e-2,
                                  "both modes have the same dt -> 0 limit (toolkit.melting)",
                                  "at dt = 0.01 s the revert-and-retry mode lags by a few steps"))
    speed = runs["consistent"].t_removed_s / runs["latent off"].t_removed_s
    res.checks.append(check_true("latent heat slows melting (time ratio with/without) [-]", "lumped", speed,
                                 speed > 1.5, "> 1.5", "thesis §5.2.2 attributes its factor ~2 over Yang et al. "
                                 "to latent heat", "latent heat is 2.5x the sensible heat of the range"))
    for name, err in res.ledger.items():
        res.checks.append(check_below(f"energy ledger error ({name})", "lumped", err, 1e-9,
                                      "heat in = dH solid + melt enthalpy + account + hand-over",
                                      "required: the energy ledger closes"))
    fig, (ax1, ax2) = figure(ncols=2)
    for label, rr in runs.items():
        ax1.plot(rr.columns["t_s"], rr.columns["T_K"], label=label)
        ax2.plot(rr.columns["t_s"], rr.columns["mass_kg"] * 1e3, label=label)
    ax1.set_xlabel("t [s]"), ax1.set_ylabel("particle temperature [K]"), ax1.legend()
    ax2.set_xlabel("t [s]"), ax2.set_ylabel("solid mass [g]")
    res.plots.append(save(fig, out, "wax_particle.png"))
    return res


@case("coarse_graining_reduced", "Three particles vs one parcel of N_p = 3 (thesis §5.3), reduced form",
      scenes=("wax_three_particles.toml", "wax_parcel.toml"), models=("lumped",))
def coarse_graining_reduced(out: Path) -> CaseResult:
    title = "Three particles vs one parcel of N_p = 3 (thesis §5.3), reduced form"
    res = CaseResult("coarse_graining_reduced", title)
    res.setup = ("Three 11 mm wax particles (each in its own 0.030 m fluid cell) and one parcel of N_p = 3 "
                 "(in one cell), air 363.15 K at 0.6 m/s; each cell is well mixed with the air flowing "
                 "through it, so the parcel's 3-fold heat sink cools its cell more (the mechanism of §5.3).")
    runs = {}
    for label, name, dt in (("particles, 0.1 ms", "wax_three_particles", 1e-4),
                            ("particles, 1 ms", "wax_three_particles", 1e-3),
                            ("parcel, 1 ms", "wax_parcel", 1e-3)):
        sc = case_scene(name, [f"numerics.dt_s={dt}"])
        res.physics[sc.scene.name] = make_plan(sc).active_physics()
        t0 = time.perf_counter()
        run = single.run_scene(sc, "lumped")
        res.wall_s[label] = time.perf_counter() - t0
        runs[label] = run
        res.ledger[label] = run.per_class["wax"].ledger_error
    t = np.arange(0.0, 460.0, 1.0)

    def per_particle(label):
        r = runs[label].per_class["wax"]
        npf = 3.0 if label.startswith("parcel") else 1.0
        return single.hold_last(r.columns["t_s"], r.columns["mass_kg"] / npf, t)

    def total_solid(label):
        ts = runs[label].timeseries()
        return single.hold_last(ts["t_s"], ts["total_solid_mass_kg"], t)

    m0 = per_particle("particles, 0.1 ms")[0]
    dt_effect = np.max(np.abs(per_particle("particles, 1 ms") - per_particle("particles, 0.1 ms"))) / m0
    stated = refdata.stated("coarse_grain_test_dem_step_particle_mass_rel_difference_max")
    res.checks.append(check_below("particle mass, 1 ms vs 0.1 ms, max difference / m0 [-]", "lumped", dt_effect,
                                  stated.value / 100.0 if stated.unit == "%" else stated.value,
                                  f"thesis §{stated.section}: less than 5 % (stated_results.csv)"))
    diff = np.max(np.abs(total_solid("parcel, 1 ms") - total_solid("particles, 0.1 ms"))) / (3 * m0)
    res.checks.append(reported("total solid mass, parcel vs particles (0.1 ms), max difference / M0 [-]", "lumped",
                               diff, "thesis §5.3: 'almost identical' (no number given)"))
    slower = runs["parcel, 1 ms"].per_class["wax"].t_removed_s - runs["particles, 1 ms"].per_class["wax"].t_removed_s
    res.checks.append(check_true("parcel melts later than its particles [s]", "lumped", slower, slower > 0, "> 0",
                                 "thesis §5.3: the particles melt faster than the representative particle",
                                 "its N_p-scaled sink cools its own cell"))
    for label in runs:
        res.checks.append(reported(f"time to removal [s] ({label})", "lumped", runs[label].per_class["wax"].t_removed_s,
                                   "no digitised data (Figure 5.6)"))
        res.checks.append(check_below(f"energy ledger error ({label})", "lumped", res.ledger[label], 1e-9,
                                      "heat in = dH solid + melt enthalpy + account + hand-over",
                                      "required: the energy ledger closes"))
    fig, (ax1, ax2) = figure(ncols=2)
    for label in runs:
        ax1.plot(t, per_particle(label) * 1e3, label=label)
        ax2.plot(t, total_solid(label) * 1e3, label=label)
    ax1.set_xlabel("t [s]"), ax1.set_ylabel("mass of one (representative) particle [g]"), ax1.legend()
    ax2.set_xlabel("t [s]"), ax2.set_ylabel("total solid mass [g]")
    res.plots.append(save(fig, out, "coarse_graining.png"))
    return res


@case("removal_temperature", "Removal temperature of a non-isothermal particle from the diameter law Eq. 42",
      scenes=("gasifier.toml",), models=("cdmelt.toolkit.melting",))
def removal_temperature(out: Path) -> CaseResult:
    """beta = 1 - (d/d0)^3 with d linear in T (Eq. 42) reaches 0.95 at theta = 1 - 0.05^(1/3)."""
    res = CaseResult("removal_temperature", "Removal temperature of a non-isothermal particle from the diameter "
                     "law Eq. 42")
    res.setup = ("A particle that follows Eq. 42 is removed at beta = 0.95 when (d/d0)^3 = 0.05, i.e. at "
                 "T = T_s + (1 - 0.05^(1/3)) (T_l - T_s), whatever the heating; MSW/slag melt over 1421-1573 K "
                 "(§6.3). The same geometry puts wax (320.15-347.15 K) at 337.2 K.")
    stated = refdata.stated("msw_sample_removal_temperature_K")
    T_s, T_l = 1421.0, 1573.0
    beta = 0.95
    theta = 1.0 - (1.0 - beta) ** (1.0 / 3.0)
    T_rm = T_s + theta * (T_l - T_s)
    # the same number from the toolkit's own diameter law and sphere mass, not from the formula above
    d0 = 0.02
    T_grid = np.linspace(T_s, T_l, 2001)
    d = np.array([melting.melting_range_diameter_m(d0, T, T_s, T_l) for T in T_grid])
    b = 1.0 - (d / d0) ** 3
    T_toolkit = float(np.interp(beta, b, T_grid))
    res.checks.append(check_rel("removal temperature of MSW/slag [K]", "cdmelt.toolkit.melting Eq. 42", T_toolkit,
                                stated.value, 1.0 / stated.value, f"thesis §{stated.section}: sample MSW particle "
                                "removed at 1517 K (stated_results.csv)", "the thesis states whole kelvins: 1 K"))
    wax = materials.solid("wax")
    res.checks.append(reported("removal temperature of wax [K]", "Eq. 42",
                               wax.T_solidus_K + theta * (wax.T_liquidus_K - wax.T_solidus_K),
                               "thesis appendix code defines a wax liquidus of 337.15 K (REFERENCES.md)"))
    res.notes.append(f"Closed form: T = {T_rm:.2f} K; the thesis's 1517 K is this geometry, not a heating result.")
    return res
