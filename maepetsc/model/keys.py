"""The keys of a run: one schema shared by the command line and TOML files, and how one value is read.

Keys and units (the TOML key is the CLI option without ``--``, ``-`` written ``_``):
lengths of the mesh and box in mm, fields and magnetisations in A/m, moduli in Pa, densities in
kg/m^3, angles in degrees. Each of these may carry a unit instead (``-40kA/m``, ``-50mT`` = mu0 H0,
``0.5mm``, ``1.7MPa``, ``1.6g/cm3``, ``0.785rad``; see :mod:`maepetsc.model.quantity`); a bare value
that looks like another unit (``TINY_REFUSED``, radians) is refused. A whole configuration is
validated by :mod:`maepetsc.model.config`.
"""
from __future__ import annotations

import difflib
import math
import os
import tomllib
from dataclasses import dataclass
from enum import Enum
from typing import Any

from maepetsc.model import geometry, materials, quantity
from maepetsc.model.options import (Air, ElasticLaw, FarField, FieldModel, LinearSolver, MeshUnit, MotionModel, MsLaw, Params,
                                    Symmetry, allowed)


@dataclass(frozen=True)
class Key:
    """One setting of a run: its name (TOML key; ``--name`` on the command line with ``-`` for
    ``_``), type, default, help, and the values it allows (``choices``, or the members of an
    enumerated ``type``), from which the checks and the command line's choices derive."""
    name: str
    type: type
    default: Any
    help: str
    nargs: int | None = None     # list length for list keys
    unit: str | None = None      # 'field' (A/m), 'length' (mm), 'stress' (Pa), 'density' (kg/m^3), 'angle'
    #                              (degrees): also given with a unit (model/quantity.py)
    choices: tuple | None = None  # allowed values of an int key
    shown_default: str | None = None   # the default as --help shows it, where it depends on other keys

    @property
    def enum(self) -> type | None:
        """The options enum of an enumerated key (:mod:`maepetsc.model.options`), else None."""
        return self.type if isinstance(self.type, type) and issubclass(self.type, Enum) else None

    @property
    def allowed(self) -> tuple | None:
        """The allowed values (enum values or ``choices``), or None for any value of the type."""
        return tuple(m.value for m in self.enum) if self.enum else self.choices

    @property
    def annotation(self):
        """The type of the validated value (None where not given and not filled in)."""
        base = list[float] if self.nargs else self.type
        return base | None


# far_field = 'kelvin' without radius: R = 2L, or 1.5 x the farthest magnet corner from (L/2, 0)
# if that is larger (docs/far-field.md: the tip does not depend on R from R = 40 mm on; R = L
# inverted air cells of large tip rotations on coarse meshes)
KELVIN_RADIUS_PER_L, KELVIN_RADIUS_PER_MAGNET = 2.0, 1.5
# 3D (dim = 3): the paper's beam's width and corner radius, the 3D default h_beam
WIDTH_MM, CORNER_RADIUS_MM, H_BEAM_3D_MM, U_DEGREE_3D = 10.0, 2.0, 2.0, 2

