"""Reference data: every file parses with its provenance, the numbers are the
thesis's, the tables agree with each other and with hand calculations, and the
loader refuses incomplete provenance."""

import csv
import io
import math
import re
import shutil

import pytest

from cdmelt.toolkit import refdata
from cdmelt.toolkit.errors import ConfigError

DATA = refdata.data_dir()
DATA_FILES = sorted(p.name for p in DATA.glob("*.csv"))
THESIS_FIGURES = ["4.2", "4.3", "4.5", "4.6", "4.7", "5.2", "5.6", "6.2", "6.4", "6.5", "6.6"]


def table(name):
    return refdata.read_table(name)[0]


def property_value(frame, material, prop):
    rows = frame[(frame["material"] == material) & (frame["property"] == prop)]
    assert len(rows) == 1, (material, prop)
    return float(rows["value"].iloc[0])


def pairs(text):
    """'CO:1;O2:0.25' -> {'CO': 1.0, 'O2': 0.25}; empty -> {}."""
    if not isinstance(text, str) or not text:
        return {}
    return {name: float(coef) for name, coef in (item.split(":") for item in text.split(";"))}


def elements(species):
    """Element counts of a formula such as C6H6, C(s) or C1.088H1.732N0.023O0.361(s)."""
    formula = species.removesuffix("(s)")
    counts = {}
    for symbol, number in re.findall(r"([A-Z][a-z]?)(\d*\.?\d*)", formula):
        counts[symbol] = counts.get(symbol, 0.0) + (float(number) if number else 1.0)
    return counts


def element_totals(side):
    totals = {}
    for species, coef in side.items():
        for symbol, n in elements(species).items():
            totals[symbol] = totals.get(symbol, 0.0) + coef * n
    return totals


# ---------------------------------------------------------------- provenance

def test_the_expected_files_are_present():
    expected = {
        "materials.csv", "stated_results.csv", "table_3_2_morsi_alexander.csv",
        "table_4_2_dem_ice_bed.csv", "table_4_3_contact_sweep.csv", "table_5_1_wax_bed_dem.csv",
        "table_5_3_packings.csv", "table_6_1_composition.csv", "table_6_2_kinetics.csv",
    }
    assert expected <= set(DATA_FILES)


@pytest.mark.parametrize("name", DATA_FILES)
def test_every_data_file_parses_with_its_provenance(name):
    frame, provenance = refdata.read_table(name)
    for key in refdata.TABLE_KEYS:
        assert provenance[key], key
    assert any(provenance.get(key) for key in refdata.LOCATION_KEYS)
    assert len(frame) > 0 and len(frame.columns) >= 2
    assert not frame.columns.str.startswith("Unnamed").any()


@pytest.mark.parametrize("name", DATA_FILES)
def test_readme_lists_every_data_file(name):
    assert f"`{name}`" in (DATA / "README.md").read_text(encoding="utf-8")


def test_continuation_lines_join_the_previous_value():
    notes = refdata.read_table("materials.csv")[1]["notes"]
    # the materials.csv notes run over several '#' lines, one holding a colon
    assert "347.15 K from Tables 5.1/5.2" in notes
    assert "Slack, Phys. Rev. B 22 (1980) 3065" in notes


def write(path, text):
    path.write_text(text, encoding="utf-8")
    return path


GOOD_HEADER = "# title: t\n# source: s\n# table: 9.9\n# units: SI\n# uncertainty: none\n"


def test_a_table_without_a_required_key_is_refused_naming_the_file(tmp_path):
    path = write(tmp_path / "no_units.csv", "# title: t\n# source: s\n# table: 9.9\n# uncertainty: none\na,b\n1,2\n")
    with pytest.raises(ConfigError, match=r"no_units\.csv.*units"):
        refdata.read_table(path)


def test_a_table_without_section_or_table_is_refused(tmp_path):
    path = write(tmp_path / "nowhere.csv", "# title: t\n# source: s\n# units: SI\n# uncertainty: none\na,b\n1,2\n")
    with pytest.raises(ConfigError, match=r"nowhere\.csv.*section"):
        refdata.read_table(path)


def test_a_complete_table_is_read(tmp_path):
    frame, provenance = refdata.read_table(write(tmp_path / "ok.csv", GOOD_HEADER + "a,b\n1,2\n3,4\n"))
    assert provenance["table"] == "9.9"
    assert frame["b"].tolist() == [2, 4]


