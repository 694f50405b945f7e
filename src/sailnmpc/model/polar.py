"""Steady-state speed polar and no-go zone (paper Fig. 1; spec sections 3, [A2], [A15]).

For a true wind speed ``V`` and a true-wind angle ``TWA`` (heading relative to the direction the
wind comes from, spec [A1]) the polar speed is the largest steady surge speed the boat can hold
on that heading with the sail used as a directly actuated flat plate (spec section 3)::

    maximise   u        over (u, v, phi, delta_s, delta_r)
    subject to u_dot = v_dot = p_dot = r_dot = 0   at p = r = 0, psi = TWA, psi_tw = 0,
               u >= u_min = 0, |phi| <= 25 deg, |delta_s| <= 90 deg, |delta_r| <= 30 deg

(bounds of paper Table 1, taken from :class:`~sailnmpc.model.params.Limits`), where the
accelerations are the rows of :func:`sailnmpc.model.dynamics.rhs` (spec section 2.6, paper
Eq. 1-3). At fixed TWA the steady states form a one-parameter family (five unknowns, four
equations) that can be indexed by the sail angle; at a fixed speed below the maximum it has the
two branches of spec section 3 (sail near the apparent-wind line versus near the centreline),
which merge at the maximum, so the maximum speed is unique. The flat-plate sail is pi-periodic
in ``delta_s``, so ``|delta_s| <= 90 deg`` covers every plate orientation; among equal optima the
leeward trim (``sign(delta_s) = -sign(TWA)``, boom away from the wind) is kept.

The NLP is built once with ``(TWA, V)`` as parameters and solved with IPOPT at each angle of the
grid 0..180 deg, from the neighbouring angle's solution (continuation) and a few fixed starts;
the best residual-checked solution is kept. Only 0..180 deg is computed: the model is mirror
symmetric, so ``-TWA`` has the same speed and the opposite ``delta_s, delta_r, phi, v``.
"""

from __future__ import annotations

import math
from bisect import bisect_right
from dataclasses import dataclass
from functools import cached_property
from typing import Any

import casadi as ca
import numpy as np

from sailnmpc.core.angles import wrap_angle
from sailnmpc.core.types import WindSample
from sailnmpc.model.dynamics import CasadiMath, rhs
from sailnmpc.model.params import BoatParams, Limits

_TWO_PI = 2.0 * math.pi


def _interp(x: float, xp: list[float], fp: list[float]) -> float:
    """``numpy.interp(x, xp, fp)`` for one float and finite tables (same operations, so the
    same result)."""
    if x != x:  # NaN
        return x
    j = bisect_right(xp, x) - 1
    if j < 0:
        return fp[0]
    if j >= len(xp) - 1 or xp[j] == x:
        return fp[j]
    return (fp[j + 1] - fp[j]) / (xp[j + 1] - xp[j]) * (x - xp[j]) + fp[j]


