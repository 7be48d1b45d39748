"""One cantilever case: mesh, spaces, assembler and solver, and the load path gravity -> H0.

SI values come in (see :mod:`maepetsc.model.config`), are made dimensionless once
(:mod:`maepetsc.model.units`), and results go out in SI/mm through :mod:`maepetsc.post.quantities`.
"""
from __future__ import annotations

import time

import numpy as np

from maepetsc.model import config as cfgmod
from maepetsc.fem import mesh as meshmod
from maepetsc.model import geometry, regions, units
from maepetsc.fem.assembly import Assembler
from maepetsc.solve.continuation import ContinuationError, StepControl, follow_path
from maepetsc.solve.newton import NewtonSolver
from maepetsc.fem.spaces import build_spaces


def two_level(cfg) -> bool:
    """Whether ``cfg`` is solved by the two-level scheme: the load path with P1 displacement
    on the ``path_h_beam`` mesh, then Newton on the real mesh (extension air, generated mesh;
    the real mesh finer, or the same size with P2 displacement)."""
    return (cfg["air"] == "extension" and not cfg["rigid"] and not cfg.get("mesh")
            and cfg["path_h_beam"] > 0
            and (cfg["path_h_beam"] > cfg["h_beam"]
                 or (cfg.get("u_degree", 1) == 2 and cfg["path_h_beam"] >= cfg["h_beam"])))


def make_mesh(cfg, comm):
    """Build (rank 0, gmsh) or read the mesh, and broadcast it to every rank."""
    m, err = _build_mesh(cfg) if comm.rank == 0 else (None, None)
    err = comm.bcast(err, root=0)
    if err:
        raise cfgmod.ConfigError(err)
    return comm.bcast(m, root=0)


def _build_mesh(cfg):
    """``(mesh, None)`` built (gmsh) or read on this process alone, or ``(None, error message)``."""
    m = None
    err = None
    try:
        beam = geometry.beam_of(cfg)
        if cfg.get("mesh"):
            m = meshmod.read_mesh(cfg["mesh"])
            regions.check_groups(cfg.get("region"), m.group_names, cfg["mesh"])
        else:
            d_left, d_right, d_z = (b * 1e-3 for b in cfg["box"])
            m = meshmod.cantilever_mesh(L=beam.L_m, a=beam.a_m, d_left=d_left, d_right=d_right, d_z=d_z,
                                        h_beam=cfg["h_beam"] * 1e-3,
                                        h_far=None if cfg.get("h_far") is None else cfg["h_far"] * 1e-3,
                                        x_lines=[x * 1e-3 for x in beam.x_lines_mm],
                                        z_lines=[z * 1e-3 for z in beam.z_lines_mm])
        meshmod.validate(m)
        beam_v = np.unique(m.cells[m.region == 0])
        if not (m.points[beam_v, 0] <= 1e-9 * beam.L_m).any():
            raise ValueError("the mesh's beam has no vertex at x <= 0: it does not reach the clamp "
                             "(model.md: the beam is clamped at x = 0)")
        if cfg.get("write_mesh"):
            meshmod.write_mesh(m, cfg["write_mesh"])
    except (ValueError, OSError) as e:
        err = f"{e}"
    return m, err


