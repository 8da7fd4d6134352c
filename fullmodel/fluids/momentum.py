"""Implicit momentum equation of one phase for one velocity component (thesis Eq. 2).

Finite volumes on the staggered grid: the control volume of a face velocity
spans the two cells beside it (half a cell at a pressure boundary). Terms:

    rho alpha^n V (u - u^n)/dt + sum_f F_f (u_f - u_P)          (upwind, non-conservative form)
      = - alpha_face A (p_hi - p_lo)  +  diffusion (alpha mu_eff)
        + K V (v_p - u)               (implicit drag toward the particle velocity; K from the
                                       cells, or evaluated on the face: `particle_drag`)
        - S_mass V u + S_momentum V + rho alpha g V

The non-conservative form is the conservative one minus u_P times continuity,
so the melt source adds S_mass to the diagonal and its momentum enters through
S_momentum (S_mass v_p, thesis Eq. 10). Faces on walls, symmetry planes,
inlets and faces touching masked cells are fixed rows. On an outlet face whose
fluid enters (backflow) through a patch with ``backflow = 'total_pressure'``
the static pressure is p_out - rho u^2/2 (`grid.Patch`).

With several phases, the interphase drag adds sum_r K_qr V to the diagonal
(``extra_diag``; the -K_qr V u_r links are added by `coupled`), and the
inertia uses max(alpha^n, alpha_floor) so that a phase that is absent from a
face still has a well-posed (inertia-held) velocity there.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
from numba import njit

from ..grid import Grid, sl
from .linsolve import StencilMatrix, assemble


def to_faces(c: np.ndarray, axis: int) -> np.ndarray:
    """Cell field averaged onto the faces normal to ``axis`` (boundary faces take the adjacent cell).

    Face values 0.5 (c_lo + c_hi), with c_lo = c_hi = the cell beside a boundary face. A float64 field
    on the 3D grid goes through one compiled loop (`_to_faces_nb`, the same arithmetic); other
    dtypes through numpy (a boolean field averages the logical or, as numpy adds booleans).
    """
    if isinstance(c, np.ndarray) and c.dtype == np.float64 and c.ndim == 3:
        return _to_faces_nb(c, axis)
    pad = np.concatenate([c[sl(axis, slice(0, 1))], c, c[sl(axis, slice(-1, None))]], axis=axis)
    return 0.5 * (pad[sl(axis, slice(None, -1))] + pad[sl(axis, slice(1, None))])


@njit(cache=True, inline="always")
def _cells_beside_face_nb(c, axis, i, j, k):
    """The values of ``c`` in the two cells beside face (i, j, k) of ``axis``, the end cell's at a boundary face."""
    n0, n1, n2 = c.shape
    if axis == 0:
        return c[max(i - 1, 0), j, k], c[min(i, n0 - 1), j, k]
    if axis == 1:
        return c[i, max(j - 1, 0), k], c[i, min(j, n1 - 1), k]
    return c[i, j, max(k - 1, 0)], c[i, j, min(k, n2 - 1)]


@njit(cache=True)
def _to_faces_nb(c, axis):
    """`to_faces` of a float64 (n0, n1, n2) field: one pass, no padded copy."""
    n0, n1, n2 = c.shape
    m = (n0 + (axis == 0), n1 + (axis == 1), n2 + (axis == 2))
    out = np.empty(m)
    for i in range(m[0]):
        for j in range(m[1]):
            for k in range(m[2]):
                lo, hi = _cells_beside_face_nb(c, axis, i, j, k)
                out[i, j, k] = 0.5 * (lo + hi)
    return out


def to_faces_weighted(c: np.ndarray, axis: int, w: np.ndarray) -> np.ndarray:
    """Cell field onto the faces, each side weighted by ``w`` (the plain mean where both weights vanish)."""
    den = to_faces(w, axis)
    return np.where(den > 0, to_faces(c * w, axis) / np.where(den > 0, den, 1.0), to_faces(c, axis))


