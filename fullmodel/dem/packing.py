"""Packings: insertion on a lattice, pour-and-settle layer by layer, save and load.

The thesis builds its beds S1-S3 (§5.3, Table 5.3) by injecting the particles of
the bottom layer, letting them settle, then the middle layer above it, then the
top layer. `pour_and_settle` does the same for a scene with a [bed] section:
each layer's particles start at rest on a close-packed lattice (random slot
choice and jitter from the seed) above the bed so far, fall, and settle until
the kinetic energy is below `ke_ratio` times the energy the particles would
lose falling one diameter (after at least the free-fall time of the drop).

With the thesis's Coulomb friction (Eq. 26, no static branch) a bed that has
stopped by that criterion is not static: it keeps compacting by creep for tens
of seconds, slower for larger parcels (benchmarks/results/dem_packing_study.md).
The thesis ran its beds for 70 s "to a pseudo-steady state" (§5.3); `compact`
does the same after the last layer, and stops early once the height of the
bed's solid centroid has changed less than a given fraction over a window.

Counts per layer: the class count of the scene split over the layers of that
class in proportion to their heights (thesis §5.3: counts from a void fraction
of 0.325 and the layer volumes).
"""

from __future__ import annotations

import json
import math
import numbers

import numpy as np

from cdmelt.toolkit import derived
from cdmelt.toolkit.errors import ConfigError, SolverDivergedError

from .engine import Engine
from .particles import SOFTENING_ARRAYS, STATE_ARRAYS, Particles
from .walls import Cylinder, Plane

PACKING_FORMAT = "cdmelt-dem-packing-1"

#: Particle arrays that only the fluid coupling fills; a packing without them reads them as zeros.
COUPLING_ARRAYS = ("F_fluid_N", "rho_fluid_kg_m3", "drag_coef_kg_s", "u_fluid_m_s")


def hcp_lattice_in_cylinder(radius_m, z_min_m, z_max_m, spacing_m, centre_m=(0.0, 0.0)):
    """Points of a hexagonal close-packed lattice of the given spacing whose
    centres lie within `radius_m` of the axis and in [z_min_m, z_max_m] (k, 3) [m]."""
    a = float(spacing_m)
    dz = a * math.sqrt(2.0 / 3.0)
    n_side = int(radius_m / a) + 2
    i, j = np.meshgrid(np.arange(-n_side, n_side + 1), np.arange(-2 * n_side, 2 * n_side + 1), indexing="ij")
    base = np.stack([a * (i + 0.5 * (j % 2)), a * (math.sqrt(3.0) / 2.0) * j], axis=-1).reshape(-1, 2)
    points = []
    for layer, z in enumerate(np.arange(z_min_m, z_max_m + 1e-12, dz)):
        shift = np.array([0.5 * a, a / (2.0 * math.sqrt(3.0))]) * (layer % 2)
        xy = base + shift
        inside = np.hypot(xy[:, 0], xy[:, 1]) <= radius_m
        points.append(np.column_stack([xy[inside] + np.asarray(centre_m), np.full(inside.sum(), z)]))
    return np.concatenate(points) if points else np.zeros((0, 3))


def lattice_insertion(diameters_m, radius_m, z_min_m, rng, gap=0.05, centre_m=(0.0, 0.0), z_max_m=None):
    """Non-overlapping start positions for spheres of the given diameters in a
    vertical cylinder (centres within radius_m - d_max/2 of the axis).

    Slots of a close-packed lattice of spacing d_max (1 + gap) are filled from the
    bottom up (or drawn at random below `z_max_m` when it is given); each sphere
    is jittered within its slot by up to half the spare room. Returns (k, 3) [m].
    """
    d = np.asarray(diameters_m, dtype=float)
    d_max = float(d.max())
    spacing = d_max * (1.0 + gap)
    r_free = radius_m - 0.5 * d_max
    if r_free < 0:
        raise ConfigError(f"radius_m = {radius_m!r} is smaller than the largest particle radius {0.5 * d_max!r}")
    dz = spacing * math.sqrt(2.0 / 3.0)
    z0 = z_min_m + 0.5 * d_max
    if z_max_m is None:
        pair = len(hcp_lattice_in_cylinder(r_free, z0, z0 + 1.5 * dz, spacing, centre_m))  # two layers
        top = z0 + (2 * int(math.ceil(len(d) / max(pair, 1))) + 1) * dz
    else:
        top = z_max_m
    slots = hcp_lattice_in_cylinder(r_free, z0, top, spacing, centre_m)
    if len(slots) < len(d):
        raise ConfigError(f"{len(d)} particles do not fit into {len(slots)} lattice slots up to z = {top!r} m")
    if z_max_m is None:
        chosen = slots[np.argsort(slots[:, 2], kind="stable")][: len(d)]
        rng.shuffle(chosen)  # which particle (size) goes into which slot
    else:
        chosen = slots[rng.choice(len(slots), size=len(d), replace=False)]
    room = 0.5 * (spacing - d)[:, None]
    jitter = rng.uniform(-1.0, 1.0, size=(len(d), 3)) * room / math.sqrt(3.0)
    jitter[:, 2] = np.abs(jitter[:, 2])
    return chosen + jitter


