"""One cantilever case: mesh, spaces, assembler and solver, and the load path gravity -> H0.

SI values come in (see :mod:`maepetsc.model.config`), are made dimensionless once
(:mod:`maepetsc.model.units`), and results go out in SI/mm through :mod:`maepetsc.post.quantities`.
"""
from __future__ import annotations

import time

import numpy as np

from kernels.saturation import LAW_NAMES
from maepetsc.model import config as cfgmod
from maepetsc.fem import kelvin as kelvin_mod
from maepetsc.fem import mesh as meshmod
from maepetsc.fem import usermesh
from maepetsc.model import units
from maepetsc.fem.assembly import Assembler
from maepetsc.solve.continuation import ContinuationError, StepControl, follow_path
from maepetsc.solve.newton import NewtonSolver
from maepetsc.fem.spaces import build_spaces

L_M, A_M = 0.06, 0.005


def make_mesh(cfg, comm):
    """Build (rank 0, gmsh) or read the mesh, and broadcast it to every rank."""
    m, err = build_mesh_here(cfg) if comm.rank == 0 else (None, None)
    err = comm.bcast(err, root=0)
    if err:
        raise cfgmod.ConfigError(err)
    return comm.bcast(m, root=0)


def build_mesh_here(cfg):
    """``(mesh, None)`` built (gmsh) or read on this process alone, or ``(None, error message)``."""
    m = None
    err = None
    try:
        kelvin = cfg.get("far_field", "box") == "kelvin"
        if cfg.get("mesh"):
            L_mm, a_mm = cfgmod.beam_mm(cfg)
            m = usermesh.read(cfg["mesh"], cfg.get("mesh_unit"), L_mm * 1e-3, a_mm * 1e-3,
                              check_beam=not cfg.get("rigid"))
        else:
            d_left, d_right, d_z = (b * 1e-3 for b in cfg["box"])
            m = meshmod.cantilever_mesh(L=L_M, a=A_M, d_left=d_left, d_right=d_right, d_z=d_z,
                                        h_beam=cfg["h_beam"] * 1e-3,
                                        h_far=None if cfg.get("h_far") is None else cfg["h_far"] * 1e-3,
                                        outer_radius=kelvin_radius_m(cfg) if kelvin else None)
        meshmod.validate(m)
        beam_v = np.unique(m.cells[m.region == 0])
        # rigid magnetostatics holds every u dof: any body, no clamp needed
        if not cfg.get("rigid") and not (m.points[beam_v, 0] <= 1e-9 * L_M).any():
            raise ValueError("the mesh's beam has no vertex at x <= 0: it does not reach the clamp "
                             "(model.md: the beam is clamped at x = 0)")
        if cfg.get("write_mesh"):
            meshmod.write_mesh(m, cfg["write_mesh"])      # the physical mesh (the image is rebuilt)
        if kelvin:
            m = kelvin_mod.kelvin_mesh(m)
    except (ValueError, OSError) as e:
        err = f"{e}"
    return m, err


def kelvin_radius_m(cfg) -> float:
    """Radius of the Kelvin air disc of a generated mesh (m)."""
    return (cfgmod.KELVIN_RADIUS_MM if cfg.get("radius") is None else cfg["radius"]) * 1e-3


