"""A run's configuration, validated in one place: the keys of :mod:`maepetsc.model.keys` completed
with their defaults and the values filled in from others, checked together, as a frozen
:class:`SolveConfig` whose typed parts (:attr:`SolveConfig.beam`, :attr:`SolveConfig.mesh_spec`)
the layers below the solve receive.
"""
from __future__ import annotations

import dataclasses
import math
import warnings
from collections.abc import Mapping

from kernels.constants import LAW_NAMES, LAW_PARAMS, check_law
from maepetsc.model import geometry, magnets, materials, regions
from maepetsc.model.keys import (A_MM, CORNER_RADIUS_MM, DIM3_KEYS, ETA_KEY, GENERAL_KEYS, H_BEAM_3D_MM,  # noqa: F401
                                 KELVIN_RADIUS_PER_L, KELVIN_RADIUS_PER_MAGNET, KEYS, L_MM, MESH_GENERATION_KEYS,
                                 MODE_KEYS, RINGDOWN_KEYS, SOLVE_KEYS, TINY_REFUSED, U_DEGREE_3D, WIDTH_MM, ConfigError,
                                 Key, _coerce, allowed_text, beam_mm, check_allowed, coerce, check_table, defaults,
                                 field_list, load_toml, split_keys, unknown_key)
from maepetsc.model.meshspec import MeshSpec
from maepetsc.model.options import (Air, ElasticLaw, FarField, FieldModel, LinearSolver, MotionModel, MsLaw, Params,
                                    Symmetry, allowed)

# the keys' schema is re-exported: callers read a configuration and its keys through this module
__all__ = ["A_MM", "DIM3_KEYS", "ETA_KEY", "GENERAL_KEYS", "KEYS", "LAW_KEYS_ALL", "L_MM", "MESH_GENERATION_KEYS",
           "MODE_KEYS",
           "RINGDOWN_KEYS", "SOLVE_KEYS", "TINY_REFUSED", "ConfigError", "Key", "SolveConfig", "allowed_text",
           "beam_mm", "check_allowed", "check_table", "coerce", "defaults", "field_list", "law_row", "load_toml",
           "material", "split_keys", "validate", "validate_modes"]


def validate(cfg) -> "SolveConfig":
    """Complete ``cfg`` (a dict or a :class:`SolveConfig`) with defaults, check types and physics."""
    if isinstance(cfg, SolveConfig):
        cfg = cfg.given_dict()
    out = defaults()
    for name, value in cfg.items():
        if name not in KEYS:
            raise ConfigError(unknown_key(name, sorted(KEYS)))
        out[name] = _coerce(KEYS[name], value)
    given = tuple(k for k in KEYS if cfg.get(k) is not None)   # the rest: defaults, or filled from others
    if out["params"] is None:
        out["params"] = Params.FITTED if out["sample"] in materials.FITTED else Params.FORMULA
    _check_beam(out["length"], out["thickness"])
    L, a = out["length"], out["thickness"]
    if out["far_field"] is None:
        out["far_field"] = _default_far_field(out)
    if out["far_field"] == FarField.KELVIN and out["radius"] is None and not out["mesh"]:
        # the magnets' own checks first (a malformed table is refused in one line, not used)
        placed = magnets.check_magnets(out["magnet"], L, a, False, error=ConfigError)
        out["radius"] = max(KELVIN_RADIUS_PER_L * L, KELVIN_RADIUS_PER_MAGNET * magnets.farthest_corner_mm(placed, L))
    if out["box"] is None and not out["mesh"] and out["far_field"] == FarField.BOX:
        out["box"] = geometry.Beam(L_m=L * 1e-3, a_m=a * 1e-3).default_box_mm()
    out["remanence"] = regions.check_remanence(out["remanence"], L, out["Mr_angle"], ConfigError)
    out["region"] = regions.check_regions(out["region"], L, a, bool(out["mesh"]), ConfigError)
    _mesh_file_keys(cfg, out)
    out["magnet"] = _check_magnets(out)
    _check_law(out)
    if out["field_model"] == FieldModel.APPLIED and "motion_model" not in given:
        # the ideal-magnet benchmarks turn the tip by up to 90 degrees: the air's linear motion
        # inverts cells beyond about 45 degrees (docs/field-model.md)
        out["motion_model"] = MotionModel.NEO_HOOKEAN
    for k, v in load_step_defaults(out).items():
        if out[k] is None:
            out[k] = v
    if "dH0" not in given:
        out["dH0"] = min(out["dH0"], out["dH0_max"])      # a given dH0_max bounds the first step too
    if out["dim"] == 3:
        _dim3_defaults(cfg, out)
    # the values as validated, to tell a copy by dataclasses.replace (see __post_init__)
    return SolveConfig(**out, given=given, validated=tuple((k, _frozen(out[k])) for k in KEYS))


