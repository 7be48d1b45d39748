"""Mode shapes for ParaView (VTU), a figure of the first modes about the equilibrium, and the
ring-down's tip signal.

Each mode is normalised to a largest beam displacement of 1 (``maepetsc.solve.modes``);
the VTU writes it as ``mode_K`` (dimensionless, vertex values, point data next to the
equilibrium's ``u_mm``): in ParaView, warp by ``u_mm`` and then by ``mode_K`` scaled.
"""
from __future__ import annotations

import numpy as np

from maepetsc.post import output, plotting
from maepetsc.solve import quantities

FIGURE_MODES = 4          # panels in the figure
FIGURE_AMPLITUDE_MM = 6.0  # the drawn mode's largest displacement (0.1 L)


def _vertex_u(case, raw):
    nv = case.spaces.n_vertices
    return raw[:2 * nv].reshape(nv, 2)


def write_modes_vtu(path: str, case, raw_eq, modes) -> None:
    """``u_mm`` of the equilibrium and ``mode_1``, ``mode_2``, ... (normalised) on the mesh."""
    point = {"u_mm": quantities.displacement_m(case, raw_eq) * 1e3}
    for k, m in enumerate(modes):
        point[f"mode_{k + 1}"] = _vertex_u(case, m.shape)
    output.write_fields_vtu(path, case.mesh, point, {"region": case.mesh.region.astype(float)})


def beam_boundary_edges(mesh) -> np.ndarray:
    """(n, 2) vertex pairs of the edges that belong to exactly one beam cell."""
    c = mesh.cells[mesh.region == 0]
    e = np.sort(c[:, [[0, 1], [1, 2], [2, 0]]].reshape(-1, 2), axis=1)
    u, cnt = np.unique(e, axis=0, return_counts=True)
    return u[cnt == 1]


def plot_modes(path: str, case, raw_eq, modes, n: int = FIGURE_MODES) -> None:
    """The deformed beam (grey) and each of the first ``n`` modes drawn about it (largest
    displacement ``FIGURE_AMPLITUDE_MM``), one panel per mode, frequencies in the titles."""
    plt = plotting.pyplot()
    from matplotlib.collections import LineCollection

    edges = beam_boundary_edges(case.mesh)
    P = case.mesh.points * 1e3
    x_eq = P + quantities.displacement_m(case, raw_eq) * 1e3
    shown = modes[:n]
    fig, axes = plt.subplots(len(shown), 1, figsize=(6.4, 1.9 * len(shown) + 0.4), squeeze=False)
    for ax, (k, m) in zip(axes[:, 0], enumerate(shown)):
        ax.add_collection(LineCollection(x_eq[edges], colors="0.6", linewidths=0.8))
        x_m = x_eq + FIGURE_AMPLITUDE_MM * _vertex_u(case, m.shape)
        ax.add_collection(LineCollection(x_m[edges], colors="C0", linewidths=1.0))
        q = f", Q = {m.Q:.3g}" if m.Q is not None else ""
        ax.set_title(f"mode {k + 1}: {m.f_Hz:.4g} Hz, {m.kind}{q}", fontsize=9)
        ax.set_aspect("equal")
        ax.autoscale()
        ax.set_ylabel("z (mm)")
    axes[-1, 0].set_xlabel("x (mm)")
    H0 = case.H0
    fig.suptitle(f"modes about the equilibrium at H0 = {H0 / 1e3:g} kA/m (grey), "
                 f"{FIGURE_AMPLITUDE_MM:g} mm amplitude", fontsize=9)
    fig.tight_layout()
    plotting.save(fig, path)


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
