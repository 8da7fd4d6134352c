"""Structured Cartesian finite-volume grid over a box.

Cells are indexed ``[i, j, k]`` along x, y, z with uniform spacing per axis.
Velocities live on the faces normal to their component (staggered), so the
x-velocity array has shape ``(nx + 1, ny, nz)``, and so on. Curved walls
(a vertical cylinder) are a boolean cell mask: masked cells are solid wall,
carry no flow, and every face touching one is a no-slip, adiabatic wall.

Each of the six box sides carries one `Patch`: ``inlet`` (given normal
velocity into the domain and temperature), ``outlet`` (given static pressure;
zero-gradient velocity and temperature, backflow enters at the patch
temperature and, with ``backflow = 'total_pressure'``, from rest at the given
pressure), ``wall`` (no-slip, adiabatic) or ``symmetry`` (zero normal
velocity, zero shear, adiabatic).
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from cdmelt.toolkit.errors import ConfigError

AXES = "xyz"
SIDES = ("x-", "x+", "y-", "y+", "z-", "z+")
PATCH_KINDS = ("inlet", "outlet", "wall", "symmetry")
BACKFLOW = ("static", "total_pressure")
T_REF_K = 298.15
"""Enthalpy reference temperature (thesis Eq. 4)."""


@dataclass(frozen=True)
class Patch:
    """Boundary condition on one side of the box.

    Parameters
    ----------
    kind : str
        'inlet', 'outlet', 'wall' or 'symmetry'.
    velocity_m_s : float
        Inlet only: phase velocity normal to the side, positive into the domain [m/s].
    T_K : float
        Inlet temperature, or the temperature of backflow at an outlet [K].
    p_Pa : float
        Outlet only: static pressure [Pa].
    backflow : str
        Outlet only: the pressure that fluid entering through the outlet sees. 'static': ``p_Pa``, as
        fluid leaving does; 'total_pressure': the fluid comes from rest outside, so ``p_Pa`` is its total
        pressure and the face's static pressure p_Pa - rho u^2 / 2 (the convention of Fluent's pressure
        outlet). The second resists backflow as the square of its speed, which damps a recirculation
        that reaches the outlet (`fluids.momentum.assemble_component`).
    """

    kind: str
    velocity_m_s: float = 0.0
    T_K: float = T_REF_K
    p_Pa: float = 0.0
    backflow: str = "static"

    def __post_init__(self):
        if self.kind not in PATCH_KINDS:
            raise ConfigError(f"patch kind = {self.kind!r}; allowed: {PATCH_KINDS}")
        if self.kind != "inlet" and self.velocity_m_s != 0.0:
            raise ConfigError(f"patch velocity_m_s = {self.velocity_m_s} is only allowed on an inlet, not a {self.kind}")
        if self.backflow not in BACKFLOW:
            raise ConfigError(f"patch backflow = {self.backflow!r}; allowed: {BACKFLOW}")
        if self.kind != "outlet" and self.backflow != "static":
            raise ConfigError(f"patch backflow = {self.backflow!r} is only allowed on an outlet, not a {self.kind}")

    @property
    def carries_flow(self) -> bool:
        return self.kind in ("inlet", "outlet")


_SL_MEMO: dict = {}


def sl(axis: int, s, ndim: int = 3) -> tuple:
    """Index tuple selecting ``s`` along ``axis`` and everything elsewhere (slices memoised: the fluid step
    asks for the same few hundred thousands of times)."""
    key = (axis, s.start, s.stop, s.step, ndim) if type(s) is slice else None
    idx = _SL_MEMO.get(key) if key is not None else None
    if idx is None:
        idx = [slice(None)] * ndim
        idx[axis] = s
        idx = tuple(idx)
        if key is not None:
            _SL_MEMO[key] = idx
    return idx


def side_name(axis: int, hi: bool) -> str:
    return f"{AXES[axis]}{'+' if hi else '-'}"


@dataclass
class Grid:
    """Uniform Cartesian grid over ``[origin, origin + lengths]``.

    Parameters
    ----------
    shape : tuple of int
        Cells (nx, ny, nz), each >= 1.
    lengths_m : tuple of float
        Box edge lengths (Lx, Ly, Lz) [m], > 0.
    origin_m : tuple of float
        Lower corner [m].
    patches : dict
        Side name ('x-', ..., 'z+') -> `Patch`; sides not given are walls.
    solid_mask : ndarray of bool, optional
        Cells that are solid wall (outside a curved boundary).
    """

    shape: tuple[int, int, int]
    lengths_m: tuple[float, float, float]
    origin_m: tuple[float, float, float] = (0.0, 0.0, 0.0)
    patches: dict[str, Patch] = field(default_factory=dict)
    solid_mask: np.ndarray | None = None

    def __post_init__(self):
        self.shape = tuple(int(n) for n in self.shape)
        if len(self.shape) != 3 or min(self.shape) < 1:
            raise ConfigError(f"grid shape = {self.shape}; need three cell counts >= 1")
        if len(self.lengths_m) != 3 or min(self.lengths_m) <= 0:
            raise ConfigError(f"grid lengths_m = {self.lengths_m}; need three lengths > 0 m")
        unknown = set(self.patches) - set(SIDES)
        if unknown:
            raise ConfigError(f"patches name sides {sorted(unknown)}; allowed: {SIDES}")
        self.patches = {s: self.patches.get(s, Patch("wall")) for s in SIDES}
        if self.solid_mask is None:
            self.solid_mask = np.zeros(self.shape, bool)
        self.solid_mask = np.asarray(self.solid_mask, bool)
        if self.solid_mask.shape != self.shape:
            raise ConfigError(f"solid_mask shape {self.solid_mask.shape} != grid shape {self.shape}")
        self.h = np.array(self.lengths_m, float) / np.array(self.shape)
        self._cell_volume_m3 = float(np.prod(self.h))
        self._face_area_m2 = tuple(float(np.prod(self.h) / self.h[a]) for a in range(3))

    @property
    def fluid(self) -> np.ndarray:
        """Cells open to the fluid."""
        return ~self.solid_mask

    @property
    def cell_volume_m3(self) -> float:
        return self._cell_volume_m3

    def face_area_m2(self, axis: int) -> float:
        """Area of a face normal to ``axis``."""
        return self._face_area_m2[axis]

    def face_shape(self, axis: int) -> tuple[int, int, int]:
        s = list(self.shape)
        s[axis] += 1
        return tuple(s)

    def centers_m(self, axis: int) -> np.ndarray:
        return self.origin_m[axis] + (np.arange(self.shape[axis]) + 0.5) * self.h[axis]

    def faces_m(self, axis: int) -> np.ndarray:
        return self.origin_m[axis] + np.arange(self.shape[axis] + 1) * self.h[axis]

    def patch(self, axis: int, hi: bool) -> Patch:
        return self.patches[side_name(axis, hi)]

    def face_open(self, axis: int) -> np.ndarray:
        """Faces normal to ``axis`` through which fluid may flow (interior between fluid cells, inlets, outlets)."""
        f = self.fluid
        pad = np.concatenate([f[sl(axis, slice(0, 1))] & self.patch(axis, False).carries_flow,
                              f[sl(axis, slice(None, -1))] & f[sl(axis, slice(1, None))],
                              f[sl(axis, slice(-1, None))] & self.patch(axis, True).carries_flow], axis=axis)
        return pad

    def has_pressure_patch(self) -> bool:
        return any(p.kind == "outlet" for p in self.patches.values())


def cylinder_mask(grid: Grid, diameter_m: float, axis: int = 2, center_m=None) -> np.ndarray:
    """Cells whose centre lies outside a cylinder along ``axis`` (True = solid wall).

    Parameters
    ----------
    grid : Grid
    diameter_m : float
        Cylinder diameter [m], > 0.
    axis : int
        Axis of the cylinder (2 = z, vertical).
    center_m : pair of float, optional
        Centre in the two other coordinates [m]; default: the box centre.
    """
    if diameter_m <= 0:
        raise ConfigError(f"cylinder diameter_m = {diameter_m}; must be > 0")
    a, b = [ax for ax in range(3) if ax != axis]
    if center_m is None:
        center_m = (grid.origin_m[a] + 0.5 * grid.lengths_m[a], grid.origin_m[b] + 0.5 * grid.lengths_m[b])
    ca, cb = np.meshgrid(grid.centers_m(a), grid.centers_m(b), indexing="ij")
    outside = (ca - center_m[0]) ** 2 + (cb - center_m[1]) ** 2 > (0.5 * diameter_m) ** 2
    shape2 = [1, 1, 1]
    shape2[a], shape2[b] = grid.shape[a], grid.shape[b]
    return np.broadcast_to(outside.reshape(shape2), grid.shape).copy()
