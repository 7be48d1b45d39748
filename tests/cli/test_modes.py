"""`python -m maepetsc modes`: JSON keys, output files, SLEPc options, bad input."""
import json
import os

import numpy as np
import pytest

from tests.helpers import ENV, one_line, run_cli, serial_only

SMALL = ["--sample", "4", "--H0", "-20000", "--h-beam", "1.25", "--box", "20", "20", "30"]


@pytest.fixture(scope="module")
def damped(tmp_path_factory):
    d = tmp_path_factory.mktemp("modes")
    p, _ = run_cli(["modes", *SMALL, "--eta", "10", "--n-modes", "4", "--json", str(d / "r.json"),
                    "-o", str(d / "out"), "-eps_tol", "1e-9"])
    assert p.returncode == 0, p.stderr
    return d, json.load(open(d / "r.json")), p


@serial_only
def test_json_keys_and_outputs(damped):
    import meshio

    d, res, p = damped
    for k in ("tip_uz_mm", "H0_A_per_m", "dofs", "params", "frequencies_Hz", "quality_factors", "modes", "modal"):
        assert k in res, k
    f = res["frequencies_Hz"]
    assert len(f) == 4 and f == sorted(f) and f[0] > 0
    assert len(res["quality_factors"]) == 4 and all(q > 1 for q in res["quality_factors"])
    for m in res["modes"]:
        for k in ("f_Hz", "kind", "imag_rel", "residual"):
            assert k in m, k
        assert m["residual"] < 1e-8
    assert res["modes"][0]["kind"] == "bending 1" and res["modes"][1]["kind"] == "bending 2"
    assert res["modal"]["tol"] == 1e-9                     # -eps_tol reached SLEPc
    assert res["modal"]["factorization_reused_from_newton"] and res["modal"]["symbolic_factorizations"] == 0
    tm = res["timings_s"]
    assert tm["equilibrium_s"] > 0 and 0 < tm["modes_s"] < tm["equilibrium_s"]
    assert "mode 1:" in p.stdout and "modal analysis" in p.stdout
    m = meshio.read(d / "out" / "modes.vtu")
    assert {"u_mm", "mode_1", "mode_4"} <= set(m.point_data)
    assert np.linalg.norm(m.point_data["mode_1"], axis=1).max() == pytest.approx(1.0, rel=1e-12)
    assert os.path.getsize(d / "out" / "modes.png") > 10_000
    assert json.load(open(d / "out" / "result.json"))["settings"]["eta"] == 10.0



@serial_only
def test_each_mode_has_an_animation(damped):
    """``modes/mode_K.pvd``: a phase series of one period of the beam (16 frames, times j/16), whose
    u_mm is the equilibrium's plus sin(phase) 6 mm of the mode; every mode's motion shares sum to 1
    and its kind names the largest."""
    import meshio

    from tests.post.test_outputs import read_pvd

    d, res, _ = damped
    out = d / "out"
    eq = meshio.read(out / "modes.vtu")
    for k, m in enumerate(res["modes"], start=1):
        frames = read_pvd(out / "modes" / f"mode_{k}.pvd")
        assert [t for t, _ in frames] == [j / 16 for j in range(16)]
        quarter = meshio.read(out / "modes" / frames[4][1])            # phase pi / 2: the full amplitude
        assert np.linalg.norm(quarter.point_data["mode_u_mm"], axis=1).max() == pytest.approx(6.0, rel=1e-9)
        assert np.abs(meshio.read(out / "modes" / frames[0][1]).point_data["mode_u_mm"]).max() == 0
        assert len(quarter.points) < len(eq.points)                     # the beam alone
        mo = m["motion"]
        assert sum(mo.values()) == pytest.approx(1.0)
        big = max(mo, key=mo.get)
        assert m["kind"].split()[0] == {"axial": "axial", "transverse": "bending", "lateral": "lateral"}[big]


