"""Distributed assembly: the owned rows of the residual and Jacobian as PETSc Vec/Mat.

Every rank holds the (replicated) mesh and dof maps, owns the dofs numbered for it by the
partition, and computes all cells touching its owned rows (its cells plus one ghost layer),
keeping only its own rows: assembly never communicates values, one ``setValuesCSR`` per
Jacobian.  The element loops are those of the element family of the spaces (``spaces.dim``,
``spaces.u_degree``; :mod:`kernels.families`): triangles in 2D, tetrahedra in 3D
(:mod:`maepetsc.fem.spaces`), P1 or P2 displacement.
"""
from __future__ import annotations

import numpy as np

from kernels.constants import P_A, P_CHI0, P_GAMMA, P_GR, P_MR, P_MRZ
from kernels.families import family as family_of
from kernels.image import assemble_image_cells, image_energy
from maepetsc.fem.mesh import signed_measures
from maepetsc.fem.partition import partition_cells
from maepetsc.fem.spaces import FOLD_WEIGHT, traction_fold
from maepetsc.fem.sparsity import build_csr, split_blocks
from maepetsc.model.options import Air, MotionModel

BEAM, AIR_EXT, AIR_PAPER = 0, 1, 2


def cell_kinds(region, air: str) -> np.ndarray:
    """Kernel kind of cells of the mesh regions ``region`` (0 beam, 1 air, 2 magnet): a magnet is a
    BEAM cell (its own parameter row; all its u dofs are fixed, so only its magnetic energy acts)."""
    region = np.asarray(region)
    air_kind = AIR_EXT if air == Air.EXTENSION else AIR_PAPER
    return np.where((region == 0) | (region == 2), BEAM, air_kind).astype(np.int32)


class DofNumbering:
    """Global numbering of the free dofs, contiguous per owning rank."""

    def __init__(self, spaces, cell_part, n_ranks, image_part=None):
        n_raw = spaces.fixed.size
        owner = np.full(n_raw, n_ranks, dtype=np.int64)
        nd = spaces.cell_dofs.shape[1]
        np.minimum.at(owner, spaces.cell_dofs.ravel(), np.repeat(cell_part.astype(np.int64), nd))
        if image_part is not None:
            np.minimum.at(owner, spaces.image.cell_dofs.ravel(), np.repeat(image_part.astype(np.int64), 6))
        free = np.flatnonzero(~spaces.fixed)
        order = free[np.argsort(owner[free], kind="stable")]
        self.global_of_raw = np.full(n_raw, -1, dtype=np.int64)
        self.global_of_raw[order] = np.arange(len(order))
        self.owner = owner
        counts = np.bincount(owner[free], minlength=n_ranks)[:n_ranks]
        self.ranges = np.concatenate([[0], np.cumsum(counts)])
        self.n_global = int(len(free))
        self.raw_of_global = order


