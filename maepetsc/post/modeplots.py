"""Mode shapes for ParaView (VTU, and each mode's animation: a phase series of the beam with a
``.pvd`` collection), a figure of the first modes about the equilibrium, and the ring-down's tip
signal and its frames (``ringdown.pvd``).

Each mode is normalised to a largest beam displacement of 1 (``maepetsc.solve.modes``);
the VTU writes it as ``mode_K`` (dimensionless, vertex values, point data next to the
equilibrium's ``u_mm``): in ParaView, warp by ``u_mm`` and then by ``mode_K`` scaled.
"""
from __future__ import annotations

import os

import numpy as np

from maepetsc.post import output, plotting, shapes
from maepetsc.solve import quantities
from maepetsc.solve.modes import vertex_displacements as _vertex_u

FIGURE_MODES = 4          # panels in the figure
FIGURE_AMPLITUDE_MM = 6.0  # the drawn mode's largest displacement (0.1 L)
ANIMATION_FRAMES = 16     # phases of one period in each mode's animation
ANIMATION_DIR = "modes"   # DIR/modes/mode_K.pvd and its frames DIR/modes/mode_K/phase_JJ.vtu
RINGDOWN_DIR = "ringdown"  # DIR/ringdown.pvd and its frames DIR/ringdown/t_NNNN.vtu


def write_modes_vtu(path: str, case, raw_eq, modes) -> None:
    """``u_mm`` of the equilibrium and ``mode_1``, ``mode_2``, ... (normalised) on the mesh."""
    point = {"u_mm": quantities.displacement_m(case, raw_eq) * 1e3}
    for k, m in enumerate(modes):
        point[f"mode_{k + 1}"] = _vertex_u(case, m.shape)
    output.write_fields_vtu(path, case.mesh, point, {"region": case.mesh.region.astype(float)})


beam_boundary_edges = shapes.beam_boundary_edges


def write_mode_animations(d: str, case, raw_eq, modes, frames: int = ANIMATION_FRAMES) -> list:
    """Each mode's animation about the equilibrium: the beam at the phases 2 pi j / ``frames`` of
    one period, ``u_mm`` = equilibrium + sin(phase) ``FIGURE_AMPLITUDE_MM`` mode (and the mode's part
    ``mode_u_mm``), in ``d/modes/mode_K/phase_JJ.vtu``, collected by ``d/modes/mode_K.pvd`` (time =
    the fraction of the period). Returns the files written."""
    u_eq = quantities.displacement_m(case, raw_eq) * 1e3
    base = os.path.join(d, ANIMATION_DIR)
    written = []
    for k, m in enumerate(modes):
        phi = FIGURE_AMPLITUDE_MM * _vertex_u(case, m.shape)
        entries = []
        for j in range(frames):
            rel = f"mode_{k + 1}/phase_{j:02d}.vtu"
            du = np.sin(2 * np.pi * j / frames) * phi
            output.write_beam_vtu(os.path.join(base, rel), case.mesh, {"u_mm": u_eq + du, "mode_u_mm": du})
            entries.append((j / frames, rel))
            written.append(os.path.join(base, rel))
        output.write_pvd(os.path.join(base, f"mode_{k + 1}.pvd"), entries)
        written.append(os.path.join(base, f"mode_{k + 1}.pvd"))
    return written


def write_ringdown_frames(d: str, case, rd) -> list:
    """The ring-down's recorded states (``rd.frames``: ``(t_s, u_m)`` with u the (nv, dim) vertex
    displacements) as the beam in ``d/ringdown/t_NNNN.vtu`` (``u_mm``), collected by
    ``d/ringdown.pvd`` (time in s). Returns the files written."""
    entries, written = [], []
    for j, (t, u_m) in enumerate(rd.frames):
        rel = f"{RINGDOWN_DIR}/t_{j:04d}.vtu"
        output.write_beam_vtu(os.path.join(d, rel), case.mesh, {"u_mm": u_m * 1e3})
        entries.append((t, rel))
        written.append(os.path.join(d, rel))
    if entries:
        output.write_pvd(os.path.join(d, "ringdown.pvd"), entries)
        written.append(os.path.join(d, "ringdown.pvd"))
    return written


