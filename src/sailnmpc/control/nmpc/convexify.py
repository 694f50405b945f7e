"""Stage-wise convexification of the exact-Hessian SQP step (eigenvalue clipping).

With the exact Hessian of the Lagrangian, ``H_k = 2 J_r' J_r + sum_i lam_i d2 g_i`` of stage
``k`` (w.r.t. ``[U_k, X_k]``), the QP of one SQP step of the NLP of
:class:`~sailnmpc.control.nmpc.transcription.Transcription` is non-convex where the constraint
curvature outweighs the Gauss-Newton part: the dynamics of the sail force (its thrust has a
maximum in the sail angle, paper Eq. A-4) and the no-go row ``cos(psi - psi_tw)``. The
structured QP solver needs convex stage blocks, so each block is replaced by

    H_k  ->  V diag(max(lambda, margin)) V'        (H_k = V diag(lambda) V')

the "eigen-clip" of CasADi's ``sqpmethod`` and the ``PROJECT`` regularisation of acados.
Where ``H_k`` is already positive definite beyond ``margin`` it is left unchanged, so at a
local minimum with a positive-definite reduced Hessian the fixed point is the NLP's.

The clipping runs in compiled C (``stage_clip.c``, built once and cached by
:func:`sailnmpc.codegen.compiled_library`, one ``ctypes`` call for all stages): rows without
off-diagonal entries (the rate inputs) are clipped on their diagonal, a Cholesky test of
``H_k - margin I`` skips a stage already convex, and the rest goes through a Householder /
implicit-QL eigen-decomposition with the low-rank update
``H_k += sum_{lambda_i < margin} (margin - lambda_i) v_i v_i'`` (the same matrix as the
formula above). Without a C compiler a batched ``numpy.linalg.eigh`` does the same.
"""

from __future__ import annotations

import ctypes
from pathlib import Path

import numpy as np

from sailnmpc.codegen import compiled_library


class StageBlocks:
    """In-place eigenvalue clipping of HPIPM's stage cost blocks ``[R S; S' Q]``.

    The blocks live column-major in one flat buffer (the output of the QP-data Function);
    stages with fewer variables (stage 0 has no state, stage N no input) are padded with an
    identity so that all blocks go through one batched ``numpy.linalg.eigh``.

    Parameters
    ----------
    offsets : dict
        ``offsets[name][k]``: offset of block ``name`` (``"R"``, ``"S"``, ``"Q"``) of stage
        ``k`` in the buffer.
    n_u, n_x : list of int
        Input and state dimension of each stage.
    margin : float
        Smallest eigenvalue kept (units of the cost per squared step).
    compiled : bool
        Use the compiled C routine when a compiler is available (else, and with False, NumPy).
    """

    def __init__(
        self,
        offsets: dict,
        n_u: list[int],
        n_x: list[int],
        margin: float = 1e-6,
        compiled: bool = True,
    ) -> None:
        self.margin = float(margin)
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
        # write back each buffer entry once (R, Q full; S from its upper-right copy)
        keep = ~self._pad
        for k, nu in enumerate(n_u):
            keep[k, nu:, :nu] = False
        self._keep = keep
        self._c_src = np.ascontiguousarray(src, dtype=np.intc)
        self._c_args = (self._c_src.ctypes.data, stages, m, ctypes.c_double(self.margin))
        lib = compiled_library(Path(__file__).with_name("stage_clip.c")) if compiled else None
        self._c_clip = None if lib is None else lib.sailnmpc_stage_clip
        if self._c_clip is not None:
            self._c_clip.restype = ctypes.c_int
            self._c_clip.argtypes = [ctypes.c_void_p, ctypes.c_void_p, ctypes.c_int, ctypes.c_int]
            self._c_clip.argtypes += [ctypes.c_double]

    @property
    def is_compiled(self) -> bool:
        """Whether :meth:`clip` runs the compiled C routine."""
        return self._c_clip is not None

    def clip(self, buf: np.ndarray) -> int:
        """Clip the eigenvalues of every stage block of ``buf`` (float64, contiguous) in
        place at ``margin``; returns the number of stages that were changed (0, and ``buf``
        untouched, when a block is not finite; -1 if an eigenvalue iteration of the C
        routine did not converge, the QP is then not convex)."""
        if self._c_clip is not None:
            out = int(self._c_clip(buf.ctypes.data, *self._c_args))
            return 0 if out == -1 else max(out, -1)  # -1 (C): not finite, untouched
        h = np.where(self._pad, self._eye, buf[self._src])
        if not np.isfinite(h).all():  # leave it to the QP solver to fail cleanly
            return 0
        lam, vec = np.linalg.eigh(h)
        low = lam < self.margin
        changed = low.any(axis=1)
        if not changed.any():
            return 0
        lam = np.maximum(lam[changed], self.margin)
        vec = vec[changed]
        h = (vec * lam[:, None, :]) @ vec.transpose(0, 2, 1)
        keep = self._keep[changed]
        buf[self._src[changed][keep]] = h[keep]  # only the changed stages are rewritten
        return int(changed.sum())
