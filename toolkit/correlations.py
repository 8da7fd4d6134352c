"""Closure correlations: particle Nusselt laws, drag laws and gas–liquid exchange.

Sources are the thesis (CD-MELT; equation numbers below) and the papers cited
in each docstring. Every closure is a pure, vectorised numpy function; those
that the full model evaluates per particle per step also come as numba scalar
functions (suffix ``_nb``). Where the formula is plain arithmetic, the numpy
and the numba version are compiled from the same private function, so the
formula is written once; piecewise laws have a numba twin, tested against it.

Interchangeable closures live in registries: `NUSSELT` (name -> ``f(Re, Pr,
**extra)``) and `DRAG_PAIR` (name -> ``K(alpha_p, alpha_q, rho_q, mu_q, d_p,
slip)``), with integer ids (`NUSSELT_ID`, `DRAG_PAIR_ID`) for numba kernels.
"""

import math

import numpy as np
from numba import njit

from cdmelt.toolkit.errors import ConfigError, ModelNotAvailableError, ModelRangeError

# ---------------------------------------------------------------------------
# Nusselt laws for a sphere (and a packed bed)
# ---------------------------------------------------------------------------


def _ranz_marshall(Re, Pr):
    return 2.0 + 0.6 * Re**0.5 * Pr ** (1.0 / 3.0)


def _whitaker(Re, Pr, mu_ratio):
    return 2.0 + (0.4 * Re**0.5 + 0.06 * Re ** (2.0 / 3.0)) * Pr**0.4 * mu_ratio**0.25


def _melissari_argyropoulos(Re, Pr):
    return 2.0 + 0.47 * Re**0.5 * Pr**0.36


def _wakao_kaguei(Re, Pr):
    return 2.0 + 1.1 * Pr ** (1.0 / 3.0) * Re**0.6


def _mixed_convection(Re, Pr, Gr, n):
    forced = 0.6 * Re**0.5 * Pr ** (1.0 / 3.0)
    natural = 0.589 * (Gr * Pr) ** 0.25 / (1.0 + (0.469 / Pr) ** (9.0 / 16.0)) ** (4.0 / 9.0)
    return 2.0 + (forced**n + natural**n) ** (1.0 / n)


ranz_marshall_nb = njit(cache=True)(_ranz_marshall)
whitaker_nb = njit(cache=True)(_whitaker)
melissari_argyropoulos_nb = njit(cache=True)(_melissari_argyropoulos)
wakao_kaguei_nb = njit(cache=True)(_wakao_kaguei)
mixed_convection_nb = njit(cache=True)(_mixed_convection)


def _floats(*values):
    return tuple(np.asarray(v, dtype=float) for v in values)


def ranz_marshall(Re, Pr):
    """Ranz–Marshall Nusselt number of a sphere (thesis Eq. 30).

    Nu = 2 + 0.6 Re^(1/2) Pr^(1/3). The thesis's default for particle–fluid
    heat transfer, and (with droplet variables) for gas–liquid heat (Eq. 52).

    Parameters
    ----------
    Re : array_like
        Particle Reynolds number on diameter and slip speed (Eq. 31) [-].
    Pr : array_like
        Prandtl number of the fluid [-].

    Returns
    -------
    ndarray
        Nu [-], based on the particle diameter.

    Notes
    -----
    Validity: measured for 0 <= Re <= 200 and shown by the authors to
    extrapolate about five-fold, so 0 <= Re <= 1000 here; the Prandtl range is
    not stated and is not checked.

    References
    ----------
    Ranz, W. E., Marshall, W. R., Evaporation from drops, Chem. Eng. Prog. 48
    (1952) 141–146, 173–180.
    """
    return _ranz_marshall(*_floats(Re, Pr))


def whitaker(Re, Pr, *, mu_ratio=1.0):
    """Whitaker's Nusselt number of a sphere.

    Nu = 2 + (0.4 Re^(1/2) + 0.06 Re^(2/3)) Pr^0.4 (mu/mu_s)^(1/4), properties
    at the free-stream temperature except mu_s, the viscosity at the surface
    temperature.

    Parameters
    ----------
    Re : array_like
        Particle Reynolds number [-].
    Pr : array_like
        Prandtl number of the fluid [-].
    mu_ratio : array_like, optional
        mu_free_stream / mu_surface [-]. The default 1 drops the viscosity
        correction.

    Returns
    -------
    ndarray
        Nu [-].

    Notes
    -----
    Validity: 3.5 <= Re <= 7.6e4, 0.71 <= Pr <= 380, 1 <= mu/mu_s <= 3.2. For
    ice melting in warm water the surface is colder and more viscous than the
    stream, mu/mu_s is about 0.45, outside the fitted range.

    References
    ----------
    Whitaker, S., Forced convection heat transfer correlations for flow in
    pipes, past flat plates, single cylinders, single spheres, and for flow in
    packed beds and tube bundles, AIChE J. 18 (1972) 361–371.
    """
    return _whitaker(*_floats(Re, Pr, mu_ratio))


