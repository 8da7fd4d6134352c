"""Wax layer of §5.2 in the 1D bed with the thesis's assumptions lifted one by one.

Writes ``benchmarks/results/bed1d_wax_softening.csv`` (one row per run) and ``.md`` (the tables):
the probe pressure history with softening (base, peak, time of the peak, the pressure at the end),
a one-at-a-time sweep over each ASSUMED softening parameter around the scene's defaults, and the
switches' table (softening, liquid-solid heat, the two liquidus readings of the thesis) with the
melting duration, the largest liquid hold-up and the pressure. Run:
``PYTHONPATH=. python benchmarks/bed1d_wax_softening.py [OUT_DIR]``.
"""

from __future__ import annotations

import csv
import sys
import time
from pathlib import Path

import numpy as np

from cdmelt.reduced.bed1d import run_scene
from cdmelt.toolkit.scene import load_scene

SCENE = Path(__file__).resolve().parents[1] / "validation" / "cases" / "wax_bed.toml"
LAYER = "layer1_wax"
SOFT = "physics.softening=true"

#: One-at-a-time sweep around the scene defaults of solids.softening (ASSUMED keys, toolkit.scene).
SWEEP = {
    "max_shrinkage": (0.2, 0.4, 0.6),
    "reference_load_Pa": (5000.0, 49033.0, 98066.0),
    "load_exponent": (0.0, 0.5, 1.0, 2.0),
    "min_void_fraction": (0.05, 0.1, 0.2),
    "onset_K": (318.15, 320.15, 333.65),
}

#: The same sweeps where the load does not limit the shrinkage (load_exponent = 0): the cap eps_min and
#: s_max then set the compaction.
SWEEP_NO_LOAD = {
    "max_shrinkage": (0.1, 0.2, 0.4),
    "min_void_fraction": (0.05, 0.1, 0.2),
    "onset_K": (318.15, 333.65),
}


def run(label, overrides):
    t0 = time.perf_counter()
    r = run_scene(load_scene(SCENE, overrides))
    ts, m = r.timeseries, r.metrics
    p = ts["p_probe_mbar"]
    k = int(np.argmax(p))
    row = dict(label=label, overrides=" ".join(overrides), p_base_mbar=p[0], p_peak_mbar=p[k],
               p_peak_time_s=ts["t_s"][k], p_end_mbar=p[-1],
               melt_onset_s=m[f"melt_onset_s:{LAYER}"], layer_melted_s=m[f"layer_melted_s:{LAYER}"],
               melting_duration_s=m[f"melting_duration_s:{LAYER}"],
               holdup_max_kg=m.get("liquid_in_bed_max_kg", float("nan")),
               holdup_rise_max_Pa=m["holdup_pressure_rise_max_Pa"],
               shrinkage_max=m.get("shrinkage_max", 0.0),
               mass_closure=r.ledger["mass_closure_error"], energy_closure=r.ledger["energy_closure_error"],
               wall_s=time.perf_counter() - t0)
    hist = {int(t): float(np.interp(t, ts["t_s"], p)) for t in range(0, 1001, 100)}
    print(label, {k_: (round(v, 4) if isinstance(v, float) else v) for k_, v in row.items() if k_ != "overrides"},
          flush=True)
    return row, hist


def main(out_dir="benchmarks/results"):
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    rows, hists = [], {}
    row, hists["softening (scene defaults)"] = run("softening defaults", [SOFT, "solids.wax.softening={}"])
    rows.append(row)
    for key, values in SWEEP.items():
        for v in values:
            label = f"softening {key}={v}"
            row, h = run(label, [SOFT, f"solids.wax.softening={{{key}={v}}}"])
            rows.append(row)
            hists[label] = h
    for key, values in SWEEP_NO_LOAD.items():
        for v in values:
            label = f"softening load_exponent=0 {key}={v}"
            row, h = run(label, [SOFT, f"solids.wax.softening={{load_exponent=0.0, {key}={v}}}"])
            rows.append(row)
            hists[label] = h
    switches = []
    for T_l in (347.15, 337.15):
        liq = ["solids.wax.T_solidus_K=320.15", f"solids.wax.T_liquidus_K={T_l}"]
        for soft in (False, True):
            for lsh in (False, True):
                ov = list(liq)
                if soft:
                    ov += [SOFT, "solids.wax.softening={}"]
                if lsh:
                    ov += ["physics.liquid_solid_heat=true"]
                label = f"T_l={T_l} softening={'on' if soft else 'off'} liquid_solid_heat={'on' if lsh else 'off'}"
                row, h = run(label, ov)
                switches.append(row)
                hists[label] = h
    for T_l in (347.15, 337.15):
        label = f"T_l={T_l} softening load_exponent=0 liquid_solid_heat=on"
        row, h = run(label, ["solids.wax.T_solidus_K=320.15", f"solids.wax.T_liquidus_K={T_l}", SOFT,
                             "solids.wax.softening={load_exponent=0.0}", "physics.liquid_solid_heat=true"])
        switches.append(row)
        hists[label] = h
    all_rows = rows + switches
    with open(out / "bed1d_wax_softening.csv", "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(all_rows[0]))
        w.writeheader()
        for r in all_rows:
            w.writerow({k: (repr(float(v)) if isinstance(v, (float, np.floating)) else v) for k, v in r.items()})
    cols = ("p_peak_mbar", "p_peak_time_s", "p_end_mbar", "shrinkage_max", "melting_duration_s", "holdup_max_kg")
    lines = ["# Wax layer (§5.2) in the 1D bed: softening and liquid-solid heat", "",
             "Command: `PYTHONPATH=. python benchmarks/bed1d_wax_softening.py` (scene validation/cases/wax_bed.toml, "
             "120 cells). Experiment (Chew et al., thesis §5.2.2): base about 7 mbar, a rapid rise to a peak of "
             "about 30 mbar as the wax softens, a slow decline back to the base. Pressures at the probe, y = 0.05 m.",
             "", "## Sweep of each ASSUMED softening parameter (one at a time, the others at the scene defaults)", "",
             "| run | " + " | ".join(cols) + " |", "|---|" + "---|" * len(cols)]
    for r in rows:
        lines.append(f"| {r['label']} | " + " | ".join(f"{r[c]:.4g}" for c in cols) + " |")
    lines += ["", "## Switches (one run each, same 120 cells)", "",
              "| run | melting_duration_s | layer_melted_s | holdup_max_kg | p_base_mbar | p_peak_mbar | "
              "p_peak_time_s | energy_closure |", "|---|---|---|---|---|---|---|---|"]
    for r in switches:
        lines.append(f"| {r['label']} | {r['melting_duration_s']:.1f} | {r['layer_melted_s']:.1f} | "
                     f"{r['holdup_max_kg']:.4f} | {r['p_base_mbar']:.3f} | {r['p_peak_mbar']:.3f} | "
                     f"{r['p_peak_time_s']:.0f} | {r['energy_closure']:.1e} |")
    lines += ["", "## Probe pressure history [mbar] every 100 s", "",
              "| run | " + " | ".join(str(t) for t in range(0, 1001, 100)) + " |", "|---|" + "---|" * 11]
    for label, h in hists.items():
        lines.append(f"| {label} | " + " | ".join(f"{v:.2f}" for v in h.values()) + " |")
    (out / "bed1d_wax_softening.md").write_text("\n".join(lines) + "\n")
    return all_rows


if __name__ == "__main__":
    main(*sys.argv[1:])
