"""Tests of toolkit.contact: the DEM contact law (thesis Eq. 20-26, 55; sections 4.3.3, 5.3)."""

import math

import numpy as np
import pytest

from cdmelt.toolkit import contact as c
from cdmelt.toolkit.errors import ConfigError

# Thesis Table 4.1 (ice density) and Table 4.2 / section 4.3.1 (ice sphere, DEM set).
RHO_ICE = 920.0
D_ICE = 0.0262
K_PP = 200.0
K_PW = 400.0
ETA_ICE = 0.6
M_ICE = RHO_ICE * math.pi * D_ICE**3 / 6.0


def _sphere_mass(rho, d):
    return rho * math.pi * d**3 / 6.0


# ----------------------------------------------------------------- hand calculations


def test_collision_time_table_4_2_by_hand():
    # m = rho pi d^3 / 6 = 920 * pi * 0.0262^3 / 6
    #   = 920 * pi * 1.79847e-5 / 6 = 920 * 9.41678e-6 = 8.66344e-3 kg.
    # Section 4.3.1: 231 such particles make the bed's 2.0 kg (231 m = 2.0013 kg).
    assert M_ICE == pytest.approx(8.66344e-3, rel=1e-5)
    assert 231 * M_ICE == pytest.approx(2.0, rel=1e-3)
    # Particle-particle: m12 = m / 2 = 4.33172e-3 kg; ln 0.6 = -0.510826,
    # ln^2 = 0.260943, pi^2 + ln^2 = 9.869604 + 0.260943 = 10.130547;
    # t_coll = sqrt(10.130547 * 4.33172e-3 / 200) = sqrt(2.19414e-4) = 1.48126e-2 s;
    # gamma = -2 m12 ln eta / t_coll = 2 * 4.33172e-3 * 0.510826 / 1.48126e-2 = 0.298766 kg/s.
    m12 = c.reduced_mass_kg(M_ICE, M_ICE)
    assert m12 == pytest.approx(4.33172e-3, rel=1e-5)
    t_coll = c.collision_time_s(K_PP, m12, ETA_ICE)
    assert t_coll == pytest.approx(1.48126e-2, rel=1e-5)
    assert c.damping_coefficient_kg_s(m12, ETA_ICE, t_coll) == pytest.approx(0.298766, rel=1e-5)
    # Particle-wall: m12 = m (wall mass inf), K = 400 N/m: m12 / K is unchanged, so
    # t_coll = 1.48126e-2 s again, and gamma doubles to 0.597532 kg/s.
    m1w = c.reduced_mass_kg(M_ICE, np.inf)
    t_wall = c.collision_time_s(K_PW, m1w, ETA_ICE)
    assert t_wall == pytest.approx(1.48126e-2, rel=1e-5)
    assert c.damping_coefficient_kg_s(m1w, ETA_ICE, t_wall) == pytest.approx(0.597532, rel=1e-5)
    # Recommended DEM step (15 steps, section 4.3.3): 1.48126e-2 / 15 = 9.8751e-4 s;
    # hard floor (5 steps): 2.96252e-3 s.
    assert c.max_stable_dem_step_s(t_coll) == pytest.approx(9.8751e-4, rel=1e-4)
    assert c.max_stable_dem_step_s(t_coll, c.MIN_STEPS_PER_COLLISION) == pytest.approx(
        2.96252e-3, rel=1e-5)


def test_reduced_mass():
    assert c.reduced_mass_kg(2.0, 2.0) == 1.0
    # 1 * 3 / (1 + 3) = 0.75, symmetric
    assert c.reduced_mass_kg(1.0, 3.0) == pytest.approx(0.75)
    assert c.reduced_mass_kg(3.0, 1.0) == pytest.approx(0.75)
    assert c.reduced_mass_kg(0.37, np.inf) == 0.37
    assert c.reduced_mass_kg(np.inf, 0.37) == 0.37
    np.testing.assert_allclose(c.reduced_mass_kg([1.0, 2.0], [1.0, np.inf]), [0.5, 2.0])
    with pytest.raises(ConfigError, match="wall"):
        c.reduced_mass_kg(np.inf, np.inf)
    with pytest.raises(ConfigError, match="m1_kg"):
        c.reduced_mass_kg(-1.0, 1.0)


