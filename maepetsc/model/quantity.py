"""Numbers with units at the boundary (command line, TOML files): fields and magnetisations,
lengths, stresses, densities and angles.

A value is a bare number in its kind's base unit (``BASE``: A/m, mm, Pa, kg/m^3, degrees) or
a number with one of its kind's units (``UNITS``); a flux density (T, mT) means mu0 H, so
``-50mT`` is H0 = -0.05 / mu0 = -39789 A/m. A bare value below a plausible size is almost
certainly written in a larger unit (kA/m as A/m, MPa as Pa, g/cm^3 as kg/m^3) and is refused
where the caller gives that size (``tiny``; the applied field and the remanence: 100 A/m, the
fit's CSV reader's rule), naming the likely unit; the same number with its unit insists. A
bare angle that a radian would give (not a whole number of degrees, 0 < |x| <= 2 pi) is
refused likewise, and every angle beyond +-360 degrees. A parsed value is a :class:`Checked`
float: parsed again (a validated configuration validated again, e.g. by ``cfg.replace``) it is
taken as it is, so that a small value given with its unit stays accepted.

    >>> field_A_per_m("-40kA/m"), field_A_per_m(-40000), length_mm("0.5mm"), length_mm("1e-3 m")
    (-40000.0, -40000.0, 0.5, 1.0)
    >>> parse("1.7MPa", "stress"), parse("1.6g/cm3", "density"), round(parse("0.5rad", "angle"), 4)
    (1700000.0, 1600.0, 28.6479)
"""
from __future__ import annotations

import math
import re

from maepetsc.model.materials import MU0

FIELD_UNITS = {"A/m": 1.0, "kA/m": 1e3, "MA/m": 1e6, "T": 1.0 / MU0, "mT": 1e-3 / MU0}
LENGTH_UNITS_MM = {"mm": 1.0, "m": 1e3, "cm": 10.0, "um": 1e-3}
STRESS_UNITS_PA = {"Pa": 1.0, "kPa": 1e3, "MPa": 1e6, "GPa": 1e9}
DENSITY_UNITS = {"kg/m3": 1.0, "kg/m^3": 1.0, "g/cm3": 1e3, "g/cm^3": 1e3}
ANGLE_UNITS_DEG = {"deg": 1.0, "rad": 180.0 / math.pi}
UNITS = {"field": FIELD_UNITS, "length": LENGTH_UNITS_MM, "stress": STRESS_UNITS_PA, "density": DENSITY_UNITS,
         "angle": ANGLE_UNITS_DEG}
BASE = {"field": "A/m", "length": "mm", "stress": "Pa", "density": "kg/m^3", "angle": "deg"}
EXAMPLES = {"field": "-40kA/m or -50mT", "length": "0.5mm", "stress": "1.7MPa", "density": "1600kg/m3",
            "angle": "45deg or 0.785rad"}
# the larger unit a tiny bare value was likely meant in: (unit, factor to the base unit)
LIKELY = {"field": ("kA/m", 1e3), "density": ("g/cm^3", 1e3)}
TINY_A_PER_M = 100.0
# keys (the top level's and the [[region]], [[remanence]], [[magnet]] tables') whose bare value
# below the bound (base unit; 0 excepted) is refused as written in a larger unit: (bound, what)
TINY_REFUSED = {"H0": (TINY_A_PER_M, ""), "Mr": (TINY_A_PER_M, ""), "Mr_A_per_m": (TINY_A_PER_M, ""),
                "Ms": (1e4, " for a saturation magnetisation"), "G": (1e3, " for a shear modulus"),
                "rho": (100.0, " for a density")}
TINY_HINT = "the field is in A/m (40 kA/m = 40000), not kA/m"
ANGLE_MAX_DEG = 360.0
_QUANTITY = re.compile(r"^\s*([+-]?(?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d+)?)\s*([^\d\s].*?)?\s*$")


class Checked(float):
    """A value in its kind's base unit that :func:`parse` accepted (a float in every use)."""

    __slots__ = ()


