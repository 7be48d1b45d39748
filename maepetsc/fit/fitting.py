"""Material parameters from measured shapes, with the FE model in the loop (paper section 5.2).

Per sample, ``G``, ``Mr`` and ``chi0`` (any subset, ``estimate``) are found by nonlinear least
squares on the vertical residuals ``z_model_top(x_i) - z_i`` of all measured points of the
sample's fields. Two schemes:

* ``joint`` (default): all requested parameters from all fields at once. It uses every
  shape's information on every parameter (the field shapes carry information on G too) and
  its covariance is the honest one, correlations included.
* ``staged``: the paper's scheme: G from the H0 = 0 shapes, then Mr and chi0 from the
  H0 != 0 shapes with G fixed (the paper's alternation of Mr at chi0 = 0 and chi0 at fixed Mr
  converges to this joint stage-2 fit). The uncertainty of G is propagated into the stage-2
  covariance (the stage-2 sensitivity to G is computed too), otherwise the stage-2 standard
  deviations would be too small.

The clamp angle (``alpha0``):

* ``fit`` (default): one rigid rotation ``alpha0`` of the model's top surface about the clamp
  point (0, 0) per field, a nuisance parameter fitted with the material parameters (no extra
  solve: its derivative is the rotation's).
* ``smoothing``: the paper's correction: the measured points are rotated by ``-alpha0`` of the
  eq. 23 smoothing (alpha0 = 0) and the model is compared with them as they are. Measured on
  FE shapes of a rigidly clamped beam (sample 2, h_beam 1 mm), eq. 23 finds alpha0 = -0.23 deg
  at H0 = 0 and -0.49 deg at -40 kA/m: the 2D continuum's clamp zone (shear, warping) is not
  the Euler-Bernoulli middle line of eq. 22, so this correction tilts the data by up to
  ~0.5 mm at the tip and biases the estimates. Kept for comparison with the paper.
* ``none``: the points are used as measured (a perfect clamp).

Solves and derivatives (:mod:`maepetsc.fit.forward`): one mesh and one
:class:`maepetsc.solve.problem.Cantilever` for the whole fit (every sample, every parameter value).
The solver works in units scaled by G (:mod:`maepetsc.model.units`); a new G changes only the
material vector and the scale of psi-bar, so a state converged at G_old is a warm start at
G_new after psi-bar *= sqrt(G_old/G_new).
Each trial parameter value is solved by Newton from the last accepted state of the same
field (typically 2-4 iterations instead of a load path); if Newton fails, by a short
homotopy in the parameters from that state. The derivatives are exact sensitivities of the
discrete solution, ``dX/dp = -J^-1 dR/dp`` with J assembled and factorised once at the
converged state (dR/dp by central differences of the residual at fixed state: residual
evaluations only), so one Levenberg-Marquardt iteration costs one warm-started Newton solve,
one factorisation and a few back-substitutions per field.

Uncertainty: ``s^2 = RSS / (n - p)`` (p includes the alpha0's) and ``Cov = s^2 (J^T J)^-1``
at the solution (Gaussian, independent, equal-variance errors at the measured points).
Requests that the data cannot answer are refused before any solve (ConfigError, exit 2),
e.g. Mr or chi0 from H0 = 0 shapes only; a singular ``J^T J`` is refused after the first solve.

With two samples or more, the material laws are fitted to the estimates (:mod:`maepetsc.fit.laws`).
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np

from maepetsc.fit import elastic, measurements as measmod
from maepetsc.fit.forward import Forward, model_z, PARAMS, sample_cfg
from maepetsc.fit.keys import ALPHA0_MODES, FIT_KEY_NAMES, FIT_KEYS, NOT_INPUTS, SCHEMES, SOLVE_KEYS_IN_FIT
from maepetsc.fit.laws import fit_laws
from maepetsc.fit.leastsq import FieldData, Problem
from maepetsc.fit.names import ALL_JSON_NAMES, hkey, JSON_NAMES
from maepetsc.fit.smoothing import fit_shape, SmoothingError
from maepetsc.model import config as cfgmod, materials
from maepetsc.model.config import ConfigError, Key
from maepetsc.model.geometry import Beam, beam_of
from maepetsc.solve import perf

__all__ = ["FitResult", "JSON_NAMES", "SampleFit", "check_request", "fit_sample", "prepare_fields", "run",
           "split_config"]



# --------------------------------------------------------------------------- configuration

def split_config(raw: dict, source: str = "") -> tuple[dict, dict, dict | None]:
    """(fit keys, solve keys, synthetic table or None) of a TOML/CLI dict, validated."""
    fit, solve, synth = {k.name: k.default for k in FIT_KEYS}, {}, None
    where = f" in {source}" if source else ""
    for name, v in raw.items():
        if name == "synthetic":
            if not isinstance(v, dict):
                raise ConfigError(f"synthetic = {v!r}{where}: expected a table [synthetic]")
            synth = v
        elif name in FIT_KEY_NAMES:
            fit[name] = _coerce_fit(FIT_KEY_NAMES[name], v)
        elif name in SOLVE_KEYS_IN_FIT:
            solve[name] = v
        else:
            allowed = sorted(set(FIT_KEY_NAMES) | set(SOLVE_KEYS_IN_FIT) | {"synthetic"})
            raise ConfigError(f"unknown key {name!r}{where} for fit (allowed: {', '.join(allowed)})")
    est = fit["estimate"]
    names = [s.strip() for s in (est if isinstance(est, list) else str(est).split(",")) if str(s).strip()]
    known = PARAMS + cfgmod.SHAPE_KEYS
    bad = [n for n in names if n not in known]
    if bad or not names:
        raise ConfigError(f"estimate = {est!r}: allowed are G, Mr, chi0 and the shape parameters "
                          f"{', '.join(cfgmod.SHAPE_KEYS)} (comma separated), got {bad or 'nothing'}")
    fit["estimate"] = [p for p in known if p in names]
    if fit["scheme"] not in SCHEMES:
        raise ConfigError(f"scheme = {fit['scheme']!r}: allowed are {', '.join(SCHEMES)}")
    if fit["alpha0"] not in ALPHA0_MODES:
        raise ConfigError(f"alpha0 = {fit['alpha0']!r}: allowed are {', '.join(ALPHA0_MODES)}")
    if fit["max_iterations"] < 1:
        raise ConfigError(f"max_iterations = {fit['max_iterations']!r}: must be >= 1")
    if not fit["xtol"] > 0:
        raise ConfigError(f"xtol = {fit['xtol']!r}: must be > 0")
    if fit["samples"] is not None:
        for s in fit["samples"]:
            if s not in materials.SAMPLES:
                raise ConfigError(f"samples = {fit['samples']!r}: allowed are 1, 2, 3, 4")
    elastic.split(fit, solve, where)
    # the solve keys are checked by the solver's own validation (sample 1: every key is legal there)
    valid = cfgmod.validate(dict(solve, sample=1, params="formula"))     # params = 'fitted': checked per sample
    solve = {k: valid[k] if k != "params" else v for k, v in solve.items()}    # units converted ('0.5mm')
    return fit, solve, synth


def _coerce_fit(key: Key, value):
    if key.nargs == "+":
        vals = value if isinstance(value, (list, tuple)) else [value]
        return [cfgmod._coerce(Key(key.name, key.type, None, key.help), v) for v in vals]
    if key.name == "estimate" and isinstance(value, (list, tuple)):
        return [str(v) for v in value]
    return cfgmod._coerce(key, value)


def check_request(sample: int, fields: list, estimate: list, scheme: str):
    """Refuse (ConfigError) what the fields of a sample cannot determine, before any solve."""
    nonzero = sorted({h for h in fields if h != 0.0})
    has_zero = 0.0 in fields
    lst = ", ".join(f"{h:g}" for h in sorted(fields))
    magnetic = [p for p in ("Mr", "chi0") if p in estimate]
    if magnetic and not nonzero:
        raise ConfigError(f"sample {sample}: {' and '.join(magnetic)} cannot be estimated from H0 = 0 data only (the "
                          f"sample's fields: {lst} A/m): {'they act' if len(magnetic) > 1 else 'it acts'} only "
                          f"through the applied field; add shapes at H0 != 0 or estimate G alone (estimate = \"G\")")
    if "chi0" in estimate and "Mr" in estimate and len(nonzero) < 2:
        raise ConfigError(f"sample {sample}: chi0 and Mr cannot be told apart from a single field H0 != 0 (the "
                          f"sample's fields: {lst} A/m): chi0 acts even in H0, Mr odd; add a second field, e.g. "
                          f"H0 = {-nonzero[0]:g} A/m, or fix one of them")
    if scheme == "staged" and "G" in estimate and not has_zero:
        raise ConfigError(f"sample {sample}: the staged scheme estimates G from H0 = 0 shapes, and this sample has "
                          f"none ({lst} A/m); use scheme = \"joint\"")
    if not estimate:
        raise ConfigError(f"sample {sample}: nothing to estimate")


def prepare_fields(meas, sample, alpha_mode, beam=Beam()) -> list:
    """Smoothing of every field (eqs. 22-23) and the points the model is compared with."""
    out = []
    for h in meas.fields(sample):
        x, z = meas.points(sample, h)
        try:
            sm = fit_shape(x, z, L=beam.L_mm, a=beam.a_mm)
        except SmoothingError as e:
            raise ConfigError(f"{meas.source}: sample {sample}, H0 = {h:g} A/m: {e}") from None
        if alpha_mode == "smoothing":
            xc, zc = sm.corrected_points()
            out.append(FieldData(h, xc, zc, sm))
        else:
            out.append(FieldData(h, x, z, sm, alpha0_start=sm.alpha0 if alpha_mode == "fit" else 0.0))
    return out


@dataclass
class SampleFit:
    """The fit of one sample: ``record`` (its JSON keys in fit.json), the fitted ``fields``
    (:class:`FieldData`), the model's top surfaces ``tops[H0]`` (mm) and clamp angles ``alpha0[H0]``."""
    record: dict
    fields: list
    tops: dict
    alpha0: dict


