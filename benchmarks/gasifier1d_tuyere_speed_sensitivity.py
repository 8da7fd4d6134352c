"""The 1D gasifier's main-tuyere cell on a halved superficial speed: the pickled steady shaft marched on with
the cell solver's cross-section of cell 0 multiplied by ``--area-factor`` (2: the speed its cohorts' heat and
char film transfer see is halved, as the full model's face mean in a cell fed uniformly above a wall; 1: the
same marching unchanged). Prints the gas leaving cell 0 (last step, means of the last two 500 s windows),
the speed, the exit temperature and the bed surface.

Usage::

    python benchmarks/gasifier1d_tuyere_speed_sensitivity.py --shaft SHAFT.pkl --area-factor 2 --t 9000
"""
from __future__ import annotations

import argparse
import pickle

import numpy as np

from cdmelt.reduced.gasifier1d.gas import PROP_U


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--shaft", default="/tmp/shaft_1m.pkl", help="a pickled steady 1D Shaft")
    ap.add_argument("--area-factor", type=float, default=2.0)
    ap.add_argument("--t", type=float, default=3000.0, help="1D time marched on [s]")
    args = ap.parse_args(argv)
    with open(args.shaft, "rb") as fh:
        sh = pickle.load(fh)
    area = sh.grid.area_m2.copy()
    area[0] *= args.area_factor
    sh.solver.grid = sh.grid._replace(area_m2=area)
    n = int(round(args.t / sh.params.dt_s))
    w = int(round(500.0 / sh.params.dt_s))
    T0 = np.empty(n)
    for k in range(n):
        sh.step()
        T0[k] = sh.gas.T_out_K[0]
    print(f"area factor {args.area_factor:g}, {args.t:g} s: cell-0 gas {T0[-1]:.1f} K (last 500 s {T0[-w:].mean():.1f} K, "
          f"500 s before {T0[-2 * w:-w].mean():.1f} K), U {sh.gas.props[0, PROP_U]:.3f} m/s, exit "
          f"{sh.gas.T_out_K[-1]:.1f} K, bed surface {sh.bed_surface_m:.3f} m")


if __name__ == "__main__":
    main()
