"""A study: many cantilever cases along load paths, with resume, tables, figures and a report.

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
for the cases of one dimension) is the 3D beam of :mod:`maepetsc.fem.mesh3d`, single-level,
without modal frequencies (docs/study.md, 3D cases).
"""
from __future__ import annotations

import csv
import hashlib
import json
import math
import os
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from maepetsc.version import __version__
from maepetsc.model import config as cfgmod
from maepetsc.fem import meshing, mesh3d
from maepetsc.model.config import ConfigError, Key
from maepetsc.model.runs import run_file
from maepetsc.post import output
from maepetsc.solve import quantities
from maepetsc.solve import perf
from maepetsc.solve import driver, loadpath, petsc
from maepetsc.solve.modes import bending_frequencies
from maepetsc.solve.problem import Cantilever
from maepetsc.study import figures, report
from maepetsc.study.layout import branch_file, field_dir, read_branch
from maepetsc.post.output import remove_stale_temporaries
from maepetsc.post.output import atomic_path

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
]
DISTRIBUTE = ("cases", "mesh")
CASE_KEYS = ("sample", "params", "G", "Mr", "chi0", "rho", "kappa", "gravity", "name", "Mr_angle", "remanence",
             "region", "magnet", "length", "thickness", "ms_law", "Ms", "dim") + cfgmod.DIM3_KEYS
# [solve.2d] / [solve.3d]: solve keys for the cases of one dimension (e.g. their meshes)
DIM_TABLES = {"2d": 2, "3d": 3}
# per-case or per-path keys the study sets itself, and output keys of a single solve
NOT_IN_SOLVE = ("sample", "params", "air", "H0", "output", "json", "write_mesh", "rigid")
NOT_HASHED = ("H0", "output", "json", "write_mesh", "linear_solver")  # linear_solver: the same states (docs/3d-solver.md)
FIGURE_KEYS = ("sample", "params", "air", "H0")
MESH_KEYS = ("mesh", "h_beam", "h_far", "box", "far_field", "radius", "length", "thickness", "remanence", "region",
             "magnet", "dim") + cfgmod.DIM3_KEYS
# keys added after a study's results were stored: at their defaults they leave its hash as it was
HASHED_IF_SET = ("far_field", "radius", "ms_law", "Ms", "motion_model") + cfgmod.GENERAL_KEYS + ("dim",) \
    + cfgmod.DIM3_KEYS
# their values that leave a hash as it was where the key's default is filled in by validate
UNHASHED_VALUE = {"far_field": "box"}
DEFAULT_OUTPUT = "out/paper"
GENERAL_COLUMNS = ["case", "H0_angle_deg", "tip_angle_deg"]   # studies of named cases or field angles
# studies with 3D cases: the u_z at the end face's edge (L, b/2, 0) over that at its centre (L, 0, 0)
DIM3_COLUMNS = ["dim", "width_mm", "corner_radius_mm", "h_beam_mm", "edge_centre_ratio"]
RESULT_COLUMNS = ["sample", "params", "air", "H0_A_per_m", "tip_ux_mm", "tip_uz_mm", "energy_J_per_m",
                  "load_steps", "newton_iterations", "dtip_uz_dH0_mm_per_kA_m", "converged", "min_J2",
                  "G_Pa", "Mr_A_per_m", "chi0", "rho", "f1_Hz", "f2_Hz"]


class CaseError(RuntimeError):
    """A case failed on some rank of a study with distributed cases; raised on every rank alike."""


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


def settings_hash(cfg: dict, targets: list) -> str:
    """Hash of everything that determines a branch's results."""
    keep = {k: v for k, v in cfg.items() if k not in NOT_HASHED
            and not (k in HASHED_IF_SET and v == UNHASHED_VALUE.get(k, cfgmod.KEYS[k].default))}
    blob = json.dumps({"cfg": keep, "targets": [float(t) for t in targets], "maepetsc": __version__},
                      sort_keys=True)
    return hashlib.sha256(blob.encode()).hexdigest()[:16]


def _case_name(sample: int, params: str) -> str:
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


