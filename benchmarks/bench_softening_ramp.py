"""Cost per DEM step of the wax bed's engine (3011 parcels, the cached poured packing of wax_bed_full.toml) while the
contact radii of the wax parcels fall: the radii set from Python before each single step (Particles.soften, then
Engine.run(1), one step at a time from Python) against Engine.ramp_contact_factor + one Engine.run(n) (the in-kernel ramp),
and plain chunked steps without a ramp. Each from the same state (deep copies), alternated, 3 repeats; wall and
process CPU time per step (with NUMBA_NUM_THREADS=1 the CPU time is the step's own, whatever else runs). ``--check``
first compares the two ramps' positions and radii bitwise. Run:

``NUMBA_NUM_THREADS=1 PYTHONPATH=. python benchmarks/bench_softening_ramp.py STEPS [--check]``
"""
import copy
import sys
import time
from pathlib import Path

import numba
import numpy as np

from cdmelt.fullmodel import driver
from cdmelt.toolkit.scene import load_scene

n = int(sys.argv[1])
root = Path(__file__).resolve().parents[1]
scene = load_scene(root / "validation" / "cases" / "wax_bed_full.toml",
                   ["physics.softening=true", "solids.wax.softening={}"])
base = driver.FullRun(scene).s.engine
WAX = [s.name for s in scene.solids].index("wax")
wax = base.p.cls == WAX


def stepwise(e):
    p = e.p
    c0 = 1.0 - p.softening_shrinkage
    c1 = np.where(wax, c0 * (1.0 - n * 1e-4), c0)
    old, new = np.empty(int(p.pid.max()) + 1), np.empty(int(p.pid.max()) + 1)
    old[p.pid], new[p.pid] = c0, c1
    for k in range(1, n + 1):
        p = e.p
        a, b = old[p.pid], new[p.pid]
        c = b if k == n else a + (b - a) * (k / n)
        p.soften(np.maximum(1.0 - c, p.softening_shrinkage))
        e.run(1)


def in_kernel(e):
    c0 = 1.0 - e.p.softening_shrinkage
    e.ramp_contact_factor(np.where(e.p.cls == WAX, c0 * (1.0 - n * 1e-4), c0), n)
    e.run(n)


def plain(e):
    e.run(n)


ways = {"stepwise": stepwise, "in_kernel": in_kernel, "plain": plain}
if "--check" in sys.argv:
    a, b = copy.deepcopy(base), copy.deepcopy(base)
    stepwise(a)
    in_kernel(b)
    order_a, order_b = np.argsort(a.p.pid), np.argsort(b.p.pid)
    print("bitwise equal x, radius:", np.array_equal(a.p.x[order_a], b.p.x[order_b]),
          np.array_equal(a.p.radius_m[order_a], b.p.radius_m[order_b]))
for w in ways.values():                                  # compile / warm
    w(copy.deepcopy(base))
res = {k: [] for k in ways}
for rep in range(3):
    for name, w in ways.items():
        e = copy.deepcopy(base)
        t0, c0 = time.perf_counter(), time.process_time()
        w(e)
        res[name].append(((time.perf_counter() - t0) / n * 1e3, (time.process_time() - c0) / n * 1e3))
print(f"threads {numba.get_num_threads()}, {len(base.p)} particles, {int(wax.sum())} wax, {n} steps per ramp")
for name, r in res.items():
    print(f"{name:9s} ms per step: wall min {min(x[0] for x in r):.4f} (all {[round(x[0], 4) for x in r]}), "
          f"CPU min {min(x[1] for x in r):.4f} (all {[round(x[1], 4) for x in r]})")
