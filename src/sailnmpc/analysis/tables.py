"""Text tables of our metrics beside the paper's numbers (Tables 3, 5-7 and 9).

The paper's numbers live in the scenario files (``[paper]`` table), never in code.
"""

from __future__ import annotations

import math
from typing import Any

TABLE3_COLUMNS = (
    ("u_ss_mps", "u_ss (m/s)"),
    ("v_ss_mps", "v_ss (m/s)"),
    ("u_error_mps", "u err (m/s)"),
    ("heading_error_deg", "psi err (deg)"),
    ("max_roll_deg", "max roll (deg)"),
    ("roll_ss_deg", "roll_ss (deg)"),
)


def _fmt(v: Any) -> str:
    if v is None or (isinstance(v, float) and math.isnan(v)):
        return "-"
    return f"{v:.2f}"


def _grid(header: list[str], rows: list[list[str]]) -> str:
    widths = [max(len(r[i]) for r in [header, *rows]) for i in range(len(header))]
    line = "  ".join(h.ljust(w) for h, w in zip(header, widths, strict=True))
    out = [line, "-" * len(line)]
    out += ["  ".join(c.ljust(w) for c, w in zip(r, widths, strict=True)) for r in rows]
    return "\n".join(out)


def table3_values(metrics: dict) -> dict[str, float]:
    """Our Table 3 row from a run's metrics (steady window of the scenario)."""
    s = metrics["steady"]
    return {
        "u_ss_mps": s["u_mean_mps"],
        "v_ss_mps": s["v_mean_mps"],
        "u_error_mps": s["speed_error_signed_mean_mps"],
        "heading_error_deg": s["heading_error_signed_mean_deg"],
        "max_roll_deg": metrics["max_abs_roll_deg"],
        "roll_ss_deg": s["roll_mean_deg"],
    }


def table3(rows: dict[str, dict], paper: dict) -> str:
    """Table 3: one pair of lines (ours, paper) per controller."""
    p3 = paper.get("table3", {})
    header = ["method", "source"] + [label for _, label in TABLE3_COLUMNS]
    body = []
    for name, metrics in rows.items():
        ours = table3_values(metrics)
        body.append([name, "ours"] + [_fmt(ours[k]) for k, _ in TABLE3_COLUMNS])
        if name in p3:
            body.append([name, "paper"] + [_fmt(v) for v in p3[name]])
    return "Table 3 (steady state, " + _window(rows) + ")\n" + _grid(header, body)


def _window(rows: dict[str, dict]) -> str:
    first = next(iter(rows.values()))["steady"]
    return f"t = {first['t_start_s']:.0f}-{first['t_end_s']:.0f} s"


def phase_tables(metrics: dict, paper: dict) -> str:
    """Tables 5-7: max / min / mean of |speed error|, |heading error| and roll per phase."""
    paper_phases = paper.get("phases", [])
    blocks = []
    for i, ph in enumerate(metrics.get("phases", [])):
        header = ["quantity", "source", "max", "min", "mean"]
        body = []
        pp = paper_phases[i] if i < len(paper_phases) else {}
        for key, label, unit in (
            ("speed_error", "|u error| (m/s)", "mps"),
            ("heading_error", "|psi error| (deg)", "deg"),
            ("roll", "roll (deg)", "deg"),
        ):
            body.append(
                [label, "ours"] + [_fmt(ph[f"{key}_{s}_{unit}"]) for s in ("max", "min", "mean")]
            )
            if key in pp:
                body.append([label, "paper"] + [_fmt(v) for v in pp[key]])
        title = (
            f"Table {5 + i}: u_d = {ph['u_ref_mps']:.2f} m/s, psi_d = {ph['heading_ref_deg']:.0f}"
            f" deg, stable phase t = {ph['t_start_s']:.0f}-{ph['t_end_s']:.0f} s"
        )
        blocks.append(title + "\n" + _grid(header, body))
    return "\n\n".join(blocks)