def melissari_argyropoulos(Re, Pr):
    """Melissari–Argyropoulos Nusselt number of a sphere.

    Nu = 2 + 0.47 Re^(1/2) Pr^0.36, derived for spheres including melting ones.

    Parameters
    ----------
    Re : array_like
        Particle Reynolds number [-].
    Pr : array_like
        Prandtl number of the fluid [-].

    Returns
    -------
    ndarray
        Nu [-].

    Notes
    -----
    Validity: 1e2 <= Re <= 5e4, 3e-3 <= Pr <= 10.

    References
    ----------
    Melissari, B., Argyropoulos, S. A., Development of a heat transfer
    dimensionless correlation for spheres immersed in a wide range of Prandtl
    number fluids, Int. J. Heat Mass Transfer 48 (2005) 4333–4341.
    """
    return _melissari_argyropoulos(*_floats(Re, Pr))


def wakao_kaguei(Re, Pr):
    """Wakao–Kaguei particle-to-fluid Nusselt number in a packed bed.

    Nu = 2 + 1.1 Pr^(1/3) Re^0.6.

    Parameters
    ----------
    Re : array_like
        Reynolds number on particle diameter and *superficial* velocity,
        rho U d / mu with U = eps |u_slip| [-] (not the slip speed of Eq. 31).
    Pr : array_like
        Prandtl number of the fluid [-].

    Returns
    -------
    ndarray
        Nu [-].

    Notes
    -----
    Validity: fitted for 3 <= Re <= 3000; the Prandtl range is not stated in
    our source and is not checked.

    References
    ----------
    Wakao, N., Kaguei, S., Heat and Mass Transfer in Packed Beds, Gordon and
    Breach, 1982.
    """
    return _wakao_kaguei(*_floats(Re, Pr))


def mixed_convection(Re, Pr, *, Gr=0.0, n=3.0):
    """Mixed (forced + natural) convection from a sphere: an option for low speeds.

    Forced part: Ranz–Marshall. Natural part: Churchill's sphere correlation,
    Nu_N = 2 + 0.589 Ra^(1/4) / [1 + (0.469/Pr)^(9/16)]^(4/9), Ra = Gr Pr.
    They are combined by the Churchill–Usagi rule with exponent n, applied to
    the convective parts above the conduction limit that both contain:

        Nu = 2 + [(Nu_F - 2)^n + (Nu_N - 2)^n]^(1/n).

    Blending the full values, (Nu_F^n + Nu_N^n)^(1/n), would give
    2^(1+1/n) = 2.52 instead of 2 for a sphere in still, isothermal fluid; the
    form above reduces to Ranz–Marshall for Gr = 0 and to Churchill for Re = 0.
    The plus sign is for buoyancy assisting the forced flow; for opposing flow
    this over-predicts.

    The thesis (§4.3.2) attributes its under-predicted melting at 0.01 m/s to a
    forced-only law; this is the option for such scenes, not the thesis method.

    Parameters
    ----------
    Re : array_like
        Particle Reynolds number [-].
    Pr : array_like
        Prandtl number of the fluid [-].
    Gr : array_like, optional
        Grashof number on the diameter, from the *magnitude* of the density
        difference, g rho |rho_s - rho_inf| d^3 / mu^2 (`toolkit.groups.grashof`).
        Water has its density maximum near 4 °C (277 K): around melting ice
        beta changes sign, so Gr must come from the actual densities, not from
        beta dT; even so, near the inversion the boundary-layer flow reverses
        and any single-cell correlation is rough.
    n : float, optional
        Blending exponent; 3 is Churchill's recommendation for assisting flow
        (Incropera & DeWitt suggest up to 4 for transverse flow over spheres).

    Returns
    -------
    ndarray
        Nu [-].

    Notes
    -----
    Validity: the forced part as Ranz–Marshall (Re <= 1000); the natural part
    for Pr >= 0.7 and Ra <= 1e11.

    References
    ----------
    Churchill, S. W., Free convection around immersed bodies, in Heat Exchanger
    Design Handbook, §2.5.7, Hemisphere, 1983 (natural convection, sphere).
    Churchill, S. W., Usagi, R., A general expression for the correlation of
    rates of transfer and other phenomena, AIChE J. 18 (1972) 1121–1128.
    Churchill, S. W., A comprehensive correlating equation for laminar,
    assisting, forced and free convection, AIChE J. 23 (1977) 10–16.
    """
    return _mixed_convection(*_floats(Re, Pr, Gr, n))


NUSSELT = {
    "ranz_marshall": ranz_marshall,
    "whitaker": whitaker,
    "melissari_argyropoulos": melissari_argyropoulos,
    "wakao_kaguei": wakao_kaguei,
    "mixed_convection": mixed_convection,
}
"""Nusselt laws by name; each is ``f(Re, Pr, **extra) -> Nu`` with keyword-only extras."""

NUSSELT_ID = {name: i for i, name in enumerate(NUSSELT)}
"""Integer id of each Nusselt law, for `nusselt_nb` inside numba kernels."""

_RANZ_MARSHALL, _WHITAKER, _MELISSARI_ARGYROPOULOS, _WAKAO_KAGUEI, _MIXED = range(5)


