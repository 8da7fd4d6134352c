"""Inputs of the 1D gasifier: the scene's feeds plus the assumptions the thesis does not give.

Every field without a thesis source is marked ASSUMED in its comment; the
report shows the sensitivity of the results to each. The scene's [gasifier]
section (``toolkit.scene.Gasifier``) carries the feeds and the assumed fields
of ``SCENE_ASSUMED``; numerics stay here, but for the cell count (``numerics.gasifier_cells``).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

from cdmelt.toolkit.errors import ConfigError


@dataclass(frozen=True)
class GasifierParams:
    """Operating point, geometry and closures of the 1D shaft (SI units in the names)."""

    # feeds (thesis §6.3)
    msw_feed_kg_h: float = 446.0
    coal_feed_kg_h: float = 50.0
    slag_recycle_kg_h: float = 130.0
    feed_T_K: float = 300.0
    main_tuyere_Nm3_h: float = 400.0
    main_tuyere_O2_mole_fraction: float = 0.30      # ASSUMED (scene): "oxygen-enriched", not given
    secondary_tuyere_Nm3_h: float = 100.0           # ASSUMED (scene): not given
    secondary_air_O2_mole_fraction: float = 0.21    # dry air, argon counted as N2 (ASSUMED simplification)
    tuyere_gas_T_K: float = 300.0                   # ASSUMED: blast not preheated (thesis: "ambient air")
    # representative particle diameters: midpoints of the Table 6.1 ranges (ASSUMED: the Rosin-Rammler
    # spread is not stated, so one size per class)
    msw_diameter_m: float = 0.04
    coal_diameter_m: float = 0.065
    slag_diameter_m: float = 0.0125
    # geometry (scene [geometry], ASSUMED): conical shaft, diameter linear in height
    bottom_diameter_m: float = 1.0
    top_diameter_m: float = 1.4
    height_m: float = 4.0
    main_tuyere_height_m: float = 0.15              # ASSUMED: the burden rests here; below is the hearth
    secondary_tuyere_height_m: float = 1.5          # ASSUMED: in the freeboard (tar cracking, §6.3)
    main_tuyere_blast_height_m: float = 0.1         # ASSUMED: height above the main tuyeres over which their gas
    #                                                 enters the bed (gas.tuyere_flows)
    bed_voidage: float = 0.4                        # ASSUMED: random packing of spheres
    pressure_Pa: float = 101325.0                   # ASSUMED: atmospheric, pressure drop neglected
    # closures
    wall_htc_W_m2K: float = 5.0                     # ASSUMED: overall wall loss coefficient to ambient
    ambient_T_K: float = 300.0
    slag_latent_J_kg: float = 458e3                 # ASSUMED: hint of the thesis's appendix code
    f_h: float = 0.3                                # ASSUMED: char reaction heat to the particle (Boyd & Kent
    #                                                 1986 value quoted in the Fluent theory guide)
    film_diffusion: bool = True                     # not in the thesis: kinetics alone runs away at the tuyeres
    liquid_wetted_fraction: float = 0.1             # ASSUMED: share of the solid surface whose h heats the melt
    liquid_slag_viscosity_Pa_s: float = 25.0        # ASSUMED: the thesis gives none; 25 Pa s (250 P) is the
    #                                                 usual upper limit for continuous tapping of a slagging
    #                                                 gasifier (Higman & van der Burgt, Gasification, 2008)
    liquid_slag_density_kg_m3: float = 2200.0       # ASSUMED: the solid ash density of Table 6.1
    # axial heat transport in the solid bed: radiation between particles in series with conduction through
    # them (toolkit.correlations.breitbach_barthels_conductivity_W_mK), implicit between cells
    bed_conduction: bool = True
    bed_emissivity: float = 0.9                     # ASSUMED: char, ash and slag surfaces (not in the thesis)
    bed_particle_conductivity_W_mK: float = 1.0     # ASSUMED: one value for coal/char, MSW residue and slag
    #                                                 (not in the thesis); it limits k_bed for 1-6 cm particles
    homogeneous_reactions: bool = True
    melting_mode: str = "consistent"
    # start-up (ASSUMED initial state; the thesis's 5000 s initiation period builds a coke bed): a bed of
    # coal particles at initial_bed_T_K from the main tuyeres up to initial_bed_height_m above them
    initial_bed_height_m: float = 0.3
    initial_bed_T_K: float = 1500.0
    # numerics
    n_cells: int = 40                               # uniform cells from the main tuyeres to the shaft top
    dt_s: float = 20.0                              # time step: one cohort per class fed per step
    particle_substep_s: float = 5.0                 # longest sub-step of the particle laws of the cohorts that
    #                                                 dry, devolatilize or heat inertly (cohorts.step_cohorts_nb):
    #                                                 the steady tap temperature moves by < 1 K from 5 to 1.25 s
    #                                                 (model notes, grid)
    steady_t_max_s: float = 60000.0                 # steady solve (model.py): give up after this simulated time
    steady_tol: float = 1e-3                        # steady when |accumulation| / throughput < tol (C, H, O, N,
    #                                                 energy, ash): per step for model.SETTLE_STEPS consecutive
    #                                                 steps, or summed over model.WINDOW_STEPS (model.py criteria)

    def __post_init__(self):
        checks = [
            ("main_tuyere_O2_mole_fraction", 0.0, 1.0), ("secondary_air_O2_mole_fraction", 0.0, 1.0),
            ("bed_voidage", 0.05, 0.95), ("f_h", 0.0, 1.0), ("liquid_wetted_fraction", 0.0, 1.0),
            ("bed_emissivity", 1e-3, 1.0),
        ]
        for name, lo, hi in checks:
            v = getattr(self, name)
            if not lo <= v <= hi:
                raise ConfigError(f"gasifier1d: {name} = {v}, must be in [{lo}, {hi}]")
        for name in ("msw_feed_kg_h", "coal_feed_kg_h", "slag_recycle_kg_h", "main_tuyere_Nm3_h",
                     "secondary_tuyere_Nm3_h", "wall_htc_W_m2K", "slag_latent_J_kg"):
            if getattr(self, name) < 0.0:
                raise ConfigError(f"gasifier1d: {name} = {getattr(self, name)}, must be >= 0")
        if not 0.0 <= self.main_tuyere_height_m < self.secondary_tuyere_height_m <= self.height_m:
            raise ConfigError(f"gasifier1d: need 0 <= main tuyere height ({self.main_tuyere_height_m} m) < "
                              f"secondary tuyere height ({self.secondary_tuyere_height_m} m) <= shaft height "
                              f"({self.height_m} m)")
        zone = self.secondary_tuyere_height_m - self.main_tuyere_height_m
        if not 0.0 <= self.main_tuyere_blast_height_m <= zone:
            raise ConfigError(f"gasifier1d: main_tuyere_blast_height_m = {self.main_tuyere_blast_height_m} m, must be "
                              f"in [0, {zone}] m (from the main up to the secondary tuyeres)")
        if not 0.0 <= self.initial_bed_height_m < self.height_m - self.main_tuyere_height_m:
            raise ConfigError(f"gasifier1d: initial_bed_height_m = {self.initial_bed_height_m} m must be in "
                              f"[0, {self.height_m - self.main_tuyere_height_m}) m")
        for name in ("liquid_slag_viscosity_Pa_s", "liquid_slag_density_kg_m3", "bed_particle_conductivity_W_mK"):
            if not getattr(self, name) > 0.0:
                raise ConfigError(f"gasifier1d: {name} = {getattr(self, name)}, must be > 0")
        if self.n_cells < 3:
            raise ConfigError(f"gasifier1d: n_cells = {self.n_cells}, need >= 3")
        if not self.dt_s > 0.0:
            raise ConfigError(f"gasifier1d: dt_s = {self.dt_s}, must be > 0")
        if not 0.0 < self.particle_substep_s <= self.dt_s:
            raise ConfigError(f"gasifier1d: particle_substep_s = {self.particle_substep_s}, must be in (0, dt_s = "
                              f"{self.dt_s}]")

    def replace(self, **changes) -> "GasifierParams":
        return dataclasses.replace(self, **changes)


SCENE_ASSUMED = ("main_tuyere_height_m", "secondary_tuyere_height_m", "main_tuyere_blast_height_m", "tuyere_gas_T_K",
                 "wall_htc_W_m2K", "bed_voidage", "slag_latent_J_kg", "f_h", "liquid_wetted_fraction",
                 "liquid_slag_viscosity_Pa_s", "liquid_slag_density_kg_m3", "bed_emissivity",
                 "bed_particle_conductivity_W_mK", "initial_bed_height_m", "initial_bed_T_K")
"""Assumed fields the scene's [gasifier] section carries (toolkit.scene.Gasifier), with these defaults."""


