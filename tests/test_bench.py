"""``sag bench``: planned Monte-Carlo runs, validated up front, summarised in bench.json."""

from __future__ import annotations

import json
import os
from pathlib import Path

import numpy as np
import pytest

from sag_app.cli import main
from sag_app.config import override_key
from sag_app.errors import ConfigError
from sag_app.evaluation.bench import parse_variation, plan_runs
from sag_app.evaluation.executors import ExecutorKind, run_one, runs_fill_the_cores, usable_cpus
from sag_app.evaluation.stats import summarise, wilson


def test_variations_sample_within_bounds_and_plans_repeat() -> None:
    yaw = parse_variation("world.robot_yaw=-0.5:0.5")
    pos = parse_variation("world.stool.pos=[1.0, -1.0]:[2.0, 1.0]")
    plan = plan_runs(50, 7, [yaw, pos], ["camera.enabled=false"])
    assert plan == plan_runs(50, 7, [yaw, pos], ["camera.enabled=false"])
    assert plan[3].overrides[:2] == ("camera.enabled=false", "seed=10") and plan[3].seed == 10
    yaws = np.array([float(p.overrides[2].split("=")[1]) for p in plan])
    xs = np.array([json.loads(p.overrides[3].split("=")[1])[0] for p in plan])
    assert np.all((yaws >= -0.5) & (yaws <= 0.5)) and yaws.std() > 0.2
    assert np.all((xs >= 1.0) & (xs <= 2.0))
    # the numeric columns are the values the overrides set
    assert [p.values["world.robot_yaw"] for p in plan] == yaws.tolist()
    assert [p.values["world.stool.pos"][0] for p in plan] == xs.tolist()


@pytest.mark.parametrize(
    "spec", ["world.robot_yaw", "world.robot_yaw=1:0", "x=[1,2]:3", "x=a:b", "x=[]:[]"]
)
def test_bad_variations_are_config_errors(spec: str) -> None:
    with pytest.raises(ConfigError, match="--vary"):
        parse_variation(spec)


def _wilson_formula(k: int, n: int, z: float = 1.959963984540054) -> tuple[float, float]:
    """The Wilson score interval written out (to check scipy's)."""
    p = k / n
    centre = (p + z * z / (2 * n)) / (1 + z * z / n)
    half = z / (1 + z * z / n) * np.sqrt(p * (1 - p) / n + z * z / (4 * n * n))
    return centre - half, centre + half


@pytest.mark.parametrize(("k", "n"), [(6, 8), (60, 80), (0, 5), (5, 5)])
def test_wilson_interval_matches_the_formula_and_narrows_with_n(k: int, n: int) -> None:
    rate = wilson(k, n)
    assert (rate.lo, rate.hi) == pytest.approx(_wilson_formula(k, n), abs=1e-12)
    assert rate.lo <= k / n <= rate.hi
    assert wilson(6, 8).hi - wilson(6, 8).lo > 2.5 * (wilson(60, 80).hi - wilson(60, 80).lo)


def test_summary_counts_and_statistics() -> None:
    runs = [{"success": True, "time_to_grasp_s": 30.0}, {"success": False, "fell": True},
            {"success": True, "time_to_grasp_s": 34.0}]  # fmt: skip
    stats = summarise(runs)
    assert stats["n"] == 3 and stats["success"] == 2 and stats["fell"] == 1
    assert stats["success_rate"] == pytest.approx(2 / 3)
    assert stats["success_ci95"] == pytest.approx(list(_wilson_formula(2, 3)))
    assert stats["time_to_grasp_s"] == {"mean": 32.0, "std": 2.0, "median": 32.0, "min": 30.0,
                                        "max": 34.0, "n": 2}  # fmt: skip
    assert stats["failure"] is None  # no run reports the mission's failure metric
    unscored = summarise([{"success": None}])
    assert unscored["success_rate"] is None and unscored["success_ci95"] is None


def test_failure_categories_and_error_rows() -> None:
    runs = [
        {"success": True, "failure": None},
        {"success": False, "failure": "lost_in_approach"},
        {"success": False, "failure": "lost_in_approach"},
        {"success": False, "failure": "timeout"},
        {"error": "SimulationError: QP diverged", "error_kind": "simulation"},
        {"error": "BrokenProcessPool: killed", "error_kind": "crash"},
    ]
    stats = summarise(runs)
    assert stats["failure"] == {"error": 1, "lost_in_approach": 2, "timeout": 1}
    # a simulation error is a failed run; a crashed worker says nothing about the controller
    assert (stats["success"], stats["scored"]) == (1, 5)
    assert (stats["errors"], stats["crashes"]) == (2, 1)


