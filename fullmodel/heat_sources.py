"""Heat into the DEM particles beside the gas's convection: the melt over the particles it wets
(``physics.liquid_solid_heat``) and contact conduction (``physics.contact_conduction``).

The melting laws (`fullmodel.melt`) take one heat input per particle, a conductance G to a fluid at
T_f. With the liquid's G_l (T_l - T) and a contact heat rate Q_c held over the fluid step, the
particle's heat input is exactly

    G_g (T_g - T) + G_l (T_l - T) + Q_c = G (T_e - T),   G = G_g + G_l,
    T_e = (G_g T_g + G_l T_l + Q_c) / G,

so the laws run unchanged on (G, T_e) (`fold`). Over the time t a particle was heated (the fluid
step, or up to its removal) the laws took q; with T_m = T_e - q / (G t) its mean temperature, the
shares are q_l = G_l (T_l - T_m) t, q_c = Q_c t and the gas's the rest, q - q_l - q_c (`split`), so they
sum to q. Contact heat between particles sums to zero over a step of whole contacts; a particle removed
within the step stops conducting while its partners go on, and the heat its contacts would still have
brought, Q_c (dt - t), goes with its melt to the liquid (the one fluid) at its last position. Wall
contacts conduct from walls at ``physics.wall_temperature_K`` (the fluid's inlet temperature when
none): a boundary flow of the ledger, ``wall_conduction``. Q_c is taken on the temperatures at the step's
start (explicit in the contacts): a fluid step with dt sum H / (m c_p) >= 1 for a particle, H its
contacts' conductances, stops naming it.

G_l is the liquid-solid law of the 1D bed (`toolkit.liquid_solid_heat`: Onda's wetted area, Ranz-
Marshall in the liquid) on the liquid at the particle: its fraction alpha_l, its speed past the
particle |u_l - v|, the particles' specific surface 6 alpha_s / d and the liquid's mu(T_l).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numba as nb
import numpy as np

from cdmelt.toolkit.errors import ConfigError, ModelRangeError
from cdmelt.toolkit.liquid_solid_heat import critical_surface_tension_N_m, wetted_h_W_m2K_nb

from .coupling import fluid_at_particles
from .dem.conduction import (conduction_data_from_scene, pair_conductance_nb, pair_heat_nb,
                             wall_conductance_nb, wall_heat_nb)


class LiquidHeatData(NamedTuple):
    """What the liquid-solid law needs besides the liquid at the particles (plain floats and arrays)."""

    sigma_c_class_N_m: np.ndarray   # (n_classes,), critical surface tension of each class's surface [N/m]
    sigma_l_N_m: float              # surface tension of the melt [N/m]
    k_l_W_mK: float                 # conductivity of the melt [W/(m K)]
    cp_l_J_kgK: float               # specific heat of the melt [J/(kg K)]
    rho_l_kg_m3: float              # density of the melt [kg/m^3]
    g_m_s2: float                   # gravity [m/s^2]


@nb.njit(cache=True)
def liquid_conductances_nb(d_m, n_p, cls, w_m_s, alpha_l, alpha_s, mu_l, sigma_c, sigma_l, k_l, cp_l, rho_l, g, out):
    """G_l = h_ls (a_w/a_t) pi d^2 N_p [W/K] per particle into ``out`` (module docstring)."""
    for i in range(d_m.shape[0]):
        a_t = 6.0 * max(alpha_s[i], 0.0) / d_m[i]
        h = wetted_h_W_m2K_nb(w_m_s[i], d_m[i], max(alpha_l[i], 0.0), a_t, rho_l, mu_l[i], k_l, cp_l, sigma_l,
                              sigma_c[cls[i]], g)
        out[i] = h * math.pi * d_m[i] * d_m[i] * n_p[i]


def liquid_conductance_W_K(kernel, particles, state, liquid_phase, data: LiquidHeatData):
    """(G_l [W/K], T_l [K]) at each particle from the liquid phase (phase 1) of ``state``."""
    p = particles
    fa = fluid_at_particles(kernel, p.x, state, phase=1)
    w = np.linalg.norm(fa.u_m_s - p.v, axis=1)
    mu = np.asarray(liquid_phase.viscosity_Pa_s(np.maximum(fa.T_K, 1.0)), float)
    out = np.empty(len(p))
    liquid_conductances_nb(p.d_m, p.n_p, p.cls, w, np.ascontiguousarray(fa.alpha_f), np.ascontiguousarray(fa.alpha_s),
                           mu, data.sigma_c_class_N_m, data.sigma_l_N_m, data.k_l_W_mK, data.cp_l_J_kgK,
                           data.rho_l_kg_m3, data.g_m_s2, out)
    return out, fa.T_K


@nb.njit(cache=True)
def contact_conductance_sums_nb(x, radius, cls, pair_i, pair_j, k_class, k_wall, wall_kinds, wall_params, out):
    """Sum of each particle's contact conductances H [W/K] (pairs of the list that overlap; walls when k_wall > 0)."""
    for p in range(pair_i.shape[0]):
        i, j = pair_i[p], pair_j[p]
        H = pair_conductance_nb(x, radius, cls, k_class, i, j)
        out[i] += H
        out[j] += H
    if k_wall > 0.0:
        for i in range(x.shape[0]):
            for w in range(wall_kinds.shape[0]):
                out[i] += wall_conductance_nb(x, radius, cls, k_class, k_wall, wall_kinds, wall_params, i, w)


