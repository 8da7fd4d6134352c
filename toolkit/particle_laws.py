"""Particle laws of the gasifier solids: drying, devolatilization, char reactions, melting (thesis Table 3.1).

A particle state (``STATE_FIELDS``) holds four component masses [kg] (water, volatile matter, char,
ash), its temperature [K], a melting account [J] and its solidus record. :func:`particle_step_nb`
advances it one step with the law its state selects (:func:`select_law_nb`, Fig. 3.2) and returns the
heat taken from the gas and the species exchanged, such that H_new + account_new + melt - H_old -
account_old = heat_from_gas - gas_enthalpy exactly, and C, H, O, N balance. Rates of Table 6.2 with the
units pinned in ``docs/notes/particle_laws.md`` (with the energy ledger and the assumptions). All laws
are numba kernels on floats and small arrays; their data travel in :class:`LawData` and :class:`ParticleClass`.
"""

from __future__ import annotations

import math
import re
from functools import lru_cache
from typing import NamedTuple

import cantera as ct
import numba as nb
import numpy as np

from cdmelt.toolkit import chemistry, materials, melting
from cdmelt.toolkit.errors import ConfigError, ModelRangeError
from cdmelt.toolkit.gasmix import SPECIES
from cdmelt.toolkit.materials import T_REF_K
from cdmelt.toolkit.refdata import materials_table, read_table

COMPONENTS = ("water", "volatile", "char", "ash")
"""Particle components, in the order of the mass arrays."""
WATER, VOLATILE, CHAR, ASH = range(4)

ELEMENTS = ("C", "H", "O", "N")
"""Elements of the balances, in the order of the element arrays."""

H2O, CO2, CO, H2, N2, CH4, C6H6, O2 = (SPECIES.index(s) for s in
                                       ("H2O", "CO2", "CO", "H2", "N2", "CH4", "C6H6", "O2"))

CHAR_REACTIONS = ("char_oxidation", "char_co2_gasification", "char_steam_gasification")
"""Table 6.2 char reactions, in the order of the rate arrays; gas reactants O2, CO2, H2O."""
R_CHAR_O2, R_CHAR_CO2, R_CHAR_H2O = range(len(CHAR_REACTIONS))
"""Index of each char reaction (by its gas reactant) in the rate and conductance arrays."""

GAS_CONSTANT_J_KMOL_K = ct.gas_constant
"""Molar gas constant [J/(kmol K)] (CODATA 2018, as Cantera)."""

LIQUID_WATER_FORMATION_J_KMOL = -285.830e6
"""Standard enthalpy of formation of liquid water [J/kmol] (CODATA key value, Cox, Wagman & Medvedev 1989)."""

WATER_BOILING_POINT_K = 373.124
"""Normal boiling point of water at 101325 Pa [K] (IAPWS-95, Wagner & Pruss 2002); thesis §6.4: "about 373 K"."""

VOLATILE_RESIDUE_FRACTION = 1e-9
"""Numerical cut-off: devolatilization releases the rest of the volatiles at once when
fewer than this fraction of the particle mass would remain (first-order decay never ends)."""

LAW_VAPORIZATION, LAW_DEVOLATILIZATION, LAW_SURFACE_REACTIONS, LAW_INERT_HEATING, LAW_COMBUSTION_MELTING = range(5)
LAWS = {
    "vaporization": LAW_VAPORIZATION,
    "devolatilization": LAW_DEVOLATILIZATION,
    "surface_reactions": LAW_SURFACE_REACTIONS,
    "inert_heating": LAW_INERT_HEATING,
    "combustion_melting": LAW_COMBUSTION_MELTING,
}
"""Particle laws by name (Table 3.1) -> the id :func:`select_law_nb` returns."""

STATE_FIELDS = ("m_water_kg", "m_volatile_kg", "m_char_kg", "m_ash_kg", "T_K", "account_J",
                "d_solidus_m", "m_solidus_kg", "rho_solidus_kg_m3", "cp_solidus_J_kgK")
"""Entries of a particle state vector. The last four are 0 until the particle first reaches
its solidus; then they hold its diameter, mass, density and c_p there (§3.3.2 storage array)."""
N_STATE = len(STATE_FIELDS)
N_MASSES = len(COMPONENTS)
"""The first ``N_MASSES`` state entries are the component masses, slots ``WATER`` ... ``ASH``."""
(STATE_T_K, STATE_ACCOUNT_J, STATE_D_SOLIDUS_M, STATE_M_SOLIDUS_KG, STATE_RHO_SOLIDUS_KG_M3,
 STATE_CP_SOLIDUS_J_KGK) = (STATE_FIELDS.index(f) for f in STATE_FIELDS[N_MASSES:])
"""Slots of the temperature, the melting account and the solidus record in a state vector."""
assert STATE_FIELDS[:N_MASSES] == tuple(f"m_{c}_kg" for c in COMPONENTS)


class LawData(NamedTuple):
    """Data of the particle laws, from ``data/`` and the mechanism (built by :func:`law_data`)."""

    nasa: np.ndarray
    """NASA7 coefficients of the 8 gas species, shape (8, 15), Cantera's NasaPoly2 layout."""
    molar_mass: np.ndarray
    """Molar masses of the gas species [kg/kmol], shape (8,)."""
    cp_coeffs: np.ndarray
    """c_p,c = c0 + c1 T + c2 T^2 [J/(kg K)] per component, shape (4, 3) (Table 6.1)."""
    formation: np.ndarray
    """Formation enthalpy per component at 298.15 K [J/kg], shape (4,)."""
    devol_A_1_s: float
    devol_E_J_mol: float
    devol_char_yield: float
    """Char formed per kg of volatile devolatilized [kg/kg] (Table 6.2 split)."""
    devol_gas_yield: np.ndarray
    """Gas species released per kg of volatile [kg/kg], shape (8,)."""
    carbon_molar_mass: float
    """[kg/kmol]."""


