"""Convective heat-transfer coefficient of a particle in a fluid, as every model evaluates it.

One function, so that the lumped and resolved particles, the 1D bed, the reactive
particle and the full model's coupling all turn a Nusselt correlation into h the
same way: h = factor * Nu(Re, Pr, Gr) * k_f / d with Re = rho_f |slip| d / mu_f
(thesis Eq. 5 and the correlations of `toolkit.correlations`).
"""

import numpy as np
from numba import njit

from .correlations import NUSSELT, nusselt_nb
from .errors import ConfigError
from .groups import nusselt_to_h, nusselt_to_h_nb, reynolds, reynolds_nb

NU_CONSTANT = -1
"""Nusselt id meaning "use the given constant Nusselt number" (scene `physics.nusselt = 'constant'`)."""


@njit(cache=True)
def particle_h_W_m2K_nb(d_m, slip_m_s, rho_f_kg_m3, mu_f_Pa_s, k_f_W_mK, Pr_f, nu_id, nu_constant, nu_factor,
                        Gr):
    """Particle-fluid heat-transfer coefficient h [W/(m^2 K)]; 0 for a vanished particle (d <= 0).

    Parameters
    ----------
    d_m : float
        Particle diameter [m] (the constituent particle of a parcel).
    slip_m_s : float
        Speed in the Reynolds number [m/s]: the slip speed (interstitial), or the
        superficial speed where the correlation is written for it (Wakao–Kaguei).
    rho_f_kg_m3, mu_f_Pa_s, k_f_W_mK, Pr_f : float
        Fluid density [kg/m^3], viscosity [Pa s], conductivity [W/(m K)], Prandtl number [-].
    nu_id : int
        `toolkit.correlations.NUSSELT_ID` of the correlation, or `NU_CONSTANT`.
    nu_constant : float
        Nu when nu_id == NU_CONSTANT [-].
    nu_factor : float
        Multiplier on Nu [-] (scene `physics.nusselt_factor`; 1 = the correlation).
    Gr : float
        Grashof number [-] (mixed convection only; ignored by the other correlations).

    Validity: that of the chosen correlation (`toolkit.correlations.validity`).
    """
    if d_m <= 0.0:
        return 0.0
    if nu_id == NU_CONSTANT:
        Nu = nu_constant
    else:
        Nu = nusselt_nb(nu_id, reynolds_nb(rho_f_kg_m3, slip_m_s, d_m, mu_f_Pa_s), Pr_f, Gr)
    return nusselt_to_h_nb(nu_factor * Nu, k_f_W_mK, d_m)


def particle_h_W_m2K(d_m, slip_m_s, rho_f_kg_m3, mu_f_Pa_s, k_f_W_mK, Pr_f, nusselt: str, nu_constant=2.0,
                     nu_factor=1.0, Gr=0.0):
    """Vectorised `particle_h_W_m2K_nb`: h [W/(m^2 K)] for arrays of particles; 0 where d <= 0.

    Parameters
    ----------
    d_m, slip_m_s : array_like
        Particle diameters [m] and speeds in the Reynolds number [m/s] (see `particle_h_W_m2K_nb`).
    rho_f_kg_m3, mu_f_Pa_s, k_f_W_mK, Pr_f : array_like
        Fluid density [kg/m^3], viscosity [Pa s], conductivity [W/(m K)], Prandtl number [-].
    nusselt : str
        A name of `toolkit.correlations.NUSSELT`, or 'constant' (then Nu = ``nu_constant``).
    nu_constant, nu_factor : float
        Nu of 'constant' [-]; multiplier on Nu [-].
    Gr : array_like
        Grashof number [-] ('mixed_convection' only).

    Returns
    -------
    ndarray
        h [W/(m^2 K)], broadcast shape of the inputs.

    Validity: that of the chosen correlation (`toolkit.correlations.validity`).
    Reference: thesis Eq. 5, 29-31 and the correlations of `toolkit.correlations`.
    """
    d = np.asarray(d_m, float)
    alive = d > 0
    d_safe = np.where(alive, d, 1.0)
    if nusselt == "constant":
        Nu = np.broadcast_to(float(nu_constant), np.broadcast(d, slip_m_s).shape)
    elif nusselt in NUSSELT:
        Re = reynolds(rho_f_kg_m3, slip_m_s, d_safe, mu_f_Pa_s)
        extra = {"Gr": Gr} if nusselt == "mixed_convection" else {}
        Nu = NUSSELT[nusselt](Re, Pr_f, **extra)
    else:
        raise ConfigError(f"nusselt = {nusselt!r}; allowed: {sorted(NUSSELT) + ['constant']}")
    return np.where(alive, nusselt_to_h(nu_factor * Nu, k_f_W_mK, d_safe), 0.0)
