"""Reduced 1D packed-bed model (docs/design.md).

Axial cells along the flow; per cell the particles of one layer (temperature,
size, count from the toolkit melting laws), the gas (quasi-steady Ergun /
Gidaspow momentum, energy with gas-solid exchange) and, in three-phase scenes,
the melt trickling down. Method of lines with BDF; every step conserves mass
and energy to round-off.

Modules: grid (cells and layers), solids (melting rates), gas (exchange and
pressure), liquid (hold-up and liquid energy), model (assembly, integrator,
ledger), run (scene -> setup -> result, results folder).
"""

from .run import Result, build_setup, run_scene, run_setup, write_results

__all__ = ["Result", "build_setup", "run_scene", "run_setup", "write_results"]
