"""Figures of a campaign's aggregate: box plots per variation, all tracks, and the
course polar plot of a campaign with a ``course`` axis (``sweep any-course``)."""

from __future__ import annotations

import csv
import json
import re
from pathlib import Path
from typing import Any

import numpy as np

from sailnmpc.campaign.course import COURSE_PANELS, course_value, value_order
from sailnmpc.campaign.edit import numeric as _numeric


def _pyplot() -> Any:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def key_metrics(entries: list[dict[str, Any]]) -> list[str]:
    """Metrics shown in the box plots: roll, speed and each leg's mean distance D."""
    names = {k for e in entries for k in e["metrics"]}
    legs = sorted(
        (k for k in names if re.fullmatch(r"legs\.\d+\.D_mean_m", k)),
        key=lambda k: int(k.split(".")[1]),
    )
    base = ["max_abs_roll_deg", "mean_u_mps"] + (legs or ["distance_m"])
    return [k for k in base if k in names][:5]


def box_figures(out: Path, entries: list[dict[str, Any]], keys: list[str]) -> list[Path]:
    """``box_<variation>.png``: key metrics of the ok runs grouped by that variation's value
    (``box_seed.png`` over seeds when nothing else varies)."""
    plt = _pyplot()
    ok = [e for e in entries if e["status"] == "ok"]
    metrics = key_metrics(ok)
    if not ok or not metrics:
        return []
    written = []
    for key in keys or ["seed"]:
        groups: dict[Any, list[dict[str, Any]]] = {}
        for e in ok:
            groups.setdefault(e["values"].get(key, e["seed"]), []).append(e)
        labels = list(groups)
        fig, axes = plt.subplots(1, len(metrics), figsize=(3.6 * len(metrics), 3.8), squeeze=False)
        for ax, metric in zip(axes[0], metrics, strict=True):
            data = [[g["metrics"].get(metric, np.nan) for g in groups[v]] for v in labels]
            data = [[x for x in d if _numeric(x)] for d in data]
            ax.boxplot(data, tick_labels=[f"{v:g}" if _numeric(v) else str(v) for v in labels])
            ax.set_title(metric, fontsize=9)
            ax.set_xlabel(key, fontsize=8)
            ax.tick_params(axis="x", labelrotation=45, labelsize=7)
        fig.tight_layout()
        path = out / f"box_{re.sub(r'[^A-Za-z0-9._+-]', '-', key)}.png"
        fig.savefig(path, dpi=100)
        plt.close(fig)
        written.append(path)
    return written


def _track(path: Path) -> tuple[np.ndarray, np.ndarray] | None:
    try:
        with path.open() as fh:
            rows = csv.reader(fh)
            header = next(rows)
            ix, iy = header.index("x_m"), header.index("y_m")
            xy = np.array([(float(r[ix]), float(r[iy])) for r in rows], dtype=float)
    except (OSError, ValueError, StopIteration):
        return None
    return (xy[:, 0], xy[:, 1]) if xy.size else None


def _draw_mission(ax: Any, out: Path, entries: list[dict[str, Any]]) -> None:
    """The marks or station circle of the first completed run (issue 16), if any."""
    from sailnmpc.analysis.plots import draw_circles, mission_circles

    for e in entries:
        try:
            summary = json.loads((out / "runs" / e["run_id"] / "summary.json").read_text())
        except (OSError, ValueError):
            continue
        draw_circles(ax, mission_circles(summary))
        return


