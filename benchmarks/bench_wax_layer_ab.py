"""The wax layer's 500 s as a new user runs it, a committed revision against the working tree, in one session.

Each tree runs the README's command of its own day as written (its default threads): the old tree
``python -m validation.cases_wax_layer OUT --t-end T`` from a ``git archive`` of ``--old-rev`` (its top-level
packages on the path), the working tree ``python -m cdmelt.validation.cases_wax_layer OUT --t-end T`` (the
installed package). Each starts from an empty packing cache (``CDMELT_PACKING_CACHE``) and an empty numba
cache, so the pour and compaction and the compilation count as on a fresh machine; the two run one after the
other. Compared at every output row: the solid wax (difference over the initial wax), the probe pressure
(relative), and the time at which half the wax has melted; the wall times and the runs' own timers (fluid,
DEM, coupling, melting) side by side.

Usage::

    python benchmarks/bench_wax_layer_ab.py run ROOT --old-rev REV [--t-end 500]
    python benchmarks/bench_wax_layer_ab.py compare ROOT

``run`` writes ROOT/old, ROOT/new (the runs' folders), ROOT/walls.json and then what ``compare`` writes:
ROOT/wax_layer_ab.json and .md.
"""
from __future__ import annotations

import argparse
import json
import os
import shutil
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
TOLERANCE = {"solid_wax_of_initial": 0.005, "probe_relative": 0.02, "half_melted_s": 5.0}
"""The issue's tolerances against the old tree: solid wax within 0.5 % of the wax, probe pressure within 2 % at
every output, the half-melted time within 5 s."""


def run_tree(name: str, cwd: Path, module: str, out: Path, t_end_s: float, caches: Path) -> dict:
    shutil.rmtree(caches, ignore_errors=True)
    (caches / "numba").mkdir(parents=True)
    (caches / "packings").mkdir()
    env = {**os.environ, "NUMBA_CACHE_DIR": str(caches / "numba"), "CDMELT_PACKING_CACHE": str(caches / "packings"),
           "MPLBACKEND": "Agg"}
    cmd = [sys.executable, "-m", module, str(out), "--t-end", f"{t_end_s:g}"]
    t0 = time.perf_counter()
    with open(out.parent / f"{name}.log", "w") as log:
        rc = subprocess.run(cmd, cwd=cwd, env=env, stdout=log, stderr=subprocess.STDOUT).returncode
    return {"tree": name, "rc": rc, "wall_s": time.perf_counter() - t0, "command": " ".join(cmd[1:])}


def series(out: Path) -> dict:
    import pandas as pd
    ts = pd.read_csv(out / "run" / "timeseries.csv")
    wax = ts["solid_mass_wax_kg"].to_numpy()
    hit = np.flatnonzero(wax <= 0.5 * wax[0])
    summary = json.loads((out / "run" / "summary.json").read_text())
    return {"t_s": ts["t_s"].to_numpy(), "wax_kg": wax, "probe_Pa": ts["p_probe_Pa"].to_numpy(),
            "half_melted_s": float(ts["t_s"].to_numpy()[hit[0]]) if len(hit) else float("nan"),
            "timers_s": summary["timers_s"], "wall_run_s": summary["wall_time_s"],
            "threads": summary.get("threads"), "packing": summary.get("packing", {}),
            "unconverged_fluid_steps": summary.get("unconverged_fluid_steps")}


