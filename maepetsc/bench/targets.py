"""The ``bench`` targets in one table: each runs its benchmark and returns the text to print
(JSON or a Markdown table); the file-driven ones read the benchmark file (``runs/bench.toml``)."""
from __future__ import annotations

import json
import sys

from maepetsc.model.config import ConfigError

TARGETS = ("kernels", "kernels3d", "solve", "scaling", "orderings", "scaling3d", "step3d", "rows", "study", "mesh3d",
           "sphere3d")
# the targets that read the benchmark file and launch mpirun themselves
FILE_TARGETS = ("scaling", "orderings", "rows", "study")


def _stderr(s):
    print(s, file=sys.stderr, flush=True)


def run(what: str, config: str | None = None, output: str | None = None, n_elements: int | None = None,
        check_output=None) -> str:
    """Run the target ``what``; ``check_output(dir)`` (if given) refuses an unwritable output directory
    before any work. Returns the text to print."""
    from maepetsc.bench import (kernels_3d, kernels_p1, mesh3d, orderings, rows, scaling, scaling3d, schema, solve,
                                sphere3d, study)

    if what == "kernels":
        return json.dumps(kernels_p1.bench_kernels(n_elements=n_elements or 200_000), indent=1)
    if what == "kernels3d":
        return json.dumps({f"P{d}": kernels_3d.bench_kernels_3d(u_degree=d, n_elements=n_elements) for d in (1, 2)},
                          indent=1)
    if what == "solve":
        return json.dumps(solve.bench_solve(log=_stderr), indent=1)
    if what == "scaling3d":
        res = scaling3d.bench_scaling3d(log=_stderr)
        if output:
            scaling3d.write(res, output)
        return scaling3d.scaling3d_markdown(res)
    if what == "step3d":
        return json.dumps(scaling3d.bench_step3d(log=_stderr), indent=1)
    if what == "mesh3d":          # reads the benchmark file's [mesh3d] table; no mpirun
        cfg = schema.load_scaling_config(config or schema.default_config_file())
        if output and check_output is not None:
            check_output(output)
        return mesh3d.mesh3d_markdown(mesh3d.bench_mesh3d(cfg["mesh3d"], output=output, log=_stderr))
    if what == "sphere3d":        # the [sphere3d] table; collective (any number of ranks)
        from maepetsc.solve import petsc

        cfg = schema.load_scaling_config(config or schema.default_config_file())
        if output and check_output is not None:
            check_output(output)
        PETSc = petsc.init()
        root = PETSc.COMM_WORLD.rank == 0
        res = sphere3d.bench_sphere3d(cfg["sphere3d"], PETSc, output=output, log=_stderr if root else lambda s: None)
        return sphere3d.sphere3d_markdown(res) if root else ""
    if what not in FILE_TARGETS:
        raise ConfigError(f"bench {what!r}: allowed are {', '.join(TARGETS)}")
    from mpi4py import MPI

    if MPI.COMM_WORLD.size > 1:
        raise ConfigError(f"bench {what} launches mpirun itself: run it on one process")
    cfg = schema.load_scaling_config(config or schema.default_config_file())
    if check_output is not None:
        check_output(output or cfg["output"])
    bench = {"scaling": scaling.bench_scaling, "orderings": orderings.bench_orderings, "rows": rows.bench_rows,
             "study": study.bench_study}[what]
    res = bench(cfg, output=output, log=lambda s: print(s, flush=True))
    if what == "rows":
        return rows.rows_markdown(res)
    if what == "study":
        return study.study_markdown(res)
    return ""
