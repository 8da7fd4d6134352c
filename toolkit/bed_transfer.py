"""Heat and char-film transfer of a particle in a packed bed, as both gasifier models take it.

Wakao–Kaguei for the Nusselt number and, by the heat–mass analogy, the Sherwood number of the three
char reactants, on the particle's current diameter (`particle_laws.particle_diameter_m_nb`) and the
superficial gas speed (Wakao & Kaguei, Heat and Mass Transfer in Packed Beds, 1982); the film
conductance of each char reaction is ``particle_laws.film_conductance_kg_m2sPa``'s k_m M_C / (R T_f)
at the film temperature, the mean of particle and gas. Valid for Re 3-3000 (the correlation's fit).
"""
from __future__ import annotations

import math

import numba as nb
import numpy as np

from . import particle_laws as pl
from .correlations import wakao_kaguei_nb
from .particle_laws import STATE_T_K


@nb.njit(cache=True)
def packed_bed_transfer_nb(data, cls, state, T_gas_K, rho_g, mu_g, k_g, cp_g, U_sup_m_s, diff_m2_s, film_on):
    """h [W/(m2 K)], char film conductances (3,) [kg/(m2 s Pa)] and area [m2] of one particle state.

    ``diff_m2_s`` (3,): diffusivities of O2, CO2, H2O in the gas [m2/s]; ``film_on`` False gives ``inf``
    conductances (the thesis's kinetics alone).
    """
    d = pl.particle_diameter_m_nb(cls, state)
    Re = rho_g * U_sup_m_s * d / mu_g
    h = wakao_kaguei_nb(Re, mu_g * cp_g / k_g) * k_g / d
    T_film = 0.5 * (state[STATE_T_K] + T_gas_K)
    film = np.empty(3)
    for j in range(3):
        if film_on:
            Sh = wakao_kaguei_nb(Re, mu_g / (rho_g * diff_m2_s[j]))
            film[j] = Sh * diff_m2_s[j] / d * data.carbon_molar_mass / (pl.GAS_CONSTANT_J_KMOL_K * T_film)
        else:
            film[j] = np.inf
    return h, film, math.pi * d * d


__all__ = ["packed_bed_transfer_nb"]
