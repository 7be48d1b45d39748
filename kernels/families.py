"""Element families: one record per (dimension, displacement degree) with its batched loops.

A family is one kernels file of loops (``kernels.loops`` "tri-P1", ``kernels.loops_p2``
"tri-P2", ``kernels.loops_tet`` "tet-P1" and "tet-P2") and one entry of ``FAMILIES``; the
assembly and the post-processing take a family (``family(dim, u_degree)``) and call its loops,
which have one call signature across families. The element vectors, dof orders and bad-cell
causes of each family are in the docstring of its kernels file.

The loops' contract
-------------------
Single-threaded (MPI ranks are the parallelism), ``@njit(cache=True)``, one compiled call per
assembly and no Python per cell. Everything dimensionless (``kernels.constants``).

- ``xe`` (ne, n_vertices, dim) float64: reference vertex coordinates, positively oriented
  (counter-clockwise triangles, det > 0 tets; else the cell is bad);
- ``ue`` (ne, nu), ``pe`` (ne, n_psi) float64: the cells' displacement and potential dofs;
- ``kind`` (ne,) int32: 0 beam, 1 air (magnetic only; the rows of air nodes come from ``motion``),
  2 air paper (A W + magnetic); ``prow`` (ne,) int32: each cell's row of ``params`` (n_rows,
  N_PARAMS) float64, a table of materials and remanence vectors; ``H0`` (dim,) float64;
- ``rpos`` (ne, n) int64: the position in ``res`` of each element row, ``jpos`` (ne, n, n) int64:
  the position in ``jac`` (CSR values) of each (row, column); ``-1`` drops that entry. n = nd for
  the energy cells, nu for motion and mass;
- ``res``, ``jac`` float64: contributions are ADDED (the caller zeroes); with ``want_jac`` False
  the Jacobian is neither computed nor touched;
- ``degree``: the quadrature degree of the energy (``quad_degree`` is the default; families
  that integrate exactly without a rule ignore it); ``fold`` (ne, edges per cell) int64 or None
  and ``fold_weight``: the P2 traction fold (``maepetsc.fem.spaces.traction_fold``, the rows of a
  midside node added, times ``fold_weight``, to those of a vertex); P1 families ignore both;
- a bad cell (a kernel status other than OK — inadmissible det F, failed constitutive solve,
  non-finite input or result, bad reference geometry — or a NaN or inf in its residual,
  ``kernels.scatter.check_cell``) adds nothing to ``res``/``jac`` and is counted; the energy
  loops return ``(energy, n_bad, first_bad)``: the cells' total energy (``+inf`` if any cell is
  bad), the number of bad cells and the index of the first (-1 if none).

Loops of a family (attributes of ``ElementFamily``):

- ``assemble(xe, ue, pe, kind, prow, params, H0, rpos, jpos, res, jac, want_jac, degree, fold,
  fold_weight) -> (energy, n_bad, first_bad)``: energy, residual and (``want_jac``) Jacobian;
- ``energy(xe, ue, pe, kind, prow, params, H0, degree) -> (energy, n_bad, first_bad)``: energy
  only (line searches);
- ``motion(xe, ue, p_exp, rpos, jpos, res, jac, want_jac) -> n_bad``: the linear mesh motion of
  the extension air (u rows only; ``p_exp`` the stiffening exponent); ``motion_nh``, same
  signature: the neo-Hookean motion (``kernels.motion``, ``kernels.motion_tet``), None where it does not exist;
- ``fields(xe, ue, pe, kind, prow, params, H0) -> CellFields``: centroid fields;
- ``mass(xe, rho, mass_reference, jpos, jac) -> n_bad``: the consistent mass matrix, rho (ne,)
  per cell (cells with rho 0 skipped); ``mass_reference`` (nb, nb) the reference ∫ N_a N_b;
- ``min_J(xe, ue, degree) -> (ne,)``: the smallest det F of each cell over the energy's
  quadrature points (P1: its one value), NaN for a bad reference cell;
- ``saturation(xe, ue, pe, law, chi0, Ms, H0, pts_w, dN2ref, rpos, jpos, res, jac, want_jac) ->
  (energy, n_bad, first_bad)``: the saturating soft-magnetic law (``kernels.saturation``,
  ``kernels.saturation_tet``; ``pts_w``, ``dN2ref`` the rule of ``sat_quadrature``), None where it
  does not exist; ``sat_quadrature()`` -> (weights, reference P2 gradients) of its rule.
"""
from dataclasses import dataclass
from typing import Callable, Optional

import numpy as np

