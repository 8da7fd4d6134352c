"""Accuracy against wall time of the full model's wax-layer case (thesis §5.2).

The scene is validation/cases/wax_bed_full.toml (S3 parcels, air 0.6 m/s at 363.15 K) as it stands: the melting
laws on 0.01 s steps (``numerics.melt_dt_s``), the DEM in 0.1 s quasi-static windows (``dem.quasi_static_window_s``,
rest displacement 1 mm), the momentum predictor by Jacobi-scaled BiCGSTAB, fluid tolerance 1e-7. Each
configuration differs from it in the mesh (30 mm as the thesis, or 45 mm: 7 x 7 x 14 cells, 518 in the cylinder)
and the DEM step (1e-4 s, 14 steps per wax collision, or 2e-4 s, 7 steps: within the stable part of
benchmarks/results/dem_stability_map.txt, below the thesis's 15).

The reference is the run of benchmarks/results/fullmodel_wax_layer_reference/ (30 mm, DEM 1e-4 s every sub-step
of every fluid step, melting laws on the DEM step, SuperLU, fluid tolerance 1e-6; the scene before these
settings): every point's error is against it, over 0-500 s:

- wax: the largest difference of the solid wax mass, over the initial wax mass [%];
- half melted: the difference of the time at which half the wax is melted [s];
- probe: the largest relative difference of the pressure averaged over y = 0.05 m [%];
- hold-up: the relative difference of the liquid held in the bed at 300 s [%].

The errors are also given against the finest new configuration (30 mm, DEM 1e-4 s): the reference lacks the
liquid's drag on the particles (applied since), so that column is the like-for-like comparison of mesh and step.

Wall time: the run's own timers (fluid, DEM, coupling, melting) summed to 500 s, one numba thread, on this
shared 2-core machine (the reference's timers are from its own, loaded, run; see its note).

Usage::

    PYTHONPATH=. OPENBLAS_NUM_THREADS=1 python benchmarks/bench_wax_layer.py run ROOT [NAME ...] [--threads=2]
    PYTHONPATH=. python benchmarks/bench_wax_layer.py chart ROOT

``run`` runs the named configurations (all by default) one after the other into ROOT/NAME, skipping those
with a summary.json (with ``--threads=N`` into ROOT/NAME_Nthreads: the DEM and coupling kernels on N numba
threads; the DEM does not depend on the thread count, tests/test_dem_engine.py); ``chart`` reads
ROOT/NAME/timeseries.csv (a run may go past 500 s) and writes benchmarks/results/fullmodel_wax_speed_accuracy.csv
and .png.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pandas as pd

ROOT = Path(__file__).resolve().parents[1]
RESULTS = ROOT / "benchmarks" / "results"
SCENE = ROOT / "validation" / "cases" / "wax_bed_full.toml"
REFERENCE = RESULTS / "fullmodel_wax_layer_reference" / "timeseries.csv"
T_END_S = 500.0
CONFIGS = {
    "30mm_dem1e-4": ["grid.cell_size_m=0.03", "dem.dt_s=1e-4"],
    "30mm_dem2e-4": ["grid.cell_size_m=0.03", "dem.dt_s=2e-4"],
    "45mm_dem1e-4": ["grid.cell_size_m=0.045", "dem.dt_s=1e-4"],
    "45mm_dem2e-4": ["grid.cell_size_m=0.045", "dem.dt_s=2e-4"],
}
TIMERS = ["wall_fluid_s", "wall_dem_s", "wall_coupling_s", "wall_melt_s"]


def run(root: Path, names: list[str], threads: int = 1) -> None:
    import numba

    from cdmelt.fullmodel.driver import run_scene
    from cdmelt.toolkit.scene import load_scene

    numba.set_num_threads(threads)
    for name in names or list(CONFIGS):
        out = root / (name if threads == 1 else f"{name}_{threads}threads")
        if (out / "summary.json").exists():
            print(f"{name}: done before, skipped")
            continue
        scene = load_scene(SCENE, CONFIGS[name] + [f"numerics.t_end_s={T_END_S}"])
        summary = run_scene(scene, out, progress=True, stop_when_melted=False)
        print(f"{name}: {summary['wall_time_s']:.0f} s wall")


def _at(ts: pd.DataFrame, column: str, t_s: np.ndarray) -> np.ndarray:
    return np.interp(t_s, ts["t_s"].to_numpy(), ts[column].to_numpy())


def half_melted_s(ts: pd.DataFrame) -> float:
    wax = ts["solid_mass_wax_kg"].to_numpy()
    below = np.flatnonzero(wax <= 0.5 * wax[0])
    if not len(below):
        return float("nan")
    i = below[0]
    t = ts["t_s"].to_numpy()
    return float(np.interp(0.5 * wax[0], [wax[i], wax[i - 1]], [t[i], t[i - 1]]))


def compare(ts: pd.DataFrame, ref: pd.DataFrame, t_end_s: float = T_END_S) -> dict:
    """Errors of a run against ``ref`` over 0-``t_end_s`` (module docstring) and its wall time to ``t_end_s``."""
    ts = ts[ts["t_s"] <= t_end_s + 1e-9]
    if ts["t_s"].iloc[-1] < t_end_s - 1e-9:
        raise ValueError(f"the run ends at {ts['t_s'].iloc[-1]} s, before {t_end_s} s")
    t = ts["t_s"].to_numpy()
    wax0 = float(ref["solid_mass_wax_kg"].iloc[0])
    wax_err = np.abs(ts["solid_mass_wax_kg"].to_numpy() - _at(ref, "solid_mass_wax_kg", t)).max() / wax0
    moving = t >= 10.0
    p_ref = _at(ref, "p_probe_Pa", t[moving])
    p_err = np.abs(ts["p_probe_Pa"].to_numpy()[moving] - p_ref).max() / p_ref.min()
    t_hold = np.array([min(300.0, t_end_s)])
    hold, hold_ref = _at(ts, "liquid_mass_kg", t_hold)[0], _at(ref, "liquid_mass_kg", t_hold)[0]
    last = ts.iloc[-1]
    return {"wall_s": float(sum(last[c] for c in TIMERS)),
            "wall_dem_s": float(last["wall_dem_s"]), "wall_fluid_s": float(last["wall_fluid_s"]),
            "wall_melt_s": float(last["wall_melt_s"]),
            "wax_error_pct": 100.0 * wax_err, "half_melted_s": half_melted_s(ts),
            "half_melted_error_s": half_melted_s(ts) - half_melted_s(ref), "probe_error_pct": 100.0 * p_err,
            "holdup_kg": float(hold), "holdup_error_pct": 100.0 * (hold - hold_ref) / hold_ref,
            "wax_solid_end_kg": float(last["solid_mass_wax_kg"]),
            "p_probe_end_Pa": float(last["p_probe_Pa"])}


def chart(root: Path) -> pd.DataFrame:
    """The table (errors against the reference run and against the finest new configuration) and the chart."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    ref = pd.read_csv(REFERENCE)
    runs = {"reference": ref}
    runs.update({name: pd.read_csv(root / name / "timeseries.csv") for name in CONFIGS
                 if (root / name / "timeseries.csv").exists()})
    finest = runs.get(next(iter(CONFIGS)))
    rows = []
    for name, ts in runs.items():
        row = {"config": name, **compare(ts, ref)}
        if finest is not None:
            row.update({f"{k}_vs_finest": v for k, v in compare(ts, finest).items()
                        if k in ("wax_error_pct", "half_melted_error_s", "probe_error_pct", "holdup_error_pct")})
        rows.append(row)
    table = pd.DataFrame(rows)
    table.to_csv(RESULTS / "fullmodel_wax_speed_accuracy.csv", index=False, float_format="%.6g")
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.2))
    for ax, col, label in ((axes[0], "wax_error_pct", "largest solid-wax difference [% of the wax]"),
                           (axes[1], "probe_error_pct", "largest probe-pressure difference [%]")):
        for _, r in table.iterrows():
            colour = "k" if r["config"] == "reference" else ("C0" if r["config"].startswith("30") else "C1")
            ax.plot(r["wall_s"] / 60.0, r[col], "o" if r["config"] != "reference" else "s", color=colour)
            ax.annotate(r["config"], (r["wall_s"] / 60.0, r[col]), fontsize=8, xytext=(4, 4),
                        textcoords="offset points")
            if finest is not None and r["config"] != next(iter(CONFIGS)):
                ax.plot(r["wall_s"] / 60.0, r[col + "_vs_finest"], "x", color=colour)
        ax.axvline(30.0, color="r", ls="--", label="target: 30 min")
        ax.axvline(10.0, color="r", ls=":", label="goal: 10 min")
        ax.set_xscale("log")
        ax.set_xlabel("wall time to 500 s simulated [min], one thread")
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
    axes[0].plot([], [], "ko", label="against the reference run")
    axes[0].plot([], [], "kx", label=f"against {next(iter(CONFIGS))}")
    axes[0].legend(fontsize=7)
    fig.suptitle("Wax layer, full model, 0-500 s: accuracy against wall time")
    fig.tight_layout()
    fig.savefig(RESULTS / "fullmodel_wax_speed_accuracy.png", dpi=120)
    return table


def main(argv: list[str]) -> None:
    if len(argv) < 2 or argv[0] not in ("run", "chart"):
        raise SystemExit(__doc__)
    root = Path(argv[1])
    if argv[0] == "run":
        threads = [int(a.split("=")[1]) for a in argv[2:] if a.startswith("--threads=")]
        run(root, [a for a in argv[2:] if not a.startswith("--")], threads[0] if threads else 1)
    else:
        print(chart(root).to_string(index=False))


if __name__ == "__main__":
    main(sys.argv[1:])
