"""Subcommand implementations (each returns a process exit code)."""
from __future__ import annotations

import contextlib
import json
import os
import platform
import sys
import time
import traceback
from dataclasses import dataclass

from maepetsc import __version__
from maepetsc.model import config as cfgmod
from maepetsc.post import modeplots, output, perf, quantities
from maepetsc.solve import loadpath, modes as modesmod, petsc, ringdown as rdmod
from maepetsc.solve.continuation import ContinuationError
from maepetsc.solve.modes import ModalError
from maepetsc.solve.problem import Cantilever
from maepetsc.solve.ringdown import RingdownError
from maepetsc.study import convergence as conv, runner as studymod
from maepetsc.study.runner import CaseError

# The fit and the benchmarks are imported by their subcommands (below): the other commands start
# without them.

EXIT_OK, EXIT_USAGE, EXIT_FAILED, EXIT_INTERRUPTED = 0, 2, 3, 130


def _rank0_print(comm, to_stderr: bool = False):
    """Print on rank 0 (to stderr when stdout carries the JSON result: ``--json -``)."""
    def p(msg):
        if comm.rank == 0:
            print(msg, file=sys.stderr if to_stderr else sys.stdout, flush=True)
    return p


def warn_unused_petsc_options(names) -> None:
    """One warning line naming the command line's PETSc options that nothing read (collective)."""
    if not names:
        return
    from mpi4py import MPI


    unused = petsc.unused_options(names)
    if unused and MPI.COMM_WORLD.rank == 0:
        print(f"maepetsc: warning: PETSc option{'s' if len(unused) > 1 else ''} "
              f"{', '.join('-' + n for n in unused)} {'were' if len(unused) > 1 else 'was'} not used "
              "(misspelt? not for this command?)", file=sys.stderr, flush=True)


def info(args) -> int:
    from mpi4py import MPI


    PETSc = petsc.init()
    comm = PETSc.COMM_WORLD
    if comm.rank == 0:
        import numba
        import numpy

        print(f"maepetsc {__version__} (Python {platform.python_version()})")
        print(f"PETSc {petsc.version_string()} at {petsc.find_petsc_dir()}; MUMPS: {petsc.has_mumps()}")
        print(f"BLAS (PETSc, MUMPS): {petsc.blas_library()}")
        print(f"MPI: {MPI.Get_library_version().splitlines()[0]}; ranks: {comm.size}")
        print(f"numpy {numpy.__version__}, numba {numba.__version__}")
    return 0


def solve_config(args) -> dict:
    return config_with(args)[0]


def config_with(args, keys=()) -> tuple[dict, dict]:
    """The validated solve config and the values of a subcommand's own ``keys`` (config.Key),
    each from the TOML file ``args.config`` overridden by the command line."""
    cfg = cfgmod.load_toml(args.config) if getattr(args, "config", None) else {}
    cfg, extra = cfgmod.split_keys(cfg, keys)
    for k in cfgmod.SOLVE_KEYS + list(keys):
        v = getattr(args, k.name, None)
        if v is not None:
            (extra if k in keys else cfg)[k.name] = v
    return cfgmod.validate(cfg), extra


@dataclass
class SolveResult:
    """One solved case: ``data`` holds the JSON keys of ``solve --json`` (SI/mm), ``case`` the
    :class:`~maepetsc.solve.problem.Cantilever` at the final state, ``raw`` its gathered dofs."""
    data: dict
    case: object
    raw: object


