"""Radiation between the particles of neighbouring cells (fullmodel.dem.radiation): an exact ledger, the
correlation's face flux on a column, the 1D gasifier's exchange on the same column, nothing in an isothermal
bed, a monotone implicit step far beyond the explicit bound, and refused input."""

import doctest
import math
from types import SimpleNamespace

import numpy as np
import pytest

from cdmelt.fullmodel.coupling import make_kernel
from cdmelt.fullmodel.dem import radiation
from cdmelt.fullmodel.dem.radiation import (VOIDAGE_DENSEST, bed_cells, bed_radiation_J, cell_conductivity_W_mK,
                                            face_conductances_W_K, mapping_matrix, radiation_data,
                                            radiation_data_from_scene)
from cdmelt.fullmodel.grid import Grid, Patch, cylinder_mask
from cdmelt.reduced.gasifier1d.conduction import bed_conduction_W
from cdmelt.reduced.gasifier1d.conduction import face_conductances_W_K as gasifier1d_faces
from cdmelt.reduced.gasifier1d.grid import Grid as Grid1D
from cdmelt.toolkit.correlations import breitbach_barthels_conductivity_W_mK as k_rad
from cdmelt.toolkit.errors import ConfigError
from cdmelt.toolkit.scene import load_scene

E, K_S, RHO_CP = 0.9, 1.0, 2.0e6           # emissivity, particle conductivity [W/(m K)], rho c_p [J/(m^3 K)]
DATA = radiation_data(E, K_S)


def _one_per_cell(grid, alpha_s, d_m, T_cell):
    """One parcel at the centre of each fluid cell holding the solid fraction alpha_s (flat cell indices)."""
    T_cell = np.broadcast_to(np.asarray(T_cell, float), grid.shape)
    cells = np.flatnonzero(grid.fluid.ravel())
    ijk = np.array(np.unravel_index(cells, grid.shape)).T
    x = np.asarray(grid.origin_m) + (ijk + 0.5) * grid.h
    n_p = np.full(cells.size, alpha_s * grid.cell_volume_m3 / (math.pi * d_m**3 / 6.0))
    d = np.full(cells.size, d_m)
    C = RHO_CP * n_p * math.pi * d**3 / 6.0
    return cells, x, d, n_p, T_cell.ravel()[cells].copy(), C


def _random_bed(rng, grid, n):
    """n particles of mixed size and heat capacity at random places in the fluid cells, 1200-1900 K."""
    lo, hi = np.asarray(grid.origin_m), np.asarray(grid.origin_m) + np.asarray(grid.lengths_m)
    x = rng.uniform(lo, hi, size=(4 * n, 3))
    ijk = np.minimum(((x - lo) / grid.h).astype(int), np.array(grid.shape) - 1)
    x = x[grid.fluid[tuple(ijk.T)]][:n]
    d = rng.uniform(0.01, 0.03, x.shape[0])
    n_p = rng.uniform(5.0, 40.0, x.shape[0])
    C = rng.uniform(1.0e6, 3.0e6, x.shape[0]) * n_p * np.pi * d**3 / 6.0
    T = rng.uniform(1200.0, 1900.0, x.shape[0])
    return x, d, n_p, T, C


def test_the_docstring_example_runs():
    assert doctest.testmod(radiation, optionflags=doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE).failed == 0


@pytest.mark.parametrize("kernel", ["cell", "gaussian"])
@pytest.mark.parametrize("method", ["implicit", "explicit"])
def test_the_heat_over_all_particles_sums_to_zero(kernel, method):
    rng = np.random.default_rng(7)
    g = Grid((6, 6, 5), (0.3, 0.3, 0.25), patches={"x-": Patch("symmetry")})
    g.solid_mask = cylinder_mask(g, 0.3)
    x, d, n_p, T, C = _random_bed(rng, g, 600)
    x[:, 2] = np.minimum(x[:, 2], 0.12)                     # the top cells hold no particles (3 sigma < 0.08)
    k = make_kernel(g, kernel, particle_diameter_m=0.06)
    hot = radiation_data(E, K_S, wall_T_K=2000.0)
    dt = 50.0 if method == "implicit" else 0.5 * bed_radiation_J(g, k, x, d, n_p, T, C, hot, 1.0).dt_explicit_max_s
    step = bed_radiation_J(g, k, x, d, n_p, T, C, DATA, dt, method=method)
    assert np.isnan(step.T_cell_K[..., -1]).all() and step.wall_J == 0.0
    assert abs(step.heat_J.sum()) <= 1e-12 * np.abs(step.heat_J).sum()
    assert np.abs(step.heat_J).max() > 1e-3 * (C * T).max() / 1e3  # the bed does exchange
    # with a wall temperature the particles' sum is the walls' heat
    hot_wall = bed_radiation_J(g, k, x, d, n_p, T, C, hot, dt, method=method)
    assert hot_wall.wall_J > 0.0
    assert hot_wall.heat_J.sum() == pytest.approx(hot_wall.wall_J, rel=1e-12, abs=1e-12 * np.abs(hot_wall.heat_J).sum())


