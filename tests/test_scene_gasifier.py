"""The [gasifier] keys of the full model: gas tables, tuyeres, feed region, slag tap, initiation period.

Each bad value is refused with a ConfigError whose one line names the key, the value and the allowed
range (``cdmelt plan`` exits 2 with that line and no traceback); the derived values the full model's
builder reads (mass fractions, feed layer, tuyere azimuths) follow from the keys; the 1D gasifier's
inputs do not depend on any of them.
"""

import subprocess
import sys
import tomllib
from pathlib import Path

import numpy as np
import pytest

from cdmelt.reduced.gasifier1d.params import params_from_scene
from cdmelt.toolkit import composition, derived
from cdmelt.toolkit.errors import ConfigError
from cdmelt.toolkit.scene import FEED_LAYER_DEPTH_M, load_scene, scene_from_dict

CASES = Path(__file__).resolve().parents[1] / "validation" / "cases"
GASIFIER = CASES / "gasifier.toml"


def gasifier(*overrides):
    return load_scene(GASIFIER, list(overrides))


def refused(*overrides) -> str:
    with pytest.raises(ConfigError) as err:
        gasifier(*overrides)
    message = str(err.value)
    assert "\n" not in message
    return message


# --- gas composition ----------------------------------------------------------------


def test_the_case_scene_loads_with_its_gas_and_defaults():
    g = gasifier().gasifier
    assert g.initial_gas_fractions == {"N2": 0.79, "O2": 0.21} and g.initial_gas_basis == "mole"
    assert g.main_tuyere_gas_fractions is None
    assert (g.main_tuyere_count, g.main_tuyere_azimuth_deg) == (4, 0.0)
    assert g.feed_region_height_m is None and g.rosin_rammler_spread == 3.0
    assert (g.slag_tap_side, g.slag_tap_height_m, g.remove_at_liquidus_until_s) == ("x+", 0.0, 5000.0)


def test_unknown_species_is_named_with_the_allowed_ones():
    msg = refused("gasifier.initial_gas_fractions={N2=0.7, Ar=0.3}")
    assert "gasifier.initial_gas_fractions" in msg and "'Ar'" in msg
    assert "H2O, CO2, CO, H2, N2, CH4, C6H6, O2" in msg


def test_fractions_not_summing_to_one_name_the_sum_and_the_tolerance():
    msg = refused("gasifier.initial_gas_fractions={N2=0.7, O2=0.2}")
    assert msg.startswith("gasifier.initial_gas_fractions: mole fractions sum to 0.9, must be 1 within 1e-06")
    assert "allowed [0.999999, 1.000001]" in msg
    msg = refused("gasifier.main_tuyere_gas_basis=mass", "gasifier.main_tuyere_gas_fractions={O2=0.5, N2=0.6}")
    assert "gasifier.main_tuyere_gas_fractions: mass fractions sum to 1.1" in msg


def test_negative_or_non_numeric_fraction_is_refused_by_key():
    msg = refused("gasifier.initial_gas_fractions={N2=1.1, O2=-0.1}")
    assert "gasifier.initial_gas_fractions.O2 = -0.1 is out of range; allowed [0.0, 1.0]" in msg
    msg = refused('gasifier.initial_gas_fractions={N2="lots"}')
    assert "gasifier.initial_gas_fractions.N2: expected a number" in msg
    assert "expected a table" in refused("gasifier.initial_gas_fractions=0.5")
    assert "'mass', 'mole'" in refused("gasifier.initial_gas_basis=volume")


def test_fractions_within_the_tolerance_are_accepted_and_normalised():
    scene = gasifier("gasifier.initial_gas_fractions={N2=0.79, O2=0.2100005}")
    Y = derived.gasifier_gas_mass_fractions(scene, "initial")
    assert sum(Y.values()) == pytest.approx(1.0, abs=1e-15)


