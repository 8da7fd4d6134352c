"""Assembly of the 1D bed: states, process rates, the conservation matrix, integrator, events, ledger.

States (cell-major, cell 0 at the inlet)::

    per cell:  E_g  gas energy, rho_g alpha_g V c_p,g (T_g - T_ref) [J]
               M_s  solid mass [kg];   H_s  solid enthalpy, M_s c_p,s (T_s - T_ref) [J]
               M_l  liquid mass [kg];  E_l  liquid enthalpy, M_l c_p,l (T_l - T_ref) [J]   (three-phase)
    then the ledger accumulators (ACCUMULATORS): fluid mass and energy in and out,
    liquid mass and energy out, latent heat carried by the melt, and the change of
    reference of the melt's enthalpy from the solid's to the liquid's.

The gas mass of a cell is not a state: with constant density it is
rho_g (V - M_s/rho_s - M_l/rho_l), linear in the states.

Rates are written as ``dy/dt = D phi(y) + b``: ``phi`` are the *process rates*
(gas energy through each face, gas-solid heat, melt mass and the sensible and
latent enthalpy it carries, gas-liquid heat, liquid mass and energy through each
face, see PROCESSES), ``D`` is a constant matrix that says which state each
process takes from and gives to, and ``b`` the constant inflows. Every column of
``D`` conserves mass and energy, so ``c^T D = 0`` for the mass and energy
weights ``c``. The BDF integrator's Newton iterations use the Jacobian
``D dphi/dy``; whatever approximation is made in ``dphi/dy`` (here: finite
differences on the local dependence of each process, dropping the weak
dependence of the face mass fluxes on the cells upstream), ``c^T J = 0`` still
holds, so every Newton iterate, and hence every step, keeps the mass and energy
totals to round-off. The ledger closes to round-off at any tolerance; the
tolerance sets only the accuracy of the solution.

Each process depends on the states of one cell only (the face flux on the cell
upwind of it), so the finite-difference Jacobian needs one evaluation per state
kind (3 or 5), whatever the number of cells. This is why the integrator gets a
Jacobian function rather than scipy's ``jac_sparsity``: scipy's own differences
on the banded pattern would approximate ``dy/dt`` directly, and an
approximation there breaks ``c^T J = 0`` (the accumulator rows are full, and a
dropped entry in one row of a flux but not in the other loses conservation in
every Newton iterate that is not fully converged).

Softening (``BedSetup.softening``, toolkit.softening): the gas volume of a cell stays
V - M_s/rho_s - M_l/rho_l, so softening adds no state and no process and leaves the ledger as it
is; it rearranges the cell: its solid packs at the compacted voidage 1 - (1 - eps0)/(1 - s) in the
share (M_s/M0)(1 - s) of the cell's height, the rest is open, and the gas's pressure gradient is
that of the packed share (flattened diameter, the melt's volume narrowing the passage) over that
share. The load on a cell is the weight of solid and melt above it less the gas's frictional
pressure drop across them, plus half its own weight; its dependence on the cells above is left out
of the Jacobian (which keeps c^T J = 0). The melt drains as through the unsoftened solids.

Integration: scipy ``solve_ivp`` with BDF, error control on ``rtol`` and an
absolute tolerance ``rtol`` times a typical magnitude of each state
(:func:`state_scales`); events (layer melted, liquid at the outlet) are
solve_ivp events on the states (run.py).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numba as nb
import numpy as np
import scipy.sparse as sp

from cdmelt.reduced.lumped import LAW_INERT
from cdmelt.toolkit.liquid_solid_heat import wetted_h_W_m2K_nb
from cdmelt.toolkit.materials import T_REF_K
from cdmelt.toolkit.melting import sphere_diameter_m
from cdmelt.toolkit.softening import flattened_diameter_m, layer_shrinkage_nb, packed_height_fraction_nb

from .gas import gas_liquid_K_nb, gas_solid_K_nb, heat_transfer_coefficient_nb, pressure_gradient_Pa_m_nb
from .grid import Grid, LayerSpec
from .liquid import (ALPHA_L_MIN, DROPLET_DIAMETER_MIN_M, droplet_diameter_nb, gas_liquid_heat_W_nb,
                     liquid_speed_nb, viscosity_nb)
from .solids import (LAW_BAND_K, SolidLaw, is_removed_nb, particle_state_nb, removal_diameter_m, removal_mass_kg,
                     solid_rates_nb)

# per-cell state slots
EG, MS, HS, ML, EL = range(5)
ACCUMULATORS = ("fluid_mass_in_kg", "fluid_energy_in_J", "fluid_mass_out_kg", "fluid_energy_out_J",
                "liquid_mass_out_kg", "liquid_energy_out_J", "latent_J", "melt_reference_change_J")
A_FM_IN, A_FE_IN, A_FM_OUT, A_FE_OUT, A_LM_OUT, A_LE_OUT, A_LAT, A_REF = range(len(ACCUMULATORS))

# per-cell processes (after the N + 1 gas energy face fluxes)
PROCESSES = ("gas_solid_heat_W", "melt_mass_kg_s", "melt_sensible_W", "melt_latent_W", "melt_reference_W",
             "gas_liquid_heat_W", "liquid_mass_down_kg_s", "liquid_energy_down_W", "liquid_solid_heat_W")
P_QGS, P_MM, P_MH, P_ML, P_MO, P_QGL, P_LM, P_LE, P_QLS = range(len(PROCESSES))

# per-cell constants (columns of BedSetup.cell_table())
CELL_COLUMNS = ("V", "dz", "rho_s", "cp_s", "latent", "T_s", "T_l", "law", "N", "M0", "beta", "gr_per_d3",
                "V_ref", "softens", "soft_onset_K", "soft_max_shrinkage", "soft_reference_load_Pa",
                "soft_load_exponent", "soft_min_void_fraction", "critical_surface_tension_N_m")
(C_V, C_DZ, C_RHO, C_CP, C_LAT, C_TS, C_TL, C_LAW, C_N, C_M0, C_BETA, C_GR, C_VREF, C_SOFT, C_SON, C_SMAX,
 C_SREF, C_SEXP, C_SEPS, C_SIGC) = range(len(CELL_COLUMNS))

# scalars (BedSetup.scalar_table())
SCALARS = ("A", "rho_f", "cp_f", "k_f", "mu_f", "Pr_f", "T_in", "G_in", "g", "rho_l", "cp_l",
           "nu_id", "nu_const", "drag_id", "liquid", "outlet_face", "d_min", "cp_dest", "band",
           "softening", "liquid_solid_heat", "k_l", "sigma_l")
(S_A, S_RHO, S_CP, S_K, S_MU, S_PR, S_TIN, S_GIN, S_G, S_RHOL, S_CPL, S_NU, S_NUC, S_DRAG, S_LIQ,
 S_OUT, S_DMIN, S_CPD, S_BAND, S_SOFT, S_LSH, S_KL, S_SIGL) = range(len(SCALARS))

# diagnostics per cell (for outputs)
DIAGNOSTICS = ("T_gas_K", "T_solid_K", "diameter_m", "alpha_solid", "alpha_liquid", "alpha_gas",
               "liquid_speed_m_s", "dPdz_Pa_m", "dPdz_dry_Pa_m", "T_liquid_K", "h_W_m2K", "melt_rate_kg_s",
               "gas_solid_heat_W", "gas_mass_flux_kg_m2s", "flooded", "alpha_gas_floored",
               "shrinkage", "load_Pa", "void_fraction_packed", "liquid_solid_heat_W")
(D_TG, D_TS, D_D, D_AS, D_AL, D_AG, D_W, D_PI, D_PIDRY, D_TL, D_H, D_MDOT, D_Q, D_G, D_FLOOD,
 D_FLOOR, D_SHR, D_LOAD, D_EPSP, D_QLS) = range(len(DIAGNOSTICS))

#: Relative tolerance of the integrator: the wax bed's melting time is within 1e-3 of its value at
#: rtol = 1e-8 (8.8e-4 on 56 cells, tests/test_bed1d.py), below its grid error at the scene's 120 cells
#: (8e-3); the ledger closes to round-off at any tolerance (see above).
DEFAULT_RTOL = 1e-4

#: First step of the integrator [s]: well below the gas's thermal relaxation (about 0.01 s in the wax
#: bed); scipy's own first guess can land on a step whose order change yields non-finite differences.
FIRST_STEP_S = 1e-6

#: Floor of the gas volume fraction in the closures; a cell that reaches it is reported, not hidden.
ALPHA_G_FLOOR = 1e-3


@dataclass(frozen=True)
class BedSetup:
    """Everything the 1D bed integrator needs, in SI units (built from a scene by run.build_setup).

    Per-cell arrays have one entry per cell (index 0 at the inlet). ``law`` uses
    the codes of reduced.lumped (LAW_INERT, LAW_ISOTHERMAL, LAW_NONISOTHERMAL).
    """

    grid: Grid
    layers: tuple[LayerSpec, ...]
    solid_names: tuple[str, ...]          # solid class of each layer
    # per cell
    rho_s: np.ndarray
    cp_s: np.ndarray
    latent: np.ndarray
    T_s: np.ndarray
    T_l: np.ndarray
    law: np.ndarray
    count: np.ndarray                     # particles per cell
    M0: np.ndarray                        # initial solid mass per cell [kg]
    removal_beta: np.ndarray
    gr_per_d3: np.ndarray                 # Grashof number per d^3 (mixed convection)
    V_ref: np.ndarray                     # droplet reference volume (liquid.py)
    T_solid_initial_K: np.ndarray
    T_gas_initial_K: np.ndarray
    # fluid (gas of three-phase scenes, the carrier liquid of two-phase ones)
    rho_f: float
    cp_f: float
    k_f: float
    mu_f: float
    T_inlet_K: float
    U_m_s: float                          # superficial inlet velocity
    # melt phase (three-phase scenes)
    liquid: bool
    rho_l: float
    cp_l: float
    viscosity: tuple                      # (x0, dx, ln_mu) of liquid.viscosity_table
    # closures and numerics
    nusselt_id: int
    nusselt_constant: float
    drag_id: int
    gravity_m_s2: float
    liquid_outlet_face: int
    pressure_probe_height_m: float | None
    t_end_s: float
    output_interval_s: float
    rtol: float = DEFAULT_RTOL
    law_band_K: float = LAW_BAND_K         # solids.py: band below the melting law
    # lifted assumptions of the thesis (off: the thesis's bed)
    softening: bool = False                # toolkit.softening: shrinkage of the classes with a law
    softening_law: np.ndarray | None = None   # (cells, 6): softens, onset_K, s_max, sigma_ref_Pa, m, eps_min
    liquid_solid_heat: bool = False        # toolkit.liquid_solid_heat: Onda wetted area, Ranz-Marshall
    k_l: float = 1.0                       # melt conductivity [W/(m K)]
    sigma_l: float = 0.027                 # melt surface tension [N/m]
    critical_surface_tension: np.ndarray | None = None   # per cell [N/m]

    @property
    def n_cells(self) -> int:
        return self.grid.n_cells

    @property
    def block(self) -> int:
        return 5 if self.liquid else 3

    @property
    def n_states(self) -> int:
        return self.n_cells * self.block + len(ACCUMULATORS)

    @property
    def n_processes(self) -> int:
        return self.n_cells + 1 + self.n_cells * _per_cell_processes(self)

    def cell_table(self) -> np.ndarray:
        N = self.n_cells
        soft = self.softening_law if self.softening_law is not None else np.zeros((N, 6))
        sigc = self.critical_surface_tension if self.critical_surface_tension is not None else np.zeros(N)
        cols = [self.grid.volume_m3, self.grid.dz_m, self.rho_s, self.cp_s, self.latent, self.T_s, self.T_l,
                self.law, self.count, self.M0, self.removal_beta, self.gr_per_d3, self.V_ref,
                *np.asarray(soft, dtype=float).T, sigc]
        return np.ascontiguousarray(np.column_stack([np.asarray(c, dtype=float) for c in cols]))

    def scalar_table(self) -> np.ndarray:
        cp_dest = self.cp_l if self.liquid else self.cp_f
        values = dict(A=self.grid.area_m2, rho_f=self.rho_f, cp_f=self.cp_f, k_f=self.k_f, mu_f=self.mu_f,
                      Pr_f=self.cp_f * self.mu_f / self.k_f, T_in=self.T_inlet_K, G_in=self.rho_f * self.U_m_s,
                      g=self.gravity_m_s2, rho_l=self.rho_l, cp_l=self.cp_l,
                      nu_id=self.nusselt_id, nu_const=self.nusselt_constant, drag_id=self.drag_id,
                      liquid=float(self.liquid), outlet_face=self.liquid_outlet_face,
                      d_min=DROPLET_DIAMETER_MIN_M, cp_dest=cp_dest, band=self.law_band_K,
                      softening=float(self.softening), liquid_solid_heat=float(self.liquid_solid_heat),
                      k_l=self.k_l, sigma_l=self.sigma_l)
        return np.array([values[k] for k in SCALARS], dtype=float)


# --------------------------------------------------------------------------- process rates


@nb.njit(cache=True)
def evaluate_nb(y, C, S, mu_x0, mu_dx, mu_ln, phi, diag):
    """Process rates ``phi`` and per-cell diagnostics ``diag`` of the state ``y`` (module docstring).

    Cells are visited from the top down so that, with softening, each knows the load of the cells
    above it: their solid and liquid weight less the gas's frictional pressure drop across them
    (the gas carries that share of the burden), plus half its own weight.
    """
    N = C.shape[0]
    liquid = S[S_LIQ] > 0.5
    softening = S[S_SOFT] > 0.5
    ls_heat = liquid and S[S_LSH] > 0.5
    nb_ = 5 if liquid else 3
    npc = (9 if ls_heat else 8) if liquid else 5
    A, rho_f, cp_f, k_f, mu_f, Pr_f = S[S_A], S[S_RHO], S[S_CP], S[S_K], S[S_MU], S[S_PR]
    G_in, g, rho_l, cp_l = S[S_GIN], S[S_G], S[S_RHOL], S[S_CPL]
    nu_id, nu_const, drag_id = int(S[S_NU]), S[S_NUC], int(S[S_DRAG])
    f_out, d_min, cp_dest = int(S[S_OUT]), S[S_DMIN], S[S_CPD]
    U = G_in / rho_f
    base = N + 1
    load_above = 0.0
    for k in range(N):
        i = N - 1 - k
        V, dz = C[i, C_V], C[i, C_DZ]
        rho_s, cp_s, M0 = C[i, C_RHO], C[i, C_CP], C[i, C_M0]
        E_g, M_s, H_s = y[i * nb_ + EG], y[i * nb_ + MS], y[i * nb_ + HS]
        M_l = y[i * nb_ + ML] if liquid else 0.0
        E_l = y[i * nb_ + EL] if liquid else 0.0
        alpha_s = max(M_s, 0.0) / (rho_s * V)
        alpha_l = max(M_l, 0.0) / (rho_l * V) if liquid else 0.0
        alpha_g_true = 1.0 - alpha_s - alpha_l
        alpha_g = max(alpha_g_true, ALPHA_G_FLOOR)
        T_g = T_REF_K + E_g / (rho_f * alpha_g * V * cp_f)
        T_p, d = particle_state_nb(M_s, H_s, C[i, C_N], rho_s, cp_s, M0, T_g)
        h = heat_transfer_coefficient_nb(d, U, alpha_g, rho_f, mu_f, k_f, Pr_f, nu_id, nu_const, C[i, C_GR])
        d_rm = removal_diameter_m(sphere_diameter_m(rho_s, M0 / C[i, C_N]), C[i, C_BETA])
        h_rm = heat_transfer_coefficient_nb(d_rm, U, alpha_g, rho_f, mu_f, k_f, Pr_f, nu_id, nu_const, C[i, C_GR])
        removed = is_removed_nb(int(C[i, C_LAW]), M_s, M0, C[i, C_BETA])
        p = base + i * npc
        # softening (toolkit.softening): the cell's solid is packed at the compacted voidage
        # 1 - (1 - eps0)/(1 - s) in the share (M/M0)(1 - s) of the cell's height; the rest is open (the
        # burden above descends into it), without solid, drag or hold-up
        own_weight = (max(M_s, 0.0) + max(M_l, 0.0)) * g / A
        load = load_above + 0.5 * own_weight
        shrink = 0.0
        packed = 1.0
        if softening and C[i, C_SOFT] > 0.5 and d > 0.0:
            alpha_s0 = M0 / (rho_s * V)
            shrink = layer_shrinkage_nb(T_p, load, alpha_s0, C[i, C_SON], C[i, C_TL], C[i, C_SMAX],
                                        C[i, C_SREF], C[i, C_SEXP], C[i, C_SEPS])
            packed = packed_height_fraction_nb(alpha_s / alpha_s0, shrink)
        v_g = U / alpha_g
        K_gs = gas_solid_K_nb(drag_id, alpha_s, alpha_g, rho_f, mu_f, d, v_g)
        # the gas passes the packed share at the compacted voidage (a_s, a_g) and the flattened diameter
        a_s = alpha_s / packed
        a_g = max(1.0 - a_s - alpha_l, ALPHA_G_FLOOR)
        d_flow = flattened_diameter_m(d, shrink) if shrink > 0.0 else d
        v_gp = U / a_g
        K_gsp = gas_solid_K_nb(drag_id, a_s, a_g, rho_f, mu_f, d_flow, v_gp) if packed != 1.0 else K_gs
        # the same solids without liquid, for the hold-up rise
        alpha_g_dry = max(1.0 - a_s, ALPHA_G_FLOOR)
        v_dry = U / alpha_g_dry
        Pi_dry = pressure_gradient_Pa_m_nb(gas_solid_K_nb(drag_id, a_s, alpha_g_dry, rho_f, mu_f, d_flow, v_dry),
                                           0.0, v_dry, 0.0, alpha_g_dry)
        w = 0.0
        flooded = False
        T_l = T_g
        Q_ls = 0.0
        Pi = pressure_gradient_Pa_m_nb(K_gsp, 0.0, v_gp, 0.0, a_g)
        if liquid:
            # the melt drains as through the cell's unsoftened solids (its hold-up in a compacted layer,
            # and the flooding of one, are not modelled); its volume narrows the gas's packed passage
            if M_l * cp_l > 1e-12 * M0 * cp_s + 1e-300:
                T_l = T_REF_K + E_l / (M_l * cp_l)
            mu_l = viscosity_nb(max(T_l, 1.0), mu_x0, mu_dx, mu_ln)
            d_l = droplet_diameter_nb(alpha_l, C[i, C_VREF], d_min)
            alpha_w = max(alpha_l, ALPHA_L_MIN)
            w, flooded = liquid_speed_nb(alpha_w, alpha_s, alpha_g, v_g, rho_l, mu_l, d,
                                         droplet_diameter_nb(alpha_w, C[i, C_VREF], d_min), rho_f, mu_f, g,
                                         drag_id, K_gs)
            K_gl = gas_liquid_K_nb(drag_id, alpha_l, a_g, rho_f, mu_f, d_l, v_gp + w)
            Pi = pressure_gradient_Pa_m_nb(K_gsp, K_gl, v_gp, v_gp + w, a_g)
            phi[p + P_QGL] = gas_liquid_heat_W_nb(M_l, E_l, cp_l, rho_l, d_l, v_g + w, T_g, rho_f, mu_f, k_f, Pr_f)
            phi[p + P_LM] = w * M_l / dz
            phi[p + P_LE] = w * E_l / dz
            if ls_heat:
                if d > 0.0 and not removed and M_l > 0.0:
                    area = C[i, C_N] * math.pi * d * d                      # particle surface of the cell
                    a_t = area / V
                    Q_ls = wetted_h_W_m2K_nb(w, d, alpha_l, a_t, rho_l, mu_l, S[S_KL], cp_l, S[S_SIGL], C[i, C_SIGC],
                                             g) * area * (T_l - T_p)
                phi[p + P_QLS] = Q_ls
        mat = SolidLaw(int(C[i, C_LAW]), cp_s, C[i, C_LAT], C[i, C_TS], C[i, C_TL], C[i, C_BETA], S[S_BAND])
        Q, m_dot, H_out, L_out = solid_rates_nb(mat, M_s, H_s, T_p, d, C[i, C_N], M0, h, d_rm, h_rm, T_g, Q_ls)
        phi[p + P_QGS] = Q
        phi[p + P_MM] = m_dot
        phi[p + P_MH] = H_out
        phi[p + P_ML] = L_out
        phi[p + P_MO] = m_dot * (cp_s - cp_dest) * (T_p - T_REF_K)
        load_above += own_weight - Pi * packed * dz
        diag[i, D_TG] = T_g
        diag[i, D_TS] = T_p
        diag[i, D_D] = d
        diag[i, D_AS] = M_s / (rho_s * V)          # unclipped: integration error shows, it is not hidden
        diag[i, D_AL] = M_l / (rho_l * V) if liquid else 0.0
        diag[i, D_AG] = alpha_g_true
        diag[i, D_W] = w
        diag[i, D_PI] = Pi * packed                # over the whole cell height: no drag in the open part
        diag[i, D_PIDRY] = Pi_dry * packed
        diag[i, D_TL] = T_l
        diag[i, D_H] = h
        diag[i, D_MDOT] = m_dot
        diag[i, D_Q] = Q
        diag[i, D_FLOOD] = 1.0 if flooded else 0.0
        diag[i, D_FLOOR] = 1.0 if alpha_g_true < ALPHA_G_FLOOR else 0.0
        diag[i, D_SHR] = shrink
        diag[i, D_LOAD] = max(load, 0.0)
        diag[i, D_EPSP] = 1.0 - a_s
        diag[i, D_QLS] = Q_ls
    # face mass fluxes from continuity, and the upwind gas energy through each face
    G = G_in
    phi[0] = G * A * cp_f * (S[S_TIN] - T_REF_K)
    for f in range(1, N + 1):
        i = f - 1
        p = base + i * npc
        m_dot = phi[p + P_MM]
        if liquid:
            inflow = phi[base + f * npc + P_LM] if (f < N and f > f_out) else 0.0
            dM_l = m_dot + inflow - phi[p + P_LM]
            G += rho_f * (-m_dot / C[i, C_RHO] + dM_l / rho_l) / A
        else:
            G += (m_dot - rho_f * m_dot / C[i, C_RHO]) / A
        diag[i, D_G] = G
        phi[f] = G * A * cp_f * (diag[i, D_TG] - T_REF_K)


# --------------------------------------------------------------------------- layout and conservation


def _per_cell_processes(setup: BedSetup) -> int:
    if not setup.liquid:
        return P_QGL
    return len(PROCESSES) if setup.liquid_solid_heat else P_QLS


def state_index(setup: BedSetup, cell, slot):
    """Index of a per-cell state (slot EG, MS, HS, ML or EL) in the state vector."""
    return np.asarray(cell) * setup.block + slot


def accumulator_index(setup: BedSetup, k: int) -> int:
    """Index of ledger accumulator ``k`` (A_FM_IN, ...) in the state vector."""
    return setup.n_cells * setup.block + k


def process_index(setup: BedSetup, cell, k):
    """Index of a per-cell process (P_QGS, ...) in the process vector."""
    return setup.n_cells + 1 + np.asarray(cell) * _per_cell_processes(setup) + k


def conservation_matrix(setup: BedSetup) -> tuple[sp.csr_matrix, np.ndarray]:
    """``D`` and ``b`` of ``dy/dt = D phi + b`` (module docstring)."""
    N, liquid = setup.n_cells, setup.liquid
    rows, cols, vals = [], [], []

    def put(state, process, value):
        rows.append(int(state))
        cols.append(int(process))
        vals.append(value)

    acc = lambda k: accumulator_index(setup, k)  # noqa: E731
    st = lambda i, k: int(state_index(setup, i, k))  # noqa: E731
    pr = lambda i, k: int(process_index(setup, i, k))  # noqa: E731
    put(st(0, EG), 0, 1.0)
    put(acc(A_FE_IN), 0, 1.0)
    for f in range(1, N + 1):
        put(st(f - 1, EG), f, -1.0)
        put(st(f, EG) if f < N else acc(A_FE_OUT), f, 1.0)
    f_out = setup.liquid_outlet_face
    for i in range(N):
        dest = st(i, EL) if liquid else st(i, EG)
        put(st(i, EG), pr(i, P_QGS), -1.0)
        put(st(i, HS), pr(i, P_QGS), 1.0)
        put(st(i, MS), pr(i, P_MM), -1.0)
        if liquid:
            put(st(i, ML), pr(i, P_MM), 1.0)
        put(st(i, HS), pr(i, P_MH), -1.0)
        put(dest, pr(i, P_MH), 1.0)
        put(st(i, HS), pr(i, P_ML), -1.0)
        put(acc(A_LAT), pr(i, P_ML), 1.0)
        put(dest, pr(i, P_MO), -1.0)
        put(acc(A_REF), pr(i, P_MO), 1.0)
        if liquid:
            put(st(i, EG), pr(i, P_QGL), -1.0)
            put(st(i, EL), pr(i, P_QGL), 1.0)
            below_m = st(i - 1, ML) if i > f_out else acc(A_LM_OUT)
            below_e = st(i - 1, EL) if i > f_out else acc(A_LE_OUT)
            put(st(i, ML), pr(i, P_LM), -1.0)
            put(below_m, pr(i, P_LM), 1.0)
            put(st(i, EL), pr(i, P_LE), -1.0)
            put(below_e, pr(i, P_LE), 1.0)
        if liquid and setup.liquid_solid_heat:
            put(st(i, EL), pr(i, P_QLS), -1.0)
            put(st(i, HS), pr(i, P_QLS), 1.0)
    D = sp.csr_matrix((vals, (rows, cols)), shape=(setup.n_states, setup.n_processes))
    # fluid leaving at the outlet: the inflow (in b), plus melt joining it (two-phase), plus the fluid the
    # cells give up or take in as solids shrink and liquid gathers (continuity at constant density)
    cells = np.arange(N)
    weights = np.zeros(setup.n_states)
    weights[state_index(setup, cells, MS)] = setup.rho_f / setup.rho_s
    if liquid:
        weights[state_index(setup, cells, ML)] = setup.rho_f / setup.rho_l
    outflow = weights @ D
    if not liquid:
        outflow[process_index(setup, cells, P_MM)] += 1.0
    nz = np.flatnonzero(outflow)
    D = D + sp.csr_matrix((outflow[nz], (np.full(nz.size, acc(A_FM_OUT)), nz)), shape=D.shape)
    b = np.zeros(setup.n_states)
    G_A = setup.rho_f * setup.U_m_s * setup.grid.area_m2
    b[acc(A_FM_IN)] = G_A
    b[acc(A_FM_OUT)] = G_A
    return D, b


def initial_state(setup: BedSetup) -> np.ndarray:
    """State at t = 0: solids as declared, gas at its initial temperature, no liquid, ledger at zero."""
    y = np.zeros(setup.n_states)
    V = setup.grid.volume_m3
    alpha_g = 1.0 - setup.M0 / (setup.rho_s * V)
    cells = np.arange(setup.n_cells)
    y[state_index(setup, cells, EG)] = setup.rho_f * alpha_g * V * setup.cp_f * (setup.T_gas_initial_K - T_REF_K)
    y[state_index(setup, cells, MS)] = setup.M0
    y[state_index(setup, cells, HS)] = setup.M0 * setup.cp_s * (setup.T_solid_initial_K - T_REF_K)
    return y


def state_scales(setup: BedSetup) -> np.ndarray:
    """Typical magnitude of each state, for the absolute tolerance and the difference steps."""
    N, V = setup.n_cells, setup.grid.volume_m3
    T_all = np.concatenate([[setup.T_inlet_K], setup.T_solid_initial_K, setup.T_gas_initial_K])
    dT = max(float(T_all.max() - T_all.min()), 1.0)
    melting = setup.law != LAW_INERT
    melt_total = float(setup.M0[melting].sum()) if melting.any() else float(setup.M0.sum())
    liquid_mass = 1e-2 * setup.rho_l * V if setup.liquid else np.zeros(N)   # 1 % by volume: a hold-up
    s = np.zeros(setup.n_states)
    cells = np.arange(N)
    s[state_index(setup, cells, EG)] = setup.rho_f * V * setup.cp_f * dT
    s[state_index(setup, cells, MS)] = setup.M0
    s[state_index(setup, cells, HS)] = setup.M0 * (setup.cp_s * dT + setup.latent)
    if setup.liquid:
        s[state_index(setup, cells, ML)] = liquid_mass
        s[state_index(setup, cells, EL)] = liquid_mass * setup.cp_l * dT
    G_A = setup.rho_f * setup.U_m_s * setup.grid.area_m2
    flow_mass = max(G_A * setup.t_end_s, melt_total)
    flow_energy = flow_mass * setup.cp_f * dT
    for k, value in ((A_FM_IN, flow_mass), (A_FM_OUT, flow_mass), (A_FE_IN, flow_energy),
                     (A_FE_OUT, flow_energy), (A_LM_OUT, melt_total),
                     (A_LE_OUT, melt_total * setup.cp_l * dT),
                     (A_LAT, melt_total * max(float(setup.latent.max()), 1.0)),
                     (A_REF, melt_total * float(setup.cp_s.max()) * dT)):
        s[accumulator_index(setup, k)] = value
    return np.maximum(s, 1e-30)


# --------------------------------------------------------------------------- the system


class BedSystem:
    """Right-hand side, Jacobian and diagnostics of one setup (buffers reused across calls)."""

    def __init__(self, setup: BedSetup):
        self.setup = setup
        self.C = setup.cell_table()
        self.S = setup.scalar_table()
        self.mu = tuple(np.asarray(v, dtype=float) if k == 2 else float(v) for k, v in enumerate(setup.viscosity))
        self.D, self.b = conservation_matrix(setup)
        self.phi = np.zeros(setup.n_processes)
        self.diag = np.zeros((setup.n_cells, len(DIAGNOSTICS)))
        self.scales = state_scales(setup)
        self.n_rhs = 0
        self.n_jac = 0
        # each process depends on the states of one cell (module docstring)
        N, nb_ = setup.n_cells, setup.block
        dep = np.full(setup.n_processes, -1)
        dep[1:N + 1] = np.arange(N)
        for k in range(_per_cell_processes(setup)):
            dep[process_index(setup, np.arange(N), k)] = np.arange(N)
        self._rows = np.flatnonzero(dep >= 0)
        self._dep = dep[self._rows]
        self._cols = (self._dep[:, None] * nb_ + np.arange(nb_)[None, :]).ravel()
        indptr = np.zeros(setup.n_processes + 1, dtype=np.int64)
        indptr[self._rows + 1] = nb_
        self._indptr = np.cumsum(indptr)
        self._slot_index = [state_index(setup, np.arange(N), k) for k in range(nb_)]

    def evaluate(self, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Process rates and diagnostics of the state ``y`` (views into reused buffers)."""
        evaluate_nb(y, self.C, self.S, self.mu[0], self.mu[1], self.mu[2], self.phi, self.diag)
        return self.phi, self.diag

    def rhs(self, t: float, y: np.ndarray) -> np.ndarray:
        self.n_rhs += 1
        phi, _ = self.evaluate(y)
        return self.D @ phi + self.b

    def jac(self, t: float, y: np.ndarray) -> sp.csc_matrix:
        """``D dphi/dy`` with dphi/dy by one-sided differences, one evaluation per state slot."""
        self.n_jac += 1
        phi0 = self.evaluate(y)[0][self._rows].copy()
        delta = np.sqrt(np.finfo(float).eps) * np.maximum(np.abs(y), self.scales)
        nb_ = self.setup.block
        data = np.empty((self._rows.size, nb_))
        for k in range(nb_):
            yp = y.copy()
            idx = self._slot_index[k]
            yp[idx] += delta[idx]
            step = yp[idx] - y[idx]
            phik = self.evaluate(yp)[0][self._rows]
            data[:, k] = (phik - phi0) / step[self._dep]
        J_phi = sp.csr_matrix((data.ravel(), self._cols, self._indptr),
                              shape=(self.setup.n_processes, self.setup.n_states))
        return sp.csc_matrix(self.D @ J_phi)


