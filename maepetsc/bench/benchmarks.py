"""Throughput of the batched element kernels (the family "tri-P1", ``kernels.families``) on one core.

``bench_kernels()`` builds random admissible cells (random affine triangles, mild
random affine displacement, random ψ; the three kinds in equal parts), times the
first call (compilation, or loading numba's cache) separately, then the best of
``repeats`` residual+Jacobian and residual-only calls. Each cell writes its own dense
12×12 block (``jpos = 144 e + 12 i + j``), so the scatter traffic is that of a real
assembly. Returns a JSON-able dict.

>>> r = bench_kernels(n_elements=2000, repeats=1)   # doctest: +SKIP
>>> sorted(r)[:3]
['compile_s', 'elements_per_second', 'kinds']
"""
import time

import numpy as np

from kernels.constants import param_row
from kernels.families import family
from kernels.quadrature import DEFAULT_DEGREE, triangle_rule
from maepetsc.version import __version__
from maepetsc.bench.random_cells import random_triangles
from maepetsc.model import config as cfgmod, quantity
from maepetsc.model.config import Key
from maepetsc.model.runs import run_file
from maepetsc.post import output as outmod, plotting
from maepetsc.solve.perf import ORDERINGS, PARALLEL_ORDERINGS
from maepetsc.solve import petsc


def random_cells(n_elements, seed=0):
    """Random admissible cells: (xe, ue, pe, kind, prow, params, H0)."""
    rng = np.random.default_rng(seed)
    ne = int(n_elements)
    xe, sc = random_triangles(rng, ne)
    # mild displacement: u = D X + t with |D| ~ 0.1 (so J2 > 0)
    D = 0.1 * rng.standard_normal((ne, 2, 2))
    t = 0.1 * rng.standard_normal((ne, 1, 2))
    ue = (np.einsum("eij,eaj->eai", D, xe) + t).reshape(ne, 6)
    pe = rng.standard_normal((ne, 6)) * sc[:, None]
    kind = (np.arange(ne) % 3).astype(np.int32)
    params = param_row(150.0, 1.6, 0.06, 0.003, 1e-5)[None]
    prow = np.zeros(ne, dtype=np.int32)
    H0 = np.array([0.0, 0.05])
    return xe, ue, pe, kind, prow, params, H0


def bench_kernels(n_elements=200_000, repeats=3):
    """Time the energy loops of the family "tri-P1" as the assembly calls them; see the module
    docstring.

    Returns:
        dict with ``elements_per_second`` (residual + Jacobian),
        ``residual_only_elements_per_second``, ``energy_only_elements_per_second``,
        ``compile_s`` (first call, both variants), ``n_elements``,
        ``quadrature_points`` (of the equivalent exact rule; the kernel integrates the
        cell with exact moments, see ``kernels.element``), ``kinds``.
    """
    fam = family(2, 1)
    ne = int(n_elements)
    xe, ue, pe, kind, prow, params, H0 = random_cells(ne)
    rpos = np.arange(12 * ne, dtype=np.int64).reshape(ne, 12)
    jpos = np.arange(144 * ne, dtype=np.int64).reshape(ne, 12, 12)
    res = np.zeros(12 * ne)
    jac = np.zeros(144 * ne)
    dg = fam.quad_degree

    def call(sl, want_jac):
        return fam.assemble(xe[sl], ue[sl], pe[sl], kind[sl], prow[sl], params, H0, rpos[sl], jpos[sl], res, jac,
                            want_jac, dg, None, 0.5)

    t0 = time.perf_counter()
    call(slice(0, 3), True)
    call(slice(0, 3), False)
    fam.energy(xe[:3], ue[:3], pe[:3], kind[:3], prow[:3], params, H0, dg)
    compile_s = time.perf_counter() - t0

    def best(fn):
        ts = []
        for _ in range(max(1, int(repeats))):
            res[:] = 0.0
            t = time.perf_counter()
            out = fn()
            ts.append(time.perf_counter() - t)
        return min(ts), out

    full = slice(0, ne)
    t_full, out = best(lambda: call(full, True))
    if out[1] != 0:
        raise RuntimeError(f"bench_kernels: {out[1]} bad cells in the random set")
    t_res, _ = best(lambda: call(full, False))
    t_en, _ = best(lambda: fam.energy(xe, ue, pe, kind, prow, params, H0, dg))
    return {
        "elements_per_second": ne / t_full,
        "residual_only_elements_per_second": ne / t_res,
        "energy_only_elements_per_second": ne / t_en,
        "compile_s": compile_s,
        "n_elements": ne,
        "quadrature_points": int(triangle_rule(DEFAULT_DEGREE)[0].shape[0]),
        "kinds": "beam, air (extension), air (paper) in equal parts",
    }




