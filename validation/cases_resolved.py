"""Resolved vs lumped particle: when the uniform-temperature assumption holds, and what it costs."""

from __future__ import annotations

import dataclasses
import time
from pathlib import Path

from cdmelt.reduced import lumped, resolved, single
from cdmelt.toolkit.plan import make_plan

from .cases_particle import case_scene
from .plotting import figure, save
from .registry import CaseResult, PerfPoint, case, check_below, check_rel, check_true, reported

#: Resolution sweep of the speed/accuracy chart: (cells, dt); the first is the reference.
REFERENCE = (160, 0.02)
RESOLVED_RUNS = ((10, 1.0), (20, 1.0), (40, 1.0), (10, 0.25), (20, 0.25), (40, 0.25), (80, 0.25), (40, 0.05))
LUMPED_STEPS_S = (1.0, 0.1, 0.01, 0.001)


def _best_wall(fn, setup, repeat=2):
    out = fn(setup)
    best = float("inf")
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn(setup)
        best = min(best, time.perf_counter() - t0)
    return out, best


@case("resolved_particle", "Resolved vs lumped particle: ice sphere of §4.2.1, the Bi -> 0 limit, and wax",
      scenes=("single_ice_sphere.toml", "wax_three_particles.toml"), models=("lumped", "resolved"))
