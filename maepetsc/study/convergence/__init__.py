"""Scripted convergence studies: mesh refinement, air-box size and the air model.

``python -m maepetsc convergence FILE.toml`` (see ``runs/convergence.toml``). For every
series and every field H0 it solves the case at each level and reports, for tip_uz, tip_ux
and the energy, the values, the differences between levels, the observed order, a
Richardson-extrapolated value with its error estimate, a CSV, a markdown report and
log-log plots of the error against dofs and h. Converged states are reused across levels
(interpolated onto the next mesh, then one Newton solve at the target load), so a study
costs little more than its finest solves; the paper air model is always followed along the
full load path, because where that path stops is one of the results.

``[mesh] u_degree = [1, 2]`` runs one mesh series per displacement degree (``mesh_p1``,
``mesh_p2``; per-degree element sizes ``h_beam_p1``/``h_beam_p2``, else ``h_beam``) and
compares them (:func:`compare`): the tip u_z error of every level against one common
reference per field (the Richardson extrapolation of the finest three P1 levels, or
``[mesh] reference``) and against the series' own extrapolation, against dofs and the
level's wall time, and the cost of reaching 0.5 % and 0.1 % (``degree_comparison.csv``,
``degree_costs.csv``, ``degree_comparison.png``, a section of ``report.md``).

Modules: ``spec`` (the file's schema and the levels), ``run`` (solving, analysis, comparison),
``report`` (tables), ``plots`` (figures).
"""
from maepetsc.study.convergence.run import compare, cost, run
from maepetsc.study.convergence.spec import WORK_COLUMNS, level_config, load

__all__ = ["WORK_COLUMNS", "compare", "cost", "level_config", "load", "run"]
