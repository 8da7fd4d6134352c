"""One fluid time step: SIMPLE outer iterations for the momentum of all phases and the shared pressure, then energy.

The step is fully implicit (backward Euler). Phase 0 is the primary
(continuous) phase; phases 1.. are secondary (the melt). Each outer iteration

1. evaluates the interphase drag K_qr of every `PhasePair` on the current state
   (and, for a phase named in ``particle_drag``, its particle drag on the faces);
2. solves the momentum of every component, all phases together when drag
   couples them (`coupled`), with the latest pressure and mass fluxes;
3. solves the phase-coupled pressure correction on the summed volumetric
   continuity of all phases and corrects the face velocities fully (with
   the partial-elimination coefficients) and the pressure by ``relax_p``;
4. solves each secondary phase's alpha from its own continuity with the
   corrected velocities (implicit, upwind, bounded: `volume_fraction`), with
   its melt source and `LiquidOutlet` sink (under-relaxed by ``relax_alpha``),
   and sets the primary's alpha to the rest of the void,
   alpha_0 = 1 - alpha_s - sum alpha_secondary.

So the fractions sum to 1 - alpha_s by construction, every secondary phase
conserves its mass exactly (with ``relax_alpha`` < 1: to ``tol``, the rest
booked as its defect), and the primary's continuity is what the outer
iterations converge: the step has converged when the momentum residual of the
corrected state, relative to its right-hand side, and the continuity residual
of every phase, relative to V/dt plus the largest face volume flux, are below
``tol``. What is left is the phase's mass defect, reported.

Bound by the void. The secondaries' faces carry their donor cell's alpha.
With secondaries present the primary's face fraction is the face void times
the donor cell's primary share of its void, (1 - alpha_s)_f alpha_0,d /
(1 - alpha_s)_d (saturation upwinding, as in porous-media flow; with no
secondary it is the face void, the one-phase value). The primary's continuity
is then an M-matrix equation in alpha_0 like the secondaries', so a converged
step has alpha_0 >= 0: the secondaries never fill more than the void. A full
cell lets no primary out, so the pressure rises until no more liquid enters,
and a pool takes the liquid's hydrostatic pressure. While a cell fills, an
iterate can over-fill it (alpha_0 < 0), which traps the primary there and
makes the plain iterates oscillate; such a step (or one that does not
converge) is redone from its start with the primary's faces taken from its
own continuity (>= 0 in every iterate), the interphase drag held at the start
state and no relaxation of the fractions (`_iterate`). A step that still does
not converge while a secondary fills a cell raises `SolverDivergedError`
naming the cell; so does one that ends with a cell over-full.

Then all phases' enthalpies are solved together (heat between phases
implicit). With one phase this is the one-phase SIMPLE(C) step.

Ideal gas (the primary phase with `FluidPhase.ideal_gas`; in a domain with
an outlet). Its density rho = p_op M(Y) / (R T) varies per cell; the mass fluxes
carry the upwind face density (an entering one the inlet's state), the
momentum's inertia the start-of-step density, and the pressure correction
makes the gas's mass continuity hold, (rho alpha - rho^n alpha^n) V/dt +
sum_f F_f = S V, divided by its reference density ``rho_kg_m3`` (so the
residuals stay volume flows; secondary phases add their
volumetric continuity unchanged). In every outer iteration, after the velocity
correction, the species mass fractions and the enthalpy h(T, Y) are solved
with the new mass fluxes (`transport`, `energy.assemble_gas_enthalpy`; with
secondary phases all enthalpies in one block, the gas's T linearised about
its iterate in the exchange), T follows from h and Y, and the density from
T and Y; the continuity residual taken with that density decides
convergence by the same ``tol``. The
species and the enthalpy are written in continuity-consistent form, so what
the unconverged continuity leaves (r per cell) is booked per species and for
energy as the defect sum phi_P r dt.
"""
from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field

import numpy as np
from numba import njit

from cdmelt.toolkit.correlations import DRAG_PAIR
from cdmelt.toolkit.errors import ConfigError, SolverDivergedError

from ..grid import T_REF_K, Grid, Patch, side_name, sl
from . import coupled, energy, linsolve, momentum, pressure, sequence_solve, transport
from .gas import uniform_Y
from .interphase import PhasePair
from .linsolve import solve
from .momentum import face_weight, to_faces, to_faces_weighted
from .particle_drag import particle_K_faces, push_is_lo
from .state import Coupling, FlowState, LiquidOutlet, PhaseInlet
from .viscosity import Laminar
from .volume_fraction import (continuity_residual_m3_s, donor_faces, donor_is_lo, donor_share_faces,
                              solve_volume_fraction, upwind_face_alpha)


MAX_HALVINGS = 8   # a step may shrink to 1/256 of its size


@dataclass(frozen=True)
class SolverSettings:
    """Numerical settings of the fluid step.

    algorithm : 'simplec' (d = alpha A / (a_P - sum a_nb)) or 'simple' (d = alpha A / a_P).
    relax_u, relax_p : under-relaxation of momentum and pressure (0, 1].
    max_outer : SIMPLE iterations per step.
    tol : relative momentum (and primary continuity) residual at which a step has converged; the
        momentum residual is relative to |b| + |rho alpha g V| per face. How a looser tol changes the
        floating ice bed: benchmarks/bench_fluid_step.py --tol-study (results/fluid_tol_study.csv).
    method : linear solver ('direct' or 'bicgstab').
    momentum_method : linear solver of the momentum predictor (None: ``method``); 'scaled_bicgstab'
        (`linsolve.solve`: BiCGSTAB on the Jacobi-scaled system, SuperLU where it does not converge)
        solves the phase-coupled blocks of three fluids without factorising them.
    pressure_method : how the pressure corrections of a step's outer iterations are solved
        (`sequence_solve.SequenceSolver`): 'direct' (`linsolve.solve` with ``method``), 'reused_lu' (the
        step's first system factorised, the later ones by conjugate gradients preconditioned with it) or
        'amg' (conjugate gradients preconditioned by the multigrid hierarchy of the step's first system);
        both to |b - A x| <= `sequence_solve.RTOL` |b|.
    fraction_method : the same for the volume fractions of the secondary phases (and the primary's own
        continuity): 'direct', 'reused_lu' (BiCGSTAB preconditioned by the first system's factors) or 'jacobi'
        (BiCGSTAB preconditioned by each system's diagonal: no factorisation, linear in the cells).
    energy_method : linear solver of the enthalpies (None: ``method``); 'scaled_bicgstab' as for the momentum.
    max_speed_m_s : a face speed above this stops the run (diverged).
    gravity_m_s2 : gravitational acceleration vector.
    alpha_floor : a phase thinner than this keeps a defined velocity and enthalpy through an
        inertia floor (momentum: max(alpha^n, floor); energy: see `energy.assemble_enthalpy`).
    relax_alpha : under-relaxation of the secondary fractions between outer iterations (0, 1]; the
        converged step does not depend on it (0.5 speeds up a front entering a dry bed several-fold, and
        damps the period-2 cycle of a trace of melt (alpha ~ 1e-11) that the gas drag carries up beside
        a melting particle, which with 1.0 leaves those steps unconverged).
    max_halvings : a step that does not converge in ``max_outer`` iterations is redone from its start
        as two steps of half the size, each of which may halve again, at most this many times (0: no
        halving, the step ends unconverged). The inertia term grows as the step shrinks, so the halves
        can converge where the whole step stalls (e.g. the wax bed with 'static' outlet backflow). The
        halves take the same couplings (rates per second); their flows are summed in the step's report.
    """

    algorithm: str = "simplec"
    relax_u: float = 0.8
    relax_p: float = 1.0
    max_outer: int = 200
    tol: float = 1e-9
    method: str = "direct"
    momentum_method: str | None = None
    pressure_method: str = "direct"
    fraction_method: str = "direct"
    energy_method: str | None = None
    max_speed_m_s: float = 1e3
    gravity_m_s2: tuple[float, float, float] = (0.0, 0.0, 0.0)
    alpha_floor: float = 1e-8
    relax_alpha: float = 0.5
    max_halvings: int = 0

    def __post_init__(self):
        for key in ("relax_u", "relax_p", "relax_alpha"):
            v = getattr(self, key)
            if not 0.0 < v <= 1.0:
                raise ConfigError(f"{key} = {v}; must lie in (0, 1]")
        if self.algorithm not in ("simple", "simplec"):
            raise ConfigError(f"algorithm = {self.algorithm!r}; allowed: ('simple', 'simplec')")
        if self.max_outer < 1:
            raise ConfigError(f"max_outer = {self.max_outer}; must be >= 1")
        for key in ("method", "momentum_method", "energy_method"):
            v = getattr(self, key)
            if v is not None and v not in linsolve.METHODS:
                raise ConfigError(f"{key} = {v!r}; allowed: {linsolve.METHODS}")
        for key, allowed in (("pressure_method", sequence_solve.METHODS),
                             ("fraction_method", ("direct", "reused_lu", "jacobi"))):
            if getattr(self, key) not in allowed:
                raise ConfigError(f"{key} = {getattr(self, key)!r}; allowed: {allowed}")
        if not 0.0 <= self.alpha_floor < 1e-3:
            raise ConfigError(f"alpha_floor = {self.alpha_floor}; must lie in [0, 1e-3)")
        if not 0 <= self.max_halvings <= MAX_HALVINGS:
            raise ConfigError(f"max_halvings = {self.max_halvings}; must lie in [0, {MAX_HALVINGS}]")


