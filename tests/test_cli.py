"""The ``sag`` command line: list, run, replay and the error paths (exit code 2)."""

from __future__ import annotations

import json
import shutil
import subprocess
from pathlib import Path

import pytest

from sag_app.cli import main

FAST = ["--set", "camera.enabled=false", "--duration", "0.2"]


def test_list_shows_every_scenario_with_a_description(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["list"]) == 0
    out = capsys.readouterr().out
    assert "settle" in out and "posture" in out


def test_unknown_scenario_exits_2_and_lists_names(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["run", "no_such_thing"]) == 2
    err = capsys.readouterr().err
    assert "unknown scenario 'no_such_thing'" in err and "settle" in err


def test_bad_override_exits_2_naming_the_key(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["run", "settle", "--set", "camera.rate_hz=-3"]) == 2
    assert "key 'camera.rate_hz'" in capsys.readouterr().err


def test_bad_file_exits_2_naming_file_and_key(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    bad = tmp_path / "broken.toml"
    bad.write_text('[world.bottle]\npos = [1.0, "a", 0.0]\n')
    assert main(["run", str(bad)]) == 2
    err = capsys.readouterr().err
    assert "broken.toml" in err and "world.bottle.pos[1]" in err


def test_run_then_replay_verifies_the_hash(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "run"
    assert main(["run", "settle", *FAST, "--seed", "3", "--out", str(out), "--no-record"]) == 0
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["seed"] == 3 and not (out / "run.rrd").exists()
    capsys.readouterr()
    assert main(["replay", str(out), "--out", str(tmp_path / "again")]) == 0
    assert "replay identical" in capsys.readouterr().out


def test_replay_detects_a_changed_trajectory(tmp_path: Path) -> None:
    out = tmp_path / "run"
    assert main(["run", "settle", *FAST, "--out", str(out), "--no-record"]) == 0
    metrics = json.loads((out / "metrics.json").read_text())
    metrics["state_hash"] = "0" * 64
    (out / "metrics.json").write_text(json.dumps(metrics))
    assert main(["replay", str(out), "--out", str(tmp_path / "again")]) == 1


def test_replay_of_a_non_run_directory_exits_2(tmp_path: Path) -> None:
    assert main(["replay", str(tmp_path)]) == 2


@pytest.mark.skipif(shutil.which("sag") is None, reason="console script not installed")
def test_console_script_is_installed(tmp_path: Path) -> None:
    done = subprocess.run(["sag", "run", "nope"], capture_output=True, text=True, check=False)
    assert done.returncode == 2 and "valid names" in done.stderr


@pytest.mark.parametrize("replay", ["{}", "[]", '{"scenario": 3}'])
def test_replay_of_a_malformed_replay_file_exits_2(tmp_path: Path, replay: str) -> None:
    out = tmp_path / "run"
    assert main(["run", "settle", *FAST, "--out", str(out), "--no-record"]) == 0
    (out / "replay.json").write_text(replay)
    assert main(["replay", str(out)]) == 2


def test_replay_of_an_interrupted_run_exits_2(tmp_path: Path) -> None:
    out = tmp_path / "run"
    assert main(["run", "settle", *FAST, "--out", str(out), "--no-record"]) == 0
    metrics = json.loads((out / "metrics.json").read_text())
    (out / "metrics.json").write_text(json.dumps({**metrics, "interrupted": True}))
    assert main(["replay", str(out)]) == 2


def test_a_run_that_fails_to_assemble_leaves_the_earlier_run_intact(tmp_path: Path) -> None:
    out = tmp_path / "run"
    assert main(["run", "settle", *FAST, "--out", str(out), "--no-record"]) == 0
    before = {p.name: p.read_bytes() for p in out.iterdir()}
    bad = ["--set", "disturbances=[{body='no_such_body'}]"]
    assert main(["run", "settle", *FAST, *bad, "--out", str(out), "--no-record"]) == 2
    assert {p.name: p.read_bytes() for p in out.iterdir()} == before
    assert main(["replay", str(out)]) == 0
    assert [p.name for p in tmp_path.iterdir()] == ["run"]  # no staging directory left
