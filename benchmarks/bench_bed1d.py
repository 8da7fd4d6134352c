"""Speed and accuracy of the 1D packed bed (reduced.bed1d) on the wax bed of thesis §5.2, and its numbers
against the thesis; the ice-bed mass histories of §4.3.

1. Speed: wall time of the whole wax case (``run_scene`` on validation/cases/wax_bed.toml: 120 cells,
   1500 s simulated, default tolerance), best of 3 after a warm-up run that compiles the numba kernels.
2. Accuracy against the finest grid: the wax case on 14 ... 448 cells at the default tolerance (and
   the scene's 120), each against 896 cells at rtol = 1e-6: melting duration of the wax layer, time
   to half melted, time the liquid reaches the outlet, peak probe pressure. Grids of 56 k cells put
   the layer interfaces (0.15, 0.21 m of 0.56 m) on faces with equal cells everywhere.
3. Against the thesis (report, do not tune): base pressure at y = 0.05 m (stated about 7 mbar, §5.2.2),
   melting duration (about 500 s), the same with latent heat off (the thesis attributes a factor of
   about 2 to latent heat), the pressure rise from liquid hold-up; with the packed-bed default
   Wakao-Kaguei and with the thesis's Ranz-Marshall.
4. Ice bed, §4.3.1: solid mass over time for the inlet conditions (five distinct runs cover the six cases).

Usage::

    PYTHONPATH=. python benchmarks/bench_bed1d.py

writes benchmarks/results/bed1d_speed_accuracy.csv and .png, bed1d_thesis_comparison.csv and
bed1d_ice_bed_mass.csv, and prints the tables.
"""

from __future__ import annotations

import csv
import time
import tomllib
from pathlib import Path


from cdmelt.reduced.bed1d import build_setup, run_scene, run_setup
from cdmelt.reduced.bed1d.model import DEFAULT_RTOL
from cdmelt.toolkit.refdata import stated
from cdmelt.toolkit.scene import load_scene

ROOT = Path(__file__).resolve().parent.parent
RESULTS = Path(__file__).parent / "results"
WAX = ROOT / "validation" / "cases" / "wax_bed.toml"
ICE = ROOT / "validation" / "cases" / "ice_bed_floating.toml"
SWEEP = ROOT / "validation" / "cases" / "sweeps" / "ice_bed_floating_conditions.toml"
GRIDS = (14, 28, 56, 112, 120, 224, 448)
REFERENCE_GRID, REFERENCE_RTOL = 896, 1e-6
LAYER = "layer1_wax"
QUANTITIES = {
    "melting_duration_s": f"melting_duration_s:{LAYER}",
    "half_melted_s": f"half_melted_s:{LAYER}",
    "liquid_at_outlet_s": "liquid_at_outlet_s",
    "p_probe_max_mbar": "p_probe_max_mbar",
}


def best_of_3(fn):
    fn()
    walls = []
    for _ in range(3):
        start = time.perf_counter()
        result = fn()
        walls.append(time.perf_counter() - start)
    return min(walls), result


def speed_accuracy(scene):
    reference = run_setup(build_setup(scene, n_cells=REFERENCE_GRID, rtol=REFERENCE_RTOL), scene)
    rows = []
    for n in GRIDS:
        setup = build_setup(scene, n_cells=n)
        wall, r = best_of_3(lambda: run_setup(setup, scene))
        row = dict(n_cells=n, rtol=DEFAULT_RTOL, wall_s=wall, n_rhs=r.solver["n_rhs"])
        for name, key in QUANTITIES.items():
            row[name] = r.metrics[key]
            row[f"rel_error_{name}"] = (r.metrics[key] - reference.metrics[key]) / reference.metrics[key]
        rows.append(row)
    ref = dict(n_cells=REFERENCE_GRID, rtol=REFERENCE_RTOL, wall_s=reference.wall_time_s,
               n_rhs=reference.solver["n_rhs"], **{n: reference.metrics[k] for n, k in QUANTITIES.items()},
               **{f"rel_error_{n}": 0.0 for n in QUANTITIES})
    return rows + [ref]


