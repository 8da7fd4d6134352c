"""Analytic walls for the DEM: planes and the inside of vertical frusta.

A wall is a row of `kinds` (PLANE or FRUSTUM) and a row of six parameters (and
three derived ones, `PARAM_COLUMNS`):

- PLANE: a point (px, py, pz) and the unit normal (nx, ny, nz) pointing into the
  domain. Infinite; a particle touches it while its centre is less than one radius
  in front of it and not more than one radius behind it.
- FRUSTUM: the inside of a truncated cone about a vertical axis through (cx, cy),
  between z_min and z_max, with radius r_bottom at z_min and r_top at z_max. Equal
  radii make the inside of a vertical cylinder; the gasifier shaft is a frustum.
  The end faces are open: outside [z_min, z_max] (measured at the contact point)
  the wall does not act, so particles may leave there.

`wall_contact_nb` returns the overlap and the unit normal from the particle
centre towards the wall, the same convention as e_12 of a particle pair (toolkit
contact module), so one contact law serves pairs and walls.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit

from cdmelt.toolkit.errors import ConfigError

PLANE = 0
FRUSTUM = 1


@dataclass(frozen=True)
class Plane:
    """Infinite plane through `point_m` with unit normal `normal` into the domain."""

    point_m: tuple[float, float, float]
    normal: tuple[float, float, float]

    def row(self):
        n = np.asarray(self.normal, dtype=float)
        size = np.linalg.norm(n)
        if not size > 0:
            raise ConfigError(f"Plane normal = {self.normal!r} must be a non-zero vector")
        return PLANE, (*map(float, self.point_m), *(n / size))


@dataclass(frozen=True)
class Frustum:
    """Inside of a vertical truncated cone (a cylinder when the radii are equal)."""

    r_bottom_m: float
    r_top_m: float
    z_min_m: float
    z_max_m: float
    centre_m: tuple[float, float] = (0.0, 0.0)

    def row(self):
        if not (self.r_bottom_m > 0 and self.r_top_m > 0):
            raise ConfigError(f"Frustum radii ({self.r_bottom_m!r}, {self.r_top_m!r}) must be > 0")
        if not self.z_max_m > self.z_min_m:
            raise ConfigError(f"Frustum z_max_m = {self.z_max_m!r} must exceed z_min_m = {self.z_min_m!r}")
        return FRUSTUM, (*map(float, self.centre_m), float(self.z_min_m), float(self.z_max_m),
                         float(self.r_bottom_m), float(self.r_top_m))


def Cylinder(radius_m, z_min_m, z_max_m, centre_m=(0.0, 0.0)):
    """Inside of a vertical cylinder: a `Frustum` with equal radii."""
    return Frustum(radius_m, radius_m, z_min_m, z_max_m, centre_m)


#: Columns of a packed wall row: the six parameters, then (FRUSTUM) the unit meridian tangent
#: (t_r, t_z) and the slant length, computed once as `wall_contact_nb` would per contact.
PARAM_COLUMNS = 9


def _frustum_tangent(r_bottom, r_top, z_min, z_max):
    """(t_r, t_z, length) of the segment (r_bottom, z_min)-(r_top, z_max), the operations of the kernel."""
    tr = r_top - r_bottom
    tz = z_max - z_min
    length = math.sqrt(tr * tr + tz * tz)
    return tr / length, tz / length, length


def pack_walls(walls):
    """Walls as numba-ready arrays: kinds (W,) int32 and params (W, PARAM_COLUMNS) float64."""
    rows = [w.row() for w in walls]
    kinds = np.array([k for k, _ in rows], dtype=np.int32)
    params = np.zeros((len(rows), PARAM_COLUMNS))
    for w, (kind, p) in enumerate(rows):
        params[w, :6] = p
        if kind == FRUSTUM:
            params[w, 6:] = _frustum_tangent(p[4], p[5], p[2], p[3])
    return kinds, params


def walls_from_geometry(geometry, height_m=None):
    """Walls of a scene geometry with an open top (particles are poured in from above).

    box [Lx, Ly, Lz]: floor and four side planes, corner at the origin; cylinder
    [diameter, height]: floor z = 0 and the mantle, axis through the origin; shaft
    [bottom diameter, top diameter, height]: floor and a frustum. `height_m`
    extends the mantle above the scene's height (room for pouring).
    """
    size = geometry.size_m
    if geometry.flow_axis != "z":
        raise ConfigError(f"geometry.flow_axis = {geometry.flow_axis!r}: the DEM walls are built for 'z' (vertical)")
    floor = Plane((0.0, 0.0, 0.0), (0.0, 0.0, 1.0))
    if geometry.shape == "box":
        lx, ly, lz = size
        return [floor, Plane((0, 0, 0), (1, 0, 0)), Plane((lx, 0, 0), (-1, 0, 0)),
                Plane((0, 0, 0), (0, 1, 0)), Plane((0, ly, 0), (0, -1, 0))]
    if geometry.shape == "cylinder":
        d, h = size
        return [floor, Cylinder(0.5 * d, 0.0, max(h, height_m or 0.0))]
    if geometry.shape == "shaft":
        d_bottom, d_top, h = size
        top = max(h, height_m or 0.0)
        r_top = 0.5 * d_bottom + (0.5 * d_top - 0.5 * d_bottom) * top / h
        return [floor, Frustum(0.5 * d_bottom, r_top, 0.0, top)]
    raise ConfigError(f"geometry.shape = {geometry.shape!r} has no DEM walls; choices: box, cylinder, shaft")


@njit(cache=True, inline="always")
def wall_contact_nb(kind, p, x, y, z, radius):
    """Overlap with one wall and the unit normal from the centre towards the wall.

    Returns (overlap [m], nx, ny, nz); overlap <= 0 means no contact.
    """
    if kind == PLANE:
        dist = (x - p[0]) * p[3] + (y - p[1]) * p[4] + (z - p[2]) * p[5]
        if dist <= -radius:
            return 0.0, 0.0, 0.0, 0.0
        return radius - dist, -p[3], -p[4], -p[5]
    # FRUSTUM: work in the meridian half-plane (rho, z); the wall is the segment
    # A = (r_bottom, z_min) to B = (r_top, z_max), the inside faces the axis.
    dx = x - p[0]
    dy = y - p[1]
    rho = math.sqrt(dx * dx + dy * dy)
    ex = 1.0  # on the axis every direction is closest: take +x
    ey = 0.0
    if rho > 0.0:
        ex = dx / rho
        ey = dy / rho
    tr = p[6]  # unit tangent and slant length, packed by `pack_walls`
    tz = p[7]
    length = p[8]
    # inward normal in the meridian plane: (-tz, tr); distance of the centre inside.
    dist = -(rho - p[4]) * tz + (z - p[2]) * tr
    # contact point on the cone, tested against the open ends
    along = (rho - p[4]) * tr + (z - p[2]) * tz
    if along < 0.0 or along > length or dist <= -radius:
        return 0.0, 0.0, 0.0, 0.0
    # normal from the centre towards the wall = minus the inward normal
    return radius - dist, tz * ex, tz * ey, -tr
