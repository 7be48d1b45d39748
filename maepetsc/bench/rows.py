"""``bench rows``: the solver work of two reference solves, as whole processes.

The rows of docs/performance.md (factorizations per solve): sample 4 fitted on a mesh file of
the box 60 60 90 mm, the paper air model at -20 kA/m (h_beam 0.625 mm, 12,631 dofs) and the
extension model at -40 kA/m (h_beam 0.25 mm, 47,337 dofs), the latter both as solved by default
(two-level: the load path on the 0.5 mm mesh, then Newton on the file's mesh) and along its load
path on the file's mesh (``path_h_beam = 0``). The meshes are generated once into a temporary
directory; each row runs ``repeats`` times as ``python -m maepetsc solve --mesh FILE ... --json F``
on one rank (the ``[rows]`` table of ``runs/bench.toml``, with its ``petsc_options``). Printed
per row: the median, fastest and slowest process wall time, load steps, Newton iterations,
numeric factorizations (the file's mesh and the coarse path's), triangular solves, GMRES
iterations, tangents, the Newton and MUMPS times of the median run, and the tip.
"""
from __future__ import annotations

import json
import os
import statistics
import subprocess
import sys
import tempfile
import time

from maepetsc.bench.harness import case_flags, env, load_average, machine, write_result
from maepetsc.model import config as cfgmod
from maepetsc.fem import meshing

# (row name, mesh key of the [rows] table, extra solve keys)
ROWS = (("paper", "paper", {"air": "paper"}),
        ("extension (two-level)", "extension", {}),
        ("extension (path on the mesh)", "extension", {"path_h_beam": 0.0}))


def write_meshes(rows_cfg: dict, workdir: str) -> dict:
    """The two meshes of the rows as .msh files in ``workdir``: {mesh key: (path, solve keys, the
    generator options of the same mesh on the command line)}."""
    out = {}
    for key, air in (("paper", "paper"), ("extension", "extension")):
        m = rows_cfg[key]
        path = os.path.join(workdir, f"{key}.msh")
        cfg = cfgmod.validate({"sample": 4, "params": "fitted", "air": air, "far_field": "box",
                               "h_beam": m["h_beam"], "box": m["box"], "H0": m["H0"], "write_mesh": path})
        _, err = meshing.build_mesh(cfg.mesh_spec)
        if err:
            raise cfgmod.ConfigError(f"rows.{key}: {err}")
        out[key] = (path, {"H0": float(m["H0"])},
                    " ".join(case_flags({"air": air, "h_beam": m["h_beam"], "box": m["box"]})))
    return out


def _solve(mesh_path: str, keys: dict, json_path: str, petsc_options, timeout_s: float) -> tuple[dict, float]:
    """One ``python -m maepetsc solve`` of a row: its JSON result and process wall time (s)."""
    cmd = [sys.executable, "-m", "maepetsc", "solve", "--sample=4", "--params=fitted", f"--mesh={mesh_path}",
           *case_flags(keys), "--json", json_path, *petsc_options]
    child = env(1)
    # a 1-rank process is an isolated singleton, as under scripts/run (no orted at MPI_Init)
    child["OMPI_MCA_ess_singleton_isolated"] = os.environ.get("OMPI_MCA_ess_singleton_isolated", "1")
    t0 = time.perf_counter()
    try:
        p = subprocess.run(cmd, env=child, capture_output=True, text=True, timeout=timeout_s)
    except subprocess.TimeoutExpired:
        raise RuntimeError(f"{' '.join(cmd[3:])}: no result within {timeout_s:g} s") from None
    wall = time.perf_counter() - t0
    if p.returncode != 0:
        raise RuntimeError(f"{' '.join(cmd[3:])} failed (exit {p.returncode}): "
                           f"{(p.stderr or p.stdout).strip()[-800:]}")
    with open(json_path) as f:
        return json.load(f), wall


