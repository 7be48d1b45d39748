"""The study runner on a reduced study (coarse mesh, two samples, two fields): outputs, resume, --force.

Marked ``mpi``: runs on 1 rank here and on 2 ranks through tests/test_mpi_launcher.py.
"""
import csv
import json
import os
import struct
import time

import pytest

from maepetsc.model import config as cfgmod
from maepetsc.solve import petsc
from maepetsc.solve import loadpath
from maepetsc.study import figures, layout
from maepetsc.solve import quantities
from maepetsc.study import collect as study_collect, runner as study_runner, schedule as study_schedule
from maepetsc.study import spec as study_spec
from maepetsc.solve.problem import Cantilever
from tests.helpers import DATA, assert_partitioned, run_cli, serial_only
from tests.solve.helpers import beam_formula_mm

SMALL = os.path.join(DATA, "study_small.toml")


def _rows(out):
    with open(os.path.join(out, "results.csv")) as f:
        return list(csv.DictReader(f))


def _png_size(path):
    with open(path, "rb") as f:
        head = f.read(24)
    assert head[:8] == b"\x89PNG\r\n\x1a\n", path
    return struct.unpack(">II", head[16:24])


_DIRECT = {}          # (config, fields, modes) -> records: the same reference solves serve several tests


def _direct(cfg, fields, PETSc, comm, modes=False):
    """{H0: (tip u_z, [f1, f2])} of a Cantilever solved directly (gravity, then H0 along ``fields``,
    one sign), partitioned over all ranks; with ``modes`` the first two bending frequencies of a
    modal analysis (6 modes, SLEPc's default Krylov space) about each state, else None."""
    key = (json.dumps(cfg.to_dict(), sort_keys=True), tuple(fields), modes)
    if key not in _DIRECT:
        from maepetsc.solve.modes import modal_analysis

        case = Cantilever(cfg, PETSc)
        assert_partitioned(case.asm.cell_part, comm, beam=case.mesh.region == 0)
        case.solve_gravity()
        recs = {}
        for H0 in fields:
            if H0:
                case.follow_H0([H0])
            f = None
            if modes:
                f = [m.f_Hz for m in modal_analysis(case, 6).modes if m.kind.startswith("bending ")][:2]
            recs[H0] = (quantities.state_summary(case, case.X).tip_uz_mm, f)
        case.destroy()
        _DIRECT[key] = recs
    return _DIRECT[key]


def _direct_tips_mm(cfg, fields, PETSc, comm):
    """{H0: tip u_z} of :func:`_direct`."""
    return {h: r[0] for h, r in _direct(cfg, fields, PETSc, comm).items()}


@pytest.fixture(scope="module")
def small_study(tmp_path_factory):
    """The reduced study run once into a directory shared by the ranks: (study, out, info)."""
    from mpi4py import MPI

    comm = MPI.COMM_WORLD
    out = str(tmp_path_factory.mktemp("study")) if comm.rank == 0 else None
    out = comm.bcast(out, root=0)
    st = study_spec.load(SMALL)
    lines = []
    info = study_runner.run(st, petsc.init(), output=out, log=lines.append)
    return st, out, info, lines


