"""Scripted convergence studies: mesh refinement, air-box size and the air model.

``python -m maepetsc convergence FILE.toml`` (see ``runs/convergence.toml``). For every
series and every field H0 it solves the case at each level and reports, for tip_uz, tip_ux
and the energy, the values, the differences between levels, the observed order, a
Richardson-extrapolated value with its error estimate, a CSV, a markdown report and
log-log plots of the error against dofs and h. Converged states are reused across levels
(interpolated onto the next mesh, then one Newton solve at the target load), so a study
costs little more than its finest solves; the paper air model is always followed along the
full load path, because where that path stops is one of the results.

``[mesh] u_degree = [1, 2]`` runs one mesh series per displacement degree (``mesh_p1``,
``mesh_p2``; per-degree element sizes ``h_beam_p1``/``h_beam_p2``, else ``h_beam``) and
compares them (:func:`compare`): the tip u_z error of every level against one common
reference per field (the Richardson extrapolation of the finest three P1 levels, or
``[mesh] reference``) and against the series' own extrapolation, against dofs and the
level's wall time, and the cost of reaching 0.5 % and 0.1 % (``degree_comparison.csv``,
``degree_costs.csv``, ``degree_comparison.png``, a section of ``report.md``).
"""
from __future__ import annotations

import math
import os
import time

import numpy as np

from maepetsc.model import config as cfgmod, geometry
from maepetsc.model.config import Key
from maepetsc.model.options import Air
from maepetsc.post import output, plotting
from maepetsc.solve import driver, perf, quantities
from maepetsc.solve.problem import Cantilever

QUANTITIES = ("tip_uz_mm", "tip_ux_mm", "energy_J_per_m")
# the solver work of a level's target (its ``counts``, perf.work_counts) also in results.csv
WORK_COLUMNS = ("numeric_factorization", "triangular_solve", "krylov_iterations")
SERIES = {
    "mesh": ("h_beam", "element size in the beam, mm"),
    "box": ("scale", "air box scale factor (x model.md's reference box L L 1.5L: 60 60 90 mm for the 60 mm beam)"),
    "extension": ("motion_exponent", "mesh-motion stiffening exponent p"),
    "paper": ("A", "fictitious air stiffness A of the paper model"),
}
# the convergence file's schema (cfgmod.check_table): the case and one table per series
TOP_KEYS = [Key("output", str, "out/convergence", "output directory"),
            Key("case", dict, {}, "solve keys of the case; H0 a list of fields (A/m)")] + [
    Key(name, dict, None, f"series of {help_}") for name, (_, help_) in SERIES.items()]
DEGREES = (1, 2)
THRESHOLDS = (5e-3, 1e-3)     # relative tip errors whose cost the degree comparison reports


def load(path: str) -> dict:
    spec = {k: v for k, v in cfgmod.check_table(TOP_KEYS, cfgmod.load_toml(path), source=path).items()
            if v is not None}
    case = dict(spec["case"])
    try:
        H0 = cfgmod.field_list("case.H0", case.pop("H0", [-40e3, 40e3]))
    except cfgmod.ConfigError as e:
        raise cfgmod.ConfigError(f"{path}: {e}") from None
    if "u_degree" in case:
        _check_degree(path, "case.u_degree", case["u_degree"], allow_list=False)
    cfgmod.validate(case)   # checks the common keys early
    series, comparison = {}, None
    for name, (param, _) in SERIES.items():
        if name not in spec:
            continue
        s = dict(spec[name])
        if name == "mesh":
            sub, comparison = _mesh_series(path, s, [float(h) for h in H0], case)
            series.update(sub)
            continue
        if "u_degree" in s:
            _check_degree(path, f"{name}.u_degree", s["u_degree"], allow_list=False)
        vals = s.pop(param, None)
        _check_levels(path, name, param, vals)
        cfgmod.validate(case | s)
        series[name] = {"kind": name, "values": [float(v) for v in vals], "overrides": s}
    if not series:
        raise cfgmod.ConfigError(f"{path}: no series ({', '.join(SERIES)}) to run")
    return {"path": path, "output": spec.get("output", "out/convergence"), "case": case,
            "H0": [float(h) for h in H0], "series": series, "comparison": comparison}


def _check_levels(path, name, param, vals):
    if not isinstance(vals, list) or len(vals) < 2:
        raise cfgmod.ConfigError(f"{path}: {name}.{param} = {vals!r}: expected a list of at least 2 values")
    for v in vals:
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) or v <= 0:
            raise cfgmod.ConfigError(f"{path}: {name}.{param} contains {v!r}: values must be numbers > 0")


def _check_degree(path, key, value, allow_list=True):
    """A displacement degree (1 or 2), or with ``allow_list`` a list of distinct degrees."""
    def ok(d):
        return isinstance(d, int) and not isinstance(d, bool) and d in DEGREES
    what = "1, 2 or a list of them (e.g. [1, 2])" if allow_list else "1 or 2 (a list of degrees only in [mesh])"
    if isinstance(value, list):
        if not allow_list or not value or not all(ok(d) for d in value) or len(set(value)) != len(value):
            raise cfgmod.ConfigError(f"{path}: {key} = {value!r}: expected {what}, each degree once")
        return list(value)
    if not ok(value):
        raise cfgmod.ConfigError(f"{path}: {key} = {value!r}: expected {what}")
    return value


