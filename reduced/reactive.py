"""Lumped reactive single particle: an MSW, coal or slag particle through its whole life in a prescribed gas.

One particle with one temperature follows :func:`toolkit.particle_laws.particle_step_nb` (thesis Fig.
3.2, Appendix B) until removal at ``melting.REMOVAL_BETA``; the gas (temperature schedule, composition,
pressure, slip) is prescribed and not changed. h = Nu k/d with :mod:`toolkit.gasmix` properties. The
inputs the thesis does not give are ASSUMED defaults of :class:`ReactiveSetup`; the ledger is that of
the particle laws, summed over the steps. Details: ``docs/notes/reactive.md``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from cdmelt.toolkit import correlations, gasmix, melting
from cdmelt.toolkit import particle_laws as pl
from cdmelt.toolkit.particle_laws import (WATER, VOLATILE, CHAR, ASH, N_MASSES, STATE_T_K, STATE_ACCOUNT_J,
    STATE_M_SOLIDUS_KG, STATE_RHO_SOLIDUS_KG_M3)
from cdmelt.toolkit.errors import ConfigError
from cdmelt.toolkit.gasmix import SPECIES

from cdmelt.toolkit.convection import particle_h_W_m2K_nb

LAW_NAMES = {v: k for k, v in pl.LAWS.items()}
"""Law id (the ``law`` column) -> name (Table 3.1)."""

COLUMNS = ("t_s", "T_K", "T_gas_K", "diameter_m", "mass_kg", "m_water_kg", "m_volatile_kg", "m_char_kg",
           "m_ash_kg", "law", "beta", "heat_in_J", "melt_mass_kg")
"""Columns of the time series; row 0 is the initial state, row i the state after step i (``law``: the
law of step i; -1 in row 0)."""

LATENT_ASSUMED_J_KG = 458.0e3
"""ASSUMED latent heat of melting of MSW ash / slag [J/kg]: Table 6.1 gives none; the lead's brief
cites an appendix hint of about 458 kJ/kg, which was not found in the thesis text. The removal
temperature (Eq. 42 geometry) does not depend on it; the melting time does."""

F_H_ASSUMED = 1.0
"""ASSUMED fraction of the char-reaction heat the particle absorbs (Eq. 36 has f_h, the thesis gives
no value; 1 = all of it, the particle-side limit, as the Fluent default for surface reactions)."""


@dataclass(frozen=True)
class ReactiveSetup:
    """A reactive particle in a prescribed gas (SI units).

    Parameters
    ----------
    particle_class : str
        'msw' (Table 6.1 as-received composition), 'coal' (pure char) or 'slag' (pure ash).
    diameter_m, T0_K : float
        Initial diameter [m] and temperature [K].
    schedule_t_s, schedule_T_K : tuple of float
        Gas temperature history [s], [K]: linear between points, held outside.
    X : dict
        Gas mole fractions by species of ``toolkit.gasmix.SPECIES`` (normalised here).
    p_Pa : float
        Pressure [Pa].
    slip_m_s : float
        Gas-particle slip speed [m/s] for the Reynolds number.
    nusselt : str
        A key of ``toolkit.correlations.NUSSELT``.
    dt_s, t_end_s : float
        Step and end time [s]; the run stops earlier at removal.
    f_h : float
        Fraction of the char-reaction heat the particle absorbs [-]; ASSUMED default :data:`F_H_ASSUMED`.
    latent_J_kg : float
        Latent heat of melting [J/kg]; ASSUMED default :data:`LATENT_ASSUMED_J_KG`.
    film : bool
        ASSUMED off (the thesis: kinetics alone). On: a film-diffusion conductance in series
        (:func:`toolkit.particle_laws.film_conductance_kg_m2sPa`) with the Ranz-Marshall Sherwood
        number 2 + 0.6 Re^1/2 Sc^1/3 (heat/mass analogy) and Cantera's mixture-averaged diffusivity
        of O2, CO2, H2O, at the film temperature (T_p + T_g)/2 and the current diameter.
    noniso_mode : int
        ``melting.NONISO_CONSISTENT`` or ``melting.NONISO_THESIS``.
    """

    particle_class: str = "msw"
    diameter_m: float = 0.03
    T0_K: float = 300.0
    schedule_t_s: tuple = (0.0,)
    schedule_T_K: tuple = (1500.0,)
    X: dict = field(default_factory=lambda: {"O2": 0.05, "H2O": 0.20, "CO2": 0.10, "N2": 0.65})
    p_Pa: float = 101325.0
    slip_m_s: float = 0.5
    nusselt: str = "ranz_marshall"
    dt_s: float = 0.5
    t_end_s: float = 20000.0
    f_h: float = F_H_ASSUMED
    latent_J_kg: float = LATENT_ASSUMED_J_KG
    film: bool = False
    noniso_mode: int = melting.NONISO_CONSISTENT


@dataclass
class ReactiveResult:
    """Time series, events and ledger of one reactive run."""

    columns: dict
    law_names: dict                 # law id -> name
    t_drying_end_s: float           # water gone (nan if never)
    t_devolatilization_end_s: float
    t_char_burnout_s: float
    t_solidus_s: float              # first reached T_s (storage array set)
    t_removed_s: float
    T_removed_K: float
    energy_closure: float           # |ledger residual| / (|H0| + |heat| + |gas enthalpy|)
    element_closure: float          # max |C, H, O, N in - out| / max element amount
    state: np.ndarray               # final particle state (``particle_laws.STATE_FIELDS``)
    dm_gas_kg: np.ndarray = field(default_factory=lambda: np.zeros(len(SPECIES)))  # total gas exchanged
    melt_kg: np.ndarray = field(default_factory=lambda: np.zeros(N_MASSES))               # total melt per component

    def law_sequence(self) -> list[str]:
        """Names of the laws in the order they became active (consecutive repeats dropped)."""
        laws = self.columns["law"][1:].astype(int)
        seq = [laws[0]] + [b for a, b in zip(laws[:-1], laws[1:]) if a != b] if laws.size else []
        return [self.law_names[k] for k in seq]


def _mole_fractions(X: dict) -> np.ndarray:
    unknown = set(X) - set(SPECIES)
    if unknown:
        raise ConfigError(f"gas species {sorted(unknown)} unknown; allowed {SPECIES}")
    x = np.array([float(X.get(s, 0.0)) for s in SPECIES])
    if np.any(x < 0.0) or not x.sum() > 0.0:
        raise ConfigError(f"gas mole fractions {X} must be >= 0 with a positive sum")
    return x / x.sum()


def _check(s: ReactiveSetup) -> None:
    if s.nusselt not in correlations.NUSSELT_ID:
        raise ConfigError(f"nusselt = {s.nusselt!r} unknown; choose from {tuple(correlations.NUSSELT_ID)}")
    if not 0.0 <= s.f_h <= 1.0:
        raise ConfigError(f"f_h = {s.f_h}, must be in [0, 1]")
    if not (s.dt_s > 0.0 and s.t_end_s > 0.0):
        raise ConfigError(f"dt_s = {s.dt_s} s and t_end_s = {s.t_end_s} s must be > 0")
    if len(s.schedule_t_s) != len(s.schedule_T_K) or not s.schedule_t_s:
        raise ConfigError("schedule_t_s and schedule_T_K must be non-empty and of equal length")
    if s.latent_J_kg < 0.0:
        raise ConfigError(f"latent_J_kg = {s.latent_J_kg} J/kg, must be >= 0")


class _Gas:
    """Gas transport properties at the gas temperature (Cantera), cached per temperature."""

    def __init__(self, x: np.ndarray, p_Pa: float):
        self.p = p_Pa
        mw = np.array(gasmix.gas_mixture().molecular_weights)
        y = x * mw / np.dot(x, mw)
        self.Y = dict(zip(SPECIES, y))
        self._cache = {}

    def at(self, T_K: float):
        if T_K not in self._cache:
            g = gasmix.gas_mixture()
            gasmix.mixture_properties(T_K, self.p, self.Y)
            D = np.array(g.mix_diff_coeffs)[[pl.O2, pl.CO2, pl.H2O]]
            self._cache[T_K] = (g.density_mass, g.cp_mass, g.thermal_conductivity, g.viscosity, D)
        return self._cache[T_K]


def _diameter_m(state, cls) -> float:
    m = state[:N_MASSES].sum()
    if state[STATE_M_SOLIDUS_KG] > 0.0:
        return float(melting.sphere_diameter_m(state[STATE_RHO_SOLIDUS_KG_M3], m))
    return float(melting.sphere_diameter_m(pl.particle_density_kg_m3_nb(state[:N_MASSES], cls.component_density_kg_m3),
                                           m))


def integrate(setup: ReactiveSetup) -> ReactiveResult:
    """Integrate one reactive particle from t = 0 to removal, burnout or ``t_end_s``."""
    s = setup
    _check(s)
    data, cls = pl.law_data(), pl.particle_class(s.particle_class)
    x = _mole_fractions(s.X)
    gas = _Gas(x, s.p_Pa)
    nu_id = correlations.NUSSELT_ID[s.nusselt]
    sched_t = np.asarray(s.schedule_t_s, dtype=float)
    sched_T = np.asarray(s.schedule_T_K, dtype=float)
    state = pl.new_particle_state(s.particle_class, s.diameter_m, s.T0_K)
    first = state.copy()
    heat = gas_H = melt_H = 0.0
    dm_gas_sum, melt = np.zeros(len(SPECIES)), np.zeros(N_MASSES)
    rows = [(0.0, state[STATE_T_K], float(np.interp(0.0, sched_t, sched_T)), _diameter_m(state, cls),
             state[:N_MASSES].sum(),
             *state[:N_MASSES], -1, 0.0, 0.0, 0.0)]
    events = dict(dry=math.nan, devol=math.nan, char=math.nan, solidus=math.nan, removed=math.nan)
    t, removed = 0.0, False
    n_steps = int(math.ceil(s.t_end_s / s.dt_s - 1e-9))
    for _ in range(n_steps):
        T_gas = float(np.interp(t + 0.5 * s.dt_s, sched_t, sched_T))
        rho_f, cp_f, k_f, mu_f, D = gas.at(T_gas)
        d = _diameter_m(state, cls)
        h = particle_h_W_m2K_nb(d, s.slip_m_s, rho_f, mu_f, k_f, cp_f * mu_f / k_f, nu_id, 2.0, 1.0, 0.0)
        if s.film:
            Re = rho_f * s.slip_m_s * d / mu_f
            Sh = np.array([correlations.ranz_marshall(Re, mu_f / (rho_f * Dj)) for Dj in D])
            film = np.asarray(pl.film_conductance_kg_m2sPa(Sh, D, d, 0.5 * (state[STATE_T_K] + T_gas)), dtype=float)
        else:
            film = pl.NO_FILM_LIMIT
        new, law, q, dm_gas, ge, melt_ash, melt_char, melt_J, removed = pl.particle_step_nb(
            data, cls, state, h, T_gas, x, s.p_Pa, s.dt_s, film, s.latent_J_kg, s.f_h, s.noniso_mode,
            pl.WATER_BOILING_POINT_K)
        t += s.dt_s
        heat += q
        gas_H += ge
        melt_H += melt_J
        dm_gas_sum += dm_gas
        melt[ASH] += melt_ash
        melt[CHAR] += melt_char
        for key, i in (("dry", WATER), ("devol", VOLATILE), ("char", CHAR)):
            if math.isnan(events[key]) and state[i] > 0.0 and new[i] == 0.0:
                events[key] = t
        if math.isnan(events["solidus"]) and new[STATE_M_SOLIDUS_KG] > 0.0:
            events["solidus"] = t
        state = new
        m = state[:N_MASSES].sum()
        beta = 1.0 - m / state[STATE_M_SOLIDUS_KG] if state[STATE_M_SOLIDUS_KG] > 0.0 else 0.0
        rows.append((t, state[STATE_T_K], T_gas, _diameter_m(state, cls) if m > 0.0 else 0.0, m, *state[:N_MASSES],
                     law, beta,
                     heat, melt.sum()))
        if removed:
            events["removed"] = t
            break
    out = np.array(rows, dtype=float)
    cols = {name: out[:, j] for j, name in enumerate(COLUMNS)}
    H0 = pl.particle_state_enthalpy_J_nb(data, cls, first)
    H1 = pl.particle_state_enthalpy_J_nb(data, cls, state) if state[:N_MASSES].sum() > 0.0 else state[STATE_ACCOUNT_J]
    energy = abs((H1 + melt_H - H0) - (heat - gas_H)) / (abs(H0) + abs(heat) + abs(gas_H))
    before = pl.component_elements_kmol(first[:N_MASSES])
    after = pl.component_elements_kmol(state[:N_MASSES]) + pl.component_elements_kmol(melt) + pl.species_elements_kmol(
        dm_gas_sum)
    scale = np.max(before)
    elements = float(np.max(np.abs(after - before)) / scale) if scale > 0.0 else float(np.max(np.abs(after)))
    return ReactiveResult(
        columns=cols, law_names=dict(LAW_NAMES), t_drying_end_s=events["dry"],
        t_devolatilization_end_s=events["devol"], t_char_burnout_s=events["char"], t_solidus_s=events["solidus"],
        t_removed_s=events["removed"], T_removed_K=float(state[STATE_T_K]) if removed else math.nan,
        energy_closure=float(energy), element_closure=elements, state=state, dm_gas_kg=dm_gas_sum, melt_kg=melt)


__all__ = ["ReactiveSetup", "ReactiveResult", "integrate", "COLUMNS", "LAW_NAMES", "LATENT_ASSUMED_J_KG",
           "F_H_ASSUMED"]