class Cantilever:
    """The case of ``cfg`` (validated config dict) on the communicator of ``PETSc.COMM_WORLD``;
    ``options_prefix`` is its solver's PETSc options prefix (see :class:`NewtonSolver`)."""

    def __init__(self, cfg, PETSc, log=None, mesh=None, cell_part=None, comm=None, options_prefix=""):
        self.cfg = cfg
        self.PETSc = PETSc
        self.comm = comm if comm is not None else PETSc.COMM_WORLD
        self.mpi = self.comm.tompi4py()
        self.log = log or (lambda s: None)
        self.timings = {}
        t0 = time.perf_counter()
        self.mesh = mesh if mesh is not None else make_mesh(cfg, self.mpi)
        self.timings["mesh_s"] = time.perf_counter() - t0
        self.material = cfgmod.material(cfg)
        self.scales = units.scales_for(self.material["G"], A_M)
        air = cfg["air"]
        t0 = time.perf_counter()
        self.spaces = build_spaces(self.mesh, air="paper" if cfg["rigid"] else air,
                                   u_degree=cfg.get("u_degree", 1))
        if cfg.get("far_field", "box") == "kelvin":
            kelvin_mod.add_image_dofs(self.mesh, self.spaces)
        if cfg["rigid"]:
            self.spaces.fixed[:self.spaces.n_u] = True
            self.spaces.motion_row[:] = False
        self.timings["spaces_s"] = time.perf_counter() - t0
        t0 = time.perf_counter()
        self.asm = Assembler(self.mesh, self.spaces, self.scales.ell_m, self.comm, PETSc,
                             air="paper" if cfg["rigid"] else air, motion_exponent=cfg["motion_exponent"],
                             cell_part=cell_part)
        self.timings["distribution_s"] = time.perf_counter() - t0
        self.solver = NewtonSolver(self.asm, prefix=options_prefix)
        self.X = self.asm.create_vec()
        self.gravity_factor = 0.0
        self.H0 = 0.0
        self.set_load(0.0, 0.0)
        t0 = time.perf_counter()
        self.asm.evaluate(self.X, True)    # first call: loads or compiles the Numba kernels
        self.timings["compile_s"] = time.perf_counter() - t0

    @property
    def dofs(self) -> int:
        return self.asm.N

    def set_load(self, gravity_factor: float, H0_A_per_m: float):
        m = self.material
        A = self.cfg["A"] if self.cfg["air"] == "paper" and not self.cfg["rigid"] else 0.0
        p = units.material_vector(self.scales, m["kappa"], m["chi0"], m["Mr"], m["rho"], A)
        p[units.GAMMA] *= gravity_factor if self.cfg["gravity"] else 0.0
        law = m.get("ms_law", "linear")
        if law != "linear":
            # the soft filler's energy moves from the linear kernels (chi0 = 0 there) to the saturation cells
            self.asm.set_saturation(LAW_NAMES.index(law), p[units.CHI0], float(self.scales.field(m["Ms"])))
            p[units.CHI0] = 0.0
        self.asm.set_load(p, np.array([0.0, float(self.scales.field(H0_A_per_m))]))
        self.gravity_factor, self.H0 = gravity_factor, H0_A_per_m
        self.solver.load = (gravity_factor, H0_A_per_m)

    # keys whose change needs a new mesh, new spaces or a new assembler (everything else is
    # material, load or continuation settings, read when used)
    STRUCTURE_KEYS = ("mesh", "h_beam", "h_far", "box", "far_field", "radius", "air", "rigid", "u_degree",
                      "motion_exponent", "ms_law")

    def can_retarget(self, cfg) -> bool:
        return all(cfg.get(k) == self.cfg.get(k) for k in self.STRUCTURE_KEYS)

    def retarget(self, cfg):
        """Reuse this case's mesh, dof maps, assembler and solver for ``cfg`` (other material,
        A, gravity or continuation settings; see ``can_retarget``): back to the unloaded state."""
        if not self.can_retarget(cfg):
            raise ValueError("retarget: the mesh, spaces or air model differ; build a new Cantilever")
        self.cfg = cfg
        self.set_material(cfgmod.material(cfg))
        self.X.set(0.0)
        self.set_load(0.0, 0.0)

    def set_material(self, material: dict):
        """Another material (SI dict of :func:`maepetsc.model.config.material`), same state; it takes
        effect at the next ``set_load``. The dimensionless unknowns scale with G (units.py)."""
        self.material = material
        self.scales = units.scales_for(material["G"], A_M)

    def solve_gravity(self):
        """Stage 1: the beam's weight, H0 = 0 (a no-op without gravity)."""
        n = self.cfg["gravity_steps"]
        ctrl = StepControl(dt_initial=1.0 / n, dt_min=1e-3, dt_max=1.0)
        pts, totals = follow_path(self.solver, self.X, lambda t: self.set_load(t, 0.0), 0.0, [1.0], ctrl,
                                  log=self.log, name="gravity factor")
        for p in pts:
            p.X.destroy()
        return totals

    def follow_H0(self, targets_A_per_m, on_point=None, tangent=None):
        """Stage 2: H0 from the current value through ``targets`` (monotone, one sign), kept states;
        ``tangent``: dX/dH0 at the start (see :meth:`H0_tangent`), else the solver's own."""
        c = self.cfg
        ctrl = StepControl(dt_initial=c["dH0"], dt_min=c["dH0_min"], dt_max=c["dH0_max"])
        g = self.gravity_factor
        return follow_path(self.solver, self.X, lambda h: self.set_load(g, h), self.H0, list(targets_A_per_m),
                           ctrl, on_point=on_point, log=self.log, name="H0 (A/m)", tangent=tangent)

    def H0_tangent(self, out) -> bool:
        """``out`` = dX/dH0 at the current state, converged by the last solve (False if it was not)."""
        g = self.gravity_factor
        return self.solver.tangent(self.X, lambda h: self.set_load(g, h), self.H0, self.cfg["dH0"], out)

    def asm_kind_all(self):
        """Cell kind (0 beam, 1 air extension, 2 air paper) of every mesh cell."""
        from maepetsc.fem.assembly import AIR_EXT, AIR_PAPER, BEAM

        air = AIR_PAPER if (self.cfg["air"] == "paper" or self.cfg["rigid"]) else AIR_EXT
        return np.where(self.mesh.region == 0, BEAM, air).astype(np.int32)

    def destroy(self):
        self.solver.destroy()
        self.X.destroy()


__all__ = ["Cantilever", "ContinuationError", "build_mesh_here", "make_mesh"]
