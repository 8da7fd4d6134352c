"""Implicit coupling of the fluid phases: drag in momentum and heat in energy (docs/design.md).

Momentum: on every face the phases' velocities are linked by the interphase
drag K_qr V (u_r - u_q). The predictor solves all phases of one component as
one block system (drag fully implicit), and the pressure correction uses the
phase-coupled (partial-elimination) coefficients: on each face

    (a_P,q - sum a_nb,q) u'_q - sum_r K_qr V u'_r = -alpha_q A (p'_hi - p'_lo),

a small N x N system per face, gives u'_q = -D_q (p'_hi - p'_lo); without
drag D_q is the SIMPLE(C) d_q. Energy: the heat H_qr V (T_r - T_q) between
phases is implicit in one block system of all phases' enthalpies, so what
one phase gains the other loses exactly.
"""
from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np
import scipy.sparse as sp

from .linsolve import StencilMatrix, as_sparse, compressed_pattern, solve, stencil_coordinates


@dataclass(frozen=True)
class _BlockPattern:
    """Where the values of a block matrix of stencils and diagonal links go in its compressed form.

    ``indices`` and ``indptr`` hold an entry for every stencil entry and every link's diagonal; entry e
    takes values[source[e]] of the values concatenated as [stencil 0's (diag, upper_0, lower_0, ...),
    stencil 1's, ..., link 0's, link 1's, ...]; the entries with ``source >= n_stencil`` are links'.
    """

    n: int
    indices: np.ndarray
    indptr: np.ndarray
    source: np.ndarray
    n_stencil: int


@lru_cache(maxsize=64)
def _block_pattern(blocks: tuple[tuple[tuple[int, ...], tuple[int, ...]], ...], links: tuple[tuple[int, int], ...],
                   fmt: str) -> _BlockPattern:
    """Pattern of the block matrix of stencils (shape, link axes) ``blocks`` and diagonal ``links`` (q, r)."""
    sizes = [int(np.prod(shape)) for shape, _ in blocks]
    offsets = np.concatenate([[0], np.cumsum(sizes)])
    rows, cols = [], []
    for q, (shape, axes) in enumerate(blocks):
        r, c = stencil_coordinates(shape, axes)
        rows.append(r + offsets[q])
        cols.append(c + offsets[q])
    n_stencil = sum(r.size for r in rows)
    for q, r in links:
        if q == r or sizes[q] != sizes[r]:
            raise ValueError(f"block link ({q}, {r}): needs two blocks of one size; sizes {sizes[q]}, {sizes[r]}")
        rows.append(np.arange(sizes[q]) + offsets[q])
        cols.append(np.arange(sizes[q]) + offsets[r])
    n = int(offsets[-1])
    indices, indptr, source = compressed_pattern(np.concatenate(rows), np.concatenate(cols), n,
                                                 f"block matrix of {blocks} with links {links}", fmt)
    return _BlockPattern(n, indices, indptr, source, n_stencil)


