"""DEM verification: free fall, wall impact, head-on and oblique collisions.

Restitution errors of velocity Verlet with the dashpot at the half-step velocity
are first order in the step, worst case about 2 |ln eta| / N for N steps per
collision (toolkit.contact.MIN_STEPS_PER_COLLISION). 1 % for eta = 0.3 needs
N > 240: these tests use N = 400 (the error table against N is in
benchmarks/results/dem_stability_map.csv, made by fullmodel.dem.stability).
"""

import math

import numba
import numpy as np
import pytest
from scipy.integrate import quad

from cdmelt.fullmodel.dem import Engine, PairTable, Particles, Plane
from cdmelt.toolkit import contact as c

D = 0.01          # sphere diameter [m]
RHO = 2500.0      # glass, thesis Table 5.1 [kg/m3]
M = RHO * math.pi * D**3 / 6.0
K = 1000.0        # spring [N/m]
STEPS = 400       # steps per collision
ETAS = (0.3, 0.6, 0.8, 0.9)

numba.set_num_threads(1)


def _table(eta, mu=0.0):
    t = PairTable(1)
    t.set(0, 0, K, eta, friction=mu)
    t.set(0, t.wall, K, eta, friction=mu)
    return t


def _collide(engine, ids, overlap_of):
    """Step until the contact opens again; returns (steps with overlap > 0, duration [s]).

    The duration interpolates the zero crossings of the overlap linearly, as
    toolkit.contact.integrate_head_on_collision does."""
    p = engine.p
    prev = overlap_of(p, p.index_of(ids))
    t_start = None
    steps_on = 0
    for n in range(100 * STEPS):
        engine.run(1)
        ov = overlap_of(p, p.index_of(ids))
        if ov > 0:
            steps_on += 1
            if t_start is None:
                t_start = (n + (-prev) / (ov - prev)) * engine.dt_s
        elif t_start is not None:
            t_end = (n + prev / (prev - ov)) * engine.dt_s
            return steps_on, t_end - t_start
        prev = ov
    raise AssertionError("contact did not end")


def test_free_fall_is_exact():
    # Velocity Verlet integrates a constant force exactly:
    # z(t) = z0 + w0 t - g t^2 / 2, w(t) = w0 - g t.
    p = Particles()
    p.add([[0.0, 0.0, 10.0]], D, RHO, 0, v_m_s=[[0.3, -0.2, 1.5]])
    e = Engine(p, _table(0.5), 1e-4)
    e.run(10000)
    t = 1.0
    assert p.x[0] == pytest.approx([0.3 * t, -0.2 * t, 10.0 + 1.5 * t - 0.5 * 9.81 * t**2], rel=1e-12, abs=1e-13)
    assert p.v[0] == pytest.approx([0.3, -0.2, 1.5 - 9.81 * t], rel=1e-12)


@pytest.mark.parametrize("eta", ETAS)
def test_wall_impact_restitution_and_collision_time(eta):
    # A sphere hits a floor at 1 m/s without gravity; wall: m_12 = m (Eq. 24 with m_2 = inf).
    t_coll = float(c.collision_time_s(K, M, eta))
    p = Particles()
    p.add([[0.0, 0.0, 0.5 * D + 0.37 * 1.0 * t_coll / STEPS]], D, RHO, 0, v_m_s=[[0.0, 0.0, -1.0]])
    e = Engine(p, _table(eta), t_coll / STEPS, walls=[Plane((0, 0, 0), (0, 0, 1))], gravity_m_s2=(0, 0, 0))
    steps_on, duration = _collide(e, np.array([0]), lambda p, i: 0.5 * D - p.x[i[0], 2])
    assert p.v[0, 2] / 1.0 == pytest.approx(eta, rel=0.01)
    assert duration == pytest.approx(t_coll, rel=0.01)
    assert abs(steps_on - STEPS) <= 1


@pytest.mark.parametrize("eta", ETAS)
def test_head_on_collision_matches_eq_25_and_the_toolkit_integrator(eta):
    m12 = M / 2.0
    t_coll = float(c.collision_time_s(K, m12, eta))
    dt = t_coll / STEPS
    gap = 0.37 * 1.0 * dt
    p = Particles()
    p.add([[0.0, 0.0, 0.0], [D + gap, 0.0, 0.0]], D, RHO, 0, v_m_s=[[0.5, 0, 0], [-0.5, 0, 0]])
    e = Engine(p, _table(eta), dt, gravity_m_s2=(0, 0, 0))
    ids = np.array([0, 1])
    steps_on, duration = _collide(e, ids, lambda p, i: D - (p.x[i[1], 0] - p.x[i[0], 0]))
    i = p.index_of(ids)
    restitution = (p.v[i[1], 0] - p.v[i[0], 0]) / 1.0
    assert restitution == pytest.approx(eta, rel=0.01)
    assert duration == pytest.approx(t_coll, rel=0.01)
    # the same scheme as toolkit.contact.integrate_head_on_collision, step for step
    ref = c.integrate_head_on_collision(M, M, K, eta, 1.0, dt, initial_gap_m=gap)
    assert restitution == pytest.approx(ref.restitution, rel=1e-10)
    assert steps_on == ref.steps_in_contact
    # momentum is conserved exactly by the pair loop (Newton's third law in one slot)
    assert p.v[i[0], 0] + p.v[i[1], 0] == pytest.approx(0.0, abs=1e-14)


