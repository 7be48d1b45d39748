"""Run (or resume) a study: the branches to compute, the meshes, the cases shared over the ranks
(:mod:`maepetsc.study.schedule`) and solved (:mod:`maepetsc.study.execute`), then ``results.csv``,
the figures and the report from the stored branches (:mod:`maepetsc.study.collect`).
"""
from __future__ import annotations

import os
import time

from maepetsc.fem import meshing
from maepetsc.model.config import ConfigError
from maepetsc.post.output import remove_stale_temporaries
from maepetsc.solve import perf
from maepetsc.study import figures, reference, report
from maepetsc.study.collect import (DIM3_COLUMNS, GENERAL_COLUMNS, RESULT_COLUMNS, beam_outline_loop, branch_state,
                                    collect, section_outline_loop, write_results_csv)
from maepetsc.study.execute import run_case
from maepetsc.study.layout import write_field_collections
from maepetsc.study.schedule import (Root, assign, balance, cost_estimate, init_slepc_everywhere, mesh_key,
                                     raise_any)
from maepetsc.study.spec import Study, case_name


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
    root = Root(comm)
    log = log or (lambda s: None)
    out = output or study.output

    stale = root(remove_stale_temporaries, out)
    if stale:
        log(f"removed {len(stale)} temporary file(s) left by an interrupted run")
    state = root(lambda: {c.name: {k: branch_state(out, c, k) for k in c.branches} for c in study.cases})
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
        init_slepc_everywhere()
    for case in study.cases:
        if not todo[case.name]:
            log(f"{case.name:24s} up to date ({', '.join(case.branches)}), skipped")
    meshes = {}                     # one mesh per distinct mesh settings, built once, on every rank
    for case in work:
        mkey = mesh_key(case)
        if mkey not in meshes:
            t0 = time.perf_counter()
            m = meshing.make_mesh(case.cfg.mesh_spec, comm)
            meshes[mkey] = (m, beam_outline_loop(m) if case.cfg.dim == 2 else section_outline_loop(m))
            log(f"mesh: {m.n_vertices} vertices, {m.n_cells} cells, h_beam = {case.cfg['h_beam']} mm, "
                f"air: {case.cfg.air_domain} ({time.perf_counter() - t0:.1f} s)")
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


def _run_all(study, work, todo, meshes, mode, comm, PETSc, out, progress, verbose, pool, t_epoch) -> dict:
    """Solve the cases: whole cases per rank (``cases``) or each case on all ranks (``mesh``).

    With ``cases``, the rank of the least estimated load then draws the figures that need no
    results table (:func:`maepetsc.study.figures.row_free_jobs`) while the others finish their
    cases. ``t_epoch``: the run's start (time.time(), the same on every rank). Returns (on every
    rank) those figures' paths by job name."""
    early = {}
    if mode == "cases":
        parts = assign(work, comm.size)
        err = None
        try:
            for case in parts[comm.rank]:
                run_case(case, todo[case.name], *meshes[mesh_key(case)], PETSc, out, progress, verbose,
                          PETSc.COMM_SELF, pool)
        except Exception as e:  # noqa: BLE001 - reported on every rank below (no rank left waiting)
            err = f"rank {comm.rank}: {type(e).__name__}: {e}"
        loads = [sum(cost_estimate(c) for c in p) for p in parts]
        if err is None and work and comm.size > 1 and comm.rank == loads.index(min(loads)):
            # the field maps only from this run's fields file if this run recomputes their case
            fc = figures.field_case_of(study)
            since = t_epoch if fc is not None and todo.get(fc.name) else None
            err = _draw(figures.row_free_jobs(study, out, since), early, comm)
        raise_any(comm, err)
        for part in comm.allgather(early):
            early.update(part)
    else:
        for case in work:
            run_case(case, todo[case.name], *meshes[mesh_key(case)], PETSc, out, progress, verbose,
                      PETSc.COMM_WORLD, pool)
    return early


def _finish(study: Study, out: str, info: dict, t_start: float, log, comm, early=None) -> None:
    """Collective: results.csv and the report on rank 0, the figures shared over the ranks."""
    root = Root(comm)
    rows, failures = root(collect, study, out)
    general = any(c.group != case_name(c.cfg.sample, c.cfg.params) for c in study.cases)
    gaps = ["magnet_gap_mm"] if any(c.gap_mm is not None for c in study.cases) else []
    dim3 = DIM3_COLUMNS if any(c.cfg.dim == 3 for c in study.cases) else []
    ref = []
    if study.elastica:
        rows = root(reference.with_elastica, rows)
        ref = reference.ELASTICA_COLUMNS
    root(write_results_csv, os.path.join(out, "results.csv"), rows,
         RESULT_COLUMNS + (GENERAL_COLUMNS if general else []) + gaps + dim3 + ref)
    root(write_field_collections, out, study.cases)        # cases/NAME/fields.pvd: the fields along H0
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
    mine = balance([j.cost_s for j in todo], comm.size)[comm.rank]
    drawn = dict(early)
    raise_any(comm, _draw([todo[i] for i in mine], drawn, comm))
    for part in comm.allgather(drawn):
        drawn.update(part)
    return [drawn[j.name] for j in every if j.name in drawn]
