r"""Radiation between the particles of neighbouring cells: the 1D gasifier's effective radiative
conductivity of the bed (Breitbach and Barthels 1980) applied on the fluid grid, implicit, conservative.

Cell fields. Each particle's heat capacity C_p [J/K], solid volume N_p pi d^3 / 6 and constituent
moments N_p d^2, N_p d^3 go to the cells through the mapping W (a coupling `Kernel`'s matrix, or one
cell per particle): C_c = W^T C_p, the heat-capacity-weighted mean temperature T_c = W^T (C_p T_p) / C_c,
the solid fraction alpha_c = W^T V_p / V and the Sauter-mean constituent diameter
d_c = W^T (N_p d^3) / W^T (N_p d^2). Cells with C_c = 0 hold no particles and take no part.

Cell conductivity. k_c = f_c k_rad(T_c, d_c, eps_c, e, k_s) with k_rad
`toolkit.correlations.breitbach_barthels_conductivity_W_mK` (radiation through the voids and between
particle surfaces, in series with conduction through the particles) and

    eps_c = clip(1 - alpha_c, VOIDAGE_DENSEST, voidage_max),
    f_c   = min(1, alpha_c / (1 - voidage_max)).

A cell at least as dense as ``voidage_max`` is packed bed at its own voidage (held at the densest
packing of spheres where a kernel reads it denser). A looser cell is read as the share f_c of packed
bed at ``voidage_max`` beside empty space, side by side across the face (parallel): its conductivity
falls with its solid and vanishes as the cell empties. The correlation itself grows without bound as
eps -> 1 (as (1 - eps)^(-11/18)), which would let a few particles at the bed's fringe exchange more than
a packed bed.

Faces. Two adjacent cells that both hold particles exchange through G = A / (h/(2 k_i) + h/(2 k_j)) =
(A / h) 2 k_i k_j / (k_i + k_j), the two half-cells in series (the harmonic mean of the cells' k; the
1D gasifier's face, `reduced.gasifier1d.conduction`). With ``wall_T_K`` given, a bed cell exchanges
with each wall face it touches (a box side of patch kind 'wall', or a masked cell) through
G_w = 2 k_c A / h at the wall temperature; inlet, outlet and symmetry sides exchange nothing, nor do
walls without ``wall_T_K``.

Step. k is taken at the step's start (lagged); the cell temperatures take backward Euler,

    C_c (T_c' - T_c) / dt = sum_faces G (T_n' - T_c') + G_w (T_w - T_c'),

one sparse solve over the bed cells (direct, or conjugate gradients on a large bed). The matrix is a
symmetric M-matrix, so the step is stable for any dt and monotone: no cell leaves the range of the old
cell temperatures (and the wall's), to the solve's round-off. The heat cell c receives,
Q_c = dt [sum_faces G (T_n' - T_c') + G_w (T_w - T_c')], is summed face by face, so what a cell gives
its neighbour the neighbour receives and sum_c Q_c is the walls' heat to round-off. Q_c goes to the
particles by heat capacity, Q_p = C_p sum_c W_pc Q_c / C_c: every particle of a cell takes the cell's
temperature change (the lumped cell temperature the solve is on), whatever its material. Sharing by
volume would give the particles of one cell changes Q_c V_p / (V_s rho c_p) that differ with rho c_p,
taking those of low rho c_p past the cell's new temperature. The sum over the particles is sum_c Q_c.
``method='explicit'`` takes the rates at the old temperatures instead and refuses (ConfigError naming
the cell) a dt at or above the monotone bound dt sum G / C_c < 1.

Validity. The correlation holds for packed beds of spheres that are optically thick on the scale of the
exchange (cells of several particle diameters, eps ~ 0.4, up to about 2000 K). One emissivity and one
particle conductivity hold for the whole bed, as in the 1D model. Radiation from the bed into the gas
or across empty space (a freeboard) is not modelled. Theory note: ``docs/notes/bed_radiation.md``.

Example (a column of three cells, one particle each; hot at the bottom):

>>> import numpy as np
>>> from cdmelt.fullmodel.grid import Grid
>>> from cdmelt.fullmodel.dem.radiation import bed_radiation_J, radiation_data
>>> g = Grid((1, 1, 3), (0.1, 0.1, 0.3))
>>> data = radiation_data(emissivity=0.9, particle_conductivity_W_mK=1.0)
>>> x = np.array([[0.05, 0.05, z] for z in (0.05, 0.15, 0.25)])
>>> d, n_p = np.full(3, 0.02), np.full(3, 150.0)         # parcels of 150 spheres of 2 cm: alpha_s ~ 0.63
>>> C = n_p * 2000.0 * np.pi * d**3 / 6 * 1000.0         # rho c_p = 2e6 J/(m^3 K)
>>> step = bed_radiation_J(g, np.array([0, 1, 2]), x, d, n_p, np.array([1800.0, 1500.0, 1500.0]), C,
...                        data, dt_s=10.0)
>>> bool(step.heat_J[0] < 0 < step.heat_J[1]), bool(abs(step.heat_J.sum()) < 1e-9 * abs(step.heat_J).max())
(True, True)

``mapping`` may be the coupling kernel instead of the cell indices (``make_kernel(g, 'gaussian')``);
``step.heat_J / dt_s`` is the mean rate [W] to add to each particle's heat input over the step.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
import scipy.sparse as sp
from scipy.sparse.linalg import cg, spsolve

from cdmelt.toolkit.correlations import breitbach_barthels_conductivity_W_mK
from cdmelt.toolkit.errors import ConfigError

from ..coupling.kernel import Kernel
from ..grid import Grid, sl

VOIDAGE_DENSEST = 1.0 - math.pi / math.sqrt(18.0)
"""Voidage of the densest packing of equal spheres (0.2595); a cell read denser is held here."""
VOIDAGE_SIMPLE_CUBIC = 1.0 - math.pi / 6.0
"""Voidage of the simple cubic packing (0.4764), the loosest regular packing in which every sphere touches
six others: the default ``voidage_max`` (ASSUMED: looser cells are a partial bed, module docstring)."""
VOIDAGE_MAX_RANGE = (VOIDAGE_DENSEST, 0.8)
"""Allowed ``voidage_max``: from the densest packing to a loose bed (ASSUMED upper end)."""
METHODS = ("implicit", "explicit")
DIRECT_MAX_CELLS = 4096
"""Bed cells up to which the implicit step is solved directly (SuperLU); above, conjugate gradients."""
CG_RTOL = 1e-13
"""Relative residual at which the conjugate gradients stop: the cell temperatures to about 1e-10 of their
scale, so the step's range holds to that; the ledger is exact whatever the solve's error (module docstring)."""
CG_MAXITER = 2000


class RadiationData(NamedTuple):
    """Material data of the bed radiation (plain floats; `radiation_data` checks them)."""

    emissivity: float                   # particle surface emissivity e [-]
    particle_conductivity_W_mK: float   # conductivity of the particle material k_s [W/(m K)]
    voidage_max: float                  # loosest voidage read as packed bed [-] (module docstring)
    wall_T_K: float                     # wall temperature [K]; nan: the walls exchange nothing


def _in_range(key, value, lo, hi, lo_open=True):
    v = float(value)
    ok = math.isfinite(v) and (v > lo if lo_open else v >= lo) and v <= hi
    if not ok:
        raise ConfigError(f"{key} = {value!r}: allowed {'(' if lo_open else '['}{lo:g}, {hi:g}]")
    return v


def radiation_data(emissivity, particle_conductivity_W_mK, voidage_max=VOIDAGE_SIMPLE_CUBIC, wall_T_K=None):
    """Checked :class:`RadiationData`; ConfigError names the key, its value and the allowed range."""
    e = _in_range("emissivity", emissivity, 0.0, 1.0)
    k_s = _in_range("particle_conductivity_W_mK", particle_conductivity_W_mK, 0.0, 500.0)
    v = _in_range("voidage_max", voidage_max, *VOIDAGE_MAX_RANGE, lo_open=False)
    T_w = math.nan if wall_T_K is None else _in_range("wall_T_K", wall_T_K, 0.0, 5000.0)
    return RadiationData(e, k_s, v, T_w)


def radiation_data_from_scene(scene, wall_T_K=None):
    """RadiationData of a scene: ``gasifier.bed_emissivity`` and ``gasifier.bed_particle_conductivity_W_mK``
    (the 1D gasifier's values), ``voidage_max`` the default; ConfigError without a gasifier section."""
    g = scene.gasifier
    if g is None:
        raise ConfigError("gasifier.bed_emissivity: the bed radiation takes the bed's emissivity and particle "
                          "conductivity from the scene's gasifier section, which this scene lacks; allowed: a "
                          "scene with [gasifier], or radiation_data(emissivity, particle_conductivity_W_mK)")
    return radiation_data(g.bed_emissivity, g.bed_particle_conductivity_W_mK, wall_T_K=wall_T_K)


class BedCells(NamedTuple):
    """Per-cell fields of the particles (shape grid.shape); see the module docstring."""

    C_J_K: np.ndarray        # heat capacity of the cell's particles [J/K]; 0: no particles
    T_K: np.ndarray          # heat-capacity-weighted mean particle temperature [K]; nan without particles
    alpha_s: np.ndarray      # solid fraction [-]
    d_m: np.ndarray          # Sauter-mean constituent diameter [m]; nan without particles


def _positive(key, a, n, allow_zero=False):
    a = np.asarray(a, dtype=float).reshape(-1)
    if a.shape != (n,):
        raise ConfigError(f"{key} has {a.size} entries; expected {n}, one per particle")
    bad = ~(np.isfinite(a) & ((a >= 0.0) if allow_zero else (a > 0.0)))
    if bad.any():
        i = int(np.flatnonzero(bad)[0])
        raise ConfigError(f"{key}[{i}] = {float(a[i])!r}: allowed {'[' if allow_zero else '('}0, inf)")
    return a


def mapping_matrix(grid: Grid, mapping, x_m=None, n=None) -> sp.csr_matrix:
    """W (particles x cells, CSR, cells in C order of grid.shape): a `Kernel`'s matrix at ``x_m``, or one
    per particle in the cell of its flat (C-order) index ``mapping``, which must be a fluid cell."""
    if isinstance(mapping, Kernel):
        if mapping.grid is not grid and mapping.grid.shape != grid.shape:
            raise ConfigError(f"mapping: the kernel's grid has shape {mapping.grid.shape}, not {grid.shape}")
        if x_m is None:
            raise ConfigError("x_m: a kernel mapping needs the particle positions")
        return mapping.matrix(x_m)
    cell = np.asarray(mapping).reshape(-1)
    n_cells = int(np.prod(grid.shape))
    if cell.size and not np.issubdtype(cell.dtype, np.integer):
        raise ConfigError(f"mapping: cell indices of dtype {cell.dtype}; allowed a Kernel or integer flat indices")
    bad = (cell < 0) | (cell >= n_cells)
    if bad.any():
        i = int(np.flatnonzero(bad)[0])
        raise ConfigError(f"mapping[{i}] = {int(cell[i])}: allowed flat cell indices [0, {n_cells - 1}]")
    walled = grid.solid_mask.ravel()[cell]
    if walled.any():
        i = int(np.flatnonzero(walled)[0])
        raise ConfigError(f"mapping[{i}] = {int(cell[i])} is a masked (wall) cell; allowed fluid cells only")
    return sp.csr_matrix((np.ones(cell.size), (np.arange(cell.size), cell)), shape=(cell.size, n_cells))


def bed_cells(grid: Grid, W: sp.csr_matrix, d_m, n_p, T_K, C_J_K) -> BedCells:
    """Cell fields of the particles through W (module docstring); arrays are checked, ConfigError by key."""
    n = W.shape[0]
    d = _positive("d_m", d_m, n)
    n_p = _positive("n_p", n_p, n)
    T = _positive("T_K", T_K, n)
    C = _positive("heat_capacity_J_K", C_J_K, n)
    Wt = W.T.tocsr()
    C_c = Wt @ C
    has = C_c > 0.0
    safe = np.where(has, C_c, 1.0)
    T_c = np.where(has, (Wt @ (C * T)) / safe, np.nan)
    alpha = (Wt @ (n_p * np.pi * d**3 / 6.0)) / grid.cell_volume_m3
    m2 = Wt @ (n_p * d**2)
    d_c = np.where(has & (m2 > 0.0), (Wt @ (n_p * d**3)) / np.where(m2 > 0.0, m2, 1.0), np.nan)
    s = grid.shape
    return BedCells(C_c.reshape(s), T_c.reshape(s), alpha.reshape(s), d_c.reshape(s))


def cell_conductivity_W_mK(cells: BedCells, data: RadiationData) -> np.ndarray:
    """k_c = f_c k_rad(T_c, d_c, eps_c) of each cell [W/(m K)], 0 without particles (module docstring)."""
    k = np.zeros(cells.C_J_K.shape)
    on = cells.C_J_K > 0.0
    if not on.any():
        return k
    alpha = cells.alpha_s[on]
    eps = np.clip(1.0 - alpha, VOIDAGE_DENSEST, data.voidage_max)
    share = np.minimum(1.0, alpha / (1.0 - data.voidage_max))
    k[on] = share * breitbach_barthels_conductivity_W_mK(cells.T_K[on], cells.d_m[on], eps, data.emissivity,
                                                         data.particle_conductivity_W_mK)
    return k


class Faces(NamedTuple):
    """The exchanging faces: flat cell indices of each side and the conductance, plus the walls'."""

    lo: np.ndarray           # (F,) flat index of the lower cell
    hi: np.ndarray           # (F,) flat index of the upper cell (one step along the face's axis)
    G_W_K: np.ndarray        # (F,) conductance G > 0 [W/K]
    G_wall_W_K: np.ndarray   # (n_cells,) summed wall conductance of each cell [W/K]; zeros without walls


def face_conductances_W_K(grid: Grid, k_cell_W_mK, wall: bool = False) -> Faces:
    """Faces between cells that both conduct, G = (A/h) 2 k_i k_j / (k_i + k_j); with ``wall`` the
    conductances 2 k A / h of the wall faces (module docstring)."""
    k = np.asarray(k_cell_W_mK, float).reshape(grid.shape)
    idx = np.arange(k.size).reshape(grid.shape)
    los, his, Gs = [], [], []
    G_wall = np.zeros(grid.shape)
    mask = grid.solid_mask
    for a in range(3):
        A_h = grid.face_area_m2(a) / grid.h[a]
        lo, hi = sl(a, slice(None, -1)), sl(a, slice(1, None))
        k_lo, k_hi = k[lo], k[hi]
        both = (k_lo > 0.0) & (k_hi > 0.0)
        los.append(idx[lo][both])
        his.append(idx[hi][both])
        Gs.append(A_h * 2.0 * k_lo[both] * k_hi[both] / (k_lo[both] + k_hi[both]))
        if wall:
            G_wall[lo] += np.where(mask[hi], 2.0 * A_h * k_lo, 0.0)
            G_wall[hi] += np.where(mask[lo], 2.0 * A_h * k_hi, 0.0)
            for s, first in ((slice(0, 1), False), (slice(-1, None), True)):
                if grid.patch(a, first).kind == "wall":
                    G_wall[sl(a, s)] += 2.0 * A_h * k[sl(a, s)]
    return Faces(np.concatenate(los), np.concatenate(his), np.concatenate(Gs), G_wall.ravel())


def _cell_name(grid, flat):
    return tuple(int(i) for i in np.unravel_index(int(flat), grid.shape))


def explicit_step_limit_s(grid: Grid, cells: BedCells, faces: Faces) -> tuple[float, tuple | None]:
    """(dt_max [s], its cell (i, j, k)): the explicit exchange is monotone for dt sum G / C_c < 1, so
    dt_max = min over the exchanging cells of C_c / (sum G + G_w); (inf, None) where nothing exchanges."""
    G_sum = faces.G_wall_W_K.copy()
    np.add.at(G_sum, faces.lo, faces.G_W_K)
    np.add.at(G_sum, faces.hi, faces.G_W_K)
    on = G_sum > 0.0
    if not on.any():
        return math.inf, None
    ratio = np.full(G_sum.shape, math.inf)
    ratio[on] = cells.C_J_K.ravel()[on] / G_sum[on]
    c = int(np.argmin(ratio))
    return float(ratio[c]), _cell_name(grid, c)


class BedRadiationStep(NamedTuple):
    """What one radiation step gives (module docstring)."""

    heat_J: np.ndarray         # (N,) heat each particle receives over dt [J]; sums to wall_J
    wall_J: float              # heat the walls give the bed over dt [J]; 0 without wall_T_K
    T_cell_K: np.ndarray       # grid.shape: the cells' mean particle temperature at the step's end [K]; nan: none
    dt_explicit_max_s: float   # the explicit scheme's bound (explicit_step_limit_s) [s]


def _cell_heat(faces: Faces, T, T_wall, n_cells):
    """Heat rate into each cell [W] at cell temperatures T, summed face by face (exact ledger)."""
    q = faces.G_W_K * (T[faces.hi] - T[faces.lo])     # from hi into lo
    Q = np.zeros(n_cells)
    np.add.at(Q, faces.lo, q)
    np.add.at(Q, faces.hi, -q)
    wall = faces.G_wall_W_K > 0.0
    Q[wall] += faces.G_wall_W_K[wall] * (T_wall - T[wall])
    return Q, float(faces.G_wall_W_K[wall] @ (T_wall - T[wall])) if wall.any() else 0.0


def _backward_euler(cells: BedCells, faces: Faces, T_wall, dt_s):
    """Cell temperatures at the step's end: (C/dt + L + G_w) T' = C/dt T + G_w T_w over the bed cells."""
    C = cells.C_J_K.ravel()
    T = cells.T_K.ravel()
    bed = np.flatnonzero(C > 0.0)
    if not bed.size:
        return T.copy()
    pos = np.full(C.size, -1, np.int64)
    pos[bed] = np.arange(bed.size)
    i, j, G = pos[faces.lo], pos[faces.hi], faces.G_W_K
    Gw = faces.G_wall_W_K[bed]
    diag = C[bed] / dt_s + Gw
    np.add.at(diag, i, G)
    np.add.at(diag, j, G)
    rows = np.concatenate([np.arange(bed.size), i, j])
    cols = np.concatenate([np.arange(bed.size), j, i])
    vals = np.concatenate([diag, -G, -G])
    A = sp.csr_matrix((vals, (rows, cols)), shape=(bed.size, bed.size))
    rhs = C[bed] / dt_s * T[bed] + (Gw * T_wall if np.isfinite(T_wall) else 0.0)
    T_new = T.copy()
    T_new[bed] = _solve_spd(A, rhs, T[bed], diag)
    return T_new


def _solve_spd(A, b, x0, diag):
    """A x = b for the symmetric positive definite step matrix: SuperLU up to DIRECT_MAX_CELLS unknowns,
    else Jacobi-preconditioned conjugate gradients to CG_RTOL (SuperLU where they do not converge)."""
    if b.size == 1:
        return b / diag
    if b.size > DIRECT_MAX_CELLS:
        x, info = cg(A, b, x0=x0, rtol=CG_RTOL, atol=0.0, M=sp.diags(1.0 / diag), maxiter=CG_MAXITER)
        if info == 0:
            return x
    return spsolve(A.tocsc(), b)


def bed_radiation_J(grid: Grid, mapping, x_m, d_m, n_p, T_K, heat_capacity_J_K, data: RadiationData, dt_s,
                    method: str = "implicit") -> BedRadiationStep:
    """Heat each particle receives over ``dt_s`` by radiation between the particles of neighbouring cells.

    Parameters
    ----------
    grid : Grid
    mapping : Kernel or ndarray of int
        The coupling kernel (its matrix at ``x_m``), or each particle's flat (C-order) cell index.
    x_m : ndarray (N, 3)
        Particle centres [m] (read only with a kernel; may be None with cell indices).
    d_m, n_p : ndarray (N,)
        Constituent diameter [m] and constituents per parcel [-] (`dem.particles.Particles`).
    T_K : ndarray (N,)
        Particle temperature [K].
    heat_capacity_J_K : ndarray (N,)
        Heat capacity of each (parcel) particle, N_p m c_p [J/K].
    data : RadiationData
        From `radiation_data`.
    dt_s : float
        Step [s], > 0.
    method : str
        'implicit' (backward Euler on the cell temperatures, any dt) or 'explicit' (rates at the old
        temperatures; ConfigError naming the cell where dt sum G / C_c >= 1).

    Returns
    -------
    BedRadiationStep
        ``heat_J`` sums to ``wall_J`` to round-off (to zero without walls).
    """
    dt = _in_range("dt_s", dt_s, 0.0, math.inf)
    if method not in METHODS:
        raise ConfigError(f"method = {method!r}; allowed {METHODS}")
    W = mapping_matrix(grid, mapping, x_m)
    C_p = _positive("heat_capacity_J_K", heat_capacity_J_K, W.shape[0])
    cells = bed_cells(grid, W, d_m, n_p, T_K, C_p)
    walls = math.isfinite(data.wall_T_K)
    faces = face_conductances_W_K(grid, cell_conductivity_W_mK(cells, data), wall=walls)
    dt_max, worst = explicit_step_limit_s(grid, cells, faces)
    C_c = cells.C_J_K.ravel()
    if method == "explicit":
        if dt >= dt_max:
            raise ConfigError(f"dt_s = {dt:g}: the explicit bed radiation in cell {worst} exchanges dt sum G / C = "
                              f"{dt / dt_max:.3g} of its heat capacity per step; allowed dt_s < {dt_max:.6g} s, "
                              "or method = 'implicit'")
        T_end = cells.T_K.ravel()
    else:
        T_end = _backward_euler(cells, faces, data.wall_T_K, dt)
    Q_c, wall_W = _cell_heat(faces, np.where(C_c > 0.0, T_end, 0.0), data.wall_T_K, C_c.size)
    Q_c *= dt
    if method == "explicit":
        T_end = np.where(C_c > 0.0, T_end + Q_c / np.where(C_c > 0.0, C_c, 1.0), np.nan)
    per_C = np.where(C_c > 0.0, Q_c / np.where(C_c > 0.0, C_c, 1.0), 0.0)
    heat = C_p * (W @ per_C)
    return BedRadiationStep(heat, wall_W * dt, T_end.reshape(grid.shape), dt_max)


__all__ = ["VOIDAGE_DENSEST", "VOIDAGE_SIMPLE_CUBIC", "RadiationData", "radiation_data", "radiation_data_from_scene",
           "BedCells", "mapping_matrix", "bed_cells", "cell_conductivity_W_mK", "Faces", "face_conductances_W_K",
           "explicit_step_limit_s", "BedRadiationStep", "bed_radiation_J"]