@njit(cache=True)
def nusselt_nb(model_id, Re, Pr, Gr=0.0):
    """Nusselt number by law id (`NUSSELT_ID`), for numba kernels.

    Whitaker is evaluated without viscosity correction (mu_ratio = 1) and the
    mixed-convection law with n = 3; `Gr` [-] is used by mixed convection only.
    """
    if model_id == _RANZ_MARSHALL:
        return ranz_marshall_nb(Re, Pr)
    if model_id == _WHITAKER:
        return whitaker_nb(Re, Pr, 1.0)
    if model_id == _MELISSARI_ARGYROPOULOS:
        return melissari_argyropoulos_nb(Re, Pr)
    if model_id == _WAKAO_KAGUEI:
        return wakao_kaguei_nb(Re, Pr)
    if model_id == _MIXED:
        return mixed_convection_nb(Re, Pr, Gr, 3.0)
    raise ConfigError("nusselt_nb: unknown model id; valid ids are the values of NUSSELT_ID")


# Validity ranges: (Re range, Pr range, source); extras checked by check_validity.
_VALIDITY = {
    "ranz_marshall": ((0.0, 1000.0), (0.0, math.inf), "Ranz & Marshall 1952"),
    "whitaker": ((3.5, 7.6e4), (0.71, 380.0), "Whitaker 1972"),
    "melissari_argyropoulos": ((1e2, 5e4), (3e-3, 10.0), "Melissari & Argyropoulos 2005"),
    "wakao_kaguei": ((3.0, 3000.0), (0.0, math.inf), "Wakao & Kaguei 1982"),
    "mixed_convection": ((0.0, 1000.0), (0.7, math.inf), "Ranz & Marshall 1952; Churchill 1983"),
}
_EXTRA_RANGES = {
    "whitaker": {"mu_ratio": (1.0, 3.2)},
    "mixed_convection": {"Gr": (0.0, math.inf)},
}
_RAYLEIGH_MAX = 1e11  # Churchill's sphere correlation (natural part of mixed_convection)


def _known(name):
    if name not in NUSSELT:
        raise ModelNotAvailableError(
            f"Nusselt correlation {name!r} is not provided; choose one of {sorted(NUSSELT)}")


def validity(name):
    """Validity ranges of a Nusselt law.

    Parameters
    ----------
    name : str
        A key of `NUSSELT`.

    Returns
    -------
    tuple
        ``((Re_min, Re_max), (Pr_min, Pr_max))``; an unstated bound is ``inf``
        or 0 (not checked).
    """
    _known(name)
    re_range, pr_range, _ = _VALIDITY[name]
    return re_range, pr_range


def _out_of_range(name, label, values, lo, hi, source):
    v = np.asarray(values, dtype=float).ravel()
    bad = v[~((v >= lo) & (v <= hi))]
    if bad.size == 0:
        return None
    return (f"{name}: {label} outside its validity range [{lo:g}, {hi:g}] ({source}): "
            f"{bad.size} of {v.size} values, from {bad.min():g} to {bad.max():g}")


def check_validity(name, Re, Pr, strict=False, **extra):
    """Check Reynolds and Prandtl numbers (and extras) against a law's validity range.

    Parameters
    ----------
    name : str
        A key of `NUSSELT`.
    Re, Pr : array_like
        Reynolds and Prandtl numbers [-] the law is (to be) evaluated at.
    strict : bool, optional
        Raise instead of returning warnings.
    **extra
        The law's own extra arguments: ``mu_ratio`` for Whitaker, ``Gr`` for
        mixed convection (checked as Ra = Gr Pr <= 1e11).

    Returns
    -------
    list of str
        One warning per quantity out of range; empty when all are inside.

    Raises
    ------
    ModelRangeError
        If `strict` and a value is out of range.
    ConfigError
        If an extra argument is not one the law takes.
    """
    _known(name)
    (re_lo, re_hi), (pr_lo, pr_hi), source = _VALIDITY[name]
    allowed = _EXTRA_RANGES.get(name, {})
    unknown = set(extra) - set(allowed)
    if unknown:
        raise ConfigError(f"check_validity: {sorted(unknown)} are not arguments of {name!r}; "
                          f"it takes {sorted(allowed) or 'none'}")
    checks = [("Re", Re, re_lo, re_hi), ("Pr", Pr, pr_lo, pr_hi)]
    checks += [(key, extra[key], *allowed[key]) for key in extra]
    if name == "mixed_convection" and "Gr" in extra:
        Ra = np.asarray(extra["Gr"], float) * np.asarray(Pr, float)
        checks.append(("Ra = Gr Pr", Ra, 0.0, _RAYLEIGH_MAX))
    warnings = [w for label, values, lo, hi in checks
                if (w := _out_of_range(name, label, values, lo, hi, source)) is not None]
    if strict and warnings:
        raise ModelRangeError("; ".join(warnings))
    return warnings


# ---------------------------------------------------------------------------
# Drag on a single sphere: Morsi–Alexander, particle relaxation time
# ---------------------------------------------------------------------------

