"""ParaView output of DEM particles: one .vtu (VTK XML unstructured grid) per frame,
points with vertex cells and point data, and a .pvd collection indexing the frames
by time. Data arrays are inline base64 (VTK "binary" format, UInt64 headers)."""

from __future__ import annotations

import base64
from pathlib import Path
from xml.sax.saxutils import quoteattr

import numpy as np

from cdmelt.toolkit.outdir import atomic_write_text

_VTK_TYPES = {np.dtype(np.float64): "Float64", np.dtype(np.int64): "Int64", np.dtype(np.int32): "Int32",
              np.dtype(np.uint8): "UInt8"}


def _data_array(name, values):
    arr = np.ascontiguousarray(values)
    if arr.dtype not in _VTK_TYPES:
        arr = arr.astype(np.float64)
    raw = arr.tobytes()
    payload = base64.b64encode(np.uint64(len(raw)).tobytes() + raw).decode("ascii")
    comps = arr.shape[1] if arr.ndim == 2 else 1
    return (f'<DataArray type="{_VTK_TYPES[arr.dtype]}" Name={quoteattr(name)} NumberOfComponents="{comps}" '
            f'format="binary">{payload}</DataArray>')


def write_vtu(path, particles):
    """Write the particles to `path` (.vtu): positions, and per point pid, class,
    diameter (contact), constituent diameter, N_p, velocity, angular velocity,
    temperature and mass-loss fraction."""
    p = particles
    n = len(p)
    fields = {"pid": p.pid, "class": p.cls, "diameter_m": 2.0 * p.radius_m, "particle_diameter_m": p.d_m,
              "N_p": p.n_p, "velocity_m_s": p.v, "omega_rad_s": p.omega, "T_K": p.T_K, "beta": p.beta}
    point_data = "".join(_data_array(k, v) for k, v in fields.items())
    cells = (_data_array("connectivity", np.arange(n, dtype=np.int64))
             + _data_array("offsets", np.arange(1, n + 1, dtype=np.int64))
             + _data_array("types", np.full(n, 1, dtype=np.uint8)))
    text = ('<?xml version="1.0"?>\n'
            '<VTKFile type="UnstructuredGrid" version="1.0" byte_order="LittleEndian" header_type="UInt64">\n'
            f'<UnstructuredGrid><Piece NumberOfPoints="{n}" NumberOfCells="{n}">\n'
            f'<PointData>{point_data}</PointData>\n'
            f'<Points>{_data_array("points", p.x)}</Points>\n'
            f'<Cells>{cells}</Cells>\n'
            '</Piece></UnstructuredGrid>\n</VTKFile>\n')
    atomic_write_text(path, text)


class PvdSeries:
    """A time series of .vtu frames in `folder`, indexed by `folder/name.pvd`."""

    def __init__(self, folder, name="particles"):
        self.folder = Path(folder)
        self.folder.mkdir(parents=True, exist_ok=True)
        self.name = name
        self.frames = []

    def write(self, particles, time_s):
        """Write one frame and rewrite the .pvd index; returns the frame's path."""
        path = self.folder / f"{self.name}_{len(self.frames):05d}.vtu"
        write_vtu(path, particles)
        self.frames.append((float(time_s), path.name))
        entries = "".join(f'<DataSet timestep="{t!r}" part="0" file={quoteattr(f)}/>\n' for t, f in self.frames)
        atomic_write_text(self.folder / f"{self.name}.pvd",
            '<?xml version="1.0"?>\n<VTKFile type="Collection" version="0.1" byte_order="LittleEndian">\n'
            f'<Collection>\n{entries}</Collection>\n</VTKFile>\n')
        return path