@dataclass(frozen=True, eq=False)
class Polar:
    """Steady-state speed polar for one true wind speed (SI units, radians).

    Attributes
    ----------
    wind_speed_mps : float
        True wind speed V the polar was computed for (m/s).
    twa_rad : np.ndarray
        Grid of true-wind angles, ascending from 0 to pi (rad).
    speed_mps : np.ndarray
        Maximum steady surge speed u at each angle (m/s).
    sail_rad, rudder_rad, roll_rad : np.ndarray
        Sail angle delta_s, trim rudder angle delta_r and steady roll phi at that optimum (rad),
        for the wind on the port side (TWA > 0, wind from 0, heading TWA).
    sway_mps : np.ndarray
        Steady sway (leeway) velocity v (m/s).
    no_go_half_rad : float
        No-go half-angle (rad): the upwind true-wind angle of best velocity made good to
        windward, see :func:`compute_polar`.
    best_vmg_mps : float
        That best velocity made good to windward (m/s; NaN when not computed).
    """

    wind_speed_mps: float
    twa_rad: np.ndarray
    speed_mps: np.ndarray
    sail_rad: np.ndarray
    rudder_rad: np.ndarray
    roll_rad: np.ndarray
    sway_mps: np.ndarray
    no_go_half_rad: float
    best_vmg_mps: float = math.nan

    @cached_property
    def _tables(self) -> tuple[list[float], dict[int, list[float]]]:
        """The grid and the value columns as Python lists (keyed by ``id`` of the array) for
        the scalar path of :meth:`_mirrored`."""
        cols = (self.speed_mps, self.sail_rad, self.rudder_rad, self.roll_rad, self.sway_mps)
        return self.twa_rad.tolist(), {id(c): c.tolist() for c in cols}

    def _mirrored(self, values: np.ndarray, twa_rad: Any, odd: bool) -> Any:
        """Interpolate ``values`` at any angle: wrap to (-pi, pi], mirror ``-TWA`` onto ``TWA``
        and flip the sign of odd quantities (sail, rudder, roll, sway).

        A scalar angle takes a plain-Python path (bisection on the grid) that evaluates the
        same floating-point operations as ``numpy.interp``, so both paths agree exactly.
        """
        if isinstance(twa_rad, (int, float)):
            grid, cols = self._tables
            col = cols.get(id(values))
            if col is not None:
                ws = math.pi - (math.pi - float(twa_rad)) % _TWO_PI  # (-pi, pi], as numpy
                out = _interp(abs(ws), grid, col)
                return -out if odd and ws < 0.0 else out
        a = np.asarray(twa_rad, dtype=float)
        w = np.pi - np.remainder(np.pi - a, 2.0 * np.pi)  # (-pi, pi], like wrap_angle
        out = np.interp(np.abs(w), self.twa_rad, values)
        if odd:
            out = np.where(w < 0.0, -out, out)
        return float(out) if out.ndim == 0 else out

    def speed_at(self, twa_rad: Any) -> Any:
        """Polar speed (m/s) at true-wind angle(s) ``twa_rad`` (rad, any branch, either side)."""
        return self._mirrored(self.speed_mps, twa_rad, odd=False)

    def sail_at(self, twa_rad: Any) -> Any:
        """Optimal sail angle delta_s (rad) at ``twa_rad``; negative for TWA > 0 (wind on the
        port side, boom to starboard) and mirrored for TWA < 0."""
        return self._mirrored(self.sail_rad, twa_rad, odd=True)

    def rudder_at(self, twa_rad: Any) -> Any:
        """Trim rudder angle delta_r (rad) at ``twa_rad`` (mirrored like the sail)."""
        return self._mirrored(self.rudder_rad, twa_rad, odd=True)

    def roll_at(self, twa_rad: Any) -> Any:
        """Steady roll phi (rad) at ``twa_rad`` (mirrored like the sail)."""
        return self._mirrored(self.roll_rad, twa_rad, odd=True)

    def sway_at(self, twa_rad: Any) -> Any:
        """Steady sway velocity v (m/s) at ``twa_rad`` (mirrored like the sail)."""
        return self._mirrored(self.sway_mps, twa_rad, odd=True)

    def vmg_mps(self) -> np.ndarray:
        """Velocity made good towards the wind of the maximum-speed trim at each grid angle
        (m/s): the earth-frame velocity (paper Eq. 2) projected on the wind's from-direction,
        ``u cos(TWA) - v cos(phi) sin(TWA)`` (negative downwind). A lower bound of the best VMG
        over all trims used for :attr:`no_go_half_rad`."""
        return _vmg(self.twa_rad, self.speed_mps, self.sway_mps, self.roll_rad)

    def u_max(
        self, heading_rad: float, wind: WindSample, cap: float = 3.0, margin: float = 0.9
    ) -> float:
        """Speed bound U_max of spec [A15] (m/s).

        ``min(cap, margin * V_polar(|wrap(heading - wind.from_rad)|) * wind.speed_mps / V0)``
        with ``V0 = wind_speed_mps``. The polar speed is scaled linearly with the wind speed
        (spec [A15]: "V_polar can be scaled as proportional to V_tw/12 near 12 m/s"). The
        scaling is approximate because the hull resistance is cubic-plus-quadratic in speed;
        see the package report for its measured accuracy between 8 and 16 m/s.

        Parameters
        ----------
        heading_rad : float
            Reference heading psi_ref (rad, clockwise from north).
        wind : WindSample
            Current true wind (speed m/s, from-direction rad).
        cap : float
            Absolute speed limit (m/s), Table 1's u_max = 3 m/s.
        margin : float
            Fraction c_p of the polar speed that is demanded at most.
        """
        twa = abs(wrap_angle(heading_rad - wind.from_rad))
        scale = max(wind.speed_mps, 0.0) / self.wind_speed_mps
        return float(min(cap, margin * self.speed_at(twa) * scale))

    def to_json_dict(self) -> dict[str, Any]:
        """JSON-ready dict (degrees for angles) with keys ``wind_speed_mps``,
        ``no_go_half_angle_deg`` and ``points`` (one dict per grid angle)."""
        points = [
            {
                "twa_deg": round(math.degrees(t), 6),
                "speed_mps": round(float(u), 6),
                "sail_deg": round(math.degrees(s), 6),
                "roll_deg": round(math.degrees(f), 6),
                "rudder_deg": round(math.degrees(d), 6),
                "sway_mps": round(float(v), 6),
            }
            for t, u, s, f, d, v in zip(
                self.twa_rad,
                self.speed_mps,
                self.sail_rad,
                self.roll_rad,
                self.rudder_rad,
                self.sway_mps,
                strict=True,
            )
        ]
        return {
            "wind_speed_mps": float(self.wind_speed_mps),
            "no_go_half_angle_deg": round(math.degrees(self.no_go_half_rad), 6),
            "best_vmg_mps": round(float(self.best_vmg_mps), 6),
            "points": points,
        }

    @classmethod
    def from_json_dict(cls, data: dict[str, Any]) -> Polar:
        """Inverse of :meth:`to_json_dict` (missing ``rudder_deg``/``sway_mps`` read as 0)."""
        pts = data["points"]

        def col(key: str, deg: bool) -> np.ndarray:
            arr = np.array([float(p.get(key, 0.0)) for p in pts])
            return np.radians(arr) if deg else arr

        return cls(
            wind_speed_mps=float(data["wind_speed_mps"]),
            twa_rad=col("twa_deg", True),
            speed_mps=col("speed_mps", False),
            sail_rad=col("sail_deg", True),
            rudder_rad=col("rudder_deg", True),
            roll_rad=col("roll_deg", True),
            sway_mps=col("sway_mps", False),
            no_go_half_rad=math.radians(float(data["no_go_half_angle_deg"])),
            best_vmg_mps=float(data.get("best_vmg_mps", math.nan)),
        )