class Cantilever:
    """The case of ``cfg`` (validated config dict) on the communicator of ``PETSc.COMM_WORLD``.

    ``remanence``: optional function of the reference position, ``f(x_m, z_m) -> (Mr_x, Mr_z)``
    in A/m (arrays of the beam cells' centroids), replacing the config's remanence.
    """

    def __init__(self, cfg, PETSc, log=None, mesh=None, cell_part=None, comm=None, remanence=None):
        self.cfg = cfg
        self.beam = geometry.beam_of(cfg)
        self.PETSc = PETSc
        self.comm = comm if comm is not None else PETSc.COMM_WORLD
        self.mpi = self.comm.tompi4py()
        self.log = log or (lambda s: None)
        self.timings = {}
        t0 = time.perf_counter()
        self.mesh = mesh if mesh is not None else make_mesh(cfg, self.mpi)
        self.timings["mesh_s"] = time.perf_counter() - t0
        self.scales = units.scales_for(cfgmod.material(cfg)["G"], self.beam.a_m)   # ell = 2a: set_material
        air = cfg["air"]
        t0 = time.perf_counter()
        self.spaces = build_spaces(self.mesh, air="paper" if cfg["rigid"] else air,
                                   u_degree=cfg.get("u_degree", 1))
        if cfg["rigid"]:
            self.spaces.fixed[:self.spaces.n_u] = True
            self.spaces.motion_row[:] = False
        self.timings["spaces_s"] = time.perf_counter() - t0
        t0 = time.perf_counter()
        self.asm = Assembler(self.mesh, self.spaces, self.scales.ell_m, self.comm, PETSc,
                             air="paper" if cfg["rigid"] else air, motion_exponent=cfg["motion_exponent"],
                             cell_part=cell_part)
        self.timings["distribution_s"] = time.perf_counter() - t0
        m = self.mesh
        self.rows = regions.CellRows(cfg, m.points[m.cells].mean(axis=1), m.region == meshmod.BEAM,
                                     group=getattr(m, "beam_group", None), group_names=getattr(m, "group_names", None),
                                     function=remanence)
        self.cell_row = self.rows.cell_row
        self.asm.set_cell_rows(self.cell_row)
        self.set_material(cfgmod.material(cfg))
        self.solver = NewtonSolver(self.asm)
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
        """The load (gravity factor in [0, 1], H0 in A/m along ``H0_angle``) and the current
        materials as the kernels' parameter table."""
        A = self.cfg["A"] if self.cfg["air"] == "paper" and not self.cfg["rigid"] else 0.0
        mats = self.materials
        mi, m0 = self.rows.row_values(mats, self.cfg.get("Mr_angle", 0.0))
        col = {k: np.array([mats[i][k] for i in mi], dtype=float) for k in ("kappa", "chi0", "rho", "G")}
        p = units.param_table(self.scales, col["kappa"], col["chi0"], m0[:, 0], m0[:, 1], col["rho"], col["G"], A)
        p[:, units.GAMMA] *= gravity_factor if self.cfg["gravity"] else 0.0
        h = float(self.scales.field(H0_A_per_m))
        # exact components at multiples of 90 degrees (geometry.direction): no -0.0 or 6e-17 terms
        H0 = np.array([h * d if d != 0.0 else 0.0 for d in geometry.direction(self.cfg.get("H0_angle", 90.0))])
        self.asm.set_load(p, H0)
        self.gravity_factor, self.H0 = gravity_factor, H0_A_per_m
        self.solver.load = (gravity_factor, H0_A_per_m)

    # keys whose change needs a new mesh, new spaces or a new assembler (everything else is
    # material, load or continuation settings, read when used)
    STRUCTURE_KEYS = ("mesh", "h_beam", "h_far", "box", "air", "rigid", "u_degree", "motion_exponent",
                      "length", "thickness", "remanence", "region")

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
        self.materials = [material] + [regions.region_material(material, r) for r in self.cfg.get("region") or ()]
        self.scales = units.scales_for(material["G"], self.beam.a_m)

    def solve_gravity(self):
        """Stage 1: the beam's weight, H0 = 0 (a no-op without gravity)."""
        n = self.cfg["gravity_steps"]
        ctrl = StepControl(dt_initial=1.0 / n, dt_min=1e-3, dt_max=1.0)
        pts, totals = follow_path(self.solver, self.X, lambda t: self.set_load(t, 0.0), 0.0, [1.0], ctrl,
                                  log=self.log, name="gravity factor")
        for p in pts:
            p.X.destroy()
        return totals

    def follow_H0(self, targets_A_per_m, on_point=None, on_step=None):
        """Stage 2: H0 from the current value through ``targets`` (monotone, one sign), kept states;
        ``on_step(H0, X, iterations)`` after every accepted step."""
        c = self.cfg
        ctrl = StepControl(dt_initial=c["dH0"], dt_min=c["dH0_min"], dt_max=c["dH0_max"])
        g = self.gravity_factor
        return follow_path(self.solver, self.X, lambda h: self.set_load(g, h), self.H0, list(targets_A_per_m),
                           ctrl, on_point=on_point, log=self.log, name="H0 (A/m)", on_step=on_step)

    def asm_kind_all(self):
        """Cell kind (0 beam, 1 air extension, 2 air paper) of every mesh cell."""
        from maepetsc.fem.assembly import AIR_EXT, AIR_PAPER, BEAM

        air = AIR_PAPER if (self.cfg["air"] == "paper" or self.cfg["rigid"]) else AIR_EXT
        return np.where(self.mesh.region == 0, BEAM, air).astype(np.int32)

    def destroy(self):
        self.solver.destroy()
        self.X.destroy()


