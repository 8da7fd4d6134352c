"""A reacting CFD-DEM bed: reactive parcels in a reacting ideal gas, their melt as the slag phase.

One fluid step of length dt (the operator splitting; docs/theory/fullmodel_gasifier.md):

1. the gas at the parcels (its local density, c_p, viscosity, conductivity and composition) gives each
   parcel's drag coefficient (`coupling.ParticleExchange`, Gidaspow), and its heat conductance G and char
   film conductances as the 1D gasifier's cohorts take them (`ReactingBed.transfer`);
2. the DEM sub-steps move the parcels (implicit drag towards the sampled gas, buoyancy in it);
   the feed inserts new parcels (`dem.feed`);
3. the reacting gas step (`reacting.ReactingGasStep`: chemistry split around the fluid step) with the
   parcels' fraction, drag and the heat exchange G (T_p - T_g) implicit at the new gas temperature, the
   tuyere gas as sources in its cells, the wall loss, last step's pending heat and melt;
4. the particle laws (`reactive_particles.step_parcels`) over dt on the new gas: the species they
   release and take and the energy those carry enter the gas at once (`gas_exchange.apply_to_gas`),
   with each parcel's uptake limited to what its cell holds (`gas_exchange.uptake_factors`: the laws
   are re-run on scaled partial pressures); what their heat differs from the G (T_g - T_p) dt the gas
   gave, and their melt, enter at the next step (pending stores); removed parcels leave the DEM;
5. the ledger of mass, energy (formation included) and the elements C, H, O, N and ash: stores
   (gas, liquid, particles, pending) and flows (inlets, outlets, tuyeres, feed, tap, wall loss,
   discarded solids, the fluid scheme's defects); its closure is checked every step.
"""
from __future__ import annotations

import time
from dataclasses import dataclass, field, replace

import numpy as np

from cdmelt.toolkit import particle_laws as pl
from cdmelt.toolkit.errors import ConfigError, SolverDivergedError
from cdmelt.toolkit.gasmix import SPECIES, char_reactant_diffusivities_m2_s
from cdmelt.toolkit.particle_laws import ASH, N_MASSES, STATE_M_SOLIDUS_KG, STATE_T_K

from ..coupling import CellSources, ParticleExchange, build_coupling, make_kernel
from ..coupling.exchange import FluidAtParticles
from ..dem.feed import Feed, FeedBatch
from ..fluids.gas import composition_vector
from ..fluids.solver import phase_inventory, species_inventory_kg
from ..ledger import Ledger
from ..reactive_particles import (CLASS_NAMES, ParcelFluid, ParcelGas, ParcelLawSettings, constituent_diameter_m,
                                  parcel_classes, parcel_enthalpy_J, parcel_transfer, step_parcels)
from ..reacting.gas_step import ReactingGasStep
from .accounts import QUANTITIES, add, component_amounts, species_amounts, zero
from .boundaries import WallLoss, lateral_wall_area_m2
from .gas_exchange import GasExchange, apply_to_gas, cell_gas_mass_kg, parcel_factors, uptake_factors
from .plug_column import LayerFeed

FLUID_STORES = ("gas", "liquid", "pending_melt", "pending_heat")
"""Accounts that advance in the fluids' time (`ReactingBedParts.solids_time_factor`); 'particles' is the solids'."""
FLUID_FLOWS = ("tuyeres", "wall_loss", "gas_in", "gas_out", "gas_defect", "slag_tap", "liquid_defect")
"""Ledger flows through the fluids' boundaries and schemes, integrated over the fluid step."""
SOLID_FLOWS = ("feed", "discarded", "left_domain", "solids_renewed")
"""Ledger flows of the solids, integrated over the solids' step."""
UPTAKE_ITERATIONS = 6
"""Re-runs of the particle laws on scaled partial pressures before an overdrawn cell stops the run."""
EXPLICIT_LIMIT = 1.0
"""Largest heat left to the next step over the heat content (m c_p + G dt) T it meets in a cell [-]: beyond it
the deferred heat could take the cell below 0 K (`ReactingBed._check_explicit_exchange`)."""