def _mesh_series(path, s, H0, case):
    """The [mesh] table: one series ``mesh`` (scalar or no u_degree, as before), or with a list
    ``u_degree`` one series ``mesh_p<d>`` per degree plus the comparison's settings."""
    degrees = s.pop("u_degree", None)
    per = {k: s.pop(k) for k in [k for k in s if k.startswith("h_beam_p")]}
    reference = s.pop("reference", None)
    if not isinstance(degrees, list):
        if degrees is not None:
            s["u_degree"] = _check_degree(path, "mesh.u_degree", degrees)
        extra = sorted(per) + (["reference"] if reference is not None else [])
        if extra:
            raise cfgmod.ConfigError(f"{path}: mesh.{extra[0]} needs a list mesh.u_degree (e.g. [1, 2]): "
                                     "it belongs to the degree comparison")
        vals = s.pop("h_beam", None)
        _check_levels(path, "mesh", "h_beam", vals)
        cfgmod.validate(case | s)
        return {"mesh": {"kind": "mesh", "values": [float(v) for v in vals], "overrides": s}}, None
    degrees = _check_degree(path, "mesh.u_degree", degrees)
    for k in per:
        if k not in [f"h_beam_p{d}" for d in degrees]:
            raise cfgmod.ConfigError(f"{path}: mesh.{k}: no such degree in mesh.u_degree = {degrees!r} "
                                     f"(allowed: {', '.join(f'h_beam_p{d}' for d in degrees)})")
    common = s.pop("h_beam", None)
    series = {}
    for d in degrees:
        key = f"h_beam_p{d}" if f"h_beam_p{d}" in per else "h_beam"
        vals = per.get(key, common)
        if vals is None:
            raise cfgmod.ConfigError(f"{path}: mesh: no element sizes for P{d}: give mesh.h_beam or mesh.h_beam_p{d}")
        _check_levels(path, "mesh", key, vals)
        ov = dict(s, u_degree=d)
        cfgmod.validate(case | ov)
        series[f"mesh_p{d}"] = {"kind": "mesh", "values": [float(v) for v in vals], "overrides": ov, "degree": d}
    if reference is not None:
        ref = reference if isinstance(reference, list) else [reference]
        bad = (len(ref) != len(H0) or not all(isinstance(r, (int, float)) and not isinstance(r, bool)
                                              and math.isfinite(r) and r != 0 for r in ref))
        if bad:
            raise cfgmod.ConfigError(f"{path}: mesh.reference = {reference!r}: expected the reference tip u_z "
                                     f"in mm, one nonzero number per case.H0 ({len(H0)} field(s))")
        reference = [float(r) for r in ref]
    return series, {"degrees": degrees, "reference": reference}


def level_config(spec, name, value) -> dict:
    c = dict(spec["case"]) | spec["series"][name]["overrides"]
    name = spec["series"][name].get("kind", name)
    if name == "mesh":
        c["h_beam"] = value
    elif name == "box":
        box = c.get("box") or geometry.beam_of(cfgmod.validate(c)).reference_box_mm()
        c["box"] = [b * value for b in box]
    elif name == "extension":
        c["air"] = "extension"
        c["motion_exponent"] = value
    elif name == "paper":
        c["air"] = "paper"
        c["A"] = value
    return cfgmod.validate(c)


def _solve_level(cfg, PETSc, H0_targets, guess, log):
    """Solve one level for the targets (one sign); returns {H0: summary}, failure info, new guesses.

    Timings (wall clock, the maximum over the ranks): ``setup_s`` builds the level (mesh,
    dof maps, partition, assembler, loading the Numba kernels: ``compile_s``); ``solve_s``
    is this target's own solve (interpolation of the previous level's state and Newton, or
    the load path) and its post-processing; ``wall_s`` runs from the start of the level to
    this target's result (set-up plus the solves of this path up to this target). A failed
    level's time is ``failure["wall_s"]``.
    """
    from mpi4py import MPI

    mpi = PETSc.COMM_WORLD.tompi4py()

    def tmax(t):
        return float(mpi.allreduce(t, op=MPI.MAX))

    t0 = time.perf_counter()
    case = Cantilever(cfg, PETSc)
    setup_s = tmax(time.perf_counter() - t0)
    compile_s = tmax(case.timings.get("compile_s", 0.0))
    results, failure, states = {}, None, {}
    targets = targets_sorted(H0_targets)
    last = {"t": time.perf_counter(), "counts": perf.work_counts(PETSc, mpi, case.solver)}

    def keep(kind, p):
        s = quantities.state_summary(case, p.X)
        raw = s.raw
        summ = s.as_dict()
        summ.pop("top_surface_mm")
        now = time.perf_counter()
        summ.update(dofs=case.dofs, load_steps=p.segment[0], newton_iterations=p.segment[1],
                    reused=p.from_guess, u_degree=cfg.u_degree, wall_s=tmax(now - t0),
                    setup_s=setup_s, solve_s=tmax(now - last["t"]), compile_s=compile_s)
        counts = perf.work_counts(PETSc, mpi, case.solver)
        summ["counts"] = perf.work_since(last["counts"], counts)     # this target's solve
        results[p.H0] = summ
        states[p.H0] = (case.mesh, raw, case.spaces.n_vertices)
        last.update(t=time.perf_counter(), counts=counts)

    def failed(f):
        nonlocal failure
        target = next(h for h in targets if h not in results)
        failure = {"H0_target": target, "last_converged_H0": f.error.last_t, "message": f.message,
                   "wall_s": tmax(time.perf_counter() - t0)}
        log(f"    {f.message}")

    # 3D: every level follows the load path (the state transfer interpolates between triangle meshes only)
    use = guess if (guess is not None and cfg.air != Air.PAPER and cfg.dim == 2) else {}
    driver.follow(case, {"path": targets}, on_point=keep, on_failure=failed, guesses=use, increments=False,
                  coarse=False, log=lambda s: log(f"    {s}"))
    case.destroy()
    return results, failure, states