class ParticleClass(NamedTuple):
    """Parameters of one solid class (MSW, coal, slag), built by :func:`particle_class`."""

    component_density_kg_m3: np.ndarray
    """Density of each component, shape (4,); the particle density is volume-weighted (Table 6.1)."""
    char_A: np.ndarray
    """Pre-exponential factors of ``CHAR_REACTIONS`` [kg/(m2 s Pa)], shape (3,)."""
    char_E_J_mol: np.ndarray
    """Activation energies of ``CHAR_REACTIONS`` [J/mol], shape (3,)."""
    melts: bool
    T_solidus_K: float
    T_liquidus_K: float


class MeltStage(NamedTuple):
    """Melt-stage values of one particle, recorded at its solidus, for :func:`combustion_melting_step_nb`."""

    d_solidus_m: float
    """Diameter at the solidus [m] (the reference of Eq. 42)."""
    rho_solidus_kg_m3: float
    """Density at the solidus [kg/m^3], kept through the melt stage."""
    cp_solidus_J_kgK: float
    """Heat capacity at the solidus [J/(kg K)], kept through the melt stage."""
    latent_J_kg: float
    """Latent heat of melting [J/kg] (stated by the caller: Table 6.1 gives none for MSW ash or slag)."""


class GasAtParticle(NamedTuple):
    """The gas a particle sees over a step."""

    h_W_m2K: float
    """Heat-transfer coefficient for the current diameter [W/(m^2 K)]."""
    T_gas_K: float
    """Gas temperature [K]."""
    X: np.ndarray
    """Mole fractions of the gas species, shape (8,)."""
    p_Pa: float
    """Pressure [Pa]."""
    film_kg_m2sPa: np.ndarray
    """Film-diffusion conductances of the char reactions, shape (3,) (``inf``: none)."""


PARTICLE_CLASS_NAMES = ("msw", "coal", "slag")


# --- data -------------------------------------------------------------------------

_FORMULA_TERM = re.compile(r"([A-Z][a-z]?)([0-9.]*)")


def _formula_atoms(formula: str) -> dict[str, float]:
    """Atoms of a formula such as ``C1.088H1.732N0.023O0.361(s)``."""
    core = formula.split("(")[0]
    return {el: float(n) if n else 1.0 for el, n in _FORMULA_TERM.findall(core)}


def _pairs(text: str) -> dict[str, float]:
    return {k: float(v) for k, v in (item.split(":") for item in text.split(";"))}


def _kinetics_rows():
    table = read_table("table_6_2_kinetics.csv")[0]
    return {(r.reaction_id, r.variant): r for r in table.itertuples()}


@lru_cache(maxsize=1)
def volatile_formula() -> dict[str, float]:
    """Atoms per formula unit of the MSW volatile matter, C1.088H1.732N0.023O0.361 (Table 6.2)."""
    row = _kinetics_rows()[("devolatilization", "all")]
    (name,) = _pairs(row.reactants)
    return _formula_atoms(name)


def volatile_molar_mass_kg_kmol() -> float:
    """Molar mass of the volatile formula unit [kg/kmol], with Cantera's atomic weights."""
    g = chemistry.gas()
    return sum(n * g.atomic_weight(el) for el, n in volatile_formula().items())


def devolatilization_split() -> dict[str, float]:
    """Table 6.2 product split, kmol per kmol of volatile, with ``C(s)`` the char."""
    row = _kinetics_rows()[("devolatilization", "all")]
    return _pairs(row.products)


def volatile_formation_enthalpy_J_kg() -> float:
    """Formation enthalpy of the volatile matter [J/kg] that makes devolatilization thermoneutral at 298.15 K.

    The thesis gives no heat of devolatilization (Eq. 35); zero at 298.15 K
    means the volatile's formation enthalpy is that of its products there:
    sum_k nu_k h_k(298.15 K) / M_vol, the char being carbon in its standard
    state (h = 0). Devolatilization at T_p then releases only the difference
    between the sensible heat of the volatile (Table 6.1: c_p = 4.5099 T -
    101.49, large) and that of its products: 0.16 MJ/kg of volatile at
    700 K, 0.27 at 800 K, 0.41 at 900 K (exothermic).
    """
    g = chemistry.gas()
    g.TP = T_REF_K, ct.one_atm
    h = dict(zip(g.species_names, g.partial_molar_enthalpies))
    split = devolatilization_split()
    total = sum(nu * h[s] for s, nu in split.items() if s != "C(s)")
    return total / volatile_molar_mass_kg_kmol()


@lru_cache(maxsize=1)
def law_data() -> LawData:
    """The :class:`LawData` of Table 6.1, Table 6.2 and the mechanism's species."""
    g = chemistry.gas()
    nasa = np.array([g.species(s).thermo.coeffs for s in SPECIES])
    molar_mass = np.array(g.molecular_weights)
    comp = read_table("table_6_1_composition.csv")[0].set_index(["material", "property"])["value"]
    names = {"water": "water", "volatile": "volatile", "char": "fixed_carbon", "ash": "ash"}
    cp = np.array([[comp[(f"msw_component_{names[c]}", f"cp_c{i}")] for i in range(3)] for c in COMPONENTS])
    formation = np.zeros(4)
    formation[WATER] = LIQUID_WATER_FORMATION_J_KMOL / molar_mass[H2O]
    formation[VOLATILE] = volatile_formation_enthalpy_J_kg()
    row = _kinetics_rows()[("devolatilization", "all")]
    split = devolatilization_split()
    M_vol = volatile_molar_mass_kg_kmol()
    M_C = g.atomic_weight("C")
    gas_yield = np.zeros(len(SPECIES))
    for s, nu in split.items():
        if s != "C(s)":
            gas_yield[SPECIES.index(s)] = nu * molar_mass[SPECIES.index(s)] / M_vol
    return LawData(
        nasa=nasa, molar_mass=molar_mass, cp_coeffs=cp, formation=formation,
        devol_A_1_s=float(row.pre_exponential), devol_E_J_mol=float(row.activation_energy),
        devol_char_yield=split["C(s)"] * M_C / M_vol, devol_gas_yield=gas_yield,
        carbon_molar_mass=M_C,
    )


