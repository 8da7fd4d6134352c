"""Scene -> everything a full-model run starts from: grid, fluid phase, particles, DEM engine.

- Grid: the scene's box (corner at the origin) or cylinder (axis z through the origin, the
  outside masked), ``round(L / grid.cell_size_m)`` cells per axis (at least one), so the cell
  edge is the nearest that divides each length (`FullSetup.cell_size_m` reports it).
- Patches: inlet on the '-' side of ``geometry.flow_axis`` at ``fluid.velocity_m_s`` and
  ``fluid.T_K``, outlet (p = 0) on the '+' side, walls elsewhere. The fluid enters clear
  (alpha = 1 on the inlet faces, `fluids.PhaseInlet`), so the scene's speed is the superficial
  one even where particles touch the inlet (the floating bed fills the channel from x = 0).
- Fluid phase: constant properties of the scene's fluid at the inlet temperature.
- Gravity acts on the particles with buoyancy (m g (1 - rho_f / rho), thesis Eq. 16, 18) and
  not in the fluid momentum: the pressure is the one above hydrostatic, and the fluid's
  alpha_f rho_f g plus the particles' buoyancy alpha_s rho_f g make the hydrostatic gradient.
- Particles: a ``single_particle`` scene holds each particle fixed at its ``position_m`` or at
  the domain centre (thesis §4.2.1: the sphere is injected at the centre and its velocity held
  at zero); a ``packed_bed`` scene releases the spheres on a lattice in still fluid and lets
  them settle with buoyancy (thesis §4.3.1: floating ice rises against the top, sinking solids
  fall to the bottom), in a DEM box extended away from the side they settle on so the lattice
  fits, with the friction ``dem.settle_friction`` (the contacts' own when not given; the ice scenes
  set 0, ASSUMED: with the scene's 0.3 a settled bed of the thesis's 231 ice spheres is too loose
  for its 100 mm channel). The settled packing is saved and reused (`packing_key`). A layered bed (several [[bed.layers]], the
  wax bed of §5.2-5.3) is poured layer by layer in the scene's cylinder with the scene's contacts
  (friction included) and compacted for ``bed.packing_time_s`` (thesis: 70 s), as S1-S3 are built
  (`dem.packing.pour_and_settle`), then saved and reused the same way.
- DEM: the scene's contacts and step, walls on all six faces of the box (the bed is held in the
  test section; the thesis's geometry keeps the particles inside it).

Three fluids (thesis §3.2.1, chapter 5). When the melt is not the fluid's substance (wax in air;
``physics.liquid_phase`` 'auto'), or the scene switches ``liquid_phase = 'on'``, the melt is a
second Eulerian phase: phase 0 the gas (primary), phase 1 the liquid (``scene.liquid``, e.g.
'wax_liquid': Table 5.1 density, cp, k and mu(T)). Then gravity acts in the fluid momentum (the
liquid trickles down, the pressure is the full one), drag is pairwise Gidaspow: gas-solid on the
particles (DEM), liquid-solid on the faces by the solver (``particle_drag``), gas-liquid with the
droplets of Eq. 51 (`fluids.gas_liquid_drag`); gas-liquid heat Eq. 52-53; no liquid-solid heat
(§3.2 assumption ii) unless ``physics.liquid_solid_heat`` (`heat_sources`). The liquid is removed in
the cells whose centre lies below ``bed.liquid_outlet_height_m`` above the bottom (scenes without a
[bed]: the thesis's 0.03 m, §5.2.1).
The melting-law offset c0 of a melting class is then on the liquid's cp (the melt joins the liquid).
"""

from __future__ import annotations

import hashlib
import json
import math
import os
from dataclasses import asdict, dataclass, replace
from pathlib import Path

import numpy as np

from cdmelt.toolkit import derived, materials
from cdmelt.toolkit.errors import ConfigError, ModelNotAvailableError
from cdmelt.toolkit.plan import FLUID_SUBSTANCE, MELT_SUBSTANCE, melting_law

