"""Fluid phase properties, per-phase fields and the coupling interface.

`Coupling` is what the particle side (DEM + mapping kernel) hands to the fluid
each fluid step: every array is per cell, shape ``grid.shape``. The fluid
solver only reads it.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from cdmelt.toolkit.errors import ConfigError

from ..grid import T_REF_K, Grid
from .gas import IdealGas, composition_vector, uniform_Y
from .viscosity import PHASE_VISCOSITY


@dataclass(frozen=True)
class FluidPhase:
    """Properties of one Eulerian phase: constant rho, cp, k; viscosity constant or a law of T.

    Parameters
    ----------
    name : str
    rho_kg_m3 : float
        Density [kg/m^3] (incompressible).
    mu_Pa_s : float
        Dynamic viscosity [Pa s] of a phase without ``viscosity_law``. With a law, the
        solver uses the law per cell (`viscosity_Pa_s`) and this value is not used by it.
    cp_J_kgK : float
        Specific heat [J/(kg K)]; h = cp (T - T_ref) (thesis Eq. 4).
    k_W_mK : float
        Thermal conductivity [W/(m K)].
    viscosity_law : str, optional
        Name in `viscosity.PHASE_VISCOSITY` ('wax_liquid': thesis Table 5.1).
    ideal_gas : `gas.IdealGas`, optional
        Makes the phase a variable-density ideal gas carrying species mass fractions (primary phase
        only): density p_op M(Y) / (R T) and enthalpy h(T, Y) (formation included) per cell from the
        mixture thermo. ``rho_kg_m3`` is then the reference density by which the solver scales the
        phase's continuity to a volume flow, and ``cp_J_kgK`` is not used by the solver;
        `FluidPhase.gas` fills both from the composition at T_ref.
    """

    name: str
    rho_kg_m3: float
    mu_Pa_s: float
    cp_J_kgK: float
    k_W_mK: float
    viscosity_law: str | None = None
    ideal_gas: IdealGas | None = None

    @classmethod
    def gas(cls, name: str, mu_Pa_s: float, k_W_mK: float, ideal_gas: IdealGas) -> "FluidPhase":
        """An ideal-gas phase with constant mu and k; reference density and c_p of its composition at T_ref."""
        Y = ideal_gas.Y
        T = np.array(T_REF_K)
        return cls(name, float(ideal_gas.density_kg_m3(T, Y)), mu_Pa_s, float(ideal_gas.thermo.cp_J_kgK(T, Y)),
                   k_W_mK, ideal_gas=ideal_gas)

    def __post_init__(self):
        for key in ("rho_kg_m3", "mu_Pa_s", "cp_J_kgK"):
            if not getattr(self, key) > 0:
                raise ConfigError(f"phase {self.name!r}: {key} = {getattr(self, key)}; must be > 0")
        if self.k_W_mK < 0:
            raise ConfigError(f"phase {self.name!r}: k_W_mK = {self.k_W_mK}; must be >= 0")
        if self.ideal_gas is not None and not isinstance(self.ideal_gas, IdealGas):
            raise ConfigError(f"phase {self.name!r}: ideal_gas = {self.ideal_gas!r}; must be a fluids.gas.IdealGas or None")
        if self.viscosity_law is not None and self.viscosity_law not in PHASE_VISCOSITY:
            raise ConfigError(f"phase {self.name!r}: viscosity_law = {self.viscosity_law!r}; allowed: "
                              f"{sorted(PHASE_VISCOSITY)} or None (constant mu_Pa_s)")

    def viscosity_Pa_s(self, T_K):
        """Dynamic viscosity [Pa s] at temperature ``T_K`` [K] (any shape)."""
        T = np.asarray(T_K, float)
        if self.viscosity_law is None:
            return np.full(T.shape, self.mu_Pa_s)
        return PHASE_VISCOSITY[self.viscosity_law](T)

    def enthalpy_J_kg(self, T_K, Y=None):
        """h [J/kg] at T_K: cp (T - T_ref); of an ideal gas h(T, Y), Y its composition unless given."""
        if self.ideal_gas is None:
            return self.cp_J_kgK * (np.asarray(T_K, float) - T_REF_K)
        T = np.asarray(T_K, float)
        Y = uniform_Y(self.ideal_gas.Y, T.shape) if Y is None else Y
        return self.ideal_gas.thermo.enthalpy_J_kg(T, Y)

    def temperature_K(self, h_J_kg):
        """T [K] of enthalpy h (of an ideal gas: at its composition; the solver keeps T per cell instead)."""
        if self.ideal_gas is None:
            return T_REF_K + np.asarray(h_J_kg, float) / self.cp_J_kgK
        h = np.asarray(h_J_kg, float)
        return self.ideal_gas.thermo.temperature_K(h, uniform_Y(self.ideal_gas.Y, h.shape), np.full(h.shape, 1000.0))


def _copy(a):
    return None if a is None else a.copy()


@dataclass
class PhaseFields:
    """Fields of one phase: volume fraction and enthalpy per cell, velocity and mass flux per face.

    An ideal-gas phase also has, per cell, its mass fractions ``Y`` (shape (n_species,) + grid shape, in
    `toolkit.gasmix.SPECIES` order), its density ``rho_kg_m3`` and its temperature ``T_K`` (from h and Y);
    a phase of constant density has None there.
    """

    alpha: np.ndarray
    h_J_kg: np.ndarray
    vel_m_s: list[np.ndarray]
    mass_flux_kg_s: list[np.ndarray]
    Y: np.ndarray | None = None
    rho_kg_m3: np.ndarray | None = None
    T_K: np.ndarray | None = None

    @classmethod
    def uniform(cls, grid: Grid, phase: FluidPhase, alpha, T_K: float, Y: np.ndarray | None = None) -> "PhaseFields":
        """Uniform fields at rest; ``Y`` (an ideal gas only): mass fractions in SPECIES order (default its
        composition)."""
        alpha = np.broadcast_to(np.asarray(alpha, float), grid.shape).copy()
        faces = {"vel_m_s": [np.zeros(grid.face_shape(a)) for a in range(3)],
                 "mass_flux_kg_s": [np.zeros(grid.face_shape(a)) for a in range(3)]}
        gas = phase.ideal_gas
        if gas is None:
            if Y is not None:
                raise ConfigError(f"phase {phase.name!r} has constant density and carries no mass fractions")
            return cls(alpha=alpha, h_J_kg=np.full(grid.shape, float(phase.enthalpy_J_kg(T_K))), **faces)
        Yc = gas.Y if Y is None else np.asarray(Y, float)
        T = np.full(grid.shape, float(T_K))
        Yf = uniform_Y(Yc, grid.shape)
        return cls(alpha=alpha, h_J_kg=gas.thermo.enthalpy_J_kg(T, Yf), Y=Yf, rho_kg_m3=gas.density_kg_m3(T, Yf),
                   T_K=T, **faces)

    def copy(self) -> "PhaseFields":
        return PhaseFields(self.alpha.copy(), self.h_J_kg.copy(),
                           [v.copy() for v in self.vel_m_s], [f.copy() for f in self.mass_flux_kg_s],
                           _copy(self.Y), _copy(self.rho_kg_m3), _copy(self.T_K))

    def reset_to(self, saved: "PhaseFields") -> None:
        """Take copies of ``saved``'s fields, in place (whoever holds this object sees the reset)."""
        c = saved.copy()
        self.alpha, self.h_J_kg, self.vel_m_s, self.mass_flux_kg_s = c.alpha, c.h_J_kg, c.vel_m_s, c.mass_flux_kg_s
        self.Y, self.rho_kg_m3, self.T_K = c.Y, c.rho_kg_m3, c.T_K


