"""Whole-run speed of the floating ice bed, the working tree against a committed revision, in one session.

Each run is its own process: ``fullmodel.driver.run_scene`` on validation/cases/ice_bed_floating.toml
for a 1 s warm-up (numba's kernels loaded or compiled), then from t = 0 to ``--t-end``, timed (wall,
process CPU, the driver's timers). The old tree is ``git archive`` of ``--old-rev`` in a scratch folder
with its own numba cache; the pairs alternate which tree runs first. Each run also reports the SHA-256
of its time series without the wall-time columns, so the two trees' results are compared byte for byte.
Each tree is imported as ``cdmelt`` through a folder of links laid out as the installed package
(pyproject's ``package-dir``), with ``python -P``, so that an editable install of another checkout
does not supply ``cdmelt.fullmodel`` and the rest.

Usage::

    PYTHONPATH=. python benchmarks/bench_fullmodel_ab.py --old-rev REV [--t-end 5] [--pairs 4] [--threads 1]
                                                          [--set KEY=VALUE ...]

``--set`` gives the new tree's runs scene overrides (e.g. ``numerics.fluid_algorithm=simple`` with
``--old-rev HEAD``: one setting against another on the same code); their series then differ by what the
setting changes, and the summary gives the packed-bed mass of both at the end.

prints one JSON line per run and a summary line (ratios old/new of CPU, wall and fluid time per pair).
"""

from __future__ import annotations

import argparse
import csv
import hashlib
import json
import os
import subprocess
import sys
import tempfile
import time
import tomllib
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
WALL_COLUMNS = ("wall_fluid_s", "wall_dem_s", "wall_coupling_s", "wall_melt_s", "dem_time_fraction")


def child(t_end_s: float, out: Path, overrides: tuple[str, ...] = ()) -> None:
    """The timed run of one tree (imports from the tree on PYTHONPATH) with scene ``overrides``; prints its
    JSON line."""
    from cdmelt import fullmodel
    from cdmelt.fullmodel.driver import run_scene
    from cdmelt.toolkit.scene import load_scene
    try:
        from cdmelt.toolkit.blas import openblas_cores
    except ImportError:  # an old tree without it
        def openblas_cores():
            return None

    bed = Path("validation/cases/ice_bed_floating.toml")
    run_scene(load_scene(bed, ["numerics.t_end_s=1"]), out / "warm", progress=False)
    scene = load_scene(bed, [f"numerics.t_end_s={t_end_s}", *overrides])
    t0, c0 = time.perf_counter(), time.process_time()
    summary = run_scene(scene, out / "run", progress=False)
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    with open(out / "run" / "timeseries.csv") as fh:
        rows = [[v for k, v in row.items() if k not in WALL_COLUMNS] for row in csv.DictReader(fh)]
    print(json.dumps({"fullmodel_from": str(Path(fullmodel.__file__).resolve().parent), "wall_s": wall, "cpu_s": cpu,
                      "timers_s": summary["timers_s"], "overrides": list(overrides),
                      "packed_bed_mass_final_kg": summary["metrics"]["packed_bed_mass_final_kg"],
                      "particles_final": summary["metrics"]["particles_final"], "openblas_cores": openblas_cores(),
                      "series_sha256": hashlib.sha256(json.dumps(rows).encode()).hexdigest()}))


def package_links(tree: Path, dest: Path) -> Path:
    """A folder under ``dest`` holding ``cdmelt`` as installed from ``tree``: links to tree/cdmelt's entries and,
    for each ``cdmelt.X`` of pyproject's package-dir, cdmelt/X to its folder; returns the folder (for PYTHONPATH)."""
    package_dir = tomllib.loads((tree / "pyproject.toml").read_text())["tool"]["setuptools"]["package-dir"]
    pkg = dest / "cdmelt"
    pkg.mkdir(parents=True)
    for entry in (tree / package_dir["cdmelt"]).iterdir():
        (pkg / entry.name).symlink_to(entry)
    for name, folder in package_dir.items():
        if name.count(".") == 1:
            (pkg / name.split(".")[1]).symlink_to(tree / folder)
    return dest


def run_tree(tree: Path, root: Path, cache: Path, t_end_s: float, threads: int, overrides: tuple[str, ...] = ()) -> dict:
    env = {**os.environ, "PYTHONPATH": str(root), "NUMBA_CACHE_DIR": str(cache), "MPLBACKEND": "Agg",
           "NUMBA_NUM_THREADS": str(threads)}
    with tempfile.TemporaryDirectory() as out:
        code = f"import sys; sys.path.insert(0, {str(Path(__file__).parent)!r}); import bench_fullmodel_ab as b; " \
               f"b.child({t_end_s!r}, __import__('pathlib').Path({out!r}), {tuple(overrides)!r})"
        res = subprocess.run([sys.executable, "-P", "-c", code], cwd=tree, env=env, check=True, capture_output=True,
                             text=True)
    return json.loads(res.stdout.strip().splitlines()[-1])


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--old-rev", required=True)
    ap.add_argument("--t-end", type=float, default=5.0)
    ap.add_argument("--pairs", type=int, default=4)
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--set", nargs="*", default=[], metavar="KEY=VALUE", help="scene overrides of the new tree's runs")
    args = ap.parse_args(argv)
    with tempfile.TemporaryDirectory() as tmp:
        old = Path(tmp) / "old"
        old.mkdir()
        archive = subprocess.run(["git", "archive", args.old_rev], cwd=ROOT, check=True, capture_output=True).stdout
        subprocess.run(["tar", "-x", "-C", str(old)], input=archive, check=True)
        trees = {"old": (old, package_links(old, Path(tmp) / "old_root"), Path(tmp) / "old_cache"),
                 "new": (ROOT, package_links(ROOT, Path(tmp) / "new_root"), ROOT / ".numba_cache")}
        pairs = []
        for k in range(args.pairs):
            order = ("old", "new") if k % 2 == 0 else ("new", "old")
            pair = {}
            for name in order:
                pair[name] = run_tree(*trees[name], args.t_end, args.threads, tuple(args.set) if name == "new" else ())
                print(json.dumps({"pair": k, "tree": name, **pair[name]}), flush=True)
            pairs.append(pair)
    ratio = {key: [p["old"][key] / p["new"][key] for p in pairs] for key in ("cpu_s", "wall_s")}
    ratio["fluid_s"] = [p["old"]["timers_s"]["fluid"] / p["new"]["timers_s"]["fluid"] for p in pairs]
    out = {"old_rev": args.old_rev, "t_end_s": args.t_end, "threads": args.threads, "pairs": args.pairs,
           "new_overrides": args.set, "ratio_old_over_new": ratio,
           "packed_bed_mass_final_kg": {name: [p[name].get("packed_bed_mass_final_kg") for p in pairs]
                                        for name in ("old", "new")},
           "series_identical": all(p["old"]["series_sha256"] == p["new"]["series_sha256"] for p in pairs)}
    print(json.dumps(out))
    return out


if __name__ == "__main__":
    main()
