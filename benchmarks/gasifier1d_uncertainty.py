"""Uncertainty of the 1D gasifier's ASSUMED inputs: the Latin-hypercube sweep
``validation/cases/sweeps/gasifier_uncertainty.toml`` run by ``cdmelt sweep``, then its 5-95 % bands and the
Spearman rank correlation of every input with every output.

    PYTHONPATH=. python benchmarks/gasifier1d_uncertainty.py run OUT_DIR [--workers 2] [SWEEP_FILE ...]
    PYTHONPATH=. python benchmarks/gasifier1d_uncertainty.py analyse OUT_DIR [OUT_DIR ...]

``run`` is ``cdmelt sweep SWEEP_FILE --out OUT_DIR/<stem>`` for each sweep file (default: the one above),
then ``analyse`` of those folders. ``analyse`` pools the ``sweep.csv`` of the folders (each a complete
sample, so their union is one random sample), keeps the cases whose steady state was reached, and writes
``benchmarks/results/gasifier1d_uncertainty.{md,csv,png}`` and ``gasifier1d_uncertainty_spearman.csv``.
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd

from cdmelt.validation.uncertainty import GEOMETRY_NAMES, OUTPUTS, chart, load, observed_tap, ranking, summarise

ROOT = Path(__file__).resolve().parents[1]
SWEEP = ROOT / "validation" / "cases" / "sweeps" / "gasifier_uncertainty.toml"
RESULTS = ROOT / "benchmarks" / "results"


def ranges_table(sweep_file: Path) -> list[str]:
    import tomllib

    ranges = tomllib.loads(sweep_file.read_text())["sample"]["ranges"]
    rows = ["| input | low | high | distribution |", "|---|---|---|---|"]
    for k, v in ranges.items():
        rows.append(f"| {GEOMETRY_NAMES.get(k, k)} | {v[0]:g} | {v[1]:g} | "
                    f"{'log-uniform' if len(v) > 2 and v[2] == 'log' else 'uniform'} |")
    return rows


def _wall_range(table) -> str:
    walls = pd.to_numeric(table.loc[table["status"].isin(["done", "failed"]), "wall_s"], errors="coerce").dropna()
    return f"{walls.min():.0f}-{walls.max():.0f}" if len(walls) else "?"


def cells_of(sweep_stems: list[str]) -> set[int]:
    """The 1D gasifier's cell counts the cases of these sweeps ran at (``numerics.gasifier_cells``; the
    scene's when no case sets it)."""
    from cdmelt.sweep import load_sweep
    from cdmelt.toolkit.scene import load_scene

    cells = set()
    for stem in sweep_stems:
        sweep = load_sweep(SWEEP.parent / f"{stem}.toml")
        scene_cells = load_scene(sweep.scene_path).numerics.gasifier_cells
        for c in sweep.cases:
            set_here = [o.split("=", 1)[1] for o in c.overrides if o.startswith("numerics.gasifier_cells=")]
            cells.add(int(set_here[-1]) if set_here else scene_cells)
    return cells


def discretisation_note(sweep_stems: list[str], band_width_K: float) -> str:
    """What the grid study (gasifier1d_grid_steady.csv, blast over 0.1 m) says of the cases' cell count."""
    grid = pd.read_csv(RESULTS / "gasifier1d_grid_steady.csv", comment="#")
    g = grid[grid["blast_height_m"] == 0.1].set_index("n_cells")
    cells = cells_of(sweep_stems)
    n = sorted(g.index)
    taps = " / ".join(f"{g.loc[k, 'tap_T_K']:.1f}" for k in n)
    text = (f"The cases run at {', '.join(map(str, sorted(cells)))} cells. The grid study "
            f"(`gasifier1d_grid_steady.csv`, steady states at {' / '.join(map(str, n))} cells) gives the tap "
            f"temperature {taps} K.")
    if len(n) >= 3:
        d1 = g.loc[n[-2], "tap_T_K"] - g.loc[n[-3], "tap_T_K"]
        d2 = g.loc[n[-1], "tap_T_K"] - g.loc[n[-2], "tap_T_K"]
        if d1 * d2 > 0 and abs(d2) < abs(d1):
            order = math.log2(abs(d1 / d2))
            text += (f" Over the finest three the differences are {d1:+.1f} and {d2:+.1f} K, an observed order of "
                     f"{order:.2f}: too low for a Richardson estimate to bound the error.")
        else:
            text += f" Over the finest three the differences ({d1:+.1f}, {d2:+.1f} K) show no order."
    for k in sorted(cells):
        if k in g.index and k != n[-1]:
            off = g.loc[k, "tap_T_K"] - g.loc[n[-1], "tap_T_K"]
            text += (f" At {k} cells the tap is {off:+.1f} K from the {n[-1]}-cell one ({100 * abs(off) / band_width_K:.0f} "
                     f"% of the 5-95 % band's width of {band_width_K:.0f} K).")
    return text + " The bands are those of the model at that resolution, not of the converged physics."


