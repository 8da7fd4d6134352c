"""The full CFD-DEM run: per fluid step, the coupling, the DEM sub-steps with melting, the fluid step
and the ledger (thesis §3.2.3; docs/design.md).

One fluid step of length dt (explicit in the particle-to-fluid exchange):

1. the fluid at the particles (mapping kernel of the scene), the drag coefficient and the heat
   conductance of each particle from the scene's drag and Nusselt laws (`fullmodel.coupling`);
2. melting over the step's DEM sub-steps with that fluid frozen (`melt`); the melt's mass,
   momentum (m v_p) and energy, and the heat the particles took, become per-cell sources;
   removed particles (beta >= removal_beta) leave the DEM and their rest is handed over;
3. the DEM sub-steps with implicit drag towards the sampled fluid velocity and buoyancy
   (fixed particles of a single-particle scene do not move);
4. the coupling fields from the particles' new positions, and the fluid step;
5. the ledger: stored mass and energy of fluid, particles and pending hand-over; flows in and
   out through the boundary. The heat exchange enters the fluid as the explicit source the
   melting laws computed (not through the solver's implicit H_pf), so the accounts balance to
   round-off; the closure is checked every step.

Particle-fluid heat (``physics.particle_heat``). 'explicit', the order above: stable while the fluid
in a cell holds far more heat than the particles exchange with it in a step, dt sum G / (alpha rho
c_p V) < 1 (water: about 0.01 in the ice beds); a step beyond it stops naming the cell. In air it is
up to 19.5 in the wax bed at the thesis's 0.1 s (a step below 5 ms would be needed), and the exchange
oscillates and grows (1.5 kW, 49 kW, -234 kW, 1.2 MW, -5.5 MW, 24 MW in the first six steps). 'implicit' (the default
with three fluids): drag and conductances G from the old fluid, the DEM sub-steps, then the fluid step
with the exchange G (T_p - T_f) implicit at the new fluid temperature (particle temperatures frozen,
the solver's H_pf), then the melting laws on that new temperature; the difference between the heat
the laws took and G (T_f - T_p) dt, and the step's melt, enter the fluid at the next step (the
'pending' store of the ledger), so the fluid and particle accounts still balance to round-off.

Three fluids (gas + the melt as its own liquid phase, `setup`): the heat the particles take
leaves the gas; the melt's mass, momentum and energy and the hand-over go into the liquid; the
gas-particle drag is pairwise Gidaspow on the gas fraction, the liquid-particle drag the solver's
on the faces; its reaction, per cell, is shared among the cell's particles by volume and acts on them
in the next step's DEM (`_liquid_drag_on_particles`): the bed carries the liquid it holds.
The ledger then keeps gas, liquid, particles (sensible + recorded enthalpy account), latent
(-M c0, the melting offset of `setup.SolidLaws`) and pending hand-over, with the flows inflow,
outflow (patches) and liquid_outlet (`fluids.LiquidOutlet`).

Sub-steps. The melting laws take ``numerics.melt_dt_s`` steps (default: the DEM step). They are first
order in it (an ice sphere at its melting point: a 0.1 s step melts 5.7e-6 of its mass more in 1 s,
tests/test_fullmodel_substeps.py), and a wax parcel in air heats with a time constant of about a
minute, so 0.01 s steps are far inside the case's other errors (all speed settings together:
benchmarks/results/fullmodel_wax_speed_accuracy.md). With ``dem.quasi_static_window_s``
the DEM runs that much of each fluid step, and goes on window by window while a particle moved more
than ``dem.rest_displacement_m`` in the last one (falling into a gap left by a melting neighbour, a
collapsing layer); a bed at rest then stands still for the rest of the step, keeping its velocities.
Slow drift (the creep of the thesis's Coulomb law, §3.2.2) is slowed by the fraction of the DEM
steps run (summary ``dem_time_fraction``, column of the time series); gaps close within a window.

Outputs at every ``numerics.output_interval_s``: a time-series row, ParaView frames, and the
checkpoint. The run ends at ``numerics.t_end_s`` or, with ``stop_when_melted``, once no solid
is left and nothing is pending.
"""

from __future__ import annotations

import math
import sys
import time
from dataclasses import replace
from pathlib import Path

import numba
import numpy as np

from cdmelt.toolkit import checkpoint, derived, melting, results
from cdmelt.toolkit.blas import openblas_cores
from cdmelt.toolkit.errors import CdmeltError, ConfigError, SolverDivergedError
from cdmelt.toolkit.plan import make_plan

from . import output
from .coupling import CellSources, ParticleExchange, build_coupling, fluid_at_particles, make_kernel
from .coupling.liquid_forces import LiquidBuoyancy
from .dem.softening import Softening, flattened_diameters_m
from .fluids.solver import fluid_inventory, phase_inventory
from .grid import AXES, sl
from .heat_sources import HeatSources, fold, laws_input, liquid_heat_fields, shares_J
from .ledger import Ledger
from .melt import HandOver, MeltState, melt_fluid_step, particle_energy_J
from .setup import PACKING_CACHE, build_setup

COLUMNS = ["t_s", "solid_mass_kg", "n_particles", "mean_diameter_m", "mean_T_particle_K", "heat_rate_W",
           "melt_rate_kg_s", "handover_pending_kg", "fluid_mass_kg", "fluid_T_out_K", "p_drop_Pa",
           "ledger_mass_rel_error", "ledger_energy_rel_error", "outer_iterations", "wall_fluid_s", "wall_dem_s",
           "wall_coupling_s", "wall_melt_s", "dem_time_fraction"]