def _number_list(name, value) -> list:
    """A non-empty list of distinct finite numbers (e.g. field angles in degrees)."""
    if not isinstance(value, list) or not value:
        raise ConfigError(f"{name} = {value!r}: expected a non-empty list")
    if any(isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) for v in value):
        raise ConfigError(f"{name} = {value!r}: expected finite numbers")
    if len(set(value)) != len(value):
        raise ConfigError(f"{name} = {value!r}: values must be distinct")
    return [float(v) for v in value]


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
    if isinstance(spec.get("H0_angle"), (int, float)) and not isinstance(spec["H0_angle"], bool):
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
        angles = _number_list("H0_angle", spec["H0_angle"])
        if "H0_angle" in solve or any("H0_angle" in t for t in per_air.values()):
            raise ConfigError("H0_angle is a study key here (a list of angles): not also in [solve]")
    gaps = [None]
    if spec["magnet_gap_mm"] is not None:
        gaps = _number_list("magnet_gap_mm", spec["magnet_gap_mm"])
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
                    family = label or _case_name(cfg.sample, cfg.params) + ("-3d" if cfg.dim == 3 else "")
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
    return Study(title=title, output=output, H0=H0, air=list(air), cases=cases, solve=solve, solve_air=per_air,
                 solve_dim=per_dim,
                 field_case=fc, source=source, distribute=distribute)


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


def _branch_state(out: str, case: Case, kind: str) -> str:
    """'missing' (never computed, or its files are incomplete), 'current' (computed with these
    settings) or 'other' (computed with other settings: not overwritten without force)."""
    rec = read_branch(out, case, kind)
    if rec is None:
        return "missing"
    if rec.get("hash") != case.branch_hash(kind):
        return "other"
    # the field files must still be there
    ok = all(os.path.isfile(os.path.join(field_dir(out, case, p["H0_A_per_m"]), "fields.vtu")) and "f1_Hz" in p
             for p in rec.get("points", []))
    return "current" if ok else "missing"


def beam_outline_loop(mesh) -> np.ndarray:
    """Vertex indices of the beam's boundary (cells of region 0) as one closed loop."""
    return _triangles_loop(mesh.cells[mesh.region == 0])


def section_outline_loop(mesh3) -> np.ndarray | None:
    """3D: vertex indices of the outline of the beam's section y = 0 (its faces on the symmetry
    plane of a half model) as one closed loop; None for a whole model (no faces at y = 0)."""
    faces = mesh3d.boundary_faces(mesh3.cells[mesh3.region == 0])
    y = mesh3.points[:, 1]
    faces = faces[(np.abs(y[faces]) <= 1e-9 * np.ptp(mesh3.points[:, 0])).all(axis=1)]
    return _triangles_loop(faces) if mesh3.symmetry == "y0" and len(faces) else None


def _triangles_loop(cells) -> np.ndarray:
    """The boundary of a connected set of triangles (vertex triples) as one closed loop."""
    e = np.sort(np.concatenate([cells[:, [0, 1]], cells[:, [1, 2]], cells[:, [2, 0]]]), axis=1)
    uniq, count = np.unique(e, axis=0, return_counts=True)
    edges = uniq[count == 1]
    nbr = {}
    for a, b in edges:
        nbr.setdefault(int(a), []).append(int(b))
        nbr.setdefault(int(b), []).append(int(a))
    start = int(edges[0, 0])
    loop, prev, cur = [start], None, start
    while True:
        nxt = [v for v in nbr[cur] if v != prev]
        if not nxt:
            break
        prev, cur = cur, nxt[0]
        if cur == start:
            break
        loop.append(cur)
    loop.append(start)
    return np.asarray(loop)


# --------------------------------------------------------------------------- running

class _Root:
    """Run a function on rank 0 and re-raise its error on every rank (no deadlock; CaseError,
    so that every rank ends with the same exit code instead of aborting the MPI job)."""

    def __init__(self, comm):
        self.comm = comm

    def __call__(self, fn, *a, **kw):
        res, err = None, None
        if self.comm.rank == 0:
            try:
                res = fn(*a, **kw)
            except Exception as e:  # noqa: BLE001 - re-raised below on all ranks
                err = f"{type(e).__name__}: {e}"
        err = self.comm.bcast(err, root=0)
        if err:
            raise CaseError(err)
        return self.comm.bcast(res, root=0)


