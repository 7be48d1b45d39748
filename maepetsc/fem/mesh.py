"""Triangle meshes: build (gmsh), read, write (gmsh ``.msh``) and validate.

One job: hand the rest of maepetsc a conforming, counter-clockwise, linear triangle mesh
in SI units (metres) with the plane coordinates ``(x, z)``, each cell flagged beam (0),
air (1) or magnet (2, a fixed magnetic body: :mod:`maepetsc.model.magnets`), and the edges of
the outer box boundary (physical curve group ``'outer'``).

Physical groups (in files and in the meshes built here): surfaces ``'beam'`` and
``'air'``, curves ``'outer'``; tag numbers do not matter, names do. A file may split the
beam into more surface groups ``'beam_2'``, ``'beam_3'``, ... (parts of other materials):
all are beam cells, and ``Mesh.beam_group`` says which group each cell is in. Magnets are
surface groups of their own (``Mesh.magnet``: the magnet of each cell, -1 outside magnets;
generated meshes name them ``magnet_0``, ...; a file's are read by the names asked for).

Example:
    >>> m = cantilever_mesh(h_beam=1e-3)
    >>> validate(m)
    >>> m.points[m.cells[m.region == BEAM]].shape[1:]
    (3, 2)
"""
from __future__ import annotations

import contextlib
import math
import os
import warnings
from dataclasses import dataclass

import numpy as np

from maepetsc.model.magnets import group_name

BEAM = 0
AIR = 1
MAGNET = 2
REGION_NAMES = {"beam": BEAM, "air": AIR}
OUTER = "outer"

# Physical tags written by write_mesh (any tags are accepted on reading).
_TAG_OUTER, _TAG_BEAM, _TAG_AIR = 1, 2, 3


@dataclass(eq=False)
class Mesh:
    """A linear triangle mesh of the (x, z) plane.

    Attributes:
        points: ``(nv, 2)`` float64 vertex coordinates in metres, columns ``(x, z)``.
        cells: ``(nc, 3)`` int64 vertex indices, counter-clockwise (positive area).
        region: ``(nc,)`` int8, ``BEAM`` (0), ``AIR`` (1) or ``MAGNET`` (2).
        outer_edges: ``(nb, 2)`` int64 vertex pairs on the outer box boundary.
        source: where a mesh read from a file came from (file, sha256, unit), else None.
        beam_group: ``(nc,)`` int8, index in ``group_names`` of a beam cell's group (0:
            ``'beam'``; air cells 0 too).
        group_names: names of the beam groups, ``('beam',)`` unless a file has more.
        magnet: ``(nc,)`` int16, index in ``magnet_names`` of a magnet cell's magnet, -1 elsewhere.
        magnet_names: the magnets' surface groups, ``()`` without magnets.
    """

    points: np.ndarray
    cells: np.ndarray
    region: np.ndarray
    outer_edges: np.ndarray
    beam_group: np.ndarray | None = None
    group_names: tuple = ("beam",)
    source: dict | None = None
    magnet: np.ndarray | None = None
    magnet_names: tuple = ()

    def __post_init__(self):
        self.points = np.ascontiguousarray(self.points, dtype=np.float64).reshape(-1, 2)
        self.cells = np.ascontiguousarray(self.cells, dtype=np.int64).reshape(-1, 3)
        self.region = np.ascontiguousarray(self.region, dtype=np.int8).reshape(-1)
        self.outer_edges = np.ascontiguousarray(self.outer_edges, dtype=np.int64).reshape(-1, 2)
        if self.beam_group is None:
            self.beam_group = np.zeros(len(self.cells), dtype=np.int8)
        self.beam_group = np.ascontiguousarray(self.beam_group, dtype=np.int8).reshape(-1)
        self.group_names = tuple(self.group_names)
        if self.magnet is None:
            self.magnet = np.full(len(self.cells), -1, dtype=np.int16)
        self.magnet = np.ascontiguousarray(self.magnet, dtype=np.int16).reshape(-1)
        self.magnet_names = tuple(self.magnet_names)

    @property
    def n_vertices(self) -> int:
        return int(self.points.shape[0])

    @property
    def n_cells(self) -> int:
        return int(self.cells.shape[0])

    def cell_areas(self) -> np.ndarray:
        """Signed cell areas (positive for counter-clockwise cells)."""
        return signed_areas(self.points, self.cells)

    def edge_lengths(self, cells: np.ndarray | None = None) -> np.ndarray:
        """``(nc, 3)`` lengths of the edges (v0v1, v1v2, v2v0) of ``cells`` (default: all)."""
        p = self.points[self.cells if cells is None else self.cells[cells]]
        return np.linalg.norm(p[:, [1, 2, 0]] - p, axis=2)

    @property
    def h_min(self) -> float:
        """Shortest edge length in metres."""
        return float(self.edge_lengths().min())

    @property
    def h_max(self) -> float:
        """Longest edge length in metres."""
        return float(self.edge_lengths().max())

    def summary(self) -> str:
        nb = int(np.count_nonzero(self.region == BEAM))
        nm = int(np.count_nonzero(self.region == MAGNET))
        return (f"{self.n_vertices} vertices, {self.n_cells} cells ({nb} beam, "
                f"{self.n_cells - nb - nm} air{f', {nm} magnet' if nm else ''}), {len(self.outer_edges)} outer edges, "
                f"h in [{self.h_min:.3g}, {self.h_max:.3g}] m")


