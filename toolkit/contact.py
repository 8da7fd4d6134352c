"""DEM contact law: linear spring-dashpot normal force, Coulomb friction, coarse-graining.

Thesis §3.2.2, Eq. 20-26 (contact law), §4.3.3 (the DEM step), §5.3, Eq. 55 (parcels, Sakai
scaling). The overlap is positive in contact and F = K delta + gamma v_normal > 0 is repulsive (the
mapping to the thesis's signs, Eq. 21, and the time stepping: ``docs/notes/contact.md``). The numpy
functions check their arguments and raise ``ConfigError``; the ``_nb`` kernels check nothing.
"""

from typing import NamedTuple

import numpy as np
from numba import njit

from cdmelt.toolkit.errors import ConfigError, SolverDivergedError

RECOMMENDED_STEPS_PER_COLLISION = 15
"""Collision time over DEM step recommended at the start of melting (thesis section 4.3.3).

A melting particle loses mass, and t_coll ~ sqrt(m_12) shrinks with it: at 1 % of the
initial mass (removal at beta = 0.99, the case the thesis sizes this for) 15 steps per
collision become 1.5, at the explicit stability limit of the scheme,
t_coll / dt > sqrt(pi^2 + ln^2 eta) / 2 (omega_0 dt < 2 for leapfrog on a linear
spring, Hairer, Lubich & Wanner, Geometric Numerical Integration, 2006; 1.59 for
eta = 0.6). At the start, 15 steps give a worst-case restitution error of 4.8 % for
eta = 0.6 (table under `MIN_STEPS_PER_COLLISION`)."""

MIN_STEPS_PER_COLLISION = 5
"""Hard floor on collision time over DEM step; below it a scene is refused.

The thesis's wax bed chose the spring so that the initial collision time is at
least 5-10 DEM steps (section 5.2.1); this is the low end. Measured with
`integrate_head_on_collision`, worst case over where in a step the first touch falls
(tests/test_contact.py, `test_restitution_error_table`), the relative error of the
rebound/approach speed ratio is:

    eta                          0.3      0.6      0.8      0.9      1.0
    5 steps per collision        52.4 %   19.9 %   11.5 %   6.54 %   1.64 %
    15 steps per collision       15.2 %   4.82 %   2.78 %   1.46 %   0.06 %

Averaged over the touch phase the error is far smaller: below 0.5 % for eta >= 0.6
at 5 steps, about -12 % for eta = 0.3. The leading term is the dashpot impulse of one
step against the momentum, gamma dt / m_12 = 2 |ln eta| / N for N steps per
collision, so the error halves when the step halves; for N >= 15 the worst case stays
below 2 |ln eta| / N + 1 / N^2 (the last term bounds the second-order spring error,
the eta = 1 column). Below 5 steps the error grows fast: at eta = 0.6 it is 29 % at
4 steps and 51 % at 3."""


class HeadOnCollision(NamedTuple):
    """Outcome of `integrate_head_on_collision`.

    Attributes
    ----------
    restitution : float
        Measured separation speed after contact over approach speed before [-].
    contact_duration_s : float
        Time with positive overlap, both crossings of zero overlap interpolated
        linearly inside their steps [s].
    max_overlap_m : float
        Largest overlap reached at a step [m].
    kinetic_energy_ratio : float
        Kinetic energy of both bodies after contact over before [-] (a wall has none).
    steps_in_contact : int
        Number of steps that ended with positive overlap [-].
    """

    restitution: float
    contact_duration_s: float
    max_overlap_m: float
    kinetic_energy_ratio: float
    steps_in_contact: int


def _require(name, value, ok, allowed):
    """Raise ConfigError naming `name`, the first offending value and `allowed`."""
    arr = np.asarray(value, dtype=float)
    with np.errstate(invalid="ignore"):
        bad = ~ok(arr)
    if np.any(bad):
        raise ConfigError(f"{name} = {arr[bad].flat[0]!r} is outside the allowed range {allowed}")
    return arr


def _positive(name, value):
    return _require(name, value, lambda a: a > 0, "(0, inf)")


def _restitution(value):
    return _require("restitution", value, lambda a: (a > 0) & (a <= 1), "(0, 1]")


# ----------------------------------------------------------------------------- normal law


