"""Reactive DEM parcels: every parcel steps through the toolkit particle laws on its cell's gas.

A parcel stands for ``N_p`` identical constituent particles of one class (MSW, coal, slag) whose state
row is a :data:`toolkit.particle_laws.STATE_FIELDS` vector. :func:`step_parcels` advances all parcels
over one step with :func:`toolkit.particle_laws.particle_step_nb` and returns, per parcel and already
times ``N_p``, the gas species exchanged, the heat taken from the gas, the melt and the removal flag;
:func:`cell_sources` deposits those products into the cells through a coupling kernel.
"""

from __future__ import annotations

from typing import NamedTuple

import numba as nb
import numpy as np

from cdmelt.toolkit import melting
from cdmelt.toolkit.bed_transfer import packed_bed_transfer_nb
from cdmelt.toolkit import particle_laws as pl
from cdmelt.toolkit.errors import ConfigError, ModelRangeError
from cdmelt.toolkit.gasmix import SPECIES
from cdmelt.toolkit.particle_laws import (ASH, CHAR, N_MASSES, N_STATE, STATE_ACCOUNT_J, STATE_M_SOLIDUS_KG, STATE_T_K)

CLASS_NAMES = pl.PARTICLE_CLASS_NAMES
"""Parcel class ids index this tuple: 0 'msw', 1 'coal', 2 'slag'."""

N_SPECIES = len(SPECIES)


class ParcelGas(NamedTuple):
    """Gas seen by each parcel (its cell's values), n parcels."""

    T_K: np.ndarray
    """Gas temperature [K], (n,)."""
    X: np.ndarray
    """Mole fractions in ``toolkit.gasmix.SPECIES`` order [-], (n, 8)."""
    p_Pa: np.ndarray
    """Pressure [Pa], (n,)."""
    h_W_m2K: np.ndarray
    """Heat-transfer coefficient of a constituent particle at its current diameter [W/(m2 K)], (n,), > 0."""
    film_kg_m2sPa: np.ndarray
    """Film conductances of the char reactions (``particle_laws.film_conductance_kg_m2sPa``), (n, 3);
    ``inf`` for the thesis's kinetics alone."""


class ParcelLawSettings(NamedTuple):
    """Inputs of the laws the thesis does not fix (the scene states them)."""

    latent_J_kg: float
    """Latent heat of melting [J/kg], >= 0."""
    f_h: float
    """Fraction of the char-reaction heat the particle absorbs, in [0, 1]."""
    noniso_mode: int
    """``melting.NONISO_CONSISTENT`` or ``melting.NONISO_THESIS``."""
    T_boil_K: float
    """Boiling point of the particle water [K]."""
    remove_at_liquidus: bool
    """Initiation-period switch (thesis §6.3), off by default in a scene: no melt is added to the liquid
    (what the laws melt and, at removal, the remaining solid are booked in ``discarded_kg``), and a
    melting parcel is also removed once at or above its liquidus."""


class ParcelStepResult(NamedTuple):
    """Outcome of one parcel step; every amount is per parcel, i.e. N_p times a constituent's."""

    state: np.ndarray
    """New constituent-particle states, (n, N_STATE); a removed parcel's row has zero masses and account."""
    law: np.ndarray
    """Law id of the step (``particle_laws.LAWS``), (n,)."""
    dm_gas_kg: np.ndarray
    """Gas species released (> 0) or taken (< 0) [kg], (n, 8)."""
    heat_from_gas_J: np.ndarray
    """Heat taken from the gas [J], (n,)."""
    gas_enthalpy_J: np.ndarray
    """Absolute enthalpy (formation included) of the gas exchanged, at the particle temperature [J], (n,)."""
    melt_kg: np.ndarray
    """Melt handed to the liquid per component (``particle_laws.COMPONENTS``) [kg], (n, 4); at removal
    it includes the remaining solid (all zero under ``remove_at_liquidus``)."""
    melt_enthalpy_J: np.ndarray
    """Absolute enthalpy of that melt [J], (n,)."""
    discarded_kg: np.ndarray
    """Solid and melt removed without reaching the liquid (``remove_at_liquidus``) per component [kg], (n, 4)."""
    discarded_enthalpy_J: np.ndarray
    """Absolute enthalpy of the discarded solid, account included [J], (n,)."""
    removed: np.ndarray
    """True where the parcel is gone: beta >= ``melting.REMOVAL_BETA``, no mass left, or the liquidus
    switch; the DEM deletes it."""

    @property
    def gas_energy_source_J(self) -> np.ndarray:
        """Energy the gas gains [J], (n,): the enthalpy of the species it receives less the heat it gives."""
        return self.gas_enthalpy_J - self.heat_from_gas_J