class LinkGeometry(NamedTuple):
    """Grid-only inputs of `_links_nb` for the faces normal to one axis d (float64/bool arrays of the face shape).

    ``active``: 1.0 on solved faces, 0.0 on fixed ones; ``wd``: `face_weight`; ``solid_face``: faces touching a
    masked cell; ``area``/``h``: face area [m^2] and cell size [m] per axis; ``patch``: per axis, the kind of
    the low and the high box side (``PATCH_OTHER``, ``PATCH_WALL``, ``PATCH_INLET``).
    """

    active: np.ndarray
    wd: np.ndarray
    solid_face: np.ndarray
    area: np.ndarray
    h: np.ndarray
    patch: np.ndarray


PATCH_OTHER, PATCH_WALL, PATCH_INLET = 0, 1, 2


@njit(cache=True)
def _np_maximum(x, y):
    """``np.maximum`` of two floats: NaN propagates, and of two equal values (0.0 and -0.0) the second."""
    if x != x:
        return x
    if y != y:
        return y
    return x if x > y else y


@njit(cache=True)
def _links_nb(d, geo, mu_alpha, mu_alpha_d, flux0, flux1, flux2):
    """Convection-diffusion links of the d-momentum, their row sums and the boundary-face diagonal [kg/s].

    Returns (a_nb_sum, a_P, upper_0, lower_0, upper_1, lower_1, upper_2, lower_2): the links along each axis a
    as `StencilMatrix` stores them (minus the coefficients; zero-size where the faces have one row along a),
    a_nb_sum the sum of the active neighbours' coefficients per face, a_P the wall and inlet terms. The
    arithmetic is that of `assemble_component`'s numpy form, term for term and in its order.
    """
    S = geo.active.shape
    a_nb_sum = np.zeros(S)
    a_P = np.zeros(S)
    fluxes = (flux0, flux1, flux2)
    uppers = []
    lowers = []
    for a in range(3):
        s0, s1, s2 = int(a == 0), int(a == 1), int(a == 2)
        area = geo.area[a]
        if a == d:
            flux = fluxes[a]
            n0, n1, n2 = mu_alpha.shape
            upper = np.empty((n0, n1, n2))
            lower = np.empty((n0, n1, n2))
            for i in range(n0):
                for j in range(n1):
                    for k in range(n2):
                        Fc = 0.5 * (flux[i, j, k] + flux[i + s0, j + s1, k + s2])
                        D = mu_alpha[i, j, k] * area / geo.h[d]
                        c_hi = (D + _np_maximum(-Fc, 0.0)) * geo.active[i, j, k]
                        c_lo = (D + _np_maximum(Fc, 0.0)) * geo.active[i + s0, j + s1, k + s2]
                        a_nb_sum[i, j, k] += c_hi
                        upper[i, j, k] = -c_hi
                        lower[i, j, k] = -c_lo
            for i in range(n0):
                for j in range(n1):
                    for k in range(n2):
                        a_nb_sum[i + s0, j + s1, k + s2] -= lower[i, j, k]
            uppers.append(upper)
            lowers.append(lower)
            continue
        Ff = _to_faces_nb(fluxes[a], d)
        if S[a] > 1:
            n0, n1, n2 = S[0] - s0, S[1] - s1, S[2] - s2
            upper = np.empty((n0, n1, n2))
            lower = np.empty((n0, n1, n2))
            for i in range(n0):
                for j in range(n1):
                    for k in range(n2):
                        i1, j1, k1 = i + s0, j + s1, k + s2
                        wlo = geo.wd[i, j, k]
                        Fad = Ff[i1, j1, k1] * wlo
                        m_lo, m_hi = mu_alpha_d[i, j, k], mu_alpha_d[i1, j1, k1]
                        one_solid = geo.solid_face[i, j, k] != geo.solid_face[i1, j1, k1]
                        mu_edge = _np_maximum(m_lo, m_hi) if one_solid else 0.5 * (m_lo + m_hi)
                        D = mu_edge * area * wlo / geo.h[a] * (2.0 if one_solid else 1.0)
                        c_hi = (D + _np_maximum(-Fad, 0.0)) * geo.active[i, j, k]
                        c_lo = (D + _np_maximum(Fad, 0.0)) * geo.active[i1, j1, k1]
                        a_nb_sum[i, j, k] += c_hi
                        upper[i, j, k] = -c_hi
                        lower[i, j, k] = -c_lo
            for i in range(n0):
                for j in range(n1):
                    for k in range(n2):
                        a_nb_sum[i + s0, j + s1, k + s2] -= lower[i, j, k]
            uppers.append(upper)
            lowers.append(lower)
        else:
            uppers.append(np.empty((0, 0, 0)))
            lowers.append(np.empty((0, 0, 0)))
        for hi in range(2):
            kind = geo.patch[a, hi]
            if kind == PATCH_OTHER:
                continue
            m0, m1, m2 = S[0] if a != 0 else 1, S[1] if a != 1 else 1, S[2] if a != 2 else 1
            for i0 in range(m0):
                for j0 in range(m1):
                    for k0 in range(m2):
                        i = i0 + (S[0] - 1) * hi * s0
                        j = j0 + (S[1] - 1) * hi * s1
                        k = k0 + (S[2] - 1) * hi * s2
                        a_P[i, j, k] += 2.0 * mu_alpha_d[i, j, k] * area * geo.wd[i, j, k] / geo.h[a]
                        if kind == PATCH_INLET:
                            F_b = Ff[i + hi * s0, j + hi * s1, k + hi * s2]  # Ff has one more row along a
                            a_P[i, j, k] += _np_maximum(-F_b if hi else F_b, 0.0) * geo.wd[i, j, k]
    return a_nb_sum, a_P, uppers[0], lowers[0], uppers[1], lowers[1], uppers[2], lowers[2]


