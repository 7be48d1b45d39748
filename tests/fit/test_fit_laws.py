"""The fit with any elastic law (docs/fitting.md, "Elastic laws"): the keys' checks, the exact
sensitivities to the shape parameters, a Yeoh C20 recovered from synthetic data, and the
side-by-side report of several laws."""
import json
import os

import numpy as np
import pytest

from maepetsc.fit import fitting as fitmod, forward, synthetic
from maepetsc.model.config import ConfigError
from maepetsc.solve import quantities
from tests.fit.test_fit import COARSE, petsc, run_cli


@pytest.mark.parametrize("keys, message", [
    ({"law": "yeoh", "elastic_laws": ["gent"]}, "law = 'yeoh' and elastic_laws = ['gent']: give one"),
    ({"elastic_laws": ["hooke"]}, "elastic law 'hooke': allowed are peng-landel, mooney-rivlin, yeoh, gent"),
    ({"elastic_laws": ["gent", "gent"], "Jm": 2.0}, "a law is listed twice"),
    ({"elastic_laws": ["gent"]}, "law 'gent' needs Jm: give its value (fixed) or add it to estimate (fitted)"),
    ({"elastic_laws": ["gent"], "Jm": 2.0, "C20": 1e5}, "C20 (given) is a parameter of law 'yeoh', which is not "
                                                         "fitted"),
    ({"elastic_laws": ["yeoh"], "C30": 0.0, "estimate": "G,C20,C01"}, "C01 (estimated) is a parameter of law "
                                                                         "'mooney-rivlin'"),
    ({"elastic_laws": ["yeoh"], "C30": 0.0, "estimate": "G,C20", "scheme": "staged"}, "use scheme = 'joint'"),
    ({"estimate": "G,C40"}, "estimate = 'G,C40': allowed are G, Mr, chi0 and the shape parameters"),
])
def test_bad_law_requests_are_refused_in_one_line(keys, message):
    with pytest.raises(ConfigError) as e:
        fitmod.split_config(dict(COARSE, **keys))
    assert message in str(e.value) and "\n" not in str(e.value), str(e.value)


def test_synthetic_truth_takes_the_laws_keys_only():
    fitcfg, solve, syn = fitmod.split_config(dict(COARSE, synthetic={"law": "gent", "truth": {"4": {"C20": 1.0}}}))
    with pytest.raises(ConfigError, match="expected a table with keys G, Mr, chi0, Jm"):
        synthetic.parse(syn, solve)
    fitcfg, solve, syn = fitmod.split_config(dict(COARSE, synthetic={"law": "gent", "truth": {"4": {"Jm": -1.0}}}))
    with pytest.raises(ConfigError, match="synthetic.truth.4: gent: Jm = -1.0 must be > 0"):
        synthetic.parse(syn, solve)


def test_shape_sensitivities_match_finite_differences_of_converged_solves():
    """dX/dp for C01 (Mooney-Rivlin), C20, C30 (Yeoh) and Jm (Gent) against central differences of
    full Newton solves (sample 3, -30 kA/m, P1), and one-sided at C01 = 0 and at C20 = C30 = 0 (the
    admissible edges)."""
    PETSc = petsc()
    fwd = forward.Forward(COARSE, PETSc, sample=3)
    G = 936e3
    try:
        for law, shape in (("mooney-rivlin", {"C01": 0.2 * G}), ("mooney-rivlin", {"C01": 0.0}),
                           ("yeoh", {"C20": 0.5 * G, "C30": 0.1 * G}), ("yeoh", {"C20": 0.0, "C30": 0.0}),
                           ("gent", {"Jm": 0.5})):
            fwd.set_law(law, shape)
            fwd.set_sample(3, COARSE)
            p0, H0 = fwd.p, -30e3
            X = fwd.paths([H0])[H0]
            names = fwd.names[3:]
            sens = fwd.sensitivities(X, H0, list(names))
            for j, name in enumerate(names):
                k = fwd.names.index(name)
                h = 1e-3 * (G if name != "Jm" else p0[k])
                tops = []
                for sgn in (1, -1) if p0[k] > 0 else (1, 0):
                    p = list(p0)
                    p[k] += sgn * h
                    Y, _ = fwd.warm_solve(X, p0, tuple(p), H0)
                    assert Y is not None
                    tops.append(fwd.top_points(quantities.gather_raw(fwd.case, Y)))
                    Y.destroy()
                fd = (tops[0] - tops[1]) / (2 * h if p0[k] > 0 else h)
                scale = np.abs(fd).max()
                assert scale > 0, (law, name)
                dP = fwd.top_derivative(sens[j])
                tol = 1e-4 if p0[k] > 0 else 3e-3           # one-sided: first order in h
                np.testing.assert_allclose(dP, fd, atol=tol * scale, err_msg=f"{law} {name}")
            X.destroy()
    finally:
        fwd.destroy()


