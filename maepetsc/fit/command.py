"""The ``fit`` and ``synthetic`` commands: their configuration from the command line and the file,
the output checks before any work, the fit run (:func:`maepetsc.fit.fitting.run`) and its files.
"""
from __future__ import annotations

import os
import sys

from maepetsc.fit import measurements as measmod, report, synthetic
from maepetsc.fit.fitting import FitResult, check_request, run, split_config
from maepetsc.fit.forward import Forward, sample_cfg
from maepetsc.fit.keys import DEFAULT_OUTPUT, FIT_KEYS, NOT_INPUTS, SOLVE_KEYS
from maepetsc.model import config as cfgmod
from maepetsc.model.config import ConfigError
from maepetsc.post import output
from maepetsc.solve import perf


def write_outputs(result: FitResult, fitcfg: dict, PETSc, log) -> list:
    """fit.json, report.md and the figures in the output directory; ``json`` too. Rank 0 only."""
    if PETSc.COMM_WORLD.rank != 0:
        return []
    d = fitcfg["output"] or DEFAULT_OUTPUT
    os.makedirs(d, exist_ok=True)
    paths = report.figures(result, os.path.join(d, "figures"))
    output.write_json(os.path.join(d, "fit.json"), result.data)
    report.write_report(result.data, os.path.join(d, "report.md"), paths)
    # an earlier fit's figures (other samples) must not stay beside these
    output.remove_stale(os.path.join(d, "figures"), report.FIGURE_PATTERNS,
                        paths + [os.path.splitext(p)[0] + ".pdf" for p in paths])
    if fitcfg.get("json"):
        output.write_json(fitcfg["json"], result.data)
    log(f"wrote {d}/fit.json, {d}/report.md, {len(paths)} figure(s) (PNG and PDF) in {d}/figures"
        + (f", {fitcfg['json']}" if fitcfg.get("json") else ""))
    return [os.path.join(d, "fit.json"), os.path.join(d, "report.md")] + paths


def check_output(fitcfg: dict, own: str, inputs: dict, PETSc) -> None:
    """Before any work (exit 2): the output targets can be written, and the output directory
    holds no results of other inputs or of another command (``own``: fit or synthetic; the two
    share a directory) unless ``force``."""
    d = fitcfg["output"] or DEFAULT_OUTPUT
    checks = [lambda: output.check_targets(files=[fitcfg.get("json")], dirs=[d])]
    if not fitcfg.get("force"):
        share = {"fit": ("synthetic",), "synthetic": ("fit",)}[own]
        checks.append(lambda: output.other_results(d, own, inputs, share=share, key="inputs"))
    output.check_on_root(PETSc.COMM_WORLD.tompi4py(), *checks)


def _inputs(fitcfg: dict, solve: dict, synth) -> dict:
    """What determines the results (compared with an output directory's earlier run)."""
    return {"fit": {k: v for k, v in fitcfg.items() if k not in NOT_INPUTS}, "solve": solve, "synthetic": synth}


def _stderr_log(comm):
    def log(msg):
        if comm.rank == 0:
            print(msg, file=sys.stderr, flush=True)
    return log



def config_from_args(args) -> tuple[dict, dict, dict | None, str]:
    """(fit keys, solve keys, synthetic table, source) of ``fit FILE [options]``: FILE is the
    measurement CSV or a TOML file of fit keys; command-line options override the file."""
    path = args.file
    if str(path).endswith(".toml"):
        raw = cfgmod.load_toml(path)
    else:
        raw = {"measurements": path}
    for k in FIT_KEYS + SOLVE_KEYS:
        v = getattr(args, k.name, None)
        if v is not None and k.name != "measurements":
            raw[k.name] = v
    fitcfg, solve, synth = split_config(raw, source=str(path))
    return fitcfg, solve, synth, str(path)


def main(args, PETSc, log) -> FitResult:
    """``python -m maepetsc fit FILE``: fit (generating synthetic measurements first when the
    TOML file has a [synthetic] table), write the outputs; returns the result."""
    fitcfg, solve, synth, source = config_from_args(args)
    comm = PETSc.COMM_WORLD.tompi4py()
    inputs = _inputs(fitcfg, solve, synth)
    check_output(fitcfg, "fit", inputs, PETSc)
    if fitcfg.get("json") == output.STDOUT:      # the standard output carries the JSON
        log = _stderr_log(comm)
    truth, fwd = None, None
    if synth is not None:
        spec = synthetic.parse(synth, solve)
        if fitcfg["samples"]:
            bad = [s for s in fitcfg["samples"] if s not in spec["samples"]]
            if bad:
                raise ConfigError(f"samples = {fitcfg['samples']!r}: sample {bad[0]} is not in synthetic.samples")
        for s in fitcfg["samples"] or spec["samples"]:
            check_request(s, spec["H0"], fitcfg["estimate"], fitcfg["scheme"])
            sample_cfg(solve, s)
        fwd = Forward(solve, PETSc, log=log, sample=spec["samples"][0])
        meas, truth = synthetic.generate(spec, fwd, solve, log)
        out = fitcfg["output"] or DEFAULT_OUTPUT
        csv_path = os.path.join(out, "measurements.csv")
        if comm.rank == 0:
            measmod.write_csv(csv_path, meas.rows(), comments=[
                f"synthetic measurements from {source}: the model at known parameters plus noise "
                f"sigma = {spec['sigma_mm']:g} mm (seed {spec['seed']})"])
        comm.Barrier()
        fitcfg["measurements"] = csv_path                 # fitted as read back from the file
    elif not fitcfg["measurements"]:
        raise ConfigError(f"{source}: no measurements (key measurements = \"FILE.csv\" or a [synthetic] table)")
    try:
        result = run(fitcfg, solve, PETSc, log, truth=truth, fwd=fwd)
    finally:
        if fwd is not None:
            fwd.destroy()
    result.data["inputs"] = inputs
    write_outputs(result, fitcfg, PETSc, log)
    return result


def synthetic_main(args, PETSc, log) -> dict:
    """``python -m maepetsc synthetic FILE.toml [-o DIR]``: write DIR/measurements.csv and
    DIR/truth.json from the file's [synthetic] table and model keys."""
    raw = cfgmod.load_toml(args.file)
    if getattr(args, "output", None):
        raw["output"] = args.output
    if getattr(args, "force", False):
        raw["force"] = True
    fitcfg, solve, synth, = split_config(raw, source=args.file)
    if synth is None:
        raise ConfigError(f"{args.file}: no [synthetic] table")
    spec = synthetic.parse(synth, solve)
    inputs = {"solve": solve, "synthetic": synth}
    check_output(dict(fitcfg, json=None), "synthetic", inputs, PETSc)
    fwd = Forward(solve, PETSc, log=log, sample=spec["samples"][0])
    try:
        meas, truth = synthetic.generate(spec, fwd, solve, log)
    finally:
        fwd.destroy()
    out = fitcfg["output"] or DEFAULT_OUTPUT
    if PETSc.COMM_WORLD.rank == 0:
        measmod.write_csv(os.path.join(out, "measurements.csv"), meas.rows(), comments=[
            f"synthetic measurements from {args.file}: sigma = {spec['sigma_mm']:g} mm, seed {spec['seed']}"])
        output.write_json(os.path.join(out, "truth.json"), dict(truth, model={k: solve[k] for k in solve},
                                                                 inputs=inputs, versions=perf.versions()))
        log(f"wrote {out}/measurements.csv ({meas.n_points()} points), {out}/truth.json")
    return truth
