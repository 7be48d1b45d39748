"""Triangle meshes of the (x, z) plane built with gmsh (built-in kernel): the cantilever in its
air box (or in the disc of the Kelvin far field) and a disc in air.

The meshes (:class:`maepetsc.fem.mesh.Mesh`, dim 2) are conforming and counter-clockwise, in
metres, with the physical groups: surfaces ``'beam'`` and ``'air'`` (and ``magnet_0``, ... for
rectangular magnets), curves ``'outer'`` (the box's sides or the circle).

Example:
    >>> m = cantilever_mesh(h_beam=1e-3)
    >>> m.dim, m.cells.shape[1]
    (2, 3)
"""
from __future__ import annotations

import math

import numpy as np

from maepetsc.fem.gmshmodel import check_positive, gmsh_model
from maepetsc.fem.mesh import BEAM, MAGNET, OUTER, REGION_NAMES, Mesh, compact, orient
from maepetsc.model.magnets import group_name

_UNUSED = "'outer' edges refer to nodes that no triangle uses"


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
    return compact(tags, coords, np.concatenate(cells), np.concatenate(region), {OUTER: np.concatenate(edges)},
                   _UNUSED, magnet=np.concatenate(magnet), magnet_names=magnet_names)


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
    check_positive(L=L, a=a, h_beam=h_beam, grading=grading)
    if outer_radius is None:
        check_positive(d_left=d_left, d_right=d_right, d_z=d_z)
    else:
        check_positive(outer_radius=outer_radius)
        if outer_radius <= math.hypot(L / 2, a / 2):
            raise ValueError(f"outer_radius = {outer_radius!r} m does not contain the beam "
                             f"(needs > {math.hypot(L / 2, a / 2):.6g} m)")
        d_z = outer_radius
    if h_far is None:
        h_far = max(d_z / 6.0, h_beam)
    check_positive(h_far=h_far)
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

    with gmsh_model("cantilever") as gmsh:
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
    with gmsh_model("cantilever") as gmsh:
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
    mesh.cells = orient(mesh.points, mesh.cells)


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
    check_positive(R=R, half_box=half_box, h_disc=h_disc, h_far=h_far, grading=grading)
    if half_box <= R:
        raise ValueError(f"half_box must exceed R = {R!r}, got {half_box!r}")
    if h_far < h_disc:
        raise ValueError(f"h_far must be >= h_disc = {h_disc!r}, got {h_far!r}")
    if R / h_disc > 5000:
        raise ValueError(f"h_disc = {h_disc!r} is too small for R = {R!r}")
    with gmsh_model("disc") as gmsh:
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
