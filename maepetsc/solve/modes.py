"""Modal analysis about a converged equilibrium: natural frequencies, mode shapes, quality factors.

The tangent J = dR/dX of the equilibrium X* (the Newton Jacobian, with every load of the
state) and the beam's consistent mass M (:meth:`maepetsc.fem.assembly.Assembler.mass_values`:
unit density in the beam; the air, the potential and the mesh motion are massless and follow
quasi-statically) give, in the units of :mod:`maepetsc.model.units`,

    J phi = omega^2 M phi                                     (undamped, SLEPc EPS)
    (lambda^2 M + lambda C + J) phi = 0,  C = tau K_el          (Kelvin-Voigt, SLEPc PEP)

with K_el the beam's elastic tangent (:meth:`Assembler.elastic_values`) and tau = eta/G.
M is singular (its rank is the number of free beam displacement dofs, :func:`mass_rank`):
the massless rows are algebraic and the pencil has infinite eigenvalues. Shift-and-invert
about a target near 0 maps them to theta = 1/(lambda - target) = 0, the far end of the
spectrum the Krylov solver looks for, so they never enter the wanted set; the residual of
every pair is computed here on all rows (docs/modes.md). The paper air model's J is
symmetric (GHEP, MUMPS LDL^T), the extension model's is not (PGNHEP, LU): eigenvalues may
then be complex, and any with |Im|/|lambda| above ``IMAG_REL_TOL`` is reported as such.

SLEPc options pass through: ``-eps_*`` / ``-st_*`` for the undamped problem (e.g.
``-eps_target``, ``-eps_tol``, ``-st_ksp_type``, ``-st_mat_mumps_icntl_14``), ``-pep_*``
(and the PEP's ``-pep_st_*``) for the damped one.
"""
from __future__ import annotations

import contextlib
import math
import time
from dataclasses import dataclass, field

import numpy as np

from maepetsc.model import units
from maepetsc.solve import quantities
from maepetsc.solve import perf
from maepetsc.solve import petsc
from maepetsc.solve.mumps import mumps_defaults

DEFAULT_N_MODES = 6
IMAG_REL_TOL = 1e-8
EIGEN_TOL = 1e-10          # SLEPc's relative convergence tolerance (-eps_tol / -pep_tol override)
CLASSIFY_BINS = 40         # cross-sections along the beam for the mode classification


class ModalError(RuntimeError):
    """The eigen-solver did not deliver the requested modes (raised on every rank alike)."""


@dataclass
class Eigen:
    """One eigenpair (dimensionless): ``value`` omega_bar^2 (EPS) or lambda_bar (PEP), the
    real and imaginary parts of the vector (PETSc Vecs) and the relative residual."""
    value: complex
    vr: object
    vi: object
    residual: float
    error_estimate: float


@dataclass(frozen=True)
class Mode:
    """One mode in SI: ``f_Hz`` from the real part of omega^2 (negative: a divergent, unstable
    direction), ``kind`` ('bending 1', 'axial 1', ...: :func:`label`; ``motion`` its fractions), ``imag_rel`` = |Im omega^2| / |omega^2|,
    ``residual`` = ||J phi - omega^2 M phi|| / ||J phi||; damped: the PEP's frequency
    ``f_damped_Hz`` = |Im lambda| / 2 pi, ``Q`` = |lambda| / (2 |Re lambda|), its residual."""
    omega2: complex
    f_Hz: float
    kind: str
    imag_rel: float
    residual: float
    shape: np.ndarray = field(repr=False)     # raw dofs (every rank): max beam |u| = 1
    f_damped_Hz: float | None = None
    Q: float | None = None
    residual_damped: float | None = None
    motion: dict | None = None                # the kinetic-energy fractions of :class:`Motion`

    @property
    def complex(self) -> bool:
        return self.imag_rel > IMAG_REL_TOL

    def to_json(self) -> dict:
        return {"f_Hz": self.f_Hz, "kind": self.kind, "imag_rel": self.imag_rel, "residual": self.residual,
                "complex": self.complex, "omega2_re": self.omega2.real, "omega2_im": self.omega2.imag,
                "f_damped_Hz": self.f_damped_Hz, "Q": self.Q, "residual_damped": self.residual_damped,
                "motion": self.motion}


