"""CLI sub-command ``score`` (registered by :mod:`sailnmpc.cli`): score a WRSC trace.

``sailnmpc score fleet-race TRACK.csv --mark LAT,LON [--mark LAT,LON ...] [--radius M]``
``sailnmpc score station-keeping TRACK.csv --centre LAT,LON [--radius M] [--duration S]``

or, instead of ``--mark`` / ``--centre``, ``--scenario NAME_OR_FILE``: the marks or station of
its ``[mission]`` (else its ``[reference]``), placed by its ``[geography]``. Errors are
:class:`~sailnmpc.scenarios.schema.ScenarioError` (one line, exit code 2). A southern or
western coordinate may follow its option as a separate word (``--mark -29.5,10``):
:func:`coordinate_values` joins it to the option before argparse, which would otherwise read
the leading ``-`` as the start of another option.
"""

from __future__ import annotations

import argparse
import json
import math
import re
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from sailnmpc.scenarios.schema import ScenarioError

_EPILOG = """\
TRACK.csv is a WRSC trace: the header `time,latitude,longitude`, then rows like
`2019-08-25T10:00:00Z,29.8671000000,121.5387000000` (track_wgs84.csv of a run).
Fleet race: the marks in order; a mark is reached at the first sample within its radius
(5 m, WRSC 2019); the time runs from the first mark to the last. Station keeping: the
window (300 s) starts at the first sample within the radius (20 m) of the centre; Pc, the
window's mean position, must lie within the radius; the score is the radius around Pc
holding 95 % of the window's samples. Southern and western coordinates are negative:
--mark -33.8,151.2 (or --mark=-33.8,151.2).
"""


def coordinate_values(argv: Sequence[str]) -> list[str]:
    """``argv`` with each ``--mark`` / ``--centre`` of the ``score`` command followed by a
    word that starts with ``-`` and a digit or a point (``-29.5,10``) joined into one word
    (``--mark=-29.5,10``); no option of the command line starts so, and argparse would take
    the word for an option (it knows only plain negative numbers)."""
    words = list(argv)
    if "score" not in words:
        return words
    out = words[: words.index("score") + 1]
    for word in words[len(out) :]:
        if out[-1] in ("--mark", "--centre") and re.match(r"-[0-9.]", word):
            out[-1] = f"{out[-1]}={word}"
        else:
            out.append(word)
    return out