@lru_cache(maxsize=None)
def particle_class(name: str) -> ParticleClass:
    """Parameters of the solid class ``name`` ('msw', 'coal' or 'slag') from Tables 6.1 and 6.2.

    MSW: component densities of Table 6.1, MSW char rates, melts between 1421
    and 1573 K. Coal: pure char of density 800 kg/m3, coal char rates, does
    not melt (§6.3). Slag: pure ash, 2200 kg/m3, melts, no char.
    """
    if name not in PARTICLE_CLASS_NAMES:
        raise ConfigError(f"particle class {name!r} unknown; choose from {PARTICLE_CLASS_NAMES}")
    props = materials_table().set_index(["material", "property"])["value"]
    names = {"water": "water", "volatile": "volatile", "char": "fixed_carbon", "ash": "ash"}
    rho = np.array([props[(f"msw_component_{names[c]}", "density")] for c in COMPONENTS])
    rows = _kinetics_rows()
    if name == "coal":
        rho[CHAR] = props[("coal", "density")]
    if name == "slag":
        rho[ASH] = props[("slag", "density")]
    variant = "coal" if name == "coal" else "msw"
    A = np.array([rows[(r, variant)].pre_exponential for r in CHAR_REACTIONS], dtype=float)
    E = np.array([rows[(r, variant)].activation_energy for r in CHAR_REACTIONS], dtype=float)
    if name == "slag":
        A = np.zeros(3)
    melts = name != "coal"
    T_s = props[(name, "T_solidus")] if melts else math.inf
    T_l = props[(name, "T_liquidus")] if melts else math.inf
    return ParticleClass(rho, A, E, melts, float(T_s), float(T_l))


def new_particle_state(name: str, diameter_m: float, T_K: float, mass_fractions=None) -> np.ndarray:
    """State vector (``STATE_FIELDS``) of a fresh particle of class ``name``.

    Parameters
    ----------
    name : str
        'msw' (as-received composition of Table 6.1 unless ``mass_fractions``
        is given), 'coal' (pure char) or 'slag' (pure ash).
    diameter_m : float
        Diameter [m], > 0.
    T_K : float
        Temperature [K].
    mass_fractions : dict, optional
        Component -> mass fraction (keys of ``COMPONENTS``), summing to 1.
    """
    if not diameter_m > 0.0:
        raise ConfigError(f"particle diameter = {diameter_m} m, must be > 0")
    cls = particle_class(name)
    if mass_fractions is None:
        if name == "msw":
            received = materials.msw_as_received_mass_fractions()
            mass_fractions = {"water": received["water"], "volatile": received["volatile"],
                              "char": received["fixed_carbon"], "ash": received["ash"]}
        else:
            mass_fractions = {"coal": {"char": 1.0}, "slag": {"ash": 1.0}}[name]
    unknown = set(mass_fractions) - set(COMPONENTS)
    if unknown:
        raise ConfigError(f"unknown particle components {sorted(unknown)}; allowed {COMPONENTS}")
    y = np.array([float(mass_fractions.get(c, 0.0)) for c in COMPONENTS])
    if abs(y.sum() - 1.0) > 1e-9 or np.any(y < 0.0):
        raise ConfigError(f"particle mass fractions {mass_fractions} must be >= 0 and sum to 1")
    rho = 1.0 / np.sum(y / cls.component_density_kg_m3)
    state = np.zeros(N_STATE)
    state[:N_MASSES] = y * melting.sphere_mass_kg(rho, diameter_m)
    state[STATE_T_K] = T_K
    return state


def film_conductance_kg_m2sPa(sherwood, diffusivity_m2_s, diameter_m, T_film_K):
    """Film-diffusion conductance of a char reaction [kg/(m2 s Pa)]: k_m M_C / (R T_f).

    With the mass-transfer coefficient k_m = Sh D / d of the gas reactant
    (one carbon per reactant molecule for all three reactions), the reactant
    flux through the film at partial-pressure difference dp is k_m dp/(R T_f);
    in series with the kinetic conductance it gives the char rate
    p / (1/k + 1/D) (resistances in series: Smith, Proc. Combust. Inst. 19
    (1982) 1045; the first-order form of Ansys Fluent's kinetics/diffusion
    surface rate). Stefan flow is neglected.

    Parameters
    ----------
    sherwood : array_like
        Sherwood number [-] (e.g. Ranz-Marshall 2 + 0.6 Re^1/2 Sc^1/3).
    diffusivity_m2_s : array_like
        Diffusivity of the gas reactant in the mixture [m2/s] (e.g. Cantera's
        ``mix_diff_coeffs`` of the gasifier gas).
    diameter_m : array_like
        Particle diameter [m].
    T_film_K : array_like
        Film temperature [K], e.g. the mean of particle and gas.

    Notes
    -----
    Not in the thesis, which states Arrhenius kinetics alone (§6.3). For a
    65 mm coal particle in air the kinetic conductance of Table 6.2 exceeds
    the film conductance (Sh 2-10, Cantera's O2 diffusivity) above about
    800-1000 K, and by 3-17 times at 1400 K; kinetics alone let a burning char
    particle run away (the thesis's model has no radiation either).
    """
    M_C = chemistry.gas().atomic_weight("C")
    k_m = np.asarray(sherwood, dtype=float) * np.asarray(diffusivity_m2_s, dtype=float) / np.asarray(diameter_m)
    return k_m * M_C / (GAS_CONSTANT_J_KMOL_K * np.asarray(T_film_K, dtype=float))


NO_FILM_LIMIT = np.full(3, np.inf)
"""Film conductances meaning 'kinetics alone' (the thesis's char rates)."""


# --- properties (numba scalar and numpy) -----------------------------------------------


@nb.njit(cache=True)
def species_enthalpy_J_kg_nb(data, k, T_K):
    """Absolute enthalpy of gas species k at T [J/kg] from its NASA7 polynomial (as Cantera)."""
    c = data.nasa[k]
    o = 8 if T_K <= c[0] else 1
    h_RT = (c[o] + T_K * (c[o + 1] / 2.0 + T_K * (c[o + 2] / 3.0 + T_K * (c[o + 3] / 4.0
            + T_K * c[o + 4] / 5.0)))) + c[o + 5] / T_K
    return h_RT * GAS_CONSTANT_J_KMOL_K * T_K / data.molar_mass[k]


