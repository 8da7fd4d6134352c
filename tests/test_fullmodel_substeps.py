"""The full model's cheaper sub-stepping (fullmodel.driver, fullmodel.setup): the melting laws on their own
step (``numerics.melt_dt_s``) and the DEM run in quasi-static windows while the bed rests
(``dem.quasi_static_window_s``, ``dem.rest_displacement_m``).

What must hold: a window that never finds the bed at rest gives the run without windows exactly (the
windows join up into the whole step); a resting bed runs a fraction of the DEM steps and stays where the
full DEM puts it; the melting laws converge at first order in their own step; keys that do not divide
the steps are refused by name; the run-only keys leave the cached packing's key alone.
"""

import numpy as np
import pytest

from cdmelt.fullmodel import driver, setup
from test_fullmodel_driver import bed, cache, sphere  # noqa: F401  (the small scenes and their packing cache)
from cdmelt.toolkit.errors import ConfigError

T_END_S = 10.0


def stepped(scene, n_steps, cache=None):
    run = driver.FullRun(scene, packing_cache=cache)
    for _ in range(n_steps):
        run.step()
    return run


def test_windows_that_never_rest_join_into_the_whole_step(cache):
    """rest displacement 1e-15 m: every window goes on, so 10 windows per step are the whole DEM step."""
    whole = stepped(bed(T_END_S), 4, cache)
    windows = stepped(bed(T_END_S, "dem.quasi_static_window_s=0.01", "dem.rest_displacement_m=1e-15"), 4, cache)
    assert windows.dem_steps == whole.dem_steps == {"run": 4 * whole.s.n_sub, "of": 4 * whole.s.n_sub}
    np.testing.assert_allclose(windows.particles.x, whole.particles.x, rtol=0, atol=1e-12)
    np.testing.assert_allclose(windows.particles.mass_kg, whole.particles.mass_kg, rtol=1e-12)


def by_pid(particles):
    return particles.x[np.argsort(particles.pid)]


def test_a_resting_bed_runs_a_window_and_stays_where_the_full_dem_puts_it(cache):
    """The floating bed over 2 s: with 10 ms windows and a rest displacement of 0.1 mm the DEM runs a
    fraction of its steps; the bed drifts slowly (the whole DEM's spheres move up to 1.2 % of their
    diameter), the windowed bed less: the two end closer (0.95 %) than the whole DEM's own drift, within
    1 % of a diameter; ledgers closed."""
    more = ["numerics.dt_s=0.1", "dem.dt_s=0.001"]
    whole = driver.FullRun(bed(T_END_S, *more), packing_cache=cache)
    x0 = by_pid(whole.particles)
    for _ in range(20):
        whole.step()
    windows = stepped(bed(T_END_S, *more, "dem.quasi_static_window_s=0.01", "dem.rest_displacement_m=1e-4"), 20, cache)
    assert windows.dem_steps["run"] / windows.dem_steps["of"] < 0.5
    drift = np.linalg.norm(by_pid(whole.particles) - x0, axis=1).max()
    apart = np.linalg.norm(by_pid(windows.particles) - by_pid(whole.particles), axis=1).max()
    assert apart < drift
    assert apart < 0.01 * whole.particles.d_m.min()
    for q in ("mass_kg", "energy_J"):
        assert windows.ledger.closure(q)["relative_error"] < 1e-9


def melted_mass_kg(melt_dt_s):
    run = stepped(sphere(T_END_S, "solids.ice.T_initial_K=273.15", f"numerics.melt_dt_s={melt_dt_s}"), 10)
    return float(run.particles.mass_kg.sum()), run


def test_melting_laws_converge_at_first_order_in_their_own_step():
    """Ice sphere starting at its melting point, after 1 s: solid mass with melting steps 0.1, 0.05 and
    0.025 s; successive differences halve (first order, the area frozen over a step), and the default
    (the DEM step, 0.01 s) lies beyond them on the same line."""
    masses = [melted_mass_kg(dt)[0] for dt in (0.1, 0.05, 0.025)]
    default, run = melted_mass_kg(0.01)
    assert run.s.n_melt == 10 and run.s.dt_melt_s == 0.01
    d = -np.diff(masses)
    assert d[0] < 0.0          # a longer step melts more: it keeps the area of its start
    np.testing.assert_allclose(d[0] / d[1], 2.0, rtol=0.05)
    # Richardson: m(dt) = m0 + a dt -> m(0.01) = m(0.025) - a 0.015 with a = d[1] / 0.025
    np.testing.assert_allclose(default, masses[-1] - d[1] / 0.025 * 0.015, rtol=0, atol=0.05 * abs(d[1]))
    assert run.ledger.closure("energy_J")["relative_error"] < 1e-12


@pytest.mark.parametrize("key, value, message", [
    ("numerics.melt_dt_s", 0.03, r"numerics.melt_dt_s = 0.03 s does not divide numerics.dt_s = 0.1 s"),
    ("dem.quasi_static_window_s", 0.03, r"dem.quasi_static_window_s = 0.03 s does not divide numerics.dt_s"),
    ("dem.quasi_static_window_s", 0.2, r"dem.quasi_static_window_s = 0.2 s exceeds numerics.dt_s = 0.1 s"),
    ("dem.quasi_static_window_s", 0.005, r"dem.dt_s = 0.01 s does not divide dem.quasi_static_window_s = 0.005"),
])
def test_steps_that_do_not_divide_are_refused_by_name(key, value, message):
    with pytest.raises(ConfigError, match=message):
        setup.build_setup(sphere(T_END_S, f"{key}={value}"),
                          packing_cache=None)


def test_run_only_dem_keys_leave_the_packing_key_alone():
    plain = bed(T_END_S)
    windows = bed(T_END_S, "dem.quasi_static_window_s=0.01", "dem.rest_displacement_m=0.01")
    friction = bed(T_END_S, "dem.settle_friction=0.1")
    assert setup.packing_key(plain, 0) == setup.packing_key(windows, 0) != setup.packing_key(friction, 0)