class Folded(NamedTuple):
    """The heat inputs of a step folded into the melting laws' one (`fold`), kept to split their heat."""

    G_W_K: np.ndarray       # G_g + G_l
    T_e_K: np.ndarray       # effective fluid temperature
    G_l_W_K: np.ndarray
    T_l_K: np.ndarray
    Q_c_W: np.ndarray       # contact heat rate, pairs and walls
    wall_W: float           # the walls' share of sum(Q_c)


def fold(G_g, T_g, G_l, T_l, Q_c, wall_W: float = 0.0) -> Folded:
    """(G, T_e) of the module docstring; ModelRangeError where G = 0 but heat must enter."""
    G = G_g + G_l
    bad = (G <= 0.0) & ((Q_c != 0.0) | (G_l != 0.0))
    if np.any(bad):
        i = int(np.flatnonzero(bad)[0])
        raise ModelRangeError(f"particle {i}: contact or liquid heat with a total conductance G = {G[i]:g} W/K; "
                              "the melting laws need G > 0 (a Nusselt number above 0)")
    safe = np.where(G > 0.0, G, 1.0)
    T_e = np.where(G > 0.0, (G_g * T_g + G_l * T_l + Q_c) / safe, T_g)
    return Folded(G, T_e, G_l, T_l, Q_c, float(wall_W))


def split(folded: Folded, heat_J, heated_s):
    """(gas, liquid, contact) shares [J] of the laws' heat q over the times ``heated_s`` (module docstring)."""
    f = folded
    t = np.asarray(heated_s, float)
    G = np.where(f.G_W_K > 0.0, f.G_W_K, 1.0)
    T_m = f.T_e_K - np.where(t > 0.0, heat_J / (G * np.where(t > 0.0, t, 1.0)), 0.0)
    q_l = f.G_l_W_K * (f.T_l_K - T_m) * t
    q_c = f.Q_c_W * t
    return heat_J - q_l - q_c, q_l, q_c


