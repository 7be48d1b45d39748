"""The benchmark file (``runs/bench.toml``): its schema and defaults per benchmark, checked in one place."""
from __future__ import annotations

from maepetsc.bench.solve import SOLVE_CASE
from maepetsc.model import config as cfgmod, quantity
from maepetsc.model.config import Key
from maepetsc.model.runs import run_file


ORDERINGS_DEFAULT = {"h_beam": 0.16, "ranks": [1, 2], "icntl_7": [0, 2, 3, 4, 5, 6, 7], "parallel": [1, 2],
                     "petsc_orderings": []}


# bench rows (maepetsc.bench.rows): the two reference rows' meshes (box 60 60 90 mm) and fields
ROWS_DEFAULT = {"repeats": 3, "petsc_options": [],
                "paper": {"h_beam": 0.625, "box": [60.0, 60.0, 90.0], "H0": -20000.0},
                "extension": {"h_beam": 0.25, "box": [60.0, 60.0, 90.0], "H0": -40000.0}}


# bench study (maepetsc.bench.study): a study file as whole mpirun processes ("": the default study)
STUDY_DEFAULT = {"file": "", "ranks": 2, "warmup": 1, "repeats": 3, "petsc_options": []}


# bench mesh3d (maepetsc.bench.mesh3d): the 3D meshes' sizes and quality
MESH3D_DEFAULT = {"h_beam": [2.0, 1.0, 0.5], "symmetry": ["y0", "none"], "corner_radius": 2.0}


# bench sphere3d (maepetsc.bench.sphere3d): the field inside a sphere on 3D meshes
SPHERE3D_DEFAULT = {"h": [0.5, 0.33, 0.25, 0.167, 0.125], "box": [8.0, 16.0], "R_mm": 5.0}


SCALING_KEYS = [
    Key("output", str, "out/bench", "output directory (bench.json, bench.md, bench.png, runs/)"),
    Key("h_beam", list, [0.45, 0.16], "element sizes in the beam, mm (dofs grow about as h_beam^-1.8)"),
    Key("ranks", list, [1, 2], "MPI rank counts of every size"),
    Key("repeats", int, 1, "runs of every configuration; the fastest is kept"),
    Key("write_fields", bool, True, "write the fields (-o DIR) to time the output"),
    Key("keep_fields", bool, False, "keep the fields.vtu files of the runs"),
    Key("threads", int, 1, "BLAS/OpenMP/Numba threads per rank"),
    Key("timeout_s", float, 7200.0, "time limit of one run, s"),
    Key("petsc_options", list, [], "PETSc options of every run, e.g. ['-mat_mumps_icntl_7', '5']"),
    Key("mpirun", list, ["mpirun"], "MPI launcher command (the rank count follows as -n R)"),
    Key("case", dict, dict(SOLVE_CASE), "solve keys of the case (sample, params, H0, box, path_h_beam, ...)"),
    Key("orderings", dict, ORDERINGS_DEFAULT, "bench orderings: h_beam, ranks, icntl_7 (MUMPS sequential "
        "orderings), parallel (ICNTL(29) values run with ICNTL(28) = 2 on more than 1 rank), petsc_orderings "
        "(PETSc's -pc_factor_mat_ordering_type, given to MUMPS as ICNTL(7) = 1)"),
    Key("rows", dict, ROWS_DEFAULT, "bench rows: repeats (processes per row, the median kept), petsc_options "
        "(of every row), paper and extension (the rows' meshes and fields: h_beam, box in mm, H0 in A/m)"),
    Key("study", dict, STUDY_DEFAULT, "bench study: file (study TOML; \"\": the default study), ranks, warmup "
        "(runs not counted), repeats (runs counted, the median kept), petsc_options (of every run)"),
    Key("mesh3d", dict, MESH3D_DEFAULT, "bench mesh3d: h_beam (mm, list), symmetry (list of 'y0', 'none'), "
        "corner_radius (mm)"),
    Key("sphere3d", dict, SPHERE3D_DEFAULT, "bench sphere3d: h (h_sphere / R, list), box (half side of the air "
        "cube / R, list), R_mm (the sphere's radius)"),
]


def default_config_file() -> str:
    """``runs/bench.toml`` next to the package (the project is installed editable)."""
    return str(run_file("bench.toml"))


def load_scaling_config(path=None) -> dict:
    """``runs/bench.toml``-style file -> validated config (defaults for missing keys)."""
    spec = cfgmod.load_toml(path) if path else {}
    cfg = cfgmod.check_table(SCALING_KEYS, spec, source=str(path))
    cfg["orderings"] = dict(ORDERINGS_DEFAULT, **cfg["orderings"])
    cfg["rows"] = _check_rows(dict(ROWS_DEFAULT, **cfg["rows"]), path)
    cfg["study"] = _check_study(dict(STUDY_DEFAULT, **cfg["study"]), path)
    cfg["mesh3d"] = _check_mesh3d(dict(MESH3D_DEFAULT, **cfg["mesh3d"]), path)
    cfg["sphere3d"] = _check_sphere3d(dict(SPHERE3D_DEFAULT, **cfg["sphere3d"]), path)
    for k in (k for k in SCALING_KEYS if k.type is list):
        if not isinstance(cfg[k.name], list):
            raise cfgmod.ConfigError(f"{path}: {k.name} = {cfg[k.name]!r}: expected a list ({k.help})")
    try:
        sizes = [quantity.length_mm(h) for h in cfg["h_beam"]]
    except ValueError:
        sizes = []
    if not sizes or not all(h > 0 for h in sizes):
        raise cfgmod.ConfigError(f"{path}: h_beam = {cfg['h_beam']!r}: expected a list of sizes > 0 (mm, or "
                                 "with a unit: 0.5mm)")
    if not cfg["ranks"] or not all(isinstance(n, int) and n >= 1 for n in cfg["ranks"]):
        raise cfgmod.ConfigError(f"{path}: ranks = {cfg['ranks']!r}: expected a list of integers >= 1")
    if cfg["repeats"] < 1 or cfg["threads"] < 1:
        raise cfgmod.ConfigError(f"{path}: repeats and threads must be >= 1")
    bad = [k for k in ("h_beam", "json", "output", "mesh", "write_mesh") if k in cfg["case"]]
    if bad:
        raise cfgmod.ConfigError(f"{path}: case.{bad[0]} is set by the benchmark itself")
    cfgmod.validate(cfg["case"])
    o = cfg["orderings"]
    extra = sorted(set(o) - {"h_beam", "ranks", "icntl_7", "parallel", "petsc_orderings"})
    if extra:
        raise cfgmod.ConfigError(f"{path}: orderings: unknown key(s) {extra}")
    cfg["h_beam"] = sizes
    cfg["path"] = path
    return cfg


