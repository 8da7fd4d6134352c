"""Whole-gasifier balances per step: elements C, H, O, N and absolute enthalpy, in = out + accumulated.

Inventory: the column's cohorts, the melt handed over in the step and the liquid hold-up (the gas holds
none). Closure error: |in - out - accumulated| over the flow in (elements) or over the heat scale
(energy: exit-gas sensible enthalpy + wall loss + tapped slag's sensible enthalpy). Ash is booked
beside them. :func:`steady_residual` and :func:`window_residual` measure accumulation per step and
over a window. Details: ``docs/notes/gasifier1d.md`` (section ``ledger``).
"""

from __future__ import annotations

import numpy as np

from cdmelt.toolkit import particle_laws as pl
from cdmelt.toolkit.particle_laws import N_MASSES
from cdmelt.reduced.gasifier1d import gas as gasmod

T_REF_K = 298.15


def _melt_elements(ash_kg, char_kg):
    return pl.component_elements_kmol(np.array([0.0, 0.0, char_kg, ash_kg]))


class Ledger:
    """Books each step of a :class:`reduced.gasifier1d.transient.Shaft`; ``rows`` keeps them."""

    def __init__(self, shaft):
        self.shaft = shaft
        self.rows = []
        self.totals = dict(elements_in=np.zeros(4), elements_out=np.zeros(4), elements_acc=np.zeros(4),
                           energy_in=0.0, energy_out=0.0, energy_acc=0.0, heat_scale=0.0)

    def inventory(self):
        """Elements [kmol], enthalpy [J] and ash [kg] held: column + melt handed over + liquid hold-up."""
        s = self.shaft
        dt = s.params.dt_s
        src = s.sources
        solids = s.column.masses_kg().sum(axis=0)
        el = pl.component_elements_kmol(solids)
        hold = s.holdup
        melt_ash = src.melt_ash_kg_s.sum() * dt + hold.ash_kg.sum()
        el = el + _melt_elements(melt_ash, src.melt_char_kg_s.sum() * dt + hold.char_kg.sum())
        H = s.column.enthalpy_J(s.data) + src.melt_enthalpy_W.sum() * dt + hold.enthalpy_J.sum()
        return el, H, float(solids[pl.ASH] + melt_ash)

    def feed_of_last_layer(self):
        s = self.shaft
        col = s.column
        masses = sum(col.counts[-1, c] * col.states[c][-1, :N_MASSES] for c in range(3))
        H = sum(col.counts[-1, c] * pl.particle_state_enthalpy_J_nb(s.data, s.classes[c], col.states[c][-1])
                for c in range(3))
        return pl.component_elements_kmol(masses), float(H), float(masses[pl.ASH])

    def book(self, inv_before, feed):
        s = self.shaft
        dt = s.params.dt_s
        g = gasmod.solution()
        el_in, H_feed, ash_in = self._inflow(feed)
        H_in = H_feed + float(s.inj_H.sum()) * dt
        F_out, H_out_gas = s.gas.mass_flow_kg_s[-1], float(s.gas.enthalpy_flow_W[-1])
        liq = s.liquid
        el_out = (pl.species_elements_kmol(F_out) + _melt_elements(liq.tap_ash_kg_s, liq.tap_char_kg_s)) * dt
        wall = float(s.gas.wall_loss_W.sum())
        H_out = (H_out_gas + liq.tap_enthalpy_W + wall) * dt
        el_after, H_after, ash_after = self.inventory()
        el_acc, H_acc, ash_acc = el_after - inv_before[0], H_after - inv_before[1], ash_after - inv_before[2]
        ash_out = liq.tap_ash_kg_s * dt
        ash_scale = self._ash_scale_kg(ash_in)
        g.TPY = T_REF_K, s.params.pressure_Pa, np.maximum(F_out, 0.0)
        gas_sensible = H_out_gas - F_out.sum() * g.enthalpy_mass
        h_ref = pl.component_enthalpy_J_kg(T_REF_K, s.data)
        tap_sensible = liq.tap_enthalpy_W - liq.tap_ash_kg_s * h_ref[pl.ASH] - liq.tap_char_kg_s * h_ref[pl.CHAR]
        scale = (abs(gas_sensible) + wall + abs(tap_sensible)) * dt
        el_scale = np.where(el_in > 0.0, el_in, 1.0)
        row = dict(
            t_s=s.t_s,
            element_closure=np.abs(el_in - el_out - el_acc) / el_scale,
            energy_closure=abs(H_in - H_out - H_acc) / scale,
            element_accumulation=np.abs(el_acc) / el_scale,
            energy_accumulation=abs(H_acc) / scale,
            ash_closure=abs(ash_in - ash_out - ash_acc) / ash_scale,
            ash_accumulation=abs(ash_acc) / ash_scale,
            ash_acc_kg=ash_acc, ash_scale_kg=ash_scale,
            heat_scale_W=scale / dt,
            energy_in_W=H_in / dt, energy_out_W=H_out / dt, energy_acc_W=H_acc / dt,
            elements_in_kmol_s=el_in / dt, elements_out_kmol_s=el_out / dt, elements_acc_kmol_s=el_acc / dt,
            energy_terms_W=dict(solids_in=H_feed / dt, tuyere_gas_in=float(s.inj_H.sum()), gas_out=H_out_gas,
                                slag_tap=liq.tap_enthalpy_W, wall_loss=wall, accumulated=H_acc / dt),
        )
        t = self.totals
        t["elements_in"] += el_in
        t["elements_out"] += el_out
        t["elements_acc"] += el_acc
        t["energy_in"] += H_in
        t["energy_out"] += H_out
        t["energy_acc"] += H_acc
        t["heat_scale"] += scale
        self.rows.append(row)
        return row

    def accumulation_row(self, inv_before, feed, heat_scale_W):
        """The accumulations of a step taken without the freeboard (:meth:`.transient.Shaft.step`), in the fields
        :func:`window_residual` reads: the inventory (bed, melt handed over, liquid) is the bed's, so its change
        is exact; what flowed in is the feed and the tuyere gas; the heat scale, which needs the exit gas and the
        freeboard's wall loss, is ``heat_scale_W`` (that of the last full step; nan before any, and
        :func:`window_residual` then leaves the energy out). Nothing is booked."""
        s = self.shaft
        dt = s.params.dt_s
        el_in, _H_feed, ash_in = self._inflow(feed)
        el_after, H_after, ash_after = self.inventory()
        return dict(t_s=s.t_s, elements_acc_kmol_s=(el_after - inv_before[0]) / dt, elements_in_kmol_s=el_in / dt,
                    energy_acc_W=(H_after - inv_before[1]) / dt, heat_scale_W=heat_scale_W,
                    ash_acc_kg=ash_after - inv_before[2], ash_scale_kg=self._ash_scale_kg(ash_in))

    def _inflow(self, feed):
        """Elements [kmol] of the step's feed and tuyere gas, the feed's enthalpy [J] and ash [kg]."""
        s = self.shaft
        el_feed, H_feed, ash_in = feed if feed is not None else (np.zeros(4), 0.0, 0.0)
        return el_feed + pl.species_elements_kmol(s.inj_F.sum(axis=0)) * s.params.dt_s, H_feed, ash_in

    def _ash_scale_kg(self, ash_in):
        """What the step's ash accumulation is relative to: the ash fed, or (nothing fed) the ash tapped, >= 1 kg."""
        return ash_in if ash_in > 0.0 else max(self.shaft.liquid.tap_ash_kg_s * self.shaft.params.dt_s, 1.0)

    def run_closure(self):
        """Closure over all steps booked: element errors (4,) and the energy error (relative)."""
        t = self.totals
        el = np.abs(t["elements_in"] - t["elements_out"] - t["elements_acc"]) / np.where(t["elements_in"] > 0.0,
                                                                                        t["elements_in"], 1.0)
        en = abs(t["energy_in"] - t["energy_out"] - t["energy_acc"]) / t["heat_scale"]
        return dict(zip(pl.ELEMENTS, el.tolist())), float(en)