@pytest.mark.parametrize("eta", [0.3, 0.6, 0.8, 0.9, 1.0])
def test_eq_23_25_give_restitution_of_damped_oscillator(eta):
    # m12 d'' + gamma d' + K d = 0 from d = 0, d' = v0: d = (v0/w) exp(-b t) sin(w t),
    # b = gamma / (2 m12), w = sqrt(K / m12 - b^2). The overlap closes at t = pi / w
    # with rebound speed v0 exp(-b pi / w). Eq. 23 and 25 must make these t_coll and eta.
    m12, k = 0.004, 250.0
    t_coll = c.collision_time_s(k, m12, eta)
    b = c.damping_coefficient_kg_s(m12, eta, t_coll) / (2 * m12)
    w = math.sqrt(k / m12 - b**2)
    assert math.pi / w == pytest.approx(t_coll, rel=1e-12)
    assert math.exp(-b * math.pi / w) == pytest.approx(eta, rel=1e-12)


def test_normal_force_values_and_signs():
    # F = K delta + gamma v_n: 200 * 1e-3 + 0.3 * 0.1 = 0.2 + 0.03 = 0.23 N (repulsive).
    assert c.normal_force_N(200.0, 1e-3, 0.3, 0.1) == pytest.approx(0.23)
    # No overlap, no force, whatever the velocity.
    np.testing.assert_array_equal(c.normal_force_N(200.0, [0.0, -1e-3], 0.3, 5.0), [0.0, 0.0])
    # Separating near the end of contact: 200 * 1e-4 - 0.3 * 0.2 = 0.02 - 0.06 = -0.04 N.
    assert c.normal_force_N(200.0, 1e-4, 0.3, -0.2) == pytest.approx(-0.04)
    assert c.normal_force_N(200.0, 1e-4, 0.3, -0.2, clip_tensile=True) == 0.0
    with pytest.raises(ConfigError, match="gamma_kg_s"):
        c.normal_force_N(200.0, 1e-3, -0.3, 0.1)
    with pytest.raises(ConfigError, match="spring_N_m"):
        c.normal_force_N(0.0, 1e-3, 0.3, 0.1)


def test_normal_force_is_thesis_eq_21():
    # Thesis: F_1 = (K d_th + gamma (v12 . e12)) e12, d_th = |x2 - x1| - (r1 + r2) < 0,
    # v12 = v2 - v1. Ours: F_1 = -F e12 with overlap = -d_th, v_n = (v1 - v2) . e12.
    rng = np.random.default_rng(1)
    k, gamma, r1, r2 = 300.0, 0.2, 0.01, 0.015
    for _ in range(20):
        x1 = rng.normal(size=3) * 0.01
        e = rng.normal(size=3)
        e /= np.linalg.norm(e)
        x2 = x1 + e * (r1 + r2 - rng.uniform(0, 1e-3))
        v1, v2 = rng.normal(size=3), rng.normal(size=3)
        e12 = (x2 - x1) / np.linalg.norm(x2 - x1)
        d_th = np.linalg.norm(x2 - x1) - (r1 + r2)
        thesis = (k * d_th + gamma * np.dot(v2 - v1, e12)) * e12
        ours = -c.normal_force_N(k, -d_th, gamma, np.dot(v1 - v2, e12)) * e12
        np.testing.assert_allclose(ours, thesis, rtol=1e-12, atol=1e-15)


@pytest.mark.parametrize("bad", [0.0, -0.1, 1.01, np.nan])
def test_restitution_range_enforced(bad):
    with pytest.raises(ConfigError, match="restitution"):
        c.collision_time_s(200.0, 0.004, bad)


# ---------------------------------------------------------- integrated head-on collisions