class ParcelClasses(NamedTuple):
    """The three :class:`toolkit.particle_laws.ParticleClass` in ``CLASS_NAMES`` order."""

    msw: pl.ParticleClass
    coal: pl.ParticleClass
    slag: pl.ParticleClass


def parcel_classes() -> ParcelClasses:
    """The particle classes of Tables 6.1 and 6.2, indexed by class id."""
    return ParcelClasses(*(pl.particle_class(name) for name in CLASS_NAMES))


@nb.njit(cache=True)
def _class_of(classes, c):
    if c == 0:
        return classes[0]
    if c == 1:
        return classes[1]
    return classes[2]


@nb.njit(cache=True)
def _step_parcels_nb(data, classes, class_id, n_p, states, gas, settings, dt_s, out):
    """Loop of :func:`step_parcels`; fills the arrays of ``out`` (a :class:`ParcelStepResult`)."""
    for i in range(states.shape[0]):
        cls = _class_of(classes, class_id[i])
        new, law, heat, dm_gas, gas_h, melt_ash, melt_char, melt_h, removed = pl.particle_step_nb(
            data, cls, states[i], gas.h_W_m2K[i], gas.T_K[i], gas.X[i], gas.p_Pa[i], dt_s,
            gas.film_kg_m2sPa[i], settings.latent_J_kg, settings.f_h, settings.noniso_mode, settings.T_boil_K)
        N = n_p[i]
        melt_c = np.zeros(N_MASSES)
        melt_c[ASH] = melt_ash
        melt_c[CHAR] = melt_char
        rest = np.zeros(N_MASSES)
        rest_h = 0.0
        if (settings.remove_at_liquidus and cls.melts and new[STATE_M_SOLIDUS_KG] > 0.0
                and new[STATE_T_K] >= cls.T_liquidus_K):
            removed = True
        if removed:
            m_left = 0.0
            for k in range(N_MASSES):
                m_left += new[k]
            if m_left > 0.0:
                rest_h = pl.particle_state_enthalpy_J_nb(data, cls, new)
            else:
                rest_h = new[STATE_ACCOUNT_J]
            for k in range(N_MASSES):
                rest[k] = new[k]
                new[k] = 0.0
            new[STATE_ACCOUNT_J] = 0.0
        out.state[i] = new
        out.law[i] = law
        out.dm_gas_kg[i] = N * dm_gas
        out.heat_from_gas_J[i] = N * heat
        out.gas_enthalpy_J[i] = N * gas_h
        if settings.remove_at_liquidus:
            out.melt_kg[i] = 0.0
            out.melt_enthalpy_J[i] = 0.0
            out.discarded_kg[i] = N * (melt_c + rest)
            out.discarded_enthalpy_J[i] = N * (melt_h + rest_h)
        else:
            out.melt_kg[i] = N * (melt_c + rest)
            out.melt_enthalpy_J[i] = N * (melt_h + rest_h)
            out.discarded_kg[i] = 0.0
            out.discarded_enthalpy_J[i] = 0.0
        out.removed[i] = removed


