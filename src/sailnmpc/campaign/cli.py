"""``sailnmpc sweep``: robustness campaigns from the command line.

Register with ``add_sweep_parser(sub)`` in :func:`sailnmpc.cli.build_parser`; errors raise
:class:`~sailnmpc.scenarios.schema.ScenarioError` (one line, exit 2 in ``sailnmpc.cli.main``).
"""

from __future__ import annotations

import argparse
import sys
from importlib import resources
from pathlib import Path
from typing import Any

EPILOG = """\
examples:
  sailnmpc sweep paper-comb-robustness --out out/comb-robust
  sailnmpc sweep my.toml --seeds 8 --rotate 0:360:45 --out out/rot
  sailnmpc sweep my.toml --seeds 4 --vary boat.mass_kg=200,230,260 --out out/mass
  sailnmpc sweep my.toml --seeds 4 --mismatch boat.sail_area_m2=0.8,1.0,1.2 --out out/mm
  sailnmpc sweep my.toml --seeds 16 --dask tcp://scheduler:8786 --out out/big

VALUES is a:b:step (end-exclusive, floats allowed) or a comma list. --vary sets a dotted
scenario field for plant and controller; --mismatch multiplies the plant's boat parameter
only (the controller keeps the nominal boat); --rotate turns wind, legs, set-points and
initial heading together. Runs go to OUT/runs/<run-id>/ as they finish; --resume skips
runs with a readable summary.json. Failed runs (exception, divergence, capsize, a worker
that died twice) get failed.json; the exit code is then 1. An --out folder holding other
results is refused unless --force (it is then replaced whole when the sweep finishes).
"""


def shipped_campaigns() -> dict[str, Path]:
    """Names and paths of the campaign files shipped with the package."""
    folder = Path(str(resources.files("sailnmpc.scenarios").joinpath("campaigns")))
    return {p.stem: p for p in sorted(folder.glob("*.toml"))} if folder.is_dir() else {}


def resolve_campaign(name_or_path: str) -> Path | None:
    """The campaign file meant by ``name_or_path``, or ``None`` if it names a scenario."""
    from sailnmpc.campaign.spec import is_campaign_file

    path = Path(name_or_path)
    if path.is_file():
        return path if is_campaign_file(path) else None
    return shipped_campaigns().get(name_or_path)


def add_sweep_parser(subparsers: Any) -> argparse.ArgumentParser:
    """Add the ``sweep`` command to an argparse sub-parsers object."""
    sp = subparsers.add_parser(
        "sweep",
        help="robustness campaign: a scenario over seeds and variations",
        description="Run a scenario over wind seeds and variations; aggregate the metrics.",
        epilog=EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    sp.add_argument("scenario", help="scenario or campaign file, or a shipped name")
    sp.add_argument("--seeds", type=int, help="number of wind seeds N (default 1 or the file's)")
    sp.add_argument("--seed-start", type=int, help="first seed (default 1)")
    sp.add_argument(
        "--vary", action="append", default=[], metavar="FIELD=VALUES", help="vary a field"
    )
    sp.add_argument("--rotate", metavar="DEGREES", help="rotate the whole scenario (deg)")
    sp.add_argument(
        "--mismatch",
        action="append",
        default=[],
        metavar="boat.FIELD=FACTORS",
        help="scale the plant's boat parameter; the controller keeps the nominal model",
    )
    sp.add_argument(
        "--set", action="append", default=[], metavar="FIELD=VALUE", help="override a field"
    )
    sp.add_argument("--out", help="output folder (default out/NAME-sweep)")
    sp.add_argument("--workers", type=int, help="local worker processes (default: all cores)")
    sp.add_argument("--dask", metavar="ADDRESS", help="Dask scheduler address, or 'local'")
    sp.add_argument("--resume", action="store_true", help="skip runs already done in --out")
    sp.add_argument(
        "--force", action="store_true", help="replace an --out folder that holds results"
    )
    sp.add_argument("--figures", action="store_true", help="write each run's figures too")
    sp.add_argument(
        "--capsize-deg", type=float, help="same as --set plant.capsize_deg=DEG (default 60)"
    )
    sp.add_argument("--quiet", action="store_true", help="no progress bar")
    sp.set_defaults(fn=cmd_sweep)
    return sp


def spec_from_args(args: argparse.Namespace) -> Any:
    """The :class:`~sailnmpc.campaign.spec.CampaignSpec` an argparse namespace describes."""
    from sailnmpc.campaign.edit import parse_overrides
    from sailnmpc.campaign.spec import build_campaign, load_campaign_file

    file_path = resolve_campaign(args.scenario)
    section = file_dir = None
    if file_path is not None:
        section, file_dir = load_campaign_file(file_path)
    overrides = parse_overrides(args.set)
    if args.capsize_deg is not None:
        overrides["plant.capsize_deg"] = args.capsize_deg
    if overrides:
        merged = dict(section.set) if section else {}
        merged.update(overrides)
        if section is None:
            from sailnmpc.campaign.spec import CampaignSection

            section = CampaignSection(scenario=args.scenario, name="")
        section = section.model_copy(update={"set": merged})
    return build_campaign(
        args.scenario,
        file_section=section,
        file_dir=file_dir,
        seeds=args.seeds,
        seed_start=args.seed_start,
        vary=args.vary,
        rotate=args.rotate,
        mismatch=args.mismatch,
        figures=True if args.figures else None,
    )


def cmd_sweep(args: argparse.Namespace) -> int:
    """Run a campaign; prints the report. Exit 0 when every run is ok, 1 when any run
    failed (exception, divergence, capsize, dead worker; counted in the report), 128 +
    signal on Ctrl-C or SIGTERM (finished runs are kept, or with --force the old folder)."""
    from sailnmpc.campaign.runner import run_campaign
    from sailnmpc.sim.outputs import holds_results, signal_number

    spec = spec_from_args(args)
    out = Path(args.out or f"out/{spec.name}-sweep")
    replacing = args.force and holds_results(out)
    done = [0]

    def count(run: Any, outcome: Any) -> None:
        done[0] += 1

    try:
        agg = run_campaign(
            spec,
            out,
            workers=args.workers,
            dask=args.dask,
            resume=args.resume,
            force=args.force,
            quiet=args.quiet,
            on_record=count,
        )
    except KeyboardInterrupt as err:
        if replacing:  # the transaction's own word (unchanged, or written just now)
            message = getattr(err, "message", f"interrupted; {out} unchanged")
        else:
            message = (
                f"interrupted; {done[0]} runs finished in this call are kept in "
                f"{out}/runs/; continue with --resume"
            )
        print(f"sailnmpc: {message}", file=sys.stderr)
        return 128 + signal_number(err)
    print(agg["report"])
    print(f"ran {len(agg['ran'])}, skipped {len(agg['skipped'])} (done before)")
    print(f"wrote {out}/campaign.json, {out}/campaign.csv")
    return 1 if agg["totals"]["failed"] else 0