@dataclass
class Solution:
    """Raw output of :func:`integrate`: states at the output times and the event times."""

    t: np.ndarray
    y: np.ndarray                    # (n_states, n_times)
    event_times: dict                # name -> first time [s] (nan if it did not happen)
    n_rhs: int
    n_jac: int
    n_lu: int
    message: str


def integrate(setup: BedSetup, events: dict | None = None, t_eval: np.ndarray | None = None,
              system: BedSystem | None = None) -> Solution:
    """Integrate the bed from t = 0 to ``setup.t_end_s`` with BDF.

    Parameters
    ----------
    setup : BedSetup
    events : dict, optional
        name -> (g(y), direction): the first time g changes sign in that
        direction (solve_ivp convention) is reported.
    t_eval : ndarray, optional
        Output times [s]; default every ``output_interval_s`` and the end.
    system : BedSystem, optional
        The system of ``setup``, when the caller has built it already.

    Raises
    ------
    SolverDivergedError
        If the integrator stops before t_end.
    """
    stepper = make_stepper(setup, events, t_eval, system)
    stepper.advance()
    return solution_of(stepper, setup)


def make_stepper(setup: BedSetup, events: dict | None = None, t_eval: np.ndarray | None = None,
                 system: BedSystem | None = None, snapshot: dict | None = None):
    """The :class:`~reduced.bed1d.stepper.BedStepper` of :func:`integrate` (from ``snapshot`` if given)."""
    from .stepper import BedStepper

    system = system or BedSystem(setup)
    if t_eval is None:
        t_eval = output_times(setup)
    return BedStepper(system, initial_state(setup), setup.t_end_s, setup.rtol, min(FIRST_STEP_S, setup.t_end_s),
                      events or {}, t_eval, snapshot)


