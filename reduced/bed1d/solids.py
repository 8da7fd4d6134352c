"""Solids of the 1D bed: per cell, the particles of one class, their temperature, size and count.

State per cell: the solid mass ``M`` [kg] and the solid enthalpy
``H = M c_p (T - T_ref)`` [J] (T_ref = 298.15 K, the toolkit convention); the
particle count ``N`` of the cell is fixed (particles shrink, none break), so
the diameter is ``d = (6 M / (N rho pi))^(1/3)`` (toolkit.melting.sphere_diameter_m
on the mass per particle).

How the melting laws are integrated (method of lines)
------------------------------------------------------
The toolkit laws (`toolkit.melting`) advance one particle over a finite step.
An implicit integrator with error control needs the *rates* instead; here they
are the dt -> 0 limit of those laws, written for a whole cell (N particles):

* heat from the gas, Q = N h pi d^2 (T_g - T) (Eq. 27/28, 33);
* **inert** (and below the melting range): dH/dt = Q, dM/dt = 0;
* **isothermal** (§3.3.1): at T_m with Q > 0 every joule melts,
  dM/dt = -Q/L, and the melt leaves at T_m carrying (c_p (T_m - T_ref) + L)
  per kg, so dH/dt = Q - m_dot (c_p (T_m - T_ref) + L) and T stays T_m;
* **non-isothermal** (§3.3.2, consistent mode): on the diameter law Eq. 42
  the mass is m(T) = M0 (1 - theta)^3, theta = (T - T_s)/(T_l - T_s). Heat
  goes into sensible heat of the particle and latent heat of what melts,
  Q = M c_p dT/dt + L m_dot with m_dot = |dm/dT| dT/dt, so
  dT/dt = Q / (M c_p + L |dm/dT|) — the effective heat capacity of the
  particle-enthalpy account spent as it is earned, which is the limit of the
  toolkit's consistent step (and the mean behaviour of its thesis
  test-and-revert step). A cell whose mass is below the law for its
  temperature (cooled, then reheated) heats sensibly until it meets the law
  again, as the toolkit's cost function does (no re-solidification, §3.2
  three-phase assumption iii).
* **on the law**: a state sits *on* the law (T = T_m, or M = m(T)); the rule
  "melt only at or above the law" switches exactly where the solution lives,
  and an error-controlled integrator would chatter across it. So the melt rate
  above is multiplied by max(1 + a/delta, 0), a the distance of the state above
  the law in kelvin (T - T_m, or T - T_law(M) with T_law the temperature at
  which Eq. 42 gives the current mass) and delta the band width (BedSetup.
  law_band_K, default LAW_BAND_K = 0.1 K). On the law the factor is 1 and the
  rates are the law's; a state delta or more below it heats sensibly (a cooled,
  then reheated particle, as the toolkit's cost function has it); a state above
  it melts faster and falls back, as the toolkit step would put it back within
  one step by paying the excess latent heat from the account. The law becomes
  an attracting state (rate Q/(M c_p delta)) inside a smooth region instead of
  a switch. Melting starts at most delta early, a heat shift of c_p delta per
  kg against latent heats of 166-334 kJ/kg (0.15 % for wax); on the wax bed,
  0.1 K instead of 0.001 K changes the melting time by 0.07 % and saves 60 %
  of the right-hand-side evaluations (a narrower band is a stiffer switch);
  tests/test_bed1d.py holds the change for a ten times narrower band below 1e-3.
* **removal** (beta = 1 - M/M0 >= removal_beta, §3.3.1): the particles are
  removed — they exchange no more heat — and the remaining mass with its
  enthalpy goes to the liquid (or the fluid), carrying no latent heat, exactly
  as the toolkit hand-over. The hand-over is not instantaneous: the remnant
  leaves at the rate at which the law melts a cell at the removal mass in the
  present gas (continuing exponentially), so the mass rate and the drag of the
  cell are continuous through removal. An instant hand-over would be a jump of
  the state, and since all particles of a 1D cell are alike it would release
  a whole cell's remnant and hold-up at once — a pulse the integrator has to
  resolve cell after cell; the thesis found an instant release of a large melt
  unstable as well (§3.3.3). Until handed over, the remnant keeps its volume
  and its drag on gas and liquid.

Why rates and not the toolkit step kernels with operator splitting: the bed
couples each particle to a gas whose temperature it changes within a step;
splitting would add an O(dt) coupling error on top of the laws' own, the step
could not be chosen by error control, and the implicit integrator the bed's
stiffness needs (gas relaxation about 0.01 s against melting over minutes)
cannot take a kernel that is itself a finite step. The rates are the same
physics: tests check them against the kernels' small-step limit, and a
one-cell bed (the gas holds 1e-4 of the solid's heat capacity) against
reduced.lumped's particle in its mixed fluid cell — within 3e-5 on the melting
time, 0.7 % once the bed's melt takes heat from the gas on its way out.

Mass and enthalpy rates are returned split into the processes the ledger books
(see model.py): melt mass, the sensible enthalpy it carries, its latent heat.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numba as nb

from cdmelt.reduced.lumped import LAW_INERT, LAW_ISOTHERMAL
from cdmelt.toolkit.materials import T_REF_K
from cdmelt.toolkit.melting import sphere_diameter_m

#: Below this fraction of its initial mass a cell's solid counts as gone (no exchange, no diameter).
EMPTY_MASS_FRACTION = 1e-12

#: Default width of the band below the melting law over which melting sets in [K] (module docstring).
LAW_BAND_K = 0.1

#: removal_beta is capped here so that the removal threshold stays a positive mass.
MAX_REMOVAL_BETA = 1.0 - 1e-6


class SolidLaw(NamedTuple):
    """Melting law and material of the particles of one cell (the fields :func:`solid_rates_nb` reads)."""

    law: int
    """LAW_INERT, LAW_ISOTHERMAL or LAW_NONISOTHERMAL (reduced.lumped)."""
    cp: float
    """Solid heat capacity [J/(kg K)]."""
    latent: float
    """Latent heat [J/kg]."""
    T_s: float
    """Solidus [K]."""
    T_l: float
    """Liquidus [K]."""
    beta: float
    """Removal mass-loss fraction [-]."""
    band_K: float
    """Width of the band below the law over which melting sets in [K] (module docstring)."""


@nb.njit(cache=True)
def particle_state_nb(M, H, N, rho, cp, M0, T_fallback):
    """Temperature [K] and diameter [m] of the particles of a cell from its mass and enthalpy.

    A cell whose solid is gone (M <= EMPTY_MASS_FRACTION M0) returns the fallback
    temperature and diameter 0.
    """
    if M <= EMPTY_MASS_FRACTION * M0 or N <= 0.0:
        return T_fallback, 0.0
    return T_REF_K + H / (M * cp), sphere_diameter_m(rho, M / N)


@nb.njit(cache=True)
def removal_mass_kg(M0, beta):
    """Solid mass of a cell at which its particles are removed, (1 - beta) M0 [kg]."""
    return (1.0 - min(beta, MAX_REMOVAL_BETA)) * M0


@nb.njit(cache=True)
def is_removed_nb(law, M, M0, beta):
    """True once the particles of a melting cell have reached the removal mass-loss fraction."""
    return law != LAW_INERT and M <= removal_mass_kg(M0, beta)


@nb.njit(cache=True)
def removal_diameter_m(d0, beta):
    """Particle diameter at the removal mass, d0 (1 - beta)^(1/3) [m]."""
    return d0 * (1.0 - min(beta, MAX_REMOVAL_BETA)) ** (1.0 / 3.0)


@nb.njit(cache=True)
def _law_melt_rate(law, M, T, Q, M0, cp, latent, T_s, T_l):
    """Melt rate of the law for a state (M, T) receiving Q, and the state's distance above the law [K]."""
    if law == LAW_ISOTHERMAL:
        return max(Q, 0.0) / latent, T - T_s
    span = T_l - T_s
    T_law = T_s + span * (1.0 - (M / M0) ** (1.0 / 3.0))   # temperature of this mass on Eq. 42
    theta = min(max((T - T_s) / span, 0.0), 1.0)
    dm_dT = 3.0 * M0 * (1.0 - theta) ** 2 / span            # |dm/dT| of the whole cell on Eq. 42-43
    return dm_dT * max(Q, 0.0) / (M * cp + latent * dm_dT), T - T_law


