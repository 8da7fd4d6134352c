"""Three fluids in the full-model driver: gas primary, the wax melt its own liquid phase.

Small cases on a 30 mm grid (thesis §5.2.1 mesh) in a box of 3 x 1 x 10 cells: one fixed 11 mm wax
particle (or parcel) in air at 363.15 K rising at 0.6 m/s (§5.3, Table 5.2), the melt draining to the
outlet cells below 0.03 m.
"""

import dataclasses
from pathlib import Path

import numpy as np
import pytest

from cdmelt.fullmodel import driver, output
from cdmelt.fullmodel.grid import T_REF_K
from cdmelt.toolkit.scene import load_scene

CASES = Path(__file__).resolve().parents[1] / "validation" / "cases"
BOX = ["geometry.shape=box", "geometry.size_m=[0.09,0.03,0.3]", "geometry.flow_axis=z", "grid.cell_size_m=0.03",
       "grid.kernel=cell", "scene.model=full", "numerics.t_end_s=100", "dem.dt_s=1e-3",
       "solids.wax.position_m=[0.045,0.015,0.165]"]
G = 9.81


def parcel(dt_s=1.0, *more):
    return load_scene(CASES / "wax_parcel.toml", BOX + [f"numerics.dt_s={dt_s}", *more])


@pytest.mark.parametrize("heat", ["explicit", "implicit"])
def test_without_melt_three_fluids_give_the_one_fluid_result(heat):
    """A glass (inert) sphere heated by the air: with the liquid phase switched on it holds no liquid, and
    the gas, the sphere and the ledger follow the one-fluid run (same Gidaspow drag, same particle heat
    coupling); the three-fluid pressure carries the gas's hydrostatic part rho_g g (H - z) (gravity in its
    momentum), the one-fluid pressure does not."""
    common = ["solids.wax.material=glass", "physics.drag=gidaspow", f"physics.particle_heat={heat}"]
    one = driver.FullRun(parcel(0.5, *common, "physics.liquid_phase=off"), packing_cache=None)
    three = driver.FullRun(parcel(0.5, *common, "physics.liquid_phase=on"), packing_cache=None)
    assert not one.three and three.three and three.s.state.phases[1].name == "liquid"
    for _ in range(4):
        one.step()
        three.step()
    a, b = one.s.state, three.s.state
    assert np.all(b.fields[1].alpha == 0.0)
    np.testing.assert_allclose(b.fields[0].alpha, a.fields[0].alpha, rtol=0, atol=1e-15)
    # a run repeats bit for bit, but the two systems differ in their algebra (the three-fluid one carries the
    # hydrostatic pressure and a second phase) and each iterates to the solver's relative tol = 1e-9:
    # temperatures to 1e-10, velocities (about 0.6 m/s) to 1e-10 m/s (measured difference 2.9e-11 m/s)
    np.testing.assert_allclose(b.temperature_K(0), a.temperature_K(0), rtol=1e-10)
    np.testing.assert_allclose(three.particles.T_K, one.particles.T_K, rtol=1e-10)
    assert three.particles.T_K[0] > 318.15
    for ax in range(3):
        np.testing.assert_allclose(b.fields[0].vel_m_s[ax], a.fields[0].vel_m_s[ax], rtol=0, atol=1e-10)
    g = three.s.grid
    z = (np.arange(g.shape[2]) + 0.5) * g.h[2]
    hydro = b.phases[0].rho_kg_m3 * G * (g.lengths_m[2] - z)
    # the outlet pressure is set on the top face: the top cell sits half a cell below it
    np.testing.assert_allclose(b.p_Pa - a.p_Pa, np.broadcast_to(hydro, g.shape), rtol=1e-6, atol=1e-9)
    assert three.ledger.closure("energy_J")["relative_error"] < 1e-12


@pytest.fixture(scope="module")
def melting():
    """A parcel of N_p = 3 starting at 321 K (inside the melting range 320.15-347.15 K) for 3 s."""
    run = driver.FullRun(parcel(1.0, "solids.wax.T_initial_K=321"), packing_cache=None)
    gas_flow = []
    stores = [run.stores()]
    m0 = run.particles.mass_kg.sum()
    for _ in range(3):
        run.step()
        gas = run.last_report.phases["gas"]
        gas_flow.append(gas.mass_in_kg - gas.mass_out_kg)
        stores.append(run.stores())
    return run, stores, gas_flow, m0