def solution_of(stepper, setup: BedSetup) -> Solution:
    """The :class:`Solution` of a finished stepper; raises SolverDivergedError if it failed."""
    stepper.raise_if_failed(setup.t_end_s)
    t, y = stepper.outputs()
    sys_ = stepper.system
    return Solution(t, y, stepper.event_times(), sys_.n_rhs, sys_.n_jac, int(stepper.solver.nlu), stepper.message)


def output_times(setup: BedSetup) -> np.ndarray:
    """0, output_interval, 2 output_interval, ... and t_end."""
    t = np.arange(0.0, setup.t_end_s, setup.output_interval_s)
    return np.append(t, setup.t_end_s) if t[-1] < setup.t_end_s else t


# --------------------------------------------------------------------------- ledger


def ledger_terms(setup: BedSetup, y: np.ndarray) -> dict[str, np.ndarray]:
    """Mass [kg] and energy [J] of each account at the states ``y`` (columns are times).

    Energies are enthalpies relative to T_ref = 298.15 K: the solid and the
    latent heat on the solid's reference, gas and liquid on their own; the
    ``melt_reference_change_J`` account holds, per kg of melt, the difference
    (c_p,s - c_p,l)(T - T_ref) between the two references, so that the sum of
    all accounts is the total enthalpy.
    """
    y = np.atleast_2d(y.T).T if y.ndim == 1 else y
    N = setup.n_cells
    cells = np.arange(N)
    M_s = y[state_index(setup, cells, MS)]
    H_s = y[state_index(setup, cells, HS)]
    E_g = y[state_index(setup, cells, EG)]
    V = setup.grid.volume_m3[:, None]
    if setup.liquid:
        M_l = y[state_index(setup, cells, ML)]
        E_l = y[state_index(setup, cells, EL)]
    else:
        M_l = E_l = np.zeros_like(M_s)
    gas_mass = setup.rho_f * (V - M_s / setup.rho_s[:, None] - M_l / setup.rho_l)
    acc = {name: y[accumulator_index(setup, k)] for k, name in enumerate(ACCUMULATORS)}
    out = dict(fluid_mass_kg=gas_mass.sum(0), solid_mass_kg=M_s.sum(0), liquid_mass_kg=M_l.sum(0),
               fluid_energy_J=E_g.sum(0), solid_energy_J=H_s.sum(0), liquid_energy_J=E_l.sum(0))
    out.update(acc)
    return out


