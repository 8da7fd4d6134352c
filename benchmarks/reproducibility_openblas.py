"""Are the full model's results the same on another machine? The floating ice bed under each OpenBLAS kernel set.

Runs of the floating ice bed to ``--t-end`` (60 s) as ``bench_fullmodel_ab.child`` makes them (a 1 s warm-up,
then the timed run), one thread, each in its own process with one environment: as this process has it, with
``OPENBLAS_CORETYPE`` unset (the kernels OpenBLAS picks for this CPU), forced to each of ``--cores``, and with
numba compiling for a generic x86-64 CPU (``NUMBA_CPU_NAME=generic``, its own cache). Each reports the OpenBLAS cores it ran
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

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
RESULTS = ROOT / "benchmarks" / "results"


def run(label: str, env: dict, t_end_s: float) -> dict:
    """One run of `bench_fullmodel_ab.child` (1 s warm-up, then the timed run) in its own process with ``env``."""
    with tempfile.TemporaryDirectory() as tmp:
        code = (f"import sys, pathlib; sys.path.insert(0, {str(HERE)!r}); import bench_fullmodel_ab as b; "
                f"b.child({t_end_s!r}, pathlib.Path({tmp!r}))")
        res = subprocess.run([sys.executable, "-c", code], cwd=ROOT, env={**env, "NUMBA_NUM_THREADS": "1"},
                             capture_output=True, text=True, check=True)
    child = json.loads(res.stdout.strip().splitlines()[-1])
    out = {"label": label, "OPENBLAS_CORETYPE": env.get("OPENBLAS_CORETYPE"),
           "NUMBA_CPU_NAME": env.get("NUMBA_CPU_NAME"), "openblas_cores": child["openblas_cores"],
           "mass_kg": child["packed_bed_mass_final_kg"], "parcels": child["particles_final"],
           "wall_s": child["wall_s"], "series_sha256": child["series_sha256"]}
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
              "times). Each wall time is of the timed run, after the 1 s warm-up in which "
              "numba compiles (the generic-CPU run, into a fresh cache) or loads its kernels.", ""]
    (RESULTS / "reproducibility_openblas.md").write_text("\n".join(lines))
    print("\n".join(lines))


if __name__ == "__main__":
    main()
