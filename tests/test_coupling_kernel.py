"""Particle-to-cell kernels: conservation, placement, symmetry, masks, adjointness,
bandwidth by hand and cells smaller than the particle (thesis §4.2.3)."""
import math

import numpy as np
import pytest

from cdmelt.fullmodel.coupling import CellSources, build_coupling, make_kernel
from cdmelt.fullmodel.dem import Particles
from cdmelt.fullmodel.grid import Grid, cylinder_mask
from cdmelt.toolkit.errors import ConfigError


def _grid(shape=(8, 7, 6), lengths=(0.16, 0.14, 0.12), mask_diameter=None):
    g = Grid(shape, lengths)
    if mask_diameter is not None:
        g = Grid(shape, lengths, solid_mask=cylinder_mask(g, mask_diameter))
    return g


def _inside(grid, n, rng, margin=0.0):
    lo = np.asarray(grid.origin_m) + margin
    hi = lo + np.asarray(grid.lengths_m) - 2 * margin
    return rng.uniform(lo, hi, (n, 3))


@pytest.mark.parametrize("name", ["cell", "gaussian"])
@pytest.mark.parametrize("mask", [None, 0.13])
def test_deposit_conserves_totals_and_masked_cells_get_nothing(name, mask):
    rng = np.random.default_rng(0)
    g = _grid(mask_diameter=mask)
    k = make_kernel(g, name, 6.0, particle_diameter_m=0.03)
    x = _inside(g, 200, rng)
    vol = rng.uniform(1e-6, 2e-5, 200)
    dep = k.deposit(x, vol)
    assert dep.sum() == pytest.approx(vol.sum(), rel=1e-13)
    assert np.all(dep[g.solid_mask] == 0.0)
    W = k.matrix(x)
    np.testing.assert_allclose(np.asarray(W.sum(axis=1)).ravel(), 1.0, rtol=0, atol=1e-14)
    vec = k.deposit(x, np.stack([vol, 2 * vol, -vol], axis=1))
    assert vec.shape == g.shape + (3,)
    np.testing.assert_allclose(vec.reshape(-1, 3).sum(axis=0), [vol.sum(), 2 * vol.sum(), -vol.sum()], rtol=1e-13)
    if mask is not None:
        assert g.solid_mask.any() and np.count_nonzero(dep[g.fluid]) > 0


def test_cell_kernel_puts_the_particle_in_its_cell():
    g = _grid()  # cells of 0.02 m
    k = make_kernel(g, "cell")
    x = [[0.031, 0.079, 0.119], [0.0, 0.14, 0.05]]   # by hand: cells (1, 3, 5) and (0, 6, 2) (on the box faces)
    dep = k.deposit(x, [2.0, 3.0])
    assert dep[1, 3, 5] == 2.0 and dep[0, 6, 2] == 3.0
    assert np.count_nonzero(dep) == 2


def test_cell_kernel_moves_a_centre_in_a_wall_cell_to_the_nearest_fluid_cell():
    # the point lies 0.074 m from the axis, inside the 0.075 m radius, but in
    # cell (0, 4, 0), whose centre lies 0.08 m from the axis: a wall cell
    g = _grid((9, 9, 2), (0.18, 0.18, 0.04), mask_diameter=0.15)
    k = make_kernel(g, "cell")
    x = [[0.016, 0.09, 0.01]]
    assert g.solid_mask[0, 4, 0] and not g.solid_mask[1, 4, 0]
    dep = k.deposit(x, [1.0])
    assert dep[1, 4, 0] == 1.0   # the next cell inward, centre 0.014 m away


def test_gaussian_weights_by_hand_and_symmetric():
    # a particle at the centre of cell (5, 5, 5) of an 11^3 grid of h = 0.01 m,
    # a = 6: sigma = h / sqrt(12); the cut at 3 sigma = 0.866 h keeps one
    # neighbour per side. 1D share of the own cell erf(h / (2 sqrt(2) sigma)) =
    # erf(sqrt(6) / 2) = 0.916735, of the three cells erf(3 h / (2 sqrt(2) sigma))
    # = erf(1.5 sqrt(6)); after renormalising the product the own cell holds
    # (0.916735 / erf(3.674235))^3.
    g = Grid((11, 11, 11), (0.11, 0.11, 0.11))
    k = make_kernel(g, "gaussian", 6.0)
    assert k.sigma_m == pytest.approx(0.01 / math.sqrt(12.0), rel=1e-14)
    dep = k.deposit([[0.055, 0.055, 0.055]], [1.0])
    own = (math.erf(math.sqrt(6.0) / 2) / math.erf(1.5 * math.sqrt(6.0))) ** 3
    assert dep[5, 5, 5] == pytest.approx(own, rel=1e-12)
    assert own == pytest.approx(0.770436, rel=1e-5)
    assert np.count_nonzero(dep) == 27
    for axis in range(3):
        np.testing.assert_allclose(dep, np.flip(dep, axis=axis), rtol=1e-13, atol=0)
    np.testing.assert_allclose(dep, np.transpose(dep, (1, 2, 0)), rtol=1e-13, atol=0)
    # off-centre: a particle and its mirror image about the mid-planes give mirrored deposits
    x = np.array([0.0523, 0.0581, 0.0547])
    k = make_kernel(g, "gaussian", 6.0, particle_diameter_m=0.03)
    dep = k.deposit([x], [1.0])
    np.testing.assert_allclose(k.deposit([0.11 - x], [1.0]), np.flip(dep), rtol=1e-12, atol=1e-18)
    assert np.count_nonzero(dep) > 27