def ledger_closure(terms: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    """Relative closure errors of mass and energy at every time (0 is exact).

    mass: |stored(t) + out(t) - in(t) - stored(0)| / max(stored, in, out);
    energy likewise, the latent and reference accounts counted as stored.
    """
    mass_stored = terms["fluid_mass_kg"] + terms["solid_mass_kg"] + terms["liquid_mass_kg"]
    mass_in = terms["fluid_mass_in_kg"]
    mass_out = terms["fluid_mass_out_kg"] + terms["liquid_mass_out_kg"]
    e_stored = (terms["fluid_energy_J"] + terms["solid_energy_J"] + terms["liquid_energy_J"]
                + terms["latent_J"] + terms["melt_reference_change_J"])
    e_in = terms["fluid_energy_in_J"]
    e_out = terms["fluid_energy_out_J"] + terms["liquid_energy_out_J"]
    def rel(stored, inflow, outflow, parts):
        scale = np.maximum.reduce([np.abs(p) for p in parts] + [np.abs(inflow), np.abs(outflow)])
        return np.abs(stored + outflow - inflow - stored[0]) / np.maximum(scale, 1e-300)
    mass_parts = [terms["fluid_mass_kg"], terms["solid_mass_kg"], terms["liquid_mass_kg"]]
    e_parts = [terms[k] for k in ("fluid_energy_J", "solid_energy_J", "liquid_energy_J", "latent_J",
                                  "melt_reference_change_J")]
    return dict(mass=rel(mass_stored, mass_in, mass_out, mass_parts),
                energy=rel(e_stored, e_in, e_out, e_parts))


def removal_masses(setup: BedSetup) -> np.ndarray:
    """Solid mass of each cell at which its particles are removed [kg] (inert cells: -inf)."""
    out = np.array([removal_mass_kg(m0, b) for m0, b in zip(setup.M0, setup.removal_beta)])
    return np.where(setup.law == LAW_INERT, -np.inf, out)