def _column(n_cells, T_cell, alpha_s=0.6, d_m=0.02, side_m=0.1, h_m=0.1):
    g = Grid((1, 1, n_cells), (side_m, side_m, n_cells * h_m))
    return g, _one_per_cell(g, alpha_s, d_m, np.asarray(T_cell, float).reshape(1, 1, -1))


def test_a_linear_temperature_field_carries_the_correlations_face_flux():
    n, d, A, h = 12, 0.02, 0.01, 0.1
    T = 1500.0 + 1.0 * np.arange(n)                         # 10 K/m upward
    g, (cells, x, dd, n_p, Tp, C) = _column(n, T, d_m=d)
    dt = 1e-3
    step = bed_radiation_J(g, cells, x, dd, n_p, Tp, C, DATA, dt, method="explicit")
    Q = step.heat_J / dt                                    # one particle per cell, in cell order
    q_face = np.cumsum(Q)[:-1]                              # heat rate down through face f (from cell f + 1 to f)
    k_lo, k_hi = k_rad(T[:-1], d, 0.4, E, K_S), k_rad(T[1:], d, 0.4, E, K_S)
    series = A / h * 2.0 * k_lo * k_hi / (k_lo + k_hi) * (T[1:] - T[:-1])
    np.testing.assert_allclose(q_face, series, rtol=1e-12)
    # = k_rad at the face temperature times A dT/dx, to the second order of the cell's temperature step
    at_face = k_rad(0.5 * (T[:-1] + T[1:]), d, 0.4, E, K_S) * A * 10.0
    np.testing.assert_allclose(q_face, at_face, rtol=2e-6)
    assert abs(Q.sum()) <= 1e-12 * np.abs(Q).sum()           # the top's loss is the bottom's gain


def test_a_column_exchanges_as_the_1d_gasifiers_bed():
    n, d, D = 8, 0.03, 0.5
    side = math.sqrt(math.pi) / 2.0 * D                      # square of the shaft's cross-section
    T = np.array([1750.0, 1700.0, 1500.0, 1650.0, 1400.0, 1300.0, 1320.0, 1250.0])
    g, (cells, x, dd, n_p, Tp, C) = _column(n, T, d_m=d, side_m=side, h_m=0.2)
    params = SimpleNamespace(bed_voidage=0.4, bed_emissivity=E, bed_particle_conductivity_W_mK=K_S, height_m=1.6,
                             bottom_diameter_m=D, top_diameter_m=D)
    edges = np.linspace(0.0, 1.6, n + 1)
    z = 0.5 * (edges[:-1] + edges[1:])
    grid1d = Grid1D(edges[:-1], edges[1:], z, np.full(n, math.pi * D**2 / 4), None, None, 0, 0)
    G1 = gasifier1d_faces(params, grid1d, T, np.full(n, d), np.ones(n, bool))
    faces = face_conductances_W_K(g, cell_conductivity_W_mK(bed_cells(g, mapping_matrix(g, cells), dd, n_p, Tp, C),
                                                            DATA))
    np.testing.assert_allclose(faces.G_W_K, G1, rtol=1e-12)
    dt = 300.0
    step = bed_radiation_J(g, cells, x, dd, n_p, Tp, C, DATA, dt)
    np.testing.assert_allclose(step.heat_J / dt, bed_conduction_W(C.copy(), T, G1, dt), rtol=1e-9,
                               atol=1e-12 * np.abs(step.heat_J / dt).max())