def _coulomb_impulse_over_normal(eta, m12):
    """int |F_n| dt / (m_12 v_n) for the exact damped oscillator (a ratio free of mu).

    delta(t) = (v / w_d) e^{-a t} sin(w_d t) over 0 <= t <= pi / w_d = t_coll, with
    a = gamma / (2 m_12) and gamma from Eq. 23; F = K delta + gamma delta'.
    """
    v = 1.0
    t_coll = float(c.collision_time_s(K, m12, eta))
    gamma = float(c.damping_coefficient_kg_s(m12, eta, t_coll))
    wd = math.pi / t_coll
    a = gamma / (2.0 * m12)

    def force(t):
        e = math.exp(-a * t)
        delta = v / wd * e * math.sin(wd * t)
        ddelta = v * e * (math.cos(wd * t) - a / wd * math.sin(wd * t))
        return abs(K * delta + gamma * ddelta)

    return quad(force, 0.0, t_coll, limit=200)[0] / (m12 * v)


@pytest.mark.parametrize("eta", ETAS)
def test_oblique_wall_impact_normal_restitution_and_coulomb_impulse(eta):
    # 1 m/s normal and 2 m/s tangential onto a floor, Coulomb mu = 0.1, no rotation:
    # the contact slides throughout (2 m/s > mu (1 + eta) 1 m/s), so the tangential
    # velocity drops by mu int |F_n| dt / m (|F_n|: the plain law turns tensile near
    # the end and Eq. 26 uses the magnitude); the normal rebound is eta.
    mu = 0.1
    t_coll = float(c.collision_time_s(K, M, eta))
    dt = t_coll / STEPS
    p = Particles()
    p.add([[0.0, 0.0, 0.5 * D + 0.37 * dt]], D, RHO, 0, v_m_s=[[2.0, 0.0, -1.0]])
    e = Engine(p, _table(eta, mu), dt, walls=[Plane((0, 0, 0), (0, 0, 1))], gravity_m_s2=(0, 0, 0))
    _collide(e, np.array([0]), lambda p, i: 0.5 * D - p.x[i[0], 2])
    assert p.v[0, 2] == pytest.approx(eta, rel=0.01)
    assert p.v[0, 0] == pytest.approx(2.0 - mu * _coulomb_impulse_over_normal(eta, M), rel=0.01)
    assert p.v[0, 1] == 0.0


@pytest.mark.parametrize("eta", ETAS)
def test_oblique_pair_collision_conserves_momentum_and_rebounds_with_eta(eta):
    # Glancing pair collision with friction: momentum is conserved to round-off, and
    # the kinetic energy of the normal motion (measured with the centre line at the
    # moment the contact ends) is eta^2 of what it was.
    mu = 0.3
    t_coll = float(c.collision_time_s(K, M / 2.0, eta))
    dt = t_coll / STEPS
    p = Particles()
    p.add([[0.0, 0.0, 0.0], [D + 0.37 * dt, 0.0, 0.0]], D, RHO, 0, v_m_s=[[0.5, 0.02, 0], [-0.5, -0.02, 0]])
    e = Engine(p, _table(eta, mu), dt, gravity_m_s2=(0, 0, 0))
    ids = np.array([0, 1])
    _collide(e, ids, lambda p, i: D - np.linalg.norm(p.x[i[1]] - p.x[i[0]]))
    i = p.index_of(ids)
    assert np.abs(p.v[i[0]] + p.v[i[1]]).max() < 1e-14
    n = (p.x[i[1]] - p.x[i[0]]) / np.linalg.norm(p.x[i[1]] - p.x[i[0]])
    # the centre line turns by about 0.04 m/s * t_coll / D ~ 1e-2 rad during contact
    assert float((p.v[i[1]] - p.v[i[0]]) @ n) == pytest.approx(eta, rel=0.01)


def test_frictionless_oblique_collision_keeps_tangential_velocity():
    t_coll = float(c.collision_time_s(K, M / 2.0, 0.6))
    p = Particles()
    p.add([[0.0, 0.0, 0.0], [D, 0.0, 0.0]], D, RHO, 0, v_m_s=[[0.5, 0.0, 0.3], [-0.5, 0.0, 0.3]])
    e = Engine(p, _table(0.6, 0.0), t_coll / STEPS, gravity_m_s2=(0, 0, 0))
    e.run(2 * STEPS)
    assert p.v[:, 2] == pytest.approx([0.3, 0.3], rel=1e-12)