def _plural(n: int, word: str) -> str:
    return f"{n} {word}{'' if n == 1 else 's'}"


def targets_sorted(targets):
    """A path's targets in the order of increasing |H0| (one sign per path)."""
    return sorted(targets, key=abs)


def analyse(values: list, ratio: float = 2.0, levels: list | None = None) -> dict:
    """Differences, observed orders and a Richardson estimate of a sequence refined by ``ratio``.

    With ``levels`` (the h or the scale of each value) the ratio of every step comes from
    them, and an order needs two consecutive steps of the same ratio.
    """
    q = np.asarray(values, dtype=float)
    d = np.diff(q)
    if levels is not None and len(levels) == len(q) and len(q) > 1:
        lv = np.asarray(levels, dtype=float)
        r = np.maximum(lv[:-1] / lv[1:], lv[1:] / lv[:-1])
    else:
        r = np.full(len(d), float(ratio))
    orders = [float("nan")]
    for k in range(1, len(d)):
        if (d[k - 1] != 0 and d[k] != 0 and np.sign(d[k]) == np.sign(d[k - 1]) and r[k] > 1
                and abs(r[k] / r[k - 1] - 1) < 1e-6):
            orders.append(math.log(abs(d[k - 1] / d[k])) / math.log(r[k]))
        else:
            orders.append(float("nan"))
    p = orders[-1] if len(orders) > 1 else float("nan")
    if np.isfinite(p) and p > 0.3:
        ext = q[-1] + d[-1] / (r[-1] ** p - 1)
        err = abs(ext - q[-1])
    else:
        ext, err = float("nan"), float("nan")
    return {"values": q.tolist(), "differences": d.tolist(), "orders": orders, "order": p,
            "extrapolated": float(ext), "error_estimate": float(err),
            "relative_error_finest": float(err / abs(ext)) if np.isfinite(ext) and ext != 0 else float("nan")}


def run(spec: dict, PETSc, output_dir: str | None = None, log=print) -> dict:
    comm = PETSc.COMM_WORLD.tompi4py()
    perf.begin(PETSc)                # PETSc's event counts: the solver work of every level
    out_dir = output_dir or spec["output"]
    t_start = time.perf_counter()
    report = {"spec": spec["path"], "ranks": comm.size, "series": {}}
    for name, s in spec["series"].items():
        kind = s.get("kind", name)
        param, label = SERIES[kind]
        if s.get("degree"):
            label = f"{label}, P{s['degree']} displacement"
        log(f"series {name}: {param} = {s['values']}")
        rows = []
        paths = [sorted([h for h in spec["H0"] if h < 0], reverse=True), sorted([h for h in spec["H0"] if h > 0])]
        if 0.0 in spec["H0"]:
            paths.append([0.0])
        for targets in [p for p in paths if p]:
            guess = None
            for v in s["values"]:
                cfg = level_config(spec, name, v)
                res, failure, states = _solve_level(cfg, PETSc, targets, guess, log)
                guess = states if kind in ("mesh", "box", "extension") else None
                for H0 in targets:
                    r = res.get(H0)
                    row = {"series": name, param: v, "u_degree": cfg.u_degree, "H0_A_per_m": H0,
                           "converged": r is not None}
                    if r:
                        row.update({k: r[k] for k in ("dofs", "load_steps", "newton_iterations", "min_J2",
                                                      "reused", "wall_s", "setup_s", "solve_s", "compile_s",
                                                      "counts", *QUANTITIES)})
                        log(f"  {param} = {v:g}, H0 = {H0:+g}: {r['dofs']} dofs, tip_uz = {r['tip_uz_mm']:.5f} mm, "
                            f"{r['newton_iterations']} its, {_plural(r['counts']['numeric_factorization'], 'factorization')}, "
                            f"{r['wall_s']:.1f} s{' (reused)' if r['reused'] else ''}")
                    else:
                        row.update({"last_converged_H0": failure["last_converged_H0"] if failure else None,
                                    "wall_s": failure["wall_s"] if failure and failure["H0_target"] == H0 else None})
                        last = row["last_converged_H0"]
                        log(f"  {param} = {v:g}, H0 = {H0:+g}: NOT converged (path stopped at "
                            f"{'?' if last is None else f'{last:.0f}'} A/m)")
                    rows.append(row)
        analysis = {}
        if kind in ("mesh", "box"):
            for H0 in spec["H0"]:
                sel = [r for r in rows if r["H0_A_per_m"] == H0 and r["converged"]]
                sel.sort(key=lambda r: -r[param] if kind == "mesh" else r[param])
                if len(sel) < 2:
                    continue
                lv = [r[param] for r in sel]
                analysis[H0] = {q: analyse([r[q] for r in sel], levels=lv) for q in QUANTITIES}
                analysis[H0]["levels"] = lv
                analysis[H0]["dofs"] = [r["dofs"] for r in sel]
        report["series"][name] = {"kind": kind, "param": param, "label": label, "degree": s.get("degree"),
                                  "rows": rows, "analysis": analysis}
    if spec.get("comparison"):
        report["comparison"] = compare(report, spec)
    report["wall_s"] = time.perf_counter() - t_start
    if comm.rank == 0:
        write_report(report, out_dir)
        log(f"wrote {out_dir}/report.md, results.csv, convergence.json and plots ({report['wall_s']:.1f} s)")
    return report