def block_matrix(diagonal_blocks: list, links: dict[tuple[int, int], np.ndarray], fmt: str = "csr") -> sp.spmatrix:
    """Block matrix with ``diagonal_blocks`` (`StencilMatrix` or sparse) and, in block (q, r), diag(``links[q, r]``).

    Canonical CSR (or CSC, ``fmt``): sorted indices, the stencils' zero entries kept, the links' dropped.
    Stencil blocks and links off the block diagonal fill a pattern cached per shapes, axes and link keys;
    other blocks go through ``scipy.sparse.bmat``.
    """
    if not all(isinstance(A, StencilMatrix) for A in diagonal_blocks) or any(q == r for q, r in links):
        return _bmat(diagonal_blocks, links).asformat(fmt)
    pattern = _block_pattern(tuple((A.shape, tuple(a for a, _, _ in A.links)) for A in diagonal_blocks),
                             tuple(links), fmt)
    values = []
    for A in diagonal_blocks:
        values.append(A.diag.ravel())
        for _, upper, lower in A.links:
            values += [upper.ravel(), lower.ravel()]
    for (q, r), v in links.items():
        values.append(np.ravel(v))
        if values[-1].size != diagonal_blocks[q].n:
            raise ValueError(f"block link ({q}, {r}): {values[-1].size} values for a block of {diagonal_blocks[q].n}")
    data = np.concatenate(values).astype(float, copy=False)[pattern.source]
    keep = (pattern.source < pattern.n_stencil) | (data != 0.0)
    if keep.all():
        indices, indptr = pattern.indices.copy(), pattern.indptr.copy()
    else:
        data, indices = data[keep], pattern.indices[keep]
        indptr = np.zeros_like(pattern.indptr)
        indptr[1:] = np.cumsum(keep)[pattern.indptr[1:] - 1]  # every row (column) holds its diagonal
    container = sp.csr_matrix if fmt == "csr" else sp.csc_matrix
    return container((data, indices, indptr), shape=(pattern.n, pattern.n))


def _bmat(diagonal_blocks: list, links: dict[tuple[int, int], np.ndarray]) -> sp.csr_matrix:
    """`block_matrix` through ``scipy.sparse.bmat``, for any sparse blocks."""
    N = len(diagonal_blocks)
    blocks = [[None] * N for _ in range(N)]
    for q in range(N):
        blocks[q][q] = as_sparse(diagonal_blocks[q])
    for (q, r), v in links.items():
        blocks[q][r] = sp.diags(v.ravel()) if blocks[q][r] is None else blocks[q][r] + sp.diags(v.ravel())
    return sp.bmat(blocks, format="csr")


def solve_block(diagonal_blocks, links, rhs: list[np.ndarray], *, method: str, what: str) -> list[np.ndarray]:
    """Solve the coupled system; returns one flat solution per phase."""
    sizes = [b.size for b in rhs]
    A = block_matrix(diagonal_blocks, links, "csc" if method == "direct" else "csr")
    x = solve(A, np.concatenate(rhs), method=method, what=what)
    return np.split(x, np.cumsum(sizes)[:-1])


def block_residuals(diagonal_blocks, links, rhs: list[np.ndarray], x: list[np.ndarray]) -> list[np.ndarray]:
    """b - A x of the coupled system, per phase."""
    r = [b - A @ xi for A, b, xi in zip(diagonal_blocks, rhs, x)]
    for (q, s), v in links.items():
        r[q] = r[q] - v.ravel() * x[s]
    return r


def correction_coefficients(denoms: list[np.ndarray], fixed: list[np.ndarray], force_coef: list[np.ndarray],
                            drag: dict[tuple[int, int], np.ndarray]) -> list[np.ndarray]:
    """Phase-coupled velocity-correction coefficients D_q [m/(s Pa)] per face: u'_q = -D_q (p'_hi - p'_lo).

    Parameters
    ----------
    denoms : per phase, the SIMPLE(C) denominator of each face (`MomentumSystem.denom`) [kg/s].
    fixed : per phase, faces whose velocity is prescribed (no correction).
    force_coef : per phase, alpha_face A [m^2] (the pressure force per unit pressure difference).
    drag : (q, r) -> K_qr V on each face [kg/s], for q != r.
    """
    N = len(denoms)
    shape = denoms[0].shape
    M = np.zeros(shape + (N, N))
    rhs = np.zeros(shape + (N,))
    for q in range(N):
        M[..., q, q] = denoms[q]
        rhs[..., q] = force_coef[q]
    for (q, r), K in drag.items():
        M[..., q, r] -= K
    for q in range(N):
        M[fixed[q], q, :] = 0.0
        M[fixed[q], q, q] = 1.0
        rhs[fixed[q], q] = 0.0
    D = np.linalg.solve(M, rhs[..., None])[..., 0]
    return [D[..., q] for q in range(N)]
