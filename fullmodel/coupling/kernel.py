"""Particle-to-cell mapping kernels (thesis §3.2.3, §4.2.3).

A kernel is a sparse matrix W (particles x cells): particle i puts the fraction
W[i, c] of anything it carries (volume, drag coefficient, melt mass ...) into
cell c, and sees a cell field f as (W f)[i]. Each row sums to one over the
fluid cells, so a deposit conserves its total to round-off, and because
sampling uses the same W, what the fluid gives a particle and what the particle
gives the fluid are equal and opposite (sum_i a_i (W f)_i = sum_c (W^T a)_c f_c).

Two kernels:

``cell``
    The whole particle goes to the cell holding its centre (the plain CFD-DEM
    mapping; needs cells >= 1.63 particle diameters, thesis §3.2.3). A centre
    in a masked (wall) cell goes to the nearest fluid cell.
``gaussian``
    The particle is spread with an isotropic Gaussian of standard deviation
    sigma centred on it, integrated exactly over each cell (a product of erf
    differences per axis), cut at 3 sigma and renormalised over the fluid
    cells of the box, so cells beyond a wall or outside the box get nothing
    and lose nothing. The bandwidth is

        sigma = max(dx / sqrt(2 a), d / sqrt(2 pi)),

    with a the Gaussian factor (thesis §4.2.3: 6), dx the cell length scale
    (cube root of the cell volume) and d the particle diameter given to
    `make_kernel`.

    The first term is the form of the Gaussian node-averaging kernel the thesis
    used in Fluent, W ~ exp(-a r^2 / dx^2), whose "Gaussian factor" a shrinks the
    kernel as it grows: sigma^2 = dx^2 / (2 a). With a = 6 this is
    sigma = dx / sqrt(12), the standard deviation of a position spread
    uniformly over one cell, so for cells larger than the particles the
    Gaussian kernel has the reach of the cell kernel but is smooth.

    The second term is what lets the cell be smaller than the particle
    (cell-to-particle ratio < 1, thesis §4.2.3). A Gaussian of volume V_p has
    the peak density V_p / (2 pi sigma^2)^(3/2); with sigma = d / sqrt(2 pi)
    that is V_p / d^3 = pi / 6, the solid fraction of the sphere in the cube
    it fits in. So however fine the grid, a lone particle never shows a
    solid fraction above 0.52 (less on a grid, which averages over cells),
    whereas the cell kernel overfills its cell once d > (6/pi)^(1/3) dx =
    1.24 dx, and a Gaussian on the cell scale alone (77 % in the own cell for
    a centred particle) once d > 1.35 dx. For a = 6 the particle term takes
    over below dx / d = sqrt(a / pi) = 1.38.

    At the faces of the box the cut-off share is renormalised into the cells
    inside (no mirror image), so a uniform bed reads about 2 % off its mean
    solid fraction in the two cells next to a face (fixed-bed test), while
    the total is kept exactly.
"""
from __future__ import annotations

import math

import numpy as np
import scipy.sparse as sp
from numba import njit
from scipy.spatial import cKDTree

from cdmelt.toolkit.errors import ConfigError

from ..grid import Grid

KERNELS = ("cell", "gaussian")
CUTOFF_SIGMAS = 3.0
"""The Gaussian is cut at this many standard deviations (then renormalised)."""


