"""A conical shaft: the cell mask of a vertical frustum and its DEM walls.

The diameter is linear in height, d(z) = d_bottom + (d_top - d_bottom) (z - z_bottom) / height,
as the gasifier's shaft (thesis §6.3); equal diameters give the cylinder of `grid.cylinder_mask`.
The cell mask marks a cell solid when its centre lies outside the frustum (the cylinder's rule),
and the DEM side is the floor plus a `dem.walls.Frustum` over the same diameters.
"""
from __future__ import annotations

import math

import numpy as np

from cdmelt.toolkit.errors import ConfigError

from .dem.walls import Frustum, Plane
from .grid import Grid


def _check_diameters(d_bottom_m, d_top_m, height_m):
    for key, value in (("d_bottom_m", d_bottom_m), ("d_top_m", d_top_m), ("height_m", height_m)):
        if isinstance(value, bool) or not (value > 0 and math.isfinite(value)):
            raise ConfigError(f"cone {key} = {value!r} is outside the allowed range (0, inf) m")


def cone_diameter_m(z_m, d_bottom_m, d_top_m, z_bottom_m, height_m):
    """Diameter of the frustum at height z [m], linear between z_bottom and z_bottom + height (extrapolated beyond)."""
    return d_bottom_m + (d_top_m - d_bottom_m) * (np.asarray(z_m, float) - z_bottom_m) / height_m


def cone_mask(grid: Grid, d_bottom_m: float, d_top_m: float, z_bottom_m: float | None = None,
              height_m: float | None = None, center_m=None) -> np.ndarray:
    """Cells whose centre lies outside a vertical frustum about the z axis (True = solid wall).

    Parameters
    ----------
    grid : Grid
    d_bottom_m, d_top_m : float
        Diameters at z_bottom and z_bottom + height [m], > 0; the frustum must fit the box across.
    z_bottom_m, height_m : float, optional
        Where the linear law is anchored [m]; default the grid's bottom and height.
    center_m : pair of float, optional
        Axis position (x, y) [m]; default the box centre.
    """
    z0 = grid.origin_m[2] if z_bottom_m is None else float(z_bottom_m)
    h = grid.lengths_m[2] if height_m is None else float(height_m)
    _check_diameters(d_bottom_m, d_top_m, h)
    if center_m is None:
        center_m = (grid.origin_m[0] + 0.5 * grid.lengths_m[0], grid.origin_m[1] + 0.5 * grid.lengths_m[1])
    z = grid.centers_m(2)
    d = cone_diameter_m(z, d_bottom_m, d_top_m, z0, h)
    if np.any(d <= 0):
        raise ConfigError(f"cone diameter at z = {float(z[np.argmax(d <= 0)])!r} m is {float(d.min())!r} m, outside the "
                          "allowed range (0, inf): the linear law crosses zero inside the grid")
    for axis in (0, 1):
        lo = grid.origin_m[axis]
        hi = lo + grid.lengths_m[axis]
        reach = 0.5 * float(d.max())
        if center_m[axis] - reach < lo - 1e-12 or center_m[axis] + reach > hi + 1e-12:
            raise ConfigError(f"cone diameter {2 * reach!r} m about {'xy'[axis]} = {center_m[axis]!r} m is outside the "
                              f"grid's allowed range [{lo!r}, {hi!r}] m")
    cx, cy = np.meshgrid(grid.centers_m(0) - center_m[0], grid.centers_m(1) - center_m[1], indexing="ij")
    r2 = (cx**2 + cy**2)[:, :, None]
    return r2 > (0.5 * d[None, None, :]) ** 2


def frustum_volume_m3(d_bottom_m, d_top_m, height_m):
    """Exact volume of a frustum, pi h (R1^2 + R1 R2 + R2^2) / 3 [m3]."""
    r1, r2 = 0.5 * d_bottom_m, 0.5 * d_top_m
    return math.pi * height_m * (r1 * r1 + r1 * r2 + r2 * r2) / 3.0


def shaft_walls(d_bottom_m: float, d_top_m: float, height_m: float, z_bottom_m: float = 0.0,
                center_m=(0.0, 0.0), top_m: float | None = None):
    """DEM walls of the same frustum: a floor at z_bottom and a `Frustum` mantle.

    ``top_m`` extends the mantle on the same linear law above the shaft's height (room to feed
    from above); its diameter there must stay > 0.
    """
    _check_diameters(d_bottom_m, d_top_m, height_m)
    top = z_bottom_m + height_m if top_m is None else float(top_m)
    d_at_top = float(cone_diameter_m(top, d_bottom_m, d_top_m, z_bottom_m, height_m))
    if not top > z_bottom_m or not d_at_top > 0:
        raise ConfigError(f"shaft top_m = {top!r} gives a diameter {d_at_top!r} m there; allowed: top_m > "
                          f"{z_bottom_m!r} with a diameter in (0, inf)")
    return [Plane((center_m[0], center_m[1], z_bottom_m), (0.0, 0.0, 1.0)),
            Frustum(0.5 * d_bottom_m, 0.5 * d_at_top, z_bottom_m, top, tuple(center_m))]