@dataclass
class ModalResult:
    modes: list
    problem_type: str
    eta_Pa_s: float
    time_unit_s: float
    mass_rank: int
    info: dict
    timings_s: dict

    def to_json(self) -> dict:
        damped = self.eta_Pa_s > 0
        return {"frequencies_Hz": [m.f_Hz for m in self.modes],
                "quality_factors": [m.Q for m in self.modes] if damped else None,
                "modes": [m.to_json() for m in self.modes],
                "modal": {"n_modes": len(self.modes), "eta_Pa_s": self.eta_Pa_s,
                          "problem_type": self.problem_type, "time_unit_s": self.time_unit_s,
                          "mass_rank": self.mass_rank, **self.info}}


def mass_rank(spaces, mesh) -> int:
    """Rank of M: the free displacement dofs of beam cells (the most modes a mesh can give)."""
    nu = spaces.n_u_cell
    d = np.unique(spaces.cell_dofs[np.asarray(mesh.region) == 0][:, :nu])
    return int(np.count_nonzero(~spaces.fixed[d]))


@contextlib.contextmanager
def _mumps_defaults(PETSc, prefix: str, n_ranks: int, symmetric: bool, dim: int):
    """The project's MUMPS defaults under ``prefix`` while the block runs, never over a user's."""
    opts = PETSc.Options()
    mine = {prefix + k: v for k, v in mumps_defaults(n_ranks, symmetric, dim).items() if not opts.hasName(prefix + k)}
    for k, v in mine.items():
        opts[k] = v
    try:
        yield
    finally:
        for k in mine:
            opts.delValue(k)


