"""``bench scaling3d``: the 3D solve's linear solvers against the mesh size, on 1 and 2 ranks.

Sample 4 fitted at H0 = -40 kA/m (the default 3D case: P2 displacement, half model, default
box), one ``mpirun -n R python -m maepetsc solve --dim 3 --h-beam H --linear-solver S --json``
subprocess per (h_beam, ranks, solver), one after the other; per run: dofs, load steps, Newton
iterations, Krylov iterations per Newton step (fieldsplit), total and linear-solve time, peak RSS
per rank, the tip, the load averages before and after; per (solver, ranks) the least-squares
exponents b of ``t ~ dofs^b`` and ``RSS ~ dofs^b``. LU runs above ``lu_max_dofs`` dofs are
skipped (their factorizations' time and memory outgrow the machine first).

>>> res = bench_scaling3d(h_beam_mm=(3.0,), ranks=(1,))    # doctest: +SKIP
>>> print(scaling3d_markdown(res))                        # doctest: +SKIP
"""
from __future__ import annotations

import itertools
import json
import os
import tempfile

from maepetsc.bench.harness import fit_exponent, run_solve
from maepetsc.bench.solve import SOLVE_CASE


H_BEAM_MM = (3.0, 2.0, 1.25, 0.9)     # 48k, 69k, 124k, 206k dofs
RANKS = (1, 2)
SOLVERS = ("fieldsplit", "lu")      # fieldsplit first: its run gives the dofs that lu_max_dofs checks
LU_MAX_DOFS = 100_000


def bench_scaling3d(h_beam_mm=H_BEAM_MM, ranks=RANKS, solvers=SOLVERS, lu_max_dofs=LU_MAX_DOFS,
                    timeout_s=3600.0, log=print, workdir=None) -> dict:
    """Run the series (module docstring); returns a JSON-able dict with ``runs`` and ``fits``."""
    runs, dofs_at = [], {}
    with tempfile.TemporaryDirectory() as tmp:
        d = workdir or tmp
        for h, n, s in itertools.product(h_beam_mm, ranks, solvers):
            if s == "lu" and dofs_at.get(h, 0) > lu_max_dofs:
                log(f"h_beam {h} mm, {n} rank(s), lu: skipped ({dofs_at[h]} dofs > lu_max_dofs {lu_max_dofs})")
                continue
            case = dict(SOLVE_CASE, dim=3, linear_solver=s)
            r = run_solve(case, h, n, os.path.join(d, s), timeout_s=timeout_s)
            dofs_at[h] = r["dofs"]
            row = _row(r, h, n, s)
            runs.append(row)
            log(_line(row))
    return {"case": "sample 4 fitted, H0 = -40 kA/m, dim 3, P2 u, half model, box 240 240 360 mm",
            "runs": runs, "fits": fits(runs)}


def _row(r, h, n, s) -> dict:
    t, c = r["timings_s"], r["counts"]
    kry = c.get("krylov_per_newton_step") or []
    return {"solver": s, "h_beam_mm": h, "ranks": n, "dofs": r["dofs"], "load_steps": r["load_steps"],
            "newton_iterations": r["newton_iterations"], "tip_uz_mm": r["tip_uz_mm"], "tip_ux_mm": r["tip_ux_mm"],
            "krylov_per_newton_mean": sum(kry) / len(kry) if kry else None, "krylov_per_newton_max": max(kry, default=None),
            "total_s": t["total_s"], "cpu_s_per_rank": t.get("cpu_s_per_rank"), "linear_solve_s": t["linear_solve_s"], "assembly_s": t["assembly_s"],
            "numeric_factorization_s": t["numeric_factorization_s"],
            "peak_rss_MB_per_rank": r["peak_rss_MB_per_rank"],
            "load_average_before": r["load_average_before"], "load_average_after": r["load_average_after"],
            "command": r["command"]}


