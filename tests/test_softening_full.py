"""Softening in the full model's DEM (fullmodel.dem.softening): a parcel under a known load shrinks as the law of
toolkit.softening says, never springs back, and a heated column of softening parcels compacts at constant mass."""

import math

import numpy as np
import pytest

from cdmelt.fullmodel import driver
from cdmelt.fullmodel.dem import Engine, PairTable, Particles, Plane
from cdmelt.fullmodel.dem.softening import MAX_RADIUS_STEP, Softening, parcel_loads_Pa, softening_data
from cdmelt.fullmodel.setup import box_walls
from cdmelt.toolkit.errors import ConfigError
from cdmelt.toolkit.scene import load_scene
from cdmelt.toolkit.softening import SofteningLaw, layer_shrinkage_nb

from test_fullmodel_lifted import bed, energy_residual

G = 9.81
WAX, GLASS = 0, 1
RHO = {WAX: 900.0, GLASS: 2500.0}
LAW = SofteningLaw(onset_K=320.0, liquidus_K=340.0, max_shrinkage=0.4, reference_load_Pa=1000.0, load_exponent=1.0,
                   min_void_fraction=0.1)


def _table():
    t = PairTable(2)
    for a in (WAX, GLASS):
        for b in (WAX, GLASS, t.wall):
            t.set(a, b, 1000.0, 0.3, friction=0.3)
    return t


def _damped(p, c_kg_s):
    """Drag towards still fluid, c [kg/s] per particle (the integrator takes it implicitly): the bed comes to rest."""
    p.drag_coef_kg_s[:] = c_kg_s


def _pressed_parcel():
    """A wax parcel (d = 10 mm) on the floor under a glass sphere (d = 20 mm) resting on it, nearly at rest (the
    loaded contacts keep a chatter of about 1e-9 J at this step, 0.5 % of the load)."""
    p = Particles()
    d_w, d_g = 0.01, 0.02
    p.add([[0.0, 0.0, 0.5 * d_w]], d_w, RHO[WAX], WAX)
    p.add([[0.0, 0.0, d_w + 0.5 * d_g]], d_g, RHO[GLASS], GLASS)
    e = Engine(p, _table(), 5e-5, walls=[Plane((0.0, 0.0, 0.0), (0.0, 0.0, 1.0))], gravity_m_s2=(0.0, 0.0, -G))
    _damped(p, 1.0)
    e.run(4000)
    return e


def _analytic_load_Pa(p, alpha):
    """The wax parcel's share of a vertical stress, alpha / V sum |F_n| l: the glass's weight W_g on its top contact
    (branch length r - delta_pair / 2) and W_g + W_w on the floor (r - delta_floor)."""
    w = p.mass_kg * G
    i, k = int(np.flatnonzero(p.cls == WAX)[0]), int(np.flatnonzero(p.cls == GLASS)[0])
    r = p.radius_m[i]
    d_floor = r - p.x[i, 2]
    d_pair = r + p.radius_m[k] - (p.x[k, 2] - p.x[i, 2])
    return alpha * (w[k] * (r - 0.5 * d_pair) + (w[k] + w[i]) * (r - d_floor)) / p.volume_m3[i], i


