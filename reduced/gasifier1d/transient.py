"""Time stepping of the 1D shaft: feed a layer, place the column, liquid, gas march with the cell solves.

One step of length dt (:meth:`Shaft.step`): feed a layer (:mod:`.column`), spread the layers over the
cells, step the liquid hold-up (:mod:`.liquid`) and the bed conduction (:mod:`.conduction`), march the
gas up the cells with each cell solved with its cohorts (:mod:`.cell`), merge the pieces, book the
ledger (:mod:`.ledger`). The gas is quasi-steady and holds no inventory. ``freeboard=False`` solves the
gas only up to ``FREEBOARD_MARGIN`` cells above the bed and books nothing. Details:
``docs/notes/gasifier1d.md`` (section ``transient``).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from cdmelt.toolkit import melting
from cdmelt.toolkit import particle_laws as pl
from cdmelt.toolkit.particle_laws import N_MASSES, STATE_T_K
from cdmelt.toolkit.errors import ConfigError, SolverDivergedError
from cdmelt.reduced.gasifier1d import gas as gasmod
from cdmelt.reduced.gasifier1d.gas import N_PROPS, N_SPECIES, PROP_MU, PROP_RHO, PROP_U
from cdmelt.reduced.gasifier1d.cell import CellSolver
from cdmelt.reduced.gasifier1d.column import CLASSES, Column, feed_states
from cdmelt.reduced.gasifier1d.conduction import bed_conduction, face_conductances_W_K
from cdmelt.reduced.gasifier1d.grid import build_grid, height_of_bulk_volume_m
from cdmelt.reduced.gasifier1d.ledger import Ledger
from cdmelt.reduced.gasifier1d.liquid import Holdup, Percolation

REMOVAL_FIELDS = ("t_s", "class", "T_K", "age_s", "z_m", "count")
"""Entries of each tuple of :attr:`Shaft.removals` (time, class index, temperature, age, height, count)."""

FREEBOARD_MARGIN = 2
"""Cells above the highest one holding solids that a step without the freeboard still solves (the bed surface
rises far less than a cell a step, so the cell it rises into was solved in the step before: its mole fractions,
which its new cohorts take, are current)."""


class GasState(NamedTuple):
    T_K: np.ndarray
    """(n,) temperature of the mixed gas each cell's solids see [K]."""
    X: np.ndarray
    """(n, ``N_SPECIES``) mole fractions of that gas."""
    T_out_K: np.ndarray
    """(n,) temperature leaving each cell (after its kinetics) [K]."""
    X_out: np.ndarray
    mass_flow_kg_s: np.ndarray
    """(n, ``N_SPECIES``) species flows leaving each cell upward [kg/s]."""
    enthalpy_flow_W: np.ndarray
    wall_loss_W: np.ndarray
    props: np.ndarray
    """(n, ``N_PROPS``) the scalar :class:`.gas.GasProps` of the gas the cohorts saw, columns ``PROP_*``
    (nan before the first step)."""
    diff_m2_s: np.ndarray
    """(n, 3) diffusivities of O2, CO2, H2O in that gas."""


class CellSources(NamedTuple):
    melt_ash_kg_s: np.ndarray
    melt_char_kg_s: np.ndarray
    melt_enthalpy_W: np.ndarray
    hA_W_K: np.ndarray
    solid_volume_m3: np.ndarray


