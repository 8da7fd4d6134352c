"""DEM engine: energy conservation, resting overlap, threads, neighbour list, walls,
divergence errors, particle edits."""

import math

import numba
import numpy as np
import pytest

from cdmelt.fullmodel.dem import Cylinder, Engine, Frustum, PairTable, Particles, Plane
from cdmelt.fullmodel.dem.neighbours import build_pairs, cell_grid, cell_sort, max_cutoff, pairs_brute_force
from cdmelt.fullmodel.dem.walls import FRUSTUM, pack_walls, wall_contact_nb
from cdmelt.toolkit import contact as c
from cdmelt.toolkit.errors import ConfigError, SolverDivergedError

D, RHO = 0.01, 2500.0
M = RHO * math.pi * D**3 / 6.0


def _table(k, eta, mu=0.3, n_classes=1):
    t = PairTable(n_classes)
    for a in range(n_classes):
        for b in list(range(n_classes)) + [t.wall]:
            t.set(a, b, k, eta, friction=mu)
    return t


def _box(length):
    return [Plane((0, 0, 0), (0, 0, 1)), Plane((0, 0, length), (0, 0, -1)), Plane((0, 0, 0), (1, 0, 0)),
            Plane((length, 0, 0), (-1, 0, 0)), Plane((0, 0, 0), (0, 1, 0)), Plane((0, length, 0), (0, -1, 0))]


def _cloud(n, radius, height, rng, d=(0.008, 0.012)):
    """n spheres at rest on a lattice in a cylinder, sizes drawn from d."""
    from cdmelt.fullmodel.dem.packing import lattice_insertion
    diam = rng.uniform(*d, n)
    x = lattice_insertion(diam, radius, 0.0, rng)
    p = Particles()
    p.add(x, diam, RHO, 0, v_m_s=rng.uniform(-0.2, 0.2, (n, 3)))
    return p


def test_elastic_frictionless_energy_conserved_over_1e4_steps():
    # 27 spheres in a closed box with gravity, eta = 1, mu = 0; 1000 steps per
    # collision: total energy (kinetic + gravitational + springs) within 1e-6
    # relative at every 10th step over 10^4 steps, while contacts happen.
    numba.set_num_threads(1)
    rng = np.random.default_rng(1)
    k = 1e4
    dt = float(c.collision_time_s(k, M / 2, 1.0)) / 1000
    p = Particles()
    x = np.array([[0.006 + 0.012 * i, 0.006 + 0.012 * j, 0.006 + 0.012 * q]
                  for i in range(3) for j in range(3) for q in range(3)])
    p.add(x, D, RHO, 0, v_m_s=rng.uniform(-0.5, 0.5, (27, 3)))
    e = Engine(p, _table(k, 1.0, 0.0), dt, walls=_box(0.036))
    e0 = e.energy()["total_J"]
    worst, contacts = 0.0, 0
    for _ in range(1000):
        e.run(10)
        worst = max(worst, abs(e.energy()["total_J"] - e0) / e0)
        contacts += len(e.contacts()[0])
    assert contacts > 500
    assert worst < 1e-6


@pytest.mark.parametrize("n_p, rho_fluid", [(1.0, 0.0), (4.47, 0.0), (1.0, 1000.0)])
def test_resting_particle_overlap_is_mg_over_k(n_p, rho_fluid):
    # At rest on a floor, K_eff delta = m_eff g. Sakai: K_eff = N_p K and the parcel
    # weighs N_p m, so delta = m g / K for a parcel too (thesis §5.3); buoyancy
    # (Eq. 16): m g (1 - rho_f / rho).
    numba.set_num_threads(1)
    k = 2000.0
    p = Particles()
    p.add([[0.0, 0.0, 0.02]], D, RHO, 0, n_p=n_p)
    p.rho_fluid_kg_m3[:] = rho_fluid
    e = Engine(p, _table(k, 0.3), 2e-5, walls=[Plane((0, 0, 0), (0, 0, 1))])
    e.run(50000)
    overlap = p.radius_m[0] - p.x[0, 2]
    expected = M * 9.81 * (1 - rho_fluid / RHO) / k   # = 1.284e-5 m for rho_f = 0
    assert overlap == pytest.approx(expected, rel=1e-6)
    assert abs(p.v[0, 2]) < 1e-9