def test_mole_fractions_become_mass_fractions_with_the_molar_masses():
    scene = gasifier()
    Y = derived.gasifier_gas_mass_fractions(scene, "initial")
    # dry air: 0.21 * 31.998 / (0.21 * 31.998 + 0.79 * 28.014)
    assert Y["O2"] == pytest.approx(0.21 * 31.998 / (0.21 * 31.998 + 0.79 * 28.014), rel=1e-12)
    assert set(Y) == {"N2", "O2"}
    blast = derived.gasifier_gas_mass_fractions(scene, "main_tuyere")
    assert blast["O2"] == pytest.approx(0.30 * 31.998 / (0.30 * 31.998 + 0.70 * 28.014), rel=1e-12)
    mass = gasifier("gasifier.initial_gas_basis=mass", "gasifier.initial_gas_fractions={CO=0.25, N2=0.75}")
    assert derived.gasifier_gas_mass_fractions(mass, "initial") == {"CO": 0.25, "N2": 0.75}


def test_blast_table_must_agree_with_the_o2_fraction_the_1d_model_reads():
    ok = gasifier("gasifier.main_tuyere_gas_fractions={O2=0.3, N2=0.7}")
    assert ok.gasifier.main_tuyere_gas_fractions == {"O2": 0.3, "N2": 0.7}
    msg = refused("gasifier.main_tuyere_gas_fractions={O2=0.4, N2=0.6}")
    assert "gasifier.main_tuyere_gas_fractions: O2 mole fraction 0.4 differs from " \
           "gasifier.main_tuyere_O2_mole_fraction = 0.3; allowed within 1e-06 of it" in msg
    # the same blast by mass: its O2 mole fraction is 0.3
    Y = composition.mass_from_mole(composition.fraction_vector({"O2": 0.3, "N2": 0.7}, "x", "mole"))
    table = {s: float(y) for s, y in zip(composition.SPECIES, Y) if y > 0}
    inline = "{" + ", ".join(f"{s}={y!r}" for s, y in table.items()) + "}"
    gasifier("gasifier.main_tuyere_gas_basis=mass", f"gasifier.main_tuyere_gas_fractions={inline}")


def test_molar_masses_are_those_of_the_cantera_mixture():
    from cdmelt.toolkit.gasmix import gas_mixture

    gas = gas_mixture()
    assert tuple(gas.species_names) == composition.SPECIES
    np.testing.assert_allclose(composition.MOLAR_MASS_KG_MOL, gas.molecular_weights * 1e-3, rtol=1e-14)


def test_mass_and_mole_fractions_convert_back_and_forth():
    X = np.array([0.1, 0.05, 0.2, 0.15, 0.4, 0.05, 0.01, 0.04])
    np.testing.assert_allclose(composition.mole_from_mass(composition.mass_from_mole(X)), X, rtol=1e-13)


# --- tuyeres ----------------------------------------------------------------------


def test_main_tuyere_above_the_shaft_is_refused_with_the_wall_range():
    msg = refused("gasifier.main_tuyere_height_m=9")
    assert msg == ("gasifier.main_tuyere_height_m = 9.0 is outside the shaft's wall; allowed [0.0, 4.0] "
                   "(geometry.size_m[-1], the domain's height)")
    assert "gasifier.secondary_tuyere_height_m = 4.5 is outside the shaft's wall; allowed [0.0, 3.8]" in refused(
        "gasifier.secondary_tuyere_height_m=4.5", "geometry.size_m=[1.0, 1.4, 3.8]")
    assert "gasifier.main_tuyere_height_m = -0.1 is out of range; allowed [0.0, inf]" in refused(
        "gasifier.main_tuyere_height_m=-0.1")


def test_secondary_tuyeres_below_the_main_ones_are_refused():
    msg = refused("gasifier.secondary_tuyere_height_m=0.1")
    assert "gasifier.secondary_tuyere_height_m = 0.1 is not above gasifier.main_tuyere_height_m = 0.15; " \
           "allowed (0.15, 4.0]" in msg


def test_tuyere_count_and_azimuth_ranges():
    assert "gasifier.main_tuyere_count = 0 is out of range; allowed [1, 64]" in refused("gasifier.main_tuyere_count=0")
    assert "gasifier.main_tuyere_count: expected an integer" in refused("gasifier.main_tuyere_count=2.5")
    assert "gasifier.main_tuyere_azimuth_deg = 360.0 is out of range; allowed [0.0, 360.0)" in refused(
        "gasifier.main_tuyere_azimuth_deg=360")
    assert "gasifier.secondary_tuyere_azimuth_deg = -5.0 is out of range" in refused(
        "gasifier.secondary_tuyere_azimuth_deg=-5")
    assert derived.tuyere_azimuths_deg(4, 0.0) == (0.0, 90.0, 180.0, 270.0)
    assert derived.tuyere_azimuths_deg(3, 300.0) == pytest.approx((300.0, 60.0, 180.0))