@dataclass
class FitResult:
    """``data``: the JSON of fit.json (samples, laws, settings, counts, timings); ``samples``:
    the :class:`SampleFit` of each sample, by its number as a string."""
    data: dict
    samples: dict


def fit_sample(fwd: Forward, meas, sample: int, fitcfg: dict, solve: dict, log, law=None) -> SampleFit:
    """Estimate the parameters of one sample with the elastic ``law`` (default: the first of
    ``elastic_laws``); returns the JSON-ready record (and private keys)."""
    t0 = time.perf_counter()
    law = fitcfg["elastic_laws"][0] if law is None else law
    scheme, amode = fitcfg["scheme"], fitcfg["alpha0"]
    fields = prepare_fields(meas, sample, amode, fwd.case.beam)
    fwd.set_law(law, elastic.start_values(fitcfg, law, cfgmod.material(sample_cfg(solve, sample))["G"]))
    fwd.set_sample(sample, solve)
    estimate = [p for p in fitcfg["estimate"] if p in fwd.names]
    start = dict(zip(fwd.names, fwd.p))
    its0 = fwd.newton_iterations
    fit_alpha = amode == "fit"
    several = len(fitcfg["elastic_laws"]) > 1 or law != "peng-landel"
    tag = f"sample {sample} [{scheme}{', ' + str(law) if several else ''}]"
    shape0 = "".join(f", {k} = {start[k]:.4g}" for k in fwd.names[3:])
    log(f"{tag}: {sum(len(f.x) for f in fields)} points in {len(fields)} fields "
        f"({', '.join(f'{f.H0 / 1e3:g}' for f in fields)} kA/m); estimating {', '.join(estimate)}; alpha0 = {amode}; "
        f"start G = {start['G'] / 1e3:.1f} kPa, Mr = {start['Mr'] / 1e3:.2f} kA/m, chi0 = {start['chi0']:.3f}{shape0}")
    stages = []
    if scheme == "joint":
        states = fwd.paths([f.H0 for f in fields])
        prob = Problem(fwd, fields, estimate, start, fit_alpha, log=log, tag=tag)
        res = prob.solve(start, {f.H0: f.alpha0_start for f in fields}, states, fitcfg["max_iterations"],
                         fitcfg["xtol"])
        _destroy(prob.final_states)
        stages.append(("joint", prob, res))
        values, std = dict(res.values), dict(res.std)
        alpha0, alpha0_std = dict(res.alpha0), dict(res.alpha0_std)
        residuals, tops = dict(res.residuals), dict(res.tops)
        corr = {"names": res.names, "matrix": res.corr.tolist()}
        iterations, converged = res.iterations, res.converged
        sigma = res.sigma_mm
    else:
        zero = [f for f in fields if f.H0 == 0.0]
        rest = [f for f in fields if f.H0 != 0.0]
        values, std = dict(start), {}
        alpha0, alpha0_std, residuals, tops = {}, {}, {}, {}
        iterations, converged = 0, True
        varG = None
        free1 = [p for p in ("G",) if p in estimate]
        if free1:
            states = fwd.paths([0.0])
            prob1 = Problem(fwd, zero, free1, values, fit_alpha, log=log, tag=f"{tag} stage 1")
            r1 = prob1.solve(values, {f.H0: f.alpha0_start for f in zero}, states, fitcfg["max_iterations"],
                             fitcfg["xtol"])
            _destroy(prob1.final_states)
            stages.append(("stage 1", prob1, r1))
            values.update(r1.values)
            std.update(r1.std)
            varG = r1.cov[0, 0]                 # of ln G
            alpha0.update(r1.alpha0)
            alpha0_std.update(r1.alpha0_std)
            residuals.update(r1.residuals)
            tops.update(r1.tops)
            iterations += r1.iterations
            converged &= r1.converged
        free2 = [p for p in ("Mr", "chi0") if p in estimate]
        if free2 and rest:
            fwd.set_params(*[values[n] for n in fwd.names])
            states = fwd.paths([f.H0 for f in rest])
            prob2 = Problem(fwd, rest, free2, values, fit_alpha, extra_sens=("G",) if varG is not None else (),
                            log=log, tag=f"{tag} stage 2")
            r2 = prob2.solve(values, {f.H0: f.alpha0_start for f in rest}, states, fitcfg["max_iterations"],
                             fitcfg["xtol"])
            _destroy(prob2.final_states)
            stages.append(("stage 2", prob2, r2))
            cov2 = r2.cov
            if varG is not None:
                # propagate Var(ln G) of stage 1: d theta2 / d ln G = -(J2^T J2)^-1 J2^T J2_G
                JG = np.concatenate([r2.jac_G[f.H0] for f in rest])
                S = -np.linalg.solve(r2.J.T @ r2.J, r2.J.T @ JG)
                cov2 = cov2 + varG * np.outer(S, S)
            sd2 = np.sqrt(np.maximum(np.diag(cov2), 0.0))
            values.update({k: r2.values[k] for k in free2})
            for i, nme in enumerate(free2):
                std[nme] = float(sd2[i])
            k = len(free2)
            alpha0.update(r2.alpha0)
            for i, f in enumerate(rest):
                if fit_alpha:
                    alpha0_std[f.H0] = float(sd2[k + i])
            residuals.update(r2.residuals)
            tops.update(r2.tops)
            iterations += r2.iterations
            converged &= r2.converged
        elif rest:
            # nothing to estimate from the fields: the model at the stage-1 values, for the misfit
            fwd.set_params(*[values[n] for n in fwd.names])
            states = fwd.paths([f.H0 for f in rest])
            for f in rest:
                P = fwd.top_of(states[f.H0])
                tops[f.H0] = P
                residuals[f.H0] = model_z(P, f.x, 0.0)[0] - f.z
            _destroy(states)
        corr = {"names": [], "matrix": []}
        n = sum(len(f.x) for f in fields)
        sigma = math.sqrt(sum(float(r @ r) for r in residuals.values()) / max(1, n))
    wall = time.perf_counter() - t0
    rec = {"sample": sample, "phi_MH": materials.SAMPLES[sample][0], "phi_MS": materials.SAMPLES[sample][1],
           "estimated": list(estimate), "scheme": scheme, "alpha0_mode": amode, "law": str(law)}
    for p in fwd.names:
        rec[ALL_JSON_NAMES[p]] = float(values[p])
        rec[ALL_JSON_NAMES[p] + "_std"] = float(std[p]) if p in std else None
    rec["start"] = {ALL_JSON_NAMES[p]: float(start[p]) for p in fwd.names}
    rec["rho_kg_per_m3"] = float(fwd.base["rho"])
    rec["misfit_mm"] = {hkey(f.H0): _rms(residuals[f.H0]) for f in fields}
    rec["misfit_max_mm"] = {hkey(f.H0): float(np.max(np.abs(residuals[f.H0]))) for f in fields}
    rec["n_points"] = {hkey(f.H0): int(len(f.x)) for f in fields}
    rec["sigma_mm"] = float(sigma)
    rec["misfit_rms_mm"] = _rms(np.concatenate([residuals[f.H0] for f in fields]))
    rec["at_bound"] = elastic.at_bound(fwd, values, estimate)
    rec["alpha0_rad"] = {hkey(h): float(a) for h, a in alpha0.items()}
    rec["alpha0_std_rad"] = {hkey(h): float(a) for h, a in alpha0_std.items()}
    rec["correlation"] = corr
    rec["smoothing"] = {hkey(f.H0): f.smooth.as_dict() for f in fields}
    rec["iterations"] = iterations
    rec["converged"] = bool(converged)
    rec["newton_iterations"] = fwd.newton_iterations - its0
    rec["history"] = [dict(h, stage=name) for name, _, r in stages for h in r.history]
    rec["wall_s"] = wall
    log(f"{tag}: " + ", ".join(elastic.fmt_value(p, values[p], std.get(p)) for p in fwd.names)
        + "; rms misfit per field [mm]: " + ", ".join(f"{f.H0 / 1e3:+g} kA/m {rec['misfit_mm'][hkey(f.H0)]:.3f}"
                                                       for f in fields)
        + f"; {iterations} iterations, {rec['newton_iterations']} Newton its, {wall:.1f} s")
    return SampleFit(rec, fields, tops, alpha0)


