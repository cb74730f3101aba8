"""The Ray executor gives the process pool's per-run state hashes (a small local Ray)."""

from __future__ import annotations

import importlib.util
import json
from pathlib import Path

import pytest

from sag_app.cli import main

BENCH = ["bench", "settle", "--runs", "4", "--jobs", "2", "--duration", "0.3"]
BENCH += ["--set", "camera.enabled=false", "--vary", "world.init_joint_noise=0.0:0.05"]

HAS_RAY = importlib.util.find_spec("ray") is not None


def _hashes(out: Path) -> dict[int, str]:
    rows = json.loads((out / "bench.json").read_text())["runs"]
    return {row["run"]: row["state_hash"] for row in rows}


@pytest.mark.skipif(not HAS_RAY, reason="Ray is an optional extra: pip install -e '.[ray]'")
def test_ray_and_the_process_pool_give_the_same_hashes(tmp_path: Path) -> None:
    assert main([*BENCH, "--out", str(tmp_path / "pool")]) == 0
    assert main([*BENCH, "--out", str(tmp_path / "ray"), "--executor", "ray"]) == 0
    pool, ray = _hashes(tmp_path / "pool"), _hashes(tmp_path / "ray")
    assert sorted(ray) == [0, 1, 2, 3] and len(set(ray.values())) == 4
    assert ray == pool


def test_missing_ray_is_a_clear_error(
    monkeypatch: pytest.MonkeyPatch, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    monkeypatch.setitem(__import__("sys").modules, "ray", None)  # import ray -> ImportError
    assert main([*BENCH, "--out", str(tmp_path / "b"), "--executor", "ray"]) == 2
    assert "pip install -e '.[ray]'" in capsys.readouterr().err
    assert not (tmp_path / "b").exists()  # refused before anything is written


def test_an_address_needs_ray(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main([*BENCH, "--out", str(tmp_path / "b"), "--address", "10.0.0.1:6379"]) == 2
    assert "--address needs --executor ray" in capsys.readouterr().err
    assert not (tmp_path / "b").exists()
