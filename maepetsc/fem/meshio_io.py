"""Mesh files: gmsh ``.msh`` files read (meshio) and written, and VTU files of a mesh and its
fields written (meshio), for 2D and 3D meshes (:class:`maepetsc.fem.mesh.Mesh`) alike.

Physical groups of a gmsh file (tag numbers do not matter, names do): cells ``'beam'`` and
``'air'`` (surfaces in 2D, volumes in 3D), facets ``'outer'`` (curves in 2D, surfaces in 3D);
in 2D further beam groups ``'beam_2'``, ``'beam_3'``, ... and magnets (surfaces named in the
configuration); in 3D the optional surfaces ``'symmetry'`` (the plane y = 0 of a half model) and
``'clamp'``.
"""
from __future__ import annotations

import contextlib
import os
import warnings

import numpy as np

from maepetsc.fem.mesh import AIR, BEAM, CLAMP, MAGNET, OUTER, SYMMETRY, Mesh, compact
from maepetsc.fem.validate import validate

# per dimension: the linear cell's meshio type, its plural, the facet's meshio type, the groups needed
_CELL = {2: "triangle", 3: "tetra"}
_CELLS = {2: "triangles", 3: "tetrahedra"}
_FACET = {2: "line", 3: "triangle"}
_NEED = {2: "surfaces 'beam', 'air' and curves 'outer'", 3: "volumes 'beam', 'air' and the surface 'outer'"}
_UNUSED = {2: "'outer' edges refer to nodes that no triangle uses", 3: "boundary triangles on nodes no tetrahedron uses"}
# physical tags written by write_mesh (any tags are accepted on reading): the facet groups', then
# 'beam', 'air', further beam groups, magnets
_FACET_TAGS = {2: {OUTER: 1}, 3: {OUTER: 1, SYMMETRY: 2, CLAMP: 3}}
_GMSH_TYPE = {2: 1, 3: 2, 4: 4}          # gmsh element type of a simplex of n vertices
# VTK's quadratic tetrahedron takes the edge nodes (3,1) before (3,2)
_VTK_TET10 = np.array([0, 1, 2, 3, 4, 5, 6, 7, 9, 8])


def read_gmsh(path: str):
    """The meshio mesh of the gmsh file ``path`` (meshio's messages silenced) and its physical
    groups ``{name: (tag, dimension)}``; FileNotFoundError, or ValueError for an unreadable file."""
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
    return m, {name: (int(v[0]), int(v[1])) for name, v in (m.field_data or {}).items()}


def _bad_cells(path: str, d: int, typ: str, group: str | None) -> ValueError:
    """The error of cells of meshio type ``typ`` in the facet group ``group`` (None: in 'beam'/'air')."""
    if d == 3:
        where, what = ("'beam'/'air'", "tetrahedra (gmsh type 4)") if group is None else (f"'{group}'", "triangles")
        return ValueError(f"{path}: cells '{typ}' in {where}; only linear {what} are supported")
    if group is None:
        what = "2nd-order" if typ in ("triangle6", "triangle7", "quad8", "quad9") else "non-triangle"
        return ValueError(f"{path}: {what} cells '{typ}' in 'beam'/'air'; only linear triangles (gmsh type 2) "
                          "are supported")
    return ValueError(f"{path}: 2nd-order line cells '{typ}' in '{group}'; only linear elements are supported")


