"""Particle state of the DEM as a structure of arrays.

Every per-particle quantity is one float64 (or integer) array with the particle
along the first axis, so that numba kernels read them as plain arrays and a
reorder (sort by cell, removal) is one fancy index per array.

A DEM particle may be a parcel of ``n_p`` constituent particles (thesis §5.3,
Eq. 55): it moves and collides as one sphere of diameter d_p N_p^(1/3) and mass
N_p m_p, while heat transfer and melting are computed on the constituent
diameter ``d_m`` (see ``toolkit.contact.parcel_contact_force_scale``).

A softening parcel (`dem.softening`) keeps its solid volume and mass and collides as a smaller
sphere: its contact radius is that of its solid times (1 - s), s its ``softening_shrinkage``.
"""

from __future__ import annotations

import numpy as np

from cdmelt.toolkit.errors import ConfigError

#: Per-particle arrays, in the order `permute` applies them. Derived arrays
#: (radius, mass, inertia) are recomputed from these, never stored apart.
STATE_ARRAYS = ("pid", "x", "v", "omega", "d_m", "rho", "n_p", "cls", "T_K", "beta",
                "F_fluid_N", "rho_fluid_kg_m3", "drag_coef_kg_s", "u_fluid_m_s", "softening_shrinkage")
#: Arrays a packing or checkpoint written without softening lacks; they start at zero (no shrinkage).
SOFTENING_ARRAYS = ("softening_shrinkage",)