@pytest.mark.mpi
def test_results_csv_content(small_study, comm):
    st, out, info, _ = small_study
    assert len(info["computed"]) == 6 and not info["skipped"]
    rows = _rows(out)
    assert [c for c in rows[0]] == study_collect.RESULT_COLUMNS
    assert len(rows) == 2 * 3                         # 2 cases x 3 fields, extension air only
    by = {(int(r["sample"]), r["params"], float(r["H0_A_per_m"])): r for r in rows}
    for s, p in ((1, "formula"), (4, "fitted")):
        tip = {h: float(by[s, p, h]["tip_uz_mm"]) for h in (-20e3, 0.0, 20e3)}
        # remanence along +x: H0 > 0 (up) bends the beam up, H0 < 0 down; gravity alone sags
        assert tip[20e3] > tip[0.0] > tip[-20e3]
        for h in (-20e3, 0.0, 20e3):
            r = by[s, p, h]
            assert r["converged"] == "True" and r["air"] == "extension"
            assert int(r["load_steps"]) >= 1 and int(r["newton_iterations"]) >= int(r["load_steps"])
            assert float(r["min_J2"]) > 0
        # central difference at 0, one-sided at the ends
        d0 = float(by[s, p, 0.0]["dtip_uz_dH0_mm_per_kA_m"])
        assert d0 == pytest.approx((tip[20e3] - tip[-20e3]) / 40.0, rel=1e-6)
        dend = float(by[s, p, 20e3]["dtip_uz_dH0_mm_per_kA_m"])
        assert dend == pytest.approx((tip[20e3] - tip[0.0]) / 20.0, rel=1e-6)
    m4 = by[4, "fitted", 0.0]
    assert float(m4["G_Pa"]) == 1.7e6 and float(m4["chi0"]) == 3.27 and float(m4["Mr_A_per_m"]) == 35e3
    assert float(by[1, "formula", 0.0]["G_Pa"]) == pytest.approx(438.1e3, rel=1e-3)
    # the stiffer, heavier sample 4 (fit) sags less than sample 1 under its own weight
    assert float(m4["tip_uz_mm"]) > float(by[1, "formula", 0.0]["tip_uz_mm"])
    # first two bending frequencies at every field (the modal hook): near the field-free
    # Euler-Bernoulli value at 0 (this coarse P1 mesh is stiff in bending), f2 / f1 near its 6.27
    # (measured 5.59 - 6.33)
    from maepetsc.model import beam
    for s, p in ((1, "formula"), (4, "fitted")):
        r = by[s, p, 0.0]
        E = beam.plane_stress_E(float(r["G_Pa"]), 150.0)
        f_eb = beam.euler_bernoulli_Hz(E, float(r["rho"]), 0.06, 0.005, n=1)[0]
        assert abs(float(r["f1_Hz"]) / f_eb - 1) < 0.15     # measured 1.074, 1.067
        for h in (-20e3, 0.0, 20e3):
            assert 5.0 < float(by[s, p, h]["f2_Hz"]) / float(by[s, p, h]["f1_Hz"]) < 7.5
    # gravity against eq. 1 (beam_formula_mm): measured -13.9% (sample 1) and -13.1% (sample 4),
    # P1 at h_beam 1.25 mm being 11.8% too stiff and the sag 14% of L; asserted -13.5% +- 4%
    for c in st.cases:
        tip0 = float(by[c.cfg["sample"], c.cfg["params"], 0.0]["tip_uz_mm"])
        assert abs(tip0 / beam_formula_mm(c.cfg) - 1 + 0.135) < 0.04, (c.name, tip0, beam_formula_mm(c.cfg))
    # the study's load paths (each case on one rank if there are two) give what a Cantilever
    # solved directly gives (partitioned over all ranks)
    PETSc = petsc.init()
    for c, H0 in ((st.cases[0], 20e3), (st.cases[1], -20e3)):
        direct = _direct(c.cfg, [0.0, H0], PETSc, comm, modes=True)
        for h in (0.0, H0):
            r = by[c.cfg["sample"], c.cfg["params"], h]
            assert float(r["tip_uz_mm"]) == pytest.approx(direct[h][0], rel=2e-6), (c.name, h, direct)
    # every row's f1, f2 are those of a modal analysis about a directly solved state (partitioned
    # over all ranks, 6 modes, SLEPc's default Krylov space): measured 1.1e-9 at most, asserted 1e-6
    for c in st.cases:
        for sign in (1.0, -1.0):
            direct = _direct(c.cfg, [0.0, sign * 20e3], PETSc, comm, modes=True)
            for h, (_, f) in direct.items():
                r = by[c.cfg["sample"], c.cfg["params"], h]
                got = [float(r["f1_Hz"]), float(r["f2_Hz"])]
                assert got == pytest.approx(f, rel=1e-6), (c.name, h, got, f)


