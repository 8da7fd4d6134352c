"""Moving solids of a one-cell-wide column: a plug of parcels stacked in their order of entry, fed in layers.

In a column one cell wide the parcels stand for whole layers of the bed, many particles each, so they do
not collide as DEM spheres; they descend as the 1D gasifier's column does (plug flow, no segregation).
`PlugFlowParcels` takes the engine's place in a `bed.ReactingBed`: each parcel occupies its bulk height
V / (A (1 - voidage)) of the column, stacked from the base in the order the parcels entered, so the bed
surface follows from the solid volume as the laws consume it. `LayerFeed` feeds the 1D model's fed
particles (class, diameter, state at the feed temperature) as one parcel per class every
``layer_interval_s`` at the 1D model's mass rates.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from cdmelt.toolkit import particle_laws as pl
from cdmelt.toolkit.errors import ConfigError

from ..dem.feed import FeedBatch, FeedState
from ..dem.particles import Particles


class PlugFlowParcels:
    """Parcels of a one-cell column descending as a plug (module docstring).

    ``base_z_m`` is the column's bottom, ``top_z_m`` its top (a stack above it keeps its parcels in the top
    cell), ``area_m2`` its cross-section, ``voidage`` the bed's void fraction [-]; ``order_of_pid`` gives the
    stacking key of the parcels already in ``particles`` (default: their pid order), later parcels go on
    top. The parcel's solid volume is the DEM's N_p pi d^3 / 6.
    """

    def __init__(self, particles: Particles, base_z_m: float, top_z_m: float, area_m2: float, voidage: float,
                 order_of_pid: dict | None = None):
        if not (0.0 <= voidage < 1.0):
            raise ConfigError(f"voidage = {voidage!r} is outside the allowed range [0, 1)")
        if not (area_m2 > 0.0 and top_z_m > base_z_m):
            raise ConfigError(f"area_m2 = {area_m2!r} (> 0) and top_z_m = {top_z_m!r} (> base_z_m = {base_z_m!r}) "
                              "required")
        self.p = particles
        self.base_z_m, self.top_z_m = float(base_z_m), float(top_z_m)
        self.area_m2, self.voidage = float(area_m2), float(voidage)
        self.order_of_pid = dict(order_of_pid) if order_of_pid is not None else {int(i): float(k) for k, i in
                                                                                  enumerate(particles.pid)}
        self.next_key = max(self.order_of_pid.values(), default=-1.0) + 1.0
        self.bed_surface_m = self.base_z_m
        self.restack()

    def restack(self) -> None:
        """Place every parcel at the middle of its slab of the stack; sets ``bed_surface_m``."""
        p = self.p
        if not len(p):
            self.bed_surface_m = self.base_z_m
            return
        key = np.array([self.order_of_pid[int(i)] for i in p.pid])
        order = np.argsort(key, kind="stable")
        slab = p.volume_m3[order] / (self.area_m2 * (1.0 - self.voidage))
        top = self.base_z_m + np.cumsum(slab)
        z = np.minimum(top - 0.5 * slab, self.top_z_m * (1.0 - 1e-12))
        p.x[order, 0] = 0.0
        p.x[order, 1] = 0.0
        p.x[order, 2] = z
        p.v[:] = 0.0
        self.bed_surface_m = float(top[-1])

    def run(self, n_steps: int) -> None:
        """The plug settles onto what the laws left below it."""
        self.restack()

    def add(self, x_m, diameter_m, density_kg_m3, cls, n_p=1.0, v_m_s=None, T_K=0.0):
        """New parcels on top of the stack, in the order given (``x_m`` is replaced by their place)."""
        pids = self.p.add(x_m, diameter_m, density_kg_m3, cls, n_p, None, T_K)
        for pid in pids:
            self.order_of_pid[int(pid)] = self.next_key
            self.next_key += 1.0
        self.restack()
        return pids

    def remove(self, mask) -> None:
        keep = np.flatnonzero(~np.asarray(mask, bool))
        for pid in self.p.pid[np.asarray(mask, bool)]:
            self.order_of_pid.pop(int(pid), None)
        self.p.permute(keep)
        self.restack()


@dataclass(frozen=True)
class LayerFeed:
    """The 1D gasifier's feed as parcels: every ``layer_interval_s`` one parcel per class of ``diameters_m``
    with N_p = rate interval / (particle mass) at ``T_K`` (`toolkit.particle_laws.new_particle_state`).

    ``rates_kg_h`` and ``diameters_m`` are per class of `reactive_particles.CLASS_NAMES` (0 msw, 1 coal,
    2 slag); a class of rate 0 is not fed. ``x_m`` is where the parcels are handed to the engine (a
    `PlugFlowParcels` places them on the stack).
    """

    rates_kg_h: tuple
    diameters_m: tuple
    T_K: float
    layer_interval_s: float
    x_m: tuple = (0.0, 0.0, 0.0)

    def __post_init__(self):
        if not (self.layer_interval_s > 0.0 and math.isfinite(self.layer_interval_s)):
            raise ConfigError(f"layer_interval_s = {self.layer_interval_s!r} is outside the allowed range (0, inf)")
        for r in self.rates_kg_h:
            if not (r >= 0.0 and math.isfinite(r)):
                raise ConfigError(f"feed rate = {r!r} kg/h is outside the allowed range [0, inf)")

    def start(self) -> FeedState:
        return FeedState(np.zeros(1), 0, 0.0)

    def step(self, state: FeedState, x_m, radius_m, dt_s) -> tuple[FeedState, FeedBatch]:
        """The layer fed when the time since the last one reaches ``layer_interval_s`` (``owed_kg[0]`` holds
        that time [s]); every layer holds exactly the mass of one interval."""
        from ..reactive_particles import CLASS_NAMES
        waited = float(state.owed_kg[0]) + dt_s
        n_layers = int(math.floor(waited / self.layer_interval_s + 1e-9))
        new_state = FeedState(np.array([waited - n_layers * self.layer_interval_s]), state.step + 1,
                              state.time_s + dt_s)
        rows = []
        for _ in range(n_layers):
            for c, (rate, d) in enumerate(zip(self.rates_kg_h, self.diameters_m)):
                if rate <= 0.0:
                    continue
                s = pl.new_particle_state(CLASS_NAMES[c], float(d), self.T_K)
                m = float(s[:pl.N_MASSES].sum())
                n_p = rate / 3600.0 * self.layer_interval_s / m
                if n_p < 1.0:
                    raise ConfigError(f"layer_interval_s = {self.layer_interval_s!r}: class {CLASS_NAMES[c]} feeds "
                                      f"{n_p:.3g} particles a layer; allowed: at least 1 (a longer interval)")
                rows.append((c, float(d), n_p, m / (math.pi * d ** 3 / 6.0), m))
        if not rows:
            z = np.zeros(0)
            return new_state, FeedBatch(np.zeros((0, 3)), z, z, np.zeros(0, np.int32), z, z, z, z)
        c, d, n_p, rho, m = (np.array(col) for col in zip(*rows))
        k = len(rows)
        return new_state, FeedBatch(np.tile(np.asarray(self.x_m, float), (k, 1)), d, n_p, c.astype(np.int32), rho,
                                    np.full(k, self.T_K), 0.5 * d * np.cbrt(n_p), n_p * m)


__all__ = ["PlugFlowParcels", "LayerFeed"]