def _steady_residual(z: Any, twa: Any, wind_speed: Any, bp: BoatParams) -> ca.SX:
    """Surge, sway, roll and yaw accelerations at p = r = 0 for ``z = [u, v, phi, ds, dr]``,
    heading ``twa`` and wind from 0 (spec section 2.6)."""
    u, v, phi, ds, dr = (z[i] for i in range(5))
    state = [u, v, 0.0, 0.0, phi, twa, 0.0, 0.0, ds, dr]
    d = rhs(CasadiMath, state, [0.0, 0.0], wind_speed, 0.0, bp)
    return ca.vertcat(d[0], d[1], d[2], d[3])


def _is_steady(res: dict[str, Any], tol: float = 1e-7) -> bool:
    """True if an IPOPT result satisfies the steady-state equations to ``tol`` (m/s^2, rad/s^2)."""
    return bool(np.max(np.abs(np.asarray(res["g"]).ravel())) < tol)


def _solver_options() -> dict[str, Any]:
    return {
        "ipopt.print_level": 0,
        "ipopt.sb": "yes",
        "ipopt.tol": 1e-10,
        "ipopt.max_iter": 300,
        "ipopt.honor_original_bounds": "yes",
        "print_time": False,
    }


def _bounds(limits: Limits) -> tuple[list[float], list[float]]:
    lbx = [limits.u_min_mps, -5.0, -limits.roll_max_rad, -limits.sail_max_rad]
    ubx = [20.0, 5.0, limits.roll_max_rad, limits.sail_max_rad]
    return lbx + [-limits.rudder_max_rad], ubx + [limits.rudder_max_rad]


def _best_vmg_angle(
    bp: BoatParams, limits: Limits, wind_speed: float, start: np.ndarray, twa0: float
) -> tuple[float, float] | None:
    """Maximise the upwind VMG ``u cos(TWA) - v cos(phi) sin(TWA)`` over the steady states
    with TWA free in [1, 89] deg, started from the best grid point. Returns (TWA (rad),
    VMG (m/s)) or None."""
    z = ca.SX.sym("z", 6)
    twa = z[5]
    g = _steady_residual(z, twa, wind_speed, bp)
    vmg = z[0] * ca.cos(twa) - z[1] * ca.cos(z[2]) * ca.sin(twa)
    solver = ca.nlpsol("vmg", "ipopt", {"x": z, "f": -vmg, "g": g}, _solver_options())
    lbx, ubx = _bounds(limits)
    res = solver(
        x0=[*start, twa0],
        lbx=[*lbx, math.radians(1.0)],
        ubx=[*ubx, math.radians(89.0)],
        lbg=0.0,
        ubg=0.0,
    )
    if not _is_steady(res):
        return None
    return float(np.asarray(res["x"]).ravel()[5]), -float(res["f"])


