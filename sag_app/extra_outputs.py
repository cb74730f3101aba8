"""Optional outputs of a run (video, live viewer): :data:`~sag_app.app.ExtraHandler` factories.

Each is built once the task exists (it may need the task's phase) and runs after every other
handler; none writes to the simulation's ``MjData``.
"""

from __future__ import annotations

from pathlib import Path

from sag_app.outputs import VIDEO
from sag_app.sim.live_viewer import LiveViewer
from sag_app.sim.loop import Handler
from sag_app.sim.video import VideoRecorder
from sag_app.tasks.base import TaskContext, TaskParts

SNAPSHOTS = "snapshots.png"


def video_writer(ctx: TaskContext, parts: TaskParts) -> Handler:
    """``video.mp4`` and ``snapshots.png`` in the run directory."""
    out = ctx.out_dir or Path(".")
    return VideoRecorder(out / VIDEO, out / SNAPSHOTS, parts.phase)


def live_viewer(ctx: TaskContext, parts: TaskParts) -> Handler:
    """MuJoCo's passive viewer window."""
    del ctx, parts
    return LiveViewer()