@dataclass
class PhaseFlows:
    """Flows of one phase over one step.

    ``mass_out_kg``/``energy_out_J`` are everything that left (patches and the
    `LiquidOutlet`); ``*_removed`` is the outlet's part of it. ``energy_source_J``
    comes from the particles (S_heat, Q_pf, H_pf), ``energy_exchange_J`` from the
    other fluid phases. The defects are what the scheme itself created (the
    unconverged part of the primary's continuity, round-off clipping of alpha;
    the energy of the alpha floor): not flows, reported to show they are small.
    An ideal-gas phase's defects are sum phi_P r dt of its continuity residual r
    (`transport`), its flows per species in `StepReport.species`.
    """

    mass_in_kg: float = 0.0
    mass_out_kg: float = 0.0
    mass_removed_kg: float = 0.0
    mass_source_kg: float = 0.0
    mass_defect_kg: float = 0.0
    energy_in_J: float = 0.0
    energy_out_J: float = 0.0
    energy_removed_J: float = 0.0
    energy_source_J: float = 0.0
    energy_exchange_J: float = 0.0
    energy_defect_J: float = 0.0


@dataclass
class SpeciesFlows:
    """Flows of each species of an ideal-gas phase over one step [kg], shape (n_species,) in
    `toolkit.gasmix.SPECIES` order: through the box sides, from the coupling's sources, and the defect
    sum Y_P r dt that the continuity residual r leaves (`transport`); stored change = in - out + source + defect."""

    in_kg: np.ndarray
    out_kg: np.ndarray
    source_kg: np.ndarray
    defect_kg: np.ndarray


@dataclass
class StepReport:
    """What one step did, and the boundary and source flows the ledger needs (integrated over the step).

    The totals sum all phases: ``mass_out_kg`` and ``energy_out_J`` include the
    `LiquidOutlet` removal (of which ``removed_*``), ``energy_source_J`` the
    particle sources and the exchange between phases (which sums to zero).
    ``phases`` has the same per phase name.
    """

    outer_iterations: int
    converged: bool
    momentum_residual: float
    continuity_residual_m3_s: float
    mass_in_kg: float = 0.0
    mass_out_kg: float = 0.0
    mass_source_kg: float = 0.0
    energy_in_J: float = 0.0
    energy_out_J: float = 0.0
    energy_source_J: float = 0.0
    removed_mass_kg: float = 0.0
    removed_energy_J: float = 0.0
    mass_defect_kg: float = 0.0
    energy_defect_J: float = 0.0
    phases: dict[str, PhaseFlows] = field(default_factory=dict)
    particle_force_N: dict[str, np.ndarray] = field(default_factory=dict)
    """Per phase with face particle drag (``particle_drag``): the force of that phase's drag on the
    particles of each cell, shape (3,) + grid.shape [N] (`FluidSolver.particle_reaction_N`); over
    halved sub-steps their time mean."""
    mean_temperature_K: list[np.ndarray] = field(default_factory=list)
    """Per phase, the temperature per cell [K] at which the step's implicit exchange H (T_p - T) was
    taken: the end temperature, over halved sub-steps their time mean (so that a caller can book
    the heat the particles gave exactly)."""
    species: dict[str, SpeciesFlows] = field(default_factory=dict)
    """Per ideal-gas phase, its flows per species (`SpeciesFlows`)."""
    sub_steps: int = 1
    """Steps the step was taken in (> 1 where it was halved: `SolverSettings.max_halvings`)."""

    def book_phase(self, name: str, flows: PhaseFlows) -> None:
        """Record one phase's flows under ``name`` and add them to the step's totals."""
        self.phases[name] = flows
        self.mass_in_kg += flows.mass_in_kg
        self.mass_out_kg += flows.mass_out_kg
        self.mass_source_kg += flows.mass_source_kg
        self.energy_in_J += flows.energy_in_J
        self.energy_out_J += flows.energy_out_J
        self.energy_source_J += flows.energy_source_J + flows.energy_exchange_J
        self.removed_mass_kg += flows.mass_removed_kg
        self.removed_energy_J += flows.energy_removed_J
        self.mass_defect_kg += flows.mass_defect_kg
        self.energy_defect_J += flows.energy_defect_J


@dataclass
class _GasContext:
    """What one step of an ideal-gas primary phase keeps: per box side that carries flow its kind, patch T
    and entering mass fractions (inlets; None at outlets, whose backflow brings the cell's), the species and
    total mass sources [kg/(m^3 s)], and the last transport solve's operator, enthalpy terms and inlet
    fractions (for the step's flows)."""

    sides: dict
    S_species: np.ndarray
    S_total: np.ndarray
    last: tuple | None = None
    exchange: tuple | None = None
    """With secondary phases: the heat exchange H [W/K] per ordered pair and every phase's temperature as
    the last enthalpy solve took it (the gas's linearised about its iterate)."""


def _check_finite(state: FlowState, what: str, arr: np.ndarray, limit: float):
    """Raise SolverDivergedError naming ``what`` and the first entry of ``arr`` not finite or above ``limit``
    in magnitude."""
    if _all_within(arr, limit):
        return
    bad = ~np.isfinite(arr) | (np.abs(arr) > limit)
    if np.any(bad):
        cell = tuple(int(i) for i in np.unravel_index(np.flatnonzero(bad)[0], arr.shape))
        value = arr[cell]
        raise SolverDivergedError(f"step {state.step + 1} (t = {state.time_s:g} s): {what} = {value:g} at index "
                                  f"{cell} (limit {limit:g})")


def _all_within(arr, limit: float) -> bool:
    """Every entry of ``arr`` finite and at most ``limit`` in magnitude."""
    if type(arr) is np.ndarray and arr.dtype == np.float64:
        return _within_nb(arr.reshape(-1), float(limit))
    return bool(np.all(np.isfinite(arr) & (np.abs(arr) <= limit)))


@njit(cache=True)
def _within_nb(x, limit):
    """Every entry of ``x`` finite and at most ``limit`` in magnitude."""
    for v in x:
        if not (abs(v) <= limit and abs(v) < np.inf):
            return False
    return True


@njit(cache=True)
def _largest_summed_product_nb(xs, us):
    """max_e sum_q |xs[q][e] us[q][e]| (phases summed in order), NaN where any sum is NaN (as ``np.max``)."""
    best = -np.inf
    for e in range(xs[0].shape[0]):
        total = abs(xs[0][e] * us[0][e])
        for q in range(1, len(xs)):
            total += abs(xs[q][e] * us[q][e])
        if total != total:
            return total
        if total > best:
            best = total
    return best


@njit(cache=True)
def _gas_residual_nb(fluid, rho, alpha, rho_old, alpha_old, S_total, F0, F1, F2, V, dt):
    """`FluidSolver._gas_residual_kg_s` of float64 fields in one pass (its numpy form's operations, in its order)."""
    n0, n1, n2 = alpha.shape
    out = np.empty((n0, n1, n2))
    for i in range(n0):
        for j in range(n1):
            for k in range(n2):
                if not fluid[i, j, k]:
                    out[i, j, k] = 0.0
                    continue
                div = 0.0 + (F0[i + 1, j, k] - F0[i, j, k])  # the 0 that sum() starts from
                div += F1[i, j + 1, k] - F1[i, j, k]
                div += F2[i, j, k + 1] - F2[i, j, k]
                out[i, j, k] = ((rho[i, j, k] * alpha[i, j, k] - rho_old[i, j, k] * alpha_old[i, j, k]) * V / dt + div
                                - S_total[i, j, k] * V)
    return out


