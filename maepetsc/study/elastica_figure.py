"""``figures/elastica.png`` of a study with ``elastica = true``: the normalised tip deflection
u_z/L and -u_x/L against the dimensionless load mu0 Mr H0 A L^2 / EI, one panel per field angle,
the FE cases as points over the elastica's curves (the style of Zhao et al. 2019, Wang et al. 2020).
"""
from __future__ import annotations

import numpy as np

from maepetsc.post import plotting
from maepetsc.study.reference import curve

# marker per field model, fill per dimension (open: 2D, filled: 3D)
MARKERS = {"applied": "o", "full": "s"}


def _label(r):
    return f"{r['family']} ({r.get('field_model')}, {r.get('dim', 2)}D)"


def normalised_tips(rows, path):
    """The figure of this module from the rows of :func:`maepetsc.study.reference.with_elastica`;
    rows that did not converge or have no reference are left out."""
    plt = plotting.pyplot()
    rr = [r for r in rows if r.get("elastica_z_over_L") is not None]
    angles = sorted({r["H0_angle_deg"] for r in rr})
    fig, axes = plt.subplots(1, len(angles), figsize=(5.2 * len(angles), 4.2), squeeze=False)
    series = list(dict.fromkeys((r["family"], r.get("field_model"), r.get("dim", 2)) for r in rr))
    for ax, ang in zip(axes.flat, angles):
        here = [r for r in rr if r["H0_angle_deg"] == ang]
        lam, x, z = curve(ang, 1.05 * max(r["load"] for r in here))
        ax.plot(lam, z, "k-", lw=1.2, label="elastica u_z/L")
        ax.plot(lam, 1.0 - x, "k--", lw=1.2, label="elastica -u_x/L")
        for i, key in enumerate(series):
            pts = sorted((r for r in here if (r["family"], r.get("field_model"), r.get("dim", 2)) == key
                          and r["converged"]), key=lambda r: r["load"])
            if not pts:
                continue
            m = MARKERS.get(key[1], "^")
            face = f"C{i % 10}" if key[2] == 3 else "none"
            lo = np.array([r["load"] for r in pts])
            ax.plot(lo, [r["tip_z_over_L"] for r in pts], m, ms=6, mfc=face, mec=f"C{i % 10}", label=_label(pts[0]))
            ax.plot(lo, [1.0 - r["tip_x_over_L"] for r in pts], m, ms=6, mfc=face, mec=f"C{i % 10}")
        ax.set_xlabel(r"$\mu_0 M_r H_0 A L^2 / EI$")
        ax.set_ylabel(r"normalised tip deflection $u_z/L$ (solid), $-u_x/L$ (dashed)")
        ax.set_title(f"field at {ang:g} deg from the axis (FE points: open 2D, filled 3D)")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=6, loc="best")
    fig.tight_layout()
    return plotting.save(fig, path)