@dataclass
class ReactingBedParts:
    """What a reacting bed is made of (the gasifier builder or a test assembles it).

    ``state``'s phase 0 is an ideal gas; phase 1, if present, is the slag melt. The engine's particle
    class index is the parcel class id (`reactive_particles.CLASS_NAMES`: 0 msw, 1 coal, 2 slag) and
    ``law_states`` (n, N_STATE) holds the constituent state of each of its particles in the engine's order.
    ``dem_substeps`` DEM steps make one fluid step ``dt_s``.
    """

    grid: object
    solver: object
    state: object
    engine: object
    law_states: np.ndarray
    law_settings: ParcelLawSettings
    dt_s: float
    dem_substeps: int
    kernel: str = "cell"
    splitting: str = "strang"
    drag: str = "gidaspow"
    feed: Feed | LayerFeed | None = None
    gas_sources: tuple = ()
    wall_loss: WallLoss | None = None
    film_diffusion: bool = True
    """Char reactions limited by film diffusion in series with the kinetics, as the 1D gasifier (not in the
    thesis, which states kinetics alone)."""
    remove_at_liquidus_until_s: float = 0.0
    """Until this time [s] melting parcels are removed at their liquidus and no melt is added (the thesis's
    initiation period, ``ParcelLawSettings.remove_at_liquidus``); the laws' settings apply after it."""
    hold_solids: bool = False
    """Hold every parcel at its state (a steady bed whose descending solids renew each cell, as a 1D steady
    state's): the laws' products still enter the gas and the melt, and what they used is booked as the flow
    'solids_renewed'; no parcel is removed."""
    radiation: object | None = None
    """`dem.radiation.RadiationData` of the bed's particle-particle radiation between cells (None: off)."""
    chemistry_threads: int = 1
    liquid_components_kg: np.ndarray | None = None
    """Component masses (`particle_laws` slots, (N_MASSES,)) [kg] of the melt that ``state``'s slag phase holds
    at the start; None: the slag phase starts empty. Their sum must be the phase's mass."""
    solids_time_factor: float = 1.0
    """S [-], >= 1: per fluid step dt the solids (particle laws, feed, radiation) advance by S dt while the gas
    and the melt advance by dt and receive the parcels' exchange as rates, 1/S of what the parcels gave over
    S dt. A pseudo-transient path to a steady state: at a steady state every time derivative is zero, so the
    state is the same for any S; the path to it is physical only at S = 1 (docs/theory/fullmodel_gasifier.md).
    The ledger is kept in the solids' time: the fluids' flows count S times, and S - 1 times the fluids' change
    of store is the flow 'fluid_time_scaling' (zero at a steady state). The DEM steps (``dem_substeps``) are
    the engine's own; with S > 1 the engine should be one whose motion does not integrate time (a
    `plug_column.PlugFlowParcels`)."""


@dataclass
class PendingMelt:
    """Melt of the last parcel step, entering the liquid at the next fluid step (per parcel rows)."""

    x_m: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))
    v_m_s: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))
    components_kg: np.ndarray = field(default_factory=lambda: np.zeros((0, N_MASSES)))
    enthalpy_J: np.ndarray = field(default_factory=lambda: np.zeros(0))

    def amounts(self) -> dict:
        return component_amounts(self.components_kg.sum(axis=0), float(self.enthalpy_J.sum()))