def _check_rows(r: dict, path) -> dict:
    """The ``[rows]`` table with its meshes' defaults filled in; ConfigError for a bad entry."""
    extra = sorted(set(r) - set(ROWS_DEFAULT))
    if extra:
        raise cfgmod.ConfigError(f"{path}: rows: unknown key(s) {extra}")
    if not isinstance(r["repeats"], int) or r["repeats"] < 1:
        raise cfgmod.ConfigError(f"{path}: rows.repeats = {r['repeats']!r}: expected an integer >= 1")
    if not isinstance(r["petsc_options"], list):
        raise cfgmod.ConfigError(f"{path}: rows.petsc_options = {r['petsc_options']!r}: expected a list")
    for key in ("paper", "extension"):
        if not isinstance(r[key], dict):
            raise cfgmod.ConfigError(f"{path}: rows.{key} = {r[key]!r}: expected a table (h_beam, box, H0)")
        m = dict(ROWS_DEFAULT[key], **r[key])
        bad = sorted(set(m) - set(ROWS_DEFAULT[key]))
        if bad:
            raise cfgmod.ConfigError(f"{path}: rows.{key}: unknown key(s) {bad}")
        try:
            cfgmod.validate({"sample": 4, "params": "fitted", "air": key, "far_field": "box", **m})
        except cfgmod.ConfigError as e:
            raise cfgmod.ConfigError(f"{path}: rows.{key}: {e}") from None
        r[key] = m
    return r


def _check_study(st: dict, path) -> dict:
    """The ``[study]`` table with its defaults filled in; ConfigError for a bad entry."""
    extra = sorted(set(st) - set(STUDY_DEFAULT))
    if extra:
        raise cfgmod.ConfigError(f"{path}: study: unknown key(s) {extra}")
    if not isinstance(st["file"], str):
        raise cfgmod.ConfigError(f"{path}: study.file = {st['file']!r}: expected a path (\"\": the default study)")
    for key, low in (("ranks", 1), ("warmup", 0), ("repeats", 1)):
        v = st[key]
        if not isinstance(v, int) or isinstance(v, bool) or v < low:
            raise cfgmod.ConfigError(f"{path}: study.{key} = {v!r}: expected an integer >= {low}")
    if not isinstance(st["petsc_options"], list):
        raise cfgmod.ConfigError(f"{path}: study.petsc_options = {st['petsc_options']!r}: expected a list")
    return st


def _check_mesh3d(t: dict, path) -> dict:
    """The ``[mesh3d]`` table with its defaults filled in; ConfigError for a bad entry."""
    extra = sorted(set(t) - set(MESH3D_DEFAULT))
    if extra:
        raise cfgmod.ConfigError(f"{path}: mesh3d: unknown key(s) {extra}")
    h = t["h_beam"]
    if not isinstance(h, list) or not h or not all(isinstance(x, (int, float)) and not isinstance(x, bool) and x > 0
                                                   for x in h):
        raise cfgmod.ConfigError(f"{path}: mesh3d.h_beam = {h!r}: expected a list of sizes > 0 (mm)")
    s = t["symmetry"]
    if not isinstance(s, list) or not s or not all(x in ("y0", "none") for x in s):
        raise cfgmod.ConfigError(f"{path}: mesh3d.symmetry = {s!r}: expected a list of 'y0', 'none'")
    for x in h:
        try:
            cfgmod.validate({"dim": 3, "h_beam": float(x), "corner_radius": t["corner_radius"]})
        except cfgmod.ConfigError as e:
            raise cfgmod.ConfigError(f"{path}: mesh3d: {e}") from None
    return t


def _check_sphere3d(t: dict, path) -> dict:
    """The ``[sphere3d]`` table with its defaults filled in; ConfigError for a bad entry."""
    extra = sorted(set(t) - set(SPHERE3D_DEFAULT))
    if extra:
        raise cfgmod.ConfigError(f"{path}: sphere3d: unknown key(s) {extra}")
    for k in ("h", "box"):
        v = t[k]
        if not isinstance(v, list) or not v or not all(isinstance(x, (int, float)) and not isinstance(x, bool)
                                                       and x > 0 for x in v):
            raise cfgmod.ConfigError(f"{path}: sphere3d.{k} = {v!r}: expected a list of numbers > 0")
    if min(t["box"]) <= 1:
        raise cfgmod.ConfigError(f"{path}: sphere3d.box = {t['box']!r}: the cube must contain the sphere (box > 1)")
    r = t["R_mm"]
    if isinstance(r, bool) or not isinstance(r, (int, float)) or not r > 0:
        raise cfgmod.ConfigError(f"{path}: sphere3d.R_mm = {r!r}: expected a radius > 0 (mm)")
    return t
