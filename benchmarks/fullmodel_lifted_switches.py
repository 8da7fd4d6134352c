"""What each lifted assumption changes in two small full-model runs, each switch on and off (same mesh).

- the 12-sphere floating ice bed (tests/test_fullmodel_driver.py) for 2 s at 272.5 K: contact
  conduction with walls of 2 W/(m K) (ASSUMED) at the water's 299.15 K;
- the fixed wax parcel N_p = 3 at 321 K in rising air (tests/test_fullmodel_three_fluid.py) for 10 s:
  liquid-solid heat, the melt's pressure force.

Writes benchmarks/results/fullmodel_lifted_switches.md. Usage:
    python benchmarks/fullmodel_lifted_switches.py
"""

from __future__ import annotations

import tempfile
from pathlib import Path

from cdmelt.fullmodel import driver
from cdmelt.toolkit.scene import load_scene

ROOT = Path(__file__).resolve().parents[1]
CASES = ROOT / "validation" / "cases"
BED = ["solids.ice.count=12", "numerics.output_interval_s=0.5", "grid.kernel=gaussian", "numerics.t_end_s=2.0",
       "solids.ice.T_initial_K=272.5", "outputs.fields=false"]
PARCEL = ["geometry.shape=box", "geometry.size_m=[0.09,0.03,0.3]", "geometry.flow_axis=z", "grid.cell_size_m=0.03",
          "grid.kernel=cell", "scene.model=full", "dem.dt_s=1e-3", "solids.wax.position_m=[0.045,0.015,0.165]",
          "numerics.dt_s=1.0", "numerics.t_end_s=10", "numerics.output_interval_s=5", "solids.wax.T_initial_K=321",
          "outputs.fields=false"]
RUNS = [
    ("ice bed", "off", "ice_bed_floating.toml", BED, []),
    ("ice bed", "contact conduction", "ice_bed_floating.toml", BED,
     ["physics.contact_conduction=true", "physics.wall_conductivity_W_mK=2.0"]),
    ("wax parcel", "off", "wax_parcel.toml", PARCEL, []),
    ("wax parcel", "liquid-solid heat", "wax_parcel.toml", PARCEL, ["physics.liquid_solid_heat=true"]),
    ("wax parcel", "liquid buoyancy", "wax_parcel.toml", PARCEL, ["physics.liquid_buoyancy=true"]),
]


def main():
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for case, switch, toml, base, more in RUNS:
            scene = load_scene(CASES / toml, base + more)
            run = driver.FullRun(scene, packing_cache=Path(tmp) / "packings")
            m0 = float(run.particles.mass_kg.sum())
            for _ in range(int(round(scene.numerics.t_end_s / scene.numerics.dt_s))):
                run.step()
            wall = run.ledger.flows.get("wall_conduction", {}).get("energy_J", 0.0)
            tot = run.heat_sources.totals_J if run.heat_sources is not None else {}
            rows.append((case, switch, m0 - float(run.particles.mass_kg.sum()), run.stores()["particles"]["energy_J"],
                         tot.get("liquid_solid", 0.0), tot.get("contact_gross", 0.0), wall,
                         run.max_closure["energy_J"]))
    lines = ["# Lifted assumptions in small full-model runs, each switch on and off",
             "", "`python benchmarks/fullmodel_lifted_switches.py` (module docstring: the cases).", "",
             "| case | switch on | solid melted [kg] | particles' energy at the end [J] | liquid-solid heat into "
             "the particles [J] | contact heat, summed magnitudes [J] | heat from the walls [J] "
             "| ledger energy max rel. error |", "|---|---|---|---|---|---|---|---|"]
    lines += [f"| {c} | {w} | {dm:.6g} | {e:.8g} | {ql:.4g} | {qc:.4g} | {q:.4g} | {err:.2g} |"
              for c, w, dm, e, ql, qc, q, err in rows]
    out = ROOT / "benchmarks" / "results" / "fullmodel_lifted_switches.md"
    out.write_text("\n".join(lines) + "\n")
    print("\n".join(lines))


if __name__ == "__main__":
    main()