# Thesis Table 3.2 (Morsi & Alexander 1972): row i applies from _MA_RE_LOWER[i-1]
# (inclusive) up to _MA_RE_LOWER[i]; row 0 below Re = 0.1, the last from 1e4 on.
_MA_RE_LOWER = np.array([0.1, 1.0, 10.0, 100.0, 1000.0, 5000.0, 10000.0])
_MA_A1 = np.array([0.0, 3.69, 1.222, 0.6167, 0.3644, 0.357, 0.46, 0.5191])
_MA_A2 = np.array([24.0, 22.73, 29.1667, 46.5, 98.33, 148.62, -490.546, -1662.5])
_MA_A3 = np.array([0.0, 0.0903, -3.8889, -116.67, -2778.0, -47500.0, 578700.0, 5416700.0])


def drag_coefficient_morsi_alexander(Re):
    """Drag coefficient of a smooth sphere, Morsi–Alexander (thesis Eq. 46, Table 3.2).

    C_d = a1 + a2/Re + a3/Re^2 with (a1, a2, a3) piecewise in Re. The pieces
    do not join exactly: the largest jump is 2.3 % at Re = 1e4.

    Parameters
    ----------
    Re : array_like
        Particle Reynolds number (Eq. 45) [-], >= 0.

    Returns
    -------
    ndarray
        C_d [-]; 24/Re below Re = 0.1 and ``inf`` at Re = 0.

    Notes
    -----
    The last row of Table 3.2 is open-ended; Morsi & Alexander fitted it up to
    Re = 5e4, below the drag crisis.

    References
    ----------
    Morsi, S. A., Alexander, A. J., An investigation of particle trajectories
    in two-phase flow systems, J. Fluid Mech. 55 (1972) 193–208.
    """
    Re = np.asarray(Re, dtype=float)
    row = np.searchsorted(_MA_RE_LOWER, Re, side="right")
    with np.errstate(divide="ignore", invalid="ignore"):
        Cd = _MA_A1[row] + _MA_A2[row] / Re + _MA_A3[row] / Re**2
    return np.where(Re > 0.0, Cd, np.inf)


@njit(cache=True)
def drag_coefficient_morsi_alexander_nb(Re):
    """Numba scalar version of `drag_coefficient_morsi_alexander`."""
    if Re <= 0.0:
        return np.inf
    row = 0
    while row < _MA_RE_LOWER.size and Re >= _MA_RE_LOWER[row]:
        row += 1
    return _MA_A1[row] + _MA_A2[row] / Re + _MA_A3[row] / (Re * Re)


def relaxation_time_s(rho_p_kg_m3, d_p_m, mu_f_Pa_s, Re, Cd):
    """Particle relaxation time under drag (thesis Eq. 44).

    tau_r = rho_p d_p^2 / (18 mu_f) * 24 / (C_d Re): the Stokes time scaled by
    the ratio of Stokes drag to actual drag, so that the drag acceleration is
    (u_f - u_p) / tau_r. (The printed Eq. 44 repeats C_d Re in the first
    denominator, a typesetting slip: with it tau_r would not reduce to the
    Stokes time as C_d Re -> 24.)

    Parameters
    ----------
    rho_p_kg_m3 : array_like
        Particle density [kg/m^3].
    d_p_m : array_like
        Particle diameter [m].
    mu_f_Pa_s : array_like
        Fluid dynamic viscosity [Pa s].
    Re : array_like
        Particle Reynolds number [-], >= 0.
    Cd : array_like
        Drag coefficient at `Re` [-] (e.g. `drag_coefficient_morsi_alexander`).

    Returns
    -------
    ndarray
        tau_r [s]. At Re = 0 the Stokes limit C_d Re = 24 is used, giving
        rho_p d_p^2 / (18 mu_f).
    """
    rho_p, d_p, mu_f, Re, Cd = _floats(rho_p_kg_m3, d_p_m, mu_f_Pa_s, Re, Cd)
    with np.errstate(invalid="ignore"):
        cd_re = np.where(Re > 0.0, Cd * Re, 24.0)
    return rho_p * d_p**2 / (18.0 * mu_f) * 24.0 / cd_re


@njit(cache=True)
def relaxation_time_s_nb(rho_p_kg_m3, d_p_m, mu_f_Pa_s, Re, Cd):
    """Numba scalar version of `relaxation_time_s`."""
    cd_re = Cd * Re if Re > 0.0 else 24.0
    return rho_p_kg_m3 * d_p_m * d_p_m / (18.0 * mu_f_Pa_s) * 24.0 / cd_re


# ---------------------------------------------------------------------------
# Pairwise interphase momentum exchange (Gidaspow = Wen–Yu / Ergun)
# ---------------------------------------------------------------------------

GIDASPOW_SWITCH_ALPHA_Q = 0.8
"""Fraction of the lighter phase q above which Gidaspow uses Wen–Yu (thesis Eq. 48–50)."""


