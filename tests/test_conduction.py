"""DEM contact conduction: two spheres and a sphere on a wall relax with the analytic time constant of the
Batchelor-O'Brien conductance; a chain of parcels conducts as the particles it stands for."""

import math

import numpy as np
import pytest
from scipy.linalg import eigh

from cdmelt.fullmodel.dem import Engine, PairTable, Particles, Plane
from cdmelt.fullmodel.dem.conduction import conduction_data, conduction_data_from_scene, contact_heat_rates_W
from cdmelt.toolkit.contact_conduction import contact_conductance_W_K, parcel_conductance_W_K, pair_contact_radius_m
from cdmelt.toolkit.errors import ConfigError
from cdmelt.toolkit.scene import load_scene

RHO, CP, K_GLASS, K_WAX = 2500.0, 840.0, 1.05, 0.25


def _engine(x, d, cls=0, n_p=1.0, walls=(), n_classes=1):
    p = Particles()
    p.add(np.asarray(x, float), d, RHO, cls, n_p=n_p)
    t = PairTable(n_classes)
    for a in range(n_classes):
        for b in list(range(n_classes)) + [t.wall]:
            t.set(a, b, 1000.0, 0.5)
    return Engine(p, t, 1e-5, walls=list(walls), gravity_m_s2=(0.0, 0.0, 0.0))


def _relax(engine, T0, data, heat_capacity, t_end, n_steps):
    """Classical RK4 of C dT/dt = Q(T) with the particles fixed."""
    T, dt = np.array(T0, float), t_end / n_steps
    rate = lambda T_: contact_heat_rates_W(engine, T_, data) / heat_capacity  # noqa: E731
    for _ in range(n_steps):
        k1 = rate(T)
        k2 = rate(T + 0.5 * dt * k1)
        k3 = rate(T + 0.5 * dt * k2)
        k4 = rate(T + dt * k3)
        T = T + dt / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)
    return T


def test_two_fixed_spheres_relax_with_the_analytic_time_constant():
    d, delta = 0.01, 1e-4                                       # glass and wax spheres overlapping 0.1 mm
    e = _engine([[0, 0, 0], [d - delta, 0, 0]], d, cls=np.array([0, 1]), n_classes=2)
    data = conduction_data([K_GLASS, K_WAX])
    r = d / 2
    a = math.sqrt(r * delta - delta**2 / 4)                     # intersection circle of equal spheres
    assert pair_contact_radius_m(r, r, d - delta) == pytest.approx(a, rel=1e-12)
    H = 4 * a * K_GLASS * K_WAX / (K_GLASS + K_WAX)
    C = e.p.mass_kg * CP
    tau = C[0] * C[1] / (H * (C[0] + C[1]))
    Q = contact_heat_rates_W(e, np.array([350.0, 300.0]), data)
    assert Q[1] == pytest.approx(H * 50.0, rel=1e-12) and Q[0] == -Q[1]
    T = _relax(e, [350.0, 300.0], data, C, 2 * tau, 400)
    assert (T[0] - T[1]) / 50.0 == pytest.approx(math.exp(-2.0), rel=1e-8)
    assert T @ C == pytest.approx(np.array([350.0, 300.0]) @ C, rel=1e-14)      # heat is conserved


def test_sphere_on_a_wall_relaxes_to_the_wall_temperature():
    d, delta, k_wall = 0.01, 5e-5, 16.0
    e = _engine([[0, 0, d / 2 - delta]], d, walls=[Plane((0, 0, 0), (0, 0, 1))])
    data = conduction_data([K_GLASS], k_wall_W_mK=k_wall, T_wall_K=[400.0])
    a = math.sqrt(2 * (d / 2) * delta - delta**2)
    H = contact_conductance_W_K(a, K_GLASS, k_wall)
    tau = e.p.mass_kg[0] * CP / H
    T = _relax(e, [300.0], data, e.p.mass_kg * CP, tau, 200)
    assert (400.0 - T[0]) / 100.0 == pytest.approx(math.exp(-1.0), rel=1e-8)
    adiabatic = conduction_data([K_GLASS])
    assert contact_heat_rates_W(e, np.array([300.0]), adiabatic)[0] == 0.0


