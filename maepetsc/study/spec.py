"""A study file: its schema, cases and branches, and the hash that says whether a branch is up to date.

A study is many cantilever cases along load paths, with resume, tables, figures and a report
(:mod:`maepetsc.study.runner` runs it).

A study file (TOML) names the cases (sample, params), the air models and the fields H0
to keep; every other solve key of :mod:`maepetsc.model.config` goes into its ``[solve]`` table
and applies to every case (one mesh for the whole study). Example (``runs/paper.toml``)::

    output = "out/paper"
    H0 = [-40e3, -20e3, 0.0, 20e3, 40e3]        # A/m; 0 is the gravity state
    air = ["extension", "paper"]
    cases = [{ sample = 1, params = "formula" }, { sample = 4, params = "fitted" }]
    [solve]
    h_beam = 0.5
    box = [60.0, 60.0, 90.0]
    [figures]
    field_case = { sample = 4, params = "fitted", air = "extension", H0 = -40e3 }

Each case (sample, params, air) is solved along the load path of
:mod:`maepetsc.solve.loadpath`: gravity, then two branches from that state, 0 -> max(H0) and
0 -> min(H0), keeping every requested field on the way (two-level for the extension air model
when ``path_h_beam`` is coarser than the study mesh). A branch is the unit of resume: its results are stored with a hash of its
settings in ``cases/<case>/branch_<kind>.json`` and recomputed only when missing or
different (or with ``force``). A branch that cannot proceed (ContinuationError) is a
result too: it is stored with the last field reached and reported, never hidden.

A case with ``dim = 3`` (in ``[solve]`` or the case; ``[solve.2d]`` / ``[solve.3d]`` hold keys
for the cases of one dimension) is the 3D beam of :mod:`maepetsc.fem.generate3d`, single-level,
without modal frequencies (docs/study.md, 3D cases).
"""
from __future__ import annotations

import hashlib
import json
import math
from dataclasses import dataclass, field
from pathlib import Path

from maepetsc.model import config as cfgmod, quantity
from maepetsc.model.config import ConfigError, Key
from maepetsc.model.runs import run_file
from maepetsc.study.reference import case_obstacle
from maepetsc.version import __version__


# the study file's schema: types and defaults checked by cfgmod.check_table, the entries by parse()
STUDY_KEYS = [
    Key("title", str, "maepetsc study", "a title for the report"),
    Key("output", str, "out/paper", "output directory (default out/paper; the command line's -o overrides it)"),
    Key("H0", list, None, "applied fields to keep, A/m (list; 0 = the gravity state)"),
    Key("air", list, ["extension"], "air models to run (list of 'extension', 'paper')"),
    Key("cases", list, None, "list of tables {sample, params, and material overrides G, Mr, chi0, rho, kappa, "
        "gravity, ms_law, Ms; name, Mr_angle, remanence, region, magnet, length, thickness for other "
        "cantilevers}"),
    Key("H0_angle", list, None, "field directions, degrees from +x towards +z (list; default the solve key, "
        "90): every case at every angle"),
    Key("magnet_gap_mm", list, None, "gaps between the beam's bottom face and the top of its [[magnet]] "
        "rectangles, mm (list): every case at every gap, its magnets moved vertically (docs/magnets.md)"),
    Key("solve", dict, {}, "table of solve keys applied to every case (mesh, box, continuation, A, ...); "
        "sub-tables [solve.extension] / [solve.paper] for one air model, [solve.2d] / [solve.3d] for the cases "
        "of one dimension (dim = 3 in [solve] or in a case)"),
    Key("figures", dict, {}, "table: field_case = {sample, params, air, H0} for the strain and field maps"),
    Key("distribute", str, "cases", "how ranks share the work: 'cases' (default: whole cases per rank, each on "
        "one rank) or 'mesh' (every case partitioned over all ranks, for meshes too large for one rank)"),
    Key("elastica", bool, False, "compare every row with the hard-magnetic elastica of its beam (the load "
        "mu0 Mr H0 A L^2 / EI, tips over L, the self-field effect; figures/elastica.png; docs/literature.md): "
        "cases without gravity, remanence along the axis"),
]


DISTRIBUTE = ("cases", "mesh")


