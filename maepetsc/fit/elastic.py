"""The elastic laws of a fit (docs/fitting.md, "Elastic laws"): which laws, their shape
parameters fixed (given) or estimated (listed in ``estimate``), their starting values, and the
side-by-side comparison of the fits of one data set with several laws.

Keys: ``elastic_laws = ["peng-landel", "yeoh", "gent"]`` (one fit per law; default: the solve key
``law``, Peng-Landel), the shape parameters ``C01``, ``C20``, ``C30`` (Pa) and ``Jm`` as fixed or
starting values, and ``estimate = "G,Mr,chi0,C20,Jm"``: each law estimates the listed parameters
it has. A law's parameter that is neither given nor estimated is refused, as is a given or
estimated parameter of no listed law.
"""
from __future__ import annotations

from maepetsc.fit.names import ALL_JSON_NAMES
from maepetsc.model import config as cfgmod
from maepetsc.model.config import ConfigError
from maepetsc.model.options import ElasticLaw

PHYSICAL = ("G", "Mr", "chi0")
# starting values of estimated shape parameters without a given value, relative to the sample's
# starting G for the moduli: every law then starts at (or near) the neo-Hookean response
START = {"C01": 0.1, "C20": 0.0, "C30": 0.0, "Jm": 10.0}
RELATIVE = ("C01", "C20", "C30")


def split(fit: dict, solve: dict, where: str = "") -> None:
    """Move ``law`` and the shape parameters from the fit's solve keys ``solve`` into ``fit``
    (``elastic_laws``: list of ElasticLaw; ``shape``: the given SI values) and check them with
    ``estimate`` (already a list of names). ConfigError (one line) on a bad request."""
    law = solve.pop("law", None)
    shape = {k: float(cfgmod.coerce(k, solve.pop(k))) for k in cfgmod.SHAPE_KEYS if k in solve}
    laws = fit.get("elastic_laws")
    if laws is not None and law is not None:
        raise ConfigError(f"law = {law!r} and elastic_laws = {laws!r}{where}: give one (elastic_laws: one fit "
                          f"per law, side by side)")
    names = laws if laws is not None else [law or ElasticLaw.PENG_LANDEL]
    out = []
    for n in names:
        try:
            out.append(ElasticLaw(str(n)))
        except ValueError:
            raise ConfigError(f"elastic law {n!r}{where}: allowed are {', '.join(map(str, ElasticLaw))}") from None
    if len(set(out)) != len(out):
        raise ConfigError(f"elastic_laws = {[str(x) for x in out]!r}{where}: a law is listed twice")
    owned = {k for L in out for k in cfgmod.LAW_KEYS[L]}
    est = fit["estimate"]
    for what, keys in (("given", list(shape)), ("estimated", [k for k in est if k in cfgmod.SHAPE_KEYS])):
        stray = [k for k in keys if k not in owned]
        if stray:
            owner = next(str(L) for L, ks in cfgmod.LAW_KEYS.items() if stray[0] in ks)
            raise ConfigError(f"{stray[0]} ({what}){where} is a parameter of law {owner!r}, which is not fitted "
                              f"(elastic laws: {', '.join(map(str, out))})")
    for L in out:
        missing = [k for k in cfgmod.LAW_KEYS[L] if k not in shape and k not in est]
        if missing:
            raise ConfigError(f"law {str(L)!r}{where} needs {missing[0]}: give its value (fixed) or add it to "
                              f"estimate (fitted)")
    if fit["scheme"] == "staged" and any(k in cfgmod.SHAPE_KEYS for k in est):
        raise ConfigError(f"scheme = 'staged'{where} with shape parameters in estimate: use scheme = 'joint' "
                          "(the staged scheme's first stage has G only)")
    fit["elastic_laws"] = out
    fit["shape"] = shape


def start_values(fit: dict, law, G_Pa: float) -> dict:
    """The SI starting (or fixed) values of ``law``'s shape parameters for a sample whose starting
    shear modulus is ``G_Pa``: the given ones, else ``START``."""
    return {k: fit["shape"][k] if k in fit["shape"] else START[k] * (G_Pa if k in RELATIVE else 1.0)
            for k in cfgmod.LAW_KEYS[ElasticLaw(law)]}