def _line(row) -> str:
    k = row["krylov_per_newton_mean"]
    return (f"{row['solver']}: h_beam {row['h_beam_mm']} mm, {row['ranks']} rank(s): {row['dofs']} dofs, "
            f"{row['newton_iterations']} Newton its" + (f", {k:.1f} Krylov its/step (max {row['krylov_per_newton_max']})"
                                                        if k is not None else "")
            + f", total {row['total_s']:.1f} s (CPU {row['cpu_s_per_rank']} s per rank), linear {row['linear_solve_s']:.1f} s, "
            f"RSS {max(row['peak_rss_MB_per_rank']):.0f} MB/rank, tip {row['tip_uz_mm']:.6f} mm, "
            f"load {row['load_average_before'][:1]} -> {row['load_average_after'][:1]}")


def fits(runs) -> dict:
    """``{"solver/ranks": {quantity: exponent}}`` of time, linear-solve time and peak RSS vs dofs."""
    out = {}
    for s, n in sorted({(r["solver"], r["ranks"]) for r in runs}):
        rows = [r for r in runs if (r["solver"], r["ranks"]) == (s, n)]
        x = [r["dofs"] for r in rows]
        f = {q: fit_exponent(x, [r[q] for r in rows]) for q in ("total_s", "linear_solve_s")}
        f["peak_rss_MB"] = fit_exponent(x, [max(r["peak_rss_MB_per_rank"]) for r in rows])
        out[f"{s}/{n}"] = {k: (None if v is None else round(v["exponent"], 2)) for k, v in f.items()}
        out[f"{s}/{n}"]["points"] = len(rows)
    return out


