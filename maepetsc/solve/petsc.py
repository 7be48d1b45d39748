"""Locate Debian's PETSc (and SLEPc) and initialise petsc4py with the PETSc options of the command line.

Debian's petsc4py lives under ``$PETSC_DIR/lib/python3/dist-packages`` and its ``.pth``
file only knows ``/usr/lib/petsc`` (unset on Debian 12), so we find the directory here;
slepc4py (``python3-slepc4py``, for the modal analysis) likewise under ``$SLEPC_DIR``.
"""
from __future__ import annotations

import glob
import os
import sys

from maepetsc.model.quantity import looks_like_value

_CANDIDATES = (
    "/usr/lib/petscdir/petsc3.18/x86_64-linux-gnu-real",
    "/usr/lib/petscdir/petsc-real",
    "/usr/lib/petsc",
)


def _find_dir(env: str, candidates, pattern: str, package: str) -> str | None:
    """$env, else the first of ``candidates`` and ``pattern``'s matches (newest first) that holds
    ``lib/python3/dist-packages/<package>``, else None."""
    if os.environ.get(env):
        return os.environ[env]
    for d in list(candidates) + sorted(glob.glob(pattern), reverse=True):
        if os.path.isdir(os.path.join(d, "lib", "python3", "dist-packages", package)):
            return d
    return None


def find_petsc_dir() -> str:
    """Return PETSC_DIR: the environment's, else Debian's real-number PETSc 3.x build."""
    d = _find_dir("PETSC_DIR", _CANDIDATES, "/usr/lib/petscdir/petsc3.*/*-real", "petsc4py")
    if d is None:
        raise RuntimeError("PETSc not found: install Debian's python3-petsc4py (scripts/setup.sh) or set PETSC_DIR")
    return d


def _ensure_path() -> None:
    d = find_petsc_dir()
    os.environ.setdefault("PETSC_DIR", d)
    site = os.path.join(d, "lib", "python3", "dist-packages")
    if os.path.isdir(site) and site not in sys.path:
        sys.path.append(site)


_initialised = False


def init(petsc_args: list[str] | None = None):
    """Initialise petsc4py once (with ``petsc_args`` as PETSc options) and return ``PETSc``."""
    global _initialised
    _ensure_path()
    import petsc4py

    if not _initialised:
        petsc4py.init([sys.argv[0]] + list(petsc_args or []))
        _initialised = True
    from petsc4py import PETSc

    return PETSc


_SLEPC_CANDIDATES = (
    "/usr/lib/slepcdir/slepc3.18/x86_64-linux-gnu-real",
    "/usr/lib/slepcdir/slepc-real",
    "/usr/lib/slepc",
)
SLEPC_MISSING = ("SLEPc for Python not found: install Debian's python3-slepc4py "
                 "(apt-get install -y python3-slepc4py; scripts/setup.sh does) or set SLEPC_DIR")


def find_slepc_dir() -> str | None:
    """SLEPC_DIR: the environment's, else Debian's real-number SLEPc 3.x build, else None."""
    return _find_dir("SLEPC_DIR", _SLEPC_CANDIDATES, "/usr/lib/slepcdir/slepc3.*/*-real", "slepc4py")


def init_slepc():
    """``SLEPc`` of slepc4py on the initialised PETSc (see :func:`init`); RuntimeError with
    :data:`SLEPC_MISSING` when slepc4py is not installed."""
    init()
    d = find_slepc_dir()
    if d is not None:
        site = os.path.join(d, "lib", "python3", "dist-packages")
        if site not in sys.path:
            sys.path.append(site)
    try:
        from slepc4py import SLEPc
    except ImportError:
        raise RuntimeError(SLEPC_MISSING) from None
    return SLEPc


def version_string() -> str:
    PETSc = init()
    v = PETSc.Sys.getVersion()
    return "%d.%d.%d" % v


def slepc_version() -> str | None:
    """SLEPc's version (``"3.18.2"``) as slepc4py reports it, or None when slepc4py is missing."""
    try:
        SLEPc = init_slepc()
    except RuntimeError:
        return None
    return "%d.%d.%d" % tuple(SLEPc.Sys.getVersion()[:3])


def gmsh_version() -> str | None:
    """The version of the gmsh Python module that generates the meshes, or None without it."""
    try:
        import gmsh
    except ImportError:
        return None
    return str(getattr(gmsh, "__version__", None) or gmsh.GMSH_API_VERSION)


def blas_library() -> str:
    """The BLAS that PETSc and MUMPS run on, for the record of a run: ``"OpenBLAS 0.3.21
    (Haswell kernels, 1 thread)"`` (its version and the kernels it selected, which change the
    factorizations' speed and their last digits; ``OPENBLAS_CORETYPE`` chooses them), else the file
    of the loaded ``libblas`` (another BLAS), else ``"unknown"``."""
    import ctypes

    PETSc = init()
    try:
        lib = ctypes.CDLL(PETSc.__file__)        # symbols of libpetsc's dependencies too
        config, core, threads = lib.openblas_get_config, lib.openblas_get_corename, lib.openblas_get_num_threads
    except (OSError, AttributeError):
        return _loaded_blas_file() or "unknown"
    config.restype = core.restype = ctypes.c_char_p
    threads.restype = ctypes.c_int
    words = config().decode(errors="replace").split()
    version = " ".join(words[:2]) if words[:1] == ["OpenBLAS"] else "OpenBLAS"
    n = threads()
    return f"{version} ({core().decode(errors='replace')} kernels, {n} thread{'s' if n != 1 else ''})"


def _loaded_blas_file() -> str | None:
    """The resolved file of the ``libblas`` mapped into this process (Linux), or None."""
    try:
        with open("/proc/self/maps") as f:
            paths = {line.split()[-1] for line in f if "/libblas" in line}
    except OSError:
        return None
    return sorted(paths)[0] if paths else None


def has_mumps() -> bool:
    PETSc = init()
    try:
        return PETSc.Sys.hasExternalPackage("mumps")
    except AttributeError:  # pragma: no cover
        return True


def option_names(petsc_args) -> list[str]:
    """The option names (without the dash) of command-line PETSc arguments ``-name [value]``."""
    return [a[1:] for a in petsc_args if a.startswith("-") and len(a) > 1 and not looks_like_value(a)]


def unused_options(names) -> list[str]:
    """Those of ``names`` that no PETSc object read on any rank (PETSc's options-left
    bookkeeping, PetscOptionsUsed; petsc4py has no binding for it). Collective."""
    import ctypes

    PETSc = init()
    try:
        used_fn = ctypes.CDLL(PETSc.__file__).PetscOptionsUsed   # found in the module's libpetsc
    except (OSError, AttributeError):  # pragma: no cover - another PETSc build: no report
        return []
    used_fn.argtypes = [ctypes.c_void_p, ctypes.c_char_p, ctypes.POINTER(ctypes.c_int)]
    used_fn.restype = ctypes.c_int
    flags = []
    for n in names:
        flag = ctypes.c_int(1)
        if used_fn(None, n.encode(), ctypes.byref(flag)) != 0:
            flag.value = 1
        flags.append(flag.value)
    every = PETSc.COMM_WORLD.tompi4py().allgather(flags)
    return [n for i, n in enumerate(names) if not any(f[i] for f in every)]