class MomentumTerms(NamedTuple):
    """Per-face arrays of `_system_nb` (the face shape S; ``alpha_old``, ``S_mass``, ``v_p``, ``S_momentum``: cells).

    ``a_nb_sum``/``a_P``: `_links_nb`'s (a_P with the backflow term); ``rho_inertia``: density of the inertia
    [kg/m^3]; ``rho``: of the body force; ``K``: particle drag K V [kg/s]; ``alpha_f``: volume fraction of the
    pressure and gravity force; ``dp``: p_hi - p_lo [Pa]; ``extra_diag``: unrelaxed diagonal [kg/s];
    ``active``: solved faces; ``value``: the fixed faces' velocity [m/s]; ``vol``: control volume [m^3].
    """

    a_nb_sum: np.ndarray
    a_P: np.ndarray
    rho_inertia: np.ndarray
    alpha_old: np.ndarray
    K: np.ndarray
    S_mass: np.ndarray
    v_p: np.ndarray
    S_momentum: np.ndarray
    rho: np.ndarray
    alpha_f: np.ndarray
    dp: np.ndarray
    u_old: np.ndarray
    u_prev: np.ndarray
    extra_diag: np.ndarray
    active: np.ndarray
    value: np.ndarray
    vol: np.ndarray


class MomentumScalars(NamedTuple):
    """Scalars of `_system_nb`: component ``d``, step [s], relaxation, inertia floor of alpha, g_d [m/s^2],
    face area normal to d [m^2], SIMPLEC (``consistent``), whether ``extra_diag`` is added."""

    d: int
    dt: float
    relax: float
    alpha_floor: float
    gravity: float
    area: float
    consistent: bool
    has_extra: bool