# -- solve benchmarks: subprocesses ``mpirun -n R python -m maepetsc solve ... --json`` ------------

# the box of the figures in docs/performance.md
SOLVE_CASE = {"sample": 4, "params": "fitted", "H0": -40000.0, "far_field": "box", "box": [240.0, 240.0, 360.0]}
SOLVE_MESHES_MM = (0.45, 0.16)      # about 20k and 100k dofs in that box
THREAD_VARS = ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "NUMBA_NUM_THREADS",
               "SCOTCH_PTHREAD_NUMBER")


def _env(threads=None) -> dict:
    """Environment of the benchmark's mpirun: root allowed, 2 ranks on 1 core allowed, and
    ``threads`` BLAS/OpenMP/Numba threads per rank (default: the environment's, else 1)."""
    import os

    env = {k: v for k, v in os.environ.items() if not _mpi_job_variable(k)}
    env.update(OMPI_ALLOW_RUN_AS_ROOT="1", OMPI_ALLOW_RUN_AS_ROOT_CONFIRM="1",
               OMPI_MCA_rmaps_base_oversubscribe="1", PYTHONUNBUFFERED="1")
    for v in THREAD_VARS:
        env[v] = str(threads) if threads is not None else os.environ.get(v, "1")
    return env


def _mpi_job_variable(name: str) -> bool:
    """Variables by which Open MPI/PMIx tie a process to its (singleton or mpirun) job: inherited by
    the benchmark's mpirun they make it fail, so they are dropped (user OMPI_MCA_* settings stay)."""
    if name.startswith(("PMIX_", "ORTE_", "OPAL_")):
        return True
    if name.startswith("OMPI_MCA_"):
        return name.startswith(("OMPI_MCA_ess", "OMPI_MCA_orte_", "OMPI_MCA_pmix", "OMPI_MCA_initial_wdir"))
    return name.startswith("OMPI_") and not name.startswith("OMPI_ALLOW_RUN_AS_ROOT")


def _case_flags(case: dict) -> list:
    """Solve config keys -> command-line options (``--key=value``; lists as separate values)."""
    out = []
    for k, v in case.items():
        flag = "--" + k.replace("_", "-")
        if isinstance(v, bool):
            out.append(f"{flag}={'true' if v else 'false'}")
        elif isinstance(v, (list, tuple)):
            out += [flag, *map(str, v)]
        else:
            out.append(f"{flag}={v}")
    return out


def write_result(out: str, name: str, res: dict, markdown: str) -> None:
    """A benchmark's result: ``res`` as ``out/NAME.json`` and ``markdown`` as ``out/NAME.md``, each
    written atomically (``out`` made if need be)."""
    import os

    os.makedirs(out, exist_ok=True)
    outmod.write_json(os.path.join(out, f"{name}.json"), res)
    with outmod.atomic_path(os.path.join(out, f"{name}.md")) as tmp:
        with open(tmp, "w") as f:
            f.write(markdown)


def load_average() -> list:
    """The 1, 5 and 15 minute load averages (Linux), or [] elsewhere."""
    try:
        with open("/proc/loadavg") as f:
            return [float(x) for x in f.read().split()[:3]]
    except OSError:
        return []


def run_solve(case: dict, h_beam, ranks, workdir, petsc_options=(), output=False, timeout_s=7200.0,
              threads=None, mpirun=("mpirun",)) -> dict:
    """One ``mpirun -n RANKS python -m maepetsc solve`` of ``case`` at ``h_beam`` (mm); its JSON result
    with ``process_wall_s`` and the load averages before/after. Raises RuntimeError on failure."""
    import json
    import os
    import subprocess
    import sys

    os.makedirs(workdir, exist_ok=True)
    tag = f"h{h_beam:g}-n{ranks}"
    path = os.path.join(workdir, f"{tag}.json")
    cmd = [*mpirun, "-n", str(ranks), sys.executable, "-m", "maepetsc", "solve", *_case_flags(case),
           f"--h-beam={h_beam}", "--json", path]
    if output:
        cmd += ["-o", os.path.join(workdir, f"{tag}-fields"), "--force"]
    cmd += list(petsc_options)
    load0 = load_average()
    t0 = time.perf_counter()
    try:
        p = subprocess.run(cmd, env=_env(threads), capture_output=True, text=True, timeout=timeout_s)
    except subprocess.TimeoutExpired:
        raise RuntimeError(f"{tag}: no result within {timeout_s:g} s") from None
    wall = time.perf_counter() - t0
    if p.returncode != 0:
        raise RuntimeError(f"{tag} failed (exit {p.returncode}): {(p.stderr or p.stdout).strip()[-800:]}")
    with open(path) as f:
        r = json.load(f)
    r.pop("top_surface_mm", None)
    r.pop("residual_history", None)
    r.update(process_wall_s=wall, load_average_before=load0, load_average_after=load_average(),
             command=" ".join(cmd[cmd.index("-m") - 1:]))
    return r


