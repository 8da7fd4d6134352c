"""Solids feed of the DEM: parcels entering a feed region at a mass rate per class.

Each class enters at its rate [kg/h] as parcels of one parcel diameter d_pa
(thesis §6.3, Table 6.1). A parcel's constituent diameter d_m is drawn from a
Rosin–Rammler distribution truncated to the class's size range, and its
particles per parcel are N_p = (d_pa / d_m)^3 (thesis Eq. 55), so every parcel of
a class has the same contact radius d_pa / 2 and the same mass rho pi d_pa^3 / 6.
A mass accumulator carries what is owed from step to step: a parcel enters once half
of it is owed, so after any time t the inserted mass is rate t to within half a parcel. Parcels are placed at random
in the region without overlapping each other or the particles already there
(rejection sampling with a bounded number of tries).

`feed_step` is pure: it takes the feed, its accumulator state, the current
particles' centres and radii and the step, and returns the new state and the
new parcels' arrays (`FeedBatch`); `add_batch` inserts them into an `Engine` or
`Particles`.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from cdmelt.toolkit.errors import ConfigError
from cdmelt.toolkit.scene import GASIFIER_FEED_RATE_KEYS, Gasifier

#: Tries of random positions per parcel before the region counts as too full.
MAX_TRIES_PER_PARCEL = 200

#: Rosin–Rammler spread parameter n [-] used when none is given: the default of the scene key
#: ``gasifier.rosin_rammler_spread`` (ASSUMED: the thesis gives only the size ranges of Table 6.1).
RR_SPREAD_ASSUMED = next(f.default for f in dataclasses.fields(Gasifier) if f.name == "rosin_rammler_spread")


def _positive(key, value, low=0.0, high=math.inf, closed_low=False):
    ok = (value >= low if closed_low else value > low) and value <= high and math.isfinite(value)
    if isinstance(value, bool) or not ok:
        bracket = "[" if closed_low else "("
        raise ConfigError(f"{key} = {value!r} is outside the allowed range {bracket}{low}, {high}]")


@dataclass(frozen=True)
class RosinRammler:
    """Rosin–Rammler size distribution F(d) = 1 - exp(-(d / d_bar)^n), truncated to [d_min, d_max].

    Parameters
    ----------
    d_min_m, d_max_m : float
        Size range [m], 0 < d_min <= d_max (Table 6.1 ranges).
    spread : float
        Spread parameter n [-], > 0 (ASSUMED: the thesis does not give it).
    d_bar_m : float, optional
        Characteristic size d_bar [m] (63.2 % passing of the untruncated law); default
        the middle of the range (ASSUMED).

    Example: ``RosinRammler(0.01, 0.07, 3.0).sample(rng, 5)`` draws five MSW sizes.
    """

    d_min_m: float
    d_max_m: float
    spread: float = RR_SPREAD_ASSUMED
    d_bar_m: float | None = None

    def __post_init__(self):
        _positive("d_min_m", self.d_min_m)
        _positive("d_max_m", self.d_max_m, low=self.d_min_m, closed_low=True)
        _positive("spread", self.spread, high=100.0)
        if self.d_bar_m is not None:
            _positive("d_bar_m", self.d_bar_m)

    @property
    def scale_m(self) -> float:
        return 0.5 * (self.d_min_m + self.d_max_m) if self.d_bar_m is None else self.d_bar_m

    def _untruncated_cdf(self, d):
        return -np.expm1(-(np.asarray(d, float) / self.scale_m) ** self.spread)

    def cdf(self, d_m):
        """Mass-passing fraction of the truncated law at d_m [-] (0 below d_min, 1 above d_max)."""
        lo, hi = self._untruncated_cdf(self.d_min_m), self._untruncated_cdf(self.d_max_m)
        d = np.clip(np.asarray(d_m, float), self.d_min_m, self.d_max_m)
        if hi == lo:
            return (np.asarray(d_m, float) >= self.d_max_m).astype(float)
        return (self._untruncated_cdf(d) - lo) / (hi - lo)

    def quantile(self, u):
        """Inverse of `cdf` at u in [0, 1] [m]."""
        if self.d_min_m == self.d_max_m:
            return np.full(np.shape(u), self.d_min_m)
        lo, hi = self._untruncated_cdf(self.d_min_m), self._untruncated_cdf(self.d_max_m)
        F = lo + np.asarray(u, float) * (hi - lo)
        d = self.scale_m * (-np.log1p(-F)) ** (1.0 / self.spread)
        return np.clip(d, self.d_min_m, self.d_max_m)

    def sample(self, rng, k):
        """k sizes by inversion of the truncated CDF [m]."""
        return self.quantile(rng.uniform(0.0, 1.0, size=k))


@dataclass(frozen=True)
class FeedRegion:
    """Where parcels appear: an axis-aligned box or a horizontal disc layer (vertical axis z).

    kind 'box': ``lo_m``, ``hi_m`` its corners. kind 'disc': ``centre_m`` (x, y), ``radius_m`` and
    the layer ``z_min_m`` .. ``z_max_m``. A parcel's whole sphere lies inside the region.
    Build with `FeedRegion.box` or `FeedRegion.disc`.
    """

    kind: str
    lo_m: tuple[float, float, float]
    hi_m: tuple[float, float, float]
    centre_m: tuple[float, float] = (0.0, 0.0)
    radius_m: float = 0.0

    @classmethod
    def box(cls, lo_m, hi_m):
        lo, hi = tuple(float(v) for v in lo_m), tuple(float(v) for v in hi_m)
        if len(lo) != 3 or len(hi) != 3 or not all(b > a for a, b in zip(lo, hi)):
            raise ConfigError(f"feed region box lo_m = {lo}, hi_m = {hi}: need three coordinates each, hi > lo")
        return cls("box", lo, hi)

    @classmethod
    def disc(cls, centre_m, radius_m, z_min_m, z_max_m):
        _positive("feed region radius_m", float(radius_m))
        if not z_max_m > z_min_m:
            raise ConfigError(f"feed region z_max_m = {z_max_m!r} is outside the allowed range ({z_min_m!r}, inf)")
        cx, cy = (float(v) for v in centre_m)
        r = float(radius_m)
        return cls("disc", (cx - r, cy - r, float(z_min_m)), (cx + r, cy + r, float(z_max_m)), (cx, cy), r)

    def check_inside(self, domain_lo_m, domain_hi_m, radius_at_z=None, axis_m=(0.0, 0.0)):
        """Refuse a region that leaves the domain box [lo, hi], or (with `radius_at_z`, a callable of z giving the
        shaft radius about the vertical axis through `axis_m`) the shaft's mantle."""
        for axis in range(3):
            lo, hi = float(domain_lo_m[axis]), float(domain_hi_m[axis])
            if self.lo_m[axis] < lo - 1e-12 or self.hi_m[axis] > hi + 1e-12:
                raise ConfigError(f"feed region {'xyz'[axis]} = [{self.lo_m[axis]!r}, {self.hi_m[axis]!r}] m is outside "
                                  f"the domain's allowed range [{lo!r}, {hi!r}] m")
        if radius_at_z is not None:
            ax, ay = (float(v) for v in axis_m)
            if self.kind == "disc":
                reach = math.hypot(self.centre_m[0] - ax, self.centre_m[1] - ay) + self.radius_m
            else:
                reach = max(math.hypot(x - ax, y - ay) for x in (self.lo_m[0], self.hi_m[0])
                            for y in (self.lo_m[1], self.hi_m[1]))
            r_wall = min(float(radius_at_z(self.lo_m[2])), float(radius_at_z(self.hi_m[2])))
            if reach > r_wall + 1e-12:
                raise ConfigError(f"feed region radius = {reach!r} m is outside the shaft's allowed range "
                                  f"(0, {r_wall!r}] m between z = {self.lo_m[2]!r} and {self.hi_m[2]!r} m")

    def draw_centres(self, rng, k, radius_m):
        """k random centres at which a sphere of `radius_m` lies wholly in the region (k, 3) [m]."""
        lo, hi = np.array(self.lo_m) + radius_m, np.array(self.hi_m) - radius_m
        if self.kind == "box":
            return lo + rng.uniform(0.0, 1.0, size=(k, 3)) * (hi - lo)
        room = self.radius_m - radius_m
        rho = room * np.sqrt(rng.uniform(0.0, 1.0, size=k))
        phi = rng.uniform(0.0, 2.0 * math.pi, size=k)
        z = lo[2] + rng.uniform(0.0, 1.0, size=k) * (hi[2] - lo[2])
        return np.column_stack([self.centre_m[0] + rho * np.cos(phi), self.centre_m[1] + rho * np.sin(phi), z])

    def fits(self, radius_m) -> bool:
        """Whether a sphere of `radius_m` fits into the region at all."""
        size = np.array(self.hi_m) - np.array(self.lo_m)
        if self.kind == "disc":
            return self.radius_m >= radius_m and size[2] >= 2.0 * radius_m
        return bool(np.all(size >= 2.0 * radius_m))


