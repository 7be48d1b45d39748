"""The Levenberg-Marquardt least-squares problem of one sample's fit (:mod:`maepetsc.fit.fitting`):
the fields' data, the free parameters (ln G, Mr, chi0, the law's shape parameters (ln Jm) and the
clamp angles), residuals and exact
sensitivities from the FE model (:mod:`maepetsc.fit.forward`), covariance at the solution."""
from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np

from maepetsc.fit.forward import Forward, model_z
from maepetsc.fit.names import ALL_JSON_NAMES, LOG_PARAMS
from maepetsc.model.config import ConfigError
from maepetsc.solve import quantities
from maepetsc.solve.continuation import ContinuationError

# Levenberg-Marquardt damping relative to diag(J^T J): small, because the estimates are strongly
# correlated (G-Mr ~ 0.9) and a damping comparable to the smallest eigenvalue of the correlation
# matrix slows the weak direction to linear convergence (measured: sample 1, chi0)
LM_DAMPING_START = 1e-6
# the largest change of a shape parameter in one iteration: ln Jm; C01, C20, C30 in units of G
MAX_STEP = {"Jm": 1.0, "C01": 0.2, "C20": 0.5, "C30": 0.5}


@dataclass
class FieldData:
    H0: float
    x: np.ndarray              # the points the model is compared with (after the alpha0 handling)
    z: np.ndarray
    smooth: object             # smoothing.Smoothed of the measured points
    alpha0_start: float = 0.0  # starting nuisance angle (alpha0 = "fit")


@dataclass
class LSQResult:
    names: list                 # estimated variables: physical names then 'alpha0@H0'
    values: dict                # physical values (G, Mr, chi0, shape parameters) at the solution, all
    std: dict                   # standard deviations of the estimated ones
    alpha0: dict                # H0 -> fitted alpha0 (rad), if fitted
    alpha0_std: dict
    cov: np.ndarray             # covariance of the internal variables (ln G, Mr, chi0, shape, alpha0s)
    corr: np.ndarray
    residuals: dict             # H0 -> residual array (mm)
    tops: dict                  # H0 -> model top polyline (mm), unrotated
    iterations: int
    converged: bool
    sigma_mm: float
    n_points: int
    n_params: int
    history: list = field(default_factory=list)
    jac_G: dict = field(default_factory=dict)   # H0 -> d r / d ln G (staged scheme, stage 2)
    J: np.ndarray | None = None


