"""Scene -> full-model set-up (fullmodel.setup): grid and patches, sub-steps, placement, packing."""

from pathlib import Path

import numba
import numpy as np
import pytest

from cdmelt.fullmodel import setup
from cdmelt.toolkit.errors import ConfigError, ModelNotAvailableError
from cdmelt.toolkit.scene import load_scene

CASES = Path(__file__).resolve().parents[1] / "validation" / "cases"
CHANNEL = ["geometry.shape=box", "geometry.size_m=[0.5,0.152,0.13]", "geometry.flow_axis=x", "numerics.dt_s=0.1",
           "dem.dt_s=1e-3"]


def test_single_sphere_channel_grid_and_patches():
    scene = load_scene(CASES / "single_ice_sphere.toml", CHANNEL)
    g = setup.build_grid(scene)
    # round(500 / 47.9) = 10, round(152 / 47.9) = 3, round(130 / 47.9) = 3 cells
    assert g.shape == (10, 3, 3)
    assert g.h == pytest.approx([0.05, 0.152 / 3, 0.13 / 3])
    assert g.patches["x-"].kind == "inlet" and g.patches["x-"].velocity_m_s == 0.06 and g.patches["x-"].T_K == 299.15
    assert g.patches["x+"].kind == "outlet"
    assert all(g.patches[s].kind == "wall" for s in ("y-", "y+", "z-", "z+"))


def test_single_sphere_is_fixed_at_the_domain_centre():
    scene = load_scene(CASES / "single_ice_sphere.toml", CHANNEL)
    s = setup.build_setup(scene, packing_cache=None)
    assert s.engine is None and s.n_sub == 100
    assert s.particles.x[0] == pytest.approx([0.25, 0.076, 0.065])
    assert s.particles.d_m[0] == 0.036 and s.particles.T_K[0] == 257.15


def test_cylinder_domain_masks_the_outside():
    scene = load_scene(CASES / "single_ice_sphere.toml", CHANNEL[3:] + [
        "geometry.shape=cylinder", "geometry.size_m=[0.2,0.3]", "geometry.flow_axis=z", "grid.cell_size_m=0.02"])
    g = setup.build_grid(scene)
    assert g.shape == (10, 10, 15) and g.origin_m == (-0.1, -0.1, 0.0)
    assert g.solid_mask[0, 0, 0] and not g.solid_mask[5, 5, 0]
    # masked fraction close to the square minus the circle: 1 - pi/4 = 0.215 (cell-centre test)
    assert g.solid_mask[:, :, 0].mean() == pytest.approx(1 - np.pi / 4, abs=0.05)
    assert g.patches["z-"].kind == "inlet"


@pytest.mark.parametrize("dt_dem, n", [(1e-3, 100), (0.005, 20), (0.1, 1)])
def test_sub_steps(dt_dem, n):
    assert setup.sub_steps(0.1, dt_dem) == n


def test_sub_steps_must_divide():
    with pytest.raises(ConfigError, match=r"dem.dt_s = 0.003 s does not divide numerics.dt_s = 0.1 s"):
        setup.sub_steps(0.1, 0.003)


def test_lattice_refuses_too_many_spheres():
    rng = np.random.default_rng(0)
    with pytest.raises(ConfigError, match="lattice layers"):
        setup.lattice_in_box(100, 0.03, (0, 0, 0), (0.1, 0.1, 0.1), True, rng)


@pytest.mark.parametrize("material, up", [("ice", True), ("glass", False)])
def test_bed_settles_against_the_top_when_floating_and_the_bottom_when_sinking(tmp_path, material, up):
    scene = load_scene(CASES / "ice_bed_floating.toml", ["solids.ice.count=20", f"solids.ice.material={material}"])
    s = setup.build_setup(scene, packing_cache=tmp_path)
    p = s.particles
    top, bottom = np.max(p.x[:, 2] + p.radius_m), np.min(p.x[:, 2] - p.radius_m)
    # 20 spheres of 26.2 mm in a 300 x 152 mm floor: one layer, touching the top (or the bottom) wall
    if up:
        assert top == pytest.approx(0.1, abs=1e-3) and bottom > 0.1 - 2 * 0.0262
    else:
        assert bottom == pytest.approx(0.0, abs=1e-3) and top < 2 * 0.0262
    assert np.all(p.rho_fluid_kg_m3 == 995.67)
    again = setup.build_setup(scene, packing_cache=tmp_path)
    assert again.packing_info["reused"] and np.array_equal(again.particles.x, p.x)


def test_a_melt_that_is_not_the_fluid_gets_a_phase_of_its_own():
    """Wax melts into liquid wax, not air: three fluids (gas + liquid); 'off' refuses, naming the switch."""
    scene = load_scene(CASES / "wax_bed.toml")
    assert setup.needs_liquid_phase(scene)
    assert not setup.needs_liquid_phase(load_scene(CASES / "ice_bed_floating.toml"))
    with pytest.raises(ModelNotAvailableError, match="wax_liquid.*liquid_phase = 'off'"):
        setup.build_setup(load_scene(CASES / "wax_bed.toml", ["physics.liquid_phase=off"]), packing_cache=None)


