"""The iterative linear solver of the Newton steps (``linear_solver = "fieldsplit"``): a PETSc
PCFIELDSPLIT of the displacement and the potential psi, by index sets of the owned global dofs.

Splits (:func:`split_index_sets`): with extension air ``beam`` (the u rows from the energy: the
beam's nodes), ``air`` (the u rows of the mesh motion) and ``psi`` (Kelvin image dofs included);
without motion rows (paper air) ``u`` and ``psi``. The defaults (``DEFAULT_OPTIONS``, under the
solver's prefix, each overridable, e.g. ``-fieldsplit_beam_pc_type gamg``; docs/3d-solve.md):

* outer FGMRES to a tight tolerance (``KSP_RTOL``, ``KSP_ATOL``): each Newton step is the exact
  one to far below the Newton tolerance, so the Newton path is LU's. FGMRES also allows a Krylov
  method inside a block (``-fieldsplit_beam_ksp_type gmres``);
* multiplicative (block Gauss-Seidel) splitting beam, air, psi. The u blocks (elasticity,
  positive definite up to the motion rows' coupling) and the psi block (``-c J F^-1 F^-T``,
  negative definite) have opposite signs, and the motion rows depend on the beam's u but hardly
  the reverse (through the Maxwell traction only), so the beam's solve feeds the air's;
* beam: MUMPS LU of the beam block alone. AMG does not suit it: with K = 150 G (nearly
  incompressible) GAMG with the rigid-body near-nullspace needs about 200 GMRES iterations for a
  5e3-dof beam block, where the whole solve with the beam's LU takes about 30 (docs/3d-solve.md);
* air (and paper air's ``u``): GAMG, one V-cycle, the rigid-body modes of the u dofs' node
  coordinates as near-nullspace (:func:`rigid_body_modes`: fixed components drop out, so the
  block has no uniform block size and the modes are built here rather than by
  MatNullSpace.createRigidBody);
* psi: hypre BoomerAMG, one V-cycle (its strength of connection follows the diagonal's sign).
"""
from __future__ import annotations

import numpy as np

KSP_RTOL, KSP_ATOL, KSP_MAX_IT, KSP_RESTART = 1e-9, 1e-13, 500, 200
DEFAULT_OPTIONS = {
    "ksp_type": "fgmres",
    "ksp_gmres_restart": KSP_RESTART,
    "ksp_rtol": KSP_RTOL,
    "ksp_atol": KSP_ATOL,
    "ksp_max_it": KSP_MAX_IT,
    "pc_type": "fieldsplit",
    "pc_fieldsplit_type": "multiplicative",
    "fieldsplit_beam_ksp_type": "preonly",
    "fieldsplit_beam_pc_type": "lu",
    "fieldsplit_beam_pc_factor_mat_solver_type": "mumps",
    "fieldsplit_air_ksp_type": "preonly",
    "fieldsplit_air_pc_type": "gamg",
    "fieldsplit_u_ksp_type": "preonly",
    "fieldsplit_u_pc_type": "gamg",
    "fieldsplit_psi_ksp_type": "preonly",
    "fieldsplit_psi_pc_type": "hypre",
    "fieldsplit_psi_pc_hypre_type": "boomeramg",
}
SOLVERS = ("lu", "fieldsplit")
# linear_solver = "auto" (the 3D default): fieldsplit from this many dofs on, LU below. The first
# Newton step's linear solve (bench_step3d, docs/3d-solver.md) is faster with LU at 4.8e4 dofs and
# with the fieldsplit from 6.9e4 on; the fieldsplit's memory is the lower at every size.
AUTO_FIELDSPLIT_DOFS = 60_000


def resolve(linear_solver: str, dofs: int) -> str:
    """``"lu"`` or ``"fieldsplit"`` for a configured ``linear_solver`` (``"auto"``: by ``dofs``)."""
    if linear_solver == "auto":
        return "fieldsplit" if dofs >= AUTO_FIELDSPLIT_DOFS else "lu"
    return linear_solver


