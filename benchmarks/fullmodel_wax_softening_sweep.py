"""Wax layer of §5.2 in the full model with softening on, one run per ASSUMED parameter setting: a table and chart.

Reads a folder of ``cdmelt sweep validation/cases/sweeps/wax_full_softening.toml --out DIR`` (its ``sweep.csv``
and each case's ``timeseries.csv``) and writes ``OUT.md``, ``OUT.csv`` (the figures of each case:
base, peak height and time, melting times, shrinkage, `fullmodel_wax_softening.figures`) and ``OUT.png`` (the
probe pressure of every case against time, with the experiment's base and peak of data/stated_results.csv).
Run:

``PYTHONPATH=. python benchmarks/fullmodel_wax_softening_sweep.py DIR [--out benchmarks/results/fullmodel_wax_softening_sweep]``
"""

from __future__ import annotations

import argparse
import csv
from pathlib import Path

from cdmelt.toolkit import refdata
from fullmodel_wax_softening import BASE_KEY, PEAK_KEY, ROOT, figures, series

COLUMNS = ("p_base_mbar", "p_peak_mbar", "p_peak_time_s", "p_end_mbar", "half_melted_s", "wax_end_kg",
           "shrinkage_max", "shrinkage_mean_max", "load_mean_start_Pa")


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("sweep_dir")
    ap.add_argument("--out", default=str(ROOT / "benchmarks" / "results" / "fullmodel_wax_softening_sweep"))
    args = ap.parse_args(argv)
    sweep_dir, out = Path(args.sweep_dir), Path(args.out)
    with open(sweep_dir / "sweep.csv") as f:
        cases = [r for r in csv.DictReader(f)]
    rows, histories = [], {}
    for case in cases:
        if case["status"] != "done":
            rows.append({"label": case["label"], "status": case["status"]})
            continue
        ts = series(sweep_dir / case["label"])
        histories[case["label"]] = ts
        rows.append({"label": case["label"], "status": "done", "wall_s": float(case["wall_s"]),
                     **figures(ts, float(ts["t_s"][-1]))})
    out.parent.mkdir(parents=True, exist_ok=True)
    fields = ["label", "status", "wall_s"] + list(COLUMNS)
    with open(out.with_suffix(".csv"), "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=fields, extrasaction="ignore")
        w.writeheader()
        w.writerows(rows)
    base, peak = refdata.stated(BASE_KEY).value, refdata.stated(PEAK_KEY).value
    lines = [f"| run | {' | '.join(COLUMNS)} | wall [s] |", "|" + "---|" * (len(COLUMNS) + 2)]
    for r in rows:
        cells = [f"{r[c]:.4g}" if isinstance(r.get(c), float) else "–" for c in COLUMNS]
        lines.append(f"| {r['label']} | {' | '.join(cells)} | {r.get('wall_s', float('nan')):.0f} |")
    out.with_suffix(".md").write_text(
        "# Wax layer (§5.2), full model, softening on: one run per ASSUMED parameter setting\n\n"
        f"Command: `cdmelt sweep validation/cases/sweeps/wax_full_softening.toml --out DIR --workers 2 --threads 1`, "
        f"then `python benchmarks/fullmodel_wax_softening_sweep.py DIR`. Experiment (thesis §5.2.2): base about "
        f"{base:g} mbar, peak about {peak:g} mbar. Not tuned.\n\n" + "\n".join(lines) + "\n")
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(7, 4))
    for label, ts in histories.items():
        ax.plot(ts["t_s"], ts["p_probe_Pa"] / 100.0, label=label)
    ax.axhline(base, color="k", ls=":", lw=0.8, label="experiment, base")
    ax.axhline(peak, color="k", ls="--", lw=0.8, label="experiment, peak")
    ax.set_xlabel("t [s]"), ax.set_ylabel("pressure at y = 0.05 m [mbar]"), ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(out.with_suffix(".png"), dpi=120)
    print(out.with_suffix(".md").read_text())


if __name__ == "__main__":
    main()
