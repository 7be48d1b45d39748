"""The start-up of ``python -m maepetsc``: the garbage collector paused over it.

The imports, PETSc's initialisation and Numba's runtime (the lowering and typing registries
loaded with the first cached kernel) create about 1e5 objects that live until the process
ends. With the collector on, its generation-1 and -2 collections traverse them while they are
being created (two full collections and about twenty younger ones, 0.04 s of a 1 s solve;
docs/performance.md, start-up and exit). :func:`pause` stops the collector, :func:`end` loads
Numba's runtime, freezes everything that exists (later collections skip it) and restarts the
collector, so the solve runs with it on. Only a process that called :func:`pause` is changed.
"""
from __future__ import annotations

import gc

_paused = False


def pause() -> None:
    """Stop the collector until :func:`end` (called first thing by ``maepetsc.__main__``)."""
    global _paused
    if gc.isenabled():
        gc.disable()
        _paused = True


def load_numba_runtime() -> None:
    """Import and register Numba's implementations, as the first load of a cached kernel does.
    Numba's internal API: if another Numba version lacks it, the first kernel does it instead."""
    try:
        from numba.core.registry import cpu_target

        refresh = cpu_target.target_context.refresh
    except (ImportError, AttributeError):
        return
    refresh()


def end(numba_runtime: bool = True) -> None:
    """After the imports: Numba's runtime (``numba_runtime``), freeze, restart the collector.
    Without a :func:`pause` before (maepetsc used from Python), nothing."""
    global _paused
    if not _paused:
        return
    try:
        if numba_runtime:
            load_numba_runtime()
    finally:
        gc.freeze()
        gc.enable()
        _paused = False
