"""A one-cell-wide column of the full model built from a 1D gasifier state, for the full-against-reduced check.

The column has the 1D shaft's cells (heights from the main tuyeres to the top) and its cross-section
as one square cell per height; its gas starts from the 1D gas leaving each cell (after the cell's
kinetics: a well-mixed cell holds what leaves it), its
solids are the 1D layers spread into the cells (`reduced.gasifier1d.column.Column.spread`): every
piece of a layer in a cell becomes one parcel of that class holding the piece's particles (N_p = its
count) at the cell's centre height. The main and secondary tuyere gas enter in the cells where the
1D model injects them (`GasSource`). The parcels overlap (a parcel holds a layer's piece of a cell), so
they do not collide as DEM spheres: either they are held in place (`FixedParcels`; the bed is the 1D bed
by construction), or, with ``moving``, they descend as a plug and the 1D model's feed enters on top
(`plug_column`), so the column can reach a steady state of its own. The check isolates what the full
model adds on the same bed: its gas (transport, variable density, finite-rate chemistry by splitting),
the parcels' laws in that gas, the melt as a phase. Valid for a cylindrical shaft (one cross-section for
all heights).
"""
from __future__ import annotations

import math

import numpy as np

from cdmelt.toolkit import composition, melting
from cdmelt.toolkit.composition import normal_flow_kg_s
from cdmelt.toolkit import particle_laws as pl
from cdmelt.toolkit.errors import ConfigError
from cdmelt.toolkit.gasmix import SPECIES

from ..dem.particles import Particles
from ..dem.radiation import radiation_data
from ..fluids import FlowState, FluidPhase, FluidSolver, SolverSettings
from ..fluids.interphase import PhasePair, gas_liquid_drag, gas_liquid_heat
from ..fluids.state import LiquidOutlet
from ..grid import Grid, Patch
from ..reactive_particles import CLASS_NAMES, ParcelLawSettings
from ..reacting.mixture_viscosity import MixtureTransport
from .bed import ReactingBedParts
from .boundaries import GasSource, WallLoss
from .plug_column import LayerFeed, PlugFlowParcels
from .build import SLAG_CP_J_KGK, SLAG_K_W_MK, gas_phase

MIN_PARCEL_PARTICLES = 1.0
"""Pieces of a layer holding fewer particles than this are left out (a DEM parcel holds at least one)."""


class FixedParcels:
    """The parcels of a held bed in the engine's place: they neither move nor collide."""

    def __init__(self, particles: Particles):
        self.p = particles

    def run(self, n_steps: int) -> None:
        """The parcels stay where they are."""

    def add(self, x_m, diameter_m, density_kg_m3, cls, n_p=1.0, v_m_s=None, T_K=0.0):
        return self.p.add(x_m, diameter_m, density_kg_m3, cls, n_p, v_m_s, T_K)

    def remove(self, mask) -> None:
        self.p.permute(np.flatnonzero(~np.asarray(mask, bool)))


