"""Axial heat transport in the solid bed between cells: radiation in series with conduction, implicit.

Each cell's solids are lumped at their heat-capacity-weighted mean temperature; neighbours exchange
through G = A / (dz_i/(2 k_i) + dz_j/(2 k_j)), k from
:func:`toolkit.correlations.breitbach_barthels_conductivity_W_mK`; backward Euler on the conduction
alone, so the heats sum to zero to round-off. Each particle takes its share at its own temperature
(:func:`bed_conduction`), so the shares sum to the cell's heat and none is driven past the temperature its
cell's neighbours hold. Details: ``docs/notes/gasifier1d.md`` (section ``conduction``).
"""

from __future__ import annotations

from typing import NamedTuple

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


class BedConduction(NamedTuple):
    """The bed conduction of one step, per cell (:func:`bed_conduction`)."""

    heat_W: np.ndarray
    """(n,) heat the cell's solids receive [W]; sums to 0."""
    rate_1_s: np.ndarray
    """(n,) G_i / (C_i + dt G_i) [1/s], G_i the sum of the cell's face conductances: a particle of heat
    capacity m c_p at T_p takes m c_p rate (target - T_p) [W]."""
    target_K: np.ndarray
    """(n,) the conductance-weighted mean of the neighbours' end-of-step temperatures [K] (the cell's own where
    it has no face)."""


def bed_conduction(C_J_K, T_K, G_W_K, dt_s):
    """The bed conduction of a step (:class:`BedConduction`): backward Euler on the cells' lumped solids, and
    each particle's share at its own temperature.

    Cell i's backward Euler, C_i (T_i' - T_i)/dt = G_i (T_c,i - T_i') with T_c,i the G-weighted mean of its
    neighbours' T', gives Q_i = C_i G_i (T_c,i - T_i)/(C_i + dt G_i): the same law for each particle, its
    m c_p for C_i and its start-of-step temperature for T_i, gives it m c_p G_i (T_c,i - T_p)/(C_i + dt G_i).
    These sum to Q_i exactly when C_i = sum N m c_p and T_i is their c_p-weighted mean at the same c_p
    (:meth:`.column.Column.heat_capacities_J_K`); a particle at T_i takes the cell's rate Q_i/C_i; and the
    share alone moves a particle toward T_c,i by the fraction dt G_i/(C_i + dt G_i) < 1 of its distance, never
    past it (a uniform rate Q_i/C_i would cool a cold particle in a cooling cell, or heat a hot one in a
    heating cell, without bound).
    """
    n = C_J_K.size
    T_K = np.asarray(T_K, dtype=float)
    if not G_W_K.any():
        return BedConduction(np.zeros(n), np.zeros(n), T_K.copy())
    T_new = _backward_euler_K(C_J_K, T_K, G_W_K, dt_s)
    flux = G_W_K * (T_new[1:] - T_new[:-1])   # into cell i from cell i+1
    Q = np.zeros(n)
    Q[:-1] += flux
    Q[1:] -= flux
    G_sum = np.zeros(n)
    G_sum[:-1] += G_W_K
    G_sum[1:] += G_W_K
    GT = np.zeros(n)
    GT[:-1] += G_W_K * T_new[1:]
    GT[1:] += G_W_K * T_new[:-1]
    faces = (G_sum > 0.0) & (C_J_K > 0.0)
    target = np.where(faces, GT / np.where(faces, G_sum, 1.0), T_K)
    rate = np.where(faces, G_sum / np.where(faces, C_J_K + dt_s * G_sum, 1.0), 0.0)
    return BedConduction(Q, rate, target)


def bed_conduction_W(C_J_K, T_K, G_W_K, dt_s):
    """(n,) heat [W] each cell's solids receive over the step (backward Euler, model notes); sums to 0."""
    return bed_conduction(C_J_K, T_K, G_W_K, dt_s).heat_W


def _backward_euler_K(C_J_K, T_K, G_W_K, dt_s):
    """(n,) the cells' lumped solid temperatures at the end of the step [K] (backward Euler)."""
    n = C_J_K.size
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
    return solve_banded((1, 1), ab, rhs)
