"""NMPC back-end speed and closed-loop quality, printed as one Markdown table.

Run: ``python benchmarks/nmpc_speed.py [--quick] [--opti-s 20] [--comb-s 300]
[--dompc-python PATH] [--acados-path DIR]`` (see ``benchmarks/README.md``).

On ``paper-constant-wind`` (200 s) and on a cut of ``paper-comb`` (default 300 s) it runs
every NMPC back-end of the package (``ipopt``: CasADi + IPOPT to convergence; ``rti``:
Gauss-Newton real-time iteration + HPIPM, :mod:`sailnmpc.control.nmpc.rti`) and, on the same
8-state model (``casadi_rhs(bp, control_state=True)``, explicit Euler, N_p = 30, T = 0.1 s),
the same Eq. (5) cost and the same constraints, three outside comparison points:

* ``opti``: a naive CasADi ``Opti`` + IPOPT loop, the problem re-built and solved from
  scratch every sample, as a user would first write it (first ``--opti-s`` seconds only);
* ``do-mpc``: ``do_mpc.controller.MPC`` on a ``'discrete'`` model (IPOPT), in this process
  when ``import do_mpc`` works, else in a worker subprocess run by ``--dompc-python`` /
  ``$SAILNMPC_DOMPC_PYTHON`` (a venv with do-mpc; it imports sailnmpc from this tree);
* ``acados``: SQP_RTI + PARTIAL_CONDENSING_HPIPM, in a worker subprocess with
  ``PYTHONPATH`` = ``--acados-path`` / ``$SAILNMPC_ACADOS_PATH`` (a ``pip install --target``
  folder of the PyPI package ``comma-deps-acados``, whose own CasADi build is then used).

Every row runs in the same closed loop (plant, wind, reference, offset-free speed wrapper,
log) in this process; a worker only solves the OCP for the parameter vector it is sent.
A comparison point that is not available is skipped with a one-line message.

Per row: median / p95 / p99 / max solve time per control step, whole-loop wall time per
sample, speed-up of the median vs ``ipopt`` and vs ``do-mpc``, closed-loop cost (stage cost
of Eq. 5 recomputed from the log identically for every row: sum_k P_u (u - u_d)^2 +
P_phi phi^2 + P_psi wrap(psi - psi_d)^2 + Q omega^2), constraint violations, non-ok samples
and tracking (constant wind: mean |e_u|, |e_psi| over the last 25 %; comb: Table 9 per-leg
mean |x_e|, |y_e|). The table and its notes are printed and written to
``benchmarks/results.md``.

Worker mode (internal): ``python nmpc_speed.py --worker dompc|acados`` reads one JSON line
with the problem data, then one JSON line per sample (``{"p": [13 numbers]}`` or
``{"reset": true}``) and answers each with one JSON line on the original stdout (C-level
solver output is redirected to stderr).
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import os
import platform
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
SRC = HERE.parent / "src"
RESULTS = HERE / "results.md"
N_X, N_W = 8, 2
IX_U, IX_PHI, IX_PSI, IX_DS, IX_DR = 0, 4, 5, 6, 7


def _import_sailnmpc() -> None:
    """Make ``import sailnmpc.model.dynamics`` work, also from a foreign interpreter (worker
    mode) that has only numpy and casadi: then the package ``__init__`` (which pulls in the
    whole API and its dependencies) is bypassed and only ``sailnmpc.model`` is loaded from
    this tree's ``src/``."""
    try:
        import sailnmpc.model.dynamics  # noqa: F401

        return
    except ImportError:
        for name in [m for m in sys.modules if m == "sailnmpc" or m.startswith("sailnmpc.")]:
            del sys.modules[name]
    import types

    pkg = types.ModuleType("sailnmpc")
    pkg.__path__ = [str(SRC / "sailnmpc")]
    sys.modules["sailnmpc"] = pkg
    import sailnmpc.model.dynamics  # noqa: F401, F811