# --- feed region and sizes ------------------------------------------------------


def test_default_feed_region_is_the_top_layer_of_the_shaft():
    assert FEED_LAYER_DEPTH_M == 0.1
    assert derived.feed_region_height_m(gasifier()) == (4.0 - FEED_LAYER_DEPTH_M, 4.0)
    assert derived.feed_region_height_m(gasifier("geometry.size_m=[1.0, 1.4, 3.5]")) == (3.5 - FEED_LAYER_DEPTH_M, 3.5)
    assert derived.feed_region_height_m(gasifier("gasifier.feed_region_height_m=[2.0, 2.5]")) == (2.0, 2.5)


@pytest.mark.parametrize("region", ["[-0.1, 1.0]", "[3.9, 4.2]", "[2.0, 2.0]", "[2.5, 2.0]"])
def test_feed_region_outside_the_domain_is_refused(region):
    msg = refused(f"gasifier.feed_region_height_m={region}")
    value = str([float(v) for v in region.strip("[]").split(",")])
    assert msg == (f"gasifier.feed_region_height_m = {value} is outside the domain; allowed [z_min, z_max] with "
                   "0.0 <= z_min < z_max <= 4.0 (geometry.size_m[-1], the domain's height)")


def test_feed_region_shallower_than_a_parcel_is_refused():
    msg = refused("gasifier.feed_region_height_m=[3.95, 4.0]")
    assert "less than the 0.07 m parcel of solids[0] (msw); allowed z_max - z_min >= 0.07 m" in msg


def test_rosin_rammler_spread_range_and_the_feed_default():
    from cdmelt.fullmodel.dem.feed import RR_SPREAD_ASSUMED

    assert RR_SPREAD_ASSUMED == gasifier().gasifier.rosin_rammler_spread == 3.0
    assert "gasifier.rosin_rammler_spread = 0.0 is out of range; allowed (0.0, 100.0]" in refused(
        "gasifier.rosin_rammler_spread=0")
    assert "gasifier.rosin_rammler_spread = 150.0 is out of range" in refused("gasifier.rosin_rammler_spread=150")


def test_feed_from_the_scene_takes_its_region_and_spread():
    from cdmelt.fullmodel.dem.feed import feed_from_scene

    feed = feed_from_scene(gasifier("gasifier.rosin_rammler_spread=1.5"))
    assert {c.sizes.spread for c in feed.classes} == {1.5}
    region = feed.region
    assert region.kind == "disc" and (region.lo_m[2], region.hi_m[2]) == (4.0 - FEED_LAYER_DEPTH_M, 4.0)
    assert region.radius_m == pytest.approx(0.5 * (1.0 + 0.4 * (4.0 - FEED_LAYER_DEPTH_M) / 4.0), rel=1e-14)  # the narrower end


# --- feed rates -------------------------------------------------------------------


@pytest.mark.parametrize("key", ["msw_feed_kg_h", "coal_feed_kg_h", "slag_recycle_kg_h", "main_tuyere_Nm3_h",
                                 "secondary_tuyere_Nm3_h"])
def test_negative_feed_or_tuyere_rate_is_refused(key):
    assert refused(f"gasifier.{key}=-1") == f"gasifier.{key} = -1.0 is out of range; allowed [0.0, inf]"


# --- slag tap and initiation --------------------------------------------------------


def test_slag_tap_outside_the_shaft_or_on_no_side_is_refused():
    assert refused("gasifier.slag_tap_height_m=4.0") == (
        "gasifier.slag_tap_height_m = 4.0 is outside the shaft; allowed [0.0, 4.0) (geometry.size_m[-1], the "
        "domain's height)")
    assert "gasifier.slag_tap_height_m = -0.5 is out of range; allowed [0.0, inf]" in refused(
        "gasifier.slag_tap_height_m=-0.5")
    assert "gasifier.slag_tap_side = 'z-' is not allowed; allowed values: 'x-', 'x+', 'y-', 'y+'" in refused(
        "gasifier.slag_tap_side=z-")
    above = gasifier("gasifier.slag_tap_height_m=1.0")
    assert any("slag_tap_height_m = 1.0 m is above gasifier.main_tuyere_height_m" in w for w in above.warnings)


