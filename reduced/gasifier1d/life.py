"""One feed layer's life through a frozen gas field (numba): the steady column, layer by layer from the top.

At a steady state with a constant step the layer of age k dt is the feed layer after k steps, so
:func:`march_life_nb` builds the column by marching the feed layer down step by step exactly as the
transient does, with the gas and the bed-conduction rate and target of each cell frozen. Details:
``docs/notes/gasifier1d.md`` (section ``life``).
"""

from __future__ import annotations

from typing import NamedTuple

import numba as nb
import numpy as np

from cdmelt.reduced.gasifier1d.cohorts import CellGas, step_cohorts_nb, takes_char_gas_nb
from cdmelt.reduced.gasifier1d.gas import PROP_CP, PROP_K, PROP_MU, PROP_RHO, PROP_U
from cdmelt.reduced.gasifier1d.column import merge_pieces_nb, pieces_nb, volumes_nb

LIFE_OK, LIFE_TOO_LONG, LIFE_OVERFLOW = 0, 1, 2
"""Status of :func:`march_life_nb`: done; still alive after ``max_ages`` steps; above the shaft top."""


class FrozenGas(NamedTuple):
    """The gas of each of the n cells as the transient's cohorts see it, frozen for :func:`march_life_nb`."""

    T_K: np.ndarray
    """(n,) temperature [K]."""
    X: np.ndarray
    """(n, N_SPECIES) mole fractions for the cohorts that take no gas from their char (:mod:`.cell`: the
    previous step's; at a steady state the same as ``char_X``)."""
    char_X: np.ndarray
    """(n, N_SPECIES) mole fractions for the cohorts that do (:mod:`.cell`: the implicit ones)."""
    props: np.ndarray
    """(n, N_PROPS) the :class:`.gas.GasProps` (columns ``PROP_*``)."""
    diff_m2_s: np.ndarray
    """(n, 3) diffusivities of O2, CO2, H2O [m2/s]."""
    cond_rate_1_s: np.ndarray
    """(n,) bed-conduction rate of each cell [1/s] (:class:`.conduction.BedConduction`)."""
    cond_target_K: np.ndarray
    """(n,) temperature the bed conduction draws each cell's particles toward [K]."""
    p_Pa: float
    """Pressure [Pa]."""


@nb.njit(cache=True)
def _bulk_m3_nb(classes, states, counts, voidage):
    """(S,) bulk volume of each sub-layer [m3]: solid volume of its cohorts over (1 - voidage), as
    :meth:`.column.Column.spread` takes it."""
    out = np.zeros(counts.shape[0])
    for c in range(3):
        out += volumes_nb(classes[c], states[:, c], counts[:, c])
    return out / (1.0 - voidage)