@nb.njit(cache=True)
def component_cp_J_kgK_nb(data, i, T_K):
    """c_p of component i at T [J/(kg K)] (Table 6.1 polynomial)."""
    c = data.cp_coeffs[i]
    return c[0] + T_K * (c[1] + T_K * c[2])


@nb.njit(cache=True)
def component_enthalpy_J_kg_nb(data, i, T_K):
    """Absolute enthalpy of component i [J/kg]: formation + exact integral of its c_p from 298.15 K."""
    c = data.cp_coeffs[i]
    Tr = T_REF_K
    return (data.formation[i] + c[0] * (T_K - Tr) + c[1] / 2.0 * (T_K * T_K - Tr * Tr)
            + c[2] / 3.0 * (T_K ** 3 - Tr ** 3))


@nb.njit(cache=True)
def particle_enthalpy_J_nb(data, masses, T_K):
    """Absolute enthalpy of a particle below its solidus [J]."""
    H = 0.0
    for i in range(4):
        H += masses[i] * component_enthalpy_J_kg_nb(data, i, T_K)
    return H


@nb.njit(cache=True)
def particle_cp_J_kgK_nb(data, masses, T_K):
    """Mass-weighted heat capacity of a particle [J/(kg K)] (Table 6.1)."""
    m = 0.0
    mcp = 0.0
    for i in range(4):
        m += masses[i]
        mcp += masses[i] * component_cp_J_kgK_nb(data, i, T_K)
    return mcp / m


@nb.njit(cache=True)
def particle_density_kg_m3_nb(masses, component_density_kg_m3):
    """Volume-weighted density of a particle [kg/m3]: m / sum(m_c / rho_c) (Table 6.1)."""
    m = 0.0
    v = 0.0
    for i in range(4):
        m += masses[i]
        v += masses[i] / component_density_kg_m3[i]
    return m / v


@nb.njit(cache=True)
def melting_stage_enthalpy_J_nb(data, masses, T_K, cp_solidus_J_kgK, T_solidus_K):
    """Enthalpy of a particle that has reached its solidus [J]: sum m_c h_c(T_s) + m c_p0 (T - T_s)."""
    H = 0.0
    m = 0.0
    for i in range(4):
        H += masses[i] * component_enthalpy_J_kg_nb(data, i, T_solidus_K)
        m += masses[i]
    return H + m * cp_solidus_J_kgK * (T_K - T_solidus_K)


def component_cp_J_kgK(T_K, data: LawData | None = None):
    """c_p of the four components at T [J/(kg K)], shape (..., 4) (numpy twin of the ``_nb`` kernel)."""
    d = data or law_data()
    T = np.asarray(T_K, dtype=float)[..., None]
    c = d.cp_coeffs
    return c[:, 0] + T * (c[:, 1] + T * c[:, 2])


def component_enthalpy_J_kg(T_K, data: LawData | None = None):
    """Absolute enthalpy of the four components at T [J/kg], shape (..., 4)."""
    d = data or law_data()
    T = np.asarray(T_K, dtype=float)[..., None]
    c, Tr = d.cp_coeffs, T_REF_K
    return d.formation + c[:, 0] * (T - Tr) + c[:, 1] / 2 * (T**2 - Tr**2) + c[:, 2] / 3 * (T**3 - Tr**3)


def particle_enthalpy_J(masses, T_K, data: LawData | None = None):
    """Absolute enthalpy of particles below the solidus [J]; masses shape (..., 4)."""
    return np.sum(np.asarray(masses, dtype=float) * component_enthalpy_J_kg(T_K, data), axis=-1)


def particle_cp_J_kgK(masses, T_K, data: LawData | None = None):
    """Mass-weighted c_p of particles [J/(kg K)]; masses shape (..., 4)."""
    m = np.asarray(masses, dtype=float)
    return np.sum(m * component_cp_J_kgK(T_K, data), axis=-1) / np.sum(m, axis=-1)


def particle_density_kg_m3(masses, component_density_kg_m3):
    """Volume-weighted density of particles [kg/m3]; masses shape (..., 4)."""
    m = np.asarray(masses, dtype=float)
    return np.sum(m, axis=-1) / np.sum(m / np.asarray(component_density_kg_m3), axis=-1)


def component_elements_kmol(masses, data: LawData | None = None):
    """Element amounts (``ELEMENTS``) [kmol] in particle component masses (..., 4) -> (..., 4)."""
    g = chemistry.gas()
    aw = np.array([g.atomic_weight(el) for el in ELEMENTS])
    per_kg = np.zeros((4, len(ELEMENTS)))
    per_kg[WATER] = np.array([0.0, 2.0, 1.0, 0.0]) / g.molecular_weights[H2O]
    formula = volatile_formula()
    atoms = np.array([formula.get(el, 0.0) for el in ELEMENTS])
    per_kg[VOLATILE] = atoms / float(atoms @ aw)
    per_kg[CHAR, 0] = 1.0 / aw[0]
    return np.asarray(masses, dtype=float) @ per_kg


def species_elements_kmol(species_masses_kg):
    """Element amounts (``ELEMENTS``) [kmol] in gas species masses (..., 8) -> (..., 4)."""
    g = chemistry.gas()
    per_kmol = np.array([[g.n_atoms(s, el) for el in ELEMENTS] for s in SPECIES])
    return (np.asarray(species_masses_kg, dtype=float) / g.molecular_weights) @ per_kmol


# --- laws ------------------------------------------------------------------------------


@nb.njit(cache=True)
def _relaxed_temperature_K(mass_kg, cp_J_kgK, hA_W_K, T_K, T_gas_K, source_W, dt_s):
    """Exact solution of m c_p dT/dt = hA (T_g - T) + source over dt (source constant, hA > 0).

    The particle relaxes to T_eq = T_g + source/(hA); a particle whose thermal
    time m c_p/(hA) is far below the step (a burnt-out residue) is at T_eq.
    """
    T_eq = T_gas_K + source_W / hA_W_K
    mcp = mass_kg * cp_J_kgK
    if hA_W_K * dt_s > 700.0 * mcp:
        return T_eq
    return T_eq + (T_K - T_eq) * math.exp(-hA_W_K * dt_s / mcp)


