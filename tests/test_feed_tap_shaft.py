"""Solids feed (mass rate, placement without overlap, Rosin-Rammler sizes), the slag tap cell and the
conical shaft (cell mask against the frustum volume, DEM walls), with their refusals of bad input."""

import math
from pathlib import Path

import numpy as np
import pytest
from scipy import stats
from scipy.spatial import cKDTree

from cdmelt.fullmodel.dem.feed import (Feed, FeedClass, FeedRegion, RosinRammler, add_batch, feed_from_scene,
                                feed_step)
from cdmelt.fullmodel.dem.particles import Particles
from cdmelt.fullmodel.dem.walls import FRUSTUM, pack_walls, wall_contact_nb
from cdmelt.fullmodel.grid import Grid, Patch, cylinder_mask
from cdmelt.fullmodel.shaft import cone_diameter_m, cone_mask, frustum_volume_m3, shaft_walls
from cdmelt.fullmodel.tap import check_tap_cell, slag_tap, slag_tap_cell
from cdmelt.toolkit.errors import ConfigError
from cdmelt.toolkit.scene import load_scene

CASES = Path(__file__).resolve().parents[1] / "validation" / "cases"
TOP_DISC = FeedRegion.disc((0.0, 0.0), 0.45, 3.5, 3.9)


def gasifier_feed(region=TOP_DISC, spread=3.0, seed=0):
    return feed_from_scene(load_scene(CASES / "gasifier.toml"), region, spread=spread, seed=seed)


def max_relative_overlap(x_new, r_new, x_old, r_old):
    """Largest overlap of a new sphere with another new or an old one, over the new sphere's radius."""
    x = np.concatenate([x_new, x_old])
    r = np.concatenate([r_new, r_old])
    pairs = cKDTree(x).query_pairs(2.0 * float(r.max()), output_type="ndarray")
    pairs = pairs[pairs.min(axis=1) < len(r_new)]  # at least one of the pair is new
    if not len(pairs):
        return 0.0
    i, j = pairs[:, 0], pairs[:, 1]
    overlap = r[i] + r[j] - np.linalg.norm(x[i] - x[j], axis=1)
    return float(np.max(overlap / np.minimum(r[i], r[j])))


def test_gasifier_scene_feed_uses_table_6_1_and_section_6_3():
    feed = gasifier_feed()
    by_name = {c.name: c for c in feed.classes}
    assert [by_name[n].rate_kg_h for n in ("msw", "coal", "slag")] == [446.0, 50.0, 130.0]
    assert [by_name[n].parcel_diameter_m for n in ("msw", "coal", "slag")] == [0.07, 0.07, 0.04]
    assert (by_name["msw"].sizes.d_min_m, by_name["msw"].sizes.d_max_m) == (0.01, 0.07)
    assert (by_name["slag"].sizes.d_min_m, by_name["slag"].sizes.d_max_m) == (0.005, 0.02)
    assert all(c.T_K == 300.0 for c in feed.classes)


@pytest.mark.parametrize("steps", ["cfd_0.1s", "irregular"])
def test_mass_fed_over_1000_s_follows_the_rates(steps):
    # Thesis §6.3 rates; the region is emptied after every step (parcels removed as they fall).
    feed = gasifier_feed()
    rng = np.random.default_rng(7)
    state = feed.start()
    fed = np.zeros(len(feed.classes))
    t = 0.0
    while t < 1000.0 - 1e-9:
        dt = 0.1 if steps == "cfd_0.1s" else float(rng.uniform(0.01, 0.3))
        dt = min(dt, 1000.0 - t)
        state, batch = feed_step(feed, state, np.zeros((0, 3)), np.zeros(0), dt)
        for c_i, c in enumerate(feed.classes):
            fed[c_i] += batch.mass_kg[batch.cls == c.cls].sum()
        t += dt
    assert state.time_s == pytest.approx(1000.0, rel=1e-12)
    for c_i, c in enumerate(feed.classes):
        target = c.rate_kg_h * 1000.0 / 3600.0
        assert abs(fed[c_i] - target) / target < 0.01
        # the accumulator's own claim: within half a parcel of the rate (coal: half a parcel is 0.52 % of 1000 s)
        assert abs(target - fed[c_i]) <= 0.5 * c.parcel_mass_kg * (1 + 1e-9)
        assert target - fed[c_i] == pytest.approx(state.owed_kg[c_i], rel=1e-6, abs=1e-9)