def bench_solve(h_beam_mm=SOLVE_MESHES_MM, ranks=(1, 2), timeout_s=1800, log=print,
                modes=(("path", 0.0), ("two-level", 0.5))):
    """Sample 4 fitted at H0 = -40 kA/m: dofs, load steps, Newton its and the timing split.

    Each configuration runs as ``mpirun -n R python -m maepetsc solve ... --json`` in a
    subprocess (so 1 and 2 ranks are measured alike); returns a JSON-able dict. Modes:
    ``path`` follows the whole load path on the mesh (the timing split of a full solve);
    ``two-level`` follows it on the 0.5 mm mesh and corrects on the mesh (the default).
    """
    import itertools
    import tempfile

    runs = []
    with tempfile.TemporaryDirectory() as d:
        for (mode, path_h), h, n in itertools.product(modes, h_beam_mm, ranks):
            if mode == "two-level" and float(path_h) <= h:
                continue
            r = run_solve(dict(SOLVE_CASE, path_h_beam=float(path_h)), h, n, d, timeout_s=timeout_s)
            t = r["timings_s"]
            row = {"mode": mode, "h_beam_mm": h, "ranks": n, "dofs": r["dofs"], "load_steps": r["load_steps"],
                   "newton_iterations": r["newton_iterations"], "tip_uz_mm": r["tip_uz_mm"],
                   "timings_s": t, "process_wall_s": r["process_wall_s"],
                   "assembly_fraction": t["assembly_s"] / t["total_s"],
                   "linear_solve_fraction": t["linear_solve_s"] / t["total_s"]}
            runs.append(row)
            log(f"{mode}: h_beam {h} mm, {n} rank(s): {r['dofs']} dofs, {r['load_steps']} steps, "
                f"{r['newton_iterations']} its, total {t['total_s']:.2f} s (assembly {t['assembly_s']:.2f} s, "
                f"linear solve {t['linear_solve_s']:.2f} s)")
    return {"case": "sample 4 fitted, H0 = -40 kA/m, extension air, box 240 240 360 mm", "runs": runs}


# -- bench scaling / bench orderings (runs/bench.toml) --------------------------------------------

# phase -> (meaning, value from a solve's timings_s); "total" is the solve's wall time plus output
PHASES = {
    "mesh": ("mesh generation (gmsh on rank 0) and broadcast", lambda t: t["mesh_s"]),
    "distribution": ("dof maps, partition, numbering, CSR pattern, matrices",
                     lambda t: t.get("spaces_s", 0.0) + t["distribution_s"]),
    "compile": ("first element-loop call (loads Numba's cache)", lambda t: t["compile_s"]),
    "coarse_path": ("two-level: the whole load path on the path_h_beam mesh", lambda t: t.get("coarse_path_s", 0.0)),
    "transfer": ("two-level: interpolation onto the real mesh", lambda t: t.get("transfer_s", 0.0)),
    "residual": ("residual assembly (with full Newton steps it fills the Jacobian in the same loop)",
                 lambda t: t["residual_s"]),
    "jacobian": ("Jacobian callback (with full Newton steps: only marks the matrix assembled)",
                 lambda t: t["jacobian_s"]),
    "precheck": ("Newton-step admissibility check (det F)", lambda t: t["precheck_s"]),
    "symbolic_factorization": ("MUMPS analysis: ordering + symbolic factorization (MatLUFactorSym)",
                               lambda t: t["symbolic_factorization_s"]),
    "numeric_factorization": ("MUMPS numeric factorizations (MatLUFactorNum)", lambda t: t["numeric_factorization_s"]),
    "triangular_solve": ("MUMPS triangular solves (MatSolve)", lambda t: t["triangular_solve_s"]),
    "postprocess": ("tip, top surface, energy, min J2", lambda t: t.get("postprocess_s", 0.0)),
    "output": ("fields.vtu, top_surface.csv (rank 0)", lambda t: t.get("output_s", 0.0)),
}
PLOT_PHASES = ("total", "mesh", "distribution", "coarse_path", "assembly", "symbolic_factorization",
               "numeric_factorization", "triangular_solve", "output")
