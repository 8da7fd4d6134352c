"""The thesis's assumptions lifted in the full model, each behind its switch: the melt's pressure force on the
particles (physics.liquid_buoyancy), liquid-solid heat (physics.liquid_solid_heat) and contact conduction
(physics.contact_conduction).

Small cases: the fixed wax parcel of tests/test_fullmodel_three_fluid.py (3 x 1 x 10 cells of 30 mm) and the
12-sphere floating ice bed of tests/test_fullmodel_driver.py.
"""

from pathlib import Path

import numpy as np
import pytest

from cdmelt.fullmodel import driver
from cdmelt.fullmodel.coupling.liquid_forces import pressure_gradient_Pa_m
from cdmelt.fullmodel.heat_sources import fold, split
from cdmelt.fullmodel.setup import build_grid
from cdmelt.toolkit.errors import ConfigError, ModelRangeError
from cdmelt.toolkit.scene import load_scene

CASES = Path(__file__).resolve().parents[1] / "validation" / "cases"
BOX = ["geometry.shape=box", "geometry.size_m=[0.09,0.03,0.3]", "geometry.flow_axis=z", "grid.cell_size_m=0.03",
       "grid.kernel=cell", "scene.model=full", "numerics.t_end_s=100", "dem.dt_s=1e-3",
       "solids.wax.position_m=[0.045,0.015,0.165]"]
BED = ["solids.ice.count=12", "numerics.output_interval_s=0.2", "grid.kernel=gaussian"]
G = 9.81


def parcel(*more):
    return load_scene(CASES / "wax_parcel.toml", BOX + ["numerics.dt_s=1.0", *more])


def bed(t_end, *more):
    return load_scene(CASES / "ice_bed_floating.toml", BED + [f"numerics.t_end_s={t_end}", *more])


@pytest.fixture(scope="module")
def cache(tmp_path_factory):
    return tmp_path_factory.mktemp("packings")


def energy_residual(run) -> float:
    """|closure error - the fluid scheme's own energy defect| over the ledger's scale (`Ledger.closure`)."""
    c = run.ledger.closure("energy_J")
    gross = sum(acc["gross"]["energy_J"] for acc in run.ledger.flows.values())
    scale = max(abs(run.ledger.initial["energy_J"]), abs(run.ledger.stored("energy_J")), gross)
    return abs(c["error"] - run.defects["energy_J"]) / scale


# --------------------------------------------------------------------------- the melt's pressure force


def test_pressure_gradient_of_a_linear_field_is_exact_inside_a_masked_cylinder():
    grid = build_grid(load_scene(CASES / "wax_bed_full.toml"))
    assert not grid.fluid.all()
    x, y, z = np.meshgrid(*[(np.arange(n) + 0.5) * h for n, h in zip(grid.shape, grid.h)], indexing="ij")
    p = 3.0 * x - 2.0 * y + 7900.0 * (0.4 - z)
    p = np.where(grid.fluid, p, -1e9)            # what lies outside the cylinder must not enter
    grad = pressure_gradient_Pa_m(grid, p)[grid.fluid]
    np.testing.assert_allclose(grad, np.broadcast_to([3.0, -2.0, -7900.0], grad.shape), rtol=1e-12, atol=1e-9)


def test_a_particle_held_in_a_still_liquid_column_feels_the_liquids_buoyancy_exactly():
    """The void around the parcel all liquid, the pressure the liquid's hydrostatic rho_l g (H - z): the melt's
    force on it is rho_l g V up, the gas's buoyancy density drops to 0, so the particle's weight less its
    buoyancy is (rho_s - rho_l) g V, to round-off. In a gas-filled void nothing changes."""
    run = driver.FullRun(parcel("physics.liquid_buoyancy=true"), packing_cache=None)
    p, st, g = run.particles, run.s.state, run.s.grid
    rho_g, rho_l = st.phases[0].rho_kg_m3, st.phases[1].rho_kg_m3
    run.liquid_buoyancy.apply(run.kernel, p, st)              # gas only: the gas's buoyancy, no force
    assert np.all(p.rho_fluid_kg_m3 == rho_g) and np.all(p.F_fluid_N == 0.0)
    z = (np.arange(g.shape[2]) + 0.5) * g.h[2]
    st.p_Pa[:] = rho_l * G * (g.lengths_m[2] - z)
    st.fields[1].alpha = st.fields[0].alpha.copy()
    st.fields[0].alpha = np.zeros(g.shape)
    run.liquid_buoyancy.apply(run.kernel, p, st)
    V = p.volume_m3
    np.testing.assert_allclose(p.F_fluid_N[:, 2], rho_l * G * V, rtol=1e-13)
    np.testing.assert_allclose(p.F_fluid_N[:, :2], 0.0, atol=1e-15)
    assert np.all(p.rho_fluid_kg_m3 == 0.0)
    weight = -p.mass_kg * G * (1.0 - p.rho_fluid_kg_m3 / p.rho) + p.F_fluid_N[:, 2]
    np.testing.assert_allclose(weight, -(p.rho - rho_l) * G * V, rtol=1e-13)


def test_liquid_buoyancy_off_gives_the_runs_bit_for_bit_and_on_acts_on_the_melting_parcel():
    off = driver.FullRun(parcel("solids.wax.T_initial_K=321"), packing_cache=None)
    on = driver.FullRun(parcel("solids.wax.T_initial_K=321", "physics.liquid_buoyancy=true"), packing_cache=None)
    assert off.liquid_buoyancy is None and off.heat_sources is None
    for _ in range(2):
        off.step()
        on.step()
    # a fixed parcel: the force does not move it, the fluid runs the same
    for q in range(2):
        assert np.array_equal(on.s.state.fields[q].alpha, off.s.state.fields[q].alpha)
    assert on.s.state.fields[1].alpha.max() > 0.0
    assert np.any(on.particles.F_fluid_N != off.particles.F_fluid_N)
    assert np.all(on.particles.rho_fluid_kg_m3 < on.s.state.phases[0].rho_kg_m3)


