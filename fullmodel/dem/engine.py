"""DEM driver: advance particles in time, keep the neighbour list, watch for divergence.

`Engine.run(n)` advances n steps of velocity Verlet (`integrate`), with forces
from `forces`, the list from `neighbours` rebuilt when a particle has moved half
the skin, particles re-sorted by cell at each rebuild (memory locality; the
persistent `Particles.pid` keeps their identity), and particles leaving the
domain box removed (open faces). Before any state could turn to NaN the run
stops with `SolverDivergedError` naming the step, the pair or particle and the
collision time against the step: an overlap beyond `overlap_limit` of the
smaller radius, or a particle moving more than `speed_limit` radii in a step,
is the sign of a step too long for the spring (thesis §4.3.3, the stability
map in `stability`).

`Engine.ramp_contact_factor(c_end, n)` schedules a fall of the contact radii over the next n
steps (softening, `dem.softening`): the kernels move each radius by its share per step
(`integrate.ramp_radius_one`) while the run goes on in its chunked kernels, across runs and list
rebuilds until the n steps are done.
"""

from __future__ import annotations

import numpy as np
import numba
from numba import njit

from cdmelt.toolkit.contact import RECOMMENDED_STEPS_PER_COLLISION, collision_time_nb
from cdmelt.toolkit.errors import ConfigError, SolverDivergedError

from . import forces as fo
from .forces import pair_forces_parallel, pair_forces_range, pair_forces_scatter
from .integrate import (FINISH, FINISH_AND_DRIFT, FORCES_ONLY, body_forces_range, finish_parallel, finish_range,
                        kick_drift_parallel, kick_drift_range, ramp_radii_range)
from .kernel_data import ContactArrays, ParticleArrays, RadiusRampArrays, StepArrays, StepSettings, WallArrays
from .neighbours import build_incidence, build_pairs, carry_history, cell_grid, cell_sort, max_cutoff
from .walls import pack_walls, walls_from_geometry

DONE, REBUILD, OVERLAP, WALL_OVERLAP, SPEED = range(5)


@njit(cache=True)
def _pair_forces(n_chunks, particles, contacts, settings):
    if n_chunks > 1:
        return pair_forces_parallel(n_chunks, particles, contacts, settings)
    return pair_forces_range(0, contacts.pair_i.shape[0], particles, contacts, settings)


@njit(cache=True)
def _finish(n_chunks, mode, particles, contacts, walls, step, settings, ramp, ramp_step):
    if n_chunks > 1:
        return finish_parallel(n_chunks, mode, particles, contacts, walls, step, settings, ramp, ramp_step)
    return finish_range(0, particles.x.shape[0], mode, particles, contacts, walls, step, settings, ramp, ramp_step)


