"""Tetrahedral meshes of the 3D cantilever (and of a ball in air) built with gmsh's OpenCASCADE
kernel.

The meshes (:class:`maepetsc.fem.mesh.Mesh`, dim 3) are conforming and positively oriented, in
metres, columns ``(x, y, z)``, each cell beam (0), air (1) or magnet (2, the boxes of
:func:`cantilever_mesh3d`'s ``magnets``, volume groups ``magnet_0``, ...), with the facet groups
``'clamp'`` (the beam's face x = 0; an interior face: as in 2D, the holder x <= 0 is air, held at
u = 0), ``'symmetry'`` (the plane y = 0 of a half model; empty with ``symmetry = 'none'``) and
``'outer'`` (the rest of the air box's boundary).

The beam is ``[0, L] x [-b/2, b/2] x [-a/2, a/2]`` (length L, width b along y, thickness a along
z, as the 2D beam ``[0, L] x [-a/2, a/2]`` in (x, z)) with its four edges along x rounded to
``corner_radius``; the box is the 2D box extended to y:
``[-d_left, L + d_right] x [-d_y, d_y] x [-d_z, d_z]`` (``y >= 0`` in a half model).

Example:
    >>> m = cantilever_mesh3d(h_beam=2.5e-3, h_far=0.1)
    >>> m.dim, m.points[m.cells[m.region == BEAM]].shape[1:]
    (3, (4, 3))
"""
from __future__ import annotations

import math

import numpy as np

from maepetsc.fem.gmshmodel import check_positive, gmsh_model
from maepetsc.fem.mesh import AIR, BEAM, CLAMP, MAGNET, OUTER, SYMMETRY, SYMMETRY_CHOICES, Mesh, orient
from maepetsc.model.magnets import group_name

_GMSH_3D_OPTIONS = {"Mesh.Algorithm3D": 1, "Mesh.MaxNumThreads3D": 1, "Mesh.Optimize": 1, "Mesh.OptimizeNetgen": 1,
                    "Mesh.HighOrderOptimize": 0, "Mesh.SecondOrderLinear": 0}


def _bbox_on(gmsh, dim, tag, axis, value, tol):
    b = gmsh.model.getBoundingBox(dim, tag)
    return abs(b[axis] - value) < tol and abs(b[axis + 3] - value) < tol


def _extract3d(gmsh, body_vols, air_vols, groups: dict, order: int, symmetry: str, geometry: dict,
               magnet_vols=()) -> Mesh:
    """The current gmsh model's tetrahedra and the facets of ``groups`` (name -> surface tags);
    ``magnet_vols``: the volume tag of each magnet."""
    tags, coords, _ = gmsh.model.mesh.getNodes()
    tags = np.asarray(tags, np.int64)
    X = np.zeros((int(tags.max()) + 1, 3))
    X[tags] = np.asarray(coords).reshape(-1, 3)
    etype = 4 if order == 1 else 11
    ftype = 2 if order == 1 else 9
    cells, region, magnet = [], [], []
    parts = [(BEAM, body_vols, -1), (AIR, air_vols, -1)] + [(MAGNET, [v], k) for k, v in enumerate(magnet_vols)]
    for flag, vols, k in parts:
        for v in vols:
            types, _, nodes = gmsh.model.mesh.getElements(3, v)
            for ty, nd in zip(types, nodes):
                if ty != etype:
                    raise RuntimeError(f"gmsh produced element type {ty} in a volume (expected {etype})")
                cells.append(np.asarray(nd, np.int64).reshape(-1, 4 if order == 1 else 10))
                region.append(np.full(len(cells[-1]), flag, np.int8))
                magnet.append(np.full(len(cells[-1]), k, np.int16))
    cells, region, magnet = np.concatenate(cells), np.concatenate(region), np.concatenate(magnet)
    facets = {}
    for name, surfs in groups.items():
        tri = [np.zeros((0, 3), np.int64)]
        for s in surfs:
            types, _, nodes = gmsh.model.mesh.getElements(2, s)
            for ty, nd in zip(types, nodes):
                if ty != ftype:
                    raise RuntimeError(f"gmsh produced element type {ty} on a surface (expected {ftype})")
                tri.append(np.asarray(nd, np.int64).reshape(-1, 3 if order == 1 else 6)[:, :3])
        facets[name] = np.concatenate(tri)
    # renumber: vertices first (ascending tag), then edge nodes
    vt = np.unique(cells[:, :4])
    et = np.setdiff1d(np.unique(cells[:, 4:]), vt) if order == 2 else np.zeros(0, np.int64)
    new = np.full(len(X), -1, np.int64)
    new[vt] = np.arange(len(vt))
    new[et] = len(vt) + np.arange(len(et))
    pts = X[np.concatenate([vt, et])]
    c = orient(pts, new[cells])
    facets = {k: new[v] for k, v in facets.items()}
    if any((f < 0).any() for f in facets.values()):
        raise RuntimeError("gmsh: boundary facets on nodes no tetrahedron uses")
    return Mesh(pts, c[:, :4], region, facets, magnet=magnet,
                magnet_names=tuple(group_name(k) for k in range(len(magnet_vols))),
                edge_nodes=c[:, 4:] if order == 2 else None, symmetry=symmetry, geometry=geometry)