from .dem import Engine, Particles
from .dem.packing import load_packing, pour_and_settle, save_packing, settle
from .dem.walls import Cylinder, Plane
from .fluids import (FluidPhase, FluidSolver, FlowState, LiquidOutlet, PhaseInlet, PhasePair, SolverSettings,
                     gas_liquid_drag, gas_liquid_heat)
from .fluids.viscosity import PHASE_VISCOSITY
from .grid import AXES, Grid, Patch, cylinder_mask

#: Where settled packings are kept between runs (override with CDMELT_PACKING_CACHE).
PACKING_CACHE = Path(os.environ.get("CDMELT_PACKING_CACHE", Path.home() / ".cache" / "cdmelt" / "packings"))

LAW_IDS = {"inert": 0, "isothermal": 1, "nonisothermal": 2}
#: Liquid removed below this height when the scene has no [bed] (thesis §5.2.1: cells below y = 0.03 m).
LIQUID_OUTLET_HEIGHT_M = 0.03
GAS, LIQUID = 0, 1


@dataclass(frozen=True)
class SolidLaws:
    """Per-class constants of the melting laws (index = class index of the particles).

    ``melt_offset_J_kg`` is c0 = L + (c_p,s - c_p,f)(T_s - T_ref): the solid's enthalpy on the
    solid reference minus c0 per kg is its enthalpy on the fluid's (liquid) reference, so a
    melt leaving at the solidus enters the fluid as liquid at that temperature with exactly the
    energy the solid lost (see `melt`).
    """

    density_kg_m3: np.ndarray
    cp_J_kgK: np.ndarray
    latent_J_kg: np.ndarray
    T_solidus_K: np.ndarray
    T_liquidus_K: np.ndarray
    law: np.ndarray
    melt_offset_J_kg: np.ndarray


@dataclass
class FullSetup:
    """What `driver.run_scene` starts from."""

    scene: object
    grid: Grid
    phase: FluidPhase          # the fluid (one phase) or the gas (phase 0 of three fluids)
    liquid: FluidPhase | None  # the melt's own phase (phase 1), None with one fluid phase
    solver: FluidSolver
    state: FlowState
    particles: Particles
    engine: Engine | None      # None: particles held fixed
    laws: SolidLaws
    dt_fluid_s: float
    dt_dem_s: float
    n_sub: int                 # DEM steps per fluid step
    n_melt: int                # steps of the melting laws per fluid step, of dt_melt_s each
    dt_melt_s: float
    n_window: int              # DEM steps per quasi-static window (n_sub: none)
    cell_size_m: tuple[float, float, float]
    packing_info: dict
    layer_of_pid: np.ndarray | None = None   # bed layer of each particle (by pid) of a layered bed


def box_of(scene) -> tuple[tuple[float, float, float], tuple[float, float, float]]:
    """Origin and edge lengths of the fluid box of a scene's geometry [m]."""
    g = scene.geometry
    if g is None:
        raise ConfigError("the full model needs a [geometry] section (box [Lx, Ly, Lz] or cylinder [d, h]); "
                          "the single ice sphere of thesis §4.2.1 sits in a box of [0.5, 0.152, 0.13] m")
    if g.shape == "box":
        if len(g.size_m) != 3:
            raise ConfigError(f"geometry.size_m = {g.size_m} for a box; need [Lx, Ly, Lz]")
        return (0.0, 0.0, 0.0), tuple(float(v) for v in g.size_m)
    if g.shape == "cylinder":
        if len(g.size_m) != 2:
            raise ConfigError(f"geometry.size_m = {g.size_m} for a cylinder; need [diameter, height]")
        d, h = (float(v) for v in g.size_m)
        return (-0.5 * d, -0.5 * d, 0.0), (d, d, h)
    raise ConfigError(f"geometry.shape = {g.shape!r}: the full model builds 'box' and 'cylinder' domains")


