"""``python -m nmpc_bench dompc|acados``: run a solver worker (see :mod:`nmpc_bench.worker`)."""

from .worker import main

main()