def reduced_mass_kg(m1_kg, m2_kg):
    """Reduced mass of a contact pair, m_12 = m_1 m_2 / (m_1 + m_2) (thesis Eq. 24).

    Parameters
    ----------
    m1_kg, m2_kg : array_like
        Masses of the two bodies [kg], > 0; either may be ``inf`` for a wall (not both).

    Returns
    -------
    ndarray
        Reduced mass [kg]; the particle's own mass when the other body is a wall.
    """
    m1 = _positive("m1_kg", m1_kg)
    m2 = _positive("m2_kg", m2_kg)
    if np.any(np.isinf(m1) & np.isinf(m2)):
        raise ConfigError("m1_kg = inf and m2_kg = inf: at most one body may be a wall")
    with np.errstate(invalid="ignore"):
        m12 = np.where(np.isinf(m2), m1, np.where(np.isinf(m1), m2, m1 * m2 / (m1 + m2)))
    return m12[()]


def collision_time_s(spring_N_m, reduced_mass_kg, restitution):
    """Duration of a linear spring-dashpot contact (thesis Eq. 25).

    t_coll = sqrt((pi^2 + ln^2 eta) m_12 / K): half a period of the damped oscillator
    m_12 delta'' + gamma delta' + K delta = 0 when gamma is given by Eq. 23.

    Parameters
    ----------
    spring_N_m : array_like
        Normal spring constant K [N/m], > 0.
    reduced_mass_kg : array_like
        Reduced mass m_12 [kg], > 0 (`reduced_mass_kg`).
    restitution : array_like
        Normal restitution coefficient eta [-], in (0, 1].

    Returns
    -------
    ndarray
        Collision time [s].
    """
    k = _positive("spring_N_m", spring_N_m)
    m12 = _positive("reduced_mass_kg", reduced_mass_kg)
    log_eta = np.log(_restitution(restitution))
    return np.sqrt((np.pi**2 + log_eta**2) * m12 / k)[()]


def damping_coefficient_kg_s(reduced_mass_kg, restitution, collision_time_s):
    """Normal dashpot coefficient, gamma = -2 m_12 ln(eta) / t_coll (thesis Eq. 23).

    gamma >= 0, and with Eq. 25 it makes the rebound/approach speed ratio of an
    isolated collision exactly eta. Sign mapping to Eq. 21: docs/notes/contact.md.

    Parameters
    ----------
    reduced_mass_kg : array_like
        Reduced mass m_12 [kg], > 0.
    restitution : array_like
        Normal restitution coefficient eta [-], in (0, 1]; 1 gives gamma = 0.
    collision_time_s : array_like
        Collision time from Eq. 25 [s], > 0 (`collision_time_s`).

    Returns
    -------
    ndarray
        Damping coefficient gamma [kg/s].
    """
    m12 = _positive("reduced_mass_kg", reduced_mass_kg)
    t_coll = _positive("collision_time_s", collision_time_s)
    log_eta = np.log(_restitution(restitution))
    return (-2.0 * m12 * log_eta / t_coll)[()]


def normal_force_N(spring_N_m, overlap_m, gamma_kg_s, v_normal_m_s, clip_tensile=False):
    """Linear spring-dashpot normal contact force, F = K delta + gamma v_n (thesis Eq. 21).

    Parameters
    ----------
    spring_N_m : array_like
        Normal spring constant K [N/m], > 0.
    overlap_m : array_like
        Overlap delta = (r_1 + r_2) - |x_2 - x_1| [m]; > 0 in contact (the negative of
        thesis Eq. 22). No contact, and zero force, where delta <= 0.
    gamma_kg_s : array_like
        Dashpot coefficient [kg/s], >= 0 (`damping_coefficient_kg_s`).
    v_normal_m_s : array_like
        Rate of growth of the overlap, (v_1 - v_2) . e_12 [m/s]; > 0 on approach.
    clip_tensile : bool, optional
        False (default, the thesis's plain law): the force is K delta + gamma v_n for
        the whole overlap. Near the end of a contact the dashpot outweighs the spring
        and F < 0 (attractive); keeping it is what makes the restitution exactly eta
        with Eq. 23 and 25 and the contact last exactly t_coll. True: F = max(F, 0),
        no attraction; the surfaces part when F reaches zero, before the overlap
        closes, and the restitution rises to eta^(1 - (2/pi) atan(|ln eta| / pi))
        (0.632 instead of 0.6, +5.4 %; +32 % at eta = 0.3; derived and checked in the
        tests, cf. Schwager & Poeschel, Granular Matter 9 (2007) 465).

    Returns
    -------
    ndarray
        Normal force magnitude F [N], > 0 repulsive. Force on particle 1 is -F e_12,
        on particle 2 +F e_12, with e_12 the unit vector from 1 to 2.
    """
    k = _positive("spring_N_m", spring_N_m)
    gamma = _require("gamma_kg_s", gamma_kg_s, lambda a: a >= 0, "[0, inf)")
    overlap = np.asarray(overlap_m, dtype=float)
    force = k * overlap + gamma * np.asarray(v_normal_m_s, dtype=float)
    if clip_tensile:
        force = np.maximum(force, 0.0)
    return np.where(overlap > 0, force, 0.0)[()]


