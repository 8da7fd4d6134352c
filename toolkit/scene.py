"""Scene files: TOML in, plain typed objects out (docs/design.md).

A scene declares a situation — geometry, fluid, solid classes, physics
switches, numerics — and nothing downstream reads TOML again: models receive
the frozen :class:`Scene` built here. :func:`load_scene` parses, applies
``--set key.path=value`` overrides, checks every field against its bounds and
runs the cross-checks (solidus < liquidus, DEM step against the collision time,
cell-to-particle ratio, correlation validity, the gasifier's gas tables, tuyeres,
feed layer and slag tap against each other and the domain). Warnings are collected on the
scene (``scene.warnings``); errors raise :class:`~toolkit.errors.ConfigError`.
"""

from __future__ import annotations

import copy
import dataclasses
import math
import tomllib
from dataclasses import dataclass
from pathlib import Path

from . import composition
from .errors import ConfigError
from .schema import REQUIRED, build, param

KINDS = ("single_particle", "packed_bed", "gasifier")
MODELS = ("auto", "lumped", "resolved", "bed1d", "full")
NUSSELT_CHOICES = ("ranz_marshall", "whitaker", "melissari_argyropoulos", "wakao_kaguei",
                   "mixed_convection", "constant")
POS = dict(bounds=(0.0, None), open_low=True)

LATERAL_SIDES = ("x-", "x+", "y-", "y+")
"""The side walls of a domain whose vertical is z (full model: the slag tap's sides)."""

GASIFIER_FEED_RATE_KEYS = {"msw": "msw_feed_kg_h", "coal": "coal_feed_kg_h", "slag": "slag_recycle_kg_h"}
"""Solid class name -> the [gasifier] key holding its feed rate: the classes the full model's feed inserts."""

FEED_LAYER_DEPTH_M = 0.1
"""Depth of the default feed region below the top of the shaft [m] (ASSUMED: room for one 0.07 m parcel of
Table 6.1 and a half; the thesis does not say where its parcels enter)."""

AIR_MOLE_FRACTIONS = {"N2": 0.79, "O2": 0.21}
"""Dry air as N2 + O2 by moles [-] (argon counted as N2, as the 1D gasifier's secondary air)."""


@dataclass(frozen=True, kw_only=True)
class SceneInfo:
    name: str = param(help="short name of the scene, used for folders and the report")
    kind: str = param(help="what the scene is", choices=KINDS)
    model: str = param("auto", help="model to run; 'auto' lets cdmelt plan choose", choices=MODELS)
    description: str = param("", help="one paragraph for the report")
    source: str = param("", help="where the setup comes from (thesis section, table)")


@dataclass(frozen=True, kw_only=True)
class FluidSpec:
    material: str = param(help="constant property set from data/materials.csv, e.g. 'water_table_4_1'")
    properties: str = param("table", help="'table': the constant set; 'coolprop': CoolProp at T_K and pressure_Pa",
                            choices=("table", "coolprop"))
    coolprop_name: str = param("", help="CoolProp fluid name when properties = 'coolprop'", choices=("", "Water", "Air"))
    T_K: float = param(help="fluid (inlet) temperature [K]", bounds=(200.0, 3000.0))
    velocity_m_s: float = param(help="fluid (inlet, superficial for beds) speed [m/s]", bounds=(0.0, 100.0))
    pressure_Pa: float = param(101325.0, help="pressure [Pa]", bounds=(1e3, 1e8))
    T_schedule: tuple[tuple[float, float], ...] = param(
        (), help="optional fluid temperature history [[t_s, T_K], ...], linear in between (particle scenes)",
        item_bounds=((0.0, None), (200.0, 3000.0)))
    outlet_backflow: str = param("total_pressure", help="full model: what fluid entering through the outlet "
                                 "sees: 'total_pressure' (it comes from rest at the outlet pressure, static "
                                 "pressure p - rho u^2/2 on the face, as Fluent's pressure outlet) or 'static' "
                                 "(the outlet pressure, as leaving fluid)", choices=("static", "total_pressure"))


@dataclass(frozen=True, kw_only=True)
class Softening:
    """Softening-shrinkage law of a melting class under load (toolkit.softening); used when physics.softening."""

    onset_K: float | None = param(None, help="softening onset T_on [K], below the liquidus (ASSUMED: the thesis "
                                  "gives none; none = the solidus)", bounds=(1.0, 3000.0))
    max_shrinkage: float = param(0.4, help="shrinkage of the layer at the liquidus under the reference load [-] "
                                 "(ASSUMED; ferrous burden in softening-under-load tests: 0.3-0.5)",
                                 bounds=(0.0, 0.9))
    reference_load_Pa: float = param(49033.0, help="load at which max_shrinkage holds [Pa] (ASSUMED: 0.5 kgf/cm2, "
                                     "the load of softening-under-load tests; range 1e3-1e5)",
                                     bounds=(0.0, 1e8), open_low=True)
    load_exponent: float = param(1.0, help="power of the load in the shrinkage [-] (ASSUMED: 1, shrinkage in "
                                 "proportion to the load; 0 = none; range 0-3)", bounds=(0.0, 3.0))
    min_void_fraction: float = param(0.1, help="voidage at which the compacted layer stops shrinking [-] "
                                     "(ASSUMED; range 0.02-0.3)", bounds=(0.0, 0.6), open_low=True)


