"""A field-angle sweep: a 40 x 2 mm beam of sample 1, magnetised along its length, in a field of
20 kA/m at 0 to 180 degrees (no gravity), on one mesh (the model is kept between the solves).

    bash scripts/run python examples/field_angle_sweep.py [H_BEAM_MM] [OUT_PNG]

Prints the tip position and the tip angle per field angle; with OUT_PNG, draws the deformed
top surfaces (default h_beam 0.5 mm with P2 displacement: a few seconds per angle).
"""
import sys

import maepetsc

h_beam = float(sys.argv[1]) if len(sys.argv) > 1 else 0.5
png = sys.argv[2] if len(sys.argv) > 2 else None
angles = [0.0, 30.0, 60.0, 90.0, 120.0, 150.0, 180.0]

results = []
with maepetsc.Model(sample=1, chi0=0.0, gravity=False, length=40.0, thickness=2.0, h_beam=h_beam,
                    u_degree=2) as model:
    for angle in angles:
        r = model.solve(20e3, H0_angle=angle)
        results.append(r)
        print(f"H0 at {angle:5.1f} deg: tip ux = {r.tip_ux_mm:+8.3f} mm, uz = {r.tip_uz_mm:+8.3f} mm, "
              f"tip angle {r.tip_angle_deg:+7.2f} deg ({r.load_steps} steps)")

if png:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6, 4))
    for angle, r in zip(angles, results):
        ax.plot(r.top_surface_mm[:, 0], r.top_surface_mm[:, 1], label=f"{angle:g} deg")
    ax.set_aspect("equal")
    ax.set_xlabel("x (mm)")
    ax.set_ylabel("z (mm)")
    ax.legend(fontsize=7, title="field angle")
    ax.set_title("40 x 2 mm beam, sample 1, 20 kA/m")
    fig.tight_layout()
    fig.savefig(png, dpi=120)
    print(f"wrote {png}")