# ------------------------------------------------------------------------ tangential law


def coulomb_tangential_force_N(mu_fr, F_normal_N, v_tangential_m_s):
    """Coulomb sliding friction, magnitude mu |F_N| opposite the slip (thesis Eq. 26).

    F_T = -mu_fr |F_N| v_t / |v_t|, and F_T = 0 where the slip is exactly zero. The
    law is discontinuous at zero slip: in a DEM loop a slip that changes sign every
    step makes the force chatter; `tangential_spring_force_N` is the remedy. |F_N| is
    used because the plain normal law turns slightly tensile at the end of contact.

    Parameters
    ----------
    mu_fr : array_like
        Friction coefficient [-], >= 0 (thesis: 0.3, Table 4.2). Broadcast over rows.
    F_normal_N : array_like
        Normal force, shape (...) [N].
    v_tangential_m_s : array_like
        Tangential slip velocity of the contact point, rows of vectors, shape (..., d)
        [m/s].

    Returns
    -------
    ndarray
        Tangential force on the body whose slip is given, shape (..., d) [N].
    """
    mu = _require("mu_fr", mu_fr, lambda a: a >= 0, "[0, inf)")
    v_t = np.asarray(v_tangential_m_s, dtype=float)
    speed = np.linalg.norm(v_t, axis=-1)
    magnitude = mu * np.abs(np.asarray(F_normal_N, dtype=float))
    with np.errstate(invalid="ignore", divide="ignore"):
        scale = np.where(speed > 0, -magnitude / speed, 0.0)
    return scale[..., None] * v_t


def tangential_spring_force_N(kt_N_m, gamma_t_kg_s, xi_history_m, v_tangential_m_s,
                              mu_fr, F_normal_N, dt_s):
    """Tangential spring-dashpot with history and Coulomb cap (Cundall & Strack 1979).

    One step: xi <- xi + v_t dt; trial force F = -k_t xi - gamma_t v_t; where
    |F| > mu |F_N| the force is scaled back to mu |F_N| (sliding) and the history is
    reset to the spring length that gives it, xi = -(F + gamma_t v_t) / k_t, so that a
    reversal of slip unloads elastically from the cap. The optional alternative to
    `coulomb_tangential_force_N`; the thesis itself uses pure Coulomb (Eq. 26).

    The caller keeps xi per contact, resets it to zero when the contact ends, and
    keeps it in the current tangent plane when the contact normal turns.

    Parameters
    ----------
    kt_N_m : array_like
        Tangential spring constant [N/m], > 0.
    gamma_t_kg_s : array_like
        Tangential dashpot coefficient [kg/s], >= 0.
    xi_history_m : array_like
        Accumulated tangential displacement of the contact, shape (..., d) [m].
    v_tangential_m_s : array_like
        Tangential slip velocity, shape (..., d) [m/s].
    mu_fr : array_like
        Friction coefficient [-], >= 0.
    F_normal_N : array_like
        Normal force, shape (...) [N].
    dt_s : float
        DEM step [s], > 0.

    Returns
    -------
    force_N : ndarray
        Tangential force on the body whose slip is given, shape (..., d) [N].
    xi_new_m : ndarray
        Updated history, shape (..., d) [m].
    """
    kt = _positive("kt_N_m", kt_N_m)
    gamma_t = _require("gamma_t_kg_s", gamma_t_kg_s, lambda a: a >= 0, "[0, inf)")
    mu = _require("mu_fr", mu_fr, lambda a: a >= 0, "[0, inf)")
    dt = _positive("dt_s", dt_s)
    v_t = np.asarray(v_tangential_m_s, dtype=float)
    xi = np.asarray(xi_history_m, dtype=float) + v_t * dt
    trial = -np.asarray(kt)[..., None] * xi - np.asarray(gamma_t)[..., None] * v_t
    trial_size = np.linalg.norm(trial, axis=-1)
    cap = mu * np.abs(np.asarray(F_normal_N, dtype=float))
    sliding = trial_size > cap
    with np.errstate(invalid="ignore", divide="ignore"):
        scale = np.where(sliding, cap / trial_size, 1.0)
    force = scale[..., None] * trial
    xi_capped = -(force + np.asarray(gamma_t)[..., None] * v_t) / np.asarray(kt)[..., None]
    return force, np.where(sliding[..., None], xi_capped, xi)


