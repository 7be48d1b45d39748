"""PETSc set-up, the Newton solver (SNES + MUMPS), continuation, faults, the cantilever problem.

The package is also the API's entry point: ``maepetsc.solve(**keys)`` calls
:func:`maepetsc.api.solve` (the package and the function share the name ``maepetsc.solve``).
"""
import sys as _sys
import types as _types


class _CallablePackage(_types.ModuleType):
    def __call__(self, *args, **keys):
        from maepetsc.api import solve

        return solve(*args, **keys)


_sys.modules[__name__].__class__ = _CallablePackage
