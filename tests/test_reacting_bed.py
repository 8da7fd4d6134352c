"""A small reacting CFD-DEM bed: coal, MSW and slag parcels in hot air with the slag melt as its own phase.

Parcels dry, devolatilize, burn and melt, new ones are fed at the top, melt drains to a tap cell at the
bottom; the gas reacts. Every step the ledger of mass, energy (formation included), C, H, O, N and ash
closes to 1e-8 relative, the gas's mass fractions stay bounded and sum to 1, and the laws do act
(the coal burns, the MSW dries, the slag melts, parcels are fed).
"""
import numpy as np
import pytest

from cdmelt.fullmodel.dem.engine import Engine
from cdmelt.fullmodel.dem.feed import Feed, FeedClass, FeedRegion, RosinRammler
from cdmelt.fullmodel.dem.forces import PairTable
from cdmelt.fullmodel.dem.particles import Particles
from cdmelt.fullmodel.dem.radiation import radiation_data
from cdmelt.fullmodel.dem.walls import Plane
from cdmelt.fullmodel.fluids import FlowState, FluidPhase, FluidSolver, PhaseInlet, SolverSettings
from cdmelt.fullmodel.fluids.gas import AIR, IdealGas
from cdmelt.fullmodel.fluids.interphase import PhasePair, gas_liquid_drag, gas_liquid_heat
from cdmelt.fullmodel.fluids.state import LiquidOutlet
from cdmelt.fullmodel.gasifier.accounts import QUANTITIES
from cdmelt.fullmodel.gasifier.bed import ReactingBed, ReactingBedParts
from cdmelt.fullmodel.gasifier.boundaries import GasSource, WallLoss
from cdmelt.fullmodel.grid import Grid, Patch
from cdmelt.fullmodel.reactive_particles import CLASS_NAMES, ParcelLawSettings
from cdmelt.toolkit import melting
from cdmelt.toolkit.errors import CdmeltError
from cdmelt.toolkit import particle_laws as pl
from cdmelt.toolkit.particle_laws import N_MASSES, WATER

L, H, NXY, NZ = 0.2, 0.4, 4, 8
PARCEL_D = {"msw": (0.02, 0.01), "coal": (0.02, 0.01), "slag": (0.02, 0.005)}   # parcel, constituent [m]
SPRING_N_M = 10.0   # soft springs: >= 15 DEM steps per collision of the lightest constituent (5 mm slag)