# ------------------------------------------------------------------------------ DEM step


def max_stable_dem_step_s(collision_time_s, steps_per_collision=RECOMMENDED_STEPS_PER_COLLISION):
    """Largest DEM step that resolves a collision with the given number of steps.

    dt = t_coll / N. N defaults to the thesis's recommendation of 15 at the start of
    melting (section 4.3.3, `RECOMMENDED_STEPS_PER_COLLISION`); N below
    `MIN_STEPS_PER_COLLISION` (5) is refused: already at 5 steps one collision's
    restitution can be off by 6.5 % (eta = 0.9) to 52 % (eta = 0.3). The bare
    explicit stability limit is much looser, N > sqrt(pi^2 + ln^2 eta) / 2 (about
    1.6): here "stable" means accurate enough.

    Parameters
    ----------
    collision_time_s : array_like
        Collision time t_coll (Eq. 25) [s], > 0; use the smallest one in the scene.
    steps_per_collision : float, optional
        N [-], >= 5.

    Returns
    -------
    ndarray
        DEM step [s].
    """
    t_coll = _positive("collision_time_s", collision_time_s)
    n = _require("steps_per_collision", steps_per_collision,
                 lambda a: a >= MIN_STEPS_PER_COLLISION, f"[{MIN_STEPS_PER_COLLISION}, inf)")
    return (t_coll / n)[()]


# --------------------------------------------------------------------------- coarse-graining


def parcel_count_from_diameters(d_parcel_m, d_particle_m):
    """Particles per parcel, N_p = (d_pa / d_p)^3, at equal density (thesis Eq. 55).

    N_p need not be whole (thesis section 5.3: Table 5.3 has 4.47 and 4.38).

    Parameters
    ----------
    d_parcel_m : array_like
        Parcel diameter [m], >= d_particle_m.
    d_particle_m : array_like
        Diameter of the particles it represents [m], > 0.

    Returns
    -------
    ndarray
        N_p [-], >= 1.
    """
    d_pa = _positive("d_parcel_m", d_parcel_m)
    d_p = _positive("d_particle_m", d_particle_m)
    ratio = _require("d_parcel_m / d_particle_m", d_pa / d_p, lambda a: a >= 1, "[1, inf)")
    return (ratio**3)[()]


def parcel_diameter_m(d_particle_m, N_p):
    """Parcel diameter holding the volume of N_p particles, d_pa = d_p N_p^(1/3) (Eq. 55).

    Parameters
    ----------
    d_particle_m : array_like
        Particle diameter [m], > 0.
    N_p : array_like
        Particles per parcel [-], >= 1.

    Returns
    -------
    ndarray
        Parcel diameter [m].
    """
    d_p = _positive("d_particle_m", d_particle_m)
    n_p = _require("N_p", N_p, lambda a: a >= 1, "[1, inf)")
    return (d_p * np.cbrt(n_p))[()]


def parcel_contact_force_scale(N_p):
    """Factor on the contact force of a parcel, (d_pa / d_p)^3 = N_p (Sakai; thesis 5.3).

    When two parcels collide all their particles are taken to collide at once, so
    the parcel feels N_p times the particle's contact force (thesis ref. [156],
    Sakai et al.). In the linear law that is K_pa = N_p K and, since gamma is
    proportional to m_12 (Eq. 23) and the parcel mass is N_p m, gamma_pa = N_p gamma
    follows from Eq. 23 itself. Then t_coll (Eq. 25) and the restitution are those of
    the particle collision: eta is not changed by coarse-graining (thesis ref. [153],
    Di Renzo et al.; verified in tests/test_contact.py). The overlap history is the
    particle's too, so relative to the parcel's radius it is N_p^(1/3) times smaller.

    What stays per particle: heat transfer, melting rate and the fluid source terms
    are computed on one constituent particle (its diameter, surface area and mass)
    and multiplied by N_p (thesis section 5.3); computing them on the parcel's
    diameter would cut the surface area per unit mass by N_p^(1/3) and slow melting.

    Parameters
    ----------
    N_p : array_like
        Particles per parcel [-], >= 1.

    Returns
    -------
    ndarray
        Force scale factor [-].
    """
    return np.array(_require("N_p", N_p, lambda a: a >= 1, "[1, inf)"))[()]


