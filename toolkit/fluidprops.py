"""Temperature-dependent properties of water and air from CoolProp, and tables of them.

:func:`coolprop_state` gives a :class:`FluidState` (density, c_p, conductivity, viscosity at one
temperature) from CoolProp's ``AbstractState`` (HEOS); inner loops use a :class:`PropertyTable`
interpolated by :meth:`PropertyTable.eval` or :func:`interp_uniform_nb`. Water: liquid only, 273.16
K to boiling; air: gas only, dew point to 2000 K. Enthalpy is h(T) - h(298.15 K). The models and their
sources: ``docs/notes/fluidprops.md``. The states are shared per process and are not thread-safe.
"""

from dataclasses import dataclass
from functools import lru_cache

import CoolProp.CoolProp as CP
import numpy as np
from numba import njit

from cdmelt.toolkit.errors import ConfigError, ModelRangeError

T_REF_K = 298.15
"""Reference temperature of the enthalpies [K] (thesis Eq. 4 and 13)."""

FLUIDS = ("Water", "Air")
BELOW_RANGE_POLICIES = ("error", "clamp")

_GRID_END_TOLERANCE = 1e-9
"""Grid ends accept temperatures this fraction of a spacing beyond them (round-off of the grid)."""


@dataclass(frozen=True)
class FluidState:
    """A constant property set of one fluid at one temperature.

    Attributes
    ----------
    density_kg_m3 : float
        Density [kg/m^3].
    cp_J_kgK : float
        Specific heat capacity at constant pressure [J/(kg K)].
    conductivity_W_mK : float
        Thermal conductivity [W/(m K)].
    viscosity_Pa_s : float
        Dynamic viscosity [Pa s].
    T_K : float
        Temperature at which the set was evaluated [K].
    """

    density_kg_m3: float
    cp_J_kgK: float
    conductivity_W_mK: float
    viscosity_Pa_s: float
    T_K: float


def _check_fluid(fluid):
    if fluid not in FLUIDS:
        raise ConfigError(f"fluid = {fluid!r} is not offered; choose one of {FLUIDS}")


@lru_cache(maxsize=None)
def _abstract_state(fluid):
    return CP.AbstractState("HEOS", fluid)


@lru_cache(maxsize=256)
def coolprop_valid_range_K(fluid, p_Pa=101325.0):
    """Temperature range in which :func:`coolprop_state` accepts a temperature.

    Parameters
    ----------
    fluid : {"Water", "Air"}
        Water is offered as liquid only, air as gas only.
    p_Pa : float
        Pressure [Pa]. Water needs its triple-point pressure (611.655 Pa) <
        p < its critical pressure (22.064 MPa); air needs 0 < p <= 2000 MPa.

    Returns
    -------
    (T_min_K, T_max_K) : tuple of float
        Water: triple point 273.16 K to the boiling point at ``p_Pa``
        (373.124 K at 1 atm). Air: dew point at ``p_Pa`` (81.72 K at 1 atm;
        the EOS minimum 59.75 K above the critical pressure) to 2000 K.

    Raises
    ------
    ConfigError
        Unknown fluid.
    ModelRangeError
        A pressure at which the offered phase does not exist.
    """
    _check_fluid(fluid)
    p_Pa = float(p_Pa)
    state = _abstract_state(fluid)
    state.unspecify_phase()
    p_crit_Pa = state.p_critical()
    if fluid == "Water":
        p_triple_Pa = state.trivial_keyed_output(CP.iP_triple)
        if not p_triple_Pa < p_Pa < p_crit_Pa:
            raise ModelRangeError(
                f"liquid water needs pressure between the triple point and the critical "
                f"point: p = {p_Pa} Pa, allowed ({p_triple_Pa:.6g}, {p_crit_Pa:.6g}) Pa"
            )
        state.update(CP.PQ_INPUTS, p_Pa, 0.0)
        return state.Ttriple(), state.T()
    if not 0.0 < p_Pa <= state.pmax():
        raise ModelRangeError(f"air pressure p = {p_Pa} Pa, allowed (0, {state.pmax():.6g}] Pa")
    if p_Pa < p_crit_Pa:
        state.update(CP.PQ_INPUTS, p_Pa, 1.0)
        return state.T(), state.Tmax()
    return state.Tmin(), state.Tmax()


def _updated_state(fluid, T_K, p_Pa, below_range):
    """The shared AbstractState of ``fluid`` updated to (T, p), range-checked; and the T used."""
    if below_range not in BELOW_RANGE_POLICIES:
        raise ConfigError(f"below_range = {below_range!r}, choose one of {BELOW_RANGE_POLICIES}")
    T_min_K, T_max_K = coolprop_valid_range_K(fluid, p_Pa)
    T_K = float(T_K)
    if T_K < T_min_K and below_range == "clamp":
        T_K = T_min_K
    if not T_min_K <= T_K <= T_max_K:
        phase = "liquid" if fluid == "Water" else "gas"
        hint = ' (below_range="clamp" evaluates at the lower end)' if T_K < T_min_K else ""
        raise ModelRangeError(
            f"{fluid} ({phase}) temperature T = {T_K} K at p = {p_Pa} Pa is outside the "
            f"valid range [{T_min_K:.6g}, {T_max_K:.6g}] K{hint}"
        )
    state = _abstract_state(fluid)
    # Imposing the phase makes the range ends themselves valid (saturated liquid water at the
    # boiling point, saturated air vapour at the dew point) and skips CoolProp's phase search.
    if fluid == "Water":
        state.specify_phase(CP.iphase_liquid)
    elif float(p_Pa) < state.p_critical():
        state.specify_phase(CP.iphase_gas)
    else:
        state.unspecify_phase()
    state.update(CP.PT_INPUTS, float(p_Pa), T_K)
    return state, T_K


