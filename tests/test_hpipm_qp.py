"""Direct HPIPM driver (:mod:`sailnmpc.control.nmpc.hpipm_qp`): the same QP step as the
CasADi ``conic`` path, usable multipliers, clean failure on an infeasible QP."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from sailnmpc.control.nmpc.conic_qp import ConicQp
from sailnmpc.control.nmpc.hpipm_qp import HpipmQp
from sailnmpc.control.nmpc.options import (
    Convexification,
    Fallback,
    HpipmMode,
    HpipmOptions,
    RtiOptions,
)
from sailnmpc.control.nmpc.problem import X0, Param
from sailnmpc.control.nmpc.rti import RtiSolver
from sailnmpc.control.nmpc.solvers import IpoptSolver
from sailnmpc.core.status import SolveStatus
from sailnmpc.sim.loop import simulate
from tests.test_rti import _nmpc, _setup

#: tolerances of a fully converged HPIPM solve (relative IPM form: all residuals checked)
TIGHT = HpipmOptions(
    mode=HpipmMode.SPEED,
    warm_start=False,
    iter_max=100,
    tol_comp=1e-11,
    tol_stat=1e-11,
    tol_eq=1e-11,
    tol_ineq=1e-11,
)
#: the same in HPIPM's ``speed_abs`` mode
TIGHT_ABS = dataclasses.replace(TIGHT, mode=HpipmMode.SPEED_ABS)
NO_FALLBACK = RtiOptions(fallback=Fallback.NONE)


@pytest.fixture(scope="module")
def points():
    """Transcription and linearisation points (w, p) of the primary QP from a short closed
    loop, plus one point with active speed and no-go slacks and one with a roll overshoot."""
    _, setup = _setup(6.0)
    ctrl = _nmpc(setup)
    tr = ctrl.transcription
    solver = RtiSolver(tr)
    ctrl.solver = solver
    rec = []
    qp = solver._qps[False]
    step = qp.step
    qp.step = lambda w, p, lam=None: rec.append((w.copy(), p.copy())) or step(w, p, lam)
    simulate(setup)
    pts = [rec[0], rec[len(rec) // 2], rec[-1]]
    w, p = rec[0]
    active = p.copy()
    x0 = active[X0]  # a view
    x0[0] = tr.limits.u_max_mps + 0.3  # x0 faster than u_max
    # heading (and its reference) inside the no-go zone, no-go constraint on
    x0[5] = active[Param.PSI_REF] = active[Param.WIND_FROM] + 0.2
    active[Param.NOGO_ON] = 1.0
    w, p = rec[-1]
    rolled = p.copy()
    rolled[X0][4] = tr.limits.roll_max_rad + math.radians(3.0)  # x0 heeled beyond 25 deg
    return tr, pts, (rec[0][0], active), (w, rolled)


def _compare(tr, ubw, w, p):
    """Steps of the direct driver (converged) and of CasADi conic + qpOASES (exact active
    set, the NLP's shared slacks) from ``w``; returns both and the driver."""
    w = np.clip(w, tr.lbw, ubw)
    new = HpipmQp(tr, ubw, options=TIGHT)
    ok_new, w_new = new.step(w, p)
    ok_ref, w_ref = ConicQp(tr, ubw, "qpoases", 1e-6, True).step(w, p)
    assert ok_new and ok_ref
    return w, w_new, w_ref, new


@pytest.mark.parametrize("soft", [False, True])
def test_step_matches_conic_path(points, soft):
    tr, pts, _, _ = points
    ubw = tr.ubw_soft if soft else tr.ubw
    for w0, p in pts[1:] if soft else pts:
        w, w_new, w_ref, _ = _compare(tr, ubw, w0, p)
        assert np.max(np.abs(w_new - w_ref)) <= 1e-5 * np.max(np.abs(w_ref - w))


def test_step_with_active_slacks(points):
    """Speed and no-go slacks active (hard roll bound set), then the roll slack (soft set);
    HPIPM's separate lower/upper slacks: one of each pair is zero, the other is the NLP's."""
    tr, _, (w0, p_active), (w1, p_rolled) = points
    for ubw, w, p, slot in ((tr.ubw, w0, p_active, [0, 2]), (tr.ubw_soft, w1, p_rolled, [1])):
        w, w_new, w_ref, new = _compare(tr, ubw, w, p)
        assert np.max(np.abs(w_new - w_ref)) <= 1e-5 * np.max(np.abs(w_ref - w))
        assert np.all(tr.slacks(w_ref)[:, slot].max(axis=0) > 1e-3), "slacks not active"
        sa, sb = new._lay.slack.src, new._lay.slack_b.src  # (ls, us) of two-sided rows
        assert np.max(np.minimum(new.sol[sa], new.sol[sb])[sa != sb]) < 1e-9
        lam_lg = new._lay.sol_off["lam_lg"]  # no-go row: its infinite lower side is masked
        assert all(new.sol[lam_lg[k] + 2] == 0.0 for k in range(1, tr.horizon + 1))


def test_fixed_point_multipliers_are_ipopts(points):
    """From IPOPT's solution the step is zero and the multipliers are IPOPT's (the no-go
    rows are degenerate while the constraint is off: row and slack-bound multipliers then
    only have a fixed sum); the dynamics multipliers need ``comp_dual_sol_eq``."""
    tr, pts, _, _ = points
    w0, p = pts[0]
    ref = IpoptSolver(tr).solve(p, w0)
    assert ref.success
    rows = np.ones(tr.n_g, dtype=bool)
    rows[8 + 13 * np.arange(tr.horizon) + 8 + 4] = p[Param.NOGO_ON] != 0.0
    for extra in ({"comp_dual_sol_eq": 1}, {}):
        qp = HpipmQp(tr, tr.ubw, options=dataclasses.replace(TIGHT_ABS, **extra))
        ok, w_new = qp.step(ref.w, p)
        assert ok and np.max(np.abs(w_new - ref.w)) < 1e-5
        lam, scale, check = qp.multipliers(tr.n_g), np.max(np.abs(ref.lam_g)), rows.copy()
        if not extra:  # speed_abs computes no equality duals: dynamics and X_0 rows are 0
            gap = 8 + 13 * np.arange(tr.horizon)[:, None] + np.arange(8)
            gap = np.r_[np.arange(8), gap.ravel()]
            assert np.all(lam[gap] == 0.0)
            check[gap] = False
        assert np.max(np.abs(lam - ref.lam_g)[check]) < 1e-6 * scale


def test_infeasible_qp_fails_cleanly(points):
    """A heel the hard roll bound cannot recover from: no crash, ``ok`` False, and the next
    (feasible) QP of the same object succeeds again (cold restart after a failure)."""
    tr, pts, _, _ = points
    w, p = pts[-1]
    bad = p.copy()
    bad[X0][4], bad[X0][2] = math.radians(40.0), 1.0  # 40 deg heel, rolling on at 1 rad/s
    qp = HpipmQp(tr, tr.ubw)
    ok, w_new = qp.step(np.clip(w, tr.lbw, tr.ubw), bad)
    assert not ok and not qp.stats["success"] and qp.stats["return_status"] != "success"
    assert w_new.shape == w.shape
    ok, _ = qp.step(np.clip(w, tr.lbw, tr.ubw), p)
    assert ok and qp.stats["success"]
    res = RtiSolver(tr, NO_FALLBACK).solve(bad, w)
    assert res.status is SolveStatus.QPFAIL and not res.success
    assert RtiSolver(tr, NO_FALLBACK).solve(bad, w, soft=True).success


def test_exact_hessian_blocks_are_the_lagrangian_hessian(points):
    """At IPOPT's solution with IPOPT's multipliers, the exact-Hessian stage blocks (before
    clipping) are the blocks of CasADi's Hessian of ``f + lam_g' g`` (plus ``eps I``), and one
    step stays at the solution."""
    import casadi as ca

    tr, pts, _, _ = points
    w0, p = pts[1]
    ref = IpoptSolver(tr).solve(p, w0)
    assert ref.success
    qp = HpipmQp(tr, tr.ubw, options=TIGHT_ABS, exact_hessian=True)
    ok, w_new = qp.step(ref.w, p, ref.lam_g)
    assert ok and np.max(np.abs(w_new[tr.idx_u[0]] - ref.w[tr.idx_u[0]])) < 1e-6
    assert qp.clipped > 0  # the Lagrangian Hessian is indefinite here: clipping is needed
    qp.data.inputs[0][:], qp.data.inputs[1][:], qp.data.inputs[2][:] = ref.w, p, ref.lam_g
    qp.data()  # the blocks as computed, before clipping
    lam = ca.SX.sym("lam", tr.n_g)
    lag = tr.objective + ca.dot(lam, tr.g)
    hess = ca.Function("h", [tr.w, tr.p, lam], [ca.hessian(lag, tr.w)[0]])
    h = np.asarray(hess(ref.w, p, ref.lam_g))
    lay, buf, eps = qp._lay, qp.data.outputs[0], 1e-6
    for k in (1, tr.horizon // 2, tr.horizon - 1):
        xk, uk = tr.idx_x[k], tr.idx_u[k]
        nu, nx = len(uk), len(xk)
        r_blk = buf[lay.off["R"][k] : lay.off["R"][k] + nu * nu].reshape(nu, nu, order="F")
        s_blk = buf[lay.off["S"][k] : lay.off["S"][k] + nu * nx].reshape(nu, nx, order="F")
        q_blk = buf[lay.off["Q"][k] : lay.off["Q"][k] + nx * nx].reshape(nx, nx, order="F")
        scale = np.max(np.abs(h[np.ix_(xk, xk)]))
        assert np.allclose(r_blk, h[np.ix_(uk, uk)] + eps * np.eye(nu), atol=1e-9 * scale)
        assert np.allclose(s_blk, h[np.ix_(uk, xk)], atol=1e-9 * scale)
        assert np.allclose(q_blk, h[np.ix_(xk, xk)] + eps * np.eye(nx), atol=1e-9 * scale)


def test_stage_blocks_clip_eigenvalues():
    """Eigenvalue clipping (analytic): an indefinite block becomes V max(lambda, m) V'; a
    positive-definite block is left bitwise unchanged; the padded stages 0 and N too."""
    from sailnmpc.control.nmpc.convexify import StageBlocks

    rng = np.random.default_rng(3)
    n_u, n_x = [2, 2, 0], [0, 3, 3]
    sizes = {"R": [a * a for a in n_u], "S": [a * b for a, b in zip(n_u, n_x, strict=True)]}
    sizes["Q"] = [b * b for b in n_x]
    offsets, pos = {k: [0, 0, 0] for k in sizes}, 0
    for k in range(3):
        for name in ("R", "S", "Q"):
            offsets[name][k] = pos
            pos += sizes[name][k]
    v, _ = np.linalg.qr(rng.normal(size=(5, 5)))
    lam = np.array([-2.0, 0.5, 1.0, 3.0, -1e-3])
    h1 = v @ np.diag(lam) @ v.T  # stage 1: indefinite [R S; S' Q]
    h0 = np.array([[2.0, 0.3], [0.3, 1.0]])  # stage 0: R only, PD
    h2 = np.diag([1.0, -4.0, 2.0])  # stage 2: Q only, indefinite
    buf = np.zeros(pos)
    for k, h in ((0, h0), (1, h1), (2, h2)):
        nu, nx = n_u[k], n_x[k]
        buf[offsets["R"][k] : offsets["R"][k] + nu * nu] = h[:nu, :nu].ravel(order="F")
        buf[offsets["S"][k] : offsets["S"][k] + nu * nx] = h[:nu, nu:].ravel(order="F")
        buf[offsets["Q"][k] : offsets["Q"][k] + nx * nx] = h[nu:, nu:].ravel(order="F")
    before = buf.copy()
    blocks = StageBlocks(offsets, n_u, n_x, margin=0.1, method=Convexification.EIGEN_CLIP)
    assert blocks.clip(buf) == 2
    r0 = slice(offsets["R"][0], offsets["R"][0] + 4)
    assert np.array_equal(buf[r0], before[r0])
    want1 = v @ np.diag(np.maximum(lam, 0.1)) @ v.T
    got1 = np.zeros((5, 5))
    got1[:2, :2] = buf[offsets["R"][1] : offsets["R"][1] + 4].reshape(2, 2, order="F")
    got1[:2, 2:] = buf[offsets["S"][1] : offsets["S"][1] + 6].reshape(2, 3, order="F")
    got1[2:, :2] = got1[:2, 2:].T
    got1[2:, 2:] = buf[offsets["Q"][1] : offsets["Q"][1] + 9].reshape(3, 3, order="F")
    assert np.allclose(got1, want1, atol=1e-12)
    q2 = buf[offsets["Q"][2] : offsets["Q"][2] + 9].reshape(3, 3, order="F")
    assert np.allclose(q2, np.diag([1.0, 0.1, 2.0]), atol=1e-12)
    again = buf.copy()
    blocks.clip(again)  # now convex: a second clip changes nothing beyond rounding
    assert np.allclose(again, buf, atol=1e-12)


def _layout(n_u: list[int], n_x: list[int]) -> tuple[dict, int]:
    """Offsets of the R, S, Q blocks of each stage in one buffer, and its size."""
    offsets: dict = {"R": [], "S": [], "Q": []}
    pos = 0
    for nu, nx in zip(n_u, n_x, strict=True):
        for name, size in (("R", nu * nu), ("S", nu * nx), ("Q", nx * nx)):
            offsets[name].append(pos)
            pos += size
    return offsets, pos


def _write(buf: np.ndarray, offsets: dict, nu: int, nx: int, k: int, h: np.ndarray) -> None:
    """Stage ``k``'s block ``h = [R S; S' Q]`` into ``buf`` (column-major)."""
    buf[offsets["R"][k] : offsets["R"][k] + nu * nu] = h[:nu, :nu].ravel(order="F")
    buf[offsets["S"][k] : offsets["S"][k] + nu * nx] = h[:nu, nu:].ravel(order="F")
    buf[offsets["Q"][k] : offsets["Q"][k] + nx * nx] = h[nu:, nu:].ravel(order="F")


def _read(buf: np.ndarray, offsets: dict, nu: int, nx: int, k: int) -> np.ndarray:
    """Stage ``k``'s block ``[R S; S' Q]`` from ``buf``."""
    h = np.zeros((nu + nx, nu + nx))
    h[:nu, :nu] = buf[offsets["R"][k] : offsets["R"][k] + nu * nu].reshape(nu, nu, order="F")
    h[:nu, nu:] = buf[offsets["S"][k] : offsets["S"][k] + nu * nx].reshape(nu, nx, order="F")
    h[nu:, :nu] = h[:nu, nu:].T
    h[nu:, nu:] = buf[offsets["Q"][k] : offsets["Q"][k] + nx * nx].reshape(nx, nx, order="F")
    return h


@pytest.mark.parametrize("compiled", [True, False])
def test_stage_blocks_modified_cholesky(compiled):
    """Modified Cholesky (Gill, Murray, Wright): [[1, 2], [2, 1]] (eigenvalues 3, -1) becomes
    [[2 sqrt(3), 2], [2, 2 / sqrt(3) + c]] with c = 1 - 4 / (2 sqrt(3)) < 0 flipped to |c|
    (beta^2 = 2 / sqrt(3)); a random indefinite block changes by a non-negative diagonal
    only, into a positive-definite one; a positive-definite block is left unchanged."""
    from sailnmpc.control.nmpc.convexify import StageBlocks

    rng = np.random.default_rng(5)
    a = rng.normal(size=(6, 6))
    blocks_in = [np.array([[1.0, 2.0], [2.0, 1.0]]), a + a.T, a @ a.T + np.eye(6)]
    n_u, n_x = [0, 2, 2], [2, 4, 4]
    offsets, size = _layout(n_u, n_x)
    buf = np.zeros(size)

    def block(b: np.ndarray, k: int) -> np.ndarray:
        return _read(b, offsets, n_u[k], n_x[k], k)

    for k, h in enumerate(blocks_in):
        _write(buf, offsets, n_u[k], n_x[k], k, h)
    method = Convexification.MODIFIED_CHOLESKY
    blocks = StageBlocks(offsets, n_u, n_x, 1e-6, compiled, method=method)
    if compiled and not blocks.is_compiled:
        pytest.skip("no C compiler")
    got = buf.copy()
    assert blocks.clip(got) == 2
    r3 = math.sqrt(3.0)
    c = 1.0 - 4.0 / (2.0 * r3)
    assert np.allclose(block(got, 0), [[2.0 * r3, 2.0], [2.0, 2.0 / r3 + abs(c)]], atol=1e-14)
    e = block(got, 1) - blocks_in[1]
    assert np.allclose(e, np.diag(np.diag(e)), atol=1e-12) and np.all(np.diag(e) >= -1e-12)
    assert np.linalg.eigvalsh(block(got, 1))[0] > 0.0
    assert np.array_equal(block(got, 2), block(buf, 2))


@pytest.mark.parametrize("method", ["eigen-clip", "modified-cholesky"])
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_compiled_stage_clip_matches_numpy(seed, method):
    """The compiled convexification (Cholesky skip; eigenvalues + inverse iteration, or the
    pivoted modified Cholesky) gives the matrices of the batched NumPy one: random
    indefinite, convex and decoupled-input blocks, and a block with a repeated negative
    eigenvalue (a cluster)."""
    from sailnmpc.control.nmpc.convexify import StageBlocks

    rng = np.random.default_rng(seed)
    n_u, n_x = [2] * 6 + [0], [0] + [8] * 6
    offsets, size = _layout(n_u, n_x)
    buf = np.zeros(size)
    for k, (nu, nx) in enumerate(zip(n_u, n_x, strict=True)):
        a = rng.normal(size=(nu + nx, nu + nx))
        h = [a + a.T, a @ a.T + np.eye(nu + nx)][k % 2]
        if k == 3:  # decoupled inputs (the rates of the NLP)
            h[:nu, :] = h[:, :nu] = 0.0
            h[0, 0], h[1, 1] = -0.5, 2.0
        if k == 5:  # eigenvalue -1 twice
            v, _ = np.linalg.qr(a)
            h = v @ np.diag([-1.0, -1.0, *np.linspace(0.5, 3.0, nu + nx - 2)]) @ v.T
        _write(buf, offsets, nu, nx, k, h)
    fast = StageBlocks(offsets, n_u, n_x, 1e-6, method=method)
    ref = StageBlocks(offsets, n_u, n_x, 1e-6, False, method=method)
    if not fast.is_compiled:
        pytest.skip("no C compiler")
    got, want = buf.copy(), buf.copy()
    assert fast.clip(got) == ref.clip(want) >= 4
    assert np.allclose(got, want, rtol=0.0, atol=1e-10 * np.max(np.abs(buf)))
    bad = buf.copy()
    bad[offsets["Q"][2]] = np.nan
    assert fast.clip(bad) == 0  # a non-finite block: nothing written
    assert np.array_equal(np.delete(bad, offsets["Q"][2]), np.delete(buf, offsets["Q"][2]))