@dataclass(frozen=True)
class FeedClass:
    """One fed solid: its DEM class index, rate, parcel size, constituent sizes, density and feed temperature.

    Parameters
    ----------
    name : str
        Class name (for messages).
    cls : int
        DEM class index (row of the contact table), >= 0.
    rate_kg_h : float
        Mass feed rate [kg/h], >= 0 (thesis §6.3: MSW 446, coal 50, slag 130).
    parcel_diameter_m : float
        Parcel diameter d_pa [m] (Table 6.1), >= the largest constituent size.
    sizes : RosinRammler
        Constituent diameter distribution (Table 6.1 ranges).
    density_kg_m3 : float
        Solid density [kg/m3].
    T_K : float
        Feed temperature [K] (thesis §6.3: 300 K).
    """

    name: str
    cls: int
    rate_kg_h: float
    parcel_diameter_m: float
    sizes: RosinRammler
    density_kg_m3: float
    T_K: float = 300.0

    def __post_init__(self):
        if isinstance(self.cls, bool) or not isinstance(self.cls, (int, np.integer)) or self.cls < 0:
            raise ConfigError(f"feed {self.name}: cls = {self.cls!r} is outside the allowed range [0, inf) (integer)")
        _positive(f"feed {self.name}: rate_kg_h", float(self.rate_kg_h), closed_low=True)
        _positive(f"feed {self.name}: parcel_diameter_m", float(self.parcel_diameter_m),
                  low=self.sizes.d_max_m, closed_low=True)
        _positive(f"feed {self.name}: density_kg_m3", float(self.density_kg_m3))
        _positive(f"feed {self.name}: T_K", float(self.T_K), high=5000.0)

    @property
    def parcel_mass_kg(self) -> float:
        """Mass of one parcel, rho pi d_pa^3 / 6 [kg] (independent of the constituent size)."""
        return self.density_kg_m3 * math.pi * self.parcel_diameter_m**3 / 6.0