def analyse(folders: list[Path], wall_s: float | None = None, command: str = "", note: str = "") -> str:
    s = summarise(load(folders))
    table, inputs, done, steady, failed = s.table, s.inputs, s.done, s.steady, s.failed
    bands, rho, pval, rho_stop = s.bands, s.rho, s.pval, s.rho_stopped
    n_all = len(table)
    RESULTS.mkdir(parents=True, exist_ok=True)
    keep = ["sweep", "label", *inputs, "status", "steady_converged", "wall_s", *OUTPUTS, "error"]
    table[[c for c in keep if c in table]].to_csv(RESULTS / "gasifier1d_uncertainty.csv", index=False)
    outs = list(bands)
    sp = rho.copy()
    sp.columns = [f"rho_{o}" for o in outs]
    sp = sp.join(pval.rename(columns={o: f"p_{o}" for o in outs}))
    sp.index.name = "input"
    sp.to_csv(RESULTS / "gasifier1d_uncertainty_spearman.csv", float_format="%.4g")
    rank = ranking(s)
    chart(s, RESULTS, "gasifier1d_uncertainty.png")
    tap = steady["slag_tap_T_K"].astype(float)
    lo, _med, hi = bands["slag_tap_T_K"]

    lines = ["# 1D gasifier: uncertainty of the ASSUMED inputs (Latin hypercube, steady states)", ""]
    if command:
        lines += ["Command (on the shared 2-core machine, under load from other jobs):", "", f"    {command}", ""]
    if note:
        lines += [note, ""]
    lines += [f"Sweep files: {', '.join(sorted(set(table['sweep'])))} (`validation/cases/sweeps/`); "
              f"{n_all} cases, {len(done)} ran to the end, {len(steady)} reached the steady state (window "
              f"criterion), {len(failed)} stopped with a diagnostic, {len(done) - len(steady)} not settled, "
              f"{n_all - len(done) - len(failed)} not run. "
              "Bands and correlations are over the steady cases only, so they are conditional on the case reaching "
              "a steady state."
              + (f" Wall time of the sweep: {wall_s:.0f} s." if wall_s else ""), "",
              (f"This sample has {len(steady)} steady cases; a finished case took "
              f"{_wall_range(table)} s of wall on the shared machine. With "
              f"{len(steady)} samples a Spearman |rho| above about {1.96 / np.sqrt(max(len(steady) - 1, 1)):.2f} "
              "differs from zero at p = 0.05; the p-values are in `gasifier1d_uncertainty_spearman.csv`."), "",
              "## Ranges sampled (ours: the thesis gives none of these values)", "", *ranges_table(SWEEP), "",
              "## Bands (5 %, median, 95 %)", "", "| output | 5 % | median | 95 % |", "|---|---|---|---|"]
    for o in outs:
        b = bands[o]
        lines.append(f"| {o} | {b[0]:.4g} | {b[1]:.4g} | {b[2]:.4g} |")
    obs = observed_tap()
    lines += ["", (f"Observed slag tap temperature: {obs.value:.0f} +- {obs.uncertainty:.0f} K (thesis §6.4, "
              f"ref. 161); the model's 5-95 % band is {lo:.0f}-{hi:.0f} K. "
              f"{(tap >= obs.value - obs.uncertainty).sum()} of {len(tap)} steady cases reach the "
              f"observed band's lower edge {obs.value - obs.uncertainty:.0f} K."), "",
              "## Ranking by |Spearman rho| with the tap temperature", "",
              ("Last column: rank correlation of the input with the case having stopped (1) or not (0), over "
              "all cases that ran."), "",
              "| input | rho tap T | p | rho bed height | rho X_CO | rho X_H2 | rho stopped |",
              "|---|---|---|---|---|---|---|"]
    for i in rank:
        lines.append(f"| {i} | {rho.loc[i, 'slag_tap_T_K']:+.2f} | {pval.loc[i, 'slag_tap_T_K']:.2g} | "
                     f"{rho.loc[i, 'bed_surface_m']:+.2f} | {rho.loc[i, 'X_exit_CO']:+.2f} | "
                     f"{rho.loc[i, 'X_exit_H2']:+.2f} | {rho_stop[i]:+.2f} |")
    if len(failed):
        lines += ["", "## Cases that stopped", ""]
        lines += [f"- {r['label']}: {r['error']}" for _, r in failed.iterrows()]
    lines += ["", "## Discretisation error (not part of the band)", "",
              discretisation_note(sorted(set(table["sweep"])), hi - lo), ""]
    text = "\n".join(lines)
    (RESULTS / "gasifier1d_uncertainty.md").write_text(text)
    return text


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("action", choices=("run", "analyse"))
    p.add_argument("out")
    p.add_argument("more", nargs="*", help="run: sweep files (default: the study's); analyse: more folders")
    p.add_argument("--workers", type=int, default=None)
    p.add_argument("--wall-s", type=float, default=None, help="analyse: the sweep's wall time, for the report")
    p.add_argument("--command", default="", help="analyse: the command that made the folders, for the report")
    p.add_argument("--note", default="", help="analyse: a paragraph for the report (how the sweep ended)")
    args = p.parse_args(argv)
    sys.path.insert(0, str(ROOT))
    out = Path(args.out)
    if args.action == "analyse":
        print(analyse([out, *map(Path, args.more)], args.wall_s, args.command, args.note))
        return 0
    from cdmelt.sweep import run_sweep

    files = [Path(f) for f in args.more] or [SWEEP]
    t0 = time.perf_counter()
    folders = []
    for f in files:
        folders.append(out / f.stem)
        print(run_sweep(f, folders[-1], workers=args.workers).summary_line())
    wall = time.perf_counter() - t0
    command = "PYTHONPATH=. python benchmarks/gasifier1d_uncertainty.py run OUT_DIR" + (
        f" --workers {args.workers}" if args.workers else "")
    print(analyse(folders, wall, command))
    return 0


if __name__ == "__main__":
    sys.exit(main())
