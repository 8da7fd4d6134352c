"""The parcels' gas products applied to the gas cells, and the limit on what a cell can give.

The reactive parcels release species (water vapour, volatiles, CO from char) and take others (O2, CO2,
H2O by the char reactions). Released and taken mass enter the gas between fluid steps as an operator
of the splitting (`apply_to_gas`): per cell the species masses change by dm_i, the absolute energy
by dE, the cell's mass per volume follows and T follows from (h, Y); the next fluid step's continuity
carries the expansion out, as after a chemistry sub-step. Because the fluid step never sees a
negative species source, what the parcels take must exist in the cell: `uptake_factors` gives, per
cell and species, the factor by which the parcels' partial pressures are scaled so that they take at
most ``UPTAKE_LIMIT`` of what the cell holds plus what is released into it in the same step.
"""
from __future__ import annotations

from typing import NamedTuple

import numpy as np

from cdmelt.toolkit.errors import SolverDivergedError
from cdmelt.toolkit.gasmix import SPECIES

UPTAKE_LIMIT = 0.9
"""Largest share of a species in a cell (held + released in the step) the parcels may take in one step [-]."""


class GasExchange(NamedTuple):
    """What the parcels give the gas over a step, per cell (grid-shape fields)."""

    species_kg: np.ndarray
    """Species mass received (> 0) or given up (< 0) [kg], (8,) + grid shape."""
    energy_J: np.ndarray
    """Absolute energy (formation included) received [J], grid shape."""


def cell_gas_mass_kg(grid, state) -> np.ndarray:
    """Mass of the gas (phase 0) in each cell [kg], 0 outside the fluid."""
    f = state.fields[0]
    return np.where(grid.fluid, f.rho_kg_m3 * f.alpha, 0.0) * grid.cell_volume_m3


def uptake_factors(grid, state, release_kg: np.ndarray, uptake_kg: np.ndarray,
                   limit: float = UPTAKE_LIMIT) -> np.ndarray:
    """Per cell and species, min(1, limit (held + released) / taken), (8,) + grid shape [-]."""
    held = state.fields[0].Y * cell_gas_mass_kg(grid, state)[None]
    available = limit * (held + release_kg)
    return np.where(uptake_kg > available, available / np.where(uptake_kg > 0.0, uptake_kg, 1.0), 1.0)


def parcel_factors(kernel, x_m, cell_factors: np.ndarray) -> np.ndarray:
    """Per parcel and species, the smallest of ``cell_factors`` ((8,) + grid shape) over the cells its
    kernel row reaches, (n, 8): a parcel scaled so reduces its uptake in every cell it deposits into."""
    W = kernel.matrix(x_m).tocsr()
    W.eliminate_zeros()
    flat = cell_factors.reshape(cell_factors.shape[0], -1)
    out = np.ones((W.shape[0], flat.shape[0]))
    rows = np.flatnonzero(np.diff(W.indptr) > 0)
    if rows.size:
        values = flat[:, W.indices].T                      # (nnz, 8)
        out[rows] = np.minimum.reduceat(values, W.indptr[rows], axis=0)
    return out


def overdrawn(grid, state, exchange: GasExchange) -> tuple[int, tuple[int, ...], float] | None:
    """The first (species index, cell, deficit [kg]) where the exchange would leave a negative species mass."""
    held = state.fields[0].Y * cell_gas_mass_kg(grid, state)[None]
    after = held + exchange.species_kg
    scale = np.maximum(held, 1e-300)
    bad = (after < -1e-12 * scale) & grid.fluid[None]
    if not bad.any():
        return None
    k, *cell = (int(i) for i in np.argwhere(bad)[0])
    return k, tuple(cell), float(-after[(k, *cell)])


def apply_to_gas(grid, state, exchange: GasExchange) -> None:
    """Add ``exchange`` to the gas (phase 0, an ideal gas) of ``state`` in place.

    Per fluid cell: species masses m_i + dm_i, mass m + sum dm_i, energy m h + dE; the fields become
    Y = m_i / m, h = E / m, rho = m / (alpha V) and T = T(h, Y) from the phase's thermo. Raises
    SolverDivergedError naming the cell and species if a species mass would go negative (the caller
    limits the uptake first, `uptake_factors`) or a cell's gas would vanish.
    """
    bad = overdrawn(grid, state, exchange)
    f, gas = state.fields[0], state.phases[0].ideal_gas
    if bad is not None:
        k, cell, deficit = bad
        raise SolverDivergedError(f"step {state.step} (t = {state.time_s:g} s): the parcels in cell {cell} take "
                                  f"{deficit:.3g} kg more {SPECIES[k]} than the gas there holds (term: particle "
                                  f"uptake of {SPECIES[k]})")
    touched = grid.fluid & (np.any(exchange.species_kg != 0.0, axis=0) | (exchange.energy_J != 0.0))
    if not touched.any():
        return
    m_old = cell_gas_mass_kg(grid, state)
    m_species = np.maximum(f.Y * m_old[None] + exchange.species_kg, 0.0)
    m_new = m_species.sum(axis=0)
    empty = touched & ~(m_new > 0.0)
    if empty.any():
        cell = tuple(int(i) for i in np.argwhere(empty)[0])
        raise SolverDivergedError(f"step {state.step} (t = {state.time_s:g} s): the gas in cell {cell} would vanish "
                                  f"(term: particle exchange)")
    safe_m = np.where(touched, m_new, 1.0)
    Y = np.where(touched[None], m_species / safe_m[None], f.Y)
    h = np.where(touched, (m_old * f.h_J_kg + exchange.energy_J) / safe_m, f.h_J_kg)
    T = gas.thermo.temperature_K(h, Y, f.T_K)
    f.Y, f.h_J_kg = Y, h
    f.T_K = np.where(touched, T, f.T_K)
    f.rho_kg_m3 = np.where(touched, safe_m / (np.where(touched, f.alpha, 1.0) * grid.cell_volume_m3), f.rho_kg_m3)


__all__ = ["UPTAKE_LIMIT", "GasExchange", "cell_gas_mass_kg", "uptake_factors", "parcel_factors", "overdrawn",
           "apply_to_gas"]