@dataclass(frozen=True, kw_only=True)
class SolidClass:
    name: str = param(help="name of the class, used by contacts and bed layers")
    material: str = param(help="solid from data/materials.csv: ice, wax, glass, msw, coal, slag")
    diameter_m: float = param(help="particle diameter [m] (the constituent particle for parcels)",
                              bounds=(1e-5, 1.0))
    T_initial_K: float = param(help="initial temperature [K]", bounds=(1.0, 3000.0))
    count: int = param(1, help="number of DEM particles (or parcels) of this class", bounds=(0, 10_000_000))
    parcel_factor: float = param(1.0, help="N_p, particles per parcel (thesis Eq. 55); 1 = plain particles",
                                 bounds=(1.0, 1e6))
    parcel_diameter_m: float | None = param(None, help="fixed parcel diameter [m]; N_p = (d_pa/d)^3 then "
                                            "follows from the particle size (thesis §5.3, Table 6.1)",
                                            bounds=(1e-5, 1.0))
    diameter_max_m: float | None = param(None, help="upper diameter of a size range [m] (Rosin-Rammler feeds)",
                                         bounds=(1e-5, 1.0))
    latent_heat_J_kg: float | None = param(None, help="override the material's latent heat [J/kg]",
                                           bounds=(0.0, 1e8))
    T_solidus_K: float | None = param(None, help="override the material's solidus [K]", bounds=(1.0, 3000.0))
    T_liquidus_K: float | None = param(None, help="override the material's liquidus [K]", bounds=(1.0, 3000.0))
    position_m: tuple[float, float, float] | None = param(None, help="position of a single particle [m]")
    softening: Softening | None = param(None, help="softening-shrinkage law of the class under load "
                                        "(physics.softening; toolkit.softening)")
    conductivity_W_mK: float | None = param(None, help="override the material's conductivity [W/(m K)] (contact "
                                            "conduction)", bounds=(0.0, 500.0), open_low=True)
    critical_surface_tension_N_m: float | None = param(None, help="critical surface tension of the particles' "
                                                       "surface in Onda's wetted area [N/m] (none = "
                                                       "data/onda_critical_surface_tension.csv by material)",
                                                       bounds=(0.001, 1.0))


@dataclass(frozen=True, kw_only=True)
class Physics:
    nusselt: str = param("ranz_marshall", help="fluid-particle Nusselt law (toolkit.correlations.NUSSELT)",
                         choices=NUSSELT_CHOICES)
    nusselt_constant: float = param(2.0, help="Nu when nusselt = 'constant'", bounds=(0.0, 1e4))
    nusselt_factor: float = param(1.0, help="multiplies the Nusselt number (sensitivity studies)",
                                  bounds=(0.0, 10.0), open_low=True)
    melting_law: str = param("auto", help="'auto' picks isothermal when solidus = liquidus",
                             choices=("auto", "isothermal", "nonisothermal"))
    nonisothermal_mode: str = param("consistent", help="particle-enthalpy step: 'thesis' test-and-revert "
                                    "(§3.3.2 step 5) or 'consistent' (exact account)",
                                    choices=("consistent", "thesis"))
    latent_heat: bool = param(True, help="false switches latent heat off (the thesis's comparison with Yang et al.)")
    removal_beta: float = param(0.95, help="mass-loss fraction at which a particle is removed (§3.3.1)",
                                bounds=(0.5, 1.0))
    removal_handover: str = param("relaxed", help="full model: the mass and enthalpy left at removal go to the fluid "
                                  "'instant'ly, or 'relaxed' at the particle's last melting rate (no source spike)",
                                  choices=("instant", "relaxed"))
    drag: str = param("auto", help="fluid-particle drag: Morsi-Alexander (two-phase, §3.4.1) or Gidaspow (§3.4.2)",
                      choices=("auto", "morsi_alexander", "gidaspow", "gidaspow_blend"))
    liquid_phase: str = param("auto", help="track the melt as its own phase: auto = when melt and fluid differ",
                              choices=("auto", "on", "off"))
    liquid_solid_heat: bool = param(False, help="heat exchange liquid-solid (off in the thesis, §3.2 assumption ii): "
                                    "Onda's wetted area with Ranz-Marshall in the liquid (toolkit.liquid_solid_heat)")
    liquid_surface_tension_N_m: float = param(0.027, help="surface tension of the melt in Onda's wetted area [N/m] "
                                              "(ASSUMED: molten paraffin 0.023-0.030)", bounds=(0.001, 2.0))
    softening: bool = param(False, help="softening of the classes with a [solids.softening] law: the layer shrinks "
                            "with temperature and load, its voidage and particle size fall (off in the thesis)")
    contact_conduction: bool = param(False, help="conduction through particle-particle and particle-wall contacts "
                                     "(Batchelor-O'Brien, toolkit.contact_conduction; off in the thesis)")
    wall_conductivity_W_mK: float | None = param(None, help="conductivity of the walls for contact conduction "
                                                 "[W/(m K)] (ASSUMED; none = adiabatic walls)",
                                                 bounds=(0.0, 500.0), open_low=True)
    wall_temperature_K: float | None = param(None, help="full model: temperature of the walls in contact conduction "
                                             "[K] (ASSUMED; none = the fluid's inlet temperature)",
                                             bounds=(1.0, 3000.0))
    liquid_buoyancy: bool = param(False, help="full model, three fluids: the melt's pressure force on the particles "
                                  "(its share of the void around each, with the gas's buoyancy on the rest; off in "
                                  "the thesis)")
    particle_heat: str = param("auto", help="full model: particle-fluid heat 'explicit' (the fluid takes the heat the "
                               "melting laws computed on the old fluid; stable while dt sum G / (alpha rho cp V) < 1, "
                               "water) or 'implicit' in the fluid's energy equation, the particles then melting on the "
                               "new fluid (needed in a gas); auto = implicit with three fluids",
                               choices=("auto", "explicit", "implicit"))
    fluid_coupling: str = param("prescribed", help="single particles: 'prescribed' fluid state, or 'local_cell': "
                                "the particle cools a well-mixed cell of grid.cell_size_m^2 cross-section (§5.3)",
                                choices=("prescribed", "local_cell"))
    gravity_m_s2: float = param(9.81, help="gravitational acceleration [m/s2]", bounds=(0.0, 100.0))
    strict_validity: bool = param(False, help="refuse correlations outside their validity range instead of warning")