def layer_counts(scene):
    """Particles per bed layer: each class count split over its layers by height."""
    layers = scene.bed.layers
    counts = [0] * len(layers)
    for s in scene.solids:
        idx = [k for k, layer in enumerate(layers) if layer.solid == s.name]
        if not idx:
            continue
        h = np.array([layers[k].height_m for k in idx])
        share = s.count * h / h.sum()
        whole = np.floor(share).astype(int)
        for k in np.argsort(-(share - whole), kind="stable")[: s.count - whole.sum()]:
            whole[k] += 1
        for k, c in zip(idx, whole):
            counts[k] = int(c)
    return counts


def settle(engine, ke_ratio=1e-4, min_time_s=0.0, max_time_s=20.0, check_every_s=0.05):
    """Run until the kinetic energy is below ke_ratio * sum(m g d) after min_time_s.

    Returns the simulated time spent [s]; raises SolverDivergedError if max_time_s
    passes first.
    """
    p = engine.p
    g = float(np.linalg.norm(engine.gravity))
    threshold = ke_ratio * float(np.sum(p.mass_kg * g * 2.0 * p.radius_m))
    t0 = engine.time_s
    chunk = max(int(round(check_every_s / engine.dt_s)), 1)
    while True:
        engine.run(chunk)
        elapsed = engine.time_s - t0
        ke = engine.kinetic_energy_J()
        if elapsed >= min_time_s and ke < threshold:
            return elapsed
        if elapsed >= max_time_s:
            raise SolverDivergedError(
                f"settling did not finish in {max_time_s} s: kinetic energy {ke:.3g} J above the threshold "
                f"{threshold:.3g} J (ke_ratio = {ke_ratio}) at step {engine.step_count}")


def solid_centroid_height_m(particles):
    """Height of the centre of the solid volume [m] (a parcel counts with its N_p constituents)."""
    vol = particles.volume_m3
    return float(np.sum(vol * particles.x[:, 2]) / np.sum(vol))


def contact_statistics(particles):
    """Overlaps and coordination of a packing (particle-particle contacts only).

    Returns a dict: `contacts` (pairs that overlap), `coordination` (2 contacts / N [-]),
    `mean_overlap_over_radius` and `max_overlap_over_radius` (overlap over the smaller
    contact radius of the pair [-]). How far a bed is compressed by its own weight:
    under Sakai scaling (thesis §5.3) a bed of equal parcels has a relative overlap about
    N_p^(2/3) times smaller than the same bed of particles (tests/test_dem_packing_io.py,
    the stack test; measured S1/S3 2.1-2.4, dem_packing_study.md §7).
    """
    from scipy.spatial import cKDTree

    r = particles.radius_m
    pairs = cKDTree(particles.x).query_pairs(2.0 * float(r.max()), output_type="ndarray")
    i, j = pairs[:, 0], pairs[:, 1]
    overlap = r[i] + r[j] - np.linalg.norm(particles.x[i] - particles.x[j], axis=1)
    touching = overlap > 0
    relative = overlap[touching] / np.minimum(r[i], r[j])[touching]
    return {"contacts": int(touching.sum()), "coordination": 2.0 * float(touching.sum()) / len(r),
            "mean_overlap_over_radius": float(relative.mean()) if relative.size else 0.0,
            "max_overlap_over_radius": float(relative.max()) if relative.size else 0.0}