@njit(cache=True)
def _system_nb(t, c):
    """(diag, b, denom, d_coef, weight) of the d-momentum from its terms: `assemble_component`'s numpy form,
    each operation in its order."""
    aof = _to_faces_nb(t.alpha_old, c.d)
    Smf = _to_faces_nb(t.S_mass, c.d)
    vpf = _to_faces_nb(t.v_p, c.d)
    Smom = _to_faces_nb(t.S_momentum, c.d)
    n0, n1, n2 = t.a_P.shape
    diag = np.empty((n0, n1, n2))
    b_out = np.empty((n0, n1, n2))
    denom = np.empty((n0, n1, n2))
    d_coef = np.empty((n0, n1, n2))
    weight = np.empty((n0, n1, n2))
    for i in range(n0):
        for j in range(n1):
            for k in range(n2):
                vol = t.vol[i, j, k]
                K = t.K[i, j, k]
                a_t = t.rho_inertia[i, j, k] * _np_maximum(aof[i, j, k], c.alpha_floor) * vol / c.dt
                a_nb = t.a_nb_sum[i, j, k]
                a_P = t.a_P[i, j, k] + (a_nb + a_t + K + Smf[i, j, k] * vol)
                af = t.alpha_f[i, j, k]
                b = (a_t * t.u_old[i, j, k] + K * vpf[i, j, k] + Smom[i, j, k] * vol
                     + t.rho[i, j, k] * af * c.gravity * vol - af * c.area * t.dp[i, j, k])
                a_P = a_P / c.relax
                b = b + (1.0 - c.relax) * a_P * t.u_prev[i, j, k]
                if c.has_extra:
                    a_P = a_P + t.extra_diag[i, j, k]
                if t.active[i, j, k]:
                    diag[i, j, k] = a_P
                    b_out[i, j, k] = b
                    den = a_P - a_nb if c.consistent else a_P
                    denom[i, j, k] = den
                    d_coef[i, j, k] = af * c.area / den
                    weight[i, j, k] = abs(t.rho[i, j, k] * af * c.gravity * vol)
                else:
                    diag[i, j, k] = 1.0
                    b_out[i, j, k] = t.value[i, j, k]
                    denom[i, j, k] = 1.0
                    d_coef[i, j, k] = 0.0
                    weight[i, j, k] = 0.0
    return diag, b_out, denom, d_coef, weight


def _is_grid_field(x) -> bool:
    """A float64 array with three axes (what the compiled kernels take)."""
    return isinstance(x, np.ndarray) and x.dtype == np.float64 and x.ndim == 3


def fixed_faces(grid: Grid, d: int) -> tuple[np.ndarray, np.ndarray]:
    """Faces normal to ``d`` whose velocity is prescribed, and the prescribed value [m/s]."""
    fixed = ~grid.face_open(d)
    value = np.zeros(grid.face_shape(d))
    for hi, end in ((False, slice(0, 1)), (True, slice(-1, None))):
        patch = grid.patch(d, hi)
        if patch.kind == "inlet":
            fixed[sl(d, end)] = True
            value[sl(d, end)] = np.where(grid.fluid[sl(d, end)], (-1.0 if hi else 1.0) * patch.velocity_m_s, 0.0)
    return fixed, value


def face_weight(grid: Grid, d: int) -> np.ndarray:
    """Control volume of each face normal to ``d`` in cell volumes (1/2 on the box sides)."""
    wd = np.ones(grid.face_shape(d))
    wd[sl(d, slice(0, 1))] = 0.5
    wd[sl(d, slice(-1, None))] = 0.5
    return wd


@dataclass(frozen=True)
class ComponentGeometry:
    """What the momentum of component ``d`` takes from the grid alone (the same every step).

    ``fixed``/``value``: `fixed_faces`; ``wd``: `face_weight`; ``vol``: control volume per face [m^3];
    ``solid_face``: faces touching a masked cell; ``area``: face area normal to each axis [m^2];
    ``kernel``: the same as `LinkGeometry` for `_links_nb`.
    """

    fixed: np.ndarray
    value: np.ndarray
    wd: np.ndarray
    vol: np.ndarray
    solid_face: np.ndarray
    area: tuple[float, float, float]
    kernel: LinkGeometry


