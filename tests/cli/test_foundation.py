"""The set-up, the CLI and PETSc basics."""
import os
import subprocess
import sys

from maepetsc import __version__
from maepetsc.solve import petsc
from maepetsc.cli.parser import split_petsc_args
from tests.helpers import ROOT



def _cli(*args, timeout=120):
    return subprocess.run([sys.executable, "-m", "maepetsc", *args], cwd=ROOT, capture_output=True,
                          text=True, timeout=timeout)


def test_version_and_help():
    r = _cli("--version")
    assert r.returncode == 0 and __version__ in r.stdout
    r = _cli("--help")
    assert r.returncode == 0
    for sub in ("info",):
        assert sub in r.stdout


def test_petsc_has_mumps_and_dir_found():
    assert os.path.isdir(petsc.find_petsc_dir())
    assert petsc.has_mumps()


def test_blas_library_names_the_kernels_openblas_runs():
    """``petsc.blas_library()`` reports the BLAS under PETSc and MUMPS: with OpenBLAS its version
    and the kernels it runs, which follow ``OPENBLAS_CORETYPE``; ``info`` and the results'
    ``versions`` print it."""
    here = petsc.blas_library()
    assert here and here != "unknown", here
    if not here.startswith("OpenBLAS") or os.uname().machine != "x86_64":
        return
    code = "from maepetsc.solve import petsc; print(petsc.blas_library())"
    for core in ("Sandybridge", "Haswell"):        # AVX / AVX2 kernels: every x86-64 CPU with AVX2
        env = dict(os.environ, OPENBLAS_CORETYPE=core.upper())
        r = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True,
                           timeout=60, env=env)
        assert r.returncode == 0, r.stderr
        assert r.stdout.strip().startswith("OpenBLAS 0.") and f"({core} kernels, " in r.stdout, r.stdout
    r = _cli("info")
    assert r.returncode == 0 and f"BLAS (PETSc, MUMPS): {here}" in r.stdout, r.stdout


def test_info_and_versions_name_slepc_and_gmsh():
    """``info`` prints the SLEPc and gmsh versions the modal analysis and the meshes use, and the
    results' ``versions`` record the same."""
    import gmsh

    from maepetsc.solve import perf

    slepc = petsc.init_slepc()
    want = "%d.%d.%d" % tuple(slepc.Sys.getVersion()[:3])
    r = _cli("info")
    assert r.returncode == 0, r.stderr
    assert f"SLEPc {want} at " in r.stdout and f"gmsh {gmsh.__version__}" in r.stdout, r.stdout
    v = perf.versions()
    assert v["SLEPc"] == want and v["gmsh"] == gmsh.__version__


def test_split_petsc_args():
    ours, pets = split_petsc_args(["solve", "-snes_monitor", "--H0", "-40000", "-snes_linesearch_type", "bt",
                                   "-o", "out", "-ksp_rtol", "-1e-3", "--air", "paper"])
    assert ours == ["solve", "--H0", "-40000", "-o", "out", "--air", "paper"]
    assert pets == ["-snes_monitor", "-snes_linesearch_type", "bt", "-ksp_rtol", "-1e-3"]


def test_petsc_options_reach_the_database():
    code = ("import sys; from maepetsc.solve import petsc; P = petsc.init(['-foo_bar', '7']);"
            "print(P.Options().getInt('foo_bar', 0))")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert r.returncode == 0 and r.stdout.strip() == "7", r.stderr


def test_negative_exponent_values_reach_the_option():
    from maepetsc.cli.parser import _attach_negative_values, build_parser

    args = build_parser().parse_args(_attach_negative_values(["solve", "--H0", "-40e3", "--box", "-1", "2", "3"]))
    assert args.H0 == -40e3 and args.box == [-1.0, 2.0, 3.0]


def test_startup_pauses_the_collector_until_end():
    """``startup.pause()`` stops the garbage collector; ``end()`` loads Numba's registries, freezes
    what exists and restarts it; ``end()`` without a pause (maepetsc used from Python) changes
    nothing: no freeze, Numba's registries not loaded."""
    code = ("import gc, sys; from maepetsc.cli import startup\n"
            "startup.end(); print(gc.isenabled(), gc.get_freeze_count(), 'numba.np.arraymath' in sys.modules)\n"
            "startup.pause(); print(gc.isenabled())\n"
            "startup.end(); print(gc.isenabled(), gc.get_freeze_count() > 1000, 'numba.np.arraymath' in sys.modules)\n")
    r = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    assert r.stdout.split("\n")[:3] == ["True 0 False", "False", "True True True"]