def _generate3d(gmsh, size_expr: str, h_far: float, order: int):
    gmsh.model.occ.synchronize()
    fld = gmsh.model.mesh.field
    f = fld.add("MathEval")
    fld.setString(f, "F", size_expr)
    fld.setAsBackgroundMesh(f)
    for k, v in _GMSH_3D_OPTIONS.items():
        gmsh.option.setNumber(k, v)
    gmsh.option.setNumber("Mesh.MeshSizeMax", h_far)
    gmsh.model.mesh.generate(3)
    if order == 2:
        gmsh.model.mesh.setOrder(2)


def _check_options(symmetry, order, h_small, h_far, grading):
    if symmetry not in SYMMETRY_CHOICES:
        raise ValueError(f"symmetry = {symmetry!r}: allowed are {', '.join(map(repr, SYMMETRY_CHOICES))}")
    if order not in (1, 2):
        raise ValueError(f"order = {order!r}: allowed are 1, 2")
    if h_far < h_small:
        raise ValueError(f"h_far must be >= the body's element size {h_small!r}, got {h_far!r}")


def _fragment_and_classify(gmsh, body, air_box, box_bounds, symmetry, tol, marks=(), solids=()):
    """Fragment the air box with the body (a volume tag, or a list of the tags of its pieces),
    the volumes ``solids`` (magnets, each one volume) and the points and curves ``marks``,
    (dim, tag), which become mesh vertices and edges; the body's and the air's volumes, the
    surface groups 'symmetry' (y = 0) and 'outer' (the other box faces), the body's faces and the
    solids' volumes."""
    occ = gmsh.model.occ
    pieces = [body] if isinstance(body, int) else list(body)
    nb = len(pieces)
    _, children = occ.fragment([(3, air_box)], [(3, p) for p in pieces] + [(3, v) for v in solids] + list(marks))
    occ.synchronize()
    body_vols = sorted({t for ch in children[1:1 + nb] for d, t in ch if d == 3})
    solid_vols = [[t for d, t in ch if d == 3] for ch in children[1 + nb:1 + nb + len(solids)]]
    if any(len(v) != 1 for v in solid_vols):
        raise RuntimeError(f"gmsh: fragmenting the air box split a magnet: volumes {solid_vols}")
    solid_vols = [v[0] for v in solid_vols]
    air_vols = sorted({t for d, t in children[0] if d == 3} - set(body_vols) - set(solid_vols))
    if len(body_vols) != len(pieces) or len(air_vols) != 1:
        raise RuntimeError(f"gmsh: fragmenting the air box gave volumes {body_vols} (body), {air_vols} (air)")
    air_faces = [t for d, t in gmsh.model.getBoundary([(3, air_vols[0])], oriented=False) if d == 2]
    body_faces = [t for d, t in gmsh.model.getBoundary([(3, v) for v in body_vols], combined=True,
                                                       oriented=False) if d == 2]
    solid_faces = [t for v in solid_vols for d, t in gmsh.model.getBoundary([(3, v)], oriented=False) if d == 2]
    sym, outer = [], []
    for s in set(air_faces) | set(body_faces) | set(solid_faces):
        if symmetry == "y0" and _bbox_on(gmsh, 2, s, 1, 0.0, tol):
            sym.append(s)
        elif any(_bbox_on(gmsh, 2, s, ax, v, tol) for ax, v in box_bounds):
            outer.append(s)
    return body_vols, air_vols, sorted(sym), sorted(outer), body_faces, solid_vols


