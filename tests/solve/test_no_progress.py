"""The early stops of a failing Newton solve: no progress (``newton.NO_PROGRESS_AT``: ||F|| after 3
full steps above its initial value) and, in the paper model, slow contraction
(``newton.MIN_CONTRACTION``: ||F_k|| > q^(k-1) ||F_0|| for some k >= 2). On the paper model's path
into its breakdown each cuts the failed attempts short and changes nothing else: the same accepted
steps, the same last converged field and state."""
import pytest

from maepetsc.solve import newton
from maepetsc.solve.continuation import ContinuationError
from maepetsc.solve.problem import Cantilever
from tests.solve.helpers import PETSc, cfg, tip_uz_mm

# sample 4 fitted with the paper air model stops near -32.6 kA/m on this mesh (the study's steps)
BREAKDOWN = dict(sample=4, params="fitted", air="paper", h_beam=1.0, box=[60.0, 60.0, 90.0], gravity_steps=8,
                 dH0_max=5000.0, dH0_min=500.0)


def breakdown_path():
    """(last converged H0, its tip u_z in mm, accepted H0 steps, residual evaluations, failure texts)."""
    case = Cantilever(cfg(**BREAKDOWN), PETSc)
    try:
        case.solve_gravity()
        steps = []
        with pytest.raises(ContinuationError) as err:
            case.follow_H0([-40e3], on_step=lambda H0, X, its: steps.append(H0))
        return float(err.value.last_t), tip_uz_mm(case), steps, case.solver.n_residual, str(err.value)
    finally:
        case.destroy()


def test_no_progress_stop_shortens_failed_attempts_only(monkeypatch):
    monkeypatch.setitem(newton.MIN_CONTRACTION, "paper", 0.0)   # this stop alone
    last, tip, steps, n_res, msg = breakdown_path()
    monkeypatch.setattr(newton, "NO_PROGRESS_AT", 10 ** 6)      # the stop off
    last0, tip0, steps0, n_res0, _ = breakdown_path()
    assert steps == steps0 and last == last0, (steps, steps0)
    assert abs(tip - tip0) < 1e-9, (tip, tip0)
    assert last < -30e3
    assert n_res < n_res0, (n_res, n_res0)


def test_no_progress_is_named_and_converging_solves_pass():
    """The test itself: stopped at iteration 3 when ||F_3|| > ||F_0|| (named DIVERGED_NO_PROGRESS),
    not when the residual rose once and then fell (the stiff air's first full step)."""
    case = Cantilever(cfg(h_beam=2.0), PETSc)
    try:
        s = case.solver
        C = PETSc.SNES.ConvergedReason
        for it, f in enumerate([1e-3, 5e-3, 2e-3]):
            assert s._converged(s.snes, it, (1.0, 1.0, f)) == C.ITERATING
        assert s._converged(s.snes, 3, (1.0, 1.0, 1.1e-3)) == C.DIVERGED_DTOL
        assert s._failure(C.DIVERGED_DTOL).startswith("DIVERGED_NO_PROGRESS: ||F|| after 3 Newton iterations")
        for it, f in enumerate([1e-3, 5e-3, 2e-3, 9e-4, 1e-6]):
            assert s._converged(s.snes, it, (1.0, 1.0, f)) == C.ITERATING
    finally:
        case.destroy()


def test_slow_contraction_stop_shortens_failed_attempts_only(monkeypatch):
    assert newton.MIN_CONTRACTION["paper"] > 0 and newton.MIN_CONTRACTION["extension"] == 0
    last, tip, steps, n_res, msg = breakdown_path()
    monkeypatch.setitem(newton.MIN_CONTRACTION, "paper", 0.0)   # the stop off
    last0, tip0, steps0, n_res0, _ = breakdown_path()
    assert steps == steps0 and last == last0, (steps, steps0)
    assert abs(tip - tip0) < 1e-9, (tip, tip0)
    assert n_res < n_res0, (n_res, n_res0)


@pytest.mark.parametrize("air", ["paper", "extension"])
def test_slow_contraction_is_named_and_per_air_model(air):
    """Paper model: stopped at the first k >= 2 with ||F_k|| > 0.5^(k-1) ||F_0||, named
    DIVERGED_SLOW_CONTRACTION; a solve that rose in iteration 1 and halves ||F|| from there on
    passes. Extension model: off (its soft bending mode may rise 10-20x in iteration 1)."""
    case = Cantilever(cfg(h_beam=2.0, air=air), PETSc)
    try:
        s = case.solver
        C = PETSc.SNES.ConvergedReason
        slow = [1e-3, 2e-3, 0.6e-3]                       # ||F_2|| = 0.6 ||F_0|| > 0.5 ||F_0||
        for it, f in enumerate(slow[:-1]):
            assert s._converged(s.snes, it, (1.0, 1.0, f)) == C.ITERATING
        got = s._converged(s.snes, 2, (1.0, 1.0, slow[-1]))
        if air == "extension":
            assert got == C.ITERATING
            return
        assert got == C.DIVERGED_DTOL
        assert s._failure(C.DIVERGED_DTOL).startswith("DIVERGED_SLOW_CONTRACTION: ||F|| after")
        for it, f in enumerate([1e-3, 5e-3, 0.45e-3, 0.2e-3, 0.1e-3, 1e-7]):
            assert s._converged(s.snes, it, (1.0, 1.0, f)) == C.ITERATING
    finally:
        case.destroy()


def test_slow_contraction_option_turns_it_off():
    opts = PETSc.Options()
    opts["newton_min_contraction"] = 0.0
    try:
        case = Cantilever(cfg(h_beam=2.0, air="paper"), PETSc)
    finally:
        opts.delValue("newton_min_contraction")
    try:
        s = case.solver
        C = PETSc.SNES.ConvergedReason
        for it, f in enumerate([1e-3, 2e-3, 0.9e-3]):
            assert s._converged(s.snes, it, (1.0, 1.0, f)) == C.ITERATING
    finally:
        case.destroy()
