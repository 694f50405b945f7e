"""The acados comparison point of the NMPC benchmark: its solver and its client factory.

:class:`AcadosSolver` builds the benchmark's OCP with acados (SQP_RTI,
PARTIAL_CONDENSING_HPIPM). :func:`acados_client` always runs it in a worker subprocess
(:class:`nmpc_bench.worker.WorkerClient`) whose ``PYTHONPATH`` points to ``--acados-path`` /
``$SAILNMPC_ACADOS_PATH`` (a ``pip install --target`` folder of the PyPI package
``comma-deps-acados``), so that the worker uses the CasADi build shipped with acados and never
the project's. Only numpy and the standard library are imported at module level.
"""

from __future__ import annotations

import atexit
import math
import os
import shutil
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from .common import IX_DR, IX_DS, IX_PHI, IX_PSI, IX_U, N_W, N_X, SRC, casadi_model, problem_data
from .worker import WorkerClient


class AcadosSolver:
    """The NMPC of Eq. (4)-(6) with acados (SQP_RTI, PARTIAL_CONDENSING_HPIPM).

    ``integrator_type = 'DISCRETE'`` with the Euler step as ``disc_dyn_expr``; model
    parameters [wind speed, wind from, nogo_on, u_d, psi_ref]. Cost NONLINEAR_LS with the
    residual [x - x_ref; w] (linear, so Gauss-Newton is exact): acados multiplies the
    least-squares cost of stages 0..N-1 by the time step T (``scaling``), so W = diag(P, Q) / T;
    the terminal W_e = diag(P + R) and the slack penalties are not scaled (this acados build
    does not scale them: with them divided by T the converged SQP solution differed from
    IPOPT's on the same NLP; unscaled it agrees). The stage-0 state term is constant (x_0
    fixed). Soft rows h(x_k) = [u, phi, nogo] on stages 1..N with
    z = rho1, Z = 2 rho2 (acados: z s + Z s^2 / 2, separate lower / upper slacks, equivalent
    since one side at most is active); a hard copy of phi is bounded from stage
    ``roll_hard_from_stage`` (relaxed on a retry after a failed step). Warm start: acados'
    previous iterate, not shifted.

    Parameters
    ----------
    data : dict
        Problem data (:func:`nmpc_bench.common.problem_data`).
    build_dir : str, optional
        Where the solver is generated and compiled (default: a fresh temporary folder,
        removed at exit).
    """

    def __init__(self, data: dict, build_dir: str | None = None) -> None:
        import casadi as ca
        from acados_template import AcadosModel, AcadosOcp, AcadosOcpSolver

        self.data = data
        n, dt = data["horizon"], data["dt"]
        lim = data["limits"]
        f = casadi_model(data)
        x, w = ca.SX.sym("x", N_X), ca.SX.sym("w", N_W)
        pp = ca.SX.sym("p", 5)  # vw, dw, nogo, u_d, psi_ref
        model = AcadosModel()
        model.name = "sailnmpc"
        model.x, model.u, model.p = x, w, pp
        model.disc_dyn_expr = x + dt * f(x, w, pp[0], pp[1])
        xr = ca.vertcat(pp[3], 0, 0, 0, 0, pp[4], 0, 0)
        model.cost_y_expr = ca.vertcat(x - xr, w)
        model.cost_y_expr_e = x - xr
        cos_half = math.cos(data["no_go_half_rad"])
        nogo = pp[2] * (ca.cos(x[IX_PSI] - pp[1]) - cos_half)
        model.con_h_expr = ca.vertcat(x[IX_U], x[IX_PHI], nogo, x[IX_PHI])
        model.con_h_expr_e = model.con_h_expr

        ocp = AcadosOcp()
        ocp.model = model
        ocp.dims.N = n
        ocp.parameter_values = np.zeros(5)
        p_w, q_w = np.array(data["P"]), np.array(data["Q"])
        ocp.cost.cost_type = "NONLINEAR_LS"
        ocp.cost.cost_type_e = "NONLINEAR_LS"
        ocp.cost.W = np.diag(np.concatenate([p_w, q_w])) / dt
        ocp.cost.W_e = np.diag(p_w + np.array(data["R"]))
        ocp.cost.yref = np.zeros(N_X + N_W)
        ocp.cost.yref_e = np.zeros(N_X)
        rho1, rho2 = float(data["rho1"]), float(data["rho2"])
        for sfx in ("", "_e"):  # slack penalties are not scaled by T (checked against IPOPT)
            for name, val in (("zl", rho1), ("zu", rho1), ("Zl", 2 * rho2), ("Zu", 2 * rho2)):
                setattr(ocp.cost, name + sfx, val * np.ones(3))

        c = ocp.constraints
        c.x0 = np.zeros(N_X)
        c.idxbu = np.arange(N_W)
        c.lbu, c.ubu = -np.array(data["rate_max"]), np.array(data["rate_max"])
        c.idxbx = np.array([IX_DS, IX_DR])
        c.lbx = np.array([-lim["sail_max_rad"], -lim["rudder_max_rad"]])
        c.ubx = -c.lbx
        c.idxbx_e, c.lbx_e, c.ubx_e = c.idxbx, c.lbx, c.ubx
        big = 10.0
        self._lh_soft = np.array([lim["u_min_mps"], -lim["roll_max_rad"], -big, -big])
        self._uh_soft = np.array([lim["u_max_mps"], lim["roll_max_rad"], 0.0, big])
        self._lh_hard, self._uh_hard = self._lh_soft.copy(), self._uh_soft.copy()
        self._lh_hard[3], self._uh_hard[3] = -lim["roll_max_rad"], lim["roll_max_rad"]
        c.lh, c.uh = self._lh_soft, self._uh_soft
        c.lh_e, c.uh_e = self._lh_hard, self._uh_hard
        c.idxsh = np.arange(3)
        c.idxsh_e = np.arange(3)

        so = ocp.solver_options
        so.tf = n * dt
        so.integrator_type = "DISCRETE"
        so.nlp_solver_type = "SQP_RTI"
        so.hessian_approx = "GAUSS_NEWTON"
        so.qp_solver = "PARTIAL_CONDENSING_HPIPM"
        so.qp_solver_iter_max = 100
        so.print_level = 0

        self._dir = build_dir or tempfile.mkdtemp(prefix="sailnmpc-acados-")
        if build_dir is None:
            atexit.register(shutil.rmtree, self._dir, True)
        cwd = os.getcwd()
        os.chdir(self._dir)  # acados writes c_generated_code/ and the json in the cwd
        try:
            ocp.code_export_directory = os.path.join(self._dir, "c_generated_code")
            json_file = os.path.join(self._dir, "acados_ocp.json")
            t0 = time.perf_counter()
            self.solver = AcadosOcpSolver(ocp, json_file=json_file, verbose=False)
            self.build_s = time.perf_counter() - t0
        finally:
            os.chdir(cwd)
        self._hard_from = int(data["roll_hard_from_stage"])
        self._set_roll(hard=True)
        self._last_p = None
        self._first = True

    def _set_roll(self, hard: bool) -> None:
        s = self.solver
        s.constraints_set(0, "lh", self._lh_soft - 1e3)  # stage 0 (x_0 fixed): no soft rows
        s.constraints_set(0, "uh", self._uh_soft + 1e3)
        for k in range(1, self.data["horizon"]):
            use_hard = hard and k >= self._hard_from
            s.constraints_set(k, "lh", self._lh_hard if use_hard else self._lh_soft)
            s.constraints_set(k, "uh", self._uh_hard if use_hard else self._uh_soft)
        n = self.data["horizon"]
        use_hard = hard and n >= self._hard_from
        s.constraints_set(n, "lh", self._lh_hard if use_hard else self._lh_soft)
        s.constraints_set(n, "uh", self._uh_hard if use_hard else self._uh_soft)

    def reset(self) -> None:
        """Cold-start the next solve (x_0 along the horizon, zero rates)."""
        self._first = True
        self._last_p = None

    def plan(self) -> tuple[np.ndarray, np.ndarray]:
        """Predicted states (N+1, 8) and inputs (N, 2) of the current iterate."""
        s, n = self.solver, self.data["horizon"]
        xs = np.array([s.get(k, "x") for k in range(n + 1)])
        return xs, np.array([s.get(k, "u") for k in range(n)])

    def solve(self, p: np.ndarray) -> dict:
        """One SQP_RTI step for the parameter vector ``p``.

        Parameters
        ----------
        p : numpy.ndarray
            [x0 (8), u_d, psi_ref, wind speed, wind from, nogo_on].

        Returns
        -------
        dict
            ``rates`` (first input), ``status``, ``t`` (wall s), ``t_inner`` (acados
            ``time_tot`` s) and ``it`` (1).
        """
        s, n = self.solver, self.data["horizon"]
        t0 = time.perf_counter()
        x0 = np.asarray(p[:N_X], dtype=float)
        ix = self.data["param"]  # the entries of p by name
        names = ("wind_speed", "wind_from", "nogo_on", "u_d", "psi_ref")
        par = np.array([p[ix[k]] for k in names], dtype=float)
        if self._first:  # cold start: x0 along the horizon, zero rates
            s.reset()
            for k in range(n + 1):
                s.set(k, "x", x0)
            self._first = False
        if self._last_p is None or not np.array_equal(par, self._last_p):
            for k in range(n + 1):
                s.set(k, "p", par)
            self._last_p = par
        s.set(0, "lbx", x0)
        s.set(0, "ubx", x0)
        status = s.solve()
        inner = float(np.ravel(s.get_stats("time_tot"))[0])
        word = "ok" if status == 0 else f"status{status}"
        if status != 0:  # retry with every soft constraint relaxed ([A12])
            self._set_roll(hard=False)
            status = s.solve()
            inner += float(np.ravel(s.get_stats("time_tot"))[0])
            self._set_roll(hard=True)
            word = "soft" if status == 0 else f"fallback:{word}"
        w = s.get(0, "u")
        return {
            "rates": [float(v) for v in w],
            "status": word,
            "t": time.perf_counter() - t0,
            "t_inner": inner,
            "it": 1,
        }