def test_a_missing_file_is_a_config_error(tmp_path):
    with pytest.raises(ConfigError, match="absent.csv"):
        refdata.read_table(tmp_path / "absent.csv")


def test_data_dir_follows_the_environment(tmp_path, monkeypatch):
    monkeypatch.setenv(refdata.DATA_DIR_ENV, str(tmp_path))
    assert refdata.data_dir() == tmp_path
    monkeypatch.setenv(refdata.DATA_DIR_ENV, str(tmp_path / "nope"))
    with pytest.raises(ConfigError, match="CDMELT_DATA_DIR"):
        refdata.data_dir()


def test_materials_table_is_materials_csv():
    materials = refdata.materials_table()
    assert list(materials.columns) == ["material", "property", "value", "unit", "source"]
    assert property_value(materials, "wax", "latent_heat") == 166000


# ------------------------------------------------------------ stated values

def raw_stated_rows():
    text = (DATA / "stated_results.csv").read_text(encoding="utf-8")
    body = "".join(line for line in text.splitlines(keepends=True) if not line.startswith("#"))
    return list(csv.DictReader(io.StringIO(body)))


def test_stated_keys_are_unique_snake_case():
    keys = [row["key"] for row in raw_stated_rows()]
    assert len(keys) == len(set(keys))
    assert all(re.fullmatch(r"[a-z][A-Za-z0-9]*(_[A-Za-z0-9]+)*", key) for key in keys)
    assert refdata.stated_keys() == keys


def test_every_stated_row_is_complete():
    for row in raw_stated_rows():
        value = refdata.stated(row["key"])
        assert math.isfinite(value.value)
        assert value.unit and value.section and value.source and value.summary
        assert value.kind in refdata.STATED_KINDS
        assert value.uncertainty is None or value.uncertainty > 0


def test_readme_lists_every_stated_key():
    readme = (DATA / "README.md").read_text(encoding="utf-8")
    missing = [row["key"] for row in raw_stated_rows() if f"`{row['key']}`" not in readme]
    assert not missing


@pytest.mark.parametrize(
    "key, value, unit, uncertainty, section",
    [
        # numbers read in the thesis text, section by section
        ("wax_bed_base_pressure_mbar", 7, "mbar", None, "5.2.2"),
        ("wax_bed_peak_pressure_experiment_mbar", 30, "mbar", None, "5.2.2"),
        ("wax_bed_melting_time_s", 500, "s", None, "5.2.2"),
        ("yang_softening_melting_time_max_s", 250, "s", None, "5.2.2"),
        ("chew_experiment_duration_min_s", 3000, "s", None, "5.2.2"),
        ("wax_latent_to_sensible_heat_ratio", 2.5, "-", None, "5.2.2"),
        ("wax_bed_glass_parcel_count", 2074, "-", None, "5.2.1"),
        ("wax_bed_wax_parcel_count", 937, "-", None, "5.2.1"),
        ("wax_bed_cell_count", 4280, "-", None, "5.2.1"),
        ("wax_bed_cell_edge_length_m", 0.030, "m", None, "5.2.1"),
        ("ch5_dem_timestep_s", 0.005, "s", None, "5.2.1"),
        ("ch4_dem_timestep_s", 1e-3, "s", None, "4.2"),
        ("ch6_dem_timestep_s", 5e-4, "s", None, "6.3"),
        ("ice_bed_particle_count", 231, "-", None, "4.3.1"),
        ("ice_bed_particle_diameter_m", 0.0262, "m", None, "4.3.1"),
        ("nonfloating_bed_total_mass_kg", 1.0, "kg", None, "4.3.3"),
        ("nonfloating_bed_inlet_velocity_m_s", 0.13, "m/s", None, "4.3.3"),
        ("wax_bed_run_wall_time_days", 5, "days", None, "5.3"),
        ("wterf_capacity_t_per_day", 11.5, "t/day", None, "6.3"),
        ("gasifier_msw_feed_rate_kg_h", 446, "kg/h", None, "6.3"),
        ("gasifier_coal_feed_rate_kg_h", 50, "kg/h", None, "6.3"),
        ("gasifier_slag_recycle_rate_kg_h", 130, "kg/h", None, "6.3"),
        ("gasifier_main_tuyere_air_rate_Nm3_h", 400, "Nm3/h", None, "6.3"),
        ("slag_outlet_temperature_recycling_K", 1564, "K", 33, "6.4"),
        ("slag_outlet_temperature_no_recycling_K", 1562, "K", 20, "6.4"),
        ("slag_outlet_temperature_observed_K", 1638, "K", 43, "6.4"),
        ("freeboard_temperature_increase_with_recycling_K", 60, "K", None, "6.4"),
        ("msw_sample_removal_temperature_K", 1517, "K", None, "6.4"),
        ("msw_removal_beta", 0.95, "-", None, "6.4"),
    ],
)
def test_stated_values_are_the_thesis_numbers(key, value, unit, uncertainty, section):
    stated = refdata.stated(key)
    assert stated.value == value
    assert stated.unit == unit
    assert stated.uncertainty == uncertainty
    assert stated.section == section
    assert stated.source.startswith("Soon PhD thesis")


