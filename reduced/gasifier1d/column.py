"""The solids column: layers of particle cohorts stacked on the main-tuyere level, fed one layer a step.

Layers keep their order (plug flow, no segregation); their heights follow from the bulk volume below
them, so the bed surface is a result. :meth:`Column.spread` cuts each layer into one piece per cell it
overlaps; after the step the pieces of one feed layer in one cell are merged conservatively
(:func:`merge_pieces_nb`). A cohort leaves only through its particle law (burnt out, or removed to the
melt). Details: ``docs/notes/gasifier1d.md`` (section ``column``).
"""

from __future__ import annotations

from typing import NamedTuple

import numba as nb
import numpy as np

from cdmelt.toolkit import particle_laws as pl
from cdmelt.toolkit.particle_laws import (WATER, VOLATILE, CHAR, ASH, N_MASSES, STATE_T_K, STATE_ACCOUNT_J,
    STATE_D_SOLIDUS_M, STATE_M_SOLIDUS_KG, STATE_RHO_SOLIDUS_KG_M3, STATE_CP_SOLIDUS_J_KGK)
from cdmelt.toolkit.errors import SolverDivergedError
from cdmelt.toolkit import melting
from cdmelt.reduced.gasifier1d.cohorts import particle_volume_m3_nb
from cdmelt.toolkit.particle_laws import particle_diameter_m_nb

CLASSES = ("msw", "coal", "slag")


class Spread(NamedTuple):
    """Pieces of the layers in the cells, ordered by layer (bottom first) and so by cell."""

    layer: np.ndarray
    """(P,) layer of each piece."""
    cell: np.ndarray
    """(P,) cell of each piece (non-decreasing)."""
    weight: np.ndarray
    """(P,) share of the layer's bulk volume in that cell (summing to 1 over a layer's pieces)."""


def feed_states(params):
    """States and particle flows [1/s] of the three fed classes."""
    feeds = {"msw": params.msw_feed_kg_h, "coal": params.coal_feed_kg_h, "slag": params.slag_recycle_kg_h}
    diam = {"msw": params.msw_diameter_m, "coal": params.coal_diameter_m, "slag": params.slag_diameter_m}
    states = np.array([pl.new_particle_state(c, diam[c], params.feed_T_K) for c in CLASSES])
    rates = np.array([feeds[c] / 3600.0 / states[i, :N_MASSES].sum() for i, c in enumerate(CLASSES)])
    return states, rates


@nb.njit(cache=True)
def volumes_nb(cls, states, counts):
    """(L,) solid volume of each cohort of one class [m3] (0 where its count is 0)."""
    out = np.zeros(states.shape[0])
    for j in range(states.shape[0]):
        if counts[j] > 0.0:
            out[j] = counts[j] * particle_volume_m3_nb(cls, states[j])
    return out


@nb.njit(cache=True)
def pieces_nb(bulk_m3, base_m3, cum_m3):
    """Layers of bulk volumes ``bulk_m3`` (bottom first) stacked from ``base_m3`` up in cells of cumulative volume
    ``cum_m3`` (n + 1,), cut into pieces by the cells they overlap (model notes): (layer, cell, weight) of
    each piece, the weights of a layer summing to 1 (a layer of no volume: all in its first cell), and the top of
    the stack [m3]. Above the shaft top (top > cum_m3[-1]) the pieces are those of the top cell."""
    n = cum_m3.size - 1
    S = bulk_m3.size
    layer = np.empty(S * n, dtype=np.int64)
    cell = np.empty(S * n, dtype=np.int64)
    weight = np.empty(S * n)
    P = 0
    top = base_m3
    for s in range(S):
        top += bulk_m3[s]
        bottom = top - bulk_m3[s]
        first = min(np.searchsorted(cum_m3, bottom, side="right") - 1, n - 1)
        last = min(max(np.searchsorted(cum_m3, top, side="left") - 1, first), n - 1)
        start = P
        total = 0.0
        for i in range(first, last + 1):
            if bulk_m3[s] > 0.0:
                w = max(min(top, cum_m3[i + 1]) - max(bottom, cum_m3[i]), 0.0) / bulk_m3[s]
            else:
                w = 1.0 if i == first else 0.0
            layer[P], cell[P], weight[P] = s, i, w
            total += w
            P += 1
        for q in range(start, P):
            weight[q] /= total
    return layer[:P], cell[:P], weight[:P], top