def _wen_yu_K(alpha_p, alpha_q, rho_q, mu_q, d_p, slip):
    # 3/4 C_d alpha_p alpha_q rho_q |v| / d_p alpha_q^-2.65 with C_d of Eq. 49;
    # C_d |v| is finite at zero slip, so K is written without 1/Re.
    Re = rho_q * d_p * np.abs(slip) / mu_q
    return 18.0 * mu_q * alpha_p * alpha_q**-2.65 / d_p**2 * (1.0 + 0.15 * (alpha_q * Re) ** 0.687)


def _ergun_K(alpha_p, alpha_q, rho_q, mu_q, d_p, slip):
    return 150.0 * alpha_p**2 * mu_q / (alpha_q * d_p**2) + 1.75 * alpha_p * rho_q * np.abs(slip) / d_p


def _blend_weight(alpha_q):
    # MFiX GIDASPOW_BLEND switch: 0 in the dense (Ergun) limit, 1 in the dilute (Wen–Yu) one
    return np.arctan(150.0 * 1.75 * (alpha_q - GIDASPOW_SWITCH_ALPHA_Q)) / np.pi + 0.5


wen_yu_K_nb = njit(cache=True)(_wen_yu_K)
ergun_K_nb = njit(cache=True)(_ergun_K)
_blend_weight_nb = njit(cache=True)(_blend_weight)


def _require_in(name, value, lo, hi, *, lo_open=False):
    v = np.asarray(value, dtype=float)
    ok = ((v > lo) if lo_open else (v >= lo)) & (v <= hi)
    if not np.all(ok):
        bad = np.extract(~ok, v)
        bracket = "(" if lo_open else "["
        raise ModelRangeError(f"{name} = {bad[0]:g} is outside {bracket}{lo:g}, {hi:g}] "
                              f"({bad.size} value(s) out of range)")
    return v


def _pair_args(alpha_p, alpha_q, rho_q, mu_q, d_p, slip):
    return (_require_in("alpha_p", alpha_p, 0.0, 1.0),
            _require_in("alpha_q", alpha_q, 0.0, 1.0, lo_open=True),
            *_floats(rho_q, mu_q, d_p, slip))


_PAIR_PARAMETERS = """
    Parameters
    ----------
    alpha_p : array_like
        Volume fraction of the denser phase p [-], in [0, 1].
    alpha_q : array_like
        Volume fraction of the lighter phase q [-], in (0, 1].
    rho_q_kg_m3 : array_like
        Density of phase q [kg/m^3].
    mu_q_Pa_s : array_like
        Dynamic viscosity of phase q [Pa s].
    d_p_m : array_like
        Diameter of the particles or droplets of phase p [m].
    slip_m_s : array_like
        Slip speed |v_q - v_p| [m/s]; its magnitude is used.

    Returns
    -------
    ndarray
        Momentum exchange coefficient K_pq [kg/(m^3 s)]; the drag on q per unit
        volume is K_pq (v_p - v_q) (thesis Eq. 47).
"""


def wen_yu_drag_coefficient(alpha_q, Re_p):
    """Wen–Yu drag coefficient, C_d = 24/(alpha_q Re) [1 + 0.15 (alpha_q Re)^0.687] (thesis Eq. 49).

    Parameters
    ----------
    alpha_q : array_like
        Volume fraction of the lighter phase q [-].
    Re_p : array_like
        Reynolds number rho_q d_p |v_q - v_p| / mu_q [-], > 0.

    Returns
    -------
    ndarray
        C_d [-].

    Notes
    -----
    As in the thesis, no cap is applied; MFiX and others hold C_d = 0.44 for
    alpha_q Re > 1000, where this form has fallen to 0.438 and keeps falling.
    """
    aRe = np.asarray(alpha_q, float) * np.asarray(Re_p, float)
    return 24.0 / aRe * (1.0 + 0.15 * aRe**0.687)


def wen_yu_K(alpha_p, alpha_q, rho_q_kg_m3, mu_q_Pa_s, d_p_m, slip_m_s):
    """Wen–Yu momentum exchange coefficient, the dilute branch of Gidaspow (thesis Eq. 48–49).

    K = 3/4 C_d alpha_p alpha_q rho_q |v_q - v_p| / d_p alpha_q^-2.65, C_d from
    `wen_yu_drag_coefficient`; evaluated as
    18 mu_q alpha_p alpha_q^-2.65 / d_p^2 [1 + 0.15 (alpha_q Re)^0.687],
    which is the same and finite at zero slip.
    {params}
    References
    ----------
    Wen, C. Y., Yu, Y. H., Mechanics of fluidization, Chem. Eng. Prog. Symp.
    Ser. 62 (1966) 100–111.
    """
    return _wen_yu_K(*_pair_args(alpha_p, alpha_q, rho_q_kg_m3, mu_q_Pa_s, d_p_m, slip_m_s))


