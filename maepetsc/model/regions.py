"""Programmed remanence and material regions of the beam: TOML tables to per-cell values.

``[[remanence]]`` segments (``x_mm = [x0, x1]``, ``angle_deg``, optional ``Mr`` in A/m) tile
the beam ``[0, L]`` along its length: the remanence of a cell is ``Mr (cos, sin)(angle)`` in
the reference configuration (degrees from +x towards +z), rotated with the material by R(F)
as in model.md. Without segments every cell has ``Mr_angle`` and its material's ``Mr``.

``[[region]]`` tables give a part of the beam its own material: a box ``x_mm = [x0, x1]``,
``z_mm = [z0, z1]`` (defaults: the whole length / thickness; z from the mid line, the beam is
``[-a/2, a/2]``) or, with a user mesh, a physical group ``group = "beam_2"``; and a ``sample``
(1-4, with ``params``) and/or explicit ``G``, ``kappa``, ``chi0``, ``Mr``, ``rho``, and optionally
its own elastic ``law`` with that law's shape parameters (``C01``; ``C20``, ``C30``; ``Jm``: the
units of the top-level keys; without ``law`` a region has the run's law and shape parameters).
Cells in no region have the run's material (``sample`` and its overrides). Segment and region boundaries
are mesh lines of a generated mesh (:func:`maepetsc.model.geometry.beam_of`), so a cell is
classified by its centroid exactly.

Lengths, fields, moduli, densities and angles take the units of :mod:`maepetsc.model.quantity`
(``x_mm = ["0mm", "3cm"]``, ``Mr = "30kA/m"``, ``G = "1.7MPa"``, ``rho = "1.6g/cm3"``,
``angle_deg = "3.1416rad"``), and a bare value that looks like another unit is refused as the top
level's keys are (``TINY`` below, radians).

Validation (:func:`check_remanence`, :func:`check_regions`) raises
:class:`maepetsc.model.config.ConfigError`-compatible ``ValueError`` subclasses via the
``error`` argument, one line naming the table and key.
"""
from __future__ import annotations

import difflib
import math

import numpy as np

from kernels.constants import LAW_NAMES, LAW_PARAMS
from maepetsc.model import materials, quantity
from maepetsc.model.geometry import direction
from maepetsc.model.options import ElasticLaw

REMANENCE_KEYS = ("x_mm", "angle_deg", "Mr")
MATERIAL_KEYS = ("G", "kappa", "chi0", "Mr", "rho")
# a region's own elastic law and its shape parameters (kernels.constants.LAW_PARAMS)
LAW_OF = {name: names for name, names in zip(LAW_NAMES, LAW_PARAMS)}
SHAPE_KEYS = tuple(k for names in LAW_PARAMS for k in names)
REGION_KEYS = ("x_mm", "z_mm", "group", "sample", "params") + MATERIAL_KEYS + ("law",) + SHAPE_KEYS
# the kind of quantity (model/quantity.py) of the tables' keys, and the bound below which a bare
# positive value is refused as written in a larger unit (the top level's rule, model/keys.py
# TINY_REFUSED; negative values meet the tables' own checks)
KINDS = {"x_mm": "length", "z_mm": "length", "center_mm": "length", "size_mm": "length", "angle_deg": "angle",
         "Mr": "field", "Mr_A_per_m": "field", "G": "stress", "rho": "density", "C01": "stress", "C20": "stress",
         "C30": "stress"}
TINY = quantity.TINY_REFUSED


def _finite(error, where, name, v):
    """A number of a table's key ``name``: a finite number, or for the keys of ``KINDS`` a value
    with its unit (in the key's base unit), bare values refused where ``TINY`` says."""
    if not isinstance(v, str) or name not in KINDS:
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
            raise error(f"{where}.{name} = {v!r}: expected a finite number")
        if name not in KINDS:
            return float(v)
    tiny, what = TINY.get(name, (None, ""))
    try:
        return quantity.parse(v, KINDS[name], refuse_tiny=tiny is not None, tiny=tiny, what=what, signed=False)
    except ValueError as e:
        raise error(f"{where}.{name} = {v!r}: {e}") from None