def compare(root: Path) -> dict:
    walls = {w["tree"]: w for w in json.loads((root / "walls.json").read_text())}
    old, new = series(root / "old"), series(root / "new")
    n = min(len(old["t_s"]), len(new["t_s"]))
    if not np.allclose(old["t_s"][:n], new["t_s"][:n]):
        raise SystemExit("the two runs' output times differ: not comparable")
    wax0 = old["wax_kg"][0]
    d_wax = float(np.max(np.abs(new["wax_kg"][:n] - old["wax_kg"][:n])) / wax0)
    flowing = np.abs(old["probe_Pa"][:n]) > 0  # the first row holds no flow yet
    d_probe = float(np.max(np.abs(new["probe_Pa"][:n] - old["probe_Pa"][:n])[flowing] / np.abs(old["probe_Pa"][:n])[flowing]))
    d_half = new["half_melted_s"] - old["half_melted_s"]
    stepping = {k: sum(v["timers_s"].values()) for k, v in (("old", old), ("new", new))}
    result = {
        "walls": walls, "threads": {"old": old["threads"], "new": new["threads"]},
        "timers_s": {"old": old["timers_s"], "new": new["timers_s"]},
        "run_wall_s": {"old": old["wall_run_s"], "new": new["wall_run_s"]},
        "stepping_s": stepping, "stepping_ratio_old_over_new": stepping["old"] / stepping["new"],
        "command_wall_ratio_old_over_new": walls["old"]["wall_s"] / walls["new"]["wall_s"],
        "outputs_compared": n, "solid_wax_max_difference_of_initial": d_wax,
        "probe_max_relative_difference": d_probe,
        "half_melted_s": {"old": old["half_melted_s"], "new": new["half_melted_s"], "difference": d_half},
        "unconverged_fluid_steps": {"old": old["unconverged_fluid_steps"], "new": new["unconverged_fluid_steps"]},
        "tolerance": TOLERANCE,
        "within_tolerance": {"solid_wax": d_wax <= TOLERANCE["solid_wax_of_initial"],
                             "probe": d_probe <= TOLERANCE["probe_relative"],
                             "half_melted": abs(d_half) <= TOLERANCE["half_melted_s"]},
    }
    t = result["timers_s"]
    lines = ["# The wax layer's 500 s, as a new user runs it: old tree against new (benchmarks/bench_wax_layer_ab.py)",
             "", "| | old | new | old / new |", "|---|---|---|---|",
             f"| the README's command, all of it [s] | {walls['old']['wall_s']:.0f} | {walls['new']['wall_s']:.0f} | "
             f"{result['command_wall_ratio_old_over_new']:.2f} |",
             f"| the run's own timers, summed (stepping) [s] | {stepping['old']:.0f} | {stepping['new']:.0f} | "
             f"{result['stepping_ratio_old_over_new']:.2f} |"]
    setup = {k: result["run_wall_s"][k] - stepping[k] for k in ("old", "new")}
    after = {k: walls[k]["wall_s"] - result["run_wall_s"][k] for k in ("old", "new")}
    result["pour_compaction_and_setup_s"], result["after_run_s"] = setup, after
    lines.append(f"| in the run before stepping: pour, compaction, setup [s] | {setup['old']:.0f} | {setup['new']:.0f} | "
                 f"{setup['old'] / setup['new']:.2f} |")
    lines.append(f"| after the run: the 1D reference, the figures [s] | {after['old']:.0f} | {after['new']:.0f} | "
                 f"{after['old'] / after['new']:.2f} |")
    for k in ("fluid", "dem", "coupling", "melt", "output"):
        if k in t["old"] and k in t["new"]:
            lines.append(f"| {k} [s] | {t['old'][k]:.0f} | {t['new'][k]:.0f} | {t['old'][k] / t['new'][k]:.2f} |")
    lines += [f"| threads | {old['threads'] or 'not recorded'} | {new['threads'] or 'not recorded'} | |", "",
              f"Commands: old `{walls['old']['command']}`, new `{walls['new']['command']}`; each from empty packing "
              "and numba caches, one after the other.", "",
              f"Against the old tree at each of {n} outputs: solid wax within {100 * d_wax:.3f} % of the initial wax "
              f"(tolerance 0.5 %), probe pressure within {100 * d_probe:.2f} % at the {int(flowing.sum())} with flow "
              f"(tolerance 2 %); half the wax melted at {old['half_melted_s']:g} s (old) and "
              f"{new['half_melted_s']:g} s (new), {d_half:+g} s (tolerance 5 s).",
              ""]
    (root / "wax_layer_ab.json").write_text(json.dumps(result, indent=1, default=float))
    (root / "wax_layer_ab.md").write_text("\n".join(lines))
    print("\n".join(lines))
    return result


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("action", choices=("run", "compare"))
    ap.add_argument("root", type=Path)
    ap.add_argument("--old-rev")
    ap.add_argument("--t-end", type=float, default=500.0)
    args = ap.parse_args(argv)
    if args.action == "run":
        if not args.old_rev:
            ap.error("run needs --old-rev")
        args.root.mkdir(parents=True, exist_ok=True)
        old_tree = args.root / "old_tree"
        shutil.rmtree(old_tree, ignore_errors=True)
        old_tree.mkdir()
        archive = subprocess.run(["git", "archive", args.old_rev], cwd=ROOT, check=True, capture_output=True).stdout
        subprocess.run(["tar", "-x", "-C", str(old_tree)], input=archive, check=True)
        walls = [run_tree("old", old_tree, "validation.cases_wax_layer", (args.root / "old").resolve(), args.t_end,
                          args.root / "cache_old"),
                 run_tree("new", args.root.resolve(), "cdmelt.validation.cases_wax_layer", (args.root / "new").resolve(),
                          args.t_end, args.root / "cache_new")]
        for w in walls:
            w["old_rev" if w["tree"] == "old" else "new_rev"] = args.old_rev if w["tree"] == "old" else "working tree"
        (args.root / "walls.json").write_text(json.dumps(walls, indent=1))
        if any(w["rc"] != 0 for w in walls):
            raise SystemExit(f"a run failed: {walls} (logs in {args.root})")
    compare(args.root)


if __name__ == "__main__":
    main()
