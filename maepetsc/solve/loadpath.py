"""The load path of a case, in one place: gravity, then the field branches, kept fields, fallbacks.

A *branch* is a list of fields of one sign in the order of increasing |H0| (``"zero"`` is the
branch ``[0.0]``, the gravity state). Every branch starts from the gravity state. Two schemes:

- direct: gravity by continuation, then each branch by continuation in H0 on the case's mesh;
- with *guesses* (the two-level scheme, or a convergence study's previous level): each kept field
  by Newton on the case's mesh from the guess at that field, interpolated (optionally plus the
  increment from the previous kept field, see :func:`correct_at`); a field whose Newton solve
  fails is reached by continuation on the case's mesh from the previous kept field instead.

The two-level guesses come from :func:`coarse_path_states`: the direct scheme on a coarse P1
mesh (``path_h_beam``). Callers record what they need through ``on_point`` / ``on_failure``;
none of them re-implements the scheme.
"""
from __future__ import annotations

import time
from dataclasses import dataclass, field

from maepetsc.model import config as cfgmod
from maepetsc.model.options import Air, FarField
from maepetsc.solve import quantities
from maepetsc.fem.transfer import interpolate_raw, set_state_from_raw
from maepetsc.solve import newton
from maepetsc.solve.continuation import ContinuationError
from maepetsc.fem.meshing import build_mesh
from maepetsc.solve.problem import Cantilever


def two_level(cfg, mesh=None) -> bool:
    """Whether ``cfg`` is solved by the two-level scheme: the load path with P1 displacement
    on the ``path_h_beam`` mesh, then Newton on the real mesh (extension air, 2D; the real mesh
    finer, or the same size with P2 displacement). The real mesh is generated, or a user's
    ``mesh`` of the generator's box (:func:`maepetsc.fem.usermesh.generated_equivalent`, read
    from ``mesh.source``; without ``mesh`` a user's mesh is single-level). 3D is single-level:
    the transfer (:mod:`maepetsc.fem.transfer`) interpolates between triangle meshes only."""
    if cfg.air != Air.EXTENSION or cfg.dim != 2 or cfg.rigid or not cfg.path_h_beam > 0:
        return False
    h = cfg.h_beam
    if cfg.mesh:
        src = (getattr(mesh, "source", None) or {}) if cfg.far_field == FarField.BOX else {}
        h = src.get("h_beam_mm")
        if h is None or cfg.region or cfg.magnet:
            return False
    return cfg.path_h_beam > h or (cfg.u_degree == 2 and cfg.path_h_beam >= h)


def branches_of(targets) -> dict:
    """``{"zero": [0.0], "pos": [...], "neg": [...]}`` of a list of fields (A/m), each in the
    order of increasing |H0|; absent branches left out."""
    out = {}
    if 0.0 in targets:
        out["zero"] = [0.0]
    pos = sorted({h for h in targets if h > 0})
    neg = sorted({h for h in targets if h < 0}, reverse=True)
    if pos:
        out["pos"] = pos
    if neg:
        out["neg"] = neg
    return out


@dataclass
class Point:
    """A kept field, converged on the case's mesh (``X`` is valid during the callback only)."""
    H0: float                 # A/m
    X: object                 # PETSc Vec
    steps: int                # load steps from the unloaded state (the coarse path's included)
    iterations: int           # Newton iterations from the unloaded state (the coarse path's included)
    segment: tuple            # (steps, iterations) on the case's mesh since the previous kept field
    wall_s: float             # since the previous kept field of the branch
    coarse: dict | None = None    # the guess's record at this field (two-level: coarse tip, counts)
    from_guess: bool = False      # reached by Newton from a guess (not by continuation)


@dataclass
class Failure:
    """A branch that stopped: ``last_H0`` is the last converged field (None: gravity failed);
    the case's state is the last converged one when ``on_failure`` is called."""
    branch: str
    last_H0: float | None
    message: str
    error: ContinuationError


@dataclass
class PathResult:
    """Totals on the case's mesh (a Newton correction from a guess counts as one step)."""
    steps: int = 0
    iterations: int = 0
    failed: dict = field(default_factory=dict)    # branch -> Failure
    fallbacks: int = 0                            # fields reached by continuation instead of a guess


def _raise(failure: Failure):
    raise failure.error


