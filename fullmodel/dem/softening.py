"""Softening of DEM parcels under the load they carry (the law of `toolkit.softening` in DEM form).

A parcel of a class with a softening law (``[solids.softening]``, ``physics.softening``) shrinks by
the law's s(T, sigma) of toolkit.softening -- the same function the 1D bed takes
(`toolkit.softening.layer_shrinkage_nb`) -- with

- T its temperature (``Particles.T_K``, from the melting laws);
- sigma the load it carries: its share of the layer's vertical stress. By the stress average of a
  granular assembly (Christoffersen et al. 1981), the bulk stress of a region is n sum_c f_c (x) l_c
  over its particles, n their number per volume and l_c the branch vector from a particle's centre to
  its contact c. A parcel's share of the stress along gravity g is then

      sigma_i = alpha_i / V_i  sum_c |F_n,c| (n_c . g/|g|)^2 l_c,

  F_n,c the elastic normal force k s delta of contact c (pairs and walls, the Sakai scale s of
  `forces`; the dashpot's share is the damping of motion, nil in a bed at rest), n_c its normal, l_c
  = r_c - delta/2 (pair) or r_c - delta (wall), V_i the parcel's solid volume and alpha_i the solid
  fraction of the coupling field at it (so that alpha_i / V_i is the parcels' number per volume).
  Averaged over a layer it is the load the 1D bed takes, the weight above per area (checked on the
  wax bed's packing in docs/theory/fullmodel.md); as the layer compacts, alpha rises by 1/(1 - s) and
  l falls by (1 - s), so it keeps the layer's load. Half the sum of the force magnitudes over the
  cross-section, sum |F_n| / (2 pi r^2), is the stress of one parcel pressed onto a floor, not the
  layer's: in a bed it counts the oblique contacts' whole force and the stress inside the solid, about
  three times the overburden. Without gravity the mean stress (trace / 3) is taken.
- the voidage floor: alpha the solid fraction of the coupling field at the parcel (`coupling`); a
  parcel with shrinkage s_old sits in a layer of initial solid fraction alpha (1 - s_old), whose
  cap is that of the law (`toolkit.softening.shrinkage_cap_nb`): no parcel shrinks further once
  the solid around it has compacted to 1 - eps_min.

The shrinkage is irreversible: s = max(s_old, s(T, sigma)); it never springs back when the load or
the temperature falls (`Particles.soften` refuses a smaller s).

Applied as: the parcel keeps its mass and solid volume (the fluid sees the same alpha_s), and its
contact radius becomes r_c = r (1 - s), r the radius of its solid. A parcel between two loaded
contacts then has the law's flattened height (1 - s) d, and a layer whose contact network compresses
along the load without rearranging (friction holds it; the parcels keep their lateral places and
the gaps between them open) has the law's height H0 (1 - s) and solid fraction alpha0 / (1 - s):
the law's uniaxial compaction at fixed cross-section (a settled frictional column of 80 parcels:
tests/test_softening_full.py). A contact radius r (1 - s)^(1/3), the volume of the contact sphere
falling by 1 - s, compacts such a network by only (1 - s)^(1/3); it would match the law only in a
bed that rearranges into the packing fraction it had.

Stability: the contact radius changes between DEM steps, by at most `MAX_RADIUS_STEP` (1e-4) of
itself per step: the change for a fluid step is spread over as many of its first DEM steps as
that needs (at most the steps of one quasi-static window, `Softening.schedule`); what is left waits
for the next fluid step. The engine applies the ramp inside its stepping kernels
(`Engine.ramp_contact_factor`, `integrate.ramp_radius_one`): the radii of a step are set between its
forerunner's second half kick and its own first, the same radii, step by step, as setting them from
Python before each single step. A radius that falls lowers the overlaps by as much: the loads relax by
k dr per step, small against the contacts' equilibrium overlaps delta = F/k (in the wax bed
0.1-1 mm for 9 mm parcels, against 1e-4 r = 0.9 um), so the bed follows the shrinking parcels
quasi-statically. Radii only fall, so the neighbour list stays valid.

Drag: the pairwise (packed-bed) laws take per parcel the flattened diameter the law implies,
`toolkit.softening.flattened_diameter_m` (d_m, s) (`coupling.ParticleExchange`); the
Morsi–Alexander drag of one sphere, the heat exchange and the melting laws keep d_m.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numba import njit

from cdmelt.toolkit import softening as law
from cdmelt.toolkit.errors import ConfigError

from .forces import KN, force_scale_nb
from .walls import wall_contact_nb

#: Largest fall of a contact radius in one DEM step, over the radius [-] (module docstring).
MAX_RADIUS_STEP = 1e-4


class SofteningData(NamedTuple):
    """Softening laws per solid class as plain arrays (index = class); ``softens`` 0 = no law."""

    softens: np.ndarray              # (n_classes,) 1.0 where the class has a law
    onset_K: np.ndarray
    liquidus_K: np.ndarray
    max_shrinkage: np.ndarray
    reference_load_Pa: np.ndarray
    load_exponent: np.ndarray
    min_void_fraction: np.ndarray


def softening_data(laws) -> SofteningData:
    """SofteningData from one `toolkit.softening.SofteningLaw` (checked) or None per class."""
    rows = []
    for k, lw in enumerate(laws):
        if lw is None:
            rows.append((0.0, 0.0, 1.0, 0.0, 1.0, 0.0, 0.5))
        else:
            law.check_law(lw, f"softening law of class {k}")
            rows.append((1.0, lw.onset_K, lw.liquidus_K, lw.max_shrinkage, lw.reference_load_Pa, lw.load_exponent,
                         lw.min_void_fraction))
    if not any(r[0] for r in rows):
        raise ConfigError("softening: no class has a softening law; give [solids.softening] to a melting class")
    return SofteningData(*(np.array(c, dtype=float) for c in zip(*rows)))


def softening_data_from_scene(scene) -> SofteningData:
    """The laws of the scene's classes with a ``softening`` table (toolkit.softening.law_from_scene)."""
    return softening_data([law.law_from_scene(scene, s, f"solids[{i}].softening") if s.softening is not None else None
                           for i, s in enumerate(scene.solids)])


