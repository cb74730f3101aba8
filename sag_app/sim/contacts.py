"""Contact queries on MjData shared by handlers (cheap, vectorised over the contact list)."""

from __future__ import annotations

from itertools import chain

import mujoco
import numpy as np
from numpy.typing import NDArray

IntArray = NDArray[np.int64]


class TouchProbe:
    """Whether every geom of ``geoms`` touches at least one geom of ``body_geoms``.

    Built once per model: membership is a lookup in a geom-pair table, so a query costs a few
    microseconds per tick (``np.isin`` on the contact list cost ~16 us, measured).

    Args:
        model: the world model.
        geoms: the geoms that must all touch (e.g. both gripper pads).
        body_geoms: the geoms they may touch (e.g. the bottle's).
    """

    def __init__(self, model: mujoco.MjModel, geoms: IntArray, body_geoms: IntArray) -> None:
        n = model.ngeom
        self._n = len(geoms)
        # pair table: 1 + index in ``geoms`` when one geom is geoms[i] and the other a target
        self._pair = np.zeros((n, n), dtype=np.int64)
        targets = np.asarray(body_geoms)
        for i, g in enumerate(np.asarray(geoms)):
            self._pair[g, targets] = i + 1
            self._pair[targets, g] = i + 1
        # the non-zero entries by flat index g0 * ngeom + g1 (a sparse copy for the query)
        flat = np.flatnonzero(self._pair)
        self._codes = dict(zip(flat.tolist(), self._pair.ravel()[flat].tolist(), strict=True))
        self._ngeom = n
        self._geoms = frozenset(np.asarray(geoms).tolist())

    def __call__(self, data: mujoco.MjData) -> bool:
        """Query the current contact list."""
        return self.touches(data.contact.geom.tolist())

    def touches(self, pairs: list[list[int]]) -> bool:
        """Query a contact list given as geom pairs, e.g. :attr:`Simulation.contact_pairs`."""
        if self._n == 0:
            return True
        # none of ``geoms`` in any contact (most ticks): no pair can have a code (C-level test)
        if self._geoms.isdisjoint(chain.from_iterable(pairs)):
            return False
        # a set of the codes on Python ints: a few contacts, cheaper than four numpy calls
        table, n = self._codes, self._ngeom
        codes = {table.get(g0 * n + g1, 0) for g0, g1 in pairs}
        codes.discard(0)
        return len(codes) == self._n