@pytest.mark.parametrize("law", ["coulomb", "history"])
def test_one_and_two_threads_bitwise_identical(law):
    if numba.config.NUMBA_NUM_THREADS < 2:
        pytest.skip("numba has one thread")
    runs = []
    for threads in (1, 2):
        numba.set_num_threads(threads)
        p = _cloud(300, 0.05, 0.3, np.random.default_rng(3))
        e = Engine(p, _table(2000.0, 0.5), 5e-5, walls=[Plane((0, 0, 0), (0, 0, 1)), Cylinder(0.05, 0, 1)],
                   tangential=law, rotation=law == "history", parallel_min_particles=1)
        e.run(1500)
        runs.append((p.pid.copy(), p.x.copy(), p.v.copy(), p.omega.copy(), e.rebuild_count))
    numba.set_num_threads(1)
    (pid1, x1, v1, w1, b1), (pid2, x2, v2, w2, b2) = runs
    assert b1 == b2 and b1 > 1   # the list was rebuilt (and particles re-sorted) meanwhile
    assert np.array_equal(pid1, pid2) and np.array_equal(x1, x2) and np.array_equal(v1, v2)
    assert np.array_equal(w1, w2)


def test_neighbour_list_matches_brute_force():
    rng = np.random.default_rng(7)
    n = 600
    x = rng.uniform(0, 0.2, (n, 3))
    radius = rng.uniform(0.002, 0.008, n)
    skin = 0.003
    lo, edge, dims = cell_grid(x, max_cutoff(radius, skin))
    cell, order, start = cell_sort(x, lo, edge, dims)
    pi, pj = build_pairs(x, radius, skin, cell, order, start, dims)
    assert set(zip(pi.tolist(), pj.tolist())) == pairs_brute_force(x, radius, skin)
    assert len(pi) > 100


def test_history_carried_through_rebuilds_and_reordering():
    # A settling heap with the history law and rotation: a tiny skin (a rebuild and
    # re-sort nearly every step) and a skin too big to ever need one give the same
    # motion, up to the order of force summation (round-off).
    numba.set_num_threads(1)
    results = []
    for skin in (1e-5, 0.02):
        p = _cloud(150, 0.04, 0.2, np.random.default_rng(5))
        e = Engine(p, _table(2000.0, 0.5), 5e-5, walls=[Plane((0, 0, 0), (0, 0, 1)), Cylinder(0.04, 0, 1)],
                   tangential="history", rotation=True, skin_m=skin)
        e.run(800)
        order = np.argsort(p.pid)
        results.append((p.x[order].copy(), e.rebuild_count, np.abs(e.hist).max()))
    (x_small, builds_small, h_small), (x_big, builds_big, _) = results
    assert builds_small > 100 and builds_big < 5
    assert h_small > 0
    assert np.abs(x_small - x_big).max() < 1e-9


def test_cylinder_contains_particles():
    numba.set_num_threads(1)
    rng = np.random.default_rng(11)
    p = _cloud(200, 0.04, 0.2, rng)
    p.v[:] = rng.uniform(-1.0, 1.0, p.v.shape)
    e = Engine(p, _table(5000.0, 0.8), 2e-5, walls=[Plane((0, 0, 0), (0, 0, 1)), Cylinder(0.04, 0, 1)])
    worst = 0.0
    for _ in range(40):
        e.run(50)
        rho = np.hypot(p.x[:, 0], p.x[:, 1])
        worst = max(worst, float(np.max((rho + p.radius_m - 0.04) / p.radius_m)))
    # the wall pushes back: overlaps stay a small fraction of a radius, nobody escapes
    assert 0.0 < worst < 0.3
    assert np.all(p.x[:, 2] > 0)


def test_frustum_distance_and_normal_by_hand():
    # Cone from r = 0.1 at z = 0 to r = 0.2 at z = 0.1 (45 degrees). Point (0.1, 0, 0.05):
    # wall at rho = 0.15 there; distance to the line rho - z = 0.1 is |0.1 - 0.05 - 0.1| / sqrt(2)
    # = 0.035355 m; normal towards the wall (1, 0, -1) / sqrt(2).
    params = pack_walls([Frustum(0.1, 0.2, 0.0, 0.1)])[1][0]
    assert list(params[:6]) == [0.0, 0.0, 0.0, 0.1, 0.1, 0.2]
    overlap, nx, ny, nz = wall_contact_nb(FRUSTUM, params, 0.1, 0.0, 0.05, 0.04)
    assert overlap == pytest.approx(0.04 - 0.05 / math.sqrt(2), rel=1e-12)
    assert (nx, ny, nz) == pytest.approx((1 / math.sqrt(2), 0.0, -1 / math.sqrt(2)), rel=1e-12)
    # beyond the open top face: no contact
    assert wall_contact_nb(FRUSTUM, params, 0.2, 0.0, 0.2, 0.04)[0] == 0.0