def run(study: Study, PETSc, output: str | None = None, force: bool = False, log=None,
        verbose: bool = False, case_log=None) -> dict:
    """Run (or resume) ``study`` on ``PETSc.COMM_WORLD``; write results, figures and report.

    ``log`` takes the study's collective messages (called on every rank; print on rank 0),
    ``case_log`` the progress lines of the cases, called on the rank that computes them
    (default: ``log``). With ``study.distribute == "cases"`` and several ranks, each rank
    solves whole cases on its own (``COMM_SELF``; longest first, balanced by an estimate of
    their cost) and writes their files; rank 0 then collects them. Returns (on every rank) a
    dict with ``computed`` and ``skipped`` branch names, ``progress`` (every case line, on
    rank 0), ``wall_s`` and ``output``. Raises ConfigError (before any work) when ``output``
    holds results of other settings and ``force`` is not set.
    """

    t_start = time.perf_counter()
    comm = PETSc.COMM_WORLD.tompi4py()
    t_epoch = comm.bcast(time.time(), root=0)
    perf.begin(PETSc)                # PETSc's event counts: the solver work of every branch
    root = _Root(comm)
    log = log or (lambda s: None)
    out = output or study.output

    stale = root(remove_stale_temporaries, out)
    if stale:
        log(f"removed {len(stale)} temporary file(s) left by an interrupted run")
    state = root(lambda: {c.name: {k: _branch_state(out, c, k) for k in c.branches} for c in study.cases})
    other = [f"{n}/{k}" for n, ks in state.items() for k, st in ks.items() if st == "other"]
    if other and not force:
        raise ConfigError(f"{out} holds results of other settings ({', '.join(other[:4])}"
                          f"{', ...' if len(other) > 4 else ''}); use --force to recompute them, "
                          "or another output directory (-o DIR)")
    todo = {c.name: [k for k in c.branches if force or state[c.name][k] != "current"] for c in study.cases}
    n_todo = sum(len(v) for v in todo.values())
    mode = study.distribute if comm.size > 1 else "mesh"
    log(f"study {study.source or ''}: {len(study.cases)} cases x {len(study.H0)} fields "
        f"({', '.join(study.air)} air) -> {out}; {n_todo} branch(es) to compute, "
        f"{sum(len(c.branches) for c in study.cases) - n_todo} up to date"
        + (f"; cases distributed over {comm.size} ranks" if mode == "cases" else ""))
    work = [c for c in study.cases if todo[c.name]]
    if mode == "cases" and work:
        _init_slepc_everywhere()
    for case in study.cases:
        if not todo[case.name]:
            log(f"{case.name:24s} up to date ({', '.join(case.branches)}), skipped")
    meshes = {}                     # one mesh per distinct mesh settings, built once, on every rank
    for case in work:
        mkey = _mesh_key(case)
        if mkey not in meshes:
            t0 = time.perf_counter()
            m = meshing.make_mesh(case.cfg.mesh_spec, comm)
            meshes[mkey] = (m, beam_outline_loop(m) if case.cfg.dim == 2 else section_outline_loop(m))
            log(f"mesh: {m.n_vertices} vertices, {m.n_cells} cells, h_beam = {case.cfg['h_beam']} mm, "
                f"box = {case.cfg['box']} mm ({time.perf_counter() - t0:.1f} s)")
    lines = []
    case_log = case_log if (mode == "cases" and case_log) else log

    def progress(msg):
        lines.append(msg)
        case_log(msg)

    pool = []                       # Cantilevers reused across cases with the same mesh and air model
    try:
        early = _run_all(study, work, todo, meshes, mode, comm, PETSc, out, progress, verbose, pool, t_epoch)
    finally:
        for c in pool:
            c.destroy()
    if mode == "cases":
        parts = comm.gather(lines, root=0)              # collective: every rank sends its lines
        lines = [ln for part in parts for ln in part] if comm.rank == 0 else []
    computed = [f"{c.name}/{k}" for c in work for k in todo[c.name]]
    skipped = [f"{c.name}/{k}" for c in study.cases for k in c.branches if k not in todo[c.name]]
    wall = time.perf_counter() - t_start
    info = {"computed": computed, "skipped": skipped, "solve_wall_s": wall, "output": out,
            "distribute": mode, "ranks": comm.size, "figures_early": sorted(early)}
    _finish(study, out, info, t_start, log, comm, early)
    info["wall_s"] = time.perf_counter() - t_start
    info["progress"] = lines
    return info


