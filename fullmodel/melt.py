"""Heating, melting and removal of the DEM particles over one fluid step (thesis §3.2.3, §3.3).

Per fluid step the fluid temperature and h at each particle are frozen and each particle takes the
step's DEM sub-steps of the scene's law from :mod:`toolkit.melting`, the same calls as
:mod:`reduced.lumped`; removal at beta >= ``physics.removal_beta``; diameters change once per fluid
step. Energies are booked on the fluid's reference so the particle and fluid accounts balance to
round-off; removed mass is handed over 'instant'ly or 'relaxed'. Details: ``docs/notes/melt.md``.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import NamedTuple

import numba as nb
import numpy as np

from cdmelt.toolkit import melting
from cdmelt.toolkit.errors import ConfigError

HANDOVER_MODES = ("instant", "relaxed")


class MeltHistory(NamedTuple):
    """Per-particle melting state that :func:`melt_step_nb` advances in place (arrays over the DEM particles)."""

    T_K: np.ndarray
    """Particle temperature [K]."""
    reached: np.ndarray
    """True once the particle has reached its melting law (bool)."""
    m_start: np.ndarray
    """Constituent mass when it reached the law [kg] (reference of the removal mass-loss fraction)."""
    account: np.ndarray
    """Particle-enthalpy account of the non-isothermal law [J]."""
    d_solidus: np.ndarray
    """Constituent diameter at the solidus [m]."""


class MeltLaws(NamedTuple):
    """Melting law and material per particle class, and the scene's law options, for :func:`melt_step_nb`."""

    rho: np.ndarray
    """Density per class [kg/m^3]."""
    cp: np.ndarray
    """Heat capacity per class [J/(kg K)]."""
    L: np.ndarray
    """Latent heat per class [J/kg]."""
    T_s: np.ndarray
    """Solidus per class [K]."""
    T_l: np.ndarray
    """Liquidus per class [K]."""
    law: np.ndarray
    """Law per class: 0 inert, 1 isothermal, 2 non-isothermal."""
    noniso_mode: int
    """toolkit.melting.NONISO_THESIS or NONISO_CONSISTENT."""
    beta_removal: float
    """Mass-loss fraction at which a particle is removed [-]."""


@nb.njit(cache=True)
def melt_step_nb(n_sub, dt, d_m, cls, n_p, h_W_m2K, T_fluid_K, hist, laws):
    """``n_sub`` sub-steps of ``dt`` [s] of the melting laws for every particle (in place on the
    per-particle melting state ``hist``, a :class:`MeltHistory`; the classes' laws in ``laws``, a
    :class:`MeltLaws`).

    Returns, per DEM particle (extensive values times N_p): new constituent diameter [m], heat
    from the fluid [J], melted mass [kg], melt enthalpy on the solid reference [J], removed (bool),
    time spent melting in the step [s], time of removal within the step [s], remaining mass and its
    solid-reference enthalpy at removal.
    """
    T_K, reached, m_start, account, d_solidus = hist
    rho, cp, L, T_s, T_l, law, noniso_mode, beta_removal = laws
    n = d_m.shape[0]
    d_new = d_m.copy()
    heat = np.zeros(n)
    melt_m = np.zeros(n)
    melt_H = np.zeros(n)
    removed = np.zeros(n, np.bool_)
    t_melting = np.zeros(n)
    t_removed = np.zeros(n)
    hand_m = np.zeros(n)
    hand_H = np.zeros(n)
    for i in range(n):
        c = cls[i]
        rho_i = rho[c]
        cp_i = cp[c]
        m = melting.sphere_mass_kg(rho_i, d_m[i])
        T = T_K[i]
        acc = account[i]
        q_sum = 0.0
        mm_sum = 0.0
        mH_sum = 0.0
        for k in range(n_sub):
            d = melting.sphere_diameter_m(rho_i, m)
            m_melt = 0.0
            H_melt = 0.0
            if law[c] == 0:
                T, q = melting.inert_heating_nb(m, cp_i, T, h_W_m2K[i], np.pi * d * d, T_fluid_K[i], dt)
            elif law[c] == 1:
                was_below = T < T_s[c]
                m, T, q, m_melt, H_melt = melting.isothermal_step_nb(m, T, rho_i, cp_i, L[c], T_s[c], h_W_m2K[i],
                                                                     T_fluid_K[i], dt)
                if was_below and T >= T_s[c] and not reached[i]:
                    reached[i] = True
                    m_start[i] = m + m_melt
            elif not reached[i]:
                T, acc, q, now = melting.heat_to_solidus_nb(m, T, rho_i, cp_i, T_s[c], h_W_m2K[i], T_fluid_K[i], dt)
                if now:
                    reached[i] = True
                    d_solidus[i] = d
                    m_start[i] = m
            else:
                m, T, acc, q, m_melt, H_melt = melting.nonisothermal_step_nb(
                    m, T, acc, d_solidus[i], rho_i, cp_i, L[c], T_s[c], T_l[c], h_W_m2K[i], T_fluid_K[i], dt,
                    noniso_mode)
            q_sum += q
            mm_sum += m_melt
            mH_sum += H_melt
            if m_melt > 0.0:
                t_melting[i] += dt
            if reached[i] and (1.0 - m / m_start[i] >= beta_removal - 1e-12 or m <= 0.0):
                removed[i] = True
                t_removed[i] = (k + 1) * dt
                hand_m[i] = m * n_p[i]
                hand_H[i] = (m * cp_i * (T - melting.T_REF_K) + acc) * n_p[i]
                m = 0.0
                acc = 0.0
                break
        T_K[i] = T
        account[i] = acc
        d_new[i] = melting.sphere_diameter_m(rho_i, m) if m > 0.0 else d_m[i]
        heat[i] = q_sum * n_p[i]
        melt_m[i] = mm_sum * n_p[i]
        melt_H[i] = mH_sum * n_p[i]
    return d_new, heat, melt_m, melt_H, removed, t_melting, t_removed, hand_m, hand_H


