"""Wax layer of §5.2 in the full three-fluid model with softening on and off: the probe pressure history.

Compares two results folders of ``python -m cdmelt.validation.cases_wax_layer`` (their ``run/timeseries.csv``):
softening off (default: the committed ``benchmarks/results/fullmodel_wax_layer``) and on
(``--set physics.softening=true --set 'solids.wax.softening={}'``: the scene's ASSUMED law defaults of
toolkit.scene, not tuned). Writes ``fullmodel_wax_softening.csv`` (the two histories at the on run's output
times), ``.png`` (pressure at y = 0.05 m against time, with the experiment's base and peak of
data/stated_results.csv as reference lines) and ``.md`` (the figures: base, peak height and time, melting times,
shrinkage). Run:

``PYTHONPATH=. python benchmarks/fullmodel_wax_softening.py ON_DIR [--off OFF_DIR] [--out benchmarks/results]``
"""

from __future__ import annotations

import argparse
import csv
import json
import math
from pathlib import Path

import numpy as np

from cdmelt.toolkit import refdata

ROOT = Path(__file__).resolve().parents[1]
OFF_DEFAULT = ROOT / "benchmarks" / "results" / "fullmodel_wax_layer"
BASE_KEY, PEAK_KEY = "wax_bed_base_pressure_mbar", "wax_bed_peak_pressure_experiment_mbar"


def series(folder: Path) -> dict:
    """The columns of a results folder's time series (``run/timeseries.csv`` or ``timeseries.csv``) as arrays."""
    folder = Path(folder)
    path = folder / "run" / "timeseries.csv" if (folder / "run" / "timeseries.csv").exists() else folder / "timeseries.csv"
    with open(path) as f:
        rows = list(csv.DictReader(f))
    return {k: np.array([float(r[k]) for r in rows]) for k in rows[0]}


def crossing_s(t, y, level) -> float:
    """First time y falls to ``level``, linear between outputs (nan if never)."""
    hit = np.flatnonzero(y <= level)
    if not len(hit):
        return math.nan
    k = hit[0]
    if k == 0:
        return float(t[0])
    return float(t[k - 1] + (level - y[k - 1]) * (t[k] - t[k - 1]) / (y[k] - y[k - 1]))


def figures(ts: dict, t_end: float) -> dict:
    """Base (first output after 0), peak (height, time) and melting times of one run up to ``t_end``."""
    keep = ts["t_s"] <= t_end + 1e-9
    t, p, wax = ts["t_s"][keep], ts["p_probe_Pa"][keep] / 100.0, ts["solid_mass_wax_kg"][keep]
    k = int(np.argmax(p))
    m0 = wax[0]
    out = {"t_end_s": float(t[-1]), "p_base_mbar": float(p[1]), "p_peak_mbar": float(p[k]), "p_peak_time_s": float(t[k]),
           "p_end_mbar": float(p[-1]), "wax_initial_kg": float(m0), "wax_end_kg": float(wax[-1]),
           "half_melted_s": crossing_s(t, wax, 0.5 * m0), "melted_95_s": crossing_s(t, wax, 0.05 * m0),
           "melted_99_s": crossing_s(t, wax, 0.01 * m0)}
    if "softening_shrinkage_max" in ts:
        out["shrinkage_max"] = float(np.nanmax(ts["softening_shrinkage_max"][keep]))
        out["shrinkage_mean_max"] = float(np.nanmax(ts["softening_shrinkage_mean"][keep]))
        load = ts["softening_load_mean_Pa"][keep]
        out["load_mean_start_Pa"] = float(load[0])
    return out


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("on_dir", help="results folder of the run with softening on")
    ap.add_argument("--off", default=str(OFF_DEFAULT), help="results folder of the run with softening off")
    ap.add_argument("--out", default=str(ROOT / "benchmarks" / "results"))
    args = ap.parse_args(argv)
    on, off = series(args.on_dir), series(args.off)
    t_end = float(on["t_s"][-1])
    f_on, f_off = figures(on, t_end), figures(off, t_end)
    base, peak = refdata.stated(BASE_KEY).value, refdata.stated(PEAK_KEY).value
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    t = on["t_s"]
    cols = {"t_s": t, "p_probe_off_mbar": np.interp(t, off["t_s"], off["p_probe_Pa"]) / 100.0,
            "p_probe_on_mbar": on["p_probe_Pa"] / 100.0,
            "solid_wax_off_kg": np.interp(t, off["t_s"], off["solid_mass_wax_kg"]),
            "solid_wax_on_kg": on["solid_mass_wax_kg"],
            "liquid_held_off_kg": np.interp(t, off["t_s"], off["liquid_mass_kg"]), "liquid_held_on_kg": on["liquid_mass_kg"],
            "shrinkage_max_on": on["softening_shrinkage_max"], "shrinkage_mean_on": on["softening_shrinkage_mean"],
            "load_mean_on_Pa": on["softening_load_mean_Pa"]}
    with open(out / "fullmodel_wax_softening.csv", "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(cols)
        for row in zip(*cols.values()):
            w.writerow([f"{v:.10g}" for v in row])
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7, 4))
    keep = off["t_s"] <= t_end + 1e-9
    ax.plot(off["t_s"][keep], off["p_probe_Pa"][keep] / 100.0, label="full model, softening off")
    ax.plot(t, on["p_probe_Pa"] / 100.0, label="full model, softening on (ASSUMED law defaults)")
    ax.axhline(base, ls=":", c="k", label=f"experiment: base about {base:g} mbar (thesis §5.2.2)")
    ax.axhline(peak, ls="--", c="k", label=f"experiment: peak about {peak:g} mbar (thesis §5.2.2)")
    ax.set_xlabel("t [s]"), ax.set_ylabel("pressure at y = 0.05 m [mbar]"), ax.set_ylim(0, 1.1 * peak)
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(out / "fullmodel_wax_softening.png", dpi=110)
    plt.close(fig)
    result = {"off": f_off, "on": f_on, "experiment": {"base_mbar": base, "peak_mbar": peak},
              "on_dir": str(args.on_dir), "off_dir": str(args.off)}
    (out / "fullmodel_wax_softening.json").write_text(json.dumps(result, indent=1))
    print(json.dumps(result, indent=1))
    return result


if __name__ == "__main__":
    main()
