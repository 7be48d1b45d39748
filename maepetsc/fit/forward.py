"""The FE model of a cantilever as the fit uses it: one mesh, any sample, any elastic law and
(G, Mr, chi0) with the law's shape parameters.

:class:`Forward` solves the model at given parameters (load paths, warm-started Newton from a
nearby converged state, a parameter homotopy as fallback), computes the exact sensitivities
of the discrete solution to G, Mr, chi0 and the law's shape parameters, and extracts the
deformed top surface; :func:`model_z` samples that surface at the measured abscissae.

Units: the parameters are SI (``G`` in Pa, ``Mr`` in A/m, ``chi0`` dimensionless, ``C01``,
``C20``, ``C30`` in Pa, ``Jm`` dimensionless) and the applied field ``H0`` is in A/m; states (PETSc Vecs, raw arrays) are dimensionless, in the
units scaled by G of :mod:`maepetsc.model.units`, and sensitivities are d raw / d p per SI unit of
p; top surfaces, abscissae and z are in mm, rotation angles in rad.
"""
from __future__ import annotations

import math
import time

import numpy as np

from maepetsc.fit.smoothing import rotate
from maepetsc.model import config as cfgmod
from maepetsc.model.options import ElasticLaw
from maepetsc.solve import quantities
from maepetsc.solve import driver, loadpath
from maepetsc.fem.meshing import make_mesh
from maepetsc.solve.problem import Cantilever

PARAMS = ("G", "Mr", "chi0")
N_TOP_P2 = 481


def sample_cfg(solve: dict, sample: int) -> dict:
    """The validated solve config of one sample (mesh and model keys of the fit)."""
    return cfgmod.validate(dict(solve, sample=sample))


