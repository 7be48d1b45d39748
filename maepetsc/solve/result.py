"""The result of one solve, frozen, SI/mm: the schema of ``solve --json`` lives here (:meth:`SolveResult.to_json`).

A :class:`SolveResult` is what the command line prints and writes, what the Python API returns
and what a study records of a case at one field; :class:`Solution` adds the live case and its
gathered state for the field files and the modal analysis.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field, replace


@dataclass(frozen=True)
class SolveResult:
    """One converged state of a case and how it was reached.

    State (mm, J/m): ``tip_ux_mm``, ``tip_uz_mm`` (the tip mid point (L, 0); None without one),
    ``top_surface_mm`` (``[[x, z], ...]`` of the deformed top face), ``energy_J_per_m``, ``min_J2``
    (smallest det F), ``state_extra`` (3D: ``energy_J``, ``width_profile``; rigid: body means).
    Run: ``H0_A_per_m``, ``dofs``, ``ranks``, ``load_steps`` and ``newton_iterations`` on the case's
    mesh, ``air``, ``params`` (the material and mesh settings, SI), ``region_materials``, ``mesh``
    (file and hash, or generation settings), ``versions``, ``timings_s`` (phases), ``counts`` (solver
    work), ``mumps`` (MUMPS statistics), ``peak_rss_MB_per_rank``, ``threads_per_rank``,
    ``residual_history``, ``coarse_path_overlapped_with_mesh``; ``settings``: the validated keys;
    ``analyses``: the JSON of analyses about this state (modes, ring-down), merged into :meth:`to_json`.
    """

    tip_ux_mm: float | None
    tip_uz_mm: float | None
    top_surface_mm: list | None
    energy_J_per_m: float
    min_J2: float
    H0_A_per_m: float
    dofs: int
    ranks: int
    load_steps: int
    newton_iterations: int
    air: str
    params: dict
    region_materials: list | None = None
    mesh: dict = field(default_factory=dict)
    versions: dict = field(default_factory=dict)
    timings_s: dict = field(default_factory=dict)
    coarse_path_overlapped_with_mesh: bool = False
    counts: dict = field(default_factory=dict)
    mumps: dict | None = None
    peak_rss_MB_per_rank: list = field(default_factory=list)
    threads_per_rank: list = field(default_factory=list)
    residual_history: list = field(default_factory=list)
    state_extra: dict = field(default_factory=dict)
    settings: dict = field(default_factory=dict)
    analyses: dict = field(default_factory=dict)

    @property
    def tip_angle_deg(self) -> float | None:
        """Slope angle of the deformed top surface at the free end (degrees from +x towards +z)."""
        top = self.top_surface_mm
        if not top or len(top) < 2:
            return None
        return math.degrees(math.atan2(top[-1][1] - top[-2][1], top[-1][0] - top[-2][0]))

    def replace(self, **changes) -> "SolveResult":
        """A copy with ``changes`` (e.g. the output time, an analysis)."""
        return replace(self, **changes)

    def with_analysis(self, data: dict, timings_s: dict | None = None) -> "SolveResult":
        """A copy with an analysis' JSON keys (``modes``, ``ringdown``, ...) and its timings added."""
        return replace(self, analyses={**self.analyses, **data},
                       timings_s={**self.timings_s, **(timings_s or {})})

    def to_json(self) -> dict:
        """The keys of ``solve --json`` (SI/mm), in their order."""
        out = {"tip_ux_mm": self.tip_ux_mm, "tip_uz_mm": self.tip_uz_mm, "tip_angle_deg": self.tip_angle_deg,
               "top_surface_mm": self.top_surface_mm,
               "energy_J_per_m": self.energy_J_per_m, "min_J2": self.min_J2, **self.state_extra,
               "H0_A_per_m": self.H0_A_per_m, "dofs": self.dofs, "ranks": self.ranks, "load_steps": self.load_steps,
               "newton_iterations": self.newton_iterations, "air": self.air, "params": self.params,
               "region_materials": self.region_materials, "mesh": self.mesh, "versions": self.versions,
               "timings_s": self.timings_s, "coarse_path_overlapped_with_mesh": self.coarse_path_overlapped_with_mesh,
               "counts": self.counts, "mumps": self.mumps, "peak_rss_MB_per_rank": self.peak_rss_MB_per_rank,
               "threads_per_rank": self.threads_per_rank, "residual_history": self.residual_history}
        out.update(self.analyses)
        if self.settings:
            out["settings"] = self.settings
        return out


@dataclass
class Solution:
    """A solve's frozen :class:`SolveResult` with the live case (a
    :class:`~maepetsc.solve.problem.Cantilever` at the final state) and its gathered dofs ``raw``
    (dimensionless, raw order), for field files and analyses about the state."""
    result: SolveResult
    case: object
    raw: object