class Shaft:
    """The state of the shaft and its stepper (model notes)."""

    def __init__(self, params):
        self.params = params
        self.grid = build_grid(params)
        self.data = pl.law_data()
        self.classes = tuple(pl.particle_class(c) for c in CLASSES)
        self.mode = melting.NONISOTHERMAL_MODES[params.melting_mode]
        self.solver = CellSolver(params, self.grid, self.data, self.classes, self.mode)
        self.inj_F, self.inj_H = gasmod.tuyere_flows(params, self.grid)
        self.main_tuyere_share = gasmod.main_tuyere_shares(params, self.grid)
        """(n,) share of the main-tuyere gas entering each cell (:func:`.gas.main_tuyere_shares`)."""
        self.feed_state, self.feed_rate_1_s = feed_states(params)
        self.column = Column(self.classes)
        self.t_s = 0.0
        self.steps = 0
        n = self.grid.n
        self._initial_bed()
        self.gas = self._initial_gas()
        self.sources = CellSources(np.zeros(n), np.zeros(n), np.zeros(n), np.zeros(n), np.zeros(n))
        self.percolation = Percolation(params, self.grid)
        self.holdup = Holdup.empty(n)
        self.liquid = None
        self.ledger = Ledger(self)
        self.removals = []
        """``REMOVAL_FIELDS`` of each cohort piece handed to the melt."""
        self.conduction_W = np.zeros(n)
        """(n,) bed-conduction heat each cell's solids received in the last step [W] (sums to 0)."""
        self.conduction_rate_1_s = np.zeros(n)
        """(n,) bed-conduction rate of each cell in the last step [1/s] (:class:`.conduction.BedConduction`)."""
        self.conduction_target_K = np.zeros(n)
        """(n,) temperature the bed conduction drew each cell's particles toward in the last step [K]."""
        self.heat_scale_W = float("nan")
        """Heat scale of the ledger row of the last full step [W] (:mod:`.ledger`)."""

    def _initial_bed(self):
        """ASSUMED start-up: coal layers at initial_bed_T_K up to initial_bed_height_m above the tuyeres."""
        p = self.params
        if p.initial_bed_height_m <= 0.0:
            return
        coal = pl.new_particle_state("coal", p.coal_diameter_m, p.initial_bed_T_K)
        bulk_target = np.interp(p.main_tuyere_height_m + p.initial_bed_height_m,
                                np.concatenate([self.grid.z_lo_m[:1], self.grid.z_hi_m]),
                                np.concatenate([[0.0], np.cumsum(self.grid.volume_m3)]))
        v_one = (coal[:N_MASSES].sum()
                 / pl.particle_density_kg_m3(coal[:N_MASSES], self.classes[1].component_density_kg_m3))
        n_layers = max(int(np.ceil(4.0 * bulk_target / self.grid.volume_m3.min())), 1)  # ~4 layers per cell
        per_layer = bulk_target * (1.0 - p.bed_voidage) / v_one / n_layers
        zero = np.zeros(pl.N_STATE)
        for k in range(n_layers):
            self.column.add_layer([zero, coal, zero], np.array([0.0, per_layer, 0.0]), -(n_layers - k) * p.dt_s)

    def _initial_gas(self):
        n = self.grid.n
        g = gasmod.solution()
        F = np.cumsum(self.inj_F, axis=0)
        H = np.cumsum(self.inj_H)
        T = np.empty(n)
        X = np.empty((n, N_SPECIES))
        for i in range(n):
            T[i] = gasmod.set_HP(g, H[i] / F[i].sum(), F[i], self.params.pressure_Pa, i)
            X[i] = g.X
        T = np.maximum(T, self.params.initial_bed_T_K)
        return GasState(T, X, T.copy(), X.copy(), F, H, np.zeros(n), np.full((n, N_PROPS), np.nan),
                        np.full((n, 3), np.nan))

    def _feed(self):
        counts = self.feed_rate_1_s * self.params.dt_s
        if counts.sum() > 0.0:
            self.column.add_layer(list(self.feed_state), counts, self.t_s)

    def step(self, liquid_dt_s=None, freeboard=True):
        """Advance the shaft by dt; returns the ledger row of the step. ``liquid_dt_s`` (default dt) is the
        step of the liquid hold-up alone: the steady solver (:mod:`.steady`) takes it as good as infinite,
        which gives the steady hold-up of the current melt (the ledger row of such a step books a hold-up
        change that is not a dt's). ``freeboard=False`` leaves the freeboard out (model notes), books
        nothing and returns the step's accumulations (:meth:`.ledger.Ledger.accumulation_row`, with the heat
        scale of the last full step)."""
        p, grid = self.params, self.grid
        dt = p.dt_s
        inv_before = self.ledger.inventory()
        self._feed()
        feed = self.ledger.feed_of_last_layer() if self.feed_rate_1_s.sum() > 0.0 else None
        col = self.column
        spread, solid, bulk = col.spread(grid, p.bed_voidage)
        alpha_s = solid / grid.volume_m3
        if np.any(alpha_s > 0.95):
            i = int(np.argmax(alpha_s))
            raise SolverDivergedError(f"gasifier1d: gas volume fraction {1.0 - alpha_s[i]:.3g} in cell {i} below "
                                      "0.05 (a layer is larger than its cell: reduce dt_s)")
        src, props = self.sources, self.gas.props
        d_sauter = col.sauter_diameter_m(spread, grid.n)
        self.liquid = self.percolation.step(self.holdup, dt if liquid_dt_s is None else liquid_dt_s,
                                            src.melt_ash_kg_s, src.melt_char_kg_s, src.melt_enthalpy_W, alpha_s,
                                            d_sauter,
                                            props[:, PROP_RHO], props[:, PROP_MU], props[:, PROP_U], src.hA_W_K,
                                            self.gas.T_K)
        self.holdup = self.liquid.holdup
        eps_gas = 1.0 - alpha_s - self.holdup.mass_kg() / (p.liquid_slag_density_kg_m3 * grid.volume_m3)
        n = grid.n
        cond_rate, cond_target = np.zeros(n), np.zeros(n)
        if p.bed_conduction:
            C, T_solid = col.heat_capacities_J_K(self.data, spread, n)
            G = face_conductances_W_K(p, grid, T_solid, d_sauter, C > 0.0)
            self.conduction_W, cond_rate, cond_target = bed_conduction(C, T_solid, G, dt)
        self.conduction_rate_1_s, self.conduction_target_K = cond_rate, cond_target
        T, X = np.empty(n), np.empty((n, N_SPECIES))
        T_out, X_out = np.empty(n), np.empty((n, N_SPECIES))
        Fo, Ho, wall = np.empty((n, N_SPECIES)), np.empty(n), np.empty(n)
        ma, mc, mH, hA = np.zeros(n), np.zeros(n), np.zeros(n), np.zeros(n)
        props, diff = np.empty((n, N_PROPS)), np.empty((n, 3))
        # the pieces of the layers (column.Spread): states, counts and their step's results, per class
        piece_states = [np.ascontiguousarray(s[spread.layer]) for s in col.states]
        piece_counts = [np.ascontiguousarray(col.counts[spread.layer, c] * spread.weight) for c in range(3)]
        new_states = [s.copy() for s in piece_states]
        removed = [np.zeros(spread.layer.size, dtype=bool) for _ in CLASSES]
        bounds = np.searchsorted(spread.cell, np.arange(n + 1))
        solved = n
        if not freeboard:
            top = int(spread.cell.max()) if spread.cell.size else 0
            solved = min(top + 1 + FREEBOARD_MARGIN, n)
            old = self.gas
            T[solved:], X[solved:], T_out[solved:], X_out[solved:] = (old.T_K[solved:], old.X[solved:],
                                                                      old.T_out_K[solved:], old.X_out[solved:])
            Fo[solved:], Ho[solved:], wall[solved:] = (old.mass_flow_kg_s[solved:], old.enthalpy_flow_W[solved:],
                                                       old.wall_loss_W[solved:])
            props[solved:], diff[solved:] = old.props[solved:], old.diff_m2_s[solved:]
        F = np.zeros(N_SPECIES)
        H = 0.0
        g = gasmod.solution()
        for i in range(solved):
            F = F + self.inj_F[i]
            H = H + self.inj_H[i] - self.liquid.heat_from_gas_W[i]
            pieces = np.arange(bounds[i], bounds[i + 1])
            cohorts = [(piece_states[c], piece_counts[c], pieces[piece_counts[c][pieces] > 0.0]) for c in range(3)]
            r = self.solver.solve(i, F, H, self.gas.T_K[i], self.gas.X[i], cohorts, dt, new_states, removed,
                                  eps_gas[i], (cond_rate[i], cond_target[i]))
            T[i], X[i] = r.T_K, r.X
            F, H = r.F_kg_s, r.H_W
            T_out[i], X_out[i] = g.T, g.X
            Fo[i], Ho[i], wall[i] = F, H, r.wall_W
            ma[i], mc[i], mH[i], hA[i] = r.melt_ash_kg_s, r.melt_char_kg_s, r.melt_enthalpy_W, r.hA_W_K
            props[i], diff[i] = r.gas_props[:N_PROPS], r.gas_props.diff_m2_s
        for c in range(3):
            for k in np.flatnonzero(removed[c] & (piece_counts[c] > 0.0)):
                j = spread.layer[k]
                self.removals.append((self.t_s + dt, c, float(new_states[c][k, STATE_T_K]),
                                      self.t_s + dt - col.fed_t_s[j],
                                      float(grid.z_m[spread.cell[k]]), float(piece_counts[c][k])))
        col.merge(self.data, spread, new_states, piece_counts, removed)
        col.drop_empty()
        self.gas = GasState(T, X, T_out, X_out, Fo, Ho, wall, props, diff)
        self.sources = CellSources(ma, mc, mH, hA, solid)
        self.bed_surface_m = float(height_of_bulk_volume_m(grid, bulk))
        self.t_s += dt
        self.steps += 1
        if not freeboard:
            return self.ledger.accumulation_row(inv_before, feed, self.heat_scale_W)
        row = self.ledger.book(inv_before, feed)
        self.heat_scale_W = row["heat_scale_W"]
        return row


def branch(shaft: Shaft, **changes) -> Shaft:
    """A new shaft with ``changes`` to its parameters (e.g. slag_recycle_kg_h=0) that starts from the state of
    ``shaft`` (column, gas, pending melt, liquid hold-up, time); its ledger starts empty."""
    new = Shaft(shaft.params.replace(**changes))
    if new.grid.n != shaft.grid.n or new.params.dt_s != shaft.params.dt_s:
        raise ConfigError("gasifier1d: branch cannot change the grid or the time step "
                          f"(cells {shaft.grid.n} -> {new.grid.n}, dt {shaft.params.dt_s} -> {new.params.dt_s} s)")
    col = shaft.column
    new.column.states = [s.copy() for s in col.states]
    new.column.counts = col.counts.copy()
    new.column.fed_t_s = col.fed_t_s.copy()
    new.gas, new.sources, new.liquid, new.holdup = shaft.gas, shaft.sources, shaft.liquid, shaft.holdup
    new.t_s, new.steps = shaft.t_s, shaft.steps
    new.bed_surface_m = shaft.bed_surface_m
    new.heat_scale_W = shaft.heat_scale_W
    new.solver.slope = shaft.solver.slope.copy()
    return new
