"""What mesh a case needs, in SI units: the typed part of a run's configuration that the mesh
layer (:mod:`maepetsc.fem.meshing`) receives instead of the whole configuration.

>>> from maepetsc.model.config import validate
>>> s = validate({"h_beam": 0.5}).mesh_spec
>>> s.dim, s.h_beam_m, s.kelvin, s.kelvin_radius_m
(2, 0.0005, True, 0.12)
"""
from __future__ import annotations

from dataclasses import dataclass

from maepetsc.model.geometry import Beam


@dataclass(frozen=True)
class MeshSpec:
    """A generated or read mesh of a beam in air, 2D or 3D (lengths in metres).

    Attributes:
        dim: 2 (the (x, z) plane) or 3.
        beam: the reference beam (length, thickness, interior mesh lines).
        file: a gmsh file to read instead of generating (``file_unit`` 'm', 'mm' or None: from
            the beam's extent).
        h_beam_m, h_far_m: element sizes in the beam and at the outer boundary (None: from the box).
        box_m: ``(d_left, d_right, d_z)`` of the air box, or None with a Kelvin disc.
        kelvin: the air ends on a circle glued to its Kelvin image (2D: the exact far field; a
            mesh file's outer boundary must then be that circle).
        kelvin_radius_m: the generated air disc's radius (with ``kelvin``), or None.
        width_m, corner_radius_m, symmetry: the 3D beam's section and half/whole model.
        magnets_m: ``((x0, z0, x1, z1), ...)`` rectangles of the fixed magnets (generated mesh).
        magnet_widths_m: their extents in y (3D: boxes centred on y = 0), one per rectangle.
        magnet_groups: the mesh file's surface groups read as magnets.
        region_groups: the mesh file's beam groups that ``[[region]]`` tables name (checked).
        check_beam: the beam must fit the configured geometry and reach the clamp (False for
            rigid magnetostatics, which takes any body).
        write_to: also save the physical mesh to this ``.msh`` file.
    """

    dim: int
    beam: Beam
    file: str | None = None
    file_unit: str | None = None
    h_beam_m: float | None = None
    h_far_m: float | None = None
    box_m: tuple | None = None
    kelvin: bool = False
    kelvin_radius_m: float | None = None
    width_m: float | None = None
    corner_radius_m: float | None = None
    symmetry: str | None = None
    magnets_m: tuple = ()
    magnet_widths_m: tuple = ()
    magnet_groups: tuple = ()
    region_groups: tuple = ()
    check_beam: bool = True
    write_to: str | None = None
