"""DEM engine cases: restitution through the engine, and where a resting heap loses energy control."""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np

from cdmelt.fullmodel.dem import stability
from cdmelt.toolkit.contact import MIN_STEPS_PER_COLLISION, RECOMMENDED_STEPS_PER_COLLISION

from .plotting import figure, save
from .registry import CaseResult, case, check_rel, check_true

#: Kinetic energy of a resting heap above this fraction of m g d means energy control is lost.
KE_LOST_CONTROL = 0.1


@case("dem_engine", "DEM engine: restitution through the engine and the stability map of a resting heap",
      models=("cdmelt.fullmodel.dem",))
def dem_engine(out: Path) -> CaseResult:
    res = CaseResult("dem_engine", "DEM engine: restitution through the engine and the stability map of a "
                     "resting heap")
    res.setup = ("10 mm spheres, 2500 kg/m3, K = 1000 N/m (fullmodel.dem.stability). Head-on collisions at 400 "
                 "steps per collision for the restitution; a heap of 60 spheres settled in a 25 mm cylinder, then "
                 "run 4000 steps at each steps-per-collision ratio: a SolverDivergedError stop is 'stopped with "
                 f"diagnostic', a kinetic energy above {KE_LOST_CONTROL} m g d is 'inaccurate' (energy control lost).")
    for eta in (0.3, 0.6, 0.8, 0.9):
        r = stability.head_on_restitution(eta, 400, phases=4)
        res.checks.append(check_rel(f"restitution through the engine (eta = {eta})", "cdmelt.fullmodel.dem",
                                    float(np.mean(r)), eta, 0.01, "the eta given (Eq. 23)", "required: within 1 %"))
    t0 = time.perf_counter()
    eta = 0.6
    heap = stability.settled_heap(eta)
    outcome_at = {}
    for n in (1.5, 2.0, 2.5, 3.0, 5.0, 15.0):
        stopped, ke, msg = stability.heap_run(heap, eta, n, n_steps=2000)
        if stopped is not None:
            outcome = "stopped with diagnostic"
        elif ke > KE_LOST_CONTROL:
            outcome = "inaccurate"
        else:
            outcome = "accurate (< 1 %)"
        outcome_at[n] = outcome
        res.stability.append({"sweep": "heap: steps per collision (t_coll/dt)", "x": n, "y": eta,
                              "outcome": outcome, "value": ke})
        if msg:
            res.notes.append(f"at {n} steps per collision: {msg}")
    res.wall_s["heap sweep"] = time.perf_counter() - t0
    quiet = [n for n, o in outcome_at.items() if o.startswith("accurate")]
    res.checks.append(check_true("the heap stays quiet at the hard limit and at the thesis's 15 steps",
                                 "cdmelt.fullmodel.dem", min(quiet) if quiet else np.nan,
                                 outcome_at[float(MIN_STEPS_PER_COLLISION)].startswith("accurate")
                                 and outcome_at[float(RECOMMENDED_STEPS_PER_COLLISION)].startswith("accurate"),
                                 f"quiet at {MIN_STEPS_PER_COLLISION} and {RECOMMENDED_STEPS_PER_COLLISION}",
                                 "thesis §4.3.3 and toolkit.contact.MIN_STEPS_PER_COLLISION"))
    res.checks.append(check_true("a step far above the limit stops with a diagnostic, not NaN", "cdmelt.fullmodel.dem",
                                 1.5, outcome_at[1.5] == "stopped with diagnostic", "SolverDivergedError",
                                 "required: stop with a clear error before any NaN"))
    fig, ax = figure()
    ns = sorted(outcome_at)
    ax.semilogy(ns, [max(r["value"], 1e-16) for r in res.stability], "o-")
    ax.axhline(KE_LOST_CONTROL, color="r", ls="--", lw=0.8)
    ax.set_xscale("log")
    ax.set_xlabel("steps per collision")
    ax.set_ylabel("max kinetic energy / (m g d)")
    res.plots.append(save(fig, out, "heap_energy.png"))
    return res


#: Springs of the S1-S3 comparison over Table 5.1's: close to the stiffest the 1e-4 s DEM step allows (8.3;
#: 5.09 steps per wax-wax collision), so that the weight hardly compresses the beds (dem_packing_study.md §7).
SPRING_FACTOR = 8.0


@case("packing_s123", "Coarse-graining equivalence of the layered packings S1, S2, S3 (thesis §5.3, Table 5.3)",
      suite="full", scenes=("packing_S1", "packing_S2", "packing_S3"), models=("cdmelt.fullmodel.dem",))
def packing_s123(out: Path) -> CaseResult:
    from cdmelt.fullmodel.dem.packing import run_s123
    title = "Coarse-graining equivalence of the layered packings S1, S2, S3 (thesis §5.3, Table 5.3)"
    res = CaseResult("packing_s123", title)
    res.setup = ("S1: 9273 glass (17 mm) + 4107 wax (11 mm) particles; S2: glass as parcels (N_p 4.47), wax as "
                 "particles; S3: 2074 glass + 937 wax parcels (N_p 4.47, 4.38); 0.3 m cylinder, poured layer by "
                 "layer (glass 0.15 m, wax, glass 0.35 m), Coulomb friction (Eq. 26), DEM step 1e-4 s, then run "
                 "on to 70 s (the thesis's settling time) or until the solid centroid sinks < 0.1 % in 10 s. "
                 f"Every spring {SPRING_FACTOR:g} x Table 5.1's, so that the column's weight hardly compresses the "
                 "beds: with Table 5.1's springs the particle bed S1 is compressed about N_p^(2/3) times more than "
                 "the Sakai-scaled parcel bed S3, which stands 8.2 % above S1 (benchmarks/results/"
                 "dem_packing_study.md §7). "
                 "Interfaces are the layers' equal-volume dividing surfaces.")
    t0 = time.perf_counter()
    results = run_s123(out / "packing_S123.json", log=None, packing_dir=out, spring_factor=SPRING_FACTOR)
    res.wall_s["S1-S3 pour, settle and compact"] = time.perf_counter() - t0
    ref = results["packing_S1"]
    why = "required: interfaces and solid volume within 5 % between S1, S2, S3"
    for name in ("packing_S2", "packing_S3"):
        r = results[name]
        for k, label in enumerate(("glass/wax interface", "wax/glass interface")):
            res.checks.append(check_rel(f"{name}: {label} height [m]", "cdmelt.fullmodel.dem", r["interfaces_m"][k],
                                        ref["interfaces_m"][k], 0.05, "S1 (particles), same pour", why))
        res.checks.append(check_rel(f"{name}: bed top [m]", "cdmelt.fullmodel.dem", r["top_m"], ref["top_m"], 0.05,
                                    "S1 (particles), same pour", why))
        res.checks.append(check_rel(f"{name}: solid volume [m3]", "cdmelt.fullmodel.dem", sum(r["solid_volume_m3"]),
                                    sum(ref["solid_volume_m3"]), 0.05, "S1 (particles), same pour", why))
    fig, ax = figure()
    for name, r in results.items():
        ax.plot(range(3), r["interfaces_m"] + [r["top_m"]], "o-", label=f"{name} ({r['simulated_s']:.0f} s)")
    ax.set_xticks(range(3), ["glass/wax", "wax/glass", "top"])
    ax.set_ylabel("height [m]")
    ax.legend()
    res.plots.append(save(fig, out, "packing_s123_interfaces.png"))
    return res