# ------------------------------------------------------------------------- numba kernels


@njit(cache=True)
def reduced_mass_nb(m1_kg, m2_kg):
    """Scalar `reduced_mass_kg` (Eq. 24); ``inf`` for either body is a wall."""
    if np.isinf(m2_kg):
        return m1_kg
    if np.isinf(m1_kg):
        return m2_kg
    return m1_kg * m2_kg / (m1_kg + m2_kg)


@njit(cache=True)
def collision_time_nb(spring_N_m, reduced_mass_kg, restitution):
    """Scalar `collision_time_s` (Eq. 25)."""
    log_eta = np.log(restitution)
    return np.sqrt((np.pi**2 + log_eta**2) * reduced_mass_kg / spring_N_m)


@njit(cache=True)
def damping_coefficient_nb(reduced_mass_kg, restitution, collision_time_s):
    """Scalar `damping_coefficient_kg_s` (Eq. 23)."""
    return -2.0 * reduced_mass_kg * np.log(restitution) / collision_time_s


@njit(cache=True)
def normal_force_nb(spring_N_m, overlap_m, gamma_kg_s, v_normal_m_s, clip_tensile):
    """Scalar `normal_force_N` (Eq. 21); same signs, zero where overlap <= 0."""
    if overlap_m <= 0.0:
        return 0.0
    force = spring_N_m * overlap_m + gamma_kg_s * v_normal_m_s
    if clip_tensile and force < 0.0:
        return 0.0
    return force


@njit(cache=True)
def coulomb_tangential_force_nb(mu_fr, F_normal_N, vtx, vty, vtz):
    """Scalar 3D `coulomb_tangential_force_N` (Eq. 26); returns (Fx, Fy, Fz) [N]."""
    speed = np.sqrt(vtx * vtx + vty * vty + vtz * vtz)
    if speed == 0.0:
        return 0.0, 0.0, 0.0
    scale = -mu_fr * abs(F_normal_N) / speed
    return scale * vtx, scale * vty, scale * vtz


@njit(cache=True)
def tangential_spring_force_nb(kt_N_m, gamma_t_kg_s, xix, xiy, xiz, vtx, vty, vtz,
                               mu_fr, F_normal_N, dt_s):
    """Scalar 3D `tangential_spring_force_N`; returns (Fx, Fy, Fz, xix, xiy, xiz)."""
    xix += vtx * dt_s
    xiy += vty * dt_s
    xiz += vtz * dt_s
    fx = -kt_N_m * xix - gamma_t_kg_s * vtx
    fy = -kt_N_m * xiy - gamma_t_kg_s * vty
    fz = -kt_N_m * xiz - gamma_t_kg_s * vtz
    size = np.sqrt(fx * fx + fy * fy + fz * fz)
    cap = mu_fr * abs(F_normal_N)
    if size > cap:
        scale = cap / size
        fx *= scale
        fy *= scale
        fz *= scale
        xix = -(fx + gamma_t_kg_s * vtx) / kt_N_m
        xiy = -(fy + gamma_t_kg_s * vty) / kt_N_m
        xiz = -(fz + gamma_t_kg_s * vtz) / kt_N_m
    return fx, fy, fz, xix, xiy, xiz


# ------------------------------------------------------------------ head-on collision test