def _frozen(v):
    return tuple(v) if isinstance(v, list) else v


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
    return LOAD_STEPS_EXTENSION_2D if out["air"] == Air.EXTENSION else LOAD_STEPS_PAPER_2D


def _default_far_field(out: dict) -> str:
    """'kelvin' where the exact far field applies and was measured to beat the box at lower cost
    (docs/far-field.md: a generated 2D mesh, extension air, no box given); else 'box': model.md's
    paper air model is defined on the box (its elastic air stiffens the beam by an amount that
    depends on the domain), a mesh file brings its own boundary, 3D has no Kelvin disc."""
    kelvin = out["dim"] == 2 and out["air"] == Air.EXTENSION and not out["mesh"] and out["box"] is None
    return FarField.KELVIN if kelvin else FarField.BOX


def _dim3_defaults(given, out: dict) -> None:
    """A 3D run's width, corner radius and symmetry defaults, its own default mesh: P2
    displacement (P1 tetrahedra lock in bending: docs/3d-solve.md) at ``H_BEAM_3D_MM``, and
    its linear solver 'auto' (by the dofs, :mod:`maepetsc.solve.linear`)."""
    if given.get("linear_solver") is None:
        out["linear_solver"] = LinearSolver.AUTO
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
    for k, v in (("width", WIDTH_MM), ("corner_radius", CORNER_RADIUS_MM), ("symmetry", Symmetry.Y0)):
        if out[k] is None:
            out[k] = v
    if given.get("h_beam") is None:
        out["h_beam"] = H_BEAM_3D_MM
    if given.get("u_degree") is None:
        out["u_degree"] = U_DEGREE_3D


def _check_dim(c) -> None:
    """``dim`` and the 3D keys: refused in 2D, checked against the beam in 3D."""
    if c.dim == 2:
        given = [k for k in DIM3_KEYS if getattr(c, k) is not None]
        if given:
            raise ConfigError(f"{given[0]} = {getattr(c, given[0])!r} is for dim = 3 only (this is a 2D run)")
        for i, m in enumerate(c.magnet or ()):
            if m.get("width_mm") is not None:
                raise ConfigError(f"magnet[{i}].width_mm = {m['width_mm']!r} is for dim = 3 only (this is a 2D run)")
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
    if c.symmetry is None and not c.mesh:
        raise ConfigError("symmetry = None: allowed are " + allowed(Symmetry))
    if c.box is not None and c.box[2] <= b / 2:
        raise ConfigError(f"box = {c.box!r} mm: in 3D d_z is also the box's half width, must exceed b/2 = {b / 2:g} mm")
    if c.region and c.mesh:
        raise ConfigError(f"region with mesh = {c.mesh!r} and dim = 3: a 3D mesh file has no beam groups; "
                          "regions in 3D are boxes x_mm, z_mm of the generated mesh")
    if c.magnet and c.mesh:
        raise ConfigError(f"magnet with mesh = {c.mesh!r} and dim = 3: a 3D mesh file has no magnet groups; "
                          "magnets in 3D are boxes center_mm, size_mm, width_mm of the generated mesh")
    for i, m in enumerate(c.magnet or ()):
        w = m.get("width_mm") or b
        if c.box is not None and w / 2 >= c.box[2]:
            raise ConfigError(f"magnet[{i}]: width {w:g} mm is not inside the air box (in 3D d_z = {c.box[2]:g} mm "
                              "is also the box's half width)")
    if c.far_field != FarField.BOX:
        raise ConfigError(f"far_field = {c.far_field!r} is not available with dim = 3")