SOLVE_KEYS = [
    Key("sample", int, 4, "sample of model.md / paper table 1 (1-4)", choices=tuple(materials.SAMPLES)),
    Key("params", Params, None, "material parameters: 'formula' (interpolation laws) or 'fitted' "
        "(the paper's fit, sample 4; the default for sample 4)"),
    Key("G", float, None, "shear modulus override, Pa", unit="stress"),
    Key("Mr", float, None, "remanent magnetisation override, A/m", unit="field"),
    Key("chi0", float, None, "initial susceptibility override"),
    Key("rho", float, None, "density override, kg/m^3", unit="density"),
    Key("ms_law", MsLaw, MsLaw.LINEAR, "soft-magnetic law: 'linear' (chi0, the paper's), 'froehlich' or 'langevin' "
        "(saturating at Ms, chi0 the initial susceptibility)"),
    Key("Ms", float, None, "saturation magnetisation of the soft filler in the composite, A/m (default "
        "phi_MS x 1.71 MA/m)", unit="field"),
    Key("kappa", float, materials.KAPPA, "bulk-to-shear modulus ratio K/G"),
    Key("law", ElasticLaw, ElasticLaw.PENG_LANDEL, "elastic law of the beam: 'peng-landel' (model.md), "
        "'mooney-rivlin' (C01), 'yeoh' (C20, C30) or 'gent' (Jm); every law has the small-strain shear "
        "modulus G (docs/material-laws.md)"),
    Key("C01", float, None, "Mooney-Rivlin C01, Pa: Psi = (G/2 - C01)(I1bar - 3) + C01 (I2bar - 3), 0 <= C01 <= G/2",
        unit="stress"),
    Key("C20", float, None, "Yeoh C20, Pa: Psi = G/2 x + C20 x^2 + C30 x^3, x = I1bar - 3", unit="stress"),
    Key("C30", float, None, "Yeoh C30, Pa (>= 0)", unit="stress"),
    Key("Jm", float, None, "Gent's limit of I1bar - 3 (> 0; about 97 for Treloar's rubber)"),
    Key("H0", float, -40e3, "applied field along the direction H0_angle (default +z), A/m (positive = up, "
        "against gravity, at the default angle)", unit="field"),
    Key("H0_angle", float, 90.0, "direction of the applied field, degrees from +x towards +z (90: vertical)",
        unit="angle"),
    Key("Mr_angle", float, 0.0, "direction of the remanence in the reference configuration, degrees from +x "
        "towards +z (0: along the beam, away from the support)", unit="angle"),
    Key("remanence", list, None, "TOML only: [[remanence]] segments x_mm = [x0, x1], angle_deg, Mr (A/m, "
        "optional) tiling the beam (docs/cantilevers.md)"),
    Key("region", list, None, "TOML only: [[region]] boxes x_mm, z_mm (or a user mesh's group) with a sample "
        "and/or G, kappa, chi0, Mr, rho (docs/cantilevers.md)"),
    Key("magnet", list, None, "TOML only: [[magnet]] fixed magnetic bodies center_mm = [x, z], size_mm = [w, h] "
        "(or a user mesh's group), Mr_A_per_m, angle_deg, chi0 (docs/magnets.md)"),
    Key("length", float, geometry.LENGTH_MM, "beam length L, mm", unit="length"),
    Key("thickness", float, geometry.THICKNESS_MM, "beam thickness a, mm", unit="length"),
    Key("dim", int, 2, "spatial dimension: 2 (plane stress, default) or 3 (the beam of --width in 3D air, "
        "docs/3d-mesh.md)", choices=(2, 3)),
    Key("width", float, None, f"3D: beam width b along y, mm (default {WIDTH_MM:g})", unit="length"),
    Key("corner_radius", float, None, f"3D: radius of the beam's rounded long edges, mm (default "
        f"{CORNER_RADIUS_MM:g}; 0 = sharp edges)", unit="length"),
    Key("symmetry", Symmetry, None, "3D: 'y0' (half model with the symmetry plane y = 0, default) or 'none' "
        "(the whole beam)"),
    Key("gravity", bool, True, "include the beam's weight"),
    # defaults from runs/convergence.toml (sample 4 fitted, +-40 kA/m): each error < 0.5%
    Key("h_beam", float, 0.125, "element size in the beam, mm",
        unit="length", shown_default=f"0.125 (dim 2), {H_BEAM_3D_MM:g} (dim 3)"),
    Key("u_degree", int, 1, "polynomial degree of the displacement: 1 (P1, the 2D default) or 2 (P2, the 3D "
        "default); the potential is always P2", choices=(1, 2), shown_default=f"1 (dim 2), {U_DEGREE_3D} (dim 3)"),
    Key("h_far", float, None, "element size at the outer boundary, mm (default: from the box)", unit="length"),
    Key("box", float, None, "air box d_left d_right d_z, mm, for far_field = 'box' (default 4L 4L 6L: 240 240 "
        "360 for the 60 mm beam; model.md's reference box for cross-checks is L L 1.5L)", nargs=3, unit="length"),
    Key("far_field", FarField, None, "far field: 'kelvin' (exact: the air is a disc of --radius glued to its Kelvin "
        "image; the default of a generated 2D mesh with extension air and no box given) or 'box' (psi = 0 on "
        "the box: the default with box, air = 'paper', a mesh file or dim = 3), docs/far-field.md"),
    Key("radius", float, None, "radius of the air disc around the beam's centre (L/2, 0) for far_field = "
        "'kelvin', mm (default 2L, or 1.5 x the farthest magnet corner if larger)", unit="length"),
    Key("air", Air, Air.EXTENSION, "air model: 'extension' (mesh motion, default) or 'paper' (A W)"),
    Key("A", float, 1e-5, "fictitious air stiffness factor of the paper air model"),
    Key("motion_exponent", float, 1.0, "mesh-motion stiffening exponent p (stiffness ~ |T|^-p)"),
    Key("motion_model", MotionModel, MotionModel.LINEAR, "mesh motion of the extension air: 'linear' (small-strain, default) or "
        "'neo-hookean' (frame-invariant, for large rotations: docs/saturation.md)"),
    Key("rigid", bool, False, "solve the potential alone on the undeformed body (u = 0)"),
    Key("field_model", FieldModel, FieldModel.FULL, "magnetic field in the body: 'full' (model.md: the "
        "magnetostatics of beam and air) or 'applied' (the ideal-magnet model: psi = 0, H = H0; the remanence's "
        "torque only, docs/field-model.md)"),
    Key("mesh", str, None, "read this gmsh mesh (physical groups beam, air, outer; more beam groups beam_2, "
        "... with [[region]] group = ...) instead of building one"),
    Key("mesh_unit", MeshUnit, None, "length unit of the mesh file: 'm' or 'mm' (default: read from the beam's "
        "extent)"),
    Key("write_mesh", str, None, "save the generated mesh to this .msh file"),
    Key("output", str, None, "directory for fields (VTU) and the top surface (CSV)"),
    Key("json", str, None, "write the result as JSON to this file"),
    Key("force", bool, False, "write into an output directory that holds results of other settings"),
    Key("dH0", float, None, "initial H0 continuation step, A/m (default in 2D without magnets 20 kA/m for the "
        "extension air model, 10 kA/m for the paper air model; else 5 kA/m)", unit="field"),
    Key("dH0_max", float, None, "largest H0 step, A/m (default 20 kA/m for the extension air model in 2D "
        "without magnets, else 10 kA/m)", unit="field"),
    Key("dH0_min", float, 50.0, "smallest H0 step before giving up, A/m", unit="field"),
    Key("gravity_steps", int, None, "initial number of gravity load steps (default 1 in 2D without magnets, "
        "else 4)"),
    Key("linear_solver", LinearSolver, LinearSolver.LU, "linear solver of the Newton steps: 'lu' (MUMPS; the 2D default), "
        "'fieldsplit' (iterative: FGMRES over beam u (LU), air u (GAMG), psi (BoomerAMG)) or 'auto' (the 3D "
        "default: fieldsplit above 60000 dofs, else lu; docs/3d-solver.md)", shown_default="lu (dim 2), auto (dim 3)"),
    Key("path_h_beam", float, 0.5, "follow the load path on a mesh of this h_beam (mm), then correct "
        "on the real mesh by Newton at the final field (extension air only; 0 = follow the path on "
        "the real mesh)", unit="length"),
]
KEYS = {k.name: k for k in SOLVE_KEYS}
# the modal analysis' own keys (``modes`` subcommand; CLI options and TOML keys like SOLVE_KEYS)
ETA_KEY = Key("eta", float, 0.0, "Kelvin-Voigt viscosity of the matrix, Pa s (0: undamped); relaxation time eta/G")
MODE_KEYS = [Key("n_modes", int, 6, "number of modes, the lowest frequencies"), ETA_KEY]
# the ring-down's own keys (``ringdown`` subcommand)
RINGDOWN_KEYS = [
    ETA_KEY,
    Key("periods", float, 12.0, "length of the ring-down in periods of the first mode"),
    Key("steps_per_period", int, 40, "time steps per period of the first mode"),
    Key("tip_mm", float, 0.2, "initial tip displacement (static response to a tip force), mm", unit="length"),
]
L_MM, A_MM = geometry.LENGTH_MM, geometry.THICKNESS_MM   # the paper's beam (model.md)
# keys that build a mesh: refused together with a mesh file, and None in its config (path_h_beam
# is not one: a mesh file of the generator's box is solved two-level too, maepetsc.solve.loadpath)
MESH_GENERATION_KEYS = ("h_beam", "h_far", "box")
# keys whose bare value 0 < |x| < the bound (base unit) is refused as written in a larger unit
# (kA/m as A/m, MPa or kPa as Pa, g/cm^3 as kg/m^3), in the tables too: (bound, what the quantity
# is); only H0 is signed (a negative value of the others is refused as negative)
TINY_REFUSED = quantity.TINY_REFUSED
SIGNED = ("H0",)


