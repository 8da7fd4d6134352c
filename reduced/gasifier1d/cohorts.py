"""Numba kernels for the particle cohorts of one cell: one time step of the toolkit particle laws.

A cohort is the particles of one class fed in one step (count N, one state). Each takes one
:func:`toolkit.particle_laws.particle_step_nb` call against the cell's gas; its char uptake is linear in
the mole fractions with the conductance :func:`char_conductance_nb`, which lets :mod:`.cell` solve the
exchange implicitly. Heat transfer: Wakao-Kaguei; mass transfer by the heat-mass analogy.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numba as nb
import numpy as np

from cdmelt.toolkit import particle_laws as pl
from cdmelt.toolkit.particle_laws import (WATER, VOLATILE, CHAR, ASH, N_MASSES, STATE_T_K, STATE_M_SOLIDUS_KG,
    STATE_RHO_SOLIDUS_KG_M3)
from cdmelt.toolkit.bed_transfer import packed_bed_transfer_nb
from cdmelt.reduced.gasifier1d.gas import N_SPECIES


@nb.njit(cache=True)
def particle_volume_m3_nb(cls, state):
    """Volume of one particle of a cohort [m3]."""
    m = state[WATER] + state[VOLATILE] + state[CHAR] + state[ASH]
    if m <= 0.0:
        return 0.0
    rho = state[STATE_RHO_SOLIDUS_KG_M3] if state[STATE_M_SOLIDUS_KG] > 0.0 else \
        pl.particle_density_kg_m3_nb(state[:N_MASSES], cls.component_density_kg_m3)
    return m / rho


@nb.njit(cache=True)
def takes_char_gas_nb(state):
    """True when the cohort's law this step exchanges gas with its char (surface reactions or
    combustion-melting with char left): its gas exchange then depends on the gas mole fractions."""
    law = pl.select_law_nb(state)
    if law == pl.LAW_SURFACE_REACTIONS:
        return True
    return law == pl.LAW_COMBUSTION_MELTING and state[CHAR] > 0.0


@nb.njit(cache=True)
def char_takers_nb(states, select):
    """:func:`takes_char_gas_nb` of the cohorts ``select`` of ``states``, (len(select),) bool."""
    out = np.empty(select.size, dtype=np.bool_)
    for q in range(select.size):
        out[q] = takes_char_gas_nb(states[select[q]])
    return out


@nb.njit(cache=True)
def char_conductance_nb(data, cls, states, counts, select, T_gas_K, p_Pa, rho_g, mu_g, k_g, cp_g, U_sup_m_s,
                        diff_m2_s, film_on):
    """Summed char-reaction conductances of the cohorts ``select`` [kmol C/s per unit mole fraction], (3,).

    Cohort c takes reactant j (O2, CO2, H2O) at N A p / (1/k_j + 1/D_j) / M_C x_j
    over the step (:func:`toolkit.particle_laws.char_consumption_nb`), with k_j
    at the particle's start-of-step temperature; the total is exact unless a
    cohort's char runs out within the step (then it takes less).
    """
    K = np.zeros(3)
    for c in select:
        st = states[c]
        if counts[c] <= 0.0 or not takes_char_gas_nb(st):
            continue
        _h, film, area = packed_bed_transfer_nb(data, cls, st, T_gas_K, rho_g, mu_g, k_g, cp_g, U_sup_m_s, diff_m2_s,
                                      film_on)
        for j in range(3):
            k_j = cls.char_A[j] * math.exp(-cls.char_E_J_mol[j] * 1000.0 / (pl.GAS_CONSTANT_J_KMOL_K * st[STATE_T_K]))
            if k_j > 0.0:
                K[j] += counts[c] * area * p_Pa / (1.0 / k_j + 1.0 / film[j]) / data.carbon_molar_mass
    return K


class CellGas(NamedTuple):
    """The gas of one cell as its cohorts see it over a step (:func:`step_cohorts_nb`)."""

    T_K: float
    """Temperature [K]."""
    X: np.ndarray
    """Mole fractions, (N_SPECIES,)."""
    p_Pa: float
    """Pressure [Pa]."""
    rho_kg_m3: float
    """Density [kg/m3]."""
    mu_Pa_s: float
    """Viscosity [Pa s]."""
    k_W_mK: float
    """Conductivity [W/(m K)]."""
    cp_J_kgK: float
    """Heat capacity [J/(kg K)]."""
    U_sup_m_s: float
    """Superficial velocity [m/s]."""
    diff_m2_s: np.ndarray
    """Diffusivities of O2, CO2, H2O [m2/s], (3,)."""
    cond_rate_1_s: float
    """Bed-conduction rate of the cell [1/s] (:class:`.conduction.BedConduction`: a particle of heat capacity
    m c_p at T_p takes m c_p cond_rate_1_s (cond_target_K - T_p) [W])."""
    cond_target_K: float
    """Temperature the bed conduction draws the cell's particles toward [K] (:class:`.conduction.BedConduction`)."""


class LawOptions(NamedTuple):
    """Options of the particle laws that hold for a whole run (:func:`toolkit.particle_laws.particle_step_nb`)."""

    film_on: bool
    """Film diffusion limits the char reactions."""
    latent_J_kg: float
    """Latent heat of melting of the slag-forming classes [J/kg]."""
    f_h: float
    """Share of the char reaction heat the particle keeps [-]."""
    mode: int
    """Non-isothermal mode of :mod:`toolkit.melting`."""
    T_boil_K: float
    """Boiling point of the particles' water [K]."""
    substeps: int
    """Sub-steps of the particle laws of a cohort whose gas exchange does not depend on the gas composition
    (:func:`step_cohorts_nb`; :func:`particle_substeps`)."""


