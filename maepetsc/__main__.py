import gc
import sys

from maepetsc.cli import startup

startup.pause()             # until the CLI has imported and loaded what it needs (cli/startup.py)

from maepetsc.cli.parser import main  # noqa: E402 - after the collector is paused

rc = main()
# The process ends here. Frozen, the objects it holds (numba's type system, numpy, PETSc's
# wrappers) are skipped by the collections of the interpreter's exit: 0.07 s less per process
# (docs/performance.md, start-up and exit).
gc.freeze()
sys.exit(rc)