@njit(cache=True)
def _head_on_kernel(m1, m2, spring, gamma, v_approach, dt, clip_tensile, gap, max_steps):
    """Velocity Verlet for two bodies on a line; body 2 is a wall when m2 is inf."""
    inv_m1 = 1.0 / m1
    inv_m2 = 0.0 if np.isinf(m2) else 1.0 / m2
    # Centre of mass at rest; for a wall, body 2 stays put.
    v1 = v_approach * inv_m1 / (inv_m1 + inv_m2)
    v2 = -v_approach * inv_m2 / (inv_m1 + inv_m2)
    x1 = 0.0
    x2 = gap  # overlap = x1 - x2, contact normal e_12 = +x
    kinetic_before = 0.5 * m1 * v1 * v1 + (0.5 * m2 * v2 * v2 if inv_m2 > 0.0 else 0.0)
    force = normal_force_nb(spring, x1 - x2, gamma, v1 - v2, clip_tensile)
    t_start = -1.0
    t_end = -1.0
    max_overlap = 0.0
    steps_in_contact = 0
    for n in range(max_steps):
        overlap_old = x1 - x2
        v1_half = v1 - 0.5 * dt * force * inv_m1
        v2_half = v2 + 0.5 * dt * force * inv_m2
        x1 += dt * v1_half
        x2 += dt * v2_half
        overlap = x1 - x2
        force = normal_force_nb(spring, overlap, gamma, v1_half - v2_half, clip_tensile)
        v1 = v1_half - 0.5 * dt * force * inv_m1
        v2 = v2_half + 0.5 * dt * force * inv_m2
        if overlap > 0.0:
            steps_in_contact += 1
            max_overlap = max(max_overlap, overlap)
            if t_start < 0.0:
                t_start = (n + (-overlap_old) / (overlap - overlap_old)) * dt
        elif t_start >= 0.0:
            t_end = (n + overlap_old / (overlap_old - overlap)) * dt
            break
    kinetic_after = 0.5 * m1 * v1 * v1 + (0.5 * m2 * v2 * v2 if inv_m2 > 0.0 else 0.0)
    return ((v2 - v1) / v_approach, t_end - t_start, max_overlap,
            kinetic_after / kinetic_before, steps_in_contact, t_end >= 0.0)


def integrate_head_on_collision(m1_kg, m2_kg, spring_N_m, restitution, v_approach_m_s, dt_s,
                                clip_tensile=False, initial_gap_m=0.0):
    """Integrate one head-on collision of two spheres (or a sphere and a wall).

    The damping coefficient comes from the arguments through Eq. 23-25, while each
    body moves with its own mass, so the reduced mass is tested, not assumed. The
    centre of mass is at rest; body 1 moves towards body 2 (a wall, at rest, when
    m2_kg is inf). Time stepping: velocity Verlet with the dashpot at the half-step
    velocity (docs/notes/contact.md); it stops when the overlap closes again.

    Parameters
    ----------
    m1_kg, m2_kg : float
        Masses [kg], > 0; m2_kg may be ``inf`` (wall).
    spring_N_m : float
        Normal spring constant [N/m], > 0.
    restitution : float
        Restitution coefficient eta the law is set up for [-], in (0, 1].
    v_approach_m_s : float
        Relative approach speed before contact [m/s], > 0.
    dt_s : float
        Time step [s], > 0.
    clip_tensile : bool, optional
        Passed to the normal law (`normal_force_N`).
    initial_gap_m : float, optional
        Gap between the surfaces at t = 0 [m], >= 0. A gap of phi v dt puts the first
        touch a fraction phi into a step; sweeping phi in [0, 1) gives the spread of
        errors a DEM run sees, since real touches fall anywhere in a step.

    Returns
    -------
    HeadOnCollision
        Measured restitution, contact duration, maximum overlap, kinetic energy ratio
        and steps in contact.

    Raises
    ------
    SolverDivergedError
        If the bodies are still in contact after 100 collision times.
    """
    m12 = reduced_mass_kg(m1_kg, m2_kg)
    t_coll = collision_time_s(spring_N_m, m12, restitution)
    gamma = damping_coefficient_kg_s(m12, restitution, t_coll)
    v0 = float(_positive("v_approach_m_s", v_approach_m_s))
    dt = float(_positive("dt_s", dt_s))
    gap = float(_require("initial_gap_m", initial_gap_m, lambda a: a >= 0, "[0, inf)"))
    max_steps = int((gap / v0 + 100.0 * t_coll) / dt) + 2
    *result, ended = _head_on_kernel(float(m1_kg), float(m2_kg), float(spring_N_m), float(gamma),
                                     v0, dt, bool(clip_tensile), gap, max_steps)
    if not ended:
        raise SolverDivergedError(
            f"head-on collision still in contact after {max_steps} steps of dt_s = {dt!r} "
            f"(100 collision times of {float(t_coll)!r} s)")
    return HeadOnCollision(*result)