def read_mesh(path: str | os.PathLike, dim: int | None = None, *, check: bool = True, magnet_groups=()) -> Mesh:
    """Read a gmsh ``.msh`` file (format 2.2 or 4.x, ASCII or binary) via meshio, in the file's units.

    ``dim``: 2 (triangles in the plane (x, z)) or 3 (tetrahedra); default the dimension of the
    file's group 'beam'. Needs the groups 'beam', 'air' and 'outer' (module docstring); only linear
    cells are accepted in them. Cells are reoriented (counter-clockwise, positive volume); nodes no
    cell uses are dropped (the others keep their order); point elements and facets outside the
    groups are ignored. 3D: the mesh is a half model (``symmetry = 'y0'``) if it has 'symmetry'
    facets, which must lie on y = 0 with the mesh in y >= 0. With ``check`` (default) the result
    is passed through :func:`maepetsc.fem.validate.validate`. The 2D surface groups
    ``magnet_groups`` (names) are read as magnets (region ``MAGNET``, ``Mesh.magnet`` their index).

    Raises:
        FileNotFoundError: no file at ``path``.
        ValueError: unreadable/truncated file, missing group, unsupported cells (naming the file).
    """
    path = os.fspath(path)
    m, fd = read_gmsh(path)
    d = dim or (3 if fd.get("beam", (0, 2))[1] == 3 else 2)
    missing = [n for n in ("beam", "air", OUTER) if n not in fd]
    if missing:
        raise ValueError(f"{path}: missing physical group(s) {missing} (found {sorted(fd)}); need {_NEED[d]}")
    groups = ["beam"]
    if d == 2:
        groups += sorted((n for n in fd if n.startswith("beam_") and fd[n][1] == 2), key=lambda n: (len(n), n))
    absent = [g for g in magnet_groups if g not in fd]
    if absent:
        raise ValueError(f"{path}: no physical group {absent[0]!r} for [[magnet]] group = {absent[0]!r} "
                         f"(the file has {', '.join(sorted(fd))})")
    facet_groups = [OUTER] + ([g for g in (SYMMETRY, CLAMP) if g in fd] if d == 3 else [])
    for n, want in [(g, d) for g in groups + list(magnet_groups) + ["air"]] + [(g, d - 1) for g in facet_groups]:
        if fd[n][1] != want:
            raise ValueError(f"{path}: physical group '{n}' has dimension {fd[n][1]}, expected {want}")
    phys = m.cell_data.get("gmsh:physical")
    if phys is None:
        raise ValueError(f"{path}: no physical tags on the elements")
    tag_region = {fd["air"][0]: AIR} | {fd[g][0]: BEAM for g in groups} | {fd[g][0]: MAGNET for g in magnet_groups}
    tag_group = {fd[g][0]: k for k, g in enumerate(groups)}
    tag_magnet = {fd[g][0]: k for k, g in enumerate(magnet_groups)}
    blocks = [(b.type, b.dim, b.data, np.asarray(t)) for b, t in zip(m.cells, phys)]
    cells, region, group, magnet = [], [], [], []
    for typ, bdim, data, tags in blocks:  # cells first: their errors matter most
        sel = np.isin(tags, list(tag_region))
        if bdim != d or not sel.any():
            continue
        if typ != _CELL[d]:
            raise _bad_cells(path, d, typ, None)
        cells.append(np.asarray(data, np.int64)[sel])
        region.append(np.array([tag_region[t] for t in tags[sel]], np.int8))
        group.append(np.array([tag_group.get(t, 0) for t in tags[sel]], np.int8))
        magnet.append(np.array([tag_magnet.get(t, -1) for t in tags[sel]], np.int16))
    facets = {g: [np.zeros((0, d), np.int64)] for g in facet_groups}
    for typ, bdim, data, tags in blocks:
        for g in facet_groups:
            sel = tags == fd[g][0]
            if bdim != d - 1 or not sel.any():
                continue
            if typ != _FACET[d]:
                raise _bad_cells(path, d, typ, g)
            facets[g].append(np.asarray(data, np.int64)[sel])
    if not cells:
        raise ValueError(f"{path}: no {_CELLS[d]} in the groups 'beam'/'air'")
    facets = {g: np.concatenate(f) for g, f in facets.items()}
    if len(facets[OUTER]) == 0:
        raise ValueError(f"{path}: no {_FACET[d]} elements in the group 'outer'")
    pts = np.asarray(m.points, np.float64)
    if d == 2 and pts.shape[1] > 2 and np.any(pts[:, 2] != 0):
        raise ValueError(f"{path}: nodes with non-zero third coordinate; expected a plane (x, z) mesh")
    if d == 3 and pts.shape[1] != 3:
        raise ValueError(f"{path}: points with {pts.shape[1]} coordinates; expected (x, y, z)")
    symmetry = "y0" if d == 3 and len(facets.get(SYMMETRY, ())) else "none"
    try:
        mesh = compact(np.arange(len(pts), dtype=np.int64), pts[:, :d], np.concatenate(cells),
                       np.concatenate(region), facets, _UNUSED[d], beam_group=np.concatenate(group),
                       group_names=groups, magnet=np.concatenate(magnet), magnet_names=tuple(magnet_groups),
                       symmetry=symmetry, geometry={"file": path})
        if check:
            validate(mesh)
    except ValueError as exc:
        raise ValueError(f"{path}: {exc}") from None
    if check and symmetry == "y0":
        P = mesh.points
        y = P[np.unique(mesh.facets[SYMMETRY]), 1]
        if np.abs(y).max() > 1e-9 * np.ptp(P[:, 0]):
            raise ValueError(f"{path}: 'symmetry' facets off the plane y = 0 (|y| up to {np.abs(y).max():.3g})")
        if P[:, 1].min() < -1e-9 * np.ptp(P[:, 0]):
            raise ValueError(f"{path}: a half model with 'symmetry' facets must lie in y >= 0")
    return mesh


