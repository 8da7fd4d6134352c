"""Grid properties of the reduced 1D shaft gasifier: where the tuyere gas enters the cells."""

import numpy as np
import pytest

from cdmelt.toolkit.errors import ConfigError
from cdmelt.reduced.gasifier1d import GasifierParams
from cdmelt.reduced.gasifier1d import gas as gasmod
from cdmelt.reduced.gasifier1d.grid import build_grid, zone_fractions

O2, N2 = gasmod.SPECIES.index("O2"), gasmod.SPECIES.index("N2")


def _cylinder(**changes):
    """A cylindrical shaft (1 m), main tuyeres at 0.15 m, 77 cells of 0.05 m."""
    return GasifierParams(bottom_diameter_m=1.0, top_diameter_m=1.0, height_m=4.0, main_tuyere_height_m=0.15,
                          n_cells=77, **changes)


def test_main_tuyere_gas_enters_uniformly_over_its_blast_height():
    """Blast height 0.12 m over cells of 0.05 m in a cylinder: shares 0.05/0.12, 0.05/0.12, 0.02/0.12 in the
    three bottom cells, nothing above; the flows sum to those of the same blast put into the bottom cell (0 m),
    and the secondary air stays in the cell holding its level (1.5 m)."""
    spread = _cylinder(main_tuyere_blast_height_m=0.12)
    point = _cylinder(main_tuyere_blast_height_m=0.0)
    grid = build_grid(spread)
    sec = grid.secondary_cell
    F, H = gasmod.tuyere_flows(spread, grid)
    F0, H0 = gasmod.tuyere_flows(point, build_grid(point))
    main_O2 = F0[0, O2]
    assert F[:3, O2] / main_O2 == pytest.approx([0.05 / 0.12, 0.05 / 0.12, 0.02 / 0.12], rel=1e-12)
    assert sec > 3 and np.all(F[3:sec] == 0.0) and np.all(F0[1:sec] == 0.0)
    assert F.sum(axis=0) == pytest.approx(F0.sum(axis=0), rel=1e-12)
    assert H.sum() == pytest.approx(H0.sum(), rel=1e-12)
    assert F[sec, N2] == F0[sec, N2] > 0.0 and np.all(F[sec + 1:] == 0.0)
    # the O2/N2 ratio of each share is the blast's: 0.30 / 0.70 in moles
    M = gasmod.molar_masses()
    for i in range(3):
        assert (F[i, O2] / M[O2]) / (F[i, N2] / M[N2]) == pytest.approx(0.30 / 0.70, rel=1e-12)


def test_zone_shares_follow_the_frustum_volume_in_a_cone():
    """In the conical default shaft a zone's shares are the volumes of its pieces: two cells that the zone covers
    whole get shares in the ratio of their volumes (the upper cell is wider), and the shares sum to 1."""
    p = GasifierParams(n_cells=77, height_m=4.0, main_tuyere_height_m=0.15)
    grid = build_grid(p)
    share = zone_fractions(p, grid, grid.z_lo_m[0], grid.z_hi_m[1])
    assert share.sum() == pytest.approx(1.0, rel=1e-14)
    assert share[1] / share[0] == pytest.approx(grid.volume_m3[1] / grid.volume_m3[0], rel=1e-12)
    assert share[1] > share[0] and np.all(share[2:] == 0.0)


@pytest.mark.parametrize("height", [-0.01, 1.36])
def test_blast_height_outside_the_main_to_secondary_zone_is_refused(height):
    with pytest.raises(ConfigError, match=r"main_tuyere_blast_height_m = .* must be in \[0, 1\.35\]"):
        GasifierParams(main_tuyere_blast_height_m=height)


def _tap_T_K(n_cells, **changes):
    """Steady tap temperature [K] of the scene at ``n_cells`` (window criterion), from the relaxed start or, where
    its life march fails, the swept one (the steady state is the march's either way)."""
    from cdmelt.toolkit.errors import CdmeltError
    from cdmelt.reduced.gasifier1d.run import run_steady
    from cdmelt.validation.cases_gasifier import base_params

    params = base_params(n_cells=n_cells, **changes)
    for start in ("relaxed", "sweep"):
        try:
            r, st = run_steady(params, start=start, criterion="window")
            break
        except CdmeltError:
            if start == "sweep":
                raise
    assert st.converged
    return r.metrics["slag_tap_T_K"][0]


@pytest.mark.slow
@pytest.mark.xfail(strict=True, reason="with the bed-conduction share per particle the steady tap at 80 / 160 / 320 "
                   "cells is 1519.5 / 1520.3 / 1508.7 K: the differences change sign (no observed order; "
                   "benchmarks/results/gasifier1d_grid_steady.md)")
def test_tap_temperature_converges_with_the_grid_with_the_gas_phase_flame():
    """The steady tap temperature at 80, 160 and 320 cells converges with an observed order above 0: the
    80-160 and 160-320 differences of one sign and the finer one smaller (model notes, section grid)."""
    f80, f160, f320 = (_tap_T_K(n) for n in (80, 160, 320))
    d1, d2 = f80 - f160, f160 - f320
    assert d1 * d2 > 0.0
    assert abs(d2) < abs(d1)
