"""Packing (insertion, layer counts, pour-and-settle, save/load, layer analysis) and
VTK output of the DEM. The full S1-S3 comparison is marked slow."""

import base64
import math
import xml.etree.ElementTree as ET
from pathlib import Path

import numba
import numpy as np
import pytest

from cdmelt.fullmodel.dem import packing as pk
from cdmelt.fullmodel.dem.vtk import PvdSeries
from cdmelt.toolkit.errors import ConfigError
from cdmelt.toolkit.scene import load_scene

CASES = Path(__file__).resolve().parents[1] / "validation" / "cases"


def test_layer_counts_of_s1_by_hand():
    # S1: 9273 glass over layers of 0.15 m and 0.35 m: 9273 * 0.3 = 2781.9 -> 2782, and 6491;
    # 4107 wax in the one middle layer (thesis Table 5.3).
    scene = load_scene(CASES / "packing_S1.toml")
    assert pk.layer_counts(scene) == [2782, 4107, 6491]


def test_thesis_counts_follow_from_void_fraction_0_325():
    # Thesis §5.3: counts from a void fraction of 0.325 in the 0.3 m column:
    # glass 0.5 m of bed: 0.675 * pi 0.15^2 * 0.5 / (pi 0.017^3 / 6) = 9276 (Table 5.3: 9273).
    n = 0.675 * math.pi * 0.15**2 * 0.5 / (math.pi * 0.017**3 / 6)
    assert n == pytest.approx(9273, rel=1e-3)


def test_lattice_insertion_has_no_overlaps_and_stays_inside():
    rng = np.random.default_rng(0)
    d = rng.uniform(0.01, 0.02, 400)
    x = pk.lattice_insertion(d, 0.1, 0.05, rng)
    gap = np.linalg.norm(x[:, None] - x[None], axis=-1) - 0.5 * (d[:, None] + d[None])
    np.fill_diagonal(gap, np.inf)
    assert gap.min() > 0
    assert np.all(np.hypot(x[:, 0], x[:, 1]) <= 0.1 - 0.5 * d + 0.05 * 0.02)
    assert np.all(x[:, 2] - 0.5 * d >= 0.05)


def test_slab_volumes_sum_to_sphere_volume_and_cut_by_hand():
    # Sphere r = 1 centred at z = 0; slab [0, 0.5]: pi (r^2 u - u^3/3) from 0 to 0.5 = pi (0.5 - 0.041667).
    v = pk.slab_volumes(np.array([0.0]), np.array([1.0]), np.array([-2.0, 0.0, 0.5, 2.0]))
    assert v.sum() == pytest.approx(4.0 / 3.0 * math.pi, rel=1e-14)
    assert v[0, 1] == pytest.approx(math.pi * (0.5 - 0.125 / 3.0), rel=1e-14)


def _small_s3():
    # S3's parcels and layers in a column of a third of the diameter: a ninth of the counts.
    return load_scene(CASES / "packing_S3.toml", ["bed.diameter_m=0.1", "solids.glass.count=230",
                                                  "solids.wax.count=104"])


def test_pour_and_settle_small_layered_bed_and_reload(tmp_path):
    numba.set_num_threads(1)
    scene = _small_s3()
    engine, layer_of_pid = pk.pour_and_settle(scene, seed=1, ke_ratio=1e-3, max_time_per_layer_s=5.0)
    p = engine.p
    assert len(p) == 334
    # layers stay in order: wax centres above the bottom glass, top glass above the wax, on average
    layer = layer_of_pid[p.pid]
    z = [p.x[layer == k, 2].mean() for k in range(3)]
    assert z[0] < z[1] < z[2]
    assert np.all(np.hypot(p.x[:, 0], p.x[:, 1]) < 0.05)
    pk.save_packing(tmp_path / "bed.npz", p, {"scene": scene.scene.name, "seed": 1}, layer_of_pid=layer_of_pid)
    q, meta, extra = pk.load_packing(tmp_path / "bed.npz")
    assert meta["scene"] == "packing_S3" and meta["format"] == pk.PACKING_FORMAT
    assert np.array_equal(q.x, p.x) and np.array_equal(q.pid, p.pid) and np.array_equal(q.n_p, p.n_p)
    assert np.array_equal(extra["layer_of_pid"], layer_of_pid)
    structure = pk.layer_structure(p, layer, math.pi * 0.05**2)
    assert 0 < structure["interfaces_m"][0] < structure["interfaces_m"][1] < structure["top_m"]
    assert sum(structure["solid_volume_m3"]) == pytest.approx(float(p.volume_m3.sum()), rel=1e-9)


