"""Axial heat transport in the solid bed between cells: radiation in series with conduction, implicit.

Each cell's solids are lumped at their heat-capacity-weighted mean temperature; neighbours exchange
through G = A / (dz_i/(2 k_i) + dz_j/(2 k_j)), k from
:func:`toolkit.correlations.breitbach_barthels_conductivity_W_mK`; backward Euler on the conduction
alone, so the heats sum to zero to round-off. Details: ``docs/notes/gasifier1d.md`` (section
``conduction``).
"""

from __future__ import annotations

import numpy as np
from scipy.linalg import solve_banded

from cdmelt.toolkit.correlations import breitbach_barthels_conductivity_W_mK
from cdmelt.reduced.gasifier1d.grid import shaft_diameter_m


def face_conductances_W_K(params, grid, T_K, diameter_m, holds):
    """(n-1,) conductance between cell i and i+1 [W/K]; 0 where either cell holds no solids."""
    both = holds[:-1] & holds[1:]
    G = np.zeros(grid.n - 1)
    if not both.any():
        return G
    k = np.zeros(grid.n)
    k[holds] = breitbach_barthels_conductivity_W_mK(T_K[holds], diameter_m[holds], params.bed_voidage,
                                                   params.bed_emissivity, params.bed_particle_conductivity_W_mK)
    dz = grid.z_hi_m - grid.z_lo_m
    area = np.pi * shaft_diameter_m(params, grid.z_hi_m[:-1]) ** 2 / 4.0
    lo, hi = np.flatnonzero(both), np.flatnonzero(both) + 1
    G[lo] = area[lo] / (0.5 * dz[lo] / k[lo] + 0.5 * dz[hi] / k[hi])
    return G


def bed_conduction_W(C_J_K, T_K, G_W_K, dt_s):
    """(n,) heat [W] each cell's solids receive over the step (backward Euler, model notes); sums to 0."""
    n = C_J_K.size
    if not G_W_K.any():
        return np.zeros(n)
    diag = C_J_K / dt_s
    diag[:-1] += G_W_K
    diag[1:] += G_W_K
    empty = C_J_K <= 0.0
    diag[empty] = 1.0          # cells without solids: no faces, T' = T (their G are 0)
    ab = np.zeros((3, n))
    ab[0, 1:] = -G_W_K
    ab[1] = diag
    ab[2, :-1] = -G_W_K
    rhs = np.where(empty, T_K, C_J_K / dt_s * T_K)
    T_new = solve_banded((1, 1), ab, rhs)
    flux = G_W_K * (T_new[1:] - T_new[:-1])   # into cell i from cell i+1
    Q = np.zeros(n)
    Q[:-1] += flux
    Q[1:] -= flux
    return Q