def signed_areas(points: np.ndarray, cells: np.ndarray) -> np.ndarray:
    """Signed areas of the triangles ``cells`` (positive = counter-clockwise)."""
    p = points[cells]
    e1 = p[:, 1] - p[:, 0]
    e2 = p[:, 2] - p[:, 0]
    return 0.5 * (e1[:, 0] * e2[:, 1] - e1[:, 1] * e2[:, 0])


def _orient_ccw(points: np.ndarray, cells: np.ndarray) -> np.ndarray:
    cells = np.array(cells, dtype=np.int64, copy=True)
    flip = signed_areas(points, cells) < 0
    cells[flip, 1], cells[flip, 2] = cells[flip, 2].copy(), cells[flip, 1].copy()
    return cells


def boundary_vertices(mesh: Mesh) -> np.ndarray:
    """Sorted indices of the vertices on the outer box boundary (ends of ``outer_edges``)."""
    return np.unique(mesh.outer_edges)


def clamped_vertices(mesh: Mesh, tol: float = 1e-9) -> np.ndarray:
    """Sorted indices of all vertices (beam and air) with ``x <= tol`` (metres).

    These are the nodes held by the rigid support (model.md: ``u = 0`` at ``x <= 0``);
    ``tol`` absorbs round-off of vertices meant to lie on ``x = 0``.
    """
    return np.flatnonzero(mesh.points[:, 0] <= tol)


# --------------------------------------------------------------------------- validation

def _edge_keys(edges: np.ndarray, nv: int) -> np.ndarray:
    e = np.sort(edges, axis=1)
    return e[:, 0] * np.int64(nv) + e[:, 1]


def validate(mesh: Mesh, *, require_air: bool = True) -> None:
    """Check the mesh; raise ``ValueError`` with one line naming the first problem found.

    Checks: array shapes, finite coordinates, indices in range, region flags in {0, 1, 2}
    (2 exactly where ``magnet`` names a magnet),
    beam cells present (air cells too unless ``require_air=False``), no repeated vertex
    in a cell, no degenerate (area <= 1e-12 h²) or inverted (clockwise) cells, no unused
    vertices, no edge shared by more than two cells, outer edges present, every outer
    edge a boundary edge and every boundary edge an outer edge (a conforming mesh of
    the box with no holes).
    """
    P, C, R, E = mesh.points, mesh.cells, mesh.region, mesh.outer_edges
    if P.ndim != 2 or P.shape[1] != 2 or len(P) == 0:
        raise ValueError(f"mesh: points must be a non-empty (nv, 2) array, got shape {P.shape}")
    if C.ndim != 2 or C.shape[1] != 3 or len(C) == 0:
        raise ValueError(f"mesh: cells must be a non-empty (nc, 3) array, got shape {C.shape}")
    if R.shape != (len(C),):
        raise ValueError(f"mesh: region has shape {R.shape}, expected ({len(C)},)")
    bad = ~np.isfinite(P).all(axis=1)
    if bad.any():
        raise ValueError(f"mesh: {bad.sum()} vertices with NaN/inf coordinates (first: {np.flatnonzero(bad)[0]})")
    nv = len(P)
    if C.min() < 0 or C.max() >= nv:
        raise ValueError(f"mesh: cell vertex indices outside [0, {nv})")
    badr = ~np.isin(R, (BEAM, AIR, MAGNET))
    if badr.any():
        raise ValueError(f"mesh: region flags must be 0 (beam), 1 (air) or 2 (magnet); cell {np.flatnonzero(badr)[0]} "
                         f"has {R[badr][0]}")
    if mesh.magnet.shape != R.shape or np.any((R == MAGNET) != (mesh.magnet >= 0)) \
            or np.any(mesh.magnet >= len(mesh.magnet_names)):
        raise ValueError("mesh: the magnet index of the cells does not match their region flags 2 (magnet)")
    if not np.any(R == BEAM):
        raise ValueError("mesh: no beam cells (region 'beam' missing)")
    if require_air and not np.any(R == AIR):
        raise ValueError("mesh: no air cells (region 'air' missing)")
    rep = (C[:, 0] == C[:, 1]) | (C[:, 1] == C[:, 2]) | (C[:, 2] == C[:, 0])
    if rep.any():
        raise ValueError(f"mesh: {rep.sum()} cells with a repeated vertex (first: cell {np.flatnonzero(rep)[0]})")
    area = signed_areas(P, C)
    p = P[C]
    h2 = np.max(np.sum((p[:, [1, 2, 0]] - p) ** 2, axis=2), axis=1)
    degen = np.abs(area) <= 1e-12 * h2
    if degen.any():
        i = np.flatnonzero(degen)[0]
        raise ValueError(f"mesh: {degen.sum()} degenerate (zero-area) cells (first: cell {i}, area {area[i]:.3g} m²)")
    inv = area < 0
    if inv.any():
        i = np.flatnonzero(inv)[0]
        raise ValueError(f"mesh: {inv.sum()} inverted (clockwise) cells (first: cell {i}, area {area[i]:.3g} m²)")
    used = np.zeros(nv, bool)
    used[C.ravel()] = True
    if not used.all():
        raise ValueError(f"mesh: {(~used).sum()} unused vertices (first: {np.flatnonzero(~used)[0]})")
    if E.ndim != 2 or E.shape[1] != 2 or len(E) == 0:
        raise ValueError("mesh: no outer edges (curve group 'outer' missing or empty)")
    if E.min() < 0 or E.max() >= nv:
        raise ValueError(f"mesh: outer edge vertex indices outside [0, {nv})")
    keys, counts = np.unique(_edge_keys(C[:, [[0, 1], [1, 2], [2, 0]]].reshape(-1, 2), nv), return_counts=True)
    if counts.max() > 2:
        raise ValueError(f"mesh: {np.sum(counts > 2)} edges shared by more than two cells (non-manifold)")
    bkeys = keys[counts == 1]
    okeys = np.unique(_edge_keys(E, nv))
    if len(okeys) != len(E):
        raise ValueError(f"mesh: {len(E) - len(okeys)} duplicated outer edges")
    not_bdry = np.setdiff1d(okeys, bkeys)
    if len(not_bdry):
        k = not_bdry[0]
        raise ValueError(f"mesh: {len(not_bdry)} outer edges are not boundary edges of the cells "
                         f"(first: vertices {k // nv}-{k % nv})")
    not_outer = np.setdiff1d(bkeys, okeys)
    if len(not_outer):
        k = not_outer[0]
        raise ValueError(f"mesh: {len(not_outer)} boundary edges are not in 'outer' (hole or non-conforming "
                         f"mesh; first: vertices {k // nv}-{k % nv} at {P[k // nv]})")


