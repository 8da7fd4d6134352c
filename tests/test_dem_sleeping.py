"""DEM sleeping mode (fullmodel.dem.sleeping): off by default and bitwise the plain engine when off, a
settled bed asleep stays where the awake one does, waking creates no energy, melting and impacts wake."""

import copy
import hashlib
import math

import numba
import numpy as np
import pytest

from cdmelt.fullmodel.dem import Cylinder, Engine, PairTable, Particles, Plane, Sleeping
from cdmelt.fullmodel.dem.packing import lattice_insertion
from cdmelt.fullmodel.dem.sleeping import sleeping_from_scene
from cdmelt.toolkit.errors import ConfigError

R_CYL = 0.04                 # column radius [m]
DT = 1e-4                    # DEM step [s]; 8 mm glass, K = 2000 N/m: about 13 steps per collision
RHO = 2500.0


def _table(mu=0.3):
    t = PairTable(1)
    for other in (0, t.wall):
        t.set(0, other, 2000.0, restitution=0.5, friction=mu)
    return t


def _bed_engine(n=250, tangential="coulomb", sleeping=None, seed=3):
    """n spheres of 8 and 12 mm at rest on a lattice in a column of radius R_CYL on a floor."""
    rng = np.random.default_rng(seed)
    d = np.where(rng.random(n) < 0.5, 0.008, 0.012)
    x = lattice_insertion(d, R_CYL, 0.0, rng)
    p = Particles()
    p.add(x, d, RHO, 0)
    walls = [Plane((0.0, 0.0, 0.0), (0.0, 0.0, 1.0)), Cylinder(R_CYL, 0.0, 1.0)]
    return Engine(p, _table(), DT, walls, tangential=tangential, sleeping=sleeping)


def _with_sleeping(engine, sleeping):
    """A copy of a settled engine with the sleeping mode switched on (`Engine.set_sleeping`)."""
    e = copy.deepcopy(engine)
    e.set_sleeping(sleeping)
    return e


_SETTLED = {}


def _settled(tangential):
    """The bed 2 s after the lattice, one thread. With the tangential spring (static friction) it is at rest;
    with the thesis's Coulomb friction (Eq. 26, no static branch) it still creeps (median speed ~1 mm/s)."""
    if tangential not in _SETTLED:
        numba.set_num_threads(1)
        e = _bed_engine(tangential=tangential)
        e.run(20000)
        _SETTLED[tangential] = e
    numba.set_num_threads(1)
    return _SETTLED[tangential]


@pytest.fixture(scope="module")
def settled():
    """The bed at rest (tangential spring with history)."""
    return _settled("history")


def _by_pid(e, a):
    out = np.empty((int(e.p.pid.max()) + 1,) + a.shape[1:])
    out[e.p.pid] = a
    return out


def _bed_stats(e):
    """Height (twice the volume-weighted mean centre height) [m] and solid fraction [-]."""
    vol = 4.0 / 3.0 * np.pi * e.p.radius_m ** 3
    height = 2.0 * float(np.sum(vol * e.p.x[:, 2]) / np.sum(vol))
    return height, float(np.sum(vol) / (np.pi * R_CYL ** 2 * height))


def _state_digest(e):
    p = e.p
    order = np.argsort(p.pid)
    h = hashlib.sha256()
    for a in (p.x, p.v, p.omega, e.force):
        h.update(np.ascontiguousarray(a[order]).tobytes())
    return h.hexdigest()


# ------------------------------------------------------------------------------------------- off by default

def test_sleeping_is_off_by_default():
    e = _bed_engine(n=40)
    assert e.sleeping is None and not e.sleep_set.on
    e.run(200)
    assert e.asleep_count == 0 and len(e.asleep) == 0


#: SHA-256 of the state (x, v, omega, force in pid order) after `_reference_run` as the engine computed it
#: without a sleeping mode (the engine at fb8a3e7, the same on one and two threads).
REFERENCE_DIGEST = {"coulomb": "7d5665b1944c2839eeb5dcef93e620639ff7131a86234c65acff507fcdc90377",
                    "history": "9f336e4255d14bd2fca4e0d48fe6aaa107c930cdffcb2fb4e180a1a0db4653b6"}


