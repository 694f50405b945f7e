"""A campaign's run folders and their aggregate: ``campaign.json``, ``campaign.csv``, a text
report; the figures are drawn by :mod:`sailnmpc.campaign.figures`.

Everything is read back from ``DIR/runs/<run-id>/`` (``summary.json``, ``failed.json``,
``timeseries.csv``), so a resumed campaign aggregates exactly like an uninterrupted one.
Metric names are flattened with dots, list items numbered from 1: ``legs.1.x_e_mean_m``,
``constraint_violations.roll``.
"""

from __future__ import annotations

import csv
import io
import json
import math
import os
import re
from collections.abc import Iterable
from pathlib import Path
from typing import Any

import numpy as np

from sailnmpc.campaign.edit import numeric
from sailnmpc.campaign.spec import CampaignSpec, RunSpec
from sailnmpc.sim.outputs import output_transaction


def classify(metrics: dict[str, Any]) -> tuple[str, str]:
    """``(status, message)`` of a finished simulation: ok, capsized or diverged, as the
    simulation itself ended (``metrics["outcome"]``, :class:`~sailnmpc.sim.log.Outcome`:
    the run stops when |roll| passes the scenario's ``plant.capsize_deg``)."""
    if metrics.get("completed", False):
        return "ok", ""
    status = "capsized" if metrics.get("outcome") == "capsized" else "diverged"
    return status, str(metrics.get("termination", "did not complete"))


def is_done(out: Path, run: RunSpec) -> bool:
    """Done iff ``DIR/runs/<run-id>/summary.json`` is readable JSON with ``metrics``."""
    summary = _read_json(Path(out) / "runs" / run.run_id / "summary.json")
    return isinstance(summary, dict) and isinstance(summary.get("metrics"), dict)


def record(out: Path, run: RunSpec, outcome: dict[str, Any]) -> None:
    """Replace one run's folder whole: its files, and ``failed.json`` unless ok."""
    with output_transaction(Path(out) / "runs" / run.run_id, force=True, lock=False) as tmp:
        for name, blob in outcome["files"].items():
            (tmp / name).write_bytes(blob)
        if outcome["status"] != "ok":
            failed = {
                "run_id": run.run_id,
                "values": run.values,
                "seed": run.seed,
                "status": outcome["status"],
                "message": outcome["message"],
            }
            (tmp / "failed.json").write_text(json.dumps(failed, indent=2, sort_keys=True) + "\n")


def flatten(obj: Any, prefix: str = "") -> dict[str, Any]:
    """Nested metrics -> ``{"legs.1.x_e_mean_m": value, ...}`` (scalars only)."""
    out: dict[str, Any] = {}
    items: Iterable[tuple[Any, Any]]
    if isinstance(obj, dict):
        items = obj.items()
    elif isinstance(obj, list):
        items = ((str(i + 1), v) for i, v in enumerate(obj))
    else:
        return {prefix: obj} if prefix else {}
    for k, v in items:
        out.update(flatten(v, f"{prefix}.{k}" if prefix else str(k)))
    return out


def _read_json(path: Path) -> Any:
    try:
        return json.loads(path.read_text())
    except (OSError, ValueError):
        return None


def run_entry(out: Path, run: RunSpec) -> dict[str, Any]:
    """One run's entry: values, seed, status, message and flattened metrics."""
    folder = Path(out) / "runs" / run.run_id
    summary = _read_json(folder / "summary.json")
    failed = _read_json(folder / "failed.json")
    entry: dict[str, Any] = {"run_id": run.run_id, "values": run.values, "seed": run.seed}
    if isinstance(summary, dict) and isinstance(summary.get("metrics"), dict):
        info = summary.get("campaign", {})
        entry.update(status=info.get("status", "ok"), message=info.get("message", ""))
        entry["metrics"] = flatten(summary.get("metrics", {}))
    elif isinstance(failed, dict):
        entry.update(status=failed.get("status", "error"), message=failed.get("message", ""))
        entry["metrics"] = {}
    else:
        entry.update(status="missing", message="not run", metrics={})
    return entry


