"""Three-fluid full model, wax cases (thesis chapter 5).

Coarse-graining equivalence (§5.3, Table 5.2): three 11 mm wax particles against one parcel of
N_p = 3 (d_pa = 3^(1/3) 11 mm), in air at 363.15 K and 0.6 m/s, DEM (melting) steps 0.1 ms and
1 ms. Each particle, and the parcel, is held fixed at a cell centre and cools its own 30 mm cell
(scene ``fluid_coupling = 'local_cell'``: the cell kernel); the melt is the liquid phase and drains
to the outlet cells below 0.03 m. Heat and melt of the parcel are computed on its 11 mm constituent
and scaled by N_p (`fullmodel.melt`), so the parcel and the particles differ only through the air
around them: the parcel cools its one cell with three particles' heat.

Domain (ASSUMED, for run time on 2 cores): a 0.15 m x 0.03 m x 0.3 m box of 30 mm cells (5 x 1 x 10)
instead of the thesis's 0.3 m x 0.6 m column; the three particles sit at x = 15, 75, 135 mm (one empty
cell column between them), the parcel at x = 75 mm, all at z = 165 mm. The fluid step is
``DT_FLUID_S``; the solver's outer iterations are capped at ``MAX_OUTER`` (the solver's default, 200): since
the liquid-solid face drag takes its donor from the push on the liquid, melting steps converge within it; the
ledger's worst relative closure of each run is reported (``ledger_max``), not asserted here.

Run: ``PYTHONPATH=. python validation/cases_wax_full.py [out_dir]`` -> ``wax_cg_{parcel|particles}_{dt}.csv``
(per step: time, each particle's solid mass, totals) and ``wax_coarse_graining.json`` (summary).
"""

from __future__ import annotations

import dataclasses
import json
import sys
import time
from pathlib import Path

import numpy as np

from cdmelt.fullmodel import driver
from cdmelt.toolkit.scene import load_scene

CASES = Path(__file__).resolve().parent / "cases"
DT_FLUID_S = 2.0
MAX_OUTER = 200
T_END_S = 1500.0
DOMAIN = ["geometry.shape=box", "geometry.size_m=[0.15,0.03,0.3]", "geometry.flow_axis=z", "grid.cell_size_m=0.03",
          "grid.kernel=cell", "scene.model=full", f"numerics.t_end_s={T_END_S}", f"numerics.dt_s={DT_FLUID_S}"]
PARTICLE_X_M = (0.015, 0.075, 0.135)
PARTICLE_Z_M = 0.165


def coarse_graining_scene(which: str, dt_dem_s: float):
    """'particles': three separate 11 mm particles (one class each, at `PARTICLE_X_M`); 'parcel': one N_p = 3."""
    if which == "particles":
        scene = load_scene(CASES / "wax_three_particles.toml", DOMAIN + [f"dem.dt_s={dt_dem_s}"])
        base = scene.solids[0]
        solids = tuple(dataclasses.replace(base, name=f"wax{k}", count=1, position_m=(x, 0.015, PARTICLE_Z_M))
                       for k, x in enumerate(PARTICLE_X_M))
        return dataclasses.replace(scene, solids=solids)
    scene = load_scene(CASES / "wax_parcel.toml", DOMAIN + [f"dem.dt_s={dt_dem_s}",
                                                            f"solids.wax.position_m=[0.075,0.015,{PARTICLE_Z_M}]"])
    return scene


