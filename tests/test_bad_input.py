"""Every bad input of issue 15 is refused before anything runs: exit code 2, one line on
stderr naming the file (or option) and the field, and no output folder afterwards."""

from __future__ import annotations

import pytest

from sailnmpc.cli import main
from tests.conftest import OPEN_LOOP

CSV_HEADER = "t_s,speed_mps,from_deg\n"


def _sub(old: str, new: str):
    def transform(text: str) -> str:
        assert old in text
        return text.replace(old, new)

    return transform


def _append(extra: str):
    return lambda text: text + extra


def _csv_wind(name: str):
    return _sub('kind = "paper-variable"', f'kind = "csv"\nfile = "{name}"')


#: csv files the cases refer to (bytes)
CSV_FILES = {
    "fast.csv": (CSV_HEADER + "0,12,0\n10,75,0\n").encode(),
    "latin1.csv": (CSV_HEADER + "0,12,0\n10,12,0 # caf\xe9\n").encode("latin-1"),
    "nul.csv": (CSV_HEADER + "0,12,0\n10,1\x002,0\n").encode(),
    "text.csv": (CSV_HEADER + "0,12,0\n10,twelve,0\n").encode(),
}

# (id, scenario text transform, CLI options, words the one line must hold)
# "{file}" in the words is the scenario file's path, "{dir}" its folder
CASES = [
    # item 5: scenario names are folder names
    ("name-escapes", _sub('"t-open-loop"', '"../../escaped"'), [], ["{file}", "scenario.name"]),
    ("name-slash", _sub('"t-open-loop"', '"a/b"'), [], ["{file}", "scenario.name", "'/'"]),
    ("name-dotdot", _sub('"t-open-loop"', '".."'), [], ["{file}", "scenario.name"]),
    ("name-dot", _sub('"t-open-loop"', '"."'), [], ["{file}", "scenario.name"]),
    ("name-space", _sub('"t-open-loop"', '"my run"'), [], ["{file}", "scenario.name"]),
    ("name-empty", _sub('"t-open-loop"', '""'), [], ["{file}", "scenario.name"]),
    # item 6: booleans and floats where numbers / integers belong
    ("duration-true", _sub("duration_s = 20.0", "duration_s = true"), [], ["scenario.duration_s"]),
    ("seed-true", _sub("seed = 3", "seed = true"), [], ["{file}", "scenario.seed"]),
    ("seed-float", _sub("seed = 3", "seed = 2.5"), [], ["{file}", "scenario.seed", "integer"]),
    (
        "heading-true",
        _sub("heading_deg = 90.0", "heading_deg = false"),
        [],
        ["initial.heading_deg"],
    ),
    ("number-as-text", _sub("sail_deg = 40.0", 'sail_deg = "40"'), [], ["controller.sail_deg"]),
    # item 6: sizes against limits, the limit in the message
    ("one-sample", _sub("duration_s = 20.0", "duration_s = 0.04"), [], ["shorter than one sample"]),
    ("samples", _sub("duration_s = 20.0", "duration_s = 1e12"), [], ["1,000,000 samples"]),
    ("sample-time", _sub("sample_time_s = 0.1", "sample_time_s = 1e-300"), [], ["0.001"]),
    (
        "step-tiny",
        _append("[plant]\ninternal_step_s = 1e-6\n"),
        [],
        ["plant.internal_step_s", "0.0001"],
    ),
    (
        "substeps",
        lambda s: (
            s.replace("sample_time_s = 0.1", "sample_time_s = 0.5")
            + "[plant]\ninternal_step_s = 1e-4\n"
        ),
        [],
        ["plant.internal_step_s", "limit of 1000"],
    ),
    (
        "step-above-sample",
        _append("[plant]\ninternal_step_s = 0.2\n"),
        [],
        ["plant.internal_step_s"],
    ),
    ("capsize-0", _append("[plant]\ncapsize_deg = 0.0\n"), [], ["plant.capsize_deg"]),
    (
        "starts-capsized",
        _sub("heading_deg = 90.0", "heading_deg = 90.0\nroll_deg = -75.0"),
        [],
        ["{file}", "initial.roll_deg", "capsized already"],
    ),
    (
        "wind-huge",
        _sub('"paper-variable"', '"paper-variable"\nspeed_mps = 1e6'),
        [],
        ["wind.speed_mps", "60"],
    ),
    ("wind-gusts", _sub('"paper-variable"', '"paper-variable"\nspeed_mps = 59.5'), [], ["60 m/s"]),
    (
        "wind-constant",
        _sub('kind = "paper-variable"', 'kind = "constant"\nspeed_mps = 61'),
        [],
        ["wind.speed_mps", "60"],
    ),
    # [sensors] (issue 17): ranges, unknown keys, presets, the estimator sub-table
    ("sensors-negative", _append("[sensors]\ngps_noise_m = -1.0\n"), [], ["sensors.gps_noise_m"]),
    ("sensors-unknown", _append("[sensors]\nlidar_hz = 5.0\n"), [], ["sensors.lidar_hz"]),
    ("sensors-preset", _append('[sensors]\npreset = "perfect"\n'), [], ["sensors.preset"]),
    (
        "sensors-estimator",
        _append("[sensors.estimator]\ninternal_step_s = 0.0\n"),
        [],
        ["{file}", "sensors.estimator.internal_step_s"],
    ),
    # item 6: boat and limits errors name the file
    (
        "boat-added-mass",
        _append("[boat]\nadded_mass_x_kg = 300.0\n"),
        [],
        ["{file}", "boat.added_mass_x_kg"],
    ),
    (
        "boat-negative",
        _append("[boat]\ninertia_zz_kgm2 = -1.0\n"),
        [],
        ["{file}", "boat.inertia_zz_kgm2"],
    ),
    (
        "boat-unknown",
        _append("[boat]\nmast_height_m = 3.0\n"),
        [],
        ["{file}", "boat.mast_height_m"],
    ),
    (
        "speed-limits",
        _append("[limits]\nu_min_mps = 2.0\nu_max_mps = 1.0\n"),
        [],
        ["{file}", "limits.u_max_mps"],
    ),
    # item 6: CSV wind files: the file and the row
    ("csv-too-fast", _csv_wind("fast.csv"), [], ["{dir}/fast.csv:3", "60 m/s"]),
    ("csv-not-utf8", _csv_wind("latin1.csv"), [], ["{dir}/latin1.csv", "not UTF-8"]),
    ("csv-nul", _csv_wind("nul.csv"), [], ["{dir}/nul.csv:3", "not a number"]),
    ("csv-text", _csv_wind("text.csv"), [], ["{dir}/text.csv:3", "not a number"]),
    ("csv-missing", _csv_wind("missing.csv"), [], ["wind.file", "missing.csv"]),
    # item 6: command-line sizes
    ("duration-inf", None, ["--duration", "inf"], ["--duration", "scenario.duration_s", "finite"]),
    ("duration-nan", None, ["--duration", "nan"], ["--duration", "finite"]),
    ("duration-huge", None, ["--duration", "1e12"], ["--duration", "1,000,000 samples"]),
    ("duration-zero", None, ["--duration", "0"], ["--duration", "greater than 0"]),
    ("duration-tiny", None, ["--duration", "0.01"], ["--duration", "shorter than one sample"]),
    # item 8: an empty --out
    ("out-empty", None, ["--out", ""], ["--out", "empty"]),
]