@dataclass
class Coupling:
    """Per-cell fields the particle coupling fills for one fluid phase (thesis Eq. 1–5).

    Attributes
    ----------
    alpha_s : solid (particle) volume fraction [-]; alpha_f = 1 - alpha_s.
    K_kg_m3s : fluid–particle momentum exchange coefficient K [kg/(m^3 s)], drag on the fluid K (v_p - v_f).
    v_p_m_s : three arrays, particle velocity [m/s].
    S_mass_kg_m3s : mass source [kg/(m^3 s)] (melt).
    S_momentum_N_m3 : three arrays, momentum source [N/m^3] (e.g. S_mass v_p of the melt).
    S_heat_W_m3 : heat source [W/m^3] (latent heat absorbed, enthalpy of the melt).
    Q_pf_W_m3 : explicit particle–fluid heat [W/m^3] (thesis Eq. 5).
    H_pf_W_m3K : implicit particle–fluid heat coefficient [W/(m^3 K)]; adds H (T_p - T_f).
    T_p_K : particle temperature for the implicit exchange [K].
    d_p_m : particle (Sauter mean) diameter per cell [m], > 0 where alpha_s > 0; read only for a
        phase whose particle drag the solver evaluates on the faces (``FluidSolver(particle_drag=...)``),
        whose K_kg_m3s must then be zero.
    S_species_kg_m3s : ideal-gas phase only: mass source of each species [kg/(m^3 s)], shape
        (n_species,) + grid shape in `toolkit.gasmix.SPECIES` order, each >= 0 (consumption is the
        chemistry's, by operator splitting); S_mass_kg_m3s must then be their sum. None: no species
        source (S_mass_kg_m3s must then be 0 for such a phase).
    """

    alpha_s: np.ndarray
    K_kg_m3s: np.ndarray
    v_p_m_s: list[np.ndarray]
    S_mass_kg_m3s: np.ndarray
    S_momentum_N_m3: list[np.ndarray]
    S_heat_W_m3: np.ndarray
    Q_pf_W_m3: np.ndarray
    H_pf_W_m3K: np.ndarray
    T_p_K: np.ndarray
    d_p_m: np.ndarray | None = None
    S_species_kg_m3s: np.ndarray | None = None

    @classmethod
    def none(cls, grid: Grid, **given) -> "Coupling":
        """No particles; any field may be given (scalars broadcast to the grid)."""
        z = lambda: np.zeros(grid.shape)  # noqa: E731
        fields = dict(alpha_s=z(), K_kg_m3s=z(), v_p_m_s=[z(), z(), z()], S_mass_kg_m3s=z(),
                      S_momentum_N_m3=[z(), z(), z()], S_heat_W_m3=z(), Q_pf_W_m3=z(), H_pf_W_m3K=z(),
                      T_p_K=np.full(grid.shape, T_REF_K), d_p_m=z())
        species = given.pop("S_species_kg_m3s", None)
        for key, value in given.items():
            if key not in fields:
                raise ConfigError(f"Coupling has no field {key!r}; fields: {sorted(list(fields) + ['S_species_kg_m3s'])}")
            if isinstance(fields[key], list):
                fields[key] = [np.broadcast_to(np.asarray(v, float), grid.shape).copy() for v in value]
            else:
                fields[key] = np.broadcast_to(np.asarray(value, float), grid.shape).copy()
        a = fields["alpha_s"]
        if np.any(a < 0) or np.any(a >= 1):
            raise ConfigError(f"alpha_s = {a.min():g}..{a.max():g}; must lie in [0, 1)")
        if species is not None:
            S = np.asarray(species, float)
            if S.ndim not in (1, 4):
                raise ConfigError(f"Coupling S_species_kg_m3s has shape {S.shape}; need (n_species,) or "
                                  f"(n_species,) + {grid.shape}")
            S = S.reshape(S.shape + (1, 1, 1)) if S.ndim == 1 else S
            fields["S_species_kg_m3s"] = np.broadcast_to(S, (S.shape[0],) + grid.shape).copy()
        return cls(**fields)