def test_vtu_and_pvd_are_readable_xml_with_the_data(tmp_path):
    from cdmelt.fullmodel.dem import Particles
    p = Particles()
    p.add([[0.0, 0.1, 0.2], [1.0, 1.1, 1.2]], [0.01, 0.02], 2500.0, [0, 1], n_p=[1.0, 8.0])
    series = PvdSeries(tmp_path, "bed")
    series.write(p, 0.0)
    series.write(p, 0.5)
    root = ET.parse(tmp_path / "bed_00001.vtu").getroot()
    piece = root.find("UnstructuredGrid/Piece")
    assert piece.get("NumberOfPoints") == "2"

    def decode(name, dtype):
        node = next(a for a in root.iter("DataArray") if a.get("Name") == name)
        raw = base64.b64decode(node.text)
        assert np.frombuffer(raw[:8], np.uint64)[0] == len(raw) - 8
        return np.frombuffer(raw[8:], dtype)

    assert np.array_equal(decode("points", np.float64).reshape(-1, 3), p.x)
    # contact diameter of a parcel of N_p = 8 of 0.02 m: 0.02 * 8^(1/3) = 0.04 m
    assert decode("diameter_m", np.float64) == pytest.approx([0.01, 0.04])
    pvd = ET.parse(tmp_path / "bed.pvd").getroot()
    assert [d.get("timestep") for d in pvd.iter("DataSet")] == ["0.0", "0.5"]


def _compare_s123(results):
    # Acceptance: interfaces and bed top within 5 % of S1. The solid volumes come from the same counts
    # (Table 5.3), so they must agree far closer than 5 %: 1e-3 (measured 3e-4).
    ref = results["packing_S1"]
    for name in ("packing_S2", "packing_S3"):
        for k, label in enumerate(("glass/wax", "wax/glass")):
            assert results[name]["interfaces_m"][k] == pytest.approx(ref["interfaces_m"][k], rel=0.05), \
                f"{name} {label} interface"
        assert results[name]["top_m"] == pytest.approx(ref["top_m"], rel=0.05), f"{name} bed top"
        assert sum(results[name]["solid_volume_m3"]) == pytest.approx(sum(ref["solid_volume_m3"]), rel=1e-3), \
            f"{name} solid volume"


@pytest.mark.slow
def test_coarse_graining_equivalence_s1_s2_s3():
    # Thesis §5.3, Table 5.3 / Fig. 5.7: layer interfaces (equal-volume dividing surfaces) and solid
    # volume of S1, S2, S3 within 5 %, with every spring 8 x Table 5.1's (the 1e-4 s step allows up to
    # 8.3 x), so that the column's weight hardly compresses the beds (mean overlap below 1 % of the
    # radius, measured 0.18-0.67 %). With Table 5.1's springs S3 is 8.2 % above S1 (dem_packing_study.md §7: the particle bed
    # is compressed about N_p^(2/3) times more, relative to the size, than the parcel bed).
    # About 40 min on one thread. Regenerates benchmarks/results/dem_packing_S123_springs8.json.
    from cdmelt.fullmodel.dem.packing import run_s123
    numba.set_num_threads(1)
    out = Path(__file__).resolve().parents[1] / "benchmarks" / "results" / "dem_packing_S123_springs8.json"
    results = run_s123(out, spring_factor=8.0)
    _compare_s123(results)
    assert all(r["mean_overlap_over_radius"] < 0.01 for r in results.values())


def test_compact_runs_while_the_bed_moves_and_stops_at_rest():
    # One 10 mm glass sphere dropped from 0.1 m onto a plane (eta 0.3): its centroid moves during the
    # fall and the bounces (free fall sqrt(2 * 0.095 / 9.81) = 0.139 s), then rests at r - mg/K = 0.005 - 6.4e-6 m. With a
    # 0.1 s window and 1e-3 of the height, `compact` must stop after the fall but long before until_s.
    from cdmelt.fullmodel.dem import Engine, PairTable, Particles, Plane
    numba.set_num_threads(1)
    p = Particles()
    p.add([[0.0, 0.0, 0.1]], 0.01, 2500.0, 0)
    table = PairTable(1)
    for b in (0, table.wall):
        table.set(0, b, 2000.0, 0.3, friction=0.3)
    engine = Engine(p, table, 2e-5, walls=[Plane((0, 0, 0), (0, 0, 1))])
    history = pk.compact(engine, until_s=5.0, window_s=0.1, rel_change=1e-3, check_every_s=0.02)
    t_end, z_end = history[-1]
    assert 0.139 + 0.1 < t_end < 1.0
    m = 2500.0 * math.pi * 0.01**3 / 6.0
    assert z_end == pytest.approx(0.005 - m * 9.81 / 2000.0, rel=1e-5)   # 0.0049936 m
    assert pk.solid_centroid_height_m(p) == z_end


