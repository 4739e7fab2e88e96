import os
import sys

# One BLAS thread unless the user asks for more, set before numpy loads: tpsopt's matrices are small
# (a state of at most 15 unknowns, the FEM's banded 240), so more threads only spin (a command's
# start-up took 0.1 s more CPU with two) and parallel work goes to processes (sweep, explore).
for _variable in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_variable, "1")

from tpsopt.cli import main  # noqa: E402

sys.exit(main())
