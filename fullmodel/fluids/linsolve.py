"""Linear systems of the structured grid: stencil matrices, direct (banded LU or SuperLU) or BiCGSTAB solves.

Every equation of the fluid step couples a cell (or face) only to its six
neighbours, so its matrix is a `StencilMatrix`: a diagonal and, per axis, the
links to the +axis and -axis neighbours, kept as arrays of the grid's shape.
Numbered with the longest axis outermost, such a matrix is banded with half
bandwidth n / (longest extent), so the direct solve of a narrow band is
LAPACK's banded LU with partial pivoting (``gbsv``), written straight from the
arrays; a wider band goes to SuperLU through a CSR matrix whose pattern is
built once per shape.
"""
from __future__ import annotations

import warnings
from dataclasses import dataclass
from functools import lru_cache

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla
from numba import njit
from scipy.linalg import lapack
from scipy.sparse.linalg._dsolve import _superlu

from cdmelt.toolkit.errors import ConfigError, SolverDivergedError

from ..grid import sl

METHODS = ("direct", "bicgstab", "scaled_bicgstab")
#: scaled_bicgstab: relative residual of the row-scaled system at which it stops, and its iteration limit
#: (beyond it the system is solved directly). On the wax bed's coupled momentum blocks (4400-4620
#: unknowns) it meets SuperLU's solution to 1e-14 in 10-17 iterations, 1 ms against 140-200 ms.
SCALED_RTOL = 1e-14
SCALED_MAXITER = 300
BANDED_MAX_HALF_BANDWIDTH = 64  # a wider band: SuperLU (fill-reducing ordering) is the cheaper direct solve

_gbsv = lapack.get_lapack_funcs("gbsv", (np.zeros(1),))


@dataclass(frozen=True)
class _Numbering:
    """Unknowns numbered with the longest axis outermost, and where a stencil's entries go in LAPACK band storage.

    ``order`` is each point's number (flat, C order of the grid), ``half_band`` the half bandwidth k; in
    the band array ab (3 k + 1 rows; entry (i, j) in ab[2 k + i - j, j]) the diagonal goes to the flat
    positions ``diag_at`` and the links along axis a to ``upper_at[a]`` and ``lower_at[a]``.
    """

    n: int
    order: np.ndarray
    half_band: int
    diag_at: np.ndarray
    upper_at: tuple[np.ndarray, ...]
    lower_at: tuple[np.ndarray, ...]


@lru_cache(maxsize=64)
def _numbering(shape: tuple[int, ...]) -> _Numbering:
    nd, n = len(shape), int(np.prod(shape))
    axes = sorted(range(nd), key=lambda a: -shape[a])  # stable: ties keep the C order
    order = np.arange(n).reshape([shape[a] for a in axes]).transpose(np.argsort(axes))
    stride = [0] * nd
    for k, a in enumerate(axes):
        stride[a] = int(np.prod([shape[b] for b in axes[k + 1:]], dtype=int))
    k = max((stride[a] for a in range(nd) if shape[a] > 1), default=0)
    upper_at, lower_at = [], []
    for a in range(nd):
        lo, hi = order[sl(a, slice(None, -1), nd)].ravel(), order[sl(a, slice(1, None), nd)].ravel()
        upper_at.append((2 * k - stride[a]) * n + hi)  # row lo, column hi = lo + stride
        lower_at.append((2 * k + stride[a]) * n + lo)  # row hi, column lo = hi - stride
    order = order.ravel()
    return _Numbering(n, order, k, 2 * k * n + order, tuple(upper_at), tuple(lower_at))


def stencil_coordinates(shape: tuple[int, ...], axes: tuple[int, ...]) -> tuple[np.ndarray, np.ndarray]:
    """(rows, cols) of a stencil's entries on ``shape`` (flat C order), in the order of its values
    [diag, upper_0, lower_0, upper_1, ...], one link pair per entry of ``axes`` (see `StencilMatrix`)."""
    idx = np.arange(int(np.prod(shape))).reshape(shape)
    rows, cols = [idx.ravel()], [idx.ravel()]
    for a in axes:
        lo, hi = idx[sl(a, slice(None, -1), len(shape))].ravel(), idx[sl(a, slice(1, None), len(shape))].ravel()
        rows += [lo, hi]
        cols += [hi, lo]
    return np.concatenate(rows), np.concatenate(cols)