class Forward:
    """The FE model on one mesh for any sample, law (:meth:`set_law`) and parameters
    :attr:`names` (G, Mr, chi0, then the law's shape parameters); all ranks call every method."""

    def __init__(self, solve: dict, PETSc, log=None, sample: int = 1):
        self.PETSc = PETSc
        self.log = log or (lambda s: None)
        self.cfg = sample_cfg(solve, sample)
        mpi = PETSc.COMM_WORLD.tompi4py()
        t0 = time.perf_counter()
        mesh = make_mesh(self.cfg.mesh_spec, mpi)
        self.case = Cantilever(self.cfg, PETSc, mesh=mesh)
        self.build_s = time.perf_counter() - t0
        c = self.case
        own = c.asm.num.raw_of_global[c.asm.rstart:c.asm.rend]
        self.psi_own = own >= c.spaces.psi_offset
        self.top_vertices = quantities.top_vertices(c.mesh, c.beam)
        self.u_degree = int(c.spaces.u_degree)
        self.base = None          # the sample's SI material (rho, kappa, ...)
        self.p = None             # current values of ``names``
        self.law, self.shape = ElasticLaw.PENG_LANDEL, {}
        self.newton_iterations = 0
        self.solves = 0
        self.homotopies = 0
        self.paths_run = 0
        self.sensitivity_s = 0.0
        self.solve_s = 0.0

    @property
    def dofs(self) -> int:
        return self.case.dofs

    @property
    def names(self) -> tuple:
        """The parameters of :attr:`p`: G, Mr, chi0 and the current law's shape parameters."""
        return PARAMS + tuple(cfgmod.LAW_KEYS[self.law])

    # -- material and load ----------------------------------------------------------------
    def set_law(self, law, shape: dict):
        """The elastic law of the beam and the SI values of its shape parameters (starting or
        fixed values); takes effect at the next :meth:`set_sample` or :meth:`set_params`."""
        self.law = ElasticLaw(law)
        self.shape = {k: float(shape[k]) for k in cfgmod.LAW_KEYS[self.law]}
        if self.base is not None:
            self.set_params(*self.p[:len(PARAMS)], *self.shape.values())

    def set_sample(self, sample: int, solve: dict):
        self.base = cfgmod.material(sample_cfg(solve, sample))
        self.set_params(self.base["G"], self.base["Mr"], self.base["chi0"], *self.shape.values())

    def material_of(self, p) -> dict:
        """The SI material at parameter values ``p`` (of :attr:`names`)."""
        m = dict(self.base, law=self.law, **dict(zip(self.names, map(float, p))))
        return {k: v for k, v in m.items() if k not in cfgmod.SHAPE_KEYS or k in self.names}

    def admissible(self, p) -> bool:
        """Whether the law's shape parameters are admissible at ``p`` (kernels.constants.check_law)."""
        if not all(math.isfinite(v) for v in p) or not p[0] > 0:
            return False
        m = self.material_of(p)
        try:
            cfgmod.law_row(m, m["G"], m["kappa"])
        except ValueError:
            return False
        return True

    def set_params(self, *p):
        if len(p) != len(self.names):
            raise ValueError(f"set_params: {len(p)} values for the parameters {self.names}")
        self.case.set_material(self.material_of(p))
        self.p = tuple(float(v) for v in p)

    def set_field(self, H0):
        self.case.set_load(1.0, float(H0))

    # -- solves ---------------------------------------------------------------------------
    def paths(self, fields) -> dict:
        """Converged states (Vec copies) at every field of ``fields`` for the current parameters:
        the load path of :mod:`maepetsc.solve.loadpath` (two-level if the solve keys say so)."""
        c = self.case
        t0 = time.perf_counter()
        self.paths_run += 1
        out = {}
        c.X.set(0.0)
        c.set_load(0.0, 0.0)
        res = driver.follow(c, loadpath.branches_of(fields), increments=False, log=self.log,
                            on_point=lambda kind, p: out.__setitem__(p.H0, p.X.copy()))
        self.newton_iterations += res.iterations
        if res.fallbacks:
            self.log(f"two-level solve: {res.fallbacks} field(s) by continuation on the real mesh")
        self.solve_s += time.perf_counter() - t0
        return out

    def _scaled_copy(self, X, G_from, G_to):
        Y = X.copy()
        if G_from != G_to:
            a = Y.getArray(readonly=True).copy()
            a[self.psi_own] *= math.sqrt(G_from / G_to)
            Y.setArray(a)
        return Y

    def warm_solve(self, X_src, p_src, p_new, H0):
        """Newton at (p_new, H0) from the state X_src converged at (p_src, H0); on failure a
        homotopy p_src -> p_new. Returns (Vec or None, Newton iterations); None without a solve
        if the law's shape parameters are inadmissible at p_new."""
        if not self.admissible(p_new):
            return None, 0
        t0 = time.perf_counter()
        self.set_params(*p_new)
        self.set_field(H0)
        Y = self._scaled_copy(X_src, p_src[0], p_new[0])
        ok, its, _ = self.case.solver.solve(Y)
        total = its
        self.solves += 1
        if not ok:
            Y.destroy()
            Y, its2 = self._homotopy(X_src, p_src, p_new, H0)
            total += its2
        self.newton_iterations += total
        self.solve_s += time.perf_counter() - t0
        return Y, total

    def _homotopy(self, X_src, p_src, p_new, H0, dt_min=1.0 / 64):
        self.homotopies += 1
        p0, p1 = np.asarray(p_src, float), np.asarray(p_new, float)
        t, dt, its_total = 0.0, 0.5, 0
        X = X_src.copy()
        p_cur = tuple(p0)
        while t < 1.0 - 1e-12:
            t_new = min(1.0, t + dt)
            p_t = tuple(p0 + t_new * (p1 - p0))
            self.set_params(*p_t)
            self.set_field(H0)
            Y = self._scaled_copy(X, p_cur[0], p_t[0])
            ok, its, _ = self.case.solver.solve(Y)
            its_total += its
            if ok:
                X.destroy()
                X, t, p_cur = Y, t_new, p_t
                dt = min(1.0, 1.5 * dt)
            else:
                Y.destroy()
                dt *= 0.5
                if dt < dt_min:
                    X.destroy()
                    self.set_params(*p_new)
                    return None, its_total
        return X, its_total

    def _step(self, name, v) -> float:
        """Central-difference step of parameter ``name`` at value ``v`` (SI)."""
        if name in ("G", "Jm"):
            return 1e-6 * abs(v)
        if name in ("C01", "C20", "C30"):
            return 1e-6 * max(abs(v), self.p[0])        # a modulus: on the scale of G
        return 1e-6 * max(abs(v), 1.0 if name == "chi0" else 1e3)

    def sensitivities(self, X, H0, names) -> list:
        """d raw state / d p for p in ``names`` (of :attr:`names`) at the converged X (current
        parameters and H0): raw arrays on every rank (the displacement part is d u_bar / d p).
        One-sided where a step leaves the law's admissible set (C01 = 0, say)."""

        t0 = time.perf_counter()
        c = self.case
        asm = c.asm
        p0 = self.p
        dR = []
        for name in names:
            j = self.names.index(name)
            h = self._step(name, p0[j])
            res, span = [], 0.0
            for sgn in (1.0, -1.0):
                p = list(p0)
                p[j] += sgn * h
                if not self.admissible(p):
                    p[j] = p0[j]
                else:
                    span += h
                self.set_params(*p)
                self.set_field(H0)
                r, _ = asm.evaluate(X, False)
                res.append(r)
            dR.append((res[0] - res[1]) / span)
        self.set_params(*p0)
        self.set_field(H0)
        # the Newton solver's direct solve on its factored matrix P (J itself unless factorizations
        # are reused): one numeric factorization of J(X), MUMPS' analysis reused
        J = c.solver.P
        asm.jacobian(X, J)
        c.solver.jacobian_overwritten()
        ksp = c.solver.snes.getKSP()
        ksp.setOperators(J, J)
        b, dX = X.duplicate(), X.duplicate()
        out = []
        with c.solver.factor_only():
            for d in dR:
                b.setArray(-d)
                ksp.solve(b, dX)
                out.append(quantities.gather_raw(c, dX))
        b.destroy()
        dX.destroy()
        self.sensitivity_s += time.perf_counter() - t0
        return out

    # -- top surface ----------------------------------------------------------------------
    def top_points(self, raw) -> np.ndarray:
        """Deformed top face z = a/2 as a polyline (n, 2) in mm; affine in ``raw``."""

        c = self.case
        ell = c.scales.ell_m
        if self.u_degree == 2:
            return quantities.top_surface_p2_mm(c.mesh, c.spaces, raw, ell, c.beam, n=N_TOP_P2)
        nv = c.spaces.n_vertices
        v = self.top_vertices
        u = raw[:2 * nv].reshape(nv, 2)[v] * ell
        return (c.mesh.points[v] + u) * 1e3

    def top_derivative(self, draw) -> np.ndarray:
        """d(top polyline)/dp (mm per unit of p) from a raw sensitivity."""
        return self.top_points(draw) - self.top_points(np.zeros_like(draw))

    def top_of(self, X):

        return self.top_points(quantities.gather_raw(self.case, X))

    def destroy(self):
        self.case.destroy()