def _init_slepc_everywhere() -> None:
    """slepc4py on every rank before the cases are shared out. Initialised only on the ranks whose
    cases compute modes (a rank may get none: fewer cases to compute than ranks), it leaves those
    ranks a collective step in PETSc's clean-up at the exit that the others never join, and the
    process hangs there. Without slepc4py the modes are skipped, as in the cases."""
    try:
        petsc.init_slepc()
    except RuntimeError:
        pass


def _run_all(study, work, todo, meshes, mode, comm, PETSc, out, progress, verbose, pool, t_epoch) -> dict:
    """Solve the cases: whole cases per rank (``cases``) or each case on all ranks (``mesh``).

    With ``cases``, the rank of the least estimated load then draws the figures that need no
    results table (:func:`maepetsc.study.figures.row_free_jobs`) while the others finish their
    cases. ``t_epoch``: the run's start (time.time(), the same on every rank). Returns (on every
    rank) those figures' paths by job name."""
    early = {}
    if mode == "cases":
        parts = _assign(work, comm.size)
        err = None
        try:
            for case in parts[comm.rank]:
                _run_case(case, todo[case.name], *meshes[_mesh_key(case)], PETSc, out, progress, verbose,
                          PETSc.COMM_SELF, pool)
        except Exception as e:  # noqa: BLE001 - reported on every rank below (no rank left waiting)
            err = f"rank {comm.rank}: {type(e).__name__}: {e}"
        loads = [sum(_cost_estimate(c) for c in p) for p in parts]
        if err is None and work and comm.size > 1 and comm.rank == loads.index(min(loads)):
            # the field maps only from this run's fields file if this run recomputes their case
            fc = figures.field_case_of(study)
            since = t_epoch if fc is not None and todo.get(fc.name) else None
            err = _draw(figures.row_free_jobs(study, out, since), early, comm)
        _raise_any(comm, err)
        for part in comm.allgather(early):
            early.update(part)
    else:
        for case in work:
            _run_case(case, todo[case.name], *meshes[_mesh_key(case)], PETSc, out, progress, verbose,
                      PETSc.COMM_WORLD, pool)
    return early


def _raise_any(comm, err) -> None:
    """Collective: CaseError on every rank if any rank's ``err`` is set."""
    errs = [e for e in comm.allgather(err) if e]
    if errs:
        raise CaseError("; ".join(errs))


def _mesh_key(case: Case) -> tuple:
    return tuple(str(case.cfg[k]) for k in MESH_KEYS)


# a 3D case's cost relative to a 2D one (P2 at h_beam 2 mm against the paper study's 2D cases: 20-40x)
COST_3D = 30.0


def _cost_estimate(case: Case) -> float:
    """Relative cost of a case, for balancing whole cases over ranks (measured on the paper study:
    a two-level extension case about 1.3x a paper-model case on the coarse mesh)."""
    return len(case.branches) * (1.3 if loadpath.two_level(case.cfg) else 1.0) * (COST_3D if case.cfg.dim == 3
                                                                                   else 1.0)


def _balance(costs: list, size: int) -> list:
    """Indices per rank: longest first onto the least loaded rank; ascending within a rank."""
    load, parts = [0.0] * size, [[] for _ in range(size)]
    for i in sorted(range(len(costs)), key=lambda i: -costs[i]):
        r = min(range(size), key=lambda k: (load[k], k))
        load[r] += costs[i]
        parts[r].append(i)
    return [sorted(p) for p in parts]


def _assign(cases: list, size: int) -> list:
    """Cases per rank by their estimated cost; study order kept per rank."""
    return [[cases[i] for i in p] for p in _balance([_cost_estimate(c) for c in cases], size)]