@njit(cache=True)
def _gaussian_weights(x, origin, h, shape, fluid_flat, sigma, span):
    """COO triplets of the cell-integrated, cut and renormalised Gaussian.

    `span` cells per axis at most; rows of particles that reach no fluid cell
    are left empty (weight sum 0) for the caller to resolve.
    """
    n = x.shape[0]
    cap = span * span * span
    rows = np.empty(n * cap, np.int64)
    cols = np.empty(n * cap, np.int64)
    vals = np.empty(n * cap)
    lo = np.empty(3, np.int64)
    cnt = np.empty(3, np.int64)
    w1 = np.zeros((3, span))
    inv = 1.0 / (sigma * math.sqrt(2.0))
    m = 0
    for i in range(n):
        for a in range(3):
            u = (x[i, a] - origin[a]) / h[a]
            first = max(int(math.floor(u - CUTOFF_SIGMAS * sigma / h[a])), 0)
            last = min(int(math.floor(u + CUTOFF_SIGMAS * sigma / h[a])), shape[a] - 1)
            lo[a] = first
            cnt[a] = last - first + 1
            for k in range(cnt[a]):
                edge = origin[a] + (first + k) * h[a]
                w1[a, k] = 0.5 * (math.erf((edge + h[a] - x[i, a]) * inv) - math.erf((edge - x[i, a]) * inv))
        start = m
        total = 0.0
        for p in range(cnt[0]):
            for q in range(cnt[1]):
                for r in range(cnt[2]):
                    c = ((lo[0] + p) * shape[1] + lo[1] + q) * shape[2] + lo[2] + r
                    if not fluid_flat[c]:
                        continue
                    w = w1[0, p] * w1[1, q] * w1[2, r]
                    if w <= 0.0:
                        continue
                    rows[m] = i
                    cols[m] = c
                    vals[m] = w
                    total += w
                    m += 1
        if total > 0.0:
            for k in range(start, m):
                vals[k] /= total
    return rows[:m], cols[:m], vals[:m]


class Kernel:
    """Mapping between particles and the cells of a `Grid` (see the module docstring).

    Build with `make_kernel`. `matrix`, `deposit` and `sample` take the particle
    centres [m]; the matrix of the last positions is kept, so several deposits
    at the same positions build it once.
    """

    def __init__(self, grid: Grid, name: str, sigma_m: float | None):
        self.grid = grid
        self.name = name
        self.sigma_m = sigma_m
        self.n_cells = int(np.prod(grid.shape))
        self._fluid_flat = np.ascontiguousarray(grid.fluid.ravel())
        if not self._fluid_flat.any():
            raise ConfigError("the grid has no fluid cell: every cell is masked")
        centres = np.stack(np.meshgrid(*[grid.centers_m(a) for a in range(3)], indexing="ij"), axis=-1)
        self._fluid_index = np.flatnonzero(self._fluid_flat)
        self._fluid_tree = cKDTree(centres.reshape(-1, 3)[self._fluid_index])
        self._cached_x = None
        self._cached_W = None

    def _positions(self, x_m) -> np.ndarray:
        x = np.ascontiguousarray(np.asarray(x_m, dtype=float).reshape(-1, 3))
        lo = np.asarray(self.grid.origin_m, float)
        hi = lo + np.asarray(self.grid.lengths_m, float)
        outside = ~np.all((x >= lo) & (x <= hi), axis=1)
        if np.any(outside):
            i = int(np.flatnonzero(outside)[0])
            raise ConfigError(f"particle {i} at x_m = {x[i].tolist()} is outside the grid box {lo.tolist()} .. "
                              f"{hi.tolist()} ({int(outside.sum())} particle(s) outside)")
        return x

    def _nearest_fluid_cell(self, x: np.ndarray) -> np.ndarray:
        return self._fluid_index[self._fluid_tree.query(x)[1]]

    def _containing_cell(self, x: np.ndarray) -> np.ndarray:
        g = self.grid
        ijk = np.floor((x - np.asarray(g.origin_m)) / g.h).astype(np.int64)
        ijk = np.clip(ijk, 0, np.array(g.shape) - 1)
        return np.ravel_multi_index(tuple(ijk.T), g.shape)

    def matrix(self, x_m) -> sp.csr_matrix:
        """W, (n_particles, n_cells) CSR, cells in C order of `grid.shape`; rows sum to 1 over fluid cells.

        Raises ConfigError for a particle centre outside the grid box.
        """
        x = self._positions(x_m)
        if self._cached_x is not None and np.array_equal(x, self._cached_x):
            return self._cached_W
        n = x.shape[0]
        if self.name == "cell":
            cell = self._containing_cell(x)
            walled = ~self._fluid_flat[cell]
            if np.any(walled):
                cell[walled] = self._nearest_fluid_cell(x[walled])
            W = sp.csr_matrix((np.ones(n), (np.arange(n), cell)), shape=(n, self.n_cells))
        else:
            g = self.grid
            span = int(np.max(np.ceil(2.0 * CUTOFF_SIGMAS * self.sigma_m / g.h))) + 1
            rows, cols, vals = _gaussian_weights(x, np.asarray(g.origin_m, float), g.h, np.array(g.shape, np.int64),
                                                 self._fluid_flat, self.sigma_m, span)
            W = sp.csr_matrix((vals, (rows, cols)), shape=(n, self.n_cells))
            empty = np.flatnonzero(np.diff(W.indptr) == 0)
            if empty.size:  # reaches no fluid cell within the cut-off: all to the nearest fluid cell
                extra = sp.csr_matrix((np.ones(empty.size), (empty, self._nearest_fluid_cell(x[empty]))),
                                      shape=(n, self.n_cells))
                W = (W + extra).tocsr()
        self._cached_x, self._cached_W = x.copy(), W
        return W

    def deposit(self, x_m, values) -> np.ndarray:
        """Per-particle totals (n,) or (n, k) -> per-cell totals, shape grid.shape (+ (k,)); the sum is kept."""
        W = self.matrix(x_m)
        v = np.asarray(values, dtype=float)
        if v.shape[0] != W.shape[0]:
            raise ConfigError(f"values has {v.shape[0]} rows for {W.shape[0]} particles")
        return np.asarray(W.T @ v).reshape(self.grid.shape + v.shape[1:])

    def sample(self, x_m, cell_field) -> np.ndarray:
        """Cell field, shape grid.shape (+ (k,)) -> values at the particles (n,) (+ (k,)), W @ field."""
        W = self.matrix(x_m)
        f = np.asarray(cell_field, dtype=float)
        if f.shape[:3] != self.grid.shape:
            raise ConfigError(f"cell_field has shape {f.shape}; expected {self.grid.shape} (+ trailing axes)")
        return np.asarray(W @ f.reshape(self.n_cells, -1)).reshape((W.shape[0],) + f.shape[3:])


