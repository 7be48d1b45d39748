"""A bilayer actuator: MAE (sample 4, magnetised along the beam) on pure silicone, 40 x 3 mm, in a
vertical field; then the same beam with a remanence that turns along its length, given as a
Python function of the reference position.

    bash scripts/run python examples/bilayer_actuator.py [H_BEAM_MM]

Prints the tip for both (default h_beam 0.5 mm, P2 displacement: about half a minute).
"""
import math
import sys

import numpy as np

import maepetsc
from maepetsc.model import materials

h_beam = float(sys.argv[1]) if len(sys.argv) > 1 else 0.5
L_mm = 40.0
layers = [{"z_mm": [-1.5, 0.0], "G": materials.G0_Pa, "chi0": 0.0, "Mr": 0.0, "rho": materials.RHO_MATRIX}]
common = dict(sample=4, length=L_mm, thickness=3.0, h_beam=h_beam, u_degree=2, region=layers)

r = maepetsc.solve_case(H0=30e3, **common)
print(f"bilayer, remanence along x: tip ux = {r.tip_ux_mm:+.3f} mm, uz = {r.tip_uz_mm:+.3f} mm")


def turning(x_m, z_m):
    """Remanence of sample 4 in the MAE layer (z > 0), turning by half a turn along the beam (A/m)."""
    Mr = np.where(z_m > 0, materials.sample_params(4)["Mr"], 0.0)
    phi = math.pi * x_m / (L_mm * 1e-3)
    return Mr * np.cos(phi), Mr * np.sin(phi)


r = maepetsc.solve_case(H0=30e3, remanence=turning, **common)
print(f"bilayer, remanence turning along the beam: tip ux = {r.tip_ux_mm:+.3f} mm, uz = {r.tip_uz_mm:+.3f} mm")