def _run_case(case: Case, kinds: list, mesh, loop, PETSc, out: str, log, verbose: bool, pcomm, pool: list):
    """Solve the branches ``kinds`` of ``case`` on the PETSc communicator ``pcomm``; write its files.

    ``pool`` holds the Cantilevers built so far; one on the same mesh and air model is reused."""
    t0 = time.perf_counter()
    mpi = pcomm.tompi4py()
    root = _Root(mpi)
    c = next((p for p in pool if p.mesh is mesh and p.comm == pcomm and p.can_retarget(case.cfg)), None)
    if c is None:
        c = Cantilever(case.cfg, PETSc, log=log if verbose else None, mesh=mesh, comm=pcomm)
        pool.append(c)
    else:
        c.retarget(case.cfg)               # same mesh and air model: keep dof maps, matrix, solver
    mat = {k: c.material[k] for k in ("sample", "params", "G", "kappa", "chi0", "Mr", "rho")}
    begin = perf.work_counts(PETSc, mpi, c.solver)

    def keep(X, H0, steps, its, wall, seg):
        s = quantities.state_summary(c, X)           # collective
        raw = s.raw
        # collective; X is c's state at its load (the modal analysis is 2D only)
        (f1, f2), modes_s = bending_frequencies(c, X) if c.dim == 2 else ((None, None), 0.0)

        def write():
            d = field_dir(out, case, H0)
            point, cell = quantities.fields(c, raw)
            output.write_fields_vtu(os.path.join(d, "fields.vtu"), c.mesh, point, cell)
            if s.top_surface_mm is not None:
                output.write_top_surface_csv(os.path.join(d, "top_surface.csv"), s.top_surface_mm)
            if loop is None:
                return None
            u_mm = point["u_mm"]
            outline = (c.mesh.points[loop] * 1e3 + u_mm[loop]).round(5)
            return outline[:, [0, -1]].tolist()            # (x, z): 3D outlines lie in the plane y = 0
        outline = root(write)
        top = s.top_surface_mm
        rec = {"H0_A_per_m": float(H0), "tip_ux_mm": s.tip_ux_mm, "tip_uz_mm": s.tip_uz_mm,
               "tip_angle_deg": None if top is None else math.degrees(math.atan2(top[-1][1] - top[-2][1],
                                                                                top[-1][0] - top[-2][0])),
               "energy_J_per_m": s.energy_J_per_m, "min_J2": s.min_J2, "load_steps": steps,
               "newton_iterations": its, "wall_s": wall, "outline_mm": outline,
               "converged": bool(s.min_J2 > 0),
               "load_steps_segment": seg[0], "newton_iterations_segment": seg[1],
               "f1_Hz": f1, "f2_Hz": f2, "modes_s": modes_s}
        wp = s.extra.get("width_profile")
        if wp:
            rec["width_profile"] = wp
            rec["edge_centre_ratio"] = wp[-1][1] / wp[0][1] if wp[0][1] != 0 else None
        log(f"{case.name:24s} H0 = {H0 / 1e3:+6.1f} kA/m: {seg[0]:3d} steps, {seg[1]:3d} its, {wall:6.2f} s; "
            f"tip uz = {s.tip_uz_mm:+9.4f} mm, min J2 = {s.min_J2:.3f}, f1 = {_hz(f1)}, f2 = {_hz(f2)} "
            f"({modes_s:.2f} s)")
        return rec

    branches = {k: case.branches[k] for k in kinds}
    path = driver.PathOutcome()
    stage = perf.stage_id(PETSc, driver.COARSE_STAGE)
    before = perf.events(PETSc, mpi, stage)
    guesses = driver.coarse_guesses(c, branches, path, log=lambda s: log(f"{case.name:24s} {s}"))
    two_level = path.two_level
    if two_level:
        log(f"{case.name:24s} load paths (P1) on h_beam = {case.cfg.path_h_beam} mm: "
            f"{time.perf_counter() - t0:.2f} s; Newton on the study mesh from there")
        # the coarse path's factorizations and triangular solves (its own solver, on its own mesh)
        ev = perf.events_since(before, perf.events(PETSc, mpi, stage))
        coarse = {k: ev[k]["count"] for k in ("numeric_factorization", "triangular_solve")} | {
            "wall_s": time.perf_counter() - t0}
    records = {}
    for kind in kinds:
        records[kind] = {"case": case.name, "kind": kind, "hash": case.branch_hash(kind), "settings": case.cfg.to_dict(),
                         "targets": case.branches[kind], "material": mat, "points": [], "failed": None,
                         "dofs": c.dofs, "mesh": {"vertices": mesh.n_vertices, "cells": mesh.n_cells}}
        if two_level:
            records[kind]["two_level"] = {"path_h_beam_mm": case.cfg.path_h_beam, "coarse_path": coarse}
    started = {"t": time.perf_counter(), "counts": perf.work_counts(PETSc, mpi, c.solver)}

    def on_point(kind, p):
        r = keep(p.X, p.H0, p.steps, p.iterations, p.wall_s, p.segment)
        if p.coarse is not None:
            r["coarse"] = p.coarse
        records[kind]["points"].append(r)
        if p.H0 == case.branches[kind][-1]:
            finish(kind)

    def on_failure(f):
        rec = records[f.branch]
        if f.last_H0 is None:
            rec["failed"] = {"last_H0_A_per_m": None, "message": f.message}
        elif two_level:
            rec["failed"] = {"last_H0_A_per_m": f.last_H0, "message": f.message}
        else:
            s = quantities.state_summary(c, c.X)          # the last converged state (collective)
            rec["failed"] = {"last_H0_A_per_m": f.last_H0, "message": f.message,
                             "tip_ux_mm": s.tip_ux_mm, "tip_uz_mm": s.tip_uz_mm, "min_J2": s.min_J2}
            log(f"{case.name:24s} branch {f.branch}: NOT CONVERGED beyond H0 = {f.last_H0 / 1e3:+.2f} kA/m "
                f"(tip uz there {s.tip_uz_mm:+.3f} mm): {f.message}")
        finish(f.branch)

    def finish(kind):
        rec = records[kind]
        rec["wall_s"] = time.perf_counter() - started["t"]
        now = perf.work_counts(PETSc, mpi, c.solver)
        rec["counts"] = perf.work_since(started["counts"], now)
        started.update(t=time.perf_counter(), counts=now)
        root(lambda: _write_json_atomic(branch_file(out, case, kind), rec))

    driver.follow(c, branches, on_point=on_point, on_failure=on_failure, guesses=guesses, coarse=False,
                  log=lambda s: log(f"{case.name:24s} {s}"), outcome=path)
    n = perf.work_since(begin, perf.work_counts(PETSc, mpi, c.solver))
    cn = coarse if two_level else {"numeric_factorization": 0, "triangular_solve": 0}
    log(f"{case.name:24s} done in {time.perf_counter() - t0:.1f} s ({c.dofs} dofs{', two-level' if two_level else ''}; "
        f"{n['numeric_factorization'] + n['modal']['numeric_factorization'] + cn['numeric_factorization']} numeric "
        f"factorizations, {n['triangular_solve'] + n['modal']['triangular_solve'] + cn['triangular_solve']} "
        "triangular solves)")