def run_solve(cfg, PETSc, log, on_case=None, allow_3d=False) -> SolveResult:
    """Solve one case of ``cfg`` (a validated config): the result at the final H0. ``on_case``
    (if given) sees the new Cantilever before anything is solved (e.g. to check settings
    that need the mesh); ``allow_3d``: ``dim = 3`` is solved (else refused, exit 2)."""
    perf.begin(PETSc)             # PETSc event log: factorization / triangular-solve times in timings_s
    t0 = time.perf_counter()
    pre = None
    if loadpath.two_level(cfg) and loadpath.overlaps_mesh_and_coarse_path(cfg, PETSc.COMM_WORLD.size):
        pre = loadpath.mesh_and_coarse_path(cfg, PETSc)   # rank 0 meshes while the last rank follows the path
    case = Cantilever(cfg, PETSc, log=log, mesh=pre["mesh"] if pre else None, allow_3d=allow_3d)
    if pre:
        case.timings["mesh_s"] = pre["mesh_s"]
    if on_case is not None:
        on_case(case)
    try:
        return _run_solve_case(case, cfg, PETSc, log, t0, pre)
    except ContinuationError as e:
        e.case = case
        raise


def _mesh_record(mesh, cfg) -> dict:
    """What the mesh was: the file read (hash, unit) or the generation settings; its size."""
    src = getattr(mesh, "source", None) or {"file": None, "h_beam_mm": cfg["h_beam"], "h_far_mm": cfg["h_far"],
                                            "box_mm": cfg["box"]}
    return dict(src, vertices=mesh.n_vertices, cells=mesh.n_cells)