@dataclass(frozen=True)
class PhaseInlet:
    """What one phase brings through an inlet side of the box.

    Parameters
    ----------
    velocity_m_s : float
        Phase (interstitial) velocity normal to the side, positive into the domain [m/s].
    alpha : float
        Volume fraction of the phase on the inlet face [-], in [0, 1]; the inflow of
        volume is alpha * velocity * face area.
    T_K : float
        Temperature of the entering phase [K].
    mass_fractions : dict, optional
        Ideal-gas phase only: species -> mass fraction of what enters (species of
        `toolkit.gasmix.SPECIES`, summing to 1 within its tolerance); None: the phase's composition.
    """

    velocity_m_s: float
    alpha: float
    T_K: float = T_REF_K
    mass_fractions: dict | None = None

    def __post_init__(self):
        if not 0.0 <= self.alpha <= 1.0:
            raise ConfigError(f"PhaseInlet alpha = {self.alpha}; must lie in [0, 1]")
        if self.mass_fractions is not None:
            composition_vector(self.mass_fractions, "PhaseInlet mass_fractions")

    @property
    def Y(self) -> np.ndarray | None:
        """``mass_fractions`` as a vector in `toolkit.gasmix.SPECIES` order (None if not given)."""
        return None if self.mass_fractions is None else composition_vector(self.mass_fractions,
                                                                           "PhaseInlet mass_fractions")


