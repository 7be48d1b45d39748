"""Smooth shapes from measured top-surface points (paper section 5.1, eqs. 22-23).

The middle line of the bent cantilever is described by its tangent angle against the arc
length ``s`` (0 at the support, ``L`` at the free end), eq. 23::

    alpha(s) = alpha0 + k1 s/L + k2 (s/L)^2 + k3 (s/L)^3 + k4 (s/L)^4

with ``x(s) = int_0^s cos alpha``, ``z(s) = int_0^s sin alpha`` from the clamp point (0, 0),
and the measured upper surface is its offset by half the thickness along the normal, eq. 22::

    x_top = x - a/2 sin alpha,    z_top = z + a/2 cos alpha.

:func:`fit_shape` finds ``alpha0, k1..k4`` by nonlinear least squares on the vertical
residuals ``z_top(x_i) - z_i`` at the measured abscissae (the paper's ``||z_top - z_exp||``),
Levenberg-Marquardt with the exact Jacobian of the residuals (numpy only).

The constant angle ``alpha0`` is the non-rigid clamp of the experiment. Because
``x + i z = e^(i alpha0) int e^(i (alpha - alpha0))`` and the offset of eq. 22 turns with the
tangent, a change of ``alpha0`` is exactly a rigid rotation of the whole top surface about the
clamp point (0, 0). The paper's correction ``alpha0 = 0`` (section 5.2) is therefore the
rotation of the curve, and of the measured points, by ``-alpha0`` about (0, 0):
:meth:`Smoothed.corrected_points`.

Lengths are in mm, angles in radians throughout.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from maepetsc.model.geometry import LENGTH_MM as L_MM, THICKNESS_MM as A_MM   # defaults: the paper's beam
N_COEF = 5                     # alpha0, k1, k2, k3, k4
N_INTERVALS = 600              # arc-length intervals of the curve (3-point Gauss in each)
_G3 = (np.array([-np.sqrt(0.6), 0.0, np.sqrt(0.6)]), np.array([5.0, 8.0, 5.0]) / 9.0)


class SmoothingError(ValueError):
    """The points do not determine the shape (too few, no spread in x, no convergence)."""


def basis(s, L=L_MM):
    """(len(s), 5) values of 1, s/L, ..., (s/L)^4: d alpha / d(alpha0, k1..k4)."""
    t = np.asarray(s, dtype=float) / L
    return np.stack([t ** j for j in range(N_COEF)], axis=-1)


def alpha_of(coef, s, L=L_MM):
    return basis(s, L) @ np.asarray(coef, dtype=float)


@dataclass
class Curve:
    """Middle line and top surface of eq. 22-23 on an arc-length grid, with the derivatives
    of the top surface with respect to the five coefficients."""
    s: np.ndarray
    alpha: np.ndarray
    x: np.ndarray
    z: np.ndarray
    xt: np.ndarray
    zt: np.ndarray
    dxt: np.ndarray        # (n, 5)
    dzt: np.ndarray        # (n, 5)
    dalpha_ds: np.ndarray


def curve(coef, L=L_MM, a=A_MM, n_intervals=N_INTERVALS) -> Curve:
    """Integrate eq. 23 from the clamp: cumulative 3-point Gauss rule per interval (exact to
    ~1e-12 mm for these smooth angles)."""
    coef = np.asarray(coef, dtype=float)
    s = np.linspace(0.0, L, n_intervals + 1)
    h = s[1] - s[0]
    xg, wg = _G3
    sq = (s[:-1, None] + 0.5 * h * (1.0 + xg[None, :])).ravel()          # Gauss points
    B = basis(sq, L)
    aq = B @ coef
    w = np.tile(0.5 * h * wg, n_intervals)
    c, sn = np.cos(aq) * w, np.sin(aq) * w

    def cum(v):        # per-interval integrals of the (3 n, 5) integrand, cumulated from s = 0
        per = v.reshape(n_intervals, 3, -1).sum(axis=1)
        return np.vstack([np.zeros((1, per.shape[1])), np.cumsum(per, axis=0)])

    x = np.concatenate([[0.0], np.cumsum(c.reshape(n_intervals, 3).sum(axis=1))])
    z = np.concatenate([[0.0], np.cumsum(sn.reshape(n_intervals, 3).sum(axis=1))])
    dx = cum(-sn[:, None] * B)                      # d x(s) / d coef = -int sin(alpha) b_j
    dz = cum(c[:, None] * B)                        # d z(s) / d coef =  int cos(alpha) b_j
    Bs = basis(s, L)
    al = Bs @ coef
    ca, sa = np.cos(al), np.sin(al)
    xt = x - 0.5 * a * sa
    zt = z + 0.5 * a * ca
    dxt = dx - 0.5 * a * ca[:, None] * Bs
    dzt = dz - 0.5 * a * sa[:, None] * Bs
    j = np.arange(1, N_COEF)
    dads = (Bs[:, :-1] * j[None, :] / L) @ coef[1:]
    return Curve(s, al, x, z, xt, zt, dxt, dzt, dads)


def evaluate(coef, x_mm, L=L_MM, a=A_MM, want_jacobian=False, n_intervals=N_INTERVALS):
    """z_top at the abscissae ``x_mm`` (and d z_top(x_i) / d coef at fixed x_i, (n, 5)).

    Between grid points the top surface is a cubic Hermite interpolant in x (its slope is
    tan alpha, the top surface being parallel to the middle line); outside [x_top(0), x_top(L)]
    it continues along the end tangents.
    """
    cv = curve(coef, L, a, n_intervals)
    xt, zt, al = cv.xt, cv.zt, cv.alpha
    if np.any(np.diff(xt) <= 0):
        raise SmoothingError("the top surface of these coefficients folds back in x (|alpha| >= 90 deg "
                             "or a curvature radius below a/2): not a measurable shape")
    x = np.asarray(x_mm, dtype=float)
    k = np.clip(np.searchsorted(xt, x) - 1, 0, len(xt) - 2)
    x0, x1 = xt[k], xt[k + 1]
    hx = x1 - x0
    t = (x - x0) / hx
    m0, m1 = np.tan(al[k]), np.tan(al[k + 1])
    inside = (x >= xt[0]) & (x <= xt[-1])
    h00, h10, h01, h11 = 2 * t**3 - 3 * t**2 + 1, t**3 - 2 * t**2 + t, -2 * t**3 + 3 * t**2, t**3 - t**2
    zin = h00 * zt[k] + h10 * hx * m0 + h01 * zt[k + 1] + h11 * hx * m1
    left, right = x < xt[0], x > xt[-1]
    z = np.where(inside, zin, 0.0)
    z = np.where(left, zt[0] + np.tan(al[0]) * (x - xt[0]), z)
    z = np.where(right, zt[-1] + np.tan(al[-1]) * (x - xt[-1]), z)
    if not want_jacobian:
        return z
    # d z(x_i)/d c = d zt/d c - tan(alpha) d xt/d c at the point s* with x_top(s*) = x_i
    # (linear interpolation of the grid derivatives in s*); beyond the ends also the turn of
    # the end tangent.
    tt = np.clip(t, 0.0, 1.0)[:, None]
    dzt = (1 - tt) * cv.dzt[k] + tt * cv.dzt[k + 1]
    dxt = (1 - tt) * cv.dxt[k] + tt * cv.dxt[k + 1]
    alx = (1 - tt[:, 0]) * al[k] + tt[:, 0] * al[k + 1]
    Jz = dzt - np.tan(alx)[:, None] * dxt
    B = basis(cv.s, L)
    for mask, i in ((left, 0), (right, -1)):
        if mask.any():
            sec2 = 1.0 / np.cos(al[i]) ** 2
            Jz[mask] = (cv.dzt[i] - np.tan(al[i]) * cv.dxt[i])[None, :] \
                + (x[mask] - xt[i])[:, None] * sec2 * B[i][None, :]
    return z, Jz


def rotate(x, z, angle):
    """Rotate points by ``angle`` (rad, counter-clockwise in the (x, z) plane) about (0, 0)."""
    c, s = np.cos(angle), np.sin(angle)
    x, z = np.asarray(x, dtype=float), np.asarray(z, dtype=float)
    return c * x - s * z, s * x + c * z


@dataclass
class Smoothed:
    """Result of :func:`fit_shape` (mm, rad)."""
    coef: np.ndarray             # alpha0, k1, k2, k3, k4
    std: np.ndarray              # their standard deviations (s^2 (J^T J)^-1)
    x: np.ndarray                # the measured points
    z: np.ndarray
    residual: np.ndarray         # z_top(x_i) - z_i
    iterations: int
    L: float = L_MM
    a: float = A_MM
    extra: dict = field(default_factory=dict)

    @property
    def alpha0(self) -> float:
        return float(self.coef[0])

    @property
    def k(self) -> np.ndarray:
        return self.coef[1:]

    @property
    def n(self) -> int:
        return len(self.x)

    @property
    def residual_norm_mm(self) -> float:
        return float(np.linalg.norm(self.residual))

    @property
    def rms_mm(self) -> float:
        return float(np.sqrt(np.mean(self.residual ** 2)))

    @property
    def sigma_mm(self) -> float:
        """Residual standard deviation, sqrt(RSS / (n - 5))."""
        return float(np.sqrt(np.sum(self.residual ** 2) / max(1, self.n - N_COEF)))

    def _curve(self, n, corrected):
        """The smooth shape on ``n`` points of s; ``corrected``: alpha0 = 0."""
        c = self.coef.copy()
        if corrected:
            c[0] = 0.0
        return curve(c, self.L, self.a, n_intervals=n - 1)

    def top_surface(self, n=241, corrected=False):
        """(x_top, z_top) of the smooth shape on ``n`` points of s; ``corrected``: alpha0 = 0."""
        cv = self._curve(n, corrected)
        return cv.xt, cv.zt

    def middle_line(self, n=241, corrected=False):
        """(x, z) of the middle line on ``n`` points of s; ``corrected``: alpha0 = 0."""
        cv = self._curve(n, corrected)
        return cv.x, cv.z

    def corrected_points(self):
        """The measured points with the clamp rotation removed (alpha0 = 0): rotated by -alpha0
        about the clamp point (0, 0)."""
        return rotate(self.x, self.z, -self.alpha0)

    def tip_mm(self, corrected=True):
        """End point of the middle line (the deformed image of (L, 0))."""
        x, z = self.middle_line(corrected=corrected)
        return float(x[-1]), float(z[-1])

    def as_dict(self) -> dict:
        return {
            "alpha0_rad": self.alpha0, "k": [float(v) for v in self.k],
            "alpha0_std_rad": float(self.std[0]), "k_std": [float(v) for v in self.std[1:]],
            "n_points": self.n, "residual_norm_mm": self.residual_norm_mm, "rms_mm": self.rms_mm,
            "max_abs_residual_mm": float(np.max(np.abs(self.residual))), "iterations": self.iterations,
        }


def initial_guess(x_mm, z_mm, L=L_MM, a=A_MM) -> np.ndarray:
    """Small-angle start: z_top - a/2 = int_0^x alpha ds with s ~ x, linear least squares."""
    x = np.asarray(x_mm, dtype=float)
    A = np.stack([L * (x / L) ** (j + 1) / (j + 1) for j in range(N_COEF)], axis=1)
    c, *_ = np.linalg.lstsq(A, np.asarray(z_mm, dtype=float) - a / 2, rcond=None)
    return np.clip(c, -1.2, 1.2)


def fit_shape(x_mm, z_mm, L=L_MM, a=A_MM, max_iterations=100, tol=1e-12, coef0=None) -> Smoothed:
    """Eq. 23 fitted to measured top-surface points by Levenberg-Marquardt (see the module doc)."""
    x = np.asarray(x_mm, dtype=float)
    z = np.asarray(z_mm, dtype=float)
    if x.shape != z.shape or x.ndim != 1:
        raise SmoothingError("x and z must be 1D arrays of the same length")
    if len(x) < N_COEF + 1:
        raise SmoothingError(f"{len(x)} points cannot determine the 5 coefficients of eq. 23 with a residual "
                             f"(need at least {N_COEF + 1})")
    if len(np.unique(np.round(x, 9))) < N_COEF:
        raise SmoothingError(f"the points have only {len(np.unique(np.round(x, 9)))} distinct x positions "
                             f"(need at least {N_COEF})")
    if np.ptp(x) < 0.2 * L:
        raise SmoothingError(f"the points span only {np.ptp(x):.3g} mm in x (less than L/5 = {0.2 * L:g} mm): "
                             "the shape is not determined")
    c = initial_guess(x, z, L, a) if coef0 is None else np.asarray(coef0, dtype=float).copy()

    def resid(cc):
        try:
            zz, J = evaluate(cc, x, L, a, want_jacobian=True)
        except SmoothingError:
            return None, None
        return zz - z, J

    r, J = resid(c)
    if r is None:
        c = np.zeros(N_COEF)
        r, J = resid(c)
    lam = 1e-3
    cost = float(r @ r)
    it = 0
    for it in range(1, max_iterations + 1):
        A = J.T @ J
        g = J.T @ r
        D = np.diag(np.maximum(np.diag(A), 1e-12))
        accepted = False
        for _ in range(30):
            step = -np.linalg.solve(A + lam * D, g)
            r_new, J_new = resid(c + step)
            if r_new is not None and float(r_new @ r_new) <= cost:
                accepted = True
                break
            lam *= 10.0
        if not accepted:
            break
        c = c + step
        new_cost = float(r_new @ r_new)
        small = (cost - new_cost) <= tol * max(cost, 1e-300) or np.max(np.abs(step)) < 1e-13
        r, J, cost = r_new, J_new, new_cost
        lam = max(lam / 10.0, 1e-12)
        if small:
            break
    A = J.T @ J
    n = len(x)
    s2 = cost / (n - N_COEF)
    try:
        cond = np.linalg.cond(A)
        cov = s2 * np.linalg.inv(A)
    except np.linalg.LinAlgError:
        raise SmoothingError("the points do not determine the coefficients (singular J^T J)") from None
    if not np.isfinite(cond) or cond > 1e14:
        raise SmoothingError(f"the points do not determine the coefficients (J^T J condition number {cond:.2g})")
    return Smoothed(coef=c, std=np.sqrt(np.maximum(np.diag(cov), 0.0)), x=x, z=z, residual=r, iterations=it,
                    L=L, a=a, extra={"cond": float(cond), "cov": cov})
