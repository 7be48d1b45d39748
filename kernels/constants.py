"""Shared integer codes of the kernels: cell kinds, parameter indices, status flags.

``params`` (float64 array: one cell's material and remanence; the batched loops take a table
of such rows and the row of every cell), all dimensionless (model.md, "Dimensionless form":
length unit 2a, stress unit G of the reference material). A row has the ``N_PARAMS`` = 7
base columns, optionally followed by the 4 law columns (``N_PARAMS_FULL`` = 11 in all): a row
without them is Peng–Landel (code 0), so the rows written before the law library existed
(and the 7-column tables of ``maepetsc.model.units``) keep their meaning
(docs/material-laws.md):

=========  =====  ==========================================================
index      name   meaning
=========  =====  ==========================================================
P_KAPPA    0      K/G (150)
P_CHI0     1      χ0, susceptibility of the beam
P_MR       2      x component of the reference remanence m0, Mr_x·sqrt(μ0/G)
P_GAMMA    3      ρ g ℓ / G, gravity number (energy term gamma·u_z, beam only)
P_A        4      fictitious air stiffness factor (kind AIR_PAPER: A·W(F))
P_MRZ      5      z component of m0, Mr_z·sqrt(μ0/G) (0: remanence along x)
P_GR       6      G of the cell's material / G of the reference (beam: G_r·W(F); 1)
P_LAW      7      elastic law code, the index in ``LAW_NAMES`` (float-stored integer)
P_L1       8      1st shape parameter of the law (MR: C01/G; Yeoh: C20/G; Gent: Jm)
P_L2       9      2nd (Yeoh: C30/G), else 0
P_L3       10     3rd (none of the laws yet), 0
=========  =====  ==========================================================

Shape parameters are relative to the cell's own G (so a region's G_ratio scales the whole law)
and dimensionless; ``LAW_PARAMS`` names them per law.
"""
# cell kinds
BEAM = 0        # G_r W(F) - 1/2 (1+chi0) J2 |H|^2 - (R m0).H + gamma u_z
AIR_EXT = 1     # - 1/2 J2 |H|^2   (mesh motion handled by the motion element)
AIR_PAPER = 2   # A W(F) - 1/2 J2 |H|^2
IMAGE = 3       # - 1/2 |grad psi|^2 on the Kelvin image disc (no u, no H0; kernels.image)

# parameter indices
P_KAPPA = 0
P_CHI0 = 1
P_MR = 2
P_GAMMA = 3
P_A = 4
P_MRZ = 5
P_GR = 6
N_PARAMS = 7          # the base columns: every row has them
PARAM_NAMES = ("kappa", "chi0", "Mr", "gamma", "A", "Mr_z", "G_ratio")
P_LAW = 7             # the optional law columns
P_L1 = 8
P_L2 = 9
P_L3 = 10
N_PARAMS_FULL = 11
PARAM_NAMES_FULL = PARAM_NAMES + ("law", "law_1", "law_2", "law_3")

# elastic laws: the code is the index in LAW_NAMES (the config layer derives its allowed values
# from this tuple); LAW_PARAMS names each law's shape parameters, in the order P_L1, P_L2, ...
LAW_NAMES = ("peng-landel", "mooney-rivlin", "yeoh", "gent")
LAW_PENG_LANDEL = 0
LAW_MOONEY_RIVLIN = 1
LAW_YEOH = 2
LAW_GENT = 3
LAW_PARAMS = ((), ("C01",), ("C20", "C30"), ("Jm",))

# names of the kernels' law choices; a law's code is its index
MOTION_MODELS = ("linear", "neo-hookean")          # mesh motion of the extension air (kernels.motion)
MS_LAW_NAMES = ("linear", "froehlich", "langevin")  # soft-magnetic law M(|H|) (kernels.saturation)

# status flags (0 = fine; larger = worse; a cell keeps the largest it meets)
OK = 0
LAMBDA_NOT_CONVERGED = 1   # plane-stress lambda solve did not converge
NONPOSITIVE_J2 = 2         # det F <= 0
NOT_FINITE = 3             # NaN/inf in the input or the result
BAD_GEOMETRY = 4           # reference triangle not counter-clockwise / degenerate
LAW_INADMISSIBLE = 5       # outside the law's domain (Gent: I1bar - 3 >= Jm) or unknown law code
STATUS_NAMES = ("ok", "lambda_not_converged", "nonpositive_J2", "not_finite", "bad_geometry",
                "law_inadmissible")


def law_code(law):
    """The code of a law given by name (``LAW_NAMES``) or code; ValueError if unknown."""
    if isinstance(law, str):
        if law not in LAW_NAMES:
            raise ValueError(f"law = {law!r}: allowed are {', '.join(LAW_NAMES)}")
        return LAW_NAMES.index(law)
    code = int(law)
    if code != law or not 0 <= code < len(LAW_NAMES):
        raise ValueError(f"law code {law!r}: allowed are 0..{len(LAW_NAMES) - 1} ({', '.join(LAW_NAMES)})")
    return code


