"""Stage-wise convexification of the exact-Hessian SQP step.

With the exact Hessian of the Lagrangian, ``H_k = 2 J_r' J_r + sum_i lam_i d2 g_i`` of stage
``k`` (w.r.t. ``[U_k, X_k]``), the QP of one SQP step of the NLP of
:class:`~sailnmpc.control.nmpc.transcription.Transcription` is non-convex where the constraint
curvature outweighs the Gauss-Newton part: the dynamics of the sail force (its thrust has a
maximum in the sail angle, paper Eq. A-4) and the no-go row ``cos(psi - psi_tw)``. The
structured QP solver needs convex stage blocks, so each indefinite block is replaced by a
positive-definite one (:class:`~.options.Convexification`):

* ``modified-cholesky`` (the default): ``H_k + E_k = P' L D L' P``, the modified Cholesky
  factorisation of Gill, Murray and Wright (1981, *Practical Optimization* 4.4.2.2; Nocedal
  and Wright, *Numerical Optimization* 3.4), symmetric pivoting on the largest remaining
  diagonal and ``d_j = max(|c_jj|, theta_j^2 / beta^2, margin)`` (``c_jj`` the pivot of the
  Schur complement, ``theta_j`` the largest entry below it, ``beta^2 = max(gamma, xi / nu,
  eps_mach)`` from the largest diagonal ``gamma`` and off-diagonal ``xi`` entry, ``nu =
  sqrt(n^2 - 1)``). ``E_k`` is diagonal and non-negative; one factorisation per block.
* ``eigen-clip``: ``H_k -> V diag(max(lambda, margin)) V'`` (``H_k = V diag(lambda) V'``), the
  nearest such matrix in the Frobenius norm, the "eigen-clip" of CasADi's ``sqpmethod`` and
  the ``PROJECT`` regularisation of acados; an eigen-decomposition per block.

Rows without off-diagonal entries (the rate inputs) are clipped on their diagonal, and a
block already positive definite beyond ``margin`` (Cholesky test of ``H_k - margin I``) is
left unchanged, so at a local minimum with positive-definite stage blocks the fixed point is
the NLP's. Both run in compiled C (``stage_clip.c``, built once and cached by
:func:`sailnmpc.codegen.compiled_library`, one ``ctypes`` call for all stages); without a C
compiler NumPy does the same, batched over the stages.
"""

from __future__ import annotations

import ctypes
from pathlib import Path

import numpy as np

from sailnmpc.codegen import compiled_library
from sailnmpc.control.nmpc.options import Convexification

#: the ``method`` argument of ``sailnmpc_stage_clip``
_C_METHOD = {Convexification.EIGEN_CLIP: 0, Convexification.MODIFIED_CHOLESKY: 1}