# keys of general cantilevers: at their defaults (the paper's beam) they change nothing
GENERAL_KEYS = ("H0_angle", "Mr_angle", "remanence", "region", "length", "thickness", "magnet")
# keys of a 3D run (None in 2D, refused there); ``dim`` itself defaults to 2
DIM3_KEYS = ("width", "corner_radius", "symmetry")


def beam_mm(cfg) -> tuple[float, float]:
    """Length L and thickness a of the configured beam, mm."""
    return float(cfg.get("length") or L_MM), float(cfg.get("thickness") or A_MM)
class ConfigError(ValueError):
    """An invalid configuration value (one line, names key and value)."""


def defaults() -> dict:
    return {k.name: (list(k.default) if isinstance(k.default, list) else k.default) for k in SOLVE_KEYS}


def load_toml(path: str) -> dict:
    if not os.path.isfile(path):
        raise ConfigError(f"config file {path!r} not found")
    try:
        with open(path, "rb") as f:
            return tomllib.load(f)
    except tomllib.TOMLDecodeError as e:
        raise ConfigError(f"config file {path!r} is not valid TOML: {e}") from None


def _coerce(key: Key, value):
    if value is None:
        return None
    if key.nargs:
        if not isinstance(value, (list, tuple)) or len(value) != key.nargs:
            raise ConfigError(f"{key.name} = {value!r}: expected {key.nargs} numbers ({key.help})")
        return [_coerce(Key(key.name, key.type, None, key.help, unit=key.unit), v) for v in value]
    if key.unit:
        tiny, what = TINY_REFUSED.get(key.name, (None, ""))
        try:
            return quantity.parse(value, key.unit, refuse_tiny=tiny is not None, tiny=tiny, what=what,
                                  signed=key.name in SIGNED)
        except ValueError as e:
            raise ConfigError(f"{key.name} = {value!r}: {e} ({key.help})") from None
    if key.type is bool:
        if isinstance(value, bool):
            return value
        raise ConfigError(f"{key.name} = {value!r}: expected true or false")
    if key.type is float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ConfigError(f"{key.name} = {value!r}: expected a number ({key.help})")
        if not math.isfinite(value):
            raise ConfigError(f"{key.name} = {value!r}: must be finite")
        return float(value)
    if key.type is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise ConfigError(f"{key.name} = {value!r}: expected an integer ({key.help})")
        check_allowed(key, value)
        return value
    if key.type is list:
        return value            # lists and arrays of tables: their owner checks them (messages of its own)
    if key.type is dict:
        if not isinstance(value, dict):
            raise ConfigError(f"{key.name} = {value!r}: expected a table ({key.help})")
        return value
    if key.type is str:
        if not isinstance(value, str):
            raise ConfigError(f"{key.name} = {value!r}: expected a string ({key.help})")
        return value
    if key.enum:
        if not isinstance(value, str):
            raise ConfigError(f"{key.name} = {value!r}: expected a string ({key.help})")
        check_allowed(key, value)
        return key.enum(value)
    raise AssertionError(key)


