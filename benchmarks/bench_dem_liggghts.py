"""Speed of the DEM engine against LIGGGHTS 3.8 on the same settled bed.

The bed: 3011 spheres (2074 of 28 mm at 2500 kg/m3, 937 of 18 mm at 900 kg/m3)
in a cylinder of 0.30 m diameter on a floor; linear spring k_n = 6000 N/m with an
absolute normal dashpot of 0.5 kg/s (LIGGGHTS hooke/stiffness, absolute_damping
on), tangential spring with history k_t = 1714 N/m, gamma_t = 0.5 kg/s, capped at
mu = 0.3; rotation integrated; dt = 5e-4 s; neighbour skin 4 mm. Both codes
insert the spheres at rest in the cylinder r <= 0.135 m, 0.02 <= z <= 1.55 m
(LIGGGHTS: insert/pack at random; here: slots of a close-packed lattice drawn at
random), settle 20000 steps, then time 10000 steps. Measured: particle-steps per
second of those 10000 steps (ours on 1 and 2 threads, from the same settled
state; LIGGGHTS on 1 process, its "Loop time"), and the two beds after the
30000 steps (`bed_stats`: height, solid fraction, mean height of each size).

Differences of the laws: our tangential spring caps the spring plus dashpot force
at mu |F_n| (toolkit.contact.tangential_spring_force_nb), LIGGGHTS caps the
spring force and adds the dashpot only while sticking. LIGGGHTS draws the sizes
by mass fraction (0.95858 / 0.04142, which with the deck's seeds gives exactly
2074 and 937); we place exactly 2074 and 937.

Run: ``PYTHONPATH=. python benchmarks/bench_dem_liggghts.py [--repeat N] [--threads 1 2]``.
The last line printed is one JSON object with the raw figures and the ratios.
"""

from __future__ import annotations

import argparse
import copy
import json
import re
import shutil
import subprocess
import tempfile
import time
from pathlib import Path

import numba
import numpy as np

from cdmelt.fullmodel.dem import Cylinder, Engine, PairTable, Particles, Plane
from cdmelt.fullmodel.dem.packing import lattice_insertion

HERE = Path(__file__).resolve().parent
DECK = HERE / "liggghts_settled_bed.in"
N_BIG, N_SMALL = 2074, 937
SETTLE_STEPS, TIMED_STEPS = 20000, 10000


def build_engine(seed=32452867):
    rng = np.random.default_rng(seed)
    d = np.concatenate([np.full(N_BIG, 0.028), np.full(N_SMALL, 0.018)])
    rho = np.concatenate([np.full(N_BIG, 2500.0), np.full(N_SMALL, 900.0)])
    order = rng.permutation(len(d))
    x = lattice_insertion(d[order], 0.135, 0.02, rng, z_max_m=1.55 - 0.014)
    p = Particles()
    p.add(x, d[order], rho[order], 0)
    table = PairTable(1)
    for other in (0, table.wall):
        table.set(0, other, 6000.0, restitution=None, friction=0.3, gamma_abs_kg_s=0.5, kt_N_m=1714.0,
                  gamma_t_kg_s=0.5)
    walls = [Plane((0.0, 0.0, 0.0), (0.0, 0.0, 1.0)), Cylinder(0.15, 0.0, 1.6)]
    return Engine(p, table, 5e-4, walls, tangential="history", rotation=True, skin_m=0.004)


def bed_stats(x, radius, r_cyl_m=0.15):
    """Height H [m] (twice the volume-weighted mean centre height: exact for a bed of
    uniform solid fraction on a floor at z = 0), top max(z + r) [m], solid fraction
    V_s / (pi r_cyl^2 H) [-] and mean centre height [m] of each size (by radius)."""
    vol = 4.0 / 3.0 * np.pi * radius**3
    z = x[:, 2]
    height = 2.0 * float(np.sum(vol * z) / np.sum(vol))
    out = {"height_m": height, "top_m": float(np.max(z + radius)),
           "solid_fraction": float(np.sum(vol) / (np.pi * r_cyl_m**2 * height))}
    for r in np.unique(np.round(radius, 6)):
        on = np.isclose(radius, r)
        out[f"mean_z_d{2000 * r:.0f}mm_m"] = float(np.mean(z[on]))
        out[f"count_d{2000 * r:.0f}mm"] = int(np.count_nonzero(on))
    return out


def read_dump(path):
    """(x (N, 3), radius (N,)) of a LIGGGHTS custom dump with columns id radius x y z."""
    rows = np.loadtxt(path, skiprows=9)
    return rows[:, 2:5], rows[:, 1]