def ergun_K(alpha_p, alpha_q, rho_q_kg_m3, mu_q_Pa_s, d_p_m, slip_m_s):
    """Ergun momentum exchange coefficient, the dense branch of Gidaspow (thesis Eq. 50).

    K = 150 alpha_p^2 mu_q / (alpha_q d_p^2) + 1.75 alpha_p rho_q |v_q - v_p| / d_p.
    For a fixed two-phase bed it reproduces `ergun_pressure_gradient_Pa_m`
    exactly: -dp/dx = K U / eps^2 with alpha_q = eps, alpha_p = 1 - eps and
    slip U / eps.
    {params}
    References
    ----------
    Ergun, S., Fluid flow through packed columns, Chem. Eng. Prog. 48 (1952) 89–94.
    Gidaspow, D., Multiphase Flow and Fluidization, Academic Press, 1994.
    """
    return _ergun_K(*_pair_args(alpha_p, alpha_q, rho_q_kg_m3, mu_q_Pa_s, d_p_m, slip_m_s))


def gidaspow_K(alpha_p, alpha_q, rho_q_kg_m3, mu_q_Pa_s, d_p_m, slip_m_s):
    """Gidaspow momentum exchange coefficient as in the thesis (Eq. 47–50).

    Wen–Yu for alpha_q > 0.8, Ergun for alpha_q <= 0.8. The switch is
    discontinuous in alpha_q; `gidaspow_blend_K` is a smooth option.
    {params}
    References
    ----------
    Gidaspow, D., Multiphase Flow and Fluidization, Academic Press, 1994.
    """
    args = _pair_args(alpha_p, alpha_q, rho_q_kg_m3, mu_q_Pa_s, d_p_m, slip_m_s)
    return np.where(args[1] > GIDASPOW_SWITCH_ALPHA_Q, _wen_yu_K(*args), _ergun_K(*args))


def gidaspow_blend_K(alpha_p, alpha_q, rho_q_kg_m3, mu_q_Pa_s, d_p_m, slip_m_s):
    """Gidaspow with a smooth switch (an option; not the thesis method).

    K = (1 - phi) K_Ergun + phi K_WenYu, phi = arctan(262.5 (alpha_q - 0.8))/pi + 1/2,
    as MFiX's GIDASPOW_BLEND; phi = 1/2 at alpha_q = 0.8 and within 2 % of 0
    or 1 beyond |alpha_q - 0.8| = 0.065.
    {params}
    References
    ----------
    Lathouwers, D., Bellan, J., Modeling of biomass pyrolysis for hydrogen
    production: the fluidized bed reactor, Proc. 2000 U.S. DOE Hydrogen
    Program Review, NREL/CP-570-28890 (2000); MFiX drag_gs (GIDASPOW_BLEND).
    """
    args = _pair_args(alpha_p, alpha_q, rho_q_kg_m3, mu_q_Pa_s, d_p_m, slip_m_s)
    phi = _blend_weight(args[1])
    return (1.0 - phi) * _ergun_K(*args) + phi * _wen_yu_K(*args)


for _f in (wen_yu_K, ergun_K, gidaspow_K, gidaspow_blend_K):
    _f.__doc__ = _f.__doc__.format(params=_PAIR_PARAMETERS)


@njit(cache=True)
def gidaspow_K_nb(alpha_p, alpha_q, rho_q_kg_m3, mu_q_Pa_s, d_p_m, slip_m_s):
    """Numba scalar version of `gidaspow_K` (no range checks)."""
    if alpha_q > GIDASPOW_SWITCH_ALPHA_Q:
        return wen_yu_K_nb(alpha_p, alpha_q, rho_q_kg_m3, mu_q_Pa_s, d_p_m, slip_m_s)
    return ergun_K_nb(alpha_p, alpha_q, rho_q_kg_m3, mu_q_Pa_s, d_p_m, slip_m_s)


@njit(cache=True)
def gidaspow_blend_K_nb(alpha_p, alpha_q, rho_q_kg_m3, mu_q_Pa_s, d_p_m, slip_m_s):
    """Numba scalar version of `gidaspow_blend_K` (no range checks)."""
    phi = _blend_weight_nb(alpha_q)
    return ((1.0 - phi) * ergun_K_nb(alpha_p, alpha_q, rho_q_kg_m3, mu_q_Pa_s, d_p_m, slip_m_s)
            + phi * wen_yu_K_nb(alpha_p, alpha_q, rho_q_kg_m3, mu_q_Pa_s, d_p_m, slip_m_s))


DRAG_PAIR = {
    "gidaspow": gidaspow_K,
    "gidaspow_blend": gidaspow_blend_K,
    "wen_yu": wen_yu_K,
    "ergun": ergun_K,
}
"""Pairwise drag laws by name; each is ``K(alpha_p, alpha_q, rho_q, mu_q, d_p, slip)``."""

DRAG_PAIR_ID = {name: i for i, name in enumerate(DRAG_PAIR)}
"""Integer id of each pairwise drag law, for `drag_pair_K_nb`."""

_GIDASPOW, _GIDASPOW_BLEND, _WEN_YU, _ERGUN = range(4)