@pytest.mark.mpi
def test_branch_files_count_the_solver_work(small_study, comm):
    """Every branch file's ``counts`` (``solve --json``'s keys): the Newton iterations of the branch,
    rejected load steps included, each one linear solve; every triangular solve on the case's mesh
    is one of those (with reused factorizations: one per GMRES iteration more) or a tangent's; one
    modal analysis (or two, for the bending pair) per kept field. The summary sums them per case."""
    st, out, _, _ = small_study
    table = open(os.path.join(out, "summary.md")).read().split("## Solver work")[1].split("## Files")[0]
    for c in st.cases:
        total = {"jacobian_evaluations": 0, "numeric_factorization": 0, "triangular_solve": 0}
        for kind in c.branches:
            rec = layout.read_branch(out, c, kind)
            n, pts = rec["counts"], rec["points"]
            assert n["jacobian_evaluations"] >= sum(p["newton_iterations_segment"] for p in pts) > 0, (kind, n)
            # the extension model's paths reuse factorizations (docs/numerics.md): each solve at least one
            solves = sum(p["load_steps_segment"] for p in pts)
            assert solves <= n["numeric_factorization"] < n["jacobian_evaluations"], (kind, n)
            assert n["triangular_solve"] == n["jacobian_evaluations"] + n["krylov_iterations"] + n["tangent_solves"]
            assert n["tangent_solves"] >= solves
            assert len(pts) <= n["modal"]["numeric_factorization"] <= 2 * len(pts)
            assert n["modal"]["triangular_solve"] >= 4 * n["modal"]["numeric_factorization"]
            assert "two_level" not in rec                 # h_beam 1.25 mm: no coarser load path
            for k in total:
                total[k] += n[k]
        row = next(ln for ln in table.splitlines() if ln.startswith(f"| {c.name} |"))
        cells = [x.strip() for x in row.strip("|").split("|")]
        assert [int(x) for x in cells[2:5]] == list(total.values()), (row, total)


def test_solver_work_table_marks_branches_stored_without_counts(small_study, tmp_path):
    """A branch file of an older run has no ``counts``: its case's row shows — instead of a sum
    over only some of its branches."""
    import shutil

    from maepetsc.study import report

    st, out, _, _ = small_study
    copy = str(tmp_path / "out")
    shutil.copytree(os.path.join(out, "cases"), os.path.join(copy, "cases"))
    old, new = st.cases
    path = layout.branch_file(copy, old, next(iter(old.branches)))
    rec = json.load(open(path))
    del rec["counts"]
    json.dump(rec, open(path, "w"))
    rows = {ln.split("|")[1].strip(): [x.strip() for x in ln.strip("|").split("|")]
            for ln in report._work_section(st, copy) if ln.startswith("| s")}
    assert rows[old.name][2:8] == ["—"] * 6 and rows[old.name][9] != "—", rows[old.name]
    assert all(x.isdigit() for x in rows[new.name][2:8]), rows[new.name]


@pytest.mark.mpi
def test_case_files_figures_and_summary(small_study, comm):
    st, out, info, lines = small_study
    for c in st.cases:
        for h in st.H0:
            d = layout.field_dir(out, c, h)
            top = os.path.join(d, "top_surface.csv")
            with open(top) as f:
                assert f.readline().strip() == "x_mm,z_mm"
                assert len(f.readlines()) >= 61
            assert os.path.getsize(os.path.join(d, "fields.vtu")) > 10_000
    names = ["contours", "tip_vs_H0", "material_laws", "f1_vs_H0", "tuning_s1-formula", "tuning_s4-fitted",
             "strain_s4-fitted-extension_H0_-20000", "B_s4-fitted-extension_H0_-20000"]
    assert sorted(os.listdir(os.path.join(out, "figures"))) == sorted(f"{n}.{e}" for n in names for e in ("png", "pdf"))
    # in the figures' order; on 2 ranks the rank of the lighter cases drew the figures that need no
    # results table (at least the material laws; the field maps if their case had finished) early
    assert [os.path.basename(p) for p in info["figures"]] == [f"{n}.png" for n in names[:2] + names[6:] + names[2:6]]
    early = set(info["figures_early"])
    assert ("material_laws" in early and early <= {"strain", "B", "material_laws"}) if comm.size > 1 else not early
    figs = [f"{n}.png" for n in names]
    for f in figs:
        p = os.path.join(out, "figures", f)
        w, h = _png_size(p)
        assert w >= 600 and h >= 300 and os.path.getsize(p) > 30_000, (f, w, h)
    text = open(os.path.join(out, "summary.md")).read()
    for c in st.cases:
        assert f"| {c.cfg['sample']} | {c.cfg['params']} | extension |" in text
    for word in ("Wall time", "PETSc", "numba", "h_beam = 1.25", "did not converge", "qualitative findings",
                 f"air: {st.cases[0].cfg.air_domain}", "air: box (d_left, d_right, d_z) = [30.0, 30.0, 45.0] mm"):
        assert word in text, word
    assert "None mm" not in text and not any("None mm" in ln for ln in lines)
    # progress: one line per case and field, and the final table
    if comm.rank == 0:
        # every case's progress reaches rank 0, also the cases solved on other ranks
        assert sum(" kA/m: " in ln and " its" in ln for ln in info["progress"]) == 6
        assert any(ln.startswith("s4-fitted-extension ") and "n.c." not in ln for ln in lines)
        assert info["distribute"] == ("cases" if comm.size > 1 else "mesh")