def _run_solve_case(case, cfg, PETSc, log, t0, pre=None) -> dict:
    log(f"mesh: {case.mesh.n_vertices} vertices, {case.mesh.n_cells} cells; {case.dofs} dofs on "
        f"{case.comm.size} rank(s); air = {cfg['air']}{' (rigid)' if cfg['rigid'] else ''}")
    steps = iters = 0
    two_level = loadpath.two_level(cfg, case.mesh)
    branches = loadpath.branches_of([cfg["H0"]])
    if cfg["rigid"]:
        case.set_load(1.0, cfg["H0"])       # u = 0: the factor only switches the magnets on
        ok, its, reason = case.solver.solve(case.X)
        if not ok:
            raise RuntimeError(f"rigid potential solve failed: {reason}")
        steps, iters = 1, its
    elif two_level:
        t1 = time.perf_counter()
        if pre is not None:                # done already, on the last rank, while rank 0 meshed
            states, reason, coarse_s, coarse_stage_id = pre["states"], pre["reason"], pre["coarse_s"], pre["stage_id"]
        else:
            try:
                with perf.stage(PETSc, "coarse load path") as coarse_stage:   # the real mesh's events stay
                    states = loadpath.coarse_path_states(cfg, PETSc, [cfg["H0"]], mesh=case.mesh)   # in the main stage
            except ContinuationError as e:
                states = None
                reason = f"the coarse load path stopped ({e})"
            coarse_s = time.perf_counter() - t1
            coarse_stage_id = coarse_stage.id
        if states is None:
            log(f"load path (P1) on h_beam = {cfg['path_h_beam']} mm: {reason}; "
                "following the load path on the real mesh instead")
            states = {}
        res = loadpath.run_branches(case, branches, guesses=states, log=log)
        steps, iters = res.steps, res.iterations
        if states:
            log(f"load path (P1) on h_beam = {cfg['path_h_beam']} mm: {coarse_s:.2f} s"
                f"{' (on the last rank while rank 0 built the mesh)' if pre else ''}; "
                f"Newton on the real mesh from it: {iters} its"
                f"{' (after a continuation on the real mesh)' if res.fallbacks else ''}")
        two_level = bool(states) and not res.fallbacks
    else:
        res = loadpath.run_branches(case, branches)
        steps, iters = res.steps, res.iterations
        log(f"gravity and H0 = {cfg['H0']:g} A/m: {steps} step(s), {iters} Newton its")
    t_post = time.perf_counter()
    summary = quantities.state_summary(case, case.X)
    out = summary.as_dict()
    if cfg["rigid"]:
        out.update(quantities.body_means(case, summary.raw))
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
    for phase in ("symbolic_factorization", "numeric_factorization", "triangular_solve"):
        tm[phase + "_s"] = ev[phase]["time_s"]
    if two_level:
        tm["coarse_path_s"] = coarse_s
        cev = perf.events(PETSc, case.mpi, coarse_stage_id)
        tm["coarse_mumps_s"] = sum(cev[p]["time_s"] for p in ("symbolic_factorization", "numeric_factorization",
                                                               "triangular_solve"))
        coarse_counts = {p: cev[p]["count"] for p in ("symbolic_factorization", "numeric_factorization")}
    tm["total_s"] = time.perf_counter() - t0
    tm["cpu_s_per_rank"] = case.mpi.allgather(round(time.process_time(), 2))   # below total_s on a shared machine
    out.update({
        "H0_A_per_m": cfg["H0"], "dofs": case.dofs, "ranks": case.comm.size, "load_steps": steps,
        "newton_iterations": iters, "air": cfg["air"],
        "params": {k: case.material[k] for k in ("sample", "params", "G", "kappa", "chi0", "Mr", "rho")}
        | {"A": cfg["A"] if cfg["air"] == "paper" else None, "gravity_m_per_s2": 9.81 if cfg["gravity"] else 0.0,
           "H0_A_per_m": cfg["H0"], "h_beam_mm": cfg["h_beam"], "box_mm": cfg["box"],
           "path_h_beam_mm": cfg["path_h_beam"] if two_level else None, "length_mm": cfg["length"],
           "thickness_mm": cfg["thickness"], "H0_angle_deg": cfg["H0_angle"], "Mr_angle_deg": cfg["Mr_angle"],
           "linear_solver": case.solver.linear_solver}
        | ({"ms_law": cfg["ms_law"], "Ms_A_per_m": case.material["Ms"]} if cfg["ms_law"] != "linear" else {})
        | ({"far_field": "kelvin", "radius_mm": round(float(case.mesh.radius) * 1e3, 6)}
           if cfg["far_field"] == "kelvin" else {})
        | ({"dim": 3, "width_mm": cfg["width"], "corner_radius_mm": cfg["corner_radius"], "symmetry": case.mesh.symmetry}
           if cfg["dim"] == 3 else {}),
        "region_materials": case.materials[1:] or None,
        "mesh": _mesh_record(case.mesh, cfg),
        "versions": output.versions(),
        "timings_s": tm,
        "coarse_path_overlapped_with_mesh": bool(two_level and pre is not None),
        "counts": {"residual_evaluations": case.solver.n_residual, "jacobian_evaluations": case.solver.n_jacobian,
                   "fused_residual_jacobian": case.solver.fused,
                   "jacobians_from_the_residual_loop": getattr(case.solver, "n_fused_reused", 0),
                   "tangent_solves": case.solver.n_tangent, "krylov_iterations": case.solver.n_krylov,
                   "tangent_krylov_iterations": case.solver.n_tangent_krylov,
                   "krylov_per_newton_step": case.solver.krylov_per_newton or None,
                   **{phase: ev[phase]["count"] for phase in ("symbolic_factorization", "numeric_factorization",
                                                              "triangular_solve")},
                   **({"coarse_path": coarse_counts} if two_level else {})},
        "mumps": perf.mumps_info(case.solver.snes),
        "peak_rss_MB_per_rank": perf.peak_rss_MB(case.mpi),
        "threads_per_rank": case.mpi.allgather(perf.thread_count()),
        "residual_history": case.solver.history,
    })
    return SolveResult(out, case, summary.raw)


