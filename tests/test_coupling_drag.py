"""Implicit drag in the DEM: terminal velocity, stability beyond c dt / m = 2, the
relaxation limit, convergence order, and the drag arrays through reordering."""
import math

import numba
import numpy as np
import pytest
from scipy.optimize import brentq

from cdmelt.fullmodel.coupling import FluidAtParticles, ParticleExchange
from cdmelt.fullmodel.dem import Engine, PairTable, Particles

# thesis Table 4.1: water at 299.15 K and ice; the thesis's DEM step 1 ms and CFD step 0.1 s (§4.2)
RHO_W, MU_W, CP_W, K_W = 995.67, 800.82e-6, 4180.0, 0.62
RHO_ICE = 920.0
G = 9.81
# thesis Table 3.2 (Morsi & Alexander), written out again here: (upper Re, a1, a2, a3)
TABLE_3_2 = [(0.1, 0.0, 24.0, 0.0), (1.0, 3.69, 22.73, 0.0903), (10.0, 1.222, 29.1667, -3.8889),
             (100.0, 0.6167, 46.5, -116.67), (1000.0, 0.3644, 98.33, -2778.0), (5000.0, 0.357, 148.62, -47500.0),
             (10000.0, 0.46, -490.546, 578700.0), (math.inf, 0.5191, -1662.5, 5416700.0)]


def _cd(Re):
    for upper, a1, a2, a3 in TABLE_3_2:
        if Re < upper:
            return a1 + a2 / Re + a3 / Re**2


def _table():
    t = PairTable(1)
    t.set(0, 0, 1e3, 0.5)
    t.set(0, t.wall, 1e3, 0.5)
    return t


def _still_water(n):
    return FluidAtParticles(u_m_s=np.zeros((n, 3)), T_K=np.full(n, 299.15), alpha_f=np.ones(n), rho_kg_m3=RHO_W,
                            mu_Pa_s=MU_W, cp_J_kgK=CP_W, k_W_mK=K_W)


@pytest.mark.parametrize("d, t_end, re_range", [(0.036, 4.0, (1e4, 5e4)), (0.002, 1.0, (100, 1000)),
                                               (50e-6, 0.02, (0, 0.1))])
def test_rising_ice_sphere_reaches_the_morsi_alexander_terminal_velocity(d, t_end, re_range):
    # Balance (rho_w - rho_ice) V g = 1/2 rho_w C_d(Re) pi d^2/4 v^2, Re = rho_w v d / mu,
    # solved with brentq on the table above. The DEM takes 1 ms steps (the thesis's);
    # the drag coefficient is refreshed every 10 ms "fluid step" from the current slip.
    # For d = 50 um the Stokes time rho d^2 / (18 mu) = 0.16 ms gives c dt / m = 6.3:
    # explicit drag would diverge there.
    numba.set_num_threads(1)
    V = math.pi * d**3 / 6
    buoyant = (RHO_W - RHO_ICE) * V * G

    def balance(v):
        Re = RHO_W * v * d / MU_W
        return 0.5 * RHO_W * _cd(Re) * math.pi * d**2 / 4 * v**2 - buoyant

    v_lo = 1e-9
    v_hi = 10.0
    v_t = brentq(balance, v_lo, v_hi, xtol=1e-14, rtol=1e-14)
    Re_t = RHO_W * v_t * d / MU_W
    assert re_range[0] < Re_t < re_range[1]   # inside one row of Table 3.2, away from its jumps

    p = Particles()
    p.add([[0.0, 0.0, 0.0]], d, RHO_ICE, 0)
    p.rho_fluid_kg_m3[:] = RHO_W
    dt_dem, sub = 1e-3, 10
    e = Engine(p, _table(), dt_dem, gravity_m_s2=(0.0, 0.0, -G))
    ex = ParticleExchange("morsi_alexander")
    fa = _still_water(1)
    for _ in range(int(round(t_end / (dt_dem * sub)))):
        p.drag_coef_kg_s[:] = ex.drag_coefficient_kg_s(p, fa)
        p.u_fluid_m_s[:] = fa.u_m_s
        e.run(sub)
    m = p.mass_kg[0]
    if d == 50e-6:
        assert p.drag_coef_kg_s[0] * dt_dem / m > 6.0
    assert p.v[0, 2] == pytest.approx(v_t, rel=1e-6)   # the fixed point v = u + F / c is exact
    assert abs(p.v[0, 0]) + abs(p.v[0, 1]) == 0.0


