"""Ring-down: the free oscillation about an equilibrium after a released tip displacement.

The dynamic equations (units of :mod:`maepetsc.model.units`, docs/modes.md)

    M A + C V + R(U) = 0,     V = dU/dt, A = dV/dt,

with R the full nonlinear residual of the equilibrium's loads (R(X*) = 0), the beam's mass M
and the Kelvin-Voigt damping C = tau K_el(X*) of :mod:`maepetsc.solve.modes`, are integrated by
PETSc's TS ``alpha2`` (generalized-alpha for second-order systems, Chung & Hulbert): the
massless rows (air, potential, mesh motion) have no M and no C and stay algebraic, R = 0 at
every stage. The start is at rest, displaced by the static response to a tip force (J d = f,
scaled to ``tip_mm``), i.e. "released" like a plucked sensor; the tip signal gives the damped
frequency (zero crossings) and the decay rate (logarithmic decrement of the extrema).

TS options pass through (``-ts_*``; its Newton solver ``-ts_snes_*``, ``-ts_ksp_*``,
``-ts_pc_*``). Defaults: spectral radius ``-ts_alpha_radius`` 1 (no algorithmic damping);
the iteration matrix is built on the equilibrium's tangent (modified Newton, ``_Dynamics``).
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np

from maepetsc.model import units
from maepetsc.solve import quantities
from maepetsc.solve.mumps import mumps_defaults

TS_DEFAULTS = {
    "ts_alpha_radius": 1.0,
    "ts_snes_type": "newtonls",
    "ts_snes_linesearch_type": "basic",
    "ts_snes_rtol": 1e-9,
    "ts_snes_atol": 1e-13,
    "ts_snes_max_it": 30,
}


class RingdownError(RuntimeError):
    """The time integration failed (raised on every rank alike)."""


@dataclass
class Ringdown:
    """The tip signal (SI) and what it gives: ``f_Hz`` (damped frequency), ``Q``, the
    logarithmic decrement ``log_decrement`` (both None without decay and when undamped, eta = 0:
    Q is not defined; the integrator's own decay rate is ``info["decay_rate_per_s"]``),
    ``cycles`` analysed."""
    t_s: np.ndarray
    tip_duz_mm: np.ndarray
    tip_uz_eq_mm: float
    f_Hz: float
    Q: float | None
    log_decrement: float | None
    cycles: int
    dt_s: float
    info: dict = field(default_factory=dict)
    timings_s: dict = field(default_factory=dict)
    frames: list = field(default_factory=list, repr=False)   # [(t_s, (nv, dim) vertex u in m), ...]

    def to_json(self) -> dict:
        return {"ringdown_f_Hz": self.f_Hz, "ringdown_Q": self.Q, "log_decrement": self.log_decrement,
                "cycles_analysed": self.cycles, "dt_s": self.dt_s, "steps": len(self.t_s) - 1,
                "tip_uz_equilibrium_mm": self.tip_uz_eq_mm, "ringdown": self.info}


def decay_fit(t, s, t_skip: float = 0.0):
    """Damped frequency and decay rate of an oscillating signal s(t) (free decay about 0).

    Zero crossings (linear interpolation) after ``t_skip``: the half period is the slope of
    crossing time against crossing number; extrema between crossings (parabola through the
    largest sample and its neighbours): the decay rate sigma is minus the slope of ln|extremum|
    against its time. Returns ``(f_damped, sigma, n_half_cycles)`` in the units of t.
    """
    t, s = np.asarray(t, float), np.asarray(s, float)
    k = np.flatnonzero((t[:-1] >= t_skip) & (np.sign(s[:-1]) * np.sign(s[1:]) < 0))
    if len(k) < 3:
        raise ValueError(f"decay_fit: only {len(k)} zero crossings after t = {t_skip:g}")
    tz = t[k] - s[k] * (t[k + 1] - t[k]) / (s[k + 1] - s[k])
    n = np.arange(len(tz))
    half = np.polyfit(n, tz, 1)[0]
    te, ae = [], []
    for a, b in zip(k[:-1], k[1:]):
        i = a + 1 + int(np.argmax(np.abs(s[a + 1:b + 1])))
        if 0 < i < len(s) - 1:
            y0, y1, y2 = np.abs(s[i - 1:i + 2])
            den = y0 - 2 * y1 + y2
            d = 0.5 * (y0 - y2) / den if den != 0 else 0.0
            te.append(t[i] + d * (t[i + 1] - t[i]))
            ae.append(y1 - 0.25 * (y0 - y2) * d)
    sigma = -np.polyfit(te, np.log(ae), 1)[0]
    return 1.0 / (2.0 * half), float(sigma), len(tz) - 1


class _Dynamics:
    """I2Function/I2Jacobian of M A + C V + R(U) on an assembler (dimensionless).

    The iteration matrix is J(X*) + shift_v C + shift_a M with the tangent of the equilibrium
    (modified Newton): the amplitude is small, so J(U) barely differs from J(X*), and the
    matrix changes (and is refactored) only when the TS's shifts do (its start-up steps).
    """

    def __init__(self, case, mvals, cvals, jvals):
        self.case, self.asm = case, case.asm
        self.mvals, self.cvals, self.jvals = mvals, cvals, jvals
        # the products M a and C v of every residual on the beam's u-u entries alone; the
        # iteration matrix (J's pattern) adds their value arrays
        self.M = self.asm.create_beam_u_mat(mvals)
        self.M.assemble()
        self.C = None
        if cvals is not None:
            self.C = self.asm.create_beam_u_mat(cvals)
            self.C.assemble()
        self.buf = np.zeros(self.asm.nnz_local)
        self.A = self.asm.create_mat(self.buf)
        self._shifts = None
        self.n_function = self.n_matrices = 0
        self.n_bad = 0

    def function(self, ts, t, U, V, A, F):
        self.n_function += 1
        self.n_bad = max(self.n_bad, self.asm.residual(U, F))
        self.M.multAdd(A, F, F)
        if self.C is not None:
            self.C.multAdd(V, F, F)

    def jacobian(self, ts, t, U, V, A, shift_v, shift_a, J, P):
        if self._shifts == (shift_v, shift_a):
            return                          # unchanged: no new factorization
        self._shifts = (shift_v, shift_a)
        self.n_matrices += 1
        np.multiply(self.mvals, shift_a, out=self.buf)
        self.buf += self.jvals
        if self.cvals is not None:
            self.buf += shift_v * self.cvals
        P.assemble()

    def destroy(self):
        for A in (self.M, self.C, self.A):
            if A is not None:
                A.destroy()


def _tip_dof(case):
    """Global index of the tip vertex's u_z dof and the rank that owns it."""
    v = quantities.tip_vertex(case.mesh)
    if v is None:
        raise ValueError("ringdown: the mesh has no tip vertex (L, 0)")
    g = int(case.asm.num.global_of_raw[2 * v + 1])
    return g


def ringdown(case, eta_Pa_s: float, dt_s: float, t_end_s: float, tip_mm: float = 0.5,
             t_skip_s: float = 0.0, log=None, frame_every: int = 0) -> Ringdown:
    """Integrate the free oscillation of the converged state ``case.X`` released from a tip
    displacement ``tip_mm`` (collective); ``t_skip_s``: start of the analysed part;
    ``frame_every`` > 0: keep the vertex displacements every that many steps (``frames``)."""
    log = log or (lambda s: None)
    PETSc = case.PETSc
    asm = case.asm
    t0 = time.perf_counter()
    m = case.material
    t_unit = units.time_unit_s(case.scales, m["rho"])
    tau = units.relaxation_time(case.scales, m["rho"], eta_Pa_s)
    # the release: the static response to a tip force, J(X*) d = e_tip, scaled to tip_mm
    g = _tip_dof(case)
    asm.jacobian(case.X, case.solver.J)
    case.solver.jacobian_overwritten()
    dyn = _Dynamics(case, asm.mass_values(), asm.elastic_values(case.X) * tau if tau > 0 else None,
                    asm.values.copy())
    ksp = PETSc.KSP().create(comm=asm.comm)
    ksp.setOperators(case.solver.J)
    ksp.setType("preonly")
    ksp.getPC().setType("cholesky" if case.solver.symmetric else "lu")
    ksp.getPC().setFactorSolverType("mumps")
    b, d = asm.create_vec(), asm.create_vec()
    if asm.rstart <= g < asm.rend:
        b.setValue(g, 1.0)
    b.assemble()
    ksp.solve(b, d)
    ksp.destroy()
    d.scale(tip_mm * 1e-3 / case.scales.ell_m / _value(asm, d, g))
    U = case.X.copy()
    U.axpy(1.0, d)
    V = asm.create_vec()
    uz_eq = _value(asm, case.X, g)

    ts = PETSc.TS().create(comm=asm.comm)
    ts.setType("alpha2")
    F = asm.create_vec()
    ts.setI2Function(dyn.function, F)
    ts.setI2Jacobian(dyn.jacobian, dyn.A, dyn.A)
    dt = dt_s / t_unit
    n_steps = int(math.ceil(t_end_s / dt_s - 1e-9))
    ts.setTimeStep(dt)
    ts.setMaxTime(n_steps * dt)
    ts.setMaxSteps(n_steps)
    ts.setExactFinalTime(PETSc.TS.ExactFinalTime.MATCHSTEP)
    snes = ts.getSNES()
    snes.setOptionsPrefix("ts_")
    kspt = snes.getKSP()
    kspt.setType("preonly")
    kspt.getPC().setType("cholesky" if case.solver.symmetric else "lu")
    kspt.getPC().setFactorSolverType("mumps")
    opts = PETSc.Options()
    mine = {k: v for k, v in TS_DEFAULTS.items() if not opts.hasName(k)}
    mine |= {"ts_" + k: v for k, v in mumps_defaults(asm.comm.size, case.solver.symmetric, asm.dim).items()
             if not opts.hasName("ts_" + k)}
    for k, v in mine.items():
        opts[k] = v
    t_rec, s_rec = [], []

    frames = []

    def monitor(ts_, step, t, X):
        t_rec.append(t * t_unit)
        s_rec.append((_value(asm, X, g) - uz_eq) * case.scales.ell_m * 1e3)
        if frame_every > 0 and step % frame_every == 0:          # collective, as the monitor
            frames.append((t * t_unit, quantities.displacement_m(case, quantities.gather_raw(case, X))))

    ts.setMonitor(monitor)
    try:
        ts.setFromOptions()
        ts.setSolution2(U, V)
        ts.solve(U)
        reason = ts.getConvergedReason()
    finally:
        for k in mine:
            opts.delValue(k)
    info = {"ts_type": ts.getType(), "steps": ts.getStepNumber(), "snes_iterations": ts.getSNESIterations(),
            "function_evaluations": dyn.n_function, "iteration_matrices": dyn.n_matrices,
            "converged_reason": int(reason), "tau_s": eta_Pa_s / m["G"]}
    ts.destroy()
    for v in (U, V, F, b, d):
        v.destroy()
    dyn.destroy()
    if reason < 0 or dyn.n_bad:
        raise RingdownError(f"the time integration failed (TS reason {reason}"
                            f"{', inadmissible cells' if dyn.n_bad else ''}) at t = {t_rec[-1]:.4g} s")
    t_arr, s_arr = np.array(t_rec), np.array(s_rec)
    f_d, sigma, half_cycles = decay_fit(t_arr, s_arr, t_skip_s)
    Q = dec = None
    # undamped (eta = 0): the signal's slow decay is the integrator's own dissipation, not a Q
    info["decay_rate_per_s"] = sigma
    if sigma > 0 and eta_Pa_s > 0:
        w_d = 2 * math.pi * f_d
        Q = math.hypot(w_d, sigma) / (2 * sigma)
        dec = sigma / f_d
    tm = {"ringdown_s": time.perf_counter() - t0}
    q = (f", Q = {Q:.4g} (log decrement {dec:.4g})" if Q else ", no decay" if eta_Pa_s > 0 else
         f", Q undamped (eta = 0; the integrator's own decay {sigma:.3g} 1/s)")
    log(f"ring-down: {info['steps']} steps of {dt_s:.4g} s, {info['snes_iterations']} Newton its, "
        f"{dyn.n_matrices} iteration matrices; f = {f_d:.5g} Hz{q}; {tm['ringdown_s']:.2f} s")
    return Ringdown(t_s=t_arr, tip_duz_mm=s_arr, tip_uz_eq_mm=uz_eq * case.scales.ell_m * 1e3, f_Hz=f_d, Q=Q,
                    log_decrement=dec, cycles=half_cycles // 2, dt_s=dt_s, info=info, timings_s=tm, frames=frames)


def _value(asm, X, g: int) -> float:
    """X[g] on every rank (the owner reads it)."""
    v = X.getValue(g) if asm.rstart <= g < asm.rend else 0.0
    return float(asm.comm.tompi4py().allreduce(v))
