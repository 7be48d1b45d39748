"""Shared integer codes of the kernels: cell kinds, parameter indices, status flags.

``params`` (float64 array, length ``N_PARAMS``: one cell's material and remanence; the
batched loops take a table of such rows and the row of every cell), all dimensionless
(model.md, "Dimensionless form": length unit 2a, stress unit G of the reference material):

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
=========  =====  ==========================================================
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
N_PARAMS = 7
PARAM_NAMES = ("kappa", "chi0", "Mr", "gamma", "A", "Mr_z", "G_ratio")

# names of the kernels' law choices; a law's code is its index
MOTION_MODELS = ("linear", "neo-hookean")          # mesh motion of the extension air (kernels.motion)
LAW_NAMES = ("linear", "froehlich", "langevin")    # soft-magnetic law M(|H|) (kernels.saturation)

# status flags (0 = fine; larger = worse; a cell keeps the largest it meets)
OK = 0
LAMBDA_NOT_CONVERGED = 1   # plane-stress lambda solve did not converge
NONPOSITIVE_J2 = 2         # det F <= 0
NOT_FINITE = 3             # NaN/inf in the input or the result
BAD_GEOMETRY = 4           # reference triangle not counter-clockwise / degenerate
STATUS_NAMES = ("ok", "lambda_not_converged", "nonpositive_J2", "not_finite", "bad_geometry")


def param_row(kappa, chi0, Mr, gamma, A, Mr_z=0.0, G_ratio=1.0):
    """One row of ``params`` (Python): the first five entries in the order above, then Mr_z and
    G_ratio (defaults: remanence along x, the reference material's G)."""
    import numpy as np

    return np.array([kappa, chi0, Mr, gamma, A, Mr_z, G_ratio], dtype=np.float64)


def checked_row(params):
    """``params`` as one contiguous float64 row, or ValueError (the compiled kernels do not check
    the length: a short row would be read past its end)."""
    import numpy as np

    p = np.ascontiguousarray(params, dtype=np.float64)
    if p.shape != (N_PARAMS,):
        raise ValueError(f"params: expected one row of {N_PARAMS} values {PARAM_NAMES}, got shape {p.shape}")
    return p
