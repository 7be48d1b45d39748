"""The benchmarks' harness: whole ``python -m maepetsc`` processes under ``mpirun`` with a clean
thread environment, their JSON results, the machine record, fitted exponents, result files."""
from __future__ import annotations

import time

import numpy as np

from maepetsc.post import output as outmod
from maepetsc.solve import petsc
from maepetsc.version import __version__


THREAD_VARS = ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "NUMBA_NUM_THREADS",
               "SCOTCH_PTHREAD_NUMBER")


def env(threads=None) -> dict:
    """Environment of the benchmark's mpirun: root allowed, 2 ranks on 1 core allowed, and
    ``threads`` BLAS/OpenMP/Numba threads per rank (default: the environment's, else 1)."""
    import os

    env = {k: v for k, v in os.environ.items() if not mpi_job_variable(k)}
    env.update(OMPI_ALLOW_RUN_AS_ROOT="1", OMPI_ALLOW_RUN_AS_ROOT_CONFIRM="1",
               OMPI_MCA_rmaps_base_oversubscribe="1", PYTHONUNBUFFERED="1")
    for v in THREAD_VARS:
        env[v] = str(threads) if threads is not None else os.environ.get(v, "1")
    return env


def mpi_job_variable(name: str) -> bool:
    """Variables by which Open MPI/PMIx tie a process to its (singleton or mpirun) job: inherited by
    the benchmark's mpirun they make it fail, so they are dropped (user OMPI_MCA_* settings stay)."""
    if name.startswith(("PMIX_", "ORTE_", "OPAL_")):
        return True
    if name.startswith("OMPI_MCA_"):
        return name.startswith(("OMPI_MCA_ess", "OMPI_MCA_orte_", "OMPI_MCA_pmix", "OMPI_MCA_initial_wdir"))
    return name.startswith("OMPI_") and not name.startswith("OMPI_ALLOW_RUN_AS_ROOT")


def case_flags(case: dict) -> list:
    """Solve config keys -> command-line options (``--key=value``; lists as separate values)."""
    out = []
    for k, v in case.items():
        flag = "--" + k.replace("_", "-")
        if isinstance(v, bool):
            out.append(f"{flag}={'true' if v else 'false'}")
        elif isinstance(v, (list, tuple)):
            out += [flag, *map(str, v)]
        else:
            out.append(f"{flag}={v}")
    return out


def write_result(out: str, name: str, res: dict, markdown: str) -> None:
    """A benchmark's result: ``res`` as ``out/NAME.json`` and ``markdown`` as ``out/NAME.md``, each
    written atomically (``out`` made if need be)."""
    import os

    os.makedirs(out, exist_ok=True)
    outmod.write_json(os.path.join(out, f"{name}.json"), res)
    with outmod.atomic_path(os.path.join(out, f"{name}.md")) as tmp:
        with open(tmp, "w") as f:
            f.write(markdown)


def load_average() -> list:
    """The 1, 5 and 15 minute load averages (Linux), or [] elsewhere."""
    try:
        with open("/proc/loadavg") as f:
            return [float(x) for x in f.read().split()[:3]]
    except OSError:
        return []


def run_solve(case: dict, h_beam, ranks, workdir, petsc_options=(), output=False, timeout_s=7200.0,
              threads=None, mpirun=("mpirun",)) -> dict:
    """One ``mpirun -n RANKS python -m maepetsc solve`` of ``case`` at ``h_beam`` (mm); its JSON result
    with ``process_wall_s`` and the load averages before/after. Raises RuntimeError on failure."""
    import json
    import os
    import subprocess
    import sys

    os.makedirs(workdir, exist_ok=True)
    tag = f"h{h_beam:g}-n{ranks}"
    path = os.path.join(workdir, f"{tag}.json")
    cmd = [*mpirun, "-n", str(ranks), sys.executable, "-m", "maepetsc", "solve", *case_flags(case),
           f"--h-beam={h_beam}", "--json", path]
    if output:
        cmd += ["-o", os.path.join(workdir, f"{tag}-fields"), "--force"]
    cmd += list(petsc_options)
    load0 = load_average()
    t0 = time.perf_counter()
    try:
        p = subprocess.run(cmd, env=env(threads), capture_output=True, text=True, timeout=timeout_s)
    except subprocess.TimeoutExpired:
        raise RuntimeError(f"{tag}: no result within {timeout_s:g} s") from None
    wall = time.perf_counter() - t0
    if p.returncode != 0:
        raise RuntimeError(f"{tag} failed (exit {p.returncode}): {(p.stderr or p.stdout).strip()[-800:]}")
    with open(path) as f:
        r = json.load(f)
    r.pop("top_surface_mm", None)
    r.pop("residual_history", None)
    r.update(process_wall_s=wall, load_average_before=load0, load_average_after=load_average(),
             command=" ".join(cmd[cmd.index("-m") - 1:]))
    return r


def fit_exponent(x, y):
    """Least-squares b of log y = a + b log x over the points with x, y > 0 (None if < 2 points)."""
    import math

    pts = [(math.log(a), math.log(b)) for a, b in zip(x, y) if a and b and a > 0 and b > 0]
    if len(pts) < 2 or len({p[0] for p in pts}) < 2:
        return None
    lx, ly = np.array(pts).T
    b, a = np.polyfit(lx, ly, 1)
    return {"exponent": float(b), "prefactor": float(math.exp(a))}


def machine() -> dict:
    import os
    import platform

    mem = None
    try:
        with open("/proc/meminfo") as f:
            mem = round(int(f.readline().split()[1]) / 1024 ** 2, 1)
    except (OSError, ValueError, IndexError):
        pass

    return {"cores": os.cpu_count(), "memory_GB": mem, "cpu": platform.processor() or platform.machine(),
            "python": platform.python_version(), "petsc": petsc.version_string(), "blas": petsc.blas_library(),
            "maepetsc": __version__,
            "load_average_at_start": load_average()}