#: Extra columns of a three-fluid run: the liquid held in the domain and removed so far.
LIQUID_COLUMNS = ["liquid_mass_kg", "liquid_removed_kg", "liquid_removed_energy_J", "liquid_drag_on_particles_N"]
#: Extra columns of a run with softening (`dem.softening`), over the parcels of the softening classes: the largest
#: and the mean shrinkage, and the mean load they carry.
SOFTENING_COLUMNS = ["softening_shrinkage_max", "softening_shrinkage_mean", "softening_load_mean_Pa"]
#: Timers of the step's parts, reported in the summary and the benchmark.
PARTS = ("fluid", "dem", "coupling", "melt", "output")


def drag_law(scene, three_fluids: bool = False) -> str:
    """The particle drag law: 'auto' is Morsi–Alexander with one fluid (§3.4.1), Gidaspow with three (§3.4.2)."""
    if scene.physics.drag != "auto":
        return scene.physics.drag
    return "gidaspow" if three_fluids else "morsi_alexander"


def heat_coupling(scene, three_fluids: bool = False) -> str:
    """Particle-fluid heat: 'auto' is implicit with three fluids (a gas's heat capacity per cell is
    too small for the explicit exchange, module docstring), explicit with one (water)."""
    if scene.physics.particle_heat != "auto":
        return scene.physics.particle_heat
    return "implicit" if three_fluids else "explicit"


class Progress:
    """One updating line on stderr: simulated time, steps, dt, ETA."""

    def __init__(self, enabled: bool, t_end_s: float, dt_s: float):
        self.enabled, self.t_end, self.dt = enabled, t_end_s, dt_s
        self.start = time.perf_counter()
        self.last = 0.0
        self.t0 = None

    def update(self, t_s: float, step: int, n_particles: int, force: bool = False):
        if not self.enabled:
            return
        now = time.perf_counter()
        if self.t0 is None:
            self.t0 = t_s
        if not force and now - self.last < 0.5:
            return
        self.last = now
        done = (t_s - self.t0) / max(self.t_end - self.t0, 1e-300)
        eta = f"{(now - self.start) * (1.0 - done) / done:.0f} s" if done > 0 else "--"
        bar = "#" * int(20 * t_s / self.t_end) + "-" * (20 - int(20 * t_s / self.t_end))
        sys.stderr.write(f"\r[{bar}] t = {t_s:.4g}/{self.t_end:.4g} s  step {step}  dt {self.dt:g} s  "
                         f"particles {n_particles}  ETA {eta}   ")
        sys.stderr.flush()

    def close(self):
        if self.enabled:
            sys.stderr.write("\n")


