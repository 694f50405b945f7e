"""Helpers of ``benchmarks/nmpc_speed.py`` (not part of the ``sailnmpc`` package).

Modules
-------
common
    Problem data, the closed-loop cost, the per-row result, the parameter vector and the two
    controllers that replace the package's NMPC in the loop (a solver client, naive Opti).
worker
    Both ends of the worker subprocess protocol (``python -m nmpc_bench KIND``) and the
    in-process client with the same interface.
dompc_worker
    The do-mpc comparison point: its solver and the client factory.
acados_worker
    The acados comparison point: its solver and the client factory.

Only numpy and the standard library are imported at module level, so that every module also
loads in a foreign interpreter (a worker) that has only numpy and casadi.
"""