class StageBlocks:
    """In-place convexification of HPIPM's stage cost blocks ``[R S; S' Q]``.

    The blocks live column-major in one flat buffer (the output of the QP-data Function);
    stages with fewer variables (stage 0 has no state, stage N no input) are padded with an
    identity so that all blocks go through one batched NumPy computation.

    Parameters
    ----------
    offsets : dict
        ``offsets[name][k]``: offset of block ``name`` (``"R"``, ``"S"``, ``"Q"``) of stage
        ``k`` in the buffer.
    n_u, n_x : list of int
        Input and state dimension of each stage.
    margin : float
        Smallest eigenvalue kept / smallest pivot (units of the cost per squared step).
    compiled : bool
        Use the compiled C routine when a compiler is available (else, and with False, NumPy).
    method : Convexification
        Modified Cholesky or eigenvalue clipping (module docstring).
    """

    def __init__(
        self,
        offsets: dict,
        n_u: list[int],
        n_x: list[int],
        margin: float = 1e-6,
        compiled: bool = True,
        *,
        method: Convexification,
    ) -> None:
        self.margin = float(margin)
        self.method = Convexification(method)
        m = max(a + b for a, b in zip(n_u, n_x, strict=True))
        if m > 16:
            raise ValueError(f"StageBlocks: stage blocks up to 16 x 16 (got {m})")
        stages = len(n_u)
        src = np.full((stages, m, m), -1, dtype=np.intp)
        for k, (nu, nx) in enumerate(zip(n_u, n_x, strict=True)):
            for i in range(nu):
                for j in range(nu):
                    src[k, i, j] = offsets["R"][k] + i + nu * j
                for j in range(nx):  # S is nu x nx (column-major): H[u_i, x_j] = H[x_j, u_i]
                    src[k, i, nu + j] = src[k, nu + j, i] = offsets["S"][k] + i + nu * j
            for i in range(nx):
                for j in range(nx):
                    src[k, nu + i, nu + j] = offsets["Q"][k] + i + nx * j
        self._pad = src < 0
        self._src = np.where(self._pad, 0, src)
        self._eye = np.broadcast_to(np.eye(m), src.shape)
        self._diag = np.eye(m, dtype=bool)
        self._live = ~self._pad.all(axis=2)  # the rows of each stage that are not padding
        # write back each buffer entry once (R, Q full; S from its upper-right copy)
        keep = ~self._pad
        for k, nu in enumerate(n_u):
            keep[k, nu:, :nu] = False
        self._keep = keep
        self._c_src = np.ascontiguousarray(src, dtype=np.intc)
        c_margin, c_method = ctypes.c_double(self.margin), _C_METHOD[self.method]
        self._c_args = (self._c_src.ctypes.data, stages, m, c_margin, c_method)
        lib = compiled_library(Path(__file__).with_name("stage_clip.c")) if compiled else None
        self._c_clip = None if lib is None else lib.sailnmpc_stage_clip
        if self._c_clip is not None:
            self._c_clip.restype = ctypes.c_int
            self._c_clip.argtypes = [ctypes.c_void_p, ctypes.c_void_p, ctypes.c_int, ctypes.c_int]
            self._c_clip.argtypes += [ctypes.c_double, ctypes.c_int]

    @property
    def is_compiled(self) -> bool:
        """Whether :meth:`clip` runs the compiled C routine."""
        return self._c_clip is not None

    def clip(self, buf: np.ndarray) -> int:
        """Convexify every stage block of ``buf`` (float64, contiguous) in place at
        ``margin``; returns the number of stages that were changed (0, and ``buf``
        untouched, when a block is not finite; -1 if an eigenvalue iteration of the C
        routine did not converge, the QP is then not convex)."""
        if self._c_clip is not None:
            out = int(self._c_clip(buf.ctypes.data, *self._c_args))
            return 0 if out == -1 else max(out, -1)  # -1 (C): not finite, untouched
        h = np.where(self._pad, self._eye, buf[self._src])
        if not np.isfinite(h).all():  # leave it to the QP solver to fail cleanly
            return 0
        # rows without off-diagonal entries: clipped on their diagonal, identity below
        coupled = (np.where(self._diag, 0.0, h) != 0.0).any(axis=2) & self._live
        lone = ~coupled & self._live
        diag = np.einsum("kii->ki", h)
        low_lone = lone & (diag < self.margin)
        both = coupled[:, :, None] & coupled[:, None, :]
        sub = np.where(both, h, self._eye)  # the coupled sub-blocks, identity elsewhere
        lam = np.linalg.eigvalsh(sub)
        indefinite = np.where(coupled.any(axis=1), lam[:, 0] <= self.margin, False)
        changed = indefinite | low_lone.any(axis=1)
        if not changed.any():
            return 0
        out = h[changed]
        if indefinite.any():
            fix = sub[indefinite]
            if self.method is Convexification.MODIFIED_CHOLESKY:
                fixed = modified_cholesky(fix, coupled[indefinite], self.margin)
            else:
                lam_i, vec = np.linalg.eigh(fix)
                fixed = (vec * np.maximum(lam_i, self.margin)[:, None, :]) @ vec.transpose(0, 2, 1)
            sel = indefinite[changed]
            out[sel] = np.where(both[indefinite], fixed, out[sel])
        ks, ii = np.nonzero(low_lone[changed])
        out[ks, ii, ii] = self.margin
        keep = self._keep[changed]
        buf[self._src[changed][keep]] = out[keep]  # only the changed stages are rewritten
        return int(changed.sum())


def modified_cholesky(h: np.ndarray, rows: np.ndarray, margin: float) -> np.ndarray:
    """``P' L D L' P = h + E`` (Gill, Murray and Wright; module docstring) of each block of
    ``h`` (``(K, m, m)``) on its sub-block ``rows`` (``(K, m)`` bool; the other rows and
    columns must hold the identity and are returned as they are)."""
    blocks, m, _ = h.shape
    n = rows.sum(axis=1)
    diag = np.einsum("kii->ki", h)
    gamma = np.max(np.where(rows, np.abs(diag), 0.0), axis=1)
    both = rows[:, :, None] & rows[:, None, :] & ~np.eye(m, dtype=bool)
    xi = np.max(np.where(both, np.abs(h), 0.0), axis=(1, 2))
    nu = np.sqrt(np.maximum(n * n - 1.0, 1.0))
    beta2 = np.maximum(gamma, np.maximum(xi / nu, np.finfo(float).eps))
    c, low = h.copy(), np.zeros_like(h)
    d = np.ones((blocks, m))
    perm = np.tile(np.arange(m), (blocks, 1))
    ar = np.arange(blocks)[:, None]
    for j in range(m):  # an identity row pivots as any other (d = 1) and couples to nothing
        cd = np.abs(np.einsum("kii->ki", c)[:, j:])
        q = j + np.argmax(cd, axis=1)  # the first largest, as in C
        idx = np.tile(np.arange(m), (blocks, 1))
        idx[:, j], idx[ar[:, 0], q] = q, j
        c = np.take_along_axis(c, idx[:, :, None], axis=1)  # rows j, q swapped
        c = np.take_along_axis(c, idx[:, None, :], axis=2)  # columns j, q swapped
        low = np.take_along_axis(low, idx[:, :, None], axis=1)
        perm = np.take_along_axis(perm, idx, axis=1)
        col = c[:, j + 1 :, j]
        theta = np.max(np.abs(col), axis=1) if j + 1 < m else np.zeros(blocks)
        d[:, j] = np.maximum(np.abs(c[:, j, j]), np.maximum(theta**2 / beta2, margin))
        low[:, j, j] = 1.0
        low[:, j + 1 :, j] = col / d[:, j, None]
        c[:, j + 1 :, j + 1 :] -= low[:, j + 1 :, j, None] * col[:, None, :]
    fact = (low * d[:, None, :]) @ low.transpose(0, 2, 1)
    out = np.empty_like(fact)
    out[ar[:, :, None], perm[:, :, None], perm[:, None, :]] = fact
    return out
