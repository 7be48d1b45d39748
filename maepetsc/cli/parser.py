"""Command line: ``python -m maepetsc [SUBCOMMAND] [options] [-petsc_option value ...]``.

Arguments that start with a single dash and are not maepetsc's own short options go to
PETSc's options database (``-snes_monitor``, ``-snes_linesearch_type bt``, ...).
Every ``solve`` option is also a key of the TOML configuration (see :mod:`maepetsc.model.config`).
"""
from __future__ import annotations

import argparse
import difflib
import os
import re
import signal
import sys

from maepetsc.version import __version__
from maepetsc.bench import targets as bench_targets
from maepetsc.fit import keys as fitkeys
from maepetsc.model import config as cfgmod
from maepetsc.model.quantity import looks_like_value
from maepetsc.solve import petsc

# maepetsc's own single-dash options; every other "-xyz" is a PETSc option.
_OWN_SHORT = {"-h", "-o", "-V"}


def split_petsc_args(argv: list[str]) -> tuple[list[str], list[str]]:
    """Split ``argv`` into (maepetsc arguments, PETSc options).

    A PETSc option is a token ``-name`` (one dash, not ours) optionally followed by one
    value token that does not itself look like an option (negative numbers are values).
    """
    ours, petsc = [], []
    i = 0
    while i < len(argv):
        a = argv[i]
        if a == "--":
            ours.extend(argv[i:])
            break
        if a.startswith("-") and not a.startswith("--") and len(a) > 1 and a.split("=")[0] not in _OWN_SHORT \
                and not looks_like_value(a):
            petsc.append(a)
            if i + 1 < len(argv) and (not argv[i + 1].startswith("-") or looks_like_value(argv[i + 1])):
                petsc.append(argv[i + 1])
                i += 1
        else:
            ours.append(a)
            if a in _OWN_SHORT and a != "-h" and i + 1 < len(argv):
                ours.append(argv[i + 1])
                i += 1
        i += 1
    return ours, petsc


def _attach_negative_values(ours: list[str]) -> list[str]:
    """``--H0 -40e3`` -> ``--H0=-40e3`` (also ``-40kA/m``): argparse takes '-40e3' (unlike '-40000')
    for an option."""
    plain = re.compile(r"^-\d+$|^-\d*\.\d+$")      # what argparse itself accepts as a negative value
    out = []
    for a in ours:
        if (out and looks_like_value(a) and a.startswith("-") and not plain.match(a)
                and out[-1].startswith("--") and "=" not in out[-1]):
            out[-1] = f"{out[-1]}={a}"
        else:
            out.append(a)
    return out


def _number_or_quantity(s: str):
    """A float, or the string itself when it carries a unit ('-40kA/m', '0.5mm'): config validation
    (maepetsc.model.quantity) converts it, or refuses it in one line."""
    try:
        return float(s)
    except ValueError:
        return s


def _bool(s: str) -> bool:
    if s.lower() in ("1", "true", "yes", "on"):
        return True
    if s.lower() in ("0", "false", "no", "off"):
        return False
    raise argparse.ArgumentTypeError(f"expected true/false, got {s!r}")


_UNIT_HELP = {"field": "; or with a unit: -40kA/m, -50mT (mu0 H)", "length": "; or with a unit: 0.5mm, 1e-3m",
              "stress": "; or with a unit: 1.7MPa, 310kPa", "density": "; or with a unit: 1.6g/cm3, 1600kg/m3",
              "angle": "; or with a unit: 45deg, 0.785rad"}


def add_config_options(p: argparse.ArgumentParser, keys) -> None:
    """One ``--key`` option per config key (default None = 'not given', so files can set it)."""
    for k in keys:
        if k.type is list:
            continue                 # TOML tables ([[remanence]], [[region]]): no option
        flag = "--" + k.name.replace("_", "-")
        kw = {"dest": k.name, "default": None,
              "help": f"{k.help}{_UNIT_HELP.get(k.unit, '')} [config key {k.name}; default "
                      f"{k.default if k.shown_default is None else k.shown_default}]"}
        typ = _number_or_quantity if k.unit else k.type
        if k.type is bool:
            p.add_argument(flag, nargs="?", const=True, type=_bool, metavar="BOOL", **kw)
        elif k.nargs:
            p.add_argument(flag, nargs=k.nargs, type=typ, metavar=k.name.upper(), **kw)
        elif k.allowed:          # checked by the config: one line naming the key and the allowed values
            p.add_argument(flag, type=str if k.enum else k.type, metavar="{" + ",".join(map(str, k.allowed)) + "}",
                           **kw)
        else:
            short = ["-o"] if k.name == "output" else []
            p.add_argument(*short, flag, type=typ, metavar=k.name.upper(), **kw)