CASE_KEYS = ("sample", "params", "G", "Mr", "chi0", "rho", "kappa", "gravity", "name", "Mr_angle", "remanence",
             "region", "magnet", "length", "thickness", "ms_law", "Ms", "dim", "field_model", "h_beam", "path_h_beam") \
    + cfgmod.DIM3_KEYS + cfgmod.LAW_KEYS_ALL


# [solve.2d] / [solve.3d]: solve keys for the cases of one dimension (e.g. their meshes)
DIM_TABLES = {"2d": 2, "3d": 3}


# per-case or per-path keys the study sets itself, and output keys of a single solve
NOT_IN_SOLVE = ("sample", "params", "air", "H0", "output", "json", "write_mesh", "rigid")


NOT_HASHED = ("H0", "output", "json", "write_mesh", "linear_solver")  # linear_solver: the same states (docs/3d-solver.md)


FIGURE_KEYS = ("sample", "params", "air", "H0")


MESH_KEYS = ("mesh", "h_beam", "h_far", "box", "far_field", "radius", "length", "thickness", "remanence", "region",
             "magnet", "dim") + cfgmod.DIM3_KEYS


# keys added after a study's results were stored: at their defaults they leave its hash as it was
HASHED_IF_SET = ("far_field", "radius", "ms_law", "Ms", "motion_model", "field_model") + cfgmod.GENERAL_KEYS \
    + ("dim",) + cfgmod.DIM3_KEYS + cfgmod.LAW_KEYS_ALL


# their values that leave a hash as it was where the key's default is filled in by validate
UNHASHED_VALUE = {"far_field": "box"}


DEFAULT_OUTPUT = "out/paper"


@dataclass
class Case:
    """One (sample, params, air) of the study: its validated solve config and branches."""
    name: str
    group: str                       # sample and params (or the case's name), without the air model
    cfg: cfgmod.SolveConfig
    branches: dict = field(default_factory=dict)   # kind -> list of H0 targets
    family: str = ""                 # the group without the field angle of an H0_angle list
    gap_mm: float | None = None      # the magnet gap of a magnet_gap_mm list

    def branch_hash(self, kind: str) -> str:
        return settings_hash(self.cfg, self.branches[kind])


@dataclass
class Study:
    title: str
    output: str
    H0: list
    air: list
    cases: list                      # of Case
    solve: dict
    field_case: dict | None
    source: str | None = None
    solve_air: dict = field(default_factory=dict)   # air model -> solve keys for that model only
    solve_dim: dict = field(default_factory=dict)   # dimension (2, 3) -> solve keys for its cases only
    distribute: str = "cases"
    elastica: bool = False           # every row against the hard-magnetic elastica (study.reference)


def settings_hash(cfg: dict, targets: list) -> str:
    """Hash of everything that determines a branch's results."""
    keep = {k: v for k, v in cfg.items() if k not in NOT_HASHED
            and not (k in HASHED_IF_SET and v == UNHASHED_VALUE.get(k, cfgmod.KEYS[k].default))}
    blob = json.dumps({"cfg": keep, "targets": [float(t) for t in targets], "maepetsc": __version__},
                      sort_keys=True)
    return hashlib.sha256(blob.encode()).hexdigest()[:16]


def case_name(sample: int, params: str) -> str:
    return f"s{sample}-{params}"


def _branches(H0: list) -> dict:
    out = {}
    if 0.0 in H0:
        out["zero"] = [0.0]
    pos = sorted(h for h in H0 if h > 0)
    neg = sorted((h for h in H0 if h < 0), reverse=True)
    if pos:
        out["pos"] = pos
    if neg:
        out["neg"] = neg
    return out


def _number_list(name, value, kind=None) -> list:
    """A non-empty list of distinct finite numbers (e.g. field angles in degrees); with ``kind``
    (:mod:`maepetsc.model.quantity`: 'angle', 'length') also values with their units."""
    if not isinstance(value, list) or not value:
        raise ConfigError(f"{name} = {value!r}: expected a non-empty list")
    if kind:
        try:
            value = [quantity.parse(v, kind) for v in value]
        except ValueError as e:
            raise ConfigError(f"{name} = {value!r}: {e}") from None
    if any(isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) for v in value):
        raise ConfigError(f"{name} = {value!r}: expected finite numbers")
    if len(set(value)) != len(value):
        raise ConfigError(f"{name} = {value!r}: values must be distinct")
    return [v if isinstance(v, quantity.Checked) else float(v) for v in value]


