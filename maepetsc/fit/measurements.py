"""Measured top-surface profiles: the CSV format and its reader.

Format (one measured point per row; UTF-8, comma separated)::

    # any number of comment lines starting with '#', anywhere
    sample,H0_A_per_m,x_mm,z_top_mm
    2,-40000,0.5,2.43
    2,-40000,1.0,2.39
    ...

* ``sample``: the cantilever, 1-4 (model.md / paper table 1, which fixes phi_MH, phi_MS and the
  density).
* ``H0_A_per_m``: the applied field in A/m (along +z, up, or the run's ``H0_angle``): ``-40000``,
  not ``-40`` (kA/m).
* ``x_mm``: horizontal position of the laser spot in mm, from the clamp (the support face is
  x = 0, the beam points to +x).
* ``z_top_mm``: height of the beam's upper surface there, in mm, in the frame of model.md:
  the undeformed upper surface is ``z = a/2`` (2.5 mm for the 5 mm beam), +z is up.

The header names the four columns (any order; the units are part of the names). Repeated
measurements of one sample and field (the paper measured six times) are simply more rows;
points need no order. Every row must have exactly the four values. Anything else is
rejected with a one-line :class:`maepetsc.model.config.ConfigError` naming file, line and column.
"""
from __future__ import annotations

import csv
import math
from dataclasses import dataclass, field

import numpy as np

from maepetsc.model import quantity
from maepetsc.model.config import ConfigError
from maepetsc.model.geometry import Beam
from maepetsc.post.output import atomic_path

COLUMNS = ("sample", "H0_A_per_m", "x_mm", "z_top_mm")
HEADER = ",".join(COLUMNS)
SAMPLES = (1, 2, 3, 4)
H0_MAX_A_PER_M = 1e6
H0_MIN_NONZERO = quantity.TINY_A_PER_M  # |H0| below this (but not 0) is a kA/m mix-up


@dataclass
class Measurements:
    """Points grouped by sample and field: ``data[sample][H0] = (x_mm, z_top_mm)`` (sorted by x)."""
    source: str
    data: dict = field(default_factory=dict)

    @property
    def samples(self) -> list:
        return sorted(self.data)

    def fields(self, sample) -> list:
        return sorted(self.data[sample])

    def points(self, sample, H0):
        return self.data[sample][H0]

    def n_points(self, sample=None) -> int:
        ss = self.samples if sample is None else [sample]
        return sum(len(self.data[s][h][0]) for s in ss for h in self.data[s])

    def rows(self):
        for s in self.samples:
            for h in self.fields(s):
                x, z = self.data[s][h]
                for xi, zi in zip(x, z):
                    yield s, h, float(xi), float(zi)

    def subset(self, samples) -> "Measurements":
        return Measurements(self.source, {s: self.data[s] for s in samples})


def _number(path, lineno, col, text):
    try:
        v = float(text)
    except ValueError:
        raise ConfigError(f"{path}:{lineno}: column {col}: {text.strip()!r} is not a number") from None
    if not math.isfinite(v):
        raise ConfigError(f"{path}:{lineno}: column {col}: {text.strip()!r} is not finite")
    return v


def read_csv(path: str, beam: Beam = Beam()) -> Measurements:
    """Read and check a measurement file (see the module doc) of ``beam``; raises ConfigError."""
    L_MM, A_MM = beam.L_mm, beam.a_mm
    X_RANGE_MM = (-A_MM, L_MM + A_MM)      # the laser sees the beam only
    Z_LIMIT_MM = L_MM + A_MM
    try:
        with open(path, newline="", encoding="utf-8") as f:
            lines = f.read().splitlines()
    except FileNotFoundError:
        raise ConfigError(f"measurement file {path!r} not found") from None
    except (OSError, UnicodeDecodeError) as e:
        raise ConfigError(f"measurement file {path!r} cannot be read: {e}") from None
    header = None
    cols = {}
    raw = {}
    for lineno, line in enumerate(lines, start=1):
        if not line.strip() or line.lstrip().startswith("#"):
            continue
        cells = next(csv.reader([line]))
        if header is None:
            header = [c.strip() for c in cells]
            unknown = [c for c in header if c not in COLUMNS]
            if unknown:
                raise ConfigError(f"{path}:{lineno}: unknown column {unknown[0]!r} in the header "
                                  f"(expected the columns {HEADER})")
            dup = [c for c in COLUMNS if header.count(c) > 1]
            if dup:
                raise ConfigError(f"{path}:{lineno}: column {dup[0]!r} appears twice in the header")
            missing = [c for c in COLUMNS if c not in header]
            if missing:
                raise ConfigError(f"{path}:{lineno}: the header lacks the column {missing[0]!r} "
                                  f"(expected {HEADER})")
            cols = {c: header.index(c) for c in COLUMNS}
            continue
        if len(cells) != len(header):
            raise ConfigError(f"{path}:{lineno}: {len(cells)} values, expected {len(header)} ({HEADER})")
        v = {c: _number(path, lineno, c, cells[i]) for c, i in cols.items()}
        s = v["sample"]
        if s != int(s) or int(s) not in SAMPLES:
            raise ConfigError(f"{path}:{lineno}: column sample: {cells[cols['sample']].strip()!r} is not one "
                              f"of the samples 1, 2, 3, 4")
        h = v["H0_A_per_m"]
        if abs(h) > H0_MAX_A_PER_M:
            raise ConfigError(f"{path}:{lineno}: column H0_A_per_m: {h:g} A/m is beyond {H0_MAX_A_PER_M:g} A/m")
        if 0 < abs(h) < H0_MIN_NONZERO:
            raise ConfigError(f"{path}:{lineno}: column H0_A_per_m: {h:g} A/m is tiny: {quantity.TINY_HINT}")
        x, z = v["x_mm"], v["z_top_mm"]
        if not X_RANGE_MM[0] <= x <= X_RANGE_MM[1]:
            raise ConfigError(f"{path}:{lineno}: column x_mm: {x:g} mm is outside the beam's range "
                              f"[{X_RANGE_MM[0]:g}, {X_RANGE_MM[1]:g}] mm (L = {L_MM:g} mm from the clamp)")
        if abs(z) > Z_LIMIT_MM:
            raise ConfigError(f"{path}:{lineno}: column z_top_mm: {z:g} mm cannot be reached by a beam of "
                              f"length {L_MM:g} mm (|z| <= {Z_LIMIT_MM:g} mm)")
        raw.setdefault(int(s), {}).setdefault(round(h, 6) + 0.0, []).append((x, z))
    if header is None:
        raise ConfigError(f"measurement file {path!r} is empty (expected the header {HEADER})")
    if not raw:
        raise ConfigError(f"measurement file {path!r} has a header but no data rows")
    data = {}
    for s, per in raw.items():
        data[s] = {}
        for h, pts in per.items():
            a = np.array(pts, dtype=float)
            o = np.argsort(a[:, 0], kind="stable")
            data[s][h] = (a[o, 0], a[o, 1])
    return Measurements(source=str(path), data=data)


def write_csv(path: str, rows, comments=()) -> None:
    """Write rows ``(sample, H0_A_per_m, x_mm, z_top_mm)`` in the format above (atomically)."""
    with atomic_path(path) as tmp:
        with open(tmp, "w", newline="", encoding="utf-8") as f:
            for c in comments:
                f.write(f"# {c}\n")
            f.write(HEADER + "\n")
            for s, h, x, z in rows:
                f.write(f"{int(s)},{h:.6g},{x:.6f},{z:.6f}\n")