def test_a_parcel_under_a_known_load_shrinks_as_the_law_says():
    """T half-way between onset and liquidus, the glass's weight on the parcel in a layer of solid fraction 0.6:
    sigma = 1.20 kPa (the DEM's contacts give it to 1 %, their chatter); the ramp takes the parcel to the law's
    s(T, sigma) at the DEM's load to 1e-9 and its contact radius to r (1 - s), at most 1e-4 of the radius per DEM
    step; the mass is bitwise unchanged and the glass comes down by the diameter the parcel lost (2 %). After
    settling again the shrinkage stays (the load's estimate falls with the branch length r (1 - s))."""
    e = _pressed_parcel()
    p = e.p
    alpha = np.full(len(p), 0.6)
    sigma, i = _analytic_load_Pa(p, 0.6)
    sigma_dem = parcel_loads_Pa(e, alpha)[i]
    assert sigma_dem == pytest.approx(sigma, rel=1e-2)
    assert sigma == pytest.approx(0.6 * (2.0 * p.mass_kg[1 - i] + p.mass_kg[i]) * G * 0.005 / p.volume_m3[i], rel=3e-2)
    T = 0.5 * (LAW.onset_K + LAW.liquidus_K)
    p.T_K[:] = T
    s_law = layer_shrinkage_nb(T, sigma_dem, 0.6, *LAW)
    assert 0.2 < s_law < 0.3                                    # the load, not the voidage floor, sets it
    soft = Softening(softening_data([LAW, None]))
    mass0, r0, z_top0 = p.mass_kg.copy(), p.radius_m.copy(), float(p.x[p.cls == GLASS, 2][0])
    ran = soft.ramp(e, alpha, 5000)
    assert ran == math.ceil(s_law / MAX_RADIUS_STEP)            # the contact radius falls by s
    p = e.p
    i = int(np.flatnonzero(p.cls == WAX)[0])
    assert p.softening_shrinkage[i] == pytest.approx(s_law, rel=1e-9)
    assert p.radius_m[i] == pytest.approx(r0[0] * (1.0 - s_law), rel=1e-12)
    e.run(4000)
    p = e.p
    assert z_top0 - float(p.x[p.cls == GLASS, 2][0]) == pytest.approx(2.0 * (r0[0] - p.radius_m[i]), rel=2e-2)
    assert soft.ramp(e, alpha, 5000) == 0
    p = e.p
    assert p.softening_shrinkage[i] == pytest.approx(s_law, rel=1e-9)
    assert p.softening_shrinkage[p.cls == GLASS][0] == 0.0
    assert np.array_equal(np.sort(p.mass_kg), np.sort(mass0))


def test_the_voidage_floor_caps_the_shrinkage():
    """Where the solid around the parcel is already dense (alpha = 0.85, eps_min = 0.1) the shrinkage stops at the
    law's cap 1 - 0.85/0.9."""
    e = _pressed_parcel()
    e.p.T_K[:] = LAW.liquidus_K
    s = Softening(softening_data([LAW, None])).target(e, np.full(len(e.p), 0.85))
    assert s[e.p.cls == WAX][0] == pytest.approx(1.0 - 0.85 / 0.9, rel=1e-12)


def test_softening_is_irreversible_and_a_radius_step_is_bounded():
    """The parcel softened at T = 330 K keeps its shrinkage once cooled below the onset and unloaded; a smaller
    shrinkage is refused naming the particle; with 100 DEM steps available the radius falls by at most 100 x 1e-4."""
    e = _pressed_parcel()
    p = e.p
    p.T_K[:] = 330.0
    soft = Softening(softening_data([LAW, None]))
    alpha = np.full(len(p), 0.6)
    r0 = dict(zip(p.pid, p.radius_m))
    assert soft.ramp(e, alpha, 100) == 100
    p = e.p
    r_before = np.array([r0[k] for k in p.pid])
    assert np.all(p.radius_m >= r_before * (1.0 - 100 * MAX_RADIUS_STEP) * (1.0 - 1e-12))
    assert np.any(p.radius_m < r_before * (1.0 - 99 * MAX_RADIUS_STEP))
    e.run(4000)
    soft.ramp(e, alpha, 100000)
    e.run(4000)
    s_hot, r_hot = e.p.softening_shrinkage.copy(), e.p.radius_m.copy()
    assert s_hot.max() > 0.2
    e.p.T_K[:] = 300.0
    e.gravity[:] = 0.0                                          # the load gone
    e.run(2000)
    assert soft.ramp(e, np.full(len(e.p), 0.6), 5000) == 0
    assert np.array_equal(e.p.softening_shrinkage, s_hot) and np.array_equal(e.p.radius_m, r_hot)
    with pytest.raises(ConfigError, match=r"never springs back"):
        e.p.soften(0.5 * e.p.softening_shrinkage)


def _column(n_side=4, layers=5, width_d=4.5, d=0.01):
    """n_side^2 x layers wax parcels (d = 10 mm) dropped from a jittered lattice into a box width_d d across and
    settled with friction 0.3."""
    rng = np.random.default_rng(1)
    L = width_d * d
    sp = L / n_side
    i, j, k = np.meshgrid(np.arange(n_side), np.arange(n_side), np.arange(layers), indexing="ij")
    x = np.column_stack([(i.ravel() + 0.5) * sp, (j.ravel() + 0.5) * sp, (k.ravel() + 0.5) * 1.2 * d])
    x[:, :2] += rng.uniform(-1.0, 1.0, size=(len(x), 2)) * 0.495 * (sp - d)   # no two overlap
    p = Particles()
    p.add(x, d, RHO[WAX], WAX)
    e = Engine(p, _table(), 5e-5, walls=box_walls((0.0, 0.0, 0.0), (L, L, 1.0)), gravity_m_s2=(0.0, 0.0, -G))
    _damped(p, 0.02)
    e.run(12000)
    return e, L


