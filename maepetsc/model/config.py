"""Run configuration: one schema shared by the command line and TOML files, validated in one place.

Keys and units (the TOML key is the CLI option without ``--``, ``-`` written ``_``):
lengths of the mesh and box in mm, fields in A/m, moduli in Pa, densities in kg/m^3. Fields
and lengths may carry a unit instead (``-40kA/m``, ``-50mT`` = mu0 H0, ``0.5mm``; see
:mod:`maepetsc.model.quantity`).
"""
from __future__ import annotations

import dataclasses
import math
import os
import tomllib
import warnings
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from maepetsc.model import geometry, magnets, materials, quantity, regions


@dataclass(frozen=True)
class Key:
    name: str
    type: type
    default: Any
    help: str
    nargs: int | None = None     # list length for list keys
    unit: str | None = None      # 'field' (A/m) or 'length' (mm): also given with a unit (model/quantity.py)


# far_field = 'kelvin' without radius: R = 2L, or 1.5 x the farthest magnet corner from (L/2, 0)
# if that is larger (docs/far-field.md: the tip does not depend on R from R = 40 mm on; R = L
# inverted air cells of large tip rotations on coarse meshes)
KELVIN_RADIUS_PER_L, KELVIN_RADIUS_PER_MAGNET = 2.0, 1.5
# 3D (dim = 3): the paper's beam's width and corner radius, the 3D default h_beam
WIDTH_MM, CORNER_RADIUS_MM, H_BEAM_3D_MM, U_DEGREE_3D = 10.0, 2.0, 2.0, 2
LINEAR_SOLVERS = ("lu", "fieldsplit", "auto")

