"""A 3D field sweep: the default 3D cantilever (sample 1, the half model y >= 0) at 0, 20 and
40 kA/m, with its equilibrium tip and its first natural frequency at each field.

    bash scripts/run python examples/field_sweep_3d.py [H_BEAM_MM]

Prints one line per field: the tip displacement, the first mode's frequency and kind. The half
model (symmetry plane y = 0) has only the modes symmetric in y: bending in the x-z plane and axial
motion; lateral bending and torsion need ``symmetry = "none"`` (docs/modes.md). Default h_beam
2 mm (the 3D default, P2 displacement, about 69,000 dofs): a few minutes per field on one core
(docs/3d-solve.md); the test suite runs it at 4 mm (39,000 dofs).
"""
import sys

import maepetsc

h_beam = float(sys.argv[1]) if len(sys.argv) > 1 else 2.0
fields_kA_per_m = [0.0, 20.0, 40.0]

with maepetsc.Model(dim=3, sample=1, h_beam=h_beam) as model:
    print(f"3D model: {model.dofs} dofs")
    for H0 in fields_kA_per_m:
        r = model.modes(H0 * 1e3, n_modes=2)
        f1 = r.modes[0]
        print(f"H0 = {H0:+6.1f} kA/m: tip ux = {r.tip_ux_mm:+8.3f} mm, uz = {r.tip_uz_mm:+8.3f} mm; "
              f"f1 = {f1.f_Hz:8.3f} Hz ({f1.kind})")
