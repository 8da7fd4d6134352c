"""The wax layer case with the full three-fluid model (thesis §5.2).

Scene ``validation/cases/wax_bed_full.toml``: the S3 parcels of Table 5.3 (2074 glass of 0.028 m,
937 wax of 0.018 m) poured layer by layer in the 0.3 m column and compacted for 70 s (§5.3), air
from below at 0.6 m/s and 363.15 K, the melt its own liquid phase, removed in the cells below
0.03 m. The run (`fullmodel.driver.run_scene`, with its checkpoints, ParaView frames and ledger)
is followed by what the thesis shows of this case:

- solid and liquid wax mass over time (the time series' ``solid_mass_wax_kg``, ``liquid_mass_kg``,
  ``liquid_removed_kg``);
- the pressure averaged over the plane y = 0.05 m (``p_probe_Pa``; thesis: about 7 mbar before
  melting and a small rise from the liquid hold-up once melting starts);
- maps at 70, 120, 170, 220 and 270 s (thesis Fig. 5.4-5.6): the liquid volume fraction seen from
  the top at y = 0.15 m and from the side in the centre plane, and the gas's vertical velocity in
  the same planes (where gas channels form; the experiment saw them at the wall);
- the melting duration (time until the wax is gone) against the thesis's about 500 s and
  against the 1D bed model on the same physics (``validation/cases/wax_bed.toml``, `reduced.bed1d`).

The thesis's "y" is our flow axis z. Planes between two cell layers are the mean of the two.

Run: ``PYTHONPATH=. python -m cdmelt.validation.cases_wax_layer OUT [--t-end 500] [--set key=value ...]``
-> OUT/run (results folder), OUT/wax_layer_maps.npz and .png, OUT/wax_layer_history.png,
OUT/wax_layer.json. ``--restart`` continues OUT/run from its checkpoint.
"""

from __future__ import annotations

import argparse
import json
import math
from pathlib import Path

import numpy as np

from cdmelt.fullmodel import driver
from cdmelt.fullmodel.setup import GAS, LIQUID, build_grid
from cdmelt.toolkit import refdata
from cdmelt.toolkit.scene import load_scene

from .registry import CaseResult, case, check_below, reported

CASES = Path(__file__).resolve().parent / "cases"
SCENE = CASES / "wax_bed_full.toml"
BED1D_SCENE = CASES / "wax_bed.toml"
MAP_TIMES_S = (70.0, 120.0, 170.0, 220.0, 270.0)   # thesis Fig. 5.4-5.6
TOP_VIEW_Z_M = 0.15                                 # thesis: top view at y = 0.15 m
#: Stated figures of the thesis for this case (data/stated_results.csv).
THESIS_KEYS = ("wax_bed_melting_time_s", "wax_bed_base_pressure_mbar", "wax_bed_pressure_rise_onset_s",
               "wax_bed_liquid_quasi_steady_start_s")


def thesis_figures() -> dict:
    return {k: refdata.stated(k).value for k in THESIS_KEYS}


def plane_z(field: np.ndarray, grid, z_m: float) -> np.ndarray:
    """A cell field on the horizontal plane at height ``z_m``: linear between the cell layers whose
    centres bracket it (cells outside the fluid are NaN)."""
    z_c = grid.origin_m[2] + (np.arange(grid.shape[2]) + 0.5) * grid.h[2]
    k = min(max(int(np.searchsorted(z_c, z_m, side="right")) - 1, 0), grid.shape[2] - 2)
    w = min(max((z_m - z_c[k]) / grid.h[2], 0.0), 1.0)
    out = (1.0 - w) * field[:, :, k] + w * field[:, :, k + 1]
    return np.where(grid.fluid[:, :, k] & grid.fluid[:, :, k + 1], out, np.nan)


