"""Are the full model's results the same on another machine? The floating ice bed under each OpenBLAS kernel set.

Runs of ``fullmodel.driver.run_scene`` on validation/cases/ice_bed_floating.toml to ``--t-end`` (60 s), one
thread, each in its own process with one environment: as this process has it, with ``OPENBLAS_CORETYPE``
unset (the kernels OpenBLAS picks for this CPU), forced to each of ``--cores``, and with numba compiling for a
generic x86-64 CPU (``NUMBA_CPU_NAME=generic``, its own cache). Each reports the OpenBLAS cores it ran
(`toolkit.blas.openblas_cores`), the packed-bed mass and parcels at the end and the SHA-256 of its time series
without the wall-time columns. Runs whose hashes agree repeat each other bit for bit.

Usage::

    PYTHONPATH=. python benchmarks/reproducibility_openblas.py [--t-end 60] [--cores HASWELL SKYLAKEX SANDYBRIDGE]

writes benchmarks/results/reproducibility_openblas.{json,md}.
"""
from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
RESULTS = ROOT / "benchmarks" / "results"
CHILD = r"""
import csv, hashlib, json, sys, tempfile, time
from pathlib import Path
import numba
from cdmelt.fullmodel.driver import run_scene
from cdmelt.toolkit.blas import openblas_cores
from cdmelt.toolkit.scene import load_scene
numba.set_num_threads(1)
with tempfile.TemporaryDirectory() as tmp:
    t0 = time.perf_counter()
    s = run_scene(load_scene(Path("validation/cases/ice_bed_floating.toml"), [f"numerics.t_end_s={sys.argv[1]}"]),
                  Path(tmp) / "run", progress=False)
    wall = time.perf_counter() - t0
    rows = [[v for k, v in r.items() if not k.startswith("wall") and k != "dem_time_fraction"]
            for r in csv.DictReader(open(Path(tmp) / "run" / "timeseries.csv"))]
print(json.dumps({"openblas_cores": openblas_cores(), "mass_kg": s["metrics"]["packed_bed_mass_final_kg"],
                  "parcels": s["metrics"]["particles_final"], "wall_s": wall,
                  "series_sha256": hashlib.sha256(json.dumps(rows).encode()).hexdigest()}))
"""


def run(label: str, env: dict, t_end_s: float) -> dict:
    res = subprocess.run([sys.executable, "-c", CHILD, str(t_end_s)], cwd=ROOT, env=env, capture_output=True,
                         text=True, check=True)
    out = {"label": label, "OPENBLAS_CORETYPE": env.get("OPENBLAS_CORETYPE"),
           "NUMBA_CPU_NAME": env.get("NUMBA_CPU_NAME"), **json.loads(res.stdout.strip().splitlines()[-1])}
    print(json.dumps(out), flush=True)
    return out


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--t-end", type=float, default=60.0)
    ap.add_argument("--cores", nargs="+", default=["HASWELL", "SKYLAKEX", "SANDYBRIDGE"])
    args = ap.parse_args(argv)
    base = {**os.environ, "PYTHONPATH": str(ROOT)}
    unset = {k: v for k, v in base.items() if k != "OPENBLAS_CORETYPE"}
    rows = [run("as this process's environment has it", base, args.t_end),
            run("OPENBLAS_CORETYPE unset (the CPU's own kernels)", unset, args.t_end)]
    rows += [run(f"OPENBLAS_CORETYPE={c}", {**unset, "OPENBLAS_CORETYPE": c}, args.t_end) for c in args.cores]
    with tempfile.TemporaryDirectory() as cache:
        rows.append(run("numba for a generic x86-64 CPU (NUMBA_CPU_NAME=generic)",
                        {**base, "NUMBA_CPU_NAME": "generic", "NUMBA_CACHE_DIR": cache}, args.t_end))
    groups = {}
    for r in rows:
        groups.setdefault(r["series_sha256"], []).append(r["label"])
    RESULTS.mkdir(exist_ok=True)
    (RESULTS / "reproducibility_openblas.json").write_text(json.dumps({"t_end_s": args.t_end, "runs": rows}, indent=1))
    lines = ["# The floating ice bed under each OpenBLAS kernel set (benchmarks/reproducibility_openblas.py)", "",
             f"Command: `PYTHONPATH=. python benchmarks/reproducibility_openblas.py --t-end {args.t_end:g} --cores "
             f"{' '.join(args.cores)}`; one thread, each run its own process.", "",
             "| run | OpenBLAS cores (numpy / scipy) | packed-bed mass at the end [kg] | parcels | series | wall [s] |",
             "|---|---|---|---|---|---|"]
    names = {h: chr(ord("A") + i) for i, h in enumerate(groups)}
    for r in rows:
        c = r["openblas_cores"]
        lines.append(f"| {r['label']} | {c['numpy']} / {c['scipy']} | {r['mass_kg']:.17g} | {r['parcels']} | "
                     f"{names[r['series_sha256']]} ({r['series_sha256'][:12]}) | {r['wall_s']:.1f} |")
    lines += ["", "Runs with the same series letter have byte-identical time series (every column but the wall "
              "times). The generic-CPU run compiles its kernels into a fresh cache within its wall time.", ""]
    (RESULTS / "reproducibility_openblas.md").write_text("\n".join(lines))
    print("\n".join(lines))


if __name__ == "__main__":
    main()