def _hz(f) -> str:
    return "n/a" if f is None else f"{f:.4g} Hz"


def _write_json_atomic(path, obj):
    output.write_json(path, obj)


# --------------------------------------------------------------------------- results

def collect(study: Study, out: str) -> tuple[list, list]:
    """(rows of results.csv, failures) from the stored branches; rank 0."""
    rows, failures = [], []
    for case in study.cases:
        pts, mat = {}, None
        for kind in case.branches:
            rec = read_branch(out, case, kind)
            if rec is None:
                continue
            mat = rec["material"]
            for p in rec["points"]:
                pts[p["H0_A_per_m"]] = p
            if rec["failed"]:
                reached = [p["H0_A_per_m"] for p in rec["points"]]
                f = dict(rec["failed"], case=case.name, kind=kind, group=case.group, air=case.cfg.air,
                         missing=[t for t in rec["targets"] if t not in reached],
                         last_field_A_per_m=(reached[-1] if reached else
                                             None if rec["failed"]["last_H0_A_per_m"] is None else 0.0))
                failures.append(f)
        if mat is None:
            mat = cfgmod.material(case.cfg)
        ok = sorted(h for h, p in pts.items() if p["converged"])
        slope = _path_slopes(ok, [pts[h]["tip_uz_mm"] for h in ok])
        for h in study.H0:
            p = pts.get(h)
            conv = p is not None and p["converged"]
            rows.append({
                "sample": case.cfg.sample, "params": case.cfg.params, "air": case.cfg.air,
                "case": case.name, "group": case.group, "H0_A_per_m": h,
                "tip_ux_mm": p["tip_ux_mm"] if p else None, "tip_uz_mm": p["tip_uz_mm"] if p else None,
                "energy_J_per_m": p["energy_J_per_m"] if p else None,
                "load_steps": p["load_steps"] if p else None,
                "newton_iterations": p["newton_iterations"] if p else None,
                "dtip_uz_dH0_mm_per_kA_m": slope.get(h), "converged": conv,
                "min_J2": p["min_J2"] if p else None,
                "G_Pa": mat["G"], "Mr_A_per_m": mat["Mr"], "chi0": mat["chi0"], "rho": mat["rho"],
                "wall_s": p["wall_s"] if p else None, "outline_mm": p["outline_mm"] if p else None,
                "h_beam_mm": case.cfg.h_beam, "box_mm": case.cfg.box, "u_degree": case.cfg.u_degree,
                "length_mm": case.cfg.length, "thickness_mm": case.cfg.thickness,
                "coarse": p.get("coarse") if p else None,
                "f1_Hz": p.get("f1_Hz") if p else None, "f2_Hz": p.get("f2_Hz") if p else None,
                "family": case.family or case.group, "H0_angle_deg": case.cfg.H0_angle,
                "tip_angle_deg": p.get("tip_angle_deg") if p else None, "magnet_gap_mm": case.gap_mm,
                "dim": case.cfg.dim, "width_mm": case.cfg.width, "corner_radius_mm": case.cfg.corner_radius,
                "edge_centre_ratio": p.get("edge_centre_ratio") if p else None,
                "width_profile": p.get("width_profile") if p else None,
            })
    return rows, failures