def plot_modes(path: str, case, raw_eq, modes, n: int = FIGURE_MODES) -> None:
    """The deformed beam (grey) and each of the first ``n`` modes drawn about it (largest
    displacement ``FIGURE_AMPLITUDE_MM``), one panel per mode, frequencies in the titles."""
    plt = plotting.pyplot()
    from matplotlib.collections import LineCollection

    edges, what = shapes.outline_edges(case.mesh)
    x_eq = shapes.xz_mm(case.mesh, quantities.displacement_m(case, raw_eq))
    shown = modes[:n]
    fig, axes = plt.subplots(len(shown), 1, figsize=(6.4, 1.9 * len(shown) + 0.4), squeeze=False)
    for ax, (k, m) in zip(axes[:, 0], enumerate(shown)):
        ax.add_collection(LineCollection(x_eq[edges], colors="0.6", linewidths=0.8))
        x_m = x_eq + FIGURE_AMPLITUDE_MM * _vertex_u(case, m.shape)[:, [0, -1]]
        ax.add_collection(LineCollection(x_m[edges], colors="C0", linewidths=1.0))
        q = f", Q = {m.Q:.3g}" if m.Q is not None else ""
        ax.set_title(f"mode {k + 1}: {m.f_Hz:.4g} Hz, {m.kind}{motion_text(m)}{q}", fontsize=9)
        ax.set_aspect("equal")
        ax.autoscale()
        ax.set_ylabel("z (mm)")
    axes[-1, 0].set_xlabel("x (mm)")
    H0 = case.H0
    fig.suptitle(f"modes about the equilibrium at H0 = {H0 / 1e3:g} kA/m (grey), "
                 f"{FIGURE_AMPLITUDE_MM:g} mm amplitude" + (f"; {what}" if case.dim == 3 else ""), fontsize=9)
    fig.tight_layout()
    plotting.save(fig, path)


def motion_text(m) -> str:
    """`` (67 % axial, 33 % transverse)``: the mode's kinetic-energy fractions above 5 %."""
    if not m.motion:
        return ""
    parts = [f"{100 * v:.0f} % {k}" for k, v in m.motion.items() if v >= 0.05]
    return f" ({', '.join(parts)})"


def plot_ringdown(path: str, rd, f_modal_Hz: float, Q_modal: float | None) -> None:
    """The tip signal of a ring-down (:class:`maepetsc.solve.ringdown.Ringdown`) with the
    envelope exp(-pi f t / Q) of the first mode's Q, frequencies and Q in the title."""
    plt = plotting.pyplot()

    fig, ax = plt.subplots(figsize=(7.0, 3.2))
    ax.plot(rd.t_s, rd.tip_duz_mm, lw=0.9, label="tip u_z - equilibrium")
    if Q_modal:
        a0 = np.abs(rd.tip_duz_mm).max()
        env = a0 * np.exp(-np.pi * f_modal_Hz * rd.t_s / Q_modal)
        ax.plot(rd.t_s, env, "k--", lw=0.7, label=f"modal envelope (Q = {Q_modal:.4g})")
        ax.plot(rd.t_s, -env, "k--", lw=0.7)
    q = f", Q = {rd.Q:.4g}" if rd.Q else ", undamped" if not rd.info.get("tau_s") else ""
    ax.set_title(f"ring-down: f = {rd.f_Hz:.5g} Hz{q}; first mode {f_modal_Hz:.5g} Hz", fontsize=9)
    ax.set_xlabel("t (s)")
    ax.set_ylabel("tip displacement (mm)")
    ax.legend(fontsize=8, loc="upper right")
    fig.tight_layout()
    plotting.save(fig, path)