def test_liquid_phase_has_the_table_5_1_properties():
    """Liquid wax, Table 5.1: 770 kg/m3, 3100 J/(kg K), 0.12 W/(m K); mu(363.15 K) = 0.001 exp(-4.25 +
    1790 / 363.15) = 0.001 exp(0.679093) = 1.9721e-3 Pa s, and mu(T) per cell through the law."""
    liq = setup.liquid_phase(load_scene(CASES / "wax_bed.toml"))
    assert (liq.rho_kg_m3, liq.cp_J_kgK, liq.k_W_mK, liq.viscosity_law) == (770.0, 3100.0, 0.12, "wax_liquid")
    assert liq.mu_Pa_s == pytest.approx(1.9721e-3, rel=1e-4)
    assert float(liq.viscosity_Pa_s(325.0)) == pytest.approx(3.5173e-3, rel=1e-4)
    with pytest.raises(ConfigError, match="names no 'liquid'"):
        setup.liquid_phase(load_scene(CASES / "wax_bed.toml", ["liquid="]))


def test_liquid_outlet_is_the_bottom_cell_layer_below_3_cm():
    """Cylinder 0.3 x 0.6 m in 30 mm cells: 20 layers, centres at 15, 45, ... mm; only the first lies below
    0.03 m (bed.liquid_outlet_height_m), and only the cells inside the cylinder."""
    scene = load_scene(CASES / "wax_bed.toml")
    g = setup.build_grid(scene)
    cells = setup.liquid_outlet_cells(scene, g)
    assert g.shape == (10, 10, 20)
    assert cells[:, :, 0].sum() == g.fluid[:, :, 0].sum() > 0 and not cells[:, :, 1:].any()
    # 5 cm: the second layer (centre 45 mm) is an outlet too, the third (75 mm) not
    scene4 = load_scene(CASES / "wax_bed.toml", ["bed.liquid_outlet_height_m=0.05"])
    assert setup.liquid_outlet_cells(scene4, g)[:, :, 1].any() and not setup.liquid_outlet_cells(scene4, g)[:, :, 2].any()


def test_softening_is_refused_by_name_where_there_are_no_contacts():
    # The full model softens parcels under their DEM contacts' load: a single fixed particle is refused before
    # anything is built; a packed bed passes the check.
    soft = ["physics.softening=true", "solids.wax.softening.onset_K=330"]
    parcel = ["scene.model=full", "geometry.shape=box", "geometry.size_m=[0.09,0.03,0.3]", "geometry.flow_axis=z",
              "grid.cell_size_m=0.03"]
    with pytest.raises(ModelNotAvailableError, match=r"physics\.softening = true: .* allowed with scene\.kind = 'packed_bed'"):
        setup.build_setup(load_scene(CASES / "wax_parcel.toml", parcel + soft), packing_cache=None)
    setup.check_built(load_scene(CASES / "wax_bed_full.toml", soft), True)


def _small_wax_bed(extra=()):
    # The wax-bed scene's parcels and layers in a 0.1 m column (a ninth of the counts), poured and
    # compacted for 1 s only: a layered bed the full model starts from, built in seconds.
    return load_scene(CASES / "wax_bed_full.toml",
                      ["bed.diameter_m=0.1", "geometry.size_m=[0.1,0.8]", "solids.glass.count=230",
                       "solids.wax.count=104", "bed.packing_time_s=1.0", *extra])


def test_layered_bed_is_poured_in_order_and_reused_from_the_cache(tmp_path):
    numba.set_num_threads(1)
    first = setup.build_setup(_small_wax_bed(), packing_cache=tmp_path)
    p = first.particles
    assert len(p) == 334 and not first.packing_info["reused"]
    layer = first.layer_of_pid[p.pid]
    z = [p.x[layer == k, 2].mean() for k in range(3)]
    assert z[0] < z[1] < z[2]                                  # glass below the wax below the glass
    assert np.array_equal(np.unique(p.cls[layer == 1]), [1])   # the middle layer is the wax class
    assert first.packing_info["top_m"] < 0.8
    again = setup.build_setup(_small_wax_bed(), packing_cache=tmp_path)
    assert again.packing_info["reused"]
    assert np.array_equal(again.particles.x, p.x) and np.array_equal(again.layer_of_pid, first.layer_of_pid)


def test_layered_bed_taller_than_the_column_is_refused(tmp_path):
    numba.set_num_threads(1)
    with pytest.raises(ConfigError, match="make the column taller"):
        setup.build_setup(_small_wax_bed(["geometry.size_m=[0.1,0.4]"]), packing_cache=tmp_path)
