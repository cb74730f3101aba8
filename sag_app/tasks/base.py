"""The parts a task contributes to a run."""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING

import mujoco
import numpy as np

from sag_app.control.references import References
from sag_app.robot.model import RobotModel
from sag_app.scenario import Scenario
from sag_app.sim.camera import CameraSensor
from sag_app.sim.consumer import ConsumerPort
from sag_app.sim.loop import Controller, Handler
from sag_app.sim.people import People

if TYPE_CHECKING:  # the recording's modules load only when a run records
    from sag_app.sim.recorder import RerunRecorder


@dataclass(frozen=True)
class TaskContext:
    """Everything a task may use to build itself."""

    scenario: Scenario
    model: mujoco.MjModel
    robot: RobotModel
    refs: References
    camera: CameraSensor | None
    rng: np.random.Generator
    people: People | None = None
    recorder: RerunRecorder | None = None
    out_dir: Path | None = None

    def people_holding(self) -> bool:
        """Whether a person holds the bottle right now (their weld is not a grasp)."""
        return self.people is not None and self.people.holder is not None


@dataclass
class TaskParts:
    """What a task adds to the simulation, and how it scores the run."""

    controller: Controller
    handlers: list[Handler] = field(default_factory=list)
    consumers: list[ConsumerPort] = field(default_factory=list)
    score: Callable[[Mapping[str, object]], dict[str, object]] | None = None
    phase: Callable[[], str | None] = lambda: None  # the current phase (videos, progress)

    def metrics(self, common: Mapping[str, object]) -> dict[str, object]:
        """Task metrics given the common ones (``fell``, ...); ``success`` None without a goal."""
        return {"success": None} if self.score is None else self.score(common)