def add_score_parser(subparsers: Any) -> argparse.ArgumentParser:
    """Add ``sailnmpc score fleet-race|station-keeping TRACK.csv ...`` to the sub-parsers."""
    sp = subparsers.add_parser(
        "score",
        help="score a WRSC trace (fleet race or station keeping) by the WRSC 2019 rules",
        description="Score a track in the WRSC trace format by the WRSC 2019 rules.",
        epilog=_EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    sp.add_argument("task", choices=("fleet-race", "station-keeping"), help="the WRSC task")
    sp.add_argument("track", help="the trace (time,latitude,longitude), e.g. track_wgs84.csv")
    sp.add_argument(
        "--mark",
        action="append",
        default=[],
        metavar="LAT,LON",
        help="fleet race: a mark in degrees (repeatable, in rounding order)",
    )
    sp.add_argument("--centre", metavar="LAT,LON", help="station keeping: the centre in degrees")
    sp.add_argument(
        "--scenario", help="take the marks or the station from this scenario (file or name)"
    )
    sp.add_argument(
        "--radius",
        type=float,
        help="acceptance radius in m (default: 5 for marks, 20 for the station; "
        "with --scenario: the scenario's)",
    )
    sp.add_argument("--duration", type=float, help="station keeping: the window in s (default 300)")
    sp.add_argument(
        "--wind-from",
        type=float,
        metavar="DEG",
        help="fleet race: also print the polar's lower bound of the time from the first mark "
        "to the last in a steady wind from DEG (with --scenario: its [wind] by default)",
    )
    sp.add_argument(
        "--wind-speed",
        type=float,
        metavar="MPS",
        help="the wind speed for --wind-from (default 12, with --scenario: its [wind])",
    )
    sp.add_argument("--json", action="store_true", help="print the score as JSON")
    sp.set_defaults(fn=cmd_score)
    return sp


def _latlon(text: str, option: str) -> tuple[float, float]:
    from sailnmpc.geo import GeoError, check_latlon

    try:
        lat, lon = (float(c) for c in text.split(","))
    except ValueError:
        raise ScenarioError(f"{option}: expected LAT,LON in degrees (got {text!r})") from None
    try:
        check_latlon(lat, lon)
    except GeoError as err:
        raise ScenarioError(f"{option} {text}: {err}") from None
    return lat, lon


def _positive(value: float | None, option: str) -> float | None:
    if value is not None and not (math.isfinite(value) and value > 0.0):
        raise ScenarioError(f"{option}: expected a positive number (got {value})")
    return value


def _target(args: argparse.Namespace) -> tuple[Any, Any]:
    """``(frame, marks or station)`` from the options (module docstring)."""
    from sailnmpc.core.mission import Mark, Station
    from sailnmpc.geo import GeoError, LocalFrame
    from sailnmpc.scenarios.geo_schema import local_frame, mission_marks, mission_station

    radius = _positive(args.radius, "--radius")
    duration = _positive(args.duration, "--duration")
    fleet = args.task == "fleet-race"
    given = args.mark if fleet else ([args.centre] if args.centre else [])
    wrong = "--centre" if fleet and args.centre else "--mark" if not fleet and args.mark else ""
    if wrong or (duration is not None and fleet):
        raise ScenarioError(f"{wrong or '--duration'}: not an option of {args.task}")
    if bool(given) == bool(args.scenario):
        what = "--mark LAT,LON" if fleet else "--centre LAT,LON"
        raise ScenarioError(f"score {args.task}: give either {what} or --scenario")
    if args.scenario:
        from sailnmpc.scenarios.build import load_scenario

        scen, _ = load_scenario(args.scenario)
        frame = local_frame(scen)
        if frame is None:
            raise ScenarioError(f"{args.scenario}: geography: the scenario has no [geography]")
        try:
            target: Any = mission_marks(scen) if fleet else mission_station(scen)
        except ValueError as err:
            raise ScenarioError(f"{args.scenario}: mission: {err}") from None
        if fleet and radius is not None:
            target = tuple(Mark(m.north_m, m.east_m, radius, m.side, m.name) for m in target)
        elif not fleet and (radius is not None or duration is not None):
            target = Station(
                target.north_m,
                target.east_m,
                radius or target.radius_m,
                duration or target.duration_s,
            )
        return frame, target
    option = "--mark" if fleet else "--centre"
    points = [_latlon(text, option) for text in given]
    frame = LocalFrame(*points[0])
    local = []
    for text, (lat, lon) in zip(given, points, strict=True):
        try:
            local.append(frame.to_local(lat, lon))
        except GeoError as err:
            raise ScenarioError(f"{option} {text}: {err}") from None
    if fleet:
        r = radius or 5.0
        return frame, tuple(Mark(n, e, r, name=chr(65 + i)) for i, (n, e) in enumerate(local))
    return frame, Station(local[0][0], local[0][1], radius or 20.0, duration or 300.0)


def cmd_score(args: argparse.Namespace) -> int:
    """Score ``args.track`` and print the result (text or ``--json``)."""
    from sailnmpc.analysis.scoring import score_fleet_race, score_station_keeping
    from sailnmpc.analysis.wgs84_track import TrackError, read_track
    from sailnmpc.geo import GeoError

    frame, target = _target(args)
    track = read_track(Path(args.track))
    try:
        north, east = track.local(frame)
    except GeoError as err:
        raise TrackError(f"{args.track}: {err}") from None
    if args.task == "fleet-race":
        score: Any = score_fleet_race(track.t_s, north, east, target)
    else:
        score = score_station_keeping(track.t_s, north, east, target)
    out = score.to_json_dict()
    wind = _wind(args)
    if wind is not None and args.task == "fleet-race":
        out.update(_bound(target, wind, score.elapsed_s))
    out["track_start_utc"] = track.start.strftime("%Y-%m-%dT%H:%M:%SZ")
    if args.json:
        print(json.dumps(out, indent=2, sort_keys=True))
    else:
        print(_text(out))
    return 0


def _wind(args: argparse.Namespace) -> tuple[float, float, Any] | None:
    """``(from_deg, speed_mps, scenario or None)`` of the lower bound, or ``None`` when not
    asked for."""
    from sailnmpc.scenarios.bounds import MAX_WIND_SPEED_MPS

    speed = args.wind_speed
    if speed is not None and not (math.isfinite(speed) and 0.0 < speed <= MAX_WIND_SPEED_MPS):
        raise ScenarioError(f"--wind-speed: expected 0 < value <= {MAX_WIND_SPEED_MPS:g} m/s")
    if args.wind_from is not None and not math.isfinite(args.wind_from):
        raise ScenarioError("--wind-from: expected a finite number of degrees")
    from_deg = args.wind_from
    scen = None
    if args.scenario and args.task == "fleet-race":
        from sailnmpc.scenarios.build import load_scenario

        scen = load_scenario(args.scenario)[0]
        wind = scen.wind
        if from_deg is None:
            from_deg = getattr(wind, "from_deg", None)
        if speed is None:
            speed = getattr(wind, "speed_mps", None)
    if from_deg is None:
        return None
    return float(from_deg), float(speed or 12.0), scen


def _bound(marks: Any, wind: tuple[float, float, Any], elapsed_s: float) -> dict[str, Any]:
    """The polar's lower bound (``lower_bound_s``, the wind, ``elapsed_over_bound``) of the
    scenario's boat (default: the Seagull within Table 1's limits)."""
    from sailnmpc.guidance.feasible import lower_bound_s
    from sailnmpc.model.params import Limits, seagull
    from sailnmpc.model.polar import compute_polar
    from sailnmpc.scenarios.build import boat_params, limits

    scen = wind[2]
    boat = seagull() if scen is None else boat_params(scen.boat)
    lim = Limits() if scen is None else limits(scen.limits)
    polar = compute_polar(boat, lim, wind[1])
    bound = lower_bound_s(polar, marks, None, math.radians(wind[0]))
    ratio = elapsed_s / bound if bound > 0.0 and math.isfinite(elapsed_s) else math.nan
    return {
        "wind_from_deg": wind[0],
        "wind_speed_mps": wind[1],
        "lower_bound_s": round(bound, 6) if math.isfinite(bound) else None,
        "elapsed_over_bound": round(ratio, 6) if math.isfinite(ratio) else None,
    }


def _text(out: dict[str, Any]) -> str:
    lines = [f"track from {out['track_start_utc']}"]
    if out["task"] == "fleet-race":
        for a in out["arrivals"]:
            when = "not reached" if a["t_s"] is None else f"reached at t = {a['t_s']:g} s"
            lines.append(f"mark {a['mark']}: {when}")
        if out["finished"]:
            lines.append(f"fleet-race: elapsed {out['elapsed_s']:g} s (first mark to last)")
        else:
            lines.append(f"fleet-race: not finished ({out['marks_reached']}/{out['marks']} marks)")
        if out.get("lower_bound_s") is not None:
            ratio = out["elapsed_over_bound"]
            lines.append(
                f"polar lower bound {out['lower_bound_s']:.1f} s (wind "
                f"{out['wind_speed_mps']:g} m/s from {out['wind_from_deg']:g} deg)"
                + ("" if ratio is None else f"; elapsed / bound = {ratio:.2f}")
            )
        return "\n".join(lines)
    if out["entered_s"] is None:
        lines.append("station-keeping: never within the circle (no score)")
        return "\n".join(lines)
    lines.append(
        f"window {out['entered_s']:g}-{out['window_end_s']:g} s, {out['samples']} samples"
        + ("" if out["complete"] else " (the track ends inside the window)")
    )
    lines.append(
        f"Pc {out['pc_offset_m']:.3f} m from the centre ({'within' if out['pc_ok'] else 'outside'}"
        " the circle)"
    )
    valid = "" if out["valid"] else " (not valid)"
    lines.append(f"station-keeping: 95 % radius {out['radius_m']:.3f} m{valid}")
    return "\n".join(lines)
