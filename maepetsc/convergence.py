"""Scripted convergence studies: mesh refinement, air-box size and the air model.

``python -m maepetsc convergence FILE.toml`` (see ``runs/convergence.toml``). For every
series and every field H0 it solves the case at each level and reports, for tip_uz, tip_ux
and the energy, the values, the differences between levels, the observed order, a
Richardson-extrapolated value with its error estimate, a CSV, a markdown report and
log-log plots of the error against dofs and h. Converged states are reused across levels
(interpolated onto the next mesh, then one Newton solve at the target load), so a study
costs little more than its finest solves; the paper air model is always followed along the
full load path, because where that path stops is one of the results.
"""
from __future__ import annotations

import math
import os
import time

import numpy as np

from maepetsc import config as cfgmod
from maepetsc import output, postprocess
from maepetsc.continuation import ContinuationError

QUANTITIES = ("tip_uz_mm", "tip_ux_mm", "energy_J_per_m")
SERIES = {
    "mesh": ("h_beam", "element size in the beam, mm"),
    "box": ("scale", "air box scale factor (x model.md's 60 60 90 mm)"),
    "extension": ("motion_exponent", "mesh-motion stiffening exponent p"),
    "paper": ("A", "fictitious air stiffness A of the paper model"),
}
TOP_KEYS = {"output", "case", *SERIES}


def load(path: str) -> dict:
    spec = cfgmod.load_toml(path)
    unknown = set(spec) - TOP_KEYS
    if unknown:
        raise cfgmod.ConfigError(f"{path}: unknown key(s) {sorted(unknown)} (allowed: {sorted(TOP_KEYS)})")
    case = dict(spec.get("case", {}))
    H0 = case.pop("H0", [-40e3, 40e3])
    if not isinstance(H0, list) or not H0 or not all(isinstance(h, (int, float)) for h in H0):
        raise cfgmod.ConfigError(f"{path}: case.H0 = {H0!r}: expected a list of fields in A/m")
    cfgmod.validate(case)   # checks the common keys early
    series = {}
    for name, (param, _) in SERIES.items():
        if name not in spec:
            continue
        s = dict(spec[name])
        vals = s.pop(param, None)
        if not isinstance(vals, list) or len(vals) < 2:
            raise cfgmod.ConfigError(f"{path}: {name}.{param} = {vals!r}: expected a list of at least 2 values")
        for v in vals:
            if not isinstance(v, (int, float)) or v <= 0:
                raise cfgmod.ConfigError(f"{path}: {name}.{param} contains {v!r}: values must be > 0")
        cfgmod.validate(case | s)
        series[name] = {"values": [float(v) for v in vals], "overrides": s}
    if not series:
        raise cfgmod.ConfigError(f"{path}: no series ({', '.join(SERIES)}) to run")
    return {"path": path, "output": spec.get("output", "out/convergence"), "case": case,
            "H0": [float(h) for h in H0], "series": series}


def level_config(spec, name, value) -> dict:
    c = dict(spec["case"]) | spec["series"][name]["overrides"]
    if name == "mesh":
        c["h_beam"] = value
    elif name == "box":
        box = c.get("box", [60.0, 60.0, 90.0])
        c["box"] = [b * value for b in box]
    elif name == "extension":
        c["air"] = "extension"
        c["motion_exponent"] = value
    elif name == "paper":
        c["air"] = "paper"
        c["A"] = value
    return cfgmod.validate(c)