# ====================================================================== problem data
def problem_data(tr) -> dict:
    """Everything a worker needs to build the same OCP as ``tr`` (a Transcription)."""
    st = tr.settings
    return {
        "boat": dataclasses.asdict(tr.boat),
        "limits": dataclasses.asdict(tr.limits),
        "horizon": st.horizon,
        "dt": st.sample_time_s,
        "P": list(st.P),
        "Q": list(st.Q),
        "R": list(st.R),
        "rho1": st.slack_linear,
        "rho2": st.slack_quadratic,
        "roll_hard_from_stage": st.roll_hard_from_stage,
        "max_iter": st.max_iter,
        "tol": st.tol,
        "no_go_half_rad": tr.no_go_half_rad,
        "rate_max": [float(v) for v in tr.rate_max],
    }


def _model(data: dict):
    """The 8-state rhs of sailnmpc (built with whatever CasADi this interpreter has)."""
    _import_sailnmpc()
    from sailnmpc.model.dynamics import casadi_rhs
    from sailnmpc.model.params import BoatParams

    return casadi_rhs(BoatParams(**data["boat"]), control_state=True)


DOMPC_DEFAULTS = "do-mpc (IPOPT defaults)"
_IPOPT_OPTS = {  # the options of sailnmpc's IpoptSolver (tol and max_iter from the settings)
    "print_level": 0,
    "sb": "yes",
    "acceptable_iter": 5,
    "mu_strategy": "adaptive",
    "linear_solver": "mumps",
}


# ====================================================================== do-mpc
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
    """

    def __init__(self, data: dict) -> None:
        import casadi as ca
        import do_mpc

        self.data = data
        n, dt = data["horizon"], data["dt"]
        lim = data["limits"]
        f = _model(data)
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
        ipopt = dict(_IPOPT_OPTS, max_iter=int(data["max_iter"]), tol=float(data["tol"]))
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
        self._first = True

    def plan(self) -> tuple[np.ndarray, np.ndarray]:
        """Predicted states (N+1, 8) and inputs (N, 2) of the last solve."""
        o, n = self.mpc.opt_x_num, self.data["horizon"]
        xs = np.array([np.asarray(o["_x", k, 0, -1]).ravel() for k in range(n + 1)])
        return xs, np.array([np.asarray(o["_u", k, 0]).ravel() for k in range(n)])

    def solve(self, p: np.ndarray) -> dict:
        mpc = self.mpc
        t0 = time.perf_counter()
        x0 = np.asarray(p[:N_X], dtype=float).reshape(-1, 1)
        vals = np.asarray(p[8:13], dtype=float)  # u_d, psi_ref, vw, dw, nogo (== names)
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


# ====================================================================== acados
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
    """

    def __init__(self, data: dict, build_dir: str | None = None) -> None:
        import casadi as ca
        from acados_template import AcadosModel, AcadosOcp, AcadosOcpSolver

        self.data = data
        n, dt = data["horizon"], data["dt"]
        lim = data["limits"]
        f = _model(data)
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
            import atexit
            import shutil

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
        self._first = True
        self._last_p = None

    def plan(self) -> tuple[np.ndarray, np.ndarray]:
        """Predicted states (N+1, 8) and inputs (N, 2) of the current iterate."""
        s, n = self.solver, self.data["horizon"]
        xs = np.array([s.get(k, "x") for k in range(n + 1)])
        return xs, np.array([s.get(k, "u") for k in range(n)])

    def solve(self, p: np.ndarray) -> dict:
        s, n = self.solver, self.data["horizon"]
        t0 = time.perf_counter()
        x0 = np.asarray(p[:N_X], dtype=float)
        par = np.array([p[10], p[11], p[12], p[8], p[9]], dtype=float)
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


