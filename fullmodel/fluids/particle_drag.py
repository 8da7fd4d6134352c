"""Particle–phase drag evaluated on the faces, so that a phase can advance into cells that hold none of it.

The pairwise laws (thesis Eq. 47–50; Gidaspow is Ergun for alpha_q <= 0.8) give
K ~ 150 alpha_s^2 mu / (alpha_q d^2) for a vanishing phase q. Averaged from the
cells onto a face, the near-infinite K of a dry cell stops the face beside it,
and a liquid front cannot enter a dry bed. Here K is evaluated on each face
with the fraction of the face's donor cell, the same alpha that carries the
face's flux and its pressure and gravity force (`volume_fraction.donor_faces`),
and the donor's viscosity. The face then holds the donor's own drag balance,
u_f = alpha_d (-dp/dn + rho g_n) / K(alpha_d) at terminal speed, and its flux
alpha_d u_f is the donor's: the upwind (Godunov) flux of the kinematic wave the
trickle front is. As alpha_d -> 0 the law is evaluated at no less than
`ALPHA_Q_MIN`, so K stays finite, and u_f falls like alpha_d^2 (the Ergun film
limit) with the force, so the flux goes smoothly to zero.

The donor is the cell upstream of the push on the phase, -dp/dn + rho g_n (`push_is_lo`),
not of the iterate's velocity. Drag-dominated, the slip u_f - v_p has the push's sign, so the
two agree at the solution; but the velocity rule has no fixed point on a face above a wet cell
under a dry one: with the wet cell as donor the face drains (u < 0), which makes the dry cell
the donor, whose huge K stops the face (u -> 0), which at rest makes the wet cell the donor
again; the outer iterations cycle (momentum residual 1e-2 to 4, never converged). By the push,
u_f = v_p + alpha_d F / K(alpha_d) is continuous where F changes sign (both sides -> v_p).
"""
from __future__ import annotations

import numpy as np

from cdmelt.toolkit.correlations import DRAG_PAIR

from ..grid import Grid, sl
from .interphase import ALPHA_Q_MIN
from .momentum import pressure_difference, to_faces, to_faces_weighted
from .volume_fraction import donor_faces, donor_is_lo


def face_slip_m_s(grid: Grid, vel: list[np.ndarray], v_p: list[np.ndarray], axis: int) -> np.ndarray:
    """|u - v_p| on the faces normal to ``axis`` [m/s]: the face's own normal velocity, the other components
    from the cell centres (means onto the face); v_p per cell."""
    slip2 = (vel[axis] - to_faces(v_p[axis], axis)) ** 2
    for a in range(3):
        if a != axis:
            u_cell = 0.5 * (vel[a][sl(a, slice(None, -1))] + vel[a][sl(a, slice(1, None))])
            slip2 = slip2 + to_faces(u_cell - v_p[a], axis) ** 2
    return np.sqrt(slip2)


def push_is_lo(grid: Grid, *, p_Pa: np.ndarray, rho_kg_m3: float, gravity_m_s2, alpha: np.ndarray,
               vel_axis: np.ndarray, axis: int) -> np.ndarray:
    """Per face normal to ``axis``: True where the donor of the face drag and force is the low-side cell.

    The donor is upstream of the push per unit fraction, F = -(p_hi - p_lo)/h + rho g [N/m^3]; where F is
    exactly 0 (no pressure difference, no gravity along ``axis``), upstream of the velocity (`donor_is_lo`).
    p_Pa [Pa] per cell, padded with the outlet pressures (`momentum.pressure_difference`); rho_kg_m3 [kg/m^3];
    gravity_m_s2 [m/s^2] vector; alpha [-] per cell and vel_axis [m/s] per face for the fallback.
    """
    push = -pressure_difference(grid, p_Pa, axis) / grid.h[axis] + rho_kg_m3 * gravity_m_s2[axis]
    return np.where(push != 0.0, push > 0.0, donor_is_lo(alpha, vel_axis, axis))


def particle_K_faces(grid: Grid, law: str, *, alpha_s: np.ndarray, d_p_m: np.ndarray, alpha: np.ndarray,
                     mu_Pa_s: np.ndarray, rho_kg_m3: float, vel: list[np.ndarray], v_p: list[np.ndarray],
                     axis: int, take_lo: np.ndarray | None = None) -> np.ndarray:
    """Particle–phase exchange coefficient K on the faces normal to ``axis`` [kg/(m^3 s)].

    Parameters
    ----------
    law : str
        Name in `toolkit.correlations.DRAG_PAIR` (the particles are p, the phase q).
    alpha_s : solid fraction per cell [-]; on the face the mean of the two cells.
    d_p_m : particle diameter per cell [m]; on the face the alpha_s-weighted mean.
    alpha : fraction of the phase per cell [-]; on the face the donor cell's (`donor_is_lo`).
    mu_Pa_s : viscosity of the phase per cell [Pa s]; on the face the donor cell's.
    rho_kg_m3 : density of the phase [kg/m^3].
    vel : the phase's face velocities [m/s]; v_p : particle velocity per cell [m/s].
    take_lo : the donor per face (`push_is_lo`); by default upstream of ``vel`` (`donor_is_lo`).

    Returns
    -------
    ndarray, shape grid.face_shape(axis)
        K with the law at alpha_q = max(alpha_donor, ALPHA_Q_MIN); 0 on faces without solid.
    """
    if take_lo is None:
        take_lo = donor_is_lo(alpha, vel[axis], axis)
    alpha_q = np.clip(donor_faces(alpha, take_lo, axis), ALPHA_Q_MIN, 1.0)
    mu = donor_faces(mu_Pa_s, take_lo, axis)
    alpha_p = np.clip(to_faces(alpha_s, axis), 0.0, 1.0)
    d = np.where(alpha_p > 0, to_faces_weighted(d_p_m, axis, alpha_s), 1.0)
    K = DRAG_PAIR[law](alpha_p, alpha_q, rho_kg_m3, mu, d, face_slip_m_s(grid, vel, v_p, axis))
    return np.where(alpha_p > 0, K, 0.0)