def check_start(fit: dict, law, material: dict, sample: int) -> None:
    """The starting shape parameters of ``law`` admissible at a sample's material (ConfigError)."""
    vals = start_values(fit, law, material["G"])
    try:
        cfgmod.law_row(dict(material, law=ElasticLaw(law), **vals), material["G"], material["kappa"])
    except ValueError as e:
        raise ConfigError(f"sample {sample}, law {str(law)!r}: {e} (at G = {material['G']:g} Pa)") from None


def at_bound(fwd, values: dict, estimate) -> list:
    """The estimated shape parameters at the edge of the law's admissible set (a step of 1e-3 of
    G, or of Jm, leaves it): their Gaussian standard deviations describe the unconstrained fit."""
    out = []
    p = [values[n] for n in fwd.names]
    for n in estimate:
        if n not in cfgmod.SHAPE_KEYS:
            continue
        j = fwd.names.index(n)
        h = 1e-3 * (values["G"] if n in RELATIVE else abs(p[j]))
        if not all(fwd.admissible(p[:j] + [p[j] + d] + p[j + 1:]) for d in (h, -h)):
            out.append(n)
    return out


def comparison(by_law: dict) -> list:
    """One row per (law, sample) of the fits ``by_law[law]`` (lists of sample records): the misfit
    (rms over all points, per field, the residual standard deviation with the parameter count)
    and every parameter with its std (None: fixed)."""
    rows = []
    for law, recs in by_law.items():
        for r in recs:
            row = {"law": str(law), "sample": r["sample"], "misfit_rms_mm": r["misfit_rms_mm"],
                   "sigma_mm": r["sigma_mm"], "misfit_mm": r["misfit_mm"], "estimated": r["estimated"],
                   "converged": r["converged"], "iterations": r["iterations"], "at_bound": r["at_bound"]}
            for n in PHYSICAL + tuple(cfgmod.LAW_KEYS[ElasticLaw(law)]):
                row[ALL_JSON_NAMES[n]] = r[ALL_JSON_NAMES[n]]
                row[ALL_JSON_NAMES[n] + "_std"] = r[ALL_JSON_NAMES[n] + "_std"]
            rows.append(row)
    return rows


def fmt_value(n: str, v: float, s) -> str:
    """``G = 1700.0 ± 12.0 kPa``-like text of parameter ``n`` (s: std or None = fixed)."""
    sc, unit, f = {"G": (1e-3, " kPa", "{:.1f}"), "Mr": (1e-3, " kA/m", "{:.2f}"), "chi0": (1.0, "", "{:.3f}"),
                   "C01": (1e-3, " kPa", "{:.1f}"), "C20": (1e-3, " kPa", "{:.1f}"), "C30": (1e-3, " kPa", "{:.1f}"),
                   "Jm": (1.0, "", "{:.3g}")}[n]
    return f"{n} = {f.format(v * sc)}" + (f" ± {f.format(s * sc)}" if s is not None else " (fixed)") + unit


def table_lines(rows: list) -> list:
    """Markdown table of :func:`comparison` rows."""
    out = ["| law | sample | rms misfit (mm) | sigma (mm) | parameters (± 1 std) | iterations |",
           "|---|---|---|---|---|---|"]
    for r in rows:
        names = PHYSICAL + tuple(cfgmod.LAW_KEYS[ElasticLaw(r["law"])])
        pars = ", ".join(fmt_value(n, r[ALL_JSON_NAMES[n]], r[ALL_JSON_NAMES[n] + "_std"])
                         + (" (at its bound)" if n in r["at_bound"] else "") for n in names)
        out.append(f"| {r['law']} | {r['sample']} | {r['misfit_rms_mm']:.4f} | {r['sigma_mm']:.4f} | {pars} | "
                   f"{r['iterations']}{'' if r['converged'] else ' (not converged)'} |")
    return out
