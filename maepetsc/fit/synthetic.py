"""Synthetic measurements: the solver's top surfaces at known parameters plus noise.

The ``[synthetic]`` table of a fit TOML file (``runs/fit-synthetic.toml``)::

    [synthetic]
    samples = [2]                    # which cantilevers
    H0 = [-40e3, -20e3, 0.0, 20e3, 40e3]
    sigma_mm = 0.2                   # noise standard deviation of every point, mm
    seed = 1                         # of numpy's default_rng: the same file every time
    dx_mm = 1.0                      # laser step along x; points from x_start_mm to the free end
    x_start_mm = 0.5
    repeats = 6                      # measurements per field (independent noise)
    alpha0_deg_std = 0.3             # clamp misalignment: one rotation per field, N(0, std)
    law = "yeoh"                     # the elastic law of the data (default: Peng-Landel)
    [synthetic.truth.2]              # true parameters (default: the sample's values, solve key params)
    G = 750e3
    Mr = 28e3
    chi0 = 0.9
    C20 = 400e3                      # the law's shape parameters (required for its law), Pa or Jm
    C30 = 0.0

The model (mesh, box, air, ...) is the fit's: the same mesh is used to generate and to fit,
so that the only error of a round trip is the noise.
"""
from __future__ import annotations

import math

import numpy as np

from maepetsc.fit.forward import model_z
from maepetsc.fit.measurements import Measurements
from maepetsc.fit.names import ALL_JSON_NAMES, hkey
from maepetsc.fit.smoothing import rotate
from maepetsc.model import config as cfgmod, materials
from maepetsc.model.config import ConfigError, Key
from maepetsc.model.options import ElasticLaw

SYN_KEYS = [
    Key("samples", list, [4], "list of samples (1-4)"),
    Key("truth", dict, {}, "table of tables: true G (Pa), Mr (A/m), chi0 and the law's shape parameters per "
        "sample, e.g. [synthetic.truth.2]"),
    Key("law", str, "peng-landel", "elastic law of the data: peng-landel, mooney-rivlin, yeoh, gent"),
    Key("H0", list, [-40e3, -20e3, 0.0, 20e3, 40e3], "fields, A/m (list; or with a unit: '-40kA/m')"),
    Key("sigma_mm", float, 0.2, "noise standard deviation per point, mm"),
    Key("seed", int, 1, "random seed (numpy default_rng)"),
    Key("dx_mm", float, 1.0, "spacing of the points along x, mm"),
    Key("x_start_mm", float, 0.5, "first x position, mm"),
    Key("repeats", int, 1, "measurements per field"),
    Key("alpha0_deg_std", float, 0.0, "standard deviation of a random clamp rotation per field, degrees"),
]
HELP = {k.name: k.help for k in SYN_KEYS}


def _at_least(spec, name, lo, strict=False):
    v = spec[name]
    if v <= lo if strict else v < lo:
        raise ConfigError(f"synthetic.{name} = {v!r}: must be {'>' if strict else '>='} {lo:g} ({HELP[name]})")