class FluidSolver:
    """Advance a `FlowState` by one implicit step given the particle `Coupling` of each phase.

    Parameters
    ----------
    grid : Grid
    settings : SolverSettings
    closure : object with ``effective_viscosity_Pa_s`` (see `viscosity`); laminar by default. One that also has
        ``effective_conductivity_W_mK(phase, T_K, Y, grid)`` gives an ideal-gas phase its conductivity per cell
        (`fullmodel.reacting.mixture_viscosity.MixtureTransport`); otherwise the phase's ``k_W_mK``.
    pairs : sequence of `PhasePair`
        Drag and heat between fluid phases (implicit).
    inlets : dict, optional
        ``{phase name: {side: PhaseInlet}}`` on the grid's inlet sides. A phase not
        listed on an inlet side takes the grid's patch if it is the primary phase
        (phase 0; its face alpha is then the adjacent cell's); for a secondary phase
        the side is a wall (no flow, adiabatic).
    outlets : sequence of `LiquidOutlet`
        Cells where a secondary phase is removed.
    particle_drag : dict, optional
        ``{phase name: law}``, law a name in `toolkit.correlations.DRAG_PAIR`: the solver evaluates the
        particle–phase K of that phase on the faces (`particle_drag`) from the donor cell's fraction and
        viscosity, the solid fraction and the coupling's ``d_p_m``; that phase's coupling must then
        carry K_kg_m3s = 0. Needed for a phase that advances into cells holding none of it (a liquid
        front entering a dry bed).
    """

    def __init__(self, grid: Grid, settings: SolverSettings = SolverSettings(), closure=None, *,
                 pairs: tuple[PhasePair, ...] = (), inlets: dict[str, dict[str, PhaseInlet]] | None = None,
                 outlets: tuple[LiquidOutlet, ...] = (), particle_drag: dict[str, str] | None = None):
        self.grid = grid
        self.settings = settings
        self.closure = closure or Laminar()
        self.pairs = tuple(pairs)
        self.inlets = {name: dict(sides) for name, sides in (inlets or {}).items()}
        self.outlets = tuple(outlets)
        self.particle_drag = dict(particle_drag or {})
        for name, law in self.particle_drag.items():
            if law not in DRAG_PAIR:
                raise ConfigError(f"particle drag law of phase {name!r} = {law!r}; allowed: {sorted(DRAG_PAIR)}")
        for name, sides in self.inlets.items():
            for side in sides:
                if side not in grid.patches or grid.patches[side].kind != "inlet":
                    raise ConfigError(f"inlet of phase {name!r} on side {side!r}: that side is a "
                                      f"{grid.patches.get(side, Patch('wall')).kind}, not an inlet")
        for out in self.outlets:
            if np.shape(out.cells) != grid.shape:
                raise ConfigError(f"LiquidOutlet cells shape {np.shape(out.cells)} != grid shape {grid.shape}")
        self._views: dict[tuple[int, str], Grid] = {}
        self._gas_ctx: _GasContext | None = None
        self._geometries: dict[tuple[int, str, int], momentum.ComponentGeometry] = {}
        self._face_volumes: dict[int, np.ndarray] = {}

    # -- set-up per phase ------------------------------------------------------------------------------

    def _check(self, state: FlowState, couplings):
        names = [ph.name for ph in state.phases]
        N = len(names)
        if len(couplings) != N:
            raise ConfigError(f"{len(couplings)} couplings for {N} fluid phases; need one per phase")
        for c in couplings[1:]:
            if not np.array_equal(c.alpha_s, couplings[0].alpha_s):
                raise ConfigError("couplings of the phases disagree on alpha_s; the solid fraction is one field")
        for name in self.inlets:
            if name not in names:
                raise ConfigError(f"inlet given for phase {name!r}; phases: {names}")
        for out in self.outlets:
            if out.phase not in names[1:]:
                raise ConfigError(f"LiquidOutlet phase {out.phase!r} must be a secondary phase; secondary: "
                                  f"{names[1:]}")
        for p in self.pairs:
            if not (0 <= p.i < N and 0 <= p.j < N):
                raise ConfigError(f"PhasePair ({p.i}, {p.j}): phase index outside 0..{N - 1}")
        self._check_gas(state, couplings)
        for name in self.particle_drag:
            if name not in names:
                raise ConfigError(f"particle drag given for phase {name!r}; phases: {names}")
            c = couplings[names.index(name)]
            if np.any(c.K_kg_m3s != 0):
                raise ConfigError(f"phase {name!r}: its particle drag is evaluated on the faces, but its coupling "
                                  f"also carries K_kg_m3s up to {np.max(np.abs(c.K_kg_m3s)):g}; give one of them")
            d_p = np.zeros(self.grid.shape) if c.d_p_m is None else c.d_p_m
            bad = self.grid.fluid & (c.alpha_s > 0) & ~(d_p > 0)
            if np.any(bad):
                cell = tuple(int(i) for i in np.argwhere(bad)[0])
                raise ConfigError(f"phase {name!r}: coupling d_p_m = {d_p[cell]:g} m at cell {cell} where "
                                  f"alpha_s = {c.alpha_s[cell]:g}; the particle drag needs d_p_m > 0 there")

    def _check_gas(self, state: FlowState, couplings):
        """An ideal-gas phase: the primary, in a domain with an outlet; species inlets and sources well formed."""
        gas_phases = [q for q, ph in enumerate(state.phases) if ph.ideal_gas is not None]
        if not gas_phases:
            for name, sides in self.inlets.items():
                for side, given in sides.items():
                    if given.mass_fractions is not None:
                        raise ConfigError(f"inlet {side!r} of phase {name!r}: mass_fractions given, but the phase "
                                          f"is not an ideal gas (FluidPhase.ideal_gas)")
            for q, c in enumerate(couplings):
                if c.S_species_kg_m3s is not None:
                    raise ConfigError(f"coupling of phase {state.phases[q].name!r}: S_species_kg_m3s given, but "
                                      f"the phase is not an ideal gas")
            return
        if gas_phases != [0]:
            raise ConfigError(f"ideal-gas phases at indices {gas_phases}; an ideal gas must be phase 0 (the primary) "
                              f"and the only ideal gas")
        f, c, g = state.fields[0], couplings[0], self.grid
        if not g.has_pressure_patch():
            raise ConfigError(f"ideal-gas phase {state.phases[0].name!r} in a domain without an outlet: patches "
                              f"{ {k: v.kind for k, v in g.patches.items()} }; need at least one 'outlet' (a closed "
                              f"domain needs a time-varying operating pressure, which the solver does not have)")
        ns = len(state.phases[0].ideal_gas.thermo.species)
        if f.Y is None or f.Y.shape != (ns,) + g.shape or f.rho_kg_m3 is None or f.T_K is None:
            raise ConfigError(f"ideal-gas phase {state.phases[0].name!r}: its fields need Y of shape {(ns,) + g.shape}, "
                              f"rho_kg_m3 and T_K (PhaseFields.uniform makes them)")
        if c.S_species_kg_m3s is None:
            if np.any(np.where(g.fluid, c.S_mass_kg_m3s, 0.0) != 0.0):
                raise ConfigError(f"ideal-gas phase {state.phases[0].name!r}: S_mass_kg_m3s up to "
                                  f"{np.max(np.abs(c.S_mass_kg_m3s)):g} kg/(m^3 s) with no S_species_kg_m3s; give "
                                  f"the source per species (shape {(ns,) + g.shape}, each >= 0)")
            return
        S = c.S_species_kg_m3s
        if S.shape != (ns,) + g.shape:
            raise ConfigError(f"S_species_kg_m3s shape {S.shape}; need {(ns,) + g.shape}")
        if not np.all(np.isfinite(S)) or np.any(S < 0):
            raise ConfigError(f"S_species_kg_m3s min {np.min(S):g} kg/(m^3 s); each species source must be finite "
                              f"and >= 0 (consumption belongs to the chemistry step)")
        total = S.sum(axis=0)
        gap = np.where(g.fluid, np.abs(total - c.S_mass_kg_m3s), 0.0)
        if np.any(gap > 1e-12 * max(float(np.max(total)), 1e-300)):
            raise ConfigError(f"S_mass_kg_m3s differs from the sum of S_species_kg_m3s by up to {np.max(gap):g} "
                              f"kg/(m^3 s); must be their sum (to 1e-12 relative)")

    def _view(self, q: int, name: str) -> Grid:
        """The grid with this phase's inlet velocities and temperatures on its patches."""
        key = (q, name)
        if key not in self._views:
            g = self.grid
            patches = dict(g.patches)
            for side, patch in g.patches.items():
                if patch.kind != "inlet":
                    continue
                given = self.inlets.get(name, {}).get(side)
                if given is not None:
                    patches[side] = Patch("inlet", velocity_m_s=given.velocity_m_s, T_K=given.T_K)
                elif q > 0:
                    patches[side] = Patch("wall")  # a secondary phase that does not enter: closed and adiabatic
            self._views[key] = dataclasses.replace(g, patches=patches)
        return self._views[key]

    def _face_volume_m3(self, d: int) -> np.ndarray:
        """Control volume of each face normal to ``d`` [m^3] (`momentum.face_weight`), kept per axis; read-only."""
        if d not in self._face_volumes:
            vol = self.grid.cell_volume_m3 * face_weight(self.grid, d)
            vol.flags.writeable = False
            self._face_volumes[d] = vol
        return self._face_volumes[d]

    def _geometry(self, q: int, name: str, d: int) -> momentum.ComponentGeometry:
        """The grid-only part of this phase's momentum of component ``d``, kept like its view."""
        key = (q, name, d)
        if key not in self._geometries:
            self._geometries[key] = momentum.component_geometry(self._view(q, name), d)
        return self._geometries[key]

    def _primary_inflow(self, name: str, void: np.ndarray):
        """alpha of the primary entering through each box side: its inlet's, else the void (only primary enters)."""
        def alpha_in(a: int, hi: bool):
            given = self.inlets.get(name, {}).get(side_name(a, hi))
            return given.alpha if given is not None else void[sl(a, slice(-1, None) if hi else slice(0, 1))]
        return alpha_in

    def _inflow_alpha(self, name: str):
        """alpha that a secondary phase brings in through each box side (0 at outlets and closed inlets)."""
        def alpha_in(a: int, hi: bool) -> float:
            given = self.inlets.get(name, {}).get(side_name(a, hi))
            return given.alpha if given is not None and self.grid.patch(a, hi).kind == "inlet" else 0.0
        return alpha_in

    def _face_alpha(self, q: int, name: str, alpha: np.ndarray, vel, void: np.ndarray | None) -> list[np.ndarray]:
        """alpha on the faces as the phase's fluxes use it.

        Secondary: upwind. Primary alone (``void`` None): cell average. Primary with secondaries:
        the face void times the donor's share of its void, clipped to [0, 1] (a share outside it
        only occurs in an unconverged iterate).
        """
        g = self.grid
        if q > 0:
            return upwind_face_alpha(g, alpha, vel, self._inflow_alpha(name))
        if void is None:
            faces = [to_faces(alpha, a) for a in range(3)]
        else:
            share = np.clip(alpha / np.where(void > 0, void, 1.0), 0.0, 1.0) * (void > 0)
            faces = [donor_share_faces(void, share, vel[a], a) for a in range(3)]  # inflow: primary only
        for side, given in self.inlets.get(name, {}).items():
            a, hi = "xyz".index(side[0]), side[1] == "+"
            end = sl(a, slice(-1, None) if hi else slice(0, 1))
            faces[a][end] = np.where(g.fluid[end], given.alpha, 0.0)
        return faces

    def _donors(self, state: FlowState, views, q: int) -> list[np.ndarray]:
        """Donor side (True: low) per face of secondary phase ``q``'s force and face particle drag.

        Upstream of the velocity, as its flux; for a phase with face particle drag upstream of the
        push on it (`particle_drag.push_is_lo`), which the particle-drag-dominated velocity follows and
        which, unlike the velocity, does not switch sides with the iterate where a wet cell meets a dry one.
        """
        f = state.fields[q]
        if state.phases[q].name not in self.particle_drag:
            return [donor_is_lo(f.alpha, f.vel_m_s[d], d) for d in range(3)]
        return [push_is_lo(views[q], p_Pa=state.p_Pa, rho_kg_m3=state.phases[q].rho_kg_m3,
                           gravity_m_s2=self.settings.gravity_m_s2, alpha=f.alpha, vel_axis=f.vel_m_s[d], axis=d)
                for d in range(3)]

    @staticmethod
    def _force_alpha(alpha: np.ndarray, donors) -> list[np.ndarray]:
        """alpha of a secondary phase in its pressure and gravity force, per face.

        The donor cell's inside (`_donors`), as its flux (a cell average there lets a disturbance ripple
        upstream with alternating sign), and as its face particle drag (`particle_drag`); at rest, the
        side that holds more of it; the adjacent cell's on the box sides, as the primary's.
        """
        return [donor_faces(alpha, take_lo, d) for d, take_lo in enumerate(donors)]

    def _removal_rate(self, name: str) -> np.ndarray:
        rate = np.zeros(self.grid.shape)
        for out in self.outlets:
            if out.phase == name:
                rate = np.where(out.cells, out.rate_1_s, rate)
        return np.where(self.grid.fluid, rate, 0.0)

    # -- the ideal-gas (variable-density) primary phase -------------------------------------------------

    def _gas_context(self, state: FlowState, view: Grid, coupling: Coupling) -> _GasContext:
        ph, g = state.phases[0], self.grid
        gas = ph.ideal_gas
        sides = {}
        for side in transport.SIDES:
            patch = view.patch(*side)
            if patch.kind == "inlet":
                given = self.inlets.get(ph.name, {}).get(side_name(*side))
                Y = given.Y if given is not None and given.Y is not None else gas.Y
                sides[side] = ("inlet", patch.T_K, Y)
            elif patch.kind == "outlet":
                sides[side] = ("outlet", patch.T_K, None)
        ns = len(gas.thermo.species)
        S = np.zeros((ns,) + g.shape) if coupling.S_species_kg_m3s is None else coupling.S_species_kg_m3s
        return _GasContext(sides, S, S.sum(axis=0))

    def _gas_face_rho(self, state: FlowState, vel) -> list[np.ndarray]:
        """Density on every face, from the upstream cell; what enters through a box side has the inlet's
        state, or at an outlet the patch T and the cell's composition."""
        f, gas = state.fields[0], state.phases[0].ideal_gas
        rho = f.rho_kg_m3
        faces = [donor_faces(rho, donor_is_lo(rho, vel[a], a), a) for a in range(3)]
        for (a, hi), (kind, T_b, Y_b) in self._gas_ctx.sides.items():
            end = transport.side_slice(a, hi)
            inflow = vel[a][end] < 0 if hi else vel[a][end] > 0
            if not np.any(inflow):
                continue
            Y = f.Y[(slice(None),) + end] if Y_b is None else uniform_Y(Y_b, inflow.shape)
            faces[a][end] = np.where(inflow, gas.density_kg_m3(np.full(inflow.shape, T_b), Y), faces[a][end])
        return faces

    def _gas_residual_kg_s(self, state: FlowState, old, F, dt: float) -> np.ndarray:
        """(rho alpha - rho^n alpha^n) V/dt + sum_f F - S V of the gas per cell [kg/s] (zero in masked cells)."""
        g, f, fo = self.grid, state.fields[0], old[0]
        fields = (f.rho_kg_m3, f.alpha, fo.rho_kg_m3, fo.alpha, self._gas_ctx.S_total)
        if (all(type(x) is np.ndarray and x.dtype == np.float64 and x.shape == g.shape for x in fields)
                and all(type(F[a]) is np.ndarray and F[a].dtype == np.float64 and F[a].shape == g.face_shape(a)
                        for a in range(3))):
            return _gas_residual_nb(g.fluid, *fields, F[0], F[1], F[2], float(g.cell_volume_m3), float(dt))
        div = sum(np.diff(F[a], axis=a) for a in range(3))
        r = (f.rho_kg_m3 * f.alpha - fo.rho_kg_m3 * fo.alpha) * g.cell_volume_m3 / dt + div \
            - self._gas_ctx.S_total * g.cell_volume_m3
        return np.where(g.fluid, r, 0.0)

    def _gas_transport(self, state: FlowState, old, couplings, views, removed, dt: float):
        """Species, then enthalpy, of the gas with its stored mass fluxes (`transport`), with secondary phases
        the enthalpies of all phases together; then T(h, Y) and the density p_op M / (R T), under-relaxed by
        ``IdealGas.relax_rho``."""
        g, ph, ctx = self.grid, state.phases[0], self._gas_ctx
        coupling = couplings[0]
        gas, f, fo, V = ph.ideal_gas, state.fields[0], old[0], self.grid.cell_volume_m3
        th = gas.thermo
        fluid = g.fluid
        op = transport.advective_operator(g, mass_old_kg=np.where(fluid, fo.rho_kg_m3 * fo.alpha, 0.0) * V,
                                          mass_flux=f.mass_flux_kg_s,
                                          source_kg_s=np.where(fluid, ctx.S_total, 0.0) * V, dt=dt)
        Y_in = {side: Y_b for side, (kind, _, Y_b) in ctx.sides.items() if kind == "inlet"}
        A = op.matrix(transport.outflow_diag(op, Y_in))
        B = np.stack([transport.rhs(op, fo.Y[i], np.where(fluid, ctx.S_species[i], 0.0) * V,
                                    {side: Y_b[i] for side, Y_b in Y_in.items()}).ravel()
                      for i in range(fo.Y.shape[0])])
        Y = np.maximum(transport.solve_many(A, B).reshape(fo.Y.shape), 0.0)  # >= 0 but for round-off
        _check_finite(state, f"{ph.name} mass fractions", Y, 1.0 + 1e-9)
        T_star = f.T_K
        h_star, cp_star = th.enthalpy_J_kg(T_star, Y), th.cp_J_kgK(T_star, Y)
        h_b, inlet_T = {}, {}
        for side, (kind, T_b, Y_b) in ctx.sides.items():
            end = transport.side_slice(*side)
            if kind == "inlet":
                h_b[side], inlet_T[side] = float(th.enthalpy_J_kg(np.array(float(T_b)), Y_b)), float(T_b)
            else:
                Y_cell = Y[(slice(None),) + end]
                h_b[side] = th.enthalpy_J_kg(np.full(Y_cell.shape[1:], float(T_b)), Y_cell)
        A_h, b_h, terms = energy.assemble_gas_enthalpy(
            g, op, alpha=f.alpha, k_eff=self._gas_conductivity(ph, T_star, Y), h_old=fo.h_J_kg, T_star=T_star,
            h_star=h_star, cp_star=cp_star, coupling=coupling, boundary_h=h_b, inlet_T=inlet_T)
        if len(state.phases) == 1:
            h = solve(A_h, b_h, method=self.settings.energy_method or self.settings.method,
                      what=f"enthalpy of {ph.name}").reshape(g.shape)
        else:
            h = self._gas_with_secondaries(state, old, couplings, views, removed, dt, A_h, b_h, T_star, h_star, cp_star)
        _check_finite(state, f"{ph.name} enthalpy [J/kg]", h, np.inf)
        T = th.temperature_K(h, Y, T_star)
        rho = gas.density_kg_m3(T, Y)
        f.Y, f.h_J_kg, f.T_K = Y, h, T
        f.rho_kg_m3 = rho if gas.relax_rho == 1.0 else gas.relax_rho * rho + (1.0 - gas.relax_rho) * f.rho_kg_m3
        ctx.last = (op, terms, Y_in)

    def _gas_conductivity(self, phase, T_K: np.ndarray, Y: np.ndarray) -> np.ndarray:
        """The gas's conductivity per cell [W/(m K)]: the closure's ``effective_conductivity_W_mK(phase, T_K, Y,
        grid)`` where it has one (taken at the iterate's T and the new Y), else the phase's constant k."""
        law = getattr(self.closure, "effective_conductivity_W_mK", None)
        if law is None:
            return np.full(self.grid.shape, phase.k_W_mK)
        return law(phase, T_K, Y, self.grid)

    def _gas_with_secondaries(self, state, old, couplings, views, removed, dt, A_g, b_g, T_star, h_star, cp_star):
        """Enthalpies of the gas and the secondary phases in one block (heat between phases implicit); sets the
        secondaries' h, returns the gas's. The gas's T is linearised, T* + (h - h*)/c_p*, the others' T_ref + h/c_p,
        so that the exchange H (T_r - T_q) the phases book sums to zero."""
        g, s, V = self.grid, self.settings, self.grid.cell_volume_m3
        N = len(state.phases)
        H = {key: np.where(g.fluid, h, 0.0) * V for key, h in self._heat(state).items()}  # [W/K]
        cp = [cp_star] + [ph.cp_J_kgK for ph in state.phases[1:]]
        offset = [T_star - h_star / cp_star] + [T_REF_K] * (N - 1)  # T = offset + h / cp
        A, b = [A_g], [b_g]
        for q in range(1, N):
            ph, f, fo, c = state.phases[q], state.fields[q], old[q], couplings[q]
            R = ph.rho_kg_m3 * removed[q]
            Aq, bq = energy.assemble_enthalpy(views[q], ph, alpha=f.alpha, alpha_old=fo.alpha, h_old=fo.h_J_kg,
                                              mass_flux=f.mass_flux_kg_s, k_eff=np.full(g.shape, ph.k_W_mK),
                                              coupling=c, dt=dt, removal_kg_s=R if np.any(R) else None,
                                              alpha_floor=s.alpha_floor)
            A.append(Aq)
            b.append(bq)
        for q in range(N):
            mine = [(r, h) for (i, r), h in H.items() if i == q]
            if mine:
                A[q] = A[q].add_diagonal(sum(h for _, h in mine) / cp[q])
                b[q] = b[q] + np.ravel(sum(h * (offset[r] - offset[q]) for r, h in mine) * np.ones(g.shape))
        if H:
            links = {(q, r): -h / cp[r] * np.ones(g.shape) for (q, r), h in H.items()}
            new = coupled.solve_block(A, links, b, method=s.energy_method or s.method, what="coupled enthalpy")
        else:
            new = [solve(Aq, bq, method=s.energy_method or s.method, what=f"enthalpy of {ph.name}")
                   for Aq, bq, ph in zip(A, b, state.phases)]
        for q in range(1, N):
            state.fields[q].h_J_kg = new[q].reshape(g.shape)
            _check_finite(state, f"{state.phases[q].name} enthalpy [J/kg]", state.fields[q].h_J_kg, np.inf)
        h = new[0].reshape(g.shape)
        T_x = [offset[0] + h / cp_star] + [state.temperature_K(q) for q in range(1, N)]
        self._gas_ctx.exchange = (H, T_x)
        return h

    def _gas_book(self, state: FlowState, old, coupling: Coupling, dt: float, report: StepReport):
        """The gas's flows of the step, as its last transport solve booked them, and its defects sum phi_P r dt."""
        g, ph, ctx = self.grid, state.phases[0], self._gas_ctx
        f, V, fluid = state.fields[0], g.cell_volume_m3, g.fluid
        op, terms, Y_in = ctx.last
        r = self._gas_residual_kg_s(state, old, f.mass_flux_kg_s, dt)
        fl = PhaseFlows()
        fl.mass_in_kg = sum(float(np.sum(q)) for q in op.inflow_kg_s.values()) * dt
        fl.mass_out_kg = sum(float(np.sum(q)) for q in op.outflow_kg_s.values()) * dt
        fl.mass_source_kg = float(np.sum(np.where(fluid, ctx.S_total, 0.0))) * V * dt
        fl.mass_defect_kg = float(np.sum(r)) * dt
        e = energy.gas_energy_flows_W(op, terms, f.h_J_kg, coupling, V)
        fl.energy_in_J, fl.energy_out_J, fl.energy_source_J = e["in"] * dt, e["out"] * dt, e["source"] * dt
        fl.energy_defect_J = transport.defect(f.h_J_kg, r, fluid) * dt
        ns = f.Y.shape[0]
        flows = [transport.boundary_flows(op, f.Y[i], {side: Y_b[i] for side, Y_b in Y_in.items()}) for i in range(ns)]
        report.species[ph.name] = SpeciesFlows(
            in_kg=np.array([fi for fi, _ in flows]) * dt, out_kg=np.array([fo for _, fo in flows]) * dt,
            source_kg=np.array([float(np.sum(np.where(fluid, ctx.S_species[i], 0.0))) for i in range(ns)]) * V * dt,
            defect_kg=np.array([transport.defect(f.Y[i], r, fluid) for i in range(ns)]) * dt)
        if ctx.exchange is not None:
            H, T_x = ctx.exchange
            fl.energy_exchange_J = sum(float(np.sum(h * (T_x[r] - T_x[0]))) for (i, r), h in H.items() if i == 0) * dt
        # the T at which the exchange H_pf (T_p - T) was booked: linearised about the last iterate (at
        # convergence T(h, Y) but for the square of the last change)
        report.mean_temperature_K = [terms.T_star + (f.h_J_kg - terms.h_star) / terms.cp_star]
        report.book_phase(ph.name, fl)

    # -- the step ----------------------------------------------------------------------------------------

    def step(self, state: FlowState, couplings: list[Coupling], dt: float) -> StepReport:
        """Advance ``state`` in place by ``dt`` [s] and return the step's report (in halves where it does
        not converge whole: `SolverSettings.max_halvings`)."""
        if dt <= 0:
            raise ConfigError(f"dt = {dt} s; must be > 0")
        self._check(state, couplings)
        time_s, step = state.time_s, state.step
        report = self._advance(state, couplings, dt, self.settings.max_halvings)
        state.time_s, state.step = time_s + dt, step + 1
        return report

    def _advance(self, state: FlowState, couplings: list[Coupling], dt: float, halvings: int) -> StepReport:
        """One step of ``dt``; where it does not converge and ``halvings`` are left, redone from its start
        as two steps of dt/2 (each may halve again). Only the last halving's steps take the robust retry
        (`_iterate` with ``own_primary``) and may end unconverged or stop the run. The report's iterations
        include the abandoned attempts' (``max_outer`` for one that stopped with an error)."""
        if halvings == 0:
            return self._step_once(state, couplings, dt, last_resort=True)
        fields, p_Pa, time_s, step = [f.copy() for f in state.fields], state.p_Pa.copy(), state.time_s, state.step
        try:
            report = self._step_once(state, couplings, dt, last_resort=False)
            if report.converged:
                return report
            spent = report.outer_iterations
        except SolverDivergedError:
            spent = self.settings.max_outer
        for f, fo in zip(state.fields, fields):
            f.reset_to(fo)
        state.p_Pa, state.time_s, state.step = p_Pa, time_s, step
        halves = [self._advance(state, couplings, 0.5 * dt, halvings - 1) for _ in range(2)]
        merged = merged_report(halves)
        merged.outer_iterations += spent
        return merged

    def _step_once(self, state: FlowState, couplings: list[Coupling], dt: float, *, last_resort: bool) -> StepReport:
        """The step itself; with ``last_resort`` False an unconverged step returns at once (to be halved)."""
        g, s = self.grid, self.settings
        N = len(state.phases)
        names = [ph.name for ph in state.phases]
        views = [self._view(q, n) for q, n in enumerate(names)]
        old = [f.copy() for f in state.fields]
        void = np.where(g.fluid, 1.0 - couplings[0].alpha_s, 0.0)
        S_vol = [c.S_mass_kg_m3s / ph.rho_kg_m3 for c, ph in zip(couplings, state.phases)]
        self._gas_ctx = self._gas_context(state, views[0], couplings[0]) if state.phases[0].ideal_gas else None
        rates = [self._removal_rate(n) for n in names]
        sinks = [r > 0 for r in rates]
        state.fields[0].alpha = void - sum(f.alpha for f in state.fields[1:])
        alpha0 = state.fields[0].alpha
        # volume removed per cell [m^3/s], lagged one iteration; first guess: what flows in at the current iterate
        fa = self._flux_alphas(state, void, alpha0)
        removed = [np.where(sk, -r, 0.0) for sk, r in zip(sinks, self._residuals(state, old, fa, S_vol, dt))]

        # viscosity per cell at the phase temperature of the step's start (energy is solved after momentum)
        mus = [self.closure.effective_viscosity_Pa_s(ph, f, g) for ph, f in zip(state.phases, state.fields)]
        p_start, removed_start = state.p_Pa.copy(), [r.copy() for r in removed]
        args = (state, old, couplings, views, mus, void, S_vol, rates, sinks)
        try:
            converged, res, it, alpha0 = self._iterate(*args, removed, dt, own_primary=False)
        except SolverDivergedError:
            if N == 1 or not last_resort:
                raise
            converged, it = False, s.max_outer
        if not converged and not last_resort:
            return StepReport(it, False, res, np.nan)
        if not converged and N > 1:
            # e.g. a cell filling up traps the primary in the plain iterates: redo the step the robust way
            for f, fo in zip(state.fields, old):
                f.reset_to(fo)
            state.fields[0].alpha = void - sum(f.alpha for f in state.fields[1:])
            state.p_Pa, removed = p_start.copy(), [r.copy() for r in removed_start]
            converged, res, more, alpha0 = self._iterate(*args, removed, dt, own_primary=True)
            it += more
        fa = self._flux_alphas(state, void, alpha0)
        residual = self._residuals(state, old, fa, S_vol, dt)
        if not converged and N > 1:
            self._check_limited(state, residual, sinks, self._flow_scale(state, fa, dt))
        removed = [np.where(sk, -r, 0.0) for sk, r in zip(sinks, residual)]
        total = sum(r + rm for r, rm in zip(residual, removed))
        report = StepReport(it, converged, res, float(np.max(np.abs(total))))
        report.particle_force_N = {names[q]: self.particle_reaction_N(state, couplings[q], views, mus, q)
                                   for q in range(N) if names[q] in self.particle_drag}
        if self._gas_ctx is None:
            self._energy(state, old, couplings, views, removed, residual, dt, report)
        else:
            self._gas_book(state, old, couplings[0], dt, report)
            if N > 1:
                H, T_exchange = self._gas_ctx.exchange
                k_eff = [np.full(g.shape, ph.k_W_mK) for ph in state.phases]
                self._book(state, old, couplings, views, removed, residual, dt, report, H, k_eff, T_exchange,
                           range(1, N))
                report.mean_temperature_K += [state.temperature_K(q) for q in range(1, N)]
        state.time_s += dt
        state.step += 1
        return report

    def particle_reaction_N(self, state: FlowState, coupling: Coupling, views, mus, q: int) -> np.ndarray:
        """The face particle drag of phase ``q`` (`particle_drag`) as the force on the particles per cell
        [N], shape (3,) + grid.shape: on each active face K V (u - v_p), the momentum equation's own term
        with the step's final velocities, shared between the two cells by their solid fractions (so all
        of it lands where there are particles). Its sum is what the phase lost to the particles."""
        g, f, ph = self.grid, state.fields[q], state.phases[q]
        donors = self._donors(state, views, q) if q > 0 else [None] * 3
        alpha_s = np.clip(coupling.alpha_s, 0.0, 1.0)
        out = np.zeros((3,) + g.shape)
        for d in range(3):
            K = particle_K_faces(g, self.particle_drag[ph.name], alpha_s=coupling.alpha_s, d_p_m=coupling.d_p_m,
                                 alpha=f.alpha, mu_Pa_s=mus[q],
                                 rho_kg_m3=ph.rho_kg_m3 if f.rho_kg_m3 is None else to_faces(f.rho_kg_m3, d),
                                 vel=f.vel_m_s,
                                 v_p=coupling.v_p_m_s, axis=d, take_lo=donors[d])
            geo = self._geometry(q, ph.name, d)
            F = np.where(geo.fixed, 0.0, K * geo.vol * (f.vel_m_s[d] - to_faces(coupling.v_p_m_s[d], d)))
            lo, hi = sl(d, slice(None, -1)), sl(d, slice(1, None))
            s_lo, s_hi = alpha_s[sl(d, slice(None, -1))], alpha_s[sl(d, slice(1, None))]
            both = s_lo + s_hi
            w_lo = np.where(both > 0, s_lo / np.where(both > 0, both, 1.0), 0.5)
            inner = F[sl(d, slice(1, -1))]
            out[d][lo] += inner * w_lo
            out[d][hi] += inner * (1.0 - w_lo)
            out[d][sl(d, slice(0, 1))] += F[sl(d, slice(0, 1))]
            out[d][sl(d, slice(-1, None))] += F[sl(d, slice(-1, None))]
        return out

    def _iterate(self, state, old, couplings, views, mus, void, S_vol, rates, sinks, removed, dt: float, *,
                 own_primary: bool):
        """The SIMPLE outer iterations of one step; returns (converged, momentum residual, iterations, alpha0).

        ``own_primary``: the primary's faces from its own continuity (`_primary_own`), the interphase drag
        held at the step's start state and no relaxation of the fractions: slower to converge, but it
        carries a cell through filling up (the retry of a step whose plain iterates over-filled a cell).
        """
        g, s = self.grid, self.settings
        N = len(state.phases)
        names = [ph.name for ph in state.phases]
        alpha0 = state.fields[0].alpha
        relax_alpha = 1.0 if own_primary else s.relax_alpha
        K_fixed = self._drag(state) if own_primary else None
        converged, res, cont_rel, it, prev = False, np.inf, np.inf, 0, None
        p_solver = self._sequence(s.pressure_method, True, "pressure correction")
        wet = [np.isfinite(r).astype(float) for r in rates]  # rates: `_removal_rate` of each phase
        alpha_solvers = [self._sequence(s.fraction_method, False, f"volume fraction of {n}") for n in names]
        for it in range(1, s.max_outer + 1):
            res, D = self._momentum(state, old, couplings, views, mus, void, alpha0, dt, K_fixed, wet)
            if it > 1 and res < s.tol and cont_rel < s.tol:
                # the state before this iteration's solve already satisfied momentum: keep it
                for f, fprev in zip(state.fields, prev):
                    f.vel_m_s = fprev
                converged = True
                break
            fa = self._flux_alphas(state, void, alpha0)
            if self._gas_ctx is None:
                imbalance = self._imbalance(state, old, fa, S_vol, removed, dt)
                C = [sum(fa[q][a] * g.face_area_m2(a) * D[q][a] for q in range(N)) for a in range(3)]
            else:  # the gas's mass continuity over its reference density, face fluxes of the upwind density
                rho_ref, rho_f = state.phases[0].rho_kg_m3, self._gas_face_rho(state, state.fields[0].vel_m_s)
                F = [rho_f[a] * fa[0][a] * g.face_area_m2(a) * state.fields[0].vel_m_s[a] for a in range(3)]
                imbalance = self._gas_residual_kg_s(state, old, F, dt) / rho_ref
                C = [rho_f[a] / rho_ref * fa[0][a] * g.face_area_m2(a) * D[0][a] for a in range(3)]
                if N > 1:
                    rest = self._residuals(state, old, fa, S_vol, dt)
                    imbalance = imbalance + sum(rest[q] + removed[q] for q in range(1, N))
                    C = [C[a] + sum(fa[q][a] * g.face_area_m2(a) * D[q][a] for q in range(1, N)) for a in range(3)]
            p_corr = pressure.solve_correction_faces(g, C, imbalance, method=s.method, solver=p_solver)
            for f, Dq in zip(state.fields, D):
                du = pressure.velocity_correction(g, Dq, p_corr)
                f.vel_m_s = [f.vel_m_s[a] + du[a] for a in range(3)]
            state.p_Pa = state.p_Pa + s.relax_p * p_corr
            for q in range(1, N):
                f = state.fields[q]
                solved = solve_volume_fraction(g, alpha_old=old[q].alpha, vel=f.vel_m_s, S_vol_1_s=S_vol[q],
                                               removal_rate_1_s=rates[q], inflow_alpha=self._inflow_alpha(names[q]),
                                               dt=dt, method=s.method, solver=alpha_solvers[q])
                f.alpha = solved if relax_alpha == 1.0 else relax_alpha * solved + (1.0 - relax_alpha) * f.alpha
            if N > 1:
                state.fields[0].alpha = void - sum(f.alpha for f in state.fields[1:])
                if own_primary:
                    alpha0 = self._primary_own(state, old, void, S_vol[0], dt, alpha_solvers[0])
                else:
                    self._check_void(state, void)  # an over-filled iterate: leave it to the robust iteration
                    alpha0 = state.fields[0].alpha
            fa = self._flux_alphas(state, void, alpha0)
            residual = self._residuals(state, old, fa, S_vol, dt)
            for q in range(1, N):
                removed[q] = np.where(sinks[q], -residual[q], 0.0)
            cont_rel = self._continuity_defect(residual, sinks)[0] / self._flow_scale(state, fa, dt)
            if not all(_all_within(v, s.max_speed_m_s) or np.all(np.abs(v) <= s.max_speed_m_s)
                       for f in state.fields for v in f.vel_m_s):
                self._check_void(state, void)  # the likely cause, named before the symptom
            for ph, f, fq in zip(state.phases, state.fields, fa):
                rho_f = [ph.rho_kg_m3] * 3 if ph.ideal_gas is None else self._gas_face_rho(state, f.vel_m_s)
                f.mass_flux_kg_s = [rho_f[a] * fq[a] * g.face_area_m2(a) * f.vel_m_s[a] for a in range(3)]
                for a in range(3):
                    _check_finite(state, f"{ph.name} velocity {'xyz'[a]} [m/s]", f.vel_m_s[a], s.max_speed_m_s)
            if self._gas_ctx is not None:  # species, enthalpy and density with these fluxes; their continuity
                self._gas_transport(state, old, couplings, views, removed, dt)
                residual = self._residuals(state, old, fa, S_vol, dt)
                cont_rel = self._continuity_defect(residual, sinks)[0] / self._flow_scale(state, fa, dt)
            _check_finite(state, "pressure [Pa]", state.p_Pa, np.inf)
            prev = [[v.copy() for v in f.vel_m_s] for f in state.fields]
        self._check_void(state, void)
        return converged, res, it, alpha0

    @staticmethod
    def _sequence(method: str, symmetric: bool, what: str) -> sequence_solve.SequenceSolver | None:
        """A solver of one equation's systems over a step's outer iterations; None for 'direct' (each
        system then goes to `linsolve.solve` with the settings' ``method``, as it always did)."""
        return None if method == "direct" else sequence_solve.SequenceSolver(method, symmetric=symmetric, what=what)

    def _primary_own(self, state, old, void, S_vol_1_s, dt: float,
                     solver: sequence_solve.SequenceSolver | None = None) -> np.ndarray:
        """The primary's alpha from its own continuity (>= 0) with the current velocities, for its faces.

        Used when a step's iterates over-fill a cell: the rest of the void is then <= 0 there, which
        traps the primary in the cell and makes the iterates oscillate; its own continuity keeps it
        leaving. At convergence the two agree (the continuity residual measures their difference).
        """
        density = None
        if self._gas_ctx is not None:  # an ideal gas: its mass continuity, densities over the reference density
            f, rho_ref = state.fields[0], state.phases[0].rho_kg_m3
            density = (f.rho_kg_m3 / rho_ref, old[0].rho_kg_m3 / rho_ref,
                       [r / rho_ref for r in self._gas_face_rho(state, f.vel_m_s)])
            S_vol_1_s = self._gas_ctx.S_total / rho_ref
        return solve_volume_fraction(self.grid, alpha_old=old[0].alpha, vel=state.fields[0].vel_m_s,
                                     S_vol_1_s=S_vol_1_s, removal_rate_1_s=np.zeros(self.grid.shape),
                                     inflow_alpha=self._primary_inflow(state.phases[0].name, void), dt=dt,
                                     method=self.settings.method, void=void, density=density, solver=solver)

    def _flux_alphas(self, state: FlowState, void: np.ndarray, alpha0: np.ndarray) -> list[list[np.ndarray]]:
        """Face fractions of every phase's flux; the primary's from ``alpha0`` (its own continuity's solution)."""
        shared = void if len(state.phases) > 1 else None
        return [self._face_alpha(q, ph.name, alpha0 if q == 0 else f.alpha, f.vel_m_s, shared)
                for q, (ph, f) in enumerate(zip(state.phases, state.fields))]

    def _residuals(self, state, old, fa, S_vol, dt) -> list[np.ndarray]:
        """Each phase's continuity residual [m^3/s]; an ideal gas's: of its mass with its stored fluxes, over its
        reference density."""
        out = [continuity_residual_m3_s(self.grid, alpha=f.alpha, alpha_old=fo.alpha, face_alpha=fq,
                                        vel=f.vel_m_s, S_vol_1_s=sv, dt=dt)
               if ph.ideal_gas is None else
               self._gas_residual_kg_s(state, old, f.mass_flux_kg_s, dt) / ph.rho_kg_m3
               for ph, f, fo, fq, sv in zip(state.phases, state.fields, old, fa, S_vol)]
        return out

    def _imbalance(self, state, old, fa, S_vol, removed, dt) -> np.ndarray:
        """Summed volumetric continuity residual of all phases [m^3/s], the removal counted as outflow."""
        return sum(r + rm for r, rm in zip(self._residuals(state, old, fa, S_vol, dt), removed))

    def _flow_scale(self, state, fa, dt) -> float:
        """V/dt plus the largest summed |alpha_face u| A of all phases on any face [m^3/s]."""
        g = self.grid
        Q = max(self._largest_summed_flux(fa, state.fields, a) * g.face_area_m2(a) for a in range(3))
        return g.cell_volume_m3 / dt + Q

    @staticmethod
    def _largest_summed_flux(fa, fields, a: int) -> float:
        """max over the faces normal to ``a`` of sum over phases |alpha_face u| [m/s] (NaN where any is NaN)."""
        parts = [(fq[a], f.vel_m_s[a]) for fq, f in zip(fa, fields)]
        if all(type(x) is np.ndarray and x.dtype == np.float64 and x.shape == parts[0][0].shape
               for pair in parts for x in pair):
            return float(_largest_summed_product_nb(tuple(np.ascontiguousarray(x).reshape(-1) for x, _ in parts),
                                                    tuple(np.ascontiguousarray(u).reshape(-1) for _, u in parts)))
        return float(np.max(sum(np.abs(x * u) for x, u in parts)))

    def _continuity_defect(self, residual, sinks) -> tuple[float, int, tuple]:
        """Largest |continuity residual| of any phase [m^3/s] (outside a phase's `LiquidOutlet` cells), the phase
        and the cell."""
        worst = (0.0, 0, (0, 0, 0))
        for q, r in enumerate(residual):
            r = np.where(sinks[q], 0.0, np.abs(r)) if q > 0 else np.abs(r)
            i = int(np.argmax(r))
            if r.flat[i] > worst[0]:
                worst = (float(r.flat[i]), q, tuple(int(k) for k in np.unravel_index(i, r.shape)))
        return worst

    def _check_limited(self, state: FlowState, residual, sinks, scale: float):
        """An unconverged step whose secondary phase the void still limits has lost that phase's mass: stop."""
        value, q, cell = self._continuity_defect(residual, sinks)
        if q > 0 and value > self.settings.tol * scale:
            raise SolverDivergedError(
                f"step {state.step + 1} (t = {state.time_s:g} s): {state.phases[q].name!r} fills the void at cell "
                f"{cell} and the step did not converge in {self.settings.max_outer} outer iterations: "
                f"{value:g} m^3/s of it did not fit (continuity defect, relative {value / scale:g} > tol "
                f"{self.settings.tol:g})")

    def _check_void(self, state: FlowState, void: np.ndarray):
        alpha0 = state.fields[0].alpha
        bad = self.grid.fluid & (alpha0 < -self.settings.alpha_floor)
        if np.any(bad):
            cell = tuple(int(i) for i in np.unravel_index(np.flatnonzero(bad)[0], alpha0.shape))
            raise SolverDivergedError(
                f"step {state.step + 1} (t = {state.time_s:g} s): the secondary phases fill more than the void at "
                f"cell {cell}: void 1 - alpha_s = {void[cell]:g}, their sum = {void[cell] - alpha0[cell]:g} "
                f"(primary {state.phases[0].name!r} alpha = {alpha0[cell]:g} < 0)")

    def _pair_fields(self, state: FlowState, closure: str, what: str, symbol: str, unit: str):
        """The per-cell coefficient of every ordered pair of coupled phases from the pairs' `closure`
        ('momentum_K' or 'heat_H'), checked for shape, finiteness and sign."""
        out = {}
        for p in self.pairs:
            fn = getattr(p, closure)
            if fn is None:
                continue
            v = np.asarray(fn(state), float)
            if v.shape != self.grid.shape:
                raise ConfigError(f"{what} between phases {p.i} and {p.j}: {symbol} has shape {v.shape}; "
                                  f"need one value per cell {self.grid.shape}")
            if np.any(~np.isfinite(v)) or np.any(v < 0):
                raise SolverDivergedError(f"{what} between phases {p.i} and {p.j}: {symbol} must be finite and "
                                          f">= 0; min {np.min(v):g}, max {np.max(v):g} {unit}")
            for key in ((p.i, p.j), (p.j, p.i)):
                out[key] = out.get(key, 0.0) + v
        return out

    def _drag(self, state: FlowState) -> dict[tuple[int, int], np.ndarray]:
        """K_qr per cell for every ordered pair of coupled phases."""
        return self._pair_fields(state, "momentum_K", "drag", "K", "kg/(m^3 s)")

    def _momentum(self, state, old, couplings, views, mus, void, alpha0, dt, K_fixed=None, wet=None):
        """Predict every phase's face velocities; return the relative residual and the correction coefficients.
        ``wet``: per phase, 1.0 where no `LiquidOutlet` empties the cell, else 0.0 (from the outlets if None)."""
        g, s = self.grid, self.settings
        N = len(state.phases)
        K_cells = self._drag(state) if K_fixed is None else K_fixed
        # a cell that a LiquidOutlet empties holds none of its phase: the drag on a face beside it is the other side's
        if wet is None:
            wet = [np.isfinite(self._removal_rate(ph.name)).astype(float) for ph in state.phases]
        donors = [None] + [self._donors(state, views, q) for q in range(1, N)]
        force_alpha = [None] + [self._force_alpha(state.fields[q].alpha, donors[q]) for q in range(1, N)]
        if N > 1:  # the primary's force on its flux fraction (with no secondary phase there: the face void)
            force_alpha[0] = self._face_alpha(0, state.phases[0].name, alpha0, state.fields[0].vel_m_s, void)
        r2, b2 = np.zeros(N), np.zeros(N)
        D = [[None] * 3 for _ in range(N)]
        controls = momentum.StepControls(dt, s.relax_u, s.gravity_m_s2, s.algorithm == "simplec", s.alpha_floor)
        for d in range(3):
            geos = [self._geometry(q, ph.name, d) for q, ph in enumerate(state.phases)]
            if all(geo.fixed.all() for geo in geos):  # e.g. the cross components of a 1D column: no system
                for q, f in enumerate(state.fields):  # what its assembly gives on fixed faces: u = value, d = 0
                    f.vel_m_s[d] = geos[q].value.copy()
                    D[q][d] = np.zeros(g.face_shape(d))
                continue
            vol = self._face_volume_m3(d)
            K_faces = {(q, r): to_faces_weighted(k, d, wet[q] * wet[r]) * vol for (q, r), k in K_cells.items()}
            systems = []
            for q, (ph, f, fo, c) in enumerate(zip(state.phases, state.fields, old, couplings)):
                extra = sum(K for (i, _), K in K_faces.items() if i == q) if K_faces else None
                K_p = None
                rho, rho_old = ph.rho_kg_m3, None
                if ph.ideal_gas is not None:
                    rho, rho_old = to_faces(f.rho_kg_m3, d), to_faces(fo.rho_kg_m3, d)
                if ph.name in self.particle_drag:
                    K_p = particle_K_faces(g, self.particle_drag[ph.name], alpha_s=c.alpha_s, d_p_m=c.d_p_m,
                                           alpha=f.alpha, mu_Pa_s=mus[q], rho_kg_m3=rho,
                                           vel=f.vel_m_s, v_p=c.v_p_m_s, axis=d,
                                           take_lo=None if q == 0 else donors[q][d])
                fields = momentum.PhaseFields(rho, f.alpha, fo.alpha, mus[q], f.mass_flux_kg_s, fo.vel_m_s[d],
                                              f.vel_m_s[d], rho_old)
                faces = momentum.FaceTerms(extra, wet[q] if q > 0 else None, force_alpha[q][d] if N > 1 else None,
                                           K_p)
                systems.append(momentum.assemble_component(views[q], d, fields, state.p_Pa, c, controls, faces,
                                                           self._geometry(q, ph.name, d)))
            A = [sy.A for sy in systems]
            b = [sy.b for sy in systems]
            x = [f.vel_m_s[d].ravel() for f in state.fields]
            if all(sy.fixed.all() for sy in systems):  # e.g. the cross components of a 1D column
                for q, f in enumerate(state.fields):
                    f.vel_m_s[d] = b[q].reshape(g.face_shape(d))
                    D[q][d] = systems[q].d_coef
                continue
            links = {(q, r): -K * ~systems[q].fixed for (q, r), K in K_faces.items()}
            for q, rq in enumerate(coupled.block_residuals(A, links, b, x)):
                r2[q] += float(np.sum(rq ** 2))
                b2[q] += float(np.sum((np.abs(b[q]) + systems[q].weight) ** 2))
            if links:
                new = coupled.solve_block(A, links, b, method=s.momentum_method or s.method,
                                          what=f"coupled momentum {'xyz'[d]}")
                Dd = coupled.correction_coefficients([sy.denom for sy in systems], [sy.fixed for sy in systems],
                                                     [sy.d_coef * sy.denom for sy in systems],
                                                     {key: -v for key, v in links.items()})
            else:
                new = [solve(sy.A, sy.b, method=s.momentum_method or s.method, what=f"{ph.name} momentum {'xyz'[d]}")
                       for sy, ph in zip(systems, state.phases)]
                Dd = [sy.d_coef for sy in systems]
            for q, f in enumerate(state.fields):
                f.vel_m_s[d] = new[q].reshape(g.face_shape(d))
                D[q][d] = Dd[q]
        b2 = np.maximum(b2, max(1e-20 * float(np.max(b2)), 1e-300))
        return float(np.max(np.sqrt(r2 / b2))), D

    def _heat(self, state: FlowState) -> dict[tuple[int, int], np.ndarray]:
        """H_qr per cell for every ordered pair of phases exchanging heat."""
        return self._pair_fields(state, "heat_H", "heat", "H", "W/(m^3 K)")

    def _energy(self, state: FlowState, old, couplings, views, removed, residual, dt: float, report: StepReport):
        g, s, V = self.grid, self.settings, self.grid.cell_volume_m3
        H = {key: np.where(g.fluid, h, 0.0) * V for key, h in self._heat(state).items()}  # [W/K]
        k_eff = [np.full(g.shape, ph.k_W_mK) for ph in state.phases]
        A, b = [], []
        for q, (ph, f, fo, c) in enumerate(zip(state.phases, state.fields, old, couplings)):
            R = ph.rho_kg_m3 * removed[q]
            Aq, bq = energy.assemble_enthalpy(views[q], ph, alpha=f.alpha, alpha_old=fo.alpha, h_old=fo.h_J_kg,
                                              mass_flux=f.mass_flux_kg_s, k_eff=k_eff[q], coupling=c, dt=dt,
                                              removal_kg_s=R if np.any(R) else None, alpha_floor=s.alpha_floor)
            own = sum((h for (i, _), h in H.items() if i == q), np.zeros(g.shape)) / ph.cp_J_kgK
            A.append(Aq.add_diagonal(own) if H else Aq)
            b.append(bq)
        if H:
            links = {(q, r): -h / state.phases[r].cp_J_kgK for (q, r), h in H.items()}
            new = coupled.solve_block(A, links, b, method=s.energy_method or s.method, what="coupled enthalpy")
        else:
            new = [solve(Aq, bq, method=s.energy_method or s.method, what=f"enthalpy of {ph.name}")
                   for Aq, bq, ph in zip(A, b, state.phases)]
        for ph, f, hq in zip(state.phases, state.fields, new):
            f.h_J_kg = hq.reshape(g.shape)
            _check_finite(state, f"{ph.name} enthalpy [J/kg]", f.h_J_kg, np.inf)
        T = [state.temperature_K(q) for q in range(len(state.phases))]
        report.mean_temperature_K = T
        self._book(state, old, couplings, views, removed, residual, dt, report, H, k_eff, T, range(len(state.phases)))

    def _book(self, state, old, couplings, views, removed, residual, dt: float, report: StepReport, H, k_eff, T,
              phases):
        """The flows of the phases ``phases`` (constant density) with their solved enthalpies, into ``report``;
        ``H`` the exchange [W/K] between phases and ``T`` every phase's temperature as the exchange took it."""
        g, s, V = self.grid, self.settings, self.grid.cell_volume_m3
        for q, (ph, f, fo, c) in enumerate(zip(state.phases, state.fields, old, couplings)):
            if q not in phases:
                continue
            fl = PhaseFlows()
            m_in, m_out = energy.boundary_mass_flow_kg_s(views[q], f.mass_flux_kg_s)
            e_in, e_out = energy.boundary_energy_flow_W(views[q], ph, alpha=f.alpha, h=f.h_J_kg,
                                                        mass_flux=f.mass_flux_kg_s, k_eff=k_eff[q])
            R = ph.rho_kg_m3 * removed[q]
            fl.mass_removed_kg = float(np.sum(R)) * dt
            fl.energy_removed_J = float(np.sum(R * f.h_J_kg)) * dt
            fl.mass_in_kg, fl.energy_in_J = m_in * dt, e_in * dt
            fl.mass_out_kg = m_out * dt + fl.mass_removed_kg
            fl.energy_out_J = e_out * dt + fl.energy_removed_J
            fl.mass_source_kg = float(np.sum(np.where(g.fluid, c.S_mass_kg_m3s, 0.0))) * V * dt
            heat = (c.S_heat_W_m3 + c.Q_pf_W_m3 + c.H_pf_W_m3K * (c.T_p_K - T[q])) * V
            fl.energy_source_J = float(np.sum(np.where(g.fluid, heat, 0.0))) * dt
            fl.energy_exchange_J = sum(float(np.sum(h * (T[r] - T[q]))) for (i, r), h in H.items() if i == q) * dt
            fl.mass_defect_kg = ph.rho_kg_m3 * float(np.sum(residual[q] + removed[q])) * dt
            fl.energy_defect_J = energy.floor_energy_J(g, ph, alpha=f.alpha, h=f.h_J_kg, h_old=fo.h_J_kg,
                                                       alpha_floor=s.alpha_floor)
            report.book_phase(ph.name, fl)


