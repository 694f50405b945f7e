"""Issue 15 item 8: the command line's and the API's small promises, one test each."""

from __future__ import annotations

import errno
import os
import subprocess
import sys
from pathlib import Path

import pytest

from sailnmpc.cli import build_parser, main

CLI = [sys.executable, "-m", "sailnmpc.cli"]


def _closed_stdout(args: list[str], cwd: Path) -> subprocess.CompletedProcess:
    """Run the CLI with its stdout a pipe whose reader has gone (``... | head -1``)."""
    read, write = os.pipe()
    os.close(read)  # every write now fails with EPIPE
    try:
        return subprocess.run(
            [*CLI, *args], stdout=write, stderr=subprocess.PIPE, text=True, cwd=cwd, timeout=300
        )
    finally:
        os.close(write)


def test_a_closed_stdout_ends_quietly(scenario_file, tmp_path):
    done = _closed_stdout(["list"], tmp_path)
    assert (done.returncode, done.stderr) == (141, "")
    out = tmp_path / "o"
    done = _closed_stdout(["run", str(scenario_file()), "--out", str(out), "--quiet"], tmp_path)
    assert (done.returncode, done.stderr) == (141, "")
    assert (out / "report.html").is_file()  # written before the summary line failed


def test_version(capsys):
    from importlib import metadata

    with pytest.raises(SystemExit) as stop:
        main(["--version"])
    assert stop.value.code == 0
    assert capsys.readouterr().out == f"sailnmpc {metadata.version('sailnmpc')}\n"


def test_debug_is_accepted_after_the_command(tmp_path, capsys):
    bad = tmp_path / "bad.toml"
    bad.write_text("[scenario]\n")
    for argv in (["--debug", "run", str(bad)], ["run", str(bad), "--debug"]):
        assert main([*argv, "--out", str(tmp_path / "o")]) == 2
        err = capsys.readouterr().err
        assert "Traceback" in err and err.rstrip().endswith("scenario.name: Field required")
    assert main(["run", str(bad), "--out", str(tmp_path / "o")]) == 2
    assert "Traceback" not in capsys.readouterr().err


def test_help_texts():
    parser = build_parser()
    top = parser.format_help()
    assert "``" not in top and "sailnmpc list | run | compare" in top
    sub = parser._subparsers._group_actions[0].choices
    run_help = sub["run"].format_help()
    assert "scenario TOML file or shipped name" in run_help and "default paper-comb" in run_help
    assert "scenario TOML file" in sub["compare"].format_help()


def test_list_includes_the_campaigns(capsys):
    from sailnmpc.campaign.cli import shipped_campaigns

    assert main(["list"]) == 0
    lines = capsys.readouterr().out.splitlines()
    names = {line.split()[0]: line for line in lines}
    for name in shipped_campaigns():
        assert "(sweep)" in names[name]
    assert "64 runs" in names["paper-comb-robustness"]  # 8 rotations x 8 seeds


def test_casadi_warnings_are_withheld_and_counted(capfd):
    import casadi as ca

    from sailnmpc.sim.messages import casadi_warnings_collected

    x = ca.MX.sym("x")
    opts = {"print_time": False, "ipopt.print_level": 0, "ipopt.sb": "yes"}
    solver = ca.nlpsol("s", "ipopt", {"x": x, "f": ca.sqrt(x - 1)}, opts)
    with casadi_warnings_collected() as seen:
        solver(x0=-5.0)  # sqrt of a negative number: NaN warnings
        print("other text still arrives", file=sys.stderr)
    err = capfd.readouterr().err
    assert err == "other text still arrives\n"
    assert seen.count >= 1 and "NaN detected" in seen.first
    assert seen.summary().count("\n") == 0 and str(seen.count) in seen.summary()


def test_a_full_disk_names_the_output_folder(scenario_file, tmp_path, capsys, monkeypatch):
    real = Path.write_text

    def write_text(self, *args, **kwargs):
        if self.name == "timeseries.csv":
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
        return real(self, *args, **kwargs)

    monkeypatch.setattr(Path, "write_text", write_text)
    out = tmp_path / "o"
    assert main(["run", str(scenario_file()), "--out", str(out), "--quiet"]) == 2
    err = capsys.readouterr().err
    assert err == f"sailnmpc: error: {out}: cannot write the results: No space left on device\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["scenario.toml"]


def test_to_frame_without_pandas_says_how_to_get_it(monkeypatch):
    from sailnmpc.sim.log import Log

    monkeypatch.setitem(sys.modules, "pandas", None)
    with pytest.raises(ImportError, match="pip install pandas"):
        Log(1).result().to_frame()


def test_simulate_none_is_a_type_error_and_scenario_error_is_exported():
    import sailnmpc
    from sailnmpc.scenarios.schema import ScenarioError

    with pytest.raises(TypeError, match="load_scenario"):
        sailnmpc.simulate(None)
    assert sailnmpc.ScenarioError is ScenarioError
    with pytest.raises(sailnmpc.ScenarioError, match="unknown scenario name"):
        sailnmpc.load_scenario("no-such-scenario")


def test_seeded_nmpc_timeseries_is_byte_identical_and_timing_is_apart(tmp_path):
    from sailnmpc.sim.log import Result

    runs = [tmp_path / "a", tmp_path / "b"]
    for out in runs:
        argv = ["run", "paper-variable-wind", "--duration", "20", "--out", str(out), "--quiet"]
        assert main(argv) == 0
    a, b = ((out / "timeseries.csv").read_bytes() for out in runs)
    assert a == b and b"solve_time" not in a.splitlines()[0]
    timing = (runs[0] / "timing.csv").read_text().splitlines()
    assert timing[0] == "t_s,solve_time_s" and len(timing) == 1 + 200
    result = Result.from_csv(runs[0] / "timeseries.csv")  # with timing.csv beside it
    assert result["solve_time_s"].min() > 0.0 and result["solver_status"].max() >= 0