@serial_only
def test_undamped_ringdown_has_no_q_and_a_frame_series(tmp_path):
    """``ringdown`` without ``--eta``: ringdown_Q and log_decrement null, "Q undamped" in the text;
    ``ringdown.pvd`` collects the beam's frames at increasing times over the run."""
    from tests.post.test_outputs import read_pvd

    out = tmp_path / "out"
    p, _ = run_cli(["ringdown", "--sample", "4", "--H0", "-20000", "--h-beam", "2.5", "--box", "20", "20", "30",
                    "--periods", "4", "--json", str(tmp_path / "r.json"), "-o", str(out)])
    assert p.returncode == 0, p.stderr
    res = json.load(open(tmp_path / "r.json"))
    assert res["ringdown_Q"] is None and res["log_decrement"] is None and res["ringdown_vs_modal"]["Q_rel_diff"] is None
    assert "Q undamped" in p.stdout and "Q = " not in p.stdout.split("ring-down:")[1].splitlines()[0]
    frames = read_pvd(out / "ringdown.pvd")
    t = [f[0] for f in frames]
    sig = np.loadtxt(out / "ringdown.csv", delimiter=",", skiprows=1)
    assert len(frames) == 4 * 8 + 1 and t == sorted(t) and t[-1] == pytest.approx(sig[-1, 0], rel=1e-9)
    assert all((out / f).is_file() for _, f in frames)


@serial_only
def test_quality_factors_scale_as_one_over_eta(damped, tmp_path):
    """Kelvin-Voigt damping C = (eta/G) K_el: doubling --eta halves every mode's Q (to first order in
    1/Q, Q(10) being 166 - 2664 here; measured Q(10) * 10 / (Q(20) * 20) - 1 within 7.5e-10, asserted
    1e-8) and keeps the undamped frequencies (1e-8)."""
    _, res, _ = damped
    p, _ = run_cli(["modes", *SMALL, "--eta", "20", "--n-modes", "4", "--json", str(tmp_path / "r.json"),
                    "-eps_tol", "1e-9"])
    assert p.returncode == 0, p.stderr
    other = json.load(open(tmp_path / "r.json"))
    assert other["modal"]["eta_Pa_s"] == 20.0 and res["modal"]["eta_Pa_s"] == 10.0
    np.testing.assert_allclose(other["frequencies_Hz"], res["frequencies_Hz"], rtol=1e-8)
    q10, q20 = np.array(res["quality_factors"]), np.array(other["quality_factors"])
    assert q10.min() > 10
    np.testing.assert_allclose(q20 * 20.0, q10 * 10.0, rtol=1e-8)


@serial_only
def test_two_ranks_own_factorization_same_frequencies(damped, tmp_path):
    """2 ranks, the eigen-solver's own LU (-st_pc_type lu): the same undamped frequencies."""
    _, res, _ = damped
    p, _ = run_cli(["modes", *SMALL, "--n-modes", "4", "--json", str(tmp_path / "r.json"), "-st_pc_type", "lu"], n=2)
    assert p.returncode == 0, p.stderr
    other = json.load(open(tmp_path / "r.json"))
    assert other["ranks"] == 2 and not other["modal"]["factorization_reused_from_newton"]
    assert other["quality_factors"] is None
    np.testing.assert_allclose(other["frequencies_Hz"], res["frequencies_Hz"], rtol=1e-8)


@serial_only
@pytest.mark.parametrize("args,code,message", [
    (["--n-modes", "0"], 2, "n_modes = 0: must be >= 1"),
    (["--n-modes", "100000"], 2, "at most 144 modes"),
    (["--eta", "-1"], 2, "eta = -1.0 Pa s: must be >= 0"),
    (["--rigid"], 2, "no modes"),
    (["-snes_max_it", "1", "--dH0-min", "5000"], 3, "continuation failed: no convergence beyond"),
])
def test_bad_input(args, code, message, tmp_path):
    out = tmp_path / "out"
    p, _ = run_cli(["modes", "--sample", "4", "--h-beam", "2.5", "--box", "20", "20", "30", *args, "-o", str(out)])
    assert p.returncode == code, p.stderr
    assert message in one_line(p.stderr)
    assert not out.exists()                                  # nothing (half-)written


