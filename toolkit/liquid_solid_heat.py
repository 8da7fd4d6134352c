"""Heat between a melt trickling over a packed bed and the particles it wets.

Per unit bed volume, Q_ls = h_ls a_w (T_l - T_s) [W/m^3]:

* a_w, the wetted specific surface, from Onda, Takeuchi & Okumoto's correlation for packed beds
  (J. Chem. Eng. Japan 1 (1968) 56):

      a_w / a_t = 1 - exp(-1.45 (sigma_c/sigma_l)^0.75 Re_l^0.1 Fr_l^-0.05 We_l^0.2),
      Re_l = L / (a_t mu_l),  Fr_l = L^2 a_t / (rho_l^2 g),  We_l = L^2 / (rho_l sigma_l a_t),

  L the superficial liquid mass flux [kg/(m^2 s)], a_t = 6 (1 - eps)/d the particles' specific
  surface [1/m], sigma_l the melt's surface tension and sigma_c the critical surface tension of the
  packing [N/m] (data/onda_critical_surface_tension.csv). Fitted for 0.04 < Re_l < 500,
  1.2e-8 < We_l < 0.27, 2.5e-9 < Fr_l < 1.8, 0.3 < sigma_c/sigma_l < 2 (:func:`onda_validity`);
* h_ls on the wetted surface, Ranz & Marshall (Chem. Eng. Prog. 48 (1952) 141) for the particle in the
  liquid, Nu = 2 + 0.6 Re^0.5 Pr^(1/3) with the liquid's properties and its interstitial speed.
"""

from __future__ import annotations

import math

import numba as nb

from . import refdata
from .correlations import ranz_marshall_nb
from .errors import ConfigError
from .groups import nusselt_to_h_nb, reynolds_nb

#: Validity ranges of Onda's wetted-area correlation: (low, high) of Re_l, We_l, Fr_l, sigma_c/sigma_l.
ONDA_RANGES = dict(Re_l=(0.04, 500.0), We_l=(1.2e-8, 0.27), Fr_l=(2.5e-9, 1.8), sigma_ratio=(0.3, 2.0))


@nb.njit(cache=True)
def wetted_fraction_nb(L_kg_m2s, a_t_m, mu_l, rho_l, sigma_l, sigma_c, g):
    """Onda's wetted share a_w/a_t of the particles' surface [-] (module docstring); 0 without liquid flux."""
    if L_kg_m2s <= 0.0 or a_t_m <= 0.0:
        return 0.0
    Re = L_kg_m2s / (a_t_m * mu_l)
    Fr = L_kg_m2s * L_kg_m2s * a_t_m / (rho_l * rho_l * g)
    We = L_kg_m2s * L_kg_m2s / (rho_l * sigma_l * a_t_m)
    x = 1.45 * (sigma_c / sigma_l) ** 0.75 * Re**0.1 * Fr**-0.05 * We**0.2
    return 1.0 - math.exp(-x)


@nb.njit(cache=True)
def film_h_W_m2K_nb(w_m_s, d_m, rho_l, mu_l, k_l, cp_l):
    """Liquid-side coefficient h_ls on the wetted surface, Ranz-Marshall in the liquid [W/(m^2 K)]."""
    Re = reynolds_nb(rho_l, abs(w_m_s), d_m, mu_l)
    return nusselt_to_h_nb(ranz_marshall_nb(Re, cp_l * mu_l / k_l), k_l, d_m)


@nb.njit(cache=True)
def wetted_h_W_m2K_nb(w_m_s, d_m, alpha_l, a_t_m, rho_l, mu_l, k_l, cp_l, sigma_l, sigma_c, g):
    """Heat per unit of the particles' whole surface and kelvin, h_ls a_w/a_t [W/(m^2 K)].

    w: the liquid's interstitial speed past the particles [m/s], alpha_l its volume fraction (the
    superficial mass flux L = rho_l alpha_l w), a_t the particles' specific surface [1/m]; times the
    particles' surface and (T_l - T_s) it is Q_ls of the module docstring. The 1D bed and the full
    model both take Q_ls from here.
    """
    f_w = wetted_fraction_nb(rho_l * alpha_l * w_m_s, a_t_m, mu_l, rho_l, sigma_l, sigma_c, g)
    return film_h_W_m2K_nb(w_m_s, d_m, rho_l, mu_l, k_l, cp_l) * f_w


def critical_surface_tension_N_m(solid_class, scene) -> float:
    """Critical surface tension of a class's surface for Onda's wetted area [N/m]: given, or by material."""
    if solid_class.critical_surface_tension_N_m is not None:
        return solid_class.critical_surface_tension_N_m
    table, _ = refdata.read_table("onda_critical_surface_tension.csv")
    rows = table[table["material"] == solid_class.material]
    if not len(rows):
        i = [c.name for c in scene.solids].index(solid_class.name)
        raise ConfigError(f"solids[{i}].critical_surface_tension_N_m: physics.liquid_solid_heat = true needs it for "
                          f"material {solid_class.material!r} (not in data/onda_critical_surface_tension.csv); "
                          "allowed [0.001, 1.0] N/m")
    return float(rows["sigma_c_N_m"].iloc[0])


def onda_validity(L_kg_m2s, a_t_m, mu_l, rho_l, sigma_l, sigma_c, g=9.81) -> list[str]:
    """Names of the groups outside Onda's fitted ranges, with their values (empty when inside)."""
    Re = L_kg_m2s / (a_t_m * mu_l)
    groups = dict(Re_l=Re, We_l=L_kg_m2s**2 / (rho_l * sigma_l * a_t_m),
                  Fr_l=L_kg_m2s**2 * a_t_m / (rho_l**2 * g), sigma_ratio=sigma_c / sigma_l)
    return [f"{k} = {v:.3g} outside [{ONDA_RANGES[k][0]:g}, {ONDA_RANGES[k][1]:g}]"
            for k, v in groups.items() if not ONDA_RANGES[k][0] <= v <= ONDA_RANGES[k][1]]


__all__ = ["ONDA_RANGES", "wetted_fraction_nb", "film_h_W_m2K_nb", "wetted_h_W_m2K_nb",
           "critical_surface_tension_N_m", "onda_validity"]