@pytest.mark.parametrize(
    ("label", "transform", "options", "words"), CASES, ids=[c[0] for c in CASES]
)
def test_bad_scenario_input_is_one_line_exit_2_and_nothing_written(
    label, transform, options, words, scenario_file, tmp_path, capsys, monkeypatch
):
    for name, blob in CSV_FILES.items():
        (tmp_path / name).write_bytes(blob)
    path = scenario_file(transform(OPEN_LOOP) if transform else OPEN_LOOP)
    monkeypatch.chdir(tmp_path)  # the default output folder out/NAME would land here
    out = tmp_path / "results"
    argv = ["run", str(path), "--quiet"]
    argv += options if "--out" in options else ["--out", str(out), *options]
    code = main(argv)
    err = capsys.readouterr().err
    assert code == 2, err
    assert err.count("\n") == 1 and err.startswith("sailnmpc: error: "), err
    assert "Traceback" not in err
    for word in words:
        word = word.format(file=path, dir=tmp_path)
        assert word in err, (word, err)
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted([path.name, *CSV_FILES])


@pytest.mark.parametrize(
    ("blob", "words"),
    [
        (b"\x89PNG\r\n\x1a\n\x00\x00\x00\rIHDR\xff\xfe", ["not UTF-8 text"]),  # binary
        ('[scenario]\nname = "caf\xe9"\n'.encode("latin-1"), ["not UTF-8 text", "byte 22"]),
    ],
    ids=["binary", "latin-1"],
)
def test_files_that_are_not_utf8_text_are_named(blob, words, tmp_path, capsys):
    path = tmp_path / "scenario.toml"
    path.write_bytes(blob)
    for command in ("run", "compare", "sweep"):
        code = main([command, str(path), "--out", str(tmp_path / "o"), "--quiet"])
        err = capsys.readouterr().err
        assert code == 2 and err.count("\n") == 1, (command, err)
        assert f"{path}: " in err and all(w in err for w in words), (command, err)
        assert not (tmp_path / "o").exists()


