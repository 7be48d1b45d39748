"""Shape smoothing (paper eqs. 22-23) and the measurement file format."""
import numpy as np
import pytest

from maepetsc.fit import smoothing as sm
from maepetsc.model.config import ConfigError
from maepetsc.fit.measurements import HEADER, read_csv, write_csv

L, A = 60.0, 5.0


def arc_top(alpha0, k1, s):
    """Top surface of a circular arc (alpha linear in s), closed form, independent of the module."""
    al = alpha0 + k1 * s / L
    R = L / k1
    x = R * (np.sin(al) - np.sin(alpha0))
    z = R * (np.cos(alpha0) - np.cos(al))
    return x - A / 2 * np.sin(al), z + A / 2 * np.cos(al)


def quartic_top(coef, n=400_001):
    """Top surface of eq. 23 by a fine trapezoid integration in the test (not the module's)."""
    s = np.linspace(0.0, L, n)
    t = s / L
    al = sum(c * t ** j for j, c in enumerate(coef))
    ds = s[1] - s[0]
    x = np.concatenate([[0.0], np.cumsum(0.5 * (np.cos(al[1:]) + np.cos(al[:-1])) * ds)])
    z = np.concatenate([[0.0], np.cumsum(0.5 * (np.sin(al[1:]) + np.sin(al[:-1])) * ds)])
    return x - A / 2 * np.sin(al), z + A / 2 * np.cos(al)


def test_circular_arc_is_recovered_exactly():
    xt, zt = arc_top(0.03, -0.6, np.linspace(0.0, L, 45))
    r = sm.fit_shape(xt, zt)
    np.testing.assert_allclose(r.coef, [0.03, -0.6, 0.0, 0.0, 0.0], atol=1e-8)
    assert r.rms_mm < 1e-8


@pytest.mark.parametrize("coef", [[0.01, -1.2, 0.6, 0.3, -0.2], [-0.02, 0.5, 0.2, -0.45, 0.12],
                                  [0.0, -0.35, 0.3, -0.05, -0.04]])
def test_known_quartic_is_recovered_within_its_uncertainty(coef):
    xf, zf = quartic_top(coef)
    rng = np.random.default_rng(7)
    x = np.sort(rng.uniform(0.3, xf[-1] - 0.2, 400))
    sigma = 0.02
    z = np.interp(x, xf, zf) + rng.normal(0.0, sigma, len(x))
    r = sm.fit_shape(x, z)
    err = (r.coef - np.array(coef)) / r.std
    assert np.all(np.abs(err) < 4.0), (r.coef, coef, r.std)
    # informative, not just wide error bars: the smooth shape is much closer than the noise
    assert r.std[0] < 0.005 and np.all(r.std < 0.2)
    xs = np.linspace(1.0, xf[-1] - 1.0, 200)
    assert np.max(np.abs(sm.evaluate(r.coef, xs) - np.interp(xs, xf, zf))) < 0.5 * sigma
    assert r.sigma_mm == pytest.approx(sigma, rel=0.15)
    # and without noise the shape is recovered to the integration error of the test's own rule
    r0 = sm.fit_shape(x, np.interp(x, xf, zf))
    np.testing.assert_allclose(r0.coef, coef, atol=2e-4)
    assert r0.rms_mm < 1e-4


def test_alpha0_correction_is_the_rigid_rotation_to_a_horizontal_clamp():
    s = np.linspace(0.0, L, 50)
    xt, zt = arc_top(0.04, -0.8, s)                  # a clamp tilted by 0.04 rad
    r = sm.fit_shape(xt, zt)
    assert r.alpha0 == pytest.approx(0.04, abs=1e-8)
    xc, zc = r.corrected_points()
    xa, za = arc_top(0.0, -0.8, s)                   # the same arc from a horizontal clamp
    np.testing.assert_allclose(xc, xa, atol=1e-9)
    np.testing.assert_allclose(zc, za, atol=1e-9)
    xs, zs = r.top_surface(n=121, corrected=True)
    xa, za = arc_top(0.0, -0.8, np.linspace(0.0, L, 121))
    np.testing.assert_allclose(zs, za, atol=1e-9)
    assert zs[0] == pytest.approx(A / 2)