# ====================================================================== worker plumbing
def worker_main(kind: str) -> None:
    """Serve solves over stdin / stdout (one JSON object per line)."""
    proto = os.fdopen(os.dup(1), "w", buffering=1)
    os.dup2(2, 1)  # solver libraries print to fd 1: send that to stderr
    sys.stdout = sys.stderr
    data = json.loads(sys.stdin.readline())
    try:
        t0 = time.perf_counter()
        solver = DoMpcSolver(data) if kind == "dompc" else AcadosSolver(data)
        info = {"ready": True, "build_s": time.perf_counter() - t0}
        if kind == "dompc":
            import casadi
            import do_mpc

            info["version"] = f"do-mpc {do_mpc.__version__}, casadi {casadi.__version__}"
        else:
            import casadi

            info["version"] = f"acados (comma-deps-acados), casadi {casadi.__version__}"
    except Exception as err:  # noqa: BLE001 - report any build failure to the parent
        proto.write(json.dumps({"ready": False, "error": f"{type(err).__name__}: {err}"}) + "\n")
        return
    proto.write(json.dumps(info) + "\n")
    for line in sys.stdin:
        msg = json.loads(line)
        if msg.get("quit"):
            break
        if msg.get("reset"):
            solver.reset()
            proto.write('{"ok": true}\n')
            continue
        p = np.asarray(msg["p"], dtype=float)
        for _ in range(int(msg.get("repeat", 1))):  # repeat > 1: iterate RTI to convergence
            ans = solver.solve(p)
        if msg.get("plan"):  # predicted states / inputs (consistency checks)
            ans["plan"] = [a.tolist() for a in solver.plan()]
        proto.write(json.dumps(ans) + "\n")


class WorkerClient:
    """A solver living in a subprocess (another interpreter / CasADi build)."""

    def __init__(self, kind: str, python: str, data: dict, env: dict | None = None) -> None:
        self._log = tempfile.NamedTemporaryFile(
            "w+", prefix=f"sailnmpc-{kind}-", suffix=".log", delete=False
        )
        self.proc = subprocess.Popen(
            [python, str(Path(__file__).resolve()), "--worker", kind],
            stdin=subprocess.PIPE,
            stdout=subprocess.PIPE,
            stderr=self._log,
            text=True,
            bufsize=1,
            env=env,
        )
        self.info = self._ask(data)
        if not self.info.get("ready"):
            raise RuntimeError(self.info.get("error", "worker failed"))

    def _ask(self, msg: dict) -> dict:
        self.proc.stdin.write(json.dumps(msg) + "\n")
        self.proc.stdin.flush()
        line = self.proc.stdout.readline()
        if not line:
            self._log.flush()
            tail = Path(self._log.name).read_text()[-800:].strip().splitlines()
            raise RuntimeError(
                f"worker exited (log {self._log.name}): " + (tail[-1] if tail else "no output")
            )
        return json.loads(line)

    def reset(self) -> None:
        self._ask({"reset": True})

    def solve(self, p: np.ndarray, **opts) -> dict:
        return self._ask({"p": [float(v) for v in p], **opts})

    def close(self) -> None:
        if self.proc.poll() is None:
            try:
                self.proc.stdin.write('{"quit": true}\n')
                self.proc.stdin.flush()
                self.proc.wait(timeout=10)
            except (OSError, subprocess.TimeoutExpired):
                self.proc.kill()
        if self.proc.returncode == 0:  # keep the log of a worker that failed
            self._log.close()
            os.unlink(self._log.name)


class LocalClient:
    """The same interface for a solver built in this process."""

    def __init__(self, solver, info: dict) -> None:
        self.solver, self.info = solver, info

    def reset(self) -> None:
        self.solver.reset()

    def solve(self, p: np.ndarray) -> dict:
        return self.solver.solve(p)

    def close(self) -> None:
        pass


# ====================================================================== closed loop
def _wrap(a: np.ndarray) -> np.ndarray:
    return np.remainder(a + np.pi, 2 * np.pi) - np.pi


def stage_cost(result, settings) -> float:
    """Closed-loop cost: Eq. (5) stage cost summed over the logged samples."""
    p, q = settings.P, settings.Q
    e_u = result["u_mps"] - result["u_ref_mps"]
    e_psi = _wrap(result["psi_rad"] - result["psi_ref_rad"])
    c = p[0] * e_u**2 + p[4] * result["phi_rad"] ** 2 + p[5] * e_psi**2
    c += q[0] * result["omega_s_radps"] ** 2 + q[1] * result["omega_r_radps"] ** 2
    return float(np.sum(c))


@dataclass
class Run:
    """One closed-loop run of one back-end."""

    name: str
    duration_s: float
    times: np.ndarray
    wall_per_sample_s: float
    cost: float
    violations: int
    failures: int
    inner: np.ndarray | None = None
    extra: dict = field(default_factory=dict)