@dataclass(frozen=True, kw_only=True)
class Numerics:
    t_end_s: float = param(help="simulated time [s]", **POS)
    dt_s: float = param(0.01, help="reduced-model (particle, bed) step or CFD step [s]", **POS)
    output_interval_s: float = param(1.0, help="time between output rows [s]", **POS)
    fluid_tol: float = param(1e-9, help="full model: relative momentum residual at which a fluid step has converged "
                             "(how a looser one changes a run: benchmarks/results/fluid_tol_study.csv)",
                             bounds=(1e-14, 1e-2))
    fluid_algorithm: str = param("simplec", help="full model: pressure-velocity coupling of the fluid's outer "
                                 "iterations: 'simplec' (correction coefficient alpha A / (a_P - sum a_nb)) or "
                                 "'simple' (alpha A / a_P); a converged step does not depend on it, the number of "
                                 "outer iterations does (benchmarks/bench_fullmodel_ab.py --set)",
                                 choices=("simplec", "simple"))
    fluid_momentum_solver: str = param("direct", help="full model: linear solver of the fluid's momentum "
                                       "predictor: 'direct' (SuperLU) or 'scaled_bicgstab' (Jacobi-scaled BiCGSTAB "
                                       "to 1e-14, direct where it does not converge; about 100x faster on three "
                                       "fluids' coupled blocks)", choices=("direct", "scaled_bicgstab"))
    fluid_pressure_solver: str = param("direct", help="full model: linear solver of the pressure corrections of a "
                                       "fluid step's outer iterations: 'direct' (SuperLU each), 'reused_lu' (the "
                                       "step's first system factorised, the later ones by conjugate gradients "
                                       "preconditioned with its factors) or 'amg' (conjugate gradients preconditioned "
                                       "by a smoothed-aggregation multigrid of the step's first system, pyamg); the "
                                       "iterative ones to |b - A x| <= 1e-12 |b| (fullmodel.fluids.sequence_solve)",
                                       choices=("direct", "reused_lu", "amg"))
    fluid_fraction_solver: str = param("direct", help="full model: linear solver of the volume fractions of a fluid "
                                       "step's outer iterations: 'direct' (SuperLU each), 'reused_lu' (BiCGSTAB "
                                       "preconditioned with the factors of the step's first system) or 'jacobi' "
                                       "(BiCGSTAB preconditioned with each system's diagonal: no factorisation, cost "
                                       "linear in the cells), to |b - A x| <= 1e-12 |b|",
                                       choices=("direct", "reused_lu", "jacobi"))
    fluid_energy_solver: str = param("direct", help="full model: linear solver of the fluid enthalpies: 'direct' "
                                     "(banded LU or SuperLU) or 'scaled_bicgstab' (Jacobi-scaled BiCGSTAB to 1e-14, "
                                     "direct where it does not converge; no factorisation, for large grids)",
                                     choices=("direct", "scaled_bicgstab"))
    fluid_max_halvings: int = param(0, help="full model: a fluid step that does not converge is redone as two "
                                    "half steps, each of which may halve again, at most this many times (0: it "
                                    "ends unconverged and is counted)", bounds=(0, 8))
    melt_dt_s: float | None = param(None, help="full model: step of the melting laws within a fluid step [s]; it "
                                    "must divide numerics.dt_s (none = the DEM step; a wax parcel in air heats with a "
                                    "time constant of about a minute: "
                                    "benchmarks/results/fullmodel_wax_speed_accuracy.md)", **POS)
    resolved_cells: int = param(40, help="radial elements of the resolved particle", bounds=(4, 100000))
    resolved_dt_s: float = param(0.25, help="time step of the resolved particle [s] (implicit; 0.25 s gives "
                                 "~0.2 % on the ice sphere, benchmarks/bench_particle.py)", **POS)
    bed_cells: int = param(100, help="axial cells of the 1D bed", bounds=(4, 100000))
    gasifier_cells: int = param(40, help="axial cells of the 1D gasifier, main tuyeres to shaft top (grid study: "
                                "benchmarks/results/gasifier1d_grid_steady.md)", bounds=(3, 100000))


@dataclass(frozen=True, kw_only=True)
class Contact:
    pair: tuple[str, str] = param(help="two solid class names, or a class and 'wall'")
    spring_N_m: float = param(help="linear spring constant K [N/m] (Eq. 21)", **POS)
    restitution: float = param(help="normal restitution coefficient eta (Eq. 23)", bounds=(0.0, 1.0),
                               open_low=True)
    friction: float = param(0.3, help="Coulomb friction coefficient (Eq. 26)", bounds=(0.0, 2.0))


@dataclass(frozen=True, kw_only=True)
class DEM:
    dt_s: float = param(help="DEM step [s]", **POS)
    tangential: str = param("coulomb", help="tangential law: thesis Coulomb (Eq. 26) or spring with history",
                            choices=("coulomb", "history"))
    rotation: bool = param(False, help="integrate rotation (the thesis does not, §3.2.2)")
    quasi_static_window_s: float | None = param(None, help="full model: DEM time per fluid step while the bed rests "
                                                "[s]; the DEM goes on window by window while a particle moved more "
                                                "than dem.rest_displacement_m in the last one, up to the whole step "
                                                "(none = the whole step always; it must divide numerics.dt_s)", **POS)
    rest_displacement_m: float = param(1e-4, help="full model: the bed rests when no particle moved more in a "
                                       "quasi-static window [m] (contact vibration moves none; a particle falling "
                                       "into a gap or a collapsing layer does)", **POS)
    settle_friction: float | None = param(None, help="full model: Coulomb friction while a random bed settles "
                                          "before the run (none = the contacts' own)", bounds=(0.0, 2.0))


@dataclass(frozen=True, kw_only=True)
class Grid:
    cell_size_m: float = param(help="fluid cell edge length [m]", **POS)
    kernel: str = param("gaussian", help="particle-to-cell mapping (thesis §4.2.3)", choices=("gaussian", "cell"))
    gaussian_factor: float = param(6.0, help="Gaussian factor of the kernel (thesis §4.2.3: 6)", **POS)


@dataclass(frozen=True, kw_only=True)
class Geometry:
    shape: str = param(help="domain shape", choices=("box", "cylinder", "shaft"))
    size_m: tuple[float, ...] = param((), **POS, help="box: [Lx, Ly, Lz]; cylinder: [diameter, height]; shaft: "
                                      "[bottom diameter, top diameter, height]")
    flow_axis: str = param("z", help="axis of the main flow", choices=("x", "y", "z"))
    assumed: bool = param(False, help="true when the thesis gives no geometry and this one is assumed")
    note: str = param("", help="where the geometry comes from")


@dataclass(frozen=True, kw_only=True)
class Layer:
    solid: str = param(help="solid class name")
    height_m: float = param(help="layer height [m]", **POS)
    void_fraction: float = param(0.325, help="initial void fraction (thesis §5.3: 0.325)", bounds=(0.2, 0.95))


@dataclass(frozen=True, kw_only=True)
class Bed:
    diameter_m: float = param(help="column diameter [m]", **POS)
    layers: tuple[Layer, ...] = param(help="layers from the bottom up")
    liquid_outlet_height_m: float = param(0.0, help="liquid removed below this height [m] (thesis: 0.03 m)",
                                          bounds=(0.0, None))
    pressure_probe_height_m: float | None = param(None, help="height of the pressure probe [m]", bounds=(0.0, None))
    packing_time_s: float = param(70.0, help="simulated time a layered bed is poured and compacted for before the "
                                  "full model's run [s] (thesis §5.3: 70 s)", **POS)


