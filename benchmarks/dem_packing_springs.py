"""S1-S3 coarse-graining equivalence against the spring stiffness (thesis §5.3).

With the thesis's springs (Table 5.1: glass 6000, wax 1500, glass-wall 2000 N/m) the
weight of the 0.56 m column compresses the particle bed S1 more, relative to the
particle size, than the parcel bed S3 (Sakai scale K_pa = N_p K: the same overlap
per constituent weight, about N_p^(2/3) less relative shortening in a deep bed;
tests/test_dem_packing_io.py, the stack test). This script measures how the S2/S3
deviations from S1 shrink when every spring is multiplied by a factor at the same
DEM step (1e-4 s; the scenes' own check allows up to 8.3x: at 8x, 5.09 steps per
wax-wax collision).

Run one factor (each bed is saved as NAME.npz in OUT, with its layer structure and
contact statistics in OUT/packing_S123.json; S1 takes 20-60 min on one thread):

    PYTHONPATH=. python benchmarks/dem_packing_springs.py run 8 OUT [--seed 0]

Analyse saved beds (any number of OUT folders, each with packing_S1.npz and S2/S3), print
a table of heights and deviations, write a CSV and a plot:

    PYTHONPATH=. python benchmarks/dem_packing_springs.py analyse OUT1 OUT8 ... \
        --csv benchmarks/results/dem_packing_springs.csv --png benchmarks/results/dem_packing_springs.png \
        --json benchmarks/results/dem_packing_springs.json
"""

from __future__ import annotations

import argparse
import csv
import json
import math
from pathlib import Path

import numba

from cdmelt.fullmodel.dem import packing as pk

SCENES = ("packing_S1", "packing_S2", "packing_S3")
HEIGHTS = ("glass/wax", "wax/glass", "top")


def analyse(folder):
    """Layer structure and contact statistics of the three saved beds of one folder."""
    rows = {}
    for name in SCENES:
        path = Path(folder) / f"{name}.npz"
        if name != "packing_S1" and not path.exists():  # a folder may hold S1 and only one of S2/S3
            continue
        p, meta, extra = pk.load_packing(path)
        layer = extra["layer"]
        res = pk.layer_structure(p, layer, math.pi * 0.15**2)
        res.update(pk.contact_statistics(p))
        # beds saved by run_s123 before it recorded them (and by the study's probe, which named the factor
        # 'factor') were made with seed 0, the thesis's springs and the scenes' 1e-4 s step unless their
        # metadata says otherwise
        res.update({"spring_factor": meta.get("spring_factor", meta.get("factor", 1.0)), "seed": meta.get("seed", 0),
                    "dt_s": meta.get("dt_s", 1e-4), "law": meta.get("law", "coulomb"), "simulated_s": meta["simulated_s"]})
        rows[name] = res
    return rows


def table(analysed):
    """One row per folder and set-up of {folder: analyse(folder)}: heights [m], deviation from S1 [%],
    solid fractions, overlaps."""
    out = []
    for folder, rows in analysed.items():
        ref = rows["packing_S1"]
        ref_h = ref["interfaces_m"] + [ref["top_m"]]
        for name in rows:
            r = rows[name]
            h = r["interfaces_m"] + [r["top_m"]]
            row = {"folder": str(folder), "scene": name, "spring_factor": r["spring_factor"], "seed": r["seed"],
                   "dt_s": r["dt_s"], "law": r["law"], "simulated_s": r["simulated_s"]}
            for label, v, v1 in zip(HEIGHTS, h, ref_h):
                row[f"{label}_m"] = v
                row[f"{label}_vs_S1_pct"] = 100.0 * (v / v1 - 1.0)
            for label, v in zip(("glass/wax", "wax/glass"), r["crossings_m"]):
                row[f"{label}_crossing_m"] = v
            row["solid_volume_vs_S1_pct"] = 100.0 * (sum(r["solid_volume_m3"]) / sum(ref["solid_volume_m3"]) - 1.0)
            for k, f in enumerate(r["solid_fraction"]):
                row[f"phi_layer{k}"] = f
            row["mean_overlap_over_radius_pct"] = 100.0 * r["mean_overlap_over_radius"]
            row["max_overlap_over_radius_pct"] = 100.0 * r["max_overlap_over_radius"]
            row["coordination"] = r["coordination"]
            out.append(row)
    return out


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = parser.add_subparsers(dest="mode", required=True)
    run = sub.add_parser("run")
    run.add_argument("factor", type=float)
    run.add_argument("out", type=Path)
    run.add_argument("--seed", type=int, default=0)
    ana = sub.add_parser("analyse")
    ana.add_argument("folders", nargs="+", type=Path)
    ana.add_argument("--csv", type=Path)
    ana.add_argument("--png", type=Path)
    ana.add_argument("--json", type=Path, help="write {folder: {scene: layer structure and contacts}} here")
    args = parser.parse_args()
    if args.mode == "run":
        numba.set_num_threads(1)
        args.out.mkdir(parents=True, exist_ok=True)
        pk.run_s123(args.out / "packing_S123.json", seed=args.seed, packing_dir=args.out, spring_factor=args.factor)
        return
    analysed = {str(f): analyse(f) for f in args.folders}
    rows = table(analysed)
    if args.json:
        args.json.write_text(json.dumps(analysed, indent=1))
    for r in rows:
        print(f"x{r['spring_factor']:g} seed {r['seed']} dt {r['dt_s']:g} s {r['law']} {r['scene']}: "
              + " / ".join(f"{r[f'{h}_m']:.4f} m ({r[f'{h}_vs_S1_pct']:+.1f} %)" for h in HEIGHTS)
              + f"; phi {r['phi_layer0']:.3f}/{r['phi_layer1']:.3f}/{r['phi_layer2']:.3f}"
              + f"; overlap mean {r['mean_overlap_over_radius_pct']:.2f} % max {r['max_overlap_over_radius_pct']:.1f} %"
              + f" of r; coordination {r['coordination']:.2f}; {r['simulated_s']:.1f} s")
    if args.csv:
        with open(args.csv, "w", newline="") as f:
            writer = csv.DictWriter(f, fieldnames=list(rows[0]))
            writer.writeheader()
            writer.writerows(rows)
    if args.png:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
        fig, axes = plt.subplots(1, 3, figsize=(11, 3.4), sharey=True)
        for ax, h in zip(axes, HEIGHTS):
            for name, marker in (("packing_S2", "s"), ("packing_S3", "o")):
                for law, fill in (("coulomb", None), ("history", "none")):  # hollow: the history law
                    pts = [(r["spring_factor"], r[f"{h}_vs_S1_pct"]) for r in rows if r["scene"] == name and r["law"] == law]
                    if pts:
                        ax.plot([p[0] for p in pts], [p[1] for p in pts], marker, ls="none", mfc=fill,
                                color="C0" if name == "packing_S2" else "C1", label=f"{name[-2:]}, {law}")
            ax.axhline(5.0, color="r", lw=0.8, ls="--")
            ax.axhline(-5.0, color="r", lw=0.8, ls="--")
            ax.set_xscale("log", base=2)
            ax.set_xlabel("spring factor (x Table 5.1)")
            ax.set_title(f"{h} height vs S1")
        axes[0].set_ylabel("deviation from S1 [%]")
        fig.suptitle("S2, S3 against S1: interfaces as equal-volume dividing surfaces, all seeds", fontsize=10)
        axes[0].legend()
        fig.tight_layout()
        fig.savefig(args.png, dpi=120)
    print(json.dumps({"rows": len(rows)}))


if __name__ == "__main__":
    main()