def at_gap(keys: dict, solve: dict, gap_mm: float, where: str) -> dict:
    """``keys`` with the case's (else [solve]'s) built-in magnets moved vertically together so that
    the top of the highest is ``gap_mm`` below the beam's bottom face z = -a/2."""
    mags = keys.get("magnet", solve.get("magnet"))
    if not isinstance(mags, list) or not mags or not all(isinstance(m, dict) and "center_mm" in m for m in mags):
        raise ConfigError(f"{where}: magnet_gap_mm needs [[magnet]] rectangles (center_mm, size_mm) in the case "
                          "or in [solve]")
    a = float(keys.get("thickness", solve.get("thickness", cfgmod.A_MM)))
    try:
        top = max(float(m["center_mm"][1]) + 0.5 * float(m["size_mm"][1]) for m in mags)
    except (KeyError, TypeError, IndexError, ValueError):
        raise ConfigError(f"{where}: magnet = {mags!r}: expected center_mm = [x, z], size_mm = [w, h]") from None
    dz = -a / 2 - gap_mm - top
    moved = [dict(m, center_mm=[m["center_mm"][0], m["center_mm"][1] + dz]) for m in mags]
    return {**keys, "magnet": moved}


def parse(spec: dict, source: str | None = None) -> Study:
    """Validate a study dict (from TOML); raises ConfigError naming the offending key and value."""
    if isinstance(spec.get("H0_angle"), (int, float, str)) and not isinstance(spec["H0_angle"], bool):
        spec = dict(spec, H0_angle=[spec["H0_angle"]])          # one angle may be given bare
    spec = cfgmod.check_table(STUDY_KEYS, spec, label="study key")
    title = spec["title"]
    output = spec["output"]
    if not output:
        raise ConfigError(f"output = {output!r}: expected a directory name")
    if spec["H0"] is None:
        raise ConfigError("study key 'H0' is missing (list of fields in A/m)")
    H0 = sorted(cfgmod.field_list("H0", spec["H0"]))
    air = spec["air"]
    if not air or len(set(air)) != len(air) or any(a not in ("extension", "paper") for a in air):
        raise ConfigError(f"air = {air!r}: expected a list of distinct 'extension', 'paper'")
    solve = dict(spec["solve"])
    per_air = {a: solve.pop(a) for a in ("extension", "paper") if isinstance(solve.get(a), dict)}
    per_dim = {DIM_TABLES[t]: solve.pop(t) for t in DIM_TABLES if t in solve}
    _check_solve_keys(solve, "solve")
    for d, t in per_dim.items():
        where = f"solve.{d}d"
        if not isinstance(t, dict):
            raise ConfigError(f"{where} = {t!r}: expected a table of solve keys for the {d}D cases")
        if "dim" in t:
            raise ConfigError(f"{where}.dim: the table's dimension is its name; set dim in [solve] or in a case")
        _check_solve_keys(t, where)
    for a, t in per_air.items():
        _check_solve_keys(t, f"solve.{a}")
        try:
            cfgmod.validate({**solve, **t, "air": a})
        except ConfigError as e:
            raise ConfigError(f"solve.{a}: {e}") from None
    raw_cases = spec["cases"]
    if not isinstance(raw_cases, list) or not raw_cases or not all(isinstance(c, dict) for c in raw_cases):
        raise ConfigError(f"cases = {raw_cases!r}: expected a non-empty list of tables {{sample = N, ...}}")
    cases, names = [], set()
    branches = _branches(H0)
    angles = [None]
    if spec["H0_angle"] is not None:
        angles = _number_list("H0_angle", spec["H0_angle"], "angle")
        if "H0_angle" in solve or any("H0_angle" in t for t in per_air.values()):
            raise ConfigError("H0_angle is a study key here (a list of angles): not also in [solve]")
    gaps = [None]
    if spec["magnet_gap_mm"] is not None:
        gaps = _number_list("magnet_gap_mm", spec["magnet_gap_mm"], "length")
        if min(gaps) <= 0:
            raise ConfigError(f"magnet_gap_mm = {spec['magnet_gap_mm']!r}: gaps must be > 0 mm")
    for i, c in enumerate(raw_cases):
        for k in c:
            if k not in CASE_KEYS:
                raise ConfigError(f"cases[{i}].{k}: unknown case key (allowed: {', '.join(CASE_KEYS)}; "
                                  "mesh and solver keys go into [solve])")
        if "sample" not in c:
            raise ConfigError(f"cases[{i}] = {c!r}: 'sample' is missing")
        label = c.get("name")
        if label is not None and (not isinstance(label, str) or not label.replace("-", "").replace("_", "").isalnum()):
            raise ConfigError(f"cases[{i}].name = {label!r}: expected a name of letters, digits, '-' and '_'")
        keys = {k: v for k, v in c.items() if k != "name"}
        for a in air:
            for ang in angles:
                for gap in gaps:
                    kg = keys if gap is None else at_gap(keys, solve, gap, f"cases[{i}]")
                    dim = kg.get("dim", per_air.get(a, {}).get("dim", solve.get("dim", 2)))
                    try:
                        cfg = cfgmod.validate({**solve, **per_dim.get(dim, {}), **per_air.get(a, {}), **kg, "air": a,
                                               "H0": 0.0, **({} if ang is None else {"H0_angle": ang})})
                    except ConfigError as e:
                        raise ConfigError(f"cases[{i}]{'' if gap is None else f' at magnet gap {gap:g} mm'}: {e}") \
                            from None
                    family = label or case_name(cfg.sample, cfg.params) + ("-3d" if cfg.dim == 3 else "")
                    group = (family if ang is None else f"{family}-a{ang:g}") + ("" if gap is None else f"-g{gap:g}")
                    name = f"{group}-{a}"
                    if name in names:
                        raise ConfigError(f"cases[{i}] = {c!r}: case {name!r} appears twice (give it a name)")
                    names.add(name)
                    cases.append(Case(name=name, group=group, cfg=cfg, branches=dict(branches), family=family,
                                      gap_mm=gap))
    figs = spec["figures"]
    if any(k != "field_case" for k in figs):
        raise ConfigError(f"figures = {figs!r}: allowed key is field_case = {{sample, params, air, H0}}")
    fc = figs.get("field_case", {"sample": 4, "params": "fitted", "air": "extension", "H0": -40e3})
    if not isinstance(fc, dict) or set(fc) - set(FIGURE_KEYS) or "sample" not in fc or "H0" not in fc:
        raise ConfigError(f"figures.field_case = {fc!r}: expected {{sample, params, air, H0}}")
    fc = {"air": "extension", **fc}
    try:
        fcfg = cfgmod.validate({"sample": fc["sample"], "params": fc.get("params"), "air": fc["air"],
                                "H0": fc["H0"]})
    except ConfigError as e:
        raise ConfigError(f"figures.field_case: {e}") from None
    fc = {"sample": fcfg.sample, "params": fcfg.params, "air": fcfg.air, "H0": fcfg.H0}
    distribute = spec["distribute"]
    if distribute not in DISTRIBUTE:
        raise ConfigError(f"distribute = {distribute!r}: expected one of {', '.join(map(repr, DISTRIBUTE))}")
    if spec["elastica"]:
        for c in cases:
            why = case_obstacle(c.cfg)
            if why:
                raise ConfigError(f"elastica = true: case {c.name!r} is not an elastica beam: {why}")
    return Study(title=title, output=output, H0=H0, air=list(air), cases=cases, solve=solve, solve_air=per_air,
                 solve_dim=per_dim,
                 field_case=fc, source=source, distribute=distribute, elastica=spec["elastica"])


def _check_solve_keys(table: dict, where: str, mesh_ok: bool = True) -> None:
    for k in table:
        if k in NOT_IN_SOLVE:
            why = "set by the study itself (use the study keys H0/air/cases)"
            raise ConfigError(f"{where}.{k}: {why}, not allowed in [{where}]")
        if k not in cfgmod.KEYS:
            raise ConfigError(f"unknown solve key {where}.{k} (allowed: "
                              f"{', '.join(sorted(set(cfgmod.KEYS) - set(NOT_IN_SOLVE)))}"
                              + ("; tables [solve.extension], [solve.paper] for one air model" if mesh_ok else "")
                              + ")")
        if not mesh_ok and k in MESH_KEYS:
            raise ConfigError(f"{where}.{k}: the mesh is shared by all cases; set it in [solve]")


def load(path: str) -> Study:
    return parse(cfgmod.load_toml(path), source=str(path))


def default_study_file() -> Path:
    """``runs/paper.toml`` next to the package (the project is installed editable)."""
    return run_file("paper.toml")