@njit(cache=True)
def vertical_stress_sums_nb(x, radius, mass, n_p, cls, pair_i, pair_j, table, wall_class, wall_kinds, wall_params,
                            g_hat, out):
    """Add to ``out`` [N m] each particle's sum over its overlapping pair and wall contacts of
    |F_n| (n . g_hat)^2 l, F_n = k s delta the elastic normal force of `forces` (no dashpot), l the branch
    length to the contact point; with g_hat = 0 the mean, |F_n| l / 3."""
    mean = g_hat[0] == 0.0 and g_hat[1] == 0.0 and g_hat[2] == 0.0
    for p in range(pair_i.shape[0]):
        i, j = pair_i[p], pair_j[p]
        dx = x[j, 0] - x[i, 0]
        dy = x[j, 1] - x[i, 1]
        dz = x[j, 2] - x[i, 2]
        dist = math.sqrt(dx * dx + dy * dy + dz * dz)
        overlap = radius[i] + radius[j] - dist
        if overlap <= 0.0 or dist == 0.0:
            continue
        s, _ = force_scale_nb(mass[i], n_p[i], mass[j], n_p[j])
        f = s * table[cls[i], cls[j], KN] * overlap
        c = (dx * g_hat[0] + dy * g_hat[1] + dz * g_hat[2]) / dist
        w = 1.0 / 3.0 if mean else c * c
        out[i] += f * w * (radius[i] - 0.5 * overlap)
        out[j] += f * w * (radius[j] - 0.5 * overlap)
    for i in range(x.shape[0]):
        for k in range(wall_kinds.shape[0]):
            overlap, nx, ny, nz = wall_contact_nb(wall_kinds[k], wall_params[k], x[i, 0], x[i, 1], x[i, 2], radius[i])
            if overlap > 0.0:
                c = nx * g_hat[0] + ny * g_hat[1] + nz * g_hat[2]
                w = 1.0 / 3.0 if mean else c * c
                out[i] += n_p[i] * table[cls[i], wall_class, KN] * overlap * w * (radius[i] - overlap)


def parcel_loads_Pa(engine, alpha_solid) -> np.ndarray:
    """The load each particle of ``engine`` carries, alpha / V sum_c |F_n| (n . g/|g|)^2 l [Pa] (module
    docstring); ``alpha_solid`` the solid fraction at each particle [-].

    Pairs are the engine's current list (valid between rebuilds, as for the forces).
    """
    p = engine.p
    g = np.asarray(engine.gravity, float)
    norm = float(np.linalg.norm(g))
    g_hat = g / norm if norm > 0.0 else np.zeros(3)
    sums = np.zeros(len(p))
    vertical_stress_sums_nb(p.x, p.radius_m, p.mass_kg, p.n_p, p.cls, engine.pair_i, engine.pair_j, engine.table.table,
                            engine.table.wall, engine.wall_kinds, engine.wall_params, g_hat, sums)
    return np.asarray(alpha_solid, float) * sums / p.volume_m3