def _relaxing(c_dt_over_m, n_steps, dt, u=(1.0, -2.0, 0.5), gravity=(0.0, 0.0, 0.0)):
    p = Particles()
    p.add([[0.0, 0.0, 0.0]], 0.01, 1000.0, 0)
    m = p.mass_kg[0]
    p.drag_coef_kg_s[:] = c_dt_over_m * m / dt
    p.u_fluid_m_s[:] = u
    e = Engine(p, _table(), dt, gravity_m_s2=gravity)
    history = []
    for _ in range(n_steps):
        e.run(1)
        history.append(p.v[0].copy())
    return p, np.array(history)


def test_implicit_drag_is_stable_and_monotone_at_c_dt_over_m_100():
    # Each half kick is backward Euler: v - u shrinks by 1 / (1 + c dt / (2m)) = 1/51 exactly,
    # so after k steps v - u = (v0 - u) / 51^(2k); an explicit half kick would multiply it by
    # 1 - 50 = -49 per half kick, i.e. grow 2401-fold per step.
    numba.set_num_threads(1)
    u = np.array([1.0, -2.0, 0.5])
    _, v = _relaxing(100.0, 4, 1e-3, u=u)
    for k in range(4):
        np.testing.assert_allclose(u - v[k], u / 51.0 ** (2 * (k + 1)), rtol=1e-9, atol=1e-15)
    assert np.all((v / u >= 0.0) & (v / u <= 1.0))   # never overshoots the fluid velocity


def test_stiff_drag_relaxes_to_fluid_velocity_plus_force_over_c():
    # c dt / m = 1e6 with gravity: after one step v = u + m g / c (the terminal velocity) to 1e-6 of the slip
    numba.set_num_threads(1)
    dt = 1e-3
    u = np.array([0.3, 0.0, 0.1])
    p, v = _relaxing(1e6, 1, dt, u=u, gravity=(0.0, 0.0, -G))
    c = p.drag_coef_kg_s[0]
    terminal = u + p.mass_kg[0] * np.array([0.0, 0.0, -G]) / c
    np.testing.assert_allclose(v[0], terminal, rtol=0, atol=1e-6 * np.linalg.norm(u))


def test_drag_relaxation_converges_at_first_order_to_the_exponential():
    # dv/dt = c (u - v) / m: v = u (1 - exp(-c t / m)). At c t / m = 2 the error with
    # c dt / m = 0.02 is about 0.2 % of u (per step (1 + x/2)^-2 vs exp(-x)); halving dt halves it.
    numba.set_num_threads(1)
    u = np.array([1.0, 0.0, 0.0])
    errors = []
    for x, n in ((0.02, 100), (0.01, 200)):
        _, v = _relaxing(x, n, 1e-3, u=u)
        errors.append(abs(v[-1, 0] - (1.0 - math.exp(-2.0))))
    assert errors[0] < 3e-3
    assert errors[0] / errors[1] == pytest.approx(2.0, rel=0.02)


def test_drag_arrays_follow_their_particles_through_sorting_and_removal():
    numba.set_num_threads(1)
    p = Particles()
    p.add([[0.5, 0.0, 0.0], [0.0, 0.0, 0.0], [0.25, 0.0, 0.0]], 0.01, 1000.0, 0)
    p.drag_coef_kg_s[:] = [1.0, 2.0, 3.0]
    p.u_fluid_m_s[:] = [[1.0, 0, 0], [2.0, 0, 0], [3.0, 0, 0]]
    e = Engine(p, _table(), 1e-4, gravity_m_s2=(0.0, 0.0, 0.0))
    e.add([[0.75, 0.0, 0.0]], 0.01, 1000.0, 0)        # a rebuild sorts by cell
    e.remove(p.pid == 1)
    idx = p.index_of(np.array([0, 2, 3]))
    np.testing.assert_array_equal(p.drag_coef_kg_s[idx], [1.0, 3.0, 0.0])
    np.testing.assert_array_equal(p.u_fluid_m_s[idx, 0], [1.0, 3.0, 0.0])
    q = p.copy()
    np.testing.assert_array_equal(q.drag_coef_kg_s, p.drag_coef_kg_s)
    np.testing.assert_array_equal(q.u_fluid_m_s, p.u_fluid_m_s)
