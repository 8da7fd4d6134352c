"""Softening of a melting solid under load: the shrinkage of a layer, its voidage and particle size.

The law is the softening-shrinkage curve of a burden under load, the form in which the cohesive-zone
treatments of blast-furnace models describe ferrous burden (e.g. Dong, Yu, Chew & Zulli, Metall.
Mater. Trans. B 41 (2010) 330, on layered cohesive zones; softening-under-load tests measure the
layer's shrinkage against temperature at a fixed load). A layer shrinks by

    s(T, sigma) = min(s_max theta (sigma / sigma_ref)^m,  s_cap),
    theta = clip((T - T_on) / (T_liquidus - T_on), 0, 1),

linear in temperature between the softening onset T_on and the liquidus (the simplest interpolation
between the two temperatures), a power of the load sigma it carries (m = 1: shrinkage in proportion
to the load, a viscous creep over the heating time; m = 0: none), and capped where the compacted
voidage reaches eps_min (the pores cannot close further). At the solid volume of the layer,

    eps = 1 - (1 - eps0) / (1 - s),      s_cap = 1 - (1 - eps0) / (1 - eps_min),

eps0 the voidage before softening. A melting layer keeps its solid at that voidage: the burden above
descends into what the melt leaves, so the layer's height is H0 (M/M0)(1 - s)
(:func:`packed_height_fraction_nb`) and its solid mass is (1 - eps) rho A H0 (M/M0)(1 - s) = M.
The particles flatten with the layer (affine deformation, an assumption): each becomes an oblate
spheroid of height (1 - s) d at its own volume, whose surface-volume diameter 6 V / S is the Ergun
diameter of the compacted layer (:func:`flattened_diameter_m`).

None of s_max, sigma_ref, m, eps_min or T_on for wax is in the thesis: scenes mark them ASSUMED.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numba as nb

from .errors import ConfigError


class SofteningLaw(NamedTuple):
    """Parameters of the shrinkage law of one solid class (module docstring), SI units."""

    onset_K: float               # softening onset T_on [K]
    liquidus_K: float            # liquidus [K], where theta = 1
    max_shrinkage: float         # s_max at theta = 1 under the reference load [-]
    reference_load_Pa: float     # sigma_ref [Pa]
    load_exponent: float         # m [-]
    min_void_fraction: float     # eps_min of the compacted layer [-]


#: Allowed ranges of the law's parameters, (low, high, open_low, open_high).
RANGES = dict(max_shrinkage=(0.0, 0.9, False, False), reference_load_Pa=(0.0, 1e8, True, False),
              load_exponent=(0.0, 3.0, False, False), min_void_fraction=(0.0, 0.6, True, False))


def check_law(law: SofteningLaw, key: str) -> SofteningLaw:
    """Return ``law`` if its parameters are in range, else raise ConfigError naming ``key``.

    The onset must lie below the liquidus (the law divides by their difference).
    """
    if not law.onset_K < law.liquidus_K:
        raise ConfigError(f"{key}.onset_K = {law.onset_K!r} must be below the liquidus {law.liquidus_K} K; "
                          f"allowed (0, {law.liquidus_K})")
    for name, (lo, hi, open_lo, open_hi) in RANGES.items():
        v = getattr(law, name)
        bad = v < lo or v > hi or (open_lo and v == lo) or (open_hi and v == hi) or not math.isfinite(v)
        if bad:
            left, right = "(" if open_lo else "[", ")" if open_hi else "]"
            raise ConfigError(f"{key}.{name} = {v!r} is out of range; allowed {left}{lo!r}, {hi!r}{right}")
    return law


def law_from_scene(scene, solid_class, key: str) -> SofteningLaw:
    """The checked law of a class with a ``softening`` table; the onset defaults to the solidus."""
    from . import derived

    mat = derived.solid_material(scene, solid_class)
    spec = solid_class.softening
    onset = mat.T_solidus_K if spec.onset_K is None else spec.onset_K
    return check_law(SofteningLaw(onset, mat.T_liquidus_K, spec.max_shrinkage, spec.reference_load_Pa,
                                  spec.load_exponent, spec.min_void_fraction), key)


@nb.njit(cache=True)
def shrinkage_nb(T_K, load_Pa, onset_K, liquidus_K, max_shrinkage, reference_load_Pa, load_exponent):
    """Shrinkage of the layer by the curve alone, s_max theta (sigma/sigma_ref)^m [-] (no cap).

    Example: half-way between onset and liquidus at the reference load, s = s_max / 2.
    """
    theta = min(max((T_K - onset_K) / (liquidus_K - onset_K), 0.0), 1.0)
    if theta <= 0.0:
        return 0.0
    ratio = max(load_Pa, 0.0) / reference_load_Pa
    return max_shrinkage * theta * ratio**load_exponent


@nb.njit(cache=True)
def shrinkage_cap_nb(alpha_solid, min_void_fraction):
    """Largest shrinkage before the compacted voidage reaches eps_min, 1 - alpha_s/(1 - eps_min) (>= 0).

    alpha_s = 1 - eps0 is the solid fraction of the layer before softening.
    """
    return max(1.0 - alpha_solid / (1.0 - min_void_fraction), 0.0)


@nb.njit(cache=True)
def layer_shrinkage_nb(T_K, load_Pa, alpha_solid, onset_K, liquidus_K, max_shrinkage, reference_load_Pa,
                       load_exponent, min_void_fraction):
    """Shrinkage s of a layer at temperature T [K] under the load sigma [Pa] (module docstring) [-]."""
    s = shrinkage_nb(T_K, load_Pa, onset_K, liquidus_K, max_shrinkage, reference_load_Pa, load_exponent)
    return min(s, shrinkage_cap_nb(alpha_solid, min_void_fraction))


@nb.njit(cache=True)
def packed_height_fraction_nb(mass_fraction, shrinkage):
    """Height of a softened, melting layer over its initial height, (M/M0)(1 - s) [-] (module docstring)."""
    return mass_fraction * (1.0 - shrinkage)


@nb.njit(cache=True)
def compacted_void_fraction_nb(alpha_solid, shrinkage):
    """Voidage of a layer of solid fraction alpha_s = 1 - eps0 after shrinking by s, 1 - alpha_s/(1 - s) [-]."""
    return 1.0 - alpha_solid / (1.0 - shrinkage)


@nb.njit(cache=True)
def flattened_diameter_m(d_m, shrinkage):
    """Surface-volume diameter 6 V/S [m] of a sphere of diameter d flattened to height (1 - s) d at its volume.

    The oblate spheroid has semi-axes c = (1 - s) d/2 and a = d / (2 sqrt(1 - s)); its surface is
    2 pi a^2 (1 + (1 - e^2) artanh(e) / e), e^2 = 1 - c^2/a^2. At s = 0 it is d; at s = 0.3, 0.947 d.
    """
    if shrinkage <= 0.0 or d_m <= 0.0:
        return d_m
    a = 0.5 * d_m / math.sqrt(1.0 - shrinkage)
    c = 0.5 * d_m * (1.0 - shrinkage)
    e = math.sqrt(1.0 - (c / a) ** 2)
    if e < 1e-6:
        return d_m
    surface = 2.0 * math.pi * a * a * (1.0 + (1.0 - e * e) * math.atanh(e) / e)
    volume = math.pi * d_m**3 / 6.0
    return 6.0 * volume / surface


__all__ = ["SofteningLaw", "RANGES", "check_law", "law_from_scene", "shrinkage_nb", "shrinkage_cap_nb", "layer_shrinkage_nb",
           "packed_height_fraction_nb", "compacted_void_fraction_nb", "flattened_diameter_m"]
