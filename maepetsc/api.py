"""Python API: everything the command line's ``solve``, ``modes`` and ``ringdown`` do, in 2D and
3D, from a script or a notebook, with the keys of the command line.

>>> import maepetsc
>>> r = maepetsc.solve_case(sample=1, H0=20e3, h_beam=1.25, box=[30, 30, 45])  # doctest: +SKIP
>>> r.tip_mm, r.top_surface_mm.shape                                         # doctest: +SKIP
(array([-0.53...,  3.4...]), (61, 2))

:class:`Model` keeps the mesh, the assembler and the solver between solves:
``Model(...).sweep([10e3, 20e3, 40e3])`` follows one load path through the fields (per sign,
from the gravity state), ``solve(H0, H0_angle=45)`` one field in another direction on the same
mesh, ``modes(...)`` and ``ringdown(...)`` the analyses about an equilibrium. The load path is the
command line's (:func:`maepetsc.solve.driver.follow`); every result is a frozen :class:`Result`
whose :meth:`~Result.to_json` is the command line's JSON. Keys and units are those of
:mod:`maepetsc.model.config` (SI, mm for lengths, or values with units: ``"40kA/m"``); ``output``
and ``json`` write the command line's files. ``remanence`` may be a function of the reference
position, ``f(x_m, z_m) -> (Mr_x, Mr_z)`` in A/m, evaluated at the beam cells' centroids (the
load path is then followed on the model's own mesh). Collective on the MPI communicator
(default: all ranks).
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass, field, replace

import numpy as np

from maepetsc.model import config as cfgmod
from maepetsc.model.quantity import Checked      # values of this model's validated keys: not checked again
from maepetsc.post import output, solve_files
from maepetsc.solve import analyses, driver, loadpath, perf, petsc, quantities
from maepetsc.solve.problem import Cantilever
from maepetsc.solve.result import SolveResult

__all__ = ["Model", "Result", "solve_case"]


@dataclass(frozen=True)
class Result:
    """One converged state (SI units and mm): the command line's result (``result``, a
    :class:`~maepetsc.solve.result.SolveResult`; its keys are attributes here too: ``tip_ux_mm``,
    ``energy_J_per_m``, ``load_steps``, ``timings_s``, ...) and the state's fields.

    Attributes:
        H0_angle_deg: the field's direction (degrees from +x towards +z).
        point_data: ``u_mm`` (nv, d), ``psi_A`` (nv,) at the mesh vertices.
        cell_data: centroid fields per cell: ``B_T``, ``H_A_per_m`` (nc, d), strains, ``J2`` or
            ``J``, ``region``.
        mesh: the reference mesh (metres; the JSON's mesh record is ``result.mesh``).
        load_path: the accepted continuation steps on this model's mesh from the gravity state to
            this field (none when reached by Newton from a coarse path's state): dicts
            ``H0_A_per_m``, ``tip_ux_mm``, ``tip_uz_mm``, ``newton_iterations``.
        path_load_steps, path_newton_iterations: totals from the unloaded state, a coarse path
            included (as the study's ``results.csv``; ``load_steps`` counts this mesh's only).
        config: the validated keys (with this result's ``H0`` and ``H0_angle``).
        modes: the modal analysis' modes (:class:`maepetsc.solve.modes.Mode`), after :meth:`Model.modes`.
        ringdown: the ring-down (:class:`maepetsc.solve.ringdown.Ringdown`), after :meth:`Model.ringdown`.
    """

    result: SolveResult
    H0_angle_deg: float
    point_data: dict
    cell_data: dict
    mesh: object
    load_path: list = field(default_factory=list)
    path_load_steps: int = 0
    path_newton_iterations: int = 0
    config: object = None
    modes: list | None = None
    ringdown: object = None

    def __getattr__(self, name):
        # the command line's keys (frozen dataclass: called only for names not found otherwise)
        if name != "result" and name in SolveResult.__dataclass_fields__:
            return getattr(self.result, name)
        raise AttributeError(f"{type(self).__name__!r} object has no attribute {name!r}")

    @property
    def tip_mm(self) -> np.ndarray:
        """(ux, uz) of the tip mid point (L, 0), mm (NaN without one)."""
        r = self.result
        return np.array([math.nan if r.tip_ux_mm is None else r.tip_ux_mm,
                         math.nan if r.tip_uz_mm is None else r.tip_uz_mm])

    @property
    def top_surface_mm(self) -> np.ndarray | None:
        """(n, 2) deformed top face z = a/2 (3D: its centre line), [x, z] in mm."""
        t = self.result.top_surface_mm
        return None if t is None else np.asarray(t)

    @property
    def tip_angle_deg(self) -> float | None:
        """Slope angle of the deformed top surface at the free end (degrees from +x towards +z)."""
        return self.result.tip_angle_deg

    @property
    def frequencies_Hz(self) -> list | None:
        """The modal frequencies after :meth:`Model.modes` (else None)."""
        return None if self.modes is None else [m.f_Hz for m in self.modes]

    def to_json(self) -> dict:
        """The command line's JSON of this result (``solve``/``modes``/``ringdown --json``)."""
        return self.result.to_json()

    def write_vtu(self, path: str) -> None:
        """The fields as a VTU file (mm; warp by ``u_mm`` in ParaView), as ``solve -o`` writes."""
        output.write_fields_vtu(path, self.mesh, self.point_data, self.cell_data)


class Model:
    """A cantilever kept between solves (see the module docstring); close it, or use ``with``.

    ``keys``: the command line's solve keys (``H0`` is the default field of :meth:`solve`,
    :meth:`modes` and :meth:`ringdown`; ``output`` and ``json`` make every solve write the
    command line's files). ``log``: a function taking progress lines (e.g. ``print``).
    """

    def __init__(self, remanence=None, comm=None, log=None, **keys):
        self.PETSc = petsc.init()
        perf.begin(self.PETSc)          # PETSc's event log: the results' solver work and timings
        self.cfg = cfgmod.validate(keys)
        self.remanence = remanence
        self.log = log or (lambda s: None)
        self.case = Cantilever(self.cfg, self.PETSc, log=log, comm=comm, remanence=remanence)

    @property
    def dofs(self) -> int:
        return self.case.dofs

    def solve(self, H0=None, H0_angle=None) -> Result:
        """The state at ``H0`` (A/m, or with a unit; default the model's), from the gravity state,
        with the field at ``H0_angle`` degrees (default the model's) for this call."""
        self._check_output()
        (r,), (sol,) = self._run([self._field(H0)], H0_angle)
        self._write(sol)
        return r

    def sweep(self, fields, H0_angle=None) -> list:
        """States at every field of ``fields`` (a list of A/m or values with units, any order; one
        field alone is a list of one): the load path of the command line (gravity, then one
        continuation branch per sign through the fields; with the two-level keys, Newton from the
        coarse path's states, unless the remanence is a function). Returns the results in the
        order of ``fields``."""
        if isinstance(fields, (int, float, str)) and not isinstance(fields, bool):
            fields = [fields]
        elif isinstance(fields, (bytes, dict)) or not hasattr(fields, "__iter__"):
            raise cfgmod.ConfigError(f"sweep: fields = {fields!r}: expected a field or a list of fields (A/m, or "
                                     "with a unit), e.g. 20e3 or [10e3, '20kA/m']")
        if self.cfg.output or self.cfg.json:
            raise cfgmod.ConfigError("output/json with a sweep: one directory holds one field's files; "
                                     "write each Result yourself (Result.write_vtu, Result.to_json)")
        return self._run(cfgmod.field_list("fields", list(fields), distinct=False), H0_angle)[0]

    def modes(self, H0=None, n_modes: int = 6, eta: float = 0.0, H0_angle=None) -> Result:
        """The equilibrium at ``H0`` and its ``n_modes`` lowest natural frequencies, mode shapes
        and (``eta`` > 0, the Kelvin-Voigt viscosity in Pa s) Q factors (``modes --json``'s keys)."""
        extra = {"n_modes": n_modes, "eta": eta}
        r, sol, mr = self._analysed(H0, H0_angle, n_modes, eta, extra)
        self._write(sol, extra, modal=mr)
        return r

    def ringdown(self, H0=None, eta: float = 0.0, periods: float = 12.0, steps_per_period: int = 40,
                 tip_mm: float = 0.2, H0_angle=None) -> Result:
        """The equilibrium at ``H0``, its first mode, and the free decay after the tip is released
        from ``tip_mm`` (``ringdown --json``'s keys)."""
        extra = {"eta": eta, "periods": periods, "steps_per_period": steps_per_period, "tip_mm": tip_mm}
        r, sol, mr = self._analysed(H0, H0_angle, 1, eta, extra)
        rd = analyses.ringdown(sol, mr, eta, periods, steps_per_period, tip_mm, log=self.log)
        self._write(sol, extra, modal=mr, ringdown=rd)
        return replace(r, result=sol.result, ringdown=rd)

    # -- internals -------------------------------------------------------------------------
    def _field(self, H0) -> float:
        return self.cfg.H0 if H0 is None else cfgmod.field_list("H0", [H0])[0]

    def _check_output(self, extra=None):
        if self.cfg.output or self.cfg.json:
            solve_files.check_targets(self.cfg, self.case.mpi, solve_files.settings_of(self.cfg, extra))

    def _analysed(self, H0, H0_angle, n_modes, eta, extra):
        """The equilibrium at H0 and its modes: (Result, Solution, ModalResult); ``extra``: the
        analysis' keys (checked, and part of the output's settings)."""
        analyses.prepare_modes(self.cfg, dict(extra, n_modes=n_modes))
        analyses.check_mode_count(n_modes)(self.case)
        self._check_output(extra)
        (r,), (sol,) = self._run([self._field(H0)], H0_angle)
        mr = analyses.modes(sol, n_modes, eta, log=self.log)
        return replace(r, result=sol.result, modes=list(mr.modes)), sol, mr

    def _write(self, sol, extra=None, modal=None, ringdown=None):
        """The command line's files of a solution, where the model's keys ask for them."""
        if self.cfg.output or self.cfg.json:
            cfg = self.cfg.replace(H0=Checked(sol.result.H0_A_per_m),
                                   H0_angle=Checked(sol.result.params["H0_angle_deg"]))
            solve_files.write(sol, cfg, solve_files.settings_of(cfg, extra), self.log, modal=modal, ringdown=ringdown)

    def _run(self, fields, H0_angle) -> tuple[list, list]:
        """The load path through ``fields``: their Results and Solutions, in the order of ``fields``."""
        c = self.case
        angle = self.cfg.H0_angle if H0_angle is None else cfgmod.coerce("H0_angle", H0_angle)
        c.H0_angle = angle
        c.X.set(0.0)
        c.set_load(0.0, 0.0)
        targets = sorted({float(h) for h in fields})
        trail, out, sols = [], {}, {}
        t0 = time.perf_counter()
        ev0 = perf.events(self.PETSc, c.mpi)
        path = driver.PathOutcome()

        def on_step(h, X, its):
            if trail and trail[-1]["H0_A_per_m"] * h < 0:
                trail.clear()              # the other branch, from the gravity state
            raw = quantities.gather_raw(c, X)
            u = quantities.displacement_m(c, raw)
            v = quantities.tip_vertex(c.mesh, c.beam)
            trail.append({"H0_A_per_m": float(h), "newton_iterations": int(its),
                          "tip_ux_mm": None if v is None else float(u[v, 0] * 1e3),
                          "tip_uz_mm": None if v is None else float(u[v, -1] * 1e3)})

        def on_point(kind, p):
            sol = driver.result_of(c, path, t0, ev0, point=p)
            sols[p.H0] = sol
            point, cell = quantities.fields(c, sol.raw)
            steps = [t for t in trail if t["H0_A_per_m"] * p.H0 > 0 and abs(t["H0_A_per_m"]) <= abs(p.H0)]
            out[p.H0] = Result(result=sol.result, H0_angle_deg=angle, point_data=point, cell_data=cell, mesh=c.mesh,
                               load_path=list(steps), path_load_steps=p.steps, path_newton_iterations=p.iterations,
                               config=self.cfg.replace(H0=Checked(p.H0), H0_angle=angle))

        try:
            driver.follow(c, loadpath.branches_of(targets), on_point=on_point, on_step=on_step, log=self.log,
                          outcome=path)
        finally:
            c.H0_angle = self.cfg.H0_angle           # no state left for the next call
        return [out[float(h)] for h in fields], [sols[float(h)] for h in fields]

    def close(self):
        self.case.destroy()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


def solve_case(remanence=None, comm=None, log=None, **keys) -> Result:
    """One case: gravity, then ``H0`` (key, A/m; default the command line's) by continuation, as
    ``python -m maepetsc solve``; ``output``/``json`` keys write its files."""
    with Model(remanence=remanence, comm=comm, log=log, **keys) as m:
        return m.solve()
