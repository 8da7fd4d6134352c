"""The wax-layer case's probes (validation.cases_wax_layer): planes of cell fields and the map hook."""

from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

from cdmelt.fullmodel.setup import build_grid
from cdmelt.toolkit.scene import load_scene
from cdmelt.validation import cases_wax_layer as wl

CASES = Path(__file__).resolve().parents[1] / "validation" / "cases"


@pytest.fixture(scope="module")
def grid():
    return build_grid(load_scene(CASES / "wax_bed_full.toml"))   # 10 x 10 x 21 cells of 30 mm, cylinder


def test_top_view_is_linear_between_the_bracketing_layers(grid):
    # f = 2 + 10 z: at z = 0.15 m (between the centres 0.135 and 0.165 m) exactly 3.5 inside the column
    z = grid.origin_m[2] + (np.arange(grid.shape[2]) + 0.5) * grid.h[2]
    field = np.broadcast_to(2.0 + 10.0 * z, grid.shape)
    top = wl.plane_z(field, grid, 0.15)
    inside = grid.fluid[:, :, 4] & grid.fluid[:, :, 5]
    np.testing.assert_allclose(top[inside], 3.5, rtol=1e-14)
    assert np.all(np.isnan(top[~inside])) and inside.sum() == grid.fluid[:, :, 0].sum() > 60


def test_centre_plane_is_the_mean_of_the_two_rows_beside_y_0(grid):
    # f = y index: rows 4 and 5 beside y = 0 average to 4.5; outside the cylinder NaN
    field = np.broadcast_to(np.arange(grid.shape[1])[None, :, None], grid.shape).astype(float)
    side = wl.centre_plane(field, grid)
    assert side.shape == (grid.shape[0], grid.shape[2])
    ok = np.isfinite(side)
    np.testing.assert_allclose(side[ok], 4.5)
    assert ok[:, 0].sum() == 10 and ok.sum() == 10 * grid.shape[2]   # the centre rows span the whole diameter


def test_maps_are_kept_on_disk_and_read_back(tmp_path, grid):
    alpha_l = np.zeros(grid.shape)
    alpha_l[:, :, 5] = 0.02
    vel = np.ones((3,) + grid.shape)
    state = SimpleNamespace(time_s=70.0, fields=[None, SimpleNamespace(alpha=alpha_l)],
                            cell_velocity_m_s=lambda q: vel)
    run = SimpleNamespace(s=SimpleNamespace(grid=grid, state=state, dt_fluid_s=1.0), alpha_s=np.zeros(grid.shape))
    path = tmp_path / "maps.npz"
    maps = wl.Maps((70.0, 120.0), path=path)
    maps(run)
    assert sorted(maps.taken) == [70.0]
    again = wl.Maps((70.0, 120.0), path=path)
    np.testing.assert_array_equal(again.taken[70.0]["alpha_liquid_top"], maps.taken[70.0]["alpha_liquid_top"])
    top = again.taken[70.0]["alpha_liquid_top"]
    np.testing.assert_allclose(top[np.isfinite(top)], 0.01)   # half-way between layer 4 (0) and 5 (0.02)