def column_from_shaft(shaft, dt_s: float = 0.01, hold_solids: bool = False, moving: bool = False,
                      solids_time_factor: float = 1.0, layer_interval_s: float | None = None,
                      liquid_from_reduced: bool = False, relax_alpha: float = 0.5) -> tuple[ReactingBedParts, dict]:
    """The full model's column of a 1D ``shaft`` (`reduced.gasifier1d.transient.Shaft`) and what was left
    out building it ({'left_out_mass_kg', 'bed_mass_kg', 'parcels'}). ``hold_solids``: every parcel keeps
    its 1D state (`ReactingBedParts.hold_solids`); off by default, since a snapshot's cohort whose law acts
    within one 1D step (a devolatilizing MSW layer) would then release at its instantaneous rate for ever,
    far above the steady bed's average. ``moving``: the parcels descend as a plug at the 1D bed's voidage
    and the 1D feed enters every ``layer_interval_s`` of solids' time (default the 1D step), with
    ``solids_time_factor`` (`ReactingBedParts.solids_time_factor`). ``liquid_from_reduced``: the slag phase
    starts with the 1D hold-up of each cell (its ash and char, at the 1D liquid's temperature, the gas's
    where a cell holds none), at rest; else it starts empty. The melt then relaxes from the 1D hold-up
    instead of filling the column on the fluid's time (about holdup / melt rate: 15 min for the scene's).
    ``relax_alpha``: the slag fraction's under-relaxation between outer iterations (`SolverSettings.relax_alpha`;
    a converged step does not depend on it, the number of outer iterations does)."""
    if moving and hold_solids:
        raise ConfigError("moving = True with hold_solids = True: a held bed does not move (allowed: one of them)")
    prm, g1 = shaft.params, shaft.grid
    if not math.isclose(prm.bottom_diameter_m, prm.top_diameter_m):
        raise ConfigError(f"bottom_diameter_m = {prm.bottom_diameter_m!r} and top_diameter_m = {prm.top_diameter_m!r}: "
                          f"the one-cell column stands for a cylindrical shaft (allowed: equal diameters)")
    if shaft.gas is None or not np.all(np.isfinite(shaft.gas.T_K)):
        raise ConfigError("the 1D shaft has no gas state yet: step it (or solve its steady state) first")
    n = g1.n
    side = math.sqrt(float(g1.area_m2[0]))
    z0, z1 = float(g1.z_lo_m[0]), float(g1.z_hi_m[-1])
    patches = {"z-": Patch("wall"), "z+": Patch("outlet", T_K=float(shaft.gas.T_out_K[-1])),
               **{s: Patch("symmetry") for s in ("x-", "x+", "y-", "y+")}}
    grid = Grid((1, 1, n), (side, side, z1 - z0), (-0.5 * side, -0.5 * side, z0), patches)
    if not np.allclose(grid.h[2], g1.z_hi_m - g1.z_lo_m):
        raise ConfigError("the 1D shaft's cells are not uniform: the column needs uniform cells")
    Y = composition.mass_from_mole(np.maximum(shaft.gas.X_out, 0.0))
    gas = gas_phase(prm.pressure_Pa, {sp: float(y) for sp, y in zip(SPECIES, Y[0]) if y > 0.0})
    slag = FluidPhase("slag", prm.liquid_slag_density_kg_m3, prm.liquid_slag_viscosity_Pa_s, SLAG_CP_J_KGK, SLAG_K_W_MK)
    tap = np.zeros(grid.shape, bool)
    tap[0, 0, 0] = True
    solver = FluidSolver(grid, SolverSettings(gravity_m_s2=(0.0, 0.0, -9.81), tol=1e-9, max_halvings=3,
                                              relax_alpha=relax_alpha),
                         MixtureTransport(), pairs=[PhasePair(0, 1, gas_liquid_drag(0, 1), gas_liquid_heat(0, 1))],
                         outlets=[LiquidOutlet("slag", tap)], particle_drag={"slag": "gidaspow"})
    spread, _solid, _bulk = shaft.column.spread(g1, prm.bed_voidage)
    x, d, n_p, cls, states = [], [], [], [], []
    left_out = bed = 0.0
    for q in range(spread.layer.size):
        layer, cell, w = int(spread.layer[q]), int(spread.cell[q]), float(spread.weight[q])
        for c in range(len(CLASS_NAMES)):
            count = float(shaft.column.counts[layer, c]) * w
            s = shaft.column.states[c][layer]
            m = float(s[:pl.N_MASSES].sum())
            if count <= 0.0 or m <= 0.0:
                continue
            bed += count * m
            if count < MIN_PARCEL_PARTICLES:
                left_out += count * m
                continue
            x.append((0.0, 0.0, float(g1.z_m[cell])))
            d.append(float(pl.particle_diameter_m_nb(shaft.classes[c], s)))
            n_p.append(count)
            cls.append(c)
            states.append(s)
    states = np.array(states).reshape(-1, pl.N_STATE)
    d = np.array(d)
    mass = states[:, :pl.N_MASSES].sum(axis=1)
    particles = Particles()
    if len(d):
        particles.add(np.array(x), d, mass / (math.pi * d ** 3 / 6.0), np.array(cls), n_p=np.array(n_p),
                      T_K=states[:, pl.STATE_T_K])
    state = FlowState.at_rest(grid, [gas, slag], [1.0, 0.0], float(shaft.gas.T_out_K[0]))
    f = state.fields[0]
    f.T_K = np.asarray(shaft.gas.T_out_K, float).reshape(grid.shape)
    f.Y = np.moveaxis(Y, -1, 0).reshape((len(SPECIES),) + grid.shape).copy()
    f.h_J_kg = gas.ideal_gas.thermo.enthalpy_J_kg(f.T_K, f.Y)
    f.rho_kg_m3 = gas.ideal_gas.density_kg_m3(f.T_K, f.Y)
    liquid_components = None
    if liquid_from_reduced:
        liquid_components = _liquid_from_shaft(shaft, state, grid)
    main_Y, air_Y = (composition.mass_fraction_table({"O2": x, "N2": 1.0 - x}, "mole", key) for x, key in
                     ((prm.main_tuyere_O2_mole_fraction, "main_tuyere_O2_mole_fraction"),
                      (prm.secondary_air_O2_mole_fraction, "secondary_air_O2_mole_fraction")))
    # the main-tuyere gas into the cells the 1D shaft spreads it over (its blast height), each cell its share
    share = np.asarray(shaft.main_tuyere_share, float)
    main_kg_s = normal_flow_kg_s(prm.main_tuyere_Nm3_h, main_Y)
    sources = []
    for i in np.flatnonzero(share > 0.0):
        cell = np.zeros(grid.shape, bool)
        cell[0, 0, i] = True
        name = "main_tuyeres" if np.count_nonzero(share) == 1 else f"main_tuyeres, cell {i}"
        sources.append(GasSource(name, cell, main_kg_s * float(share[i]), main_Y, prm.tuyere_gas_T_K))
    cell = np.zeros(grid.shape, bool)
    cell[0, 0, g1.secondary_cell] = True
    sources.append(GasSource("secondary_tuyeres", cell, normal_flow_kg_s(prm.secondary_tuyere_Nm3_h, air_Y), air_Y,
                             prm.tuyere_gas_T_K))
    sources = tuple(sources)
    settings = ParcelLawSettings(prm.slag_latent_J_kg, prm.f_h, melting.NONISOTHERMAL_MODES[prm.melting_mode],
                                 pl.WATER_BOILING_POINT_K, False)
    engine, feed = FixedParcels(particles), None
    if moving:
        engine = PlugFlowParcels(particles, z0, z1, side * side, prm.bed_voidage)
        feed = LayerFeed((prm.msw_feed_kg_h, prm.coal_feed_kg_h, prm.slag_recycle_kg_h),
                         (prm.msw_diameter_m, prm.coal_diameter_m, prm.slag_diameter_m), prm.feed_T_K,
                         prm.dt_s if layer_interval_s is None else layer_interval_s)
    parts = ReactingBedParts(grid=grid, solver=solver, state=state, engine=engine, law_states=states,
                             law_settings=settings, dt_s=dt_s, dem_substeps=1, kernel="cell", gas_sources=sources,
                             feed=feed, solids_time_factor=solids_time_factor,
                             liquid_components_kg=liquid_components,
                             wall_loss=WallLoss(prm.wall_htc_W_m2K, prm.ambient_T_K,
                                                np.asarray(g1.wall_area_m2, float).reshape(grid.shape)),
                             film_diffusion=prm.film_diffusion, hold_solids=hold_solids,
                             radiation=(radiation_data(prm.bed_emissivity, prm.bed_particle_conductivity_W_mK)
                                        if prm.bed_conduction else None))
    return parts, {"left_out_mass_kg": left_out, "bed_mass_kg": bed, "parcels": len(d)}