@pytest.mark.parametrize("eta", [0.3, 0.6, 0.8, 0.9])
@pytest.mark.parametrize(
    "m2, spring",
    [(M_ICE, K_PP), (3.0 * M_ICE, K_PP), (np.inf, K_PW)],
    ids=["equal-pair", "unequal-pair", "wall"],
)
def test_head_on_collision_reproduces_eta_and_t_coll(eta, m2, spring):
    m12 = c.reduced_mass_kg(M_ICE, m2)
    t_coll = c.collision_time_s(spring, m12, eta)
    out = c.integrate_head_on_collision(M_ICE, m2, spring, eta, 0.1, t_coll / 2000)
    assert out.restitution == pytest.approx(eta, rel=5e-3)
    assert out.contact_duration_s == pytest.approx(t_coll, rel=1e-2)
    # Largest overlap of the damped oscillator (previous test): at d' = 0,
    # t* = atan2(w, b) / w, d_max = (v0 / w) exp(-b t*) sin(w t*).
    b = -math.log(eta) / t_coll
    w = math.pi / t_coll
    t_star = math.atan2(w, b) / w
    d_max = 0.1 / w * math.exp(-b * t_star) * math.sin(w * t_star)
    assert out.max_overlap_m == pytest.approx(d_max, rel=1e-3)
    # Momentum is conserved by the pairwise impulses, so the kinetic energy ratio in
    # the centre-of-mass frame is the square of the restitution.
    assert out.kinetic_energy_ratio == pytest.approx(out.restitution**2, rel=1e-9)


@pytest.mark.parametrize("m2", [M_ICE, 2.5 * M_ICE, np.inf], ids=["equal", "unequal", "wall"])
def test_elastic_collision_conserves_energy(m2):
    t_coll = c.collision_time_s(K_PP, c.reduced_mass_kg(M_ICE, m2), 1.0)
    out = c.integrate_head_on_collision(M_ICE, m2, K_PP, 1.0, 0.1, t_coll / 1000)
    assert abs(out.kinetic_energy_ratio - 1.0) < 1e-6
    # Undamped: d_max = v0 sqrt(m12 / K).
    assert out.max_overlap_m == pytest.approx(
        0.1 * math.sqrt(c.reduced_mass_kg(M_ICE, m2) / K_PP), rel=1e-5)


@pytest.mark.parametrize("eta", [0.3, 0.6, 0.9])
def test_clipped_dashpot_restitution(eta):
    # With F = max(K d + gamma d', 0) the surfaces part when K d + gamma d' = 0, i.e.
    # with d = (v0/w) e^{-bt} sin(wt): (w^2 - b^2)/w sin(wt) + 2b cos(wt) = 0,
    # tan(wt) = -2bw / (w^2 - b^2) = -tan(2 phi), tan(phi) = b / w, so wt_e = pi - 2 phi.
    # Then -d'(t_e) / v0 = e^{-b t_e} (cos 2phi + tan(phi) sin 2phi) = e^{-b t_e}, and
    # with b / w = |ln eta| / pi: e = eta^(1 - (2/pi) atan(|ln eta| / pi)) > eta.
    expected = eta ** (1 - 2 / math.pi * math.atan(-math.log(eta) / math.pi))
    t_coll = c.collision_time_s(K_PP, M_ICE / 2, eta)
    out = c.integrate_head_on_collision(M_ICE, M_ICE, K_PP, eta, 0.1, t_coll / 2000,
                                        clip_tensile=True)
    # The integrator's own error at 2000 steps is < 4e-4 (unclipped runs above); the
    # clipping effect is 0.23 % at eta = 0.9, 5.4 % at 0.6, 32 % at 0.3.
    assert out.restitution == pytest.approx(expected, rel=1e-3)
    assert out.restitution > eta


def _worst_restitution_error(eta, steps, phases=64):
    """Largest |e/eta - 1| over first touches spread evenly inside one step."""
    t_coll = c.collision_time_s(1.0, 0.5, eta)
    dt = t_coll / steps
    errors = [
        c.integrate_head_on_collision(1.0, 1.0, 1.0, eta, 1.0, dt,
                                      initial_gap_m=k / phases * dt).restitution / eta - 1
        for k in range(phases)
    ]
    return max(abs(e) for e in errors)


# Quoted in the docstring of MIN_STEPS_PER_COLLISION; recomputed here so that it stays true.
DOCUMENTED_WORST_ERROR = {
    5: {0.3: 0.524, 0.6: 0.199, 0.8: 0.115, 0.9: 0.0654, 1.0: 0.0164},
    15: {0.3: 0.152, 0.6: 0.0482, 0.8: 0.0278, 0.9: 0.0146, 1.0: 0.0006},
    4: {0.6: 0.288},
    3: {0.6: 0.514},
}


