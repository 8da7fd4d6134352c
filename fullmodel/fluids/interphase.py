"""Exchange between two fluid phases: the pair, and the thesis closures for gas and liquid (§3.4.2, §3.5).

A `PhasePair` names two phases (by their index in ``FlowState.phases``) and
callables that the solver evaluates on the current state: ``momentum_K`` every
outer iteration, ``heat_H`` before the energy solve. Drag on phase i is
K (v_j - v_i), on j K (v_i - v_j); heat into i is H (T_j - T_i), into j the
opposite. Both are implicit in the solver (`coupled`).

The gas–liquid closures treat the liquid as one droplet per cell (Eq. 51) and
use the toolkit's pairwise laws with the denser phase as p.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np

from cdmelt.toolkit.correlations import (DRAG_PAIR, DROPLET_DIAMETER_MIN_M, denser_first, droplet_diameter_m,
                                  gas_liquid_heat_W_m3, interfacial_area_density_1_m, ranz_marshall)
from cdmelt.toolkit.errors import ConfigError
from cdmelt.toolkit.groups import nusselt_to_h, prandtl, reynolds

ALPHA_Q_MIN = 1e-8
"""Smallest fraction of the lighter phase passed to a drag law (the laws need alpha_q > 0)."""


@dataclass(frozen=True)
class PhasePair:
    """Momentum and heat exchange between fluid phases ``i`` and ``j``.

    Parameters
    ----------
    i, j : int
        Indices of the two phases in ``FlowState.phases``.
    momentum_K : callable (FlowState) -> ndarray, optional
        Momentum exchange coefficient K_ij per cell [kg/(m^3 s)], >= 0.
    heat_H : callable (FlowState) -> ndarray, optional
        Volumetric heat-transfer coefficient H_ij per cell [W/(m^3 K)], >= 0.
    """

    i: int
    j: int
    momentum_K: Callable | None = None
    heat_H: Callable | None = None

    def __post_init__(self):
        if self.i == self.j:
            raise ConfigError(f"PhasePair i = j = {self.i}; a pair needs two different phases")


def slip_speed_m_s(state, i: int, j: int) -> np.ndarray:
    """|v_i - v_j| at the cell centres [m/s]."""
    return np.linalg.norm(state.cell_velocity_m_s(i) - state.cell_velocity_m_s(j), axis=0)


def _droplets(state, liquid: int, d_min_m: float):
    grid = state.grid
    alpha_l = np.clip(state.fields[liquid].alpha, 0.0, 1.0)
    return alpha_l, droplet_diameter_m(alpha_l, grid.cell_volume_m3, d_min_m)


def gas_liquid_drag(gas: int, liquid: int, *, law: str = "gidaspow",
                    d_min_m: float = DROPLET_DIAMETER_MIN_M) -> Callable:
    """K_gl per cell from a pairwise drag law with droplets of Eq. 51 (thesis §3.4.2, §3.5).

    The liquid (denser) is p with its fraction and droplet diameter; the gas is
    q with its fraction (at least `ALPHA_Q_MIN`), density and viscosity (per cell,
    at the gas temperature); the slip is the cell-centre |v_g - v_l|. K = 0 where there is no liquid.

    Parameters
    ----------
    gas, liquid : int
        Phase indices.
    law : str
        Name in `toolkit.correlations.DRAG_PAIR` ('gidaspow' as the thesis).
    d_min_m : float
        Droplet diameter floor [m] (thesis appendix: 1 mm).
    """
    if law not in DRAG_PAIR:
        raise ConfigError(f"gas–liquid drag law = {law!r}; allowed: {sorted(DRAG_PAIR)}")
    K_law = DRAG_PAIR[law]

    def K(state) -> np.ndarray:
        g, l = state.phases[gas], state.phases[liquid]
        if not denser_first(l.rho_kg_m3, g.rho_kg_m3):
            raise ConfigError(f"gas–liquid drag: liquid {l.name!r} ({l.rho_kg_m3} kg/m^3) is not denser than "
                              f"gas {g.name!r} ({g.rho_kg_m3} kg/m^3)")
        alpha_l, d_l = _droplets(state, liquid, d_min_m)
        alpha_g = np.clip(state.fields[gas].alpha, ALPHA_Q_MIN, 1.0)
        mu_g = g.viscosity_Pa_s(state.temperature_K(gas))
        rho_g = g.rho_kg_m3 if state.fields[gas].rho_kg_m3 is None else state.fields[gas].rho_kg_m3
        k = K_law(alpha_l, alpha_g, rho_g, mu_g, d_l, slip_speed_m_s(state, gas, liquid))
        return np.where(state.grid.fluid, k, 0.0)

    return K


def gas_liquid_heat(gas: int, liquid: int, *, d_min_m: float = DROPLET_DIAMETER_MIN_M) -> Callable:
    """H_gl = h A_i per cell [W/(m^3 K)] (thesis Eq. 52–53): Q_lg = H (T_l - T_g).

    h from Ranz–Marshall on the droplet diameter (Eq. 51), the slip speed and the
    gas properties (viscosity at the gas temperature); A_i = 6 alpha_l / d_l.
    """

    def H(state) -> np.ndarray:
        g = state.phases[gas]
        alpha_l, d_l = _droplets(state, liquid, d_min_m)
        mu_g = g.viscosity_Pa_s(state.temperature_K(gas))
        rho_g = g.rho_kg_m3 if state.fields[gas].rho_kg_m3 is None else state.fields[gas].rho_kg_m3
        Re = reynolds(rho_g, slip_speed_m_s(state, gas, liquid), d_l, mu_g)
        h = nusselt_to_h(ranz_marshall(Re, prandtl(g.cp_J_kgK, mu_g, g.k_W_mK)), g.k_W_mK, d_l)
        # Q_lg per kelvin of T_l - T_g
        per_K = gas_liquid_heat_W_m3(h, interfacial_area_density_1_m(alpha_l, d_l), 1.0, 0.0)
        return np.where(state.grid.fluid, per_K, 0.0)

    return H