class FullRun:
    """A full-model run in memory (`run_scene` drives it; tests step it directly)."""

    def __init__(self, scene, packing_cache=PACKING_CACHE, log=None):
        self.scene = scene
        self.log = log
        self.s = build_setup(scene, packing_cache=packing_cache, log=log)
        s = self.s
        self.three = s.liquid is not None
        self.probe_z_m = scene.bed.pressure_probe_height_m if getattr(scene, "bed", None) is not None else None
        self.columns = (COLUMNS + (LIQUID_COLUMNS if self.three else [])
                        + ([f"solid_mass_{c.name}_kg" for c in scene.solids] if len(scene.solids) > 1 else [])
                        + (["p_probe_Pa"] if self.probe_z_m is not None else [])
                        + (SOFTENING_COLUMNS if scene.physics.softening else []))
        self.kernel = make_kernel(s.grid, scene.grid.kernel, gaussian_factor=scene.grid.gaussian_factor,
                                  particle_diameter_m=max(derived.parcel_diameter_m(c) for c in scene.solids))
        self.exchange = ParticleExchange(drag=drag_law(scene, self.three), nusselt=scene.physics.nusselt,
                                         nusselt_factor=scene.physics.nusselt_factor,
                                         nusselt_constant=scene.physics.nusselt_constant)
        self.sources = CellSources(s.grid)
        self.liquid_sources = CellSources(s.grid) if self.three else None
        self.melt_state = MeltState.for_particles(s.particles, s.laws)
        self.handover = HandOver()
        self.implicit_heat = heat_coupling(scene, self.three) == "implicit"
        # implicit heat: this step's melt (to the melt's phase) and the heat the particles took beyond what
        # the fluid's implicit exchange gave them (to the gas) enter the fluid at the next step
        self.pending_melt, self.pending_heat = HandOver(), HandOver()
        self.mode = scene.physics.removal_handover
        self.noniso_mode = melting.NONISOTHERMAL_MODES[scene.physics.nonisothermal_mode]
        p = self.particles
        self.alpha_s = build_coupling(self.kernel, p, np.zeros(len(p)), np.zeros(len(p)), self.sources,
                                      s.dt_fluid_s).alpha_s if len(p) else np.zeros(s.grid.shape)
        s.state.fields[0].alpha = np.where(s.grid.fluid, 1.0 - self.alpha_s, 0.0)  # the fluid starts around them
        self.removed = {"mass_kg": 0.0, "energy_J": 0.0}
        self.ledger = Ledger()
        self.ledger.open(self.stores())
        self.timers = {k: 0.0 for k in PARTS}
        self.last = {"heat_rate_W": 0.0, "melt_rate_kg_s": 0.0, "outer_iterations": 0}
        self.max_closure = {"mass_kg": 0.0, "energy_J": 0.0}
        self.events = {"first_removal_s": math.nan, "all_melted_s": math.nan}
        self.unconverged = {"steps": 0, "first_t_s": math.nan, "worst_residual": 0.0}
        self.halved = {"steps": 0, "sub_steps": 0, "first_t_s": math.nan}   # fluid steps taken in halves
        # what the fluid scheme itself created (unconverged primary continuity, alpha clipping, the alpha floor's
        # energy): the ledger's closure error is this sum, to round-off (tests/test_fullmodel_three_fluid.py)
        self.defects = {"mass_kg": 0.0, "energy_J": 0.0}
        self.last_report = None   # the fluid solver's report of the last step (`fluids.solver.StepReport`)
        self.dem_steps = {"run": 0, "of": 0}   # DEM steps run and the fluid steps' worth (quasi-static windows)
        self.liquid_drag_N = 0.0   # vertical drag of the liquid on all particles in the last step [N]
        # switched-on lifts of the thesis's assumptions (None: off): liquid-solid heat and contact conduction
        # (`heat_sources`), the melt's pressure force on the particles (`coupling.liquid_forces`)
        self.heat_sources = HeatSources.from_scene(scene, s, implicit=self.implicit_heat)
        self.liquid_buoyancy = LiquidBuoyancy(s.phase.rho_kg_m3) if scene.physics.liquid_buoyancy else None
        # softening of the parcels under their contacts' load (`dem.softening`; None: off)
        self.softening = Softening.from_scene(scene) if scene.physics.softening else None
        self.liquid_G = None           # the liquid-solid conductances of the step [W/K] (implicit heat)
        self.wall_conduction_J = 0.0   # heat the walls conducted into the particles in the step [J]

    def _count(self, counter: dict, what: str):
        """Count a fluid step in ``counter``; on the first, note its time and log ``what`` happened to it
        (summary.json counts them all)."""
        if counter["steps"] == 0:
            counter["first_t_s"] = self.s.state.time_s
            if self.log:
                self.log(f"fluid step {self.s.state.step} (t = {self.s.state.time_s:g} s) {what}; further ones are "
                         f"counted in summary.json")
        counter["steps"] += 1

    def _unconverged(self, report):
        """Count a fluid step that ended at max_outer and its residual; warn on the first."""
        self._count(self.unconverged, f"did not converge in {report.outer_iterations} outer iterations (warning: "
                                      f"momentum residual {report.momentum_residual:.3g})")
        self.unconverged["worst_residual"] = max(self.unconverged["worst_residual"], float(report.momentum_residual))

    def _halved(self, report):
        """Count a fluid step that was taken in halves and its sub-steps; say so on the first."""
        self._count(self.halved, f"did not converge whole and was taken in {report.sub_steps} sub-steps")
        self.halved["sub_steps"] += report.sub_steps

    @property
    def particles(self):
        return self.s.engine.p if self.s.engine is not None else self.s.particles

    # ------------------------------------------------------------------ accounts

    def stores(self) -> dict:
        p = self.particles
        m_h, e_h = self.handover.totals()
        if self.three:
            g, st, laws = self.s.grid, self.s.state, self.s.laws
            (m_g, e_g), (m_l, e_l) = phase_inventory(g, st, 0), phase_inventory(g, st, 1)
            latent = -p.mass_kg * laws.melt_offset_J_kg[p.cls]
            return {"gas": {"mass_kg": m_g, "energy_J": e_g}, "liquid": {"mass_kg": m_l, "energy_J": e_l},
                    "particles": {"mass_kg": float(p.mass_kg.sum()),
                                  "energy_J": float((particle_energy_J(p, self.melt_state, laws) - latent).sum())},
                    "latent": {"mass_kg": 0.0, "energy_J": float(latent.sum())},
                    "handed_over": {"mass_kg": m_h, "energy_J": e_h}, "pending": self.pending_totals()}
        m_f, e_f = fluid_inventory(self.s.grid, self.s.state)
        return {"fluid": {"mass_kg": m_f, "energy_J": e_f},
                "particles": {"mass_kg": float(p.mass_kg.sum()),
                              "energy_J": float(particle_energy_J(p, self.melt_state, self.s.laws).sum())},
                "handed_over": {"mass_kg": m_h, "energy_J": e_h}, "pending": self.pending_totals()}

    def queues(self) -> dict:
        """The hand-over and the pending melt and heat, by checkpoint name."""
        return {"handover": self.handover, "pending_melt": self.pending_melt, "pending_heat": self.pending_heat}

    def pending_totals(self) -> dict:
        """Melt and heat queued for the next fluid step (implicit heat; zero otherwise)."""
        (m1, e1), (m2, e2) = self.pending_melt.totals(), self.pending_heat.totals()
        return {"mass_kg": m1 + m2, "energy_J": e1 + e2}

    # ---------------------------------------------------------------------- step

    def step(self):
        """One fluid step (module docstring)."""
        if self.implicit_heat:
            return self._step_implicit_heat()
        s, p, dt = self.s, self.particles, self.s.dt_fluid_s
        clock = time.perf_counter()
        n = len(p)
        if n:
            fa = fluid_at_particles(self.kernel, p.x, s.state)
            c = self.exchange.drag_coefficient_kg_s(p, fa, self.flow_diameters_m(p))
            G = self.exchange.heat_conductance_W_K(p, fa)
            h = G / (np.pi * p.d_m ** 2 * p.n_p)
            T_f = fa.T_K
            u_f = fa.u_m_s
            self._check_explicit_heat(p.x, G)
        else:
            c = h = T_f = np.zeros(0)
            u_f = np.zeros((0, 3))
        t1 = time.perf_counter()
        self.timers["coupling"] += t1 - clock
        x0, v0 = p.x.copy(), p.v.copy()
        folded = self._fold_heat(p, G, T_f) if n else None
        if folded is not None:
            h, T_f = laws_input(folded, p)
        ms = melt_fluid_step(p, self.melt_state, s.laws, h, T_f, s.n_melt, s.dt_melt_s, self.noniso_mode,
                             self.scene.physics.removal_beta, self.handover)
        gas_J, to_melt_J = shares_J(self.heat_sources, folded, ms, s.n_melt * s.dt_melt_s) if n else (None, None)
        if ms.removed.any() and math.isnan(self.events["first_removal_s"]):
            self.events["first_removal_s"] = s.state.time_s + dt
        t2 = time.perf_counter()
        self.timers["melt"] += t2 - t1
        keep = ~ms.removed
        if s.engine is not None:
            p.drag_coef_kg_s[:] = c
            p.u_fluid_m_s[:] = u_f
            if ms.removed.any():
                s.engine.remove(ms.removed)
            self._run_dem()
            p = self.particles
            c_now = p.drag_coef_kg_s
        else:
            if ms.removed.any():
                p.permute(np.flatnonzero(keep))
            c_now = c[keep]
        t3 = time.perf_counter()
        self.timers["dem"] += t3 - t2
        src = self.sources
        src.reset()
        melt_src = src
        if self.three:
            melt_src = self.liquid_sources
            melt_src.reset()
            if n:
                src.add(self.kernel, x0, enthalpy_J=-gas_J)
                melt_src.add(self.kernel, x0, mass_kg=ms.melt_mass_kg, momentum_kg_m_s=ms.melt_mass_kg[:, None] * v0,
                             enthalpy_J=ms.melt_energy_J if to_melt_J is None else ms.melt_energy_J + to_melt_J)
        elif n:
            src.add(self.kernel, x0, mass_kg=ms.melt_mass_kg, momentum_kg_m_s=ms.melt_mass_kg[:, None] * v0,
                    enthalpy_J=ms.melt_energy_J - gas_J if to_melt_J is None else ms.melt_energy_J - gas_J + to_melt_J)
        x_h, v_h, m_h, e_h = self.handover.release(dt, self.mode)
        if len(m_h):
            melt_src.add(self.kernel, x_h, mass_kg=m_h, momentum_kg_m_s=m_h[:, None] * v_h, enthalpy_J=e_h)
        report = self._fluid_step(p, c_now, np.zeros(len(p)), src, melt_src, dt, t3)
        self._book(report, float(ms.heat_J.sum()), float(ms.melt_mass_kg.sum()) + float(m_h.sum()), dt, n)

    def _run_dem(self):
        """The DEM over one fluid step: all of it, or with ``dem.quasi_static_window_s`` window by window
        until no particle moved more than ``dem.rest_displacement_m`` in the last window (the bed rests
        for the rest of the step, positions and velocities kept for the next). Counts the DEM steps run.
        With softening, the first window starts with the DEM steps over which the parcels' contact radii
        move to the shrinkage their laws ask for (`dem.softening.Softening.schedule`; the engine applies
        the ramp in its stepping)."""
        s = self.s
        limit_m2 = s.scene.dem.rest_displacement_m ** 2
        done = 0
        while done < s.n_sub:
            n = min(s.n_window, s.n_sub - done)
            p = s.engine.p
            start = None
            if n < s.n_sub and len(p):           # the engine may re-sort and drop particles: keep by pid
                start = np.empty((int(p.pid.max()) + 1, 3))
                start[p.pid] = p.x
            if done == 0 and self.softening is not None and len(p):
                self.softening.schedule(s.engine, self.kernel.sample(p.x, self.alpha_s), n)
            s.engine.run(n)
            done += n
            p = s.engine.p
            if start is None or not len(p):
                break
            moved = p.x - start[p.pid]
            if float(np.max(np.einsum("ij,ij->i", moved, moved))) <= limit_m2:
                break
        self.dem_steps["run"] += done
        self.dem_steps["of"] += s.n_sub

    def flow_diameters_m(self, p):
        """Diameter of each particle in the packed-bed drag laws: the flattened one of a softened parcel
        (`dem.softening`); None without softening (the laws take d_m)."""
        if self.softening is None:
            return None
        return flattened_diameters_m(p.d_m, p.softening_shrinkage)

    def softening_row(self, p) -> list[float]:
        """`SOFTENING_COLUMNS` over the parcels of the classes with a softening law (nan without any)."""
        on = self.softening.data.softens[p.cls] > 0.0 if len(p) else np.zeros(0, bool)
        if not on.any():
            return [math.nan] * len(SOFTENING_COLUMNS)
        from .dem.softening import parcel_loads_Pa

        s_on = p.softening_shrinkage[on]
        loads = parcel_loads_Pa(self.s.engine, self.kernel.sample(p.x, self.alpha_s))
        return [float(s_on.max()), float(np.average(s_on, weights=p.mass_kg[on])), float(np.mean(loads[on]))]

    @property
    def dem_time_fraction(self) -> float:
        """DEM steps run over the fluid steps' worth so far (1 without quasi-static windows)."""
        return self.dem_steps["run"] / max(self.dem_steps["of"], 1)

    def _fluid_step(self, p, drag_coef_kg_s, conductance_W_K, src, melt_src, dt: float, since: float):
        """The coupling fields of the particles ``p`` and the sources, and the fluid step on them; the
        coupling's time (from ``since``) and the fluid's go to their timers. Returns the solver's report."""
        coupling = build_coupling(self.kernel, p, drag_coef_kg_s, conductance_W_K, src, dt)
        self.alpha_s = coupling.alpha_s
        couplings = [coupling]
        if self.three:
            couplings.append(self.liquid_coupling(coupling, melt_src, p, dt))
        t_fluid = time.perf_counter()
        self.timers["coupling"] += t_fluid - since
        report = self.s.solver.step(self.s.state, couplings, dt)
        self.last_report = report
        if self.three:
            self._liquid_drag_on_particles(p, report)
            if self.liquid_buoyancy is not None:
                self.liquid_buoyancy.apply(self.kernel, p, self.s.state)
        if not report.converged:
            self._unconverged(report)
        if report.sub_steps > 1:
            self._halved(report)
        self.timers["fluid"] += time.perf_counter() - t_fluid
        return report

    def _liquid_drag_on_particles(self, p, report):
        """The liquid's drag on the particles (the solver's face drag, `FluidSolver.particle_reaction_N`,
        per cell) shared among the particles of each cell by volume through the kernel: F_i = V_i W_i
        (F / W^T V), whose sum is the cells' total; the DEM applies it as a constant force (F_fluid_N)
        over the next step's sub-steps, like the drag coefficient taken from the last fluid step."""
        F_cell = report.particle_force_N.get(self.s.state.phases[1].name)
        if F_cell is None or not len(p):
            return
        V = p.volume_m3
        V_cell = self.kernel.deposit(p.x, V)
        per_m3 = np.where(V_cell > 0, F_cell / np.where(V_cell > 0, V_cell, 1.0), 0.0)
        p.F_fluid_N[:] = V[:, None] * self.kernel.sample(p.x, np.moveaxis(per_m3, 0, -1))
        self.liquid_drag_N = float(F_cell[2].sum())

    def _fold_heat(self, p, G_W_K, T_g_K):
        """The step's liquid-solid and contact heat folded with the gas's G into the melting laws' input
        (`heat_sources.fold`), the walls' share booked for the ledger; None when both are off."""
        if self.heat_sources is None:
            return None
        folded = self.heat_sources.fold_step(self.kernel, self.s.engine, p, self.s.state, G_W_K, T_g_K)
        self.wall_conduction_J += folded.wall_W * self.s.n_melt * self.s.dt_melt_s
        return folded

    def _check_explicit_heat(self, x_m, G_W_K):
        """Stop, naming the cell, where the explicit exchange would take more than the fluid holds:
        dt sum G / (alpha rho c_p V) >= 1 (module docstring)."""
        s = self.s
        f, ph = s.state.fields[0], s.state.phases[0]
        capacity = f.alpha * ph.rho_kg_m3 * ph.cp_J_kgK * s.grid.cell_volume_m3
        ratio = s.dt_fluid_s * self.kernel.deposit(x_m, G_W_K) / np.where(capacity > 0, capacity, np.inf)
        if ratio.max() >= 1.0:
            cell = tuple(int(i) for i in np.unravel_index(int(np.argmax(ratio)), ratio.shape))
            raise ConfigError(f"physics.particle_heat = 'explicit': in cell {cell} the particles exchange "
                              f"dt sum G / (alpha rho cp V) = {ratio[cell]:.3g} of the {ph.name}'s heat capacity per "
                              f"step, allowed < 1 (the exchange would oscillate); use physics.particle_heat = "
                              f"'implicit' or a fluid step below {s.dt_fluid_s / ratio[cell]:.3g} s")

    def _step_implicit_heat(self):
        """One fluid step with the particle-fluid heat implicit in the fluid (module docstring):
        drag and conductances G on the old fluid, the DEM sub-steps, the fluid step with the exchange
        G (T_p - T_f) at the new fluid temperature (the particles' temperatures frozen), then the
        melting laws on that new temperature. What the laws' heat q differs from the G (T_f - T_p) dt
        the fluid gave (the particle temperature moving within the step) and the step's melt are
        queued (`pending`) and enter the fluid at the next step, so every joule is booked once."""
        s, p, dt = self.s, self.particles, self.s.dt_fluid_s
        clock = time.perf_counter()
        if len(p):
            fa = fluid_at_particles(self.kernel, p.x, s.state)
            p.drag_coef_kg_s[:] = self.exchange.drag_coefficient_kg_s(p, fa, self.flow_diameters_m(p))
            p.u_fluid_m_s[:] = fa.u_m_s
        t1 = time.perf_counter()
        self.timers["coupling"] += t1 - clock
        if s.engine is not None:
            self._run_dem()
            p = self.particles
        t2 = time.perf_counter()
        self.timers["dem"] += t2 - t1
        n = len(p)
        G = self.exchange.heat_conductance_W_K(p, fluid_at_particles(self.kernel, p.x, s.state)) if n else np.zeros(0)
        pre = self._fold_heat(p, G, np.zeros(n)) if n else None   # G_l on the old liquid, contact heat
        self.liquid_G = pre.G_l_W_K if pre is not None and self.heat_sources.liquid is not None else None
        src, melt_src = self.sources, (self.liquid_sources if self.three else self.sources)
        src.reset()
        if self.three:
            melt_src.reset()
        released_kg = 0.0
        for queue, target in ((self.pending_melt, melt_src), (self.pending_heat, src), (None, melt_src)):
            x_q, v_q, m_q, e_q = (queue.release(dt, "instant") if queue is not None
                                  else self.handover.release(dt, self.mode))
            if len(m_q):
                target.add(self.kernel, x_q, mass_kg=m_q, momentum_kg_m_s=m_q[:, None] * v_q, enthalpy_J=e_q)
                released_kg += float(m_q.sum())
        report = self._fluid_step(p, p.drag_coef_kg_s, G, src, melt_src, dt, t2)
        t4 = time.perf_counter()
        if n:
            T_f = self.kernel.sample(p.x, s.state.temperature_K(0))
            # what the implicit exchange took from the fluid: at the step's mean fluid temperature, which is
            # T_f unless the step was halved (`SolverSettings.max_halvings`)
            given_J = G * (self.kernel.sample(p.x, report.mean_temperature_K[0]) - p.T_K) * dt
            h = G / (np.pi * p.d_m ** 2 * p.n_p)
            folded = None
            if pre is not None:   # the liquid at its new temperature, G_l (T_l - T_p) dt given at the step's mean
                T_l = self.kernel.sample(p.x, s.state.temperature_K(1)) if self.three else np.zeros(n)
                given_l = (pre.G_l_W_K * (self.kernel.sample(p.x, report.mean_temperature_K[1]) - p.T_K) * dt
                           if self.liquid_G is not None else 0.0)
                folded = fold(G, T_f, pre.G_l_W_K, T_l, pre.Q_c_W, pre.wall_W)
                h, T_f = laws_input(folded, p)
            ms = melt_fluid_step(p, self.melt_state, s.laws, h, T_f, s.n_melt, s.dt_melt_s, self.noniso_mode,
                                 self.scene.physics.removal_beta, self.handover)
            gas_J, to_melt_J = shares_J(self.heat_sources, folded, ms, s.n_melt * s.dt_melt_s)
            owed = gas_J - given_J
            zero = np.zeros(n)
            self.pending_heat.add(p.x, p.v, zero, -owed, zero, zero)
            if to_melt_J is not None:
                self.pending_melt.add(p.x, p.v, zero, to_melt_J + given_l, zero, zero)
            melted = ms.melt_mass_kg > 0
            self.pending_melt.add(p.x[melted], p.v[melted], ms.melt_mass_kg[melted], ms.melt_energy_J[melted],
                                  zero[melted], zero[melted])
            if ms.removed.any():
                if math.isnan(self.events["first_removal_s"]):
                    self.events["first_removal_s"] = s.state.time_s
                if s.engine is not None:
                    s.engine.remove(ms.removed)
                else:
                    p.permute(np.flatnonzero(~ms.removed))
            heat_J = float(ms.heat_J.sum())
        else:
            heat_J = 0.0
        self.timers["melt"] += time.perf_counter() - t4
        self._book(report, heat_J, released_kg, dt, n)

    def _book(self, report, heat_J: float, melt_kg: float, dt: float, n_before: int):
        """The ledger after a step: stores and the flows through the boundary; the step's heat taken by
        the particles and the melt mass that entered the fluid, as rates."""
        t5 = time.perf_counter()
        if self.three:
            removed = {"mass_kg": -report.removed_mass_kg, "energy_J": -report.removed_energy_J}
            flows = {"inflow": {"mass_kg": report.mass_in_kg, "energy_J": report.energy_in_J},
                     "outflow": {"mass_kg": -(report.mass_out_kg - report.removed_mass_kg),
                                 "energy_J": -(report.energy_out_J - report.removed_energy_J)},
                     "liquid_outlet": removed}
            for q in self.removed:
                self.removed[q] -= removed[q]
        else:
            flows = {"inflow": {"mass_kg": report.mass_in_kg, "energy_J": report.energy_in_J},
                     "outflow": {"mass_kg": -report.mass_out_kg, "energy_J": -report.energy_out_J}}
        if self.heat_sources is not None:
            flows["wall_conduction"] = {"mass_kg": 0.0, "energy_J": self.wall_conduction_J}
            self.wall_conduction_J = 0.0
        self.ledger.record(self.stores(), flows)
        self.defects["mass_kg"] += report.mass_defect_kg
        self.defects["energy_J"] += report.energy_defect_J
        for q in self.max_closure:
            self.max_closure[q] = max(self.max_closure[q], self.ledger.closure(q)["relative_error"])
        self.last = {"heat_rate_W": heat_J / dt, "melt_rate_kg_s": melt_kg / dt,
                     "outer_iterations": report.outer_iterations}
        if n_before and not len(self.particles) and math.isnan(self.events["all_melted_s"]):
            self.events["all_melted_s"] = self.s.state.time_s
        self.timers["coupling"] += time.perf_counter() - t5

    def liquid_coupling(self, gas_coupling, melt_src: CellSources, p, dt: float):
        """The liquid's coupling: the particles' fraction and velocity, the melt sources, no drag on the
        cells (the solver's Gidaspow on the faces needs the Sauter diameter of the constituents,
        d_32 = sum V / sum (V / d)) and no heat (§3.2 assumption ii) unless ``physics.liquid_solid_heat``, then
        the implicit exchange with the particles' conductances ``liquid_G`` (`heat_sources`)."""
        g = self.s.grid
        vol = self.kernel.deposit(p.x, p.volume_m3) if len(p) else np.zeros(g.shape)
        d_flow = self.flow_diameters_m(p) if len(p) else None
        per_d = (self.kernel.deposit(p.x, p.volume_m3 / (p.d_m if d_flow is None else d_flow)) if len(p)
                 else np.zeros(g.shape))
        d32 = np.where(per_d > 0, vol / np.where(per_d > 0, per_d, 1.0), 0.0)
        scale = 1.0 / (g.cell_volume_m3 * dt)
        zero = np.zeros(g.shape)
        heat = {"H_pf_W_m3K": zero} if self.liquid_G is None else liquid_heat_fields(self.kernel, p, self.liquid_G)
        return replace(gas_coupling, K_kg_m3s=zero, S_mass_kg_m3s=melt_src.mass_kg * scale,
                       S_momentum_N_m3=[m * scale for m in melt_src.momentum_kg_m_s],
                       S_heat_W_m3=melt_src.enthalpy_J * scale, Q_pf_W_m3=zero, d_p_m=d32, **heat)

    # -------------------------------------------------------------------- output

    def row(self) -> list[float]:
        s, p = self.s, self.particles
        g, st = s.grid, s.state
        axis = AXES.index(self.scene.geometry.flow_axis)
        T = st.temperature_K(0)
        flux = st.fields[0].mass_flux_kg_s[axis][sl(axis, -1)]
        T_last = T[sl(axis, -1)]
        out = flux > 0
        T_out = float((flux * T_last)[out].sum() / flux[out].sum()) if out.any() else math.nan
        fluid = g.fluid
        p_in = float(st.p_Pa[sl(axis, 0)][fluid[sl(axis, 0)]].mean())
        p_out = float(st.p_Pa[sl(axis, -1)][fluid[sl(axis, -1)]].mean())
        stores = self.ledger.stores
        d_mean = float(np.cbrt(np.mean(p.d_m ** 3))) if len(p) else math.nan
        T_mean = float(np.average(p.T_K, weights=p.mass_kg)) if len(p) else math.nan
        fluid_mass = (stores["gas"]["mass_kg"] + stores["liquid"]["mass_kg"] if self.three
                      else stores["fluid"]["mass_kg"])
        row = [st.time_s, float(p.mass_kg.sum()), len(p), d_mean, T_mean, self.last["heat_rate_W"],
               self.last["melt_rate_kg_s"], self.handover.totals()[0], fluid_mass, T_out,
               p_in - p_out, self.ledger.closure("mass_kg")["relative_error"],
               self.ledger.closure("energy_J")["relative_error"], self.last["outer_iterations"],
               self.timers["fluid"], self.timers["dem"], self.timers["coupling"], self.timers["melt"],
               self.dem_time_fraction]
        if self.three:
            row += [stores["liquid"]["mass_kg"], self.removed["mass_kg"], self.removed["energy_J"], self.liquid_drag_N]
        if len(self.scene.solids) > 1:
            row += list(np.bincount(p.cls, weights=p.mass_kg, minlength=len(self.scene.solids)).astype(float))
        if self.probe_z_m is not None:
            row.append(plane_mean_pressure_Pa(g, st.p_Pa, g.origin_m[2] + self.probe_z_m))
        if self.softening is not None:
            row += self.softening_row(p)
        return row

    def lifted_heat_J(self) -> dict:
        """Heat into the particles so far from the switched-on lifts [J]: ``liquid_solid`` (from the melt),
        ``contact`` (net through contacts: the walls' share, pairs cancel) and ``contact_gross`` (the
        particles' contact heat in summed magnitudes); zeros with both switches off (`heat_sources`)."""
        if self.heat_sources is None:
            return {"liquid_solid": 0.0, "contact": 0.0, "contact_gross": 0.0}
        return dict(self.heat_sources.totals_J)

    def finished(self) -> bool:
        return not len(self.particles) and not len(self.handover.mass_kg)


