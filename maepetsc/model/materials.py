"""Material laws of the paper (section 5) and the four samples of model.md (SI units)."""
from __future__ import annotations

import math

G0_Pa = 310e3          # unfilled matrix shear modulus, eq. 2
Q_FIT = 5.2            # eq. 2 fitting coefficient (nu = 0.5)
KAPPA = 150.0          # K / G (paper: K-bar = 150)
MU_E = 70.0            # eq. 24, Lichtenecker
CHI_MH = 0.03
RHO_MATRIX = 1000.0    # kg/m^3
RHO_P_SAMPLE1 = 7430.0
RHO_P_SAMPLE4 = 7560.0
MU0 = 4e-7 * math.pi   # H/m
GRAVITY = 9.81         # m/s^2
MS_IRON_A_PER_M = 1.71e6   # saturation magnetisation of iron (carbonyl iron, the soft filler)

# (phi_MH, phi_MS) of the samples of paper table 1
SAMPLES = {1: (0.1, 0.0), 2: (0.1, 0.1), 3: (0.1, 0.2), 4: (0.1, 0.3)}
# the paper's own fit for sample 4 (figures 2 and 3)
FITTED = {4: {"G": 1.7e6, "chi0": 3.27, "Mr": 35e3}}


def shear_modulus_Pa(phi: float) -> float:
    """Eq. 2 with nu = 0.5: G = G0 (1 + 2.8333 phi + 13.0 phi^2)."""
    nu = 0.5
    c1 = (16 - 15 * nu) / (2 * (4 - 5 * nu))
    c2 = Q_FIT * 15 * (1 - nu) / (2 * (4 - 5 * nu))
    return G0_Pa * (1 + c1 * phi + c2 * phi ** 2)


def remanence_A_per_m(phi_MS: float) -> float:
    """Linear law of model.md: Mr = 21 kA/m + 49 kA/m * phi_MS."""
    return 21e3 + 49e3 * phi_MS


def susceptibility(phi_MH: float, phi_MS: float) -> float:
    """Eq. 24 (Lichtenecker): chi0 = chi_MH + (mu_e^(phi_MS/(1-phi_MH)) - 1)."""
    return CHI_MH + (MU_E ** (phi_MS / (1 - phi_MH)) - 1)


def particle_density(phi_MS: float) -> float:
    """Filler density, linear in phi_MS between the paper's samples 1 and 4 (kg/m^3)."""
    return RHO_P_SAMPLE1 + (RHO_P_SAMPLE4 - RHO_P_SAMPLE1) * phi_MS / 0.3


def density_kg_per_m3(phi_MH: float, phi_MS: float) -> float:
    phi = phi_MH + phi_MS
    return (1 - phi) * RHO_MATRIX + phi * particle_density(phi_MS)


def sample_params(sample: int, params: str = "formula") -> dict:
    """Material of a sample, SI: ``G`` (Pa), ``kappa`` (K/G), ``chi0``, ``Mr`` (A/m), ``rho`` (kg/m^3).

    ``params`` is ``"formula"`` (the interpolation laws) or ``"fitted"`` (the paper's fit,
    sample 4 only; the density stays the formula one).
    """
    if sample not in SAMPLES:
        raise ValueError(f"sample = {sample!r}: allowed are 1, 2, 3, 4")
    phi_MH, phi_MS = SAMPLES[sample]
    out = {
        "sample": sample, "params": params, "phi_MH": phi_MH, "phi_MS": phi_MS,
        "G": shear_modulus_Pa(phi_MH + phi_MS), "kappa": KAPPA,
        "chi0": susceptibility(phi_MH, phi_MS), "Mr": remanence_A_per_m(phi_MS),
        "rho": density_kg_per_m3(phi_MH, phi_MS),
        "Ms": MS_IRON_A_PER_M * phi_MS,
    }
    if params == "fitted":
        if sample not in FITTED:
            raise ValueError(f"params = 'fitted' exists for sample 4 only, not for sample {sample}")
        out.update(FITTED[sample])
    elif params != "formula":
        raise ValueError(f"params = {params!r}: allowed are 'formula', 'fitted'")
    return out
