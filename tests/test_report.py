"""HTML report: self-contained (every image a data: URI), tables beside the paper's numbers,
renders in headless Chromium without a failed request or a console message."""

from __future__ import annotations

import argparse
import base64
import http.server
import json
import shutil
import subprocess
import threading
from html.parser import HTMLParser
from pathlib import Path

import pytest

from sailnmpc.analysis import tables
from sailnmpc.analysis.cli_extra import add_report_parser
from sailnmpc.analysis.formats import FigureFormat
from sailnmpc.analysis.html_tables import text_table_to_html, text_tables_to_html
from sailnmpc.analysis.report import ReportError, write_report
from sailnmpc.cli import main

TRAJ = """
[scenario]
name = "t-traj"
description = "two short legs <east & north>, PID"
duration_s = 130.0
sample_time_s = 0.1
seed = 2
[initial]
u_mps = 0.5
heading_deg = 90.0
[wind]
kind = "constant"
speed_mps = 12.0
from_deg = 0.0
[reference]
kind = "trajectory"
legs = [
  { duration_s = 15.0, speed_mps = 1.0, course_deg = 90.0 },
  { duration_s = 115.0, speed_mps = 0.5, course_deg = 0.0 },
]
[guidance]
corridor_m = 4.0
[controller]
kind = "pid"
[analysis]
leg_settle_s = 5.0
[[paper.legs]]
x_e = [4.63, 0.00, 0.56]
y_e = [2.32, 0.00, 0.34]
D = [5.18, 0.01, 0.72]
"""

COMPARE = """
[scenario]
name = "t-compare"
description = "PID versus open loop"
duration_s = 30.0
sample_time_s = 0.1
seed = 2
[initial]
u_mps = 0.5
[wind]
kind = "constant"
speed_mps = 12.0
from_deg = 0.0
[reference]
kind = "setpoints"
schedule = [{ t_s = 0.0, u_mps = 1.0, heading_deg = 130.0 }]
[compare]
controllers = [{ kind = "pid" }, { kind = "open-loop", sail_deg = -40.0 }]
[analysis]
steady_from_s = 20.0
[paper.table3]
pid = [2.48, -0.01, -1.48, -0.00, 0.68, -0.04]
"""

CHROMIUM_FLAGS = (
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--enable-logging=stderr",
    "--v=0",
)


class _Page(HTMLParser):
    """Collects images, resource references, scripts and table cells."""

    def __init__(self) -> None:
        super().__init__()
        self.imgs: list[str] = []
        self.refs: list[str] = []
        self.scripts = 0
        self.cells: list[str] = []
        self._in_cell = False
        #: per table: its caption and the cell counts (colspan counted) of its header row and
        #: of each body row
        self.tables: list[dict] = []
        self._section = ""

    def handle_starttag(self, tag: str, attrs: list[tuple[str, str | None]]) -> None:
        a = dict(attrs)
        if tag == "img":
            self.imgs.append(a.get("src") or "")
        if tag == "script":
            self.scripts += 1
        for key in ("src", "href"):
            if key in a and tag != "img":
                self.refs.append(a[key] or "")
        if tag in ("td", "th"):
            self._in_cell = True
            row = self.tables[-1]["head" if self._section == "thead" else "rows"][-1]
            row.append(int(a.get("colspan") or 1))
        if tag == "table":
            self.tables.append({"caption": "", "head": [], "rows": []})
        if tag in ("thead", "tbody"):
            self._section = tag
        if tag == "tr":
            self.tables[-1]["head" if self._section == "thead" else "rows"].append([])
        if tag == "caption":
            self._section = "caption"

    def handle_endtag(self, tag: str) -> None:
        if tag in ("td", "th"):
            self._in_cell = False
        if tag in ("thead", "tbody", "caption"):
            self._section = ""

    def handle_data(self, data: str) -> None:
        if self._section == "caption":
            self.tables[-1]["caption"] += data
        if self._in_cell and data.strip():
            self.cells.append(data.strip())

    def ragged_rows(self) -> list[tuple[str, int, int]]:
        """Rows (table caption, cells, expected) with more or fewer cells than the table's
        header row (or, in a table without a header, than its first row)."""
        bad = []
        for tab in self.tables:
            rows = [sum(r) for r in tab["rows"]]
            width = sum(tab["head"][0]) if tab["head"] else (rows[0] if rows else 0)
            bad += [(tab["caption"], n, width) for n in rows if n != width]
        return bad