@nb.njit(cache=True)
def _exchange_step_nb(data, masses, T_K, d_masses, dm_gas, rho_c, h_W_m2K, T_gas_K, dt_s, f_h):
    """Apply a mass exchange at T_p, then heat the particle with convection and f_h of the reaction heat.

    The reaction heat Q_r = -(H(new, T) - H(old, T) + sum dm_k h_k(T)) is
    positive when exothermic; the particle takes f_h Q_r over the step, the
    gas (1 - f_h) Q_r. Convection uses the area at the start of the step (as
    :mod:`toolkit.melting`), so a particle that burns down to a small residue
    within the step ends at the bounded T_g + f_h Q_r/(h A dt). The heat from
    the gas is defined by the ledger, so the balance is exact whatever the
    integration error of the temperature.
    """
    if h_W_m2K <= 0.0:
        raise ConfigError("particle law: the heat-transfer coefficient must be > 0 (Nu >= 2)")
    new = masses + d_masses  # callers never take more than a component holds
    gas_enthalpy = 0.0
    for k in range(dm_gas.shape[0]):
        if dm_gas[k] != 0.0:
            gas_enthalpy += dm_gas[k] * species_enthalpy_J_kg_nb(data, k, T_K)
    H_old = particle_enthalpy_J_nb(data, masses, T_K)
    m_new = new.sum()
    if m_new <= 0.0:
        return new, T_K, gas_enthalpy - H_old, gas_enthalpy
    q_reaction = -(particle_enthalpy_J_nb(data, new, T_K) - H_old + gas_enthalpy)
    d = melting.sphere_diameter_m(particle_density_kg_m3_nb(masses, rho_c), masses.sum())
    hA = h_W_m2K * math.pi * d * d
    cp = particle_cp_J_kgK_nb(data, new, T_K)
    T_new = _relaxed_temperature_K(m_new, cp, hA, T_K, T_gas_K, f_h * q_reaction / dt_s, dt_s)
    if not particle_cp_J_kgK_nb(data, new, T_new) > 0.0:
        if T_new > T_K:
            raise ModelRangeError("particle law: the particle was heated past the range where the Table 6.1 c_p "
                                  "polynomials are positive (fixed carbon: up to 3240 K): the temperature its step "
                                  "relaxes to (the gas's, raised by f_h of its reaction heat and any source its "
                                  "caller adds, over h A) lies beyond it; a char particle with kinetic rates alone "
                                  "runs away there (give the film-diffusion conductance)")
        raise ModelRangeError("particle law: the particle was cooled below the range where the Table 6.1 c_p "
                              "polynomials are positive (fixed carbon: down to -189 K): the temperature its step "
                              "relaxes to (the gas's, lowered by any sink its caller adds, over h A) lies below it")
    heat = particle_enthalpy_J_nb(data, new, T_new) - H_old + gas_enthalpy
    return new, T_new, heat, gas_enthalpy


@nb.njit(cache=True)
def inert_heating_step_nb(data, masses, T_K, rho_c, h_W_m2K, T_gas_K, dt_s):
    """Inert heating (Eq. 33) over one step; exact exponential with c_p and area at the start of the step.

    Returns
    -------
    masses (4,), T_K, heat_from_gas_J, dm_gas_kg (8,), gas_enthalpy_J
    """
    dm_gas = np.zeros(data.molar_mass.shape[0])
    new, T_new, heat, gas_enthalpy = _exchange_step_nb(data, masses, T_K, np.zeros(4), dm_gas, rho_c,
                                                       h_W_m2K, T_gas_K, dt_s, 1.0)
    return new, T_new, heat, dm_gas, gas_enthalpy


@nb.njit(cache=True)
def vaporization_step_nb(data, masses, T_K, rho_c, h_W_m2K, T_gas_K, dt_s, T_boil_K):
    """Vaporization (Eq. 34) at the boiling point by heat integration, as isothermal melting (§3.3.1).

    Below T_boil the particle heats inertly; a step that reaches T_boil is
    split at the crossing time of the exponential solution, and the rest of
    the step evaporates water with the heat h A (T_g - T_boil), the area at
    the start of the step, at the latent heat L = h_H2O,gas(T_b) - h_water(T_b)
    of the ledger. The vapour leaves at T_boil. A particle above T_boil first
    spends its excess sensible heat on evaporation. The step ends early
    (heat not taken) when the water runs out. A gas colder than T_boil only
    cools the particle.

    Returns
    -------
    masses (4,), T_K, heat_from_gas_J, dm_gas_kg (8,), gas_enthalpy_J
    """
    m_w = masses[WATER]
    cold_gas = T_gas_K <= T_boil_K and T_K <= T_boil_K
    if m_w <= 0.0 or cold_gas:
        return inert_heating_step_nb(data, masses, T_K, rho_c, h_W_m2K, T_gas_K, dt_s)
    m = masses.sum()
    d = melting.sphere_diameter_m(particle_density_kg_m3_nb(masses, rho_c), m)
    hA = h_W_m2K * math.pi * d * d
    t_heat = 0.0
    if T_K < T_boil_K:
        rate = hA / (m * particle_cp_J_kgK_nb(data, masses, T_K))
        t_heat = melting.time_to_reach_s(T_K, T_boil_K, T_gas_K, rate)
        if t_heat >= dt_s:
            return inert_heating_step_nb(data, masses, T_K, rho_c, h_W_m2K, T_gas_K, dt_s)
    energy = hA * (T_gas_K - T_boil_K) * (dt_s - t_heat)
    if T_K > T_boil_K:
        energy += particle_enthalpy_J_nb(data, masses, T_K) - particle_enthalpy_J_nb(data, masses, T_boil_K)
    h_vapour = species_enthalpy_J_kg_nb(data, H2O, T_boil_K)
    latent = h_vapour - component_enthalpy_J_kg_nb(data, WATER, T_boil_K)
    m_ev = max(energy, 0.0) / latent
    new = masses.copy()
    if m_ev >= m_w:
        m_ev = m_w
        new[WATER] = 0.0
    else:
        new[WATER] = m_w - m_ev
    dm_gas = np.zeros(data.molar_mass.shape[0])
    dm_gas[H2O] = m_ev
    gas_enthalpy = m_ev * h_vapour
    heat = (particle_enthalpy_J_nb(data, new, T_boil_K) - particle_enthalpy_J_nb(data, masses, T_K)
            + gas_enthalpy)
    return new, T_boil_K, heat, dm_gas, gas_enthalpy