def _reference_run(tangential):
    numba.set_num_threads(1)
    e = _bed_engine(n=120, tangential=tangential, seed=11)
    e.run(3000)
    return e


@pytest.mark.parametrize("tangential", ["coulomb", "history"])
def test_off_is_bitwise_the_engine_without_sleeping(tangential):
    e = _reference_run(tangential)
    assert e.rebuild_count > 3                  # the run goes through list rebuilds (re-sorting, history carried)
    assert _state_digest(e) == REFERENCE_DIGEST[tangential]


@pytest.mark.parametrize("tangential", ["coulomb", "history"])
def test_sleeping_on_that_never_sleeps_is_bitwise_awake(tangential):
    # thresholds no particle meets: the bookkeeping of the mode (pair references, two-step force memory,
    # carried slots at rebuilds) must not change a bit of the motion
    numba.set_num_threads(1)
    awake = _bed_engine(n=120, tangential=tangential, seed=11)
    never = _bed_engine(n=120, tangential=tangential, seed=11, sleeping=Sleeping(speed_m_s=1e-300))
    awake.run(3000)
    never.run(3000)
    assert never.asleep_count == 0
    assert _state_digest(never) == _state_digest(awake)


def test_bad_thresholds_are_refused():
    with pytest.raises(ConfigError, match="speed_m_s"):
        Sleeping(speed_m_s=0.0)
    with pytest.raises(ConfigError, match="steps"):
        Sleeping(steps=0)
    with pytest.raises(ConfigError, match="sleeping"):
        _bed_engine(n=10, sleeping=True)


def test_switching_off_wakes_everybody_from_rest(settled):
    e = _with_sleeping(settled, Sleeping())
    e.run(2000)
    assert e.asleep_count > 0
    e.set_sleeping(None)
    assert e.asleep_count == 0 and not e.sleep_set.on
    e.run(100)


def test_state_of_a_run_without_the_mode_restarts_it_awake(settled):
    # a checkpoint of an awake run put back into an engine with the mode on (fullmodel.output.restore_engine
    # sets every array): the mode starts anew instead of reading arrays of the wrong length
    e = _with_sleeping(settled, Sleeping())
    e.asleep = np.zeros(0, np.uint8)
    e.run(10)
    assert len(e.asleep) == len(e.p) and e.asleep_count == 0


def test_scene_keys_switch_it_on():
    from types import SimpleNamespace

    from cdmelt.toolkit.scene import DEM
    assert sleeping_from_scene(SimpleNamespace(dem=DEM(dt_s=1e-4))) is None
    s = sleeping_from_scene(SimpleNamespace(dem=DEM(dt_s=1e-4, sleep=True, sleep_steps=7, wake_acceleration_m_s2=2.0)))
    assert s == Sleeping(steps=7, wake_acceleration_m_s2=2.0)


# --------------------------------------------------------------------------------- a settled bed asleep

#: Tolerances of the sleeping run against the awake one over SETTLED_WINDOW_S from the settled bed.
SETTLED_WINDOW_S = 1.0
HEIGHT_TOL_M = 1e-4          # bed height (bed of about 0.055 m)
SOLID_FRACTION_TOL = 1e-3    # solid fraction
#: Largest difference of a particle's position: at rest (history law) 1/8 of the smaller diameter; creeping
#: (Coulomb; the awake bed sinks about 1 mm in the window and single particles move up to 5 mm) 1/4 of the
#: larger diameter, with the median difference below 1/10 of the awake run's median displacement.
MAX_MOVE_TOL_M = {"history": 1e-3, "coulomb": 3e-3}
MEDIAN_MOVE_FRACTION = 0.1