def compact(engine, until_s, window_s=10.0, rel_change=1e-3, check_every_s=1.0, log=None):
    """Run the settled bed on until `until_s` simulated seconds, or until it stops compacting.

    The bed has stopped compacting when the solid centroid height changed by less
    than `rel_change` of itself over the last `window_s`. Returns the list of
    (time [s], centroid height [m]) samples taken every `check_every_s`.
    """
    if window_s <= 0 or check_every_s <= 0:
        raise ConfigError(f"window_s = {window_s}, check_every_s = {check_every_s}; both must be > 0")
    chunk = max(int(round(check_every_s / engine.dt_s)), 1)
    history = [(engine.time_s, solid_centroid_height_m(engine.p))]
    lag = max(int(round(window_s / check_every_s)), 1)
    while engine.time_s < until_s - 0.5 * engine.dt_s:
        engine.run(min(chunk, max(int(round((until_s - engine.time_s) / engine.dt_s)), 1)))
        history.append((engine.time_s, solid_centroid_height_m(engine.p)))
        if len(history) > lag:
            z_then, z_now = history[-1 - lag][1], history[-1][1]
            if abs(z_now - z_then) < rel_change * z_now:
                break
        if log and len(history) % 10 == 0:
            log(f"compacting: t = {engine.time_s:.1f} s, solid centroid at {history[-1][1]:.5f} m")
    return history


def pour_and_settle(scene, seed=0, ke_ratio=1e-4, max_time_per_layer_s=20.0, engine_options=None, log=None,
                    gap=0.3, compact_until_s=None, compact_window_s=10.0, compact_rel_change=1e-3):
    """Build the layered bed of a scene (thesis §5.3): pour each layer, let it settle.

    Parameters
    ----------
    scene : toolkit.scene.Scene
        A scene with [bed] layers, [[contacts]], [dem] and a cylinder geometry.
    seed : int
        Seed of the insertion (slot choice, sizes to slots, jitter).
    ke_ratio : float
        Settling criterion, see `settle`.
    max_time_per_layer_s : float
        Simulated time allowed per layer [s].
    engine_options : dict, optional
        Passed to `Engine` (skin_m, tangential, ...).
    log : callable, optional
        Called with one line per layer.
    gap : float
        Lattice spacing of the insertion over the largest diameter, minus one: 0.3
        starts a layer at a solid fraction of about 0.34, so that it falls and
        rearranges rather than starting close-packed.
    compact_until_s : float, optional
        After the last layer, run on (`compact`) to this simulated time [s] or
        until the bed stops compacting (the thesis: 70 s); None = stop at the
        kinetic-energy criterion of the last layer.
    compact_window_s, compact_rel_change : float
        The stop criterion of `compact`.

    Returns
    -------
    engine : Engine
        The engine holding the settled particles.
    layer_of_pid : ndarray of int
        Bed layer of each particle, indexed by pid.
    """
    if scene.bed is None or scene.geometry is None or scene.geometry.shape != "cylinder":
        raise ConfigError("pour_and_settle needs a scene with [bed] layers and a cylinder [geometry]")
    rng = np.random.default_rng(seed)
    radius = 0.5 * scene.bed.diameter_m
    walls = [Plane((0.0, 0.0, 0.0), (0.0, 0.0, 1.0)), Cylinder(radius, 0.0, 100.0)]
    names = [s.name for s in scene.solids]
    particles = Particles()
    options = dict(engine_options or {})
    options.setdefault("skin_m", 0.25 * min(derived.parcel_diameter_m(s) for s in scene.solids))
    engine = Engine.from_scene(scene, particles, walls=walls, **options)
    layer_of_pid = []
    for k, (layer, count) in enumerate(zip(scene.bed.layers, layer_counts(scene))):
        sc = scene.solid_class(layer.solid)
        n_p = derived.parcel_factor(sc)
        rho = derived.solid_material(scene, sc).density_kg_m3
        d_parcel = derived.parcel_diameter_m(sc)
        top = float(np.max(particles.x[:, 2] + particles.radius_m)) if len(particles) else 0.0
        x = lattice_insertion(np.full(count, d_parcel), radius, top + 0.5 * d_parcel, rng, gap=gap)
        engine.add(x, sc.diameter_m, rho, names.index(sc.name), n_p=n_p, T_K=sc.T_initial_K)
        layer_of_pid += [k] * count
        drop = float(x[:, 2].max())
        t = settle(engine, ke_ratio, min_time_s=math.sqrt(2.0 * drop / 9.81),
                   max_time_s=max_time_per_layer_s)
        if log:
            log(f"layer {k} ({layer.solid}, {count} particles, N_p {n_p:.3g}): settled in {t:.2f} s "
                f"at step {engine.step_count}")
    if compact_until_s is not None:
        history = compact(engine, compact_until_s, compact_window_s, compact_rel_change, log=log)
        if log:
            log(f"compacted to t = {engine.time_s:.1f} s: solid centroid {history[0][1]:.5f} -> {history[-1][1]:.5f} m")
    return engine, np.array(layer_of_pid, dtype=np.int64)