def check_law(law, law_params=(), kappa=None):
    """(code, (l1, l2, l3)) of a law and its dimensionless shape parameters, or ValueError.

    Admissible (docs/material-laws.md, "Parameters"): Mooney–Rivlin 0 <= C01/G <= 1/2 (C10 >= 0);
    Yeoh C30 >= 0 and, for C20 < 0, C20² < 3/2 C30 (W' > 0 at every strain) and, with ``kappa``,
    |C20| (3 + |C20|/(3 C30))² <= 9 kappa / 512 (a unique plane-stress stretch); Gent Jm > 0.
    """
    import math

    code = law_code(law)
    names = LAW_PARAMS[code]
    vals = [float(v) for v in law_params]
    if len(vals) > len(names):
        raise ValueError(f"law {LAW_NAMES[code]!r} takes {len(names)} shape parameter(s) {names}, "
                         f"got {len(vals)}")
    if not all(math.isfinite(v) for v in vals):
        raise ValueError(f"law {LAW_NAMES[code]!r}: shape parameters {vals} must be finite")
    vals += [0.0] * (3 - len(vals))
    if code == LAW_MOONEY_RIVLIN and not 0.0 <= vals[0] <= 0.5:
        raise ValueError(f"mooney-rivlin: C01/G = {vals[0]!r} must be in [0, 0.5] (C10 = G/2 - C01 >= 0)")
    if code == LAW_YEOH:
        c20, c30 = vals[0], vals[1]
        if c30 < 0.0 or (c20 < 0.0 and not c20 * c20 < 1.5 * c30):
            raise ValueError(f"yeoh: C20/G = {c20!r}, C30/G = {c30!r}: need C30 >= 0 and, if C20 < 0, "
                             "C20^2 < 1.5 C30 (else the shear stiffness turns negative at large strain)")
        if c20 < 0.0 and kappa is not None and abs(c20) * (3.0 + abs(c20) / (3.0 * c30)) ** 2 > 9.0 * kappa / 512.0:
            raise ValueError(f"yeoh: C20/G = {c20!r}, C30/G = {c30!r} with kappa = {kappa!r}: the plane-stress "
                             "stretch is not provably unique (need |C20| (3 + |C20|/(3 C30))^2 <= 9 kappa/512)")
    if code == LAW_GENT and not vals[0] > 0.0:
        raise ValueError(f"gent: Jm = {vals[0]!r} must be > 0")
    return code, tuple(vals)


def param_row(kappa, chi0, Mr, gamma, A, Mr_z=0.0, G_ratio=1.0, law=LAW_PENG_LANDEL, law_params=()):
    """One row of ``params`` (Python): the first five entries in the order above, then Mr_z and
    G_ratio (defaults: remanence along x, the reference material's G), then the elastic law
    (name or code) and its dimensionless shape parameters (``LAW_PARAMS``; checked by
    ``check_law``). Peng–Landel without shape parameters gives the ``N_PARAMS`` base columns
    (the law columns are optional and absent means code 0), any other law ``N_PARAMS_FULL``."""
    import numpy as np

    base = np.array([kappa, chi0, Mr, gamma, A, Mr_z, G_ratio], dtype=np.float64)
    code, vals = check_law(law, law_params, kappa)
    if code == LAW_PENG_LANDEL and not any(vals):
        return base
    return np.concatenate([base, [float(code)], vals])


def with_law(params, law, law_params=()):
    """Rows (one (N,) or a table (n, N), N = ``N_PARAMS`` or ``N_PARAMS_FULL``) as full rows
    (…, ``N_PARAMS_FULL``) with the given law and shape parameters on every row (for tables
    that mix laws: call it per row)."""
    import numpy as np

    p = np.asarray(params, dtype=np.float64)
    if p.ndim not in (1, 2) or p.shape[-1] not in (N_PARAMS, N_PARAMS_FULL):
        raise ValueError(f"params: rows of {N_PARAMS} or {N_PARAMS_FULL} values expected, got shape {p.shape}")
    kappa = float(np.min(p[..., P_KAPPA]))
    code, vals = check_law(law, law_params, kappa)
    out = np.zeros(p.shape[:-1] + (N_PARAMS_FULL,))
    out[..., :N_PARAMS] = p[..., :N_PARAMS]
    out[..., P_LAW] = code
    out[..., P_L1:P_L3 + 1] = vals
    return out


def checked_row(params):
    """``params`` as one contiguous float64 row of ``N_PARAMS`` or ``N_PARAMS_FULL`` values, or
    ValueError (the compiled kernels do not check the length: a short row would be read past
    its end)."""
    import numpy as np

    p = np.ascontiguousarray(params, dtype=np.float64)
    if p.shape not in ((N_PARAMS,), (N_PARAMS_FULL,)):
        raise ValueError(f"params: expected one row of {N_PARAMS} values {PARAM_NAMES} "
                         f"or {N_PARAMS_FULL} (with the law columns), got shape {p.shape}")
    return p
