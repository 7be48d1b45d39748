"""matplotlib for every figure of maepetsc: Agg, and each figure saved as PNG (200 dpi) and PDF.

With a venv on the system site packages (scripts/setup.sh), Debian's python3-matplotlib, if
installed, ships ``mpl_toolkits`` as a regular package (``__init__.py`` and an ``.pth`` file
that registers it at start-up). It then shadows the pip matplotlib's namespace package of
the same name, matplotlib fails to import the other version's ``mplot3d`` and warns
"Unable to import Axes3D". :func:`pyplot` points ``mpl_toolkits`` at the directory next to
the matplotlib actually imported before pyplot loads, so the two never mix.
"""
from __future__ import annotations

import os
import sys

from maepetsc.post.output import atomic_path

DPI = 200
FORMATS = ("png", "pdf")
PAD_INCHES = 0.06


def _own_mpl_toolkits(matplotlib) -> None:
    own = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(matplotlib.__file__))), "mpl_toolkits")
    if not os.path.isdir(own) or "mpl_toolkits.mplot3d" in sys.modules:
        return
    mod = sys.modules.get("mpl_toolkits")
    if mod is None:
        import mpl_toolkits as mod
    path = list(getattr(mod, "__path__", []))
    if path[:1] != [own]:
        mod.__path__ = [own] + [p for p in path if p != own]


def pyplot():
    """``matplotlib.pyplot`` with the Agg backend (no display needed)."""
    import matplotlib

    matplotlib.use("Agg")
    _own_mpl_toolkits(matplotlib)
    import matplotlib.pyplot as plt

    return plt


def save(fig, path: str) -> str:
    """Write ``fig`` as ``path`` (PNG, 200 dpi) and the same name with ``.pdf`` (vector), each
    atomically and cropped to its content; close it; return ``path``."""
    stem = os.path.splitext(path)[0]
    # the tight box once for both formats (savefig's "tight" draws the figure an extra time each)
    bbox = fig.get_tightbbox(fig.canvas.get_renderer()).padded(PAD_INCHES)
    for fmt in FORMATS:
        with atomic_path(f"{stem}.{fmt}") as tmp:
            fig.savefig(tmp, format=fmt, dpi=DPI, bbox_inches=bbox)
    pyplot().close(fig)
    return path