@dataclass(frozen=True, kw_only=True)
class Gasifier:
    msw_feed_kg_h: float = param(help="MSW feed [kg/h]", bounds=(0.0, None))
    coal_feed_kg_h: float = param(help="coal feed [kg/h]", bounds=(0.0, None))
    slag_recycle_kg_h: float = param(help="recycled solid slag feed [kg/h]", bounds=(0.0, None))
    feed_T_K: float = param(300.0, help="temperature of all feeds [K]", bounds=(200.0, 2000.0))
    main_tuyere_Nm3_h: float = param(help="oxygen-enriched air through the main tuyeres [Nm3/h]", bounds=(0.0, None))
    main_tuyere_O2_mole_fraction: float = param(help="O2 mole fraction of the main-tuyere gas (thesis gives none: assumed)",
                                                bounds=(0.21, 1.0))
    secondary_tuyere_Nm3_h: float = param(help="ambient air through the secondary tuyeres [Nm3/h] (assumed)",
                                          bounds=(0.0, None))
    # ASSUMED: the thesis gives none of the following (defaults of reduced.gasifier1d.GasifierParams)
    main_tuyere_height_m: float = param(0.15, help="height of the main tuyeres above the shaft bottom, where the "
                                        "burden rests [m], in the wall [0, the domain's height] (ASSUMED)",
                                        bounds=(0.0, None))
    secondary_tuyere_height_m: float = param(1.5, help="height of the secondary tuyeres above the shaft bottom [m], "
                                             "above the main ones and in the wall (ASSUMED)", bounds=(0.0, None))
    main_tuyere_blast_height_m: float = param(0.1, help="height above the main tuyeres over which their gas enters "
                                              "the bed, uniformly per volume [m] (ASSUMED: the thesis gives no "
                                              "tuyere or raceway size; 0 puts it all into the bottom cell)",
                                              bounds=(0.0, 1.0))
    tuyere_gas_T_K: float = param(300.0, help="temperature of the tuyere gas [K] (ASSUMED: not preheated)",
                                  bounds=(200.0, 2000.0))
    wall_htc_W_m2K: float = param(5.0, help="overall wall heat-loss coefficient to ambient [W/(m2 K)] (ASSUMED)",
                                  bounds=(0.0, None))
    bed_voidage: float = param(0.4, help="void fraction of the moving bed (ASSUMED: random packing)",
                               bounds=(0.05, 0.95))
    slag_latent_J_kg: float = param(458e3, help="latent heat of melting of ash and slag [J/kg] (ASSUMED)",
                                    bounds=(0.0, None))
    f_h: float = param(0.3, help="share of the char reaction heat the particle takes (ASSUMED)", bounds=(0.0, 1.0))
    liquid_wetted_fraction: float = param(0.1, help="share of the solid surface whose h heats the melt (ASSUMED)",
                                          bounds=(0.0, 1.0))
    initial_bed_height_m: float = param(0.3, help="start-up coke bed above the main tuyeres [m] (ASSUMED)",
                                        bounds=(0.0, None))
    liquid_slag_viscosity_Pa_s: float = param(25.0, help="molten slag viscosity [Pa s] (ASSUMED: 25 Pa s, the usual "
                                              "upper limit for continuous tapping, Higman & van der Burgt 2008)",
                                              bounds=(1e-3, 1e4))
    liquid_slag_density_kg_m3: float = param(2200.0, help="molten slag density [kg/m3] (ASSUMED: the ash density "
                                             "of Table 6.1)", bounds=(500.0, 5000.0))
    bed_emissivity: float = param(0.9, help="emissivity of the bed particles in the radiative bed conductivity "
                                  "(Breitbach & Barthels 1980) [-] (ASSUMED)", bounds=(0.05, 1.0))
    bed_particle_conductivity_W_mK: float = param(1.0, help="conductivity of the bed particles in the bed "
                                                  "conductivity [W/(m K)] (ASSUMED, one value for all classes)",
                                                  bounds=(0.01, 500.0))
    initial_bed_T_K: float = param(1500.0, help="start-up coke bed temperature [K] (ASSUMED)",
                                   bounds=(300.0, 3000.0))
    # Keys of the full model's gasifier (the 1D model reads none of them; toolkit.derived gives their derived
    # values: gasifier_gas_mass_fractions, feed_region_height_m, tuyere_azimuths_deg).
    initial_gas_fractions: dict[str, float] = param(
        default_factory=lambda: dict(AIR_MOLE_FRACTIONS),
        help="full model: species -> fraction of the gas filling the shaft at the start, species of "
        "toolkit.composition.SPECIES (H2O, CO2, CO, H2, N2, CH4, C6H6, O2), absent ones 0, summing to 1 within "
        "1e-6; mass or mole fractions as initial_gas_basis says (ASSUMED: dry air, N2 0.79 O2 0.21 by moles)")
    initial_gas_basis: str = param("mole", help="whether initial_gas_fractions are 'mass' or 'mole' fractions",
                                   choices=composition.BASES)
    main_tuyere_gas_fractions: dict[str, float] | None = param(
        None, help="full model: species -> fraction of the main-tuyere blast (species, sum and basis as "
        "initial_gas_fractions); its O2 mole fraction must equal main_tuyere_O2_mole_fraction, which the 1D model "
        "reads (O2 + N2 only); none = O2 at main_tuyere_O2_mole_fraction, the rest N2")
    main_tuyere_gas_basis: str = param("mole", help="whether main_tuyere_gas_fractions are 'mass' or 'mole' "
                                       "fractions", choices=composition.BASES)
    main_tuyere_count: int = param(4, help="full model: number of main tuyeres, evenly spaced around the shaft at "
                                   "main_tuyere_height_m (ASSUMED: the thesis gives none)", bounds=(1, 64))
    main_tuyere_azimuth_deg: float = param(0.0, help="full model: azimuth of the first main tuyere about the shaft "
                                           "axis [deg], counter-clockwise from +x seen from above (0 = on the x+ "
                                           "side); the others follow every 360/main_tuyere_count (ASSUMED)",
                                           bounds=(0.0, 360.0), open_high=True)
    secondary_tuyere_count: int = param(4, help="full model: number of secondary tuyeres, evenly spaced around the "
                                        "shaft at secondary_tuyere_height_m (ASSUMED: the thesis gives none)",
                                        bounds=(1, 64))
    secondary_tuyere_azimuth_deg: float = param(45.0, help="full model: azimuth of the first secondary tuyere [deg], "
                                                "as main_tuyere_azimuth_deg (ASSUMED: between the four main "
                                                "tuyeres)", bounds=(0.0, 360.0), open_high=True)
    feed_region_height_m: tuple[float, float] | None = param(
        None, help="full model: heights [z_min, z_max] of the layer of the shaft in which feed parcels are inserted "
        "[m], 0 <= z_min < z_max <= the domain's height, at least one parcel deep (ASSUMED; none = the top "
        f"{FEED_LAYER_DEPTH_M} m of the shaft)")
    rosin_rammler_spread: float = param(3.0, help="full model: Rosin-Rammler spread n of the fed classes' constituent "
                                        "sizes within their ranges diameter_m..diameter_max_m [-] (ASSUMED: the thesis "
                                        "gives only the ranges of Table 6.1; 3 is moderately narrow, 1-5 is typical of "
                                        "crushed solids)", bounds=(0.0, 100.0), open_low=True)
    slag_tap_side: str = param("x+", help="full model: side wall of the single-cell slag tap (thesis §6.3: one cell "
                               "at the side wall and bottom; ASSUMED side)", choices=LATERAL_SIDES)
    slag_tap_height_m: float = param(0.0, help="full model: height of the slag tap above the shaft bottom [m], "
                                     "within the shaft [0, height) (thesis §6.3: at the bottom)",
                                     bounds=(0.0, None))
    remove_at_liquidus_until_s: float = param(0.0, help="full model: until this time [s] melting parcels are "
                                              "removed once at their liquidus and add no melt to the liquid (the "
                                              "thesis's initiation period, §6.3: 5000 s, MSW removed at 1573 K); "
                                              "0 = off", bounds=(0.0, None))