def test_the_six_inlet_cases_of_4_3_1():
    cases = [
        (refdata.stated(f"ice_bed_case_{i}_inlet_velocity_m_s").value,
         refdata.stated(f"ice_bed_case_{i}_inlet_temperature_K").value)
        for i in range(1, 7)
    ]
    assert len(cases) == refdata.stated("ice_bed_case_count").value
    assert cases == [(0.01, 303.15), (0.05, 303.15), (0.1, 303.15), (0.1, 303.15), (0.1, 293.15), (0.1, 283.15)]


def test_design_figures_carry_their_source():
    design = [key for key in refdata.stated_keys() if refdata.stated(key).kind == "design_figure"]
    assert {refdata.stated(key).value for key in design} == {1800, 900, 1100, 2}
    for key in design:
        assert refdata.stated(key).source == ("docs/design.md §8 (design figures for this kind of shaft furnace; "
                                              "no published source named)")


def test_unknown_stated_key_names_the_closest():
    with pytest.raises(ConfigError, match="wax_bed_base_pressure_mbar"):
        refdata.stated("wax_base_pressure_mbar")


def test_a_duplicated_stated_key_is_refused(tmp_path, monkeypatch):
    header = "".join(line for line in (DATA / "stated_results.csv").open(encoding="utf-8") if line.startswith("#"))
    row = "dup_s,1,s,,stated_input,1.1,test,x\n"
    write(tmp_path / "stated_results.csv",
          header + "key,value,unit,uncertainty,kind,section,source,quote_summary\n" + row + row)
    monkeypatch.setenv(refdata.DATA_DIR_ENV, str(tmp_path))
    with pytest.raises(ConfigError, match="dup_s"):
        refdata.stated("dup_s")


# ------------------------------------- tables against the thesis and by hand

def test_table_4_2_matches_the_text():
    dem = table("table_4_2_dem_ice_bed.csv").set_index("parameter")["value"]
    assert dem.to_dict() == {
        "initial_particle_count": 231, "particle_particle_spring_constant": 200,
        "particle_wall_spring_constant": 400, "normal_restitution_coefficient": 0.6,
        "friction_coefficient": 0.3,
    }
    assert dem["initial_particle_count"] == refdata.stated("ice_bed_particle_count").value


def test_ice_bed_mass_from_count_diameter_and_density():
    # 231 spheres of 26.2 mm at 920 kg/m3: 231 * 920 * pi/6 * 0.0262^3 = 2.0013 kg, the stated 2.0 kg
    rho = property_value(refdata.materials_table(), "ice", "density")
    n = refdata.stated("ice_bed_particle_count").value
    d = refdata.stated("ice_bed_particle_diameter_m").value
    mass = n * rho * math.pi / 6 * d**3
    assert mass == pytest.approx(2.0013, abs=1e-4)
    assert mass == pytest.approx(refdata.stated("ice_bed_total_mass_kg").value, abs=0.005)


def test_table_4_3_has_the_twelve_combinations():
    sweep = table("table_4_3_contact_sweep.csv")
    assert len(sweep) == refdata.stated("nonfloating_bed_contact_combination_count").value == 12
    assert not sweep.duplicated().any()
    assert sweep.groupby("restitution_coefficient").size().to_dict() == {0.3: 1, 0.6: 5, 0.8: 5, 0.9: 1}
    assert sweep["spring_constant_N_m"].between(
        refdata.stated("nonfloating_bed_spring_constant_min_N_m").value,
        refdata.stated("nonfloating_bed_spring_constant_max_N_m").value,
    ).all()