def write_mesh(mesh: Mesh, path: str | os.PathLike) -> None:
    """Write a first-order ``mesh`` as a gmsh 2.2 ASCII ``.msh`` file: the facet groups ('outer',
    tag 1; 3D: 'symmetry' 2 and 'clamp' 3 if not empty), then 'beam' and 'air' (2D tags 2, 3; 3D
    4, 5), further beam groups, the magnets' groups (2D; a 3D mesh with magnets is refused).

    Coordinates are written as Python's shortest round-trip ``repr`` (2D: ``x z 0``), so
    :func:`read_mesh` returns identical arrays; gmsh opens the file as a discrete model.
    """
    if mesh.order != 1:
        raise ValueError("write_mesh: first-order meshes only")
    d = mesh.dim
    if d == 3 and mesh.magnet_names:
        raise ValueError("write_mesh: a 3D mesh file has no magnet groups (the mesh has magnets)")
    ftags = _FACET_TAGS[d]
    written = [(g, t) for g, t in ftags.items() if g == OUTER or len(mesh.facets[g])]
    beam_tag = 1 + len(ftags)
    air_tag = beam_tag + 1
    mag0 = air_tag + len(mesh.group_names)          # tag of magnet 0
    names = ([f'{d - 1} {t} "{g}"' for g, t in written] + [f'{d} {beam_tag} "beam"', f'{d} {air_tag} "air"']
             + [f'{d} {air_tag + k} "{g}"' for k, g in enumerate(mesh.group_names[1:], start=1)]
             + [f'{d} {mag0 + k} "{g}"' for k, g in enumerate(mesh.magnet_names)])
    P = mesh.vertices
    lines = ["$MeshFormat", "2.2 0 8", "$EndMeshFormat", "$PhysicalNames", str(len(names)), *names,
             "$EndPhysicalNames", "$Nodes", str(len(P))]
    tail = " 0" if d == 2 else ""
    lines += [f"{i} " + " ".join(repr(x) for x in p) + tail for i, p in enumerate(P.tolist(), start=1)]
    n_el = sum(len(mesh.facets[g]) for g, _ in written) + mesh.n_cells
    lines += ["$EndNodes", "$Elements", str(n_el)]
    # element: id type ntags phys elementary nodes...  (elementary = physical here)
    k = 0
    for g, t in written:
        for nodes in (mesh.facets[g] + 1).tolist():
            k += 1
            lines.append(f"{k} {_GMSH_TYPE[d]} 2 {t} {t} " + " ".join(map(str, nodes)))
    grp = mesh.beam_group.astype(np.int64)
    tag = np.where(mesh.region == BEAM, np.where(grp > 0, air_tag + grp, beam_tag), air_tag)
    tag = np.where(mesh.region == MAGNET, mag0 + mesh.magnet.astype(np.int64), tag).tolist()
    for nodes, t in zip((mesh.cells + 1).tolist(), tag):
        k += 1
        lines.append(f"{k} {_GMSH_TYPE[d + 1]} 2 {t} {t} " + " ".join(map(str, nodes)))
    lines += ["$EndElements", ""]
    with open(os.fspath(path), "w") as f:
        f.write("\n".join(lines))


def _as_3d(v) -> np.ndarray:
    """Float array; 2-vectors (rows of two) as 3-vectors (0 appended) for ParaView."""
    v = np.asarray(v, dtype=float)
    if v.ndim == 2 and v.shape[1] == 2:
        v = np.column_stack([v, np.zeros(len(v))])
    return v


def write_vtu(path: str, mesh: Mesh, point_data: dict | None = None, cell_data: dict | None = None,
              scale: float = 1.0, region: bool = True) -> None:
    """Write the mesh (coordinates times ``scale``) and fields as an uncompressed VTU file
    (meshio): ``triangle`` cells in the plane of the first two columns (2D: the model's z is the
    VTU's y), ``tetra`` (``tetra10`` for a second-order mesh) in 3D. ``point_data`` arrays have one
    row per point of ``mesh.points`` (:func:`maepetsc.fem.spaces.point_fields`), ``cell_data`` one
    per cell; 2-vectors are written as 3-vectors. With ``region`` the region is written as cell
    data ``region`` unless ``cell_data`` has one."""
    import meshio

    pts = np.zeros((len(mesh.points), 3))
    pts[:, :mesh.dim] = mesh.points * scale
    if mesh.dim == 2:
        cells = [("triangle", mesh.cells)]
    elif mesh.edge_nodes is None:
        cells = [("tetra", mesh.cells)]
    else:
        cells = [("tetra10", np.concatenate([mesh.cells, mesh.edge_nodes], axis=1)[:, _VTK_TET10])]
    cd = {k: [_as_3d(v)] for k, v in (cell_data or {}).items()}
    if region:
        cd.setdefault("region", [mesh.region.astype(np.int32)])
    pd = {k: _as_3d(v) for k, v in (point_data or {}).items()}
    meshio.write(path, meshio.Mesh(pts, cells, point_data=pd, cell_data=cd), file_format="vtu", compression=None)
