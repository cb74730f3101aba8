"""The state hash of a run: sha256 of the whole ``qpos``/``qvel`` trajectory."""

from __future__ import annotations

import hashlib

import mujoco

from sag_app.sim.loop import Handler, Simulation


class StateHasher(Handler):
    """sha256 of the whole ``qpos``/``qvel`` trajectory, updated after every step.

    Two runs with the same scenario and seed must give the same :attr:`hexdigest`.
    """

    def __init__(self) -> None:
        self._sha = hashlib.sha256()
        self._views_of: mujoco.MjData | None = None
        self._views: tuple[memoryview, memoryview] = (memoryview(b""), memoryview(b""))

    def after_step(self, sim: Simulation) -> None:
        """Fold this tick's state into the hash (the bytes of ``qpos`` and ``qvel``, read in
        place through views made once per ``MjData``)."""
        if self._views_of is not sim.data:
            self._views_of = sim.data
            self._views = (memoryview(sim.data.qpos), memoryview(sim.data.qvel))
        qpos, qvel = self._views
        self._sha.update(qpos)
        self._sha.update(qvel)

    @property
    def hexdigest(self) -> str:
        """Hash of everything folded so far."""
        return self._sha.hexdigest()