def tracks_figure(
    out: Path, entries: list[dict[str, Any]], keys: list[str], title: str = ""
) -> Path:
    """``tracks.png``: all runs' tracks overlaid (east right, north up), coloured by the
    first variation's value; failed runs dashed red."""
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(7, 7))
    first = keys[0] if keys else None
    values = list(dict.fromkeys(e["values"].get(first) for e in entries)) if first else [None]
    cmap = plt.get_cmap("viridis", max(len(values), 2))
    shown: set[Any] = set()
    for e in entries:
        xy = _track(out / "runs" / e["run_id"] / "timeseries.csv")
        if xy is None:
            continue
        value = e["values"].get(first) if first else None
        if e["status"] == "ok":
            label = f"{first}={value:g}" if first and _numeric(value) else (first and str(value))
            color = cmap(values.index(value))
            ax.plot(
                xy[1],
                xy[0],
                color=color,
                lw=0.7,
                alpha=0.7,
                label=label if value not in shown else None,
            )
            shown.add(value)
        else:
            ax.plot(xy[1], xy[0], "r--", lw=0.7, alpha=0.8)
    _draw_mission(ax, out, entries)
    ax.set_xlabel("y east (m)")
    ax.set_ylabel("x north (m)")
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_title(f"{title}: {len(entries)} runs" if title else f"{len(entries)} runs")
    if first and shown:
        ax.legend(fontsize=7, loc="best")
    fig.tight_layout()
    path = out / "tracks.png"
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def course_figure(out: Path, entries: list[dict[str, Any]], title: str = "") -> Path | None:
    """``course.png``: against the desired course off the wind (polar plots, wind from the
    top): the speed made good along it, the set-points' mean |heading error| (against the
    heading tracked: close-hauled for a course inside the no-go zone) and the legs' mean
    |cross-track error|. One colour per wind speed, one line style per reference kind; the line is
    the median over initial headings and seeds, the dots single runs; runs that failed are
    red crosses at the rim."""
    plt = _pyplot()
    ok = [e for e in entries if e["status"] == "ok" and _numeric(e["values"].get("course"))]
    failed = [
        float(e["values"]["course"])
        for e in entries
        if e["status"] != "ok" and _numeric(e["values"].get("course"))
    ]
    if not ok:
        return None
    speeds = sorted({e["values"].get("wind.speed_mps") for e in ok}, key=value_order)
    kinds = sorted({str(e["values"].get("reference")) for e in ok})
    cmap = plt.get_cmap("viridis", max(len(speeds), 2))
    styles = ["-", "--", ":", "-."]
    fig, axes = plt.subplots(
        1, len(COURSE_PANELS), figsize=(15, 5.6), subplot_kw={"projection": "polar"}
    )
    for ax, (name, metrics) in zip(axes, COURSE_PANELS, strict=True):
        top = 1e-3
        for speed in speeds:
            for kind in kinds:
                pts = [
                    (float(e["values"]["course"]), course_value(e, metrics))
                    for e in ok
                    if e["values"].get("wind.speed_mps") == speed
                    and str(e["values"].get("reference")) == kind
                ]
                a = np.array([p for p in pts if p[1] is not None])
                if a.size == 0:
                    continue
                color = cmap(speeds.index(speed))
                ax.scatter(np.radians(a[:, 0]), a[:, 1], s=6, color=color, alpha=0.35)
                cs = np.unique(a[:, 0])
                med = [float(np.median(a[a[:, 0] == c, 1])) for c in cs]
                label = f"{kind}, {speed:g} m/s wind" if _numeric(speed) else kind
                ax.plot(
                    np.radians(np.append(cs, cs[0])),
                    [*med, med[0]],
                    styles[kinds.index(kind) % len(styles)],
                    color=color,
                    lw=1.4,
                    label=label,
                )
                top = max(top, float(np.max(a[:, 1])))
        ax.set_theta_zero_location("N")
        ax.set_theta_direction(-1)
        ax.set_ylim(0.0, 1.1 * top)
        if failed:
            ax.scatter(np.radians(failed), [1.1 * top] * len(failed), marker="x", color="red")
        ax.set_title(name, fontsize=10)
    axes[0].legend(fontsize=7, loc="upper left", bbox_to_anchor=(-0.3, 1.12))
    if title:
        fig.suptitle(f"{title}: against the course off the wind (wind from the top)")
    fig.tight_layout()
    path = out / "course.png"
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