class Problem:
    """One least-squares problem: sample, fields, free parameters, fixed values."""

    def __init__(self, fwd: Forward, fields: list, free: list, fixed: dict, fit_alpha: bool,
                 extra_sens=(), log=None, tag=""):
        self.fwd, self.fields, self.free, self.fixed = fwd, fields, list(free), dict(fixed)
        self.fit_alpha = fit_alpha
        self.extra_sens = [n for n in extra_sens if n not in free]
        self.log = log or (lambda s: None)
        self.tag = tag
        self.names = list(self.free) + ([f"alpha0@{f.H0:g}" for f in fields] if fit_alpha else [])

    # internal variables: ln G, Mr, chi0, the shape parameters (ln Jm) (the free ones), then one
    # alpha0 per field
    def to_vars(self, p: dict, alphas: dict) -> np.ndarray:
        v = [math.log(p[n]) if n in LOG_PARAMS else p[n] for n in self.free]
        if self.fit_alpha:
            v += [alphas.get(f.H0, 0.0) for f in self.fields]
        return np.array(v, dtype=float)

    def physical(self, v) -> tuple:
        """The values of ``fwd.names`` (G, Mr, chi0, shape parameters) at the internal variables v."""
        p = dict(self.fixed)
        for i, n in enumerate(self.free):
            p[n] = math.exp(v[i]) if n in LOG_PARAMS else float(v[i])
        return tuple(p[n] for n in self.fwd.names)

    def alphas(self, v) -> dict:
        if not self.fit_alpha:
            return {f.H0: 0.0 for f in self.fields}
        k = len(self.free)
        return {f.H0: float(v[k + i]) for i, f in enumerate(self.fields)}

    def evaluate(self, v, states, p_states):
        """Residuals and Jacobian at v, solving every field warm from ``states`` (converged at
        ``p_states``). Returns (r, J, new_states, info) or None if a solve failed."""
        fwd = self.fwd
        p = self.physical(v)
        al = self.alphas(v)
        new, rs, Js, tops, jac_G = {}, [], [], {}, {}
        its = 0
        sens_names = list(self.free) + self.extra_sens
        nvar = len(v)
        scale = {n: (p[fwd.names.index(n)] if n in LOG_PARAMS else 1.0) for n in sens_names}   # d/d ln p
        for i, f in enumerate(self.fields):
            X, n_its = fwd.warm_solve(states[f.H0], p_states, p, f.H0)
            its += n_its
            if X is None:
                for Y in new.values():
                    Y.destroy()
                return None
            new[f.H0] = X

            raw = quantities.gather_raw(fwd.case, X)
            P = fwd.top_points(raw)
            tops[f.H0] = P
            draws = fwd.sensitivities(X, f.H0, sens_names)
            dP = [fwd.top_derivative(d) for d in draws]
            try:
                z, dz, da = model_z(P, f.x, al[f.H0], dP, want_alpha=self.fit_alpha)
            except FloatingPointError:
                for Y in new.values():
                    Y.destroy()
                return None
            rs.append(z - f.z)
            Jf = np.zeros((len(f.x), nvar))
            for j, n in enumerate(self.free):
                Jf[:, j] = dz[j] * scale[n]
            for j, n in enumerate(self.extra_sens):
                if n == "G":
                    jac_G[f.H0] = dz[len(self.free) + j] * p[0]
            if self.fit_alpha:
                Jf[:, len(self.free) + i] = da
            Js.append(Jf)
        return np.concatenate(rs), np.vstack(Js), new, {"its": its, "tops": tops, "p": p, "jac_G": jac_G,
                                                         "res": dict(zip([f.H0 for f in self.fields], rs))}

    def typical_scale(self, v) -> np.ndarray:
        """A typical size of each internal variable (ln G, ln Jm: 1; Mr: its value or 1 kA/m; chi0:
        its value or 1; C01, C20, C30: G; alpha0: 1 rad), to judge whether the points depend on it at all."""
        p = self.physical(v)
        sc = {"G": 1.0, "Jm": 1.0, "Mr": max(abs(p[1]), 1e3), "chi0": max(abs(p[2]), 1.0), "C01": p[0], "C20": p[0],
              "C30": p[0]}
        return np.array([sc[n] for n in self.free] + [1.0] * (len(v) - len(self.free)))

    def limited(self, step, v, M, g) -> np.ndarray:
        """The step with the shape parameters' parts limited: to ``MAX_STEP`` (ln Jm; C01, C20,
        C30 relative to G) and, halving them, to the law's admissible set; the other parts then
        re-solved with those fixed (M = the damped J^T J, g = J^T r). A shape parameter the
        points hardly determine would otherwise take huge Gauss-Newton steps, out of the
        admissible set or into a strongly nonlinear range, and pull the others with it."""
        idx = [i for i, n in enumerate(self.free) if n in MAX_STEP]
        if not idx:
            return step
        p = self.physical(v)
        s = step.copy()
        for i in idx:
            lim = MAX_STEP[self.free[i]] * (p[0] if self.free[i] != "Jm" else 1.0)
            s[i] = float(np.clip(s[i], -lim, lim))
        for _ in range(60):
            if self.fwd.admissible(self.physical(v + s)):
                break
            s[idx] *= 0.5
        if np.array_equal(s[idx], step[idx]):
            return step
        rest = [i for i in range(len(s)) if i not in idx]
        if rest:
            s[rest] = np.linalg.solve(M[np.ix_(rest, rest)], -(g[rest] + M[np.ix_(rest, idx)] @ s[idx]))
        return s

    def check_identifiable(self, J, v):
        """Refuse (ConfigError) parameters the points do not depend on, or only in combination."""
        d = np.sqrt(np.sum(J * J, axis=0))
        flat = np.flatnonzero(d * self.typical_scale(v) < 1e-9 * math.sqrt(len(J)))   # < 1e-9 mm per point
        if len(flat):
            raise ConfigError(f"{self.tag}: the data do not determine {', '.join(self.names[i] for i in flat)} "
                              f"(the model's shapes at these fields do not depend on it); estimate fewer "
                              f"parameters or add fields")
        A = (J / d).T @ (J / d)
        w, V = np.linalg.eigh(A)
        cond = w[-1] / w[0] if w[0] > 0 else np.inf
        if not np.isfinite(cond) or cond > 1e10:
            comp = np.abs(V[:, 0])
            who = [self.names[i] for i in np.flatnonzero(comp > 0.3)] or [self.names[int(np.argmax(comp))]]
            raise ConfigError(f"{self.tag}: the data do not determine {', '.join(who)} separately (J^T J is "
                              f"singular, condition number {cond:.2g}); estimate fewer parameters or add fields")
        return float(cond)

    def solve(self, p0: dict, alpha_start: dict, states: dict, max_iterations: int, xtol: float) -> LSQResult:
        """Levenberg-Marquardt from p0 with the states converged at p0 (consumed)."""
        fwd = self.fwd
        comm = fwd.PETSc.COMM_WORLD.tompi4py()
        v = self.to_vars(p0, alpha_start)
        p_states = tuple(p0[n] for n in fwd.names)
        t0 = time.perf_counter()
        ev = self.evaluate(v, states, p_states)
        for X in states.values():
            X.destroy()
        if ev is None:
            raise ContinuationError(f"{self.tag}: the model could not be solved at the starting parameters", None)
        r, J, states, info = ev
        p_states = info["p"]
        cost = float(r @ r)
        n, m = len(r), len(v)
        if n <= m:
            raise ConfigError(f"{self.tag}: {n} points cannot determine {m} parameters ({', '.join(self.names)})")
        self.check_identifiable(J, v)
        hist = [self._record(0, v, cost, n, info["its"], time.perf_counter() - t0)]
        lam = LM_DAMPING_START
        converged = False
        it = 0
        for it in range(1, max_iterations + 1):
            A = J.T @ J
            g = J.T @ r
            D = np.diag(np.maximum(np.diag(A), 1e-300))
            std = np.sqrt(np.maximum(np.diag(np.linalg.pinv(A)), 0.0) * cost / max(1, n - m))
            accepted, tries = False, 0
            while tries < 10:
                tries += 1
                step = comm.bcast(self.limited(-np.linalg.solve(A + lam * D, g), v, A + lam * D, g), root=0)
                ev = self.evaluate(v + step, states, p_states)
                if ev is not None and float(ev[0] @ ev[0]) <= cost * (1 + 1e-12):
                    accepted = True
                    break
                if ev is not None:
                    for X in ev[2].values():
                        X.destroy()
                lam = max(10.0 * lam, 1e-4)
            if not accepted:
                self.log(f"{self.tag}: no step reduces the misfit further (damping {lam:.2g})")
                converged = bool(np.all(np.abs(step) <= 10 * xtol * np.maximum(std, 1e-300)))
                break
            for X in states.values():
                X.destroy()
            r_new, J, states, info = ev
            p_states = info["p"]
            new_cost = float(r_new @ r_new)
            v = v + step
            r = r_new
            small_step = bool(np.all(np.abs(step) <= xtol * np.maximum(std, 1e-300)))
            # the cost falls by ~ s^2 |step / std|^2: below xtol^2 s^2 the step is statistically nil
            small_gain = (cost - new_cost) <= xtol ** 2 * cost / max(1, n - m)
            cost = new_cost
            lam = max(lam / 10.0, 1e-12)
            hist.append(self._record(it, v, cost, n, info["its"], time.perf_counter() - t0, lam))
            if small_step or small_gain:
                converged = True
                break
        self.check_identifiable(J, v)             # e.g. a parameter driven to where nothing depends on it
        A = J.T @ J
        s2 = cost / (n - m)
        try:
            cov = s2 * np.linalg.inv(A)
        except np.linalg.LinAlgError:
            raise ConfigError(f"{self.tag}: the data do not determine {', '.join(self.names)} (singular J^T J at "
                              f"the solution)") from None
        sd = np.sqrt(np.maximum(np.diag(cov), 0.0))
        corr = cov / np.outer(sd, sd)
        p = self.physical(v)
        values = dict(zip(fwd.names, p))
        std = {}
        for i, nme in enumerate(self.free):
            std[nme] = float(sd[i] * (values[nme] if nme in LOG_PARAMS else 1.0))
        al = self.alphas(v)
        k = len(self.free)
        a_std = {f.H0: float(sd[k + i]) for i, f in enumerate(self.fields)} if self.fit_alpha else {}
        res = LSQResult(names=self.names, values=values, std=std, alpha0=al if self.fit_alpha else {},
                        alpha0_std=a_std, cov=cov, corr=corr, residuals=info["res"], tops=info["tops"],
                        iterations=it, converged=converged, sigma_mm=math.sqrt(s2), n_points=n, n_params=m,
                        history=hist, jac_G=info["jac_G"], J=J)
        self.final_states = states
        return res

    def _record(self, it, v, cost, n, its, wall, lam=None):
        p = self.physical(v)
        rec = {"iteration": it, **{ALL_JSON_NAMES[n]: x for n, x in zip(self.fwd.names, p)},
               "rms_mm": math.sqrt(cost / n), "newton_iterations": its, "wall_s": wall}
        shape = "".join(f", {k} = {x:.4g}" for k, x in zip(self.fwd.names[3:], p[3:]))
        msg = (f"{self.tag}: it {it:2d}: G = {p[0] / 1e3:.2f} kPa, Mr = {p[1] / 1e3:.3f} kA/m, chi0 = {p[2]:.4f}"
               f"{shape}; rms misfit {rec['rms_mm']:.4f} mm; {its} Newton its; {wall:.1f} s")
        if self.fit_alpha:
            al = self.alphas(v)
            msg += "; alpha0 [deg] " + " ".join(f"{math.degrees(a):+.3f}" for a in al.values())
        self.log(msg)
        return rec


# --------------------------------------------------------------------------- one sample
