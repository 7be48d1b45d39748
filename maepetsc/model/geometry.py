"""The cantilever's reference geometry, in one place: ``[0, L] x [-a/2, a/2]`` (model.md).

Built from the run configuration (keys ``length``, ``thickness`` in mm) by :func:`beam_of`;
every layer that needs the beam's size (mesh, box defaults, tip and top-surface extraction,
figures, the fit's checks) takes a :class:`Beam` instead of a number of its own. Interior
mesh lines ``x = const`` / ``z = const`` (boundaries of remanence segments and material
regions) belong to the geometry too: the mesh is built with them.

>>> b = Beam()
>>> b.L_mm, b.a_mm, b.default_box_mm()
(60.0, 5.0, [240.0, 240.0, 360.0])
"""
from __future__ import annotations

import math
from dataclasses import dataclass

LENGTH_MM = 60.0      # model.md: L = 60 mm
THICKNESS_MM = 5.0    # model.md: a = 5 mm
# default air box relative to the length: d_left = d_right = 4 L, d_z = 6 L (240 240 360 mm at L = 60 mm)
BOX_PER_LENGTH = (4.0, 4.0, 6.0)
# model.md's reference box for cross-checks: d_left = d_right = L, d_z = 1.5 L
REFERENCE_BOX_PER_LENGTH = (1.0, 1.0, 1.5)


@dataclass(frozen=True)
class Beam:
    """Beam length ``L_m`` and thickness ``a_m`` (m); ``x_lines_mm`` / ``z_lines_mm``: interior
    lines x = const in (0, L) and z = const in (-a/2, a/2) the mesh must contain (mm, sorted)."""

    L_m: float = LENGTH_MM * 1e-3
    a_m: float = THICKNESS_MM * 1e-3
    x_lines_mm: tuple = ()
    z_lines_mm: tuple = ()

    @property
    def L_mm(self) -> float:
        return self.L_m * 1e3

    @property
    def a_mm(self) -> float:
        return self.a_m * 1e3

    @property
    def tip_m(self) -> tuple:
        """The tip mid point (L, 0) (m): the end point of model.md."""
        return (self.L_m, 0.0)

    @property
    def top_m(self) -> float:
        """z of the undeformed top face, a/2 (m)."""
        return 0.5 * self.a_m

    def default_box_mm(self) -> list:
        """d_left, d_right, d_z of the default air box (mm), relative to the length."""
        return [f * self.L_mm for f in BOX_PER_LENGTH]

    def reference_box_mm(self, scale: float = 1.0) -> list:
        """model.md's reference box (L, L, 1.5 L) times ``scale`` (mm)."""
        return [scale * f * self.L_mm for f in REFERENCE_BOX_PER_LENGTH]


def beam_of(cfg) -> Beam:
    """The Beam of a validated config dict (``length``, ``thickness`` in mm; the mesh lines of
    its ``remanence`` segments and ``region`` boxes, if any)."""
    L_mm = cfg.get("length", LENGTH_MM)
    a_mm = cfg.get("thickness", THICKNESS_MM)
    xs, zs = set(), set()
    for seg in cfg.get("remanence") or ():
        xs.update(seg["x_mm"])
    for reg in cfg.get("region") or ():
        xs.update(reg.get("x_mm", ()))       # a user mesh's regions are its groups
        zs.update(reg.get("z_mm", ()))
    tol = 1e-9 * L_mm
    x_lines = tuple(sorted(x for x in xs if tol < x < L_mm - tol))
    z_lines = tuple(sorted(z for z in zs if -a_mm / 2 + tol < z < a_mm / 2 - tol and abs(z) > tol))
    return Beam(L_m=L_mm * 1e-3, a_m=a_mm * 1e-3, x_lines_mm=x_lines, z_lines_mm=z_lines)


def direction(angle_deg: float) -> tuple:
    """Unit vector (cos, sin) of an angle in degrees from +x towards +z; exact at multiples of
    90 degrees (so the default vertical field is exactly (0, 1), as before angles existed)."""
    q, r = divmod(float(angle_deg), 90.0)
    if r == 0.0:
        return ((1.0, 0.0), (0.0, 1.0), (-1.0, 0.0), (0.0, -1.0))[int(q) % 4]
    t = math.radians(angle_deg)
    return (math.cos(t), math.sin(t))