def component_geometry(grid: Grid, d: int) -> ComponentGeometry:
    """`ComponentGeometry` of the faces normal to ``d`` (computed once per grid by the solver)."""
    fixed, value = fixed_faces(grid, d)
    wd = face_weight(grid, d)
    arrays = (fixed, value, wd, grid.cell_volume_m3 * wd, to_faces(grid.solid_mask.astype(float), d) > 0)
    area = tuple(grid.face_area_m2(a) for a in range(3))
    codes = {"wall": PATCH_WALL, "inlet": PATCH_INLET}
    patch = np.array([[codes.get(grid.patch(a, hi).kind, PATCH_OTHER) for hi in (False, True)] for a in range(3)])
    kernel = LinkGeometry(np.where(fixed, 0.0, 1.0), wd, arrays[4], np.array(area, dtype=float),
                          np.array([float(x) for x in grid.h]), patch)
    for arr in arrays + tuple(kernel):
        arr.flags.writeable = False  # shared by every step
    return ComponentGeometry(*arrays, area, kernel)


@dataclass
class MomentumSystem:
    """Assembled system of one component: A u = b, with the SIMPLE coefficient d = alpha A / denom.

    ``denom`` is a_P (SIMPLE) or a_P - sum a_nb (SIMPLEC) on active faces, 1 on fixed ones;
    ``weight`` is |rho alpha g V| per face, the scale of a residual where gravity and
    pressure nearly cancel (a phase at hydrostatic rest has b close to 0).
    """

    A: StencilMatrix
    b: np.ndarray
    d_coef: np.ndarray
    fixed: np.ndarray
    denom: np.ndarray
    weight: np.ndarray


def boundary_pressure(grid: Grid, p: np.ndarray, d: int, *, correction: bool = False) -> np.ndarray:
    """Pressure padded along ``d`` with the outlet pressures (0 for a correction; the adjacent cell elsewhere)."""
    ends = []
    for hi, end in ((False, slice(0, 1)), (True, slice(-1, None))):
        patch = grid.patch(d, hi)
        edge = p[sl(d, end)]
        ends.append(np.full_like(edge, 0.0 if correction else patch.p_Pa) if patch.kind == "outlet" else edge)
    return np.concatenate([ends[0], p, ends[1]], axis=d)


def pressure_difference(grid: Grid, p: np.ndarray, d: int, *, correction: bool = False) -> np.ndarray:
    """p_hi - p_lo across every face normal to ``d``: ``np.diff(boundary_pressure(...), axis=d)``, in one
    compiled pass for a float64 field (an outlet end takes its pressure, 0 for a correction; any other
    end the adjacent cell, so 0 there)."""
    if not (isinstance(p, np.ndarray) and p.dtype == np.float64 and p.ndim == 3):
        return np.diff(boundary_pressure(grid, p, d, correction=correction), axis=d)
    ends = []
    for hi in (False, True):
        patch = grid.patch(d, hi)
        ends.append((patch.kind == "outlet", 0.0 if correction else float(patch.p_Pa)))
    return _pressure_difference_nb(p, d, ends[0][0], ends[0][1], ends[1][0], ends[1][1])


@njit(cache=True)
def _pressure_difference_nb(p, axis, lo_fixed, lo_p, hi_fixed, hi_p):
    n0, n1, n2 = p.shape
    n = p.shape[axis]
    m = (n0 + (axis == 0), n1 + (axis == 1), n2 + (axis == 2))
    out = np.empty(m)
    for i in range(m[0]):
        for j in range(m[1]):
            for k in range(m[2]):
                f = i if axis == 0 else (j if axis == 1 else k)
                a, b = _cells_beside_face_nb(p, axis, i, j, k)
                if f == 0 and lo_fixed:
                    a = lo_p
                if f == n and hi_fixed:
                    b = hi_p
                out[i, j, k] = b - a
    return out


