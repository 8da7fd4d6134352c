"""Contact forces: pair constants per class pair, one contact law, race-free loops.

The law is the toolkit's linear spring-dashpot (thesis Eq. 21-25,
`toolkit.contact.normal_force_nb`) with either Coulomb sliding friction (Eq. 26,
the thesis's choice) or the tangential spring with history
(`toolkit.contact.tangential_spring_force_nb`, for parity with other DEM codes).

Damping of a pair is gamma = c_eta sqrt(K m_12) + gamma_abs with
c_eta = 2 |ln eta| / sqrt(pi^2 + ln^2 eta): the first term is Eq. 23 with t_coll
from Eq. 25 evaluated with the pair's current masses (shrinking particles keep
their restitution); the second is an absolute dashpot (LIGGGHTS'
``hooke/stiffness`` with ``absolute_damping on``). A table sets one or the other.

Coarse-graining (thesis §5.3, Sakai): the force between two DEM particles is the
force between their constituents times s = m_12(parcels) / m_12(constituents),
with K, gamma and k_t of the constituents. For two parcels of equal N_p this is
s = N_p, `toolkit.contact.parcel_contact_force_scale`; against a wall s = N_p.
For unequal N_p (a parcel on a plain particle, thesis set-up S2) the same ratio
is the one factor that keeps both the collision time (Eq. 25) and the
restitution of the constituents' collision, and it is symmetric, so Newton's
third law holds; for N_p = 1 it is 1.

Loops. Forces are computed once per pair into per-pair slots (`pair_forces_range`,
each pair writing only its own slot; a pair out of contact writes zeros) and
then gathered per particle in a fixed order (`integrate.finish_range`, each
particle writing only its own force): no races, and the same sums in the same order for
any number of threads, so results are bitwise identical with 1 and 2 threads.
Each kernel works on an index range; a `prange` over chunks spreads the ranges
over the threads, and one thread calls the range kernel directly (no parallel
launch, whose start-up would cost more than a small system's step).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

from cdmelt.toolkit.contact import (coulomb_tangential_force_nb, normal_force_nb,
                             tangential_spring_force_nb)
from cdmelt.toolkit.errors import ConfigError

from .walls import wall_contact_nb

COULOMB = 0
HISTORY = 1
TANGENTIAL_LAWS = {"coulomb": COULOMB, "history": HISTORY}

# columns of the pair table
KN, C_ETA, GAMMA_ABS, KT, GAMMA_T, MU = range(6)


def eta_damping_factor(restitution):
    """c_eta = 2 |ln eta| / sqrt(pi^2 + ln^2 eta), so that gamma = c_eta sqrt(K m_12).

    Eq. 23 with Eq. 25: gamma = -2 m_12 ln eta / t_coll
    = 2 |ln eta| sqrt(K m_12) / sqrt(pi^2 + ln^2 eta).
    """
    eta = float(restitution)
    if not 0.0 < eta <= 1.0:
        raise ConfigError(f"restitution = {eta!r} is outside the allowed range (0, 1]")
    log_eta = math.log(eta)
    return 2.0 * abs(log_eta) / math.sqrt(math.pi**2 + log_eta**2)


class PairTable:
    """Contact constants per pair of classes; the last class index is the wall.

    Parameters
    ----------
    n_classes : int
        Number of solid classes; the wall gets index `n_classes` (`wall`).

    Attributes
    ----------
    table : ndarray, (n_classes + 1, n_classes + 1, 6)
        Columns K_n [N/m], c_eta [-], gamma_abs [kg/s], k_t [N/m], gamma_t [kg/s],
        mu [-]; symmetric. K_n = 0 marks a pair nobody has set (refused at use).
    """

    def __init__(self, n_classes):
        self.n_classes = int(n_classes)
        self.wall = self.n_classes
        self.table = np.zeros((n_classes + 1, n_classes + 1, 6))

    def set(self, a, b, spring_N_m, restitution=None, friction=0.3, gamma_abs_kg_s=0.0,
            kt_N_m=None, gamma_t_kg_s=0.0):
        """Set the constants of the pair (a, b); either index may be `wall`.

        Parameters
        ----------
        spring_N_m : float
            Normal spring K [N/m] of the constituent particles, > 0.
        restitution : float or None
            eta in (0, 1] for the Eq. 23 dashpot; None for a purely absolute dashpot.
        friction : float
            Coulomb coefficient mu [-], >= 0 (thesis: 0.3).
        gamma_abs_kg_s : float
            Absolute normal dashpot [kg/s], >= 0, added to the Eq. 23 one.
        kt_N_m : float or None
            Tangential spring [N/m] for the history law; default 2/7 K (the ratio
            that gives equal normal and tangential periods for solid spheres).
        gamma_t_kg_s : float
            Tangential dashpot [kg/s] for the history law, >= 0.
        """
        if not spring_N_m > 0:
            raise ConfigError(f"spring_N_m = {spring_N_m!r} is outside the allowed range (0, inf)")
        for name, val in (("friction", friction), ("gamma_abs_kg_s", gamma_abs_kg_s),
                          ("gamma_t_kg_s", gamma_t_kg_s)):
            if not val >= 0:
                raise ConfigError(f"{name} = {val!r} is outside the allowed range [0, inf)")
        if a == self.wall and b == self.wall:
            raise ConfigError("a wall-wall contact means nothing")
        c_eta = 0.0 if restitution is None else eta_damping_factor(restitution)
        kt = 2.0 / 7.0 * spring_N_m if kt_N_m is None else float(kt_N_m)
        row = (spring_N_m, c_eta, gamma_abs_kg_s, kt, gamma_t_kg_s, friction)
        self.table[a, b] = row
        self.table[b, a] = row

    def check(self, classes_present):
        """Raise ConfigError if a present class lacks constants with another or the wall."""
        present = sorted(set(int(c) for c in classes_present))
        for a in present:
            for b in present + [self.wall]:
                if self.table[a, b, KN] <= 0:
                    who = "the wall" if b == self.wall else f"class {b}"
                    raise ConfigError(f"no contact constants for class {a} with {who}: set them in the pair table")


def pair_table_from_scene(scene):
    """PairTable of a scene's [[contacts]] (thesis Table 4.2, 5.1); class order = scene.solids."""
    names = [s.name for s in scene.solids]
    table = PairTable(len(names))
    index = {n: i for i, n in enumerate(names)}
    index["wall"] = table.wall
    for c in scene.contacts:
        table.set(index[c.pair[0]], index[c.pair[1]], c.spring_N_m, c.restitution, c.friction)
    return table