@pytest.mark.parametrize("tangential", ["history", "coulomb"])
def test_settled_bed_sleeps_and_stays_as_the_awake_one(tangential):
    # history law: the bed rests and most of it falls asleep; Coulomb law: the bed creeps, contacts keep
    # changing load and waking their sleepers, so the creep goes on as in the awake run
    bed = _settled(tangential)
    awake = copy.deepcopy(bed)
    asleep = _with_sleeping(bed, Sleeping())
    x0 = _by_pid(bed, bed.p.x)
    steps = int(round(SETTLED_WINDOW_S / DT))
    awake.run(steps)
    asleep.run(steps)
    if tangential == "history":
        assert asleep.asleep_count > 0.8 * len(asleep.p)
    h_a, phi_a = _bed_stats(awake)
    h_s, phi_s = _bed_stats(asleep)
    assert abs(h_s - h_a) < HEIGHT_TOL_M
    assert abs(phi_s - phi_a) < SOLID_FRACTION_TOL
    x_a, x_s = _by_pid(awake, awake.p.x), _by_pid(asleep, asleep.p.x)
    assert np.abs(x_a - x_s).max() < MAX_MOVE_TOL_M[tangential]
    moved = np.median(np.linalg.norm(x_a - x0, axis=1))
    assert np.median(np.linalg.norm(x_a - x_s, axis=1)) < max(MEDIAN_MOVE_FRACTION * moved, 1e-6)
    np.testing.assert_array_equal(asleep.p.v[asleep.asleep == 1], 0.0)


def test_sleeping_results_do_not_depend_on_the_thread_count(settled):
    if numba.config.NUMBA_NUM_THREADS < 2:
        pytest.skip("one core")
    digests = []
    for threads in (1, 2):
        numba.set_num_threads(threads)
        e = _with_sleeping(settled, Sleeping())
        e.parallel_min_particles = 1          # the parallel kernels even for this small bed
        e.run(300)
        _drop_ball(e, (0.0, 0.0))
        e.run(500)                            # the ball lands after about 300 steps
        digests.append((_state_digest(e), e.asleep.tobytes(), e.asleep_count))
    numba.set_num_threads(1)
    assert digests[0] == digests[1]
    assert digests[0][2] > 0


def test_rebuild_keeps_the_slots_of_sleeping_pairs(settled):
    e = _with_sleeping(settled, Sleeping())
    e.run(2000)
    sleeping_pairs = (e.asleep[e.pair_i] == 1) & (e.asleep[e.pair_j] == 1)
    assert sleeping_pairs.sum() > 100
    before = {(e.p.pid[i], e.p.pid[j]): f for i, j, f in zip(e.pair_i[sleeping_pairs], e.pair_j[sleeping_pairs],
                                                             e.pair_f[sleeping_pairs])}
    n_asleep = e.asleep_count
    e._rebuild()              # re-sorted; only sleepers with a pair gained or lost near the few awake ones wake
    assert e.asleep_count > 0.95 * n_asleep
    still = (e.asleep[e.pair_i] == 1) & (e.asleep[e.pair_j] == 1)
    for i, j, f in zip(e.pair_i[still], e.pair_j[still], e.pair_f[still]):
        a, b = e.p.pid[i], e.p.pid[j]
        if (a, b) in before:
            np.testing.assert_array_equal(f, before[(a, b)])
        elif (b, a) in before:
            np.testing.assert_array_equal(f, -before[(b, a)])


# ------------------------------------------------------------------------------------ waking, energy