class ModalProblem:
    """J, M (and C = tau K_el) of one state on an assembler; the eigen-solves on them.

    Args:
        asm: the :class:`maepetsc.fem.assembly.Assembler` (its load set to the state's).
        X: the state (PETSc Vec).
        J: the assembler's Jacobian matrix (:meth:`Assembler.create_mat`); overwritten with J(X).
        symmetric: J symmetric (paper air model): GHEP and LDL^T; else PGNHEP and LU.
        tau: dimensionless Kelvin-Voigt relaxation time (0: no damping matrix).
        ksp: a direct solver for J (e.g. the Newton solver's, with MUMPS' analysis of J's
            pattern done), or None: a new one with the options prefix ``st_``.
        assembled: J's values are J(X) already (the Newton solver's last evaluation was at X).
    """

    def __init__(self, asm, X, J, symmetric: bool, SLEPc, tau: float = 0.0, ksp=None, assembled=False):
        self.asm, self.X, self.J, self.symmetric, self.SLEPc = asm, X, J, symmetric, SLEPc
        self.PETSc = asm.PETSc
        self.timings = {}
        t = time.perf_counter()
        if assembled:
            J.assemble()               # the values are J(X) already; a new matrix state all the same
        else:
            asm.jacobian(X, J)
        self.timings["jacobian_s"] = time.perf_counter() - t
        t = time.perf_counter()
        self._mvals = asm.mass_values()
        # M and C are nonzero in the beam's u-u entries only: matrices of those entries, so that
        # SLEPc's products with M (the B-inner products, every shift-and-invert) cost little
        self.M = asm.create_beam_u_mat(self._mvals)
        self.M.assemble()
        self.C = None
        if tau > 0.0:
            self._cvals = asm.elastic_values(X) * tau
            self.C = asm.create_beam_u_mat(self._cvals)
            self.C.assemble()
        self.timings["mass_s"] = time.perf_counter() - t
        self._work = [asm.create_vec() for _ in range(4)]
        # One linear solver for every shift-and-invert: with the target 0 the operator is J
        # itself, factored once for the undamped and the damped problem. Given the Newton
        # solver's KSP, its MUMPS analysis of J's pattern is reused too (numeric factorization only).
        self.own_ksp = ksp is None
        if ksp is None:
            PETSc = self.PETSc
            ksp = PETSc.KSP().create(comm=asm.comm)
            ksp.setOptionsPrefix("st_")
            ksp.setType("preonly")
            pc = ksp.getPC()
            pc.setType("cholesky" if symmetric else "lu")
            pc.setFactorSolverType("mumps")
            ksp.setFromOptions()
        self.ksp = ksp
        self._solvers = []

    # -- residuals ---------------------------------------------------------------------------
    def residual(self, coeffs, mats, vr, vi) -> float:
        """||sum_k c_k A_k x|| / sum_k |c_k| ||A_k x|| for x = vr + i vi, complex c_k."""
        sr, si, yr, yi = self._work
        sr.set(0.0)
        si.set(0.0)
        den = 0.0
        real = vi.norm(self.PETSc.NormType.INFINITY) == 0.0    # a real vector: A vi = 0, no product
        yi.set(0.0)
        for c, A in zip(coeffs, mats):
            A.mult(vr, yr)
            if not real:
                A.mult(vi, yi)
            sr.axpy(c.real, yr)
            sr.axpy(-c.imag, yi)
            si.axpy(c.real, yi)
            si.axpy(c.imag, yr)
            den += abs(c) * math.hypot(yr.norm(), yi.norm())
        num = math.hypot(sr.norm(), si.norm())
        return num / den if den > 0 else num

    # -- solvers -----------------------------------------------------------------------------
    def _configure_st(self, st):
        """Shift-and-invert on the one factorization of this problem (:attr:`ksp`)."""
        st.setType("sinvert")
        st.setMatStructure(self.PETSc.Mat.Structure.SUBSET_NONZERO_PATTERN)   # M's, C's within J's
        st.setKSP(self.ksp)

    def _solve(self, solver, which, target: float) -> float:
        """Target, tolerance and shift-and-invert of an EPS or a PEP, the options database, the
        solve (with the project's MUMPS defaults); the solver is kept until :meth:`destroy`.
        Returns the seconds taken by the solve."""
        solver.setTarget(target)
        solver.setWhichEigenpairs(which.TARGET_MAGNITUDE)
        solver.setTolerances(tol=EIGEN_TOL)
        self._configure_st(solver.getST())
        solver.setFromOptions()
        self._solvers.append(solver)
        t = time.perf_counter()
        with _mumps_defaults(self.PETSc, self.ksp.getOptionsPrefix() or "", self.asm.comm.size, self.symmetric, self.asm.dim):
            solver.solve()
        return time.perf_counter() - t

    def undamped(self, n: int, target: float = 0.0, ncv: int | None = None) -> tuple[list, dict]:
        """The ``n`` eigenpairs of J phi = omega^2 M phi nearest ``target`` (-eps_target
        overrides), sorted by the real part; ``(pairs, info)``. ``ncv``: Krylov subspace size
        (default SLEPc's, max(2n, n + 15); -eps_ncv overrides)."""
        SLEPc, PETSc = self.SLEPc, self.PETSc
        eps = SLEPc.EPS().create(comm=self.asm.comm)
        eps.setOperators(self.J, self.M)
        E = SLEPc.EPS
        eps.setProblemType(E.ProblemType.GHEP if self.symmetric else E.ProblemType.PGNHEP)
        eps.setDimensions(nev=n, ncv=ncv if ncv is not None else PETSc.DECIDE)
        self.timings["eigen_solve_s"] = self._solve(eps, E.Which, target)
        nconv = eps.getConverged()
        info = {"solver": eps.getType(), "converged": nconv, "iterations": eps.getIterationNumber(),
                "target": complex(eps.getTarget()).real, "tol": eps.getTolerances()[0],
                "ncv": eps.getDimensions()[1]}
        values = [complex(eps.getEigenvalue(i)) for i in range(nconv)]
        pairs = []
        for i in sorted(range(nconv), key=lambda i: (values[i].real, values[i].imag))[:n]:
            vr, vi = self.asm.create_vec(), self.asm.create_vec()
            lam = complex(eps.getEigenpair(i, vr, vi))
            res = self.residual([1.0 + 0j, -lam], [self.J, self.M], vr, vi)
            pairs.append(Eigen(lam, vr, vi, res, eps.getErrorEstimate(i)))
        return pairs, info

    def damped(self, omega2: list, target: float = 0.0) -> tuple[list, dict]:
        """For each undamped eigenvalue in ``omega2``, the eigenpair of (lambda^2 M + lambda C + J)
        x = 0 with Im lambda >= 0 whose |lambda|^2 is nearest it (equal for C = tau J), or None;
        ``2 len(omega2)`` eigenvalues nearest ``target`` are computed (conjugate pairs)."""
        assert self.C is not None, "no damping matrix (tau = 0)"
        SLEPc = self.SLEPc
        pep = SLEPc.PEP().create(comm=self.asm.comm)
        pep.setOperators([self.J, self.C, self.M])
        pep.setProblemType(SLEPc.PEP.ProblemType.GENERAL)
        pep.setDimensions(nev=2 * len(omega2))
        self.timings["damped_solve_s"] = self._solve(pep, SLEPc.PEP.Which, target)
        nconv = pep.getConverged()
        info = {"solver": pep.getType(), "converged": nconv, "iterations": pep.getIterationNumber()}
        values = [complex(pep.getEigenpair(i)) for i in range(nconv)]
        upper = [i for i in range(nconv) if values[i].imag >= 0]
        pairs = []
        for w2 in omega2:
            if not upper:
                pairs.append(None)
                continue
            i = min(upper, key=lambda i: abs(abs(values[i]) ** 2 - w2.real))
            vr, vi = self.asm.create_vec(), self.asm.create_vec()
            lam = complex(pep.getEigenpair(i, vr, vi))
            res = self.residual([1.0 + 0j, lam, lam * lam], [self.J, self.C, self.M], vr, vi)
            pairs.append(Eigen(lam, vr, vi, res, pep.getErrorEstimate(i)))
        return pairs, info

    def destroy(self):
        # detach the shared KSP first: destroying an ST resets its KSP, which would throw away the
        # Newton solver's MUMPS analysis (the next Newton solve would redo it)
        for e in self._solvers:
            dummy = self.PETSc.KSP().create(comm=self.asm.comm)
            e.getST().setKSP(dummy)
            dummy.destroy()
            e.destroy()
        if self.own_ksp:
            self.ksp.destroy()
        for v in self._work:
            v.destroy()
        self.M.destroy()
        if self.C is not None:
            self.C.destroy()


