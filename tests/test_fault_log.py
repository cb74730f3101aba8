"""Each fault's start and end reach the recording's ``faults/log``, through the writer."""

from __future__ import annotations

from types import SimpleNamespace
from typing import Any

from sag_app.robot.model import load_robot
from sag_app.sim.fault_log import FAULT_LOG, FaultLog
from sag_app.sim.fault_params import FaultKind, FaultSpec
from sag_app.sim.faults import FaultInjector
from sag_app.sim.record_writer import RecordWriter


class _Rec:
    def __init__(self) -> None:
        self.t = 0.0
        self.lines: list[tuple[float, str, str]] = []

    def set_time(self, timeline: str, duration: float) -> None:
        self.t = duration

    def log(self, path: str, entry: Any) -> None:
        self.lines.append((round(self.t, 6), path, str(entry.text.as_arrow_array()[0])))


def test_starts_and_ends_are_logged_once_on_the_writer() -> None:
    specs = [
        FaultSpec(FaultKind.MOTOR_OFF, 0.01, 0.02, joint="FL_KFE"),
        FaultSpec(FaultKind.CAMERA_BLACKOUT, 0.0105, 0.0002),  # shorter than a tick
    ]
    rec, jobs = _Rec(), []
    inline = RecordWriter.inline(rec)  # type: ignore[arg-type]
    writer = SimpleNamespace(submit=lambda job, *args: jobs.append((job, args)), sink=inline.sink)
    log = FaultLog(SimpleNamespace(writer=writer), FaultInjector(load_robot(), specs, 0))  # type: ignore[arg-type]
    for k in range(50):
        log.after_step(SimpleNamespace(time=k * 0.001))  # type: ignore[arg-type]
    assert not rec.lines  # nothing written on the sim thread
    for job, args in jobs:
        job(*args)
    assert rec.lines == [
        (0.01, FAULT_LOG, "motor_off FL_KFE starts"),
        (0.011, FAULT_LOG, "camera_blackout starts"),
        (0.011, FAULT_LOG, "camera_blackout ends"),
        (0.03, FAULT_LOG, "motor_off FL_KFE ends"),
    ]
