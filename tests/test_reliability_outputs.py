"""Outputs are transactional; unwritable outputs fail first; divergence is loud; replays verify."""

from __future__ import annotations

import json
import tempfile
from pathlib import Path

import pytest

import sag_app.app
from sag_app import fingerprints
from sag_app.app import RunOptions, run_scenario
from sag_app.cli import main
from sag_app.errors import ConfigError
from sag_app.scenario import load_scenario

FAST = ["--set", "camera.enabled=false", "--duration", "0.1"]
NO_REC = [*FAST, "--no-record"]
BLOW_UP = [  # a 5 kN push on a finger: MuJoCo reports a bad qacc and resets within 0.2 s
    "--set",
    "disturbances=[{body='gripper_finger_left', force_n=[5000, 5000, 5000], "
    "torque_nm=[1000, 1000, 1000], duration_s=1.0}]",
]


def _files(out: Path) -> dict[str, bytes]:
    return {p.name: p.read_bytes() for p in sorted(out.iterdir())}


def _run(out: Path, *extra: str) -> int:
    return main(["run", "settle", *NO_REC, *extra, "--out", str(out)])


def test_a_crash_in_the_run_leaves_the_earlier_run_and_no_staging(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    out = tmp_path / "run"
    assert _run(out) == 0
    before = _files(out)

    def crash(*_args: object) -> None:
        raise RuntimeError("boom")

    monkeypatch.setattr(sag_app.app, "collect_metrics", crash)
    with pytest.raises(RuntimeError):
        run_scenario(load_scenario("settle", ["sim.duration_s=0.05"]), RunOptions(out, False))
    assert _files(out) == before and sorted(p.name for p in tmp_path.iterdir()) == ["run"]


def test_a_new_run_replaces_every_file_of_the_old_one(tmp_path: Path) -> None:
    out = tmp_path / "run"
    assert main(["run", "settle", *FAST, "--out", str(out)]) == 0
    (out / "features.png").write_bytes(b"an old plot")
    (out / "video.mp4").write_bytes(b"an old --video run")
    (out / "notes.txt").write_text("mine")
    assert _run(out, "--seed", "7") == 0
    assert sorted(p.name for p in out.iterdir()) == ["metrics.json", "notes.txt", "replay.json"]
    assert json.loads((out / "metrics.json").read_text())["seed"] == 7


@pytest.mark.parametrize("where", ["file", "under_file"])
def test_an_unwritable_out_exits_2_before_the_simulation(
    tmp_path: Path, where: str, capsys: pytest.CaptureFixture[str]
) -> None:
    blocker = tmp_path / "blocker"
    blocker.write_text("a file")
    out = blocker if where == "file" else blocker / "run"
    assert main(["run", "settle", *NO_REC, "--duration", "600", "--out", str(out)]) == 2
    captured = capsys.readouterr()
    assert "--out" in captured.err and "sim_time_s" not in captured.out  # it never ran
    assert blocker.read_text() == "a file"


def test_a_diverged_simulation_stops_the_run_and_exits_3(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "run"
    assert main(["run", "settle", *NO_REC, "--duration", "2", *BLOW_UP, "--out", str(out)]) == 3
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["diverged"] is True and metrics["success"] is False
    assert 0.05 < metrics["sim_time_s"] < 1.0  # when it blew up, not MuJoCo's rewound clock
    assert "DIVERGED" in capsys.readouterr().out
    assert not list(Path.cwd().glob("MUJOCO_LOG.TXT"))


def test_replay_refuses_an_edited_scenario_record(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "run"
    assert _run(out) == 0
    record = json.loads((out / "replay.json").read_text())
    record["scenario"]["description"] = "edited in a key the task does not read"
    (out / "replay.json").write_text(json.dumps(record))
    assert main(["replay", str(out)]) == 1
    assert "replay.json" in capsys.readouterr().err


def test_replay_names_a_model_file_that_changed(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "run"
    assert _run(out) == 0
    real = fingerprints.file_hash
    monkeypatch.setattr(
        fingerprints,
        "file_hash",
        lambda p: "0" * 64 if p.name == "robot.xml" else real(p),  # as if edited
    )
    assert main(["replay", str(out)]) == 1
    assert "robot.xml: changed since the run" in capsys.readouterr().err


def test_the_record_fingerprints_the_tree_of_a_mission() -> None:
    scenario = load_scenario("sag_bottle")
    table = fingerprints.fingerprints({"scenario": {}}, scenario)
    assert "trees/sag.xml" in table["files"] and "models/robot.xml" in table["files"]


@pytest.mark.parametrize("versions", ['"x"', "[1, 2]", '{"numpy": 3}', '{"numpy": {"a": 1}}'])
def test_replay_of_malformed_versions_exits_2(tmp_path: Path, versions: str) -> None:
    out = tmp_path / "run"
    assert _run(out) == 0
    record = json.loads((out / "replay.json").read_text())
    record["versions"] = json.loads(versions)
    (out / "replay.json").write_text(json.dumps(record))
    assert main(["replay", str(out)]) == 2


def test_replay_of_a_record_with_nan_exits_2(tmp_path: Path) -> None:
    out = tmp_path / "run"
    assert _run(out) == 0
    record = json.loads((out / "replay.json").read_text())
    record["scenario"]["sim"]["duration_s"] = float("nan")
    (out / "replay.json").write_text(json.dumps(record))  # Python writes NaN, JSON has none
    assert main(["replay", str(out)]) == 2


@pytest.mark.parametrize("name", ["replay.json", "metrics.json"])
def test_replay_of_a_binary_or_deep_record_exits_2(tmp_path: Path, name: str) -> None:
    out = tmp_path / "run"
    assert _run(out) == 0
    (out / name).write_bytes(b"\xff\xfe\x00binary")
    assert main(["replay", str(out)]) == 2
    (out / name).write_text("[" * 100000 + "]" * 100000)
    assert main(["replay", str(out)]) == 2


def test_replay_leaves_no_temporary_directory(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    out = tmp_path / "run"
    assert _run(out) == 0
    scratch = tmp_path / "tmp"
    scratch.mkdir()
    monkeypatch.setattr(tempfile, "tempdir", str(scratch))
    before = _files(out)
    assert main(["replay", str(out)]) == 0
    assert list(scratch.iterdir()) == [] and _files(out) == before


def test_check_writable_refuses_a_file(tmp_path: Path) -> None:
    from sag_app.outputs import check_writable

    (tmp_path / "f").write_text("")
    with pytest.raises(ConfigError, match="not a directory"):
        check_writable(tmp_path / "f")


def test_the_summary_shows_qp_failures_divergence_and_interruption(
    capsys: pytest.CaptureFixture[str],
) -> None:
    from sag_app.cli import _print_summary

    _print_summary({"scenario": "x", "qp_failures": 12, "fell": False}, Path("o"))
    assert "QP failed 12 times" in capsys.readouterr().out
    _print_summary({"diverged": True, "interrupted": True, "stop_signal": "SIGTERM"}, Path("o"))
    out = capsys.readouterr().out
    assert "DIVERGED" in out and "interrupted by SIGTERM" in out
    _print_summary({"scenario": "x", "qp_failures": 0}, Path("o"))
    assert "QP" not in capsys.readouterr().out