def compare(report: dict, spec: dict) -> dict:
    """The displacement degrees against each other: tip u_z errors, per field, against one
    common reference and against each series' own extrapolation, with the cost of the
    thresholds (see :func:`_cost`)."""
    comp = spec["comparison"]
    degrees = comp["degrees"]
    base = 1 if 1 in degrees else min(degrees)
    fields = {}
    for i, H0 in enumerate(spec["H0"]):
        per = {}
        for d in degrees:
            s = report["series"][f"mesh_p{d}"]
            rows = sorted([r for r in s["rows"] if r["H0_A_per_m"] == H0], key=lambda r: -r["h_beam"])
            levels, cum = [], 0.0
            for r in rows:
                cum += r.get("wall_s") or 0.0
                if r["converged"]:
                    levels.append({k: r[k] for k in ("h_beam", "dofs", "tip_uz_mm", "wall_s", "setup_s", "solve_s",
                                                     "compile_s", "reused", "newton_iterations", "load_steps")}
                                  | {"cumulative_wall_s": cum})
            a = s["analysis"].get(H0, {}).get("tip_uz_mm")
            per[d] = {"levels": levels, "failed_h_beam": [r["h_beam"] for r in rows if not r["converged"]],
                      "own_extrapolated_mm": a["extrapolated"] if a else float("nan"),
                      "own_orders": a["orders"] if a else []}
        if comp["reference"] is not None:
            ref, source = comp["reference"][i], "the value set in the TOML file (mesh.reference)"
            ref_h, ref_order = [], float("nan")
        else:
            lv = per[base]["levels"][-3:]
            ref, ref_order, ref_h = float("nan"), float("nan"), [x["h_beam"] for x in lv]
            if len(lv) == 3:
                a3 = analyse([x["tip_uz_mm"] for x in lv], levels=ref_h)
                ref, ref_order = a3["extrapolated"], a3["order"]
            source = f"the Richardson extrapolation of the finest three P{base} levels"
        for d in degrees:
            own = per[d]["own_extrapolated_mm"]
            for x in per[d]["levels"]:
                x["error_vs_reference"] = _rel(x["tip_uz_mm"], ref)
                x["error_vs_own"] = _rel(x["tip_uz_mm"], own)
            per[d]["own_vs_reference"] = _rel(own, ref)
            per[d]["costs"] = [_cost(per[d]["levels"], thr) for thr in THRESHOLDS]
        fields[H0] = {"reference_mm": ref, "reference_source": source, "reference_h_beam": ref_h,
                      "reference_order": ref_order, "user_reference": comp["reference"] is not None,
                      "series": per}
    return {"degrees": degrees, "base_degree": base, "thresholds": list(THRESHOLDS), "fields": fields}


def _rel(x, ref):
    return float((x - ref) / abs(ref)) if np.isfinite(ref) and ref != 0 and np.isfinite(x) else float("nan")


