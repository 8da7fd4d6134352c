"""Axial cells of the shaft, uniform from the main tuyeres (where the burden rests) to the gas outlet.

:func:`zone_fractions` spreads a source uniformly over a height zone (the main-tuyere gas over its blast
height, :func:`.gas.tuyere_flows`). Grid dependence of the results: ``benchmarks/results/gasifier1d_grid.md``
and ``gasifier1d_grid_steady.md`` (``benchmarks/bench_gasifier1d.py grid | gridsteady``); why the blast is
spread and what still depends on the grid: ``docs/notes/gasifier1d.md`` (section ``grid``).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np


class Grid(NamedTuple):
    """Cells from the main tuyeres (index 0) to the gas outlet; which of them hold bed changes in time."""

    z_lo_m: np.ndarray
    z_hi_m: np.ndarray
    z_m: np.ndarray
    """Cell centres [m] above the shaft bottom."""
    area_m2: np.ndarray
    """Cross-section at the cell centre [m2]."""
    volume_m3: np.ndarray
    """Frustum volume of the cell [m3]."""
    wall_area_m2: np.ndarray
    """Lateral (wall) area of the cell [m2]."""
    main_cell: int
    secondary_cell: int

    @property
    def n(self) -> int:
        return self.z_m.size


def shaft_diameter_m(params, z_m):
    """Shaft diameter at height z [m]: linear from the bottom to the top diameter (ASSUMED shape)."""
    frac = np.asarray(z_m, dtype=float) / params.height_m
    return params.bottom_diameter_m + (params.top_diameter_m - params.bottom_diameter_m) * frac


def build_grid(params) -> Grid:
    """``n_cells`` uniform cells between the main-tuyere level and the shaft top."""
    edges = np.linspace(params.main_tuyere_height_m, params.height_m, params.n_cells + 1)
    lo, hi = edges[:-1], edges[1:]
    d_lo, d_hi = shaft_diameter_m(params, lo), shaft_diameter_m(params, hi)
    dz = hi - lo
    volume = frustum_volume_m3(params, lo, hi)
    slant = np.sqrt(dz**2 + (0.5 * (d_hi - d_lo)) ** 2)
    wall = math.pi * 0.5 * (d_lo + d_hi) * slant
    z = 0.5 * (lo + hi)
    area = math.pi * shaft_diameter_m(params, z) ** 2 / 4.0
    secondary = int(min(np.searchsorted(hi, params.secondary_tuyere_height_m, side="left"), edges.size - 2))
    return Grid(lo, hi, z, area, volume, wall, 0, secondary)


def frustum_volume_m3(params, z_lo_m, z_hi_m):
    """Volume [m3] of the shaft between the heights z_lo_m <= z_hi_m (arrays broadcast)."""
    d_lo, d_hi = shaft_diameter_m(params, z_lo_m), shaft_diameter_m(params, z_hi_m)
    return math.pi * (np.asarray(z_hi_m) - np.asarray(z_lo_m)) / 12.0 * (d_lo**2 + d_lo * d_hi + d_hi**2)


def zone_fractions(params, grid, z_lo_m, z_hi_m):
    """(n,) share of the shaft volume between z_lo_m and z_hi_m that lies in each cell (summing to 1): a
    source spread uniformly over that zone. A zone of no height puts everything in the cell holding z_lo_m
    (the cell whose top face it is on, if it lies on a face)."""
    if z_hi_m <= z_lo_m:
        out = np.zeros(grid.n)
        out[int(min(np.searchsorted(grid.z_hi_m, z_lo_m, side="left"), grid.n - 1))] = 1.0
        return out
    lo = np.clip(grid.z_lo_m, z_lo_m, z_hi_m)
    hi = np.clip(grid.z_hi_m, z_lo_m, z_hi_m)
    v = frustum_volume_m3(params, lo, hi)
    return v / v.sum()


def height_of_bulk_volume_m(grid, bulk_m3):
    """Height [m] below which the shaft holds the bulk volume ``bulk_m3`` (filled from the main tuyeres)."""
    cum = np.concatenate([[0.0], np.cumsum(grid.volume_m3)])
    edges = np.concatenate([grid.z_lo_m[:1], grid.z_hi_m])
    return np.interp(bulk_m3, cum, edges)
