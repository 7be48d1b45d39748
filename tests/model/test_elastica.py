"""The elastica by its tip angle (:func:`elastica_curve`, :func:`elastica_at_loads`): the quadrature of
the first integral against the shooting of :func:`elastica_tip`, the small-load limits, the length."""
import math

import numpy as np
import pytest

from maepetsc.model.elastica import elastica_at_loads, elastica_curve, elastica_tip


@pytest.mark.parametrize("phi", [pytest.param(45.0, marks=pytest.mark.slow), 90.0,
                                 pytest.param(135.0, marks=pytest.mark.slow), pytest.param(170.0, marks=pytest.mark.slow)])
def test_the_tip_at_a_load_is_the_shootings(phi):
    """Two independent routes (RK4 shooting with bisection; Gauss quadrature of the first integral
    with bisection on the tip angle) agree to 1e-9 from small loads to the Zhao beam's 32 and beyond."""
    loads = [0.05, 1.0, 5.0, 32.0, 120.0]
    th, x, z = elastica_at_loads(loads, phi)
    for lam, a, xx, zz in zip(loads, th, x, z):
        r = elastica_tip(1.0, 1.0, lam, phi)
        assert a == pytest.approx(r.theta_rad, abs=1e-9)
        assert xx == pytest.approx(1.0 + r.ux_m, abs=1e-9)
        assert zz == pytest.approx(r.uz_m, abs=1e-9)


def test_curve_limits_and_monotone_load():
    """theta_L = lam / 2 sin(phi) and z/L = lam / 3 sin(phi) for a small load lam; the load grows with
    the tip angle (the inversion's premise); the tip stays within the length; zero load is straight."""
    phi = 135.0
    small = 1e-4
    th, x, z = elastica_at_loads([small], phi)
    s = math.sin(math.radians(phi))
    assert th[0] == pytest.approx(small * s / 2, rel=1e-3)
    assert z[0] == pytest.approx(small * s / 3, rel=1e-3)
    lam, xc, zc = elastica_curve(np.linspace(0.01, math.radians(phi) - 1e-6, 60), phi)
    assert np.all(np.diff(lam) > 0)
    assert np.all(xc ** 2 + zc ** 2 < 1.0)
    assert [list(v) for v in elastica_at_loads([0.0], 90.0)] == [[0.0], [1.0], [0.0]]
    with pytest.raises(ValueError, match="load"):
        elastica_at_loads([-1.0], 90.0)
    with pytest.raises(ValueError, match="phi_deg"):
        elastica_curve([0.1], 180.0)