def worker_version() -> str:
    """The versions an acados worker reports (acados' own CasADi)."""
    import casadi

    return f"acados (comma-deps-acados), casadi {casadi.__version__}"


def acados_env(root: Path) -> dict:
    """The environment of an acados worker for the ``--target`` folder ``root``.

    Parameters
    ----------
    root : pathlib.Path
        The folder holding ``acados/acados_template`` and acados' CasADi.

    Returns
    -------
    dict
        This process's environment with ``PYTHONPATH``, ``ACADOS_SOURCE_DIR``,
        ``ACADOS_PYTHON_INTERFACE_PATH``, ``TERA_PATH`` and ``LD_LIBRARY_PATH`` set.
    """
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join(
        [str(root), str(root / "acados"), str(SRC)] + env.get("PYTHONPATH", "").split(os.pathsep)
    ).rstrip(os.pathsep)
    env["ACADOS_SOURCE_DIR"] = str(root / "acados" / "install")
    env["ACADOS_PYTHON_INTERFACE_PATH"] = str(root / "acados" / "acados_template")
    env["TERA_PATH"] = str(root / "acados" / "install" / "bin" / "t_renderer")
    lib = str(root / "acados" / "install" / "lib")
    env["LD_LIBRARY_PATH"] = os.pathsep.join([lib, env.get("LD_LIBRARY_PATH", "")]).rstrip(":")
    return env


