"""A Search that moves: after a full turn of scanning found nothing, walk to another vantage
point and scan again (an obstacle may hide the object from here).

:class:`MoveToVantage` runs at the end of every scan pass (each pass scans half the circle
around the robot, then turns it 180°). After an odd pass it succeeds at once: the other half
is still to be scanned from here. After an even pass (a full circle seen) it walks, heading
fixed, ``step_m`` [m] to a new vantage point: the first of :data:`DIRECTIONS` (relative to the
heading: sideways first, where an obstacle in front is cleared soonest) whose straight walk
the obstacle map leaves clear for the footprint. It succeeds there, or after ``timeout_s``
(the walk guard may stop it short). The Search's retry bound (``trees/sag.xml``) bounds how
many vantage points are tried.
"""

from __future__ import annotations

import math

import numpy as np
from py_trees.common import Status

from sag_app.mission.leaf import MissionLeaf

__all__ = ["MoveToVantage"]

#: the directions tried for the next vantage point, relative to the heading [deg]
DIRECTIONS = (90.0, -90.0, 45.0, -45.0, 0.0, 135.0, -135.0, 180.0)
REACHED_M = 0.15  # the vantage point is reached within this distance [m]
SPEED = 0.3  # walking speed [m/s]


class MoveToVantage(MissionLeaf):
    """Walk to a new vantage point after every full circle scanned (module doc)."""

    def __init__(self, name: str, step_m: float = 1.5, timeout_s: float = 12.0) -> None:
        super().__init__(name)
        self.step = step_m
        self.timeout = timeout_s
        self.passes = 0  # scan passes ended here so far
        self.moves = 0  # vantage points walked to so far
        self._goal: np.ndarray | None = None
        self._yaw = 0.0

    def initialise(self) -> None:
        """Count the pass; choose the vantage point after a full circle."""
        super().initialise()
        self.passes += 1
        self._goal = None
        if self.passes % 2:
            return
        p_base, yaw = self.ctx.base_pose()
        self._yaw = yaw
        for turn in DIRECTIONS:
            angle = yaw + math.radians(turn)
            goal = p_base[:2] + self.step * np.array([math.cos(angle), math.sin(angle)])
            obstacles = self.ctx.obstacles
            if obstacles is None or obstacles.segment_clear(p_base[:2], goal, yaw):
                self._goal = goal
                self.moves += 1
                return

    def update(self) -> Status:
        """SUCCESS at the vantage point (or with none to go to, or after the time limit); at
        once, touching nothing, after an odd pass."""
        if self._goal is None:
            return Status.SUCCESS
        if self.elapsed > self.timeout:
            self.stand()
            return Status.SUCCESS
        p_base, yaw = self.ctx.base_pose()
        d = self._goal - p_base[:2]
        if float(np.hypot(*d)) < REACHED_M:
            self.stand()
            return Status.SUCCESS
        direction = math.atan2(d[1], d[0]) - yaw
        self.trot(v_forward=SPEED * math.cos(direction), v_lateral=SPEED * math.sin(direction),
                  heading=self._yaw)  # fmt: skip
        return Status.RUNNING