def compressed_pattern(rows: np.ndarray, cols: np.ndarray, n: int, what: str, fmt: str = "csr"):
    """(indices, indptr, source) of the canonical (sorted, one entry per position) CSR or CSC (``fmt``)
    matrix (n, n) with an entry at each (rows[m], cols[m]): its data is values[source] for values given in
    the order of ``rows``; two entries at one position raise ConfigError naming ``what``."""
    label = np.arange(rows.size, dtype=float) + 1.0  # no label is zero, so none is dropped
    A = (sp.csr_matrix if fmt == "csr" else sp.csc_matrix)((label, (rows, cols)), shape=(n, n))
    if A.nnz != rows.size:
        raise ConfigError(f"{what}: two entries share a position")
    return A.indices, A.indptr, A.data.astype(np.intp) - 1


@lru_cache(maxsize=64)
def _csr_pattern(shape: tuple[int, ...], axes: tuple[int, ...]):
    """(indices, indptr, positions) of the CSR matrix of a stencil with one link pair per entry of ``axes``.

    ``positions`` places the concatenated values [diag, upper_0, lower_0, upper_1, ...] in the CSR data.
    """
    rows, cols = stencil_coordinates(shape, axes)
    indices, indptr, source = compressed_pattern(rows, cols, int(np.prod(shape)),
                                                 f"stencil on shape {shape} with link axes {axes}")
    positions = np.empty(rows.size, dtype=np.intp)
    positions[source] = np.arange(rows.size)
    return indices, indptr, positions


@dataclass(frozen=True)
class StencilMatrix:
    """Matrix of a structured stencil on ``shape``.

    ``diag`` has the grid's shape; each entry ``(axis, upper, lower)`` of ``links`` links a point to its
    neighbours along ``axis``: ``upper`` is the coefficient of the +axis neighbour in the rows
    ``[:-1]`` along that axis, ``lower`` that of the -axis neighbour in the rows ``[1:]``.
    """

    shape: tuple[int, ...]
    diag: np.ndarray
    links: tuple[tuple[int, np.ndarray, np.ndarray], ...]

    @property
    def n(self) -> int:
        return _numbering(self.shape).n

    def __matmul__(self, x: np.ndarray) -> np.ndarray:
        x = np.asarray(x).reshape(self.shape)
        y = self.diag * x
        for a, upper, lower in self.links:
            if y.ndim == 3 and y.dtype == x.dtype == upper.dtype == lower.dtype == np.float64:
                _add_links_nb(y, x, upper, lower, a)  # the same products and sums in one pass
                continue
            lo, hi = sl(a, slice(None, -1), len(self.shape)), sl(a, slice(1, None), len(self.shape))
            y[lo] += upper * x[hi]
            y[hi] += lower * x[lo]
        return y.ravel()

    def add_diagonal(self, v: np.ndarray) -> StencilMatrix:
        """This matrix plus diag(``v``) (``v`` per point)."""
        return StencilMatrix(self.shape, self.diag + np.reshape(v, self.shape), self.links)

    def tocsr(self) -> sp.csr_matrix:
        indices, indptr, positions = _csr_pattern(self.shape, tuple(a for a, _, _ in self.links))
        values = [self.diag.ravel()]
        for _, upper, lower in self.links:
            values += [upper.ravel(), lower.ravel()]
        data = np.empty(positions.size)
        data[positions] = np.concatenate(values)
        return sp.csr_matrix((data, indices.copy(), indptr.copy()), shape=(self.n, self.n))

    def banded(self) -> tuple[np.ndarray, int, np.ndarray]:
        """(ab, k, order): LAPACK band storage for ``gbsv`` (k extra rows), half bandwidth, numbering."""
        num = _numbering(self.shape)
        ab = np.zeros((3 * num.half_band + 1, num.n))
        at = _band_positions(self.shape, tuple(a for a, _, _ in self.links))
        values = [self.diag]
        for _, upper, lower in self.links:
            values += [upper, lower]
        _band_fill_nb(ab.reshape(-1), at, tuple(_flat_float(v) for v in values))
        return ab, num.half_band, num.order


