"""Files a run writes: JSON results, top-surface CSV, fields for ParaView (VTU). All atomic.

Every file is written under a temporary name in the target directory and renamed into
place, so an interrupted run never leaves a half-written file behind.
"""
from __future__ import annotations

import contextlib
import json
import os

import numpy as np


@contextlib.contextmanager
def atomic_path(path: str):
    """Yield a temporary path next to ``path``; rename it to ``path`` on success, remove it on error."""
    path = os.fspath(path)
    d = os.path.dirname(os.path.abspath(path))
    os.makedirs(d, exist_ok=True)
    base, ext = os.path.splitext(os.path.basename(path))
    tmp = os.path.join(d, f".{base}.tmp{os.getpid()}{ext}")
    try:
        yield tmp
        os.replace(tmp, path)
    finally:
        if os.path.exists(tmp):
            os.remove(tmp)


def remove_stale_temporaries(directory: str) -> list:
    """Delete temporaries left by a killed run (``.NAME.tmpPID.EXT`` below ``directory``)."""
    import re

    pat = re.compile(r"^\..+\.tmp\d+(\.[^.]+)?$")
    removed = []
    if os.path.isdir(directory):
        for root, _, files in os.walk(directory):
            for f in files:
                if pat.match(f):
                    os.remove(os.path.join(root, f))
                    removed.append(os.path.join(root, f))
    return removed


def write_json(path: str, obj) -> None:
    with atomic_path(path) as tmp:
        with open(tmp, "w") as f:
            json.dump(obj, f, indent=1, default=_jsonable)
            f.write("\n")


def _jsonable(o):
    if isinstance(o, np.ndarray):
        return o.tolist()
    if isinstance(o, (np.floating, np.integer)):
        return o.item()
    raise TypeError(f"not JSON serialisable: {type(o).__name__}")


def write_top_surface_csv(path: str, top_mm) -> None:
    """Deformed top surface z = a/2 as ``x_mm,z_mm`` rows."""
    with atomic_path(path) as tmp:
        np.savetxt(tmp, np.asarray(top_mm), delimiter=",", header="x_mm,z_mm", comments="", fmt="%.9g")


def write_columns_csv(path: str, columns: dict) -> None:
    """Equal-length columns ``{name: values}`` as CSV with a header row."""
    with atomic_path(path) as tmp:
        np.savetxt(tmp, np.column_stack([np.asarray(v, dtype=float) for v in columns.values()]), delimiter=",",
                   header=",".join(columns), comments="", fmt="%.10g")


def write_fields_vtu(path: str, mesh, point_data: dict, cell_data: dict) -> None:
    """Reference mesh (mm) with point and cell fields; warp by ``u_mm`` in ParaView to deform."""
    import meshio

    pts = np.zeros((mesh.n_vertices, 3))
    pts[:, 0] = mesh.points[:, 0] * 1e3
    pts[:, 1] = mesh.points[:, 1] * 1e3
    pd = {}
    for k, v in point_data.items():
        v = np.asarray(v, dtype=float)
        if v.ndim == 2 and v.shape[1] == 2:      # 2D vectors as 3D for ParaView
            v = np.column_stack([v, np.zeros(len(v))])
        pd[k] = v
    cd = {}
    for k, v in cell_data.items():
        v = np.asarray(v, dtype=float)
        if v.ndim == 2 and v.shape[1] == 2:
            v = np.column_stack([v, np.zeros(len(v))])
        cd[k] = [v]
    m = meshio.Mesh(pts, [("triangle", mesh.cells)], point_data=pd, cell_data=cd)
    with atomic_path(path) as tmp:
        meshio.write(tmp, m, file_format="vtu", compression=None)   # zlib: 8x slower to write