def _solve_level(cfg, PETSc, H0_targets, guess, log):
    """Solve one level for the targets (one sign); returns {H0: summary}, failure info, new guesses."""
    from maepetsc.problem import Cantilever
    from maepetsc.transfer import interpolate_raw, set_state_from_raw

    t0 = time.perf_counter()
    case = Cantilever(cfg, PETSc)
    g = 1.0 if cfg["gravity"] else 0.0
    results, failure, states = {}, None, {}
    at_load = False            # case.X holds a converged state at (g, case.H0)
    for H0 in targets_sorted(H0_targets):
        reused = False
        steps = iters = 0
        if guess is not None and H0 in guess and cfg["air"] != "paper":
            src_mesh, src_raw, src_nv = guess[H0]
            h_prev = case.H0
            Y = case.X.duplicate()
            set_state_from_raw(case, interpolate_raw(src_mesh, src_raw, src_nv, case.mesh, case.spaces), vec=Y)
            case.set_load(g, H0)
            ok, its, reason = case.solver.solve(Y)
            if ok:
                Y.copy(case.X)
                reused, steps, iters = True, 1, its
            else:
                case.set_load(g if at_load else 0.0, h_prev if at_load else 0.0)
                log(f"    reuse failed at H0 = {H0:g} ({reason}); following the load path instead")
            Y.destroy()
        if not reused:
            try:
                if not at_load:
                    case.X.set(0.0)
                    case.set_load(0.0, 0.0)
                    if cfg["gravity"]:
                        s_, i_, _ = case.solve_gravity()
                        steps, iters = steps + s_, iters + i_
                if H0 != case.H0:
                    _, (s_, i_, _) = case.follow_H0([H0])
                    steps, iters = steps + s_, iters + i_
            except ContinuationError as e:
                failure = {"H0_target": H0, "last_converged_H0": e.last_t, "message": str(e)}
                log(f"    {e}")
                break
        at_load = True
        summ = postprocess.state_summary(case, case.X)
        raw = summ.pop("_raw")
        summ.pop("top_surface_mm")
        summ.update(dofs=case.dofs, load_steps=steps, newton_iterations=iters, reused=reused,
                    wall_s=time.perf_counter() - t0)
        results[H0] = summ
        states[H0] = (case.mesh, raw, case.spaces.n_vertices)
    case.destroy()
    return results, failure, states


def targets_sorted(targets):
    """A path's targets in the order of increasing |H0| (one sign per path)."""
    return sorted(targets, key=abs)


def analyse(values: list, ratio: float = 2.0) -> dict:
    """Differences, observed orders and a Richardson estimate of a sequence refined by ``ratio``."""
    q = np.asarray(values, dtype=float)
    d = np.diff(q)
    orders = [float("nan")]
    for k in range(1, len(d)):
        if d[k - 1] != 0 and d[k] != 0 and np.sign(d[k]) == np.sign(d[k - 1]):
            orders.append(math.log(abs(d[k - 1] / d[k])) / math.log(ratio))
        else:
            orders.append(float("nan"))
    p = orders[-1] if len(orders) > 1 else float("nan")
    if np.isfinite(p) and p > 0.3:
        ext = q[-1] + d[-1] / (ratio ** p - 1)
        err = abs(ext - q[-1])
    else:
        ext, err = float("nan"), float("nan")
    return {"values": q.tolist(), "differences": d.tolist(), "orders": orders, "order": p,
            "extrapolated": float(ext), "error_estimate": float(err),
            "relative_error_finest": float(err / abs(ext)) if np.isfinite(ext) and ext != 0 else float("nan")}