def time_ours(settled, threads):
    numba.set_num_threads(threads)
    engine = copy.deepcopy(settled)
    engine.run(10)  # compile for this thread count outside the timing
    engine = copy.deepcopy(settled)
    builds = engine.rebuild_count
    t0 = time.perf_counter()
    engine.run(TIMED_STEPS)
    wall = time.perf_counter() - t0
    return len(engine.p) * TIMED_STEPS / wall, wall, engine.rebuild_count - builds, engine.kinetic_energy_J(), engine


def time_liggghts():
    exe = shutil.which("liggghts")
    if exe is None:
        return None
    with tempfile.TemporaryDirectory() as tmp:
        out = subprocess.run([exe, "-in", str(DECK)], cwd=tmp, capture_output=True, text=True, check=True).stdout
        bed = bed_stats(*read_dump(Path(tmp) / "settled_bed.dump"))
    loops = re.findall(r"Loop time of ([0-9.eE+-]+) on (\d+) procs for (\d+) steps with (\d+) atoms", out)
    wall, procs, steps, atoms = [loop for loop in loops if int(loop[2]) == TIMED_STEPS][-1]
    ke = re.findall(r"^\s*\d+\s+\d+\s+([0-9.eE+-]+)\s+[0-9.eE+-]+\s*$", out, re.M)
    return int(atoms) * int(steps) / float(wall), float(wall), int(atoms), float(ke[-1]) if ke else None, bed


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=1, help="timed repetitions of each measurement")
    parser.add_argument("--threads", type=int, nargs="+", default=[1, 2],
                        help="thread counts of our timed runs (the settling runs on the largest)")
    args = parser.parse_args()
    threads_max = numba.get_num_threads()
    numba.set_num_threads(min(max(args.threads), threads_max))
    engine = build_engine()
    t0 = time.perf_counter()
    engine.run(SETTLE_STEPS)
    print(f"settled {SETTLE_STEPS} steps in {time.perf_counter() - t0:.1f} s (compile included), "
          f"kinetic energy {engine.kinetic_energy_J():.3g} J, {len(engine.p)} particles", flush=True)
    runs = {"ours_1": [], "ours_2": [], "liggghts_1": []} | {f"ours_{t}": [] for t in args.threads}
    beds = {}
    for _ in range(args.repeat):
        for threads in args.threads:
            if threads > threads_max:
                continue
            rate, wall, builds, ke, timed = time_ours(engine, threads)
            beds.setdefault("ours", bed_stats(timed.p.x, timed.p.radius_m))
            runs[f"ours_{threads}"].append(rate)
            print(f"ours, {threads} thread(s): {wall:.2f} s, {rate:.3g} particle-steps/s, {builds} list builds, "
                  f"kinetic energy {ke:.3g} J", flush=True)
        lig = time_liggghts()
        if lig is not None:
            runs["liggghts_1"].append(lig[0])
            beds.setdefault("liggghts", lig[4])
            print(f"LIGGGHTS, 1 process: {lig[1]:.2f} s, {lig[0]:.3g} particle-steps/s, {lig[2]} atoms, "
                  f"kinetic energy {lig[3]} J", flush=True)
    for code, bed in beds.items():
        print(f"bed after {SETTLE_STEPS + TIMED_STEPS} steps, {code}: " + ", ".join(
            f"{k} {v:.4g}" for k, v in bed.items()), flush=True)
    best = {k: max(v) if v else None for k, v in runs.items()}
    ratio = {f"ratio_{k[5:]}_threads": (best[k] / best["liggghts_1"] if best[k] and best["liggghts_1"] else None)
             for k in ("ours_1", "ours_2")}
    print(json.dumps({"benchmark": "dem_settled_bed_3011", "steps_timed": TIMED_STEPS,
                      "ours_1thread_particle_steps_per_s": best["ours_1"],
                      "ours_2threads_particle_steps_per_s": best["ours_2"],
                      "liggghts_1proc_particle_steps_per_s": best["liggghts_1"],
                      "ratio_1thread": ratio["ratio_1_threads"], "ratio_2threads": ratio["ratio_2_threads"],
                      "all_runs_particle_steps_per_s": runs, "beds": beds,
                      "contact_law": "hooke/stiffness kn 6000, gamman_abs 0.5, history kt 1714, gammat_abs 0.5, "
                                     "mu 0.3, rotation, dt 5e-4 s, skin 4 mm"}))


if __name__ == "__main__":
    main()
