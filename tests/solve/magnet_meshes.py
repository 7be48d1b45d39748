"""Meshes for the magnet tests (gmsh): two discs in a circle, and a mirror-symmetric cantilever."""
import numpy as np

from maepetsc.fem import generate2d, mesh as meshmod
from maepetsc.fem.gmshmodel import gmsh_model
from maepetsc.fem.validate import validate


def _sized(gmsh, curves, h, h_far, grading=0.25, dist_min=0.0):
    fld = gmsh.model.mesh.field
    dist = fld.add("Distance")
    fld.setNumbers(dist, "CurvesList", curves)
    fld.setNumber(dist, "Sampling", 200)
    thr = fld.add("Threshold")
    fld.setNumber(thr, "InField", dist)
    fld.setNumber(thr, "SizeMin", h)
    fld.setNumber(thr, "SizeMax", h_far)
    fld.setNumber(thr, "DistMin", dist_min)
    fld.setNumber(thr, "DistMax", dist_min + (h_far - h) / grading)
    fld.setAsBackgroundMesh(thr)
    gmsh.option.setNumber("Mesh.MeshSizeMax", h_far)


def two_discs(beam_c, beam_R, magnet_c, magnet_R, outer_R, h, h_far, magnet_name="magnet", dist_min=0.0):
    """A disc 'beam' and a disc magnet ``magnet_name`` in the air disc of radius ``outer_R`` about
    the origin (its circle 'outer'); size h up to ``dist_min`` from both circles, growing to h_far (m)."""
    with gmsh_model("two-discs") as gmsh:
        geo = gmsh.model.geo
        box = generate2d._circle(geo, 0.0, 0.0, outer_R)
        cb = generate2d._circle(geo, *beam_c, beam_R)
        cm = generate2d._circle(geo, *magnet_c, magnet_R)
        lb, lm = geo.addCurveLoop(cb), geo.addCurveLoop(cm)
        beam, magnet = geo.addPlaneSurface([lb]), geo.addPlaneSurface([lm])
        air = geo.addPlaneSurface([geo.addCurveLoop(box), lb, lm])
        geo.synchronize()
        gmsh.model.addPhysicalGroup(2, [beam], name="beam")
        gmsh.model.addPhysicalGroup(2, [air], name="air")
        gmsh.model.addPhysicalGroup(1, box, name=meshmod.OUTER)
        gmsh.model.addPhysicalGroup(2, [magnet], name=magnet_name)
        _sized(gmsh, cb + cm, h, h_far, dist_min=dist_min)
        gmsh.model.mesh.generate(2)
        return generate2d._extract(gmsh, (magnet_name,))


def mirrored_cantilever(L, a, box, magnet, h, h_far):
    """The cantilever [0, L] x [-a/2, a/2] in the box [-dl, L + dr] x [-dz, dz] with a rectangular
    magnet ``magnet`` = (x0, z0, x1, z1) above the beam (z0 > a/2) as group 'top' and its mirror
    image as 'bottom': the upper half meshed by gmsh and mirrored about z = 0, so the mesh is
    exactly symmetric (m)."""
    dl, dr, dz = box
    x0, z0, x1, z1 = magnet
    with gmsh_model("half") as gmsh:
        geo = gmsh.model.geo
        P = [geo.addPoint(x, z, 0) for x, z in ((-dl, 0), (0, 0), (L, 0), (L + dr, 0), (L + dr, dz), (-dl, dz),
                                                 (0, a / 2), (L, a / 2))]
        axis = [geo.addLine(P[0], P[1]), geo.addLine(P[1], P[2]), geo.addLine(P[2], P[3])]
        outer = [geo.addLine(P[3], P[4]), geo.addLine(P[4], P[5]), geo.addLine(P[5], P[0])]
        right, top, left = geo.addLine(P[2], P[7]), geo.addLine(P[7], P[6]), geo.addLine(P[6], P[1])
        beam = geo.addPlaneSurface([geo.addCurveLoop([axis[1], right, top, left])])
        q = [geo.addPoint(x, z, 0) for x, z in ((x0, z0), (x1, z0), (x1, z1), (x0, z1))]
        mc = [geo.addLine(q[i], q[(i + 1) % 4]) for i in range(4)]
        ml = geo.addCurveLoop(mc)
        mag = geo.addPlaneSurface([ml])
        air = geo.addPlaneSurface([geo.addCurveLoop([axis[0], -left, -top, -right, axis[2]] + outer), ml])
        geo.synchronize()
        gmsh.model.addPhysicalGroup(2, [beam], name="beam")
        gmsh.model.addPhysicalGroup(2, [air], name="air")
        gmsh.model.addPhysicalGroup(1, outer, name=meshmod.OUTER)
        gmsh.model.addPhysicalGroup(2, [mag], name="top")
        _sized(gmsh, [axis[1], right, top, left] + mc, h, h_far)
        gmsh.model.mesh.generate(2)
        half = generate2d._extract(gmsh, ("top",))
    p = half.points.copy()
    on = np.abs(p[:, 1]) < 1e-12 * L
    p[on, 1] = 0.0
    nv = len(p)
    off = np.flatnonzero(~on)
    image = np.arange(nv)
    image[off] = nv + np.arange(len(off))
    pts = np.concatenate([p, p[off] * [1.0, -1.0]])
    cells = np.concatenate([half.cells, image[half.cells][:, [0, 2, 1]]])
    region = np.concatenate([half.region, half.region])
    mag = np.concatenate([half.magnet, np.where(half.magnet >= 0, 1, -1)])
    edges = np.concatenate([half.facets["outer"], image[half.facets["outer"]]])
    m = meshmod.Mesh(pts, cells, region, {meshmod.OUTER: edges}, magnet=mag, magnet_names=("top", "bottom"))
    validate(m)
    return m