def steady_residual(row) -> float:
    """Largest relative accumulation of the step (elements, energy and ash): 0 at a steady state."""
    acc = np.asarray(row["element_accumulation"])
    return float(max(np.max(acc[np.isfinite(acc)]), row["energy_accumulation"], row["ash_accumulation"]))


def window_accumulation(rows, t_from_s: float) -> dict:
    """Accumulation over the steps after ``t_from_s`` (signed sum) relative to what flowed in over them
    (elements) and to the heat scale over them (energy): how far a fluctuating run is from steady in the mean
    (0 for a stationary one)."""
    sel = [r for r in rows if r["t_s"] >= t_from_s]
    if not sel:
        return {}
    el_acc = np.abs(sum(r["elements_acc_kmol_s"] for r in sel))
    el_in = sum(r["elements_in_kmol_s"] for r in sel)
    out = dict(zip(pl.ELEMENTS, (el_acc / np.where(el_in > 0.0, el_in, 1.0)).tolist()))
    out["energy"] = abs(sum(r["energy_acc_W"] for r in sel)) / sum(r["heat_scale_W"] for r in sel)
    return out


def window_residual(rows) -> float:
    """Largest relative accumulation summed over all ``rows``: C, H, O, N and energy as
    :func:`window_accumulation`, and the ash over the ash fed; the steady residual of a window of steps (the
    quantities of :func:`steady_residual`), 0 for a state that is steady in the mean."""
    acc = np.array(list(window_accumulation(rows, rows[0]["t_s"]).values()))
    ash = abs(sum(r["ash_acc_kg"] for r in rows)) / sum(r["ash_scale_kg"] for r in rows)
    return float(max(np.max(acc[np.isfinite(acc)]), ash))
