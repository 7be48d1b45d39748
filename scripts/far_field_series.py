"""Tip and rigid-beam field vs Kelvin radius and box size (docs/far-field.md).

    python scripts/far_field_series.py OUT_DIR [--h-beam 0.25] [--u-degree 1]

Runs ``solve --json`` (1 rank) for each far field into OUT_DIR (existing JSON files are kept),
then prints the markdown table and writes OUT_DIR/far_field.png (tip error vs dofs).
"""
from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys

import numpy as np

RADII = (40, 60, 90, 120, 180, 240, 480)     # mm
SCALES = (1, 2, 4, 8, 16)                    # x model.md's box 60 60 90 mm
RIGID = ["--rigid", "--Mr", "35000", "--chi0", "0", "--H0", "0", "--gravity", "false"]


def exact_mean_Hx(Mr=35e3, L=0.06, a=0.005):
    """Mean H_x of the rigid beam magnetised along x: the end faces' charges (tests/solve/test_kelvin.py)."""
    x, w = np.polynomial.legendre.leggauss(100)
    s, w = 0.5 * a * (x + 1), 0.5 * a * w
    I0 = a * a * np.log(a) - 1.5 * a * a
    IL = np.sum(w * (a - s) * np.log(L * L + s * s))
    return Mr / np.pi * (I0 - IL) / (L * a)


def far_args(kind, v):
    return (["--far-field", "kelvin", "--radius", str(v)] if kind == "k"
            else ["--box", str(60 * v), str(60 * v), str(90 * v)])


def run(out, name, args):
    f = os.path.join(out, name + ".json")
    if not os.path.isfile(f):
        subprocess.run([sys.executable, "-m", "maepetsc", "solve", *args, "--json", f], check=True,
                       stdout=subprocess.DEVNULL)
    with open(f) as fh:
        return json.load(fh)


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("out")
    p.add_argument("--h-beam", default="0.25")
    p.add_argument("--u-degree", default="1")
    a = p.parse_args()
    os.makedirs(a.out, exist_ok=True)
    mesh = ["--h-beam", a.h_beam, "--u-degree", a.u_degree]
    sfx = "" if (a.h_beam, a.u_degree) == ("0.25", "1") else f"_h{a.h_beam}_p{a.u_degree}"
    rows = [(k, v) for k in ("k", "b") for v in (RADII if k == "k" else SCALES)]
    tip = {r: run(a.out, f"{r[0]}{r[1]}{sfx}", [*mesh, "--H0", "40000", *far_args(*r)]) for r in rows}
    rig = {r: run(a.out, f"r{r[0]}{r[1]}{sfx}", [*mesh, *RIGID, *far_args(*r)]) for r in rows}
    ref = statistics.mean(tip[("k", R)]["tip_uz_mm"] for R in RADII if R >= 60)
    ex = exact_mean_Hx()
    print(f"kelvin mean (R >= 60 mm): {ref:.4f} mm; exact rigid mean H_x {ex:.2f} A/m\n")
    print("| far field | dofs | tip u_z (mm) | vs the kelvin mean | rigid beam: mean H_x error |")
    print("|---|---|---|---|---|")
    for r in rows:
        t, h = tip[r]["tip_uz_mm"], rig[r]["H_mean_body_A_per_m"][0]
        name = f"kelvin R = {r[1]} mm" if r[0] == "k" else f"box x{r[1]}"
        print(f"| {name} | {tip[r]['dofs']:,} | {t:.4f} | {100 * (t / ref - 1):+.2f} % | {100 * (h / ex - 1):+.3f} % |")
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(1, 2, figsize=(9, 3.6))
    for k, label, xs in (("k", "kelvin, radius (mm)", RADII), ("b", "box, x 60 60 90 mm", SCALES)):
        size = [60 * s if k == "b" else s for s in xs]     # box: d_left (mm)
        ax[0].semilogx(size, [100 * abs(tip[(k, v)]["tip_uz_mm"] / ref - 1) for v in xs], "o-", label=label)
        ax[1].loglog(size, [100 * abs(rig[(k, v)]["H_mean_body_A_per_m"][0] / ex - 1) for v in xs], "o-",
                     label=label)
    ax[0].set(xlabel="radius or box margin d_left (mm)", ylabel="|tip u_z / kelvin mean - 1| (%)",
              title="tip, sample 4 fitted, +40 kA/m")
    ax[1].set(xlabel="radius or box margin d_left (mm)", ylabel="|mean H_x / exact - 1| (%)",
              title="rigid remanent beam")
    for x in ax:
        x.grid(True, which="both", alpha=0.3)
        x.legend()
    fig.tight_layout()
    fig.savefig(os.path.join(a.out, f"far_field{sfx}.png"), dpi=120)


if __name__ == "__main__":
    main()
