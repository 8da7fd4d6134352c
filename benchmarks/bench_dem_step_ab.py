"""DEM step speed and results, working tree against a committed version, side by side in one process.

The bed: 3000 spheres of 18-28 mm at 2500 kg/m3, inserted at rest in a cylinder of 0.30 m diameter
(slots of a close-packed lattice, r <= 0.135 m, 0.02 <= z <= 1.5 m) and left to fall on the floor;
linear spring k_n = 6000 N/m with an absolute dashpot of 0.5 kg/s, tangential spring with history
k_t = 1714 N/m, gamma_t = 0.5 kg/s, mu = 0.3, rotation on, dt = 5e-4 s, skin 4 mm. Two engines, one
of the working tree's ``fullmodel.dem`` ("new") and one of ``git show REV:fullmodel/dem`` ("old",
loaded as the package ``fullmodel._dem_rev`` beside it), start from the same state, run ``--warm``
steps, then ``--rounds`` rounds of ``--steps`` steps each, alternating which goes first.

The machine is shared, so what counts is the ratio new/old of the round times measured side by side
(median of the per-round ratios, and the ratio of the fastest rounds); the raw times come with it.
The final positions, velocities, angular velocities, ids and tangential histories of the two
engines are compared bitwise: a change that only reorganises the code keeps them equal.

Usage::

    PYTHONPATH=. python benchmarks/bench_dem_step_ab.py [--rev HEAD] [--threads 1 2] [--rounds 20] [--steps 500]

The last line printed is one JSON object with the raw figures and the ratios.
"""

from __future__ import annotations

import argparse
import json
import tempfile
import time
from pathlib import Path

import numba
import numpy as np

import cdmelt.fullmodel.dem as new_dem
from revision import load_subpackage
from cdmelt.fullmodel.dem.packing import lattice_insertion

ROOT = Path(__file__).resolve().parent.parent
OLD_PACKAGE = "cdmelt.fullmodel._dem_rev"
N_PARTICLES = 3000
COMPARED = ("x", "v", "omega", "pid")


def load_revision(rev: str, tmp: Path):
    """The dem package of git ``rev``, importable as ``cdmelt.fullmodel._dem_rev`` (its relative imports resolve)."""
    return load_subpackage(rev, "fullmodel/dem/", OLD_PACKAGE.rsplit(".", 1)[1], tmp)


def build_engine(dem, seed=3):
    """The falling bed of the module docstring, with the classes of package ``dem``."""
    rng = np.random.default_rng(seed)
    d = rng.uniform(0.018, 0.028, N_PARTICLES)
    x = lattice_insertion(d, 0.135, 0.02, rng, z_max_m=1.5)
    p = dem.Particles()
    p.add(x, d, 2500.0, 0)
    table = dem.PairTable(1)
    for other in (0, table.wall):
        table.set(0, other, 6000.0, restitution=None, friction=0.3, gamma_abs_kg_s=0.5, kt_N_m=1714.0,
                  gamma_t_kg_s=0.5)
    walls = [dem.Cylinder(0.15, 0.0, 2.0), dem.Plane((0, 0, 0), (0, 0, 1))]
    return dem.Engine(p, table, 5e-4, walls=walls, tangential="history", rotation=True, skin_m=0.004)


def identical(a, b) -> bool:
    """Bitwise equality of the compared particle arrays and the pair and wall histories."""
    same = all(np.array_equal(getattr(a.p, k), getattr(b.p, k)) for k in COMPARED)
    return bool(same and np.array_equal(a.hist, b.hist) and np.array_equal(a.wall_hist, b.wall_hist))


def compare(old_dem, threads: int, warm: int, rounds: int, steps: int) -> dict:
    numba.set_num_threads(threads)
    engines = {"old": build_engine(old_dem), "new": build_engine(new_dem)}
    for e in engines.values():
        e.run(warm)
    times = {"old": [], "new": []}
    for r in range(rounds):
        for name in ("old", "new") if r % 2 == 0 else ("new", "old"):
            t0 = time.perf_counter()
            engines[name].run(steps)
            times[name].append(time.perf_counter() - t0)
    old, new = np.array(times["old"]), np.array(times["new"])
    return {"threads": threads, "particles": N_PARTICLES, "steps_per_round": steps, "rounds": rounds,
            "contacts": int(len(engines["new"].contacts()[0])),
            "old_round_s": old.tolist(), "new_round_s": new.tolist(),
            "ratio_median_of_rounds": float(np.median(new / old)), "ratio_of_fastest": float(new.min() / old.min()),
            "new_particle_steps_per_s": N_PARTICLES * steps / float(new.min()),
            "bitwise_identical": identical(engines["old"], engines["new"])}


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--rev", default="HEAD", help="git revision of the old dem package")
    ap.add_argument("--threads", type=int, nargs="+", default=[1, 2])
    ap.add_argument("--warm", type=int, default=3000, help="steps before the timed rounds")
    ap.add_argument("--rounds", type=int, default=20)
    ap.add_argument("--steps", type=int, default=500, help="steps per round")
    args = ap.parse_args(argv)
    with tempfile.TemporaryDirectory() as tmp:
        old_dem = load_revision(args.rev, Path(tmp))
        results = [compare(old_dem, t, args.warm, args.rounds, args.steps) for t in args.threads]
    for r in results:
        print(f"{r['threads']} thread(s): new/old {r['ratio_median_of_rounds']:.3f} (median of rounds), "
              f"{r['ratio_of_fastest']:.3f} (fastest rounds); bitwise identical: {r['bitwise_identical']}")
    print(json.dumps({"rev": args.rev, "results": results}))


if __name__ == "__main__":
    main()
