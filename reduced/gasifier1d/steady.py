"""A start for the steady march: the solids' life down through the gas, the gas up through it, a few times.

:func:`sweep` alternates the solids' half (one feed layer's life through the frozen gas field,
:func:`.life.march_life_nb`) and the gas half (one transient step of that column, the liquid hold-up
taken to its steady state). The sweeps do not converge by themselves; they only start
:func:`.model.solve_steady` (``start="sweep"``), and :func:`relax` takes them on for
``start="relaxed"``. Details: ``docs/notes/gasifier1d.md`` (section ``steady``).
"""

from __future__ import annotations

import time
from typing import NamedTuple

import numpy as np

from cdmelt.toolkit import particle_laws as pl
from cdmelt.toolkit.particle_laws import N_MASSES
from cdmelt.toolkit.errors import ModelRangeError, SolverDivergedError
from cdmelt.reduced.gasifier1d.column import CLASSES
from cdmelt.reduced.gasifier1d.ledger import Ledger
from cdmelt.reduced.gasifier1d.cohorts import LawOptions, particle_substeps
from cdmelt.reduced.gasifier1d.life import LIFE_OK, LIFE_OVERFLOW, FrozenGas, march_life_nb
from cdmelt.reduced.gasifier1d.liquid import ClogError
from cdmelt.reduced.gasifier1d.transient import Shaft

LIQUID_STEADY_DT_S = 1e9
"""Liquid step of the gas half-sweep [s]: the old hold-up weighs 1e-9 s^-1 against the melt arriving."""
START_SWEEPS = 8
"""Sweeps of the start (model notes: how far the march from the swept state has to go depends on where the
sweeps stop; the relaxed start does not)."""


class SweepResult(NamedTuple):
    shaft: Shaft
    sweeps: int
    change: np.ndarray
    """(sweeps, 2): largest change of a cell's gas temperature [K] and of the column's bulk volume [m3]."""
    V_total_m3: float
    wall_time_s: float


class GasField(NamedTuple):
    """What the solids' life takes from the gas (:func:`.life.march_life_nb`), per cell."""

    T_K: np.ndarray
    X: np.ndarray
    props: np.ndarray
    diff_m2_s: np.ndarray
    conduction_rate_1_s: np.ndarray
    conduction_target_K: np.ndarray

    @classmethod
    def of(cls, sh: Shaft) -> "GasField":
        """The gas of the shaft's last step (all its cohorts seeing the cells' mole fractions of the last step:
        the same for both kinds at a steady state)."""
        g = sh.gas
        return cls(g.T_K.copy(), g.X.copy(), g.props.copy(), g.diff_m2_s.copy(), sh.conduction_rate_1_s.copy(),
                   sh.conduction_target_K.copy())

    @classmethod
    def mean(cls, fields) -> "GasField":
        """The field of the means over ``fields`` (at least one), cell by cell."""
        return cls(*(np.mean([f[k] for f in fields], axis=0) for k in range(len(cls._fields))))


def _life(sh: Shaft, V_total_m3: float, gas: GasField):
    """The feed layer's life in the frozen ``gas`` (:func:`.life.march_life_nb`): sub-layer states, counts,
    ages [steps] and the life's total bulk [m3]."""
    p, grid = sh.params, sh.grid
    cum = np.concatenate([[0.0], np.cumsum(grid.volume_m3)])
    counts = sh.feed_rate_1_s * p.dt_s
    max_ages = int(np.ceil(p.steady_t_max_s / p.dt_s))
    X = np.ascontiguousarray(gas.X)
    frozen = FrozenGas(np.ascontiguousarray(gas.T_K), X, X, np.ascontiguousarray(gas.props),
                       np.ascontiguousarray(gas.diff_m2_s), np.ascontiguousarray(gas.conduction_rate_1_s),
                       np.ascontiguousarray(gas.conduction_target_K), p.pressure_Pa)
    opts = LawOptions(p.film_diffusion, p.slag_latent_J_kg, p.f_h, sh.mode, pl.WATER_BOILING_POINT_K,
                      particle_substeps(p.dt_s, p.particle_substep_s))
    try:
        states, cnt, age, V_found, status = march_life_nb(
            sh.data, sh.classes, np.ascontiguousarray(sh.feed_state), counts, cum, p.bed_voidage, V_total_m3,
            frozen, p.dt_s, opts, max_ages, 8 * max_ages)
    except ModelRangeError as exc:
        raise ModelRangeError(f"gasifier1d steady start, the feed layer's life in the frozen gas field: {exc}") from None
    if status == LIFE_OVERFLOW:
        raise SolverDivergedError(f"gasifier1d steady sweep: the feed layer's life overflows the shaft (bulk "
                                  f"volume above {cum[-1]:.3g} m3) in the current gas field")
    if status != LIFE_OK:
        raise SolverDivergedError(f"gasifier1d steady sweep: a feed layer is still in the bed after "
                                  f"{max_ages * p.dt_s:.0f} s (steady_t_max_s) in the current gas field")
    return states, cnt, age, float(V_found)