def test_initiation_period_range_and_a_period_past_the_end_warns():
    assert "gasifier.remove_at_liquidus_until_s = -1.0 is out of range; allowed [0.0, inf]" in refused(
        "gasifier.remove_at_liquidus_until_s=-1")
    long = gasifier("gasifier.remove_at_liquidus_until_s=6000")
    assert any("the whole run is the initiation period" in w for w in long.warnings)
    assert not any("initiation" in w for w in gasifier().warnings)


# --- geometry ---------------------------------------------------------------------


def test_a_shaft_flows_along_z_and_has_three_sizes():
    msg = refused("geometry.flow_axis=y")
    assert msg == ("geometry.flow_axis = 'y' is not allowed with geometry.shape = 'shaft': its axis is the vertical, "
                   "z up (the full model's DEM and walls); allowed values: 'z'")
    assert "geometry.size_m = [1.0, 4.0] has 2 values; geometry.shape = 'shaft' needs 3" in refused(
        "geometry.size_m=[1.0, 4.0]")


def test_without_a_geometry_the_heights_are_checked_against_zero_and_each_other_only():
    data = tomllib.loads(GASIFIER.read_text(encoding="utf-8"))
    del data["geometry"]
    scene = scene_from_dict(data, ["gasifier.main_tuyere_height_m=1.0", "gasifier.secondary_tuyere_height_m=9.0"])
    assert scene.gasifier.secondary_tuyere_height_m == 9.0
    with pytest.raises(ConfigError, match=r"feed_region_height_m = \[2.0, 1.0\] is outside the domain; allowed "
                                          r"\[z_min, z_max\] with 0.0 <= z_min < z_max <= inf$"):
        scene_from_dict(data, ["gasifier.feed_region_height_m=[2.0, 1.0]"])
    with pytest.raises(ConfigError, match="no geometry.size_m to place the default"):
        derived.feed_region_height_m(scene)


# --- the 1D gasifier ignores the full model's keys --------------------------------


def test_the_1d_inputs_do_not_depend_on_the_full_model_keys():
    base = params_from_scene(gasifier())
    changed = params_from_scene(gasifier(
        "gasifier.initial_gas_fractions={CO2=1.0}", "gasifier.main_tuyere_gas_fractions={O2=0.3, N2=0.6, H2O=0.1}",
        "gasifier.main_tuyere_count=6", "gasifier.main_tuyere_azimuth_deg=30", "gasifier.secondary_tuyere_count=2",
        "gasifier.feed_region_height_m=[3.0, 3.5]", "gasifier.rosin_rammler_spread=1.2", "gasifier.slag_tap_side=y-",
        "gasifier.slag_tap_height_m=0.1", "gasifier.remove_at_liquidus_until_s=0"))
    assert changed == base
    data = tomllib.loads(GASIFIER.read_text(encoding="utf-8"))
    data["geometry"].pop("flow_axis")
    assert params_from_scene(scene_from_dict(data)) == base


def test_the_1d_gasifier_takes_its_cell_count_from_the_scene_and_refuses_too_few():
    assert params_from_scene(gasifier()).n_cells == 40
    assert params_from_scene(gasifier("numerics.gasifier_cells=160")).n_cells == 160
    with pytest.raises(ConfigError, match="gasifier_cells"):
        gasifier("numerics.gasifier_cells=2")


def test_plan_refuses_a_tuyere_outside_the_wall_in_one_line():
    res = subprocess.run([sys.executable, "-m", "cdmelt.cli", "plan", str(GASIFIER), "--set",
                          "gasifier.main_tuyere_height_m=9"], capture_output=True, text=True, timeout=120)
    assert res.returncode == 2
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in res.stderr
    assert lines[0] == ("cdmelt: error: gasifier.main_tuyere_height_m = 9.0 is outside the shaft's wall; allowed "
                        "[0.0, 4.0] (geometry.size_m[-1], the domain's height)")
