"""Volume fraction of a secondary phase from its own continuity (thesis Eq. 9), implicit and bounded.

With the face velocities of the phase held fixed, backward Euler and upwind
face values,

    (alpha - alpha^n) V/dt + sum_f u_f A alpha_upwind = S V/rho - r alpha V,

is linear in alpha; its matrix is an M-matrix (positive diagonal, non-positive
links, every column summing to V/dt + r V > 0), so alpha >= 0 whenever the
right-hand side is (the melt source S >= 0). ``r`` is the removal rate of a
`LiquidOutlet` (``inf``: alpha = 0 in its cells, which then absorb whatever
flows in). A phase enters through an inlet face with the inlet's alpha;
backflow through an outlet brings none of it.
"""
from __future__ import annotations

import numpy as np
from numba import njit

from ..grid import Grid, sl
from .linsolve import assemble, solve
from .momentum import to_faces
from .sequence_solve import SequenceSolver


def donor_is_lo(c: np.ndarray, vel_axis: np.ndarray, axis: int) -> np.ndarray:
    """Per face normal to ``axis``: True where the donor (upstream) cell is the one on the low side.

    A face at rest takes the side holding more of ``c`` (the side whose phase can start to move);
    the box sides have one cell only (the value of the mask there does not matter).
    """
    if _plain_3d(c, np.float64) and _plain_3d(vel_axis, np.float64) and vel_axis.shape == _face_shape(c, axis):
        return _donor_is_lo_nb(c, vel_axis, axis)
    first, last = sl(axis, slice(0, 1)), sl(axis, slice(-1, None))
    pad = np.concatenate([c[first], c, c[last]], axis=axis)
    lo, hi = pad[sl(axis, slice(None, -1))], pad[sl(axis, slice(1, None))]
    return (vel_axis > 0) | ((vel_axis == 0) & (lo >= hi))


def donor_faces(c: np.ndarray, take_lo: np.ndarray, axis: int) -> np.ndarray:
    """Cell field ``c`` on the faces normal to ``axis`` from the donor side (`donor_is_lo`); box sides: the cell."""
    if _plain_3d(c, np.float64) and _plain_3d(take_lo, np.bool_) and take_lo.shape == _face_shape(c, axis):
        return _donor_faces_nb(c, take_lo, axis)
    first, last = sl(axis, slice(0, 1)), sl(axis, slice(-1, None))
    pad = np.concatenate([c[first], c, c[last]], axis=axis)
    return np.where(take_lo, pad[sl(axis, slice(None, -1))], pad[sl(axis, slice(1, None))])


def _plain_3d(x, dtype) -> bool:
    return type(x) is np.ndarray and x.ndim == 3 and x.dtype == dtype


def _face_shape(c: np.ndarray, axis: int) -> tuple[int, ...]:
    shape = list(c.shape)
    shape[axis] += 1
    return tuple(shape)


@njit(cache=True)
def _donor_is_lo_nb(c, vel_axis, axis):
    """`donor_is_lo` of a 3D cell field: the face's cells are the clamped indices f - 1 and f along ``axis``."""
    n0, n1, n2 = vel_axis.shape
    m = c.shape[axis] - 1
    out = np.empty((n0, n1, n2), dtype=np.bool_)
    for i in range(n0):
        for j in range(n1):
            for k in range(n2):
                u = vel_axis[i, j, k]
                if u > 0:
                    out[i, j, k] = True
                elif u == 0:
                    if axis == 0:
                        lo, hi = c[max(i - 1, 0), j, k], c[min(i, m), j, k]
                    elif axis == 1:
                        lo, hi = c[i, max(j - 1, 0), k], c[i, min(j, m), k]
                    else:
                        lo, hi = c[i, j, max(k - 1, 0)], c[i, j, min(k, m)]
                    out[i, j, k] = lo >= hi
                else:
                    out[i, j, k] = False
    return out