def _energy_track(e, steps, every=5):
    out = []
    for _ in range(steps // every):
        e.run(every)
        out.append(e.energy()["total_J"])
    return np.array(out)


def _drop_ball(e, xy):
    """A 12 mm sphere 2 cm above the top of the bed at (x, y) = xy, falling at 0.5 m/s."""
    top = float(np.max(e.p.x[:, 2] + e.p.radius_m))
    return e.add([[xy[0], xy[1], top + 0.02]], 0.012, RHO, 0, v_m_s=[[0.0, 0.0, -0.5]])[0]


def test_impact_wakes_the_bed_and_creates_no_energy(settled):
    awake = copy.deepcopy(settled)
    asleep = _with_sleeping(settled, Sleeping())
    asleep.run(3000)
    awake.run(3000)
    assert asleep.asleep_count > 0.5 * len(asleep.p)
    p = asleep.p
    top_sleepers = np.flatnonzero((asleep.asleep == 1) & (p.x[:, 2] > np.percentile(p.x[:, 2], 90)))
    assert len(top_sleepers)
    below = top_sleepers[np.argmax(p.x[top_sleepers, 2])]
    hit_pid = p.pid[below]                    # the ball falls straight onto this sleeper
    xy = p.x[below, :2].copy()
    _drop_ball(awake, xy)
    _drop_ball(asleep, xy)
    e0_a = awake.energy()["total_J"]
    e0_s = asleep.energy()["total_J"]
    woke = False
    track_a, track_s = [], []
    for _ in range(60):                       # 0.3 s: fall, impact, settling
        track_a.append(_energy_track(awake, 50))
        track_s.append(_energy_track(asleep, 50))
        k = int(np.flatnonzero(asleep.p.pid == hit_pid)[0])
        woke |= asleep.asleep[k] == 0
    track_a = np.concatenate(track_a) - e0_a
    track_s = np.concatenate(track_s) - e0_s
    ball_ke = 0.5 * RHO * math.pi / 6 * 0.012 ** 3 * 0.5 ** 2
    assert woke
    # no energy rises above the start (the ball's fall included) by more than the awake run's numerical error
    rise_a = float(np.max(track_a))
    rise_s = float(np.max(track_s))
    assert rise_s <= max(rise_a, 0.0) + 1e-3 * ball_ke
    assert track_s[-1] < 0.0 and track_a[-1] < 0.0


def test_removing_a_support_wakes_and_creates_no_energy(settled):
    awake = copy.deepcopy(settled)
    asleep = _with_sleeping(settled, Sleeping())
    asleep.run(3000)
    awake.run(3000)
    # a sleeper in the lowest third near the axis, with sleepers resting on it
    p = asleep.p
    low = (p.x[:, 2] < np.percentile(p.x[:, 2], 33)) & (np.hypot(p.x[:, 0], p.x[:, 1]) < 0.5 * R_CYL)
    cand = np.flatnonzero(low & (asleep.asleep == 1))
    assert len(cand)
    victim = int(p.pid[cand[0]])
    others = [(i, j) for i, j in zip(asleep.pair_i, asleep.pair_j) if cand[0] in (i, j)]
    neighbours = {int(p.pid[j if i == cand[0] else i]) for i, j in others}
    asleep.remove(asleep.p.pid == victim)
    awake.remove(awake.p.pid == victim)
    woken = [asleep.asleep[int(np.flatnonzero(asleep.p.pid == q)[0])] == 0 for q in neighbours]
    assert all(woken)
    e0_a = awake.energy()["total_J"]
    e0_s = asleep.energy()["total_J"]
    track_a = _energy_track(awake, 3000) - e0_a
    track_s = _energy_track(asleep, 3000) - e0_s
    scale = abs(e0_a) * 1e-6 + 1e-9
    assert float(np.max(track_s)) <= max(float(np.max(track_a)), 0.0) + scale
    assert track_s[-1] <= 0.0


def test_a_melting_sleeper_and_its_neighbours_wake(settled):
    e = _with_sleeping(settled, Sleeping())
    e.run(3000)
    p = e.p
    k = int(np.flatnonzero(e.asleep == 1)[len(np.flatnonzero(e.asleep == 1)) // 2])
    pid = p.pid[k]
    p.shrink(np.array([k]), 0.9 * p.d_m[k:k + 1])    # melting (fullmodel.melt): diameter, radius, mass
    e.run(1)
    k = int(np.flatnonzero(e.p.pid == pid)[0])
    assert e.asleep[k] == 0
    touching = [j if i == k else i for i, j in zip(e.pair_i, e.pair_j) if k in (i, j)]
    touching_pids = e.p.pid[touching]
    e.run(200)                                # it sinks onto what is below; the contacts it loses wake them
    now = [int(np.flatnonzero(e.p.pid == q)[0]) for q in touching_pids]
    assert np.count_nonzero(e.asleep[now] == 0) >= 1
