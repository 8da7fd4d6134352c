"""Melt trickling down the 1D bed (three-phase scenes): hold-up closure, liquid energy, gas-liquid heat.

State per cell: liquid mass ``M_l`` [kg] and liquid enthalpy ``E_l`` [J] on the
liquid's own reference, c_p,l (T_l - T_ref). The melt enters at the
temperature of the particle it left; the difference between what it carries on
the solid's reference and on the liquid's is booked in the ledger (model.py).

Hold-up closure (choice (b) of the issue)
-----------------------------------------
Momentum of the liquid is quasi-steady, like that of the gas: gravity, the
pressure gradient the gas sets up, and the pairwise drags of thesis §3.4.2
balance. With w the downward liquid speed and Pi = -dP/dz (gas.py):

    alpha_l (rho_l - rho_g) g = K_ls w + K_gl (v_g + w) + alpha_l Pi,
    alpha_g Pi = K_gs v_g + K_gl (v_g + w).

* liquid-solid: Gidaspow with the solid as p and the liquid as q (alpha_q =
  alpha_l, far below 0.8: the Ergun branch). Its viscous part,
  150 alpha_s^2 mu_l / (alpha_l d_s^2), makes the liquid flux
  alpha_l w ~ alpha_l^3 rho_l g d_s^2 / (150 alpha_s^2 mu_l): the cube law of a
  film draining through the packing, with no free constant. In the glass under
  the wax layer it carries about three quarters of the liquid's weight; the
  gas's pressure gradient and its drag on the droplets carry about an eighth
  each (tests/test_bed1d.py works the numbers).
* gas-liquid: Gidaspow with the liquid as p (droplets of Eq. 51) and the gas as
  q. Eq. 51 puts one droplet in each CFD cell; a 1D cell is the whole cross-
  section times dz, so with V_cell = A dz the droplet size, and with it K_gl and
  the gas-liquid heat, would change with the axial grid. bed1d keeps Eq. 51 but
  with a fixed reference volume: the scene's CFD cell, grid.cell_size_m^3 (the
  thesis's 0.030 m mesh for the wax bed), or, without a [grid], the cube of the
  layer's particle diameter (one droplet per particle-sized volume: an
  assumption, named in the run's warnings). The floor is the thesis code's
  1 mm (DEFINE_PROPERTY droplet_diameter, appendix: MAX(0.001, ...)).

A film closure proper (film thickness on the wetted surface, gas shear on the
film) would need a wetting model and constants the thesis does not give; the
pairwise closure above is the thesis's own, and its grid dependence is removed.

If the gas drag exceeds the liquid's weight at w = 0 (flooding), the liquid
would be carried up; the closure then returns w = 0 and flags the cell, and the
run reports the cells and the liquid they hold (nothing is clipped silently).
With the thesis's pair, droplets at the 1 mm floor are held by the wax bed's
gas, 1.75 rho_g v_g^2 / (d_l (rho_l - rho_g) g) > 1, until the cell's liquid
fraction passes about 2.4e-5: a few milligrams in that run.

The liquid's added resistance to the gas (choice (c)) is the same balance read
from the gas side: alpha_g shrinks by alpha_l in K_gs and v_g, and K_gl adds
to Pi (gas.py); the time series carry the pressure with and without the
liquid, on the same solids, so that the hold-up rise is a number.

Gas-liquid heat: Q = h_gl A_i (T_g - T_l) per volume, A_i = 6 alpha_l/d_l,
h_gl Ranz-Marshall on the droplet with the slip |v_g - v_l| and gas
properties (thesis Eq. 52-53). Liquid-solid heat is off as in the thesis (§3.2 assumption ii) unless
``physics.liquid_solid_heat`` (toolkit.liquid_solid_heat: Onda's wetted area, Ranz-Marshall in the
liquid; model.py books it as its own process, so the ledger closes with it).
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np

from cdmelt.toolkit.correlations import (DROPLET_DIAMETER_MIN_M, drag_pair_K_nb, droplet_diameter_nb,  # noqa: F401
                                  ranz_marshall_nb)
from cdmelt.toolkit.errors import ModelNotAvailableError
from cdmelt.toolkit.groups import nusselt_to_h_nb, reynolds_nb
from cdmelt.toolkit.materials import T_REF_K, wax_liquid_viscosity_Pa_s

#: The liquid speed of a cell is evaluated at no less than this liquid fraction: the speed has a finite
#: limit as the liquid vanishes (the terminal speed of a floor-sized droplet where no solid holds it), and
#: the flux, speed times the cell's liquid, then goes to zero smoothly with the liquid.
ALPHA_L_MIN = 1e-10

#: Liquid viscosity laws by melt property set (thesis Table 5.1 for wax).
LIQUID_VISCOSITY = {"wax_liquid": wax_liquid_viscosity_Pa_s}


def viscosity_table(liquid: str, T_min_K: float, T_max_K: float, n: int = 2001):
    """Tabulate a liquid viscosity law as ln(mu) on a uniform grid in 1/T.

    Linear interpolation in 1/T is exact for an Arrhenius law such as the wax
    law of Table 5.1, mu = 0.001 exp(-4.25 + 1790/T).

    Returns
    -------
    x0, dx : float
        First abscissa 1/T_max [1/K] and spacing [1/K].
    ln_mu : ndarray
        ln(mu / (1 Pa s)) at the abscissae.
    """
    if liquid not in LIQUID_VISCOSITY:
        raise ModelNotAvailableError(f"no viscosity law for the melt {liquid!r}; bed1d knows "
                                     f"{sorted(LIQUID_VISCOSITY)}")
    x = np.linspace(1.0 / T_max_K, 1.0 / T_min_K, n)
    return float(x[0]), float(x[1] - x[0]), np.log(LIQUID_VISCOSITY[liquid](1.0 / x))


@nb.njit(cache=True)
def viscosity_nb(T_K, x0, dx, ln_mu):
    """Viscosity from :func:`viscosity_table` [Pa s]; ends held outside the table."""
    s = (1.0 / T_K - x0) / dx
    s = min(max(s, 0.0), ln_mu.size - 1.0)
    j = min(int(s), ln_mu.size - 2)
    f = s - j
    return math.exp((1.0 - f) * ln_mu[j] + f * ln_mu[j + 1])


@nb.njit(cache=True)
def _liquid_residual(w, alpha_l, alpha_s, alpha_g, v_g, drho_g, rho_l, mu_l, d_s, d_l, rho_g, mu_g,
                     drag_id, K_gs):
    # force balance on the liquid divided by alpha_l, downward positive
    K_gl = drag_pair_K_nb(drag_id, alpha_l, alpha_g, rho_g, mu_g, d_l, v_g + w)
    K_ls = 0.0
    if alpha_s > 0.0 and d_s > 0.0:
        K_ls = drag_pair_K_nb(drag_id, alpha_s, alpha_l, rho_l, mu_l, d_s, w)
    return (drho_g - K_gs * v_g / alpha_g - K_gl / alpha_l * (v_g + w) * (1.0 + alpha_l / alpha_g)
            - K_ls / alpha_l * w)


@nb.njit(cache=True)
def liquid_speed_nb(alpha_l, alpha_s, alpha_g, v_g, rho_l, mu_l, d_s, d_l, rho_g, mu_g, g, drag_id, K_gs):
    """Downward liquid speed w [m/s] from the quasi-steady balance (module docstring).

    Call with alpha_l >= ALPHA_L_MIN.

    Returns
    -------
    w : float
        Downward speed [m/s], >= 0.
    flooded : bool
        True when the gas holds the liquid up (then w = 0).
    """
    drho_g = (rho_l - rho_g) * g
    args = (alpha_l, alpha_s, alpha_g, v_g, drho_g, rho_l, mu_l, d_s, d_l, rho_g, mu_g, drag_id, K_gs)
    if _liquid_residual(0.0, *args) <= 0.0:
        return 0.0, True
    # Newton with a difference derivative, kept inside the bracket [w_lo, w_hi] of the decreasing
    # residual; start from the viscous film speed (or 1 m/s without solid)
    if alpha_s > 0.0 and d_s > 0.0:
        w = drho_g * alpha_l**2 * d_s**2 / (150.0 * alpha_s**2 * mu_l)
    else:
        w = 1.0
    w_lo, w_hi = 0.0, math.inf
    for _ in range(100):
        f = _liquid_residual(w, *args)
        if f > 0.0:
            w_lo = w
        else:
            w_hi = w
        dw = 1e-7 * w
        slope = (_liquid_residual(w + dw, *args) - f) / dw
        w_new = w - f / slope if slope < 0.0 else -1.0
        if not w_lo < w_new < w_hi:
            w_new = 0.5 * (w_lo + w_hi) if w_hi < math.inf else 2.0 * w
        if abs(w_new - w) <= 1e-13 * w_new:
            return w_new, False
        w = w_new
    return w, False


@nb.njit(cache=True)
def gas_liquid_heat_W_nb(M_l, E_l, cp_l, rho_l, d_l, slip, T_g, rho_g, mu_g, k_g, Pr_g):
    """Heat from the gas to the liquid of a cell, h_gl A_i V (T_g - T_l) [W] (thesis Eq. 52-53).

    Written as 6 h_gl/(rho_l d_l) (M_l (T_g - T_ref) - E_l/c_p,l), which is the
    same and stays smooth as the cell's liquid vanishes.
    """
    Nu = ranz_marshall_nb(reynolds_nb(rho_g, slip, d_l, mu_g), Pr_g)
    h = nusselt_to_h_nb(Nu, k_g, d_l)
    return 6.0 * h / (rho_l * d_l) * (M_l * (T_g - T_REF_K) - E_l / cp_l)
