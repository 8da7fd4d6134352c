"""Ledger accounts of the reacting bed: mass, energy and the elements C, H, O, N and ash of gas species and of
particle components (`toolkit.particle_laws` element tables)."""
from __future__ import annotations

import numpy as np

from cdmelt.toolkit import particle_laws as pl
from cdmelt.toolkit.particle_laws import ASH, ELEMENTS

ELEMENT_QUANTITIES = tuple(f"{e}_kmol" for e in ELEMENTS) + ("ash_kg",)
"""Element amounts the ledger balances besides mass and energy."""
QUANTITIES = ("mass_kg", "energy_J") + ELEMENT_QUANTITIES

def zero() -> dict:
    """Every ledger quantity at 0."""
    return {q: 0.0 for q in QUANTITIES}


def species_amounts(species_kg, energy_J: float = 0.0) -> dict:
    """Ledger amounts of gas species masses (8,) [kg]: mass, energy, C/H/O/N [kmol], ash 0."""
    species_kg = np.asarray(species_kg, float)
    el = pl.species_elements_kmol(species_kg)
    out = {"mass_kg": float(species_kg.sum()), "energy_J": float(energy_J), "ash_kg": 0.0}
    out.update({f"{e}_kmol": float(el[i]) for i, e in enumerate(ELEMENTS)})
    return out


def component_amounts(components_kg, energy_J: float = 0.0) -> dict:
    """Ledger amounts of particle component masses (4,) [kg] (water, volatile, char, ash)."""
    components_kg = np.asarray(components_kg, float)
    el = pl.component_elements_kmol(components_kg)
    out = {"mass_kg": float(components_kg.sum()), "energy_J": float(energy_J), "ash_kg": float(components_kg[ASH])}
    out.update({f"{e}_kmol": float(el[i]) for i, e in enumerate(ELEMENTS)})
    return out


def add(a: dict, b: dict, sign: float = 1.0) -> dict:
    """a + sign b, quantity by quantity."""
    return {q: a[q] + sign * b[q] for q in QUANTITIES}


__all__ = ["ELEMENT_QUANTITIES", "QUANTITIES", "zero", "species_amounts", "component_amounts", "add"]