@njit(cache=True, inline="always")
def force_scale_nb(m_i, n_i, m_j, n_j):
    """Sakai scale s and parcel reduced mass m_12; m_j = inf is a wall (s = n_i)."""
    if math.isinf(m_j):
        return n_i, m_i
    a = m_i / n_i
    b = m_j / n_j
    m12 = m_i * m_j / (m_i + m_j)
    return m12 * (a + b) / (a * b), m12


@njit(cache=True, inline="always")
def contact_nb(row, s, m12, overlap, n, vr, h, law, clip, dt):
    """Force of one contact on body i, with n = (nx, ny, nz) the unit normal from i to the other body.

    vr = (vrx, vry, vrz) is the velocity of i's contact point relative to the other's [m/s]; h = (hx, hy, hz)
    the tangential history [m] (history law). Returns (Fx, Fy, Fz, cx, cy, cz, hx, hy,
    hz, Fn): the force on i [N], c = n x F_t (torque on i is r_i c, on the other
    body r_j c), the new history and the normal force magnitude.
    """
    nx, ny, nz = n
    vrx, vry, vrz = vr
    hx, hy, hz = h
    k = s * row[KN]
    gamma = s * row[GAMMA_ABS]
    if row[C_ETA] != 0.0:
        gamma += row[C_ETA] * math.sqrt(k * m12)
    vn = vrx * nx + vry * ny + vrz * nz
    fn = normal_force_nb(k, overlap, gamma, vn, clip)
    vtx = vrx - vn * nx
    vty = vry - vn * ny
    vtz = vrz - vn * nz
    if law == HISTORY:
        hn = hx * nx + hy * ny + hz * nz
        ftx, fty, ftz, hx, hy, hz = tangential_spring_force_nb(
            s * row[KT], s * row[GAMMA_T], hx - hn * nx, hy - hn * ny, hz - hn * nz,
            vtx, vty, vtz, row[MU], fn, dt)
    else:
        ftx, fty, ftz = coulomb_tangential_force_nb(row[MU], fn, vtx, vty, vtz)
    cx = ny * ftz - nz * fty
    cy = nz * ftx - nx * ftz
    cz = nx * fty - ny * ftx
    return -fn * nx + ftx, -fn * ny + fty, -fn * nz + ftz, cx, cy, cz, hx, hy, hz, fn


@njit(cache=True)
def pair_forces_range(lo, hi, particles, contacts, settings):
    """Forces of the listed pairs lo..hi-1 into their own slots (`contacts.pair_f`, `contacts.pair_c`);
    returns how many overlap by more than `settings.overlap_limit` times the smaller radius.

    `particles`, `contacts`, `settings`: `kernel_data.ParticleArrays`, `ContactArrays`, `StepSettings`.
    """
    return _pair_pass(lo, hi, particles, contacts, settings, contacts.pair_f, contacts.pair_c, False)


@njit(cache=True)
def pair_forces_scatter(particles, contacts, step, settings):
    """One-thread pass over all pairs in list order that adds each pair's force to
    force[i], subtracts it from force[j] and adds its c to couple[i] and couple[j]
    (force, couple = `step.force`, `step.torque`; start them with `integrate.body_forces_range`).

    Every particle receives its pairs in increasing pair index, the order in which
    the gather of `integrate.finish_range` sums the pair slots, and a pair out of
    contact adds its zeros as the gather does (x + 0.0 turns -0.0 into 0.0), so the
    sums are bitwise those of the slot path without writing and re-reading the
    slots. Returns how many pairs overlap by more than `settings.overlap_limit` of the
    smaller radius.
    """
    return _pair_pass(0, contacts.pair_i.shape[0], particles, contacts, settings, step.force, step.torque, True)


