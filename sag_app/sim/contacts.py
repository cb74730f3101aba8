"""Contact queries on MjData shared by handlers (cheap, vectorised over the contact list)."""

from __future__ import annotations

import mujoco
import numpy as np
from numpy.typing import NDArray

IntArray = NDArray[np.int64]


def all_touch(data: mujoco.MjData, geoms: IntArray, body_geoms: IntArray) -> bool:
    """Whether every geom of ``geoms`` touches at least one geom of ``body_geoms``."""
    if data.ncon == 0:
        return False
    pairs = data.contact.geom[: data.ncon]
    on_body = np.isin(pairs, body_geoms)
    for geom in geoms:
        hit = ((pairs[:, 0] == geom) & on_body[:, 1]) | ((pairs[:, 1] == geom) & on_body[:, 0])
        if not hit.any():
            return False
    return True
