"""Solves of the sequence of linear systems that one fluid step's outer iterations pose for one equation.

Between the SIMPLE outer iterations of a step the matrix of an equation (the pressure correction, a
phase's volume fraction) changes only through the iterate's coefficients, so a preconditioner built for
the step's first system stays a good one for the later systems. `SequenceSolver` keeps it:

- ``'direct'``: every system solved by `linsolve.solve` (banded LU or SuperLU), nothing kept;
- ``'reused_lu'``: the first system is factorised (SuperLU) and solved with the factors; each later one
  is solved by a Krylov method preconditioned by those factors (conjugate gradients where the matrix is
  symmetric positive definite, else BiCGSTAB);
- ``'amg'``: a smoothed-aggregation algebraic multigrid hierarchy (pyamg) of the first system, one
  V-cycle of it preconditioning conjugate gradients on every system of the step (symmetric positive
  definite matrices only);
- ``'jacobi'``: each system's own diagonal preconditioning conjugate gradients or BiCGSTAB: no
  factorisation, so the cost of a solve grows linearly with the cells where the iterations stay bounded
  (the volume fraction's diagonally dominant upwind systems); a system with a zero on its diagonal, or one
  the Krylov solve misses, is solved directly.

A Krylov solve stops where the residual of the system itself, |b - A x|, is at most ``rtol`` |b|
(checked on the residual recomputed from x). Where it does not get there in ``maxiter`` iterations the
preconditioner is rebuilt from the current system and the solve repeated once; a system that still
misses the tolerance is solved directly. A solve that took more than ``REFRESH_ITERATIONS`` has the
next system build a fresh preconditioner. Which preconditioner serves which system depends only on
the iteration counts, so a run repeats bit for bit.
"""
from __future__ import annotations

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from cdmelt.toolkit.errors import ConfigError, SolverDivergedError

from .linsolve import as_sparse, solve

METHODS = ("direct", "reused_lu", "amg", "jacobi")
#: relative residual |b - A x| / |b| at which a Krylov solve of the sequence stops
RTOL = 1e-12
#: Krylov iterations of a solve before the preconditioner is rebuilt from the current system (Jacobi: before
#: the system goes to the direct solve; it has no better preconditioner to build)
MAXITER = {"direct": 0, "reused_lu": 60, "amg": 60, "jacobi": 400}
#: SuperLU in its symmetric mode: minimum degree ordering of A^T + A and diagonal pivots. On the 7-point
#: systems of the wax layer it has about half the fill of scipy's default column ordering with partial
#: pivoting (benchmarks/results/pressure_solver.md). Without pivoting
#: the elimination is stable for both equations here: the pressure correction is symmetric positive
#: definite, the volume fraction's matrix a column diagonally dominant M-matrix (`volume_fraction`); where a
#: factorisation serves badly anyway, the Krylov solve misses and the direct solve is the fallback.
SPLU_OPTIONS = dict(permc_spec="MMD_AT_PLUS_A", diag_pivot_thresh=0.0, options=dict(SymmetricMode=True))
#: a solve that took more Krylov iterations than this has the next system build a new preconditioner (the
#: reused factors meet the wax layer's pressure corrections in 5-7 iterations once the first outer
#: iteration's large change of the coefficients is past; multigrid takes 12-15 whatever the staleness)
REFRESH_ITERATIONS = {"direct": 0, "reused_lu": 6, "amg": 30, "jacobi": -1}  # Jacobi: each system its own diagonal


