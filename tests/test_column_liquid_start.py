"""The one-cell column started with the 1D shaft's liquid hold-up (`from_reduced.column_from_shaft`,
``liquid_from_reduced``): the slag phase holds each cell's 1D melt at the 1D liquid's temperature, the
bed's melt account starts with its ash and char, and the ledger closes from that start; a slag phase
that holds melt the bed was not told the composition of is refused.
"""
import dataclasses

import numpy as np
import pytest

from cdmelt.fullmodel.fluids.solver import phase_inventory
from cdmelt.fullmodel.gasifier.bed import ReactingBed
from cdmelt.fullmodel.gasifier.from_reduced import column_from_shaft
from cdmelt.reduced.gasifier1d.params import GasifierParams
from cdmelt.reduced.gasifier1d.transient import Shaft
from cdmelt.toolkit import particle_laws as pl
from cdmelt.toolkit.errors import ConfigError


@pytest.fixture(scope="module")
def shaft_with_melt():
    """A cylindrical 1D shaft of 12 cells stepped from its start-up bed until its cells hold melt."""
    sh = Shaft(GasifierParams(n_cells=12).replace(top_diameter_m=1.0))
    for _ in range(80):
        sh.step()
        if sh.holdup.mass_kg().sum() > 0.1:
            break
    assert sh.holdup.mass_kg().sum() > 0.1, "the 1D start-up shaft holds no melt after 80 steps"
    return sh


def test_the_slag_phase_starts_with_the_1d_holdup_of_every_cell(shaft_with_melt):
    sh = shaft_with_melt
    parts, _ = column_from_shaft(sh, moving=True, liquid_from_reduced=True)
    st, g = parts.state, parts.grid
    m_1d = sh.holdup.mass_kg()
    m_full = (st.fields[1].alpha * st.phases[1].rho_kg_m3 * g.cell_volume_m3).ravel()
    np.testing.assert_allclose(m_full, m_1d, rtol=1e-12, atol=1e-15)
    held = m_1d > 0
    np.testing.assert_allclose(st.temperature_K(1).ravel()[held], sh.liquid.T_K[held], rtol=1e-12)
    comps = parts.liquid_components_kg
    assert comps[pl.ASH] == pytest.approx(sh.holdup.ash_kg.sum(), rel=1e-14)
    assert comps[pl.CHAR] == pytest.approx(sh.holdup.char_kg.sum(), rel=1e-14)
    assert comps.sum() == pytest.approx(phase_inventory(g, st, 1)[0], rel=1e-12)


def test_the_ledger_opens_with_the_melt_and_closes_over_steps(shaft_with_melt):
    parts, _ = column_from_shaft(shaft_with_melt, moving=True, solids_time_factor=50.0, liquid_from_reduced=True)
    bed = ReactingBed(parts)
    liquid = bed.ledger.stores["liquid"]
    assert liquid["mass_kg"] == pytest.approx(shaft_with_melt.holdup.mass_kg().sum(), rel=1e-12)
    assert liquid["ash_kg"] == pytest.approx(shaft_with_melt.holdup.ash_kg.sum(), rel=1e-12)
    gas_alpha = parts.state.fields[0].alpha
    assert np.all(gas_alpha > 0) and np.all(gas_alpha + parts.state.fields[1].alpha <= 1.0 + 1e-12)
    for _ in range(5):
        bed.step()
        assert max(bed.closure().values()) < 1e-8
    assert -bed.ledger.flows["slag_tap"]["mass_kg"] > 0.0          # the started melt reaches the tap at once


def test_melt_without_its_composition_is_refused(shaft_with_melt):
    parts, _ = column_from_shaft(shaft_with_melt, moving=True, liquid_from_reduced=True)
    with pytest.raises(ConfigError, match="liquid_components_kg is not given"):
        ReactingBed(dataclasses.replace(parts, liquid_components_kg=None))
    with pytest.raises(ConfigError, match="liquid_components_kg sums to"):
        ReactingBed(dataclasses.replace(parts, liquid_components_kg=2.0 * parts.liquid_components_kg))