ORDERINGS_DEFAULT = {"h_beam": 0.16, "ranks": [1, 2], "icntl_7": [0, 2, 3, 4, 5, 6, 7], "parallel": [1, 2],
                     "petsc_orderings": []}
# bench rows (maepetsc.bench.rows): the two reference rows' meshes (box 60 60 90 mm) and fields
ROWS_DEFAULT = {"repeats": 3, "petsc_options": [],
                "paper": {"h_beam": 0.625, "box": [60.0, 60.0, 90.0], "H0": -20000.0},
                "extension": {"h_beam": 0.25, "box": [60.0, 60.0, 90.0], "H0": -40000.0}}
# bench study (maepetsc.bench.study): a study file as whole mpirun processes ("": the default study)
STUDY_DEFAULT = {"file": "", "ranks": 2, "warmup": 1, "repeats": 3, "petsc_options": []}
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


def _phases(t: dict) -> dict:
    ph = {k: float(f(t)) for k, (_, f) in PHASES.items()}
    total = float(t["total_s"]) + ph["output"]
    ph["assembly"] = ph["residual"] + ph["jacobian"]
    ph["newton"] = float(t["newton_s"])
    ph["other"] = max(0.0, total - sum(ph[k] for k in PHASES))
    ph["total"] = total
    return ph


def _row(r: dict, h, n) -> dict:
    t = r["timings_s"]
    ph = _phases(t)
    its = max(1, r["newton_iterations"])
    return {
        "h_beam_mm": h, "ranks": n, "dofs": r["dofs"], "load_steps": r["load_steps"],
        "newton_iterations": r["newton_iterations"], "tip_uz_mm": r["tip_uz_mm"], "phases_s": ph,
        "counts": r.get("counts", {}), "mumps": r.get("mumps"),
        "peak_rss_MB_per_rank": r.get("peak_rss_MB_per_rank"),
        "peak_rss_MB_max": max(r.get("peak_rss_MB_per_rank") or [0.0]),
        "threads_per_rank": r.get("threads_per_rank"),
        # per Newton step on the real mesh: the time of a step, the share of assembly in it
        "newton_step_s": ph["newton"] / its,
        "assembly_fraction_of_newton": ph["assembly"] / ph["newton"] if ph["newton"] > 0 else None,
        # MUMPS alone on the real mesh (analysis, factorizations, solves) and the solve's ratio to it
        "mumps_s": ph["symbolic_factorization"] + ph["numeric_factorization"] + ph["triangular_solve"],
        "process_wall_s": r["process_wall_s"], "load_average_before": r["load_average_before"],
        "load_average_after": r["load_average_after"], "command": r["command"],
        "path_h_beam_mm": r.get("params", {}).get("path_h_beam_mm"),
        "coarse_mumps_s": t.get("coarse_mumps_s"),
    }


def fit_exponent(x, y):
    """Least-squares b of log y = a + b log x over the points with x, y > 0 (None if < 2 points)."""
    import math

    pts = [(math.log(a), math.log(b)) for a, b in zip(x, y) if a and b and a > 0 and b > 0]
    if len(pts) < 2 or len({p[0] for p in pts}) < 2:
        return None
    lx, ly = np.array(pts).T
    b, a = np.polyfit(lx, ly, 1)
    return {"exponent": float(b), "prefactor": float(math.exp(a))}


def _machine() -> dict:
    import os
    import platform

    mem = None
    try:
        with open("/proc/meminfo") as f:
            mem = round(int(f.readline().split()[1]) / 1024 ** 2, 1)
    except (OSError, ValueError, IndexError):
        pass

    return {"cores": os.cpu_count(), "memory_GB": mem, "cpu": platform.processor() or platform.machine(),
            "python": platform.python_version(), "petsc": petsc.version_string(), "blas": petsc.blas_library(),
            "maepetsc": __version__,
            "load_average_at_start": load_average()}


