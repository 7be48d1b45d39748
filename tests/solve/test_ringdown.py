"""Ring-down (maepetsc.solve.ringdown): the signal analysis, and the transient against the modes."""
import math

import numpy as np
import pytest

from maepetsc.solve import modes, ringdown
from tests.solve.helpers import PETSc, cfg, solved_case


def test_decay_fit_recovers_a_damped_sine():
    """f and sigma of A exp(-sigma t) cos(2 pi f t + p) + a faster, faster-decaying mode, sampled
    at 40 points per period: recovered to 1e-3 (f) and 1e-2 (sigma) after the first period."""
    f, sigma = 8.0, 0.9
    t = np.arange(0, 12 / f, 1 / (40 * f))
    s = np.exp(-sigma * t) * np.cos(2 * math.pi * f * t + 0.3) + 0.03 * np.exp(-20 * t) * np.cos(2 * math.pi * 50 * t)
    fd, sg, half = ringdown.decay_fit(t, s, t_skip=1 / f)
    assert fd == pytest.approx(f, rel=1e-3) and sg == pytest.approx(sigma, rel=1e-2) and half >= 20
    with pytest.raises(ValueError, match="zero crossings"):
        ringdown.decay_fit(t, np.exp(-t), 0.0)


def test_ringdown_matches_the_first_mode():
    """Sample 4 fitted, -20 kA/m with gravity, eta = 900 Pa s (Q about 26), released from a 0.2 mm
    tip displacement, 40 steps per period: the transient's frequency and Q (logarithmic decrement)
    against the first mode of the PEP. Measured: f -0.20 % (generalized-alpha's period
    elongation, (omega dt)^2 / 12 = 0.21 %), Q +0.25 %; asserted 0.5 % and 0.75 % (2.5x and 3x)."""
    case = solved_case(cfg(sample=4, params="fitted", H0=-20e3, h_beam=2.5, box=[20.0, 20.0, 30.0]),
                       comm=PETSc.COMM_SELF)
    eta = 900.0
    m1 = modes.modal_analysis(case, 1, eta_Pa_s=eta).modes[0]
    T = 1.0 / m1.f_damped_Hz
    rd = ringdown.ringdown(case, eta, T / 40, 12 * T, tip_mm=0.2, t_skip_s=T)
    assert rd.tip_duz_mm[0] == pytest.approx(0.2, rel=1e-9)
    assert rd.info["iteration_matrices"] <= 3                # start-up shifts, then one matrix
    assert abs(rd.f_Hz / m1.f_damped_Hz - 1) < 0.005
    assert abs(rd.Q / m1.Q - 1) < 0.0075, (rd.Q, m1.Q)
    case.destroy()


def test_q_is_undefined_undamped_and_scales_as_one_over_eta():
    """eta = 0: the signal decays only by the integrator's own dissipation, so no Q is reported
    (None; JSON null); damped, Q ~ 1/eta (Kelvin-Voigt: Q = 1 / (tau omega) to first order in the
    damping ratio, here 0.02): halving eta doubles the ring-down's Q."""
    case = solved_case(cfg(sample=4, params="fitted", H0=-20e3, h_beam=2.5, box=[20.0, 20.0, 30.0]),
                       comm=PETSc.COMM_SELF)
    T = 1.0 / modes.modal_analysis(case, 1).modes[0].f_Hz
    run = {eta: ringdown.ringdown(case, eta, T / 24, 8 * T, tip_mm=0.2, t_skip_s=T) for eta in (0.0, 450.0, 900.0)}
    und = run[0.0]
    assert und.Q is None and und.log_decrement is None
    assert und.to_json()["ringdown_Q"] is None
    assert abs(und.info["decay_rate_per_s"]) < 0.05 * run[450.0].info["decay_rate_per_s"]   # noise-level
    assert run[450.0].Q > 10 and run[450.0].Q / run[900.0].Q == pytest.approx(2.0, rel=0.02)
    case.destroy()
