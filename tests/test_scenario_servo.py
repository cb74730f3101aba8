"""Paper IV-A: IBVS keeps the bottle in view while trotting and being pushed on the forearm."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from suite_runs import vision_overrides

from sag_app.app import RunOptions, run_scenario
from sag_app.scenario import load_scenario
from sag_app.tasks.servo import push_metrics

pytestmark = pytest.mark.slow  # full closed-loop scenarios: deselect with -m 'not slow'


def test_push_metrics_recovery_and_displacement() -> None:
    t = np.arange(0.0, 10.0, 0.1)
    err = np.where((t > 2.0) & (t < 4.0), 0.1, 0.0)  # disturbed from the push until 4 s
    p = np.zeros((len(t), 3))
    p[(t >= 2.0) & (t < 3.0), 1] = 0.12
    rec, disp = push_metrics([(2.0, 3.0)], t, err, t, p, 10.0)
    assert rec[0] == pytest.approx(1.0, abs=0.11) and disp[0] == pytest.approx(0.12)


@pytest.mark.parametrize("compensate", [False, True])
def test_servo_disturbance_keeps_the_bottle_in_view(tmp_path: Path, compensate: bool) -> None:
    flag = "true" if compensate else "false"
    overrides = [f"arm.ibvs.compensate_camera_motion={flag}", *vision_overrides()]
    scenario = load_scenario("servo_disturbance", overrides)
    m = run_scenario(scenario, RunOptions(tmp_path, record=False))
    assert m["fell"] is False
    assert m["in_fov_fraction"] >= 0.95  # type: ignore[operator]
    disp = np.array(m["wrist_displacement_m"])
    assert np.all((disp > 0.05) & (disp < 0.35))  # the soft Shelbow yields to 10 N
    assert (tmp_path / "features.png").stat().st_size > 1000
    if compensate:  # the camera-motion feed-forward: back on target within 2 s of every push
        assert m["success"] is True
        assert all(r is not None and r <= 2.0 for r in m["recovery_s"])  # type: ignore[attr-defined]


def test_walking_servo_keeps_the_bottle_in_view_while_walking_to_it(tmp_path: Path) -> None:
    """IV-A while walking: the camera looks ahead, finds the bottle, and the base walks to
    0.9 m of it behind the camera's heading while the forearm is pushed four times."""
    scenario = load_scenario("walking_servo", vision_overrides())
    m = run_scenario(scenario, RunOptions(tmp_path, record=False))
    assert m["success"] is True and m["fell"] is False and m["qp_failures"] == 0
    assert m["time_to_acquire_s"] < 1.0  # type: ignore[operator]
    assert m["in_fov_fraction"] >= 0.95  # type: ignore[operator]
    assert m["walked_m"] > 2.0  # type: ignore[operator]
    assert abs(m["final_distance_m"] - 0.9) < 0.05  # type: ignore[operator]
    assert all(r is not None and r <= 2.0 for r in m["recovery_s"])  # type: ignore[attr-defined]
    disp = np.array(m["wrist_displacement_m"])
    assert np.all((disp > 0.05) & (disp < 0.35))