def _interval(error, where, name, v, lo, hi, unit="mm"):
    if not isinstance(v, (list, tuple)) or len(v) != 2:
        raise error(f"{where}.{name} = {v!r}: expected [start, end] in {unit}")
    a, b = (_finite(error, where, name, x) for x in v)
    tol = 1e-9 * max(1.0, abs(hi - lo))
    if not a < b:
        raise error(f"{where}.{name} = {v!r}: the start must be below the end")
    if a < lo - tol or b > hi + tol:
        raise error(f"{where}.{name} = {v!r}: outside the beam [{lo:g}, {hi:g}] {unit}")
    return [min(max(a, lo), hi), min(max(b, lo), hi)]


def _tables(error, name, value, allowed, hint):
    """(where, table) of an array of TOML tables ``[[name]]`` whose keys are all ``allowed``."""
    if not isinstance(value, list) or not value or not all(isinstance(t, dict) for t in value):
        raise error(f"{name} = {value!r}: expected [[{name}]] tables with {hint}")
    for i, t in enumerate(value):
        where = f"{name}[{i}]"
        for k in t:
            if k not in allowed:
                close = difflib.get_close_matches(k, allowed, n=1, cutoff=0.6)
                hint = f"did you mean {close[0]!r}?" if close else f"allowed: {', '.join(allowed)}"
                raise error(f"unknown key {where}.{k} ({hint})")
        yield where, t


def check_remanence(value, L_mm: float, Mr_angle: float, error=ValueError) -> list | None:
    """Normalised ``[[remanence]]`` segments (sorted by x; ``angle_deg`` defaults to
    ``Mr_angle``, ``Mr`` to None = the material's) or None; they must tile [0, L]."""
    if value is None:
        return None
    segs = []
    for where, s in _tables(error, "remanence", value, REMANENCE_KEYS, "x_mm = [x0, x1], angle_deg"):
        if "x_mm" not in s:
            raise error(f"{where}: x_mm = [x0, x1] is missing")
        seg = {"x_mm": _interval(error, where, "x_mm", s["x_mm"], 0.0, L_mm),
               "angle_deg": _finite(error, where, "angle_deg", s.get("angle_deg", Mr_angle)), "Mr": None}
        if s.get("Mr") is not None:
            seg["Mr"] = _finite(error, where, "Mr", s["Mr"])
            if seg["Mr"] < 0:
                raise error(f"{where}.Mr = {s['Mr']!r}: must be >= 0 A/m (the angle sets the direction)")
        segs.append(seg)
    segs.sort(key=lambda s: s["x_mm"][0])
    tol = 1e-9 * L_mm
    if segs[0]["x_mm"][0] > tol:
        raise error(f"remanence: the segments leave [0, {segs[0]['x_mm'][0]:g}] mm uncovered "
                    f"(they must tile the beam [0, {L_mm:g}] mm)")
    for a, b in zip(segs, segs[1:]):
        if b["x_mm"][0] < a["x_mm"][1] - tol:
            raise error(f"remanence: the segments {a['x_mm']} and {b['x_mm']} mm overlap")
        if b["x_mm"][0] > a["x_mm"][1] + tol:
            raise error(f"remanence: the segments leave a gap ({a['x_mm'][1]:g}, {b['x_mm'][0]:g}) mm")
        b["x_mm"][0] = a["x_mm"][1]
    if segs[-1]["x_mm"][1] < L_mm - tol:
        raise error(f"remanence: the segments leave [{segs[-1]['x_mm'][1]:g}, {L_mm:g}] mm uncovered "
                    f"(they must tile the beam [0, {L_mm:g}] mm)")
    return segs


