"""The mesh of a case from its :class:`~maepetsc.model.meshspec.MeshSpec`: generated (gmsh) or
read from a file, 2D (with the Kelvin image disc of the exact far field) or 3D, checked, and
shared by every rank.
"""
from __future__ import annotations

import numpy as np

from maepetsc.fem import generate2d, generate3d, kelvin, meshio_io, usermesh
from maepetsc.fem.mesh import BEAM
from maepetsc.fem.validate import validate
from maepetsc.model import regions
from maepetsc.model.config import ConfigError
from maepetsc.model.meshspec import MeshSpec


def make_mesh(spec: MeshSpec, comm):
    """Build (rank 0) or read the mesh and broadcast it to every rank of the mpi4py ``comm``;
    ConfigError (one line, raised on every rank alike) if it cannot be built or does not fit."""
    m, err = build_mesh(spec) if comm.rank == 0 else (None, None)
    err = comm.bcast(err, root=0)
    if err:
        raise ConfigError(err)
    return comm.bcast(m, root=0)


def build_mesh(spec: MeshSpec):
    """``(mesh, None)`` built or read on this process alone, or ``(None, error message)``."""
    try:
        m = _build3d(spec) if spec.dim == 3 else _build2d(spec)
    except (ValueError, OSError) as e:
        return None, f"{e}"
    return m, None


def _build2d(spec: MeshSpec):
    beam = spec.beam
    if spec.file:
        m = usermesh.read(spec.file, spec.file_unit, beam.L_m, beam.a_m, check_beam=spec.check_beam,
                          magnet_groups=spec.magnet_groups)
        regions.check_group_names(spec.region_groups, m.group_names, spec.file)
    else:
        d_left, d_right, d_z = (None,) * 3 if spec.kelvin else spec.box_m
        m = generate2d.cantilever_mesh(L=beam.L_m, a=beam.a_m, d_left=d_left, d_right=d_right, d_z=d_z,
                                       h_beam=spec.h_beam_m, h_far=spec.h_far_m, outer_radius=spec.kelvin_radius_m,
                                       x_lines=[x * 1e-3 for x in beam.x_lines_mm],
                                       z_lines=[z * 1e-3 for z in beam.z_lines_mm], magnets=list(spec.magnets_m))
    validate(m)
    beam_v = np.unique(m.cells[m.region == BEAM])
    if spec.check_beam and not (m.points[beam_v, 0] <= 1e-9 * beam.L_m).any():
        raise ValueError("the mesh's beam has no vertex at x <= 0: it does not reach the clamp "
                         "(model.md: the beam is clamped at x = 0)")
    if spec.write_to:
        meshio_io.write_mesh(m, spec.write_to)      # the physical mesh (the image is rebuilt)
    return kelvin.kelvin_mesh(m) if spec.kelvin else m


def _build3d(spec: MeshSpec):
    """First order: the kernels' cells are affine."""
    beam = spec.beam
    if spec.file:
        m = usermesh.read(spec.file, spec.file_unit, beam.L_m, beam.a_m, spec.width_m, check_beam=spec.check_beam,
                          dim=3)
    else:
        d_left, d_right, d_z = spec.box_m
        m = generate3d.cantilever_mesh3d(L=beam.L_m, a=beam.a_m, b=spec.width_m, corner_radius=spec.corner_radius_m,
                                         d_left=d_left, d_right=d_right, d_z=d_z, h_beam=spec.h_beam_m,
                                         h_far=spec.h_far_m, symmetry=spec.symmetry, order=1,
                                         x_lines=[x * 1e-3 for x in beam.x_lines_mm],
                                         z_lines=[z * 1e-3 for z in beam.z_lines_mm],
                                         magnets=[(*r, w) for r, w in zip(spec.magnets_m, spec.magnet_widths_m)])
        validate(m)
    if spec.write_to:
        meshio_io.write_mesh(m, spec.write_to)
    return m