@dataclass
class MeltState:
    """Per-particle melting state, indexed by the persistent pid (so DEM re-sorting is harmless)."""

    reached: np.ndarray
    m_start_kg: np.ndarray
    account_J: np.ndarray
    d_solidus_m: np.ndarray

    @classmethod
    def for_particles(cls, particles, laws) -> "MeltState":
        n = int(particles.pid.max()) + 1 if len(particles) else 0
        st = cls(np.zeros(n, np.bool_), np.zeros(n), np.zeros(n), np.zeros(n))
        pid = particles.pid
        T_s = laws.T_solidus_K[particles.cls]
        mass = laws.density_kg_m3[particles.cls] * np.pi * particles.d_m ** 3 / 6.0
        at = (laws.law[particles.cls] != 0) & (particles.T_K >= T_s)  # starts at the solidus (lumped rule)
        st.reached[pid] = at
        st.m_start_kg[pid] = mass
        st.d_solidus_m[pid] = np.where(at, particles.d_m, 0.0)
        return st

    def arrays(self) -> dict:
        return {"reached": self.reached, "m_start_kg": self.m_start_kg, "account_J": self.account_J,
                "d_solidus_m": self.d_solidus_m}


@dataclass
class HandOver:
    """Mass and energy (fluid reference) of removed particles not yet released to the fluid."""

    x_m: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))
    v_m_s: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))
    mass_kg: np.ndarray = field(default_factory=lambda: np.zeros(0))
    energy_J: np.ndarray = field(default_factory=lambda: np.zeros(0))
    rate_kg_s: np.ndarray = field(default_factory=lambda: np.zeros(0))
    span_s: np.ndarray = field(default_factory=lambda: np.zeros(0))

    def add(self, x_m, v_m_s, mass_kg, energy_J, rate_kg_s, span_s):
        """Queue removed particles; ``span_s``: the part of the current step after each removal."""
        self.x_m = np.concatenate([self.x_m, x_m])
        self.v_m_s = np.concatenate([self.v_m_s, v_m_s])
        self.mass_kg = np.concatenate([self.mass_kg, mass_kg])
        self.energy_J = np.concatenate([self.energy_J, energy_J])
        self.rate_kg_s = np.concatenate([self.rate_kg_s, rate_kg_s])
        self.span_s = np.concatenate([self.span_s, span_s])

    def release(self, dt_s: float, mode: str):
        """Take this step's share: returns (x, v, mass, energy) released; the rest stays pending.

        'instant' releases everything; 'relaxed' releases rate * span (the span is the part of
        the step after the removal for an entry queued this step, ``dt_s`` afterwards); an entry
        without a melting rate goes at once."""
        if mode not in HANDOVER_MODES:
            raise ConfigError(f"physics.removal_handover = {mode!r}; allowed: {HANDOVER_MODES}")
        if mode == "instant":
            share = np.ones_like(self.mass_kg)
        else:
            want = self.rate_kg_s * self.span_s
            share = np.where((want >= self.mass_kg) | (self.rate_kg_s <= 0.0), 1.0,
                             want / np.where(self.mass_kg > 0, self.mass_kg, 1.0))
        dm = np.where(share >= 1.0, self.mass_kg, share * self.mass_kg)
        dE = np.where(share >= 1.0, self.energy_J, share * self.energy_J)
        out = (self.x_m, self.v_m_s, dm, dE)
        self.mass_kg = self.mass_kg - dm
        self.energy_J = self.energy_J - dE
        keep = share < 1.0
        self.x_m, self.v_m_s = self.x_m[keep], self.v_m_s[keep]
        self.mass_kg, self.energy_J, self.rate_kg_s = self.mass_kg[keep], self.energy_J[keep], self.rate_kg_s[keep]
        self.span_s = np.full(self.mass_kg.shape, float(dt_s))
        return out

    def totals(self) -> tuple[float, float]:
        return float(self.mass_kg.sum()), float(self.energy_J.sum())

    def arrays(self) -> dict:
        return {"x_m": self.x_m, "v_m_s": self.v_m_s, "mass_kg": self.mass_kg, "energy_J": self.energy_J,
                "rate_kg_s": self.rate_kg_s, "span_s": self.span_s}


