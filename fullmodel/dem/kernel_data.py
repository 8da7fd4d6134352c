"""The arrays and constants a DEM step reads and writes, grouped for the numba kernels.

Each group is a :class:`typing.NamedTuple` of plain arrays (and, in `StepSettings`, scalars);
numba passes a NamedTuple to an ``njit`` function as one argument, and the arrays in it stay
writable. The fields are views of the arrays of `Particles` and `Engine`, not copies: a kernel
that writes ``particles.v[i, 0]`` writes the particle's velocity. A group is built anew for
each kernel call because a list rebuild replaces the arrays it holds.

Shapes: N particles, P listed pairs, W walls, C classes (the last table index is the wall).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np


class ParticleArrays(NamedTuple):
    """Per-particle state (`Particles`), the particle along the first axis."""

    x: np.ndarray           #: (N, 3) position [m]
    v: np.ndarray           #: (N, 3) velocity [m/s]
    omega: np.ndarray       #: (N, 3) angular velocity [rad/s]
    radius: np.ndarray      #: (N,) contact radius [m]
    mass: np.ndarray        #: (N,) mass of the DEM particle (parcel) [kg]
    inertia: np.ndarray     #: (N,) moment of inertia [kg m2]
    n_p: np.ndarray         #: (N,) constituent particles per parcel [-]
    rho: np.ndarray         #: (N,) solid density [kg/m3]
    cls: np.ndarray         #: (N,) solid class, the row of the pair table
    F_fluid: np.ndarray     #: (N, 3) explicit fluid force other than drag [N]
    rho_fluid: np.ndarray   #: (N,) fluid density for buoyancy [kg/m3]
    drag: np.ndarray        #: (N,) drag coefficient c of F = c (u_fluid - v) [kg/s]
    u_fluid: np.ndarray     #: (N, 3) fluid velocity the drag pulls toward [m/s]


class ContactArrays(NamedTuple):
    """The half pair list, its per-pair slots and the incidence of each particle (`neighbours`)."""

    pair_i: np.ndarray      #: (P,) first particle of each pair
    pair_j: np.ndarray      #: (P,) second particle, > pair_i
    hist: np.ndarray        #: (P, 3) tangential spring history [m] (history law)
    pair_f: np.ndarray      #: (P, 3) force of the pair on pair_i [N] (slot path)
    pair_c: np.ndarray      #: (P, 3) n x F_t of the pair [N] (slot path)
    inc_start: np.ndarray   #: (N + 1,) start of each particle's run in inc_pair
    inc_pair: np.ndarray    #: pairs of each particle in increasing pair index
    inc_sign: np.ndarray    #: +1 where the particle is pair_i, -1 where pair_j


class WallArrays(NamedTuple):
    """Analytic walls (`walls.pack_walls`) and the tangential history of each particle on each."""

    kinds: np.ndarray       #: (W,) wall kind code
    params: np.ndarray      #: (W, k) wall parameters
    hist: np.ndarray        #: (N, W, 3) tangential spring history [m] (history law)


class StepArrays(NamedTuple):
    """Per-particle working arrays of the integrator."""

    force: np.ndarray       #: (N, 3) total force except the implicit drag [N]
    torque: np.ndarray      #: (N, 3) total torque [N m]
    x_build: np.ndarray     #: (N, 3) positions at the last list build [m]
    disp2: np.ndarray       #: (N,) squared displacement since the list build [m2]


class StepSettings(NamedTuple):
    """Contact constants and the constants of the run."""

    table: np.ndarray       #: (C, C, 6) pair table (`forces.PairTable.table`)
    wall_class: int         #: table index of the wall material
    law: int                #: tangential law, `forces.COULOMB` or `forces.HISTORY`
    rotation: bool          #: integrate angular velocity
    clip: bool              #: no attractive normal force
    dt: float               #: time step [s]
    overlap_limit: float    #: largest overlap over the smaller radius [-]
    speed_limit: float      #: largest distance per step in radii [-]
    gravity: np.ndarray     #: (3,) gravitational acceleration [m/s2]
    half_skin2: float       #: (skin / 2)^2: a displacement above it triggers a list rebuild [m2]


class RadiusRampArrays(NamedTuple):
    """A scheduled fall of the contact radii (softening, `Engine.ramp_contact_factor`).

    The contact factor c = contact radius over the solid's radius = 1 - s (s the softening shrinkage)
    moves linearly from ``c_start`` to ``c_end`` over ``progress[1]`` DEM steps, c_k = c_start +
    (c_end - c_start) k / n before the k-th of them, and c_end at the last. Empty arrays and
    progress = (0, 0) when no ramp is scheduled.
    """

    c_start: np.ndarray        #: (N,) contact factor at the ramp's start [-]
    c_end: np.ndarray          #: (N,) contact factor at its end, <= c_start [-]
    radius_solid: np.ndarray   #: (N,) radius of the solid, d_m N_p^(1/3) / 2 [m]
    shrinkage: np.ndarray      #: (N,) softening shrinkage s (`Particles.softening_shrinkage`) [-]
    progress: np.ndarray       #: (2,) int64: ramp steps applied so far, ramp steps in all