def make_kernel(grid: Grid, name: str, gaussian_factor: float = 6.0, particle_diameter_m: float | None = None):
    """The mapping kernel `name` ('cell' | 'gaussian', scene.grid.kernel) on `grid`.

    Parameters
    ----------
    grid : Grid
    name : str
        'cell' or 'gaussian'.
    gaussian_factor : float
        Gaussian factor a [-], > 0 (scene.grid.gaussian_factor; thesis §4.2.3: 6):
        sigma = dx / sqrt(2 a) on the cell length scale dx.
    particle_diameter_m : float, optional
        Largest DEM (parcel) diameter d [m], > 0: sigma is at least d / sqrt(2 pi),
        which keeps a particle larger than the cells from overfilling one cell
        (module docstring). Without it the bandwidth follows the cells only.
    """
    if name not in KERNELS:
        raise ConfigError(f"kernel = {name!r}; allowed: {KERNELS}")
    if not gaussian_factor > 0:
        raise ConfigError(f"gaussian_factor = {gaussian_factor!r} is outside the allowed range (0, inf)")
    if particle_diameter_m is not None and not particle_diameter_m > 0:
        raise ConfigError(f"particle_diameter_m = {particle_diameter_m!r} is outside the allowed range (0, inf)")
    if name == "cell":
        return Kernel(grid, name, None)
    dx = grid.cell_volume_m3 ** (1.0 / 3.0)
    sigma = dx / math.sqrt(2.0 * gaussian_factor)
    if particle_diameter_m is not None:
        sigma = max(sigma, particle_diameter_m / math.sqrt(2.0 * math.pi))
    return Kernel(grid, name, sigma)