def test_particles_rest_in_a_hopper():
    numba.set_num_threads(1)
    rng = np.random.default_rng(2)
    p = _cloud(60, 0.012, 0.1, rng)
    p.x[:, 2] += 0.1
    p.v[:] = 0
    e = Engine(p, _table(3000.0, 0.3), 5e-5, walls=[Frustum(0.003, 0.053, 0.0, 0.5)])
    e.run(20000)
    rho = np.hypot(p.x[:, 0], p.x[:, 1])
    r_wall = 0.003 + 0.05 * p.x[:, 2] / 0.5
    assert np.all(rho < r_wall)
    assert np.all(p.x[:, 2] > 0.0)   # the 6 mm outlet holds back spheres of 8-12 mm
    # come to rest: pure Coulomb friction (Eq. 26) chatters, so only to 1e-3 of the
    # energy of lifting the heap by one diameter
    assert e.kinetic_energy_J() < 1e-3 * float(np.sum(p.mass_kg)) * 9.81 * D


def test_too_long_step_stops_with_pair_and_step_before_nan():
    numba.set_num_threads(1)
    k = 1e5
    t_coll = float(c.collision_time_s(k, M / 2, 0.6))
    p = _cloud(100, 0.03, 0.1, np.random.default_rng(4))
    e = Engine(p, _table(k, 0.6), 2.5 * t_coll, walls=[Plane((0, 0, 0), (0, 0, 1)), Cylinder(0.03, 0, 1)])
    with pytest.raises(SolverDivergedError, match=r"DEM step \d+ .*pid \d+.*steps of dt_s") as err:
        e.run(20000)
    assert np.all(np.isfinite(p.x)) and np.all(np.isfinite(p.v))
    assert "collision time" in str(err.value)


def test_remove_shrink_add_and_domain_exit():
    numba.set_num_threads(1)
    p = Particles()
    p.add([[0, 0, 0.1], [0.05, 0, 0.1], [0.1, 0, 0.1]], D, RHO, 0)
    e = Engine(p, _table(1000.0, 0.5), 1e-4, domain=((-1, -1, -0.5), (1, 1, 1)))
    e.remove(p.pid == 1)
    assert sorted(p.pid.tolist()) == [0, 2] and e.removed_count == 1
    assert e.removed_mass_kg == pytest.approx(M)
    p.shrink(p.index_of(np.array([0])), 0.005)
    assert p.mass_kg[p.index_of(np.array([0]))[0]] == pytest.approx(M / 8)
    with pytest.raises(ConfigError):
        p.shrink(np.array([0]), 0.02)
    new = e.add([[0.3, 0, 0.2]], D, RHO, 0)
    assert new.tolist() == [3]
    e.run(5000)   # 0.5 s of free fall: z = 0.1 - 1.23 m, out of the domain
    assert len(p) == 0 and e.removed_count == 4


def test_missing_pair_constants_are_refused():
    t = PairTable(2)
    t.set(0, 0, 1000.0, 0.5)
    t.set(0, t.wall, 1000.0, 0.5)
    p = Particles()
    p.add([[0, 0, 0], [0.1, 0, 0]], D, RHO, [0, 1])
    with pytest.raises(ConfigError, match="class 1"):
        Engine(p, t, 1e-4)


def test_stability_map_points():
    # Two points of the map (fullmodel.dem.stability): at the thesis's 15 steps per
    # collision a heap keeps energy control and a head-on collision for eta = 0.6 is
    # off by at most the 4.8 % of toolkit.contact's table; at 1.2 steps the heap run
    # stops with SolverDivergedError before any NaN.
    from cdmelt.fullmodel.dem import stability as st
    numba.set_num_threads(1)
    err = st.head_on_restitution(0.6, 15.0) / 0.6 - 1.0
    assert np.abs(err).max() == pytest.approx(0.0482, abs=0.002)
    heap = st.settled_heap(0.6)
    stopped, ke, _ = st.heap_run(heap, 0.6, 15.0, n_steps=1000)
    assert stopped is None and ke < 1e-3
    stopped, ke, msg = st.heap_run(heap, 0.6, 1.2, n_steps=1000)
    assert stopped is not None and "DEM step" in msg