def bench_scaling(cfg: dict, output=None, log=print) -> dict:
    """Solve the case at every h_beam on every rank count; phases, memory, fits, speedups.

    Writes ``bench.json``, ``bench.md`` and ``bench.png`` into ``output`` (default: the config's)
    and returns the JSON-able result.
    """
    import os
    import shutil

    out = output or cfg["output"]
    os.makedirs(out, exist_ok=True)
    work = os.path.join(out, "runs")
    t_start = time.perf_counter()
    res = {"benchmark": "scaling", "config": {k: v for k, v in cfg.items() if k != "orderings"},
           "machine": _machine(), "runs": [], "failed": []}
    todo = [(h, n) for h in cfg["h_beam"] for n in cfg["ranks"]]
    for i, (h, n) in enumerate(todo, 1):
        best = None
        for _ in range(cfg["repeats"]):
            try:
                r = run_solve(cfg["case"], h, n, work, cfg["petsc_options"], output=cfg["write_fields"],
                              timeout_s=cfg["timeout_s"], threads=cfg["threads"], mpirun=cfg["mpirun"])
            except RuntimeError as e:
                res["failed"].append({"h_beam_mm": h, "ranks": n, "error": str(e)})
                log(f"[{i}/{len(todo)}] h_beam {h:g} mm, {n} rank(s): FAILED: {str(e)[:300]}")
                best = None
                break
            row = _row(r, h, n)
            if best is None or row["phases_s"]["total"] < best["phases_s"]["total"]:
                best = row
        fields = os.path.join(work, f"h{h:g}-n{n}-fields")
        if not cfg["keep_fields"] and os.path.isdir(fields):
            shutil.rmtree(fields, ignore_errors=True)
        if best is None:
            continue
        res["runs"].append(best)
        p = best["phases_s"]
        log(f"[{i}/{len(todo)}] h_beam {h:g} mm, {n} rank(s): {best['dofs']:,} dofs, {best['newton_iterations']} its, "
            f"total {p['total']:.2f} s (mesh {p['mesh']:.2f}, distribution {p['distribution']:.2f}, coarse path "
            f"{p['coarse_path']:.2f}, assembly {p['assembly']:.2f}, LU analysis {p['symbolic_factorization']:.2f}, "
            f"factorizations {p['numeric_factorization']:.2f} x{best['counts'].get('numeric_factorization')}, "
            f"solves {p['triangular_solve']:.2f}, output {p['output']:.2f}); peak RSS "
            f"{best['peak_rss_MB_max']:.0f} MB/rank; load {best['load_average_before'][:1]}")
    res["fits"] = {}
    for n in cfg["ranks"]:
        rows = sorted((r for r in res["runs"] if r["ranks"] == n), key=lambda r: r["dofs"])
        x = [r["dofs"] for r in rows]
        fits = {k: fit_exponent(x, [r["phases_s"][k] for r in rows])
                for k in ("total", "newton", *PLOT_PHASES[1:])}
        fits["total_without_coarse_path"] = fit_exponent(
            x, [r["phases_s"]["total"] - r["phases_s"]["coarse_path"] for r in rows])
        big = [r for r in rows if r["dofs"] >= 0.9e5]
        fits["total_from_1e5"] = fit_exponent([r["dofs"] for r in big], [r["phases_s"]["total"] for r in big])
        fits["peak_rss_MB_max"] = fit_exponent(x, [r["peak_rss_MB_max"] for r in rows])
        res["fits"][str(n)] = fits
    res["speedups"] = []
    by = {(r["h_beam_mm"], r["ranks"]): r for r in res["runs"]}
    base = min(cfg["ranks"])
    for h in cfg["h_beam"]:
        for n in cfg["ranks"]:
            if n == base or (h, n) not in by or (h, base) not in by:
                continue
            a, b = by[(h, base)]["phases_s"], by[(h, n)]["phases_s"]
            res["speedups"].append({"h_beam_mm": h, "dofs": by[(h, n)]["dofs"], "ranks": n, "base_ranks": base,
                                    "total": a["total"] / b["total"],
                                    "newton": a["newton"] / b["newton"] if b["newton"] > 0 else None,
                                    "numeric_factorization": (a["numeric_factorization"] / b["numeric_factorization"]
                                                              if b["numeric_factorization"] > 0 else None)})
    res["targets"] = _targets(res)
    res["machine"]["load_average_at_end"] = load_average()
    res["wall_s"] = time.perf_counter() - t_start

    write_result(out, "bench", res, scaling_markdown(res))
    plot_scaling(res, os.path.join(out, "bench.png"))
    log(f"wrote {out}/bench.json, bench.md, bench.png ({res['wall_s']:.0f} s)")
    return res


def _nearest(rows, dofs):
    import math

    return min(rows, key=lambda r: abs(math.log(r["dofs"] / dofs))) if rows else None


