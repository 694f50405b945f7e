"""Self-contained HTML report of a run or compare folder (``report.html``).

Every figure is embedded as a base64 ``data:`` URI and the style sheet is inline, so the page
needs no other file, no network and no JavaScript. The metric tables are the text tables of
:mod:`sailnmpc.analysis.tables` (ours beside the paper's numbers from the scenario's
``[paper]`` table) converted to HTML tables.
"""

from __future__ import annotations

import base64
import html
import json
import os
import re
import tempfile
from pathlib import Path
from typing import Any

from sailnmpc.analysis import tables
from sailnmpc.scenarios.schema import ScenarioError
from sailnmpc.sim.outputs import OutputError

_CSS = """
body{font-family:system-ui,sans-serif;max-width:1100px;margin:1em auto;padding:0 1em;color:#222}
h1{font-size:1.5em;margin-bottom:.2em}h2{font-size:1.2em;border-bottom:1px solid #ccc;
margin-top:1.6em}h3{font-size:1.05em}p.desc{color:#555;margin-top:0}
table{border-collapse:collapse;margin:.5em 0 1em;font-size:.9em}
th,td{border:1px solid #ccc;padding:.15em .5em;text-align:left}th{background:#f0f0f0}
td.num{text-align:right;font-variant-numeric:tabular-nums}tr.paper td{color:#555;
background:#f8f8ff}tr.section th{background:#e4e9f2}caption{text-align:left;font-weight:600;
padding:.3em 0}figure{margin:1em 0}figure img{max-width:100%;border:1px solid #ddd}
figcaption{color:#555;font-size:.9em}.bad{color:#b00;font-weight:600}code{font-size:.9em}
.banner{border:2px solid #b00;background:#fdecea;color:#800;padding:.6em 1em;font-weight:600}
.warn{border:1px solid #c90;background:#fff8e1;padding:.4em 1em .4em 2em}
"""

_CAPTIONS = {  # also the order of the figures on the page (others follow by name)
    "compare.png": "Controllers compared (like Fig. 10): velocity, attitude and control errors.",
    "track.png": "Track seen from above (east right, north up, like Fig. 12), with the "
    "reference point's path and, on upwind legs, the corridor of half-width d.",
    "states.png": "States (like paper Fig. 11): (a) velocity, (b) roll and heading, "
    "(c) control errors, (d) sail and rudder angles, (e) true wind, (f) actuator rates.",
    "errors.png": "Position and tracking errors x_e (along-track) and y_e (cross-track) "
    "(like Fig. 13), with the corridor bounds.",
    "polar.png": "Steady-state speed polar and no-go zone.",
}


class ReportError(ScenarioError):
    """The folder is not a run or compare folder; ``str(err)`` is one line."""


