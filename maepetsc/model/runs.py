"""Where the shipped run configurations live (``runs/`` beside the package)."""
from __future__ import annotations

from pathlib import Path

RUNS_DIR = Path(__file__).resolve().parents[2] / "runs"


def run_file(name: str) -> Path:
    """The shipped configuration ``runs/NAME`` (e.g. ``paper.toml``)."""
    return RUNS_DIR / name
