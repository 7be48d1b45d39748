"""The files of one solved case (``solve``, ``modes``, ``ringdown`` and the Python API alike):
the JSON result and the output directory (``fields.vtu``, ``top_surface.csv``, ``result.json``,
an analysis' own files), the checks of those targets before any work, and the last converged
state of a failed solve (``DIR/last_converged/``). Rank 0 writes; docs/outputs.md lists the files.
"""
from __future__ import annotations

import contextlib
import glob
import os
import time

from maepetsc.post import modeplots, output, shapes
from maepetsc.solve import perf, quantities

# keys of a config that say where results go, not what they are
NOT_SETTINGS = ("output", "json", "write_mesh", "force")
# files of an output directory that only some runs write: removed when this run did not write them
# (a figure is a PNG and a PDF: maepetsc.post.plotting.save)
OPTIONAL_FILES = ("top_surface.csv", "shape.png", "shape.pdf", "modes.vtu", "modes.png", "modes.pdf",
                  "modes/*.pvd", "modes/*/*.vtu", "ringdown.csv", "ringdown.png", "ringdown.pdf", "ringdown.pvd",
                  "ringdown/*.vtu", "last_converged/*")


def settings_of(cfg, extra: dict | None = None) -> dict:
    """The validated keys of a run that determine its results (``extra``: a command's own keys)."""
    return {k: v for k, v in {**cfg.to_dict(), **(extra or {})}.items() if k not in NOT_SETTINGS}


def check_targets(cfg, comm, settings: dict, command: str = "solve") -> None:
    """Refuse (ConfigError on every rank, before any work) output targets that cannot be written,
    and an output directory holding results of other settings or of another command (unless
    ``force``). ``comm``: mpi4py."""
    d = cfg.output
    checks = [lambda: output.check_targets(files=[cfg.json, cfg.write_mesh], dirs=[d])]
    if d and not cfg.force:
        checks += [lambda sub=sub: output.other_results(sub, command, settings)
                   for sub in (d, os.path.join(d, "last_converged"))]
    output.check_on_root(comm, *checks)