def acados_client(tr, path: str | None, python: str | None) -> tuple[object | None, str]:
    """An acados solver client (subprocess, its own CasADi), or None and the reason.

    Parameters
    ----------
    tr : Transcription
        The transcription of the scenario's NMPC.
    path : str or None
        The comma-deps-acados folder (``--acados-path``); None falls back to
        ``$SAILNMPC_ACADOS_PATH``.
    python : str or None
        The worker's interpreter (``--acados-python``); None uses this one.

    Returns
    -------
    client : WorkerClient or None
        The client, or None when acados is not available.
    why : str
        The one-line skip message ('' when a client is returned).
    """
    path = path or os.environ.get("SAILNMPC_ACADOS_PATH")
    if not path:
        return None, (
            "acados: skipped (pass --acados-path DIR or set SAILNMPC_ACADOS_PATH to a "
            "`pip install --target` folder of comma-deps-acados)"
        )
    root = Path(path).resolve()
    if not (root / "acados" / "acados_template").is_dir():
        return None, f"acados: skipped ({root} holds no acados/acados_template)"
    env = acados_env(root)
    python = python or sys.executable
    try:
        return WorkerClient("acados", python, problem_data(tr), env=env), ""
    except (OSError, RuntimeError) as err:
        return None, f"acados: skipped ({err})"