@njit(cache=True)
def _advance(n_steps, started, n_chunks, particles, contacts, walls, step, settings, ramp):
    """Up to n_steps steps; returns (steps completed, status).

    `particles`, `contacts`, `walls`, `step`, `settings`, `ramp`: the groups of `kernel_data`
    (`Engine._kernel_args`). `started`: the first half kick and drift of the first
    step are done already (after a REBUILD return). While the radius ramp has steps left
    (ramp.progress[0] < ramp.progress[1]) each step's contact radii are set before its first
    half kick, and ramp.progress[0] counts them. Status REBUILD: the next step
    has drifted and the list must be rebuilt before its forces; OVERLAP: a pair
    overlaps too much in the next step (its forces computed, not applied);
    WALL_OVERLAP: a wall overlap too large at the last completed step; SPEED: a
    particle too fast in the drift of the next step.
    """
    n = particles.x.shape[0]
    disp2 = step.disp2
    progress = ramp.progress
    if not started:
        if progress[0] < progress[1]:
            progress[0] += 1
            ramp_radii_range(0, n, particles, ramp, progress[0])
        if n_chunks > 1:
            bad = kick_drift_parallel(n_chunks, particles, step, settings)
        else:
            bad = kick_drift_range(0, n, particles, step, settings)
        if bad > 0:
            return 0, SPEED
    for k in range(n_steps):
        if n > 0 and np.max(disp2) > settings.half_skin2:
            return k, REBUILD
        mode = FINISH_AND_DRIFT if k < n_steps - 1 else FINISH
        ramp_step = progress[0] + 1 if mode == FINISH_AND_DRIFT and progress[0] < progress[1] else 0
        if n_chunks == 1:
            # one thread: pair forces added straight to the particles (bitwise the gather's sums)
            body_forces_range(0, n, particles, step, settings)
            if pair_forces_scatter(particles, contacts, step, settings) > 0:
                return k, OVERLAP
            wall_bad, speed_bad = finish_range(0, n, mode, particles, contacts, walls, step, settings, ramp, ramp_step,
                                               True)
            if ramp_step > 0:
                progress[0] = ramp_step
            if wall_bad > 0:
                return k + 1, WALL_OVERLAP
            if speed_bad > 0:
                return k + 1, SPEED
            continue
        if _pair_forces(n_chunks, particles, contacts, settings) > 0:
            return k, OVERLAP
        wall_bad, speed_bad = _finish(n_chunks, mode, particles, contacts, walls, step, settings, ramp, ramp_step)
        if ramp_step > 0:
            progress[0] = ramp_step
        if wall_bad > 0:
            return k + 1, WALL_OVERLAP
        if speed_bad > 0:
            return k + 1, SPEED
    return n_steps, DONE


