"""Collects what a mission's top-view figure shows and writes ``mission.png`` when it ends."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from sag_app.mission.geometry import circle_world
from sag_app.robot.frames import yaw_of_quat_xyzw
from sag_app.sim.loop import Handler, Simulation
from sag_app.tasks.plots import MissionFigure, write_mission_figure
from sag_app.tasks.tree_driver import TreeDriver

SAMPLE_PERIOD_S = 0.1  # base path sampling [s]
GRASP_PHASE = "Grasp"


class MissionFigures(Handler):
    """Base path, search circle, object estimate and grasp point → ``path`` at close.

    Args:
        path: the PNG to write.
        driver: the mission's tree driver (phases, mission context).
    """

    def __init__(self, path: Path, driver: TreeDriver) -> None:
        self.path, self.driver = path, driver
        self._xy: list[np.ndarray] = []
        self._circle: np.ndarray | None = None
        self._grasp: np.ndarray | None = None
        self._next_t = 0.0
        self._routes: list[np.ndarray] = []
        self._walk = 0  # the last walk whose first planned route was kept

    def after_step(self, sim: Simulation) -> None:
        """Sample the base; keep the circle at the first Search tick, the EE during Grasp."""
        if sim.time < self._next_t:
            return
        self._next_t = sim.time + SAMPLE_PERIOD_S
        state = sim.truth
        self._xy.append(state.base_pos[:2].copy())
        phase = self.driver.phases.current
        if self._circle is None and phase is not None:
            yaw = yaw_of_quat_xyzw(state.base_quat_xyzw)
            self._circle = circle_world(self.driver.ctx.circle, state.base_pos, yaw)[:, :2]
        if phase == GRASP_PHASE:
            self._grasp = sim.data.site_xpos[sim.robot.index.site_ee][:2].copy()
        route = self.driver.ctx.route
        if route is not None and route.waypoints and route.walks > self._walk:
            self._walk = route.walks  # a walk's first plan, from the base's estimate
            self._routes.append(np.array([sim.state.base_pos[:2], *route.waypoints]))

    def close(self, sim: Simulation) -> None:
        """Write the figure."""
        p_obj = self.driver.ctx.tracker.p_w
        obstacles = self.driver.ctx.obstacles
        figure = MissionFigure(
            base_xy=np.array(self._xy).reshape(-1, 2),
            circle_xy=self._circle,
            object_xy=None if p_obj is None else np.asarray(p_obj[:2]),
            grasp_xy=self._grasp,
            phases=self.driver.phases.as_list(),
            t_end=sim.time,
            obstacles_xy=None if obstacles is None else obstacles.occupied_points(),
            routes_xy=tuple(self._routes),
        )
        write_mission_figure(self.path, figure)
