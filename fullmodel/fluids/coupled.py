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

import numpy as np
import scipy.sparse as sp

from .linsolve import as_sparse, solve


def block_matrix(diagonal_blocks: list, links: dict[tuple[int, int], np.ndarray]) -> sp.csr_matrix:
    """Block matrix with ``diagonal_blocks`` (`StencilMatrix` or sparse) and, in block (q, r), diag(``links[q, r]``)."""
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
    x = solve(block_matrix(diagonal_blocks, links), np.concatenate(rhs), method=method, what=what)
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