# --------------------------------------------------------------------------- folding heat into the laws


def test_folded_heat_splits_back_into_its_sources():
    """A particle held at T0 over t takes q = G (T_e - T0) t; the split gives each source its own
    G_k (T_k - T0) t and Q_c t, summing to q."""
    G_g, T_g, G_l, T_l, Q_c = np.array([0.02, 0.05]), np.array([363.0, 340.0]), np.array([0.1, 0.0]), \
        np.array([330.0, 0.0]), np.array([0.3, -0.2])
    T0, t = np.array([321.0, 325.0]), np.array([1.0, 0.4])
    f = fold(G_g, T_g, G_l, T_l, Q_c)
    q = f.G_W_K * (f.T_e_K - T0) * t
    gas, liquid, contact = split(f, q, t)
    np.testing.assert_allclose(gas, G_g * (T_g - T0) * t, rtol=1e-12)
    np.testing.assert_allclose(liquid, G_l * (T_l - T0) * t, rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(contact, Q_c * t, rtol=1e-15)
    np.testing.assert_allclose(gas + liquid + contact, q, rtol=1e-14)


# --------------------------------------------------------------------------- liquid-solid heat


def test_liquid_solid_heat_closes_the_energy_ledger_with_a_nonzero_exchange():
    """The melting parcel with liquid-solid heat: the melt draining past it exchanges heat (implicit in the
    liquid, the laws' rest booked next step), and the energy ledger closes to 1e-8 relative beside the fluid
    scheme's own defect; the run differs from the one without."""
    off = driver.FullRun(parcel("solids.wax.T_initial_K=321"), packing_cache=None)
    run = driver.FullRun(parcel("solids.wax.T_initial_K=321", "physics.liquid_solid_heat=true"), packing_cache=None)
    for _ in range(3):
        run.step()
        off.step()
        assert energy_residual(run) < 1e-8
    exchanged = run.heat_sources.totals_J["liquid_solid"]
    assert run.liquid_G is not None and run.liquid_G.max() > 0.0
    assert abs(exchanged) > 1e-6
    assert run.particles.T_K[0] != off.particles.T_K[0]
    assert run.max_closure["energy_J"] < 1e-6 and run.max_closure["mass_kg"] < 1e-6


def test_liquid_solid_heat_needs_three_fluids_and_the_implicit_heat():
    with pytest.raises(ConfigError, match=r"physics\.particle_heat = 'explicit' with physics\.liquid_solid_heat"):
        driver.FullRun(parcel("physics.liquid_solid_heat=true", "physics.particle_heat=explicit"), packing_cache=None)
    with pytest.raises(ConfigError, match=r"physics\.liquid_solid_heat = true needs the melt as its own phase"):
        driver.FullRun(bed(0.2, "physics.liquid_solid_heat=true"), packing_cache=None)


# --------------------------------------------------------------------------- contact conduction


def test_contact_conduction_between_particles_keeps_the_ledger_closed(cache):
    """60 floating ice spheres (some touching) with a spread of temperatures, all below the melting point,
    and adiabatic walls: the pairs conduct (the summed magnitudes are well above round-off) but add nothing
    net, and the ledger closes to 1e-8."""
    run = driver.FullRun(bed(0.4, "physics.contact_conduction=true", "solids.ice.count=60"), packing_cache=cache)
    p = run.particles
    p.T_K[:] = np.linspace(250.0, 270.0, len(p))
    run.ledger.open(run.stores())
    for _ in range(3):
        run.step()
    tot = run.heat_sources.totals_J
    assert tot["contact_gross"] > 1e-3
    assert abs(tot["contact"]) < 1e-12 * tot["contact_gross"]
    assert run.ledger.flows["wall_conduction"]["energy_J"] == 0.0
    assert run.ledger.closure("energy_J")["relative_error"] < 1e-8
    # the explicit contact heat refuses a step beyond the particles' heat capacity
    run.heat_sources.dt_s = 1e7
    with pytest.raises(ModelRangeError, match=r"physics\.contact_conduction: particle \d+ .* allowed < 1"):
        run.heat_sources.contact_W(run.s.engine, run.particles)


def test_small_bed_run_with_wall_conduction_on_and_off(tmp_path, cache):
    """The floating ice bed against walls at 299.15 K (the water's inlet temperature) conducting 2 W/(m K): the
    walls' heat is the ledger's boundary flow, the ledger closes to 1e-8, and the ice ends warmer (or melts
    more) than with conduction off; off, the summary has no such flow."""
    runs = {}
    for name, more in (("off", []), ("on", ["physics.contact_conduction=true", "physics.wall_conductivity_W_mK=2.0"])):
        runs[name] = driver.run_scene(bed(0.4, "solids.ice.T_initial_K=272.5", *more), tmp_path / name,
                                      progress=False, packing_cache=cache)
    on, off = runs["on"], runs["off"]
    assert "wall_conduction" not in off["ledger"]["flows"]
    wall = on["ledger"]["flows"]["wall_conduction"]["energy_J"]
    assert wall > 0.0
    for q in ("mass_kg", "energy_J"):
        assert on["ledger"]["max_relative_error"][q] < 1e-8
    heat = {k: r["ledger"]["stored"]["particles"]["energy_J"] for k, r in runs.items()}
    assert heat["on"] > heat["off"]
    assert on["metrics"]["packed_bed_mass_final_kg"] < off["metrics"]["packed_bed_mass_final_kg"]
