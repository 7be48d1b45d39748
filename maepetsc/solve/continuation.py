"""Load continuation around the Newton solver: predictor, adaptive steps, kept states.

A path follows one scalar load parameter ``t`` (the gravity factor, or H0) from a
converged state through a monotone list of target values.  Each step predicts the next
state (model.md numerical notes: a bare Newton step from the last state can raise the
residual by 1e3-1e4) from the tangent dX/dt = -J^-1 dR/dt, computed after each accepted
step with the factor the solve leaves (:func:`maepetsc.solve.tangent.tangent`), then corrects with
Newton (``PREDICTORS``; docs/numerics.md, predictor, for the iterations of each). Steps grow
after easy solves, halve after a failed one; below ``dt_min`` the path stops with
:class:`ContinuationError` naming the last converged load.
"""
from __future__ import annotations

import time
from dataclasses import dataclass, field

from maepetsc.solve import tangent as tangents


# secant: X + s (X - X_prev) / (t - t_prev); tangent: X + s dX/dt (the Newton solver's tangent);
# quadratic: the parabola through X_prev with X and dX/dt at t; none: X
PREDICTORS = ("secant", "tangent", "quadratic", "none")


class ContinuationError(RuntimeError):
    """The path could not proceed; ``last_t`` is the last converged load, ``X`` its state."""

    def __init__(self, msg, last_t, X=None, load_name="t"):
        super().__init__(msg)
        self.last_t = last_t
        self.X = X
        self.load_name = load_name


@dataclass
class StepControl:
    dt_initial: float
    dt_min: float
    dt_max: float
    grow: float = 1.5
    easy_iterations: int = 5      # grow the step after solves with at most this many iterations
    max_steps: int = 400


@dataclass
class PathPoint:
    t: float
    X: object                     # PETSc Vec (a copy owned by the point)
    iterations: int
    steps: int                    # accepted load steps on this path up to here
    wall_s: float
    history: list = field(default_factory=list)


def follow_path(solver, X, set_load, t_start, targets, ctrl: StepControl, on_point=None, log=None,
                predictor=None, name="t", tangent=None, on_step=None):
    """Continue from the converged state ``X`` at ``t_start`` through every value of ``targets``.

    Args:
        solver: :class:`maepetsc.solve.newton.NewtonSolver`.
        X: PETSc Vec, converged at ``t_start``; on return it holds the state at the last target.
        set_load: callable ``set_load(t)`` that puts load ``t`` into the assembler.
        targets: increasing or decreasing list of loads to reach exactly (and keep).
        on_point: called with each :class:`PathPoint` as it is reached.
        on_step: called as ``on_step(t, X, iterations)`` after every accepted step (X converged at t).
        log: callable taking one string per accepted/rejected step (rank 0 prints).
        name: what ``t`` is, for messages (e.g. ``"H0 (A/m)"``).
        tangent: dX/dt at ``t_start`` (a Vec, copied), instead of the solver's tangent from the
            factor in hand (which needs the last solve to have converged at ``X``).
    Returns:
        list of PathPoint, one per target, and the totals ``(steps, iterations, rejected)``.
    """
    if not targets:
        return [], (0, 0, 0)
    predictor = predictor or getattr(solver, "predictor", "secant")
    if predictor not in PREDICTORS:
        raise ValueError(f"predictor {predictor!r}: one of {', '.join(PREDICTORS)}")
    sign = 1.0 if targets[-1] >= t_start else -1.0
    t_cur, X_prev, t_prev = t_start, None, None
    dt = ctrl.dt_initial
    points, steps, iters, rejected = [], 0, 0, 0
    X_try = X.duplicate()
    use_tangent = predictor in ("tangent", "quadratic")
    V = X.duplicate() if use_tangent else None          # dX/dt at t_cur, if have_V
    if use_tangent and tangent is not None:
        tangent.copy(V)
        have_V = True
    else:
        have_V = use_tangent and tangents.tangent(solver, X, set_load, t_cur, dt, V)
    t0 = time.perf_counter()
    for target in targets:
        while abs(target - t_cur) > 1e-12 * max(1.0, abs(target)):
            t_new = t_cur + sign * min(dt, abs(target - t_cur))
            if abs(target - t_new) < 0.25 * dt:          # avoid a sliver step before a target
                t_new = target
            X.copy(X_try)
            s = t_new - t_cur
            if have_V:
                X_try.axpy(s, V)
                if predictor == "quadratic" and X_prev is not None:
                    # X(t_cur + s) = X + V s + c s^2 through X_prev at s = hp
                    hp = t_prev - t_cur
                    c = (s / hp) ** 2
                    X_try.axpy(c, X_prev)
                    X_try.axpy(-c, X)
                    X_try.axpy(-c * hp, V)
            elif predictor != "none" and X_prev is not None:
                w = s / (t_cur - t_prev)
                X_try.axpy(w, X)
                X_try.axpy(-w, X_prev)
            set_load(t_new)
            ok, its, reason = solver.solve(X_try)
            iters += its
            if ok:
                if X_prev is None:
                    X_prev = X.duplicate()
                X.copy(X_prev)
                t_prev = t_cur
                X_try.copy(X)
                t_cur = t_new
                steps += 1
                if use_tangent:
                    have_V = tangents.tangent(solver, X, set_load, t_cur, dt, V)
                if log:
                    log(f"  step {steps:3d}: {name} = {t_new:+.6g}  {its:2d} Newton its")
                if on_step:
                    on_step(t_new, X, its)
                if its <= ctrl.easy_iterations:
                    dt = min(ctrl.dt_max, dt * ctrl.grow)
            else:
                rejected += 1
                # half the step just tried (it may be shorter than dt, the rest to a target):
                # halving dt itself could try the same load again
                dt = 0.5 * abs(t_new - t_cur)
                if log:
                    log(f"  rejected {name} = {t_new:+.6g} ({reason} after {its} its); step -> {dt:.4g}")
                if dt < ctrl.dt_min or steps + rejected > ctrl.max_steps:
                    set_load(t_cur)
                    X_try.destroy()
                    if V is not None:
                        V.destroy()
                    raise ContinuationError(
                        f"no convergence beyond {name} = {t_cur:.6g} (last converged) towards {target:.6g} "
                        f"(last failure {reason}; step {dt:.3g} < minimum {ctrl.dt_min:.3g})", t_cur, X, name)
        pt = PathPoint(t=t_cur, X=X.copy(), iterations=iters, steps=steps, wall_s=time.perf_counter() - t0,
                       history=list(solver.history))
        points.append(pt)
        if on_point:
            on_point(pt)
    for v in (X_try, X_prev, V):
        if v is not None:
            v.destroy()
    return points, (steps, iters, rejected)