def build_grid(scene) -> Grid:
    """The fluid grid of a scene (see the module docstring)."""
    if scene.grid is None:
        raise ConfigError("the full model needs a [grid] section with cell_size_m")
    origin, lengths = box_of(scene)
    shape = tuple(max(1, int(round(L / scene.grid.cell_size_m))) for L in lengths)
    axis = AXES.index(scene.geometry.flow_axis)
    T_in = scene.fluid.T_K
    patches = {f"{AXES[axis]}-": Patch("inlet", velocity_m_s=scene.fluid.velocity_m_s, T_K=T_in),
               f"{AXES[axis]}+": Patch("outlet", T_K=T_in, backflow=scene.fluid.outlet_backflow)}
    grid = Grid(shape, lengths, origin, patches)
    if scene.geometry.shape == "cylinder":
        if axis != 2:
            raise ConfigError(f"geometry.flow_axis = {scene.geometry.flow_axis!r}: a cylinder flows along 'z'")
        grid.solid_mask = cylinder_mask(grid, lengths[0], axis=2, center_m=(0.0, 0.0))
    return grid


def fluid_phase(scene) -> FluidPhase:
    """Constant properties of the scene's fluid at the inlet temperature."""
    f = derived.fluid_state(scene)
    return FluidPhase(scene.fluid.material, f.density_kg_m3, f.viscosity_Pa_s, f.cp_J_kgK, f.conductivity_W_mK)


def solid_laws(scene, phase: FluidPhase) -> SolidLaws:
    """Melting-law constants per solid class, as the reduced models take them (`reduced.single`);
    ``phase`` is the one the melt joins (its cp sets the offset c0)."""
    rows = []
    for s in scene.solids:
        mat = derived.solid_material(scene, s)
        law = melting_law(scene, s)
        latent = (mat.latent_heat_J_kg or 0.0) if scene.physics.latent_heat else 0.0
        T_s = mat.T_solidus_K if mat.T_solidus_K is not None else np.inf
        T_l = mat.T_liquidus_K if mat.T_liquidus_K is not None else np.inf
        c0 = latent + (mat.cp_J_kgK - phase.cp_J_kgK) * (T_s - materials.T_REF_K) if law != "inert" else 0.0
        rows.append((mat.density_kg_m3, mat.cp_J_kgK, latent, T_s, T_l, LAW_IDS[law], c0))
    cols = list(zip(*rows))
    return SolidLaws(*(np.array(c, dtype=np.int64 if k == 5 else float) for k, c in enumerate(cols)))


def sub_steps(dt_fluid_s: float, dt_dem_s: float, key: str = "dem.dt_s", whole: str = "numerics.dt_s") -> int:
    """Steps of ``dt_dem_s`` in ``dt_fluid_s``, which it must divide (``key`` and ``whole`` name the two)."""
    n = int(round(dt_fluid_s / dt_dem_s))
    if n < 1 or abs(n * dt_dem_s - dt_fluid_s) > 1e-9 * dt_fluid_s:
        raise ConfigError(f"{key} = {dt_dem_s} s does not divide {whole} = {dt_fluid_s} s: "
                          f"{dt_fluid_s / dt_dem_s:.6g} steps; choose {whole} / integer")
    return n


def melt_sub_steps(scene, dt_fluid_s: float, dt_dem_s: float) -> tuple[int, float]:
    """Steps of the melting laws per fluid step and their length [s] (``numerics.melt_dt_s``, default the
    DEM step)."""
    dt_melt = scene.numerics.melt_dt_s or dt_dem_s
    return sub_steps(dt_fluid_s, dt_melt, "numerics.melt_dt_s"), dt_melt


def dem_window_steps(scene, n_sub: int, dt_dem_s: float) -> int:
    """DEM steps per quasi-static window (``dem.quasi_static_window_s``; none: the whole fluid step)."""
    window = scene.dem.quasi_static_window_s if scene.dem is not None else None
    if window is None:
        return n_sub
    if window > n_sub * dt_dem_s:
        raise ConfigError(f"dem.quasi_static_window_s = {window} s exceeds numerics.dt_s = {n_sub * dt_dem_s} s; "
                          f"allowed: a divisor of the fluid step")
    sub_steps(n_sub * dt_dem_s, window, "dem.quasi_static_window_s")
    return sub_steps(window, dt_dem_s, "dem.dt_s", "dem.quasi_static_window_s")