@dataclass(frozen=True, kw_only=True)
class Outputs:
    fields: bool = param(True, help="write ParaView fields where the model has them")
    checkpoint_interval_s: float = param(0.0, help="time between checkpoints [s]; 0 = only at the end",
                                         bounds=(0.0, None))


@dataclass(frozen=True, kw_only=True)
class Scene:
    """A whole scene. Optional sections are None when the scene does not have them."""

    scene: SceneInfo = param(help="name, kind, model")
    fluid: FluidSpec = param(help="the fluid (or gas) and its state")
    solids: tuple[SolidClass, ...] = param(help="solid classes")
    numerics: Numerics = param(help="time span and steps")
    physics: Physics = param(default_factory=Physics, help="physics switches and closures")
    liquid: str = param("", help="melt property set when the melt is its own phase, e.g. 'wax_liquid'")
    contacts: tuple[Contact, ...] = param((), help="DEM contact constants per pair")
    dem: DEM | None = param(None, help="DEM settings")
    grid: Grid | None = param(None, help="fluid grid")
    geometry: Geometry | None = param(None, help="domain")
    bed: Bed | None = param(None, help="packed bed layers (bed scenes)")
    gasifier: Gasifier | None = param(None, help="gasifier feeds (gasifier scenes)")
    outputs: Outputs = param(default_factory=Outputs, help="output switches")
    warnings: tuple[str, ...] = dataclasses.field(default=(), compare=False)
    path: str = dataclasses.field(default="", compare=False)

    def solid_class(self, name: str) -> SolidClass:
        for s in self.solids:
            if s.name == name:
                return s
        raise ConfigError(f"no solid class named {name!r}; classes: {[s.name for s in self.solids]}")


# --- parsing and overrides ----------------------------------------------------------


def parse_override(text: str) -> tuple[list[str], object]:
    """Split ``key.path=value``; the value is read as TOML (number, bool, array, string)."""
    if "=" not in text:
        raise ConfigError(f"override {text!r} must look like key.path=value")
    key, raw = text.split("=", 1)
    key = key.strip()
    if not key:
        raise ConfigError(f"override {text!r} has an empty key")
    try:
        value = tomllib.loads(f"v = {raw.strip()}")["v"]
    except tomllib.TOMLDecodeError:
        value = raw.strip()
    return key.split("."), value


def apply_overrides(data: dict, overrides: list[str] | tuple[str, ...]) -> dict:
    """Return a copy of ``data`` with each ``key.path=value`` set.

    Array-of-table elements are addressed by index or by their ``name``:
    ``solids.0.diameter_m=0.02`` or ``solids.ice.diameter_m=0.02``.
    """
    out = copy.deepcopy(data)
    for text in overrides:
        parts, value = parse_override(text)
        node = out
        for i, part in enumerate(parts[:-1]):
            where = ".".join(parts[: i + 1])
            if isinstance(node, list):
                node = _list_item(node, part, where)
            else:
                node = node.setdefault(part, {})
            if not isinstance(node, (dict, list)):
                raise ConfigError(f"override {text!r}: {where} is not a table")
        last = parts[-1]
        if isinstance(node, list):
            raise ConfigError(f"override {text!r}: name a field of an element, not the element")
        node[last] = value
    return out


def _list_item(items: list, key: str, where: str):
    if key.isdigit():
        idx = int(key)
        if idx >= len(items):
            raise ConfigError(f"override: {where} is out of range ({len(items)} elements)")
        return items[idx]
    for it in items:
        if isinstance(it, dict) and it.get("name") == key:
            return it
    raise ConfigError(f"override: no element named {key!r} at {where}")


def load_scene(path: str | Path, overrides: list[str] | tuple[str, ...] = ()) -> Scene:
    """Read, override, build and cross-check a scene file."""
    path = Path(path)
    try:
        raw = path.read_bytes()
    except OSError as exc:
        raise ConfigError(f"cannot read scene {str(path)!r}: {exc.strerror}") from None
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise ConfigError(f"scene {str(path)!r} is not UTF-8 text (byte 0x{raw[exc.start]:02x} at offset "
                          f"{exc.start}); save it as UTF-8 TOML") from None
    if "\x00" in text:
        raise ConfigError(f"scene {str(path)!r} is not a text file (it holds NUL bytes at offset "
                          f"{text.index(chr(0))}); give a TOML scene")
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(f"{path}: not valid TOML: {exc}") from None
    return scene_from_dict(data, overrides, str(path))