def _cost(levels: list, thr: float) -> dict:
    """The first level whose |error vs the reference| is below ``thr``, and a log-log
    interpolation of dofs and wall times between it and the level before (never beyond the
    finest level: ``status`` is then 'not reached')."""
    out = {"threshold": thr, "status": "no reference", "level": None, "estimate": None, "rises_again": False,
           "finest": None}
    e = np.array([abs(x["error_vs_reference"]) for x in levels], dtype=float)
    if not len(levels) or not np.all(np.isfinite(e)):
        return out
    f = levels[-1]
    out["finest"] = {"h_beam": f["h_beam"], "dofs": f["dofs"], "error": float(e[-1])}
    below = np.flatnonzero(e < thr)
    if not len(below):
        out["status"] = "not reached"
        return out
    k = int(below[0])
    x = levels[k]
    out["status"] = "reached"
    out["level"] = {"h_beam": x["h_beam"], "dofs": x["dofs"], "wall_s": x["wall_s"],
                    "cumulative_wall_s": x["cumulative_wall_s"], "error": float(e[k])}
    out["rises_again"] = bool(np.any(e[k + 1:] >= thr))
    if k > 0:
        x0 = levels[k - 1]
        e0, e1 = math.log(e[k - 1]), math.log(max(e[k], 1e-12))
        t = (math.log(thr) - e0) / (e1 - e0)
        est = {}
        for key in ("dofs", "wall_s", "cumulative_wall_s"):
            a_, b_ = x0[key], x[key]
            est[key] = float(math.exp(math.log(a_) + t * (math.log(b_) - math.log(a_)))) if a_ > 0 and b_ > 0 \
                else float("nan")
        est["between_h_beam"] = [x0["h_beam"], x["h_beam"]]
        out["estimate"] = est
    return out


def write_report(report: dict, out_dir: str) -> None:
    os.makedirs(out_dir, exist_ok=True)
    keys = ["series", "param_value", "u_degree", "H0_A_per_m", "converged", "dofs", "load_steps",
            "newton_iterations", *WORK_COLUMNS, "min_J2", "reused", "wall_s", "setup_s", "solve_s", "compile_s",
            *QUANTITIES, "last_converged_H0"]
    lines = [",".join(keys)]
    for name, s in report["series"].items():
        for r in s["rows"]:
            r = dict(r, param_value=r[s["param"]], **{k: r["counts"][k] for k in WORK_COLUMNS if "counts" in r})
            lines.append(",".join("" if r.get(k) is None else str(r.get(k, "")) for k in keys))
    _write_text(os.path.join(out_dir, "results.csv"), "\n".join(lines) + "\n")
    output.write_json(os.path.join(out_dir, "convergence.json"), _json_keys(report))
    md = [f"# Convergence study ({report['spec']}, {report['ranks']} rank(s), {report['wall_s']:.0f} s)", ""]
    if report.get("comparison"):
        md += _comparison_md(report)
    for name, s in report["series"].items():
        p = s["param"]
        md += [f"## Series `{name}`: {s['label']}", ""]
        md += [f"| {p} | H0 (A/m) | dofs | tip_uz (mm) | tip_ux (mm) | energy (J/m) | its | factorizations "
               "| min J2 | wall (s) | note |",
               "|---|---|---|---|---|---|---|---|---|---|---|"]
        for r in s["rows"]:
            if r["converged"]:
                md.append(f"| {r[p]:g} | {r['H0_A_per_m']:+g} | {r['dofs']} | {r['tip_uz_mm']:.5f} | "
                          f"{r['tip_ux_mm']:.5f} | {r['energy_J_per_m']:.6g} | {r['newton_iterations']} | "
                          f"{r['counts']['numeric_factorization']} | "
                          f"{r['min_J2']:.3f} | {r['wall_s']:.1f} | {'reused' if r['reused'] else 'path'} |")
            else:
                last = r.get("last_converged_H0")
                md.append(f"| {r[p]:g} | {r['H0_A_per_m']:+g} | | | | | | | | | path stopped at "
                          f"{'?' if last is None else f'{last:.0f}'} A/m |")
        md.append("")
        for H0, a in s["analysis"].items():
            md += [f"### {name}, H0 = {H0:+g} A/m", "",
                   "| quantity | values | differences | observed orders | extrapolated | error estimate | "
                   "rel. error of finest |", "|---|---|---|---|---|---|---|"]
            for q in QUANTITIES:
                x = a[q]
                md.append(f"| {q} | {_fmt(x['values'])} | {_fmt(x['differences'])} | {_fmt(x['orders'], 2)} | "
                          f"{x['extrapolated']:.6g} | {x['error_estimate']:.3g} | {x['relative_error_finest']:.2e} |")
            md.append("")
        if name in ("extension", "paper"):
            ref = report["series"].get("extension") if name == "paper" else None
            md += _air_summary(s, ref)
    _write_text(os.path.join(out_dir, "report.md"), "\n".join(md) + "\n")
    if report.get("comparison"):
        _write_comparison_csv(report["comparison"], out_dir)
        plot_comparison(report["comparison"], report["ranks"], out_dir)
    plot(report, out_dir)


def _write_text(path, text):
    with output.atomic_path(path) as tmp:
        with open(tmp, "w") as f:
            f.write(text)


