"""Speed of the DEM with sleeping particles against every particle awake, on the settled wax-layer bed.

The bed: the packing of ``validation/cases/wax_bed_full.toml`` (3011 parcels: 2074 glass of 0.028 m,
937 wax of 0.018 m, poured layer by layer and compacted 70 s, thesis §5.3), read from the packing cache
(`fullmodel.setup.layered_packing`; poured anew, several minutes, when the cache lacks it), with the
scene's contacts (Coulomb friction, Eq. 26), its DEM step (1e-4 s) and walls, buoyancy in air, no fluid
forces. Both engines start from the same packing; the sleeping one with the default thresholds
(`fullmodel.dem.sleeping.Sleeping`, or those given). Both first run ``--warm-s`` (the sleepers fall
asleep), then, on each thread count, a copy of each runs ``--timed-s`` after a short compile run: the
particle-steps per second of those steps, the particles asleep, the list rebuilds, and the bed of the
sleeping run against the awake one at the end (height and solid fraction as `bench_dem_liggghts.bed_stats`,
largest difference of a parcel's position).

Run (one process, nothing else running): ``PYTHONPATH=. python benchmarks/bench_dem_sleeping.py
[--threads 1 2] [--warm-s 0.2] [--timed-s 1.0]``. The last line printed is one JSON object.
"""

from __future__ import annotations

import argparse
import copy
import json
import time

import numba
import numpy as np

from cdmelt.fullmodel.dem import Engine, Sleeping
from cdmelt.fullmodel.setup import PACKING_CACHE, build_grid, dem_walls, fluid_phase, layered_packing
from cdmelt.toolkit.scene import load_scene
from cdmelt.validation.cases_wax_layer import SCENE

R_COLUMN_M = 0.15          # the column of wax_bed_full.toml (0.3 m diameter)


def wax_bed_engines(sleeping: Sleeping):
    """(awake engine, sleeping engine) on the settled wax-layer packing."""
    scene = load_scene(SCENE)
    grid = build_grid(scene)
    lo = np.asarray(grid.origin_m, float)
    hi = lo + np.asarray(grid.lengths_m, float)
    particles, _, _ = layered_packing(scene, lo, hi, cache=PACKING_CACHE, log=print)
    particles.rho_fluid_kg_m3[:] = fluid_phase(scene).rho_kg_m3
    walls = dem_walls(scene, lo, hi)
    return (Engine.from_scene(scene, copy.deepcopy(particles), walls=walls),
            Engine.from_scene(scene, copy.deepcopy(particles), walls=walls, sleeping=sleeping))


def bed_stats(engine):
    """Height (twice the volume-weighted mean centre height) [m] and solid fraction [-] of the bed."""
    r = engine.p.radius_m
    vol = 4.0 / 3.0 * np.pi * r ** 3
    height = 2.0 * float(np.sum(vol * engine.p.x[:, 2]) / np.sum(vol))
    return {"height_m": height, "solid_fraction": float(np.sum(vol) / (np.pi * R_COLUMN_M ** 2 * height))}


def positions_by_pid(engine):
    out = np.empty((int(engine.p.pid.max()) + 1, 3))
    out[engine.p.pid] = engine.p.x
    return out


def timed(engine, steps):
    """(particle-steps/s, wall s, list rebuilds, asleep at start, asleep at end, the engine after)."""
    e = copy.deepcopy(engine)
    e.run(5)                                # compile for this thread count outside the timing
    e = copy.deepcopy(engine)
    builds, asleep0 = e.rebuild_count, e.asleep_count
    t0 = time.perf_counter()
    e.run(steps)
    wall = time.perf_counter() - t0
    return len(e.p) * steps / wall, wall, e.rebuild_count - builds, asleep0, e.asleep_count, e


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--threads", type=int, nargs="+", default=[1, 2])
    ap.add_argument("--warm-s", type=float, default=0.2, help="DEM time before the timing [s]")
    ap.add_argument("--timed-s", type=float, default=1.0, help="DEM time timed on each thread count [s]")
    ap.add_argument("--sleep-steps", type=int, default=None, help="Sleeping.steps (default: its default)")
    ap.add_argument("--wake-acceleration", type=float, default=None,
                    help="Sleeping.wake_acceleration_m_s2 [m/s2] (default: its default)")
    args = ap.parse_args(argv)
    given = {"steps": args.sleep_steps, "wake_acceleration_m_s2": args.wake_acceleration}
    sleeping = Sleeping(**{k: v for k, v in given.items() if v is not None})
    numba.set_num_threads(min(max(args.threads), numba.config.NUMBA_NUM_THREADS))
    awake, asleep = wax_bed_engines(sleeping)
    warm = int(round(args.warm_s / awake.dt_s))
    steps = int(round(args.timed_s / awake.dt_s))
    awake.run(warm)
    asleep.run(warm)
    print(f"{len(awake.p)} parcels, dt {awake.dt_s:g} s; after {warm} steps: {asleep.asleep_count} asleep", flush=True)
    result = {"benchmark": "dem_sleeping_wax_bed", "parcels": len(awake.p), "dt_s": awake.dt_s, "warm_steps": warm,
              "timed_steps": steps, "sleeping": sleeping.__dict__, "runs": {}}
    for threads in args.threads:
        if threads > numba.config.NUMBA_NUM_THREADS:
            continue
        numba.set_num_threads(threads)
        ra = timed(awake, steps)
        rs = timed(asleep, steps)
        bed_a, bed_s = bed_stats(ra[5]), bed_stats(rs[5])
        diff = float(np.abs(positions_by_pid(ra[5]) - positions_by_pid(rs[5])).max())
        run = {"awake_particle_steps_per_s": ra[0], "awake_wall_s": ra[1], "awake_rebuilds": ra[2],
               "sleeping_particle_steps_per_s": rs[0], "sleeping_wall_s": rs[1], "sleeping_rebuilds": rs[2],
               "asleep_at_start": rs[3], "asleep_at_end": rs[4], "speed_ratio": rs[0] / ra[0],
               "bed_awake": bed_a, "bed_sleeping": bed_s, "max_position_difference_m": diff}
        result["runs"][str(threads)] = run
        print(f"{threads} thread(s): awake {ra[0]:.3g} particle-steps/s ({ra[1]:.2f} s), sleeping {rs[0]:.3g} "
              f"({rs[1]:.2f} s, asleep {rs[3]} -> {rs[4]}), ratio {rs[0] / ra[0]:.2f}; height {bed_a['height_m']:.5f} "
              f"vs {bed_s['height_m']:.5f} m, solid fraction {bed_a['solid_fraction']:.5f} vs "
              f"{bed_s['solid_fraction']:.5f}, largest position difference {diff:.2e} m", flush=True)
    print(json.dumps(result))
    return result


if __name__ == "__main__":
    main()
