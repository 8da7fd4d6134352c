"""Phase-coupled pressure correction (SIMPLE family, docs/design.md).

All phases share one pressure. The correction p' makes the summed *volumetric*
continuity of all phases hold,

    sum_phases [ (alpha - alpha^n) V/dt + sum_f alpha_f A u_f - S_mass V / rho ] = 0,

with u_f = u*_f - d_f (p'_hi - p'_lo) from each phase's momentum (d = alpha A / a_P;
with interphase drag, d_f of each phase comes from the per-face phase-coupled
correction of `coupled.correction_coefficients`).
With one phase and alpha_f = 1 - alpha_s prescribed this is its continuity
(thesis Eq. 1) divided by the constant density. Outlets hold p' = 0.
"""
from __future__ import annotations

import numpy as np
from numba import njit

from ..grid import Grid, sl
from .linsolve import assemble, solve
from .momentum import pressure_difference, to_faces
from .sequence_solve import SequenceSolver


def volume_fluxes(grid: Grid, alpha: np.ndarray, vel: list[np.ndarray]) -> list[np.ndarray]:
    """alpha_face A u on every face [m^3/s]."""
    return [to_faces(alpha, a) * grid.face_area_m2(a) * vel[a] for a in range(3)]


def divergence(grid: Grid, flux: list[np.ndarray]) -> np.ndarray:
    """Net outflow of each cell of a face flux."""
    return sum(np.diff(flux[a], axis=a) for a in range(3))


def volume_imbalance(grid: Grid, alphas, alphas_old, vels, S_mass_vol, dt: float) -> np.ndarray:
    """Summed volumetric continuity residual per cell [m^3/s] (zero in masked cells)."""
    V = grid.cell_volume_m3
    r = np.zeros(grid.shape)
    for alpha, alpha_old, vel, s in zip(alphas, alphas_old, vels, S_mass_vol):
        r += (alpha - alpha_old) * V / dt + divergence(grid, volume_fluxes(grid, alpha, vel)) - s * V
    return np.where(grid.fluid, r, 0.0)


def solve_correction_faces(grid: Grid, C: list[np.ndarray], residual: np.ndarray, *,
                           method: str = "direct", solver: SequenceSolver | None = None) -> np.ndarray:
    """Pressure correction p' [Pa] for face coefficients C [m^3/(s Pa)]: volume flux' = -C (p'_hi - p'_lo).

    C is sum over phases of (alpha on the face, as the phase's flux uses it) * A * D_phase.
    Cells without a face coefficient, masked cells and (without a pressure patch) the reference cell
    hold p' = 0. Solved by `linsolve.solve` with ``method``, or by ``solver`` (a `SequenceSolver` of the
    step's pressure corrections) where one is given: with a method other than 'direct' its matrix also
    drops the links of the other cells to those holding p' = 0 (which multiply a zero), so that it is
    symmetric positive definite; the solution is the same.
    """
    n = grid.shape
    compiled = all(type(c) is np.ndarray and c.dtype == np.float64 and c.shape == grid.face_shape(a)
                   for a, c in enumerate(C))
    diag = _face_sums_nb(C[0], C[1], C[2]) if compiled else np.zeros(n)
    links = []
    for a in range(3):
        Ci = C[a][sl(a, slice(1, -1))]
        links.append((a, -Ci, -Ci))
        if not compiled:
            diag[sl(a, slice(None, -1))] += Ci
            diag[sl(a, slice(1, None))] += Ci
            diag[sl(a, slice(0, 1))] += C[a][sl(a, slice(0, 1))]
            diag[sl(a, slice(-1, None))] += C[a][sl(a, slice(-1, None))]
    b = -residual.copy()
    isolated = (diag <= 0.0) | grid.solid_mask
    if not grid.has_pressure_patch():
        isolated.flat[np.flatnonzero(grid.fluid)[0]] = True  # reference cell: p' = 0
    diag = np.where(isolated, 1.0, diag)
    b[isolated] = 0.0
    if solver is None or solver.method == "direct":
        A = assemble(n, diag, links, keep_rows=~isolated)
        if solver is not None:
            return solver.solve(A, b.ravel()).reshape(n)
        return solve(A, b.ravel(), method=method, what="pressure correction").reshape(n)
    keep = ~isolated
    links = [(a, upper * keep[sl(a, slice(1, None))], lower * keep[sl(a, slice(None, -1))])
             for a, upper, lower in links]
    return solver.solve(assemble(n, diag, links, keep_rows=keep), b.ravel()).reshape(n)


@njit(cache=True)
def _face_sums_nb(c0, c1, c2):
    """Per cell, the sum of the coefficients of its six faces (face arrays of the three axes), added in the
    order of the numpy form of `solve_correction_faces`: per axis the high face, the low face (inner faces),
    then the box sides' faces."""
    n0, n1, n2 = c0.shape[0] - 1, c1.shape[1] - 1, c2.shape[2] - 1
    diag = np.zeros((n0, n1, n2))
    for i in range(n0):
        for j in range(n1):
            for k in range(n2):
                d = diag[i, j, k]
                if i < n0 - 1:
                    d += c0[i + 1, j, k]
                if i > 0:
                    d += c0[i, j, k]
                if i == 0:
                    d += c0[0, j, k]
                if i == n0 - 1:
                    d += c0[n0, j, k]
                if j < n1 - 1:
                    d += c1[i, j + 1, k]
                if j > 0:
                    d += c1[i, j, k]
                if j == 0:
                    d += c1[i, 0, k]
                if j == n1 - 1:
                    d += c1[i, n1, k]
                if k < n2 - 1:
                    d += c2[i, j, k + 1]
                if k > 0:
                    d += c2[i, j, k]
                if k == 0:
                    d += c2[i, j, 0]
                if k == n2 - 1:
                    d += c2[i, j, n2]
                diag[i, j, k] = d
    return diag


def velocity_correction(grid: Grid, d_coef: list[np.ndarray], p_corr: np.ndarray) -> list[np.ndarray]:
    """u' = -d (p'_hi - p'_lo) on every face (outlets hold p' = 0)."""
    return [-d_coef[a] * pressure_difference(grid, p_corr, a, correction=True) for a in range(3)]
