"""What a run will cost, estimated before the mesh is built: dofs, memory, wall time.

The generated meshes' size field is ``h(p) = min(h_far, h_beam + grading * d(p))`` with ``d`` the
distance from the beam (:mod:`maepetsc.fem.generate2d`, :mod:`maepetsc.fem.generate3d`), so a mesh has about
``c * integral dV / h(p)^dim`` cells: :func:`size_integral` computes the integral on a graded
tensor grid, ``DOFS_PER_UNIT`` (dofs per unit of it, by dimension and displacement degree) was
fitted to meshes the generators built (docs/performance.md, size estimate). Memory and time follow
power laws fitted to the measured whole solves (``RATES``: docs/performance.md' 2D scaling table;
docs/3d-solver.md, whole solves and one Newton step). An estimate: a loaded machine, another load
path or another solver can take several times longer.
"""
from __future__ import annotations

import os
from dataclasses import dataclass

import numpy as np

# dofs per unit of the size integral, (dim, u_degree) -> dofs (fitted: docs/performance.md)
DOFS_PER_UNIT = {(2, 1): 6.9, (2, 2): 12.5, (3, 1): 9.5, (3, 2): 25.0}
KELVIN_FACTOR = 1.1        # 2D Kelvin disc: its image's dofs
# (reference dofs, seconds at it, time exponent, GB in all at it, memory exponent), by (dim, solver, ranks)
RATES = {
    (2, "lu", 1): (1e6, 24.0, 0.74, 3.59, 0.64),
    (2, "lu", 2): (1e6, 15.9, 0.74, 4.24, 0.64),
    (3, "fieldsplit", 1): (68_629, 176.0, 1.25, 0.93, 1.0),
    (3, "fieldsplit", 2): (205_571, 487.0, 1.25, 3.51, 1.0),
    (3, "lu", 1): (68_629, 233.0, 1.9, 1.73, 1.15),
    (3, "lu", 2): (317_247, 45 * 131.6, 2.5, 16.5, 1.4),
}
ANNOUNCE_S = 30.0          # print the estimate when a run is expected to take longer than this
ANNOUNCE_GB = 4.0          # ... or to need more memory than this


@dataclass(frozen=True)
class Estimate:
    dofs: int
    memory_GB: float
    time_s: float
    solver: str

    def line(self, ranks: int, machine_GB: float | None = None) -> str:
        t = self.time_s
        tt = f"{t / 3600:.1f} h" if t >= 3600 else f"{t / 60:.0f} min" if t >= 120 else f"{t:.0f} s"
        over = (f" - more than this machine's {machine_GB:.0f} GB" if machine_GB and self.memory_GB > machine_GB
                else "")
        load = _load()
        busy = (f"; the machine is loaded (load average {load[0]:.1f} on {load[1]} cores): expect longer"
                if load and load[0] > load[1] else "")
        return (f"estimate: about {self.dofs:,} dofs, {self.memory_GB:.1f} GB of memory{over}, {tt} on {ranks} "
                f"rank(s) with {self.solver} (an estimate from the benchmarks' fits, docs/performance.md{busy})")


def _load():
    """(1-minute load average, cores), or None where not available."""
    try:
        return os.getloadavg()[0], os.cpu_count() or 1
    except (OSError, AttributeError):
        return None


def _axis(lo: float, hi: float, a: float, b: float, h: float, n_in: int = 16, ratio: float = 1.15) -> np.ndarray:
    """Cell edges of [lo, hi] along one axis: uniform over the beam's [a, b], graded outside."""
    def out(start, end):                 # from start (the beam's face) to end, widths growing
        L = abs(end - start)
        if L <= 0:
            return np.zeros(0)
        w, s, pts = 0.5 * h, 0.0, []
        while s < L:
            s = min(L, s + w)
            pts.append(s)
            w *= ratio
        return start + np.sign(end - start) * np.array(pts)

    a, b = max(lo, a), min(hi, b)
    mid = np.linspace(a, b, n_in + 1)
    return np.unique(np.concatenate([out(a, lo)[::-1], mid, out(b, hi)]))