def test_packing_saved_without_coupling_arrays_loads_with_zero_fluid(tmp_path):
    # Packings written before the fluid coupling existed have no drag/fluid arrays: they read as zeros,
    # while a packing missing a mechanical array (here the diameters) is refused by name.
    from cdmelt.fullmodel.dem import Particles
    p = Particles()
    p.add([[0.0, 0.0, 0.1], [0.0, 0.0, 0.2]], 0.01, 2500.0, 0)
    pk.save_packing(tmp_path / "new.npz", p)
    with np.load(tmp_path / "new.npz") as f:
        kept = {k: f[k] for k in f.files if k not in pk.COUPLING_ARRAYS}
    np.savez(tmp_path / "old.npz", **kept)
    q, _, _ = pk.load_packing(tmp_path / "old.npz")
    assert np.array_equal(q.x, p.x) and q.drag_coef_kg_s.shape == (2,) and not q.u_fluid_m_s.any()
    del kept["d_m"]
    np.savez(tmp_path / "broken.npz", **kept)
    with pytest.raises(ConfigError, match="'d_m'"):
        pk.load_packing(tmp_path / "broken.npz")


def test_stack_under_its_weight_compresses_parcels_about_l_squared_less():
    # Why coarse-grained beds on soft springs pack looser than particle beds (benchmarks/results/
    # dem_packing_study.md §7). A vertical stack 0.12 m tall rests on a plane: n = 12 glass spheres of
    # 10 mm, or n / l = 6 parcels of N_p = 8 of them (contact diameter l d, l = 2). With the Sakai scale
    # K_pa = N_p K (thesis §5.3) contact j (0 = the plane) of either stack carries (count - j) spheres'
    # weight and its overlap is (count - j) m g / K: a parcel's N_p m g over N_p K, as for one
    # particle. At the same depth a parcel contact has l times fewer spheres above it, so its overlap
    # is l times smaller in metres and l^2 times smaller relative to its radius. The stacks shorten by
    # n (n + 1) / 2 and (n / l) (n / l + 1) / 2 times m g / K, a ratio l^2 (n + 1) / (n + l) = 3.71
    # (l^2 = 4 for a deep bed).
    from cdmelt.fullmodel.dem import Engine, PairTable, Particles, Plane
    numba.set_num_threads(1)
    d, K, rho, g = 0.01, 6000.0, 2500.0, 9.81
    m = rho * math.pi * d**3 / 6.0                       # one constituent [kg]
    shortening = {}
    for n_p, count in ((1.0, 12), (8.0, 6)):
        r_contact = 0.5 * d * n_p ** (1.0 / 3.0)
        p = Particles()
        p.add([[0.0, 0.0, r_contact * (1 + 2 * j)] for j in range(count)], d, rho, 0, n_p=n_p)
        table = PairTable(1)
        for b in (0, table.wall):
            table.set(0, b, K, 0.1, friction=0.0)   # no tangential load in a straight stack
        engine = Engine(p, table, 5e-6, walls=[Plane((0, 0, 0), (0, 0, 1))])
        engine.run(400_000)     # 2 s: the stack's slowest mode (eta 0.1) rings down to 1e-9
        z = np.sort(p.x[:, 2])
        overlaps = np.concatenate([[r_contact - z[0]], 2 * r_contact - np.diff(z)])
        exact = (count - np.arange(count)) * m * g / K   # [m], the same law for particles and parcels
        assert overlaps == pytest.approx(exact, rel=1e-6), f"N_p = {n_p}"
        shortening[n_p] = overlaps.sum() / (2 * r_contact * count)
    assert shortening[1.0] / shortening[8.0] == pytest.approx(4.0 * 13 / 14, rel=1e-6)