def _bed(n_layers=3, T_gas=1700.0, feed=True, wall_loss=True, seed=3, radiation=True, dt_s=0.02, fine_slag=False):
    grid = Grid((NXY, NXY, NZ), (L, L, H), patches={"z-": Patch("inlet", T_K=T_gas), "z+": Patch("outlet", T_K=T_gas),
                                                   **{s: Patch("wall") for s in ("x-", "x+", "y-", "y+")}})
    gas = FluidPhase.gas("gas", mu_Pa_s=5e-5, k_W_mK=0.1, ideal_gas=IdealGas(101325.0, dict(AIR)))
    slag = FluidPhase("slag", 2200.0, 5.0, 1200.0, 1.0)
    tap = np.zeros(grid.shape, bool)
    tap[0, 0, 0] = True
    solver = FluidSolver(grid, SolverSettings(gravity_m_s2=(0.0, 0.0, -9.81), tol=1e-10, max_halvings=2),
                         pairs=[PhasePair(0, 1, gas_liquid_drag(0, 1), gas_liquid_heat(0, 1))],
                         inlets={"gas": {"z-": PhaseInlet(0.3, alpha=1.0, T_K=T_gas, mass_fractions=dict(AIR))}},
                         outlets=[LiquidOutlet("slag", tap)], particle_drag={"slag": "gidaspow"})
    rng = np.random.default_rng(seed)
    xs, cls, d, npp, states = [], [], [], [], []
    spacing = 0.025
    lattice = np.arange(spacing / 2, L, spacing)
    for layer in range(n_layers):
        for i, x in enumerate(lattice):
            for j, y in enumerate(lattice):
                c = 1 + (i + j + layer) % 2 if layer < n_layers - 1 else 0   # coal and slag; MSW on top
                name = CLASS_NAMES[c]
                d_pa, d_m = PARCEL_D[name]
                T0 = {"msw": 372.0, "coal": 1500.0, "slag": 1560.0}[name]
                xs.append((x + rng.uniform(-1e-3, 1e-3), y, 0.0125 + layer * spacing))
                cls.append(c)
                d.append(d_m)
                npp.append((d_pa / d_m) ** 3)
                states.append(pl.new_particle_state(name, d_m, T0))
    for x in ((0.07, 0.13) if fine_slag else ()):   # fine slag falling through the hot gas: it melts away
        xs.append((x, 0.1, 0.3))
        cls.append(2)
        d.append(1e-4)
        npp.append((1e-3 / 1e-4) ** 3)
        states.append(pl.new_particle_state("slag", 1e-4, 1570.0))
    states = np.array(states)
    m = states[:, :N_MASSES].sum(axis=1)
    rho = m / (np.pi * np.array(d) ** 3 / 6.0)
    p = Particles()
    p.add(np.array(xs), np.array(d), rho, np.array(cls), n_p=np.array(npp), T_K=states[:, pl.STATE_T_K])
    table = PairTable(3)
    for a in range(3):
        for b in range(a, 3):
            table.set(a, b, SPRING_N_M, 0.5)
        table.set(a, table.wall, 2.0 * SPRING_N_M, 0.5)
    walls = [Plane((0, 0, 0), (0, 0, 1)), Plane((0, 0, 0), (1, 0, 0)), Plane((L, 0, 0), (-1, 0, 0)),
             Plane((0, 0, 0), (0, 1, 0)), Plane((0, L, 0), (0, -1, 0))]
    engine = Engine(p, table, 5e-4, walls, domain=((0, 0, 0), (L, L, H)))
    alphas = [1.0, 0.0]
    state = FlowState.at_rest(grid, [gas, slag], alphas, T_gas)
    fed = None
    if feed:
        classes = []
        for c, rate in ((0, 60.0), (1, 20.0)):
            name = CLASS_NAMES[c]
            d_pa, d_m = PARCEL_D[name]
            s0 = pl.new_particle_state(name, d_m, 300.0)
            rho0 = s0[:N_MASSES].sum() / (np.pi * d_m ** 3 / 6.0)
            classes.append(FeedClass(name, c, rate, d_pa, RosinRammler(d_m, d_m * 1.0001, 3.0), rho0, 300.0))
        fed = Feed(tuple(classes), FeedRegion.box((0.0, 0.0, 0.3), (L, L, 0.38)), seed=seed)
    top = np.zeros(grid.shape, bool)
    top[:, 0, 5] = True
    sources = (GasSource("secondary", top, 2e-4, {"O2": 0.233, "N2": 0.767}, 300.0),)
    parts = ReactingBedParts(grid=grid, solver=solver, state=state, engine=engine, law_states=states,
                             law_settings=ParcelLawSettings(458e3, 0.3, melting.NONISO_CONSISTENT,
                                                            pl.WATER_BOILING_POINT_K, False),
                             dt_s=dt_s, dem_substeps=int(round(dt_s / 5e-4)), feed=fed, gas_sources=sources,
                             wall_loss=WallLoss(5.0, 300.0) if wall_loss else None,
                             radiation=radiation_data(0.9, 1.0) if radiation else None)
    return ReactingBed(parts)


@pytest.fixture(scope="module")
def run():
    bed = _bed()
    history = []
    S0 = bed.law_state_array().copy()
    cls0 = bed.particles.cls.copy()
    pid0 = bed.particles.pid.copy()
    for _ in range(15):
        bed.step()
        history.append(bed.closure())
        Y = bed.parts.state.fields[0].Y
        assert np.all(Y >= 0.0) and np.all(Y <= 1.0)
        assert np.max(np.abs(Y.sum(axis=0) - 1.0)) < 1e-12
    return bed, history, (S0, cls0, pid0)


def test_every_ledger_closes_every_step(run):
    bed, history, _ = run
    worst = {q: max(h[q] for h in history) for q in QUANTITIES}
    assert all(v < 1e-8 for v in worst.values()), worst
    flows = bed.ledger.flows
    for name in ("feed", "gas_in", "gas_out", "tuyeres", "wall_loss", "slag_tap"):
        assert name in flows


def test_the_laws_act_on_the_bed(run):
    bed, _, (S0, cls0, pid0) = run
    flows = bed.ledger.flows
    assert flows["feed"]["mass_kg"] > 0.0 and bed.counts["fed"] > 0
    assert flows["gas_out"]["C_kmol"] < 0.0                     # carbon leaves with the gas: the coal burns
    st = bed.parts.state
    CO2 = st.fields[0].Y[list(pl.SPECIES).index("CO2")]
    assert CO2.max() > 1e-3
    msw0 = {int(pid): s for pid, s, c in zip(pid0, S0, cls0) if c == 0}
    kept = [pid for pid in msw0 if pid in bed.states]
    assert kept
    water_then = sum(msw0[pid][WATER] for pid in kept)
    water_now = sum(bed.states[pid][WATER] for pid in kept)
    assert water_now < 0.99 * water_then                              # the MSW of the start-up bed dries
    stores = bed.ledger.stores
    melt_seen = stores["liquid"]["mass_kg"] + stores["pending_melt"]["mass_kg"] - flows["slag_tap"]["mass_kg"]
    assert melt_seen > 0.0                                    # the slag melts
    assert stores["liquid"]["ash_kg"] > 0.0