@serial_only
def test_slepc_missing_says_how_to_install(tmp_path):
    p, _ = run_cli(["modes", "--h-beam", "2.5"], env=dict(ENV, SLEPC_DIR=str(tmp_path)))
    assert p.returncode == 2
    assert "apt-get install -y python3-slepc4py" in one_line(p.stderr)


@serial_only
def test_bad_input_on_two_ranks_does_not_hang():
    p, t = run_cli(["modes", "--h-beam", "2.5", "--box", "20", "20", "30", "--n-modes", "100000"], n=2, timeout=120)
    assert p.returncode == 2 and "at most" in one_line(p.stderr)


@serial_only
def test_ringdown_outputs(tmp_path):
    out = tmp_path / "out"
    p, _ = run_cli(["ringdown", "--sample", "4", "--H0", "-20000", "--h-beam", "2.5", "--box", "20", "20", "30",
                    "--eta", "900", "--periods", "6", "--json", str(tmp_path / "r.json"), "-o", str(out)])
    assert p.returncode == 0, p.stderr
    res = json.load(open(tmp_path / "r.json"))
    cmp = res["ringdown_vs_modal"]
    assert abs(cmp["f_rel_diff"]) < 0.01 and abs(cmp["Q_rel_diff"]) < 0.05
    assert res["steps"] == 240 and res["timings_s"]["ringdown_s"] > 0 and len(res["frequencies_Hz"]) == 1
    sig = np.loadtxt(out / "ringdown.csv", delimiter=",", skiprows=1)
    assert sig.shape == (241, 2) and sig[0, 1] == pytest.approx(0.2, rel=1e-8)
    assert os.path.getsize(out / "ringdown.png") > 10_000
    assert "ring-down vs mode 1" in p.stdout


@serial_only
def test_ringdown_tip_and_steps_per_period(tmp_path):
    """--tip-mm 0.1 --steps-per-period 20 --periods 4: 80 steps from a 0.1 mm tip displacement; at 20
    steps per period generalized-alpha's period elongation (omega dt)^2 / 12 = 0.82 % (0.21 % at the
    default 40) shows in the ring-down's frequency against the mode's: measured -0.80 %, asserted
    -0.82 % +- 0.3 %."""
    out = tmp_path / "out"
    p, _ = run_cli(["ringdown", "--sample", "4", "--H0", "-20000", "--h-beam", "2.5", "--box", "20", "20", "30",
                    "--eta", "900", "--periods", "4", "--steps-per-period", "20", "--tip-mm", "0.1",
                    "--json", str(tmp_path / "r.json"), "-o", str(out)])
    assert p.returncode == 0, p.stderr
    res = json.loads(open(tmp_path / "r.json").read())
    assert res["steps"] == 80
    sig = np.loadtxt(out / "ringdown.csv", delimiter=",", skiprows=1)
    assert sig.shape == (81, 2) and sig[0, 1] == pytest.approx(0.1, rel=1e-8)
    assert np.abs(sig[:, 1]).max() == pytest.approx(0.1, rel=1e-8)
    elong = (2 * np.pi / 20) ** 2 / 12
    print("ring-down f_rel_diff at 20 steps per period", res["ringdown_vs_modal"]["f_rel_diff"], -elong)
    assert abs(res["ringdown_vs_modal"]["f_rel_diff"] + elong) < 3e-3, res["ringdown_vs_modal"]


@serial_only
@pytest.mark.parametrize("args,message", [(["--periods", "1"], "periods = 1.0: must be >= 3"),
                                          (["--tip-mm", "0"], "tip_mm = 0.0: must be > 0"),
                                          (["--steps-per-period", "4"], "steps_per_period = 4: must be >= 8")])
def test_ringdown_bad_input(args, message):
    p, _ = run_cli(["ringdown", "--h-beam", "2.5", *args])
    assert p.returncode == 2 and message in one_line(p.stderr)
