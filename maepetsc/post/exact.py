"""Closed-form references the computed fields are compared with."""
from __future__ import annotations

import numpy as np


def rectangle_mean_Hx(Mr: float, L: float = 0.06, a: float = 0.005) -> float:
    """Mean H_x (A/m) over a rigid rectangle L x a (m) magnetised uniformly along x by ``Mr`` (A/m)
    (2D, chi0 = 0): the field of the end faces' charges +-Mr; mean = (Mr / pi) (I(0) - I(L)) / (L a)
    with I(d) = int_0^a (a - s) ln(d^2 + s^2) ds (I(0) = a^2 ln a - 3 a^2 / 2)."""
    x, w = np.polynomial.legendre.leggauss(100)
    s, w = 0.5 * a * (x + 1), 0.5 * a * w
    I0 = a * a * np.log(a) - 1.5 * a * a
    IL = np.sum(w * (a - s) * np.log(L * L + s * s))
    return float(Mr / np.pi * (I0 - IL) / (L * a))