def test_parcels_do_not_overlap_each_other_or_a_falling_bed():
    # Parcels already there fall slowly through the region (0.02 m/s) and leave at its bottom, so each
    # step's new parcels must find room between the old ones.
    feed = gasifier_feed()
    state = feed.start()
    x_old, r_old = np.zeros((0, 3)), np.zeros(0)
    worst, inserted = 0.0, 0
    for _ in range(400):
        state, batch = feed_step(feed, state, x_old, r_old, 0.5)
        if len(batch.d_m):
            worst = max(worst, max_relative_overlap(batch.x_m, batch.radius_m, x_old, r_old))
            inserted += len(batch.d_m)
            dist = np.hypot(batch.x_m[:, 0], batch.x_m[:, 1]) + batch.radius_m
            assert np.all(dist <= 0.45 + 1e-12)
            assert np.all(batch.x_m[:, 2] - batch.radius_m >= 3.5 - 1e-12)
            assert np.all(batch.x_m[:, 2] + batch.radius_m <= 3.9 + 1e-12)
        x_old = np.concatenate([x_old, batch.x_m])
        r_old = np.concatenate([r_old, batch.radius_m])
        x_old[:, 2] -= 0.02 * 0.5
        keep = x_old[:, 2] > 3.3
        x_old, r_old = x_old[keep], r_old[keep]
    assert inserted > 300 and len(r_old) > 30
    assert worst <= 0.01


def test_parcels_clear_a_dense_existing_layer():
    # A region half filled with a square lattice of touching 0.06 m spheres; one step inserts 40 parcels.
    a = 0.06
    g = np.arange(0.03, 0.6, a)
    x_old = np.array([(x, y, z) for x in g for y in g for z in (0.03, 0.09)])
    r_old = np.full(len(x_old), 0.5 * a)
    region = FeedRegion.box((0.0, 0.0, 0.0), (0.6, 0.6, 0.4))
    cls = FeedClass("slag", 0, 40 * 3600.0 * 0.0737227, 0.04, RosinRammler(0.005, 0.02), 2200.0)
    state, batch = feed_step(Feed((cls,), region, seed=3), Feed((cls,), region).start(), x_old, r_old, 1.0)
    assert len(batch.d_m) == 39 or len(batch.d_m) == 40
    assert max_relative_overlap(batch.x_m, batch.radius_m, x_old, r_old) <= 0.01
    assert np.all(batch.x_m[:, 2] > 0.12 - 1e-12)  # the two full layers leave no room below their top


def test_a_too_full_region_is_refused_by_name():
    region = FeedRegion.box((0.0, 0.0, 0.0), (0.15, 0.15, 0.15))
    cls = FeedClass("coal", 0, 1e5, 0.07, RosinRammler(0.06, 0.07), 800.0)
    with pytest.raises(ConfigError, match="too full"):
        feed_step(Feed((cls,), region), Feed((cls,), region).start(), np.zeros((0, 3)), np.zeros(0), 1.0)


def test_feed_step_is_pure():
    feed = gasifier_feed(seed=5)
    state = feed.start()._replace(owed_kg=np.array([0.5, 0.5, 0.5]))
    owed_before = state.owed_kg.copy()
    a = feed_step(feed, state, np.zeros((0, 3)), np.zeros(0), 2.0)
    b = feed_step(feed, state, np.zeros((0, 3)), np.zeros(0), 2.0)
    assert np.array_equal(state.owed_kg, owed_before)
    assert all(np.array_equal(u, v) for u, v in zip(a[1], b[1])) and len(a[1].d_m) > 0