@njit(cache=True)
def drag_pair_K_nb(model_id, alpha_p, alpha_q, rho_q_kg_m3, mu_q_Pa_s, d_p_m, slip_m_s):
    """Pairwise momentum exchange coefficient by law id (`DRAG_PAIR_ID`), for numba kernels."""
    if model_id == _GIDASPOW:
        return gidaspow_K_nb(alpha_p, alpha_q, rho_q_kg_m3, mu_q_Pa_s, d_p_m, slip_m_s)
    if model_id == _GIDASPOW_BLEND:
        return gidaspow_blend_K_nb(alpha_p, alpha_q, rho_q_kg_m3, mu_q_Pa_s, d_p_m, slip_m_s)
    if model_id == _WEN_YU:
        return wen_yu_K_nb(alpha_p, alpha_q, rho_q_kg_m3, mu_q_Pa_s, d_p_m, slip_m_s)
    if model_id == _ERGUN:
        return ergun_K_nb(alpha_p, alpha_q, rho_q_kg_m3, mu_q_Pa_s, d_p_m, slip_m_s)
    raise ConfigError("drag_pair_K_nb: unknown model id; valid ids are the values of DRAG_PAIR_ID")


def denser_first(rho_a_kg_m3, rho_b_kg_m3):
    """Which phase of a pair plays p in the pairwise drag laws.

    The thesis (§3.4.2) applies Gidaspow to each pair (gas–liquid, gas–solid,
    liquid–solid) with the denser phase as p (its fraction, particle or
    droplet diameter) and the lighter as q (its fraction, density, viscosity
    and the Reynolds number). Equal densities count as "a is p".

    Parameters
    ----------
    rho_a_kg_m3, rho_b_kg_m3 : array_like
        Densities of the two phases [kg/m^3].

    Returns
    -------
    ndarray of bool
        True where phase a plays p.
    """
    return np.asarray(rho_a_kg_m3, float) >= np.asarray(rho_b_kg_m3, float)


# ---------------------------------------------------------------------------
# Liquid droplets and gas–liquid heat (thesis §3.5)
# ---------------------------------------------------------------------------


def droplet_diameter_m(alpha_l, V_cell_m3, d_min_m):
    """Diameter of the one droplet that holds a cell's liquid (thesis Eq. 51), with a floor.

    d_l = max((6 alpha_l V_cell / pi)^(1/3), d_min).

    Parameters
    ----------
    alpha_l : array_like
        Liquid volume fraction of the cell [-], in [0, 1].
    V_cell_m3 : array_like
        Cell volume [m^3].
    d_min_m : array_like
        Smallest droplet diameter allowed [m], > 0 (keeps A_i finite as
        alpha_l -> 0).

    Returns
    -------
    ndarray
        d_l [m].
    """
    alpha_l = _require_in("alpha_l", alpha_l, 0.0, 1.0)
    V_cell, d_min = _floats(V_cell_m3, d_min_m)
    return np.maximum(np.cbrt(6.0 * alpha_l * V_cell / np.pi), d_min)


#: Smallest droplet diameter [m]: the thesis's UDF floor (appendix A, droplet diameter: MAX(0.001, ...)).
DROPLET_DIAMETER_MIN_M = 1e-3


@njit(cache=True)
def droplet_diameter_nb(alpha_l, V_cell_m3, d_min_m):
    """Scalar twin of :func:`droplet_diameter_m` for kernels (Eq. 51, with the floor) [m]."""
    return max((6.0 * max(alpha_l, 0.0) * V_cell_m3 / math.pi) ** (1.0 / 3.0), d_min_m)


def interfacial_area_density_1_m(alpha_l, d_l_m):
    """Gas–liquid interfacial area per unit mixture volume, A_i = 6 alpha_l / d_l (thesis Eq. 53).

    Parameters
    ----------
    alpha_l : array_like
        Liquid volume fraction [-], in [0, 1].
    d_l_m : array_like
        Droplet diameter [m] (`droplet_diameter_m`).

    Returns
    -------
    ndarray
        A_i [1/m].
    """
    alpha_l = _require_in("alpha_l", alpha_l, 0.0, 1.0)
    return 6.0 * alpha_l / np.asarray(d_l_m, float)


def gas_liquid_heat_W_m3(h_W_m2K, A_i_1_m, T_l_K, T_g_K):
    """Volumetric heat from liquid to gas, Q_lg = h A_i (T_l - T_g) = -Q_gl (thesis Eq. 52).

    Parameters
    ----------
    h_W_m2K : array_like
        Gas–liquid heat-transfer coefficient [W/(m^2 K)]: in the thesis
        Ranz–Marshall with the droplet diameter and the gas properties.
    A_i_1_m : array_like
        Interfacial area density [1/m] (`interfacial_area_density_1_m`).
    T_l_K, T_g_K : array_like
        Liquid and gas temperatures [K].

    Returns
    -------
    ndarray
        Q_lg [W/m^3]: positive when heat flows from the liquid to the gas.
    """
    h, A_i, T_l, T_g = _floats(h_W_m2K, A_i_1_m, T_l_K, T_g_K)
    return h * A_i * (T_l - T_g)


# ---------------------------------------------------------------------------
# Packed-bed pressure drop
# ---------------------------------------------------------------------------