class Assembler:
    """Residual and Jacobian of model.md on the rows owned by this rank (dimensionless).

    Args:
        mesh: :class:`maepetsc.fem.mesh.Mesh` (SI), replicated on every rank.
        spaces: :class:`maepetsc.fem.spaces.Spaces` of the mesh.
        ell_m: length unit (2a) used to make coordinates dimensionless.
        air: ``"extension"`` (mesh-motion rows in the air) or ``"paper"`` (A W in the air).
        motion_exponent: stiffening exponent p of the mesh-motion operator (stiffness ~ |T|^-p).
        motion_model: ``"linear"`` (the family's ``motion``) or ``"neo-hookean"`` (``motion_nh``,
            ``kernels.motion``).
        family: the :class:`kernels.families.ElementFamily` of the loops (default: the one of
            ``spaces.dim`` and ``spaces.u_degree``; tests pass stand-ins).
    """

    def __init__(self, mesh, spaces, ell_m, comm, PETSc, air=Air.EXTENSION, motion_exponent=1.0,
                 cell_part=None, family=None, motion_model=MotionModel.LINEAR):
        self.u_degree = int(spaces.u_degree)
        self.dim = int(spaces.dim)
        if family is None:
            family = family_of(self.dim, self.u_degree)
        self.nd = int(spaces.cell_dofs.shape[1])   # dofs per cell
        self.nu = self.nd - int(spaces.n_psi_cell)   # u dofs per cell
        if (family.dim, family.nu, family.nd) != (self.dim, self.nu, self.nd):
            raise ValueError(f"element family {family.name} (dim {family.dim}, {family.nu} + {family.n_psi} dofs) "
                             f"does not match the spaces (dim {self.dim}, {self.nu} + {self.nd - self.nu} dofs)")
        self.family = family
        if motion_model == MotionModel.NEO_HOOKEAN and family.motion_nh is None:
            raise ValueError(f"motion_model 'neo-hookean': no such mesh motion for {family.name}")
        self._motion_loop = family.motion_nh if motion_model == MotionModel.NEO_HOOKEAN else family.motion
        self.PETSc = PETSc
        self.comm = comm
        self.mesh, self.spaces, self.air = mesh, spaces, air
        self.motion_exponent = float(motion_exponent)
        rank, size = comm.rank, comm.size
        if cell_part is None:
            cell_part = partition_cells(spaces.cell_facets, comm, PETSc)
        self.cell_part = cell_part
        # Kelvin image cells (psi only, maepetsc.fem.kelvin): few and linear, all on rank 0
        self.image = spaces.image
        self.image_part = None if self.image is None else np.zeros(len(self.image.cell_dofs), dtype=np.int32)
        num = DofNumbering(spaces, cell_part, size, self.image_part)
        self.num = num
        self.rstart, self.rend = int(num.ranges[rank]), int(num.ranges[rank + 1])
        self.n_own, self.N = self.rend - self.rstart, num.n_global

        cd = spaces.cell_dofs
        gd = num.global_of_raw[cd]                                  # (nc, nd) global or -1
        owned = (gd >= self.rstart) & (gd < self.rend)
        local = np.flatnonzero(owned.any(axis=1))                   # own cells + ghost layer
        self.cells = local
        self.own_cell_mask = cell_part[local] == rank
        gd_l = gd[local]
        self.xe = np.ascontiguousarray(mesh.points[mesh.cells[local]] / ell_m)   # (nl, n_vertices, dim)
        region = np.asarray(mesh.region)[local]
        self.kind = cell_kinds(region, air)
        self._own_xe = np.ascontiguousarray(self.xe[self.own_cell_mask])
        self._own_kind = np.ascontiguousarray(self.kind[self.own_cell_mask])
        self.set_cell_rows(np.zeros(mesh.n_cells, dtype=np.int32))

        # which rows come from the energy, which from the mesh motion
        motion = spaces.motion_row[cd[local]]
        own_l = owned[local]
        rows_e = np.where(own_l & ~motion, gd_l - self.rstart, -1)
        blocks = [(rows_e, gd_l)]
        self.motion_cells = np.flatnonzero(region == 1) if air == Air.EXTENSION else np.zeros(0, np.int64)
        if air == Air.EXTENSION:
            mc = self.motion_cells
            nu = self.nu
            rows_m = np.where(own_l[mc, :nu] & motion[mc, :nu], gd_l[mc, :nu] - self.rstart, -1)
            blocks.append((rows_m, gd_l[mc, :nu]))
        if self.image is not None:
            gi = num.global_of_raw[self.image.cell_dofs]
            oi = (gi >= self.rstart) & (gi < self.rend)
            self.image_cells = np.flatnonzero(oi.any(axis=1))
            gi_l = gi[self.image_cells]
            self.rpos_i = np.ascontiguousarray(np.where(oi[self.image_cells], gi_l - self.rstart, -1))
            blocks.append((self.rpos_i, gi_l))
            self.xe_i = np.ascontiguousarray(self.image.xe[self.image_cells] / ell_m)
            self.on_circle_i = np.ascontiguousarray(self.image.on_circle[self.image_cells])
            self.own_image_mask = self.image_part[self.image_cells] == rank
        indptr, indices, pos = build_csr(self.n_own, blocks)
        self.rpos = np.ascontiguousarray(rows_e)
        self.jpos = pos[0]
        if air == Air.EXTENSION:
            self.rpos_m = np.ascontiguousarray(rows_m)
            self.jpos_m = pos[1]
            self.xe_m = np.ascontiguousarray(self.xe[self.motion_cells])
        if self.image is not None:
            self.jpos_i = pos[-1]
        # Row scaling of the mesh-motion equations (changes no Newton iterate, only the
        # residual norm): the kernel's stiffness |T|^(1-p) grad N grad N ~ |T|^(-p) spans orders
        # of magnitude (1e4 in the smallest cells of a 0.125 mm mesh for p = 1); multiplying by
        # T_ref^p (T_ref the area at which it is largest) makes every motion row O(1) or smaller,
        # so neither the residual's round-off floor nor the initial norm that -snes_rtol refers
        # to is set by the motion rows (an interpolated initial guess made the latter 4e2 with the
        # energy rows at 1e-2, and the floor 4e-10 was above -snes_atol).
        self.motion_scale = 1.0
        self._motion_rows = np.zeros(0, dtype=np.int64)
        self._motion_vals = np.zeros(0, dtype=np.int64)
        c_ = mesh.cells[np.asarray(mesh.region) == 1]
        if air == Air.EXTENSION and self.motion_exponent != 0.0 and len(c_):
            areas = np.abs(signed_measures(mesh.points / ell_m, c_))     # 3D: volumes (the motion element's |T|)
            t_ref = areas.min() if self.motion_exponent > 0.0 else areas.max()
            self.motion_scale = float(t_ref ** self.motion_exponent)
            own_raw = num.raw_of_global[self.rstart:self.rend]
            self._motion_rows = np.flatnonzero(spaces.motion_row[own_raw])
            row_of_val = np.repeat(np.arange(self.n_own), np.diff(indptr))
            self._motion_vals = np.flatnonzero(spaces.motion_row[own_raw][row_of_val])
        # P2 + extension air: the first air layer's midside equations folded into the beam's
        self.fold = traction_fold(mesh, spaces, local) if air == Air.EXTENSION else None
        self.nnz_local = len(indices)
        # The matrix shares its value arrays with us (MatCreate[MPI|Seq]AIJWith[Split]Arrays):
        # the element loop writes straight into PETSc's storage, no copy, no setValues.
        # Buffer order: the 'diagonal' block (owned columns) then the off-diagonal block; the
        # element-to-CSR positions are remapped to it in place (split_blocks, one Numba pass).
        positions = ([self.jpos] + ([self.jpos_m] if air == Air.EXTENSION else [])
                     + ([self.jpos_i] if self.image is not None else []))
        perm, self.n_diag, (d_ptr, d_idx), (o_ptr, o_idx) = split_blocks(indptr, indices, self.rstart, self.rend,
                                                                         positions)
        self._motion_vals = perm[self._motion_vals]
        del perm, indices
        it = PETSc.IntType
        self._d_ptr, self._d_idx = d_ptr.astype(it), d_idx.astype(it)
        self._o_ptr, self._o_idx = o_ptr.astype(it), o_idx.astype(it)
        del d_ptr, d_idx, o_ptr, o_idx
        self.values = np.zeros(self.nnz_local)

        # ghost gather: global state -> local values of all dofs of the local cells
        needed = np.unique(gd_l[gd_l >= 0])
        if self.image is not None:
            needed = np.union1d(needed, gi_l[gi_l >= 0])
        self.needed = needed
        slot = np.full(self.N + 1, len(needed), dtype=np.int64)     # last slot holds 0 (Dirichlet, -1)
        slot[needed] = np.arange(len(needed))
        lidx = slot[gd_l]
        if self.image is not None:
            self.lidx_i = slot[gi_l]
        del slot
        self.lidx = lidx
        self._xl = PETSc.Vec().createSeq(len(needed), comm=PETSc.COMM_SELF)
        self._is = PETSc.IS().createGeneral(needed.astype(PETSc.IntType), comm=PETSc.COMM_SELF)
        self._xfull = np.zeros(len(needed) + 1)
        self._scatter = None
        self.params = None
        self.H0 = np.zeros(self.dim)
        self.last_bad = (0, -1)
        self.saturation = None

    @property
    def indptr(self):
        """Row pointer of the owned rows' pattern (see :attr:`indices`), computed on demand."""
        return (self._d_ptr.astype(np.int64) + self._o_ptr)

    @property
    def indices(self):
        """Global columns of the owned rows, row by row, the diagonal block's first (computed on
        demand from the split blocks; the matrix values are stored in a different order)."""
        rows = np.concatenate([np.repeat(np.arange(self.n_own), np.diff(self._d_ptr)),
                               np.repeat(np.arange(self.n_own), np.diff(self._o_ptr))])
        cols = np.concatenate([self._d_idx.astype(np.int64) + self.rstart, self._o_idx.astype(np.int64)])
        return cols[np.argsort(rows, kind="stable")]

    # -- PETSc objects --------------------------------------------------------------
    def create_vec(self):
        v = self.PETSc.Vec().createMPI((self.n_own, self.N), comm=self.comm)
        v.set(0.0)
        return v

    def _aij(self, d, o):
        """An assembled AIJ matrix of this layout on the CSR blocks ``d`` (diagonal, local columns)
        and ``o`` (off-diagonal, global columns; None on one rank), which it uses in place."""
        PETSc = self.PETSc
        size = ((self.n_own, self.N), (self.n_own, self.N))
        A = PETSc.Mat().createAIJWithArrays(size=size, csr=d if o is None else (d, o), comm=self.comm)
        A.setOption(PETSc.Mat.Option.NEW_NONZERO_ALLOCATION_ERR, True)
        A.assemble()
        return A

    def create_mat(self, values=None):
        """The Jacobian matrix, sharing ``self.values`` (one matrix per assembler); with
        ``values`` (length ``nnz_local``, e.g. :meth:`mass_values`) a matrix of the same pattern,
        layout and partition sharing that array instead."""
        values = self.values if values is None else values
        assert values.shape == (self.nnz_local,) and values.dtype == np.float64
        # PETSc only reads the diagonal block's arrays (shared by every matrix, no copy) but
        # renumbers the off-diagonal column indices in place: each matrix gets its own copy
        d = (self._d_ptr, self._d_idx, values[:self.n_diag])
        o = (self._o_ptr.copy(), self._o_idx.copy(), values[self.n_diag:]) if self.comm.size > 1 else None
        A = self._aij(d, o)
        self._shared = getattr(self, "_shared", []) + [(d, o, A)]
        return A

    def create_beam_u_mat(self, values):
        """A matrix of the beam cells' u-u entries alone, with the Jacobian's layout and partition
        (a subset of its pattern): ``values`` (length ``nnz_local``, e.g. :meth:`mass_values` or
        :meth:`elastic_values`, zero elsewhere) restricted to those entries, copied. A product with
        it touches the beam's entries only, not the whole Jacobian's pattern."""
        assert values.shape == (self.nnz_local,) and values.dtype == np.float64
        keep = getattr(self, "_beam_u_keep", None)
        if keep is None:
            keep = np.zeros(self.nnz_local, dtype=bool)
            pos = self._beam_u_positions()[1]
            keep[pos[pos >= 0]] = True
            self._beam_u_keep = keep
        it = self.PETSc.IntType

        def block(ptr, idx, vals, k):
            count = np.concatenate(([0], np.cumsum(k, dtype=np.int64)))
            return (count[ptr].astype(it), np.ascontiguousarray(idx[k]), np.ascontiguousarray(vals[k]))

        d = block(self._d_ptr, self._d_idx, values[:self.n_diag], keep[:self.n_diag])
        o = (block(self._o_ptr, self._o_idx, values[self.n_diag:], keep[self.n_diag:])
             if self.comm.size > 1 else None)
        A = self._aij(d, o)
        A.setAttr("beam_u_csr", (d, o))    # the arrays live as long as the matrix, not the assembler
        return A

    # -- state -----------------------------------------------------------------------
    def set_load(self, params, H0):
        """Dimensionless parameter table (n_rows, N_PARAMS), or one row for every cell (see
        :mod:`maepetsc.model.units`, ``kernels.constants``), and the applied field (2,)."""
        self.params = np.ascontiguousarray(np.atleast_2d(params), dtype=np.float64)
        self.H0 = np.ascontiguousarray(H0, dtype=np.float64)

    def set_saturation(self, law, chi0, Ms):
        """A saturating soft-magnetic law (``kernels.saturation``: law code, dimensionless chi0 and
        Ms) on the beam cells, added to the linear kernels' energy (the family's ``saturation``
        loop and rule: degree 4 on triangles, 5 on tetrahedra)."""
        if self.family.saturation is None:
            raise ValueError(f"saturating laws: no such loop for {self.family.name}")
        if self.saturation is None:
            b = np.flatnonzero(self.kind == BEAM)
            self._sat = (b, np.ascontiguousarray(self.xe[b]), np.ascontiguousarray(self.rpos[b]),
                         np.ascontiguousarray(self.jpos[b]), b[self.own_cell_mask[b]], *self.family.sat_quadrature())
        self.saturation = (int(law), float(chi0), float(Ms))

    def _saturation_terms(self, ue, pe, res, want_jac, energy_only=False):
        b, xe, rpos, jpos, own, w, dN2 = self._sat
        law, chi0, Ms = self.saturation
        if energy_only:
            sel = np.searchsorted(b, own)
            return self.family.saturation(np.ascontiguousarray(xe[sel]), np.ascontiguousarray(ue[own]),
                                          np.ascontiguousarray(pe[own]), law, chi0, Ms, self.H0, w, dN2,
                                          np.full((len(own), self.nd), -1, dtype=np.int64), jpos[:0], res,
                                          self.values, False)
        return self.family.saturation(xe, np.ascontiguousarray(ue[b]), np.ascontiguousarray(pe[b]), law, chi0, Ms,
                                      self.H0, w, dN2, rpos, jpos, res, self.values, want_jac)

    def set_cell_rows(self, cell_row):
        """The row of the parameter table of every mesh cell, (nc,) (default: all 0)."""
        self.prow = np.ascontiguousarray(np.asarray(cell_row)[self.cells], dtype=np.int32)
        self._own_prow = np.ascontiguousarray(self.prow[self.own_cell_mask])

    def gather(self, X):
        """Values of the local cells' dofs: (ue (nl, nu), pe (nl, n_psi)) of the family."""
        if self._scatter is None:
            self._scatter = self.PETSc.Scatter().create(X, self._is, self._xl, None)
        self._scatter.scatter(X, self._xl, addv=self.PETSc.InsertMode.INSERT_VALUES,
                              mode=self.PETSc.ScatterMode.FORWARD)
        self._xfull[:-1] = self._xl.getArray(readonly=True)
        v = self._xfull[self.lidx]
        nu = self.nu
        return np.ascontiguousarray(v[:, :nu]), np.ascontiguousarray(v[:, nu:])

    # -- residual and Jacobian ----------------------------------------------------------
    def evaluate(self, X, want_jac):
        """Owned residual rows (array) and, if ``want_jac``, the CSR values; counts bad cells."""
        ue, pe = self.gather(X)
        res = np.zeros(self.n_own)
        if want_jac:
            self.values[:] = 0.0
        fam = self.family
        _, n_bad, first = fam.assemble(self.xe, ue, pe, self.kind, self.prow, self.params, self.H0, self.rpos,
                                       self.jpos, res, self.values, want_jac, fam.quad_degree, self.fold, FOLD_WEIGHT)
        if self.air == Air.EXTENSION:
            um = np.ascontiguousarray(ue[self.motion_cells])
            n_bad += self._motion_loop(self.xe_m, um, self.motion_exponent, self.rpos_m, self.jpos_m, res,
                                       self.values, want_jac)
            if self.motion_scale != 1.0:
                res[self._motion_rows] *= self.motion_scale
                if want_jac:
                    self.values[self._motion_vals] *= self.motion_scale
        if self.saturation is not None:
            n_bad += self._saturation_terms(ue, pe, res, want_jac)[1]
        if self.image is not None:
            pi = np.ascontiguousarray(self._xfull[self.lidx_i])
            _, n_bad_i, _ = assemble_image_cells(self.xe_i, pi, self.on_circle_i, self.H0, self.rpos_i,
                                                 self.jpos_i, res, self.values, want_jac)
            n_bad += n_bad_i
        self.last_bad = (n_bad, int(self.cells[first]) if first >= 0 else -1)
        return res, n_bad

    def residual(self, X, F, with_jacobian=False):
        """F = residual at X; with ``with_jacobian`` the matrix values are filled too."""
        res, n_bad = self.evaluate(X, with_jacobian)
        if n_bad:
            res[:] = np.nan       # inadmissible state (J2 <= 0 or failed plane-stress solve)
        F.setArray(res)
        return n_bad

    def jacobian(self, X, J):
        """Fill the matrix from :meth:`create_mat` (its values are ours) and mark it changed."""
        self.evaluate(X, True)
        J.assemble()

    # -- dynamics (modal analysis) ----------------------------------------------------------
    def _beam_u_positions(self):
        """Local beam cells and the positions of their u-u entries, (nb, nu, nu)."""
        beam = np.flatnonzero(self.kind == BEAM)
        nu = self.nu
        return beam, np.ascontiguousarray(self.jpos[beam, :nu, :nu])

    def set_densities(self, rho_rows):
        """Density of every row of the parameter table relative to the beam's reference material
        (the density unit), for :meth:`mass_values`."""
        self.rho_rows = np.asarray(rho_rows, dtype=np.float64)

    def mass_values(self):
        """Values (for :meth:`create_mat`) of the beam's consistent mass matrix, dimensionless:
        density 1 for the reference material (the density unit is the beam's), each region's
        relative density (:meth:`set_densities`), 0 in the air (massless)."""
        beam, jpos = self._beam_u_positions()
        vals = np.zeros(self.nnz_local)
        rho = getattr(self, "rho_rows", None)
        rel = np.ones(len(beam)) if rho is None else np.ascontiguousarray(rho[self.prow[beam]])
        n_bad = self.family.mass(self.xe[beam], rel, self.family.mass_reference, jpos, vals)
        assert n_bad == 0, "degenerate beam cell in the mass matrix"
        return vals

    def elastic_values(self, X):
        """Values (for :meth:`create_mat`) of the beam's elastic tangent d^2/du^2 of ∫_beam W(F)
        at the state X: the u-u block of the beam cells' Hessian without field, remanence,
        susceptibility and gravity (the Kelvin-Voigt damping matrix is tau times it), every region
        with the reference shear modulus: one viscosity eta for all materials gives the damping
        stress eta * rate whatever a region's G, i.e. (eta / G_ref) times this tangent."""
        beam, juu = self._beam_u_positions()
        nb, nu, nd = len(beam), self.nu, self.nd
        jpos = np.full((nb, nd, nd), -1, dtype=np.int64)
        jpos[:, :nu, :nu] = juu
        ue, _ = self.gather(X)
        p = np.array(self.params, dtype=np.float64)
        p[:, [P_CHI0, P_MR, P_MRZ, P_GAMMA, P_A]] = 0.0
        p[:, P_GR] = 1.0
        vals = np.zeros(self.nnz_local)
        fam = self.family
        _, n_bad, _ = fam.assemble(self.xe[beam], np.ascontiguousarray(ue[beam]), np.zeros((nb, fam.n_psi)),
                                   self.kind[beam], np.ascontiguousarray(self.prow[beam]), p, np.zeros(fam.dim),
                                   np.full((nb, nd), -1, dtype=np.int64), jpos, np.zeros(self.n_own), vals, True,
                                   fam.quad_degree, None, FOLD_WEIGHT)
        assert n_bad == 0, "inadmissible beam cell in the elastic tangent"
        return vals

    def energy(self, X):
        """Total energy of the state (dimensionless, per unit width), summed over the ranks."""
        ue, pe = self.gather(X)
        m = self.own_cell_mask                 # each cell counted once: by its owner
        e, _, _ = self.family.energy(self._own_xe, ue[m], pe[m], self._own_kind, self._own_prow, self.params,
                                     self.H0, self.family.quad_degree)
        if self.saturation is not None:
            e += self._saturation_terms(ue, pe, np.zeros(0), False, energy_only=True)[0]
        if self.image is not None:
            mi = self.own_image_mask
            pi = np.ascontiguousarray(self._xfull[self.lidx_i][mi])
            e += image_energy(np.ascontiguousarray(self.xe_i[mi]), pi, np.ascontiguousarray(self.on_circle_i[mi]),
                              self.H0)[0]
        return self.comm.tompi4py().allreduce(e)

    # -- admissibility -----------------------------------------------------------------
    def min_J2_cells(self, ue):
        """Per local cell the smallest det(I + grad u) over the energy's quadrature points (P1: its
        one value; the family's ``min_J``)."""
        return self.family.min_J(self.xe, np.ascontiguousarray(ue), self.family.quad_degree)

    def min_J2_local(self, ue):
        """Smallest in-plane Jacobian det(I + grad u) over the local cells."""
        return float(self.min_J2_cells(ue).min()) if len(ue) else np.inf