def check_regions(value, L_mm: float, a_mm: float, user_mesh: bool, error=ValueError) -> list | None:
    """Normalised ``[[region]]`` tables or None: boxes inside the beam that do not overlap
    (generated mesh) or distinct ``group`` names (user mesh); each with a material."""
    if value is None:
        return None
    out = []
    for where, r in _tables(error, "region", value, REGION_KEYS, "x_mm, z_mm and a sample or parameters"):
        if "sample" not in r and not any(k in r for k in MATERIAL_KEYS + ("law",) + SHAPE_KEYS):
            raise error(f"{where}: no material (give a sample = 1-4 and/or {', '.join(MATERIAL_KEYS)}, law)")
        reg = {"sample": r.get("sample"), "params": r.get("params")}
        if reg["sample"] is not None and (isinstance(reg["sample"], bool) or reg["sample"] not in materials.SAMPLES):
            raise error(f"{where}.sample = {reg['sample']!r}: allowed are 1, 2, 3, 4")
        if reg["params"] is not None:
            if reg["sample"] is None:
                raise error(f"{where}.params = {reg['params']!r}: needs a sample")
            if reg["params"] not in ("formula", "fitted"):
                raise error(f"{where}.params = {reg['params']!r}: allowed are 'formula', 'fitted'")
            if reg["params"] == "fitted" and reg["sample"] not in materials.FITTED:
                raise error(f"{where}.params = 'fitted' exists for sample 4 only")
        for k in MATERIAL_KEYS:
            if k in r:
                v = _finite(error, where, k, r[k])
                if (k in ("G", "kappa", "rho") and v <= 0) or v < 0:
                    raise error(f"{where}.{k} = {r[k]!r}: must be {'> 0' if k in ('G', 'kappa', 'rho') else '>= 0'}")
                reg[k] = v
        reg.update(_region_law(error, where, r))
        if user_mesh:
            if "group" not in r:
                raise error(f"{where}: with a user mesh a region names its physical group (group = \"beam_2\")")
            if "x_mm" in r or "z_mm" in r:
                raise error(f"{where}: with a user mesh the region is its group; x_mm/z_mm are not used")
            g = r["group"]
            if not isinstance(g, str) or not (g == "beam" or g.startswith("beam_")):
                raise error(f"{where}.group = {g!r}: expected a beam group name 'beam' or 'beam_N'")
            if any(o["group"] == g for o in out):
                raise error(f"{where}.group = {g!r}: named by two regions")
            reg["group"] = g
        else:
            if "group" in r:
                raise error(f"{where}.group = {r['group']!r}: groups name parts of a user mesh (--mesh); "
                            "for the generated mesh give x_mm and z_mm")
            reg["x_mm"] = _interval(error, where, "x_mm", r.get("x_mm", [0.0, L_mm]), 0.0, L_mm)
            reg["z_mm"] = _interval(error, where, "z_mm", r.get("z_mm", [-a_mm / 2, a_mm / 2]), -a_mm / 2, a_mm / 2)
            tol = 1e-9 * L_mm
            for j, o in enumerate(out):
                if (min(reg["x_mm"][1], o["x_mm"][1]) - max(reg["x_mm"][0], o["x_mm"][0]) > tol
                        and min(reg["z_mm"][1], o["z_mm"][1]) - max(reg["z_mm"][0], o["z_mm"][0]) > tol):
                    raise error(f"{where} overlaps region[{j}] ({reg['x_mm']} x {reg['z_mm']} mm and "
                                f"{o['x_mm']} x {o['z_mm']} mm)")
        out.append(reg)
    return out