def _destroy(states):
    for X in states.values():
        X.destroy()


def _rms(r) -> float:
    return float(np.sqrt(np.mean(np.asarray(r) ** 2)))


# --------------------------------------------------------------------------- the whole fit

def run(fitcfg: dict, solve: dict, PETSc, log, measurements=None, truth=None, fwd=None) -> FitResult:
    """Fit every requested sample of the measurements; returns the result dict (rank 0 writes)."""
    comm = PETSc.COMM_WORLD.tompi4py()
    t0 = time.perf_counter()
    beam = beam_of(cfgmod.validate(solve))
    meas = measurements
    if meas is None:
        err, meas = None, None
        if comm.rank == 0:
            try:
                meas = measmod.read_csv(fitcfg["measurements"], beam)
            except ConfigError as e:
                err = str(e)
        err = comm.bcast(err, root=0)
        if err:
            raise ConfigError(err)
        meas = comm.bcast(meas, root=0)
    samples = fitcfg["samples"] or meas.samples
    missing = [s for s in samples if s not in meas.data]
    if missing:
        raise ConfigError(f"samples = {samples!r}: {meas.source} has no data for sample {missing[0]} "
                          f"(it has {', '.join(map(str, meas.samples))})")
    for s in samples:
        check_request(s, meas.fields(s), fitcfg["estimate"], fitcfg["scheme"])
        m = cfgmod.material(sample_cfg(solve, s))          # e.g. params = 'fitted' for sample 2
        for law in fitcfg["elastic_laws"]:
            elastic.check_start(fitcfg, law, m, s)
        prepare_fields(meas, s, fitcfg["alpha0"], beam)    # the smoothing errors before any solve
    own_fwd = fwd is None
    if own_fwd:
        fwd = Forward(solve, PETSc, log=log, sample=samples[0])
    c0 = {k: getattr(fwd, k) for k in ("newton_iterations", "solves", "homotopies", "paths_run", "solve_s",
                                        "sensitivity_s")}
    log(f"fit: {len(samples)} sample(s), {meas.n_points()} points; model {fwd.dofs} dofs on {comm.size} rank(s), "
        f"h_beam = {fwd.cfg['h_beam']} mm, box {fwd.cfg['box']} mm, air = {fwd.cfg['air']}")
    by_law = {}
    try:
        for law in fitcfg["elastic_laws"]:
            by_law[law] = [fit_sample(fwd, meas, s, fitcfg, solve, log, law=law) for s in samples]
    finally:
        if own_fwd:
            fwd.destroy()
    records = by_law[fitcfg["elastic_laws"][0]]             # the first law's: samples, laws, figures
    laws = fit_laws([r.record for r in records]) if len(records) >= 2 else {}
    compared = elastic.comparison({law: [r.record for r in recs] for law, recs in by_law.items()})
    if len(by_law) > 1:
        log("elastic laws side by side:\n" + "\n".join(elastic.table_lines(compared)))
    result = {
        "samples": {str(r.record["sample"]): r.record for r in records},
        "laws": laws,
        "elastic_laws": {str(law): {str(r.record["sample"]): r.record for r in recs} for law, recs in by_law.items()},
        "elastic_law_comparison": compared,
        "measurements": meas.source,
        "settings": {"fit": {k: v for k, v in fitcfg.items() if k not in NOT_INPUTS},
                     "model": {k: fwd.cfg[k] for k in SOLVE_KEYS_IN_FIT
                               if k not in ("G", "Mr", "chi0") + cfgmod.LAW_KEYS_ALL}
                     | {"dofs": fwd.dofs}, "ranks": comm.size},
        "counts": {"newton_iterations": fwd.newton_iterations - c0["newton_iterations"],
                   "warm_solves": fwd.solves - c0["solves"], "homotopies": fwd.homotopies - c0["homotopies"],
                   "load_paths": fwd.paths_run - c0["paths_run"]},
        "timings_s": {"model_build_s": fwd.build_s if own_fwd else 0.0, "solves_s": fwd.solve_s - c0["solve_s"],
                      "sensitivities_s": fwd.sensitivity_s - c0["sensitivity_s"],
                      "total_s": time.perf_counter() - t0},
    }
    if truth is not None:
        result["truth"] = truth
    result["versions"] = perf.versions()
    return FitResult(result, {str(r.record["sample"]): r for r in records})
