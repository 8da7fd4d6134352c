"""Quantities derived from a scene: effective materials, fluid state, masses, groups.

Kept apart from :mod:`toolkit.scene` so that parsing and physics stay separate;
models call these instead of re-deriving.
"""

from __future__ import annotations

import dataclasses
import math

from . import materials
from .fluidprops import FluidState, coolprop_state
from .groups import prandtl, reynolds


def solid_material(scene, solid_class) -> materials.SolidMaterial:
    """The material of a solid class with the scene's overrides applied."""
    mat = materials.solid(solid_class.material)
    changes = {}
    if solid_class.latent_heat_J_kg is not None:
        changes["latent_heat_J_kg"] = solid_class.latent_heat_J_kg
    if solid_class.T_solidus_K is not None:
        changes["T_solidus_K"] = solid_class.T_solidus_K
    if solid_class.T_liquidus_K is not None:
        changes["T_liquidus_K"] = solid_class.T_liquidus_K
    return dataclasses.replace(mat, **changes) if changes else mat


def particle_mass_kg(scene, solid_class) -> float:
    """Mass of one constituent particle at its initial diameter [kg]."""
    rho = solid_material(scene, solid_class).density_kg_m3
    return rho * math.pi * solid_class.diameter_m**3 / 6.0


def parcel_factor(solid_class) -> float:
    """N_p of a class: given, or (d_pa/d_p)^3 from a fixed parcel diameter (thesis Eq. 55)."""
    if solid_class.parcel_diameter_m is not None:
        return (solid_class.parcel_diameter_m / solid_class.diameter_m) ** 3
    return solid_class.parcel_factor


def parcel_diameter_m(solid_class) -> float:
    """Parcel diameter d_pa = d_p N_p^(1/3) [m] (thesis Eq. 55)."""
    if solid_class.parcel_diameter_m is not None:
        return solid_class.parcel_diameter_m
    return solid_class.diameter_m * solid_class.parcel_factor ** (1.0 / 3.0)


def fluid_state(scene, T_K: float | None = None) -> FluidState:
    """Fluid properties of the scene at T (default: the scene's fluid temperature)."""
    T = scene.fluid.T_K if T_K is None else T_K
    if scene.fluid.properties == "coolprop":
        return coolprop_state(scene.fluid.coolprop_name, T, scene.fluid.pressure_Pa)
    f = materials.fluid(scene.fluid.material)
    return FluidState(density_kg_m3=f.density_kg_m3, cp_J_kgK=f.cp_J_kgK,
                      conductivity_W_mK=f.conductivity_W_mK, viscosity_Pa_s=f.viscosity_Pa_s, T_K=T)


def particle_reynolds_prandtl(fluid: FluidState, diameter_m: float, slip_m_s: float) -> tuple[float, float]:
    """Particle Reynolds (Eq. 31) and fluid Prandtl numbers."""
    Re = float(reynolds(fluid.density_kg_m3, slip_m_s, diameter_m, fluid.viscosity_Pa_s))
    Pr = float(prandtl(fluid.cp_J_kgK, fluid.viscosity_Pa_s, fluid.conductivity_W_mK))
    return Re, Pr


def feed_region_height_m(scene) -> tuple[float, float]:
    """Heights [z_min, z_max] of a gasifier's feed layer [m]: ``gasifier.feed_region_height_m``, or when unset
    the top ``scene.FEED_LAYER_DEPTH_M`` of the domain (ASSUMED), z up from the bottom at 0."""
    from .errors import ConfigError
    from .scene import FEED_LAYER_DEPTH_M, domain_height_m

    g = scene.gasifier
    if g is None:
        raise ConfigError("a feed region needs a [gasifier] section")
    if g.feed_region_height_m is not None:
        return tuple(float(z) for z in g.feed_region_height_m)
    height = domain_height_m(scene.geometry)
    if height is None:
        raise ConfigError("gasifier.feed_region_height_m is unset and there is no geometry.size_m to place the default "
                          f"(the top {FEED_LAYER_DEPTH_M} m of the domain); give either")
    return max(0.0, height - FEED_LAYER_DEPTH_M), height


def gasifier_gas_mass_fractions(scene, which: str) -> dict[str, float]:
    """Normalised mass fractions of a gasifier gas, ``which`` = 'initial' (``gasifier.initial_gas_fractions``)
    or 'main_tuyere' (``gasifier.main_tuyere_gas_fractions``; unset: O2 at ``main_tuyere_O2_mole_fraction``, the
    rest N2), converted from mole fractions where the basis is 'mole' (``toolkit.composition``)."""
    from . import composition
    from .errors import ConfigError

    g = scene.gasifier
    if g is None:
        raise ConfigError("gasifier gas fractions need a [gasifier] section")
    if which == "initial":
        return composition.mass_fraction_table(g.initial_gas_fractions, g.initial_gas_basis,
                                               "gasifier.initial_gas_fractions")
    if which == "main_tuyere":
        if g.main_tuyere_gas_fractions is None:
            x = g.main_tuyere_O2_mole_fraction
            return composition.mass_fraction_table({"O2": x, "N2": 1.0 - x}, "mole", "gasifier.main_tuyere_O2_mole_fraction")
        return composition.mass_fraction_table(g.main_tuyere_gas_fractions, g.main_tuyere_gas_basis,
                                               "gasifier.main_tuyere_gas_fractions")
    raise ConfigError(f"gasifier gas {which!r} is not known; allowed values: 'initial', 'main_tuyere'")


def tuyere_azimuths_deg(count: int, first_deg: float) -> tuple[float, ...]:
    """Azimuths of ``count`` tuyeres evenly spaced from ``first_deg`` [deg], each in [0, 360), counter-clockwise
    from +x seen from above (``gasifier.main_tuyere_count`` and ``main_tuyere_azimuth_deg``)."""
    return tuple((first_deg + 360.0 * k / count) % 360.0 for k in range(count))