def solve(args) -> int:
    PETSc = petsc.init()
    cfg = solve_config(args)
    log = _rank0_print(PETSc.COMM_WORLD, to_stderr=cfg.get("json") == "-")
    _check_solve_targets(cfg, PETSc)
    _inject_fault("setup")
    try:
        result = run_solve(cfg, PETSc, log, allow_3d=True)
    except ContinuationError as e:
        case = getattr(e, "case", None)
        if case is not None and cfg.get("output"):
            # nothing computed is lost: the last converged state goes to DIR/last_converged/

            s = quantities.state_summary(case, case.X)
            res, raw = s.as_dict(), s.raw
            res.update(failed=str(e), last_converged_load=e.last_t, load=e.load_name, params=case.material)
            _write_solve_outputs(PETSc, case, res, raw,
                                 cfg.replace(json=None, output=os.path.join(cfg["output"], "last_converged")), log)
        raise
    case, raw, res = result.case, result.raw, result.data
    tip = ("tip: ux = {:.4f} mm, uz = {:.4f} mm; ".format(res["tip_ux_mm"], res["tip_uz_mm"])
           if res["tip_uz_mm"] is not None else "no tip vertex (L, 0) in this mesh; ")
    log(f"{tip}min J2 = {res['min_J2']:.4f}; {res['load_steps']} steps, {res['newton_iterations']} its, "
        f"{res['timings_s']['total_s']:.2f} s")
    _write_solve_outputs(PETSc, case, res, raw, cfg, log)
    case.destroy()
    return EXIT_OK


_NOT_SETTINGS = ("output", "json", "write_mesh", "force")


def _settings(cfg) -> dict:
    return {k: v for k, v in cfg.items() if k not in _NOT_SETTINGS}


def _check_solve_targets(cfg, PETSc) -> None:
    """Refuse (before any work, exit 2) output targets that cannot be written, and ``-o DIR``
    holding results of other settings or of another command (unless ``force``)."""
    d = cfg.get("output")
    checks = [lambda: output.check_targets(files=[cfg.get("json"), cfg.get("write_mesh")], dirs=[d])]
    if d and not cfg["force"]:
        checks += [lambda sub=sub: output.other_results(sub, "solve", _settings(cfg))
                   for sub in (d, os.path.join(d, "last_converged"))]
    output.check_on_root(PETSc.COMM_WORLD.tompi4py(), *checks)


def _write_solve_outputs(PETSc, case, res, raw, cfg, log, extra=None):
    """JSON result and the -o directory (fields.vtu, top_surface.csv, result.json); rank 0 writes.
    ``extra(d)`` writes more files into the directory d before the JSON files and returns their names."""
    if PETSc.COMM_WORLD.rank != 0:
        return
    res = dict(res, settings=_settings(cfg))
    t0 = time.perf_counter()
    if cfg.get("output"):
        # fields first, the JSON files last: they carry the output time (timings_s.output_s)
        d = cfg["output"]
        point, cell = quantities.fields(case, raw)
        output.write_fields_vtu(os.path.join(d, "fields.vtu"), case.mesh, point, cell)
        if res.get("top_surface_mm") is not None:
            output.write_top_surface_csv(os.path.join(d, "top_surface.csv"), res["top_surface_mm"])
        more = extra(d) if extra is not None else []
    if "timings_s" in res:
        res["timings_s"] = dict(res["timings_s"], output_s=time.perf_counter() - t0)
        if res.get("peak_rss_MB_per_rank"):
            rss = list(res["peak_rss_MB_per_rank"])
            rss[0] = max(rss[0], round(perf.rss_MB(), 1))        # rank 0 wrote the fields
            res["peak_rss_MB_per_rank"] = rss
    if cfg.get("json"):
        output.write_json(cfg["json"], res)
    if cfg.get("output"):
        output.write_json(os.path.join(d, "result.json"), res)
        written = [os.path.join(d, f) for f in ("fields.vtu", "result.json")
                   + (("top_surface.csv",) if res.get("top_surface_mm") is not None else ())
                   + tuple(more)]
        if "failed" not in res:        # an earlier run's files beside these would mislead
            output.remove_stale(d, ("top_surface.csv", "last_converged/*"), written)
            with contextlib.suppress(OSError):
                os.rmdir(os.path.join(d, "last_converged"))
        vtu = "3D, mm" if cfg.get("dim", 2) == 3 else "model z is its y axis"
        log(f"wrote {', '.join(written)} (VTU: {vtu}; docs/outputs.md)")


