"""Resolved single particle: radial conduction inside a melting sphere (docs/design.md).

The thesis holds each particle at one temperature (§3.2 assumption iii) and
lists the intra-particle temperature as future work; this model resolves it.
It takes the same setup as :mod:`reduced.lumped` (plus the solid's
conductivity and the number of cells) and returns the same columns, so the two
can be compared and charted side by side.

Model
-----
The solid fills 0 <= r <= R(t) and conducts, dH/dt = (1/r^2) d/dr (k r^2 dT/dr),
with H(T) the volumetric enthalpy [J/m3] relative to the solid at T_ref = 298.15 K
and k constant.
At r = 0 symmetry holds (natural in the r^2-weighted weak form). At r = R:

* while the surface is below the front temperature T_front it receives the
  convective flux h (T_f - T(R)) (Robin), h from the same Nusselt registry and
  the same code as the lumped model (``toolkit.convection.particle_h_W_m2K_nb``), evaluated
  at the current diameter 2R;
* once the surface reaches T_front it is held there and the melt is shed at
  the surface; the fluid's heat h A (T_f - T_front) is split between the
  conduction into the solid F and the shed melt (Stefan condition):
  rho L_front (-dV/dt) = h A (T_f - T_front) - F.

Two materials:

* isothermal (ice, ``law="isothermal"``): T_front = T_solidus_K, H = rho c_p (T - T_ref)
  inside (the interior stays below T_front), L_front = L: the latent heat is
  taken at the front. This is the one-phase Stefan problem of a sphere.
* non-isothermal (wax, ``law="nonisothermal"``): enthalpy method inside,
  H = rho c_p (T - T_ref) + rho L theta(T), theta rising linearly from 0 at
  T_s to 1 at T_l (the mushy latent is released over [T_s, T_l] in place);
  the front is the liquidus isotherm, T_front = T_l. Material at the front
  already holds its full latent, so L_front = 0 and the front advances as fast
  as conduction brings the solid behind it to T_l. Mushy material stays in
  place (no drainage through the solid). This differs from the lumped law
  (Eq. 42, diameter linear in the MEAN temperature from T_s on): here the
  diameter does not change until the SURFACE reaches the liquidus, and the
  particle then loses only fully liquid material while its core may still be
  below T_s. The difference between the two is a result, not a bug.
* ``law="inert"``: Robin boundary throughout, no melting (verification).

The melt leaves at T_front carrying m (c_p (T_front - T_ref) + L), the lumped
ledger's convention, and nothing re-solidifies: if the fluid cannot keep the
surface at T_front, the surface returns to the Robin condition.

Discretisation
--------------
The mesh is a uniform P1 mesh of xi = r/R in [0, 1], scaled with R every step;
its nodes move with velocity xi dR/dt and the ALE term is kept, in
conservative form,

    d/dt (R^3 xi^2 H) = d/dxi (k R xi^2 dT/dxi) + d/dxi (R^2 (dR/dt) xi^3 H).

Three r^2-weighted operators are assembled ONCE per n_cells with scikit-fem on
the reference mesh (:func:`reference_operators`); the radial scaling is exact
(mass ~ R^3, stiffness ~ R), so each step is a tridiagonal solve (LAPACK
``dgtsv``) with no reassembly. Backward Euler from (R0, T0) to (R1, T1):

    R1^3 m.H(T1) - R0^3 m.H(T0) + dt k R1 K T1 - ((R1^3 - R0^3)/3) C H(T1) = dt F e_R

with m the row-sum-lumped mass (the usual choice of enthalpy methods: no
oscillations at the kinks of H), K the stiffness and
C_ij = 4 pi int phi_i d(xi^3 phi_j)/dxi the ALE operator. Because the basis sums
to one, summing the rows gives the discrete energy balance exactly,
E1 - E0 = dt F + (V1 - V0) H(T_R): the surface flux, less the enthalpy of the
shell that left at the surface value. The factor (R1^3 - R0^3)/3 makes a
uniform field stay uniform whatever R does (geometric conservation, C 1 = 3 m).
The energy E = R^3 m.H is the exact integral of the interpolated enthalpy.

In a shedding step the surface node is Dirichlet (T_front), F is the
consistent boundary flux (the residual of the surface row) and R1 is the root
of the discrete Stefan condition, found by a bracketed secant iteration to
round-off. The enthalpy nonlinearity is solved by Newton's method on the
tridiagonal Jacobian; as H is piecewise linear, an iterate whose nodes stay in
the pieces used for the Jacobian is exact, which is the stopping test.
Two step ends are placed exactly instead of being rounded to the time grid:
the step in which the surface reaches T_front is split at that instant, and
the step in which beta reaches ``removal_beta`` is shortened to end there.

Measured accuracy (tests/test_resolved.py, benchmarks/bench_particle.py):
second order in space for the mean and surface temperatures (Carslaw-Jaeger
series) and for the melt time and front position of the Stefan problem (against
640 cells); about 1.75 for the centre temperature (a point value at the
r^2-singular origin); first order in time. The thesis ice sphere's melt time is
within 1 % at dt = 1 s for any n_cells >= 5 (about 20 ms); the time error
dominates, so few cells suffice.

Energy ledger (to round-off, reported as ``ledger_error``)::

    heat_in = (E_end - E_0) + melt enthalpy + handover enthalpy

heat_in is the boundary flux of the scheme summed over the steps: h A (T_f - T_R)
of each Robin step and h A (T_f - T_front) of each shedding step (then equal to
dt F + latent of the shed mass, to the Stefan iteration's round-off).
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass, fields

import numpy as np
from scipy.linalg import lapack
from skfem import Basis, BilinearForm, ElementLineP1, LinearForm, MeshLine, asm

from cdmelt.reduced.lumped import COLUMNS as LUMPED_COLUMNS
from cdmelt.reduced.lumped import EXTENSIVE, LAWS, LumpedSetup
from cdmelt.toolkit.convection import particle_h_W_m2K_nb
from cdmelt.toolkit.errors import ConfigError, SolverDivergedError
from cdmelt.toolkit.materials import T_REF_K

#: Columns of the resolved time series: the lumped ones (T_K is the mass-mean
#: temperature) plus the surface and centre temperatures.
COLUMNS = LUMPED_COLUMNS + ("T_surface_K", "T_center_K")

_NEWTON_MAX_ITER = 50
_ROOT_MAX_ITER = 100
#: Stefan residual accepted per step, relative to the particle's stored enthalpy scale
#: rho V0 (L + c_p |T_front - T_ref| + c_p |T_0 - T_ref|): 1e4 steps keep the ledger below 1e-9.
_STEFAN_TOL = 1e-14
#: Root brackets narrower than this (relative) are at round-off: the best point is taken.
_XTOL = 8.0 * np.finfo(float).eps


@dataclass(frozen=True, kw_only=True)
class ResolvedSetup(LumpedSetup):
    """A :class:`reduced.lumped.LumpedSetup` plus what conduction inside needs.

    ``dt_s`` is the backward-Euler step of the resolved model. The inherited
    default (1 ms, the DEM step of the lumped law) is far smaller than needed:
    0.25-1 s keeps an ice sphere's melt time within 0.2-0.7 % (see
    benchmarks/bench_particle.py). ``removal_beta`` must lie in (0, 1): the mesh
    cannot shrink to a point, and the core is handed over at removal.
    ``noniso_mode`` is not used: the mushy physics replaces the lumped law.
    ``cell_conductance_W_K`` enters as a series conductance (see ``_Run.hA``).
    """

    conductivity_W_mK: float      # thermal conductivity of the solid [W/(m K)]
    n_cells: int = 40             # P1 cells on the radius

    @classmethod
    def from_lumped(cls, setup: LumpedSetup, *, conductivity_W_mK: float, n_cells: int = 40,
                    **changes) -> "ResolvedSetup":
        """The resolved setup of a lumped one; ``changes`` replace fields (e.g. ``dt_s``)."""
        values = {f.name: getattr(setup, f.name) for f in fields(LumpedSetup)}
        values.update(changes)
        return cls(conductivity_W_mK=conductivity_W_mK, n_cells=n_cells, **values)


@dataclass
class ResolvedResult:
    """Time series and events of one resolved run; extensive values include N_p.

    ``t_solidus_s`` is the time the SURFACE first reached T_s (for ice T_m);
    ``t_removed_s`` the time beta reached ``removal_beta``.
    """

    columns: dict                  # name -> array, first "t_s"
    t_solidus_s: float
    t_removed_s: float
    handover_mass_kg: float        # remaining solid mass handed to the fluid at removal
    handover_enthalpy_J: float     # its enthalpy (solid reference, T_ref), mushy latent included
    ledger_error: float            # |heat_in - (dE + melt enthalpy + handover)| / heat_in
    steps: int

    def final(self, name: str) -> float:
        return float(self.columns[name][-1])


@dataclass(frozen=True)
class ReferenceOperators:
    """r^2-weighted P1 operators on the uniform mesh of [0, 1] (4 pi included).

    ``mass[i] = 4 pi int xi^2 phi_i`` (row sums of the consistent mass);
    ``stiffness`` and ``ale`` are (lower, diagonal, upper) of
    4 pi int xi^2 phi_i' phi_j' and 4 pi int phi_i d(xi^3 phi_j)/dxi.
    """

    mass: np.ndarray
    stiffness: tuple
    ale: tuple


@LinearForm
def _mass_form(v, w):
    return 4.0 * math.pi * w.x[0] ** 2 * v


@BilinearForm
def _stiffness_form(u, v, w):
    return 4.0 * math.pi * w.x[0] ** 2 * u.grad[0] * v.grad[0]


@BilinearForm
def _ale_form(u, v, w):
    x = w.x[0]
    return 4.0 * math.pi * v * (3.0 * x**2 * u + x**3 * u.grad[0])


def _tridiagonal(matrix):
    """(lower, diagonal, upper) of a sparse matrix that must be tridiagonal."""
    bands = tuple(np.asarray(matrix.diagonal(k)) for k in (-1, 0, 1))
    if abs(matrix).sum() - sum(np.abs(b).sum() for b in bands) > 1e-12 * abs(matrix).sum():
        raise SolverDivergedError("resolved particle: assembled operator is not tridiagonal")
    return bands


@functools.lru_cache(maxsize=32)
def reference_operators(n_cells: int) -> ReferenceOperators:
    """Assemble the reference operators with scikit-fem (P1, exact quadrature)."""
    mesh = MeshLine(np.linspace(0.0, 1.0, n_cells + 1))
    basis = Basis(mesh, ElementLineP1(), intorder=4)   # integrands are polynomials of degree <= 4
    if not np.array_equal(basis.nodal_dofs[0], np.arange(n_cells + 1)):
        raise SolverDivergedError("resolved particle: P1 dofs are not numbered along the radius")
    return ReferenceOperators(asm(_mass_form, basis), _tridiagonal(asm(_stiffness_form, basis)),
                              _tridiagonal(asm(_ale_form, basis)))


def _matvec(bands, x):
    lower, diag, upper = bands
    y = diag * x
    y[:-1] += upper * x[1:]
    y[1:] += lower * x[:-1]
    return y


def _solve_tridiagonal(lower, diag, upper, rhs):
    *_, x, info = lapack.dgtsv(lower, diag, upper, rhs)
    if info != 0:
        raise SolverDivergedError(f"resolved particle: singular tridiagonal system (dgtsv info={info})")
    return x


def _bracketed_secant(f, a, fa, b, fb, ftol, xtol):
    """Root of f between a and b (fa, fb of opposite sign).

    Secant steps through the last two iterates, a regula-falsi step on the
    bracket when the secant leaves it, bisection when that stalls. ``f(x)``
    returns (value, payload); the result is (x, value, payload) of the evaluated
    point with the smallest residual (the end points are never returned).
    """
    best = None
    x0, f0, x1, f1 = a, fa, b, fb
    for it in range(_ROOT_MAX_ITER):
        c = x1 - f1 * (x1 - x0) / (f1 - f0) if f1 != f0 else a
        if not min(a, b) < c < max(a, b):
            c = (a * fb - b * fa) / (fb - fa)
        if it > 10 and it % 3 == 0:
            c = 0.5 * (a + b)
        fc, payload = f(c)
        if best is None or abs(fc) < abs(best[1]):
            best = (c, fc, payload)
        if (fc > 0) == (fa > 0):
            a, fa = c, fc
        else:
            b, fb = c, fc
        if abs(fc) <= ftol or abs(b - a) <= xtol:
            return best
        x0, f0, x1, f1 = x1, f1, c, fc
    raise SolverDivergedError("resolved particle: root iteration did not converge "
                              f"(bracket [{a!r}, {b!r}], residual {fc!r})")


class _Sphere:
    """Discrete operators and material of one resolved particle."""

    def __init__(self, s: ResolvedSetup):
        ops = reference_operators(s.n_cells)
        self.m, self.K, self.C = ops.mass, ops.stiffness, ops.ale
        self.k = s.conductivity_W_mK
        self.rho, self.cp = s.density_kg_m3, s.cp_J_kgK
        self.rho_cp = s.density_kg_m3 * s.cp_J_kgK
        self.law = LAWS[s.law]
        self.mushy = s.law == "nonisothermal"
        self.T_s, self.T_l = s.T_solidus_K, s.T_liquidus_K
        self.rho_L = s.density_kg_m3 * s.latent_J_kg
        if s.law == "nonisothermal":
            self.T_front, self.L_front = s.T_liquidus_K, 0.0
            self.kinks = np.array([s.T_solidus_K, s.T_liquidus_K])
            self.mushy_capacity = self.rho_L / (s.T_liquidus_K - s.T_solidus_K)
        elif s.law == "isothermal":
            self.T_front, self.L_front = s.T_solidus_K, s.latent_J_kg
        else:
            self.T_front, self.L_front = math.inf, 0.0

    def enthalpy(self, T):
        """Volumetric enthalpy [J/m3] relative to the solid at T_ref."""
        H = self.rho_cp * (T - T_REF_K)
        if self.mushy:
            H = H + self.rho_L * np.clip((T - self.T_s) / (self.T_l - self.T_s), 0.0, 1.0)
        return H

    def _capacity(self, T):
        if not self.mushy:
            return np.full_like(T, self.rho_cp)
        inside = (T >= self.T_s) & (T < self.T_l)
        return self.rho_cp + self.mushy_capacity * inside

    def energy(self, R, T):
        """Enthalpy of the solid [J], the exact integral of the interpolated H."""
        return R**3 * float(self.m @ self.enthalpy(T))

    def residual(self, T, H0, R0, R1, dt):
        """Backward-Euler residual of every node [J], before the surface flux dt F enters row N."""
        H = self.enthalpy(T)
        dV3 = (R1**3 - R0**3) / 3.0
        return (R1**3 * self.m * (H - H0) + (R1**3 - R0**3) * self.m * H0
                + dt * self.k * R1 * _matvec(self.K, T) - dV3 * _matvec(self.C, H))

    def _jacobian(self, T, R0, R1, dt):
        cap = self._capacity(T)
        dV3 = (R1**3 - R0**3) / 3.0
        (Kl, Kd, Ku), (Cl, Cd, Cu), kR = self.K, self.C, dt * self.k * R1
        return (kR * Kl - dV3 * Cl * cap[:-1],          # (i+1, i): column i
                (R1**3 * self.m - dV3 * Cd) * cap + kR * Kd,
                kR * Ku - dV3 * Cu * cap[1:])           # (i, i+1): column i+1

    def solve(self, T0, R0, R1, dt, hA=None, T_f=None):
        """One backward-Euler step from (R0, T0) to R1.

        Robin surface when ``hA`` [W/K] and ``T_f`` are given, else the surface
        held at T_front. Returns the new nodal temperatures and F [W], the heat
        conducted into the solid at its surface: h A (T_f - T_R) for Robin, the
        residual of the surface row (the consistent boundary flux) otherwise.
        """
        robin = hA is not None
        H0 = self.enthalpy(T0)
        T = T0.copy()
        if not robin:
            T[-1] = self.T_front
        free = slice(None) if robin else slice(0, -1)
        for _ in range(_NEWTON_MAX_ITER):
            r = self.residual(T, H0, R0, R1, dt)
            lower, diag, upper = self._jacobian(T, R0, R1, dt)
            if robin:
                r[-1] -= dt * hA * (T_f - T[-1])
                diag[-1] += dt * hA
                step = _solve_tridiagonal(lower, diag, upper, r)
            else:
                step = _solve_tridiagonal(lower[:-1], diag[:-1], upper[:-1], r[:-1])
            T_new = T.copy()
            T_new[free] -= step
            # H is piecewise linear: an update that keeps every node in the piece its
            # Jacobian was taken in solved the (then linear) equations exactly
            settled = not self.mushy or np.array_equal(np.searchsorted(self.kinks, T_new, side="right"),
                                                       np.searchsorted(self.kinks, T, side="right"))
            T = T_new
            if settled:
                break
        else:
            raise SolverDivergedError(f"resolved particle: Newton on the enthalpy did not settle in "
                                      f"{_NEWTON_MAX_ITER} iterations (R={R1!r} m, dt={dt!r} s)")
        if robin:
            return T, hA * (T_f - T[-1])
        if not self.mushy:            # affine residual: the surface row after the update, exactly
            return T, (r[-1] - lower[-1] * step[-1]) / dt
        return T, self.residual(T, H0, R0, R1, dt)[-1] / dt

    def mean_T(self, T):
        return float(self.m @ T) / float(self.m.sum())


def _validate(s: ResolvedSetup):
    def need(ok, what):
        if not ok:
            raise ConfigError(f"resolved particle: {what}")

    need(s.law in LAWS, f"law={s.law!r}, allowed {sorted(LAWS)}")
    need(isinstance(s.n_cells, (int, np.integer)) and s.n_cells >= 2, f"n_cells={s.n_cells!r}, allowed integers >= 2")
    need(s.conductivity_W_mK > 0.0, f"conductivity_W_mK={s.conductivity_W_mK!r}, allowed > 0")
    need(s.diameter_m > 0.0, f"diameter_m={s.diameter_m!r}, allowed > 0")
    need(s.dt_s > 0.0 and s.t_end_s > 0.0 and s.output_interval_s > 0.0,
         f"dt_s={s.dt_s!r}, t_end_s={s.t_end_s!r}, output_interval_s={s.output_interval_s!r}: allowed > 0")
    need(0.0 < s.removal_beta < 1.0, f"removal_beta={s.removal_beta!r}, allowed (0, 1) "
         "(the mesh cannot shrink to a point; the core is handed over at removal)")
    if s.law == "nonisothermal":
        need(s.T_liquidus_K > s.T_solidus_K,
             f"T_liquidus_K={s.T_liquidus_K!r} must exceed T_solidus_K={s.T_solidus_K!r} for law 'nonisothermal'")
        need(s.T_initial_K <= s.T_liquidus_K, f"T_initial_K={s.T_initial_K!r} above T_liquidus_K={s.T_liquidus_K!r}")
    if s.law == "isothermal":
        need(s.T_initial_K <= s.T_solidus_K,
             f"T_initial_K={s.T_initial_K!r} above the melting temperature T_solidus_K={s.T_solidus_K!r}")


class _Run:
    """State and bookkeeping of one integration."""

    def __init__(self, s: ResolvedSetup):
        self.s = s
        self.sp = _Sphere(s)
        self.R = 0.5 * s.diameter_m
        self.R_start = self.R
        self.R_target = self.R * (1.0 - s.removal_beta) ** (1.0 / 3.0)
        self.T = np.full(s.n_cells + 1, float(s.T_initial_K))
        self.E0 = self.sp.energy(self.R, self.T)
        T_top = s.T_initial_K if self.sp.law == LAWS["inert"] else self.sp.T_front
        self.stefan_tol_J = _STEFAN_TOL * self.sp.rho * self.volume(self.R) * (
            s.latent_J_kg + s.cp_J_kgK * (abs(T_top - T_REF_K) + abs(s.T_initial_K - T_REF_K)))
        self.heat = self.melt_m = self.melt_H = 0.0
        self.hand_m = self.hand_H = 0.0
        self.t = 0.0
        self.last_rate = 0.0
        self.last_dV = None
        self.removed = False
        self.shedding = self.sp.law != LAWS["inert"] and s.T_initial_K >= self.sp.T_front
        solidus_now = self.sp.law != LAWS["inert"] and s.T_initial_K >= s.T_solidus_K
        self.t_solidus = 0.0 if solidus_now else math.nan
        self.t_removed = math.nan

    def hA(self, R):
        """Conductance surface-fluid [W/K] at radius R.

        With a fluid cell around the particle (``cell_conductance_W_K`` = G > 0),
        the cell temperature T_c obeys G (T_in - T_c) = N_p h A (T_c - T_R); the
        flux h A (T_c - T_R) is then G h A / (G + N_p h A) (T_in - T_R), so the
        cell enters as this series conductance, implicitly in T_R.
        """
        s = self.s
        h = particle_h_W_m2K_nb(2.0 * R, s.slip_m_s, s.fluid_density_kg_m3, s.fluid_viscosity_Pa_s,
                                s.fluid_conductivity_W_mK,
                                s.fluid_cp_J_kgK * s.fluid_viscosity_Pa_s / s.fluid_conductivity_W_mK,
                                s.nusselt_id, s.nusselt_constant, s.nusselt_factor, 0.0)
        hA = h * 4.0 * math.pi * R * R
        G = s.cell_conductance_W_K
        return hA if G <= 0.0 else G * hA / (G + s.parcel_factor * hA)

    def volume(self, R):
        return 4.0 / 3.0 * math.pi * R**3

    # -- one sub-step of length tau, ending at t + tau -------------------------------------

    def _accept(self, tau, T, R1, heat):
        if math.isnan(self.t_solidus) and self.sp.law != LAWS["inert"] and T[-1] >= self.s.T_solidus_K:
            T0s = self.T[-1]
            frac = (self.s.T_solidus_K - T0s) / (T[-1] - T0s) if T[-1] > T0s else 1.0
            self.t_solidus = self.t + frac * tau
        dm = self.sp.rho * (self.volume(self.R) - self.volume(R1))
        if dm > 0.0:
            self.melt_m += dm
            self.melt_H += dm * (self.s.cp_J_kgK * (self.sp.T_front - T_REF_K) + self.s.latent_J_kg)
        self.last_dV = (self.volume(R1) - self.volume(self.R)) / tau
        self.heat += heat
        self.last_rate = heat / tau
        self.t += tau
        self.T, self.R = T, R1

    def _robin(self, tau, T_f):
        hA = self.hA(self.R)
        T, F = self.sp.solve(self.T, self.R, self.R, tau, hA, T_f)
        return T, F * tau

    def advance(self, tau, T_f):
        """Advance by tau (or less when the particle is removed within it)."""
        if not self.shedding:
            T, heat = self._robin(tau, T_f)
            if T[-1] <= self.sp.T_front:
                self._accept(tau, T, self.R, heat)
                return
            tau_on = self._onset(tau, T_f, T[-1] - self.sp.T_front)
            self.shedding = True
            tau -= tau_on
            if tau <= 1e-12 * self.s.dt_s:
                return
        self._shed(tau, T_f)

    def _onset(self, tau, T_f, f1):
        """Split the step at the instant the surface reaches T_front; returns that sub-step.

        ``f1`` > 0 is how far a Robin step of the full tau takes the surface past T_front.
        """
        def f(x):
            T, heat = self._robin(x, T_f)
            return T[-1] - self.sp.T_front, (T, heat)

        f0 = self.T[-1] - self.sp.T_front
        if f0 >= 0.0:
            return 0.0
        x, _, (T, heat) = _bracketed_secant(f, 0.0, f0, tau, f1, 1e-12 * self.sp.T_front, _XTOL * tau)
        self._accept(x, T, self.R, heat)
        if math.isnan(self.t_solidus):   # ice: T_front is T_s, reached at this step (T may be a round-off below)
            self.t_solidus = self.t
        return x

    def _stefan(self, R1, tau, T_f):
        """Residual of the discrete Stefan condition for a step to R1 of length tau [J]."""
        T, F = self.sp.solve(self.T, self.R, R1, tau)
        q_front = self.hA(R1) * (T_f - self.sp.T_front) * tau
        g = self.sp.rho * self.sp.L_front * (self.volume(self.R) - self.volume(R1)) + tau * F - q_front
        return g, (T, q_front)

    def _shed(self, tau, T_f):
        sp = self.sp
        g0, _ = self._stefan(self.R, tau, T_f)
        if g0 >= 0.0:                 # the fluid cannot hold the surface at T_front: back to Robin
            self.shedding = False
            T, heat = self._robin(tau, T_f)
            self._accept(tau, T, self.R, heat)
            return
        # first guess of the shed volume: the last step's rate, or g0 over the latent
        # plus the heat that brings the material behind the surface to T_front
        if self.last_dV is not None and self.last_dV < 0.0:
            dV = self.last_dV * tau
        else:
            behind = sp.enthalpy(np.array([sp.T_front, self.T[-2]]))
            dV = g0 / (sp.rho * sp.L_front + max(behind[0] - behind[1], 1e-3 * sp.rho_cp))
        a, fa = self.R, g0
        V1 = self.volume(self.R) + dV
        x = max(self.R_target, (3.0 * V1 / (4.0 * math.pi)) ** (1.0 / 3.0)) if V1 > 0.0 else self.R_target
        while True:
            fx, _ = self._stefan(x, tau, T_f)
            if fx >= 0.0:
                break
            if x == self.R_target:
                self._final_step(tau, T_f, fx)
                return
            a, fa = x, fx
            x = max(self.R_target, self.R - 2.0 * (self.R - x))
        R1, _, (T, q) = _bracketed_secant(lambda r: self._stefan(r, tau, T_f), a, fa, x, fx,
                                          self.stefan_tol_J, _XTOL * self.R)
        self._accept(tau, T, R1, q)

    def _final_step(self, tau, T_f, g_full):
        """The step in which beta reaches removal_beta: shorten it to end there, then hand over.

        ``g_full`` < 0 is the Stefan residual of a full step to the removal radius
        (the fluid gives more heat than that melt needs).
        """
        def f(x):
            return self._stefan(self.R_target, x, T_f)

        b, fb = tau, g_full
        a = 0.5 * tau
        for _ in range(_ROOT_MAX_ITER):
            fa, _ = f(a)
            if fa >= 0.0:
                break
            b, fb = a, fa
            a *= 0.5
        else:
            raise SolverDivergedError("resolved particle: could not bracket the removal time")
        x, _, (T, q) = _bracketed_secant(f, a, fa, b, fb, self.stefan_tol_J, _XTOL * tau)
        self._accept(x, T, self.R_target, q)
        self.removed = True
        self.t_removed = self.t
        self.hand_m = self.sp.rho * self.volume(self.R)
        self.hand_H = self.sp.energy(self.R, self.T)

    # -- output --------------------------------------------------------------------------

    def row(self):
        s, sp = self.s, self.sp
        m = 0.0 if self.removed else sp.rho * self.volume(self.R)
        d = 0.0 if self.removed else 2.0 * self.R
        beta = 1.0 - (self.R / self.R_start) ** 3 if not math.isnan(self.t_solidus) else 0.0
        latent = self.melt_m * s.latent_J_kg
        return (self.t, d, m, sp.mean_T(self.T), beta, self.last_rate, self.heat, latent, self.heat - latent,
                self.melt_m, 0.0, self.T[-1], self.T[0])

    def ledger_error(self):
        E_end = 0.0 if self.removed else self.sp.energy(self.R, self.T)
        balance = self.heat - ((E_end - self.E0) + self.melt_H + self.hand_H)
        return abs(balance) / max(abs(self.heat), 1e-300)


#: Scalars of a run that a snapshot holds (with the nodal temperatures ``T``).
_RUN_FLOATS = ("R", "R_start", "R_target", "E0", "stefan_tol_J", "heat", "melt_m", "melt_H", "hand_m", "hand_H",
               "t", "last_rate", "t_solidus", "t_removed")


class Stepper:
    """A resolved run that can pause at an output row and continue from a snapshot.

    ``advance(t_pause)`` steps on to the first output row at or after ``t_pause``;
    ``snapshot()`` is a JSON-able dict of everything the loop carries (floats as
    ``float.hex``), ``Stepper(setup, snapshot)`` continues from it. Paused and
    continued any number of times, the rows equal the uninterrupted run's bit for bit;
    the setup may end later than the snapshot's (steps stay on the grid i dt).
    """

    def __init__(self, setup: ResolvedSetup, snapshot: dict | None = None):
        from cdmelt.toolkit.checkpoint import unpack_floats

        _validate(setup)
        self.s = setup
        self.run = _Run(setup)
        self.t_sched = np.asarray(setup.schedule_t_s, dtype=float)
        self.T_sched = np.asarray(setup.schedule_T_K, dtype=float)
        self.rows = [self.run.row()]
        self.next_out = setup.output_interval_s
        self.i = self.steps = 0
        self.stopped = False
        if snapshot is not None:
            r = self.run
            for name, v in zip(_RUN_FLOATS, unpack_floats(snapshot["floats"], "resolved checkpoint")):
                setattr(r, name, float(v))
            r.T = unpack_floats(snapshot["T"], "resolved checkpoint")
            r.last_dV = None if snapshot["last_dV"] is None else float(unpack_floats([snapshot["last_dV"]])[0])
            r.removed, r.shedding = bool(snapshot["removed"]), bool(snapshot["shedding"])
            self.rows = [tuple(row) for row in unpack_floats(snapshot["rows"]).reshape(-1, len(COLUMNS))]
            self.next_out = float(unpack_floats([snapshot["next_out"]])[0])
            self.i, self.steps, self.stopped = int(snapshot["i"]), int(snapshot["steps"]), bool(snapshot["stopped"])
            if not r.removed and self.i < self.n_steps:
                self.stopped = False

    @property
    def n_steps(self) -> int:
        return int(math.ceil(self.s.t_end_s / self.s.dt_s - 1e-9))

    @property
    def done(self) -> bool:
        return self.stopped or self.run.removed or self.i >= self.n_steps

    def advance(self, t_pause: float = math.inf) -> None:
        s, run = self.s, self.run
        while self.i < self.n_steps and not self.run.removed:
            i = self.i
            t_next = min((i + 1) * s.dt_s, s.t_end_s)
            T_f = float(np.interp(t_next, self.t_sched, self.T_sched))
            run.advance(t_next - run.t, T_f)
            self.steps += 1
            self.i += 1
            wrote = False
            if run.t >= self.next_out - 1e-9 * s.output_interval_s or run.removed or i == self.n_steps - 1:
                self.rows.append(run.row())
                wrote = True
                while self.next_out <= run.t + 1e-9 * s.output_interval_s:
                    self.next_out += s.output_interval_s
            if run.removed:
                self.stopped = True
                break
            if wrote and run.t >= t_pause:
                return
        self.stopped = True

    def snapshot(self) -> dict:
        from cdmelt.toolkit.checkpoint import pack_floats

        r = self.run
        return {"floats": pack_floats([getattr(r, n) for n in _RUN_FLOATS]), "T": pack_floats(r.T),
                "last_dV": None if r.last_dV is None else pack_floats([r.last_dV])[0],
                "removed": bool(r.removed), "shedding": bool(r.shedding), "rows": pack_floats(np.array(self.rows)),
                "next_out": pack_floats([self.next_out])[0], "i": self.i, "steps": self.steps,
                "stopped": self.stopped}

    @property
    def time_s(self) -> float:
        return self.run.t

    def result(self) -> ResolvedResult:
        s, run = self.s, self.run
        out = np.array(self.rows)
        cols = {n: out[:, j] * (s.parcel_factor if n in EXTENSIVE else 1.0) for j, n in enumerate(COLUMNS)}
        return ResolvedResult(cols, run.t_solidus, run.t_removed, run.hand_m * s.parcel_factor,
                              run.hand_H * s.parcel_factor, run.ledger_error(), self.steps)


def integrate(setup: ResolvedSetup) -> ResolvedResult:
    """Integrate one resolved particle; see the module docstring and :class:`ResolvedSetup`.

    Returns
    -------
    ResolvedResult
        Columns as :class:`reduced.lumped.LumpedResult` (T_K the mass-mean
        temperature, account_J = 0: the heat not yet in temperature or melt is
        the mushy latent held inside, part of sensible_J = heat_in - latent_J),
        plus T_surface_K and T_center_K.
    """
    stepper = Stepper(setup)
    stepper.advance()
    return stepper.result()
