"""Full against reduced on a moving bed: the full model's one-cell column run to a steady state of its own.

The 1D gasifier (`reduced.gasifier1d`) of ``validation/cases/gasifier.toml`` on a cylindrical shaft
(``--diameter``) is marched to its steady state; its layers and gas start the full model's one-cell
column (`fullmodel.gasifier.from_reduced`, ``moving=True``): the parcels descend as a plug, the 1D
feed enters on top every 1D step, the same tuyere flows, wall loss, radiation and particle laws. The
solids advance ``--solids-time-factor`` S times faster than the gas (`ReactingBedParts.solids_time_factor`:
a pseudo-transient path whose steady state is that of S = 1), so that the solids' hours fit into a run.

Steady state (stated criterion): the means over the last ``--window`` seconds of solids' time and over
the window before it differ by less than 5 mm in bed surface, 10 K in the gas temperature at the main
tuyeres and at the exit, and 0.005 in every exit mole fraction. The run stops there or at ``--t-end``
(solids' time). Written: ``OUT.json`` (both models' numbers and the criterion), ``OUT_history.csv``.

Usage::

    python benchmarks/gasifier_full_vs_1d_moving.py [--solids-time-factor 100] [--dt 0.01] [--t-end 6000]
"""
from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np

from cdmelt.fullmodel.gasifier.bed import ReactingBed
from cdmelt.fullmodel.gasifier.from_reduced import column_from_shaft
from cdmelt.fullmodel.gasifier.run import exit_gas
from cdmelt.toolkit.gasmix import SPECIES
from gasifier_full_vs_1d import steady_1d_shaft

ROOT = Path(__file__).resolve().parents[1]
RESULTS = ROOT / "benchmarks" / "results"
COLUMNS = (["t_solids_s", "t_fluid_s", "bed_surface_m", "n_parcels", "gas_T_main_tuyeres_K", "gas_T_exit_K"]
           + [f"exit_X_{s}" for s in SPECIES] + ["liquid_mass_kg", "liquid_T_tap_cell_K", "slag_tapped_kg",
                                                 "worst_ledger_closure", "wall_s"])
TOLERANCE = {"bed_surface_m": 0.005, "gas_T_main_tuyeres_K": 10.0, "gas_T_exit_K": 10.0,
             **{f"exit_X_{s}": 0.005 for s in SPECIES}}


def record(bed: ReactingBed, wall_s: float) -> list[float]:
    st = bed.parts.state
    T_exit, X_exit = exit_gas(bed)
    liquid = st.fields[1]
    m_l = float((liquid.alpha * st.phases[1].rho_kg_m3).sum() * bed.parts.grid.cell_volume_m3)
    T_l = float(st.temperature_K(1).ravel()[0]) if liquid.alpha.ravel()[0] > 0 else float("nan")
    tapped = -bed.ledger.flows.get("slag_tap", {}).get("mass_kg", 0.0)
    return ([bed.solids_time_s, st.time_s, bed.parts.engine.bed_surface_m, len(bed.particles),
             float(st.fields[0].T_K.ravel()[0]), T_exit] + [float(x) for x in X_exit]
            + [m_l, T_l, tapped, max(bed.max_closure.values()), wall_s])


def window_means(rows: list, window_s: float) -> tuple[dict, dict] | None:
    """Means of the last two windows of solids' time, or None while the history is shorter."""
    a = np.array(rows)
    t = a[:, 0]
    if t[-1] - t[0] < 2.0 * window_s:
        return None
    last = t > t[-1] - window_s
    before = (t > t[-1] - 2.0 * window_s) & ~last
    cols = {name: COLUMNS.index(name) for name in TOLERANCE}
    return ({k: float(a[last, i].mean()) for k, i in cols.items()},
            {k: float(a[before, i].mean()) for k, i in cols.items()})


