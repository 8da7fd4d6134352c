"""How long does an ice sphere take to melt? The reduced single-particle model, from Python.

The 36 mm ice sphere of thesis §4.2.1 (257.15 K, in water at 299.15 K and 0.06 m/s), run with the
lumped model under three Nusselt laws: the choice of correlation alone moves the melt time.

    python examples/particle_melt_time.py [OUT]
"""

import sys
from pathlib import Path

import cdmelt


def main(out_root: str = "results/particle_melt_time") -> None:
    out_root = Path(out_root)
    scene = cdmelt.example_scene("single_ice_sphere.toml")

    plan = cdmelt.plan(scene)
    why = {d.topic: d.why for d in plan.decisions}["model"]
    print(f"cdmelt plan would choose the {plan.model} model ({why}); here the lumped one, for speed")

    for law in ("ranz_marshall", "whitaker", "melissari_argyropoulos"):
        result = cdmelt.run(scene, out_root / law, model="lumped", overrides=[f"physics.nusselt={law}"])
        ice = result.summary["metrics"]["ice"]
        print(f"{law:>24}: melting starts at {ice['t_melt_start_s']:6.1f} s, removed at {ice['t_removed_s']:6.1f} s "
              f"(heat taken {ice['heat_in_J']:.0f} J, energy ledger error {ice['ledger_error']:.1e})")


if __name__ == "__main__":
    main(*sys.argv[1:2])
