"""ParaView output of cell fields: VTK XML rectilinear grids (.vtr) and a .pvd time series.

ASCII VTK XML (format version 0.1), readable by ParaView without plugins.
Scalars are arrays of shape ``grid.shape``; vectors of shape ``(3, *grid.shape)``.
"""
from __future__ import annotations

from pathlib import Path
from xml.sax.saxutils import quoteattr

import numpy as np

from cdmelt.toolkit.errors import ConfigError
from cdmelt.toolkit.outdir import atomic_write_text

from .grid import Grid


def _data_array(name: str, values: np.ndarray, components: int) -> str:
    text = " ".join(f"{v:.9g}" for v in values.ravel())
    return (f'<DataArray type="Float64" Name={quoteattr(name)} NumberOfComponents="{components}" '
            f'format="ascii">{text}</DataArray>')


def write_vtr(path: str | Path, grid: Grid, cell_fields: dict[str, np.ndarray]) -> Path:
    """Write cell fields on ``grid`` to a .vtr file and return its path."""
    path = Path(path)
    nx, ny, nz = grid.shape
    arrays = []
    for name, values in cell_fields.items():
        values = np.asarray(values, float)
        if values.shape == grid.shape:
            arrays.append(_data_array(name, values.transpose(2, 1, 0), 1))  # VTK order: x fastest
        elif values.shape == (3, *grid.shape):
            arrays.append(_data_array(name, values.transpose(3, 2, 1, 0), 3))
        else:
            raise ConfigError(f"VTK field {name!r} has shape {values.shape}; expected {grid.shape} or (3, ...)")
    extent = f"0 {nx} 0 {ny} 0 {nz}"
    coords = "".join(_data_array(a, grid.faces_m(i), 1) for i, a in enumerate("xyz"))
    text = (f'<?xml version="1.0"?>\n<VTKFile type="RectilinearGrid" version="0.1" byte_order="LittleEndian">\n'
            f'<RectilinearGrid WholeExtent="{extent}">\n<Piece Extent="{extent}">\n'
            f'<CellData>\n' + "\n".join(arrays) + '\n</CellData>\n'
            f'<Coordinates>\n{coords}\n</Coordinates>\n</Piece>\n</RectilinearGrid>\n</VTKFile>\n')
    atomic_write_text(path, text)
    return path


def write_pvd(path: str | Path, entries: list[tuple[float, str | Path]]) -> Path:
    """Write a .pvd collection of ``(time_s, file)`` entries (files relative to the .pvd's folder)."""
    path = Path(path)
    rows = "\n".join(f'<DataSet timestep="{t:.9g}" group="" part="0" file={quoteattr(str(Path(f)))}/>'
                     for t, f in entries)
    atomic_write_text(path, '<?xml version="1.0"?>\n<VTKFile type="Collection" version="0.1">\n<Collection>\n'
                    f'{rows}\n</Collection>\n</VTKFile>\n')
    return path


def flow_fields(state) -> dict[str, np.ndarray]:
    """The cell fields of a `FlowState` worth looking at: pressure, and per phase alpha, T, velocity."""
    out = {"p_Pa": state.p_Pa, "solid_mask": state.grid.solid_mask.astype(float)}
    for i, ph in enumerate(state.phases):
        out[f"alpha_{ph.name}"] = state.fields[i].alpha
        out[f"T_{ph.name}_K"] = state.temperature_K(i)
        out[f"U_{ph.name}_m_s"] = state.cell_velocity_m_s(i)
    return out