def run(spec: dict, PETSc, output_dir: str | None = None, log=print) -> dict:
    comm = PETSc.COMM_WORLD.tompi4py()
    out_dir = output_dir or spec["output"]
    t_start = time.perf_counter()
    report = {"spec": spec["path"], "ranks": comm.size, "series": {}}
    for name, s in spec["series"].items():
        param, label = SERIES[name]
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
                guess = states if name in ("mesh", "box", "extension") else None
                for H0 in targets:
                    r = res.get(H0)
                    row = {"series": name, param: v, "H0_A_per_m": H0, "converged": r is not None}
                    if r:
                        row.update({k: r[k] for k in ("dofs", "load_steps", "newton_iterations", "min_J2",
                                                      "reused", "wall_s", *QUANTITIES)})
                        log(f"  {param} = {v:g}, H0 = {H0:+g}: {r['dofs']} dofs, tip_uz = {r['tip_uz_mm']:.5f} mm, "
                            f"{r['newton_iterations']} its, {r['wall_s']:.1f} s{' (reused)' if r['reused'] else ''}")
                    else:
                        row.update({"last_converged_H0": failure["last_converged_H0"] if failure else None})
                        last = row["last_converged_H0"]
                        log(f"  {param} = {v:g}, H0 = {H0:+g}: NOT converged (path stopped at "
                            f"{'?' if last is None else f'{last:.0f}'} A/m)")
                    rows.append(row)
        analysis = {}
        if name in ("mesh", "box"):
            for H0 in spec["H0"]:
                sel = [r for r in rows if r["H0_A_per_m"] == H0 and r["converged"]]
                sel.sort(key=lambda r: -r[param] if name == "mesh" else r[param])
                if len(sel) < 2:
                    continue
                analysis[H0] = {q: analyse([r[q] for r in sel]) for q in QUANTITIES}
                analysis[H0]["levels"] = [r[param] for r in sel]
                analysis[H0]["dofs"] = [r["dofs"] for r in sel]
        report["series"][name] = {"param": param, "label": label, "rows": rows, "analysis": analysis}
    report["wall_s"] = time.perf_counter() - t_start
    if comm.rank == 0:
        write_report(report, out_dir)
        log(f"wrote {out_dir}/report.md, results.csv, convergence.json and plots ({report['wall_s']:.1f} s)")
    return report


def write_report(report: dict, out_dir: str) -> None:
    os.makedirs(out_dir, exist_ok=True)
    keys = ["series", "param_value", "H0_A_per_m", "converged", "dofs", "load_steps", "newton_iterations",
            "min_J2", "reused", "wall_s", *QUANTITIES, "last_converged_H0"]
    lines = [",".join(keys)]
    for name, s in report["series"].items():
        for r in s["rows"]:
            r = dict(r, param_value=r[s["param"]])
            lines.append(",".join("" if r.get(k) is None else str(r.get(k, "")) for k in keys))
    with output.atomic_path(os.path.join(out_dir, "results.csv")) as tmp:
        with open(tmp, "w") as f:
            f.write("\n".join(lines) + "\n")
    output.write_json(os.path.join(out_dir, "convergence.json"), _json_keys(report))
    md = [f"# Convergence study ({report['spec']}, {report['ranks']} rank(s), {report['wall_s']:.0f} s)", ""]
    for name, s in report["series"].items():
        p = s["param"]
        md += [f"## Series `{name}`: {s['label']}", ""]
        md += [f"| {p} | H0 (A/m) | dofs | tip_uz (mm) | tip_ux (mm) | energy (J/m) | its | min J2 | note |",
               "|---|---|---|---|---|---|---|---|---|"]
        for r in s["rows"]:
            if r["converged"]:
                md.append(f"| {r[p]:g} | {r['H0_A_per_m']:+g} | {r['dofs']} | {r['tip_uz_mm']:.5f} | "
                          f"{r['tip_ux_mm']:.5f} | {r['energy_J_per_m']:.6g} | {r['newton_iterations']} | "
                          f"{r['min_J2']:.3f} | {'reused' if r['reused'] else 'path'} |")
            else:
                last = r.get("last_converged_H0")
                md.append(f"| {r[p]:g} | {r['H0_A_per_m']:+g} | | | | | | | path stopped at "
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
    with output.atomic_path(os.path.join(out_dir, "report.md")) as tmp:
        with open(tmp, "w") as f:
            f.write("\n".join(md) + "\n")
    plot(report, out_dir)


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
    r = dict(report)
    r["series"] = {n: dict(s, analysis={str(k): v for k, v in s["analysis"].items()})
                   for n, s in report["series"].items()}
    return r


def plot(report, out_dir) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    for name in ("mesh", "box"):
        s = report["series"].get(name)
        if not s or not s["analysis"]:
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
        for ax in axes:
            ax.set_ylabel("relative error of tip u_z vs Richardson extrapolation")
            ax.grid(True, which="both", alpha=0.3)
            if drawn:
                ax.legend()
        fig.suptitle(f"convergence: {name} series")
        fig.tight_layout()
        with output.atomic_path(os.path.join(out_dir, f"{name}_convergence.png")) as tmp:
            fig.savefig(tmp, dpi=110)
        plt.close(fig)