def _replace_older(sh: Shaft, states, cnt, age, older_than_steps: int) -> None:
    """Replace the column's layers older than ``older_than_steps`` steps by the life's sub-layers of those
    ages (0: the whole column), keeping the younger layers as they are."""
    p, col = sh.params, sh.column
    young = (sh.t_s - col.fed_t_s) <= older_than_steps * p.dt_s * (1.0 + 1e-12)
    sel = np.flatnonzero(age > older_than_steps)
    sel = sel[np.argsort(-age[sel], kind="stable")]   # oldest (bottom) first, each age's sub-layers in order
    col.states = [np.ascontiguousarray(np.concatenate([states[sel, c], col.states[c][young]]))
                  for c in range(len(CLASSES))]
    col.counts = np.ascontiguousarray(np.concatenate([cnt[sel], col.counts[young]]))
    col.fed_t_s = np.concatenate([sh.t_s - age[sel] * p.dt_s, col.fed_t_s[young]])


def _set_life(sh: Shaft, V_total_m3: float) -> float:
    """Replace the column by the feed layer's life in the shaft's gas field; returns the life's total bulk
    [m3]."""
    states, cnt, age, V_found = _life(sh, V_total_m3, GasField.of(sh))
    _replace_older(sh, states, cnt, age, 0)
    return V_found


def sweep(sh: Shaft, sweeps: int = START_SWEEPS) -> SweepResult:
    """``sweeps`` alternations of the solids' life and the gas half-sweep from the shaft's present state
    (model notes); the shaft is left with the last life as its column and that sweep's gas. Where no
    life ends in the gas field (a layer still in the bed after ``steady_t_max_s``, or above the shaft top), the
    sweeps stop there and the shaft keeps its last state (``SweepResult.sweeps``: the sweeps done)."""
    t0 = time.perf_counter()
    V = _total_bulk_m3(sh)
    change = []
    done = 0
    for _ in range(sweeps):
        before = (sh.gas.T_K.copy(), V)
        try:
            V = _set_life(sh, V)
        except SolverDivergedError:
            # no life ends in this gas field (a gas far from the steady one: a cold start-up cell where a coal
            # particle never burns out, on some of the assumptions' ranges): the shaft keeps its last state,
            # which the march then takes on
            break
        done += 1
        try:
            sh.step(liquid_dt_s=LIQUID_STEADY_DT_S)
        except ClogError:
            # a state far from the steady one can send a cell more melt than it passes at any hold-up: that
            # sweep's liquid takes one transient step instead (the failed step had fed a layer: the life anew)
            _set_life(sh, before[1])
            sh.step()
        change.append((float(np.max(np.abs(sh.gas.T_K - before[0]))), abs(V - before[1])))
    return SweepResult(sh, done, np.array(change).reshape(-1, 2), V, time.perf_counter() - t0)


RELAX_ROUNDS = 10
"""Rounds of :func:`relax`."""
RELAX_STEPS = 15
"""Steps (without the freeboard) of a round of :func:`relax`."""
RELAX_MEAN_STEPS = 8
"""Last steps of a round whose gas, averaged, the older layers' life is taken in. Rounds, steps and mean
chosen on the scene (benchmarks/bench_gasifier1d.py relax, results/gasifier1d_relax_study.csv): from swept
starts of 1 to 12 sweeps, 10 rounds of 15 steps (mean over 8) met the window criterion after 221-335 steps in
all (start and the 30 judged), the slag particles' hold-up 52.904-52.928 kg against the fully converged
52.929 kg; 2 rounds of 60 (mean 20): 267-742 steps, 52.676-52.885 kg; 6 of 30 (15): 290-356, 52.812-52.916;
15 of 10 (5): 279-1019, 52.856-52.930."""


def relax(sh: Shaft, rounds: int = RELAX_ROUNDS, steps: int = RELAX_STEPS, mean_steps: int = RELAX_MEAN_STEPS):
    """Let the bed relax from a swept state: ``rounds`` times, ``steps`` transient steps without the freeboard
    (:meth:`.transient.Shaft.step`: the bed steps exactly, at 0.4-0.5 of the cost), then the layers fed before
    those steps replaced by the feed layer's life in the gas of the last ``mean_steps`` steps (means).

    The march's own layers keep the top of the bed, which the sweeps cannot settle (model notes); the
    life replaces what only time would otherwise clear from below: the coke bed, whose oldest particles are
    11 900 s old at the steady state (590 steps), and the slag melting slowly just above its solidus. The gas
    is averaged over the round's last steps (a single step's gas instead was not tried with these rounds); a
    round in whose gas no life ends (as in :func:`sweep`) is a march only."""
    for _ in range(rounds):
        fields = []
        for k in range(steps):
            sh.step(freeboard=False)
            if k >= steps - mean_steps:
                fields.append(GasField.of(sh))
        try:
            states, cnt, age, _V = _life(sh, _total_bulk_m3(sh), GasField.mean(fields))
        except SolverDivergedError:
            continue            # no life ends in this gas (as in sweep): the round is a march only
        _replace_older(sh, states, cnt, age, steps)


def _total_bulk_m3(sh: Shaft) -> float:
    """Bulk volume of the shaft's column with the next feed layer on it [m3]."""
    col = sh.column
    vol = col.solid_volumes_m3().sum() if col.n_layers else 0.0
    feed = sum(sh.feed_rate_1_s[c] * sh.params.dt_s * sh.feed_state[c, :N_MASSES].sum()
               / _density(sh, c) for c in range(len(CLASSES)))
    return float((vol + feed) / (1.0 - sh.params.bed_voidage))


def _density(sh, c):
    return pl.particle_density_kg_m3(sh.feed_state[c, :N_MASSES], sh.classes[c].component_density_kg_m3)


def fresh_ledger(sh: Shaft) -> None:
    """Start the shaft's ledger anew (the sweep's steps book hold-up changes that are not a dt's)."""
    sh.ledger = Ledger(sh)
    sh.removals = []