def save_packing(path, particles, metadata=None, **arrays):
    """Write a packing (all particle arrays, extra arrays, JSON metadata) to .npz."""
    meta = {"format": PACKING_FORMAT, **(metadata or {})}
    data = {name: getattr(particles, name) for name in STATE_ARRAYS}
    data.update({f"extra_{k}": np.asarray(v) for k, v in arrays.items()})
    np.savez_compressed(path, metadata=np.array(json.dumps(meta)), next_pid=np.array(particles._next_pid), **data)


def load_packing(path):
    """Read a packing written by `save_packing`: (Particles, metadata dict, extra arrays dict)."""
    with np.load(path, allow_pickle=False) as f:
        meta = json.loads(str(f["metadata"]))
        if meta.get("format") != PACKING_FORMAT:
            raise ConfigError(f"{path}: format {meta.get('format')!r} is not {PACKING_FORMAT!r}")
        p = Particles()
        n = f["pid"].shape[0]
        for name in STATE_ARRAYS:
            if name in f.files:
                setattr(p, name, f[name].copy())
            elif name in COUPLING_ARRAYS + SOFTENING_ARRAYS:  # saved before these existed: no fluid, no softening
                setattr(p, name, np.zeros((n,) + getattr(p, name).shape[1:]))
            else:
                raise ConfigError(f"{path}: the packing has no array {name!r}")
        p._next_pid = int(f["next_pid"])
        p._update_derived()
        extra = {k[len("extra_"):]: f[k].copy() for k in f.files if k.startswith("extra_")}
    return p, meta, extra


def slab_volumes(z_centre_m, radius_m, edges_m):
    """Volume of each sphere inside each horizontal slab between `edges_m`, (N, B) [m3].

    Exact: the integral of pi (r^2 - u^2) du over the slab part of the sphere.
    """
    u = np.clip(edges_m[None, :] - z_centre_m[:, None], -radius_m[:, None], radius_m[:, None])
    cumulative = np.pi * (radius_m[:, None] ** 2 * u - u**3 / 3.0)
    return np.diff(cumulative, axis=1)


def layer_structure(particles, layer_of_particle, column_area_m2, bin_m=0.002):
    """Interface heights and solid fractions of a layered bed.

    The interface between layers k and k+1 is their equal-volume dividing surface:
    the height z* at which the solid volume of layer k above z* equals that of
    layer k + 1 below it, i.e. at which layers k and k + 1 together hold the volume
    of layer k below z* (linear interpolation of the exact cumulative volumes
    between bins). For a sharp interface it is where one layer ends and the next
    begins; where the layers mix (thesis set-up S2: 11 mm wax sifts into the voids
    of 28 mm glass parcels) the upper layer's volume below the crossing of the
    profiles counts too, so z* depends on how much of it is there, not on where the
    profiles cross. Across an empty gap between the layers z* is the bin edge at
    or below the upper layer's bottom. `crossings_m` gives, for comparison, the
    height where the profile of layer k + 1 first exceeds that of layer k. The bed
    top is where the total solid fraction falls below half its mean over the bed.

    Returns a dict with `interfaces_m`, `crossings_m`, `top_m`, `solid_volume_m3`
    per layer and `solid_fraction` per layer (its solid volume over the column
    volume between its interfaces).
    """
    z = particles.x[:, 2]
    r = particles.radius_m
    edges = np.arange(math.floor(float(np.min(z - r)) / bin_m) * bin_m, float(np.max(z + r)) + 2 * bin_m, bin_m)
    vol = slab_volumes(z, r, edges)  # a parcel's sphere holds its N_p constituents' volume
    n_layers = int(layer_of_particle.max()) + 1
    empty = [k for k in range(n_layers) if not np.any(layer_of_particle == k)]
    if empty:
        raise ConfigError(f"layer_of_particle: layers {empty} hold no particle (layers 0..{n_layers - 1})")
    profile = np.stack([vol[layer_of_particle == k].sum(axis=0) for k in range(n_layers)])
    centres = 0.5 * (edges[1:] + edges[:-1])
    fraction = profile.sum(axis=0) / (column_area_m2 * bin_m)
    interfaces, crossings = [], []
    for k in range(n_layers - 1):
        below_next = np.concatenate([[0.0], np.cumsum(profile[k + 1])])  # layer k+1 below each edge
        above_this = profile[k].sum() - np.concatenate([[0.0], np.cumsum(profile[k])])  # layer k above
        excess = below_next - above_this  # non-decreasing, from -V_k to +V_(k+1)
        b = int(np.argmax(excess > 0))
        interfaces.append(float(edges[b - 1] + bin_m * (-excess[b - 1]) / (excess[b] - excess[b - 1])))
        diff = profile[k + 1] - profile[k]
        start = int(np.argmax(profile[k] > 0))
        c = int(np.flatnonzero(diff[start:] > 0)[0]) + start
        z0, z1, d0, d1 = centres[c - 1], centres[c], diff[c - 1], diff[c]
        crossings.append(float(z0 + (z1 - z0) * (-d0) / (d1 - d0)))
    bulk = fraction[(centres > 0.02) & (centres < (interfaces[-1] if interfaces else centres[-1] / 2))].mean() \
        if interfaces else fraction.max()
    top_bin = int(np.flatnonzero(fraction > 0.5 * bulk)[-1])
    z0, z1, f0, f1 = centres[top_bin], centres[top_bin + 1], fraction[top_bin], fraction[top_bin + 1]
    top = float(z0 + (z1 - z0) * (f0 - 0.5 * bulk) / (f0 - f1))
    bounds = [0.0] + interfaces + [top]
    solid = [float(profile[k].sum()) for k in range(n_layers)]
    return {"interfaces_m": interfaces, "crossings_m": crossings, "top_m": top, "solid_volume_m3": solid,
            "solid_fraction": [solid[k] / (column_area_m2 * (bounds[k + 1] - bounds[k])) for k in range(n_layers)]}