def plane_mean_pressure_Pa(grid, p_Pa: np.ndarray, z_m: float) -> float:
    """Pressure averaged over the fluid cells of the horizontal plane at height ``z_m`` [Pa], linear
    between the two cell layers whose centres bracket it (the thesis's surface average at a probe
    height, §5.2.1: y = 0.05 m)."""
    z_c = grid.origin_m[2] + (np.arange(grid.shape[2]) + 0.5) * grid.h[2]
    if not z_c[0] <= z_m <= z_c[-1]:
        raise ConfigError(f"bed.pressure_probe_height_m: z = {z_m:g} m lies outside the cell centres "
                          f"{z_c[0]:g}..{z_c[-1]:g} m of the grid")
    k = min(int(np.searchsorted(z_c, z_m, side="right")) - 1, grid.shape[2] - 2)
    w = (z_m - z_c[k]) / grid.h[2]
    means = [float(p_Pa[:, :, j][grid.fluid[:, :, j]].mean()) for j in (k, k + 1)]
    return (1.0 - w) * means[0] + w * means[1]


def _metrics(rows: list[list[float]], run: FullRun) -> dict:
    data = np.asarray(rows, float)
    t, mass = data[:, 0], data[:, 1]
    m0 = mass[0]
    half = np.flatnonzero(mass <= 0.5 * m0)
    return {"packed_bed_mass_initial_kg": float(m0), "packed_bed_mass_final_kg": float(mass[-1]),
            "half_mass_time_s": float(t[half[0]]) if len(half) else None,
            "first_removal_s": results.not_reached(run.events["first_removal_s"]),
            "melt_time_s": results.not_reached(run.events["all_melted_s"]),
            "particles_initial": int(data[0, 2]), "particles_final": int(data[-1, 2])}