class SequenceSolver:
    """Solves A_k x_k = b_k, k = 1, 2, ..., the systems of one equation over one fluid step (see module).

    Parameters
    ----------
    method : 'direct', 'reused_lu', 'amg' or 'jacobi'
    symmetric : the matrices are symmetric positive definite (conjugate gradients); required for 'amg'
    what : name of the system for error messages
    rtol, maxiter : stopping tolerance and iteration limit of the Krylov solves (None: `MAXITER` of the method)
    """

    def __init__(self, method: str = "direct", *, symmetric: bool, what: str, rtol: float = RTOL,
                 maxiter: int | None = None, refresh_iterations: int | None = None):
        if method not in METHODS:
            raise ConfigError(f"{what} solver = {method!r}; allowed: {METHODS}")
        if method == "amg" and not symmetric:
            raise ConfigError(f"{what} solver = 'amg' needs a symmetric positive definite matrix; allowed for "
                              f"this system: ('direct', 'reused_lu')")
        if not 0.0 < rtol < 1.0:
            raise ConfigError(f"{what} solver rtol = {rtol}; must lie in (0, 1)")
        maxiter = MAXITER[method] if maxiter is None else maxiter
        self.method, self.symmetric, self.what, self.rtol, self.maxiter = method, symmetric, what, rtol, maxiter
        self.refresh_iterations = (REFRESH_ITERATIONS[method] if refresh_iterations is None
                                   else refresh_iterations)
        self._precondition = None  # callable r -> M^-1 r of the kept preconditioner
        self.builds = 0            # preconditioners built (factorisations or hierarchies)
        self.iterations = 0        # Krylov iterations of all solves so far
        self.last_iterations = 0   # those of the last Krylov solve
        self.direct_fallbacks = 0  # systems solved directly after two Krylov solves missed

    def solve(self, A, b: np.ndarray) -> np.ndarray:
        """x with A x = b (``A`` a `linsolve.StencilMatrix` or sparse matrix, ``b`` (n,))."""
        b = np.asarray(b, float).ravel()
        if self.method == "direct":
            return solve(A, b, method="direct", what=self.what)
        A = sp.csr_matrix(as_sparse(A))
        if self._precondition is None and not self._build(A):  # a zero on the diagonal: no Jacobi preconditioner
            self.direct_fallbacks += 1
            return solve(A, b, method="direct", what=self.what)
        x = self._krylov(A, b)
        if x is None and self.method != "jacobi":  # the kept preconditioner does not serve this matrix: rebuild it
            self._build(A)
            x = self._krylov(A, b)
        if self.last_iterations > self.refresh_iterations:
            self._precondition = None  # the next system builds its own
        if x is None:  # not even with a fresh preconditioner: this system directly
            self.direct_fallbacks += 1
            self._precondition = None
            return solve(A, b, method="direct", what=self.what)
        return x

    def _build(self, A: sp.csr_matrix) -> bool:
        """Build and keep the preconditioner of ``A`` (its LU factors, its multigrid hierarchy or its inverse
        diagonal); False where it has none (a zero on the diagonal for 'jacobi')."""
        self.builds += 1
        if self.method == "reused_lu":
            self._precondition = spla.splu(sp.csc_matrix(A), **SPLU_OPTIONS).solve
        elif self.method == "jacobi":
            d = A.diagonal()
            if not np.all(d != 0.0):
                return False
            inverse = 1.0 / d
            self._precondition = lambda r: inverse * r
        else:
            import pyamg  # only this method needs it
            self._precondition = pyamg.smoothed_aggregation_solver(A, symmetry="symmetric").aspreconditioner(
                cycle="V")
        return True

    def _krylov(self, A: sp.csr_matrix, b: np.ndarray) -> np.ndarray | None:
        """Preconditioned CG or BiCGSTAB from x = 0 to |b - A x| <= rtol |b|; None where it does not get there."""
        bnorm = float(np.linalg.norm(b))
        if bnorm == 0.0:
            return np.zeros_like(b)
        if not np.all(np.isfinite(b)):
            raise SolverDivergedError(f"{self.what}: non-finite right-hand side")
        tol = self.rtol * bnorm
        run = _pcg if self.symmetric else _bicgstab_right
        x, its = run(A, b, self._precondition, tol, self.maxiter)
        self.iterations += its
        self.last_iterations = its
        if x is None or not np.all(np.isfinite(x)) or np.linalg.norm(b - A @ x) > tol:
            return None
        return x


def _pcg(A, b, M, tol: float, maxiter: int):
    """Preconditioned conjugate gradients from x = 0; (x, iterations), x None on breakdown."""
    x = np.zeros_like(b)
    r = b.copy()
    z = M(r)
    p = z.copy()
    rz = float(r @ z)
    for k in range(1, maxiter + 1):
        Ap = A @ p
        pAp = float(p @ Ap)
        if not pAp > 0.0:
            return None, k
        step = rz / pAp
        x += step * p
        r -= step * Ap
        if np.linalg.norm(r) <= tol:
            return x, k
        z = M(r)
        rz_new = float(r @ z)
        p = z + (rz_new / rz) * p
        rz = rz_new
    return x, maxiter


def _bicgstab_right(A, b, M, tol: float, maxiter: int):
    """Right-preconditioned BiCGSTAB from x = 0 (its residual is that of A x = b); (x, iterations)."""
    x = np.zeros_like(b)
    r = b.copy()
    r_hat = r.copy()
    rho = alpha = omega = 1.0
    v = np.zeros_like(b)
    p = np.zeros_like(b)
    for k in range(1, maxiter + 1):
        rho_new = float(r_hat @ r)
        if rho_new == 0.0 or omega == 0.0:
            return None, k
        p = r + (rho_new / rho) * (alpha / omega) * (p - omega * v) if k > 1 else r.copy()
        rho = rho_new
        p_hat = M(p)
        v = A @ p_hat
        denom = float(r_hat @ v)
        if denom == 0.0:
            return None, k
        alpha = rho / denom
        s = r - alpha * v
        if np.linalg.norm(s) <= tol:
            return x + alpha * p_hat, k
        s_hat = M(s)
        t = A @ s_hat
        tt = float(t @ t)
        if tt == 0.0:
            return None, k
        omega = float(t @ s) / tt
        x += alpha * p_hat + omega * s_hat
        r = s - omega * t
        if np.linalg.norm(r) <= tol:
            return x, k
    return x, maxiter