def _rounded_bar(occ, L, a, b, r):
    """The section [-b/2, b/2] x [-a/2, a/2] of the plane x = 0 with its corners rounded to r
    (arcs, and the straight pieces between them unless of zero length: r = a/2 or b/2 is allowed,
    where OpenCASCADE's fillet fails), extruded along x to L; the volume's tag."""
    yc, zc = b / 2 - r, a / 2 - r
    centres = [(yc, zc), (-yc, zc), (-yc, -zc), (yc, -zc)]      # counter-clockwise from (+, +)
    dirs = [(1, 0), (0, 1), (-1, 0), (0, -1)]                    # arc k runs from dirs[k] to dirs[k + 1]
    ends = [[(cy + r * dirs[k][0], cz + r * dirs[k][1]), (cy + r * dirs[(k + 1) % 4][0], cz + r * dirs[(k + 1) % 4][1])]
            for k, (cy, cz) in enumerate(centres)]
    tags = {}

    def point(yz):
        for q, t in tags.items():
            if math.dist(q, yz) <= 1e-9 * r:
                return t
        tags[yz] = occ.addPoint(0.0, yz[0], yz[1])
        return tags[yz]

    curves = []
    for k in range(4):
        p0, p1 = point(ends[k][0]), point(ends[k][1])
        curves.append(occ.addCircleArc(p0, occ.addPoint(0.0, *centres[k]), p1))
        q = point(ends[(k + 1) % 4][0])
        if q != p1:
            curves.append(occ.addLine(p1, q))
    face = occ.addPlaneSurface([occ.addCurveLoop(curves)])
    out = occ.extrude([(2, face)], L, 0.0, 0.0)
    return [t for d, t in out if d == 3][0]


def _split_bar(occ, beam, L, a, b, x_lines, z_lines):
    """The pieces of the beam volume cut by the planes x = const (``x_lines``, in (0, L)) and
    z = const (``z_lines``, in (-a/2, a/2)): the volume tags of beam ∩ slab per slab."""
    pad = max(L, a, b)
    xs = [-pad] + sorted(x_lines) + [L + pad]
    zs = [-pad] + sorted(z_lines) + [pad]
    pieces = []
    for x0, x1 in zip(xs, xs[1:]):
        for z0, z1 in zip(zs, zs[1:]):
            slab = occ.addBox(x0, -pad, z0, x1 - x0, 2 * pad, z1 - z0)
            out, _ = occ.intersect(occ.copy([(3, beam)]), [(3, slab)])
            pieces += [t for d, t in out if d == 3]
    occ.remove([(3, beam)], recursive=True)
    return pieces


