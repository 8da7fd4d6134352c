"""A reacting bed from a gasifier scene: the shaft, its gas and slag, tuyeres, tap, feed and start-up bed.

Geometry: the scene's shaft [bottom diameter, top diameter, height] about the z axis (z up), a cell mask
and the DEM's frustum wall; the grid is ``grid.cell_size_m`` cells over the box around it. Gas: an ideal
gas of the eight species with Wilke viscosity and mixture conductivity per cell (`reacting.
mixture_viscosity.MixtureTransport`), leaving through the top face. Tuyeres: the main and secondary
flows [Nm3/h] as mass sources in the fluid cells along the wall at their heights (the wall cell
nearest each tuyere's azimuth). Slag: the melt phase with the scene's density and viscosity, leaving through
the scene's tap cell on a side wall (`fullmodel.tap`). Feed: the scene's rates as parcels in its feed
region (`dem.feed`); MSW removed at its liquidus with no melt until ``remove_at_liquidus_until_s`` (the
thesis's initiation period). Start-up: a coal bed of ``initial_bed_height_m`` at
``initial_bed_T_K`` on a lattice inside the shaft. Radiation between the particles of neighbouring cells:
the 1D model's effective conductivity with the scene's emissivity (`dem.radiation`).
"""
from __future__ import annotations

import math
from dataclasses import replace

import numpy as np

from cdmelt.toolkit import derived, melting
from cdmelt.toolkit import particle_laws as pl
from cdmelt.toolkit.errors import ConfigError
from cdmelt.toolkit.composition import normal_flow_kg_s
from cdmelt.toolkit.gas_thermo import MIXTURE_PROPERTY_FIELDS, mixture_properties

from ..dem.engine import Engine
from ..dem.feed import feed_from_scene
from ..dem.forces import pair_table_from_scene
from ..dem.particles import Particles
from ..dem.radiation import radiation_data_from_scene
from ..fluids import FlowState, FluidPhase, FluidSolver, SolverSettings
from ..fluids.gas import AIR, IdealGas
from ..fluids.interphase import PhasePair, gas_liquid_drag, gas_liquid_heat
from ..grid import Grid, Patch
from ..reactive_particles import CLASS_NAMES, ParcelLawSettings
from ..reacting.mixture_viscosity import MixtureTransport
from ..shaft import cone_mask, shaft_walls
from ..tap import slag_tap
from .bed import ReactingBedParts
from .boundaries import GasSource, WallLoss, lateral_wall_area_m2

GAS_REFERENCE_T_K = 1000.0
"""Temperature of the gas phase's constant mu and k (used where no per-cell value is taken) [K]."""
SLAG_CP_J_KGK = 1200.0
"""c_p of the molten slag [J/(kg K)]: the ash c_p of Table 6.1 near its liquidus (``materials.csv``)."""
SLAG_K_W_MK = 1.0
"""Conductivity of the molten slag [W/(m K)] (order of silicate melts; the slag's heat moves by flow)."""


def gas_phase(p_op_Pa: float, composition: dict) -> FluidPhase:
    """The ideal-gas phase of the eight species at ``p_op_Pa`` starting at ``composition``; its constant mu and k
    (where no per-cell value is taken) are the mixture's at ``GAS_REFERENCE_T_K``."""
    props = mixture_properties(GAS_REFERENCE_T_K, composition)[0]
    return FluidPhase.gas("gas", mu_Pa_s=float(props[MIXTURE_PROPERTY_FIELDS.index("viscosity_Pa_s")]),
                          k_W_mK=float(props[MIXTURE_PROPERTY_FIELDS.index("conductivity_W_mK")]),
                          ideal_gas=IdealGas(p_op_Pa, composition))


def _shaft(scene):
    g = scene.geometry
    if g is None or g.shape != "shaft":
        raise ConfigError(f"geometry.shape = {getattr(g, 'shape', None)!r}: the full gasifier needs shape = 'shaft' "
                          f"[bottom diameter, top diameter, height]")
    d0, d1, h = (float(v) for v in g.size_m)
    return d0, d1, h