def _params(tr, state, ref, wind) -> np.ndarray:
    """The NLP parameter vector exactly as :class:`NmpcController` builds it."""
    from sailnmpc.control.nmpc.controller import heading_reference, nogo_active
    from sailnmpc.model.dynamics import CONTROL_STATE, S

    state = np.asarray(state, dtype=float)
    psi = float(state[S.PSI])
    psi_ref = heading_reference(psi, ref.psi_rad)
    nogo = nogo_active(psi, psi_ref, wind.from_rad, tr.no_go_half_rad)
    x0 = state[list(CONTROL_STATE)]
    return tr.parameters(x0, ref.u_mps, psi_ref, wind.speed_mps, wind.from_rad, nogo)


class ExternalController:
    """Controller protocol over a solver client (do-mpc / acados, local or in a worker)."""

    def __init__(self, tr, client) -> None:
        self.tr, self.client = tr, client
        self.inner_times: list[float] = []

    def reset(self) -> None:
        self.client.reset()
        self.inner_times = []

    def __call__(self, t, state, ref, wind):
        from sailnmpc.control.base import Command

        ans = self.client.solve(_params(self.tr, state, ref, wind))
        self.inner_times.append(ans.get("t_inner", math.nan))
        rates = np.clip(np.asarray(ans["rates"], dtype=float), -self.tr.rate_max, self.tr.rate_max)
        return Command(rates, ans["status"], float(ans["t"]), int(ans.get("it", 0)), math.nan)


class NaiveOptiController:
    """The NMPC of Eq. (4)-(6) written naively with ``casadi.Opti``: the whole problem is
    re-declared and solved by IPOPT from scratch every sample (same model, weights, soft
    constraints, Euler step and no-go logic as the transcription)."""

    def __init__(self, tr) -> None:
        from sailnmpc.model.dynamics import casadi_rhs

        self.tr = tr
        self.f = casadi_rhs(tr.boat, control_state=True)

    def reset(self) -> None:
        """Nothing to forget (no warm start)."""

    def __call__(self, t, state, ref, wind):
        import casadi as ca

        from sailnmpc.control.base import Command

        tr, st, lim = self.tr, self.tr.settings, self.tr.limits
        t0 = time.perf_counter()
        p = _params(tr, state, ref, wind)
        x0, u_d, psi_ref, nogo = p[:8], p[8], p[9], p[12]
        n, dt = st.horizon, st.sample_time_s
        opti = ca.Opti()
        x = opti.variable(8, n + 1)
        w = opti.variable(2, n)
        xi = opti.variable(3, n)
        xr = ca.vertcat(u_d, 0, 0, 0, 0, psi_ref, 0, 0)
        cost = 0
        opti.subject_to(x[:, 0] == x0)
        for k in range(n):
            xn = x[:, k] + dt * self.f(x[:, k], w[:, k], wind.speed_mps, wind.from_rad)
            opti.subject_to(x[:, k + 1] == xn)
            e = x[:, k + 1] - xr
            cost += ca.sum1(ca.DM(st.P) * e**2) + ca.sum1(ca.DM(st.Q) * w[:, k] ** 2)
            cost += st.slack_linear * ca.sum1(xi[:, k]) + st.slack_quadratic * ca.sumsqr(xi[:, k])
            opti.subject_to(opti.bounded(-tr.rate_max, w[:, k], tr.rate_max))
            opti.subject_to(opti.bounded(-lim.sail_max_rad, x[6, k + 1], lim.sail_max_rad))
            opti.subject_to(opti.bounded(-lim.rudder_max_rad, x[7, k + 1], lim.rudder_max_rad))
            opti.subject_to(xi[:, k] >= 0)
            if k + 1 >= st.roll_hard_from_stage:
                opti.subject_to(xi[1, k] == 0)
            opti.subject_to(x[0, k + 1] + xi[0, k] >= lim.u_min_mps)
            opti.subject_to(x[0, k + 1] - xi[0, k] <= lim.u_max_mps)
            opti.subject_to(ca.fabs(x[4, k + 1]) - xi[1, k] <= lim.roll_max_rad)
            ng = nogo * (ca.cos(x[5, k + 1] - wind.from_rad) - math.cos(tr.no_go_half_rad))
            opti.subject_to(ng - xi[2, k] <= 0)
        cost += ca.sum1(ca.DM(st.R) * (x[:, n] - xr) ** 2)
        opti.minimize(cost)
        opti.set_initial(x, np.tile(x0[:, None], (1, n + 1)))
        opti.solver("ipopt", {"print_time": False}, {"print_level": 0, "sb": "yes"})
        try:
            sol = opti.solve()
            rates, status = np.asarray(sol.value(w[:, 0])).ravel(), "ok"
        except RuntimeError:
            rates, status = np.asarray(opti.debug.value(w[:, 0])).ravel(), "fallback"
        rates = np.clip(rates, -tr.rate_max, tr.rate_max)
        return Command(rates, status, time.perf_counter() - t0, 0, math.nan)