@lru_cache(maxsize=64)
def _band_positions(shape: tuple[int, ...], axes: tuple[int, ...]) -> tuple[np.ndarray, ...]:
    """Flat band-storage positions of a stencil's values [diag, upper_0, lower_0, ...] (`_Numbering`)."""
    num = _numbering(shape)
    at = [num.diag_at]
    for a in axes:
        at += [num.upper_at[a], num.lower_at[a]]
    return tuple(at)


def _flat_float(v: np.ndarray) -> np.ndarray:
    """``v`` flat as a writable float64 array (a view where it already is one, else a copy)."""
    if type(v) is np.ndarray and v.dtype == np.float64 and v.flags.c_contiguous and v.flags.writeable:
        return v.reshape(-1)
    return _writable(np.ravel(v).astype(float, copy=False))


@njit(cache=True)
def _add_links_nb(y, x, upper, lower, a):
    """y[lo] += upper x[hi], then y[hi] += lower x[lo], lo/hi the rows [:-1]/[1:] along axis ``a`` (3D)."""
    n0, n1, n2 = upper.shape
    s0, s1, s2 = (a == 0), (a == 1), (a == 2)
    for i in range(n0):
        for j in range(n1):
            for k in range(n2):
                y[i, j, k] += upper[i, j, k] * x[i + s0, j + s1, k + s2]
    for i in range(n0):
        for j in range(n1):
            for k in range(n2):
                y[i + s0, j + s1, k + s2] += lower[i, j, k] * x[i, j, k]


def _writable(v: np.ndarray) -> np.ndarray:
    """``v``, or a copy where it is read-only (the band fill takes a tuple of arrays of one numba type)."""
    return v if v.flags.writeable else v.copy()


@njit(cache=True)
def _band_fill_nb(flat, at, values):
    """flat[at[0]] = values[0], then flat[at[m]] += values[m] for m >= 1, each at[m] distinct positions."""
    for e in range(at[0].shape[0]):
        flat[at[0][e]] = values[0][e]
    for m in range(1, len(at)):
        positions, v = at[m], values[m]
        for e in range(positions.shape[0]):
            flat[positions[e]] += v[e]


def assemble(shape: tuple[int, ...], diag: np.ndarray, links: list[tuple[int, np.ndarray, np.ndarray]],
             keep_rows: np.ndarray | None = None) -> StencilMatrix:
    """`StencilMatrix` of ``diag`` and ``links`` (see there); ``keep_rows`` False zeroes the links of those rows."""
    shape = tuple(int(s) for s in shape)
    diag = np.asarray(diag, float).reshape(shape)
    if keep_rows is not None:
        keep = np.asarray(keep_rows).reshape(shape)
        links = [(a, upper * keep[sl(a, slice(None, -1), len(shape))], lower * keep[sl(a, slice(1, None), len(shape))])
                 for a, upper, lower in links]
    return StencilMatrix(shape, diag, tuple(links))


def as_sparse(A) -> sp.spmatrix:
    """A scipy sparse matrix of ``A`` (a `StencilMatrix` or already sparse)."""
    return A.tocsr() if isinstance(A, StencilMatrix) else A


def _as_csc(A: sp.spmatrix) -> sp.spmatrix:
    """``A`` in CSC (SuperLU's column form), itself where it is one."""
    return A if A.format == "csc" else sp.csc_matrix(A)