# --------------------------------------------------------------------------- gmsh building

# Options set for every build: quiet, deterministic (one thread, fixed seed), sizes
# from the background field only.
_GMSH_OPTIONS = {
    "General.Terminal": 0,
    "General.Verbosity": 1,
    "General.NumThreads": 1,
    "Mesh.MaxNumThreads1D": 1,
    "Mesh.MaxNumThreads2D": 1,
    "Mesh.RandomSeed": 1,
    "Mesh.Algorithm": 6,  # Frontal-Delaunay
    "Mesh.MeshSizeExtendFromBoundary": 0,
    "Mesh.MeshSizeFromPoints": 0,
    "Mesh.MeshSizeFromCurvature": 0,
    "Mesh.ElementOrder": 1,
    "Mesh.RecombineAll": 0,
}


@contextlib.contextmanager
def _gmsh_model(name: str):
    """A fresh gmsh model; initialise/finalise gmsh unless a caller already runs it.

    If gmsh is already initialised (by the caller), a separate model is added and
    removed afterwards, and the options changed here are restored.
    """
    import gmsh

    own = not gmsh.isInitialized()
    if own:
        gmsh.initialize(readConfigFiles=False, interruptible=False)
        saved = {}
    else:
        saved = {k: gmsh.option.getNumber(k) for k in _GMSH_OPTIONS}
        previous = gmsh.model.getCurrent()
    try:
        for k, v in _GMSH_OPTIONS.items():
            gmsh.option.setNumber(k, v)
        gmsh.model.add(name)
        yield gmsh
    finally:
        if own:
            gmsh.finalize()
        else:
            gmsh.model.setCurrent(name)
            gmsh.model.remove()
            with contextlib.suppress(Exception):
                gmsh.model.setCurrent(previous)
            for k, v in saved.items():
                gmsh.option.setNumber(k, v)


def _extract(gmsh, magnet_names=()) -> Mesh:
    """Read the current gmsh model's mesh into a Mesh via its physical groups (surface groups
    ``magnet_names`` as magnets)."""
    groups = {gmsh.model.getPhysicalName(d, t): (d, t) for d, t in gmsh.model.getPhysicalGroups()}
    cells, region, edges, magnet = [], [], [], []
    named = [(n, f, -1) for n, f in REGION_NAMES.items()] + [(n, MAGNET, k) for k, n in enumerate(magnet_names)]
    for name, flag, k in named:
        d, t = groups[name]
        for ent in gmsh.model.getEntitiesForPhysicalGroup(d, t):
            types, _, nodes = gmsh.model.mesh.getElements(2, ent)
            for ty, nd in zip(types, nodes):
                assert ty == 2, f"gmsh produced element type {ty} in '{name}'"
                cells.append(np.asarray(nd, np.int64).reshape(-1, 3))
                region.append(np.full(len(cells[-1]), flag, np.int8))
                magnet.append(np.full(len(cells[-1]), k, np.int16))
    d, t = groups[OUTER]
    for ent in gmsh.model.getEntitiesForPhysicalGroup(d, t):
        types, _, nodes = gmsh.model.mesh.getElements(1, ent)
        for ty, nd in zip(types, nodes):
            assert ty == 1
            edges.append(np.asarray(nd, np.int64).reshape(-1, 2))
    tags, coords, _ = gmsh.model.mesh.getNodes()
    tags = np.asarray(tags, np.int64)
    coords = np.asarray(coords, np.float64).reshape(-1, 3)[:, :2]
    return _compact(tags, coords, np.concatenate(cells), np.concatenate(region), np.concatenate(edges),
                    magnet=np.concatenate(magnet), magnet_names=magnet_names)


def _compact(tags, coords, cells, region, edges, beam_group=None, group_names=("beam",), magnet=None,
             magnet_names=()) -> Mesh:
    """Renumber node tags to 0..n-1 (ascending tag order), dropping unused nodes."""
    order = np.argsort(tags, kind="stable")
    tags, coords = tags[order], coords[order]
    used = np.unique(cells)
    pos = np.searchsorted(tags, used)
    if np.any(pos >= len(tags)) or np.any(tags[np.minimum(pos, len(tags) - 1)] != used):
        raise ValueError("mesh: cells refer to node tags that are not defined")
    pts = coords[pos]
    c = np.searchsorted(used, cells)
    e = np.searchsorted(used, edges)
    if len(edges) and (np.any(e >= len(used)) or np.any(used[np.minimum(e, len(used) - 1)] != edges)):
        raise ValueError("mesh: 'outer' edges refer to nodes that no triangle uses")
    return Mesh(pts, _orient_ccw(pts, c), region, e, beam_group, group_names, magnet=magnet,
                magnet_names=magnet_names)