def model_z(P, x, alpha0=0.0, dP=(), want_alpha=False):
    """Model top surface (polyline P, mm) rotated by ``alpha0`` about (0, 0), at the abscissae x:
    z (n,), the derivatives for polyline perturbations ``dP`` (list of (m, 2)) and d z / d alpha0.

    Linear between the polyline's points, continued along the end segments outside its x range.
    """
    Xr, Zr = rotate(P[:, 0], P[:, 1], alpha0)
    dXs = np.diff(Xr)
    if np.any(dXs <= 0):
        raise FloatingPointError("the model's top surface folds back in x (no single-valued z_top(x))")
    k = np.clip(np.searchsorted(Xr, x) - 1, 0, len(Xr) - 2)
    t = (x - Xr[k]) / dXs[k]
    slope = (Zr[k + 1] - Zr[k]) / dXs[k]
    z = Zr[k] + t * (Zr[k + 1] - Zr[k])

    def lin(dX, dZ):
        return (1 - t) * dZ[k] + t * dZ[k + 1] - slope * ((1 - t) * dX[k] + t * dX[k + 1])

    dz = []
    for d in dP:
        dXr, dZr = rotate(d[:, 0], d[:, 1], alpha0)
        dz.append(lin(dXr, dZr))
    da = lin(-Zr, Xr) if want_alpha else None
    return z, dz, da
