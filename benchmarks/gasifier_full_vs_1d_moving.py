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
(solids' time). With ``--liquid-window`` W the melt must be steady too: over the last W seconds of fluid
time and the W before, the mean hold-up differs by less than 1 % and the tapped slag's temperature by
less than 10 K (the melt drains on the fluid's time). Written: ``OUT.json`` (both models' numbers and the
criterion), ``OUT_history.csv``.

Usage::

    python benchmarks/gasifier_full_vs_1d_moving.py [--solids-time-factor 100] [--dt 0.01] [--t-end 6000]
        [--liquid-start empty|reduced] [--liquid-window 10]

From empty the melt fills the column on the fluid's time, about 15 min of it for the scene's hold-up;
``--liquid-start reduced`` starts the slag phase from the 1D hold-up (`column_from_shaft`'s
``liquid_from_reduced``), so that it only relaxes to the full model's own.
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
                                                 "slag_tapped_enthalpy_J", "worst_ledger_closure", "wall_s"])
TOLERANCE = {"bed_surface_m": 0.005, "gas_T_main_tuyeres_K": 10.0, "gas_T_exit_K": 10.0,
             **{f"exit_X_{s}": 0.005 for s in SPECIES}}
LIQUID_TOLERANCE = {"held_fraction": 0.01, "tap_T_K": 10.0}
"""The melt's steady criterion over two windows of fluid time: the mean hold-up differs by less than 1 % of
itself, the tapped slag's temperature by less than 10 K."""


def record(bed: ReactingBed, wall_s: float) -> list[float]:
    st = bed.parts.state
    T_exit, X_exit = exit_gas(bed)
    liquid = st.fields[1]
    m_l = float((liquid.alpha * st.phases[1].rho_kg_m3).sum() * bed.parts.grid.cell_volume_m3)
    T_l = float(st.temperature_K(1).ravel()[0]) if liquid.alpha.ravel()[0] > 0 else float("nan")
    tap = bed.ledger.flows.get("slag_tap", {})
    tapped = -tap.get("mass_kg", 0.0)
    H_tapped = -tap.get("energy_J", 0.0) - bed.liquid_offset_J_kg * tapped   # the liquid phase's own h
    return ([bed.solids_time_s, st.time_s, bed.parts.engine.bed_surface_m, len(bed.particles),
             float(st.fields[0].T_K.ravel()[0]), T_exit] + [float(x) for x in X_exit]
            + [m_l, T_l, tapped, H_tapped, max(bed.max_closure.values()), wall_s])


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


def liquid_trend(rows: list, window_s: float, slag) -> dict:
    """The melt over the last window of solids' time: the mass held in the column and its growth per second
    of fluid time; what the tap let out in the ledger's (solids') time [kg] and as a rate [kg/h] (the
    ledger counts the fluids' flows S times, so this is the tap's true rate); the temperature of the
    tapped slag (its enthalpy over its mass, ``slag`` the liquid phase). A steady melt neither grows
    nor stops reaching the tap."""
    a = np.array(rows)
    last = a[:, 0] > a[-1, 0] - window_s
    t_s, t_f, m_l, tapped, H = (a[last, COLUMNS.index(k)] for k in ("t_solids_s", "t_fluid_s", "liquid_mass_kg",
                                                                     "slag_tapped_kg", "slag_tapped_enthalpy_J"))
    slope = float(np.polyfit(t_f, m_l, 1)[0]) if last.sum() > 1 else float("nan")
    dm, dH, dt = float(tapped[-1] - tapped[0]), float(H[-1] - H[0]), float(t_s[-1] - t_s[0])
    return {"held_kg": float(m_l[-1]), "held_at_window_start_kg": float(m_l[0]), "growth_kg_per_fluid_s": slope,
            "tapped_over_window_kg": dm, "tap_rate_kg_h": dm / dt * 3600.0 if dt > 0 else float("nan"),
            "tap_T_K": float(slag.temperature_K(dH / dm)) if dm > 0 else float("nan"),
            "window_fluid_s": float(t_f[-1] - t_f[0])}