def test_melting_case_ledger_closes_with_liquid_removed(melting):
    """Ledger of gas, liquid, particles, latent and hand-over with inflow, outflow and liquid_outlet
    flows closes to 1e-6 relative in every step (the solver's unconverged primary continuity is the
    rest); the melt reaches the outlet cells, and its removal is booked."""
    run, stores, _, _ = melting
    assert set(stores[-1]) == {"gas", "liquid", "particles", "latent", "handed_over", "pending"}
    for q in ("mass_kg", "energy_J"):
        assert run.max_closure[q] < 1e-6
    flows = run.ledger.flows
    assert flows["liquid_outlet"]["mass_kg"] < 0 and flows["liquid_outlet"]["mass_kg"] == -run.removed["mass_kg"]
    assert flows["liquid_outlet"]["energy_J"] < 0
    # the latent store is -M c0 of the wax left: c0 = L + (cp_s - cp_l)(T_s - T_ref) per kg
    laws, p = run.s.laws, run.particles
    c0 = laws.latent_J_kg[0] + (laws.cp_J_kgK[0] - run.s.liquid.cp_J_kgK) * (laws.T_solidus_K[0] - T_REF_K)
    assert stores[-1]["latent"]["energy_J"] == pytest.approx(-p.mass_kg.sum() * c0, rel=1e-14)


def test_the_melt_goes_into_the_liquid_not_the_gas(melting):
    """Mass: the solid lost = liquid held + liquid removed + pending hand-over + the melt of the last step,
    queued for the next (implicit particle heat, to round-off); the gas changes only by what its patches
    let in and out (the solver's primary continuity defect aside)."""
    run, stores, gas_flow, m0 = melting
    lost = m0 - run.particles.mass_kg.sum()
    liquid = (stores[-1]["liquid"]["mass_kg"] + run.removed["mass_kg"] + stores[-1]["handed_over"]["mass_kg"]
              + stores[-1]["pending"]["mass_kg"])
    assert stores[-1]["pending"]["mass_kg"] > 0           # this step's melt waits for the next fluid step
    assert lost > 0.015 * m0  # 2.0 % of the parcel melted in the 3 s
    assert liquid == pytest.approx(lost, rel=1e-9)
    d_gas = stores[-1]["gas"]["mass_kg"] - stores[0]["gas"]["mass_kg"]
    gas_in = sum(gas_flow)
    scale = stores[0]["gas"]["mass_kg"]
    assert abs(d_gas - gas_in) < 1e-6 * scale
    # the particle took heat from the gas: the air in its cell is below the inlet's 363.15 K
    T_gas = run.s.state.temperature_K(0)
    assert T_gas[1, 0, 5] < 363.15 - 0.1


def test_the_liquids_drag_on_the_cells_is_handed_to_their_particles_in_full(melting):
    """The solver's liquid drag on the particles of each cell (`FluidSolver.particle_reaction_N`) reaches
    the DEM particles whole: the sum of their F_fluid_N is the cells' total (momentum kept to round-off),
    and the melt around the parcel pulls it down (the liquid drains past it)."""
    run = melting[0]
    F_cell = run.last_report.particle_force_N["liquid"]
    total = F_cell.reshape(3, -1).sum(axis=1)
    assert total[2] < 0.0
    np.testing.assert_allclose(run.particles.F_fluid_N.sum(axis=0), total, rtol=1e-12, atol=1e-300)
    assert run.liquid_drag_N == total[2]


def test_three_fluid_restart_reproduces_the_run(tmp_path):
    """Checkpoint of every phase: a run continued from t = 1 s equals the uninterrupted one to the bit."""
    scene = parcel(1.0, "solids.wax.T_initial_K=321", "numerics.t_end_s=2", "numerics.output_interval_s=1",
                   "outputs.fields=false")
    full = driver.run_scene(scene, tmp_path / "full", progress=False, packing_cache=None)
    first = driver.run_scene(parcel(1.0, "solids.wax.T_initial_K=321", "numerics.t_end_s=1",
                                    "numerics.output_interval_s=1", "outputs.fields=false"),
                             tmp_path / "first", progress=False, packing_cache=None)
    assert first["sim_time_s"] == pytest.approx(1.0)
    driver.run_scene(scene, tmp_path / "first", restart_from=tmp_path / "first", progress=False, packing_cache=None)
    a, _ = output.load_checkpoint(tmp_path / "full")
    b, _ = output.load_checkpoint(tmp_path / "first")
    assert "fluid1_alpha" in a and a["fluid1_alpha"].max() > 0
    for k in a:
        if k != "rows":
            assert np.array_equal(a[k], b[k]), k
    assert full["ledger"]["max_relative_error"]["mass_kg"] < 1e-6


