"""Atomic output folders: everything is written into a temporary sibling folder and moved
into place only when complete, so a failure or Ctrl-C leaves no partial files."""

from __future__ import annotations

import contextlib
import os
import shutil
import tempfile
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import IO, Any


class OutputError(OSError):
    """The output folder cannot be created or written."""


@contextlib.contextmanager
def atomic_output_dir(out_dir: Path) -> Iterator[Path]:
    """Yield a temporary folder; on success its files replace those in ``out_dir``.

    On any exception (including KeyboardInterrupt) the temporary folder is removed and
    ``out_dir`` is left as it was; an ``OSError`` while writing (a full disk, say) becomes
    an :class:`OutputError` naming ``out_dir`` (and the file, when the system says which).
    """
    out_dir = Path(out_dir)
    parent = out_dir.resolve().parent
    try:
        parent.mkdir(parents=True, exist_ok=True)
        tmp = Path(tempfile.mkdtemp(prefix=f".{out_dir.name}.tmp-", dir=parent))
        tmp.chmod(0o755)
    except OSError as err:
        raise OutputError(f"{out_dir}: cannot write output folder: {err.strerror}") from None
    try:
        try:
            yield tmp
        except OutputError:
            raise
        except OSError as err:
            where = f" ({Path(err.filename).name})" if err.filename else ""
            raise OutputError(
                f"{out_dir}: cannot write the results{where}: {err.strerror or err}"
            ) from None
        if out_dir.exists() and not out_dir.is_dir():
            raise OutputError(f"{out_dir}: exists and is not a folder")
        if not out_dir.exists():
            os.replace(tmp, out_dir)
        else:
            for item in sorted(tmp.iterdir()):
                target = out_dir / item.name
                if target.is_dir():
                    shutil.rmtree(target)
                os.replace(item, target)
            tmp.rmdir()
    finally:
        if tmp.exists():
            shutil.rmtree(tmp, ignore_errors=True)


def atomic_write(path: Path, writer: Callable[[IO[Any]], Any], binary: bool) -> None:
    """Write one file via a temporary file in the same directory, then ``os.replace``:
    ``writer(fh)`` fills the open temporary file (text or ``binary``)."""
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "wb" if binary else "w") as fh:
            writer(fh)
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
