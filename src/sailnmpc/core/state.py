"""State layouts (spec section 1.1): the 10-entry simulation state and the 8-entry controller
state of the paper (Section 3.2), written once.

Simulation state::

    [u, v, p, r, phi, psi, x, y, delta_s, delta_r]

in m/s, m/s, rad/s, rad/s, rad, rad, m, m, rad, rad. The controller state drops the position:
``[u, v, p, r, phi, psi, delta_s, delta_r]``. The input is ``[omega_s, omega_r]`` (rad/s).
"""

from __future__ import annotations

from enum import IntEnum


class S(IntEnum):
    """Indices of the 10-entry simulation state."""

    U = 0
    V = 1
    P = 2
    R = 3
    PHI = 4
    PSI = 5
    X = 6
    Y = 7
    DS = 8
    DR = 9


#: indices of the 8-entry controller state inside the simulation state (paper Section 3.2)
CONTROL_STATE: tuple[S, ...] = (S.U, S.V, S.P, S.R, S.PHI, S.PSI, S.DS, S.DR)
STATE_NAMES = ("u", "v", "p", "r", "phi", "psi", "x", "y", "delta_s", "delta_r")
N_SIM_STATE = len(S)
N_CTRL_STATE = len(CONTROL_STATE)
N_INPUT = 2


def control_index(s: S) -> int:
    """Position of simulation-state entry ``s`` in the 8-entry controller state
    (:data:`CONTROL_STATE`); ``control_index(S.DS) == 6``."""
    return CONTROL_STATE.index(s)