class FeedState(NamedTuple):
    """Accumulator of a feed: mass owed per class [kg] (in [-1/2, 1/2) parcel after each step), steps taken, time [s]."""

    owed_kg: np.ndarray
    step: int
    time_s: float


class FeedBatch(NamedTuple):
    """New parcels of one step, one row each: centre (k, 3) [m], constituent diameter d_m [m], particles per
    parcel N_p [-], class index, density [kg/m3], temperature [K], contact radius [m] and mass [kg]."""

    x_m: np.ndarray
    d_m: np.ndarray
    n_p: np.ndarray
    cls: np.ndarray
    rho_kg_m3: np.ndarray
    T_K: np.ndarray
    radius_m: np.ndarray
    mass_kg: np.ndarray


@dataclass(frozen=True)
class Feed:
    """The fed classes, their region and the seed of the draws (sizes and positions)."""

    classes: tuple[FeedClass, ...]
    region: FeedRegion
    seed: int = 0
    max_tries_per_parcel: int = MAX_TRIES_PER_PARCEL

    def __post_init__(self):
        if not self.classes:
            raise ConfigError("feed classes = (): need at least one fed class")
        for c in self.classes:
            if not self.region.fits(0.5 * c.parcel_diameter_m):
                raise ConfigError(f"feed {c.name}: parcel_diameter_m = {c.parcel_diameter_m!r} does not fit the feed "
                                  f"region {self.region.lo_m}..{self.region.hi_m} m")
        if not self.max_tries_per_parcel >= 1:
            raise ConfigError(f"max_tries_per_parcel = {self.max_tries_per_parcel!r} is outside the allowed range "
                              "[1, inf)")

    def start(self) -> FeedState:
        return FeedState(np.zeros(len(self.classes)), 0, 0.0)

    def step(self, state: FeedState, x_m, radius_m, dt_s) -> tuple[FeedState, FeedBatch]:
        """`feed_step` of this feed."""
        return feed_step(self, state, x_m, radius_m, dt_s)


def _empty_batch():
    z = np.zeros(0)
    return FeedBatch(np.zeros((0, 3)), z, z, np.zeros(0, np.int32), z, z, z, z)