def _spsolve(A: sp.spmatrix, b: np.ndarray) -> np.ndarray:
    """``scipy.sparse.linalg.spsolve(A, b)`` (SuperLU, its default column ordering) for a CSC ``A`` of float64
    and one right-hand side: the same call of SuperLU's driver without spsolve's checks and conversions.
    Anything else (or where UMFPACK would serve spsolve) goes through spsolve itself."""
    if (A.format != "csc" or A.dtype != np.float64 or b.dtype != np.float64 or b.ndim != 1
            or A.shape != (b.size, b.size) or not _superlu_is_spsolves()):
        return spla.spsolve(A, b)
    A.sum_duplicates()
    x, info = _superlu.gssv(b.size, A.nnz, A.data, A.indices.astype(np.intc, copy=False),
                            A.indptr.astype(np.intc, copy=False), b, 1, options=dict(ColPerm=None))
    if info != 0:
        warnings.warn("Matrix is exactly singular", spla.MatrixRankWarning, stacklevel=2)
        x.fill(np.nan)
    return x.ravel()


@lru_cache(maxsize=1)
def _superlu_is_spsolves() -> bool:
    """spsolve of a vector goes to SuperLU (not to UMFPACK, which it takes where scikits.umfpack is installed)."""
    from scipy.sparse.linalg._dsolve import linsolve as dsolve
    return bool(dsolve.noScikit) or not getattr(dsolve.useUmfpack, "u", True)


def _solve_banded(A: StencilMatrix, b: np.ndarray) -> np.ndarray:
    ab, k, order = A.banded()
    rhs = np.empty(A.n)
    rhs[order] = b
    _, _, y, info = _gbsv(k, k, ab, rhs, overwrite_ab=True, overwrite_b=True)
    if info != 0:
        return np.full(A.n, np.nan)  # singular: reported as a non-finite solution below
    return y[order]


def _solve_scaled_bicgstab(A: sp.csr_matrix, b: np.ndarray) -> np.ndarray:
    """BiCGSTAB on D^-1 A x = D^-1 b (D the diagonal: Jacobi scaling, which also evens out the rows of
    fixed faces and of a phase at its inertia floor); SuperLU where it does not converge or D has a zero."""
    d = A.diagonal()
    if np.all(d != 0.0):
        x, info = spla.bicgstab(sp.diags(1.0 / d) @ A, b / d, rtol=SCALED_RTOL, atol=0.0, maxiter=SCALED_MAXITER)
        if info == 0:
            return x
    return spla.spsolve(sp.csc_matrix(A), b)


def solve(A, b: np.ndarray, *, method: str = "direct", rtol: float = 1e-12,
          what: str = "linear system") -> np.ndarray:
    """Solve A x = b.

    Parameters
    ----------
    A : `StencilMatrix` or sparse matrix (n, n)
    b : ndarray (n,)
    method : 'direct' (banded LU for a `StencilMatrix` of a narrow band, else SuperLU), 'bicgstab' (ILU
        preconditioned, to ``rtol``) or 'scaled_bicgstab' (Jacobi-scaled, to SCALED_RTOL, else direct)
    rtol : relative residual tolerance of the iterative method
    what : name of the system for error messages
    """
    b = np.asarray(b, float).ravel()
    if method == "direct":
        if isinstance(A, StencilMatrix) and _numbering(A.shape).half_band <= BANDED_MAX_HALF_BANDWIDTH:
            x = _solve_banded(A, b)
        else:
            x = _spsolve(_as_csc(as_sparse(A)), b)
    elif method == "scaled_bicgstab":
        x = _solve_scaled_bicgstab(as_sparse(A).tocsr(), b)
    elif method == "bicgstab":
        A = sp.csc_matrix(as_sparse(A))
        ilu = spla.spilu(A, drop_tol=1e-5, fill_factor=10)
        M = spla.LinearOperator(A.shape, ilu.solve)
        x, info = spla.bicgstab(A, b, rtol=rtol, atol=0.0, M=M, maxiter=2000)
        if info != 0:
            raise SolverDivergedError(f"{what}: BiCGSTAB did not converge (info = {info})")
    else:
        raise ConfigError(f"linear solver method = {method!r}; allowed: {METHODS}")
    if not np.all(np.isfinite(x)):
        bad = int(np.flatnonzero(~np.isfinite(x))[0])
        raise SolverDivergedError(f"{what}: non-finite solution at unknown {bad}")
    return x