def load_stiffened_scene(path, spring_factor=1.0):
    """A scene with every [[contacts]] spring constant times `spring_factor` (checked as loaded).

    The DEM step is kept, so the scene's own check refuses a factor that leaves fewer
    than `toolkit.contact.MIN_STEPS_PER_COLLISION` steps in a collision.
    """
    from cdmelt.toolkit.scene import load_scene

    if isinstance(spring_factor, bool) or not (isinstance(spring_factor, numbers.Real) and spring_factor > 0
                                                and math.isfinite(spring_factor)):
        raise ConfigError(f"spring_factor = {spring_factor!r} is outside the allowed range (0, inf)")
    scene = load_scene(path)
    if spring_factor == 1.0:
        return scene
    return load_scene(path, [f"contacts.{i}.spring_N_m={float(c.spring_N_m * spring_factor)!r}"
                             for i, c in enumerate(scene.contacts)])


def run_s123(out_json=None, seed=0, ke_ratio=1e-4, log=print, compact_until_s=70.0, packing_dir=None,
             spring_factor=1.0):
    """Pour and settle the thesis set-ups S1, S2, S3 (§5.3, Table 5.3) and measure them.

    Each bed is compacted to the thesis's 70 s (or until it stops compacting), see `compact`.
    With `packing_dir`, each settled bed is saved there as NAME.npz (`save_packing`, with
    the layer of each particle as the extra array 'layer'). `spring_factor` multiplies
    every spring constant of the scenes (`load_stiffened_scene`): with the thesis's springs
    (1) the weight of the column compresses the particle bed S1 about N_p^(2/3) times more,
    relative to the size, than the Sakai-scaled parcel bed S3 (measured 2.1-2.4) and S3
    stands 8.2 % above S1; at 8 it is within 5 % (dem_packing_study.md §7).

    Returns {scene name: layer_structure(...) plus counts and simulated time}; with
    `out_json`, also writes it there.
    """
    from pathlib import Path

    cases = Path(__file__).resolve().parents[2] / "validation" / "cases"
    results = {}
    for name in ("packing_S3", "packing_S2", "packing_S1"):
        scene = load_stiffened_scene(cases / f"{name}.toml", spring_factor)
        engine, layer_of_pid = pour_and_settle(scene, seed=seed, ke_ratio=ke_ratio, log=log,
                                               compact_until_s=compact_until_s)
        p = engine.p
        res = layer_structure(p, layer_of_pid[p.pid], math.pi * (0.5 * scene.bed.diameter_m) ** 2)
        res.update({"particles": len(p), "simulated_s": engine.time_s, "dt_s": engine.dt_s,
                    "steps": engine.step_count, "spring_factor": spring_factor, "seed": seed,
                    **contact_statistics(p)})
        results[name] = res
        if packing_dir is not None:
            save_packing(Path(packing_dir) / f"{name}.npz", p, metadata={"scene": name, **res},
                         layer=layer_of_pid[p.pid])
        if log:
            log(f"{name}: {json.dumps(res)}")
        if out_json is not None:
            Path(out_json).write_text(json.dumps(results, indent=1))
    return results