def unknown_key(name: str, known, where: str = "", label: str = "key") -> str:
    """The message for an unknown key ``name`` of a table whose keys are ``known``: the
    subcommand whose key it is (``n_modes``: ``modes``), else the closest known key, else all."""
    owners = [cmd for cmd, keys in (("modes", MODE_KEYS), ("ringdown", RINGDOWN_KEYS))
              if name in {k.name for k in keys} and name not in known]
    if owners:
        return f"unknown {label} {where}{name!r}: it is a key of {' and '.join(f'`{c}`' for c in owners)}"
    close = difflib.get_close_matches(name, list(known), n=1, cutoff=0.6)
    if close:
        return f"unknown {label} {where}{name!r} (did you mean {close[0]!r}?)"
    return f"unknown {label} {where}{name!r} (allowed: {', '.join(known)})"


def coerce(name: str, value):
    """One solve key's value as :func:`maepetsc.model.config.validate` reads it (ConfigError if bad)."""
    return _coerce(KEYS[name], value)


def check_allowed(key: Key, value) -> None:
    """ConfigError unless ``value`` is one of the key's allowed values (None passes)."""
    if value is not None and key.allowed is not None and value not in key.allowed:
        close = difflib.get_close_matches(str(value), [str(v) for v in key.allowed], n=1, cutoff=0.6)
        hint = f" (did you mean {close[0]!r}?)" if close and key.enum else ""
        raise ConfigError(f"{key.name} = {value!r}: allowed are {allowed_text(key)}{hint}")