def test_bench_command_runs_replayable_runs(tmp_path: Path) -> None:
    out = tmp_path / "bench"
    args = ["bench", "settle", "--runs", "2", "--jobs", "2", "--duration", "0.2", "--out", str(out)]
    args += ["--set", "camera.enabled=false", "--vary", "world.init_joint_noise=0.0:0.05"]
    assert main(args) == 0
    bench = json.loads((out / "bench.json").read_text())
    assert bench["stats"]["n"] == 2 and [r["run"] for r in bench["runs"]] == [0, 1]
    hashes = {r["state_hash"] for r in bench["runs"]}
    assert len(hashes) == 2  # different seeds and noise: different trajectories
    streamed = [json.loads(line) for line in (out / "runs.jsonl").read_text().splitlines()]
    assert sorted(streamed, key=lambda r: r["run"]) == bench["runs"]
    noise = [r["values"]["world.init_joint_noise"] for r in bench["runs"]]
    assert all(isinstance(v, float) and 0.0 <= v <= 0.05 for v in noise)
    assert main(["replay", str(out / "run_001")]) == 0
    speed = bench["throughput"]  # the two runs' 0.4 s of simulation over the bench's wall
    assert speed["runs"] == 2 and speed["sim_s"] == pytest.approx(0.4, abs=0.01)
    assert speed["cores"] == min(2, os.cpu_count() or 1)
    per_core = speed["sim_s"] / (speed["wall_s"] * speed["cores"])
    assert speed["sim_s_per_wall_s_per_core"] == pytest.approx(per_core, rel=1e-3)
    assert main(["report", str(out), "--no-plots"]) == 0
    assert "| throughput |" in (out / "report.md").read_text()


def test_runs_that_fill_the_cores_render_inline_unless_their_overrides_say(
    tmp_path: Path,
) -> None:
    cpus = usable_cpus()
    assert runs_fill_the_cores(ExecutorKind.POOL, cpus)
    assert not runs_fill_the_cores(ExecutorKind.POOL, cpus - 1) or cpus == 1
    assert runs_fill_the_cores(ExecutorKind.RAY, 1)  # Ray gives each run one CPU
    small = ["sim.duration_s=0.2", "camera.width=64", "camera.height=48"]
    inline = run_one("settle", small, str(tmp_path / "a"), inline_vision=True)
    told = run_one("settle", [*small, "camera.worker=process"], str(tmp_path / "b"), True)
    recorded = [json.loads((tmp_path / d / "replay.json").read_text())["overrides"] for d in "ab"]
    assert recorded == [[*small, "camera.worker=inline"], [*small, "camera.worker=process"]]
    assert inline["state_hash"] == told["state_hash"]  # the worker changes no result


def test_bench_validates_every_run_before_starting(tmp_path: Path) -> None:
    out = tmp_path / "bench"
    bad = ["bench", "settle", "--runs", "3", "--vary", "world.init_joint_noise=0.3:0.5"]
    assert main([*bad, "--out", str(out)]) == 2  # noise above 0.2 is out of range
    assert not out.exists()


def test_an_override_names_its_key_as_the_loader_reads_it() -> None:
    # run_one's "unless the overrides choose camera.worker" reads keys this way
    assert override_key(" camera.worker = process") == "camera.worker"
    assert override_key("seed=3") == "seed" and override_key("no_equals") == "no_equals"


def test_a_plan_that_sets_record_enabled_records_and_verifies_each_run(tmp_path: Path) -> None:
    """Benches write no recording unless the plan sets ``record.enabled = true``; then each
    run's ``run.rrd`` is checked with ``rerun rrd verify`` and the row says so."""
    plain = run_one("stand", ["sim.duration_s=0.2"], str(tmp_path / "plain"))
    assert "recording_verified" not in plain and not (tmp_path / "plain" / "run.rrd").exists()
    recorded = run_one(
        "stand", ["sim.duration_s=0.2", "record.enabled=true"], str(tmp_path / "rec")
    )
    assert (tmp_path / "rec" / "run.rrd").is_file()
    assert recorded["recording_verified"] is True