def test_a_byte_order_mark_is_accepted_in_scenario_and_csv_files(scenario_file, tmp_path):
    (tmp_path / "wind.csv").write_bytes(("\ufeff" + CSV_HEADER + "0,12,0\n100,12,0\n").encode())
    with_csv = _csv_wind("wind.csv")(OPEN_LOOP).replace("duration_s = 20.0", "duration_s = 2.0")
    path = tmp_path / "bom.toml"
    path.write_bytes(("\ufeff" + with_csv).encode())
    out = tmp_path / "o"
    assert main(["run", str(path), "--out", str(out), "--quiet"]) == 0
    rows = (out / "timeseries.csv").read_text().splitlines()
    assert rows[1].split(",")[rows[0].split(",").index("wind_speed_mps")] == "12"


def test_bad_campaign_names_and_sweep_overrides(tmp_path, scenario_file, capsys):
    scen = scenario_file()
    camp = tmp_path / "camp.toml"
    cases = [
        (
            f'[campaign]\nname = "../up"\nscenario = "{scen.name}"\n',
            [],
            [f"{camp}: campaign.name"],
        ),
        (f'[campaign]\nscenario = "{scen.name}"\ncapsize_deg = 60\n', [], ["capsize_deg"]),
        (f'[campaign]\nscenario = "{scen.name}"\nseeds = true\n', [], ["campaign.seeds"]),
        (None, ["--set", "scenario.name=../x"], ["scenario.name"]),
        (None, ["--set", "scenario.duration_s=1e12"], ["1,000,000 samples"]),
        (None, ["--capsize-deg", "0"], ["plant.capsize_deg"]),
    ]
    for text, options, words in cases:
        target = scen
        if text is not None:
            camp.write_text(text)
            target = camp
        code = main(["sweep", str(target), "--out", str(tmp_path / "o"), "--quiet", *options])
        err = capsys.readouterr().err
        assert code == 2 and err.count("\n") == 1, (options, err)
        assert all(w in err for w in words), (words, err)
        assert not (tmp_path / "o").exists()


def test_polar_wind_speed_limit(tmp_path, capsys):
    assert main(["polar", "--wind-speed", "61", "--out", str(tmp_path / "p")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "--wind-speed" in err and "60 m/s" in err
    assert not (tmp_path / "p").exists()


@pytest.mark.parametrize("command", ["report", "animate"])
def test_binary_run_folders_are_named(command, tmp_path, capsys):
    folder = tmp_path / "run"
    folder.mkdir()
    for name in ("summary.json", "timeseries.csv"):
        (folder / name).write_bytes(b"\x89PNG\r\n\x1a\n\x00\xff\xfe")
    assert main([command, str(folder)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and f"{folder}/" in err, err
    assert sorted(p.name for p in folder.iterdir()) == ["summary.json", "timeseries.csv"]