@pytest.mark.parametrize(
    "eta, steps",
    [(eta, n) for n in (5, 15) for eta in DOCUMENTED_WORST_ERROR[n]] + [(0.6, 4), (0.6, 3)],
)
def test_restitution_error_table(eta, steps):
    documented = DOCUMENTED_WORST_ERROR[steps][eta]
    measured = _worst_restitution_error(eta, steps)
    # Rounded to 3 significant digits (1 for the smallest entry) in the docstring.
    assert measured == pytest.approx(documented, rel=0.1 if documented < 1e-3 else 0.01)


@pytest.mark.parametrize("eta", [0.3, 0.6, 0.8, 0.9, 1.0])
def test_restitution_error_falls_with_steps(eta):
    steps = [5, 10, 15, 30, 60, 120]
    errors = [_worst_restitution_error(eta, n, phases=16) for n in steps]
    assert all(a > b for a, b in zip(errors, errors[1:])), errors
    # Leading error: the dashpot impulse of one step over the momentum,
    # gamma dt / m12 = 2 |ln eta| / N, plus the second-order spring error (< 1/N^2).
    for n, err in zip(steps, errors):
        if n >= c.RECOMMENDED_STEPS_PER_COLLISION:
            assert err < 2 * abs(math.log(eta)) / n + 1.0 / n**2


def test_dem_step_limits():
    assert c.RECOMMENDED_STEPS_PER_COLLISION == 15
    assert c.max_stable_dem_step_s(0.03) == pytest.approx(0.002)
    assert c.max_stable_dem_step_s(0.03, 5) == pytest.approx(0.006)
    with pytest.raises(ConfigError, match="steps_per_collision"):
        c.max_stable_dem_step_s(0.03, 4.9)


# ---------------------------------------------------------------------- tangential laws


def test_coulomb_force_opposes_slip_with_magnitude_mu_fn():
    # mu = 0.3, F_N = 2 N -> |F_T| = 0.6 N; slip (3, 4, 0) -> unit (0.6, 0.8, 0)
    # -> F_T = (-0.36, -0.48, 0) N.
    f = c.coulomb_tangential_force_N(0.3, 2.0, [3.0, 4.0, 0.0])
    np.testing.assert_allclose(f, [-0.36, -0.48, 0.0])
    rng = np.random.default_rng(2)
    for dim in (2, 3):
        v = rng.normal(size=(50, dim))
        fn = rng.uniform(-0.1, 5.0, size=50)  # a few tensile, end-of-contact forces
        f = c.coulomb_tangential_force_N(0.3, fn, v)
        np.testing.assert_allclose(np.linalg.norm(f, axis=1), 0.3 * np.abs(fn), rtol=1e-12)
        cosine = np.sum(f * v, axis=1) / (np.linalg.norm(f, axis=1) * np.linalg.norm(v, axis=1))
        np.testing.assert_allclose(cosine, -1.0, rtol=1e-12)
    # Zero slip, zero force (and no NaN).
    np.testing.assert_array_equal(c.coulomb_tangential_force_N(0.3, [2.0, 1.0],
                                                               [[0, 0, 0], [0, 0, 0]]), 0.0)


def test_history_spring_sticks_then_caps_at_coulomb_then_unloads():
    # kt = 1000 N/m, slip 0.01 m/s, dt = 1 ms: the spring stretches 1e-5 m per step and
    # the force grows by 0.01 N per step up to the cap mu F_N = 0.3 * 10 = 3 N, which is
    # reached at step 300.
    kt, mu, fn, dt = 1000.0, 0.3, 10.0, 1e-3
    v = np.array([0.01, 0.0, 0.0])
    xi = np.zeros(3)
    for step in range(1, 401):
        f, xi = c.tangential_spring_force_N(kt, 0.0, xi, v, mu, fn, dt)
        if step < 300:
            np.testing.assert_allclose(f, [-0.01 * step, 0, 0], rtol=1e-9)
        else:
            np.testing.assert_allclose(f, [-3.0, 0, 0], rtol=1e-12)
    # History was reset to the spring length of the cap: xi = 3 N / kt = 3e-3 m.
    np.testing.assert_allclose(xi, [3e-3, 0, 0], rtol=1e-12)
    # Reversed slip unloads elastically at once: 3 - 1000 * 1e-5 = 2.99 N.
    f, xi = c.tangential_spring_force_N(kt, 0.0, xi, -v, mu, fn, dt)
    np.testing.assert_allclose(f, [-2.99, 0, 0], rtol=1e-12)


