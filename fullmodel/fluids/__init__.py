"""Eulerian fluid phases on the staggered grid (docs/design.md).

- `state`: phase properties, per-phase fields, the coupling fields the DEM fills, per-phase inlets and
  liquid outlets.
- `viscosity`: viscosity laws mu(T) of a phase (`PHASE_VISCOSITY`) and the effective-viscosity closure
  (laminar; a turbulence model plugs in here).
- `momentum`: implicit momentum assembly with implicit drag.
- `pressure`: phase-coupled (volumetric) pressure correction.
- `volume_fraction`: a phase's alpha from its own continuity (implicit, upwind, bounded), donor-cell face values.
- `particle_drag`: the particle–phase drag evaluated on the faces from the donor cell (a front entering a dry bed).
- `interphase`: pairs of fluid phases and the gas–liquid drag and heat closures (thesis §3.4.2, §3.5).
- `coupled`: the implicit coupling of the phases (block solves, partial-elimination correction).
- `energy`: implicit, conservative enthalpy equation with sources.
- `gas`: the ideal-gas (variable-density, low-Mach) phase's settings and mixture thermo.
- `transport`: continuity-consistent implicit upwind transport of a scalar of a variable-density phase.
- `linsolve`: stencil matrices of the grid and their solves (banded LU, SuperLU, BiCGSTAB).
- `solver`: the time step (SIMPLE outer loop) and the ledger flows.
"""
from .interphase import PhasePair, gas_liquid_drag, gas_liquid_heat
from .state import Coupling, FluidPhase, LiquidOutlet, PhaseFields, PhaseInlet, FlowState
from .gas import IdealGas
from .solver import FluidSolver, PhaseFlows, SolverSettings, SpeciesFlows, StepReport

__all__ = ["Coupling", "FluidPhase", "IdealGas", "LiquidOutlet", "PhaseFields", "PhaseInlet", "FlowState", "FluidSolver",
           "PhaseFlows", "PhasePair", "SolverSettings", "SpeciesFlows", "StepReport", "gas_liquid_drag", "gas_liquid_heat"]