class Particles:
    """Particle (or parcel) arrays of one DEM run.

    Attributes
    ----------
    pid : ndarray of int64, (N,)
        Persistent id; survives sorting and removal of other particles.
    x, v, omega : ndarray, (N, 3)
        Position [m], velocity [m/s], angular velocity [rad/s].
    d_m : ndarray, (N,)
        Diameter of the constituent particle [m] (the particle itself when n_p = 1).
    rho : ndarray, (N,)
        Solid density [kg/m3].
    n_p : ndarray, (N,)
        Particles per parcel N_p [-], >= 1 (thesis Eq. 55).
    cls : ndarray of int32, (N,)
        Solid class index, the row of the contact table (`forces.PairTable`).
    T_K, beta : ndarray, (N,)
        Temperature [K] and mass-loss fraction [-] (melting state), carried for
        the coupling; the DEM itself does not change them.
    F_fluid_N : ndarray, (N, 3)
        Explicit fluid force on each DEM particle other than drag (the coupling
        hook, e.g. a pressure-gradient force) [N].
    rho_fluid_kg_m3 : ndarray, (N,)
        Density of the surrounding fluid for buoyancy, m g (1 - rho_f / rho)
        (thesis Eq. 16, 18) [kg/m3]; 0 = none.
    drag_coef_kg_s : ndarray, (N,)
        Drag coefficient c >= 0 of the whole DEM particle, drag F = c (u_fluid - v)
        [kg/s]; the integrator takes it implicitly (`integrate`); 0 = no drag.
    u_fluid_m_s : ndarray, (N, 3)
        Fluid velocity at the particle that the drag pulls toward [m/s].
    softening_shrinkage : ndarray, (N,)
        Shrinkage s of the softening law the particle has undergone [-], in [0, 1); it
        only grows (`soften`); 0 = none.
    radius_m, mass_kg, inertia_kg_m2 : ndarray, (N,)
        Derived: contact radius d_m N_p^(1/3) (1 - s) / 2, mass N_p rho pi d_m^3 / 6
        (the solid's, whatever s), and moment of inertia of a solid sphere 2/5 m r^2 on
        the contact radius.
    """

    def __init__(self):
        self.pid = np.zeros(0, np.int64)
        self.x = np.zeros((0, 3))
        self.v = np.zeros((0, 3))
        self.omega = np.zeros((0, 3))
        self.d_m = np.zeros(0)
        self.rho = np.zeros(0)
        self.n_p = np.zeros(0)
        self.cls = np.zeros(0, np.int32)
        self.T_K = np.zeros(0)
        self.beta = np.zeros(0)
        self.F_fluid_N = np.zeros((0, 3))
        self.rho_fluid_kg_m3 = np.zeros(0)
        self.drag_coef_kg_s = np.zeros(0)
        self.u_fluid_m_s = np.zeros((0, 3))
        self.softening_shrinkage = np.zeros(0)
        self._next_pid = 0
        self._update_derived()

    def __len__(self):
        return self.pid.shape[0]

    @property
    def volume_m3(self):
        """Solid volume of each DEM particle, N_p pi d_m^3 / 6 [m3]."""
        return self.n_p * np.pi * self.d_m**3 / 6.0

    def _update_derived(self):
        # 1 - 0 is exactly 1: without softening the radius is bitwise d_m N_p^(1/3) / 2
        self.radius_m = 0.5 * self.d_m * np.cbrt(self.n_p) * (1.0 - self.softening_shrinkage)
        self.mass_kg = self.rho * self.volume_m3
        self.inertia_kg_m2 = 0.4 * self.mass_kg * self.radius_m**2

    def add(self, x_m, diameter_m, density_kg_m3, cls, n_p=1.0, v_m_s=None, T_K=0.0):
        """Append particles; returns their new pids.

        Parameters
        ----------
        x_m : array_like, (k, 3)
            Centre positions [m].
        diameter_m : array_like, (k,) or scalar
            Constituent particle diameter [m], > 0.
        density_kg_m3 : array_like or scalar
            Solid density [kg/m3], > 0.
        cls : array_like of int or int
            Solid class index, >= 0.
        n_p : array_like or scalar, optional
            Particles per parcel [-], >= 1.
        v_m_s : array_like, (k, 3), optional
            Initial velocity [m/s]; zero by default.
        T_K : array_like or scalar, optional
            Initial temperature [K].
        """
        x = np.atleast_2d(np.asarray(x_m, dtype=float))
        if x.ndim != 2 or x.shape[1] != 3:
            raise ConfigError(f"x_m has shape {x.shape}; expected (k, 3)")
        k = x.shape[0]

        def column(value, dtype=float):
            return np.broadcast_to(np.asarray(value, dtype=dtype), (k,)).copy()

        d = column(diameter_m)
        rho = column(density_kg_m3)
        n_p = column(n_p)
        c = column(cls, np.int32)
        for name, arr, low in (("diameter_m", d, 0.0), ("density_kg_m3", rho, 0.0)):
            if np.any(~(arr > low)):
                raise ConfigError(f"{name} = {arr[~(arr > low)][0]!r} is outside the allowed range (0, inf)")
        if np.any(~(n_p >= 1.0)):
            raise ConfigError(f"n_p = {n_p[~(n_p >= 1.0)][0]!r} is outside the allowed range [1, inf)")
        if np.any(c < 0):
            raise ConfigError(f"cls = {c[c < 0][0]} is outside the allowed range [0, inf)")
        v = np.zeros((k, 3)) if v_m_s is None else np.broadcast_to(np.asarray(v_m_s, float), (k, 3))
        new_pid = np.arange(self._next_pid, self._next_pid + k, dtype=np.int64)
        self._next_pid += k
        self.pid = np.concatenate([self.pid, new_pid])
        self.x = np.concatenate([self.x, x])
        self.v = np.concatenate([self.v, v])
        self.omega = np.concatenate([self.omega, np.zeros((k, 3))])
        self.d_m = np.concatenate([self.d_m, d])
        self.rho = np.concatenate([self.rho, rho])
        self.n_p = np.concatenate([self.n_p, n_p])
        self.cls = np.concatenate([self.cls, c])
        self.T_K = np.concatenate([self.T_K, column(T_K)])
        self.beta = np.concatenate([self.beta, np.zeros(k)])
        self.F_fluid_N = np.concatenate([self.F_fluid_N, np.zeros((k, 3))])
        self.rho_fluid_kg_m3 = np.concatenate([self.rho_fluid_kg_m3, np.zeros(k)])
        self.drag_coef_kg_s = np.concatenate([self.drag_coef_kg_s, np.zeros(k)])
        self.u_fluid_m_s = np.concatenate([self.u_fluid_m_s, np.zeros((k, 3))])
        self.softening_shrinkage = np.concatenate([self.softening_shrinkage, np.zeros(k)])
        self._update_derived()
        return new_pid

    def permute(self, order):
        """Reorder (and, with a shorter `order`, drop) particles: new i = old order[i]."""
        for name in STATE_ARRAYS:
            setattr(self, name, np.ascontiguousarray(getattr(self, name)[order]))
        self._update_derived()

    def shrink(self, index, diameter_m):
        """Set the constituent diameter of the particles at `index` (melting) [m].

        The density stays, so the mass follows the diameter. A diameter can only
        shrink: the neighbour list stays valid when contact radii fall, not when
        they grow.
        """
        d_new = np.asarray(diameter_m, dtype=float)
        d_old = self.d_m[index]
        if np.any(~(d_new > 0)) or np.any(d_new > d_old):
            raise ConfigError(f"diameter_m must lie in (0, current diameter]; got {np.ravel(d_new)[:3]} "
                              f"for current {np.ravel(d_old)[:3]}")
        self.d_m[index] = d_new
        self._update_derived()

    def soften(self, shrinkage):
        """Set the softening shrinkage s of every particle [-] (`dem.softening`): the contact radius
        becomes that of the solid times (1 - s); mass and solid volume stay.

        The shrinkage can only grow (softening is irreversible, and the neighbour list stays valid
        when contact radii fall, not when they grow) and must stay below 1.
        """
        s_new = np.asarray(shrinkage, dtype=float)
        if s_new.shape != self.softening_shrinkage.shape:
            raise ConfigError(f"shrinkage has shape {s_new.shape}; expected {self.softening_shrinkage.shape}")
        bad = ~((s_new >= self.softening_shrinkage) & (s_new < 1.0))
        if np.any(bad):
            i = int(np.flatnonzero(bad)[0])
            raise ConfigError(f"shrinkage = {s_new[i]!r} of particle pid {self.pid[i]} must lie in "
                              f"[{self.softening_shrinkage[i]!r}, 1): softening never springs back")
        self.softening_shrinkage = s_new.copy()
        self._update_derived()

    def index_of(self, pid):
        """Current array index of the particles with the given persistent ids."""
        sorter = np.argsort(self.pid)
        pos = np.searchsorted(self.pid, pid, sorter=sorter)
        pos = np.clip(pos, 0, len(self) - 1)
        idx = sorter[pos]
        if np.any(self.pid[idx] != pid):
            raise ConfigError(f"pid {np.ravel(pid)[np.ravel(self.pid[idx] != pid)][0]} is not a live particle")
        return idx

    def copy(self):
        """Deep copy."""
        other = Particles()
        for name in STATE_ARRAYS:
            setattr(other, name, getattr(self, name).copy())
        other._next_pid = self._next_pid
        other._update_derived()
        return other