def run_scene(scene, out_dir, restart_from=None, progress=True, stop_when_melted=True,
              packing_cache=PACKING_CACHE, log=None, on_output=None) -> dict:
    """Run a scene with the full model and write its results folder; returns the summary dict.

    Parameters
    ----------
    scene : toolkit.scene.Scene
    out_dir : path
        Results folder (docs/design.md §5).
    restart_from : path, optional
        A results folder whose ``checkpoint.npz`` the run continues from (up to the scene's
        ``t_end_s``); the rows written before it are kept.
    progress : bool
        Progress line on stderr.
    stop_when_melted : bool
        End once no solid is left and nothing is pending hand-over.
    packing_cache : path or None
        Folder of settled packings reused between runs (None: always settle anew).
    on_output : callable, optional
        Called as ``on_output(run)`` with the `FullRun` at the start and after every output row
        (a case's own probes and maps; `validation.cases_wax_layer`).
    """
    wall0 = time.perf_counter()
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    dt = scene.numerics.dt_s
    n_steps = int(round(scene.numerics.t_end_s / dt))
    out_every = max(1, int(round(scene.numerics.output_interval_s / dt)))
    run = FullRun(scene, packing_cache=packing_cache, log=log)
    rows, wall_before = [], 0.0
    frames = output.FrameWriter(out_dir) if scene.outputs.fields else None
    if restart_from is not None:
        arrays, info = output.load_checkpoint(restart_from)
        for note in checkpoint.check_restart(info.get("scene"), scene, str(Path(restart_from) / output.CHECKPOINT),
                                             info.get("time_s")):
            (log or print)(note)
        wall_before = _restore(run, arrays, info)
        rows = [list(r) for r in arrays["rows"]]
        if frames is not None:
            frames = output.FrameWriter(out_dir, info["fluid_frames"], info["particle_frames"])
    else:
        rows.append(run.row())
        if frames is not None:
            frames.write(0.0, run.s.state, run.particles, run.alpha_s)
        if on_output is not None:
            on_output(run)
    bar = Progress(progress, scene.numerics.t_end_s, dt)
    chk_time = run.s.state.time_s
    chk_written = restart_from is not None
    try:
        while run.s.state.step < n_steps:
            try:
                run.step()
            except (CdmeltError, np.linalg.LinAlgError) as exc:
                # a state the step cannot take (divergence, a cell overfilled by particles, a particle
                # outside the grid) stops the run with where and when, keeping the last good checkpoint
                kind = SolverDivergedError if isinstance(exc, np.linalg.LinAlgError) else type(exc)
                where = (f"the last good checkpoint is {out_dir / output.CHECKPOINT} (t = {chk_time:g} s)"
                         if chk_written else "no checkpoint was written yet (the run stopped before its first output)")
                raise kind(f"fluid step {run.s.state.step + 1} (t = {run.s.state.time_s:g} s): {exc}; "
                           f"{where}") from exc
            step = run.s.state.step
            done = stop_when_melted and run.finished()
            if step % out_every == 0 or step == n_steps or done:
                t_out = time.perf_counter()
                rows.append(run.row())
                if frames is not None:
                    frames.write(run.s.state.time_s, run.s.state, run.particles, run.alpha_s)
                _save(run, out_dir, rows, frames, wall_before + time.perf_counter() - wall0)
                output.write_timeseries(out_dir, run.columns, rows)
                if on_output is not None:
                    on_output(run)
                chk_time = run.s.state.time_s
                chk_written = True
                run.timers["output"] += time.perf_counter() - t_out
            bar.update(run.s.state.time_s, step, len(run.particles))
            if done:
                break
    finally:
        bar.close()
    output.write_timeseries(out_dir, run.columns, rows)
    wall = wall_before + time.perf_counter() - wall0
    ledger = {"closure": {q: run.ledger.closure(q) for q in ("mass_kg", "energy_J")},
              "max_relative_error": dict(run.max_closure), "flows": run.ledger.summary()["flows"],
              "stored": run.ledger.stores, "steps": run.ledger.steps}
    extra = {"timers_s": run.timers, "grid": {"shape": list(run.s.grid.shape), "cell_size_m": run.s.cell_size_m,
                                             "kernel": scene.grid.kernel},
             "dem_substeps": run.s.n_sub, "melt_substeps": run.s.n_melt,
             "dem_time_fraction": run.dem_time_fraction,
             "packing": run.s.packing_info, "drag": drag_law(scene, run.three),
             "fluid_phases": [ph.name for ph in run.s.state.phases],
             "removal_handover": run.mode, "restarted": restart_from is not None,
             "unconverged_fluid_steps": run.unconverged, "halved_fluid_steps": run.halved,
             "fluid_scheme_defects": run.defects, "lifted_heat_J": run.lifted_heat_J(),
             "threads": numba.get_num_threads(), "openblas_cores": openblas_cores()}
    output.write_summary(out_dir, scene, wall, run.s.state.time_s, ledger, _metrics(rows, run),
                         {**extra, "plan": make_plan(scene).text()})
    return output.results.read_summary(out_dir)


