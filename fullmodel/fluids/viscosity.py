"""Viscosity of a phase: the molecular law and the effective viscosity (where a turbulence closure plugs in).

`PHASE_VISCOSITY` holds the temperature-dependent laws a `FluidPhase` may name
(``viscosity_law``); a phase without one has its constant ``mu_Pa_s``.

A closure is an object with ``effective_viscosity_Pa_s(phase, fields, grid) -> ndarray``
(per cell). `Laminar` returns the molecular viscosity at the phase's own
temperature; a k–epsilon model would add its eddy viscosity here and carry its
own transport equations.
"""
from __future__ import annotations

import numpy as np

from cdmelt.toolkit.materials import wax_liquid_viscosity_Pa_s

PHASE_VISCOSITY = {"wax_liquid": wax_liquid_viscosity_Pa_s}
"""Viscosity laws mu(T_K) [Pa s] by name: 'wax_liquid' is thesis Table 5.1, 0.001 exp(-4.25 + 1790/T)."""


class Laminar:
    """No turbulence model: mu_eff = mu(T) of the phase, per cell."""

    name = "laminar"

    def effective_viscosity_Pa_s(self, phase, fields, grid) -> np.ndarray:
        T = phase.temperature_K(fields.h_J_kg) if fields.T_K is None else fields.T_K
        return np.broadcast_to(phase.viscosity_Pa_s(T), grid.shape).copy()


CLOSURES = {"laminar": Laminar}
