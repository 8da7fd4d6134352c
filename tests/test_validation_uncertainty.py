"""The uncertainty analysis of a sampled sweep (`validation.uncertainty`): bands over the steady cases only,
rank correlations that find a monotone dependence and none where there is none, the stopped cases'
correlation over all cases that ran, and the shaft's array elements under their names."""
import numpy as np
import pandas as pd
import pytest

from cdmelt.validation.uncertainty import load, ranking, summarise


@pytest.fixture()
def sweep_folder(tmp_path):
    rng = np.random.default_rng(3)
    n = 60
    x = rng.uniform(0.25, 0.35, n)            # the tap rises with it, monotonically
    noise = rng.uniform(0.0, 10.0, n)         # nothing depends on it
    d = rng.uniform(0.8, 1.2, n)
    status = np.where(np.arange(n) % 10 == 9, "failed", "done")
    steady = np.where(np.arange(n) % 10 == 8, False, True)
    tap = 1400.0 + 500.0 * x ** 2
    tap[~steady] = 9999.0                     # a case that did not settle must not enter the bands
    pd.DataFrame({"label": [f"s{i:03d}" for i in range(n)], "gasifier.main_tuyere_O2_mole_fraction": x,
                  "gasifier.wall_htc_W_m2K": noise, "geometry.size_m.0": d, "status": status,
                  "steady_converged": steady, "wall_s": 1.0, "slag_tap_T_K": tap,
                  "bed_surface_m": 1.0 - x, "error": np.where(status == "failed", "clogs", "")}
                 ).to_csv(tmp_path / "sweep.csv", index=False)
    return tmp_path, x, tap, status, steady


def test_bands_are_over_the_steady_cases_only(sweep_folder):
    folder, x, tap, status, steady = sweep_folder
    s = summarise(load([folder]))
    keep = (status == "done") & steady
    assert len(s.steady) == keep.sum() == 48
    np.testing.assert_allclose(s.bands["slag_tap_T_K"], np.percentile(tap[keep], [5, 50, 95]), rtol=1e-14)
    assert s.bands["slag_tap_T_K"][2] < 2000.0


def test_rank_correlation_finds_the_monotone_input_first(sweep_folder):
    folder, *_ = sweep_folder
    s = summarise(load([folder]))
    assert "geometry.bottom_diameter_m" in s.inputs and "geometry.size_m.0" not in s.inputs
    assert s.rho.loc["gasifier.main_tuyere_O2_mole_fraction", "slag_tap_T_K"] == pytest.approx(1.0, abs=1e-12)
    assert s.rho.loc["gasifier.main_tuyere_O2_mole_fraction", "bed_surface_m"] == pytest.approx(-1.0, abs=1e-12)
    assert abs(s.rho.loc["gasifier.wall_htc_W_m2K", "slag_tap_T_K"]) < 0.4
    assert ranking(s)[0] == "gasifier.main_tuyere_O2_mole_fraction"
    assert set(s.rho_stopped) == set(s.inputs) and len(s.failed) == 6
