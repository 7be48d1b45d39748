"""One cantilever case: mesh, spaces, assembler and solver, and its load stages (gravity, H0).

SI values come in (see :mod:`maepetsc.model.config`), are made dimensionless once
(:mod:`maepetsc.model.units`), and results go out in SI/mm through :mod:`maepetsc.solve.quantities`.
"""
from __future__ import annotations

import time

import numpy as np

from kernels.constants import MS_LAW_NAMES, N_PARAMS, N_PARAMS_FULL, P_L1, P_LAW
from maepetsc.fem import kelvin as kelvin_mod
from maepetsc.fem.assembly import Assembler, cell_kinds
from maepetsc.fem.meshing import make_mesh
from maepetsc.fem.mesh import BEAM, MAGNET
from maepetsc.fem.spaces import build_spaces
from maepetsc.model import config as cfgmod, geometry, magnets, regions, units
from maepetsc.model.options import Air, ElasticLaw, FarField, FieldModel, MsLaw
from maepetsc.solve.continuation import ContinuationError, follow_path, StepControl
from maepetsc.solve import linear
from maepetsc.solve.newton import NewtonSolver
from maepetsc.solve.tangent import tangent


class Cantilever:
    """The case of ``cfg`` (a validated :class:`~maepetsc.model.config.SolveConfig`), 2D or 3D, on
    the communicator ``comm`` (default ``PETSc.COMM_WORLD``): mesh, dof maps, assembler, Newton
    solver and the state ``X``; ``options_prefix`` is its solver's PETSc options prefix and
    ``solver_defaults`` its own defaults of PETSc options (without prefix, see :class:`NewtonSolver`).

    ``remanence``: optional function of the reference position, ``f(x_m, z_m) -> (Mr_x, Mr_z)``
    in A/m (arrays of the beam cells' centroids), replacing the config's remanence.
    ``H0_angle`` (degrees) is the field direction of :meth:`set_load`, from the config; a caller
    may set another for a path.
    """

    def __init__(self, cfg, PETSc, log=None, mesh=None, cell_part=None, comm=None, remanence=None,
                 options_prefix="", solver_defaults=None):
        self.dim = cfg.dim
        self.cfg = cfg
        self.beam = cfg.beam
        self.PETSc = PETSc
        self.comm = comm if comm is not None else PETSc.COMM_WORLD
        self.mpi = self.comm.tompi4py()
        self.log = log or (lambda s: None)
        self.timings = {}
        self.H0_angle = cfg.H0_angle
        t0 = time.perf_counter()
        self.mesh = mesh if mesh is not None else make_mesh(cfg.mesh_spec, self.mpi)
        self.timings["mesh_s"] = time.perf_counter() - t0
        self.scales = units.scales_for(cfgmod.material(cfg)["G"], self.beam.a_m)   # ell = 2a: set_material
        air = self.air
        t0 = time.perf_counter()
        self.spaces = build_spaces(self.mesh, air=air, u_degree=cfg.u_degree)
        if cfg.far_field == FarField.KELVIN:
            kelvin_mod.add_image_dofs(self.mesh, self.spaces)
        if cfg.rigid:
            self.spaces.fixed[:self.spaces.n_u] = True
            self.spaces.motion_row[:] = False
        if cfg.field_model == FieldModel.APPLIED:
            # psi = 0 everywhere: H = H0 in beam and air; the air's -mu0/2 J2 |H0|^2 cancels the beam's
            # vacuum part (their current areas add up to the fixed box's), docs/field-model.md
            self.spaces.fixed[self.spaces.n_u:] = True
        self.timings["spaces_s"] = time.perf_counter() - t0
        t0 = time.perf_counter()
        self.asm = Assembler(self.mesh, self.spaces, self.scales.ell_m, self.comm, PETSc, air=air,
                             motion_exponent=cfg.motion_exponent, cell_part=cell_part, motion_model=cfg.motion_model)
        self.timings["distribution_s"] = time.perf_counter() - t0
        m = self.mesh
        # centroids (x, z): the last column is z in 2D and 3D
        self.rows = regions.CellRows(cfg, m.points[m.cells].mean(axis=1)[:, [0, -1]], m.region == BEAM,
                                     group=m.beam_group, group_names=m.group_names, function=remanence)
        self.cell_row = self.rows.cell_row
        mag = m.magnet          # the magnet of each cell, -1 elsewhere
        n_mag = int(mag.max()) + 1 if m.n_cells else 0
        if n_mag > len(cfg.magnet or ()):
            raise ValueError(f"the mesh has {n_mag} magnet(s), the configuration {len(cfg.magnet or ())} "
                             "[[magnet]] table(s)")
        if cfg.magnet:
            # the magnets' rows follow the beam's: row n_rows + k for magnet k
            self.cell_row = np.where(m.region == MAGNET, self.rows.n_rows + mag, self.cell_row)
            self.cell_row = self.cell_row.astype(np.int32)
        self.asm.set_cell_rows(self.cell_row)
        self.set_material(cfgmod.material(cfg))
        self.solver = NewtonSolver(self.asm, prefix=options_prefix,
                                   linear_solver=linear.resolve(cfg.linear_solver, self.asm.N),
                                   defaults=solver_defaults)
        self.solver.meter.log = log           # lines inside long Newton solves (solve/progress.py)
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

    @property
    def air(self) -> Air:
        """The air model the assembler uses: the config's, or the paper's (no motion rows) when
        the body is rigid."""
        return Air.PAPER if self.cfg.rigid else self.cfg.air

    def set_load(self, gravity_factor: float, H0_A_per_m: float):
        """The load (gravity factor in [0, 1], H0 in A/m along :attr:`H0_angle`) and the current
        materials as the kernels' parameter table. The magnets' remanence ramps with the gravity
        factor (stage 1 applies the weight and the magnets together; without gravity, the magnets
        alone); their susceptibility does not."""
        cfg = self.cfg
        A = cfg.A if self.air == Air.PAPER and not cfg.rigid else 0.0
        mats = self.materials
        mi, m0 = self.rows.row_values(mats, cfg.Mr_angle)
        col = {k: np.array([mats[i][k] for i in mi], dtype=float) for k in ("kappa", "chi0", "rho", "G")}
        mags = cfg.magnet
        if mags:
            n = len(mags)
            m0 = np.concatenate([m0, magnets.remanence_A_per_m(mags, gravity_factor)])
            add = {"kappa": self.material["kappa"], "rho": 0.0, "G": self.material["G"]}
            col = {k: np.concatenate([v, np.array([m["chi0"] for m in mags]) if k == "chi0" else np.full(n, add[k])])
                   for k, v in col.items()}
        p = units.param_table(self.scales, col["kappa"], col["chi0"], m0[:, 0], m0[:, 1], col["rho"], col["G"], A)
        p[:, units.GAMMA] *= gravity_factor if cfg.gravity else 0.0
        if any(mats[i]["law"] != ElasticLaw.PENG_LANDEL for i in mi):
            p = self._with_law(p, [mats[i] for i in mi], col)
        law = self.material["ms_law"]
        if law != MsLaw.LINEAR:
            # the soft filler's energy moves from the linear kernels (chi0 = 0 there) to the saturation
            # cells; one soft material (config: no [[region]] with a saturating law)
            self.asm.set_saturation(MS_LAW_NAMES.index(law), float(p[:, units.CHI0].max()),
                                    float(self.scales.field(self.material["Ms"])))
            p[:, units.CHI0] = 0.0
        h = float(self.scales.field(H0_A_per_m))
        # exact components at multiples of 90 degrees (geometry.direction): no -0.0 or 6e-17 terms
        H0 = [h * d if d != 0.0 else 0.0 for d in geometry.direction(self.H0_angle)]
        H0 = np.array([H0[0], 0.0, H0[1]] if self.dim == 3 else H0)     # 3D: in the xz-plane
        self.asm.set_load(p, H0)
        self.asm.set_densities(col["rho"] / self.material["rho"])
        self.gravity_factor, self.H0 = gravity_factor, H0_A_per_m
        self.solver.load = (gravity_factor, H0_A_per_m)

    @staticmethod
    def _with_law(p, row_materials, col):
        """The parameter table with the elastic law's columns (``kernels.constants``: P_LAW, P_L1..)
        on the material rows, each its material's law (the run's or its region's); the magnets' rows
        keep model.md's law (their displacement is fixed). With ``air = paper`` the air's A W shares
        its row's law."""
        full = np.zeros((p.shape[0], N_PARAMS_FULL))
        full[:, :N_PARAMS] = p
        for i, mat in enumerate(row_materials):
            code, vals = cfgmod.law_row(mat, col["G"][i], col["kappa"][i])
            full[i, P_LAW] = code
            full[i, P_L1:P_L1 + len(vals)] = vals
        return full

    # keys whose change needs a new mesh, new spaces or a new assembler (everything else is
    # material, load or continuation settings, read when used)
    STRUCTURE_KEYS = ("mesh", "h_beam", "h_far", "box", "far_field", "radius", "air", "rigid", "u_degree",
                      "motion_exponent", "motion_model", "ms_law", "length", "thickness", "remanence", "region",
                      "magnet", "dim", "width", "corner_radius", "symmetry", "field_model")

    def can_retarget(self, cfg) -> bool:
        return all(cfg[k] == self.cfg[k] for k in self.STRUCTURE_KEYS)

    def retarget(self, cfg):
        """Reuse this case's mesh, dof maps, assembler and solver for ``cfg`` (other material,
        A, gravity or continuation settings; see ``can_retarget``): back to the unloaded state."""
        if not self.can_retarget(cfg):
            raise ValueError("retarget: the mesh, spaces or air model differ; build a new Cantilever")
        self.cfg = cfg
        self.H0_angle = cfg.H0_angle
        self.set_material(cfgmod.material(cfg))
        self.X.set(0.0)
        self.set_load(0.0, 0.0)

    def set_material(self, material: dict):
        """Another material (SI dict of :func:`maepetsc.model.config.material`), same state; it takes
        effect at the next ``set_load``. The dimensionless unknowns scale with G (units.py)."""
        self.material = material
        self.materials = [material] + [regions.region_material(material, r) for r in self.cfg.region or ()]
        self.scales = units.scales_for(material["G"], self.beam.a_m)

    def solve_gravity(self):
        """Stage 1: the beam's weight and the magnets' remanence, H0 = 0 (a no-op without either)."""
        ctrl = StepControl(dt_initial=1.0 / self.cfg.gravity_steps, dt_min=1e-3, dt_max=1.0)
        name = "load factor (gravity and magnets)" if self.cfg.magnet else "gravity factor"
        pts, totals = follow_path(self.solver, self.X, lambda t: self.set_load(t, 0.0), 0.0, [1.0], ctrl,
                                  log=self.log, name=name)
        for p in pts:
            p.X.destroy()
        return totals

    def follow_H0(self, targets_A_per_m, on_point=None, tangent=None, on_step=None):
        """Stage 2: H0 from the current value through ``targets`` (monotone, one sign), kept states;
        ``tangent``: dX/dH0 at the start (see :meth:`H0_tangent`), else the solver's own;
        ``on_step(H0, X, iterations)`` after every accepted step."""
        c = self.cfg
        ctrl = StepControl(dt_initial=c.dH0, dt_min=c.dH0_min, dt_max=c.dH0_max)
        g = self.gravity_factor
        return follow_path(self.solver, self.X, lambda h: self.set_load(g, h), self.H0, list(targets_A_per_m),
                           ctrl, on_point=on_point, log=self.log, name="H0 (A/m)", tangent=tangent,
                           on_step=on_step)

    def H0_tangent(self, out) -> bool:
        """``out`` = dX/dH0 at the current state, converged by the last solve (False if it was not)."""
        g = self.gravity_factor
        return tangent(self.solver, self.X, lambda h: self.set_load(g, h), self.H0, self.cfg.dH0, out)

    def asm_kind_all(self):
        """Cell kind (0 beam and magnets, 1 air extension, 2 air paper) of every mesh cell."""
        return cell_kinds(self.mesh.region, self.air)

    def destroy(self):
        self.solver.destroy()
        self.X.destroy()


__all__ = ["Cantilever", "ContinuationError"]