def check_n_modes(n_modes: int, rank: int) -> None:
    """ValueError unless 1 <= n_modes <= rank (the modes the mesh can give)."""
    if not isinstance(n_modes, int) or isinstance(n_modes, bool) or n_modes < 1:
        raise ValueError(f"n_modes = {n_modes!r}: must be an integer >= 1")
    if n_modes > rank:
        raise ValueError(f"n_modes = {n_modes}: the mesh's beam has only {rank} free displacement dofs "
                         f"(at most {rank} modes)")


def modal_analysis(case, n_modes: int = DEFAULT_N_MODES, eta_Pa_s: float = 0.0, log=None, X=None,
                   ncv: int | None = None) -> ModalResult:
    """Modes of the converged state ``X`` (default ``case.X``) of a
    :class:`maepetsc.solve.problem.Cantilever` at its current load (collective). Raises
    ValueError for bad ``n_modes``/``eta_Pa_s``, ModalError if SLEPc does not converge the
    requested pairs."""
    log = log or (lambda s: None)
    if case.cfg.rigid:
        raise ValueError("rigid = true: the body does not deform, it has no modes")
    if eta_Pa_s < 0 or not math.isfinite(eta_Pa_s):
        raise ValueError(f"eta = {eta_Pa_s!r} Pa s: must be >= 0")
    rank = mass_rank(case.spaces, case.mesh)
    check_n_modes(n_modes, rank)

    SLEPc = petsc.init_slepc()
    perf.begin(case.PETSc)
    t0 = time.perf_counter()
    m = case.material
    t_unit = units.time_unit_s(case.scales, m["rho"])
    tau = units.relaxation_time(case.scales, m["rho"], eta_Pa_s)
    # the Newton solver's LU/LDL^T (MUMPS' analysis of J's pattern reused) unless the user
    # configures the eigen-solver's own (-st_ksp_*, -st_pc_*, -st_mat_*); its factor is of the
    # solver's matrix P (J itself unless factorizations are reused), solved without a Krylov method
    own = any(k.startswith(("st_ksp_", "st_pc_", "st_mat_")) for k in case.PETSc.Options().getAll())
    with case.solver.factor_only(shared=not own):
        with perf.stage(case.PETSc, perf.MODAL_STAGE) as stage:
            X = case.X if X is None else X
            prob = ModalProblem(case.asm, X, case.solver.P, case.solver.symmetric, SLEPc, tau=tau,
                                ksp=None if own else case.solver.snes.getKSP(),
                                assembled=case.solver.jacobian_current_at(X))
            case.solver.jacobian_overwritten()
            pairs, info = prob.undamped(n_modes, ncv=ncv)
            if len(pairs) < n_modes:
                prob.destroy()
                raise ModalError(f"SLEPc converged {len(pairs)} of {n_modes} eigenpairs "
                                 f"({info['iterations']} iterations; see -eps_max_it, -eps_ncv)")
            pairs = pairs[:n_modes]
            damped = None
            if tau > 0:
                damped, dinfo = prob.damped([p.value for p in pairs])
                info["damped"] = dinfo
        ev = perf.events(case.PETSc, case.mpi, stage.id)
        raw_eq = quantities.gather_raw(case, X)
        modes = []
        for k, p in enumerate(pairs):
            shape = normalised_shape(case, quantities.gather_raw(case, p.vr))
            lam = p.value
            f = float(np.sign(lam.real) * units.frequency_Hz(case.scales, m["rho"], math.sqrt(abs(lam.real))))
            extra = {}
            if damped is not None:
                d = damped[k]
                if d is not None:
                    mu = d.value
                    extra = {"f_damped_Hz": float(units.frequency_Hz(case.scales, m["rho"], abs(mu.imag))),
                             "Q": float(abs(mu) / (2.0 * abs(mu.real))) if mu.real != 0 else math.inf,
                             "residual_damped": d.residual}
            mo = motion(case, raw_eq, shape)
            modes.append(Mode(omega2=lam, f_Hz=f, kind=label(mo), imag_rel=_imag_rel(lam), residual=p.residual,
                              shape=shape, motion={"axial": mo.axial, "transverse": mo.transverse,
                                                   "lateral": mo.lateral}, **extra))
            if modes[-1].complex:
                log(f"mode {k + 1}: complex eigenvalue omega^2 = {lam.real:.6e} {lam.imag:+.3e}i "
                    f"(|Im|/|omega^2| = {modes[-1].imag_rel:.2e})")
        for p in pairs + [d for d in damped or [] if d is not None]:
            p.vr.destroy()
            p.vi.destroy()
        tm = dict(prob.timings)
        prob.destroy()
    tm["modes_s"] = time.perf_counter() - t0
    for phase in ("symbolic_factorization", "numeric_factorization", "triangular_solve"):
        both = [ev[phase]] + ([ev["cholesky_" + phase]] if "cholesky_" + phase in ev else [])
        tm[phase + "_s"] = sum(e["time_s"] for e in both)
        info[phase + "s"] = sum(e["count"] for e in both)
    info["factorization_reused_from_newton"] = not own
    return ModalResult(modes=modes, problem_type="GHEP" if case.solver.symmetric else "PGNHEP",
                       eta_Pa_s=float(eta_Pa_s), time_unit_s=t_unit, mass_rank=rank, info=info, timings_s=tm)