def drag_coefficient(constants, reynolds):
    return constants.a1 + constants.a2 / reynolds + constants.a3 / reynolds**2


def test_morsi_alexander_bands_tile_the_axis_and_meet():
    bands = table("table_3_2_morsi_alexander.csv")
    assert bands["Re_min"].iloc[0] == 0 and math.isinf(bands["Re_max"].iloc[-1])
    assert (bands["Re_min"].iloc[1:].to_numpy() == bands["Re_max"].iloc[:-1].to_numpy()).all()
    # Stokes band: C_d = 24/Re, e.g. 480 at Re = 0.05
    assert drag_coefficient(bands.iloc[0], 0.05) == pytest.approx(480)
    # neighbouring bands give nearly the same C_d at their common edge; a mistyped constant
    # gives a jump of order one. The published constants jump most at Re = 1e4:
    # 0.46 - 490.546e-4 + 578700e-8 = 0.41673 against 0.5191 - 1662.5e-4 + 5416700e-8 = 0.40702 (2.4 %)
    for (_, below), (_, above) in zip(bands.iloc[:-1].iterrows(), bands.iloc[1:].iterrows()):
        edge = below.Re_max
        jump = abs(drag_coefficient(below, edge) / drag_coefficient(above, edge) - 1)
        assert jump < (0.025 if edge == 1e4 else 0.005), edge


def test_table_5_1_dem_values():
    dem = table("table_5_1_wax_bed_dem.csv").set_index(["item", "parameter"])["value"]
    assert dem[("wax", "diameter")] == 0.011 and dem[("glass", "diameter")] == 0.017
    assert dem[("wax", "particle_particle_spring_constant")] == 1500
    assert dem[("glass", "particle_particle_spring_constant")] == 6000
    assert dem[("wax-glass", "particle_particle_spring_constant")] == 1500
    assert dem[("wax-wall", "particle_wall_spring_constant")] == 1500
    assert dem[("glass-wall", "particle_wall_spring_constant")] == 2000
    assert dem[("wax", "normal_restitution_coefficient")] == 0.8
    assert dem[("glass", "normal_restitution_coefficient")] == 0.9
    assert dem[("wax-glass", "normal_restitution_coefficient")] == 0.8


def test_table_5_3_parcel_factors_are_diameter_ratios_cubed():
    setups = table("table_5_3_packings.csv")
    particle_diameter = {"top_bottom": 0.017, "middle": 0.011}
    for row in setups.itertuples():
        # Eq. 55: N_p = (d_pa / d_p)^3, printed to two decimals, e.g. (0.028/0.017)^3 = 4.468 -> 4.47
        assert row.N_p == round((row.diameter_m / particle_diameter[row.layer]) ** 3, 2)


def test_table_5_3_counts_follow_the_stated_void_fraction():
    # S1 counts are the whole particles filling the layer volume at void fraction 0.325:
    # top+bottom: pi/4 0.3^2 (0.15+0.35) 0.675 / (pi/6 0.017^3) = 9273.9 -> 9273
    # middle:     pi/4 0.3^2 0.06 0.675 / (pi/6 0.011^3)        = 4107.8 -> 4107
    setups = table("table_5_3_packings.csv").set_index(["setup", "layer"])
    solid = 1 - refdata.stated("wax_bed_void_fraction").value
    area = math.pi / 4 * refdata.stated("wax_reactor_diameter_m").value ** 2
    heights = {
        "top_bottom": refdata.stated("wax_bed_layer_height_bottom_m").value + refdata.stated("wax_bed_layer_height_top_m").value,
        "middle": refdata.stated("wax_bed_layer_height_middle_m").value,
    }
    for layer, height in heights.items():
        row = setups.loc[("S1", layer)]
        ideal = area * height * solid / (math.pi / 6 * row.diameter_m**3)
        assert row["count"] == math.floor(ideal)
        # the S3 parcel counts are the S1 particles grouped N_p at a time: 9273/4.47 -> 2074, 4107/4.38 -> 937
        parcels = setups.loc[("S3", layer)]
        assert parcels["count"] == math.floor(row["count"] / parcels.N_p)
    assert setups.loc[("S3", "top_bottom"), "count"] == refdata.stated("wax_bed_glass_parcel_count").value
    assert setups.loc[("S3", "middle"), "count"] == refdata.stated("wax_bed_wax_parcel_count").value
    s1, s3 = setups.loc["S1", "count"].sum(), setups.loc["S3", "count"].sum()
    assert (s1, s3) == (refdata.stated("wax_bed_dem_count_particles").value,
                        refdata.stated("wax_bed_dem_count_coarse_grained").value) == (13380, 3011)


