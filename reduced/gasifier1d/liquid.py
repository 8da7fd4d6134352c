"""Molten slag: collected from the melting particles, held up in the bed as it percolates down, tapped.

State per cell: ash and char masses [kg] and absolute enthalpy [J]. Percolation at the quasi-steady
film speed of :func:`reduced.bed1d.liquid.liquid_speed_nb`, backward Euler marched from the top cell
down (no hold-up can go negative); the liquid's c_p is frozen at the solidus (ASSUMED). Details:
``docs/notes/gasifier1d.md`` (section ``liquid``).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from scipy.optimize import brentq

from cdmelt.toolkit import particle_laws as pl
from cdmelt.toolkit.correlations import DRAG_PAIR_ID, DROPLET_DIAMETER_MIN_M, droplet_diameter_nb
from cdmelt.toolkit.errors import SolverDivergedError
from cdmelt.reduced.bed1d.gas import gas_solid_K_nb
from cdmelt.reduced.bed1d.liquid import ALPHA_L_MIN, liquid_speed_nb

GRAVITY_M_S2 = 9.80665
DRAG_ID = DRAG_PAIR_ID["gidaspow"]     # the thesis's pair (§3.4.2)
ALPHA_G_MIN = 0.05
"""Gas fraction below which a cell is reported as clogged by its liquid (the step raises)."""


class ClogError(SolverDivergedError):
    """A cell cannot pass the melt that arrives at any hold-up that leaves the gas ``ALPHA_G_MIN``."""


class Holdup(NamedTuple):
    """Liquid held in each cell: ash, char [kg] and absolute enthalpy [J], (n,) each."""

    ash_kg: np.ndarray
    char_kg: np.ndarray
    enthalpy_J: np.ndarray

    @classmethod
    def empty(cls, n):
        return cls(np.zeros(n), np.zeros(n), np.zeros(n))

    def mass_kg(self):
        return self.ash_kg + self.char_kg


class LiquidStep(NamedTuple):
    holdup: Holdup
    """Hold-up at the end of the step."""
    mass_flow_kg_s: np.ndarray
    """(n,) liquid flow leaving each cell downward."""
    T_K: np.ndarray
    """(n,) liquid temperature in each cell at the end of the step (nan where there is none)."""
    speed_m_s: np.ndarray
    """(n,) downward liquid speed (at the end-of-step hold-up)."""
    flooded: np.ndarray
    """(n,) True where the gas holds the liquid up (no outflow)."""
    heat_from_gas_W: np.ndarray
    tap_ash_kg_s: float
    tap_char_kg_s: float
    tap_enthalpy_W: float
    tap_T_K: float


def _liquid_constants(T_solidus_K):
    data = pl.law_data()
    h = pl.component_enthalpy_J_kg(T_solidus_K, data)
    cp = pl.component_cp_J_kgK(T_solidus_K, data)
    return h[pl.ASH], h[pl.CHAR], cp[pl.ASH]


class Percolation:
    """Per-step hold-up update of the bed (model notes)."""

    def __init__(self, params, grid):
        self.p = params
        self.grid = grid
        self.T_s = pl.particle_class("msw").T_solidus_K
        self.h_a, self.h_c, self.cp_l = _liquid_constants(self.T_s)
        self.dz_m = grid.z_hi_m - grid.z_lo_m

    def outflow_rate_1_s(self, i, M_kg, alpha_s, d_s, gas):
        """r = w / dz of cell i holding M_kg of liquid; ``gas`` = (rho, mu, superficial speed); returns (r, w,
        flooded)."""
        p = self.p
        V = self.grid.volume_m3[i]
        alpha_l = max(M_kg / (p.liquid_slag_density_kg_m3 * V), ALPHA_L_MIN)
        alpha_g = 1.0 - alpha_s - alpha_l
        if alpha_g < ALPHA_G_MIN:
            raise SolverDivergedError(f"gasifier1d: the liquid slag clogs cell {i}: gas fraction {alpha_g:.3g} "
                                      f"< {ALPHA_G_MIN} (solid {alpha_s:.3g}, liquid {alpha_l:.3g})")
        rho_g, mu_g, U = gas
        v_g = U / alpha_g
        K_gs = gas_solid_K_nb(DRAG_ID, alpha_s, alpha_g, rho_g, mu_g, d_s, v_g)
        V_ref = d_s**3 if d_s > 0.0 else V    # one droplet per particle-sized volume (as bed1d)
        d_l = droplet_diameter_nb(alpha_l, V_ref, DROPLET_DIAMETER_MIN_M)
        w, flooded = liquid_speed_nb(alpha_l, alpha_s, alpha_g, v_g, p.liquid_slag_density_kg_m3,
                                     p.liquid_slag_viscosity_Pa_s, d_s, d_l, rho_g, mu_g, GRAVITY_M_S2, DRAG_ID,
                                     K_gs)
        return w / self.dz_m[i], w, flooded

    @staticmethod
    def _first_bracket(residual, M_cap):
        """(lo, hi) around the lowest hold-up in (0, M_cap] whose residual is >= 0, searched upward on
        M_cap 2^-k (k = 40 .. 0); (0, M_cap) when there is none. Near M_cap the gas, squeezed to
        ALPHA_G_MIN, can flood the cell (no outflow), so with much melt to place (a long liquid step) the
        residual at M_cap alone can be negative although a lower hold-up passes what arrives: the hold-up
        that builds up from below is the lowest root."""
        lo = 0.0
        for k in range(40, -1, -1):
            M = M_cap * 2.0**-k
            if residual(M) >= 0.0:
                return lo, M
            lo = M
        return 0.0, M_cap

    def step(self, holdup, dt, melt_ash_kg_s, melt_char_kg_s, melt_enthalpy_W, alpha_s, d_s, gas_rho, gas_mu,
             gas_U, hA_W_K, T_gas_K) -> LiquidStep:
        """Advance the hold-up by dt with the melt sources of each cell [kg/s, W], the solid fraction and
        Sauter diameter of each cell, the gas density, viscosity, superficial speed and temperature, and the
        solids' h A [W/K] (of which f_w heats the liquid)."""
        n = self.grid.n
        A, C, H = holdup.ash_kg.copy(), holdup.char_kg.copy(), holdup.enthalpy_J.copy()
        flow, T, w_out, q = np.zeros(n), np.full(n, np.nan), np.zeros(n), np.zeros(n)
        flooded = np.zeros(n, dtype=bool)
        fa = fc = fH = 0.0                                  # flows arriving from the cell above
        for i in range(n - 1, -1, -1):
            a0 = A[i] + dt * (fa + melt_ash_kg_s[i])
            c0 = C[i] + dt * (fc + melt_char_kg_s[i])
            H0 = H[i] + dt * (fH + melt_enthalpy_W[i])
            m0 = a0 + c0
            if m0 < 0.0:
                raise SolverDivergedError(f"gasifier1d liquid: cell {i} would hold {m0:.3g} kg of melt "
                                          f"(with {H0:.3g} J); a hold-up cannot be negative")
            if m0 == 0.0:  # an empty cell (any enthalpy left here would show in the ledger's closure)
                A[i] = C[i] = H[i] = 0.0
                fa = fc = fH = 0.0
                continue
            gas = (gas_rho[i], gas_mu[i], gas_U[i])

            def residual(M):
                return M * (1.0 + dt * self.outflow_rate_1_s(i, M, alpha_s[i], d_s[i], gas)[0]) - m0

            # the most the cell can hold before its gas fraction falls to ALPHA_G_MIN
            M_cap = (1.0 - alpha_s[i] - ALPHA_G_MIN) * self.p.liquid_slag_density_kg_m3 * self.grid.volume_m3[i]
            M_lo, M_hi = 0.0, m0 if m0 < M_cap else M_cap * (1.0 - 1e-12)
            if m0 >= M_cap:
                M_lo, M_hi = self._first_bracket(residual, M_hi)
            if residual(M_hi) < 0.0:                       # it cannot pass what arrives: clogged (or flooded)
                raise ClogError(f"gasifier1d: the liquid slag clogs cell {i}: it would hold {m0:.4g} kg "
                                f"(more than the {M_cap:.4g} kg that leave a gas fraction of "
                                f"{ALPHA_G_MIN}) at the outflow it can pass")
            try:                                           # xtol floor: traces of melt (1e-30 kg is nothing)
                M = brentq(residual, M_lo, M_hi, xtol=max(1e-14 * m0, 1e-30), rtol=1e-12, maxiter=200)
            except RuntimeError as exc:
                raise SolverDivergedError(f"gasifier1d: liquid hold-up of cell {i} not found ({m0:.4g} kg to "
                                          f"place): {exc}") from None
            r, w_out[i], flooded[i] = self.outflow_rate_1_s(i, M, alpha_s[i], d_s[i], gas)
            shrink = 1.0 + dt * r
            A[i], C[i] = a0 / shrink, c0 / shrink
            m = A[i] + C[i]
            if m == 0.0:        # a trace (m0 ~ 1e-300 kg) whose hold-up underflows: all of it passes on
                A[i] = C[i] = H[i] = 0.0
                fa, fc, fH = a0 / dt, c0 / dt, H0 / dt
                flow[i] = fa + fc
                continue
            base = (A[i] * self.h_a + C[i] * self.h_c) / m + self.p.slag_latent_J_kg   # h at T_s [J/kg]
            UA = self.p.liquid_wetted_fraction * hA_W_K[i]
            # H' (1 + dt r) = H0 + dt UA (T_g - T_s - (H'/m - base) / c_l), written without 1/m (a trace hold-up,
            # m ~ 1e-300 kg, overflowed 1/m and left q = UA (T_g - T') unbalanced); q from the same balance
            mc = m * self.cp_l
            H[i] = mc * (H0 + dt * UA * (T_gas_K[i] - self.T_s + base / self.cp_l)) / (mc * shrink + dt * UA)
            T[i] = self.T_s + (H[i] / m - base) / self.cp_l
            q[i] = (H[i] * shrink - H0) / dt
            fa, fc, fH = r * A[i], r * C[i], r * H[i]
            flow[i] = fa + fc
        tap_T = T[0] if flow[0] > 0.0 else math.nan
        return LiquidStep(Holdup(A, C, H), flow, T, w_out, flooded, q, fa, fc, fH, tap_T)