def coolprop_state(fluid, T_K, p_Pa=101325.0, below_range="error"):
    """Properties of liquid water or of air at one temperature, from CoolProp.

    Parameters
    ----------
    fluid : {"Water", "Air"}
        Water as liquid, air as gas (pseudo-pure).
    T_K : float
        Temperature [K]; valid range from :func:`coolprop_valid_range_K`
        (water at 1 atm: 273.16-373.124 K; air at 1 atm: 81.72-2000 K).
    p_Pa : float
        Pressure [Pa], default 1 atm.
    below_range : {"error", "clamp"}
        What to do with a temperature below the valid range: raise, or
        evaluate at the lower end point, so that the returned properties are
        those of the end point (``T_K`` of the result is the end point, e.g.
        273.16 K for water at 273.15 K next to melting ice). A temperature
        above the range always raises: there the fluid boils (water) or the
        equation of state ends (air).

    Returns
    -------
    FluidState

    Raises
    ------
    ModelRangeError
        Temperature outside the valid range (below it only with
        ``below_range="error"``), naming fluid, T, p and the range.
    ConfigError
        Unknown fluid or policy.

    References
    ----------
    The equations of state and transport models listed in docs/notes/fluidprops.md.
    """
    state, T_used_K = _updated_state(fluid, T_K, p_Pa, below_range)
    return FluidState(
        density_kg_m3=state.rhomass(),
        cp_J_kgK=state.cpmass(),
        conductivity_W_mK=state.conductivity(),
        viscosity_Pa_s=state.viscosity(),
        T_K=T_used_K,
    )


def interp_uniform(T0_K, dT_K, values, T_K):
    """Linear interpolation in a table on the uniform grid ``T0_K + i dT_K`` (vectorised).

    Parameters
    ----------
    T0_K : float
        First grid temperature [K].
    dT_K : float
        Grid spacing [K], > 0.
    values : ndarray, shape (n,)
        Tabulated values at the n >= 2 grid points.
    T_K : float or ndarray
        Temperatures [K] in [T0_K, T0_K + (n - 1) dT_K].

    Returns
    -------
    ndarray
        Interpolated values, shape of ``T_K``.

    Raises
    ------
    ModelRangeError
        A temperature outside the grid (NaN included).
    """
    T_K = np.asarray(T_K, dtype=float)
    n = values.shape[0]
    T_max_K = T0_K + (n - 1) * dT_K
    tol_K = _GRID_END_TOLERANCE * dT_K
    outside = ~((T_K >= T0_K - tol_K) & (T_K <= T_max_K + tol_K))
    if np.any(outside):
        raise ModelRangeError(
            f"table temperature T = {T_K[outside].ravel()[0]} K is outside the tabulated "
            f"range [{T0_K:.6g}, {T_max_K:.6g}] K"
        )
    x = (T_K - T0_K) / dT_K
    i = np.clip(x.astype(np.int64), 0, n - 2)
    frac = x - i
    return values[i] * (1.0 - frac) + values[i + 1] * frac


@njit(cache=True)
def interp_uniform_nb(T0, dT, values, T):
    """Scalar numba twin of :func:`interp_uniform` on plain floats and a 1-D array.

    Parameters
    ----------
    T0 : float
        First grid temperature [K].
    dT : float
        Grid spacing [K].
    values : ndarray of float64, shape (n,)
        Tabulated values, n >= 2 (a row of :attr:`PropertyTable.values`).
    T : float
        Temperature [K] inside the grid.

    Returns
    -------
    float

    Raises
    ------
    ModelRangeError
        Outside the grid; the arguments carry T and the range (numba cannot
        format the message).
    """
    n = values.shape[0]
    T_max = T0 + (n - 1) * dT
    tol = _GRID_END_TOLERANCE * dT
    if not (T >= T0 - tol and T <= T_max + tol):
        raise ModelRangeError(
            "table temperature outside the tabulated range: T, T_min, T_max [K] =", T, T0, T_max
        )
    x = (T - T0) / dT
    i = min(max(int(x), 0), n - 2)
    frac = x - i
    return values[i] * (1.0 - frac) + values[i + 1] * frac


