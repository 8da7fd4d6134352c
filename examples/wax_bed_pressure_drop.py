"""The pressure drop of the wax bed (thesis §5.2): the 1D packed-bed model against Ergun by hand.

Air at 363.15 K and 0.6 m/s flows up through glass beads, a wax layer and more glass beads. The 1D bed
reports the pressure at the probe (y = 0.05 m) before the wax melts and how the melt held up in the bed
raises it; the dry value is Ergun's equation summed over the bed above the probe.

    python examples/wax_bed_pressure_drop.py [OUT]
"""

import sys

import cdmelt
from cdmelt.toolkit.correlations import ergun_pressure_gradient_Pa_m
from cdmelt.toolkit.derived import fluid_state


def main(out: str = "results/wax_bed") -> None:
    scene_file = cdmelt.example_scene("wax_bed.toml")
    scene = cdmelt.load_scene(scene_file)

    result = cdmelt.run(scene_file, out)  # the plan picks the 1D bed
    metrics = result.summary["metrics"]
    ts = result.timeseries()
    print(f"1D bed: probe pressure {metrics['p_probe_base_mbar']:.3f} mbar dry, at most {metrics['p_probe_max_mbar']:.3f} "
          f"mbar while the melt is held up (+{metrics['holdup_pressure_rise_max_Pa']:.1f} Pa); "
          f"wax layer melted at {metrics['layer_melted_s:layer1_wax']:.0f} s")
    print(f"        the melt first leaves the bed at {metrics['liquid_at_outlet_s']:.0f} s; at most "
          f"{ts['liquid_in_bed_kg'].max():.3f} kg of liquid in the bed")

    # Ergun by hand: each layer's gradient times its length above the probe, air at the inlet state.
    air = fluid_state(scene)
    probe_m, bottom_m, dp_Pa = scene.bed.pressure_probe_height_m, 0.0, 0.0
    for layer in scene.bed.layers:
        top_m = bottom_m + layer.height_m
        length_m = max(0.0, top_m - max(bottom_m, probe_m))
        d_m = scene.solid_class(layer.solid).diameter_m
        dp_Pa += ergun_pressure_gradient_Pa_m(scene.fluid.velocity_m_s, layer.void_fraction, d_m,
                                              air.density_kg_m3, air.viscosity_Pa_s) * length_m
        bottom_m = top_m
    print(f"Ergun by hand: {dp_Pa / 100:.3f} mbar above the probe (1D bed at t = 0: {ts['p_probe_mbar'].iloc[0]:.3f} mbar)")


if __name__ == "__main__":
    main(*sys.argv[1:2])