def _solid_fraction(e, L):
    """Solid volume over the bed's volume L^2 H, H = twice the mass centroid's height (a uniform layer)."""
    p = e.p
    H = 2.0 * float(np.average(p.x[:, 2], weights=p.mass_kg))
    return float(p.volume_m3.sum()) / (L * L * H), H


def test_a_heated_column_of_softening_parcels_compacts_at_constant_mass():
    """80 parcels heated uniformly to 3/4 of the way to the liquidus with a load-free law (m = 0: s = 0.3 for all):
    the shrinkage is the law's everywhere, the solid mass is bitwise unchanged, and the bed compacts as the law's
    layer: height (1 - s) H0 and solid fraction alpha0 / (1 - s) to 2 % (measured 0.696 and 1.437 against 0.7 and
    1.429)."""
    e, L = _column()
    phi0, H0 = _solid_fraction(e, L)
    mass0 = e.p.mass_kg.sum()
    lw = LAW._replace(load_exponent=0.0)
    soft = Softening(softening_data([lw, None]))
    e.p.T_K[:] = lw.onset_K + 0.75 * (lw.liquidus_K - lw.onset_K)
    s_law = layer_shrinkage_nb(float(e.p.T_K[0]), 0.0, 0.5, *lw)
    assert s_law == pytest.approx(0.3, rel=1e-12)
    for _ in range(3):
        soft.ramp(e, np.full(len(e.p), 0.5), 5000)
        e.run(6000)
    phi1, H1 = _solid_fraction(e, L)
    assert np.allclose(e.p.softening_shrinkage, s_law, rtol=1e-12)
    assert e.p.mass_kg.sum() == mass0
    assert H1 / H0 == pytest.approx(1.0 - s_law, rel=2e-2)
    assert phi1 / phi0 == pytest.approx(1.0 / (1.0 - s_law), rel=2e-2)


def _ramp_one_step_at_a_time(soft, e, alpha, n_available):
    """The radius ramp of `Softening.schedule` set from Python: before each of its DEM steps the contact factors
    c0 + (c1 - c0) k / n by pid (`Particles.soften`), then one `Engine.run(1)`; returns the steps."""
    p = e.p
    s_new = soft.target(e, alpha)
    c_old, c_new = 1.0 - p.softening_shrinkage, 1.0 - s_new
    fall = float(np.max((c_old - c_new) / c_old))
    if fall <= 0.0:
        return 0
    n = min(math.ceil(fall / soft.max_radius_step), n_available)
    c_new = np.maximum(c_new, c_old * (1.0 - n * soft.max_radius_step))
    by_pid_old, by_pid_new = np.empty(int(p.pid.max()) + 1), np.empty(int(p.pid.max()) + 1)
    by_pid_old[p.pid], by_pid_new[p.pid] = c_old, c_new
    for k in range(1, n + 1):
        p = e.p
        c0, c1 = by_pid_old[p.pid], by_pid_new[p.pid]
        c = c1 if k == n else c0 + (c1 - c0) * (k / n)
        p.soften(np.maximum(1.0 - c, p.softening_shrinkage))
        e.run(1)
    return n


def _by_pid(p, a):
    return a[np.argsort(p.pid)]


