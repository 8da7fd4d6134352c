"""A short full CFD-DEM run, read back with pandas.

Twelve ice spheres of the floating bed of thesis §4.3.1 in water at 303.15 K and 0.1 m/s, 5 s of
simulated time (about half a minute). The run writes summary.json, timeseries.csv and ParaView series:
open OUT/fields/fluid.pvd and OUT/particles/particles.pvd in ParaView.

    python examples/full_run_pandas.py [OUT]
"""

import sys
from pathlib import Path

import pandas as pd

import cdmelt


def main(out: str = "results/ice_bed_small") -> None:
    out = Path(out)
    cdmelt.run(cdmelt.example_scene("ice_bed_floating.toml"), out,
               overrides=["solids.ice.count=12", "numerics.t_end_s=5.0"])

    ts = pd.read_csv(out / "timeseries.csv", index_col="t_s")
    print(ts[["solid_mass_kg", "n_particles", "mean_T_particle_K", "heat_rate_W", "fluid_T_out_K"]].to_string())
    melted = 1.0 - ts["solid_mass_kg"].iloc[-1] / ts["solid_mass_kg"].iloc[0]
    print(f"ice melted in {ts.index[-1]:g} s: {melted:.1%}; worst ledger error mass "
          f"{ts['ledger_mass_rel_error'].abs().max():.1e}, energy {ts['ledger_energy_rel_error'].abs().max():.1e}")
    print("ParaView:", out / "fields" / "fluid.pvd", "and", out / "particles" / "particles.pvd")


if __name__ == "__main__":
    main(*sys.argv[1:2])
