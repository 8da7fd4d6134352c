"""Lumped single particle: one CD-MELT particle (or parcel) in a prescribed fluid.

The particle has one temperature (thesis §3.2 assumption iii) and follows
exactly the toolkit laws the full model uses per DEM step: inert heating, then
isothermal (§3.3.1) or particle-enthalpy non-isothermal melting (§3.3.2),
removal at beta >= removal_beta with the remaining mass and enthalpy handed to
the fluid. The step is the scene's ``numerics.dt_s`` (the DEM step of a full
run), so the error of a step size can be measured here in milliseconds.

A parcel of N_p particles is integrated on its constituent particle (the
thesis's rule, §5.3: heat and melt rates from the original particle, sources
scaled by N_p); every extensive output is multiplied by N_p.

A fluid-temperature schedule is sampled at mid-step (the exponential heating of a
step sees one fluid temperature); the resolved model samples it at the end of its
implicit step. Both agree for a constant fluid and differ at first order in dt
for a schedule.

The fluid is prescribed, or — for the reduced form of the coarse-graining test
of §5.3 — the particle sits in one well-mixed fluid cell through which the
fluid flows with heat-capacity rate G = m_dot c_p: the cell temperature obeys
G (T_in - T_c) = N_p h A (T_c - T_p), so a parcel's N_p-fold heat sink cools its
own cell more than a lone particle cools its cell. That is the mechanism the
thesis gives for the parcel melting more slowly than its particles.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

import numba as nb
import numpy as np

from cdmelt.toolkit import melting
from cdmelt.toolkit.convection import particle_h_W_m2K_nb

LAW_INERT, LAW_ISOTHERMAL, LAW_NONISOTHERMAL = 0, 1, 2
LAWS = {"inert": LAW_INERT, "isothermal": LAW_ISOTHERMAL, "nonisothermal": LAW_NONISOTHERMAL}

#: Columns of the lumped time series, with units in their names.
COLUMNS = ("t_s", "diameter_m", "mass_kg", "T_K", "beta", "heat_rate_W", "heat_in_J", "latent_J",
           "sensible_J", "melt_mass_kg", "account_J")
#: Columns that scale with the number of particles in a parcel.
EXTENSIVE = frozenset({"mass_kg", "heat_rate_W", "heat_in_J", "latent_J", "sensible_J", "melt_mass_kg",
                       "account_J"})


@dataclass(frozen=True)
class LumpedSetup:
    """Everything the lumped integrator needs, in SI units (built from a scene by reduced.single)."""

    density_kg_m3: float
    cp_J_kgK: float
    latent_J_kg: float
    T_solidus_K: float
    T_liquidus_K: float
    law: str                      # "inert" | "isothermal" | "nonisothermal"
    diameter_m: float
    T_initial_K: float
    fluid_density_kg_m3: float
    fluid_cp_J_kgK: float
    fluid_conductivity_W_mK: float
    fluid_viscosity_Pa_s: float
    slip_m_s: float
    schedule_t_s: np.ndarray      # fluid temperature history (at least one point)
    schedule_T_K: np.ndarray
    nusselt_id: int               # toolkit.correlations.NUSSELT_ID, or -1 for a constant Nu
    nusselt_constant: float = 2.0
    nusselt_factor: float = 1.0   # multiplies Nu (sensitivity studies; 1 = the correlation as published)
    noniso_mode: int = melting.NONISO_CONSISTENT
    removal_beta: float = melting.REMOVAL_BETA
    parcel_factor: float = 1.0
    dt_s: float = 1e-3
    t_end_s: float = 1000.0
    output_interval_s: float = 1.0
    cell_conductance_W_K: float = 0.0  # fluid cell around the particle: m_dot c_p [W/K]; 0 = prescribed fluid


@dataclass
class LumpedResult:
    """Time series and events of one lumped run; extensive values include N_p."""

    columns: dict                  # name -> array, first "t_s"
    t_solidus_s: float             # time the particle first reached T_s (or T_m); nan if never
    t_removed_s: float             # time of removal (beta >= removal_beta) or full melt; nan if never
    handover_mass_kg: float        # remaining solid mass handed to the fluid at removal
    handover_enthalpy_J: float     # its enthalpy (solid reference, T_ref) plus the account
    ledger_error: float            # |heat_in - (dH_solid + melt enthalpy + handover + account)| / heat_in
    state: np.ndarray              # final integrator state (see STATE), for restarts

    def final(self, name: str) -> float:
        return float(self.columns[name][-1])


@nb.njit(cache=True)
def _fluid_T(t, sched_t, sched_T):
    if sched_t.size == 1 or t <= sched_t[0]:
        return sched_T[0]
    if t >= sched_t[-1]:
        return sched_T[-1]
    return np.interp(t, sched_t, sched_T)


#: Layout of the integrator state vector (what a checkpoint holds).
STATE = ("t_s", "mass_kg", "T_K", "account_J", "d_solidus_m", "mass_at_melt_start_kg", "reached",
         "t_solidus_s", "t_removed_s", "H_initial_J", "heat_in_J", "latent_J", "melt_mass_kg",
         "melt_enthalpy_J", "handover_mass_kg", "handover_enthalpy_J", "heat_rate_W", "next_output_s")


def initial_state(setup: "LumpedSetup") -> np.ndarray:
    """State vector at t = 0 (see :data:`STATE`)."""
    s = setup
    m = float(melting.sphere_mass_kg(s.density_kg_m3, s.diameter_m))
    reached = s.law != "inert" and s.T_initial_K >= s.T_solidus_K
    H0 = m * s.cp_J_kgK * (s.T_initial_K - melting.T_REF_K)
    return np.array([0.0, m, s.T_initial_K, 0.0, s.diameter_m if reached else 0.0, m, float(reached),
                     0.0 if reached else np.nan, np.nan, H0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0,
                     s.output_interval_s])


@nb.njit(cache=True)
def _cell_temperature(T_in, T_p, hA_total, conductance):
    """Well-mixed fluid cell: G (T_in - T_c) = N h A (T_c - T_p) -> T_c (prescribed when G = 0)."""
    if conductance <= 0.0:
        return T_in
    return (conductance * T_in + hA_total * T_p) / (conductance + hA_total)


class ParticleLaw(NamedTuple):
    """Material and melting law of the lumped particle, as :func:`_integrate` takes them."""

    rho: float
    """Density [kg/m^3]."""
    cp: float
    """Heat capacity [J/(kg K)]."""
    L: float
    """Latent heat [J/kg]."""
    T_s: float
    """Solidus [K]."""
    T_l: float
    """Liquidus [K]."""
    law: int
    """LAW_INERT, LAW_ISOTHERMAL or LAW_NONISOTHERMAL."""
    mode: int
    """Non-isothermal mode of toolkit.melting (NONISO_THESIS or NONISO_CONSISTENT)."""
    beta_rm: float
    """Removal mass-loss fraction [-]."""


class FluidAround(NamedTuple):
    """The fluid around the lumped particle and its heat-transfer closure, as :func:`_integrate` takes them."""

    rho_f: float
    """Density [kg/m^3]."""
    cp_f: float
    """Heat capacity [J/(kg K)]."""
    k_f: float
    """Conductivity [W/(m K)]."""
    mu_f: float
    """Viscosity [Pa s]."""
    slip: float
    """Slip velocity [m/s]."""
    sched_t: np.ndarray
    """Times of the inlet temperature history [s]."""
    sched_T: np.ndarray
    """Inlet temperatures at those times [K]."""
    nu_id: int
    """toolkit.correlations.NUSSELT_ID, or -1 for a constant Nu."""
    nu_const: float
    """The constant Nu."""
    nu_factor: float
    """Factor on Nu [-]."""
    conductance: float
    """m_dot c_p of the fluid cell around the particle [W/K]; 0 = prescribed fluid."""
    n_in_cell: float
    """Particles the parcel stands for in that cell [-]."""


class RunTimes(NamedTuple):
    """Step, end, output interval and pause time of a lumped run [s]."""

    dt: float
    t_end: float
    out_dt: float
    t_pause: float


@nb.njit(cache=True)
def _integrate(state, part, fluid, times):
    """Advance the state (``STATE``) over ``times`` for the particle ``part`` (:class:`ParticleLaw`) in
    ``fluid`` (:class:`FluidAround`); returns the output rows and the new state."""
    rho, cp, L, T_s, T_l, law, mode, beta_rm = part
    rho_f, cp_f, k_f, mu_f, slip, sched_t, sched_T, nu_id, nu_const, nu_factor, conductance, n_in_cell = fluid
    dt, t_end, out_dt, t_pause = times
    (t, m, T, account, d_s, m_start, reached_f, t_reached, t_removed, H0, heat, latent, melt_m, melt_H,
     hand_m, hand_H, q_last, next_out) = state
    reached = reached_f > 0.5
    n_out = int(math.floor((min(t_end, t_pause) - t) / out_dt + 1e-9)) + 3
    out = np.full((n_out, 11), np.nan)
    k = 0
    beta0 = 1.0 - m / m_start if reached else 0.0
    out[k] = (t, melting.sphere_diameter_m(rho, m), m, T, beta0, q_last, heat, latent, heat - latent,
              melt_m, account)
    k += 1
    while t < t_end - 1e-12 * t_end and m > 0.0:
        step = min(dt, t_end - t)
        d = melting.sphere_diameter_m(rho, m)
        h = particle_h_W_m2K_nb(d, slip, rho_f, mu_f, k_f, cp_f * mu_f / k_f, nu_id, nu_const, nu_factor, 0.0)
        T_f = _cell_temperature(_fluid_T(t + 0.5 * step, sched_t, sched_T), T,
                                n_in_cell * h * math.pi * d * d, conductance)
        m_melt = 0.0
        H_melt = 0.0
        if law == LAW_INERT:
            T, q = melting.inert_heating_nb(m, cp, T, h, math.pi * d * d, T_f, step)
        elif law == LAW_ISOTHERMAL:
            was_below = T < T_s
            m, T, q, m_melt, H_melt = melting.isothermal_step_nb(m, T, rho, cp, L, T_s, h, T_f, step)
            if was_below and T >= T_s and not reached:
                reached = True
                t_reached = t + step
                m_start = m + m_melt
        elif not reached:
            T, account, q, now = melting.heat_to_solidus_nb(m, T, rho, cp, T_s, h, T_f, step)
            if now:
                reached = True
                t_reached = t + step
                d_s = d
                m_start = m
        else:
            m, T, account, q, m_melt, H_melt = melting.nonisothermal_step_nb(
                m, T, account, d_s, rho, cp, L, T_s, T_l, h, T_f, step, mode)
        t += step
        heat += q
        latent += m_melt * L
        melt_m += m_melt
        melt_H += H_melt
        q_last = q / step
        beta = 1.0 - m / m_start if reached else 0.0
        removed = reached and (beta >= beta_rm - 1e-12 or m <= 0.0)
        if removed:
            t_removed = t
            hand_m = m
            hand_H = m * cp * (T - melting.T_REF_K) + account
            m = 0.0
            account = 0.0
        if t >= next_out - 1e-9 * out_dt or removed or t >= t_end - 1e-12 * t_end:
            out[k] = (t, melting.sphere_diameter_m(rho, m), m, T, beta, q_last, heat, latent,
                      heat - latent, melt_m, account)
            k += 1
            while next_out <= t + 1e-9 * out_dt:
                next_out += out_dt
            if k >= n_out or t >= t_pause:
                break
        if removed:
            break
    final = np.array([t, m, T, account, d_s, m_start, 1.0 if reached else 0.0, t_reached, t_removed, H0,
                      heat, latent, melt_m, melt_H, hand_m, hand_H, q_last, next_out])
    return out[:k], final


def ledger_error(state: np.ndarray, cp_J_kgK: float) -> float:
    """Relative closure |heat_in - (dH_solid + melt enthalpy + handover + account)| / heat_in."""
    st = dict(zip(STATE, state))
    H_end = st["mass_kg"] * cp_J_kgK * (st["T_K"] - melting.T_REF_K)
    stored = (H_end - st["H_initial_J"]) + st["melt_enthalpy_J"] + st["handover_enthalpy_J"] + st["account_J"]
    return abs(st["heat_in_J"] - stored) / max(abs(st["heat_in_J"]), 1e-300)


def finished(setup: LumpedSetup, state: np.ndarray) -> bool:
    """True when ``state`` is the end of a run: removed, melted or at ``setup.t_end_s``."""
    st = dict(zip(STATE, state))
    return st["mass_kg"] <= 0.0 or st["t_s"] >= setup.t_end_s - 1e-12 * setup.t_end_s


def advance(setup: LumpedSetup, state: np.ndarray, t_pause: float = math.inf) -> tuple[np.ndarray, np.ndarray]:
    """Step ``state`` on to the first output row at or after ``t_pause`` (or the end).

    Returns the output rows (the first is ``state``'s own row) in particle units (not
    scaled by N_p) and the new state. The state holds everything the loop carries
    (last heat rate, next output time), so a run paused and continued any number of
    times gives the uninterrupted run's rows bit for bit.
    """
    s = setup
    part = ParticleLaw(s.density_kg_m3, s.cp_J_kgK, s.latent_J_kg, s.T_solidus_K, s.T_liquidus_K, LAWS[s.law],
                       s.noniso_mode, s.removal_beta)
    fluid = FluidAround(s.fluid_density_kg_m3, s.fluid_cp_J_kgK, s.fluid_conductivity_W_mK, s.fluid_viscosity_Pa_s,
                        s.slip_m_s, np.asarray(s.schedule_t_s, dtype=float), np.asarray(s.schedule_T_K, dtype=float),
                        s.nusselt_id, s.nusselt_constant, s.nusselt_factor, s.cell_conductance_W_K, s.parcel_factor)
    times = RunTimes(s.dt_s, s.t_end_s, s.output_interval_s, float(t_pause))
    return _integrate(np.asarray(state, dtype=float), part, fluid, times)


def result_from_rows(setup: LumpedSetup, rows: np.ndarray, final: np.ndarray) -> LumpedResult:
    """The :class:`LumpedResult` of output rows (particle units) and the final state."""
    s = setup
    st = dict(zip(STATE, final))
    cols = {n: rows[:, j] * (s.parcel_factor if n in EXTENSIVE else 1.0) for j, n in enumerate(COLUMNS)}
    return LumpedResult(columns=cols, t_solidus_s=st["t_solidus_s"], t_removed_s=st["t_removed_s"],
                        handover_mass_kg=st["handover_mass_kg"] * s.parcel_factor,
                        handover_enthalpy_J=st["handover_enthalpy_J"] * s.parcel_factor,
                        ledger_error=ledger_error(final, s.cp_J_kgK), state=final)


def integrate(setup: LumpedSetup, state: np.ndarray | None = None) -> LumpedResult:
    """Integrate one lumped particle from ``state`` (default: t = 0) to ``setup.t_end_s``.

    Returns
    -------
    LumpedResult
        Columns: t_s, diameter_m, mass_kg, T_K, beta, heat_rate_W, heat_in_J,
        latent_J, sensible_J (heat_in - latent: temperature rise of solid and
        melt, plus the unspent account), melt_mass_kg, account_J. ``state`` of
        the result continues the run (``cdmelt run --restart``).
    """
    state0 = initial_state(setup) if state is None else np.asarray(state, dtype=float)
    out, final = advance(setup, state0)
    return result_from_rows(setup, out, final)