def test_batch_enters_particles_with_its_parcel_size_mass_and_temperature():
    feed = gasifier_feed()
    state, batch = feed_step(feed, feed.start(), np.zeros((0, 3)), np.zeros(0), 30.0)
    p = Particles()
    add_batch(p, batch)
    assert len(p) == len(batch.d_m) > 0
    assert np.allclose(p.radius_m, batch.radius_m, rtol=1e-12)
    assert np.allclose(p.mass_kg, batch.mass_kg, rtol=1e-12)
    assert np.array_equal(p.T_K, batch.T_K) and np.all(p.T_K == 300.0)
    d_pa = {c.cls: c.parcel_diameter_m for c in feed.classes}
    assert np.allclose(2.0 * p.radius_m, [d_pa[c] for c in p.cls], rtol=1e-12)


def test_constituent_sizes_follow_the_truncated_rosin_rammler_cdf():
    law = RosinRammler(0.01, 0.07, spread=3.0)
    d = law.sample(np.random.default_rng(11), 20000)
    assert d.min() >= 0.01 and d.max() <= 0.07
    assert stats.kstest(d, law.cdf).pvalue > 0.01
    # the test can fail: the same sizes are far from a law of another spread
    assert stats.kstest(d, RosinRammler(0.01, 0.07, spread=1.5).cdf).pvalue < 1e-6
    u = np.array([0.1, 0.25, 0.5, 0.75, 0.9])
    assert np.allclose(law.cdf(law.quantile(u)), u, atol=1e-12)
    assert np.allclose(np.quantile(d, u), law.quantile(u), rtol=0.02)
    # and the sizes the feed draws, over 1000 s of MSW (about 1200 parcels)
    feed = gasifier_feed(seed=2)
    msw = next(c for c in feed.classes if c.name == "msw")
    state, sizes = feed.start(), []
    for _ in range(1000):
        state, batch = feed_step(feed, state, np.zeros((0, 3)), np.zeros(0), 1.0)
        sizes.append(batch.d_m[batch.cls == msw.cls])
    sizes = np.concatenate(sizes)
    assert len(sizes) > 1000
    assert stats.kstest(sizes, msw.sizes.cdf).pvalue > 0.01


def test_bad_feed_input_is_refused_naming_key_value_and_range():
    with pytest.raises(ConfigError, match=r"rate_kg_h = -1\.0 is outside the allowed range \[0"):
        FeedClass("msw", 0, -1.0, 0.07, RosinRammler(0.01, 0.07), 576.0)
    with pytest.raises(ConfigError, match=r"spread = -2\.0 is outside the allowed range"):
        RosinRammler(0.01, 0.07, spread=-2.0)
    with pytest.raises(ConfigError, match="parcel_diameter_m = 0.05 is outside the allowed range"):
        FeedClass("msw", 0, 1.0, 0.05, RosinRammler(0.01, 0.07), 576.0)
    with pytest.raises(ConfigError, match=r"feed region z = \[3\.5, 4\.2\] m is outside the domain's allowed range "
                                          r"\[0\.0, 4\.0\] m"):
        FeedRegion.disc((0.0, 0.0), 0.45, 3.5, 4.2).check_inside((-0.7, -0.7, 0.0), (0.7, 0.7, 4.0))
    with pytest.raises(ConfigError, match=r"feed region x = \[-0\.9, -0\.1\] m is outside"):
        FeedRegion.box((-0.9, -0.3, 3.5), (-0.1, 0.3, 3.9)).check_inside((-0.7, -0.7, 0.0), (0.7, 0.7, 4.0))
    r_shaft = lambda z: 0.5 * float(cone_diameter_m(z, 1.0, 1.4, 0.0, 4.0))  # noqa: E731
    with pytest.raises(ConfigError, match="outside the shaft's allowed range"):
        FeedRegion.disc((0.0, 0.0), 0.69, 3.5, 3.9).check_inside((-0.7, -0.7, 0.0), (0.7, 0.7, 4.0), r_shaft)
    with pytest.raises(ConfigError, match=r"feed region radius = 0\.7\d* m is outside the shaft's allowed range"):
        FeedRegion.disc((0.3, 0.0), 0.4, 3.5, 3.9).check_inside((-0.7, -0.7, 0.0), (0.7, 0.7, 4.0), r_shaft)
    TOP_DISC.check_inside((-0.7, -0.7, 0.0), (0.7, 0.7, 4.0), r_shaft)  # the test region itself fits
    # the gasifier scene's shaft (1.0 to 1.4 m over 4 m): a disc reaching beyond the mantle near the top
    with pytest.raises(ConfigError, match="outside the shaft's allowed range"):
        gasifier_feed(FeedRegion.disc((0.0, 0.0), 0.69, 3.0, 3.9))
    with pytest.raises(ConfigError, match=r"feed region z = \[3\.8, 4\.3\] m is outside"):
        gasifier_feed(FeedRegion.disc((0.0, 0.0), 0.45, 3.8, 4.3))
    with pytest.raises(ConfigError, match="does not fit the feed region"):
        Feed((FeedClass("coal", 0, 1.0, 0.07, RosinRammler(0.06, 0.07), 800.0),),
             FeedRegion.box((0, 0, 0), (1.0, 1.0, 0.05)))