_SUMMED = tuple(f.name for f in dataclasses.fields(StepReport) if f.default == 0.0)
"""The step's flows (its float fields that start at 0), which sub-steps add up."""


def merged_report(parts: list[StepReport]) -> StepReport:
    """The report of consecutive equal sub-steps as one step: flows and iterations summed, residuals their
    largest, converged if all did, the particle forces and exchange temperatures their time means."""
    out = StepReport(sum(r.outer_iterations for r in parts), all(r.converged for r in parts),
                     max(r.momentum_residual for r in parts), max(r.continuity_residual_m3_s for r in parts),
                     sub_steps=sum(r.sub_steps for r in parts))
    for key in _SUMMED:
        setattr(out, key, sum(getattr(r, key) for r in parts))
    for name in parts[0].phases:
        out.phases[name] = PhaseFlows(**{k: sum(getattr(r.phases[name], k) for r in parts)
                                         for k in PhaseFlows.__dataclass_fields__})
    for name in parts[0].species:
        out.species[name] = SpeciesFlows(**{k: sum(getattr(r.species[name], k) for r in parts)
                                            for k in SpeciesFlows.__dataclass_fields__})
    w = 1.0 / len(parts)
    out.particle_force_N = {name: w * sum(r.particle_force_N[name] for r in parts) for name in parts[0].particle_force_N}
    out.mean_temperature_K = [w * sum(r.mean_temperature_K[q] for r in parts)
                              for q in range(len(parts[0].mean_temperature_K))]
    return out