@nb.njit(cache=True)
def _diameter_moments_nb(cls, states, counts):
    """(L, 2): N d^2 and N d^3 of each cohort [m2, m3]."""
    out = np.zeros((states.shape[0], 2))
    for j in range(states.shape[0]):
        if counts[j] > 0.0:
            d = particle_diameter_m_nb(cls, states[j])
            out[j, 0] = counts[j] * d * d
            out[j, 1] = counts[j] * d * d * d
    return out


@nb.njit(cache=True)
def _heat_capacities_nb(data, states, counts):
    """(L, 2): N m c_p [J/K] of each cohort and N m c_p T [J]."""
    out = np.zeros((states.shape[0], 2))
    for j in range(states.shape[0]):
        if counts[j] > 0.0:
            C = (counts[j] * pl.particle_cp_J_kgK_nb(data, states[j, :N_MASSES], states[j, STATE_T_K])
                 * states[j, :N_MASSES].sum())
            out[j, 0] = C
            out[j, 1] = C * states[j, STATE_T_K]
    return out


@nb.njit(cache=True)
def _enthalpy_nb(data, cls, states, counts):
    H = 0.0
    for j in range(states.shape[0]):
        if counts[j] > 0.0:
            H += counts[j] * pl.particle_state_enthalpy_J_nb(data, cls, states[j])
    return H


