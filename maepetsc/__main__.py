import gc
import sys

from maepetsc.cli.parser import main

rc = main()
# The process ends here. Frozen, the objects it holds (numba's type system, numpy, PETSc's
# wrappers) are skipped by the collections of the interpreter's exit: 0.07 s less per process
# (docs/performance.md, start-up and exit).
gc.freeze()
sys.exit(rc)
