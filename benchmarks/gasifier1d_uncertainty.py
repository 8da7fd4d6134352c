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

ROOT = Path(__file__).resolve().parents[1]
SWEEP = ROOT / "validation" / "cases" / "sweeps" / "gasifier_uncertainty.toml"
RESULTS = ROOT / "benchmarks" / "results"
OUTPUTS = ("slag_tap_T_K", "bed_surface_m", "gas_T_exit_K", "gas_T_bottom_K", "slag_tap_kg_h",
           "holdup_liquid_kg", "X_exit_CO", "X_exit_H2", "X_exit_CO2", "X_exit_H2O", "X_exit_CH4", "X_exit_N2",
           "X_exit_O2")
#: thesis §6.4 (ref. 161): observed slag outlet temperature
OBSERVED_TAP_K, OBSERVED_TAP_UNC_K = 1638.0, 43.0


def load(folders: list[Path]) -> pd.DataFrame:
    frames = []
    for f in folders:
        t = pd.read_csv(f / "sweep.csv", keep_default_na=False, na_values=[""])
        t.insert(0, "sweep", f.name)
        frames.append(t)
    return pd.concat(frames, ignore_index=True)


def inputs_of(table: pd.DataFrame) -> list[str]:
    return [c for c in table.columns if c.startswith(("gasifier.", "geometry."))]


GEOMETRY_NAMES = {"geometry.size_m.0": "geometry.bottom_diameter_m", "geometry.size_m.1": "geometry.top_diameter_m",
                  "geometry.size_m.2": "geometry.height_m"}


def expand_geometry(table: pd.DataFrame) -> pd.DataFrame:
    """The shaft's array elements (``geometry.size_m.0`` ...) under the names of what they are."""
    return table.rename(columns=GEOMETRY_NAMES)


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
        scene_cells = load_scene(sweep.scene).numerics.gasifier_cells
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
    from scipy.stats import spearmanr

    from cdmelt.validation.plotting import figure, save

    table = expand_geometry(load(folders))
    inputs = inputs_of(table)
    n_all = len(table)
    done = table[table["status"] == "done"]
    steady = done[done["steady_converged"].astype(str) == "True"]
    failed = table[table["status"] == "failed"]
    RESULTS.mkdir(parents=True, exist_ok=True)
    keep = ["sweep", "label", *inputs, "status", "steady_converged", "wall_s", *OUTPUTS, "error"]
    table[[c for c in keep if c in table]].to_csv(RESULTS / "gasifier1d_uncertainty.csv", index=False)
    outs = [o for o in OUTPUTS if o in steady]
    bands = {o: np.percentile(steady[o].astype(float), [5, 50, 95]) for o in outs}
    rho = pd.DataFrame(index=inputs, columns=outs, dtype=float)
    pval = pd.DataFrame(index=inputs, columns=outs, dtype=float)
    for i in inputs:
        for o in outs:
            r = spearmanr(steady[i].astype(float), steady[o].astype(float))
            rho.loc[i, o], pval.loc[i, o] = r.statistic, r.pvalue
    sp = rho.copy()
    sp.columns = [f"rho_{o}" for o in outs]
    sp = sp.join(pval.rename(columns={o: f"p_{o}" for o in outs}))
    sp.index.name = "input"
    sp.to_csv(RESULTS / "gasifier1d_uncertainty_spearman.csv", float_format="%.4g")
    rank = rho["slag_tap_T_K"].abs().sort_values(ascending=False)
    ran = table[table["status"].isin(["done", "failed"])]
    stopped = (ran["status"] == "failed").astype(float)
    rho_stop = {i: spearmanr(ran[i].astype(float), stopped).statistic if stopped.any() else float("nan")
                for i in inputs}

    fig, (ax1, ax2) = figure(ncols=2)
    tap = steady["slag_tap_T_K"].astype(float)
    ax1.hist(tap, bins=16, color="0.5")
    lo, _med, hi = bands["slag_tap_T_K"]
    ax1.axvspan(lo, hi, color="C0", alpha=0.25, label=f"model 5-95 %: {lo:.0f}-{hi:.0f} K")
    ax1.axvspan(OBSERVED_TAP_K - OBSERVED_TAP_UNC_K, OBSERVED_TAP_K + OBSERVED_TAP_UNC_K, color="C3", alpha=0.25,
                label=f"observed {OBSERVED_TAP_K:.0f} +- {OBSERVED_TAP_UNC_K:.0f} K")
    ax1.set_xlabel("slag tap temperature [K]"), ax1.set_ylabel("cases"), ax1.legend(fontsize=7)
    show = [o for o in ("slag_tap_T_K", "bed_surface_m", "X_exit_CO", "X_exit_H2", "gas_T_exit_K") if o in outs]
    im = ax2.imshow(rho[show].to_numpy(dtype=float), cmap="RdBu_r", vmin=-1, vmax=1, aspect="auto")
    ax2.set_xticks(range(len(show)), [s.replace("_K", "").replace("X_exit_", "X ") for s in show], rotation=45,
                   fontsize=7, ha="right")
    ax2.set_yticks(range(len(inputs)), [i.split(".")[-1] for i in inputs], fontsize=7)
    for a in range(len(inputs)):
        for b, o in enumerate(show):
            ax2.text(b, a, f"{rho.loc[inputs[a], o]:.2f}", ha="center", va="center", fontsize=6)
    fig.colorbar(im, ax=ax2, label="Spearman rank correlation")
    save(fig, RESULTS, "gasifier1d_uncertainty.png")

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
    lines += ["", (f"Observed slag tap temperature: {OBSERVED_TAP_K:.0f} +- {OBSERVED_TAP_UNC_K:.0f} K (thesis §6.4, "
              f"ref. 161); the model's 5-95 % band is {lo:.0f}-{hi:.0f} K. "
              f"{(tap >= OBSERVED_TAP_K - OBSERVED_TAP_UNC_K).sum()} of {len(tap)} steady cases reach the "
              f"observed band's lower edge {OBSERVED_TAP_K - OBSERVED_TAP_UNC_K:.0f} K."), "",
              "## Ranking by |Spearman rho| with the tap temperature", "",
              ("Last column: rank correlation of the input with the case having stopped (1) or not (0), over "
              "all cases that ran."), "",
              "| input | rho tap T | p | rho bed height | rho X_CO | rho X_H2 | rho stopped |",
              "|---|---|---|---|---|---|---|"]
    for i in rank.index:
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