class Column:
    """Layers, bottom (oldest) first: ``states[c]`` (L, N_STATE), ``counts`` (L, 3), ``fed_t_s`` (L,)."""

    def __init__(self, classes):
        self.classes = classes
        self.states = [np.zeros((0, pl.N_STATE)) for _ in CLASSES]
        self.counts = np.zeros((0, len(CLASSES)))
        self.fed_t_s = np.zeros(0)

    @property
    def n_layers(self) -> int:
        return self.counts.shape[0]

    def add_layer(self, states, counts, t_s):
        self.states = [np.vstack([s, states[c][None, :]]) for c, s in enumerate(self.states)]
        self.counts = np.vstack([self.counts, counts[None, :]])
        self.fed_t_s = np.append(self.fed_t_s, t_s)

    def drop_empty(self):
        keep = self.counts.sum(axis=1) > 0.0
        if not keep.all():
            self.states = [s[keep] for s in self.states]
            self.counts = self.counts[keep]
            self.fed_t_s = self.fed_t_s[keep]

    def solid_volumes_m3(self):
        """(L, 3) solid volume of each cohort [m3]."""
        if self.n_layers == 0:
            return np.zeros((0, 3))
        return np.column_stack([volumes_nb(self.classes[c], np.ascontiguousarray(self.states[c]),
                                            np.ascontiguousarray(self.counts[:, c])) for c in range(3)])

    def sauter_diameter_m(self, spread, n_cells):
        """(n_cells,) Sauter mean diameter sum N d^3 / sum N d^2 of the particles of each cell [m] (0 where
        the cell holds none)."""
        if self.n_layers == 0:
            return np.zeros(n_cells)
        mom = sum(_diameter_moments_nb(self.classes[c], np.ascontiguousarray(self.states[c]),
                                       np.ascontiguousarray(self.counts[:, c])) for c in range(3))
        d2 = np.bincount(spread.cell, weights=mom[spread.layer, 0] * spread.weight, minlength=n_cells)
        d3 = np.bincount(spread.cell, weights=mom[spread.layer, 1] * spread.weight, minlength=n_cells)
        return np.divide(d3, d2, out=np.zeros(n_cells), where=d2 > 0.0)

    def heat_capacities_J_K(self, data, spread, n_cells):
        """(n_cells,) heat capacity sum N m c_p of each cell's solids [J/K] and their mean temperature [K] (c_p
        weighted; 0 where the cell holds none)."""
        if self.n_layers == 0:
            return np.zeros(n_cells), np.zeros(n_cells)
        cap = sum(_heat_capacities_nb(data, np.ascontiguousarray(self.states[c]),
                                      np.ascontiguousarray(self.counts[:, c])) for c in range(3))
        C = np.bincount(spread.cell, weights=cap[spread.layer, 0] * spread.weight, minlength=n_cells)
        CT = np.bincount(spread.cell, weights=cap[spread.layer, 1] * spread.weight, minlength=n_cells)
        return C, np.divide(CT, C, out=np.zeros(n_cells), where=C > 0.0)

    def spread(self, grid, voidage):
        """The pieces of the layers in the cells (:class:`Spread`, model notes), the solid volume in each
        cell [m3] and the bulk volume of the column [m3]; raise on overflow."""
        vol = self.solid_volumes_m3().sum(axis=1)
        bulk = vol / (1.0 - voidage)
        cum = np.concatenate([[0.0], np.cumsum(grid.volume_m3)])
        layer, cell, weight, top = pieces_nb(bulk, 0.0, cum)
        if top > cum[-1]:
            raise SolverDivergedError(f"gasifier1d: the bed overflows the shaft (bulk volume {top:.3g} m3 > "
                                      f"{cum[-1]:.3g} m3): the solids accumulate faster than they are consumed")
        solid = np.bincount(cell, weights=vol[layer] * weight, minlength=grid.n)
        return Spread(layer, cell, weight), solid, float(top)

    def merge(self, data, spread, new_states, piece_counts, removed):
        """The layers after the step: the pieces of one feed layer in one cell merged (:func:`merge_pieces_nb`),
        one layer per feed layer and cell it overlapped; where those pieces straddle the solidus (some
        melting, some not), the melting ones form a layer of their own below."""
        P = spread.layer.size
        origin = self.fed_t_s[spread.layer]
        new_group = np.ones(P, dtype=bool)
        new_group[1:] = (origin[1:] != origin[:-1]) | (spread.cell[1:] != spread.cell[:-1])
        starts = np.concatenate([np.flatnonzero(new_group), [P]])
        G = starts.size - 1
        states, melt_states = [], []
        counts, melt_counts = np.zeros((G, 3)), np.zeros((G, 3))
        for c in range(3):
            out, out_m = np.zeros((G, pl.N_STATE)), np.zeros((G, pl.N_STATE))
            merge_pieces_nb(data, self.classes[c], new_states[c], piece_counts[c], removed[c], starts, out,
                            counts[:, c], out_m, melt_counts[:, c])
            states.append(out)
            melt_states.append(out_m)
        fed = origin[starts[:-1]]
        split = np.flatnonzero(melt_counts.sum(axis=1) > 0.0)
        if split.size:
            order = np.argsort(np.concatenate([np.arange(G), split - 0.5]), kind="stable")
            states = [np.concatenate([s, m[split]])[order] for s, m in zip(states, melt_states)]
            counts = np.concatenate([counts, melt_counts[split]])[order]
            fed = np.concatenate([fed, fed[split]])[order]
        self.states, self.counts, self.fed_t_s = states, counts, fed

    def masses_kg(self):
        """(3, 4) component masses held by each class [kg]."""
        return np.array([(self.counts[:, c, None] * self.states[c][:, :4]).sum(axis=0) for c in range(3)])

    def enthalpy_J(self, data):
        return float(sum(_enthalpy_nb(data, self.classes[c], np.ascontiguousarray(self.states[c]),
                                      np.ascontiguousarray(self.counts[:, c])) for c in range(3)))


