"""Speed and accuracy of the single-particle models on the thesis ice sphere (§4.2.1, Table 4.1).

Lumped (several steps) and resolved (several cell counts and steps): melt time
(beta = 0.95), its error relative to the finest resolved run, and the wall time
(best of 3 after a warm-up run, which also compiles the numba kernels).

The reference is the resolved model on 640 cells, extrapolated to dt -> 0 from
dt = 0.02 s and 0.01 s (backward Euler is first order: 2 t(dt/2) - t(dt)).
For the lumped rows ``rel_error`` is therefore the MODEL difference (one
temperature against a resolved one, Bi = hR/(3k) = 2.7), not a discretisation
error. Usage::

    PYTHONPATH=. python benchmarks/bench_particle.py

writes benchmarks/results/particle_speed_accuracy.csv (model, resolution,
wall_s, melt_time_s, rel_error) and prints the table.
"""

from __future__ import annotations

import csv
import dataclasses
import time
from pathlib import Path

import numpy as np

from cdmelt.reduced import lumped, resolved
from cdmelt.toolkit.correlations import NUSSELT_ID
from cdmelt.toolkit.materials import fluid, solid

RESULTS = Path(__file__).parent / "results" / "particle_speed_accuracy.csv"
LUMPED_STEPS_S = (1.0, 0.1, 0.01, 0.001)
RESOLVED_RUNS = [(n, dt) for dt in (1.0, 0.25) for n in (5, 10, 20, 40, 80, 160)] + [(20, 2.0), (40, 0.05)]


def ice_sphere() -> lumped.LumpedSetup:
    ice, water = solid("ice"), fluid("water_table_4_1")
    return lumped.LumpedSetup(
        density_kg_m3=ice.density_kg_m3, cp_J_kgK=ice.cp_J_kgK, latent_J_kg=ice.latent_heat_J_kg,
        T_solidus_K=ice.T_solidus_K, T_liquidus_K=ice.T_liquidus_K, law="isothermal",
        diameter_m=0.036, T_initial_K=257.15,
        fluid_density_kg_m3=water.density_kg_m3, fluid_cp_J_kgK=water.cp_J_kgK,
        fluid_conductivity_W_mK=water.conductivity_W_mK, fluid_viscosity_Pa_s=water.viscosity_Pa_s,
        slip_m_s=0.06, schedule_t_s=np.array([0.0]), schedule_T_K=np.array([299.15]),
        nusselt_id=NUSSELT_ID["ranz_marshall"], t_end_s=2000.0, output_interval_s=5.0)


def resolved_setup(base, n_cells, dt_s):
    return resolved.ResolvedSetup.from_lumped(base, conductivity_W_mK=solid("ice").conductivity_W_mK,
                                              n_cells=n_cells, dt_s=dt_s)


def best_of_3(run, setup):
    run(setup)                                   # warm-up (numba compilation, operator cache)
    walls = []
    for _ in range(3):
        start = time.perf_counter()
        result = run(setup)
        walls.append(time.perf_counter() - start)
    return min(walls), result


def main():
    base = ice_sphere()
    coarse = resolved.integrate(resolved_setup(base, 640, 0.02)).t_removed_s
    fine = resolved.integrate(resolved_setup(base, 640, 0.01)).t_removed_s
    reference = 2.0 * fine - coarse
    rows = []
    for dt in LUMPED_STEPS_S:
        wall, r = best_of_3(lumped.integrate, dataclasses.replace(base, dt_s=dt))
        rows.append(("lumped", f"dt={dt:g} s", wall, r.t_removed_s))
    for n, dt in RESOLVED_RUNS:
        wall, r = best_of_3(resolved.integrate, resolved_setup(base, n, dt))
        rows.append(("resolved", f"n_cells={n}, dt={dt:g} s", wall, r.t_removed_s))
    RESULTS.parent.mkdir(parents=True, exist_ok=True)
    with open(RESULTS, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["model", "resolution", "wall_s", "melt_time_s", "rel_error"])
        for model, res, wall, t in rows:
            w.writerow([model, res, f"{wall:.6g}", f"{t:.6f}", f"{(t - reference) / reference:.4e}"])
    print(f"ice sphere 36 mm, 257.15 K in 299.15 K water at 0.06 m/s; reference melt time "
          f"{reference:.4f} s (resolved, 640 cells, dt -> 0)")
    print(f"{'model':<9} {'resolution':<24} {'wall_s':>10} {'melt_time_s':>12} {'rel_error':>10}")
    for model, res, wall, t in rows:
        print(f"{model:<9} {res:<24} {wall:>10.4f} {t:>12.4f} {(t - reference) / reference:>+10.2%}")
    print("lumped rel_error = model difference from the resolved particle, not a step error")
    print(f"written {RESULTS}")


if __name__ == "__main__":
    main()