SOLVE_KEYS = [
    Key("sample", int, 4, "sample of model.md / paper table 1 (1-4)"),
    Key("params", str, None, "material parameters: 'formula' (interpolation laws) or 'fitted' "
        "(the paper's fit, sample 4; the default for sample 4)"),
    Key("G", float, None, "shear modulus override, Pa"),
    Key("Mr", float, None, "remanent magnetisation override, A/m", unit="field"),
    Key("chi0", float, None, "initial susceptibility override"),
    Key("rho", float, None, "density override, kg/m^3"),
    Key("ms_law", str, "linear", "soft-magnetic law: 'linear' (chi0, the paper's), 'froehlich' or 'langevin' "
        "(saturating at Ms, chi0 the initial susceptibility)"),
    Key("Ms", float, None, "saturation magnetisation of the soft filler in the composite, A/m (default "
        "phi_MS x 1.71 MA/m)"),
    Key("kappa", float, materials.KAPPA, "bulk-to-shear modulus ratio K/G"),
    Key("H0", float, -40e3, "applied field along the direction H0_angle (default +z), A/m (positive = up, "
        "against gravity, at the default angle)", unit="field"),
    Key("H0_angle", float, 90.0, "direction of the applied field, degrees from +x towards +z (90: vertical)"),
    Key("Mr_angle", float, 0.0, "direction of the remanence in the reference configuration, degrees from +x "
        "towards +z (0: along the beam, away from the support)"),
    Key("remanence", list, None, "TOML only: [[remanence]] segments x_mm = [x0, x1], angle_deg, Mr (A/m, "
        "optional) tiling the beam (docs/cantilevers.md)"),
    Key("region", list, None, "TOML only: [[region]] boxes x_mm, z_mm (or a user mesh's group) with a sample "
        "and/or G, kappa, chi0, Mr, rho (docs/cantilevers.md)"),
    Key("magnet", list, None, "TOML only: [[magnet]] fixed magnetic bodies center_mm = [x, z], size_mm = [w, h] "
        "(or a user mesh's group), Mr_A_per_m, angle_deg, chi0 (docs/magnets.md)"),
    Key("length", float, geometry.LENGTH_MM, "beam length L, mm", unit="length"),
    Key("thickness", float, geometry.THICKNESS_MM, "beam thickness a, mm", unit="length"),
    Key("dim", int, 2, "spatial dimension: 2 (plane stress, default) or 3 (the beam of --width in 3D air, "
        "docs/3d-mesh.md)"),
    Key("width", float, None, f"3D: beam width b along y, mm (default {WIDTH_MM:g})", unit="length"),
    Key("corner_radius", float, None, f"3D: radius of the beam's rounded long edges, mm (default "
        f"{CORNER_RADIUS_MM:g}; 0 = sharp edges)", unit="length"),
    Key("symmetry", str, None, "3D: 'y0' (half model with the symmetry plane y = 0, default) or 'none' "
        "(the whole beam)"),
    Key("gravity", bool, True, "include the beam's weight"),
    # defaults from runs/convergence.toml (sample 4 fitted, +-40 kA/m): each error < 0.5%
    Key("h_beam", float, 0.125, "element size in the beam, mm", unit="length"),
    Key("u_degree", int, 1, "polynomial degree of the displacement: 1 (P1, default) or 2 (P2); "
        "the potential is always P2"),
    Key("h_far", float, None, "element size at the outer boundary, mm (default: from the box)", unit="length"),
    Key("box", float, None, "air box d_left d_right d_z, mm, for far_field = 'box' (default 4L 4L 6L: 240 240 "
        "360 for the 60 mm beam; model.md's reference box for cross-checks is L L 1.5L)", nargs=3, unit="length"),
    Key("far_field", str, None, "far field: 'kelvin' (exact: the air is a disc of --radius glued to its Kelvin "
        "image; the default of a generated 2D mesh with extension air and no box given) or 'box' (psi = 0 on "
        "the box: the default with box, air = 'paper', a mesh file or dim = 3), docs/far-field.md"),
    Key("radius", float, None, "radius of the air disc around the beam's centre (L/2, 0) for far_field = "
        "'kelvin', mm (default 2L, or 1.5 x the farthest magnet corner if larger)", unit="length"),
    Key("air", str, "extension", "air model: 'extension' (mesh motion, default) or 'paper' (A W)"),
    Key("A", float, 1e-5, "fictitious air stiffness factor of the paper air model"),
    Key("motion_exponent", float, 1.0, "mesh-motion stiffening exponent p (stiffness ~ |T|^-p)"),
    Key("motion_model", str, "linear", "mesh motion of the extension air: 'linear' (small-strain, default) or "
        "'neo-hookean' (frame-invariant, for large rotations: docs/saturation.md)"),
    Key("rigid", bool, False, "solve the potential alone on the undeformed body (u = 0)"),
    Key("mesh", str, None, "read this gmsh mesh (physical groups beam, air, outer; more beam groups beam_2, "
        "... with [[region]] group = ...) instead of building one"),
    Key("mesh_unit", str, None, "length unit of the mesh file: 'm' or 'mm' (default: read from the beam's "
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
    Key("linear_solver", str, "lu", "linear solver of the Newton steps: 'lu' (MUMPS; the 2D default), "
        "'fieldsplit' (iterative: FGMRES over beam u (LU), air u (GAMG), psi (BoomerAMG)) or 'auto' (the 3D "
        "default: fieldsplit above 60000 dofs, else lu; docs/3d-solver.md)"),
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
    Key("tip_mm", float, 0.2, "initial tip displacement (static response to a tip force), mm"),
]
L_MM, A_MM = geometry.LENGTH_MM, geometry.THICKNESS_MM   # the paper's beam (model.md)
# keys that build a mesh: refused together with a mesh file, and None in its config (path_h_beam
# is not one: a mesh file of the generator's box is solved two-level too, maepetsc.solve.loadpath)
MESH_GENERATION_KEYS = ("h_beam", "h_far", "box")
# fields whose bare value below 100 A/m (not 0) is refused as a kA/m mix-up
TINY_REFUSED = ("H0", "Mr")


def beam_mm(cfg) -> tuple[float, float]:
    """Length L and thickness a of the configured beam, mm."""
    return float(cfg.get("length") or L_MM), float(cfg.get("thickness") or A_MM)
# keys of general cantilevers: at their defaults (the paper's beam) they change nothing
GENERAL_KEYS = ("H0_angle", "Mr_angle", "remanence", "region", "length", "thickness", "magnet")
# keys of a 3D run (None in 2D, refused there); ``dim`` itself defaults to 2
DIM3_KEYS = ("width", "corner_radius", "symmetry")
SYMMETRIES = ("y0", "none")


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
        try:
            return quantity.parse(value, key.unit, refuse_tiny=key.name in TINY_REFUSED)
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
    raise AssertionError(key)


def check_table(keys, table: dict, where: str = "", source: str = "", label: str = "key") -> dict:
    """A table of one of the project's TOML files against its schema ``keys`` (a list of
    :class:`Key`): unknown keys refused with the allowed ones, values coerced as the solve keys
    are (types, units, fixed-length lists), defaults filled in. ``where`` prefixes the key names
    in messages (``synthetic.``), ``source`` names the file."""
    known = {k.name: k for k in keys}
    head = f"{source}: " if source else ""
    unknown = [k for k in table if k not in known]
    if unknown:
        raise ConfigError(f"{head}unknown {label} {where}{unknown[0]!r} (allowed: {', '.join(known)})")
    out = {k.name: (list(k.default) if isinstance(k.default, list) else dict(k.default)
                    if isinstance(k.default, dict) else k.default) for k in keys}
    for name, value in table.items():
        try:
            out[name] = _coerce(known[name], value)
        except ConfigError as e:
            raise ConfigError(f"{head}{where}{e}") from None
    return out


def validate(cfg) -> "SolveConfig":
    """Complete ``cfg`` (a dict or a :class:`SolveConfig`) with defaults, check types and physics."""
    if isinstance(cfg, SolveConfig):
        cfg = cfg.given_dict()
    out = defaults()
    for name, value in cfg.items():
        if name not in KEYS:
            raise ConfigError(f"unknown key {name!r} (allowed: {', '.join(sorted(KEYS))})")
        out[name] = _coerce(KEYS[name], value)
    given = tuple(k for k in KEYS if cfg.get(k) is not None)   # the rest: defaults, or filled from others
    if out["sample"] not in materials.SAMPLES:
        raise ConfigError(f"sample = {out['sample']!r}: allowed are 1, 2, 3, 4")
    if out["params"] is None:
        out["params"] = "fitted" if out["sample"] in materials.FITTED else "formula"
    _check_beam(out["length"], out["thickness"])
    L, a = out["length"], out["thickness"]
    if out["far_field"] is None:
        out["far_field"] = _default_far_field(out)
    if out["far_field"] == "kelvin" and out["radius"] is None and not out["mesh"]:
        # the magnets' own checks first (a malformed table is refused in one line, not used)
        placed = magnets.check_magnets(out["magnet"], L, a, False, error=ConfigError)
        out["radius"] = max(KELVIN_RADIUS_PER_L * L, KELVIN_RADIUS_PER_MAGNET * magnets.farthest_corner_mm(placed, L))
    if out["box"] is None and not out["mesh"] and out["far_field"] == "box":
        out["box"] = geometry.Beam(L_m=L * 1e-3, a_m=a * 1e-3).default_box_mm()
    out["remanence"] = regions.check_remanence(out["remanence"], L, out["Mr_angle"], ConfigError)
    out["region"] = regions.check_regions(out["region"], L, a, bool(out["mesh"]), ConfigError)
    _mesh_file_keys(cfg, out)
    out["magnet"] = _check_magnets(out)
    for k, v in load_step_defaults(out).items():
        if out[k] is None:
            out[k] = v
    if "dH0" not in given:
        out["dH0"] = min(out["dH0"], out["dH0_max"])      # a given dH0_max bounds the first step too
    if out["dim"] == 3:
        _dim3_defaults(cfg, out)
    return SolveConfig(**out, given=given)


# Load steps where a key is not given (docs/numerics.md, load steps). The extension model's 2D paths
# take gravity in one step and H0 steps of 20 kA/m: the Newton iterations per step grow slowly with
# the step (sample 4 fitted, P1 0.5 mm: 3 at 5-10 kA/m, 4-7 at 15-20 kA/m), so the paths to
# +-40 kA/m of the five samples of runs/paper.toml took 155 iterations against 202 with the small
# steps. The paper air model's 2D paths take gravity in one step and H0 steps of 10 kA/m: over 64
# paper-model solves (samples 1-4, +-20 to +-40 kA/m, four meshes and four A) 3,321 factorizations
# against 3,480 with the small steps, the same tips and breakdown fields to 0.06 kA/m but one that
# now converges further. 3D and magnets keep the small steps.
LOAD_STEPS_EXTENSION_2D = {"dH0": 20e3, "dH0_max": 20e3, "gravity_steps": 1}
LOAD_STEPS_PAPER_2D = {"dH0": 10e3, "dH0_max": 10e3, "gravity_steps": 1}
LOAD_STEPS = {"dH0": 5e3, "dH0_max": 10e3, "gravity_steps": 4}


def load_step_defaults(out: dict) -> dict:
    """The load-step keys' defaults for the config ``out`` (air, dim, magnet filled in)."""
    if out["dim"] != 2 or out["magnet"]:
        return LOAD_STEPS
    return LOAD_STEPS_EXTENSION_2D if out["air"] == "extension" else LOAD_STEPS_PAPER_2D


def _default_far_field(out: dict) -> str:
    """'kelvin' where the exact far field applies and was measured to beat the box at lower cost
    (docs/far-field.md: a generated 2D mesh, extension air, no box given); else 'box': model.md's
    paper air model is defined on the box (its elastic air stiffens the beam by an amount that
    depends on the domain), a mesh file brings its own boundary, 3D has no Kelvin disc."""
    kelvin = out["dim"] == 2 and out["air"] == "extension" and not out["mesh"] and out["box"] is None
    return "kelvin" if kelvin else "box"


def _dim3_defaults(given, out: dict) -> None:
    """A 3D run's width, corner radius and symmetry defaults, its own default mesh: P2
    displacement (P1 tetrahedra lock in bending: docs/3d-solve.md) at ``H_BEAM_3D_MM``, and
    its linear solver 'auto' (by the dofs, :mod:`maepetsc.solve.linear`)."""
    if given.get("linear_solver") is None:
        out["linear_solver"] = "auto"
    if out["mesh"]:     # the file brings the section and the symmetry; width checks its beam
        both = [k for k in ("corner_radius", "symmetry") if given.get(k) is not None]
        if both:
            raise ConfigError(f"{both[0]} with mesh = {out['mesh']!r}: the mesh file fixes the beam's section "
                              "and whether it is a half model (a 'symmetry' group); give one or the other")
        if out["width"] is None:
            out["width"] = WIDTH_MM
        if given.get("u_degree") is None:
            out["u_degree"] = U_DEGREE_3D
        return
    for k, v in (("width", WIDTH_MM), ("corner_radius", CORNER_RADIUS_MM), ("symmetry", "y0")):
        if out[k] is None:
            out[k] = v
    if given.get("h_beam") is None:
        out["h_beam"] = H_BEAM_3D_MM
    if given.get("u_degree") is None:
        out["u_degree"] = U_DEGREE_3D


def _check_dim(c) -> None:
    """``dim`` and the 3D keys: refused in 2D, checked against the beam in 3D."""
    if c.dim not in (2, 3):
        raise ConfigError(f"dim = {c.dim!r}: allowed are 2, 3")
    if c.dim == 2:
        given = [k for k in DIM3_KEYS if getattr(c, k) is not None]
        if given:
            raise ConfigError(f"{given[0]} = {getattr(c, given[0])!r} is for dim = 3 only (this is a 2D run)")
        return
    if c.width is None or c.width <= 0:
        raise ConfigError(f"width = {c.width!r} mm: must be > 0")
    r, a, b = c.corner_radius, c.thickness, c.width
    if c.mesh:
        r = 0.0 if r is None else r
    if r is None or r < 0:
        raise ConfigError(f"corner_radius = {r!r} mm: must be >= 0 (0 = sharp edges)")
    if r > a / 2 or r > b / 2:
        raise ConfigError(f"corner_radius = {r!r} mm: must not exceed half the thickness ({a / 2:g} mm) "
                          f"nor half the width ({b / 2:g} mm)")
    if c.symmetry not in SYMMETRIES and not (c.mesh and c.symmetry is None):
        raise ConfigError(f"symmetry = {c.symmetry!r}: allowed are 'y0', 'none'")
    if c.box is not None and c.box[2] <= b / 2:
        raise ConfigError(f"box = {c.box!r} mm: in 3D d_z is also the box's half width, must exceed b/2 = {b / 2:g} mm")
    unsupported = [(k, v) for k, v in (("far_field", c.far_field if c.far_field != "box" else None),
                                       ("remanence", c.remanence), ("region", c.region), ("magnet", c.magnet),
                                       ("ms_law", c.ms_law if c.ms_law != "linear" else None)) if v]
    if unsupported:
        k, v = unsupported[0]
        raise ConfigError(f"{k} = {v!r} is not available with dim = 3")


def _check_beam(L, a) -> None:
    for name, v in (("length", L), ("thickness", a)):
        if v <= 0:
            raise ConfigError(f"{name} = {v!r} mm: must be > 0")
    if a >= L:
        raise ConfigError(f"thickness = {a!r} mm: must be below the length {L!r} mm")


def _mesh_file_keys(given, out: dict) -> None:
    """A mesh file excludes the mesh-generation keys (refused if given, None in ``out``); its
    unit is 'm' or 'mm'."""
    if out["mesh_unit"] not in (None, "m", "mm"):
        raise ConfigError(f"mesh_unit = {out['mesh_unit']!r}: allowed are 'm', 'mm'")
    if not out["mesh"]:
        if out["mesh_unit"]:
            raise ConfigError(f"mesh_unit = {out['mesh_unit']!r}: only with a mesh file (mesh = FILE)")
        return
    both = [k for k in MESH_GENERATION_KEYS if given.get(k) is not None]
    if both:
        raise ConfigError(f"{', '.join(both)} with mesh = {out['mesh']!r}: mesh-generation options do not apply "
                          "to a mesh file (the file fixes the mesh); give one or the other")
    out.update({k: None for k in MESH_GENERATION_KEYS})


def _check_magnets(c) -> list | None:
    """The [[magnet]] tables of a complete config (dict or SolveConfig), normalised; their places
    checked against the beam and the box or the Kelvin disc of a generated mesh."""
    kelvin = c["far_field"] == "kelvin" and not c["mesh"]
    return magnets.check_magnets(c["magnet"], c["length"], c["thickness"], bool(c["mesh"]),
                                 box_mm=c["box"], radius_mm=c["radius"] if kelvin else None, error=ConfigError)


def _check(c) -> None:
    """The checks of a complete config (``SolveConfig.__post_init__``: also after ``replace``)."""
    if c.sample not in materials.SAMPLES:
        raise ConfigError(f"sample = {c.sample!r}: allowed are 1, 2, 3, 4")
    if c.params not in ("formula", "fitted"):
        raise ConfigError(f"params = {c.params!r}: allowed are 'formula', 'fitted'")
    if c.params == "fitted" and c.sample not in materials.FITTED:
        raise ConfigError(f"params = 'fitted' exists for sample 4 only, not for sample {c.sample}")
    if c.air not in ("extension", "paper"):
        raise ConfigError(f"air = {c.air!r}: allowed are 'extension', 'paper'")
    if c.ms_law not in ("linear", "froehlich", "langevin"):
        raise ConfigError(f"ms_law = {c.ms_law!r}: allowed are 'linear', 'froehlich', 'langevin'")
    if c.Ms is not None and c.Ms <= 0:
        raise ConfigError(f"Ms = {c.Ms!r}: must be > 0 (A/m)")
    if c.motion_model not in ("linear", "neo-hookean"):
        raise ConfigError(f"motion_model = {c.motion_model!r}: allowed are 'linear', 'neo-hookean'")
    if c.ms_law != "linear" and c.Ms is None and materials.SAMPLES[c.sample][1] == 0.0:
        raise ConfigError(f"ms_law = {c.ms_law!r}: sample {c.sample} has no soft filler (phi_MS = 0); give Ms")
    if c.far_field not in ("box", "kelvin"):
        raise ConfigError(f"far_field = {c.far_field!r}: allowed are 'box', 'kelvin'")
    if c.radius is not None and c.far_field != "kelvin":
        raise ConfigError(f"radius = {c.radius!r} is for far_field = 'kelvin' only")
    if c.radius is not None and c.mesh is not None:
        raise ConfigError(f"radius = {c.radius!r}: a mesh file ({c.mesh}) brings its own outer circle")
    if c.radius is not None and c.radius <= math.hypot(c.length / 2, c.thickness / 2):
        raise ConfigError(f"radius = {c.radius!r} mm: the disc centred at ({c.length / 2:g}, 0) mm must contain the "
                          f"beam (radius > {math.hypot(c.length / 2, c.thickness / 2):.4g} mm)")
    if c.linear_solver not in LINEAR_SOLVERS:
        raise ConfigError(f"linear_solver = {c.linear_solver!r}: allowed are 'lu', 'fieldsplit', 'auto'")
    if c.u_degree not in (1, 2):
        raise ConfigError(f"u_degree = {c.u_degree!r}: allowed are 1, 2")
    if c.path_h_beam is not None and c.path_h_beam < 0:
        raise ConfigError(f"path_h_beam = {c.path_h_beam!r}: must be >= 0 (0 disables the coarse path)")
    for name, lo in (("G", 0.0), ("rho", 0.0), ("kappa", 0.0), ("A", 0.0), ("h_beam", 0.0), ("h_far", 0.0),
                     ("dH0", 0.0), ("dH0_max", 0.0), ("dH0_min", 0.0)):
        v = getattr(c, name)
        if v is not None and v <= lo:
            raise ConfigError(f"{name} = {v!r}: must be > {lo:g} ({KEYS[name].help})")
    if c.chi0 is not None and c.chi0 < 0:
        raise ConfigError(f"chi0 = {c.chi0!r}: must be >= 0")
    if c.Mr is not None and c.Mr < 0:
        raise ConfigError(f"Mr = {c.Mr!r}: must be >= 0 (Mr_angle sets the direction)")
    _check_beam(c.length, c.thickness)
    a = c.thickness
    if c.h_beam is not None and c.h_beam > a:
        raise ConfigError(f"h_beam = {c.h_beam!r} mm: must not exceed the beam thickness {a:g} mm")
    if c.box is not None and (any(b <= 0 for b in c.box) or c.box[2] <= a / 2):
        raise ConfigError(f"box = {c.box!r} mm: d_left, d_right > 0 and d_z > a/2 = {a / 2:g} mm "
                          "so that the box contains the beam")
    # the segments and regions as given (validate normalised them; dataclasses.replace does not)
    regions.check_remanence(c.remanence, c.length, c.Mr_angle, ConfigError)
    regions.check_regions(c.region, c.length, a, bool(c.mesh), ConfigError)
    _check_magnets(c)
    if c.magnet and c.ms_law != "linear":
        raise ConfigError(f"ms_law = {c.ms_law!r} with [[magnet]]: the saturating law is for the beam alone; "
                          "use ms_law = 'linear'")
    _check_dim(c)
    if c.gravity_steps < 1:
        raise ConfigError(f"gravity_steps = {c.gravity_steps!r}: must be >= 1")
    if abs(c.H0) > 200e3:
        warnings.warn(f"H0 = {c.H0:g} A/m is beyond 200 kA/m, far outside the paper's range", stacklevel=4)
    if c.air == "paper" and not (1e-8 <= c.A <= 1e-3):
        warnings.warn(f"A = {c.A:g} is outside [1e-8, 1e-3]", stacklevel=4)


class _ConfigMapping(Mapping):
    """Read access by key (``cfg["h_beam"]``, ``cfg.get(...)``, ``dict(cfg)``) beside attributes."""

    def __getitem__(self, name):
        if name not in KEYS:
            raise KeyError(name)
        return getattr(self, name)

    def __iter__(self):
        return iter(KEYS)

    def __len__(self):
        return len(KEYS)

    def __post_init__(self):
        _check(self)

    def __or__(self, changes) -> "SolveConfig":
        """``cfg | {"h_beam": 0.5}``: the derived config, validated again (as :meth:`replace`)."""
        return self.replace(**changes)

    def replace(self, **changes) -> "SolveConfig":
        """A derived config: the keys given to this one and ``changes``, validated again, so that
        defaults and keys filled from others (``params`` from ``sample``, the default ``box``
        from the beam, the 3D defaults) follow the change (``dataclasses.replace`` keeps them)."""
        return validate({**self.given_dict(), **changes})

    def given_dict(self) -> dict:
        """The keys set by the user (validated values), without defaults or filled keys."""
        return {k: v for k, v in self.to_dict().items() if k in self.given}

    def to_dict(self) -> dict:
        """Plain dict (JSON-ready: lists stay lists) for files and hashes."""
        return {k: (list(v) if isinstance(v, list) else v) for k, v in ((k, getattr(self, k)) for k in KEYS)}


# The validated configuration of one solve: one field per key of SOLVE_KEYS (same names and
# units), frozen; ``dataclasses.replace(cfg, ...)`` and ``cfg.replace(...)`` re-validate.
SolveConfig = dataclasses.make_dataclass(
    "SolveConfig", [(k.name, Any, dataclasses.field(default=None)) for k in SOLVE_KEYS]
    + [("given", tuple, dataclasses.field(default=(), compare=False, repr=False))],
    bases=(_ConfigMapping,), frozen=True, eq=True, namespace={"__hash__": None})
SolveConfig.__doc__ = "Validated solve configuration (SI at the interface: lengths mm, fields A/m, Pa)."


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


def validate_modes(m: dict) -> dict:
    """Check MODE_KEYS / RINGDOWN_KEYS values (the upper bound of n_modes needs the mesh: solve.modes)."""
    if m.get("n_modes", 1) < 1:
        raise ConfigError(f"n_modes = {m['n_modes']!r}: must be >= 1")
    if m["eta"] < 0:
        raise ConfigError(f"eta = {m['eta']!r} Pa s: must be >= 0")
    if m.get("periods", 3.0) < 3.0:
        raise ConfigError(f"periods = {m['periods']!r}: must be >= 3 (the first period is skipped in the analysis)")
    if m.get("steps_per_period", 8) < 8:
        raise ConfigError(f"steps_per_period = {m['steps_per_period']!r}: must be >= 8")
    if m.get("tip_mm", 1.0) <= 0:
        raise ConfigError(f"tip_mm = {m['tip_mm']!r}: must be > 0")
    return m


def material(cfg) -> dict:
    """SI material of the case: the sample's values with the overrides applied."""
    m = materials.sample_params(cfg["sample"], cfg["params"])
    for k in ("G", "Mr", "chi0", "rho", "kappa", "Ms"):
        if cfg.get(k) is not None:
            m[k] = cfg[k]
    m["ms_law"] = cfg.get("ms_law", "linear")
    return m