def box_walls(lo, hi) -> list:
    """Six planes enclosing [lo, hi] (normals into the box)."""
    walls = []
    for a in range(3):
        n = [0.0, 0.0, 0.0]
        n[a] = 1.0
        walls.append(Plane(tuple(lo), tuple(n)))
        n[a] = -1.0
        walls.append(Plane(tuple(hi), tuple(n)))
    return walls


def dem_walls(scene, lo, hi) -> list:
    if scene.geometry.shape == "cylinder":
        return [Plane((0.0, 0.0, lo[2]), (0.0, 0.0, 1.0)), Plane((0.0, 0.0, hi[2]), (0.0, 0.0, -1.0)),
                Cylinder(0.5 * scene.geometry.size_m[0], lo[2] - 1.0, hi[2] + 1.0)]
    return box_walls(lo, hi)


#: DEM keys that act during a run only, not while a bed is poured and settled.
RUN_ONLY_DEM_KEYS = ("quasi_static_window_s", "rest_displacement_m")


def packing_key(scene, seed: int) -> str:
    """Hash of everything the settled packing depends on (not the DEM keys of the run only, nor the
    classes' softening laws)."""
    dem = {k: v for k, v in asdict(scene.dem).items() if k not in RUN_ONLY_DEM_KEYS}
    # the softening law acts during a run only (the pour and the settling are below its onset or without it)
    parts = {"solids": [{**asdict(s), "softening": None} for s in scene.solids],
             "contacts": [asdict(c) for c in scene.contacts],
             "dem": dem, "geometry": asdict(scene.geometry), "fluid": scene.fluid.material,
             "fluid_props": scene.fluid.properties, "g": scene.physics.gravity_m_s2, "seed": seed,
             "version": 1}
    return hashlib.sha256(json.dumps(parts, sort_keys=True, default=str).encode()).hexdigest()[:16]


def lattice_in_box(n: int, diameter_m: float, lo, hi, from_top: bool, rng, gap: float = 0.05) -> np.ndarray:
    """``n`` sphere centres on a cubic lattice of spacing d (1 + gap) in [lo, hi], filled layer by
    layer from the top (or bottom), jittered within the spare room. Raises if they do not fit."""
    s = diameter_m * (1.0 + gap)
    lo, hi = np.asarray(lo, float), np.asarray(hi, float)
    counts = np.floor((hi - lo - diameter_m) / s).astype(int) + 1
    if np.any(counts < 1):
        raise ConfigError(f"a sphere of {diameter_m} m does not fit into the box {hi - lo} m")
    per_layer = counts[0] * counts[1]
    layers = math.ceil(n / per_layer)
    if layers > counts[2]:
        raise ConfigError(f"{n} spheres of {diameter_m} m need {layers} lattice layers; the box holds {counts[2]}")
    i, j, k = np.meshgrid(np.arange(counts[0]), np.arange(counts[1]), np.arange(layers), indexing="ij")
    k = k.ravel()
    z = hi[2] - 0.5 * diameter_m - k * s if from_top else lo[2] + 0.5 * diameter_m + k * s
    pts = np.column_stack([lo[0] + 0.5 * diameter_m + i.ravel() * s, lo[1] + 0.5 * diameter_m + j.ravel() * s, z])
    pts = pts[np.argsort(k, kind="stable")][:n]
    pts += rng.uniform(-0.5, 0.5, size=pts.shape) * 0.5 * gap * diameter_m
    return pts


def _class_arrays(scene):
    """Per class: constituent diameter, density, N_p, class index, initial T, count."""
    out = []
    for k, s in enumerate(scene.solids):
        out.append((s.diameter_m, derived.solid_material(scene, s).density_kg_m3, derived.parcel_factor(s), k,
                    s.T_initial_K, s.count))
    return out