class ReactingBed:
    """A reacting bed in memory: `step` advances it by one fluid step; `ledger` balances every step."""

    def __init__(self, parts: ReactingBedParts, log=None):
        self.parts = parts
        self.log = log
        g, st = parts.grid, parts.state
        if st.phases[0].ideal_gas is None:
            raise ConfigError(f"reacting bed: phase 0 {st.phases[0].name!r} must be an ideal gas")
        if not (parts.dt_s > 0 and int(parts.dem_substeps) >= 1):
            raise ConfigError(f"reacting bed: dt_s = {parts.dt_s!r} (> 0) and dem_substeps = {parts.dem_substeps!r} "
                              f"(>= 1) required")
        p = parts.engine.p
        S = parts.solids_time_factor
        if isinstance(S, bool) or not (S >= 1.0 and np.isfinite(S)):
            raise ConfigError(f"reacting bed: solids_time_factor = {S!r} is outside the allowed range [1, inf)")
        if S != 1.0 and parts.hold_solids:
            raise ConfigError(f"reacting bed: solids_time_factor = {S!r} with hold_solids: a held bed has no solids' "
                              "time (allowed: 1)")
        if parts.law_states.shape != (len(p), pl.N_STATE):
            raise ConfigError(f"reacting bed: law_states shape {parts.law_states.shape}; need ({len(p)}, {pl.N_STATE})")
        self.three = len(st.phases) > 1
        self.classes = parcel_classes()
        self.kernel = make_kernel(g, parts.kernel, particle_diameter_m=float(2.0 * p.radius_m.max()) if len(p) else None)
        self.exchange = ParticleExchange(drag=parts.drag)
        self.film = np.zeros((0, 3))
        self.h_constituent = np.zeros(0)   # h of each parcel's constituent in the step [W/(m2 K)] (`transfer`)
        self.reacting = ReactingGasStep(parts.solver, splitting=parts.splitting, n_threads=parts.chemistry_threads)
        self.molar_mass = st.phases[0].ideal_gas.thermo.molar_mass_kg_mol
        self.states = {int(pid): parts.law_states[i].copy() for i, pid in enumerate(p.pid)}
        self.feed_state = parts.feed.start() if parts.feed is not None else None
        self.wall_area_m2 = None
        if parts.wall_loss is not None:
            given = parts.wall_loss.area_m2
            self.wall_area_m2 = lateral_wall_area_m2(g) if given is None else np.asarray(given, float).reshape(g.shape)
        self.liquid_offset_J_kg = self._liquid_offset() if self.three else 0.0
        self.liquid_components_kg = self._start_liquid_components()
        self.pending_melt = PendingMelt()
        self.pending_heat = (np.zeros((0, 3)), np.zeros(0))   # positions and energy for the gas [J]
        self.heat_src = CellSources(g)
        self.melt_src = CellSources(g)
        self.ledger = Ledger(quantities=QUANTITIES)
        self._sync_particles()
        if len(p):   # the gas starts around the parcels
            alpha_s = self.kernel.deposit(p.x, p.volume_m3) / g.cell_volume_m3
            st.fields[0].alpha = np.where(g.fluid, 1.0 - alpha_s - sum(fq.alpha for fq in st.fields[1:]), 0.0)
        self.ledger.open(self.stores())
        self.fluid_stored = self._fluid_stored(self.ledger.stores)
        self.solids_time_s = float(st.time_s)
        self.max_closure = {q: 0.0 for q in QUANTITIES}
        self.timers = {k: 0.0 for k in ("coupling", "dem", "fluid", "chemistry", "particles", "ledger")}
        self.counts = {"fed": 0, "removed": 0, "uptake_reruns": 0, "unconverged_steps": 0, "steps_beyond_residence": 0,
                       "steps_gas_replaced": 0}
        self.last_report = None
        self.last_exchange = None
        self.worst = {}   # largest explicit exchange ratios so far (`_check_explicit_exchange`)

    # ------------------------------------------------------------------ state helpers

    @property
    def particles(self):
        return self.parts.engine.p

    def law_state_array(self) -> np.ndarray:
        """Constituent states in the engine's current particle order, (n, N_STATE)."""
        p = self.particles
        return np.array([self.states[int(i)] for i in p.pid]).reshape(len(p), pl.N_STATE)

    def _class_id(self):
        return self.particles.cls.astype(np.int64)

    def _start_liquid_components(self) -> np.ndarray:
        """The melt's component masses at the start (``ReactingBedParts.liquid_components_kg``), checked
        against the slag phase's mass."""
        given = self.parts.liquid_components_kg
        held = phase_inventory(self.parts.grid, self.parts.state, 1)[0] if self.three else 0.0
        if given is None:
            if held > 0.0:
                raise ConfigError(f"reacting bed: the slag phase holds {held:.6g} kg at the start but "
                                  "liquid_components_kg is not given (allowed: components summing to that mass)")
            return np.zeros(N_MASSES)
        comps = np.asarray(given, float)
        if comps.shape != (N_MASSES,) or not np.all(np.isfinite(comps)) or comps.min() < 0.0:
            raise ConfigError(f"reacting bed: liquid_components_kg = {given!r}; need {N_MASSES} finite masses >= 0")
        if not np.isclose(comps.sum(), held, rtol=1e-9, atol=1e-12):
            raise ConfigError(f"reacting bed: liquid_components_kg sums to {comps.sum():.9g} kg, the slag phase "
                              f"holds {held:.9g} kg (allowed: equal to 1e-9)")
        return comps.copy()

    def _liquid_offset(self) -> float:
        """Absolute enthalpy of the melt per kg less the liquid phase's own h, both at the slag solidus [J/kg]."""
        T_s = self.classes.slag.T_solidus_K
        h_ash = float(pl.component_enthalpy_J_kg(T_s)[ASH])
        liquid = self.parts.state.phases[1]
        return h_ash + self.parts.law_settings.latent_J_kg - float(liquid.enthalpy_J_kg(T_s))

    def _sync_particles(self):
        """DEM particle temperature, mass-loss fraction and diameter and density from the law states
        (a diameter never grows in the DEM: the neighbour list assumes shrinking radii)."""
        p = self.particles
        if not len(p):
            return
        S = self.law_state_array()
        p.T_K[:] = S[:, STATE_T_K]
        m = S[:, :N_MASSES].sum(axis=1)
        m_s = S[:, STATE_M_SOLIDUS_KG]
        p.beta[:] = np.where(m_s > 0, 1.0 - m / np.where(m_s > 0, m_s, 1.0), 0.0)
        d = np.minimum(constituent_diameter_m(self._class_id(), S, self.classes), p.d_m)
        ok = d > 0
        p.d_m[ok] = d[ok]
        p.rho[ok] = m[ok] / (np.pi * d[ok] ** 3 / 6.0)
        p._update_derived()

    # ------------------------------------------------------------------ accounts

    def stores(self) -> dict:
        g, st = self.parts.grid, self.parts.state
        m_g, e_g = phase_inventory(g, st, 0)
        gas = species_amounts(species_inventory_kg(g, st), e_g)
        gas["mass_kg"] = m_g
        p = self.particles
        S = self.law_state_array()
        comps = (p.n_p[:, None] * S[:, :N_MASSES]).sum(axis=0) if len(p) else np.zeros(N_MASSES)
        e_p = float(parcel_enthalpy_J(self._class_id(), p.n_p, S, self.classes).sum()) if len(p) else 0.0
        out = {"gas": gas, "particles": component_amounts(comps, e_p),
               "pending_melt": self.pending_melt.amounts(),
               "pending_heat": dict(zero(), energy_J=float(self.pending_heat[1].sum()))}
        if self.three:
            m_l, e_l = phase_inventory(g, st, 1)
            liquid = component_amounts(self.liquid_components_kg, e_l + self.liquid_offset_J_kg * m_l)
            liquid["mass_kg"] = m_l
            out["liquid"] = liquid
        return out

    # ------------------------------------------------------------------ the step

    def gas_at_particles(self, x_m) -> FluidAtParticles:
        """The gas (phase 0) at the particle centres with its local density and c_p, and mu and k per cell
        where the solver's closure gives them (`reacting.mixture_viscosity.MixtureTransport`), else the phase's."""
        st, k, g = self.parts.state, self.kernel, self.parts.grid
        ph, f = st.phases[0], st.fields[0]
        alpha_fluids = sum(fq.alpha for fq in st.fields)
        cp = ph.ideal_gas.thermo.cp_J_kgK(f.T_K, f.Y)
        u = np.moveaxis(st.cell_velocity_m_s(0), 0, -1)
        closure = self.parts.solver.closure
        mu, kf = ph.mu_Pa_s, ph.k_W_mK
        if hasattr(closure, "effective_conductivity_W_mK"):
            mu = k.sample(x_m, closure.effective_viscosity_Pa_s(ph, f, g))
            kf = k.sample(x_m, closure.effective_conductivity_W_mK(ph, f.T_K, f.Y, g))
        return FluidAtParticles(u_m_s=k.sample(x_m, u), T_K=k.sample(x_m, f.T_K),
                                alpha_f=np.minimum(k.sample(x_m, f.alpha), 1.0),
                                rho_kg_m3=k.sample(x_m, f.rho_kg_m3), mu_Pa_s=mu, cp_J_kgK=k.sample(x_m, cp),
                                k_W_mK=kf, alpha_s=k.sample(x_m, 1.0 - alpha_fluids))

    def transfer(self, p, fa: FluidAtParticles) -> tuple[np.ndarray, np.ndarray]:
        """Heat conductance G = h A N_p [W/K] and char film conductances (n, 3) [kg/(m2 s Pa)] of each parcel by
        the 1D gasifier's packed-bed laws (`reactive_particles.parcel_transfer`): Wakao–Kaguei Nu and Sh on the
        superficial slip alpha_g |u_g - v|, the diffusivities of O2, CO2, H2O in the cell's gas (``inf``:
        kinetics alone, ``film_diffusion`` off)."""
        g, st = self.parts.grid, self.parts.state
        f = st.fields[0]
        D = np.ones((len(p), 3))
        if self.parts.film_diffusion:
            cells = np.flatnonzero(g.fluid.ravel())
            D_cell = np.zeros(g.shape + (3,))
            D_cell.reshape(-1, 3)[cells] = char_reactant_diffusivities_m2_s(
                f.T_K.ravel()[cells], st.phases[0].ideal_gas.p_op_Pa, f.Y.reshape(f.Y.shape[0], -1)[:, cells].T)
            D = self.kernel.sample(p.x, D_cell)
        fluid = ParcelFluid(fa.T_K, fa.per_particle("rho_kg_m3"), fa.per_particle("mu_Pa_s"), fa.per_particle("k_W_mK"),
                            fa.per_particle("cp_J_kgK"), fa.alpha_f * np.linalg.norm(fa.u_m_s - p.v, axis=1), D)
        h, film, area = parcel_transfer(self._class_id(), self.law_state_array(), fluid, self.parts.film_diffusion,
                                        self.classes)
        self.h_constituent = h
        return h * area * p.n_p, film

    def mole_fractions_at(self, x_m) -> np.ndarray:
        """Gas mole fractions at the particle centres, (n, 8) in `SPECIES` order."""
        Y = self.parts.state.fields[0].Y
        n = Y / self.molar_mass.reshape(-1, 1, 1, 1)
        X = n / n.sum(axis=0)
        return self.kernel.sample(x_m, np.moveaxis(X, 0, -1))

    def step(self):
        """One fluid step (module docstring)."""
        parts, st, dt = self.parts, self.parts.state, self.parts.dt_s
        eng = parts.engine
        flows = {}
        clock = time.perf_counter()
        p = self.particles
        if len(p):
            fa = self.gas_at_particles(p.x)
            p.drag_coef_kg_s[:] = self.exchange.drag_coefficient_kg_s(p, fa)
            p.u_fluid_m_s[:] = fa.u_m_s
            p.rho_fluid_kg_m3[:] = fa.rho_kg_m3
        t1 = time.perf_counter()
        self.timers["coupling"] += t1 - clock
        if len(p):
            n_p_of = {int(i): float(n) for i, n in zip(p.pid, p.n_p)}
            n_p_of.update({("cls", int(i)): int(c) for i, c in zip(p.pid, p.cls)})
            eng.run(parts.dem_substeps)
            lost = sorted(set(self.states) - set(int(i) for i in eng.p.pid))
            if lost:
                flows["left_domain"] = self._forget(lost, n_p_of)
        if parts.feed is not None:
            flows["feed"] = self._feed(parts.solids_time_factor * dt)
        t2 = time.perf_counter()
        self.timers["dem"] += t2 - t1
        p = self.particles
        n = len(p)
        fa = self.gas_at_particles(p.x) if n else None
        G, self.film = self.transfer(p, fa) if n else (np.zeros(0), np.zeros((0, 3)))
        couplings, external = self._couplings(p, G, dt)
        flows.update(external)
        t3 = time.perf_counter()
        self.timers["coupling"] += t3 - t2
        report = self.reacting.step(st, couplings, dt)
        self.last_report = report
        fr = report.fluid
        if not fr.converged:
            self.counts["unconverged_steps"] += 1
        t4 = time.perf_counter()
        self.timers["fluid"] += t4 - t3
        flows.update(self._fluid_flows(fr))
        self._check_residence(dt)
        if n:
            flows.update(self._parcel_step(p, G, fr, dt))
        t5 = time.perf_counter()
        self.timers["particles"] += t5 - t4
        stores = self.stores()
        if parts.solids_time_factor != 1.0:
            flows = self._in_solids_time(stores, flows)
        self.solids_time_s += parts.solids_time_factor * dt
        self.ledger.record(stores, flows)
        for q in QUANTITIES:
            self.max_closure[q] = max(self.max_closure[q], self.ledger.closure(q)["relative_error"])
        self.timers["ledger"] += time.perf_counter() - t5

    def _forget(self, pids, n_p_of: dict) -> dict:
        """Ledger flow (negative: out) of the parcels ``pids`` that left the DEM's domain; their states dropped."""
        states = np.array([self.states.pop(pid) for pid in pids])
        n_p = np.array([n_p_of[pid] for pid in pids])
        cid = np.array([n_p_of[("cls", pid)] for pid in pids], np.int64)
        amounts = component_amounts((n_p[:, None] * states[:, :N_MASSES]).sum(axis=0),
                                    float(parcel_enthalpy_J(cid, n_p, states, self.classes).sum()))
        return {q: -v for q, v in amounts.items()}

    def _feed(self, dt: float) -> dict:
        p = self.particles
        self.feed_state, batch = self.parts.feed.step(self.feed_state, p.x, p.radius_m, dt)
        if not len(batch.d_m):
            return zero()
        return self._insert(batch)

    def _insert(self, batch: FeedBatch) -> dict:
        """Insert fed parcels with fresh law states of their class (density from their composition)."""
        states = np.array([pl.new_particle_state(CLASS_NAMES[c], float(d), float(T))
                           for c, d, T in zip(batch.cls, batch.d_m, batch.T_K)])
        m = states[:, :N_MASSES].sum(axis=1)
        rho = m / (np.pi * batch.d_m ** 3 / 6.0)
        pids = self.parts.engine.add(batch.x_m, batch.d_m, rho, batch.cls, n_p=batch.n_p, T_K=batch.T_K)
        for pid, s in zip(pids, states):
            self.states[int(pid)] = s
        self.counts["fed"] += len(pids)
        comps = (batch.n_p[:, None] * states[:, :N_MASSES]).sum(axis=0)
        energy = float(parcel_enthalpy_J(batch.cls.astype(np.int64), batch.n_p, states, self.classes).sum())
        return component_amounts(comps, energy)

    def _couplings(self, p, G, dt):
        """The gas and liquid couplings of the fluid step, and the external flows they carry (tuyeres, wall loss)."""
        parts, g, st = self.parts, self.parts.grid, self.parts.state
        V = g.cell_volume_m3
        self.heat_src.reset()
        x_h, e_h = self.pending_heat
        if len(e_h):
            self.heat_src.add(self.kernel, x_h, enthalpy_J=e_h)
        self.pending_heat = (np.zeros((0, 3)), np.zeros(0))
        c = p.drag_coef_kg_s if len(p) else np.zeros(0)
        gas_c = build_coupling(self.kernel, p, c, G, self.heat_src, dt)
        flows = {}
        S_species = np.zeros((len(SPECIES),) + g.shape)
        S_heat = np.zeros(g.shape)
        tuyere = zero()
        for src in parts.gas_sources:
            Y = composition_vector(src.mass_fractions, f"gas source {src.name}")
            vol = np.where(src.cells & g.fluid, V, 0.0)
            rate = src.mass_rate_kg_s * vol / vol.sum() / V          # kg/(m3 s) in its cells
            S_species += Y.reshape(-1, 1, 1, 1) * rate[None]
            h = float(st.phases[0].enthalpy_J_kg(np.array(src.T_K), Y.copy()))
            S_heat += rate * h
            tuyere = add(tuyere, species_amounts(Y * src.mass_rate_kg_s * dt, src.mass_rate_kg_s * h * dt))
        if parts.gas_sources:
            flows["tuyeres"] = tuyere
        if parts.wall_loss is not None:
            q = parts.wall_loss.U_W_m2K * self.wall_area_m2 * (parts.wall_loss.T_ambient_K - st.fields[0].T_K)
            S_heat += q / V
            flows["wall_loss"] = dict(zero(), energy_J=float(q.sum() * dt))
        gas_c = replace(gas_c, S_mass_kg_m3s=gas_c.S_mass_kg_m3s + S_species.sum(axis=0),
                        S_heat_W_m3=gas_c.S_heat_W_m3 + S_heat,
                        S_species_kg_m3s=S_species if parts.gas_sources else None)
        couplings = [gas_c]
        if self.three:
            couplings.append(self._liquid_coupling(gas_c, p, dt))
        return couplings, flows

    def _liquid_coupling(self, gas_c, p, dt):
        """The slag's coupling: the parcels' fraction, last step's melt as sources (absolute enthalpy less the
        liquid's reference offset), no drag on the cells (the solver's face drag with the Sauter diameter)."""
        g, V = self.parts.grid, self.parts.grid.cell_volume_m3
        src = self.melt_src
        src.reset()
        pm = self.pending_melt
        if len(pm.enthalpy_J):
            m = pm.components_kg.sum(axis=1)
            src.add(self.kernel, pm.x_m, mass_kg=m, momentum_kg_m_s=m[:, None] * pm.v_m_s,
                    enthalpy_J=pm.enthalpy_J - self.liquid_offset_J_kg * m)
            self.liquid_components_kg += pm.components_kg.sum(axis=0)
        self.pending_melt = PendingMelt()
        vol = self.kernel.deposit(p.x, p.volume_m3) if len(p) else np.zeros(g.shape)
        per_d = self.kernel.deposit(p.x, p.volume_m3 / p.d_m) if len(p) else np.zeros(g.shape)
        d32 = np.where(per_d > 0, vol / np.where(per_d > 0, per_d, 1.0), 0.0)
        scale = 1.0 / (V * dt)
        zero = np.zeros(g.shape)
        return replace(gas_c, K_kg_m3s=zero, S_mass_kg_m3s=src.mass_kg * scale,
                       S_momentum_N_m3=[mm * scale for mm in src.momentum_kg_m_s], S_heat_W_m3=src.enthalpy_J * scale,
                       Q_pf_W_m3=zero, H_pf_W_m3K=zero, d_p_m=d32, S_species_kg_m3s=None)

    def _fluid_flows(self, fr) -> dict:
        """Ledger flows of the fluid step: the gas through its inlets and outlets, the tapped slag, the defects."""
        sf = fr.species[self.parts.state.phases[0].name]
        gas_name = self.parts.state.phases[0].name
        gas_flows = fr.phases[gas_name]
        flows = {"gas_in": species_amounts(sf.in_kg, gas_flows.energy_in_J),
                 "gas_out": species_amounts(-np.asarray(sf.out_kg), -gas_flows.energy_out_J),
                 "gas_defect": species_amounts(sf.defect_kg, gas_flows.energy_defect_J)}
        flows["gas_in"]["mass_kg"] = gas_flows.mass_in_kg
        flows["gas_out"]["mass_kg"] = -gas_flows.mass_out_kg
        flows["gas_defect"]["mass_kg"] = gas_flows.mass_defect_kg
        if self.three:
            liq = fr.phases[self.parts.state.phases[1].name]
            m_liquid = phase_inventory(self.parts.grid, self.parts.state, 1)[0] + liq.mass_out_kg
            share = liq.mass_out_kg / m_liquid if m_liquid > 0 else 0.0
            tapped = self.liquid_components_kg * share
            self.liquid_components_kg = self.liquid_components_kg - tapped
            tap = component_amounts(-tapped, -(liq.energy_out_J + self.liquid_offset_J_kg * liq.mass_out_kg))
            tap["mass_kg"] = -liq.mass_out_kg
            flows["slag_tap"] = tap
            flows["liquid_defect"] = dict(zero(), mass_kg=liq.mass_defect_kg,
                                          energy_J=liq.energy_defect_J + self.liquid_offset_J_kg * liq.mass_defect_kg)
        return flows

    def _parcel_step(self, p, G, fr, dt) -> dict:
        """Step 4 of the module docstring; returns the ledger flows of the step's solids: 'discarded' (removed
        at the liquidus with no melt) and, for a held bed, 'solids_renewed'."""
        g, st = self.parts.grid, self.parts.state
        S = self.law_state_array()
        cid = self._class_id()
        n = len(p)
        factor_t = self.parts.solids_time_factor
        dt_solids = factor_t * dt
        T_g = self.kernel.sample(p.x, st.fields[0].T_K)
        T_mean = self.kernel.sample(p.x, fr.mean_temperature_K[0]) if fr.mean_temperature_K else T_g
        given_J = G * (T_mean - p.T_K) * dt_solids
        h = self.h_constituent
        radiation_J = self._radiation_J(p, S, cid, dt_solids)
        T_laws = T_g + radiation_J / (G * dt_solids) if radiation_J is not None else T_g
        X = self.mole_fractions_at(p.x)
        gas_p = np.full(n, st.phases[0].ideal_gas.p_op_Pa)
        film = self.film
        scale = np.ones((n, len(SPECIES)))
        settings = self.parts.law_settings
        if st.time_s <= self.parts.remove_at_liquidus_until_s:
            settings = settings._replace(remove_at_liquidus=True)
        for attempt in range(UPTAKE_ITERATIONS + 1):
            X_eff = X * scale
            res = step_parcels(cid, p.n_p, S, ParcelGas(T_laws, X_eff, gas_p, h, film), settings, dt_solids,
                               self.classes)
            release = np.moveaxis(self.kernel.deposit(p.x, np.maximum(res.dm_gas_kg, 0.0)), -1, 0) / factor_t
            uptake = np.moveaxis(self.kernel.deposit(p.x, np.maximum(-res.dm_gas_kg, 0.0)), -1, 0) / factor_t
            factor = uptake_factors(g, st, release, uptake)
            if factor.min() >= 1.0:
                break
            if attempt == UPTAKE_ITERATIONS:
                k, *cell = (int(i) for i in np.unravel_index(int(np.argmin(factor)), factor.shape))
                raise SolverDivergedError(
                    f"step {st.step} (t = {st.time_s:g} s): the parcels in cell {tuple(cell)} take more "
                    f"{SPECIES[k]} than the gas there holds after {UPTAKE_ITERATIONS} reductions of their partial "
                    f"pressure (term: char uptake of {SPECIES[k]}); shorten the fluid step")
            self.counts["uptake_reruns"] += 1
            scale = scale * parcel_factors(self.kernel, p.x, factor)
        exchange = GasExchange(release - uptake, self.kernel.deposit(p.x, res.gas_enthalpy_J) / factor_t)
        owed = (res.heat_from_gas_J - given_J - (radiation_J if radiation_J is not None else 0.0)) / factor_t
        self._check_explicit_exchange(np.abs(release - uptake), self.kernel.deposit(p.x, owed),
                                      self.kernel.deposit(p.x, G) * dt)
        apply_to_gas(g, st, exchange)
        self.last_exchange = exchange
        self.pending_heat = (p.x.copy(), -owed)
        melted = res.melt_kg.sum(axis=1) > 0.0
        self.pending_melt = PendingMelt(p.x[melted].copy(), p.v[melted].copy(), res.melt_kg[melted] / factor_t,
                                        res.melt_enthalpy_J[melted] / factor_t)
        discarded = component_amounts(-res.discarded_kg.sum(axis=0), -float(res.discarded_enthalpy_J.sum()))
        if self.parts.hold_solids:
            used = (p.n_p[:, None] * (S[:, :N_MASSES] - res.state[:, :N_MASSES])).sum(axis=0)
            energy = float((parcel_enthalpy_J(cid, p.n_p, S, self.classes)
                            - parcel_enthalpy_J(cid, p.n_p, res.state, self.classes)).sum())
            return {"discarded": discarded, "solids_renewed": component_amounts(used, energy)}
        for i, pid in enumerate(p.pid):
            self.states[int(pid)] = res.state[i]
        if res.removed.any():
            for pid in p.pid[res.removed]:
                self.states.pop(int(pid))
            self.counts["removed"] += int(res.removed.sum())
            self.parts.engine.remove(res.removed)
        self._sync_particles()
        return {"discarded": discarded}

    @staticmethod
    def _fluid_stored(stores: dict) -> dict:
        """The fluids' accounts (`FLUID_STORES`) summed per ledger quantity."""
        return {q: sum(stores[k].get(q, 0.0) for k in FLUID_STORES if k in stores) for q in QUANTITIES}

    def _in_solids_time(self, stores: dict, flows: dict) -> dict:
        """The step's flows in the solids' time (`ReactingBedParts.solids_time_factor` S): the fluids' flows
        S times, and -(S - 1) times the fluids' change of store as the flow 'fluid_time_scaling'."""
        S = self.parts.solids_time_factor
        unknown = sorted(set(flows) - set(FLUID_FLOWS) - set(SOLID_FLOWS))
        if unknown:
            raise ConfigError(f"reacting bed: ledger flows {unknown} are neither fluids' nor solids' flows: "
                              f"solids_time_factor = {S!r} cannot scale them (allowed: 1)")
        now = self._fluid_stored(stores)
        out = {k: ({q: S * v for q, v in amounts.items()} if k in FLUID_FLOWS else amounts)
               for k, amounts in flows.items()}
        out["fluid_time_scaling"] = {q: -(S - 1.0) * (now[q] - self.fluid_stored[q]) for q in QUANTITIES}
        self.fluid_stored = now
        return out

    def _check_residence(self, dt: float):
        """The gas that leaves each cell over the step over the gas the cell holds, tracked in ``worst`` and
        counted in ``counts['steps_beyond_residence']``: above 1 the gas crosses a cell within the step and
        the chemistry split around the step reacts only what stays (CO burnt in what leaves a channel of
        cells falls from 0.9998 at 0.1 to 0.90 at 1 and 0.29 at 10 residence times,
        tests/test_reacting_stability.py). The step stays stable; the first such step is logged."""
        g, st = self.parts.grid, self.parts.state
        f = st.fields[0]
        out = np.zeros(g.shape)
        for a in range(3):
            F = f.mass_flux_kg_s[a]
            lo = [slice(None)] * 3
            hi = [slice(None)] * 3
            lo[a], hi[a] = slice(0, -1), slice(1, None)
            out += np.maximum(F[tuple(hi)], 0.0) + np.maximum(-F[tuple(lo)], 0.0)
        m = cell_gas_mass_kg(g, st)
        ratio = np.where(g.fluid & (m > 0), out * dt / np.where(m > 0, m, 1.0), 0.0)
        worst = float(ratio.max()) if ratio.size else 0.0
        self.worst["gas leaving a cell"] = max(self.worst.get("gas leaving a cell", 0.0), worst)
        if worst > 1.0:
            self.counts["steps_beyond_residence"] += 1
            if self.counts["steps_beyond_residence"] == 1 and self.log:
                cell = tuple(int(i) for i in np.unravel_index(int(np.argmax(ratio)), ratio.shape))
                self.log(f"warning: step {st.step} (t = {st.time_s:g} s): the gas leaving cell {cell} in one step is "
                         f"{worst:.3g} times the gas it holds: the chemistry split reacts only what stays; further "
                         f"such steps are counted in summary.json (a step below {dt / worst:.2g} s avoids it)")

    def _check_explicit_exchange(self, exchanged_kg, owed_J, coupled_J_K):
        """The explicit parts of the coupling against what a cell holds, tracked in ``worst``: the net species
        masses the parcels exchange in the step (``exchanged_kg``, |dm_i| per species) over the cell's gas
        mass, and the heat left to the next step over the heat content (m c_p + G dt) T it meets there (the
        gas's, and the particles' through the implicit exchange, ``coupled_J_K`` = G dt per cell). Mass above
        1 replaces the cell's gas within the step (applied conservatively, the uptake limited: counted in
        ``counts['steps_gas_replaced']`` and warned once); deferred heat above ``EXPLICIT_LIMIT`` could take the
        cell below 0 K: the run stops naming the cell and term (the step is longer than the gas's residence)."""
        g, st = self.parts.grid, self.parts.state
        f = st.fields[0]
        m = cell_gas_mass_kg(g, st)
        heat = (m * st.phases[0].ideal_gas.thermo.cp_J_kgK(f.T_K, f.Y) + coupled_J_K) * f.T_K
        ratios = {}
        for name, amount, held in (("particle mass exchange", exchanged_kg.sum(axis=0), m),
                                   ("particle heat left to the next step", np.abs(owed_J), heat)):
            ratio = np.where(g.fluid & (held > 0), amount / np.where(held > 0, held, 1.0), 0.0)
            ratios[name] = (float(ratio.max()) if ratio.size else 0.0,
                            tuple(int(i) for i in np.unravel_index(int(np.argmax(ratio)), ratio.shape)))
            self.worst[name] = max(self.worst.get(name, 0.0), ratios[name][0])
        worst, cell = ratios["particle mass exchange"]
        if worst > 1.0:
            self.counts["steps_gas_replaced"] += 1
            if self.counts["steps_gas_replaced"] == 1 and self.log:
                self.log(f"warning: step {st.step} (t = {st.time_s:g} s): the parcels in cell {cell} exchange "
                         f"{worst:.3g} times the cell's gas in one step; further such steps are counted in summary.json")
        name = "particle heat left to the next step"
        worst, cell = ratios[name]
        if worst > EXPLICIT_LIMIT:
            raise SolverDivergedError(
                f"step {st.step} (t = {st.time_s:g} s): in cell {cell} the {name} is {worst:.3g} times the heat "
                f"content (m c_p + G dt) T of the gas and its coupled particles, allowed <= {EXPLICIT_LIMIT} "
                f"(term: {name}); the fluid step {self.parts.dt_s:g} s is longer than the gas's residence in the "
                f"cell: shorten it to about {self.parts.dt_s * EXPLICIT_LIMIT / worst / 2:.2g} s")

    def _radiation_J(self, p, S, cid, dt):
        """Heat each parcel receives by radiation from its neighbours' cells over dt [J] (zero-sum; None: off).

        It enters the particle laws as a raised gas temperature T_g + Q / G, so that with the laws' own
        particle temperature the heat they take is the gas's G (T_g - T_p) dt plus exactly Q; the gas is
        charged only its part.
        """
        data = self.parts.radiation
        if data is None:
            return None
        from ..dem.radiation import bed_radiation_J
        masses = S[:, :N_MASSES]
        cp = np.sum(masses * pl.component_cp_J_kgK(S[:, STATE_T_K]), axis=1) / masses.sum(axis=1)
        cp = np.where(S[:, STATE_M_SOLIDUS_KG] > 0, S[:, pl.STATE_CP_SOLIDUS_J_KGK], cp)
        C = p.n_p * S[:, :N_MASSES].sum(axis=1) * cp
        return bed_radiation_J(self.parts.grid, self.kernel, p.x, p.d_m, p.n_p, p.T_K, C, data, dt).heat_J

    # ------------------------------------------------------------------ reporting

    def closure(self) -> dict:
        """Relative closure error of every ledger quantity at the current step."""
        return {q: self.ledger.closure(q)["relative_error"] for q in QUANTITIES}


__all__ = ["ReactingBedParts", "PendingMelt", "ReactingBed"]