@pytest.mark.parametrize("kernel", ["cell", "gaussian"])
def test_an_isothermal_bed_exchanges_nothing(kernel):
    rng = np.random.default_rng(3)
    g = Grid((5, 4, 6), (0.25, 0.2, 0.3))
    x, d, n_p, _, C = _random_bed(rng, g, 500)
    T = np.full(C.size, 1650.0)
    for data in (DATA, radiation_data(E, K_S, wall_T_K=1650.0)):
        step = bed_radiation_J(g, make_kernel(g, kernel, particle_diameter_m=0.06), x, d, n_p, T, C, data, 100.0)
        assert np.abs(step.heat_J / C).max() < 1e-10           # temperature change [K] of round-off only
        assert abs(step.wall_J) <= 1e-10 * C.sum()


def test_a_hot_spot_relaxes_without_overshoot_at_100_times_the_explicit_step():
    g = Grid((7, 7, 7), (0.35, 0.35, 0.35), patches={"z+": Patch("symmetry")})
    T0 = np.full(g.shape, 1200.0)
    T0[3, 3, 3] = 1800.0
    cells, x, d, n_p, T, C = _one_per_cell(g, 0.6, 0.02, T0)
    dt_max = bed_radiation_J(g, cells, x, d, n_p, T, C, DATA, 1.0).dt_explicit_max_s
    dt = 100.0 * dt_max
    with pytest.raises(ConfigError, match=r"dt_s = .*cell \(\d, \d, \d\).*allowed dt_s <"):
        bed_radiation_J(g, cells, x, d, n_p, T, C, DATA, dt, method="explicit")
    energy = C @ T
    T_prev_max = T.max()
    for _ in range(5):
        step = bed_radiation_J(g, cells, x, d, n_p, T, C, DATA, dt)
        T = T + step.heat_J / C
        assert T.min() >= 1200.0 - 1e-9 and T.max() <= 1800.0 + 1e-9
        assert T.max() < T_prev_max                         # the spot cools at every step
        T_prev_max = T.max()
        np.testing.assert_allclose(step.T_cell_K.ravel()[cells], T, rtol=1e-12)
    assert C @ T == pytest.approx(energy, rel=1e-13)
    assert T.max() - T.min() < 0.2 * 600.0                  # far along towards the mean
    # with a wall temperature the bed stays within [min(T, T_wall), max(T, T_wall)] as well
    hot = radiation_data(E, K_S, wall_T_K=2000.0)
    step = bed_radiation_J(g, cells, x, d, n_p, np.full(C.size, 1200.0), C, hot, 1e3 * dt_max)
    T1 = 1200.0 + step.heat_J / C
    assert T1.min() >= 1200.0 and T1.max() <= 2000.0 + 1e-9 and T1.max() > 1900.0
    assert np.nanmax(step.T_cell_K[:, :, -1]) < np.nanmax(step.T_cell_K[:, :, 0])  # the symmetry top is adiabatic


def test_a_loose_cell_conducts_as_its_share_of_packed_bed():
    g = Grid((1, 1, 4), (0.1, 0.1, 0.4))
    cells, x, d, n_p, T, C = _one_per_cell(g, 1.0, 0.02, 1500.0)
    alpha = np.array([0.8, 0.55, 0.2, 1e-6])
    cells_k = bed_cells(g, mapping_matrix(g, cells), d, n_p * alpha, T, C)
    np.testing.assert_allclose(cells_k.alpha_s.ravel(), alpha, rtol=1e-12)
    k = cell_conductivity_W_mK(cells_k, DATA).ravel()
    packed = 1.0 - DATA.voidage_max
    assert k[0] == pytest.approx(k_rad(1500.0, 0.02, VOIDAGE_DENSEST, E, K_S), rel=1e-12)   # read denser than possible
    assert k[1] == pytest.approx(k_rad(1500.0, 0.02, 0.45, E, K_S), rel=1e-12)               # packed: its own voidage
    assert k[2] == pytest.approx(0.2 / packed * k_rad(1500.0, 0.02, DATA.voidage_max, E, K_S), rel=1e-12)
    assert k[3] == pytest.approx(1e-6 / packed * k_rad(1500.0, 0.02, DATA.voidage_max, E, K_S), rel=1e-12)