@nb.njit(cache=True)
def devolatilization_step_nb(data, masses, T_K, rho_c, h_W_m2K, T_gas_K, dt_s):
    """Devolatilization (Eq. 35) with the single rate and product split of Table 6.2.

    dm_v = m_v (1 - exp(-k dt)), k = A exp(-E/(R T_p)) at the start-of-step
    temperature; the volatile becomes char and gas by the Table 6.2 split,
    which balances C, H, O and N exactly (0.088 C + 0.03 CO2 + 0.065 H2 +
    0.061 H2O + 0.08 C6H6 + 0.24 CO + 0.25 CH4 + 0.0115 N2 per
    C1.088H1.732N0.023O0.361). The particle takes the whole heat of
    devolatilization (Eq. 35 has no f_h).

    Returns
    -------
    masses (4,), T_K, heat_from_gas_J, dm_gas_kg (8,), gas_enthalpy_J
    """
    m_v = masses[VOLATILE]
    if m_v <= 0.0:
        return inert_heating_step_nb(data, masses, T_K, rho_c, h_W_m2K, T_gas_K, dt_s)
    k = data.devol_A_1_s * math.exp(-data.devol_E_J_mol * 1000.0 / (GAS_CONSTANT_J_KMOL_K * T_K))
    dm = -m_v * math.expm1(-k * dt_s)
    if m_v - dm <= VOLATILE_RESIDUE_FRACTION * masses.sum():
        dm = m_v
    d_masses = np.zeros(4)
    d_masses[VOLATILE] = -dm
    d_masses[CHAR] = dm * data.devol_char_yield
    dm_gas = dm * data.devol_gas_yield
    new, T_new, heat, gas_enthalpy = _exchange_step_nb(data, masses, T_K, d_masses, dm_gas, rho_c,
                                                       h_W_m2K, T_gas_K, dt_s, 1.0)
    return new, T_new, heat, dm_gas, gas_enthalpy


@nb.njit(cache=True)
def char_consumption_nb(data, m_char_kg, area_m2, T_K, X, p_Pa, dt_s, char_A, char_E_J_mol, film_kg_m2sPa):
    """Char consumed by C + O2, C + CO2, C + H2O over a step, and the gas exchanged.

    R_j = p_j / (1/k_j + 1/D_j) [kg/(m2 s)] with the kinetic conductance
    k_j = A_j exp(-E_j/(R T_p)) of Table 6.2 and the film conductance D_j
    (``film_kg_m2sPa``; inf: kinetics alone, as the thesis states), p_j = X_j p
    in Pa (negative mole fractions count as 0); times the external area; the
    total is capped at the char present (the three scaled alike).

    Returns
    -------
    char_consumed_kg : float
    dm_gas_kg : ndarray (8,)
        O2, CO2, H2O taken (< 0), CO2, CO, H2 released (> 0).
    """
    reactant = (O2, CO2, H2O)
    burnt = np.zeros(3)
    for j in range(3):
        p_j = max(X[reactant[j]], 0.0) * p_Pa
        k_j = char_A[j] * math.exp(-char_E_J_mol[j] * 1000.0 / (GAS_CONSTANT_J_KMOL_K * T_K))
        rate = 0.0 if k_j <= 0.0 else p_j / (1.0 / k_j + 1.0 / film_kg_m2sPa[j])
        burnt[j] = rate * area_m2 * dt_s
    total = burnt.sum()
    if total > m_char_kg:
        burnt *= m_char_kg / total
        total = m_char_kg
    mw = data.molar_mass
    n = burnt / data.carbon_molar_mass  # kmol of carbon per reaction
    dm_gas = np.zeros(mw.shape[0])
    dm_gas[O2] -= n[R_CHAR_O2] * mw[O2]
    dm_gas[CO2] += n[R_CHAR_O2] * mw[CO2] - n[R_CHAR_CO2] * mw[CO2]
    dm_gas[CO] += 2.0 * n[R_CHAR_CO2] * mw[CO] + n[R_CHAR_H2O] * mw[CO]
    dm_gas[H2O] -= n[R_CHAR_H2O] * mw[H2O]
    dm_gas[H2] += n[R_CHAR_H2O] * mw[H2]
    return total, dm_gas


@nb.njit(cache=True)
def surface_reactions_step_nb(data, masses, T_K, rho_c, h_W_m2K, T_gas_K, X, p_Pa, dt_s,
                              char_A, char_E_J_mol, film_kg_m2sPa, f_h):
    """Char surface reactions (Eq. 36) at the Table 6.2 rates, below the solidus.

    Parameters
    ----------
    X : ndarray (8,)
        Gas mole fractions [-] in ``SPECIES`` order; p_Pa the pressure [Pa].
    char_A, char_E_J_mol : ndarray (3,)
        Rates of ``CHAR_REACTIONS`` for the particle class.
    film_kg_m2sPa : ndarray (3,)
        Film-diffusion conductance of each reaction (:func:`film_conductance_kg_m2sPa`);
        ``inf`` for the thesis's kinetics alone.
    f_h : float
        Fraction of the reaction heat the particle absorbs (Eq. 36; the thesis
        gives no value).

    Returns
    -------
    masses (4,), T_K, heat_from_gas_J, dm_gas_kg (8,), gas_enthalpy_J
    """
    m_c = masses[CHAR]
    if m_c <= 0.0:
        return inert_heating_step_nb(data, masses, T_K, rho_c, h_W_m2K, T_gas_K, dt_s)
    d = melting.sphere_diameter_m(particle_density_kg_m3_nb(masses, rho_c), masses.sum())
    burnt, dm_gas = char_consumption_nb(data, m_c, math.pi * d * d, T_K, X, p_Pa, dt_s, char_A, char_E_J_mol,
                                        film_kg_m2sPa)
    d_masses = np.zeros(4)
    d_masses[CHAR] = -burnt
    new, T_new, heat, gas_enthalpy = _exchange_step_nb(data, masses, T_K, d_masses, dm_gas, rho_c,
                                                       h_W_m2K, T_gas_K, dt_s, f_h)
    return new, T_new, heat, dm_gas, gas_enthalpy