def liquid_trend(rows: list, window_s: float) -> dict:
    """The melt held in the column over the last window: its growth per second of fluid time and per second
    of solids' time, and what the tap let out over the window [kg] (a steady melt neither grows nor stops
    reaching the tap)."""
    a = np.array(rows)
    last = a[:, 0] > a[-1, 0] - window_s
    t_f, m_l, tapped = (a[last, COLUMNS.index(k)] for k in ("t_fluid_s", "liquid_mass_kg", "slag_tapped_kg"))
    slope = float(np.polyfit(t_f, m_l, 1)[0]) if last.sum() > 1 else float("nan")
    return {"held_kg": float(m_l[-1]), "growth_kg_per_fluid_s": slope,
            "tapped_over_window_kg": float(tapped[-1] - tapped[0]), "window_fluid_s": float(t_f[-1] - t_f[0])}


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--dt", type=float, default=0.01, help="fluid step of the full column [s]")
    ap.add_argument("--solids-time-factor", type=float, default=100.0, help="solids' time per fluid time [-]")
    ap.add_argument("--t-end", type=float, default=6000.0, help="largest solids' time of the full column [s]")
    ap.add_argument("--window", type=float, default=500.0, help="steady-state window of solids' time [s]")
    ap.add_argument("--record-every", type=float, default=5.0, help="history interval of solids' time [s]")
    ap.add_argument("--diameter", type=float, default=1.0, help="shaft diameter, bottom and top [m]")
    ap.add_argument("--out", type=Path, default=RESULTS / "gasifier_full_vs_1d_moving")
    args = ap.parse_args(argv)
    sh, steady, wall_1d = steady_1d_shaft(args.diameter)
    parts, info = column_from_shaft(sh, dt_s=args.dt, moving=True, solids_time_factor=args.solids_time_factor)
    bed = ReactingBed(parts, log=print)
    t1 = time.perf_counter()
    rows, steady_at, means = [], None, None
    next_record = 0.0
    while bed.solids_time_s < args.t_end:
        bed.step()
        if bed.solids_time_s + 1e-9 >= next_record:
            rows.append(record(bed, time.perf_counter() - t1))
            next_record += args.record_every
            means = window_means(rows, args.window)
            if means is not None and all(abs(means[0][k] - means[1][k]) < tol for k, tol in TOLERANCE.items()):
                steady_at = bed.solids_time_s
                break
            if len(rows) % 20 == 0:
                print(f"t_solids = {bed.solids_time_s:.0f} s, bed surface {rows[-1][2]:.3f} m, "
                      f"T tuyeres {rows[-1][4]:.0f} K, wall {rows[-1][-1]:.0f} s", flush=True)
    wall_full = time.perf_counter() - t1
    last = means[0] if means is not None else dict(zip(COLUMNS, rows[-1]))
    X_1d = sh.gas.X_out[-1] / sh.gas.X_out[-1].sum()
    reduced_values = {"bed_surface_m": float(sh.bed_surface_m), "gas_T_main_tuyeres_K": float(sh.gas.T_out_K[0]),
                      "gas_T_exit_K": float(sh.gas.T_out_K[-1]),
                      **{f"exit_X_{s}": float(X_1d[i]) for i, s in enumerate(SPECIES)}}
    result = {
        "shaft_diameter_m": args.diameter, "dt_s": args.dt, "solids_time_factor": args.solids_time_factor,
        "window_s": args.window, "tolerance": TOLERANCE, "steady": steady_at is not None,
        "steady_at_solids_time_s": steady_at, "solids_time_s": bed.solids_time_s, "fluid_time_s": parts.state.time_s,
        "reduced_steady_converged": bool(steady.converged), "reduced_wall_s": wall_1d, "full_wall_s": wall_full,
        "full_parcels_start": info["parcels"], "worst_ledger_closure": max(bed.max_closure.values()),
        "full_last_window_mean": last, "reduced": reduced_values,
        "difference": {k: last[k] - reduced_values[k] for k in reduced_values},
        "reduced_tap_T_K": float(sh.liquid.tap_T_K), "reduced_liquid_holdup_kg": float(
            np.sum(sh.liquid.holdup.ash_kg) + np.sum(sh.liquid.holdup.char_kg)),
        "full_liquid": liquid_trend(rows, args.window), "full_last_row": dict(zip(COLUMNS, rows[-1])),
        "fluid_time_scaling": bed.ledger.flows.get("fluid_time_scaling"), "counts": bed.counts,
        "worst_explicit_ratios": bed.worst, "timers_s": bed.timers,
    }
    args.out.parent.mkdir(parents=True, exist_ok=True)
    np.savetxt(args.out.with_name(args.out.name + "_history.csv"), np.array(rows), delimiter=",",
               header=",".join(COLUMNS), comments="", fmt="%.6g")
    args.out.with_suffix(".json").write_text(json.dumps(result, indent=2, default=float))
    print(json.dumps({k: result[k] for k in ("steady", "steady_at_solids_time_s", "difference", "full_wall_s")},
                     default=float))
    return result


if __name__ == "__main__":
    main()
