"""The enumerated settings of a run, each listed once: the config's checks, the command line's
choices and every comparison in the code use these constants.

Each is an :class:`Option` (a :class:`enum.StrEnum`): a member equals its value
(``Air.PAPER == "paper"``), prints, reprs and serialises (JSON, CSV, hashes) as it, and a config
value is one of them after validation.
"""
from __future__ import annotations

from enum import StrEnum

from kernels.constants import LAW_NAMES, MS_LAW_NAMES, MOTION_MODELS


class Option(StrEnum):
    """An enumerated setting whose members read as their values, also in ``repr`` (messages)."""

    def __repr__(self) -> str:
        return repr(self.value)


class Air(Option):
    """The air model (model.md, "The air: two models")."""
    EXTENSION = "extension"     # mesh motion without stiffness (default)
    PAPER = "paper"             # the paper's fictitious elastic air A W(F)


class FarField(Option):
    """How the unbounded exterior is closed (docs/far-field.md)."""
    BOX = "box"                 # psi = 0 on the air box
    KELVIN = "kelvin"           # exact: an air disc glued to its Kelvin image


class Params(Option):
    """Which material values of a sample (model.md, material laws)."""
    FORMULA = "formula"         # the interpolation laws
    FITTED = "fitted"           # the paper's own fit (sample 4)


class LinearSolver(Option):
    """The linear solver of the Newton steps (docs/3d-solver.md)."""
    LU = "lu"                   # MUMPS
    FIELDSPLIT = "fieldsplit"   # FGMRES over beam u (LU), air u (GAMG), psi (BoomerAMG)
    AUTO = "auto"               # by the number of dofs


class Symmetry(Option):
    """3D: a half model or the whole beam."""
    Y0 = "y0"                   # half model, symmetry plane y = 0
    NONE = "none"


class MeshUnit(Option):
    """Length unit of a mesh file."""
    M = "m"
    MM = "mm"


class FieldModel(Option):
    """The magnetic field in the body: ``full`` solves the magnetostatics of model.md (the
    beam's own field, the air); ``applied`` is the ideal-magnet model of the hard-magnetic
    literature: psi = 0, H = H0 everywhere (docs/field-model.md)."""
    FULL = "full"
    APPLIED = "applied"


# the kernels' own lists (a law's code is its index there)
MotionModel = Option("MotionModel", {n.upper().replace("-", "_"): n for n in MOTION_MODELS})
MotionModel.__doc__ = "Mesh motion of the extension air (kernels.motion)."
MsLaw = Option("MsLaw", {n.upper(): n for n in MS_LAW_NAMES})
MsLaw.__doc__ = "Soft-magnetic law of the beam (kernels.saturation; 'linear' is the paper's chi0)."
ElasticLaw = Option("ElasticLaw", {n.upper().replace("-", "_"): n for n in LAW_NAMES})
ElasticLaw.__doc__ = "Elastic law of the beam (kernels.laws; 'peng-landel' is model.md's)."


def allowed(enum) -> str:
    """``'a', 'b'``: the values of an enumerated setting, for messages."""
    return ", ".join(repr(m.value) for m in enum)
