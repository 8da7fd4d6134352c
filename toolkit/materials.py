"""Constant material property sets of the thesis (Tables 4.1, 5.1, 5.2, 6.1).

The numbers live once, in ``data/materials.csv`` (with their table of origin);
this module turns them into typed objects. MSW, coal and slag properties are
composition-weighted as Table 6.1 prescribes: density volume-weighted over the
components, heat capacity mass-weighted, with the component c_p polynomials of
Table 6.1 (T in K, c_p in J/(kg K)).
"""

from __future__ import annotations

import csv
import functools
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .errors import ConfigError

#: Reference temperature of all enthalpies [K] (thesis Eq. 4 and 13).
T_REF_K = 298.15


@dataclass(frozen=True)
class SolidMaterial:
    """Properties of a solid that may melt.

    Attributes
    ----------
    name : str
    density_kg_m3 : float
    cp_J_kgK : float
        Heat capacity of the solid, constant (the thesis holds it constant over the
        melting range, §3.3.2).
    conductivity_W_mK : float or None
        Only the resolved particle model and the Biot number need it.
    latent_heat_J_kg : float or None
        None for an inert solid (glass).
    T_solidus_K, T_liquidus_K : float or None
        Equal for an isothermal (pure) material such as ice; None when inert.
    cp_liquid_J_kgK : float or None
        Heat capacity of the melt, used for the enthalpy the melt carries.
    """

    name: str
    density_kg_m3: float
    cp_J_kgK: float
    conductivity_W_mK: float | None = None
    latent_heat_J_kg: float | None = None
    T_solidus_K: float | None = None
    T_liquidus_K: float | None = None
    cp_liquid_J_kgK: float | None = None
    sources: dict = field(default_factory=dict, compare=False, repr=False)

    @property
    def melts(self) -> bool:
        """True when the material has a latent heat and a melting range."""
        return self.latent_heat_J_kg is not None and self.T_solidus_K is not None

    @property
    def isothermal(self) -> bool:
        """True when solidus equals liquidus (a pure substance, thesis §3.3.1)."""
        return self.melts and self.T_liquidus_K == self.T_solidus_K


@dataclass(frozen=True)
class FluidMaterial:
    """A constant fluid property set (thesis tables)."""

    name: str
    density_kg_m3: float
    cp_J_kgK: float
    conductivity_W_mK: float
    viscosity_Pa_s: float
    sources: dict = field(default_factory=dict, compare=False, repr=False)


def _data_file() -> Path:
    from .refdata import data_dir

    return data_dir() / "materials.csv"


@functools.lru_cache(maxsize=1)
def _rows() -> dict[str, dict[str, tuple[float, str]]]:
    table: dict[str, dict[str, tuple[float, str]]] = {}
    with open(_data_file(), newline="") as fh:
        lines = [ln for ln in fh if not ln.startswith("#")]
    for row in csv.DictReader(lines):
        table.setdefault(row["material"], {})[row["property"]] = (float(row["value"]), row["source"])
    return table


def _props(name: str) -> dict[str, tuple[float, str]]:
    rows = _rows()
    if name not in rows:
        raise ConfigError(f"unknown material {name!r}; known: {sorted(rows)}")
    return rows[name]


def properties(name: str) -> dict[str, float]:
    """The values of the property set ``name`` in ``data/materials.csv`` (SI units of its rows), e.g. of a melt
    ('wax_liquid', Table 5.1) that is neither a solid nor a complete constant fluid."""
    return {key: value for key, (value, _source) in _props(name).items()}


_SOLIDS_WITH_LIQUID = {"wax": "wax_liquid"}


def solid(name: str) -> SolidMaterial:
    """The constant solid material ``name`` from ``data/materials.csv``.

    Ice melts isothermally at 273.15 K (its solidus and liquidus are T_melt);
    wax melts between 320.15 K and 347.15 K (Table 5.1); glass is inert.
    MSW, coal and slag depend on composition: use :func:`gasifier_solid`.
    """
    if name in ("msw", "coal", "slag"):
        return gasifier_solid(name, T_K=T_REF_K)
    p = _props(name)

    def get(key):
        return p[key][0] if key in p else None

    T_s, T_l = get("T_solidus"), get("T_liquidus")
    if "T_melt" in p:
        T_s = T_l = get("T_melt")
    cp_liq = None
    if name in _SOLIDS_WITH_LIQUID:
        cp_liq = _props(_SOLIDS_WITH_LIQUID[name])["cp"][0]
    elif name == "ice":
        cp_liq = _props("water_table_4_1")["cp"][0]
    return SolidMaterial(
        name=name,
        density_kg_m3=get("density"),
        cp_J_kgK=get("cp"),
        conductivity_W_mK=get("conductivity"),
        latent_heat_J_kg=get("latent_heat"),
        T_solidus_K=T_s,
        T_liquidus_K=T_l,
        cp_liquid_J_kgK=cp_liq,
        sources={k: v[1] for k, v in p.items()},
    )


def fluid(name: str) -> FluidMaterial:
    """The constant fluid property set ``name`` (``water_table_4_1``, ``air_table_5_1``)."""
    p = _props(name)
    missing = [k for k in ("density", "cp", "conductivity", "viscosity") if k not in p]
    if missing:
        raise ConfigError(f"material {name!r} is not a fluid: it has no {missing}")
    return FluidMaterial(
        name=name,
        density_kg_m3=p["density"][0],
        cp_J_kgK=p["cp"][0],
        conductivity_W_mK=p["conductivity"][0],
        viscosity_Pa_s=p["viscosity"][0],
        sources={k: v[1] for k, v in p.items()},
    )


# --- Table 6.1: composition-weighted MSW, coal and slag ----------------------------


