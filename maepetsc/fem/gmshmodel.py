"""A gmsh model for one mesh build: gmsh initialised (unless a caller already runs it) with
maepetsc's options, quiet and deterministic (one thread, fixed seed, sizes from the background
field only); and the check of the builders' lengths.
"""
from __future__ import annotations

import contextlib
import math

import numpy as np

# Options set for every build: quiet, deterministic (one thread, fixed seed), sizes
# from the background field only.
GMSH_OPTIONS = {
    "General.Terminal": 0,
    "General.Verbosity": 1,
    "General.NumThreads": 1,
    "Mesh.MaxNumThreads1D": 1,
    "Mesh.MaxNumThreads2D": 1,
    "Mesh.RandomSeed": 1,
    "Mesh.Algorithm": 6,  # Frontal-Delaunay
    "Mesh.MeshSizeExtendFromBoundary": 0,
    "Mesh.MeshSizeFromPoints": 0,
    "Mesh.MeshSizeFromCurvature": 0,
    "Mesh.ElementOrder": 1,
    "Mesh.RecombineAll": 0,
}


@contextlib.contextmanager
def gmsh_model(name: str):
    """A fresh gmsh model; initialise/finalise gmsh unless a caller already runs it.

    If gmsh is already initialised (by the caller), a separate model is added and
    removed afterwards, and the options changed here are restored.
    """
    import gmsh

    own = not gmsh.isInitialized()
    if own:
        gmsh.initialize(readConfigFiles=False, interruptible=False)
        saved = {}
    else:
        saved = {k: gmsh.option.getNumber(k) for k in GMSH_OPTIONS}
        previous = gmsh.model.getCurrent()
    try:
        for k, v in GMSH_OPTIONS.items():
            gmsh.option.setNumber(k, v)
        gmsh.model.add(name)
        yield gmsh
    finally:
        if own:
            gmsh.finalize()
        else:
            gmsh.model.setCurrent(name)
            gmsh.model.remove()
            with contextlib.suppress(Exception):
                gmsh.model.setCurrent(previous)
            for k, v in saved.items():
                gmsh.option.setNumber(k, v)


def check_positive(**kw):
    for k, v in kw.items():
        if not (isinstance(v, (int, float, np.floating, np.integer)) and math.isfinite(v) and v > 0):
            raise ValueError(f"{k} must be a positive finite number (metres), got {v!r}")