@dataclass
class MeltStep:
    """What one fluid step of melting did (per DEM particle, in the particles' current order)."""

    heat_J: np.ndarray            # heat taken from the fluid
    melt_mass_kg: np.ndarray
    melt_energy_J: np.ndarray     # on the fluid's reference
    removed: np.ndarray
    handed_mass_kg: float
    handed_energy_J: float
    heated_s: np.ndarray | None = None   # time each particle was heated in the step (to its removal) [s]


def particle_energy_J(particles, melt_state: MeltState, laws) -> np.ndarray:
    """Energy of each DEM particle on the fluid's reference [J] (docs/notes/melt.md)."""
    c = particles.cls
    M = particles.mass_kg
    return M * laws.cp_J_kgK[c] * (particles.T_K - melting.T_REF_K) + particles.n_p * melt_state.account_J[
        particles.pid] - M * laws.melt_offset_J_kg[c]


def melt_fluid_step(particles, melt_state: MeltState, laws, h_W_m2K, T_fluid_K, n_sub: int, dt_dem_s: float,
                    noniso_mode: int, removal_beta: float, handover: HandOver) -> MeltStep:
    """Advance the melting of all particles over one fluid step (``n_sub`` DEM sub-steps), shrink
    them, queue the removed ones for hand-over. The caller removes ``removed`` from the DEM."""
    p = particles
    pid = p.pid
    reached = melt_state.reached[pid].copy()
    m_start = melt_state.m_start_kg[pid].copy()
    account = melt_state.account_J[pid].copy()
    d_sol = melt_state.d_solidus_m[pid].copy()
    T = p.T_K.copy()
    class_laws = MeltLaws(laws.density_kg_m3, laws.cp_J_kgK, laws.latent_J_kg, laws.T_solidus_K, laws.T_liquidus_K,
                          laws.law, noniso_mode, removal_beta)
    d_new, heat, mm, mH, removed, t_melt, t_rem, hand_m, hand_H = melt_step_nb(
        n_sub, dt_dem_s, p.d_m, p.cls, p.n_p, np.asarray(h_W_m2K, float), np.asarray(T_fluid_K, float),
        MeltHistory(T, reached, m_start, account, d_sol), class_laws)
    melt_state.reached[pid] = reached
    melt_state.m_start_kg[pid] = m_start
    melt_state.account_J[pid] = account
    melt_state.d_solidus_m[pid] = d_sol
    c0 = laws.melt_offset_J_kg[p.cls]
    melt_E = mH - mm * c0
    p.T_K[:] = T
    shrink = (d_new < p.d_m) & ~removed
    if np.any(shrink):
        p.shrink(np.flatnonzero(shrink), d_new[shrink])
    m0 = m_start * p.n_p
    p.beta[:] = np.where(reached, 1.0 - p.mass_kg / np.where(m0 > 0, m0, 1.0), 0.0)
    handed = (0.0, 0.0)
    if np.any(removed):
        idx = np.flatnonzero(removed)
        p.beta[idx] = 1.0 - hand_m[idx] / m0[idx]
        rate = np.where(t_melt[idx] > 0, mm[idx] / np.where(t_melt[idx] > 0, t_melt[idx], 1.0), 0.0)
        E_r = hand_H[idx] - hand_m[idx] * c0[idx]
        handover.add(p.x[idx], p.v[idx], hand_m[idx], E_r, rate, n_sub * dt_dem_s - t_rem[idx])
        handed = (float(hand_m[idx].sum()), float(E_r.sum()))
        melt_state.account_J[pid[idx]] = 0.0
    return MeltStep(heat, mm, melt_E, removed, *handed, heated_s=np.where(removed, t_rem, n_sub * dt_dem_s))