def particle_substeps(dt_s, particle_substep_s):
    """Sub-steps of the longest length ``particle_substep_s`` that make up a step ``dt_s`` (at least 1)."""
    return max(1, math.ceil(dt_s / particle_substep_s - 1e-9))


@nb.njit(cache=True)
def step_cohorts_nb(data, cls, states, counts, select, dt_s, gas, opts, new_states, removed):
    """Advance the cohorts ``select`` by one step against the cell's gas ``gas`` (:class:`CellGas`) with the
    laws' options ``opts`` (:class:`LawOptions`); writes ``new_states`` and ``removed`` at those indices
    (``states`` untouched).

    Bed conduction (:class:`.conduction.BedConduction`): each particle takes
    m c_p cond_rate_1_s (cond_target_K - T_p) [W] (c_p and T_p at the start of
    the step, as the cell's heat capacity and mean temperature, so the cohorts'
    shares sum to the cell's conduction heat), passed to its law as a gas
    temperature raised by that source over h A; the law's heat from the gas
    then includes it and the gas is credited with it, so the gas pays only the
    convective part and the cell gains exactly the conduction heat.

    Sub-steps: a cohort that does not take gas from its char (drying, devolatilizing, heating inertly) is
    advanced in ``opts.substeps`` equal sub-steps against the same gas, each with the transfer coefficients
    of its state, so a law that ends within the step (the water runs out, the volatiles are gone) hands over
    to the next law within the step instead of at the next step: the vaporization law ends its step when the
    water runs out and the devolatilization rate is taken at the start-of-step temperature, so in one step
    of dt a particle would dry, then wait at the boiling point and release nothing while it heats for up to
    a further dt. A cohort whose char starts to take gas within the step (its devolatilization is done)
    spends the rest of the step with no char reaction (its uptake would not be in the cell's implicit char
    exchange, :func:`char_conductance_nb`): its char reacts from the next step, as with one sub-step.
    Cohorts that take gas from their char take one step (their uptake is linear in the mole fractions
    only over one step).

    A removed particle (melted to beta >= 0.95, or gone) hands its remaining
    char and ash and their enthalpy to the melt (with the conduction heat of the
    sub-steps left in the step); its new state is zero but for the temperature
    at removal.

    Returns
    -------
    dm_gas_kg (N_SPECIES,), gas_energy_J, melt_ash_kg, melt_char_kg, melt_enthalpy_J, hA_W_K
        Sums over the cohorts (count times per particle) for the step; the gas
        energy is sum N (gas_enthalpy - heat_from_gas), what the gas gains.
    """
    T_gas_K, X, p_Pa, rho_g, mu_g, k_g, cp_g, U_sup_m_s, diff_m2_s, cond_rate_1_s, cond_target_K = gas
    film_on, latent_J_kg, f_h, mode, T_boil_K, substeps = opts
    no_char_gas = np.zeros_like(X)
    dm = np.zeros(N_SPECIES)
    ge = 0.0
    ma = 0.0
    mc = 0.0
    mH = 0.0
    hA = 0.0
    for c in select:
        st = states[c]
        N = counts[c]
        if N <= 0.0:
            continue
        h, film, area = packed_bed_transfer_nb(data, cls, st, T_gas_K, rho_g, mu_g, k_g, cp_g, U_sup_m_s, diff_m2_s,
                                     film_on)
        hA += N * h * area
        src = 0.0       # the conduction heat [W], from the start-of-step state (the cell's heat capacity)
        if cond_rate_1_s != 0.0:
            src = (pl.particle_cp_J_kgK_nb(data, st[:N_MASSES], st[STATE_T_K])
                   * (st[WATER] + st[VOLATILE] + st[CHAR] + st[ASH]) * cond_rate_1_s
                   * (cond_target_K - st[STATE_T_K]))
        n_sub = 1 if takes_char_gas_nb(st) else substeps
        cur = st
        t_left = dt_s
        for k in range(n_sub):
            if k > 0:
                h, film, area = packed_bed_transfer_nb(data, cls, cur, T_gas_K, rho_g, mu_g, k_g, cp_g, U_sup_m_s,
                                                       diff_m2_s, film_on)
            char_started = k > 0 and takes_char_gas_nb(cur)     # the rest of the step without char reactions
            last = k == n_sub - 1 or char_started
            sub = t_left if last else dt_s / n_sub
            new, _law, heat, dmg, gas_h, a, ch, H, gone = pl.particle_step_nb(
                data, cls, cur, h, T_gas_K + src / (h * area), no_char_gas if char_started else X, p_Pa, sub, film,
                latent_J_kg, f_h, mode, T_boil_K)
            dm += N * dmg
            ge += N * (gas_h - heat + src * sub)
            ma += N * a
            mc += N * ch
            mH += N * H
            t_left -= sub
            if gone or last:
                break
            cur = new
        if gone:
            ma += N * new[ASH]
            mc += N * new[CHAR]
            # the conduction heat of the rest of the step goes with the removed material (the cell takes it whole)
            mH += N * (pl.particle_state_enthalpy_J_nb(data, cls, new) + src * t_left)
            T_removed = new[STATE_T_K]
            new = np.zeros_like(new)
            new[STATE_T_K] = T_removed  # no mass: only a record of the temperature at removal
        new_states[c] = new
        removed[c] = gone
    return dm, ge, ma, mc, mH, hA
