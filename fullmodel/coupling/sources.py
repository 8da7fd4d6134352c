"""What the particles hand to the fluid over one fluid step (thesis Eq. 1–5, §3.2.3).

`CellSources` accumulates, per cell, the mass, momentum and enthalpy the
particles release during the DEM sub-steps of a fluid step (the thesis
accumulates them per cell in user memory and hands them over at the CFD step).
`build_coupling` turns the particle state and those totals into the per-cell
`fluids.Coupling` fields, all through the same kernel, so every total the
particles give is what the fluid gets.
"""
from __future__ import annotations

import numpy as np

from cdmelt.toolkit.errors import ConfigError

from ..fluids.state import Coupling
from ..grid import T_REF_K, Grid
from .kernel import Kernel

ALPHA_S_MAX = 1.0 - 1e-6
"""Largest solid fraction a cell may get; more leaves no room for the fluid."""


class CellSources:
    """Per-cell totals released by the particles since the last `reset`.

    Attributes
    ----------
    mass_kg : ndarray, grid.shape
        Melt mass [kg].
    momentum_kg_m_s : list of three ndarrays, grid.shape
        Momentum carried by that mass [kg m/s].
    enthalpy_J : ndarray, grid.shape
        Enthalpy handed to the fluid [J] (relative to the fluid's T_ref).
    """

    def __init__(self, grid: Grid):
        self.grid = grid
        self.reset()

    def reset(self):
        """Zero the totals (after each fluid step)."""
        self.mass_kg = np.zeros(self.grid.shape)
        self.momentum_kg_m_s = [np.zeros(self.grid.shape) for _ in range(3)]
        self.enthalpy_J = np.zeros(self.grid.shape)

    def add(self, kernel: Kernel, x_m, mass_kg=None, momentum_kg_m_s=None, enthalpy_J=None):
        """Add per-particle amounts released this sub-step at centres `x_m` (n, 3) [m].

        mass_kg (n,) [kg], momentum_kg_m_s (n, 3) [kg m/s], enthalpy_J (n,) [J];
        any may be omitted.
        """
        if mass_kg is not None:
            self.mass_kg += kernel.deposit(x_m, mass_kg)
        if momentum_kg_m_s is not None:
            mom = kernel.deposit(x_m, np.asarray(momentum_kg_m_s, float).reshape(-1, 3))
            for a in range(3):
                self.momentum_kg_m_s[a] += mom[..., a]
        if enthalpy_J is not None:
            self.enthalpy_J += kernel.deposit(x_m, enthalpy_J)


def _weighted(total, weight, fallback_total, fallback_weight, default):
    """total / weight where weight > 0, else fallback_total / fallback_weight, else default."""
    out = np.full(weight.shape, float(default))
    alt = fallback_weight > 0
    out[alt] = fallback_total[alt] / fallback_weight[alt]
    on = weight > 0
    out[on] = total[on] / weight[on]
    return out


def build_coupling(kernel: Kernel, particles, drag_coef_kg_s, conductance_W_K, src: CellSources,
                   dt_fluid_s: float) -> Coupling:
    """Per-cell coupling fields for the fluid step of length `dt_fluid_s` [s].

    alpha_s = W^T V_p / V; K = W^T c / V with v_p the c-weighted particle velocity
    (K v_p = W^T (c v) / V); H_pf = W^T G / V with T_p the G-weighted particle
    temperature; S_mass, S_momentum, S_heat = the `src` totals / (V dt). Where
    K (or H_pf) is zero, v_p (T_p) is the volume-weighted particle value, or
    zero velocity (T_ref) in cells without particles. Q_pf = 0 (the exchange is
    implicit through H_pf).

    Raises ConfigError, naming the cell, if a solid fraction reaches 1 - 1e-6.
    """
    if not dt_fluid_s > 0:
        raise ConfigError(f"dt_fluid_s = {dt_fluid_s!r} is outside the allowed range (0, inf)")
    g = kernel.grid
    V = g.cell_volume_m3
    x = particles.x
    c = np.asarray(drag_coef_kg_s, float)
    G = np.asarray(conductance_W_K, float)
    vol = kernel.deposit(x, particles.volume_m3)
    alpha_s = vol / V
    if alpha_s.size and alpha_s.max() >= ALPHA_S_MAX:
        cell = np.unravel_index(int(np.argmax(alpha_s)), g.shape)
        raise ConfigError(
            f"solid fraction alpha_s = {alpha_s[cell]:.6g} in cell {tuple(int(i) for i in cell)} is outside "
            f"[0, {ALPHA_S_MAX}): the particles there fill the cell; use larger cells or the 'gaussian' kernel "
            f"(kernel {kernel.name!r}, sigma_m = {kernel.sigma_m})")
    cv = kernel.deposit(x, c[:, None] * particles.v)
    volv = kernel.deposit(x, particles.volume_m3[:, None] * particles.v)
    c_cell = kernel.deposit(x, c)
    v_p = [_weighted(cv[..., a], c_cell, volv[..., a], vol, 0.0) for a in range(3)]
    G_cell = kernel.deposit(x, G)
    volT = kernel.deposit(x, particles.volume_m3 * particles.T_K)
    T_p = _weighted(kernel.deposit(x, G * particles.T_K), G_cell, volT, vol, T_REF_K)
    scale = 1.0 / (V * dt_fluid_s)
    return Coupling(alpha_s=alpha_s, K_kg_m3s=c_cell / V, v_p_m_s=v_p, S_mass_kg_m3s=src.mass_kg * scale,
                    S_momentum_N_m3=[m * scale for m in src.momentum_kg_m_s], S_heat_W_m3=src.enthalpy_J * scale,
                    Q_pf_W_m3=np.zeros(g.shape), H_pf_W_m3K=G_cell / V, T_p_K=T_p)