class PropertyTable:
    """Density, c_p, k, mu and enthalpy of one fluid tabulated on a uniform T grid.

    Build one with :meth:`from_coolprop` (water, air) or :meth:`from_sampler`
    (any property source, e.g. ``toolkit.gasmix.gas_property_table``).
    Linear interpolation between grid points; its relative error is about
    ``dT^2 f''/(8 f)``, below 1e-4 for liquid water with dT = 0.25 K.

    Attributes
    ----------
    QUANTITIES : tuple of str
        Row names of :attr:`values`, in order.
    T0_K, dT_K : float
        First grid temperature and spacing [K].
    T_max_K : float
        Last grid temperature [K].
    values : ndarray, shape (5, n)
        Rows density [kg/m^3], c_p [J/(kg K)], k [W/(m K)], mu [Pa s] and
        enthalpy ``h(T) - h(T_REF_K)`` [J/kg]; C-contiguous float64, ready to
        pass (one row at a time) to :func:`interp_uniform_nb`.
    label : str
        What was tabulated (fluid, pressure).
    """

    QUANTITIES = ("density_kg_m3", "cp_J_kgK", "conductivity_W_mK", "viscosity_Pa_s", "enthalpy_J_kg")

    def __init__(self, T0_K, dT_K, values, label):
        values = np.ascontiguousarray(values, dtype=float)
        if values.ndim != 2 or values.shape[0] != len(self.QUANTITIES) or values.shape[1] < 2:
            raise ConfigError(f"table values need shape (5, n >= 2), got {values.shape}")
        if not dT_K > 0.0:
            raise ConfigError(f"table spacing dT_K = {dT_K}, must be > 0")
        self.T0_K = float(T0_K)
        self.dT_K = float(dT_K)
        self.T_max_K = self.T0_K + (values.shape[1] - 1) * self.dT_K
        self.values = values
        self.label = label

    @classmethod
    def from_sampler(cls, sample, T_min_K, T_max_K, n_points, label):
        """Tabulate a property source on ``n_points`` uniform temperatures.

        Parameters
        ----------
        sample : callable
            ``sample(T_K) -> (rho, cp, k, mu, h)`` in the units of
            :attr:`values`, h absolute (any fixed reference) [J/kg]; it must
            accept ``T_REF_K`` too, which fixes the enthalpy zero.
        T_min_K, T_max_K : float
            Table range [K], T_min_K < T_max_K.
        n_points : int
            Number of grid points, >= 2.
        label : str
            Description kept in :attr:`label`.
        """
        if not T_min_K < T_max_K:
            raise ConfigError(f"table range T_min_K = {T_min_K} K must be below T_max_K = {T_max_K} K")
        if n_points < 2:
            raise ConfigError(f"n_points = {n_points}, must be >= 2")
        T_grid_K = np.linspace(T_min_K, T_max_K, int(n_points))
        table = np.array([sample(T) for T in T_grid_K], dtype=float).T
        table[4] -= sample(T_REF_K)[4]
        return cls(T_min_K, (T_max_K - T_min_K) / (n_points - 1), table, label)

    @classmethod
    def from_coolprop(cls, fluid, T_min_K, T_max_K, p_Pa=101325.0, n_points=1001, below_range="error"):
        """Tabulate :func:`coolprop_state` and the enthalpy of water or air.

        Parameters
        ----------
        fluid : {"Water", "Air"}
        T_min_K, T_max_K : float
            Table range [K]; must lie in :func:`coolprop_valid_range_K`, except
            that with ``below_range="clamp"`` grid points below it carry the
            end-point values (as in :func:`coolprop_state`).
        p_Pa : float
            Pressure [Pa].
        n_points : int
            Grid points (default 1001).
        below_range : {"error", "clamp"}

        Raises
        ------
        ModelRangeError
            Range outside the fluid's valid range, or ``T_REF_K`` (the
            enthalpy zero) not in the offered phase at ``p_Pa``.
        """

        def sample(T_K):
            state, _ = _updated_state(fluid, T_K, p_Pa, below_range)
            return state.rhomass(), state.cpmass(), state.conductivity(), state.viscosity(), state.hmass()

        return cls.from_sampler(sample, T_min_K, T_max_K, n_points, f"CoolProp {fluid} at {p_Pa} Pa")

    def eval(self, T_K):
        """Interpolated properties at temperatures ``T_K`` [K] (array or float).

        Returns
        -------
        dict
            ``QUANTITIES`` name -> ndarray with the shape of ``T_K``.

        Raises
        ------
        ModelRangeError
            A temperature outside [T0_K, T_max_K].
        """
        return {
            name: interp_uniform(self.T0_K, self.dT_K, row, T_K)
            for name, row in zip(self.QUANTITIES, self.values)
        }

    def row(self, name):
        """The tabulated values of quantity ``name`` (a 1-D view, for numba kernels)."""
        if name not in self.QUANTITIES:
            raise ConfigError(f"table quantity {name!r} unknown; choose one of {self.QUANTITIES}")
        return self.values[self.QUANTITIES.index(name)]

    def state(self, T_K):
        """The interpolated :class:`FluidState` at one temperature ``T_K`` [K]."""
        props = {name: float(v) for name, v in self.eval(float(T_K)).items()}
        del props["enthalpy_J_kg"]
        return FluidState(T_K=float(T_K), **props)