WALL_NOTE = (
    "Wall time of a level (`level wall`): the wall clock (maximum over the ranks) from the start of "
    "the level to its result for this field: gmsh meshing, dof maps, partition and assembler set-up, "
    "loading the Numba kernels (cached after the first run; a cold compile shows in `compile_s` of "
    "degree_comparison.csv), then, on the coarsest level of a series, the whole load path from the "
    "unloaded beam (gravity, then H0 by continuation), and on every finer level the interpolation of "
    "the previous level's converged state and Newton at the target field, plus the tip post-processing "
    "(with several fields of one sign, also the solves of the smaller fields of that path). "
    "`cumulative` adds the levels of the series up to this one (failed levels included): the cost of "
    "reaching this level from scratch with this sequence of meshes. Timings are of this run on {ranks} rank(s) and depend on the load of the "
    "machine; compare them within one run.")


def _pct(x, nd=2):
    return "n/a" if x is None or not np.isfinite(x) else f"{100 * x:+.{nd}f} %"


def _cost_cells(c):
    """(first level, dofs, level wall, cumulative, estimate, note) of a cost entry."""
    thr = f"{100 * c['threshold']:g} %"
    if c["status"] == "no reference":
        return ["no reference", "", "", "", "", ""]
    if c["status"] == "not reached":
        f = c["finest"]
        return ["not reached", "", "", "", "",
                f"finest level h_beam {f['h_beam']:g} mm ({f['dofs']:,} dofs) has |error| "
                f"{100 * f['error']:.3g} %; not extrapolated beyond it"]
    lv, est = c["level"], c["estimate"]
    note = []
    if est is None:
        e = "already at the coarsest level"
    else:
        e = (f"{est['dofs']:,.0f} dofs, {est['wall_s']:.1f} s (cumulative {est['cumulative_wall_s']:.1f} s), "
             f"between h_beam {est['between_h_beam'][0]:g} and {est['between_h_beam'][1]:g} mm")
    if c["rises_again"]:
        note.append(f"|error| is above {thr} again at a finer level")
    return [f"h_beam {lv['h_beam']:g} mm (|error| {100 * lv['error']:.3g} %)", f"{lv['dofs']:,}",
            f"{lv['wall_s']:.1f}", f"{lv['cumulative_wall_s']:.1f}", e, "; ".join(note)]


def _comparison_md(report) -> list:
    comp = report["comparison"]
    degs = comp["degrees"]
    base = comp["base_degree"]
    names = ", ".join(f"`mesh_p{d}`" for d in degs)
    md = [f"## Displacement degree: {' vs '.join(f'P{d}' for d in degs)}, tip u_z (series {names})", ""]
    first = next(iter(comp["fields"].values()))
    if first["user_reference"]:
        md += ["Errors are relative to ONE common reference per field: **the value set in the TOML file "
               "(`mesh.reference`)**. `own`: against the series' own Richardson extrapolation (its finest "
               "three levels). Errors are signed, (value - reference) / |reference|.", ""]
    else:
        md += [f"Errors are relative to ONE common reference per field: **the Richardson extrapolation of "
               f"the finest three P{base} levels** (set `mesh.reference` in the TOML file to use another "
               f"value). `own`: against the series' own Richardson extrapolation (its finest three levels). "
               f"Errors are signed, (value - reference) / |reference|. "
               f"The P{base} errors of the finest levels are therefore estimates by construction (the "
               f"finest one is the Richardson error estimate).", ""]
    md += [WALL_NOTE.format(ranks=report["ranks"]), ""]
    for H0, f in comp["fields"].items():
        ref = f["reference_mm"]
        if f["user_reference"]:
            what = "set in the TOML file"
        else:
            hs = ", ".join(f"{h:g}" for h in f["reference_h_beam"])
            what = (f"Richardson extrapolation of P{base} at h_beam {hs} mm, observed order "
                    f"{f['reference_order']:.2f}" if np.isfinite(ref) else
                    f"no Richardson extrapolation of P{base} (fewer than three converged levels or "
                    "no consistent order): errors and costs are not available")
        md += [f"### H0 = {H0 / 1e3:+g} kA/m: reference tip u_z = {ref:.5g} mm ({what})", ""]
        parts = []
        for d in degs:
            s = f["series"][d]
            if np.isfinite(s["own_extrapolated_mm"]):
                parts.append(f"P{d} {s['own_extrapolated_mm']:.5g} mm (observed orders {_fmt(s['own_orders'], 2)}; "
                             f"{_pct(s['own_vs_reference'])} from the reference)")
            else:
                parts.append(f"P{d} none (observed orders {_fmt(s['own_orders'], 2)}: no consistent order "
                             "from its finest three levels)")
        md.append("Own extrapolations: " + "; ".join(parts) + ".")
        spread = [abs(f["series"][d]["own_vs_reference"]) for d in degs
                  if np.isfinite(f["series"][d]["own_vs_reference"])]
        if len(spread) > 1 or (f["user_reference"] and spread):
            md.append(f"They differ from the reference by up to {100 * max(spread):.2g} %: errors below about "
                      "that are not resolved by this reference.")
        failed = [(d, h) for d in degs for h in f["series"][d]["failed_h_beam"]]
        if failed:
            md.append("Not converged (no value): " + ", ".join(f"P{d} at h_beam {h:g} mm" for d, h in failed) + ".")
        md += ["", "| degree | h_beam (mm) | dofs | tip u_z (mm) | error vs reference | error vs own | "
               "level wall (s) | cumulative (s) | solved by |", "|---|---|---|---|---|---|---|---|---|"]
        for d in degs:
            for x in f["series"][d]["levels"]:
                how = "previous level + Newton" if x["reused"] else "load path"
                if x["compile_s"] > 1.0:
                    how += f" (incl. {x['compile_s']:.0f} s kernel compile)"
                md.append(f"| P{d} | {x['h_beam']:g} | {x['dofs']:,} | {x['tip_uz_mm']:.5f} | "
                          f"{_pct(x['error_vs_reference'])} | {_pct(x['error_vs_own'])} | {x['wall_s']:.1f} | "
                          f"{x['cumulative_wall_s']:.1f} | {how} |")
        md.append("")
    md += ["### Cost of reaching the thresholds", "",
           "The first level whose |error| against the common reference is below the threshold, its dofs and "
           "wall times; the estimate interpolates log(dofs) and log(time) linearly in log(error) between that "
           "level and the one before (never beyond the finest level: `not reached` then).", "",
           "| H0 (kA/m) | degree | threshold | first level below | dofs | level wall (s) | cumulative (s) | "
           "estimate (log-log) | note |", "|---|---|---|---|---|---|---|---|---|"]
    for H0, f in comp["fields"].items():
        for d in degs:
            for c in f["series"][d]["costs"]:
                md.append(f"| {H0 / 1e3:+g} | P{d} | {100 * c['threshold']:g} % | " + " | ".join(_cost_cells(c)) + " |")
    md += ["", "Figure: `degree_comparison.png`; tables: `degree_comparison.csv`, `degree_costs.csv`.", ""]
    return md


