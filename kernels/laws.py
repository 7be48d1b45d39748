"""The library of isotropic elastic laws: isochoric energies Ψ(Ī1, Ī2) by law code.

Dimensionless (stress unit: the cell's own G; the cell's energy is G_ratio times this).
Every law is ``W = Ψ(Ī1, Ī2) + κ/2 (J - 1)²`` with Ī1 = J^(-2/3) I1, Ī2 = J^(-4/3) I2 and
Ψ1 + Ψ2 = 1/2 at Ī1 = Ī2 = 3, so the small-strain shear modulus is 1 (i.e. G) for all::

    0 peng-landel    Ψ = ½ (Ī1 - 3)
    1 mooney-rivlin  Ψ = C10 (Ī1 - 3) + C01 (Ī2 - 3),  C10 = ½ - C01      (l1 = C01/G)
    2 yeoh           Ψ = ½ x + C20 x² + C30 x³,  x = Ī1 - 3     (l1 = C20/G, l2 = C30/G)
    3 gent           Ψ = -Jm/2 ln(1 - x / Jm)                        (l1 = Jm, dimensionless)

The kinematics (Ī1, Ī2 and their derivatives in F, the plane-stress condensation) are in
``kernels.constitutive`` and ``kernels.constitutive3d``; this module only knows Ψ. Dispatch is an
if/elif on the integer code inside Numba (no Python objects), so a call site compiles once for
all laws. Codes and names: ``kernels.constants.LAW_NAMES``; docs/material-laws.md.

>>> ok, psi, p1, p2, p11, p12, p22 = iso_energy(3, 8.0, 0.0, 0.0, 3.0, 3.0)
>>> ok, psi, p1 + p2
(0, 0.0, 0.5)
"""
import math

from numba import njit

from .constants import (LAW_GENT, LAW_INADMISSIBLE, LAW_MOONEY_RIVLIN, LAW_NAMES, LAW_PENG_LANDEL,
                        LAW_YEOH, OK, P_KAPPA, P_L1, P_L2, P_L3, P_LAW)

N_LAWS = len(LAW_NAMES)


@njit(cache=True, inline="always")
def law_of(params):
    """(law, kappa, l1, l2, l3) of a parameter row. A row of the 7 base columns (no law
    columns) is Peng–Landel; a code that is not a law's gives -1 (the kernels then return
    LAW_INADMISSIBLE)."""
    if params.shape[0] <= P_L3:
        return LAW_PENG_LANDEL, params[P_KAPPA], 0.0, 0.0, 0.0
    v = params[P_LAW]
    law = -1
    # compare as floats first: int() of NaN or of a huge value is undefined in Numba
    if v >= 0.0 and v < N_LAWS and v == math.floor(v):
        law = int(v)
    return law, params[P_KAPPA], params[P_L1], params[P_L2], params[P_L3]


@njit(cache=True)
def uses_I2(law):
    """True if the law's Ψ depends on Ī2 (the kinematics then compute Ī2 and its derivatives)."""
    return law == LAW_MOONEY_RIVLIN


@njit(cache=True)
def iso_energy(law, l1, l2, l3, I1b, I2b):
    """Ψ and its derivatives in (Ī1, Ī2) up to second order.

    Args:
        law: code (``LAW_NAMES``). l1, l2, l3: the shape parameters (module docstring).
        I1b, I2b: Ī1, Ī2 (I2b is not read unless ``uses_I2(law)``).

    Returns:
        (status, Ψ, Ψ1, Ψ2, Ψ11, Ψ12, Ψ22); status LAW_INADMISSIBLE (the rest NaN) outside the
        law's domain (Gent: Ī1 - 3 >= Jm) or for an unknown code, else OK.
    """
    nan = math.nan
    if law == LAW_PENG_LANDEL:
        return OK, 0.5 * (I1b - 3.0), 0.5, 0.0, 0.0, 0.0, 0.0
    if law == LAW_MOONEY_RIVLIN:
        c10 = 0.5 - l1
        return OK, c10 * (I1b - 3.0) + l1 * (I2b - 3.0), c10, l1, 0.0, 0.0, 0.0
    if law == LAW_YEOH:
        x = I1b - 3.0
        psi = x * (0.5 + x * (l1 + x * l2))
        p1 = 0.5 + x * (2.0 * l1 + 3.0 * l2 * x)
        p11 = 2.0 * l1 + 6.0 * l2 * x
        return OK, psi, p1, 0.0, p11, 0.0, 0.0
    if law == LAW_GENT:
        x = I1b - 3.0
        # the log barrier: at and beyond Ī1 - 3 = Jm the energy is +inf (not a real number)
        if not (x < l1):
            return LAW_INADMISSIBLE, nan, nan, nan, nan, nan, nan
        r = 1.0 - x / l1
        return OK, -0.5 * l1 * math.log(r), 0.5 / r, 0.0, 0.5 / (l1 * r * r), 0.0, 0.0
    return LAW_INADMISSIBLE, nan, nan, nan, nan, nan, nan


@njit(cache=True)
def needs_lambda_floor(law, l1, l2):
    """True if the plane-stress stretch is unique only on J > 1/4 (Mooney–Rivlin with C01 > 0,
    Yeoh with C20 < 0: Ψ is not convex in λ there; docs/material-laws.md, "The λ solve")."""
    return (law == LAW_MOONEY_RIVLIN and l1 > 0.0) or (law == LAW_YEOH and l1 < 0.0)
