"""Fixed magnetic bodies (permanent magnets, soft pole pieces): TOML ``[[magnet]]`` tables.

A magnet is a rigid, fixed part of the air (u = 0 on all its nodes, so the mesh motion of the
extension air model is fixed there too) with its own remanence ``Mr_A_per_m (cos, sin)(angle_deg)``
(degrees from +x towards +z; it does not turn: the body does not move) and susceptibility ``chi0``:
its energy density is the beam's magnetic one at F = I, ``-1/2 (1 + chi0) |H|^2 - m0.H``
(model.md). Built-in magnets are rectangles ``center_mm = [x, z]``, ``size_mm = [w, h]``,
meshed in the air as their own physical groups ``magnet_0``, ``magnet_1``, ...; with a user
mesh (``--mesh``) a magnet names its surface group instead (``group = "N52"``). In 3D a built-in
magnet is the box of its rectangle times ``[-w/2, w/2]`` in y, ``width_mm = w`` (default: the
beam's width; 3D only).

Validation (:func:`check_magnets`) raises ``error`` (the config's ConfigError) with one line
naming the table and key; the geometric checks need the beam, the box or Kelvin radius.
"""
from __future__ import annotations

import math

import numpy as np

from maepetsc.model.geometry import direction
from maepetsc.model.regions import _finite, _tables      # the [[...]] tables' shared checks

MAGNET_KEYS = ("center_mm", "size_mm", "width_mm", "group", "Mr_A_per_m", "angle_deg", "chi0")
RESERVED_GROUPS = ("beam", "air", "outer")


def group_name(i: int) -> str:
    """Physical group of the built-in magnet i in generated meshes and ``--write-mesh`` files."""
    return f"magnet_{i}"


def _pair(error, where, name, v, what) -> list:
    if not isinstance(v, (list, tuple)) or len(v) != 2:
        raise error(f"{where}.{name} = {v!r}: expected {what} in mm")
    return [_finite(error, where, name, x) for x in v]


def _rect(m) -> tuple:
    """(x0, z0, x1, z1) of a built-in magnet (mm)."""
    (x, z), (w, h) = m["center_mm"], m["size_mm"]
    return (x - w / 2, z - h / 2, x + w / 2, z + h / 2)


def _touch(r, s) -> bool:
    """The closed rectangles r, s (x0, z0, x1, z1) intersect (overlap or share a boundary point)."""
    return min(r[2], s[2]) >= max(r[0], s[0]) and min(r[3], s[3]) >= max(r[1], s[1])


def check_magnets(value, L_mm: float, a_mm: float, user_mesh: bool, box_mm=None, radius_mm=None,
                  error=ValueError) -> list | None:
    """Normalised ``[[magnet]]`` tables or None.

    Each has ``Mr_A_per_m`` (>= 0, default 0; a field with a unit such as ``"300kA/m"`` is read
    as the solve keys are), ``angle_deg`` (default 0; or with a unit, ``"1.57rad"``), ``chi0``
    (>= 0, default 0), and either
    ``center_mm``/``size_mm`` (generated mesh: inside the box ``box_mm`` = d_left, d_right, d_z or,
    with ``radius_mm``, inside the Kelvin disc about (L/2, 0); not touching the beam or another
    magnet) or ``group`` (user mesh: a surface group other than beam, beam_N, air).
    """
    if value is None:
        return None
    out = []
    for where, t in _tables(error, "magnet", value, MAGNET_KEYS, "center_mm, size_mm, Mr_A_per_m, angle_deg"):
        m = {"angle_deg": _finite(error, where, "angle_deg", t.get("angle_deg", 0.0)),
             "chi0": _finite(error, where, "chi0", t.get("chi0", 0.0))}
        m["Mr_A_per_m"] = _finite(error, where, "Mr_A_per_m", t.get("Mr_A_per_m", 0.0))
        if m["Mr_A_per_m"] < 0:
            raise error(f"{where}.Mr_A_per_m = {t['Mr_A_per_m']!r}: must be >= 0 A/m (angle_deg sets the direction)")
        if m["chi0"] < 0:
            raise error(f"{where}.chi0 = {t['chi0']!r}: must be >= 0")
        if user_mesh:
            if "center_mm" in t or "size_mm" in t or "width_mm" in t:
                raise error(f"{where}: with a user mesh (mesh = FILE) a magnet is a group of the mesh "
                            "(group = \"NAME\"); center_mm/size_mm are not used")
            g = t.get("group")
            if not isinstance(g, str) or not g:
                raise error(f"{where}: with a user mesh a magnet names its surface group (group = \"NAME\")")
            if g in RESERVED_GROUPS or g.startswith("beam_"):
                raise error(f"{where}.group = {g!r}: that group is the beam, the air or the outer boundary")
            if any(o["group"] == g for o in out):
                raise error(f"{where}.group = {g!r}: named by two magnets")
            m["group"] = g
        else:
            if "group" in t:
                raise error(f"{where}.group = {t['group']!r}: groups name parts of a user mesh (mesh = FILE); "
                            "for the generated mesh give center_mm and size_mm")
            for k in ("center_mm", "size_mm"):
                if k not in t:
                    raise error(f"{where}: {k} is missing (center_mm = [x, z], size_mm = [width, height], mm)")
            m["center_mm"] = _pair(error, where, "center_mm", t["center_mm"], "[x, z]")
            m["size_mm"] = _pair(error, where, "size_mm", t["size_mm"], "[width, height]")
            if min(m["size_mm"]) <= 0:
                raise error(f"{where}.size_mm = {t['size_mm']!r}: width and height must be > 0")
            if "width_mm" in t:
                m["width_mm"] = _finite(error, where, "width_mm", t["width_mm"])
                if m["width_mm"] <= 0:
                    raise error(f"{where}.width_mm = {t['width_mm']!r}: must be > 0 (the extent in y, 3D)")
            _check_place(error, where, m, out, L_mm, a_mm, box_mm, radius_mm)
        out.append(m)
    return out


