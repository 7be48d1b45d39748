"""A convergence file: its schema (the case, one table per series), checked, and the configuration
of each level of a series (:func:`level_config`).
"""
from __future__ import annotations

import math

from maepetsc.model import config as cfgmod, geometry
from maepetsc.model.config import Key

# the quantities of every level's table
QUANTITIES = ("tip_uz_mm", "tip_ux_mm", "energy_J_per_m")
# and of a rigid case's (rigid = true): the body mean of H_x (quantities.body_means)
RIGID_QUANTITIES = ("H_mean_x_A_per_m",)
# the solver work of a level's target (its ``counts``, perf.work_counts) also in results.csv
WORK_COLUMNS = ("numeric_factorization", "triangular_solve", "krylov_iterations")
THRESHOLDS = (5e-3, 1e-3)     # relative tip errors whose cost the degree comparison reports
SERIES = {
    "mesh": ("h_beam", "element size in the beam, mm"),
    "box": ("scale", "air box scale factor (x model.md's reference box L L 1.5L: 60 60 90 mm for the 60 mm beam)"),
    "kelvin": ("radius", "radius of the Kelvin image disc (far_field = 'kelvin'), mm"),
    "extension": ("motion_exponent", "mesh-motion stiffening exponent p"),
    "paper": ("A", "fictitious air stiffness A of the paper model"),
}


# the convergence file's schema (cfgmod.check_table): the case and one table per series
TOP_KEYS = [Key("output", str, "out/convergence", "output directory"),
            Key("case", dict, {}, "solve keys of the case; H0 a list of fields (A/m)")] + [
    Key(name, dict, None, f"series of {help_}") for name, (_, help_) in SERIES.items()]


DEGREES = (1, 2)


def load(path: str) -> dict:
    spec = {k: v for k, v in cfgmod.check_table(TOP_KEYS, cfgmod.load_toml(path), source=path).items()
            if v is not None}
    case = dict(spec["case"])
    try:
        H0 = cfgmod.field_list("case.H0", case.pop("H0", [-40e3, 40e3]))
    except cfgmod.ConfigError as e:
        raise cfgmod.ConfigError(f"{path}: {e}") from None
    if "u_degree" in case:
        _check_degree(path, "case.u_degree", case["u_degree"], allow_list=False)
    cfgmod.validate(case)   # checks the common keys early
    series, comparison = {}, None
    for name, (param, _) in SERIES.items():
        if name not in spec:
            continue
        s = dict(spec[name])
        if name == "mesh":
            sub, comparison = _mesh_series(path, s, [float(h) for h in H0], case)
            series.update(sub)
            continue
        if "u_degree" in s:
            _check_degree(path, f"{name}.u_degree", s["u_degree"], allow_list=False)
        vals = s.pop(param, None)
        _check_levels(path, name, param, vals)
        extra = {}
        if name == "kelvin" and "mean_from" in s:
            m = s.pop("mean_from")
            if isinstance(m, bool) or not isinstance(m, (int, float)) or not math.isfinite(m) or m < 0:
                raise cfgmod.ConfigError(f"{path}: kelvin.mean_from = {m!r}: expected a radius in mm >= 0")
            extra["mean_from"] = float(m)
        cfgmod.validate(case | s)
        series[name] = {"kind": name, "values": [float(v) for v in vals], "overrides": s, **extra}
    if not series:
        raise cfgmod.ConfigError(f"{path}: no series ({', '.join(SERIES)}) to run")
    return {"path": path, "output": spec.get("output", "out/convergence"), "case": case,
            "H0": [float(h) for h in H0], "series": series, "comparison": comparison}


def _check_levels(path, name, param, vals):
    if not isinstance(vals, list) or len(vals) < 2:
        raise cfgmod.ConfigError(f"{path}: {name}.{param} = {vals!r}: expected a list of at least 2 values")
    for v in vals:
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) or v <= 0:
            raise cfgmod.ConfigError(f"{path}: {name}.{param} contains {v!r}: values must be numbers > 0")