@nb.njit(cache=True)
def combustion_melting_step_nb(data, cls, stage, gas, masses, T_K, account_J, dt_s, f_h, mode):
    """Combustion-melting (Eq. 37, Appendix B) of a particle of class ``cls`` (:class:`ParticleClass`: solidus,
    liquidus, char kinetics) past its solidus, with its :class:`MeltStage` ``stage`` in the gas ``gas``
    (:class:`GasAtParticle`).

    Char > 0 (Appendix B, steps 1-3): the char reacts at T_p as in
    :func:`surface_reactions_step_nb`; the heat of the step, convection plus
    f_h of the reaction heat, is Q = m c_p0 (T_n - T_p) with T_n the
    temperature the particle would reach, and enters the account; "state 1"
    is the mass after combustion at the temperature before it. Char = 0: the
    same without reaction (inert heating). Steps 4-9 are those of
    :func:`toolkit.melting.nonisothermal_step_nb`, called with the gas
    temperature raised by f_h Q_r/(h A) so that its inert heating is exactly
    the combustion step: ``mode`` NONISO_THESIS (test and revert) or
    NONISO_CONSISTENT. c_p and density stay at their solidus values.

    The melt is ash first, then char (docs/notes/particle_laws.md); it leaves at the
    particle temperature carrying h_c(T_s) + c_p0 (T - T_s) + L per kg.

    Returns
    -------
    masses (4,), T_K, account_J, heat_from_gas_J, dm_gas_kg (8,), gas_enthalpy_J,
    melt_ash_kg, melt_char_kg, melt_enthalpy_J
    """
    d_solidus_m, rho_solidus_kg_m3, cp_solidus_J_kgK, latent_J_kg = stage
    h_W_m2K, T_gas_K, X, p_Pa, film_kg_m2sPa = gas
    T_solidus_K, T_liquidus_K, char_A, char_E_J_mol = cls.T_solidus_K, cls.T_liquidus_K, cls.char_A, cls.char_E_J_mol
    if h_W_m2K <= 0.0:
        raise ConfigError("combustion_melting_step_nb: the heat-transfer coefficient must be > 0")
    m = masses.sum()
    H_old = melting_stage_enthalpy_J_nb(data, masses, T_K, cp_solidus_J_kgK, T_solidus_K)
    d = melting.sphere_diameter_m(rho_solidus_kg_m3, m)
    area = math.pi * d * d
    state1 = masses.copy()
    dm_gas = np.zeros(data.molar_mass.shape[0])
    gas_enthalpy = 0.0
    q_reaction = 0.0
    if masses[CHAR] > 0.0:
        burnt, dm_gas = char_consumption_nb(data, masses[CHAR], area, T_K, X, p_Pa, dt_s, char_A,
                                            char_E_J_mol, film_kg_m2sPa)
        state1[CHAR] = masses[CHAR] - burnt
        for k in range(dm_gas.shape[0]):
            if dm_gas[k] != 0.0:
                gas_enthalpy += dm_gas[k] * species_enthalpy_J_kg_nb(data, k, T_K)
        H_1 = melting_stage_enthalpy_J_nb(data, state1, T_K, cp_solidus_J_kgK, T_solidus_K)
        q_reaction = -(H_1 - H_old + gas_enthalpy)
    m1 = state1.sum()
    if m1 <= 0.0:
        return (state1, T_K, 0.0, gas_enthalpy - H_old - account_J, dm_gas, gas_enthalpy,
                0.0, 0.0, 0.0)
    T_eff = T_gas_K + f_h * q_reaction / (dt_s * h_W_m2K * area)
    _, T_new, account_new, _, m_melt, _ = melting.nonisothermal_step_nb(
        m1, T_K, account_J, d_solidus_m, rho_solidus_kg_m3, cp_solidus_J_kgK, latent_J_kg,
        T_solidus_K, T_liquidus_K, h_W_m2K, T_eff, dt_s, mode)
    new = state1.copy()
    melt_ash = min(m_melt, state1[ASH])
    melt_char = min(m_melt - melt_ash, state1[CHAR])
    new[ASH] = state1[ASH] - melt_ash
    new[CHAR] = state1[CHAR] - melt_char
    melt_enthalpy = (melt_ash * component_enthalpy_J_kg_nb(data, ASH, T_solidus_K)
                     + melt_char * component_enthalpy_J_kg_nb(data, CHAR, T_solidus_K)
                     + (melt_ash + melt_char) * (cp_solidus_J_kgK * (T_new - T_solidus_K) + latent_J_kg))
    H_new = melting_stage_enthalpy_J_nb(data, new, T_new, cp_solidus_J_kgK, T_solidus_K)
    heat = H_new + account_new + melt_enthalpy - H_old - account_J + gas_enthalpy
    return new, T_new, account_new, heat, dm_gas, gas_enthalpy, melt_ash, melt_char, melt_enthalpy


# --- the switch (Appendix A.3 dpm_switch) -------------------------------------------


@nb.njit(cache=True)
def select_law_nb(state):
    """Law of a particle state (Fig. 3.2, Appendix A.3 ``dpm_switch``): an id of ``LAWS``."""
    if state[WATER] > 0.0:
        return LAW_VAPORIZATION
    if state[VOLATILE] > 0.0:
        return LAW_DEVOLATILIZATION
    if state[STATE_M_SOLIDUS_KG] > 0.0:
        return LAW_COMBUSTION_MELTING
    if state[CHAR] > 0.0:
        return LAW_SURFACE_REACTIONS
    return LAW_INERT_HEATING


