"""A slag tap: a liquid outlet on the one fluid cell at the bottom of a side wall (thesis §6.3).

The thesis drains the molten slag through a single cell at the side wall and bottom of the
reactor. `slag_tap` finds that cell from a wall side ('x-', 'x+', 'y-', 'y+') and a height
above the grid bottom: in the layer of cells holding that height, on the line through the
middle of the side (or a given lateral position), the first fluid cell met coming in from
that side, which must face a wall there (a masked cell or a 'wall' patch of the box).
"""
from __future__ import annotations

import math

import numpy as np

from cdmelt.toolkit.errors import ConfigError
from cdmelt.toolkit.scene import LATERAL_SIDES

from .fluids.state import LiquidOutlet
from .grid import Grid

SIDE_WALLS = LATERAL_SIDES


def _layer_index(grid: Grid, height_m: float) -> int:
    if isinstance(height_m, bool) or not (0.0 <= height_m < grid.lengths_m[2]) or not math.isfinite(height_m):
        raise ConfigError(f"tap height_m = {height_m!r} is outside the allowed range [0, {grid.lengths_m[2]!r}) m "
                          "(above the grid bottom)")
    return min(int(height_m / grid.h[2]), grid.shape[2] - 1)


def check_tap_cell(grid: Grid, side: str, cell) -> tuple[int, int, int]:
    """Refuse a tap cell that is outside the grid, not a fluid cell, or not on the wall of `side`."""
    if side not in SIDE_WALLS:
        raise ConfigError(f"tap side = {side!r}; allowed: {SIDE_WALLS}")
    cell = tuple(int(c) for c in cell)
    if len(cell) != 3 or any(not 0 <= c < n for c, n in zip(cell, grid.shape)):
        raise ConfigError(f"tap cell = {cell} is outside the grid's allowed range [0, {grid.shape}) per axis")
    if grid.solid_mask[cell]:
        raise ConfigError(f"tap cell = {cell} is not a fluid cell (solid wall in the cell mask)")
    axis, step = (0 if side[0] == "x" else 1), (-1 if side[1] == "-" else 1)
    nb = list(cell)
    nb[axis] += step
    if 0 <= nb[axis] < grid.shape[axis]:
        on_wall = bool(grid.solid_mask[tuple(nb)])
    else:
        on_wall = grid.patches[side].kind == "wall"
    if not on_wall:
        raise ConfigError(f"tap cell = {cell} is not on the {side} wall: its neighbour towards {side} is "
                          f"{'a fluid cell' if 0 <= nb[axis] < grid.shape[axis] else 'a ' + grid.patches[side].kind}")
    return cell


def slag_tap_cell(grid: Grid, side: str, height_m: float, lateral_m: float | None = None) -> tuple[int, int, int]:
    """Index of the tap cell on the `side` wall at `height_m` above the grid bottom.

    ``lateral_m``: the position along the wall (y for an x side, x for a y side) [m]; default the
    middle of the side.
    """
    if side not in SIDE_WALLS:
        raise ConfigError(f"tap side = {side!r}; allowed: {SIDE_WALLS}")
    k = _layer_index(grid, height_m)
    axis = 0 if side[0] == "x" else 1
    other = 1 - axis
    lo, length = grid.origin_m[other], grid.lengths_m[other]
    pos = lo + 0.5 * length if lateral_m is None else float(lateral_m)
    if not (lo <= pos <= lo + length) or not math.isfinite(pos):
        raise ConfigError(f"tap lateral_m = {lateral_m!r} is outside the wall's allowed range [{lo!r}, {lo + length!r}] m")
    j = min(int((pos - lo) / grid.h[other]), grid.shape[other] - 1)
    line = range(grid.shape[axis]) if side[1] == "-" else range(grid.shape[axis] - 1, -1, -1)
    for i in line:
        cell = [0, 0, k]
        cell[axis], cell[other] = i, j
        if not grid.solid_mask[tuple(cell)]:
            return check_tap_cell(grid, side, cell)
    raise ConfigError(f"tap on {side} at height_m = {height_m!r}: no fluid cell on that line of the grid")


def slag_tap(grid: Grid, side: str, height_m: float, phase: str = "liquid", rate_1_s: float = np.inf,
             lateral_m: float | None = None) -> LiquidOutlet:
    """`LiquidOutlet` of `phase` on the single tap cell (`slag_tap_cell`); ``rate_1_s`` as LiquidOutlet's."""
    cells = np.zeros(grid.shape, bool)
    cells[slag_tap_cell(grid, side, height_m, lateral_m)] = True
    return LiquidOutlet(phase, cells, rate_1_s)