def run_branches(case, branches: dict, on_point=None, on_failure=_raise, guesses=None, increments=True,
                 log=None, on_step=None) -> PathResult:
    """Solve ``case`` (a :class:`Cantilever`) along ``branches`` (see :func:`branches_of`).

    ``guesses[H0] = (mesh, raw, n_vertices)`` (or None: the direct scheme); ``info`` of a guess may
    be given as ``guesses.info[H0]`` (see :class:`Guesses`). ``on_point(branch, Point)`` is called
    for every kept field, ``on_failure(Failure)`` for a branch that stops (default: raise).
    ``increments``: start a correction from the previous kept field plus the guesses' increment.
    ``on_step(H0, X, iterations)``: after every accepted continuation step in H0.
    """
    log = log or (lambda s: None)
    res = PathResult()
    if guesses is None:
        _direct(case, branches, on_point, on_failure, res, on_step)
    else:
        _from_guesses(case, branches, on_point, on_failure, guesses, increments, res, log, on_step)
    return res


def _direct(case, branches, on_point, on_failure, res, on_step=None):
    t0 = time.perf_counter()
    try:
        gs, gi, _ = case.solve_gravity()
    except ContinuationError as e:
        for kind in branches:
            on_failure(Failure(kind, None, f"gravity load: {e}", e))
        return
    res.steps, res.iterations = gs, gi
    t_grav = time.perf_counter() - t0
    g = case.gravity_factor
    Xg = case.X.copy() if len(branches) > 1 else None
    # dX/dH0 at the gravity state, for every branch: a branch's path does not depend on the
    # branches solved before it (the factor in hand would be the previous branch's)
    Vg = case.X.duplicate()
    if not case.H0_tangent(Vg):
        Vg.destroy()
        Vg = None
    try:
        for i, (kind, targets) in enumerate(branches.items()):
            if kind == "zero":
                if Xg is not None:
                    Xg.copy(case.X)
                case.set_load(g, 0.0)
                if on_point:
                    on_point(kind, Point(0.0, case.X, gs, gi, (gs, gi), t_grav))
                continue
            if Xg is not None and i > 0:
                Xg.copy(case.X)
                case.set_load(g, 0.0)
            last = {"steps": 0, "its": 0, "t": time.perf_counter()}

            def keep(pt, kind=kind, last=last):
                seg = (pt.steps - last["steps"], pt.iterations - last["its"])
                p = Point(pt.t, pt.X, gs + pt.steps, gi + pt.iterations, seg, time.perf_counter() - last["t"])
                last.update(steps=pt.steps, its=pt.iterations)
                if on_point:
                    on_point(kind, p)
                pt.X.destroy()
                last["t"] = time.perf_counter()
            try:
                pts, (s, its, _) = case.follow_H0(targets, on_point=keep, tangent=Vg, on_step=on_step)
                res.steps += s
                res.iterations += its
            except ContinuationError as e:
                res.failed[kind] = f = Failure(kind, float(e.last_t), str(e), e)
                on_failure(f)
    finally:
        for v in (Xg, Vg):
            if v is not None:
                v.destroy()


def _from_guesses(case, branches, on_point, on_failure, guesses, increments, res, log, on_step=None):
    info = getattr(guesses, "info", None) or {}
    g = 1.0                            # the end of stage 1 (gravity, if on, and the magnets)
    X_zero = None                      # the case's gravity state, once computed
    onto = {}                          # H0 -> its guess interpolated onto the case's mesh (correct_at)
    try:
        for kind, targets in branches.items():
            at = None                  # field at which case.X is converged on this branch
            if X_zero is not None and kind != "zero":
                X_zero.copy(case.X)
                case.set_load(g, 0.0)
                at = 0.0
            for H0 in targets:
                t1 = time.perf_counter()
                ok, its, reason = False, 0, "no guess"
                if H0 in guesses:
                    prev = at if (increments and at is not None and at in guesses) else None
                    ok, its, reason = correct_at(case, guesses, H0, prev, onto)
                    # kept: this field's (the next one's prev) and the gravity state's (every branch's first)
                    for h in [h for h in onto if h not in (H0, 0.0)]:
                        onto.pop(h).destroy()
                steps = 1
                if not ok:
                    if H0 in guesses:
                        res.fallbacks += 1
                        log(f"H0 = {H0 / 1e3:+.1f} kA/m: Newton from the guess failed ({reason}); "
                            "continuation on this mesh")
                    try:
                        s_ = i_ = 0
                        if at is None:
                            case.X.set(0.0)
                            case.set_load(0.0, 0.0)
                            s_, i_, _ = case.solve_gravity()
                        if H0 != case.H0:
                            _, (s2, i2, _) = case.follow_H0([H0], on_step=on_step)
                            s_, i_ = s_ + s2, i_ + i2
                        steps, its = s_, its + i_
                    except ContinuationError as e:
                        res.steps += steps
                        res.iterations += its
                        res.failed[kind] = f = Failure(kind, float(e.last_t), str(e), e)
                        on_failure(f)
                        break
                res.steps += steps
                res.iterations += its
                ci = info.get(H0)
                if on_point:
                    base_s, base_i = (ci["load_steps"], ci["newton_iterations"]) if ci else (0, 0)
                    on_point(kind, Point(H0, case.X, base_s + steps, base_i + its, (steps, its),
                                         time.perf_counter() - t1, coarse=ci, from_guess=ok))
                at = H0
                case.set_load(g, H0)
            if kind == "zero" and at == 0.0 and X_zero is None:
                X_zero = case.X.copy()
    finally:
        for v in [X_zero, *onto.values()]:
            if v is not None:
                v.destroy()