def ergun_pressure_gradient_Pa_m(U_superficial_m_s, eps, d_p_m, rho_kg_m3, mu_Pa_s):
    """Ergun pressure gradient through a fixed bed.

    -dp/dx = 150 mu (1-eps)^2 U / (eps^3 d^2) + 1.75 rho (1-eps) U |U| / (eps^3 d).

    Parameters
    ----------
    U_superficial_m_s : array_like
        Superficial velocity [m/s]; the sign gives the flow direction.
    eps : array_like
        Bed voidage (fluid volume fraction) [-], in (0, 1].
    d_p_m : array_like
        Particle diameter [m].
    rho_kg_m3 : array_like
        Fluid density [kg/m^3].
    mu_Pa_s : array_like
        Fluid dynamic viscosity [Pa s].

    Returns
    -------
    ndarray
        -dp/dx [Pa/m], positive for flow in +x.

    References
    ----------
    Ergun, S., Fluid flow through packed columns, Chem. Eng. Prog. 48 (1952) 89–94.
    """
    eps = _require_in("eps", eps, 0.0, 1.0, lo_open=True)
    U, d, rho, mu = _floats(U_superficial_m_s, d_p_m, rho_kg_m3, mu_Pa_s)
    solid = 1.0 - eps
    return (150.0 * mu * solid**2 * U / (eps**3 * d**2)
            + 1.75 * rho * solid * U * np.abs(U) / (eps**3 * d))


# ---------------------------------------------------------------------------
# Packed-bed effective conductivity by radiation (Breitbach-Barthels)
# ---------------------------------------------------------------------------

STEFAN_BOLTZMANN_W_M2K4 = 5.670374419e-8  # CODATA 2018


def _breitbach_barthels(T, d, eps, e, k_s):
    rad = 4.0 * STEFAN_BOLTZMANN_W_M2K4 * T**3 * d
    B = 1.25 * ((1.0 - eps) / eps) ** (10.0 / 9.0)
    Lam = k_s / rad
    root = (1.0 - eps) ** 0.5
    opaque = root / (2.0 / e - 1.0) * (B + 1.0) / B / (1.0 + 1.0 / ((2.0 / e - 1.0) * Lam))
    return rad * ((1.0 - root) * eps + opaque)


breitbach_barthels_conductivity_W_mK_nb = njit(cache=True)(_breitbach_barthels)


def breitbach_barthels_conductivity_W_mK(T_K, diameter_m, voidage, emissivity, solid_conductivity_W_mK):
    """Effective conductivity of a packed bed of spheres by thermal radiation (Breitbach and Barthels).

    k_rad = 4 sigma T^3 d [ (1 - sqrt(1 - eps)) eps
            + sqrt(1 - eps) / (2/e - 1) (B + 1)/B / (1 + 1/((2/e - 1) Lambda)) ],

    B = 1.25 ((1 - eps)/eps)^(10/9) (Zehner-Schluender shape factor of
    spheres), Lambda = k_s / (4 sigma T^3 d). The first term is radiation
    through the voids, the second radiation between particle surfaces in
    series with conduction through the particles; for poorly conducting
    particles (Lambda << 1) the second tends to sqrt(1-eps) (B+1)/B k_s, so
    the particle conductivity, not the emissivity, limits it. The scalar numba
    twin is ``breitbach_barthels_conductivity_W_mK_nb`` (same arguments).

    Parameters
    ----------
    T_K : array_like
        Bed temperature [K], > 0.
    diameter_m : array_like
        Particle diameter [m], > 0.
    voidage : array_like
        Bed voidage [-], in (0, 1).
    emissivity : array_like
        Particle surface emissivity [-], in (0, 1].
    solid_conductivity_W_mK : array_like
        Conductivity of the particle material [W/(m K)], > 0.

    Returns
    -------
    ndarray
        Radiative (with in-particle conduction) effective conductivity [W/(m K)].
        Gas conduction and contact conduction are not included: add the
        Zehner-Schluender stagnant term where they matter (low temperature).

    Notes
    -----
    Validity: derived and tested for beds of monosized spheres (pebble beds of
    the HTR, 6 cm spheres, eps ~ 0.4, up to about 2000 K); adopted in the
    Zehner-Bauer-Schluender model of the VDI Heat Atlas. Radiation must be
    optically thick on the bed scale (bed size >> d).

    References
    ----------
    Breitbach, G., Barthels, H., The radiant heat transfer in the HTR core
    after failure of the afterheat removal systems, Nucl. Technol. 49 (1980)
    392-399. Tsotsas, E., Thermal conductivity of packed beds, VDI Heat Atlas,
    2nd ed., Springer 2010, section D6.3.
    """
    T = _require_in("T_K", T_K, 0.0, np.inf, lo_open=True)
    d = _require_in("diameter_m", diameter_m, 0.0, np.inf, lo_open=True)
    eps = _require_in("voidage", voidage, 0.0, 1.0 - 1e-12, lo_open=True)
    e = _require_in("emissivity", emissivity, 0.0, 1.0, lo_open=True)
    k_s = _require_in("solid_conductivity_W_mK", solid_conductivity_W_mK, 0.0, np.inf, lo_open=True)
    return _breitbach_barthels(T, d, eps, e, k_s)
