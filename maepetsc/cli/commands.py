"""Subcommand implementations (each returns a process exit code)."""
from __future__ import annotations

import platform
import sys
import traceback

from maepetsc.version import __version__
from maepetsc.model import config as cfgmod
from maepetsc.post import output, solve_files
from maepetsc.solve import analyses, driver, faults, petsc, quantities
from maepetsc.solve.continuation import ContinuationError
from maepetsc.solve.modes import ModalError
from maepetsc.solve.ringdown import RingdownError
from maepetsc.study import convergence as conv, runner as studymod, spec as studyspec
from maepetsc.study.schedule import CaseError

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
        slepc, gmsh = petsc.slepc_version(), petsc.gmsh_version()
        print(f"SLEPc {slepc} at {petsc.find_slepc_dir()}" if slepc else f"SLEPc: not found ({petsc.SLEPC_MISSING})")
        print(f"gmsh {gmsh}" if gmsh else "gmsh: not found (pip install gmsh)")
        print(f"BLAS (PETSc, MUMPS): {petsc.blas_library()}")
        print(f"MPI: {MPI.Get_library_version().splitlines()[0]}; ranks: {comm.size}")
        print(f"numpy {numpy.__version__}, numba {numba.__version__}")
    return 0


def solve_config(args):
    return config_with(args)[0]


def config_with(args, keys=()) -> tuple:
    """The validated solve config and the values of a subcommand's own ``keys`` (config.Key),
    each from the TOML file ``args.config`` overridden by the command line."""
    cfg = cfgmod.load_toml(args.config) if getattr(args, "config", None) else {}
    cfg, extra = cfgmod.split_keys(cfg, keys)
    for k in cfgmod.SOLVE_KEYS + list(keys):
        v = getattr(args, k.name, None)
        if v is not None:
            (extra if k in keys else cfg)[k.name] = v
    return cfgmod.validate(cfg), extra


def _tip_line(res) -> str:
    tip = ("tip: ux = {:.4f} mm, uz = {:.4f} mm; ".format(res.tip_ux_mm, res.tip_uz_mm)
           if res.tip_uz_mm is not None else "no tip vertex (L, 0) in this mesh; ")
    return (f"{tip}min J2 = {res.min_J2:.4f}; {res.load_steps} steps, {res.newton_iterations} its, "
            f"{res.timings_s['total_s']:.2f} s")


def _step_line(case, H0, X, its) -> str:
    """``solve --steps``: one accepted continuation step (quantities.step_report)."""
    r = quantities.step_report(case, X)
    tip = "no tip vertex" if r["tip_mm"] is None else "tip u = ({:.3f}, {:.3f}) mm".format(*r["tip_mm"])
    air = ("no air" if r["min_J2_air"] is None else f"air {r['min_J2_air']:.3f} at ("
           + ", ".join(f"{x:.1f}" for x in r["air_worst_at_mm"]) + ") mm")
    return f"step H0 {H0 / 1e3:9.3f} kA/m: {tip}, min J2 solid {r['min_J2_solid']:.3f}, {air}, {its} its"


def _solved(cfg, PETSc, log, settings, on_case=None, steps=False):
    """``driver.solve`` with its failure path: the last converged state to ``DIR/last_converged/``.
    ``steps``: log every accepted continuation step (:func:`_step_line`)."""
    on_step = (lambda case, h, X, its: log(_step_line(case, h, X, its))) if steps else None
    try:
        return driver.solve(cfg, PETSc, log, on_case=on_case, on_step=on_step)
    except ContinuationError as e:
        case = getattr(e, "case", None)
        if case is not None:
            solve_files.write_last_converged(case, e, cfg, settings, log)
        raise


def solve(args) -> int:
    PETSc = petsc.init()
    cfg = solve_config(args)
    log = _rank0_print(PETSc.COMM_WORLD, to_stderr=cfg.json == "-")
    settings = solve_files.settings_of(cfg)
    solve_files.check_targets(cfg, PETSc.COMM_WORLD.tompi4py(), settings)
    faults.at_setup()
    sol = _solved(cfg, PETSc, log, settings, steps=getattr(args, "steps", False))
    log(_tip_line(sol.result))
    solve_files.write(sol, cfg, settings, log)
    sol.case.destroy()
    return EXIT_OK


def _equilibrium_and_modes(args, keys, n_modes=None):
    """``modes`` and ``ringdown``: the config and its checks, the equilibrium (the one load path
    of ``solve``) and its modes. Returns ``(log, cfg, extra, settings, solution, modal)``."""
    PETSc = petsc.init()
    log = _rank0_print(PETSc.COMM_WORLD)
    cfg, extra = config_with(args, keys)
    analyses.prepare_modes(cfg, extra)
    n_modes = extra["n_modes"] if n_modes is None else n_modes
    settings = solve_files.settings_of(cfg, extra)
    solve_files.check_targets(cfg, PETSc.COMM_WORLD.tompi4py(), settings)
    sol = driver.solve(cfg, PETSc, log, on_case=analyses.check_mode_count(n_modes))
    mr = analyses.modes(sol, n_modes, extra["eta"], log=log)
    return log, cfg, extra, settings, sol, mr


