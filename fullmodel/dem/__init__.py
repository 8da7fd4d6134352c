"""DEM engine of the full model (docs/design.md): numba kernels on plain arrays.

particles   struct-of-arrays particle (parcel) state
walls       analytic planes and vertical frusta (cylinders, shafts) with open ends
neighbours  cell list, half pair list with skin, incidence for the gather
forces      pair table, the toolkit contact law, race-free pair and gather loops
integrate   velocity Verlet (the toolkit.contact scheme)
kernel_data the NamedTuples of arrays the step kernels take (particles, contacts, walls, ...)
engine      the driver: run, rebuild, energies, divergence errors
packing     pour-and-settle layer by layer, save and load packings
feed        parcels entering a feed region at a mass rate per class
vtk         ParaView output (.vtu per frame, .pvd series)
stability   the map of steps per collision x restitution

Threads: a step has two parallel passes, so a run launches two parallel regions
per step. OpenMP's spinning workers start such short regions faster than TBB's
(the two layers on the 3011-sphere benchmark, benchmarks/bench_dem_liggghts.py:
benchmarks/results/dem_bench_liggghts_tbb_layer.log), so OpenMP is preferred
when numba may choose (no NUMBA_THREADING_LAYER set).
"""

import os

import numba

if "NUMBA_THREADING_LAYER" not in os.environ and "NUMBA_THREADING_LAYER_PRIORITY" not in os.environ:
    numba.config.THREADING_LAYER_PRIORITY = ["omp", "tbb", "workqueue"]

from .engine import Engine  # noqa: E402
from .forces import PairTable, pair_table_from_scene  # noqa: E402
from .particles import Particles  # noqa: E402
from .walls import Cylinder, Frustum, Plane, walls_from_geometry  # noqa: E402

__all__ = ["Engine", "PairTable", "pair_table_from_scene", "Particles", "Plane", "Frustum", "Cylinder",
           "walls_from_geometry"]
