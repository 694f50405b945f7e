"""The 4-DOF sailboat dynamics, written once (paper Eq. 1-3 and Appendix A; spec section 2).

The right-hand side is written over a tiny math namespace (:class:`NumpyMath` or
:class:`CasadiMath`), so the *same* Python expression is evaluated numerically (floats or
NumPy arrays, used by tests and analysis) and symbolically (CasADi ``SX``, used by the plant's
compiled integrator and by the MPC/NMPC prediction models).

The state layouts (10-entry simulation state, 8-entry controller state, 2 inputs) are those of
:mod:`sailnmpc.core.state`.

Current (docs/model.md, "Currents and waves"): the body velocities ``u, v, p, r`` are the
boat's velocities *relative to the water*; every hydrodynamic force (rudder, keel, hull) acts
on them. The positions ``x, y`` are over ground: the kinematics add the current's earth-frame
velocity ``(c_n, c_e)`` (m/s, north / east). The apparent wind is the true wind relative to the
boat's velocity *over ground*, i.e. the wind relative to the water minus the boat's water
velocity. A current ``None`` leaves every expression exactly as without one.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import casadi as ca
import numpy as np

from sailnmpc.core.state import CONTROL_STATE, N_CTRL_STATE, N_INPUT, N_SIM_STATE, S
from sailnmpc.model.params import BoatParams


class NumpyMath:
    """Math namespace for float / NumPy evaluation."""

    sin = staticmethod(np.sin)
    cos = staticmethod(np.cos)
    sqrt = staticmethod(np.sqrt)

    @staticmethod
    def stack(items: list[Any]) -> np.ndarray:
        return np.array(np.broadcast_arrays(*items), dtype=float)


class FloatMath:
    """Math namespace for plain Python floats (:mod:`math`; what the guidance uses)."""

    sin = staticmethod(math.sin)
    cos = staticmethod(math.cos)
    sqrt = staticmethod(math.sqrt)

    @staticmethod
    def stack(items: list[Any]) -> list[Any]:
        return list(items)


class CasadiMath:
    """Math namespace for CasADi symbolic evaluation."""

    sin = staticmethod(ca.sin)
    cos = staticmethod(ca.cos)
    sqrt = staticmethod(ca.sqrt)

    @staticmethod
    def stack(items: list[Any]) -> ca.SX:
        return ca.vertcat(*items)


@dataclass(frozen=True)
class Forces:
    """Body-frame forces (N) and moments (N m) on the boat, for inspection and tests."""

    surge: Any
    sway: Any
    roll: Any
    yaw: Any


def _smooth_norm(m: Any, a: Any, b: Any, eps: float) -> Any:
    """sqrt(a^2 + b^2 + eps^2): a norm that is smooth at 0 (spec section 2.8)."""
    return m.sqrt(a * a + b * b + eps * eps)


def current_along_across(m: Any, current: tuple[Any, Any], psi: Any) -> tuple[Any, Any]:
    """The horizontal current ``(c_n, c_e)`` (m/s, towards north / east) resolved along and
    across the heading ``psi`` (rad): ``(c_x, c_y)``, ``c_y`` positive to starboard."""
    c_n, c_e = current
    c, s = m.cos(psi), m.sin(psi)
    return c_n * c + c_e * s, c_e * c - c_n * s


def apparent_wind(
    m: Any,
    nu: tuple[Any, Any, Any, Any],
    phi: Any,
    psi: Any,
    wind_speed: Any,
    wind_from: Any,
    bp: BoatParams,
    current: tuple[Any, Any] | None = None,
) -> tuple[Any, Any]:
    """Apparent wind at the sail point as a body-frame *coming-from* vector (spec 2.2).

    Returns ``(a_x, a_y)`` in m/s; the apparent-wind angle is ``atan2(a_y, a_x)`` (0: head-on,
    +90 deg: from starboard) and its speed ``hypot(a_x, a_y)``. ``nu`` is relative to the
    water; with a ``current`` ``(c_n, c_e)`` (m/s) the boat's velocity over ground is
    ``nu`` plus the current, and the air is still over ground, so the current's components
    along / across the heading add to ``a_x`` / ``a_y`` (the horizontal across component
    projected on the heeled body axis by ``cos(phi)``, like the wind's).
    """
    u, v, p, r = nu
    a_x = wind_speed * m.cos(wind_from - psi) + u - r * bp.sail_y_m
    a_y = wind_speed * m.sin(wind_from - psi) * m.cos(phi) + v + r * bp.sail_x_m - p * bp.sail_z_m
    if current is not None:
        c_x, c_y = current_along_across(m, current, psi)
        a_x = a_x + c_x
        a_y = a_y + c_y * m.cos(phi)
    return a_x, a_y


def forces(
    m: Any,
    nu: tuple[Any, Any, Any, Any],
    phi: Any,
    psi: Any,
    delta_s: Any,
    delta_r: Any,
    wind_speed: Any,
    wind_from: Any,
    bp: BoatParams,
    current: tuple[Any, Any] | None = None,
) -> Forces:
    """Total body forces and moments (spec sections 2.2-2.5).

    Parameters
    ----------
    m : namespace
        :class:`NumpyMath` or :class:`CasadiMath`.
    nu : tuple
        Body velocities ``(u, v, p, r)`` in m/s, m/s, rad/s, rad/s.
    phi, psi : scalar
        Roll and heading (rad); heading clockwise from north.
    delta_s, delta_r : scalar
        Sail angle (positive: boom to port) and rudder angle (positive: trailing edge to
        starboard), rad.
    wind_speed, wind_from : scalar
        True wind speed (m/s) and the direction it blows *from* (rad, clockwise from north).
    bp : BoatParams
        Boat parameters.
    current : tuple or None
        Current ``(c_n, c_e)`` (m/s, towards north / east); only the sail sees it (through
        the apparent wind), the water forces act on ``nu``, which is relative to the water.
    """
    u, v, p, r = nu
    eps = bp.smoothing_mps
    sin, cos = m.sin, m.cos

    # --- sail: apparent wind, coming-from vector in the body frame (spec 2.2) ---
    a_x, a_y = apparent_wind(m, nu, phi, psi, wind_speed, wind_from, bp, current)
    v_aw = _smooth_norm(m, a_x, a_y, eps)
    fn_s = (
        0.5
        * bp.rho_air_kgpm3
        * bp.sail_area_m2
        * bp.sail_coeff
        * v_aw
        * (a_y * cos(delta_s) - a_x * sin(delta_s))
    )
    x_s = fn_s * sin(delta_s)
    y_s = -fn_s * cos(delta_s)

    # --- rudder: flat plate in the water flow at the rudder point (spec 2.3) ---
    u_r = u - r * bp.rudder_y_m
    v_r = v + r * bp.rudder_x_m - p * bp.rudder_z_m
    v_ar = _smooth_norm(m, u_r, v_r, eps)
    fn_r = (
        0.5
        * bp.rho_water_kgpm3
        * bp.rudder_area_m2
        * bp.rudder_coeff
        * v_ar
        * (v_r * cos(delta_r) + u_r * sin(delta_r))
    )
    x_r = -fn_r * sin(delta_r)
    y_r = -fn_r * cos(delta_r)

    # --- keel: pure lateral force (spec 2.3) ---
    u_k = u - r * bp.keel_y_m
    v_k = v + r * bp.keel_x_m - p * bp.keel_z_m
    v_ak = _smooth_norm(m, u_k, v_k, eps)
    y_k = -0.5 * bp.rho_water_kgpm3 * bp.keel_area_m2 * bp.keel_coeff * v_ak * v_k

    # --- hull resistance R_h = kF (p1 V^3 + p2 V^2) along the flow (spec 2.4, [A4]) ---
    u_h = u - r * bp.hull_y_m
    v_h = v + r * bp.hull_x_m - p * bp.hull_z_m
    v_ah = _smooth_norm(m, u_h, v_h, eps)
    r_over_v = bp.resistance_correction * (bp.resistance_p1 * v_ah + bp.resistance_p2) * v_ah
    x_h = -r_over_v * u_h
    y_h = -r_over_v * v_h * cos(phi)

    # --- moments (spec 2.5): K_i = -z_i Y_i, N_i = x_i Y_i, sail yaw arm x_m [A5] ---
    righting = bp.mass_kg * bp.gravity_mps2 * bp.gm_t_m * sin(phi) * cos(phi)
    roll = (
        -bp.sail_z_m * y_s
        - bp.rudder_z_m * y_r
        - bp.keel_z_m * y_k
        - bp.hull_z_m * y_h
        - righting
        - bp.roll_damping_linear * p
        - bp.roll_damping_cubic * p * p * p
    )
    r_abs_r = r * m.sqrt(r * r + eps * eps)  # smooth r|r| ([A7])
    yaw = (
        bp.mast_x_m * y_s
        + bp.rudder_x_m * y_r
        + bp.keel_x_m * y_k
        + bp.hull_x_m * y_h
        - bp.yaw_damping * r_abs_r * cos(phi)
    )
    return Forces(surge=x_s + x_r + x_h, sway=y_s + y_r + y_k + y_h, roll=roll, yaw=yaw)


def kinematics(
    m: Any,
    nu: tuple[Any, Any, Any, Any],
    phi: Any,
    psi: Any,
    current: tuple[Any, Any] | None = None,
) -> tuple[Any, Any, Any, Any]:
    """Kinematics of paper Eq. 2: ``(phi_dot, psi_dot, x_dot, y_dot)`` from the body velocities
    ``nu = (u, v, p, r)`` (m/s, m/s, rad/s, rad/s), roll ``phi`` and heading ``psi`` (rad).

    ``x`` points north, ``y`` east (m); ``psi_dot = r cos(phi)``, ``phi_dot = p``. ``nu`` is
    relative to the water; a ``current`` ``(c_n, c_e)`` (m/s) adds to the velocity over
    ground: ``x_dot += c_n``, ``y_dot += c_e``.
    """
    u, v, p, r = nu
    cphi = m.cos(phi)
    x_dot = u * m.cos(psi) - v * cphi * m.sin(psi)
    y_dot = u * m.sin(psi) + v * cphi * m.cos(psi)
    if current is not None:
        x_dot = x_dot + current[0]
        y_dot = y_dot + current[1]
    return p, r * cphi, x_dot, y_dot


def rhs(
    m: Any,
    state: Any,
    rates: Any,
    wind_speed: Any,
    wind_from: Any,
    bp: BoatParams,
    current: tuple[Any, Any] | None = None,
    disturbance: tuple[Any, Any, Any] | None = None,
) -> Any:
    """Time derivative of the 10-entry simulation state (spec section 2.6, paper Eq. 1-3).

    Parameters
    ----------
    m : namespace
        :class:`NumpyMath` or :class:`CasadiMath`.
    state : sequence
        ``[u, v, p, r, phi, psi, x, y, delta_s, delta_r]`` (SI, rad).
    rates : sequence
        ``[omega_s, omega_r]``: sail- and rudder-angle rates (rad/s).
    wind_speed, wind_from : scalar
        True wind speed (m/s) and from-direction (rad).
    bp : BoatParams
        Boat parameters.
    current : tuple or None
        Current ``(c_n, c_e)`` (m/s, towards north / east): ``u, v`` are relative to the
        water, ``x, y`` over ground (module docstring). None: no current.
    disturbance : tuple or None
        Additive external sway force (N), roll and yaw moments (N m), e.g. the first-order
        wave loads of :mod:`sailnmpc.environment.waves` (the plant's input only).

    Returns
    -------
    The derivative as a NumPy array (NumpyMath) or a CasADi column (CasadiMath).
    """
    u, v, p, r = state[S.U], state[S.V], state[S.P], state[S.R]
    phi, psi = state[S.PHI], state[S.PSI]
    f = forces(
        m, (u, v, p, r), phi, psi, state[S.DS], state[S.DR], wind_speed, wind_from, bp, current
    )
    if disturbance is not None:
        f = Forces(
            f.surge, f.sway + disturbance[0], f.roll + disturbance[1], f.yaw + disturbance[2]
        )
    m11 = bp.mass_kg - bp.added_mass_x_kg
    m22 = bp.mass_kg - bp.added_mass_y_kg
    m44 = bp.inertia_xx_kgm2 - bp.added_inertia_roll_kgm2
    m66 = bp.inertia_zz_kgm2 - bp.added_inertia_yaw_kgm2
    munk = bp.added_mass_y_kg - bp.added_mass_x_kg
    # Coriolis / centripetal terms in Fossen form ([A9])
    u_dot = (f.surge + m22 * v * r) / m11
    v_dot = (f.sway - m11 * u * r) / m22
    p_dot = f.roll / m44
    r_dot = (f.yaw + munk * u * v) / m66
    phi_dot, psi_dot, x_dot, y_dot = kinematics(m, (u, v, p, r), phi, psi, current)  # Eq. 2
    return m.stack([u_dot, v_dot, p_dot, r_dot, phi_dot, psi_dot, x_dot, y_dot, rates[0], rates[1]])


def control_rhs(
    m: Any,
    xc: Any,
    rates: Any,
    wind_speed: Any,
    wind_from: Any,
    bp: BoatParams,
    current: tuple[Any, Any] | None = None,
) -> Any:
    """Derivative of the 8-entry controller state ``[u, v, p, r, phi, psi, ds, dr]``.

    The same expression as :func:`rhs` with the position rows dropped (they do not feed back;
    the current still reaches the sail through the apparent wind).
    """
    u, v, p, r, phi, psi, ds, dr = (xc[i] for i in range(N_CTRL_STATE))
    full = [u, v, p, r, phi, psi, 0.0, 0.0, ds, dr]
    d = rhs(m, full, rates, wind_speed, wind_from, bp, current)
    return m.stack([d[i] for i in CONTROL_STATE])


def casadi_rhs(
    bp: BoatParams,
    *,
    control_state: bool = False,
    current: bool = False,
    disturbance: bool = False,
) -> ca.Function:
    """Build ``f(x, w, wind_speed, wind_from) -> xdot`` as a CasADi SX Function.

    ``control_state=True`` gives the 8-state NMPC model, otherwise the 10-state plant model.
    ``current=True`` adds an input ``current`` = (c_n, c_e) (m/s); ``disturbance=True``
    (plant only) an input ``tau`` = external (sway N, roll N m, yaw N m), in that order.
    """
    n = N_CTRL_STATE if control_state else N_SIM_STATE
    x = ca.SX.sym("x", n)
    w = ca.SX.sym("w", N_INPUT)
    vw = ca.SX.sym("wind_speed")
    dw = ca.SX.sym("wind_from")
    xs = [x[i] for i in range(n)]
    args, names = [x, w, vw, dw], ["x", "w", "wind_speed", "wind_from"]
    flow = None
    if current:
        cur = ca.SX.sym("current", 2)
        args, names, flow = [*args, cur], [*names, "current"], (cur[0], cur[1])
    if control_state:
        xdot = control_rhs(CasadiMath, xs, [w[0], w[1]], vw, dw, bp, flow)
    else:
        dist = None
        if disturbance:
            tau = ca.SX.sym("tau", 3)
            args, names, dist = [*args, tau], [*names, "tau"], (tau[0], tau[1], tau[2])
        xdot = rhs(CasadiMath, xs, [w[0], w[1]], vw, dw, bp, flow, dist)
    return ca.Function("f", args, [xdot], names, ["xdot"])