def scaling3d_markdown(res) -> str:
    """The table of runs and the fitted exponents (Markdown)."""
    lines = ["| solver | ranks | h_beam mm | dofs | Newton its (steps) | Krylov its / Newton step (max) | total s | "
             "CPU s / rank | linear solve s | peak RSS MB / rank | tip u_z mm | load avg |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in res["runs"]:
        k = r["krylov_per_newton_mean"]
        kry = "-" if k is None else f"{k:.1f} ({r['krylov_per_newton_max']})"
        lines.append(f"| {r['solver']} | {r['ranks']} | {r['h_beam_mm']:g} | {r['dofs']:,} | {r['newton_iterations']} "
                     f"({r['load_steps']}) | {kry} | "
                     f"{r['total_s']:.0f} | {', '.join(f'{v:.0f}' for v in r.get('cpu_s_per_rank') or [])} | "
                     f"{r['linear_solve_s']:.0f} | "
                     f"{', '.join(f'{v:.0f}' for v in r['peak_rss_MB_per_rank'])} | {r['tip_uz_mm']:.6f} | "
                     f"{r['load_average_before'][0]:.1f}-{r['load_average_after'][0]:.1f} |")
    lines += ["", "| solver / ranks | points | total time | linear solve | peak RSS |", "|---|---|---|---|---|"]
    for k, f in res["fits"].items():
        lines.append(f"| {k} | {f['points']} | {f['total_s']} | {f['linear_solve_s']} | {f['peak_rss_MB']} |")
    return "\n".join(lines)


def write(res, output) -> None:
    os.makedirs(output, exist_ok=True)
    with open(os.path.join(output, "scaling3d.json"), "w") as f:
        json.dump(res, f, indent=1)
    with open(os.path.join(output, "scaling3d.md"), "w") as f:
        f.write(scaling3d_markdown(res) + "\n")


# -- one Newton step: the linear solve alone, to larger meshes than the full solves ----------------

STEP_H_BEAM_MM = (3.0, 2.0, 1.25, 1.0, 0.9, 0.8)     # 48k to 249k dofs


def one_step(h_beam_mm: float, solver: str) -> dict:
    """The first Newton step's linear solve of the default 3D case (gravity factor 0.25 at rest):
    set-up (factorization or AMG set-up) and solve time, Krylov iterations, peak RSS, on the ranks
    of ``PETSc.COMM_WORLD`` (run under mpirun by :func:`bench_step3d`)."""
    import resource
    import time

    from maepetsc.model import config as cfgmod
    from maepetsc.solve import petsc
    from maepetsc.solve.problem import Cantilever

    PETSc = petsc.init()
    c = Cantilever(cfgmod.validate(dict(SOLVE_CASE, dim=3, h_beam=h_beam_mm, linear_solver=solver)), PETSc)
    c.set_load(0.25, 0.0)
    s = c.solver
    F, y = c.X.duplicate(), c.X.duplicate()
    c.asm.residual(c.X, F, with_jacobian=True)
    s.J.assemble()
    ksp = s.snes.getKSP()
    ksp.setOperators(s.J, s.J)
    mpi = c.mpi
    mpi.barrier()
    t0, c0 = time.perf_counter(), time.process_time()
    with s._options():
        ksp.solve(F, y)
    mpi.barrier()
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    r = F.duplicate()
    s.J.mult(y, r)
    r.axpy(-1.0, F)
    out = {"solver": solver, "h_beam_mm": h_beam_mm, "ranks": mpi.size, "dofs": c.dofs,
           "krylov_iterations": ksp.getIterationNumber() if solver == "fieldsplit" else None,
           "relative_residual": r.norm() / F.norm(), "solve_s": wall, "cpu_s_per_rank": mpi.allgather(round(cpu, 2)),
           "peak_rss_MB_per_rank": mpi.allgather(round(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0, 1))}
    c.destroy()
    return out


def bench_step3d(h_beam_mm=STEP_H_BEAM_MM, ranks=RANKS, solvers=SOLVERS, lu_max_dofs=180_000,
                 timeout_s=1800.0, log=print) -> dict:
    """:func:`one_step` per (h_beam, ranks, solver), each ``mpirun -n R python -m
    maepetsc.bench.scaling3d H SOLVER`` in turn, with the load averages; fits of time and RSS."""
    import subprocess
    import sys

    from maepetsc.bench.harness import env, load_average

    runs, dofs_at = [], {}
    for h, n, s in itertools.product(h_beam_mm, ranks, solvers):
        if s == "lu" and dofs_at.get(h, 0) > lu_max_dofs:
            continue
        cmd = ["mpirun", "-n", str(n), sys.executable, "-m", "maepetsc.bench.scaling3d", str(h), s]
        load0 = load_average()
        p = subprocess.run(cmd, env=env(), capture_output=True, text=True, timeout=timeout_s)
        if p.returncode != 0:
            log(f"h_beam {h} mm, {n} rank(s), {s}: failed (exit {p.returncode}): {p.stderr.strip()[-300:]}")
            continue
        row = json.loads(p.stdout.strip().splitlines()[-1])
        row.update(load_average_before=load0, load_average_after=load_average(), command=" ".join(cmd[3:]))
        dofs_at[h] = row["dofs"]
        runs.append(row)
        log(f"{s}: h_beam {h} mm, {n} rank(s): {row['dofs']} dofs, solve {row['solve_s']:.1f} s "
            f"(CPU {row['cpu_s_per_rank']}), its {row['krylov_iterations']}, RSS {row['peak_rss_MB_per_rank']} MB, "
            f"load {load0[:1]}")
    out = {}
    for s, n in sorted({(r["solver"], r["ranks"]) for r in runs}):
        rows = [r for r in runs if (r["solver"], r["ranks"]) == (s, n)]
        x = [r["dofs"] for r in rows]
        out[f"{s}/{n}"] = {"solve_s": fit_exponent(x, [r["solve_s"] for r in rows]),
                           "cpu_s": fit_exponent(x, [max(r["cpu_s_per_rank"]) for r in rows]),
                           "peak_rss_MB": fit_exponent(x, [max(r["peak_rss_MB_per_rank"]) for r in rows])}
        out[f"{s}/{n}"] = {k: None if v is None else round(v["exponent"], 2) for k, v in out[f"{s}/{n}"].items()}
    return {"case": "first Newton step of sample 4 fitted in 3D (gravity factor 0.25 at rest)", "runs": runs, "fits": out}


if __name__ == "__main__":
    import sys

    res = one_step(float(sys.argv[1]), sys.argv[2])
    from mpi4py import MPI

    if MPI.COMM_WORLD.rank == 0:
        print(json.dumps(res), flush=True)
