"""Species mass fractions of an ideal-gas phase: bounded, consistent, conservative transport.

- A step change of the inlet composition (hotter gas entering, so the density varies): every step every
  cell has sum(Y) = 1 to 1e-12 and each Y in [0, 1]; the new composition fills the channel.
- A uniform composition stays uniform under a strongly varying density (non-uniform heating around a
  packing, in 2D).
- The ledger of every species (stored = in - out + sources + the continuity defect sum Y_P r dt) closes
  to round-off with particle-like species sources in a bed whose solid fraction changes in time; so do
  total mass and energy.
- Bad input refused by name.
"""
import numpy as np
import pytest

from cdmelt.fullmodel.fluids import (
    Coupling,
    FlowState,
    FluidPhase,
    FluidSolver,
    PhaseInlet,
    SolverSettings,
)
from cdmelt.fullmodel.fluids.gas import IdealGas, composition_vector
from cdmelt.fullmodel.fluids.solver import phase_inventory, species_inventory_kg
from cdmelt.fullmodel.grid import Grid, Patch
from cdmelt.toolkit.errors import ConfigError
from cdmelt.toolkit.gasmix import SPECIES

P_OP = 101325.0
AIR_GAS = IdealGas(P_OP)
AIR = FluidPhase.gas("gas", mu_Pa_s=2.0e-5, k_W_mK=0.04, ideal_gas=AIR_GAS)
FLUE = {"CO2": 0.25, "H2O": 0.15, "N2": 0.6}
SYNGAS = {"CO": 0.3, "H2": 0.03, "CO2": 0.12, "H2O": 0.1, "CH4": 0.02, "C6H6": 0.01, "N2": 0.41, "O2": 0.01}
SYM = {s: Patch("symmetry") for s in ("y-", "y+", "z-", "z+")}


def _bounded(Y):
    return float(np.max(np.abs(Y.sum(axis=0) - 1.0))), float(Y.min()), float(Y.max())


def test_inlet_step_change_stays_bounded_and_sums_to_one():
    grid = Grid((20, 1, 1), (1.0, 0.1, 0.1), patches={"x-": Patch("inlet", velocity_m_s=0.5, T_K=300.0),
                                                     "x+": Patch("outlet", T_K=300.0), **SYM})
    inlet = {"gas": {"x-": PhaseInlet(velocity_m_s=0.5, alpha=1.0, T_K=900.0, mass_fractions=FLUE)}}
    solver = FluidSolver(grid, SolverSettings(max_outer=300, tol=1e-10), inlets=inlet)
    state = FlowState.at_rest(grid, [AIR], [1.0], 300.0)
    c = Coupling.none(grid)
    ratio = 1.0
    for _ in range(30):
        r = solver.step(state, [c], 0.1)
        assert r.converged
        gap, lo, hi = _bounded(state.fields[0].Y)
        assert gap < 1e-12 and lo >= 0.0 and hi <= 1.0
        ratio = max(ratio, state.fields[0].rho_kg_m3.max() / state.fields[0].rho_kg_m3.min())
    Y = state.fields[0].Y
    Y_in = composition_vector(FLUE, "x")
    assert np.max(np.abs(Y[:, :4] - Y_in[:, None, None, None])) < 1e-6  # the front passed the inflow part
    assert Y[SPECIES.index("O2")].max() > 0.01  # and air is still leaving: a real front, not a uniform state
    assert ratio > 2.5  # cold air ahead of the hot flue gas


def test_uniform_composition_stays_uniform_under_variable_density():
    gas = IdealGas(P_OP, SYNGAS)
    phase = FluidPhase.gas("syngas", mu_Pa_s=2.0e-5, k_W_mK=0.05, ideal_gas=gas)
    grid = Grid((6, 4, 1), (0.6, 0.4, 0.1), patches={"x-": Patch("inlet", velocity_m_s=0.3, T_K=400.0),
                                                    "x+": Patch("outlet", T_K=400.0), "z-": Patch("symmetry"),
                                                    "z+": Patch("symmetry")})
    x, y, _ = np.meshgrid(*(grid.centers_m(a) for a in range(3)), indexing="ij")
    alpha_s = np.where((x > 0.2) & (x < 0.4) & (y < 0.3), 0.45, 0.0)
    heat = 1.5e6 * np.exp(-((x - 0.3) ** 2 + (y - 0.1) ** 2) / 0.01)  # W/m^3, strongest in the packing
    c = Coupling.none(grid, alpha_s=alpha_s, S_heat_W_m3=heat)
    state = FlowState.at_rest(grid, [phase], [1.0 - alpha_s], 400.0)
    solver = FluidSolver(grid, SolverSettings(max_outer=300, tol=1e-10))
    Y0 = state.fields[0].Y.copy()
    for _ in range(8):
        assert solver.step(state, [c], 0.2).converged
    rho = state.fields[0].rho_kg_m3
    assert rho.max() / rho.min() > 2.0  # the density really varies
    assert np.max(np.abs(state.fields[0].Y - Y0)) < 1e-14


