"""Python API: solve cantilevers from a script or a notebook, with the keys of the command line.

>>> import maepetsc
>>> r = maepetsc.solve(sample=1, H0=20e3, h_beam=1.25, box=[30, 30, 45])     # doctest: +SKIP
>>> r.tip_mm, r.top_surface_mm.shape                                        # doctest: +SKIP
(array([-0.53...,  3.4...]), (61, 2))

:func:`solve` is one case. :class:`Model` keeps the mesh, the assembler, the solver and the
converged states between solves: ``Model(...).sweep([10e3, 20e3, 40e3])`` follows one load
path through the fields (per sign, from the gravity state), and a new ``H0_angle`` restarts
from the gravity state on the same mesh. Keys and units are those of
:mod:`maepetsc.model.config` (SI, mm for lengths); ``remanence`` may be a function of the
reference position, ``f(x_m, z_m) -> (Mr_x, Mr_z)`` in A/m, evaluated at the beam cells'
centroids. The load path is followed on the model's own mesh (no coarse path: choose
``h_beam`` accordingly). Collective on the MPI communicator (default: all ranks).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from maepetsc.model import config as cfgmod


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
        load_path: every accepted continuation step of the solve that reached this state:
            dicts ``H0_A_per_m``, ``tip_ux_mm``, ``tip_uz_mm``, ``newton_iterations``.
        load_steps, newton_iterations: totals from the gravity state (gravity included).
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
        from maepetsc.post import output

        output.write_fields_vtu(path, self.mesh, self.point_data, self.cell_data)


class Model:
    """A cantilever kept between solves (see the module docstring); close it, or use ``with``."""

    def __init__(self, remanence=None, comm=None, log=None, **keys):
        from maepetsc.solve import petsc
        from maepetsc.solve.problem import Cantilever

        PETSc = petsc.init()
        keys.pop("H0", None)
        self.cfg = cfgmod.validate(keys)
        self.case = Cantilever(self.cfg, PETSc, log=log, comm=comm, remanence=remanence)
        self._gravity = None             # (state, steps, iterations) at full gravity, H0 = 0
        self._totals = (0, 0)            # steps and iterations from the gravity state to case.X

    # -- state ------------------------------------------------------------------------
    def _from_gravity(self):
        c = self.case
        if self._gravity is None:
            c.X.set(0.0)
            c.set_load(0.0, 0.0)
            steps, its, _ = c.solve_gravity()
            self._gravity = (c.X.copy(), steps, its)
        X, steps, its = self._gravity
        X.copy(c.X)
        c.set_load(1.0, 0.0)               # solve_gravity ends at the full factor
        self._totals = (steps, its)

    def _set_angle(self, H0_angle):
        if H0_angle is not None and float(H0_angle) != self.case.cfg["H0_angle"]:
            cfg = cfgmod.validate(dict(self.cfg, H0_angle=H0_angle))
            self.cfg = cfg
            self.case.cfg = dict(self.case.cfg, H0_angle=cfg["H0_angle"])
            self._from_gravity()

    # -- solves -----------------------------------------------------------------------
    def solve(self, H0, H0_angle=None) -> Result:
        """The state at ``H0`` (A/m): continued from the current state when H0 is on the same side
        of 0 as it, else from the gravity state."""
        return self.sweep([H0], H0_angle)[0]

    def sweep(self, fields, H0_angle=None) -> list:
        """States at every field of ``fields`` (A/m, any order), one continuation path per sign;
        returns the results in the order of ``fields``."""
        self._set_angle(H0_angle)
        if self._gravity is None:
            self._from_gravity()
        out = {}
        for sign in (-1.0, 1.0):
            path = sorted({float(h) for h in fields if h * sign > 0}, key=abs)
            if not path:
                continue
            if self.case.H0 * sign <= 0 or abs(self.case.H0) > abs(path[0]):
                self._from_gravity()
            out.update(self._follow(path))
        if any(h == 0 for h in fields):
            self._from_gravity()
            out[0.0] = self._result([])
        return [out[float(h)] for h in fields]

    def _follow(self, path) -> dict:
        from maepetsc.post import quantities

        c = self.case
        steps0, its0 = self._totals
        trail, out = [], {}

        def on_step(h, X, its):
            raw = quantities.gather_raw(c, X)
            u = quantities.displacement_m(c, raw)
            v = quantities.tip_vertex(c.mesh, c.beam)
            trail.append({"H0_A_per_m": float(h), "newton_iterations": int(its),
                          "tip_ux_mm": None if v is None else float(u[v, 0] * 1e3),
                          "tip_uz_mm": None if v is None else float(u[v, 1] * 1e3)})

        def on_point(pt):
            self._totals = (steps0 + pt.steps, its0 + pt.iterations)
            out[pt.t] = self._result(list(trail), pt.X)
            pt.X.destroy()

        c.follow_H0(path, on_point=on_point, on_step=on_step)
        return out

    def _result(self, trail, X=None) -> Result:
        from maepetsc.post import quantities

        c = self.case
        s = quantities.state_summary(c, c.X if X is None else X)
        raw = s.pop("_raw")
        point, cell = quantities.fields(c, raw)
        top = s["top_surface_mm"]
        return Result(H0_A_per_m=float(c.H0), H0_angle_deg=c.cfg["H0_angle"],
                      tip_mm=np.array([np.nan if s["tip_ux_mm"] is None else s["tip_ux_mm"],
                                       np.nan if s["tip_uz_mm"] is None else s["tip_uz_mm"]]),
                      top_surface_mm=None if top is None else np.asarray(top),
                      energy_J_per_m=s["energy_J_per_m"], min_J2=s["min_J2"], point_data=point, cell_data=cell,
                      mesh=c.mesh, load_path=trail, load_steps=self._totals[0],
                      newton_iterations=self._totals[1], config=dict(c.cfg, H0=float(c.H0)))

    def close(self):
        if self._gravity is not None:
            self._gravity[0].destroy()
            self._gravity = None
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
