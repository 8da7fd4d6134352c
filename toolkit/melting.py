"""Particle heating and melting laws of CD-MELT (thesis §3.2.2, §3.3), one particle per call.

Each law advances one particle over ``dt_s`` in a fluid at ``T_fluid_K`` with coefficient ``h_W_m2K``
and returns its new state with ``heat_in_J = delta_solid_enthalpy_J + melt_enthalpy_J +
delta_account_J`` exactly (solid enthalpy m c_p (T - 298.15 K); melt on the solid's reference; the
account of the non-isothermal law, §3.3.2). A parcel of N_p particles calls the laws per constituent
particle and multiplies the fluxes by N_p. Where the laws depart from the thesis, and why:
``docs/notes/melting.md``.
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np

from .materials import T_REF_K

#: Mass-loss fraction at which a melting particle is removed (thesis §3.3.1, §3.3.2).
REMOVAL_BETA = 0.95

NONISO_THESIS = 0
NONISO_CONSISTENT = 1
NONISOTHERMAL_MODES = {"thesis": NONISO_THESIS, "consistent": NONISO_CONSISTENT}


@nb.njit(cache=True)
def sphere_mass_kg(density_kg_m3, diameter_m):
    """Mass of a sphere [kg]: rho pi d^3 / 6."""
    return density_kg_m3 * math.pi * diameter_m**3 / 6.0


@nb.njit(cache=True)
def sphere_diameter_m(density_kg_m3, mass_kg):
    """Diameter of a sphere of given mass [m] (density held constant, §3.2 assumption i)."""
    if mass_kg <= 0.0:
        return 0.0
    return (6.0 * mass_kg / (math.pi * density_kg_m3)) ** (1.0 / 3.0)


@nb.njit(cache=True)
def inert_heating_nb(mass_kg, cp_J_kgK, T_K, h_W_m2K, area_m2, T_fluid_K, dt_s):
    """Exact solution of m c_p dT/dt = h A (T_f - T) over one step (Eq. 27/28/33).

    The exponential form is unconditionally stable, which matters for shrinking
    particles whose thermal time m c_p/(h A) falls below the step.

    Returns
    -------
    T_new_K : float
    heat_in_J : float
        m c_p (T_new - T), the heat taken from the fluid.
    """
    if mass_kg <= 0.0:
        return T_K, 0.0
    rate = h_W_m2K * area_m2 / (mass_kg * cp_J_kgK)
    T_new = T_fluid_K + (T_K - T_fluid_K) * math.exp(-rate * dt_s)
    return T_new, mass_kg * cp_J_kgK * (T_new - T_K)


@nb.njit(cache=True)
def time_to_reach_s(T_K, T_target_K, T_fluid_K, rate_1_s):
    """Time for the exponential inert-heating solution to go from T to T_target [s].

    Returns ``inf`` when the fluid cannot bring the particle there.
    """
    if T_K >= T_target_K:
        return 0.0
    if T_fluid_K <= T_target_K or rate_1_s <= 0.0:
        return math.inf
    return math.log((T_fluid_K - T_K) / (T_fluid_K - T_target_K)) / rate_1_s


@nb.njit(cache=True)
def isothermal_step_nb(mass_kg, T_K, density_kg_m3, cp_J_kgK, latent_J_kg, T_melt_K,
                       h_W_m2K, T_fluid_K, dt_s):
    """One step of inert heating and isothermal melting (thesis §3.3.1, Eq. 27, 32, 39-40).

    Below T_m the particle heats inertly; at T_m every joule the fluid gives,
    h A (T_f - T_m) dt with the area at the start of the step, melts
    dm = Q/L (Eq. 40) and the temperature stays at T_m (step vi). The melt is
    liquid at T_m. No re-solidification: a fluid colder than T_m cools the solid.

    Parameters
    ----------
    mass_kg, T_K : float
        Particle mass [kg] and temperature [K] at the start of the step.
    density_kg_m3, cp_J_kgK, latent_J_kg, T_melt_K : float
        Solid properties, held constant (§3.2 assumption i).
    h_W_m2K : float
        Heat-transfer coefficient for the current diameter [W/(m2 K)].
    T_fluid_K, dt_s : float

    Returns
    -------
    mass_kg, T_K, heat_in_J, melt_mass_kg, melt_enthalpy_J : float
        New mass and temperature; heat from the fluid; melted mass; enthalpy it
        carries, m_melt (c_p (T_m - T_ref) + L).
    """
    if mass_kg <= 0.0:
        return 0.0, T_K, 0.0, 0.0, 0.0
    d = sphere_diameter_m(density_kg_m3, mass_kg)
    area = math.pi * d * d
    rate = h_W_m2K * area / (mass_kg * cp_J_kgK)
    t_heat = time_to_reach_s(T_K, T_melt_K, T_fluid_K, rate)
    if T_fluid_K <= T_melt_K or t_heat >= dt_s:  # no melting in this step: heat (or cool) inertly
        T_new, q = inert_heating_nb(mass_kg, cp_J_kgK, T_K, h_W_m2K, area, T_fluid_K, dt_s)
        return mass_kg, T_new, q, 0.0, 0.0
    q_sensible = mass_kg * cp_J_kgK * (T_melt_K - T_K) if T_K < T_melt_K else 0.0
    q_melt = h_W_m2K * area * (T_fluid_K - T_melt_K) * (dt_s - t_heat)
    m_melt = q_melt / latent_J_kg
    if m_melt >= mass_kg:  # the whole particle melts within the step
        m_melt = mass_kg
        q_melt = mass_kg * latent_J_kg
    melt_enthalpy = m_melt * (cp_J_kgK * (T_melt_K - T_REF_K) + latent_J_kg)
    return mass_kg - m_melt, T_melt_K, q_sensible + q_melt, m_melt, melt_enthalpy


@nb.njit(cache=True)
def melting_range_diameter_m(d_solidus_m, T_K, T_solidus_K, T_liquidus_K):
    """Diameter of a melting particle at T, linear between solidus and liquidus (Eq. 42).

    d = d0 - d0 (T - T_s)/(T_l - T_s), d0 the diameter when the particle first
    reached T_s; clipped to [0, d0].
    """
    theta = (T_K - T_solidus_K) / (T_liquidus_K - T_solidus_K)
    theta = min(max(theta, 0.0), 1.0)
    return d_solidus_m * (1.0 - theta)


@nb.njit(cache=True)
def _noniso_cost_J(T_c, mass_kg, T_K, d_solidus_m, density, cp, latent, T_s, T_l):
    """Heat needed to bring the particle from T to T_c along Eq. 42, and the melted mass."""
    m_c = sphere_mass_kg(density, melting_range_diameter_m(d_solidus_m, T_c, T_s, T_l))
    m_melt = max(mass_kg - m_c, 0.0)
    return mass_kg * cp * (T_c - T_K) + m_melt * latent, m_melt


@nb.njit(cache=True)
def _consistent_temperature_K(mass_kg, T_K, account_J, d_solidus_m, density, cp, latent, T_s, T_l):
    """Temperature T_c at which moving along Eq. 42 costs exactly the account.

    The cost f(T_c) = m c_p (T_c - T) + L max(m - m(T_c), 0) is linear up to the
    temperature T_k where the diameter law reaches the current diameter, and
    concave and increasing above it (m(T) is a convex cubic). On the concave part
    Newton's method started left of the root converges monotonically from below,
    so it needs no safeguard beyond the cap at T_l (the caller handles a full melt).
    """
    mcp = mass_kg * cp
    d_i = sphere_diameter_m(density, mass_kg)
    T_k = T_s + (1.0 - d_i / d_solidus_m) * (T_l - T_s)
    T_k = max(T_k, T_K)
    if mcp * (T_k - T_K) >= account_J:
        return T_K + account_J / mcp
    T_c = T_k
    slope_d = d_solidus_m / (T_l - T_s)
    for _ in range(50):
        d_c = melting_range_diameter_m(d_solidus_m, T_c, T_s, T_l)
        f = mcp * (T_c - T_K) + latent * (mass_kg - sphere_mass_kg(density, d_c)) - account_J
        dfdT = mcp + latent * density * 0.5 * math.pi * d_c * d_c * slope_d
        step = -f / dfdT
        T_c = min(T_c + step, T_l)
        if abs(step) <= 1e-13 * T_c:
            break
    return T_c


@nb.njit(cache=True)
def nonisothermal_step_nb(mass_kg, T_K, account_J, d_solidus_m, density_kg_m3, cp_J_kgK,
                          latent_J_kg, T_solidus_K, T_liquidus_K, h_W_m2K, T_fluid_K, dt_s,
                          mode):
    """One step of the particle-enthalpy non-isothermal melting law (thesis §3.3.2, Eq. 41-43).

    Call only once the particle has reached T_s (use :func:`inert_heating_nb`
    before, and record ``d_solidus_m`` and the mass at solidus when it first
    gets there, as the thesis's storage array does).

    Steps: the heat of the step is that of inert heating, Q = m c_p (T_n - T)
    (Eq. 41), and enters the account. Moving to a candidate temperature T_c
    costs m c_p (T_c - T) + L (m - m(T_c)), the melt leaving at T_c, with m(T_c)
    from the diameter law Eq. 42-43; the cost is taken from the account.

    * ``mode == NONISO_THESIS``: T_c = T_n; if the account does not cover the
      cost the state reverts (step 5), and the account keeps the heat.
    * ``mode == NONISO_CONSISTENT``: T_c is the temperature at which the cost
      equals the account (Newton's method on the concave cost, see
      :func:`_consistent_temperature_K`).

    A negative account (fluid colder than the particle) cools the solid
    sensibly; nothing re-solidifies (§3.2, three-phase assumption iii).

    Returns
    -------
    mass_kg, T_K, account_J, heat_in_J, melt_mass_kg, melt_enthalpy_J : float
    """
    if mass_kg <= 0.0:
        return 0.0, T_K, account_J, 0.0, 0.0, 0.0
    d = sphere_diameter_m(density_kg_m3, mass_kg)
    area = math.pi * d * d
    T_n, q = inert_heating_nb(mass_kg, cp_J_kgK, T_K, h_W_m2K, area, T_fluid_K, dt_s)
    account = account_J + q
    if account <= 0.0:
        T_c = T_K + account / (mass_kg * cp_J_kgK)
        return mass_kg, T_c, 0.0, q, 0.0, 0.0
    if mode == NONISO_THESIS:
        T_c = T_n
        cost, m_melt = _noniso_cost_J(T_c, mass_kg, T_K, d_solidus_m, density_kg_m3, cp_J_kgK,
                                      latent_J_kg, T_solidus_K, T_liquidus_K)
        if T_c <= T_K or cost > account:
            return mass_kg, T_K, account, q, 0.0, 0.0
    else:
        cost_all, m_all = _noniso_cost_J(T_liquidus_K, mass_kg, T_K, d_solidus_m, density_kg_m3,
                                         cp_J_kgK, latent_J_kg, T_solidus_K, T_liquidus_K)
        if cost_all <= account and T_liquidus_K >= T_K:
            T_c, cost, m_melt = T_liquidus_K, cost_all, m_all
        else:
            T_c = _consistent_temperature_K(mass_kg, T_K, account, d_solidus_m, density_kg_m3, cp_J_kgK,
                                            latent_J_kg, T_solidus_K, T_liquidus_K)
            cost, m_melt = _noniso_cost_J(T_c, mass_kg, T_K, d_solidus_m, density_kg_m3, cp_J_kgK,
                                          latent_J_kg, T_solidus_K, T_liquidus_K)
    melt_enthalpy = m_melt * (cp_J_kgK * (T_c - T_REF_K) + latent_J_kg)
    return mass_kg - m_melt, T_c, account - cost, q, m_melt, melt_enthalpy


@nb.njit(cache=True)
def heat_to_solidus_nb(mass_kg, T_K, density_kg_m3, cp_J_kgK, T_solidus_K, h_W_m2K, T_fluid_K, dt_s):
    """Inert heating of a particle below its solidus (Eq. 28/33), stopping at T_s.

    A step that would cross T_s ends at T_s and puts the excess heat,
    m c_p (T_n - T_s), into the particle-enthalpy account, so that the
    non-isothermal law starts with it (nothing is lost at the switch of laws).

    Returns
    -------
    T_K, account_J, heat_in_J : float
    reached : bool
        True when the particle is at T_s: the caller records its diameter and
        mass there (d_{p,0}, m_{p,0} of §3.3.2).
    """
    d = sphere_diameter_m(density_kg_m3, mass_kg)
    T_n, q = inert_heating_nb(mass_kg, cp_J_kgK, T_K, h_W_m2K, math.pi * d * d, T_fluid_K, dt_s)
    if T_n < T_solidus_K:
        return T_n, 0.0, q, False
    return T_solidus_K, mass_kg * cp_J_kgK * (T_n - T_solidus_K), q, True


def solid_enthalpy_J(mass_kg, cp_J_kgK, T_K):
    """Sensible enthalpy of a solid relative to T_ref = 298.15 K [J] (Eq. 5)."""
    return np.asarray(mass_kg) * cp_J_kgK * (np.asarray(T_K) - T_REF_K)


def mass_loss_fraction(mass_kg, mass_at_melt_start_kg):
    """beta = 1 - m/m0 (§3.3.1 step v, §3.3.2 step 6); m0 the mass when melting began."""
    return 1.0 - np.asarray(mass_kg) / mass_at_melt_start_kg


def latent_to_sensible_ratio(latent_J_kg, cp_J_kgK, T_solidus_K, T_liquidus_K):
    """Latent heat over the sensible heat of the melting range, L / (c_p (T_l - T_s)) [-].

    For the wax of Table 5.2: 166000 / (2500 * 27) = 2.46, the thesis's "about
    2.5" (§5.2.2).
    """
    return latent_J_kg / (cp_J_kgK * (T_liquidus_K - T_solidus_K))
