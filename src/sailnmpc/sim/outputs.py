"""Output folders as transactions, and interrupts that say what they left behind.

A run writes a complete new folder beside its target (``.NAME.tmp-XXXX``) and swaps it in
at the end with one atomic exchange (Linux ``renameat2(RENAME_EXCHANGE)``; elsewhere two
renames with SIGINT/SIGTERM deferred), so an interrupt at any point leaves either the old
folder or the new one, complete. A folder that already holds results is refused up front
unless ``force``, and is then replaced whole, never merged. Concurrent writers to one
target: the first takes the sibling lock ``.NAME.lock`` (``fcntl.flock``, released on
exit even after SIGKILL), the others get a one-line :class:`OutputError`.
"""

from __future__ import annotations

import contextlib
import ctypes
import errno
import fcntl
import glob
import os
import shutil
import signal
import tempfile
import threading
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import IO, Any

_AT_FDCWD = -100
_RENAME_EXCHANGE = 2
_SIGNALS = (signal.SIGINT, signal.SIGTERM)


class OutputError(OSError):
    """The output folder cannot be created, locked or written (one-line message)."""


class Interrupted(KeyboardInterrupt):
    """SIGINT or SIGTERM, with a message saying what the output folder holds now.

    Parameters
    ----------
    message : str
        E.g. ``"interrupted; out/x unchanged"`` or ``"interrupted; no output written"``.
    signum : int
        The signal (the CLI exits with ``128 + signum``).
    """

    def __init__(self, message: str, signum: int = signal.SIGINT) -> None:
        super().__init__(message)
        self.message = message
        self.signum = int(signum)


def signal_number(err: BaseException) -> int:
    """The signal behind a KeyboardInterrupt (SIGINT unless it says otherwise)."""
    return int(getattr(err, "signum", signal.SIGINT))


