"""Numba element kernels of the plane-stress magnetoelastic energy (no PETSc, no MPI).

Modules: ``constants`` (kinds, parameter indices, status flags), ``quadrature``,
``basis``, ``jets`` (exact second-order forward derivatives), ``constitutive`` (point
kernels), ``element`` (cell kernels), ``loops`` (batched assembly loops), ``families`` (the
element families and the loops' contract); the P2 and 3D counterparts ``*_p2``, ``*_tet``.

Numba's on-disk cache (``cache=True``) is keyed on each function's own source file
only: a cached caller keeps an old copy of a callee edited in another file. On import
this package therefore hashes all ``kernels/*.py`` and drops the cached machine code
in ``kernels/__pycache__`` when any of them changed (skipped if ``NUMBA_CACHE_DIR``
relocates the cache: clear that directory by hand after editing the kernels).
"""
import hashlib
import os
import pathlib


def _sync_numba_cache():
    here = pathlib.Path(__file__).resolve().parent
    if os.environ.get("NUMBA_CACHE_DIR"):
        return
    try:
        h = hashlib.sha256()
        for p in sorted(here.glob("*.py")):
            h.update(p.name.encode())
            h.update(p.read_bytes())
        digest = h.hexdigest()
        cache = here / "__pycache__"
        stamp = cache / "kernels_sources.sha256"
        if stamp.exists() and stamp.read_text() == digest:
            return
        cache.mkdir(exist_ok=True)
        for f in list(cache.glob("*.nbi")) + list(cache.glob("*.nbc")):
            f.unlink(missing_ok=True)
        stamp.write_text(digest)
    except OSError:
        pass


_sync_numba_cache()
