"""Self-contained HTML report of a run or compare folder (``report.html``).

Every figure is embedded as a base64 ``data:`` URI and the style sheet is inline, so the page
needs no other file, no network and no JavaScript. The metric tables are the text tables of
:mod:`sailnmpc.analysis.tables` (ours beside the paper's numbers from the scenario's
``[paper]`` table) converted to HTML tables.
"""

from __future__ import annotations

import base64
import json
import os
import tempfile
from pathlib import Path

from sailnmpc.analysis import tables
from sailnmpc.analysis.formats import FigureFormat
from sailnmpc.analysis.html_tables import (
    esc,
    key_metrics_table,
    scenario_table,
    text_tables_to_html,
)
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

_CAPTIONS = {  # by file stem; also the order of the figures on the page (others follow by name)
    "compare": "Controllers compared (like Fig. 10): velocity, attitude and control errors.",
    "track": "Track seen from above (east right, north up, like Fig. 12), with the "
    "reference point's path, on upwind legs the corridor of half-width d, and the stretches "
    "shown in the close-ups.",
    "states": "States (like paper Fig. 11): (a) velocity, (b) roll and heading, "
    "(c) control errors, (d) sail and rudder angles, (e) true wind, (f) actuator rates; "
    "a long run is drawn as bin means (lines) and min-max (bands), the rates as mean |rate|.",
    "closeup-tack": "Close-up of one tack, every sample (the tack nearest the largest "
    "|x_e| after settling; its time in the title): track with heading arrows and states.",
    "closeup-corner": "Close-up of one corner, every sample (the leg boundary or set-point "
    "change after which the error peaks highest; its time in the title).",
    "errors": "Position and tracking errors x_e (along-track) and y_e (cross-track) "
    "(like Fig. 13), with the corridor bounds.",
    "polar": "Steady-state speed polar and no-go zone.",
    "sensing": "Sensors and estimator: (a) true and estimated track with the GPS fixes, "
    "(b) true, raw and estimated true-wind direction, (c) position error of the estimate "
    "and of the raw GPS.",
}
_MIME = {FigureFormat.PNG: "image/png", FigureFormat.SVG: "image/svg+xml"}


class ReportError(ScenarioError):
    """The folder is not a run or compare folder; ``str(err)`` is one line."""


def _figure(path: Path, prefix: str = "") -> str:
    data = base64.b64encode(path.read_bytes()).decode("ascii")
    caption = _CAPTIONS.get(path.stem, path.stem.replace("_", " "))
    label = f"{prefix}{path.name}"
    mime = _MIME[FigureFormat(path.suffix[1:])]
    return (
        f'<figure><img src="data:{mime};base64,{data}" alt="{esc(label)}">'
        f"<figcaption><code>{esc(label)}</code>: {esc(caption)}</figcaption></figure>"
    )


def _figures(folder: Path, prefix: str = "", fmt: FigureFormat | None = None) -> str:
    """The figures of ``folder`` in format ``fmt``; for ``None`` every figure, as PNG when
    there is one and as SVG otherwise."""
    formats = [fmt] if fmt is not None else list(FigureFormat)
    found: dict[str, Path] = {}
    for f in formats:
        for p in folder.glob(f"*.{f.value}"):
            found.setdefault(p.stem, p)
    order = list(_CAPTIONS)
    paths = sorted(
        found.values(),
        key=lambda p: (order.index(p.stem) if p.stem in order else len(order), p.name),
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
        f"<title>{esc(title)}</title><style>{_CSS}</style></head><body>\n"
        + "\n".join(body)
        + f'\n<p class="desc">Generated by sailnmpc report. Versions: {esc(ver)}.</p>'
        + "\n</body></html>\n"
    )


def _header(scenario: dict, kind: str) -> list[str]:
    meta = scenario.get("scenario", {})
    name = meta.get("name", "?")
    return [
        f"<h1>{esc(name)} &mdash; {esc(kind)}</h1>",
        f'<p class="desc">{esc(meta.get("description", ""))}</p>',
    ]


def outcome_html(summary: dict, label: str = "") -> list[str]:
    """A red banner when the run did not complete (capsized, diverged) and a list of the
    run's warnings (``summary.json``'s ``metrics.termination`` and ``warnings``)."""
    m = summary.get("metrics", {})
    out = []
    if not m.get("completed", True):
        out.append(
            f'<p class="banner">{esc(label)}The run ended early: '
            f"{esc(m.get('termination', 'did not complete'))}; the metrics and figures cover "
            "the run up to that moment.</p>"
        )
    warnings = summary.get("warnings") or []
    if warnings:
        items = "".join(f"<li>{esc(label)}{esc(w)}</li>" for w in warnings)
        out.append(f'<ul class="warn">{items}</ul>')
    return out


def _window_note(window: tuple[float, float] | None) -> list[str]:
    if window is None:
        return []
    return [
        f'<p class="warn">Figures: t = {window[0]:g}-{window[1]:g} s only (every sample); '
        "the metrics and tables are of the whole run.</p>"
    ]