def liquid_windows(rows: list, window_fluid_s: float, slag) -> tuple[dict, dict] | None:
    """The melt over the last two windows of fluid time: the mean hold-up [kg] and the tapped slag's
    temperature [K] (its enthalpy over its mass) in each, or None while the history is shorter."""
    a = np.array(rows)
    t_f = a[:, COLUMNS.index("t_fluid_s")]
    if t_f[-1] - t_f[0] < 2.0 * window_fluid_s:
        return None
    out = []
    for lo, hi in ((t_f[-1] - window_fluid_s, t_f[-1]), (t_f[-1] - 2.0 * window_fluid_s, t_f[-1] - window_fluid_s)):
        w = (t_f >= lo) & (t_f <= hi)
        m, H = (a[w, COLUMNS.index(k)] for k in ("slag_tapped_kg", "slag_tapped_enthalpy_J"))
        dm = float(m[-1] - m[0])
        out.append({"held_kg": float(a[w, COLUMNS.index("liquid_mass_kg")].mean()),
                    "tap_T_K": float(slag.temperature_K((H[-1] - H[0]) / dm)) if dm > 0 else float("nan")})
    return out[0], out[1]


def liquid_steady(windows, tolerance: dict = LIQUID_TOLERANCE) -> bool:
    """``tolerance`` (`LIQUID_TOLERANCE`'s keys) met by the two windows of `liquid_windows`."""
    if windows is None:
        return False
    last, before = windows
    return (abs(last["held_kg"] - before["held_kg"]) < tolerance["held_fraction"] * last["held_kg"]
            and abs(last["tap_T_K"] - before["tap_T_K"]) < tolerance["tap_T_K"])


def tapped_slag_bins(history: np.ndarray, bin_fluid_s: float) -> tuple[np.ndarray, np.ndarray]:
    """The tapped slag's enthalpy per kg [J/kg] (the liquid phase's own h) in bins of ``bin_fluid_s`` of fluid
    time from ``bin_fluid_s`` on, at each bin's middle [s]; bins where nothing was tapped are left out."""
    t, m, H = (history[:, COLUMNS.index(k)] for k in ("t_fluid_s", "slag_tapped_kg", "slag_tapped_enthalpy_J"))
    edges = np.arange(bin_fluid_s, t[-1] + 1e-9, bin_fluid_s)
    t_mid, h = [], []
    for lo, hi in zip(edges[:-1], edges[1:]):
        w = np.flatnonzero((t >= lo) & (t <= hi))
        if len(w) > 1 and m[w[-1]] > m[w[0]]:
            t_mid.append(0.5 * (lo + hi))
            h.append((H[w[-1]] - H[w[0]]) / (m[w[-1]] - m[w[0]]))
    return np.array(t_mid), np.array(h)


def tap_relaxation(rows: list, slag, bin_fluid_s: float = 25.0) -> dict | None:
    """An exponential h(t) = h_inf - B exp(-t / tau) fitted to the tapped slag's enthalpy per kg in bins of
    ``bin_fluid_s`` of fluid time (the first bin left out: it holds the start's dump of the tap cell): its
    tau [s of fluid time] and asymptote as a temperature, each with the fit's standard error. An
    extrapolation of the relaxation, not a steady state reached; None while fewer than five bins."""
    from scipy.optimize import curve_fit

    t_mid, h = tapped_slag_bins(np.array(rows), bin_fluid_s)
    if len(h) < 5:
        return None
    model = lambda x, h_inf, B, tau: h_inf - B * np.exp(-x / tau)   # noqa: E731
    try:
        (h_inf, B, tau), cov = curve_fit(model, t_mid, h, p0=(h[-1], h[-1] - h[0], t_mid[-1] / 2), maxfev=20000)
    except RuntimeError:
        return None
    err = np.sqrt(np.diag(cov))
    cp = float(slag.cp_J_kgK)
    return {"bins": len(h), "bin_fluid_s": bin_fluid_s, "tau_fluid_s": float(tau), "tau_se_fluid_s": float(err[2]),
            "tap_T_inf_K": float(slag.temperature_K(np.array([h_inf]))[0]), "tap_T_inf_se_K": float(err[0] / cp),
            "tap_T_last_bin_K": float(slag.temperature_K(np.array([h[-1]]))[0])}


