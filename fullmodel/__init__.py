"""Three-fluid CFD-DEM solver (docs/design.md): grid, fluids, DEM, coupling, melting, driver, outputs.

- `grid`, `fluids`: the finite-volume fluid (N phases sharing one pressure);
- `dem`: the particles; `coupling`: kernels and fluid-particle exchange;
- `setup`: scene -> grid, phase, particles, engine; `melt`: the melting laws per particle;
- `shaft`: the conical shaft's cell mask and DEM walls; `tap`: the single-cell slag tap;
- `driver.run_scene`: the run (``cdmelt run`` with ``model = 'full'``); `output`: results folder,
  ParaView series and the checkpoint.
"""