def _path_slopes(H, tip) -> dict:
    """d tip / d H0 in mm per kA/m: central differences, one-sided at the ends."""
    n = len(H)
    if n < 2:
        return {}
    h = np.asarray(H) / 1e3
    f = np.asarray(tip)
    out = {}
    for i in range(n):
        lo, hi = max(i - 1, 0), min(i + 1, n - 1)
        out[H[i]] = float((f[hi] - f[lo]) / (h[hi] - h[lo]))
    return out


def write_results_csv(path: str, rows: list, columns=RESULT_COLUMNS) -> None:
    with atomic_path(path) as tmp:
        with open(tmp, "w", newline="") as f:
            w = csv.writer(f)
            w.writerow(columns)
            for r in rows:
                w.writerow(["" if r[k] is None else (f"{r[k]:.9g}" if isinstance(r[k], float) else r[k])
                            for k in columns])


def _finish(study: Study, out: str, info: dict, t_start: float, log, comm, early=None) -> None:
    """Collective: results.csv and the report on rank 0, the figures shared over the ranks."""
    root = _Root(comm)
    rows, failures = root(collect, study, out)
    general = any(c.group != _case_name(c.cfg.sample, c.cfg.params) for c in study.cases)
    gaps = ["magnet_gap_mm"] if any(c.gap_mm is not None for c in study.cases) else []
    dim3 = DIM3_COLUMNS if any(c.cfg.dim == 3 for c in study.cases) else []
    root(write_results_csv, os.path.join(out, "results.csv"), rows,
         RESULT_COLUMNS + (GENERAL_COLUMNS if general else []) + gaps + dim3)
    t0 = time.perf_counter()
    figs = draw_figures(study, out, rows, failures, comm, early)
    t_fig = time.perf_counter() - t0
    info["figures"] = figs

    def report_and_log():
        info["wall_s"] = time.perf_counter() - t_start
        report.write_summary(os.path.join(out, "summary.md"), study, out, rows, failures, info, t_fig)
        for line in report.terminal_table(study, rows, failures):
            log(line)
        log(f"wrote {out}/results.csv, summary.md, {len(figs)} figures; {len(info['computed'])} branch(es) "
            f"computed, {len(info['skipped'])} up to date; wall time {info['wall_s']:.1f} s")
    root(report_and_log)


def _draw(jobs: list, drawn: dict, comm) -> str | None:
    """Draw ``jobs`` into ``drawn`` (job name -> path); the error text of a failed one, else None."""
    for j in jobs:
        try:
            drawn[j.name] = j.draw()
        except Exception as e:  # noqa: BLE001 - reported on every rank by the caller
            return f"rank {comm.rank}: figure {j.name}: {type(e).__name__}: {e}"
    return None


def draw_figures(study: Study, out: str, rows: list, failures: list, comm, early=None) -> list:
    """Collective: the study's figures (:func:`maepetsc.study.figures.jobs`) drawn on all ranks,
    balanced by their estimated cost, except those in ``early`` (job name -> path, drawn while
    cases were still running); the paths, in the figures' order, on every rank."""
    early = early or {}
    every = figures.jobs(study, out, rows, failures)
    todo = [j for j in every if j.name not in early]
    mine = _balance([j.cost_s for j in todo], comm.size)[comm.rank]
    drawn = dict(early)
    _raise_any(comm, _draw([todo[i] for i in mine], drawn, comm))
    for part in comm.allgather(drawn):
        drawn.update(part)
    return [drawn[j.name] for j in every if j.name in drawn]
