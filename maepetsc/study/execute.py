"""One case of a study, solved: its branches along the load path of the solve driver, every kept
field's record (tip, energy, f1 and f2, outline) and its field files, the branch files for resume.
"""
from __future__ import annotations

import math
import os
import time

from maepetsc.post import output
from maepetsc.solve import driver, perf, quantities
from maepetsc.solve.modes import bending_frequencies
from maepetsc.solve.problem import Cantilever
from maepetsc.study.layout import branch_file, field_dir
from maepetsc.study.schedule import Root
from maepetsc.study.spec import Case


def run_case(case: Case, kinds: list, mesh, loop, PETSc, out: str, log, verbose: bool, pcomm, pool: list):
    """Solve the branches ``kinds`` of ``case`` on the PETSc communicator ``pcomm``; write its files.

    ``pool`` holds the Cantilevers built so far; one on the same mesh and air model is reused."""
    t0 = time.perf_counter()
    mpi = pcomm.tompi4py()
    root = Root(mpi)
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
        root(lambda: output.write_json(branch_file(out, case, kind), rec))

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