@nb.njit(cache=True)
def particle_diameter_m_nb(cls, state):
    """Diameter of a particle state [m] as the laws take it: the volume-weighted density of its components
    before the solidus, the recorded solidus density after; 0 once it has no mass."""
    m = state[WATER] + state[VOLATILE] + state[CHAR] + state[ASH]
    if m <= 0.0:
        return 0.0
    rho = state[STATE_RHO_SOLIDUS_KG_M3] if state[STATE_M_SOLIDUS_KG] > 0.0 else \
        particle_density_kg_m3_nb(state[:N_MASSES], cls.component_density_kg_m3)
    return melting.sphere_diameter_m(rho, m)


@nb.njit(cache=True)
def particle_state_enthalpy_J_nb(data, cls, state):
    """Enthalpy of a particle state [J], account included (the ledger's H + account)."""
    masses = state[:N_MASSES]
    if state[STATE_M_SOLIDUS_KG] > 0.0:
        return (melting_stage_enthalpy_J_nb(data, masses, state[STATE_T_K], state[STATE_CP_SOLIDUS_J_KGK],
                                            cls.T_solidus_K) + state[STATE_ACCOUNT_J])
    return particle_enthalpy_J_nb(data, masses, state[STATE_T_K]) + state[STATE_ACCOUNT_J]


@nb.njit(cache=True)
def particle_step_nb(data, cls, state, h_W_m2K, T_gas_K, X, p_Pa, dt_s, film_kg_m2sPa, latent_J_kg, f_h, mode,
                     T_boil_K):
    """Advance one particle of class ``cls`` by one step with the law its state selects.

    A melting class that ends a pre-melting step at or above its solidus with
    no water and no volatiles left is set back to T_s, the excess enthalpy put
    in its account, and its solidus diameter, mass, density and c_p recorded
    (§3.3.2, Appendix A.3): it then follows the combustion-melting law.

    Parameters
    ----------
    state : ndarray (``N_STATE``,)
        See ``STATE_FIELDS``; not modified.
    h_W_m2K, T_gas_K, X, p_Pa : float, float, ndarray (8,), float
        Heat-transfer coefficient for the current diameter, gas temperature,
        mole fractions and pressure.
    film_kg_m2sPa : ndarray (3,)
        Film-diffusion conductances of the char reactions (``inf``: none).
    latent_J_kg : float
        Latent heat of melting (Table 6.1 gives none for MSW ash or slag: the
        caller states its value).
    f_h, mode, T_boil_K :
        As in the laws (``mode`` of :mod:`toolkit.melting`).

    Returns
    -------
    state (``N_STATE``,), law, heat_from_gas_J, dm_gas_kg (8,), gas_enthalpy_J,
    melt_ash_kg, melt_char_kg, melt_enthalpy_J, removed
        ``removed`` is True when the particle is gone (no mass) or, past its
        solidus, has lost ``melting.REMOVAL_BETA`` of its solidus mass
        (beta = 1 - m/m0, Appendix B step 8): hand its state to the liquid.
    """
    law = select_law_nb(state)
    masses = state[:N_MASSES].copy()
    T = state[STATE_T_K]
    rho_c = cls.component_density_kg_m3
    new_state = state.copy()
    melt_ash = 0.0
    melt_char = 0.0
    melt_enthalpy = 0.0
    if law == LAW_COMBUSTION_MELTING:
        new, T_new, account, heat, dm_gas, gas_enthalpy, melt_ash, melt_char, melt_enthalpy = \
            combustion_melting_step_nb(data, cls,
                                       MeltStage(state[STATE_D_SOLIDUS_M], state[STATE_RHO_SOLIDUS_KG_M3],
                                                 state[STATE_CP_SOLIDUS_J_KGK], latent_J_kg),
                                       GasAtParticle(h_W_m2K, T_gas_K, X, p_Pa, film_kg_m2sPa),
                                       masses, T, state[STATE_ACCOUNT_J], dt_s, f_h, mode)
        new_state[STATE_ACCOUNT_J] = account
    else:
        if law == LAW_VAPORIZATION:
            new, T_new, heat, dm_gas, gas_enthalpy = vaporization_step_nb(
                data, masses, T, rho_c, h_W_m2K, T_gas_K, dt_s, T_boil_K)
        elif law == LAW_DEVOLATILIZATION:
            new, T_new, heat, dm_gas, gas_enthalpy = devolatilization_step_nb(
                data, masses, T, rho_c, h_W_m2K, T_gas_K, dt_s)
        elif law == LAW_SURFACE_REACTIONS:
            new, T_new, heat, dm_gas, gas_enthalpy = surface_reactions_step_nb(
                data, masses, T, rho_c, h_W_m2K, T_gas_K, X, p_Pa, dt_s, cls.char_A, cls.char_E_J_mol,
                film_kg_m2sPa, f_h)
        else:
            new, T_new, heat, dm_gas, gas_enthalpy = inert_heating_step_nb(
                data, masses, T, rho_c, h_W_m2K, T_gas_K, dt_s)
        m_new = new.sum()
        if (cls.melts and new[WATER] == 0.0 and new[VOLATILE] == 0.0 and T_new >= cls.T_solidus_K
                and m_new > 0.0):
            T_s = cls.T_solidus_K
            new_state[STATE_ACCOUNT_J] = (state[STATE_ACCOUNT_J] + particle_enthalpy_J_nb(data, new, T_new)
                            - particle_enthalpy_J_nb(data, new, T_s))
            T_new = T_s
            rho = particle_density_kg_m3_nb(new, rho_c)
            new_state[STATE_D_SOLIDUS_M] = melting.sphere_diameter_m(rho, m_new)
            new_state[STATE_M_SOLIDUS_KG] = m_new
            new_state[STATE_RHO_SOLIDUS_KG_M3] = rho
            new_state[STATE_CP_SOLIDUS_J_KGK] = particle_cp_J_kgK_nb(data, new, T_s)
    new_state[:N_MASSES] = new
    new_state[STATE_T_K] = T_new
    m = new.sum()
    m_solidus = new_state[STATE_M_SOLIDUS_KG]
    removed = m <= 0.0 or (m_solidus > 0.0 and 1.0 - m / m_solidus >= melting.REMOVAL_BETA)
    return new_state, law, heat, dm_gas, gas_enthalpy, melt_ash, melt_char, melt_enthalpy, removed