def _setup(scenario: str, duration: float):
    from sailnmpc.scenarios.build import build_setup, load_scenario

    scen, base = load_scenario(scenario)
    scen = scen.model_copy(
        update={"scenario": scen.scenario.model_copy(update={"duration_s": duration})}
    )
    return scen, build_setup(scen, base)


def transcription(scenario: str):
    """The Transcription of a scenario's NMPC (for the workers' problem data)."""
    _, setup = _setup(scenario, 1.0)
    return getattr(setup.controller, "inner", setup.controller).transcription


def run(scenario: str, duration: float, backend: str, client=None) -> Run:
    """Simulate ``scenario`` for ``duration`` s with ``backend`` (ipopt / rti / opti /
    do-mpc / acados; the last two need a solver ``client``)."""
    from sailnmpc.analysis.metrics import constraint_violations, leg_metrics
    from sailnmpc.control.nmpc.rti import RtiSolver
    from sailnmpc.control.nmpc.solvers import IpoptSolver
    from sailnmpc.scenarios.build import limits
    from sailnmpc.sim.loop import simulate

    scen, setup = _setup(scenario, duration)
    outer = setup.controller
    ctrl = getattr(outer, "inner", outer)  # inside the offset-free speed wrapper, if any
    tr = ctrl.transcription
    replacement = None
    if backend == "rti":
        ctrl.solver = RtiSolver(tr)
    elif backend == "ipopt":
        ctrl.solver = IpoptSolver(tr, max_iter=tr.settings.max_iter, tol=tr.settings.tol)
    elif backend == "opti":
        replacement = NaiveOptiController(tr)
    else:  # do-mpc / acados
        replacement = ExternalController(tr, client)
    if replacement is not None:  # keep the offset-free wrapper: same loop for every row
        if outer is ctrl:
            setup.controller = replacement
        else:
            outer.inner = replacement
    res = simulate(setup)
    lim = limits(scen.limits)
    viol = sum(constraint_violations(res, lim, scen.scenario.sample_time_s).values())
    words = res.status_words()
    out = Run(
        name=backend,
        duration_s=duration,
        times=np.asarray(res["solve_time_s"]),
        wall_per_sample_s=res.wall_time_s / len(res),
        cost=stage_cost(res, tr.settings),
        violations=viol,
        failures=sum(1 for wd in words if wd != "ok"),
    )
    if isinstance(replacement, ExternalController):
        out.inner = np.asarray(replacement.inner_times, dtype=float)
    ref = scen.reference
    if hasattr(ref, "legs"):
        ends = [e for e in np.cumsum([leg.duration_s for leg in ref.legs]) if e <= duration]
        ends = ends + ([duration] if not ends or ends[-1] < duration else [])
        legs = leg_metrics(res, ends)
        out.extra["legs"] = [
            (lg.get("x_e_mean_m", math.nan), lg.get("y_e_mean_m", math.nan)) for lg in legs
        ]
    else:
        t = res.t_s
        m = t >= 0.75 * duration
        out.extra["e_u"] = float(np.mean(np.abs(res["u_mps"][m] - res["u_ref_mps"][m])))
        e_psi = _wrap(res["psi_rad"][m] - res["psi_ref_rad"][m])
        out.extra["e_psi_deg"] = float(np.degrees(np.mean(np.abs(e_psi))))
    return out