def run_report_html(
    run_dir: Path,
    figs: Path | None = None,
    fmt: FigureFormat | None = None,
    window: tuple[float, float] | None = None,
) -> str:
    """The report page of a run folder (``summary.json`` + figures of folder ``figs``,
    default ``run_dir``, in format ``fmt``, drawn over ``window``)."""
    summary = _load_json(run_dir / "summary.json")
    scen, m = summary.get("scenario", {}), summary.get("metrics", {})
    paper = scen.get("paper") or {}
    ctrl = (scen.get("controller") or {}).get("kind", "run")
    body = _header(scen, f"{ctrl} run") + _window_note(window) + outcome_html(summary)
    body += ["<h2>Key metrics</h2>", key_metrics_table({ctrl: m})]
    tab = tables.run_tables(m, paper)
    if "steady" in m:
        tab = "\n\n".join(t for t in (tables.table3({ctrl: m}, paper), tab) if t)
    if tab:
        body += ["<h2>Tables (ours beside the paper)</h2>", text_tables_to_html(tab)]
    fig_html = _figures(figs or run_dir, fmt=fmt)
    if fig_html:
        body += ["<h2>Figures</h2>", fig_html]
    body += ["<h2>Scenario (expanded)</h2>", scenario_table(scen)]
    return _page(scen.get("scenario", {}).get("name", "run"), body, summary.get("versions", {}))


def _compare_subs(run_dir: Path, metrics: dict) -> dict[str, Path]:
    return {n: run_dir / n for n in metrics if (run_dir / n / "summary.json").is_file()}


def compare_report_html(
    run_dir: Path,
    figs: Path | None = None,
    fmt: FigureFormat | None = None,
    window: tuple[float, float] | None = None,
) -> str:
    """The report page of a compare folder (``compare.json``, ``compare.*``, sub-folders);
    the figures from folder ``figs`` (default ``run_dir``) as in :func:`run_report_html`."""
    metrics = _load_json(run_dir / "compare.json")
    if not metrics:
        raise ReportError(f"{run_dir / 'compare.json'}: no controllers in the file")
    subs = _compare_subs(run_dir, metrics)
    figs = figs or run_dir
    summaries = {n: _load_json(p / "summary.json") for n, p in subs.items()}
    first = next(iter(summaries.values()), {})
    scen = dict(first.get("scenario", {}))
    paper = scen.get("paper") or {}
    body = _header(scen, "controllers compared") + _window_note(window)
    for name, sub_summary in summaries.items():
        body += outcome_html(sub_summary, f"{name}: ")
    body += ["<h2>Key metrics</h2>", key_metrics_table(metrics)]
    if all("steady" in mm for mm in metrics.values()):
        body += ["<h2>Table 3 (ours beside the paper)</h2>"]
        body.append(text_tables_to_html(tables.table3(metrics, paper)))
    compare_figs = [p for p in (figs / f"compare.{f.value}" for f in FigureFormat) if p.is_file()]
    compare_figs = [p for p in compare_figs if fmt is None or p.suffix == f".{fmt.value}"]
    if compare_figs:
        body += ["<h2>Comparison</h2>", _figure(compare_figs[0])]
    for name in subs:
        ctrl = summaries[name].get("scenario", {}).get("controller")
        body.append(f"<h2>{esc(name)}</h2>")
        tab = tables.run_tables(metrics[name], paper)
        if tab:
            body.append(text_tables_to_html(tab))
        body.append(_figures(figs / name, prefix=f"{name}/", fmt=fmt))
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


def write_report(
    run_dir: Path,
    window: tuple[float, float] | None = None,
    fmt: FigureFormat | None = None,
) -> Path:
    """Write ``run_dir/report.html`` for a run folder or a compare folder.

    Parameters
    ----------
    run_dir : Path
        A folder written by ``sailnmpc run`` (``summary.json``) or ``sailnmpc compare``
        (``compare.json`` and one sub-folder per controller).
    window : tuple of float, optional
        ``(t0, t1)`` in s: the figures are redrawn from the logs over this window only (every
        sample), into sub-folder ``window-T0-T1s`` with its own ``report.html``.
    fmt : FigureFormat, optional
        Redraw the figures in this format from the logs and embed them; ``None`` embeds the
        figures already in the folder (PNG, or SVG where there is no PNG).

    Returns
    -------
    Path
        The report file (written atomically: a temporary file renamed into place).

    Raises
    ------
    ReportError
        If the folder has neither ``summary.json`` nor ``compare.json`` (one-line message).
    ScenarioError
        If the figures are to be redrawn and a log is missing, or the window is empty.
    """
    run_dir = Path(run_dir)
    is_run = (run_dir / "summary.json").is_file()
    if not is_run and not (run_dir / "compare.json").is_file():
        raise ReportError(
            f"{run_dir}: not a run or compare folder (no summary.json or compare.json)"
        )
    target = run_dir
    if window is not None or fmt is not None:
        from sailnmpc.analysis import figures  # matplotlib only when figures are redrawn

        fmt = fmt or FigureFormat.PNG
        compared = None if is_run else _load_json(run_dir / "compare.json")
        subs = None if compared is None else list(_compare_subs(run_dir, compared))
        if window is not None:
            target = run_dir / figures.window_folder(window)
        try:
            figures.redraw(run_dir, target, fmt, window, subs)
        except OSError as err:
            raise OutputError(f"{target}: cannot write: {err.strerror or err}") from None
    page = run_report_html if is_run else compare_report_html
    text = page(run_dir, target, fmt, window)
    out = target / "report.html"
    try:
        _atomic_write_text(out, text)
    except OSError as err:
        raise OutputError(f"{out}: cannot write: {err.strerror or err}") from None
    return out