def add_study_parser(sub) -> None:
    st = sub.add_parser("study", help="a study file: many cases along load paths, with resume, figures, report "
                        "(the default without a subcommand: runs/paper.toml)")
    st.add_argument("config", nargs="?", default=None, help="study TOML file [default: runs/paper.toml]")
    st.add_argument("-o", "--output", default=None, help="output directory [default: the file's output, out/paper]")
    st.add_argument("--force", action="store_true", help="recompute every case, even those up to date")
    st.add_argument("--verbose", action="store_true", help="print every continuation step")
    st.add_argument("--debug", action="store_true", help="show tracebacks on errors")


def add_fit_parsers(sub) -> None:
    """``fit FILE`` and ``synthetic FILE.toml`` (see :mod:`maepetsc.fit.fitting`, :mod:`maepetsc.fit.synthetic`)."""
    f = sub.add_parser("fit", help="estimate G, Mr, chi0 per sample from measured top surfaces (CSV), with the FE "
                       "model in the loop; laws across samples; a TOML file may generate synthetic data first")
    f.add_argument("file", help="measurement CSV (sample,H0_A_per_m,x_mm,z_top_mm) or a TOML file of fit keys "
                   "(runs/fit-synthetic.toml); command-line options override the file")
    f.add_argument("--debug", action="store_true", help="show tracebacks on errors")
    add_config_options(f, [k for k in fitkeys.FIT_KEYS if k.name != "measurements"] + fitkeys.SOLVE_KEYS)
    sy = sub.add_parser("synthetic", help="synthetic measurements of a TOML file's [synthetic] table: the model at "
                        "known parameters plus noise (measurements.csv, truth.json)")
    sy.add_argument("file", help="TOML file with a [synthetic] table and model keys (runs/fit-synthetic.toml)")
    sy.add_argument("-o", "--output", default=None, help="output directory [default: the file's output, out/fit]")
    sy.add_argument("--force", action="store_true", help="write into an output directory that holds results of "
                    "other settings")
    sy.add_argument("--debug", action="store_true", help="show tracebacks on errors")


def launcher_rank() -> int:
    """This process's rank as the MPI launcher set it (0 without one); known before MPI starts."""
    for v in ("OMPI_COMM_WORLD_RANK", "PMIX_RANK", "PMI_RANK"):
        if os.environ.get(v, "").isdigit():
            return int(os.environ[v])
    return 0


class Parser(argparse.ArgumentParser):
    """argparse with "did you mean" suggestions, its errors printed once under mpirun (rank 0)."""

    def add_argument(self, *a, **kw):
        action = super().add_argument(*a, **kw)
        self.__dict__.setdefault("option_names", [])       # the long options, for suggestions
        self.option_names += [o for o in action.option_strings if o.startswith("--")]
        return action

    def error(self, message):
        m = re.search(r"invalid choice: '([^']*)' \(choose from (.*)\)", message)
        if m:
            message += _suggestion(m.group(1), re.findall(r"'([^']*)'", m.group(2)))
        if launcher_rank() == 0:
            self.print_usage(sys.stderr)
            sys.stderr.write(f"{self.prog}: error: {message}\n")
        sys.exit(2)

    def unrecognized(self, extra: list[str], others: dict | None = None):
        """Exit with this (sub)command's usage, naming the first unknown option and the subcommands
        that have it (``others``: name -> parser), else the closest known option."""
        opt = next((a.split("=")[0] for a in extra if a.startswith("--")), None)
        owners = [n for n, sp in (others or {}).items() if sp is not self and opt in getattr(sp, "option_names", ())]
        if owners:
            hint = f" ({opt} is an option of {', '.join(f'`{n}`' for n in owners)})"
        else:
            hint = _suggestion(opt, self.option_names) if opt else ""
        self.error(f"unrecognized arguments: {' '.join(extra)}{hint}")