def test_wax_latent_to_sensible_ratio_by_hand():
    # 166000 J/kg / (2500 J/kg K * (347.15 - 320.15) K) = 2.459, "about 2.5" in Section 5.2.2
    materials = refdata.materials_table()
    span = property_value(materials, "wax", "T_liquidus") - property_value(materials, "wax", "T_solidus")
    ratio = property_value(materials, "wax", "latent_heat") / (property_value(materials, "wax", "cp") * span)
    assert ratio == pytest.approx(2.4593, abs=1e-4)
    assert ratio == pytest.approx(refdata.stated("wax_latent_to_sensible_heat_ratio").value, abs=0.05)


def cp_of(component, temperature_K):
    frame = table("table_6_1_composition.csv")
    c = {p: property_value(frame, component, p) for p in ("cp_c0", "cp_c1", "cp_c2")}
    return c["cp_c0"] + c["cp_c1"] * temperature_K + c["cp_c2"] * temperature_K**2


@pytest.mark.parametrize(
    "component, expected",
    [
        ("msw_component_water", 4200.0),                    # constant
        ("msw_component_volatile", 4.5099e3 - 101.4917),    # 4.5099 * 1000 - 101.4917 = 4408.4083
        ("msw_component_fixed_carbon", -685 + 2090 + 420),  # -6.85e-4 * 1e6 + 2.09 * 1000 + 420 = 1825
        ("msw_component_ash", -195 + 644 + 644),            # -1.95e-4 * 1e6 + 0.644 * 1000 + 644 = 1093
    ],
)
def test_table_6_1_heat_capacity_at_1000_K(component, expected):
    assert cp_of(component, 1000.0) == pytest.approx(expected, rel=1e-12)


def test_table_6_1_msw_analyses_close_to_one():
    composition, materials = table("table_6_1_composition.csv"), refdata.materials_table()
    chno = sum(property_value(composition, "msw", f"{e}_mass_fraction") for e in "CHNO")
    ash = property_value(materials, "msw", "ash_mass_fraction_dry")
    assert chno + ash == pytest.approx(1.0, abs=1e-12)  # 0.9161 + 0.0839
    proximate = ash + sum(property_value(materials, "msw", f"{p}_mass_fraction_dry") for p in ("volatile", "fixed_carbon"))
    assert proximate == pytest.approx(1.0, abs=1e-12)  # 0.7989 + 0.1172 + 0.0839
    for material in ("msw", "coal", "slag"):
        low = property_value(composition, material, "diameter_min")
        high = property_value(composition, material, "diameter_max")
        assert 0 < low < high


def kinetics():
    return refdata.read_table("table_6_2_kinetics.csv")[0]


def test_table_6_2_numbers_as_printed():
    rates = kinetics().set_index(["reaction_id", "variant"])
    co = rates.loc[("co_oxidation", "all")]
    assert (co.pre_exponential, co.activation_energy) == (3.165e12, 1.8e5)
    assert pairs(co.orders) == {"CO": 1, "O2": 0.25, "H2O": 0.5}
    benzene = rates.loc[("c6h6_total_oxidation", "all")]
    assert (benzene.pre_exponential, benzene.activation_energy) == (1.783, 1.255e5)
    assert pairs(benzene.orders) == {"C6H6": -0.1, "O2": 1.25}
    assert pairs(rates.loc[("ch4_oxidation", "all")].orders) == {"CH4": 0.3, "O2": 1.3}
    assert rates.loc[("water_gas_shift_backward", "all")].activation_energy == 4.729e4
    assert rates.loc[("devolatilization", "all")].pre_exponential == 2.0e11
    assert rates.loc[("char_oxidation", "coal")].pre_exponential == 4.53e-6
    assert rates.loc[("char_steam_gasification", "msw")].pre_exponential == 5.0e-6
    assert (kinetics()["units"] == "as given in thesis, units not stated").all()