def test_bandwidth_by_hand_for_the_thesis_meshes():
    # thesis §4.2.1: 36 mm ice sphere, cells of 47.9 mm (ratio 1.33) and 23.9 mm (0.66)
    d = 0.036
    for h, expected in ((0.0479, max(0.0479 / math.sqrt(12), d / math.sqrt(2 * math.pi))),
                        (0.0239, d / math.sqrt(2 * math.pi))):
        k = make_kernel(Grid((5, 5, 5), (5 * h,) * 3), "gaussian", 6.0, particle_diameter_m=d)
        assert k.sigma_m == pytest.approx(expected, rel=1e-14)
    # 47.9 mm: the cell term 0.01383 m is below the particle term 0.01436 m (ratio 1.33 < sqrt(6/pi) = 1.38)
    assert 0.0479 / math.sqrt(12) < d / math.sqrt(2 * math.pi)


def test_sample_is_the_adjoint_of_deposit():
    rng = np.random.default_rng(1)
    g = _grid(mask_diameter=0.13)
    k = make_kernel(g, "gaussian", 6.0, particle_diameter_m=0.05)
    x = _inside(g, 50, rng)
    a = rng.normal(size=50)
    f = rng.normal(size=g.shape)
    assert float(a @ k.sample(x, f)) == pytest.approx(float((k.deposit(x, a) * f).sum()), rel=1e-12)
    # a uniform field is seen unchanged (rows sum to one)
    np.testing.assert_allclose(k.sample(x, np.full(g.shape, 3.5)), 3.5, rtol=1e-14)
    vec = k.sample(x, np.stack([f, 2 * f], axis=-1))
    np.testing.assert_allclose(vec[:, 1], 2 * k.sample(x, f), rtol=1e-14)


def test_particle_outside_the_box_is_refused():
    k = make_kernel(_grid(), "gaussian")
    with pytest.raises(ConfigError, match="particle 1 .* outside the grid box"):
        k.matrix([[0.01, 0.01, 0.01], [0.17, 0.01, 0.01]])


def test_cell_smaller_than_the_particle():
    # thesis §4.2.3: the 36 mm ice sphere on the 23.9 mm mesh (cell-to-particle
    # ratio 0.66) ran stably with the Gaussian kernel. Its volume 2.443e-5 m3 is
    # 1.79 cell volumes: the cell kernel (and a Gaussian on the cell scale only)
    # overfill a cell, while sigma >= d / sqrt(2 pi) keeps the solid fraction
    # below pi / 6 anywhere the particle sits.
    d, h = 0.036, 0.0239
    g = Grid((9, 7, 7), (9 * h, 7 * h, 7 * h))
    p = Particles()
    p.add([[4.5 * h, 3.5 * h, 3.5 * h]], d, 920.0, 0)
    assert p.volume_m3[0] / g.cell_volume_m3 == pytest.approx(1.788, rel=1e-3)
    src = CellSources(g)
    for kernel in (make_kernel(g, "cell"), make_kernel(g, "gaussian", 6.0)):
        with pytest.raises(ConfigError, match=r"cell \(4, 3, 3\)"):
            build_coupling(kernel, p, [0.0], [0.0], src, 0.1)
    k = make_kernel(g, "gaussian", 6.0, particle_diameter_m=d)
    rng = np.random.default_rng(2)
    worst = 0.0
    for shift in rng.uniform(-0.5, 0.5, (20, 3)):
        p.x[0] = [(4.5 + shift[0]) * h, (3.5 + shift[1]) * h, (3.5 + shift[2]) * h]
        c = build_coupling(k, p, [0.0], [0.0], src, 0.1)
        assert c.alpha_s.sum() * g.cell_volume_m3 == pytest.approx(p.volume_m3[0], rel=1e-13)
        worst = max(worst, c.alpha_s.max())
    assert 0.3 < worst < math.pi / 6
