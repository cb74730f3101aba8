"""The one simulation loop: read state → serve consumers → controller → ctrl → step → handlers.

The loop order is written once, here. Everything else (rendering, recording, disturbances,
metrics) is a :class:`Handler` around it; the behaviour tree is a :class:`Consumer` served at a
fixed sim-time period. Controllers never touch ``MjData``: they get a frozen
:class:`~sag_app.robot.state.RobotState` and return the robot's actuator commands.
"""

from __future__ import annotations

import gc
from collections.abc import Callable, Sequence
from typing import Protocol

import mujoco
import numpy as np
from numpy.typing import NDArray

from sag_app.control.references import References
from sag_app.robot.model import RobotModel
from sag_app.robot.state import RobotState
from sag_app.sim.consumer import ConsumerPort
from sag_app.sim.snapshot import StateReader

FloatArray = NDArray[np.float64]


class Controller(Protocol):
    """Anything that maps (state, references) to the robot's actuator commands."""

    def compute(self, state: RobotState, refs: References) -> FloatArray:
        """Actuator commands in the robot actuator order of :class:`RobotIndex`, (nu,)."""
        ...


class Sensing(Protocol):
    """What the robot senses of the truth: sensor models and a state estimator (or nothing)."""

    def open(self, sim: Simulation) -> None:
        """Called once before the first step, with the truth of the initial state."""
        ...

    def sense(self, truth: RobotState, sim: Simulation) -> RobotState:
        """The state the controller and the tree see this tick, from the sensors' readings."""
        ...


class Handler:
    """Work around the loop: sensors, disturbances, recording, metrics (no-op defaults)."""

    def open(self, sim: Simulation) -> None:
        """Called once inside the sim thread before the first step (GL contexts go here)."""
        del sim

    def before_step(self, sim: Simulation) -> None:
        """After the controller wrote ``ctrl``, before ``mj_step``."""
        del sim

    def after_step(self, sim: Simulation) -> None:
        """After ``mj_step``; ``sim.state`` is still the state the controller saw (and
        ``sim.truth`` the true state of that tick)."""
        del sim

    def close(self, sim: Simulation) -> None:
        """Called once at the end, also after an error or Ctrl-C."""
        del sim


def _hook(handler: Handler, name: str) -> Callable[[Simulation], None] | None:
    """``handler.name``, or None when it is :class:`Handler`'s no-op default."""
    method = getattr(handler, name)
    if getattr(method, "__func__", None) is getattr(Handler, name):
        return None
    hook: Callable[[Simulation], None] = method
    return hook


