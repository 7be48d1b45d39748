"""``bench solve``: sample 4 fitted at -40 kA/m on two meshes, 1 and 2 ranks, whole processes."""
from __future__ import annotations

from maepetsc.bench.harness import run_solve


# the box of the figures in docs/performance.md
SOLVE_CASE = {"sample": 4, "params": "fitted", "H0": -40000.0, "far_field": "box", "box": [240.0, 240.0, 360.0]}


SOLVE_MESHES_MM = (0.45, 0.16)      # about 20k and 100k dofs in that box


def bench_solve(h_beam_mm=SOLVE_MESHES_MM, ranks=(1, 2), timeout_s=1800, log=print,
                modes=(("path", 0.0), ("two-level", 0.5))):
    """Sample 4 fitted at H0 = -40 kA/m: dofs, load steps, Newton its and the timing split.

    Each configuration runs as ``mpirun -n R python -m maepetsc solve ... --json`` in a
    subprocess (so 1 and 2 ranks are measured alike); returns a JSON-able dict. Modes:
    ``path`` follows the whole load path on the mesh (the timing split of a full solve);
    ``two-level`` follows it on the 0.5 mm mesh and corrects on the mesh (the default).
    """
    import itertools
    import tempfile

    runs = []
    with tempfile.TemporaryDirectory() as d:
        for (mode, path_h), h, n in itertools.product(modes, h_beam_mm, ranks):
            if mode == "two-level" and float(path_h) <= h:
                continue
            r = run_solve(dict(SOLVE_CASE, path_h_beam=float(path_h)), h, n, d, timeout_s=timeout_s)
            t = r["timings_s"]
            row = {"mode": mode, "h_beam_mm": h, "ranks": n, "dofs": r["dofs"], "load_steps": r["load_steps"],
                   "newton_iterations": r["newton_iterations"], "tip_uz_mm": r["tip_uz_mm"],
                   "timings_s": t, "process_wall_s": r["process_wall_s"],
                   "assembly_fraction": t["assembly_s"] / t["total_s"],
                   "linear_solve_fraction": t["linear_solve_s"] / t["total_s"]}
            runs.append(row)
            log(f"{mode}: h_beam {h} mm, {n} rank(s): {r['dofs']} dofs, {r['load_steps']} steps, "
                f"{r['newton_iterations']} its, total {t['total_s']:.2f} s (assembly {t['assembly_s']:.2f} s, "
                f"linear solve {t['linear_solve_s']:.2f} s)")
    return {"case": "sample 4 fitted, H0 = -40 kA/m, extension air, box 240 240 360 mm", "runs": runs}
