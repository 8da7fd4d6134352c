"""Time stepping: velocity Verlet, the scheme of `toolkit.contact`.

One step of length dt, with the forces F(x_n, v_{n-1/2}) known from the step before:

    v_{n+1/2} = v_n + dt/2 F_n / m             first half kick
    x_{n+1}   = x_n + dt v_{n+1/2}             drift
    F_{n+1}   = F(x_{n+1}, v_{n+1/2})          forces (dashpot at the half-step velocity)
    v_{n+1}   = v_{n+1/2} + dt/2 F_{n+1} / m   second half kick

and the same for the angular velocity with torque / (2/5 m r^2) when rotation is
on.

Fluid drag F_d = c (u_f - v) (c = `Particles.drag_coef_kg_s` [kg/s], u_f =
`Particles.u_fluid_m_s`, both held over a fluid step) is taken implicitly in
each half kick: with h = dt / (2 m),

    v <- (v + h (F + c u_f)) / (1 + c h),

a backward-Euler half step of the drag. It is stable for any c dt / m (a
particle much lighter than its drag relaxes to u_f + F / c in one kick instead
of overshooting), and its fixed point v = u_f + F / c is the exact terminal
velocity whatever the step. With c = 0 the kick is skipped, so a run without
drag is bitwise the plain Verlet. This is `toolkit.contact.integrate_head_on_collision` for many bodies (and
LAMMPS/LIGGGHTS `nve/sphere`); without dashpot it is symplectic, and for a
constant force (free fall) it is exact.

A step is two passes over memory: the pair forces (`forces.pair_forces_range`,
each pair into its own slot) and `finish_range`, which per particle gathers its
force from its pair slots and walls, gives the second half kick and, unless the
run stops there, the first half kick and drift of the next step. Each pass
writes only what belongs to its own index, so no pass has a race. On one thread
the pair pass adds each pair's force straight to its two particles instead
(`forces.pair_forces_scatter`, then `finish_range` with `summed`): the same sums
in the same order, without writing and re-reading the pair slots.

A scheduled fall of the contact radii (`kernel_data.RadiusRampArrays`, softening) is applied per
particle between the second half kick of one step and the first half kick of the next (`ramp_radius_one`,
in `finish_range`; before a run's first step, `ramp_radii_range`): the forces of a step act at the
radii set before it, and each radius, shrinkage and moment of inertia is written only by its own
particle.
"""

from __future__ import annotations

from numba import njit, prange

from .forces import contact_nb
from .walls import wall_contact_nb

FORCES_ONLY, FINISH, FINISH_AND_DRIFT = range(3)


@njit(cache=True, inline="always")
def _half_kick(i, v, force, drag, u_fluid, h):
    """v_i <- (v_i + h (F_i + c_i u_f,i)) / (1 + c_i h): half kick with implicit drag."""
    c = drag[i]
    if c > 0.0:
        ch = c * h
        s = 1.0 / (1.0 + ch)
        v[i, 0] = (v[i, 0] + h * force[i, 0] + ch * u_fluid[i, 0]) * s
        v[i, 1] = (v[i, 1] + h * force[i, 1] + ch * u_fluid[i, 1]) * s
        v[i, 2] = (v[i, 2] + h * force[i, 2] + ch * u_fluid[i, 2]) * s
    else:
        v[i, 0] += h * force[i, 0]
        v[i, 1] += h * force[i, 1]
        v[i, 2] += h * force[i, 2]


@njit(cache=True, inline="always")
def ramp_radius_one(i, particles, ramp, k):
    """Contact radius of particle i at step k of the ramp (`kernel_data.RadiusRampArrays`): c = c_end at
    the last step, else c_start + (c_end - c_start) k / n; s = max(1 - c, s) (never springs back), radius =
    r_solid (1 - s), moment of inertia 2/5 m radius^2 (as `Particles` derives them)."""
    n = ramp.progress[1]
    c0 = ramp.c_start[i]
    c1 = ramp.c_end[i]
    c = c1 if k == n else c0 + (c1 - c0) * (k / n)
    s = 1.0 - c
    if s < ramp.shrinkage[i]:
        s = ramp.shrinkage[i]
    ramp.shrinkage[i] = s
    r = ramp.radius_solid[i] * (1.0 - s)
    particles.radius[i] = r
    particles.inertia[i] = 0.4 * particles.mass[i] * (r * r)


@njit(cache=True)
def ramp_radii_range(lo, hi, particles, ramp, k):
    """`ramp_radius_one` at ramp step k for particles lo..hi-1."""
    for i in range(lo, hi):
        ramp_radius_one(i, particles, ramp, k)