def _equilibrium_and_modes(args, keys, n_modes=None):
    """``modes`` and ``ringdown``: the config and its checks, the equilibrium (the one load path
    of ``solve``) and its modes. Returns ``(PETSc, log, cfg, extra, res, case, raw, modal)``."""
    PETSc = petsc.init()
    log = _rank0_print(PETSc.COMM_WORLD)
    cfg, extra = config_with(args, keys)
    cfgmod.validate_modes(extra)
    n_modes = extra["n_modes"] if n_modes is None else n_modes
    if cfg["rigid"]:
        raise cfgmod.ConfigError("rigid = true: the body does not deform, it has no modes")
    try:
        petsc.init_slepc()
    except RuntimeError as e:
        raise cfgmod.ConfigError(str(e)) from None
    _check_solve_targets(dict(cfg, **extra), PETSc)

    def check(case):
        try:
            modesmod.check_n_modes(n_modes, modesmod.mass_rank(case.spaces, case.mesh))
        except ValueError as e:
            raise cfgmod.ConfigError(str(e)) from None

    result = run_solve(cfg, PETSc, log, on_case=check)
    case, raw, res = result.case, result.raw, result.data
    log(f"equilibrium at H0 = {cfg['H0']:g} A/m: tip uz = {res['tip_uz_mm']:.4f} mm, "
        f"{res['timings_s']['total_s']:.2f} s")
    mr = modesmod.modal_analysis(case, n_modes, extra["eta"], log=log)
    for k, m in enumerate(mr.modes):
        q = f", f_damped = {m.f_damped_Hz:.4f} Hz, Q = {m.Q:.4g}" if m.Q is not None else ""
        log(f"mode {k + 1}: {m.f_Hz:10.4f} Hz  {m.kind:<10s} residual {m.residual:.1e}"
            f"{' COMPLEX' if m.complex else ''}{q}")
    tm = res["timings_s"]
    log(f"modal analysis ({mr.problem_type}, {mr.info['numeric_factorizations']} numeric factorization(s)): "
        f"{mr.timings_s['modes_s']:.2f} s; equilibrium {tm['total_s']:.2f} s")
    res.update(mr.to_json())
    res["timings_s"] = dict(tm, equilibrium_s=tm["total_s"], modes_s=mr.timings_s["modes_s"], modes=mr.timings_s)
    return PETSc, log, cfg, extra, res, case, raw, mr


def modes(args) -> int:
    """``modes [CONFIG.toml] [solve options] [--n-modes N] [--eta ETA]``: the equilibrium, then
    its natural frequencies, mode shapes and Q (solve.modes)."""
    PETSc, log, cfg, extra, res, case, raw, mr = _equilibrium_and_modes(args, cfgmod.MODE_KEYS)

    def write_modes(d):
        modeplots.write_modes_vtu(os.path.join(d, "modes.vtu"), case, raw, mr.modes)
        modeplots.plot_modes(os.path.join(d, "modes.png"), case, raw, mr.modes)
        return ["modes.vtu", "modes.png"]

    _write_solve_outputs(PETSc, case, res, raw, dict(cfg, **extra), log, extra=write_modes)
    case.destroy()
    return EXIT_OK


