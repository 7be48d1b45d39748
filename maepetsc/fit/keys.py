"""The fit's configuration keys (``python -m maepetsc fit``, TOML files of fit keys): its own and
the solve keys that apply to it. Light on purpose: the command line parser imports it."""
from __future__ import annotations

from maepetsc.model import config as cfgmod
from maepetsc.model.config import Key

SCHEMES = ("joint", "staged")
ALPHA0_MODES = ("fit", "smoothing", "none")
DEFAULT_OUTPUT = "out/fit"

FIT_KEYS = [
    Key("measurements", str, None, "measurement CSV file (columns sample,H0_A_per_m,x_mm,z_top_mm; "
        "see maepetsc/fit/measurements.py); a TOML file's [synthetic] table generates it instead"),
    Key("samples", int, None, "samples of the file to fit (default: all)", nargs="+"),
    Key("estimate", str, "G,Mr,chi0", "parameters to estimate, comma separated, of G, Mr, chi0 and the elastic "
        "laws' shape parameters C01, C20, C30, Jm (each law estimates those it has); the others stay at their sample "
        "values, the --G/--Mr/--chi0 overrides or the given --C20 ... values"),
    Key("elastic_laws", str, None, "elastic laws to fit, one fit per law, the misfits side by side (e.g. "
        "peng-landel yeoh gent; default: --law); each law's shape parameters given (fixed) or in estimate",
        nargs="+"),
    Key("scheme", str, "joint", "'joint': all parameters from all fields; 'staged': the paper's scheme, "
        "G from H0 = 0, then Mr and chi0 from H0 != 0"),
    Key("alpha0", str, "fit", "clamp angle: 'fit' (a rotation per field fitted as a nuisance parameter), "
        "'smoothing' (the paper: points rotated by -alpha0 of eq. 23), 'none' (points as measured)"),
    Key("max_iterations", int, 30, "Levenberg-Marquardt iterations per least-squares problem"),
    Key("xtol", float, 0.05, "stop when every parameter step is below xtol standard deviations (or the misfit "
        "falls by less than xtol^2 s^2)"),
    Key("output", str, DEFAULT_OUTPUT, "output directory: fit.json, report.md, figures"),
    Key("json", str, None, "also write the estimates (fit.json's content) to this file ('-': the standard "
        "output)"),
    Key("force", bool, False, "write into an output directory that holds results of other settings"),
]
NOT_INPUTS = ("output", "json", "force")       # fit keys that do not change the results
FIT_KEY_NAMES = {k.name: k for k in FIT_KEYS}
# solve keys that apply to a fit (mesh, model, continuation; G/Mr/chi0 are starting or fixed values)
SOLVE_KEYS_IN_FIT = ("params", "G", "Mr", "chi0", "rho", "kappa", "gravity", "h_beam", "u_degree", "h_far", "box",
                     "air", "A", "motion_exponent", "mesh", "mesh_unit", "dH0", "dH0_max", "dH0_min", "gravity_steps",
                     "path_h_beam", "length", "thickness", "H0_angle", "Mr_angle", "law", "C01", "C20", "C30", "Jm")
SOLVE_KEYS = [cfgmod.KEYS[k] for k in SOLVE_KEYS_IN_FIT]
