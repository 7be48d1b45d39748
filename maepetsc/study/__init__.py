"""Studies of many cases: the study runner, its figures and report, convergence studies."""