# ------------------------------------------------------------------ conical shaft

def test_cone_mask_volume_converges_to_the_frustum_volume():
    # The mask's volume error of one grid jumps with how the circle meets the cells (lattice-point
    # counting); its RMS over 16 random sub-cell positions of the axis converges smoothly.
    exact = frustum_volume_m3(1.0, 1.4, 4.0)
    offsets = np.random.default_rng(1).uniform(-0.5, 0.5, size=(16, 2))
    h, rms = [], []
    for n in (8, 16, 32, 64, 128):
        grid = Grid((n, n, 2 * n), (1.6, 1.6, 4.0), (-0.8, -0.8, 0.0))
        err = [((~cone_mask(grid, 1.0, 1.4, center_m=tuple(o * grid.h[:2]))).sum() * grid.cell_volume_m3 - exact)
               / exact for o in offsets]
        h.append(grid.h[0])
        rms.append(math.sqrt(np.mean(np.square(err))))
    order = np.polyfit(np.log(h), np.log(rms), 1)[0]
    assert order > 1.5  # measured 2.18
    assert rms[-1] < 5e-5 and all(b < a for a, b in zip(rms, rms[1:]))


def test_cone_of_equal_diameters_is_the_cylinder_mask():
    grid = Grid((20, 20, 6), (1.0, 1.0, 2.0), (-0.5, -0.5, 0.0))
    assert np.array_equal(cone_mask(grid, 0.8, 0.8), cylinder_mask(grid, 0.8))


def test_cone_mask_widens_upwards_and_matches_its_dem_wall():
    grid = Grid((28, 28, 40), (1.4, 1.4, 4.0), (-0.7, -0.7, 0.0))
    mask = cone_mask(grid, 1.0, 1.4)
    fluid_per_layer = (~mask).sum(axis=(0, 1))
    assert np.all(np.diff(fluid_per_layer) >= 0) and fluid_per_layer[-1] > fluid_per_layer[0]
    walls = shaft_walls(1.0, 1.4, 4.0, top_m=5.0)
    kinds, params = pack_walls(walls)
    assert kinds[1] == FRUSTUM
    assert params[1, 5] == pytest.approx(0.5 * float(cone_diameter_m(5.0, 1.0, 1.4, 0.0, 4.0)))
    # a sphere of radius 0.02 whose centre is 0.01 inside the mantle at z = 2 overlaps it by 0.01 (to slope)
    r_wall = 0.5 * float(cone_diameter_m(2.0, 1.0, 1.4, 0.0, 4.0))
    overlap, nx, ny, nz = wall_contact_nb(kinds[1], params[1], r_wall - 0.01, 0.0, 2.0, 0.02)
    slope = math.cos(math.atan(0.2 / 4.0))
    assert overlap == pytest.approx(0.02 - 0.01 * slope, rel=1e-12) and nx > 0


