"""SI <-> dimensionless units of model.md (paper section 3.2), in one place.

Length unit ell = 2a, stress unit G (of the beam): u_bar = u/ell, H_bar = H sqrt(mu0/G),
M_bar likewise, psi_bar = psi sqrt(mu0)/(ell sqrt(G)), gravity number rho g ell / G,
energy per unit width E_bar = E / (G ell^2), B_bar = B / sqrt(mu0 G).
Dynamics (modal analysis, ring-down): density unit rho of the beam, time unit
t0 = ell sqrt(rho/G); omega = omega_bar / t0, a viscosity eta has the relaxation time
tau = eta/G, tau_bar = tau / t0.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from maepetsc.model.materials import GRAVITY, MU0

# order of the dimensionless parameter rows passed to the kernels (kernels.constants)
KAPPA, CHI0, MR, GAMMA, A_AIR, MR_Z, G_RATIO = range(7)


@dataclass(frozen=True)
class Scales:
    G_Pa: float          # stress unit
    ell_m: float         # length unit (2a)

    @property
    def H_A_per_m(self) -> float:
        """Field unit: H = H_bar * sqrt(G/mu0)."""
        return math.sqrt(self.G_Pa / MU0)

    @property
    def energy_J_per_m(self) -> float:
        return self.G_Pa * self.ell_m ** 2

    @property
    def B_T(self) -> float:
        return math.sqrt(MU0 * self.G_Pa)

    def length(self, x_m):
        return np.asarray(x_m) / self.ell_m

    def field(self, H_A_per_m):
        return np.asarray(H_A_per_m) / self.H_A_per_m


def time_unit_s(sc: Scales, rho_kg_per_m3: float) -> float:
    """t0 = ell sqrt(rho/G): the dimensionless K phi = omega_bar^2 M phi (M of unit density)."""
    return sc.ell_m * math.sqrt(float(rho_kg_per_m3) / sc.G_Pa)


def frequency_Hz(sc: Scales, rho_kg_per_m3: float, omega_bar):
    """f = omega_bar / (2 pi t0), Hz (array-like)."""
    return np.asarray(omega_bar) / (2.0 * math.pi * time_unit_s(sc, rho_kg_per_m3))


def relaxation_time(sc: Scales, rho_kg_per_m3: float, eta_Pa_s: float) -> float:
    """Kelvin-Voigt relaxation time tau = eta/G, dimensionless (in units of t0)."""
    return float(eta_Pa_s) / sc.G_Pa / time_unit_s(sc, rho_kg_per_m3)


def scales_for(G_Pa: float, a_m: float) -> Scales:
    return Scales(G_Pa=float(G_Pa), ell_m=2.0 * float(a_m))


def material_vector(sc: Scales, kappa: float, chi0: float, Mr_A_per_m: float, rho_kg_per_m3: float,
                    A: float, gravity: float = GRAVITY, Mr_z_A_per_m: float = 0.0,
                    G_Pa: float | None = None) -> np.ndarray:
    """Dimensionless [kappa, chi0, Mr_x_bar, gamma, A, Mr_z_bar, G/G_unit] for the kernels:
    ``Mr_A_per_m`` is the x component of the reference remanence, ``G_Pa`` the material's shear
    modulus (default: the stress unit's)."""
    return param_table(sc, kappa, chi0, Mr_A_per_m, Mr_z_A_per_m, rho_kg_per_m3,
                       sc.G_Pa if G_Pa is None else G_Pa, A, gravity)[0]


def param_table(sc: Scales, kappa, chi0, Mr_x_A_per_m, Mr_z_A_per_m, rho_kg_per_m3, G_Pa, A: float,
                gravity: float = GRAVITY) -> np.ndarray:
    """(n_rows, 7) dimensionless parameter rows from per-row SI arrays (or scalars)."""
    n = np.broadcast(np.asarray(kappa), np.asarray(Mr_x_A_per_m), np.asarray(G_Pa)).size
    v = np.zeros((n, 7))
    v[:, KAPPA] = kappa
    v[:, CHI0] = chi0
    v[:, MR] = np.asarray(Mr_x_A_per_m) / sc.H_A_per_m
    v[:, GAMMA] = np.asarray(rho_kg_per_m3) * gravity * sc.ell_m / sc.G_Pa
    v[:, A_AIR] = A
    v[:, MR_Z] = np.asarray(Mr_z_A_per_m) / sc.H_A_per_m
    v[:, G_RATIO] = np.asarray(G_Pa) / sc.G_Pa
    return v