@nb.njit(cache=True)
def march_life_nb(data, classes, feed_states, feed_counts, cum_m3, voidage, V_total_m3, frozen, dt_s, opts,
                  max_ages, max_rows):
    """March a feed layer through its life in the frozen gas field (model notes).

    Parameters
    ----------
    data, classes : particle-law data and the (msw, coal, slag) classes
    feed_states : (3, N_STATE) fed particle states; feed_counts : (3,) particles fed per step
    cum_m3 : (n + 1,) cumulative cell volumes from the main tuyeres [m3]; voidage : bed voidage [-]
    V_total_m3 : bulk volume of the column at the start of a step, the new layer included [m3]
    frozen : :class:`FrozenGas`, the gas of each cell as the transient's cohorts see it
    dt_s : step [s]; opts : :class:`.cohorts.LawOptions`
    max_ages, max_rows : limits of the life (steps) and of the sub-layers stored

    Returns
    -------
    states (R, 3, N_STATE), counts (R, 3), age (R,) [steps]
        The sub-layers after each step of the life, youngest first (age 1, 2, ...), each age's bottom first.
    V_found_m3 : float
        Sum of the start-of-step bulk volumes over the life (the column's total at the start of a step).
    status : int
        ``LIFE_OK``, ``LIFE_TOO_LONG`` or ``LIFE_OVERFLOW``.
    """
    gas_T_K, gas_X, char_X, props, diff_m2_s, cond_rate_1_s, cond_target_K, p_Pa = frozen
    N = feed_states.shape[1]
    out_states = np.zeros((max_rows, 3, N))
    out_counts = np.zeros((max_rows, 3))
    out_age = np.zeros(max_rows, dtype=np.int64)
    R = 0
    cur_states = np.zeros((1, 3, N))
    cur_counts = np.zeros((1, 3))
    for c in range(3):
        cur_states[0, c] = feed_states[c]
        cur_counts[0, c] = feed_counts[c]
    above = 0.0
    V_found = 0.0
    for age in range(max_ages):
        bulk = _bulk_m3_nb(classes, cur_states, cur_counts, voidage)
        B = bulk.sum()
        V_found += B
        base = max(V_total_m3 - above - B, 0.0)
        above += B
        layer, cell, weight, top = pieces_nb(bulk, base, cum_m3)
        if top > cum_m3[-1]:
            return out_states[:R], out_counts[:R], out_age[:R], V_found, LIFE_OVERFLOW
        P = layer.size
        starts_l = [0]
        for q in range(1, P):
            if cell[q] != cell[q - 1]:
                starts_l.append(q)
        starts_l.append(P)
        starts = np.array(starts_l)
        G = starts.size - 1
        merged = np.zeros((G, 3, N))
        merged_counts = np.zeros((G, 3))
        melt = np.zeros((G, 3, N))
        melt_counts = np.zeros((G, 3))
        for c in range(3):
            st = np.empty((P, N))
            cnt = np.empty(P)
            for q in range(P):
                st[q] = cur_states[layer[q], c]
                cnt[q] = cur_counts[layer[q], c] * weight[q]
            new = st.copy()
            removed = np.zeros(P, dtype=np.bool_)
            one = np.zeros(1, dtype=np.int64)
            for q in range(P):
                if cnt[q] <= 0.0:
                    continue
                i = cell[q]
                one[0] = q
                X = char_X[i] if takes_char_gas_nb(st[q]) else gas_X[i]
                gas = CellGas(gas_T_K[i], X, p_Pa, props[i, PROP_RHO], props[i, PROP_MU], props[i, PROP_K],
                              props[i, PROP_CP], props[i, PROP_U], diff_m2_s[i], cond_rate_1_s[i],
                              cond_target_K[i])
                step_cohorts_nb(data, classes[c], st, cnt, one, dt_s, gas, opts, new, removed)
            o, oc = np.zeros((G, N)), np.zeros(G)
            om, omc = np.zeros((G, N)), np.zeros(G)
            merge_pieces_nb(data, classes[c], new, cnt, removed, starts, o, oc, om, omc)
            for j in range(G):
                merged[j, c], merged_counts[j, c] = o[j], oc[j]
                melt[j, c], melt_counts[j, c] = om[j], omc[j]
        S = 0
        nxt_states = np.zeros((2 * G, 3, N))
        nxt_counts = np.zeros((2 * G, 3))
        for j in range(G):                       # the melting split lies below its group (Column.merge)
            if melt_counts[j].sum() > 0.0:
                nxt_states[S], nxt_counts[S] = melt[j], melt_counts[j]
                S += 1
            if merged_counts[j].sum() > 0.0:
                nxt_states[S], nxt_counts[S] = merged[j], merged_counts[j]
                S += 1
        if S == 0:
            return out_states[:R], out_counts[:R], out_age[:R], V_found, LIFE_OK
        if R + S > max_rows:
            return out_states[:R], out_counts[:R], out_age[:R], V_found, LIFE_TOO_LONG
        for s in range(S):
            out_states[R], out_counts[R], out_age[R] = nxt_states[s], nxt_counts[s], age + 1
            R += 1
        cur_states, cur_counts = nxt_states[:S].copy(), nxt_counts[:S].copy()
    return out_states[:R], out_counts[:R], out_age[:R], V_found, LIFE_TOO_LONG


__all__ = ["FrozenGas", "march_life_nb", "LIFE_OK", "LIFE_TOO_LONG", "LIFE_OVERFLOW"]