def params_from_scene(scene, **overrides) -> GasifierParams:
    """:class:`GasifierParams` from a gasifier scene (feeds, tuyere gas, geometry, diameters), then ``overrides``."""
    if scene.gasifier is None:
        raise ConfigError("gasifier1d needs a scene with a [gasifier] section")
    g = scene.gasifier
    values = dict(msw_feed_kg_h=g.msw_feed_kg_h, coal_feed_kg_h=g.coal_feed_kg_h,
                  slag_recycle_kg_h=g.slag_recycle_kg_h, feed_T_K=g.feed_T_K,
                  main_tuyere_Nm3_h=g.main_tuyere_Nm3_h,
                  main_tuyere_O2_mole_fraction=g.main_tuyere_O2_mole_fraction,
                  secondary_tuyere_Nm3_h=g.secondary_tuyere_Nm3_h)
    for name in SCENE_ASSUMED:
        values[name] = getattr(g, name)
    for name in ("msw", "coal", "slag"):
        try:
            s = scene.solid_class(name)
        except ConfigError:
            continue
        d_max = s.diameter_max_m if getattr(s, "diameter_max_m", None) else s.diameter_m
        values[f"{name}_diameter_m"] = 0.5 * (s.diameter_m + d_max)
    if getattr(scene, "numerics", None) is not None:
        values["n_cells"] = scene.numerics.gasifier_cells
    geo = getattr(scene, "geometry", None)
    if geo is not None and getattr(geo, "shape", "") == "shaft" and len(geo.size_m) == 3:
        values.update(bottom_diameter_m=geo.size_m[0], top_diameter_m=geo.size_m[1], height_m=geo.size_m[2])
    values.update(overrides)
    return GasifierParams(**values)