def compute_polar(
    bp: BoatParams, limits: Limits, wind_speed_mps: float, twa_step_deg: float = 5.0
) -> Polar:
    """Compute the steady-state speed polar (see the module docstring for the NLP).

    No-go half-angle definition: the true-wind angle in (0, 90) deg at which the best steady
    velocity made good to windward is reached, ``VMG = u cos(TWA) - v cos(phi) sin(TWA)``
    (north component of the earth-frame velocity, paper Eq. 2, with the wind from north). It is
    found by a second small NLP that maximises VMG over *all* steady states (TWA and the trim
    free, same constraints), so the angle is not quantised by the grid. The VMG-optimal trim is
    slightly slower than the polar's maximum-speed trim at that angle but makes less leeway
    (Seagull at 12 m/s: 0.635 m/s VMG versus 0.599 m/s for the best max-speed point).
    Pointing higher than this angle brings the boat to windward more slowly than tacking at it,
    which is the operational meaning of the dead zone (paper Section 4.2, Fig. 1). The
    flat-plate sail has no profile drag, so the polar speed decays gradually towards TWA = 0
    instead of collapsing at a sharp angle, and fraction-of-maximum definitions move a lot with
    the fraction chosen; the best-VMG angle does not (and barely depends on the wind speed).

    Parameters
    ----------
    bp : BoatParams
        Boat parameters.
    limits : Limits
        Roll, sail and rudder bounds (Table 1) and ``u_min_mps``.
    wind_speed_mps : float
        True wind speed V (m/s), > 0.
    twa_step_deg : float
        Grid step in degrees; 180 need not be a multiple (180 is always included).

    Returns
    -------
    Polar
    """
    if not wind_speed_mps > 0.0:
        raise ValueError("wind_speed_mps: must be > 0")
    if not 0.0 < twa_step_deg <= 90.0:
        raise ValueError("twa_step_deg: must be in (0, 90]")
    z = ca.SX.sym("z", 5)
    par = ca.SX.sym("par", 2)  # [TWA (rad), V (m/s)]
    g = _steady_residual(z, par[0], par[1], bp)
    solver = ca.nlpsol("polar", "ipopt", {"x": z, "p": par, "f": -z[0], "g": g}, _solver_options())
    lbx, ubx = _bounds(limits)

    grid_deg = np.arange(0.0, 180.0, twa_step_deg)
    grid_deg = grid_deg[grid_deg < 180.0 - 1e-9]
    twa = np.radians(np.append(grid_deg, 180.0))
    sols = np.zeros((twa.size, 5))
    prev: np.ndarray | None = None
    for i, t in enumerate(twa):
        half = -0.5 * t  # the optimum sail angle is close to -TWA/2
        starts = [np.array([1.5, 0.2, 0.1, half + d, 0.0]) for d in (0.0, -0.35, 0.35)]
        if prev is not None:
            starts.insert(0, prev)
        best: np.ndarray | None = None
        for x0 in starts:
            x0[3] = float(np.clip(x0[3], -limits.sail_max_rad, limits.sail_max_rad))
            res = solver(x0=x0, p=[t, wind_speed_mps], lbx=lbx, ubx=ubx, lbg=0.0, ubg=0.0)
            if not _is_steady(res):
                continue
            x = np.asarray(res["x"]).ravel()
            if best is None or _better(x, best):
                best = x
        if best is None:  # not seen in practice: at rest with the sail feathered is steady
            best = np.array([0.0, 0.0, 0.0, math.remainder(-t, math.pi), 0.0])
        sols[i] = best
        prev = best.copy()
    # head to wind the best steady state is at rest with the sail feathered (remove IPOPT noise,
    # so that the mirrored polar is continuous through TWA = 0)
    if twa[0] == 0.0 and sols[0, 0] < 1e-6:
        sols[0] = 0.0

    vmg = _vmg(twa, sols[:, 0], sols[:, 1], sols[:, 2])
    k = int(np.argmax(np.where(twa < math.pi / 2, vmg, -np.inf)))
    refined = _best_vmg_angle(bp, limits, wind_speed_mps, sols[k], float(twa[k]))
    return Polar(
        wind_speed_mps=float(wind_speed_mps),
        twa_rad=twa,
        speed_mps=sols[:, 0],
        sail_rad=sols[:, 3],
        rudder_rad=sols[:, 4],
        roll_rad=sols[:, 2],
        sway_mps=sols[:, 1],
        no_go_half_rad=refined[0] if refined is not None else float(twa[k]),
        best_vmg_mps=refined[1] if refined is not None else float(vmg[k]),
    )


def _vmg(twa: Any, u: Any, v: Any, phi: Any) -> Any:
    """Velocity made good towards a wind from north on heading ``twa`` (paper Eq. 2), m/s."""
    return u * np.cos(twa) - v * np.cos(phi) * np.sin(twa)


def _better(x: np.ndarray, best: np.ndarray) -> bool:
    """Higher speed wins; within 1e-6 m/s the leeward sail trim (delta_s <= 0) wins."""
    if x[0] > best[0] + 1e-6:
        return True
    if x[0] < best[0] - 1e-6:
        return False
    return x[3] < best[3]