@pytest.mark.mpi
def test_each_case_has_a_collection_of_its_fields(small_study, comm):
    """``cases/NAME/fields.pvd``: the case's field files in H0 order, time = H0 in A/m."""
    from tests.post.test_outputs import read_pvd

    st, out, info, lines = small_study
    if comm.rank != 0:
        return
    for c in st.cases:
        d = layout.case_dir(out, c)
        entries = read_pvd(os.path.join(d, "fields.pvd"))
        assert [t for t, _ in entries] == sorted(float(h) for h in st.H0)
        for t, f in entries:
            assert os.path.samefile(os.path.join(d, f), os.path.join(layout.field_dir(out, c, t), "fields.vtu"))


def test_early_figures_skip_a_field_map_of_an_earlier_run(small_study):
    """The figures drawn while other ranks still solve: the field maps only from a fields file
    written since the given time (a recomputed case's old file is not drawn early)."""
    st, out, _, _ = small_study
    assert [j.name for j in figures.row_free_jobs(st, out)] == ["strain", "B", "material_laws"]
    assert [j.name for j in figures.row_free_jobs(st, out, since=time.time() + 60)] == ["material_laws"]


@pytest.mark.slow   # 5-18 s: the full suite runs it (docs/testing.md, Tiers)
@pytest.mark.mpi
def test_resume_skips_and_force_recomputes(small_study, comm):
    st, out, info, _ = small_study
    stamp = os.path.getmtime(layout.field_dir(out, st.cases[0], 0.0) + "/fields.vtu")
    again = study_runner.run(st, petsc.init(), output=out)
    assert again["computed"] == [] and len(again["skipped"]) == 6
    assert os.path.getmtime(layout.field_dir(out, st.cases[0], 0.0) + "/fields.vtu") == stamp
    assert len(_rows(out)) == 6
    # results of other settings are not overwritten without force (refused before any work) ...
    spec = cfgmod.load_toml(SMALL)
    spec["cases"][1]["G"] = 1.8e6
    changed = study_spec.parse(spec)
    with pytest.raises(cfgmod.ConfigError, match=r"holds results of other settings \(s4-fitted-extension/zero"):
        study_runner.run(changed, petsc.init(), output=out)
    assert os.path.getmtime(layout.field_dir(out, st.cases[0], 0.0) + "/fields.vtu") == stamp
    # ... and force recomputes everything
    res = study_runner.run(changed, petsc.init(), output=out, force=True)
    assert len(res["computed"]) == 6 and res["skipped"] == []
    assert float([r for r in _rows(out) if r["sample"] == "4"][0]["G_Pa"]) == 1.8e6
    # a case added to the study is computed, the others are kept
    spec["cases"][1]["G"] = 1.7e6
    spec["cases"].append({"sample": 2})
    forced = study_runner.run(study_spec.parse(spec), petsc.init(), output=out, force=True)
    assert len(forced["computed"]) == 9
    spec["cases"].append({"sample": 3})
    grown = study_runner.run(study_spec.parse(spec), petsc.init(), output=out)
    assert sorted(grown["computed"]) == ["s3-formula-extension/neg", "s3-formula-extension/pos",
                                         "s3-formula-extension/zero"] and len(grown["skipped"]) == 9
    assert float([r for r in _rows(out) if r["sample"] == "4"][0]["G_Pa"]) == 1.7e6
    assert sorted({r["sample"] for r in _rows(out)}) == ["1", "2", "3", "4"]