def _targets(res) -> dict:
    """The issue's targets (benchmarks, not tests): measured value and whether it is met."""
    one = [r for r in res["runs"] if r["ranks"] == 1]
    two = [r for r in res["runs"] if r["ranks"] == 2]
    t = {}
    r = _nearest(one, 1e5)
    if r:
        af = r["assembly_fraction_of_newton"]
        mumps_all = r["mumps_s"] + (r.get("coarse_mumps_s") or 0.0)
        ratio = r["phases_s"]["total"] / mumps_all if mumps_all > 0 else None
        t["assembly_under_10pct_of_newton_step_1rank_1e5"] = {
            "dofs": r["dofs"], "value": af, "met": af is not None and af < 0.10}
        t["solve_within_2x_of_mumps_1rank_1e5"] = {
            "dofs": r["dofs"], "value": ratio, "mumps_s": mumps_all, "total_s": r["phases_s"]["total"],
            "met": ratio is not None and ratio <= 2.0,
            "note": "total wall time of the solve / time in MUMPS (analysis, factorizations, solves; "
                    "the coarse path's included)"}
    big = max((r["dofs"] for r in one + two), default=None)
    if big:
        a = [r for r in one if r["dofs"] == big]
        b = [r for r in two if r["dofs"] == big]
        if a and b:
            s = a[0]["phases_s"]["total"] / b[0]["phases_s"]["total"]
            t["speedup_2_ranks_at_largest"] = {"dofs": big, "value": s, "met": s >= 1.6}
        mem = max(r["peak_rss_MB_max"] for r in one + two if r["dofs"] == big)
        t["peak_memory_under_4GB_per_rank_at_largest"] = {"dofs": big, "value_MB": mem, "met": mem < 4096}
    return t


def scaling_markdown(res) -> str:
    c = res["config"]
    m = res["machine"]
    lines = [f"# bench scaling: {_case_text(c['case'])}", "",
             f"{m['cores']} cores, {m['memory_GB']} GB, PETSc {m['petsc']}, BLAS {m.get('blas', 'not recorded')}, "
             f"maepetsc {m['maepetsc']}; "
             f"load average at start {m['load_average_at_start']}, at end {m.get('load_average_at_end')}; "
             f"{c['threads']} thread(s) per rank; command: `python -m maepetsc bench scaling "
             f"{c.get('path') or ''}`; {res.get('wall_s', 0):.0f} s.", "",
             "Times in seconds (the maximum over the ranks); phases on the real mesh unless noted. "
             "`assembly`: residual + Jacobian (one fused element loop with full Newton steps); "
             "`LU an.`: MUMPS analysis (count); `LU num.`: numeric factorizations (count); "
             "`coarse`: the two-level solve's load path on the coarse mesh; `step`: one Newton step on the "
             "real mesh; RSS: peak resident memory of the most loaded rank.", "",
             "| dofs | ranks | its | mesh | distrib. | compile | coarse | assembly | LU an. | LU num. | solves | "
             "output | other | total | step | asm/step | RSS MB | MUMPS MB | load |",
             "|" + "---|" * 19]
    for r in sorted(res["runs"], key=lambda r: (r["dofs"], r["ranks"])):
        p, k = r["phases_s"], r["counts"]
        mm = (r.get("mumps") or {}).get("memory_MB_max_rank")
        af = r["assembly_fraction_of_newton"]
        lines.append(
            f"| {r['dofs']:,} | {r['ranks']} | {r['newton_iterations']} | {p['mesh']:.2f} | {p['distribution']:.2f} | "
            f"{p['compile']:.2f} | {p['coarse_path']:.2f} | {p['assembly']:.2f} | "
            f"{p['symbolic_factorization']:.2f} ({k.get('symbolic_factorization')}) | "
            f"{p['numeric_factorization']:.2f} ({k.get('numeric_factorization')}) | {p['triangular_solve']:.3f} | "
            f"{p['output']:.2f} | {p['other']:.2f} | **{p['total']:.2f}** | {r['newton_step_s']:.2f} | "
            f"{'' if af is None else f'{100 * af:.1f} %'} | {r['peak_rss_MB_max']:.0f} | "
            f"{mm if mm is not None else ''} | "
            f"{r['load_average_before'][0] if r['load_average_before'] else ''} |")
    lines += ["", "Fitted exponent b of time ~ dofs^b (least squares over all sizes; `total >= 1e5`: over the "
              "sizes from 1e5 dofs):", "", "| ranks | total | total >= 1e5 | total - coarse path | newton | "
              "numeric factorization | assembly | distribution | mesh | peak RSS |", "|" + "---|" * 10]
    for n, f in res["fits"].items():
        def e(k):
            return "" if not f.get(k) else f"{f[k]['exponent']:.2f}"
        lines.append(f"| {n} | {e('total')} | {e('total_from_1e5')} | {e('total_without_coarse_path')} | "
                     f"{e('newton')} | "
                     f"{e('numeric_factorization')} | {e('assembly')} | {e('distribution')} | {e('mesh')} | "
                     f"{e('peak_rss_MB_max')} |")
    if res["speedups"]:
        lines += ["", "| dofs | speedup total | Newton | numeric factorization |", "|---|---|---|---|"]
        for s in res["speedups"]:
            lines.append(f"| {s['dofs']:,} ({s['base_ranks']} -> {s['ranks']} ranks) | {s['total']:.2f} | "
                         f"{_f(s['newton'])} | {_f(s['numeric_factorization'])} |")
    if res["targets"]:
        lines += ["", "Targets (benchmarks):", ""]
        for k, v in res["targets"].items():
            val = v.get("value", v.get("value_MB"))
            lines.append(f"* {k}: {_f(val, 3)} at {v['dofs']:,} dofs: {'met' if v['met'] else 'NOT met'}")
    if res["failed"]:
        lines += ["", "Failed runs:", ""] + [f"* h_beam {f['h_beam_mm']} mm, {f['ranks']} ranks: {f['error']}"
                                              for f in res["failed"]]
    return "\n".join(lines) + "\n"