def test_bad_cone_input_is_refused_naming_key_value_and_range():
    grid = Grid((10, 10, 10), (1.4, 1.4, 4.0), (-0.7, -0.7, 0.0))
    with pytest.raises(ConfigError, match=r"cone d_bottom_m = -1\.0 is outside the allowed range \(0, inf\)"):
        cone_mask(grid, -1.0, 1.4)
    with pytest.raises(ConfigError, match=r"cone d_top_m = -0\.2 is outside the allowed range"):
        shaft_walls(1.0, -0.2, 4.0)
    with pytest.raises(ConfigError, match="outside the grid's allowed range"):
        cone_mask(grid, 1.0, 1.6)
    with pytest.raises(ConfigError, match="crosses zero"):
        cone_mask(grid, 1.0, 0.5, height_m=1.5)


# ------------------------------------------------------------------ slag tap

def test_tap_on_a_box_wall_is_the_one_cell_at_that_height():
    grid = Grid((6, 8, 10), (0.6, 0.8, 1.0))
    outlet = slag_tap(grid, "x+", 0.05)
    assert outlet.cells.sum() == 1 and outlet.cells[5, 4, 0] and outlet.phase == "liquid"
    assert slag_tap_cell(grid, "y-", 0.25, lateral_m=0.12) == (1, 0, 2)


def test_tap_on_a_cone_wall_is_a_fluid_cell_next_to_the_mask():
    grid = Grid((14, 14, 20), (1.4, 1.4, 4.0), (-0.7, -0.7, 0.0))
    grid.solid_mask = cone_mask(grid, 1.0, 1.4)
    for side in ("x-", "x+", "y-", "y+"):
        i, j, k = slag_tap_cell(grid, side, 0.1)
        assert k == 0 and not grid.solid_mask[i, j, k]
        axis, step = (0 if side[0] == "x" else 1), (-1 if side[1] == "-" else 1)
        nb = [i, j, k]
        nb[axis] += step
        assert grid.solid_mask[tuple(nb)]


def test_bad_tap_input_is_refused_naming_key_value_and_range():
    grid = Grid((6, 8, 10), (0.6, 0.8, 1.0), patches={"x-": Patch("inlet", velocity_m_s=0.1)})
    with pytest.raises(ConfigError, match=r"tap height_m = -0\.1 is outside the allowed range \[0, 1\.0\)"):
        slag_tap(grid, "x+", -0.1)
    with pytest.raises(ConfigError, match=r"tap height_m = 1\.2 is outside"):
        slag_tap(grid, "x+", 1.2)
    with pytest.raises(ConfigError, match="tap side = 'z-'; allowed"):
        slag_tap(grid, "z-", 0.1)
    with pytest.raises(ConfigError, match="tap lateral_m = 2.0 is outside the wall's allowed range"):
        slag_tap(grid, "x+", 0.1, lateral_m=2.0)
    with pytest.raises(ConfigError, match="is not on the x- wall: its neighbour towards x- is a inlet"):
        slag_tap(grid, "x-", 0.1)
    with pytest.raises(ConfigError, match="is not on the x\\+ wall: its neighbour towards x\\+ is a fluid cell"):
        check_tap_cell(grid, "x+", (2, 3, 0))
    with pytest.raises(ConfigError, match="outside the grid's allowed range"):
        check_tap_cell(grid, "x+", (6, 3, 0))
    grid.solid_mask[5, 3, 0] = True
    with pytest.raises(ConfigError, match=r"tap cell = \(5, 3, 0\) is not a fluid cell"):
        check_tap_cell(grid, "x+", (5, 3, 0))