def _check(class_id, n_p, states, gas: ParcelGas, settings: ParcelLawSettings, dt_s):
    n = states.shape[0]
    if states.ndim != 2 or states.shape[1] != N_STATE:
        raise ConfigError(f"parcel states shape {states.shape}; need (n, {N_STATE})")
    if class_id.shape != (n,) or n_p.shape != (n,):
        raise ConfigError(f"class_id {class_id.shape} and n_p {n_p.shape} must have shape ({n},)")
    if n and (class_id.min() < 0 or class_id.max() >= len(CLASS_NAMES)):
        raise ConfigError(f"class_id in [{class_id.min()}, {class_id.max()}]; allowed 0 .. {len(CLASS_NAMES) - 1} "
                          f"({CLASS_NAMES})")
    if n and not np.all(n_p > 0.0):
        raise ConfigError(f"n_p min {n_p.min()}; particles per parcel must be > 0")
    for key, shape in (("T_K", (n,)), ("X", (n, N_SPECIES)), ("p_Pa", (n,)), ("h_W_m2K", (n,)),
                       ("film_kg_m2sPa", (n, 3))):
        if getattr(gas, key).shape != shape:
            raise ConfigError(f"gas.{key} shape {getattr(gas, key).shape}; need {shape}")
    if n and not np.all(gas.h_W_m2K > 0.0):
        raise ConfigError(f"gas.h_W_m2K min {gas.h_W_m2K.min()} W/(m2 K); must be > 0")
    if not dt_s > 0.0:
        raise ConfigError(f"dt_s = {dt_s} s; must be > 0")
    if not 0.0 <= settings.f_h <= 1.0:
        raise ConfigError(f"f_h = {settings.f_h}; must be in [0, 1]")
    if not settings.latent_J_kg >= 0.0:
        raise ConfigError(f"latent_J_kg = {settings.latent_J_kg} J/kg; must be >= 0")
    if settings.noniso_mode not in melting.NONISOTHERMAL_MODES.values():
        raise ConfigError(f"noniso_mode = {settings.noniso_mode}; allowed {melting.NONISOTHERMAL_MODES}")


def step_parcels(class_id, n_p, states, gas: ParcelGas, settings: ParcelLawSettings, dt_s: float,
                 classes: ParcelClasses | None = None) -> ParcelStepResult:
    """Advance n parcels over ``dt_s`` [s] in their cells' gas with the particle laws.

    Parameters
    ----------
    class_id : int array (n,)
        Index into ``CLASS_NAMES``.
    n_p : float array (n,)
        Constituent particles per parcel, > 0 (coarse graining: products are N_p times a particle's).
    states : float array (n, N_STATE)
        Constituent-particle states (``particle_laws.STATE_FIELDS``); not modified.
    gas, settings : ParcelGas, ParcelLawSettings
    classes : ParcelClasses, optional
        Default :func:`parcel_classes`.

    Returns
    -------
    ParcelStepResult
        Per parcel: N_p (solid_old - solid_new) = gas + melt + discarded in every element and the ash,
        and N_p (H_new - H_old) + melt_enthalpy + discarded_enthalpy = heat_from_gas - gas_enthalpy.

    Example
    -------
    >>> r = step_parcels(np.array([2]), np.array([10.0]), np.array([pl.new_particle_state('slag', 0.02, 300.0)]),
    ...                  ParcelGas(np.array([1600.0]), np.eye(8)[[4]], np.array([1e5]), np.array([50.0]),
    ...                            np.full((1, 3), np.inf)), ParcelLawSettings(458e3, 1.0, 1, 373.124, False), 1.0)
    >>> bool(r.state[0, pl.STATE_T_K] > 300.0)
    True
    """
    class_id = np.ascontiguousarray(class_id, dtype=np.int64)
    n_p = np.ascontiguousarray(n_p, dtype=float)
    states = np.ascontiguousarray(states, dtype=float)
    gas = ParcelGas(*(np.ascontiguousarray(a, dtype=float) for a in gas))
    settings = ParcelLawSettings(float(settings.latent_J_kg), float(settings.f_h), int(settings.noniso_mode),
                                 float(settings.T_boil_K), bool(settings.remove_at_liquidus))
    _check(class_id, n_p, states, gas, settings, dt_s)
    n = states.shape[0]
    out = ParcelStepResult(
        state=np.empty((n, N_STATE)), law=np.empty(n, np.int64), dm_gas_kg=np.empty((n, N_SPECIES)),
        heat_from_gas_J=np.empty(n), gas_enthalpy_J=np.empty(n), melt_kg=np.empty((n, N_MASSES)),
        melt_enthalpy_J=np.empty(n), discarded_kg=np.empty((n, N_MASSES)), discarded_enthalpy_J=np.empty(n),
        removed=np.empty(n, np.bool_))
    classes = classes or parcel_classes()
    try:
        _step_parcels_nb(pl.law_data(), classes, class_id, n_p, states, gas, settings, float(dt_s), out)
    except ModelRangeError as err:
        raise ModelRangeError(f"{err} [{_failing_parcel(classes, class_id, states, gas, settings, dt_s)}]") from None
    return out