__all__ = ["Cantilever", "ContinuationError", "make_mesh"]


def coarse_path_states(cfg, PETSc, targets, log=None, comm=None):
    """Follow gravity and the H0 paths (one per sign) on the coarser mesh h_beam = cfg['path_h_beam'].

    Returns ``(states, info)``: ``states[H0] = (mesh, raw_state, n_vertices)`` for every target
    (initial guesses for :func:`correct_at`) and ``info[H0]`` with the coarse tip (mm), the
    load steps and Newton iterations from the unloaded state; raises ContinuationError if a
    coarse path stops.
    """
    from maepetsc.post import quantities

    # P1 on the coarse mesh: only a starting point (and, in the study, the paper model's mesh)
    c = dict(cfg, h_beam=cfg["path_h_beam"], u_degree=1, json=None, output=None, write_mesh=None, mesh=None)
    case = Cantilever(c, PETSc, log=log, comm=comm)
    states, info = {}, {}
    tip = quantities.tip_vertex(case.mesh, case.beam)
    g_steps = g_its = 0

    def record(H0, X, steps, its):
        raw = quantities.gather_raw(case, X)
        states[H0] = (case.mesh, raw, case.spaces.n_vertices)
        u = quantities.displacement_m(case, raw)
        info[H0] = {"tip_ux_mm": float(u[tip, 0] * 1e3), "tip_uz_mm": float(u[tip, 1] * 1e3),
                    "load_steps": steps, "newton_iterations": its, "h_beam_mm": c["h_beam"],
                    "u_degree": 1}

    if c["gravity"]:
        g_steps, g_its, _ = case.solve_gravity()
    if 0.0 in targets:
        record(0.0, case.X, g_steps, g_its)
    for sign in (-1.0, 1.0):
        path = sorted([h for h in targets if h * sign > 0], key=abs)
        if not path:
            continue
        X0 = case.X.copy()
        h0 = case.H0

        def keep(pt):
            record(pt.t, pt.X, g_steps + pt.steps, g_its + pt.iterations)
            pt.X.destroy()

        case.follow_H0(path, on_point=keep)
        X0.copy(case.X)                    # back to the gravity state for the other sign
        case.set_load(case.gravity_factor, h0)
        X0.destroy()
    case.destroy()
    return states, info


def correct_at(case, state, H0, prev_state=None) -> tuple[bool, int, str]:
    """Newton on ``case`` at (full gravity, H0) from ``state`` interpolated onto its mesh.

    With ``prev_state`` (the coarse state of a field at which ``case.X`` is converged) the
    initial guess is ``case.X`` plus the interpolated coarse increment, X + I(state) -
    I(prev_state): the coarse mesh's discretisation error largely cancels in the increment
    (measured, sample 4 fitted, -20 kA/m from the 0 kA/m state: 3 Newton iterations instead
    of 4). On success ``case.X`` holds the solution; on failure it is unchanged.
    """
    t0 = time.perf_counter()
    Y = _interpolated(case, state)
    if prev_state is not None:
        Yp = _interpolated(case, prev_state)
        Y.axpy(-1.0, Yp)
        Y.axpy(1.0, case.X)
        Yp.destroy()
    case.timings["transfer_s"] = case.timings.get("transfer_s", 0.0) + time.perf_counter() - t0
    g_old, h_old = case.gravity_factor, case.H0
    case.set_load(1.0 if case.cfg["gravity"] else 0.0, H0)
    ok, its, reason = case.solver.solve(Y)
    if ok:
        Y.copy(case.X)
    else:
        case.set_load(g_old, h_old)
    Y.destroy()
    return ok, its, reason


