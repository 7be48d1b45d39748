"""The direct load path in H0 of one case, step by step: tip, smallest det F in the beam and in the
air and where (reference position) the air's smallest is; the last converged state if it stops.

    python scripts/high_field_path.py [--H0 200000] [--ms-law linear] [--h-beam 1.0]
                                      [--motion-model linear] [--motion-exponent 1]

Sample 4 with the paper's fit, gravity, then H0 from 0 (P1 displacement, box x4, path on this mesh:
``path_h_beam = 0``). docs/saturation.md, high fields, quotes its output.
"""
from __future__ import annotations

import argparse
import time

import numpy as np

from maepetsc.model import config as cfgmod
from maepetsc.solve import quantities
from maepetsc.solve import petsc
from maepetsc.solve.continuation import ContinuationError
from maepetsc.solve.problem import Cantilever


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--H0", type=float, default=200e3)
    p.add_argument("--ms-law", default="linear")
    p.add_argument("--h-beam", type=float, default=1.0)
    p.add_argument("--motion-model", default="linear")
    p.add_argument("--motion-exponent", type=float, default=1.0)
    a = p.parse_args()
    PETSc = petsc.init()
    c = cfgmod.validate({"sample": 4, "params": "fitted", "ms_law": a.ms_law, "h_beam": a.h_beam, "H0": a.H0,
                         "path_h_beam": 0.0, "motion_model": a.motion_model, "motion_exponent": a.motion_exponent})
    case = Cantilever(c, PETSc)
    asm = case.asm
    beam = asm.kind == 0
    t0 = time.perf_counter()

    def report(h, X):
        j = asm.min_J2_cells(asm.gather(X)[0])
        s = quantities.state_summary(case, X)
        worst = np.flatnonzero(~beam)[np.argmin(j[~beam])]
        at = asm.xe[worst].mean(axis=0) * case.scales.ell_m * 1e3
        print(f"H0 {h / 1e3:8.3f} kA/m  tip u = ({s.tip_ux_mm:8.3f}, {s.tip_uz_mm:8.3f}) mm  min J2 beam "
              f"{j[beam].min():.3f}, air {j[~beam].min():.3f} at ({at[0]:.1f}, {at[1]:.1f}) mm  "
              f"{time.perf_counter() - t0:6.1f} s", flush=True)

    case.solve_gravity()
    try:
        case.follow_H0([a.H0], on_step=lambda h, X, its: report(h, X))
    except ContinuationError as e:
        print(f"stopped: {e}")
    case.destroy()


if __name__ == "__main__":
    main()
