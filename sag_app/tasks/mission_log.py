"""What a mission run shows in rerun beside the camera and the world: the servo signals and the
detection overlay (:class:`ServoSignals`), the search circle with its limit points A and B, the
object estimate, the phases and every tree node's status over time."""

from __future__ import annotations

import re

import numpy as np
import rerun as rr
from py_trees.behaviour import Behaviour
from py_trees.common import Status

from sag_app.mission.geometry import SearchCircle, circle_world
from sag_app.robot.frames import yaw_of_quat_xyzw
from sag_app.sim.blueprint import PHASE, TREE_STATUS, TREE_TEXT
from sag_app.sim.loop import Simulation
from sag_app.sim.record_writer import TIMELINE, Sink
from sag_app.sim.recorder import RerunRecorder
from sag_app.tasks.servo_signals import ServoFeed, ServoSignals
from sag_app.tasks.tree_driver import TreeDriver

TREE_LOG_PERIOD_S = 0.5  # the tree's unicode snapshot, at most this often [s]
STATUS_PERIOD_S = 0.02  # node statuses are compared this often (the tree's rate) [s]
GEOMETRY_PERIOD_S = 0.1  # search circle and object estimate [s]
MAP_PERIOD_S = 1.0  # the obstacle map and the Approach's route [s]
MAP_Z = 0.01  # the map's cells are drawn this high above the floor [m]
#: what the search geometry is drawn from: circle, base position [m], yaw [rad], object [m]
Geometry = tuple[SearchCircle, np.ndarray, float, np.ndarray | None]
#: the obstacle map's occupied cells [m] (M, 2) and the route from the base [m] (K, 2) or None
MapView = tuple[np.ndarray, np.ndarray | None]


def node_entities(root: Behaviour) -> list[tuple[str, Behaviour]]:
    """One entity path per node (depth-first, numbered: names need not be unique)."""
    out = []
    for i, node in enumerate(root.iterate()):
        name = re.sub(r"[^A-Za-z0-9_]+", "_", node.name).strip("_") or "node"
        out.append((f"{TREE_STATUS}/{i:02d}_{name}", node))
    return out


class MissionLog(ServoSignals):
    """Logs mission data to the run's recording (nothing when recording is off).

    The tree's statuses, phase and snapshot are read on the sim thread; the recorder's writer
    logs them (:class:`MissionSink`).
    """

    def __init__(self, recorder: RerunRecorder, feed: ServoFeed, driver: TreeDriver) -> None:
        super().__init__(recorder, feed)
        self.driver = driver
        self._last_phase: str | None = None
        self._next_tree_t = 0.0
        self._next_status_t = 0.0
        self._next_geometry_t = 0.0
        self._next_map_t = 0.0 if driver.ctx.obstacles is not None else np.inf
        self._next_due = 0.0  # the earliest of the four above
        self._nodes = node_entities(driver.ticker.root)
        self._status: dict[str, Status] = {}
        self._mission_out = self.writer.sink(MissionSink())

    def after_step(self, sim: Simulation) -> None:
        """Hand over what changed."""
        super().after_step(sim)
        t, phase = sim.time, self.driver.phases.current
        new_phase = phase if phase != self._last_phase and phase is not None else None
        if new_phase is None and t < self._next_due:  # most ticks: nothing to log
            return
        if new_phase is not None:
            self._last_phase = new_phase
        statuses: list[tuple[str, str]] = []
        if t >= self._next_status_t:
            self._next_status_t = t + STATUS_PERIOD_S
            statuses = self._changed_statuses()
        geometry = None
        if t >= self._next_geometry_t:
            self._next_geometry_t = t + GEOMETRY_PERIOD_S
            geometry = self._take_geometry(sim)
        tree = None
        if t >= self._next_tree_t:
            self._next_tree_t = t + TREE_LOG_PERIOD_S
            tree = self.driver.ticker.snapshot()
        view = None
        if t >= self._next_map_t:
            self._next_map_t = t + MAP_PERIOD_S
            view = self._take_map(sim)
        self._next_due = min(
            self._next_status_t, self._next_geometry_t, self._next_tree_t, self._next_map_t
        )
        self.writer.submit(self._mission_out.write, t, new_phase, statuses, geometry, tree, view)

    def _take_map(self, sim: Simulation) -> MapView | None:
        """Copies of the map's occupied cells and of the route ahead of the (estimated) base."""
        ctx = self.driver.ctx
        if ctx.obstacles is None:
            return None
        route = ctx.route
        path = None
        if route is not None and route.waypoints:
            path = np.array([sim.state.base_pos[:2], *route.waypoints])
        return ctx.obstacles.occupied_points(), path

    def _changed_statuses(self) -> list[tuple[str, str]]:
        changed = []
        for path, node in self._nodes:
            status = node.status
            if self._status.get(path) is not status:
                self._status[path] = status
                changed.append((path, status.name))
        return changed

    def _take_geometry(self, sim: Simulation) -> Geometry:
        """Copies of what the search circle and the object estimate are drawn from."""
        state = sim.truth
        yaw = yaw_of_quat_xyzw(state.base_quat_xyzw)
        p_obj = self.driver.ctx.tracker.p_w
        p_obj = None if p_obj is None else np.array(p_obj)
        return self.driver.ctx.circle, np.array(state.base_pos), yaw, p_obj


class MissionSink(Sink):
    """The mission log's writer side: phases, node statuses, the tree, the search geometry,
    the obstacle map and the route."""

    def write(
        self,
        t: float,
        phase: str | None,
        statuses: list[tuple[str, str]],
        geometry: Geometry | None,
        tree: str | None,
        view: MapView | None = None,
    ) -> None:
        """What changed at ``t`` [s] (None: unchanged or not due)."""
        self.rec.set_time(TIMELINE, duration=t)
        if phase is not None:
            self.rec.log(PHASE, rr.StateChange(state=phase))
            self.rec.log("mission/phase_log", rr.TextLog(phase))
        for path, status in statuses:
            self.rec.log(path, rr.StateChange(state=status))
        if geometry is not None:
            self._log_geometry(*geometry)
        if tree is not None:
            self.rec.log(TREE_TEXT, rr.TextDocument(tree))
        if view is not None:
            self._log_map(*view)

    def _log_map(self, cells: np.ndarray, route: np.ndarray | None) -> None:
        """The robot's obstacle map (its estimate's world) and the route it walks."""
        at = np.column_stack([cells, np.full(len(cells), MAP_Z)])
        self.rec.log("world/map/obstacles", rr.Points3D(at, radii=0.025, colors=[255, 140, 0]))
        if route is None:
            self.rec.log("world/map/route", rr.Clear(recursive=False))
            return
        line = np.column_stack([route, np.full(len(route), MAP_Z)])
        self.rec.log("world/map/route", rr.LineStrips3D([line], radii=0.015, colors=[0, 200, 255]))

    def _log_geometry(
        self, circle: SearchCircle, p_base: np.ndarray, yaw: float, p_obj: np.ndarray | None
    ) -> None:
        arc = circle_world(circle, p_base, yaw)
        self.rec.log(
            "world/search/circle", rr.LineStrips3D([arc], radii=0.005, colors=[255, 220, 0])
        )
        self.rec.log(
            "world/search/limits",
            rr.Points3D([arc[-1], arc[0]], radii=0.02, labels=["A", "B"], colors=[255, 220, 0]),
        )
        if p_obj is not None:
            self.rec.log(
                "world/object_estimate",
                rr.Points3D([p_obj], radii=0.03, colors=[255, 0, 0], labels=["object"]),
            )