def _f(v, nd=2):
    return "" if v is None else f"{v:.{nd}f}"


def _case_text(case) -> str:
    return ", ".join(f"{k} {v}" for k, v in case.items())


def plot_scaling(res, path) -> None:
    """Log-log time per phase vs dofs (solid: the smallest rank count, dashed: the others) and peak RSS."""
    plt = plotting.pyplot()
    fig, (ax, ax2) = plt.subplots(1, 2, figsize=(13, 5.5), gridspec_kw={"width_ratios": [2.2, 1]})
    ranks = sorted({r["ranks"] for r in res["runs"]})
    styles = ["-", "--", ":", "-."]
    colors = dict(zip(PLOT_PHASES, plt.rcParams["axes.prop_cycle"].by_key()["color"] * 2))
    for j, n in enumerate(ranks):
        rows = sorted((r for r in res["runs"] if r["ranks"] == n), key=lambda r: r["dofs"])
        x = np.array([r["dofs"] for r in rows], dtype=float)
        for k in PLOT_PHASES:
            y = np.array([r["phases_s"][k] for r in rows])
            ok = y > 0
            if not ok.any():
                continue
            lab = k.replace("_", " ")
            if k == "total":
                f = res["fits"].get(str(n), {}).get("total")
                lab += f" (fit b = {f['exponent']:.2f})" if f else ""
            ax.loglog(x[ok], y[ok], styles[j % 4], marker="o", ms=3, color=colors[k],
                      lw=2.2 if k == "total" else 1.2, label=f"{lab}, {n} rank{'s' if n > 1 else ''}")
        f = res["fits"].get(str(n), {}).get("total")
        if f and len(x) > 1:
            xx = np.geomspace(x.min(), x.max(), 20)
            ax.loglog(xx, f["prefactor"] * xx ** f["exponent"], ":", color="k", lw=0.8)
        ax2.loglog(x, [r["peak_rss_MB_max"] for r in rows], styles[j % 4], marker="o",
                   label=f"{n} rank{'s' if n > 1 else ''}")
    ax.set_xlabel("dofs")
    ax.set_ylabel("time (s)")
    ax.set_title("time per phase (dotted black: power-law fit of the total)")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=6.5, ncol=2)
    ax2.axhline(4096, color="r", lw=0.8, ls=":", label="4 GB")
    ax2.set_xlabel("dofs")
    ax2.set_ylabel("peak RSS per rank, max over ranks (MB)")
    ax2.grid(True, which="both", alpha=0.3)
    ax2.legend(fontsize=8)
    fig.suptitle(f"bench scaling: {_case_text(res['config']['case'])}", fontsize=9)
    fig.tight_layout()
    plotting.save(fig, path)