def _row(name: str, runs: list, command: str) -> dict:
    walls = [w for _, w in runs]
    med = sorted(range(len(runs)), key=lambda i: walls[i])[len(runs) // 2]
    r = runs[med][0]
    c, t = r["counts"], r["timings_s"]
    coarse = c.get("coarse_path", {}).get("numeric_factorization", 0)
    return {"row": name, "command": command, "dofs": r["dofs"], "runs": len(runs),
            "process_wall_s": {"median": statistics.median(walls), "min": min(walls), "max": max(walls)},
            "load_steps": r["load_steps"], "newton_iterations": r["newton_iterations"],
            "jacobian_evaluations": c["jacobian_evaluations"],
            "numeric_factorizations": c["numeric_factorization"], "coarse_path_factorizations": coarse,
            "triangular_solves": c["triangular_solve"], "krylov_iterations": c["krylov_iterations"],
            "tangent_solves": c["tangent_solves"],
            "newton_s": t["newton_s"], "numeric_factorization_s": t["numeric_factorization_s"],
            "triangular_solve_s": t["triangular_solve_s"], "coarse_path_s": t.get("coarse_path_s"),
            "tip_uz_mm": r["tip_uz_mm"]}


def bench_rows(cfg: dict, output=None, log=print) -> dict:
    """Run the rows of ``cfg["rows"]`` (see the module docstring); write ``rows.json`` and
    ``rows.md`` into ``output`` (default ``cfg["output"]``). Returns the JSON-able result."""
    rc = cfg["rows"]
    out = output or cfg["output"]
    opts = [str(o) for o in rc["petsc_options"]]
    res = {"machine": machine(), "petsc_options": opts, "repeats": rc["repeats"], "rows": []}
    with tempfile.TemporaryDirectory() as d:
        meshes = write_meshes(rc, d)
        for name, mesh_key, extra in ROWS:
            path, keys, made_by = meshes[mesh_key]
            keys = dict(keys, **extra)
            runs = []
            for k in range(rc["repeats"]):
                runs.append(_solve(path, keys, os.path.join(d, f"{mesh_key}-{k}.json"), opts, cfg["timeout_s"]))
            command = " ".join(["python -m maepetsc solve --sample=4 --params=fitted --mesh=FILE", *case_flags(keys), *opts])
            row = _row(name, runs, command)
            row["mesh_written_by"] = f"python -m maepetsc solve --sample=4 --params=fitted {made_by} --write-mesh=FILE"
            res["rows"].append(row)
            log(f"{name}: {row['dofs']} dofs, {row['load_steps']} steps, {row['newton_iterations']} Newton its, "
                f"{row['numeric_factorizations']} factorizations (+{row['coarse_path_factorizations']} coarse), "
                f"{row['process_wall_s']['median']:.2f} s")
    res["load_average_at_end"] = load_average()
    write_result(out, "rows", res, rows_markdown(res))
    log(f"wrote {out}/rows.json, rows.md")
    return res


def rows_markdown(res) -> str:
    """The rows as a Markdown table."""
    L = ["| row | dofs | process wall s (median, min-max) | load steps | Newton its | factorizations "
         "(+ coarse path) | triangular solves | GMRES its | tangents | Newton s | factorizations s "
         "| triangular solves s | tip u_z (mm) |", "|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in res["rows"]:
        w = r["process_wall_s"]
        L.append(f"| {r['row']} | {r['dofs']} | {w['median']:.2f} ({w['min']:.2f}-{w['max']:.2f}) | "
                 f"{r['load_steps']} | {r['newton_iterations']} | {r['numeric_factorizations']} "
                 f"(+ {r['coarse_path_factorizations']}) | {r['triangular_solves']} | {r['krylov_iterations']} | "
                 f"{r['tangent_solves']} | {r['newton_s']:.3f} | {r['numeric_factorization_s']:.3f} | "
                 f"{r['triangular_solve_s']:.3f} | {r['tip_uz_mm']:.9f} |")
    opts = " ".join(res["petsc_options"]) or "none"
    L += ["", f"{res['repeats']} process(es) per row, 1 rank; BLAS {res['machine'].get('blas', 'not recorded')}; "
          f"PETSc options: {opts}; load average "
          f"{res['machine']['load_average_at_start']} -> {res['load_average_at_end']}. Commands (FILE: the "
          "mesh the second command writes):", ""]
    L += [f"- {r['row']}: `{r['command']}`; mesh `{r['mesh_written_by']}`" for r in res["rows"]]
    return "\n".join(L) + "\n"
