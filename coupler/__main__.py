import os
import sys

from .interrupts import record_early

record_early()      # a Ctrl-C during the imports below is not lost (coupler/interrupts.py)

# the coupler's own dense work is small; multi-threaded BLAS would only contend with the
# participants for cores (set before numpy is imported; an explicit setting wins)
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("OMP_NUM_THREADS", "1")

from .cli import main  # noqa: E402

sys.exit(main())
