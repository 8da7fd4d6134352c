"""Scenes: typed fields, errors that name the key, cross-checks, overrides; every example scene plans."""

import tomllib
from pathlib import Path

import pytest

from cdmelt.toolkit.errors import ConfigError
from cdmelt.toolkit.plan import make_plan
from cdmelt.toolkit.scene import apply_overrides, load_scene, scene_from_dict
from cdmelt.toolkit.schema import describe

CASES = Path(__file__).resolve().parents[1] / "validation" / "cases"
SCENES = sorted(CASES.glob("*.toml"))


def raw(name):
    return tomllib.loads((CASES / name).read_text())


@pytest.mark.parametrize("path", SCENES, ids=[p.stem for p in SCENES])
def test_every_example_scene_loads_and_plans(path):
    scene = load_scene(path)
    plan = make_plan(scene)
    assert plan.model
    assert plan.text().startswith(f"scene {scene.scene.name!r}")


def test_the_thesis_scenes_are_all_there():
    names = {p.stem for p in SCENES}
    assert {"single_ice_sphere", "ice_bed_floating", "ice_bed_nonfloating", "wax_bed", "wax_three_particles",
            "wax_parcel", "packing_S1", "packing_S2", "packing_S3", "gasifier"} <= names


def test_unknown_key_names_the_full_path():
    data = raw("single_ice_sphere.toml")
    data["physics"]["nuselt"] = "ranz_marshall"
    with pytest.raises(ConfigError, match=r"unknown key 'physics\.nuselt'"):
        scene_from_dict(data)


def test_unknown_key_in_an_array_of_tables():
    data = raw("single_ice_sphere.toml")
    data["solids"][0]["diamter_m"] = 0.01
    with pytest.raises(ConfigError, match=r"solids\[0\]\.diamter_m"):
        scene_from_dict(data)


def test_negative_diameter_names_key_value_and_range():
    with pytest.raises(ConfigError, match=r"solids\[0\]\.diameter_m = -0\.01 is out of range; allowed \[1e-05, 1\.0\]"):
        scene_from_dict(raw("single_ice_sphere.toml"), ["solids.0.diameter_m=-0.01"])


def test_solidus_not_below_liquidus_is_refused():
    with pytest.raises(ConfigError, match="T_solidus_K = 350.0 must be below T_liquidus_K = 340.0"):
        scene_from_dict(raw("wax_parcel.toml"), ["solids.wax.T_solidus_K=350", "solids.wax.T_liquidus_K=340"])
    with pytest.raises(ConfigError, match="must be below"):
        scene_from_dict(raw("wax_parcel.toml"), ["solids.wax.T_solidus_K=330", "solids.wax.T_liquidus_K=330"])


def test_dem_step_above_the_hard_limit_is_an_error_and_below_15_a_warning():
    # the thesis's own 0.005 s for the wax bed (§5.2.1) is refused
    with pytest.raises(ConfigError, match=r"dem\.dt_s = 0\.005 is too large .* at least 5 are required"):
        scene_from_dict(raw("wax_bed.toml"), ["dem.dt_s=0.005"])
    scene = scene_from_dict(raw("ice_bed_floating.toml"))        # 14.8 steps per collision at 1 ms
    assert any("below the recommended 15" in w for w in scene.warnings)
    scene = scene_from_dict(raw("ice_bed_floating.toml"), ["dem.dt_s=5e-4"])
    assert not any("recommended 15" in w for w in scene.warnings)


def test_cell_kernel_below_the_cell_to_particle_limit_is_refused():
    with pytest.raises(ConfigError, match="cell-to-particle ratio .* < 1.63"):
        scene_from_dict(raw("ice_bed_floating.toml"), ["grid.kernel='cell'"])
    scene = scene_from_dict(raw("ice_bed_floating.toml"))
    assert any("cell-to-particle ratio" in w for w in scene.warnings)


def test_correlation_validity_warns_or_refuses_when_strict():
    scene = scene_from_dict(raw("single_ice_sphere.toml"))     # Re = 2686 > Ranz-Marshall's 1000
    assert any("ranz_marshall" in w and "validity" in w for w in scene.warnings)
    with pytest.raises(Exception, match="ranz_marshall"):
        scene_from_dict(raw("single_ice_sphere.toml"), ["physics.strict_validity=true"])


def test_choices_and_types_are_checked():
    with pytest.raises(ConfigError, match=r"physics\.nusselt = 'magic' is not allowed"):
        scene_from_dict(raw("single_ice_sphere.toml"), ["physics.nusselt='magic'"])
    with pytest.raises(ConfigError, match=r"solids\[0\]\.count: expected an integer"):
        scene_from_dict(raw("single_ice_sphere.toml"), ["solids.0.count=1.5"])
    data = raw("single_ice_sphere.toml")
    del data["fluid"]["T_K"]
    with pytest.raises(ConfigError, match=r"missing required key 'fluid\.T_K'"):
        scene_from_dict(data)


def test_overrides_by_index_and_by_name_and_errors():
    data = raw("wax_bed.toml")
    a = apply_overrides(data, ["solids.1.diameter_m=0.012"])
    b = apply_overrides(data, ["solids.wax.diameter_m=0.012"])
    assert a == b and a["solids"][1]["diameter_m"] == 0.012
    assert data["solids"][1]["diameter_m"] == 0.011          # the original is not touched
    with pytest.raises(ConfigError, match="key.path=value"):
        apply_overrides(data, ["solids.wax.diameter_m"])
    with pytest.raises(ConfigError, match="no element named 'steel'"):
        apply_overrides(data, ["solids.steel.diameter_m=1"])


def test_scene_objects_are_frozen_and_plain():
    scene = load_scene(CASES / "wax_bed.toml")
    assert scene.bed.layers[1].solid == "wax"
    with pytest.raises(Exception):
        scene.fluid.T_K = 1.0


def test_schema_is_self_describing():
    from cdmelt.toolkit.scene import Scene

    rows = describe(Scene)
    keys = {r[0] for r in rows}
    assert "solids[].diameter_m" in keys and "physics.removal_beta" in keys
    assert all(r[3] for r in rows), "every field has a help line"


def test_plan_decisions_follow_the_scene():
    ice = make_plan(load_scene(CASES / "single_ice_sphere.toml"))
    assert ice.active_physics()["liquid phase"] == "off"        # ice melts into the water
    assert ice.model == "resolved" and ice.numbers["Bi"] > 0.1  # Bi ~ 2.7
    wax = make_plan(load_scene(CASES / "wax_bed.toml"))
    assert wax.active_physics()["liquid phase"] == "on"
    assert wax.active_physics()["drag"] == "gidaspow"
    assert wax.active_physics()["chemistry"] == "off"
    gas = make_plan(load_scene(CASES / "gasifier.toml"))
    assert gas.active_physics()["chemistry"] == "on"
    # ice in water never gets Bi < 0.1 (Bi = Nu k_water/(6 k_ice) >= 0.097 at Nu >= 2); small wax in air does
    small_bi = make_plan(load_scene(CASES / "wax_parcel.toml", ["solids.0.diameter_m=0.0005", "scene.model='auto'"]))
    assert small_bi.model == "lumped"
