"""Shared integer codes of the kernels: cell kinds, parameter indices, status flags.

``params`` (float64 array, length ``N_PARAMS``), all dimensionless (model.md,
"Dimensionless form": length unit 2a, stress unit G of the beam):

=========  =====  ==========================================================
index      name   meaning
=========  =====  ==========================================================
P_KAPPA    0      K/G (150)
P_CHI0     1      χ0, susceptibility of the beam
P_MR       2      Mr·sqrt(μ0/G), remanence of the beam (m0 = (Mr, 0))
P_GAMMA    3      ρ g ℓ / G, gravity number (energy term gamma·u_z, beam only)
P_A        4      fictitious air stiffness factor (kind AIR_PAPER: A·W(F))
=========  =====  ==========================================================
"""
# cell kinds
BEAM = 0        # W(F) - 1/2 (1+chi0) J2 |H|^2 - (R m0).H + gamma u_z
AIR_EXT = 1     # - 1/2 J2 |H|^2   (mesh motion handled by the motion element)
AIR_PAPER = 2   # A W(F) - 1/2 J2 |H|^2
IMAGE = 3       # - 1/2 |grad psi|^2 on the Kelvin image disc (no u, no H0; kernels.image)

# parameter indices
P_KAPPA = 0
P_CHI0 = 1
P_MR = 2
P_GAMMA = 3
P_A = 4
N_PARAMS = 5
PARAM_NAMES = ("kappa", "chi0", "Mr", "gamma", "A")

# status flags (0 = fine; larger = worse; a cell keeps the largest it meets)
OK = 0
LAMBDA_NOT_CONVERGED = 1   # plane-stress lambda solve did not converge
NONPOSITIVE_J2 = 2         # det F <= 0
NOT_FINITE = 3             # NaN/inf in the input or the result
BAD_GEOMETRY = 4           # reference triangle not counter-clockwise / degenerate
STATUS_NAMES = ("ok", "lambda_not_converged", "nonpositive_J2", "not_finite", "bad_geometry")
