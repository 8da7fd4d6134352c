"""Homogeneous chemistry in the fluid solver's ideal gas, by operator splitting around the fluid step.

`ReactingGasStep.step` advances a `FlowState` whose primary phase is an
ideal gas (`FluidPhase.ideal_gas`) by dt: Strang (chemistry dt/2, the
fluid step over dt, chemistry dt/2) or Lie (fluid step, then chemistry dt;
`split`). Chemistry (`react_cells`) treats every fluid cell as closed,
adiabatic and at the operating pressure: its mass, its absolute enthalpy h
(so the gas's ``h_J_kg`` field is unchanged) and every element's mass are
kept; Y changes along the reactions and T follows from (h, Y) through the
phase's own thermo. The ``rho_kg_m3`` field, which the solver reads as the
cell's start-of-step mass per volume, is left as it is, so the cell's mass
is unchanged; the expansion the chemistry causes (rho_EOS(T, Y) below it)
is what the next fluid step's continuity pushes out of the cell.

The fluid step is backward Euler, so the splitting is first order in dt
whichever is chosen (Strang's second order needs second-order sub-steps).
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from cdmelt.toolkit.errors import ConfigError, ModelRangeError, SolverDivergedError
from cdmelt.toolkit.gas_kinetics import STATUS_MESSAGES, STATUS_OK, ChemistrySettings, react_cells
from cdmelt.toolkit.gas_thermo import checked_mass_fractions, checked_temperature

from ..fluids.solver import FluidSolver, StepReport, merged_report
from ..fluids.state import Coupling, FlowState
from .split import SPLITTINGS, split_step


@dataclass
class ChemistryReport:
    """What the chemistry sub-steps of one reacting step did, summed over them.

    ``production_kg``: mass of each species made (> 0) or consumed (< 0) [kg], shape (n_species,) in
    `toolkit.gasmix.SPECIES` order; it sums to 0 and conserves every element to round-off.
    ``substeps``: integrator sub-steps over all cells and calls; ``largest_dT_K``: the largest change of a
    cell's T in one chemistry call [K].
    """

    production_kg: np.ndarray
    substeps: int = 0
    largest_dT_K: float = 0.0


@dataclass
class ReactingStepReport:
    """One reacting step: the fluid step's report (`StepReport`, its species flows included) and the chemistry's.

    Per species the stored change over the step is ``fluid.species[name]`` in - out + source + defect plus
    ``chemistry.production_kg``.
    """

    fluid: StepReport
    chemistry: ChemistryReport
    splitting: str = "strang"
    extra: dict = field(default_factory=dict)


class ReactingGasStep:
    """A `FluidSolver` step with the gas's homogeneous chemistry split around it.

    Parameters
    ----------
    solver : FluidSolver
        The fluid solver of the grid; phase 0 of the states it steps must be an ideal gas.
    splitting : 'strang' (default) or 'lie' (`split.SPLITTINGS`).
    chemistry : `toolkit.gas_kinetics.ChemistrySettings`, optional
        Tolerances of the per-cell integrator.
    n_threads : int
        Threads sharing the cells in `react_cells` (the result does not depend on it; 1 by default, so that the
        step leaves the other cores to the fluid solver).
    remember_substep : bool
        True (default): each cell's integration starts from the sub-step its last call proposed (fewer
        sub-steps); the result then depends on that history within the integrator's tolerance (a steady
        flow can settle into a cycle of period 2 at ~1e-9 in Y). False: every call starts from
        ``chemistry.first_substep_s``, so the chemistry is a function of the state alone.

    Example::

        stepper = ReactingGasStep(FluidSolver(grid, settings, inlets=inlets))
        report = stepper.step(state, [Coupling.none(grid)], 1e-4)
    """

    def __init__(self, solver: FluidSolver, splitting: str = "strang", chemistry: ChemistrySettings | None = None,
                 n_threads: int = 1, remember_substep: bool = True):
        if splitting not in SPLITTINGS:
            raise ConfigError(f"reacting splitting = {splitting!r}; allowed: {SPLITTINGS}")
        if int(n_threads) < 1:
            raise ConfigError(f"reacting n_threads = {n_threads}; must be >= 1")
        self.solver = solver
        self.splitting = splitting
        self.chemistry = ChemistrySettings() if chemistry is None else chemistry
        self.n_threads = int(n_threads)
        self.remember_substep = bool(remember_substep)
        self._first_substep_s: np.ndarray | None = None

    def step(self, state: FlowState, couplings: list[Coupling], dt: float) -> ReactingStepReport:
        """Advance ``state`` in place by ``dt`` [s]; SolverDivergedError naming the cell where chemistry fails."""
        if not (np.isfinite(dt) and dt > 0):
            raise ConfigError(f"dt = {dt} s; must be finite and > 0")
        gas = state.phases[0].ideal_gas
        if gas is None:
            raise ConfigError(f"reacting step: phase 0 {state.phases[0].name!r} is not an ideal gas "
                              f"(FluidPhase.ideal_gas); chemistry needs its species")
        fluid_reports: list[StepReport] = []
        chem = ChemistryReport(np.zeros(state.fields[0].Y.shape[0]))

        def transport(s: FlowState, h: float) -> FlowState:
            fluid_reports.append(self.solver.step(s, couplings, h))
            return s

        def chemistry(s: FlowState, h: float) -> FlowState:
            self.react(s, h, chem)
            return s

        split_step(self.splitting, state, dt, transport, chemistry)
        fluid = fluid_reports[0] if len(fluid_reports) == 1 else merged_report(fluid_reports)
        return ReactingStepReport(fluid, chem, self.splitting)

    def react(self, state: FlowState, dt: float, report: ChemistryReport | None = None) -> ChemistryReport:
        """Chemistry alone over ``dt`` [s] on every fluid cell of the gas at p_op (h and cell mass kept), in place."""
        g = self.solver.grid
        ph, f = state.phases[0], state.fields[0]
        gas = ph.ideal_gas
        report = ChemistryReport(np.zeros(f.Y.shape[0])) if report is None else report
        cells = np.flatnonzero(g.fluid.ravel())
        if cells.size == 0:
            return report
        ns = f.Y.shape[0]
        Y0 = np.ascontiguousarray(f.Y.reshape(ns, -1)[:, cells].T)
        T0 = f.T_K.ravel()[cells]
        if (not self.remember_substep or self._first_substep_s is None
                or self._first_substep_s.shape != (g.fluid.size,)):
            self._first_substep_s = np.full(g.fluid.size, self.chemistry.first_substep_s)
        try:
            res = react_cells(Y0, T0, gas.p_op_Pa, dt, self.chemistry, self._first_substep_s[cells],
                              raise_on_failure=False, n_threads=self.n_threads)
        except (ConfigError, ModelRangeError) as err:
            raise SolverDivergedError(f"step {state.step + 1} (t = {state.time_s:g} s): chemistry of "
                                      f"{ph.name} {self._refused(Y0, T0, cells, err)}") from None
        failed = np.flatnonzero(res.status != STATUS_OK)
        if failed.size:
            i = int(failed[0])
            raise SolverDivergedError(
                f"step {state.step + 1} (t = {state.time_s:g} s): chemistry of {ph.name} failed at cell "
                f"{self._cell(cells[i])}: {STATUS_MESSAGES[res.status[i]]} (T = {T0[i]:.6g} K, dt = {dt:g} s)")
        self._first_substep_s[cells] = res.last_substep_s
        Y_new = np.array(f.Y, copy=True)
        Y_new.reshape(ns, -1)[:, cells] = res.Y.T
        T_guess = np.array(f.T_K, copy=True)
        T_guess.ravel()[cells] = res.T_K
        try:
            T_new = gas.thermo.temperature_K(f.h_J_kg, Y_new, T_guess)
        except ModelRangeError as err:
            raise SolverDivergedError(f"step {state.step + 1} (t = {state.time_s:g} s): temperature of {ph.name} "
                                      f"after chemistry: {err}") from None
        bad = ~np.isfinite(T_new) | ~np.all(np.isfinite(Y_new), axis=0)
        if np.any(bad & g.fluid):
            raise SolverDivergedError(f"step {state.step + 1}: chemistry of {ph.name} left a non-finite state at cell "
                                      f"{tuple(int(c) for c in np.argwhere(bad & g.fluid)[0])}")
        T_new = np.where(g.fluid, T_new, f.T_K)
        m = np.where(g.fluid, f.rho_kg_m3 * f.alpha, 0.0) * g.cell_volume_m3
        report.production_kg += np.sum((Y_new - f.Y) * m, axis=(1, 2, 3))
        report.substeps += int(np.sum(res.substeps))
        report.largest_dT_K = max(report.largest_dT_K, float(np.max(np.abs(T_new - f.T_K))))
        f.Y, f.T_K = Y_new, T_new
        return report

    def _refused(self, Y0: np.ndarray, T0: np.ndarray, cells: np.ndarray, err: Exception) -> str:
        """Why `react_cells` refused the start state, naming the first refused cell by its grid index
        (react_cells counts only the fluid cells it was given)."""
        for i in range(cells.size):
            try:
                checked_mass_fractions(Y0[i], "Y")
                checked_temperature(T0[i], "T_K")
            except (ConfigError, ModelRangeError) as cell_err:
                return f"cannot start at cell {self._cell(cells[i])}: {cell_err}"
        return f"refused its input: {err}"

    def _cell(self, flat: int) -> tuple:
        return tuple(int(i) for i in np.unravel_index(int(flat), self.solver.grid.shape))


def eos_density_kg_m3(state: FlowState) -> np.ndarray:
    """p_op M(Y) / (R T) of the gas's current (T, Y) per cell [kg/m^3] (after a chemistry sub-step it differs
    from the ``rho_kg_m3`` field, the cell's mass per volume, by the expansion the next fluid step pushes out)."""
    f = state.fields[0]
    return state.phases[0].ideal_gas.density_kg_m3(f.T_K, f.Y)