def test_history_spring_cap_includes_dashpot():
    # xi = 1e-3 m after the step, kt = 1000, gamma_t = 50 kg/s, v = 0.02 m/s:
    # trial = -1 - 1 = -2 N, capped at 0.3 * 5 = 1.5 N; xi = (1.5 - 1) / 1000 = 5e-4 m.
    f, xi = c.tangential_spring_force_N(1000.0, 50.0, [[0.98e-3, 0.0]], [[0.02, 0.0]],
                                        0.3, [5.0], 1e-3)
    np.testing.assert_allclose(f, [[-1.5, 0.0]], rtol=1e-12)
    np.testing.assert_allclose(xi, [[5e-4, 0.0]], rtol=1e-12)


# ---------------------------------------------------------------------- coarse-graining


def test_parcel_counts_thesis_tables():
    # Table 5.3: 28 mm parcels of 17 mm glass, (28/17)^3 = 4.468 -> 4.47;
    # 18 mm parcels of 11 mm wax, (18/11)^3 = 4.382 -> 4.38.
    assert c.parcel_count_from_diameters(0.028, 0.017) == pytest.approx(4.47, abs=5e-3)
    assert c.parcel_count_from_diameters(0.018, 0.011) == pytest.approx(4.38, abs=5e-3)
    # Table 5.2: 3 wax particles of 11 mm -> 11 * 3^(1/3) = 15.86 mm (table: 0.016 m).
    assert c.parcel_diameter_m(0.011, 3.0) == pytest.approx(0.0158647, rel=1e-5)
    n_p = np.array([1.0, 3.0, 4.47])
    np.testing.assert_allclose(c.parcel_count_from_diameters(c.parcel_diameter_m(0.011, n_p),
                                                             0.011), n_p)
    # Equal density: the parcel holds the mass of its N_p particles.
    np.testing.assert_allclose(_sphere_mass(900.0, c.parcel_diameter_m(0.011, 4.38)),
                               4.38 * _sphere_mass(900.0, 0.011), rtol=1e-12)
    np.testing.assert_allclose(c.parcel_contact_force_scale(n_p), n_p)
    with pytest.raises(ConfigError, match="N_p"):
        c.parcel_contact_force_scale(0.5)
    with pytest.raises(ConfigError, match="d_parcel_m / d_particle_m"):
        c.parcel_count_from_diameters(0.01, 0.011)


