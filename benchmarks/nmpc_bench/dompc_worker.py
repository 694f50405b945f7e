"""The do-mpc comparison point of the NMPC benchmark: its solver and its client factory.

:class:`DoMpcSolver` builds the benchmark's OCP with ``do_mpc.controller.MPC``.
:func:`dompc_client` runs it in the benchmark's process when ``import do_mpc`` works there,
else in a worker subprocess (:class:`nmpc_bench.worker.WorkerClient`) of the interpreter given
by ``--dompc-python`` / ``$SAILNMPC_DOMPC_PYTHON``. Only numpy and the standard library are
imported at module level (the worker's venv needs just do-mpc, numpy and casadi).
"""

from __future__ import annotations

import math
import os
import time
from types import MappingProxyType

import numpy as np

from .common import IX_DR, IX_DS, IX_PHI, IX_PSI, IX_U, N_W, N_X, casadi_model, problem_data
from .worker import LocalClient, WorkerClient

IPOPT_OPTS = MappingProxyType(  # sailnmpc's IpoptSolver options (tol, max_iter: settings)
    {
        "print_level": 0,
        "sb": "yes",
        "acceptable_iter": 5,
        "mu_strategy": "adaptive",
        "linear_solver": "mumps",
    }
)


class DoMpcSolver:
    """The NMPC of Eq. (4)-(6) with ``do_mpc.controller.MPC``.

    Model ``'discrete'``: x+ = x + T f(x, w) (the transcription's Euler step). Time-varying
    parameters (constant over the horizon): u_d, psi_ref, wind speed, wind from, nogo_on.
    do-mpc's lterm acts on x_0..x_{N-1} and its mterm on x_N, so lterm = P-weighted state
    error + Q w^2 and mterm = (P + R)-weighted error give Eq. (5) up to the constant x_0 term.
    do-mpc evaluates nonlinear constraints on (x_k, u_k), k = 0..N-1; they are written on
    x_{k+1} = F(x_k, u_k) so they act on stages 1..N as in the transcription. do-mpc's slack
    cost is linear (penalty * eps); the quadratic rho2 * eps^2 is added to the NLP objective
    between ``prepare_nlp`` and ``create_nlp``, and the roll slacks of stages >=
    ``roll_hard_from_stage`` are bounded to 0 (a failed solve is retried fully soft).

    Parameters
    ----------
    data : dict
        Problem data (:func:`nmpc_bench.common.problem_data`); ``ipopt_defaults: true`` uses
        IPOPT's default options instead of the ``ipopt`` row's.
    """

    def __init__(self, data: dict) -> None:
        import casadi as ca
        import do_mpc

        self.data = data
        n, dt = data["horizon"], data["dt"]
        lim = data["limits"]
        f = casadi_model(data)
        model = do_mpc.model.Model("discrete", "SX")
        x = model.set_variable("_x", "x", shape=(N_X, 1))
        w = model.set_variable("_u", "w", shape=(N_W, 1))
        names = ("u_d", "psi_ref", "vw", "dw", "nogo")
        tv = {k: model.set_variable("_tvp", k) for k in names}
        xn = x + dt * f(x, w, tv["vw"], tv["dw"])
        model.set_rhs("x", xn)
        model.setup()
        # after setup, expressions must use the model's own (re-created) symbols
        x, w = model.x["x"], model.u["w"]
        tv = {k: model.tvp[k] for k in names}
        xn = x + dt * f(x, w, tv["vw"], tv["dw"])

        mpc = do_mpc.controller.MPC(model)
        mpc.settings.n_horizon = n
        mpc.settings.t_step = dt
        mpc.settings.n_robust = 0
        mpc.settings.store_full_solution = False
        mpc.settings.store_lagr_multiplier = False
        ipopt = dict(IPOPT_OPTS, max_iter=int(data["max_iter"]), tol=float(data["tol"]))
        ipopt["acceptable_tol"] = 1e3 * float(data["tol"])
        if data.get("ipopt_defaults"):  # do-mpc as shipped: IPOPT's defaults, quiet
            ipopt = {"print_level": 0, "sb": "yes"}
        mpc.settings.nlpsol_opts = {f"ipopt.{k}": v for k, v in ipopt.items()}
        mpc.settings.nlpsol_opts.update({"print_time": False, "record_time": True})

        xr = ca.vertcat(tv["u_d"], 0, 0, 0, 0, tv["psi_ref"], 0, 0)
        e = x - xr
        p_w, q_w, r_w = (ca.DM(data[k]) for k in ("P", "Q", "R"))
        lterm = ca.sum1(p_w * e**2) + ca.sum1(q_w * w**2)
        mterm = ca.sum1((p_w + r_w) * e**2)
        mpc.set_objective(lterm=lterm, mterm=mterm)
        mpc.set_rterm(w=np.zeros((N_W, 1)))

        lbx, ubx = -np.inf * np.ones((N_X, 1)), np.inf * np.ones((N_X, 1))
        lbx[IX_DS], ubx[IX_DS] = -lim["sail_max_rad"], lim["sail_max_rad"]
        lbx[IX_DR], ubx[IX_DR] = -lim["rudder_max_rad"], lim["rudder_max_rad"]
        mpc.bounds["lower", "_x", "x"] = lbx
        mpc.bounds["upper", "_x", "x"] = ubx
        mpc.terminal_bounds["lower", "x"] = lbx
        mpc.terminal_bounds["upper", "x"] = ubx
        rate = np.array(data["rate_max"]).reshape(N_W, 1)
        mpc.bounds["lower", "_u", "w"] = -rate
        mpc.bounds["upper", "_u", "w"] = rate

        rho1 = float(data["rho1"])
        cos_half = math.cos(data["no_go_half_rad"])
        soft = {
            "u_lo": (-xn[IX_U], -lim["u_min_mps"]),
            "u_hi": (xn[IX_U], lim["u_max_mps"]),
            "phi_hi": (xn[IX_PHI], lim["roll_max_rad"]),
            "phi_lo": (-xn[IX_PHI], lim["roll_max_rad"]),
            "nogo": (tv["nogo"] * (ca.cos(xn[IX_PSI] - tv["dw"]) - cos_half), 0.0),
        }
        for name, (expr, ub) in soft.items():
            mpc.set_nl_cons(name, expr, ub=float(ub), soft_constraint=True, penalty_term_cons=rho1)

        self._tvp, self._dm = mpc.get_tvp_template(), ca.DM
        mpc.set_tvp_fun(lambda t_now: self._tvp)
        mpc.prepare_nlp()
        eps = ca.vertcat(*[e for row in mpc.opt_x["_eps"] for e in row])  # [stage][scenario]
        mpc.nlp_obj += float(data["rho2"]) * ca.sumsqr(eps)
        mpc.create_nlp()
        self.mpc, self._names, self._first = mpc, names, True
        self._hard_from = int(data["roll_hard_from_stage"])
        self._set_roll(hard=True)
        self.last_ipopt_s = math.nan

    def _set_roll(self, hard: bool) -> None:
        ub = 0.0 if hard else np.inf
        for k in range(self.data["horizon"]):
            if k + 1 >= self._hard_from:  # eps index k constrains stage k + 1
                for name in ("phi_hi", "phi_lo"):
                    self.mpc.ub_opt_x["_eps", k, 0, name] = ub

    def reset(self) -> None:
        """Cold-start the next solve (history reset, initial guess from x_0)."""
        self._first = True

    def plan(self) -> tuple[np.ndarray, np.ndarray]:
        """Predicted states (N+1, 8) and inputs (N, 2) of the last solve."""
        o, n = self.mpc.opt_x_num, self.data["horizon"]
        xs = np.array([np.asarray(o["_x", k, 0, -1]).ravel() for k in range(n + 1)])
        return xs, np.array([np.asarray(o["_u", k, 0]).ravel() for k in range(n)])

    def solve(self, p: np.ndarray) -> dict:
        """One ``make_step`` for the parameter vector ``p``.

        Parameters
        ----------
        p : numpy.ndarray
            [x0 (8), u_d, psi_ref, wind speed, wind from, nogo_on].

        Returns
        -------
        dict
            ``rates`` (first input), ``status``, ``t`` (wall s), ``t_inner`` (IPOPT
            ``t_wall_total`` s) and ``it`` (IPOPT iterations).
        """
        mpc = self.mpc
        t0 = time.perf_counter()
        x0 = np.asarray(p[:N_X], dtype=float).reshape(-1, 1)
        ix = self.data["param"]  # the entries of p by name, in the order of the tvp names
        order = ("u_d", "psi_ref", "wind_speed", "wind_from", "nogo_on")
        vals = np.array([p[ix[k]] for k in order], dtype=float)
        self._tvp.master = self._dm(np.tile(vals, self.data["horizon"] + 1))
        if self._first:
            mpc.reset_history()
            mpc.x0 = x0
            mpc.set_initial_guess()
            self._first = False
        guess = mpc.opt_x_num.cat.full().copy()
        w = np.asarray(mpc.make_step(x0)).ravel()
        stats = mpc.solver_stats
        iters = int(stats.get("iter_count", 0))
        ipopt_s = float(stats.get("t_wall_total", math.nan))
        status = "ok" if stats.get("success") else str(stats.get("return_status"))
        if not stats.get("success"):  # retry with every soft constraint relaxed ([A12])
            self._set_roll(hard=False)
            mpc.opt_x_num.master = self._dm(guess)
            mpc.solve()
            self._set_roll(hard=True)
            stats = mpc.solver_stats
            iters += int(stats.get("iter_count", 0))
            ipopt_s += float(stats.get("t_wall_total", math.nan))
            status = "soft" if stats.get("success") else f"fallback:{status}"
            w = np.asarray(mpc.opt_x_num["_u", 0, 0]).ravel()
        return {
            "rates": [float(v) for v in w],
            "status": status,
            "t": time.perf_counter() - t0,
            "t_inner": ipopt_s,
            "it": iters,
        }


