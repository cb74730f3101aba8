"""MuJoCo's passive viewer on a running simulation (``sag run NAME --viewer``).

The viewer shows a private copy of the state (see :func:`~sag_app.sim.video.copy_state`), so
watching never changes the trajectory. The run is paced to the wall clock by the runner
(``--viewer`` implies realtime). Closing the window stops the run.
"""

from __future__ import annotations

import logging
import os
from typing import Any

import mujoco

from sag_app.errors import SagError
from sag_app.sim.loop import Handler, Simulation
from sag_app.sim.video import copy_state

log = logging.getLogger(__name__)

SYNC_PERIOD_S = 1.0 / 60.0  # window refresh period in sim time [s]


class NoDisplayError(SagError):
    """No display to open a window on."""

    exit_code = 2


def require_display(flag: str = "--viewer") -> None:
    """Raise :class:`NoDisplayError` when there is no X11/Wayland display for ``flag``."""
    if not (os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")):
        raise NoDisplayError(
            f"{flag} needs a display (DISPLAY or WAYLAND_DISPLAY is not set); headless, use "
            "--video for a video and open run.rrd with rerun elsewhere"
        )


class LiveViewer(Handler):
    """Keeps a passive viewer window in sync with the simulation at ~60 Hz of sim time."""

    def __init__(self) -> None:
        self._viewer: Any = None
        self._data: mujoco.MjData | None = None
        self._next_t = 0.0

    def open(self, sim: Simulation) -> None:
        """Open the window (on the sim thread) on a private copy of the data."""
        import mujoco.viewer

        require_display()
        self._data = mujoco.MjData(sim.model)
        copy_state(sim.model, sim.data, self._data)
        mujoco.mj_forward(sim.model, self._data)  # the private copy only
        self._viewer = mujoco.viewer.launch_passive(sim.model, self._data)

    def after_step(self, sim: Simulation) -> None:
        """Refresh the window when due; stop the run when it was closed."""
        if self._viewer is None or self._data is None or sim.time < self._next_t:
            return
        self._next_t = sim.time + SYNC_PERIOD_S
        if not self._viewer.is_running():
            sim.finished = True
            return
        with self._viewer.lock():
            copy_state(sim.model, sim.data, self._data)
            mujoco.mj_kinematics(sim.model, self._data)
        self._viewer.sync()

    def close(self, sim: Simulation) -> None:
        """Close the window."""
        del sim
        if self._viewer is not None:
            self._viewer.close()
            self._viewer = None
