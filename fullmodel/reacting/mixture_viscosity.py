"""Closures that give an ideal-gas phase its mixture's viscosity (and conductivity) per cell from (T, Y).

`MixtureViscosity` is a `fullmodel.fluids.viscosity` closure (``FluidSolver(closure=...)``): for a phase with
`FluidPhase.ideal_gas` the viscosity of each fluid cell is the mixture-averaged (Wilke) viscosity of its
temperature and mass fractions from Cantera's species fits (`toolkit.gas_thermo`, 200-6000 K), in place of
the phase's constant ``mu_Pa_s``; any other phase gets the `Laminar` closure's value. The solver takes the
viscosity at the step's start (its T and Y). Laminar: no eddy viscosity.
"""
from __future__ import annotations

import numba as nb
import numpy as np

from cdmelt.toolkit.errors import ModelRangeError
from cdmelt.toolkit.gas_thermo import (
    N_SPECIES,
    gas_thermo_data,
    mixture_conductivity_W_mK_nb,
    mixture_viscosity_Pa_s_nb,
)

from ..fluids.viscosity import Laminar


@nb.njit(cache=True)
def _viscosities_nb(data, T_K, Y, out):
    """Wilke viscosity [Pa s] of each state: T (n,), Y (n, 8)."""
    for i in range(T_K.shape[0]):
        out[i] = mixture_viscosity_Pa_s_nb(data, T_K[i], Y[i])


@nb.njit(cache=True)
def _conductivities_nb(data, T_K, Y, out):
    """Mixture-averaged conductivity [W/(m K)] of each state: T (n,), Y (n, 8)."""
    for i in range(T_K.shape[0]):
        out[i] = mixture_conductivity_W_mK_nb(data, T_K[i], Y[i])


def _per_cell(kernel, grid, T_K, Y, outside):
    """``kernel`` on every fluid cell's (T, Y) (T checked against the fits' range), ``outside`` elsewhere."""
    data = gas_thermo_data()
    T = np.asarray(T_K, dtype=float)
    lo, hi = data.T_min_K, data.T_max_K
    bad = grid.fluid & ~(np.isfinite(T) & (T >= lo) & (T <= hi))
    if np.any(bad):
        cell = tuple(int(i) for i in np.argwhere(bad)[0])
        raise ModelRangeError(f"gas temperature {T[cell]:g} K at cell {cell} is outside the transport fits' "
                              f"range [{lo}, {hi}] K")
    values = np.full(grid.shape, float(outside))
    cells = np.flatnonzero(grid.fluid.ravel())
    Yc = np.ascontiguousarray(np.asarray(Y, dtype=float).reshape(N_SPECIES, -1)[:, cells].T)
    out = np.empty(cells.size)
    kernel(data, np.ascontiguousarray(T.ravel()[cells]), Yc, out)
    values.ravel()[cells] = out
    return values


class MixtureViscosity(Laminar):
    """mu(T, Y) per cell of an ideal-gas phase (module docstring); other phases as `Laminar`.

    Example::

        solver = FluidSolver(grid, settings, MixtureViscosity(), inlets=inlets)
    """

    name = "laminar_mixture"

    def effective_viscosity_Pa_s(self, phase, fields, grid) -> np.ndarray:
        if phase.ideal_gas is None:
            return super().effective_viscosity_Pa_s(phase, fields, grid)
        return _per_cell(_viscosities_nb, grid, fields.T_K, fields.Y, phase.mu_Pa_s)


class MixtureTransport(MixtureViscosity):
    """`MixtureViscosity` plus the gas's conductivity per cell from (T, Y) (module docstring).

    Example::

        solver = FluidSolver(grid, settings, MixtureTransport(), inlets=inlets)
    """

    name = "laminar_mixture_transport"

    def effective_conductivity_W_mK(self, phase, T_K, Y, grid) -> np.ndarray:
        """Conductivity [W/(m K)] of an ideal-gas phase per cell at T_K (grid shape) and Y ((8,) + grid shape)."""
        return _per_cell(_conductivities_nb, grid, T_K, Y, phase.k_W_mK)