def test_yeoh_C20_is_recovered_and_the_laws_are_reported_side_by_side(tmp_path):
    """Data of sample 4 with Yeoh C20 = G (1.3 MPa), C30 = 0, noise 0.01 mm, fitted from C20 = 0 with
    Peng-Landel and Yeoh (command line, --elastic-laws): C20 within 3 std of the truth, which lies
    more than 5 std from the start (measured: 1345 +- 142 kPa); G, Mr, chi0 too; Yeoh explains
    the data to the noise, Peng-Landel not better (measured rms 0.0094 and 0.0109 mm); fit.json,
    report.md and the log list one row per law."""
    toml = tmp_path / "yeoh.toml"
    toml.write_text('h_beam = 1.0\nbox = [30.0, 30.0, 45.0]\nparams = "formula"\nC30 = 0.0\n'
                    '[synthetic]\nsamples = [4]\nH0 = [-40e3, -20e3, 0.0, 20e3, 40e3]\nsigma_mm = 0.01\nseed = 5\n'
                    'law = "yeoh"\n[synthetic.truth.4]\nG = 1.3e6\nMr = 34e3\nchi0 = 3.0\nC20 = 1.3e6\nC30 = 0.0\n')
    out = tmp_path / "out"
    r = run_cli("fit", str(toml), "--elastic-laws", "peng-landel", "yeoh", "--estimate", "G,Mr,chi0,C20",
                "-o", str(out), timeout=600)
    assert r.returncode == 0, r.stderr[-3000:]
    assert "elastic laws side by side" in r.stdout
    res = json.loads((out / "fit.json").read_text())
    rows = {row["law"]: row for row in res["elastic_law_comparison"]}
    assert set(rows) == {"peng-landel", "yeoh"} and set(res["elastic_laws"]) == {"peng-landel", "yeoh"}
    y, pl = rows["yeoh"], rows["peng-landel"]
    print({k: (y[k], y.get(k + "_std")) for k in ("G_Pa", "Mr_A_per_m", "chi0", "C20_Pa")},
          y["misfit_rms_mm"], pl["misfit_rms_mm"])
    assert y["C30_Pa"] == 0.0 and y["C30_Pa_std"] is None                      # fixed
    assert "C20_Pa" not in pl and res["samples"]["4"]["law"] == "peng-landel"   # the first law's records
    truth = {"G_Pa": 1.3e6, "Mr_A_per_m": 34e3, "chi0": 3.0, "C20_Pa": 1.3e6}
    for k, t in truth.items():
        assert abs(y[k] - t) < 3 * y[k + "_std"], (k, y[k], y[k + "_std"], t)
    assert 1.3e6 > 5 * y["C20_Pa_std"] and y["converged"]
    assert y["misfit_rms_mm"] < 1.3 * 0.01
    assert pl["misfit_rms_mm"] >= y["misfit_rms_mm"]
    report = (out / "report.md").read_text()
    assert "## Elastic laws side by side" in report
    assert sum(1 for ln in report.splitlines() if ln.startswith(("| peng-landel | 4 |", "| yeoh | 4 |"))) == 2
    assert os.path.isfile(out / "figures" / "shapes_s4.png")


def test_the_laws_run_file_is_valid():
    """runs/fit-laws.toml (docs/fitting.md's table): four laws, their shape parameters estimated
    or fixed, Yeoh data."""
    from maepetsc.model.config import load_toml
    from tests.helpers import ROOT

    fitcfg, solve, syn = fitmod.split_config(load_toml(os.path.join(ROOT, "runs", "fit-laws.toml")))
    assert [str(x) for x in fitcfg["elastic_laws"]] == ["peng-landel", "mooney-rivlin", "yeoh", "gent"]
    assert fitcfg["shape"] == {"C30": 0.0} and "C20" in fitcfg["estimate"]
    spec = synthetic.parse(syn, solve)
    assert spec["law"] == "yeoh" and spec["true"][4]["C20"] == 1232e3