def donor_share_faces(void: np.ndarray, share: np.ndarray, vel_axis: np.ndarray, axis: int) -> np.ndarray:
    """The face void times the donor cell's ``share`` (`donor_is_lo` of ``share``) on the faces normal to
    ``axis``; on a box side where the flow enters, the adjacent cell's void."""
    if (_plain_3d(void, np.float64) and _plain_3d(share, np.float64) and _plain_3d(vel_axis, np.float64)
            and share.shape == void.shape and vel_axis.shape == _face_shape(void, axis)):
        return _donor_share_faces_nb(void, share, vel_axis, axis)
    faces = to_faces(void, axis) * donor_faces(share, donor_is_lo(share, vel_axis, axis), axis)
    for end, inflow in ((sl(axis, slice(0, 1)), vel_axis[sl(axis, slice(0, 1))] > 0),
                        (sl(axis, slice(-1, None)), vel_axis[sl(axis, slice(-1, None))] < 0)):
        faces[end] = np.where(inflow, void[end], faces[end])
    return faces


@njit(cache=True)
def _donor_share_faces_nb(void, share, vel_axis, axis):
    """`donor_share_faces` of 3D fields in one pass (the same products)."""
    n0, n1, n2 = vel_axis.shape
    m = void.shape[axis]
    out = np.empty((n0, n1, n2))
    for i in range(n0):
        for j in range(n1):
            for k in range(n2):
                f = i if axis == 0 else (j if axis == 1 else k)
                if axis == 0:
                    lo, hi = (max(i - 1, 0), j, k), (min(i, m - 1), j, k)
                elif axis == 1:
                    lo, hi = (i, max(j - 1, 0), k), (i, min(j, m - 1), k)
                else:
                    lo, hi = (i, j, max(k - 1, 0)), (i, j, min(k, m - 1))
                u = vel_axis[i, j, k]
                if f == 0 and u > 0:
                    out[i, j, k] = void[hi]
                elif f == m and u < 0:
                    out[i, j, k] = void[lo]
                else:
                    take_lo = u > 0 or (u == 0 and share[lo] >= share[hi])
                    out[i, j, k] = 0.5 * (void[lo] + void[hi]) * (share[lo] if take_lo else share[hi])
    return out


@njit(cache=True)
def _donor_faces_nb(c, take_lo, axis):
    """`donor_faces` of a 3D cell field: the cell f - 1 (low) or f (high) along ``axis``, clamped to the box."""
    n0, n1, n2 = take_lo.shape
    m = c.shape[axis] - 1
    out = np.empty((n0, n1, n2))
    for i in range(n0):
        for j in range(n1):
            for k in range(n2):
                low = take_lo[i, j, k]
                if axis == 0:
                    out[i, j, k] = c[max(i - 1, 0), j, k] if low else c[min(i, m), j, k]
                elif axis == 1:
                    out[i, j, k] = c[i, max(j - 1, 0), k] if low else c[i, min(j, m), k]
                else:
                    out[i, j, k] = c[i, j, max(k - 1, 0)] if low else c[i, j, min(k, m)]
    return out


def upwind_face_alpha(grid: Grid, alpha: np.ndarray, vel: list[np.ndarray], inflow_alpha) -> list[np.ndarray]:
    """alpha on every face, taken from the upstream cell; ``inflow_alpha(axis, hi)`` on boundary inflow."""
    faces = []
    for a in range(3):
        u = vel[a]
        if _plain_3d(alpha, np.float64) and _plain_3d(u, np.float64) and u.shape == _face_shape(alpha, a):
            in_lo, in_hi = inflow_alpha(a, False), inflow_alpha(a, True)
            if isinstance(in_lo, (float, int)) and isinstance(in_hi, (float, int)):
                faces.append(_upwind_faces_nb(alpha, u, a, float(in_lo), float(in_hi)))
                continue
        lo = np.concatenate([np.zeros_like(alpha[sl(a, slice(0, 1))]), alpha], axis=a)
        hi = np.concatenate([alpha, np.zeros_like(alpha[sl(a, slice(0, 1))])], axis=a)
        f = np.where(u > 0, lo, hi)
        first, last = sl(a, slice(0, 1)), sl(a, slice(-1, None))
        f[first] = np.where(u[first] > 0, inflow_alpha(a, False), alpha[first])
        f[last] = np.where(u[last] < 0, inflow_alpha(a, True), alpha[last])
        faces.append(f)
    return faces