def _region_law(error, where, r) -> dict:
    """A region's own ``law`` and its shape parameters (SI), or {} (the run's law): all of that
    law's parameters given and no other law's; their admissibility needs the region's G and kappa
    (:func:`maepetsc.model.config._check_law`)."""
    shape = [k for k in SHAPE_KEYS if k in r]
    if "law" not in r:
        if shape:
            owner = next(n for n, ks in LAW_OF.items() if shape[0] in ks)
            raise error(f"{where}.{shape[0]} = {r[shape[0]]!r}: a region's shape parameter needs its own law "
                        f"(add {where}.law = {owner!r}; without law the region has the run's law and parameters)")
        return {}
    law = r["law"]
    if law not in LAW_NAMES:
        close = difflib.get_close_matches(str(law), LAW_NAMES, n=1, cutoff=0.6)
        raise error(f"{where}.law = {law!r}: " + (f"did you mean {close[0]!r}?" if close else
                                                   f"allowed are {', '.join(LAW_NAMES)}"))
    own = LAW_OF[law]
    stray = [k for k in shape if k not in own]
    if stray:
        owner = next(n for n, ks in LAW_OF.items() if stray[0] in ks)
        raise error(f"{where}.{stray[0]} = {r[stray[0]]!r} is a parameter of law = {owner!r}, not of "
                    f"{where}.law = {law!r}")
    missing = [k for k in own if k not in r]
    if missing:
        raise error(f"{where}.law = {law!r} needs {' and '.join(own)} "
                    f"({'dimensionless' if missing[0] == 'Jm' else 'Pa'}): {where}.{missing[0]} is not given")
    out = {"law": ElasticLaw(law)}
    for k in own:
        v = r[k]
        if isinstance(v, str) and k in KINDS:       # a modulus with its unit; C20 may be negative
            try:
                v = quantity.parse(v, KINDS[k])
            except ValueError as e:
                raise error(f"{where}.{k} = {r[k]!r}: {e}") from None
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
            raise error(f"{where}.{k} = {r[k]!r}: expected a finite number"
                        + (" (dimensionless)" if k == "Jm" else " (Pa, or with a unit: '50kPa')"))
        out[k] = float(v)
    return out


def group_names_of(regions) -> tuple:
    """The user mesh groups that ``[[region]]`` tables name."""
    return tuple(r["group"] for r in regions or () if "group" in r)


def check_group_names(named, group_names, source: str) -> None:
    """A user mesh's beam groups against the groups the regions name (:func:`group_names_of`):
    every group other than 'beam' has a region, every region's group exists; ValueError (one
    line) otherwise."""
    for g in group_names[1:]:
        if g not in named:
            raise ValueError(f"{source}: mesh group {g!r} has no material (add a [[region]] with group = {g!r})")
    for g in named:
        if g not in group_names:
            raise ValueError(f"region group = {g!r}: {source} has no such group (it has {', '.join(group_names)})")


def region_material(base: dict, reg: dict) -> dict:
    """SI material of a region: its sample's (else the run's ``base``) with its explicit values."""
    m = dict(base) if reg.get("sample") is None else materials.sample_params(
        reg["sample"], reg.get("params") or ("fitted" if reg["sample"] in materials.FITTED else "formula"))
    for k in MATERIAL_KEYS:
        if reg.get(k) is not None:
            m[k] = reg[k]
    if reg.get("law") is not None:          # its own law (else the run's, which a sample's values lack)
        law_keys = {"law": reg["law"], **{k: reg[k] for k in LAW_OF[reg["law"]]}}
    else:
        law_keys = {k: base[k] for k in ("law",) + SHAPE_KEYS if k in base}
    return {k: v for k, v in m.items() if k not in ("law",) + SHAPE_KEYS} | law_keys


def cell_material_index(regions, centroids_mm, beam, group=None, group_names=None) -> np.ndarray:
    """Material of each cell: 0 (the run's material) or 1 + the index of its region.

    ``centroids_mm`` (nc, 2); ``beam`` (nc,) bool; a user mesh passes ``group`` (nc,) int, the
    index of each cell's beam group in ``group_names``.
    """
    idx = np.zeros(len(beam), dtype=np.int64)
    for i, reg in enumerate(regions or ()):
        if "group" in reg:
            if reg["group"] not in (group_names or ()):
                raise ValueError(f"region[{i}].group = {reg['group']!r}: the mesh has no such group "
                                 f"(it has {', '.join(group_names or ())})")
            sel = beam & (group == group_names.index(reg["group"]))
        else:
            x, z = centroids_mm[:, 0], centroids_mm[:, 1]
            sel = beam & (x > reg["x_mm"][0]) & (x < reg["x_mm"][1]) & (z > reg["z_mm"][0]) & (z < reg["z_mm"][1])
        idx[sel] = i + 1
    return idx