def _parse(path: Path) -> _Page:
    page = _Page()
    page.feed(path.read_text(encoding="utf-8"))
    return page


@pytest.fixture(scope="module")
def folders(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    root = tmp_path_factory.mktemp("report")
    (root / "traj.toml").write_text(TRAJ)
    (root / "cmp.toml").write_text(COMPARE)
    assert main(["run", str(root / "traj.toml"), "--out", str(root / "run"), "--quiet"]) == 0
    assert main(["compare", str(root / "cmp.toml"), "--out", str(root / "cmp"), "--quiet"]) == 0
    return {"run": root / "run", "cmp": root / "cmp"}


def _check_self_contained(page: _Page, folder: Path, n_images: int, fmt: str = "png") -> None:
    assert page.scripts == 0
    assert all(r.startswith("data:") for r in page.refs), page.refs
    assert len(page.imgs) == n_images
    for src in page.imgs:
        head, _, data = src.partition(",")
        if fmt == "png":
            assert head == "data:image/png;base64"
            assert base64.b64decode(data)[:8] == b"\x89PNG\r\n\x1a\n"
        else:
            assert head == "data:image/svg+xml;base64"
            assert b"<svg" in base64.b64decode(data)[:2000]
    assert page.ragged_rows() == []


def test_run_report_is_self_contained_with_paper_numbers(folders: dict[str, Path]) -> None:
    out = write_report(folders["run"])
    assert out == folders["run"] / "report.html"
    page = _parse(out)
    pngs = sorted(folders["run"].glob("*.png"))
    assert {p.name for p in pngs} >= {"states.png", "track.png", "errors.png"}
    assert {"closeup-corner.png"} <= {p.name for p in pngs}  # the corner at t = 15 s
    _check_self_contained(page, folders["run"], len(pngs))
    cells = set(page.cells)
    assert {"4.63", "2.32", "5.18", "0.72", "paper", "ours"} <= cells  # Table 9 beside ours
    assert {"0-15 s", "15-130 s"} <= cells
    assert "max |roll| (deg)" in cells and "solver failures" in cells
    assert "[guidance]" in cells and "corridor_m" in cells  # the expanded scenario
    text = out.read_text(encoding="utf-8")
    assert "two short legs &lt;east &amp; north&gt;, PID" in text  # escaped description
    assert not list(folders["run"].glob(".report.html.*"))  # no temporary file left


def test_compare_report_has_table3_and_every_figure(folders: dict[str, Path]) -> None:
    page = _parse(write_report(folders["cmp"]))
    n = len(list(folders["cmp"].glob("*.png"))) + len(list(folders["cmp"].glob("*/*.png")))
    _check_self_contained(page, folders["cmp"], n)
    cells = set(page.cells)
    assert {"2.48", "-1.48", "0.68", "pid", "open-loop", "paper"} <= cells
    assert "u_ss (m/s)" in cells and "roll_ss (deg)" in cells


def test_text_table_to_html_keeps_cells_with_spaces() -> None:
    metrics = {
        "steady": {
            "t_start_s": 1.0,
            "t_end_s": 2.0,
            "u_mean_mps": 0.5,
            "v_mean_mps": 0.0,
            "speed_error_signed_mean_mps": 0.1,
            "heading_error_signed_mean_deg": 2.0,
            "roll_mean_deg": -3.0,
        },
        "max_abs_roll_deg": 12.5,
    }
    html_table = text_table_to_html(tables.table3({"nmpc": metrics}, {"table3": {}}))
    assert "<th>max roll (deg)</th>" in html_table
    assert '<td class="num">12.50</td>' in html_table and '<td class="num">-3.00</td>' in html_table


def test_table9_notes_are_a_table_of_their_own(folders: dict[str, Path]) -> None:
    page = _parse(write_report(folders["run"]))
    notes = [t for t in page.tables if t["caption"].startswith("Table 9 notes")]
    assert len(notes) == 1 and "after its first 5 s" in notes[0]["caption"]
    assert len(notes[0]["rows"]) == 2  # one row per leg, as many cells as the header
    assert {"after (s)", "mean |x_e| (m)", "made good (m/s)", "reference (m/s)"} <= set(page.cells)
    assert not [c for c in page.cells if "after its first" in c]  # no note split into cells
    # the terminal shows the same tables: every block is a grid (a note line would raise)
    summary = json.loads((folders["run"] / "summary.json").read_text())
    text = tables.run_tables(summary["metrics"], summary["scenario"]["paper"])
    html_tables = text_tables_to_html(text)
    assert html_tables.count("<table>") == 2 and "Table 9 notes" in text


def test_text_table_to_html_refuses_a_note_line_under_a_table() -> None:
    block = (
        "Table 9\nleg       source  x_e max\n-------------------------\n"
        "0-1000 s  ours    3.91\n  leg 1 after its first 100 s: mean |x_e| 0.02 m"
    )
    with pytest.raises(ValueError, match="not on the header's grid"):
        text_table_to_html(block)


def test_report_window_and_svg(folders: dict[str, Path], tmp_path: Path) -> None:
    run = tmp_path / "run"
    shutil.copytree(folders["run"], run)
    out = write_report(run, window=(5.0, 20.0))
    assert out == run / "window-5-20s" / "report.html"
    page = _parse(out)
    _check_self_contained(page, out.parent, 3)  # states, track, errors of the window
    assert "t = 5-20 s only" in out.read_text(encoding="utf-8")
    out = write_report(run, fmt=FigureFormat.SVG)
    svgs = sorted(p.name for p in run.glob("*.svg"))
    assert {"states.svg", "track.svg", "errors.svg", "closeup-corner.svg"} <= set(svgs)
    _check_self_contained(_parse(out), run, len(svgs), fmt="svg")
    cmp = tmp_path / "cmp"
    shutil.copytree(folders["cmp"], cmp)
    out = write_report(cmp, window=(10.0, 20.0))
    assert (out.parent / "compare.png").is_file() and (out.parent / "pid" / "states.png").is_file()
    _check_self_contained(_parse(out), out.parent, len(list(out.parent.rglob("*.png"))))


def test_cli_report_window_and_format(
    folders: dict[str, Path], tmp_path: Path, capsys: pytest.CaptureFixture
) -> None:
    run = tmp_path / "run"
    shutil.copytree(folders["run"], run)
    assert main(["report", str(run), "--window", "0:10", "--format", "svg"]) == 0
    assert "window-0-10s/report.html" in capsys.readouterr().out
    assert (run / "window-0-10s" / "states.svg").is_file()
    before = sorted(p.name for p in run.rglob("*"))
    for bad in ("150:160", "20:10", "5", "a:b", "nan:3"):
        assert main(["report", str(run), "--window", bad]) == 2, bad
        err = capsys.readouterr().err.strip()
        assert err.startswith("sailnmpc: error: --window:") and "\n" not in err, err
    assert sorted(p.name for p in run.rglob("*")) == before  # nothing written


def test_report_of_a_folder_without_results_is_one_line(tmp_path: Path) -> None:
    with pytest.raises(ReportError) as err:
        write_report(tmp_path)
    msg = str(err.value)
    assert "\n" not in msg and "summary.json" in msg and str(tmp_path) in msg
    parser = argparse.ArgumentParser()
    add_report_parser(parser.add_subparsers(dest="command"))
    args = parser.parse_args(["report", str(tmp_path)])
    with pytest.raises(ReportError):
        args.fn(args)
    assert not (tmp_path / "report.html").exists()


def test_cli_report(
    folders: dict[str, Path], tmp_path: Path, capsys: pytest.CaptureFixture
) -> None:
    try:
        code = main(["report", str(folders["run"])])
    except SystemExit:
        pytest.skip("sailnmpc.cli does not register the report command yet")
    assert code == 0 and "report.html" in capsys.readouterr().out
    assert main(["report", str(tmp_path)]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("sailnmpc: error:") and "\n" not in err


def _render(
    page: Path, tmp_path: Path, screenshot: Path | None = None
) -> tuple[list[str], list[str], str]:
    """Serve ``page``'s folder on localhost, load it in headless Chromium; returns the
    request log lines, Chromium's console lines and the dumped DOM (or, with ``screenshot``,
    writes a 1280 px wide screenshot there instead of dumping the DOM)."""
    requests: list[str] = []

    class Handler(http.server.SimpleHTTPRequestHandler):
        def __init__(self, *args, **kwargs):
            super().__init__(*args, directory=str(page.parent), **kwargs)

        def log_message(self, fmt: str, *args) -> None:
            requests.append(fmt % args)

    server = http.server.ThreadingHTTPServer(("127.0.0.1", 0), Handler)
    thread = threading.Thread(target=server.serve_forever, daemon=True)
    thread.start()
    try:
        url = f"http://127.0.0.1:{server.server_address[1]}/{page.name}"
        proc = subprocess.run(
            [
                shutil.which("chromium") or "/usr/bin/chromium",
                *CHROMIUM_FLAGS,
                f"--user-data-dir={tmp_path / 'chromium-profile'}",
                *(
                    ["--dump-dom"]
                    if screenshot is None
                    else [
                        f"--screenshot={screenshot}",
                        "--window-size=1280,3000",
                        "--hide-scrollbars",
                    ]
                ),
                url,
            ],
            capture_output=True,
            text=True,
            timeout=120,
        )
    finally:
        server.shutdown()
        server.server_close()
        thread.join(timeout=5)
    assert proc.returncode == 0, proc.stderr[-2000:]
    console = [ln for ln in proc.stderr.splitlines() if "CONSOLE" in ln or "Uncaught" in ln]
    return requests, console, proc.stdout


@pytest.mark.skipif(
    shutil.which("chromium") is None and not Path("/usr/bin/chromium").exists(),
    reason="chromium is not installed (apt-get install -y chromium)",
)
def test_report_renders_in_headless_chromium(folders: dict[str, Path], tmp_path: Path) -> None:
    # the harness itself must catch a missing asset and a console error
    bad = tmp_path / "site" / "bad.html"
    bad.parent.mkdir()
    bad.write_text(
        '<!DOCTYPE html><html><head><link rel="icon" href="data:,"></head><body>'
        '<img src="missing.png"><script>console.error("boom")</script></body></html>'
    )
    requests, console, _ = _render(bad, tmp_path)
    assert any('"GET /missing.png' in r and " 404 " in r for r in requests), requests
    assert any("boom" in c for c in console), console

    for name in ("run", "cmp"):
        report = write_report(folders[name])
        requests, console, dom = _render(report, tmp_path)
        assert len(requests) == 1 and '"GET /report.html' in requests[0], requests
        assert " 200 " in requests[0]
        assert console == [], console
        assert "Key metrics" in dom and "<table" in dom
        assert dom.count('src="data:image/png;base64,') == len(_parse(report).imgs)
        rendered = _Page()
        rendered.feed(dom)  # the DOM as Chromium built it: no row wider or narrower
        assert rendered.tables and rendered.ragged_rows() == []
        shot = tmp_path / f"report-{name}.png"  # kept in the test's folder to look at
        _render(report, tmp_path, screenshot=shot)
        assert shot.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
        assert int.from_bytes(shot.read_bytes()[16:20], "big") == 1280  # IHDR width