def test_table_6_2_has_twelve_reactions_and_both_char_variants():
    rates = kinetics()
    assert rates["reaction_id"].nunique() == 12 and len(rates) == 15
    assert not rates.duplicated(["reaction_id", "variant"]).any()
    for reaction in ("char_oxidation", "char_co2_gasification", "char_steam_gasification"):
        assert set(rates.loc[rates["reaction_id"] == reaction, "variant"]) == {"msw", "coal"}


def parse_equation(equation):
    def side(text):
        terms = {}
        for term in text.split(" + "):
            parts = term.split()
            coef, species = (1.0, parts[0]) if len(parts) == 1 else (float(parts[0]), parts[1])
            terms[species] = coef
        return terms

    left, right = equation.split(" -> ")
    return side(left), side(right)


@pytest.mark.parametrize("row", kinetics().to_dict("records"), ids=lambda r: f"{r['reaction_id']}-{r['variant']}")
def test_table_6_2_reactions_balance_elements(row):
    reactants, products = pairs(row["reactants"]), pairs(row["products"])
    assert parse_equation(row["equation"]) == (reactants, products)
    before, after = element_totals(reactants), element_totals(products)
    assert before.keys() == after.keys()
    for symbol in before:
        assert after[symbol] == pytest.approx(before[symbol], abs=1e-9), symbol
    assert set(pairs(row["orders"])) <= set(reactants) | {"H2O"}  # CO oxidation is catalysed by H2O


# ---------------------------------------------------------------- curves

CURVE = (
    "# source: Soon PhD thesis, Figure 5.2(b)\n# figure: 5.2\n# digitiser: test\n"
    "# uncertainty: 1 s, 0.2 mbar\n# x_unit: s\n# y_unit: mbar\nx,y\n0,7.0\n100,7.4\n"
)


def test_a_complete_curve_is_read(tmp_path):
    curve, provenance = refdata.read_curve(write(tmp_path / "fig5_2_pressure.csv", CURVE))
    assert curve["y"].tolist() == [7.0, 7.4]
    assert provenance["figure"] == "5.2" and provenance["y_unit"] == "mbar"


def test_a_curve_without_digitiser_is_refused(tmp_path):
    path = write(tmp_path / "fig5_2_pressure.csv", CURVE.replace("# digitiser: test\n", ""))
    with pytest.raises(ConfigError, match=r"fig5_2_pressure\.csv.*digitiser"):
        refdata.read_curve(path)


@pytest.mark.parametrize(
    "name, text, message",
    [
        ("fig4_2_pressure.csv", CURVE, "named fig5_2_"),
        ("fig5_2_pressure.csv", CURVE.replace("x,y", "t,p"), "expected exactly x,y"),
        ("fig5_2_pressure.csv", CURVE.replace("7.4", "seven"), "numbers"),
        ("fig5_2_pressure.csv", CURVE.replace("7.4", "nan"), "finite"),
        ("fig5_2_pressure.csv", CURVE.replace("# figure: 5.2", "# figure: five"), "written like 4.2"),
    ],
)
def test_malformed_curves_are_refused(tmp_path, name, text, message):
    with pytest.raises(ConfigError, match=message):
        refdata.read_curve(write(tmp_path / name, text))


def test_no_curves_today_and_every_listed_figure_missing():
    assert refdata.available_curves() == []
    assert refdata.listed_figures() == THESIS_FIGURES
    assert refdata.missing_figures() == THESIS_FIGURES


def test_a_digitised_curve_leaves_the_missing_list(tmp_path, monkeypatch):
    shutil.copy(DATA / "README.md", tmp_path / "README.md")
    (tmp_path / "curves").mkdir()
    write(tmp_path / "curves" / "fig5_2_pressure.csv", CURVE)
    monkeypatch.setenv(refdata.DATA_DIR_ENV, str(tmp_path))
    assert [p.name for p in refdata.available_curves()] == ["fig5_2_pressure.csv"]
    assert refdata.missing_figures() == [f for f in THESIS_FIGURES if f != "5.2"]


def test_stated_values_are_plain_python_types():
    value = refdata.stated("slag_outlet_temperature_observed_K")
    assert type(value.value) is float and type(value.uncertainty) is float
    assert value.section == "6.4"