def _check_degree(path, key, value, allow_list=True):
    """A displacement degree (1 or 2), or with ``allow_list`` a list of distinct degrees."""
    def ok(d):
        return isinstance(d, int) and not isinstance(d, bool) and d in DEGREES
    what = "1, 2 or a list of them (e.g. [1, 2])" if allow_list else "1 or 2 (a list of degrees only in [mesh])"
    if isinstance(value, list):
        if not allow_list or not value or not all(ok(d) for d in value) or len(set(value)) != len(value):
            raise cfgmod.ConfigError(f"{path}: {key} = {value!r}: expected {what}, each degree once")
        return list(value)
    if not ok(value):
        raise cfgmod.ConfigError(f"{path}: {key} = {value!r}: expected {what}")
    return value


def _mesh_series(path, s, H0, case):
    """The [mesh] table: one series ``mesh`` (scalar or no u_degree, as before), or with a list
    ``u_degree`` one series ``mesh_p<d>`` per degree plus the comparison's settings."""
    degrees = s.pop("u_degree", None)
    per = {k: s.pop(k) for k in [k for k in s if k.startswith("h_beam_p")]}
    reference = s.pop("reference", None)
    if not isinstance(degrees, list):
        if degrees is not None:
            s["u_degree"] = _check_degree(path, "mesh.u_degree", degrees)
        extra = sorted(per) + (["reference"] if reference is not None else [])
        if extra:
            raise cfgmod.ConfigError(f"{path}: mesh.{extra[0]} needs a list mesh.u_degree (e.g. [1, 2]): "
                                     "it belongs to the degree comparison")
        vals = s.pop("h_beam", None)
        _check_levels(path, "mesh", "h_beam", vals)
        cfgmod.validate(case | s)
        return {"mesh": {"kind": "mesh", "values": [float(v) for v in vals], "overrides": s}}, None
    degrees = _check_degree(path, "mesh.u_degree", degrees)
    for k in per:
        if k not in [f"h_beam_p{d}" for d in degrees]:
            raise cfgmod.ConfigError(f"{path}: mesh.{k}: no such degree in mesh.u_degree = {degrees!r} "
                                     f"(allowed: {', '.join(f'h_beam_p{d}' for d in degrees)})")
    common = s.pop("h_beam", None)
    series = {}
    for d in degrees:
        key = f"h_beam_p{d}" if f"h_beam_p{d}" in per else "h_beam"
        vals = per.get(key, common)
        if vals is None:
            raise cfgmod.ConfigError(f"{path}: mesh: no element sizes for P{d}: give mesh.h_beam or mesh.h_beam_p{d}")
        _check_levels(path, "mesh", key, vals)
        ov = dict(s, u_degree=d)
        cfgmod.validate(case | ov)
        series[f"mesh_p{d}"] = {"kind": "mesh", "values": [float(v) for v in vals], "overrides": ov, "degree": d}
    if reference is not None:
        ref = reference if isinstance(reference, list) else [reference]
        bad = (len(ref) != len(H0) or not all(isinstance(r, (int, float)) and not isinstance(r, bool)
                                              and math.isfinite(r) and r != 0 for r in ref))
        if bad:
            raise cfgmod.ConfigError(f"{path}: mesh.reference = {reference!r}: expected the reference tip u_z "
                                     f"in mm, one nonzero number per case.H0 ({len(H0)} field(s))")
        reference = [float(r) for r in ref]
    return series, {"degrees": degrees, "reference": reference}


def level_config(spec, name, value) -> dict:
    c = dict(spec["case"]) | spec["series"][name]["overrides"]
    name = spec["series"][name].get("kind", name)
    if name == "mesh":
        c["h_beam"] = value
    elif name == "box":
        box = c.get("box") or geometry.beam_of(cfgmod.validate(c)).reference_box_mm()
        c["box"] = [b * value for b in box]
    elif name == "kelvin":
        c.pop("box", None)
        c["far_field"] = "kelvin"
        c["radius"] = value
    elif name == "extension":
        c["air"] = "extension"
        c["motion_exponent"] = value
    elif name == "paper":
        c["air"] = "paper"
        c["A"] = value
    return cfgmod.validate(c)