class TinyFieldError(ValueError):
    """A bare value below its plausible size (e.g. a field 0 < |H| < 100 A/m: kA/m written as A/m)."""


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
    """(number, unit or None) of a number or a string 'NUMBER[UNIT]' (``what``: 'a field'); ValueError otherwise."""
    if isinstance(value, bool) or not isinstance(value, (int, float, str)):
        raise ValueError(f"expected a number or {what} with its unit, e.g. {example}")
    if not isinstance(value, str):
        return float(value), None
    if _is_float(value):                       # also 'inf', 'nan': refused by the callers' range checks
        return float(value), None
    m = _QUANTITY.match(value)
    if not m:
        raise ValueError(f"expected a number or {what} with its unit, e.g. {example}")
    unit = m.group(2)
    if unit is not None and unit not in units:
        raise ValueError(f"unknown unit {unit!r} for {what} (allowed: {', '.join(units)})")
    return float(m.group(1)), unit


def field_A_per_m(value, refuse_tiny: bool = False) -> float:
    """A field in A/m from a number (A/m) or 'NUMBER UNIT' (kA/m, MA/m, A/m; T, mT as mu0 H).

    With ``refuse_tiny`` a bare number with 0 < |H| < 100 A/m raises ValueError (kA/m mix-up).
    """
    return parse(value, "field", refuse_tiny)


def length_mm(value) -> float:
    """A length in mm from a number (mm) or 'NUMBER UNIT' (mm, m, cm, um)."""
    return parse(value, "length")


def _tiny(kind: str, x: float, tiny: float, what: str) -> str:
    """The message of a bare value below its plausible size ``tiny``: the likely unit, the fix."""
    base = BASE[kind]
    if kind == "field" and tiny == TINY_A_PER_M:
        return f"{x:g} A/m is tiny: {TINY_HINT}; or give the unit, e.g. {x:g}kA/m ({x:g}A/m to insist)"
    if kind == "stress":        # elastomers: 0.1-20 MPa (the samples' G: 0.4-1.7 MPa); softer gels in kPa
        unit, factor = ("MPa", 1e6) if abs(x) < 20 else ("kPa", 1e3)
    else:
        unit, factor = LIKELY[kind]
    return (f"{x:g} {base} is tiny{what} (below {tiny:g} {base}): it is in {base} ({x:g} {unit} = {x * factor:g}), "
            f"not {unit}; or give the unit, e.g. {x:g}{unit.replace('^', '')} ({x:g}{base.replace('^', '')} to insist)")


def _angle(x: float, unit: str | None) -> float:
    """An angle in degrees, refused beyond +-360 and, bare, where a radian would give it."""
    deg = x if unit is None else x * ANGLE_UNITS_DEG[unit]
    if unit is None and 0 < abs(x) <= 2 * math.pi + 1e-3 and x != round(x):
        raise TinyFieldError(f"{x:g} looks like radians ({x:g} rad = {math.degrees(x):.4g} deg): angles are in "
                             f"degrees; give {math.degrees(x):.4g} or {x:g}rad, or {x:g}deg to insist")
    if abs(deg) > ANGLE_MAX_DEG:
        raise ValueError(f"{deg:g} deg is outside [-{ANGLE_MAX_DEG:g}, {ANGLE_MAX_DEG:g}] degrees (angles are in "
                         f"degrees: {deg:g} deg is {math.remainder(deg, 360.0):g} deg)")
    return deg


def parse(value, kind: str, refuse_tiny: bool = False, tiny: float | None = None, what: str = "",
          signed: bool = True) -> float:
    """A value of ``kind`` ('field' A/m, 'length' mm, 'stress' Pa, 'density' kg/m^3, 'angle'
    degrees) from a number in the base unit or 'NUMBER UNIT'. With ``refuse_tiny`` a bare
    number with 0 < |x| < ``tiny`` (default 100 A/m for fields; 0 < x < ``tiny`` unless
    ``signed``: a quantity that must not be negative meets its own check) raises
    :class:`TinyFieldError` (``what`` names the quantity in its message, e.g. ' for a shear
    modulus'). Angles are always checked (:func:`_angle`). ValueError otherwise."""
    if kind not in UNITS:
        raise AssertionError(kind)
    if isinstance(value, Checked):
        return value
    x, unit = _split(value, UNITS[kind], ("an " if kind == "angle" else "a ") + kind, EXAMPLES[kind])
    if not math.isfinite(x):
        raise ValueError("must be finite")
    if kind == "angle":
        return Checked(_angle(x, unit))
    if unit is None:
        limit = TINY_A_PER_M if tiny is None else tiny
        if refuse_tiny and 0 < (abs(x) if signed else x) < limit:
            raise TinyFieldError(_tiny(kind, x, limit, what))
        return Checked(x)
    v = x * UNITS[kind][unit]
    if not math.isfinite(v):
        raise ValueError("must be finite")
    return Checked(v)
