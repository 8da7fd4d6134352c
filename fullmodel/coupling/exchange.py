"""Fluid seen by the particles, and the drag and heat exchange laws per particle.

`fluid_at_particles` samples the fluid state at the particle centres with the
mapping kernel. `ParticleExchange` turns it into, per DEM particle (parcel of
n_p constituents of diameter d_m),

- a drag coefficient c >= 0 [kg/s] with F_drag = c (u_f - v) on the whole
  parcel, which the DEM integrates implicitly (`fullmodel.dem.integrate`) and
  the fluid receives as K = sum W c / V (`sources.build_coupling`), and
- a heat conductance G = h pi d_m^2 n_p [W/K], heat to the particle
  G (T_f - T_p).

Both use the toolkit laws the reduced models use (`toolkit.correlations`, and
`toolkit.convection.particle_h_W_m2K_nb` for h), evaluated on the slip Reynolds
number of the constituent, Re = rho_f |u_f - v| d_m / mu_f (thesis Eq. 31, 45).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit

from cdmelt.toolkit.convection import NU_CONSTANT, particle_h_W_m2K_nb
from cdmelt.toolkit.correlations import (DRAG_PAIR_ID, NUSSELT_ID, drag_coefficient_morsi_alexander_nb, drag_pair_K_nb,
                                  relaxation_time_s_nb)
from cdmelt.toolkit.errors import ConfigError, ModelNotAvailableError, ModelRangeError
from cdmelt.toolkit.groups import reynolds_nb

from .kernel import Kernel

MORSI_ALEXANDER = -1
"""Drag id of the single-sphere law; the pairwise laws use `toolkit.correlations.DRAG_PAIR_ID`."""
DRAG_LAWS = ("morsi_alexander",) + tuple(DRAG_PAIR_ID)
NUSSELT_LAWS = tuple(NUSSELT_ID) + ("constant",)
ALPHA_P_FLOOR = 1e-12
"""Floor of alpha_s in K / alpha_s (pairwise drag): exact for Wen–Yu, which is linear in
alpha_s; Ergun applies only for alpha_f <= 0.8, i.e. alpha_s >= 0.2."""


@dataclass
class FluidAtParticles:
    """One fluid phase sampled at the particle centres.

    Attributes
    ----------
    u_m_s : ndarray, (n, 3)
        Fluid velocity (cell-centre velocity sampled with the kernel) [m/s].
    T_K : ndarray, (n,)
        Fluid temperature [K].
    alpha_f : ndarray, (n,)
        Volume fraction of the phase [-].
    alpha_s : ndarray, (n,) or None
        Solid (particle) volume fraction [-], 1 minus all fluid phases; None: 1 - alpha_f
        (one fluid). With a second fluid (the melt) the two differ, and the pairwise drag
        needs the solid's own fraction.
    rho_kg_m3, mu_Pa_s, cp_J_kgK, k_W_mK : float or ndarray (n,)
        Density [kg/m3], viscosity [Pa s], specific heat [J/(kg K)] and
        conductivity [W/(m K)] of the phase: one value for a constant-property phase, or the
        values at each particle (a variable-density gas).
    """

    u_m_s: np.ndarray
    T_K: np.ndarray
    alpha_f: np.ndarray
    rho_kg_m3: float | np.ndarray
    mu_Pa_s: float | np.ndarray
    cp_J_kgK: float | np.ndarray
    k_W_mK: float | np.ndarray
    alpha_s: np.ndarray | None = None

    def solid_fraction(self) -> np.ndarray:
        return 1.0 - self.alpha_f if self.alpha_s is None else self.alpha_s

    def per_particle(self, name: str) -> np.ndarray:
        """Property ``name`` ('rho_kg_m3', 'mu_Pa_s', 'cp_J_kgK' or 'k_W_mK') at each particle, (n,)."""
        return np.ascontiguousarray(np.broadcast_to(np.asarray(getattr(self, name), float), self.T_K.shape))


def fluid_at_particles(kernel: Kernel, x_m, state, phase: int = 0) -> FluidAtParticles:
    """Sample phase `phase` of a `fluids.FlowState` at the particle centres `x_m` (n, 3) [m].

    alpha_f is the phase fraction held by the state, i.e. the one of the last
    fluid step (`FluidSolver.step` sets it from the coupling's alpha_s).
    """
    ph = state.phases[phase]
    u = np.moveaxis(state.cell_velocity_m_s(phase), 0, -1)
    alpha_fluids = sum(f.alpha for f in state.fields)
    return FluidAtParticles(u_m_s=kernel.sample(x_m, u), T_K=kernel.sample(x_m, state.temperature_K(phase)),
                            alpha_f=kernel.sample(x_m, state.fields[phase].alpha), rho_kg_m3=ph.rho_kg_m3,
                            mu_Pa_s=ph.mu_Pa_s, cp_J_kgK=ph.cp_J_kgK, k_W_mK=ph.k_W_mK,
                            alpha_s=kernel.sample(x_m, 1.0 - alpha_fluids))


@njit(cache=True)
def _slip(u, v, i):
    d0 = u[i, 0] - v[i, 0]
    d1 = u[i, 1] - v[i, 1]
    d2 = u[i, 2] - v[i, 2]
    return math.sqrt(d0 * d0 + d1 * d1 + d2 * d2)


@njit(cache=True)
def drag_coefficients_nb(law, d_m, d_flow, n_p, rho_p, v, u, alpha_f, alpha_s, rho_f, mu_f, out):
    """c_i [kg/s] per particle into `out`.

    Morsi–Alexander (law -1): c = m / tau_r with tau_r of thesis Eq. 44 and C_d of
    Eq. 46 (Stokes, c = 3 pi mu d_m n_p, at zero slip). Pairwise laws (the ids of
    DRAG_PAIR_ID): c = K(alpha_s, alpha_f, ...) V_p / alpha_s, the particle's share
    of the cell's exchange K (v_p - u_f) by volume, K on the diameter ``d_flow`` (the constituent's
    d_m, or the flattened diameter of a softened one, `dem.softening`); alpha_s is the solid's own
    fraction (1 - alpha_f with one fluid, less where a second fluid shares the void). rho_f and mu_f
    are the fluid's at each particle, (n,). The volume V_p is always the solid's, from d_m.
    """
    for i in range(d_m.shape[0]):
        slip = _slip(u, v, i)
        volume = n_p[i] * math.pi * d_m[i] ** 3 / 6.0
        if law == MORSI_ALEXANDER:
            Re = reynolds_nb(rho_f[i], slip, d_m[i], mu_f[i])
            Cd = drag_coefficient_morsi_alexander_nb(Re)
            out[i] = rho_p[i] * volume / relaxation_time_s_nb(rho_p[i], d_m[i], mu_f[i], Re, Cd)
        else:
            a_s = max(alpha_s[i], ALPHA_P_FLOOR)
            out[i] = drag_pair_K_nb(law, a_s, alpha_f[i], rho_f[i], mu_f[i], d_flow[i], slip) * volume / a_s


@njit(cache=True)
def conductances_nb(nusselt_id, nu_constant, nu_factor, d_m, n_p, v, u, rho_f, mu_f, cp_f, k_f, out):
    """G_i = h pi d_m^2 n_p [W/K] into `out`; h = factor Nu k_f / d_m (`particle_h_W_m2K_nb`, Gr = 0); the
    fluid's properties rho_f, mu_f, cp_f and k_f are those at each particle, (n,)."""
    for i in range(d_m.shape[0]):
        Pr = cp_f[i] * mu_f[i] / k_f[i]
        h = particle_h_W_m2K_nb(d_m[i], _slip(u, v, i), rho_f[i], mu_f[i], k_f[i], Pr, nusselt_id, nu_constant,
                                nu_factor, 0.0)
        out[i] = h * math.pi * d_m[i] ** 2 * n_p[i]