def phase_inventory(grid: Grid, state: FlowState, phase: int) -> tuple[float, float]:
    """Mass [kg] and enthalpy [J] (relative to T_ref) of one fluid phase in the domain."""
    ph, f = state.phases[phase], state.fields[phase]
    rho = ph.rho_kg_m3 if f.rho_kg_m3 is None else f.rho_kg_m3
    rho_a = np.where(grid.fluid, rho * f.alpha, 0.0) * grid.cell_volume_m3
    return float(rho_a.sum()), float((rho_a * f.h_J_kg).sum())


def fluid_inventory(grid: Grid, state: FlowState) -> tuple[float, float]:
    """Mass [kg] and enthalpy [J] (relative to T_ref) of all fluid phases in the domain."""
    m = e = 0.0
    for q in range(len(state.phases)):
        mq, eq = phase_inventory(grid, state, q)
        m, e = m + mq, e + eq
    return m, e


def species_inventory_kg(grid: Grid, state: FlowState, phase: int = 0) -> np.ndarray:
    """Mass of each species [kg] of an ideal-gas phase in the domain, shape (n_species,)."""
    f = state.fields[phase]
    m = np.where(grid.fluid, f.rho_kg_m3 * f.alpha, 0.0) * grid.cell_volume_m3
    return np.sum(f.Y * m, axis=(1, 2, 3))
