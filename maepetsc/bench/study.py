"""``bench study``: a study file timed as whole ``mpirun`` processes, with its solver work.

The ``[study]`` table of ``runs/bench.toml``: the study file (``""``: ``runs/paper.toml``, the
default study), the rank count, ``warmup`` runs that are not counted (they fill Numba's cache)
and ``repeats`` counted ones, each ``mpirun -n RANKS python -m maepetsc study FILE -o DIR`` into a
temporary directory. Per run: the process wall and CPU time (the operating system's account of
mpirun and its ranks), the study's own wall time, the kept fields converged, the solver work
summed over the cases (:func:`maepetsc.study.report.case_work`) and the SHA-256 of
``results.csv``. Written: ``study.json`` and ``study.md`` (a table of the runs and their median).
"""
from __future__ import annotations

import csv
import hashlib
import os
import re
import resource
import statistics
import subprocess
import sys
import tempfile
import time

from maepetsc.bench.harness import env, load_average, machine, write_result
from maepetsc.study import report, spec as studyspec


# the solver work of a run: report.case_work's keys summed over the cases
WORK = ("newton_iterations", "numeric_factorization", "triangular_solve", "krylov_iterations",
        "modal_numeric_factorization", "modal_triangular_solve", "coarse_path_numeric_factorization")


def study_file(st: dict) -> str:
    """The study file of the ``[study]`` table (the default study for ``""``)."""
    return st["file"] or str(studyspec.default_study_file())


def _cpu_children_s() -> float:
    r = resource.getrusage(resource.RUSAGE_CHILDREN)
    return r.ru_utime + r.ru_stime


def run_once(cfg: dict, study, path: str, out: str) -> dict:
    """One ``mpirun`` of the study file ``path`` (``study``, as loaded from it) into ``out``: times,
    fields, solver work, results digest."""
    st = cfg["study"]
    cmd = [*cfg["mpirun"], "-n", str(st["ranks"]), sys.executable, "-m", "maepetsc", "study", path, "-o", out,
           *map(str, st["petsc_options"])]
    cpu0, t0 = _cpu_children_s(), time.perf_counter()
    try:
        p = subprocess.run(cmd, env=env(cfg["threads"]), capture_output=True, text=True, timeout=cfg["timeout_s"])
    except subprocess.TimeoutExpired:
        raise RuntimeError(f"study {path}: no result within {cfg['timeout_s']:g} s") from None
    wall, cpu = time.perf_counter() - t0, _cpu_children_s() - cpu0
    if p.returncode != 0:
        raise RuntimeError(f"study {path} failed (exit {p.returncode}): {(p.stderr or p.stdout).strip()[-800:]}")
    m = re.search(r"wall time ([0-9.]+) s", p.stdout)
    csv_path = os.path.join(out, "results.csv")
    with open(csv_path, newline="") as f:
        rows = list(csv.DictReader(f))
    with open(csv_path, "rb") as f:
        digest = hashlib.sha256(f.read()).hexdigest()
    # a fresh run stores every branch with its counts; a case without a coarse path adds none
    work = {k: 0 for k in WORK}
    for c in study.cases:
        w = report.case_work(out, c)
        for k in WORK:
            work[k] += (w or {}).get(k) or 0
    return {"process_wall_s": wall, "cpu_s": cpu, "study_wall_s": float(m.group(1)) if m else None,
            "fields": len(rows), "converged": sum(r["converged"] == "True" for r in rows),
            "work": work, "results_sha256": digest}


def bench_study(cfg: dict, output=None, log=print) -> dict:
    """Run the ``[study]`` table of ``cfg`` (see the module docstring); write ``study.json`` and
    ``study.md`` into ``output`` (default ``cfg["output"]``). Returns the JSON-able result."""
    st = cfg["study"]
    out = output or cfg["output"]
    path = study_file(st)
    study = studyspec.load(path)                # a bad study file fails here, before any run
    res = {"machine": machine(), "study_file": path, "ranks": st["ranks"], "warmup": st["warmup"],
           "repeats": st["repeats"], "petsc_options": [str(o) for o in st["petsc_options"]], "runs": []}
    with tempfile.TemporaryDirectory() as d:
        for k in range(st["warmup"] + st["repeats"]):
            counted = k >= st["warmup"]
            r = run_once(cfg, study, path, os.path.join(d, f"run{k}"))
            if counted:
                res["runs"].append(r)
            log(f"{'run' if counted else 'warm-up'} {k + 1}/{st['warmup'] + st['repeats']}: "
                f"{r['process_wall_s']:.2f} s wall, {r['cpu_s']:.1f} s CPU, {r['converged']}/{r['fields']} fields "
                f"converged, {r['work']['numeric_factorization']} factorizations")
    walls = [r["process_wall_s"] for r in res["runs"]]
    res["process_wall_s"] = {"median": statistics.median(walls), "min": min(walls), "max": max(walls)}
    res["cpu_s_median"] = statistics.median(r["cpu_s"] for r in res["runs"])
    res["results_identical"] = len({r["results_sha256"] for r in res["runs"]}) == 1
    res["load_average_at_end"] = load_average()
    write_result(out, "study", res, study_markdown(res))
    log(f"wrote {out}/study.json, study.md")
    return res


def study_markdown(res) -> str:
    """The runs as a Markdown table, then the median and the setting."""
    L = ["| run | process wall s | CPU s | study wall s | converged fields | Newton its | factorizations | "
         "triangular solves | GMRES its | modal factorizations | modal triangular solves | coarse path "
         "factorizations |", "|" + "---|" * 12]
    for i, r in enumerate(res["runs"], 1):
        w = r["work"]
        sw = "—" if r["study_wall_s"] is None else f"{r['study_wall_s']:.1f}"
        L.append(f"| {i} | {r['process_wall_s']:.2f} | {r['cpu_s']:.1f} | {sw} | {r['converged']}/{r['fields']} | "
                 + " | ".join(str(w[k]) for k in WORK) + " |")
    w = res["process_wall_s"]
    m = res["machine"]
    opts = " ".join(res["petsc_options"]) or "none"
    L += ["", f"Process wall time {w['median']:.2f} s (median; {w['min']:.2f}-{w['max']:.2f}), CPU "
          f"{res['cpu_s_median']:.1f} s (median), {len(res['runs'])} run(s) after {res['warmup']} warm-up run(s); "
          f"results.csv {'identical in every run' if res['results_identical'] else 'NOT identical between runs'}. "
          f"`mpirun -n {res['ranks']} python -m maepetsc study {res['study_file']} -o DIR`, PETSc options: {opts}; "
          f"{m['cores']} cores, BLAS {m['blas']}; load average {m['load_average_at_start']} -> "
          f"{res['load_average_at_end']}.", ""]
    return "\n".join(L)