@njit(cache=True)
def _pair_pass(lo, hi, particles, contacts, settings, out_f, out_c, scatter):
    """Pairs lo..hi-1: with `scatter` false, force and c of pair p into out_f[p],
    out_c[p]; with `scatter` true, added to the particles' rows of out_f, out_c."""
    x = particles.x
    v = particles.v
    omega = particles.omega
    radius = particles.radius
    mass = particles.mass
    n_p = particles.n_p
    cls = particles.cls
    pair_i = contacts.pair_i
    pair_j = contacts.pair_j
    hist = contacts.hist
    table = settings.table
    law = settings.law
    rotation = settings.rotation
    clip = settings.clip
    dt = settings.dt
    overlap_limit = settings.overlap_limit
    n_bad = 0
    for p in range(lo, hi):
        i = pair_i[p]
        j = pair_j[p]
        dx = x[j, 0] - x[i, 0]
        dy = x[j, 1] - x[i, 1]
        dz = x[j, 2] - x[i, 2]
        rsum = radius[i] + radius[j]
        d2 = dx * dx + dy * dy + dz * dz
        if d2 >= rsum * rsum:
            if scatter:
                for a in range(3):
                    out_f[i, a] += 0.0
                    out_f[j, a] -= 0.0
                    out_c[i, a] += 0.0
                    out_c[j, a] += 0.0
            else:
                for a in range(3):
                    out_f[p, a] = 0.0
                    out_c[p, a] = 0.0
            hist[p, 0] = 0.0
            hist[p, 1] = 0.0
            hist[p, 2] = 0.0
            continue
        dist = math.sqrt(d2)
        overlap = rsum - dist
        if overlap > overlap_limit * min(radius[i], radius[j]) or dist == 0.0:
            n_bad += 1
        inv = 1.0 / dist if dist > 0.0 else 0.0
        nx = dx * inv
        ny = dy * inv
        nz = dz * inv
        vrx = v[i, 0] - v[j, 0]
        vry = v[i, 1] - v[j, 1]
        vrz = v[i, 2] - v[j, 2]
        if rotation:
            wx = radius[i] * omega[i, 0] + radius[j] * omega[j, 0]
            wy = radius[i] * omega[i, 1] + radius[j] * omega[j, 1]
            wz = radius[i] * omega[i, 2] + radius[j] * omega[j, 2]
            vrx += wy * nz - wz * ny
            vry += wz * nx - wx * nz
            vrz += wx * ny - wy * nx
        s, m12 = force_scale_nb(mass[i], n_p[i], mass[j], n_p[j])
        fx, fy, fz, cx, cy, cz, h0, h1, h2, fn = contact_nb(
            table[cls[i], cls[j]], s, m12, overlap, (nx, ny, nz), (vrx, vry, vrz),
            (hist[p, 0], hist[p, 1], hist[p, 2]), law, clip, dt)
        if scatter:
            out_f[i, 0] += fx
            out_f[i, 1] += fy
            out_f[i, 2] += fz
            out_f[j, 0] -= fx
            out_f[j, 1] -= fy
            out_f[j, 2] -= fz
            out_c[i, 0] += cx
            out_c[i, 1] += cy
            out_c[i, 2] += cz
            out_c[j, 0] += cx
            out_c[j, 1] += cy
            out_c[j, 2] += cz
        else:
            out_f[p, 0] = fx
            out_f[p, 1] = fy
            out_f[p, 2] = fz
            out_c[p, 0] = cx
            out_c[p, 1] = cy
            out_c[p, 2] = cz
        hist[p, 0] = h0
        hist[p, 1] = h1
        hist[p, 2] = h2
    return n_bad


@njit(parallel=True, cache=True)
def pair_forces_parallel(n_chunks, particles, contacts, settings):
    """`pair_forces_range` over all pairs in `n_chunks` chunks spread over the threads."""
    n = contacts.pair_i.shape[0]
    n_bad = 0
    for c in prange(n_chunks):
        n_bad += pair_forces_range(c * n // n_chunks, (c + 1) * n // n_chunks, particles, contacts, settings)
    return n_bad


@njit(cache=True)
def wall_overlaps(x, radius, wall_kinds, wall_params):
    """Overlap of every particle with every wall, (N, W) [m]; <= 0 where apart."""
    out = np.zeros((x.shape[0], wall_kinds.shape[0]))
    for i in range(x.shape[0]):
        for w in range(wall_kinds.shape[0]):
            out[i, w] = wall_contact_nb(wall_kinds[w], wall_params[w], x[i, 0], x[i, 1], x[i, 2], radius[i])[0]
    return out