class CellRows:
    """Which cells share material and remanence: the rows of the kernels' parameter table.

    Built once per mesh from the config (regions, segments) or a remanence function; the
    row of every cell (``cell_row``, (nc,) int32) stays, while :meth:`row_values` gives the
    rows' materials and remanence vectors for the current materials (they change in a fit).
    The paper's case (no regions, no segments, no function) has one row.

    Args:
        cfg: validated config dict (``region``, ``remanence``, ``Mr_angle``).
        centroids_m: (nc, 2) cell centroids (m); beam: (nc,) bool.
        group, group_names: a user mesh's beam group of every cell and the groups' names.
        function: ``f(x_m, z_m) -> (Mr_x, Mr_z)`` (A/m) at the beam cells' centroids, or None.
    """

    def __init__(self, cfg, centroids_m, beam, group=None, group_names=None, function=None):
        self.cfg, self.function = cfg, function
        self.beam = np.asarray(beam, dtype=bool)
        self.mat = cell_material_index(cfg.get("region"), centroids_m * 1e3, self.beam, group, group_names)
        self.fixed_m0 = None
        if function is not None:
            self.fixed_m0 = cell_remanence(None, 0.0, np.zeros(len(self.beam)), centroids_m, self.beam, function)
            key = np.column_stack([self.mat, self.fixed_m0])
        else:
            seg = np.full(len(self.beam), -1)
            x_mm = centroids_m[:, 0] * 1e3
            for k, sg in enumerate(cfg.get("remanence") or ()):
                seg[self.beam & (x_mm > sg["x_mm"][0]) & (x_mm < sg["x_mm"][1])] = k
            key = np.column_stack([self.mat, seg])
        if function is None and not cfg.get("region") and not cfg.get("remanence"):
            self.cell_row = np.zeros(len(self.beam), dtype=np.int32)
            self.rep = np.zeros(1, dtype=np.int64)
        else:
            _, rep, inv = np.unique(key, axis=0, return_index=True, return_inverse=True)
            self.cell_row = inv.reshape(-1).astype(np.int32)
            self.rep = rep
        self._centroids = np.asarray(centroids_m)[self.rep]

    @property
    def n_rows(self) -> int:
        return len(self.rep)

    def row_values(self, mats: list, Mr_angle: float) -> tuple[np.ndarray, np.ndarray]:
        """(material index (n_rows,), reference remanence (n_rows, 2) in A/m) of the rows for
        the materials ``mats`` (SI dicts; 0 = the run's, 1 + i = region i) and ``Mr_angle``."""
        mi = self.mat[self.rep]
        if self.fixed_m0 is not None:
            return mi, self.fixed_m0[self.rep]
        Mr = np.array([mats[i]["Mr"] for i in mi], dtype=float)
        m0 = cell_remanence(self.cfg.get("remanence"), Mr_angle, Mr, self._centroids,
                            self.beam[self.rep])
        return mi, m0


def cell_remanence(segments, Mr_angle, Mr_cell, centroids_m, beam, function=None) -> np.ndarray:
    """(nc, 2) reference remanence vectors (A/m) of the cells: from ``function(x_m, z_m) ->
    (Mr_x, Mr_z)`` (arrays of the beam cells' centroids) if given, else the segments', else
    ``Mr_cell * (cos, sin)(Mr_angle)``; cells outside the beam (unused) as the last rule."""
    c, s = direction(Mr_angle)
    m = np.stack([Mr_cell * c, Mr_cell * s], axis=1)
    if function is not None:
        xb, zb = centroids_m[beam, 0], centroids_m[beam, 1]
        mx, mz = function(xb, zb)
        m[beam, 0] = np.broadcast_to(np.asarray(mx, dtype=float), xb.shape)
        m[beam, 1] = np.broadcast_to(np.asarray(mz, dtype=float), xb.shape)
        if not np.isfinite(m[beam]).all():
            raise ValueError("the remanence function returned values that are not finite")
    elif segments:
        x_mm = centroids_m[:, 0] * 1e3
        for seg in segments:
            sel = beam & (x_mm > seg["x_mm"][0]) & (x_mm < seg["x_mm"][1])
            c, s = direction(seg["angle_deg"])
            Mr = Mr_cell[sel] if seg["Mr"] is None else seg["Mr"]
            m[sel, 0] = Mr * c
            m[sel, 1] = Mr * s
    return m
