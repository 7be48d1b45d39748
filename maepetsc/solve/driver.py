"""The solve driver, in one place: a case along its load path, and the result of a solve.

:func:`follow` takes a :class:`~maepetsc.solve.problem.Cantilever` along branches of fields
(:func:`maepetsc.solve.loadpath.branches_of`) by the scheme its configuration asks for: the rigid
body's one linear solve per field, the two-level scheme (the load path on a coarse P1 mesh, then
Newton on the case's mesh from its states, :func:`maepetsc.solve.loadpath.two_level`), or
continuation on the case's mesh. :func:`solve` is one case from its configuration to its
:class:`~maepetsc.solve.result.SolveResult`. The command line, the Python API, the studies and the
fit's forward model all call these; none re-implements them.
"""
from __future__ import annotations

import time
from dataclasses import dataclass, field

from maepetsc.model.options import Air, FarField, MsLaw
from maepetsc.solve import estimate, loadpath, perf, quantities
from maepetsc.solve.continuation import ContinuationError
from maepetsc.solve.problem import Cantilever
from maepetsc.solve.result import Solution, SolveResult

COARSE_STAGE = "coarse load path"


@dataclass
class PathOutcome:
    """How a :func:`follow` went: totals on the case's mesh, the branches that stopped
    (``failed``: branch -> :class:`~maepetsc.solve.loadpath.Failure`), the fields reached by
    continuation instead of a guess (``fallbacks``); ``two_level``: the coarse path's states were
    used (``coarse_s`` its wall time, ``coarse_stage_id`` its PETSc log stage, ``overlapped``: it
    ran on the last rank while rank 0 built the mesh); ``coarse_reason``: why a coarse path that
    was asked for stopped."""
    steps: int = 0
    iterations: int = 0
    failed: dict = field(default_factory=dict)
    fallbacks: int = 0
    two_level: bool = False
    coarse_s: float | None = None
    coarse_stage_id: int | None = None
    coarse_reason: str | None = None
    overlapped: bool = False
    guesses: object = None


def _raise(failure):
    raise failure.error


def follow(case, branches: dict, on_point=None, on_failure=_raise, on_step=None, log=None, guesses=None,
           increments=True, pre=None, coarse=True, outcome: PathOutcome | None = None) -> PathOutcome:
    """Solve ``case`` along ``branches`` (``{"zero": [0.0], "pos": [...], "neg": [...]}``).

    ``on_point(branch, Point)`` sees every kept field (:class:`maepetsc.solve.loadpath.Point`,
    its ``X`` valid during the call), ``on_failure(Failure)`` a branch that stops (default:
    raise its ContinuationError), ``on_step(H0, X, its)`` every accepted continuation step.
    ``guesses``: states to start Newton from (a previous level of a convergence study), else the
    two-level scheme's coarse path where :func:`~maepetsc.solve.loadpath.two_level` applies, ``coarse``
    is set and the remanence is not a function (the coarse mesh's case would not have it); ``pre``:
    the coarse path's states computed already (:func:`~maepetsc.solve.loadpath.mesh_and_coarse_path`).
    ``outcome``: the :class:`PathOutcome` to fill (its scheme is set before the first ``on_point``,
    so a callback may read it), else a new one.
    """
    log = log or (lambda s: None)
    out = outcome if outcome is not None else PathOutcome()
    if case.cfg.rigid:
        _rigid(case, branches, on_point, out)
        return out
    if guesses is None and coarse:
        guesses = coarse_guesses(case, branches, out, log, pre)
    res = loadpath.run_branches(case, branches, on_point=on_point, on_failure=on_failure, guesses=guesses,
                                increments=increments, log=log, on_step=on_step)
    out.steps, out.iterations, out.failed, out.fallbacks = res.steps, res.iterations, res.failed, res.fallbacks
    out.guesses = guesses
    return out


def coarse_guesses(case, branches: dict, out: PathOutcome, log=None, pre=None):
    """The two-level scheme's guesses for ``case`` along ``branches`` where it applies
    (:func:`~maepetsc.solve.loadpath.two_level`, the remanence not a function: the coarse mesh's
    case would not have it), else None: the coarse path's states, in a PETSc log stage of its own
    (``pre``: computed already, on the last rank while rank 0 built the mesh). ``out`` records
    the scheme; a coarse path that stops is logged and leaves the direct scheme."""
    cfg = case.cfg
    if case.rows.function is not None or not loadpath.two_level(cfg, case.mesh):
        return None
    guesses = None
    if pre is not None:
        guesses, out.coarse_reason, out.coarse_s = pre["states"], pre["reason"], pre["coarse_s"]
        out.coarse_stage_id, out.overlapped = pre["stage_id"], True
    else:
        t0 = time.perf_counter()
        targets = sorted({h for hs in branches.values() for h in hs})
        with perf.stage(case.PETSc, COARSE_STAGE) as st:     # the real mesh's events stay in the main stage
            try:
                guesses = loadpath.coarse_path_states(cfg, case.PETSc, targets, comm=case.comm, mesh=case.mesh,
                                                      material=case.material)
            except ContinuationError as e:
                out.coarse_reason = f"the coarse load path stopped ({e})"
        out.coarse_s, out.coarse_stage_id = time.perf_counter() - t0, st.id
    if guesses is None:
        (log or (lambda s: None))(f"load path (P1) on h_beam = {cfg.path_h_beam} mm: {out.coarse_reason}; "
                                  "following the load path on the real mesh instead")
        out.overlapped = False
    else:
        out.two_level = True
    return guesses