def modes(args) -> int:
    """``modes [CONFIG.toml] [solve options] [--n-modes N] [--eta ETA]``: the equilibrium, then
    its natural frequencies, mode shapes and Q (solve.modes)."""
    log, cfg, extra, settings, sol, mr = _equilibrium_and_modes(args, cfgmod.MODE_KEYS)
    solve_files.write(sol, cfg, settings, log, modal=mr)
    sol.case.destroy()
    return EXIT_OK


def ringdown(args) -> int:
    """``ringdown [CONFIG.toml] [solve options] [--eta ETA] [--periods N] [--steps-per-period N]
    [--tip-mm D]``: the equilibrium, its first mode, then the free oscillation after a released
    tip displacement (solve.ringdown) and its frequency and Q against the mode's."""
    log, cfg, extra, settings, sol, mr = _equilibrium_and_modes(args, cfgmod.RINGDOWN_KEYS, n_modes=1)
    rd = analyses.ringdown(sol, mr, extra["eta"], extra["periods"], extra["steps_per_period"], extra["tip_mm"],
                           log=log, frames=bool(cfg.output))
    solve_files.write(sol, cfg, settings, log, modal=mr, ringdown=rd)
    sol.case.destroy()
    return EXIT_OK


def study(args) -> int:
    """``study [FILE] [-o DIR] [--force]``; also the no-argument default (runs/paper.toml)."""
    PETSc = petsc.init()
    log = _rank0_print(PETSc.COMM_WORLD)
    path = getattr(args, "config", None) or str(studyspec.default_study_file())
    spec = studyspec.load(path)
    def opt(name, default):          # `study -o X` or, without a subcommand, `-o X`
        return getattr(args, name, None) or getattr(args, "top_" + name, None) or default

    _check_output_dirs(PETSc, opt("output", None) or spec.output)
    studymod.run(spec, PETSc, output=opt("output", None), force=opt("force", False),
                 log=log, verbose=opt("verbose", False), case_log=lambda s: print(s, flush=True))
    return EXIT_OK


def fit(args) -> int:
    """``fit FILE [options]``: material parameters from measured shapes (maepetsc.fit.fitting)."""
    from maepetsc.fit import command as fitcommand

    PETSc = petsc.init()
    fitcommand.main(args, PETSc, _rank0_print(PETSc.COMM_WORLD))
    return EXIT_OK


def synthetic(args) -> int:
    """``synthetic FILE.toml [-o DIR]``: synthetic measurements (maepetsc.fit.synthetic)."""
    from maepetsc.fit import command as fitcommand

    PETSc = petsc.init()
    fitcommand.synthetic_main(args, PETSc, _rank0_print(PETSc.COMM_WORLD))
    return EXIT_OK


def convergence(args) -> int:
    PETSc = petsc.init()
    spec = conv.load(args.config)
    _check_output_dirs(PETSc, args.output or spec["output"])
    conv.run(spec, PETSc, output_dir=args.output, log=_rank0_print(PETSc.COMM_WORLD))
    return EXIT_OK


def compare3d(args) -> int:
    """``compare3d STUDY [--results DIR] [-o DIR] [--sharp ...] [--rigid-h ...]`` (maepetsc.study.compare3d)."""
    from maepetsc.study import compare3d as cmp3d

    PETSc = petsc.init()
    st = studyspec.load(args.config)
    results = args.results or st.output
    _check_output_dirs(PETSc, args.output or f"{results}/compare")
    cmp3d.run(args.config, PETSc, results=results, output=args.output, sharp=args.sharp, rigid_h=args.rigid_h,
              reuse_causes=args.reuse_causes, log=_rank0_print(PETSc.COMM_WORLD))
    return EXIT_OK


def clamp3d(args) -> int:
    """``clamp3d FILE [-o DIR]`` (maepetsc.study.clamp3d)."""
    from maepetsc.study import clamp3d as clamp

    PETSc = petsc.init()
    spec = clamp.load(args.config)
    _check_output_dirs(PETSc, args.output or spec["output"])
    clamp.run(spec, PETSc, output=args.output, log=_rank0_print(PETSc.COMM_WORLD))
    return EXIT_OK


def bench(args) -> int:
    """``bench TARGET [FILE] [-o DIR] [--n-elements N]``: a benchmark (maepetsc.bench.targets)."""
    from maepetsc.bench import targets

    text = targets.run(args.what, config=getattr(args, "config", None), output=getattr(args, "output", None),
                       n_elements=args.n_elements, check_output=lambda d: _check_output_dirs(petsc.init(), d))
    if text:
        print(text)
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
                "compare3d": compare3d, "clamp3d": clamp3d,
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