def _check_place(error, where, m, others, L_mm, a_mm, box_mm, radius_mm) -> None:
    r = _rect(m)
    desc = f"[{r[0]:g}, {r[2]:g}] x [{r[1]:g}, {r[3]:g}] mm"
    if _touch(r, (0.0, -a_mm / 2, L_mm, a_mm / 2)):
        raise error(f"{where} ({desc}) touches or overlaps the beam [0, {L_mm:g}] x [{-a_mm / 2:g}, {a_mm / 2:g}] mm")
    for j, o in enumerate(others):
        if _touch(r, _rect(o)):
            raise error(f"{where} ({desc}) touches or overlaps magnet[{j}]")
    if radius_mm is not None:
        far = max(math.hypot(x - L_mm / 2, z) for x in (r[0], r[2]) for z in (r[1], r[3]))
        if far >= radius_mm:
            raise error(f"{where} ({desc}) is not inside the Kelvin disc of radius {radius_mm:g} mm about "
                        f"({L_mm / 2:g}, 0) mm (its farthest corner is {far:.4g} mm from the centre)")
    elif box_mm is not None:
        dl, dr, dz = box_mm
        if r[0] <= -dl or r[2] >= L_mm + dr or r[1] <= -dz or r[3] >= dz:
            raise error(f"{where} ({desc}) is not inside the air box [{-dl:g}, {L_mm + dr:g}] x [{-dz:g}, {dz:g}] mm")


def farthest_corner_mm(magnets, L_mm: float) -> float:
    """Largest distance (mm) of a built-in magnet's corner from the beam's centre (L/2, 0); 0 without."""
    return max((math.hypot(x - L_mm / 2, z) for m in magnets or () if "center_mm" in m
                for r in (_rect(m),) for x in (r[0], r[2]) for z in (r[1], r[3])), default=0.0)


def rectangles_m(magnets) -> list:
    """(x0, z0, x1, z1) in metres of the built-in magnets (the mesh generator's input)."""
    return [tuple(v * 1e-3 for v in _rect(m)) for m in magnets or () if "center_mm" in m]


def widths_m(magnets, default_mm: float) -> list:
    """The y extents (m) of the built-in magnets in 3D: ``width_mm``, else ``default_mm``."""
    return [1e-3 * (m.get("width_mm") or default_mm) for m in magnets or () if "center_mm" in m]


def remanence_A_per_m(magnets, factor: float = 1.0) -> np.ndarray:
    """(n, 2) remanence vectors (A/m) of the magnets, times ``factor`` (the load stage's ramp)."""
    return np.array([[factor * m["Mr_A_per_m"] * c for c in direction(m["angle_deg"])] for m in magnets or ()],
                    dtype=float).reshape(-1, 2)


def group_names(magnets) -> list:
    """The mesh groups of the magnets, in table order (built-in: magnet_0, ...)."""
    return [m.get("group") or group_name(i) for i, m in enumerate(magnets or ())]