@nb.njit(cache=True)
def _merge_group_nb(data, cls, states, counts, select, out):
    """Merge the pieces ``select`` (surviving, one melting stage) into one particle state ``out``; returns
    their total count. Masses: count-weighted mean; enthalpy: the pieces' total (account included), exact."""
    N = 0.0
    for p in select:
        N += counts[p]
    if select.size == 1:
        out[:] = states[select[0]]
        return N
    out[:] = 0.0
    H = 0.0
    for p in select:
        w = counts[p] / N
        out[:N_MASSES] += w * states[p, :N_MASSES]
        out[STATE_ACCOUNT_J] += w * states[p, STATE_ACCOUNT_J]
        H += w * pl.particle_state_enthalpy_J_nb(data, cls, states[p])
    m = out[WATER] + out[VOLATILE] + out[CHAR] + out[ASH]
    if states[select[0], STATE_M_SOLIDUS_KG] > 0.0:
        # melting stage: H = sum m_c h_c(T_s) + m c_p0 (T - T_s) + account; the mass-weighted c_p0 makes T - T_s
        # the (m c_p0)-weighted mean of the pieces' (in [T_s, T_l] as each is)
        mcp = 0.0
        for p in select:
            w = counts[p] / N
            out[STATE_M_SOLIDUS_KG] += w * states[p, STATE_M_SOLIDUS_KG]
            out[STATE_RHO_SOLIDUS_KG_M3] += w * states[p, STATE_RHO_SOLIDUS_KG_M3]
            mcp += (w * (states[p, WATER] + states[p, VOLATILE] + states[p, CHAR] + states[p, ASH])
                    * states[p, STATE_CP_SOLIDUS_J_KGK])
        out[STATE_CP_SOLIDUS_J_KGK] = mcp / m
        out[STATE_D_SOLIDUS_M] = melting.sphere_diameter_m(out[STATE_RHO_SOLIDUS_KG_M3], out[STATE_M_SOLIDUS_KG])
        H_s = pl.melting_stage_enthalpy_J_nb(data, out[:N_MASSES], cls.T_solidus_K, out[STATE_CP_SOLIDUS_J_KGK],
                                             cls.T_solidus_K)
        out[STATE_T_K] = cls.T_solidus_K + (H - out[STATE_ACCOUNT_J] - H_s) / mcp
        out[STATE_ACCOUNT_J] = H - pl.melting_stage_enthalpy_J_nb(data, out[:N_MASSES], out[STATE_T_K],
                                                                  out[STATE_CP_SOLIDUS_J_KGK], cls.T_solidus_K)
        return N
    T = 0.0
    for p in select:
        T += counts[p] / N * states[p, STATE_T_K]
    target = H - out[STATE_ACCOUNT_J]
    for _ in range(50):   # Newton on the sensible enthalpy (c_p > 0)
        dT = ((target - pl.particle_enthalpy_J_nb(data, out[:N_MASSES], T))
              / (m * pl.particle_cp_J_kgK_nb(data, out[:N_MASSES], T)))
        T += dT
        if abs(dT) < 1e-10 * T:
            break
    out[STATE_T_K] = T
    # the Newton round-off stays in the account
    out[STATE_ACCOUNT_J] = H - pl.particle_enthalpy_J_nb(data, out[:N_MASSES], T)
    return N


@nb.njit(cache=True)
def merge_pieces_nb(data, cls, states, counts, removed, starts, out, out_counts, out_melt, out_melt_counts):
    """Merge the pieces of one class group by group after their step (group j: pieces starts[j]:starts[j + 1],
    one feed layer in one cell): the surviving pieces (count > 0, not removed) before the solidus into
    ``out[j]``, those past it into ``out_melt[j]`` where the group has both (else into ``out[j]``); the
    counts are the pieces' summed counts."""
    for j in range(starts.size - 1):
        pre = []
        past = []
        for p in range(starts[j], starts[j + 1]):
            if counts[p] > 0.0 and not removed[p]:
                if states[p, STATE_M_SOLIDUS_KG] > 0.0:
                    past.append(p)
                else:
                    pre.append(p)
        if len(pre) and len(past):
            out_counts[j] = _merge_group_nb(data, cls, states, counts, np.array(pre), out[j])
            out_melt_counts[j] = _merge_group_nb(data, cls, states, counts, np.array(past), out_melt[j])
        elif len(pre):
            out_counts[j] = _merge_group_nb(data, cls, states, counts, np.array(pre), out[j])
        elif len(past):
            out_counts[j] = _merge_group_nb(data, cls, states, counts, np.array(past), out[j])