def size_integral(dim: int, L: float, a: float, width: float | None, box: tuple | None, h_beam: float,
                  h_far: float, grading: float = 0.25, radius: float | None = None, half: bool = True) -> float:
    """``integral dV / h(p)^dim`` over the air box (or the disc of ``radius`` about (L/2, 0), 2D)
    and the beam (m; ``box`` = (d_left, d_right, d_z); 3D: ``half`` = the half model y >= 0)."""
    if radius is not None:
        xs = _axis(L / 2 - radius, L / 2 + radius, 0.0, L, h_beam)
        zs = _axis(-radius, radius, -a / 2, a / 2, h_beam)
    else:
        d_left, d_right, d_z = box
        xs = _axis(-d_left, L + d_right, 0.0, L, h_beam)
        zs = _axis(-d_z, d_z, -a / 2, a / 2, h_beam)
    axes = [xs, zs]
    if dim == 3:
        d_y = box[2]
        axes.insert(1, _axis(0.0 if half else -d_y, d_y, -width / 2, width / 2, h_beam))
    centres = [0.5 * (e[1:] + e[:-1]) for e in axes]
    widths = [np.diff(e) for e in axes]
    grids = np.meshgrid(*centres, indexing="ij")
    w = np.ones_like(grids[0])
    for k, wk in enumerate(widths):
        shape = [1] * dim
        shape[k] = -1
        w = w * wk.reshape(shape)
    x, z = grids[0], grids[-1]
    d2 = np.maximum(0, np.maximum(-x, x - L)) ** 2 + np.maximum(0, np.abs(z) - a / 2) ** 2
    if dim == 3:
        d2 = d2 + np.maximum(0, np.abs(grids[1]) - width / 2) ** 2
    if radius is not None:
        w = np.where((x - L / 2) ** 2 + z ** 2 <= radius ** 2, w, 0.0)
    h = np.minimum(h_far, h_beam + grading * np.sqrt(d2))
    return float(np.sum(w / h ** dim))


def dofs_estimate(cfg) -> int | None:
    """The dofs of the mesh ``cfg`` would generate (None for a mesh file)."""
    spec = cfg.mesh_spec
    if spec.file or spec.h_beam_m is None:
        return None
    beam = spec.beam
    box = spec.box_m
    radius = spec.kelvin_radius_m if spec.kelvin else None
    h_far = spec.h_far_m or max((radius or box[2]) / 6.0, spec.h_beam_m)
    I = size_integral(spec.dim, beam.L_m, beam.a_m, spec.width_m, box, spec.h_beam_m, h_far,
                      radius=radius, half=spec.symmetry != "none")
    return int(round(DOFS_PER_UNIT[(spec.dim, cfg.u_degree)] * I * (KELVIN_FACTOR if spec.kelvin else 1.0)))


def estimate(cfg, ranks: int, dofs: int | None = None) -> Estimate | None:
    """The :class:`Estimate` of a solve of ``cfg`` on ``ranks`` (``dofs``: known already, else from
    the mesh sizes); None when the dofs cannot be told (a mesh file not read yet)."""
    from maepetsc.solve import linear

    n = dofs if dofs is not None else dofs_estimate(cfg)
    if not n:
        return None
    dim = cfg.dim
    solver = linear.resolve(cfg.linear_solver, n)
    if dim == 2:
        solver = "lu"
    ref, t_ref, bt, m_ref, bm = RATES[(dim, solver, 1 if ranks == 1 else 2)]
    t = t_ref * (n / ref) ** bt * (2.0 / ranks) ** 0.7 if ranks > 2 else t_ref * (n / ref) ** bt
    m = max(m_ref * (n / ref) ** bm, 0.3 * ranks)
    return Estimate(dofs=int(n), memory_GB=m, time_s=t, solver=solver)


def machine_GB() -> float | None:
    """This machine's physical memory, GB (None where it cannot be read)."""
    try:
        return os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES") / 1e9
    except (ValueError, OSError, AttributeError):
        return None


def announce(cfg, ranks: int, log, dofs: int | None = None) -> Estimate | None:
    """One line with the :func:`estimate` if the run is large (``ANNOUNCE_S``, ``ANNOUNCE_GB``);
    returns the estimate (None when not printed)."""
    if cfg.rigid:
        return None
    e = estimate(cfg, ranks, dofs)
    if e is None or (e.time_s < ANNOUNCE_S and e.memory_GB < ANNOUNCE_GB):
        return None
    log(e.line(ranks, machine_GB()))
    return e
