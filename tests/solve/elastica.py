"""Kirchhoff elastica of a cantilever under a distributed magnetic couple (reference solutions).

A beam of length L, clamped at s = 0 along +x, remanence at the angle phi_M(s) to its axis,
in a uniform field at phi_H (no gravity, chi0 = 0): the couple per unit length is
mu0 Mr H0 a sin(phi_H - phi_M - theta) and EI = E a^3 / 12 per unit width, so

    theta'' = -(q / L^2) sin(phi_H - phi_M(s) - theta),  theta(0) = 0,  theta'(L) = 0,
    q = 12 mu0 Mr H0 L^2 / (E a^2).

Solved by shooting on theta'(0) with RK4 (the segment boundaries of a piecewise phi_M on
the grid, so each step sees a smooth right-hand side) and Newton on the variational
equation, continued in q from 0 (the branch the load path follows). Plain numpy.
"""
import math

import numpy as np

MU0 = 4e-7 * math.pi


def q_number(Mr_A_per_m, H0_A_per_m, E_Pa, L_m, a_m):
    """q = 12 mu0 Mr H0 L^2 / (E a^2)."""
    return 12 * MU0 * Mr_A_per_m * H0_A_per_m * L_m ** 2 / (E_Pa * a_m ** 2)


def _rhs(s, y, q, phi_H, phi_M):
    th, w, dth, dw = y
    arg = phi_H - phi_M(s) - th
    return np.array([w, -q * math.sin(arg), dw, q * math.cos(arg) * dth])


def _shoot(k0, q, phi_H, phi_M, n):
    """Integrate from s = 0 with theta'(0) = k0 (s in units of L): (theta, theta') on the grid
    and d theta'(1) / d k0."""
    h = 1.0 / n
    y = np.array([0.0, k0, 0.0, 1.0])
    th = np.empty(n + 1)
    th[0] = 0.0
    for i in range(n):
        s = i * h
        # evaluate phi_M inside the step so a jump on a grid node is never straddled
        f = lambda t, y: _rhs(min(max(t, s + 1e-12 * h), s + h - 1e-12 * h), y, q, phi_H, phi_M)
        k1 = f(s, y)
        k2 = f(s + h / 2, y + h / 2 * k1)
        k3 = f(s + h / 2, y + h / 2 * k2)
        k4 = f(s + h, y + h * k3)
        y = y + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        th[i + 1] = y[0]
    return th, y[1], y[3]


def solve(q, phi_H_deg, phi_M_deg, n=800, steps=20):
    """Tip of the elastica in units of L: (x_tip, z_tip) of the centre line, and theta(s) on
    n + 1 points. ``phi_M_deg``: a number or a function of s in [0, 1] (degrees)."""
    phi_H = math.radians(phi_H_deg)
    phi_M = (lambda s: math.radians(phi_M_deg)) if not callable(phi_M_deg) else \
        (lambda s: math.radians(phi_M_deg(s)))
    k0 = 0.0
    for j in range(1, steps + 1):
        qj = q * j / steps
        for _ in range(50):
            th, w1, dw1 = _shoot(k0, qj, phi_H, phi_M, n)
            dk = -w1 / dw1
            k0 += dk
            if abs(dk) < 1e-13 * max(1.0, abs(k0)):
                break
        else:
            raise RuntimeError(f"elastica shooting did not converge at q = {qj}")
    th, _, _ = _shoot(k0, q, phi_H, phi_M, n)
    # Simpson's rule for x = int cos theta, z = int sin theta
    w = np.ones(n + 1)
    w[1:-1:2], w[2:-1:2] = 4.0, 2.0
    w /= 3.0 * n
    return float(w @ np.cos(th)), float(w @ np.sin(th)), th