@pytest.mark.parametrize("kwargs, key", [
    (dict(emissivity=-0.1), "emissivity"), (dict(emissivity=1.5), "emissivity"),
    (dict(particle_conductivity_W_mK=0.0), "particle_conductivity_W_mK"),
    (dict(voidage_max=0.95), "voidage_max"), (dict(wall_T_K=-5.0), "wall_T_K"),
])
def test_bad_material_data_is_refused_by_key_and_range(kwargs, key):
    args = dict(emissivity=E, particle_conductivity_W_mK=K_S) | kwargs
    with pytest.raises(ConfigError, match=rf"{key} = .*allowed [\[(]"):
        radiation_data(**args)


def test_bad_particle_arrays_and_steps_are_refused_by_key():
    g = Grid((1, 1, 3), (0.1, 0.1, 0.3))
    cells, x, d, n_p, T, C = _one_per_cell(g, 0.6, 0.02, 1500.0)
    bad_T = T.copy()
    bad_T[1] = -3.0
    cases = [((cells, x, d, n_p, bad_T, C, DATA, 1.0), r"T_K\[1\] = -3.0: allowed \(0, inf\)"),
             ((cells, x, d, n_p, T, np.full(3, np.nan), DATA, 1.0), r"heat_capacity_J_K\[0\] = nan"),
             ((cells, x, d[:2], n_p, T, C, DATA, 1.0), r"d_m has 2 entries; expected 3"),
             ((np.array([0, 1, 3]), x, d, n_p, T, C, DATA, 1.0), r"mapping\[2\] = 3: allowed flat cell indices \[0, 2\]"),
             ((cells, x, d, n_p, T, C, DATA, 0.0), r"dt_s = 0.0: allowed \(0, inf\]")]
    for args, message in cases:
        with pytest.raises(ConfigError, match=message):
            bed_radiation_J(g, *args)
    with pytest.raises(ConfigError, match=r"method = 'rk4'; allowed"):
        bed_radiation_J(g, cells, x, d, n_p, T, C, DATA, 1.0, method="rk4")
    masked = Grid((1, 1, 3), (0.1, 0.1, 0.3), solid_mask=np.array([[[False, True, False]]]))
    with pytest.raises(ConfigError, match=r"mapping\[1\] = 1 is a masked"):
        bed_radiation_J(masked, cells, x, d, n_p, T, C, DATA, 1.0)


def test_the_scene_gives_the_1d_gasifiers_bed_data():
    import cdmelt

    scene = load_scene(cdmelt.example_scene("gasifier.toml"))
    data = radiation_data_from_scene(scene, wall_T_K=900.0)
    assert (data.emissivity, data.particle_conductivity_W_mK, data.wall_T_K) == (
        scene.gasifier.bed_emissivity, scene.gasifier.bed_particle_conductivity_W_mK, 900.0)
    with pytest.raises(ConfigError, match=r"gasifier.bed_emissivity: .*lacks"):
        radiation_data_from_scene(load_scene(cdmelt.example_scene("wax_bed_full.toml")))


def test_the_iterative_solve_of_a_large_bed_meets_the_direct_one(monkeypatch):
    g = Grid((9, 9, 9), (0.45, 0.45, 0.45))
    rng = np.random.default_rng(11)
    cells, x, d, n_p, T, C = _one_per_cell(g, 0.6, 0.02, rng.uniform(1200.0, 1800.0, g.shape))
    dt = 100.0 * bed_radiation_J(g, cells, x, d, n_p, T, C, DATA, 1.0).dt_explicit_max_s
    direct = bed_radiation_J(g, cells, x, d, n_p, T, C, DATA, dt)
    monkeypatch.setattr(radiation, "DIRECT_MAX_CELLS", 0)
    iterative = bed_radiation_J(g, cells, x, d, n_p, T, C, DATA, dt)
    np.testing.assert_allclose(iterative.T_cell_K, direct.T_cell_K, rtol=0.0, atol=1e-8)
    assert abs(iterative.heat_J.sum()) <= 1e-12 * np.abs(iterative.heat_J).sum()
    T1 = T + iterative.heat_J / C
    assert T1.min() >= T.min() - 1e-8 and T1.max() <= T.max() + 1e-8
