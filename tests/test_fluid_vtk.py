"""ParaView output: the .vtr holds the grid coordinates and cell fields in VTK order; the .pvd lists the steps."""
import xml.etree.ElementTree as ET

import numpy as np

from cdmelt.fullmodel.grid import Grid
from cdmelt.fullmodel.vtk_fields import write_pvd, write_vtr


def test_vtr_round_trip(tmp_path):
    grid = Grid((3, 2, 4), (0.3, 0.2, 0.4))
    scalar = np.arange(24, dtype=float).reshape(grid.shape)
    vector = np.stack([scalar, -scalar, 2 * scalar])
    path = write_vtr(tmp_path / "f_0001.vtr", grid, {"T_K": scalar, "U_m_s": vector})
    root = ET.parse(path).getroot()
    rg = root.find("RectilinearGrid")
    assert rg.get("WholeExtent") == "0 3 0 2 0 4"
    arrays = {a.get("Name"): a for a in root.iter("DataArray")}
    np.testing.assert_allclose(np.array(arrays["x"].text.split(), float), grid.faces_m(0))
    T = np.array(arrays["T_K"].text.split(), float)
    # VTK order: x fastest, then y, then z
    assert T[1] == scalar[1, 0, 0] and T[3] == scalar[0, 1, 0] and T[6] == scalar[0, 0, 1]
    U = np.array(arrays["U_m_s"].text.split(), float).reshape(-1, 3)
    assert arrays["U_m_s"].get("NumberOfComponents") == "3"
    np.testing.assert_array_equal(U[6], vector[:, 0, 0, 1])
    pvd = write_pvd(tmp_path / "fields.pvd", [(0.0, "f_0000.vtr"), (0.5, "f_0001.vtr")])
    sets = ET.parse(pvd).getroot().find("Collection").findall("DataSet")
    assert [(d.get("timestep"), d.get("file")) for d in sets] == [("0", "f_0000.vtr"), ("0.5", "f_0001.vtr")]