def bending_frequencies(case, X=None, n: int = 2) -> tuple[list, float]:
    """The first ``n`` bending frequencies (Hz) of the converged state (collective) and the time
    taken; None where a mode is missing (fewer bending modes among the lowest n + 1, or no SLEPc).
    The hook of the studies (columns f1_Hz, f2_Hz)."""
    t = time.perf_counter()
    f = []
    for k in (n, n + 2):              # the lowest n are the bending modes but in odd cases
        try:
            # a small Krylov space: half the triangular solves of SLEPc's default (measured,
            # sample 4 fitted, P2 at h_beam 0.5 mm, n = 2: 11 instead of 24, the same frequencies)
            r = modal_analysis(case, min(k, mass_rank(case.spaces, case.mesh)), X=X, ncv=4 * k)
        except (ModalError, RuntimeError):
            break
        f = [m.f_Hz for m in r.modes if m.kind.startswith("bending ")][:n]
        if len(f) == n:
            break
    return f + [None] * (n - len(f)), time.perf_counter() - t


def _imag_rel(z: complex) -> float:
    return abs(z.imag) / abs(z) if z != 0 else 0.0


def vertex_displacements(case, raw) -> np.ndarray:
    """(n_vertices, dim) vertex displacements of a raw dof vector (2D: x, z; 3D: x, y, z)."""
    nv, d = case.spaces.n_vertices, case.spaces.dim
    return raw[:d * nv].reshape(nv, d)


def normalised_shape(case, raw) -> np.ndarray:
    """The raw mode scaled to a largest beam-vertex displacement of 1, its largest displacement
    component positive (a mode's sign and size are arbitrary)."""
    u = vertex_displacements(case, raw)[case.spaces.beam_vertex]
    mag = np.linalg.norm(u, axis=1)
    i = int(np.argmax(mag))
    if mag[i] == 0:
        return raw
    c = int(np.argmax(np.abs(u[i])))
    return raw * (np.sign(u[i, c]) / mag[i])