@pytest.mark.parametrize("spec, msg", [
    ({"H0": [0.0], "cases": [{"sample": 1}], "bogus": 1}, "unknown study key 'bogus'"),
    ({"H0": [0.0], "cases": [{"sample": 5}]}, "sample = 5"),
    ({"H0": [0.0, "x"], "cases": [{"sample": 1}]}, "'x' is not a finite number"),
    ({"H0": [0.0], "cases": [{"sample": 1, "hbeam": 1.0}]}, "cases[0].hbeam: unknown case key"),
    ({"H0": [0.0], "cases": [{"sample": 1}], "solve": {"H0": 1.0}}, "solve.H0: set by the study"),
    ({"H0": [0.0], "cases": [{"sample": 1}], "solve": {"hbeam": 1.0}}, "unknown solve key solve.hbeam"),
    ({"H0": [0.0], "cases": [{"sample": 1}], "solve": {"h_beam": -1.0}}, "h_beam = -1.0"),
    ({"H0": [0.0], "cases": [{"sample": 1}], "air": ["vacuum"]}, "air = ['vacuum']"),
    ({"H0": [0.0], "cases": [{"sample": 1}, {"sample": 1, "params": "formula"}]}, "appears twice"),
    ({"H0": [0.0], "cases": [{"sample": 1, "params": "fitted"}]}, "exists for sample 4 only"),
    ({"H0": [0.0], "cases": [{"sample": 1}], "solve": {"paper": {"h_beam": -1.0}}}, "h_beam = -1.0"),
    ({"H0": [0.0], "cases": [{"sample": 1}], "solve": {"paper": {"dH0": "x"}}}, "dH0 = 'x': expected a number"),
    ({"H0": [0.0], "cases": [{"sample": 1}], "figures": {"field_case": {"sample": 4, "H0": 1.0, "z": 1}}},
     "figures.field_case"),
])
def test_schema_errors_are_one_line(spec, msg):
    with pytest.raises(cfgmod.ConfigError) as e:
        study_spec.parse(spec)
    assert msg in str(e.value) and "\n" not in str(e.value)


def test_cases_are_balanced_over_ranks():
    st = study_spec.load(str(study_spec.default_study_file()))
    assert st.distribute == "cases"
    for size in (1, 2, 3, 16):
        parts = study_schedule.assign(st.cases, size)
        names = [c.name for p in parts for c in p]
        assert sorted(names) == sorted(c.name for c in st.cases)          # each case exactly once
        order = [c.name for c in st.cases]
        for p in parts:                                                    # study order kept per rank
            assert [c.name for c in p] == [n for n in order if n in {c.name for c in p}]
        loads = [sum(study_schedule.cost_estimate(c) for c in p) for p in parts]
        assert max(loads) - min(loads) <= max(study_schedule.cost_estimate(c) for c in st.cases) + 1e-12
    with pytest.raises(cfgmod.ConfigError, match="distribute = 'ranks'"):
        study_spec.parse({"H0": [0.0], "cases": [{"sample": 1}], "distribute": "ranks"})