def fixed_particles(scene, lo, hi) -> Particles:
    """Single-particle scenes: each particle at its position_m, or at the domain centre."""
    p = Particles()
    centre = 0.5 * (np.asarray(lo) + np.asarray(hi))
    for (d, rho, n_p, k, T0, count), s in zip(_class_arrays(scene), scene.solids):
        x = np.asarray(s.position_m if s.position_m is not None else centre, float)
        p.add(np.tile(x, (count, 1)), d, rho, k, n_p=n_p, T_K=T0)
    return p


def settled_packing(scene, phase: FluidPhase, lo, hi, seed: int = 0, cache: Path | None = PACKING_CACHE,
                    log=None) -> tuple[Particles, dict]:
    """Release the bed's spheres in still fluid and let them settle with buoyancy (or load the
    packing settled before for the same scene and seed)."""
    key = packing_key(scene, seed)
    path = None if cache is None else Path(cache) / f"packing_{key}.npz"
    if path is not None and path.exists():
        p, meta, _ = load_packing(path)
        return p, {**meta, "path": str(path), "reused": True}
    classes = _class_arrays(scene)
    rho_f = phase.rho_kg_m3
    floating = [rho < rho_f for _, rho, *_ in classes]
    if len(set(floating)) > 1:
        raise ConfigError("the packed bed mixes floating and sinking classes; the full model settles one kind")
    up = floating[0]
    d_max = max(d * n_p ** (1 / 3) for d, _, n_p, *_ in classes)
    n_total = sum(c[-1] for c in classes)
    box = np.asarray(hi) - np.asarray(lo)
    per_layer = max(1, int((box[0] - d_max) // (1.05 * d_max) + 1) * int((box[1] - d_max) // (1.05 * d_max) + 1))
    room = (math.ceil(n_total / per_layer) + 1) * 1.05 * d_max
    ext_lo, ext_hi = np.array(lo, float), np.array(hi, float)
    if room > box[2]:
        if up:
            ext_lo[2] = hi[2] - room
        else:
            ext_hi[2] = lo[2] + room
    rng = np.random.default_rng(seed)
    p = Particles()
    x_all = lattice_in_box(n_total, d_max, ext_lo, ext_hi, from_top=up, rng=rng)
    rng.shuffle(x_all)
    start = 0
    for d, rho, n_p, k, T0, count in classes:
        p.add(x_all[start:start + count], d, rho, k, n_p=n_p, T_K=T0)
        start += count
    p.rho_fluid_kg_m3[:] = rho_f
    mu = scene.dem.settle_friction
    settling = scene if mu is None else replace(scene, contacts=tuple(replace(c, friction=mu) for c in scene.contacts))
    engine = Engine.from_scene(settling, p, walls=dem_walls(scene, ext_lo, ext_hi), gravity_m_s2=_gravity(scene))
    g_eff = scene.physics.gravity_m_s2 * abs(1.0 - rho_f / float(np.min(p.rho)))
    drop = float(ext_hi[2] - ext_lo[2])
    t = settle(engine, min_time_s=math.sqrt(2.0 * drop / max(g_eff, 1e-12)), max_time_s=60.0)
    p = engine.p
    inside = np.all((p.x >= np.asarray(lo)) & (p.x <= np.asarray(hi)), axis=1)
    if not inside.all():
        raise ConfigError(f"{np.count_nonzero(~inside)} of {len(p)} settled particles lie outside the fluid box "
                          f"{lo}..{hi} m: the bed does not fit the geometry")
    p.v[:] = 0.0
    p.omega[:] = 0.0
    meta = {"key": key, "seed": seed, "settle_time_s": t, "dem_steps": engine.step_count,
            "floating": bool(up), "top_m": float(np.max(p.x[:, 2] + p.radius_m)),
            "bottom_m": float(np.min(p.x[:, 2] - p.radius_m))}
    if log:
        log(f"packing: {len(p)} particles settled in {t:.2f} s ({'floating' if up else 'sinking'}), "
            f"bed from z = {meta['bottom_m']:.4f} to {meta['top_m']:.4f} m")
    if path is not None:
        path.parent.mkdir(parents=True, exist_ok=True)
        tmp = path.with_suffix(".tmp.npz")
        save_packing(tmp, p, meta)
        os.replace(tmp, path)
    return p, {**meta, "path": str(path) if path else "", "reused": False}


def layered_packing(scene, lo, hi, seed: int = 0, cache: Path | None = PACKING_CACHE,
                    log=None) -> tuple[Particles, dict, np.ndarray]:
    """Pour a layered bed ([[bed.layers]], thesis §5.3) layer by layer and compact it for
    ``bed.packing_time_s`` (`dem.packing.pour_and_settle`), or load the one poured before for
    the same scene and seed. Returns the particles, the packing's metadata and the bed layer of
    each particle (indexed by pid)."""
    key = packing_key(scene, seed) + f"-layered-{scene.bed.packing_time_s:g}"
    path = None if cache is None else Path(cache) / f"packing_{key}.npz"
    if path is not None and path.exists():
        p, meta, extra = load_packing(path)
        return p, {**meta, "path": str(path), "reused": True}, extra["layer_of_pid"]
    engine, layer_of_pid = pour_and_settle(scene, seed=seed, log=log, compact_until_s=scene.bed.packing_time_s)
    p = engine.p
    inside = np.all((p.x >= np.asarray(lo)) & (p.x <= np.asarray(hi)), axis=1)
    top_m = float(np.max(p.x[:, 2] + p.radius_m))
    if not inside.all() or top_m > hi[2]:
        raise ConfigError(f"the poured bed reaches z = {top_m:.4f} m ({np.count_nonzero(~inside)} of {len(p)} centres "
                          f"outside the fluid box); geometry.size_m height = {hi[2] - lo[2]:g} m: make the column "
                          f"taller than {top_m:.3f} m")
    p.v[:] = 0.0
    p.omega[:] = 0.0
    meta = {"key": key, "seed": seed, "settle_time_s": engine.time_s, "dem_steps": engine.step_count,
            "floating": False, "top_m": top_m, "bottom_m": float(np.min(p.x[:, 2] - p.radius_m)), "layered": True}
    if path is not None:
        path.parent.mkdir(parents=True, exist_ok=True)
        tmp = path.with_suffix(".tmp.npz")
        save_packing(tmp, p, meta, layer_of_pid=layer_of_pid)
        os.replace(tmp, path)
    return p, {**meta, "path": str(path) if path else "", "reused": False}, layer_of_pid


def _gravity(scene):
    return (0.0, 0.0, -scene.physics.gravity_m_s2)


def is_layered(scene) -> bool:
    """A packed bed built layer by layer: a [bed] with more than one [[bed.layers]] (thesis §5.3)."""
    return getattr(scene, "bed", None) is not None and len(scene.bed.layers) > 1


def needs_liquid_phase(scene) -> bool:
    """True when the melt is its own Eulerian phase (``physics.liquid_phase``; 'auto': a melting
    class whose melt is not the fluid's substance, as `toolkit.plan` decides)."""
    if scene.physics.liquid_phase != "auto":
        return scene.physics.liquid_phase == "on"
    fluid = FLUID_SUBSTANCE.get(scene.fluid.material, scene.fluid.material)
    return any(MELT_SUBSTANCE.get(s.material, s.material) != fluid
               for s in scene.solids if melting_law(scene, s) != "inert")


def check_melt_joins_fluid(scene):
    """One fluid phase: the melt must be the fluid's own substance (ice in water), else it needs a phase."""
    fluid = FLUID_SUBSTANCE.get(scene.fluid.material, scene.fluid.material)
    for s in scene.solids:
        if melting_law(scene, s) == "inert":
            continue
        melt = MELT_SUBSTANCE.get(s.material, s.material)
        if melt != fluid:
            raise ModelNotAvailableError(
                f"solid {s.name!r} melts into {melt}, not the fluid {scene.fluid.material!r} ({fluid}), but "
                "physics.liquid_phase = 'off': with one fluid phase the melt must be the fluid's substance; "
                "use liquid_phase = 'auto' or 'on' (three fluids)")


def liquid_phase(scene) -> FluidPhase:
    """The melt's phase from the scene's ``liquid`` property set (Table 5.1 for 'wax_liquid')."""
    name = scene.liquid
    if not name:
        raise ConfigError("the melt is its own phase here (three fluids) but the scene names no 'liquid' "
                          "property set; give e.g. liquid = \"wax_liquid\" (thesis Table 5.1)")
    props = materials.properties(name)
    missing = [k for k in ("density", "cp", "conductivity") if k not in props]
    if missing:
        raise ConfigError(f"liquid = {name!r} has no {missing} in data/materials.csv")
    law = name if name in PHASE_VISCOSITY else None   # a melt with a mu(T) law is named like its property set
    if law is None and "viscosity" not in props:
        raise ConfigError(f"liquid = {name!r}: no viscosity (constant or law); laws: {sorted(PHASE_VISCOSITY)}")
    T = scene.fluid.T_K
    probe = FluidPhase("liquid", props["density"], 1.0, props["cp"], props["conductivity"], law)
    mu = float(probe.viscosity_Pa_s(T)) if law else props["viscosity"]
    return replace(probe, mu_Pa_s=mu)


def liquid_outlet_cells(scene, grid: Grid) -> np.ndarray:
    """Cells whose centre lies below the liquid outlet height above the domain bottom (flow axis z)."""
    height = scene.bed.liquid_outlet_height_m if getattr(scene, "bed", None) is not None else LIQUID_OUTLET_HEIGHT_M
    z = grid.origin_m[2] + (np.arange(grid.shape[2]) + 0.5) * grid.h[2]
    cells = np.broadcast_to(z < grid.origin_m[2] + height, grid.shape).copy()
    return cells & grid.fluid


def solver_settings(scene, **more) -> SolverSettings:
    """The fluid solver's settings from the scene's ``numerics`` (algorithm, tolerance, momentum, pressure, volume
    fraction and enthalpy solvers, halvings) and ``more``."""
    n = scene.numerics
    return SolverSettings(algorithm=n.fluid_algorithm, tol=n.fluid_tol, momentum_method=n.fluid_momentum_solver,
                          pressure_method=n.fluid_pressure_solver, fraction_method=n.fluid_fraction_solver,
                          energy_method=n.fluid_energy_solver, max_halvings=n.fluid_max_halvings, **more)


def three_fluid_solver(scene, grid: Grid, inlet: str) -> FluidSolver:
    """Gas + liquid solver (module docstring): gravity in the momentum, pairwise Gidaspow drag, gas-liquid heat."""
    if scene.geometry.flow_axis != "z":
        raise ConfigError(f"geometry.flow_axis = {scene.geometry.flow_axis!r}: with a liquid phase the gas rises "
                          "along 'z' against gravity (-z)")
    pairs = (PhasePair(GAS, LIQUID, momentum_K=gas_liquid_drag(GAS, LIQUID, law="gidaspow"),
                       heat_H=gas_liquid_heat(GAS, LIQUID)),)
    gas_in = PhaseInlet(velocity_m_s=scene.fluid.velocity_m_s, alpha=1.0, T_K=scene.fluid.T_K)
    return FluidSolver(grid, solver_settings(scene, gravity_m_s2=_gravity(scene)), pairs=pairs,
                       inlets={"gas": {inlet: gas_in}}, outlets=(LiquidOutlet("liquid", liquid_outlet_cells(scene, grid)),),
                       particle_drag={"liquid": "gidaspow"})


def check_built(scene, three_fluids: bool):
    """Refuse, by name, what the full model does not build yet."""
    if scene.physics.softening and scene.scene.kind != "packed_bed":
        raise ModelNotAvailableError(f"physics.softening = true: a parcel softens under the load of its DEM contacts, "
                                     f"which a {scene.scene.kind!r} scene (particles held fixed) does not have; "
                                     "allowed with scene.kind = 'packed_bed'")
    for key in ("liquid_solid_heat", "liquid_buoyancy"):
        if getattr(scene.physics, key) and not three_fluids:
            raise ConfigError(f"physics.{key} = true needs the melt as its own phase (three fluids: "
                              "physics.liquid_phase = 'auto' or 'on' with a liquid); allowed false with one fluid")


def build_setup(scene, packing_cache: Path | None = PACKING_CACHE, seed: int = 0, log=None) -> FullSetup:
    """Everything a full run starts from (see the module docstring)."""
    three = needs_liquid_phase(scene)
    if not three:
        check_melt_joins_fluid(scene)
    check_built(scene, three)
    if scene.numerics.dt_s <= 0:
        raise ConfigError(f"numerics.dt_s = {scene.numerics.dt_s}; the fluid step must be > 0 s")
    grid = build_grid(scene)
    phase = fluid_phase(scene)
    liquid = liquid_phase(scene) if three else None
    if three:
        phase = replace(phase, name="gas")
    dt_fluid = scene.numerics.dt_s
    dt_dem = scene.dem.dt_s if scene.dem is not None else dt_fluid
    n_sub = sub_steps(dt_fluid, dt_dem)
    n_melt, dt_melt = melt_sub_steps(scene, dt_fluid, dt_dem)
    n_window = dem_window_steps(scene, n_sub, dt_dem)
    lo = np.asarray(grid.origin_m, float)
    hi = lo + np.asarray(grid.lengths_m, float)
    layer_of_pid = None
    if scene.scene.kind == "single_particle":
        particles, engine, info = fixed_particles(scene, lo, hi), None, {"fixed": True}
    elif scene.scene.kind == "packed_bed":
        if scene.dem is None or not scene.contacts:
            raise ConfigError("a packed bed in the full model needs [dem] dt_s and [[contacts]]")
        if is_layered(scene):
            particles, info, layer_of_pid = layered_packing(scene, lo, hi, seed=seed, cache=packing_cache, log=log)
        else:
            particles, info = settled_packing(scene, phase, lo, hi, seed=seed, cache=packing_cache, log=log)
        particles.rho_fluid_kg_m3[:] = phase.rho_kg_m3
        engine = Engine.from_scene(scene, particles, walls=dem_walls(scene, lo, hi), gravity_m_s2=_gravity(scene))
    else:
        raise ConfigError(f"scene.kind = {scene.scene.kind!r}: the full model runs single_particle and packed_bed")
    inlet = next(side for side, patch in grid.patches.items() if patch.kind == "inlet")
    if three:
        state = FlowState.at_rest(grid, [phase, liquid], [1.0, 0.0], scene.fluid.T_K)
        solver = three_fluid_solver(scene, grid, inlet)
    else:
        state = FlowState.at_rest(grid, [phase], [1.0], scene.fluid.T_K)
        clear = PhaseInlet(velocity_m_s=scene.fluid.velocity_m_s, alpha=1.0, T_K=scene.fluid.T_K)
        solver = FluidSolver(grid, solver_settings(scene), inlets={phase.name: {inlet: clear}})
    return FullSetup(scene=scene, grid=grid, phase=phase, liquid=liquid, solver=solver, state=state,
                     particles=particles, engine=engine, laws=solid_laws(scene, liquid or phase),
                     dt_fluid_s=dt_fluid, dt_dem_s=dt_dem,
                     n_sub=n_sub, n_melt=n_melt, dt_melt_s=dt_melt, n_window=n_window,
                     cell_size_m=tuple(float(v) for v in grid.h), packing_info=info,
                     layer_of_pid=layer_of_pid)