def test_the_ramp_inside_the_engine_gives_the_radii_of_stepping_one_step_at_a_time():
    """The settled column, rotating, at the liquidus under its own weight (reference load 100 Pa: each parcel's s by
    its load, up to the cap): the ramp the engine applies in its chunked runs -- scheduled over 600 steps, run as 7 + 331 + 862
    steps across list rebuilds -- gives bitwise the radii, shrinkages and positions of setting each step's radii from
    Python and running one step at a time (the same arithmetic per particle, in the same place of the step), and
    the run after it goes on bitwise the same."""
    import copy

    e_ref, _ = _column()
    e_ref.rotation = True                                       # the moments of inertia take part
    lw = LAW._replace(reference_load_Pa=100.0)
    soft = Softening(softening_data([lw, None]))
    e_ref.p.T_K[:] = lw.liquidus_K
    alpha = np.full(len(e_ref.p), 0.5)
    e_new = copy.deepcopy(e_ref)
    target = soft.target(e_ref, alpha)
    assert np.ptp(target) > 0.05                                # the parcels ask for different shrinkages
    n_ref = _ramp_one_step_at_a_time(soft, e_ref, alpha, 600)
    assert n_ref == 600                                         # the ramp is cut at the steps available
    e_ref.run(600)
    rebuilds = e_new.rebuild_count
    assert soft.schedule(e_new, alpha, 600) == 600 and e_new.ramp_steps_left == 600
    for n in (7, 331, 862):
        e_new.run(n)
    assert e_new.ramp_steps_left == 0 and e_new.rebuild_count > rebuilds + 1
    assert e_new.step_count == e_ref.step_count
    assert np.abs(e_new.p.omega).max() > 0.0
    for name in ("radius_m", "softening_shrinkage", "inertia_kg_m2", "x", "v", "omega"):
        assert np.array_equal(_by_pid(e_new.p, getattr(e_new.p, name)), _by_pid(e_ref.p, getattr(e_ref.p, name))), name
    assert e_new.p.softening_shrinkage.max() > 0.05


def test_a_radius_ramp_that_would_grow_a_radius_is_refused():
    """Contact radii only fall: a contact factor above 1 - s is refused naming the particle; so are 0 steps."""
    e = _pressed_parcel()
    with pytest.raises(ConfigError, match=r"pid \d+ .*contact radii only fall"):
        e.ramp_contact_factor([1.01, 1.0], 10)
    with pytest.raises(ConfigError, match=r"n_steps"):
        e.ramp_contact_factor([0.9, 1.0], 0)


def test_softening_on_in_a_full_run_keeps_the_ledger_and_the_solid_volume(cache):
    """The floating ice bed with a softening law on the ice (onset 250 K, m = 0, s_max = 0.02, reached within the
    100 DEM steps of a fluid step): the run steps, its parcels shrink by the law at their temperature, the solid
    volume the fluid sees is that of the particles' mass, and the energy ledger closes as with softening off; off,
    the runs have no softening columns."""
    law_on = ["physics.softening=true", "solids.ice.softening={onset_K=250.0,load_exponent=0.0,max_shrinkage=0.02}",
              "solids.ice.T_initial_K=272.0"]
    run = driver.FullRun(bed(0.4, *law_on), packing_cache=cache)
    assert run.softening is not None and "softening_shrinkage_max" in run.columns
    for _ in range(2):
        run.step()
    p = run.particles
    s_expected = 0.02 * (p.T_K - 250.0) / (273.15 - 250.0)
    assert np.all(p.softening_shrinkage > 0.0)
    assert np.allclose(p.softening_shrinkage, s_expected, rtol=0.05)   # the law at a temperature one step older
    assert run.alpha_s.sum() * run.s.grid.cell_volume_m3 == pytest.approx(p.volume_m3.sum(), rel=1e-9)
    assert energy_residual(run) < 1e-8
    row = dict(zip(run.columns, run.row()))
    assert row["softening_shrinkage_max"] == pytest.approx(p.softening_shrinkage.max())
    off = driver.FullRun(bed(0.4), packing_cache=cache)
    assert off.softening is None and "softening_shrinkage_max" not in off.columns


@pytest.fixture(scope="module")
def cache(tmp_path_factory):
    return tmp_path_factory.mktemp("packings")


def test_softening_refused_where_the_full_model_has_no_contacts():
    """A single fixed particle has no contact load: physics.softening there is refused by name."""
    from pathlib import Path

    from cdmelt.toolkit.errors import ModelNotAvailableError

    scene = load_scene(Path(__file__).resolve().parents[1] / "validation" / "cases" / "wax_parcel.toml",
                       ["scene.model=full", "geometry.shape=box", "geometry.size_m=[0.09,0.03,0.3]",
                        "geometry.flow_axis=z", "grid.cell_size_m=0.03", "physics.softening=true",
                        "solids.wax.softening={}"])
    with pytest.raises(ModelNotAvailableError, match=r"physics\.softening = true.*packed_bed"):
        driver.FullRun(scene, packing_cache=None)