def distributions(entries: list[dict[str, Any]]) -> dict[str, dict[str, float]]:
    """Per numeric metric over the ``ok`` runs: n, mean, std, min, p5, p50, p95, max."""
    values: dict[str, list[float]] = {}
    for e in entries:
        if e["status"] != "ok":
            continue
        for k, v in e["metrics"].items():
            if numeric(v):
                values.setdefault(k, []).append(float(v))
    out = {}
    for k in sorted(values):
        a = np.array(values[k])
        p5, p50, p95 = np.percentile(a, [5, 50, 95])
        out[k] = {
            "n": int(a.size),
            "mean": float(a.mean()),
            "std": float(a.std()),
            "min": float(a.min()),
            "p5": float(p5),
            "p50": float(p50),
            "p95": float(p95),
            "max": float(a.max()),
        }
    return out


def totals(entries: list[dict[str, Any]], wall_time_s: float) -> dict[str, Any]:
    """Counts over all runs: statuses, constraint violations, solver failures, tacks."""
    status: dict[str, int] = {}
    for e in entries:
        status[e["status"]] = status.get(e["status"], 0) + 1

    def total(pattern: str) -> int:
        rx = re.compile(pattern)
        return int(
            sum(
                v
                for e in entries
                for k, v in e["metrics"].items()
                if rx.fullmatch(k) and numeric(v)
            )
        )

    return {
        "runs": len(entries),
        "ok": status.get("ok", 0),
        "failed": len(entries) - status.get("ok", 0),
        "status": dict(sorted(status.items())),
        "constraint_violations": total(r"constraint_violations\..*"),
        "nogo_violations": total(r"nogo_violations"),
        "solver_failures": total(r"solver_failures"),
        "tacks": total(r"legs\.\d+\.tacks"),
        "wall_time_s": wall_time_s,
        "run_wall_time_s": float(sum(e["metrics"].get("wall_time_s", 0.0) or 0.0 for e in entries)),
    }


def _cell(v: Any) -> str:
    if v is None:
        return ""
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float):
        return "nan" if math.isnan(v) else f"{v:.10g}"
    return str(v)


def csv_text(entries: list[dict[str, Any]], keys: list[str]) -> str:
    """``campaign.csv``: one row per run, variation values, seed, status, every metric."""
    metric_names = sorted({k for e in entries for k in e["metrics"]})
    buf = io.StringIO()
    writer = csv.writer(buf, lineterminator="\n")
    writer.writerow(["run_id", *keys, "seed", "status", "message", *metric_names])
    for e in entries:
        writer.writerow(
            [e["run_id"], *(_cell(e["values"].get(k)) for k in keys), e["seed"], e["status"]]
            + [e["message"], *(_cell(e["metrics"].get(m)) for m in metric_names)]
        )
    return buf.getvalue()


def _atomic_text(path: Path, text: str) -> None:
    tmp = path.with_name(f".{path.name}.tmp-{os.getpid()}")
    tmp.write_text(text)
    os.replace(tmp, path)


def write_campaign(
    out: Path, spec: CampaignSpec, runs: list[RunSpec], wall_time_s: float
) -> dict[str, Any]:
    """Write ``campaign.json``, ``campaign.csv`` and the figures; returns the aggregate."""
    out = Path(out)
    entries = [run_entry(out, r) for r in runs]
    keys = [v.key for v in spec.variations]
    agg = {
        "name": spec.name,
        "description": spec.description,
        "variations": [
            {"key": v.key, "kind": v.kind, "path": v.path, "values": list(v.values)}
            for v in spec.variations
        ],
        "seeds": spec.seeds,
        "capsize_deg": spec.scenario.get("plant", {}).get("capsize_deg"),
        "report_metrics": list(spec.report_metrics),
        "totals": totals(entries, wall_time_s),
        "distributions": distributions(entries),
        "runs": entries,
    }
    _atomic_text(out / "campaign.json", json.dumps(agg, indent=1, sort_keys=True) + "\n")
    _atomic_text(out / "campaign.csv", csv_text(entries, keys))
    if any(e["metrics"] for e in entries):
        from sailnmpc.campaign import figures

        figures.box_figures(out, entries, keys)
        figures.tracks_figure(out, entries, keys, title=spec.name)
        if "course" in keys:
            figures.course_figure(out, entries, title=spec.name)
    return agg