def ringdown(args) -> int:
    """``ringdown [CONFIG.toml] [solve options] [--eta ETA] [--periods N] [--steps-per-period N]
    [--tip-mm D]``: the equilibrium, its first mode, then the free oscillation after a released
    tip displacement (solve.ringdown) and its frequency and Q against the mode's."""
    PETSc, log, cfg, extra, res, case, raw, mr = _equilibrium_and_modes(args, cfgmod.RINGDOWN_KEYS, n_modes=1)
    m1 = mr.modes[0]
    f_ref = m1.f_damped_Hz if m1.f_damped_Hz is not None else m1.f_Hz
    if not f_ref > 0:
        raise ModalError(f"the first mode does not oscillate (f = {f_ref:g} Hz): no ring-down")
    period = 1.0 / f_ref
    rd = rdmod.ringdown(case, extra["eta"], period / extra["steps_per_period"], extra["periods"] * period,
                        tip_mm=extra["tip_mm"], t_skip_s=period, log=log)
    res.update(rd.to_json())
    res["ringdown_vs_modal"] = {"f_modal_Hz": f_ref, "Q_modal": m1.Q, "f_rel_diff": rd.f_Hz / f_ref - 1.0,
                                "Q_rel_diff": (rd.Q / m1.Q - 1.0) if (rd.Q and m1.Q) else None}
    log(f"ring-down vs mode 1: f {100 * res['ringdown_vs_modal']['f_rel_diff']:+.3f} %"
        + (f", Q {100 * res['ringdown_vs_modal']['Q_rel_diff']:+.2f} %" if rd.Q and m1.Q else ""))
    res["timings_s"] = dict(res["timings_s"], ringdown_s=rd.timings_s["ringdown_s"])

    def write_signal(d):
        output.write_columns_csv(os.path.join(d, "ringdown.csv"), {"t_s": rd.t_s, "tip_duz_mm": rd.tip_duz_mm})
        modeplots.plot_ringdown(os.path.join(d, "ringdown.png"), rd, f_ref, m1.Q)
        return ["ringdown.csv", "ringdown.png"]

    _write_solve_outputs(PETSc, case, res, raw, dict(cfg, **extra), log, extra=write_signal)
    case.destroy()
    return EXIT_OK


def _inject_fault(where: str) -> None:
    """Test hook: ``MAEPETSC_INJECT_FAULT=WHERE:RANK`` raises on that rank only (no-op otherwise)."""
    spec = os.environ.get("MAEPETSC_INJECT_FAULT")
    if not spec:
        return
    w, _, r = spec.partition(":")
    from mpi4py import MPI

    if w == where and int(r or 0) == MPI.COMM_WORLD.rank:
        raise RuntimeError(f"injected fault at {where} on rank {MPI.COMM_WORLD.rank} (MAEPETSC_INJECT_FAULT)")


def study(args) -> int:
    """``study [FILE] [-o DIR] [--force]``; also the no-argument default (runs/paper.toml)."""
    PETSc = petsc.init()
    log = _rank0_print(PETSc.COMM_WORLD)
    path = getattr(args, "config", None) or str(studymod.default_study_file())
    spec = studymod.load(path)
    def opt(name, default):          # `study -o X` or, without a subcommand, `-o X`
        return getattr(args, name, None) or getattr(args, "top_" + name, None) or default

    _check_output_dirs(PETSc, opt("output", None) or spec.output)
    studymod.run(spec, PETSc, output=opt("output", None), force=opt("force", False),
                 log=log, verbose=opt("verbose", False), case_log=lambda s: print(s, flush=True))
    return EXIT_OK


def fit(args) -> int:
    """``fit FILE [options]``: material parameters from measured shapes (maepetsc.fit.fitting)."""
    from maepetsc.fit import fitting as fitmod

    PETSc = petsc.init()
    fitmod.main(args, PETSc, _rank0_print(PETSc.COMM_WORLD))
    return EXIT_OK


def synthetic(args) -> int:
    """``synthetic FILE.toml [-o DIR]``: synthetic measurements (maepetsc.fit.synthetic)."""
    from maepetsc.fit import fitting as fitmod

    PETSc = petsc.init()
    fitmod.synthetic_main(args, PETSc, _rank0_print(PETSc.COMM_WORLD))
    return EXIT_OK


def convergence(args) -> int:
    PETSc = petsc.init()
    spec = conv.load(args.config)
    _check_output_dirs(PETSc, args.output or spec["output"])
    conv.run(spec, PETSc, output_dir=args.output, log=_rank0_print(PETSc.COMM_WORLD))
    return EXIT_OK