def _interpolated(case, state):
    """A new Vec of ``case`` holding the coarse ``state`` (mesh, raw, n_vertices) interpolated."""
    from maepetsc.fem.transfer import interpolate_raw, set_state_from_raw

    src_mesh, src_raw, src_nv = state
    Y = case.X.duplicate()
    set_state_from_raw(case, interpolate_raw(src_mesh, src_raw, src_nv, case.mesh, case.spaces), vec=Y)
    return Y


# Two-level solve on more than one rank with a large real mesh: rank 0 builds the real mesh
# (gmsh, one process) while the last rank follows the coarse load path alone, instead of one
# after the other. Worth it when the real mesh takes longer to build than the coarse path
# gains from the second rank (0.6-0.9 s at path_h_beam = 0.5 mm). Measured on 2 ranks
# (bench scaling): 1e6 dofs (h_beam 0.045 mm: gmsh 2.1 s, coarse path 1.8 s alone / 1.25 s on
# 2 ranks) 15.9 -> 14.6-15.4 s; at h_beam 0.1 mm (mesh 0.5-0.65 s) it lost (coarse path
# 3.55 s instead of ~2.5 s under load), hence the overlap from h_beam 0.07 mm down only.
OVERLAP_H_BEAM_MM = 0.07


def overlaps_mesh_and_coarse_path(cfg, size: int) -> bool:
    """Whether :func:`mesh_and_coarse_path` applies to this two-level case on ``size`` ranks."""
    return size > 1 and not cfg.get("mesh") and cfg["h_beam"] <= OVERLAP_H_BEAM_MM


def mesh_and_coarse_path(cfg, PETSc, stage_name="coarse load path"):
    """The real mesh (built on rank 0) and the coarse path's states (on the last rank), at once.

    Collective on ``PETSc.COMM_WORLD``. Returns a dict: ``mesh`` (every rank), ``mesh_s`` (the
    build on rank 0), ``states`` (as :func:`coarse_path_states`, or None if the coarse path
    stopped, then ``reason`` says why), ``coarse_s`` and ``stage_id`` (the PETSc log stage of
    the coarse path, registered on every rank). Raises ConfigError for an invalid mesh.
    """
    comm = PETSc.COMM_WORLD.tompi4py()
    last = comm.size - 1
    stage = PETSc.Log.Stage(stage_name)
    m = err = states = reason = None
    mesh_s = coarse_s = 0.0
    if comm.rank == 0:
        t = time.perf_counter()
        m, err = _build_mesh(cfg)
        mesh_s = time.perf_counter() - t
    if comm.rank == last:
        t = time.perf_counter()
        stage.push()
        try:
            states, _ = coarse_path_states(cfg, PETSc, [cfg["H0"]], comm=PETSc.COMM_SELF)
        except ContinuationError as e:
            reason = f"the coarse load path stopped ({e})"
        finally:
            stage.pop()
        coarse_s = time.perf_counter() - t
    err = comm.bcast(err, root=0)
    if err:
        raise cfgmod.ConfigError(err)
    m, mesh_s = comm.bcast((m, mesh_s), root=0)
    states, reason, coarse_s = comm.bcast((states, reason, coarse_s), root=last)
    return {"mesh": m, "mesh_s": mesh_s, "states": states, "reason": reason, "coarse_s": coarse_s,
            "stage_id": stage.id}