@contextlib.contextmanager
def sigterm_raises() -> Iterator[None]:
    """Within the block, SIGTERM raises :class:`Interrupted` (like Ctrl-C raises
    KeyboardInterrupt), so ``finally`` clauses clean up; a no-op outside the main thread."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return

    def raise_terminated(signum: int, frame: object) -> None:
        raise Interrupted("interrupted; no output written", signum)

    previous = signal.signal(signal.SIGTERM, raise_terminated)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)


@contextlib.contextmanager
def _signals_deferred() -> Iterator[list[int]]:
    """SIGINT and SIGTERM are recorded, not acted on, inside the block (main thread only);
    the caller reads the list of signals that arrived."""
    arrived: list[int] = []
    if threading.current_thread() is not threading.main_thread():
        yield arrived
        return
    previous = {s: signal.signal(s, lambda n, f: arrived.append(n)) for s in _SIGNALS}
    try:
        yield arrived
    finally:
        for s, handler in previous.items():
            signal.signal(s, handler)


def _exchange(a: Path, b: Path) -> bool:
    """Atomically swap two existing paths (Linux); ``False`` if the system cannot."""
    try:
        fn = ctypes.CDLL(None, use_errno=True).renameat2
    except (AttributeError, OSError):
        return False
    fn.argtypes = [ctypes.c_int, ctypes.c_char_p, ctypes.c_int, ctypes.c_char_p, ctypes.c_uint]
    if fn(_AT_FDCWD, os.fsencode(a), _AT_FDCWD, os.fsencode(b), _RENAME_EXCHANGE) == 0:
        return True
    code = ctypes.get_errno()
    if code in (errno.EINVAL, errno.ENOSYS, errno.ENOTSUP):
        return False
    raise OSError(code, os.strerror(code), str(b))


def _swap_in(new: Path, target: Path) -> None:
    """Make ``new`` the folder at ``target``; the previous ``target`` is deleted."""
    if not target.exists():
        os.rename(new, target)
        return
    if _exchange(new, target):
        shutil.rmtree(new)  # now the old folder
        return
    old = Path(tempfile.mkdtemp(prefix=f".{target.name}.old-", dir=target.parent))
    os.rename(target, old / "x")
    os.rename(new, target)
    shutil.rmtree(old)


class _Lock:
    """``fcntl.flock`` on the sibling file ``.NAME.lock``, removed on release."""

    def __init__(self, target: Path, shown: Path | None = None) -> None:
        self.path = target.parent / f".{target.name}.lock"
        self.target = target if shown is None else shown
        self.fd: int | None = None

    def acquire(self) -> None:
        for _ in range(10):
            fd = os.open(self.path, os.O_RDWR | os.O_CREAT | os.O_CLOEXEC, 0o644)
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except BlockingIOError:
                os.close(fd)
                raise OutputError(
                    f"{self.target}: another sailnmpc process is writing this folder"
                ) from None
            try:
                same = os.stat(self.path).st_ino == os.fstat(fd).st_ino
            except FileNotFoundError:
                same = False
            if same:  # not a lock file its previous holder had already removed
                self.fd = fd
                return
            os.close(fd)
        raise OutputError(f"{self.target}: cannot lock {self.path}")

    def release(self) -> None:
        if self.fd is not None:
            with contextlib.suppress(OSError):
                os.unlink(self.path)
            os.close(self.fd)
            self.fd = None


def holds_results(folder: Path) -> bool:
    """Whether ``folder`` exists and is not an empty folder."""
    if not folder.exists():
        return False
    return not folder.is_dir() or any(folder.iterdir())


def _remove_leftovers(target: Path) -> None:
    """Temporary siblings of ``target`` left by a killed writer (called under the lock)."""
    name = glob.escape(target.name)
    for pattern in (f".{name}.tmp-*", f".{name}.old-*"):
        for stale in target.parent.glob(pattern):
            shutil.rmtree(stale, ignore_errors=True)


def _make_parents(folder: Path) -> list[Path]:
    """Create ``folder`` and its missing parents; the created ones, deepest first."""
    made = []
    probe = folder
    while not probe.exists():
        made.append(probe)
        probe = probe.parent
    if not probe.is_dir():
        raise OutputError(f"{folder}: cannot create output folder ({probe} is not a folder)")
    for path in reversed(made):
        path.mkdir()
    return made


@contextlib.contextmanager
def output_transaction(target: Path, force: bool = False, lock: bool = True) -> Iterator[Path]:
    """Lock ``target``, yield an empty temporary sibling folder, swap it in on success.

    Parameters
    ----------
    target : Path
        The output folder. If it holds anything it is refused (before the caller does
        any work) unless ``force``; it is then replaced whole on success.
    force : bool
        Replace an existing folder.
    lock : bool
        Take the sibling lock (``False`` when the caller owns a lock covering ``target``,
        e.g. a campaign writing its run folders).

    Yields
    ------
    Path
        The temporary folder to write everything into.

    Raises
    ------
    OutputError
        ``target`` holds results (and not ``force``), is a file, is being written by
        another process, or cannot be created; or an ``OSError`` inside the block (a full
        disk, say), then naming ``target`` and the file when the system says which.
    Interrupted
        On SIGINT (KeyboardInterrupt) or SIGTERM (see :func:`sigterm_raises`) inside the
        block: the temporary folder is removed and the message says what ``target``
        holds (``"interrupted; out/x unchanged"`` or ``"interrupted; no output written"``).
    """
    shown = Path(target)  # as the user wrote it, for messages
    target = Path(os.path.abspath(shown))
    if target == Path.home() or Path.cwd().is_relative_to(target):
        raise OutputError(f"{shown}: refusing to replace the current folder, a parent or home")
    if target.exists() and not target.is_dir():
        raise OutputError(f"{shown}: exists and is not a folder")
    try:
        made = _make_parents(target.parent)
    except OutputError:
        raise
    except OSError as err:
        raise OutputError(f"{shown}: cannot create output folder: {err.strerror}") from None
    guard = _Lock(target, shown) if lock else None
    tmp = None
    existed = target.exists()
    committed = False
    try:
        try:
            if guard is not None:
                guard.acquire()
        except OSError as err:
            if isinstance(err, OutputError):
                raise
            raise OutputError(f"{shown}: cannot write output folder: {err.strerror}") from None
        if holds_results(target) and not force:
            raise OutputError(f"{shown}: holds earlier results; use --force to replace them")
        _remove_leftovers(target)
        try:
            tmp = Path(tempfile.mkdtemp(prefix=f".{target.name}.tmp-", dir=target.parent))
            tmp.chmod(0o755)
        except OSError as err:
            raise OutputError(f"{shown}: cannot write output folder: {err.strerror}") from None
        try:
            yield tmp
        except KeyboardInterrupt as err:
            state = f"{shown} unchanged" if existed else "no output written"
            raise Interrupted(f"interrupted; {state}", signal_number(err)) from None
        except OutputError:
            raise
        except OSError as err:  # a full disk, say: name the folder (and the file)
            where = f" ({Path(err.filename).name})" if err.filename else ""
            raise OutputError(
                f"{shown}: cannot write the results{where}: {err.strerror or err}"
            ) from None
        with _signals_deferred() as arrived:
            try:
                _swap_in(tmp, target)
            except OSError as err:
                raise OutputError(f"{shown}: cannot write: {err.strerror or err}") from None
            committed = True
        if arrived:
            raise Interrupted(f"interrupted; wrote {shown}/ (complete)", arrived[0])
    finally:
        if tmp is not None and tmp.exists():
            shutil.rmtree(tmp, ignore_errors=True)
        if guard is not None:
            guard.release()
        if not committed:
            for path in made:
                with contextlib.suppress(OSError):
                    path.rmdir()


@contextlib.contextmanager
def folder_lock(folder: Path) -> Iterator[None]:
    """Hold the lock of output folder ``folder`` (e.g. while updating a file in it, or
    while a campaign fills it); its parent is created if missing."""
    lock = _Lock(Path(os.path.abspath(folder)), Path(folder))
    try:
        lock.path.parent.mkdir(parents=True, exist_ok=True)
        lock.acquire()
    except OSError as err:
        if isinstance(err, OutputError):
            raise
        raise OutputError(f"{folder}: cannot lock: {err.strerror}") from None
    try:
        yield
    finally:
        lock.release()


@contextlib.contextmanager
def after_commit(target: Path) -> Iterator[None]:
    """An interrupt inside the block (after ``target`` was committed) says so."""
    try:
        yield
    except KeyboardInterrupt as err:
        if isinstance(err, Interrupted) and err.message.startswith("interrupted; wrote"):
            raise
        raise Interrupted(f"interrupted; wrote {target}/ (complete)", signal_number(err)) from None


def atomic_write(path: Path, writer: Callable[[IO[Any]], Any], binary: bool) -> None:
    """Write one file via a temporary file in the same directory, then ``os.replace``:
    ``writer(fh)`` fills the open temporary file (text or ``binary``)."""
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "wb" if binary else "w") as fh:
            writer(fh)
        os.chmod(tmp, 0o644)  # mkstemp makes it private; results are for reading
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


def check_writable(out_dir: Path) -> None:
    """Fail early (before a long run) if ``out_dir`` cannot be created or written."""
    out_dir = Path(out_dir)
    if out_dir.exists() and not out_dir.is_dir():
        raise OutputError(f"{out_dir}: exists and is not a folder")
    probe = out_dir.resolve()
    while not probe.exists():
        probe = probe.parent
    if not probe.is_dir():
        raise OutputError(f"{out_dir}: cannot create output folder ({probe} is not a folder)")
    try:
        with tempfile.TemporaryFile(dir=probe):
            pass
    except OSError as err:
        raise OutputError(f"{out_dir}: output folder is not writable: {err.strerror}") from None