def bench_orderings(cfg: dict, output=None, log=print) -> dict:
    """MUMPS orderings at one size: analysis and factorization times, fill and memory per option.

    Sequential orderings ICNTL(7) = each of ``orderings.icntl_7`` on every rank count, and the
    parallel analysis ICNTL(28) = 2 with ICNTL(29) = each of ``orderings.parallel`` on more than
    one rank. Writes ``orderings.json`` and ``orderings.md``.
    """
    import os

    o = cfg["orderings"]
    out = output or cfg["output"]
    work = os.path.join(out, "orderings-runs")
    h = float(o["h_beam"])
    variants = []
    for n in o["ranks"]:
        for v in o["icntl_7"]:
            variants.append((n, f"ICNTL(7)={v} ({_ordering_name(v)})", ["-mat_mumps_icntl_7", str(v)]))
        for v in o["petsc_orderings"]:
            variants.append((n, f"PETSc ordering {v} (ICNTL(7)=1)", ["-pc_factor_mat_ordering_type", str(v)]))
        if n > 1:
            for v in o["parallel"]:
                variants.append((n, f"ICNTL(28)=2, ICNTL(29)={v} ({PARALLEL_ORDERINGS.get(v, v)})",
                                 ["-mat_mumps_icntl_28", "2", "-mat_mumps_icntl_29", str(v)]))
    res = {"benchmark": "orderings", "h_beam_mm": h, "case": cfg["case"], "machine": _machine(), "runs": [],
           "failed": []}
    for i, (n, name, opts) in enumerate(variants, 1):
        try:
            r = run_solve(cfg["case"], h, n, os.path.join(work, f"variant{i}"),
                          list(cfg["petsc_options"]) + opts, output=False, timeout_s=cfg["timeout_s"],
                          threads=cfg["threads"], mpirun=cfg["mpirun"])
        except RuntimeError as e:
            res["failed"].append({"ranks": n, "option": name, "error": str(e)})
            log(f"[{i}/{len(variants)}] {n} rank(s), {name}: FAILED {str(e)[:200]}")
            continue
        row = _row(r, h, n)
        row.update(option=name, petsc_options=opts)
        k, p = row["counts"], row["phases_s"]
        nn = max(1, k.get("numeric_factorization") or 1)
        mu = row["mumps"] or {}
        row["numeric_factorization_each_s"] = p["numeric_factorization"] / nn
        res["runs"].append(row)
        log(f"[{i}/{len(variants)}] {n} rank(s), {name}: used {mu.get('ordering')}, analysis "
            f"{p['symbolic_factorization']:.2f} s, factorization {row['numeric_factorization_each_s']:.3f} s each "
            f"(x{nn}), factor entries {mu.get('factor_entries', 0):,}, MUMPS {mu.get('memory_MB_max_rank')} MB/rank, "
            f"total {p['total']:.2f} s; load {row['load_average_before'][:1]}")

    lines = [f"# bench orderings: {_case_text(cfg['case'])}, h_beam {h} mm", "",
             "Real mesh only (the coarse path's factorizations excluded); times: maximum over the ranks.", "",
             "| ranks | option | ordering used | dofs | analysis (s) | factorization, each (s) | "
             "solve, each (ms) | factor entries | MUMPS MB/rank | peak RSS MB | total (s) |",
             "|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in res["runs"]:
        p, k, mu = r["phases_s"], r["counts"], r["mumps"] or {}
        ns = max(1, k.get("triangular_solve") or 1)
        used = mu.get("ordering", "") + (" (parallel)" if mu.get("parallel_analysis") else "")
        lines.append(f"| {r['ranks']} | {r['option']} | {used} | "
                     f"{r['dofs']:,} | {p['symbolic_factorization']:.3f} | {r['numeric_factorization_each_s']:.3f} | "
                     f"{1e3 * p['triangular_solve'] / ns:.1f} | {mu.get('factor_entries', 0):,} | "
                     f"{mu.get('memory_MB_max_rank', '')} | {r['peak_rss_MB_max']:.0f} | {p['total']:.2f} |")
    if res["failed"]:
        lines += ["", "Failed:", ""]
        for f in res["failed"]:
            why = ("MUMPS INFOG(1) = -38: this MUMPS build has no PT-SCOTCH/ParMETIS for the parallel analysis"
                   if "INFOG(1) = -38" in f["error"] else f["error"][-300:])
            lines.append(f"* {f['ranks']} ranks, {f['option']}: {why}")
    write_result(out, "orderings", res, "\n".join(lines) + "\n")
    log(f"wrote {out}/orderings.json, orderings.md")
    return res


def _ordering_name(v):
    return ORDERINGS.get(int(v), str(v))


if __name__ == "__main__":
    import json

    print(json.dumps(bench_kernels(), indent=2))