def cantilever_mesh3d(L: float = 0.06, a: float = 0.005, b: float = 0.01, corner_radius: float = 0.002,
                      d_left: float = 0.24, d_right: float = 0.24, d_z: float = 0.36, d_y: float | None = None,
                      h_beam: float = 1e-3, h_far: float | None = None, grading: float = 0.25,
                      symmetry: str = "y0", order: int = 1, x_lines=(), z_lines=(), magnets=()) -> Mesh:
    """Tetrahedral mesh of the beam (edges along x rounded) in the air box.

    The beam ``[0, L] x [-b/2, b/2] x [-a/2, a/2]`` (OpenCASCADE: its section with the corners
    rounded to ``corner_radius`` extruded along x; 0 = sharp, a box) is fragmented with the box ``[-d_left, L + d_right]
    x [-d_y, d_y] x [-d_z, d_z]`` (``y >= 0`` with ``symmetry = 'y0'``), so beam and air share
    the beam's surface. The holder ``x <= 0`` is air (no group of its own, as in 2D).

    The tip, the centre ``(L, 0, 0)`` of the end face, is a vertex; so are the top centre line
    ``y = 0, z = a/2``'s nodes (a mesh line). ``x_lines`` / ``z_lines`` (m): interior planes
    x = const in (0, L), z = const in (-a/2, a/2) of the beam that are mesh faces (boundaries of
    remanence segments and material regions; with any, the mid plane z = 0 too, as in 2D).
    ``magnets`` (m): boxes ``(x0, z0, x1, z1, width)``, ``[x0, x1] x [-width/2, width/2] x [z0, z1]``
    in the air (region ``MAGNET``, volume groups ``magnet_0``, ...; cells of size
    ``max(h_beam, smallest side / 2)`` growing with the same slope outside).

    Sizes: ``h_beam`` in the beam and on its surface, growing in the air linearly with the
    distance from the beam's (sharp) box with slope ``grading`` up to ``h_far`` (default
    ``max(d_z / 6, h_beam)``, the 2D default). Second order (``order = 2``): gmsh's edge nodes,
    on the curved surfaces. Deterministic (one thread, fixed seed).

    Args:
        L, a, b: beam length, thickness (z) and width (y), m.
        corner_radius: radius of the rounded long edges, m, ``0 <= r <= min(a, b) / 2``.
        d_left, d_right, d_z: box margins left of x = 0 and right of x = L, box half height, m.
        d_y: box half width (default ``d_z``).
        h_beam, h_far, grading: sizes (m) and growth (dimensionless) as in 2D.
        symmetry: ``'y0'`` (half model ``y >= 0``, default) or ``'none'``.
        order: 1 (linear tetrahedra) or 2 (with edge nodes).
    """
    d_y = d_z if d_y is None else d_y
    check_positive(L=L, a=a, b=b, d_left=d_left, d_right=d_right, d_z=d_z, d_y=d_y, h_beam=h_beam,
                    grading=grading)
    if h_far is None:
        h_far = max(d_z / 6.0, h_beam)
    check_positive(h_far=h_far)
    _check_options(symmetry, order, h_beam, h_far, grading)
    r = float(corner_radius)
    if not (math.isfinite(r) and 0.0 <= r <= 0.5 * min(a, b) * (1 + 1e-12)):
        raise ValueError(f"corner_radius = {corner_radius!r} m: must be in [0, min(a, b)/2 = {0.5 * min(a, b)!r}]")
    if d_z <= a / 2 or d_y <= b / 2:
        raise ValueError(f"the box (d_y = {d_y!r}, d_z = {d_z!r} m) must contain the beam (b/2, a/2 = {b / 2!r}, {a / 2!r})")
    if L / h_beam > 2000 or a / h_beam > 200:
        raise ValueError(f"h_beam = {h_beam!r} is too small for this beam")
    geometry = dict(L=L, a=a, b=b, corner_radius=r, d_left=d_left, d_right=d_right, d_y=d_y, d_z=d_z,
                    h_beam=h_beam, h_far=h_far, grading=grading)
    tol = 0.01 * min(a, b, r if r > 0 else a)    # OpenCASCADE's bounding boxes are padded
    with gmsh_model("cantilever3d") as gmsh:
        occ = gmsh.model.occ
        beam = occ.addBox(0.0, -b / 2, -a / 2, L, b, a) if r == 0.0 else _rounded_bar(occ, L, a, b, r)
        y0 = 0.0 if symmetry == "y0" else -d_y
        if symmetry == "y0":
            half = occ.addBox(-1.0 * L, 0.0, -a, 3.0 * L, b, 2 * a)
            (_, beam), = occ.intersect([(3, beam)], [(3, half)])[0]
        if len(x_lines) or len(z_lines):
            tl = 1e-9 * L
            zl = sorted({float(z) for z in list(z_lines) + [0.0] if -a / 2 + tl < z < a / 2 - tl})
            beam = _split_bar(occ, beam, L, a, b, [float(x) for x in x_lines if tl < x < L - tl], zl)
        box = occ.addBox(-d_left, y0, -d_z, L + d_left + d_right, d_y - y0, 2 * d_z)
        mags = []
        for x0, z0, x1, z1, w in magnets:
            if not (-d_left < x0 < x1 < L + d_right and -d_z < z0 < z1 < d_z and 0 < w / 2 < d_y):
                raise ValueError(f"magnet box {(x0, z0, x1, z1, w)!r} m is not inside the air box")
            mags.append(occ.addBox(x0, 0.0 if symmetry == "y0" else -w / 2, z0, x1 - x0,
                                   w / 2 if symmetry == "y0" else w, z1 - z0))
        bounds = [(0, -d_left), (0, L + d_right), (1, -d_y), (1, d_y), (2, -d_z), (2, d_z)]
        # the tip (L, 0, 0) a vertex; the whole beam's top centre line y = 0 a mesh line (in a half
        # model it is the edge of the symmetry plane already)
        marks = [(0, occ.addPoint(L, 0.0, 0.0))]
        if symmetry == "none":
            marks.append((1, occ.addLine(occ.addPoint(0.0, 0.0, a / 2), occ.addPoint(L, 0.0, a / 2))))
        body_vols, air_vols, sym, outer, beam_faces, magnet_vols = _fragment_and_classify(
            gmsh, beam, box, bounds, symmetry, tol, marks, mags)
        clamp = [s for s in beam_faces if _bbox_on(gmsh, 2, s, 0, 0.0, tol)]
        if not clamp:
            raise RuntimeError("gmsh: the beam has no face x = 0")
        groups = {CLAMP: clamp, SYMMETRY: sym, OUTER: outer}
        gmsh.model.addPhysicalGroup(3, body_vols, name="beam")
        gmsh.model.addPhysicalGroup(3, air_vols, name="air")
        for k, v in enumerate(magnet_vols):
            gmsh.model.addPhysicalGroup(3, [v], name=group_name(k))
        for name, s in groups.items():
            if s:
                gmsh.model.addPhysicalGroup(2, s, name=name)
        dist = (f"Sqrt(Max(0, Max(-x, x - {L!r}))^2 + Max(0, Abs(y) - {b / 2!r})^2 "
                f"+ Max(0, Abs(z) - {a / 2!r})^2)")
        size = f"{h_beam!r} + {grading!r} * {dist}"
        for x0, z0, x1, z1, w in magnets:
            hm = max(h_beam, 0.5 * min(x1 - x0, z1 - z0, w))
            dm = (f"Sqrt(Max(0, Max(({x0!r}) - x, x - ({x1!r})))^2 + Max(0, Abs(y) - {w / 2!r})^2 "
                  f"+ Max(0, Max(({z0!r}) - z, z - ({z1!r})))^2)")
            size = f"Min({size}, {hm!r} + {grading!r} * {dm})"
        _generate3d(gmsh, f"Min({h_far!r}, {size})", h_far, order)
        if magnets:
            geometry["magnets"] = [tuple(m) for m in magnets]
        return _extract3d(gmsh, body_vols, air_vols, groups, order, symmetry, geometry, magnet_vols)


