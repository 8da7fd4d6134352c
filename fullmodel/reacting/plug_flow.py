"""A 1D reacting plug-flow column at constant mass flux, split into upwind transport and cell chemistry.

The column holds ``n_cells`` cells of equal gas mass per unit area
dpsi = M / n (the mass coordinate psi [kg/m2] counts the gas between the
inlet and a point), fed at constant mass flux G [kg/(m2 s)] at constant
pressure. In psi the species and the absolute enthalpy (sensible +
chemical) obey dq/dt + G dq/dpsi = chemistry (enthalpy: 0), so its exact
steady state is Cantera's Lagrangian constant-pressure reactor at residence
time t = psi / G, whatever the density does (a cell's length dpsi / rho
follows the gas's expansion). Transport: first-order upwind or MUSCL
second-order upwind with a minmod limiter shared by all species and h (so
the fractions stay in [0, 1] and sum to 1), each advanced by SSP-RK2 (Heun)
at sub-step Courant number G dt / dpsi <= ``COURANT_MAX``. Chemistry:
:func:`toolkit.gas_kinetics.react_cells`. Splitting: :mod:`.split`.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from cdmelt.fullmodel.reacting.split import SPLITTINGS, split_step
from cdmelt.toolkit.errors import ConfigError, SolverDivergedError
from cdmelt.toolkit.gas_kinetics import ChemistrySettings, react_cells
from cdmelt.toolkit.gas_thermo import (
    N_SPECIES,
    checked_mass_fractions,
    checked_pressure,
    checked_temperature,
    gas_thermo_data,
    mixture_enthalpies_nb,
    temperatures_from_enthalpy_nb,
)

COURANT_MAX = 0.5
"""Largest G dt / dpsi of one transport sub-step (MUSCL-minmod stays bounded up to 2/3 per stage)."""
SCHEMES = ("upwind1", "upwind2")
"""Transport schemes: first-order upwind; second-order upwind (MUSCL, shared minmod limiter)."""


class ColumnSetup(NamedTuple):
    """A plug-flow column (see the module docstring)."""

    n_cells: int
    mass_flux_kg_m2s: float
    """G: gas mass flux through the column [kg/(m2 s)]."""
    column_mass_kg_m2: float
    """M: gas mass per unit area held in the column; its residence time is M / G [s]."""
    p_Pa: float
    Y_in: np.ndarray
    """Inlet mass fractions, shape (8,)."""
    T_in_K: float
    scheme: str = "upwind2"
    chemistry: ChemistrySettings = ChemistrySettings()


class ColumnState(NamedTuple):
    """Cells from inlet to outlet."""

    Y: np.ndarray
    """Mass fractions, shape (n, 8)."""
    h_J_kg: np.ndarray
    """Absolute specific enthalpy, shape (n,)."""
    T_K: np.ndarray
    """Temperature consistent with (h, Y), shape (n,)."""


def checked_setup(setup: ColumnSetup) -> ColumnSetup:
    """The setup with its inlet checked; ConfigError naming the key otherwise."""
    if int(setup.n_cells) < 2:
        raise ConfigError(f"column n_cells = {setup.n_cells}, must be >= 2")
    for key in ("mass_flux_kg_m2s", "column_mass_kg_m2"):
        value = getattr(setup, key)
        if not (np.isfinite(value) and value > 0.0):
            raise ConfigError(f"column {key} = {value}, must be finite and > 0")
    if setup.scheme not in SCHEMES:
        raise ConfigError(f"column scheme = {setup.scheme!r}; choose from {SCHEMES}")
    checked_pressure(setup.p_Pa, "column p_Pa")
    checked_temperature(setup.T_in_K, "column T_in_K")
    Y_in = checked_mass_fractions(setup.Y_in, "column Y_in")
    if Y_in.ndim != 1:
        raise ConfigError(f"column Y_in must be one composition of {N_SPECIES} fractions, got shape {Y_in.shape}")
    return setup._replace(Y_in=Y_in / Y_in.sum(), n_cells=int(setup.n_cells))


def cell_mass_kg_m2(setup: ColumnSetup) -> float:
    """dpsi = M / n."""
    return setup.column_mass_kg_m2 / setup.n_cells


def cell_residence_times_s(setup: ColumnSetup) -> np.ndarray:
    """Residence time at each cell centre, (i + 1/2) dpsi / G [s]."""
    return (np.arange(setup.n_cells) + 0.5) * cell_mass_kg_m2(setup) / setup.mass_flux_kg_m2s


def filled_column(setup: ColumnSetup) -> ColumnState:
    """Every cell holding the inlet gas (the exact solution then is the reactor at age min(t, psi/G))."""
    Y = np.tile(setup.Y_in, (setup.n_cells, 1))
    T = np.full(setup.n_cells, float(setup.T_in_K))
    h = np.empty(setup.n_cells)
    mixture_enthalpies_nb(gas_thermo_data(), T, Y, h)
    return ColumnState(Y, h, T)


def _face_values(q, q_in, scheme):
    """Upwind face values of the columns of q (n, m) at the n outlet faces of the cells; q_in (m,)."""
    if scheme == "upwind1":
        return q
    back = q - np.vstack([q_in, q[:-1]])
    fwd = np.vstack([q[1:] - q[:-1], np.zeros((1, q.shape[1]))])
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = np.where(back != 0.0, fwd / back, 1.0)
    phi = np.clip(ratio, 0.0, 1.0).min(axis=1)
    phi[-1] = 0.0
    return q + 0.5 * phi[:, None] * back


def _advect_rhs(q, q_in, rate, scheme):
    faces = _face_values(q, q_in, scheme)
    inflow = np.vstack([q_in, faces[:-1]])
    return rate * (inflow - faces)


def transport_operator(setup: ColumnSetup):
    """``op(state, dt) -> state``: species and enthalpy advected at constant G by SSP-RK2 over dt."""
    setup = checked_setup(setup)
    thermo = gas_thermo_data()
    h_in = np.empty(1)
    mixture_enthalpies_nb(thermo, np.array([float(setup.T_in_K)]), setup.Y_in[None, :], h_in)
    h_scale = max(abs(h_in[0]), 1e6)
    q_in = np.concatenate([setup.Y_in, h_in / h_scale])
    rate = setup.mass_flux_kg_m2s / cell_mass_kg_m2(setup)

    def transport(state: ColumnState, dt: float) -> ColumnState:
        courant = rate * dt
        if courant > COURANT_MAX * (1.0 + 1e-12):
            raise ConfigError(f"transport sub-step Courant number G dt / dpsi = {courant:.4g}, must be <= "
                              f"{COURANT_MAX} (dt = {dt} s)")
        q = np.hstack([state.Y, state.h_J_kg[:, None] / h_scale])
        q1 = q + dt * _advect_rhs(q, q_in, rate, setup.scheme)
        q2 = 0.5 * (q + q1 + dt * _advect_rhs(q1, q_in, rate, setup.scheme))
        Y = np.ascontiguousarray(q2[:, :N_SPECIES])
        h = np.ascontiguousarray(q2[:, N_SPECIES] * h_scale)
        T = np.empty_like(h)
        bad = temperatures_from_enthalpy_nb(thermo, h, Y, state.T_K, T)
        if bad >= 0:
            raise SolverDivergedError(f"transport: cell {bad} has an enthalpy outside 200-6000 K")
        return ColumnState(Y, h, T)

    return transport


def chemistry_operator(setup: ColumnSetup):
    """``op(state, dt) -> state``: each cell closed, adiabatic, at constant p over dt (h unchanged)."""
    setup = checked_setup(setup)
    last_substep = {"s": None}

    def chemistry(state: ColumnState, dt: float) -> ColumnState:
        res = react_cells(state.Y, state.T_K, setup.p_Pa, dt, setup.chemistry, last_substep["s"])
        last_substep["s"] = res.last_substep_s
        return ColumnState(res.Y, state.h_J_kg, res.T_K)

    return chemistry


def run_column(setup: ColumnSetup, splitting: str, dt_s: float, t_end_s: float, state=None) -> ColumnState:
    """March the column from ``state`` (default :func:`filled_column`) to t_end by ``splitting`` steps of dt.

    t_end / dt must be a whole number (within 1e-9). Returns the state at t_end.
    """
    setup = checked_setup(setup)
    if splitting not in SPLITTINGS:
        raise ConfigError(f"splitting = {splitting!r}; choose from {SPLITTINGS}")
    if not (np.isfinite(dt_s) and dt_s > 0.0 and np.isfinite(t_end_s) and t_end_s > 0.0):
        raise ConfigError(f"column dt_s = {dt_s}, t_end_s = {t_end_s}: both must be finite and > 0")
    n_steps = round(t_end_s / dt_s)
    if abs(n_steps * dt_s - t_end_s) > 1e-9 * t_end_s or n_steps < 1:
        raise ConfigError(f"column t_end_s / dt_s = {t_end_s / dt_s}, must be a whole number >= 1")
    transport, chemistry = transport_operator(setup), chemistry_operator(setup)
    state = filled_column(setup) if state is None else state
    for _ in range(n_steps):
        state = split_step(splitting, state, dt_s, transport, chemistry)
    return state