def _suggestion(word: str, known) -> str:
    close = difflib.get_close_matches(word, list(known), n=1, cutoff=0.6)
    return f" (did you mean {close[0]}?)" if close else ""


def dash_option_names(ours: list[str]) -> list[str]:
    """``--h_beam`` (the TOML spelling) -> ``--h-beam``, for every option (values untouched)."""
    out = []
    for i, a in enumerate(ours):
        if a == "--":
            return out + ours[i:]
        if a.startswith("--") and "_" in a.split("=", 1)[0]:
            name, eq, value = a.partition("=")
            a = "--" + name[2:].replace("_", "-") + eq + value
        out.append(a)
    return out


def parse_args(argv: list[str]) -> argparse.Namespace:
    """maepetsc's own arguments (PETSc's split off) as argparse parses them, or exit 2 with the
    subcommand's usage and a suggestion for an unknown option."""
    p = build_parser()
    args, extra = p.parse_known_args(_attach_negative_values(dash_option_names(argv)))
    if extra:
        (p.subcommands.get(args.command) or p).unrecognized(extra, p.subcommands)
    return args


def build_parser() -> argparse.ArgumentParser:
    p = Parser(
        prog="python -m maepetsc",
        description="Equilibrium shapes of magnetoactive-elastomer cantilevers (finite strain, "
        "plane stress, 2D magnetostatics) with PETSc/MUMPS on MPI. Without a subcommand: "
        "the default study. Single-dash options (-snes_monitor, ...) go to PETSc.",
    )
    p.add_argument("-V", "--version", action="version", version=f"maepetsc {__version__}")
    p.add_argument("--debug", action="store_true", help="show tracebacks on errors")
    # the default study's options, as for `study` (config keys: the study file's output; none)
    p.add_argument("-o", "--output", dest="top_output", default=None, metavar="DIR",
                   help="without a subcommand: output directory of the default study [default: out/paper]")
    p.add_argument("--force", dest="top_force", action="store_true",
                   help="without a subcommand: recompute every case of the default study")
    p.add_argument("--verbose", dest="top_verbose", action="store_true",
                   help="without a subcommand: print every continuation step")
    sub = p.add_subparsers(dest="command", metavar="SUBCOMMAND")
    sub.add_parser("info", help="versions, PETSc build (MUMPS?), MPI ranks")
    s = sub.add_parser("solve", help="one cantilever case: gravity, then H0 by continuation")
    s.add_argument("config", nargs="?", help="TOML file with solve keys (command-line options override it)")
    s.add_argument("--debug", action="store_true", help="show tracebacks on errors")
    s.add_argument("--steps", action="store_true", help="print every accepted continuation step on the case's mesh: "
                   "H0, tip, smallest det F in the solid cells and in the air, and where the air's is (reference, mm)")
    add_config_options(s, cfgmod.SOLVE_KEYS)
    md = sub.add_parser("modes", help="natural frequencies, mode shapes and quality factors about the "
                        "equilibrium of one case (SLEPc; -eps_*/-st_*/-pep_* options pass through)")
    md.add_argument("config", nargs="?", help="TOML file with solve and modes keys (command-line options override it)")
    md.add_argument("--debug", action="store_true", help="show tracebacks on errors")
    add_config_options(md, cfgmod.SOLVE_KEYS + cfgmod.MODE_KEYS)
    rd = sub.add_parser("ringdown", help="free oscillation after a released tip displacement about the equilibrium "
                        "(PETSc TS alpha2; -ts_* options pass through): tip signal, frequency and Q vs the first mode")
    rd.add_argument("config", nargs="?", help="TOML file with solve and ring-down keys (command-line options override it)")
    rd.add_argument("--debug", action="store_true", help="show tracebacks on errors")
    add_config_options(rd, cfgmod.SOLVE_KEYS + cfgmod.RINGDOWN_KEYS)
    add_study_parser(sub)
    add_fit_parsers(sub)
    cv = sub.add_parser("convergence", help="mesh / air-box / air-model convergence study of a TOML file "
                        "(runs/convergence.toml, runs/convergence-quick.toml)")
    cv.add_argument("config", help="convergence study TOML file")
    cv.add_argument("-o", "--output", default=None, help="output directory [default: the file's output]")
    cv.add_argument("--debug", action="store_true", help="show tracebacks on errors")
    c3 = sub.add_parser("compare3d", help="the 3D beam against the 2D plate: the table of a study's 2D and 3D "
                        "cases from its stored results, and the solves that separate the causes (docs/3d-vs-2d.md)")
    c3.add_argument("config", help="study TOML file with 2D and 3D cases (runs/3d.toml)")
    c3.add_argument("--results", default=None, help="the study's output directory [default: the file's output]")
    c3.add_argument("-o", "--output", default=None, help="output directory [default: RESULTS/compare]")
    c3.add_argument("--sharp", nargs="*", default=["4-fitted"],
                    help="SAMPLE-PARAMS of the 3D gravity solves with sharp edges [default: 4-fitted]")
    c3.add_argument("--rigid-h", type=float, nargs="*", default=[], help="finer h_beam (mm) of the rigid 3D solves")
    c3.add_argument("--reuse-causes", action="store_true",
                    help="take the gravity and rigid rows from the output's causes.csv of an earlier run")
    c3.add_argument("--debug", action="store_true", help="show tracebacks on errors")
    cl = sub.add_parser("clamp3d", help="the clamped 3D beam under a small weight against beam theory and the 2D "
                        "strip, on a series of meshes (runs/clamp3d.toml, docs/3d-vs-2d.md)")
    cl.add_argument("config", help="clamp series TOML file (runs/clamp3d.toml)")
    cl.add_argument("-o", "--output", default=None, help="output directory [default: the file's output]")
    cl.add_argument("--debug", action="store_true", help="show tracebacks on errors")
    b = sub.add_parser("bench", help="benchmarks that print JSON figures")
    b.add_argument("what", choices=list(bench_targets.TARGETS),
                   help="kernels: batched residual+Jacobian loop; kernels3d: the same for P1 and P2 tets; solve: sample 4 fitted at -40 kA/m, "
                   "about 20k and 100k dofs, 1 and 2 ranks; scaling: time per phase and peak memory vs dofs on "
                   "1 and 2 ranks, fitted exponent (bench.json, bench.md, bench.png); orderings: MUMPS "
                   "orderings compared (orderings.json, orderings.md); scaling3d: the 3D solve with linear_solver lu and "
                   "fieldsplit vs dofs on 1 and 2 ranks, fitted exponents (a Markdown table; -o DIR: scaling3d.json, "
                   "scaling3d.md); step3d: the first Newton step's linear solve alone, both solvers, 48k to 250k dofs "
                   "(JSON); rows: the solver work and time of the paper and extension reference rows, whole "
                   "processes (rows.json, rows.md; the file's [rows] table); study: a study file (default: the "
                   "default study) as whole mpirun processes, wall and CPU time and solver work per run "
                   "(study.json, study.md; the file's [study] table)")
    b.add_argument("config", nargs="?", default=None,
                   help="scaling/orderings/rows/study: benchmark TOML file [default: runs/bench.toml]")
    b.add_argument("-o", "--output", default=None, help="scaling/orderings/rows/study: output directory "
                   "[default: the file's output]")
    b.add_argument("--n-elements", type=int, default=None,
                   help="cells [default: 200000 (kernels); 40000 P1 and 8000 P2 tets (kernels3d)]")
    b.add_argument("--debug", action="store_true", help="show tracebacks on errors")
    p.subcommands = sub.choices
    return p


def main(argv: list[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    ours, petsc_args = split_petsc_args(argv)
    args = parse_args(ours)

    petsc.init(petsc_args)
    # imported after PETSc has its options (start-up order): the subcommands' modules are not
    # needed for --help, --version and argument errors, which stay fast
    from maepetsc.cli import commands, startup

    startup.end(numba_runtime=args.command != "info")

    # Ctrl-C (SIGINT, which mpirun forwards to every rank) ends the process at once: raised
    # inside a PETSc callback it would otherwise surface as a solver failure and the
    # continuation would carry on. Files are written atomically, so none is left half-written.
    previous = signal.signal(signal.SIGINT, _interrupted)
    try:
        rc = commands.run(args)
    finally:
        signal.signal(signal.SIGINT, previous)
    if rc in (commands.EXIT_OK, commands.EXIT_FAILED):
        commands.warn_unused_petsc_options(petsc.option_names(petsc_args))
    return rc


def _interrupted(signum, frame):
    sys.stderr.write("maepetsc: interrupted\n")
    sys.stderr.flush()
    os._exit(130)
