"""HTML tables of the report: the text tables of :mod:`sailnmpc.analysis.tables` as HTML,
the key metrics (one column per run) and the expanded scenario."""

from __future__ import annotations

import html
import json
import re
from typing import Any


def esc(v: Any) -> str:
    return html.escape(str(v), quote=True)


def _is_num(cell: str) -> bool:
    return bool(re.fullmatch(r"[-+]?\d+(\.\d+)?|-", cell))


def text_table_to_html(block: str) -> str:
    """Convert one text table of :mod:`~sailnmpc.analysis.tables` to an HTML ``<table>``.

    Parameters
    ----------
    block : str
        A title line, a header line, a dashed rule and the rows; columns are left-aligned
        at the header's cell positions (``tables._grid``).

    Returns
    -------
    str
        The HTML table; rows whose ``source`` cell is ``paper`` get ``class="paper"``.

    Raises
    ------
    ValueError
        If a row is not on the header's grid (text crossing a cell boundary, as a note line
        written under a table would), so that no text is ever split across cells.
    """
    lines = [ln for ln in block.splitlines() if ln.strip()]
    title, header, body = lines[0], lines[1], lines[3:]
    starts = [m.start() for m in re.finditer(r"\S+(?: \S+)*", header)]
    bounds = list(zip(starts, [*starts[1:], None], strict=True))

    def cells(line: str) -> list[str]:
        if any(0 < a < len(line) and line[a - 1] != " " for a in starts):
            raise ValueError(f"{title}: row not on the header's grid: {line.strip()!r}")
        return [line[a:b].strip() for a, b in bounds]

    head = "".join(f"<th>{esc(c)}</th>" for c in cells(header))
    out = [f"<table><caption>{esc(title)}</caption><thead><tr>{head}</tr></thead><tbody>"]
    for line in body:
        row = cells(line)
        cls = ' class="paper"' if "paper" in row[:2] else ""
        tds = "".join(
            f'<td class="num">{esc(c)}</td>' if _is_num(c) else f"<td>{esc(c)}</td>" for c in row
        )
        out.append(f"<tr{cls}>{tds}</tr>")
    out.append("</tbody></table>")
    return "".join(out)


def text_tables_to_html(text: str) -> str:
    """Convert blank-line separated text tables to HTML tables (empty text gives "")."""
    blocks = [b for b in re.split(r"\n\s*\n", text) if b.strip()]
    return "\n".join(text_table_to_html(b) for b in blocks)


def _value(v: Any) -> str:
    if isinstance(v, float):
        return f"{v:g}"
    if isinstance(v, list | dict):
        return json.dumps(v, separators=(", ", ": "))
    return str(v)


def scenario_table(scenario: dict) -> str:
    """A two-column HTML table of the expanded scenario, one header row per section.

    Unset (``null``) fields, which take the preset's or the default value, are left out.
    """
    rows = []
    for section in sorted(scenario):
        value = scenario[section]
        if value is None or value == {} or section == "paper":
            continue
        rows.append(f'<tr class="section"><th colspan="2">[{esc(section)}]</th></tr>')
        items = value.items() if isinstance(value, dict) else [("", value)]
        for key, v in items:
            if v is None:
                continue
            rows.append(f"<tr><td><code>{esc(key)}</code></td><td>{esc(_value(v))}</td></tr>")
    return "<table><tbody>" + "".join(rows) + "</tbody></table>"


def _violations(m: dict) -> tuple[int, str]:
    cv = m.get("constraint_violations", {})
    total = int(sum(cv.values()))
    parts = [f"{k} {v}" for k, v in sorted(cv.items()) if v]
    return total, (", ".join(parts) if parts else "none")


def _key_rows(m: dict) -> list[tuple[str, str, bool]]:
    total, detail = _violations(m)
    rows = [
        ("samples", str(m.get("steps", "-")), False),
        ("termination", str(m.get("termination", "-")), not m.get("completed", True)),
        ("max |roll| (deg)", f"{m.get('max_abs_roll_deg', float('nan')):.2f}", False),
        ("mean surge u (m/s)", f"{m.get('mean_u_mps', float('nan')):.3f}", False),
        ("distance sailed (m)", f"{m.get('distance_m', float('nan')):.1f}", False),
        ("constraint violations (samples)", f"{total} ({detail})", total > 0),
        ("no-go violations (samples)", str(m.get("nogo_violations", "-")), False),
        ("solver failures", str(m.get("solver_failures", "-")), m.get("solver_failures", 0) > 0),
        ("wall time (s)", f"{m.get('wall_time_s', float('nan')):.2f}", False),
    ]
    if "solve_time_median_s" in m:
        rows.append(
            (
                "solve time median / p95 / max (ms)",
                " / ".join(
                    f"{1e3 * m[k]:.1f}"
                    for k in ("solve_time_median_s", "solve_time_p95_s", "solve_time_max_s")
                ),
                False,
            )
        )
    if "closed_loop_cost" in m:
        rows.append(("closed-loop cost", f"{m['closed_loop_cost']:.4g}", False))
    return rows


def key_metrics_table(metrics: dict[str, dict]) -> str:
    """HTML table of the key metrics, one column per run (controller)."""
    names = list(metrics)
    per = {n: {label: (text, bad) for label, text, bad in _key_rows(metrics[n])} for n in names}
    labels = list(dict.fromkeys(label for n in names for label in per[n]))
    head = "<th>metric</th>" + "".join(f"<th>{esc(n)}</th>" for n in names)
    out = [f"<table><thead><tr>{head}</tr></thead><tbody>"]
    for label in labels:
        tds = ""
        for n in names:
            text, bad = per[n].get(label, ("-", False))
            tds += f'<td class="bad">{esc(text)}</td>' if bad else f"<td>{esc(text)}</td>"
        out.append(f"<tr><td>{esc(label)}</td>{tds}</tr>")
    out.append("</tbody></table>")
    return "".join(out)
