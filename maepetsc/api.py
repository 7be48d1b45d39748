"""Python API: solve cantilevers from a script or a notebook, with the keys of the command line.

>>> import maepetsc
>>> r = maepetsc.solve(sample=1, H0=20e3, h_beam=1.25, box=[30, 30, 45])     # doctest: +SKIP
>>> r.tip_mm, r.top_surface_mm.shape                                        # doctest: +SKIP
(array([-0.53...,  3.4...]), (61, 2))

:func:`solve` is one case. :class:`Model` keeps the mesh, the assembler and the solver
between solves: ``Model(...).sweep([10e3, 20e3, 40e3])`` follows one load path through the
fields (per sign, from the gravity state), ``sweep(..., H0_angle=45)`` the same at another
field direction on the same mesh. The load path is the command line's
(:mod:`maepetsc.solve.loadpath`, two-level with the default ``path_h_beam``). Keys and units
are those of :mod:`maepetsc.model.config` (SI, mm for lengths); ``remanence`` may be a
function of the reference position, ``f(x_m, z_m) -> (Mr_x, Mr_z)`` in A/m, evaluated at the
beam cells' centroids (the load path is then followed on the model's own mesh). Collective
on the MPI communicator (default: all ranks).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from maepetsc.model import config as cfgmod
from maepetsc.post import output
from maepetsc.solve import quantities
from maepetsc.solve import loadpath, petsc
from maepetsc.solve.problem import Cantilever


@dataclass
class Result:
    """One converged state, SI units and mm (the same quantities as ``solve --json``).

    Attributes:
        H0_A_per_m, H0_angle_deg: the applied field.
        tip_mm: (ux, uz) of the tip mid point (L, 0), mm.
        top_surface_mm: (n, 2) deformed top face z = a/2, [x, z] in mm.
        energy_J_per_m, min_J2: total energy per unit width and the smallest det F.
        point_data: ``u_mm`` (nv, 2), ``psi_A`` (nv,) at the mesh vertices.
        cell_data: centroid fields per cell: ``B_T``, ``H_A_per_m`` (nc, 2), ``E_xx``, ``E_zz``,
            ``E_xz``, ``lambda``, ``J2``, ``region``.
        mesh: the reference mesh (:class:`maepetsc.fem.mesh.Mesh`, metres).
        load_path: the accepted continuation steps on this model's mesh from the gravity state to
            this field (none when reached by Newton from a coarse path's state): dicts
            ``H0_A_per_m``, ``tip_ux_mm``, ``tip_uz_mm``, ``newton_iterations``.
        load_steps, newton_iterations: totals from the unloaded state, gravity and a coarse path
            included (as the study's ``results.csv``; ``solve --json`` counts the real mesh's only).
        config: the validated keys.
    """

    H0_A_per_m: float
    H0_angle_deg: float
    tip_mm: np.ndarray
    top_surface_mm: np.ndarray
    energy_J_per_m: float
    min_J2: float
    point_data: dict
    cell_data: dict
    mesh: object
    load_path: list = field(default_factory=list)
    load_steps: int = 0
    newton_iterations: int = 0
    config: dict = field(default_factory=dict)

    @property
    def tip_ux_mm(self) -> float:
        return float(self.tip_mm[0])

    @property
    def tip_uz_mm(self) -> float:
        return float(self.tip_mm[1])

    @property
    def tip_angle_deg(self) -> float:
        """Slope angle of the deformed top surface at the free end (degrees from +x towards +z)."""
        d = self.top_surface_mm[-1] - self.top_surface_mm[-2]
        return math.degrees(math.atan2(d[1], d[0]))

    def write_vtu(self, path: str) -> None:
        """The fields as a VTU file (mm; warp by ``u_mm`` in ParaView), as ``solve -o`` writes."""
        output.write_fields_vtu(path, self.mesh, self.point_data, self.cell_data)


class Model:
    """A cantilever kept between solves (see the module docstring); close it, or use ``with``."""

    def __init__(self, remanence=None, comm=None, log=None, **keys):
        self.PETSc = petsc.init()
        keys.pop("H0", None)
        self.cfg = cfgmod.validate(keys)
        self.remanence = remanence
        self.log = log
        self.case = Cantilever(self.cfg, self.PETSc, log=log, comm=comm, remanence=remanence)

    def solve(self, H0, H0_angle=None) -> Result:
        """The state at ``H0`` (A/m), from the gravity state, on this model's mesh."""
        return self.sweep([H0], H0_angle)[0]

    def sweep(self, fields, H0_angle=None) -> list:
        """States at every field of ``fields`` (A/m, any order): the load path of the command line
        (:mod:`maepetsc.solve.loadpath`: gravity, then one continuation branch per sign through
        the fields; with the two-level keys, Newton from the coarse path's states, unless the
        remanence is a function). Returns the results in the order of ``fields``."""
        if H0_angle is not None:
            self.cfg = self.cfg.replace(H0_angle=H0_angle)
        c = self.case
        c.cfg = self.cfg                   # H0_angle is read at every set_load
        c.X.set(0.0)
        c.set_load(0.0, 0.0)
        targets = sorted({float(h) for h in fields})
        guesses = None
        if loadpath.two_level(self.cfg, c.mesh) and self.remanence is None:
            guesses = loadpath.coarse_path_states(self.cfg, self.PETSc, targets, comm=c.comm, mesh=c.mesh)
        trail, out = [], {}

        def on_step(h, X, its):
            if trail and trail[-1]["H0_A_per_m"] * h < 0:
                trail.clear()              # the other branch, from the gravity state
            raw = quantities.gather_raw(c, X)
            u = quantities.displacement_m(c, raw)
            v = quantities.tip_vertex(c.mesh, c.beam)
            trail.append({"H0_A_per_m": float(h), "newton_iterations": int(its),
                          "tip_ux_mm": None if v is None else float(u[v, 0] * 1e3),
                          "tip_uz_mm": None if v is None else float(u[v, 1] * 1e3)})

        def on_point(kind, p):
            out[p.H0] = self._result(p, [t for t in trail if t["H0_A_per_m"] * p.H0 > 0
                                         and abs(t["H0_A_per_m"]) <= abs(p.H0)])

        loadpath.run_branches(c, loadpath.branches_of(targets), on_point=on_point, guesses=guesses,
                              on_step=on_step, log=self.log)
        return [out[float(h)] for h in fields]

    def _result(self, p, trail) -> Result:
        c = self.case
        s = quantities.state_summary(c, p.X)
        point, cell = quantities.fields(c, s.raw)
        top = s.top_surface_mm
        nan = float("nan")
        return Result(H0_A_per_m=float(p.H0), H0_angle_deg=self.cfg["H0_angle"],
                      tip_mm=np.array([nan if s.tip_ux_mm is None else s.tip_ux_mm,
                                       nan if s.tip_uz_mm is None else s.tip_uz_mm]),
                      top_surface_mm=None if top is None else np.asarray(top),
                      energy_J_per_m=s.energy_J_per_m, min_J2=s.min_J2, point_data=point, cell_data=cell,
                      mesh=c.mesh, load_path=list(trail), load_steps=p.steps, newton_iterations=p.iterations,
                      config=self.cfg.replace(H0=float(p.H0)))

    def close(self):
        self.case.destroy()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


def solve(remanence=None, comm=None, log=None, **keys) -> Result:
    """One case: gravity, then ``H0`` (key, A/m; default the CLI's) by continuation."""
    H0 = cfgmod.validate(keys)["H0"]
    with Model(remanence=remanence, comm=comm, log=log, **keys) as m:
        return m.solve(H0)