def _lumped_beam_mass(mesh) -> np.ndarray:
    """(n_vertices,) each vertex's share of the beam's cell areas (2D) or volumes (3D): the
    lumped mass of the uniform beam, zero off the beam."""
    cells = np.asarray(mesh.cells)[np.asarray(mesh.region) == 0]
    P = mesh.points[:mesh.n_vertices]
    e = P[cells[:, 1:]] - P[cells[:, :1]]
    size = np.abs(np.linalg.det(e)) if e.shape[1] == e.shape[2] else np.zeros(len(cells))
    w = np.zeros(len(P))
    np.add.at(w, cells.ravel(), np.repeat(size / cells.shape[1], cells.shape[1]))
    return w


@dataclass(frozen=True)
class Motion:
    """How a mode moves the beam about the deformed centre line (lumped-mass weighted, i.e. its
    kinetic energy): ``axial``, ``transverse`` (in the (x, z) plane, normal to the line) and
    ``lateral`` (y, 3D) fractions, summing to 1; ``section_axial`` / ``section_transverse``: the
    section means of the two along the beam (``n_bins`` cross-sections), whose sign changes give
    the order."""
    axial: float
    transverse: float
    lateral: float
    section_axial: np.ndarray
    section_transverse: np.ndarray


def motion(case, raw_eq, shape, n_bins: int = CLASSIFY_BINS) -> Motion:
    """The :class:`Motion` of the mode ``shape`` (raw dofs) about the equilibrium ``raw_eq``:
    every beam vertex's displacement split along the tangent of the deformed centre line at its
    cross-section (axial), the in-plane normal (transverse) and y (lateral, 3D)."""
    bv = np.flatnonzero(case.spaces.beam_vertex)
    P = case.mesh.points[bv] / case.scales.ell_m
    ueq = vertex_displacements(case, raw_eq)[bv]
    phi = vertex_displacements(case, shape)[bv]
    w = _lumped_beam_mass(case.mesh)[bv]
    x = P[:, 0]
    edges = np.linspace(x.min(), x.max(), n_bins + 1)
    b = np.clip(np.searchsorted(edges, x, side="right") - 1, 0, n_bins - 1)
    cnt = np.bincount(b, minlength=n_bins)
    keep = cnt > 0

    def mean(v):
        return np.bincount(b, weights=v, minlength=n_bins)[keep] / cnt[keep]

    cx, cz = mean(P[:, 0] + ueq[:, 0]), mean(P[:, -1] + ueq[:, -1])
    tx, tz = np.gradient(cx), np.gradient(cz)
    tn = np.hypot(tx, tz)
    tx, tz = tx / tn, tz / tn
    row = np.cumsum(keep) - 1                      # bin -> its row among the kept ones
    vx, vz = tx[row[b]], tz[row[b]]
    ax = phi[:, 0] * vx + phi[:, -1] * vz
    tr = -phi[:, 0] * vz + phi[:, -1] * vx
    la = phi[:, 1] if phi.shape[1] == 3 else np.zeros_like(ax)
    e = np.array([np.sum(w * ax ** 2), np.sum(w * tr ** 2), np.sum(w * la ** 2)])
    e = e / e.sum() if e.sum() > 0 else e
    return Motion(*map(float, e), section_axial=mean(ax), section_transverse=mean(tr))


def section_means(case, raw_eq, shape, n_bins: int = CLASSIFY_BINS):
    """Along the beam (reference x in ``n_bins`` cross-sections): the mode's section-mean
    displacement along the deformed centre line's tangent (axial) and in-plane normal
    (transverse), each (n_bins,), from the beam vertices."""
    m = motion(case, raw_eq, shape, n_bins)
    return m.section_axial, m.section_transverse


def label(m: Motion) -> str:
    """'bending k', 'axial k' or 'lateral k' (3D): the largest of the three fractions of the
    :class:`Motion`, k = 1 + the sign changes of its section mean along the beam (lateral:
    of the transverse one)."""
    name = max((("axial", m.axial), ("bending", m.transverse), ("lateral", m.lateral)), key=lambda p: p[1])[0]
    v = m.section_axial if name == "axial" else m.section_transverse
    s = np.sign(v[np.abs(v) > 0.02 * np.abs(v).max()]) if np.abs(v).max() > 0 else np.ones(1)
    return f"{name} {1 + int(np.count_nonzero(s[1:] != s[:-1]))}"


def classify(case, raw_eq, shape) -> str:
    """The :func:`label` of the mode ``shape``'s :func:`motion` about ``raw_eq``."""
    return label(motion(case, raw_eq, shape))
