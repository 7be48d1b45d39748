"""Quantities of interest from a converged state, in SI units (mm for displacements).

Works for P1 and P2 displacement (``case.spaces.u_degree``): the vertex displacement is
always ``raw[:d nv]`` (d = 2, or 3 in 3D; see :mod:`maepetsc.fem.spaces`);
the P2 top surface samples the quadratic along each top edge. Coordinates are (x, z) in 2D and
(x, y, z) in 3D: z is always the last column. In 3D the top surface is the top face's centre
line y = 0, the tip the centre (L, 0, 0) of the end face.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from kernels.saturation import magnetisation
from maepetsc.fem.mesh import boundary_facets
from maepetsc.model.geometry import Beam

N_TOP = 61  # at least this many points on the deformed top surface


def gather_raw(case, X) -> np.ndarray:
    """The full state on every rank in raw dof order (Dirichlet dofs = 0), dimensionless."""
    PETSc = case.PETSc
    sc, Xall = PETSc.Scatter.toAll(X)
    sc.scatter(X, Xall, addv=PETSc.InsertMode.INSERT_VALUES, mode=PETSc.ScatterMode.FORWARD)
    raw = np.zeros(case.spaces.fixed.size)
    raw[case.asm.num.raw_of_global] = Xall.getArray(readonly=True)
    sc.destroy()
    Xall.destroy()
    return raw


def displacement_m(case, raw) -> np.ndarray:
    """(nv, d) vertex displacement in metres (d = 2, or 3 in 3D)."""
    nv, d = case.spaces.n_vertices, case.spaces.dim
    return raw[:d * nv].reshape(nv, d) * case.scales.ell_m


def tip_vertex(mesh, beam=Beam()):
    """Vertex at the tip mid point (L, 0) (3D: (L, 0, 0)), or None if the mesh has none (e.g. a
    disc mesh)."""
    p = mesh.points[:, :3]
    d = np.hypot(p[:, 0] - beam.L_m, np.linalg.norm(p[:, 1:], axis=1))
    v = int(np.argmin(d))
    return v if d[v] <= 1e-9 else None


def top_vertices(mesh, beam=Beam()):
    """Vertices of the undeformed top face z = a/2, 0 <= x <= L (3D: on its centre line y = 0),
    sorted by x."""
    p = mesh.vertices
    ok = (np.abs(p[:, -1] - beam.top_m) < 1e-9) & (p[:, 0] >= -1e-12) & (p[:, 0] <= beam.L_m + 1e-12)
    if mesh.dim == 3:
        ok &= np.abs(p[:, 1]) < 1e-9
    on = np.flatnonzero(ok)
    return on[np.argsort(p[on, 0], kind="stable")]


def top_surface_mm(mesh, u_m, beam=Beam(), n=N_TOP):
    """Deformed image of the top face z = a/2: (max(n, vertices), 2) points [x, z] in mm.

    The P1 displacement is linear along each boundary edge, so sampling between the face's
    vertices is exact for the discrete field.
    """
    p = mesh.points
    on = top_vertices(mesh, beam)
    if len(on) < 2:
        return None         # not a cantilever mesh
    xs = np.linspace(0.0, beam.L_m, max(n, len(on)))
    X = np.interp(xs, p[on, 0], p[on, 0] + u_m[on, 0])
    Z = np.interp(xs, p[on, 0], p[on, -1] + u_m[on, -1])
    return np.stack([X, Z], axis=1) * 1e3


def top_surface_p2_mm(mesh, spaces, raw, ell_m, beam=Beam(), n=N_TOP):
    """Deformed top face z = a/2 of a P2 displacement: (max(n, 2 edges + 1), 2) points [x, z], mm.

    The displacement is quadratic along each top edge (vertex, midpoint, vertex): the samples,
    equally spaced in the reference x, evaluate that quadratic exactly.
    """
    p = mesh.points
    L, a = beam.L_m, beam.a_m
    on = np.zeros(len(p), dtype=bool)
    on[top_vertices(mesh, beam)] = True
    e = spaces.edges
    te = np.flatnonzero(on[e[:, 0]] & on[e[:, 1]])
    if len(te) < 1:
        return None         # not a cantilever mesh
    ev = e[te]
    swap = p[ev[:, 0], 0] > p[ev[:, 1], 0]
    ev[swap] = ev[swap][:, ::-1]                      # left vertex first
    order = np.argsort(p[ev[:, 0], 0])
    ev, te = ev[order], te[order]
    x0, x1 = p[ev[:, 0], 0], p[ev[:, 1], 0]
    nv, d = spaces.n_vertices, spaces.dim
    U = raw[:d * nv].reshape(nv, d)
    Um = raw[spaces.u_edge_dofs(te)]                  # (n_top_edges, d)
    xs = np.linspace(0.0, L, max(n, 2 * len(te) + 1))
    k = np.clip(np.searchsorted(x1, xs, side="left"), 0, len(te) - 1)
    t = np.clip((xs - x0[k]) / (x1[k] - x0[k]), 0.0, 1.0)
    N0, N1, Nm = (1 - t) * (1 - 2 * t), t * (2 * t - 1), 4 * t * (1 - t)
    u = (N0[:, None] * U[ev[k, 0]] + N1[:, None] * U[ev[k, 1]] + Nm[:, None] * Um[k]) * ell_m
    return np.stack([xs + u[:, 0], a / 2 + u[:, -1]], axis=1) * 1e3


def min_J2(case, X) -> float:
    ue, _ = case.asm.gather(X)
    return case.mpi.allreduce(case.asm.min_J2_local(ue), op=_min())


def step_report(case, X) -> dict:
    """One continuation step's state (collective): the tip (mm; None without a tip vertex), the
    smallest det F (J2) in the solid cells (beam, magnets) and in the air, and the reference
    centroid (mm) of the air cell with the smallest."""
    asm, mpi = case.asm, case.mpi
    j = asm.min_J2_cells(asm.gather(X)[0])
    own = asm.own_cell_mask
    air = own & (case.mesh.region[asm.cells] == 1)
    solid = own & ~air
    js = mpi.allreduce(float(j[solid].min()) if solid.any() else np.inf, op=_min())
    ja = float(j[air].min()) if air.any() else np.inf
    at = (asm.xe[np.flatnonzero(air)[np.argmin(j[air])]].mean(axis=0) * case.scales.ell_m * 1e3).tolist() \
        if air.any() else None
    ja, at = min(mpi.allgather((ja, at)), key=lambda t: t[0])
    raw = gather_raw(case, X)
    u = displacement_m(case, raw)
    v = tip_vertex(case.mesh, case.beam)
    tip = None if v is None else [float(u[v, 0] * 1e3), float(u[v, -1] * 1e3)]
    return {"tip_mm": tip, "min_J2_solid": js, "min_J2_air": ja if np.isfinite(ja) else None, "air_worst_at_mm": at}


def _min():
    from mpi4py import MPI

    return MPI.MIN


@dataclass
class StateSummary:
    """What one state amounts to: tip displacement (mm), top surface (mm), energy (J/m), min J2.

    ``raw`` is the gathered dof vector (dimensionless, as :func:`gather_raw`), for the field files;
    :meth:`as_dict` gives the JSON keys."""
    tip_ux_mm: float | None
    tip_uz_mm: float | None
    top_surface_mm: list | None
    energy_J_per_m: float
    min_J2: float
    raw: np.ndarray = field(repr=False)
    extra: dict = field(default_factory=dict)     # 3D: width_profile, energy_J

    def as_dict(self) -> dict:
        return {"tip_ux_mm": self.tip_ux_mm, "tip_uz_mm": self.tip_uz_mm, "top_surface_mm": self.top_surface_mm,
                "energy_J_per_m": self.energy_J_per_m, "min_J2": self.min_J2, **self.extra}


def state_summary(case, X) -> StateSummary:
    """Tip displacement, top surface, energy and min J2 of the state X (collective)."""
    raw = gather_raw(case, X)
    u = displacement_m(case, raw)
    v = tip_vertex(case.mesh, case.beam)
    energy = case.asm.energy(X) * case.scales.energy_J_per_m
    extra = {}
    if case.spaces.dim == 3:
        # dimensionless energy times G ell^3; the half model's doubled; per unit width b for 2D's key
        whole = energy * case.scales.ell_m * (2.0 if case.mesh.symmetry == "y0" else 1.0)
        extra = {"energy_J": float(whole), "width_profile": width_profile_mm(case.mesh, u, case.cfg.width * 1e-3)}
        energy = whole / (case.cfg.width * 1e-3)
    if case.spaces.u_degree == 2:
        top = top_surface_p2_mm(case.mesh, case.spaces, raw, case.scales.ell_m, case.beam)
    else:
        top = top_surface_mm(case.mesh, u, case.beam)
    return StateSummary(tip_ux_mm=None if v is None else float(u[v, 0] * 1e3),
                        tip_uz_mm=None if v is None else float(u[v, -1] * 1e3),
                        top_surface_mm=None if top is None else top.tolist(),
                        energy_J_per_m=float(energy), min_J2=float(min_J2(case, X)), raw=raw, extra=extra)


N_WIDTH = 21  # points of the 3D width profile


def width_profile_mm(mesh, u_m, b_m, n=N_WIDTH) -> list | None:
    """Deflection u_z across the width at the free end, 3D: ``[[y_mm, uz_mm], ...]`` at the
    points (L, y, 0) of the end face, y from 0 (half model; -b/2 for the whole) to b/2,
    interpolated linearly in the end face's triangles (the vertex values: exact for P1 u).
    None if the mesh has no end face at x = L."""
    P = mesh.points[:mesh.n_vertices]
    L = float(mesh.geometry.get("L", P[:, 0].max()))
    tri = boundary_facets(mesh.cells[mesh.region == 0])
    tri = tri[(np.abs(P[tri, 0] - L) < 1e-9 * max(L, 1.0)).all(axis=1)]
    if len(tri) == 0:
        return None
    yz = P[tri][:, :, 1:]                                  # (nt, 3, 2) corners in (y, z)
    y0 = 0.0 if mesh.symmetry == "y0" else -b_m / 2
    out = []
    for y in np.linspace(y0, b_m / 2, n):
        d1, d2, q = yz[:, 1] - yz[:, 0], yz[:, 2] - yz[:, 0], np.array([y, 0.0]) - yz[:, 0]
        det = d1[:, 0] * d2[:, 1] - d1[:, 1] * d2[:, 0]
        l1 = (q[:, 0] * d2[:, 1] - q[:, 1] * d2[:, 0]) / det
        l2 = (d1[:, 0] * q[:, 1] - d1[:, 1] * q[:, 0]) / det
        lam = np.stack([1 - l1 - l2, l1, l2], axis=1)
        k = np.flatnonzero((lam >= -1e-9).all(axis=1))
        if len(k):                                         # else (L, y, 0) is off the polygonal face
            out.append([float(y * 1e3), float(lam[k[0]] @ u_m[tri[k[0]], -1] * 1e3)])
    return out


def fields(case, raw) -> tuple[dict, dict]:
    """Point and cell fields of the state for output, SI/mm: (point_data, cell_data).

    Point fields are vertex values (u and psi); cell fields are the centroid values of the
    element family's ``fields`` loop (``kernels.families``): B, H, the Green-Lagrange E (2D
    ``E_xx``, ``E_zz``, ``E_xz``, and ``lambda``, ``J2``; 3D the six components and ``J``). With P2
    displacement (and always for the P2 psi) the VTU output is therefore linear: the edge nodes'
    values are not written.
    """
    sp, mesh, sc = case.spaces, case.mesh, case.scales
    fam = case.asm.family
    nv, nu, d = sp.n_vertices, fam.nu, fam.dim
    xe = np.ascontiguousarray(mesh.points[mesh.cells] / sc.ell_m)
    ue = np.ascontiguousarray(raw[sp.cell_dofs[:, :nu]])
    pe = np.ascontiguousarray(raw[sp.cell_dofs[:, nu:]])
    f = fam.fields(xe, ue, pe, case.asm_kind_all(), case.cell_row, case.asm.params, case.asm.H0)
    H, B = f.H, f.B
    if getattr(case.asm, "saturation", None) is not None:
        # the linear kernels ran with chi0 = 0: add the saturating soft magnetisation M(|H|) H/|H|
        # (a 2D family's: the 3D families have no saturation loop)
        law, chi0, Ms = case.asm.saturation
        body = mesh.region == 0
        h = np.hypot(H[body, 0], H[body, 1])
        M = np.array([magnetisation(law, chi0, Ms, v) for v in h])
        B[body] += (M / np.where(h > 0, h, 1.0))[:, None] * H[body]
    point = {"u_mm": raw[:d * nv].reshape(nv, d) * sc.ell_m * 1e3,
             "psi_A": raw[sp.psi_offset:sp.psi_offset + nv] * sc.ell_m * sc.H_A_per_m}     # H = -grad psi
    cell = {"B_T": B * sc.B_T, "B_over_sqrt_mu0_G": B, "H_A_per_m": H * sc.H_A_per_m}
    if d == 3:
        cell["J"] = f.J
        cell.update({f"E_{'xyz'[i]}{'xyz'[j]}": f.E[:, i, j] for i in range(3) for j in range(i, 3)})
    else:
        cell.update({"E_xx": f.E[:, 0, 0], "E_zz": f.E[:, 1, 1], "E_xz": f.E[:, 0, 1], "lambda": f.lam, "J2": f.J})
    cell["region"] = mesh.region.astype(float)
    return point, cell


def body_means(case, raw) -> dict:
    """Area (3D: volume) means of H (A/m) and B (T) over the magnetic body (region 'beam'),
    [x, z] each in 2D, [x, y, z] in 3D (a half model's: the whole body's, whose mean H_y, B_y
    vanish by the mirror symmetry).

    P2 potential on affine cells: H and (linear law) B are linear in a cell, so centroid value
    times measure is the cell integral (exact on the reference body).
    """
    _, cell = fields(case, raw)
    body = case.mesh.region == 0
    size = case.mesh.cell_measures()[body]
    H, B = ((cell[f][body] * size[:, None]).sum(0) / size.sum() for f in ("H_A_per_m", "B_T"))
    if case.mesh.symmetry == "y0":          # 3D half model
        H[1] = B[1] = 0.0
    return {"H_mean_body_A_per_m": H.tolist(), "B_mean_body_T": B.tolist()}