class Guesses(dict):
    """States ``{H0: (mesh, raw, n_vertices)}`` to start Newton from, with ``info[H0]`` (coarse tip
    in mm, ``load_steps``, ``newton_iterations`` from the unloaded state, ``h_beam_mm``)."""

    def __init__(self, states=(), info=None):
        super().__init__(states)
        self.info = info or {}


# PETSc options prefix of the coarse path's solver: ``-coarse_snes_monitor``, ``-coarse_snes_rtol``,
# ``-coarse_mat_mumps_icntl_7`` tune it alone (unprefixed options tune the case's own solver)
COARSE_PREFIX = "coarse_"
# The coarse path's own solver defaults: its states are only the real mesh's initial guesses, whose
# Newton converges to the case's tolerance from them. ||F|| < 1e-8 leaves the coarse state a
# correction below about 1e-3 (dimensionless) away from its own solution, far less than the
# difference between the two meshes' solutions; it saves the last iteration of a third of the
# coarse load steps (docs/numerics.md, two-level solve). -coarse_snes_atol overrides it.
COARSE_DEFAULTS = {"snes_atol": 1e-8}


def coarse_path_states(cfg, PETSc, targets, log=None, comm=None, mesh=None, material=None) -> Guesses:
    """The direct load path for ``targets`` (A/m) on the coarse mesh h_beam = ``cfg.path_h_beam``,
    P1 displacement, solver options prefix ``COARSE_PREFIX``: the guesses of the two-level scheme.
    For a user's ``mesh`` (see :func:`two_level`) the coarse mesh is generated in its box;
    ``material`` (SI dict, :func:`maepetsc.model.config.material`): the fine case's, if it is not
    the config's (a fit's current parameters). Raises ContinuationError if it stops."""
    box = {"box": mesh.source["box_mm"], "far_field": "box", "radius": None, "h_far": None} if cfg.mesh else {}
    c = cfgmod.validate({**cfg, "h_beam": cfg.path_h_beam, "u_degree": 1, "json": None, "output": None,
                         "write_mesh": None, "mesh": None, "mesh_unit": None, **box})
    case = Cantilever(c, PETSc, log=log, comm=comm, options_prefix=COARSE_PREFIX, solver_defaults=COARSE_DEFAULTS)
    if material is not None:
        case.set_material(material)
    out = Guesses()
    tip = quantities.tip_vertex(case.mesh, case.beam)

    def record(kind, p):
        raw = quantities.gather_raw(case, p.X)
        out[p.H0] = (case.mesh, raw, case.spaces.n_vertices)
        u = quantities.displacement_m(case, raw)
        out.info[p.H0] = {"tip_ux_mm": float(u[tip, 0] * 1e3), "tip_uz_mm": float(u[tip, 1] * 1e3),
                          "load_steps": p.steps, "newton_iterations": p.iterations, "h_beam_mm": c["h_beam"],
                          "u_degree": 1}
    try:
        run_branches(case, branches_of(targets), on_point=record)
    finally:
        case.destroy()
    return out