def run_case(scene, log=print) -> dict:
    """Step a `driver.FullRun` until everything melted (or T_END_S); per-step masses and the ledger."""
    run = driver.FullRun(scene, packing_cache=None)
    run.s.solver.settings = dataclasses.replace(run.s.solver.settings, max_outer=MAX_OUTER)
    p = run.particles
    n_const = int(round(p.n_p.sum()))
    pids = list(p.pid)
    rows = []
    wall0 = time.perf_counter()

    def record():
        p = run.particles
        per = np.zeros(len(pids))
        for i, pid in enumerate(pids):
            hit = np.flatnonzero(p.pid == pid)
            per[i] = p.mass_kg[hit[0]] if len(hit) else 0.0
        st = run.ledger.stores
        liquid = st["liquid"]["mass_kg"] + run.removed["mass_kg"] + run.handover.totals()[0]
        rows.append([run.s.state.time_s, *per, per.sum(), liquid, per.sum() + liquid])

    record()
    steps = int(round(T_END_S / DT_FLUID_S))
    for k in range(steps):
        run.step()
        record()
        if k % 25 == 0:
            log(f"  t = {run.s.state.time_s:7.1f} s  solid {rows[-1][-3]:.4e} kg  liquid {rows[-1][-2]:.4e} kg  "
                f"ledger {run.ledger.closure('mass_kg')['relative_error']:.1e} / "
                f"{run.ledger.closure('energy_J')['relative_error']:.1e}  wall {time.perf_counter() - wall0:.0f} s")
        if run.finished():
            break
    return {"rows": np.asarray(rows), "n_dem": len(pids), "n_constituents": n_const,
            "events": dict(run.events), "wall_s": time.perf_counter() - wall0,
            "ledger_max": dict(run.max_closure), "timers": dict(run.timers)}


def _time_to(t, m, frac):
    hit = np.flatnonzero(m <= frac * m[0])
    return float(t[hit[0]]) if len(hit) else float("nan")


def compare(results: dict) -> dict:
    """Parcel against the particles at each DEM step: solid mass difference over time, melt times."""
    out = {}
    for dt_dem in sorted({k[1] for k in results}):
        a, b = results[("particles", dt_dem)]["rows"], results[("parcel", dt_dem)]["rows"]
        n = min(len(a), len(b))
        m_a, m_b = a[:n, -3], b[:n, -3]
        m0 = m_a[0]
        out[f"{dt_dem:g}"] = {
            "initial_solid_kg": {"particles": float(m_a[0]), "parcel": float(m_b[0])},
            "max_abs_solid_difference_rel_initial": float(np.max(np.abs(m_b - m_a)) / m0),
            "half_mass_time_s": {"particles": _time_to(a[:, 0], a[:, -3], 0.5), "parcel": _time_to(b[:, 0], b[:, -3], 0.5)},
            "melt_time_s": {"particles": results[("particles", dt_dem)]["events"]["all_melted_s"],
                            "parcel": results[("parcel", dt_dem)]["events"]["all_melted_s"]},
            "particle_spread_rel_initial": float(np.max(np.ptp(a[:n, 1:4], axis=1)) / (m0 / 3)),
            "mass_conservation_solid_plus_liquid_rel": {
                "particles": float(np.max(np.abs(a[:, -1] - a[0, -1])) / a[0, -1]),
                "parcel": float(np.max(np.abs(b[:, -1] - b[0, -1])) / b[0, -1])},
        }
    return out


def main(out_dir="results/wax_full", dt_dems=(1e-3, 1e-4)):
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    results = {}
    for dt_dem in dt_dems:
        for which in ("parcel", "particles"):
            print(f"{which}, DEM step {dt_dem:g} s", flush=True)
            r = run_case(coarse_graining_scene(which, dt_dem))
            results[(which, dt_dem)] = r
            names = ["t_s"] + [f"solid_{i}_kg" for i in range(r["n_dem"])] + ["solid_kg", "liquid_kg", "total_kg"]
            np.savetxt(out / f"wax_cg_{which}_{dt_dem:g}.csv", r["rows"], delimiter=",", header=",".join(names),
                       comments="")
            print(f"  wall {r['wall_s']:.0f} s, melted at {r['events']['all_melted_s']} s, ledger {r['ledger_max']}",
                  flush=True)
    summary = {"compare": compare(results) if all((w, d) in results for w in ("parcel", "particles") for d in dt_dems)
               else {}, "runs": {f"{w}_{d:g}": {k: v for k, v in r.items() if k != "rows"}
                                 for (w, d), r in results.items()},
               "dt_fluid_s": DT_FLUID_S, "max_outer": MAX_OUTER, "domain": DOMAIN}
    (out / "wax_coarse_graining.json").write_text(json.dumps(summary, indent=1, default=float))
    print(json.dumps(summary["compare"], indent=1))
    return summary


if __name__ == "__main__":
    main(*sys.argv[1:2])