def thesis_comparison():
    rows = []

    def add(quantity, model_value, key, note):
        ref = stated(key) if key else None
        rows.append(dict(quantity=quantity, bed1d=model_value, thesis=ref.value if ref else "",
                         unit=ref.unit if ref else note.split("[")[-1].rstrip("]"),
                         rel_difference=(model_value - ref.value) / ref.value if ref else "",
                         thesis_key=key, note=note))

    for label, over in (("wakao_kaguei", []), ("ranz_marshall", ['physics.nusselt="ranz_marshall"'])):
        on = run_scene(load_scene(WAX, over))
        off = run_scene(load_scene(WAX, over + ["physics.latent_heat=false"]))
        m_on, m_off = on.metrics, off.metrics
        dur_on, dur_off = m_on[QUANTITIES["melting_duration_s"]], m_off[QUANTITIES["melting_duration_s"]]
        add(f"base pressure at y = 0.05 m ({label})", m_on["p_probe_base_mbar"], "wax_bed_base_pressure_mbar",
            "before any melt; solids fixed (no softening, no settling)")
        add(f"melting duration ({label})", dur_on, "wax_bed_melting_time_s",
            "0.1 % melted to the last cell removed (beta = 0.95)")
        add(f"melting duration, latent heat off ({label})", dur_off, "", "no thesis number [s]")
        add(f"melting duration, latent heat on / off ({label})", dur_on / dur_off,
            "wax_bed_melting_time_ratio_to_yang",
            "thesis: CD-MELT against Yang et al. (softening, no latent heat), about 2")
        add(f"hold-up pressure rise, peak ({label})", m_on["holdup_pressure_rise_max_Pa"] / 100.0, "",
            "probe pressure with the liquid minus the same solids without it; the thesis calls it small [mbar]")
        add(f"hold-up pressure rise over base pressure ({label})",
            m_on["holdup_pressure_rise_max_Pa"] / 100.0 / m_on["p_probe_base_mbar"], "", "fraction [-]")
        add(f"probe pressure after the layer melted ({label})", float(on.timeseries["p_probe_mbar"][-1]), "",
            "the melted layer leaves a gap: the solids do not settle in bed1d [mbar]")
    return rows


def ice_bed_masses():
    sweep = tomllib.loads(SWEEP.read_text())
    t = None
    columns = {}
    for case in sweep["set"]:
        r = run_scene(load_scene(ICE, case["overrides"]))
        t = r.timeseries["t_s"]
        columns[case["label"]] = r.timeseries["solid_ice_kg"]
        columns[f"{case['label']}_half_melted_s"] = r.metrics["half_melted_s:layer0_ice"]
    return t, columns


def write_csv(path, rows):
    with open(path, "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(rows[0]))
        w.writeheader()
        for row in rows:
            w.writerow({k: (f"{v:.6g}" if isinstance(v, float) else v) for k, v in row.items()})


def chart(rows, path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6.0, 4.2))
    grid_rows = [r for r in rows if r["n_cells"] != REFERENCE_GRID]
    for name, marker in (("melting_duration_s", "o"), ("half_melted_s", "s"), ("liquid_at_outlet_s", "^")):
        ax.loglog([r["wall_s"] for r in grid_rows], [abs(r[f"rel_error_{name}"]) for r in grid_rows],
                  marker=marker, label=name.replace("_", " "))
    for r in grid_rows:
        ax.annotate(str(r["n_cells"]), (r["wall_s"], abs(r["rel_error_melting_duration_s"])), fontsize=7,
                    textcoords="offset points", xytext=(3, 3))
    ax.set_xlabel("wall time of the whole wax case [s]")
    ax.set_ylabel(f"|relative error| against {REFERENCE_GRID} cells")
    ax.set_title("bed1d, wax bed of thesis §5.2 (labels: cells)")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend()
    fig.tight_layout()
    fig.savefig(path, dpi=120)


def main():
    RESULTS.mkdir(exist_ok=True)
    scene = load_scene(WAX)
    wall, r = best_of_3(lambda: run_scene(scene))
    print(f"whole wax case (120 cells, 1500 s, rtol {DEFAULT_RTOL}): {wall:.3f} s wall after compilation; "
          f"ledger closure mass {r.ledger['mass_closure_error']:.1e}, energy {r.ledger['energy_closure_error']:.1e}")
    rows = speed_accuracy(scene)
    write_csv(RESULTS / "bed1d_speed_accuracy.csv", rows)
    chart(rows, RESULTS / "bed1d_speed_accuracy.png")
    print("n_cells  wall_s  melting_duration_s  rel_error  half_melted_s  rel_error")
    for row in rows:
        print(f"{row['n_cells']:7d} {row['wall_s']:7.3f} {row['melting_duration_s']:12.3f} "
              f"{row['rel_error_melting_duration_s']:+.2e} {row['half_melted_s']:10.3f} "
              f"{row['rel_error_half_melted_s']:+.2e}")
    comparison = thesis_comparison()
    write_csv(RESULTS / "bed1d_thesis_comparison.csv", comparison)
    for row in comparison:
        against = (f" vs thesis {row['thesis']:.4g} ({row['rel_difference']:+.1%})" if row["thesis_key"] else "")
        print(f"{row['quantity']}: bed1d {row['bed1d']:.4g} {row['unit']}{against}")
    t, columns = ice_bed_masses()
    mass_rows = [dict(t_s=float(tk), **{k: float(v[k_]) for k, v in columns.items() if not k.endswith("_s")})
                 for k_, tk in enumerate(t)]
    write_csv(RESULTS / "bed1d_ice_bed_mass.csv", mass_rows)
    print("ice bed, time to half melted [s]:", {k: round(v, 2) for k, v in columns.items() if k.endswith("_s")})


if __name__ == "__main__":
    main()