def build_grid(scene) -> Grid:
    d0, d1, h = _shaft(scene)
    if scene.grid is None:
        raise ConfigError("the full gasifier needs a [grid] section (grid.cell_size_m)")
    dx = float(scene.grid.cell_size_m)
    width = max(d0, d1)
    n_xy, n_z = max(1, round(width / dx)), max(1, round(h / dx))
    patches = {"z-": Patch("wall"), "z+": Patch("outlet", T_K=float(scene.gasifier.feed_T_K)),
               **{s: Patch("wall") for s in ("x-", "x+", "y-", "y+")}}
    box = Grid((n_xy, n_xy, n_z), (width, width, h), (-0.5 * width, -0.5 * width, 0.0), patches)
    return Grid(box.shape, box.lengths_m, box.origin_m, patches, cone_mask(box, d0, d1, center_m=(0.0, 0.0)))


def tuyere_cells(grid: Grid, height_m: float, azimuths_deg, key: str) -> np.ndarray:
    """The fluid cells along the wall at ``height_m`` nearest each tuyere azimuth (counter-clockwise from +x
    seen from above, the shaft's axis at x = y = 0): one cell per tuyere, shared where two fall in one."""
    if not 0.0 <= height_m <= grid.lengths_m[2]:
        raise ConfigError(f"gasifier.{key} = {height_m!r} m is outside the shaft's allowed range "
                          f"[0, {grid.lengths_m[2]!r}] m")
    k = min(int(height_m / grid.h[2]), grid.shape[2] - 1)
    ring = np.argwhere(lateral_wall_area_m2(grid)[:, :, k] > 0.0)
    if not len(ring):
        raise ConfigError(f"gasifier.{key} = {height_m!r} m: no wall cell in that layer of the grid")
    x = grid.centers_m(0)[ring[:, 0]]
    y = grid.centers_m(1)[ring[:, 1]]
    angle = np.degrees(np.arctan2(y, x)) % 360.0
    cells = np.zeros(grid.shape, bool)
    for a in azimuths_deg:
        gap = np.abs((angle - a + 180.0) % 360.0 - 180.0)
        i, j = ring[int(np.argmin(gap))]
        cells[i, j, k] = True
    return cells


def tuyere_sources(scene, grid: Grid) -> tuple[GasSource, ...]:
    """The main (O2-enriched) and secondary (air) tuyere gas as sources in the wall cells of their tuyeres."""
    gz = scene.gasifier
    main_Y = derived.gasifier_gas_mass_fractions(scene, "main_tuyere")
    main = tuyere_cells(grid, gz.main_tuyere_height_m,
                        derived.tuyere_azimuths_deg(gz.main_tuyere_count, gz.main_tuyere_azimuth_deg),
                        "main_tuyere_height_m")
    out = [GasSource("main_tuyeres", main, normal_flow_kg_s(gz.main_tuyere_Nm3_h, main_Y), main_Y,
                     float(gz.tuyere_gas_T_K))]
    if gz.secondary_tuyere_Nm3_h > 0:
        secondary = tuyere_cells(grid, gz.secondary_tuyere_height_m,
                                 derived.tuyere_azimuths_deg(gz.secondary_tuyere_count,
                                                             gz.secondary_tuyere_azimuth_deg),
                                 "secondary_tuyere_height_m")
        out.append(GasSource("secondary_tuyeres", secondary, normal_flow_kg_s(gz.secondary_tuyere_Nm3_h, AIR),
                             dict(AIR), float(gz.tuyere_gas_T_K)))
    return tuple(out)


def _law_density_kg_m3(name: str) -> float:
    s = pl.new_particle_state(name, 0.01, 300.0)
    return float(s[:pl.N_MASSES].sum() / (math.pi * 0.01 ** 3 / 6.0))


def _check_classes(scene):
    names = tuple(s.name for s in scene.solids)
    if names != CLASS_NAMES:
        raise ConfigError(f"solids = {names}: the full gasifier needs the classes {CLASS_NAMES} in this order")


def build_feed(scene, seed: int = 0):
    """The scene's feed in its feed region (`dem.feed.feed_region_from_scene`) with its Rosin–Rammler spread,
    each class at the density of its fresh composition; None when nothing is fed."""
    feed = feed_from_scene(scene, seed=seed)
    classes = tuple(replace(c, density_kg_m3=_law_density_kg_m3(c.name)) for c in feed.classes if c.rate_kg_h > 0)
    return replace(feed, classes=classes) if classes else None