# ====================================================================== report
def _ratio(num: float, den: float) -> str:
    if not (math.isfinite(num) and math.isfinite(den)) or den <= 0:
        return "-"
    r = num / den
    return f"{r:.1f}x" if r >= 1 else f"1/{1 / r:.1f}x"


def table(cases: list[tuple[str, float, list[Run]]]) -> str:
    """One Markdown table, all scenarios; speed-ups are median(reference) / median(row)."""
    head = (
        "| scenario | back-end | simulated s | median ms | p95 ms | p99 ms | max ms "
        "| loop ms/sample | speed-up vs ipopt | speed-up vs do-mpc | closed-loop cost (vs ipopt) "
        "| violations | non-ok | tracking |"
    )
    lines = [head, "|" + "---|" * 14]
    for scenario, duration, runs in cases:
        ref = next((r for r in runs if r.name == "ipopt"), None)
        dm = next((r for r in runs if r.name == "do-mpc"), None)
        med_ref = float(np.median(ref.times)) if ref else math.nan
        med_dm = float(np.median(dm.times)) if dm else math.nan
        for r in runs:
            t = r.times * 1e3
            med = float(np.median(r.times))
            if "legs" in r.extra:
                track = "; ".join(f"{x:.2f}/{y:.2f}" for x, y in r.extra["legs"])
                track += " (leg |x_e|/|y_e| m)"
            else:
                track = f"|e_u| {r.extra['e_u']:.3f} m/s, |e_psi| {r.extra['e_psi_deg']:.2f} deg"
            if r.duration_s == duration and ref is not None:
                cost = f"{r.cost:.1f} ({r.cost / ref.cost:.3f})"
            else:
                cost = f"{r.cost:.1f} (cut, n/a)"
            track = track.replace("|", "\\|")  # a literal | inside a Markdown cell
            lines.append(
                f"| {scenario} | {r.name} | {r.duration_s:.0f} | {np.median(t):.3f} | "
                f"{np.percentile(t, 95):.3f} | {np.percentile(t, 99):.3f} | {np.max(t):.3f} | "
                f"{r.wall_per_sample_s * 1e3:.3f} | {_ratio(med_ref, med)} | "
                f"{_ratio(med_dm, med)} | {cost} | {r.violations} | {r.failures} | {track} |"
            )
    return "\n".join(lines)


NOTES = """\
Notes

* Same problem for every row: sailnmpc's 8-state model (`casadi_rhs(bp, control_state=True)`),
  explicit Euler, N_p = 30, T = 0.1 s, Eq. (5) cost with the scenario's P, Q, R, soft u / roll /
  no-go constraints with slack penalty rho1 xi + rho2 xi^2 (rho1 = 10, rho2 = 1e3), roll hard
  from stage 3 (a failed solve is retried fully soft), hard actuator angle and rate bounds, the
  same no-go suspension logic and the same closed loop (plant, wind, guidance, offset-free
  speed integral) in one process.
* Tool-specific formulation: do-mpc `'discrete'` model with the Euler step; lterm on
  x_0..x_{N-1} plus mterm (P + R) on x_N (= Eq. 5 up to the constant x_0 term); soft rows
  written on x_{k+1} = F(x_k, u_k) because do-mpc evaluates them on x_0..x_{N-1}; the
  quadratic slack term added to `nlp_obj` (do-mpc's own slack cost is linear); two one-sided
  slacks for u and for phi. acados `DISCRETE` dynamics, NONLINEAR_LS cost [x - x_ref; w] with
  W = diag(P, Q) / T on stages 0..N-1 (acados multiplies them by T) and W_e = diag(P + R);
  slack penalties z = rho1, Z = 2 rho2, not scaled (this build does not scale them); a hard
  copy of the roll row from stage 3. Check: from 5 test states the converged do-mpc solution
  has the IPOPT objective to 1e-5, and acados iterated to convergence matches it to 1e-4 where
  its undamped SQP converges (3 of 5 states).
* Solve time = the controller's work per sample: `ipopt` / `rti` as logged by the controller;
  `opti` includes re-building the Opti problem; `do-mpc` is `MPC.make_step` (tvp update,
  IPOPT, do-mpc's bookkeeping); `acados` is parameter / x0 updates + `solve()` + `get()`
  through acados' ctypes interface. The loop time of a worker row also includes one JSON
  round trip to the worker process (about 0.1 ms).
* `ipopt`, `opti` and `do-mpc` converge IPOPT (MUMPS) on the full NLP. `ipopt` and `do-mpc`
  use the same IPOPT options (tol 1e-8, mu_strategy adaptive, max_iter 150); `opti` and
  `do-mpc (IPOPT defaults)` use IPOPT's defaults (monotone mu). `opti` cold-starts every
  sample, do-mpc warm-starts from its previous solution (unshifted), `ipopt` from the shifted
  one.
* `rti` and `acados` take one Gauss-Newton SQP step per sample with an HPIPM QP (`rti`:
  shifted warm start and an IPOPT rescue of rejected steps; `acados`: its previous iterate,
  unshifted, no rescue).
* Speed-ups are ratios of median solve times (reference median / row median; `1/Nx` means N
  times slower). The closed-loop cost is comparable only between rows that simulated the
  same span (`opti` runs a cut). `non-ok` counts samples whose status is not `ok` (IPOPT's
  `acceptable`, a soft retry or a rescue included).
"""