@njit(cache=True, inline="always")
def _kick_drift_one(i, particles, step, settings):
    """First half kick and drift of particle i; returns 1 if it moves more than
    `settings.speed_limit` radii, else 0; step.disp2[i] = squared displacement since the list build."""
    x = particles.x
    v = particles.v
    omega = particles.omega
    mass = particles.mass
    inertia = particles.inertia
    radius = particles.radius
    drag = particles.drag
    u_fluid = particles.u_fluid
    force = step.force
    torque = step.torque
    x_build = step.x_build
    disp2 = step.disp2
    dt = settings.dt
    rotation = settings.rotation
    speed_limit = settings.speed_limit
    _half_kick(i, v, force, drag, u_fluid, 0.5 * dt / mass[i])
    v0 = v[i, 0]
    v1 = v[i, 1]
    v2 = v[i, 2]
    x[i, 0] += dt * v0
    x[i, 1] += dt * v1
    x[i, 2] += dt * v2
    if rotation:
        hr = 0.5 * dt / inertia[i]
        omega[i, 0] += hr * torque[i, 0]
        omega[i, 1] += hr * torque[i, 1]
        omega[i, 2] += hr * torque[i, 2]
    d0 = x[i, 0] - x_build[i, 0]
    d1 = x[i, 1] - x_build[i, 1]
    d2 = x[i, 2] - x_build[i, 2]
    disp2[i] = d0 * d0 + d1 * d1 + d2 * d2
    return 1 if (v0 * v0 + v1 * v1 + v2 * v2) * dt * dt > (speed_limit * radius[i]) ** 2 else 0


@njit(cache=True)
def kick_drift_range(lo, hi, particles, step, settings):
    """First half kick and drift of particles lo..hi-1; returns how many are too fast.

    `particles`, `step`, `settings`: `kernel_data.ParticleArrays`, `StepArrays`, `StepSettings`.
    """
    n_bad = 0
    for i in range(lo, hi):
        n_bad += _kick_drift_one(i, particles, step, settings)
    return n_bad


@njit(cache=True)
def finish_range(lo, hi, mode, particles, contacts, walls, step, settings, ramp, ramp_step, summed=False):
    """Per particle lo..hi-1: total force and torque (gravity with buoyancy, the fluid
    hook, its pairs summed in list order, its walls; the implicit drag is not part
    of `step.force`); with `mode` >= FINISH the second half kick; with FINISH_AND_DRIFT also the first half
    kick and drift of the next step, preceded, with `ramp_step` > 0, by the contact radius of that step
    of the radius ramp (`ramp_radius_one`). Each particle writes only its own entries.

    `particles`, `contacts`, `walls`, `step`, `settings`, `ramp`: the groups of `kernel_data`.
    With `summed` the body and pair terms are in `step.force` and the pair couples in
    `step.torque` already (`body_forces_range`, `forces.pair_forces_scatter`): the
    gather is skipped and the pair slots are not read.

    Returns (wall overlaps beyond `settings.overlap_limit` radii, particles too fast).
    """
    x = particles.x
    v = particles.v
    omega = particles.omega
    radius = particles.radius
    mass = particles.mass
    inertia = particles.inertia
    n_p = particles.n_p
    rho = particles.rho
    cls = particles.cls
    F_fluid = particles.F_fluid
    rho_fluid = particles.rho_fluid
    drag = particles.drag
    u_fluid = particles.u_fluid
    inc_start = contacts.inc_start
    inc_pair = contacts.inc_pair
    inc_sign = contacts.inc_sign
    pair_f = contacts.pair_f
    pair_c = contacts.pair_c
    wall_kinds = walls.kinds
    wall_params = walls.params
    wall_hist = walls.hist
    force = step.force
    torque = step.torque
    table = settings.table
    wall_class = settings.wall_class
    law = settings.law
    rotation = settings.rotation
    clip = settings.clip
    dt = settings.dt
    overlap_limit = settings.overlap_limit
    gravity = settings.gravity
    wall_bad = 0
    speed_bad = 0
    for i in range(lo, hi):
        # 1. the body terms: the scattered sums (summed), or buoyant weight and the fluid hook
        if summed:
            fx = force[i, 0]
            fy = force[i, 1]
            fz = force[i, 2]
            cx = torque[i, 0]
            cy = torque[i, 1]
            cz = torque[i, 2]
            k_end = 0
        else:
            g_eff = mass[i] * (1.0 - rho_fluid[i] / rho[i])
            fx = g_eff * gravity[0] + F_fluid[i, 0]
            fy = g_eff * gravity[1] + F_fluid[i, 1]
            fz = g_eff * gravity[2] + F_fluid[i, 2]
            cx = 0.0
            cy = 0.0
            cz = 0.0
            k_end = inc_start[i + 1]
        # 2. the particle's pair forces and couples, gathered from their slots in list order
        for k in range(inc_start[i], k_end):
            p = inc_pair[k]
            sign = inc_sign[k]
            fx += sign * pair_f[p, 0]
            fy += sign * pair_f[p, 1]
            fz += sign * pair_f[p, 2]
            cx += pair_c[p, 0]
            cy += pair_c[p, 1]
            cz += pair_c[p, 2]
        # 3. the walls: overlap, the contact point's velocity, the contact law with its tangential history
        r = radius[i]
        for w in range(wall_kinds.shape[0]):
            overlap, nx, ny, nz = wall_contact_nb(wall_kinds[w], wall_params[w], x[i, 0], x[i, 1], x[i, 2], r)
            if overlap <= 0.0:
                wall_hist[i, w, 0] = 0.0
                wall_hist[i, w, 1] = 0.0
                wall_hist[i, w, 2] = 0.0
                continue
            if overlap > overlap_limit * r:
                wall_bad += 1
            vrx = v[i, 0]
            vry = v[i, 1]
            vrz = v[i, 2]
            if rotation:
                vrx += r * (omega[i, 1] * nz - omega[i, 2] * ny)
                vry += r * (omega[i, 2] * nx - omega[i, 0] * nz)
                vrz += r * (omega[i, 0] * ny - omega[i, 1] * nx)
            wfx, wfy, wfz, wcx, wcy, wcz, h0, h1, h2, fn = contact_nb(
                table[cls[i], wall_class], n_p[i], mass[i], overlap, (nx, ny, nz), (vrx, vry, vrz),
                (wall_hist[i, w, 0], wall_hist[i, w, 1], wall_hist[i, w, 2]), law, clip, dt)
            fx += wfx
            fy += wfy
            fz += wfz
            cx += wcx
            cy += wcy
            cz += wcz
            wall_hist[i, w, 0] = h0
            wall_hist[i, w, 1] = h1
            wall_hist[i, w, 2] = h2
        # 4. the torque of the couples at the contact radius; force and torque stored for the next step
        tx = r * cx
        ty = r * cy
        tz = r * cz
        force[i, 0] = fx
        force[i, 1] = fy
        force[i, 2] = fz
        torque[i, 0] = tx
        torque[i, 1] = ty
        torque[i, 2] = tz
        if mode == FORCES_ONLY:
            continue
        # 5. the second half kick (drag implicit), and with FINISH_AND_DRIFT the next step's kick and drift
        _half_kick(i, v, force, drag, u_fluid, 0.5 * dt / mass[i])
        if rotation:
            hr = 0.5 * dt / inertia[i]
            omega[i, 0] += hr * tx
            omega[i, 1] += hr * ty
            omega[i, 2] += hr * tz
        if mode == FINISH_AND_DRIFT:
            if ramp_step > 0:
                ramp_radius_one(i, particles, ramp, ramp_step)
            speed_bad += _kick_drift_one(i, particles, step, settings)
    return wall_bad, speed_bad


