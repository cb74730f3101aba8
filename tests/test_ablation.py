"""``sag ablation``: the plan (cells, sizes, paired draws), the run loop on a tiny plan, and the
generated document from synthetic rows."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from sag_app.cli import main
from sag_app.errors import ConfigError
from sag_app.evaluation.ablation import (
    CONFIGURATIONS,
    DIAGNOSIS,
    EXPERIMENTS,
    Cell,
    Configuration,
    Experiment,
    plan_cells,
    run_ablation,
)
from sag_app.evaluation.ablation_doc import ablation_markdown
from sag_app.profiles import Profile
from sag_app.scenario import load_scenario


def test_the_plan_covers_four_experiments_under_six_configurations(tmp_path: Path) -> None:
    cells = plan_cells(tmp_path)
    names = {(c.experiment.name, c.config.key) for c in cells}
    keys = {*"abcd", "a_ideal", "c_ideal"}  # a and c also on the truth-fed robot
    for exp in ("servo_disturbance", "walking_servo", "sag_bottle", "thrown_bottle"):
        assert {(exp, k) for k in keys} <= names
    # the one-key changes of (a) run in servo_disturbance only
    assert {k for e, k in names if e != "servo_disturbance"} == keys
    assert len(cells) == 4 * 6 + len(DIAGNOSIS)
    sizes = {c.experiment.name: len(c.plan) for c in cells}
    assert sizes["sag_bottle"] >= 20 and sizes["thrown_bottle"] >= 10
    quick = {c.experiment.name: len(c.plan) for c in plan_cells(tmp_path, quick=True)}
    assert all(quick[name] < sizes[name] or sizes[name] == 1 for name in sizes)


def test_configurations_run_the_paper_variants_with_the_papers_switches(tmp_path: Path) -> None:
    for cell in plan_cells(tmp_path, quick=True, diagnosis=False):
        scenario = load_scenario(cell.scenario, cell.plan[0].overrides)
        ibvs, key = scenario.arm.ibvs, cell.config.key
        paper = key in ("a", "b", "a_ideal")
        assert cell.scenario.endswith("_paper") == paper
        assert (scenario.profile is Profile.PAPER) == paper
        assert scenario.sensing.ideal == key.endswith("_ideal")
        if key == "a":
            assert ibvs.law.value == "paper" and not ibvs.compensate_camera_motion
        if key == "b":
            assert ibvs.law.value == "paper" and ibvs.compensate_camera_motion
        if key == "d":
            assert scenario.arm.mode.value == "coupled"
        if cell.experiment.mission and key in "ab":
            assert scenario.mission.search_law.value == "eq7"
            assert scenario.mission.pitch_gain == 1.0
            assert not scenario.mission.approach_look
            assert not scenario.mission.look_at_the_way
        if cell.experiment.mission and key in "cd":
            assert scenario.mission.search_law.value == "look_at"
            assert scenario.mission.approach_look
            assert scenario.mission.look_at_the_way


def test_every_configuration_draws_the_same_runs(tmp_path: Path) -> None:
    cells = plan_cells(tmp_path, experiments=["sag_bottle"])
    values = [[run.values for run in c.plan] for c in cells]
    assert all(v == values[0] for v in values)
    seeds = [[run.seed for run in c.plan] for c in cells]
    assert all(s == seeds[0] for s in seeds)
    # the placements stay near the paper's (-2.0, 1.2)
    for run in cells[0].plan:
        x, y = run.values["world.stool.pos"]  # type: ignore[misc]
        assert abs(x + 2.0) < 0.25 and abs(y - 1.2) < 0.3


def test_unknown_names_are_refused(tmp_path: Path) -> None:
    with pytest.raises(ConfigError, match=r"unknown experiment\(s\) \['sag_botle'\]"):
        plan_cells(tmp_path, experiments=["sag_botle"])
    with pytest.raises(ConfigError, match=r"unknown configuration\(s\) \['e'\].*'a'"):
        plan_cells(tmp_path, configs=["e"])
    assert main(["ablation", "--out", str(tmp_path), "--config", "e", "--doc-only"]) == 2


def _tiny_cells(out: Path) -> list[Cell]:
    """Two cells of the settle scenario, 0.05 s each: the run loop without the cost."""
    exp = Experiment("settle", "test", "settle", 2, 1, ())
    configs = [
        Configuration("x", "camera off", False, ("camera.enabled=false", "sim.duration_s=0.05")),
        Configuration("y", "soft", False, ("camera.enabled=false", "sim.duration_s=0.05",
                                            "settle.kp=100.0")),
    ]  # fmt: skip
    return [Cell(exp, cfg, tuple(exp.plan(False, cfg.overrides)), out / cfg.key) for cfg in configs]


def test_run_ablation_streams_rows_per_cell_and_resumes(tmp_path: Path) -> None:
    cells = _tiny_cells(tmp_path)
    seen: list[tuple[str, int]] = []
    run_ablation(cells, 1, report=lambda cell, row: seen.append((cell.config.key, row["run"])))
    assert seen == [("x", 0), ("y", 0), ("x", 1), ("y", 1)]  # round by round
    for cell in cells:
        rows = cell.rows()
        assert [r["run"] for r in rows] == [0, 1] and all("state_hash" in r for r in rows)
        assert json.loads((cell.out_dir / "bench.json").read_text())["stats"]["n"] == 2
    seen.clear()
    run_ablation(cells, 1, report=lambda cell, row: seen.append((cell.config.key, row["run"])))
    assert seen == []  # all done: nothing runs again


def _write_rows(cell: Cell, rows: list[dict[str, object]]) -> None:
    cell.out_dir.mkdir(parents=True, exist_ok=True)
    lines = [json.dumps({"run": i, **row}) + "\n" for i, row in enumerate(rows)]
    (cell.out_dir / "runs.jsonl").write_text("".join(lines))


def _servo_row(
    recovery: list[float | None], stiffness: float, success: bool, state_hash: str = "h0"
) -> dict[str, object]:
    return {"success": success, "in_fov_fraction": 1.0, "feature_err_rms": 0.1,
            "recovery_s": recovery, "push_stiffness_n_per_m": [stiffness] * 4,
            "peak_contact_force_n": 0.0, "state_hash": state_hash}  # fmt: skip


def test_the_document_holds_what_the_rows_say(tmp_path: Path) -> None:
    cells = plan_cells(tmp_path, quick=True)
    by = {(c.experiment.name, c.config.key): c for c in cells}
    # (c) and (d) with the same trajectory (state hash), (a) another
    _write_rows(by["servo_disturbance", "a"], [_servo_row([3.4, 3.4, None, 4.4], 75.0, False)])
    _write_rows(by["servo_disturbance", "c"], [_servo_row([0.0, 0.0, 0.0, 0.0], 80.0, True, "h")])
    _write_rows(by["servo_disturbance", "d"], [_servo_row([0.0, 0.0, 0.0, 0.0], 80.0, True, "h")])
    _write_rows(by["servo_disturbance", "a_damped"],
                [_servo_row([2.5, 2.5, 2.25, 1.75], 82, True, "h2")])  # fmt: skip
    _write_rows(by["sag_bottle", "c"], [
        {"success": True, "failure": None, "time_to_grasp_s": 30.0, "in_fov_fraction": 0.5,
         "feature_err_rms": 0.05, "peak_contact_force_n": 12.5},
        {"success": False, "failure": "grasp_missed", "time_to_grasp_s": None,
         "in_fov_fraction": 0.3, "feature_err_rms": 0.07, "peak_contact_force_n": 30.0},
    ])  # fmt: skip
    doc = ablation_markdown(cells, str(tmp_path))
    lines = doc.splitlines()

    def row(section: str, key: str) -> str:
        start = lines.index(section)
        return next(ln for ln in lines[start:] if ln.startswith(f"| ({key}) "))

    a = row("## IV-A: `servo_disturbance`", "a")
    assert "| 1/1 |" in a and "0/1 (0 %–79 %)" in a  # Wilson 95 % of 0 of 1: 0-79 %
    assert "3.40 / 3.40 / never / 4.40" in a and "75 / 75 / 75 / 75" in a
    assert "1/1 (21 %–100 %)" in row("## IV-A: `servo_disturbance`", "c")
    assert "| 0/1 |" in row("## IV-A: `servo_disturbance`", "b")  # nothing run yet
    bottle = row("## IV-B: `sag_bottle`", "c")
    assert "1/2 (9 %–91 %)" in bottle and "grasp_missed ×1" in bottle
    assert "| 0.400 (0.300–0.500) | – |" in bottle  # in view; in flight: no throw here
    assert "| 30.0 |" in bottle  # the time to grasp of the successes only
    assert "| 21.2 (12.5–30.0) |" in bottle  # the peak contact force, mean and range
    assert f"**Partial run: 6 of the {sum(len(c.plan) for c in cells)} planned runs.**" in doc
    assert "(c) and (d) ran bit-identical trajectories" in doc and "(a) and (c) ran" not in doc
    # the diagnosis names the change that re-centres most pushes, fastest
    assert "- (a): 3 of 4 pushes, mean 3.73 s" in doc
    assert "**(a_damped)**" in doc and "4 of 4 pushes, mean 2.25 s, 1 within 2 s" in doc
    for cfg in CONFIGURATIONS:
        assert f"**({cfg.key})**" in doc
    for exp in EXPERIMENTS:
        assert f"`{exp.name}`" in doc


def test_doc_only_writes_the_document_and_runs_nothing(tmp_path: Path) -> None:
    doc = tmp_path / "ablation.md"
    assert main(["ablation", "--quick", "--out", str(tmp_path), "--doc", str(doc),
                 "--doc-only"]) == 0  # fmt: skip
    assert "# Ablation" in doc.read_text()
    assert not list(tmp_path.glob("*/*/runs.jsonl"))


def test_the_document_lists_only_the_configurations_its_cells_ran(tmp_path: Path) -> None:
    doc = tmp_path / "ablation.md"
    assert main(["ablation", "--quick", "--config", "a", "--config", "c", "--no-diagnosis",
                 "--out", str(tmp_path), "--doc", str(doc), "--doc-only"]) == 0  # fmt: skip
    text = doc.read_text()
    assert "- **(a)**" in text and "- **(c)**" in text
    assert "- **(b)**" not in text and "- **(a_ideal)**" not in text
