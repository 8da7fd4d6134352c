"""Wax layer of §5.2 in the full three-fluid model with softening on and off: the probe pressure history.

Compares two results folders of ``python -m cdmelt.validation.cases_wax_layer`` (their ``run/timeseries.csv``):
softening off (default: the committed ``benchmarks/results/fullmodel_wax_layer``) and on
(``--set physics.softening=true --set 'solids.wax.softening={}'``: the scene's ASSUMED law defaults of
toolkit.scene, not tuned). Writes ``fullmodel_wax_softening.csv`` (the two histories at the on run's output
times), ``.png`` (pressure at y = 0.05 m against time, with the experiment's base and peak of
data/stated_results.csv as reference lines), ``.json`` and ``.md`` (the figures: base, peak height and time, melting
times, shrinkage; the history every 50 s). Run:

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
    t_end = min(float(on["t_s"][-1]), float(off["t_s"][-1]))     # the window both runs cover
    f_on, f_off = figures(on, t_end), figures(off, t_end)
    f_on_all = figures(on, float(on["t_s"][-1]))
    base, peak = refdata.stated(BASE_KEY).value, refdata.stated(PEAK_KEY).value
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    t = on["t_s"]

    def off_at(key):   # the off run at the on run's outputs; nan past its end
        return np.where(t <= off["t_s"][-1] + 1e-9, np.interp(t, off["t_s"], off[key]), np.nan)

    cols = {"t_s": t, "p_probe_off_mbar": off_at("p_probe_Pa") / 100.0,
            "p_probe_on_mbar": on["p_probe_Pa"] / 100.0,
            "solid_wax_off_kg": off_at("solid_mass_wax_kg"),
            "solid_wax_on_kg": on["solid_mass_wax_kg"],
            "liquid_held_off_kg": off_at("liquid_mass_kg"), "liquid_held_on_kg": on["liquid_mass_kg"],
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

    fig, (ax, zoom) = plt.subplots(1, 2, figsize=(11, 4))
    keep = off["t_s"] > 0                                       # t = 0: the fluid at rest, no pressure yet
    t_off, p_off, p_on = off["t_s"][keep], off["p_probe_Pa"][keep] / 100.0, on["p_probe_Pa"][t > 0] / 100.0
    for a in (ax, zoom):
        a.plot(t_off, p_off, label="full model, softening off")
        a.plot(t[t > 0], p_on, label="full model, softening on (ASSUMED law defaults)")
        a.set_xlabel("t [s]"), a.set_ylabel("pressure at y = 0.05 m [mbar]")
    ax.axhline(base, ls=":", c="k", label=f"experiment: base about {base:g} mbar (thesis §5.2.2)")
    ax.axhline(peak, ls="--", c="k", label=f"experiment: peak about {peak:g} mbar (thesis §5.2.2)")
    ax.set_ylim(0, 1.1 * peak)
    ax.legend(fontsize=7)
    zoom.set_title("the same, zoomed", fontsize=9)
    fig.tight_layout()
    fig.savefig(out / "fullmodel_wax_softening.png", dpi=110)
    plt.close(fig)
    result = {"off": f_off, "on": f_on, "on_whole_run": f_on_all, "experiment": {"base_mbar": base, "peak_mbar": peak},
              "on_dir": str(args.on_dir), "off_dir": str(args.off)}
    (out / "fullmodel_wax_softening.json").write_text(json.dumps(result, indent=1))
    (out / "fullmodel_wax_softening.md").write_text(page(result, on, off, args))
    print(json.dumps(result, indent=1))
    return result


def page(result: dict, on: dict, off: dict, args) -> str:
    """The results page: the figures of both runs and the probe history every 50 s."""
    f_on, f_off, f_all, exp = result["on"], result["off"], result["on_whole_run"], result["experiment"]

    def fmt(v, nd=3):
        return "not reached" if v is None or (isinstance(v, float) and math.isnan(v)) else f"{v:.{nd}f}"

    rows = [("pressure at y = 0.05 m at 10 s [mbar]", "p_base_mbar", 3), ("peak pressure [mbar]", "p_peak_mbar", 3),
            ("time of the peak [s]", "p_peak_time_s", 0), ("pressure at the window's end [mbar]", "p_end_mbar", 3),
            ("half the wax melted [s]", "half_melted_s", 1), ("95 % of the wax melted [s]", "melted_95_s", 1),
            ("99 % of the wax melted [s]", "melted_99_s", 1), ("solid wax at the window's end [kg]", "wax_end_kg", 3)]
    whole = f_all["t_end_s"] > f_on["t_end_s"]
    lines = [f"Both runs to {f_on['t_end_s']:g} s" + (f"; the on run alone to {f_all['t_end_s']:g} s in the last column."
                                                       if whole else "."), "",
             "| quantity (to the end of each column's window) | softening off | softening on |"
             + (f" softening on, to {f_all['t_end_s']:g} s |" if whole else "") + " experiment (thesis §5.2.2) |",
             "|---|---|---|" + ("---|" if whole else "") + "---|"]
    for label, key, nd in rows:
        ref = {"p_base_mbar": f"about {exp['base_mbar']:g}", "p_peak_mbar": f"about {exp['peak_mbar']:g}"}.get(key, "")
        lines.append(f"| {label} | {fmt(f_off[key], nd)} | {fmt(f_on[key], nd)} |"
                     + (f" {fmt(f_all[key], nd)} |" if whole else "") + f" {ref} |")
    for label, key in (("largest shrinkage of a wax parcel [-]", "shrinkage_max"),
                       ("largest mass-weighted mean shrinkage of the wax [-]", "shrinkage_mean_max"),
                       ("mean load on the wax parcels at the start [Pa]", "load_mean_start_Pa")):
        lines.append(f"| {label} | – | {f_on[key]:.4g} |" + (f" {f_all[key]:.4g} |" if whole else "") + " |")
    times = range(0, int(f_all["t_end_s"]) + 1, 50)
    hist = ["| t [s] | " + " | ".join(f"{t:g}" for t in times) + " |", "|---|" + "---|" * len(times)]
    for name, ts in (("off", off), ("on", on)):
        vals = [np.interp(t, ts["t_s"], ts["p_probe_Pa"]) / 100.0 if t <= ts["t_s"][-1] else math.nan for t in times]
        hist.append(f"| p, softening {name} [mbar] | " + " | ".join("–" if math.isnan(v) else f"{v:.3f}" for v in vals)
                    + " |")
    vals = [np.interp(t, on["t_s"], on["softening_shrinkage_max"]) for t in times]
    hist.append("| largest wax shrinkage, on [-] | " + " | ".join(f"{v:.4f}" for v in vals) + " |")
    return "\n".join([
        "# Wax layer (§5.2) in the full three-fluid model: softening on and off",
        "",
        f"Command: `PYTHONPATH=. python benchmarks/fullmodel_wax_softening.py ON_DIR --off OFF_DIR` on two results "
        f"folders of `python -m cdmelt.validation.cases_wax_layer OUT --t-end T --threads 2 --no-bed1d`, "
        "the on run with `--set physics.softening=true --set 'solids.wax.softening={}'`: the scene's ASSUMED law defaults "
        "(toolkit.scene: s_max 0.4 at the reference load 49033 Pa, load exponent 1, voidage floor 0.1, onset at the "
        "solidus 320.15 K, linear to the liquidus 347.15 K), **not tuned** to the experiment. DEM form of the law: "
        "`fullmodel.dem.softening`, docs/theory/fullmodel.md. Experiment (Chew et al., as the thesis §5.2.2 states it; "
        "data/stated_results.csv `wax_bed_base_pressure_mbar`, `wax_bed_peak_pressure_experiment_mbar`): base about "
        f"{exp['base_mbar']:g} mbar, a peak of about {exp['peak_mbar']:g} mbar as the wax softens.",
        "",
        f"Files: `fullmodel_wax_softening.csv` (both histories at the on run's outputs), `.png`, `.json`. Runs: on "
        f"`{Path(args.on_dir).name}`, off `{Path(args.off).name}`.",
        "",
        *lines,
        "",
        "Probe pressure every 50 s:",
        "",
        *hist,
        "",
    ])


if __name__ == "__main__":
    main()