def cp_water_J_kgK(T_K):
    """Moisture heat capacity, constant 4200 J/(kg K) (thesis Table 6.1)."""
    return np.full_like(np.asarray(T_K, dtype=float), 4200.0)


def cp_volatile_J_kgK(T_K):
    """Volatile-matter heat capacity c_p = 4.5099 T - 101.4917 [J/(kg K)], T in K (Table 6.1)."""
    return 4.5099 * np.asarray(T_K, dtype=float) - 101.4917


def cp_fixed_carbon_J_kgK(T_K):
    """Fixed-carbon heat capacity c_p = -6.85e-4 T^2 + 2.09 T + 420 [J/(kg K)] (Table 6.1)."""
    T = np.asarray(T_K, dtype=float)
    return -6.85e-4 * T**2 + 2.09 * T + 420.0


def cp_ash_J_kgK(T_K):
    """Ash (and slag) heat capacity c_p = -1.95e-4 T^2 + 0.644 T + 644 [J/(kg K)] (Table 6.1)."""
    T = np.asarray(T_K, dtype=float)
    return -1.95e-4 * T**2 + 0.644 * T + 644.0


_COMPONENT_CP = {
    "water": cp_water_J_kgK,
    "volatile": cp_volatile_J_kgK,
    "fixed_carbon": cp_fixed_carbon_J_kgK,
    "ash": cp_ash_J_kgK,
}


def msw_as_received_mass_fractions() -> dict[str, float]:
    """MSW component mass fractions as received (Table 6.1).

    Moisture 43.71 % is on the as-received basis; VM 79.89 %, FC 11.72 % and
    ash 8.39 % are on the dry basis, so each dry fraction is scaled by (1 - W).
    """
    p = _props("msw")
    w = p["moisture_mass_fraction"][0]
    dry = {
        "volatile": p["volatile_mass_fraction_dry"][0],
        "fixed_carbon": p["fixed_carbon_mass_fraction_dry"][0],
        "ash": p["ash_mass_fraction_dry"][0],
    }
    out = {"water": w}
    out.update({k: v * (1.0 - w) for k, v in dry.items()})
    return out


def composition_density_kg_m3(mass_fractions: dict[str, float]) -> float:
    """Volume-weighted density of a mixture of Table 6.1 components [kg/m3].

    With mass fractions Y_i and component densities rho_i, the volume fractions are
    (Y_i/rho_i)/sum_j(Y_j/rho_j), so the volume-weighted density is
    1/sum_i(Y_i/rho_i) (Table 6.1: "volume-weighted average from each component").
    """
    _check_fractions(mass_fractions)
    rho = {k: _props(f"msw_component_{k}")["density"][0] for k in mass_fractions}
    return 1.0 / sum(y / rho[k] for k, y in mass_fractions.items() if y > 0)


def composition_cp_J_kgK(mass_fractions: dict[str, float], T_K):
    """Mass-weighted heat capacity of Table 6.1 components at T [J/(kg K)].

    Validity: the Table 6.1 polynomials are given without a range; they are used
    by the thesis from 300 K up to the liquidus 1573 K.
    """
    _check_fractions(mass_fractions)
    return sum(y * _COMPONENT_CP[k](T_K) for k, y in mass_fractions.items())


def _check_fractions(mass_fractions: dict[str, float]) -> None:
    unknown = set(mass_fractions) - set(_COMPONENT_CP)
    if unknown:
        raise ConfigError(f"unknown components {sorted(unknown)}; allowed {sorted(_COMPONENT_CP)}")
    total = sum(mass_fractions.values())
    if abs(total - 1.0) > 1e-9:
        raise ConfigError(f"component mass fractions sum to {total}, must sum to 1")


def gasifier_solid(name: str, T_K: float, mass_fractions: dict[str, float] | None = None) -> SolidMaterial:
    """MSW, coal or slag at temperature T with Table 6.1 composition weighting.

    Coal is pure fixed carbon with its own density 800 kg/m3 and c_p of FC; slag is
    pure ash with density 2200 kg/m3 and c_p of ash; MSW density and c_p are
    weighted over its as-received composition unless ``mass_fractions`` is given
    (e.g. after drying or devolatilization). MSW and slag melt between 1421 K and
    1573 K (§6.3); the thesis gives no latent heat of slag, so none is set here.
    """
    if name == "coal":
        return SolidMaterial("coal", _props("coal")["density"][0], float(cp_fixed_carbon_J_kgK(T_K)))
    if name == "slag":
        p = _props("slag")
        return SolidMaterial(
            "slag", p["density"][0], float(cp_ash_J_kgK(T_K)),
            T_solidus_K=p["T_solidus"][0], T_liquidus_K=p["T_liquidus"][0],
        )
    if name == "msw":
        y = mass_fractions or msw_as_received_mass_fractions()
        p = _props("msw")
        return SolidMaterial(
            "msw", composition_density_kg_m3(y), float(composition_cp_J_kgK(y, T_K)),
            T_solidus_K=p["T_solidus"][0], T_liquidus_K=p["T_liquidus"][0],
        )
    raise ConfigError(f"gasifier solid must be one of 'msw', 'coal', 'slag', got {name!r}")


def wax_liquid_viscosity_Pa_s(T_K):
    """Viscosity of molten wax, mu = 0.001 exp(-4.25 + 1790/T) [Pa s] (thesis Table 5.1).

    Parameters
    ----------
    T_K : array_like
        Melt temperature [K]; the fit is used by the thesis over the melting
        range 320-347 K and up to the air inlet 363 K.
    """
    return 0.001 * np.exp(-4.25 + 1790.0 / np.asarray(T_K, dtype=float))