def table9(metrics: dict, paper: dict) -> str:
    """Table 9: per leg, |x_e|, |y_e| and D max / min / mean (m), ours beside the paper."""
    paper_legs = paper.get("legs", [])
    header = ["leg", "source"]
    for q in ("x_e", "y_e", "D"):
        header += [f"{q} max", f"{q} min", f"{q} mean"]
    header.append("tacks")
    body = []
    start = 0.0
    for i, leg in enumerate(metrics.get("legs", [])):
        label = f"{start:.0f}-{leg['t_end_s']:.0f} s"
        start = leg["t_end_s"]
        row = [label, "ours"]
        for q in ("x_e", "y_e", "D"):
            row += [_fmt(leg[f"{q}_{s}_m"]) for s in ("max", "min", "mean")]
        row.append(str(leg["tacks"]))
        body.append(row)
        if i < len(paper_legs):
            pl = paper_legs[i]
            prow = [label, "paper"]
            for q in ("x_e", "y_e", "D"):
                prow += [_fmt(v) for v in pl.get(q, [None] * 3)]
            prow.append("-")
            body.append(prow)
    text = "Table 9 (trajectory tracking errors, absolute values)\n" + _grid(header, body)
    notes = table9_settled(metrics)
    return text + "\n\n" + notes if notes else text


def table9_settled(metrics: dict) -> str:
    """Table 9's notes as a table of their own: each leg after its first ``settle_s``
    seconds (mean and max |x_e| in m, speed made good and the reference speed in m/s);
    "" when the metrics have no settled figures."""
    header = [
        "leg",
        "after (s)",
        "mean |x_e| (m)",
        "max |x_e| (m)",
        "made good (m/s)",
        "reference (m/s)",
    ]
    body = []
    start = 0.0
    for leg in metrics.get("legs", []):
        label = f"{start:.0f}-{leg['t_end_s']:.0f} s"
        start = leg["t_end_s"]
        if "made_good_mps" not in leg:
            continue
        body.append(
            [
                label,
                f"{leg['settle_s']:g}",
                _fmt(leg["x_e_settled_mean_m"]),
                _fmt(leg["x_e_settled_max_m"]),
                f"{leg['made_good_mps']:.3f}",
                _fmt(leg["reference_mps"]),
            ]
        )
    if not body:
        return ""
    settle = sorted({row[1] for row in body})
    after = f"{settle[0]} s" if len(settle) == 1 else "'after' seconds"
    title = f"Table 9 notes: each leg after its first {after} (the settled part)"
    return title + "\n" + _grid(header, body)


def run_tables(metrics: dict, paper: dict) -> str:
    """Every table that applies to one run's metrics."""
    parts = []
    if "phases" in metrics and len(metrics["phases"]) > 1:
        parts.append(phase_tables(metrics, paper))
    if "legs" in metrics:
        parts.append(table9(metrics, paper))
    if "sensing" in metrics:
        parts.append(sensing_table(metrics["sensing"]))
    return "\n\n".join(parts)


def sensing_table(m: dict) -> str:
    """The RMS errors of the estimates of a run with sensors (``metrics["sensing"]``)."""
    rows = [
        ["position (m)", _fmt(m["position_rms_m"]), _fmt(m["gps_rms_m"])],
        ["heading (deg)", _fmt(m["heading_rms_deg"]), "-"],
        [
            "true-wind direction (deg)",
            _fmt(m["wind_from_rms_deg"]),
            _fmt(m["wind_from_raw_rms_deg"]),
        ],
        ["wind speed (m/s)", _fmt(m["wind_speed_rms_mps"]), "-"],
        ["surge u (m/s)", _fmt(m["u_rms_mps"]), "-"],
    ]
    return "Estimates: RMS errors\n" + _grid(["quantity", "estimate", "raw reading"], rows)