def split_index_sets(asm):
    """{split name: IS of its owned global dofs} on ``asm.comm``: ``beam`` (the u rows from the
    energy), ``air`` (the mesh-motion rows) and ``psi``; without motion rows ``u`` and ``psi``."""
    PETSc = asm.PETSc
    raw = asm.num.raw_of_global[asm.rstart:asm.rend]
    glob = np.arange(asm.rstart, asm.rend)
    u = raw < asm.spaces.n_u
    motion = asm.spaces.motion_row[raw]
    masks = {"beam": u & ~motion, "air": motion, "psi": ~u} if asm.spaces.motion_row.any() else {"u": u, "psi": ~u}
    return {k: PETSc.IS().createGeneral(glob[m].astype(PETSc.IntType), comm=asm.comm) for k, m in masks.items()}


def node_coordinates(asm, raw_u):
    """Reference coordinates of the nodes of raw u dofs (vertex or edge midpoint), in units of
    the mesh's extent (only their span matters to the modes)."""
    sp, dim = asm.spaces, asm.dim
    P = asm.mesh.points[:sp.n_vertices]
    P = P / np.ptp(P, axis=0).max()
    node = raw_u // dim
    x = np.empty((len(raw_u), P.shape[1]))
    v = node < sp.n_vertices
    x[v] = P[node[v]]
    e = sp.edges[node[~v] - sp.n_vertices]
    x[~v] = 0.5 * (P[e[:, 0]] + P[e[:, 1]])
    return x


def rigid_body_modes(asm, is_u):
    """MatNullSpace (orthonormal, on the u split's layout) of the rigid motions restricted to the
    free u dofs: dim translations and dim (dim - 1) / 2 rotations about the mesh's centre."""
    PETSc = asm.PETSc
    glob = is_u.getIndices()
    raw = asm.num.raw_of_global[glob]
    dim = asm.dim
    comp = raw % dim
    x = node_coordinates(asm, raw)
    x -= asm.comm.tompi4py().allreduce(x.sum(axis=0)) / max(1, asm.comm.tompi4py().allreduce(len(x)))
    modes = [(comp == c).astype(float) for c in range(dim)]
    # rotation about axis k: u = e_k x r; 2D (x, z): the one rotation (-z, x)
    if dim == 2:
        modes.append(np.where(comp == 0, -x[:, 1], x[:, 0]))
    else:
        for k in range(3):
            i, j = (k + 1) % 3, (k + 2) % 3
            modes.append(np.where(comp == i, -x[:, j], np.where(comp == j, x[:, i], 0.0)))
    vecs = []
    for m in modes:
        v = PETSc.Vec().createMPI((len(glob), PETSc.DECIDE), comm=asm.comm)
        v.setArray(m)
        vecs.append(v)
    # Gram-Schmidt (MatNullSpace wants orthonormal vectors)
    for i, v in enumerate(vecs):
        for w in vecs[:i]:
            v.axpy(-v.dot(w), w)
        v.normalize()
    return PETSc.NullSpace().create(vectors=vecs, comm=asm.comm)


def set_up_fieldsplit(ksp, asm):
    """Put the splits and the u blocks' near-nullspaces on ``ksp``'s PC (fieldsplit); the solver
    types and tolerances come from the options database (``DEFAULT_OPTIONS`` pushed by the
    caller). Returns the objects to keep alive (index sets, null spaces)."""
    sets = split_index_sets(asm)
    keep = list(sets.values())
    for name, IS in sets.items():
        if name != "psi":
            # PCFIELDSPLIT puts an IS's composed "nearnullspace" on its block's matrix at set-up
            nsp = rigid_body_modes(asm, IS)
            IS.compose("nearnullspace", nsp)
            keep.append(nsp)
    pc = ksp.getPC()
    pc.setType("fieldsplit")
    pc.setFieldSplitIS(*sets.items())
    return keep
