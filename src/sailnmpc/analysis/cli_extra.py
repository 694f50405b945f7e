"""CLI sub-commands ``report`` and ``animate`` (registered by :mod:`sailnmpc.cli`).

Errors are raised as :class:`~sailnmpc.scenarios.schema.ScenarioError` (bad folder or
option) or :class:`~sailnmpc.sim.outputs.OutputError` (cannot write), which the CLI's
``main`` prints as one line with exit code 2.
"""

from __future__ import annotations

import argparse
import contextlib
import time
from pathlib import Path
from typing import Any


def add_report_parser(subparsers: Any) -> argparse.ArgumentParser:
    """Add ``sailnmpc report DIR`` to the sub-parsers of the main parser."""
    sp = subparsers.add_parser(
        "report", help="(re)write DIR/report.html for a run or compare folder"
    )
    sp.add_argument("dir", help="a folder written by `sailnmpc run` or `sailnmpc compare`")
    sp.add_argument(
        "--window",
        metavar="T0:T1",
        help="redraw the figures over t = T0..T1 s only, every sample, into "
        "DIR/window-T0-T1s/ with its own report.html",
    )
    add_format_argument(sp, default=None)
    sp.set_defaults(fn=cmd_report)
    return sp


def add_format_argument(sp: argparse.ArgumentParser, default: str | None = "png") -> None:
    """Add ``--format png|svg`` (the figures' image format) to a sub-parser."""
    from sailnmpc.analysis.formats import FigureFormat

    sp.add_argument(
        "--format",
        choices=[f.value for f in FigureFormat],
        default=default,
        help="image format of the figures"
        + (f" (default {default})" if default else " (redrawn from the logs when given)"),
    )


def cmd_report(args: argparse.Namespace) -> int:
    """Write the self-contained HTML report of ``args.dir``."""
    from sailnmpc.analysis.formats import FigureFormat, parse_window
    from sailnmpc.analysis.report import write_report
    from sailnmpc.sim.outputs import folder_lock

    window = None if args.window is None else parse_window(args.window)
    fmt = None if args.format is None else FigureFormat(args.format)
    folder = Path(args.dir)
    lock = folder_lock(folder) if folder.is_dir() else contextlib.nullcontext()
    with lock:  # a report.html update is tmp+rename; the lock keeps a run from swapping
        path = write_report(folder, window, fmt)
    print(f"wrote {path} ({path.stat().st_size / 1e6:.2f} MB)")
    return 0


def add_animate_parser(subparsers: Any) -> argparse.ArgumentParser:
    """Add ``sailnmpc animate DIR [--out FILE] [--fps N] ...`` to the sub-parsers."""
    sp = subparsers.add_parser(
        "animate", help="animate a run folder seen from above (GIF, and MP4 with ffmpeg)"
    )
    sp.add_argument("dir", help="a run folder (with timeseries.csv)")
    sp.add_argument("--out", help="GIF file (default DIR/animation.gif; MP4 beside it)")
    sp.add_argument("--fps", type=float, default=20.0, help="frames per second (default 20)")
    sp.add_argument(
        "--speedup", type=float, help="seconds of run per second of animation (default: fit)"
    )
    sp.add_argument(
        "--max-frames", type=int, default=300, help="at most this many frames (default 300)"
    )
    sp.add_argument("--window", type=float, default=60.0, help="view size in m (default 60)")
    sp.set_defaults(fn=cmd_animate)
    return sp


def cmd_animate(args: argparse.Namespace) -> int:
    """Write the animation of ``args.dir``."""
    from sailnmpc.analysis.animate import AnimateError, animate
    from sailnmpc.sim.outputs import folder_lock

    if not args.window > 0:
        raise AnimateError(f"--window: expected a value > 0 (got {args.window})")
    start = time.perf_counter()
    folder = Path(args.dir)
    into_run = args.out is None or Path(args.out).resolve().parent == folder.resolve()
    lock = folder_lock(folder) if into_run and folder.is_dir() else contextlib.nullcontext()
    with lock:  # the files are written by tmp+rename; the lock keeps a run from swapping
        paths = animate(
            folder,
            Path(args.out) if args.out else None,
            fps=args.fps,
            speedup=args.speedup,
            max_frames=args.max_frames,
            window_m=args.window,
        )
    took = time.perf_counter() - start
    for p in paths:
        print(f"wrote {p} ({p.stat().st_size / 1e6:.2f} MB)")
    print(f"animation took {took:.1f} s")
    return 0