def feed_step(feed: Feed, state: FeedState, x_m, radius_m, dt_s) -> tuple[FeedState, FeedBatch]:
    """The parcels that enter during one step of dt_s, placed clear of the particles at `x_m` (radii `radius_m`).

    The mass owed per class grows by rate dt; the nearest whole number of parcels enters (a half
    parcel owed counts as one) and the remainder, in [-1/2, 1/2) parcel, is carried. Draws come
    from a generator seeded by (feed.seed, state.step), so a step's result depends only on its
    arguments. Raises ConfigError when a parcel finds no free
    place in the region within ``max_tries_per_parcel`` tries (region too small or too full for
    the rate and step).
    """
    if not (dt_s > 0 and math.isfinite(dt_s)):
        raise ConfigError(f"dt_s = {dt_s!r} is outside the allowed range (0, inf)")
    rng = np.random.default_rng([int(feed.seed), int(state.step)])
    owed = state.owed_kg.copy()
    counts = []
    for c_i, c in enumerate(feed.classes):
        m = c.parcel_mass_kg
        owed[c_i] += c.rate_kg_h / 3600.0 * dt_s
        n = int(math.floor(owed[c_i] / m + 0.5))
        owed[c_i] -= n * m
        counts.append(n)
    new_state = FeedState(owed, state.step + 1, state.time_s + dt_s)
    if sum(counts) == 0:
        return new_state, _empty_batch()
    x_old = np.asarray(x_m, float).reshape(-1, 3)
    r_old = np.asarray(radius_m, float).reshape(-1)
    r_new_max = max(0.5 * c.parcel_diameter_m for c, n in zip(feed.classes, counts) if n)
    if len(r_old):  # only particles that may touch the region matter
        reach = r_old + r_new_max
        near = np.all((x_old > np.array(feed.region.lo_m) - reach[:, None])
                      & (x_old < np.array(feed.region.hi_m) + reach[:, None]), axis=1)
        x_old, r_old = x_old[near], r_old[near]
    # largest parcels first: they are the hardest to place
    order = sorted(range(len(feed.classes)), key=lambda i: -feed.classes[i].parcel_diameter_m)
    placed_x, placed_r, rows = [], [], []
    for c_i in order:
        c = feed.classes[c_i]
        r = 0.5 * c.parcel_diameter_m
        sizes = c.sizes.sample(rng, counts[c_i])
        for d_m in sizes:
            x = _place_one(feed, rng, r, x_old, r_old, placed_x, placed_r, c, new_state.time_s)
            placed_x.append(x)
            placed_r.append(r)
            rows.append((c, d_m))
    n_p = np.array([(c.parcel_diameter_m / d) ** 3 for c, d in rows])
    batch = FeedBatch(np.array(placed_x), np.array([d for _, d in rows]), n_p,
                      np.array([c.cls for c, _ in rows], np.int32), np.array([c.density_kg_m3 for c, _ in rows]),
                      np.array([c.T_K for c, _ in rows]), np.array(placed_r),
                      np.array([c.parcel_mass_kg for c, _ in rows]))
    return new_state, batch


def _place_one(feed, rng, r, x_old, r_old, placed_x, placed_r, c, time_s):
    """A centre for a sphere of radius r clear of the old and the already placed spheres (rejection sampling)."""
    batch = 16
    tries = 0
    x_new = np.array(placed_x).reshape(-1, 3)
    r_new = np.array(placed_r)
    while tries < feed.max_tries_per_parcel:
        k = min(batch, feed.max_tries_per_parcel - tries)
        cand = feed.region.draw_centres(rng, k, r)
        tries += k
        ok = np.ones(k, bool)
        for xs, rs in ((x_old, r_old), (x_new, r_new)):
            if len(rs):
                gap = np.linalg.norm(cand[:, None, :] - xs[None, :, :], axis=2) - (r + rs)[None, :]
                ok &= np.all(gap >= 0.0, axis=1)
        if np.any(ok):
            return cand[int(np.argmax(ok))]
    raise ConfigError(f"feed {c.name}: no free place for a parcel of diameter {2 * r!r} m in the feed region "
                      f"{feed.region.lo_m}..{feed.region.hi_m} m after {feed.max_tries_per_parcel} tries at t = "
                      f"{time_s!r} s ({len(placed_x)} placed this step, {len(r_old)} particles there): the region is "
                      "too full; enlarge it, lower the rate or shorten the step")


def add_batch(target, batch: FeedBatch, v_m_s=None):
    """Insert a batch into an `Engine` or `Particles` (their ``add``); returns the new pids."""
    if len(batch.d_m) == 0:
        return np.zeros(0, np.int64)
    return target.add(batch.x_m, batch.d_m, batch.rho_kg_m3, batch.cls, n_p=batch.n_p, v_m_s=v_m_s, T_K=batch.T_K)


