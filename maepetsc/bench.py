"""Throughput of the batched element kernels (``kernels.loops``) on one core.

``bench_kernels()`` builds random admissible cells (random affine triangles, mild
random affine displacement, random ψ; the three kinds in equal parts), times the
first call (compilation, or loading numba's cache) separately, then the best of
``repeats`` residual+Jacobian and residual-only calls. Each cell writes its own dense
12×12 block (``jpos = 144 e + 12 i + j``), so the scatter traffic is that of a real
assembly. Returns a JSON-able dict.

>>> r = bench_kernels(n_elements=2000, repeats=1)   # doctest: +SKIP
>>> sorted(r)[:3]
['compile_s', 'elements_per_second', 'kinds']
"""
import time

import numpy as np

from kernels.random_cells import random_triangles


def random_cells(n_elements, seed=0):
    """Random admissible cells: (xe, ue, pe, kind, params, H0)."""
    rng = np.random.default_rng(seed)
    ne = int(n_elements)
    xe, sc = random_triangles(rng, ne)
    # mild displacement: u = D X + t with |D| ~ 0.1 (so J2 > 0)
    D = 0.1 * rng.standard_normal((ne, 2, 2))
    t = 0.1 * rng.standard_normal((ne, 1, 2))
    ue = (np.einsum("eij,eaj->eai", D, xe) + t).reshape(ne, 6)
    pe = rng.standard_normal((ne, 6)) * sc[:, None]
    kind = (np.arange(ne) % 3).astype(np.int32)
    params = np.array([150.0, 1.6, 0.06, 0.003, 1e-5])
    H0 = np.array([0.0, 0.05])
    return xe, ue, pe, kind, params, H0


def bench_kernels(n_elements=200_000, repeats=3):
    """Time ``assemble_energy_cells``; see the module docstring.

    Returns:
        dict with ``elements_per_second`` (residual + Jacobian),
        ``residual_only_elements_per_second``, ``energy_only_elements_per_second``,
        ``compile_s`` (first call, both variants), ``n_elements``,
        ``quadrature_points`` (of the equivalent exact rule; the kernel integrates the
        cell with exact moments, see ``kernels.element``), ``kinds``.
    """
    from kernels.loops import assemble_energy_cells, energy_cells
    from kernels.quadrature import DEFAULT_DEGREE, triangle_rule

    ne = int(n_elements)
    xe, ue, pe, kind, params, H0 = random_cells(ne)
    rpos = np.arange(12 * ne, dtype=np.int64).reshape(ne, 12)
    jpos = np.arange(144 * ne, dtype=np.int64).reshape(ne, 12, 12)
    res = np.zeros(12 * ne)
    jac = np.zeros(144 * ne)

    t0 = time.perf_counter()
    sl = slice(0, 3)
    assemble_energy_cells(xe[sl], ue[sl], pe[sl], kind[sl], params, H0, rpos[sl], jpos[sl],
                          res, jac, True)
    assemble_energy_cells(xe[sl], ue[sl], pe[sl], kind[sl], params, H0, rpos[sl], jpos[sl],
                          res, jac, False)
    energy_cells(xe[sl], ue[sl], pe[sl], kind[sl], params, H0)
    compile_s = time.perf_counter() - t0

    def best(fn):
        ts = []
        for _ in range(max(1, int(repeats))):
            res[:] = 0.0
            t = time.perf_counter()
            out = fn()
            ts.append(time.perf_counter() - t)
        return min(ts), out

    t_full, out = best(lambda: assemble_energy_cells(xe, ue, pe, kind, params, H0, rpos, jpos,
                                                     res, jac, True))
    if out[1] != 0:
        raise RuntimeError(f"bench_kernels: {out[1]} bad cells in the random set")
    t_res, _ = best(lambda: assemble_energy_cells(xe, ue, pe, kind, params, H0, rpos, jpos,
                                                  res, jac, False))
    t_en, _ = best(lambda: energy_cells(xe, ue, pe, kind, params, H0))
    return {
        "elements_per_second": ne / t_full,
        "residual_only_elements_per_second": ne / t_res,
        "energy_only_elements_per_second": ne / t_en,
        "compile_s": compile_s,
        "n_elements": ne,
        "quadrature_points": int(triangle_rule(DEFAULT_DEGREE)[0].shape[0]),
        "kinds": "beam, air (extension), air (paper) in equal parts",
    }


if __name__ == "__main__":
    import json

    print(json.dumps(bench_kernels(), indent=2))


SOLVE_CASE = ["--sample", "4", "--params", "fitted", "--H0", "-40000"]
SOLVE_MESHES_MM = (0.45, 0.16)      # about 20k and 100k dofs on the default box


def bench_solve(h_beam_mm=SOLVE_MESHES_MM, ranks=(1, 2), timeout_s=1800, log=print,
                modes=(("path", "0"), ("two-level", "0.5"))):
    """Sample 4 fitted at H0 = -40 kA/m: dofs, load steps, Newton its and the timing split.

    Each configuration runs as ``mpirun -n R python -m maepetsc solve ... --json`` in a
    subprocess (so 1 and 2 ranks are measured alike); returns a JSON-able dict. Modes:
    ``path`` follows the whole load path on the mesh (the timing split of a full solve);
    ``two-level`` follows it on the 0.5 mm mesh and corrects on the mesh (the default).
    """
    import itertools
    import json
    import os
    import subprocess
    import sys
    import tempfile

    env = dict(os.environ, OMPI_ALLOW_RUN_AS_ROOT="1", OMPI_ALLOW_RUN_AS_ROOT_CONFIRM="1",
               OMPI_MCA_rmaps_base_oversubscribe="1", OMP_NUM_THREADS="1", OPENBLAS_NUM_THREADS="1")
    runs = []
    with tempfile.TemporaryDirectory() as d:
        for (mode, path_h), h, n in itertools.product(modes, h_beam_mm, ranks):
            if mode == "two-level" and float(path_h) <= h:
                continue
            path = os.path.join(d, f"h{h}-n{n}-{mode}.json")
            cmd = ["mpirun", "-n", str(n), sys.executable, "-m", "maepetsc", "solve", *SOLVE_CASE,
                   "--h-beam", str(h), "--path-h-beam", path_h, "--json", path]
            t0 = time.perf_counter()
            p = subprocess.run(cmd, env=env, capture_output=True, text=True, timeout=timeout_s)
            wall = time.perf_counter() - t0
            if p.returncode != 0:
                raise RuntimeError(f"bench solve h_beam={h} ranks={n} failed: {p.stderr.strip()[-500:]}")
            with open(path) as f:
                r = json.load(f)
            t = r["timings_s"]
            row = {"mode": mode, "h_beam_mm": h, "ranks": n, "dofs": r["dofs"], "load_steps": r["load_steps"],
                   "newton_iterations": r["newton_iterations"], "tip_uz_mm": r["tip_uz_mm"],
                   "timings_s": t, "process_wall_s": wall,
                   "assembly_fraction": t["assembly_s"] / t["total_s"],
                   "linear_solve_fraction": t["linear_solve_s"] / t["total_s"]}
            runs.append(row)
            log(f"{mode}: h_beam {h} mm, {n} rank(s): {r['dofs']} dofs, {r['load_steps']} steps, "
                f"{r['newton_iterations']} its, total {t['total_s']:.2f} s (assembly {t['assembly_s']:.2f} s, "
                f"linear solve {t['linear_solve_s']:.2f} s)")
    return {"case": "sample 4 fitted, H0 = -40 kA/m, extension air, default box (240 240 360 mm)", "runs": runs}