def scene_from_dict(data: dict, overrides=(), path: str = "") -> Scene:
    """Build a scene from an already parsed mapping (used by tests and sweeps)."""
    data = apply_overrides(data, overrides)
    scene = build(Scene, data)
    warnings = tuple(cross_check(scene))
    return dataclasses.replace(scene, warnings=warnings, path=path)


# --- cross-checks -------------------------------------------------------------------


#: Most output rows a run may write (t_end_s / output_interval_s): the rows are held in memory.
MAX_OUTPUT_ROWS = 10_000_000


def cross_check(scene: Scene) -> list[str]:
    """Checks across fields; raises ConfigError on errors, returns warnings."""
    from . import derived

    warns: list[str] = []
    names = [s.name for s in scene.solids]
    if len(set(names)) != len(names):
        raise ConfigError(f"solids: class names must be unique, got {names}")
    if not scene.solids:
        raise ConfigError("solids: at least one solid class is required")
    for i, s in enumerate(scene.solids):
        key = f"solids[{i}] ({s.name})"
        mat = derived.solid_material(scene, s)
        if s.T_solidus_K is not None or s.T_liquidus_K is not None:
            if mat.T_solidus_K is None or mat.T_liquidus_K is None:
                raise ConfigError(f"{key}: give both T_solidus_K and T_liquidus_K for material {s.material!r}")
            if mat.T_solidus_K >= mat.T_liquidus_K:
                raise ConfigError(
                    f"{key}: T_solidus_K = {mat.T_solidus_K} must be below T_liquidus_K = {mat.T_liquidus_K}")
        if mat.T_solidus_K is not None and mat.T_liquidus_K is not None and mat.T_solidus_K > mat.T_liquidus_K:
            raise ConfigError(f"{key}: solidus {mat.T_solidus_K} K above liquidus {mat.T_liquidus_K} K")
        if scene.physics.melting_law == "nonisothermal" and mat.melts and mat.isothermal:
            raise ConfigError(f"{key}: physics.melting_law = 'nonisothermal' needs T_solidus_K < T_liquidus_K, "
                              f"material {s.material!r} melts at one temperature {mat.T_solidus_K} K")
        if s.parcel_diameter_m is not None and s.parcel_factor != 1.0:
            raise ConfigError(f"{key}: give parcel_factor or parcel_diameter_m, not both")
        if s.parcel_diameter_m is not None and s.parcel_diameter_m < (s.diameter_max_m or s.diameter_m):
            raise ConfigError(f"{key}: parcel_diameter_m = {s.parcel_diameter_m} is smaller than the particles "
                              f"it holds ({s.diameter_max_m or s.diameter_m} m)")
        if s.diameter_max_m is not None and s.diameter_max_m < s.diameter_m:
            raise ConfigError(f"{key}: diameter_max_m = {s.diameter_max_m} is below diameter_m = {s.diameter_m}")
        if mat.melts and s.T_initial_K > mat.T_liquidus_K:
            raise ConfigError(f"{key}: T_initial_K = {s.T_initial_K} is above the liquidus {mat.T_liquidus_K} K: "
                              "the particle would be liquid")
    if scene.fluid.properties == "coolprop" and not scene.fluid.coolprop_name:
        raise ConfigError("fluid.coolprop_name is required when fluid.properties = 'coolprop'")
    ts = scene.fluid.T_schedule
    if ts and any(b[0] <= a[0] for a, b in zip(ts, ts[1:])):
        raise ConfigError("fluid.T_schedule: times must increase strictly")
    if scene.numerics.dt_s > scene.numerics.t_end_s:
        raise ConfigError(f"numerics.dt_s = {scene.numerics.dt_s} exceeds numerics.t_end_s = {scene.numerics.t_end_s}")
    rows = scene.numerics.t_end_s / scene.numerics.output_interval_s
    if rows > MAX_OUTPUT_ROWS:
        raise ConfigError(f"numerics.output_interval_s = {scene.numerics.output_interval_s} gives {rows:.3g} output "
                          f"rows over numerics.t_end_s = {scene.numerics.t_end_s}; allowed at most {MAX_OUTPUT_ROWS:.0e} "
                          f"(output_interval_s >= {scene.numerics.t_end_s / MAX_OUTPUT_ROWS:.3g} s)")
    if scene.numerics.output_interval_s > scene.numerics.t_end_s:
        warns.append(f"numerics.output_interval_s = {scene.numerics.output_interval_s} s exceeds numerics.t_end_s = "
                     f"{scene.numerics.t_end_s} s: only the first and the last rows are written")
    if scene.numerics.output_interval_s < scene.numerics.dt_s:
        warns.append(f"numerics.output_interval_s = {scene.numerics.output_interval_s} s is below numerics.dt_s = "
                     f"{scene.numerics.dt_s} s: one row per step is written")
    if scene.bed is not None:
        for j, layer in enumerate(scene.bed.layers):
            if layer.solid not in names:
                raise ConfigError(f"bed.layers[{j}].solid = {layer.solid!r} is not a solid class; classes "
                                  f"(solids[].name): {names}")
    if scene.scene.kind == "packed_bed" and scene.bed is None and scene.scene.model == "bed1d":
        raise ConfigError("scene.model = 'bed1d' needs a [bed] section with layers")
    if scene.scene.kind == "gasifier" and scene.gasifier is None:
        raise ConfigError("scene.kind = 'gasifier' needs a [gasifier] section")
    _check_geometry(scene)
    warns += _check_gasifier(scene)
    warns += _check_particle_step(scene)
    _check_lifted_assumptions(scene)
    warns += _check_contacts(scene, names)
    warns += _check_grid(scene)
    warns += _check_correlations(scene)
    return warns


#: Number of values of geometry.size_m per shape, and what they are.
SIZE_VALUES = {"box": (3, "[Lx, Ly, Lz]"), "cylinder": (2, "[diameter, height]"),
               "shaft": (3, "[bottom diameter, top diameter, height]")}


def _check_geometry(scene: Scene) -> None:
    """geometry.size_m has the values its shape needs; a cylinder's or a shaft's axis is the vertical z."""
    geo = scene.geometry
    if geo is None:
        return
    n, what = SIZE_VALUES[geo.shape]
    if geo.size_m and len(geo.size_m) != n:
        raise ConfigError(f"geometry.size_m = {list(geo.size_m)} has {len(geo.size_m)} values; geometry.shape = "
                          f"{geo.shape!r} needs {n}: {what} [m]")
    if geo.shape in ("cylinder", "shaft") and geo.flow_axis != "z":
        raise ConfigError(f"geometry.flow_axis = {geo.flow_axis!r} is not allowed with geometry.shape = {geo.shape!r}: "
                          "its axis is the vertical, z up (the full model's DEM and walls); allowed values: 'z'")