def _write_comparison_csv(comp, out_dir) -> None:
    keys = ["H0_A_per_m", "u_degree", "h_beam", "dofs", "tip_uz_mm", "reference_mm", "reference",
            "rel_error_vs_reference", "own_extrapolated_mm", "rel_error_vs_own", "wall_s", "cumulative_wall_s",
            "setup_s", "solve_s", "compile_s", "solved_by", "newton_iterations", "load_steps"]
    lines = [",".join(keys)]
    for H0, f in comp["fields"].items():
        for d, s in f["series"].items():
            for x in s["levels"]:
                v = [H0, d, x["h_beam"], x["dofs"], x["tip_uz_mm"], f["reference_mm"],
                     "user" if f["user_reference"] else f"richardson_p{comp['base_degree']}",
                     x["error_vs_reference"], s["own_extrapolated_mm"], x["error_vs_own"], x["wall_s"],
                     x["cumulative_wall_s"], x["setup_s"], x["solve_s"], x["compile_s"],
                     "reused" if x["reused"] else "path", x["newton_iterations"], x["load_steps"]]
                lines.append(",".join(str(a) for a in v))
    _write_text(os.path.join(out_dir, "degree_comparison.csv"), "\n".join(lines) + "\n")
    keys = ["H0_A_per_m", "u_degree", "threshold", "status", "h_beam", "dofs", "wall_s", "cumulative_wall_s",
            "rel_error", "estimate_dofs", "estimate_wall_s", "estimate_cumulative_wall_s", "rises_again"]
    lines = [",".join(keys)]
    for H0, f in comp["fields"].items():
        for d, s in f["series"].items():
            for c in s["costs"]:
                lv, est = c["level"] or {}, c["estimate"] or {}
                v = [H0, d, c["threshold"], c["status"].replace(" ", "_"), lv.get("h_beam"), lv.get("dofs"),
                     lv.get("wall_s"), lv.get("cumulative_wall_s"), lv.get("error"), est.get("dofs"),
                     est.get("wall_s"), est.get("cumulative_wall_s"), c["rises_again"]]
                lines.append(",".join("" if a is None else str(a) for a in v))
    _write_text(os.path.join(out_dir, "degree_costs.csv"), "\n".join(lines) + "\n")


def _air_summary(s, ref=None) -> list:
    """Relative change of tip_uz against the extension model's first level (or the series' first)."""
    p = s["param"]
    what = "the extension model (first stiffening of its series)" if ref else "the first value of the series"
    out = [f"Relative change of tip_uz against {what}:", ""]
    by_h = {}
    for r in s["rows"]:
        by_h.setdefault(r["H0_A_per_m"], []).append(r)
    for H0, rows in by_h.items():
        pool = ref["rows"] if ref else rows
        base = next((r for r in pool if r["converged"] and r["H0_A_per_m"] == H0), None)
        if base is None:
            continue
        parts = []
        for r in rows:
            if r["converged"]:
                parts.append(f"{p} = {r[p]:g}: {r['tip_uz_mm'] / base['tip_uz_mm'] - 1:+.2e}")
            else:
                last = r.get("last_converged_H0")
                parts.append(f"{p} = {r[p]:g}: path stopped at {last:.0f} A/m" if last is not None
                             else f"{p} = {r[p]:g}: not converged")
        out.append(f"- H0 = {H0:+g} A/m: " + "; ".join(parts))
    return out + [""]