def write_result(args, sh, steady, wall_1d, bed, info, rows, means, melt, steady_at, wall_full,
                 liquid_tolerance) -> dict:
    """Both models' numbers and the criterion into ``args.out`` .json, the history beside it; returns them."""
    last = means[0] if means is not None else dict(zip(COLUMNS, rows[-1]))
    X_1d = sh.gas.X_out[-1] / sh.gas.X_out[-1].sum()
    reduced_values = {"bed_surface_m": float(sh.bed_surface_m), "gas_T_main_tuyeres_K": float(sh.gas.T_out_K[0]),
                      "gas_T_exit_K": float(sh.gas.T_out_K[-1]),
                      **{f"exit_X_{s}": float(X_1d[i]) for i, s in enumerate(SPECIES)}}
    result = {
        "shaft_diameter_m": args.diameter, "dt_s": args.dt, "solids_time_factor": args.solids_time_factor,
        "relax_alpha": args.relax_alpha, "liquid_start": args.liquid_start, "liquid_window_fluid_s": args.liquid_window,
        "liquid_tolerance": liquid_tolerance, "full_liquid_windows": melt,
        "window_s": args.window, "tolerance": TOLERANCE, "steady": steady_at is not None,
        "steady_at_solids_time_s": steady_at, "solids_time_s": bed.solids_time_s, "fluid_time_s": bed.parts.state.time_s,
        "reduced_steady_converged": bool(steady.converged), "reduced_wall_s": wall_1d, "full_wall_s": wall_full,
        "full_parcels_start": info["parcels"], "worst_ledger_closure": max(bed.max_closure.values()),
        "full_last_window_mean": last, "reduced": reduced_values,
        "difference": {k: last[k] - reduced_values[k] for k in reduced_values},
        "reduced_tap_T_K": float(sh.liquid.tap_T_K), "reduced_liquid_holdup_kg": float(
            np.sum(sh.liquid.holdup.ash_kg) + np.sum(sh.liquid.holdup.char_kg)),
        "reduced_tap_rate_kg_h": 3600.0 * float(sh.liquid.tap_ash_kg_s + sh.liquid.tap_char_kg_s),
        "full_liquid": liquid_trend(rows, args.window, bed.parts.state.phases[1]),
        "full_last_row": dict(zip(COLUMNS, rows[-1])),
        "tap_T_relaxation_fit": tap_relaxation(rows, bed.parts.state.phases[1]),
        "fluid_time_scaling": bed.ledger.flows.get("fluid_time_scaling"), "counts": bed.counts,
        "worst_explicit_ratios": bed.worst, "timers_s": bed.timers,
    }
    args.out.parent.mkdir(parents=True, exist_ok=True)
    np.savetxt(args.out.with_name(args.out.name + "_history.csv"), np.array(rows), delimiter=",",
               header=",".join(COLUMNS), comments="", fmt="%.6g")
    args.out.with_suffix(".json").write_text(json.dumps(result, indent=2, default=float))
    return result