def domain_height_m(geometry) -> float | None:
    """Height of a domain along the vertical z [m] (box Lz, cylinder and shaft height); None without a size."""
    if geometry is None or not geometry.size_m:
        return None
    return float(geometry.size_m[-1])


def _check_gasifier(scene: Scene) -> list[str]:
    """The gas tables, the tuyeres, the feed region and the slag tap of a [gasifier] against each other and the
    domain (z up, bottom at z = 0, height ``domain_height_m``)."""
    from . import derived

    g = scene.gasifier
    if g is None:
        return []
    warns = []
    composition.fraction_vector(g.initial_gas_fractions, "gasifier.initial_gas_fractions", g.initial_gas_basis)
    if g.main_tuyere_gas_fractions is not None:
        key = "gasifier.main_tuyere_gas_fractions"
        x_O2 = composition.mole_fraction_of("O2", g.main_tuyere_gas_fractions, g.main_tuyere_gas_basis, key)
        tol = composition.MASS_FRACTION_SUM_TOLERANCE
        if abs(x_O2 - g.main_tuyere_O2_mole_fraction) > tol:
            raise ConfigError(f"{key}: O2 mole fraction {x_O2:.10g} differs from gasifier.main_tuyere_O2_mole_fraction = "
                              f"{g.main_tuyere_O2_mole_fraction!r}; allowed within {tol} of it (the 1D model reads "
                              "main_tuyere_O2_mole_fraction)")
    height = domain_height_m(scene.geometry)
    top = "inf" if height is None else f"{height!r}"
    where = "" if height is None else " (geometry.size_m[-1], the domain's height)"
    for name in ("main_tuyere_height_m", "secondary_tuyere_height_m"):
        value = getattr(g, name)
        if height is not None and value > height:
            raise ConfigError(f"gasifier.{name} = {value!r} is outside the shaft's wall; allowed [0.0, {top}]{where}")
    if not g.secondary_tuyere_height_m > g.main_tuyere_height_m:
        raise ConfigError(f"gasifier.secondary_tuyere_height_m = {g.secondary_tuyere_height_m!r} is not above "
                          f"gasifier.main_tuyere_height_m = {g.main_tuyere_height_m!r}; allowed "
                          f"({g.main_tuyere_height_m!r}, {top}]")
    if g.feed_region_height_m is not None:
        z_min, z_max = g.feed_region_height_m
        if not (0.0 <= z_min < z_max and (height is None or z_max <= height)):
            raise ConfigError(f"gasifier.feed_region_height_m = {list(g.feed_region_height_m)} is outside the domain; "
                              f"allowed [z_min, z_max] with 0.0 <= z_min < z_max <= {top}{where}")
    if height is not None:
        z_min, z_max = derived.feed_region_height_m(scene)
        fed = [(i, s) for i, s in enumerate(scene.solids)
               if s.name in GASIFIER_FEED_RATE_KEYS and getattr(g, GASIFIER_FEED_RATE_KEYS[s.name]) > 0.0]
        if fed:
            i, s = max(fed, key=lambda item: derived.parcel_diameter_m(item[1]))
            d = derived.parcel_diameter_m(s)
            if z_max - z_min < d:
                raise ConfigError(f"gasifier.feed_region_height_m = [{z_min!r}, {z_max!r}] is {z_max - z_min:.4g} m deep, "
                                  f"less than the {d!r} m parcel of solids[{i}] ({s.name}); allowed z_max - z_min >= "
                                  f"{d!r} m")
    if height is not None and not g.slag_tap_height_m < height:
        raise ConfigError(f"gasifier.slag_tap_height_m = {g.slag_tap_height_m!r} is outside the shaft; allowed "
                          f"[0.0, {top}){where}")
    if g.slag_tap_height_m > g.main_tuyere_height_m:
        warns.append(f"gasifier.slag_tap_height_m = {g.slag_tap_height_m!r} m is above gasifier.main_tuyere_height_m "
                     f"= {g.main_tuyere_height_m!r} m: the melt collects in the hearth below the main tuyeres")
    if g.remove_at_liquidus_until_s > scene.numerics.t_end_s:
        warns.append(f"gasifier.remove_at_liquidus_until_s = {g.remove_at_liquidus_until_s!r} s exceeds "
                     f"numerics.t_end_s = {scene.numerics.t_end_s!r} s: the whole run is the initiation period")
    return warns


def _check_contacts(scene: Scene, names: list[str]) -> list[str]:
    from . import contact, derived

    warns = []
    if scene.contacts and scene.dem is None:
        raise ConfigError("contacts are given but there is no [dem] section with dt_s")
    for i, c in enumerate(scene.contacts):
        key = f"contacts[{i}]"
        for n in c.pair:
            if n != "wall" and n not in names:
                raise ConfigError(f"{key}.pair names {n!r}, which is neither a solid class nor 'wall'; classes: {names}")
        if c.pair == ("wall", "wall"):
            raise ConfigError(f"{key}.pair: a wall-wall contact means nothing")
        # Sakai scaling multiplies force and mass of a parcel by N_p, so the collision
        # time is that of the constituent particles with the given spring (thesis §5.3).
        masses = [math.inf if n == "wall" else derived.particle_mass_kg(scene, scene.solid_class(n)) for n in c.pair]
        m12 = float(contact.reduced_mass_kg(masses[0], masses[1]))
        t_coll = float(contact.collision_time_s(c.spring_N_m, m12, c.restitution))
        steps = t_coll / scene.dem.dt_s
        hard = contact.MIN_STEPS_PER_COLLISION
        rec = contact.RECOMMENDED_STEPS_PER_COLLISION
        if steps < hard:
            sizes = ", ".join(f"solids[{names.index(n)}].diameter_m = {scene.solid_class(n).diameter_m}"
                              for n in dict.fromkeys(c.pair) if n != "wall")
            raise ConfigError(
                f"dem.dt_s = {scene.dem.dt_s} is too large for {key} {c.pair}: collision time {t_coll:.4g} s "
                f"(spring_N_m = {c.spring_N_m}, {sizes}) gives {steps:.3g} steps per collision; at least {hard} "
                f"are required (dt_s <= {t_coll / hard:.3g} s), {rec} recommended (thesis §4.3.3)")
        if steps < rec:
            warns.append(f"{key} {c.pair}: {steps:.3g} DEM steps per collision at the start, below the "
                         f"recommended {rec} (thesis §4.3.3); melting shrinks the particles and shortens it further")
    return warns