class Simulation:
    """MuJoCo model and data, the robot's controller, and the handlers around the loop."""

    def __init__(
        self,
        model: mujoco.MjModel,
        data: mujoco.MjData,
        robot: RobotModel,
        controller: Controller,
        refs: References,
        handlers: Sequence[Handler] = (),
        consumers: Sequence[ConsumerPort] = (),
        sensing: Sensing | None = None,
    ) -> None:
        self.model = model
        self.data = data
        self.robot = robot
        self.controller = controller
        self.refs = refs
        self.handlers = list(handlers)
        self.consumers = list(consumers)
        self.reader = StateReader(robot)
        self.tick = 0
        self.finished = False  # a handler sets it when the task is over: the runner then stops
        self._act = np.asarray(robot.index.actuators, dtype=np.intp)
        # the robot's actuators as one run of ctrl (a slice assignment) when they are
        flat = self._act.ravel()
        contiguous = flat.size > 0 and np.array_equal(flat, np.arange(flat[0], flat[0] + flat.size))
        self._ctrl_index: slice | NDArray[np.intp] = (
            slice(int(flat[0]), int(flat[0]) + flat.size) if contiguous else self._act
        )
        self.command: FloatArray = np.zeros(len(self._act))
        self.sensing = sensing
        #: the true state of the tick (for metrics, monitors and the recording only)
        self.truth: RobotState = self.reader.read(data, self.command)
        #: what the controller and the tree see: the truth, or the sensed estimate of it
        self.state: RobotState = self.truth
        #: sensor faults on what the robot sees (after the sensing stage), or None
        self.state_filter: Callable[[RobotState], RobotState] | None = None
        self._contact_pairs: list[list[int]] | None = None  # see contact_pairs
        self._hooks_of: list[Handler] = []  # the handler list the hook lists below were made of
        self._before: tuple[Callable[[Simulation], None], ...] = ()
        self._after: tuple[Callable[[Simulation], None], ...] = ()

    @property
    def dt(self) -> float:
        """Physics step [s]."""
        return float(self.model.opt.timestep)

    @property
    def time(self) -> float:
        """Simulation time [s]."""
        return float(self.data.time)

    @property
    def contact_pairs(self) -> list[list[int]]:
        """The geom ids ``[g0, g1]`` of each active contact in ``data``, as Python ints.

        Read from ``data.contact`` once per phase of a tick and shared by those who ask (the
        state snapshot's foot contacts, the handover, grasp and arm-contact monitors): the loop
        forgets it when a tick starts and again after ``mj_step``, the only call in the loop that
        changes the contacts.
        """
        pairs = self._contact_pairs
        if pairs is None:
            pairs = self._contact_pairs = self.data.contact.geom.tolist()
        return pairs

    def write_ctrl(self, command: FloatArray) -> None:
        """Write a robot command (robot actuator order) into ``data.ctrl`` (a plant handler's
        hook: the torque delay, actuator faults)."""
        self.data.ctrl[self._ctrl_index] = command

    def open(self) -> None:
        """Open handlers and consumers (inside the sim thread).

        Then everything built so far (models, the tree, the libraries' objects: ~1e5) is moved
        out of the cyclic garbage collector's sight until :meth:`close`: the loop's full
        collections otherwise walk all of it (one of ~60 ms in 15 s of ``sag_bottle``,
        measured), and none of it becomes garbage while the loop runs.

        The initial truth is read again first: whoever built the run may have moved the data
        since (:func:`sag_app.robot.standing.settle` puts the robot at home).
        """
        self.truth = self.state = self.reader.read(self.data, self.command)
        if self.sensing is not None:
            self.sensing.open(self)
            self.state = self.sensing.sense(self.truth, self)
        for handler in self.handlers:
            handler.open(self)
        for consumer in self.consumers:
            consumer.start()
        gc.freeze()

    def step(self) -> None:
        """One physics tick in the fixed order."""
        if self._hooks_of != self.handlers:
            self._collect_hooks()
        self._contact_pairs = None  # the data may have been changed since the last tick
        state = truth = self.truth = self.reader.read(self.data, self.command, self.contact_pairs)
        if self.sensing is not None:
            state = self.sensing.sense(truth, self)
        if self.state_filter is not None:
            state = self.state_filter(state)
        self.state = state
        tick = self.tick
        for consumer in self.consumers:
            if tick % consumer.period_ticks == 0:
                consumer.serve(state)
        self.command = np.asarray(self.controller.compute(state, self.refs))
        self.data.ctrl[self._ctrl_index] = self.command
        for before in self._before:
            before(self)
        mujoco.mj_step(self.model, self.data)
        self._contact_pairs = None
        self.tick = tick + 1
        for after in self._after:
            after(self)

    def _collect_hooks(self) -> None:
        """The handlers' hooks in list order, without :class:`Handler`'s no-op defaults."""
        self._hooks_of = list(self.handlers)
        befores = [_hook(h, "before_step") for h in self.handlers]
        afters = [_hook(h, "after_step") for h in self.handlers]
        self._before = tuple(f for f in befores if f is not None)
        self._after = tuple(f for f in afters if f is not None)

    def close(self) -> None:
        """Close consumers and handlers; every one is closed even if one fails."""
        gc.unfreeze()  # the collector sees the objects :meth:`open` froze again
        errors: list[BaseException] = []
        closers = [c.stop for c in self.consumers] + [
            lambda h=h: h.close(self) for h in self.handlers
        ]
        for close in closers:
            try:
                close()
            except Exception as exc:  # noqa: BLE001 - collected and re-raised below
                errors.append(exc)
        if errors:
            raise errors[0]
