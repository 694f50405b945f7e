"""Command line: sailnmpc list | run | compare | polar | report | animate | sweep | score.

Every user-facing error is one line on stderr naming the file and field, exit code 2
(bad input) or 1 (a run that could not finish: it capsized or diverged, the reason in one
line); a warning (an unsailable set-point, CasADi's solver warnings) is one line on stderr
too. ``--debug`` (before or after the command) shows tracebacks and CasADi's own messages.
"""

from __future__ import annotations

import argparse
import os
import sys
import traceback
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

from sailnmpc.analysis.cli_extra import (
    add_animate_parser,
    add_format_argument,
    add_report_parser,
)
from sailnmpc.analysis.score_cli import add_score_parser, coordinate_values
from sailnmpc.campaign.cli import add_sweep_parser
from sailnmpc.scenarios.schema import ScenarioError
from sailnmpc.sim.outputs import (
    OutputError,
    after_commit,
    output_transaction,
    signal_number,
    sigterm_raises,
)

DEFAULT_SCENARIO = "paper-comb"
FORCE_HELP = "replace an output folder that holds results (it is replaced whole)"


def _progress(total: int, quiet: bool, label: str, dt: float = 0.1) -> tuple[Callable | None, Any]:
    """A tqdm bar (simulated time, real-time factor, solver failures) on a terminal only."""
    if quiet or not sys.stderr.isatty():
        return None, None
    import time

    import numpy as np
    from tqdm import tqdm

    from sailnmpc.core.status import word_usable
    from sailnmpc.sim.log import Col

    bar = tqdm(total=total, desc=label, unit="step", leave=False, file=sys.stderr)
    start = time.perf_counter()
    counted = {"rows": 0, "failures": 0}

    def update(k: int, log: Any) -> None:
        if k % 50 == 49 or k == total - 1:
            bar.update(k + 1 - bar.n)
            codes = log.data[counted["rows"] : k + 1, Col.STATUS].astype(int)
            bad = [i for i, w in enumerate(log.statuses) if not word_usable(w)]
            counted["failures"] += int(np.isin(codes, bad).sum())
            counted["rows"] = k + 1
            failures = counted["failures"]
            wall = time.perf_counter() - start
            sim_t = (k + 1) * dt
            bar.set_postfix_str(
                f"t={sim_t:.0f} s, {sim_t / max(wall, 1e-9):.0f}x real time, failures {failures}"
            )

    return update, bar


def _scenario_steps(scen: Any) -> int:
    return int(round(scen.scenario.duration_s / scen.scenario.sample_time_s))


def _load(args: argparse.Namespace) -> tuple[Any, Path]:
    """The scenario of ``run`` / ``compare`` with ``--set`` and ``--duration`` applied."""
    from sailnmpc.campaign.edit import apply_overrides, parse_overrides
    from sailnmpc.scenarios.build import load_scenario

    scen, base = load_scenario(args.scenario)
    scen = apply_overrides(scen, parse_overrides(args.set), f"{scen.scenario.name}[--set]")
    if args.duration is not None:  # validated like the file: limits and one-sample minimum
        scen = apply_overrides(scen, {"scenario.duration_s": args.duration}, "--duration")
    return scen, base


def cmd_list(args: argparse.Namespace) -> int:
    from sailnmpc.campaign.cli import shipped_campaigns
    from sailnmpc.campaign.spec import build_campaign, load_campaign_file
    from sailnmpc.scenarios.build import shipped_scenarios
    from sailnmpc.scenarios.schema import load_scenario_file

    for name, path in shipped_scenarios().items():
        scen = load_scenario_file(path)
        print(f"{name:28s} {scen.scenario.duration_s:7.0f} s  {scen.scenario.description}")
    for name, path in shipped_campaigns().items():
        section, folder = load_campaign_file(path)
        runs = build_campaign(section.scenario, file_section=section, file_dir=folder).count()
        print(f"{name:28s} {runs:4d} runs  (sweep) {section.description}")
    return 0


def _warn(lines: Sequence[str], prefix: str = "") -> None:
    for line in lines:
        print(f"sailnmpc: warning: {prefix}{line}", file=sys.stderr)