#: The lumped step against the particle's heating time constant tau = rho c_p d / (6 h): above the
#: first fraction a warning (the step error of the exponential heating is of order dt / tau), above the
#: second the step is refused (a step longer than tau skips most of the heating).
STEP_WARN_FRACTION, STEP_REFUSE_FRACTION = 0.1, 1.0


def _check_particle_step(scene: Scene) -> list[str]:
    """Single-particle scenes: ``numerics.dt_s`` against each class's heating time constant."""
    from . import convection, derived

    if scene.scene.kind != "single_particle" or scene.physics.nusselt == "mixed_convection":
        return []
    fl = derived.fluid_state(scene)
    out = []
    dt = scene.numerics.dt_s
    for i, s in enumerate(scene.solids):
        mat = derived.solid_material(scene, s)
        h = float(convection.particle_h_W_m2K(
            s.diameter_m, scene.fluid.velocity_m_s, fl.density_kg_m3, fl.viscosity_Pa_s, fl.conductivity_W_mK,
            fl.cp_J_kgK * fl.viscosity_Pa_s / fl.conductivity_W_mK, scene.physics.nusselt,
            scene.physics.nusselt_constant, scene.physics.nusselt_factor))
        if not h > 0.0:
            continue
        tau = mat.density_kg_m3 * mat.cp_J_kgK * s.diameter_m / (6.0 * h)
        if dt > STEP_REFUSE_FRACTION * tau:
            raise ConfigError(f"numerics.dt_s = {dt} exceeds the heating time constant {tau:.3g} s of solids[{i}] "
                              f"({s.name}): the step would skip the heating; allowed (0, {tau:.3g}], "
                              f"below {STEP_WARN_FRACTION * tau:.3g} s recommended")
        if dt > STEP_WARN_FRACTION * tau:
            out.append(f"numerics.dt_s = {dt} is {dt / tau:.2g} of the heating time constant {tau:.3g} s of "
                       f"solids[{i}] ({s.name}): the step error is of that order; below "
                       f"{STEP_WARN_FRACTION * tau:.3g} s recommended")
    return out


def _check_lifted_assumptions(scene: Scene) -> None:
    """Softening laws and contact conduction: what each needs of the classes (ConfigError naming the key)."""
    from . import derived, softening

    phys = scene.physics
    if phys.softening and not any(s.softening is not None for s in scene.solids):
        raise ConfigError("physics.softening = true needs a [solids.softening] table on at least one melting class")
    for i, s in enumerate(scene.solids):
        if s.softening is not None:
            mat = derived.solid_material(scene, s)
            if not mat.melts:
                raise ConfigError(f"solids[{i}].softening: class {s.name!r} ({s.material}) does not melt; a softening "
                                  "law needs a liquidus")
            softening.law_from_scene(scene, s, f"solids[{i}].softening")
        if phys.contact_conduction and s.conductivity_W_mK is None:
            if derived.solid_material(scene, s).conductivity_W_mK is None:
                raise ConfigError(f"solids[{i}].conductivity_W_mK: physics.contact_conduction = true needs a "
                                  f"conductivity for class {s.name!r}; material {s.material!r} has none in "
                                  "data/materials.csv; allowed (0.0, 500.0] W/(m K)")


#: Cell-to-particle size ratio below which the plain cell kernel is invalid (thesis §3.2.3).
MIN_CELL_TO_PARTICLE_RATIO = 1.63


def _check_grid(scene: Scene) -> list[str]:
    from . import derived

    if scene.grid is None:
        return []
    if scene.geometry is not None and scene.geometry.size_m:
        smallest = min(scene.geometry.size_m)
        if scene.grid.cell_size_m > smallest:
            raise ConfigError(f"grid.cell_size_m = {scene.grid.cell_size_m} exceeds the domain's smallest extent "
                              f"{smallest} m (geometry.size_m = {list(scene.geometry.size_m)}): the grid would be one "
                              f"cell across; allowed (0, {smallest}]")
    d_max = max(derived.parcel_diameter_m(s) for s in scene.solids)
    if scene.physics.fluid_coupling == "local_cell" and scene.grid.cell_size_m < d_max:
        i = max(range(len(scene.solids)), key=lambda k: derived.parcel_diameter_m(scene.solids[k]))
        raise ConfigError(f"grid.cell_size_m = {scene.grid.cell_size_m} is smaller than the parcel of solids[{i}] "
                          f"({d_max:.4g} m from solids[{i}].diameter_m = {scene.solids[i].diameter_m}): with "
                          f"physics.fluid_coupling = 'local_cell' the particle sits in that cell; allowed "
                          f"[{d_max:.4g}, inf)")
    ratio = scene.grid.cell_size_m / d_max
    if scene.grid.kernel == "cell" and ratio < MIN_CELL_TO_PARTICLE_RATIO:
        raise ConfigError(
            f"grid.cell_size_m = {scene.grid.cell_size_m} gives a cell-to-particle ratio {ratio:.3g} < "
            f"{MIN_CELL_TO_PARTICLE_RATIO} with grid.kernel = 'cell' (thesis §3.2.3); use the 'gaussian' kernel "
            f"or cells >= {MIN_CELL_TO_PARTICLE_RATIO * d_max:.3g} m")
    if ratio < MIN_CELL_TO_PARTICLE_RATIO:
        return [f"grid: cell-to-particle ratio {ratio:.3g} < {MIN_CELL_TO_PARTICLE_RATIO}; the Gaussian kernel "
                "spreads the particle volume (thesis §4.2.3)"]
    return []


def _check_correlations(scene: Scene) -> list[str]:
    from . import correlations, derived

    name = scene.physics.nusselt
    if name == "constant":
        return []
    out = []
    fl = derived.fluid_state(scene)
    for s in scene.solids:
        Re, Pr = derived.particle_reynolds_prandtl(fl, s.diameter_m, scene.fluid.velocity_m_s)
        for msg in correlations.check_validity(name, Re, Pr, strict=scene.physics.strict_validity):
            out.append(f"solids {s.name!r}: {msg}")
    return out


__all__ = ["Scene", "load_scene", "scene_from_dict", "apply_overrides", "domain_height_m", "REQUIRED"]