def test_model_jacobian_matches_finite_differences():
    c = np.array([0.02, -0.5, 0.1, -0.2, 0.05])
    x = np.linspace(-1.0, 70.0, 37)                 # also beyond both ends (tangent continuation)
    _, J = sm.evaluate(c, x, want_jacobian=True)
    Jfd = np.stack([(sm.evaluate(c + d, x) - sm.evaluate(c - d, x)) / 2e-6 for d in 1e-6 * np.eye(5)], axis=1)
    np.testing.assert_allclose(J, Jfd, atol=2e-3 * np.abs(J).max())


@pytest.mark.parametrize("x, message", [
    (np.linspace(0, 50, 4), "at least 6"),
    (np.full(20, 30.0), "distinct x"),
    (np.linspace(20, 25, 30), "span only"),
])
def test_smoothing_refuses_undetermined_shapes(x, message):
    with pytest.raises(sm.SmoothingError, match=message):
        sm.fit_shape(x, np.full(len(x), 2.5))


# ------------------------------------------------------------------------- measurement files

def test_reader_groups_repeated_measurements_in_any_column_order(tmp_path):
    f = tmp_path / "m.csv"
    f.write_text("# laser profiles\nx_mm,z_top_mm,sample,H0_A_per_m\n"
                 "2.0,2.4,2,0\n1.0,2.5,2,0\n\n2.0,2.41,2,0\n# repeat\n1.0,2.7,2,20000\n5,3.1,1,-40000\n")
    m = read_csv(str(f))
    assert m.samples == [1, 2] and m.fields(2) == [0.0, 20000.0]
    x, z = m.points(2, 0.0)
    np.testing.assert_array_equal(x, [1.0, 2.0, 2.0])           # sorted, repeats kept
    np.testing.assert_array_equal(z, [2.5, 2.4, 2.41])
    assert m.n_points() == 5


def test_writer_and_reader_round_trip(tmp_path):
    rows = [(3, -40000.0, 0.5 * i, 2.5 - 0.01 * i) for i in range(10)] + [(3, 0.0, 1.0, 2.0)]
    write_csv(str(tmp_path / "m.csv"), rows, comments=["test"])
    m = read_csv(str(tmp_path / "m.csv"))
    assert sorted(m.rows()) == sorted(rows)


@pytest.mark.parametrize("body, message", [
    ("", "is empty"),
    ("# only a comment\n", "is empty"),
    (HEADER + "\n", "no data rows"),
    ("sample,H0,x_mm,z_top_mm\n2,0,1,2\n", ":1: unknown column 'H0'"),
    ("sample,H0_A_per_m,x_mm\n2,0,1\n", ":1: the header lacks the column 'z_top_mm'"),
    ("sample,H0_A_per_m,x_mm,x_mm,z_top_mm\n", ":1: column 'x_mm' appears twice"),
    (HEADER + "\n2,0,1.0\n", ":2: 3 values, expected 4"),
    (HEADER + "\n2,0,1.0,2.0\n2,0,1.5,abc\n", ":3: column z_top_mm: 'abc' is not a number"),
    (HEADER + "\n2,0,nan,2.0\n", ":2: column x_mm: 'nan' is not finite"),
    (HEADER + "\n5,0,1.0,2.0\n", ":2: column sample: '5' is not one of the samples"),
    (HEADER + "\n2.5,0,1.0,2.0\n", ":2: column sample"),
    (HEADER + "\n2,-40,1.0,2.0\n", ":2: column H0_A_per_m: -40 A/m is tiny"),
    (HEADER + "\n2,0,0.05,2.0\n2,0,120,2.0\n", ":3: column x_mm: 120 mm is outside"),
    (HEADER + "\n2,0,10,-90\n", ":2: column z_top_mm: -90 mm cannot be reached"),
])
def test_reader_rejects_malformed_files_with_file_line_and_column(tmp_path, body, message):
    f = tmp_path / "bad.csv"
    f.write_text(body)
    with pytest.raises(ConfigError) as e:
        read_csv(str(f))
    msg = str(e.value)
    assert message in msg and "\n" not in msg, msg
    assert str(f) in msg


def test_reader_reports_a_missing_file():
    with pytest.raises(ConfigError, match="not found"):
        read_csv("/nonexistent/m.csv")