def _fmt(v, nd=5):
    return ", ".join("nan" if not np.isfinite(x) else f"{x:.{nd}g}" for x in v)


def _json_keys(report):
    def keys(o):
        if isinstance(o, dict):
            return {str(k): keys(v) for k, v in o.items()}
        if isinstance(o, list):
            return [keys(v) for v in o]
        return o
    return keys(report)


def plot(report, out_dir) -> None:
    plt = plotting.pyplot()

    for name, s in report["series"].items():
        if s.get("kind", name) not in ("mesh", "box") or not s["analysis"]:
            continue
        fig, axes = plt.subplots(1, 2, figsize=(10, 4))
        drawn = 0
        for H0, a in s["analysis"].items():
            x = a["tip_uz_mm"]
            if not np.isfinite(x["extrapolated"]):
                continue
            drawn += 1
            err = np.abs(np.array(x["values"]) - x["extrapolated"]) / abs(x["extrapolated"])
            ok = err > 0
            axes[0].loglog(np.array(a["dofs"])[ok], err[ok], "o-", label=f"H0 = {H0 / 1e3:+g} kA/m")
            axes[1].loglog(np.array(a["levels"])[ok], err[ok], "o-", label=f"H0 = {H0 / 1e3:+g} kA/m")
        axes[0].set_xlabel("dofs")
        axes[1].set_xlabel(s["label"])
        axes[0].set_ylabel("relative error of tip u_z\n(vs Richardson extrapolation)")
        for ax in axes:
            ax.grid(True, which="both", alpha=0.3)
            if drawn:
                ax.legend()
        fig.suptitle(f"convergence: {name} series")
        fig.tight_layout()
        plotting.save(fig, os.path.join(out_dir, f"{name}_convergence.png"))


def plot_comparison(comp, ranks, out_dir) -> None:
    """|error| of tip u_z against the common reference vs dofs and vs the level's wall time."""
    plt = plotting.pyplot()

    colours = {1: "tab:blue", 2: "tab:red"}
    styles = [("o", "-"), ("s", "--"), ("^", ":"), ("D", "-."), ("v", "-")]
    fig, axes = plt.subplots(1, 2, figsize=(12, 4.8))
    for j, (H0, f) in enumerate(comp["fields"].items()):
        mk, ls = styles[j % len(styles)]
        for d, s in f["series"].items():
            e = np.array([abs(x["error_vs_reference"]) for x in s["levels"]], dtype=float)
            ok = np.isfinite(e) & (e > 0)
            if not ok.any():
                continue
            lab = f"P{d}, H0 = {H0 / 1e3:+g} kA/m"
            col = colours.get(d, "k")
            xv = {k: np.array([x[k] for x in s["levels"]], dtype=float)
                  for k in ("dofs", "wall_s", "cumulative_wall_s")}
            axes[0].loglog(xv["dofs"][ok], 100 * e[ok], marker=mk, ls=ls, color=col, label=lab)
            axes[1].loglog(xv["cumulative_wall_s"][ok], 100 * e[ok], marker=mk, ls=ls, color=col, label=lab)
            axes[1].loglog(xv["wall_s"][ok], 100 * e[ok], marker=mk, ls="none", color=col, mfc="none", alpha=0.8)
    axes[1].plot([], [], marker="o", ls="-", color="0.3", label="cumulative over the series' levels")
    axes[1].plot([], [], marker="o", ls="none", mfc="none", color="0.3", label="the level alone (from the previous)")
    for ax in axes:
        for thr in comp["thresholds"]:
            ax.axhline(100 * thr, color="0.4", lw=0.9, ls=(0, (4, 3)))
            ax.annotate(f"{100 * thr:g} %", xy=(1.0, 100 * thr), xycoords=("axes fraction", "data"),
                        xytext=(-3, 2), textcoords="offset points", ha="right", va="bottom", fontsize=8,
                        color="0.3")
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=8)
    from matplotlib import ticker

    def g(v, _):
        return f"{v:g}"

    for ax, xfmt in zip(axes, (lambda v, _: f"{v / 1e3:g}k", g)):
        for axis, fmt in ((ax.xaxis, xfmt), (ax.yaxis, g)):
            axis.set_major_locator(ticker.LogLocator(subs=(1.0, 2.0, 5.0)))
            axis.set_major_formatter(ticker.FuncFormatter(fmt))
            axis.set_minor_formatter(ticker.NullFormatter())
    axes[0].set_xlabel("dofs")
    axes[0].set_ylabel("|relative error of tip u_z| (%)")
    axes[1].set_xlabel(f"wall time (s, {ranks} rank(s))")
    first = next(iter(comp["fields"].values()))
    ref = ("reference: mesh.reference of the TOML file" if first["user_reference"] else
           f"reference: Richardson extrapolation of the finest three P{comp['base_degree']} levels")
    fig.suptitle(f"tip deflection: {' vs '.join(f'P{d}' for d in comp['degrees'])} displacement; {ref}")
    fig.tight_layout()
    plotting.save(fig, os.path.join(out_dir, "degree_comparison.png"))