def write(solution, cfg, settings: dict, log=None, modal=None, ringdown=None):
    """The JSON result (``cfg.json``) and the directory ``cfg.output`` of a :class:`Solution`, with
    the files of its analyses: ``modal`` (:class:`~maepetsc.solve.modes.ModalResult`: ``modes.vtu``,
    ``modes.png``), ``ringdown`` (:class:`~maepetsc.solve.ringdown.Ringdown`: ``ringdown.csv``,
    ``ringdown.png``). Returns the result as written (with ``settings`` and the output time); every
    rank calls it, rank 0 writes."""
    log = log or (lambda s: None)

    def extra(d):
        names = []
        if modal is not None and ringdown is None:
            modeplots.write_modes_vtu(os.path.join(d, "modes.vtu"), solution.case, solution.raw, modal.modes)
            modeplots.plot_modes(os.path.join(d, "modes.png"), solution.case, solution.raw, modal.modes)
            names += ["modes.vtu", "modes.png", "modes.pdf"]
            names += [os.path.relpath(f, d) for f in
                      modeplots.write_mode_animations(d, solution.case, solution.raw, modal.modes)]
        if ringdown is not None:
            vs = solution.result.analyses["ringdown_vs_modal"]
            output.write_columns_csv(os.path.join(d, "ringdown.csv"),
                                     {"t_s": ringdown.t_s, "tip_duz_mm": ringdown.tip_duz_mm})
            modeplots.plot_ringdown(os.path.join(d, "ringdown.png"), ringdown, vs["f_modal_Hz"], vs["Q_modal"])
            names += ["ringdown.csv", "ringdown.png", "ringdown.pdf"]
            names += [os.path.relpath(f, d) for f in modeplots.write_ringdown_frames(d, solution.case, ringdown)]
        return names

    res = solution.result.replace(settings=settings)
    if solution.case.comm.rank != 0:
        return res
    t0 = time.perf_counter()
    d = cfg.output
    more = []
    if d:
        # fields first, the JSON files last: they carry the output time (timings_s.output_s)
        case = solution.case
        point, cell = quantities.fields(case, solution.raw)
        output.write_fields_vtu(os.path.join(d, "fields.vtu"), case.mesh, point, cell)
        if res.top_surface_mm is not None:
            output.write_top_surface_csv(os.path.join(d, "top_surface.csv"), res.top_surface_mm)
        shapes.plot_shape(os.path.join(d, "shape.png"), case.mesh, point["u_mm"] * 1e-3, title=_shape_title(res),
                          tip_mm=_tip_xz(res, cfg))
        more = ["shape.png", "shape.pdf"] + extra(d)
    tm = dict(res.timings_s, output_s=time.perf_counter() - t0)
    rss = list(res.peak_rss_MB_per_rank)
    if rss:
        rss[0] = max(rss[0], round(perf.rss_MB(), 1))        # rank 0 wrote the fields
    res = res.replace(timings_s=tm, peak_rss_MB_per_rank=rss)
    data = res.to_json()
    if cfg.json:
        output.write_json(cfg.json, data)
    if d:
        output.write_json(os.path.join(d, "result.json"), data)
        written = [os.path.join(d, f) for f in ["fields.vtu", "result.json"]
                   + (["top_surface.csv"] if res.top_surface_mm is not None else []) + more]
        output.remove_stale(d, OPTIONAL_FILES, written)     # an earlier run's files beside these would mislead
        for sub in ("last_converged", "ringdown", *glob.glob(os.path.join(d, "modes", "mode_*")), "modes"):
            with contextlib.suppress(OSError):
                os.rmdir(os.path.join(d, sub))                 # only if emptied
        vtu = "3D, mm" if cfg.dim == 3 else "model z is its y axis"
        frames = [f for f in written if f.endswith(".vtu")
                  and os.path.relpath(f, d).startswith(("modes" + os.sep, "ringdown" + os.sep))]
        shown = [f for f in written if f not in frames]
        log(f"wrote {', '.join(shown)}{f' and {len(frames)} animation frames' if frames else ''} "
            f"(VTU: {vtu}; docs/outputs.md)")
    return res


def _shape_title(res) -> str:
    tip = f"tip uz = {res.tip_uz_mm:.3f} mm, " if res.tip_uz_mm is not None else ""
    ang = f"tip angle {res.tip_angle_deg:.1f} deg, " if res.tip_angle_deg is not None else ""
    return f"H0 = {res.H0_A_per_m / 1e3:g} kA/m: {tip}{ang}deformed (blue) over undeformed (grey)"


def _tip_xz(res, cfg):
    """The deformed tip (x, z) in mm, or None without a tip vertex."""
    if res.tip_uz_mm is None:
        return None
    return (cfg.length + res.tip_ux_mm, res.tip_uz_mm)


def write_last_converged(case, error, cfg, settings: dict, log=None) -> None:
    """After a failed solve (``error``: the ContinuationError): the last converged state of
    ``case`` into ``DIR/last_converged/`` (fields, top surface, a ``result.json`` saying what
    failed). Collective (the state is gathered); nothing is lost that was computed."""
    if not cfg.output:
        return
    s = quantities.state_summary(case, case.X)
    if case.comm.rank != 0:
        return
    d = os.path.join(cfg.output, "last_converged")
    res = dict(s.as_dict(), failed=str(error), last_converged_load=error.last_t, load=error.load_name,
               params=case.material, settings=settings)
    point, cell = quantities.fields(case, s.raw)
    output.write_fields_vtu(os.path.join(d, "fields.vtu"), case.mesh, point, cell)
    written = [os.path.join(d, "fields.vtu")]
    if s.top_surface_mm is not None:
        output.write_top_surface_csv(os.path.join(d, "top_surface.csv"), s.top_surface_mm)
        written.append(os.path.join(d, "top_surface.csv"))
    output.write_json(os.path.join(d, "result.json"), res)
    written.append(os.path.join(d, "result.json"))
    (log or (lambda m: None))(f"wrote {', '.join(written)} (the last converged state; docs/outputs.md)")