def test_default_study_file_is_the_paper_study():
    st = study_spec.load(str(study_spec.default_study_file()))
    assert st.output == "out/paper"
    assert st.H0 == [-40e3, -20e3, 0.0, 20e3, 40e3] and st.air == ["extension", "paper"]
    assert [c.name for c in st.cases if c.cfg["air"] == "extension"] == [
        "s1-formula-extension", "s2-formula-extension", "s3-formula-extension", "s4-formula-extension",
        "s4-fitted-extension"]
    assert all(c.cfg["A"] == 1e-5 for c in st.cases)
    # extension: the converged mesh (two-level solve); paper: its whole path on the load-path mesh
    ext = [c for c in st.cases if c.cfg["air"] == "extension"]
    assert all(c.cfg["h_beam"] == 0.5 and c.cfg["u_degree"] == 2 and c.cfg["far_field"] == "kelvin"
               and c.cfg["radius"] == 120.0 and c.cfg["path_h_beam"] == 0.5 and loadpath.two_level(c.cfg) for c in ext)
    assert all(c.cfg["h_beam"] == 0.5 and c.cfg["u_degree"] == 1 and c.cfg["box"] == [240.0, 240.0, 360.0]
               and c.cfg["far_field"] == "box" for c in st.cases if c.cfg["air"] == "paper")
    # [solve.paper] applies to the paper air model only
    paper = [c for c in st.cases if c.cfg["air"] == "paper"]
    assert paper and all(c.cfg["dH0_max"] == st.solve_air["paper"]["dH0_max"] for c in paper)
    assert all(c.cfg["dH0"] == c.cfg["dH0_max"] == cfgmod.LOAD_STEPS_EXTENSION_2D["dH0_max"] != 5000.0
               and c.cfg["gravity_steps"] == 1 for c in st.cases if c.cfg["air"] == "extension")
    assert st.cases[0].branches == {"zero": [0.0], "pos": [20e3, 40e3], "neg": [-20e3, -40e3]}


@pytest.mark.mpi
@pytest.mark.parametrize("solve", [
    {"h_beam": 0.625},                    # P1 on a finer mesh than the path's
    {"h_beam": 1.25, "u_degree": 2},      # P2 on the path's mesh (the default study's scheme)
])
def test_two_level_study_matches_direct_solves(shared_tmp, solve, comm):
    """Every row equals a direct solve: extension cases (two-level) the path on the study mesh,
    paper cases the path on their own mesh; the summary compares the paper model with the
    extension model's P1 load path on that mesh (marked *), which equals a direct P1 solve there."""
    spec = {"H0": [-20e3, 0.0], "air": ["extension", "paper"], "cases": [{"sample": 4, "params": "fitted"}],
            "distribute": "mesh",          # the other mode: each case partitioned over all ranks
            "solve": dict(solve, box=[20.0, 20.0, 30.0], path_h_beam=1.25,
                          paper={"h_beam": 1.25, "u_degree": 1, "A": 1e-4})}
    st = study_spec.parse(spec)
    PETSc = petsc.init()
    info = study_runner.run(st, PETSc, output=shared_tmp, log=lambda s: None)
    assert info["distribute"] == "mesh"
    rows = {(r["air"], float(r["H0_A_per_m"])): r for r in _rows(shared_tmp)}
    ext, paper = (next(c for c in st.cases if c.cfg["air"] == a) for a in ("extension", "paper"))
    assert loadpath.two_level(ext.cfg) and not loadpath.two_level(paper.cfg)
    path_cfg = ext.cfg | {"h_beam": ext.cfg["path_h_beam"], "u_degree": 1}
    fields = [0.0, -20e3]
    direct = {a: _direct_tips_mm(c.cfg, fields, PETSc, comm) for a, c in (("extension", ext), ("paper", paper))}
    for a in ("extension", "paper"):
        for h in fields:
            assert float(rows[(a, h)]["tip_uz_mm"]) == pytest.approx(direct[a][h], rel=2e-6), (a, h, direct)
    # solver work: the paper model's exact Newton factors at every iteration; the extension case's
    # coarse path carries the load path and Newton from its states reuses one factor per field
    for kind in paper.branches:
        n = layout.read_branch(shared_tmp, paper, kind)["counts"]
        assert n["numeric_factorization"] == n["jacobian_evaluations"] > 0 and n["krylov_iterations"] == 0, n
    for kind in ext.branches:
        rec = layout.read_branch(shared_tmp, ext, kind)
        n, coarse = rec["counts"], rec["two_level"]["coarse_path"]
        assert coarse["numeric_factorization"] >= len(rec["points"]) and coarse["wall_s"] > 0, coarse
        assert len(rec["points"]) <= n["numeric_factorization"] < n["jacobian_evaluations"], n
    path = _direct_tips_mm(path_cfg, fields, PETSc, comm)
    assert abs(path[-20e3] / direct["extension"][-20e3] - 1) > 0.01        # the P1 path mesh differs
    summary = open(os.path.join(shared_tmp, "summary.md")).read()
    table = summary.split("air model against")[1].split("Cases that did not")[0]
    for h in fields:
        line = next(ln for ln in table.splitlines() if ln.startswith(f"| s4-fitted | {h / 1e3:+g} |"))
        cells = [x.strip() for x in line.strip("|").split("|")]
        assert cells[2].endswith("*") and float(cells[2][:-1]) == pytest.approx(path[h], abs=6e-4), (line, path)
        assert float(cells[3]) == pytest.approx(direct["paper"][h], abs=6e-4), (line, direct)
        rel = (direct["paper"][h] - path[h]) / abs(path[h])
        assert float(cells[4].rstrip(" %")) == pytest.approx(100 * rel, abs=0.006), (line, rel)