def _conductance_matrix(engine, data):
    n = len(engine.p)
    K = np.zeros((n, n))
    for j in range(n):
        unit = np.zeros(n)
        unit[j] = 1.0
        K[:, j] = contact_heat_rates_W(engine, unit, data)
    return K


def _chain(n, d, delta, y=0.0, n_p=1.0):
    spacing = d * n_p ** (1 / 3) - delta
    return [[k * spacing, y, 0.0] for k in range(n)]


def test_chain_of_parcels_conducts_as_the_chain_of_particles():
    """10 parcels of N_p = 8 (l = 2, overlap 2 delta) against the l^2 = 4 chains of 20 particles they stand for.

    Steady conduction per cross-section is equal to round-off (the parcel law is N_p^(1/3) times the
    particle contact); the slowest relaxation mode differs only by the chain's discretisation,
    (1 - cos(pi/10)) / (4 (1 - cos(pi/20))) = 0.9938 of the particles', stated as within 1 %.
    """
    d, delta, n, n_p = 0.01, 1e-4, 10, 8.0
    l = 2
    parcels = _engine(_chain(n, d, l * delta, n_p=n_p), d, n_p=n_p)
    rows = [_chain(l * n, d, delta, y=1.5 * d * m) for m in range(l * l)]       # 4 chains, apart
    particles = _engine(np.concatenate(rows), d)
    data = conduction_data([K_GLASS])
    # steady: a linear temperature along x, the heat leaving the hot end per cross-section D^2 = (l d)^2
    G = 1000.0                                                   # K/m
    q_pa = -contact_heat_rates_W(parcels, 300.0 + G * parcels.p.x[:, 0], data)[0]
    q_p = -contact_heat_rates_W(particles, 300.0 + G * particles.p.x[:, 0], data)
    q_p_total = q_p[[m * l * n for m in range(l * l)]].sum()
    assert q_pa == pytest.approx(q_p_total, rel=1e-12)
    a_pa = pair_contact_radius_m(l * d / 2, l * d / 2, l * d - l * delta)
    H_p = contact_conductance_W_K(pair_contact_radius_m(d / 2, d / 2, d - delta), K_GLASS, K_GLASS)
    assert parcel_conductance_W_K(a_pa, K_GLASS, K_GLASS, n_p) == pytest.approx(l * H_p, rel=1e-12)
    # transient: slowest mode of C dT/dt = K T
    lam = []
    for e, chains in ((parcels, 1), (particles, l * l)):
        K = _conductance_matrix(e, data)
        assert np.allclose(K, K.T, rtol=0, atol=1e-15) and np.abs(K.sum(0)).max() < 1e-15
        vals = np.sort(eigh(-K, np.diag(e.p.mass_kg * CP), eigvals_only=True))
        assert np.abs(vals[:chains]).max() < 1e-9 * vals[chains]  # each chain's uniform mode
        lam.append(vals[chains])
    expected = (1 - math.cos(math.pi / n)) / (4 * (1 - math.cos(math.pi / (2 * n))))
    assert lam[0] / lam[1] == pytest.approx(expected, rel=1e-9)
    assert abs(lam[0] / lam[1] - 1) < 0.01


def test_conduction_refuses_a_class_without_conductivity():
    with pytest.raises(ConfigError, match=r"k_class_W_mK\[1\] = nan: .*allowed \(0, 500\]"):
        conduction_data([1.0, float("nan")])
    scene = load_scene("validation/cases/wax_bed.toml", ["solids.wax.material=\"msw\"",
                                                          "solids.wax.T_initial_K=300.0"])
    with pytest.raises(ConfigError, match=r"solids\[1\]\.conductivity_W_mK: contact conduction needs a conductivity "
                                          r"for class 'wax'; material 'msw' has none; allowed \(0\.0, 500\.0\]"):
        conduction_data_from_scene(scene)
    data = conduction_data_from_scene(load_scene("validation/cases/wax_bed.toml"))
    assert list(data.k_class_W_mK) == [1.05, 0.25]