def _check_positive(**kw):
    for k, v in kw.items():
        if not (isinstance(v, (int, float, np.floating, np.integer)) and math.isfinite(v) and v > 0):
            raise ValueError(f"{k} must be a positive finite number (metres), got {v!r}")


def cantilever_mesh(L: float = 0.06, a: float = 0.005, d_left: float = 0.06, d_right: float = 0.06,
                    d_z: float = 0.09, h_beam: float = 0.5e-3, h_far: float | None = None,
                    grading: float = 0.25, structured_beam: bool = True,
                    outer_radius: float | None = None, x_lines=(), z_lines=(), magnets=()) -> Mesh:
    """Conforming triangle mesh of the beam ``[0, L] x [-a/2, a/2]`` in the air box.

    The box is ``[-d_left, L + d_right] x [-d_z, d_z]``; the holder ``x <= 0`` is air
    (no group of its own) and the clamped face ``x = 0`` of the beam is a mesh line.
    Built with gmsh's built-in kernel: the beam and the air share the beam's boundary
    curves, so the mesh is conforming. Geometry points at ``(0, 0)`` and ``(L, 0)`` make
    the tip mid point an exact vertex.

    Beam (``structured_beam=True``, default): transfinite grid of ``nx = round(L/h_beam)``
    by ``nz`` cells, ``nz`` the smallest EVEN integer ``>= a/h_beam`` (at least 2, so the
    cells are never coarser than ``h_beam`` across the thickness and the mid line ``z = 0``
    is a grid line), each quad split into two triangles with gmsh's ``"AlternateLeft"``
    arrangement (the diagonal direction alternates from quad to quad: no global bias).
    With ``structured_beam=False`` the beam is two unstructured (Frontal-Delaunay)
    halves sharing the mid line ``z = 0``; its boundary keeps the same node spacing.
    Either way the top face ``z = a/2`` carries ``nx + 1`` vertices.

    ``x_lines`` / ``z_lines`` (m): interior lines x = const in (0, L), z = const in (-a/2, a/2)
    that must be mesh lines (boundaries of remanence segments and material regions). With
    any, the structured beam is a lattice of transfinite patches between the lines (and
    z = 0), each with ``round(width/h_beam)`` (at least 1) by ``ceil(height/h_beam)`` cells.

    Air: Frontal-Delaunay with a background field ``Threshold(Distance(beam boundary))``:
    size ``h_beam`` at the beam growing linearly with slope ``grading`` (size increase
    per unit distance) up to ``h_far`` (default ``d_z / 6``).

    Magnets (``magnets``: rectangles ``(x0, z0, x1, z1)`` in m, in the air, apart from the beam and
    from each other) are holes of the air meshed as surface groups ``magnet_0``, ...; the size
    field measures the distance from their boundaries too (``h_beam`` there, the same grading).

    Deterministic (one thread, fixed seed): equal inputs give identical arrays.

    Args:
        L, a: beam length and thickness (m).
        d_left, d_right, d_z: box margins left of ``x = 0``, right of ``x = L``, and the
            box half height (m); ``d_z > a/2``.
        h_beam: element size in the beam (m).
        h_far: element size far from the beam (m), ``>= h_beam``.
        grading: size growth per unit distance from the beam (dimensionless, > 0).
        structured_beam: transfinite (default) or unstructured beam.
        outer_radius: instead of the box, the air is the disc of this radius (m) centred at
            ``(L/2, 0)`` (the Kelvin far field, :mod:`maepetsc.fem.kelvin`); the d_* are unused
            (may be None) and ``h_far`` defaults to ``outer_radius / 6``.

    Returns:
        The Mesh (physical groups 'beam', 'air', 'outer' = the four box sides or the circle).
    """
    _check_positive(L=L, a=a, h_beam=h_beam, grading=grading)
    if outer_radius is None:
        _check_positive(d_left=d_left, d_right=d_right, d_z=d_z)
    else:
        _check_positive(outer_radius=outer_radius)
        if outer_radius <= math.hypot(L / 2, a / 2):
            raise ValueError(f"outer_radius = {outer_radius!r} m does not contain the beam "
                             f"(needs > {math.hypot(L / 2, a / 2):.6g} m)")
        d_z = outer_radius
    if h_far is None:
        h_far = max(d_z / 6.0, h_beam)
    _check_positive(h_far=h_far)
    if d_z <= a / 2:
        raise ValueError(f"d_z must exceed a/2 = {a / 2!r}, got {d_z!r}")
    if h_far < h_beam:
        raise ValueError(f"h_far must be >= h_beam = {h_beam!r}, got {h_far!r}")
    nx = max(1, int(round(L / h_beam)))
    nz = max(2, 2 * math.ceil(round(a / h_beam, 9) / 2))
    if nx > 20000 or nz > 2000:
        raise ValueError(f"h_beam = {h_beam!r} is too small for this beam ({nx} x {nz} cells)")
    if len(x_lines) or len(z_lines):
        if not structured_beam:
            raise ValueError("interior mesh lines need the structured beam")
        return _patched_cantilever_mesh(L, a, d_left, d_right, d_z, h_beam, h_far, grading, x_lines, z_lines,
                                        outer_radius, magnets)

    with _gmsh_model("cantilever") as gmsh:
        geo = gmsh.model.geo
        box = _outer_curves(geo, L, d_left, d_right, d_z, outer_radius)
        p1, p2, p3 = geo.addPoint(0, -a / 2, 0), geo.addPoint(L, -a / 2, 0), geo.addPoint(L, 0, 0)
        p4, p5, p6 = geo.addPoint(L, a / 2, 0), geo.addPoint(0, a / 2, 0), geo.addPoint(0, 0, 0)
        bot, r1, r2 = geo.addLine(p1, p2), geo.addLine(p2, p3), geo.addLine(p3, p4)
        top, l2, l1 = geo.addLine(p4, p5), geo.addLine(p5, p6), geo.addLine(p6, p1)
        ring = [bot, r1, r2, top, l2, l1]
        beam_loop = geo.addCurveLoop(ring)
        mags = _magnet_rectangles(geo, magnets)
        air = geo.addPlaneSurface([geo.addCurveLoop(box), beam_loop] + mags[0])
        if structured_beam:
            beam = [geo.addPlaneSurface([beam_loop])]
        else:
            mid = geo.addLine(p6, p3)
            beam = [geo.addPlaneSurface([geo.addCurveLoop([bot, r1, -mid, l1])]),
                    geo.addPlaneSurface([geo.addCurveLoop([mid, r2, top, l2])])]
        geo.synchronize()
        for c in (bot, top) + (() if structured_beam else (mid,)):
            gmsh.model.mesh.setTransfiniteCurve(c, nx + 1)
        for c in (r1, r2, l1, l2):
            gmsh.model.mesh.setTransfiniteCurve(c, nz // 2 + 1)
        if structured_beam:
            gmsh.model.mesh.setTransfiniteSurface(beam[0], "AlternateLeft", [p1, p2, p4, p5])
        mesh = _generate(gmsh, beam, air, box, ring, nx, h_beam, h_far, grading, mags)
    xg = np.linspace(0.0, L, nx + 1)
    zg = np.linspace(-a / 2, a / 2, nz + 1)
    _snap_beam_grid(mesh, xg, 0.5 * (zg - zg[::-1]), h_beam, structured_beam)
    return mesh


def _magnet_rectangles(geo, rects) -> tuple:
    """(curve loops, surfaces, curves) of rectangular magnets ``(x0, z0, x1, z1)`` (m), gmsh geo."""
    loops, surfs, curves = [], [], []
    for x0, z0, x1, z1 in rects:
        p = [geo.addPoint(x0, z0, 0), geo.addPoint(x1, z0, 0), geo.addPoint(x1, z1, 0), geo.addPoint(x0, z1, 0)]
        c = [geo.addLine(p[i], p[(i + 1) % 4]) for i in range(4)]
        loops.append(geo.addCurveLoop(c))
        surfs.append(geo.addPlaneSurface([loops[-1]]))
        curves += c
    return loops, surfs, curves


def _outer_curves(geo, L, d_left, d_right, d_z, outer_radius) -> list:
    """The air's outer boundary: the box's four sides, or the circle of ``outer_radius`` about (L/2, 0)."""
    if outer_radius is not None:
        return _circle(geo, L / 2, 0.0, outer_radius)
    x0, x1, z0, z1 = -d_left, L + d_right, -d_z, d_z
    b = [geo.addPoint(x0, z0, 0), geo.addPoint(x1, z0, 0), geo.addPoint(x1, z1, 0), geo.addPoint(x0, z1, 0)]
    return [geo.addLine(b[i], b[(i + 1) % 4]) for i in range(4)]


def _generate(gmsh, beam, air, box, ring, nx, h_beam, h_far, grading, mags=((), (), ())) -> Mesh:
    """Physical groups, the air's size field (h_beam at the beam's boundary ``ring`` and the
    magnets' ``mags`` of :func:`_magnet_rectangles`, growing with ``grading`` up to h_far), the
    2D mesh of the synchronised model, extracted."""
    gmsh.model.addPhysicalGroup(2, beam, name="beam")
    gmsh.model.addPhysicalGroup(2, [air], name="air")
    gmsh.model.addPhysicalGroup(1, box, name=OUTER)
    names = [group_name(k) for k in range(len(mags[1]))]
    for name, surf in zip(names, mags[1]):
        gmsh.model.addPhysicalGroup(2, [surf], name=name)
    fld = gmsh.model.mesh.field
    dist = fld.add("Distance")
    fld.setNumbers(dist, "CurvesList", [abs(c) for c in ring] + list(mags[2]))
    fld.setNumber(dist, "Sampling", max(20, nx + 1))
    thr = fld.add("Threshold")
    fld.setNumber(thr, "InField", dist)
    fld.setNumber(thr, "SizeMin", h_beam)
    fld.setNumber(thr, "SizeMax", h_far)
    fld.setNumber(thr, "DistMin", 0.0)
    fld.setNumber(thr, "DistMax", max((h_far - h_beam) / grading, 1e-300))
    fld.setAsBackgroundMesh(thr)
    gmsh.option.setNumber("Mesh.MeshSizeMax", h_far)
    gmsh.model.mesh.generate(2)
    return _extract(gmsh, names)


def _breaks(lo, hi, lines, h, n_of):
    """Grid of [lo, hi] with the interior ``lines``: (break points, cells per interval, grid)."""
    tol = 1e-9 * (hi - lo)
    b = [lo] + sorted(float(v) for v in lines if lo + tol < v < hi - tol) + [hi]
    b = [v for k, v in enumerate(b) if k == 0 or v - b[k - 1] > tol]
    b[-1] = hi
    n = [n_of(b[k + 1] - b[k]) for k in range(len(b) - 1)]
    grid = np.concatenate([np.linspace(b[k], b[k + 1], n[k] + 1)[(1 if k else 0):] for k in range(len(n))])
    return b, n, grid


def _patched_cantilever_mesh(L, a, d_left, d_right, d_z, h_beam, h_far, grading, x_lines, z_lines,
                             outer_radius=None, magnets=()) -> Mesh:
    """:func:`cantilever_mesh` with interior lines: the beam a lattice of transfinite patches."""
    xb, nxs, xg = _breaks(0.0, L, x_lines, h_beam, lambda w: max(1, int(round(w / h_beam))))
    zb, nzs, zg = _breaks(-a / 2, a / 2, list(z_lines) + [0.0], h_beam,
                          lambda w: max(1, math.ceil(round(w / h_beam, 9))))
    ni, nj = len(nxs), len(nzs)
    with _gmsh_model("cantilever") as gmsh:
        geo = gmsh.model.geo
        box = _outer_curves(geo, L, d_left, d_right, d_z, outer_radius)
        P = [[geo.addPoint(xb[i], zb[j], 0) for j in range(nj + 1)] for i in range(ni + 1)]
        Hl = [[geo.addLine(P[i][j], P[i + 1][j]) for j in range(nj + 1)] for i in range(ni)]
        Vl = [[geo.addLine(P[i][j], P[i][j + 1]) for j in range(nj)] for i in range(ni + 1)]
        ring = ([Hl[i][0] for i in range(ni)] + [Vl[ni][j] for j in range(nj)]
                + [-Hl[i][nj] for i in reversed(range(ni))] + [-Vl[0][j] for j in reversed(range(nj))])
        mags = _magnet_rectangles(geo, magnets)
        air = geo.addPlaneSurface([geo.addCurveLoop(box), geo.addCurveLoop(ring)] + mags[0])
        beam = [[geo.addPlaneSurface([geo.addCurveLoop([Hl[i][j], Vl[i + 1][j], -Hl[i][j + 1], -Vl[i][j]])])
                 for j in range(nj)] for i in range(ni)]
        geo.synchronize()
        for i in range(ni):
            for j in range(nj + 1):
                gmsh.model.mesh.setTransfiniteCurve(Hl[i][j], nxs[i] + 1)
        for i in range(ni + 1):
            for j in range(nj):
                gmsh.model.mesh.setTransfiniteCurve(Vl[i][j], nzs[j] + 1)
        for i in range(ni):
            for j in range(nj):
                gmsh.model.mesh.setTransfiniteSurface(beam[i][j], "AlternateLeft",
                                                      [P[i][j], P[i + 1][j], P[i + 1][j + 1], P[i][j + 1]])
        mesh = _generate(gmsh, [s for col in beam for s in col], air, box, ring, sum(nxs), h_beam, h_far, grading,
                         mags)
    _snap_beam_grid(mesh, xg, zg, h_beam, True)
    return mesh


def _nearest(grid, v):
    k = np.clip(np.searchsorted(grid, v), 1, len(grid) - 1)
    return np.where(np.abs(v - grid[k - 1]) <= np.abs(grid[k] - v), k - 1, k)


def _snap_beam_grid(mesh: Mesh, xg, zg, h, structured):
    """Put beam vertices that gmsh placed on the grid ``xg`` x ``zg`` (sorted; the default grid
    is uniform, exactly antisymmetric in z, ``z = 0`` and ``±a/2`` exact) exactly there: gmsh's
    transfinite interpolation is off by ~1e-14 m. In the unstructured beam only the boundary and
    mid line vertices are grid points."""
    v = np.unique(mesh.cells[mesh.region == BEAM])
    x, z = mesh.points[v, 0], mesh.points[v, 1]
    i = _nearest(xg, x)
    j = _nearest(zg, z)
    tol = 1e-6 * h
    on = (np.abs(x - xg[i]) < tol) & (np.abs(z - zg[j]) < tol)
    if structured and not on.all():
        raise RuntimeError("gmsh did not produce the transfinite beam grid")
    mesh.points[v[on], 0] = xg[i[on]]
    mesh.points[v[on], 1] = zg[j[on]]
    mesh.cells = _orient_ccw(mesh.points, mesh.cells)


def _circle(geo, xc: float, zc: float, R: float) -> list:
    """Four counter-clockwise arcs of the circle of radius R about (xc, zc) (gmsh geo)."""
    c = geo.addPoint(xc, zc, 0)
    q = [geo.addPoint(xc + R, zc, 0), geo.addPoint(xc, zc + R, 0), geo.addPoint(xc - R, zc, 0),
         geo.addPoint(xc, zc - R, 0)]
    return [geo.addCircleArc(q[i], c, q[(i + 1) % 4]) for i in range(4)]


def disc_mesh(R: float = 0.01, half_box: float = 0.05, h_disc: float | None = None,
              h_far: float | None = None, grading: float = 0.25, outer_radius: float | None = None) -> Mesh:
    """Disc of radius ``R`` (region 'beam') centred at the origin in the air square
    ``[-half_box, half_box]²`` (region 'air'; its sides are 'outer'); for magnetostatics
    tests (e.g. the uniform field inside a permeable cylinder).

    Size ``h_disc`` (default ``R/8``) everywhere in the disc, growing outside it linearly
    with the distance ``r - R`` (slope ``grading``) up to ``h_far`` (default
    ``half_box/5``). The circle is a polygon with vertices exactly on it (to round-off).
    With ``outer_radius`` the air is the annulus R < r < outer_radius instead of the square
    (its circle is 'outer'; ``half_box`` is unused).
    """
    if outer_radius is not None:
        half_box = outer_radius
    h_disc = R / 8 if h_disc is None else h_disc
    h_far = half_box / 5 if h_far is None else h_far
    _check_positive(R=R, half_box=half_box, h_disc=h_disc, h_far=h_far, grading=grading)
    if half_box <= R:
        raise ValueError(f"half_box must exceed R = {R!r}, got {half_box!r}")
    if h_far < h_disc:
        raise ValueError(f"h_far must be >= h_disc = {h_disc!r}, got {h_far!r}")
    if R / h_disc > 5000:
        raise ValueError(f"h_disc = {h_disc!r} is too small for R = {R!r}")
    with _gmsh_model("disc") as gmsh:
        geo = gmsh.model.geo
        s = half_box
        if outer_radius is None:
            b = [geo.addPoint(-s, -s, 0), geo.addPoint(s, -s, 0), geo.addPoint(s, s, 0), geo.addPoint(-s, s, 0)]
            box = [geo.addLine(b[i], b[(i + 1) % 4]) for i in range(4)]
        else:
            box = _circle(geo, 0.0, 0.0, outer_radius)
        loop = geo.addCurveLoop(_circle(geo, 0.0, 0.0, R))
        disc = geo.addPlaneSurface([loop])
        air = geo.addPlaneSurface([geo.addCurveLoop(box), loop])
        geo.synchronize()
        gmsh.model.addPhysicalGroup(2, [disc], name="beam")
        gmsh.model.addPhysicalGroup(2, [air], name="air")
        gmsh.model.addPhysicalGroup(1, box, name=OUTER)
        fld = gmsh.model.mesh.field
        f = fld.add("MathEval")
        fld.setString(f, "F", f"Min({h_far!r}, {h_disc!r} + {grading!r} * Max(0, Sqrt(x*x + y*y) - {R!r}))")
        fld.setAsBackgroundMesh(f)
        gmsh.option.setNumber("Mesh.MeshSizeMax", h_far)
        gmsh.model.mesh.generate(2)
        return _extract(gmsh)


# --------------------------------------------------------------------------- file I/O

def read_gmsh(path: str, need: str):
    """The meshio mesh of the gmsh file ``path`` (meshio's messages silenced) and its physical
    groups ``{name: (tag, dimension)}``; FileNotFoundError, or ValueError for an unreadable file
    or one without the groups 'beam', 'air', 'outer' (``need`` says of which dimensions)."""
    import meshio

    if not os.path.isfile(path):
        raise FileNotFoundError(f"mesh file not found: {path}")
    try:
        with warnings.catch_warnings(), open(os.devnull, "w") as devnull, \
                contextlib.redirect_stdout(devnull), contextlib.redirect_stderr(devnull):
            warnings.simplefilter("ignore")
            m = meshio.gmsh.read(path)
    except Exception as exc:  # meshio raises many types on bad input
        msg = str(exc).strip().splitlines()[0] if str(exc).strip() else ""
        raise ValueError(f"cannot read gmsh mesh file {path} (corrupt or truncated?): "
                         f"{type(exc).__name__}: {msg}") from None
    fd = {name: (int(v[0]), int(v[1])) for name, v in (m.field_data or {}).items()}
    missing = [n for n in ("beam", "air", OUTER) if n not in fd]
    if missing:
        raise ValueError(f"{path}: missing physical group(s) {missing} (found {sorted(fd)}); need {need}")
    return m, fd


def read_mesh(path: str | os.PathLike, check: bool = True, magnet_groups=()) -> Mesh:
    """Read a gmsh ``.msh`` file (format 2.2 or 4.x, ASCII or binary) via meshio.

    Needs physical groups named 'beam' and 'air' (surfaces) and 'outer' (curves); tag
    numbers do not matter. Triangles are reoriented counter-clockwise; nodes no triangle
    uses are dropped (the others keep their order); point elements and line elements
    outside 'outer' are ignored. Only linear triangles are accepted in 'beam'/'air'.
    With ``check`` (default) the result is passed through :func:`validate`. The surface groups
    ``magnet_groups`` (names) are read as magnets (region ``MAGNET``, ``Mesh.magnet`` their index).

    Raises:
        FileNotFoundError: no file at ``path``.
        ValueError: unreadable/truncated file, missing group, unsupported cells.
    """
    path = os.fspath(path)
    m, fd = read_gmsh(path, "surfaces 'beam', 'air' and curves 'outer'")
    groups = ["beam"] + sorted((n for n in fd if n.startswith("beam_") and fd[n][1] == 2),
                               key=lambda n: (len(n), n))
    absent = [g for g in magnet_groups if g not in fd]
    if absent:
        raise ValueError(f"{path}: no physical group {absent[0]!r} for [[magnet]] group = {absent[0]!r} "
                         f"(the file has {', '.join(sorted(fd))})")
    for n, dim in [(g, 2) for g in groups + list(magnet_groups)] + [("air", 2), (OUTER, 1)]:
        if fd[n][1] != dim:
            raise ValueError(f"{path}: physical group '{n}' has dimension {fd[n][1]}, expected {dim}")
    phys = m.cell_data.get("gmsh:physical")
    if phys is None:
        raise ValueError(f"{path}: no physical tags on the elements")
    tag_region = {fd["air"][0]: AIR} | {fd[g][0]: BEAM for g in groups} | {fd[g][0]: MAGNET for g in magnet_groups}
    tag_group = {fd[g][0]: k for k, g in enumerate(groups)}
    tag_magnet = {fd[g][0]: k for k, g in enumerate(magnet_groups)}
    blocks = [(b.type, getattr(b, "dim", None), b.data, np.asarray(t))
              for b, t in zip(m.cells, phys)]
    cells, region, edges, group, magnet = [], [], [], [], []
    for typ, dim, data, tags in blocks:  # surfaces first: their errors matter most
        if dim != 2:
            continue
        sel = np.isin(tags, list(tag_region))
        if not sel.any():
            continue
        if typ != "triangle":
            what = "2nd-order" if typ in ("triangle6", "triangle7", "quad8", "quad9") else "non-triangle"
            raise ValueError(f"{path}: {what} cells '{typ}' in 'beam'/'air'; "
                             "only linear triangles (gmsh type 2) are supported")
        cells.append(data[sel])
        region.append(np.array([tag_region[t] for t in tags[sel]], np.int8))
        group.append(np.array([tag_group.get(t, 0) for t in tags[sel]], np.int8))
        magnet.append(np.array([tag_magnet.get(t, -1) for t in tags[sel]], np.int16))
    for typ, dim, data, tags in blocks:
        sel = tags == fd[OUTER][0]
        if dim != 1 or not sel.any():
            continue
        if typ != "line":
            raise ValueError(f"{path}: 2nd-order line cells '{typ}' in 'outer'; only linear elements are supported")
        edges.append(data[sel])
    if not cells:
        raise ValueError(f"{path}: no triangles in the groups 'beam'/'air'")
    if not edges:
        raise ValueError(f"{path}: no line elements in the group 'outer'")
    pts = np.asarray(m.points, np.float64)
    if pts.shape[1] > 2 and np.any(pts[:, 2] != 0):
        raise ValueError(f"{path}: nodes with non-zero third coordinate; expected a plane (x, z) mesh")
    mesh = _compact(np.arange(len(pts), dtype=np.int64), pts[:, :2], np.concatenate(cells),
                    np.concatenate(region), np.concatenate(edges), np.concatenate(group), groups,
                    np.concatenate(magnet), tuple(magnet_groups))
    if check:
        try:
            validate(mesh)
        except ValueError as exc:
            raise ValueError(f"{path}: {exc}") from None
    return mesh


def write_mesh(mesh: Mesh, path: str | os.PathLike) -> None:
    """Write ``mesh`` as a gmsh 2.2 ASCII ``.msh`` file with physical groups 'outer'
    (curves, tag 1), 'beam' (tag 2) and 'air' (tag 3), further beam groups (tags 4, ...), then
    the magnets' groups.

    Coordinates are written as Python's shortest round-trip ``repr``, so ``read_mesh``
    returns identical arrays; gmsh opens the file as a discrete model.
    """
    P, C, R, E = mesh.points, mesh.cells, mesh.region, mesh.outer_edges
    nv, nc, ne = len(P), len(C), len(E)
    extra = [f'2 {_TAG_AIR + k} "{g}"' for k, g in enumerate(mesh.group_names[1:], start=1)]
    mag0 = _TAG_AIR + len(mesh.group_names)          # tag of magnet 0
    extra += [f'2 {mag0 + k} "{g}"' for k, g in enumerate(mesh.magnet_names)]
    lines = ["$MeshFormat", "2.2 0 8", "$EndMeshFormat",
             "$PhysicalNames", str(3 + len(extra)),
             f'1 {_TAG_OUTER} "outer"', f'2 {_TAG_BEAM} "beam"', f'2 {_TAG_AIR} "air"', *extra,
             "$EndPhysicalNames", "$Nodes", str(nv)]
    idx = np.arange(1, nv + 1)
    lines += [f"{i} {x!r} {z!r} 0" for i, x, z in zip(idx.tolist(), P[:, 0].tolist(), P[:, 1].tolist())]
    lines += ["$EndNodes", "$Elements", str(ne + nc)]
    # element: id type ntags phys elementary nodes...  (elementary = physical here)
    for k, (i, j) in enumerate((E + 1).tolist(), start=1):
        lines.append(f"{k} 1 2 {_TAG_OUTER} {_TAG_OUTER} {i} {j}")
    g = mesh.beam_group.astype(np.int64)
    tag = np.where(R == BEAM, np.where(g > 0, _TAG_AIR + g, _TAG_BEAM), _TAG_AIR)
    tag = np.where(R == MAGNET, mag0 + mesh.magnet.astype(np.int64), tag).tolist()
    for k, ((i, j, l), t) in enumerate(zip((C + 1).tolist(), tag), start=ne + 1):
        lines.append(f"{k} 2 2 {t} {t} {i} {j} {l}")
    lines += ["$EndElements", ""]
    with open(os.fspath(path), "w") as f:
        f.write("\n".join(lines))