def worker_version() -> str:
    """The versions a do-mpc worker reports (do-mpc and its CasADi)."""
    import casadi
    import do_mpc

    return f"do-mpc {do_mpc.__version__}, casadi {casadi.__version__}"


def dompc_client(tr, python: str | None, ipopt_defaults: bool = False) -> tuple[object | None, str]:
    """A do-mpc solver client, or None and the reason it is skipped.

    Parameters
    ----------
    tr : Transcription
        The transcription of the scenario's NMPC.
    python : str or None
        Interpreter with do-mpc for the worker (``--dompc-python``); None falls back to
        ``$SAILNMPC_DOMPC_PYTHON``. Not used when ``import do_mpc`` works here.
    ipopt_defaults : bool, optional
        Use IPOPT's default options instead of the ``ipopt`` row's.

    Returns
    -------
    client : LocalClient or WorkerClient or None
        The client, or None when do-mpc is not available.
    why : str
        The one-line skip message ('' when a client is returned).
    """
    data = dict(problem_data(tr), ipopt_defaults=ipopt_defaults)
    try:
        import do_mpc

        t0 = time.perf_counter()
        solver = DoMpcSolver(data)
        import casadi

        info = {
            "build_s": time.perf_counter() - t0,
            "version": f"do-mpc {do_mpc.__version__}, casadi {casadi.__version__} (in process)",
        }
        return LocalClient(solver, info), ""
    except ImportError:
        pass
    python = python or os.environ.get("SAILNMPC_DOMPC_PYTHON")
    if not python:
        return None, (
            "do-mpc: skipped (not importable here; pass --dompc-python PATH or set "
            "SAILNMPC_DOMPC_PYTHON to an interpreter that has do-mpc)"
        )
    try:
        return WorkerClient("dompc", python, data), ""
    except (OSError, RuntimeError) as err:
        return None, f"do-mpc: skipped ({python}: {err})"
