"""The moving one-cell column's solids (plug flow, layer feed) and the solids' time factor of a reacting bed.

The plug stacks each parcel's bulk height V / (A (1 - voidage)) in the order the parcels entered, so the
bed surface is the bulk volume over the cross-section and a parcel removed below lets the ones above
descend by its slab; the layer feed gives the 1D model's mass rates layer by layer; with the solids'
time factor S the feed and the laws advance S times faster than the gas while the ledger, kept in the
solids' time with the fluids' change of store S times, closes every step.
"""
import dataclasses
import math

import numpy as np
import pytest

from cdmelt.fullmodel.dem.particles import Particles
from cdmelt.fullmodel.gasifier.accounts import QUANTITIES
from cdmelt.fullmodel.gasifier.bed import ReactingBed
from cdmelt.fullmodel.gasifier.plug_column import LayerFeed, PlugFlowParcels
from cdmelt.toolkit import particle_laws as pl
from cdmelt.toolkit.errors import ConfigError

from test_reacting_bed import _bed

A, VOID, BASE, TOP = 0.5, 0.4, 0.1, 2.0


def _plug(d_m=(0.05, 0.04, 0.06), n_p=(100.0, 50.0, 20.0)):
    p = Particles()
    p.add(np.zeros((len(d_m), 3)), np.array(d_m), 1000.0, 0, n_p=np.array(n_p))
    return PlugFlowParcels(p, BASE, TOP, A, VOID)


def test_the_plug_stacks_bulk_heights_in_order_of_entry():
    plug = _plug()
    p = plug.p
    slab = p.volume_m3 / (A * (1.0 - VOID))
    np.testing.assert_allclose(p.x[:, 2], BASE + np.cumsum(slab) - 0.5 * slab, rtol=1e-14)
    assert plug.bed_surface_m == pytest.approx(BASE + slab.sum(), rel=1e-14)
    pid = plug.add(np.zeros((1, 3)), 0.03, 1000.0, 0, n_p=10.0)
    new = p.pid == pid[0]
    assert p.x[new, 2][0] == pytest.approx(BASE + slab.sum() + 0.5 * p.volume_m3[new][0] / (A * (1 - VOID)))


def test_a_parcel_removed_below_lets_the_ones_above_descend_by_its_slab():
    plug = _plug()
    p = plug.p
    slab0 = p.volume_m3[0] / (A * (1.0 - VOID))
    z_before = p.x[1:, 2].copy()
    plug.remove(np.array([True, False, False]))
    np.testing.assert_allclose(p.x[:, 2], z_before - slab0, rtol=1e-13)


def test_a_shrinking_parcel_lowers_the_bed_surface_by_its_lost_bulk_height():
    plug = _plug()
    surface = plug.bed_surface_m
    v0 = plug.p.volume_m3[0]
    plug.p.d_m[0] *= 0.5
    plug.run(1)
    assert surface - plug.bed_surface_m == pytest.approx((v0 - plug.p.volume_m3[0]) / (A * (1 - VOID)), rel=1e-12)


def test_the_layer_feed_gives_the_rates_layer_by_layer():
    rates, diam = (446.0, 50.0, 0.0), (0.05, 0.03, 0.02)
    feed = LayerFeed(rates, diam, 300.0, 20.0)
    state, fed = feed.start(), []
    for _ in range(14):                           # 98 s in steps of 7 s: layers at 21, 42, 63, 84 s
        state, batch = feed.step(state, np.zeros((0, 3)), np.zeros(0), 7.0)
        fed.append(batch)
    cls = np.concatenate([b.cls for b in fed])
    mass = np.concatenate([b.mass_kg for b in fed])
    assert sorted(np.bincount(cls, minlength=3)) == [0, 4, 4]           # no slag: its rate is 0
    for c in (0, 1):
        assert mass[cls == c].sum() == pytest.approx(4 * rates[c] / 3600.0 * 20.0, rel=1e-12)
        s = pl.new_particle_state(("msw", "coal")[c], diam[c], 300.0)
        n_p = np.concatenate([b.n_p for b in fed])[cls == c]
        np.testing.assert_allclose(n_p * s[:pl.N_MASSES].sum(), rates[c] / 3600.0 * 20.0, rtol=1e-12)
    assert state.owed_kg[0] == pytest.approx(98.0 - 80.0)


def test_a_layer_of_less_than_one_particle_is_refused():
    feed = LayerFeed((1e-6, 0.0, 0.0), (0.05, 0.03, 0.02), 300.0, 1.0)
    with pytest.raises(ConfigError, match="layer_interval_s"):
        feed.step(feed.start(), np.zeros((0, 3)), np.zeros(0), 1.0)
    with pytest.raises(ConfigError, match="voidage"):
        PlugFlowParcels(Particles(), 0.0, 1.0, 1.0, 1.0)


@pytest.fixture(scope="module")
def accelerated():
    """The small reacting bed with its solids ten times faster than its gas, 8 fluid steps."""
    base = _bed()
    bed = ReactingBed(dataclasses.replace(base.parts, solids_time_factor=10.0))
    closures = []
    for _ in range(8):
        bed.step()
        closures.append(bed.closure())
    return bed, closures


def test_the_accelerated_ledger_closes_every_step_with_the_scaling_booked(accelerated):
    bed, closures = accelerated
    for c in closures:
        for q in QUANTITIES:
            assert c[q] < 1e-8, (q, c[q])
    scaling = bed.ledger.flows["fluid_time_scaling"]
    assert abs(scaling["energy_J"]) > 0.0 and abs(scaling["mass_kg"]) > 0.0


def test_the_accelerated_feed_and_clock_run_in_the_solids_time(accelerated):
    bed, _ = accelerated
    t_fluid = bed.parts.state.time_s
    assert bed.solids_time_s == pytest.approx(10.0 * t_fluid, rel=1e-12)
    fed = bed.ledger.flows["feed"]["mass_kg"]
    classes = bed.parts.feed.classes
    expected = sum(c.rate_kg_h / 3600.0 * bed.solids_time_s for c in classes)
    assert abs(fed - expected) <= 0.5 * sum(c.parcel_mass_kg for c in classes) + 1e-12


def test_a_factor_of_one_is_the_unscaled_bed_bit_for_bit():
    a = _bed()
    b = ReactingBed(dataclasses.replace(_bed().parts, solids_time_factor=1.0))
    for _ in range(3):
        a.step()
        b.step()
    assert a.stores() == b.stores()
    assert "fluid_time_scaling" not in b.ledger.flows


@pytest.mark.parametrize("factor", [0.5, math.inf, float("nan"), True])
def test_a_factor_below_one_or_not_finite_is_refused(factor):
    with pytest.raises(ConfigError, match="solids_time_factor"):
        ReactingBed(dataclasses.replace(_bed().parts, solids_time_factor=factor))