def parse(table: dict, solve: dict) -> dict:
    """Validated ``[synthetic]`` spec with the true parameters of every sample."""
    spec = cfgmod.check_table(SYN_KEYS, table, where="synthetic.")
    s = spec["samples"]
    if not isinstance(s, list) or not s or any(isinstance(x, bool) or x not in materials.SAMPLES for x in s):
        raise ConfigError(f"synthetic.samples = {s!r}: expected a list of samples 1-4")
    spec["H0"] = sorted(set(cfgmod.field_list("synthetic.H0", spec["H0"], distinct=False)))
    for name, lo, strict in (("sigma_mm", 0.0, False), ("seed", 0, False), ("dx_mm", 0.0, True),
                             ("x_start_mm", 0.0, False), ("repeats", 1, False), ("alpha0_deg_std", 0.0, False)):
        _at_least(spec, name, lo, strict)
    truth = spec["truth"]
    if not isinstance(truth, dict):
        raise ConfigError(f"synthetic.truth = {truth!r}: expected tables [synthetic.truth.N]")
    try:
        law = ElasticLaw(spec["law"])
    except ValueError:
        raise ConfigError(f"synthetic.law = {spec['law']!r}: allowed are {', '.join(map(str, ElasticLaw))}") from None
    spec["law"] = law
    allowed = ("G", "Mr", "chi0") + tuple(cfgmod.LAW_KEYS[law])
    true = {}
    for smp in s:
        t = truth.get(str(smp), {})
        if not isinstance(t, dict) or any(k not in allowed for k in t):
            raise ConfigError(f"synthetic.truth.{smp} = {t!r}: expected a table with keys {', '.join(allowed)} "
                              f"(synthetic.law = {str(law)!r})")
        try:
            m = cfgmod.material(cfgmod.validate(dict(solve, sample=smp, law=law, **{k: t[k] for k in t})))
        except ConfigError as e:
            raise ConfigError(f"synthetic.truth.{smp}: {e}") from None
        true[smp] = {k: m[k] for k in allowed}
    bad = [k for k in truth if not (k.isdigit() and int(k) in s)]
    if bad:
        raise ConfigError(f"synthetic.truth.{bad[0]}: not one of synthetic.samples = {s!r}")
    spec["true"] = true
    return spec


def generate(spec: dict, fwd, solve: dict, log):
    """(Measurements, truth dict): the model's top surfaces at the true parameters, each field
    rotated about the clamp by a random alpha0, sampled at the laser positions, plus noise.
    Every rank computes the same (collective solves, the same seed)."""
    rng = np.random.default_rng(spec["seed"])
    data, truth = {}, {"samples": {}}
    for smp in spec["samples"]:
        t = spec["true"][smp]
        fwd.set_law(spec["law"], t)
        fwd.set_sample(smp, solve)
        fwd.set_params(*[t[n] for n in fwd.names])
        shape = "".join(f", {k} = {t[k]:.4g}" for k in fwd.names[3:])
        log(f"synthetic: sample {smp} at G = {t['G'] / 1e3:.2f} kPa, Mr = {t['Mr'] / 1e3:.3f} kA/m, "
            f"chi0 = {t['chi0']:.4f}, law {spec['law']}{shape}; fields {', '.join(f'{h / 1e3:g}' for h in spec['H0'])} kA/m")
        states = fwd.paths(spec["H0"])
        data[smp] = {}
        rec = {**{ALL_JSON_NAMES[n]: t[n] for n in fwd.names}, "law": str(spec["law"]), "alpha0_rad": {}, "tip_mm": {}}
        for h in spec["H0"]:
            P = fwd.top_of(states[h])
            a0 = float(rng.normal(0.0, math.radians(spec["alpha0_deg_std"]))) if spec["alpha0_deg_std"] > 0 else 0.0
            xr, _ = rotate(P[:, 0], P[:, 1], a0)
            n = int(math.floor((xr[-1] - spec["x_start_mm"]) / spec["dx_mm"])) + 1
            xs = spec["x_start_mm"] + spec["dx_mm"] * np.arange(max(n, 0))
            xs = xs[xs < xr[-1]]
            z0 = model_z(P, xs, a0)[0]
            X = np.tile(xs, spec["repeats"])
            Z = np.tile(z0, spec["repeats"]) + rng.normal(0.0, spec["sigma_mm"], len(X)) * (spec["sigma_mm"] > 0)
            data[smp][h] = (X, Z)
            rec["alpha0_rad"][hkey(h)] = a0
            rec["tip_mm"][hkey(h)] = [float(P[-1, 0]), float(P[-1, 1])]
        for X in states.values():
            X.destroy()
        truth["samples"][str(smp)] = rec
    truth.update(sigma_mm=spec["sigma_mm"], seed=spec["seed"], dx_mm=spec["dx_mm"], repeats=spec["repeats"],
                 alpha0_deg_std=spec["alpha0_deg_std"], H0=spec["H0"])
    meas = Measurements(source="synthetic", data={s: {h: (np.sort(x), z[np.argsort(x, kind="stable")])
                                                       for h, (x, z) in d.items()} for s, d in data.items()})
    return meas, truth