def centre_plane(field: np.ndarray, grid) -> np.ndarray:
    """A cell field on the vertical centre plane y = 0 (x-z): the mean of the two cell rows beside it
    when the y count is even, the middle row otherwise (cells outside the fluid are NaN)."""
    ny = grid.shape[1]
    rows = [ny // 2 - 1, ny // 2] if ny % 2 == 0 else [ny // 2]
    out = np.mean([field[:, j, :] for j in rows], axis=0)
    return np.where(np.all([grid.fluid[:, j, :] for j in rows], axis=0), out, np.nan)


class Maps:
    """Collects the liquid-fraction and gas-velocity planes at `MAP_TIMES_S` (an ``on_output`` hook);
    with ``path``, the maps taken so far are read from it and written back after each new one."""

    def __init__(self, times_s=MAP_TIMES_S, path: Path | None = None):
        self.times = list(times_s)
        self.path = path
        self.taken: dict[float, dict[str, np.ndarray]] = {}
        if path is not None and Path(path).exists():
            with np.load(path) as z:
                for key in z.files:
                    name, t = key.rsplit("_", 1)
                    self.taken.setdefault(float(t[:-1]), {})[name] = z[key]

    def __call__(self, run):
        t = run.s.state.time_s
        for t_map in self.times:
            if t_map not in self.taken and abs(t - t_map) < 0.5 * run.s.dt_fluid_s:
                g, st = run.s.grid, run.s.state
                alpha_l = st.fields[LIQUID].alpha
                w_gas = st.cell_velocity_m_s(GAS)[2]
                self.taken[t_map] = {"alpha_liquid_top": plane_z(alpha_l, g, TOP_VIEW_Z_M),
                                     "alpha_liquid_side": centre_plane(alpha_l, g),
                                     "w_gas_top": plane_z(w_gas, g, TOP_VIEW_Z_M),
                                     "w_gas_side": centre_plane(w_gas, g),
                                     "alpha_solid_side": centre_plane(run.alpha_s, g)}
                if self.path is not None:
                    self.save(self.path)

    def save(self, path: Path):
        arrays = {f"{name}_{t:g}s": a for t, maps in self.taken.items() for name, a in maps.items()}
        np.savez_compressed(path, **arrays)


def wax_history(out_dir: Path) -> dict:
    """The run's time series as arrays, and the times the wax takes to melt."""
    import pandas as pd

    ts = pd.read_csv(Path(out_dir) / "timeseries.csv")
    t = ts["t_s"].to_numpy()
    wax = ts["solid_mass_wax_kg"].to_numpy()
    m0 = wax[0]

    def first(mask):
        hit = np.flatnonzero(mask)
        return float(t[hit[0]]) if len(hit) else math.nan

    p = ts["p_probe_Pa"].to_numpy()
    melting = np.flatnonzero(ts["liquid_mass_kg"].to_numpy() + ts["liquid_removed_kg"].to_numpy() > 1e-3 * m0)
    return {"t_s": t, "solid_wax_kg": wax, "liquid_kg": ts["liquid_mass_kg"].to_numpy(),
            "liquid_removed_kg": ts["liquid_removed_kg"].to_numpy(), "p_probe_Pa": p,
            "wax_initial_kg": float(m0), "half_melted_s": first(wax <= 0.5 * m0),
            "melted_95_s": first(wax <= 0.05 * m0), "all_melted_s": first(wax <= 0.0),
            "p_probe_before_melting_Pa": float(p[1]) if len(p) > 1 else math.nan,
            "p_probe_max_Pa": float(np.max(p)),
            "liquid_first_s": float(t[melting[0]]) if len(melting) else math.nan,
            "liquid_at_outlet_first_s": first(ts["liquid_removed_kg"].to_numpy() > 1e-6 * m0)}


def run_so_far(run_dir: Path) -> dict:
    """The figures of a results folder: its summary.json, or, for a run still going or stopped, the
    same figures from its last checkpoint (`fullmodel.output`)."""
    from cdmelt.fullmodel import output

    if (Path(run_dir) / "summary.json").exists():
        return json.loads((Path(run_dir) / "summary.json").read_text())
    _, info = output.load_checkpoint(run_dir)
    return {"wall_time_s": info["wall_time_s"], "timers_s": info["timers"], "unconverged_fluid_steps":
            info["unconverged"], "ledger": {"max_relative_error": info["max_closure"]}, "grid": {},
            "fluid_scheme_defects": info.get("defects"),
            "sim_time_s": info["time_s"], "partial": True}


def bed1d_reference() -> dict:
    """The 1D bed model on the same physics (thesis §5.2 scene of `reduced.bed1d`)."""
    from cdmelt.reduced.bed1d import run as bed1d_run

    res = bed1d_run.run_scene(load_scene(BED1D_SCENE))
    out = {k: float(v) for k, v in res.metrics.items() if isinstance(v, (int, float))}
    ts = res.timeseries
    out["series"] = {k: ts[k] for k in ("t_s", "solid_wax_kg", "liquid_in_bed_kg", "liquid_out_kg", "p_probe_Pa")}
    return out


def plot(maps: Maps, history: dict, grid, out_dir: Path, bed1d: dict | None = None):
    """The maps (rows: alpha_l top, alpha_l side, w_gas top, w_gas side; columns: times) and the history."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    times = sorted(maps.taken)
    if times:
        rows = [("alpha_liquid_top", "alpha_l, top view z = 0.15 m", "Blues", (0.0, None)),
                ("alpha_liquid_side", "alpha_l, centre plane", "Blues", (0.0, None)),
                ("w_gas_top", "gas w [m/s], top view", "RdBu_r", None),
                ("w_gas_side", "gas w [m/s], centre plane", "RdBu_r", None)]
        fig, axes = plt.subplots(len(rows), len(times), figsize=(2.6 * len(times), 2.4 * len(rows) + 2.0),
                                 squeeze=False)
        lo, hi = grid.origin_m, np.asarray(grid.origin_m) + np.asarray(grid.lengths_m)
        for r, (key, title, cmap, limits) in enumerate(rows):
            data = [maps.taken[t][key] for t in times]
            finite = np.concatenate([d[np.isfinite(d)] for d in data])
            vmax = float(np.max(np.abs(finite))) if finite.size else 1.0
            vmin, vmax = (0.0, max(vmax, 1e-12)) if limits else (-vmax, vmax)
            for c, (t, d) in enumerate(zip(times, data)):
                ax = axes[r, c]
                side = key.endswith("side")
                extent = [lo[0], hi[0], lo[2], hi[2]] if side else [lo[0], hi[0], lo[1], hi[1]]
                im = ax.imshow(d.T, origin="lower", extent=extent, cmap=cmap, vmin=vmin, vmax=vmax,
                               aspect="equal")
                ax.set_title(f"{title}\n{t:g} s" if c == 0 else f"{t:g} s", fontsize=7, loc="left")
                ax.tick_params(labelsize=6)
            fig.colorbar(im, ax=axes[r, :].tolist(), shrink=0.8)
        fig.savefig(out_dir / "wax_layer_maps.png", dpi=110)
        plt.close(fig)
    fig, (a, b) = plt.subplots(1, 2, figsize=(10, 3.6))
    t = history["t_s"]
    a.plot(t, history["solid_wax_kg"], label="solid wax")
    a.plot(t, history["liquid_kg"], label="liquid held")
    a.plot(t, history["liquid_removed_kg"], label="liquid removed (y < 0.03 m)")
    b.plot(t, history["p_probe_Pa"] / 100.0, label="full model")
    if bed1d is not None:
        ser = bed1d["series"]
        a.plot(ser["t_s"], ser["solid_wax_kg"], "C0--", label="solid wax, 1D bed")
        a.plot(ser["t_s"], ser["liquid_in_bed_kg"], "C1--", label="liquid held, 1D bed")
        b.plot(ser["t_s"], ser["p_probe_Pa"] / 100.0, "k--", label="1D bed (void 0.325)")
        a.set_xlim(0, max(t[-1], 1.0)), b.set_xlim(0, max(t[-1], 1.0))
    a.set_xlabel("t [s]"), a.set_ylabel("mass [kg]"), a.legend(fontsize=7)
    b.axhline(refdata.stated("wax_bed_base_pressure_mbar").value, ls=":", c="k", label="thesis: about 7 mbar")
    b.set_xlabel("t [s]"), b.set_ylabel("pressure at y = 0.05 m [mbar]"), b.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(out_dir / "wax_layer_history.png", dpi=110)
    plt.close(fig)


@case("full_wax_layer", "Wax layer in a glass bed (thesis §5.2): three-fluid CFD-DEM, 500 s", suite="full",
      scenes=("wax_bed_full.toml", "wax_bed.toml"), models=("full", "bed1d"))
def full_wax_layer(out: Path) -> CaseResult:
    res = CaseResult("full_wax_layer", "Wax layer in a glass bed (thesis §5.2): three-fluid CFD-DEM")
    res.setup = ("S3 parcels (2074 glass of 0.028 m, 937 wax of 0.018 m) poured layer by layer in the 0.3 m column "
                 "and compacted 70 s; air 0.6 m/s at 363.15 K from below; the melt its own liquid phase, removed "
                 "below 0.03 m; 30 mm cells, CFD 1 s, DEM 0.1 ms; 500 s (about 80 min on one core).")
    r = main([str(out)])
    res.plots += ["wax_layer_maps.png", "wax_layer_history.png"]
    for q, v in r["ledger_max_relative_error"].items():
        res.checks.append(check_below(f"{q} ledger closure (worst step)", "full", v, 1e-6,
                                      "stored change = inflow - outflow", "required closure: 1e-6 relative"))
    th = r["thesis"]
    res.checks.append(reported("wax 95 % melted [s]", "full", r["melted_95_s"], "thesis §5.2.2: about 500 s",
                               th["wax_bed_melting_time_s"]))
    res.checks.append(reported("pressure at y = 0.05 m before melting [mbar]", "full",
                               r["p_probe_before_melting_Pa"] / 100.0, "thesis §5.2.2: about 7 mbar",
                               th["wax_bed_base_pressure_mbar"]))
    bed = r["bed1d"]
    res.checks.append(reported("wax layer melted, 1D bed [s]", "bed1d", bed["layer_melted_s:layer1_wax"],
                               "cdmelt.reduced.bed1d on wax_bed.toml (same physics, void 0.325)"))
    res.checks.append(reported("pressure at y = 0.05 m, 1D bed [mbar]", "bed1d", bed["p_probe_base_mbar"],
                               "cdmelt.reduced.bed1d on wax_bed.toml"))
    res.wall_s["full"] = r["wall_time_s"]
    return res


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("out_dir")
    ap.add_argument("--t-end", type=float, default=500.0, help="simulated time [s] (thesis: 500 s)")
    ap.add_argument("--set", action="append", default=[], help="scene override key=value")
    ap.add_argument("--restart", action="store_true", help="continue OUT/run from its checkpoint")
    ap.add_argument("--no-bed1d", action="store_true", help="skip the 1D bed reference")
    ap.add_argument("--threads", type=int, default=None,
                    help="numba threads (DEM, coupling and fluid kernels; default: all cores)")
    ap.add_argument("--post-only", action="store_true", help="only the maps, history and figures of OUT")
    args = ap.parse_args(argv)
    import numba
    if args.threads is not None:
        if not 1 <= args.threads <= numba.config.NUMBA_NUM_THREADS:
            ap.error(f"--threads = {args.threads} is outside the allowed range [1, {numba.config.NUMBA_NUM_THREADS}]")
        numba.set_num_threads(args.threads)
    print(f"threads: {numba.get_num_threads()} of {numba.config.NUMBA_NUM_THREADS} cores")
    out = Path(args.out_dir)
    out.mkdir(parents=True, exist_ok=True)
    scene = load_scene(SCENE, [f"numerics.t_end_s={args.t_end}", *args.set])
    maps = Maps(path=out / "wax_layer_maps.npz")
    if args.post_only:
        summary = run_so_far(out / "run")
    else:
        summary = driver.run_scene(scene, out / "run", restart_from=out / "run" if args.restart else None,
                                   stop_when_melted=False, log=print, on_output=maps)
    history = wax_history(out / "run")
    bed1d = None if args.no_bed1d else bed1d_reference()
    plot(maps, history, build_grid(scene), out, bed1d)
    result = {k: v for k, v in history.items() if not isinstance(v, np.ndarray)}
    result.update({"thesis": thesis_figures(), "wall_time_s": summary["wall_time_s"], "timers_s": summary["timers_s"],
                   "unconverged_fluid_steps": summary["unconverged_fluid_steps"],
                   "fluid_scheme_defects": summary.get("fluid_scheme_defects"),
                   "ledger_max_relative_error": summary["ledger"]["max_relative_error"],
                   "grid": summary["grid"], "maps_taken_s": sorted(maps.taken), "overrides": args.set,
                   "simulated_s": summary["sim_time_s"], "partial_run": summary.get("partial", False),
                   "threads": summary.get("threads", numba.get_num_threads())})
    if bed1d is not None:
        ser = bed1d.pop("series")
        at = history["t_s"]
        result["bed1d"] = {**bed1d, "solid_wax_kg_at_full_model_times": np.interp(at, ser["t_s"], ser["solid_wax_kg"]).tolist(),
                           "t_s": at.tolist()}
        result["solid_wax_kg"] = history["solid_wax_kg"].tolist()
    (out / "wax_layer.json").write_text(json.dumps(result, indent=1, default=float))
    print(json.dumps(result, indent=1, default=float))
    return result


if __name__ == "__main__":
    main()