#: Scene keys of the [gasifier] section holding each fed class's rate (``toolkit.scene.GASIFIER_FEED_RATE_KEYS``).
GASIFIER_RATE_KEYS = GASIFIER_FEED_RATE_KEYS


def feed_region_from_scene(scene) -> FeedRegion:
    """The feed region of a gasifier scene: its layer ``toolkit.derived.feed_region_height_m`` (the scene's
    ``gasifier.feed_region_height_m`` or the top of the shaft) across the domain, placed as the DEM walls place
    it (z up, floor at z = 0): a box's whole cross-section; in a cylinder or a shaft, the disc about the z axis
    whose radius is the mantle's smaller one over the layer."""
    from cdmelt.toolkit import derived

    if scene.geometry is None or not scene.geometry.size_m:
        raise ConfigError("a feed region from the scene needs a [geometry] with size_m")
    z_min, z_max = derived.feed_region_height_m(scene)
    size = [float(v) for v in scene.geometry.size_m]
    shape = scene.geometry.shape
    if shape == "box":
        return FeedRegion.box((0.0, 0.0, z_min), (size[0], size[1], z_max))
    if shape == "cylinder":
        return FeedRegion.disc((0.0, 0.0), 0.5 * size[0], z_min, z_max)
    if shape == "shaft":
        d0, d1, h = size
        radius = min(0.5 * (d0 + (d1 - d0) * z / h) for z in (z_min, z_max))
        return FeedRegion.disc((0.0, 0.0), radius, z_min, z_max)
    raise ConfigError(f"geometry.shape = {shape!r} has no feed region; allowed: box, cylinder, shaft")


def feed_from_scene(scene, region: FeedRegion | None = None, spread: float | None = None, seed=0) -> Feed:
    """The feed of a gasifier scene: each solid class named in `GASIFIER_RATE_KEYS` at its [gasifier] rate,
    its parcel diameter and size range (diameter_m .. diameter_max_m), material density and
    [gasifier] feed_T_K. `spread` is the Rosin–Rammler n of every class (default the scene's ASSUMED
    ``gasifier.rosin_rammler_spread``); `region` defaults to `feed_region_from_scene`. The region must lie
    in the scene's domain (`check_region_in_geometry`)."""
    from cdmelt.toolkit import derived

    if getattr(scene, "gasifier", None) is None:
        raise ConfigError("feed_from_scene needs a scene with a [gasifier] section (the feed rates)")
    if region is None:
        region = feed_region_from_scene(scene)
    if spread is None:
        spread = scene.gasifier.rosin_rammler_spread
    if scene.geometry is not None:
        check_region_in_geometry(region, scene.geometry)
    g = scene.gasifier
    classes = []
    for index, s in enumerate(scene.solids):
        key = GASIFIER_RATE_KEYS.get(s.name)
        if key is None:
            continue
        d_max = s.diameter_max_m if s.diameter_max_m is not None else s.diameter_m
        classes.append(FeedClass(s.name, index, float(getattr(g, key)), derived.parcel_diameter_m(s),
                                 RosinRammler(s.diameter_m, d_max, spread),
                                 derived.solid_material(scene, s).density_kg_m3, float(g.feed_T_K)))
    return Feed(tuple(classes), region, seed)


def check_region_in_geometry(region: FeedRegion, geometry):
    """Refuse a feed region outside a scene geometry, placed as the DEM walls place it (z up, floor at z = 0):
    box [Lx, Ly, Lz] from the origin; cylinder [d, h] and shaft [d_bottom, d_top, h] about the z axis, the
    shaft's diameter linear in height."""
    size = [float(v) for v in geometry.size_m]
    if geometry.shape == "box":
        region.check_inside((0.0, 0.0, 0.0), size)
        return
    if geometry.shape == "cylinder":
        d, h = size
        region.check_inside((-0.5 * d, -0.5 * d, 0.0), (0.5 * d, 0.5 * d, h), lambda z: 0.5 * d)
        return
    if geometry.shape == "shaft":
        d0, d1, h = size
        half = 0.5 * max(d0, d1)
        region.check_inside((-half, -half, 0.0), (half, half, h), lambda z: 0.5 * (d0 + (d1 - d0) * z / h))
        return
    raise ConfigError(f"geometry.shape = {geometry.shape!r} has no feed region check; allowed: box, cylinder, shaft")
