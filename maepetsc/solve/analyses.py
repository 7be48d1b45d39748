"""Analyses about a solved equilibrium, for the command line and the Python API alike: the modal
analysis (:mod:`maepetsc.solve.modes`) and the ring-down (:mod:`maepetsc.solve.ringdown`), each
adding its keys to the solve's :class:`~maepetsc.solve.result.SolveResult`.
"""
from __future__ import annotations

import math

from maepetsc.model.config import ConfigError, validate_modes
from maepetsc.solve import modes as modesmod, petsc, ringdown as rdmod
from maepetsc.solve.modes import ModalError

RINGDOWN_FRAMES_PER_PERIOD = 8     # states of the ring-down kept for DIR/ringdown.pvd
RINGDOWN_MAX_FRAMES = 400


def prepare_modes(cfg, extra: dict) -> None:
    """Check a modal run before any work (ConfigError): its keys (``n_modes``, ``eta``, ...), a
    deformable body, SLEPc available."""
    validate_modes(extra)
    if cfg.rigid:
        raise ConfigError("rigid = true: the body does not deform, it has no modes")
    try:
        petsc.init_slepc()
    except RuntimeError as e:
        raise ConfigError(str(e)) from None


def check_mode_count(n_modes: int):
    """An ``on_case`` check for :func:`maepetsc.solve.driver.solve`: the mesh has that many modes."""
    def check(case):
        try:
            modesmod.check_n_modes(n_modes, modesmod.mass_rank(case.spaces, case.mesh))
        except ValueError as e:
            raise ConfigError(str(e)) from None
    return check


def modes(solution, n_modes: int, eta_Pa_s: float = 0.0, log=None):
    """The natural frequencies, mode shapes and (with ``eta_Pa_s`` > 0) Q factors about the
    solution's equilibrium. Returns the :class:`~maepetsc.solve.modes.ModalResult`; the solution's
    result gains its keys (``frequencies_Hz``, ``modes``, ``modal``, timings)."""
    log = log or (lambda s: None)
    res = solution.result
    log(f"equilibrium at H0 = {res.H0_A_per_m:g} A/m: tip uz = {res.tip_uz_mm:.4f} mm, "
        f"{res.timings_s['total_s']:.2f} s")
    mr = modesmod.modal_analysis(solution.case, n_modes, eta_Pa_s, log=log)
    for k, m in enumerate(mr.modes):
        q = f", f_damped = {m.f_damped_Hz:.4f} Hz, Q = {m.Q:.4g}" if m.Q is not None else ""
        mo = m.motion or {}
        frac = f"  axial {mo.get('axial', 0):4.0%} transverse {mo.get('transverse', 0):4.0%}" if mo else ""
        log(f"mode {k + 1}: {m.f_Hz:10.4f} Hz  {m.kind:<10s} residual {m.residual:.1e}{frac}"
            f"{' COMPLEX' if m.complex else ''}{q}")
    tm = res.timings_s
    log(f"modal analysis ({mr.problem_type}, {mr.info['numeric_factorizations']} numeric factorization(s)): "
        f"{mr.timings_s['modes_s']:.2f} s; equilibrium {tm['total_s']:.2f} s")
    solution.result = res.with_analysis(mr.to_json(), timings_s=dict(equilibrium_s=tm["total_s"],
                                                                      modes_s=mr.timings_s["modes_s"],
                                                                      modes=mr.timings_s))
    return mr


def ringdown(solution, modal, eta_Pa_s: float, periods: float, steps_per_period: int, tip_mm: float, log=None,
             frames: bool = False):
    """The free oscillation after a released tip displacement about the solution's equilibrium
    (``modal``: its :func:`modes`, the first mode sets the time step and the length), its frequency
    and Q against the first mode's; ``frames``: keep the beam's states for an animation (about
    ``RINGDOWN_FRAMES_PER_PERIOD`` per period, at most ``RINGDOWN_MAX_FRAMES``). Returns the
    :class:`~maepetsc.solve.ringdown.Ringdown`; the
    solution's result gains its keys (``ringdown_f_Hz``, ``ringdown_Q``, ``ringdown_vs_modal``, ...)."""
    log = log or (lambda s: None)
    m1 = modal.modes[0]
    f_ref = m1.f_damped_Hz if m1.f_damped_Hz is not None else m1.f_Hz
    if not f_ref > 0:
        raise ModalError(f"the first mode does not oscillate (f = {f_ref:g} Hz): no ring-down")
    period = 1.0 / f_ref
    every = max(1, steps_per_period // RINGDOWN_FRAMES_PER_PERIOD,
                int(math.ceil(periods * steps_per_period / RINGDOWN_MAX_FRAMES)))
    rd = rdmod.ringdown(solution.case, eta_Pa_s, period / steps_per_period, periods * period, tip_mm=tip_mm,
                        t_skip_s=period, log=log, frame_every=every if frames else 0)
    vs = {"f_modal_Hz": f_ref, "Q_modal": m1.Q, "f_rel_diff": rd.f_Hz / f_ref - 1.0,
          "Q_rel_diff": (rd.Q / m1.Q - 1.0) if (rd.Q and m1.Q) else None}
    log(f"ring-down vs mode 1: f {100 * vs['f_rel_diff']:+.3f} %"
        + (f", Q {100 * vs['Q_rel_diff']:+.2f} %" if rd.Q and m1.Q else ""))
    solution.result = solution.result.with_analysis({**rd.to_json(), "ringdown_vs_modal": vs},
                                                    timings_s={"ringdown_s": rd.timings_s["ringdown_s"]})
    return rd