def test_stiffened_scene_scales_every_spring_and_refuses_bad_factors():
    base = load_scene(CASES / "packing_S1.toml")
    stiff = pk.load_stiffened_scene(CASES / "packing_S1.toml", 8.0)
    assert [c.spring_N_m for c in stiff.contacts] == [8.0 * c.spring_N_m for c in base.contacts]
    assert [c.restitution for c in stiff.contacts] == [c.restitution for c in base.contacts]
    assert stiff.dem.dt_s == base.dem.dt_s
    assert pk.load_stiffened_scene(CASES / "packing_S1.toml", np.int64(2)).contacts[0].spring_N_m == 12000.0
    for bad in (0, True, float("nan")):
        with pytest.raises(ConfigError, match=f"spring_factor = {bad!r}"):
            pk.load_stiffened_scene(CASES / "packing_S1.toml", bad)
    # 40 x glass-glass 6000 N/m leaves 3.6 steps of 1e-4 s per collision: the scene's own check refuses it
    with pytest.raises(ConfigError, match=r"dem.dt_s = 0.0001 is too large for contacts\[0\]"):
        pk.load_stiffened_scene(CASES / "packing_S1.toml", 40.0)


def test_contact_statistics_by_hand():
    # Three spheres of r = 0.01 m on a line: centres 0.019 m apart (overlap 0.001 m = 0.1 r) and
    # 0.0205 m apart (a gap); far away a parcel of N_p = 8 of 0.01 m spheres (contact radius 0.01 m)
    # touching a sphere of r = 0.005 m with centres 0.014 m apart: overlap 0.001 m, 0.2 of the smaller
    # radius (0.1 of the larger). Two contacts in six bodies: coordination 2/3; mean 0.15, max 0.2.
    from cdmelt.fullmodel.dem import Particles
    p = Particles()
    p.add([[0, 0, 0], [0.019, 0, 0], [0.0395, 0, 0]], 0.02, 2500.0, 0)
    p.add([[1.0, 0, 0]], 0.01, 2500.0, 0, n_p=8.0)
    p.add([[1.014, 0, 0]], 0.01, 2500.0, 0)
    p.add([[2.0, 0, 0]], 0.02, 2500.0, 0)
    stats = pk.contact_statistics(p)
    assert stats["contacts"] == 2 and stats["coordination"] == pytest.approx(2.0 / 3.0)
    assert stats["mean_overlap_over_radius"] == pytest.approx(0.15, rel=1e-9)
    assert stats["max_overlap_over_radius"] == pytest.approx(0.2, rel=1e-9)


def test_interface_is_the_equal_volume_dividing_surface():
    # Unit spheres (r = 1 m, in a column of area 100 m2 so that the top is found), layer 0 at z = 0,
    # layer 1 at z = 1. One of each: by symmetry the dividing surface is z = 0.5. Two spheres in
    # layer 0: the layer-0 cap above z*, 2 pi (1 - z*)^2 (2 + z*) / 3, equals the layer-1 cap below it,
    # pi z*^2 (3 - z*) / 3 (spherical caps): z* = 0.6527 by brentq. The profiles (sections
    # 2 pi (1 - z^2) and pi (1 - (z - 1)^2)) cross elsewhere, at z = sqrt(3) - 1 = 0.732.
    from scipy.optimize import brentq

    from cdmelt.fullmodel.dem import Particles

    def structure(n_bottom):
        p = Particles()
        p.add([[3.0 * i, 0.0, 0.0] for i in range(n_bottom)] + [[0.0, 3.0, 1.0]], 2.0, 1000.0, 0)
        return pk.layer_structure(p, np.array([0] * n_bottom + [1]), 100.0, bin_m=0.001)

    assert structure(1)["interfaces_m"][0] == pytest.approx(0.5, abs=1e-9)
    z_star = brentq(lambda z: 2 * (1 - z) ** 2 * (2 + z) - z**2 * (3 - z), 0.0, 1.0)   # 0.6527
    two = structure(2)
    assert two["interfaces_m"][0] == pytest.approx(z_star, abs=1e-6)
    assert two["crossings_m"][0] == pytest.approx(math.sqrt(3.0) - 1.0, abs=1e-6)
    p = Particles()
    p.add([[0.0, 0.0, 0.0], [0.0, 3.0, 1.0]], 2.0, 1000.0, 0)
    with pytest.raises(ConfigError, match=r"layers \[1\] hold no particle"):
        pk.layer_structure(p, np.array([0, 2]), 100.0)
