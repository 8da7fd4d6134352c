"""Implicit, conservative enthalpy equation of one phase (thesis Eq. 3–4).

    (rho alpha h V - rho alpha^n h^n V)/dt + sum_f F_f h_f - sum_f (alpha k / cp) A dh/dn
        = (S_heat + Q_pf) V + H_pf V (T_p - T)

h = cp (T - T_ref), upwind h_f, and the mass fluxes F of the corrected
velocities. Walls, symmetry planes and masked cells are adiabatic; inlets fix
T (convection and conduction through the face), outlets take zero-gradient h
and let backflow in at the patch temperature. The pressure work and viscous
heating of Eq. 3 are neglected (incompressible, slow flow).

An ideal-gas phase (`assemble_gas_enthalpy`) carries its absolute mixture
enthalpy h(T, Y) in the continuity-consistent form of `transport`, with
conduction k grad T.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..grid import T_REF_K, Grid, sl
from . import transport
from .linsolve import assemble
from .state import FluidPhase


def _boundary_terms(grid: Grid, phase: FluidPhase, gamma: np.ndarray, mass_flux, a: int, hi: bool):
    """(a_P, b) contributions of one box side, and its patch enthalpy, for the adjacent cells."""
    end = sl(a, slice(-1, None) if hi else slice(0, 1))
    patch = grid.patch(a, hi)
    F = mass_flux[a][end]
    out = F if hi else -F
    h_b = float(phase.enthalpy_J_kg(patch.T_K))
    zero = np.zeros_like(F)
    if patch.kind == "inlet":
        D = np.where(grid.fluid[end], gamma[end] * grid.face_area_m2(a) / (0.5 * grid.h[a]), 0.0)
        return end, np.maximum(out, 0.0) + D, (np.maximum(-out, 0.0) + D) * h_b, D, h_b
    if patch.kind == "outlet":
        return end, np.maximum(out, 0.0), np.maximum(-out, 0.0) * h_b, zero, h_b
    return end, zero, zero, zero, h_b


def assemble_enthalpy(grid: Grid, phase: FluidPhase, *, alpha, alpha_old, h_old, mass_flux, k_eff, coupling,
                      dt: float, removal_kg_s=None, alpha_floor: float = 0.0):
    """Enthalpy system A h = b of one phase (masked cells are rows h = h_old).

    ``removal_kg_s`` per cell (a `LiquidOutlet` sink) takes the phase at its own
    enthalpy (adds R to a_P). ``alpha_floor``: where alpha < alpha_floor the
    storage term gets rho (alpha_floor - alpha) V (h - h_old) / dt extra, so that a
    phase absent from a cell keeps a defined enthalpy; the energy this costs the
    balance is `floor_energy_J`.
    """
    n = grid.shape
    V = grid.cell_volume_m3
    cp = phase.cp_J_kgK
    gamma = alpha * k_eff / cp
    H = coupling.H_pf_W_m3K * V
    hold = phase.rho_kg_m3 * np.maximum(alpha_floor - alpha, 0.0) * V / dt
    a_P = phase.rho_kg_m3 * alpha * V / dt + H / cp + hold
    b = (phase.rho_kg_m3 * alpha_old * V / dt * h_old + hold * h_old
         + (coupling.S_heat_W_m3 + coupling.Q_pf_W_m3) * V + H * (coupling.T_p_K - T_REF_K))
    if removal_kg_s is not None:
        a_P = a_P + removal_kg_s
    links = []
    for a in range(3):
        lo, hi = sl(a, slice(None, -1)), sl(a, slice(1, None))
        F = mass_flux[a][sl(a, slice(1, -1))]
        both = grid.fluid[lo] & grid.fluid[hi]
        D = np.where(both, 0.5 * (gamma[lo] + gamma[hi]) * grid.face_area_m2(a) / grid.h[a], 0.0)
        a_P[lo] += np.maximum(F, 0.0) + D
        a_P[hi] += np.maximum(-F, 0.0) + D
        links.append((a, -(np.maximum(-F, 0.0) + D), -(np.maximum(F, 0.0) + D)))
        for side in (False, True):
            end, dP, db, _, _ = _boundary_terms(grid, phase, gamma, mass_flux, a, side)
            a_P[end] += dP
            b[end] += db
    solid = grid.solid_mask
    a_P = np.where(solid, 1.0, a_P)
    b = np.where(solid, h_old, b)
    return assemble(n, a_P, links, keep_rows=~solid), b.ravel()


def floor_energy_J(grid: Grid, phase: FluidPhase, *, alpha, h, h_old, alpha_floor: float) -> float:
    """Energy [J] the alpha floor of `assemble_enthalpy` created over the step: stored change minus flows.

    The floor stores rho (alpha_floor - alpha) V (h - h_old) that the inventory rho alpha h V does not
    hold, so the inventory falls short of the flows by that much.
    """
    hold = phase.rho_kg_m3 * np.maximum(alpha_floor - alpha, 0.0) * grid.cell_volume_m3
    return -float(np.sum(np.where(grid.fluid, hold * (h - h_old), 0.0)))


def boundary_energy_flow_W(grid: Grid, phase: FluidPhase, *, alpha, h, mass_flux, k_eff) -> tuple[float, float]:
    """Energy (enthalpy, by convection and conduction) entering and leaving through the patches [W]."""
    gamma = alpha * k_eff / phase.cp_J_kgK
    e_in = e_out = 0.0
    for a in range(3):
        for hi in (False, True):
            end, _, _, D, h_b = _boundary_terms(grid, phase, gamma, mass_flux, a, hi)
            F = mass_flux[a][end]
            out = F if hi else -F
            h_P = h[end]
            upwind = np.where(out > 0, h_P, h_b)
            net_out = out * upwind + D * (h_P - h_b)
            e_out += float(np.sum(np.maximum(net_out, 0.0)))
            e_in += float(np.sum(np.maximum(-net_out, 0.0)))
    return e_in, e_out


def boundary_mass_flow_kg_s(grid: Grid, mass_flux) -> tuple[float, float]:
    """Mass entering and leaving through the patches [kg/s]."""
    m_in = m_out = 0.0
    for a in range(3):
        for hi, end in ((False, slice(0, 1)), (True, slice(-1, None))):
            F = mass_flux[a][sl(a, end)]
            out = F if hi else -F
            m_out += float(np.sum(np.maximum(out, 0.0)))
            m_in += float(np.sum(np.maximum(-out, 0.0)))
    return m_in, m_out


@dataclass
class GasEnthalpyTerms:
    """What `assemble_gas_enthalpy` linearised about the iterate (T*, h*, c_p*), for booking the flows
    of the solved h exactly as the equation used them: per inlet side its conductance ``G_b`` [W/K] per
    boundary cell and the patch T_b, h_b; per cell the exchange H V [W/K] and T*, h*, c_p*."""

    G_b: dict
    T_b: dict
    h_b: dict
    HV: np.ndarray
    T_star: np.ndarray
    h_star: np.ndarray
    cp_star: np.ndarray


def assemble_gas_enthalpy(grid: Grid, op, *, alpha, k_eff, h_old, T_star, h_star, cp_star, coupling,
                          boundary_h: dict, inlet_T: dict):
    """Enthalpy system of an ideal-gas phase in the continuity-consistent form of `transport`.

    h is the mixture's absolute enthalpy h(T, Y) [J/kg]. Convection: the upwind operator ``op``
    (`transport.advective_operator`); ``boundary_h[(axis, hi)]``: h of what enters through that side.
    Conduction is k grad T: implicit in h through (k/c_p) grad h with the difference to k grad T* of
    the iterate added explicitly (exact once the outer iterations converge, and free of the spurious
    flux (k/c_p) sum h_i grad Y_i that (k/c_p) grad h alone would carry between compositions); across
    an inlet side to the patch temperature ``inlet_T[(axis, hi)]`` over half a cell. Sources:
    S_heat + Q_pf and the exchange H_pf (T_p - T), linearised as T = T* + (h - h*)/c_p*.
    Returns (matrix, rhs, `GasEnthalpyTerms`).
    """
    V = grid.cell_volume_m3
    fluid = grid.fluid
    ak = np.where(fluid, alpha * k_eff, 0.0)
    HV = np.where(fluid, coupling.H_pf_W_m3K, 0.0) * V
    extra_diag = HV / cp_star
    b = transport.rhs(op, h_old, (coupling.S_heat_W_m3 + coupling.Q_pf_W_m3) * V
                      + HV * (coupling.T_p_K - T_star + h_star / cp_star), boundary_h)
    extra_diag = extra_diag + transport.outflow_diag(op, boundary_h)
    links = []
    for a in range(3):
        lo, hi = sl(a, slice(None, -1)), sl(a, slice(1, None))
        both = fluid[lo] & fluid[hi]
        G = np.where(both, 0.5 * (ak[lo] + ak[hi]) * grid.face_area_m2(a) / grid.h[a], 0.0)
        g = G / (0.5 * (cp_star[lo] + cp_star[hi]))
        extra_diag[lo] += g
        extra_diag[hi] += g
        links.append((a, -g, -g))
        corr = G * (T_star[hi] - T_star[lo]) - g * (h_star[hi] - h_star[lo])  # into lo, out of hi [W]
        b[lo] += np.where(fluid[lo], corr, 0.0)
        b[hi] -= np.where(fluid[hi], corr, 0.0)
    G_b = {}
    for side, T_b in inlet_T.items():
        s = transport.side_slice(*side)
        G_b[side] = np.where(fluid[s], ak[s] * grid.face_area_m2(side[0]) / (0.5 * grid.h[side[0]]), 0.0)
        extra_diag[s] += G_b[side] / cp_star[s]
        b[s] += np.where(fluid[s], G_b[side] * (T_b - T_star[s]) + G_b[side] * h_star[s] / cp_star[s], 0.0)
    A = op.matrix(extra_diag, links)
    terms = GasEnthalpyTerms(G_b, dict(inlet_T), dict(boundary_h), HV, T_star, h_star, cp_star)
    return A, b.ravel(), terms


def gas_energy_flows_W(op, terms: GasEnthalpyTerms, h: np.ndarray, coupling, V: float) -> dict:
    """Energy flows of the solved gas enthalpy h as its equation booked them [W]: 'in' and 'out' through
    the box sides (convection and inlet conduction), 'source' (S_heat, Q_pf and the exchange)."""
    conv_in, conv_out = transport.boundary_flows(op, h, terms.h_b)
    cond_in = cond_out = 0.0
    for side, G in terms.G_b.items():
        s = transport.side_slice(*side)
        q = G * (terms.T_b[side] - terms.T_star[s] - (h[s] - terms.h_star[s]) / terms.cp_star[s])  # into the cell
        cond_in += float(np.sum(np.maximum(q, 0.0)))
        cond_out += float(np.sum(np.maximum(-q, 0.0)))
    exchange = terms.HV * (coupling.T_p_K - terms.T_star - (h - terms.h_star) / terms.cp_star)
    fluid = op.fluid
    source = float(np.sum(np.where(fluid, (coupling.S_heat_W_m3 + coupling.Q_pf_W_m3) * V + exchange, 0.0)))
    return {"in": conv_in + cond_in, "out": conv_out + cond_out, "source": source}
