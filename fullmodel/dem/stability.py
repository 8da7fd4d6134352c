"""Stability map of the DEM step: steps per collision N = t_coll / dt against eta.

Two measurements per (N, eta), both with this engine:

- one head-on collision of two equal spheres: the rebound/approach speed ratio
  against eta, worst and mean over 16 positions of the first touch within a step
  (the error is first order in dt, `toolkit.contact.MIN_STEPS_PER_COLLISION`);
- a resting heap of 60 spheres in a narrow cylinder, settled at 30 steps per
  collision and then run 4000 steps at N: velocity Verlet on a linear spring is
  stable for omega dt < 2, but in a bed the fastest mode of the coupled contacts
  is faster than a single pair's, so a heap loses energy control at a larger N
  than a single collision. Recorded: whether the run stopped with
  SolverDivergedError (and at which step) and the largest kinetic energy over
  the energy of lifting the heap by one diameter.

The thesis's recommendation, t_coll >= 15 dt (§4.3.3, `RECOMMENDED_STEPS_PER_COLLISION`),
is marked on the map. Run ``python -m cdmelt.fullmodel.dem.stability`` to write
benchmarks/results/dem_stability_map.csv and .png.
"""

from __future__ import annotations

import copy
import csv
import math
from pathlib import Path

import numpy as np

from cdmelt.toolkit.contact import RECOMMENDED_STEPS_PER_COLLISION, collision_time_s
from cdmelt.toolkit.errors import SolverDivergedError

from .engine import Engine
from .forces import PairTable
from .packing import lattice_insertion, settle
from .particles import Particles
from .walls import Cylinder, Plane

D_M, RHO, K = 0.01, 2500.0, 1000.0
MASS = RHO * math.pi * D_M**3 / 6.0
STEPS = (1.2, 1.5, 1.7, 2.0, 2.5, 3.0, 4.0, 5.0, 7.0, 10.0, 15.0, 20.0, 30.0, 50.0, 100.0)
ETAS = (0.3, 0.6, 0.8, 0.9, 1.0)


def _table(eta, mu):
    t = PairTable(1)
    t.set(0, 0, K, eta, friction=mu)
    t.set(0, t.wall, K, eta, friction=mu)
    return t


def head_on_restitution(eta, steps, phases=16, v_m_s=0.1):
    """Measured restitution of a head-on collision for each touch phase in [0, 1)."""
    dt = float(collision_time_s(K, MASS / 2.0, eta)) / steps
    out = []
    for phi in np.arange(phases) / phases:
        p = Particles()
        p.add([[0.0, 0.0, 0.0], [D_M + phi * v_m_s * dt, 0.0, 0.0]], D_M, RHO, 0,
              v_m_s=[[0.5 * v_m_s, 0, 0], [-0.5 * v_m_s, 0, 0]])
        e = Engine(p, _table(eta, 0.0), dt, gravity_m_s2=(0, 0, 0))
        e.run(int(3 * steps) + 3)
        i = p.index_of(np.array([0, 1]))
        out.append((p.v[i[1], 0] - p.v[i[0], 0]) / v_m_s)
    return np.array(out)


def settled_heap(eta, seed=0, n=60):
    """A heap of n spheres settled at 30 steps per collision in a 25 mm cylinder."""
    rng = np.random.default_rng(seed)
    p = Particles()
    p.add(lattice_insertion(np.full(n, D_M), 0.025, 0.0, rng), D_M, RHO, 0)
    dt = float(collision_time_s(K, MASS / 2.0, eta)) / 30.0
    e = Engine(p, _table(eta, 0.3), dt, walls=[Plane((0, 0, 0), (0, 0, 1)), Cylinder(0.025, 0.0, 1.0)])
    settle(e, ke_ratio=1e-5, min_time_s=0.3, max_time_s=30.0)
    return e


def heap_run(heap, eta, steps, n_steps=4000):
    """Run a settled heap at `steps` per collision: (steps run before the stop or None, max KE ratio,
    message)."""
    e = copy.deepcopy(heap)
    e.dt_s = float(collision_time_s(K, MASS / 2.0, eta)) / steps
    scale = float(np.sum(e.p.mass_kg)) * 9.81 * D_M
    worst = 0.0
    try:
        for _ in range(n_steps // 20):
            e.run(20)
            worst = max(worst, e.kinetic_energy_J() / scale)
    except SolverDivergedError as err:
        return e.step_count - heap.step_count, worst, str(err)
    return None, worst, ""


def stability_map(steps=STEPS, etas=ETAS):
    """Rows of the map (dicts), one per (eta, N)."""
    rows = []
    for eta in etas:
        heap = settled_heap(eta)
        for n in steps:
            r = head_on_restitution(eta, n)
            err = r / eta - 1.0
            stopped, ke, msg = heap_run(heap, eta, n)
            rows.append({"eta": eta, "steps_per_collision": n,
                         "restitution_worst_rel_error": float(err[np.argmax(np.abs(err))]),
                         "restitution_mean_rel_error": float(err.mean()),
                         "heap_stopped_at_step": "" if stopped is None else stopped,
                         "heap_max_kinetic_over_mgd": ke,
                         "recommended": n >= RECOMMENDED_STEPS_PER_COLLISION,
                         "error_message": msg})
    return rows


def main(out_dir=Path(__file__).resolve().parents[2] / "benchmarks" / "results"):
    rows = stability_map()
    out_dir.mkdir(parents=True, exist_ok=True)
    with open(out_dir / "dem_stability_map.csv", "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(11, 4.2))
    for eta in ETAS:
        sel = [r for r in rows if r["eta"] == eta]
        n = [r["steps_per_collision"] for r in sel]
        a1.loglog(n, [max(abs(r["restitution_worst_rel_error"]), 1e-16) for r in sel], "o-", label=f"eta {eta}")
        stop = [r["heap_stopped_at_step"] != "" for r in sel]
        a2.scatter(n, [eta] * len(n), c=["red" if s else "green" for s in stop], s=40)
    for a in (a1, a2):
        a.axvline(RECOMMENDED_STEPS_PER_COLLISION, color="k", ls="--", lw=1)
        a.set_xlabel("steps per collision t_coll / dt")
    a1.axhline(0.01, color="grey", lw=1)
    a1.set_ylabel("worst relative restitution error (head-on)")
    a1.legend(fontsize=8)
    a2.set_xscale("log")
    a2.set_ylabel("eta")
    a2.set_title("heap: green ran 4000 steps, red stopped (SolverDivergedError)", fontsize=9)
    fig.tight_layout()
    fig.savefig(out_dir / "dem_stability_map.png", dpi=120)
    for r in rows:
        print(r["eta"], r["steps_per_collision"], f'{r["restitution_worst_rel_error"]:+.4f}',
              f'{r["restitution_mean_rel_error"]:+.4f}', r["heap_stopped_at_step"], f'{r["heap_max_kinetic_over_mgd"]:.3g}')


if __name__ == "__main__":
    main()
