"""The hard-magnetic elastica, the 1D reference of the ideal-magnet cantilever (Wang et al.,
JMPS 142 (2020); the benchmark of Zhao et al., JMPS 124 (2019)): an inextensible, unshearable
Euler-Bernoulli cantilever, clamped at s = 0 along +x, magnetised along its axis (remanence Mr,
A/m), in a uniform field H0 (A/m) at ``phi_deg`` from +x, without gravity:

    EI theta'' + c sin(phi - theta) = 0,   theta(0) = 0,   theta'(L) = 0,   c = mu0 Mr H0 A,

with A and EI the section's area and bending stiffness (per unit width in the 2D model: A = a,
EI = E a^3 / 12). SI units throughout (m, rad).

>>> t = elastica_tip(L_m=1.0, EI=1.0, c_per_m=1e-6, phi_deg=90.0)
>>> round(t.theta_rad / 5e-7, 6)                    # small load: theta_L = c L^2 / (2 EI)
1.0
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

MU0 = 4e-7 * math.pi
K_L2_MAX = 500.0     # the largest c L^2 / EI the shooting resolves (exp(sqrt(500)) 1e-12 ~ 5e-3)


@dataclass(frozen=True)
class ElasticaTip:
    """The tip of the elastica: its angle (rad) and its displacement from (L, 0), m."""
    theta_rad: float
    ux_m: float
    uz_m: float


def _shoot(theta_L, k, phi, L, n):
    """Integrate from the tip (theta = theta_L, theta' = 0) to the clamp: (theta(0), x(L), z(L))
    with x, z measured from the clamp (RK4 on theta'' = -k sin(phi - theta), x' = cos, z' = sin)."""
    h = -L / n
    th, dth, x, z = theta_L, 0.0, 0.0, 0.0

    def f(th, dth):
        return dth, -k * math.sin(phi - th)

    for _ in range(n):
        a1, b1 = f(th, dth)
        a2, b2 = f(th + 0.5 * h * a1, dth + 0.5 * h * b1)
        a3, b3 = f(th + 0.5 * h * a2, dth + 0.5 * h * b2)
        a4, b4 = f(th + h * a3, dth + h * b3)
        c1, c2, c3, c4 = (math.cos(th), math.cos(th + 0.5 * h * a1), math.cos(th + 0.5 * h * a2),
                          math.cos(th + h * a3))
        s1, s2, s3, s4 = (math.sin(th), math.sin(th + 0.5 * h * a1), math.sin(th + 0.5 * h * a2),
                          math.sin(th + h * a3))
        x -= h / 6 * (c1 + 2 * c2 + 2 * c3 + c4)      # the path runs backwards: add the segment forwards
        z -= h / 6 * (s1 + 2 * s2 + 2 * s3 + s4)
        th += h / 6 * (a1 + 2 * a2 + 2 * a3 + a4)
        dth += h / 6 * (b1 + 2 * b2 + 2 * b3 + b4)
    return th, x, z


def elastica_tip(L_m: float, EI: float, c_per_m: float, phi_deg: float = 90.0, n: int = 2000) -> ElasticaTip:
    """The tip of the hard-magnetic elastica (module docstring) for the magnetic couple per length
    ``c_per_m`` = mu0 Mr H0 A (N, i.e. N m / m) and the field's angle ``phi_deg`` in (0, 180):
    the branch that turns towards the field: shots from the tip (RK4, ``n`` steps) bracket theta(L)
    on a log scale of phi - theta(L), then bisection; for c L^2 / EI up to ``K_L2_MAX`` (the Zhao
    beam at 50 mT: 32)."""
    phi = math.radians(phi_deg)
    if not 0.0 < phi < math.pi:
        raise ValueError(f"phi_deg = {phi_deg!r}: the field must point into (0, 180) degrees")
    k = c_per_m / EI
    if k * L_m ** 2 > K_L2_MAX:
        # phi - theta grows like exp(sqrt(k) (L - s)) from the tip: beyond this a tip angle 1e-12 off
        # the field's does not stay near it to the clamp, and the tip angle is the field's to round-off
        raise ValueError(f"elastica: c L^2 / EI = {k * L_m ** 2:.3g} is too large to shoot (> {K_L2_MAX:g})")
    # theta(0) of the shot from a tip angle phi - d: positive for a tiny d (the beam stays along the
    # field until near the clamp), falling through 0 at the solution as d grows; beyond it the shots
    # oscillate, so the first sign change on a log scale of d brackets the branch, then bisection
    prev = None
    for d in phi * np.logspace(-12.0, 0.0, 97):
        if _shoot(phi - d, k, phi, L_m, n)[0] <= 0.0:
            break
        prev = d
    if prev is None:
        raise ValueError(f"elastica: no tip angle found for c L^2 / EI = {k * L_m ** 2:.3g}")
    lo, hi = phi - d, phi - prev
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        if _shoot(mid, k, phi, L_m, n)[0] > 0.0:     # the clamp angle comes out positive: too large
            hi = mid
        else:
            lo = mid
    theta_L = 0.5 * (lo + hi)
    _, x, z = _shoot(theta_L, k, phi, L_m, n)
    return ElasticaTip(theta_L, x - L_m, z)


def elastica_tips(L_m, a_m, E_Pa, Mr_A_per_m, H0_A_per_m, phi_deg=90.0) -> list[ElasticaTip]:
    """Tips of the 2D model's beam (per unit width: A = a, EI = E a^3 / 12) at each field of
    ``H0_A_per_m`` (a list)."""
    EI = E_Pa * a_m ** 3 / 12.0
    return [elastica_tip(L_m, EI, MU0 * Mr_A_per_m * H * a_m, phi_deg) for H in np.atleast_1d(H0_A_per_m)]


def _by_tip_angle(theta_L, phi, nodes):
    """(k L^2, x/L, z/L) of the elastica whose tip angle is ``theta_L`` (rad) in a field at ``phi``:
    the first integral theta'^2 / 2 = k (cos(phi - theta_L) - cos(phi - theta)) as quadratures over
    w = phi - theta = w_L + (phi - w_L) v^2 (smooth in v; graded intervals towards v = 0, where the
    integrand peaks over v ~ sqrt(w_L) when the tip is near the field)."""
    t, wt = nodes
    wL = phi - theta_L
    span = phi - wL
    v0 = min(0.5, math.sqrt(wL / phi))
    edges = np.unique(np.concatenate([[0.0], v0 * 2.0 ** np.arange(0, 1 - math.log2(v0) if v0 < 1 else 1), [1.0]]))
    edges = edges[edges <= 1.0]
    a, b = edges[:-1, None], edges[1:, None]
    v = (0.5 * (b - a) * (t + 1) + a).ravel()
    dv = (0.5 * (b - a) * wt).ravel()
    w = wL + span * v ** 2
    g = span * v / np.sqrt(np.sin(0.5 * (w + wL)) * np.sin(0.5 * span * v ** 2))   # d sigma / dv, sigma = sqrt(k) s
    sigma = np.sum(dv * g)
    th = phi - w
    return sigma ** 2, np.sum(dv * g * np.cos(th)) / sigma, np.sum(dv * g * np.sin(th)) / sigma


def elastica_curve(theta_tip_rad, phi_deg: float = 90.0, n: int = 24):
    """The elastica parametrised by its tip angle: arrays (load k L^2 = c L^2 / EI, tip x/L, tip z/L)
    at each tip angle of ``theta_tip_rad`` in (0, phi) (``n``-point Gauss per graded interval)."""
    phi = math.radians(phi_deg)
    if not 0.0 < phi < math.pi:
        raise ValueError(f"phi_deg = {phi_deg!r}: the field must point into (0, 180) degrees")
    nodes = np.polynomial.legendre.leggauss(n)
    out = np.array([_by_tip_angle(float(t), phi, nodes) for t in np.atleast_1d(theta_tip_rad)])
    return out[:, 0], out[:, 1], out[:, 2]


def elastica_at_loads(loads, phi_deg: float = 90.0):
    """The elastica's tip at each dimensionless load k L^2 = mu0 Mr H0 A L^2 / EI of ``loads`` (>= 0):
    arrays (tip angle, rad; x/L; z/L), by bisection of :func:`elastica_curve` on log(phi - theta_L)
    (the load grows monotonically with the tip angle on the branch a load path follows)."""
    phi = math.radians(phi_deg)
    nodes = np.polynomial.legendre.leggauss(24)
    res = []
    for lam in np.atleast_1d(np.asarray(loads, dtype=float)):
        if not lam >= 0.0:
            raise ValueError(f"load {lam!r}: expected a finite load >= 0")
        if lam == 0.0:
            res.append((0.0, 1.0, 0.0))
            continue
        lo, hi = math.log(phi * 1e-15), math.log(phi)       # log of phi - theta_L: large load at lo
        if _by_tip_angle(phi - math.exp(lo), phi, nodes)[0] < lam:
            raise ValueError(f"elastica: load {lam:.3g} beyond the tip angle's resolution")
        for _ in range(100):
            mid = 0.5 * (lo + hi)
            if _by_tip_angle(phi - math.exp(mid), phi, nodes)[0] > lam:
                lo = mid
            else:
                hi = mid
            if hi - lo < 1e-13:
                break
        thL = phi - math.exp(0.5 * (lo + hi))
        _, x, z = _by_tip_angle(thL, phi, nodes)
        res.append((thL, x, z))
    out = np.array(res)
    return out[:, 0], out[:, 1], out[:, 2]