def _save(run: FullRun, out_dir: Path, rows, frames, wall_s: float):
    meta = {"wall_time_s": wall_s, "events": run.events, "max_closure": run.max_closure, "timers": run.timers,
            "unconverged": run.unconverged, "halved": run.halved, "defects": run.defects, "dem_steps": run.dem_steps,
            "last": run.last, "liquid_removed": run.removed, "lifted_heat_J": run.lifted_heat_J(),
            "fluid_frames": frames.entries if frames else [],
            "particle_frames": frames.particles.frames if frames else [],
            "scene": checkpoint.scene_record(run.scene)}
    output.save_checkpoint(out_dir, state=run.s.state, particles=run.particles, engine=run.s.engine,
                           melt_state=run.melt_state, queues=run.queues(), ledger=run.ledger, meta=meta,
                           rows=rows, columns=run.columns)


def _restore(run: FullRun, arrays: dict, info: dict) -> float:
    if info["columns"] != run.columns:
        raise ConfigError(f"--restart: the checkpoint's columns {info['columns']} are not this version's")
    st = run.s.state
    output.restore_fluid(st, arrays)
    st.time_s, st.step = info["time_s"], info["step"]
    output.restore_particles(run.particles, arrays, info)
    if run.s.engine is not None:
        output.restore_engine(run.s.engine, arrays, info)
    for k, v in arrays.items():
        if k.startswith("melt_"):
            setattr(run.melt_state, k[len("melt_"):], v)
        else:
            for name, queue in run.queues().items():
                if k.startswith(name + "_"):
                    setattr(queue, k[len(name) + 1:], v)
    output.restore_ledger(run.ledger, info)
    run.events, run.max_closure, run.timers, run.last = (info["events"], info["max_closure"], info["timers"],
                                                         info["last"])
    run.events = {k: math.nan if v is None else v for k, v in run.events.items()}
    run.removed = dict(info.get("liquid_removed", run.removed))
    run.unconverged = {k: math.nan if v is None else v for k, v in info.get("unconverged", run.unconverged).items()}
    run.halved = {k: math.nan if v is None else v for k, v in info.get("halved", run.halved).items()}
    run.defects = dict(info.get("defects", run.defects))
    run.dem_steps = dict(info.get("dem_steps", run.dem_steps))
    if run.heat_sources is not None:
        run.heat_sources.totals_J.update(info.get("lifted_heat_J", {}))
    return float(info["wall_time_s"])
