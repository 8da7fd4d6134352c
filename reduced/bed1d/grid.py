"""Axial cells and layers of the 1D packed bed.

The bed is a column of cross-section ``area_m2`` along the flow, built from
layers listed from the inlet on (for a vertical bed: from the bottom up). Each
layer gets a whole number of cells, in proportion to its height (largest
remainder, at least one), so that **every cell holds exactly one layer** and
layer interfaces are cell faces. Cells of one layer have equal height; cells
of different layers may differ. This keeps one solid class per cell (no mixing
rule for the drag or the heat exchange of a cell that straddles two layers),
and it makes the pressure drop of a non-melting bed the exact sum of the
layers' Ergun drops.

Scenes without a ``[bed]`` section (the ice bed of thesis §4.3) are read as one
layer spread over the whole domain along ``geometry.flow_axis``: the void
fraction is what the declared solid volume leaves of the domain volume, and
the superficial velocity is the inlet velocity over the whole cross-section.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from cdmelt.toolkit import derived
from cdmelt.toolkit.errors import ConfigError


@dataclass(frozen=True)
class LayerSpec:
    """One layer of the bed: a solid class filling a height at a void fraction."""

    label: str            # unique name, e.g. "layer1_wax"
    solid: str            # solid class name in the scene
    height_m: float
    void_fraction: float


@dataclass(frozen=True)
class BedGeometry:
    """Cross-section, layers, and the heights of the pressure probe and the liquid outlet."""

    area_m2: float
    layers: tuple[LayerSpec, ...]
    pressure_probe_height_m: float | None = None
    liquid_outlet_height_m: float = 0.0

    @property
    def height_m(self) -> float:
        return sum(layer.height_m for layer in self.layers)


@dataclass(frozen=True)
class Grid:
    """Axial finite-volume cells; index 0 at the inlet (bottom).

    Attributes
    ----------
    z_faces_m : ndarray, shape (N + 1,)
        Face positions from the inlet [m].
    layer_of_cell : ndarray of int, shape (N,)
        Index into ``BedGeometry.layers`` of the layer each cell belongs to.
    area_m2 : float
        Cross-section [m^2].
    """

    z_faces_m: np.ndarray
    layer_of_cell: np.ndarray
    area_m2: float

    @property
    def n_cells(self) -> int:
        return self.layer_of_cell.size

    @property
    def dz_m(self) -> np.ndarray:
        return np.diff(self.z_faces_m)

    @property
    def z_centres_m(self) -> np.ndarray:
        return 0.5 * (self.z_faces_m[1:] + self.z_faces_m[:-1])

    @property
    def volume_m3(self) -> np.ndarray:
        return self.area_m2 * self.dz_m

    def cells_of_layer(self, j: int) -> np.ndarray:
        return np.flatnonzero(self.layer_of_cell == j)

    def liquid_outlet_face(self, height_m: float) -> int:
        """Face through which the liquid leaves: the top face of the highest cell whose centre is
        below ``height_m`` (the thesis removes liquid in the cells below 0.03 m), else the inlet face 0."""
        below = np.flatnonzero(self.z_centres_m < height_m)
        return int(below[-1] + 1) if below.size else 0


def cells_per_layer(heights_m, n_cells: int) -> np.ndarray:
    """Whole cells per layer in proportion to height: largest remainder, at least one each."""
    heights = np.asarray(heights_m, dtype=float)
    if n_cells < heights.size:
        raise ConfigError(f"numerics.bed_cells = {n_cells} is fewer than the {heights.size} layers of the bed; "
                          f"give at least {heights.size}")
    share = n_cells * heights / heights.sum()
    counts = np.maximum(np.floor(share).astype(int), 1)
    while counts.sum() < n_cells:
        counts[np.argmax(share - counts)] += 1
    while counts.sum() > n_cells:
        spare = np.where(counts > 1, counts - share, -np.inf)
        counts[np.argmax(spare)] -= 1
    return counts


def make_grid(bed: BedGeometry, n_cells: int) -> Grid:
    """Layer-aligned cells over the bed height (see the module docstring)."""
    counts = cells_per_layer([layer.height_m for layer in bed.layers], n_cells)
    faces = [0.0]
    owner = []
    for j, (layer, n) in enumerate(zip(bed.layers, counts)):
        z0 = faces[-1]
        faces.extend(z0 + layer.height_m * np.arange(1, n + 1) / n)
        owner.extend([j] * n)
    return Grid(np.asarray(faces), np.asarray(owner, dtype=np.int64), bed.area_m2)


def bed_geometry(scene) -> BedGeometry:
    """The bed of a scene: its ``[bed]`` layers, or one layer spread over the domain."""
    if scene.bed is not None:
        layers = tuple(LayerSpec(f"layer{j}_{layer.solid}", layer.solid, layer.height_m, layer.void_fraction)
                       for j, layer in enumerate(scene.bed.layers))
        return BedGeometry(math.pi * scene.bed.diameter_m**2 / 4.0, layers,
                           scene.bed.pressure_probe_height_m, scene.bed.liquid_outlet_height_m)
    return _spread_bed(scene)


def _spread_bed(scene) -> BedGeometry:
    geo = scene.geometry
    if geo is None or len(scene.solids) != 1:
        raise ConfigError("bed1d needs a [bed] section, or a [geometry] and exactly one solid class to spread "
                          f"over it; the scene has geometry {geo is not None} and {len(scene.solids)} classes")
    if geo.shape == "box":
        axis = "xyz".index(geo.flow_axis)
        length = geo.size_m[axis]
        area = math.prod(s for k, s in enumerate(geo.size_m) if k != axis)
    elif geo.shape == "cylinder":
        if geo.flow_axis != "z":
            raise ConfigError(f"geometry.flow_axis = {geo.flow_axis!r}: a cylinder is read along its axis 'z'")
        area, length = math.pi * geo.size_m[0] ** 2 / 4.0, geo.size_m[1]
    else:
        raise ConfigError(f"geometry.shape = {geo.shape!r}: bed1d spreads a bed over a 'box' or a 'cylinder'")
    s = scene.solids[0]
    solid_volume = s.count * derived.parcel_factor(s) * math.pi * s.diameter_m**3 / 6.0
    eps = 1.0 - solid_volume / (area * length)
    if not 0.2 <= eps <= 0.95:
        raise ConfigError(f"solids[0] ({s.name}): {s.count} particles of {s.diameter_m} m spread over the "
                          f"domain of geometry.size_m = {list(geo.size_m)} ({area * length:.4g} m3) give void "
                          f"fraction {eps:.4g}, outside [0.2, 0.95]")
    return BedGeometry(area, (LayerSpec(f"layer0_{s.name}", s.name, length, eps),))
