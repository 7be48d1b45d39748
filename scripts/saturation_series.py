"""Tip vs H0 of sample 4 (paper's fit) with the linear and the saturating soft-magnetic laws.

    python scripts/saturation_series.py OUT_DIR [--h-beam 0.5] [--H0-max 200000]

One continuation path per law (gravity, then H0 = 0 -> H0-max), the tip at every 25 kA/m;
writes OUT_DIR/saturation.json and OUT_DIR/saturation.png, prints a markdown table.
"""
from __future__ import annotations

import argparse
import json
import os

import numpy as np

from maepetsc.model import config as cfgmod
from maepetsc.post import quantities
from maepetsc.solve import petsc
from maepetsc.solve.continuation import ContinuationError
from maepetsc.solve.problem import Cantilever

LAWS = ("linear", "froehlich", "langevin")


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("out")
    p.add_argument("--h-beam", type=float, default=0.5)
    p.add_argument("--H0-max", type=float, default=200e3)
    a = p.parse_args()
    os.makedirs(a.out, exist_ok=True)
    PETSc = petsc.init()
    targets = list(np.arange(25e3, a.H0_max + 1.0, 25e3))
    tips, stops = {}, {}
    for law in LAWS:
        c = cfgmod.validate({"sample": 4, "params": "fitted", "ms_law": law, "h_beam": a.h_beam, "H0": a.H0_max})
        case = Cantilever(c, PETSc)
        case.solve_gravity()
        rec = [(0.0, quantities.state_summary(case, case.X).tip_uz_mm)]
        try:
            case.follow_H0(targets, on_point=lambda pt: rec.append((pt.t, quantities.state_summary(case, pt.X).tip_uz_mm)))
        except ContinuationError as e:                 # where a path stops is a result: keep what it reached
            stops[law] = str(e)
        tips[law] = rec
        case.destroy()
    Ms = cfgmod.material(cfgmod.validate({"sample": 4, "params": "fitted"}))["Ms"]
    with open(os.path.join(a.out, "saturation.json"), "w") as f:
        json.dump({"h_beam_mm": a.h_beam, "Ms_A_per_m": Ms, "tip_uz_mm": tips, "stopped": stops}, f, indent=1)
    print(f"sample 4 fitted (chi0 3.27, Mr 35 kA/m), Ms = {Ms:.4g} A/m, P1 h_beam {a.h_beam} mm\n")
    print("| H0 (kA/m) | " + " | ".join(f"tip u_z, {law} (mm)" for law in LAWS) + " |")
    print("|---" * (len(LAWS) + 1) + "|")
    n = max(len(t) for t in tips.values())
    for i in range(n):
        h = targets[i - 1] if i else 0.0
        print(f"| {h / 1e3:g} | " + " | ".join(f"{tips[law][i][1]:.3f}" if i < len(tips[law]) else "(stopped)"
                                                for law in LAWS) + " |")
    for law, msg in stops.items():
        print(f"\n{law}: {msg}")
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(5, 3.6))
    for law in LAWS:
        t = np.array(tips[law])
        ax.plot(t[:, 0] / 1e3, t[:, 1], "o-", ms=3, label=law)
    ax.set(xlabel="H0 (kA/m)", ylabel="tip u_z (mm)", title="sample 4 (fitted), soft-magnetic law")
    ax.grid(True, alpha=0.3)
    ax.legend()
    fig.tight_layout()
    fig.savefig(os.path.join(a.out, "saturation.png"), dpi=120)


if __name__ == "__main__":
    main()