def correct_at(case, guesses, H0, prev=None, onto=None) -> tuple[bool, int, str]:
    """Newton on ``case`` at (full gravity, H0) from ``guesses[H0]`` interpolated onto its mesh.

    With ``prev`` (a field of ``guesses`` at which ``case.X`` is converged) the initial guess is
    ``case.X`` plus the interpolated increment, X + I(guesses[H0]) - I(guesses[prev]): the coarse
    mesh's discretisation error largely cancels in the increment (docs/numerics.md, two-level
    solve). ``onto``: a dict of the guesses' interpolations by field (Vecs owned by the caller),
    taken from and added to, so that the next fields' increments reuse them. On success ``case.X``
    holds the solution; on failure it is unchanged.
    """
    t0 = time.perf_counter()
    cache = {} if onto is None else onto

    def interpolated(h):
        if h not in cache:
            cache[h] = _interpolated(case, guesses[h])
        return cache[h]
    Y = interpolated(H0).copy()
    if prev is not None:
        Y.axpy(-1.0, interpolated(prev))
        Y.axpy(1.0, case.X)
    if onto is None:
        for v in cache.values():
            v.destroy()
    case.timings["transfer_s"] = case.timings.get("transfer_s", 0.0) + time.perf_counter() - t0
    g_old, h_old = case.gravity_factor, case.H0
    case.set_load(1.0, H0)               # set_load ignores the factor's gravity part without gravity
    case.solver.reuse_factorizations(newton.REFACTOR_ITS_FROM_GUESS)
    ok, its, reason = case.solver.solve(Y)
    if ok:
        Y.copy(case.X)
    else:
        case.set_load(g_old, h_old)
    Y.destroy()
    return ok, its, reason


def _interpolated(case, state):
    """A new Vec of ``case`` holding ``state`` (mesh, raw, n_vertices) interpolated onto its mesh."""
    src_mesh, src_raw, src_nv = state
    Y = case.X.duplicate()
    set_state_from_raw(case, interpolate_raw(src_mesh, src_raw, src_nv, case.mesh, case.spaces), vec=Y)
    return Y


# Two-level solve on more than one rank with a large real mesh: rank 0 builds the real mesh
# (gmsh, one process) while the last rank follows the coarse load path alone, instead of one
# after the other. Worth it when the real mesh takes longer to build than the coarse path gains
# from the second rank: from h_beam 0.07 mm down (docs/performance.md, bench scaling).
OVERLAP_H_BEAM_MM = 0.07


def overlaps_mesh_and_coarse_path(cfg, size: int) -> bool:
    """Whether :func:`mesh_and_coarse_path` applies to this two-level case on ``size`` ranks."""
    return size > 1 and not cfg.mesh and cfg.h_beam <= OVERLAP_H_BEAM_MM


def mesh_and_coarse_path(cfg, PETSc, stage_name="coarse load path"):
    """The real mesh (built on rank 0) and the coarse path's guesses (on the last rank), at once.

    Collective on ``PETSc.COMM_WORLD``. Returns a dict: ``mesh`` (every rank), ``mesh_s`` (the
    build on rank 0), ``states`` (:class:`Guesses`, or None if the coarse path stopped, then
    ``reason`` says why), ``coarse_s`` and ``stage_id`` (the PETSc log stage of the coarse path,
    registered on every rank). Raises ConfigError for an invalid mesh.
    """
    comm = PETSc.COMM_WORLD.tompi4py()
    last = comm.size - 1
    stage = PETSc.Log.Stage(stage_name)
    m = err = states = reason = None
    mesh_s = coarse_s = 0.0
    if comm.rank == 0:
        t = time.perf_counter()
        m, err = build_mesh(cfg.mesh_spec)
        mesh_s = time.perf_counter() - t
    if comm.rank == last:
        t = time.perf_counter()
        stage.push()
        try:
            states = coarse_path_states(cfg, PETSc, [cfg.H0], comm=PETSc.COMM_SELF)
        except ContinuationError as e:
            reason = f"the coarse load path stopped ({e})"
        finally:
            stage.pop()
        coarse_s = time.perf_counter() - t
    err = comm.bcast(err, root=0)
    if err:
        raise cfgmod.ConfigError(err)
    m, mesh_s = comm.bcast((m, mesh_s), root=0)
    states, reason, coarse_s = comm.bcast((states, reason, coarse_s), root=last)
    return {"mesh": m, "mesh_s": mesh_s, "states": states, "reason": reason, "coarse_s": coarse_s,
            "stage_id": stage.id}