@nb.njit(cache=True)
def solid_rates_nb(mat, M, H, T, d, N, M0, h, d_rm, h_rm, T_g, Q_extra=0.0):
    """Heat, melt and hand-over rates of the particles of one cell (see the module docstring).

    Parameters
    ----------
    mat : SolidLaw
        Melting law, heat capacity, latent heat, solidus, liquidus, removal fraction and band width.
    M, H : float
        Solid mass [kg] and enthalpy relative to T_ref [J] of the cell.
    T, d : float
        Their temperature [K] and diameter [m] (:func:`particle_state_nb`).
    N, M0 : float
        Particle count and initial solid mass [kg] of the cell.
    h : float
        Gas-particle heat-transfer coefficient at the diameter d [W/(m^2 K)].
    d_rm, h_rm : float
        Removal diameter (:func:`removal_diameter_m`) [m] and the coefficient there [W/(m^2 K)].
    T_g : float
        Gas temperature [K].
    Q_extra : float
        Heat the particles receive besides the gas's (the melt's, liquid-solid heat) [W]; it drives the
        melting law with Q but is booked as its own process, so it is not part of the returned Q.

    Returns
    -------
    Q : float
        Heat from the gas to the particles [W].
    m_dot : float
        Mass leaving the solid (melt plus hand-over) [kg/s].
    H_out : float
        Sensible enthalpy that mass carries, m_dot c_p (T - T_ref) [W].
    L_out : float
        Latent heat the melt carries (zero for the hand-over) [W].
    """
    law, cp, latent, T_s, T_l, beta, band_K = mat
    if law == LAW_INERT:
        if M <= EMPTY_MASS_FRACTION * M0:
            return 0.0, 0.0, 0.0, 0.0
        return h * N * math.pi * d * d * (T_g - T), 0.0, 0.0, 0.0
    if is_removed_nb(law, M, M0, beta):
        # hand-over at the rate the law melts a cell at the removal mass in this gas
        M_rm = removal_mass_kg(M0, beta)
        T_rm = T_s if law == LAW_ISOTHERMAL else T_s + (T_l - T_s) * (1.0 - (M_rm / M0) ** (1.0 / 3.0))
        Q_rm = h_rm * N * math.pi * d_rm * d_rm * (T_g - T_rm)
        rate = _law_melt_rate(law, M_rm, T_rm, Q_rm, M0, cp, latent, T_s, T_l)[0] / M_rm
        return 0.0, rate * M, rate * H, 0.0
    Q = h * N * math.pi * d * d * (T_g - T)
    melt, above = _law_melt_rate(law, M, T, Q + Q_extra, M0, cp, latent, T_s, T_l)
    m_dot = max(1.0 + above / band_K, 0.0) * melt
    return Q, m_dot, m_dot * cp * (T - T_REF_K), m_dot * latent