def _table9_rows(dist: dict[str, dict[str, float]]) -> list[str]:
    rows = []
    legs = sorted({int(m.group(1)) for k in dist if (m := re.match(r"legs\.(\d+)\.", k))})
    for leg in legs:
        for name in ("x_e", "y_e", "D"):
            cells = []
            for stat in ("max", "mean"):
                d = dist.get(f"legs.{leg}.{name}_{stat}_m")
                if d is not None:
                    cells.append(
                        f"{stat} {d['mean']:6.2f} +- {d['std']:5.2f} "
                        f"[p5 {d['p5']:6.2f}, p95 {d['p95']:6.2f}]"
                    )
            if cells:
                rows.append(f"  leg {leg} {name:3s} (m): " + "; ".join(cells))
    return rows


def per_run_rows(entries: list[dict[str, Any]], names: list[str]) -> list[str]:
    """A table of the named (flattened) metrics, one row per run, then the largest value of
    each over the runs; ``-`` where a run lacks the metric."""
    if not names or not entries:
        return []
    width = max(len(e["run_id"]) for e in entries)
    lines = ["per run: " + ", ".join(names)]
    worst: list[float] = [-math.inf] * len(names)
    for e in entries:
        cells = []
        for i, name in enumerate(names):
            v = e["metrics"].get(name)
            if isinstance(v, int | float) and math.isfinite(v):
                cells.append(f"{v:9.3f}")
                worst[i] = max(worst[i], float(v))
            else:
                cells.append(f"{'-':>9s}")
        lines.append(f"  {e['run_id']:<{width}s} " + " ".join(cells))
    cells = [f"{w:9.3f}" if math.isfinite(w) else f"{'-':>9s}" for w in worst]
    lines.append(f"  {'max':<{width}s} " + " ".join(cells))
    return lines


def report_text(agg: dict[str, Any]) -> str:
    """The text report printed at the end of a sweep."""
    t = agg["totals"]
    st = t["status"]
    lines = [
        f"campaign {agg['name']}: {t['runs']} runs, {t['ok']} ok, {t['failed']} failed "
        f"(capsized {st.get('capsized', 0)}, diverged {st.get('diverged', 0)}, "
        f"errors {st.get('error', 0)}, not run {st.get('missing', 0)})",
        f"constraint violations (samples, all runs): {t['constraint_violations']}, "
        f"no-go {t['nogo_violations']}; solver failures {t['solver_failures']}; "
        f"tacks {t['tacks']}",
        f"wall time {t['wall_time_s']:.1f} s (simulation loops {t['run_wall_time_s']:.1f} s)",
    ]
    dist = agg["distributions"]
    for key in ("max_abs_roll_deg", "mean_u_mps"):
        if key in dist:
            d = dist[key]
            lines.append(
                f"  {key}: mean {d['mean']:.3f} +- {d['std']:.3f} "
                f"[min {d['min']:.3f}, p95 {d['p95']:.3f}, max {d['max']:.3f}]"
            )
    rows = _table9_rows(dist)
    if rows:
        lines.append("Table 9 spread over the ok runs (mean +- std over runs):")
        lines += rows
    lines += per_run_rows(agg["runs"], agg.get("report_metrics", []))
    if any(v["key"] == "course" for v in agg.get("variations", [])):
        from sailnmpc.campaign.course import course_rows

        lines += ["per course (median over initial headings and seeds; worst run's error):"]
        lines += course_rows(agg["runs"])
    failed = [e for e in agg["runs"] if e["status"] != "ok"]
    for e in failed[:10]:
        lines.append(f"  failed {e['run_id']}: {e['status']}: {e['message']}")
    if len(failed) > 10:
        lines.append(f"  ... and {len(failed) - 10} more (see campaign.csv)")
    return "\n".join(lines)