@njit(cache=True)
def target_shrinkage_nb(T_K, load_Pa, alpha_solid, s_old, cls, data, out):
    """Shrinkage each particle's law asks for, max(s_old, s(T, sigma)) capped at the voidage floor of
    a layer of initial solid fraction alpha (1 - s_old) (module docstring), into ``out`` [-]."""
    for i in range(T_K.shape[0]):
        c = cls[i]
        out[i] = s_old[i]
        if data.softens[c] <= 0.0:
            continue
        alpha0 = min(max(alpha_solid[i], 0.0), 1.0) * (1.0 - s_old[i])
        s = law.layer_shrinkage_nb(T_K[i], load_Pa[i], alpha0, data.onset_K[c], data.liquidus_K[c],
                                   data.max_shrinkage[c], data.reference_load_Pa[c], data.load_exponent[c],
                                   data.min_void_fraction[c])
        if s > out[i]:
            out[i] = s


@njit(cache=True)
def flattened_diameters_m(d_m, shrinkage):
    """`toolkit.softening.flattened_diameter_m` per particle [m] (d_m itself where s = 0)."""
    out = np.empty(d_m.shape[0])
    for i in range(d_m.shape[0]):
        out[i] = law.flattened_diameter_m(d_m[i], shrinkage[i])
    return out


class Softening:
    """The softening of an engine's parcels, one fluid step at a time (module docstring).

    ``schedule(engine, alpha_solid, n_available)`` computes the shrinkage the laws ask for at the
    current state (T, the loads of the current contacts, the solid fraction at each parcel) and
    schedules on the engine the fall of the contact radii there, at most `MAX_RADIUS_STEP` of a
    radius per DEM step and over at most ``n_available`` steps (`Engine.ramp_contact_factor`); the
    engine's next steps apply it. Returns the DEM steps the ramp takes. ``ramp`` schedules and runs
    those steps.
    """

    def __init__(self, data: SofteningData, max_radius_step: float = MAX_RADIUS_STEP):
        if not 0.0 < max_radius_step < 1.0:
            raise ConfigError(f"max_radius_step = {max_radius_step!r} is outside the allowed range (0, 1)")
        self.data = data
        self.max_radius_step = float(max_radius_step)

    @classmethod
    def from_scene(cls, scene):
        return cls(softening_data_from_scene(scene))

    def target(self, engine, alpha_solid) -> np.ndarray:
        """Shrinkage the laws ask for at the current state, per particle of ``engine.p`` [-]."""
        p = engine.p
        out = np.empty(len(p))
        alpha = np.ascontiguousarray(alpha_solid, dtype=float)
        target_shrinkage_nb(p.T_K, parcel_loads_Pa(engine, alpha), alpha, p.softening_shrinkage, p.cls, self.data, out)
        return out

    def schedule(self, engine, alpha_solid, n_available: int) -> int:
        """Schedule on ``engine`` the fall of the contact radii to the laws' shrinkage (class docstring);
        returns its DEM steps, 0 where no radius falls."""
        p = engine.p
        if not len(p) or n_available < 1:
            return 0
        s_old = p.softening_shrinkage
        s_new = self.target(engine, alpha_solid)
        c_old = 1.0 - s_old                   # contact radius over the solid's
        c_new = 1.0 - s_new
        fall = float(np.max((c_old - c_new) / c_old))
        if fall <= 0.0:
            return 0
        n = min(int(math.ceil(fall / self.max_radius_step)), int(n_available))
        c_new = np.maximum(c_new, c_old * (1.0 - n * self.max_radius_step))   # what n steps allow
        engine.ramp_contact_factor(c_new, n)
        return n

    def ramp(self, engine, alpha_solid, n_available: int) -> int:
        """`schedule`, then run the engine through the ramp's steps; returns them."""
        n = self.schedule(engine, alpha_solid, n_available)
        if n:
            engine.run(n)
        return n


__all__ = ["MAX_RADIUS_STEP", "SofteningData", "softening_data", "softening_data_from_scene", "parcel_loads_Pa",
           "target_shrinkage_nb", "flattened_diameters_m", "Softening"]