def cmd_run(args: argparse.Namespace) -> int:
    from sailnmpc.analysis import tables
    from sailnmpc.analysis.formats import FigureFormat
    from sailnmpc.api import run_to_dir

    scen, base = _load(args)
    out = Path(args.out or f"out/{scen.scenario.name}")
    progress, bar = _progress(
        _scenario_steps(scen), args.quiet, scen.scenario.name, scen.scenario.sample_time_s
    )
    try:
        result, summary = run_to_dir(
            scen,
            base,
            out,
            progress=progress,
            solver_messages=args.debug,
            force=args.force,
            report=True,
            figure_format=FigureFormat(args.format),
        )
    finally:
        if bar is not None:
            bar.close()
    with after_commit(out):
        _warn(summary["warnings"])
        m = summary["metrics"]
        print(
            f"{scen.scenario.name}: {m['steps']} samples, {m['termination']}, "
            f"wall {m['wall_time_s']:.1f} s, solver failures {m['solver_failures']}, "
            f"max |roll| {m['max_abs_roll_deg']:.2f} deg, mean u {m['mean_u_mps']:.3f} m/s"
        )
        if "score" in m:
            from sailnmpc.analysis.mission_summary import mission_line

            print(mission_line(m["score"]))
        text = tables.run_tables(m, scen.paper)
        if text:
            print(text)
        print(f"wrote {out}/")
        if not m["completed"]:
            print(f"sailnmpc: {scen.scenario.name}: {m['termination']}", file=sys.stderr)
            return 1
    return 0


def cmd_compare(args: argparse.Namespace) -> int:
    import json

    from sailnmpc.analysis import plots, tables
    from sailnmpc.analysis.formats import FigureFormat
    from sailnmpc.analysis.report import write_report
    from sailnmpc.api import simulate_scenario, summarize, write_run

    scen, base = _load(args)
    if scen.compare is None:
        raise ScenarioError(f"{args.scenario}: compare: the scenario has no [compare] table")
    out = Path(args.out or f"out/{scen.scenario.name}-compare")
    fmt = FigureFormat(args.format)
    results, metrics, summaries = {}, {}, {}
    with output_transaction(out, force=args.force) as tmp:
        for section in scen.compare.controllers:
            progress, bar = _progress(
                _scenario_steps(scen), args.quiet, section.kind, scen.scenario.sample_time_s
            )
            try:
                res = simulate_scenario(scen, base, section, progress, solver_messages=args.debug)
            finally:
                if bar is not None:
                    bar.close()
            results[section.kind] = res
            summaries[section.kind] = summarize(scen, res, section)
            metrics[section.kind] = summaries[section.kind]["metrics"]
        for name, res in results.items():
            (tmp / name).mkdir()
            write_run(tmp / name, scen, res, summaries[name], figure_format=fmt)
        plots.compare_figure(results, tmp / f"compare.{fmt.value}", title=scen.scenario.name)
        (tmp / "compare.json").write_text(json.dumps(metrics, indent=2, sort_keys=True) + "\n")
        write_report(tmp)
    with after_commit(out):
        lists = [s["warnings"] for s in summaries.values()]
        common = [w for w in lists[0] if all(w in other for other in lists)]
        _warn(common)  # e.g. an unsailable set-point: once, not once per controller
        for name, summary in summaries.items():
            _warn([w for w in summary["warnings"] if w not in common], f"{name}: ")
        if all("steady" in m for m in metrics.values()):
            print(tables.table3(metrics, scen.paper))
        for name, m in metrics.items():
            print(
                f"{name}: wall {m['wall_time_s']:.1f} s, solver failures {m['solver_failures']}, "
                f"violations {m['constraint_violations']}"
            )
        print(f"wrote {out}/")
        failed = {name: m for name, m in metrics.items() if not m["completed"]}
        for name, m in failed.items():
            print(f"sailnmpc: {scen.scenario.name}: {name}: {m['termination']}", file=sys.stderr)
    return 1 if failed else 0


def cmd_polar(args: argparse.Namespace) -> int:
    from sailnmpc.analysis.polar_output import print_polar_table, write_polar
    from sailnmpc.model.params import Limits, seagull
    from sailnmpc.model.polar import compute_polar
    from sailnmpc.scenarios.bounds import MAX_WIND_SPEED_MPS

    if not 0 < args.wind_speed <= MAX_WIND_SPEED_MPS:
        raise ScenarioError(
            f"--wind-speed: expected 0 < value <= {MAX_WIND_SPEED_MPS:g} m/s "
            f"(got {args.wind_speed})"
        )
    from sailnmpc.sim.messages import casadi_warnings_collected

    out = Path(args.out)
    with output_transaction(out, force=args.force) as tmp:
        with casadi_warnings_collected(not args.debug) as casadi_warnings:
            polar = compute_polar(seagull(), Limits(), args.wind_speed)
        write_polar(polar, tmp)
    with after_commit(out):
        _warn([casadi_warnings.summary()] if casadi_warnings.count else [])
        print(print_polar_table(polar))
        print(f"wrote {out}/polar.json, {out}/polar.png")
    return 0


