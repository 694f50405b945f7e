"""Outcome of one controller solve: a status enum that knows whether the solve is usable.

One set of words for every optimisation-based controller (NMPC back-ends, the linear MPC
baseline) and every consumer (the log, the metrics, the progress bar). The enum's value is
the word written to ``timeseries.csv`` and ``summary.json``. A command that fell back on the
shifted previous plan carries :attr:`SolveStatus.FALLBACK` and a ``detail`` naming the failed
attempts; it is logged as ``"fallback:<detail>"`` (e.g. ``"fallback:maxiter+infeasible"``,
the primary and the fully soft retry of spec [A12]).
"""

from __future__ import annotations

from enum import StrEnum


class SolveStatus(StrEnum):
    """Status of one solve (or of one control sample); the value is the logged word."""

    OK = "ok"  #: converged (IPOPT) or an accepted real-time step
    ACCEPTABLE = "acceptable"  #: IPOPT's acceptable-level convergence
    SOFT = "soft"  #: solved with every soft constraint relaxed (spec [A12])
    RESCUED = "fallback-ipopt"  #: a rejected real-time step replaced by a full IPOPT solve
    MAXITER = "maxiter"
    MAXTIME = "maxtime"
    INFEASIBLE = "infeasible"
    RESTORATION = "restoration"
    TINYSTEP = "tinystep"
    STEPERROR = "steperror"
    NAN = "nan"
    QPFAIL = "qpfail"  #: a rejected real-time step without IPOPT rescue
    FAILED = "failed"  #: any other failure
    FALLBACK = "fallback"  #: the applied input came from the shifted previous plan

    @property
    def usable(self) -> bool:
        """True when the applied input came from a successful optimisation."""
        return self in _USABLE

    @classmethod
    def of_word(cls, word: str) -> SolveStatus:
        """The status of a logged word: ``"fallback:..."`` is :attr:`FALLBACK`, a word that
        names no status (e.g. an outside solver's) is :attr:`FAILED`."""
        head = word.split(":", 1)[0] if ":" in word else word
        try:
            return cls(head)
        except ValueError:
            return cls.FAILED


_USABLE = frozenset({SolveStatus.OK, SolveStatus.ACCEPTABLE, SolveStatus.SOFT, SolveStatus.RESCUED})


def status_word(status: SolveStatus, detail: str = "") -> str:
    """The logged word of ``status`` with an optional ``detail`` (``"fallback:maxiter"``)."""
    return f"{status.value}:{detail}" if detail else status.value


def word_usable(word: str) -> bool:
    """Whether a logged status word stands for a usable solve (see :attr:`SolveStatus.usable`)."""
    return SolveStatus.of_word(word).usable