def _check_beam(L, a) -> None:
    for name, v in (("length", L), ("thickness", a)):
        if v <= 0:
            raise ConfigError(f"{name} = {v!r} mm: must be > 0")
    if a >= L:
        raise ConfigError(f"thickness = {a!r} mm: must be below the length {L!r} mm")


def _mesh_file_keys(given, out: dict) -> None:
    """A mesh file excludes the mesh-generation keys (refused if given, None in ``out``); its
    unit is 'm' or 'mm'."""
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
    kelvin = c["far_field"] == FarField.KELVIN and not c["mesh"]
    return magnets.check_magnets(c["magnet"], c["length"], c["thickness"], bool(c["mesh"]),
                                 box_mm=c["box"], radius_mm=c["radius"] if kelvin else None, error=ConfigError)


def _check(c) -> None:
    """The checks of a complete config (``SolveConfig.__post_init__``: also after ``replace``)."""
    for key in SOLVE_KEYS:             # the enumerated keys and int choices (also after dataclasses.replace)
        check_allowed(key, getattr(c, key.name))
    if c.params == Params.FITTED and c.sample not in materials.FITTED:
        raise ConfigError(f"params = 'fitted' exists for sample 4 only, not for sample {c.sample}")
    if c.Ms is not None and c.Ms <= 0:
        raise ConfigError(f"Ms = {c.Ms!r}: must be > 0 (A/m)")
    if c.ms_law != MsLaw.LINEAR and c.Ms is None and materials.SAMPLES[c.sample][1] == 0.0:
        raise ConfigError(f"ms_law = {c.ms_law!r}: sample {c.sample} has no soft filler (phi_MS = 0); give Ms")
    if c.box is not None and c.far_field == FarField.KELVIN:
        raise ConfigError(f"box = {c.box!r} is for far_field = 'box' only (the air of far_field = 'kelvin' "
                          "is a disc, of the given radius): give one of them")
    if c.radius is not None and c.far_field != FarField.KELVIN:
        raise ConfigError(f"radius = {c.radius!r} is for far_field = 'kelvin' only")
    if c.radius is not None and c.mesh is not None:
        raise ConfigError(f"radius = {c.radius!r}: a mesh file ({c.mesh}) brings its own outer circle")
    if c.radius is not None and c.radius <= math.hypot(c.length / 2, c.thickness / 2):
        raise ConfigError(f"radius = {c.radius!r} mm: the disc centred at ({c.length / 2:g}, 0) mm must contain the "
                          f"beam (radius > {math.hypot(c.length / 2, c.thickness / 2):.4g} mm)")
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
    if c.magnet and c.ms_law != MsLaw.LINEAR:
        raise ConfigError(f"ms_law = {c.ms_law!r} with [[magnet]]: the saturating law is for the beam alone; "
                          "use ms_law = 'linear'")
    _check_dim(c)
    if c.gravity_steps < 1:
        raise ConfigError(f"gravity_steps = {c.gravity_steps!r}: must be >= 1")
    if abs(c.H0) > 200e3:
        warnings.warn(f"H0 = {c.H0:g} A/m is beyond 200 kA/m, far outside the paper's range", stacklevel=4)
    if c.air == Air.PAPER and not (1e-8 <= c.A <= 1e-3):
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
        # a copy by dataclasses.replace carries the old ``given`` and ``validated``: the keys it
        # changed are given now, and the keys filled from others are derived again (the default box
        # of a new length, params of a new sample), as by :meth:`replace`
        old = dict(self.validated)
        changed = [k for k in KEYS if _frozen(getattr(self, k)) != old.get(k, _frozen(KEYS[k].default))]
        if old and changed:
            fresh = validate({**self.given_dict(), **{k: getattr(self, k) for k in changed}})
            for f in (*KEYS, "given", "validated"):
                object.__setattr__(self, f, getattr(fresh, f))
            return
        _check(self)

    def __or__(self, changes) -> "SolveConfig":
        """``cfg | {"h_beam": 0.5}``: the derived config, validated again (as :meth:`replace`)."""
        return self.replace(**changes)

    def replace(self, **changes) -> "SolveConfig":
        """A derived config: the keys given to this one and ``changes``, validated again, so that
        defaults and keys filled from others (``params`` from ``sample``, the default ``box``
        from the beam, the 3D defaults) follow the change (``dataclasses.replace`` too)."""
        return validate({**self.given_dict(), **changes})

    @property
    def beam(self) -> geometry.Beam:
        """The reference beam (length, thickness and the interior mesh lines of the remanence
        segments and material regions)."""
        return geometry.beam_of(self)

    @property
    def mesh_spec(self) -> MeshSpec:
        """What mesh this case needs (SI), for :mod:`maepetsc.fem.meshing`."""
        mm = 1e-3
        kelvin = self.far_field == FarField.KELVIN
        return MeshSpec(
            dim=self.dim, beam=self.beam, file=self.mesh, file_unit=self.mesh_unit,
            h_beam_m=None if self.h_beam is None else self.h_beam * mm,
            h_far_m=None if self.h_far is None else self.h_far * mm,
            box_m=None if self.box is None or kelvin else tuple(b * mm for b in self.box),
            kelvin=kelvin, kelvin_radius_m=self.radius * mm if kelvin and self.radius is not None else None,
            width_m=None if self.width is None else self.width * mm,
            corner_radius_m=None if self.corner_radius is None else self.corner_radius * mm,
            symmetry=self.symmetry, magnets_m=tuple(magnets.rectangles_m(self.magnet)),
            magnet_widths_m=tuple(magnets.widths_m(self.magnet, self.width)) if self.dim == 3 else (),
            magnet_groups=tuple(magnets.group_names(self.magnet)), region_groups=regions.group_names_of(self.region),
            check_beam=not self.rigid, write_to=self.write_mesh)

    @property
    def air_domain(self) -> str:
        """The outer boundary of the air in words (summaries, logs): the box, the Kelvin disc or
        the mesh file's."""
        if self.mesh:
            return f"the mesh file's ({self.mesh})"
        if self.far_field == FarField.KELVIN:
            return f"Kelvin disc of radius {self.radius:g} mm about ({self.length / 2:g}, 0) mm"
        return f"box (d_left, d_right, d_z) = {list(self.box)} mm"

    def given_dict(self) -> dict:
        """The keys set by the user (validated values), without defaults or filled keys."""
        return {k: v for k, v in self.to_dict().items() if k in self.given}

    def to_dict(self) -> dict:
        """Plain dict (JSON-ready: lists stay lists) for files and hashes."""
        return {k: (list(v) if isinstance(v, list) else v) for k, v in ((k, getattr(self, k)) for k in KEYS)}