def _esc(v: Any) -> str:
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
    """
    lines = [ln for ln in block.splitlines() if ln.strip()]
    title, header, body = lines[0], lines[1], lines[3:]
    starts = [m.start() for m in re.finditer(r"\S+(?: \S+)*", header)]
    bounds = list(zip(starts, [*starts[1:], None], strict=True))

    def cells(line: str) -> list[str]:
        return [line[a:b].strip() for a, b in bounds]

    head = "".join(f"<th>{_esc(c)}</th>" for c in cells(header))
    out = [f"<table><caption>{_esc(title)}</caption><thead><tr>{head}</tr></thead><tbody>"]
    for line in body:
        row = cells(line)
        cls = ' class="paper"' if "paper" in row[:2] else ""
        tds = "".join(
            f'<td class="num">{_esc(c)}</td>' if _is_num(c) else f"<td>{_esc(c)}</td>" for c in row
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
        rows.append(f'<tr class="section"><th colspan="2">[{_esc(section)}]</th></tr>')
        items = value.items() if isinstance(value, dict) else [("", value)]
        for key, v in items:
            if v is None:
                continue
            rows.append(f"<tr><td><code>{_esc(key)}</code></td><td>{_esc(_value(v))}</td></tr>")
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
    head = "<th>metric</th>" + "".join(f"<th>{_esc(n)}</th>" for n in names)
    out = [f"<table><thead><tr>{head}</tr></thead><tbody>"]
    for label in labels:
        tds = ""
        for n in names:
            text, bad = per[n].get(label, ("-", False))
            tds += f'<td class="bad">{_esc(text)}</td>' if bad else f"<td>{_esc(text)}</td>"
        out.append(f"<tr><td>{_esc(label)}</td>{tds}</tr>")
    out.append("</tbody></table>")
    return "".join(out)


def _figure(path: Path, prefix: str = "") -> str:
    data = base64.b64encode(path.read_bytes()).decode("ascii")
    caption = _CAPTIONS.get(path.name, path.stem.replace("_", " "))
    label = f"{prefix}{path.name}"
    return (
        f'<figure><img src="data:image/png;base64,{data}" alt="{_esc(label)}">'
        f"<figcaption><code>{_esc(label)}</code>: {_esc(caption)}</figcaption></figure>"
    )


def _figures(folder: Path, prefix: str = "") -> str:
    order = list(_CAPTIONS)
    paths = sorted(
        folder.glob("*.png"),
        key=lambda p: (order.index(p.name) if p.name in order else len(order), p.name),
    )
    return "\n".join(_figure(p, prefix) for p in paths)


def _load_json(path: Path) -> dict:
    try:
        return json.loads(path.read_bytes().decode("utf-8"))
    except UnicodeDecodeError as err:
        raise ReportError(f"{path}: not UTF-8 text (byte {err.start})") from None
    except (OSError, ValueError) as err:
        raise ReportError(f"{path}: cannot read: {err}".splitlines()[0]) from None


def _page(title: str, body: list[str], versions: dict) -> str:
    ver = ", ".join(f"{k} {v}" for k, v in sorted(versions.items()))
    return (
        '<!DOCTYPE html>\n<html lang="en"><head><meta charset="utf-8">'
        '<meta name="viewport" content="width=device-width, initial-scale=1">'
        '<link rel="icon" href="data:,">'
        f"<title>{_esc(title)}</title><style>{_CSS}</style></head><body>\n"
        + "\n".join(body)
        + f'\n<p class="desc">Generated by sailnmpc report. Versions: {_esc(ver)}.</p>'
        + "\n</body></html>\n"
    )


def _header(scenario: dict, kind: str) -> list[str]:
    meta = scenario.get("scenario", {})
    name = meta.get("name", "?")
    return [
        f"<h1>{_esc(name)} &mdash; {_esc(kind)}</h1>",
        f'<p class="desc">{_esc(meta.get("description", ""))}</p>',
    ]


def outcome_html(summary: dict, label: str = "") -> list[str]:
    """A red banner when the run did not complete (capsized, diverged) and a list of the
    run's warnings (``summary.json``'s ``metrics.termination`` and ``warnings``)."""
    m = summary.get("metrics", {})
    out = []
    if not m.get("completed", True):
        out.append(
            f'<p class="banner">{_esc(label)}The run ended early: '
            f"{_esc(m.get('termination', 'did not complete'))}; the metrics and figures cover "
            "the run up to that moment.</p>"
        )
    warnings = summary.get("warnings") or []
    if warnings:
        items = "".join(f"<li>{_esc(label)}{_esc(w)}</li>" for w in warnings)
        out.append(f'<ul class="warn">{items}</ul>')
    return out


def run_report_html(run_dir: Path) -> str:
    """The report page of a run folder (``summary.json`` + figures)."""
    summary = _load_json(run_dir / "summary.json")
    scen, m = summary.get("scenario", {}), summary.get("metrics", {})
    paper = scen.get("paper") or {}
    ctrl = (scen.get("controller") or {}).get("kind", "run")
    body = _header(scen, f"{ctrl} run") + outcome_html(summary)
    body += ["<h2>Key metrics</h2>", key_metrics_table({ctrl: m})]
    tab = tables.run_tables(m, paper)
    if "steady" in m:
        tab = "\n\n".join(t for t in (tables.table3({ctrl: m}, paper), tab) if t)
    if tab:
        body += ["<h2>Tables (ours beside the paper)</h2>", text_tables_to_html(tab)]
    figs = _figures(run_dir)
    if figs:
        body += ["<h2>Figures</h2>", figs]
    body += ["<h2>Scenario (expanded)</h2>", scenario_table(scen)]
    return _page(scen.get("scenario", {}).get("name", "run"), body, summary.get("versions", {}))


def compare_report_html(run_dir: Path) -> str:
    """The report page of a compare folder (``compare.json``, ``compare.png``, sub-folders)."""
    metrics = _load_json(run_dir / "compare.json")
    if not metrics:
        raise ReportError(f"{run_dir / 'compare.json'}: no controllers in the file")
    subs = {n: run_dir / n for n in metrics if (run_dir / n / "summary.json").is_file()}
    summaries = {n: _load_json(p / "summary.json") for n, p in subs.items()}
    first = next(iter(summaries.values()), {})
    scen = dict(first.get("scenario", {}))
    paper = scen.get("paper") or {}
    body = _header(scen, "controllers compared")
    for name, sub_summary in summaries.items():
        body += outcome_html(sub_summary, f"{name}: ")
    body += ["<h2>Key metrics</h2>", key_metrics_table(metrics)]
    if all("steady" in mm for mm in metrics.values()):
        body += ["<h2>Table 3 (ours beside the paper)</h2>"]
        body.append(text_tables_to_html(tables.table3(metrics, paper)))
    if (run_dir / "compare.png").is_file():
        body += ["<h2>Comparison</h2>", _figure(run_dir / "compare.png")]
    for name, sub in subs.items():
        ctrl = summaries[name].get("scenario", {}).get("controller")
        body.append(f"<h2>{_esc(name)}</h2>")
        tab = tables.run_tables(metrics[name], paper)
        if tab:
            body.append(text_tables_to_html(tab))
        body.append(_figures(sub, prefix=f"{name}/"))
        if ctrl:
            body.append(scenario_table({"controller": ctrl}))
    scen.pop("controller", None)
    body += ["<h2>Scenario (expanded, without the controller)</h2>", scenario_table(scen)]
    return _page(scen.get("scenario", {}).get("name", "compare"), body, first.get("versions", {}))


def _atomic_write_text(path: Path, text: str) -> None:
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as fh:
            fh.write(text)
        os.chmod(tmp, 0o644)
        os.replace(tmp, path)
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)


def write_report(run_dir: Path) -> Path:
    """Write ``run_dir/report.html`` for a run folder or a compare folder.

    Parameters
    ----------
    run_dir : Path
        A folder written by ``sailnmpc run`` (``summary.json``) or ``sailnmpc compare``
        (``compare.json`` and one sub-folder per controller).

    Returns
    -------
    Path
        The report file (written atomically: a temporary file renamed into place).

    Raises
    ------
    ReportError
        If the folder has neither ``summary.json`` nor ``compare.json`` (one-line message).
    """
    run_dir = Path(run_dir)
    if (run_dir / "summary.json").is_file():
        text = run_report_html(run_dir)
    elif (run_dir / "compare.json").is_file():
        text = compare_report_html(run_dir)
    else:
        raise ReportError(
            f"{run_dir}: not a run or compare folder (no summary.json or compare.json)"
        )
    out = run_dir / "report.html"
    try:
        _atomic_write_text(out, text)
    except OSError as err:
        raise OutputError(f"{out}: cannot write: {err.strerror or err}") from None
    return out