def test_species_mass_and_energy_ledgers_close():
    grid = Grid((8, 3, 1), (0.8, 0.3, 0.1), patches={"x-": Patch("inlet", velocity_m_s=0.4, T_K=300.0),
                                                    "x+": Patch("outlet", T_K=300.0), "z-": Patch("symmetry"),
                                                    "z+": Patch("symmetry")})
    inlet = {"gas": {"x-": PhaseInlet(velocity_m_s=0.4, alpha=1.0, T_K=500.0, mass_fractions=FLUE)}}
    solver = FluidSolver(grid, SolverSettings(max_outer=300, tol=1e-10), inlets=inlet)
    bed = np.zeros(grid.shape, bool)
    bed[3:5, :, 0] = True
    S = np.zeros((len(SPECIES),) + grid.shape)  # a drying, devolatilising particle bed: H2O, CO, CH4 into the gas
    S[SPECIES.index("H2O"), 3:5, :, 0] = 0.05
    S[SPECIES.index("CO"), 3:5, 1, 0] = 0.02
    S[SPECIES.index("CH4"), 4, 1, 0] = 0.01
    y = grid.centers_m(1)[None, :, None]

    def coupling(step):  # the bed's solid fraction changes in time (particles moving), so does the gas's alpha
        alpha_s = np.where(bed, 0.4 + 0.1 * np.sin(0.7 * step + 20.0 * y), 0.0)
        return Coupling.none(grid, alpha_s=alpha_s, S_species_kg_m3s=S, S_mass_kg_m3s=S.sum(axis=0),
                             S_heat_W_m3=2e5 * bed, H_pf_W_m3K=1e3 * bed, T_p_K=700.0)

    state = FlowState.at_rest(grid, [AIR], [1.0 - coupling(0).alpha_s], 300.0)
    m_sp0 = species_inventory_kg(grid, state)
    m0, e0 = phase_inventory(grid, state, 0)
    net = np.zeros(len(SPECIES))
    gross = np.zeros(len(SPECIES))
    mass = energy = defect = e_gross = 0.0
    for step in range(1, 13):
        r = solver.step(state, [coupling(step)], 0.1)
        assert r.converged
        fl = r.species["gas"]
        net += fl.in_kg - fl.out_kg + fl.source_kg + fl.defect_kg
        gross += fl.in_kg + fl.out_kg + fl.source_kg
        mass += r.mass_in_kg - r.mass_out_kg + r.mass_source_kg + r.mass_defect_kg
        energy += r.energy_in_J - r.energy_out_J + r.energy_source_J + r.energy_defect_J
        e_gross += abs(r.energy_in_J) + abs(r.energy_out_J) + abs(r.energy_source_J)  # h < 0: CO2, H2O
        defect += abs(r.mass_defect_kg)
        gap, lo, hi = _bounded(state.fields[0].Y)
        assert gap < 1e-12 and lo >= 0.0 and hi <= 1.0
    change = species_inventory_kg(grid, state) - m_sp0
    scale = np.maximum(gross, m_sp0)
    assert np.all(np.abs(change - net) <= 1e-12 * np.max(scale))
    for name in ("H2O", "CO", "CH4", "CO2", "O2"):  # each ledger is not trivially zero
        assert abs(change[SPECIES.index(name)]) > 1e-6 * np.max(scale), name
    m1, e1 = phase_inventory(grid, state, 0)
    assert m1 - m0 == pytest.approx(mass, rel=1e-12)
    assert abs((e1 - e0) - energy) < 1e-12 * max(e_gross, abs(e0))
    assert np.sum(net) == pytest.approx(mass, rel=1e-12)
    assert defect < 1e-8 * m0  # the continuity defect booked is small


def test_bad_species_input_refused_by_name():
    with pytest.raises(ConfigError, match=r"PhaseInlet mass_fractions.*'Ar'"):
        PhaseInlet(velocity_m_s=1.0, alpha=1.0, mass_fractions={"Ar": 1.0})
    with pytest.raises(ConfigError, match=r"PhaseInlet mass_fractions.*sum to 0.99.*1e-06"):
        PhaseInlet(velocity_m_s=1.0, alpha=1.0, mass_fractions={"N2": 0.7, "O2": 0.29})
    with pytest.raises(ConfigError, match=r"PhaseInlet mass_fractions.*O2 = -0.1"):
        PhaseInlet(velocity_m_s=1.0, alpha=1.0, mass_fractions={"N2": 1.1, "O2": -0.1})
    grid = Grid((3, 1, 1), (0.3, 0.1, 0.1), patches={"x-": Patch("inlet", velocity_m_s=0.5), "x+": Patch("outlet")})
    S = np.zeros((len(SPECIES),) + grid.shape)
    S[0, 1] = -1.0
    state = FlowState.at_rest(grid, [AIR], [1.0], 300.0)
    with pytest.raises(ConfigError, match="S_species_kg_m3s min -1"):
        FluidSolver(grid).step(state, [Coupling.none(grid, S_species_kg_m3s=S, S_mass_kg_m3s=S.sum(axis=0))], 0.1)
    S[0, 1] = 1.0
    with pytest.raises(ConfigError, match="S_mass_kg_m3s differs from the sum of S_species_kg_m3s"):
        FluidSolver(grid).step(state, [Coupling.none(grid, S_species_kg_m3s=S)], 0.1)
    with pytest.raises(ConfigError, match="S_mass_kg_m3s up to 2 .*no S_species_kg_m3s"):
        FluidSolver(grid).step(state, [Coupling.none(grid, S_mass_kg_m3s=2.0)], 0.1)
    water = FluidPhase("water", rho_kg_m3=998.2, mu_Pa_s=1e-3, cp_J_kgK=4182.0, k_W_mK=0.6)
    inlet = {"water": {"x-": PhaseInlet(velocity_m_s=0.5, alpha=1.0, mass_fractions={"N2": 1.0})}}
    with pytest.raises(ConfigError, match="mass_fractions given, but the phase is not an ideal gas"):
        FluidSolver(grid, inlets=inlet).step(FlowState.at_rest(grid, [water], [1.0], 300.0), [Coupling.none(grid)], 0.1)
