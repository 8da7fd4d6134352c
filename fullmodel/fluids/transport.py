"""Implicit upwind transport of a cell scalar of a variable-density phase, in continuity-consistent form.

For a scalar phi per unit mass (a mass fraction, an enthalpy) with the face
mass fluxes F of the phase, its start-of-step mass m^n = rho^n alpha^n V and
its mass source S V [kg/s] per cell, the conservative balance minus phi_P times
the phase's continuity is

    m^n (phi_P - phi^n)/dt + sum_in |F| (phi_P - phi_up) + S V phi_P = (source of phi) V,

(backward Euler, upwind). Its matrix is an M-matrix whose rows sum to
m^n/dt + S V, so a uniform phi is an exact solution wherever the sources
match, phi stays within the bounds of its old values, inflows and sources,
and the mass fractions, all solved with this one matrix, sum to 1 to
round-off. The conservative balance then holds up to phi_P r per cell, r the
phase's continuity residual [kg/s] (`defect`), which the solver books.
Masked cells keep phi^n. A box side brings phi_b where mass enters through it.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla
from scipy.linalg import lapack

from ..grid import Grid, sl
from .linsolve import BANDED_MAX_HALF_BANDWIDTH, StencilMatrix, assemble

_gbsv = lapack.get_lapack_funcs("gbsv", (np.zeros(1),))

SIDES = tuple((a, hi) for a in range(3) for hi in (False, True))


def side_slice(a: int, hi: bool) -> tuple:
    """Index of the faces (and of the adjacent cells) on one box side, along ``a``."""
    return sl(a, slice(-1, None) if hi else slice(0, 1))


@dataclass
class AdvectiveOperator:
    """The transport matrix's parts: ``diag`` and ``links`` (a `linsolve.StencilMatrix`), the start-of-step
    mass over dt ``storage_kg_s`` per cell, and per box side the mass entering ``inflow_kg_s`` and leaving
    ``outflow_kg_s`` per boundary cell [kg/s]."""

    diag: np.ndarray
    links: list
    storage_kg_s: np.ndarray
    inflow_kg_s: dict
    outflow_kg_s: dict
    fluid: np.ndarray

    def matrix(self, extra_diag: np.ndarray | None = None, extra_links: list | None = None) -> StencilMatrix:
        """The system's matrix, masked cells as identity rows; ``extra_*`` added (conduction, exchange)."""
        diag = self.diag if extra_diag is None else self.diag + extra_diag
        links = self.links if extra_links is None else [
            (a, u + eu, lo + el) for (a, u, lo), (_, eu, el) in zip(self.links, extra_links)]
        return assemble(diag.shape, np.where(self.fluid, diag, 1.0), links, keep_rows=self.fluid)


def advective_operator(grid: Grid, *, mass_old_kg: np.ndarray, mass_flux: list[np.ndarray],
                       source_kg_s: np.ndarray, dt: float) -> AdvectiveOperator:
    """Assemble the continuity-consistent upwind operator (module docstring).

    ``mass_old_kg``: rho^n alpha^n V per cell; ``mass_flux``: face mass fluxes [kg/s] (positive along +axis);
    ``source_kg_s``: the phase's mass source S V per cell, >= 0.
    """
    storage = mass_old_kg / dt
    diag = storage + source_kg_s
    links = []
    inflow, outflow = {}, {}
    for a in range(3):
        F = mass_flux[a][sl(a, slice(1, -1))]
        lo, hi = sl(a, slice(None, -1)), sl(a, slice(1, None))
        into_hi, into_lo = np.maximum(F, 0.0), np.maximum(-F, 0.0)
        diag[hi] += into_hi
        diag[lo] += into_lo
        links.append((a, -into_lo, -into_hi))
        for side in (False, True):
            Fb = mass_flux[a][side_slice(a, side)]
            out = Fb if side else -Fb
            inflow[(a, side)] = np.maximum(-out, 0.0)
            outflow[(a, side)] = np.maximum(out, 0.0)
            diag[side_slice(a, side)] += inflow[(a, side)]
    fluid = grid.fluid
    return AdvectiveOperator(diag, links, storage, inflow, outflow, fluid)


def rhs(op: AdvectiveOperator, phi_old: np.ndarray, source: np.ndarray, boundary: dict) -> np.ndarray:
    """Right-hand side m^n phi^n/dt + source + sum_sides inflow phi_b; masked cells phi^n.

    ``phi_old``, ``source`` [phi kg/s] per cell; ``boundary[(axis, hi)]`` phi_b on that side's cells
    (arrays of the side's shape or scalars), phi_P where a side does not give it.
    """
    b = op.storage_kg_s * phi_old + source
    for side, q in op.inflow_kg_s.items():
        if side in boundary:
            b[side_slice(*side)] += q * boundary[side]
    return np.where(op.fluid, b, phi_old)


def outflow_diag(op: AdvectiveOperator, boundary: dict) -> np.ndarray:
    """The diagonal less the inflow of sides that give no phi_b (there phi_b = phi_P: no term)."""
    d = np.zeros_like(op.diag)
    for side, q in op.inflow_kg_s.items():
        if side not in boundary:
            d[side_slice(*side)] -= q
    return d


def solve_many(A: StencilMatrix, B: np.ndarray) -> np.ndarray:
    """Solve A X = B for several right-hand sides B (n_rhs, n) with one factorisation."""
    B = np.atleast_2d(B)
    # the half bandwidth of `linsolve`'s numbering (longest axis outermost): the points of one layer
    if int(np.prod(A.shape)) // max(A.shape) <= BANDED_MAX_HALF_BANDWIDTH:
        ab, k, order = A.banded()
        rhs_ = np.empty((A.n, B.shape[0]))
        rhs_[order] = B.T
        _, _, y, info = _gbsv(k, k, ab, rhs_, overwrite_ab=True, overwrite_b=True)
        X = np.full_like(rhs_, np.nan) if info != 0 else y[order]
    else:
        X = spla.splu(sp.csc_matrix(A.tocsr())).solve(np.ascontiguousarray(B.T))
    return X.T


def boundary_flows(op: AdvectiveOperator, phi: np.ndarray, boundary: dict) -> tuple[float, float]:
    """(in, out) of phi through the box sides [phi kg/s]: inflow phi_b (phi_P where not given), outflow phi_P."""
    f_in = f_out = 0.0
    for side in SIDES:
        s = side_slice(*side)
        cell = phi[s]
        f_out += float(np.sum(op.outflow_kg_s[side] * cell))
        f_in += float(np.sum(op.inflow_kg_s[side] * boundary.get(side, cell)))
    return f_in, f_out


def defect(phi: np.ndarray, residual_kg_s: np.ndarray, fluid: np.ndarray) -> float:
    """What the non-conservative form leaves of phi's balance [phi kg/s]: sum phi_P r, r the continuity residual."""
    return float(np.sum(np.where(fluid, phi * residual_kg_s, 0.0)))
