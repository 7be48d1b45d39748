"""The paper's case: sample 4 (the paper's fitted parameters) at H0 = -40 kA/m, vertical field.

    bash scripts/run python examples/paper_case.py [H_BEAM_MM] [OUT_DIR]

Prints the tip displacement and writes the fields (VTU) and the top surface (CSV) into OUT_DIR
(default out/examples/paper_case). The default element size 0.5 mm takes about a minute on one
core; the test suite runs it at 2.5 mm.
"""
import os
import sys

import numpy as np

import maepetsc

h_beam = float(sys.argv[1]) if len(sys.argv) > 1 else 0.5
out = sys.argv[2] if len(sys.argv) > 2 else "out/examples/paper_case"

r = maepetsc.solve_case(sample=4, params="fitted", H0=-40e3, h_beam=h_beam, box=[60.0, 60.0, 90.0])
print(f"tip: ux = {r.tip_ux_mm:.3f} mm, uz = {r.tip_uz_mm:.3f} mm; {r.load_steps} load steps, "
      f"{r.newton_iterations} Newton iterations; min J2 = {r.min_J2:.3f}")
os.makedirs(out, exist_ok=True)
r.write_vtu(os.path.join(out, "fields.vtu"))
np.savetxt(os.path.join(out, "top_surface.csv"), r.top_surface_mm, delimiter=",", header="x_mm,z_mm", comments="")
print(f"wrote {out}/fields.vtu, top_surface.csv")
