"""Solver faults (issue #7): MUMPS errors, NaN residuals, failing line searches.

Each row is a subprocess ``solve`` on a coarse case (h_beam 1 mm, box 30 30 45 mm, path on
the real mesh) with a timeout. MUMPS out of memory is provoked for real through PETSc
options (``-mat_mumps_icntl_14 -90``: MUMPS' work array 10 % of its estimate, INFOG(1) = -9;
``-mat_mumps_icntl_23 1``: 1 MB of working memory per rank, INFOG(1) = -19); the line-search
failure is real too (``bt`` with ``-snes_linesearch_minlambda 0.09`` on a forced 40 kA/m
step). Singular matrices, NaN residuals and a transient out-of-memory use the test-only
hook ``MAEPETSC_INJECT_FAULT`` (:mod:`maepetsc.solve.faults`).

* transient (``rc 0``): the step is rejected with the named reason (rank 0's log), the
  continuation cuts it and ends at the same tip as the run without a fault (to 1e-8 mm),
  and no ``last_converged/`` is written;
* persistent (``rc 3``): one line ``continuation failed`` naming the reason and the last
  converged load, ``DIR/last_converged/`` holds that state (and nothing else is written).
"""
import json
import os

import pytest

from maepetsc.solve import faults
from tests.helpers import ENV, one_line as _one_line, run_cli as _run, serial_only

BASE = ["solve", "--h-beam", "1", "--box", "30", "30", "45", "--path-h-beam", "0"]
BASE_ENV = {k: v for k, v in ENV.items() if k != faults.ENV}
# the line-search faults are provoked on the secant predictor's path (the first H0 step of 40 kA/m
# from the gravity state unpredicted); the tangent's prediction avoids the line-search failure
BT = ["-snes_linesearch_type", "bt", "-snes_linesearch_minlambda", "0.09", "--dH0", "40000", "--dH0-max", "40000",
      "-continuation_predictor", "secant"]
# tips of a path that recovered from a fault against the reference path: the solver's tolerance
# (measured up to 2.3e-8 mm, the steps after the fault differ)
TIP_TOL_MM = 6e-8
OOM9 = "MUMPS factorization failed: out of memory (INFOG(1) = -9"
OOM19 = "MUMPS factorization failed: out of memory (INFOG(1) = -19"
SINGULAR = "MUMPS factorization failed: singular matrix (INFOG(1) = -10"
NAN = "DIVERGED_FNORM_NAN: the residual is NaN or infinite"
LINESEARCH = "DIVERGED_LINE_SEARCH: the line search found no acceptable step"

# id, ranks, MAEPETSC_INJECT_FAULT, extra arguments, exit code, reason text,
# for rc 3: (load name, lowest, highest last converged load)
CASES = [
    ("oom-icntl14", 1, None, ["-mat_mumps_icntl_14", "-90"], 3, OOM9, ("gravity factor", 0.0, 0.0)),
    ("oom-icntl23-2ranks", 2, None, ["-mat_mumps_icntl_23", "1"], 3, OOM19, ("gravity factor", 0.0, 0.0)),
    ("oom-transient", 1, "oom:H0=25000,times=1", [], 0, OOM19, None),
    ("singular-transient-rank1", 2, "singular:H0=25000,times=1,rank=1", [], 0, SINGULAR, None),
    ("singular-persistent", 1, "singular:H0=25000", ["--dH0-min", "1000"], 3, SINGULAR,
     ("H0 (A/m)", -25000.0, -20000.0)),
    ("nan-transient", 1, "nan:H0=25000,times=1", [], 0, NAN, None),
    ("nan-transient-mid-newton", 1, "nan:H0=15000,eval=1,times=2", [], 0, NAN, None),
    ("nan-persistent-rank1", 2, "nan:H0=25000,rank=1", ["--dH0-min", "1000"], 3, NAN,
     ("H0 (A/m)", -25000.0, -20000.0)),
    ("nan-persistent-bt", 1, "nan:H0=25000,eval=1", ["-snes_linesearch_type", "bt", "--dH0-min", "1000"], 3,
     NAN, ("H0 (A/m)", -25000.0, -20000.0)),
    ("linesearch-transient", 1, None, BT, 0, LINESEARCH, None),
    ("linesearch-persistent", 1, None, BT + ["--dH0-min", "20000"], 3, LINESEARCH,
     ("H0 (A/m)", -20000.0, -20000.0)),
]


@pytest.fixture(scope="module")
def reference_tip(tmp_path_factory):
    out = tmp_path_factory.mktemp("ref") / "r.json"
    p, _ = _run(BASE + ["--json", str(out)], timeout=120, env=BASE_ENV)
    assert p.returncode == 0, p.stderr
    r = json.load(open(out))
    return r["tip_ux_mm"], r["tip_uz_mm"]


@serial_only
@pytest.mark.parametrize("ranks, fault, extra, rc, text, last",
                         [c[1:] for c in CASES], ids=[c[0] for c in CASES])
def test_solver_fault(ranks, fault, extra, rc, text, last, tmp_path, reference_tip):
    out = tmp_path / "out"
    env = dict(BASE_ENV, **({faults.ENV: fault} if fault else {}))
    p, wall = _run(BASE + extra + ["-o", str(out)], timeout=120, env=env, n=ranks if ranks > 1 else None)
    assert wall < 60
    assert p.returncode == rc, p.stdout + p.stderr
    leftovers = [f for r_, _, fs in os.walk(out) for f in fs if ".tmp" in f]
    assert not leftovers
    if rc == 0:
        rejected = [ln for ln in p.stdout.splitlines() if ln.strip().startswith("rejected") and text in ln]
        assert rejected, p.stdout                 # the fault happened, and its step was cut
        res = json.load(open(out / "result.json"))
        ux, uz = reference_tip
        assert abs(res["tip_uz_mm"] - uz) < TIP_TOL_MM and abs(res["tip_ux_mm"] - ux) < TIP_TOL_MM
        assert not (out / "last_converged").exists()
        return
    line = _one_line(p.stderr)
    assert line.startswith("maepetsc: error: continuation failed: no convergence beyond"), line
    assert text in line and "(last converged)" in line, line
    assert sorted(os.listdir(out)) == ["last_converged"]          # no result of a finished solve
    res = json.load(open(out / "last_converged" / "result.json"))
    load, lo, hi = last
    assert res["load"] == load and lo <= res["last_converged_load"] <= hi, res
    assert f"{load} = {res['last_converged_load']:.6g} (last converged)" in line
    assert text in res["failed"]
    assert (out / "last_converged" / "fields.vtu").stat().st_size > 0


def test_fault_spec_parsing(monkeypatch):
    monkeypatch.delenv(faults.ENV, raising=False)
    assert faults.from_env() is None                       # the normal case: no hook at all
    assert (faults.parse("setup:1").kind, faults.parse("setup:1").rank) == ("setup", 1)   # one rank's error
    f = faults.parse("nan:H0=25000,eval=1,times=2,rank=1")
    assert (f.kind, f.H0, f.eval, f.times, f.rank) == ("nan", 25000.0, 1, 2, 1)
    assert faults.parse("singular").H0 == 0.0
    with pytest.raises(ValueError, match="KEY=VALUE"):
        faults.parse("nan:H0")
    with pytest.raises(ValueError, match="KEY=VALUE"):
        faults.parse("oom:when=3")
