"""The beam's outline in the model's (x, z) plane and the picture of a deformed state
(``shape.png``): the deformed beam over its undeformed outline.

2D: the boundary edges of the beam's triangles. 3D: the outline of the beam's mid-plane
``y = 0`` (the symmetry face of a half model; with ``symmetry = 'none'`` the side view, every
edge of the beam's surface projected on (x, z)). Coordinates in mm.
"""
from __future__ import annotations

import numpy as np

from maepetsc.fem.mesh import boundary_facets
from maepetsc.post import plotting

MID_PLANE_TOL = 1e-9      # m: a vertex with |y| below this lies on the mid-plane y = 0


def _single(pairs: np.ndarray) -> np.ndarray:
    """The rows of the (n, 2) vertex pairs that occur once (unordered)."""
    e = np.sort(pairs, axis=1)
    u, cnt = np.unique(e, axis=0, return_counts=True)
    return u[cnt == 1]


def beam_boundary_edges(mesh) -> np.ndarray:
    """(n, 2) vertex pairs of the edges that belong to exactly one beam cell (2D)."""
    c = mesh.cells[mesh.region == 0]
    return _single(c[:, [[0, 1], [1, 2], [2, 0]]].reshape(-1, 2))


def outline_edges(mesh) -> tuple[np.ndarray, str]:
    """(n, 2) vertex pairs that draw the beam in the (x, z) plane, and what they are: 2D the
    beam's boundary; 3D the mid-plane's outline (half model), else the surface seen from the side."""
    if mesh.dim != 3:
        return beam_boundary_edges(mesh), "outline"
    faces = boundary_facets(mesh.cells[mesh.region == 0])
    mid = faces[np.all(np.abs(mesh.points[faces, 1]) <= MID_PLANE_TOL, axis=1)]
    if len(mid):
        return _single(mid[:, [[0, 1], [1, 2], [2, 0]]].reshape(-1, 2)), "mid-plane y = 0"
    e = np.sort(faces[:, [[0, 1], [1, 2], [2, 0]]].reshape(-1, 2), axis=1)
    return np.unique(e, axis=0), "side view"


def xz_mm(mesh, u_m=None) -> np.ndarray:
    """(n_vertices, 2) vertex positions (x, z) in mm, displaced by ``u_m`` ((nv, dim), m) if given."""
    nv = mesh.n_vertices
    P = np.asarray(mesh.points[:nv], dtype=float)
    if u_m is not None:
        P = P + np.asarray(u_m, dtype=float)[:nv]
    return P[:, [0, -1]] * 1e3


def plot_shape(path: str, mesh, u_m, title: str = "", tip_mm=None) -> str:
    """``path`` (PNG and PDF, :func:`maepetsc.post.plotting.save`): the beam deformed by the vertex
    displacements ``u_m`` ((nv, dim), m) over its undeformed outline (grey, dashed), equal axes,
    the tip (``tip_mm`` = (x, z) deformed, mm) marked."""
    plt = plotting.pyplot()
    from matplotlib.collections import LineCollection

    edges, what = outline_edges(mesh)
    ref, cur = xz_mm(mesh), xz_mm(mesh, u_m)
    fig, ax = plt.subplots(figsize=(6.4, 3.6))
    ax.add_collection(LineCollection(ref[edges], colors="0.55", linewidths=0.8, linestyles="--",
                                     label="undeformed"))
    ax.add_collection(LineCollection(cur[edges], colors="C0", linewidths=1.0, label="deformed"))
    if tip_mm is not None:
        ax.plot([tip_mm[0]], [tip_mm[1]], "o", color="C3", ms=4, label="tip")
    ax.set_aspect("equal")
    ax.autoscale()
    ax.set_xlabel("x (mm)")
    ax.set_ylabel("z (mm)")
    ax.set_title(f"{title}{'; ' if title else ''}{what}" if mesh.dim == 3 else title, fontsize=9)
    ax.legend(fontsize=8, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    fig.tight_layout()
    return plotting.save(fig, path)