def bench(args) -> int:
    from maepetsc.bench import benchmarks as benchmod, kernels_3d as bench3d, rows as benchrows, scaling3d
    from maepetsc.bench import study as benchstudy

    if args.what == "kernels":
        print(json.dumps(benchmod.bench_kernels(n_elements=args.n_elements or 200_000), indent=1))
    elif args.what == "kernels3d":
        res = {f"P{d}": bench3d.bench_kernels_3d(u_degree=d, n_elements=args.n_elements) for d in (1, 2)}
        print(json.dumps(res, indent=1))
    elif args.what == "solve":
        res = benchmod.bench_solve(log=lambda s: print(s, file=sys.stderr, flush=True))
        print(json.dumps(res, indent=1))
    elif args.what == "scaling3d":
        res = scaling3d.bench_scaling3d(log=lambda s: print(s, file=sys.stderr, flush=True))
        if getattr(args, "output", None):
            scaling3d.write(res, args.output)
        print(scaling3d.scaling3d_markdown(res))
    elif args.what == "step3d":
        print(json.dumps(scaling3d.bench_step3d(log=lambda s: print(s, file=sys.stderr, flush=True)), indent=1))
    elif args.what in ("scaling", "orderings", "rows", "study"):
        from mpi4py import MPI

        if MPI.COMM_WORLD.size > 1:
            raise cfgmod.ConfigError(f"bench {args.what} launches mpirun itself: run it on one process")
        path = getattr(args, "config", None) or benchmod.default_config_file()
        cfg = benchmod.load_scaling_config(path)

        _check_output_dirs(petsc.init(), getattr(args, "output", None) or cfg["output"])
        run = {"scaling": benchmod.bench_scaling, "orderings": benchmod.bench_orderings,
               "rows": benchrows.bench_rows, "study": benchstudy.bench_study}[args.what]
        res = run(cfg, output=getattr(args, "output", None), log=lambda s: print(s, flush=True))
        if args.what == "rows":
            print(benchrows.rows_markdown(res))
        elif args.what == "study":
            print(benchstudy.study_markdown(res))
    return EXIT_OK


def _check_output_dirs(PETSc, *dirs) -> None:
    """Exit 2 before any work if an output directory cannot be written (checked on rank 0)."""
    output.check_on_root(PETSc.COMM_WORLD.tompi4py(), lambda: output.check_targets(dirs=dirs))


def run(args) -> int:
    """Dispatch; errors become one line on stderr and an exit code (see README, exit codes).

    Configuration and continuation errors happen on every rank alike and are reported once by
    rank 0. Any other exception may be local to one rank: that rank reports it and aborts the
    whole MPI job, so no rank is left waiting in a collective.
    """
    cmd = args.command or "study"
    debug = getattr(args, "debug", False)
    from mpi4py import MPI


    comm = MPI.COMM_WORLD

    commands = {"info": info, "solve": solve, "study": study, "convergence": convergence, "bench": bench,
                "fit": fit, "synthetic": synthetic, "modes": modes, "ringdown": ringdown}
    # errors raised on every rank alike: (message prefix, exit code)
    collective = {cfgmod.ConfigError: ("", EXIT_USAGE), ContinuationError: ("continuation failed: ", EXIT_FAILED),
                  CaseError: ("", EXIT_FAILED), ModalError: ("modal analysis failed: ", EXIT_FAILED),
                  RingdownError: ("ring-down failed: ", EXIT_FAILED)}
    try:
        return commands[cmd](args)
    except tuple(collective) as e:
        prefix, code = next(v for k, v in collective.items() if isinstance(e, k))
        if comm.rank == 0:
            print(f"maepetsc: error: {prefix}{e}", file=sys.stderr, flush=True)
        if debug:
            traceback.print_exc()
        return code
    except KeyboardInterrupt:
        if comm.rank == 0:
            print("maepetsc: interrupted", file=sys.stderr, flush=True)
        return EXIT_INTERRUPTED
    except Exception as e:  # noqa: BLE001 - one line for users, traceback with --debug
        where = f" (rank {comm.rank} of {comm.size})" if comm.size > 1 else ""
        print(f"maepetsc: error{where}: {type(e).__name__}: {e}", file=sys.stderr, flush=True)
        if debug:
            traceback.print_exc()
        if comm.size > 1:
            comm.Abort(EXIT_FAILED)
        return EXIT_FAILED