class ParticleExchange:
    """Drag and heat-exchange laws of the particles with one fluid phase.

    Parameters
    ----------
    drag : str
        'morsi_alexander' (single sphere, thesis §3.4.1, two-phase) or a pairwise
        law of `toolkit.correlations.DRAG_PAIR` ('gidaspow', thesis §3.4.2, ...).
        The scene's 'auto' is resolved by the caller.
    nusselt : str
        A law of `toolkit.correlations.NUSSELT` or 'constant'.
    nusselt_factor : float
        Multiplies Nu [-], > 0 (scene.physics.nusselt_factor).
    nusselt_constant : float
        Nu when nusselt = 'constant' [-] (scene.physics.nusselt_constant).
    """

    def __init__(self, drag: str = "morsi_alexander", nusselt: str = "ranz_marshall", nusselt_factor: float = 1.0,
                 nusselt_constant: float = 2.0):
        if drag not in DRAG_LAWS:
            raise ConfigError(f"drag = {drag!r}; allowed: {DRAG_LAWS}")
        if nusselt == "mixed_convection":
            raise ModelNotAvailableError("nusselt = 'mixed_convection' needs Gr from the fluid's thermal expansion, "
                                         "which the full model's constant-density phases do not carry")
        if nusselt not in NUSSELT_LAWS:
            raise ConfigError(f"nusselt = {nusselt!r}; allowed: {NUSSELT_LAWS}")
        if not nusselt_factor > 0:
            raise ConfigError(f"nusselt_factor = {nusselt_factor!r} is outside the allowed range (0, inf)")
        if not nusselt_constant >= 0:
            raise ConfigError(f"nusselt_constant = {nusselt_constant!r} is outside the allowed range [0, inf)")
        self.drag = drag
        self.nusselt = nusselt
        self.nusselt_factor = float(nusselt_factor)
        self.nusselt_constant = float(nusselt_constant)
        self._drag_id = MORSI_ALEXANDER if drag == "morsi_alexander" else DRAG_PAIR_ID[drag]
        self._nusselt_id = NU_CONSTANT if nusselt == "constant" else NUSSELT_ID[nusselt]

    def drag_coefficient_kg_s(self, particles, fa: FluidAtParticles, flow_diameter_m=None) -> np.ndarray:
        """c_i >= 0 [kg/s], F_drag_i = c_i (u_f - v_i) on the whole DEM particle (`drag_coefficients_nb`);
        the pairwise laws take ``flow_diameter_m`` per particle when given (softened parcels), else d_m."""
        if self._drag_id != MORSI_ALEXANDER:
            bad = ~((fa.alpha_f > 0.0) & (fa.alpha_f <= 1.0))
            if np.any(bad):
                i = int(np.flatnonzero(bad)[0])
                raise ModelRangeError(f"alpha_f = {fa.alpha_f[i]:g} at particle {i} (pid {particles.pid[i]}) is "
                                      f"outside (0, 1] for drag = {self.drag!r}")
        out = np.empty(len(particles))
        d_flow = particles.d_m if flow_diameter_m is None else np.ascontiguousarray(flow_diameter_m, dtype=float)
        drag_coefficients_nb(self._drag_id, particles.d_m, d_flow, particles.n_p, particles.rho, particles.v,
                             np.ascontiguousarray(fa.u_m_s), np.ascontiguousarray(fa.alpha_f),
                             np.ascontiguousarray(fa.solid_fraction()), fa.per_particle("rho_kg_m3"),
                             fa.per_particle("mu_Pa_s"), out)
        return out

    def heat_conductance_W_K(self, particles, fa: FluidAtParticles) -> np.ndarray:
        """G_i = h pi d_m^2 n_p [W/K], h from the Nusselt law on the slip Reynolds number."""
        out = np.empty(len(particles))
        conductances_nb(self._nusselt_id, self.nusselt_constant, self.nusselt_factor, particles.d_m, particles.n_p,
                        particles.v, np.ascontiguousarray(fa.u_m_s), fa.per_particle("rho_kg_m3"),
                        fa.per_particle("mu_Pa_s"), fa.per_particle("cp_J_kgK"), fa.per_particle("k_W_mK"), out)
        return out
