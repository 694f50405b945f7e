"""Keep CasADi's solver warnings off the terminal during a run.

CasADi writes each numerical warning (``CasADi - DATE WARNING("...: NaN detected ...")``) as
its own line through Python's ``sys.stderr``; a failing run prints hundreds of them. While
:func:`casadi_warnings_collected` is active those lines are counted and withheld, every other
text still reaches stderr, and the caller turns the count into one warning line.
"""

from __future__ import annotations

import contextlib
import sys
from collections.abc import Iterator
from dataclasses import dataclass, field
from typing import TextIO

_PREFIX = "CasADi - "


@dataclass
class CasadiWarnings:
    """What was withheld: the number of CasADi warning lines and the first one's text."""

    count: int = 0
    first: str = ""
    _pending: str = field(default="", repr=False)

    def summary(self) -> str:
        """One line (empty if there was no warning)."""
        if not self.count:
            return ""
        return f"CasADi printed {self.count} warning(s) during the run, the first: {self.first}"


class _FilteredStderr:
    """A text stream that withholds CasADi warning lines and passes everything else on."""

    def __init__(self, target: TextIO, seen: CasadiWarnings) -> None:
        self._target = target
        self._seen = seen

    def write(self, text: str) -> int:
        seen = self._seen
        buf = seen._pending + text
        lines = buf.split("\n")
        seen._pending = lines.pop()
        passed = []
        for line in lines:
            if line.startswith(_PREFIX):
                seen.count += 1
                if not seen.first:
                    seen.first = line[len(_PREFIX) :].strip()
            else:
                passed.append(line + "\n")
        if seen._pending and not _PREFIX.startswith(seen._pending[: len(_PREFIX)]):
            passed.append(seen._pending)  # not a CasADi line: no need to wait for its end
            seen._pending = ""
        if passed:
            self._target.write("".join(passed))
        return len(text)

    def flush(self) -> None:
        self._target.flush()

    def isatty(self) -> bool:
        return self._target.isatty()

    def fileno(self) -> int:
        return self._target.fileno()


@contextlib.contextmanager
def casadi_warnings_collected(enabled: bool = True) -> Iterator[CasadiWarnings]:
    """Withhold CasADi warning lines from ``sys.stderr`` while active (``enabled=False``:
    leave stderr alone); yields the :class:`CasadiWarnings` counter."""
    seen = CasadiWarnings()
    if not enabled:
        yield seen
        return
    original = sys.stderr
    sys.stderr = _FilteredStderr(original, seen)
    try:
        yield seen
    finally:
        sys.stderr = original
        if seen._pending and not seen._pending.startswith(_PREFIX):
            original.write(seen._pending)
        elif seen._pending:
            seen.count += 1
            seen.first = seen.first or seen._pending[len(_PREFIX) :].strip()
        seen._pending = ""