def plot_melt(out: Path, bin_fluid_s: float = 25.0) -> Path:
    """``OUT_melt.png`` from ``OUT.json`` and its history: the melt held in the column and the tapped slag's
    temperature (per bin of fluid time) against the 1D steady state's."""
    from cdmelt.fullmodel.fluids import FluidPhase
    from cdmelt.fullmodel.gasifier.build import SLAG_CP_J_KGK, SLAG_K_W_MK
    from cdmelt.validation.plotting import figure, save

    result = json.loads(out.with_suffix(".json").read_text())
    a = np.loadtxt(out.with_name(out.name + "_history.csv"), delimiter=",", skiprows=1, ndmin=2)
    t, held = (a[:, COLUMNS.index(k)] for k in ("t_fluid_s", "liquid_mass_kg"))
    slag = FluidPhase("slag", 1.0, 1.0, SLAG_CP_J_KGK, SLAG_K_W_MK)   # only its h(T) is used
    t_bin, h_bin = tapped_slag_bins(a, bin_fluid_s)
    T_bin = slag.temperature_K(h_bin)
    fig, (ax1, ax2) = figure(ncols=2)
    ax1.plot(t, held, color="C0", label="full column")
    ax1.axhline(result["reduced_liquid_holdup_kg"], color="k", ls="--", label="1D steady")
    ax1.set_xlabel("fluid time [s]"), ax1.set_ylabel("melt held in the column [kg]"), ax1.legend(fontsize=7)
    ax2.plot(t_bin, T_bin, "o-", color="C3", ms=3, label=f"full column, tapped slag per {bin_fluid_s:g} s")
    ax2.axhline(result["reduced_tap_T_K"], color="k", ls="--", label="1D steady tap")
    ax2.set_xlabel("fluid time [s]"), ax2.set_ylabel("slag tap temperature [K]"), ax2.legend(fontsize=7)
    name = out.name + "_melt.png"
    save(fig, out.parent, name)
    return out.parent / name


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--dt", type=float, default=0.01, help="fluid step of the full column [s]")
    ap.add_argument("--solids-time-factor", type=float, default=100.0, help="solids' time per fluid time [-]")
    ap.add_argument("--t-end", type=float, default=6000.0, help="largest solids' time of the full column [s]")
    ap.add_argument("--window", type=float, default=500.0, help="steady-state window of solids' time [s]")
    ap.add_argument("--record-every", type=float, default=5.0, help="history interval of solids' time [s]")
    ap.add_argument("--diameter", type=float, default=1.0, help="shaft diameter, bottom and top [m]")
    ap.add_argument("--liquid-start", choices=("empty", "reduced"), default="empty",
                    help="the slag phase at the start: empty, or the 1D steady hold-up per cell")
    ap.add_argument("--liquid-window", type=float, default=None,
                    help="with it, the steady state also needs the melt steady over two windows of this much "
                         "fluid time [s] (`LIQUID_TOLERANCE`)")
    ap.add_argument("--liquid-tap-tolerance", type=float, default=LIQUID_TOLERANCE["tap_T_K"],
                    help="the melt's criterion: the tapped slag's temperature between the two windows [K]")
    ap.add_argument("--write-every", type=int, default=0,
                    help="also write OUT.json and the history every this many records (0: at the end only)")
    ap.add_argument("--relax-alpha", type=float, default=0.5,
                    help="under-relaxation of the slag fraction between outer iterations (the steps' solution does "
                         "not depend on it; their outer iterations do)")
    ap.add_argument("--out", type=Path, default=RESULTS / "gasifier_full_vs_1d_moving")
    ap.add_argument("--plot", action="store_true", help="only draw OUT_melt.png from OUT.json and its history")
    args = ap.parse_args(argv)
    if args.plot:
        print(plot_melt(args.out))
        return None
    liquid_tolerance = dict(LIQUID_TOLERANCE, tap_T_K=args.liquid_tap_tolerance)
    sh, steady, wall_1d = steady_1d_shaft(args.diameter)
    parts, info = column_from_shaft(sh, dt_s=args.dt, moving=True, solids_time_factor=args.solids_time_factor,
                                    liquid_from_reduced=args.liquid_start == "reduced", relax_alpha=args.relax_alpha)
    bed = ReactingBed(parts, log=print)
    t1 = time.perf_counter()
    rows, steady_at, means, melt = [], None, None, None
    slag = parts.state.phases[1]
    next_record = 0.0
    while bed.solids_time_s < args.t_end:
        bed.step()
        if bed.solids_time_s + 1e-9 >= next_record:
            rows.append(record(bed, time.perf_counter() - t1))
            next_record += args.record_every
            means = window_means(rows, args.window)
            if args.liquid_window is not None:
                melt = liquid_windows(rows, args.liquid_window, slag)
            if (means is not None and all(abs(means[0][k] - means[1][k]) < tol for k, tol in TOLERANCE.items())
                    and (args.liquid_window is None or liquid_steady(melt, liquid_tolerance))):
                steady_at = bed.solids_time_s
                break
            if args.write_every and len(rows) % args.write_every == 0:
                write_result(args, sh, steady, wall_1d, bed, info, rows, means, melt, None, time.perf_counter() - t1,
                             liquid_tolerance)
            if len(rows) % 20 == 0:
                print(f"t_solids = {bed.solids_time_s:.0f} s, bed surface {rows[-1][2]:.3f} m, "
                      f"T tuyeres {rows[-1][4]:.0f} K, melt held {rows[-1][COLUMNS.index('liquid_mass_kg')]:.2f} kg, "
                      f"wall {rows[-1][-1]:.0f} s", flush=True)
    result = write_result(args, sh, steady, wall_1d, bed, info, rows, means, melt, steady_at,
                          time.perf_counter() - t1, liquid_tolerance)
    print(json.dumps({k: result[k] for k in ("steady", "steady_at_solids_time_s", "difference", "full_wall_s")},
                     default=float))
    return result


if __name__ == "__main__":
    main()