def _rigid(case, branches, on_point, out):
    """u = 0: the potential alone, one linear solve per field (the factor only switches the magnets on)."""
    for kind, targets in branches.items():
        for H0 in targets:
            t0 = time.perf_counter()
            case.set_load(1.0, H0)
            ok, its, reason = case.solver.solve(case.X)
            if not ok:
                raise RuntimeError(f"rigid potential solve failed: {reason}")
            out.steps += 1
            out.iterations += its
            if on_point:
                on_point(kind, loadpath.Point(H0, case.X, 1, its, (1, its), time.perf_counter() - t0))


def solve(cfg, PETSc, log=None, on_case=None, comm=None, remanence=None, on_step=None) -> Solution:
    """One case of ``cfg`` (a validated config) at its ``H0``: the :class:`Solution` at the final
    state. ``on_case(case)`` (if given) sees the new Cantilever before anything is solved (checks
    that need the mesh); ``on_step(case, H0, X, its)`` every accepted continuation step on the
    case's mesh. Raises ContinuationError (with ``.case`` at its last converged state)."""
    log = log or (lambda s: None)
    perf.begin(PETSc)             # PETSc event log: factorization / triangular-solve times in timings_s
    t0 = time.perf_counter()
    comm = comm if comm is not None else PETSc.COMM_WORLD
    ev0 = perf.events(PETSc, comm.tompi4py())     # this solve's events are the difference
    announced = estimate.announce(cfg, comm.size, log)   # a large run: its size before the mesh is built
    pre = None
    if (loadpath.two_level(cfg) and remanence is None
            and loadpath.overlaps_mesh_and_coarse_path(cfg, comm.size) and comm == PETSc.COMM_WORLD):
        pre = loadpath.mesh_and_coarse_path(cfg, PETSc, COARSE_STAGE)   # rank 0 meshes, the last rank follows the path
    case = Cantilever(cfg, PETSc, log=log, mesh=pre["mesh"] if pre else None, comm=comm, remanence=remanence)
    if pre:
        case.timings["mesh_s"] = pre["mesh_s"]
    if on_case is not None:
        on_case(case)
    log(f"mesh: {case.mesh.n_vertices} vertices, {case.mesh.n_cells} cells; {case.dofs} dofs on "
        f"{case.comm.size} rank(s); air = {cfg.air}{' (rigid)' if cfg.rigid else ''}")
    if announced is None:                          # a mesh file: from its dofs, before any Newton step
        estimate.announce(cfg, comm.size, log, dofs=case.dofs)
    try:
        path = follow(case, loadpath.branches_of([cfg.H0]), log=log, pre=pre,
                      on_step=None if on_step is None else (lambda h, X, its: on_step(case, h, X, its)))
    except ContinuationError as e:
        e.case = case
        raise
    if path.two_level:
        log(f"load path (P1) on h_beam = {cfg.path_h_beam} mm: {path.coarse_s:.2f} s"
            f"{' (on the last rank while rank 0 built the mesh)' if path.overlapped else ''}; "
            f"Newton on the real mesh from it: {path.iterations} its"
            f"{' (after a continuation on the real mesh)' if path.fallbacks else ''}")
    elif not cfg.rigid:
        log(f"gravity and H0 = {cfg.H0:g} A/m: {path.steps} step(s), {path.iterations} Newton its")
    return result_of(case, path, t0, ev0)


