"""Contact conduction in the DEM: heat rates through touching particles and particle-wall contacts.

One serial numba loop over the engine's half pair list (``Engine.pair_i``, ``pair_j``; pairs within
the skin, of which those that overlap conduct) and one over the walls, with the Batchelor-O'Brien
conductance of toolkit.contact_conduction on the geometric contact radius of each overlap. Parcels
need no factor: under geometric similarity the law on the parcel's own contact radius is N_p^(1/3)
times the particle contact's (toolkit.contact_conduction). The rates are what a heat step adds to
each particle's enthalpy [W]; this module does not step temperatures.

Example::

    data = conduction_data(k_class_W_mK=[1.05, 0.25])            # class 0 glass, class 1 wax
    Q_W = contact_heat_rates_W(engine, T_K, data)                # (N,), sums to the walls' share
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numba import njit

from cdmelt.toolkit.contact_conduction import (
    contact_conductance_W_K,
    pair_contact_radius_m,
    wall_contact_radius_m,
)
from cdmelt.toolkit.errors import ConfigError

from .walls import wall_contact_nb


class ConductionData(NamedTuple):
    """Conductivities of the contact conduction (plain float64 arrays)."""

    k_class_W_mK: np.ndarray      # (n_classes,), conductivity of each solid class [W/(m K)]
    k_wall_W_mK: np.ndarray       # (1,), wall conductivity [W/(m K)]; <= 0: adiabatic walls
    T_wall_K: np.ndarray          # (W,), temperature of each wall [K]


def conduction_data(k_class_W_mK, k_wall_W_mK=None, T_wall_K=()):
    """Checked :class:`ConductionData`; a class without a positive finite conductivity is refused by index."""
    k = np.asarray(k_class_W_mK, dtype=float).reshape(-1)
    for c, v in enumerate(k):
        if not (math.isfinite(v) and v > 0.0):
            raise ConfigError(f"k_class_W_mK[{c}] = {float(v)!r}: contact conduction needs a conductivity for every class; "
                              "allowed (0, 500] W/(m K)")
    kw = -1.0 if k_wall_W_mK is None else float(k_wall_W_mK)
    if k_wall_W_mK is not None and not (math.isfinite(kw) and kw > 0.0):
        raise ConfigError(f"k_wall_W_mK = {k_wall_W_mK!r}: allowed (0, 500] W/(m K), or none for adiabatic walls")
    return ConductionData(k, np.array([kw]), np.asarray(T_wall_K, dtype=float).reshape(-1))


def conduction_data_from_scene(scene):
    """ConductionData of a scene (class order = scene.solids); ConfigError names a class without conductivity."""
    from cdmelt.toolkit import derived

    ks = []
    for i, s in enumerate(scene.solids):
        k = s.conductivity_W_mK if s.conductivity_W_mK is not None else derived.solid_material(scene, s).conductivity_W_mK
        if k is None:
            raise ConfigError(f"solids[{i}].conductivity_W_mK: contact conduction needs a conductivity for class "
                              f"{s.name!r}; material {s.material!r} has none; allowed (0.0, 500.0] W/(m K)")
        ks.append(k)
    return conduction_data(ks, scene.physics.wall_conductivity_W_mK)


@njit(cache=True)
def pair_conductance_nb(x, radius, cls, k_class, i, j):
    """Batchelor-O'Brien conductance [W/K] of the contact of particles i and j; 0 when they do not overlap."""
    dx = x[j, 0] - x[i, 0]
    dy = x[j, 1] - x[i, 1]
    dz = x[j, 2] - x[i, 2]
    a = pair_contact_radius_m(radius[i], radius[j], math.sqrt(dx * dx + dy * dy + dz * dz))
    return contact_conductance_W_K(a, k_class[cls[i]], k_class[cls[j]])


@njit(cache=True)
def wall_conductance_nb(x, radius, cls, k_class, k_wall, wall_kinds, wall_params, i, w):
    """Conductance [W/K] of particle i's contact with wall w; 0 when it does not overlap it."""
    overlap = wall_contact_nb(wall_kinds[w], wall_params[w], x[i, 0], x[i, 1], x[i, 2], radius[i])[0]
    return contact_conductance_W_K(wall_contact_radius_m(radius[i], overlap), k_class[cls[i]], k_wall)


@njit(cache=True)
def pair_heat_nb(x, radius, cls, T, pair_i, pair_j, k_class, Q):
    """Add to Q [W] the heat each particle receives through its overlapping pair contacts."""
    for p in range(pair_i.shape[0]):
        i, j = pair_i[p], pair_j[p]
        H = pair_conductance_nb(x, radius, cls, k_class, i, j)
        if H <= 0.0:
            continue
        q = H * (T[j] - T[i])
        Q[i] += q
        Q[j] -= q


@njit(cache=True)
def wall_heat_nb(x, radius, cls, T, wall_kinds, wall_params, k_class, k_wall, T_wall, Q):
    """Add to Q [W] the heat each particle receives from the walls it overlaps; returns the walls' total [W]."""
    total = 0.0
    if k_wall <= 0.0:
        return total
    for i in range(x.shape[0]):
        for w in range(wall_kinds.shape[0]):
            H = wall_conductance_nb(x, radius, cls, k_class, k_wall, wall_kinds, wall_params, i, w)
            if H <= 0.0:
                continue
            q = H * (T_wall[w] - T[i])
            Q[i] += q
            total += q
    return total


def contact_heat_rates_W(engine, T_K, data: ConductionData):
    """Heat rate into each particle of an engine through its contacts [W], shape (N,).

    Pairs are the engine's current pair list (valid between rebuilds, as for the forces); walls
    conduct only when ``data`` has a wall conductivity, each at its ``T_wall_K``.
    """
    p = engine.p
    T = np.ascontiguousarray(T_K, dtype=float)
    if T.shape != (len(p),):
        raise ConfigError(f"T_K has shape {T.shape}; expected ({len(p)},), one temperature per particle")
    if int(p.cls.max(initial=-1)) >= data.k_class_W_mK.size:
        raise ConfigError(f"particle class {int(p.cls.max())} has no conductivity: k_class_W_mK has "
                          f"{data.k_class_W_mK.size} entries")
    Q = np.zeros(len(p))
    pair_heat_nb(p.x, p.radius_m, p.cls, T, engine.pair_i, engine.pair_j, data.k_class_W_mK, Q)
    if data.k_wall_W_mK[0] > 0.0 and len(engine.wall_kinds):
        if data.T_wall_K.size != len(engine.wall_kinds):
            raise ConfigError(f"T_wall_K has {data.T_wall_K.size} entries; the engine has {len(engine.wall_kinds)} "
                              "walls")
        wall_heat_nb(p.x, p.radius_m, p.cls, T, engine.wall_kinds, engine.wall_params, data.k_class_W_mK,
                     float(data.k_wall_W_mK[0]), data.T_wall_K, Q)
    return Q


__all__ = ["ConductionData", "conduction_data", "conduction_data_from_scene", "pair_heat_nb", "wall_heat_nb",
           "contact_heat_rates_W"]