@dataclass(frozen=True)
class LiquidOutlet:
    """Cells from which a (secondary) phase is removed: a sink, implicit in the phase's continuity.

    The thesis removes the melt when it reaches the bottom of the bed (below
    y = 0.03 m in the wax case, §5.2). Removal takes the phase at its own
    enthalpy; momentum is unchanged (the sink removes the phase at its own velocity).

    Parameters
    ----------
    phase : str
        Name of the phase removed (not the first, primary phase).
    cells : ndarray of bool, shape grid.shape
        Cells of the outlet.
    rate_1_s : float
        Removal rate [1/s]: the sink is rate * rho * alpha per unit volume; ``inf``
        (default) empties the cells within every step (alpha = 0 there).
    """

    phase: str
    cells: np.ndarray
    rate_1_s: float = np.inf

    def __post_init__(self):
        if not self.rate_1_s > 0:
            raise ConfigError(f"LiquidOutlet rate_1_s = {self.rate_1_s}; must be > 0 (inf: empty every step)")


@dataclass
class FlowState:
    """Everything that evolves: per-phase fields, the shared pressure and the time."""

    grid: Grid
    phases: list[FluidPhase]
    fields: list[PhaseFields]
    p_Pa: np.ndarray
    time_s: float = 0.0
    step: int = 0

    @classmethod
    def at_rest(cls, grid: Grid, phases: list[FluidPhase], alphas, T_K: float, p_Pa: float = 0.0) -> "FlowState":
        fields = [PhaseFields.uniform(grid, ph, a, T_K) for ph, a in zip(phases, alphas)]
        return cls(grid, list(phases), fields, np.full(grid.shape, float(p_Pa)))

    def temperature_K(self, phase: int = 0) -> np.ndarray:
        f = self.fields[phase]
        if f.T_K is not None:
            return f.T_K.copy()
        return self.phases[phase].temperature_K(f.h_J_kg)

    def cell_velocity_m_s(self, phase: int = 0) -> np.ndarray:
        """Velocity at cell centres, shape (3, nx, ny, nz), the mean of the two faces."""
        from ..grid import sl
        v = self.fields[phase].vel_m_s
        return np.stack([0.5 * (v[a][sl(a, slice(None, -1))] + v[a][sl(a, slice(1, None))]) for a in range(3)])