@njit(cache=True)
def _upwind_faces_nb(alpha, u, axis, in_lo, in_hi):
    """`upwind_face_alpha` along ``axis`` of a 3D field: the upstream cell's alpha on inner faces, on the box
    sides ``in_lo`` / ``in_hi`` where the flow enters and the adjacent cell's alpha otherwise."""
    n0, n1, n2 = u.shape
    m = alpha.shape[axis]
    out = np.empty((n0, n1, n2))
    for i in range(n0):
        for j in range(n1):
            for k in range(n2):
                f = i if axis == 0 else (j if axis == 1 else k)
                v = u[i, j, k]
                if axis == 0:
                    a_lo, a_hi = alpha[max(i - 1, 0), j, k], alpha[min(i, m - 1), j, k]
                elif axis == 1:
                    a_lo, a_hi = alpha[i, max(j - 1, 0), k], alpha[i, min(j, m - 1), k]
                else:
                    a_lo, a_hi = alpha[i, j, max(k - 1, 0)], alpha[i, j, min(k, m - 1)]
                if f == 0:
                    out[i, j, k] = in_lo if v > 0 else a_hi
                elif f == m:
                    out[i, j, k] = in_hi if v < 0 else a_lo
                else:
                    out[i, j, k] = a_lo if v > 0 else a_hi
    return out


def solve_volume_fraction(grid: Grid, *, alpha_old: np.ndarray, vel: list[np.ndarray], S_vol_1_s: np.ndarray,
                          removal_rate_1_s: np.ndarray, inflow_alpha, dt: float, method: str = "direct",
                          void: np.ndarray | None = None, density=None, solver: SequenceSolver | None = None):
    """New alpha of one phase from its own continuity (round-off negatives clipped to 0).

    Parameters
    ----------
    alpha_old : alpha at the start of the step, per cell.
    vel : face velocities of the phase [m/s].
    S_vol_1_s : volumetric source S_mass / rho per cell [1/s].
    removal_rate_1_s : removal rate per cell [1/s] (0: none; inf: emptied).
    inflow_alpha : callable (axis, hi) -> alpha entering through that box side.
    void : optional, per cell (1 - alpha_s)
        Given, a face carries the face void (cell mean) times the donor's share alpha / void
        (the primary phase's face fraction, see `solver`); the matrix stays an M-matrix.
    density : optional, (rho, rho_old, rho_faces) relative to a reference density
        A variable-density phase: its mass continuity (rho alpha - rho^n alpha^n) V/dt + sum_f rho_f Q_f
        alpha_f = S V/rho_ref, with ``rho_faces`` the upwind face densities (so still an M-matrix).

    solver : optional `SequenceSolver` of this phase's systems over the step (else `linsolve.solve` with
        ``method``).

    The clipping is a mass defect; `continuity_residual_m3_s` of the result shows it.
    """
    n = grid.shape
    V = grid.cell_volume_m3
    finite = np.isfinite(removal_rate_1_s)
    # unknown x = alpha / cap; a face carries Q cap_f x_donor
    cap = np.ones(n) if void is None else np.where(void > 0, void, 1.0)
    diag = (1.0 / dt + np.where(finite, removal_rate_1_s, 0.0)) * V * cap
    b = alpha_old * V / dt + S_vol_1_s * V
    if density is not None:
        diag = diag * density[0]
        b = alpha_old * density[1] * V / dt + S_vol_1_s * V
    links = []
    for a in range(3):
        Q0 = vel[a] * grid.face_area_m2(a) * (1.0 if density is None else density[2][a])
        Q = Q0 * (1.0 if void is None else to_faces(cap, a))
        lo, hi = sl(a, slice(None, -1)), sl(a, slice(1, None))
        Qi = Q[sl(a, slice(1, -1))]
        diag[lo] += np.maximum(Qi, 0.0)
        diag[hi] += np.maximum(-Qi, 0.0)
        links.append((a, -np.maximum(-Qi, 0.0), -np.maximum(Qi, 0.0)))
        for hi_side, end in ((False, slice(0, 1)), (True, slice(-1, None))):
            sign = 1.0 if hi_side else -1.0
            diag[sl(a, end)] += np.maximum(sign * Q[sl(a, end)], 0.0)
            b[sl(a, end)] += np.maximum(-sign * Q0[sl(a, end)], 0.0) * inflow_alpha(a, hi_side)
    emptied = grid.solid_mask | ~finite
    diag = np.where(emptied, 1.0, diag)
    b = np.where(emptied, 0.0, b)
    A = assemble(n, diag, links, keep_rows=~emptied)
    if solver is None:
        x = solve(A, b.ravel(), method=method, what="volume fraction").reshape(n)
    else:
        x = solver.solve(A, b.ravel()).reshape(n)
    return np.maximum(np.where(emptied, 0.0, x * cap), 0.0)