def result_of(case, path: PathOutcome, t0: float, events0: dict | None = None, point=None) -> Solution:
    """The :class:`Solution` of ``case`` at its current state, reached by ``path`` from the time
    ``t0`` (``time.perf_counter()``) and the PETSc events ``events0`` (:func:`maepetsc.solve.perf.events`
    then; None: from the process's start): state, timings, solver work, memory (collective).
    ``point``: a kept field of a path (:class:`~maepetsc.solve.loadpath.Point`, during its
    ``on_point`` call: the case is at its load): its state, and its steps and Newton iterations on
    the case's mesh from the unloaded state."""
    cfg, PETSc = case.cfg, case.PETSc
    two_level = path.two_level and not path.fallbacks
    t_post = time.perf_counter()
    X = case.X if point is None else point.X
    steps, iterations = path.steps, path.iterations
    if point is not None:
        base = point.coarse or {}
        steps = point.steps - base.get("load_steps", 0)
        iterations = point.iterations - base.get("newton_iterations", 0)
    summary = quantities.state_summary(case, X)
    extra = dict(summary.extra)
    if cfg.rigid:
        extra.update(quantities.body_means(case, summary.raw))
    tm = dict(case.timings)
    tm["postprocess_s"] = time.perf_counter() - t_post
    st = case.solver.timings
    tm["assembly_s"] = st["residual_s"] + st["jacobian_s"]
    tm["linear_solve_s"] = max(0.0, st["solve_s"] - tm["assembly_s"] - st["precheck_s"])
    # the split on the real mesh (the coarse path of a two-level solve is its own log stage):
    # SNES callbacks (with full Newton steps the residual call fills the Jacobian too) and
    # PETSc's events for MUMPS' analysis, numeric factorizations and triangular solves
    tm.update(residual_s=st["residual_s"], jacobian_s=st["jacobian_s"], precheck_s=st["precheck_s"],
              newton_s=st["solve_s"], tangent_s=st["tangent_s"])
    ev = perf.events(PETSc, case.mpi)
    if events0 is not None:
        ev = perf.events_since(events0, ev)
    for phase in ("symbolic_factorization", "numeric_factorization", "triangular_solve"):
        tm[phase + "_s"] = ev[phase]["time_s"]
    coarse_counts = None
    if two_level:
        tm["coarse_path_s"] = path.coarse_s
        cev = perf.events(PETSc, case.mpi, path.coarse_stage_id)
        tm["coarse_mumps_s"] = sum(cev[p]["time_s"] for p in ("symbolic_factorization", "numeric_factorization",
                                                               "triangular_solve"))
        coarse_counts = {p: cev[p]["count"] for p in ("symbolic_factorization", "numeric_factorization")}
    tm["total_s"] = time.perf_counter() - t0
    tm["cpu_s_per_rank"] = case.mpi.allgather(round(time.process_time(), 2))   # below total_s on a shared machine
    mat = case.material
    params = ({k: mat[k] for k in ("sample", "params", "G", "kappa", "chi0", "Mr", "rho")}
              | {"A": cfg.A if cfg.air == Air.PAPER else None, "gravity_m_per_s2": 9.81 if cfg.gravity else 0.0,
                 "H0_A_per_m": case.H0, "h_beam_mm": cfg.h_beam, "box_mm": cfg.box,
                 "path_h_beam_mm": cfg.path_h_beam if two_level else None, "length_mm": cfg.length,
                 "thickness_mm": cfg.thickness, "H0_angle_deg": case.H0_angle, "Mr_angle_deg": cfg.Mr_angle,
                 "linear_solver": case.solver.linear_solver}
              | ({"ms_law": cfg.ms_law, "Ms_A_per_m": mat["Ms"]} if cfg.ms_law != MsLaw.LINEAR else {})
              | ({"far_field": "kelvin", "radius_mm": round(float(case.mesh.radius) * 1e3, 6)}
                 if cfg.far_field == FarField.KELVIN else {})
              | ({"dim": 3, "width_mm": cfg.width, "corner_radius_mm": cfg.corner_radius,
                  "symmetry": case.mesh.symmetry} if cfg.dim == 3 else {}))
    s = case.solver
    counts = {"residual_evaluations": s.n_residual, "jacobian_evaluations": s.n_jacobian,
              "fused_residual_jacobian": s.fused, "jacobians_from_the_residual_loop": getattr(s, "n_fused_reused", 0),
              "tangent_solves": s.n_tangent, "krylov_iterations": s.n_krylov,
              "tangent_krylov_iterations": s.n_tangent_krylov, "krylov_per_newton_step": s.krylov_per_newton or None,
              **{phase: ev[phase]["count"] for phase in ("symbolic_factorization", "numeric_factorization",
                                                         "triangular_solve")},
              **({"coarse_path": coarse_counts} if two_level else {})}
    result = SolveResult(
        tip_ux_mm=summary.tip_ux_mm, tip_uz_mm=summary.tip_uz_mm, top_surface_mm=summary.top_surface_mm,
        energy_J_per_m=summary.energy_J_per_m, min_J2=summary.min_J2, state_extra=extra,
        H0_A_per_m=case.H0, dofs=case.dofs, ranks=case.comm.size, load_steps=steps,
        newton_iterations=iterations, air=cfg.air, params=params, region_materials=case.materials[1:] or None,
        mesh=_mesh_record(case.mesh, cfg), versions=perf.versions(), timings_s=tm,
        coarse_path_overlapped_with_mesh=bool(two_level and path.overlapped), counts=counts,
        mumps=perf.mumps_info(s.snes), peak_rss_MB_per_rank=perf.peak_rss_MB(case.mpi),
        threads_per_rank=case.mpi.allgather(perf.thread_count()), residual_history=s.history)
    return Solution(result, case, summary.raw)


def _mesh_record(mesh, cfg) -> dict:
    """What the mesh was: the file read (hash, unit) or the generation settings; its size."""
    src = getattr(mesh, "source", None) or {"file": None, "h_beam_mm": cfg.h_beam, "h_far_mm": cfg.h_far,
                                            "box_mm": cfg.box}
    return dict(src, vertices=mesh.n_vertices, cells=mesh.n_cells)