def _version() -> str:
    from importlib import metadata

    try:
        return metadata.version("sailnmpc")
    except metadata.PackageNotFoundError:
        return "unknown"


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="sailnmpc", description=__doc__.splitlines()[0])
    p.add_argument("--version", action="version", version=f"%(prog)s {_version()}")
    p.add_argument("--debug", action="store_true", help="show tracebacks and solver messages")
    sub = p.add_subparsers(dest="command", required=True)
    sub.add_parser("list", help="list the shipped scenarios and campaigns").set_defaults(
        fn=cmd_list
    )
    for name, fn, helptext in (
        ("run", cmd_run, "run one scenario (file or shipped name)"),
        ("compare", cmd_compare, "run the controllers of a scenario's [compare] table"),
    ):
        sp = sub.add_parser(name, help=helptext)
        sp.add_argument(
            "scenario",
            nargs="?" if name == "run" else None,
            default=DEFAULT_SCENARIO if name == "run" else None,
            help="scenario TOML file or shipped name (`sailnmpc list`)"
            + (f"; default {DEFAULT_SCENARIO}" if name == "run" else ""),
        )
        sp.add_argument("--out", help="output folder (default out/NAME)")
        sp.add_argument("--duration", type=float, help="override scenario.duration_s (s)")
        sp.add_argument(
            "--set",
            action="append",
            default=[],
            metavar="FIELD=VALUE",
            help="override a scenario field, e.g. wind.speed_mps=10 (repeatable; as for sweep)",
        )
        sp.add_argument("--quiet", action="store_true", help="no progress bar")
        sp.add_argument("--force", action="store_true", help=FORCE_HELP)
        add_format_argument(sp)
        sp.set_defaults(fn=fn)
    sp = sub.add_parser("polar", help="speed polar and no-go zone")
    sp.add_argument("--wind-speed", type=float, default=12.0, help="true wind speed (m/s)")
    sp.add_argument("--out", default="out/polar", help="output folder")
    sp.add_argument("--force", action="store_true", help=FORCE_HELP)
    sp.set_defaults(fn=cmd_polar)
    add_report_parser(sub)
    add_animate_parser(sub)
    add_sweep_parser(sub)
    add_score_parser(sub)
    for sp in sub.choices.values():  # --debug also after the command
        sp.add_argument(
            "--debug", action="store_true", default=argparse.SUPPRESS, help=argparse.SUPPRESS
        )
    return p


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; returns the exit code (141 when stdout was closed early, as
    ``sailnmpc list | head -1`` does, without a message)."""
    try:
        code = _main(argv)
        sys.stdout.flush()
    except BrokenPipeError:
        _silence_stdout()
        return 141
    return code


def _silence_stdout() -> None:
    """Point stdout at /dev/null so that the interpreter's final flush cannot fail again."""
    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
    except (OSError, ValueError, AttributeError):
        pass  # not a real file (a test's capture): nothing left to flush


def _main(argv: Sequence[str] | None) -> int:
    parser = build_parser()
    args = parser.parse_args(coordinate_values(sys.argv[1:] if argv is None else argv))
    if getattr(args, "out", None) is not None and not args.out.strip():
        print("sailnmpc: error: --out: expected a path (got an empty string)", file=sys.stderr)
        return 2
    try:
        with sigterm_raises():
            return int(args.fn(args))
    except BrokenPipeError:
        raise
    except (ScenarioError, OutputError) as err:
        if args.debug:
            traceback.print_exc()
        print(f"sailnmpc: error: {err}", file=sys.stderr)
        return 2
    except KeyboardInterrupt as err:  # Ctrl-C, or SIGTERM (sigterm_raises)
        message = getattr(err, "message", "interrupted; no output written")
        print(f"sailnmpc: {message}", file=sys.stderr)
        return 128 + signal_number(err)
    except Exception as err:  # noqa: BLE001
        if args.debug:
            traceback.print_exc()
        print(f"sailnmpc: error: {type(err).__name__}: {err}".splitlines()[0], file=sys.stderr)
        return 1


if __name__ == "__main__":
    sys.exit(main())
