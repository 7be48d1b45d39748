"""A user's gmsh file as the cantilever's mesh: its length unit, and its beam checked against
the configured one before any solve.

The unit is ``unit`` ('m' or 'mm') if given, else read from the beam's extent: the one of
metres and millimetres that makes the beam's length closer (by ratio) to the configured L.
The beam (cells of group 'beam') must then span x in [0, L] and z in [-a/2, a/2] (model.md:
clamped at x = 0, mid-plane z = 0; in 3D y in [-b/2, b/2], or [0, b/2] in a half model) and have
a vertex at the tip mid point (L, 0) (3D: (L, 0, 0)), where the tip deflection is measured.

A mesh whose domain is the generator's air box, ``[-d_left, L + d_right] x [-d_z, d_z]``, with
one beam group and no magnets, is also described as the generator would build it
(:func:`generated_equivalent`: the box and the beam's cell size), so that a load path can be
followed on a coarse generated mesh of the same domain (the two-level solve,
:mod:`maepetsc.solve.loadpath`).
"""
from __future__ import annotations

import hashlib
import math

import numpy as np

from maepetsc.fem import meshio_io
from maepetsc.fem.mesh import BEAM

SCALE_TO_M = {"m": 1.0, "mm": 1e-3}
REL_TOL = 1e-6          # of L: the beam's extent against the configured geometry


def sha256(path: str) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def guess_unit(length: float, L_m: float) -> str:
    """'m' or 'mm': the unit in which a beam of ``length`` (file units) is closer to ``L_m``."""
    if length <= 0:
        return "m"
    return min(SCALE_TO_M, key=lambda u: abs(math.log(length * SCALE_TO_M[u] / L_m)))


def read(path: str, unit: str | None, L_m: float, a_m: float, b_m: float | None = None, check_beam: bool = True,
         magnet_groups=(), dim: int = 2):
    """The mesh of the gmsh file ``path`` (:func:`maepetsc.fem.meshio_io.read_mesh`, ``dim`` 2 or
    3) in metres and its record (file, sha256, unit and whence); raises ValueError (one line
    naming the file and what was found) if the beam does not fit (with ``check_beam``; rigid
    magnetostatics takes any body): it must span x in [0, L], z in [-a/2, a/2] and in 3D y in
    [-b/2, b/2] (in [0, b/2] for a half model with a 'symmetry' group), with a vertex at the tip
    point (L, 0) (3D: (L, 0, 0)). ``magnet_groups``: the 2D surface groups read as magnets."""
    m = meshio_io.read_mesh(path, dim, magnet_groups=magnet_groups)
    p = m.points[np.unique(m.cells[m.region == BEAM])]
    whence = "--mesh-unit" if unit else "read from the beam's extent"
    unit = unit or guess_unit(float(np.ptp(p[:, 0])), L_m)
    f = SCALE_TO_M[unit]
    if f != 1.0:
        m.points = m.points * f
        p = p * f
    lo, hi = p.min(axis=0), p.max(axis=0)
    if dim == 2:
        want = np.array([[0.0, -a_m / 2], [L_m, a_m / 2]])
    else:
        y_lo = 0.0 if m.symmetry == "y0" else -b_m / 2
        want = np.array([[0.0, y_lo, -a_m / 2], [L_m, b_m / 2, a_m / 2]])
    if check_beam and np.abs(np.array([lo, hi]) - want).max() > REL_TOL * L_m:
        raise ValueError(_misfit(path, lo * 1e3, hi * 1e3, unit, whence, L_m * 1e3, a_m * 1e3,
                                 None if dim == 2 else (want[0, 1] * 1e3, b_m * 1e3, m.symmetry)))
    tip = np.zeros(dim)
    tip[0] = L_m
    d = np.linalg.norm(m.points - tip, axis=1)
    if check_beam and d.min() > 1e-9:
        at = (f"the beam's tip mid point (x, z) = ({L_m * 1e3:g}, 0)" if dim == 2
              else f"the tip point (x, y, z) = ({L_m * 1e3:g}, 0, 0)")
        raise ValueError(f"{path}: no vertex at {at} mm (nearest {d.min() * 1e3:.3g} mm away): "
                         "the tip deflection is measured there")
    m.source = {"file": path, "sha256": sha256(path), "unit": unit, "unit_from": whence}
    m.geometry["L"] = L_m
    if check_beam and dim == 2:
        eq = generated_equivalent(m, L_m, a_m)
        if eq is not None:
            m.source.update(eq)
    return m


def _misfit(path, lo, hi, unit, whence, L, a, width) -> str:
    """The message of a beam (extent ``lo``..``hi``, mm) that does not fit the configured one
    (mm; ``width``: 3D ``(y_lo, b, symmetry)``)."""
    if width is None:
        return (f"{path}: its beam spans x = {lo[0]:.6g}..{hi[0]:.6g} mm, z = {lo[1]:.6g}..{hi[1]:.6g} mm "
                f"(unit {unit}, {whence}); the configured beam is L = {L:g} mm long and a = {a:g} mm "
                f"thick, clamped at x = 0: x = 0..{L:g} mm, z = {-a / 2:g}..{a / 2:g} mm")
    y_lo, b, symmetry = width
    return (f"{path}: its beam spans x = {lo[0]:.6g}..{hi[0]:.6g}, y = {lo[1]:.6g}..{hi[1]:.6g}, "
            f"z = {lo[2]:.6g}..{hi[2]:.6g} mm (unit {unit}, {whence}); the configured beam is "
            f"x = 0..{L:g}, y = {y_lo:g}..{b / 2:g}, z = {-a / 2:g}..{a / 2:g} mm "
            f"({'half model: a symmetry group' if symmetry == 'y0' else 'whole model: no symmetry group'})")


def generated_equivalent(m, L_m: float, a_m: float) -> dict | None:
    """``{"box_mm": [d_left, d_right, d_z], "h_beam_mm": h}`` of a mesh (metres) whose domain is
    the rectangle ``[-d_left, L + d_right] x [-d_z, d_z]`` (its cells' areas sum to the
    rectangle's, to 1e-9) with one beam group and no magnets; h = L / (the top face's beam
    vertices - 1), the generator's ``L / round(L / h_beam)``. None for any other mesh."""
    if m.magnet_names or tuple(m.group_names) != ("beam",):
        return None
    p = m.points
    x0, z0 = p.min(axis=0)
    x1, z1 = p.max(axis=0)
    tol = REL_TOL * L_m
    if abs(z0 + z1) > tol or x0 >= -tol or x1 <= L_m + tol or z1 <= a_m / 2 + tol:
        return None
    rect = (x1 - x0) * (z1 - z0)
    if abs(m.cell_measures().sum() - rect) > 1e-9 * rect:
        return None
    bv = np.unique(m.cells[m.region == BEAM])
    n_top = int((np.abs(p[bv, 1] - a_m / 2) <= tol).sum())
    if n_top < 2:
        return None
    return {"box_mm": [round(-x0 * 1e3, 9), round((x1 - L_m) * 1e3, 9), round(z1 * 1e3, 9)],
            "h_beam_mm": round(L_m / (n_top - 1) * 1e3, 9)}
