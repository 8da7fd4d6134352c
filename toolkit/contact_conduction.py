"""Heat conduction through the contact of two touching spheres, or of a sphere and a wall.

Batchelor & O'Brien (Proc. R. Soc. Lond. A 355 (1977) 313): through a circular contact of radius a
between two bodies of conductivity k, with the fluid around them conducting far less, the heat flow is
H (T_1 - T_2) with H = 2 k a (the constriction resistance 1/(4 k a) of each half-space in series).
Two materials: H = 4 a k_1 k_2 / (k_1 + k_2), which is 2 k a for equal ones; a wall is a half-space
of its own conductivity.

Contact radius from the DEM overlap: the circle where the two spheres intersect,
a^2 = r_1^2 - x^2 with x = (D^2 + r_1^2 - r_2^2) / (2 D), D the distance of the centres; a sphere on a
plane overlapping it by delta: a^2 = 2 r delta - delta^2.

Coarse-grained parcels (thesis §5.3): a parcel of N_p particles has l = N_p^(1/3) times their size. A
contact face of the parcel, l^2 times a particle's cross-section, stands for l^2 columns of particles
in parallel, each l particles deep: l contacts in series. The parcel contact's conductance is therefore
l^2 H_p / l = N_p^(1/3) H_p, H_p that of one particle contact. With the bed geometrically similar (the
parcel overlap l times the particles', so the contact radius a_pa = l a_p), N_p^(1/3) 2 k a_p = 2 k a_pa:
the Batchelor-O'Brien law on the parcel's own contact radius already scales right
(:func:`parcel_conductance_W_K`), and a chain of parcels conducts as the particles it stands for
(tests/test_conduction.py). The particles' own interior resistance (~ 1/(k d)) is left out, as in the
law (contact-limited: a << d). Soft DEM springs overstate the overlap and so a; that correction
(e.g. a (E_sim/E)^(1/5) for Hertzian contacts) is not applied.
"""

from __future__ import annotations

import math

import numba as nb


@nb.njit(cache=True)
def contact_conductance_W_K(a_m, k1_W_mK, k2_W_mK):
    """Batchelor-O'Brien conductance 4 a k_1 k_2/(k_1 + k_2) of a contact of radius a [W/K]; 0 when apart."""
    if a_m <= 0.0:
        return 0.0
    return 4.0 * a_m * k1_W_mK * k2_W_mK / (k1_W_mK + k2_W_mK)


@nb.njit(cache=True)
def pair_contact_radius_m(r1_m, r2_m, distance_m):
    """Radius of the circle where two spheres intersect [m]; 0 when they do not overlap."""
    if distance_m >= r1_m + r2_m or distance_m <= 0.0:
        return 0.0
    x = (distance_m * distance_m + r1_m * r1_m - r2_m * r2_m) / (2.0 * distance_m)
    a2 = r1_m * r1_m - x * x
    return math.sqrt(a2) if a2 > 0.0 else 0.0


@nb.njit(cache=True)
def wall_contact_radius_m(r_m, overlap_m):
    """Radius of the circle where a sphere cuts a plane it overlaps by delta, sqrt(2 r delta - delta^2) [m]."""
    if overlap_m <= 0.0:
        return 0.0
    return math.sqrt(max(2.0 * r_m * overlap_m - overlap_m * overlap_m, 0.0))


def parcel_conductance_W_K(a_parcel_m, k1_W_mK, k2_W_mK, n_p):
    """Conductance of a parcel contact, N_p^(1/3) times that of the particle contact it stands for [W/K].

    The particle contact's radius under geometric similarity is a_parcel / N_p^(1/3) (module
    docstring), so this equals :func:`contact_conductance_W_K` of the parcel's own radius.
    """
    scale = n_p ** (1.0 / 3.0)
    return scale * contact_conductance_W_K(a_parcel_m / scale, k1_W_mK, k2_W_mK)


__all__ = ["contact_conductance_W_K", "pair_contact_radius_m", "wall_contact_radius_m", "parcel_conductance_W_K"]
