"""Bit-identical re-simulation: in one process, across processes, and through ``sag replay``."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

from sag_app._proxsuite import loaded_build
from sag_app.app import RunOptions, run_scenario
from sag_app.cli import main
from sag_app.scenario import load_scenario


def test_the_portable_proxsuite_build_is_in_use() -> None:
    assert loaded_build() == "proxsuite.proxsuite_pywrap"


def test_a_walking_run_repeats_bit_identically_in_one_process(tmp_path: Path) -> None:
    overrides = ["sim.duration_s=2.0", "camera.enabled=false"]
    hashes = set()
    for i in range(3):
        m = run_scenario(
            load_scenario("walk", overrides), RunOptions(tmp_path / str(i), record=False)
        )
        assert m["qp_failures"] == 0 and m["fell"] is False
        hashes.add(m["state_hash"])
    assert len(hashes) == 1


def test_another_process_with_another_hash_seed_gives_the_same_hash(tmp_path: Path) -> None:
    args = ["run", "trot_in_place", "--duration", "1.5", "--set", "camera.enabled=false"]
    assert main([*args, "--out", str(tmp_path / "here"), "--no-record"]) == 0
    here = json.loads((tmp_path / "here" / "metrics.json").read_text())["state_hash"]
    code = "import sys; from sag_app.cli import main; sys.exit(main(sys.argv[1:]))"
    env = {"PYTHONHASHSEED": "12345", "PATH": "/usr/bin:/bin"}
    out = tmp_path / "there" / "with a longer name"
    subprocess.run(
        [sys.executable, "-c", code, *args, "--out", str(out), "--no-record"],
        check=True,
        cwd=tmp_path,
        env=env,
        capture_output=True,
    )
    assert json.loads((out / "metrics.json").read_text())["state_hash"] == here


def test_a_mission_run_replays_with_the_identical_hash(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """Tree, camera, detector and ground-force QP all in the loop; ``sag replay`` re-emits."""
    run = tmp_path / "run"
    assert main(["run", "sag_bottle", "--duration", "4", "--out", str(run), "--no-record"]) == 0
    metrics = json.loads((run / "metrics.json").read_text())
    assert [p["name"] for p in metrics["phases"]][:1] == ["Search"]
    capsys.readouterr()
    again = tmp_path / "again"
    assert main(["replay", str(run), "--out", str(again), "--record"]) == 0
    assert "replay identical" in capsys.readouterr().out
    assert (again / "run.rrd").stat().st_size > 0