# The validated configuration of one solve: one field per key of SOLVE_KEYS (same names and
# units), frozen; ``dataclasses.replace(cfg, ...)`` and ``cfg.replace(...)`` re-validate.
SolveConfig = dataclasses.make_dataclass(
    "SolveConfig", [(k.name, k.annotation, dataclasses.field(default=None)) for k in SOLVE_KEYS]
    + [("given", tuple, dataclasses.field(default=(), compare=False, repr=False)),
       ("validated", tuple, dataclasses.field(default=(), compare=False, repr=False))],
    bases=(_ConfigMapping,), frozen=True, eq=True, namespace={"__hash__": None})
SolveConfig.__doc__ = "Validated solve configuration (SI at the interface: lengths mm, fields A/m, Pa)."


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


# the shape parameters of each elastic law, as run keys (kernels.constants.LAW_PARAMS's order)
LAW_KEYS = {ElasticLaw(name): names for name, names in zip(LAW_NAMES, LAW_PARAMS)}
SHAPE_KEYS = tuple(k for names in LAW_PARAMS for k in names)
LAW_KEYS_ALL = ("law",) + SHAPE_KEYS
# a nonzero shape modulus below this fraction of G was written as a ratio C/G, not in Pa: refused
SHAPE_TINY = 1e-4