def _failing_parcel(classes, class_id, states, gas, settings, dt_s) -> str:
    """Name the first parcel whose law step raises (the slow path of an error message)."""
    for i in range(states.shape[0]):
        try:
            pl.particle_step_nb(pl.law_data(), classes[class_id[i]], states[i], gas.h_W_m2K[i], gas.T_K[i],
                                gas.X[i], gas.p_Pa[i], float(dt_s), gas.film_kg_m2sPa[i], settings.latent_J_kg,
                                settings.f_h, settings.noniso_mode, settings.T_boil_K)
        except ModelRangeError:
            return (f"parcel {i}: class {CLASS_NAMES[class_id[i]]!r}, T_K = {states[i, STATE_T_K]:.6g}, "
                    f"gas T_K = {gas.T_K[i]:.6g}, h_W_m2K = {gas.h_W_m2K[i]:.6g}")
    return "parcel not found"


@nb.njit(cache=True)
def _parcel_enthalpies_nb(data, classes, class_id, n_p, states, out):
    for i in range(states.shape[0]):
        out[i] = n_p[i] * pl.particle_state_enthalpy_J_nb(data, _class_of(classes, class_id[i]), states[i])


def parcel_enthalpy_J(class_id, n_p, states, classes: ParcelClasses | None = None) -> np.ndarray:
    """Absolute enthalpy of each parcel, N_p (H + account) of its constituent [J], (n,) (formation included,
    the ledger's measure of ``step_parcels``)."""
    out = np.empty(states.shape[0])
    _parcel_enthalpies_nb(pl.law_data(), classes or parcel_classes(), np.ascontiguousarray(class_id, np.int64),
                          np.ascontiguousarray(n_p, float), np.ascontiguousarray(states, float), out)
    return out


@nb.njit(cache=True)
def _parcel_diameters_nb(classes, class_id, states, out):
    for i in range(states.shape[0]):
        out[i] = pl.particle_diameter_m_nb(_class_of(classes, class_id[i]), states[i])


def constituent_diameter_m(class_id, states, classes: ParcelClasses | None = None) -> np.ndarray:
    """Diameter of each parcel's constituent particle as the laws take it [m], (n,) (0 once it has no mass)."""
    out = np.empty(states.shape[0])
    _parcel_diameters_nb(classes or parcel_classes(), np.ascontiguousarray(class_id, np.int64),
                         np.ascontiguousarray(states, float), out)
    return out


class ParcelFluid(NamedTuple):
    """The gas at each parcel for its transfer laws, n parcels."""

    T_K: np.ndarray
    rho_kg_m3: np.ndarray
    mu_Pa_s: np.ndarray
    k_W_mK: np.ndarray
    cp_J_kgK: np.ndarray
    U_sup_m_s: np.ndarray
    """Superficial slip speed alpha_g |u_g - v| [m/s]."""
    diff_m2_s: np.ndarray
    """Diffusivities of O2, CO2, H2O [m2/s], (n, 3)."""


@nb.njit(cache=True)
def _parcel_transfer_nb(data, classes, class_id, states, fluid, film_on, h, film, area):
    for i in range(states.shape[0]):
        h[i], film[i], area[i] = packed_bed_transfer_nb(
            data, _class_of(classes, class_id[i]), states[i], fluid.T_K[i], fluid.rho_kg_m3[i], fluid.mu_Pa_s[i],
            fluid.k_W_mK[i], fluid.cp_J_kgK[i], fluid.U_sup_m_s[i], fluid.diff_m2_s[i], film_on)


