"""VTK XML files that ParaView opens: PolyData (``.vtp``) for walls as line cells with erosion as
cell data, particles as vertices with point data, particle tracks as polylines; ImageData
(``.vti``) for gas fields on the uniform grid, as cell data.

The format is small and documented (VTK's "XML File Formats"); the files are written in ASCII
so that they can be checked by eye and parsed by any XML reader.
"""

from __future__ import annotations

from pathlib import Path
from xml.sax.saxutils import quoteattr

import numpy as np


def _data_array(name: str, values: np.ndarray, components: int = 1) -> str:
    values = np.asarray(values)
    kind = "Int64" if np.issubdtype(values.dtype, np.integer) else "Float64"
    flat = " ".join(repr(float(v)) if kind == "Float64" else str(int(v))
                    for v in values.ravel())
    return (f'<DataArray type="{kind}" Name={quoteattr(name)} '
            f'NumberOfComponents="{components}" format="ascii">{flat}</DataArray>')


def _points3(points2: np.ndarray) -> np.ndarray:
    return np.column_stack([points2, np.zeros(points2.shape[0])])


def write_polydata(path: Path, points: np.ndarray, *, lines: np.ndarray | None = None,
                   point_data: dict | None = None, cell_data: dict | None = None) -> Path:
    """Write points (n, 2) and optional 2-point line cells (m, 2) with data arrays."""
    pts = _points3(np.asarray(points, dtype=float))
    n_lines = 0 if lines is None else len(lines)
    n_verts = pts.shape[0] if lines is None else 0
    parts = ['<?xml version="1.0"?>',
             '<VTKFile type="PolyData" version="1.0" byte_order="LittleEndian">',
             "<PolyData>",
             f'<Piece NumberOfPoints="{pts.shape[0]}" NumberOfVerts="{n_verts}" '
             f'NumberOfLines="{n_lines}" NumberOfStrips="0" NumberOfPolys="0">',
             "<Points>", _data_array("Points", pts, 3), "</Points>"]
    if lines is None:
        parts += ["<Verts>", _data_array("connectivity", np.arange(pts.shape[0])),
                  _data_array("offsets", np.arange(1, pts.shape[0] + 1)), "</Verts>"]
    else:
        parts += ["<Lines>", _data_array("connectivity", np.asarray(lines).ravel()),
                  _data_array("offsets", 2 * np.arange(1, n_lines + 1)), "</Lines>"]
    for tag, data in (("PointData", point_data), ("CellData", cell_data)):
        if data:
            parts.append(f"<{tag}>")
            for name, arr in data.items():
                arr = np.asarray(arr)
                comps = 1 if arr.ndim == 1 else arr.shape[1]
                if comps == 2:
                    arr = _points3(arr)
                    comps = 3
                parts.append(_data_array(name, arr, comps))
            parts.append(f"</{tag}>")
    parts += ["</Piece>", "</PolyData>", "</VTKFile>"]
    path = Path(path)
    path.write_text("\n".join(parts) + "\n")
    return path


def write_walls(path: Path, a: np.ndarray, b: np.ndarray, cell_data: dict) -> Path:
    """Wall segments ``a[k] -> b[k]`` as line cells, one cell per element."""
    n = a.shape[0]
    points = np.vstack([a, b])
    lines = np.column_stack([np.arange(n), np.arange(n) + n])
    return write_polydata(path, points, lines=lines, cell_data=cell_data)


def write_particles(path: Path, x: np.ndarray, point_data: dict) -> Path:
    """Particle positions as vertices."""
    return write_polydata(path, x, point_data=point_data)


def write_tracks(path: Path, lines: list[dict]) -> Path:
    """Particle tracks as polylines (PolyData ``Lines``, one cell of many points each).

    ``lines``: one dict a polyline with ``id`` (the parcel), ``time`` (m,) (s), ``x`` and
    ``v`` (m, 2) (m, m/s), as :func:`particle_erosion.tracks.polylines` gives them. Point data
    ``time_s``, ``velocity_m_s`` and ``speed_m_s``; cell data ``id``.
    """
    x = (np.vstack([ln["x"] for ln in lines]) if lines else np.zeros((0, 2)))
    v = (np.vstack([ln["v"] for ln in lines]) if lines else np.zeros((0, 2)))
    t = (np.concatenate([ln["time"] for ln in lines]) if lines else np.zeros(0))
    sizes = np.array([len(ln["time"]) for ln in lines], dtype=np.int64)
    pts = _points3(np.asarray(x, dtype=float))
    point_data = {"time_s": t, "velocity_m_s": _points3(v), "speed_m_s": np.hypot(*v.T)}
    parts = ['<?xml version="1.0"?>',
             '<VTKFile type="PolyData" version="1.0" byte_order="LittleEndian">',
             "<PolyData>",
             f'<Piece NumberOfPoints="{pts.shape[0]}" NumberOfVerts="0" '
             f'NumberOfLines="{sizes.size}" NumberOfStrips="0" NumberOfPolys="0">',
             "<Points>", _data_array("Points", pts, 3), "</Points>",
             "<Lines>", _data_array("connectivity", np.arange(pts.shape[0])),
             _data_array("offsets", np.cumsum(sizes)), "</Lines>", "<PointData>"]
    parts += [_data_array(name, arr, 3 if np.ndim(arr) == 2 else 1)
              for name, arr in point_data.items()]
    parts += ["</PointData>", "<CellData>",
              _data_array("id", np.array([ln["id"] for ln in lines], dtype=np.int64)),
              "</CellData>", "</Piece>", "</PolyData>", "</VTKFile>"]
    path = Path(path)
    path.write_text("\n".join(parts) + "\n")
    return path


def write_image_data(path: Path, origin: tuple[float, float], spacing: tuple[float, float],
                     shape: tuple[int, int], cell_data: dict) -> Path:
    """Cell-centred fields of a uniform ``nx`` by ``ny`` grid as VTK ImageData (``.vti``).

    ``cell_data`` maps names to arrays of shape ``(nx, ny)`` (scalars) or ``(nx, ny, 2)``
    (vectors, written with a zero third component); the grid is one cell thick in z.
    """
    nx, ny = shape
    parts = ['<?xml version="1.0"?>',
             '<VTKFile type="ImageData" version="1.0" byte_order="LittleEndian">',
             f'<ImageData WholeExtent="0 {nx} 0 {ny} 0 1" '
             f'Origin="{origin[0]!r} {origin[1]!r} 0.0" '
             f'Spacing="{spacing[0]!r} {spacing[1]!r} {min(spacing)!r}">',
             f'<Piece Extent="0 {nx} 0 {ny} 0 1">', "<CellData>"]
    for name, arr in cell_data.items():
        arr = np.asarray(arr, dtype=float)
        if arr.shape[:2] != (nx, ny):
            raise ValueError(f"cell data {name!r} has shape {arr.shape}, expected ({nx}, {ny})")
        # VTK orders cells with x fastest: transpose [i, j] to [j, i]
        if arr.ndim == 2:
            parts.append(_data_array(name, arr.T))
        else:
            vec = np.zeros((ny, nx, 3))
            vec[..., :arr.shape[2]] = np.transpose(arr, (1, 0, 2))
            parts.append(_data_array(name, vec.reshape(-1, 3), 3))
    parts += ["</CellData>", "</Piece>", "</ImageData>", "</VTKFile>"]
    path = Path(path)
    path.write_text("\n".join(parts) + "\n")
    return path