class PhaseFields(NamedTuple):
    """The fields of one phase that :func:`assemble_component` reads."""

    rho: float | np.ndarray
    """Density [kg/m^3]: a number, or an array per face (a variable-density phase)."""
    alpha: np.ndarray
    """Volume fraction per cell [-]."""
    alpha_old: np.ndarray
    """Volume fraction per cell at the step's start [-]."""
    mu_eff: np.ndarray
    """Effective viscosity per cell [Pa s]."""
    mass_flux: list[np.ndarray]
    """Face mass fluxes of the three directions [kg/s]."""
    u_old: np.ndarray
    """Velocity component per face at the step's start [m/s]."""
    u_prev: np.ndarray
    """Velocity component per face of the last iterate [m/s]."""
    rho_old: np.ndarray | None = None
    """Density per face at the step's start, for the inertia of a variable-density phase (None: ``rho``)."""


class StepControls(NamedTuple):
    """Step, relaxation and options of one momentum assembly."""

    dt: float
    """Time step [s]."""
    relax: float
    """Under-relaxation factor of the velocity [-]."""
    gravity_m_s2: tuple
    """Gravity vector [m/s^2]."""
    consistent: bool = True
    """SIMPLEC d coefficients (False: SIMPLE)."""
    alpha_floor: float = 0.0
    """Lower bound of the volume fraction of the inertia term [-]."""


class FaceTerms(NamedTuple):
    """Optional per-face and per-cell terms of one momentum assembly (None: not used)."""

    extra_diag: np.ndarray | None = None
    """[kg/s] per face, added to a_P after relaxation (the interphase drag sum_r K_qr V, whose links to the
    other phases are not relaxed either)."""
    drag_weight: np.ndarray | None = None
    """Per cell, weights the two sides of a face when the particle K is put on it."""
    alpha_face: np.ndarray | None = None
    """Per face, replaces the cell-average alpha of the pressure and gravity force (and of d)."""
    particle_K_face: np.ndarray | None = None
    """[kg/(m^3 s)] per face, replaces the coupling's cell K (`particle_drag`)."""


