"""Particle–fluid coupling of the full model (docs/design.md, thesis Eq. 1–5, 16).

kernel    particle-to-cell mapping (cell, Gaussian): matrix, deposit, sample
exchange  fluid sampled at the particles; drag coefficient and heat conductance per particle
sources   melt sources accumulated over a fluid step; the per-cell `fluids.Coupling`

Per fluid step: ``fa = fluid_at_particles(kernel, x, state)``; ``c =
exchange.drag_coefficient_kg_s(p, fa)`` and ``G = exchange.heat_conductance_W_K(p,
fa)``; set ``p.drag_coef_kg_s = c`` and ``p.u_fluid_m_s = fa.u_m_s`` for the DEM
sub-steps (implicit drag); collect the melt in `CellSources`; then
``build_coupling(kernel, p, c, G, src, dt)`` for `FluidSolver.step`.
"""
from .exchange import FluidAtParticles, ParticleExchange, fluid_at_particles
from .kernel import Kernel, make_kernel
from .sources import CellSources, build_coupling

__all__ = ["make_kernel", "Kernel", "FluidAtParticles", "fluid_at_particles", "ParticleExchange", "CellSources",
           "build_coupling"]
