"""The melt's pressure force on the DEM particles with three fluids (``physics.liquid_buoyancy``).

The gas and the liquid share one pressure p, in whose momentum both phases carry gravity
(`fullmodel.setup`), so p is the full one. A particle of volume V whose surrounding void holds the
liquid by the share phi_l = alpha_l / (alpha_g + alpha_l) feels the liquid's part of the surface
pressure, F_l = -phi_l V grad p, and the gas's on the rest, taken as the gas's hydrostatic buoyancy
(1 - phi_l) rho_g g V as with the switch off (the DEM's m g (1 - rho_f / rho) with rho_f =
(1 - phi_l) rho_g). In a still liquid column (phi_l = 1, grad p = rho_l g) the two sum to the liquid's
buoyancy rho_l g V; in a gas-filled void (phi_l = 0) nothing changes. Each phase's momentum holds its
own -alpha grad p, so the particles' -alpha_s grad p needs no reaction term in the fluids.

grad p per cell is the mean of its faces' differences (p_b - p_a)/h between fluid cells (one-sided at
a wall or the domain's edge), sampled at the particle with the coupling kernel, as are the fractions.
The force is set with the liquid's drag after each fluid step and held over the next step's DEM
sub-steps, as the drag is.
"""

from __future__ import annotations

import numpy as np

from ..grid import sl


def pressure_gradient_Pa_m(grid, p_Pa: np.ndarray) -> np.ndarray:
    """Cell-centred grad p [Pa/m], shape grid.shape + (3,): per axis the mean of the cell's face
    differences whose both sides are fluid cells; 0 where a cell has none."""
    out = np.zeros(grid.shape + (3,))
    fluid = grid.fluid
    for d in range(3):
        if grid.shape[d] < 2:
            continue
        lo, hi = sl(d, slice(None, -1)), sl(d, slice(1, None))
        valid = fluid[lo] & fluid[hi]
        face = np.where(valid, (p_Pa[hi] - p_Pa[lo]) / grid.h[d], 0.0)
        total = np.zeros(grid.shape)
        count = np.zeros(grid.shape)
        total[lo] += face
        total[hi] += face
        count[lo] += valid
        count[hi] += valid
        out[..., d] = np.where(count > 0, total / np.where(count > 0, count, 1.0), 0.0)
    return out


def liquid_share(kernel, x_m, state) -> np.ndarray:
    """phi_l = alpha_l / (alpha_g + alpha_l) at the particle centres [-] (0 where no fluid is sampled)."""
    a_g = kernel.sample(x_m, state.fields[0].alpha)
    a_l = kernel.sample(x_m, state.fields[1].alpha)
    both = a_g + a_l
    return np.where(both > 0.0, a_l / np.where(both > 0.0, both, 1.0), 0.0)


def liquid_pressure_force_N(kernel, particles, state) -> tuple[np.ndarray, np.ndarray]:
    """(F_l [N] shape (n, 3), phi_l [-] shape (n,)) of the module docstring at the particles."""
    x = particles.x
    phi = liquid_share(kernel, x, state)
    grad = kernel.sample(x, pressure_gradient_Pa_m(kernel.grid, state.p_Pa))
    return -(phi * particles.volume_m3)[:, None] * grad, phi


class LiquidBuoyancy:
    """Applies the melt's pressure force to the particles: ``apply`` after the liquid's drag was set."""

    def __init__(self, rho_gas_kg_m3: float):
        self.rho_gas_kg_m3 = float(rho_gas_kg_m3)

    def apply(self, kernel, particles, state):
        """Add F_l to ``F_fluid_N`` and set the gas's buoyancy density (1 - phi_l) rho_g (in place)."""
        if not len(particles):
            return
        F, phi = liquid_pressure_force_N(kernel, particles, state)
        particles.F_fluid_N += F
        particles.rho_fluid_kg_m3[:] = (1.0 - phi) * self.rho_gas_kg_m3


__all__ = ["pressure_gradient_Pa_m", "liquid_share", "liquid_pressure_force_N", "LiquidBuoyancy"]
