"""Uncertainty of the 1D gasifier's ASSUMED inputs from a sampled sweep: the 5-95 % bands of its outputs over
the cases that reached their steady state, the Spearman rank correlation of every input with every output
and with a case having stopped, and the chart of both (histogram of the tap temperature beside the
correlation map). Reads the sweep engine's ``sweep.csv``; no model runs here.
"""
from __future__ import annotations

from pathlib import Path
from typing import NamedTuple

import numpy as np
import pandas as pd

from cdmelt.toolkit import refdata

from .cases_gasifier import SHAFT_SIZE_KEYS

OUTPUTS = ("slag_tap_T_K", "bed_surface_m", "gas_T_exit_K", "gas_T_bottom_K", "slag_tap_kg_h",
           "holdup_liquid_kg", "X_exit_CO", "X_exit_H2", "X_exit_CO2", "X_exit_H2O", "X_exit_CH4", "X_exit_N2",
           "X_exit_O2")
"""Headline metrics of the gasifier_steady runner a sweep's table carries."""
GEOMETRY_NAMES = {key: f"geometry.{field}" for key, field in SHAFT_SIZE_KEYS.items()}
"""The shaft's array elements under the names of what they are."""


def observed_tap() -> refdata.StatedValue:
    """The slag outlet temperature observed at the plant (thesis §6.4, its ref. 161), from data/."""
    return refdata.stated("slag_outlet_temperature_observed_K")


class Summary(NamedTuple):
    table: pd.DataFrame          # every case, geometry columns renamed
    inputs: list                 # the sampled scene keys
    done: pd.DataFrame           # cases that ran to their end
    steady: pd.DataFrame         # of those, the ones whose steady state was reached
    failed: pd.DataFrame         # cases that stopped with a diagnostic
    bands: dict                  # output -> (5 %, median, 95 %) over the steady cases
    rho: pd.DataFrame            # Spearman rho, inputs x outputs, over the steady cases
    pval: pd.DataFrame           # its p-values
    rho_stopped: dict            # input -> Spearman rho with the case having stopped, over all cases that ran


def load(folders: list[Path]) -> pd.DataFrame:
    """The ``sweep.csv`` of each folder, one table, with the folder's name as column ``sweep``."""
    frames = []
    for f in folders:
        t = pd.read_csv(Path(f) / "sweep.csv", keep_default_na=False, na_values=[""])
        t.insert(0, "sweep", Path(f).name)
        frames.append(t)
    return pd.concat(frames, ignore_index=True).rename(columns=GEOMETRY_NAMES)


def summarise(table: pd.DataFrame) -> Summary:
    """Bands and rank correlations of a loaded sweep table (`load`)."""
    from scipy.stats import spearmanr

    inputs = [c for c in table.columns if c.startswith(("gasifier.", "geometry."))]
    done = table[table["status"] == "done"]
    steady = done[done["steady_converged"].astype(str) == "True"]
    failed = table[table["status"] == "failed"]
    outs = [o for o in OUTPUTS if o in steady]
    bands = {o: np.percentile(steady[o].astype(float), [5, 50, 95]) for o in outs}
    rho = pd.DataFrame(index=inputs, columns=outs, dtype=float)
    pval = pd.DataFrame(index=inputs, columns=outs, dtype=float)
    for i in inputs:
        for o in outs:
            r = spearmanr(steady[i].astype(float), steady[o].astype(float))
            rho.loc[i, o], pval.loc[i, o] = r.statistic, r.pvalue
    ran = table[table["status"].isin(["done", "failed"])]
    stopped = (ran["status"] == "failed").astype(float)
    rho_stopped = {i: spearmanr(ran[i].astype(float), stopped).statistic if stopped.any() else float("nan")
                   for i in inputs}
    return Summary(table, inputs, done, steady, failed, bands, rho, pval, rho_stopped)


def chart(s: Summary, folder: Path, name: str) -> Path:
    """The steady cases' tap temperatures against the observed band, beside the rank-correlation map."""
    from .plotting import figure, save

    fig, (ax1, ax2) = figure(ncols=2)
    ax1.hist(s.steady["slag_tap_T_K"].astype(float), bins=16, color="0.5")
    lo, _med, hi = s.bands["slag_tap_T_K"]
    ax1.axvspan(lo, hi, color="C0", alpha=0.25, label=f"model 5-95 %: {lo:.0f}-{hi:.0f} K")
    obs = observed_tap()
    ax1.axvspan(obs.value - obs.uncertainty, obs.value + obs.uncertainty, color="C3", alpha=0.25,
                label=f"observed {obs.value:.0f} +- {obs.uncertainty:.0f} K")
    ax1.set_xlabel("slag tap temperature [K]"), ax1.set_ylabel("cases"), ax1.legend(fontsize=7)
    show = [o for o in ("slag_tap_T_K", "bed_surface_m", "X_exit_CO", "X_exit_H2", "gas_T_exit_K") if o in s.rho]
    im = ax2.imshow(s.rho[show].to_numpy(dtype=float), cmap="RdBu_r", vmin=-1, vmax=1, aspect="auto")
    ax2.set_xticks(range(len(show)), [c.replace("_K", "").replace("X_exit_", "X ") for c in show], rotation=45,
                   fontsize=7, ha="right")
    ax2.set_yticks(range(len(s.inputs)), [i.split(".")[-1] for i in s.inputs], fontsize=7)
    for a in range(len(s.inputs)):
        for b, o in enumerate(show):
            ax2.text(b, a, f"{s.rho.loc[s.inputs[a], o]:.2f}", ha="center", va="center", fontsize=6)
    fig.colorbar(im, ax=ax2, label="Spearman rank correlation")
    save(fig, Path(folder), name)
    return Path(folder) / name


def ranking(s: Summary) -> list[str]:
    """The inputs by |rho| with the tap temperature, largest first."""
    return list(s.rho["slag_tap_T_K"].abs().sort_values(ascending=False).index)


__all__ = ["OUTPUTS", "observed_tap", "GEOMETRY_NAMES", "Summary", "load", "summarise",
           "chart", "ranking"]
