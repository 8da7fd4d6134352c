"""Stability paths of the full model and the bed measures of thesis §4.3.3 (validation.cases_full_stability)."""

import math

import numpy as np
import pytest

from cdmelt.fullmodel.grid import Grid
from cdmelt.validation.cases_full import sphere_scene
from cdmelt.validation.cases_full_stability import (bed_fields, bed_porosity, interface_crossing_m, mid_plane_alpha,
                                             outcome_of, table_4_3, watched_run)


def test_table_4_3_has_the_twelve_pairs_of_the_thesis():
    # thesis Table 4.3: eta 0.3 -> K 1000; 0.6 -> 200, 600, 1000, 1400, 1800; 0.8 -> 400, 600, 1000, 1400, 1800;
    # 0.9 -> 1000 N/m
    expected = {(0.3, 1000.0), (0.9, 1000.0)} | {(0.6, K) for K in (200.0, 600.0, 1000.0, 1400.0, 1800.0)} | {
        (0.8, K) for K in (400.0, 600.0, 1000.0, 1400.0, 1800.0)}
    rows = table_4_3()
    assert len(rows) == 12
    assert {(eta, K) for _, eta, K, _ in rows} == expected
    for _, eta, K, overrides in rows:  # both contact pairs (ice-ice, ice-wall) get the same constants
        assert f"contacts.1.restitution={eta}" in overrides and f"contacts.1.spring_N_m={K}" in overrides


def test_bed_porosity_by_hand():
    # cells 1.0, 0.5, 0.8, 0.9 and one masked cell at 0.1: the bed is {0.5, 0.8}, porosity (0.5 + 0.8) / 2 = 0.65
    alpha = np.array([1.0, 0.5, 0.8, 0.9, 0.1]).reshape(5, 1, 1)
    fluid = np.array([True, True, True, True, False]).reshape(5, 1, 1)
    assert bed_porosity(alpha, fluid) == pytest.approx(0.65, rel=1e-15)
    assert math.isnan(bed_porosity(np.full((2, 1, 1), 0.9), np.ones((2, 1, 1), bool)))


def test_interface_crossing_by_hand():
    z = np.array([0.1, 0.2, 0.3])
    profiles = np.array([[1.0, 0.9, 0.6],    # 0.2 + (0.8 - 0.9) / (0.6 - 0.9) * 0.1 = 0.2333...
                         [0.7, 0.9, 0.6],    # already in the bed at the first sample
                         [1.0, 0.95, 0.85]])  # never reaches 0.8
    got = interface_crossing_m(profiles, z)
    assert got[0] == pytest.approx(0.2 + 0.1 / 3.0, rel=1e-12)
    assert got[1] == 0.1
    assert math.isnan(got[2])


def test_mid_plane_is_halfway_between_the_two_central_cells():
    grid = Grid((2, 4, 3), (0.3, 0.152, 0.1))
    alpha = np.random.default_rng(1).uniform(0.3, 1.0, grid.shape)
    assert np.allclose(mid_plane_alpha(alpha, grid), 0.5 * (alpha[:, 1, :] + alpha[:, 2, :]), rtol=0, atol=1e-15)
    odd = Grid((2, 3, 3), (0.3, 0.15, 0.1))
    a3 = np.random.default_rng(2).uniform(0.3, 1.0, odd.shape)
    assert np.allclose(mid_plane_alpha(a3, odd), a3[:, 1, :], rtol=0, atol=1e-15)


def test_bed_fields_of_a_floating_layer():
    # a floating layer filling the top cell row (alpha_f 0.5), water (1.0) below: on 3 cells of 1/30 m the
    # 0.8 line lies between the centres 0.05 and 0.0833 m at 0.05 + (0.8 - 1) / (0.5 - 1) / 30 = 0.06333 m;
    # the bed reaches the inlet side, so the upstream face is the first centre (0.01875 m) in the top row
    grid = Grid((8, 4, 3), (0.3, 0.152, 0.1))
    alpha = np.ones(grid.shape)
    alpha[:, :, 2] = 0.5
    f = bed_fields(alpha, grid, floating=True)
    assert f["porosity"] == 0.5 and f["bed_cells"] == 32
    assert np.allclose(f["interface_z_m"], 0.05 + 0.4 / 30.0, rtol=1e-12)
    assert f["interface_x_m"][2] == pytest.approx(0.3 / 16)
    assert math.isnan(f["interface_x_m"][0])


def _watch(**given):
    w = {"crashed": "", "nan": "", "stopped": "", "step": 3, "T_inlet_K": 300.0,
         "rows": [{"converged": True, "ledger_mass": 0.0, "ledger_energy": 1e-15, "T_fluid_min_K": 290.0,
                   "T_fluid_max_K": 300.0, "T_particle_min_K": 273.15}]}
    w.update(given)
    return w


def test_outcome_classification():
    assert outcome_of(_watch())[0] == "stable"
    assert outcome_of(_watch(crashed="LinAlgError: singular"))[0] == "diverged"
    assert outcome_of(_watch(nan="fluid enthalpy not finite"))[0] == "diverged"
    assert outcome_of(_watch(stopped="SolverDivergedError: ..."))[0] == "stopped with diagnostic"
    assert outcome_of(_watch(), error=0.2)[0] == "inaccurate"
    assert outcome_of(_watch(), error=0.05)[0] == "stable"
    cold = _watch(rows=[dict(_watch()["rows"][0], T_fluid_min_K=270.0)])
    assert "temperature" in outcome_of(cold)[1]


def test_cell_kernel_with_the_sphere_larger_than_its_cell_stops_naming_the_cell():
    # 23.9 mm mesh on 500 x 152 x 130 mm: 21 x 6 x 5 cells, V = (0.5/21)(0.152/6)(0.13/5) m3;
    # the 36 mm sphere in one cell: alpha_s = (pi/6) 0.036^3 / V = 1.5577 > 1
    V = (0.5 / 21) * (0.152 / 6) * (0.13 / 5)
    alpha_s = math.pi / 6 * 0.036 ** 3 / V
    w = watched_run(sphere_scene(0.0239, "cell"), 0.1)
    outcome, why = outcome_of(w)
    assert outcome == "stopped with diagnostic" and w["step"] == 0
    assert "ConfigError" in why and "in cell (10, 3, 2)" in why
    assert f"alpha_s = {alpha_s:.6g}" in why


def test_gaussian_kernel_runs_the_sphere_at_ratio_0_66():
    # the particle floor of the bandwidth, sigma >= d / sqrt(2 pi), caps a lone sphere's solid fraction at pi/6
    w = watched_run(sphere_scene(0.0239, "gaussian"), 0.3)
    outcome, why = outcome_of(w)
    assert outcome == "stable", why
    assert w["step"] == 3
    assert max(r["alpha_s_max"] for r in w["rows"]) < math.pi / 6
    assert all(r["heat_rate_W"] > 0 for r in w["rows"])