def test_every_step_converges_or_is_counted(run):
    bed, _, _ = run
    assert bed.worst["particle heat left to the next step"] < 1.0
    r = bed.last_report.fluid
    assert np.isfinite(r.momentum_residual)
    assert bed.counts["unconverged_steps"] <= 3


def test_steps_far_beyond_the_gas_residence_are_counted_or_stop_naming_the_cell():
    """At 0.2 s the gas crosses a cell several times per step and the parcels exchange more gas than a cell
    holds: the step stays bounded and both are counted; at 2 s it stops naming the cell."""
    bed = _bed(dt_s=0.2, feed=False)
    for _ in range(3):
        bed.step()
    assert bed.counts["steps_beyond_residence"] > 0 and bed.counts["steps_gas_replaced"] > 0
    assert max(bed.closure().values()) < 1e-8
    Y = bed.parts.state.fields[0].Y
    assert np.all(np.isfinite(Y)) and np.all(Y >= 0.0)
    bed = _bed(dt_s=2.0, feed=False)
    with pytest.raises(CdmeltError, match=r"cell \(\d+, \d+, \d+\)"):
        for _ in range(3):
            bed.step()


def test_a_cell_the_char_would_empty_of_O2_gets_what_it_holds():
    """The gas around hot coal holds almost no O2 (1e-5 by mass) over a 0.1 s step: the char's uptake is limited to
    what each cell holds (the laws re-run on scaled partial pressures), no mass fraction goes negative, and
    the ledgers still close."""
    bed = _bed(feed=False, radiation=False, dt_s=0.1)
    bed.parts.film_diffusion = False   # the thesis's kinetics alone: the char takes O2 fastest
    st = bed.parts.state
    f, gas = st.fields[0], st.phases[0].ideal_gas
    Y = np.zeros_like(f.Y)
    Y[pl.SPECIES.index("O2")] = 1e-5
    Y[pl.SPECIES.index("N2")] = 1.0 - 1e-5
    f.Y, f.h_J_kg, f.rho_kg_m3 = Y, gas.thermo.enthalpy_J_kg(f.T_K, Y), gas.density_kg_m3(f.T_K, Y)
    bed.ledger.open(bed.stores())
    bed.step()
    assert bed.counts["uptake_reruns"] > 0
    assert np.all(f.Y >= 0.0) and np.all(st.fields[0].Y >= 0.0)
    assert max(bed.closure().values()) < 1e-8


def test_a_held_bed_keeps_its_states_and_books_what_its_laws_used():
    """Held solids (a steady bed's cells renewed by the solids coming down): the states do not change, the gas
    still gets the laws' products, and the ledger closes with the renewal as a flow."""
    bed = _bed(feed=False)
    bed.parts.hold_solids = True
    S0 = {int(pid): s.copy() for pid, s in zip(bed.particles.pid, bed.law_state_array())}
    for _ in range(3):
        bed.step()
    assert sorted(int(i) for i in bed.particles.pid) == sorted(S0)
    for pid, s in S0.items():
        np.testing.assert_array_equal(bed.states[pid], s)
    renewed = bed.ledger.flows["solids_renewed"]
    assert renewed["mass_kg"] > 0.0 and renewed["C_kmol"] > 0.0
    assert max(bed.closure().values()) < 1e-8


def test_parcels_that_melt_away_leave_the_DEM_and_their_melt_reaches_the_slag():
    """Two fine slag parcels (1 mm, of 0.1 mm constituents) fall through 1700 K gas with no bed to cool it: they melt
    past beta = 0.95 within a few steps, leave the DEM, and their melt enters the slag phase; the ledgers close."""
    bed = _bed(n_layers=0, feed=False, fine_slag=True)
    m0 = bed.ledger.stores["particles"]["mass_kg"]
    for _ in range(10):
        bed.step()
    assert bed.counts["removed"] == 2 and len(bed.particles) == 0
    stores = bed.ledger.stores
    flows = bed.ledger.flows
    assert stores["liquid"]["ash_kg"] - flows["slag_tap"]["ash_kg"] == pytest.approx(m0, rel=1e-12)   # all its ash
    held = stores["liquid"]["mass_kg"] - flows["slag_tap"]["mass_kg"] - flows["liquid_defect"]["mass_kg"]
    assert held == pytest.approx(m0, rel=1e-12)        # the slag phase holds it, but for the scheme's named defect
    assert max(bed.closure().values()) < 1e-8