@pytest.mark.parametrize("m_other", ["parcel", "wall"])
def test_sakai_scaled_parcel_collides_like_its_particles(m_other):
    # Glass, Table 5.1: rho = 2500, d = 17 mm, K = 6000 N/m (wall 2000), eta = 0.9;
    # parcels of Table 5.3, N_p = 4.47.
    n_p = c.parcel_count_from_diameters(0.028, 0.017)
    m = _sphere_mass(2500.0, 0.017)
    k = 6000.0 if m_other == "parcel" else 2000.0
    m2 = m if m_other == "parcel" else np.inf
    scale = c.parcel_contact_force_scale(n_p)
    m_pa = _sphere_mass(2500.0, 0.028)
    assert m_pa == pytest.approx(n_p * m, rel=1e-12)
    m2_pa = m_pa if m_other == "parcel" else np.inf

    m12, m12_pa = c.reduced_mass_kg(m, m2), c.reduced_mass_kg(m_pa, m2_pa)
    t_coll = c.collision_time_s(k, m12, 0.9)
    t_coll_pa = c.collision_time_s(scale * k, m12_pa, 0.9)
    assert t_coll_pa == pytest.approx(t_coll, rel=1e-12)
    gamma = c.damping_coefficient_kg_s(m12, 0.9, t_coll)
    gamma_pa = c.damping_coefficient_kg_s(m12_pa, 0.9, t_coll_pa)
    assert gamma_pa == pytest.approx(scale * gamma, rel=1e-12)
    # At the same overlap and normal velocity, the parcel feels N_p times the force.
    assert c.normal_force_N(scale * k, 1e-4, gamma_pa, 0.05) == pytest.approx(
        scale * c.normal_force_N(k, 1e-4, gamma, 0.05), rel=1e-12)

    dt = t_coll / 500
    particle = c.integrate_head_on_collision(m, m2, k, 0.9, 0.2, dt)
    parcel = c.integrate_head_on_collision(m_pa, m2_pa, scale * k, 0.9, 0.2, dt)
    assert parcel.restitution == pytest.approx(particle.restitution, rel=1e-10)
    assert parcel.contact_duration_s == pytest.approx(particle.contact_duration_s, rel=1e-10)
    assert parcel.max_overlap_m == pytest.approx(particle.max_overlap_m, rel=1e-10)
    assert parcel.restitution == pytest.approx(0.9, rel=5e-3)
    # Without the Sakai factor the parcel collision lasts sqrt(N_p) times longer
    # (restitution is still eta: Eq. 23 follows the mass, as Di Renzo et al. note).
    unscaled = c.integrate_head_on_collision(m_pa, m2_pa, k, 0.9, 0.2, dt)
    assert unscaled.contact_duration_s == pytest.approx(
        math.sqrt(n_p) * particle.contact_duration_s, rel=1e-2)
    assert unscaled.restitution == pytest.approx(0.9, rel=5e-3)


# ----------------------------------------------------------------------- numba kernels


def test_numba_kernels_agree_with_numpy():
    rng = np.random.default_rng(3)
    n = 200
    m1 = rng.uniform(1e-4, 1e-1, n)
    m2 = np.where(rng.uniform(size=n) < 0.2, np.inf, rng.uniform(1e-4, 1e-1, n))
    k = rng.uniform(100.0, 5000.0, n)
    eta = rng.uniform(0.05, 1.0, n)
    overlap = rng.uniform(-1e-3, 2e-3, n)
    v_n = rng.normal(size=n)
    m12 = c.reduced_mass_kg(m1, m2)
    t_coll = c.collision_time_s(k, m12, eta)
    gamma = c.damping_coefficient_kg_s(m12, eta, t_coll)
    force = {clip: c.normal_force_N(k, overlap, gamma, v_n, clip_tensile=clip)
             for clip in (False, True)}
    v_t = rng.normal(size=(n, 3))
    v_t[:10] = 0.0
    xi = rng.normal(size=(n, 3)) * 1e-3
    f_c = c.coulomb_tangential_force_N(0.3, force[False], v_t)
    f_s, xi_s = c.tangential_spring_force_N(800.0, 0.5, xi, v_t, 0.3, force[False], 1e-4)
    for i in range(n):
        assert c.reduced_mass_nb(m1[i], m2[i]) == pytest.approx(m12[i], rel=1e-14)
        assert c.collision_time_nb(k[i], m12[i], eta[i]) == pytest.approx(t_coll[i], rel=1e-14)
        assert c.damping_coefficient_nb(m12[i], eta[i], t_coll[i]) == pytest.approx(
            gamma[i], rel=1e-14, abs=1e-300)
        for clip in (False, True):
            assert c.normal_force_nb(k[i], overlap[i], gamma[i], v_n[i], clip) == pytest.approx(
                force[clip][i], rel=1e-14, abs=1e-300)
        np.testing.assert_allclose(c.coulomb_tangential_force_nb(0.3, force[False][i], *v_t[i]),
                                   f_c[i], rtol=1e-14, atol=1e-300)
        out = c.tangential_spring_force_nb(800.0, 0.5, *xi[i], *v_t[i], 0.3, force[False][i], 1e-4)
        np.testing.assert_allclose(out[:3], f_s[i], rtol=1e-13, atol=1e-300)
        np.testing.assert_allclose(out[3:], xi_s[i], rtol=1e-13, atol=1e-300)