def _liquid_from_shaft(shaft, state, grid) -> np.ndarray:
    """Put the 1D shaft's liquid hold-up into ``state``'s slag phase (fraction and enthalpy per cell);
    returns the melt's component masses [kg] (`particle_laws` slots)."""
    held = shaft.holdup
    if shaft.liquid is None:
        raise ConfigError("liquid_from_reduced = True but the 1D shaft has no liquid state yet: step it first")
    m_kg = np.asarray(held.mass_kg(), float)
    slag, f = state.phases[1], state.fields[1]
    alpha = m_kg / (slag.rho_kg_m3 * grid.cell_volume_m3)
    if np.any(alpha >= 1.0):
        i = int(np.argmax(alpha))
        raise ConfigError(f"liquid_from_reduced: the 1D hold-up of cell {i} ({m_kg[i]:.6g} kg) fills the cell "
                          f"(fraction {alpha[i]:.6g}, allowed < 1)")
    T = np.asarray(shaft.liquid.T_K, float)
    T = np.where(np.isfinite(T) & (m_kg > 0.0), T, state.fields[0].T_K.ravel())
    f.alpha = alpha.reshape(grid.shape)
    f.h_J_kg = np.asarray(slag.enthalpy_J_kg(T), float).reshape(grid.shape)
    comps = np.zeros(pl.N_MASSES)
    comps[pl.ASH], comps[pl.CHAR] = float(np.sum(held.ash_kg)), float(np.sum(held.char_kg))
    return comps


__all__ = ["FixedParcels", "column_from_shaft"]