def parcel_transfer(class_id, states, fluid: ParcelFluid, film_on: bool, classes: ParcelClasses | None = None):
    """Per parcel: h of its constituent [W/(m2 K)], char film conductances (n, 3) [kg/(m2 s Pa)] and the
    constituent's area [m2], by the packed-bed laws the 1D gasifier's cohorts use
    (`toolkit.bed_transfer.packed_bed_transfer_nb`)."""
    n = states.shape[0]
    h, film, area = np.empty(n), np.empty((n, 3)), np.empty(n)
    fluid = ParcelFluid(*(np.ascontiguousarray(a, dtype=float) for a in fluid))
    _parcel_transfer_nb(pl.law_data(), classes or parcel_classes(), np.ascontiguousarray(class_id, np.int64),
                        np.ascontiguousarray(states, float), fluid, bool(film_on), h, film, area)
    return h, film, area


class CellGasSources(NamedTuple):
    """Per-cell gas sources of the parcels over a step (grid shape fields)."""

    S_species_kg_m3s: np.ndarray
    """Species mass source [kg/(m3 s)], (8,) + grid shape; negative where a char reaction takes a species."""
    S_mass_kg_m3s: np.ndarray
    """Their sum [kg/(m3 s)]."""
    S_release_kg_m3s: np.ndarray
    """The released part (>= 0) of the species source, (8,) + grid shape: what a fluid phase that takes
    only non-negative species sources can be given."""
    S_uptake_kg_m3s: np.ndarray
    """The consumed part (>= 0, e.g. O2 and CO2 taken by char), (8,) + grid shape;
    ``S_species = S_release - S_uptake`` (for a sink applied in the chemistry step)."""
    S_energy_W_m3: np.ndarray
    """Energy source of the gas [W/m3]: absolute enthalpy of the species received less the heat given
    (formation enthalpies included, so the gas energy must be sensible + chemical)."""
    melt_kg: np.ndarray
    """Melt per cell [kg], grid shape (all components)."""
    melt_enthalpy_J: np.ndarray
    """Its absolute enthalpy [J], grid shape."""


def cell_sources(kernel, x_m, result: ParcelStepResult, dt_s: float) -> CellGasSources:
    """Deposit the parcels' products of one step into the cells with ``kernel`` (``coupling.make_kernel``).

    ``x_m`` (n, 3) are the parcel centres [m]; the kernel's rows sum to one, so every cell total sums
    to the parcel totals to round-off. Sources are the totals / (V dt).
    """
    if not dt_s > 0.0:
        raise ConfigError(f"dt_s = {dt_s} s; must be > 0")
    scale = 1.0 / (kernel.grid.cell_volume_m3 * dt_s)
    release = np.moveaxis(kernel.deposit(x_m, np.maximum(result.dm_gas_kg, 0.0)), -1, 0) * scale
    uptake = np.moveaxis(kernel.deposit(x_m, np.maximum(-result.dm_gas_kg, 0.0)), -1, 0) * scale
    species = release - uptake
    return CellGasSources(
        S_species_kg_m3s=species, S_mass_kg_m3s=species.sum(axis=0), S_release_kg_m3s=release,
        S_uptake_kg_m3s=uptake,
        S_energy_W_m3=kernel.deposit(x_m, result.gas_energy_source_J) * scale,
        melt_kg=kernel.deposit(x_m, result.melt_kg.sum(axis=1)),
        melt_enthalpy_J=kernel.deposit(x_m, result.melt_enthalpy_J))


__all__ = ["CLASS_NAMES", "ParcelGas", "ParcelLawSettings", "ParcelStepResult", "ParcelClasses", "parcel_classes",
           "step_parcels", "parcel_enthalpy_J", "constituent_diameter_m", "ParcelFluid", "parcel_transfer",
           "CellGasSources", "cell_sources"]