def continuity_residual_m3_s(grid: Grid, *, alpha, alpha_old, face_alpha, vel, S_vol_1_s, dt: float) -> np.ndarray:
    """(alpha - alpha^n) V/dt + sum_f alpha_f A u_f - S V/rho per cell [m^3/s] (zero in masked cells).

    In the cells of a `LiquidOutlet` this is minus the volume removed per second.
    """
    V = grid.cell_volume_m3
    fields = (alpha, alpha_old, S_vol_1_s, *face_alpha, *vel)
    if all(isinstance(f, np.ndarray) and f.dtype == np.float64 and f.ndim == 3 for f in fields):
        area = np.array([grid.face_area_m2(a) for a in range(3)])
        return _continuity_residual_nb(grid.fluid, alpha, alpha_old, S_vol_1_s, tuple(face_alpha), tuple(vel),
                                       area, V, float(dt))
    div = sum(np.diff(face_alpha[a] * grid.face_area_m2(a) * vel[a], axis=a) for a in range(3))
    return np.where(grid.fluid, (alpha - alpha_old) * V / dt + div - S_vol_1_s * V, 0.0)


@njit(cache=True)
def _continuity_residual_nb(fluid, alpha, alpha_old, S_vol_1_s, face_alpha, vel, area, V, dt):
    """`continuity_residual_m3_s` of float64 fields in one pass (its numpy form's operations, in its order)."""
    n0, n1, n2 = alpha.shape
    out = np.empty((n0, n1, n2))
    fa0, fa1, fa2 = face_alpha
    u0, u1, u2 = vel
    for i in range(n0):
        for j in range(n1):
            for k in range(n2):
                if not fluid[i, j, k]:
                    out[i, j, k] = 0.0
                    continue
                d0 = fa0[i + 1, j, k] * area[0] * u0[i + 1, j, k] - fa0[i, j, k] * area[0] * u0[i, j, k]
                d1 = fa1[i, j + 1, k] * area[1] * u1[i, j + 1, k] - fa1[i, j, k] * area[1] * u1[i, j, k]
                d2 = fa2[i, j, k + 1] * area[2] * u2[i, j, k + 1] - fa2[i, j, k] * area[2] * u2[i, j, k]
                div = 0.0 + d0 + d1 + d2  # the 0 that sum() starts from
                out[i, j, k] = (alpha[i, j, k] - alpha_old[i, j, k]) * V / dt + div - S_vol_1_s[i, j, k] * V
    return out