def resolved_particle(out: Path) -> CaseResult:
    title = "Resolved vs lumped particle: ice sphere of §4.2.1, the Bi -> 0 limit, and wax"
    res = CaseResult("resolved_particle", title)
    scene = case_scene("single_ice_sphere")
    plan = make_plan(scene)
    res.physics[scene.scene.name] = plan.active_physics()
    res.setup = (f"36 mm ice sphere (Bi = hR/(3k) = {plan.numbers['Bi']:.2f} with k_ice = 2.14 W/m K, not a "
                 "thesis value) in 299.15 K water at 0.06 m/s, Ranz-Marshall; removal at beta = 0.95. Reference: "
                 f"resolved, {REFERENCE[0]} cells, dt = {REFERENCE[1]} s.")
    base = single.lumped_setup(scene, scene.solids[0])
    k_ice = 2.14

    def res_setup(n, dt, **kw):
        return resolved.ResolvedSetup.from_lumped(base, conductivity_W_mK=k_ice, n_cells=n, dt_s=dt, **kw)

    ref = resolved.integrate(res_setup(*REFERENCE))
    t_ref = ref.t_removed_s
    res.ledger[f"resolved {REFERENCE[0]} cells"] = ref.ledger_error
    fig, (ax1, ax2) = figure(ncols=2)
    for n, dt in RESOLVED_RUNS:
        r, wall = _best_wall(resolved.integrate, res_setup(n, dt))
        err = abs(r.t_removed_s - t_ref) / t_ref
        res.perf.append(PerfPoint("resolved", f"{n} cells, dt={dt:g}", wall, err))
        res.ledger[f"resolved {n} cells dt={dt:g}"] = r.ledger_error
        if (n, dt) == (40, 0.25):
            res.checks.append(check_below("resolved 40 cells dt=0.25 s: melt-time error vs reference [-]", "resolved",
                                          err, 0.01, f"resolved {REFERENCE[0]} cells dt={REFERENCE[1]} s",
                                          "required: the resolved answer at 1 % accuracy"))
            res.wall_s["resolved 40 cells dt=0.25 s"] = wall
    for dt in LUMPED_STEPS_S:
        r, wall = _best_wall(lumped.integrate, dataclasses.replace(base, dt_s=dt))
        res.perf.append(PerfPoint("lumped", f"dt={dt:g}", wall, abs(r.t_removed_s - t_ref) / t_ref))
    lump = lumped.integrate(dataclasses.replace(base, dt_s=0.01))
    res.ledger["lumped dt=0.01"] = lump.ledger_error
    res.checks.append(reported("melt time to beta = 0.95 [s]", "lumped", lump.t_removed_s, "resolved reference",
                               reference=t_ref))
    res.checks.append(reported("melt time to beta = 0.95 [s]", f"resolved {REFERENCE[0]} cells", t_ref,
                               "no experimental data digitised (Figure 4.2)"))
    res.checks.append(reported("(lumped - resolved) / resolved melt time [-]", "lumped vs resolved",
                               (lump.t_removed_s - t_ref) / t_ref, "the cost of thesis assumption (iii) here"))
    res.checks.append(check_true("surface reaches T_m before the lumped mean does [s]", "resolved vs lumped",
                                 ref.t_solidus_s, ref.t_solidus_s < 0.5 * lump.t_solidus_s,
                                 "< 0.5 x lumped", "Bi = 2.7: the surface leads the mean",
                                 "a resolved surface heats faster than the mean at Bi >> 0.1"))
    ax1.plot(ref.columns["t_s"], ref.columns["diameter_m"] * 1e3, label="resolved")
    ax1.plot(lump.columns["t_s"], lump.columns["diameter_m"] * 1e3, "--", label="lumped")
    ax2.plot(ref.columns["t_s"], ref.columns["T_surface_K"], label="resolved surface")
    ax2.plot(ref.columns["t_s"], ref.columns["T_center_K"], label="resolved centre")
    ax2.plot(lump.columns["t_s"], lump.columns["T_K"], "--", label="lumped")
    ax1.set_xlabel("t [s]"), ax1.set_ylabel("diameter [mm]"), ax1.legend()
    ax2.set_xlabel("t [s]"), ax2.set_ylabel("temperature [K]"), ax2.set_xlim(0, 20), ax2.legend(fontsize=7)
    res.plots.append(save(fig, out, "ice_resolved_vs_lumped.png"))

    # Bi -> 0: a highly conducting sphere (k x 300) must melt as the lumped particle does
    k_big = 300 * k_ice
    small = resolved.integrate(resolved.ResolvedSetup.from_lumped(base, conductivity_W_mK=k_big, n_cells=20,
                                                                  dt_s=0.02))
    lump_fine = lumped.integrate(dataclasses.replace(base, dt_s=0.005))
    res.checks.append(check_rel(f"melt time, k = {k_big:g} W/m K (Bi = {plan.numbers['Bi'] / 300:.3f}) [s]",
                                "resolved", small.t_removed_s, lump_fine.t_removed_s, 0.01,
                                "lumped model, dt = 5 ms", "required: approaches the lumped result as Bi -> 0"))
    res.ledger["resolved Bi->0"] = small.ledger_error

    # wax: Eq. 42 (mean temperature sets the diameter) against surface shedding at the liquidus
    wax_scene = case_scene("wax_three_particles", ["solids.0.count=1", "physics.fluid_coupling='prescribed'",
                                               "numerics.dt_s=0.01"])
    wax_base = single.lumped_setup(wax_scene, wax_scene.solids[0])
    wax_l = lumped.integrate(wax_base)
    wax_r = resolved.integrate(resolved.ResolvedSetup.from_lumped(wax_base, conductivity_W_mK=0.25, n_cells=40,
                                                                  dt_s=0.25))
    res.ledger["lumped wax"] = wax_l.ledger_error
    res.ledger["resolved wax"] = wax_r.ledger_error
    res.checks.append(reported("wax removal time [s]", "lumped (Eq. 42)", wax_l.t_removed_s,
                               "resolved model", reference=wax_r.t_removed_s,
                               note="Eq. 42 shrinks the particle with its mean temperature; the resolved particle "
                                    "sheds only where its surface passes the liquidus"))
    for name, err in res.ledger.items():
        res.checks.append(check_below(f"energy ledger error ({name})", name.split()[0], err, 1e-9,
                                      "heat in = dH solid + melt enthalpy + hand-over",
                                      "required: the energy ledger closes"))
    return res