def test_restart_keeps_the_lifted_heat_totals(tmp_path):
    """summary.json's liquid-solid heat into the particles, continued from a checkpoint at t = 3 s (the melt
    has reached the parcel), is the uninterrupted run's: the totals are in the checkpoint."""
    more = ("solids.wax.T_initial_K=321", "numerics.output_interval_s=1", "outputs.fields=false",
            "physics.liquid_solid_heat=true")
    full = driver.run_scene(parcel(1.0, *more, "numerics.t_end_s=5"), tmp_path / "full", progress=False,
                            packing_cache=None)
    part = driver.run_scene(parcel(1.0, *more, "numerics.t_end_s=3"), tmp_path / "part", progress=False,
                            packing_cache=None)
    again = driver.run_scene(parcel(1.0, *more, "numerics.t_end_s=5"), tmp_path / "part",
                             restart_from=tmp_path / "part", progress=False, packing_cache=None)
    assert 0 < part["lifted_heat_J"]["liquid_solid"] < full["lifted_heat_J"]["liquid_solid"]
    assert again["lifted_heat_J"] == full["lifted_heat_J"]


def test_mass_closure_error_is_the_fluid_schemes_own_defect():
    """At a loose fluid tolerance (1e-6) the mass ledger does not close to round-off: what is missing is
    exactly the solver's reported defect (the unconverged part of the primary's continuity), summed by the
    driver into summary.json; at 1e-9 both are round-off."""
    for tol, floor in ((1e-6, 1e-12), (1e-9, 0.0)):
        run = driver.FullRun(parcel(1.0, "solids.wax.T_initial_K=321", f"numerics.fluid_tol={tol}"),
                             packing_cache=None)
        for _ in range(4):
            run.step()
        error = run.ledger.closure("mass_kg")["error"]
        assert abs(error) >= floor
        assert error == pytest.approx(run.defects["mass_kg"], rel=1e-6, abs=1e-15)


def test_scaled_bicgstab_momentum_gives_the_direct_solvers_run():
    """The melting parcel over 3 s with the momentum predictor solved by Jacobi-scaled BiCGSTAB instead of
    SuperLU: the same step to the solver's tolerance (velocities to 1e-10 m/s, temperatures and liquid
    fraction to 1e-10 relative), the ledger as closed."""
    runs = []
    for solver in ("direct", "scaled_bicgstab"):
        run = driver.FullRun(parcel(1.0, "solids.wax.T_initial_K=321", f"numerics.fluid_momentum_solver={solver}"),
                             packing_cache=None)
        for _ in range(3):
            run.step()
        runs.append(run)
    a, b = (r.s.state for r in runs)
    assert b.fields[1].alpha.max() > 0.0
    for q in range(2):
        for ax in range(3):
            np.testing.assert_allclose(b.fields[q].vel_m_s[ax], a.fields[q].vel_m_s[ax], rtol=0, atol=1e-10)
        np.testing.assert_allclose(b.temperature_K(q), a.temperature_K(q), rtol=1e-10)
    np.testing.assert_allclose(b.fields[1].alpha, a.fields[1].alpha, rtol=1e-10, atol=1e-16)
    for q in ("mass_kg", "energy_J"):
        assert runs[1].ledger.closure(q)["relative_error"] < 1e-6


def test_halved_fluid_steps_book_the_particle_heat_at_the_steps_mean_temperature():
    """With 30 outer iterations the melting parcel's fluid steps do not converge whole and are taken in
    halves (`SolverSettings.max_halvings`): the implicit particle heat the fluid gave is then G (T_mean - T_p)
    dt at the halves' mean temperature, and the ledger closes to 1e-6 as unhalved (measured 3.5e-7); booked at
    the step's end temperature it would be off by 5.0e-6."""
    run = driver.FullRun(parcel(1.0, "solids.wax.T_initial_K=321", "numerics.fluid_max_halvings=1"), packing_cache=None)
    assert run.s.solver.settings.max_halvings == 1
    run.s.solver.settings = dataclasses.replace(run.s.solver.settings, max_outer=30)
    for _ in range(3):
        run.step()
    assert run.halved["steps"] == 3 and run.halved["sub_steps"] == 6
    assert run.max_closure["energy_J"] < 1e-6
    assert run.max_closure["mass_kg"] < 1e-6
