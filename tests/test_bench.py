"""``sag bench``: planned Monte-Carlo runs, validated up front, summarised in bench.json."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from sag_app.bench import parse_variation, plan_runs, summarise
from sag_app.cli import main
from sag_app.errors import ConfigError


def test_variations_sample_within_bounds_and_plans_repeat() -> None:
    yaw = parse_variation("world.robot_yaw=-0.5:0.5")
    pos = parse_variation("world.stool.pos=[1.0, -1.0]:[2.0, 1.0]")
    plan = plan_runs(50, 7, [yaw, pos], ["camera.enabled=false"])
    assert plan == plan_runs(50, 7, [yaw, pos], ["camera.enabled=false"])
    assert plan[3][:2] == ["camera.enabled=false", "seed=10"]
    yaws = np.array([float(p[2].split("=")[1]) for p in plan])
    xs = np.array([json.loads(p[3].split("=")[1])[0] for p in plan])
    assert np.all((yaws >= -0.5) & (yaws <= 0.5)) and yaws.std() > 0.2
    assert np.all((xs >= 1.0) & (xs <= 2.0))


@pytest.mark.parametrize(
    "spec", ["world.robot_yaw", "world.robot_yaw=1:0", "x=[1,2]:3", "x=a:b", "x=[]:[]"]
)
def test_bad_variations_are_config_errors(spec: str) -> None:
    with pytest.raises(ConfigError, match="--vary"):
        parse_variation(spec)


def test_summary_counts_and_statistics() -> None:
    runs = [{"success": True, "time_to_grasp_s": 30.0}, {"success": False, "fell": True},
            {"success": True, "time_to_grasp_s": 34.0}]  # fmt: skip
    stats = summarise(runs)
    assert stats["n"] == 3 and stats["success"] == 2 and stats["fell"] == 1
    assert stats["success_rate"] == pytest.approx(2 / 3)
    assert stats["time_to_grasp_s"] == {"mean": 32.0, "std": 2.0, "min": 30.0, "max": 34.0, "n": 2}
    assert summarise([{"success": None}])["success_rate"] is None


def test_bench_command_runs_replayable_runs(tmp_path: Path) -> None:
    out = tmp_path / "bench"
    args = ["bench", "settle", "--runs", "2", "--jobs", "2", "--duration", "0.2", "--out", str(out)]
    args += ["--set", "camera.enabled=false", "--vary", "world.init_joint_noise=0.0:0.05"]
    assert main(args) == 0
    bench = json.loads((out / "bench.json").read_text())
    assert bench["stats"]["n"] == 2 and len(bench["runs"]) == 2
    hashes = {r["state_hash"] for r in bench["runs"]}
    assert len(hashes) == 2  # different seeds and noise: different trajectories
    assert main(["replay", str(out / "run_001")]) == 0


def test_bench_validates_every_run_before_starting(tmp_path: Path) -> None:
    out = tmp_path / "bench"
    bad = ["bench", "settle", "--runs", "3", "--vary", "world.init_joint_noise=0.3:0.5"]
    assert main([*bad, "--out", str(out)]) == 2  # noise above 0.2 is out of range
    assert not out.exists()