def law_row(cfg, G_Pa: float, kappa: float) -> tuple[int, tuple]:
    """(law code, dimensionless shape parameters) of the kernels' parameter rows for a material
    (a config or a material dict of :func:`material`: ``law`` and its shape keys) of shear modulus
    ``G_Pa`` and ``kappa``: C01, C20, C30 relative to that G, Jm as it is; ValueError if inadmissible."""
    vals = [cfg[k] if k == "Jm" else cfg[k] / G_Pa for k in LAW_KEYS[cfg["law"]]]
    return check_law(str(cfg["law"]), vals, kappa)


def _check_law(out) -> None:
    """The elastic law's shape parameters: all of its own given, none of another law's, and
    admissible (kernels.constants.check_law) at the run's G and at every region's own law, G and
    kappa (a region's own law and keys are checked in :func:`maepetsc.model.regions.check_regions`)."""
    law = out["law"]
    own = LAW_KEYS[law]
    stray = [k for k in SHAPE_KEYS if k not in own and out[k] is not None]
    if stray:
        raise ConfigError(f"{stray[0]} = {out[stray[0]]!r} is a parameter of law = "
                          f"{next(str(l) for l, ks in LAW_KEYS.items() if stray[0] in ks)!r}, not of law = {str(law)!r}")
    missing = [k for k in own if out[k] is None]
    if missing:
        raise ConfigError(f"law = {str(law)!r} needs {' and '.join(own)} "
                          f"({'Pa' if missing[0] != 'Jm' else 'dimensionless'}): {missing[0]} is not given")
    if law == ElasticLaw.PENG_LANDEL and not any(r.get("law") for r in out["region"] or ()):
        return
    m = material(out)
    rows = [("", m)] + [(f"region[{i}]: ", regions.region_material(m, r)) for i, r in enumerate(out["region"] or ())]
    for where, r in rows:
        if r["law"] == ElasticLaw.PENG_LANDEL:
            continue
        tiny = [k for k in LAW_KEYS[r["law"]] if k != "Jm" and 0 < abs(r[k]) < SHAPE_TINY * r["G"]]
        if tiny:
            raise ConfigError(f"{where}{tiny[0]} = {r[tiny[0]]!r} Pa is below {SHAPE_TINY:g} G (G = {r['G']:g} Pa): "
                              f"the shape moduli are in Pa, not relative to G (C/G = 0.1 is {0.1 * r['G']:g} Pa)")
        try:
            law_row(r, r["G"], r["kappa"])
        except ValueError as e:
            raise ConfigError(f"{where}{e} (at G = {r['G']:g} Pa)") from None


def material(cfg) -> dict:
    """SI material of the case: the sample's values with the overrides applied, and the elastic
    law with its shape parameters (``law``, e.g. ``C20``, ``C30``: the keys of :func:`law_row`)."""
    m = materials.sample_params(cfg["sample"], cfg["params"])
    for k in ("G", "Mr", "chi0", "rho", "kappa", "Ms"):
        if cfg.get(k) is not None:
            m[k] = cfg[k]
    m["ms_law"] = cfg["ms_law"]
    m["law"] = ElasticLaw(cfg["law"])
    m.update({k: cfg[k] for k in LAW_KEYS[m["law"]]})
    return m