def test_new_keys_at_their_defaults_keep_the_settings_hash():
    """far_field, radius, ms_law, Ms, motion_model and the general-cantilever keys enter a branch's hash only when
    set: results stored before
    these keys existed stay valid; setting them changes the hash."""
    import hashlib
    import json as json_

    from maepetsc import __version__
    from maepetsc.model import config as cfgmod
    from maepetsc.study.spec import HASHED_IF_SET, NOT_HASHED, settings_hash

    c = cfgmod.validate({"far_field": "box"})
    assert set(HASHED_IF_SET) == ({"far_field", "radius", "ms_law", "Ms", "motion_model", "field_model", "dim"}
                                  | set(cfgmod.GENERAL_KEYS) | set(cfgmod.DIM3_KEYS)
                                  | {"law", "C01", "C20", "C30", "Jm"})
    old = {k: v for k, v in c.items() if k not in NOT_HASHED and k not in HASHED_IF_SET}
    blob = json_.dumps({"cfg": old, "targets": [40000.0], "maepetsc": __version__}, sort_keys=True)
    assert settings_hash(c, [40000.0]) == hashlib.sha256(blob.encode()).hexdigest()[:16]
    k = c.replace(far_field="kelvin", radius=120.0)
    assert settings_hash(k, [40000.0]) != settings_hash(c, [40000.0])
    assert settings_hash(c.replace(far_field="kelvin", radius=60.0), [40000.0]) != settings_hash(k, [40000.0])
    assert settings_hash(c.replace(law="gent", Jm=50.0), [40000.0]) != settings_hash(c, [40000.0])
    # the default far field (kelvin, R = 2L) is not mistaken for results of the old default box
    assert settings_hash(cfgmod.validate({}), [40000.0]) == settings_hash(k, [40000.0])
    assert settings_hash(c.replace(ms_law="froehlich"), [40000.0]) != settings_hash(c, [40000.0])
    assert settings_hash(c.replace(motion_model="neo-hookean"), [40000.0]) != settings_hash(c, [40000.0])


ONE_CASE = """title = "one case, two fields"
H0 = [0.0, 20e3]
air = ["extension"]
cases = [{ sample = 4, params = "fitted" }]

[solve]
h_beam = 1.25
box = [30.0, 30.0, 45.0]
"""


@serial_only
def test_study_with_a_rank_without_cases_exits(tmp_path):
    """Cases distributed over 2 ranks with one case to compute: the rank without a case ends too.
    slepc4py initialised only on the rank whose case computes modes left that rank waiting at the
    exit in a collective clean-up the other rank never joined (the run hung after its last line).
    The same with the study resumed: one case up to date, one recomputed."""
    f = tmp_path / "one.toml"
    f.write_text(ONE_CASE)
    out = tmp_path / "out"
    p, _ = run_cli(["study", str(f), "-o", str(out)], n=2, timeout=120)
    assert p.returncode == 0, p.stdout[-2000:] + p.stderr[-2000:]
    assert "cases distributed over 2 ranks" in p.stdout and "2 branch(es) computed" in p.stdout
    two = tmp_path / "two.toml"
    two.write_text(ONE_CASE.replace('cases = [{ sample = 4, params = "fitted" }]',
                                    'cases = [{ sample = 4, params = "fitted" }, { sample = 1, params = "formula" }]'))
    p, _ = run_cli(["study", str(two), "-o", str(out)], n=2, timeout=120)
    assert p.returncode == 0, p.stdout[-2000:] + p.stderr[-2000:]
    assert "2 branch(es) computed, 2 up to date" in p.stdout, p.stdout[-2000:]