def test_feeding_a_dem_shaft_keeps_parcels_apart_and_the_mass_counted():
    # Coal (Table 6.1 sizes, 10 t/h so that 1.5 s feed enough) every 0.05 s into a DEM run in the conical
    # shaft; the parcels fall onto the floor. Each batch is placed clear of the engine's particles, and the
    # engine holds the fed mass. One class keeps the constituent masses within 1.6x, so one spring gives
    # every collision 20-40 steps.
    from cdmelt.fullmodel.dem.engine import Engine
    from cdmelt.fullmodel.dem.forces import PairTable

    coal = next(c for c in gasifier_feed().classes if c.name == "coal")
    feed = Feed((FeedClass("coal", 0, 1e4, coal.parcel_diameter_m, coal.sizes, coal.density_kg_m3, coal.T_K),),
                FeedRegion.disc((0.0, 0.0), 0.45, 0.5, 0.8))
    table = PairTable(1)
    table.set(0, 0, 1e4, restitution=0.5, friction=0.3)
    table.set(0, table.wall, 1e4, restitution=0.5, friction=0.3)
    engine = Engine(Particles(), table, 2e-4, walls=shaft_walls(1.0, 1.4, 4.0), skin_m=0.03)
    state, fed_kg, worst = feed.start(), 0.0, 0.0
    for _ in range(30):
        state, batch = feed_step(feed, state, engine.p.x, engine.p.radius_m, 0.05)
        if len(batch.d_m):
            worst = max(worst, max_relative_overlap(batch.x_m, batch.radius_m, engine.p.x, engine.p.radius_m))
        add_batch(engine, batch)
        fed_kg += batch.mass_kg.sum()
        engine.run(250)
    p = engine.p
    assert len(p) > 20 and worst <= 0.01
    assert p.mass_kg.sum() == pytest.approx(fed_kg, rel=1e-12)
    assert fed_kg == pytest.approx(1e4 / 3600.0 * 1.5 - state.owed_kg[0], rel=1e-9)
    assert np.all(p.x[:, 2] > 0.0) and np.all(np.hypot(p.x[:, 0], p.x[:, 1]) < 0.5 + 0.2 * 0.8 / 4.0)


def test_slag_drains_through_the_tap_cell_only():
    # A 0.2 m pool of liquid slag (alpha 0.1) in a box with a gas outlet on top; the tap on the x- wall
    # at the bottom empties its cell every step. What the pool loses is what the tap reports, and more
    # than the tap cell held: the pool flows towards it.
    from cdmelt.fullmodel.fluids import Coupling, FlowState, FluidPhase, FluidSolver, SolverSettings
    from cdmelt.fullmodel.fluids.interphase import PhasePair, gas_liquid_drag, gas_liquid_heat
    from cdmelt.fullmodel.fluids.solver import phase_inventory
    from cdmelt.toolkit.materials import fluid

    air = fluid("air_table_5_1")
    gas = FluidPhase("air", air.density_kg_m3, air.viscosity_Pa_s, air.cp_J_kgK, air.conductivity_W_mK)
    slag = FluidPhase("slag", 2200.0, 25.0, 1000.0, 1.0)  # the gasifier scene's ASSUMED melt density, viscosity
    grid = Grid((4, 4, 6), (0.4, 0.4, 0.6), patches={"z+": Patch("outlet", T_K=1600.0)})
    tap = slag_tap(grid, "x-", 0.05, phase="slag")
    solver = FluidSolver(grid, SolverSettings(gravity_m_s2=(0.0, 0.0, -9.81), tol=1e-10),
                         pairs=[PhasePair(0, 1, gas_liquid_drag(0, 1), gas_liquid_heat(0, 1))], outlets=[tap])
    alpha_l = np.broadcast_to(np.where(grid.centers_m(2) < 0.2, 0.1, 0.0)[None, None, :], grid.shape).copy()
    state = FlowState.at_rest(grid, [gas, slag], [1.0 - alpha_l, alpha_l], 1600.0)
    m0 = phase_inventory(grid, state, 1)[0]
    out = 0.0
    for _ in range(3):
        out += solver.step(state, [Coupling.none(grid), Coupling.none(grid)], 0.05).phases["slag"].mass_out_kg
    assert m0 - phase_inventory(grid, state, 1)[0] == pytest.approx(out, rel=1e-9)
    assert out > 1.2 * 2200.0 * 0.1 * grid.cell_volume_m3
    assert np.all(state.fields[1].alpha[tap.cells] < 1e-9)
