"""Studies of many cases: a study file (spec), its cases shared over the ranks (schedule) and solved
(execute), their results collected (collect), run and resumed (runner); figures, report, convergence studies."""