def start_up_bed(scene, grid: Grid):
    """Coal parcels of the scene's parcel size on a lattice up to ``initial_bed_height_m`` inside the shaft,
    at ``initial_bed_T_K``: (positions (n, 3), constituent diameter, N_p, law states)."""
    gz = scene.gasifier
    coal = scene.solids[CLASS_NAMES.index("coal")]
    d_pa = float(coal.parcel_diameter_m or coal.diameter_m)
    d_m = float(coal.diameter_m)
    d0, d1, h = _shaft(scene)
    spacing = 1.02 * d_pa
    xs = []
    z = 0.5 * spacing
    while z < gz.initial_bed_height_m:
        r = 0.5 * (d0 + (d1 - d0) * z / h) - 0.5 * spacing
        line = np.arange(-r, r + 1e-12, spacing)
        for x in line:
            for y in line:
                if x * x + y * y <= r * r:
                    xs.append((x, y, z))
        z += spacing
    if not xs:
        raise ConfigError(f"gasifier.initial_bed_height_m = {gz.initial_bed_height_m!r} m holds no coal parcel of "
                          f"{d_pa!r} m; allowed: >= {spacing!r} m")
    state = pl.new_particle_state("coal", d_m, float(gz.initial_bed_T_K))
    n = len(xs)
    return np.array(xs), d_m, (d_pa / d_m) ** 3, np.tile(state, (n, 1))


def build_parts(scene, seed: int = 0) -> ReactingBedParts:
    """Everything a full gasifier run starts from (module docstring)."""
    _check_classes(scene)
    if scene.dem is None:
        raise ConfigError("the full gasifier needs a [dem] section (dem.dt_s) and [[contacts]] for msw, coal, slag")
    gz = scene.gasifier
    grid = build_grid(scene)
    gas = gas_phase(101325.0, derived.gasifier_gas_mass_fractions(scene, "initial"))
    slag = FluidPhase("slag", float(gz.liquid_slag_density_kg_m3), float(gz.liquid_slag_viscosity_Pa_s),
                      SLAG_CP_J_KGK, SLAG_K_W_MK)
    tap = slag_tap(grid, gz.slag_tap_side, gz.slag_tap_height_m, phase="slag")
    n = scene.numerics
    solver = FluidSolver(grid, SolverSettings(gravity_m_s2=(0.0, 0.0, -scene.physics.gravity_m_s2), tol=n.fluid_tol,
                                              max_halvings=max(n.fluid_max_halvings, 2), algorithm=n.fluid_algorithm,
                                              pressure_method=n.fluid_pressure_solver,
                                              fraction_method=n.fluid_fraction_solver,
                                              momentum_method=n.fluid_momentum_solver,
                                              energy_method=n.fluid_energy_solver),
                         MixtureTransport(), pairs=[PhasePair(0, 1, gas_liquid_drag(0, 1), gas_liquid_heat(0, 1))],
                         outlets=[tap], particle_drag={"slag": "gidaspow"})
    x, d_m, n_p, states = start_up_bed(scene, grid)
    m = states[:, :pl.N_MASSES].sum(axis=1)
    particles = Particles()
    particles.add(x, d_m, m / (math.pi * d_m ** 3 / 6.0), CLASS_NAMES.index("coal"), n_p=n_p,
                  T_K=states[:, pl.STATE_T_K])
    d0, d1, h = _shaft(scene)
    walls = shaft_walls(d0, d1, h, top_m=h)
    engine = Engine(particles, pair_table_from_scene(scene), scene.dem.dt_s, walls, tangential=scene.dem.tangential,
                    gravity_m_s2=(0.0, 0.0, -scene.physics.gravity_m_s2),
                    domain=((grid.origin_m[0], grid.origin_m[1], 0.0), (-grid.origin_m[0], -grid.origin_m[1], h)))
    state = FlowState.at_rest(grid, [gas, slag], [1.0, 0.0], float(gz.initial_bed_T_K))
    n_sub = max(1, round(n.dt_s / scene.dem.dt_s))
    settings = ParcelLawSettings(float(gz.slag_latent_J_kg), float(gz.f_h), melting.NONISO_CONSISTENT,
                                 pl.WATER_BOILING_POINT_K, False)
    return ReactingBedParts(grid=grid, solver=solver, state=state, engine=engine, law_states=states,
                            law_settings=settings, dt_s=float(n.dt_s), dem_substeps=n_sub,
                            kernel=scene.grid.kernel, feed=build_feed(scene, seed), gas_sources=tuyere_sources(scene, grid),
                            wall_loss=WallLoss(float(gz.wall_htc_W_m2K), 300.0),
                            remove_at_liquidus_until_s=float(gz.remove_at_liquidus_until_s),
                            radiation=radiation_data_from_scene(scene))


__all__ = ["gas_phase", "build_parts", "build_grid", "build_feed", "start_up_bed", "tuyere_sources", "tuyere_cells"]
