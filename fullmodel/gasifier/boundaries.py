"""Where gas enters and heat leaves a reacting bed: gas sources in cells (tuyeres) and the wall loss."""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from cdmelt.toolkit.errors import ConfigError

from ..fluids.gas import composition_vector


@dataclass(frozen=True)
class GasSource:
    """Gas entering through cells (a tuyere on a wall): a mass source in ``cells`` at ``T_K``.

    ``mass_rate_kg_s`` >= 0 is spread over the cells by volume; ``mass_fractions`` species -> Y.
    """

    name: str
    cells: np.ndarray
    mass_rate_kg_s: float
    mass_fractions: dict
    T_K: float

    def __post_init__(self):
        if not (self.mass_rate_kg_s >= 0.0 and math.isfinite(self.mass_rate_kg_s)):
            raise ConfigError(f"gas source {self.name}: mass_rate_kg_s = {self.mass_rate_kg_s!r} is outside the "
                              f"allowed range [0, inf)")
        if not np.any(self.cells):
            raise ConfigError(f"gas source {self.name}: no cells")
        composition_vector(self.mass_fractions, f"gas source {self.name}: mass_fractions")


@dataclass(frozen=True)
class WallLoss:
    """Heat lost through the lateral walls to the ambient: q = U A (T_gas - T_ambient) per wall face."""

    U_W_m2K: float
    T_ambient_K: float = 300.0
    area_m2: np.ndarray | None = field(default=None, compare=False)
    """Wall area of each cell [m2] (grid shape); None: the cells' lateral wall faces (`lateral_wall_area_m2`)."""

    def __post_init__(self):
        if not self.U_W_m2K >= 0.0:
            raise ConfigError(f"wall loss U_W_m2K = {self.U_W_m2K!r} is outside the allowed range [0, inf)")


def lateral_wall_area_m2(grid) -> np.ndarray:
    """Per fluid cell, the area of its x and y faces that are walls (a wall patch or a non-fluid neighbour) [m2]."""
    area = np.zeros(grid.shape)
    fluid = grid.fluid
    for a in (0, 1):
        face = grid.cell_volume_m3 / grid.h[a]
        padded = np.pad(fluid, [(1, 1) if i == a else (0, 0) for i in range(3)], constant_values=False)
        for hi, side in ((False, "-"), (True, "+")):
            nb = np.take(padded, np.arange(2, fluid.shape[a] + 2) if hi else np.arange(0, fluid.shape[a]), axis=a)
            wall_patch = grid.patches[f"{'xyz'[a]}{side}"].kind == "wall"
            edge = np.zeros(fluid.shape, bool)
            idx = [slice(None)] * 3
            idx[a] = -1 if hi else 0
            edge[tuple(idx)] = True
            is_wall = fluid & ((~nb & ~edge) | (edge & wall_patch))
            area += np.where(is_wall, face, 0.0)
    return area


__all__ = ["GasSource", "WallLoss", "lateral_wall_area_m2"]