def allowed_text(key: Key) -> str:
    """The allowed values of a key for messages: ``'a', 'b'`` or ``1, 2``."""
    return allowed(key.enum) if key.enum else ", ".join(map(repr, key.allowed))


def check_table(keys, table: dict, where: str = "", source: str = "", label: str = "key") -> dict:
    """A table of one of the project's TOML files against its schema ``keys`` (a list of
    :class:`Key`): unknown keys refused with the allowed ones, values coerced as the solve keys
    are (types, units, fixed-length lists), defaults filled in. ``where`` prefixes the key names
    in messages (``synthetic.``), ``source`` names the file."""
    known = {k.name: k for k in keys}
    head = f"{source}: " if source else ""
    unknown = [k for k in table if k not in known]
    if unknown:
        raise ConfigError(head + unknown_key(unknown[0], known, where, label))
    out = {k.name: (list(k.default) if isinstance(k.default, list) else dict(k.default)
                    if isinstance(k.default, dict) else k.default) for k in keys}
    for name, value in table.items():
        try:
            out[name] = _coerce(known[name], value)
        except ConfigError as e:
            raise ConfigError(f"{head}{where}{e}") from None
    return out


def field_list(name: str, value, distinct: bool = True) -> list[float]:
    """A TOML list of fields -> A/m (numbers in A/m or with a unit, e.g. '-40kA/m'); a bare
    0 < |H| < 100 is refused as kA/m written as A/m."""
    if not isinstance(value, list) or not value:
        raise ConfigError(f"{name} = {value!r}: expected a non-empty list of fields in A/m")
    out = []
    for v in value:
        try:
            out.append(quantity.parse(v, "field", refuse_tiny=True))
        except quantity.TinyFieldError as e:
            raise ConfigError(f"{name} = {value!r}: {e}") from None
        except ValueError as e:
            raise ConfigError(f"{name} = {value!r}: {v!r} is not a finite number ({e})") from None
    if distinct and len(set(out)) != len(out):
        raise ConfigError(f"{name} = {value!r}: values must be distinct")
    return out


def split_keys(cfg: dict, keys) -> tuple[dict, dict]:
    """``(cfg without keys, {key: coerced value or default})`` for the extra ``keys`` of a subcommand."""
    rest = dict(cfg)
    out = {}
    for k in keys:
        v = rest.pop(k.name, None)
        out[k.name] = k.default if v is None else _coerce(k, v)
    return rest, out