from . import loops, loops_p2, loops_tet
from .element_p2 import QUAD_DEGREE_P2
from .element_tet import QUAD_DEGREE_TET, QUAD_DEGREE_TET_P2
from .mass import assemble_mass_cells, mass_reference
from .mass_tet import assemble_mass_cells_tet, mass_reference_tet
from .motion import assemble_motion_cells_nh
from .motion_tet import assemble_motion_cells_nh_tet
from .saturation import assemble_saturation_cells, quadrature as _sat_quadrature
from .saturation_tet import assemble_saturation_cells_tet, quadrature_tet
from .scatter import CellFields  # noqa: F401  (the fields loops' return type)


@dataclass(frozen=True, eq=False)
class ElementFamily:
    """One element type: its sizes and its loops (see the module docstring for the contract)."""
    name: str
    dim: int                # space dimension (2: plane stress, 3)
    u_degree: int           # displacement degree (the potential is P2)
    n_vertices: int         # vertices per cell
    nu: int                 # u dofs per cell
    n_psi: int              # psi dofs per cell
    nd: int                 # dofs per energy cell, nu + n_psi
    quad_degree: int        # default quadrature degree of the energy
    assemble: Callable
    energy: Callable
    motion: Callable
    motion_nh: Optional[Callable]
    fields: Callable
    mass: Callable
    mass_reference: np.ndarray
    min_J: Callable
    saturation: Optional[Callable]
    sat_quadrature: Optional[Callable] = None

    def __post_init__(self):
        if self.nd != self.nu + self.n_psi:
            raise ValueError(f"{self.name}: nd = {self.nd} is not nu + n_psi = {self.nu + self.n_psi}")


def _tri_sat_rule():
    """The triangles' saturation rule: degree 4 (``kernels.saturation.quadrature``)."""
    return _sat_quadrature(4)


def _frozen(a):
    a = np.ascontiguousarray(a)
    a.setflags(write=False)
    return a


FAMILIES = (
    ElementFamily(
        name="tri-P1", dim=2, u_degree=1, n_vertices=3, nu=6, n_psi=6, nd=12, quad_degree=loops.QUAD_DEGREE,
        assemble=loops.assemble_energy_cells, energy=loops.energy_cells, motion=loops.assemble_motion_cells,
        motion_nh=assemble_motion_cells_nh, fields=loops.cell_fields, mass=assemble_mass_cells,
        mass_reference=_frozen(mass_reference(1)), min_J=loops.min_J2_cells, saturation=assemble_saturation_cells,
        sat_quadrature=_tri_sat_rule),
    ElementFamily(
        name="tri-P2", dim=2, u_degree=2, n_vertices=3, nu=12, n_psi=6, nd=18, quad_degree=QUAD_DEGREE_P2,
        assemble=loops_p2.assemble_energy_cells_p2, energy=loops_p2.energy_cells_p2,
        motion=loops_p2.assemble_motion_cells_p2, motion_nh=assemble_motion_cells_nh, fields=loops_p2.cell_fields_p2,
        mass=assemble_mass_cells, mass_reference=_frozen(mass_reference(2)), min_J=loops_p2.min_J2_p2,
        saturation=assemble_saturation_cells, sat_quadrature=_tri_sat_rule),
    ElementFamily(
        name="tet-P1", dim=3, u_degree=1, n_vertices=4, nu=12, n_psi=10, nd=22, quad_degree=QUAD_DEGREE_TET,
        assemble=loops_tet.assemble_energy_cells_tet, energy=loops_tet.energy_cells_tet,
        motion=loops_tet.assemble_motion_cells_tet, motion_nh=assemble_motion_cells_nh_tet, fields=loops_tet.cell_fields_tet,
        mass=assemble_mass_cells_tet, mass_reference=_frozen(mass_reference_tet(1)), min_J=loops_tet.min_J_tet,
        saturation=assemble_saturation_cells_tet, sat_quadrature=quadrature_tet),
    ElementFamily(
        name="tet-P2", dim=3, u_degree=2, n_vertices=4, nu=30, n_psi=10, nd=40, quad_degree=QUAD_DEGREE_TET_P2,
        assemble=loops_tet.assemble_energy_cells_tet_p2, energy=loops_tet.energy_cells_tet_p2,
        motion=loops_tet.assemble_motion_cells_tet_p2, motion_nh=assemble_motion_cells_nh_tet, fields=loops_tet.cell_fields_tet_p2,
        mass=assemble_mass_cells_tet, mass_reference=_frozen(mass_reference_tet(2)), min_J=loops_tet.min_J_tet_p2,
        saturation=assemble_saturation_cells_tet, sat_quadrature=quadrature_tet),
)


def family(dim, u_degree) -> ElementFamily:
    """The family of a space dimension and displacement degree, or ValueError."""
    for f in FAMILIES:
        if (f.dim, f.u_degree) == (dim, u_degree):
            return f
    known = ", ".join(f"{f.name} (dim={f.dim}, u_degree={f.u_degree})" for f in FAMILIES)
    raise ValueError(f"no element family for dim={dim!r}, u_degree={u_degree!r}; known: {known}")