class Engine:
    """A DEM run on a `Particles` set.

    Parameters
    ----------
    particles : Particles
        The particles; the engine reorders them (sort by cell, removal).
    table : forces.PairTable
        Contact constants per class pair and class-wall pair.
    dt_s : float
        Time step [s], > 0.
    walls : sequence of walls.Plane / walls.Frustum
        Analytic walls (all of the wall material of the table).
    gravity_m_s2 : (3,) array_like
        Gravitational acceleration [m/s2]; default (0, 0, -9.81).
    tangential : {'coulomb', 'history'}
        Coulomb sliding friction (thesis Eq. 26) or the spring with history.
    rotation : bool
        Integrate angular velocity (the thesis does not, §3.2.2).
    skin_m : float, optional
        Neighbour-list skin [m]; default half the smallest particle radius.
    clip_tensile : bool
        No attractive normal force at the end of a contact (`toolkit.contact.normal_force_N`).
    overlap_limit : float
        Largest allowed overlap over the smaller radius before the run stops [-].
    speed_limit : float
        Largest allowed distance per step in radii before the run stops [-].
    domain : ((3,), (3,)) or None
        Box (lo, hi) [m]; particles whose centre leaves it are removed at the next
        list rebuild (open faces), counted in `removed_count` and `removed_mass_kg`.
    parallel_min_particles : int
        Fewer particles than this per thread run on one thread: a parallel launch
        costs more than a small system's step.
    """

    def __init__(self, particles, table, dt_s, walls=(), gravity_m_s2=(0.0, 0.0, -9.81),
                 tangential="coulomb", rotation=False, skin_m=None, clip_tensile=False,
                 overlap_limit=1.0, speed_limit=1.0, domain=None, parallel_min_particles=500):
        if not dt_s > 0:
            raise ConfigError(f"dt_s = {dt_s!r} is outside the allowed range (0, inf)")
        if tangential not in fo.TANGENTIAL_LAWS:
            raise ConfigError(f"tangential = {tangential!r}; choices: {sorted(fo.TANGENTIAL_LAWS)}")
        self.p = particles
        self.table = table
        table.check(particles.cls)
        self.dt_s = float(dt_s)
        self.wall_kinds, self.wall_params = pack_walls(list(walls))
        self.gravity = np.asarray(gravity_m_s2, dtype=float).reshape(3)
        self.law = fo.TANGENTIAL_LAWS[tangential]
        self.rotation = bool(rotation)
        r_min = float(particles.radius_m.min()) if len(particles) else 0.0
        self.skin_m = float(skin_m) if skin_m is not None else 0.5 * r_min
        if not self.skin_m > 0:
            raise ConfigError(f"skin_m = {self.skin_m!r} is outside the allowed range (0, inf)")
        self.clip_tensile = bool(clip_tensile)
        self.overlap_limit = float(overlap_limit)
        self.speed_limit = float(speed_limit)
        self.parallel_min_particles = int(parallel_min_particles)
        self.domain = None if domain is None else (np.asarray(domain[0], float), np.asarray(domain[1], float))
        self.step_count = 0
        self.time_s = 0.0
        self.removed_count = 0
        self.removed_mass_kg = 0.0
        self.rebuild_count = 0
        n = len(particles)
        self.force = np.zeros((n, 3))
        self.torque = np.zeros((n, 3))
        self.wall_hist = np.zeros((n, len(self.wall_kinds), 3))
        self.pair_i = np.zeros(0, np.int64)
        self.pair_j = np.zeros(0, np.int64)
        self.hist = np.zeros((0, 3))
        self.inc_start = np.zeros(n + 1, np.int64)
        self.inc_pair = np.zeros(0, np.int64)
        self._ramp_c_start = self._ramp_c_end = None     # the scheduled radius ramp (ramp_contact_factor)
        self._ramp_progress = np.zeros(2, np.int64)
        self._rebuild()
        self._compute_forces()

    @classmethod
    def from_scene(cls, scene, particles, walls=None, **options):
        """Engine with the scene's contacts, DEM step, tangential law, rotation, gravity
        and (unless given) the walls of its geometry."""
        if scene.dem is None:
            raise ConfigError("the scene has no [dem] section")
        if walls is None:
            walls = walls_from_geometry(scene.geometry) if scene.geometry is not None else ()
        options.setdefault("tangential", scene.dem.tangential)
        options.setdefault("rotation", scene.dem.rotation)
        options.setdefault("gravity_m_s2", (0.0, 0.0, -scene.physics.gravity_m_s2))
        return cls(particles, fo.pair_table_from_scene(scene), scene.dem.dt_s, walls, **options)

    # ------------------------------------------------------------------ stepping

    def ramp_contact_factor(self, c_end, n_steps):
        """Schedule the contact radii to fall over the next ``n_steps`` DEM steps (softening, `dem.softening`).

        ``c_end`` (N,): each particle's contact factor c = contact radius over its solid's radius = 1 - s
        (s its `Particles.softening_shrinkage`) at the end, in (0, 1 - s]. Before the k-th of the next
        steps the factor is c0 + (c_end - c0) k / n (c0 = 1 - s at the call; c_end at the last): s = 1 - c,
        never below the s it has, and the radius and moment of inertia follow as `Particles` derives
        them (mass and solid volume stay). The steps run in `run`, in the chunked kernels, across runs
        and list rebuilds; a new schedule replaces what is left of an old one. Returns nothing.
        """
        p = self.p
        c_end = np.array(c_end, dtype=float).reshape(-1)
        if c_end.shape[0] != len(p):
            raise ConfigError(f"c_end has {c_end.shape[0]} entries; expected {len(p)} (one per particle)")
        n_steps = int(n_steps)
        if n_steps < 1:
            raise ConfigError(f"n_steps = {n_steps!r} is outside the allowed range [1, inf)")
        c_start = 1.0 - p.softening_shrinkage
        bad = ~((c_end > 0.0) & (c_end <= c_start))
        if np.any(bad):
            i = int(np.flatnonzero(bad)[0])
            raise ConfigError(f"c_end = {c_end[i]!r} of particle pid {p.pid[i]} is outside the allowed range "
                              f"(0, {c_start[i]!r}]: contact radii only fall")
        self._ramp_c_start, self._ramp_c_end = c_start, c_end
        self._ramp_progress = np.array([0, n_steps], np.int64)

    @property
    def ramp_steps_left(self) -> int:
        """DEM steps the scheduled radius ramp has left (0: none scheduled)."""
        return int(self._ramp_progress[1] - self._ramp_progress[0])

    def run(self, n_steps):
        """Advance `n_steps` steps; raises SolverDivergedError before the state goes bad.

        Uses numba's current thread count (`numba.set_num_threads`), or one thread while
        there are fewer than `parallel_min_particles` per thread. Results do not depend
        on the thread count.
        """
        threads = numba.get_num_threads()
        if threads > 1 and len(self.p) < threads * self.parallel_min_particles:
            numba.set_num_threads(1)   # the chunked kernels on this thread alone: the same bits, no parallel launches
            try:
                return self.run(n_steps)
            finally:
                numba.set_num_threads(threads)
        todo = int(n_steps)
        started = False
        while todo > 0:
            done, status = _advance(todo, started, self._chunks(), *self._kernel_args())
            self._count(done)
            todo -= done
            if status == DONE:
                break
            if status == REBUILD:
                self._rebuild()
                started = True
            elif status == SPEED:
                self._raise_speed()
            else:
                self._raise_overlap(self.step_count + (1 if status == OVERLAP else 0))
        if self._ramp_c_start is not None and self.ramp_steps_left == 0:
            self._ramp_c_start = self._ramp_c_end = None

    def _chunks(self):
        """Number of chunks the kernels split the work into: the threads for a large system, and never fewer
        than 2, since the chunked path (pair forces in per-pair slots, gathered per particle) gives the same
        bits as the single-chunk one (forces added pair by pair) and runs faster even on one thread
        (benchmarks/results/dem_chunks_one_thread.md)."""
        threads = numba.get_num_threads()
        return max(2, threads if len(self.p) >= threads * self.parallel_min_particles else 1)

    def _count(self, steps):
        self.step_count += steps
        self.time_s = self.step_count * self.dt_s

    def _kernel_args(self):
        """The kernels' groups (`kernel_data`): particles, contacts, walls, step arrays, settings, radius ramp.

        Views of the current arrays; built anew after each list rebuild, which replaces them.
        """
        p = self.p
        particles = ParticleArrays(p.x, p.v, p.omega, p.radius_m, p.mass_kg, p.inertia_kg_m2, p.n_p, p.rho, p.cls,
                                   p.F_fluid_N, p.rho_fluid_kg_m3, p.drag_coef_kg_s, p.u_fluid_m_s)
        contacts = ContactArrays(self.pair_i, self.pair_j, self.hist, self.pair_f, self.pair_c, self.inc_start,
                                 self.inc_pair, self.inc_sign)
        walls = WallArrays(self.wall_kinds, self.wall_params, self.wall_hist)
        step = StepArrays(self.force, self.torque, self.x_build, self.disp2)
        settings = StepSettings(self.table.table, self.table.wall, self.law, self.rotation, self.clip_tensile,
                                self.dt_s, self.overlap_limit, self.speed_limit, self.gravity,
                                (0.5 * self.skin_m) ** 2)
        if self._ramp_c_start is not None:
            ramp = RadiusRampArrays(self._ramp_c_start, self._ramp_c_end, 0.5 * p.d_m * np.cbrt(p.n_p),
                                    p.softening_shrinkage, self._ramp_progress)
        else:
            none = np.zeros(0)
            ramp = RadiusRampArrays(none, none, none, p.softening_shrinkage, np.zeros(2, np.int64))
        return particles, contacts, walls, step, settings, ramp

    def _compute_forces(self):
        """Forces at the current state (start of a run); raises if an overlap is too large."""
        particles, contacts, walls, step, settings, ramp = self._kernel_args()
        threads = self._chunks()
        bad = _pair_forces(threads, particles, contacts, settings)
        wall_bad, _ = _finish(threads, FORCES_ONLY, particles, contacts, walls, step, settings, ramp, 0)
        if bad + wall_bad > 0:
            self._raise_overlap(self.step_count)

    # ------------------------------------------------------------ list and order

    def _rebuild(self, keep=None):
        """Drop particles not in `keep` or outside the domain, sort by cell, rebuild the
        pairs and carry their history over."""
        p = self.p
        keep = np.ones(len(p), bool) if keep is None else keep
        if self.domain is not None and len(p):
            outside = keep & ~np.all((p.x >= self.domain[0]) & (p.x <= self.domain[1]), axis=1)
            self.removed_count += int(np.count_nonzero(outside))
            self.removed_mass_kg += float(p.mass_kg[outside].sum())
            keep = keep & ~outside
        keep = np.flatnonzero(keep)
        x = p.x[keep]
        lo, edge, dims = cell_grid(x, max_cutoff(p.radius_m[keep], self.skin_m))
        cell, order, cell_start = cell_sort(x, lo, edge, dims)
        new_to_old = keep[order]
        self._reorder(new_to_old)
        n = len(p)
        pair_i, pair_j = build_pairs(p.x, p.radius_m, self.skin_m, cell[order], np.arange(n, dtype=np.int64),
                                     cell_start, dims)
        hist = np.zeros((len(pair_i), 3))
        if self.law == fo.HISTORY:
            carry_history(new_to_old, pair_i, pair_j, self.inc_start, self.inc_pair, self.pair_i, self.pair_j,
                          self.hist, hist)
        self.pair_i, self.pair_j, self.hist = pair_i, pair_j, hist
        self.inc_start, self.inc_pair, self.inc_sign = build_incidence(n, pair_i, pair_j)
        self.pair_f = np.zeros((len(pair_i), 3))
        self.pair_c = np.zeros((len(pair_i), 3))
        self.x_build = p.x.copy()
        self.disp2 = np.zeros(n)
        self.rebuild_count += 1

    def _reorder(self, new_to_old):
        self.p.permute(new_to_old)
        self.force = self.force[new_to_old]
        self.torque = self.torque[new_to_old]
        self.wall_hist = self.wall_hist[new_to_old]
        if self._ramp_c_start is not None:
            self._ramp_c_start = self._ramp_c_start[new_to_old]
            self._ramp_c_end = self._ramp_c_end[new_to_old]

    # -------------------------------------------------------- particle set edits

    def add(self, x_m, diameter_m, density_kg_m3, cls, n_p=1.0, v_m_s=None, T_K=0.0):
        """Insert particles (`Particles.add`); they start with body forces only."""
        self.table.check(np.atleast_1d(cls))
        k0 = len(self.p)
        pid = self.p.add(x_m, diameter_m, density_kg_m3, cls, n_p, v_m_s, T_K)
        p = self.p
        g = (p.mass_kg[k0:] * (1.0 - p.rho_fluid_kg_m3[k0:] / p.rho[k0:]))[:, None] * self.gravity
        self.force = np.concatenate([self.force, g + p.F_fluid_N[k0:]])
        self.torque = np.concatenate([self.torque, np.zeros((len(pid), 3))])
        self.wall_hist = np.concatenate([self.wall_hist, np.zeros((len(pid), len(self.wall_kinds), 3))])
        self.inc_start = np.concatenate([self.inc_start, np.full(len(pid), self.inc_start[-1])])
        if self._ramp_c_start is not None:              # the new particles keep their radius over the ramp
            c_new = 1.0 - p.softening_shrinkage[k0:]
            self._ramp_c_start = np.concatenate([self._ramp_c_start, c_new])
            self._ramp_c_end = np.concatenate([self._ramp_c_end, c_new])
        self._rebuild()
        return pid

    def remove(self, mask):
        """Remove the particles where `mask` is true (e.g. melted, beta >= 0.95).

        The forces of the remaining particles keep, for the second half kick of
        the current step, the contribution of the removed ones.
        """
        mask = np.asarray(mask, dtype=bool)
        self.removed_count += int(np.count_nonzero(mask))
        self.removed_mass_kg += float(self.p.mass_kg[mask].sum())
        self._rebuild(keep=~mask)

    # ------------------------------------------------------------- diagnostics

    def contacts(self):
        """Pairs in contact at the current state: (pid_i, pid_j, overlap_m) arrays."""
        p = self.p
        d = np.linalg.norm(p.x[self.pair_j] - p.x[self.pair_i], axis=1)
        overlap = p.radius_m[self.pair_i] + p.radius_m[self.pair_j] - d
        on = overlap > 0
        return p.pid[self.pair_i[on]], p.pid[self.pair_j[on]], overlap[on]

    def energy(self):
        """Energies of the particle system [J]: kinetic (translation, rotation),
        gravitational (with buoyancy, zero at z = 0 along g), elastic (normal springs
        of pairs and walls; tangential springs with the history law)."""
        p = self.p
        kin = 0.5 * float(np.sum(p.mass_kg * np.einsum("ij,ij->i", p.v, p.v)))
        rot = 0.5 * float(np.sum(p.inertia_kg_m2 * np.einsum("ij,ij->i", p.omega, p.omega)))
        m_eff = p.mass_kg * (1.0 - p.rho_fluid_kg_m3 / p.rho)
        grav = -float(np.sum(m_eff * (p.x @ self.gravity)))
        tab = self.table.table
        i, j = self.pair_i, self.pair_j
        d = np.linalg.norm(p.x[j] - p.x[i], axis=1)
        overlap = np.maximum(p.radius_m[i] + p.radius_m[j] - d, 0.0)
        m12 = p.mass_kg[i] * p.mass_kg[j] / (p.mass_kg[i] + p.mass_kg[j])
        a, b = p.mass_kg[i] / p.n_p[i], p.mass_kg[j] / p.n_p[j]
        s = m12 * (a + b) / (a * b)
        elastic = 0.5 * float(np.sum(s * tab[p.cls[i], p.cls[j], fo.KN] * overlap**2))
        wall_overlap = np.maximum(fo.wall_overlaps(p.x, p.radius_m, self.wall_kinds, self.wall_params), 0.0)
        k_wall = p.n_p * tab[p.cls, self.table.wall, fo.KN]
        elastic += 0.5 * float(np.sum(k_wall[:, None] * wall_overlap**2))
        if self.law == fo.HISTORY:
            elastic += 0.5 * float(np.sum(s * tab[p.cls[i], p.cls[j], fo.KT] * np.sum(self.hist**2, axis=1)))
            kt_wall = p.n_p * tab[p.cls, self.table.wall, fo.KT]
            elastic += 0.5 * float(np.sum(kt_wall[:, None] * np.sum(self.wall_hist**2, axis=2)))
        return {"kinetic_J": kin, "rotational_J": rot, "gravitational_J": grav, "elastic_J": elastic,
                "total_J": kin + rot + grav + elastic}

    def kinetic_energy_J(self):
        """Translational plus rotational kinetic energy [J]."""
        p = self.p
        return 0.5 * float(np.sum(p.mass_kg * np.einsum("ij,ij->i", p.v, p.v))
                           + np.sum(p.inertia_kg_m2 * np.einsum("ij,ij->i", p.omega, p.omega)))

    # ------------------------------------------------------------------ errors

    def _steps_per_collision(self, ci, cj, m_i, n_i, m_j, n_j):
        """Collision time of the constituents of a pair over dt (Eq. 25; inf mass = wall)."""
        row = self.table.table[ci, cj]
        s, m12 = fo.force_scale_nb(m_i, n_i, m_j, n_j)
        c_eta = row[fo.C_ETA]
        # eta from c_eta = 2|ln eta|/sqrt(pi^2 + ln^2 eta)  ->  ln^2 eta = pi^2 c^2 / (4 - c^2)
        log_eta = -np.sqrt(np.pi**2 * c_eta**2 / (4.0 - c_eta**2))
        t_coll = collision_time_nb(row[fo.KN], m12 / s, np.exp(log_eta))
        return t_coll, t_coll / self.dt_s

    def _advice(self, t_coll, steps):
        return (f"collision time {t_coll:.4g} s = {steps:.3g} steps of dt_s = {self.dt_s:.4g} s "
                f"(thesis §4.3.3 recommends >= {RECOMMENDED_STEPS_PER_COLLISION}); reduce dt_s or the spring")

    def _raise_overlap(self, step):
        p = self.p
        i, j = self.pair_i, self.pair_j
        d = np.linalg.norm(p.x[j] - p.x[i], axis=1)
        ratio = (p.radius_m[i] + p.radius_m[j] - d) / np.minimum(p.radius_m[i], p.radius_m[j])
        wall = fo.wall_overlaps(p.x, p.radius_m, self.wall_kinds, self.wall_params) / p.radius_m[:, None]
        best_pair = int(np.argmax(ratio)) if len(ratio) else -1
        best_wall = np.unravel_index(int(np.argmax(wall)), wall.shape) if wall.size else None
        pair_ratio = ratio[best_pair] if best_pair >= 0 else -np.inf
        wall_ratio = wall[best_wall] if best_wall is not None else -np.inf
        if pair_ratio >= wall_ratio:
            a, b = i[best_pair], j[best_pair]
            t_coll, steps = self._steps_per_collision(p.cls[a], p.cls[b], p.mass_kg[a], p.n_p[a],
                                                      p.mass_kg[b], p.n_p[b])
            raise SolverDivergedError(
                f"DEM step {step} (t = {step * self.dt_s:.6g} s): particles pid {p.pid[a]} (class {p.cls[a]}) and "
                f"pid {p.pid[b]} (class {p.cls[b]}) overlap by {pair_ratio:.3g} of the smaller radius, above "
                f"overlap_limit = {self.overlap_limit}; {self._advice(t_coll, steps)}")
        a, w = best_wall
        t_coll, steps = self._steps_per_collision(p.cls[a], self.table.wall, p.mass_kg[a], p.n_p[a], np.inf, 1.0)
        raise SolverDivergedError(
            f"DEM step {step} (t = {step * self.dt_s:.6g} s): particle pid {p.pid[a]} (class {p.cls[a]}) "
            f"overlaps wall {w} by {wall_ratio:.3g} of its radius, above overlap_limit = {self.overlap_limit}; "
            f"{self._advice(t_coll, steps)}")

    def _raise_speed(self):
        p = self.p
        ratio = np.linalg.norm(p.v, axis=1) * self.dt_s / p.radius_m
        a = int(np.argmax(ratio))
        step = self.step_count + 1
        raise SolverDivergedError(
            f"DEM step {step} (t = {step * self.dt_s:.6g} s): particle pid {p.pid[a]} (class {p.cls[a]}) moves "
            f"{ratio[a]:.3g} radii in one step (speed {np.linalg.norm(p.v[a]):.4g} m/s), above speed_limit = "
            f"{self.speed_limit}; shortest {self._advice(*self._shortest_collision())}")

    def _shortest_collision(self):
        """Shortest collision time (Eq. 25) over the pairs of particles present and the wall."""
        p = self.p
        best = (np.inf, np.inf)
        lightest = {int(k): int(np.flatnonzero(p.cls == k)[np.argmin(p.mass_kg[p.cls == k])])
                    for k in np.unique(p.cls)}
        for a in lightest.values():
            for b in list(lightest.values()) + [None]:
                if b is None:
                    t = self._steps_per_collision(p.cls[a], self.table.wall, p.mass_kg[a], p.n_p[a], np.inf, 1.0)
                else:
                    t = self._steps_per_collision(p.cls[a], p.cls[b], p.mass_kg[a], p.n_p[a], p.mass_kg[b],
                                                  p.n_p[b])
                best = min(best, t)
        return best