class HeatSources:
    """The switched-on heat inputs of a run (`from_scene` gives None when both are off)."""

    def __init__(self, conduction=None, liquid: LiquidHeatData | None = None, liquid_phase=None, cp_class=None,
                 dt_s: float = 0.0):
        self.conduction = conduction
        self.cp_class_J_kgK = None if cp_class is None else np.asarray(cp_class, float)   # for the step's check
        self.dt_s = float(dt_s)
        self.liquid = liquid
        self.liquid_phase = liquid_phase
        # heat into the particles so far [J]: from the liquid, through contacts (net, and summed magnitudes)
        self.totals_J = {"liquid_solid": 0.0, "contact": 0.0, "contact_gross": 0.0}

    @classmethod
    def from_scene(cls, scene, setup, implicit: bool = True):
        """The scene's switched-on inputs; liquid-solid heat needs the implicit particle heat (the liquid's
        heat capacity in a cell can be far below what it exchanges in a step)."""
        phys = scene.physics
        if not (phys.contact_conduction or phys.liquid_solid_heat):
            return None
        if phys.liquid_solid_heat and not implicit:
            raise ConfigError("physics.particle_heat = 'explicit' with physics.liquid_solid_heat = true: the "
                              "liquid-solid heat is implicit in the liquid; allowed 'implicit' or 'auto'")
        conduction = None
        if phys.contact_conduction:
            conduction = conduction_data_from_scene(scene)
            if setup.engine is not None:
                T_w = phys.wall_temperature_K if phys.wall_temperature_K is not None else scene.fluid.T_K
                conduction = conduction._replace(T_wall_K=np.full(len(setup.engine.wall_kinds), float(T_w)))
        liquid = None
        if phys.liquid_solid_heat:
            lq = setup.liquid
            if lq is None:
                raise ConfigError("physics.liquid_solid_heat = true needs the melt as its own phase (three fluids: "
                                  "physics.liquid_phase = 'auto' or 'on' with a liquid); allowed false with one fluid")
            sigma_c = np.array([critical_surface_tension_N_m(s, scene) for s in scene.solids], float)
            liquid = LiquidHeatData(sigma_c, float(phys.liquid_surface_tension_N_m), float(lq.k_W_mK),
                                    float(lq.cp_J_kgK), float(lq.rho_kg_m3), float(phys.gravity_m_s2))
        return cls(conduction, liquid, setup.liquid, setup.laws.cp_J_kgK, setup.dt_fluid_s)

    def contact_W(self, engine, particles):
        """(Q_c [W] per particle, the walls' total [W]) on the particles' temperatures; zeros without
        conduction or a DEM (a fixed particle touches nothing)."""
        n = len(particles)
        if self.conduction is None or engine is None or not n:
            return np.zeros(n), 0.0
        p, c = particles, self.conduction
        Q = np.zeros(n)
        T = np.ascontiguousarray(p.T_K, dtype=float)
        pair_heat_nb(p.x, p.radius_m, p.cls, T, engine.pair_i, engine.pair_j, c.k_class_W_mK, Q)
        wall = 0.0
        if c.k_wall_W_mK[0] > 0.0 and len(engine.wall_kinds):
            wall = wall_heat_nb(p.x, p.radius_m, p.cls, T, engine.wall_kinds, engine.wall_params, c.k_class_W_mK,
                                float(c.k_wall_W_mK[0]), c.T_wall_K, Q)
        if self.cp_class_J_kgK is not None:
            self._check_step(engine, p)
        return Q, float(wall)

    def _check_step(self, engine, p):
        """ModelRangeError naming the particle where dt sum H / (m c_p) >= 1 (module docstring)."""
        c = self.conduction
        H = np.zeros(len(p))
        kw = float(c.k_wall_W_mK[0]) if len(engine.wall_kinds) else -1.0
        contact_conductance_sums_nb(p.x, p.radius_m, p.cls, engine.pair_i, engine.pair_j, c.k_class_W_mK, kw,
                                    engine.wall_kinds, engine.wall_params, H)
        ratio = self.dt_s * H / (p.mass_kg * self.cp_class_J_kgK[p.cls])
        if ratio.max() >= 1.0:
            i = int(np.argmax(ratio))
            raise ModelRangeError(f"physics.contact_conduction: particle {i} (pid {int(p.pid[i])}) conducts "
                                  f"dt sum H / (m c_p) = {ratio[i]:.3g} of its heat capacity per fluid step, "
                                  "allowed < 1 (the explicit contact heat would oscillate); use numerics.dt_s below "
                                  f"{self.dt_s / ratio[i]:.3g} s")

    def fold_step(self, kernel, engine, particles, state, G_g, T_g) -> Folded:
        """All heat inputs of the step at the particles' present positions and temperatures."""
        n = len(particles)
        if self.liquid is not None:
            G_l, T_l = liquid_conductance_W_K(kernel, particles, state, self.liquid_phase, self.liquid)
        else:
            G_l, T_l = np.zeros(n), np.zeros(n)
        Q_c, wall = self.contact_W(engine, particles)
        return fold(np.asarray(G_g, float), np.asarray(T_g, float), G_l, T_l, Q_c, wall)


def laws_input(folded: Folded, particles):
    """(h [W/(m^2 K)], T_f [K]) for `melt.melt_fluid_step` from the folded inputs."""
    return folded.G_W_K / (np.pi * particles.d_m ** 2 * particles.n_p), folded.T_e_K


def unconducted_J(folded: Folded, heated_s, dt_s: float) -> np.ndarray:
    """Q_c (dt - t) of each particle: the contact heat a particle removed within the step did not take [J]."""
    return folded.Q_c_W * (dt_s - np.asarray(heated_s, float))




def shares_J(sources: HeatSources | None, folded: Folded | None, ms, dt_s: float):
    """(the gas's heat [J] per particle, what goes to the melt's phase [J] or None) of a melting step.

    Without ``folded`` the gas gave all of the laws' heat. With it: the gas its share, the melt's phase
    -q_l plus the contact heat removed particles did not take (module docstring); the run's totals of
    liquid-solid and contact heat into the particles go to ``sources.totals_J``.
    """
    if folded is None:
        return ms.heat_J, None
    gas, liquid, contact = split(folded, ms.heat_J, ms.heated_s)
    sources.totals_J["liquid_solid"] += float(liquid.sum())
    sources.totals_J["contact"] += float(contact.sum())
    sources.totals_J["contact_gross"] += float(np.abs(contact).sum())
    return gas, unconducted_J(folded, ms.heated_s, dt_s) - liquid


def liquid_heat_fields(kernel, particles, G_l_W_K) -> dict:
    """The liquid coupling's implicit exchange: H_pf = W^T G_l / V and the G_l-weighted particle temperature."""
    from .coupling import CellSources, build_coupling

    c = build_coupling(kernel, particles, np.zeros(len(particles)), G_l_W_K, CellSources(kernel.grid), 1.0)
    return {"H_pf_W_m3K": c.H_pf_W_m3K, "T_p_K": c.T_p_K}


__all__ = ["LiquidHeatData", "liquid_conductances_nb", "liquid_conductance_W_K", "Folded", "fold", "split",
           "HeatSources", "laws_input", "unconducted_J", "shares_J", "liquid_heat_fields"]
