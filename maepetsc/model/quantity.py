"""Numbers with units at the boundary (command line, TOML files): fields and lengths.

A field is a number in A/m or a number with one of the units of ``FIELD_UNITS``; a flux
density (T, mT) means mu0 H, so ``-50mT`` is H0 = -0.05 / mu0 = -39789 A/m. A length is a
number in mm or a number with one of ``LENGTH_UNITS_MM``. A bare field with
0 < |H| < ``TINY_A_PER_M`` is almost certainly kA/m written as A/m and is refused where the
caller asks for it (the applied field, the remanence), with the hint of the fit's CSV reader.

    >>> field_A_per_m("-40kA/m"), field_A_per_m(-40000), length_mm("0.5mm"), length_mm("1e-3 m")
    (-40000.0, -40000.0, 0.5, 1.0)
"""
from __future__ import annotations

import math
import re

from maepetsc.model.materials import MU0

FIELD_UNITS = {"A/m": 1.0, "kA/m": 1e3, "MA/m": 1e6, "T": 1.0 / MU0, "mT": 1e-3 / MU0}
LENGTH_UNITS_MM = {"mm": 1.0, "m": 1e3, "cm": 10.0, "um": 1e-3}
TINY_A_PER_M = 100.0
TINY_HINT = "the field is in A/m (40 kA/m = 40000), not kA/m"
_QUANTITY = re.compile(r"^\s*([+-]?(?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d+)?)\s*([^\d\s].*?)?\s*$")


class TinyFieldError(ValueError):
    """A bare field 0 < |H| < 100 A/m: kA/m written as A/m."""


def looks_like_value(token: str) -> bool:
    """Whether a command-line token is a (possibly negative) number, with or without a unit."""
    return bool(re.match(r"^[+-]?(\d|\.\d)", token)) or _is_float(token)


def _is_float(s: str) -> bool:
    try:
        float(s)
        return True
    except ValueError:
        return False


def _split(value, units: dict, what: str, example: str) -> tuple[float, str | None]:
    """(number, unit or None) of a number or a string 'NUMBER[UNIT]'; ValueError otherwise."""
    if isinstance(value, bool) or not isinstance(value, (int, float, str)):
        raise ValueError(f"expected a number or a {what} with its unit, e.g. {example}")
    if not isinstance(value, str):
        return float(value), None
    if _is_float(value):                       # also 'inf', 'nan': refused by the callers' range checks
        return float(value), None
    m = _QUANTITY.match(value)
    if not m:
        raise ValueError(f"expected a number or a {what} with its unit, e.g. {example}")
    unit = m.group(2)
    if unit is not None and unit not in units:
        raise ValueError(f"unknown unit {unit!r} for a {what} (allowed: {', '.join(units)})")
    return float(m.group(1)), unit


def field_A_per_m(value, refuse_tiny: bool = False) -> float:
    """A field in A/m from a number (A/m) or 'NUMBER UNIT' (kA/m, MA/m, A/m; T, mT as mu0 H).

    With ``refuse_tiny`` a bare number with 0 < |H| < 100 A/m raises ValueError (kA/m mix-up).
    """
    x, unit = _split(value, FIELD_UNITS, "field", "-40kA/m or -50mT")
    if unit is None:
        if refuse_tiny and 0 < abs(x) < TINY_A_PER_M:
            raise TinyFieldError(f"{x:g} A/m is tiny: {TINY_HINT}; or give the unit, e.g. {x:g}kA/m")
        return x
    return x * FIELD_UNITS[unit]


def length_mm(value) -> float:
    """A length in mm from a number (mm) or 'NUMBER UNIT' (mm, m, cm, um)."""
    x, unit = _split(value, LENGTH_UNITS_MM, "length", "0.5mm")
    return x if unit is None else x * LENGTH_UNITS_MM[unit]


def parse(value, kind: str, refuse_tiny: bool = False) -> float:
    """``kind`` 'field' (A/m) or 'length' (mm): see :func:`field_A_per_m`, :func:`length_mm`."""
    if kind == "field":
        v = field_A_per_m(value, refuse_tiny)
    elif kind == "length":
        v = length_mm(value)
    else:
        raise AssertionError(kind)
    if not math.isfinite(v):
        raise ValueError("must be finite")
    return v
