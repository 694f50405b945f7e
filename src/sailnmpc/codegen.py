"""C code generation for CasADi Functions, compiled once and cached on disk.

:func:`compiled` turns a CasADi Function into an equivalent one backed by generated C,
compiled with the system C compiler (``cc``, or ``$CC``) and cached under
``$SAILNMPC_CACHE`` (default ``~/.cache/sailnmpc``), keyed by a hash of the generated code,
so the compile cost is paid once per boat/horizon configuration. Without a compiler, or
with ``SAILNMPC_NO_CODEGEN=1``, the original (interpreted) Function is returned.
:func:`compiled_library` builds a hand-written C file of the package the same way (the
stage-block convexification of the exact-Hessian RTI, :mod:`~sailnmpc.control.nmpc.convexify`).

:class:`BufferedFunction` evaluates a Function through CasADi's zero-copy buffer interface
(NumPy arrays bound once), which removes most of the per-call Python overhead.
"""

from __future__ import annotations

import ctypes
import hashlib
import os
import shutil
import subprocess
import tempfile
from collections.abc import Callable
from pathlib import Path
from typing import Any, Protocol, cast

import casadi as ca
import numpy as np


def cache_dir() -> Path:
    """Folder of compiled functions (``$SAILNMPC_CACHE`` or ``~/.cache/sailnmpc``)."""
    return Path(os.environ.get("SAILNMPC_CACHE", Path.home() / ".cache" / "sailnmpc"))


def _compiler() -> str | None:
    if os.environ.get("SAILNMPC_NO_CODEGEN"):
        return None
    return shutil.which(os.environ.get("CC", "cc")) or shutil.which("gcc")


def compiled(fun: ca.Function, flags: tuple[str, ...] = ("-O2",)) -> ca.Function:
    """A compiled equivalent of ``fun`` (or ``fun`` itself when no compiler is available)."""
    if _compiler() is None:
        return fun
    name = fun.name()
    gen = ca.CodeGenerator(f"{name}.c", {"with_header": False})
    gen.add(fun)
    lib = _build(name, gen.dump(), flags, ca.CasadiMeta.version())
    return fun if lib is None else ca.external(name, str(lib))


def compiled_library(source: Path, flags: tuple[str, ...] = ("-O2",)) -> ctypes.CDLL | None:
    """The C file ``source`` compiled to a shared library (cached like :func:`compiled`) and
    loaded with ``ctypes``; None without a compiler or when the build fails."""
    lib = _build(source.stem, source.read_text(), flags, "")
    return None if lib is None else ctypes.CDLL(str(lib))


def _build(name: str, code: str, flags: tuple[str, ...], salt: str) -> Path | None:
    """Compile C ``code`` once into ``cache_dir()/name_<hash>.so``; its path (None when no
    compiler is available or the build fails)."""
    cc = _compiler()
    if cc is None:
        return None
    key = hashlib.sha256((code + " ".join(flags) + salt).encode()).hexdigest()[:20]
    folder = cache_dir()
    lib = folder / f"{name}_{key}.so"
    if not lib.exists():
        try:
            folder.mkdir(parents=True, exist_ok=True)
            with tempfile.TemporaryDirectory(dir=folder) as tmp:
                src = Path(tmp) / f"{name}.c"
                src.write_text(code)
                out = Path(tmp) / "lib.so"
                subprocess.run(
                    [cc, *flags, "-fPIC", "-shared", str(src), "-o", str(out), "-lm"],
                    check=True,
                    capture_output=True,
                )
                os.replace(out, lib)
        except (OSError, subprocess.CalledProcessError):
            return None
    return lib


class ArgBuffer(Protocol):
    """A ``casadi.FunctionBuffer`` as its Python wrapper takes it: one buffer (a
    ``memoryview`` of a float64 array) per argument or result. (CasADi's stub lists the C++
    ``(pointer, size)`` pair; the wrapper takes both from the buffer.)"""

    def set_arg(self, i: int, a: memoryview, /) -> None: ...

    def set_res(self, i: int, a: memoryview, /) -> None: ...

    def stats(self) -> dict[str, Any]: ...


def function_buffer(fun: ca.Function) -> tuple[ArgBuffer, Callable[[], None]]:
    """The zero-copy buffer of ``fun`` and its evaluation call (``fun.buffer()``)."""
    buf, evaluate = fun.buffer()
    return cast(ArgBuffer, buf), evaluate


class BufferedFunction:
    """Zero-copy evaluation of a dense CasADi Function.

    ``inputs[i]`` and ``outputs[j]`` are NumPy arrays bound to the Function's arguments and
    results; fill the inputs in place, call the object, read the outputs.
    """

    def __init__(self, fun: ca.Function) -> None:
        self.fun = fun
        self.inputs = [np.zeros(fun.numel_in(i)) for i in range(fun.n_in())]
        self.outputs = [np.zeros(fun.numel_out(j)) for j in range(fun.n_out())]
        self._buf, self._eval = function_buffer(fun)
        for i, arr in enumerate(self.inputs):
            self._buf.set_arg(i, arr.data)
        for j, arr in enumerate(self.outputs):
            self._buf.set_res(j, arr.data)

    def __call__(self) -> None:
        self._eval()