def sphere_mesh3d(R: float = 0.01, half_box: float = 0.1, h_sphere: float | None = None,
                  h_far: float | None = None, grading: float = 0.25, symmetry: str = "y0",
                  order: int = 1) -> Mesh:
    """Ball of radius ``R`` (region 'beam') centred at the origin in the air cube
    ``[-half_box, half_box]³`` (``y >= 0`` with ``symmetry = 'y0'``), for magnetostatics
    checks (the uniform field inside a permeable or remanent sphere). Size ``h_sphere``
    (default ``R / 4``) in the ball, growing outside with slope ``grading`` up to ``h_far``
    (default ``half_box / 5``). No 'clamp' facets."""
    h_sphere = R / 4 if h_sphere is None else h_sphere
    h_far = half_box / 5 if h_far is None else h_far
    check_positive(R=R, half_box=half_box, h_sphere=h_sphere, h_far=h_far, grading=grading)
    _check_options(symmetry, order, h_sphere, h_far, grading)
    if half_box <= R:
        raise ValueError(f"half_box must exceed R = {R!r}, got {half_box!r}")
    if R / h_sphere > 200:
        raise ValueError(f"h_sphere = {h_sphere!r} is too small for R = {R!r}")
    s = half_box
    with gmsh_model("sphere3d") as gmsh:
        occ = gmsh.model.occ
        ball = occ.addSphere(0.0, 0.0, 0.0, R)
        y0 = 0.0 if symmetry == "y0" else -s
        if symmetry == "y0":
            half = occ.addBox(-2 * R, 0.0, -2 * R, 4 * R, 2 * R, 4 * R)
            (_, ball), = occ.intersect([(3, ball)], [(3, half)])[0]
        box = occ.addBox(-s, y0, -s, 2 * s, s - y0, 2 * s)
        bounds = [(ax, v) for ax in range(3) for v in (-s, s)]
        body_vols, air_vols, sym, outer, _, _ = _fragment_and_classify(gmsh, ball, box, bounds, symmetry, 0.01 * R)
        groups = {SYMMETRY: sym, OUTER: outer}
        gmsh.model.addPhysicalGroup(3, body_vols, name="beam")
        gmsh.model.addPhysicalGroup(3, air_vols, name="air")
        for name, f in groups.items():
            if f:
                gmsh.model.addPhysicalGroup(2, f, name=name)
        _generate3d(gmsh, f"Min({h_far!r}, {h_sphere!r} + {grading!r} * Max(0, Sqrt(x*x + y*y + z*z) - {R!r}))",
                    h_far, order)
        return _extract3d(gmsh, body_vols, air_vols, groups, order, symmetry,
                          dict(R=R, half_box=half_box, h_sphere=h_sphere, h_far=h_far, grading=grading))