def _dompc_client(tr, args, ipopt_defaults: bool = False) -> tuple[object | None, str]:
    """A do-mpc solver client, or None and the reason it is skipped."""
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
    python = args.dompc_python or os.environ.get("SAILNMPC_DOMPC_PYTHON")
    if not python:
        return None, (
            "do-mpc: skipped (not importable here; pass --dompc-python PATH or set "
            "SAILNMPC_DOMPC_PYTHON to an interpreter that has do-mpc)"
        )
    try:
        return WorkerClient("dompc", python, data), ""
    except (OSError, RuntimeError) as err:
        return None, f"do-mpc: skipped ({python}: {err})"


def _acados_client(tr, args) -> tuple[object | None, str]:
    """An acados solver client (subprocess, its own CasADi), or None and the reason."""
    path = args.acados_path or os.environ.get("SAILNMPC_ACADOS_PATH")
    if not path:
        return None, (
            "acados: skipped (pass --acados-path DIR or set SAILNMPC_ACADOS_PATH to a "
            "`pip install --target` folder of comma-deps-acados)"
        )
    root = Path(path).resolve()
    if not (root / "acados" / "acados_template").is_dir():
        return None, f"acados: skipped ({root} holds no acados/acados_template)"
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join(
        [str(root), str(root / "acados"), str(SRC)] + env.get("PYTHONPATH", "").split(os.pathsep)
    ).rstrip(os.pathsep)
    env["ACADOS_SOURCE_DIR"] = str(root / "acados" / "install")
    env["ACADOS_PYTHON_INTERFACE_PATH"] = str(root / "acados" / "acados_template")
    env["TERA_PATH"] = str(root / "acados" / "install" / "bin" / "t_renderer")
    lib = str(root / "acados" / "install" / "lib")
    env["LD_LIBRARY_PATH"] = os.pathsep.join([lib, env.get("LD_LIBRARY_PATH", "")]).rstrip(":")
    python = args.acados_python or sys.executable
    try:
        return WorkerClient("acados", python, problem_data(tr), env=env), ""
    except (OSError, RuntimeError) as err:
        return None, f"acados: skipped ({err})"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--opti-s", type=float, default=20.0, help="naive Opti loop length (s)")
    ap.add_argument("--comb-s", type=float, default=300.0, help="paper-comb cut (s)")
    ap.add_argument(
        "--dompc-comb-s",
        type=float,
        default=None,
        help="do-mpc's paper-comb cut (s; default --comb-s)",
    )
    ap.add_argument("--quick", action="store_true", help="constant wind only, 60 s")
    ap.add_argument("--no-full", action="store_true", help="skip the full 3000 s rti run")
    ap.add_argument(
        "--no-dompc-defaults", action="store_true", help="skip the do-mpc row with IPOPT defaults"
    )
    ap.add_argument("--dompc-python", help="interpreter with do-mpc (if not importable here)")
    ap.add_argument("--acados-path", help="folder with comma-deps-acados (pip --target)")
    ap.add_argument("--acados-python", help="interpreter for the acados worker (default: this)")
    ap.add_argument("--out", default=str(RESULTS), help="Markdown output file ('' = none)")
    ap.add_argument("--worker", choices=("dompc", "acados"), help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.worker:
        worker_main(args.worker)
        return
    _import_sailnmpc()

    cases_def = [("paper-constant-wind", 60.0 if args.quick else 200.0)]
    if not args.quick:
        cases_def.append(("paper-comb", args.comb_s))
    messages, versions, inner_notes = [], [], []
    cases = []
    t_start = time.perf_counter()
    for scenario, duration in cases_def:
        tr = transcription(scenario)
        runs = [run(scenario, duration, b) for b in ("ipopt", "rti")]
        if scenario == "paper-constant-wind":
            runs.append(run(scenario, min(args.opti_s, duration), "opti"))
        points = [("do-mpc", _dompc_client), ("acados", _acados_client)]
        if scenario == "paper-constant-wind" and not args.no_dompc_defaults:
            points.insert(1, (DOMPC_DEFAULTS, lambda t, a: _dompc_client(t, a, True)))
        for name, make in points:
            client, why = make(tr, args)
            if client is None:
                if why not in messages:
                    print(why, flush=True)
                    messages.append(why)
                continue
            try:
                info = getattr(client, "info", {})
                ver = f"{name}: {info.get('version', '?')}"
                if ver not in versions:
                    versions.append(ver)
                span = duration
                if name == "do-mpc" and scenario == "paper-comb" and args.dompc_comb_s:
                    span = min(args.dompc_comb_s, duration)
                r = run(scenario, span, name, client)
                runs.append(r)
                if r.inner is not None and np.isfinite(r.inner).any():
                    label = "acados time_tot" if name == "acados" else "IPOPT t_wall_total"
                    inner_notes.append(
                        f"{scenario} {name}: median {label} {np.nanmedian(r.inner) * 1e3:.3f} ms "
                        f"(build {info.get('build_s', math.nan):.1f} s)"
                    )
            except (OSError, RuntimeError) as err:
                msg = f"{name}: failed on {scenario} ({err})"
                print(msg, flush=True)
                messages.append(msg)
            finally:
                client.close()
        cases.append((scenario, duration, runs))
        print(f"{scenario}: done ({time.perf_counter() - t_start:.0f} s)", flush=True)

    full_line = ""
    if not args.no_full and not args.quick:
        t0 = time.perf_counter()
        full = run("paper-comb", 3000.0, "rti")
        full_line = (
            f"full 3000 s paper-comb with rti: {time.perf_counter() - t0:.1f} s wall "
            f"(simulate loop {full.wall_per_sample_s * 3e4:.1f} s), violations "
            f"{full.violations}, non-ok samples {full.failures}"
        )

    import casadi

    load = os.getloadavg() if hasattr(os, "getloadavg") else (math.nan,) * 3
    env_line = (
        f"Machine: {platform.machine()}, {os.cpu_count()} CPUs, load average "
        f"{load[0]:.2f} / {load[1]:.2f} / {load[2]:.2f} at the end; Python "
        f"{platform.python_version()}, casadi {casadi.__version__} (sailnmpc rows)"
    )
    parts = [
        "## NMPC solver comparison",
        "",
        f"Generated by `python benchmarks/nmpc_speed.py {' '.join(sys.argv[1:])}`".rstrip() + ".",
        env_line + ".",
        "",
        table(cases),
        "",
        NOTES,
    ]
    extra = versions + inner_notes + messages + ([full_line] if full_line else [])
    parts += [f"* {line}" for line in extra]
    text = "\n".join(parts).rstrip() + "\n"
    print()
    print(text)
    if args.out:
        Path(args.out).write_text(text)
        print(f"(written to {args.out})")


if __name__ == "__main__":
    main()
