"""Gas (or, for two-phase scenes, the carrier liquid) of the 1D bed: exchange, drag, pressure.

Momentum is quasi-steady: inertia and the gas's own weight are dropped, so the
pressure below is the *modified* pressure P = p + rho_g g z, the frictional
pressure a probe reads above the hydrostatic head of the gas (0.07 mbar over
the wax column). With the solids at rest, the gas balance of a cell is

    -alpha_g dP/dz = K_gs v_g + K_gl (v_g - v_l),

the pairwise exchange coefficients of thesis Eq. 47-50 (Gidaspow; the denser
phase plays p) with v_g = U / alpha_g the interstitial gas velocity. For a dry
bed, K_gs with alpha_q = eps <= 0.8 is the Ergun branch and the balance is the
Ergun equation exactly (toolkit.correlations.ergun_K docstring). Melt in the
bed adds resistance in two ways: its volume narrows the gas passage
(alpha_g = 1 - alpha_s - alpha_l in K_gs and v_g), and the gas drags on it
(K_gl). Together they are the "liquid hold-up" rise of thesis §5.2.2.

The energy equation is conservative, upwind, with the gas's heat capacity kept
(state per cell: E_g = rho_g alpha_g V c_p (T_g - T_ref)); no axial dispersion
or conduction (the Schumann model).

Velocity used by the closures: the inlet superficial velocity U = G_in/rho_g.
The face mass fluxes that carry the energy follow from continuity (melt added
to a two-phase fluid, fluid displaced by the melt and the hold-up); they differ
from G_in by at most 0.04 % in the wax bed and 1.3 % in the ice bed at
0.01 m/s (where the water that replaces the melting ice is 8 % heavier than
it), and using them in the closures would couple every cell to all the cells
upstream of it (a dense Jacobian).

Heat transfer per particle: Nusselt from the registry (toolkit.correlations).
Wakao-Kaguei is a packed-bed law on the superficial velocity; the sphere laws
(Ranz-Marshall as in the thesis, Whitaker, Melissari-Argyropoulos, mixed
convection) take the slip speed of Eq. 31, here the interstitial velocity.
"""

from __future__ import annotations

import numba as nb

from cdmelt.toolkit.convection import particle_h_W_m2K_nb
from cdmelt.toolkit.correlations import NUSSELT_ID, drag_pair_K_nb

_WAKAO_KAGUEI = NUSSELT_ID["wakao_kaguei"]


@nb.njit(cache=True)
def heat_transfer_coefficient_nb(d, U, alpha_g, rho, mu, k, Pr, nu_id, nu_const, gr_per_d3):
    """Gas-particle h [W/(m^2 K)] in the bed: `toolkit.convection.particle_h_W_m2K_nb` with the bed's speed rule.

    Wakao–Kaguei is written for the superficial speed U [m/s]; the single-particle
    correlations see the interstitial speed U / alpha_g. `gr_per_d3` is the Grashof
    number per cubed diameter [1/m^3] (mixed convection only).
    """
    speed = U if nu_id == _WAKAO_KAGUEI else U / alpha_g
    return particle_h_W_m2K_nb(d, speed, rho, mu, k, Pr, nu_id, nu_const, 1.0, gr_per_d3 * d**3)


@nb.njit(cache=True)
def gas_solid_K_nb(drag_id, alpha_s, alpha_g, rho_g, mu_g, d_s, v_g):
    """Gas-solid exchange coefficient K_gs [kg/(m^3 s)] (solid is p, gas q); 0 without solid."""
    if alpha_s <= 0.0 or d_s <= 0.0:
        return 0.0
    return drag_pair_K_nb(drag_id, alpha_s, alpha_g, rho_g, mu_g, d_s, v_g)


@nb.njit(cache=True)
def pressure_gradient_Pa_m_nb(K_gs, K_gl, v_g, slip_gl, alpha_g):
    """Frictional pressure gradient -dP/dz = (K_gs v_g + K_gl (v_g - v_l)) / alpha_g [Pa/m]."""
    return (K_gs * v_g + K_gl * slip_gl) / alpha_g


@nb.njit(cache=True)
def gas_liquid_K_nb(drag_id, alpha_l, alpha_g, rho_g, mu_g, d_l, slip_gl):
    """Gas-liquid exchange coefficient K_gl [kg/(m^3 s)] (droplets are p, gas q); 0 without liquid."""
    if alpha_l <= 0.0:
        return 0.0
    return drag_pair_K_nb(drag_id, alpha_l, alpha_g, rho_g, mu_g, d_l, slip_gl)