@njit(cache=True)
def body_forces_range(lo, hi, particles, step, settings):
    """step.force_i = gravity with buoyancy plus the fluid hook and step.torque_i = 0 for
    particles lo..hi-1: the first terms of the sums of `finish_range`, for
    `forces.pair_forces_scatter` to add the pairs to."""
    mass = particles.mass
    rho = particles.rho
    rho_fluid = particles.rho_fluid
    F_fluid = particles.F_fluid
    gravity = settings.gravity
    force = step.force
    couple = step.torque
    for i in range(lo, hi):
        g_eff = mass[i] * (1.0 - rho_fluid[i] / rho[i])
        force[i, 0] = g_eff * gravity[0] + F_fluid[i, 0]
        force[i, 1] = g_eff * gravity[1] + F_fluid[i, 1]
        force[i, 2] = g_eff * gravity[2] + F_fluid[i, 2]
        couple[i, 0] = 0.0
        couple[i, 1] = 0.0
        couple[i, 2] = 0.0


@njit(parallel=True, cache=True)
def kick_drift_parallel(n_chunks, particles, step, settings):
    """`kick_drift_range` over all particles in chunks spread over the threads."""
    n = particles.x.shape[0]
    n_bad = 0
    for c in prange(n_chunks):
        n_bad += kick_drift_range(c * n // n_chunks, (c + 1) * n // n_chunks, particles, step, settings)
    return n_bad


@njit(parallel=True, cache=True)
def finish_parallel(n_chunks, mode, particles, contacts, walls, step, settings, ramp, ramp_step):
    """`finish_range` over all particles in chunks spread over the threads."""
    n = particles.x.shape[0]
    wall_bad = 0
    speed_bad = 0
    for c in prange(n_chunks):
        w, s = finish_range(c * n // n_chunks, (c + 1) * n // n_chunks, mode, particles, contacts, walls, step,
                            settings, ramp, ramp_step)
        wall_bad += w
        speed_bad += s
    return wall_bad, speed_bad