def assemble_component(grid: Grid, d: int, fields: PhaseFields, p: np.ndarray, coupling, step: StepControls,
                       faces: FaceTerms = FaceTerms(), geometry: ComponentGeometry | None = None) -> MomentumSystem:
    """Assemble the momentum equation for velocity component ``d`` of one phase (:class:`PhaseFields`) in the
    pressure ``p`` [Pa] per cell with its particle ``coupling``, under ``step`` (:class:`StepControls`) and the
    optional ``faces`` terms (:class:`FaceTerms`); ``geometry``: `component_geometry` of ``grid`` and ``d``, if
    the caller keeps it. A per-face ``rho`` (a variable-density phase) takes ``rho_old`` per face in its
    inertia, the density at the step's start (the non-conservative form of a variable density).
    """
    rho, alpha, alpha_old, mu_eff, mass_flux, u_old, u_prev, rho_old = fields
    dt, relax, gravity_m_s2, consistent, alpha_floor = step
    extra_diag, drag_weight, alpha_face, particle_K_face = faces
    S = grid.face_shape(d)
    geo = component_geometry(grid, d) if geometry is None else geometry
    fixed, value, vol = geo.fixed, geo.value, geo.vol
    active = ~fixed

    mu_alpha = mu_eff * alpha
    mu_alpha_d = to_faces(mu_alpha, d)
    flux = [np.asarray(f, dtype=np.float64) for f in mass_flux]
    a_nb_sum, a_P, *ul = _links_nb(d, geo.kernel, np.asarray(mu_alpha, dtype=np.float64), mu_alpha_d, *flux)
    links = [(a, ul[2 * a], ul[2 * a + 1]) for a in range(3) if a == d or S[a] > 1]

    alpha_f = to_faces(alpha, d) if alpha_face is None else alpha_face
    for hi, end in ((False, slice(0, 1)), (True, slice(-1, None))):
        patch = grid.patch(d, hi)
        if patch.kind == "outlet" and patch.backflow == "total_pressure":
            # entering from rest at p_out: the face's static pressure is p_out - rho u^2/2, a force
            # -rho/2 |u| u alpha A on backflow, linearised on the last iterate (continuous in u)
            rows = sl(d, end)
            inward = np.maximum(-u_prev[rows] if hi else u_prev[rows], 0.0)
            a_P[rows] += 0.5 * (rho if np.isscalar(rho) else rho[rows]) * alpha_f[rows] * geo.area[d] * inward
    if particle_K_face is not None:
        K = particle_K_face * vol
    elif drag_weight is None:
        K = to_faces(coupling.K_kg_m3s, d) * vol
    else:
        K = to_faces_weighted(coupling.K_kg_m3s, d, drag_weight) * vol
    cells = (alpha_old, coupling.S_mass_kg_m3s, coupling.v_p_m_s[d], coupling.S_momentum_N_m3[d])
    if all(_is_grid_field(f) for f in cells) and isinstance(p, np.ndarray) and p.dtype == np.float64:
        def per_face(x):
            if type(x) is np.ndarray and x.dtype == np.float64 and x.shape == S:
                return x
            return np.full(S, x, dtype=np.float64)
        terms = MomentumTerms(
            a_nb_sum=a_nb_sum, a_P=a_P, rho_inertia=per_face(rho if rho_old is None else rho_old),
            alpha_old=alpha_old, K=per_face(K), S_mass=cells[1], v_p=cells[2], S_momentum=cells[3],
            rho=per_face(rho), alpha_f=per_face(alpha_f), dp=pressure_difference(grid, p, d),
            u_old=per_face(u_old), u_prev=per_face(u_prev),
            extra_diag=per_face(0.0 if extra_diag is None else extra_diag), active=active, value=value, vol=vol)
        scalars = MomentumScalars(d, float(dt), float(relax), float(alpha_floor), float(gravity_m_s2[d]),
                                  float(geo.area[d]), bool(consistent), extra_diag is not None)
        diag, b, denom, d_coef, weight = _system_nb(terms, scalars)
        return MomentumSystem(assemble(S, diag, links), b.ravel(), d_coef, fixed, denom, weight.ravel())
    a_t = (rho if rho_old is None else rho_old) * np.maximum(to_faces(alpha_old, d), alpha_floor) * vol / dt
    a_P += a_nb_sum + a_t + K + to_faces(coupling.S_mass_kg_m3s, d) * vol
    dp = pressure_difference(grid, p, d)
    b = (a_t * u_old + K * to_faces(coupling.v_p_m_s[d], d)
         + to_faces(coupling.S_momentum_N_m3[d], d) * vol
         + rho * alpha_f * gravity_m_s2[d] * vol
         - alpha_f * geo.area[d] * dp)
    a_P = a_P / relax
    b = b + (1.0 - relax) * a_P * u_prev
    if extra_diag is not None:
        # not relaxed: the interphase drag is implicit with its links to the other phases (`coupled`); relaxing
        # only its diagonal would add a friction (1/relax - 1) K that the correction coefficients take as real
        a_P = a_P + extra_diag
    diag = np.where(active, a_P, 1.0)
    b = np.where(active, b, value)
    # SIMPLE: d = alpha A / a_P; SIMPLEC drops the neighbours' share: d = alpha A / (a_P - sum a_nb)
    denom = np.where(active, a_P - a_nb_sum if consistent else a_P, 1.0)
    d_coef = np.where(active, alpha_f * geo.area[d] / denom, 0.0)
    weight = np.where(active, np.abs(rho * alpha_f * gravity_m_s2[d] * vol), 0.0)
    return MomentumSystem(assemble(S, diag, links), b.ravel(), d_coef, fixed, denom, weight.ravel())
